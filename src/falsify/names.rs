//! The spellings of the simulation's enums that campaigns, witnesses and the command line
//! accept: case-insensitive, with `-` and `_` ignored, so `certified`, `Certified` and
//! `CERTIFIED` are one mode and `paper-noise`, `paper_noise` and `PaperNoise` another.
//!
//! Results and witnesses are still *written* in serde's spelling of the enums (`"Certified"`,
//! `"PaperNoise"`, `"Gfbtc"`); only reading is lenient, so a witness edited by hand (the docs
//! suggest changing its `mode`) replays whichever way the name is typed.

use serde::{Deserialize, Deserializer};

use crate::sim::{ControllerKind, Mode};

/// `name` in lower case without `-` and `_`.
fn folded(name: &str) -> String {
    name.chars()
        .filter(|c| !matches!(c, '-' | '_'))
        .flat_map(char::to_lowercase)
        .collect()
}

/// The mode called `name` (`certified`, `paper` or `paper-noise`, in any case), if any.
pub fn parse_mode(name: &str) -> Option<Mode> {
    match folded(name).as_str() {
        "certified" => Some(Mode::Certified),
        "paper" => Some(Mode::Paper),
        "papernoise" => Some(Mode::PaperNoise),
        _ => None,
    }
}

/// The controller called `name` (`gfbtc` or `fbtc`, in any case), if any.
pub fn parse_controller(name: &str) -> Option<ControllerKind> {
    match folded(name).as_str() {
        "gfbtc" => Some(ControllerKind::Gfbtc),
        "fbtc" => Some(ControllerKind::Fbtc),
        _ => None,
    }
}

/// `#[serde(deserialize_with = "names::mode")]`: a [`Mode`] by [`parse_mode`].
pub(super) fn mode<'de, D: Deserializer<'de>>(d: D) -> Result<Mode, D::Error> {
    let name = String::deserialize(d)?;
    parse_mode(&name).ok_or_else(|| {
        serde::de::Error::custom(format!(
            "unknown mode {name:?} (expected certified, paper or paper-noise)"
        ))
    })
}

/// `#[serde(deserialize_with = "names::controller")]`: a [`ControllerKind`] by
/// [`parse_controller`].
pub(super) fn controller<'de, D: Deserializer<'de>>(d: D) -> Result<ControllerKind, D::Error> {
    let name = String::deserialize(d)?;
    parse_controller(&name).ok_or_else(|| {
        serde::de::Error::custom(format!(
            "unknown controller {name:?} (expected gfbtc or fbtc)"
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_spelling_of_every_name() {
        for (name, mode) in [
            ("certified", Mode::Certified),
            ("Certified", Mode::Certified),
            ("CERTIFIED", Mode::Certified),
            ("paper", Mode::Paper),
            ("Paper", Mode::Paper),
            ("paper-noise", Mode::PaperNoise),
            ("paper_noise", Mode::PaperNoise),
            ("PaperNoise", Mode::PaperNoise),
        ] {
            assert_eq!(parse_mode(name), Some(mode), "{name}");
        }
        assert_eq!(parse_mode("papers"), None);
        assert_eq!(parse_mode(""), None);
        assert_eq!(parse_controller("GFBTC"), Some(ControllerKind::Gfbtc));
        assert_eq!(parse_controller("Fbtc"), Some(ControllerKind::Fbtc));
        assert_eq!(parse_controller("lqr"), None);
        // Written in serde's spelling, read back by the lenient reader.
        for mode in [Mode::Certified, Mode::Paper, Mode::PaperNoise] {
            let json = serde_json::to_string(&mode).unwrap();
            let mut de = serde_json::Deserializer::from_str(&json);
            assert_eq!(super::mode(&mut de).unwrap(), mode);
        }
    }
}

//! JSON encoding of margins that may be non-finite.
//!
//! JSON has no infinities: serde_json writes `null` for them and then refuses to read `null`
//! back into an `f64`. A margin is `+∞` when nothing was checked and `−∞` when a NaN reached
//! the containment test (docs/design.md §7 counts that as an escape), so both must survive a round
//! trip. Finite values are written as JSON numbers (shortest round-trip form, read back to the
//! same bits); non-finite ones as the strings `"inf"`, `"-inf"`, `"nan"`.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum Repr {
    Num(f64),
    Text(String),
}

fn encode(x: f64) -> Repr {
    if x.is_finite() {
        Repr::Num(x)
    } else if x.is_nan() {
        Repr::Text("nan".into())
    } else if x > 0.0 {
        Repr::Text("inf".into())
    } else {
        Repr::Text("-inf".into())
    }
}

fn decode<E: serde::de::Error>(r: Repr) -> Result<f64, E> {
    match r {
        Repr::Num(x) => Ok(x),
        Repr::Text(s) => match s.as_str() {
            "inf" => Ok(f64::INFINITY),
            "-inf" => Ok(f64::NEG_INFINITY),
            "nan" => Ok(f64::NAN),
            other => Err(E::custom(format!("not a margin: {other:?}"))),
        },
    }
}

/// `#[serde(with = "float")]` for an `f64` field.
pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    encode(*x).serialize(s)
}

/// `#[serde(with = "float")]` for an `f64` field.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    decode(Repr::deserialize(d)?)
}

/// The same for `Option<f64>` (`None` is `null`).
pub mod option {
    use super::{decode, encode, Repr};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// `#[serde(with = "float::option")]`.
    pub fn serialize<S: Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        x.map(encode).serialize(s)
    }

    /// `#[serde(with = "float::option")]`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        Option::<Repr>::deserialize(d)?.map(decode).transpose()
    }
}

//! The observer spec file (TOML), validated once, at the door: past the parser every value is known to be valid.
//!
//! Every number is exact: strings are parsed as exact decimals or fractions, and bare TOML
//! numbers are taken *as written* in the file (the literal text is recovered from its span, so
//! `0.2` is 1/5, not the binary64 value nearest to it). See `docs/spec-format.md`.
//!
//! ```toml
//! [plant]
//! A = [["0", "1"], ["0", "0"]]
//! B = [["0"], ["1"]]
//! C = [["1", "0"]]
//! [observer]
//! L = [["25"], ["150"]]
//! G = [["-2", "0.2"], ["3", "-0.2"]]   # optional: proposed and verified if absent
//! sample_period = "0.001"
//! [bounds]
//! disturbance = { lower = ["-1"], upper = ["1"] }      # enters through B
//! noise       = { lower = ["-0.1"], upper = ["0.1"] }
//! initial     = { lower = ["-2", "0.2"], upper = ["4", "4.2"] }
//! ```

use super::poles::{pole_polynomial, Pole};
use crate::exact::{parse_rational, RMat, Rational};
use crate::lmi::PStructure;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use thiserror::Error;
use toml::Spanned;

/// A spec-file problem: which file, which key, which value, and why.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum SpecError {
    /// The file could not be read.
    #[error("{file}: cannot read: {why}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The OS error.
        why: String,
    },
    /// TOML syntax, a missing section or key, an unknown key, or a wrong type.
    #[error("{file}: {why}")]
    Syntax {
        /// The file.
        file: PathBuf,
        /// The parser's message (with line and column).
        why: String,
    },
    /// A value that parsed but is not acceptable.
    #[error("{file}: key `{key}` = {value}: {why}")]
    Invalid {
        /// The file.
        file: PathBuf,
        /// Dotted key path, e.g. `bounds.noise.lower[0]`.
        key: String,
        /// The offending value as written.
        value: String,
        /// Why it is rejected.
        why: String,
    },
}

/// A number as written in the file: a string, or a bare TOML integer/float.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum Lit {
    Text(String),
    Int(i64),
    Float(f64),
}

pub(crate) type Num = Spanned<Lit>;
pub(crate) type Row = Vec<Num>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    plant: RawPlant,
    observer: RawObserver,
    bounds: RawBounds,
    lmi: Option<RawLmi>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct RawPlant {
    A: Vec<Row>,
    B: Vec<Row>,
    C: Vec<Row>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct RawObserver {
    L: Option<Vec<Row>>,
    G: Option<Vec<Row>>,
    poles: Option<Row>,
    sample_period: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBox {
    pub(crate) lower: Row,
    pub(crate) upper: Row,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBounds {
    disturbance: RawBox,
    noise: RawBox,
    initial: RawBox,
    input: Option<RawBox>,
    rate: Option<RawBox>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct RawLmi {
    delta: Option<Num>,
    gamma: Option<Num>,
    Q: Option<Vec<Row>>,
    P: Option<Vec<Row>>,
    structure: Option<String>,
}

/// A box `[lower, upper]` of exact rationals, validated `lower ≤ upper` entrywise.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RBox {
    /// Lower ends.
    pub lower: Vec<Rational>,
    /// Upper ends.
    pub upper: Vec<Rational>,
}

impl RBox {
    /// A box from its ends; `None` if the lengths differ or some `lower > upper`.
    pub fn new(lower: Vec<Rational>, upper: Vec<Rational>) -> Option<Self> {
        if lower.len() != upper.len() || lower.iter().zip(&upper).any(|(l, u)| l > u) {
            return None;
        }
        Some(RBox { lower, upper })
    }

    /// Dimension.
    pub fn len(&self) -> usize {
        self.lower.len()
    }

    /// `true` for a zero-dimensional box.
    pub fn is_empty(&self) -> bool {
        self.lower.is_empty()
    }

    /// Widths `upper − lower` (≥ 0), exactly.
    pub fn widths(&self) -> Vec<Rational> {
        self.lower
            .iter()
            .zip(&self.upper)
            .map(|(l, u)| Rational::from(u - l))
            .collect()
    }

    /// Midpoint, exactly.
    pub fn center(&self) -> Vec<Rational> {
        self.lower
            .iter()
            .zip(&self.upper)
            .map(|(l, u)| Rational::from(l + u) / 2u32)
            .collect()
    }
}

/// How `γ` of the LMI (41) is chosen.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum GammaChoice {
    /// A given value (the paper takes γ_z = 2, E5).
    Given(Rational),
    /// Derived rigorously from the bounds (docs/design.md §3 E5).
    Derived,
}

/// The structure of P named in the spec's `[lmi]` table (`structure = "…"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum StructureChoice {
    /// `full`: any symmetric P ([`PStructure::Full`]).
    Full,
    /// `block`: diag(P₁, P₁) ([`PStructure::BlockDiagonalShared`]).
    Block,
    /// `diagonal`: a diagonal P ([`PStructure::Diagonal`]), the paper's choice and the default.
    Diagonal,
}

impl StructureChoice {
    /// The name as written in spec files and certificates.
    pub fn as_str(self) -> &'static str {
        match self {
            StructureChoice::Full => "full",
            StructureChoice::Block => "block",
            StructureChoice::Diagonal => "diagonal",
        }
    }

    /// The structure of a name; `None` for anything but `full`, `block` and `diagonal`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "full" => Some(StructureChoice::Full),
            "block" => Some(StructureChoice::Block),
            "diagonal" => Some(StructureChoice::Diagonal),
            _ => None,
        }
    }

    /// The structure the LMI layer constrains P to.
    pub fn p_structure(self) -> PStructure {
        match self {
            StructureChoice::Full => PStructure::Full,
            StructureChoice::Block => PStructure::BlockDiagonalShared,
            StructureChoice::Diagonal => PStructure::Diagonal,
        }
    }
}

/// The optional `[lmi]` table.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LmiSection {
    /// δ > 0, or `None` to search it.
    pub delta: Option<Rational>,
    /// γ: given or derived (default: derived).
    pub gamma: GammaChoice,
    /// Q ≻ 0 (default I).
    pub q: Option<RMat>,
    /// A user-supplied P to verify instead of (besides) the solver's.
    pub p: Option<RMat>,
    /// `full`, `block` (diag(P₁, P₁)) or `diagonal` (default `diagonal`, the paper's choice).
    pub structure: StructureChoice,
}

/// A validated observer spec: an LTI plant ẋ = Aσ + B(v + Δ), y = Cσ + η of any size, gains,
/// sample period and bounds, all exact.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ObserverSpec {
    /// A (n×n).
    pub a: RMat,
    /// B (n×m): the input and the disturbance Δ enter through it.
    pub b: RMat,
    /// C (p×n).
    pub c: RMat,
    /// Observer gain L (n×p); `None` when `poles` are given instead.
    pub l: Option<RMat>,
    /// Desired poles of A − LC (pole placement), if L is not given: real poles and complex
    /// conjugate pairs (validated: every complex pole has its conjugate).
    pub poles: Option<Vec<Pole>>,
    /// Transformation G (n×n), optional: proposed and verified if absent.
    pub g: Option<RMat>,
    /// Sample period h > 0 (s).
    pub sample_period: Rational,
    /// Bounds on Δ (length m).
    pub disturbance: RBox,
    /// Bounds on η (length p).
    pub noise: RBox,
    /// Bounds on σ(0) (length n).
    pub initial: RBox,
    /// Optional bounds on the applied input v_k (length m), for simulations of the spec.
    pub input: Option<RBox>,
    /// Optional bound on the state rate |σ̇ᵢ| (length n, as a box `[−r, r]`), an assumption
    /// the user states; needed for the sampled-data ultimate width (its O(h²) inter-sample term).
    pub rate: Option<RBox>,
    /// Optional LMI (41) request.
    pub lmi: Option<LmiSection>,
}

impl ObserverSpec {
    /// State dimension n.
    pub fn n(&self) -> usize {
        self.a.rows()
    }

    /// Reads and validates a spec file.
    pub fn from_file(path: &Path) -> Result<Self, SpecError> {
        let text = std::fs::read_to_string(path).map_err(|e| SpecError::Io {
            file: path.to_owned(),
            why: e.to_string(),
        })?;
        Self::from_toml(&text, path)
    }

    /// Parses and validates spec text; `file` is used in error messages only.
    pub fn from_toml(text: &str, file: &Path) -> Result<Self, SpecError> {
        let raw: RawSpec = toml::from_str(text).map_err(|e| SpecError::Syntax {
            file: file.to_owned(),
            why: e.to_string().trim_end().replace('\n', "\n    "),
        })?;
        let cx = Cx { text, file };
        let (a, b, c) = cx.plant(&raw.plant)?;
        let (n, m, p) = (a.rows(), b.cols(), c.rows());
        let (l, poles) = cx.gain(&raw.observer, n, p)?;
        let g = match &raw.observer.G {
            Some(rows) => Some(cx.sized("observer.G", rows, n, n)?),
            None => None,
        };
        let sample_period = cx.number("observer.sample_period", &raw.observer.sample_period)?;
        if sample_period <= 0 {
            return Err(cx.invalid(
                "observer.sample_period",
                cx.lit(&raw.observer.sample_period),
                "must be > 0",
            ));
        }
        let bounds = &raw.bounds;
        let opt_box = |key: &str, b: &Option<RawBox>, len: usize| match b {
            Some(b) => cx.rbox(key, b, len).map(Some),
            None => Ok(None),
        };
        Ok(ObserverSpec {
            disturbance: cx.rbox("bounds.disturbance", &bounds.disturbance, m)?,
            noise: cx.rbox("bounds.noise", &bounds.noise, p)?,
            initial: cx.rbox("bounds.initial", &bounds.initial, n)?,
            input: opt_box("bounds.input", &bounds.input, m)?,
            rate: opt_box("bounds.rate", &bounds.rate, n)?,
            lmi: match &raw.lmi {
                None => None,
                Some(s) => Some(cx.lmi(s, n)?),
            },
            a,
            b,
            c,
            l,
            poles,
            g,
            sample_period,
        })
    }
}

/// The validation context of one file: its text (to recover literals as written) and its
/// name (for error messages). Shared with the scenario files (`crate::sim::scenario_file`).
pub(crate) struct Cx<'a> {
    pub(crate) text: &'a str,
    pub(crate) file: &'a Path,
}

impl Cx<'_> {
    pub(crate) fn invalid(&self, key: &str, value: String, why: &str) -> SpecError {
        SpecError::Invalid {
            file: self.file.to_owned(),
            key: key.to_owned(),
            value,
            why: why.to_owned(),
        }
    }

    /// A, B (n×m, m ≥ 1) and C (p×n, p ≥ 1), A square and non-empty.
    fn plant(&self, raw: &RawPlant) -> Result<(RMat, RMat, RMat), SpecError> {
        let a = self.matrix("plant.A", &raw.A)?;
        let n = a.rows();
        if n == 0 || !a.is_square() {
            return Err(self.invalid(
                "plant.A",
                format!("{}x{}", a.rows(), a.cols()),
                "must be square and non-empty",
            ));
        }
        let b = self.matrix("plant.B", &raw.B)?;
        if b.rows() != n || b.cols() == 0 {
            return Err(self.invalid(
                "plant.B",
                format!("{}x{}", b.rows(), b.cols()),
                &format!("must be {n}xm with m ≥ 1"),
            ));
        }
        let c = self.matrix("plant.C", &raw.C)?;
        if c.cols() != n || c.rows() == 0 {
            return Err(self.invalid(
                "plant.C",
                format!("{}x{}", c.rows(), c.cols()),
                &format!("must be px{n} with p ≥ 1"),
            ));
        }
        Ok((a, b, c))
    }

    /// A matrix that must be `rows`×`cols`.
    pub(crate) fn sized(
        &self,
        key: &str,
        raw: &[Row],
        rows: usize,
        cols: usize,
    ) -> Result<RMat, SpecError> {
        let m = self.matrix(key, raw)?;
        if m.shape() != (rows, cols) {
            return Err(self.invalid(
                key,
                format!("{}x{}", m.rows(), m.cols()),
                &format!("must be {rows}x{cols}"),
            ));
        }
        Ok(m)
    }

    /// The gain L (n×p) or the n poles to place, exactly one of them.
    fn gain(
        &self,
        raw: &RawObserver,
        n: usize,
        p: usize,
    ) -> Result<(Option<RMat>, Option<Vec<Pole>>), SpecError> {
        let l = match &raw.L {
            Some(rows) => Some(self.sized("observer.L", rows, n, p)?),
            None => None,
        };
        let poles = match &raw.poles {
            Some(row) => {
                if l.is_some() {
                    return Err(self.invalid(
                        "observer.poles",
                        "…".into(),
                        "give either L or poles, not both",
                    ));
                }
                let v = self.poles(row)?;
                if v.len() != n {
                    return Err(self.invalid(
                        "observer.poles",
                        format!("{} values", v.len()),
                        &format!("need {n} poles"),
                    ));
                }
                Some(v)
            }
            None => None,
        };
        if l.is_none() && poles.is_none() {
            return Err(self.invalid("observer", "{}".into(), "needs `L` or `poles`"));
        }
        Ok((l, poles))
    }

    /// The poles, each a number (a real pole) or a string `re`, `re+imi`, `re-imi`, closed
    /// under conjugation.
    fn poles(&self, row: &Row) -> Result<Vec<Pole>, SpecError> {
        let mut out = Vec::with_capacity(row.len());
        for (j, x) in row.iter().enumerate() {
            let key = format!("observer.poles[{j}]");
            out.push(match x.get_ref() {
                Lit::Text(t) => {
                    Pole::parse(t).map_err(|e| self.invalid(&key, self.lit(x), &e.to_string()))?
                }
                Lit::Int(_) | Lit::Float(_) => Pole::real(self.number(&key, x)?),
            });
        }
        if let Err(e) = pole_polynomial(&out) {
            let written: Vec<String> = row.iter().map(|x| self.lit(x)).collect();
            return Err(self.invalid(
                "observer.poles",
                format!("[{}]", written.join(", ")),
                &e.to_string(),
            ));
        }
        Ok(out)
    }

    /// The literal as written in the file.
    pub(crate) fn lit(&self, n: &Num) -> String {
        self.text.get(n.span()).unwrap_or("?").to_owned()
    }

    pub(crate) fn number(&self, key: &str, n: &Num) -> Result<Rational, SpecError> {
        let written = self.lit(n);
        let text = match n.get_ref() {
            Lit::Text(s) => s.clone(),
            Lit::Int(i) => i.to_string(),
            // A bare float: take the literal text from the file, so 0.2 means 1/5.
            Lit::Float(x) => {
                if !x.is_finite() {
                    return Err(self.invalid(key, written, "must be finite"));
                }
                written.replace('_', "")
            }
        };
        let t = text.trim();
        if [
            "nan",
            "inf",
            "+inf",
            "-inf",
            "infinity",
            "-infinity",
            "+nan",
            "-nan",
        ]
        .contains(&t.to_ascii_lowercase().as_str())
        {
            return Err(self.invalid(key, written, "must be finite"));
        }
        parse_rational(t).map_err(|e| self.invalid(key, written, &e.to_string()))
    }

    pub(crate) fn vector(&self, key: &str, row: &Row) -> Result<Vec<Rational>, SpecError> {
        row.iter()
            .enumerate()
            .map(|(j, x)| self.number(&format!("{key}[{j}]"), x))
            .collect()
    }

    pub(crate) fn matrix(&self, key: &str, rows: &[Row]) -> Result<RMat, SpecError> {
        let mut out = Vec::with_capacity(rows.len());
        for (i, row) in rows.iter().enumerate() {
            out.push(
                row.iter()
                    .enumerate()
                    .map(|(j, x)| self.number(&format!("{key}[{i}][{j}]"), x))
                    .collect::<Result<Vec<_>, _>>()?,
            );
        }
        let widths: Vec<usize> = out.iter().map(Vec::len).collect();
        RMat::from_rows(out).map_err(|_| {
            self.invalid(
                key,
                format!("row lengths {widths:?}"),
                "rows must have equal length",
            )
        })
    }

    pub(crate) fn rbox(&self, key: &str, raw: &RawBox, len: usize) -> Result<RBox, SpecError> {
        let lower = self.vector(&format!("{key}.lower"), &raw.lower)?;
        let upper = self.vector(&format!("{key}.upper"), &raw.upper)?;
        for (side, v) in [("lower", &lower), ("upper", &upper)] {
            if v.len() != len {
                return Err(self.invalid(
                    &format!("{key}.{side}"),
                    format!("{} values", v.len()),
                    &format!("needs {len} values"),
                ));
            }
        }
        for (j, (l, u)) in lower.iter().zip(&upper).enumerate() {
            if l > u {
                return Err(self.invalid(
                    &format!("{key}.lower[{j}]"),
                    self.lit(&raw.lower[j]),
                    &format!(
                        "lower bound exceeds upper bound {}",
                        self.lit(&raw.upper[j])
                    ),
                ));
            }
        }
        Ok(RBox { lower, upper })
    }

    fn lmi(&self, s: &RawLmi, n: usize) -> Result<LmiSection, SpecError> {
        let delta = match &s.delta {
            Some(d) => {
                let v = self.number("lmi.delta", d)?;
                if v <= 0 {
                    return Err(self.invalid("lmi.delta", self.lit(d), "must be > 0"));
                }
                Some(v)
            }
            None => None,
        };
        let gamma = match &s.gamma {
            None => GammaChoice::Derived,
            Some(g) => match g.get_ref() {
                Lit::Text(t) if t == "derived" => GammaChoice::Derived,
                _ => {
                    let v = self.number("lmi.gamma", g)?;
                    if v < 0 {
                        return Err(self.invalid(
                            "lmi.gamma",
                            self.lit(g),
                            "must be ≥ 0 or \"derived\"",
                        ));
                    }
                    GammaChoice::Given(v)
                }
            },
        };
        let size = 2 * n;
        let square = |key: &str, rows: &Option<Vec<Row>>| -> Result<Option<RMat>, SpecError> {
            match rows {
                None => Ok(None),
                Some(r) => {
                    let m = self.matrix(key, r)?;
                    if m.shape() != (size, size) {
                        return Err(self.invalid(
                            key,
                            format!("{}x{}", m.rows(), m.cols()),
                            &format!("must be {size}x{size} (the size of E_z = diag(E, E))"),
                        ));
                    }
                    if let Some((i, j)) = m.symmetry_defect() {
                        return Err(self.invalid(
                            &format!("{key}[{i}][{j}]"),
                            m[(i, j)].to_string(),
                            "matrix must be symmetric",
                        ));
                    }
                    Ok(Some(m))
                }
            }
        };
        let q = square("lmi.Q", &s.Q)?;
        let p = square("lmi.P", &s.P)?;
        let structure = match &s.structure {
            None => StructureChoice::Diagonal,
            Some(name) => StructureChoice::from_name(name).ok_or_else(|| {
                self.invalid(
                    "lmi.structure",
                    format!("\"{name}\""),
                    "must be \"full\", \"block\" or \"diagonal\"",
                )
            })?,
        };
        Ok(LmiSection {
            delta,
            gamma,
            q,
            p,
            structure,
        })
    }
}

fn toml_vec(v: &[Rational]) -> String {
    format!(
        "[{}]",
        v.iter()
            .map(|q| format!("\"{}\"", crate::exact::rational_to_string(q)))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

fn toml_mat(m: &RMat) -> String {
    format!(
        "[{}]",
        (0..m.rows())
            .map(|i| toml_vec(m.row(i)))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

fn toml_box(b: &RBox) -> String {
    format!(
        "{{ lower = {}, upper = {} }}",
        toml_vec(&b.lower),
        toml_vec(&b.upper)
    )
}

/// The `[lmi]` table with exact strings; every key is written that the section sets (γ and the
/// structure always), so it reads back to an equal [`LmiSection`].
fn toml_lmi(l: &LmiSection) -> String {
    let mut out = String::from("\n[lmi]\n");
    if let Some(d) = &l.delta {
        out.push_str(&format!(
            "delta = \"{}\"\n",
            crate::exact::rational_to_string(d)
        ));
    }
    match &l.gamma {
        GammaChoice::Given(g) => out.push_str(&format!(
            "gamma = \"{}\"\n",
            crate::exact::rational_to_string(g)
        )),
        GammaChoice::Derived => out.push_str("gamma = \"derived\"\n"),
    }
    if let Some(q) = &l.q {
        out.push_str(&format!("Q = {}\n", toml_mat(q)));
    }
    if let Some(p) = &l.p {
        out.push_str(&format!("P = {}\n", toml_mat(p)));
    }
    out.push_str(&format!("structure = \"{}\"\n", l.structure.as_str()));
    out
}

/// Renders a spec back to TOML with exact strings (`p/q`, poles as `re±imi`);
/// [`ObserverSpec::from_toml`] reads it back to an equal spec, `[lmi]` table included.
pub fn to_toml(s: &ObserverSpec) -> String {
    let mut out = String::new();
    out.push_str("[plant]\n");
    out.push_str(&format!(
        "A = {}\nB = {}\nC = {}\n\n[observer]\n",
        toml_mat(&s.a),
        toml_mat(&s.b),
        toml_mat(&s.c)
    ));
    if let Some(l) = &s.l {
        out.push_str(&format!("L = {}\n", toml_mat(l)));
    }
    if let Some(p) = &s.poles {
        let text: Vec<String> = p.iter().map(|x| format!("\"{x}\"")).collect();
        out.push_str(&format!("poles = [{}]\n", text.join(", ")));
    }
    if let Some(g) = &s.g {
        out.push_str(&format!("G = {}\n", toml_mat(g)));
    }
    out.push_str(&format!(
        "sample_period = \"{}\"\n\n[bounds]\n",
        crate::exact::rational_to_string(&s.sample_period)
    ));
    out.push_str(&format!(
        "disturbance = {}\nnoise = {}\ninitial = {}\n",
        toml_box(&s.disturbance),
        toml_box(&s.noise),
        toml_box(&s.initial)
    ));
    if let Some(b) = &s.input {
        out.push_str(&format!("input = {}\n", toml_box(b)));
    }
    if let Some(b) = &s.rate {
        out.push_str(&format!("rate = {}\n", toml_box(b)));
    }
    if let Some(l) = &s.lmi {
        out.push_str(&toml_lmi(l));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) const PAPER_X: &str = r#"
[plant]
A = [["0", "1"], ["0", "0"]]
B = [["0"], ["1"]]
C = [["1", "0"]]
[observer]
L = [[25], [150]]
G = [[-2, 0.2], [3, -0.2]]
sample_period = 0.001
[bounds]
disturbance = { lower = ["-1"], upper = ["1"] }
noise       = { lower = ["-0.1"], upper = ["0.1"] }
initial     = { lower = ["-2", "0.2"], upper = ["4", "4.2"] }
"#;

    fn parse(t: &str) -> Result<ObserverSpec, SpecError> {
        ObserverSpec::from_toml(t, Path::new("spec.toml"))
    }

    #[test]
    fn bare_numbers_are_taken_as_written() {
        let s = parse(PAPER_X).unwrap();
        assert_eq!(s.g.as_ref().unwrap()[(0, 1)], Rational::from((1, 5)));
        assert_eq!(s.sample_period, Rational::from((1, 1000)));
        assert_eq!(s.l.unwrap()[(1, 0)], Rational::from(150));
    }

    #[test]
    fn bad_input_names_file_key_and_value() {
        let cases = [
            (
                PAPER_X.replace(r#"upper = ["0.1"]"#, r#"upper = ["-0.2"]"#),
                "bounds.noise.lower[0]",
            ),
            (
                PAPER_X.replace("sample_period = 0.001", "sample_period = \"0\""),
                "observer.sample_period",
            ),
            (
                PAPER_X.replace("sample_period = 0.001", "sample_period = nan"),
                "observer.sample_period",
            ),
            (
                PAPER_X.replace(r#"["-2", "0.2"]"#, r#"["-2", "zero"]"#),
                "bounds.initial.lower[1]",
            ),
            (
                PAPER_X.replace("C = [[\"1\", \"0\"]]", "C = [[\"1\", \"0\", \"0\"]]"),
                "plant.C",
            ),
            (
                PAPER_X.replace("L = [[25], [150]]", "L = [[25], [150]]\nM = 3"),
                "unknown field `M`",
            ),
            (
                PAPER_X.replace("[bounds]", "[bounds]\n").replace(
                    "initial     = { lower = [\"-2\", \"0.2\"], upper = [\"4\", \"4.2\"] }",
                    "",
                ),
                "missing field `initial`",
            ),
            (
                PAPER_X.replace("B = [[\"0\"], [\"1\"]]", "B = [[\"0\"], [\"1\", \"2\"]]"),
                "plant.B",
            ),
        ];
        for (text, needle) in cases {
            let e = parse(&text).unwrap_err().to_string();
            assert!(e.contains("spec.toml") && e.contains(needle), "{e}");
        }
    }

    #[test]
    fn complex_poles_are_read_validated_and_written_back() {
        let with_poles = |list: &str| {
            PAPER_X
                .replace("L = [[25], [150]]", &format!("poles = {list}"))
                .replace("G = [[-2, 0.2], [3, -0.2]]\n", "")
        };
        let s = parse(&with_poles(r#"["-6.35+3.7i", "-6.35 - 3.7i"]"#)).unwrap();
        let poles = s.poles.clone().unwrap();
        assert_eq!(
            poles[0],
            Pole::complex(Rational::from((-127, 20)), Rational::from((37, 10)))
        );
        assert_eq!(poles[1], poles[0].conjugate());
        // Written back with exact parts, and read back to an equal spec, [lmi] included.
        let mut with_lmi = s.clone();
        with_lmi.lmi = Some(LmiSection {
            delta: Some(Rational::from((1, 2))),
            gamma: GammaChoice::Given(Rational::from(2)),
            q: Some(RMat::identity(4)),
            p: None,
            structure: StructureChoice::Block,
        });
        for spec in [s, with_lmi] {
            let text = to_toml(&spec);
            assert!(
                text.contains(r#"poles = ["-127/20+37/10i", "-127/20-37/10i"]"#),
                "{text}"
            );
            assert_eq!(parse(&text).unwrap(), spec, "{text}");
        }
        // Bare numbers are real poles; mixed with a pair.
        let s = parse(
            &with_poles(r#"[-200, "-1+2i", "-1-2i"]"#)
                .replace(
                    r#"A = [["0", "1"], ["0", "0"]]"#,
                    r#"A = [["0", "1", "0"], ["0", "0", "1"], ["0", "0", "0"]]"#,
                )
                .replace(r#"B = [["0"], ["1"]]"#, r#"B = [["0"], ["0"], ["1"]]"#)
                .replace(r#"C = [["1", "0"]]"#, r#"C = [["1", "0", "0"]]"#)
                .replace(r#"upper = ["4", "4.2"]"#, r#"upper = ["4", "4.2", "1"]"#)
                .replace(r#"lower = ["-2", "0.2"]"#, r#"lower = ["-2", "0.2", "0"]"#),
        )
        .unwrap();
        assert_eq!(s.poles.unwrap()[0], Pole::real(Rational::from(-200)));
        for (list, key, needle) in [
            (
                r#"["-6.35+3.7i", "-6.35+3.7i"]"#,
                "observer.poles",
                "has no conjugate -127/20-37/10i",
            ),
            (
                r#"["-6.35+3.7i", "-6.3-3.7i"]"#,
                "observer.poles",
                "no conjugate",
            ),
            (
                r#"["-1", "-6.35+3.7j"]"#,
                "observer.poles[1]",
                "is not a pole",
            ),
            (
                r#"["-1", "3.7i"]"#,
                "observer.poles[1]",
                "needs a real part",
            ),
        ] {
            let e = parse(&with_poles(list)).unwrap_err().to_string();
            assert!(
                e.contains("spec.toml")
                    && e.contains(&format!("key `{key}`"))
                    && e.contains(needle),
                "{list}: {e}"
            );
        }
        // The offending list is named as written.
        let e = parse(&with_poles(r#"["-1+1i", "-2"]"#))
            .unwrap_err()
            .to_string();
        assert!(e.contains(r#"= ["-1+1i", "-2"]"#), "{e}");
    }
}

//! TUBE.json: the tracking-tube certificate (`proofs/tube.md` §8) and its re-check.
//!
//! Inputs: the scenario file's text (pinned: the checker parses it, so a later build whose
//! built-in simulations differ re-checks the file against the scenario it was made for), the
//! start, the scale S (exact), the heading-switch width, the reference's exact control points
//! and the argument's settings; witnesses: the candidate tube T_0 … T_N. [`verify_tube`]
//! rebuilds the bound map from the inputs alone (no solver: the reference is read from its
//! control points, not designed), recomputes A_0 (the width bound
//! of the loop's initial heading enclosure, stated as `initial_heading_width`), checks T_0 ⊇ the
//! initial bounds and F(T_0 … T_k) ⊆ T_{k+1} for every k in outward-rounded intervals, and
//! regenerates ρ, ρ∞ and the margin from the witnesses. A not-certified document states no
//! tube, and its failure is re-derived from its witnesses ([`check_failure`]). Every field is
//! one the checker knows (`proofs/tube.md` §7).

use super::format::{document_hash, input_hash, seal, FORMAT, VERSION};
use super::report::{CertificateError, DocumentVerdict, VerifyReport};
use crate::exact::{parse_rational, rational_to_string, Rational};
use crate::reference::{Bernstein, Reference, ReferenceSpec};
use crate::sim::{Scenario, ScenarioFile};
use crate::tube::{
    certify_start, check_failure, check_tube, initial_heading_width, tube_base, tube_rho,
    tube_scenario, ultimate, ScaleSearch, Start, TubeError, TubeFailure, TubeOutcome, TubeSettings,
    TubeState, TubeVerdict,
};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::Path;

/// The reference as exact control points.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceText {
    /// Start of the interval.
    pub t0: String,
    /// End of the interval.
    pub tf: String,
    /// Bernstein control points of x_d.
    pub x: Vec<String>,
    /// Bernstein control points of y_d.
    pub y: Vec<String>,
}

/// The scenario file a tube is about, as text: every number of the loop the tube covers
/// (robot, bounds, σ(0) box, x0, gains, timing) is read from it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioText {
    /// The file's name as given (for messages; `examples/scenarios/sim{k}.toml` for `--sim k`).
    pub file: String,
    /// The file's TOML text, as read (docs/scenario-format.md).
    pub toml: String,
}

impl ScenarioText {
    /// The text of `file`.
    pub fn of(file: &ScenarioFile) -> Self {
        ScenarioText {
            file: file.file().display().to_string(),
            toml: file.text().to_owned(),
        }
    }

    /// The validated scenario file (an invalid text is a malformed certificate).
    pub fn parse(&self) -> Result<ScenarioFile, CertificateError> {
        ScenarioFile::from_toml(&self.toml, Path::new(&self.file)).map_err(malformed)
    }
}

/// The inputs of a tube certificate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TubeInputs {
    /// The scenario file (its certified configuration with its default observer gains,
    /// [`tube_base`]).
    pub scenario: ScenarioText,
    /// Where the robot starts.
    pub start: Start,
    /// The uncertainty scale S (exact).
    pub scale: String,
    /// The loop's heading-switch width (rad).
    pub heading_estimate_width: f64,
    /// The reference.
    pub reference: ReferenceText,
    /// The argument's constants.
    pub settings: TubeSettings,
}

/// What the document states beside the witnesses. Unknown fields are refused: every field of
/// a tube certificate is a claim the checker re-derives.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TubeDocument {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u64,
    /// `tube`.
    pub kind: String,
    /// The inputs.
    pub inputs: TubeInputs,
    /// SHA-256 of the canonical inputs.
    pub input_sha256: String,
    /// `certified` or `not_certified`.
    pub verdict: DocumentVerdict,
    /// S (exact).
    pub scale: String,
    /// With `--max-scale`: the largest certified S found (exact), or null when none (absent
    /// without `--max-scale`; null is read as `Some(None)`, not as absent).
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub certified_scale: Option<Option<String>>,
    /// With `--max-scale`: the smallest scale the bisection tried that the argument did not
    /// certify, and why (absent when the bracket's upper end certified, and without
    /// `--max-scale`). The checker re-runs the argument there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refused_scale: Option<RefusedScale>,
    /// ρ per grid time, per axis (m).
    pub rho: Vec<[f64; 2]>,
    /// ρ∞ per axis (m); zero when not certified.
    pub rho_ultimate: [f64; 2],
    /// The invariance margin (smallest relative slack of F(T) ⊆ T).
    pub margin: Option<f64>,
    /// A_0: the upper bound of the width of the loop's initial heading enclosure Θ_0 (rad),
    /// the start of the a priori width bound A_k (witness component `theta_width`).
    pub initial_heading_width: f64,
    /// Why the argument failed, when it did.
    pub failure: Option<FailureText>,
    /// The candidate tube T_0 … T_N (as far as the argument went).
    pub witnesses: Vec<TubeState>,
    /// Seal.
    pub document_sha256: String,
}

/// A field that is present, null or not (serde reads a null `Option<Option<_>>` as absent).
fn present<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Option<String>>, D::Error> {
    Option::<String>::deserialize(d).map(Some)
}

/// A scale the argument did not certify, and its failure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RefusedScale {
    /// S (exact).
    pub scale: String,
    /// The argument's failure at S.
    pub failure: FailureText,
}

/// A [`TubeFailure`] as written (the excess as a decimal string: it may be infinite).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FailureText {
    /// The inequality.
    pub inequality: crate::tube::Inequality,
    /// Grid time (s).
    pub t: f64,
    /// Axis, when per axis.
    pub axis: Option<usize>,
    /// The excess (`inf` when unbounded).
    pub excess: String,
    /// The failure in words.
    pub text: String,
}

impl From<&TubeFailure> for FailureText {
    fn from(f: &TubeFailure) -> Self {
        FailureText {
            inequality: f.inequality,
            t: f.t,
            axis: f.axis,
            excess: format!("{:?}", f.excess),
            text: f.to_string(),
        }
    }
}

fn reference_text(r: &Reference) -> ReferenceText {
    let (x, y) = r.position();
    let s = |b: &Bernstein| b.coeffs().iter().map(rational_to_string).collect();
    ReferenceText {
        t0: rational_to_string(x.t0()),
        tf: rational_to_string(x.tf()),
        x: s(x),
        y: s(y),
    }
}

/// The tube certificate of `outcome`, certified on [`tube_base`]`(file,
/// heading_estimate_width)` started as `start` ([`crate::tube::certify_start`]);
/// `search` for `--max-scale` (`certified_scale`, `refused_scale`). The file's text is pinned
/// in the inputs.
pub fn tube_certificate(
    file: &ScenarioFile,
    heading_estimate_width: f64,
    reference: &Reference,
    start: Start,
    outcome: &TubeOutcome,
    search: Option<&ScaleSearch>,
) -> Result<Value, TubeError> {
    let inputs = TubeInputs {
        scenario: ScenarioText::of(file),
        start,
        scale: rational_to_string(&outcome.scale),
        heading_estimate_width,
        reference: reference_text(reference),
        settings: outcome.settings.clone(),
    };
    let inputs_value =
        serde_json::to_value(&inputs).map_err(|e| TubeError::Bounds(e.to_string()))?;
    let (started, _, _) = inputs
        .started_loop()
        .map_err(|e| TubeError::Bounds(e.to_string()))?;
    let initial_heading_width = initial_heading_width(&started, &outcome.scale)?;
    let (rho, rho_ultimate, margin, failure) = match &outcome.verdict {
        TubeVerdict::Certified {
            margin,
            rho,
            rho_ultimate,
        } => (rho.clone(), *rho_ultimate, Some(*margin), None),
        TubeVerdict::Inconclusive { failure } => {
            (Vec::new(), [0.0; 2], None, Some(FailureText::from(failure)))
        }
    };
    let doc = TubeDocument {
        format: FORMAT.into(),
        version: VERSION,
        kind: "tube".into(),
        input_sha256: input_hash(&inputs_value),
        inputs,
        verdict: DocumentVerdict::of(outcome.certified()),
        scale: rational_to_string(&outcome.scale),
        certified_scale: search.map(|c| c.certified_scale.as_ref().map(rational_to_string)),
        refused_scale: search
            .and_then(|c| c.refused.as_ref())
            .map(|(q, f)| RefusedScale {
                scale: rational_to_string(q),
                failure: FailureText::from(f),
            }),
        rho,
        rho_ultimate,
        margin,
        initial_heading_width,
        failure,
        witnesses: outcome.tube.clone(),
        document_sha256: String::new(),
    };
    let mut v = serde_json::to_value(&doc).map_err(|e| TubeError::Bounds(e.to_string()))?;
    seal(&mut v);
    Ok(v)
}

fn malformed(what: impl std::fmt::Display) -> CertificateError {
    CertificateError::Malformed(what.to_string())
}

/// The reference of the inputs.
fn reference_of(t: &ReferenceText) -> Result<Reference, CertificateError> {
    let q = |s: &str| parse_rational(s).map_err(malformed);
    let qs = |v: &[String]| v.iter().map(|s| q(s)).collect::<Result<Vec<_>, _>>();
    let (t0, tf) = (q(&t.t0)?, q(&t.tf)?);
    let x = Bernstein::new(t0.clone(), tf.clone(), qs(&t.x)?).map_err(malformed)?;
    let y = Bernstein::new(t0, tf, qs(&t.y)?).map_err(malformed)?;
    Reference::new(x, y).map_err(malformed)
}

/// Whether `r` (the inputs' reference, the one the tube's σ_d is) is a curve of the pinned
/// text's `[reference]` problem: the same degree and interval [t₀, t_f], and σ_d, σ̇_d at t₀
/// and t_f exactly the text's `start` and `end` (a Bézier curve's end values and slopes are
/// those of its end control points). The loop the text describes tracks the design of that
/// problem; a curve of another problem (another start, end, degree or interval) is not its
/// reference. `Err` names the first that differs. That the control points are the solver's
/// design itself is not re-derived here (it needs the solver; `gtrack falsify --tube`
/// compares them with its own design).
fn reference_of_text(spec: &ReferenceSpec, r: &Reference) -> Result<(), String> {
    let (px, py) = r.position();
    if px.degree() != spec.degree || px.t0() != &spec.t0 || px.tf() != &spec.tf {
        return Err(format!(
            "degree {} on [{}, {}], the text's [reference] says degree {} on [{}, {}]",
            px.degree(),
            px.t0(),
            px.tf(),
            spec.degree,
            spec.t0,
            spec.tf
        ));
    }
    let (vx, vy) = r.velocity();
    let ends = [
        (
            "start position",
            [px.first(), py.first()],
            &spec.start.position,
        ),
        (
            "start velocity",
            [vx.first(), vy.first()],
            &spec.start.velocity,
        ),
        ("end position", [px.last(), py.last()], &spec.end.position),
        ("end velocity", [vx.last(), vy.last()], &spec.end.velocity),
    ];
    for (what, got, want) in ends {
        if got[0] != &want[0] || got[1] != &want[1] {
            return Err(format!(
                "{what} ({}, {}), the text's [reference] says ({}, {})",
                got[0], got[1], want[0], want[1]
            ));
        }
    }
    Ok(())
}

/// The claims of a certified document, re-derived from its witnesses: the invariance and its
/// margin (the stated one is the recomputed one, bit for bit), ρ, ρ∞, no failure and
/// `certified_scale`.
fn check_certified(
    rep: &mut VerifyReport,
    d: &TubeDocument,
    s: &Scenario,
    reference: &Reference,
    scale: &Rational,
) -> Result<(), CertificateError> {
    let set = &d.inputs.settings;
    let margin = check_tube(s, reference, scale, set, &d.witnesses).map_err(malformed)?;
    let (ok, detail) = match margin {
        Ok(m) => (
            m >= 0.0,
            format!("F(T_k) ⊆ T_(k+1) for all k, margin {m:.3e}"),
        ),
        Err(f) => (false, format!("fails: {f}")),
    };
    rep.push("invariance", ok, detail);
    let recomputed = margin.ok();
    rep.push(
        "margin",
        recomputed.is_some() && recomputed == d.margin,
        match recomputed {
            Some(m) => format!("recomputed {m:e} (stated {:?})", d.margin),
            None => "not recomputed: the invariance check fails".into(),
        },
    );
    let rho = tube_rho(s, reference, scale, set, &d.witnesses).map_err(malformed)?;
    rep.push("rho", rho == d.rho, "ρ_k = the witnesses' position bounds");
    let u = ultimate(&rho, s.h.to_f64(), set.ultimate_from);
    rep.push(
        "rho_ultimate",
        u == d.rho_ultimate,
        format!(
            "recomputed [{:.6}, {:.6}] over t ≥ {} s",
            u[0], u[1], set.ultimate_from
        ),
    );
    rep.push(
        "failure",
        d.failure.is_none(),
        "no failure beside certified",
    );
    if let Some(c) = &d.certified_scale {
        rep.push(
            "certified_scale",
            c.as_deref() == Some(d.scale.as_str()),
            "equals the certified S",
        );
    }
    Ok(())
}

/// The claims of a not-certified document: no tube (ρ, ρ∞ and the margin are what the writer
/// states for an inconclusive verdict: empty, zero, null), the failure re-derived from the
/// witnesses (inequality, time, axis, excess and text), and no certified S.
fn check_not_certified(
    rep: &mut VerifyReport,
    d: &TubeDocument,
    s: &Scenario,
    reference: &Reference,
    scale: &Rational,
) -> Result<(), CertificateError> {
    let no_tube = d.rho.is_empty() && d.rho_ultimate == [0.0; 2] && d.margin.is_none();
    rep.push(
        "no_tube",
        no_tube,
        "no ρ, ρ∞ or margin beside not_certified",
    );
    let derived =
        check_failure(s, reference, scale, &d.inputs.settings, &d.witnesses).map_err(malformed)?;
    let (ok, detail) = match (derived, &d.failure) {
        (Ok(f), Some(stated)) => (FailureText::from(&f) == *stated, format!("re-derived: {f}")),
        (Ok(f), None) => (false, format!("re-derived {f}, none stated")),
        (Err(why), _) => (false, format!("not re-derived: {why}")),
    };
    rep.push("failure", ok, detail);
    if let Some(c) = &d.certified_scale {
        rep.push(
            "certified_scale",
            c.is_none(),
            "null beside not_certified (`--max-scale` certified nothing)",
        );
    }
    Ok(())
}

/// `refused_scale`: a scale above the document's certified S (or, when nothing certified, at
/// least its S), at which the argument, re-run on the pinned loop, fails as stated. With the
/// certified tube at S this re-derives the claim that S is the largest certified scale at the
/// bisection's resolution (`proofs/tube.md` §7).
fn check_refused(
    rep: &mut VerifyReport,
    d: &TubeDocument,
    r: &RefusedScale,
) -> Result<(), CertificateError> {
    let q = parse_rational(&r.scale).map_err(malformed)?;
    let stated = parse_rational(&d.scale).map_err(malformed)?;
    let above = match d.verdict {
        DocumentVerdict::Certified => q > stated,
        _ => q >= stated,
    };
    if !above {
        rep.push(
            "refused_scale",
            false,
            format!("{} is not above the document's S = {}", r.scale, d.scale),
        );
        return Ok(());
    }
    let (base, reference, _) = d.inputs.base_loop()?;
    let settings = &d.inputs.settings;
    let o = certify_start(&base, &reference, d.inputs.start, &q, settings).map_err(malformed)?;
    let (ok, detail) = match &o.verdict {
        TubeVerdict::Inconclusive { failure } => (
            FailureText::from(failure) == r.failure,
            format!("re-run at S = {}: {failure}", r.scale),
        ),
        _ => (false, format!("re-run at S = {}: certified", r.scale)),
    };
    rep.push("refused_scale", ok, detail);
    Ok(())
}

/// Re-checks a tube certificate (see the module docs).
pub(crate) fn verify_tube(doc: &Value) -> Result<VerifyReport, CertificateError> {
    if doc["inputs"].get("simulation").is_some() && doc["inputs"].get("scenario").is_none() {
        return Err(malformed(
            "inputs.simulation: this TUBE.json was written before tube certificates pinned \
             their scenario file's text; re-create it with `gtrack tube`",
        ));
    }
    let d: TubeDocument = serde_json::from_value(doc.clone()).map_err(malformed)?;
    let mut rep = VerifyReport {
        checks: Vec::new(),
        stated: Some(d.verdict),
    };
    let inputs_value = serde_json::to_value(&d.inputs).map_err(malformed)?;
    let hash = input_hash(&inputs_value);
    rep.push(
        "input_sha256",
        hash == d.input_sha256,
        format!("recomputed {hash}"),
    );
    let (s, reference, scale) = d.inputs.started_loop()?;
    let spec = d.inputs.scenario.parse()?;
    let (ok, detail) = match reference_of_text(spec.reference_spec(), &reference) {
        Ok(()) => (
            true,
            "the text's [reference] problem: degree, interval, ends".into(),
        ),
        Err(why) => (false, why),
    };
    rep.push("reference", ok, detail);
    rep.push(
        "scale",
        d.scale == d.inputs.scale,
        format!("inputs say {}", d.inputs.scale),
    );
    let set = &d.inputs.settings;
    match set.check_sound(s.horizon) {
        Ok(()) => rep.push("settings", true, "allowances at least the documented ones"),
        Err(why) => rep.push("settings", false, why),
    }
    let a0 = initial_heading_width(&s, &scale).map_err(malformed)?;
    rep.push(
        "initial_heading_width",
        a0 == d.initial_heading_width,
        format!("recomputed A_0 = {a0:.6e} rad (the loop's Θ_0)"),
    );
    if d.verdict == DocumentVerdict::Certified {
        check_certified(&mut rep, &d, &s, &reference, &scale)?;
    } else {
        check_not_certified(&mut rep, &d, &s, &reference, &scale)?;
    }
    if let Some(r) = &d.refused_scale {
        check_refused(&mut rep, &d, r)?;
    }
    let seal = document_hash(doc);
    rep.push(
        "document_sha256",
        d.document_sha256 == seal,
        format!("recomputed {seal}"),
    );
    Ok(rep)
}

impl TubeInputs {
    /// The loop before its start ([`tube_base`] of the pinned scenario text), the reference
    /// and the scale.
    fn base_loop(&self) -> Result<(Scenario, Reference, Rational), CertificateError> {
        let scale = parse_rational(&self.scale).map_err(malformed)?;
        let reference = reference_of(&self.reference)?;
        let base =
            tube_base(&self.scenario.parse()?, self.heading_estimate_width).map_err(malformed)?;
        Ok((base, reference, scale))
    }

    /// The loop these inputs describe, as the checker rebuilds it: the scenario file's
    /// certified configuration with the heading switch ([`tube_base`]), started as `start` at `scale` (σ(0) box and x0,
    /// [`tube_scenario`]), its uncertainty bounds multiplied by the scale, and the reference.
    /// A campaign held against the tube must run this loop (`gtrack falsify --tube`).
    pub fn covered_loop(&self) -> Result<(Scenario, Reference), CertificateError> {
        let (mut s, reference, scale) = self.started_loop()?;
        s.bounds = s.bounds.scaled(&scale).map_err(malformed)?;
        Ok((s, reference))
    }

    /// The started scenario (bounds not yet scaled: the argument scales them), the reference
    /// and the scale: what [`verify_tube`] re-checks the claims on.
    fn started_loop(&self) -> Result<(Scenario, Reference, Rational), CertificateError> {
        let (base, reference, scale) = self.base_loop()?;
        let s = tube_scenario(&base, &reference, self.start, &scale).map_err(malformed)?;
        Ok((s, reference, scale))
    }
}

//! Versioned JSON certificates and their independent re-verification (DESIGN.md §6).
//!
//! A certificate holds the inputs as exact strings, every witness (G, R, E, v, Routh column,
//! initial box, widths), the claims with their verdicts, and the SHA-256 of the canonical input
//! JSON. [`verify`] re-derives every claim from the inputs and witnesses alone in the exact layer
//! (the sampled-data width in the interval layer), independent of any solver, and rejects any
//! number that does not check.

use crate::exact::{
    char_poly, check_hurwitz_witness, metzler, parse_rational, rational_to_decimal,
    rational_to_string, routh_hurwitz_poly, ExactError, RMat, Rational,
};
use crate::lmi::{derived_gamma, infeasible_for_every_p, verify_exact, LmiClaim};
use crate::observer::hull::{check_hull_certificate, HullCertificate, HullSpec};
use crate::observer::{
    certify, initial_z_box, lmi_problem, observability_matrix, pole_polynomial, rank, width_input,
    Certification, Design, GammaChoice, LmiSection, ObserverSpec, Pole, RBox, StructureChoice,
};
use crate::verdict::{Verdict, VerdictLabel};
use serde::Serialize;
use serde_json::{json, Map, Value};
use sha2::{Digest, Sha256};

/// Format tag of gtrack certificates.
pub const FORMAT: &str = "gtrack.certificate";
/// Current certificate version.
pub const VERSION: u64 = 1;

/// Why a certificate could not be read (as opposed to a claim that fails to check).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CertificateError {
    /// Not JSON, or a field is missing or of the wrong type.
    #[error("malformed certificate: {0}")]
    Malformed(String),
    /// Not a gtrack certificate of a known version.
    #[error("unsupported certificate: {0}")]
    Unsupported(String),
    /// Stored numbers that do not fit together (a shape mismatch in an exact identity).
    #[error("malformed certificate")]
    Exact(#[source] ExactError),
}

/// The top-level verdict of a certificate document (`"verdict"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum DocumentVerdict {
    /// `certified`: every claim of the document is certified.
    Certified,
    /// `not_certified`: some claim is not.
    NotCertified,
}

impl DocumentVerdict {
    /// `Certified` exactly when `all_certified`.
    pub fn of(all_certified: bool) -> Self {
        if all_certified {
            DocumentVerdict::Certified
        } else {
            DocumentVerdict::NotCertified
        }
    }

    /// The name as written in certificates.
    pub fn as_str(self) -> &'static str {
        match self {
            DocumentVerdict::Certified => "certified",
            DocumentVerdict::NotCertified => "not_certified",
        }
    }

    /// The verdict of a name; `None` for anything but `certified` and `not_certified`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "certified" => Some(DocumentVerdict::Certified),
            "not_certified" => Some(DocumentVerdict::NotCertified),
            _ => None,
        }
    }
}

impl std::fmt::Display for DocumentVerdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.as_str())
    }
}

/// Whether one re-verification check passed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum CheckOutcome {
    /// The stored number or verdict is the re-derived one.
    Passed,
    /// It is not (or a stored witness does not fit the identity it must satisfy).
    Failed,
}

/// One check of a re-verification: what was checked, whether it passed, and what was compared.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Check {
    /// What was checked, e.g. `input_sha256`, `E_hurwitz`, `claims`.
    pub name: &'static str,
    /// Passed or failed.
    pub outcome: CheckOutcome,
    /// What was compared (the identity, or the stored and re-derived values).
    pub detail: String,
}

impl Check {
    /// `true` when the check passed.
    pub fn passed(&self) -> bool {
        self.outcome == CheckOutcome::Passed
    }
}

/// What a re-verification concludes about a document.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Conclusion {
    /// Every check passed and the document states `certified`.
    Verified,
    /// Every check passed, and the document (consistently) states `not_certified`.
    ConsistentNotCertified,
    /// Some check failed.
    Rejected,
}

/// The outcome of re-verifying a certificate.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VerifyReport {
    /// One line per check, in the order they ran.
    pub checks: Vec<Check>,
    /// The document's top-level verdict as stated, when it is a known one.
    pub stated: Option<DocumentVerdict>,
}

impl VerifyReport {
    /// `true` when every check passed.
    pub fn ok(&self) -> bool {
        !self.checks.is_empty() && self.checks.iter().all(Check::passed)
    }

    /// Verified, consistent but not certified, or rejected.
    pub fn conclusion(&self) -> Conclusion {
        match (self.ok(), self.stated) {
            (true, Some(DocumentVerdict::Certified)) => Conclusion::Verified,
            (true, _) => Conclusion::ConsistentNotCertified,
            (false, _) => Conclusion::Rejected,
        }
    }

    fn push(&mut self, name: &'static str, passed: bool, detail: impl Into<String>) {
        self.checks.push(Check {
            name,
            outcome: if passed {
                CheckOutcome::Passed
            } else {
                CheckOutcome::Failed
            },
            detail: detail.into(),
        });
    }
}

fn mat_json(m: &RMat) -> Value {
    json!(m.to_strings())
}

fn vec_json(v: &[Rational]) -> Value {
    json!(v.iter().map(rational_to_string).collect::<Vec<_>>())
}

fn box_json(b: &RBox) -> Value {
    json!({ "lower": vec_json(&b.lower), "upper": vec_json(&b.upper) })
}

/// The sampled-data width bound as written in certificates (`{:e}` of each f64), or null.
fn sampled_json(w: Option<&Vec<f64>>) -> Value {
    match w {
        Some(w) => json!(w.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>()),
        None => Value::Null,
    }
}

/// `serde_json::to_value` of a certificate part built only from strings, integers, sequences,
/// structs and unit enums (an [`LmiClaim`], a reference certificate).
fn part_json<T: Serialize>(part: &T) -> Value {
    serde_json::to_value(part).expect(
        "serde_json::to_value fails only on non-string map keys or a failing custom Serialize; \
         certificate parts have neither",
    )
}

/// The canonical input object of a spec (sorted keys, exact strings).
pub fn inputs_json(spec: &ObserverSpec) -> Value {
    let mut bounds = Map::new();
    bounds.insert("disturbance".into(), box_json(&spec.disturbance));
    bounds.insert("noise".into(), box_json(&spec.noise));
    bounds.insert("initial".into(), box_json(&spec.initial));
    if let Some(r) = &spec.rate {
        bounds.insert("rate".into(), box_json(r));
    }
    if let Some(i) = &spec.input {
        bounds.insert("input".into(), box_json(i));
    }
    let mut o = Map::new();
    o.insert("A".into(), mat_json(&spec.a));
    o.insert("B".into(), mat_json(&spec.b));
    o.insert("C".into(), mat_json(&spec.c));
    if let Some(l) = &spec.l {
        o.insert("L".into(), mat_json(l));
    }
    if let Some(p) = &spec.poles {
        o.insert(
            "poles".into(),
            json!(p.iter().map(Pole::to_string).collect::<Vec<_>>()),
        );
    }
    if let Some(g) = &spec.g {
        o.insert("G".into(), mat_json(g));
    }
    o.insert(
        "sample_period".into(),
        json!(rational_to_string(&spec.sample_period)),
    );
    o.insert("bounds".into(), Value::Object(bounds));
    if let Some(l) = &spec.lmi {
        o.insert("lmi".into(), lmi_inputs_json(l));
    }
    Value::Object(o)
}

/// The `[lmi]` table of the inputs.
fn lmi_inputs_json(l: &LmiSection) -> Value {
    let mut m = Map::new();
    if let Some(d) = &l.delta {
        m.insert("delta".into(), json!(rational_to_string(d)));
    }
    m.insert(
        "gamma".into(),
        match &l.gamma {
            GammaChoice::Derived => json!("derived"),
            GammaChoice::Given(g) => json!(rational_to_string(g)),
        },
    );
    if let Some(q) = &l.q {
        m.insert("Q".into(), mat_json(q));
    }
    if let Some(p) = &l.p {
        m.insert("P".into(), mat_json(p));
    }
    m.insert("structure".into(), json!(l.structure.as_str()));
    Value::Object(m)
}

/// SHA-256 (hex) of the canonical serialization of `inputs` (compact JSON, sorted keys).
pub fn input_hash(inputs: &Value) -> String {
    // `Value`'s `Display` is its compact serialization, which cannot fail.
    let digest = Sha256::digest(inputs.to_string().as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

fn claims_json(c: &Certification) -> Value {
    json!(c
        .claims
        .iter()
        .map(|c| json!({
            "name": c.name.as_str(),
            "verdict": c.verdict.to_string(),
            "detail": c.detail.to_string(),
        }))
        .collect::<Vec<_>>())
}

fn witnesses_json(d: &Design) -> Value {
    json!({
        "L": mat_json(&d.l),
        "G": mat_json(&d.g),
        "G_source": format!("{:?}", d.g_source),
        "R": mat_json(&d.r),
        "E": mat_json(&d.e),
        "GL": mat_json(&d.gl),
        "GB": mat_json(&d.gb),
        "hurwitz_v": vec_json(&d.hurwitz_v),
        "Z0": box_json(&d.z0),
        "width_Z": vec_json(&d.width_z),
        "width_sigma": vec_json(&d.width_sigma),
        "sampled_width_sigma": sampled_json(d.sampled_width_sigma.as_ref()),
    })
}

/// Builds the certificate document for a spec and its certification.
pub fn observer_certificate(spec: &ObserverSpec, cert: &Certification) -> Value {
    let inputs = inputs_json(spec);
    let mut doc = Map::new();
    doc.insert("format".into(), json!(FORMAT));
    doc.insert("version".into(), json!(VERSION));
    doc.insert("kind".into(), json!("observer"));
    doc.insert("input_sha256".into(), json!(input_hash(&inputs)));
    doc.insert("inputs".into(), inputs);
    doc.insert("claims".into(), claims_json(cert));
    if let Some(h) = &cert.hull {
        doc.insert("error_hull".into(), part_json(&h.certificate()));
    }
    if let Some(d) = &cert.design {
        doc.insert("witnesses".into(), witnesses_json(d));
    }
    if cert.design.is_some() || cert.hull.is_some() {
        let metzler = cert.design.as_ref();
        doc.insert(
            "ultimate_width".into(),
            json!({
                "Z": metzler.map(|d| vec_json(&d.width_z)),
                "sigma": metzler.map(|d| vec_json(&d.width_sigma)),
                "sigma_decimal": metzler.map(|d| sigma_decimals(&d.width_sigma)),
                "sampled_sigma_upper": sampled_json(cert.sampled_sigma_upper().as_ref()),
            }),
        );
    }
    if let Some(rec) = &cert.lmi {
        doc.insert(
            "lmi".into(),
            json!({
                "gamma": rational_to_string(&rec.gamma),
                "claim": rec.witness.as_ref().map(part_json),
            }),
        );
    }
    doc.insert(
        "verdict".into(),
        json!(DocumentVerdict::of(cert.all_certified()).as_str()),
    );
    Value::Object(doc)
}

/// The σ widths as 12-digit decimals (the human-readable summary of the exact widths).
fn sigma_decimals(w: &[Rational]) -> Value {
    json!(w
        .iter()
        .map(|q| rational_to_decimal(q, 12))
        .collect::<Vec<_>>())
}

// ---------------------------------------------------------------------------------------------
// Re-verification

fn get<'a>(v: &'a Value, key: &str) -> Result<&'a Value, CertificateError> {
    v.get(key)
        .ok_or_else(|| CertificateError::Malformed(format!("missing `{key}`")))
}

/// A string field (missing or not a string is malformed).
fn get_str<'a>(v: &'a Value, key: &str) -> Result<&'a str, CertificateError> {
    get(v, key)?
        .as_str()
        .ok_or_else(|| CertificateError::Malformed(format!("`{key}`: expected a string")))
}

/// An optional field: absent and `null` both mean "none".
fn opt<'a>(v: &'a Value, key: &str) -> Option<&'a Value> {
    match v.get(key) {
        None | Some(Value::Null) => None,
        Some(x) => Some(x),
    }
}

/// A field that may be absent: absent is read as `null` (no value), like an explicit null.
fn field_or_null<'a>(v: &'a Value, key: &str) -> &'a Value {
    static NULL: Value = Value::Null;
    v.get(key).unwrap_or(&NULL)
}

fn rat(v: &Value, what: &str) -> Result<Rational, CertificateError> {
    let s = v
        .as_str()
        .ok_or_else(|| CertificateError::Malformed(format!("{what}: expected a string")))?;
    parse_rational(s).map_err(|e| CertificateError::Malformed(format!("{what}: {e}")))
}

fn rvec(v: &Value, what: &str) -> Result<Vec<Rational>, CertificateError> {
    v.as_array()
        .ok_or_else(|| CertificateError::Malformed(format!("{what}: expected an array")))?
        .iter()
        .enumerate()
        .map(|(i, x)| rat(x, &format!("{what}[{i}]")))
        .collect()
}

fn rmat(v: &Value, what: &str) -> Result<RMat, CertificateError> {
    let rows = v
        .as_array()
        .ok_or_else(|| CertificateError::Malformed(format!("{what}: expected rows")))?;
    let rows: Result<Vec<Vec<Rational>>, _> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| rvec(r, &format!("{what}[{i}]")))
        .collect();
    RMat::from_rows(rows?).map_err(|e| CertificateError::Malformed(format!("{what}: {e}")))
}

fn rbox(v: &Value, what: &str) -> Result<RBox, CertificateError> {
    let lo = rvec(get(v, "lower")?, &format!("{what}.lower"))?;
    let hi = rvec(get(v, "upper")?, &format!("{what}.upper"))?;
    RBox::new(lo, hi).ok_or_else(|| {
        CertificateError::Malformed(format!("{what}: lower > upper or length mismatch"))
    })
}

/// The `poles` of a certificate's inputs (strings `re` or `re±imi`, closed under conjugation).
fn poles_of(v: &Value) -> Result<Vec<Pole>, CertificateError> {
    let strings = v
        .as_array()
        .ok_or_else(|| CertificateError::Malformed("poles: expected an array".into()))?;
    let poles = strings
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let s = x.as_str().ok_or_else(|| {
                CertificateError::Malformed(format!("poles[{i}]: expected a string"))
            })?;
            Pole::parse(s).map_err(|e| CertificateError::Malformed(format!("poles[{i}]: {e}")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    pole_polynomial(&poles).map_err(|e| CertificateError::Malformed(format!("poles: {e}")))?;
    Ok(poles)
}

/// Rebuilds the spec from a certificate's `inputs`.
pub fn spec_from_inputs(inputs: &Value) -> Result<ObserverSpec, CertificateError> {
    let bounds = get(inputs, "bounds")?;
    let opt_box = |k: &str| opt(bounds, k).map(|v| rbox(v, k)).transpose();
    let opt_mat = |k: &str| opt(inputs, k).map(|v| rmat(v, k)).transpose();
    Ok(ObserverSpec {
        a: rmat(get(inputs, "A")?, "A")?,
        b: rmat(get(inputs, "B")?, "B")?,
        c: rmat(get(inputs, "C")?, "C")?,
        l: opt_mat("L")?,
        poles: opt(inputs, "poles").map(poles_of).transpose()?,
        g: opt_mat("G")?,
        sample_period: rat(get(inputs, "sample_period")?, "sample_period")?,
        disturbance: rbox(get(bounds, "disturbance")?, "disturbance")?,
        noise: rbox(get(bounds, "noise")?, "noise")?,
        initial: rbox(get(bounds, "initial")?, "initial")?,
        input: opt_box("input")?,
        rate: opt_box("rate")?,
        lmi: opt(inputs, "lmi").map(lmi_from_inputs).transpose()?,
    })
}

/// The `[lmi]` table of the inputs (γ and the structure are always written).
fn lmi_from_inputs(l: &Value) -> Result<LmiSection, CertificateError> {
    let delta = opt(l, "delta").map(|d| rat(d, "lmi.delta")).transpose()?;
    let gamma = match get(l, "gamma")? {
        Value::String(g) if g == "derived" => GammaChoice::Derived,
        g => GammaChoice::Given(rat(g, "lmi.gamma")?),
    };
    let q = opt(l, "Q").map(|q| rmat(q, "lmi.Q")).transpose()?;
    let p = opt(l, "P").map(|p| rmat(p, "lmi.P")).transpose()?;
    let name = get_str(l, "structure")?;
    let structure = StructureChoice::from_name(name).ok_or_else(|| {
        CertificateError::Malformed(format!(
            "lmi.structure: \"{name}\" is not full, block or diagonal"
        ))
    })?;
    Ok(LmiSection {
        delta,
        gamma,
        q,
        p,
        structure,
    })
}

/// Re-verifies a certificate (observer or reference) from its inputs and witnesses alone.
///
/// Every stored witness is checked against the defining identity in exact arithmetic
/// (G·R = I, E = G(A − LC)R, E Metzler, v > 0 with Ev < 0, (−E)·W_Z = |GB|w_Δ + |GL|w_η,
/// W_σ = |R|·W_Z, …), each stored claim verdict must equal the re-derived one, and the top-level
/// verdict must equal "all claims certified". A malformed document is an error; a wrong number
/// is a failed check.
pub fn verify(doc: &Value) -> Result<VerifyReport, CertificateError> {
    if doc.get("format").and_then(Value::as_str) != Some(FORMAT) {
        return Err(CertificateError::Unsupported(
            "format is not gtrack.certificate".into(),
        ));
    }
    if doc.get("version").and_then(Value::as_u64) != Some(VERSION) {
        return Err(CertificateError::Unsupported(format!(
            "version must be {VERSION}"
        )));
    }
    if doc.get("kind").and_then(Value::as_str) == Some("reference") {
        verify_reference(doc)
    } else {
        verify_observer(doc)
    }
}

fn verify_observer(doc: &Value) -> Result<VerifyReport, CertificateError> {
    let mut rep = VerifyReport::default();
    let inputs = get(doc, "inputs")?;
    let stored_hash = get_str(doc, "input_sha256")?;
    let hash = input_hash(inputs);
    rep.push(
        "input_sha256",
        hash == stored_hash,
        format!("recomputed {hash}"),
    );
    let spec = spec_from_inputs(inputs)?;
    // Claims: the stored verdicts must be exactly those re-derived from the inputs. The LMI is
    // re-derived from its stored exact claim, never by calling the solver again.
    let mut spec_no_lmi = spec.clone();
    spec_no_lmi.lmi = None;
    let recert = certify(&spec_no_lmi);
    let mut derived: Vec<(String, String)> = recert
        .claims
        .iter()
        .map(|c| (c.name.as_str().to_owned(), c.verdict.to_string()))
        .collect();
    let mut all_certified = recert.all_certified();
    if let (Some(sec), Some(d)) = (&spec.lmi, &recert.design) {
        let label = recheck_lmi(doc, sec, d, &spec, &mut rep)?;
        derived.push(("lmi".to_owned(), label.to_string()));
        all_certified &= label == VerdictLabel::Certified;
    } else if spec.lmi.is_some() && recert.design.is_none() && recert.hull.is_some() {
        // As `certify` records it: an LMI asked for on a gain without a Metzler design.
        derived.push(("lmi".to_owned(), VerdictLabel::NotAvailable.to_string()));
    }
    claims_check(doc, &derived, &mut rep)?;
    verdict_check(doc, DocumentVerdict::of(all_certified), &mut rep)?;
    hull_record_check(doc, &spec, recert.hull.is_some(), &mut rep)?;
    match doc.get("witnesses") {
        Some(w) => witness_section_checks(doc, &spec, w, recert.design.as_ref(), &mut rep)?,
        None => rep.push(
            "witnesses",
            recert.design.is_none(),
            "no Metzler witnesses: acceptable only when the Metzler claims do not hold or do not apply",
        ),
    }
    ultimate_width_check(doc, &recert, &mut rep);
    Ok(rep)
}

/// The stored error-hull record, re-checked by the interval layer from the inputs and the
/// record alone (`observer::hull::check_hull_certificate`: no solver); present exactly when the
/// error-hull claim holds.
fn hull_record_check(
    doc: &Value,
    spec: &ObserverSpec,
    hull_certified: bool,
    rep: &mut VerifyReport,
) -> Result<(), CertificateError> {
    let Some(record) = doc.get("error_hull") else {
        rep.push(
            "error_hull",
            !hull_certified,
            "no error-hull record: acceptable only when the error-hull claim does not hold",
        );
        return Ok(());
    };
    let record: HullCertificate = serde_json::from_value(record.clone())
        .map_err(|e| CertificateError::Malformed(format!("error_hull: {e}")))?;
    let verdict = match spec.l.as_ref() {
        Some(_) => HullSpec::from_observer_spec(spec)
            .map(|hs| check_hull_certificate(&hs, &record))
            .map_err(|e| e.to_string()),
        None => placed_hull_spec(spec).map(|hs| check_hull_certificate(&hs, &record)),
    };
    let (ok, detail) = match verdict {
        Ok(Verdict::Certified(_)) => (true, "re-checked in the interval layer".to_string()),
        Ok(Verdict::Refuted(r)) => (false, format!("refuted: {r:?}")),
        Ok(Verdict::Inconclusive { reason }) => (false, format!("not certified: {reason}")),
        Err(e) => (false, e),
    };
    rep.push("error_hull", ok, detail);
    Ok(())
}

/// The hull inputs of a spec whose gain is given by poles (placed exactly, as `certify` does).
fn placed_hull_spec(spec: &ObserverSpec) -> Result<HullSpec, String> {
    let poles = spec.poles.as_ref().ok_or("neither L nor poles")?;
    let l = crate::observer::place_poles(&spec.a, &spec.c, poles).map_err(|e| e.to_string())?;
    let mut s = spec.clone();
    s.l = Some(l);
    HullSpec::from_observer_spec(&s).map_err(|e| e.to_string())
}

/// The stored `ultimate_width` section equals the one re-derived.
fn ultimate_width_check(doc: &Value, recert: &Certification, rep: &mut VerifyReport) {
    let want = sampled_json(recert.sampled_sigma_upper().as_ref());
    let stored = doc
        .get("ultimate_width")
        .map(|u| field_or_null(u, "sampled_sigma_upper").clone())
        .unwrap_or(Value::Null);
    rep.push(
        "sampled_sigma_upper",
        stored == want,
        "the envelope's ultimate width bound (error hull ∩ Metzler), re-derived",
    );
}

/// The stored (name, verdict) list must equal the re-derived one.
fn claims_check(
    doc: &Value,
    derived: &[(String, String)],
    rep: &mut VerifyReport,
) -> Result<(), CertificateError> {
    let stored = get(doc, "claims")?
        .as_array()
        .ok_or_else(|| CertificateError::Malformed("claims: expected an array".into()))?
        .iter()
        .map(|c| {
            Ok((
                get_str(c, "name")?.to_owned(),
                get_str(c, "verdict")?.to_owned(),
            ))
        })
        .collect::<Result<Vec<_>, CertificateError>>()?;
    let same = stored == derived;
    rep.push(
        "claims",
        same,
        if same {
            "every stored verdict re-derived".to_string()
        } else {
            format!("stored {stored:?}, re-derived {derived:?}")
        },
    );
    Ok(())
}

/// The stored top-level verdict must be the re-derived one (recorded in the report as stated).
fn verdict_check(
    doc: &Value,
    want: DocumentVerdict,
    rep: &mut VerifyReport,
) -> Result<(), CertificateError> {
    let top = get_str(doc, "verdict")?;
    rep.stated = DocumentVerdict::from_name(top);
    rep.push(
        "verdict",
        top == want.as_str(),
        format!("stored {top}, re-derived {want}"),
    );
    Ok(())
}

/// The witnesses, the summary widths and the sampled-data bound.
fn witness_section_checks(
    doc: &Value,
    spec: &ObserverSpec,
    w: &Value,
    design: Option<&Design>,
    rep: &mut VerifyReport,
) -> Result<(), CertificateError> {
    check_witnesses(spec, w, rep)?;
    if let Some(u) = doc.get("ultimate_width") {
        let decimals = sigma_decimals(&rvec(get(w, "width_sigma")?, "witnesses.width_sigma")?);
        rep.push(
            "ultimate_width",
            u.get("Z") == w.get("width_Z")
                && u.get("sigma") == w.get("width_sigma")
                && u.get("sigma_decimal") == Some(&decimals),
            "summary widths equal the witnesses",
        );
    }
    // The sampled-data bound is an interval-layer computation: recompute and compare.
    if let Some(d) = design {
        rep.push(
            "sampled_width_sigma",
            *field_or_null(w, "sampled_width_sigma")
                == sampled_json(d.sampled_width_sigma.as_ref()),
            "re-derived in the interval layer",
        );
    }
    Ok(())
}

/// The stored witnesses of an observer certificate, parsed.
struct Witnesses {
    l: RMat,
    g: RMat,
    r: RMat,
    e: RMat,
    gl: RMat,
    gb: RMat,
    v: Vec<Rational>,
    z0: RBox,
    width_z: Vec<Rational>,
    width_sigma: Vec<Rational>,
}

fn read_witnesses(w: &Value) -> Result<Witnesses, CertificateError> {
    Ok(Witnesses {
        l: rmat(get(w, "L")?, "witnesses.L")?,
        g: rmat(get(w, "G")?, "witnesses.G")?,
        r: rmat(get(w, "R")?, "witnesses.R")?,
        e: rmat(get(w, "E")?, "witnesses.E")?,
        gl: rmat(get(w, "GL")?, "witnesses.GL")?,
        gb: rmat(get(w, "GB")?, "witnesses.GB")?,
        v: rvec(get(w, "hurwitz_v")?, "witnesses.hurwitz_v")?,
        z0: rbox(get(w, "Z0")?, "witnesses.Z0")?,
        width_z: rvec(get(w, "width_Z")?, "witnesses.width_Z")?,
        width_sigma: rvec(get(w, "width_sigma")?, "witnesses.width_sigma")?,
    })
}

/// Whether an identity between stored numbers holds. A stored witness whose shape does not fit
/// the identity (an exact-layer error) fails it: it is a wrong number, not a malformed file.
fn holds(identity: Result<bool, ExactError>) -> bool {
    matches!(identity, Ok(true))
}

fn check_witnesses(
    spec: &ObserverSpec,
    w: &Value,
    rep: &mut VerifyReport,
) -> Result<(), CertificateError> {
    let wt = read_witnesses(w)?;
    gain_and_transform_checks(spec, &wt, rep);
    let h = spec
        .a
        .sub(&wt.l.mul(&spec.c).map_err(CertificateError::Exact)?)
        .map_err(CertificateError::Exact)?;
    rep.push(
        "E",
        holds(wt.g.mul(&h).and_then(|x| x.mul(&wt.r)).map(|x| x == wt.e)),
        "E = G(A − LC)R exactly",
    );
    rep.push(
        "GL",
        holds(wt.g.mul(&wt.l).map(|x| x == wt.gl)),
        "GL exactly",
    );
    rep.push(
        "GB",
        holds(wt.g.mul(&spec.b).map(|x| x == wt.gb)),
        "GB exactly",
    );
    stability_checks(spec, &wt, &h, rep)?;
    width_checks(spec, &wt, rep)
}

/// L (given, or placing the given poles exactly), G (given) and R = G⁻¹.
fn gain_and_transform_checks(spec: &ObserverSpec, wt: &Witnesses, rep: &mut VerifyReport) {
    let l_ok = match (&spec.l, &spec.poles) {
        (Some(given), _) => *given == wt.l,
        (None, Some(poles)) => holds(
            wt.l.mul(&spec.c)
                .and_then(|lc| spec.a.sub(&lc))
                .and_then(|h| char_poly(&h))
                .map(|p| pole_polynomial(poles).is_ok_and(|q| q == p)),
        ),
        (None, None) => false,
    };
    rep.push(
        "L",
        l_ok,
        "given, or det(sI − (A − LC)) = ∏(s − pᵢ) exactly",
    );
    if let Some(given) = &spec.g {
        rep.push("G", *given == wt.g, "equals the given G");
    }
    let id = RMat::identity(spec.n());
    rep.push(
        "R",
        holds(wt.g.mul(&wt.r).map(|x| x == id)) && holds(wt.r.mul(&wt.g).map(|x| x == id)),
        "G·R = R·G = I exactly",
    );
}

/// E Metzler, the canonical Hurwitz witness, Routh–Hurwitz on A − LC, observability.
fn stability_checks(
    spec: &ObserverSpec,
    wt: &Witnesses,
    h: &RMat,
    rep: &mut VerifyReport,
) -> Result<(), CertificateError> {
    let e = &wt.e;
    rep.push(
        "E_metzler",
        holds(metzler(e).map(|v| v.is_certified())),
        "off-diagonals of E ≥ 0",
    );
    let hw = check_hurwitz_witness(e, &wt.v).map_err(CertificateError::Exact)?;
    // The canonical witness is v = (−E)⁻¹·1: any other number is a tampered certificate even if
    // it happens to be another valid witness.
    let canonical = holds(
        e.mul(&RMat::column(wt.v.clone()))
            .map(|ev| ev.as_slice().iter().all(|x| *x == -1)),
    );
    rep.push(
        "E_hurwitz",
        hw.is_ok() && canonical,
        match hw {
            Err(why) => why,
            Ok(()) if !canonical => "v is a witness but not the canonical (−E)⁻¹·1".into(),
            Ok(()) => "v = (−E)⁻¹·1 > 0 and E·v = −1 < 0 exactly".into(),
        },
    );
    rep.push(
        "A_minus_LC_hurwitz",
        holds(char_poly(h).map(|p| routh_hurwitz_poly(&p).is_certified())),
        "Routh–Hurwitz on det(sI − (A − LC))",
    );
    rep.push(
        "observable",
        holds(observability_matrix(&spec.a, &spec.c).map(|o| rank(&o) == spec.n())),
        "rank of the observability matrix = n",
    );
    Ok(())
}

/// The initial Z box and the exact widths.
fn width_checks(
    spec: &ObserverSpec,
    wt: &Witnesses,
    rep: &mut VerifyReport,
) -> Result<(), CertificateError> {
    rep.push(
        "Z0",
        holds(initial_z_box(&wt.g, &spec.initial).map(|b| b == wt.z0)),
        "Z(0) box = [G⁺σ̲ − G⁻σ̄, G⁺σ̄ − G⁻σ̲]",
    );
    let c = width_input(
        &wt.gb,
        &wt.gl,
        &spec.disturbance.widths(),
        &spec.noise.widths(),
    )
    .map_err(CertificateError::Exact)?;
    let wz_ok = wt.width_z.len() == spec.n()
        && holds(
            wt.e.neg()
                .mul(&RMat::column(wt.width_z.clone()))
                .map(|x| x.as_slice() == c.as_slice()),
        );
    rep.push("width_Z", wz_ok, "(−E)·W_Z = |GB|w_Δ + |GL|w_η exactly");
    let ws_ok = holds(
        wt.r.abs()
            .mul(&RMat::column(wt.width_z.clone()))
            .map(|x| x.as_slice() == wt.width_sigma.as_slice()),
    );
    rep.push("width_sigma", ws_ok, "W_σ = |R|·W_Z exactly");
    Ok(())
}

/// Re-derives the LMI verdict from the stored exact claim (certified) or by the exact
/// every-P refutation / exact check of a given P (not certified). No solver is called.
fn recheck_lmi(
    doc: &Value,
    sec: &LmiSection,
    d: &Design,
    spec: &ObserverSpec,
    rep: &mut VerifyReport,
) -> Result<VerdictLabel, CertificateError> {
    let c = width_input(
        &d.gb,
        &d.gl,
        &spec.disturbance.widths(),
        &spec.noise.widths(),
    )
    .map_err(CertificateError::Exact)?;
    let gamma = match &sec.gamma {
        GammaChoice::Given(g) => g.clone(),
        GammaChoice::Derived => derived_gamma(&c),
    };
    let lmi = get(doc, "lmi")?;
    let stored_gamma = rat(get(lmi, "gamma")?, "lmi.gamma")?;
    rep.push(
        "lmi_gamma",
        stored_gamma == gamma,
        "γ equals the given value or 2‖|GB|w_Δ + |GL|w_η‖² exactly",
    );
    match opt(lmi, "claim") {
        None => Ok(rederive_refutation(sec, d, &gamma)),
        Some(w) => recheck_stored_claim(w, sec, d, &gamma, rep),
    }
}

/// A not-certified LMI: refuted when the exact layer refutes it again (the given P fails, or
/// (41) is infeasible for every P), else inconclusive.
fn rederive_refutation(sec: &LmiSection, d: &Design, gamma: &Rational) -> VerdictLabel {
    let refuted = match (lmi_problem(&d.e, sec, gamma), &sec.p) {
        (Ok(pb), Some(p)) => matches!(verify_exact(&pb, p), Ok(Verdict::Refuted(_))),
        (Ok(pb), None) => matches!(infeasible_for_every_p(&pb), Ok(Some(_))),
        // The inputs do not make a problem: nothing is refuted.
        (Err(_), _) => false,
    };
    if refuted {
        VerdictLabel::Refuted
    } else {
        VerdictLabel::Inconclusive
    }
}

/// A certified LMI: the stored claim must be about the inputs' problem and re-check exactly.
fn recheck_stored_claim(
    w: &Value,
    sec: &LmiSection,
    d: &Design,
    gamma: &Rational,
    rep: &mut VerifyReport,
) -> Result<VerdictLabel, CertificateError> {
    let claim: LmiClaim = serde_json::from_value(w.clone())
        .map_err(|e| CertificateError::Malformed(format!("lmi.claim: {e}")))?;
    let problem = claim
        .problem()
        .map_err(|e| CertificateError::Malformed(format!("lmi.claim: {e}")))?;
    let q_ok = match &sec.q {
        Some(q) => problem.q() == q,
        None => *problem.q() == RMat::identity(2 * d.e.rows()),
    };
    let consistent = *problem.e() == d.e
        && problem.gamma() == gamma
        && sec.delta.as_ref().is_none_or(|dl| dl == problem.delta())
        && q_ok
        && problem.structure() == sec.structure.p_structure()
        && sec.p.as_ref().is_none_or(|p| claim.p == p.to_strings());
    rep.push(
        "lmi_inputs",
        consistent,
        "the claim's E, γ, δ, Q, structure and P match the inputs",
    );
    let ok = matches!(claim.recheck(), Ok(Verdict::Certified(_)));
    rep.push(
        "lmi_claim",
        ok,
        "P ≻ 0, N ≻ 0 and the margin re-proved by exact LDLᵀ, pivots equal",
    );
    Ok(if ok && consistent {
        VerdictLabel::Certified
    } else {
        VerdictLabel::Refuted
    })
}

/// Wraps a reference-trajectory certificate (Bézier (63)–(64), constraints (62)) in the common
/// versioned envelope.
pub fn reference_certificate(rc: &crate::reference::ReferenceCertificate) -> Value {
    let body = part_json(rc);
    json!({
        "format": FORMAT,
        "version": VERSION,
        "kind": "reference",
        "input_sha256": input_hash(&body),
        "certificate": body,
        "verdict": DocumentVerdict::of(rc.all_certified()).as_str(),
    })
}

fn verify_reference(doc: &Value) -> Result<VerifyReport, CertificateError> {
    let mut rep = VerifyReport::default();
    let body = get(doc, "certificate")?;
    let stored_hash = get_str(doc, "input_sha256")?;
    rep.push(
        "input_sha256",
        input_hash(body) == stored_hash,
        "hash of the certificate body",
    );
    let rc: crate::reference::ReferenceCertificate = serde_json::from_value(body.clone())
        .map_err(|e| CertificateError::Malformed(format!("certificate: {e}")))?;
    match rc.recheck() {
        Ok(sum) => rep.push(
            "reference",
            true,
            format!(
                "{} constraint claims re-certified, {} refutations re-verified, {} ranges",
                sum.certified, sum.refuted, sum.ranges
            ),
        ),
        Err(e) => rep.push("reference", false, e.to_string()),
    }
    verdict_check(doc, DocumentVerdict::of(rc.all_certified()), &mut rep)?;
    Ok(rep)
}

//! Versioned JSON certificates and their independent re-verification (DESIGN.md §6).
//!
//! A certificate holds the inputs as exact strings, every witness (G, R, E, v, Routh column,
//! initial box, widths), the claims with their verdicts, and the SHA-256 of the canonical input
//! JSON. [`verify`] re-derives every claim from the inputs and witnesses alone in the exact layer
//! (the sampled-data width in the interval layer), independent of any solver, and rejects any
//! number that does not check.

use crate::exact::{
    char_poly, check_hurwitz_witness, metzler, parse_rational, rational_to_decimal,
    rational_to_string, routh_hurwitz_poly, Poly, RMat, Rational,
};
use crate::observer::design::{
    initial_z_box, observability_matrix, rank, width_input, Certification, Design,
};
use crate::observer::{certify, GammaChoice, LmiSection, ObserverSpec, RBox};
use crate::verdict::{Verdict, VerdictLabel};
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
}

/// The outcome of re-verifying a certificate.
#[derive(Clone, Debug, PartialEq)]
pub struct VerifyReport {
    /// One line per check: (what, passed, detail).
    pub checks: Vec<(String, bool, String)>,
}

impl VerifyReport {
    /// `true` when every check passed.
    pub fn ok(&self) -> bool {
        !self.checks.is_empty() && self.checks.iter().all(|c| c.1)
    }

    fn push(&mut self, what: &str, ok: bool, detail: impl Into<String>) {
        self.checks.push((what.to_owned(), ok, detail.into()));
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
        o.insert("poles".into(), vec_json(p));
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
        m.insert("structure".into(), json!(l.structure));
        o.insert("lmi".into(), Value::Object(m));
    }
    Value::Object(o)
}

/// SHA-256 (hex) of the canonical serialization of `inputs`.
pub fn input_hash(inputs: &Value) -> String {
    let text = serde_json::to_string(inputs).unwrap_or_default();
    let digest = Sha256::digest(text.as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

fn claims_json(c: &Certification) -> Value {
    json!(c
        .claims
        .iter()
        .map(|c| json!({ "name": c.name, "verdict": c.verdict.to_string(), "detail": c.detail }))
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
        "sampled_width_sigma": d.sampled_width_sigma.as_ref().map(|w| json!(w.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>())),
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
    if let Some(d) = &cert.design {
        doc.insert("witnesses".into(), witnesses_json(d));
        doc.insert(
            "ultimate_width".into(),
            json!({
                "Z": vec_json(&d.width_z),
                "sigma": vec_json(&d.width_sigma),
                "sigma_decimal": d.width_sigma.iter().map(|q| rational_to_decimal(q, 12)).collect::<Vec<_>>(),
                "sampled_sigma_upper": d.sampled_width_sigma.as_ref().map(|w| json!(w.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>())),
            }),
        );
    }
    if let Some(rec) = &cert.lmi {
        doc.insert(
            "lmi".into(),
            json!({
                "gamma": rational_to_string(&rec.gamma),
                "claim": rec.witness.as_ref().map(|w| serde_json::to_value(w).unwrap_or(Value::Null)),
            }),
        );
    }
    doc.insert(
        "verdict".into(),
        json!(if cert.all_certified() {
            "certified"
        } else {
            "not_certified"
        }),
    );
    Value::Object(doc)
}

// ---------------------------------------------------------------------------------------------
// Re-verification

fn get<'a>(v: &'a Value, key: &str) -> Result<&'a Value, CertificateError> {
    v.get(key)
        .ok_or_else(|| CertificateError::Malformed(format!("missing `{key}`")))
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

/// Rebuilds the spec from a certificate's `inputs`.
pub fn spec_from_inputs(inputs: &Value) -> Result<ObserverSpec, CertificateError> {
    let bounds = get(inputs, "bounds")?;
    let opt_box = |k: &str| -> Result<Option<RBox>, CertificateError> {
        match bounds.get(k) {
            None | Some(Value::Null) => Ok(None),
            Some(v) => rbox(v, k).map(Some),
        }
    };
    let opt_mat = |k: &str| -> Result<Option<RMat>, CertificateError> {
        match inputs.get(k) {
            None | Some(Value::Null) => Ok(None),
            Some(v) => rmat(v, k).map(Some),
        }
    };
    Ok(ObserverSpec {
        a: rmat(get(inputs, "A")?, "A")?,
        b: rmat(get(inputs, "B")?, "B")?,
        c: rmat(get(inputs, "C")?, "C")?,
        l: opt_mat("L")?,
        poles: match inputs.get("poles") {
            None | Some(Value::Null) => None,
            Some(v) => Some(rvec(v, "poles")?),
        },
        g: opt_mat("G")?,
        sample_period: rat(get(inputs, "sample_period")?, "sample_period")?,
        disturbance: rbox(get(bounds, "disturbance")?, "disturbance")?,
        noise: rbox(get(bounds, "noise")?, "noise")?,
        initial: rbox(get(bounds, "initial")?, "initial")?,
        input: opt_box("input")?,
        rate: opt_box("rate")?,
        lmi: match inputs.get("lmi") {
            None | Some(Value::Null) => None,
            Some(l) => Some(LmiSection {
                delta: match l.get("delta") {
                    None | Some(Value::Null) => None,
                    Some(d) => Some(rat(d, "lmi.delta")?),
                },
                gamma: match l.get("gamma") {
                    Some(Value::String(g)) if g == "derived" => GammaChoice::Derived,
                    Some(g) => GammaChoice::Given(rat(g, "lmi.gamma")?),
                    None => GammaChoice::Derived,
                },
                q: match l.get("Q") {
                    None | Some(Value::Null) => None,
                    Some(q) => Some(rmat(q, "lmi.Q")?),
                },
                p: match l.get("P") {
                    None | Some(Value::Null) => None,
                    Some(p) => Some(rmat(p, "lmi.P")?),
                },
                structure: l
                    .get("structure")
                    .and_then(Value::as_str)
                    .unwrap_or("diagonal")
                    .to_owned(),
            }),
        },
    })
}

/// Re-verifies an observer certificate from its inputs and witnesses alone.
///
/// Every stored witness is checked against the defining identity in exact arithmetic
/// (G·R = I, E = G(A − LC)R, E Metzler, v > 0 with Ev < 0, (−E)·W_Z = |GB|w_Δ + |GL|w_η,
/// W_σ = |R|·W_Z, …), each stored claim verdict must equal the re-derived one, and the top-level
/// verdict must equal "all claims certified". A malformed document is an error; a wrong number
/// is a failed check.
pub fn verify(doc: &Value) -> Result<VerifyReport, CertificateError> {
    let mut rep = VerifyReport { checks: Vec::new() };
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
        return verify_reference(doc, rep);
    }
    let inputs = get(doc, "inputs")?;
    let stored_hash = get(doc, "input_sha256")?.as_str().unwrap_or_default();
    let hash = input_hash(inputs);
    rep.push(
        "input_sha256",
        hash == stored_hash,
        format!("recomputed {hash}"),
    );
    let spec = spec_from_inputs(inputs)?;
    // Claims: the stored verdicts must be exactly those re-derived from the inputs. The LMI is
    // re-derived from its stored exact claim below, never by calling the solver again.
    let mut spec_no_lmi = spec.clone();
    spec_no_lmi.lmi = None;
    let mut recert = certify(&spec_no_lmi);
    if let (Some(sec), Some(d)) = (&spec.lmi, &recert.design) {
        let label = recheck_lmi(doc, sec, d, &spec, &mut rep)?;
        recert.claims.push(crate::observer::Claim {
            name: "lmi".into(),
            verdict: label,
            detail: String::new(),
        });
    }
    let stored_claims = get(doc, "claims")?
        .as_array()
        .ok_or_else(|| CertificateError::Malformed("claims: expected an array".into()))?;
    let stored: Vec<(String, String)> = stored_claims
        .iter()
        .map(|c| {
            (
                c.get("name")
                    .and_then(Value::as_str)
                    .unwrap_or("?")
                    .to_owned(),
                c.get("verdict")
                    .and_then(Value::as_str)
                    .unwrap_or("?")
                    .to_owned(),
            )
        })
        .collect();
    let derived: Vec<(String, String)> = recert
        .claims
        .iter()
        .map(|c| (c.name.clone(), c.verdict.to_string()))
        .collect();
    rep.push(
        "claims",
        stored == derived,
        if stored == derived {
            "every stored verdict re-derived".to_string()
        } else {
            format!("stored {stored:?}, re-derived {derived:?}")
        },
    );
    let top = get(doc, "verdict")?.as_str().unwrap_or("?");
    let want = if recert.all_certified() {
        "certified"
    } else {
        "not_certified"
    };
    rep.push(
        "verdict",
        top == want,
        format!("stored {top}, re-derived {want}"),
    );
    if let Some(w) = doc.get("witnesses") {
        check_witnesses(&spec, w, &mut rep)?;
        if let Some(u) = doc.get("ultimate_width") {
            let decimals = rvec(get(w, "width_sigma")?, "witnesses.width_sigma")?
                .iter()
                .map(|q| json!(rational_to_decimal(q, 12)))
                .collect::<Vec<_>>();
            rep.push(
                "ultimate_width",
                u.get("Z") == w.get("width_Z")
                    && u.get("sigma") == w.get("width_sigma")
                    && u.get("sigma_decimal") == Some(&Value::Array(decimals))
                    && u.get("sampled_sigma_upper").unwrap_or(&Value::Null)
                        == w.get("sampled_width_sigma").unwrap_or(&Value::Null),
                "summary widths equal the witnesses",
            );
        }
        // The sampled-data bound is an interval-layer computation: recompute and compare.
        if let Some(d) = &recert.design {
            let stored = w.get("sampled_width_sigma").cloned().unwrap_or(Value::Null);
            let again = d
                .sampled_width_sigma
                .as_ref()
                .map(|w| json!(w.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>()))
                .unwrap_or(Value::Null);
            rep.push(
                "sampled_width_sigma",
                stored == again,
                "re-derived in the interval layer",
            );
        }
    } else {
        rep.push(
            "witnesses",
            !recert.all_certified(),
            "no witnesses: acceptable only for a not-certified document",
        );
    }
    Ok(rep)
}

fn check_witnesses(
    spec: &ObserverSpec,
    w: &Value,
    rep: &mut VerifyReport,
) -> Result<(), CertificateError> {
    let n = spec.n();
    let l = rmat(get(w, "L")?, "witnesses.L")?;
    let g = rmat(get(w, "G")?, "witnesses.G")?;
    let r = rmat(get(w, "R")?, "witnesses.R")?;
    let e = rmat(get(w, "E")?, "witnesses.E")?;
    let gl = rmat(get(w, "GL")?, "witnesses.GL")?;
    let gb = rmat(get(w, "GB")?, "witnesses.GB")?;
    let v = rvec(get(w, "hurwitz_v")?, "witnesses.hurwitz_v")?;
    let z0 = rbox(get(w, "Z0")?, "witnesses.Z0")?;
    let wz = rvec(get(w, "width_Z")?, "witnesses.width_Z")?;
    let ws = rvec(get(w, "width_sigma")?, "witnesses.width_sigma")?;
    let eq =
        |a: Result<RMat, crate::exact::ExactError>, b: &RMat| a.map(|a| a == *b).unwrap_or(false);
    // L: equal to the given one, or placing the given poles exactly.
    let l_ok = match (&spec.l, &spec.poles) {
        (Some(given), _) => *given == l,
        (None, Some(poles)) => {
            spec.a
                .sub(&l.mul(&spec.c).unwrap_or_else(|_| RMat::zeros(0, 0)))
                .ok()
                .and_then(|h| char_poly(&h).ok())
                == Some(Poly::from_roots(poles))
        }
        _ => false,
    };
    rep.push(
        "L",
        l_ok,
        "given, or det(sI − (A − LC)) = ∏(s − pᵢ) exactly",
    );
    if let Some(given) = &spec.g {
        rep.push("G", *given == g, "equals the given G");
    }
    let id = RMat::identity(n);
    rep.push(
        "R",
        eq(g.mul(&r), &id) && eq(r.mul(&g), &id),
        "G·R = R·G = I exactly",
    );
    let h = spec
        .a
        .sub(
            &l.mul(&spec.c)
                .map_err(|e| CertificateError::Malformed(e.to_string()))?,
        )
        .map_err(|e| CertificateError::Malformed(e.to_string()))?;
    rep.push(
        "E",
        eq(g.mul(&h).and_then(|x| x.mul(&r)), &e),
        "E = G(A − LC)R exactly",
    );
    rep.push("GL", eq(g.mul(&l), &gl), "GL exactly");
    rep.push("GB", eq(g.mul(&spec.b), &gb), "GB exactly");
    let metz = metzler(&e).map(|v| v.is_certified()).unwrap_or(false);
    rep.push("E_metzler", metz, "off-diagonals of E ≥ 0");
    let hw =
        check_hurwitz_witness(&e, &v).map_err(|e| CertificateError::Malformed(e.to_string()))?;
    // The canonical witness is v = (−E)⁻¹·1: any other number is a tampered certificate even if
    // it happens to be another valid witness.
    let canonical = e
        .mul(&RMat::column(v.clone()))
        .map(|ev| ev.as_slice().iter().all(|x| *x == -1))
        .unwrap_or(false);
    rep.push(
        "E_hurwitz",
        hw.is_ok() && canonical,
        match hw {
            Err(why) => why,
            Ok(()) if !canonical => "v is a witness but not the canonical (−E)⁻¹·1".into(),
            Ok(()) => "v = (−E)⁻¹·1 > 0 and E·v = −1 < 0 exactly".into(),
        },
    );
    let routh = char_poly(&h)
        .map(|p| routh_hurwitz_poly(&p).is_certified())
        .unwrap_or(false);
    rep.push(
        "A_minus_LC_hurwitz",
        routh,
        "Routh–Hurwitz on det(sI − (A − LC))",
    );
    rep.push(
        "observable",
        observability_matrix(&spec.a, &spec.c)
            .map(|o| rank(&o) == n)
            .unwrap_or(false),
        "rank of the observability matrix = n",
    );
    rep.push(
        "Z0",
        initial_z_box(&g, &spec.initial)
            .map(|b| b == z0)
            .unwrap_or(false),
        "Z(0) box = [G⁺σ̲ − G⁻σ̄, G⁺σ̄ − G⁻σ̲]",
    );
    let c = width_input(&gb, &gl, &spec.disturbance.widths(), &spec.noise.widths())
        .map_err(|e| CertificateError::Malformed(e.to_string()))?;
    let wz_ok = wz.len() == n
        && e.neg()
            .mul(&RMat::column(wz.clone()))
            .map(|x| x.as_slice() == c.as_slice())
            .unwrap_or(false);
    rep.push("width_Z", wz_ok, "(−E)·W_Z = |GB|w_Δ + |GL|w_η exactly");
    let ws_ok = r
        .abs()
        .mul(&RMat::column(wz))
        .map(|x| x.as_slice() == ws.as_slice())
        .unwrap_or(false);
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
    use crate::lmi::{derived_gamma, infeasible_for_every_p, verify_exact, LmiClaim, LmiProblem};
    use crate::observer::lmi_claims::structure_of;
    let c = width_input(
        &d.gb,
        &d.gl,
        &spec.disturbance.widths(),
        &spec.noise.widths(),
    )
    .map_err(|e| CertificateError::Malformed(e.to_string()))?;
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
    match lmi.get("claim") {
        Some(Value::Null) | None => {
            // Not certified: re-derive a refutation exactly when one exists.
            let delta = sec.delta.clone().unwrap_or_else(|| Rational::from(1));
            let pb = LmiProblem::new(d.e.clone(), delta, gamma)
                .and_then(|p| match &sec.q {
                    Some(q) => p.with_q(q.clone()),
                    None => Ok(p),
                })
                .map(|p| p.with_structure(structure_of(&sec.structure)));
            let refuted = match (&pb, &sec.p) {
                (Ok(pb), Some(p)) => verify_exact(pb, p).map(|v| v.is_refuted()).unwrap_or(false),
                (Ok(pb), None) => matches!(infeasible_for_every_p(pb), Ok(Some(_))),
                _ => false,
            };
            Ok(if refuted {
                VerdictLabel::Refuted
            } else {
                VerdictLabel::Inconclusive
            })
        }
        Some(w) => {
            let claim: LmiClaim = serde_json::from_value(w.clone())
                .map_err(|e| CertificateError::Malformed(format!("lmi.claim: {e}")))?;
            let problem = claim
                .problem()
                .map_err(|e| CertificateError::Malformed(format!("lmi.claim: {e}")))?;
            let consistent = *problem.e() == d.e
                && *problem.gamma() == gamma
                && sec.delta.as_ref().is_none_or(|dl| dl == problem.delta())
                && *problem.q()
                    == sec
                        .q
                        .clone()
                        .unwrap_or_else(|| RMat::identity(2 * d.e.rows()))
                && problem.structure() == structure_of(&sec.structure)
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
    }
}

/// Wraps a reference-trajectory certificate (Bézier (63)–(64), constraints (62)) in the common
/// versioned envelope.
pub fn reference_certificate(rc: &crate::reference::ReferenceCertificate) -> Value {
    let body = serde_json::to_value(rc).unwrap_or(Value::Null);
    json!({
        "format": FORMAT,
        "version": VERSION,
        "kind": "reference",
        "input_sha256": input_hash(&body),
        "certificate": body,
        "verdict": if rc.all_certified() { "certified" } else { "not_certified" },
    })
}

fn verify_reference(doc: &Value, mut rep: VerifyReport) -> Result<VerifyReport, CertificateError> {
    let body = get(doc, "certificate")?;
    let stored_hash = get(doc, "input_sha256")?.as_str().unwrap_or_default();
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
    let want = if rc.all_certified() {
        "certified"
    } else {
        "not_certified"
    };
    let top = get(doc, "verdict")?.as_str().unwrap_or("?");
    rep.push(
        "verdict",
        top == want,
        format!("stored {top}, re-derived {want}"),
    );
    Ok(rep)
}

//! The writer: a [`Certification`] (or a reference certificate) as a typed v2 document.

use super::format::{
    input_hash, seal, strings, to_value, ClaimText, DerivedText, Inputs, LmiDecisionText, LmiText,
    ObserverDocument, ProposedG, ReferenceDocument, Witnesses, FORMAT, VERSION,
};
use super::report::DocumentVerdict;
use crate::lmi::{LmiClaim, LmiRefutationClaim};
use crate::observer::hull::exact_decimal;
use crate::observer::{
    Certification, ClaimDetail, Design, LmiDecision, LmiDetail, LmiRecord, ObserverSpec,
};
use serde_json::Value;

/// The canonical input object of a spec (sorted keys, exact strings).
pub fn inputs_json(spec: &ObserverSpec) -> Value {
    to_value(&Inputs::of(spec))
}

/// Exact decimals of binary64 values.
pub(crate) fn decimals(v: &[f64]) -> Vec<String> {
    v.iter().map(|x| exact_decimal(*x)).collect()
}

/// The typed certificate of a spec and its certification, unsealed (`document_sha256` empty;
/// [`observer_certificate`] seals it).
pub fn observer_document(spec: &ObserverSpec, cert: &Certification) -> ObserverDocument {
    let inputs = Inputs::of(spec);
    ObserverDocument {
        format: FORMAT.into(),
        version: VERSION,
        kind: "observer".into(),
        input_sha256: input_hash(&to_value(&inputs)),
        inputs,
        claims: cert
            .claims
            .iter()
            .map(|c| ClaimText {
                name: c.name.as_str().into(),
                verdict: c.verdict.to_string(),
                detail: c.detail.certificate_text(),
            })
            .collect(),
        placed_l: cert.claims.iter().find_map(|c| match &c.detail {
            ClaimDetail::GainPlaced { l, .. } => Some(l.to_strings()),
            _ => None,
        }),
        proposed_g: cert.claims.iter().find_map(|c| match &c.detail {
            ClaimDetail::TransformInvertible { g, source, .. } if spec.g.is_none() => {
                Some(ProposedG {
                    g: g.to_strings(),
                    source: format!("{source:?}"),
                })
            }
            _ => None,
        }),
        error_hull: cert.hull.as_ref().map(|h| h.certificate()),
        witnesses: cert.design.as_ref().map(witnesses),
        lmi: cert.lmi.as_ref().and_then(lmi_text),
        envelope_sigma_upper: cert.sampled_sigma_upper().as_deref().map(decimals),
        verdict: DocumentVerdict::of(cert.all_certified()),
        document_sha256: String::new(),
    }
}

/// The certificate document (JSON) of a spec and its certification.
pub fn observer_certificate(spec: &ObserverSpec, cert: &Certification) -> Value {
    let mut doc = to_value(&observer_document(spec, cert));
    seal(&mut doc);
    doc
}

fn witnesses(d: &Design) -> Witnesses {
    Witnesses {
        r: d.r.to_strings(),
        e: d.e.to_strings(),
        gl: d.gl.to_strings(),
        gb: d.gb.to_strings(),
        hurwitz_v: strings(&d.hurwitz_v),
        z0: super::format::BoxText {
            lower: strings(&d.z0.lower),
            upper: strings(&d.z0.upper),
        },
        width_z: strings(&d.width_z),
        width_sigma: strings(&d.width_sigma),
        sampled_width_z: d.sampled_width_z.as_deref().map(decimals),
        sampled_width_sigma: d.sampled_width_sigma.as_deref().map(decimals),
    }
}

/// The stored form of an LMI decision: the exact claim, the refutation with δ and x, or no
/// witness (inconclusive, or certified on the interval path only).
fn decision_text(d: &LmiDecision) -> LmiDecisionText {
    match d {
        LmiDecision::Certified {
            problem,
            certificate,
        } => match LmiClaim::from_certificate(problem, certificate) {
            Ok(claim) => LmiDecisionText::Certified { claim },
            Err(_) => LmiDecisionText::NoWitness,
        },
        LmiDecision::Refuted {
            problem,
            refutation,
        } => LmiDecisionText::Refuted {
            refutation: LmiRefutationClaim::new(problem, refutation),
        },
        _ => LmiDecisionText::NoWitness,
    }
}

fn lmi_text(rec: &LmiRecord) -> Option<LmiText> {
    let ClaimDetail::Lmi(detail) = &rec.claim.detail else {
        return None;
    };
    let LmiDetail {
        gamma,
        decision,
        derived,
        ..
    } = detail.as_ref();
    Some(LmiText {
        gamma: crate::exact::rational_to_string(gamma),
        decision: decision_text(decision),
        derived: derived.as_ref().map(|n| DerivedText {
            gamma: crate::exact::rational_to_string(&n.gamma),
            decision: decision_text(&n.decision),
        }),
    })
}

/// Wraps a reference-trajectory certificate (Bézier (63)–(64), constraints (62)) in the common
/// versioned envelope.
pub fn reference_certificate(rc: &crate::reference::ReferenceCertificate) -> Value {
    let mut doc = to_value(&ReferenceDocument {
        format: FORMAT.into(),
        version: VERSION,
        kind: "reference".into(),
        input_sha256: input_hash(&to_value(rc)),
        certificate: rc.clone(),
        verdict: DocumentVerdict::of(rc.all_certified()),
        document_sha256: String::new(),
    });
    seal(&mut doc);
    doc
}

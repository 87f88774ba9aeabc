//! Certificates (format v2): a certified document verifies; any single altered number, detail
//! text or verdict anywhere in any golden certificate (and in a hull-only certificate of a spec
//! without G) is rejected; the checker imports no proposer or solver.

use gtrack::certificate::{observer_certificate, seal, verify, Conclusion};
use gtrack::exact::{parse_rational, rational_to_string, Rational};
use gtrack::observer::hull::exact_decimal;
use gtrack::observer::{certify, ObserverSpec};
use serde_json::Value;
use std::path::Path;

const PAPER_X: &str = include_str!("../examples/specs/paper-x.toml");

/// A spec without G whose A − LC has the complex poles −1 ± 2i: no 2×2 Metzler E exists, the
/// error hull certifies the envelope.
const COMPLEX_POLES: &str = r#"
[plant]
A = [["0", "1"], ["0", "0"]]
B = [["0"], ["1"]]
C = [["1", "0"]]
[observer]
L = [["2"], ["5"]]
sample_period = "0.01"
[bounds]
disturbance = { lower = ["-1"], upper = ["1"] }
noise       = { lower = ["-0.1"], upper = ["0.1"] }
initial     = { lower = ["-1", "-1"], upper = ["1", "1"] }
rate        = { lower = ["-15", "-60"], upper = ["15", "60"] }
[lmi]
gamma = "2"
"#;

/// The paper's x axis with its gain given by the poles −10, −15 (placed: L = [25, 150]ᵀ).
fn paper_poles() -> String {
    PAPER_X.replace(r#"L = [["25"], ["150"]]"#, r#"poles = ["-10", "-15"]"#)
}

/// The paper's x axis without G and without the LMI (its P is the paper's G's): the certifier
/// proposes G (exact eigenvectors of −10, −15).
fn paper_without_g() -> String {
    let (head, _) = PAPER_X.split_once("[lmi]").unwrap();
    head.replace(r#"G = [["-2", "0.2"], ["3", "-0.2"]]"#, "")
}

fn doc_of(text: &str) -> Value {
    let s = ObserverSpec::from_toml(text, Path::new("spec.toml")).unwrap();
    observer_certificate(&s, &certify(&s))
}

fn paper_doc() -> Value {
    doc_of(PAPER_X)
}

/// The eight golden observer certificates, the golden reference certificate, the hull-only
/// certificate, the paper's x axis with placed poles and with a proposed G, with their names.
fn all_docs() -> Vec<(String, Value)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("proofs/certificates");
    let mut docs: Vec<(String, Value)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("json"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (
                p.display().to_string(),
                serde_json::from_str(&text).unwrap(),
            )
        })
        .collect();
    docs.sort_by(|a, b| a.0.cmp(&b.0));
    docs.push(("complex-poles (hull only)".into(), doc_of(COMPLEX_POLES)));
    docs.push(("paper-x with poles".into(), doc_of(&paper_poles())));
    docs.push(("paper-x, G proposed".into(), doc_of(&paper_without_g())));
    assert_eq!(docs.len(), 12);
    docs
}

/// Whether the checker rejects `doc`, as it stands (the seal included).
fn rejected_as_is(doc: &Value) -> bool {
    match verify(doc) {
        Ok(rep) => !rep.ok(),
        Err(_) => true,
    }
}

/// Whether the checker rejects `doc` after resealing it (`document_sha256` recomputed): the
/// edit must then be caught by the checks themselves, not by the seal.
fn rejected(doc: &Value) -> bool {
    let mut resealed = doc.clone();
    seal(&mut resealed);
    rejected_as_is(&resealed)
}

/// Witness leaves for which a one-ulp change is another valid proof of the same claims: the
/// error hull's tail constants, κ and residual radius, and the sampled-data invariant Ŵ_Z (any
/// larger invariant is one). The checker re-proves the claims with the edited witness; the seal
/// is what rejects the edit.
fn alternative_witness(pointer: &str) -> bool {
    [
        "/error_hull/kappa",
        "/error_hull/residual_radius",
        "/error_hull/tail_",
        "/witnesses/sampled_width_Z/",
    ]
    .iter()
    .any(|p| pointer.starts_with(p))
}

/// JSON pointers of every numeric leaf: strings that parse as exact numbers and JSON numbers.
/// Detail texts are strings of words, tampered separately.
fn numeric_leaves(v: &Value, path: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                numeric_leaves(x, format!("{path}/{k}"), out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                numeric_leaves(x, format!("{path}/{i}"), out);
            }
        }
        Value::String(s) if parse_rational(s).is_ok() => out.push(path),
        Value::Number(_) => out.push(path),
        _ => {}
    }
}

/// Altered values of a leaf: x + 1/7 and, when x is a binary64 value, the next binary64 value
/// up (still a well-formed binary64 decimal, so only the checks can reject it).
fn tampered(x: &Value) -> Vec<Value> {
    match x {
        Value::Number(n) => vec![Value::from(n.as_u64().unwrap() + 1)],
        Value::String(s) => {
            let q = parse_rational(s).unwrap();
            let mut out = vec![Value::String(rational_to_string(
                &(q.clone() + Rational::from((1, 7))),
            ))];
            let f = q.to_f64();
            if Rational::from_f64(f).is_some_and(|b| b == q) {
                let up = if f == 0.0 {
                    f64::from_bits(1)
                } else if f > 0.0 {
                    f64::from_bits(f.to_bits() + 1)
                } else {
                    f64::from_bits(f.to_bits() - 1)
                };
                out.push(Value::String(exact_decimal(up)));
            }
            out
        }
        _ => unreachable!("numeric leaves are strings or numbers"),
    }
}

#[test]
fn genuine_certificates_verify() {
    for (name, doc) in all_docs() {
        let rep = verify(&doc).unwrap();
        assert!(rep.ok(), "{name}: {:#?}", rep.checks);
    }
}

#[test]
fn every_single_number_of_every_certificate_is_tamper_evident() {
    let (mut total, mut alternatives) = (0, 0);
    let mut missed = Vec::new();
    for (name, doc) in all_docs() {
        let mut leaves = Vec::new();
        numeric_leaves(&doc, String::new(), &mut leaves);
        assert!(
            leaves.len() > 20,
            "{name}: only {} numbers found",
            leaves.len()
        );
        for p in &leaves {
            for bad_value in tampered(doc.pointer(p).unwrap()) {
                let mut bad = doc.clone();
                *bad.pointer_mut(p).unwrap() = bad_value.clone();
                assert!(
                    rejected_as_is(&bad),
                    "{name}: {p} = {bad_value} passes the seal"
                );
                total += 1;
                if rejected(&bad) {
                    continue;
                }
                if alternative_witness(p) {
                    alternatives += 1;
                } else {
                    missed.push(format!("{name}: {p} = {bad_value}"));
                }
            }
        }
    }
    assert!(
        missed.is_empty(),
        "{} of {total} resealed edits verify: {missed:#?}",
        missed.len()
    );
    assert!(total > 1000, "only {total} tampered documents");
    println!("{total} edits rejected as is; resealed, all but {alternatives} alternative witnesses rejected by the checks");
}

#[test]
fn every_edited_detail_is_rejected() {
    for (name, doc) in all_docs() {
        let Some(claims) = doc["claims"].as_array() else {
            continue;
        };
        for (i, c) in claims.iter().enumerate() {
            let text = c["detail"].as_str().unwrap();
            // Every digit of the text, changed; and a word appended.
            for (at, ch) in text.char_indices().filter(|(_, ch)| ch.is_ascii_digit()) {
                let other = if ch == '9' {
                    '8'
                } else {
                    (ch as u8 + 1) as char
                };
                let mut edited = text.to_owned();
                edited.replace_range(at..at + 1, &other.to_string());
                let mut bad = doc.clone();
                bad["claims"][i]["detail"] = Value::String(edited.clone());
                assert!(
                    rejected(&bad),
                    "{name}: detail {i} edited to {edited:?} verifies"
                );
            }
            let mut bad = doc.clone();
            bad["claims"][i]["detail"] = Value::String(format!("{text} (and more)"));
            assert!(
                rejected(&bad),
                "{name}: detail {i} with a word appended verifies"
            );
        }
    }
}

#[test]
fn the_issue_s_edits_are_rejected() {
    let doc = paper_doc();
    let text = doc.to_string();
    for (from, to) in [("[150, 25, 1]", "[157, 25, 1]"), ("γ = 2,", "γ = 9,")] {
        assert!(text.contains(from), "{from}");
        let bad: Value = serde_json::from_str(&text.replace(from, to)).unwrap();
        assert!(rejected(&bad), "{from} → {to} verifies");
    }
}

#[test]
fn swapped_verdicts_are_rejected() {
    for (name, doc) in all_docs() {
        let Some(claims) = doc["claims"].as_array() else {
            continue;
        };
        for i in 0..claims.len() {
            for v in ["certified", "refuted", "inconclusive", "not_available"] {
                if claims[i]["verdict"] == v {
                    continue;
                }
                let mut bad = doc.clone();
                bad["claims"][i]["verdict"] = Value::String(v.into());
                assert!(rejected(&bad), "{name}: claim {i} as {v} verifies");
            }
        }
        let mut bad = doc.clone();
        let flipped = if doc["verdict"] == "certified" {
            "not_certified"
        } else {
            "certified"
        };
        bad["verdict"] = Value::String(flipped.into());
        assert!(rejected(&bad), "{name}: document verdict flipped verifies");
    }
}

#[test]
fn dropped_or_reordered_claims_are_rejected() {
    let doc = paper_doc();
    let mut dropped = doc.clone();
    dropped["claims"].as_array_mut().unwrap().remove(4);
    assert!(rejected(&dropped));
    let mut swapped = doc.clone();
    swapped["claims"].as_array_mut().unwrap().swap(3, 4);
    assert!(rejected(&swapped));
}

#[test]
fn a_spec_without_g_certifies_through_the_hull_and_verifies() {
    let doc = doc_of(COMPLEX_POLES);
    assert_eq!(doc["verdict"], "certified");
    assert!(doc.get("witnesses").is_none());
    let names: Vec<(&str, &str)> = doc["claims"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c["name"].as_str().unwrap(), c["verdict"].as_str().unwrap()))
        .collect();
    assert!(names.contains(&("transform", "not_available")), "{names:?}");
    assert!(names.contains(&("lmi", "not_available")), "{names:?}");
    let detail = doc["claims"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "transform")
        .unwrap()["detail"]
        .as_str()
        .unwrap()
        .to_owned();
    assert!(detail.contains("discriminant"), "{detail}");
    assert_eq!(verify(&doc).unwrap().conclusion(), Conclusion::Verified);
    // The same gain given by its complex poles −1 ± 2i: placed, stored, verified.
    let poles = COMPLEX_POLES.replace(r#"L = [["2"], ["5"]]"#, r#"poles = ["-1+2i", "-1-2i"]"#);
    let doc = doc_of(&poles);
    assert_eq!(
        doc["placed_L"],
        serde_json::json!([["2"], ["5"]]),
        "{doc:#}"
    );
    assert_eq!(verify(&doc).unwrap().conclusion(), Conclusion::Verified);
}

/// The checker module never reaches a proposer or a solver: it names none of them.
#[test]
fn the_checker_imports_no_proposer_or_solver() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/certificate");
    for file in ["check.rs", "format.rs", "report.rs"] {
        let src = std::fs::read_to_string(dir.join(file)).unwrap();
        for banned in [
            "faer",
            "clarabel",
            "certify",
            "propose_",
            ".propose(",
            "search_delta",
            "lmi_record",
            "infeasible_for_every_p",
            "place_poles",
            "sampled_width(",
        ] {
            assert!(
                !src.contains(banned),
                "src/certificate/{file} names {banned}"
            );
        }
    }
}

#[test]
fn tampered_input_with_a_fixed_hash_is_still_rejected() {
    // Change an input and recompute the hash: the witnesses no longer fit the inputs.
    let mut doc = paper_doc();
    doc["inputs"]["L"][1][0] = Value::String("151".into());
    doc["input_sha256"] = Value::String(gtrack::certificate::input_hash(&doc["inputs"]));
    seal(&mut doc);
    let rep = verify(&doc).unwrap();
    assert!(!rep.ok());
    let failed = rep.failed();
    // The stored E and the stated characteristic polynomial no longer fit A − LC.
    assert!(failed.contains(&"E"), "{failed:?}");
    assert!(failed.contains(&"A_minus_LC_hurwitz"), "{failed:?}");
}

#[test]
fn not_certified_specs_give_consistent_not_certified_documents() {
    let text = PAPER_X.replace(
        r#"G = [["-2", "0.2"], ["3", "-0.2"]]"#,
        r#"G = [["1", "0"], ["0", "1"]]"#,
    );
    let doc = doc_of(&text);
    assert_eq!(doc["verdict"], "not_certified");
    // The document is internally consistent (verify re-derives the same refusals) …
    let rep = verify(&doc).unwrap();
    assert_eq!(
        rep.conclusion(),
        Conclusion::ConsistentNotCertified,
        "{:#?}",
        rep.checks
    );
    // … and claiming it certified is rejected.
    let mut lie = doc.clone();
    lie["verdict"] = Value::String("certified".into());
    assert!(rejected(&lie));
}

#[test]
fn placed_gains_verify_and_failed_placements_are_consistent() {
    let doc = doc_of(&paper_poles());
    assert_eq!(doc["placed_L"], serde_json::json!([["25"], ["150"]]));
    assert_eq!(verify(&doc).unwrap().conclusion(), Conclusion::Verified);
    // A placed gain whose Metzler claims fail (G = I): no witnesses, still consistent.
    let bad_g = paper_poles().replace(
        r#"G = [["-2", "0.2"], ["3", "-0.2"]]"#,
        r#"G = [["1", "0"], ["0", "1"]]"#,
    );
    let rep = verify(&doc_of(&bad_g)).unwrap();
    assert_eq!(
        rep.conclusion(),
        Conclusion::ConsistentNotCertified,
        "{:#?}",
        rep.checks
    );
    // Two outputs: a rank-one placement L = L₁wᵀ, stored and verified like any other.
    let two = paper_poles().replace(r#"C = [["1", "0"]]"#, r#"C = [["1", "0"], ["0", "1"]]"#);
    let two = two.replace(
        r#"noise       = { lower = ["-0.1"], upper = ["0.1"] }"#,
        r#"noise       = { lower = ["-0.1", "-0.1"], upper = ["0.1", "0.1"] }"#,
    );
    let (head, _) = two.split_once("[lmi]").unwrap();
    let doc = doc_of(head);
    assert!(doc.get("placed_L").is_some(), "{doc:#}");
    let rep = verify(&doc).unwrap();
    assert!(rep.ok(), "{:#?}", rep.checks);
    // An unobservable pair (C sees only the velocity): the placement is refuted from the
    // inputs (singular observability matrix), no L is stored, the document is consistent.
    let blind = paper_poles().replace(r#"C = [["1", "0"]]"#, r#"C = [["0", "1"]]"#);
    let doc = doc_of(&blind);
    assert_eq!(doc["claims"][1]["name"], "gain", "{doc:#}");
    assert_eq!(doc["claims"][1]["verdict"], "refuted", "{doc:#}");
    let rep = verify(&doc).unwrap();
    assert_eq!(
        rep.conclusion(),
        Conclusion::ConsistentNotCertified,
        "{:#?}",
        rep.checks
    );
    // Dropping the placed L of a good placement is rejected.
    let mut dropped = doc_of(&paper_poles());
    dropped.as_object_mut().unwrap().remove("placed_L");
    assert!(rejected(&dropped));
}

/// A proposed G is stored with its source and verified like a given one, without proposing.
#[test]
fn a_proposed_transform_verifies_from_the_stored_g() {
    let doc = doc_of(&paper_without_g());
    assert_eq!(doc["proposed_G"]["source"], "ExactEigenvectors", "{doc:#}");
    assert_eq!(verify(&doc).unwrap().conclusion(), Conclusion::Verified);
    let mut dropped = doc.clone();
    dropped.as_object_mut().unwrap().remove("proposed_G");
    assert!(rejected(&dropped));
    let mut relabelled = doc.clone();
    relabelled["proposed_G"]["source"] = Value::String("SnappedEigenvectors".into());
    assert!(rejected(&relabelled));
}

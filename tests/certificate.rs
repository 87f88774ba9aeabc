//! Certificates: a certified document verifies; any single altered number is rejected.

use gtrack::certificate::{observer_certificate, verify};
use gtrack::exact::{parse_rational, rational_to_string, Rational};
use gtrack::observer::{certify, ObserverSpec};
use serde_json::Value;
use std::path::Path;

const PAPER_X: &str = include_str!("../examples/specs/paper-x.toml");

fn paper_doc() -> Value {
    let s = ObserverSpec::from_toml(PAPER_X, Path::new("paper-x.toml")).unwrap();
    observer_certificate(&s, &certify(&s))
}

/// Paths (as JSON pointers) of every numeric string leaf outside the human-readable details.
fn numeric_leaves(v: &Value, path: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                if k == "detail" || k == "claims" {
                    continue;
                }
                numeric_leaves(x, format!("{path}/{k}"), out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                numeric_leaves(x, format!("{path}/{i}"), out);
            }
        }
        Value::String(s) if parse_rational(s).is_ok() => out.push(path),
        _ => {}
    }
}

#[test]
fn genuine_certificate_verifies() {
    let doc = paper_doc();
    assert_eq!(doc["verdict"], "certified");
    let rep = verify(&doc).unwrap();
    assert!(rep.ok(), "{:#?}", rep.checks);
}

#[test]
fn every_single_number_is_tamper_evident() {
    let doc = paper_doc();
    let mut leaves = Vec::new();
    numeric_leaves(&doc, String::new(), &mut leaves);
    assert!(leaves.len() > 40, "only {} numbers found", leaves.len());
    for p in &leaves {
        let mut bad = doc.clone();
        let x = bad.pointer_mut(p).unwrap();
        let q = parse_rational(x.as_str().unwrap()).unwrap() + Rational::from((1, 7));
        *x = Value::String(rational_to_string(&q));
        let rejected = match verify(&bad) {
            Ok(rep) => !rep.ok(),
            Err(_) => true,
        };
        assert!(rejected, "tampering {p} was not detected");
    }
}

#[test]
fn tampered_input_with_a_fixed_hash_is_still_rejected() {
    // Change an input and recompute the hash: the witnesses no longer fit the inputs.
    let mut doc = paper_doc();
    doc["inputs"]["L"][1][0] = Value::String("151".into());
    doc["input_sha256"] = Value::String(gtrack::certificate::input_hash(&doc["inputs"]));
    let rep = verify(&doc).unwrap();
    assert!(!rep.ok());
    let failed: Vec<&str> = rep
        .checks
        .iter()
        .filter(|c| !c.passed())
        .map(|c| c.name)
        .collect();
    assert!(failed.contains(&"L"), "{failed:?}");
}

#[test]
fn flipped_verdicts_are_rejected() {
    let mut doc = paper_doc();
    doc["claims"][3]["verdict"] = Value::String("refuted".into());
    assert!(!verify(&doc).unwrap().ok());
    let mut doc = paper_doc();
    doc["verdict"] = Value::String("not_certified".into());
    assert!(!verify(&doc).unwrap().ok());
}

#[test]
fn not_certified_specs_give_consistent_not_certified_documents() {
    let text = PAPER_X.replace(
        r#"G = [["-2", "0.2"], ["3", "-0.2"]]"#,
        r#"G = [["1", "0"], ["0", "1"]]"#,
    );
    let s = ObserverSpec::from_toml(&text, Path::new("bad.toml")).unwrap();
    let doc = observer_certificate(&s, &certify(&s));
    assert_eq!(doc["verdict"], "not_certified");
    // The document is internally consistent (verify re-derives the same refusals) …
    let rep = verify(&doc).unwrap();
    let failed: Vec<String> = rep
        .checks
        .iter()
        .filter(|c| !c.passed())
        .map(|c| format!("{c:?}"))
        .collect();
    assert!(rep.ok(), "{failed:?}\n{}", doc["claims"]);
    // … and claiming it certified is rejected.
    let mut lie = doc.clone();
    lie["verdict"] = Value::String("certified".into());
    assert!(!verify(&lie).unwrap().ok());
}

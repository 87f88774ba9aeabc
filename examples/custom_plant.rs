//! Certify an interval observer for your own LTI plant from Rust code (no spec file).
//!
//! A third-order plant (a triple integrator with damping), one output, poles placed exactly,
//! G proposed from exact eigenvectors, and the certificate re-verified in-process.
//!
//! Run: `cargo run --example custom_plant`

use gtrack::certificate::{observer_certificate, verify};
use gtrack::exact::{parse_rational, RMat};
use gtrack::observer::{certify, ObserverSpec, Pole, RBox};

fn q(s: &str) -> gtrack::exact::Rational {
    parse_rational(s).expect("exact decimal")
}

fn main() {
    let spec = ObserverSpec {
        a: RMat::parse(&[&["0", "1", "0"], &["0", "0", "1"], &["0", "-2", "-3"]]).expect("A"),
        b: RMat::parse(&[&["0"], &["0"], &["1"]]).expect("B"),
        c: RMat::parse(&[&["1", "0", "0"]]).expect("C"),
        l: None,
        poles: Some(["-4", "-5", "-6"].map(|p| Pole::real(q(p))).to_vec()),
        g: None,
        sample_period: q("0.001"),
        disturbance: RBox::new(vec![q("-0.5")], vec![q("0.5")]).expect("box"),
        noise: RBox::new(vec![q("-0.01")], vec![q("0.01")]).expect("box"),
        initial: RBox::new(
            vec![q("-1"), q("-1"), q("-1")],
            vec![q("1"), q("1"), q("1")],
        )
        .expect("box"),
        input: None,
        rate: None,
        lmi: None,
    };
    let cert = certify(&spec);
    for c in &cert.claims {
        println!("{:<24} {:<12} {}", c.name, c.verdict.to_string(), c.detail);
    }
    let design = cert.design.as_ref().expect("certified design");
    println!("L = {}\nG = {}\nE = {}", design.l, design.g, design.e);
    let doc = observer_certificate(&spec, &cert);
    let report = verify(&doc).expect("well-formed certificate");
    println!(
        "re-verified: {} ({} checks)",
        report.ok(),
        report.checks.len()
    );
    assert!(cert.all_certified() && report.ok());
}

//! The golden certificates in proofs/certificates/: each re-verifies with the checker, and each
//! is reproduced byte for byte by writing it again from its spec (the paper's axis specs,
//! `examples/specs/paper-x.toml`, the paper's reference spec). `GTRACK_BLESS=1` rewrites the
//! files instead of comparing (after a deliberate format or claim change).

use gtrack::certificate::verify;
use gtrack::exact::Rational;
use gtrack::observer::{certify, GammaChoice, ObserverSpec};
use gtrack::paper::{axis_certificate, certificate_text};
use std::path::{Path, PathBuf};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("proofs/certificates")
}

/// Compares `text` with the golden file `name` (or rewrites it under `GTRACK_BLESS=1`).
fn reproduces(name: &str, text: &str) {
    let path = dir().join(name);
    if std::env::var_os("GTRACK_BLESS").is_some() {
        std::fs::write(&path, text).unwrap();
        return;
    }
    let golden = std::fs::read_to_string(&path).unwrap();
    assert!(golden == text, "{name} is not reproduced byte for byte");
}

#[test]
fn golden_certificates_verify() {
    let mut n = 0;
    for entry in std::fs::read_dir(dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let rep = verify(&doc).unwrap();
        assert!(
            rep.ok(),
            "{}: {:#?}",
            path.display(),
            rep.checks
                .iter()
                .filter(|c| !c.passed())
                .collect::<Vec<_>>()
        );
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let want = if name.contains("derived") {
            "not_certified"
        } else {
            "certified"
        };
        assert_eq!(doc["verdict"], want, "{name}");
        n += 1;
    }
    assert_eq!(
        n, 9,
        "expected the reference and eight observer certificates"
    );
}

/// The eight observer certificates, written again from `paper::axis_spec`.
#[test]
fn observer_certificates_reproduce_byte_for_byte() {
    for sim in [1u32, 2] {
        for (axis, name) in [(0usize, "x"), (1, "y")] {
            for (gamma, label) in [
                (GammaChoice::Given(Rational::from(2)), "2"),
                (GammaChoice::Derived, "derived"),
            ] {
                let text = certificate_text(&axis_certificate(sim, axis, &gamma));
                reproduces(&format!("sim{sim}-{name}-gamma-{label}.cert.json"), &text);
            }
        }
    }
}

/// The example spec `examples/specs/paper-x.toml` is the paper's simulation-1 x-axis spec: its
/// certificate is the golden `sim1-x-gamma-2.cert.json`, byte for byte.
#[test]
fn example_spec_reproduces_the_sim1_x_certificate() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/paper-x.toml");
    let spec = ObserverSpec::from_file(&path).unwrap();
    let doc = gtrack::certificate::observer_certificate(&spec, &certify(&spec));
    let golden = std::fs::read_to_string(dir().join("sim1-x-gamma-2.cert.json")).unwrap();
    assert!(
        certificate_text(&doc) == golden,
        "paper-x.toml does not reproduce sim1-x"
    );
}

/// The reference certificate, written again from the paper's reference spec.
#[test]
fn reference_certificate_reproduces_byte_for_byte() {
    use gtrack::reference::{design, DesignOptions, ReferenceSpec};
    let d = design(&ReferenceSpec::paper(), &DesignOptions::default()).unwrap();
    let doc = gtrack::certificate::reference_certificate(&d.certificate);
    reproduces("reference.cert.json", &certificate_text(&doc));
}

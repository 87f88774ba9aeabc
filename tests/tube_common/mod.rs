//! Helpers shared by the tube test files (tests/tube.rs, tests/tube_joint.rs,
//! tests/tube_verify_hostile.rs).

use gtrack::certificate::{verify, Conclusion};
use gtrack::reference::{design, DesignOptions, Reference, ReferenceSpec};
use gtrack::sim::ScenarioFile;
use std::sync::OnceLock;

/// The paper's reference (63)–(64), designed once per test binary.
pub fn reference() -> &'static Reference {
    static R: OnceLock<Reference> = OnceLock::new();
    R.get_or_init(|| {
        design(&ReferenceSpec::paper(), &DesignOptions::default())
            .unwrap()
            .reference
    })
}

/// The shipped scenario file of simulation `k` (what `--sim k` means).
pub fn sim_file(k: u32) -> ScenarioFile {
    ScenarioFile::simulation(k).expect("simulations 1 and 2 ship")
}

/// `doc` is well formed and rejected, and the check `name` is among the failed ones.
pub fn assert_rejected_by(doc: &serde_json::Value, name: &str) {
    let rep = verify(doc).expect("a well-formed document");
    let failed = rep.failed();
    assert_eq!(
        rep.conclusion(),
        Conclusion::Rejected,
        "accepted (expected the {name} check to fail)"
    );
    assert!(
        failed.contains(&name),
        "failed checks {failed:?}, expected {name}"
    );
}

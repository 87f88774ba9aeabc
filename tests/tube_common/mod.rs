//! Helpers shared by the tube test files (tests/tube.rs, tests/tube_joint.rs,
//! tests/tube_verify_hostile.rs).

use gtrack::certificate::{input_hash, seal, verify, Conclusion};
use gtrack::reference::{design, DesignOptions, Reference, ReferenceSpec};
use gtrack::sim::ScenarioFile;
use serde_json::Value;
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

/// `doc` with `edit` applied and both hashes recomputed, so that only the re-check can refuse
/// it.
#[allow(dead_code)] // not every test file that includes this module re-seals
pub fn resealed(doc: &Value, edit: impl FnOnce(&mut Value)) -> Value {
    let mut d = doc.clone();
    edit(&mut d);
    d["input_sha256"] = Value::String(input_hash(&d["inputs"]));
    seal(&mut d);
    d
}

/// `doc` is refused as malformed (an error, not a report), with `why` in the message.
#[allow(dead_code)] // not every test file that includes this module needs it
pub fn assert_malformed(doc: &Value, why: &str) {
    match verify(doc) {
        Err(e) => assert!(e.to_string().contains(why), "{e}"),
        Ok(rep) => panic!(
            "expected a malformed document ({why}), got {:?} with failed {:?}",
            rep.conclusion(),
            rep.failed()
        ),
    }
}

/// What `gtrack verify` concludes on a well-formed `doc`.
#[allow(dead_code)] // not every test file that includes this module needs it
pub fn conclusion(doc: &Value) -> Conclusion {
    verify(doc).unwrap().conclusion()
}

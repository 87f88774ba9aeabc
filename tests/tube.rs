//! The tracking-error tube (`proofs/tube.md`): certified at a small scale, never exceeded by
//! admissible closed-loop runs at that scale, a too-small candidate refused, the documented
//! failure of the paper's start, and a tampered TUBE.json rejected.

use gtrack::certificate::{tube_certificate, verify, Conclusion};
use gtrack::exact::Rational;
use gtrack::reference::{design, DesignOptions, Reference, ReferenceSpec};
use gtrack::sim::{
    run_with, ControllerKind, Mode, Realization, RealizationKind, RunOptions, Scenario,
};
use gtrack::tube::{
    certify_start, check_tube, tube_scenario, Inequality, Start, TubeOutcome, TubeSettings,
    TubeVerdict,
};
use std::sync::OnceLock;

fn reference() -> &'static Reference {
    static R: OnceLock<Reference> = OnceLock::new();
    R.get_or_init(|| {
        design(&ReferenceSpec::paper(), &DesignOptions::default())
            .unwrap()
            .reference
    })
}

/// Simulation 1's certified configuration with the heading switch at 0.05 rad.
fn base() -> Scenario {
    let mut s = Scenario::certified(1);
    s.heading_estimate_width = 0.05;
    s
}

fn scale() -> Rational {
    Rational::from((1, 1000))
}

fn certified() -> &'static TubeOutcome {
    static O: OnceLock<TubeOutcome> = OnceLock::new();
    O.get_or_init(|| {
        certify_start(
            &base(),
            reference(),
            Start::OnReference,
            &scale(),
            &TubeSettings::default(),
        )
        .unwrap()
    })
}

fn rho() -> &'static [[f64; 2]] {
    match &certified().verdict {
        TubeVerdict::Certified { rho, .. } => rho,
        other => panic!("expected a certified tube, got {other:?}"),
    }
}

#[test]
fn on_reference_start_is_certified_at_a_thousandth() {
    let TubeVerdict::Certified {
        margin,
        rho,
        rho_ultimate,
    } = &certified().verdict
    else {
        panic!("not certified: {:?}", certified().verdict);
    };
    assert!(*margin > 0.0);
    assert_eq!(rho.len(), base().steps() + 1);
    for r in rho_ultimate {
        assert!(*r > 0.0 && *r < 0.05, "ρ∞ = {rho_ultimate:?}");
    }
}

/// Admissible closed-loop runs of the scenario the tube is about (bounds scaled by S), three
/// realization families: |σ − σ_d| ≤ ρ at every sample.
#[test]
fn simulated_admissible_runs_stay_inside_the_tube() {
    let mut s = tube_scenario(&base(), reference(), Start::OnReference, &scale()).unwrap();
    s.bounds = s.bounds.scaled(&scale()).unwrap();
    let rho = rho();
    let (mut admissible, mut worst) = (0, 0.0f64);
    for seed in 1..=24u64 {
        let kind = [
            RealizationKind::Smooth,
            RealizationKind::BangBang,
            RealizationKind::Adversarial,
        ][(seed % 3) as usize];
        let r = Realization::draw(kind, seed, &s.bounds);
        let mut log = Vec::new();
        let opts = RunOptions::default();
        let sum = run_with(
            &s,
            reference(),
            &r,
            Mode::Certified,
            ControllerKind::Gfbtc,
            Some(&mut log),
            opts,
        )
        .unwrap();
        if sum.inadmissible.is_some() {
            continue;
        }
        admissible += 1;
        assert_eq!(log.len(), rho.len());
        for (k, row) in log.iter().enumerate() {
            for (axis, bound) in rho[k].iter().enumerate() {
                let err = (row.truth[axis] - row.reference[axis]).abs();
                worst = worst.max(err / bound);
                assert!(
                    err <= *bound,
                    "seed {seed}, t = {}, axis {axis}: |e| = {err} > ρ = {bound}",
                    row.t
                );
            }
        }
    }
    eprintln!("{admissible} admissible runs, largest |e|/ρ = {worst:.4}");
    assert!(admissible >= 8, "only {admissible} admissible runs");
    assert!(worst > 0.0);
}

/// The check can fail: a candidate tube shrunk at one grid time is refused with the
/// invariance inequality.
#[test]
fn a_too_small_candidate_is_not_certified() {
    let s = tube_scenario(&base(), reference(), Start::OnReference, &scale()).unwrap();
    let mut tube = certified().tube.clone();
    let settings = TubeSettings::default();
    assert!(check_tube(&s, reference(), &scale(), &settings, &tube)
        .unwrap()
        .is_ok());
    tube[2000].e[1][0] *= 0.9;
    let f = check_tube(&s, reference(), &scale(), &settings, &tube)
        .unwrap()
        .expect_err("a shrunk candidate must fail");
    assert_eq!(f.inequality, Inequality::Invariance);
    assert!(f.excess > 0.0);
}

/// The paper's start (7.74 m/s at 60° against a reference at √2 m/s, 45°, box unscaled) is not
/// certified at any scale: the bounds fail within the first periods, and the verdict says
/// which inequality.
#[test]
fn the_paper_start_is_inconclusive_with_a_named_inequality() {
    let o = certify_start(
        &Scenario::certified(1),
        reference(),
        Start::Paper,
        &Rational::new(),
        &TubeSettings::default(),
    )
    .unwrap();
    let TubeVerdict::Inconclusive { failure } = &o.verdict else {
        panic!("unexpectedly certified");
    };
    assert_eq!(failure.inequality, Inequality::DirectionRatio);
    assert!(failure.t < 0.01 && failure.excess > 0.0);
    // Its certificate is consistent and says not_certified.
    let doc = tube_certificate(
        1,
        &Scenario::certified(1),
        reference(),
        Start::Paper,
        &o,
        None,
    )
    .unwrap();
    assert_eq!(doc["verdict"], "not_certified");
    assert_eq!(
        verify(&doc).unwrap().conclusion(),
        Conclusion::ConsistentNotCertified
    );
}

#[test]
fn tube_certificate_verifies_and_a_tampered_one_is_rejected() {
    let o = certified();
    let doc = tube_certificate(1, &base(), reference(), Start::OnReference, o, None).unwrap();
    assert_eq!(doc["verdict"], "certified");
    assert!(doc["rho"].is_array() && doc["rho_ultimate"].is_array());
    assert_eq!(verify(&doc).unwrap().conclusion(), Conclusion::Verified);
    let mut bad = doc.clone();
    bad["witnesses"][1500]["eps"][0][1] = serde_json::json!(1e-9);
    assert_eq!(verify(&bad).unwrap().conclusion(), Conclusion::Rejected);
    let mut bad = doc.clone();
    bad["rho_ultimate"][0] = serde_json::json!(1e-6);
    assert_eq!(verify(&bad).unwrap().conclusion(), Conclusion::Rejected);
    let mut bad = doc;
    bad["inputs"]["scale"] = serde_json::json!("1/10");
    assert_eq!(verify(&bad).unwrap().conclusion(), Conclusion::Rejected);
}

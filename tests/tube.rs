//! The tracking-error tube (`proofs/tube.md`): certified at a small scale, never exceeded by
//! admissible closed-loop runs at that scale (nor the a priori width bound of the loop's heading
//! enclosure), the loop's default heading switch certified thanks to that bound, a too-small
//! candidate refused, the documented failure of the paper's start, and a tampered TUBE.json
//! rejected.

mod tube_common;
use gtrack::certificate::{input_hash, seal, tube_certificate, verify, Conclusion};
use gtrack::exact::Rational;
use gtrack::sim::{
    run_with, ControllerKind, Mode, Realization, RealizationKind, RunOptions, Scenario,
};
use gtrack::tube::{
    certify_start, check_tube, tube_scenario, Inequality, Start, TubeOutcome, TubeSettings,
    TubeVerdict,
};
use std::sync::OnceLock;
use tube_common::{assert_rejected_by, reference, sim_file};

/// Simulation 1's certified configuration with the heading switch at 0.05 rad.
fn base() -> Scenario {
    let mut s = Scenario::certified(1);
    s.heading_estimate_width = 0.05;
    s
}

/// Simulation 1's file with its heading switch at 0.05 rad: the text of [`base`] (a tube of
/// W = 0.05 pins a text that states that switch, `proofs/tube.md` §7, third review).
fn base_file() -> gtrack::sim::ScenarioFile {
    let text = sim_file(1)
        .text()
        .replace("heading_switch = \"0.5\"", "heading_switch = \"0.05\"");
    let file = gtrack::sim::ScenarioFile::from_toml(
        &text,
        std::path::Path::new("examples/scenarios/sim1.toml"),
    )
    .unwrap();
    assert_eq!(file.scenario(Mode::Certified, None).unwrap(), base());
    file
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
    let (mut admissible, mut worst, mut width_used) = (0, 0.0f64, 0.0f64);
    let mut feedback_used = 0.0f64;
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
        let tube = &certified().tube;
        for (k, row) in log.iter().enumerate() {
            // §6.7: while A_k < W, the loop's heading enclosure is at most A_k wide.
            let a = tube[k].theta_width;
            if a < s.heading_estimate_width {
                let wid = row.theta[1] - row.theta[0];
                assert!(
                    wid <= a,
                    "seed {seed}, t = {}: wid Θ = {wid} > A = {a}",
                    row.t
                );
                width_used = width_used.max(wid / a);
            }
            // The velocity error, the controller's estimation error (|σ̂ − σ| = λ|ε| ≤ ε̄) and
            // the feedback |K(σ̂ − σ_d)| ≤ κ̄ + ½K·ε̄ (§2, §6.1) at every sample.
            for (axis, gains) in [&s.gains.x, &s.gains.y].iter().enumerate() {
                let (st, tol) = (&tube[k], 1e-12);
                let sigma = [row.truth[axis], row.truth_vel[axis]];
                let refs = [row.reference[axis], row.reference[2 + axis]];
                let est = [row.estimate[2 * axis], row.estimate[2 * axis + 1]];
                assert!(
                    (sigma[1] - refs[1]).abs() <= st.e[axis][1] + tol,
                    "seed {seed}, t = {}: ė",
                    row.t
                );
                for j in 0..2 {
                    assert!(
                        (est[j] - sigma[j]).abs() <= st.eps[axis][j] + tol,
                        "seed {seed}, t = {}: ε",
                        row.t
                    );
                }
                let fb = gains.k1 * (est[0] - refs[0]) + gains.k2 * (est[1] - refs[1]);
                let allowed =
                    st.kq[axis] + 0.5 * (gains.k1 * st.eps[axis][0] + gains.k2 * st.eps[axis][1]);
                assert!(
                    fb.abs() <= allowed * (1.0 + 1e-9),
                    "seed {seed}, t = {}: feedback {fb} > {allowed}",
                    row.t
                );
                feedback_used = feedback_used.max(fb.abs() / allowed);
            }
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
    eprintln!(
        "{admissible} admissible runs, largest |e|/ρ = {worst:.4}, largest wid Θ / A = {width_used:.4}, largest |K(σ̂ − σ_d)| / bound = {feedback_used:.4}"
    );
    assert!(admissible >= 8, "only {admissible} admissible runs");
    assert!(worst > 0.0 && width_used > 0.0 && feedback_used > 0.0);
}

/// With the loop's default heading switch (W = 0.5 rad) the heading filter's analysis used to
/// fail even at S = 0 (the 0.25 rad allowed to the centre); the a priori width bound A_k stays
/// below W on the whole horizon at S = 1/1000, so the loop provably uses the enclosure's centre
/// and the tube is certified.
#[test]
fn the_default_heading_switch_is_certified_by_the_width_bound() {
    let s = Scenario::certified(1);
    assert_eq!(s.heading_estimate_width, 0.5);
    let o = certify_start(
        &s,
        reference(),
        Start::OnReference,
        &scale(),
        &TubeSettings::default(),
    )
    .unwrap();
    assert!(o.certified(), "{:?}", o.verdict);
    assert!(o.tube.iter().all(|st| st.theta_width < 0.5));
    // A grows open loop: S·h·(2γ₃ + d̄₃ − d̲₃) = 1.3·10⁻⁶ rad per period here, plus the
    // rounding allowance a·(1 + h·θ̇̄) with a = 5·10⁻⁷ and h·θ̇̄ small.
    let a0 = o.tube[0].theta_width;
    let growth = (o.tube[5000].theta_width - a0) / 5000.0;
    let a = TubeSettings::default().heading_width_rounding;
    assert!(
        a0 > 0.0 && growth > 1.3e-6 + a && growth < 1.3e-6 + 1.1 * a,
        "A_0 {a0}, growth {growth}"
    );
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

/// A4 is checked, not assumed: a candidate whose filter-heading bound exceeds 2³⁰ rad from
/// some grid time on (so that F(T) ⊆ T still holds there) is refused by the magnitude
/// inequality, not accepted.
#[test]
fn a_heading_beyond_two_to_the_thirty_is_refused() {
    let s = tube_scenario(&base(), reference(), Start::OnReference, &scale()).unwrap();
    let mut tube = certified().tube.clone();
    for st in tube.iter_mut().skip(1000) {
        st.theta_hat = 2f64.powi(31);
    }
    let f = check_tube(&s, reference(), &scale(), &TubeSettings::default(), &tube)
        .unwrap()
        .expect_err("a heading bound above 2³⁰ must fail");
    assert_eq!(f.inequality, Inequality::HeadingMagnitude);
    assert!((f.t - 1.0).abs() < 2e-3 && f.excess > 0.0, "{f:?}");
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
        &sim_file(1),
        Scenario::certified(1).heading_estimate_width,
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
    let doc = tube_certificate(
        &base_file(),
        base().heading_estimate_width,
        reference(),
        Start::OnReference,
        o,
        None,
    )
    .unwrap();
    assert_eq!(doc["verdict"], "certified");
    assert!(doc["rho"].is_array() && doc["rho_ultimate"].is_array());
    assert_eq!(verify(&doc).unwrap().conclusion(), Conclusion::Verified);
    let mut bad = doc.clone();
    bad["witnesses"][1500]["eps"][0][1] = serde_json::json!(1e-9);
    assert_eq!(verify(&bad).unwrap().conclusion(), Conclusion::Rejected);
    let mut bad = doc.clone();
    bad["rho_ultimate"][0] = serde_json::json!(1e-6);
    assert_eq!(verify(&bad).unwrap().conclusion(), Conclusion::Rejected);
    let mut bad = doc.clone();
    bad["inputs"]["scale"] = serde_json::json!("1/10");
    assert_eq!(verify(&bad).unwrap().conclusion(), Conclusion::Rejected);
    // The heading-width witness, re-sealed so that only the re-check can refuse it: shrunk at
    // one grid time, at t = 0 below A_0, or A_0 misstated.
    let a0 = doc["initial_heading_width"].as_f64().unwrap();
    assert!(a0 > 0.0 && doc["witnesses"][0]["theta_width"].as_f64() == Some(a0));
    let a = doc["witnesses"][1500]["theta_width"].as_f64().unwrap();
    for (path, value, check) in [
        ((1500, "theta_width"), a * 0.99, "invariance"),
        ((0, "theta_width"), a0 * 0.99, "invariance"),
    ] {
        let mut bad = doc.clone();
        bad["witnesses"][path.0][path.1] = serde_json::json!(value);
        seal(&mut bad);
        assert_rejected_by(&bad, check);
    }
    // The feedback bound |K(e + λ₀ε)| of the joint recursion, shrunk and re-sealed.
    let mut bad = doc.clone();
    let kq = bad["witnesses"][1500]["kq"][1].as_f64().unwrap();
    assert!(kq > 0.0);
    bad["witnesses"][1500]["kq"][1] = serde_json::json!(kq * 0.99);
    seal(&mut bad);
    assert_rejected_by(&bad, "invariance");
    let mut bad = doc.clone();
    bad["initial_heading_width"] = serde_json::json!(a0 * 0.5);
    seal(&mut bad);
    assert_rejected_by(&bad, "initial_heading_width");
    // Settings the proof's allowances do not cover, with both hashes recomputed: a negative
    // width allowance (A would shrink), a zero centre allowance, NaN, and a ρ∞ window after
    // the horizon (ρ∞ over no sample).
    assert!(TubeSettings::default().check_sound(5.0).is_ok());
    for (field, value) in [
        ("heading_width_rounding", serde_json::json!(-2e-6)),
        ("centre_rounding", serde_json::json!(0.0)),
        ("atan_rounding", serde_json::json!(1e-13)),
        ("ultimate_from", serde_json::json!(10.0)),
        ("inflation", serde_json::json!(-1e-9)),
        ("clamp_nominal", serde_json::json!(1.5)),
        ("clamp_nominal", serde_json::json!(-0.25)),
        // Above the default but not conservative: U = ‖v_cmd‖/(1 − 2ε_r) turns negative.
        ("command_rounding", serde_json::json!(0.5)),
        ("command_rounding", serde_json::json!(0.75)),
    ] {
        let mut bad = doc.clone();
        bad["inputs"]["settings"][field] = value;
        bad["input_sha256"] = serde_json::Value::String(input_hash(&bad["inputs"]));
        seal(&mut bad);
        assert_rejected_by(&bad, "settings");
    }
    let nan = TubeSettings {
        filter_rounding: f64::NAN,
        ..TubeSettings::default()
    };
    assert!(nan
        .check_sound(5.0)
        .unwrap_err()
        .contains("filter_rounding"));
    // An infinite allowance or inflation would make every bound infinite and the invariance
    // check pass vacuously (JSON cannot carry one, a library caller can).
    for (settings, name) in [
        (
            TubeSettings {
                inflation: f64::INFINITY,
                ..TubeSettings::default()
            },
            "inflation",
        ),
        (
            TubeSettings {
                speed_rounding: f64::INFINITY,
                ..TubeSettings::default()
            },
            "speed_rounding",
        ),
    ] {
        assert!(settings.check_sound(5.0).unwrap_err().contains(name));
    }
}

/// `gtrack tube --trace`: one row per grid time with the outcome's own numbers (round trip),
/// the period columns filled for every period the argument went through, and each Δ part
/// below the per-axis Δ bound it is part of.
#[test]
fn the_trace_has_the_outcomes_bounds_row_by_row() {
    let o = certified();
    let h = base().h.to_f64();
    let csv = gtrack::tube::trace_csv(o, h);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), o.tube.len() + 1);
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    for (k, line) in lines[1..].iter().enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), header.len(), "row {k}");
        let num = |name: &str| f[col(name)].parse::<f64>().unwrap();
        assert_eq!(num("rho_x_m"), o.tube[k].e[0][0]);
        assert_eq!(num("feedback_y_mps2"), o.tube[k].kq[1]);
        let reported = f[col("period_reported")] == "1";
        assert_eq!(reported, k < o.periods.len(), "row {k}");
        if reported {
            let bound = num("delta_bound_x_mps2");
            for part in ["delta_rotation_mps2", "delta_slip_mps2"] {
                assert!(num(part) > 0.0 && num(part) < bound, "row {k}: {part}");
            }
            assert!(num("command_bound_mps2") > 0.0);
        }
    }
    assert_eq!(o.periods.len(), o.tube.len() - 1);
}

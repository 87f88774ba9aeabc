//! Review evidence for the tube's joint (e, ε) recursion (`proofs/tube.md` §2–§4, §6.1): at
//! the certified S* of each simulation, admissible closed-loop runs (every realization family,
//! time-function and speed-proportional slip, started at the centre and at corners of the
//! σ(0) box) obey every component the tube claims at every sample, including the point
//! estimator's *raw* error x̂ − σ (recomputed from the logged measurement and command and
//! checked against the loop's clamped estimate) and the joint output |K(e + ½(x̂ − σ))| ≤ κ̄.
//!
//! `GTRACK_REVIEW_SEEDS` sets the seeds per family and start (default 2).

mod tube_common;
use gtrack::certificate::{input_hash, seal, tube_certificate, verify, Conclusion};
use gtrack::exact::Rational;
use gtrack::robot::{b_apply, V_MIN};
use gtrack::sim::{
    run_with, ControllerKind, Mode, Realization, RealizationKind, RunOptions, Sample, Scenario,
};
use gtrack::tube::{certify_start, tube_scenario, Start, TubeSettings, TubeState};
use tube_common::{assert_rejected_by, reference, sim_file};

/// The loop's point-estimator step (closed_loop.rs `luenberger_step`), replicated.
fn luenberger(x: [f64; 2], l: [f64; 2], y: f64, v: f64, h: f64) -> [f64; 2] {
    let f = |s: [f64; 2]| [s[1] + l[0] * (y - s[0]), v + l[1] * (y - s[0])];
    let k1 = f(x);
    let k2 = f([x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]]);
    let k3 = f([x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]]);
    let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]]);
    [
        x[0] + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
        x[1] + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
    ]
}

/// Largest ratio (observed / bound) of each claim over all runs.
#[derive(Default, Debug)]
struct Ratios {
    e_pos: f64,
    e_vel: f64,
    eps_clamped: f64,
    eps_raw: f64,
    feedback: f64,
    kq_raw: f64,
    width: f64,
    runs: usize,
    /// Samples at which the clamp moved the estimate (λ_j < 1 for some component).
    clamp_active: usize,
}

/// Requires `observed` ≤ `bound` (relative 10⁻⁹ and absolute `tol` for the truth
/// integrator's own rounding) and records the ratio.
fn ratio(slot: &mut f64, (observed, bound): (f64, f64), (what, t): (&str, f64), tol: f64) {
    assert!(
        observed <= bound * (1.0 + 1e-9) + tol,
        "t = {t}: {what} = {observed:e} > bound {bound:e}"
    );
    *slot = slot.max(observed / bound);
}

/// Checks one run's log against the tube; `x_hat` starts at the point estimator's start.
fn check_run(s: &Scenario, log: &[Sample], tube: &[TubeState], all: &mut [Ratios; 3]) {
    let h = s.h.to_f64();
    let c = |a: usize, i: usize| s.sigma0[a].center()[i].to_f64();
    let mut x_hat = [[c(0, 0), c(0, 1)], [c(1, 0), c(1, 1)]];
    let tol = 1e-12;
    for (k, row) in log.iter().enumerate() {
        let st = &tube[k];
        // Slots: t = 0 (the bounds are the box's, attained at a corner), 0 < t < 2 s, t ≥ 2 s.
        let r = &mut all[if k == 0 {
            0
        } else if row.t < 2.0 {
            1
        } else {
            2
        }];
        for (a, g) in [&s.gains.x, &s.gains.y].iter().enumerate() {
            let sigma = [row.truth[a], row.truth_vel[a]];
            let sd = [row.reference[a], row.reference[2 + a]];
            let est = [row.estimate[2 * a], row.estimate[2 * a + 1]];
            for j in 0..2 {
                // The raw estimate reproduces the loop's clamped one.
                let (lo, hi) = (row.env_lo[2 * a + j], row.env_hi[2 * a + j]);
                let clamped = x_hat[a][j].clamp(lo, hi.max(lo));
                r.clamp_active += usize::from(clamped != x_hat[a][j]);
                assert!(
                    (clamped - est[j]).abs() <= 1e-9 * (1.0 + est[j].abs()),
                    "t = {}: replicated x̂ {clamped} against the loop's σ̂ {est:?}",
                    row.t
                );
                let e = (sigma[j] - sd[j]).abs();
                let slot = if j == 0 { &mut r.e_pos } else { &mut r.e_vel };
                ratio(slot, (e, st.e[a][j]), ("|e|", row.t), tol);
                let ec = (est[j] - sigma[j]).abs();
                ratio(
                    &mut r.eps_clamped,
                    (ec, st.eps[a][j]),
                    ("|σ̂ − σ|", row.t),
                    tol,
                );
                let er = (x_hat[a][j] - sigma[j]).abs();
                ratio(&mut r.eps_raw, (er, st.eps[a][j]), ("|x̂ − σ|", row.t), tol);
            }
            let fb = g.k1 * (est[0] - sd[0]) + g.k2 * (est[1] - sd[1]);
            let allowed = st.kq[a] + 0.5 * (g.k1 * st.eps[a][0] + g.k2 * st.eps[a][1]);
            ratio(
                &mut r.feedback,
                (fb.abs(), allowed),
                ("|K(σ̂ − σ_d)|", row.t),
                tol,
            );
            let z = [
                sigma[0] - sd[0] + 0.5 * (x_hat[a][0] - sigma[0]),
                sigma[1] - sd[1] + 0.5 * (x_hat[a][1] - sigma[1]),
            ];
            let kq = (g.k1 * z[0] + g.k2 * z[1]).abs();
            ratio(&mut r.kq_raw, (kq, st.kq[a]), ("|K(e + ½ε)|", row.t), tol);
        }
        if st.theta_width < s.heading_estimate_width {
            let wid = row.theta[1] - row.theta[0];
            ratio(&mut r.width, (wid, st.theta_width), ("wid Θ", row.t), 0.0);
        }
        // The loop's command: v_cmd = B(θ̂, max(v̂, v_min))·u.
        let v_hat = 0.5 * (row.speed[0] + row.speed[1]);
        let v_cmd = b_apply(row.estimate[4], v_hat.max(V_MIN), row.u);
        for a in 0..2 {
            x_hat[a] = luenberger(x_hat[a], s.estimator_l, row.y_meas[a], v_cmd[a], h);
        }
    }
    all[0].runs += 1;
}

/// The start points tried: the box centre and (±, ±) position corners at 0.999 of the box.
fn starts(s: &Scenario) -> Vec<[f64; 4]> {
    let half = |a: usize| {
        let b = &s.sigma0[a];
        (Rational::from(&b.upper[0] - &b.lower[0]) / 2u32).to_f64() * 0.999
    };
    let mut out = vec![s.x0];
    for (sx, sy) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        let mut x0 = s.x0;
        x0[0] += sx * half(0);
        x0[1] += sy * half(1);
        out.push(x0);
    }
    out
}

fn campaign(sim: u32, scale: Rational) -> Ratios {
    let reference = reference();
    let base = Scenario::certified(sim);
    let settings = TubeSettings::default();
    let outcome = certify_start(&base, reference, Start::OnReference, &scale, &settings).unwrap();
    assert!(outcome.certified(), "sim {sim}: {:?}", outcome.verdict);
    let mut s = tube_scenario(&base, reference, Start::OnReference, &scale).unwrap();
    s.bounds = s.bounds.scaled(&scale).unwrap();
    let seeds: u64 = std::env::var("GTRACK_REVIEW_SEEDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2);
    let mut r = [Ratios::default(), Ratios::default(), Ratios::default()];
    let kinds = [
        RealizationKind::Smooth,
        RealizationKind::BangBang,
        RealizationKind::Adversarial,
    ];
    for x0 in starts(&s) {
        let mut sx = s.clone();
        sx.x0 = x0;
        for kind in kinds {
            for seed in 1..=seeds {
                // The family's own noise, then (adversarial family) noise at its bounds
                // switching sign every `switch` samples, near the loops' time constants.
                let switches: &[u32] = if kind == RealizationKind::Adversarial {
                    &[0, 1, 25, 60, 150, 400]
                } else {
                    &[0]
                };
                for (speed, &switch) in [false, true]
                    .iter()
                    .flat_map(|sp| switches.iter().map(move |w| (*sp, w)))
                {
                    let mut real = if speed {
                        Realization::draw_speed_proportional(kind, seed, &sx.bounds)
                    } else {
                        Realization::draw(kind, seed, &sx.bounds)
                    };
                    if switch > 0 {
                        real.noise_switch = switch;
                        real.noise_level = real.noise_level.map(|l| if l == 0.0 { 1.0 } else { l });
                    }
                    let mut log = Vec::new();
                    let sum = run_with(
                        &sx,
                        reference,
                        &real,
                        Mode::Certified,
                        ControllerKind::Gfbtc,
                        Some(&mut log),
                        RunOptions::default(),
                    )
                    .unwrap();
                    if sum.inadmissible.is_some() {
                        continue;
                    }
                    assert_eq!(log.len(), outcome.tube.len());
                    check_run(&sx, &log, &outcome.tube, &mut r);
                }
            }
        }
    }
    eprintln!("sim {sim}, S = {scale}, t = 0: {:?}", r[0]);
    eprintln!("sim {sim}, S = {scale}, 0 < t < 2 s: {:?}", r[1]);
    eprintln!("sim {sim}, S = {scale}, t ≥ 2 s: {:?}", r[2]);
    assert!(r[0].runs >= 10, "only {} admissible runs", r[0].runs);
    let [_, early, late] = r;
    assert!(late.e_pos > 0.0 && late.eps_raw > 0.0 && late.kq_raw > 0.0);
    early
}

#[test]
fn sim1_at_s_star_every_claim_holds_on_admissible_runs() {
    let r = campaign(1, Rational::from((19, 1024)));
    assert!(r.eps_raw > 0.0 && r.kq_raw > 0.0 && r.width > 0.0);
}

#[test]
fn sim2_at_s_star_every_claim_holds_on_admissible_runs() {
    let r = campaign(2, Rational::from((43, 4096)));
    assert!(r.eps_raw > 0.0 && r.kq_raw > 0.0 && r.width > 0.0);
}

/// A TUBE.json tampered in the joint recursion's new parts, re-sealed (input hash included)
/// so that only the re-check can refuse it: the feedback witness κ̄ at t = 0 and at the last
/// grid time, and the clamp factor λ₀ moved inside [0, 1] (sound in itself, but the witnesses
/// were computed for λ₀ = ½, so F(T) ⊆ T must fail).
#[test]
fn tampered_joint_witnesses_are_rejected() {
    let reference = reference();
    let base = Scenario::certified(1);
    let scale = Rational::from((1, 100));
    let o = certify_start(
        &base,
        reference,
        Start::OnReference,
        &scale,
        &TubeSettings::default(),
    )
    .unwrap();
    let doc = tube_certificate(
        &sim_file(1),
        base.heading_estimate_width,
        reference,
        Start::OnReference,
        &o,
        None,
    )
    .unwrap();
    assert_eq!(verify(&doc).unwrap().conclusion(), Conclusion::Verified);
    let last = o.tube.len() - 1;
    for (k, axis) in [(0, 0), (0, 1), (last, 0), (last, 1)] {
        let mut bad = doc.clone();
        let kq = bad["witnesses"][k]["kq"][axis].as_f64().unwrap();
        assert!(kq > 0.0);
        bad["witnesses"][k]["kq"][axis] = serde_json::json!(kq * (1.0 - 1e-6));
        seal(&mut bad);
        assert_rejected_by(&bad, "invariance");
    }
    for lambda0 in [0.0, 0.25, 1.0] {
        let mut bad = doc.clone();
        bad["inputs"]["settings"]["clamp_nominal"] = serde_json::json!(lambda0);
        bad["input_sha256"] = serde_json::Value::String(input_hash(&bad["inputs"]));
        seal(&mut bad);
        assert_rejected_by(&bad, "invariance");
        assert!(!verify(&bad).unwrap().failed().contains(&"settings"));
    }
}

//! The robot closed loop (section VII): containment over many admissible realizations,
//! tracking, and the paper's qualitative FBTC/GFBTC claim.

use gtrack::reference::{design, DesignOptions, ReferenceSpec};
use gtrack::sim::{
    first_admissible_seed, run, run_with, ControllerKind, Mode, Realization, RealizationKind,
    RunOptions, Scenario,
};
use std::sync::OnceLock;

fn reference() -> &'static gtrack::reference::Reference {
    static R: OnceLock<gtrack::reference::Reference> = OnceLock::new();
    R.get_or_init(|| {
        design(&ReferenceSpec::paper(), &DesignOptions::default())
            .unwrap()
            .reference
    })
}

/// Certified mode, both simulations, GFBTC: no containment violation (σ, θ, v) at any sample
/// over 50 seeds per simulation with admissible realizations (all three families).
#[test]
fn certified_envelopes_contain_the_truth_over_50_admissible_seeds() {
    for sim in [1, 2] {
        let s = Scenario::paper(sim);
        let (mut admissible, mut seed) = (0, 0u64);
        let mut worst = f64::INFINITY;
        while admissible < 50 {
            seed += 1;
            assert!(
                seed < 400,
                "too few admissible realizations in simulation {sim}"
            );
            let kind = [
                RealizationKind::Smooth,
                RealizationKind::BangBang,
                RealizationKind::Adversarial,
            ][(seed % 3) as usize];
            let r = Realization::draw(kind, seed, &s.bounds);
            let sum = run(
                &s,
                reference(),
                &r,
                Mode::Certified,
                ControllerKind::Gfbtc,
                None,
            )
            .unwrap();
            if sum.inadmissible.is_some() {
                continue;
            }
            admissible += 1;
            assert!(sum.contained(), "simulation {sim}, seed {seed}: {sum:?}");
            worst = worst.min(sum.min_margin);
        }
        println!(
            "simulation {sim}: 50 admissible runs (seeds 1..={seed}), worst σ margin {worst:.4}"
        );
        assert!(worst >= 0.0);
    }
}

/// GFBTC ends within 0.2 m of the reference and FBTC — fed the nominal model (E10) — more than
/// 1 m away, in both simulations, with the default realization of `gtrack paper` (the first
/// admissible smooth realization from seed 1 on: seed 1 in simulation 1, seed 2 in simulation
/// 2, whose seed 1 is inadmissible at t = 4.5 s). In simulation 2 the noise (|η| ≤ 0.5 m, held
/// up to 0.2 s) is in the loop's band, so the end error is a random draw; the *median* over the
/// first 30 admissible smooth realizations is asserted < 0.2 m as well, in both simulations.
#[test]
fn gfbtc_tracks_and_fbtc_diverges() {
    for (sim, tol) in [(1, 0.2), (2, 0.2)] {
        let s = Scenario::paper(sim);
        let seed = first_admissible_seed(&s, reference(), RealizationKind::Smooth, 1, 100)
            .unwrap()
            .unwrap();
        assert_eq!(seed, sim as u64, "the default realization changed");
        let r = Realization::draw(RealizationKind::Smooth, seed, &s.bounds);
        let g = run(
            &s,
            reference(),
            &r,
            Mode::Certified,
            ControllerKind::Gfbtc,
            None,
        )
        .unwrap();
        let f = run(
            &s,
            reference(),
            &r,
            Mode::Certified,
            ControllerKind::Fbtc,
            None,
        )
        .unwrap();
        println!(
            "simulation {sim}: GFBTC final error {:.3} m, FBTC final error {:.3} m",
            g.final_error, f.final_error
        );
        assert!(g.final_error < tol, "{g:?}");
        assert!(f.final_error > 1.0, "{f:?}");
        assert!(g.contained() && f.contained());
        // The median over admissible realizations.
        let mut ends: Vec<f64> = (0..400u64)
            .map(|seed| Realization::draw(RealizationKind::Smooth, seed, &s.bounds))
            .filter_map(|r| {
                let o = RunOptions {
                    stop_when_inadmissible: true,
                    ..RunOptions::default()
                };
                let x = run_with(
                    &s,
                    reference(),
                    &r,
                    Mode::Certified,
                    ControllerKind::Gfbtc,
                    None,
                    o,
                );
                x.ok().filter(|x| x.inadmissible.is_none())
            })
            .take(30)
            .map(|x| x.final_error)
            .collect();
        assert_eq!(ends.len(), 30);
        ends.sort_by(f64::total_cmp);
        let median = 0.5 * (ends[14] + ends[15]);
        let within = ends.iter().filter(|&&e| e < 0.2).count();
        println!("simulation {sim}: GFBTC median final error {median:.3} m over 30 admissible seeds, {within}/30 within 0.2 m");
        assert!(median < 0.2, "{ends:?}");
    }
}

/// Paper mode: the heading/speed corner formulas (44)–(45) miss the true θ, v (erratum E3).
#[test]
fn paper_mode_heading_bounds_are_escaped() {
    let s = Scenario::paper(1);
    let r = Realization::draw(RealizationKind::Smooth, 3, &s.bounds);
    let sum = run(
        &s,
        reference(),
        &r,
        Mode::Paper,
        ControllerKind::Gfbtc,
        None,
    )
    .unwrap();
    assert!(sum.theta_v_violations > 0, "{sum:?}");
}

/// The log has one sample per period and the hot loop's outputs are finite.
#[test]
fn log_is_complete_and_finite() {
    let s = Scenario::paper(1);
    let r = Realization::draw(RealizationKind::BangBang, 5, &s.bounds);
    let mut log = Vec::new();
    run(
        &s,
        reference(),
        &r,
        Mode::Certified,
        ControllerKind::Gfbtc,
        Some(&mut log),
    )
    .unwrap();
    assert_eq!(log.len(), s.steps() + 1);
    assert!(log
        .iter()
        .all(|x| x.env_lo.iter().chain(&x.env_hi).all(|v| v.is_finite())));
    assert!((log.last().unwrap().t - 5.0).abs() < 1e-9);
}

/// The certified configuration's observer gains are what the gain optimizer picks for the
/// loop specs it names (examples/specs/loop-sim{k}-{x,y}.toml, weights 0.2, 1): not numbers
/// typed in by hand, and each certifies (the error hull) when a run builds its observer.
#[test]
fn certified_gains_are_the_optimizers_winners_for_the_loop_specs() {
    use gtrack::observer::{optimized_gain, ObserverSpec, OptimizeSettings};
    let settings = OptimizeSettings {
        weights: Some(vec![0.2, 1.0]),
        ..OptimizeSettings::default()
    };
    for k in [1u32, 2] {
        let s = Scenario::certified(k);
        assert!(s.g.is_none());
        for (axis, name) in [(0usize, "x"), (1, "y")] {
            let path = format!(
                "{}/examples/specs/loop-sim{k}-{name}.toml",
                env!("CARGO_MANIFEST_DIR")
            );
            let spec = ObserverSpec::from_file(std::path::Path::new(&path)).expect("loop spec");
            let won = optimized_gain(&spec, &settings).expect("a certified gain");
            assert_eq!(won.l, s.l[axis], "simulation {k}, axis {name}");
            // The loop spec describes this axis: its noise and initial boxes are the run's.
            assert_eq!(spec.noise, s.noise_box(axis));
            assert_eq!(spec.initial, s.sigma0[axis]);
        }
    }
}

//! Soundness campaigns (docs/design.md §7): paper-mode escapes and their witnesses, clean certified
//! campaigns, determinism across thread counts, shard merging, admissibility.

use gtrack::falsify::{
    evaluate, merge, replay, replay_robot, run_campaign, CampaignConfig, CampaignResult,
    CampaignVerdict, Candidate, Class, FalsifyError, Inadmissible, InitialDraw, LtiRealization,
    MergeError, Objective, Shard, SignalSpec, Strategy, TargetKind, TubeClaim, Witness,
};
use gtrack::observer::ObserverSpec;
use gtrack::reference::{design, DesignOptions, ReferenceSpec};
use gtrack::sim::{
    BoxSignal, ControllerKind, Mode, Pattern, Realization, RealizationKind, Scenario,
};
use proptest::prelude::*;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

const PAPER_X: &str = include_str!("../examples/specs/paper-x.toml");

fn spec() -> ObserverSpec {
    ObserverSpec::from_toml(PAPER_X, Path::new("paper-x.toml")).unwrap()
}

fn lti(mode: Mode, runs: u64, seed: u64, strategy: Strategy) -> CampaignConfig {
    let mut c = CampaignConfig::lti(spec(), mode);
    c.runs = runs;
    c.seed = seed;
    c.strategy = strategy;
    c
}

fn robot(sim: u32, mode: Mode, runs: u64, seed: u64) -> CampaignConfig {
    let mut c = CampaignConfig::robot(sim, mode);
    c.runs = runs;
    c.seed = seed;
    c
}

fn go(cfg: &CampaignConfig) -> CampaignResult {
    run_campaign(cfg, |_| {}, &AtomicBool::new(false)).unwrap()
}

fn with_threads<T: Send>(n: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
        .install(f)
}

fn json_without_timing(r: &CampaignResult) -> String {
    r.without_timing().to_json()
}

/// Counts are consistent whatever the campaign found.
fn check_counts(r: &CampaignResult) {
    assert!(r.tally.complete);
    assert_eq!(r.tally.runs, r.tally.planned);
    assert_eq!(
        r.tally.runs,
        r.tally.admissible + r.tally.inadmissible + r.tally.failed
    );
    assert_eq!(
        r.tally.inadmissible,
        r.tally.inadmissible_reasons.values().sum::<u64>()
    );
    assert_eq!(r.tally.failed, r.tally.failures.values().sum::<u64>());
    assert!(r.tally.failures.keys().eq(r.tally.failure_examples.keys()));
    assert!(r.tally.escapes <= r.tally.admissible);
    let tube_escapes = r.tally.tube.map_or(0, |t| t.runs_violating);
    assert!(
        r.tally.escapes
            <= r.tally.sigma_escapes
                + r.tally.theta_v_escapes
                + r.tally.between_escapes
                + tube_escapes
    );
    assert!(r.tally.witnesses.len() as u64 == r.tally.escapes.min(20));
    assert!(r.tally.witnesses.iter().all(|w| w.escape));
    // Witnesses are sorted by margin, and none is below the worst margin.
    for p in r.tally.witnesses.windows(2) {
        assert!(p[0].margin <= p[1].margin);
    }
    if let (Some(wm), Some(first)) = (r.tally.worst_margin, r.tally.witnesses.first()) {
        assert!(wm <= first.margin);
    }
}

#[test]
fn lti_paper_mode_finds_the_e2_escape_and_its_witness_replays() {
    let r = go(&lti(Mode::Paper, 64, 1, Strategy::MonteCarlo));
    check_counts(&r);
    println!(
        "LTI paper: {} runs, {} escapes, worst margin {:?}",
        r.tally.runs, r.tally.escapes, r.tally.worst_margin
    );
    assert_eq!(
        r.tally.admissible, r.tally.runs,
        "LTI realizations are admissible"
    );
    assert!(r.tally.sigma_escapes > 0, "{r:#?}");
    assert!(r.tally.worst_margin.unwrap() < -0.01);
    // The worst witness, through JSON, replays bit for bit.
    let w = Witness::from_json(&r.tally.witnesses[0].to_json()).unwrap();
    assert_eq!(w, r.tally.witnesses[0]);
    let rep = replay(&w).unwrap();
    assert!(rep.reproduced && rep.escape, "{rep:?}");
    assert_eq!(rep.margin.to_bits(), w.margin.to_bits());
    assert_eq!(rep.margin, r.tally.worst_margin.unwrap());
    // The same realization against the certified observer is contained.
    let mut sound = w.clone();
    sound.mode = Mode::Certified;
    let rep = replay(&sound).unwrap();
    assert!(!rep.escape && rep.margin >= 0.0, "{rep:?}");
    // A tampered witness is not reproduced.
    let mut bad = w.clone();
    bad.margin = w.margin + 1e-12;
    assert!(!replay(&bad).unwrap().reproduced);
}

#[test]
fn lti_certified_mode_has_no_escape() {
    let restarts_moves = Strategy::Mixed {
        restarts: 2,
        moves: 6,
    };
    let r = go(&lti(Mode::Certified, 240, 2, restarts_moves));
    check_counts(&r);
    println!(
        "LTI certified: {} runs, worst margin {:?}, search {:?}",
        r.tally.runs, r.tally.worst_margin, r.tally.search
    );
    assert_eq!(r.tally.runs, 240);
    assert_eq!(r.tally.admissible, 240);
    assert_eq!(r.tally.escapes, 0, "{:#?}", r.tally.witnesses);
    assert!(r.tally.worst_margin.unwrap() >= 0.0);
    assert!(r.tally.search.chains > 0 && r.tally.search.moves > 0);
    assert_eq!(r.exit_code(), 0);
}

/// Certified LTI with Δ switching inside periods (half the draws, bang-bang among them): no
/// escape at samples or between them, and the between-sample check ran on every period.
#[test]
fn lti_certified_switching_has_no_escape_between_samples() {
    let r = go(&lti(Mode::Certified, 200, 7, Strategy::MonteCarlo));
    check_counts(&r);
    println!(
        "LTI certified switching: worst {:?}, between {:?} over {} periods",
        r.tally.worst_margin, r.tally.worst_between_margin, r.tally.between_checked
    );
    assert_eq!(r.tally.escapes, 0, "{:#?}", r.tally.witnesses);
    assert_eq!(r.tally.between_escapes, 0);
    assert!(r.tally.between_checked > 0);
    assert!(r.tally.worst_between_margin.unwrap() >= -1e-9);
}

/// A spec whose envelope is the error hull alone (the optimizer's full two-output gain: no
/// transform verifies) is attacked in certified mode; the paper's modes, which need G, are
/// refused before anything runs.
#[test]
fn lti_hull_only_spec_is_attacked_and_paper_modes_are_refused() {
    let text = include_str!("../examples/specs/chain3-two-outputs-optimized.toml");
    let s = ObserverSpec::from_toml(text, Path::new("chain3-two-outputs-optimized.toml")).unwrap();
    let mut c = CampaignConfig::lti(s.clone(), Mode::Certified);
    c.runs = 60;
    let r = go(&c);
    check_counts(&r);
    assert_eq!(r.tally.admissible, 60);
    assert_eq!(r.tally.escapes, 0, "{:#?}", r.tally.witnesses);
    assert_eq!(r.tally.between_escapes, 0);
    assert!(r.tally.between_checked > 0);
    let paper = CampaignConfig::lti(s, Mode::Paper);
    let e = run_campaign(&paper, |_| {}, &AtomicBool::new(false)).unwrap_err();
    assert!(e.to_string().contains("cooperative transform"), "{e}");
}

/// A switching candidate (bang-bang at the extremes, θ = 0.3) replays bit-exactly and is
/// contained at and between samples.
#[test]
fn lti_switching_witness_replays() {
    let mut cand = lti_candidate();
    cand.noise.pattern = Pattern::Zero;
    cand.switch = Some(gtrack::falsify::IntraSwitch {
        theta: 0.3,
        second: SignalSpec {
            pattern: Pattern::Lower,
            seed: 0,
        },
    });
    let cfg = lti(Mode::Certified, 1, 0, Strategy::MonteCarlo);
    let a = evaluate(&cfg, &Candidate::Lti(cand.clone())).unwrap();
    let b = evaluate(&cfg, &Candidate::Lti(cand.clone())).unwrap();
    assert_eq!(a.classify(1e-9), Class::Contained, "{a:?}");
    assert!(a.between_checked > 0);
    assert_eq!(a.between_margin.to_bits(), b.between_margin.to_bits());
    assert_eq!(a.margin.to_bits(), b.margin.to_bits());
}

mod between {
    use super::*;
    use gtrack::interval::Interval;
    use gtrack::observer::hull::{certify_hull, DeltaMode, HullObserver, HullSettings, HullSpec};
    use gtrack::observer::{certify, IntervalObserver, ObserverError, RBox, TightObserver};
    use gtrack::sim::{run_containment_switched, Containment, Disturbance, LinearPlant};

    /// The certified envelope at the samples, and as period box the hull of the *true* states
    /// σ(t_k), σ(t_{k+1}) (from a replica of the truth, widened by 1e−12): a box that is right
    /// at both ends of every period and wrong inside it whenever the truth leaves the hull of
    /// its end points.
    struct EndpointBox {
        tight: TightObserver,
        replica: LinearPlant,
        first: BoxSignal,
        second: Option<BoxSignal>,
        lo: Vec<f64>,
        hi: Vec<f64>,
    }

    impl IntervalObserver for EndpointBox {
        type State = <TightObserver as IntervalObserver>::State;
        fn init(&self, s: &RBox) -> Self::State {
            self.tight.init(s)
        }
        fn step(
            &mut self,
            st: &mut Self::State,
            y: &[f64],
            v: &[f64],
            d: &[Interval],
        ) -> Result<(), ObserverError> {
            let before = self.replica.state.clone();
            let first = self.first.advance().to_vec();
            match self.second.as_mut() {
                Some(s) => self.replica.step_switched(v, &first, s.advance()),
                None => self.replica.step(v, &first),
            }
            for (i, (a, b)) in before.iter().zip(&self.replica.state).enumerate() {
                self.lo[i] = a.min(*b) - 1e-12;
                self.hi[i] = a.max(*b) + 1e-12;
            }
            self.tight.step(st, y, v, d)
        }
        fn sigma_bounds(&self, st: &Self::State, lo: &mut [f64], hi: &mut [f64]) {
            self.tight.sigma_bounds(st, lo, hi)
        }
        fn period_box(&self, _: &Self::State, lo: &mut [f64], hi: &mut [f64]) -> bool {
            lo.copy_from_slice(&self.lo);
            hi.copy_from_slice(&self.hi);
            true
        }
    }

    /// 300 periods of paper-x from σ(0) = (1, 2) with Δ = Δ̄ = 1 on [t_k, t_k + θh) and, when
    /// `switching`, Δ = −1 on the rest of the period (θ = 0.3, η ≡ 0, v ≡ 0), against
    /// [`EndpointBox`].
    fn run(switching: bool) -> Containment {
        let s = spec();
        let design = certify(&s).design.unwrap();
        let hull_spec = HullSpec {
            a: s.a.clone(),
            b: s.b.clone(),
            c: s.c.clone(),
            l: design.l.clone(),
            h: s.sample_period.clone(),
            disturbance: s.disturbance.clone(),
            noise: s.noise.clone(),
            initial: s.initial.clone(),
        };
        let hd = certify_hull(&hull_spec, &HullSettings::default()).unwrap();
        let hull = HullObserver::new(std::sync::Arc::new(hd), DeltaMode::Constant).unwrap();
        let mut plant = LinearPlant::new(&s.a, &s.b, &s.c, &s.sample_period, &[1.0, 2.0]).unwrap();
        plant.set_switch(0.3).unwrap();
        let signal = |p: Pattern| BoxSignal::new(&s.disturbance, p, 0);
        let mut obs = EndpointBox {
            tight: TightObserver::new(hull, None).unwrap(),
            replica: plant.clone(),
            first: signal(Pattern::Upper),
            second: switching.then(|| signal(Pattern::Lower)),
            lo: vec![0.0; 2],
            hi: vec![0.0; 2],
        };
        let (mut first, mut second) = (signal(Pattern::Upper), signal(Pattern::Lower));
        let mut eta = BoxSignal::new(&s.noise, Pattern::Zero, 0);
        let delta: Vec<Interval> = s
            .disturbance
            .lower
            .iter()
            .zip(&s.disturbance.upper)
            .map(|(l, u)| {
                gtrack::interval::from_rational(l).convex_hull(gtrack::interval::from_rational(u))
            })
            .collect();
        let dist = Disturbance {
            first: &mut first,
            second: switching.then_some(&mut second),
        };
        let zero = |_k: usize, _y: &[f64], v: &mut [f64]| v.iter_mut().for_each(|x| *x = 0.0);
        run_containment_switched(
            &mut obs, &mut plant, &s.initial, &delta, dist, &mut eta, 300, zero, 1e-9,
        )
        .unwrap()
    }

    /// With Δ held, v is affine and x monotone (v > 0) on every period, so the true states
    /// between samples lie in the hull of the end points: nothing is flagged (the interior
    /// points lie on the true trajectory). With Δ = +1 then −1, the speed peaks at t_k + θh,
    /// θh·Δ̄ = 3e−4 above both end points: every period is caught, with exactly that margin.
    #[test]
    fn a_box_right_at_the_samples_and_wrong_inside_the_period_is_caught() {
        let held = run(false);
        assert_eq!(
            (held.violations, held.between_checked),
            (0, 300),
            "{held:?}"
        );
        assert_eq!(held.between_violations, 0, "{held:?}");
        assert!(held.between_margin > -1e-9, "{held:?}");
        let switched = run(true);
        assert_eq!(switched.violations, 0, "{switched:?}");
        assert_eq!(switched.between_violations, 300, "{switched:?}");
        assert!(
            (switched.between_margin + 3e-4).abs() < 1e-9,
            "{switched:?}"
        );
    }
}

#[test]
fn robot_certified_small_campaign_has_no_escape() {
    let r = go(&robot(1, Mode::Certified, 40, 3));
    check_counts(&r);
    println!(
        "robot sim 1 certified: {} runs, {} admissible, reasons {:?}, worst {:?}",
        r.tally.runs, r.tally.admissible, r.tally.inadmissible_reasons, r.tally.worst_margin
    );
    // Speed-proportional slip: the draws are admissible by construction (the exact check
    // after the run still judges; docs/falsify.md measures ≥ 98 % over 2,000 draws).
    assert!(r.tally.admissible >= 38, "{r:#?}");
    assert_eq!(r.tally.escapes, 0, "{:#?}", r.tally.witnesses);
    assert!(r.tally.worst_margin.unwrap() >= 0.0);
    // The admissible runs' samples are counted by the coverage.
    assert_eq!(r.tally.coverage.samples, r.tally.admissible * 5001);
}

/// Erratum E2 alone in the robot loop (`paper-noise`): the paper's Metzler envelope with only
/// the observer's noise term as printed. Certified mode runs the error hull ∩ the Metzler
/// envelope, which is narrower still than that shrunk Metzler envelope, and it must keep the
/// truth inside: its worst margin is smaller than paper-noise's, and never negative (the LTI
/// test shows E2's escape).
#[test]
fn robot_tight_envelope_is_narrower_than_paper_noise_and_holds() {
    let cert = go(&robot(1, Mode::Certified, 40, 3));
    let pn = go(&robot(1, Mode::PaperNoise, 40, 3));
    check_counts(&pn);
    let (wc, wp) = (
        cert.tally.worst_margin.unwrap(),
        pn.tally.worst_margin.unwrap(),
    );
    println!("robot sim 1: worst margin certified {wc:.4}, paper-noise {wp:.4}");
    assert!(pn.tally.admissible >= 10, "{pn:#?}");
    assert!(wc >= 0.0, "certified escaped: {wc}");
    assert!(wc < wp, "tight certified {wc} vs paper-noise {wp}");
}

#[test]
fn robot_paper_mode_escapes_through_theta_v_and_replays() {
    let r = go(&robot(1, Mode::Paper, 12, 4));
    check_counts(&r);
    println!(
        "robot sim 1 paper: {} runs, {} admissible, {} θ/v escapes, {} σ escapes, worst {:?}",
        r.tally.runs,
        r.tally.admissible,
        r.tally.theta_v_escapes,
        r.tally.sigma_escapes,
        r.tally.worst_margin
    );
    assert!(r.tally.theta_v_escapes > 0, "{r:#?}");
    assert_eq!(r.exit_code(), 1);
    let w = Witness::from_json(&r.tally.witnesses[0].to_json()).unwrap();
    assert!(w.theta_v_violations > 0);
    let rep = replay(&w).unwrap();
    assert!(rep.reproduced && rep.escape, "{rep:?}");
    assert_eq!(rep.margin.to_bits(), w.margin.to_bits());
    assert!(rep.inadmissible.is_none());
    // With a per-sample log (`gtrack simulate --replay`) the run and its verdict are the same.
    let mut log = Vec::new();
    let logged = replay_robot(&w, &mut log).unwrap();
    assert_eq!(logged.margin.to_bits(), rep.margin.to_bits());
    assert!(logged.reproduced && logged.escape);
    assert!(logged.summary.as_ref().unwrap().stopped_at.is_none());
    assert!(log.len() > 1000, "{}", log.len());
}

/// The falsifier's robot draws are speed-proportional (admissible by construction): a witness
/// stores the slip generator's parameters (`speed_slip`: gains, rates, headroom; channels 0
/// and 1 are the shapes' targets) and replays bit for bit through JSON. A realization without
/// them (time-function slip, as in witnesses written before) has no `speed_slip` key, parses
/// back to the same value and runs as before.
#[test]
fn robot_witnesses_store_the_speed_slip_and_replay_bit_for_bit() {
    let r = go(&robot(2, Mode::Paper, 6, 9));
    let w = &r.tally.witnesses[0];
    let Candidate::Robot(real) = &w.candidate else {
        panic!("a robot witness holds a robot candidate: {w:?}");
    };
    let sp = real
        .speed_slip
        .expect("the campaign's draws are speed-proportional");
    let bounds = Scenario::paper(2).bounds;
    assert!(sp.gain[0] < bounds.gamma(1).to_f64() && sp.rate[0] < bounds.gamma(4).to_f64());
    let text = w.to_json();
    assert!(text.contains("\"speed_slip\"") && text.contains("\"headroom\""));
    let back = Witness::from_json(&text).unwrap();
    assert_eq!(&back, w);
    let rep = replay(&back).unwrap();
    assert!(rep.reproduced, "{rep:?}");
    assert_eq!(rep.margin.to_bits(), w.margin.to_bits());
    // The same realization without the generator: v_t, v_s are time functions again.
    let mut old = real.clone();
    old.speed_slip = None;
    for ch in &mut old.channels[..2] {
        (ch.centre, ch.amplitude) = (0.0, 0.0);
    }
    let old_w = Witness {
        candidate: Candidate::Robot(old.clone()),
        ..w.clone()
    };
    let old_text = old_w.to_json();
    assert!(!old_text.contains("speed_slip"));
    assert_eq!(Witness::from_json(&old_text).unwrap(), old_w);
    let cfg = robot(2, Mode::Paper, 1, 0);
    let a = evaluate(&cfg, &Candidate::Robot(old.clone())).unwrap();
    let b = evaluate(&cfg, &Candidate::Robot(old)).unwrap();
    assert!(a.inadmissible.is_none(), "{a:?}");
    assert_eq!(a.margin.to_bits(), b.margin.to_bits());
}

#[test]
fn same_seed_same_result_with_one_and_two_threads() {
    let cfgs = [
        lti(
            Mode::Paper,
            60,
            5,
            Strategy::Adversarial {
                restarts: 2,
                moves: 8,
            },
        ),
        {
            let mut c = robot(2, Mode::Certified, 6, 6);
            c.strategy = Strategy::Mixed {
                restarts: 1,
                moves: 2,
            };
            c
        },
    ];
    for cfg in &cfgs {
        let one = with_threads(1, || go(cfg));
        let two = with_threads(2, || go(cfg));
        assert_eq!(one.timing.threads, 1);
        assert_eq!(two.timing.threads, 2);
        assert_eq!(json_without_timing(&one), json_without_timing(&two));
        // A different seed gives a different campaign (the comparison can fail).
        let mut other = cfg.clone();
        other.seed += 1;
        assert_ne!(
            json_without_timing(&with_threads(2, || go(&other))),
            json_without_timing(&one)
        );
    }
}

#[test]
fn merged_shards_equal_the_unsharded_campaign() {
    let mut cfg = lti(
        Mode::Paper,
        100,
        7,
        Strategy::Mixed {
            restarts: 2,
            moves: 3,
        },
    );
    let whole = go(&cfg);
    assert!(
        whole.tally.escapes > 20,
        "needs enough escapes to test the witness cap"
    );
    let shards: Vec<CampaignResult> = (0..3)
        .map(|i| {
            cfg.shard = Shard { index: i, count: 3 };
            go(&cfg)
        })
        .collect();
    assert_eq!(
        shards.iter().map(|s| s.tally.runs).sum::<u64>(),
        whole.tally.runs
    );
    assert!(shards.iter().all(|s| s.tally.runs < whole.tally.runs));
    // Merge through JSON, in a shuffled order.
    let read: Vec<CampaignResult> = [2, 0, 1]
        .iter()
        .map(|&i| CampaignResult::from_json(&shards[i].to_json()).unwrap())
        .collect();
    let merged = merge(&read).unwrap();
    assert_eq!(json_without_timing(&merged), json_without_timing(&whole));
    let wall: f64 = shards.iter().map(|s| s.timing.wall_seconds).sum();
    assert!((merged.timing.wall_seconds - wall).abs() <= 1e-9 * wall.max(1.0));
    // The unsharded result survives a JSON round trip unchanged.
    assert_eq!(CampaignResult::from_json(&whole.to_json()).unwrap(), whole);
}

#[test]
fn merge_rejects_mismatched_overlapping_and_missing_shards() {
    let mut cfg = lti(Mode::Paper, 8, 8, Strategy::MonteCarlo);
    let shard = |cfg: &mut CampaignConfig, i, k| {
        cfg.shard = Shard { index: i, count: k };
        go(cfg)
    };
    let a0 = shard(&mut cfg, 0, 2);
    let a1 = shard(&mut cfg, 1, 2);
    assert!(merge(&[a0.clone(), a1.clone()]).is_ok());
    assert_eq!(merge(&[]), Err(MergeError::Empty));
    assert!(matches!(
        merge(&[a0.clone(), a0.clone()]),
        Err(MergeError::Overlap { shard: 0, count: 2 })
    ));
    assert!(matches!(
        merge(std::slice::from_ref(&a1)),
        Err(MergeError::Missing { shard: 0, count: 2 })
    ));
    let mut other = cfg.clone();
    other.seed = 9;
    let b1 = shard(&mut other, 1, 2);
    assert!(matches!(
        merge(&[a0.clone(), b1]),
        Err(MergeError::ConfigMismatch { index: 1 })
    ));
    let mut certified = cfg.clone();
    certified.mode = Mode::Certified;
    let c1 = shard(&mut certified, 1, 2);
    assert!(matches!(
        merge(&[a0.clone(), c1]),
        Err(MergeError::ConfigMismatch { index: 1 })
    ));
    let t1 = shard(&mut cfg, 1, 3);
    assert!(matches!(
        merge(&[a0.clone(), t1]),
        Err(MergeError::ShardCount { index: 1, .. })
    ));
    let mut tampered = a1.clone();
    tampered.format = "other/0".into();
    assert!(matches!(
        merge(&[a0, tampered]),
        Err(MergeError::Format { index: 1, .. })
    ));
}

#[test]
fn inadmissible_candidates_never_count_as_escapes() {
    // Robot, paper mode: θ/v escape almost always; with a disturbance far above its bound the
    // run is inadmissible and must not count.
    let cfg = robot(1, Mode::Paper, 1, 0);
    let bounds = Scenario::paper(1).bounds;
    let mut r = Realization::draw(RealizationKind::Adversarial, 11, &bounds);
    for ch in &mut r.channels[..2] {
        ch.centre = 0.0;
    }
    let ok = evaluate(&cfg, &Candidate::Robot(r.clone())).unwrap();
    r.channels[3].centre = 10.0 * bounds.d_upper(1).to_f64();
    r.channels[3].amplitude = 0.0;
    let bad = evaluate(&cfg, &Candidate::Robot(r.clone())).unwrap();
    println!("admissible {ok:?}\ninadmissible {bad:?}");
    assert_eq!(ok.classify(1e-9), Class::Escape, "{ok:?}");
    // Run to the end, it leaves the envelope (σ and θ/v) but violates the d_x bounds (24)–(25).
    let reference = design(&ReferenceSpec::paper(), &DesignOptions::default())
        .unwrap()
        .reference;
    let full = gtrack::sim::run(
        &Scenario::paper(1),
        &reference,
        &r,
        Mode::Paper,
        ControllerKind::Gfbtc,
        None,
    )
    .unwrap();
    assert!(
        full.theta_v_violations > 0 && full.violations > 0 && full.stopped_at.is_none(),
        "{full:?}"
    );
    assert!(full.inadmissible.as_deref().unwrap().starts_with("d_x "));
    // The falsifier stops such a run as soon as it is known to be inadmissible; it never counts.
    let reason = bad.inadmissible.as_ref().unwrap();
    assert!(reason.to_string().starts_with("d_x "), "{reason}");
    // Its histogram key is the quantity and kind, the head of the message.
    assert!(reason.key().starts_with("d_x "), "{}", reason.key());
    assert!(reason
        .to_string()
        .starts_with(&format!("{} at sample ", reason.key())));
    assert_eq!(bad.classify(1e-9), Class::Inadmissible);
    // The same through a witness replay.
    let w = Witness {
        candidate: Candidate::Robot(r),
        ..witness_template(&cfg)
    };
    let rep = replay(&w).unwrap();
    assert!(!rep.escape && rep.inadmissible.is_some());

    // LTI: σ(0) outside the initial box, with the noise pattern that escapes paper mode.
    let lcfg = lti(Mode::Paper, 1, 0, Strategy::MonteCarlo);
    let mut cand = LtiRealization {
        sigma0: vec![1.0, 2.0],
        disturbance: SignalSpec {
            pattern: Pattern::Upper,
            seed: 0,
        },
        noise: SignalSpec {
            pattern: Pattern::BangBang {
                high: 978,
                low: 289,
            },
            seed: 0,
        },
        input: SignalSpec {
            pattern: Pattern::Zero,
            seed: 0,
        },
        switch: None,
    };
    let inside = evaluate(&lcfg, &Candidate::Lti(cand.clone())).unwrap();
    assert_eq!(inside.classify(1e-9), Class::Escape, "{inside:?}");
    cand.sigma0[1] = 4.2 + 1e-9;
    let outside = evaluate(&lcfg, &Candidate::Lti(cand)).unwrap();
    assert_eq!(outside.classify(1e-9), Class::Inadmissible, "{outside:?}");
}

/// An LTI candidate whose paper-mode run escapes (the E2 noise pattern).
fn lti_candidate() -> LtiRealization {
    LtiRealization {
        sigma0: vec![1.0, 2.0],
        disturbance: SignalSpec {
            pattern: Pattern::Upper,
            seed: 0,
        },
        noise: SignalSpec {
            pattern: Pattern::BangBang {
                high: 978,
                low: 289,
            },
            seed: 0,
        },
        input: SignalSpec {
            pattern: Pattern::Zero,
            seed: 0,
        },
        switch: None,
    }
}

/// Witnesses spell patterns as they always have (snake case; `lower` a variant of its own), and
/// `Lower` produces the values of `BangBang { high: 0, low: 1 }`, which it stood for before.
#[test]
fn patterns_keep_their_json_spelling_and_values() {
    let cases = [
        (
            Pattern::RandomHold { max_hold: 7 },
            r#"{"random_hold":{"max_hold":7}}"#,
        ),
        (
            Pattern::BangBang {
                high: 1515,
                low: 1514,
            },
            r#"{"bang_bang":{"high":1515,"low":1514}}"#,
        ),
        (Pattern::Upper, r#""upper""#),
        (Pattern::Lower, r#""lower""#),
        (Pattern::Zero, r#""zero""#),
    ];
    for (p, text) in cases {
        assert_eq!(serde_json::to_string(&p).unwrap(), text);
        assert_eq!(serde_json::from_str::<Pattern>(text).unwrap(), p);
    }
    let b = spec().noise;
    let mut lower = BoxSignal::new(&b, Pattern::Lower, 3);
    let mut bang = BoxSignal::new(&b, Pattern::BangBang { high: 0, low: 1 }, 3);
    let mut upper = BoxSignal::new(&b, Pattern::Upper, 3);
    for _ in 0..50 {
        let l = lower.advance().to_vec();
        assert_eq!(l, bang.advance());
        assert!(l[0] < upper.advance()[0]);
    }
}

/// A candidate of the other kind than its target is a typed error where it comes in, never a
/// run.
#[test]
fn a_candidate_of_the_other_kind_is_rejected_at_the_door() {
    let lcfg = lti(Mode::Paper, 1, 0, Strategy::MonteCarlo);
    let w = witness_template(&lcfg);
    let wrong = |e| {
        matches!(
            e,
            Err(FalsifyError::WrongTarget {
                expected: TargetKind::Lti,
                found: TargetKind::Robot,
            })
        )
    };
    assert!(wrong(replay(&w).map(|_| ())));
    assert!(wrong(evaluate(&lcfg, &w.candidate).map(|_| ())));
    assert!(matches!(
        replay_robot(&w, &mut Vec::new()),
        Err(FalsifyError::NotRobot)
    ));
    let rcfg = robot(1, Mode::Paper, 1, 0);
    assert!(matches!(
        evaluate(&rcfg, &Candidate::Lti(lti_candidate())),
        Err(FalsifyError::WrongTarget {
            expected: TargetKind::Robot,
            found: TargetKind::Lti,
        })
    ));
}

/// Ill-formed LTI candidates (as an edited witness may hold) are inadmissible, each under its
/// own histogram key.
#[test]
fn ill_formed_lti_candidates_are_inadmissible_with_their_key() {
    let lcfg = lti(Mode::Paper, 1, 0, Strategy::MonteCarlo);
    let key = |c: LtiRealization| {
        let out = evaluate(&lcfg, &Candidate::Lti(c)).unwrap();
        assert_eq!(out.classify(1e-9), Class::Inadmissible, "{out:?}");
        out.inadmissible.unwrap().key()
    };
    let mut c = lti_candidate();
    c.noise.pattern = Pattern::RandomHold { max_hold: 0 };
    assert_eq!(key(c), "noise pattern invalid");
    let mut c = lti_candidate();
    c.input.pattern = Pattern::BangBang { high: 0, low: 0 };
    assert_eq!(key(c), "input pattern invalid");
    let mut c = lti_candidate();
    c.sigma0.push(0.0);
    assert_eq!(key(c), "sigma0 has 3 entries, n = 2");
    let mut c = lti_candidate();
    c.sigma0[0] = f64::NAN;
    assert_eq!(key(c), "σ(0) outside the initial box");
}

/// The result's JSON lists the tally's fields between `shard` and `timing`, in this order.
#[test]
fn result_json_lists_its_fields_in_order() {
    let json = go(&lti(Mode::Paper, 4, 3, Strategy::MonteCarlo)).to_json();
    let top: Vec<&str> = json
        .lines()
        .filter_map(|l| l.strip_prefix("  \""))
        .filter_map(|l| l.split('"').next())
        .collect();
    assert_eq!(
        top,
        [
            "format",
            "config",
            "shard",
            "complete",
            "planned",
            "runs",
            "admissible",
            "inadmissible",
            "inadmissible_reasons",
            "failed",
            "failures",
            "failure_examples",
            "escapes",
            "sigma_escapes",
            "theta_v_escapes",
            "between_escapes",
            "between_checked",
            "worst_between_margin",
            "theta_v_informative",
            "worst_margin",
            "worst_tracking_error",
            "worst_tracking_error_all",
            "tracking_histogram",
            "worst",
            "witnesses",
            "search",
            "coverage",
            "timing",
        ]
    );
}

fn witness_template(cfg: &CampaignConfig) -> Witness {
    let r = Realization::draw(RealizationKind::Smooth, 0, &Scenario::paper(1).bounds);
    Witness {
        format: "gtrack-falsify/1".into(),
        config: cfg.summary(),
        run: 0,
        mode: cfg.mode,
        controller: cfg.controller,
        candidate: Candidate::Robot(r),
        margin: 0.0,
        sigma_violations: 0,
        theta_v_violations: 0,
        between_violations: 0,
        escape: false,
        tube_violation: None,
    }
}

#[test]
fn stop_flag_and_progress() {
    // Stopped before the start: nothing runs, the result says so.
    let cfg = lti(Mode::Paper, 50, 10, Strategy::MonteCarlo);
    let stop = AtomicBool::new(true);
    let r = run_campaign(&cfg, |_| {}, &stop).unwrap();
    assert!(!r.tally.complete);
    assert_eq!((r.tally.runs, r.tally.planned), (0, 50));
    // Stopped from the progress callback after some runs (Ctrl-C mid-campaign).
    let stop = AtomicBool::new(false);
    let calls = AtomicU64::new(0);
    let r = with_threads(1, || {
        run_campaign(
            &cfg,
            |p| {
                calls.fetch_add(1, Ordering::Relaxed);
                assert!(p.done <= p.total && p.total == 50);
                if p.done >= 10 {
                    stop.store(true, Ordering::Relaxed);
                }
            },
            &stop,
        )
        .unwrap()
    });
    assert!(!r.tally.complete);
    assert!(r.tally.runs >= 10 && r.tally.runs < 50, "{}", r.tally.runs);
    assert!(calls.load(Ordering::Relaxed) >= 10);
    // Complete campaigns report the full count at the end.
    let last = AtomicU64::new(0);
    let r = run_campaign(
        &cfg,
        |p| last.store(p.done, Ordering::Relaxed),
        &AtomicBool::new(false),
    )
    .unwrap();
    assert!(r.tally.complete);
    assert_eq!(last.load(Ordering::Relaxed), 50);
}

#[test]
fn bad_inputs_are_rejected() {
    assert!("0/0".parse::<Shard>().is_err());
    assert!("3/2".parse::<Shard>().is_err());
    assert!("1-2".parse::<Shard>().is_err());
    assert_eq!(
        "1/4".parse::<Shard>().unwrap(),
        Shard { index: 1, count: 4 }
    );
    assert!("sideways".parse::<Strategy>().is_err());
    let stop = AtomicBool::new(false);
    let mut c = robot(3, Mode::Certified, 1, 0);
    assert!(run_campaign(&c, |_| {}, &stop).is_err());
    c = lti(Mode::Paper, 1, 0, Strategy::MonteCarlo);
    c.tolerance = f64::NAN;
    assert!(run_campaign(&c, |_| {}, &stop).is_err());
    c.tolerance = 1e-9;
    c.strategy = Strategy::Adversarial {
        restarts: 0,
        moves: 3,
    };
    assert!(run_campaign(&c, |_| {}, &stop).is_err());
    c.strategy = Strategy::MonteCarlo;
    c.shard = Shard { index: 2, count: 2 };
    assert!(run_campaign(&c, |_| {}, &stop).is_err());
}

/// A campaign of no runs, or a shard of one without any, is refused before anything runs: its
/// result could only say "no escape" about nothing.
#[test]
fn campaigns_and_shards_without_runs_are_refused() {
    let stop = AtomicBool::new(false);
    let mut c = lti(Mode::Paper, 0, 0, Strategy::MonteCarlo);
    assert_eq!(c.validate(), Err(FalsifyError::NoRuns));
    assert_eq!(run_campaign(&c, |_| {}, &stop), Err(FalsifyError::NoRuns));
    c.runs = 3;
    c.shard = Shard { index: 5, count: 8 };
    assert!(matches!(
        run_campaign(&c, |_| {}, &stop),
        Err(FalsifyError::EmptyShard {
            index: 5,
            count: 8,
            tasks: 3,
            per_task: 1
        })
    ));
    c.shard = Shard { index: 2, count: 8 };
    assert_eq!(c.validate(), Ok(()));
    // Adversarial tasks are chains of restarts + moves runs: 40 runs are 2 tasks of 32.
    c.runs = 40;
    c.strategy = "adversarial".parse().unwrap();
    c.shard = Shard { index: 2, count: 4 };
    assert!(matches!(
        c.validate(),
        Err(FalsifyError::EmptyShard {
            tasks: 2,
            per_task: 32,
            ..
        })
    ));
    c.shard = Shard { index: 1, count: 4 };
    assert_eq!(c.validate(), Ok(()));
    // Strategy names in any case.
    assert_eq!("MC".parse::<Strategy>(), Ok(Strategy::MonteCarlo));
    assert!(matches!(
        "Mixed".parse::<Strategy>(),
        Ok(Strategy::Mixed { .. })
    ));
}

/// Exit 0 needs every planned run done and at least one admissible; an escape stands even in
/// a stopped campaign.
#[test]
fn a_campaign_verdict_cannot_pass_vacuously() {
    let clean = go(&lti(Mode::Certified, 6, 1, Strategy::MonteCarlo));
    assert_eq!(clean.verdict(), CampaignVerdict::NoEscape { admissible: 6 });
    assert_eq!(clean.exit_code(), 0);
    // Stopped before the start, and stopped midway.
    let stopped = run_campaign(
        &lti(Mode::Certified, 6, 1, Strategy::MonteCarlo),
        |_| {},
        &AtomicBool::new(true),
    )
    .unwrap();
    assert_eq!(
        stopped.verdict(),
        CampaignVerdict::Incomplete {
            runs: 0,
            planned: 6
        }
    );
    assert_eq!(stopped.exit_code(), 3);
    let mut cfg = lti(Mode::Certified, 40, 1, Strategy::MonteCarlo);
    let stop = AtomicBool::new(false);
    cfg.shard = Shard { index: 0, count: 2 };
    let part0 = with_threads(1, || {
        run_campaign(
            &cfg,
            |p| {
                if p.done >= 5 {
                    stop.store(true, Ordering::Relaxed);
                }
            },
            &stop,
        )
        .unwrap()
    });
    assert!(matches!(
        part0.verdict(),
        CampaignVerdict::Incomplete { planned: 20, .. }
    ));
    // A merge with a stopped part has no verdict, however complete the other parts are.
    cfg.shard = Shard { index: 1, count: 2 };
    let part1 = go(&cfg);
    assert_eq!(part1.exit_code(), 0);
    let merged = merge(&[part0, part1]).unwrap();
    assert!(!merged.tally.complete);
    assert!(matches!(
        merged.verdict(),
        CampaignVerdict::Incomplete { planned: 40, .. }
    ));
    assert_eq!(merged.exit_code(), 3);
    // Every run done, none admissible: nothing was tested.
    let mut none = clean.clone();
    none.tally.inadmissible = none.tally.admissible;
    none.tally.admissible = 0;
    assert_eq!(none.verdict(), CampaignVerdict::NoAdmissibleRun { runs: 6 });
    assert_eq!(none.exit_code(), 3);
    // A paper-mode campaign stopped after its first escapes: the escapes stand (exit 1).
    let stop = AtomicBool::new(false);
    let escaped = with_threads(1, || {
        run_campaign(
            &lti(Mode::Paper, 200, 1, Strategy::MonteCarlo),
            |p| {
                if p.escapes > 0 {
                    stop.store(true, Ordering::Relaxed);
                }
            },
            &stop,
        )
        .unwrap()
    });
    assert!(!escaped.tally.complete);
    assert!(matches!(escaped.verdict(), CampaignVerdict::Escape { .. }));
    assert_eq!(escaped.exit_code(), 1);
}

/// A witness's `mode` and `controller` are read in any case, with `-` or `_` (the docs say
/// `certified`; serde writes `Certified`).
#[test]
fn witness_names_are_read_in_any_spelling() {
    let cfg = lti(Mode::Paper, 1, 0, Strategy::MonteCarlo);
    let json = witness_template(&cfg).to_json();
    assert!(json.contains("\"mode\": \"Paper\"") && json.contains("\"controller\": \"Gfbtc\""));
    for (name, mode) in [
        ("certified", Mode::Certified),
        ("CERTIFIED", Mode::Certified),
        ("paper-noise", Mode::PaperNoise),
        ("PaperNoise", Mode::PaperNoise),
    ] {
        let edited = json
            .replace("\"mode\": \"Paper\"", &format!("\"mode\": \"{name}\""))
            .replace("\"Gfbtc\"", "\"FBTC\"");
        let w = Witness::from_json(&edited).unwrap();
        assert_eq!((w.mode, w.config.mode), (mode, mode), "{name}");
        assert_eq!(w.controller, ControllerKind::Fbtc);
    }
    let bad = json.replace("\"mode\": \"Paper\"", "\"mode\": \"papers\"");
    let err = Witness::from_json(&bad).unwrap_err();
    assert!(err.to_string().contains("unknown mode \"papers\""), "{err}");
}

/// A violated symmetric bound |v_t| ≤ γ₁|v| reports the allowed range [−b, b] it was checked
/// against, with the value outside it.
#[test]
fn a_symmetric_violation_reports_its_symmetric_range() {
    let cfg = robot(1, Mode::Certified, 1, 0);
    let bounds = Scenario::paper(1).bounds;
    let mut r = Realization::draw(RealizationKind::Smooth, 3, &bounds);
    r.channels[0].centre = 1.0;
    r.channels[0].amplitude = 0.0;
    let out = evaluate(&cfg, &Candidate::Robot(r)).unwrap();
    let Some(Inadmissible::Violation(v)) = &out.inadmissible else {
        panic!("{out:?}");
    };
    assert_eq!(v.quantity.to_string(), "v_t", "{v}");
    assert!(
        v.allowed_upper > 0.0 && v.allowed_lower == -v.allowed_upper,
        "{v}"
    );
    assert!(v.value.abs() > v.allowed_upper, "{v}");
    assert!(
        v.to_string().ends_with(&format!(
            "allowed [{:e}, {:e}]",
            -v.allowed_upper, v.allowed_upper
        )),
        "{v}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Replays are bit-exact only if a witness's numbers survive JSON: any binary64 realization
    /// parameter and any margin (±∞, NaN included) read back to the same bits.
    #[test]
    fn witness_numbers_survive_json(
        bits in proptest::collection::vec(any::<u64>(), 30),
        margin_bits in any::<u64>(),
        special in 0u8..4,
    ) {
        let cfg = lti(Mode::Paper, 1, 0, Strategy::MonteCarlo);
        let mut w = witness_template(&cfg);
        let Candidate::Robot(r) = &mut w.candidate else { unreachable!() };
        let finite = |b: u64| {
            let x = f64::from_bits(b);
            if x.is_finite() { x } else { f64::from_bits(b & !(0x7ff << 52)) }
        };
        for (j, ch) in r.channels.iter_mut().enumerate() {
            ch.centre = finite(bits[5 * j]);
            ch.amplitude = finite(bits[5 * j + 1]);
            ch.omega = finite(bits[5 * j + 2]);
            ch.phase = finite(bits[5 * j + 3]);
            ch.sat_gain = finite(bits[5 * j + 4]);
        }
        w.margin = match special {
            0 => f64::INFINITY,
            1 => f64::NEG_INFINITY,
            _ => finite(margin_bits),
        };
        let back = Witness::from_json(&w.to_json()).unwrap();
        let (Candidate::Robot(a), Candidate::Robot(b)) = (&w.candidate, &back.candidate) else {
            unreachable!()
        };
        for (x, y) in a.channels.iter().zip(&b.channels) {
            prop_assert_eq!(x.centre.to_bits(), y.centre.to_bits());
            prop_assert_eq!(x.amplitude.to_bits(), y.amplitude.to_bits());
            prop_assert_eq!(x.omega.to_bits(), y.omega.to_bits());
            prop_assert_eq!(x.phase.to_bits(), y.phase.to_bits());
            prop_assert_eq!(x.sat_gain.to_bits(), y.sat_gain.to_bits());
        }
        prop_assert_eq!(back.margin.to_bits(), w.margin.to_bits());
    }
}

/// `--scale` and the worst tracking error of robot campaigns.
mod tracking {
    use super::*;
    use gtrack::exact::Rational;
    use gtrack::falsify::{Target, TargetSummary, TrackingError, TRACKING_EDGES};
    use gtrack::sim::{run_with, ObserverGains, RunOptions, Sample, TRACKING_FROM};

    /// A Monte Carlo campaign of simulation 1, certified mode, at `scale`.
    fn scaled(runs: u64, seed: u64, scale: Rational) -> CampaignConfig {
        let mut c = robot(1, Mode::Certified, runs, seed);
        c.target = Target::Robot {
            sim: 1,
            gains: ObserverGains::Optimized,
            scale,
        };
        c
    }

    fn tenth() -> Rational {
        Rational::from((1, 10))
    }

    /// Runs 0..runs of `cfg`, each alone as the shard i/runs (Monte Carlo: one run per task),
    /// and returns the realization of every admissible run (the shard's worst witness).
    fn admissible_realizations(cfg: &CampaignConfig) -> Vec<Realization> {
        (0..cfg.runs)
            .filter_map(|i| {
                let mut c = cfg.clone();
                c.shard = Shard {
                    index: i,
                    count: cfg.runs,
                };
                let r = go(&c);
                assert_eq!(r.tally.runs, 1);
                r.tally.worst.map(|w| match w.candidate {
                    Candidate::Robot(r) => r,
                    other => panic!("not a robot candidate: {other:?}"),
                })
            })
            .collect()
    }

    /// Per axis, max |x − x_d| and |y − y_d| over the logged samples with t ≥ `from`, read from
    /// the log of a plain `sim::run_with` (not from any summary field).
    fn max_from_log(log: &[Sample], from: f64) -> [f64; 2] {
        log.iter()
            .filter(|s| s.t >= from - 1e-9)
            .fold([0.0f64; 2], |m, s| {
                [
                    m[0].max((s.truth[0] - s.reference[0]).abs()),
                    m[1].max((s.truth[1] - s.reference[1]).abs()),
                ]
            })
    }

    /// The worst tracking error of a small campaign at scale 1/10 is the per-axis maximum over
    /// its admissible runs, each re-run independently with `sim::run_with` at the scaled
    /// bounds and measured on its log; the scale is in the result and the draws honour it.
    #[test]
    fn worst_tracking_error_is_the_max_over_the_admissible_runs() {
        let cfg = scaled(10, 5, tenth());
        let whole = go(&cfg);
        check_counts(&whole);
        assert!(whole.tally.admissible >= 8, "{:#?}", whole.tally);
        assert_eq!(whole.tally.escapes, 0);
        let TargetSummary::Robot { scale, .. } = &whole.config.target else {
            panic!("robot target")
        };
        assert_eq!(scale, "1/10");
        let rs = admissible_realizations(&cfg);
        assert_eq!(rs.len() as u64, whole.tally.admissible);
        let mut s = Scenario::for_mode(1, Mode::Certified, ObserverGains::Optimized);
        s.bounds = s.bounds.scaled(&tenth()).unwrap();
        let reference = design(&ReferenceSpec::paper(), &DesignOptions::default())
            .unwrap()
            .reference;
        let (mut settled, mut all) = ([0.0f64; 2], [0.0f64; 2]);
        let mut bins = vec![0u64; TRACKING_EDGES.len() + 1];
        for r in &rs {
            let mut log = Vec::new();
            let opts = RunOptions {
                tolerance: cfg.tolerance,
                ..RunOptions::default()
            };
            let sum = run_with(
                &s,
                &reference,
                r,
                Mode::Certified,
                cfg.controller,
                Some(&mut log),
                opts,
            )
            .unwrap();
            assert!(sum.inadmissible.is_none(), "{:?}", sum.inadmissible);
            let (a, b) = (max_from_log(&log, TRACKING_FROM), max_from_log(&log, 0.0));
            settled = [settled[0].max(a[0]), settled[1].max(a[1])];
            let e = a[0].max(a[1]);
            bins[TRACKING_EDGES.partition_point(|&edge| edge < e)] += 1;
            all = [all[0].max(b[0]), all[1].max(b[1])];
        }
        let pair = |[x, y]: [f64; 2]| TrackingError { x, y };
        assert_eq!(whole.tally.worst_tracking_error, Some(pair(settled)));
        assert_eq!(whole.tally.worst_tracking_error_all, Some(pair(all)));
        // The histogram counts every admissible run once, in the bin of its own settled error.
        let hist = &whole.tally.tracking_histogram;
        assert_eq!(hist.runs, bins);
        assert_eq!(hist.edges, TRACKING_EDGES.to_vec());
        assert_eq!(hist.total(), whole.tally.admissible);
        assert_eq!(hist.at_most(100.0), Some(hist.total() - hist.runs[8]));
        assert_eq!(hist.at_most(0.3), None);
        // The initial error of the box dominates the whole-run figure.
        assert!(
            all[0] > settled[0] && all[1] > settled[1],
            "{all:?} {settled:?}"
        );
    }

    /// Max |w_s(t)| and |d_x(t)| of a realization over the 5 s run.
    fn peak_slip(r: &Realization) -> [f64; 2] {
        (0..=500).fold([0.0f64; 2], |m, k| {
            let v = r.slip(0.01 * k as f64);
            [m[0].max(v.w_s.abs()), m[1].max(v.d_x.abs())]
        })
    }

    /// At scale 1/10 the draws are admissible and their slip is a tenth: the speed-proportional
    /// gains are 0.98·γ/10, and w_s, d_x stay within the scaled bounds, which the same
    /// campaign at scale 1 exceeds. A witness replays at its scale.
    #[test]
    fn scale_a_tenth_draws_admissible_smaller_slip() {
        let b = Scenario::paper(1).bounds;
        let (g1, g3, d1) = (
            b.gamma(1).to_f64(),
            b.gamma(3).to_f64(),
            b.d_upper(1).to_f64(),
        );
        let small = admissible_realizations(&scaled(6, 9, tenth()));
        let large = admissible_realizations(&scaled(6, 9, Rational::from(1)));
        assert!(
            small.len() >= 5 && large.len() >= 5,
            "{} {}",
            small.len(),
            large.len()
        );
        let peak = |rs: &[Realization]| {
            rs.iter()
                .map(peak_slip)
                .fold([0.0f64; 2], |m, p| [m[0].max(p[0]), m[1].max(p[1])])
        };
        let (ps, pl) = (peak(&small), peak(&large));
        assert!(
            ps[0] <= 0.1 * g3 && ps[1] <= 0.1 * d1.abs() * 1.0001,
            "{ps:?}"
        );
        assert!(pl[0] > 0.1 * g3 && pl[1] > 0.1 * d1.abs(), "{pl:?}");
        for r in &small {
            let gain = r.speed_slip.expect("speed-proportional slip").gain[0];
            assert!((gain - 0.98 * 0.1 * g1).abs() <= 1e-12, "{gain}");
        }
        // A witness of the scaled campaign replays bit for bit at its scale.
        let w = go(&scaled(3, 9, tenth())).tally.worst.unwrap();
        let w = Witness::from_json(&w.to_json()).unwrap();
        assert!(replay(&w).unwrap().reproduced);
    }

    /// Two shards merge to the unsharded campaign, tracking errors included, in either order;
    /// shards of another scale do not merge; a result written before `scale` and the tracking
    /// fields existed still parses (scale 1, no tracking figures).
    #[test]
    fn merged_shards_keep_the_worst_tracking_error_and_old_results_parse() {
        let mut cfg = scaled(8, 2, tenth());
        let whole = go(&cfg);
        let shards: Vec<CampaignResult> = (0..2)
            .map(|i| {
                cfg.shard = Shard { index: i, count: 2 };
                CampaignResult::from_json(&go(&cfg).to_json()).unwrap()
            })
            .collect();
        let (a, b) = (
            shards[0].tally.worst_tracking_error.unwrap(),
            shards[1].tally.worst_tracking_error.unwrap(),
        );
        assert_ne!(
            a, b,
            "shards with equal worst errors would not test the max"
        );
        let max = TrackingError {
            x: a.x.max(b.x),
            y: a.y.max(b.y),
        };
        for order in [[0, 1], [1, 0]] {
            let m = merge(&[shards[order[0]].clone(), shards[order[1]].clone()]).unwrap();
            assert_eq!(json_without_timing(&m), json_without_timing(&whole));
            assert_eq!(m.tally.worst_tracking_error, Some(max));
        }
        let mut other = scaled(8, 2, Rational::from(1));
        other.shard = Shard { index: 1, count: 2 };
        assert_eq!(
            merge(&[shards[0].clone(), go(&other)]),
            Err(MergeError::ConfigMismatch { index: 1 })
        );
        // An old result: no `scale`, no tracking fields.
        let mut v: serde_json::Value =
            serde_json::from_str(&go(&robot(1, Mode::Certified, 2, 2)).to_json()).unwrap();
        let obj = v.as_object_mut().unwrap();
        obj.remove("worst_tracking_error");
        obj.remove("worst_tracking_error_all");
        obj.remove("tracking_histogram");
        obj["config"]["target"]
            .as_object_mut()
            .unwrap()
            .remove("scale");
        let old = CampaignResult::from_json(&v.to_string()).unwrap();
        assert!(old.tally.worst_tracking_error.is_none());
        assert!(matches!(&old.config.target, TargetSummary::Robot { scale, .. } if scale == "1"));
        assert_eq!(old.config, go(&robot(1, Mode::Certified, 2, 2)).config);
    }
}

/// `--objective tracking`: the chains climb the settled tracking error instead of descending
/// the margin. The same chain (seed, draws) takes other moves under the two objectives, the
/// objective is in the result (and absent for the default, so earlier results read the same),
/// shards of different objectives do not merge, and Monte Carlo or LTI campaigns refuse it.
#[test]
fn the_tracking_objective_steers_the_chains_and_is_recorded() {
    let mut c = robot(1, Mode::Certified, 13, 4);
    c.target = gtrack::falsify::Target::Robot {
        sim: 1,
        gains: gtrack::sim::ObserverGains::Optimized,
        scale: gtrack::exact::parse_rational("1/50").unwrap(),
    };
    c.strategy = Strategy::Adversarial {
        restarts: 1,
        moves: 12,
    };
    let by_margin = go(&c);
    c.objective = Objective::Tracking;
    let by_tracking = go(&c);
    check_counts(&by_tracking);
    // The first draw is the same run; what the chain keeps afterwards is not.
    assert_eq!(by_margin.tally.search.moves, by_tracking.tally.search.moves);
    let worst = |r: &CampaignResult| {
        let w = r.tally.worst_tracking_error.as_ref().unwrap();
        (w.x, w.y, r.tally.worst_margin)
    };
    assert_ne!(worst(&by_margin), worst(&by_tracking));
    let margin_json = json_without_timing(&by_margin);
    let tracking_json = json_without_timing(&by_tracking);
    assert!(!margin_json.contains("objective"));
    assert!(tracking_json.contains("\"objective\": \"tracking\""));
    let back = CampaignResult::from_json(&tracking_json).unwrap();
    assert_eq!(back.config.objective, Objective::Tracking);
    assert!(merge(&[by_margin, by_tracking]).is_err());
    // Nothing to steer: refused before anything runs.
    let stop = AtomicBool::new(false);
    c.strategy = Strategy::MonteCarlo;
    let err = run_campaign(&c, |_| {}, &stop).unwrap_err();
    assert!(format!("{err}").contains("tracking and tube objectives"));
    let mut l = lti(
        Mode::Paper,
        4,
        0,
        Strategy::Adversarial {
            restarts: 1,
            moves: 3,
        },
    );
    l.objective = Objective::Tracking;
    assert!(run_campaign(&l, |_| {}, &stop).is_err());
    assert!("Tracking".parse::<Objective>() == Ok(Objective::Tracking));
    assert!("deepest".parse::<Objective>().is_err());
}

/// A campaign held against a tube counts every admissible run's samples above it, and a run
/// with one is an escape with a witness: a tube of 1 mm (far below the initial error) is left
/// by every run, one of 10 m by none; a tube on another grid is refused before any run.
/// `--initial box` draws each run's start inside the σ(0) box (every draw admissible, the
/// starts differ), and the start is stored in the candidate.
#[test]
fn a_tube_is_held_against_every_sample_and_a_run_above_it_escapes() {
    let file = gtrack::sim::ScenarioFile::from_file(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/scenarios/tube-sim1.toml"
    )))
    .unwrap();
    let scale = gtrack::exact::parse_rational("19/1024").unwrap();
    let mut c = robot(1, Mode::Certified, 3, 9);
    c.target = gtrack::falsify::Target::Scenario {
        gains: file.default_gains(),
        file: Box::new(file),
        scale: scale.clone(),
    };
    c.initial = InitialDraw::Box;
    let claim = |rho: f64, n: usize| TubeClaim {
        rho: vec![[rho, rho]; n].into(),
        scale: scale.clone(),
        document_sha256: "test".into(),
        covers: None,
    };
    c.tube = Some(claim(1e-3, 5001));
    let tight = go(&c);
    check_counts(&tight);
    let t = tight.tally.tube.unwrap();
    assert_eq!((t.runs, t.runs_violating), (3, 3));
    assert!(t.violations > 0 && t.worst_ratio > 1.0);
    assert_eq!(tight.tally.escapes, 3);
    assert_eq!(tight.verdict(), CampaignVerdict::Escape { escapes: 3 });
    assert_eq!(tight.tally.witnesses.len(), 3);
    let starts: Vec<[f64; 4]> = tight
        .tally
        .witnesses
        .iter()
        .map(|w| match &w.candidate {
            Candidate::Robot(r) => r.start.unwrap(),
            _ => panic!("robot witness expected"),
        })
        .collect();
    assert!(starts[0] != starts[1] && starts[1] != starts[2]);
    // The witness keeps its first sample above the tube, and the replay (which holds the run
    // against that one ρ) reproduces it; a witness whose recorded error was edited does not.
    let w = &tight.tally.witnesses[0];
    let v = w.tube_violation.unwrap();
    assert!(v.error > v.rho && v.rho == 1e-3);
    assert!(replay(w).unwrap().reproduced);
    let mut edited = w.clone();
    edited.tube_violation = Some(gtrack::falsify::TubeViolation {
        error: v.error * 2.0,
        ..v
    });
    assert!(!replay(&edited).unwrap().reproduced);
    c.tube = Some(claim(10.0, 5001));
    let loose = go(&c);
    let t = loose.tally.tube.unwrap();
    assert_eq!((t.runs, t.violations, t.samples), (3, 0, 3 * 2 * 5001));
    assert!(t.worst_ratio < 0.01 && t.worst_ratio_settled <= t.worst_ratio);
    assert_eq!(loose.tally.escapes, 0);
    assert_eq!(loose.config.tube.as_deref(), Some("test"));
    // Shards merge to the same tube tally, and a shard held against another tube does not
    // merge.
    let shard = |index: u64| {
        let mut p = c.clone();
        p.shard = Shard { index, count: 2 };
        go(&p)
    };
    let merged = merge(&[shard(1), shard(0)]).unwrap();
    assert_eq!(merged.tally.tube, loose.tally.tube);
    let mut other = c.clone();
    other.tube = Some(TubeClaim {
        document_sha256: "another".into(),
        ..claim(10.0, 5001)
    });
    other.shard = Shard { index: 1, count: 2 };
    assert!(merge(&[shard(0), go(&other)]).is_err());
    c.tube = Some(claim(10.0, 5000));
    let stop = AtomicBool::new(false);
    let err = run_campaign(&c, |_| {}, &stop).unwrap_err();
    assert!(format!("{err}").contains("grid times"), "{err}");
}

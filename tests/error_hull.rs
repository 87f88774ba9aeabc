//! The error-hull envelope (`gtrack::observer::hull`, `proofs/error-hull.md`).
//!
//! * Containment, property-tested against **exact rational trajectories**: nilpotent A (double
//!   and triple integrator), Δ piecewise constant and switching inside the sampling periods,
//!   exact integration, η chosen so that the binary64 measurement is exact; the envelope at
//!   every sample and the period box at the switch times and interior points must contain the
//!   exact state. Constant and time-varying Δ boxes, off-centre boxes.
//! * The brief's numbers: paper-x, the triple integrator and the complex-pole gain.
//! * The checker: the record of a design is certified; a too-small width, a tampered κ or
//!   tail, a non-binary64 number are not.
//! * Run-time refusals: residual budget, Δ radius, σ(0) box.

// Matrix code reads best with explicit indices, as in the library.
#![allow(clippy::needless_range_loop)]

use gtrack::exact::{parse_rational as q, RMat, Rational};
use gtrack::interval::{contains_rational, Interval};
use gtrack::observer::hull::{
    certify_hull, check_hull_certificate, continuous_floor_reference, exact_decimal, DeltaMode,
    HullDesign, HullObserver, HullRefutation, HullSettings, HullSpec, HullState, HullStepError,
};
use gtrack::observer::RBox;
use gtrack::Verdict;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::sync::{Arc, OnceLock};

fn rbox(lo: &[&str], hi: &[&str]) -> RBox {
    RBox::new(
        lo.iter().map(|s| q(s).unwrap()).collect(),
        hi.iter().map(|s| q(s).unwrap()).collect(),
    )
    .unwrap()
}

/// A chain of n integrators with y = σ₁ and Δ on the last state.
fn chain_spec(l: &[&str], h: &str, delta: (&str, &str), initial: (&[&str], &[&str])) -> HullSpec {
    let n = l.len();
    let mut a = RMat::zeros(n, n);
    for i in 0..n - 1 {
        a[(i, i + 1)] = Rational::from(1);
    }
    let mut b = RMat::zeros(n, 1);
    b[(n - 1, 0)] = Rational::from(1);
    let mut c = RMat::zeros(1, n);
    c[(0, 0)] = Rational::from(1);
    let l = RMat::from_rows(l.iter().map(|x| vec![q(x).unwrap()]).collect()).unwrap();
    HullSpec {
        a,
        b,
        c,
        l,
        h: q(h).unwrap(),
        disturbance: rbox(&[delta.0], &[delta.1]),
        noise: rbox(&["-0.1"], &["0.1"]),
        initial: rbox(initial.0, initial.1),
    }
}

fn paper_x(h: &str) -> HullSpec {
    chain_spec(
        &["25", "150"],
        h,
        ("-1", "1"),
        (&["-2", "0.2"], &["4", "4.2"]),
    )
}

/// Designs shared by the property tests (h = 1/100 keeps the tables short).
fn double_design() -> &'static Arc<HullDesign> {
    static D: OnceLock<Arc<HullDesign>> = OnceLock::new();
    D.get_or_init(|| {
        // An asymmetric Δ design box: the observer is driven by each period's own centre.
        let spec = chain_spec(
            &["25", "150"],
            "0.01",
            ("-0.5", "1.5"),
            (&["-1", "0"], &["1", "2"]),
        );
        Arc::new(certify_hull(&spec, &HullSettings::default()).unwrap())
    })
}

/// Poles −1 ± 2i (rotation terms in the majorant); a coarse tail tolerance keeps K short, so
/// that the runs below pass K and exercise the truncated recursion and the old-radius tail.
fn complex_design() -> &'static Arc<HullDesign> {
    static D: OnceLock<Arc<HullDesign>> = OnceLock::new();
    D.get_or_init(|| {
        let spec = chain_spec(
            &["2", "5"],
            "0.01",
            ("-1", "1"),
            (&["-1", "-1"], &["1", "1"]),
        );
        let settings = HullSettings {
            tail_tolerance: 1e-2,
            ..HullSettings::default()
        };
        let d = certify_hull(&spec, &settings).unwrap();
        assert!(!d.majorant().unwrap().basis().rotation.is_empty());
        Arc::new(d)
    })
}

/// n = 4, m = p = 2: two double integrators, the second's velocity also driving the first
/// position (A strictly upper triangular, so nilpotent), A − LC block triangular with poles
/// −10, −15, −4, −5.
fn mimo_design() -> &'static Arc<HullDesign> {
    static D: OnceLock<Arc<HullDesign>> = OnceLock::new();
    D.get_or_init(|| {
        let spec = HullSpec {
            a: RMat::parse(&[
                &["0", "1", "0", "1/2"],
                &["0", "0", "0", "0"],
                &["0", "0", "0", "1"],
                &["0", "0", "0", "0"],
            ])
            .unwrap(),
            b: RMat::parse(&[&["0", "0"], &["1", "0"], &["0", "0"], &["0", "1"]]).unwrap(),
            c: RMat::parse(&[&["1", "0", "0", "0"], &["0", "0", "1", "0"]]).unwrap(),
            l: RMat::parse(&[&["25", "0"], &["150", "0"], &["0", "9"], &["0", "20"]]).unwrap(),
            h: q("0.01").unwrap(),
            disturbance: rbox(&["-1", "-0.25"], &["1", "0.75"]),
            noise: rbox(&["-0.1", "-0.05"], &["0.1", "0.05"]),
            initial: rbox(&["-1", "-1", "-1", "-1"], &["1", "1", "1", "1"]),
        };
        Arc::new(certify_hull(&spec, &HullSettings::default()).unwrap())
    })
}

fn triple_design() -> &'static Arc<HullDesign> {
    static D: OnceLock<Arc<HullDesign>> = OnceLock::new();
    D.get_or_init(|| {
        let spec = chain_spec(
            &["9", "26", "24"],
            "0.01",
            ("-1", "1"),
            (&["-1", "-1", "-1"], &["1", "1", "1"]),
        );
        Arc::new(certify_hull(&spec, &HullSettings::default()).unwrap())
    })
}

// ---------------------------------------------------------------------------------------------
// Exact trajectories
// ---------------------------------------------------------------------------------------------

/// σ(t + τ) = e^{Aτ}σ(t) + ∫₀^τ e^{A(τ−s)}B u ds for nilpotent A and constant u, exactly:
/// Σ_k A^k τ^k/k! σ + Σ_k A^k B u τ^{k+1}/(k+1)!.
fn flow(a: &RMat, b: &RMat, x: &[Rational], u: &[Rational], tau: &Rational) -> Vec<Rational> {
    let n = x.len();
    let bu = b.mul(&RMat::column(u.to_vec())).unwrap();
    let mut out = vec![Rational::new(); n];
    let mut ak = RMat::identity(n);
    let mut fact = Rational::from(1);
    let mut tk = Rational::from(1);
    for k in 0..=n {
        // term A^k τ^k/k! σ and A^k B u τ^{k+1}/(k+1)!
        let ax = ak.mul(&RMat::column(x.to_vec())).unwrap();
        let abu = ak.mul(&bu).unwrap();
        let tk1 = Rational::from(&tk * tau);
        let fact1 = &fact * Rational::from(k as u32 + 1);
        for i in 0..n {
            out[i] += Rational::from(&ax[(i, 0)] * &tk) / &fact;
            out[i] += Rational::from(&abu[(i, 0)] * &tk1) / &fact1;
        }
        ak = ak.mul(a).unwrap();
        tk = tk1;
        fact = fact1;
    }
    out
}

/// One Δ channel on one period: held input, box centre and radius (binary64), and the value
/// on each piece as t ∈ [−1, 1] of the radius.
#[derive(Clone, Debug)]
struct Channel {
    v: f64,
    centre: f64,
    radius: f64,
    values: Vec<Rational>,
}

/// One period's realization: switch fractions in (0, 1), shared by the channels, and the noise
/// of each output as a fraction in [−0.9, 0.9] of its half-width.
#[derive(Clone, Debug)]
struct Period {
    channels: Vec<Channel>,
    switches: Vec<Rational>,
    noise: Vec<Rational>,
}

fn frac() -> impl Strategy<Value = Rational> {
    (1i64..1000).prop_map(|p| Rational::from((p, 1000)))
}

fn signed_unit() -> impl Strategy<Value = Rational> {
    prop_oneof![
        1 => Just(Rational::from(-1)),
        1 => Just(Rational::from(1)),
        3 => (-1000i64..=1000).prop_map(|p| Rational::from((p, 1000))),
    ]
}

/// A channel with design centre `c0` and radius `r`. `constant`: the radius is the design
/// radius; otherwise in [0, 2r]. The centre moves by up to 0.64 of the radius each way (the
/// robot's case).
fn channel(c0: f64, r: f64, constant: bool) -> impl Strategy<Value = Channel> {
    (
        -128i32..=128,
        -64i32..=64,
        0u32..=128,
        proptest::collection::vec(signed_unit(), 3),
    )
        .prop_map(move |(v, c, k, values)| Channel {
            v: v as f64 / 64.0,
            centre: c0 + 0.64 * r * c as f64 / 64.0,
            radius: if constant { r } else { r * k as f64 / 64.0 },
            values,
        })
}

fn period(design: &[(f64, f64)], p: usize, constant: bool) -> impl Strategy<Value = Period> {
    let chans: Vec<_> = design
        .iter()
        .map(|(c, r)| channel(*c, *r, constant))
        .collect();
    (
        chans,
        proptest::collection::vec(frac(), 0..3),
        proptest::collection::vec(-900i64..=900, p),
    )
        .prop_map(|(channels, mut switches, eta)| {
            switches.sort();
            switches.dedup();
            Period {
                channels,
                switches,
                noise: eta.iter().map(|e| Rational::from((*e, 1000))).collect(),
            }
        })
}

/// Runs the observer against the exact plant; checks the envelope at every sample and the
/// period box at every switch and midpoint.
fn check_run(
    design: &Arc<HullDesign>,
    mode: DeltaMode,
    x0: &[Rational],
    periods: &[Period],
) -> Result<(), TestCaseError> {
    let spec = design.spec().clone();
    let (a, b, c, h) = (&spec.a, &spec.b, &spec.c, &spec.h);
    let (n, m, p) = (spec.n(), spec.m(), spec.p());
    let noise_c = spec.noise.center();
    let noise_w = spec.noise.widths();
    let mut obs = HullObserver::new(Arc::clone(design), mode).unwrap();
    let mut st: HullState = obs.initial_state(&spec.initial);
    let mut x = x0.to_vec();
    let mut env = vec![Interval::ENTIRE; n];
    for (k, per) in periods.iter().enumerate() {
        obs.sigma_envelope(&st, &mut env);
        for i in 0..n {
            prop_assert!(
                contains_rational(env[i], &x[i]),
                "k = {k}, component {i}: {} not in {:?}",
                x[i].to_f64(),
                env[i]
            );
        }
        // y_k = Cσ(t_k) + η_k with η_k inside the box and y_k a binary64 number.
        let mut y = vec![0.0; p];
        for o in 0..p {
            let cx = (0..n).fold(Rational::new(), |acc, l| {
                acc + Rational::from(&c[(o, l)] * &x[l])
            });
            let eta_t = &noise_c[o] + Rational::from(&noise_w[o] / 2u32) * &per.noise[o];
            y[o] = Rational::from(&cx + &eta_t).to_f64();
            let eta = Rational::from_f64(y[o]).unwrap() - cx;
            prop_assume!(eta >= spec.noise.lower[o] && eta <= spec.noise.upper[o]);
        }
        let v: Vec<f64> = per.channels.iter().map(|ch| ch.v).collect();
        let delta: Vec<Interval> = per
            .channels
            .iter()
            .map(|ch| Interval::try_from((ch.centre - ch.radius, ch.centre + ch.radius)).unwrap())
            .collect();
        obs.step(&mut st, &y, &v, &delta).unwrap();
        // Exact flow over the period, piece by piece.
        let mut times = vec![Rational::new()];
        times.extend(per.switches.iter().map(|f| Rational::from(f * h)));
        times.push(h.clone());
        let box_ = st.period_enclosure().to_vec();
        for (piece, w) in times.windows(2).enumerate() {
            let u: Vec<Rational> = (0..m)
                .map(|ch| {
                    let c = &per.channels[ch];
                    let t = &c.values[piece % c.values.len()];
                    Rational::from_f64(c.v).unwrap()
                        + Rational::from_f64(c.centre).unwrap()
                        + Rational::from_f64(c.radius).unwrap() * t
                })
                .collect();
            let dt = Rational::from(&w[1] - &w[0]);
            let half = Rational::from(&dt / 2u32);
            let mid = flow(a, b, &x, &u, &half);
            x = flow(a, b, &x, &u, &dt);
            for pt in [&mid, &x] {
                for i in 0..n {
                    prop_assert!(
                        contains_rational(box_[i], &pt[i]),
                        "k = {k}, piece {piece}, component {i}: {} not in the period box {:?}",
                        pt[i].to_f64(),
                        box_[i]
                    );
                }
            }
        }
    }
    Ok(())
}

fn initial_point(spec: &HullSpec) -> impl Strategy<Value = Vec<Rational>> {
    let boxes: Vec<(Rational, Rational)> = spec
        .initial
        .lower
        .iter()
        .cloned()
        .zip(spec.initial.upper.iter().cloned())
        .collect();
    proptest::collection::vec(0i64..=1000, boxes.len()).prop_map(move |ts| {
        ts.iter()
            .zip(&boxes)
            .map(|(t, (lo, hi))| lo + Rational::from(hi - lo) * Rational::from((*t, 1000)))
            .collect()
    })
}

fn run_property(design: &'static Arc<HullDesign>, mode: DeltaMode, cases: u32, periods: usize) {
    let spec = design.spec().clone();
    let chans: Vec<(f64, f64)> = spec
        .disturbance
        .center()
        .iter()
        .zip(spec.disturbance.widths())
        .map(|(c, w)| (c.to_f64(), w.to_f64() / 2.0))
        .collect();
    let constant = mode == DeltaMode::Constant;
    let strat = (
        initial_point(&spec),
        proptest::collection::vec(period(&chans, spec.p(), constant), periods),
    );
    let mut runner = TestRunner::new(Config {
        cases,
        ..Config::default()
    });
    runner
        .run(&strat, |(x0, periods)| {
            check_run(design, mode, &x0, &periods)
        })
        .unwrap();
}

#[test]
fn double_integrator_contains_exact_trajectories() {
    run_property(double_design(), DeltaMode::Constant, 48, 60);
}

#[test]
fn double_integrator_time_varying_boxes() {
    run_property(double_design(), DeltaMode::TimeVarying, 48, 60);
    // Past K: the table's after-K bound and the majorant's truncated sums and old-radius tail.
    assert!(double_design().lags() < 250);
    run_property(double_design(), DeltaMode::Constant, 4, 250);
    run_property(double_design(), DeltaMode::TimeVarying, 4, 250);
}

#[test]
fn triple_integrator_contains_exact_trajectories() {
    run_property(triple_design(), DeltaMode::Constant, 24, 60);
    run_property(triple_design(), DeltaMode::TimeVarying, 24, 60);
}

#[test]
fn mimo_contains_exact_trajectories() {
    run_property(mimo_design(), DeltaMode::Constant, 24, 60);
    run_property(mimo_design(), DeltaMode::TimeVarying, 24, 60);
    let w = mimo_design().widths();
    for i in 0..4 {
        assert!(
            w.ultimate_upper[i] / w.ultimate_lower[i] < 1.0 + 1e-3,
            "{w:?}"
        );
    }
}

#[test]
fn complex_poles_time_varying_boxes() {
    let d = complex_design();
    run_property(d, DeltaMode::TimeVarying, 16, 60);
    assert!(d.lags() < 700, "K = {}", d.lags());
    run_property(d, DeltaMode::TimeVarying, 3, 700);
    run_property(d, DeltaMode::Constant, 3, 700);
}

/// The sign of a rational: −1, 0 or 1.
fn sign(x: &Rational) -> i32 {
    x.cmp0() as i32
}

/// The worst case is reached and contained: Δ and η driven at the sign pattern of the gains of
/// one component (Δ switching inside the periods where the integrand changes sign) make the
/// exact error come within 1 % of the certified half-width, and every envelope on the way
/// contains the exact state. Double integrator, h = 1/100, exact M = Φ − L_d C.
#[test]
fn adversarial_realization_reaches_the_envelope() {
    let d = double_design();
    let spec = d.spec().clone();
    let h = spec.h.clone();
    let hh = Rational::from(h.square_ref());
    // M = [[1 − 25h − 75h², h], [−150h, 1]], L_d = [25h + 75h², 150h].
    let l_d = [
        Rational::from(25 * &h) + Rational::from(75 * &hh),
        Rational::from(150 * &h),
    ];
    let m = RMat::from_rows(vec![
        vec![Rational::from(1) - &l_d[0], h.clone()],
        vec![-l_d[1].clone(), Rational::from(1)],
    ])
    .unwrap();
    // Past K (192 here): the after-table bound and the majorant's truncation are in play.
    let k = 300usize;
    assert!(d.lags() < k);
    let mut powers = vec![RMat::identity(2)];
    for _ in 0..k {
        let next = powers.last().unwrap().mul(&m).unwrap();
        powers.push(next);
    }
    let (a, b) = (&spec.a, &spec.b);
    for (mode, target) in [
        (DeltaMode::Constant, 0),
        (DeltaMode::Constant, 1),
        (DeltaMode::TimeVarying, 0),
        (DeltaMode::TimeVarying, 1),
    ] {
        let mut obs = HullObserver::new(Arc::clone(d), mode).unwrap();
        let mut st = obs.initial_state(&spec.initial);
        // σ(0) at the corner that maximises (M^k e₀)_target; centre (0, 1), radius 1.
        let mut x: Vec<Rational> = (0..2)
            .map(|l| {
                let s = sign(&powers[k][(target, l)]).max(-1);
                Rational::from(if l == 0 { 0 } else { 1 })
                    + Rational::from(if s >= 0 { 1 } else { -1 })
            })
            .collect();
        let delta = [Interval::try_from((-0.5, 1.5)).unwrap()];
        let mut env = [Interval::ENTIRE; 2];
        for j in 0..k {
            let p = &powers[k - 1 - j];
            // η_j = −0.0999… · sign((M^{k−1−j}L_d)_target), and y_j exactly binary64.
            let g = Rational::from(&p[(target, 0)] * &l_d[0])
                + Rational::from(&p[(target, 1)] * &l_d[1]);
            let eta_t = q("-0.0999999").unwrap() * Rational::from(sign(&g));
            let y = Rational::from(&x[0] + &eta_t).to_f64();
            obs.step(&mut st, &[y], &[0.0], &delta).unwrap();
            // Δ(s) = 0.5 + sign(a(h − s) + b) with a = (M^{k−1−j})_{t,0}, b = (M^{k−1−j})_{t,1}:
            // the integrand c_t M^{k−1−j} e^{A(h−s)} B = a(h − s) + b.
            let (ca, cb) = (&p[(target, 0)], &p[(target, 1)]);
            let mut pieces: Vec<(Rational, Rational)> = Vec::new();
            let switch = if *ca != 0 {
                Some(&h + Rational::from(cb / ca))
            } else {
                None
            };
            let value_at = |s: &Rational| {
                let f = ca * Rational::from(&h - s) + cb;
                Rational::from((1, 2)) + Rational::from(if sign(&f) >= 0 { 1 } else { -1 })
            };
            match switch {
                Some(sw) if sw > 0 && sw < h => {
                    let before = Rational::from(&sw / 2u32);
                    let after = Rational::from(&sw + &h) / 2u32;
                    pieces.push((sw.clone(), value_at(&before)));
                    pieces.push((Rational::from(&h - &sw), value_at(&after)));
                }
                _ => pieces.push((h.clone(), value_at(&Rational::from(&h / 2u32)))),
            }
            for (dt, dv) in &pieces {
                x = flow(a, b, &x, std::slice::from_ref(dv), dt);
            }
            obs.sigma_envelope(&st, &mut env);
            for i in 0..2 {
                assert!(contains_rational(env[i], &x[i]), "j = {j}, {i}: {env:?}");
            }
        }
        let e = (&x[target] - Rational::from_f64(st.sigma_hat()[target]).unwrap()).to_f64();
        let hk = st.half_width()[target];
        assert!(
            e.abs() <= hk && e.abs() >= 0.99 * hk,
            "{mode:?}, component {target}: |e| = {e}, H = {hk}"
        );
    }
}

/// The certified bracket [lower, upper] of the sampled-data hull is tight: the envelope is at
/// the hull, not merely sound.
#[test]
fn sampled_hull_bracket_is_tight() {
    let d = double_design();
    let w = d.widths();
    for i in 0..2 {
        assert!(w.ultimate_lower[i] <= w.ultimate_upper[i]);
        // h = 0.01: the position integrand changes sign inside some periods, where the upper
        // bound uses |M^j|β and the lower one |M^jΓ_B| (measured gap 3.7e−4).
        assert!(
            w.ultimate_upper[i] / w.ultimate_lower[i] < 1.0 + 1e-3,
            "{w:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// The brief's numbers
// ---------------------------------------------------------------------------------------------

#[test]
fn paper_x_widths_at_the_floor() {
    // The spec file of the repository, through the observer spec parser.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/paper-x.toml");
    let file = gtrack::observer::ObserverSpec::from_file(&path).unwrap();
    let spec = HullSpec::from_observer_spec(&file).unwrap();
    assert_eq!(spec, paper_x("0.001"));
    let d = certify_hull(&spec, &HullSettings::default()).unwrap();
    let w = d.widths();
    // The exact sampled hull is 0.26644 / 2.11839 (docs/design.md §9); the certified bracket holds it.
    assert!(
        w.ultimate_lower[0] <= 0.26644059 && 0.26644059 <= w.ultimate_upper[0],
        "{w:?}"
    );
    assert!(
        w.ultimate_lower[1] <= 2.1183923 && 2.1183923 <= w.ultimate_upper[1],
        "{w:?}"
    );
    assert!(
        w.ultimate_upper[0] < 0.2665 && w.ultimate_upper[1] < 2.1185,
        "{w:?}"
    );
    // Within 5 % of the continuous-time floor 0.266 / 2.111 (reference value).
    let floor = continuous_floor_reference(&spec).unwrap();
    assert!((floor.widths[0] - 0.26601).abs() < 1e-4, "{floor:?}");
    assert!((floor.widths[1] - 2.11111).abs() < 1e-4, "{floor:?}");
    for i in 0..2 {
        assert!(
            w.ultimate_upper[i] <= 1.05 * floor.widths[i],
            "{w:?} vs {floor:?}"
        );
    }
    // The time-varying majorant's steady state is within 5 % of the exact sum.
    let mj = d.majorant().unwrap();
    for (s, e) in mj.steady_unit().iter().zip(d.delta_unit_steady()) {
        assert!(*s >= e && *s <= 1.05 * e, "{s} vs {e}");
    }
}

#[test]
fn triple_integrator_within_eight_percent() {
    let spec = chain_spec(
        &["9", "26", "24"],
        "0.001",
        ("-1", "1"),
        (&["-1", "-1", "-1"], &["1", "1", "1"]),
    );
    let plain = HullSettings {
        majorant: None,
        ..HullSettings::default()
    };
    let d = certify_hull(&spec, &plain).unwrap();
    let w = d.widths();
    // Floor with |Δ| ≤ 1, |η| ≤ 0.1 (the brief's 0.186 / 0.876 / 1.576 are half of these).
    let floor = [0.371131, 1.751226, 3.152347];
    for i in 0..3 {
        assert!(w.ultimate_upper[i] <= 1.08 * floor[i], "{w:?}");
        assert!(w.ultimate_lower[i] >= floor[i], "{w:?}");
    }
}

#[test]
fn complex_poles_are_certified_at_the_floor() {
    // A − LC = [[−2, 1], [−5, 0]]: poles −1 ± 2i, no 2×2 Metzler transform exists.
    let spec = chain_spec(
        &["2", "5"],
        "0.001",
        ("-1", "1"),
        (&["-1", "-1"], &["1", "1"]),
    );
    let plain = HullSettings {
        majorant: None,
        ..HullSettings::default()
    };
    let d = certify_hull(&spec, &plain).unwrap();
    let w = d.widths();
    let floor = [0.977, 2.266];
    for i in 0..2 {
        assert!(w.ultimate_upper[i] <= 1.05 * floor[i], "{w:?}");
        assert!(w.ultimate_lower[i] >= 0.99 * floor[i], "{w:?}");
    }
    // The majorant with rotation terms: steady state within 5 % of the exact sum (real
    // exponentials alone give 1.28 here).
    let d = certify_hull(&spec, &HullSettings::default()).unwrap();
    let mj = d.majorant().unwrap();
    assert!(!mj.basis().rotation.is_empty());
    for (s, e) in mj.steady_unit().iter().zip(d.delta_unit_steady()) {
        assert!(*s >= e && *s <= 1.05 * e, "{s} vs {e}");
    }
}

// ---------------------------------------------------------------------------------------------
// The checker
// ---------------------------------------------------------------------------------------------

fn small_spec() -> HullSpec {
    chain_spec(
        &["25", "150"],
        "0.01",
        ("-1", "1"),
        (&["-1", "-1"], &["1", "1"]),
    )
}

#[test]
fn certificate_round_trip_is_certified() {
    let spec = small_spec();
    let d = certify_hull(&spec, &HullSettings::default()).unwrap();
    let cert = d.certificate();
    let json = serde_json::to_string_pretty(&cert).unwrap();
    let back = serde_json::from_str(&json).unwrap();
    assert_eq!(cert, back);
    match check_hull_certificate(&spec, &back) {
        Verdict::Certified(c) => {
            assert!(c.majorant_verified);
            assert_eq!(c.recomputed, d.widths());
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_too_small_width_is_rejected() {
    let spec = small_spec();
    let d = certify_hull(&spec, &HullSettings::default()).unwrap();
    let w = d.widths();
    // Below the certified lower bound of the hull: refuted.
    let mut cert = d.certificate();
    cert.width_ultimate_upper[0] = exact_decimal(0.9 * w.ultimate_lower[0]);
    match check_hull_certificate(&spec, &cert) {
        Verdict::Refuted(HullRefutation::UpperBelowHull { component: 0, .. }) => {}
        other => panic!("{other:?}"),
    }
    // Between the bounds (one ulp below the certified upper bound): not proved.
    let mut cert = d.certificate();
    cert.width_ultimate_upper[1] = exact_decimal(w.ultimate_upper[1].next_down());
    assert!(matches!(
        check_hull_certificate(&spec, &cert),
        Verdict::Inconclusive { .. }
    ));
    // A lower bound above the certified upper bound: refuted.
    let mut cert = d.certificate();
    cert.width_ultimate_lower[1] = exact_decimal(1.5 * w.ultimate_upper[1]);
    assert!(matches!(
        check_hull_certificate(&spec, &cert),
        Verdict::Refuted(HullRefutation::LowerAboveUpper { component: 1, .. })
    ));
}

#[test]
fn tampered_witnesses_are_not_certified() {
    let spec = small_spec();
    let d = certify_hull(&spec, &HullSettings::default()).unwrap();
    let base = d.certificate();
    type Tamper = Box<dyn Fn(&mut gtrack::observer::hull::HullCertificate)>;
    let cases: Vec<(&str, Tamper)> = vec![
        ("kappa", Box::new(|c| c.kappa = "1".into())),
        ("tail", Box::new(|c| c.tail_fixed[0] = "0".into())),
        ("lags", Box::new(|c| c.lags = 8)),
        (
            "not binary64",
            Box::new(|c| c.tail_initial[0] = "0.1".into()),
        ),
        ("version", Box::new(|c| c.version = 99)),
        (
            "majorant",
            Box::new(|c| {
                if let Some(m) = c.majorant.as_mut() {
                    m.alpha.iter_mut().for_each(|a| *a = "0".into());
                }
            }),
        ),
    ];
    for (what, tamper) in cases {
        let mut cert = base.clone();
        tamper(&mut cert);
        let v = check_hull_certificate(&spec, &cert);
        assert!(!v.is_certified(), "{what}: {v:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// Run-time refusals
// ---------------------------------------------------------------------------------------------

#[test]
fn residual_budget_is_enforced() {
    let d = double_design();
    let mut obs = HullObserver::new(Arc::clone(d), DeltaMode::Constant).unwrap();
    let mut st = obs.initial_state(&d.spec().initial);
    let before = st.clone();
    let delta = [Interval::try_from((0.0, 1.0)).unwrap()];
    // |σ̂| ~ 1e12 makes the rounding residual ~1e-4, far above the 2^-30 budget.
    let err = obs.step(&mut st, &[1e12], &[0.0], &delta).unwrap_err();
    assert!(
        matches!(err, HullStepError::ResidualBudget { .. }),
        "{err:?}"
    );
    assert_eq!(st, before);
    obs.step(&mut st, &[0.5], &[0.0], &delta).unwrap();
}

#[test]
fn delta_wider_than_the_design_is_refused() {
    let d = double_design();
    let mut obs = HullObserver::new(Arc::clone(d), DeltaMode::Constant).unwrap();
    let mut st = obs.initial_state(&d.spec().initial);
    let wide = [Interval::try_from((-2.0, 2.0)).unwrap()];
    let err = obs.step(&mut st, &[0.0], &[0.0], &wide).unwrap_err();
    assert!(
        matches!(err, HullStepError::DeltaRadius { channel: 0, .. }),
        "{err:?}"
    );
    // The time-varying mode accepts it (and widens the envelope accordingly).
    let mut obs = HullObserver::new(Arc::clone(d), DeltaMode::TimeVarying).unwrap();
    let mut st = obs.initial_state(&d.spec().initial);
    let h0 = st.half_width().to_vec();
    obs.step(&mut st, &[0.0], &[0.0], &wide).unwrap();
    assert!(st.half_width()[1] > h0[1] * 0.5);
    let unbounded = [Interval::ENTIRE];
    assert!(matches!(
        obs.step(&mut st, &[0.0], &[0.0], &unbounded),
        Err(HullStepError::NonFinite { .. })
    ));
}

#[test]
fn wider_initial_box_gives_no_envelope() {
    let d = double_design();
    let mut obs = HullObserver::new(Arc::clone(d), DeltaMode::Constant).unwrap();
    let wide = rbox(&["-3", "0"], &["3", "2"]);
    let mut st = obs.initial_state(&wide);
    assert!(!st.is_valid());
    let mut env = [Interval::ENTIRE; 2];
    obs.sigma_envelope(&st, &mut env);
    assert!(env.iter().all(|e| e.is_entire()));
    let delta = [Interval::try_from((0.0, 1.0)).unwrap()];
    assert!(matches!(
        obs.step(&mut st, &[0.0], &[0.0], &delta),
        Err(HullStepError::InitialBoxTooWide)
    ));
    // A narrower box inside the design radius is fine.
    let narrow = rbox(&["-0.5", "0.5"], &["0.5", "1.5"]);
    assert!(obs.initial_state(&narrow).is_valid());
}

#[test]
fn inconsistent_measurement_is_reported() {
    let d = double_design();
    let obs = HullObserver::new(Arc::clone(d), DeltaMode::Constant).unwrap();
    let st = obs.initial_state(&d.spec().initial);
    assert!(obs.check_measurement(&st, &[0.5]).is_ok());
    assert!(matches!(
        obs.check_measurement(&st, &[5.0]),
        Err(HullStepError::Inconsistent { output: 0, .. })
    ));
}

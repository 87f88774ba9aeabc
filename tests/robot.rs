//! Tests of the robot model, the uncertainty enclosures and the controllers (src/robot/,
//! src/control.rs). Every test asserts a property that breaks if the code is wrong.

use gtrack::control::{
    error_dynamics_matrix, fbtc, feedback, gfbtc, AxisGains, EnvelopeEstimate, FlatReference,
    TrackingGains,
};
use gtrack::exact::{parse_rational, Rational};
use gtrack::interval::atan2_box;
use gtrack::interval::trig::{atan2_box_fast, sin_cos};
use gtrack::interval::{point, Heading, Interval};
use gtrack::robot::*;
use gtrack::Verdict;
use proptest::prelude::*;
use std::f64::consts::PI;

fn iv(a: f64, b: f64) -> Interval {
    Interval::try_from((a.min(b), a.max(b))).unwrap()
}

fn zero_bounds() -> UncertaintyBounds {
    UncertaintyBounds::from_decimals(["0"; 6], ["0"; 6], ["0"; 6], ["0"; 2], ["0"; 2]).unwrap()
}

/// A smooth realization with analytic derivatives, amplitudes `a` (not checked here).
fn smooth_slip(t: f64, a: f64) -> SlipDisturbance {
    SlipDisturbance {
        v_t: a * (1.3 * t).sin(),
        v_s: a * (0.7 * t + 0.4).cos(),
        w_s: a * (2.1 * t).sin(),
        d_x: a * (0.9 * t + 1.0).sin(),
        d_y: a * (1.7 * t).cos(),
        d_theta: a * (0.5 * t + 0.2).sin(),
        dv_t: a * 1.3 * (1.3 * t).cos(),
        dv_s: -a * 0.7 * (0.7 * t + 0.4).sin(),
        dw_s: a * 2.1 * (2.1 * t).cos(),
        dd_x: a * 0.9 * (0.9 * t + 1.0).cos(),
        dd_y: -a * 1.7 * (1.7 * t).sin(),
        dd_theta: a * 0.5 * (0.5 * t + 0.2).cos(),
    }
}

fn integrate(x0: &[f64; 4], u: [f64; 2], t0: f64, dt: f64, a: f64) -> [f64; 4] {
    let n = 20;
    let h = dt / n as f64;
    let mut x = *x0;
    for i in 0..n {
        x = rk4_step(&x, u, t0 + i as f64 * h, h, |t| smooth_slip(t, a));
    }
    x
}

// ---------------------------------------------------------------- model

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// ẍ, ÿ of docs/design.md §5 equal the time derivative of ẋ, ẏ of (20) along the flow
    /// (central finite differences of RK4-integrated trajectories).
    #[test]
    fn flat_acceleration_matches_finite_differences(
        x in -5.0..5.0f64, y in -5.0..5.0f64, v in -3.0..8.0f64, th in -7.0..7.0f64,
        u1 in -5.0..5.0f64, u2 in -3.0..3.0f64, t0 in 0.0..5.0f64, a in 0.0..0.8f64,
    ) {
        let x0 = [x, y, v, th];
        let u = [u1, u2];
        let eps = 1e-3;
        let xp = integrate(&x0, u, t0, eps, a);
        let xm = integrate(&x0, u, t0, -eps, a);
        let vp = flat_velocity(&xp, &smooth_slip(t0 + eps, a));
        let vm = flat_velocity(&xm, &smooth_slip(t0 - eps, a));
        let acc = flat_acceleration(&x0, u, &smooth_slip(t0, a));
        for j in 0..2 {
            let fd = (vp[j] - vm[j]) / (2.0 * eps);
            prop_assert!((fd - acc[j]).abs() <= 1e-4 * (1.0 + acc[j].abs()),
                "axis {j}: fd {fd} vs formula {}", acc[j]);
        }
    }
}

#[test]
fn nominal_model_is_b_times_u() {
    // Without slip, (ẍ, ÿ) = B(θ, v)·u (9), and rhs reduces to (8).
    let x = [0.3, -1.0, 2.5, 1.1];
    let u = [0.7, -0.4];
    let a = flat_acceleration(&x, u, &SlipDisturbance::ZERO);
    let b = b_apply(x[3], x[2], u);
    assert!((a[0] - b[0]).abs() < 1e-14 && (a[1] - b[1]).abs() < 1e-14);
    let f = rhs(&x, u, &SlipDisturbance::ZERO);
    assert!((f[0] - 2.5 * 1.1f64.cos()).abs() < 1e-15);
    assert!((f[1] - 2.5 * 1.1f64.sin()).abs() < 1e-15);
    assert_eq!((f[2], f[3]), (0.7, -0.4));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// (2)–(3) and their inverse round-trip.
    #[test]
    fn wheel_speed_maps_round_trip(v in -10.0..10.0f64, w in -10.0..10.0f64) {
        let g = WheelGeometry::PAPER;
        let (wr, wl) = g.wheel_speeds(v, w);
        let (v2, w2) = g.body_velocity(wr, wl);
        prop_assert!((v - v2).abs() <= 1e-12 * (1.0 + v.abs()));
        prop_assert!((w - w2).abs() <= 1e-12 * (1.0 + w.abs()));
        let (wr2, wl2) = g.wheel_speeds(v2, w2);
        prop_assert!((wr - wr2).abs() <= 1e-10 && (wl - wl2).abs() <= 1e-10);
    }

    /// B·B⁻¹ = I for v ≥ v_min, and no saturation is flagged there.
    #[test]
    fn b_times_inverse_is_identity(th in -10.0..10.0f64, v in 0.1..20.0f64) {
        let b = b_matrix(th, v);
        let inv = b_inverse(th, v, V_MIN);
        prop_assert!(!inv.saturated);
        prop_assert_eq!(inv.v_used, v);
        let m = inv.inverse;
        for (i, bi) in b.iter().enumerate() {
            for (j, (m0j, m1j)) in m[0].iter().zip(&m[1]).enumerate() {
                let p = bi[0] * m0j + bi[1] * m1j;
                let e = if i == j { 1.0 } else { 0.0 };
                prop_assert!((p - e).abs() < 1e-12, "({i},{j}) = {p}");
            }
        }
    }

    /// Below v_min the inverse uses v_min and says so (E11).
    #[test]
    fn saturation_is_flagged_below_v_min(th in -4.0..4.0f64, v in -5.0..0.0999f64) {
        let inv = b_inverse(th, v, V_MIN);
        prop_assert!(inv.saturated);
        prop_assert_eq!(inv.v_used, V_MIN);
        let b = b_matrix(th, V_MIN);
        let m = inv.inverse;
        let p00 = b[0][0] * m[0][0] + b[0][1] * m[1][0];
        let p11 = b[1][0] * m[0][1] + b[1][1] * m[1][1];
        prop_assert!((p00 - 1.0).abs() < 1e-12 && (p11 - 1.0).abs() < 1e-12);
    }

    /// (5)–(7) recover state and inputs from flat-output derivatives of the nominal model.
    #[test]
    fn flatness_maps_invert_the_nominal_model(
        x in -5.0..5.0f64, y in -5.0..5.0f64, v in 0.2..10.0f64, th in -3.1..3.1f64,
        u1 in -5.0..5.0f64, u2 in -3.0..3.0f64,
    ) {
        let s = [x, y, v, th];
        let vel = flat_velocity(&s, &SlipDisturbance::ZERO);
        let acc = flat_acceleration(&s, [u1, u2], &SlipDisturbance::ZERO);
        let f = state_from_flat([x, vel[0], acc[0]], [y, vel[1], acc[1]]).unwrap();
        prop_assert!((f.state[2] - v).abs() < 1e-12 * (1.0 + v));
        prop_assert!((f.state[3] - th).abs() < 1e-12);
        prop_assert!((f.u1 - u1).abs() < 1e-9 && (f.w - u2).abs() < 1e-9);
    }
}

#[test]
fn flatness_rejects_zero_speed() {
    assert!(matches!(
        state_from_flat([0.0, 0.0, 1.0], [0.0, 0.0, 1.0]),
        Err(FlatnessError::ZeroSpeed { .. })
    ));
}

// ---------------------------------------------------------------- bounds and admissibility

#[test]
fn paper_bounds_are_exact_and_enclosed() {
    let b1 = UncertaintyBounds::simulation_1();
    assert_eq!(*b1.gamma(1), Rational::from((2, 5)));
    assert_eq!(*b1.gamma(6), Rational::from((1, 2)));
    assert_eq!(*b1.d_lower(3), Rational::from((-1, 4)));
    assert_eq!(*b1.eta_upper(1), Rational::from((1, 5)));
    let b2 = UncertaintyBounds::simulation_2();
    assert_eq!(*b2.gamma(3), Rational::from((4, 5)));
    assert_eq!(*b2.d_upper(4), Rational::from((3, 5)));
    assert_eq!(*b2.eta_lower(0), Rational::from((-1, 2)));
    for b in [&b1, &b2] {
        let iv = b.intervals();
        for i in 1..=6 {
            assert!(gtrack::interval::contains_rational(
                iv.gamma[i - 1],
                b.gamma(i)
            ));
            assert!(iv.gamma[i - 1].sup() <= iv.gamma[i - 1].inf().next_up());
            assert!(gtrack::interval::contains_rational(
                iv.d[i - 1],
                b.d_lower(i)
            ));
            assert!(gtrack::interval::contains_rational(
                iv.d[i - 1],
                b.d_upper(i)
            ));
        }
        // β = atan(γ₂/(1 − γ₁)): sim 1 atan(2/3), sim 2 atan(4).
        let beta = iv.slip_angle.sup();
        let g1 = b.gamma(1).to_f64();
        let g2 = b.gamma(2).to_f64();
        assert!((beta - (g2 / (1.0 - g1)).atan()).abs() < 1e-14);
    }
}

#[test]
fn invalid_bounds_are_rejected_with_the_value() {
    let e = UncertaintyBounds::from_decimals(
        ["0.4", "-0.1", "0", "0", "0", "0"],
        ["0"; 6],
        ["0"; 6],
        ["0"; 2],
        ["0"; 2],
    );
    assert!(
        matches!(e, Err(BoundsError::NegativeGamma { index: 2, .. })),
        "{e:?}"
    );
    let e = UncertaintyBounds::from_decimals(
        ["1", "0", "0", "0", "0", "0"],
        ["0"; 6],
        ["0"; 6],
        ["0"; 2],
        ["0"; 2],
    );
    assert!(matches!(e, Err(BoundsError::SlipTooLarge { .. })), "{e:?}");
    let e = UncertaintyBounds::from_decimals(
        ["0"; 6],
        ["0", "0", "0", "0.2", "0", "0"],
        ["0", "0", "0", "0.1", "0", "0"],
        ["0"; 2],
        ["0"; 2],
    );
    assert!(
        matches!(e, Err(BoundsError::Inverted { quantity: "d4", .. })),
        "{e:?}"
    );
    let e =
        UncertaintyBounds::from_decimals(["0"; 6], ["0"; 6], ["0"; 6], ["0.1", "0"], ["0", "0"]);
    assert!(
        matches!(
            e,
            Err(BoundsError::Inverted {
                quantity: "eta_x",
                ..
            })
        ),
        "{e:?}"
    );
    let e = UncertaintyBounds::from_decimals(["0.x"; 6], ["0"; 6], ["0"; 6], ["0"; 2], ["0"; 2]);
    assert!(
        matches!(
            e,
            Err(BoundsError::Parse {
                quantity: "gamma1",
                ..
            })
        ),
        "{e:?}"
    );
}

/// An admissible sampled realization (sim 1 bounds), h = 1/1000.
fn admissible_series(n: usize) -> (Vec<SlipDisturbance>, Vec<f64>, Vec<[f64; 2]>) {
    let h = 1e-3;
    let mut slip = Vec::new();
    let mut speed = Vec::new();
    let mut noise = Vec::new();
    for i in 0..n {
        let t = i as f64 * h;
        let v = 2.0 + t;
        // amplitudes 0.1 < bounds; rates ≤ 0.21 < 0.5 (γ₄..γ₆ and d₄..d₆ bounds ≥ 0.25).
        let s = SlipDisturbance {
            v_t: 0.1 * (2.0 * t).sin(),
            v_s: 0.1 * (2.0 * t).cos(),
            w_s: 0.1 * (1.5 * t).sin(),
            d_x: 0.1 * (2.0 * t + 1.0).sin(),
            d_y: 0.1 * (2.0 * t).cos(),
            d_theta: 0.1 * (2.1 * t).sin(),
            dv_t: 0.2 * (2.0 * t).cos(),
            dv_s: -0.2 * (2.0 * t).sin(),
            dw_s: 0.15 * (1.5 * t).cos(),
            dd_x: 0.2 * (2.0 * t + 1.0).cos(),
            dd_y: -0.2 * (2.0 * t).sin(),
            dd_theta: 0.21 * (2.1 * t).cos(),
        };
        slip.push(s);
        speed.push(v);
        noise.push([0.09 * (t * 40.0).sin(), -0.19 * (t * 30.0).cos()]);
    }
    (slip, speed, noise)
}

#[test]
fn admissibility_certifies_and_catches_each_kind_of_violation() {
    let b = UncertaintyBounds::simulation_1();
    let h = parse_rational("0.001").unwrap();
    let (slip, speed, noise) = admissible_series(400);
    let ok = check_admissible(&b, &slip, &speed, &noise, &h).unwrap();
    assert!(ok.is_certified(), "{ok:?}");

    // |v_t| beyond γ₁|v| at sample 123 (the speed drops there; v_t itself stays smooth).
    let mut sp = speed.clone();
    sp[123] = 0.01;
    let r = check_admissible(&b, &slip, &sp, &noise, &h).unwrap();
    let v = r.refutation().copied().unwrap();
    assert_eq!(
        (v.quantity, v.kind, v.index),
        (Quantity::SlipForward, ViolationKind::Amplitude, 123)
    );

    // A jump of d_y larger than h·d̄₅ between samples 200 and 201 (amplitude still fine).
    let mut s = slip.clone();
    s[201].d_y = s[200].d_y + 0.01;
    let r = check_admissible(&b, &s, &speed, &noise, &h).unwrap();
    let v = r.refutation().copied().unwrap();
    assert_eq!(
        (v.quantity, v.kind, v.index),
        (Quantity::DisturbanceY, ViolationKind::Slope, 200)
    );

    // Noise out of its box.
    let mut nz = noise.clone();
    nz[7][1] = 0.25;
    let r = check_admissible(&b, &slip, &speed, &nz, &h).unwrap();
    assert_eq!(r.refutation().unwrap().quantity, Quantity::NoiseY);

    // NaN is never admissible.
    let mut s = slip.clone();
    s[3].dw_s = f64::NAN;
    let r = check_admissible(&b, &s, &speed, &noise, &h).unwrap();
    assert_eq!(r.refutation().unwrap().quantity, Quantity::SlipAngularRate);

    // Length mismatch is an error, not a verdict.
    assert!(matches!(
        check_admissible(&b, &slip[..10], &speed, &noise, &h),
        Err(AdmissibilityError::LengthMismatch { .. })
    ));
}

#[test]
fn admissibility_decides_borderline_values_exactly() {
    let b = UncertaintyBounds::simulation_1();
    let h = parse_rational("0.001").unwrap();
    let one =
        |s: SlipDisturbance, v: f64| check_admissible(&b, &[s], &[v], &[[0.0, 0.0]], &h).unwrap();
    // binary64 0.3 is just below 3/10: admissible; its successor is not.
    let s = SlipDisturbance {
        d_x: 0.3,
        ..SlipDisturbance::ZERO
    };
    assert!(one(s, 1.0).is_certified());
    let s = SlipDisturbance {
        d_x: 0.30000000000000004,
        ..SlipDisturbance::ZERO
    };
    assert!(one(s, 1.0).is_refuted());
    // binary64 0.4 is just above 2/5: v_t = 0.4 at v = 1 violates |v_t| ≤ γ₁|v| exactly,
    // although a float comparison with 0.4 would pass it.
    let s = SlipDisturbance {
        v_t: 0.4,
        ..SlipDisturbance::ZERO
    };
    let r = one(s, 1.0);
    assert_eq!(r.refutation().unwrap().quantity, Quantity::SlipForward);
    let s = SlipDisturbance {
        v_t: 0.39999999999999997,
        ..SlipDisturbance::ZERO
    };
    assert!(matches!(one(s, 1.0), Verdict::Certified(_)));
}

// ---------------------------------------------------------------- Δ enclosure

/// Enclosure of the true ẍ, ÿ by the term-by-term formula of docs/design.md §5 in point intervals,
/// with inari's (MPFR) sin/cos, independent of the grouping and trig code under test.
fn true_acc_enclosure(theta: f64, v: f64, u: [f64; 2], s: &SlipDisturbance) -> [Interval; 2] {
    let th = point(theta);
    let (sn, cs) = (th.sin(), th.cos());
    let p = point;
    let v = p(v);
    let td = p(u[1]) + p(s.w_s) + p(s.d_theta);
    let xdd = cs * p(u[0]) - v * sn * p(u[1]) - v * sn * (p(s.w_s) + p(s.d_theta)) + p(s.dv_t) * cs
        - p(s.v_t) * sn * td
        + p(s.dv_s) * sn
        + p(s.v_s) * cs * td
        + p(s.dd_x);
    let ydd = sn * p(u[0])
        + v * cs * p(u[1])
        + v * cs * (p(s.w_s) + p(s.d_theta))
        + p(s.dv_t) * sn
        + p(s.v_t) * cs * td
        - p(s.dv_s) * cs
        + p(s.v_s) * sn * td
        + p(s.dd_y);
    [xdd, ydd]
}

/// A slip/disturbance value strictly inside the bounds at speed v; `f` are fractions in [−1, 1]
/// of the allowed range.
fn admissible_value(b: &UncertaintyBounds, v: f64, f: &[f64; 12]) -> SlipDisturbance {
    let inset = 1.0 - 1e-9;
    let g = |i: usize| b.gamma(i).to_f64() * inset;
    let boxed = |i: usize, t: f64| {
        let (lo, hi) = (b.d_lower(i).to_f64(), b.d_upper(i).to_f64());
        let (mid, rad) = (0.5 * (lo + hi), 0.5 * (hi - lo) * inset);
        mid + rad * t
    };
    SlipDisturbance {
        v_t: g(1) * v.abs() * f[0],
        v_s: g(2) * v.abs() * f[1],
        w_s: g(3) * f[2],
        d_x: boxed(1, f[3]),
        d_y: boxed(2, f[4]),
        d_theta: boxed(3, f[5]),
        dv_t: g(4) * f[6],
        dv_s: g(5) * f[7],
        dw_s: g(6) * f[8],
        dd_x: boxed(4, f[9]),
        dd_y: boxed(5, f[10]),
        dd_theta: boxed(6, f[11]),
    }
}

fn fraction() -> impl Strategy<Value = f64> {
    prop_oneof![Just(-1.0), Just(1.0), Just(0.0), -1.0..1.0f64]
}

fn bounds_choice() -> impl Strategy<Value = UncertaintyBounds> {
    prop_oneof![
        Just(UncertaintyBounds::simulation_1()),
        Just(UncertaintyBounds::simulation_2())
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// E7: for random [θ], [v], points inside, admissible slip/disturbance values, u and v_cmd,
    /// the true Δ (enclosed by point-interval evaluation) lies in the enclosure.
    #[test]
    fn lumped_enclosure_contains_true_delta(
        b in bounds_choice(),
        th_c in -10.0..10.0f64, th_w in prop_oneof![Just(0.0), 0.0..3.0f64, 3.0..8.0f64],
        v_c in -2.0..10.0f64, v_w in prop_oneof![Just(0.0), 0.0..2.0f64],
        th_t in 0.0..=1.0f64, v_t in 0.0..=1.0f64,
        f in prop::array::uniform12(fraction()),
        u1 in -50.0..50.0f64, u2 in -20.0..20.0f64,
        c1 in -50.0..50.0f64, c2 in -50.0..50.0f64,
    ) {
        let theta_box = iv(th_c, th_c + th_w);
        let v_box = iv(v_c, v_c + v_w);
        let theta = (th_c + th_t * th_w).min(theta_box.sup());
        let v = (v_c + v_t * v_w).min(v_box.sup());
        let s = admissible_value(&b, v, &f);
        let u = [u1, u2];
        let v_cmd = [c1, c2];
        let enc = lumped_uncertainty(theta_box, v_box, u, v_cmd, &b);
        let acc = true_acc_enclosure(theta, v, u, &s);
        let dx = acc[0] - point(c1);
        let dy = acc[1] - point(c2);
        prop_assert!(dx.subset(enc.delta_x), "Δx {dx:?} not in {:?}", enc.delta_x);
        prop_assert!(dy.subset(enc.delta_y), "Δy {dy:?} not in {:?}", enc.delta_y);
        prop_assert!(enc.delta_x.sup().is_finite() && enc.delta_y.inf().is_finite());
        // The fast path (finite inputs) and the all-inari reference agree up to rounding.
        let slow = lumped_inari(theta_box, v_box, u, v_cmd, &b);
        prop_assert!(dx.subset(slow.delta_x) && dy.subset(slow.delta_y));
        for (f, r) in [(enc.delta_x, slow.delta_x), (enc.delta_y, slow.delta_y)] {
            let tol = 1e-12 * (1.0 + r.mag());
            prop_assert!((f.inf() - r.inf()).abs() <= tol && (f.sup() - r.sup()).abs() <= tol,
                "fast {f:?} vs inari {r:?}");
        }
    }

    /// For point θ and v the grouped enclosure is the exact range up to rounding: its width
    /// is no more than the spread of the true Δ over the 2⁸ corners of the uncertain values.
    #[test]
    fn lumped_enclosure_is_tight_for_point_state(
        b in bounds_choice(),
        theta in -4.0..4.0f64, v in 0.1..10.0f64,
        u1 in -10.0..10.0f64, u2 in -5.0..5.0f64,
    ) {
        let u = [u1, u2];
        let cmd = b_apply(theta, v, u);
        let enc = lumped_uncertainty(point(theta), point(v), u, cmd, &b);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for mask in 0u32..256 {
            let bit = |k: u32| if mask >> k & 1 == 1 { 1.0 } else { -1.0 };
            // corners of v_t, v_s, w_s, d_θ, v̇_t, v̇_s, ḋ_x, ḋ_y
            let f = [bit(0), bit(1), bit(2), 0.0, 0.0, bit(3), bit(4), bit(5), 0.0, bit(6), bit(7), 0.0];
            let mut s = admissible_value(&b, v, &f);
            s.d_x = 0.0; s.d_y = 0.0;
            let acc = flat_acceleration(&[0.0, 0.0, v, theta], u, &s);
            for j in 0..2 {
                let d = acc[j] - cmd[j];
                lo[j] = lo[j].min(d);
                hi[j] = hi[j].max(d);
            }
        }
        let w = [enc.delta_x.wid(), enc.delta_y.wid()];
        for j in 0..2 {
            prop_assert!(w[j] <= (hi[j] - lo[j]) * (1.0 + 1e-6) + 1e-9,
                "axis {j}: width {} vs corner spread {}", w[j], hi[j] - lo[j]);
        }
    }
}

/// Inputs the fast path refuses (unbounded, or beyond its magnitude limit) go through inari and
/// stay sound: an unbounded speed gives unbounded Δ, a huge finite one a finite or unbounded
/// enclosure but never NaN.
#[test]
fn lumped_enclosure_handles_unbounded_and_huge_inputs() {
    let b = UncertaintyBounds::simulation_1();
    let enc = lumped_uncertainty(iv(0.1, 0.2), Interval::ENTIRE, [1.0, 0.5], [0.0, 0.0], &b);
    assert!(
        enc.delta_x.sup().is_infinite() && enc.delta_y.inf().is_infinite(),
        "{enc:?}"
    );
    let enc = lumped_uncertainty(iv(0.1, 0.2), iv(1e200, 2e200), [1.0, 0.5], [0.0, 0.0], &b);
    assert_eq!(
        enc,
        lumped_inari(iv(0.1, 0.2), iv(1e200, 2e200), [1.0, 0.5], [0.0, 0.0], &b)
    );
    assert!(!enc.delta_x.is_empty() && !enc.delta_y.is_empty());
    // Bounds too large for the fast path (γ₂ = 10²⁰⁰): inari, no overflow panic, still sound.
    let huge = UncertaintyBounds::from_decimals(
        ["0.4", "1e200", "0.4", "0.5", "0.5", "0.5"],
        ["-0.3", "-0.3", "-0.25", "-0.3", "-0.3", "-0.25"],
        ["0.3", "0.3", "0.25", "0.3", "0.3", "0.25"],
        ["-0.1", "-0.2"],
        ["0.1", "0.2"],
    )
    .unwrap();
    assert!(!huge.intervals().fast_ok && b.intervals().fast_ok);
    let (th, v) = (iv(0.1, 0.2), iv(1.0, 2.0));
    let enc = lumped_uncertainty(th, v, [1.0, 0.5], [0.0, 0.0], &huge);
    assert_eq!(enc, lumped_inari(th, v, [1.0, 0.5], [0.0, 0.0], &huge));
    assert!(enc.delta_x.mag() > 1e199);
}

/// With a heading enclosure wider than 2π, sin/cos are [−1, 1] and the grouped formula alone
/// adds both components' magnitudes; the rotation bound of `proofs/uncertainty.md` §2 caps
/// |Δ + v_cmd − ḋ| by the norm of the heading-free vector ξ. The width must be at most that
/// norm bound (recomputed here from the exact bounds) and well below the grouped-only width,
/// and true values at headings that align ξ with an axis come close to it (tight, not just
/// smaller). Fails if the intersection with the rotation bound is dropped.
#[test]
fn lumped_enclosure_of_an_uninformative_heading_is_a_norm_bound() {
    let b = UncertaintyBounds::simulation_1();
    let f = |r: &Rational| r.to_f64();
    let g = |i: usize| f(b.gamma(i));
    let d_mag = |i: usize| f(b.d_lower(i)).abs().max(f(b.d_upper(i)).abs());
    let (v, u): (f64, [f64; 2]) = (1.5, [5.0, 1.0]);
    let theta_dot = u[1].abs() + g(3) + d_mag(3);
    let (a_t, dv_s) = (u[0].abs() + g(4), g(5));
    let n = v * ((1.0 + g(1)).powi(2) + g(2).powi(2)).sqrt();
    let by_components = (a_t + theta_dot * g(2) * v).hypot(theta_dot * (1.0 + g(1)) * v + dv_s);
    let by_parts = a_t.hypot(dv_s) + theta_dot * n;
    let r = by_components.min(by_parts);
    let grouped = a_t + dv_s + theta_dot * n;
    let dd_x = f(b.d_upper(4)) - f(b.d_lower(4));
    let enc = lumped_uncertainty(iv(-4.0, 4.0), point(v), u, [0.0, 0.0], &b);
    let width = enc.delta_x.wid();
    assert!(
        width <= (2.0 * r + dd_x) * (1.0 + 1e-12),
        "{width} vs {}",
        2.0 * r + dd_x
    );
    assert!(
        width < 0.9 * (2.0 * grouped + dd_x),
        "{width} vs grouped {grouped}"
    );
    assert!(enc.delta_y.wid() <= (2.0 * r + f(b.d_upper(5)) - f(b.d_lower(5))) * (1.0 + 1e-12));
    // A true Δ_x near the top: slip at its bounds, θ turning ξ onto the x axis.
    let fr = [1.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0, -1.0, 0.0, 1.0, 0.0, 0.0];
    let s = admissible_value(&b, v, &fr);
    let best = (0..3600)
        .map(|i| {
            let theta = -PI + 2.0 * PI * f64::from(i) / 3600.0;
            true_acc_enclosure(theta, v, u, &s)[0].sup()
        })
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        best <= enc.delta_x.sup() && best >= enc.delta_x.sup() - 0.2 * width,
        "{best}"
    );
}

#[test]
fn zero_uncertainty_gives_only_the_model_mismatch() {
    // With every bound zero, Δ = B(θ, v)u − v_cmd: zero when v_cmd is commanded at the truth,
    // and exactly the mismatch when the controller used a wrong (θ̂, v̂).
    let b = zero_bounds();
    let (theta, v, u) = (0.8, 3.0, [1.5, -0.7]);
    let cmd = b_apply(theta, v, u);
    let enc = lumped_uncertainty(point(theta), point(v), u, cmd, &b);
    assert!(
        enc.delta_x.mag() < 1e-13 && enc.delta_y.mag() < 1e-13,
        "{enc:?}"
    );
    let wrong = b_apply(theta + 0.1, v * 0.9, u);
    let enc = lumped_uncertainty(point(theta), point(v), u, wrong, &b);
    assert!(enc.delta_x.contains(cmd[0] - wrong[0]) && enc.delta_x.wid() < 1e-13);
    assert!(enc.delta_y.contains(cmd[1] - wrong[1]) && enc.delta_y.wid() < 1e-13);
}

// ---------------------------------------------------------------- heading and speed

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// The speed and heading intersections never cut off a true (θ, v) consistent with the true
    /// ẋ, ẏ of (20), for either sign of v and any 2π offset of the prediction.
    #[test]
    fn heading_speed_intersection_keeps_the_truth(
        b in bounds_choice(),
        theta in -3.2..3.2f64, speed in 0.05..10.0f64, backwards in prop::bool::weighted(0.2),
        f in prop::array::uniform12(fraction()),
        k in -3i32..=3, th_lo in 0.0..4.0f64, th_hi in 0.0..4.0f64,
        v_lo in 0.0..3.0f64, v_hi in 0.0..3.0f64,
        mx in prop::array::uniform4(1e-9..0.8f64),
    ) {
        let v = if backwards { -speed } else { speed };
        let s = admissible_value(&b, v, &f);
        let vel = flat_velocity(&[0.0, 0.0, v, theta], &s);
        let vel_x = iv(vel[0] - mx[0], vel[0] + mx[1]);
        let vel_y = iv(vel[1] - mx[2], vel[1] + mx[3]);
        let rep = theta + 2.0 * PI * k as f64;
        let pred = HeadingSpeed { theta: iv(rep - th_lo, rep + th_hi), v: iv(v - v_lo, v + v_hi) };
        prop_assume!(pred.theta.contains(rep) && pred.v.contains(v));
        let (out, info) = intersect_with_velocity(pred, vel_x, vel_y, &b);
        prop_assert!(out.v.contains(v), "v {v} cut off: {:?} ({info:?})", out.v);
        prop_assert!(Heading::Arc(out.theta).contains_angle(theta),
            "θ {theta} cut off: {:?} ({info:?})", out.theta);
        prop_assert!(out.v.subset(pred.v));
        prop_assert!(info.speed != CutOutcome::Inconsistent && info.heading != CutOutcome::Inconsistent);
    }

    /// One full update (propagate over h, then intersect) keeps the truth of an RK4-integrated
    /// trajectory, and the step hull contains the states in between.
    #[test]
    fn update_keeps_an_integrated_trajectory(
        theta in -3.2..3.2f64, speed in 0.5..8.0f64, u1 in -3.0..3.0f64, u2 in -2.0..2.0f64,
        t0 in 0.0..10.0f64,
    ) {
        let b = UncertaintyBounds::simulation_1();
        // smooth_slip with amplitude 0.2: |w_s|, |d_θ| ≤ 0.2 within γ₃ = 0.4, d₃ = 0.25.
        let a = 0.2;
        let h = 1e-2;
        let x0 = [0.0, 0.0, speed, theta];
        let prev = HeadingSpeed { theta: iv(theta - 0.01, theta + 0.02), v: iv(speed - 0.01, speed + 0.01) };
        let hull = step_hull(prev, [u1, u2], point(h), &b);
        let mut x = x0;
        for i in 0..10 {
            x = rk4_step(&x, [u1, u2], t0 + i as f64 * h / 10.0, h / 10.0, |t| smooth_slip(t, a));
            prop_assert!(hull.theta.contains(x[3]) && hull.v.contains(x[2]));
        }
        let s1 = smooth_slip(t0 + h, a);
        prop_assume!(s1.v_t.abs() <= 0.4 * x[2].abs() && s1.v_s.abs() <= 0.4 * x[2].abs());
        let vel = flat_velocity(&x, &s1);
        let (out, _) = update(prev, [u1, u2], point(h), iv(vel[0] - 1e-6, vel[0] + 1e-6),
            iv(vel[1] - 1e-6, vel[1] + 1e-6), &b);
        prop_assert!(Heading::Arc(out.theta).contains_angle(x[3]) && out.v.contains(x[2]));
    }
}

#[test]
fn intersections_actually_tighten() {
    // Sim 1, v = 5, θ = 1, exact velocity known to ±0.01: the wide predictions shrink.
    let b = UncertaintyBounds::simulation_1();
    let (theta, v) = (1.0f64, 5.0f64);
    let vel = [v * theta.cos(), v * theta.sin()];
    let pred = HeadingSpeed {
        theta: iv(-2.0, 4.0),
        v: iv(0.5, 20.0),
    };
    let (out, info) = intersect_with_velocity(
        pred,
        iv(vel[0] - 0.01, vel[0] + 0.01),
        iv(vel[1] - 0.01, vel[1] + 0.01),
        &b,
    );
    assert_eq!(info.speed, CutOutcome::Tightened);
    assert_eq!(info.heading, CutOutcome::Tightened);
    // |v| ∈ |p|/[0.6, √(1.96 + 0.16)], |p| ∈ 5 ± 0.3·√2 ± 0.02.
    assert!(
        out.v.inf() > 5.0 * 0.9 / 2.2_f64.sqrt() && out.v.sup() < 5.5 / 0.6,
        "{:?}",
        out.v
    );
    // θ ∈ 1 ± (β + atan(0.44/4.5)) with β = atan(2/3).
    let beta = (2.0f64 / 3.0).atan();
    assert!(
        out.theta.inf() > 1.0 - beta - 0.11 && out.theta.sup() < 1.0 + beta + 0.11,
        "{:?}",
        out.theta
    );
    assert!(out.theta.contains(theta));
}

#[test]
fn inconsistent_inputs_are_flagged_not_hidden() {
    let b = UncertaintyBounds::simulation_1();
    // The prediction says v ∈ [9, 10] but the velocity box says |v| ≤ 1/0.6 · ...≈ 3.
    let pred = HeadingSpeed {
        theta: iv(0.0, 0.5),
        v: iv(9.0, 10.0),
    };
    let (out, info) = intersect_with_velocity(pred, iv(0.9, 1.1), iv(0.0, 0.1), &b);
    assert_eq!(info.speed, CutOutcome::Inconsistent);
    assert_eq!(out.v, pred.v);
    // Heading: prediction around π, velocity points along +x at v > 0.
    let pred = HeadingSpeed {
        theta: iv(3.0, 3.2),
        v: iv(1.0, 1.2),
    };
    let (out, info) = intersect_with_velocity(pred, iv(0.9, 1.1), iv(-0.05, 0.05), &b);
    assert_eq!(info.heading, CutOutcome::Inconsistent);
    assert_eq!(out.theta, pred.theta);
}

#[test]
fn modular_intersection_cases() {
    // One piece two turns away.
    let m = intersect_mod_2pi(iv(12.0, 13.0), iv(-0.5, 0.5));
    assert_eq!(m.pieces, 1);
    assert!(m.theta.contains(4.0 * PI) && m.theta.subset(iv(12.0, 13.0)));
    assert!(m.theta.inf() > 12.06 && m.theta.inf() < 12.07);
    // Across the branch cut.
    let m = intersect_mod_2pi(iv(-3.5, 2.5), iv(3.0, 3.3));
    assert_eq!(m.pieces, 1);
    assert!(m.theta.contains(3.1 - 2.0 * PI) && m.theta.sup() < -2.9);
    // Two pieces: the hull is kept.
    let m = intersect_mod_2pi(iv(-3.0, 3.0), iv(2.9, 3.4));
    assert_eq!(m.pieces, 2);
    assert!(m.theta.inf() <= -3.0 && m.theta.sup() >= 3.0);
    // Disjoint modulo 2π.
    assert_eq!(intersect_mod_2pi(iv(0.0, 1.0), iv(2.0, 3.0)).pieces, 0);
    // A prediction of 2π or more is replaced by the arc.
    let m = intersect_mod_2pi(iv(-4.0, 4.0), iv(1.0, 1.5));
    assert!(m.theta.wid() < 0.6 && m.theta.contains(1.2));
    let m = intersect_mod_2pi(Interval::ENTIRE, iv(1.0, 1.5));
    assert!(m.theta.wid() < 0.6);
}

#[test]
fn erratum_e3_paper_formulas_are_unsound_ours_are_not() {
    // σ₁₂ ∈ [−1, 1], σ₂₂ ∈ [1, 2]: true heading range [45°, 135°], true minimum speed 1.
    let (vx, vy) = (iv(-1.0, 1.0), iv(1.0, 2.0));
    let paper = paper_heading_speed(vx, vy);
    let deg = |r: f64| r.to_degrees();
    assert!((deg(paper.theta_lower) + 45.0).abs() < 1e-9);
    assert!((deg(paper.theta_upper) - 2f64.atan().to_degrees()).abs() < 1e-9);
    assert!((paper.v_lower - 2f64.sqrt()).abs() < 1e-12);
    // Paper's θ misses 135° (the corner (−1, 1)) and v̲ = √2 misses the speed 1 at (0, 1).
    assert!(!paper.theta().contains(135f64.to_radians()));
    assert!(!paper.v().contains(1.0));
    // Ours (no slip: zero bounds), from a prediction that says nothing.
    let b = zero_bounds();
    let pred = HeadingSpeed {
        theta: iv(-10.0, 10.0),
        v: iv(0.01, 100.0),
    };
    let (out, _) = intersect_with_velocity(pred, vx, vy, &b);
    let mut paper_misses = 0;
    for i in 0..=20 {
        for j in 0..=20 {
            let (x, y) = (-1.0 + 0.1 * i as f64, 1.0 + 0.05 * j as f64);
            let (th, sp) = (y.atan2(x), x.hypot(y));
            assert!(Heading::Arc(out.theta).contains_angle(th), "θ {th}");
            assert!(out.v.contains(sp), "v {sp}");
            if !paper.theta().contains(th) || !paper.v().contains(sp) {
                paper_misses += 1;
            }
        }
    }
    assert!(
        paper_misses > 100,
        "paper formulas miss {paper_misses} of 441 points"
    );
}

// ---------------------------------------------------------------- trig

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1024))]

    /// The fast enclosures contain inari's (MPFR, correctly rounded) sin/cos of points inside,
    /// and are near-tight for point arguments.
    #[test]
    fn fast_sin_cos_encloses(
        c in prop_oneof![-1e5..1e5f64, -20.0..20.0f64, (-8i32..8).prop_map(|m| m as f64 * PI / 2.0)],
        w in prop_oneof![Just(0.0), 0.0..1e-6f64, 0.0..7.0f64], t in 0.0..=1.0f64,
    ) {
        let x = iv(c, c + w);
        let (s, co) = sin_cos(x);
        let p = point((c + t * w).min(x.sup()));
        prop_assert!(p.sin().subset(s), "sin {p:?}: {:?} vs {s:?}", p.sin());
        prop_assert!(p.cos().subset(co), "cos {p:?}: {:?} vs {co:?}", p.cos());
        if w == 0.0 {
            prop_assert!(s.wid() < 1e-10 && co.wid() < 1e-10);
        } else if w < 6.0 {
            let (rs, rc) = (x.sin(), x.cos());
            prop_assert!(s.wid() <= rs.wid() + 1e-10 && co.wid() <= rc.wid() + 1e-10);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1024))]

    /// The propose-and-verify heading box contains the MPFR heading of random points of the box
    /// and is never wider than `atan2_box` (+1e-9), including boxes across the branch cut.
    #[test]
    fn fast_atan2_box_encloses(
        cx in -10.0..10.0f64, cy in -10.0..10.0f64,
        wx in prop_oneof![Just(0.0), 0.0..0.5f64, 0.0..5.0f64],
        wy in prop_oneof![Just(0.0), 0.0..0.5f64, 0.0..5.0f64],
        tx in 0.0..=1.0f64, ty in 0.0..=1.0f64,
    ) {
        let (x, y) = (iv(cx, cx + wx), iv(cy, cy + wy));
        let fast = atan2_box_fast(x, y);
        let px = (cx + tx * wx).min(x.sup());
        let py = (cy + ty * wy).min(y.sup());
        prop_assume!(px != 0.0 || py != 0.0);
        let truth = point(py).atan2(point(px));
        prop_assert!(fast.contains_angle(truth.inf()) && fast.contains_angle(truth.sup()),
            "{fast:?} misses atan2({py}, {px}) = {truth:?}");
        match (fast, atan2_box(x, y)) {
            (Heading::Arc(f), Heading::Arc(s)) => prop_assert!(f.wid() <= s.wid() + 1e-9),
            (Heading::FullCircle, Heading::FullCircle) => {}
            other => prop_assert!(false, "kinds differ: {other:?}"),
        }
    }
}

// ---------------------------------------------------------------- control

#[test]
fn paper_gains_and_error_matrix() {
    let g = AxisGains::paper();
    assert_eq!((g.k1, g.k2), (25.0, 10.0));
    let h = error_dynamics_matrix(&Rational::from(5), &Rational::from(1)).unwrap();
    assert_eq!(h[(1, 0)], Rational::from(-25));
    assert_eq!(h[(1, 1)], Rational::from(-10));
    assert_eq!(h[(0, 1)], Rational::from(1));
    // ξ = 1: a double root at −Γ, so the characteristic polynomial is (s + 5)².
    let p = gtrack::exact::char_poly(&h).unwrap();
    assert!(gtrack::exact::routh_hurwitz_poly(&p).is_certified());
}

fn circle_reference(t: f64) -> FlatReference {
    // x = 2 cos(t/2), y = 2 sin(t/2) + t: speed ≥ 0.4 everywhere.
    FlatReference {
        x: [
            2.0 * (0.5 * t).cos(),
            -(0.5 * t).sin(),
            -0.5 * (0.5 * t).cos(),
        ],
        y: [
            2.0 * (0.5 * t).sin() + t,
            (0.5 * t).cos() + 1.0,
            -0.5 * (0.5 * t).sin(),
        ],
    }
}

#[test]
fn fbtc_tracks_on_the_nominal_model() {
    // From a 0.5 m, 10° offset, the nominal closed loop (8) + (17) converges (poles at −5).
    let gains = TrackingGains::paper();
    let r0 = circle_reference(0.0);
    let f0 = state_from_flat(r0.x, r0.y).unwrap();
    let mut x = f0.state;
    x[0] += 0.5;
    x[3] += 0.17;
    let h = 1e-3;
    let mut saturated = 0;
    for k in 0..5000 {
        let t = k as f64 * h;
        let out = fbtc(&circle_reference(t), &x, &gains, V_MIN);
        saturated += out.saturated as u32;
        x = rk4_step(&x, out.u, t, h, |_| SlipDisturbance::ZERO);
    }
    let r = circle_reference(5.0);
    let err = (x[0] - r.x[0]).hypot(x[1] - r.y[0]);
    assert!(err < 1e-3, "tracking error after 5 s: {err}");
    assert_eq!(saturated, 0);
}

#[test]
fn gfbtc_uses_the_envelope_centre() {
    let gains = TrackingGains::paper();
    let r = circle_reference(1.0);
    let state: [f64; 4] = [1.0, 2.0, 1.5, 0.7];
    let (sx, sy) = (state[2] * state[3].cos(), state[2] * state[3].sin());
    // A symmetric envelope around the state gives exactly FBTC's input at the state…
    let env = EnvelopeEstimate {
        sigma_x: [iv(0.5, 1.5), iv(sx - 0.25, sx + 0.25)],
        sigma_y: [iv(1.0, 3.0), iv(sy - 0.5, sy + 0.5)],
        theta: iv(0.6, 0.8),
        v: iv(1.0, 2.0),
    };
    let g = gfbtc(&r, &env, &gains, V_MIN);
    let f = fbtc(&r, &state, &gains, V_MIN);
    for j in 0..2 {
        assert!(
            (g.u[j] - f.u[j]).abs() < 1e-9 * (1.0 + f.u[j].abs()),
            "{g:?} vs {f:?}"
        );
        assert!((g.v_cmd[j] - g.feedback[j]).abs() < 1e-9 * (1.0 + g.feedback[j].abs()));
    }
    // …and moving only the upper end of the x-position bound moves u by the feedback gain.
    let mut env2 = env;
    env2.sigma_x[0] = iv(0.5, 2.5);
    let g2 = gfbtc(&r, &env2, &gains, V_MIN);
    let fb = feedback(&r, [1.5, sx], [2.0, sy], &gains);
    assert!(
        (g2.feedback[0] - fb[0]).abs() < 1e-12
            && (g2.feedback[0] - g.feedback[0] + 12.5).abs() < 1e-9
    );
    // A centre speed below v_min saturates and says so.
    let mut env3 = env;
    env3.v = iv(-0.2, 0.3);
    assert!(gfbtc(&r, &env3, &gains, V_MIN).saturated);
}

//! Tests of the reference trajectory (paper (5)–(8), (62)–(64); docs/design.md §6, erratum E9).

use gtrack::exact::{parse_rational, rational_to_string, Rational};
use gtrack::reference::*;
use gtrack::Verdict;
use proptest::prelude::*;

fn r(text: &str) -> Rational {
    parse_rational(text).unwrap()
}

fn paper_design() -> Design {
    design(&ReferenceSpec::paper(), &DesignOptions::default()).expect("paper reference designs")
}

fn bern(t0: &str, tf: &str, coeffs: &[&str]) -> Bernstein {
    Bernstein::new(r(t0), r(tf), coeffs.iter().map(|c| r(c)).collect()).unwrap()
}

// ---------------------------------------------------------------- end conditions and (62)

#[test]
fn end_conditions_are_exact() {
    let d = paper_design();
    let spec = ReferenceSpec::paper();
    let (x, y) = d.reference.position();
    let (dx, dy) = d.reference.velocity();
    let (t0, tf) = (r("0"), r("5"));
    assert_eq!(d.reference.degree(), 11);
    assert_eq!(x.eval(&t0), r("0"));
    assert_eq!(y.eval(&t0), r("0"));
    assert_eq!(x.eval(&tf), r("4"));
    assert_eq!(y.eval(&tf), r("7"));
    for t in [&t0, &tf] {
        assert_eq!(dx.eval(t), r("1"));
        assert_eq!(dy.eval(t), r("1"));
        // v_d = √2 at both ends: checked exactly as v² = 2.
        assert_eq!(d.reference.speed_squared().eval(t), r("2"));
    }
    assert!(check_end_conditions(&spec, &d.reference).is_ok());
    // The fixed control points are the exact rationals of the end conditions.
    let fixed = spec.fixed_control_points();
    assert_eq!(fixed[0][1], (1, r("5/11")));
    assert_eq!(fixed[1][2], (10, r("72/11")));
}

#[test]
fn every_constraint_of_62_is_certified() {
    let d = paper_design();
    let spec = ReferenceSpec::paper();
    let kinds = ConstraintKind::applicable(&spec.constraints);
    assert_eq!(kinds.len(), 7);
    assert_eq!(d.certificate.constraints.len(), 7);
    for kind in kinds {
        let v = check_constraint(&d.reference, &spec.constraints, kind, 4096);
        let cert = v.certificate().unwrap_or_else(|| panic!("{kind:?}: {v:?}"));
        let (_, side, bound) = polynomial_bound(&spec.constraints, kind);
        match side {
            Side::AtLeast => assert!(cert.certified_bound >= bound, "{kind:?}"),
            _ => assert!(cert.certified_bound <= bound, "{kind:?}"),
        }
    }
    assert!(d.certificate.all_certified());
    let summary = d.certificate.recheck().expect("certificate re-checks");
    assert_eq!(summary.certified, 7);
    assert_eq!(summary.ranges, 5);
    // Dense f64 sampling agrees with the certified claims (a sanity check, not the proof).
    for i in 0..=5000 {
        let n = d.reference.nominal(i as f64 * 1e-3);
        assert!((0.0..=5.0).contains(&n.x) && (0.0..=10.0).contains(&n.y));
        assert!(n.v >= 0.1 && n.v <= 10.0);
        assert!(n.theta.abs() <= std::f64::consts::FRAC_PI_2);
    }
}

#[test]
fn certified_ranges_enclose_the_curve() {
    let d = paper_design();
    for range in &d.certificate.ranges {
        let p = range.quantity.polynomial(&d.reference);
        let (lo, hi) = (r(&range.min.certified), r(&range.max.certified));
        assert!(lo <= r(&range.min.attained) && r(&range.max.attained) <= hi);
        assert_eq!(p.eval(&r(&range.min.at)), r(&range.min.attained));
        for i in 0..=200 {
            let v = p.eval(&Rational::from((i, 40)));
            assert!(lo <= v && v <= hi, "{:?} at {i}/40", range.quantity);
        }
    }
    let heading = d.reference.heading_enclosure(7).interval();
    assert!(heading.inf() > -std::f64::consts::FRAC_PI_2);
    assert!(heading.sup() < std::f64::consts::FRAC_PI_2);
    for i in 0..=500 {
        let theta = d.reference.nominal(i as f64 * 0.01).theta;
        assert!(
            heading.contains(theta),
            "θ({i}/100) = {theta} outside {heading:?}"
        );
    }
}

// ---------------------------------------------------------------- infeasible constraint sets

fn with(field: &str, value: &str) -> ReferenceSpec {
    let mut spec = ReferenceSpec::paper();
    let c = &mut spec.constraints;
    let v = r(value);
    match field {
        "x_max" => c.x_max = v,
        "y_min" => c.y_min = v,
        "v_min" => c.v_min = v,
        "v_max" => c.v_max = v,
        _ => unreachable!(),
    }
    spec
}

#[test]
fn infeasible_end_position_is_reported_and_refuted() {
    let spec = with("x_max", "3");
    match design(&spec, &DesignOptions::default()) {
        Err(ReferenceError::QpInfeasible {
            end_conflict: Some(c),
            ..
        }) => {
            assert_eq!(c.constraint, ConstraintKind::XMax);
            assert_eq!((c.t.clone(), c.value.clone()), (r("5"), r("4")));
        }
        other => panic!("expected an infeasible QP, got {other:?}"),
    }
    // The exact check refutes any curve with these end conditions, e.g. the paper's design.
    let d = paper_design();
    let cert = ReferenceCertificate::build(&spec, &d.reference, &DesignOptions::default());
    assert!(!cert.all_certified());
    let claim = &cert.constraints[1];
    assert_eq!(claim.kind, ConstraintKind::XMax);
    match &claim.verdict {
        ClaimVerdict::Refuted { t, value } => {
            assert!(r(value) > r("3"));
            assert_eq!(d.reference.position().0.eval(&r(t)), r(value));
        }
        v => panic!("{v:?}"),
    }
    // A certificate of a refutation re-checks (its witness is exact) …
    assert_eq!(cert.recheck().unwrap().refuted, 1);
}

#[test]
fn infeasible_end_speed_is_refuted_on_v_squared() {
    // v(0) = √2 > 1: irrational, so the check is v² = 2 > 1, exactly.
    let spec = with("v_max", "1");
    match propose(&spec) {
        Err(ReferenceError::QpInfeasible {
            end_conflict: Some(c),
            ..
        }) => {
            assert_eq!(c.constraint, ConstraintKind::SpeedMax);
            assert_eq!((c.value.clone(), c.bound.clone()), (r("2"), r("1")));
        }
        other => panic!("expected an infeasible QP, got {other:?}"),
    }
    let d = paper_design();
    let v = check_constraint(
        &d.reference,
        &spec.constraints,
        ConstraintKind::SpeedMax,
        4096,
    );
    let w = v.refutation().expect("refuted");
    assert!(w.value > r("1"));
    assert_eq!(d.reference.speed_squared().eval(&w.t), w.value);
}

#[test]
fn interior_violation_has_an_interior_witness() {
    // v ≤ 1.5: the ends are fine (√2 < 1.5) but the path is too long for 5 s.
    let spec = with("v_max", "1.5");
    match propose(&spec) {
        Err(ReferenceError::QpInfeasible { end_conflict, .. }) => assert!(end_conflict.is_none()),
        other => panic!("expected an infeasible QP, got {other:?}"),
    }
    let d = paper_design();
    let v = check_constraint(
        &d.reference,
        &spec.constraints,
        ConstraintKind::SpeedMax,
        4096,
    );
    let w = v.refutation().expect("refuted");
    assert!(
        w.t > r("0") && w.t < r("5"),
        "witness {}",
        rational_to_string(&w.t)
    );
    assert!(w.value > r("9/4"));
    assert_eq!(d.reference.speed_squared().eval(&w.t), w.value);
}

#[test]
fn sufficient_conditions_are_conservative_and_say_so() {
    // ẋ ≥ 1.05 on control points contradicts ẋ(0) = 1, so the QP fails, yet the exact check
    // certifies v ≥ 1.05 for the paper's curve: the QP failure carries no exact conflict.
    let spec = with("v_min", "1.05");
    match propose(&spec) {
        Err(ReferenceError::QpInfeasible { end_conflict, .. }) => assert!(end_conflict.is_none()),
        other => panic!("expected an infeasible QP, got {other:?}"),
    }
    let d = paper_design();
    let v = check_constraint(
        &d.reference,
        &spec.constraints,
        ConstraintKind::SpeedMin,
        4096,
    );
    assert!(v.is_certified(), "{v:?}");
}

#[test]
fn violating_curve_is_not_certified() {
    // ẋ < 0 somewhere: x goes 0 → 2 → −1 → 4 (control points), heading must be refuted.
    let t = ["0", "5"];
    let x = bern(t[0], t[1], &["0", "3", "-3", "4"]);
    let y = bern(t[0], t[1], &["0", "1", "2", "3"]);
    let reference = Reference::new(x, y).unwrap();
    let mut spec = ReferenceSpec::paper();
    spec.degree = 3;
    let cert = ReferenceCertificate::build(&spec, &reference, &DesignOptions::default());
    let heading = cert
        .constraints
        .iter()
        .find(|c| c.kind == ConstraintKind::Heading)
        .unwrap();
    match &heading.verdict {
        ClaimVerdict::Refuted { t, value } => {
            assert!(r(value) < r("0"));
            assert_eq!(reference.velocity().0.eval(&r(t)), r(value));
        }
        v => panic!("{v:?}"),
    }
    assert!(!cert.all_certified());
    // The end conditions of the paper do not hold for this curve: recheck rejects it.
    assert!(matches!(
        cert.recheck(),
        Err(RecheckError::EndCondition { .. })
    ));
}

#[test]
fn touching_bound_is_inconclusive_not_certified() {
    // p(s) = (s² − ½)² on [0, 1] touches 0 at the irrational s = 1/√2, which no dyadic split
    // reaches; near a double root the middle control point of every piece is negative, so the
    // hull test never succeeds there: the answer must be Inconclusive, never a silent pass.
    let s2 = bern("0", "1", &["0", "0", "1"]); // s²
    let half = bern("0", "1", &["1/2"]);
    let p = s2.add(&half.neg()).unwrap();
    let p = p.mul(&p).unwrap();
    for strict in [false, true] {
        let bound = LowerBound {
            bound: r("0"),
            strict,
        };
        let v = check_lower(&p, &bound, 64);
        assert!(matches!(v, Verdict::Inconclusive { .. }), "{v:?}");
    }
    // Slightly below the touching value it certifies; slightly above it refutes.
    let below = LowerBound {
        bound: r("-1/1000"),
        strict: false,
    };
    assert!(check_lower(&p, &below, 4096).is_certified());
    let above = LowerBound {
        bound: r("1/1000"),
        strict: false,
    };
    let w = check_lower(&p, &above, 4096);
    let w = w.refutation().expect("refuted");
    assert!(w.value < r("1/1000"));
    assert_eq!(p.eval(&w.t), w.value);
}

// ---------------------------------------------------------------- certificate tampering

fn forge(
    cert: &ReferenceCertificate,
    edit: impl FnOnce(&mut ReferenceCertificate),
) -> ReferenceCertificate {
    let mut c = cert.clone();
    edit(&mut c);
    c
}

/// Re-derives the objective so that only the claim checks can catch the forgery.
fn with_objective(mut c: ReferenceCertificate) -> ReferenceCertificate {
    if let Ok((_, reference)) = c.reference() {
        c.objective = rational_to_string(&reference.acceleration_cost());
    }
    c
}

/// One forgery of a certificate.
type Edit = Box<dyn Fn(&mut ReferenceCertificate)>;

fn bump(text: &str, delta: &str) -> String {
    rational_to_string(&(r(text) + r(delta)))
}

#[test]
fn certificate_round_trips_through_json() {
    let d = paper_design();
    let json = serde_json::to_string(&d.certificate).unwrap();
    let back: ReferenceCertificate = serde_json::from_str(&json).unwrap();
    assert_eq!(back, d.certificate);
    assert!(back.recheck().is_ok());
    let (spec, reference) = back.reference().unwrap();
    assert_eq!(spec, ReferenceSpec::paper());
    assert_eq!(reference.position(), d.reference.position());
}

#[test]
fn changing_any_control_point_fails_recheck() {
    let cert = paper_design().certificate;
    for axis in 0..2 {
        for k in 0..12 {
            let edit = |c: &mut ReferenceCertificate| {
                let pts = if axis == 0 {
                    &mut c.control_x
                } else {
                    &mut c.control_y
                };
                pts[k] = bump(&pts[k], "1/1000000");
            };
            let plain = forge(&cert, edit);
            assert!(plain.recheck().is_err(), "axis {axis}, point {k}");
            // A forger who also recomputes the objective is caught by the end conditions
            // (k ∈ {0, 1, 10, 11}) or by the exact attained values of the ranges.
            let careful = with_objective(forge(&cert, edit));
            let err = careful
                .recheck()
                .expect_err("forged control point accepted");
            match k {
                0 | 1 | 10 | 11 => assert!(matches!(err, RecheckError::EndCondition { .. })),
                _ => assert!(matches!(err, RecheckError::Range { .. }), "{err}"),
            }
        }
    }
}

#[test]
fn control_point_breaking_a_bound_fails_the_claim() {
    let cert = paper_design().certificate;
    // α_x5 = 100 pushes x far above 5 while the end conditions still hold.
    let forged = with_objective(forge(&cert, |c| c.control_x[5] = "100".to_owned()));
    match forged.recheck() {
        Err(RecheckError::Claim { kind, .. }) => assert_eq!(kind, ConstraintKind::XMax),
        other => panic!("{other:?}"),
    }
}

#[test]
fn changing_a_bound_fails_recheck() {
    let cert = paper_design().certificate;
    // Spec bound changed alone: the claim's bound no longer matches.
    let forged = forge(&cert, |c| c.spec.constraints.x_max = "3".to_owned());
    assert!(matches!(forged.recheck(), Err(RecheckError::Bound { .. })));
    // Spec and claim bound changed together: the certified bound 4 is weaker than 3.
    let forged = forge(&cert, |c| {
        c.spec.constraints.x_max = "3".to_owned();
        c.constraints[1].bound = "3".to_owned();
    });
    assert!(matches!(forged.recheck(), Err(RecheckError::Claim { .. })));
    // … and a forged certified bound of 3 is re-proved and fails (x(5) = 4).
    let forged = forge(&cert, |c| {
        c.spec.constraints.x_max = "3".to_owned();
        c.constraints[1].bound = "3".to_owned();
        c.constraints[1].verdict = ClaimVerdict::Certified {
            certified_bound: "3".to_owned(),
            pieces: 1,
        };
    });
    assert!(matches!(forged.recheck(), Err(RecheckError::Claim { .. })));
    // A v_max just above the true max speed (≈ 1.7464) with a forged proof below it.
    let forged = forge(&cert, |c| {
        c.spec.constraints.v_max = "1.75".to_owned();
        c.constraints[5].bound = "49/16".to_owned();
        c.constraints[5].verdict = ClaimVerdict::Certified {
            certified_bound: "3".to_owned(),
            pieces: 1,
        };
    });
    match forged.recheck() {
        Err(RecheckError::Claim { kind, reason }) => {
            assert_eq!(kind, ConstraintKind::SpeedMax);
            assert!(reason.contains("fails"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    // The honest certificate for v_max = 1.75 does re-check (the bound needs subdivision).
    let mut spec = ReferenceSpec::paper();
    spec.constraints.v_max = r("1.75");
    let (_, reference) = cert.reference().unwrap();
    let honest = ReferenceCertificate::build(&spec, &reference, &DesignOptions::default());
    assert!(honest.all_certified());
    match &honest.constraints[5].verdict {
        ClaimVerdict::Certified { pieces, .. } => assert!(*pieces > 1, "hull alone sufficed"),
        v => panic!("{v:?}"),
    }
    assert!(honest.recheck().is_ok());
    // Changing the end conditions fails too.
    let forged = forge(&cert, |c| c.spec.end.velocity[0] = "1.5".to_owned());
    assert!(matches!(
        forged.recheck(),
        Err(RecheckError::EndCondition { .. })
    ));
}

#[test]
fn tampered_witness_and_ranges_fail_recheck() {
    let d = paper_design();
    let spec = with("x_max", "3");
    let cert = ReferenceCertificate::build(&spec, &d.reference, &DesignOptions::default());
    assert!(cert.recheck().is_ok());
    let ClaimVerdict::Refuted { t, value } = cert.constraints[1].verdict.clone() else {
        panic!("expected a refutation");
    };
    for (t2, v2) in [
        (t.clone(), "7/2".to_owned()),    // wrong value
        ("4".to_owned(), value.clone()),  // wrong time
        ("6".to_owned(), "4".to_owned()), // outside [t0, tf]
        ("0".to_owned(), "0".to_owned()), // exact, but does not violate x ≤ 3
    ] {
        let forged = forge(&cert, |c| {
            c.constraints[1].verdict = ClaimVerdict::Refuted { t: t2, value: v2 }
        });
        assert!(matches!(forged.recheck(), Err(RecheckError::Claim { .. })));
    }
    let cert = d.certificate;
    let edits: Vec<Edit> = vec![
        // Lower bound of min ẋ raised above the attained value.
        Box::new(|c| {
            c.ranges[2].min.certified = bump(&c.ranges[2].min.attained, "1/1000000000000")
        }),
        // Attained value of max v² altered.
        Box::new(|c| {
            c.ranges[4].max.attained = bump(&c.ranges[4].max.attained, "1/1000000000000000")
        }),
        // Upper bound of max v² lowered below the true maximum, with a matching fake witness.
        Box::new(|c| {
            c.ranges[4].max.certified = "3".to_owned();
            c.ranges[4].max.attained = "2".to_owned();
            c.ranges[4].max.at = "0".to_owned();
        }),
        // A range dropped.
        Box::new(|c| {
            c.ranges.pop();
        }),
        // A claim dropped.
        Box::new(|c| {
            c.constraints.pop();
        }),
        Box::new(|c| c.schema = "gtrack.reference/0".to_owned()),
        Box::new(|c| c.control_y[3] = "not a number".to_owned()),
    ];
    for (i, edit) in edits.iter().enumerate() {
        let forged = forge(&cert, edit);
        assert!(forged.recheck().is_err(), "edit {i} accepted");
    }
}

// ---------------------------------------------------------------- f64 evaluation and flatness

#[test]
fn f64_evaluation_agrees_with_exact() {
    let d = paper_design();
    let mut worst = 0.0f64;
    for i in 0..=1000 {
        let t = i as f64 * 5e-3;
        let tq = Rational::from_f64(t).unwrap();
        let s = d.reference.sample(t);
        let got = [s.x, s.y, s.dx, s.dy, s.ddx, s.ddy, s.dddx, s.dddy];
        for order in 0..4 {
            let (px, py) = d.reference.derivative(order).unwrap();
            for (axis, p) in [px, py].into_iter().enumerate() {
                let err = (got[2 * order + axis] - p.eval(&tq).to_f64()).abs();
                worst = worst.max(err);
            }
        }
    }
    assert!(worst <= 1e-12, "worst f64 error {worst:e}");
    assert!(d.reference.derivative(4).is_none());
}

/// Nominal model (8) with inputs u₁(t), w_d(t) from the flatness maps.
fn model(reference: &Reference, t: f64, s: [f64; 4]) -> [f64; 4] {
    let n = reference.nominal(t);
    [s[3].cos() * s[2], s[3].sin() * s[2], n.u1, n.w]
}

#[test]
fn flatness_round_trip_reproduces_the_reference() {
    let d = paper_design();
    let reference = &d.reference;
    let h = 1e-3;
    let n0 = reference.nominal(0.0);
    assert!((n0.v - 2f64.sqrt()).abs() < 1e-15);
    assert!((n0.theta - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
    let mut state = [n0.x, n0.y, n0.v, n0.theta];
    let mut worst = 0.0f64;
    for k in 0..5000 {
        let t = k as f64 * h;
        let add = |a: [f64; 4], b: [f64; 4], c: f64| [0, 1, 2, 3].map(|i| a[i] + c * b[i]);
        let k1 = model(reference, t, state);
        let k2 = model(reference, t + h / 2.0, add(state, k1, h / 2.0));
        let k3 = model(reference, t + h / 2.0, add(state, k2, h / 2.0));
        let k4 = model(reference, t + h, add(state, k3, h));
        state =
            [0, 1, 2, 3].map(|i| state[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        let want = reference.nominal((k + 1) as f64 * h);
        worst = worst
            .max((state[0] - want.x).abs())
            .max((state[1] - want.y).abs());
        assert!((state[2] - want.v).abs() < 1e-6 && (state[3] - want.theta).abs() < 1e-6);
    }
    assert!(worst <= 1e-6, "round-trip position error {worst:e}");
    // The end state is X(5) = [4, 7, √2, 45°].
    let end = [4.0, 7.0, 2f64.sqrt(), std::f64::consts::FRAC_PI_4];
    for i in 0..4 {
        assert!(
            (state[i] - end[i]).abs() < 1e-6,
            "component {i}: {}",
            state[i]
        );
    }
}

#[test]
fn flatness_maps_match_their_definitions() {
    let d = paper_design();
    for i in 0..=50 {
        let t = i as f64 * 0.1;
        let s = d.reference.sample(t);
        let n = nominal_from(&s);
        assert!((n.v * n.theta.cos() - s.dx).abs() < 1e-12);
        assert!((n.v * n.theta.sin() - s.dy).abs() < 1e-12);
        // w = θ̇ and u₁ = v̇ by central differences of θ_d and v_d.
        let e = 1e-5;
        let (a, b) = (d.reference.nominal(t - e), d.reference.nominal(t + e));
        assert!(((b.theta - a.theta) / (2.0 * e) - n.w).abs() < 1e-6);
        assert!(((b.v - a.v) / (2.0 * e) - n.u1).abs() < 1e-6);
    }
}

// ---------------------------------------------------------------- exact polynomial algebra

#[test]
fn gram_matrix_matches_the_product_integral() {
    let d = paper_design();
    let (x, y) = d.reference.position();
    let h = acceleration_gram(11, &r("0"), &r("5")).unwrap();
    let quad = |p: &Bernstein| {
        let c = p.coeffs();
        let mut sum = Rational::new();
        for i in 0..c.len() {
            for j in 0..c.len() {
                sum += Rational::from(&h[(i, j)] * &c[i]) * &c[j];
            }
        }
        sum
    };
    assert_eq!(quad(x) + quad(y), d.reference.acceleration_cost());
    assert_eq!(
        rational_to_string(&d.reference.acceleration_cost()),
        d.certificate.objective
    );
    // The minimum-acceleration curve under inactive constraints is the cubic Hermite
    // interpolant (cost 0.48 exactly); the snapped QP solution is within 1e-8 of it.
    let cost = d.reference.acceleration_cost().to_f64();
    assert!((cost - 0.48).abs() < 1e-8, "{cost}");
    assert!((d.proposal.objective - 0.48).abs() < 1e-6);
}

#[test]
fn derivative_subdivision_and_product_on_a_known_polynomial() {
    // p(t) = t² on [1, 3]: control points 1, 3, 9 (p(1) = 1, p'(1)·(2/2) = 2 → 1 + 2, p(3) = 9).
    let p = bern("1", "3", &["1", "3", "9"]);
    assert_eq!(p.eval(&r("2")), r("4"));
    let dp = p.derivative();
    assert_eq!(dp.coeffs(), &[r("2"), r("6")]);
    assert_eq!(dp.derivative().coeffs(), &[r("2")]);
    assert_eq!(dp.derivative().derivative().coeffs(), &[r("0")]);
    let (left, right) = p.subdivide(&r("2")).unwrap();
    assert_eq!((left.tf(), right.t0()), (&r("2"), &r("2")));
    assert_eq!((left.last(), right.first()), (&r("4"), &r("4")));
    assert_eq!(left.eval(&r("3/2")), r("9/4"));
    assert!(p.subdivide(&r("3")).is_err());
    let p4 = p.mul(&p).unwrap();
    assert_eq!(p4.degree(), 4);
    assert_eq!(p4.eval(&r("5/2")), r("625/16"));
    assert_eq!(p.integral(), r("26/3"));
    assert!(p.add(&bern("0", "3", &["1"])).is_err());
    assert!(Bernstein::new(r("1"), r("1"), vec![r("0")]).is_err());
    assert!(Bernstein::new(r("0"), r("1"), vec![]).is_err());
}

fn rational_in(lo: i64, hi: i64) -> impl Strategy<Value = Rational> {
    (lo..=hi, 1i64..=64).prop_map(|(n, d)| Rational::from((n, d)))
}

prop_compose! {
    fn poly()(t0 in rational_in(-20, 20), len in rational_in(1, 20),
              coeffs in prop::collection::vec(rational_in(-1000, 1000), 1..=13))
              -> Bernstein {
        let tf = Rational::from(&t0 + &len);
        Bernstein::new(t0, tf, coeffs).unwrap()
    }
}

prop_compose! {
    /// A polynomial and a rational point u ∈ [0, 1] (in local parameter).
    fn poly_and_u()(p in poly(), num in 0i64..=1000, den in 1i64..=1000) -> (Bernstein, Rational) {
        let u = Rational::from((num.min(den), den));
        (p, u)
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn exact_value_lies_in_the_hull_and_subdivision_reproduces_it((p, u) in poly_and_u(),
                                                                   w in 0i64..=64) {
        let t = p.time_at(&u);
        let value = p.eval(&t);
        let (lo, hi) = p.hull();
        prop_assert!(*lo <= value && value <= *hi);
        if t > *p.t0() && t < *p.tf() {
            let (left, right) = p.subdivide(&t).unwrap();
            prop_assert_eq!(left.last(), &value);
            prop_assert_eq!(right.first(), &value);
            // Each piece is the same polynomial: check at an interior point of each.
            let frac = Rational::from((w, 64));
            let tl = left.time_at(&frac);
            let tr = right.time_at(&frac);
            prop_assert_eq!(left.eval(&tl), p.eval(&tl));
            prop_assert_eq!(right.eval(&tr), p.eval(&tr));
            // Hulls shrink under subdivision.
            prop_assert!(left.hull().0 >= lo && left.hull().1 <= hi);
        }
    }

    #[test]
    fn algebra_identities_hold_exactly((p, u) in poly_and_u(), c in prop::collection::vec(
            rational_in(-50, 50), 1..=6)) {
        let t = p.time_at(&u);
        let q = Bernstein::new(p.t0().clone(), p.tf().clone(), c).unwrap();
        prop_assert_eq!(p.mul(&q).unwrap().eval(&t), p.eval(&t) * q.eval(&t));
        prop_assert_eq!(p.add(&q).unwrap().eval(&t), p.eval(&t) + q.eval(&t));
        prop_assert_eq!(p.elevate().eval(&t), p.eval(&t));
        // (p²)' = 2 p p', coefficient by coefficient (same degree 2n − 1).
        if p.degree() > 0 {
            let lhs = p.mul(&p).unwrap().derivative();
            let rhs = p.mul(&p.derivative()).unwrap().scale(&Rational::from(2));
            prop_assert_eq!(lhs, rhs);
        }
    }

    #[test]
    fn f64_evaluation_is_close((p, u) in poly_and_u()) {
        let t = p.time_at(&u);
        let tf = t.to_f64();
        let tq = Rational::from_f64(tf).unwrap();
        let exact = p.eval(&tq).to_f64();
        let scale: f64 = 1.0 + p.coeffs().iter().map(|c| c.to_f64().abs()).sum::<f64>();
        let fast = BernsteinF64::from_exact(&p).eval(tf);
        prop_assert!((fast - exact).abs() <= 1e-13 * scale, "{} vs {}", fast, exact);
    }

    #[test]
    fn reference_sample_matches_exact_derivatives(p in poly(), num in 0i64..=64,
                                                  c in prop::collection::vec(
                                                      rational_in(-50, 50), 1..=13)) {
        // y on the same interval and of the same degree as p (pad or cut c).
        let mut c = c;
        c.resize(p.degree() + 1, Rational::from(1));
        let q = Bernstein::new(p.t0().clone(), p.tf().clone(), c).unwrap();
        let reference = Reference::new(p.clone(), q).unwrap();
        let t = p.time_at(&Rational::from((num, 64))).to_f64();
        let tq = Rational::from_f64(t).unwrap();
        let s = reference.sample(t);
        let got = [s.x, s.y, s.dx, s.dy, s.ddx, s.ddy, s.dddx, s.dddy];
        for order in 0..4 {
            let (px, py) = reference.derivative(order).unwrap();
            for (axis, poly) in [px, py].into_iter().enumerate() {
                let scale: f64 =
                    1.0 + poly.coeffs().iter().map(|c| c.to_f64().abs()).sum::<f64>();
                let exact = poly.eval(&tq).to_f64();
                let err = (got[2 * order + axis] - exact).abs();
                prop_assert!(err <= 1e-13 * scale, "order {} axis {}: {} vs {}",
                             order, axis, got[2 * order + axis], exact);
            }
        }
    }

    #[test]
    fn bound_verdicts_are_sound(p in poly(), b in rational_in(-1000, 1000),
                                 samples in prop::collection::vec(0i64..=256, 8)) {
        let bound = LowerBound { bound: b.clone(), strict: false };
        match check_lower(&p, &bound, 64) {
            Verdict::Certified(c) => {
                prop_assert!(c.certified_bound >= b);
                for k in samples {
                    let t = p.time_at(&Rational::from((k, 256)));
                    prop_assert!(p.eval(&t) >= c.certified_bound);
                }
            }
            Verdict::Refuted(w) => {
                prop_assert!(w.t >= *p.t0() && w.t <= *p.tf());
                prop_assert_eq!(p.eval(&w.t), w.value.clone());
                prop_assert!(w.value < b);
            }
            _ => {}
        }
        let tol = Rational::from((1, 1000));
        let lo = min_enclosure(&p, &tol, 64);
        let hi = max_enclosure(&p, &tol, 64);
        prop_assert_eq!(p.eval(&lo.at), lo.attained.clone());
        prop_assert_eq!(p.eval(&hi.at), hi.attained.clone());
        prop_assert!(lo.certified <= lo.attained && hi.attained <= hi.certified);
        for k in 0..=16 {
            let v = p.eval(&p.time_at(&Rational::from((k, 16))));
            prop_assert!(lo.certified <= v && v <= hi.certified);
        }
    }
}

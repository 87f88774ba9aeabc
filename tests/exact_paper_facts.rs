//! The paper's design-time numbers, checked exactly (docs/design.md §3, "paper numbers that do check
//! out"), the floating-point counter-demonstration that motivates the exact layer, and the E3
//! counterexample to the corner formulas (44)–(45).

use gtrack::exact::{
    char_poly, check_hurwitz_witness, metzler, metzler_hurwitz, routh_hurwitz_matrix, Poly, RMat,
    Rational,
};
use gtrack::interval::{atan2_box, contains_rational, hypot_box, point, to_degrees, Interval};

fn m(rows: &[&[&str]]) -> RMat {
    RMat::parse(rows).expect("literal matrix")
}

fn q(n: i64, d: i64) -> Rational {
    Rational::from((n, d))
}

/// A = [[0,1],[0,0]], C = [1,0], L = [25,150]ᵀ (paper, simulation 1), G = [[−2,0.2],[3,−0.2]].
struct Paper {
    a: RMat,
    c: RMat,
    l: RMat,
    g: RMat,
}

fn paper() -> Paper {
    Paper {
        a: m(&[&["0", "1"], &["0", "0"]]),
        c: m(&[&["1", "0"]]),
        l: m(&[&["25"], &["150"]]),
        g: m(&[&["-2", "0.2"], &["3", "-0.2"]]),
    }
}

fn a_minus_lc(p: &Paper) -> RMat {
    p.a.sub(&p.l.mul(&p.c).unwrap()).unwrap()
}

#[test]
fn observer_error_matrix_has_poles_minus_10_and_minus_15() {
    let p = paper();
    let f = a_minus_lc(&p);
    assert_eq!(f, m(&[&["-25", "1"], &["-150", "0"]]));
    let cp = char_poly(&f).unwrap();
    // (s + 10)(s + 15) = s² + 25 s + 150.
    assert_eq!(cp, Poly::from_roots(&[q(-10, 1), q(-15, 1)]));
    assert_eq!(cp.coeffs, vec![q(150, 1), q(25, 1), q(1, 1)]);
    assert_eq!(cp.eval(&q(-10, 1)), 0);
    assert_eq!(cp.eval(&q(-15, 1)), 0);
    assert!(routh_hurwitz_matrix(&f).unwrap().is_certified());
}

#[test]
fn g_inverse_is_nonnegative_and_exact() {
    let p = paper();
    // 0.2 must be 1/5, not the binary64 number nearest to it.
    assert_eq!(p.g[(0, 1)], q(1, 5));
    let r = p.g.inverse().unwrap();
    assert_eq!(r, m(&[&["1", "1"], &["15", "10"]]));
    assert!(r.is_nonnegative());
    assert_eq!(p.g.mul(&r).unwrap(), RMat::identity(2));
    assert_eq!(r.mul(&p.g).unwrap(), RMat::identity(2));
    assert_eq!(p.g.det().unwrap(), q(-1, 5));
}

#[test]
fn cooperative_form_is_exactly_diagonal_metzler_and_hurwitz() {
    let p = paper();
    let r = p.g.inverse().unwrap();
    let e = p.g.mul(&a_minus_lc(&p)).unwrap().mul(&r).unwrap();
    assert_eq!(e, RMat::diagonal(&[q(-10, 1), q(-15, 1)]));
    assert_eq!(e[(0, 1)], 0);
    assert_eq!(e[(1, 0)], 0);

    let mz = metzler(&e).unwrap();
    assert_eq!(mz.certificate().unwrap().min_off_diagonal, Some(q(0, 1)));

    let w = metzler_hurwitz(&e).unwrap();
    let w = w.certificate().expect("E is certified Hurwitz");
    assert_eq!(w.v, vec![q(1, 10), q(1, 15)]);
    assert_eq!(w.ev, vec![q(-1, 1), q(-1, 1)]);
    assert!(check_hurwitz_witness(&e, &w.v).unwrap().is_ok());
    // The checker rejects a tampered witness: v₂ = 0 is not > 0, and v = [1, −1] is not > 0.
    assert!(check_hurwitz_witness(&e, &[q(1, 10), q(0, 1)])
        .unwrap()
        .is_err());
    assert!(check_hurwitz_witness(&e, &[q(1, 1), q(-1, 1)])
        .unwrap()
        .is_err());
    // A witness for a different (unstable) matrix is rejected on E v < 0.
    let unstable = RMat::diagonal(&[q(-10, 1), q(1, 1)]);
    assert!(check_hurwitz_witness(&unstable, &w.v).unwrap().is_err());
}

#[test]
fn gl_has_mixed_signs() {
    // Erratum E2: G L = [−20, 45]ᵀ is not ≥ 0, so the paper's noise term +GLη̄ is unsound.
    let p = paper();
    let gl = p.g.mul(&p.l).unwrap();
    assert_eq!(gl, m(&[&["-20"], &["45"]]));
    assert!(!gl.is_nonnegative());
    assert_eq!(gl.pos_part(), m(&[&["0"], &["45"]]));
    assert_eq!(gl.neg_part(), m(&[&["20"], &["0"]]));
}

/// E = G (A − LC) G⁻¹ in plain binary64 with G⁻¹ from the 2×2 formula, as a float-only code
/// would compute it.
fn e_in_f64() -> [[f64; 2]; 2] {
    let g = [[-2.0, 0.2], [3.0, -0.2]];
    let f = [[-25.0, 1.0], [-150.0, 0.0]];
    let det = g[0][0] * g[1][1] - g[0][1] * g[1][0];
    let gi = [
        [g[1][1] / det, -g[0][1] / det],
        [-g[1][0] / det, g[0][0] / det],
    ];
    let mut gf = [[0.0f64; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            for k in 0..2 {
                gf[i][j] += g[i][k] * f[k][j];
            }
        }
    }
    let mut e = [[0.0f64; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            for k in 0..2 {
                e[i][j] += gf[i][k] * gi[k][j];
            }
        }
    }
    e
}

#[test]
fn the_same_e_in_f64_is_not_diagonal() {
    let e = e_in_f64();
    println!("E computed in f64: {e:?}");
    println!("off-diagonals: E12 = {:e}, E21 = {:e}", e[0][1], e[1][0]);
    // This is why the exact layer exists: in floats E is not even provably Metzler.
    assert!(e[0][1] != 0.0 && e[1][0] != 0.0, "{e:?}");
    assert!(
        e[0][1] < 0.0 || e[1][0] < 0.0,
        "some off-diagonal is negative: {e:?}"
    );
    // The float result is close to diag(−10, −15), so it is an accuracy problem, not a blunder.
    assert!((e[0][0] + 10.0).abs() < 1e-12 && (e[1][1] + 15.0).abs() < 1e-12);
    // Read back exactly, the float matrix is refuted as Metzler by the exact predicate.
    let exact = RMat::from_f64_rows(&[e[0].to_vec(), e[1].to_vec()]).unwrap();
    assert!(metzler(&exact).unwrap().is_refuted());
}

/// The paper's (44)–(45) as printed: corner formulas.
fn paper_corner_bounds(s12: (f64, f64), s22: (f64, f64)) -> ((f64, f64), f64) {
    let theta_lo = (s22.0 / s12.0).atan().to_degrees();
    let theta_hi = (s22.1 / s12.1).atan().to_degrees();
    let v_lo = (s12.0 * s12.0 + s22.0 * s22.0).sqrt();
    ((theta_lo, theta_hi), v_lo)
}

#[test]
fn erratum_e3_corner_formulas_miss_true_values_ours_contain_them() {
    let s12 = (-1.0, 1.0);
    let s22 = (1.0, 2.0);
    let ((t_lo, t_hi), v_lo) = paper_corner_bounds(s12, s22);
    println!("paper (44)-(45): theta in [{t_lo:.4} deg, {t_hi:.4} deg], v >= {v_lo:.6}");
    assert!((t_lo + 45.0).abs() < 1e-9);
    assert!((t_hi - 63.434_948_822_922).abs() < 1e-9);
    assert!((v_lo - std::f64::consts::SQRT_2).abs() < 1e-15);
    // The velocity (0, 1) lies in the box: heading 90°, speed 1. The paper's bounds miss both.
    let (true_theta, true_v) = (90.0, 1.0);
    assert!(!(t_lo <= true_theta && true_theta <= t_hi));
    assert!(true_v < v_lo);
    // Also (±1, 1) at 45° and 135°: 135° is missed too.
    assert!(135.0 > t_hi);

    let x = Interval::try_from(s12).unwrap();
    let y = Interval::try_from(s22).unwrap();
    let heading = atan2_box(x, y);
    let arc = heading.interval();
    let quarter = Interval::PI / point(4.0);
    let three_quarters = Interval::PI * point(3.0) / point(4.0);
    // [π/4, 3π/4] ⊆ arc, rigorously (outward enclosures of the endpoints).
    assert!(
        arc.inf() <= quarter.inf() && arc.sup() >= three_quarters.sup(),
        "{arc:?}"
    );
    let deg = to_degrees(arc);
    println!(
        "gtrack: theta in [{:.6} deg, {:.6} deg]",
        deg.inf(),
        deg.sup()
    );
    assert!(deg.inf() <= 45.0 && deg.sup() >= 135.0);
    // Tight: the true range is exactly [45°, 135°].
    assert!(deg.inf() > 44.999_999 && deg.sup() < 135.000_001);
    for angle in [45.0f64, 90.0, 135.0] {
        assert!(heading.contains_angle(angle.to_radians()));
    }

    let v = hypot_box(x, y);
    println!("gtrack: v in [{}, {}]", v.inf(), v.sup());
    assert!(contains_rational(v, &q(1, 1)), "{v:?}");
    assert_eq!(v.inf(), 1.0);
    assert!(v.sup() >= 5f64.sqrt());
}

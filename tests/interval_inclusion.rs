//! Inclusion property tests of the interval layer (`gtrack::interval`).
//!
//! For every operation: pick random boxes, pick exact rational (or binary64) points inside them,
//! compute the exact result (rug `Rational`, or MPFR `Float` at 200 bits with directed
//! rounding), and check that the interval result contains it. Widths are checked where the
//! layer promises tightness.

use gtrack::exact::{RMat, Rational};
use gtrack::interval::{
    atan2_box, contains_rational, contains_rational_interval, expm_enclosure, from_rational,
    hypot_box, phi_k, point, sampled_data_matrices, Ends, ExpmError, ExpmMethod, Heading, IMat,
    Interval, SMat, SparseMat,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use rug::float::{Constant, Round};
use rug::ops::Pow;
use rug::{Float, Integer};
use std::cmp::Ordering;

const CASES: u32 = 256;
const PREC: u32 = 200;

// ---------------------------------------------------------------------------------------------
// Strategies and exact helpers
// ---------------------------------------------------------------------------------------------

fn q(n: i64, d: i64) -> Rational {
    Rational::from((n, d))
}

fn exact(x: f64) -> Rational {
    Rational::from_f64(x).expect("finite")
}

/// A random interval: a hull of two floats, a point, or the 1-ulp enclosure of a non-dyadic
/// rational.
fn interval(range: f64) -> impl Strategy<Value = Interval> {
    prop_oneof![
        3 => (-range..range, -range..range).prop_map(|(a, b)| {
            Interval::try_from((a.min(b), a.max(b))).unwrap()
        }),
        1 => (-range..range).prop_map(point),
        1 => (-1000i64..=1000, 1i64..=97).prop_map(move |(p, d)| {
            from_rational(&(Rational::from((p, d)) * exact(range / 1000.0)))
        }),
    ]
}

/// A parameter t ∈ [0, 1] (exact), with the endpoints over-represented.
fn unit() -> impl Strategy<Value = Rational> {
    prop_oneof![
        1 => Just(q(0, 1)),
        1 => Just(q(1, 1)),
        4 => (0i64..=1000, 1i64..=1000).prop_map(|(p, d)| Rational::from((p.min(d), d))),
    ]
}

/// The exact point inf + t·(sup − inf) of a bounded interval.
fn lerp(x: Interval, t: &Rational) -> Rational {
    let (lo, hi) = (exact(x.inf()), exact(x.sup()));
    let w = Rational::from(&hi - &lo);
    lo + w * t
}

/// An interval matrix together with one exact point inside it.
#[derive(Clone, Debug)]
struct BoxMat {
    imat: IMat,
    point: RMat,
}

fn box_mat(rows: usize, cols: usize, range: f64) -> impl Strategy<Value = BoxMat> {
    proptest::collection::vec((interval(range), unit()), rows * cols).prop_map(move |v| {
        let data: Vec<Interval> = v.iter().map(|(x, _)| *x).collect();
        let pts: Vec<Rational> = v.iter().map(|(x, t)| lerp(*x, t)).collect();
        BoxMat {
            imat: IMat::from_vec(rows, cols, data),
            point: RMat::from_rows(pts.chunks(cols).map(<[Rational]>::to_vec).collect()).unwrap(),
        }
    })
}

fn box_vec(n: usize, range: f64) -> impl Strategy<Value = BoxVec> {
    box_mat(n, 1, range).prop_map(|b| (b.imat.as_slice().to_vec(), b.point.as_slice().to_vec()))
}

fn assert_contains_mat(enc: &IMat, truth: &RMat, what: &str) -> Result<(), TestCaseError> {
    prop_assert_eq!((enc.rows(), enc.cols()), truth.shape());
    for i in 0..truth.rows() {
        for j in 0..truth.cols() {
            prop_assert!(
                contains_rational(enc[(i, j)], &truth[(i, j)]),
                "{} ({}, {}): {:?} does not contain {}",
                what,
                i,
                j,
                enc[(i, j)],
                truth[(i, j)].to_f64()
            );
        }
    }
    Ok(())
}

fn assert_contains_vec(
    enc: &[Interval],
    truth: &[Rational],
    what: &str,
) -> Result<(), TestCaseError> {
    prop_assert_eq!(enc.len(), truth.len());
    for (i, (e, t)) in enc.iter().zip(truth).enumerate() {
        prop_assert!(
            contains_rational(*e, t),
            "{} [{}]: {:?} vs {}",
            what,
            i,
            e,
            t.to_f64()
        );
    }
    Ok(())
}

/// The next binary64 number above the finite `x` (`f64::next_up` needs Rust 1.86; MSRV 1.85).
fn next_up(x: f64) -> f64 {
    if x == 0.0 {
        f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}

/// Distance from |x| to the next binary64 number.
fn ulp(x: f64) -> f64 {
    let a = x.abs();
    next_up(a) - a
}

// ---------------------------------------------------------------------------------------------
// Conversions
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// from_rational encloses q and is the tightest binary64 interval: a point iff q is a
    /// binary64 number, otherwise exactly one ulp wide (or [MAX, +∞] beyond the range).
    #[test]
    fn from_rational_is_tight_and_encloses(
        p in any::<i64>(),
        d in 1..=i64::MAX,
        e in -340i32..=340,
    ) {
        let ten = Integer::from(10);
        let scale = Rational::from(ten.pow(e.unsigned_abs()));
        let x = Rational::from((p, d));
        let x = if e >= 0 { x * scale } else { x / scale };
        let i = from_rational(&x);
        prop_assert!(contains_rational(i, &x), "{:?} vs {}", i, x.to_f64());
        let (lo, hi) = (i.inf(), i.sup());
        if hi == f64::INFINITY {
            prop_assert_eq!(lo, f64::MAX);
        } else if lo == f64::NEG_INFINITY {
            prop_assert_eq!(hi, -f64::MAX);
        } else if lo == hi {
            prop_assert_eq!(exact(lo), x.clone());
        } else {
            prop_assert_eq!(next_up(lo), hi, "wider than one ulp: {:?}", i);
            prop_assert!(exact(lo) < x && x < exact(hi));
        }
        // IMat::from_exact is the same conversion entrywise.
        let m = RMat::from_rows(vec![vec![x.clone(), -x.clone()]]).unwrap();
        let im = IMat::from_exact(&m);
        prop_assert_eq!(im[(0, 0)], i);
        prop_assert!(contains_rational(im[(0, 1)], &Rational::from(-&x)));
    }

    /// contains_rational is exact: it accepts the endpoints and rejects anything outside, and
    /// an empty interval contains nothing.
    #[test]
    fn contains_rational_is_exact(x in interval(100.0), t in unit(), eps in 1i64..=1000) {
        let inside = lerp(x, &t);
        prop_assert!(contains_rational(x, &inside));
        let tiny = Rational::from((1, Integer::from(eps) << 1100u32));
        prop_assert!(!contains_rational(x, &(exact(x.sup()) + &tiny)));
        prop_assert!(!contains_rational(x, &(exact(x.inf()) - &tiny)));
        prop_assert!(contains_rational_interval(x, &exact(x.inf()), &exact(x.sup())));
        prop_assert!(!contains_rational_interval(x, &exact(x.inf()), &(exact(x.sup()) + &tiny)));
        prop_assert!(!contains_rational(Interval::EMPTY, &inside));
        prop_assert!(!contains_rational(x.intersection(Interval::EMPTY), &inside));
        prop_assert!(contains_rational(Interval::ENTIRE, &inside));
    }
}

// ---------------------------------------------------------------------------------------------
// Matrix products, sums, scaling, sign splits
// ---------------------------------------------------------------------------------------------

/// A box vector with one exact point inside.
type BoxVec = (Vec<Interval>, Vec<Rational>);

fn mv_case() -> impl Strategy<Value = (BoxMat, BoxVec, BoxVec)> {
    (1..=4usize, 1..=4usize)
        .prop_flat_map(|(r, c)| (box_mat(r, c, 8.0), box_vec(c, 8.0), box_vec(r, 8.0)))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// mul_vec, mul_vec_into and mul_vec_add_into enclose A x (and o + A x) for A ∈ [A],
    /// x ∈ [x], o ∈ [o]; mul_vec_into overwrites whatever `out` held.
    #[test]
    fn mul_vec_encloses((a, (x, xs), (o, os)) in mv_case()) {
        let xr = RMat::column(xs);
        let truth = a.point.mul(&xr).unwrap();
        assert_contains_vec(&a.imat.mul_vec(&x), truth.as_slice(), "mul_vec")?;
        let mut out = vec![Interval::EMPTY; a.imat.rows()];
        a.imat.mul_vec_into(&x, &mut out);
        assert_contains_vec(&out, truth.as_slice(), "mul_vec_into")?;
        let mut out = vec![Interval::ENTIRE; a.imat.rows()];
        a.imat.mul_vec_into(&x, &mut out);
        prop_assert_eq!(out.clone(), a.imat.mul_vec(&x));
        let mut acc = o.clone();
        a.imat.mul_vec_add_into(&x, &mut acc);
        let shifted = truth.add(&RMat::column(os)).unwrap();
        assert_contains_vec(&acc, shifted.as_slice(), "mul_vec_add_into")?;
    }

    /// mul encloses A B for A ∈ [A], B ∈ [B].
    #[test]
    fn mul_encloses((a, b) in (1..=4usize, 1..=4usize, 1..=4usize)
        .prop_flat_map(|(r, k, c)| (box_mat(r, k, 8.0), box_mat(k, c, 8.0)))) {
        let truth = a.point.mul(&b.point).unwrap();
        assert_contains_mat(&a.imat.mul(&b.imat), &truth, "mul")?;
    }

    /// add encloses A + B; scale encloses c A for c ∈ [c].
    #[test]
    fn add_and_scale_enclose((a, b) in (1..=4usize, 1..=4usize)
            .prop_flat_map(|(r, c)| (box_mat(r, c, 8.0), box_mat(r, c, 8.0))),
        c in interval(8.0), tc in unit()) {
        assert_contains_mat(&a.imat.add(&b.imat), &a.point.add(&b.point).unwrap(), "add")?;
        let cs = lerp(c, &tc);
        assert_contains_mat(&a.imat.scale(c), &a.point.scale(&cs), "scale")?;
    }

    /// sign_split: A⁺ ∈ [A]⁺ and A⁻ ∈ [A]⁻ for A ∈ [A], both parts ≥ 0; and the sign-split
    /// bounds inf = [A]⁺x̲ − [A]⁻x̄ ≤ A x ≤ [A]⁺x̄ − [A]⁻x̲ = sup hold for x ∈ [x] (proofs/sign-split.md).
    #[test]
    fn sign_split_encloses((a, (x, xs)) in (1..=4usize, 1..=4usize)
        .prop_flat_map(|(r, c)| (box_mat(r, c, 8.0), box_vec(c, 8.0)))) {
        let (pos, neg) = a.imat.sign_split();
        assert_contains_mat(&pos, &a.point.pos_part(), "sign_split +")?;
        assert_contains_mat(&neg, &a.point.neg_part(), "sign_split -")?;
        prop_assert!(pos.inf().iter().chain(neg.inf().iter()).all(|v| *v >= 0.0));
        let x_lo: Vec<Interval> = x.iter().map(|v| point(v.inf())).collect();
        let x_hi: Vec<Interval> = x.iter().map(|v| point(v.sup())).collect();
        let (p_hi, n_lo) = (pos.mul_vec(&x_hi), neg.mul_vec(&x_lo));
        let (p_lo, n_hi) = (pos.mul_vec(&x_lo), neg.mul_vec(&x_hi));
        let truth = a.point.mul(&RMat::column(xs)).unwrap();
        for i in 0..truth.rows() {
            let upper = (p_hi[i] - n_lo[i]).sup();
            let lower = (p_lo[i] - n_hi[i]).inf();
            prop_assert!(exact(lower) <= truth[(i, 0)] && truth[(i, 0)] <= exact(upper));
        }
    }

    /// For a point matrix M the interval product is the sign-split bound: its ends enclose
    /// M⁺x̲ − M⁻x̄ and M⁺x̄ − M⁻x̲ (computed exactly) and exceed them by only a few ulps.
    #[test]
    fn point_product_equals_sign_split_bound(
        (m, (x, _)) in (1..=4usize, 1..=4usize).prop_flat_map(|(r, c)| (
            proptest::collection::vec(-8.0f64..8.0, r * c).prop_map(move |v| (r, c, v)),
            box_vec(c, 8.0))),
    ) {
        let (r, c, v) = m;
        let rows: Vec<Vec<f64>> = v.chunks(c).map(<[f64]>::to_vec).collect();
        let mi = IMat::from_f64_rows(&rows);
        let me = RMat::from_f64_rows(&rows).unwrap();
        let y = mi.mul_vec(&x);
        let x_lo = RMat::column(x.iter().map(|v| exact(v.inf())).collect());
        let x_hi = RMat::column(x.iter().map(|v| exact(v.sup())).collect());
        let (mp, mn) = (me.pos_part(), me.neg_part());
        let sup = mp.mul(&x_hi).unwrap().sub(&mn.mul(&x_lo).unwrap()).unwrap();
        let inf = mp.mul(&x_lo).unwrap().sub(&mn.mul(&x_hi).unwrap()).unwrap();
        let absm = me.abs();
        let xmag = RMat::column(x.iter().map(|v| exact(v.mag())).collect());
        let scale = absm.mul(&xmag).unwrap();
        for i in 0..r {
            prop_assert!(contains_rational(y[i], &sup[(i, 0)]) && contains_rational(y[i], &inf[(i, 0)]));
            // Each of the c products and c additions rounds outward by at most one ulp of
            // the running magnitude.
            let slack = exact(2.0 * c as f64 * ulp(scale[(i, 0)].to_f64()).max(f64::MIN_POSITIVE));
            prop_assert!(exact(y[i].sup()) - &sup[(i, 0)] <= slack, "{:?} vs {}", y[i], sup[(i, 0)].to_f64());
            prop_assert!(&inf[(i, 0)] - exact(y[i].inf()) <= slack);
        }
    }

    /// norm_inf_upper bounds ‖A‖∞ for every A ∈ [A].
    #[test]
    fn norm_inf_upper_bounds(a in (1..=4usize, 1..=4usize).prop_flat_map(|(r, c)| box_mat(r, c, 8.0))) {
        let nrm = a.imat.norm_inf_upper();
        let abs = a.point.abs();
        for i in 0..abs.rows() {
            let s: Rational = abs.row(i).iter().sum();
            prop_assert!(s <= exact(nrm));
        }
    }
}

fn check_smat<const R: usize, const C: usize>(
    a: &BoxMat,
    x: &[Interval],
    xs: &[Rational],
) -> Result<(), TestCaseError> {
    let s = SMat::<R, C>::from_imat(&a.imat).expect("shape");
    let xv: [Interval; C] = x.try_into().expect("len");
    let y = s.mul_vec(&xv);
    let truth = a.point.mul(&RMat::column(xs.to_vec())).unwrap();
    assert_contains_vec(&y, truth.as_slice(), "SMat::mul_vec")?;
    prop_assert_eq!(y.to_vec(), a.imat.mul_vec(x));
    prop_assert!(SMat::<C, R>::from_imat(&a.imat).is_none() || R == C);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// SMat::mul_vec encloses A x and agrees with IMat::mul_vec, for several fixed shapes.
    #[test]
    fn smat_mul_vec_encloses(
        (a22, (x2, x2s)) in (box_mat(2, 2, 8.0), box_vec(2, 8.0)),
        (a32, (x32, x32s)) in (box_mat(3, 2, 8.0), box_vec(2, 8.0)),
        (a44, (x4, x4s)) in (box_mat(4, 4, 8.0), box_vec(4, 8.0)),
        (a11, (x1, x1s)) in (box_mat(1, 1, 8.0), box_vec(1, 8.0)),
    ) {
        check_smat::<2, 2>(&a22, &x2, &x2s)?;
        check_smat::<3, 2>(&a32, &x32, &x32s)?;
        check_smat::<4, 4>(&a44, &x4, &x4s)?;
        check_smat::<1, 1>(&a11, &x1, &x1s)?;
    }
}

// ---------------------------------------------------------------------------------------------
// Heading and speed over a box (erratum E3)
// ---------------------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug)]
enum BoxKind {
    General,
    StraddlesNegativeX,
    ContainsOrigin,
    TouchesAxis,
}

fn ordered(a: f64, b: f64) -> Interval {
    Interval::try_from((a.min(b), a.max(b))).unwrap()
}

fn velocity_box() -> impl Strategy<Value = (BoxKind, Interval, Interval)> {
    prop_oneof![
        (
            -10.0f64..10.0,
            -10.0f64..10.0,
            -10.0f64..10.0,
            -10.0f64..10.0
        )
            .prop_map(|(a, b, c, d)| (BoxKind::General, ordered(a, b), ordered(c, d))),
        // x < 0 throughout, y ∋ 0 (possibly as an endpoint): across the branch cut.
        (
            -10.0f64..-1e-3,
            0.0f64..5.0,
            0.0f64..5.0,
            0.0f64..5.0,
            0u8..4
        )
            .prop_map(|(x0, w, c, d, touch)| {
                let y = match touch {
                    0 => ordered(0.0, d),
                    1 => ordered(-c, 0.0),
                    _ => ordered(-c, d),
                };
                (BoxKind::StraddlesNegativeX, ordered(x0, x0 - w), y)
            }),
        (0.0f64..5.0, 0.0f64..5.0, 0.0f64..5.0, 0.0f64..5.0).prop_map(|(a, b, c, d)| (
            BoxKind::ContainsOrigin,
            ordered(-a, b),
            ordered(-c, d)
        )),
        // One side on an axis, away from the origin.
        (
            0.0f64..5.0,
            1e-3f64..5.0,
            0.0f64..5.0,
            any::<bool>(),
            any::<bool>()
        )
            .prop_map(|(a, b, w, swap, neg)| {
                let s = if neg { -1.0 } else { 1.0 };
                let off = ordered(s * b, s * (b + w));
                let on = ordered(-a, 0.0);
                if swap {
                    (BoxKind::TouchesAxis, on, off)
                } else {
                    (BoxKind::TouchesAxis, off, on)
                }
            }),
    ]
}

/// A binary64 point of `x`: an endpoint, 0 (when inside), or an interior point.
fn pick(x: Interval, sel: u8, t: f64) -> f64 {
    match sel {
        0 => x.inf(),
        1 => x.sup(),
        2 if x.contains(0.0) => 0.0,
        _ => (x.inf() + t * (x.sup() - x.inf())).clamp(x.inf(), x.sup()),
    }
}

fn pi(round: Round) -> Float {
    Float::with_val_round(PREC, Constant::Pi, round).0
}

/// Rigorous check that the real atan2(y, x) + 2πk lies in `arc` for some k ∈ −2..=2.
fn arc_contains_atan2(arc: Interval, y: f64, x: f64) -> bool {
    let (yf, xf) = (Float::with_val(PREC, y), Float::with_val(PREC, x));
    let mut lo = yf.clone();
    lo.atan2_round(&xf, Round::Down);
    let mut hi = yf;
    hi.atan2_round(&xf, Round::Up);
    (-2i32..=2).any(|k| {
        let (pk_lo, pk_hi) = if k >= 0 {
            (pi(Round::Down), pi(Round::Up))
        } else {
            (pi(Round::Up), pi(Round::Down))
        };
        let two_k = 2 * k;
        let mut l = pk_lo;
        l.mul_assign_round(two_k, Round::Down);
        l.add_assign_round(&lo, Round::Down);
        let mut h = pk_hi;
        h.mul_assign_round(two_k, Round::Up);
        h.add_assign_round(&hi, Round::Up);
        l.partial_cmp(&arc.inf()) != Some(Ordering::Less)
            && h.partial_cmp(&arc.sup()) != Some(Ordering::Greater)
    })
}

use rug::ops::{AddAssignRound, MulAssignRound};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES * 4))]

    /// hypot_box contains √(x² + y²) (MPFR, directed rounding) at points of the box, its lower
    /// end is 0 exactly when the box contains the origin, and it is tight.
    #[test]
    fn hypot_box_encloses((kind, x, y) in velocity_box(),
                          sx in 0u8..6, sy in 0u8..6, tx in 0.0f64..1.0, ty in 0.0f64..1.0) {
        let v = hypot_box(x, y);
        let (px, py) = (pick(x, sx, tx), pick(y, sy, ty));
        let mut lo = Float::with_val(PREC, px);
        lo.hypot_round(&Float::with_val(PREC, py), Round::Down);
        let mut hi = Float::with_val(PREC, px);
        hi.hypot_round(&Float::with_val(PREC, py), Round::Up);
        prop_assert!(lo >= v.inf() && hi <= v.sup(), "{:?} {:?} at ({}, {}): {:?}", kind, (x, y), px, py, v);
        let origin = x.contains(0.0) && y.contains(0.0);
        prop_assert_eq!(v.inf() == 0.0, origin);
        // Tightness: the ends are the hypot of the migs and of the mags, to a few ulps.
        let (tmin, tmax) = (x.mig().hypot(y.mig()), x.mag().hypot(y.mag()));
        prop_assert!(v.inf() >= tmin - 4.0 * ulp(tmin) && v.sup() <= tmax + 4.0 * ulp(tmax));
    }

    /// atan2_box contains atan2(y, x) modulo 2π (MPFR, directed rounding) at every point of the
    /// box but the origin, is the full circle exactly when the box contains the origin, and is
    /// otherwise a short arc: no longer than the hull of the corner angles (plus rounding), so in
    /// particular shorter than π.
    #[test]
    fn atan2_box_encloses((kind, x, y) in velocity_box(),
                          sx in 0u8..6, sy in 0u8..6, tx in 0.0f64..1.0, ty in 0.0f64..1.0) {
        let h = atan2_box(x, y);
        let origin = x.contains(0.0) && y.contains(0.0);
        prop_assert_eq!(h == Heading::FullCircle, origin, "{:?} {:?} {:?}", kind, (x, y), h);
        let (px, py) = (pick(x, sx, tx), pick(y, sy, ty));
        if px == 0.0 && py == 0.0 {
            return Ok(());
        }
        prop_assert!(h.contains_angle(py.atan2(px)), "{:?} {:?} at ({}, {}): {:?}", kind, (x, y), px, py, h);
        if let Heading::Arc(arc) = h {
            prop_assert!(arc_contains_atan2(arc, py, px), "{:?} {:?} at ({}, {}): {:?}", kind, (x, y), px, py, arc);
            // Corner angles, unwrapped next to the arc's midpoint.
            let tau = 2.0 * std::f64::consts::PI;
            let corners = [(x.inf(), y.inf()), (x.inf(), y.sup()), (x.sup(), y.inf()), (x.sup(), y.sup())];
            let un: Vec<f64> = corners.iter().map(|&(cx, cy)| {
                let a = cy.atan2(cx);
                a + ((arc.mid() - a) / tau).round() * tau
            }).collect();
            let hull = un.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                - un.iter().cloned().fold(f64::INFINITY, f64::min);
            prop_assert!(arc.wid() <= hull + 1e-12, "{:?} {:?}: arc {:?} wider than corners {}", kind, (x, y), arc, hull);
            prop_assert!(arc.wid() < std::f64::consts::PI, "{:?} {:?}: {:?}", kind, (x, y), arc);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// φₖ
// ---------------------------------------------------------------------------------------------

fn factorial(k: u32) -> Integer {
    Integer::from(Integer::factorial(k))
}

/// (S, T): S = Σ_{j≤J} cʲ/(j+k)! and T ≥ |φₖ(c) − S|, with T ≤ 2⁻¹⁶⁰.
fn phi_reference(c: &Rational, k: u32) -> (Rational, Rational) {
    let abs = Rational::from(c.abs_ref());
    let mut sum = Rational::new();
    let mut pow = Rational::from(1);
    let tol = Rational::from((1, Integer::from(1) << 160u32));
    let mut j: u32 = 0;
    loop {
        sum += Rational::from(&pow / factorial(j + k));
        // tail after J = j: |c|^{j+1}/(j+1+k)! · 1/(1 − |c|/(j+2+k)), valid when |c| < j+2+k.
        let rho = Rational::from(&abs / (j + 2 + k));
        if rho < Rational::from((1, 2)) {
            let t = Rational::from((&abs).pow(j + 1))
                / factorial(j + 1 + k)
                / (Rational::from(1) - rho);
            if t <= tol {
                return (sum, t);
            }
        }
        pow *= c;
        j += 1;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// phi_k([x]) contains φₖ(c) for c ∈ [x] (exact rational Taylor sum ± rigorous tail), for
    /// k = 1, 2, across the series and closed-form branches; it is tight for a point x.
    #[test]
    fn phi_k_encloses(x in prop_oneof![
            3 => (-25.0f64..8.0, -25.0f64..8.0).prop_map(|(a, b)| ordered(a, b)),
            1 => (-25.0f64..8.0).prop_map(point),
            1 => (-1.5f64..2.5, 0.0f64..0.1).prop_map(|(a, w)| ordered(a, a + w)),
        ], t in unit(), k in 1u32..=2) {
        let c = lerp(x, &t);
        let enc = phi_k(x, k);
        let (s, tail) = phi_reference(&c, k);
        let (lo, hi) = (Rational::from(&s - &tail), Rational::from(&s + &tail));
        prop_assert!(contains_rational_interval(enc, &lo, &hi), "phi_{}({:?}) = {:?} vs {}", k, x, enc, s.to_f64());
        // Monotone hull: the ends are within a few ulps of φₖ at the ends of [x].
        let (s_lo, _) = phi_reference(&exact(x.inf()), k);
        let (s_hi, _) = phi_reference(&exact(x.sup()), k);
        prop_assert!(enc.inf() >= s_lo.to_f64() - 8.0 * ulp(s_lo.to_f64()));
        prop_assert!(enc.sup() <= s_hi.to_f64() + 8.0 * ulp(s_hi.to_f64()));
    }
}

// ---------------------------------------------------------------------------------------------
// Matrix exponential and sampled-data matrices
// ---------------------------------------------------------------------------------------------

/// ∞-norm, exactly.
fn norm_inf(a: &RMat) -> Rational {
    (0..a.rows())
        .map(|i| {
            a.row(i)
                .iter()
                .map(|x| Rational::from(x.abs_ref()))
                .sum::<Rational>()
        })
        .max()
        .unwrap_or_default()
}

/// reach[i][j]: there is a walk of length ≥ 1 from i to j in the graph of the nonzero entries.
/// Where there is none, (Aᵏ)_ij = 0 for all k ≥ 1, so the Taylor tail of that entry is 0.
fn reachable(a: &RMat) -> Vec<Vec<bool>> {
    let n = a.rows();
    let mut r: Vec<Vec<bool>> = (0..n)
        .map(|i| (0..n).map(|j| a[(i, j)] != 0).collect())
        .collect();
    for k in 0..n {
        for i in 0..n {
            for j in 0..n {
                if r[i][k] && r[k][j] {
                    r[i][j] = true;
                }
            }
        }
    }
    r
}

/// Exact Taylor references with rigorous entrywise tails, for B = A (a point matrix):
/// Σ Bᵏ/(k+m)! for m = 0, 1, 2, each ± tail (0 on entries no walk reaches). Returned as
/// (sums, tails) with tails[m] a bound valid for every reachable entry.
fn taylor_refs(b: &RMat) -> ([RMat; 3], [Rational; 3], Vec<Vec<bool>>) {
    let n = b.rows();
    let nu = norm_inf(b);
    let tol = Rational::from((1, Integer::from(1) << 160u32));
    let mut sums = [RMat::zeros(n, n), RMat::zeros(n, n), RMat::zeros(n, n)];
    let mut pow = RMat::identity(n);
    let mut k: u32 = 0;
    loop {
        for (m, s) in sums.iter_mut().enumerate() {
            *s = s
                .add(&pow.scale(&Rational::from((1, factorial(k + m as u32)))))
                .unwrap();
        }
        // Tail after K = k: ‖Σ_{j>K} Bʲ/(j+m)!‖ ≤ ν^{K+1}/(K+1+m)! · 1/(1 − ν/(K+2+m)).
        let mut tails: Vec<Rational> = Vec::new();
        let mut ok = true;
        for m in 0..3u32 {
            let rho = Rational::from(&nu / (k + 2 + m));
            if rho >= Rational::from((1, 2)) {
                ok = false;
                break;
            }
            tails.push(
                Rational::from((&nu).pow(k + 1)) / factorial(k + 1 + m) / (Rational::from(1) - rho),
            );
        }
        if ok && tails.iter().all(|t| *t <= tol) {
            let t: [Rational; 3] = tails.try_into().unwrap();
            return (sums, t, reachable(b));
        }
        pow = pow.mul(b).unwrap();
        k += 1;
    }
}

/// Checks enc ⊇ [S − tail, S + tail] entrywise (tail 0 on unreachable off-diagonal entries…
/// and on unreachable diagonal entries beyond the constant term).
fn assert_encloses_ref(
    enc: &IMat,
    s: &RMat,
    scale: &Rational,
    tail: &Rational,
    reach: &[Vec<bool>],
    what: &str,
) -> Result<(), TestCaseError> {
    for i in 0..s.rows() {
        for j in 0..s.cols() {
            let t = if reach[i][j] {
                Rational::from(scale * tail)
            } else {
                Rational::new()
            };
            let v = Rational::from(scale * &s[(i, j)]);
            let (lo, hi) = (Rational::from(&v - &t), Rational::from(&v + &t));
            prop_assert!(
                contains_rational_interval(enc[(i, j)], &lo, &hi),
                "{} ({}, {}): {:?} vs {} ± {}",
                what,
                i,
                j,
                enc[(i, j)],
                v.to_f64(),
                t.to_f64()
            );
        }
    }
    Ok(())
}

/// Largest entry width of `enc` in ulps of the largest |entry| of the reference.
fn width_ulps(enc: &IMat, reference: &RMat, scale: &Rational) -> f64 {
    let mag = reference
        .as_slice()
        .iter()
        .map(|x| Rational::from(x * scale).abs().to_f64())
        .fold(0.0, f64::max);
    enc.max_width() / ulp(mag)
}

fn metzler(n: usize, diagonal_only: bool) -> impl Strategy<Value = RMat> {
    (
        proptest::collection::vec((-80i64..=8, 1i64..=4), n),
        proptest::collection::vec(
            prop_oneof![1 => Just((0i64, 1i64)), 3 => (0i64..=20, 1i64..=4)],
            n * n,
        ),
    )
        .prop_map(move |(d, off)| {
            let mut e = RMat::zeros(n, n);
            for i in 0..n {
                for j in 0..n {
                    e[(i, j)] = if i == j {
                        Rational::from(d[i])
                    } else if diagonal_only {
                        Rational::new()
                    } else {
                        Rational::from(off[i * n + j])
                    };
                }
            }
            e
        })
}

fn step() -> impl Strategy<Value = Rational> {
    prop_oneof![
        (1i64..=10_000)
            .prop_map(|d| Rational::from((1, d)))
            .prop_filter("h <= 0.05", |h| *h <= q(1, 20)),
        (1i64..=500).prop_map(|p| Rational::from((p, 10_000))),
        (1i64..=50, 1i64..=997).prop_map(|(p, d)| Rational::from((p, 1000 * d))),
    ]
}

/// Largest widths seen, in ulps of each block's largest |entry|: [Φ, Γ₀, Γ₁].
#[derive(Default, Debug)]
struct Widths {
    /// Steps with ‖M h‖∞ ≤ 0.45 for Van Loan's M (no scaling and squaring needed).
    small_step: [f64; 3],
    /// All steps.
    all: [f64; 3],
    small_cases: u32,
    cases: u32,
}

/// Width bound asserted for small steps (‖M h‖∞ ≤ 0.45): 16 ulps of the block magnitude.
const WIDTH_ULPS_SMALL: f64 = 16.0;
/// Width bound asserted for every step in the tested range (h ≤ 0.05, |Eᵢⱼ| ≤ 80): each of the
/// at most 4 squarings may double the relative width.
const WIDTH_ULPS_ALL: f64 = 256.0;

fn run_sampled_data(diagonal_only: bool) -> Widths {
    let mut runner = TestRunner::new(Config::with_cases(CASES));
    let widths = std::cell::RefCell::new(Widths::default());
    let strategy = (1..=4usize).prop_flat_map(move |n| (metzler(n, diagonal_only), step()));
    runner
        .run(&strategy, |(e, h)| {
            let m = sampled_data_matrices(&e, &h)
                .map_err(|err| TestCaseError::fail(err.to_string()))?;
            let diagonal = (0..e.rows()).all(|i| (0..e.rows()).all(|j| i == j || e[(i, j)] == 0));
            let expected = if diagonal {
                ExpmMethod::DiagonalClosedForm
            } else {
                ExpmMethod::TaylorVanLoan
            };
            prop_assert_eq!(m.method, expected);
            let eh = e.scale(&h);
            let (sums, tails, reach) = taylor_refs(&eh);
            let one = Rational::from(1);
            let h2 = Rational::from(h.square_ref());
            assert_encloses_ref(&m.phi, &sums[0], &one, &tails[0], &reach, "phi")?;
            assert_encloses_ref(&m.gamma0, &sums[1], &h, &tails[1], &reach, "gamma0")?;
            assert_encloses_ref(&m.gamma1, &sums[2], &h2, &tails[2], &reach, "gamma1")?;
            let w = [
                width_ulps(&m.phi, &sums[0], &one),
                width_ulps(&m.gamma0, &sums[1], &h),
                width_ulps(&m.gamma1, &sums[2], &h2),
            ];
            // ‖M h‖∞ for Van Loan's M = [[E, I, 0], [0, 0, I], [0, 0, 0]]: ‖E h‖∞ + h.
            let small = norm_inf(&eh) + &h <= q(45, 100);
            let mut acc = widths.borrow_mut();
            for (a, v) in acc.all.iter_mut().zip(w) {
                *a = a.max(v);
            }
            acc.cases += 1;
            if small {
                for (a, v) in acc.small_step.iter_mut().zip(w) {
                    *a = a.max(v);
                }
                acc.small_cases += 1;
                prop_assert!(
                    w.iter().all(|x| *x <= WIDTH_ULPS_SMALL),
                    "widths {:?} ulps for E = {:?}, h = {}",
                    w,
                    e,
                    h
                );
            }
            prop_assert!(
                w.iter().all(|x| *x <= WIDTH_ULPS_ALL),
                "widths {:?} ulps for E = {:?}, h = {}",
                w,
                e,
                h
            );
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{e}"));
    widths.into_inner()
}

/// Φ, Γ₀, Γ₁ for random diagonal E (closed form) contain the exact Taylor sums ± tail, and
/// are at most 16 ulps (of the block's largest entry) wide for small steps.
#[test]
fn sampled_data_diagonal_closed_form_encloses() {
    let w = run_sampled_data(true);
    println!("diagonal closed form, max width in ulps of the block magnitude [phi, gamma0, gamma1]: {w:?}");
    assert!(w.small_cases > 0);
}

/// Φ, Γ₀, Γ₁ for random Metzler E (Van Loan/Taylor route) contain the exact Taylor sums ± tail,
/// and are at most 16 ulps (of the block's largest entry) wide for small steps.
#[test]
fn sampled_data_van_loan_encloses() {
    let w = run_sampled_data(false);
    println!(
        "Van Loan / Taylor, max width in ulps of the block magnitude [phi, gamma0, gamma1]: {w:?}"
    );
    assert!(w.small_cases > 0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// expm_enclosure([A]) contains e^A for points A of a random interval box, including boxes
    /// whose norm forces scaling and squaring.
    #[test]
    fn expm_enclosure_encloses_box(a in (1..=3usize).prop_flat_map(|n| box_mat(n, n, 2.0))) {
        let enc = expm_enclosure(&a.imat).unwrap();
        let (sums, tails, reach) = taylor_refs(&a.point);
        assert_encloses_ref(&enc, &sums[0], &Rational::from(1), &tails[0], &reach, "expm")?;
    }

    /// The Van Loan block built here for any E — diagonal or not, n = 1 included — exponentiated
    /// by expm_enclosure, has Φ, Γ₀, Γ₁ in its first block row and [[I, hI], [0, I]] below.
    #[test]
    fn van_loan_block_identity((e, h) in (1..=3usize).prop_flat_map(|n| (metzler(n, false), step()))) {
        let n = e.rows();
        let mut m = RMat::zeros(3 * n, 3 * n);
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = Rational::from(&e[(i, j)] * &h);
            }
            m[(i, n + i)] = h.clone();
            m[(n + i, 2 * n + i)] = h.clone();
        }
        let big = expm_enclosure(&IMat::from_exact(&m)).unwrap();
        let block = |r0: usize, c0: usize| {
            let mut out = IMat::zeros(n, n);
            for i in 0..n {
                for j in 0..n {
                    out[(i, j)] = big[(r0 + i, c0 + j)];
                }
            }
            out
        };
        let (sums, tails, reach) = taylor_refs(&e.scale(&h));
        let h2 = Rational::from(h.square_ref());
        assert_encloses_ref(&block(0, 0), &sums[0], &Rational::from(1), &tails[0], &reach, "phi")?;
        assert_encloses_ref(&block(0, n), &sums[1], &h, &tails[1], &reach, "gamma0")?;
        assert_encloses_ref(&block(0, 2 * n), &sums[2], &h2, &tails[2], &reach, "gamma1")?;
        let all = vec![vec![true; n]; n];
        let zero = Rational::new();
        assert_encloses_ref(&block(n, n), &RMat::identity(n), &Rational::from(1), &zero, &all, "I")?;
        assert_encloses_ref(&block(n, 2 * n), &RMat::identity(n), &h, &zero, &all, "hI")?;
        assert_encloses_ref(&block(n, 0), &RMat::zeros(n, n), &Rational::from(1), &zero, &all, "0")?;
    }
}

#[test]
fn sampled_data_rejects_bad_input() {
    let e = RMat::parse(&[&["-1", "0"], &["0", "-2"]]).unwrap();
    assert!(matches!(
        sampled_data_matrices(&e, &q(0, 1)),
        Err(ExpmError::BadStep(_))
    ));
    assert!(matches!(
        sampled_data_matrices(&e, &q(-1, 100)),
        Err(ExpmError::BadStep(_))
    ));
    let r = RMat::parse(&[&["-1", "0"]]).unwrap();
    assert!(matches!(
        sampled_data_matrices(&r, &q(1, 100)),
        Err(ExpmError::NotSquare { .. })
    ));
    let unbounded = IMat::from_vec(1, 1, vec![Interval::ENTIRE]);
    assert!(expm_enclosure(&unbounded).is_err());
    assert!(expm_enclosure(&IMat::from_vec(1, 1, vec![Interval::EMPTY])).is_err());
}

// ---------------------------------------------------------------------------------------------
// The observer's fast kernel (src/interval/fast.rs, proofs/fast-kernel.md)
// ---------------------------------------------------------------------------------------------

/// Like [`interval`], with the structured entries the kernel special-cases (0, 1, −1).
fn structured_interval(range: f64) -> impl Strategy<Value = Interval> {
    prop_oneof![
        4 => interval(range),
        1 => Just(point(0.0)),
        1 => Just(point(1.0)),
        1 => Just(point(-1.0)),
    ]
}

fn structured_mat(rows: usize, cols: usize, range: f64) -> impl Strategy<Value = BoxMat> {
    proptest::collection::vec((structured_interval(range), unit()), rows * cols).prop_map(
        move |v| {
            let data: Vec<Interval> = v.iter().map(|(x, _)| *x).collect();
            let pts: Vec<Rational> = v.iter().map(|(x, t)| lerp(*x, t)).collect();
            BoxMat {
                imat: IMat::from_vec(rows, cols, data),
                point: RMat::from_rows(pts.chunks(cols).map(<[Rational]>::to_vec).collect())
                    .unwrap(),
            }
        },
    )
}

fn ends(x: &[Interval]) -> Vec<Ends> {
    x.iter().map(|v| Ends::of(*v)).collect()
}

fn assert_ends_contain(enc: &[Ends], truth: &[Rational], what: &str) -> Result<(), TestCaseError> {
    let iv: Vec<Interval> = enc.iter().map(|e| e.to_interval()).collect();
    assert_contains_vec(&iv, truth, what)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// SparseMat products enclose A x and o + A x for A ∈ [A], x ∈ [x], o ∈ [o], with zeros,
    /// ones and minus ones among the entries; each end is within a few ulps of inari's.
    #[test]
    fn sparse_mul_vec_encloses((a, (x, xs), (o, os)) in (1..=4usize, 1..=4usize)
        .prop_flat_map(|(r, c)| (structured_mat(r, c, 8.0), box_vec(c, 8.0), box_vec(r, 8.0)))) {
        let sm = SparseMat::compile(&a.imat).expect("bounded entries");
        let truth = a.point.mul(&RMat::column(xs)).unwrap();
        let mut out = vec![Ends::point(f64::NAN); a.imat.rows()];
        sm.mul_vec_into(&ends(&x), &mut out);
        assert_ends_contain(&out, truth.as_slice(), "SparseMat::mul_vec_into")?;
        // Not much wider than inari's tightest rounding: each of the ≤ 2 roundings per term
        // widens by at most two floats of its partial sum, bounded by Σ_j |a_ij|·|x_j|.
        let tight = a.imat.mul_vec(&x);
        for (i, (e, t)) in out.iter().zip(&tight).enumerate() {
            let mags: f64 = (0..x.len()).map(|j| a.imat[(i, j)].mag() * x[j].mag()).sum();
            let slack = 8.0 * (x.len() as f64 + 1.0) * f64::EPSILON * mags + 1e-300;
            prop_assert!(e.lo >= t.inf() - slack && e.hi <= t.sup() + slack,
                "{:?} much wider than inari's {:?}", e, t);
        }
        // Each x_j appears once per row, so the exact ends of the row over the whole box are
        // the sums of the exact corner minima and maxima (rationals): the result must reach them.
        for (i, e) in out.iter().enumerate() {
            let (mut lo, mut hi) = (Rational::new(), Rational::new());
            for (j, xj) in x.iter().enumerate() {
                let a = a.imat[(i, j)];
                let corners = [
                    exact(a.inf()) * exact(xj.inf()),
                    exact(a.inf()) * exact(xj.sup()),
                    exact(a.sup()) * exact(xj.inf()),
                    exact(a.sup()) * exact(xj.sup()),
                ];
                lo += corners.iter().min().unwrap();
                hi += corners.iter().max().unwrap();
            }
            prop_assert!(exact(e.lo) <= lo && exact(e.hi) >= hi,
                "row {}: {:?} misses the exact range [{}, {}]", i, e, lo.to_f64(), hi.to_f64());
        }
        let mut acc = ends(&o);
        sm.mul_vec_add_into(&ends(&x), &mut acc);
        let shifted = truth.add(&RMat::column(os)).unwrap();
        assert_ends_contain(&acc, shifted.as_slice(), "SparseMat::mul_vec_add_into")?;
    }

    /// FixedMat::mul_vec gives the ends of SparseMat::mul_vec_into bit for bit (the shapes of
    /// the hull step: 1×2, 2×3, 2×4), and refuses another shape.
    #[test]
    fn fixed_mul_vec_is_sparse_mul_vec((a24, x4) in (structured_mat(2, 4, 8.0), box_vec(4, 8.0)),
                                       (a23, x3) in (structured_mat(2, 3, 8.0), box_vec(3, 8.0)),
                                       (a12, x2) in (structured_mat(1, 2, 8.0), box_vec(2, 8.0))) {
        fn same<const R: usize, const C: usize>(a: &IMat, x: &[Interval]) -> bool {
            let sm = SparseMat::compile(a).expect("bounded entries");
            let x = ends(x);
            let mut out = vec![Ends::point(f64::NAN); R];
            sm.mul_vec_into(&x, &mut out);
            let xs: [Ends; C] = x.as_slice().try_into().expect("length C");
            let fixed = sm.fixed::<R, C>().expect("shape").mul_vec(&xs);
            let bits = |a: &Ends, b: &Ends| {
                a.lo.to_bits() == b.lo.to_bits() && a.hi.to_bits() == b.hi.to_bits()
            };
            let refused = R == C || sm.fixed::<C, R>().is_none();
            refused && out.iter().zip(&fixed).all(|(a, b)| bits(a, b))
        }
        prop_assert!(same::<2, 4>(&a24.imat, &x4.0));
        prop_assert!(same::<2, 3>(&a23.imat, &x3.0));
        prop_assert!(same::<1, 2>(&a12.imat, &x2.0));
    }

    /// Ends::add, sub and scale_from_zero enclose x + y, x − y and t·x, t ∈ [0, h].
    #[test]
    fn ends_ops_enclose(x in interval(1e6), y in interval(1e-6), tx in unit(), ty in unit(),
                        h in 0.0f64..2.0, th in unit()) {
        let (xs, ys) = (lerp(x, &tx), lerp(y, &ty));
        let (ex, ey) = (Ends::of(x), Ends::of(y));
        let sum = Rational::from(&xs + &ys);
        let diff = Rational::from(&xs - &ys);
        let t = exact(h) * th;
        let scaled = Rational::from(&t * &xs);
        let prod = Rational::from(&xs * &ys);
        let neg = Rational::from(-&xs);
        let abs = Rational::from(xs.abs_ref());
        assert_ends_contain(&[ex + ey, ex - ey, ex.scale_from_zero(h), ex * ey, -ex, ex.abs()],
            &[sum, diff, scaled, prod, neg, abs], "Ends ops")?;
        // Intersection: exact, empty exactly when the intervals are disjoint.
        let meet = x.intersection(y);
        match ex.intersect(ey) {
            Some(e) => prop_assert_eq!(e.to_interval(), meet),
            None => prop_assert!(meet.is_empty()),
        }
    }

    /// Ends::mul of two random-scale intervals (both factors of either sign).
    #[test]
    fn ends_mul_encloses(x in interval(1e3), y in interval(1e-3), tx in unit(), ty in unit()) {
        let p = Rational::from(&lerp(x, &tx) * &lerp(y, &ty));
        let prod = Ends::of(x) * Ends::of(y);
        assert_ends_contain(&[prod], &[p], "Ends::mul")?;
        // inari's product is the tightest float enclosure: ours must contain it.
        prop_assert!((x * y).subset(prod.to_interval()), "{:?} ⊉ inari {:?}", prod, x * y);
    }
}

/// Edge cases of the Ends operations: h = 0 with unbounded ends, signed zeros, overflowing
/// sums; and a span coefficient with a zero end times an unbounded interval.
#[test]
fn ends_edge_cases() {
    let unbounded = Ends {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };
    assert_eq!(unbounded.scale_from_zero(0.0), Ends::point(0.0));
    let z = Ends { lo: -0.0, hi: 0.0 };
    assert!((z * Ends { lo: -3.0, hi: 5.0 }).to_interval().contains(0.0));
    assert_eq!(z.abs().to_interval(), point(0.0));
    let big = Ends {
        lo: -f64::MAX,
        hi: f64::MAX,
    } + Ends::point(f64::MAX);
    assert_eq!(big.hi, f64::INFINITY);
    assert!(big.lo <= 0.0);
    let m = IMat::from_vec(1, 1, vec![Interval::try_from((0.0, 2.0)).unwrap()]);
    let sm = SparseMat::compile(&m).unwrap();
    let mut out = [Ends::point(0.0)];
    sm.mul_vec_into(
        &[Ends {
            lo: 1.0,
            hi: f64::INFINITY,
        }],
        &mut out,
    );
    // [0, 2]·[1, ∞] = [0, ∞]: the lower end is 0 stepped down by at most 2⁻¹⁰²².
    assert!(out[0].lo <= 0.0 && out[0].lo >= -f64::MIN_POSITIVE && out[0].hi == f64::INFINITY);
    sm.mul_vec_into(&[unbounded], &mut out);
    assert_eq!((out[0].lo, out[0].hi), (f64::NEG_INFINITY, f64::INFINITY));
}

/// Overflow leaves an unbounded but valid end; the subset test and conversion stay sound.
#[test]
fn sparse_kernel_overflow_is_unbounded_not_wrong() {
    let m = IMat::from_f64_rows(&[vec![1e300, -1e300]]);
    let sm = SparseMat::compile(&m).unwrap();
    let x = [Ends { lo: 1e10, hi: 2e10 }, Ends { lo: -1.0, hi: 1.0 }];
    let mut out = [Ends::point(0.0)];
    sm.mul_vec_into(&x, &mut out);
    assert_eq!(out[0].hi, f64::INFINITY);
    // The exact lower end (≈ 1e310) is above every float: the best lower end is large and finite.
    assert!(out[0].lo > 1e307);
    assert!(!out[0].is_finite());
    assert!(out[0].to_interval().sup().is_infinite());
    // An unbounded entry cannot be compiled.
    assert!(SparseMat::compile(&IMat::from_vec(1, 1, vec![Interval::ENTIRE])).is_none());
}

//! Fast rigorous enclosures of sin and cos over an interval, for the per-step Δ bounds.
//!
//! inari's `sin`/`cos` are correctly rounded through MPFR, which costs about a microsecond per
//! interval and allocates; the robot's hot loop needs both at every step. This module encloses
//! them with inari's (outward-rounded, allocation-free) basic operations only:
//!
//! 1. endpoint values: reduce a = r + k·π/2 with k = round(2a/π) and r enclosed by
//!    a − k·[π/2] (inari's tight enclosure of π/2, so r's enclosure contains the exact
//!    a − kπ/2); require |r| ≤ 0.8; evaluate the Taylor polynomials of sin and cos (degree 17
//!    and 16) in binary64 at the midpoint and widen by a proven bound on truncation, argument
//!    and rounding error (about 10⁻¹⁴, see `point_sin_cos`); the quadrant k mod 4 permutes and
//!    negates the pair exactly;
//! 2. interior extrema: a continuous function's range over [a, b] is the hull of its endpoint
//!    values and its values at interior critical points; those of sin and cos are the points
//!    mπ/2, which can lie in [a, b] only if m ∈ [a, b]·[2/π] (outward), and there the value
//!    is ±1 or the other function's zero — so ±1 is added to the hull per m mod 4.
//!
//! Inputs beyond ±10⁶ rad or at least 6 rad wide, and reductions that miss |r| ≤ 0.8, fall back
//! to inari (or to [−1, 1] for wide inputs). Every path returns an enclosure.
//!
//! ## Reference
//! Standard argument reduction and Taylor enclosure with Lagrange remainder; see e.g.
//! J.-M. Muller, *Elementary Functions: Algorithms and Implementation*, 3rd ed., ch. 11.

use super::{atan2_box, interval_or_entire, point, Heading, Interval};
use std::f64::consts::{PI, TAU};

const TERMS: usize = 9;

/// 1/n! rounded to nearest (n! is exact in binary64 for n ≤ 18, so one rounding).
const fn inv_fact(n: u32) -> f64 {
    let mut f = 1.0;
    let mut i = 2;
    while i <= n {
        f *= i as f64;
        i += 1;
    }
    1.0 / f
}

const fn coefficients(odd: bool) -> [f64; TERMS] {
    let mut c = [0.0; TERMS];
    let mut j = 0;
    while j < TERMS {
        let n = if odd { 2 * j as u32 + 1 } else { 2 * j as u32 };
        let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
        c[j] = sign * inv_fact(n);
        j += 1;
    }
    c
}

/// (−1)^j/(2j+1)!: sin r = r·Σ_j c_j r^{2j} + O(r^{19}).
const SIN_C: [f64; TERMS] = coefficients(true);
/// (−1)^j/(2j)!: cos r = Σ_j c_j r^{2j} + O(r^{18}).
const COS_C: [f64; TERMS] = coefficients(false);

/// Absolute error bound of the float evaluation at r̃ with |r̃| ≤ 0.8 (see [`point_sin_cos`]):
/// more than twice 28u·cosh(0.8) + 5·10⁻¹⁸ (rounding + Lagrange remainder), u = 2⁻⁵³.
const EVAL_ERROR: f64 = 1e-14;

#[inline]
fn horner(c: &[f64; TERMS], z: f64) -> f64 {
    let mut acc = c[TERMS - 1];
    let mut j = TERMS - 1;
    while j > 0 {
        j -= 1;
        acc = acc * z + c[j];
    }
    acc
}

/// Encloses (sin a, cos a) for the single real `a`.
///
/// Reduction: k = round(2a/π), r ∈ R = a − k·[π/2] (interval, contains the exact a − kπ/2);
/// requires R ⊆ [−0.8, 0.8]. Evaluation at r̃ = mid(R) in binary64 (round-to-nearest, no
/// contraction) of the degree-17 (sin) and degree-16 (cos) Taylor polynomials S, C. Error of the
/// value returned for sin r (cos r is alike), for every r ∈ R:
/// * Lagrange remainder: |sin r − S(r)| ≤ 0.8¹⁹/19! < 2·10⁻¹⁹ (cos: 0.8¹⁸/18! < 5·10⁻¹⁸);
/// * argument: |S(r) − S(r̃)| ≤ max|S'|·rad(R) ≤ cosh(0.8)·rad(R) < 1.5·rad(R);
/// * rounding: every term of the Horner evaluation in z = r̃² carries at most 27 roundings
///   (z: 1 and its powers up to z⁸: 8, Horner: 16, coefficient: 1, final ×r̃: 1), so
///   |S(r̃) − fl(S(r̃))| ≤ γ₂₇·Σ|c_j||r̃|^{2j+1} ≤ 28u·sinh(0.8), and for cos
///   ≤ 28u·cosh(0.8) < 4.2·10⁻¹⁵ (Higham, *Accuracy and Stability of Numerical Algorithms*,
///   2nd ed., §5.1).
///
/// The enclosure is value ± (10⁻¹⁴ + 1.5·rad(R)), added in interval arithmetic. Fallback to
/// inari when the reduction misses [−0.8, 0.8].
#[inline]
fn point_sin_cos(a: f64) -> (Interval, Interval) {
    let k = (a * std::f64::consts::FRAC_2_PI).round();
    let r = point(a) - point(k) * Interval::FRAC_PI_2;
    if r.is_empty() || r.mag() > 0.8 {
        let x = point(a);
        return (x.sin(), x.cos());
    }
    let rt = r.mid();
    let z = rt * rt;
    let eps = EVAL_ERROR + 1.5 * r.rad();
    // eps is computed in round-to-nearest: 1.5·rad and the sum may round down by a relative
    // 2u, far inside the factor-2 margin of EVAL_ERROR over the proven 4.2·10⁻¹⁵ + 5·10⁻¹⁸
    // (and 1.5 > cosh(0.8) covers the rad term's rounding).
    let err = interval_or_entire(-eps, eps);
    let sin_r = point(rt * horner(&SIN_C, z)) + err;
    let cos_r = point(horner(&COS_C, z)) + err;
    // |a| ≤ 1e6, so k is an exact small integer.
    match (k as i64).rem_euclid(4) {
        0 => (sin_r, cos_r),
        1 => (cos_r, -sin_r),
        2 => (-sin_r, -cos_r),
        _ => (-cos_r, sin_r),
    }
}

/// Encloses the ranges {sin θ : θ ∈ x} and {cos θ : θ ∈ x}, returned as `(sin, cos)`, both
/// within [−1, 1]. Empty input gives empty output. Allocation-free except for inari fallbacks
/// on inputs beyond ±10⁶ rad (see the module docs for the method and its error bounds).
#[inline]
pub fn sin_cos(x: Interval) -> (Interval, Interval) {
    if x.is_empty() {
        return (Interval::EMPTY, Interval::EMPTY);
    }
    let unit = interval_or_entire(-1.0, 1.0);
    if x.wid() >= 6.0 {
        return (unit, unit);
    }
    if x.mag() > 1e6 {
        return (x.sin(), x.cos());
    }
    let (sa, ca) = point_sin_cos(x.inf());
    let (sb, cb) = point_sin_cos(x.sup());
    let mut s = sa.convex_hull(sb);
    let mut c = ca.convex_hull(cb);
    let q = x * Interval::FRAC_2_PI;
    let mut m = q.inf().ceil();
    let m_hi = q.sup().floor();
    while m <= m_hi {
        match (m as i64).rem_euclid(4) {
            0 => c = c.convex_hull(point(1.0)),
            1 => s = s.convex_hull(point(1.0)),
            2 => c = c.convex_hull(point(-1.0)),
            _ => s = s.convex_hull(point(-1.0)),
        }
        m += 1.0;
    }
    (s.intersection(unit), c.intersection(unit))
}

/// Encloses the headings {atan2(y, x) : (x, y) ∈ `x` × `y`} with the same contract as
/// [`crate::interval::atan2_box`] (an unwrapped arc meant modulo 2π, or
/// [`Heading::FullCircle`] when the box contains the origin), by *propose and verify*:
///
/// 1. propose: float `atan2` of the four corners, unwrapped around the first, gives
///    [φ_lo, φ_hi], widened by 10⁻¹² on each side (any proposal is acceptable);
/// 2. verify: with rigorous directions d_lo = (cos φ_lo, sin φ_lo), d_hi likewise
///    (`point_sin_cos`), check φ_hi − φ_lo < 3 < π and, in interval arithmetic, for every corner
///    p: d_lo × p ≥ 0 and p × d_hi ≥ 0 (× the planar cross product). For an opening below π
///    these two half-planes meet exactly in the closed cone of angles [φ_lo, φ_hi]; the cone is
///    convex and the box is the convex hull of its corners, so every point of the box has its
///    heading in [φ_lo, φ_hi] (mod 2π).
///
/// When verification fails (or the box is unbounded, or contains the origin) the answer of
/// `atan2_box` is returned. Allocation-free on the verified path.
pub fn atan2_box_fast(x: Interval, y: Interval) -> Heading {
    if x.is_empty()
        || y.is_empty()
        || (x.contains(0.0) && y.contains(0.0))
        || !x.mag().is_finite()
        || !y.mag().is_finite()
    {
        return atan2_box(x, y);
    }
    let corners = [
        (x.inf(), y.inf()),
        (x.sup(), y.inf()),
        (x.inf(), y.sup()),
        (x.sup(), y.sup()),
    ];
    let a0 = corners[0].1.atan2(corners[0].0);
    let (mut lo, mut hi) = (a0, a0);
    for &(cx, cy) in &corners[1..] {
        let mut a = cy.atan2(cx);
        if a - a0 > PI {
            a -= TAU;
        } else if a - a0 < -PI {
            a += TAU;
        }
        lo = lo.min(a);
        hi = hi.max(a);
    }
    let (lo, hi) = (lo - 1e-12, hi + 1e-12);
    if hi - lo >= 3.0 {
        return atan2_box(x, y);
    }
    let (s_lo, c_lo) = point_sin_cos(lo);
    let (s_hi, c_hi) = point_sin_cos(hi);
    for &(cx, cy) in &corners {
        let (px, py) = (point(cx), point(cy));
        let left_of_lo = (c_lo * py - s_lo * px).inf() >= 0.0;
        let right_of_hi = (px * s_hi - py * c_hi).inf() >= 0.0;
        if !(left_of_lo && right_of_hi) {
            return atan2_box(x, y);
        }
    }
    Heading::Arc(interval_or_entire(lo, hi))
}

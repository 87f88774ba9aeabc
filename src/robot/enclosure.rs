//! Rigorous enclosures of the lumped uncertainties Δ_x, Δ_y of (26) (erratum E7) and of the
//! true heading and speed under slip (docs/design.md §5, erratum E3). Trusted interval code: every
//! function states what its result contains; the derivations are in `proofs/uncertainty.md`.
//!
//! ## Heading convention
//! A heading enclosure is an *unwrapped* interval Θ of reals, meant modulo 2π: it encloses the
//! true heading θ when some θ + 2πk (k an integer) lies in Θ. The model uses θ only through
//! sin θ and cos θ, so this is all the observer and the Δ bounds need.

use super::uncertainty::UncertaintyBounds;
use crate::interval::trig::{atan2_box_fast, sin_cos};
use crate::interval::{hypot_box, interval_or_entire, point, Arith, EndsR, Heading, Interval};

/// Enclosures of the lumped uncertainties of (26) at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LumpedBounds {
    /// Contains Δ_x = ẍ − v̂_x.
    pub delta_x: Interval,
    /// Contains Δ_y = ÿ − v̂_y.
    pub delta_y: Interval,
}

/// Encloses the lumped uncertainties Δ_x = ẍ − v̂_x, Δ_y = ÿ − v̂_y of (26) (erratum E7).
///
/// Guarantee: for every θ ∈ `theta` (any representative), v ∈ `v`, and every slip/disturbance
/// value admissible at that instant — |v_t| ≤ γ₁|v|, |v_s| ≤ γ₂|v|, |w_s| ≤ γ₃, |v̇_t| ≤ γ₄,
/// |v̇_s| ≤ γ₅, d_θ ∈ [d̲₃, d̄₃], ḋ_x ∈ [d̲₄, d̄₄], ḋ_y ∈ [d̲₅, d̄₅] ((22)–(25)) — the exact ẍ, ÿ of
/// (20) with v̇ = u₁ and the applied input `u` satisfy ẍ − `v_cmd[0]` ∈ `delta_x` and
/// ÿ − `v_cmd[1]` ∈ `delta_y`. `u` and `v_cmd` are taken exactly as given (`v_cmd` is what the
/// observer is told, B(θ̂, v̂)·u). A non-finite input gives an unbounded (still sound) result.
///
/// To bound Δ over a whole sample interval, pass enclosures valid over that interval (e.g.
/// [`step_hull`]).
///
/// ## Grouping (dependency control)
/// With θ̇ = u₂ + w_s + d_θ, w = v + v_t and the exact identities
///
/// ```text
/// ẍ = cos θ (u₁ + v̇_t) + sin θ·v̇_s + θ̇·(v_s cos θ − w sin θ) + ḋ_x
/// ÿ = sin θ (u₁ + v̇_t) − cos θ·v̇_s + θ̇·(w cos θ + v_s sin θ) + ḋ_y
/// ```
///
/// each uncertain quantity (θ̇, w, v_s, v̇_t, v̇_s, ḋ) appears once; only θ repeats (in sin and
/// cos). w ∈ V·[1 − γ₁, 1 + γ₁] (one product, not V + γ₁|V|·[−1, 1]), and the rotated
/// pair (v_s cos θ − w sin θ, w cos θ + v_s sin θ), of norm √(w² + v_s²) ≤ |v|·√((1+γ₁)² + γ₂²),
/// is intersected componentwise with that norm bound.
///
/// ## Rotation bound (wide headings)
/// The same identities read (ẍ − ḋ_x, ÿ − ḋ_y) = Rot(θ)·ξ with ξ = (a_t + θ̇·v_s, θ̇·w − v̇_s),
/// a_t = u₁ + v̇_t: ξ does not depend on θ, and a rotation keeps the norm, so each component lies
/// in [−‖ξ‖, ‖ξ‖] for *every* θ. Each Δ is intersected with [−R, R] + ḋ − v_cmd, R ≥ ‖ξ‖
/// (`rotation_radius`). For a narrow heading the grouped form above is tighter; for a heading
/// enclosure of width ≥ π the interval sin/cos are [−1, 1] and the grouped form adds the
/// magnitudes of both components, which the norm bound replaces by their Euclidean norm.
#[inline]
pub fn lumped_uncertainty(
    theta: Interval,
    v: Interval,
    u: [f64; 2],
    v_cmd: [f64; 2],
    bounds: &UncertaintyBounds,
) -> LumpedBounds {
    if theta.is_empty() || v.is_empty() {
        return LumpedBounds {
            delta_x: Interval::ENTIRE,
            delta_y: Interval::ENTIRE,
        };
    }
    if let Some(b) = lumped_fast::<true>(theta, v, u, v_cmd, bounds) {
        return b;
    }
    lumped_inari(theta, v, u, v_cmd, bounds)
}

/// The formulas of [`lumped_uncertainty`] in plain round-to-nearest arithmetic (no outward
/// rounding): **not an enclosure**. The baseline of the rigor-overhead benchmark only
/// ([`crate::sim::Arithmetic::Nearest`]); falls back to the sound version on huge inputs.
pub fn lumped_nearest(
    theta: Interval,
    v: Interval,
    u: [f64; 2],
    v_cmd: [f64; 2],
    bounds: &UncertaintyBounds,
) -> LumpedBounds {
    lumped_fast::<false>(theta, v, u, v_cmd, bounds)
        .unwrap_or_else(|| lumped_uncertainty(theta, v, u, v_cmd, bounds))
}

/// Inputs of magnitude at most this take the fast path of [`lumped_uncertainty`] (when the
/// bounds' constants are at most 1e3, `DerivedIntervals::fast_ok`): every intermediate is then
/// a sum of products of at most two such inputs with constants, below 1e210, so all ends stay
/// finite and `Ends::mul`'s finite-operand precondition holds. The results are checked anyway.
const FAST_INPUT_LIMIT: f64 = 1e100;

/// [`lumped_uncertainty`] on [`Ends`] (the same formula, one-ulp outward rounding per
/// operation, `proofs/fast-kernel.md`); `None` when an input is beyond [`FAST_INPUT_LIMIT`],
/// a constant of the bounds is large, or an end is not finite.
#[inline]
fn lumped_fast<const O: bool>(
    theta: Interval,
    v: Interval,
    u: [f64; 2],
    v_cmd: [f64; 2],
    bounds: &UncertaintyBounds,
) -> Option<LumpedBounds> {
    let small = |x: f64| x.abs() <= FAST_INPUT_LIMIT;
    let inputs = [
        theta.inf(),
        theta.sup(),
        v.inf(),
        v.sup(),
        u[0],
        u[1],
        v_cmd[0],
        v_cmd[1],
    ];
    if !bounds.intervals().fast_ok || !inputs.iter().all(|&x| small(x)) {
        return None;
    }
    let (dx, dy) = lumped::<EndsR<O>>(theta, v, u, v_cmd, bounds)?;
    // Round-to-nearest ends may cross by an ulp; keep an interval.
    let ends = |x: EndsR<O>| interval_or_entire(x.lo.min(x.hi), x.lo.max(x.hi));
    Some(LumpedBounds {
        delta_x: ends(dx),
        delta_y: ends(dy),
    })
}

/// [`lumped_uncertainty`] in inari (any inputs, including unbounded ones); the reference the
/// fast path is tested against.
pub fn lumped_inari(
    theta: Interval,
    v: Interval,
    u: [f64; 2],
    v_cmd: [f64; 2],
    bounds: &UncertaintyBounds,
) -> LumpedBounds {
    let entire = LumpedBounds {
        delta_x: Interval::ENTIRE,
        delta_y: Interval::ENTIRE,
    };
    if theta.is_empty() || v.is_empty() {
        return entire;
    }
    // inari needs no finite ends, so `lumped` always answers here.
    match lumped::<Interval>(theta, v, u, v_cmd, bounds) {
        Some((delta_x, delta_y)) => LumpedBounds { delta_x, delta_y },
        None => entire,
    }
}

/// The formula of [`lumped_uncertainty`] (its doc gives the guarantee and the grouping), once,
/// in the arithmetic `T`: (Δ_x, Δ_y), or `None` when `T` needs finite ends and one is not
/// finite (the caller falls back to inari).
#[inline]
fn lumped<T: Arith>(
    theta: Interval,
    v: Interval,
    u: [f64; 2],
    v_cmd: [f64; 2],
    bounds: &UncertaintyBounds,
) -> Option<(T, T)> {
    let iv = bounds.intervals();
    let e = T::of;
    // The constants from their ends computed once (the same values as `e` of them).
    let (k, gs, d) = (
        &iv.ends,
        |i: usize| T::of_ends(iv.gamma_sym[i], iv.ends.gamma_sym[i]),
        |i: usize| T::of_ends(iv.d[i], iv.ends.d[i]),
    );
    let (s, c) = sin_cos(theta);
    let (s, c, v) = (e(s), e(c), e(v));
    if T::NEEDS_FINITE && !(s.is_finite() && c.is_finite()) {
        return None;
    }
    let theta_dot = T::point(u[1]) + gs(2) + d(2);
    let w = v * T::of_ends(iv.forward_factor, k.forward_factor);
    let abs_v = v.abs();
    let v_s = abs_v * gs(1);
    let norm = abs_v * T::of_ends(iv.speed_gain, k.speed_gain);
    // norm ≥ 0, so [−n̄, n̄] is the hull of ±norm.
    let norm_sym = T::from_ends(-norm.hi(), norm.hi());
    let a_t = T::point(u[0]) + gs(3);
    let dv_s = gs(4);
    // Both are enclosures of the same quantity, so the intersection is non-empty whenever the
    // inputs are; fall back to the first operand defensively.
    let rot_x = c * v_s - s * w;
    let rot_y = c * w + s * v_s;
    let q_x = rot_x.intersect(norm_sym).unwrap_or(rot_x);
    let q_y = rot_y.intersect(norm_sym).unwrap_or(rot_y);
    let delta_x = c * a_t + s * dv_s + theta_dot * q_x + d(3) - T::point(v_cmd[0]);
    let delta_y = s * a_t - c * dv_s + theta_dot * q_y + d(4) - T::point(v_cmd[1]);
    // Whatever θ, the heading-dependent part is a rotated vector of bounded norm (see the doc).
    let r = rotation_radius(a_t, dv_s, theta_dot, v_s, w, norm);
    let delta_x = delta_x
        .intersect(r + d(3) - T::point(v_cmd[0]))
        .unwrap_or(delta_x);
    let delta_y = delta_y
        .intersect(r + d(4) - T::point(v_cmd[1]))
        .unwrap_or(delta_y);
    if T::NEEDS_FINITE && !(delta_x.is_finite() && delta_y.is_finite()) {
        return None;
    }
    Some((delta_x, delta_y))
}

/// [−R, R] with R ≥ ‖ξ‖ for every ξ = (a_t + θ̇·v_s, θ̇·w − v̇_s) with its quantities in the
/// given enclosures, where `norm` ≥ ‖(v_s, w)‖ (see [`lumped_uncertainty`], "Rotation bound").
/// R is the smaller of two upper bounds, each sound on its own:
///
/// ```text
/// ‖ξ‖ ≤ √(mag(ξ₁)² + mag(ξ₂)²)                     (componentwise magnitudes)
/// ‖ξ‖ ≤ √(mag(a_t)² + mag(v̇_s)²) + mag(θ̇)·mag(norm)   (ξ = (a_t, −v̇_s) + θ̇·(v_s, w))
/// ```
///
/// The squares and sums are evaluated in `T` (upper ends rounded up for the sound
/// arithmetics); the binary64 square root is correctly rounded, so its successor is above the
/// exact root. A non-finite magnitude, or a NaN, gives R = ∞ (no information, still sound).
#[inline]
fn rotation_radius<T: Arith>(a_t: T, dv_s: T, theta_dot: T, v_s: T, w: T, norm: T) -> T {
    let mag = |x: T| x.abs().hi();
    let root_up = |a: f64, b: f64| {
        let (a, b) = (T::point(a), T::point(b));
        let sq = (a * a + b * b).hi();
        sq.sqrt().next_up()
    };
    let xi_1 = a_t + theta_dot * v_s;
    let xi_2 = theta_dot * w - dv_s;
    let by_components = root_up(mag(xi_1), mag(xi_2));
    let turn = (T::point(mag(theta_dot)) * T::point(mag(norm))).hi();
    let by_parts = (T::point(root_up(mag(a_t), mag(dv_s))) + T::point(turn)).hi();
    // A NaN or negative value (from an empty or unbounded enclosure) says nothing: R = ∞.
    let r = by_components.min(by_parts);
    let r = if r >= 0.0 { r } else { f64::INFINITY };
    T::from_ends(-r, r)
}

/// Enclosures of the true heading (radians, modulo 2π, see the module docs) and speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeadingSpeed {
    /// Contains a representative of the true heading θ.
    pub theta: Interval,
    /// Contains the true speed v.
    pub v: Interval,
}

#[inline]
fn heading_rate(u2: f64, bounds: &UncertaintyBounds) -> Interval {
    let iv = bounds.intervals();
    point(u2) + iv.gamma_sym[2] + iv.d[2]
}

/// Propagates the enclosures over one sample period `h` with the input `u` held (docs/design.md §5):
/// V⁺ = V + h·u₁ (v̇ = u₁ exactly), Θ⁺ = Θ + h·(u₂ + [−γ₃, γ₃] + [d̲₃, d̄₃]).
///
/// Guarantee: if v(t_k) ∈ `prev.v`, θ(t_k) ∈ `prev.theta`, the realization obeys (22), (24) on
/// [t_k, t_k + h] and h ∈ `h`, then v(t_k + h), θ(t_k + h) lie in the result (θ̇ takes values
/// in the rate interval, so its integral over length h lies in h times it).
#[inline]
pub fn propagate(
    prev: HeadingSpeed,
    u: [f64; 2],
    h: Interval,
    bounds: &UncertaintyBounds,
) -> HeadingSpeed {
    HeadingSpeed {
        theta: prev.theta + h * heading_rate(u[1], bounds),
        v: prev.v + h * point(u[0]),
    }
}

/// Encloses θ(t), v(t) for every t ∈ [t_k, t_k + h] under the hypotheses of [`propagate`]:
/// the same formulas with h replaced by [0, h]. Feed this to [`lumped_uncertainty`] to bound Δ
/// over the whole step.
#[inline]
pub fn step_hull(
    prev: HeadingSpeed,
    u: [f64; 2],
    h: Interval,
    bounds: &UncertaintyBounds,
) -> HeadingSpeed {
    let span = point(0.0).convex_hull(h);
    HeadingSpeed {
        theta: prev.theta + span * heading_rate(u[1], bounds),
        v: prev.v + span * point(u[0]),
    }
}

/// What an intersection did to an enclosure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum CutOutcome {
    /// The intersection could not be formed (e.g. the sign of v is unknown, or the velocity box
    /// contains the origin); the enclosure is unchanged.
    NotApplicable,
    /// The intersection was formed and did not shrink the enclosure.
    Kept,
    /// The intersection shrank the enclosure.
    Tightened,
    /// The intersection was empty: the inputs are inconsistent (an upstream enclosure or the
    /// realization's admissibility is false). The propagated enclosure is returned unchanged and
    /// the caller must report it.
    Inconsistent,
}

/// What [`intersect_with_velocity`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IntersectionInfo {
    /// Effect on the speed enclosure.
    pub speed: CutOutcome,
    /// Effect on the heading enclosure.
    pub heading: CutOutcome,
    /// Number of 2π-shifted pieces the heading intersection met (two or more → their hull was
    /// kept).
    pub heading_pieces: u32,
}

fn outcome(before: Interval, after: Interval) -> CutOutcome {
    if after.wid() < before.wid() || after.inf() > before.inf() || after.sup() < before.sup() {
        CutOutcome::Tightened
    } else {
        CutOutcome::Kept
    }
}

/// Intersects predicted heading/speed enclosures with what the flat-velocity enclosure
/// `vel_x` ∋ ẋ, `vel_y` ∋ ẏ (same instant) implies under slip (docs/design.md §5):
///
/// * speed: p = (ẋ − d_x, ẏ − d_y) is the rotation by θ of (v + v_t, −v_s), so
///   |v| ∈ |p| / [1 − γ₁, √((1+γ₁)² + γ₂²)], |p| enclosed by `hypot_box` of `vel − d`; v is
///   then in that set or its negative, whichever meets the prediction (the hull of both when
///   the sign of v is unknown);
/// * heading, when the (new) speed enclosure has a sign: for v > 0, θ ≡ arg p − φ with
///   |φ| ≤ β = atan(γ₂/(1 − γ₁)), so θ ∈ atan2_box_fast(...) (same contract as `atan2_box`) + [−β, β] (mod 2π); for v < 0 add π.
///   The arc is intersected with the prediction modulo 2π by [`intersect_mod_2pi`].
///
/// Guarantee: if the true θ, v are in `pred`, ẋ ∈ `vel_x`, ẏ ∈ `vel_y`, d_x ∈ [d̲₁, d̄₁],
/// d_y ∈ [d̲₂, d̄₂], |v_t| ≤ γ₁|v|, |v_s| ≤ γ₂|v| with γ₁ < 1 (validated), then the true θ, v
/// are in the result. An empty intersection (impossible under these hypotheses) is reported as
/// [`CutOutcome::Inconsistent`] and leaves the prediction unchanged.
pub fn intersect_with_velocity(
    pred: HeadingSpeed,
    vel_x: Interval,
    vel_y: Interval,
    bounds: &UncertaintyBounds,
) -> (HeadingSpeed, IntersectionInfo) {
    let iv = bounds.intervals();
    let p_x = vel_x - iv.d[0];
    let p_y = vel_y - iv.d[1];
    let mut info = IntersectionInfo {
        speed: CutOutcome::NotApplicable,
        heading: CutOutcome::NotApplicable,
        heading_pieces: 0,
    };
    let mut out = pred;

    // Speed.
    let speed_abs = hypot_box(p_x, p_y) / iv.speed_divisor;
    if !speed_abs.is_empty() && !pred.v.is_empty() {
        let pos = pred.v.intersection(speed_abs);
        let neg = pred.v.intersection(-speed_abs);
        let cut = match (pos.is_empty(), neg.is_empty()) {
            (true, true) => None,
            (false, true) => Some(pos),
            (true, false) => Some(neg),
            (false, false) => Some(pos.convex_hull(neg)),
        };
        match cut {
            None => info.speed = CutOutcome::Inconsistent,
            Some(v) => {
                info.speed = outcome(pred.v, v);
                out.v = v;
            }
        }
    }

    // Heading.
    let sign_known = out.v.inf() > 0.0 || out.v.sup() < 0.0;
    if sign_known {
        if let Heading::Arc(arc) = atan2_box_fast(p_x, p_y) {
            let arc = if out.v.inf() > 0.0 {
                arc + iv.slip_angle
            } else {
                arc + Interval::PI + iv.slip_angle
            };
            let m = intersect_mod_2pi(pred.theta, arc);
            info.heading_pieces = m.pieces;
            if m.pieces == 0 {
                info.heading = CutOutcome::Inconsistent;
            } else {
                info.heading = outcome(pred.theta, m.theta);
                out.theta = m.theta;
            }
        }
    }
    (out, info)
}

/// One full step of the heading/speed enclosures: [`propagate`] then
/// [`intersect_with_velocity`] with the flat-velocity enclosure at the new instant. Guarantee:
/// the conjunction of both functions' hypotheses implies the true θ, v at t_k + h are in the
/// result.
#[inline]
pub fn update(
    prev: HeadingSpeed,
    u: [f64; 2],
    h: Interval,
    vel_x: Interval,
    vel_y: Interval,
    bounds: &UncertaintyBounds,
) -> (HeadingSpeed, IntersectionInfo) {
    intersect_with_velocity(propagate(prev, u, h, bounds), vel_x, vel_y, bounds)
}

/// Result of [`intersect_mod_2pi`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModIntersection {
    /// The enclosure: the hull of the non-empty pieces, or the first argument when there are
    /// none.
    pub theta: Interval,
    /// Number of non-empty pieces P ∩ (A + 2πk); 0 means the intersection is empty.
    pub pieces: u32,
}

/// Intersects two heading enclosures modulo 2π: returns an interval Θ ⊆ P that contains every
/// point of P congruent modulo 2π to a point of A, i.e. the hull of the pieces P ∩ (A + 2πk)
/// over all integers k (2π enclosed outward, so every shifted copy contains the exact one).
///
/// Cases: when P is at least 2π wide (or unbounded) every angle is in P, so A itself is
/// returned, shifted by the multiple of 2π nearest to P's midpoint; when P or A is beyond
/// ±10⁹ rad (no reliable shift count) P is returned unchanged. `pieces` = 0 means no point of A
/// is congruent to a point of P.
pub fn intersect_mod_2pi(p: Interval, a: Interval) -> ModIntersection {
    let tau = Interval::TAU;
    if p.is_empty() || a.is_empty() {
        return ModIntersection {
            theta: p,
            pieces: 0,
        };
    }
    if a.mag() > 1e9 {
        return ModIntersection {
            theta: p,
            pieces: 1,
        };
    }
    if p.wid() >= tau.inf() {
        let mid = if p.mag().is_finite() { p.mid() } else { 0.0 };
        let k = ((mid - a.mid()) / std::f64::consts::TAU).round();
        let k = if k.is_finite() { k } else { 0.0 };
        return ModIntersection {
            theta: a + tau * point(k),
            pieces: 1,
        };
    }
    if p.mag() > 1e9 {
        return ModIntersection {
            theta: p,
            pieces: 1,
        };
    }
    // k with (A + 2πk) ∩ P ≠ ∅ satisfies (P.inf − A.sup)/2π ≤ k ≤ (P.sup − A.inf)/2π; the float
    // estimate is widened by one on each side (magnitudes ≤ 1e9 keep its error far below 1).
    let two_pi = std::f64::consts::TAU;
    let k_lo = ((p.inf() - a.sup()) / two_pi).floor() - 1.0;
    let k_hi = ((p.sup() - a.inf()) / two_pi).ceil() + 1.0;
    let mut hull = Interval::EMPTY;
    let mut pieces = 0u32;
    let mut k = k_lo;
    while k <= k_hi {
        let piece = p.intersection(a + tau * point(k));
        if !piece.is_empty() {
            pieces += 1;
            hull = hull.convex_hull(piece);
        }
        k += 1.0;
    }
    if pieces == 0 {
        ModIntersection {
            theta: p,
            pieces: 0,
        }
    } else {
        ModIntersection {
            theta: hull,
            pieces,
        }
    }
}

/// The paper's heading/speed bounds (44)–(45) *as printed* (erratum E3, `paper` mode):
/// θ̲ = atan(σ̲₂₂/σ̲₁₂), θ̄ = atan(σ̄₂₂/σ̄₁₂), v̲ = √(σ̲₁₂² + σ̲₂₂²), v̄ = √(σ̄₁₂² + σ̄₂₂²).
///
/// **Not an enclosure.** Corners are not where atan2 and the norm are extremal over a box: for
/// σ₁₂ ∈ [−1, 1], σ₂₂ ∈ [1, 2] these give θ ∈ [−45°, 63.4°] and v ∈ [√2, √5], while the true
/// ranges are [45°, 135°] and [1, √5]. Kept only to reproduce the paper; float arithmetic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperHeadingSpeed {
    /// θ̲ of (44), radians.
    pub theta_lower: f64,
    /// θ̄ of (44), radians.
    pub theta_upper: f64,
    /// v̲ of (45).
    pub v_lower: f64,
    /// v̄ of (45).
    pub v_upper: f64,
}

impl PaperHeadingSpeed {
    /// The printed values as an interval (their hull; `ENTIRE` on NaN). Not an enclosure.
    pub fn theta(&self) -> Interval {
        hull_of(self.theta_lower, self.theta_upper)
    }

    /// The printed values as an interval (their hull; `ENTIRE` on NaN). Not an enclosure.
    pub fn v(&self) -> Interval {
        hull_of(self.v_lower, self.v_upper)
    }
}

fn hull_of(a: f64, b: f64) -> Interval {
    interval_or_entire(a.min(b), a.max(b))
}

/// Evaluates (44)–(45) as printed from the velocity boxes σ₁₂ ∈ `vel_x`, σ₂₂ ∈ `vel_y`
/// (erratum E3; unsound, for the `paper` mode comparison only).
pub fn paper_heading_speed(vel_x: Interval, vel_y: Interval) -> PaperHeadingSpeed {
    let (xl, xu, yl, yu) = (vel_x.inf(), vel_x.sup(), vel_y.inf(), vel_y.sup());
    PaperHeadingSpeed {
        theta_lower: (yl / xl).atan(),
        theta_upper: (yu / xu).atan(),
        v_lower: (xl * xl + yl * yl).sqrt(),
        v_upper: (xu * xu + yu * yu).sqrt(),
    }
}

//! Heading and speed over a box of planar velocities — the sound replacement of the paper's
//! corner formulas (44)–(45) (erratum E3).
//!
//! For a velocity box `[vx] × [vy]`, [`atan2_box`] encloses `{atan2(y, x) : (x, y) in the box,
//! (x, y) ≠ 0}` as an *unwrapped* interval (it may extend past ±π so that a box straddling the
//! negative x-axis gets a short interval around π instead of the whole circle), and
//! [`hypot_box`] encloses `{√(x² + y²)}` over the box.

use super::convert::point;
use inari::Interval;

/// An enclosure of the heading, in radians, meant modulo 2π.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Heading {
    /// Every angle in the box is congruent modulo 2π to a point of this interval; the interval
    /// is connected and at most 2π long, and may extend beyond [−π, π].
    Arc(Interval),
    /// The box contains the origin: any heading is possible.
    FullCircle,
}

impl Heading {
    /// The enclosing interval; `[−π, π]` (outward) for [`Heading::FullCircle`].
    pub fn interval(self) -> Interval {
        match self {
            Heading::Arc(i) => i,
            Heading::FullCircle => (-Interval::PI).convex_hull(Interval::PI),
        }
    }

    /// `true` when the angle `theta` (any real, taken modulo 2π) is enclosed. Uses an outward
    /// enclosure of 2π for the shift, so the answer is `true` whenever the exact angle is.
    pub fn contains_angle(self, theta: f64) -> bool {
        match self {
            Heading::FullCircle => true,
            Heading::Arc(arc) => {
                // inari's TAU: the same interval as PI·2 (doubling is exact; unit test).
                let two_pi = Interval::TAU;
                let t = point(theta);
                // Shift θ by integer multiples of 2π towards the arc and test membership; the
                // nearest shift first (the answer, an `or` over the five, does not depend on
                // the order, and the nearest one usually decides it).
                let k = ((arc.mid() - theta) / (2.0 * std::f64::consts::PI)).round();
                [0, -1, 1, -2, 2].into_iter().any(|d| {
                    let shifted = t + two_pi * point(k + d as f64);
                    !shifted.intersection(arc).is_empty()
                })
            }
        }
    }
}

/// Encloses atan2(y, x) over the box `x × y` (docs/design.md §5, erratum E3).
///
/// Cases, by where the box lies:
/// * it contains the origin → [`Heading::FullCircle`];
/// * it lies in the open right half-plane (x > 0), or in an open upper or lower half-plane
///   (0 ∉ y) → inari's `atan2`: the range is a connected subset of (−π, π) there;
/// * it meets the negative x-axis (x < 0 throughout, 0 ∈ y, also as an endpoint of y) →
///   π + atan2(−y, −x), an interval around π that crosses the branch cut instead of being the
///   full circle (`proofs/angle-enclosures.md`).
///
/// Every case returns a set containing each heading attained in the box (modulo 2π).
pub fn atan2_box(x: Interval, y: Interval) -> Heading {
    if x.is_empty() || y.is_empty() {
        return Heading::FullCircle;
    }
    let contains_origin = x.contains(0.0) && y.contains(0.0);
    if contains_origin {
        return Heading::FullCircle;
    }
    // The box meets the negative x-axis (x < 0 throughout and 0 ∈ y, possibly as an endpoint
    // of y): across or onto the branch cut. Boxes that only touch the cut from below
    // (y = [c, 0], c < 0) belong here too: inari's atan2 returns all of [−π, π] for them,
    // since in (−π, π] their range {π} ∪ (−π, …] is not connected.
    let meets_cut = x.sup() < 0.0 && y.contains(0.0);
    if meets_cut {
        // For x < 0: atan2(y, x) ≡ π + atan2(−y, −x) (mod 2π), and −x > 0 keeps the inner
        // atan2 on its continuous branch (−π/2, π/2).
        return Heading::Arc(Interval::PI + (-y).atan2(-x));
    }
    // Remaining boxes do not meet the closed negative x-axis: either x > 0 on the whole box
    // (y of any sign), or 0 ∉ y (y of one sign, the box in an open half-plane y > 0 or y < 0).
    // There the true range is a connected subset of (−π, π) and inari's atan2 encloses it.
    Heading::Arc(y.atan2(x))
}

/// Encloses √(x² + y²) over the box `x × y`: `[√(mig(x)² + mig(y)²), √(mag(x)² + mag(y)²)]`,
/// outward (`proofs/angle-enclosures.md`). The lower end is 0 when the box contains the origin;
/// otherwise it is positive unless the box comes so close to the origin (within about 1e−154)
/// that mig² underflows — then 0, still a valid lower bound.
pub fn hypot_box(x: Interval, y: Interval) -> Interval {
    (x.sqr() + y.sqr()).sqrt()
}

/// Radians → degrees of an interval (outward).
pub fn to_degrees(x: Interval) -> Interval {
    x * point(180.0) / Interval::PI
}

#[cfg(test)]
mod tests {
    use super::*;

    fn i(a: f64, b: f64) -> Interval {
        Interval::try_from((a, b)).unwrap()
    }

    #[test]
    fn tau_is_pi_doubled() {
        let doubled = Interval::PI * point(2.0);
        let ends = |x: Interval| (x.inf().to_bits(), x.sup().to_bits());
        assert_eq!(ends(Interval::TAU), ends(doubled));
    }

    #[test]
    fn erratum_e3_counterexample() {
        // σ12 = ẋ ∈ [−1, 1], σ22 = ẏ ∈ [1, 2]: true heading range [45°, 135°], min speed 1.
        let h = to_degrees(atan2_box(i(-1.0, 1.0), i(1.0, 2.0)).interval());
        assert!(
            h.inf() <= 45.0 && h.sup() >= 135.0 && h.inf() > 44.99 && h.sup() < 135.01,
            "{h:?}"
        );
        let v = hypot_box(i(-1.0, 1.0), i(1.0, 2.0));
        assert!(v.inf() <= 1.0 && v.inf() > 0.999);
    }

    #[test]
    fn branch_cut_gives_a_short_arc() {
        let h = atan2_box(i(-2.0, -1.0), i(-0.5, 0.5));
        let a = h.interval();
        assert!(a.inf() > 2.5 && a.sup() < 3.8, "{a:?}");
        assert!(h.contains_angle(std::f64::consts::PI));
        assert!(h.contains_angle(-std::f64::consts::PI + 0.1));
        assert!(!h.contains_angle(0.0));
        assert_eq!(atan2_box(i(-1.0, 1.0), i(-1.0, 1.0)), Heading::FullCircle);
        assert_eq!(hypot_box(i(-1.0, 1.0), i(-1.0, 1.0)).inf(), 0.0);
    }

    /// Regression: a box left of the origin touching the negative x-axis from below
    /// (y = [c, 0]) used to get inari's full [−π, π]; it is a short arc ending at π.
    #[test]
    fn touching_the_cut_from_below_is_a_short_arc() {
        for (x, y) in [(i(-2.0, -1.0), i(-0.5, 0.0)), (i(-3.0, -3.0), i(-1.0, 0.0))] {
            let h = atan2_box(x, y);
            let a = h.interval();
            assert!(a.wid() < 0.5, "{a:?}");
            assert!(a.contains(std::f64::consts::PI) && a.inf() <= std::f64::consts::PI);
            assert!(h.contains_angle(std::f64::consts::PI));
            assert!(h.contains_angle(y.inf().atan2(x.inf())));
            assert!(h.contains_angle(y.inf().atan2(x.sup())));
            assert!(!h.contains_angle(std::f64::consts::FRAC_PI_2));
        }
        // From above it was already short; it stays so.
        assert!(atan2_box(i(-2.0, -1.0), i(0.0, 0.5)).interval().wid() < 0.5);
    }
}

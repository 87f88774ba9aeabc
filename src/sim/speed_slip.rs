//! Slip that is admissible by construction: the speed-proportional channels
//! v_t = a₀·P₀(t), v_s = a₁·P₁(t) with aᵢ ≤ γᵢ and a *unit slip* Pᵢ kept within the true speed,
//! |Pᵢ(t)| ≤ |v(t)| — that is v_t = a₀·v·s₀ with the shape s₀ = P₀/v in [−1, 1] — and the rate
//! bounds (23) enforced on the product itself (docs/falsify.md, "Slip admissible by
//! construction", has the argument in full).
//!
//! The unit slip is piecewise linear: over each sample period [t_k, t_k + h] it is
//! Pᵢ(t_k + τ) = Pᵢₖ + ρᵢₖ·τ, its slope ρᵢₖ chosen at t_k, when the input u₁ applied over the
//! period is known. The plant holds u₁ over the period and v̇ = u₁, so v(t_k + τ) = v_k + u₁τ is
//! affine too, and
//!
//! * d/dt (aᵢ Pᵢ) = aᵢ ρᵢₖ on the whole period: the rate bound is |ρ| ≤ r/a, one interval;
//! * |P| ≤ |v| on the period follows from the two ends when v keeps its sign (|v| − P and
//!   |v| + P are affine): |P_k| ≤ |v_k| holds by induction and |P_k + ρh| ≤ |v_k + u₁h| is the
//!   constraint on ρ; when v changes sign inside the period, P must vanish where v does, which
//!   leaves the single slope ρ = P_k·u₁/v_k (the shape s held).
//!
//! Together: |v_t| ≤ a₀|v| ≤ γ₁|v| and |v̇_t| ≤ r₀ ≤ γ₄ on the whole period, in exact arithmetic.
//! (Writing the slip as γ·v·s with a piecewise-linear s instead puts the term 2u₁ṡτ into the
//! product's rate, which under the strong decelerations of the closed loop at low speed leaves
//! no admissible slope within one period.) Among the admissible slopes the generator takes the
//! one closest to steering P toward the target shape (the channel's drawn shape, in [−1, 1])
//! times v, clamped to the cap c = min(1, (r/a)/(|u₁| + U)): a shape with |s| ≤ c survives a
//! deceleration to standstill at |u₁| + U (then |d/dt (a v s)| = a|u₁ s| ≤ r), which bounds
//! s where |u₁| is large. The generator cannot know the future input: when |v| falls faster
//! than the rate bound lets |P| follow (a deceleration harder than the cap anticipated while
//! |s| was near c), no slope is admissible; it then keeps the rate bound and moves P as close
//! to |v| as that allows, and the after-the-fact check, which stays the judge, rejects the run.

use crate::robot::UncertaintyBounds;

/// The parameters of the speed-proportional slip channels (a witness stores them; the shapes'
/// targets are the realization's channels 0 and 1, read as dimensionless shapes with
/// |c| + a ≤ 1).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SpeedSlip {
    /// aᵢ: v_t = a₀·P₀, v_s = a₁·P₁ with |Pᵢ| ≤ |v| (planned as [`PLAN_MARGIN`]·γ₁, ·γ₂).
    pub gain: [f64; 2],
    /// rᵢ (m/s²): |d/dt (aᵢ Pᵢ)| ≤ rᵢ (planned as [`PLAN_MARGIN`]·γ₄, ·γ₅).
    pub rate: [f64; 2],
    /// U (m/s²): the cap c = min(1, (r/a)/(|u₁| + U)) on the shape's target anticipates a
    /// deceleration up to |u₁| + U.
    pub headroom: f64,
}

/// Fraction of each bound the planned gains and rates use: room for the rounding of the truth
/// integration and of the exact bounds to binary64 (both far smaller).
pub const PLAN_MARGIN: f64 = 0.98;

/// The state at a period start that the slope depends on: the true speed v_k, the applied
/// input u₁ held over the period, and the period length h.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodStart {
    /// v_k (m/s).
    pub v: f64,
    /// u₁ (m/s²), held over the period.
    pub u1: f64,
    /// h (s).
    pub h: f64,
}

impl SpeedSlip {
    /// Gains and rates planned inside `bounds` with [`PLAN_MARGIN`], and headroom `headroom`.
    pub fn planned(bounds: &UncertaintyBounds, headroom: f64) -> Self {
        let g = |i: usize| PLAN_MARGIN * bounds.gamma(i).to_f64();
        SpeedSlip {
            gain: [g(1), g(2)],
            rate: [g(4), g(5)],
            headroom,
        }
    }

    /// The slope ρ of channel `i`'s unit slip over the period starting at `p` with unit slip
    /// `unit` (= P_k, |P_k| ≤ |v_k|), steering toward `target`·v at the period end (see the
    /// module doc for the constraints). A non-positive gain or period gives slope 0 (the
    /// channel is off); non-finite inputs give a slope that leaves the run to the
    /// admissibility check.
    pub fn slope(&self, i: usize, p: PeriodStart, unit: f64, target: f64) -> f64 {
        let (a, r) = (self.gain[i], self.rate[i]);
        if a <= 0.0 || p.h <= 0.0 {
            return 0.0;
        }
        let big_r = r / a;
        let v_end = p.v + p.u1 * p.h;
        let cap = (big_r / (p.u1.abs() + self.headroom)).min(1.0);
        let wanted = (clamp(target, -cap, cap) * v_end - unit) / p.h;
        let amplitude = if p.v * v_end < 0.0 {
            // v vanishes inside the period: P must vanish there too (the shape is held).
            let held = unit * p.u1 / p.v;
            (held, held)
        } else {
            ((-v_end.abs() - unit) / p.h, (v_end.abs() - unit) / p.h)
        };
        let (lo, hi) = (amplitude.0.max(-big_r), amplitude.1.min(big_r));
        if lo <= hi {
            clamp(wanted, lo, hi)
        } else {
            // No admissible slope: keep the rate bound, come as close to |v| as it allows.
            clamp(amplitude.0, -big_r, big_r)
        }
    }
}

/// `x` moved into [lo, hi] (lo ≤ hi); unlike `f64::clamp` it never panics on NaN.
fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    x.max(lo).min(hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slip() -> SpeedSlip {
        SpeedSlip::planned(&UncertaintyBounds::simulation_1(), 0.5)
    }

    /// |P| ≤ |v| on the period (checked on a fine grid) and the rate bound |ρ| ≤ r/a.
    fn admissible(sl: &SpeedSlip, p: PeriodStart, unit: f64, rho: f64) -> bool {
        let big_r = sl.rate[0] / sl.gain[0];
        let inside = (0..=100).all(|j| {
            let tau = p.h * f64::from(j) / 100.0;
            (unit + rho * tau).abs() <= (p.v + p.u1 * tau).abs() * (1.0 + 1e-12) + 1e-15
        });
        inside && rho.abs() <= big_r * (1.0 + 1e-12)
    }

    #[test]
    fn slopes_keep_rate_and_amplitude_on_the_whole_period() {
        let sl = slip();
        for &(v, u1, s, target) in &[
            (7.74, -64.4, 0.0, 1.0),
            (1.5, 0.2, 0.9, 1.0),
            (1.5, -3.0, 0.3, -1.0),
            (0.2, 5.0, -0.5, 1.0),
            (0.31, -48.3, 0.13, 1.0),
            (-0.5, 2.0, 0.2, -1.0),
            // v changes sign inside the period with the shape held.
            (0.001, -2.0, 0.5, 1.0),
        ] {
            let p = PeriodStart { v, u1, h: 1e-3 };
            let unit = s * v;
            let rho = sl.slope(0, p, unit, target);
            assert!(admissible(&sl, p, unit, rho), "{p:?} s={s}: slope {rho}");
        }
    }

    #[test]
    fn the_unit_slip_moves_toward_its_capped_target() {
        let sl = slip();
        let big_r = sl.rate[0] / sl.gain[0];
        // Cruising (u₁ = 0) the cap is 1: P rises toward v at the largest rate, r/a.
        let p = PeriodStart {
            v: 1.5,
            u1: 0.0,
            h: 1e-3,
        };
        assert_eq!(sl.slope(0, p, 0.5 * 1.5, 1.0), big_r);
        // Close to the target it lands on it: P_end = v.
        let rho = sl.slope(0, p, 1.5 - 1e-4, 1.0);
        assert!((1.5 - 1e-4 + rho * 1e-3 - 1.5).abs() < 1e-12, "{rho}");
        // With u₁ = 10 and U = 0.5 the cap is (r/a)/10.5 < 0.9: from s = 0.9 the unit slip
        // falls at the largest rate.
        let hard = PeriodStart { u1: 10.0, ..p };
        assert_eq!(sl.slope(0, hard, 0.9 * 1.5, 1.0), -big_r);
        // A channel with gain 0 is off; NaN inputs do not panic.
        let off = SpeedSlip {
            gain: [0.0, 0.0],
            ..sl
        };
        assert_eq!(off.slope(0, p, 0.0, 1.0), 0.0);
        let _ = sl.slope(0, PeriodStart { v: f64::NAN, ..p }, 0.1, 1.0);
    }

    #[test]
    fn a_deceleration_faster_than_the_rate_bound_keeps_the_rate() {
        // s = 1 at v = 1 under u₁ = −10: |v| falls at 10 m/s², P may fall at r/a = 1.25 only.
        let sl = slip();
        let big_r = sl.rate[0] / sl.gain[0];
        let p = PeriodStart {
            v: 1.0,
            u1: -10.0,
            h: 1e-3,
        };
        assert_eq!(sl.slope(0, p, 1.0, 1.0), -big_r);
        assert!(!admissible(&sl, p, 1.0, -big_r));
    }
}

//! How close a sampled realization comes to the bounds (22)–(25) and the noise bounds: per
//! quantity, the number of samples within [`NEAR_BOUND`] (5 %) of its bound, and the number
//! at [`HALF_BOUND`] (half) of it or beyond.
//!
//! A falsifier that never drives slip, disturbance or noise near their bounds tests little; the
//! first figure says how much of the admissible set's edge a campaign reached, the second how
//! strong its realizations are in bulk (a generator can reach the edge in a few runs and stay
//! weak in all others). It is a float statistic of the
//! generator's reach, computed in round-to-nearest from the bounds rounded to binary64: it
//! certifies nothing (admissibility itself is decided exactly by [`crate::robot::check_admissible`]).

use crate::robot::{Quantity, SlipDisturbance, UncertaintyBounds};

/// A sample is *near* its bound when it lies within this fraction of the bound's magnitude:
/// |q| ≥ 0.95·B for a symmetric bound |q| ≤ B, q ≥ d̄ − 0.05|d̄| or q ≤ d̲ + 0.05|d̲| for a box.
pub const NEAR_BOUND: f64 = 0.05;

/// A sample is at *half* its bound or beyond when |q| ≥ 0.5·B for a symmetric bound |q| ≤ B,
/// q ≥ d̄/2 or q ≤ d̲/2 for a box (d̲ < 0 < d̄ in the paper's boxes).
pub const HALF_BOUND: f64 = 0.5;

/// Per [`Quantity`] (in [`Quantity::ALL`] order), how many of `samples` samples were near
/// their bound, and how many at half of it or beyond.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BoundCoverage {
    /// Samples counted.
    pub samples: u64,
    /// Samples near the bound, per quantity in [`Quantity::ALL`] order.
    pub near: [u64; Quantity::ALL.len()],
    /// Samples at [`HALF_BOUND`] of the bound or beyond, per quantity in [`Quantity::ALL`]
    /// order.
    pub half: [u64; Quantity::ALL.len()],
}

impl BoundCoverage {
    /// Adds the counts of `o` (the counts of disjoint sample sets add).
    pub fn add(&mut self, o: &BoundCoverage) {
        self.samples += o.samples;
        for (a, b) in self.near.iter_mut().zip(o.near) {
            *a += b;
        }
        for (a, b) in self.half.iter_mut().zip(o.half) {
            *a += b;
        }
    }

    /// The near-bound fraction of quantity `q` (`None` when no sample was counted).
    pub fn fraction(&self, q: Quantity) -> Option<f64> {
        let i = Quantity::ALL.iter().position(|x| *x == q)?;
        (self.samples > 0).then(|| self.near[i] as f64 / self.samples as f64)
    }

    /// The at-half-the-bound fraction of quantity `q` (`None` when no sample was counted).
    pub fn half_fraction(&self, q: Quantity) -> Option<f64> {
        let i = Quantity::ALL.iter().position(|x| *x == q)?;
        (self.samples > 0).then(|| self.half[i] as f64 / self.samples as f64)
    }
}

/// The thresholds of one quantity's range [lo, hi]: a value is near its bound when
/// `value >= near_hi || value <= near_lo` and at half of it when
/// `value >= half_hi || value <= half_lo` (the comparisons of [`near`] and [`at_half`], with
/// their threshold expressions evaluated once).
#[derive(Clone, Copy, Debug)]
struct Thresholds {
    near_lo: f64,
    near_hi: f64,
    half_lo: f64,
    half_hi: f64,
}

impl Thresholds {
    #[inline]
    fn of(lo: f64, hi: f64) -> Self {
        Thresholds {
            near_lo: lo + NEAR_BOUND * lo.abs(),
            near_hi: hi - NEAR_BOUND * hi.abs(),
            half_lo: HALF_BOUND * lo,
            half_hi: HALF_BOUND * hi,
        }
    }

    /// (near, at half) of `value`: the same as `near(value, lo, hi)`, `at_half(value, lo, hi)`.
    #[inline]
    fn count(&self, value: f64) -> (bool, bool) {
        (
            value >= self.near_hi || value <= self.near_lo,
            value >= self.half_hi || value <= self.half_lo,
        )
    }
}

/// The thresholds of every quantity, in [`Quantity::ALL`] order, from the bounds rounded to
/// binary64: those of the slip bounds (22) at each sample (they scale with the true speed),
/// the others once.
struct Limits {
    gamma_slip: [f64; 2],
    fixed: [Thresholds; 12],
}

impl Limits {
    fn new(b: &UncertaintyBounds) -> Self {
        let gamma: [f64; 6] = std::array::from_fn(|i| b.gamma(i + 1).to_f64());
        let d: [(f64, f64); 6] =
            std::array::from_fn(|i| (b.d_lower(i + 1).to_f64(), b.d_upper(i + 1).to_f64()));
        let eta: [(f64, f64); 2] =
            std::array::from_fn(|i| (b.eta_lower(i).to_f64(), b.eta_upper(i).to_f64()));
        let fixed = std::array::from_fn(|k| match k {
            0..=3 => Thresholds::of(-gamma[k + 2], gamma[k + 2]),
            4..=9 => Thresholds::of(d[k - 4].0, d[k - 4].1),
            _ => Thresholds::of(eta[k - 10].0, eta[k - 10].1),
        });
        Limits {
            gamma_slip: [gamma[0], gamma[1]],
            fixed,
        }
    }

    /// Adds the sample's (near, at half) counts to `near`, `half` ([`Quantity::ALL`] order).
    #[inline]
    fn tally(&self, s: &SlipDisturbance, speed: f64, eta: [f64; 2], c: &mut BoundCoverage) {
        let slip = [s.v_t, s.v_s];
        let others = [
            s.w_s, s.dv_t, s.dv_s, s.dw_s, s.d_x, s.d_y, s.d_theta, s.dd_x, s.dd_y, s.dd_theta,
            eta[0], eta[1],
        ];
        for (i, (v, g)) in slip.iter().zip(self.gamma_slip).enumerate() {
            let b = g * speed.abs();
            let (n, h) = Thresholds::of(-b, b).count(*v);
            c.near[i] += u64::from(n);
            c.half[i] += u64::from(h);
        }
        let counts = c.near[2..].iter_mut().zip(&mut c.half[2..]);
        for ((near, half), (v, t)) in counts.zip(others.iter().zip(&self.fixed)) {
            let (n, h) = t.count(*v);
            *near += u64::from(n);
            *half += u64::from(h);
        }
    }
}

/// `value` within [`NEAR_BOUND`] of the end `lo` or `hi` of its range (relative to that end's
/// magnitude).
#[cfg(test)]
fn near(value: f64, lo: f64, hi: f64) -> bool {
    value >= hi - NEAR_BOUND * hi.abs() || value <= lo + NEAR_BOUND * lo.abs()
}

/// `value` at [`HALF_BOUND`] of the end `lo` or `hi` of its range or beyond.
#[cfg(test)]
fn at_half(value: f64, lo: f64, hi: f64) -> bool {
    value >= HALF_BOUND * hi || value <= HALF_BOUND * lo
}

/// The coverage of one sampled realization: `slip[i]`, `speed[i]` (the true v) and `noise[i]`
/// at sample i, as [`crate::robot::check_admissible`] takes them. Series of different lengths
/// are counted over the shortest.
pub fn bound_coverage(
    bounds: &UncertaintyBounds,
    slip: &[SlipDisturbance],
    speed: &[f64],
    noise: &[[f64; 2]],
) -> BoundCoverage {
    let lim = Limits::new(bounds);
    let mut c = BoundCoverage::default();
    for ((s, &v), &eta) in slip.iter().zip(speed).zip(noise) {
        c.samples += 1;
        lim.tally(s, v, eta, &mut c);
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn near_counts_the_last_five_percent_of_each_end() {
        assert!(near(0.95, -1.0, 1.0) && near(-0.96, -1.0, 1.0));
        assert!(!near(0.94, -1.0, 1.0) && !near(0.0, -1.0, 1.0));
        // Asymmetric box [−0.2, 0.4]: 0.38 is near 0.4, −0.19 near −0.2, 0.3 near neither.
        assert!(near(0.38, -0.2, 0.4) && near(-0.19, -0.2, 0.4) && !near(0.3, -0.2, 0.4));
        // Half: 0.2 of [−0.2, 0.4] is at half, −0.1 too, 0.19 and −0.09 are not.
        assert!(at_half(0.2, -0.2, 0.4) && at_half(-0.1, -0.2, 0.4));
        assert!(!at_half(0.19, -0.2, 0.4) && !at_half(-0.09, -0.2, 0.4));
    }

    #[test]
    fn thresholds_decide_as_near_and_at_half() {
        let ends = [-3.7, -1.0, -0.2, -0.0, 0.0, 0.4, 1.0, 2.5e-3];
        for (k, lo) in ends.iter().enumerate() {
            for hi in &ends[k..] {
                let t = Thresholds::of(*lo, *hi);
                for i in -400..=400 {
                    let v = f64::from(i) * 0.01 + 1e-3;
                    assert_eq!(t.count(v), (near(v, *lo, *hi), at_half(v, *lo, *hi)));
                }
            }
        }
    }

    #[test]
    fn slip_is_measured_against_gamma_times_the_true_speed() {
        let b = UncertaintyBounds::simulation_1();
        // γ₁ = 0.4: at v = 2, v_t = 0.78 is near 0.8; at v = 3 it is not near 1.2.
        let s = SlipDisturbance {
            v_t: 0.78,
            ..SlipDisturbance::ZERO
        };
        let c = bound_coverage(&b, &[s, s], &[2.0, 3.0], &[[0.1, 0.0], [0.0, 0.0]]);
        assert_eq!(c.samples, 2);
        assert_eq!(c.fraction(Quantity::SlipForward), Some(0.5));
        assert_eq!(c.fraction(Quantity::SlipLateral), Some(0.0));
        // η_x = 0.1 is at its bound in the first sample.
        assert_eq!(c.fraction(Quantity::NoiseX), Some(0.5));
        // 0.78 is more than half of both 0.8 and 1.2.
        assert_eq!(c.half_fraction(Quantity::SlipForward), Some(1.0));
        assert_eq!(c.half_fraction(Quantity::SlipLateral), Some(0.0));
        let mut sum = c;
        sum.add(&c);
        assert_eq!((sum.samples, sum.near[0], sum.half[0]), (4, 2, 4));
        assert_eq!(
            BoundCoverage::default().fraction(Quantity::SlipForward),
            None
        );
    }
}

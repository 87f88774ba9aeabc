//! Simulation of a linear plant against an interval observer: the containment check of the
//! observer issue. The plant is linear and time-invariant, so each period is propagated by its
//! exact discretization (zero-order hold on v_k + Δ_k), no ODE solver:
//!
//! σ_{k+1} = e^{Ah} σ_k + (∫₀ʰ e^{As} ds) B (v_k + Δ_k),   y_k = Cσ_k + η_k.
//!
//! The discretization matrices are the midpoints of rigorous enclosures (error ≲ 1 ulp); the
//! containment tolerance (default 1e−9) absorbs the accumulated floating-point error of the
//! truth, which is what the falsifier's tolerance is for (docs/design.md §7).

use super::rng::SplitMix64;
use crate::exact::{RMat, Rational};
use crate::interval::{sampled_data_matrices, ExpmError, Interval};
use crate::observer::{IntervalObserver, ObserverError, RBox};

/// A discretized LTI plant.
#[derive(Clone, Debug)]
pub struct LinearPlant {
    ad: Vec<Vec<f64>>,
    bd: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>,
    /// Current state σ_k.
    pub state: Vec<f64>,
    next: Vec<f64>,
    uin: Vec<f64>,
}

impl LinearPlant {
    /// Discretizes (A, B, C) at the period h, starting from `sigma0`.
    pub fn new(
        a: &RMat,
        b: &RMat,
        c: &RMat,
        h: &Rational,
        sigma0: &[f64],
    ) -> Result<Self, ExpmError> {
        let m = sampled_data_matrices(a, h)?;
        let n = a.rows();
        let phi: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..n).map(|j| m.phi[(i, j)].mid()).collect())
            .collect();
        let g0: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..n).map(|j| m.gamma0[(i, j)].mid()).collect())
            .collect();
        let bf = b.to_f64_rows();
        let bd = (0..n)
            .map(|i| {
                (0..b.cols())
                    .map(|j| (0..n).map(|k| g0[i][k] * bf[k][j]).sum())
                    .collect()
            })
            .collect();
        Ok(LinearPlant {
            ad: phi,
            bd,
            c: c.to_f64_rows(),
            state: sigma0.to_vec(),
            next: vec![0.0; n],
            uin: vec![0.0; b.cols()],
        })
    }

    /// y = Cσ + η.
    pub fn measure(&self, eta: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = eta[i]
                + self.c[i]
                    .iter()
                    .zip(&self.state)
                    .map(|(a, b)| a * b)
                    .sum::<f64>();
        }
    }

    /// One period with input v and disturbance Δ held constant.
    pub fn step(&mut self, v: &[f64], delta: &[f64]) {
        for ((u, vi), di) in self.uin.iter_mut().zip(v).zip(delta) {
            *u = vi + di;
        }
        for i in 0..self.state.len() {
            self.next[i] = self.ad[i]
                .iter()
                .zip(&self.state)
                .map(|(a, b)| a * b)
                .sum::<f64>()
                + self.bd[i]
                    .iter()
                    .zip(&self.uin)
                    .map(|(a, b)| a * b)
                    .sum::<f64>();
        }
        std::mem::swap(&mut self.state, &mut self.next);
    }
}

/// How a disturbance, noise or input signal evolves inside its box (all realizations are
/// admissible by construction: every value lies in the inward-rounded box).
///
/// Serialized in snake case, as the falsifier's witnesses store it: `{"random_hold":
/// {"max_hold": h}}`, `{"bang_bang": {"high": a, "low": b}}`, `"upper"`, `"lower"`, `"zero"`.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Pattern {
    /// Random values held for a random number of steps (1..=`max_hold`).
    RandomHold {
        /// Longest hold, in steps (≥ 1 for a valid pattern; 0 runs as 1).
        max_hold: u32,
    },
    /// Switch between the two bounds: upper for `high` steps, lower for `low` steps, repeated.
    BangBang {
        /// Steps at the upper bound.
        high: u32,
        /// Steps at the lower bound (`high + low ≥ 1` for a valid pattern; a period of 0 runs
        /// as 1).
        low: u32,
    },
    /// Constant at the upper bound.
    Upper,
    /// Constant at the lower bound (the values of `BangBang { high: 0, low: 1 }`).
    Lower,
    /// Constant at zero (clamped into the box).
    Zero,
}

impl Pattern {
    /// Whether the pattern is well formed: a hold of at least one step, a bang-bang period of
    /// at least one step. [`BoxSignal`] runs any pattern; the falsifier rejects ill-formed ones
    /// read from a witness as inadmissible.
    pub fn is_valid(&self) -> bool {
        match *self {
            Pattern::RandomHold { max_hold } => max_hold >= 1,
            Pattern::BangBang { high, low } => u64::from(high) + u64::from(low) >= 1,
            Pattern::Upper | Pattern::Lower | Pattern::Zero => true,
        }
    }
}

/// A generator of values inside a box following a [`Pattern`].
#[derive(Clone, Debug)]
pub struct BoxSignal {
    lo: Vec<f64>,
    hi: Vec<f64>,
    pattern: Pattern,
    rng: SplitMix64,
    hold: Vec<u32>,
    /// The current value.
    pub value: Vec<f64>,
    k: u64,
}

impl BoxSignal {
    /// A signal inside `bounds` (converted inward to f64 so values never leave the exact box).
    pub fn new(bounds: &RBox, pattern: Pattern, seed: u64) -> Self {
        let lo: Vec<f64> = bounds.lower.iter().map(inward_lo).collect();
        let hi: Vec<f64> = bounds
            .upper
            .iter()
            .zip(&lo)
            .map(|(u, l)| inward_hi(u).max(*l))
            .collect();
        let n = lo.len();
        BoxSignal {
            lo,
            hi,
            pattern,
            rng: SplitMix64::new(seed),
            hold: vec![0; n],
            value: vec![0.0; n],
            k: 0,
        }
    }

    /// Advances one step and returns the new value.
    pub fn advance(&mut self) -> &[f64] {
        let k = self.k;
        self.k += 1;
        for i in 0..self.lo.len() {
            let (lo, hi) = (self.lo[i], self.hi[i]);
            self.value[i] = match &self.pattern {
                Pattern::RandomHold { max_hold } => {
                    if self.hold[i] == 0 {
                        self.hold[i] = 1 + self.rng.below(u64::from(*max_hold).max(1)) as u32;
                        self.value[i] = self.rng.uniform(lo, hi);
                    }
                    self.hold[i] -= 1;
                    self.value[i]
                }
                Pattern::BangBang { high, low } => {
                    // The sum in u64: two u32 step counts cannot overflow it.
                    let period = (u64::from(*high) + u64::from(*low)).max(1);
                    if k % period < u64::from(*high) {
                        hi
                    } else {
                        lo
                    }
                }
                Pattern::Upper => hi,
                Pattern::Lower => lo,
                Pattern::Zero => 0.0f64.clamp(lo, hi),
            };
        }
        &self.value
    }
}

/// The binary64 number nearest to q from above, i.e. ≥ q (inward for a lower bound).
fn inward_lo(q: &Rational) -> f64 {
    crate::interval::from_rational(q).sup()
}

/// The binary64 number ≤ q (inward for an upper bound).
fn inward_hi(q: &Rational) -> f64 {
    crate::interval::from_rational(q).inf()
}

/// Result of a containment run.
#[derive(Clone, Debug, PartialEq)]
pub struct Containment {
    /// Samples checked.
    pub samples: usize,
    /// Samples where some component left its envelope by more than the tolerance.
    pub violations: usize,
    /// Smallest margin min(σ − σ̲, σ̄ − σ) over all samples and components (negative = outside).
    pub worst_margin: f64,
    /// Sample index of the worst margin.
    pub worst_sample: usize,
    /// Component of the worst margin.
    pub worst_component: usize,
}

/// Runs `steps` periods of plant and observer together and checks σ_k ∈ envelope_k at every
/// sample k = 0..=steps. `input(k, y, v)` writes v_k; disturbance and noise come from the
/// signals; `delta_box` is what the observer is told about Δ. The loop allocates nothing.
#[allow(clippy::too_many_arguments)]
pub fn run_containment<O: IntervalObserver>(
    obs: &mut O,
    plant: &mut LinearPlant,
    sigma0_box: &RBox,
    delta_box: &[Interval],
    disturbance: &mut BoxSignal,
    noise: &mut BoxSignal,
    steps: usize,
    mut input: impl FnMut(usize, &[f64], &mut [f64]),
    tol: f64,
) -> Result<Containment, ObserverError> {
    let n = plant.state.len();
    let p = noise.value.len();
    let mut state = obs.init(sigma0_box);
    let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
    let mut y = vec![0.0; p];
    let mut v = vec![0.0; disturbance.value.len()];
    let mut report = Containment {
        samples: 0,
        violations: 0,
        worst_margin: f64::INFINITY,
        worst_sample: 0,
        worst_component: 0,
    };
    for k in 0..=steps {
        obs.sigma_bounds(&state, &mut lo, &mut hi);
        let mut bad = false;
        for i in 0..n {
            let s = plant.state[i];
            let margin = (s - lo[i]).min(hi[i] - s);
            let margin = if margin.is_nan() {
                f64::NEG_INFINITY
            } else {
                margin
            };
            if margin < report.worst_margin {
                report.worst_margin = margin;
                report.worst_sample = k;
                report.worst_component = i;
            }
            bad |= margin < -tol;
        }
        report.samples += 1;
        report.violations += usize::from(bad);
        if k == steps {
            break;
        }
        plant.measure(noise.advance(), &mut y);
        input(k, &y, &mut v);
        obs.step(&mut state, &y, &v, delta_box)?;
        plant.step(&v, disturbance.advance());
    }
    Ok(report)
}

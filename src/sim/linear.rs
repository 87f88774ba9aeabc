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
    /// A (f64, for the sub-period discretizations).
    a: Vec<Vec<f64>>,
    /// B (f64).
    b: Vec<Vec<f64>>,
    /// The sample period h (f64).
    h: f64,
    /// The sub-period discretizations of the split the plant is set to.
    split: Split,
    /// True states at the interior points of the last period (three per period).
    interior: [Vec<f64>; 3],
}

/// A period [t_k, t_k + h) cut at θh, each piece halved: the exact discretizations (f64) of
/// the quarter lengths τ_a = θh/2 and τ_b = (1 − θ)h/2. Δ is `first` on [t_k, t_k + θh) and
/// `second` on [t_k + θh, t_k + h); the interior points are t_k + τ_a, t_k + θh and
/// t_k + θh + τ_b.
#[derive(Clone, Debug)]
struct Split {
    theta: f64,
    first: (Vec<Vec<f64>>, Vec<Vec<f64>>),
    second: (Vec<Vec<f64>>, Vec<Vec<f64>>),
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
        let af = a.to_f64_rows();
        let hf = crate::interval::from_rational(h).mid();
        let split = Split::new(&af, &bf, hf, 0.5);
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
            a: af,
            b: bf,
            h: hf,
            split,
            interior: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
        })
    }

    /// Sets the switch fraction θ ∈ (0, 1) of [`LinearPlant::step_switched`] and of the
    /// interior points (θ = 1/2 after [`LinearPlant::new`]). A θ outside (0, 1) is refused.
    pub fn set_switch(&mut self, theta: f64) -> Result<(), SwitchError> {
        if !(theta > 0.0 && theta < 1.0) {
            return Err(SwitchError { theta });
        }
        if theta != self.split.theta {
            self.split = Split::new(&self.a, &self.b, self.h, theta);
        }
        Ok(())
    }

    /// The true states at the three interior points of the last period (see
    /// [`LinearPlant::step_switched`]; after [`LinearPlant::step`] they are those of Δ held).
    pub fn interior(&self) -> &[Vec<f64>; 3] {
        &self.interior
    }

    /// One period with input v held, Δ = `first` on [t_k, t_k + θh) and `second` on
    /// [t_k + θh, t_k + h): four exact sub-period discretizations (f64) in sequence, recording
    /// the states at the interior points t_k + θh/2, t_k + θh, t_k + θh + (1 − θ)h/2.
    pub fn step_switched(&mut self, v: &[f64], first: &[f64], second: &[f64]) {
        for q in 0..4 {
            let (ad, bd) = if q < 2 {
                (&self.split.first.0, &self.split.first.1)
            } else {
                (&self.split.second.0, &self.split.second.1)
            };
            let d = if q < 2 { first } else { second };
            for ((u, vi), di) in self.uin.iter_mut().zip(v).zip(d) {
                *u = vi + di;
            }
            affine(ad, bd, &self.state, &self.uin, &mut self.next);
            std::mem::swap(&mut self.state, &mut self.next);
            if q < 3 {
                self.interior[q].copy_from_slice(&self.state);
            }
        }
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

    /// One period with input v and disturbance Δ held constant (the one-period exact
    /// discretization; the interior points are propagated alongside with the split's
    /// sub-period matrices, from σ_k, and do not feed back into σ_{k+1}).
    pub fn step(&mut self, v: &[f64], delta: &[f64]) {
        for ((u, vi), di) in self.uin.iter_mut().zip(v).zip(delta) {
            *u = vi + di;
        }
        for q in 0..3 {
            let (ad, bd) = if q < 2 {
                (&self.split.first.0, &self.split.first.1)
            } else {
                (&self.split.second.0, &self.split.second.1)
            };
            let src = if q == 0 {
                &self.state
            } else {
                &self.interior[q - 1]
            };
            affine(ad, bd, src, &self.uin, &mut self.next);
            self.interior[q].copy_from_slice(&self.next);
        }
        affine(&self.ad, &self.bd, &self.state, &self.uin, &mut self.next);
        std::mem::swap(&mut self.state, &mut self.next);
    }
}

/// A θ outside (0, 1).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("switch fraction {theta} is not in (0, 1)")]
pub struct SwitchError {
    /// The refused fraction.
    pub theta: f64,
}

/// `out = ad·x + bd·u`.
fn affine(ad: &[Vec<f64>], bd: &[Vec<f64>], x: &[f64], u: &[f64], out: &mut [f64]) {
    for (i, o) in out.iter_mut().enumerate() {
        *o = ad[i].iter().zip(x).map(|(a, b)| a * b).sum::<f64>()
            + bd[i].iter().zip(u).map(|(a, b)| a * b).sum::<f64>();
    }
}

impl Split {
    fn new(a: &[Vec<f64>], b: &[Vec<f64>], h: f64, theta: f64) -> Self {
        Split {
            theta,
            first: discretize_f64(a, b, 0.5 * theta * h),
            second: discretize_f64(a, b, 0.5 * (1.0 - theta) * h),
        }
    }
}

/// (e^{Aτ}, ∫₀^τ e^{As} ds B) in f64: the exponential of the augmented matrix [[A, B], [0, 0]]·τ
/// by scaling and squaring of its Taylor series (degree 18, scaled to norm ≤ 1/2). A truth for
/// the falsifier, not a certified value: its rounding is what the containment tolerance absorbs.
fn discretize_f64(a: &[Vec<f64>], b: &[Vec<f64>], tau: f64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let n = a.len();
    let m = b.first().map_or(0, Vec::len);
    let d = n + m;
    let mut x = vec![vec![0.0; d]; d];
    for i in 0..n {
        for j in 0..n {
            x[i][j] = a[i][j] * tau;
        }
        for j in 0..m {
            x[i][n + j] = b[i][j] * tau;
        }
    }
    let norm = x
        .iter()
        .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut squarings = 0;
    let mut scale = 1.0;
    while norm * scale > 0.5 {
        scale *= 0.5;
        squarings += 1;
    }
    x.iter_mut().flatten().for_each(|v| *v *= scale);
    let mul = |p: &[Vec<f64>], q: &[Vec<f64>]| -> Vec<Vec<f64>> {
        (0..d)
            .map(|i| {
                (0..d)
                    .map(|j| (0..d).map(|k| p[i][k] * q[k][j]).sum())
                    .collect()
            })
            .collect()
    };
    // Horner: e^X ≈ I + X(I + X/2(I + X/3(…))).
    let identity: Vec<Vec<f64>> = (0..d)
        .map(|i| (0..d).map(|j| f64::from(u8::from(i == j))).collect())
        .collect();
    let mut e = identity.clone();
    for k in (1..=18).rev() {
        let xe = mul(&x, &e);
        for i in 0..d {
            for j in 0..d {
                e[i][j] = identity[i][j] + xe[i][j] / f64::from(k);
            }
        }
    }
    for _ in 0..squarings {
        e = mul(&e, &e);
    }
    let ad = (0..n).map(|i| e[i][..n].to_vec()).collect();
    let bd = (0..n).map(|i| e[i][n..].to_vec()).collect();
    (ad, bd)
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
    /// Periods whose interior points were checked against the observer's period box (zero
    /// when the observer claims none, e.g. the paper's modes).
    pub between_checked: usize,
    /// Checked periods where an interior point left the period box by more than the tolerance.
    pub between_violations: usize,
    /// Smallest margin of the interior points to the period box (+∞ when none was checked).
    pub between_margin: f64,
}

/// The disturbance of a containment run: `first` on [t_k, t_k + θh) and, when `second` is
/// given, `second` on [t_k + θh, t_k + h) (θ is the plant's, [`LinearPlant::set_switch`]);
/// without `second`, Δ is `first` held over the whole period.
pub struct Disturbance<'a> {
    /// Δ over the period, or over its first part.
    pub first: &'a mut BoxSignal,
    /// Δ over the second part of the period (intra-period switching).
    pub second: Option<&'a mut BoxSignal>,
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
    input: impl FnMut(usize, &[f64], &mut [f64]),
    tol: f64,
) -> Result<Containment, ObserverError> {
    let dist = Disturbance {
        first: disturbance,
        second: None,
    };
    run_containment_switched(
        obs, plant, sigma0_box, delta_box, dist, noise, steps, input, tol,
    )
}

/// [`run_containment`] with a possibly switching disturbance ([`Disturbance`]), and, when the
/// observer claims a period box ([`IntervalObserver::period_box`]), the check of the true
/// state at the three interior points of every period ([`LinearPlant::interior`]) against it.
#[allow(clippy::too_many_arguments)]
pub fn run_containment_switched<O: IntervalObserver>(
    obs: &mut O,
    plant: &mut LinearPlant,
    sigma0_box: &RBox,
    delta_box: &[Interval],
    mut dist: Disturbance<'_>,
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
    let mut v = vec![0.0; dist.first.value.len()];
    let mut report = Containment {
        samples: 0,
        violations: 0,
        worst_margin: f64::INFINITY,
        worst_sample: 0,
        worst_component: 0,
        between_checked: 0,
        between_violations: 0,
        between_margin: f64::INFINITY,
    };
    for k in 0..=steps {
        obs.sigma_bounds(&state, &mut lo, &mut hi);
        check_sample(&mut report, k, &plant.state, &lo, &hi, tol);
        if k == steps {
            break;
        }
        plant.measure(noise.advance(), &mut y);
        input(k, &y, &mut v);
        obs.step(&mut state, &y, &v, delta_box)?;
        let first = dist.first.advance();
        match dist.second.as_mut() {
            Some(second) => plant.step_switched(&v, first, second.advance()),
            None => plant.step(&v, first),
        }
        if obs.period_box(&state, &mut lo, &mut hi) {
            check_between(&mut report, plant.interior(), &lo, &hi, tol);
        }
    }
    Ok(report)
}

/// min(s − lo, hi − s) over the components, −∞ for a NaN.
fn margin_of(i: usize, s: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
    let m = (s[i] - lo[i]).min(hi[i] - s[i]);
    if m.is_nan() {
        f64::NEG_INFINITY
    } else {
        m
    }
}

/// Records the sample check of σ_k against its envelope.
fn check_sample(r: &mut Containment, k: usize, s: &[f64], lo: &[f64], hi: &[f64], tol: f64) {
    let mut bad = false;
    for i in 0..s.len() {
        let margin = margin_of(i, s, lo, hi);
        if margin < r.worst_margin {
            r.worst_margin = margin;
            r.worst_sample = k;
            r.worst_component = i;
        }
        bad |= margin < -tol;
    }
    r.samples += 1;
    r.violations += usize::from(bad);
}

/// Records the check of a period's interior points against its period box.
fn check_between(r: &mut Containment, pts: &[Vec<f64>; 3], lo: &[f64], hi: &[f64], tol: f64) {
    let mut bad = false;
    for s in pts {
        for i in 0..s.len() {
            let margin = margin_of(i, s, lo, hi);
            r.between_margin = r.between_margin.min(margin);
            bad |= margin < -tol;
        }
    }
    r.between_checked += 1;
    r.between_violations += usize::from(bad);
}

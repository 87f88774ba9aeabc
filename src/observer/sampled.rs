//! The interval observer of one LTI plant (any n, m, p): the certified sampled-data observer
//! and, as parameters of the same type, the paper's versions for comparison (paper (30)–(34),
//! errata E1, E2, E12).
//!
//! One type, [`Observer`], runs the one step of [`super::kernel`] with the [`Formulas`] it was
//! built with:
//!
//! - [`Formulas::CERTIFIED`]: in the coordinates Z = Gσ with E = G(A − LC)G⁻¹ Metzler, the
//!   sampled-data step with the exact discretisation and the inter-sample rate term. If Z(t_k)
//!   is in the box, Δ(t) ∈ [Δ]_k on the period and η_k ∈ [η], the new box contains
//!   Z(t_k + h) (`proofs/observer.md`). Outward rounding throughout; the hot loop
//!   [`Observer::step`] allocates nothing. It runs in the fast outward arithmetic (`Ends`,
//!   `proofs/fast-kernel.md`) and falls back to inari when an input or result is not finite;
//!   [`Observer::step_inari`] is the same step in inari, the reference.
//! - [`Formulas::PAPER_NOISE`]: the same step with only the noise term as printed (E2).
//! - [`Formulas::PAPER`]: (32)–(33) as printed, integrated in continuous time (E2, E12).
//!
//! Only the certified formulas give enclosures ([`Observer::is_certified`]).

use super::kernel::{
    sampled_step, sigma_bounds, sign_split_bounds, Compiled, Integration, NoiseTerm, PaperRk4,
    StepEnd, Workspace,
};
use super::spec::RBox;
use super::transform::{Transform, TransformError};
use crate::exact::{RMat, Rational};
use crate::interval::{from_rational, Ends, IMat, Interval, NearestEnds};
use thiserror::Error;

use super::kernel::Formulas;

/// Why an observer could not be built or stepped.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum ObserverError {
    /// Inconsistent dimensions.
    #[error("dimension mismatch: {0}")]
    Dimension(String),
    /// G is singular or a matrix has the wrong shape.
    #[error("transform: {0}")]
    Transform(#[from] TransformError),
    /// E is not certified Metzler (the sampled-data inclusion needs e^{Et} ≥ 0).
    #[error("E is not certified Metzler; the observer would not be sound")]
    NotMetzler,
    /// Matrix-exponential enclosure failed.
    #[error("enclosure of e^(Eh) failed: {0}")]
    Expm(String),
    /// An enclosed matrix has an unbounded entry, so the step cannot be compiled.
    #[error("an enclosed matrix of the step has an unbounded entry")]
    Unbounded,
    /// No a-priori enclosure over the step could be verified (step too long for the dynamics).
    #[error("no a-priori enclosure of the state over one step could be verified")]
    NoAprioriEnclosure,
    /// The error-hull observer refused a step ([`super::hull::HullStepError`]).
    #[error("error-hull observer: {0}")]
    Hull(super::hull::HullStepError),
    /// The error hull of a gain could not be certified (A − LC not Hurwitz, or its sampled
    /// error recursion too slow to contract within the lag budget).
    #[error("the error hull of {what} could not be certified (is A − LC Hurwitz for this gain?): {error}")]
    HullNotCertified {
        /// Which observer (e.g. "axis x").
        what: String,
        /// The hull's own reason.
        error: String,
    },
}

/// The observer's state: the bounds [Z̲_k,i, Z̄_k,i] of each coordinate i. For the certified
/// formulas they are the ends of an enclosure of Z(t_k) (lo ≤ hi); the paper's bounds may cross.
#[derive(Clone, Debug, PartialEq)]
pub struct ObserverState {
    /// [lower, upper] per coordinate (length n).
    pub z: Vec<[f64; 2]>,
}

impl ObserverState {
    /// The Z box as intervals (`ENTIRE` for a coordinate whose bounds cross).
    pub fn z_box(&self) -> Vec<Interval> {
        self.z
            .iter()
            .map(|&[l, h]| Interval::try_from((l, h)).unwrap_or(Interval::ENTIRE))
            .collect()
    }
}

/// Exact inputs of an observer (for building one outside a spec, e.g. per robot axis).
#[derive(Clone, Debug)]
pub struct ObserverMatrices<'a> {
    /// A (n×n).
    pub a: &'a RMat,
    /// B (n×m).
    pub b: &'a RMat,
    /// C (p×n).
    pub c: &'a RMat,
    /// L (n×p).
    pub l: &'a RMat,
    /// G (n×n); for the certified formulas E = G(A−LC)G⁻¹ must be Metzler.
    pub g: &'a RMat,
    /// Sample period h > 0.
    pub h: &'a Rational,
    /// Noise box [η̲, η̄] (length p).
    pub noise: &'a RBox,
}

/// How each step of an [`Observer`] is computed.
#[derive(Clone, Debug)]
enum Stepper {
    /// The sampled-data step in the fast arithmetic, inari as the fallback.
    Sampled(Box<Sampled>),
    /// The paper's continuous-time bound dynamics.
    PaperRk4(Box<PaperRk4>),
}

/// The compiled sampled-data step and its buffers in each arithmetic. `nearest` replaces the
/// fast outward arithmetic by round-to-nearest ([`Observer::with_nearest_rounding`]).
#[derive(Clone, Debug)]
struct Sampled {
    compiled: Compiled,
    fast: Workspace<Ends>,
    inari: Workspace<Interval>,
    nearest: Option<Workspace<NearestEnds>>,
}

/// An interval observer for one LTI plant; see the module docs.
#[derive(Clone, Debug)]
pub struct Observer {
    n: usize,
    m: usize,
    p: usize,
    formulas: Formulas,
    transform: Transform,
    stepper: Stepper,
    /// G and R in binary64, for the paper's sign-split initial box and output map.
    g_f64: Vec<Vec<f64>>,
    r_f64: Vec<Vec<f64>>,
    /// R enclosed (the inari output map, for n > 8 or unbounded ends).
    r_iv: IMat,
}

impl Observer {
    /// The certified observer ([`Formulas::CERTIFIED`]); fails unless E is exactly Metzler.
    pub fn certified(mx: &ObserverMatrices<'_>) -> Result<Self, ObserverError> {
        Self::new(mx, Formulas::CERTIFIED)
    }

    /// An observer with the given formulas. The certified formulas need E = G(A − LC)G⁻¹
    /// exactly Metzler ([`ObserverError::NotMetzler`] otherwise).
    pub fn new(mx: &ObserverMatrices<'_>, formulas: Formulas) -> Result<Self, ObserverError> {
        let t = Transform::derive(mx.a, mx.b, mx.c, mx.l, mx.g)?;
        let (n, m, p) = (t.n(), t.m(), t.p());
        if mx.noise.len() != p {
            return Err(ObserverError::Dimension(format!(
                "noise box has {} entries, p = {p}",
                mx.noise.len()
            )));
        }
        if formulas.is_certified() {
            let metz =
                crate::exact::metzler(&t.e).map_err(|e| ObserverError::Dimension(e.to_string()))?;
            if !metz.is_certified() {
                return Err(ObserverError::NotMetzler);
            }
        }
        let stepper = match formulas.integration {
            Integration::SampledData => {
                let compiled = Compiled::new(&t, mx.h, mx.noise)?;
                Stepper::Sampled(Box::new(Sampled {
                    fast: Workspace::new(&compiled),
                    inari: Workspace::new(&compiled),
                    nearest: None,
                    compiled,
                }))
            }
            Integration::PaperRk4 => {
                Stepper::PaperRk4(Box::new(PaperRk4::new(&t, mx.h.to_f64(), mx.noise)))
            }
        };
        Ok(Observer {
            n,
            m,
            p,
            formulas,
            g_f64: t.g.to_f64_rows(),
            r_f64: t.r.to_f64_rows(),
            r_iv: IMat::from_exact(&t.r),
            transform: t,
            stepper,
        })
    }

    /// The same observer with the fast kernel in plain round-to-nearest arithmetic: the
    /// formulas of [`Observer::step`] without outward rounding. **Its boxes are not
    /// enclosures**; it exists to measure what rigor costs (the `plain f64` benchmark).
    pub fn with_nearest_rounding(mut self) -> Self {
        if let Stepper::Sampled(sd) = &mut self.stepper {
            sd.nearest = Some(Workspace::new(&sd.compiled));
        }
        self
    }

    /// The formulas this observer applies.
    pub fn formulas(&self) -> Formulas {
        self.formulas
    }

    /// Its boxes are enclosures: certified formulas in outward-rounded arithmetic.
    pub fn is_certified(&self) -> bool {
        self.formulas.is_certified()
            && !matches!(&self.stepper, Stepper::Sampled(sd) if sd.nearest.is_some())
    }

    /// The exact matrices it was built from.
    pub fn transform(&self) -> &Transform {
        &self.transform
    }

    /// State dimension n.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The initial state. Certified formulas: the box G·[σ(0)] (outward), containing
    /// Z(0) = Gσ(0) for every σ(0) in the box. The paper's: G⁺σ̲ − G⁻σ̄, G⁺σ̄ − G⁻σ̲ in binary64
    /// (32).
    pub fn initial_state(&self, sigma0: &RBox) -> ObserverState {
        if self.formulas.noise == NoiseTerm::AsPrinted {
            let lo0: Vec<f64> = sigma0.lower.iter().map(|q| q.to_f64()).collect();
            let hi0: Vec<f64> = sigma0.upper.iter().map(|q| q.to_f64()).collect();
            let (mut lo, mut hi) = (vec![0.0; self.n], vec![0.0; self.n]);
            let s0: Vec<[f64; 2]> = lo0.iter().zip(&hi0).map(|(l, h)| [*l, *h]).collect();
            sign_split_bounds(&self.g_f64, &s0, &mut lo, &mut hi);
            return ObserverState {
                z: lo.iter().zip(&hi).map(|(l, h)| [*l, *h]).collect(),
            };
        }
        let s: Vec<Interval> = sigma0
            .lower
            .iter()
            .zip(&sigma0.upper)
            .map(|(l, u)| from_rational(l).convex_hull(from_rational(u)))
            .collect();
        let z = IMat::from_exact(&self.transform.g).mul_vec(&s);
        ObserverState {
            z: z.iter().map(|x| [x.inf(), x.sup()]).collect(),
        }
    }

    /// The σ envelope [R⁺Z̲ − R⁻Z̄, R⁺Z̄ − R⁻Z̲] (erratum E1), written into `out` (length n).
    /// For the certified formulas it contains σ(t_k) whenever the state's Z box contains
    /// Z(t_k).
    /// No allocation for n ≤ 8.
    pub fn sigma_envelope(&self, state: &ObserverState, out: &mut [Interval]) {
        const SMALL: usize = 8;
        let (mut lo_s, mut hi_s) = ([0.0; SMALL], [0.0; SMALL]);
        let (mut lo_v, mut hi_v) = (Vec::new(), Vec::new());
        let (lo, hi) = if self.n <= SMALL {
            (&mut lo_s[..self.n], &mut hi_s[..self.n])
        } else {
            lo_v.resize(self.n, 0.0);
            hi_v.resize(self.n, 0.0);
            (&mut lo_v[..], &mut hi_v[..])
        };
        self.bounds(state, lo, hi);
        for ((o, l), h) in out.iter_mut().zip(lo.iter()).zip(hi.iter()) {
            *o = Interval::try_from((*l, *h)).unwrap_or(Interval::ENTIRE);
        }
    }

    /// Lower and upper σ bounds (for the certified formulas outward-rounded ends of the
    /// envelope of [`Observer::sigma_envelope`]). No allocation for n ≤ 8.
    fn bounds(&self, state: &ObserverState, lo: &mut [f64], hi: &mut [f64]) {
        let z = &state.z[..];
        let sd = match &self.stepper {
            Stepper::Sampled(sd) if self.formulas.noise == NoiseTerm::Sound => sd,
            _ => return sign_split_bounds(&self.r_f64, z, lo, hi),
        };
        let done = match sd.nearest {
            Some(_) => sigma_bounds::<NearestEnds>(&sd.compiled, z, lo, hi),
            None => sigma_bounds::<Ends>(&sd.compiled, z, lo, hi),
        };
        if !done {
            let zb = state.z_box();
            for i in 0..self.n {
                let x = self
                    .r_iv
                    .row(i)
                    .iter()
                    .zip(&zb)
                    .fold(crate::interval::point(0.0), |acc, (a, b)| acc + *a * *b);
                lo[i] = x.inf();
                hi[i] = x.sup();
            }
        }
    }

    fn check_shapes(&self, state: &ObserverState, y: &[f64], v: &[f64], delta: &[Interval]) {
        assert!(
            y.len() == self.p
                && v.len() == self.m
                && delta.len() == self.m
                && state.z.len() == self.n,
            "Observer::step: shape"
        );
    }

    /// One period: from the bounds at t_k to the bounds at t_k + h, given the measurement `y`
    /// (p), the held input `v` (m) and the disturbance enclosure `delta` (m) valid on the
    /// period. No allocation. Certified formulas: if Z(t_k) is in the box, Δ(t) ∈ `delta` on
    /// the period and η_k is in the noise box, the new box contains Z(t_k + h).
    pub fn step(
        &mut self,
        state: &mut ObserverState,
        y: &[f64],
        v: &[f64],
        delta: &[Interval],
    ) -> Result<(), ObserverError> {
        match self.step_in(false, state, (y, v, delta)) {
            StepEnd::Done => Ok(()),
            StepEnd::Fallback | StepEnd::NoApriori => self.step_inari(state, y, v, delta),
        }
    }

    /// The same step entirely in inari's tightest outward rounding: the reference the fast
    /// arithmetic of [`Observer::step`] is checked against (`proofs/fast-kernel.md`), and its
    /// fallback when an input or result is not finite. Same guarantee, several times slower.
    /// The paper's continuous-time formulas have no inari version; they run as in `step`.
    pub fn step_inari(
        &mut self,
        state: &mut ObserverState,
        y: &[f64],
        v: &[f64],
        delta: &[Interval],
    ) -> Result<(), ObserverError> {
        match self.step_in(true, state, (y, v, delta)) {
            StepEnd::Done => Ok(()),
            StepEnd::Fallback | StepEnd::NoApriori => Err(ObserverError::NoAprioriEnclosure),
        }
    }

    /// One step in inari (`inari`) or in the observer's fast arithmetic (outward `Ends`, or
    /// round-to-nearest after [`Observer::with_nearest_rounding`]).
    #[inline(always)]
    fn step_in(
        &mut self,
        inari: bool,
        state: &mut ObserverState,
        (y, v, delta): (&[f64], &[f64], &[Interval]),
    ) -> StepEnd {
        self.check_shapes(state, y, v, delta);
        let (f, z, input) = (self.formulas, &mut state.z[..], (y, v, delta));
        match &mut self.stepper {
            Stepper::PaperRk4(rk4) => {
                rk4.step(z, input);
                StepEnd::Done
            }
            Stepper::Sampled(sd) => match (inari, &mut sd.nearest) {
                (true, _) => sampled_step::<Interval>(&sd.compiled, f, &mut sd.inari, z, input),
                (false, Some(ws)) => sampled_step::<NearestEnds>(&sd.compiled, f, ws, z, input),
                (false, None) => sampled_step::<Ends>(&sd.compiled, f, &mut sd.fast, z, input),
            },
        }
    }

    /// Convenience: runs the observer over whole sequences (measurements `ys[k]` (p each),
    /// held inputs `vs[k]` (m each), disturbance boxes `deltas[k]` (m each)) from the σ(0)
    /// box and returns the σ envelope at every sample t₀, …, t_K (K = `ys.len()`). Allocates
    /// the output; the embedded, allocation-free form is [`Observer::step`].
    pub fn run(
        &mut self,
        sigma0: &RBox,
        ys: &[Vec<f64>],
        vs: &[Vec<f64>],
        deltas: &[Vec<Interval>],
    ) -> Result<Vec<Vec<Interval>>, ObserverError> {
        if vs.len() != ys.len() || deltas.len() != ys.len() {
            return Err(ObserverError::Dimension(format!(
                "{} measurements, {} inputs, {} disturbance boxes",
                ys.len(),
                vs.len(),
                deltas.len()
            )));
        }
        let mut state = self.initial_state(sigma0);
        let mut out = Vec::with_capacity(ys.len() + 1);
        let mut env = vec![Interval::ENTIRE; self.n];
        self.sigma_envelope(&state, &mut env);
        out.push(env.clone());
        for ((y, v), d) in ys.iter().zip(vs).zip(deltas) {
            if y.len() != self.p || v.len() != self.m || d.len() != self.m {
                return Err(ObserverError::Dimension(
                    "a sample has the wrong length".into(),
                ));
            }
            self.step(&mut state, y, v, d)?;
            self.sigma_envelope(&state, &mut env);
            out.push(env.clone());
        }
        Ok(out)
    }
}

impl super::IntervalObserver for Observer {
    type State = ObserverState;

    fn init(&self, sigma0: &RBox) -> ObserverState {
        self.initial_state(sigma0)
    }

    fn step(
        &mut self,
        state: &mut ObserverState,
        y: &[f64],
        v: &[f64],
        delta: &[Interval],
    ) -> Result<(), ObserverError> {
        Observer::step(self, state, y, v, delta)
    }

    fn sigma_bounds(&self, state: &ObserverState, lo: &mut [f64], hi: &mut [f64]) {
        self.bounds(state, lo, hi);
    }
}

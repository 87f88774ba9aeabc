//! The tightest certified envelope gtrack produces: the error-hull envelope of the gain
//! ([`HullObserver`], `proofs/error-hull.md`) intersected with the Metzler envelope of the same
//! gain when a cooperative transform exists ([`Observer`] with [`super::Formulas::CERTIFIED`],
//! `proofs/observer.md`).
//!
//! Both are enclosures of σ(t_k) under the same assumptions (σ(0) in its box, Δ(t) in the
//! period's box, η_k in the noise box), so their intersection is one too. An empty
//! intersection is therefore a contradiction of the assumptions (a fault, a wrong model or a
//! measurement outside its noise box): it is reported ([`TightObserver::consistent`]), and the
//! envelope returned is then the error hull's alone, never an empty or silently shrunk box.
//! The two observers run side by side and are not fed back into each other.

use super::hull::{HullObserver, HullState, HullStepError};
use super::spec::RBox;
use super::{IntervalObserver, Observer, ObserverError, ObserverState};
use crate::interval::Interval;

/// The error hull, and the Metzler observer when the gain has a cooperative transform.
#[derive(Clone, Debug)]
pub struct TightObserver {
    hull: HullObserver,
    metzler: Option<Observer>,
}

/// The state of a [`TightObserver`].
#[derive(Clone, Debug, PartialEq)]
pub struct TightState {
    /// The error hull's state (σ̂_k, the half-width, the box over the last period).
    pub hull: HullState,
    /// The Metzler observer's Z bounds, when it runs.
    pub metzler: Option<ObserverState>,
}

impl TightObserver {
    /// The pair; `metzler` must be a certified observer of the same plant and gain (it is
    /// rejected otherwise: the intersection of a non-enclosure proves nothing).
    pub fn new(hull: HullObserver, metzler: Option<Observer>) -> Result<Self, ObserverError> {
        if metzler.as_ref().is_some_and(|m| !m.is_certified()) {
            return Err(ObserverError::Dimension(
                "the Metzler observer of a tight envelope must be certified".into(),
            ));
        }
        Ok(TightObserver { hull, metzler })
    }

    /// The error-hull part.
    pub fn hull(&self) -> &HullObserver {
        &self.hull
    }

    /// Whether the Metzler envelope takes part.
    pub fn has_metzler(&self) -> bool {
        self.metzler.is_some()
    }

    /// The state at t = 0 from the σ(0) box.
    pub fn initial_state(&self, sigma0: &RBox) -> TightState {
        TightState {
            hull: self.hull.initial_state(sigma0),
            metzler: self.metzler.as_ref().map(|m| m.initial_state(sigma0)),
        }
    }

    /// One period for both envelopes (no allocation). An error of either leaves the hull's
    /// state as its own step leaves it.
    pub fn step(
        &mut self,
        state: &mut TightState,
        y: &[f64],
        v: &[f64],
        delta: &[Interval],
    ) -> Result<(), ObserverError> {
        self.hull
            .step(&mut state.hull, y, v, delta)
            .map_err(ObserverError::Hull)?;
        if let (Some(m), Some(s)) = (self.metzler.as_mut(), state.metzler.as_mut()) {
            m.step(s, y, v, delta)?;
        }
        Ok(())
    }

    /// The envelope ends: the hull's, intersected with the Metzler envelope's when that runs
    /// and the intersection is not empty (`lo`, `hi` of length n; n ≤ 8 allocates nothing).
    pub fn bounds(&self, state: &TightState, lo: &mut [f64], hi: &mut [f64]) {
        self.hull.sigma_bounds(&state.hull, lo, hi);
        let (Some(m), Some(s)) = (self.metzler.as_ref(), state.metzler.as_ref()) else {
            return;
        };
        const SMALL: usize = 8;
        let n = lo.len();
        let (mut ml, mut mh) = ([0.0; SMALL], [0.0; SMALL]);
        let (mut vl, mut vh) = (Vec::new(), Vec::new());
        let (mlo, mhi) = if n <= SMALL {
            (&mut ml[..n], &mut mh[..n])
        } else {
            vl.resize(n, 0.0);
            vh.resize(n, 0.0);
            (&mut vl[..], &mut vh[..])
        };
        m.sigma_bounds(s, mlo, mhi);
        let meets = (0..n).all(|i| lo[i].max(mlo[i]) <= hi[i].min(mhi[i]));
        if meets {
            for i in 0..n {
                lo[i] = lo[i].max(mlo[i]);
                hi[i] = hi[i].min(mhi[i]);
            }
        }
    }

    /// `false` when the two envelopes do not meet or the measurement `y` is outside
    /// C·(envelope) + [η] (checked in the interval layer): the data contradict the bounds.
    pub fn consistent(&self, state: &TightState, y: Option<&[f64]>) -> bool {
        let n = self.hull.design().n();
        let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
        self.hull.sigma_bounds(&state.hull, &mut lo, &mut hi);
        if let (Some(m), Some(s)) = (self.metzler.as_ref(), state.metzler.as_ref()) {
            let (mut ml, mut mh) = (vec![0.0; n], vec![0.0; n]);
            m.sigma_bounds(s, &mut ml, &mut mh);
            if (0..n).any(|i| lo[i].max(ml[i]) > hi[i].min(mh[i])) {
                return false;
            }
        }
        match y {
            Some(y) => !matches!(
                self.hull.check_measurement(&state.hull, y),
                Err(HullStepError::Inconsistent { .. })
            ),
            None => true,
        }
    }

    /// A box containing σ(t) for every t in the last period (the error hull's period box).
    pub fn period_enclosure<'a>(&self, state: &'a TightState) -> &'a [Interval] {
        state.hull.period_enclosure()
    }
}

impl IntervalObserver for TightObserver {
    type State = TightState;

    fn init(&self, sigma0: &RBox) -> TightState {
        self.initial_state(sigma0)
    }

    fn step(
        &mut self,
        state: &mut TightState,
        y: &[f64],
        v: &[f64],
        delta: &[Interval],
    ) -> Result<(), ObserverError> {
        TightObserver::step(self, state, y, v, delta)
    }

    fn sigma_bounds(&self, state: &TightState, lo: &mut [f64], hi: &mut [f64]) {
        self.bounds(state, lo, hi);
    }

    /// The error hull's period box ([`TightObserver::period_enclosure`]); `false` before the
    /// first step (an empty box) or on a length mismatch.
    fn period_box(&self, state: &TightState, lo: &mut [f64], hi: &mut [f64]) -> bool {
        let b = self.period_enclosure(state);
        if b.len() != lo.len() || b.len() != hi.len() || b.iter().any(|i| i.is_empty()) {
            return false;
        }
        for (k, i) in b.iter().enumerate() {
            lo[k] = i.inf();
            hi[k] = i.sup();
        }
        true
    }
}

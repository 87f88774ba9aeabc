//! The two per-axis observers of a closed-loop run: the tight certified envelope (the error
//! hull ∩ the Metzler envelope, [`TightObserver`]) in certified mode, the paper's formulas
//! ([`Observer`] with [`crate::observer::Formulas::PAPER`] or `PAPER_NOISE`) otherwise.
//!
//! The error hull of an axis is certified once per (plant, gain, period, noise box, σ(0) box)
//! and shared: certifying it takes milliseconds, a run should not.

use super::closed_loop::{Mode, Scenario};
use crate::exact::{RMat, Rational};
use crate::interval::Interval;
use crate::observer::hull::{
    certify_hull, DeltaMode, HullDesign, HullObserver, HullSettings, HullSpec,
};
use crate::observer::{
    IntervalObserver, Observer, ObserverError, ObserverMatrices, RBox, TightObserver,
};
use std::sync::{Arc, Mutex};

/// The per-axis plant the observers see: σ = [position, velocity], A = [[0, 1], [0, 0]],
/// B = [0, 1]ᵀ, C = [1, 0] ((26)–(27)).
pub(crate) fn double_integrator() -> (RMat, RMat, RMat) {
    let one = || Rational::from(1);
    let a = RMat::from_rows(vec![vec![Rational::new(), one()], vec![Rational::new(); 2]]);
    let b = RMat::column(vec![Rational::new(), one()]);
    let c = RMat::from_rows(vec![vec![one(), Rational::new()]]);
    (a.expect("two rows of two entries"), b, c.expect("one row"))
}

/// An observer the closed loop can run on each axis.
pub(crate) trait AxisObserver: IntervalObserver + Sized {
    /// The observer of `axis` (0 = x, 1 = y) for the scenario and mode; `nearest` asks for the
    /// round-to-nearest benchmark twin where there is one.
    fn build(s: &Scenario, mode: Mode, nearest: bool, axis: usize) -> Result<Self, ObserverError>;

    /// A box containing σ(t) over the last period (`lo`, `hi` of length 2), when the observer
    /// has one; `false` otherwise.
    fn period_bounds(&self, _state: &Self::State, _lo: &mut [f64], _hi: &mut [f64]) -> bool {
        false
    }
}

impl AxisObserver for Observer {
    /// The kernel observer with the mode's formulas (needs the scenario's G).
    fn build(s: &Scenario, mode: Mode, nearest: bool, axis: usize) -> Result<Self, ObserverError> {
        let (a, b, c) = double_integrator();
        let g = s.g.as_ref().ok_or_else(|| {
            ObserverError::Dimension(format!(
                "{} mode needs a cooperative transform G; the scenario's gain has none",
                mode.label()
            ))
        })?;
        let noise = s.noise_box(axis);
        let o = Observer::new(
            &ObserverMatrices {
                a: &a,
                b: &b,
                c: &c,
                l: &s.l[axis],
                g,
                h: &s.h,
                noise: &noise,
            },
            mode.formulas(),
        )?;
        Ok(if nearest && mode.is_certified() {
            o.with_nearest_rounding()
        } else {
            o
        })
    }
}

impl AxisObserver for TightObserver {
    /// The error hull of the scenario's gain (time-varying Δ boxes), intersected with the
    /// Metzler envelope when the scenario has a G (not in the round-to-nearest twin, whose
    /// Metzler boxes are not enclosures).
    fn build(s: &Scenario, mode: Mode, nearest: bool, axis: usize) -> Result<Self, ObserverError> {
        let design = hull_design(s, axis)?;
        let hull =
            HullObserver::new(design, DeltaMode::TimeVarying).map_err(ObserverError::Hull)?;
        let metzler = match (&s.g, nearest) {
            (Some(_), false) => Some(<Observer as AxisObserver>::build(s, mode, false, axis)?),
            _ => None,
        };
        TightObserver::new(hull, metzler)
    }

    /// The error hull's period box (empty before the first step).
    fn period_bounds(&self, state: &Self::State, lo: &mut [f64], hi: &mut [f64]) -> bool {
        let b = self.period_enclosure(state);
        if b.len() != lo.len() || b.iter().any(|i| i.is_empty()) {
            return false;
        }
        for (k, i) in b.iter().enumerate() {
            lo[k] = i.inf();
            hi[k] = i.sup();
        }
        true
    }
}

/// The hull inputs of one axis: the double integrator with the scenario's L and period, the
/// axis's noise and σ(0) boxes, and a nominal design Δ box [−1, 1] (the time-varying mode uses
/// the period's own box; the design box only fixes the constant-mode tables).
pub(crate) fn axis_hull_spec(s: &Scenario, axis: usize) -> HullSpec {
    let (a, b, c) = double_integrator();
    HullSpec {
        a,
        b,
        c,
        l: s.l[axis].clone(),
        h: s.h.clone(),
        disturbance: RBox {
            lower: vec![Rational::from(-1)],
            upper: vec![Rational::from(1)],
        },
        noise: s.noise_box(axis),
        initial: s.sigma0[axis].clone(),
    }
}

/// Certified hull designs already built in this process, keyed by their exact inputs.
static HULLS: Mutex<Vec<(HullSpec, Arc<HullDesign>)>> = Mutex::new(Vec::new());

/// The certified hull design of an axis (cached: the same exact inputs give the same design).
fn hull_design(s: &Scenario, axis: usize) -> Result<Arc<HullDesign>, ObserverError> {
    let spec = axis_hull_spec(s, axis);
    let cached = HULLS
        .lock()
        .ok()
        .and_then(|c| c.iter().find(|(k, _)| *k == spec).map(|(_, d)| d.clone()));
    if let Some(d) = cached {
        return Ok(d);
    }
    let design = certify_hull(&spec, &HullSettings::default())
        .map(Arc::new)
        .map_err(|e| ObserverError::HullNotCertified {
            what: format!("axis {}", ["x", "y"][axis.min(1)]),
            error: e.to_string(),
        })?;
    if let Ok(mut c) = HULLS.lock() {
        if c.len() >= 16 {
            c.remove(0);
        }
        c.push((spec, design.clone()));
    }
    Ok(design)
}

/// The two per-axis observers of a run with their states.
pub(crate) struct AxisObservers<O: IntervalObserver> {
    obs: [O; 2],
    state: [O::State; 2],
}

impl<O: AxisObserver> AxisObservers<O> {
    /// Both axes' observers from the σ(0) boxes.
    pub(crate) fn new(s: &Scenario, mode: Mode, nearest: bool) -> Result<Self, ObserverError> {
        let obs = [
            O::build(s, mode, nearest, 0)?,
            O::build(s, mode, nearest, 1)?,
        ];
        let state = [obs[0].init(&s.sigma0[0]), obs[1].init(&s.sigma0[1])];
        Ok(AxisObservers { obs, state })
    }

    /// [lo, hi] of [x, ẋ, y, ẏ].
    pub(crate) fn bounds(&self, lo: &mut [f64; 4], hi: &mut [f64; 4]) {
        for axis in 0..2 {
            let (mut l, mut h) = ([0.0; 2], [0.0; 2]);
            self.obs[axis].sigma_bounds(&self.state[axis], &mut l, &mut h);
            lo[2 * axis..2 * axis + 2].copy_from_slice(&l);
            hi[2 * axis..2 * axis + 2].copy_from_slice(&h);
        }
    }

    /// The between-sample boxes of both axes as [x, ẋ, y, ẏ] ends; `false` when an axis has
    /// none.
    pub(crate) fn period_bounds(&self, lo: &mut [f64; 4], hi: &mut [f64; 4]) -> bool {
        (0..2).all(|axis| {
            let (l, h) = (
                &mut lo[2 * axis..2 * axis + 2],
                &mut hi[2 * axis..2 * axis + 2],
            );
            self.obs[axis].period_bounds(&self.state[axis], l, h)
        })
    }

    /// One period on both axes (measurement, commanded flat acceleration, Δ box per axis).
    pub(crate) fn step(
        &mut self,
        y: [f64; 2],
        v_cmd: [f64; 2],
        delta: [Interval; 2],
    ) -> Result<(), ObserverError> {
        for axis in 0..2 {
            self.obs[axis].step(
                &mut self.state[axis],
                &[y[axis]],
                &[v_cmd[axis]],
                &[delta[axis]],
            )?;
        }
        Ok(())
    }
}

//! The interval observer: spec files, exact design certificates, the certified sampled-data
//! propagation and the paper's versions for comparison, as parameters of one observer.

mod design;
pub mod hull;
mod kernel;
mod lmi_claims;
mod optimize;
mod poles;
mod sampled;
pub(crate) mod spec;
mod tight;
mod transform;

pub use design::{
    certify, no_witness_text, output_combinations, place_poles, width_recursion, Certification,
    Claim, ClaimDetail, ClaimName, Design, GRefusal, GSource, HullWidths, LSource,
    MetzlerUnavailable, PlaceError, SampledWidth, SampledWidthError, WidthRecursion,
};
pub(crate) use design::{initial_z_box, observability_matrix, rank, width_input};
pub use kernel::{Apriori, Formulas, Integration, NoiseTerm};
pub use lmi_claims::{
    lmi_problem, lmi_record, DerivedGammaNote, LmiDecision, LmiDetail, LmiRecord,
};
pub use optimize::{
    optimize, optimize_with_progress, optimized_gain, optimized_gain_with_progress,
    optimized_hull_gain, CertifiedGain, ComponentWidths, GainReport, OptimizeError,
    OptimizeSettings, Optimized, Progress,
};
pub use poles::{pole_polynomial, Pole, PoleError};
pub use sampled::{Observer, ObserverError, ObserverMatrices, ObserverState};
pub use spec::{to_toml, GammaChoice, LmiSection, ObserverSpec, RBox, SpecError, StructureChoice};
pub use tight::{TightObserver, TightState};
pub use transform::{Transform, TransformError};

use crate::interval::Interval;

/// What the simulators and the falsifier need from an observer, certified or paper mode.
pub trait IntervalObserver {
    /// The observer's state between steps.
    type State: Clone;
    /// The state at t = 0 from the σ(0) box.
    fn init(&self, sigma0: &RBox) -> Self::State;
    /// One sample period with measurement `y`, held input `v` and disturbance box `delta`.
    fn step(
        &mut self,
        state: &mut Self::State,
        y: &[f64],
        v: &[f64],
        delta: &[Interval],
    ) -> Result<(), ObserverError>;
    /// Lower and upper σ bounds (as f64; for the certified observer these are the interval
    /// ends, already outward).
    fn sigma_bounds(&self, state: &Self::State, lo: &mut [f64], hi: &mut [f64]);
    /// A box containing σ(t) for every t in the last period, written to `lo`, `hi`; `false`
    /// (nothing written) when the observer claims no such box or none exists yet. The default
    /// claims none.
    fn period_box(&self, _state: &Self::State, _lo: &mut [f64], _hi: &mut [f64]) -> bool {
        false
    }
}

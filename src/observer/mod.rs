//! The interval observer: spec files, exact design certificates, the certified sampled-data
//! propagation and the paper's version for comparison (DESIGN.md §2–§4, §6).

pub mod design;
pub mod hull;
pub mod lmi_claims;
pub mod optimize;
pub mod paper;
pub mod paper_noise;
pub mod sampled;
pub mod spec;
pub mod transform;

pub use design::{certify, Certification, Claim, Design, GSource, LSource};
pub use optimize::{optimize, OptimizeError, OptimizeSettings, Optimized};
pub use paper::{PaperObserver, PaperState};
pub use paper_noise::PaperNoiseObserver;
pub use sampled::{ObserverError, ObserverMatrices, ObserverState, SampledObserver};
pub use spec::{GammaChoice, LmiSection, ObserverSpec, RBox, SpecError};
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
}

//! Simulation: linear plants against interval observers (containment), the WMR closed loop,
//! realizations of the uncertainty.

pub mod closed_loop;
pub mod linear;
pub mod realization;
pub mod rng;

pub use closed_loop::{
    first_admissible_seed, run, run_with, Arithmetic, ControllerKind, Mode, RunOptions, RunSummary,
    Sample, Scenario, SimError, ADMISSIBILITY_WINDOW, TOLERANCE,
};
pub use linear::{run_containment, BoxSignal, Containment, LinearPlant, Pattern};
pub use realization::{NoiseSequence, Realization, RealizationKind};
pub use rng::SplitMix64;

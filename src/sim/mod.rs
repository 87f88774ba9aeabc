//! Simulation: linear plants against interval observers (containment), the WMR closed loop,
//! realizations of the uncertainty.

mod closed_loop;
mod linear;
mod observers;
mod realization;
mod rng;
mod stats;

pub use closed_loop::{
    first_admissible_seed, run, run_with, Arithmetic, ControllerKind, Estimator, Mode, RunOptions,
    RunSummary, Sample, Scenario, SimError, ADMISSIBILITY_WINDOW, HEADING_ESTIMATE_WIDTH,
    HEADING_GAIN, TOLERANCE,
};
pub use linear::{run_containment, BoxSignal, Containment, LinearPlant, Pattern};
pub use realization::{
    Channel, GridPlan, NoiseSequence, Realization, RealizationKind, PLANNING_SPEED, RESYNC_PERIODS,
};
pub use rng::SplitMix64;
pub use stats::{log_stats, median, LogStats, MedianWidths, STATS_FROM};

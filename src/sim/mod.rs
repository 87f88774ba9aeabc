//! Simulation: linear plants against interval observers (containment), the WMR closed loop,
//! realizations of the uncertainty.

mod closed_loop;
mod coverage;
mod linear;
mod observers;
mod realization;
mod rng;
mod scenario_file;
mod speed_slip;
mod stats;

pub(crate) use closed_loop::certified_start_heading;
pub use closed_loop::{
    first_admissible_seed, run, run_with, Arithmetic, ControllerKind, Estimator, Mode,
    ObserverGains, RunOptions, RunSummary, Sample, Scenario, SimError, ADMISSIBILITY_WINDOW,
    HEADING_ESTIMATE_WIDTH, HEADING_GAIN, TOLERANCE, TRACKING_FROM,
};
pub use coverage::{bound_coverage, BoundCoverage, HALF_BOUND, NEAR_BOUND};
pub use linear::{
    run_containment, run_containment_switched, BoxSignal, Containment, Disturbance, LinearPlant,
    Pattern, SwitchError,
};
pub(crate) use observers::axis_hull_spec;
pub use realization::{
    Channel, GridPlan, NoiseSequence, Realization, RealizationKind, HEADROOM_REACH, HEADROOM_SAFE,
    PLANNING_SPEED, REACH_SHARE, RESYNC_PERIODS,
};
pub use rng::SplitMix64;
pub use scenario_file::{GainSet, ScenarioFile};
pub use speed_slip::{PeriodStart, SpeedSlip, PLAN_MARGIN};
pub use stats::{log_stats, median, LogStats, MedianWidths, STATS_FROM};

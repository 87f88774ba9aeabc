//! Soundness campaigns (docs/design.md §7): search admissible realizations of the uncertainty for
//! one that leaves the envelope.
//!
//! A proof covers what the model says; a falsifier attacks the implementation and the
//! assumptions. A campaign draws realizations of slip, disturbance and noise inside (22)–(25)
//! (robot) or of σ(0), Δ, η inside the spec's boxes (LTI), runs each one against the observer,
//! and counts **escapes**: admissible runs where the true σ leaves its envelope by more than the
//! tolerance, or (robot) the true θ or v leaves its enclosure. Inadmissible runs are recorded
//! with their reason and never count as escapes.
//!
//! Campaigns are deterministic: run `i` draws its randomness only from `(seed, i)` (adversarial
//! chains also from the earlier runs of the same chain, which are themselves deterministic), the
//! runs execute in parallel under rayon, and the results are reduced in run order by operations
//! that do not depend on the order (sums, minima under a total order, top-k under a total order).
//! Hence the result does not depend on the thread count, and the shards `i/K` of a campaign,
//! merged by [`merge`], equal the unsharded campaign (apart from [`Timing`]).
//!
//! Two search strategies: Monte Carlo over the realization generators, and an adversarial
//! search (random restarts, then local moves over the realization parameters, a move accepted
//! only when the new realization is admissible and does not increase the worst σ margin).

mod campaign;
mod float;
mod lti;
mod names;
mod robot;
mod tally;
mod target;
mod witness;

use serde::{Deserialize, Serialize};
use std::path::Path;
use std::str::FromStr;
use std::sync::atomic::AtomicBool;

use crate::exact::{parse_rational, Rational};
use crate::observer::ObserverSpec;
use crate::reference::Reference;
use crate::sim::{ControllerKind, Mode, ObserverGains, Scenario, ScenarioFile};
use lti::LtiTarget;
use robot::RobotTarget;
use target::{CampaignTarget, Evaluation, RunSettings};

pub use lti::{IntraSwitch, LtiRealization, SignalSpec};
pub use names::{parse_controller, parse_mode};
pub use tally::{Coverage, FailureExample, NearBound, Tally, TubeTally};
pub use tally::{TrackingError, TrackingHistogram, TRACKING_EDGES};
pub use target::{
    Candidate, Class, Inadmissible, InformativeSamples, Outcome, RunTracking, RunTube, Signal,
    TargetKind, TubeViolation,
};
pub use witness::{replay, replay_robot, Replay, Witness};

/// Format tag of results and witnesses.
pub const FORMAT: &str = "gtrack-falsify/1";

/// Witnesses kept per result (the escape *count* is always exact).
pub const MAX_WITNESSES: usize = 20;

/// Default random restarts of an adversarial chain.
pub const DEFAULT_RESTARTS: u32 = 4;

/// Default local moves of an adversarial chain.
pub const DEFAULT_MOVES: u32 = 28;

/// Default horizon of an LTI run, in sample periods.
pub const DEFAULT_LTI_STEPS: usize = 3000;

/// Errors of a campaign, a replay or a witness.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FalsifyError {
    /// Only the paper's simulations 1 and 2 exist.
    #[error("unknown simulation {0} (expected 1 or 2)")]
    BadSimulation(u32),
    /// The uncertainty scale does not parse or gives invalid bounds (negative, or s·γ₁ ≥ 1).
    #[error("bad scale {scale}: {reason}")]
    BadScale {
        /// The scale as given.
        scale: String,
        /// Why it was refused.
        reason: String,
    },
    /// A shard `i/K` needs K ≥ 1 and i < K.
    #[error("bad shard {index}/{count}: need count >= 1 and index < count")]
    BadShard {
        /// i.
        index: u64,
        /// K.
        count: u64,
    },
    /// A malformed `i/K` string.
    #[error("bad shard {0:?}: expected i/K, e.g. 0/8")]
    ShardSyntax(String),
    /// A shard with no task to run: its result would say nothing. (The campaign has `tasks`
    /// tasks; shard `i/K` runs those ≡ i (mod K), so it needs i < tasks.)
    #[error(
        "shard {index}/{count} has no runs: the campaign has {tasks} task(s) of {per_task} run(s), \
         so only shards i < {tasks} have any"
    )]
    EmptyShard {
        /// i.
        index: u64,
        /// K.
        count: u64,
        /// Tasks of the whole campaign.
        tasks: u64,
        /// Runs per task.
        per_task: u64,
    },
    /// A campaign of zero runs: its result would say nothing.
    #[error("a campaign needs at least one run (runs = 0)")]
    NoRuns,
    /// Unknown or invalid strategy.
    #[error("bad strategy: {0}")]
    BadStrategy(String),
    /// A tube (`--tube`) the campaign cannot be held against.
    #[error("bad tube: {0}")]
    BadTube(String),
    /// The tolerance must be finite and ≥ 0.
    #[error("bad tolerance {0}: must be finite and >= 0")]
    BadTolerance(f64),
    /// The reference (63)–(64) could not be designed.
    #[error("reference design failed: {0}")]
    Reference(String),
    /// The LTI spec has no certified design (G, E Metzler and Hurwitz).
    #[error("observer design not certified: {0}")]
    Design(String),
    /// Building or running an observer failed.
    #[error("observer: {0}")]
    Observer(String),
    /// The spec text of a witness did not parse.
    #[error("spec: {0}")]
    Spec(String),
    /// A JSON document did not parse.
    #[error("JSON: {0}")]
    Json(String),
    /// A witness's candidate is of another kind than its target (checked when the witness is
    /// replayed, before anything runs).
    #[error("the witness's candidate is a {found} realization, its target needs a {expected} one")]
    WrongTarget {
        /// The target's kind.
        expected: TargetKind,
        /// The candidate's kind.
        found: TargetKind,
    },
    /// A robot log was asked of a witness whose target is not the robot (replay it with
    /// [`replay`]).
    #[error("not a robot witness (an LTI witness has no robot log)")]
    NotRobot,
}

/// What a campaign attacks. Each kind is prepared once into a target of the campaign loop (the
/// loop is generic over it; this enum is matched only where a campaign or a single run
/// starts).
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum Target {
    /// The closed loop of the paper's simulation 1 or 2 (section VII).
    Robot {
        /// 1 or 2.
        sim: u32,
        /// The observer gains of certified mode (the paper's modes always run the paper's).
        gains: ObserverGains,
        /// Every slip, disturbance and noise bound is multiplied by this exact scale ≥ 0
        /// ([`crate::robot::UncertaintyBounds::scaled`], as `gtrack simulate --scale`): the
        /// realizations are drawn from, and judged admissible against, the scaled bounds, and
        /// the envelopes are computed from them. 1 is the paper's bounds.
        scale: Rational,
    },
    /// An LTI observer spec (the observer issue's containment case).
    Lti {
        /// The spec (its L, G must certify).
        spec: Box<ObserverSpec>,
        /// Horizon in sample periods.
        steps: usize,
    },
    /// The robot closed loop of a scenario file (docs/scenario-format.md).
    Scenario {
        /// The validated file.
        file: Box<ScenarioFile>,
        /// The observer gains of certified mode (the paper's modes run the file's paper set).
        gains: ObserverGains,
        /// The uncertainty scale applied to the file's bounds (as for [`Target::Robot`]).
        scale: Rational,
    },
}

impl Target {
    /// The target as recorded in results and witnesses.
    pub fn summary(&self) -> TargetSummary {
        match self {
            Target::Robot { sim, gains, scale } => TargetSummary::Robot {
                sim: *sim,
                gains: *gains,
                scale: scale.to_string(),
            },
            Target::Lti { spec, steps } => TargetSummary::Lti {
                spec: crate::observer::to_toml(spec),
                steps: *steps,
            },
            Target::Scenario { file, gains, scale } => TargetSummary::Scenario {
                name: file.name().to_owned(),
                scenario: file.text().to_owned(),
                gains: *gains,
                scale: scale.to_string(),
            },
        }
    }

    /// The target a result or witness records (an LTI spec's text is parsed again).
    pub(crate) fn from_summary(s: &TargetSummary) -> Result<Self, FalsifyError> {
        Ok(match s {
            TargetSummary::Robot { sim, gains, scale } => Target::Robot {
                sim: *sim,
                gains: *gains,
                scale: parse_rational(scale).map_err(|e| FalsifyError::BadScale {
                    scale: scale.clone(),
                    reason: e.to_string(),
                })?,
            },
            TargetSummary::Lti { spec, steps } => Target::Lti {
                spec: Box::new(
                    ObserverSpec::from_toml(spec, Path::new("<witness>"))
                        .map_err(|e| FalsifyError::Spec(e.to_string()))?,
                ),
                steps: *steps,
            },
            TargetSummary::Scenario {
                scenario,
                gains,
                scale,
                ..
            } => Target::Scenario {
                file: Box::new(
                    ScenarioFile::from_toml(scenario, Path::new("<witness>"))
                        .map_err(|e| FalsifyError::Spec(e.to_string()))?,
                ),
                gains: *gains,
                scale: parse_rational(scale).map_err(|e| FalsifyError::BadScale {
                    scale: scale.clone(),
                    reason: e.to_string(),
                })?,
            },
        })
    }
}

/// A shard `index/count` of a campaign: the tasks whose index is ≡ `index` (mod `count`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Shard {
    /// i, 0 ≤ i < K.
    pub index: u64,
    /// K ≥ 1.
    pub count: u64,
}

impl Shard {
    /// The whole campaign, 0/1.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    fn validate(self) -> Result<Self, FalsifyError> {
        if self.count == 0 || self.index >= self.count {
            Err(FalsifyError::BadShard {
                index: self.index,
                count: self.count,
            })
        } else {
            Ok(self)
        }
    }
}

impl FromStr for Shard {
    type Err = FalsifyError;

    /// Parses `i/K`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || FalsifyError::ShardSyntax(s.to_owned());
        let (i, k) = s.split_once('/').ok_or_else(bad)?;
        let shard = Shard {
            index: i.trim().parse().map_err(|_| bad())?,
            count: k.trim().parse().map_err(|_| bad())?,
        };
        shard.validate()
    }
}

/// How candidates are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Strategy {
    /// Every run is an independent draw of the realization generators.
    MonteCarlo,
    /// Chains of `restarts` independent draws (the best admissible one is kept), then `moves`
    /// local moves from the best so far. A chain is one task of `restarts + moves` runs.
    Adversarial {
        /// Random draws at the start of a chain (≥ 1).
        restarts: u32,
        /// Local moves after them.
        moves: u32,
    },
    /// Tasks of `restarts + moves` runs, alternately Monte Carlo blocks (even tasks) and
    /// adversarial chains (odd tasks).
    Mixed {
        /// As for `Adversarial`.
        restarts: u32,
        /// As for `Adversarial`.
        moves: u32,
    },
}

impl Strategy {
    /// Runs per task.
    fn per_task(self) -> u64 {
        match self {
            Strategy::MonteCarlo => 1,
            Strategy::Adversarial { restarts, moves } | Strategy::Mixed { restarts, moves } => {
                u64::from(restarts) + u64::from(moves)
            }
        }
    }

    fn validate(self) -> Result<Self, FalsifyError> {
        match self {
            Strategy::Adversarial { restarts: 0, .. } | Strategy::Mixed { restarts: 0, .. } => Err(
                FalsifyError::BadStrategy("an adversarial chain needs restarts >= 1".into()),
            ),
            s => Ok(s),
        }
    }
}

impl FromStr for Strategy {
    type Err = FalsifyError;

    /// `mc`, `adversarial` or `mixed`, in any case (chains with [`DEFAULT_RESTARTS`],
    /// [`DEFAULT_MOVES`]).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (restarts, moves) = (DEFAULT_RESTARTS, DEFAULT_MOVES);
        match s.to_lowercase().as_str() {
            "mc" | "monte-carlo" | "montecarlo" => Ok(Strategy::MonteCarlo),
            "adversarial" => Ok(Strategy::Adversarial { restarts, moves }),
            "mixed" => Ok(Strategy::Mixed { restarts, moves }),
            _ => Err(FalsifyError::BadStrategy(format!(
                "{s:?} (expected mc, adversarial or mixed)"
            ))),
        }
    }
}

/// What an adversarial chain minimizes over its moves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Objective {
    /// The run's smallest σ margin (an escape is a negative margin): the soundness search.
    #[default]
    Margin,
    /// Minus the run's largest settled tracking error max(|x − x_d|, |y − y_d|) over
    /// t ≥ [`crate::sim::TRACKING_FROM`] (robot only): a search for the worst tracking error,
    /// to set beside a certified tube.
    Tracking,
    /// Minus the run's largest |σ_i − σ_d,i| / ρ_i over t ≥ [`crate::sim::TRACKING_FROM`]
    /// against the campaign's tube (`--tube` needed): a search for a sample above the tube.
    Tube,
}

impl Objective {
    /// `true` for the default (kept out of results so that earlier ones read the same).
    pub fn is_margin(&self) -> bool {
        *self == Objective::Margin
    }

    /// The value a chain minimizes for `out` (+∞ when the run says nothing about it).
    pub(crate) fn score(self, out: &Outcome) -> f64 {
        match self {
            Objective::Margin => out.margin,
            Objective::Tracking => match out.tracking {
                Some(t) => {
                    let e = t.settled.unwrap_or(t.all);
                    -e[0].max(e[1])
                }
                None => f64::INFINITY,
            },
            Objective::Tube => out.tube.map_or(f64::INFINITY, |t| -t.worst_ratio_settled),
        }
    }
}

impl FromStr for Objective {
    type Err = FalsifyError;

    /// `margin`, `tracking` or `tube`, in any case.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_lowercase().as_str() {
            "margin" => Ok(Objective::Margin),
            "tracking" => Ok(Objective::Tracking),
            "tube" => Ok(Objective::Tube),
            _ => Err(FalsifyError::BadStrategy(format!(
                "objective {s:?} (expected margin, tracking or tube)"
            ))),
        }
    }
}

/// Where a robot campaign's runs start.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum InitialDraw {
    /// Every run starts at the scenario's true state x0.
    #[default]
    Fixed,
    /// Every run draws its own true state with σ(0) in the σ(0) box (stored in the
    /// realization's `start`): positions uniform or, in half the draws, at a corner of their
    /// ranges; the speed x0[2] (the controller knows it); the heading uniform over, or in half
    /// the draws at an end of, the directions whose velocity v·(cos θ, sin θ) lies in the box.
    Box,
}

impl InitialDraw {
    /// `true` for the default (kept out of results so that earlier ones read the same).
    pub fn is_fixed(&self) -> bool {
        *self == InitialDraw::Fixed
    }
}

impl FromStr for InitialDraw {
    type Err = FalsifyError;

    /// `fixed` or `box`, in any case.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_lowercase().as_str() {
            "fixed" => Ok(InitialDraw::Fixed),
            "box" => Ok(InitialDraw::Box),
            _ => Err(FalsifyError::BadStrategy(format!(
                "initial {s:?} (expected fixed or box)"
            ))),
        }
    }
}

/// A certified tube a robot campaign holds its runs against (`gtrack falsify --tube`): the
/// verified TUBE.json's ρ per grid time, its scale and its document hash.
#[derive(Clone, Debug)]
pub struct TubeClaim {
    /// ρ_x, ρ_y at t_0 … t_N.
    pub rho: std::sync::Arc<[[f64; 2]]>,
    /// The uncertainty scale the tube is certified at (the campaign's must be the same).
    pub scale: Rational,
    /// The certificate's `document_sha256` (recorded in the result).
    pub document_sha256: String,
    /// The loop the tube covers ([`crate::tube::tube_scenario`] with the bounds scaled) and its
    /// reference: a campaign on another loop is refused. `None` skips the check (a library
    /// caller's own tube).
    pub covers: Option<Box<(Scenario, Reference)>>,
}

/// `Ok` when the campaign's certified loop `got` (with its reference) is the loop `want` a tube
/// covers, names aside; else the fields that differ.
fn same_loop(got: (&Scenario, &Reference), want: &(Scenario, Reference)) -> Result<(), String> {
    let (g, w) = (got.0, &want.0);
    let mut differ: Vec<&str> = Vec::new();
    let mut note = |same: bool, name: &'static str| {
        if !same {
            differ.push(name);
        }
    };
    note(g.sigma0 == w.sigma0, "sigma(0) box");
    note(g.x0 == w.x0, "true state x0");
    note(g.bounds == w.bounds, "uncertainty bounds");
    note(g.geometry == w.geometry, "robot geometry");
    note(
        g.l == w.l && g.observer_gains == w.observer_gains,
        "observer gains",
    );
    note(g.gains == w.gains, "tracking gains");
    note(g.estimator_l == w.estimator_l, "estimator gain");
    note(g.heading_gain == w.heading_gain, "heading gain");
    note(
        g.heading_estimate_width == w.heading_estimate_width,
        "heading switch",
    );
    note(
        g.h == w.h && g.substeps == w.substeps && g.horizon == w.horizon,
        "timing",
    );
    note(g.v_known == w.v_known && g.v0 == w.v0, "speed knowledge");
    note(
        got.1.position() == want.1.position() && got.1.velocity() == want.1.velocity(),
        "reference",
    );
    let named = Scenario {
        name: w.name.clone(),
        ..g.clone()
    };
    if differ.is_empty() && named != *w {
        differ.push("other settings");
    }
    if differ.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "the tube covers another loop than this campaign's (differs in: {})",
            differ.join(", ")
        ))
    }
}

/// A campaign: what to attack, how, how many runs, from which seed, which shard.
#[derive(Clone, Debug)]
pub struct CampaignConfig {
    /// Robot simulation or LTI spec.
    pub target: Target,
    /// Certified or paper formulas.
    pub mode: Mode,
    /// Controller (robot only; ignored for LTI).
    pub controller: ControllerKind,
    /// Runs of the whole campaign (all shards), indexed 0..runs.
    pub runs: u64,
    /// Master seed.
    pub seed: u64,
    /// Which shard this process runs.
    pub shard: Shard,
    /// Search strategy.
    pub strategy: Strategy,
    /// What the adversarial chains minimize (robot targets and chains only).
    pub objective: Objective,
    /// Where the runs start (robot targets only).
    pub initial: InitialDraw,
    /// The certified tube every admissible run is held against (robot targets only).
    pub tube: Option<TubeClaim>,
    /// An admissible run escapes when its σ margin is below −tolerance (default 1e−9).
    pub tolerance: f64,
}

impl CampaignConfig {
    /// A Monte Carlo campaign on robot simulation `sim` with GFBTC, 1000 runs, seed 0, the
    /// whole campaign, tolerance 1e−9.
    pub fn robot(sim: u32, mode: Mode) -> Self {
        CampaignConfig {
            target: Target::Robot {
                sim,
                gains: ObserverGains::Optimized,
                scale: Rational::from(1),
            },
            mode,
            controller: ControllerKind::Gfbtc,
            runs: 1000,
            seed: 0,
            shard: Shard::ALL,
            strategy: Strategy::MonteCarlo,
            objective: Objective::Margin,
            initial: InitialDraw::Fixed,
            tube: None,
            tolerance: crate::sim::TOLERANCE,
        }
    }

    /// The same defaults for an LTI spec, horizon [`DEFAULT_LTI_STEPS`].
    pub fn lti(spec: ObserverSpec, mode: Mode) -> Self {
        CampaignConfig {
            target: Target::Lti {
                spec: Box::new(spec),
                steps: DEFAULT_LTI_STEPS,
            },
            ..Self::robot(1, mode)
        }
    }

    /// The serializable description (everything but the shard).
    pub fn summary(&self) -> ConfigSummary {
        ConfigSummary {
            target: self.target.summary(),
            mode: self.mode,
            controller: self.controller,
            runs: self.runs,
            seed: self.seed,
            strategy: self.strategy,
            objective: self.objective,
            initial: self.initial,
            tube: self.tube.as_ref().map(|t| t.document_sha256.clone()),
            tolerance: self.tolerance,
        }
    }

    /// Checks the campaign before anything is prepared or run: a valid shard and strategy, a
    /// finite tolerance ≥ 0, at least one run, and at least one run in this shard (a campaign
    /// or shard of no runs cannot conclude anything, so it is refused rather than reported as
    /// clean). [`run_campaign`] calls it first; a caller may call it earlier to fail fast.
    pub fn validate(&self) -> Result<(), FalsifyError> {
        self.checked().map(|_| ())
    }

    /// [`Self::validate`], returning the validated shard and strategy.
    fn checked(&self) -> Result<(Shard, Strategy), FalsifyError> {
        let shard = self.shard.validate()?;
        let strategy = self.strategy.validate()?;
        if let Some(t) = &self.tube {
            let scale = match &self.target {
                Target::Robot { scale, .. } | Target::Scenario { scale, .. } => scale,
                Target::Lti { .. } => {
                    return Err(FalsifyError::BadTube(
                        "--tube holds robot runs against a tracking tube; an LTI spec has none"
                            .into(),
                    ))
                }
            };
            if *scale != t.scale {
                return Err(FalsifyError::BadTube(format!(
                    "the tube is certified at scale {}, the campaign runs at {scale}",
                    t.scale
                )));
            }
        }
        if self.initial == InitialDraw::Box && matches!(self.target, Target::Lti { .. }) {
            return Err(FalsifyError::BadStrategy(
                "--initial box draws robot start states; an LTI spec draws σ(0) itself".into(),
            ));
        }
        if self.objective == Objective::Tube && self.tube.is_none() {
            return Err(FalsifyError::BadTube(
                "the tube objective climbs |σ − σ_d|/ρ: give the tube (--tube)".into(),
            ));
        }
        if self.objective != Objective::Margin {
            if strategy == Strategy::MonteCarlo {
                return Err(FalsifyError::BadStrategy(
                    "the tracking and tube objectives steer adversarial chains; Monte Carlo \
                     runs have none (use --strategy adversarial or mixed)"
                        .into(),
                ));
            }
            if matches!(self.target, Target::Lti { .. }) {
                return Err(FalsifyError::BadStrategy(
                    "the tracking and tube objectives need a robot target (an LTI run tracks \
                     nothing)"
                        .into(),
                ));
            }
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(FalsifyError::BadTolerance(self.tolerance));
        }
        if self.runs == 0 {
            return Err(FalsifyError::NoRuns);
        }
        let per_task = strategy.per_task();
        let tasks = self.runs.div_ceil(per_task);
        if shard.index >= tasks {
            return Err(FalsifyError::EmptyShard {
                index: shard.index,
                count: shard.count,
                tasks,
                per_task,
            });
        }
        Ok((shard, strategy))
    }

    /// What each run of the campaign needs besides its candidate.
    fn settings(&self) -> RunSettings {
        RunSettings {
            mode: self.mode,
            controller: self.controller,
            tolerance: self.tolerance,
        }
    }
}

/// The target as recorded in results and witnesses.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[non_exhaustive]
pub enum TargetSummary {
    /// Robot simulation 1 or 2.
    Robot {
        /// 1 or 2.
        sim: u32,
        /// The observer gains of certified mode (`paper` in results written before the
        /// optimized gains existed).
        #[serde(default)]
        gains: ObserverGains,
        /// The uncertainty scale ([`Target::Robot`]), exact, as `p/q` or an integer (`1` in
        /// results written before it existed).
        #[serde(default = "unit_scale")]
        scale: String,
    },
    /// An LTI spec, as exact TOML (`observer::to_toml`, read back to an equal spec).
    Lti {
        /// The spec text.
        spec: String,
        /// Horizon in sample periods.
        steps: usize,
    },
    /// A robot scenario file, as its text (read back to an equal scenario).
    Scenario {
        /// The scenario's name.
        name: String,
        /// The file's text.
        scenario: String,
        /// The observer gains of certified mode.
        gains: ObserverGains,
        /// The uncertainty scale, exact (as for `Robot`).
        #[serde(default = "unit_scale")]
        scale: String,
    },
}

/// The scale of results written before `scale` existed: the paper's bounds.
fn unit_scale() -> String {
    "1".into()
}

/// A campaign's configuration without its shard: equal for all shards of one campaign.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConfigSummary {
    /// What was attacked.
    pub target: TargetSummary,
    /// Mode (read in any spelling of [`parse_mode`]).
    #[serde(deserialize_with = "names::mode")]
    pub mode: Mode,
    /// Controller (read in any spelling of [`parse_controller`]).
    #[serde(deserialize_with = "names::controller")]
    pub controller: ControllerKind,
    /// Runs of the whole campaign.
    pub runs: u64,
    /// Master seed.
    pub seed: u64,
    /// Strategy.
    pub strategy: Strategy,
    /// What the chains minimized (absent in results of the default, the margin).
    #[serde(default, skip_serializing_if = "Objective::is_margin")]
    pub objective: Objective,
    /// Where the runs started (absent in results of the default, the scenario's x0).
    #[serde(default, skip_serializing_if = "InitialDraw::is_fixed")]
    pub initial: InitialDraw,
    /// The `document_sha256` of the TUBE.json the runs were held against (absent without one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tube: Option<String>,
    /// Escape tolerance.
    #[serde(with = "float")]
    pub tolerance: f64,
}

/// Counters of the adversarial search.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SearchStats {
    /// Adversarial chains run.
    pub chains: u64,
    /// Local moves tried.
    pub moves: u64,
    /// Moves accepted (admissible and the objective, by default the margin, not larger).
    pub accepted: u64,
    /// Moves rejected because the new realization was inadmissible.
    pub rejected_inadmissible: u64,
    /// Moves rejected because the objective grew (or the run failed).
    pub rejected_worse: u64,
}

impl SearchStats {
    fn add(&mut self, o: &SearchStats) {
        self.chains += o.chains;
        self.moves += o.moves;
        self.accepted += o.accepted;
        self.rejected_inadmissible += o.rejected_inadmissible;
        self.rejected_worse += o.rejected_worse;
    }
}

/// Wall-clock figures: not deterministic, so kept apart (and ignored when comparing results).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Wall time of the campaign (s); for a merged result, the sum over the shards.
    pub wall_seconds: f64,
    /// runs / wall_seconds.
    pub runs_per_second: f64,
    /// Worker threads (for a merged result, the largest).
    pub threads: u64,
}

impl Timing {
    /// The figures of `runs` runs in `wall_seconds` on `threads` threads.
    fn new(runs: u64, wall_seconds: f64, threads: u64) -> Self {
        Timing {
            wall_seconds,
            runs_per_second: if wall_seconds > 0.0 {
                runs as f64 / wall_seconds
            } else {
                0.0
            },
            threads,
        }
    }
}

/// The result of a campaign or of a merge of shards (JSON via serde; the tally's fields stand
/// between `shard` and `timing`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CampaignResult {
    /// Format tag (`gtrack-falsify/1`).
    pub format: String,
    /// The campaign.
    pub config: ConfigSummary,
    /// The shard (0/1 for a whole or merged campaign).
    pub shard: Shard,
    /// Counts, histograms, the worst run and the witnesses.
    #[serde(flatten)]
    pub tally: Tally,
    /// Wall-clock figures.
    pub timing: Timing,
}

impl CampaignResult {
    /// `true` when an escape was found.
    pub fn has_escape(&self) -> bool {
        self.tally.escapes > 0
    }

    /// What the result allows one to conclude ([`CampaignVerdict`]).
    pub fn verdict(&self) -> CampaignVerdict {
        let t = &self.tally;
        if t.escapes > 0 {
            CampaignVerdict::Escape { escapes: t.escapes }
        } else if !t.complete || t.runs < t.planned {
            CampaignVerdict::Incomplete {
                runs: t.runs,
                planned: t.planned,
            }
        } else if t.admissible == 0 {
            CampaignVerdict::NoAdmissibleRun { runs: t.runs }
        } else {
            CampaignVerdict::NoEscape {
                admissible: t.admissible,
            }
        }
    }

    /// The CLI exit code of [`Self::verdict`]: 0 no escape, 1 escape found, 3 no verdict
    /// (bad input, 2, is the CLI's).
    pub fn exit_code(&self) -> i32 {
        self.verdict().exit_code()
    }

    /// Pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self)
            // serde_json fails only on a map with non-string keys or a failing `Serialize`
            // impl; the histograms have string keys and margins are encoded by `float`.
            .expect("a campaign result always serializes to JSON")
    }

    /// Reads a result.
    pub fn from_json(text: &str) -> Result<Self, FalsifyError> {
        serde_json::from_str(text).map_err(|e| FalsifyError::Json(e.to_string()))
    }

    /// The same result with [`Timing`] zeroed: what must agree across thread counts and
    /// between a merge and an unsharded run.
    pub fn without_timing(&self) -> Self {
        CampaignResult {
            timing: Timing::default(),
            ..self.clone()
        }
    }
}

/// What a campaign result allows one to conclude. An escape is a finding whatever else
/// happened (its witness replays); "no escape" needs every planned run done and at least one
/// of them admissible, since a campaign that stopped early or whose runs were all inadmissible
/// has tested less than it claims to (or nothing).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum CampaignVerdict {
    /// Every planned run was done, at least one was admissible, and none escaped.
    NoEscape {
        /// Admissible runs (all contained).
        admissible: u64,
    },
    /// At least one admissible run escaped (its witness is in the result), even if the
    /// campaign was stopped before its end.
    Escape {
        /// Escapes found.
        escapes: u64,
    },
    /// No verdict: the campaign was stopped (Ctrl-C, SIGTERM) or a merged part was, so fewer
    /// runs were done than planned, and none of those done escaped.
    Incomplete {
        /// Runs done.
        runs: u64,
        /// Runs planned.
        planned: u64,
    },
    /// No verdict: every run was done but none was admissible (or failed), so nothing was
    /// tested.
    NoAdmissibleRun {
        /// Runs done.
        runs: u64,
    },
}

impl CampaignVerdict {
    /// The CLI exit code: 0 no escape, 1 escape, 3 no verdict.
    pub fn exit_code(self) -> i32 {
        match self {
            CampaignVerdict::NoEscape { .. } => 0,
            CampaignVerdict::Escape { .. } => 1,
            CampaignVerdict::Incomplete { .. } | CampaignVerdict::NoAdmissibleRun { .. } => 3,
        }
    }
}

impl std::fmt::Display for CampaignVerdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CampaignVerdict::NoEscape { admissible } => {
                write!(f, "no escape in {admissible} admissible runs")
            }
            CampaignVerdict::Escape { escapes } => write!(f, "{escapes} escape(s) found"),
            CampaignVerdict::Incomplete { runs, planned } => write!(
                f,
                "no verdict: the campaign is incomplete ({runs} of {planned} planned runs done)"
            ),
            CampaignVerdict::NoAdmissibleRun { runs } => {
                write!(f, "no verdict: none of the {runs} runs was admissible")
            }
        }
    }
}

/// A progress report, delivered every so often during a campaign.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Runs done so far.
    pub done: u64,
    /// Runs planned in this shard.
    pub total: u64,
    /// Escapes so far.
    pub escapes: u64,
    /// Smallest σ margin so far over admissible runs (+∞ if none).
    pub worst_margin: f64,
    /// Runs per second so far.
    pub runs_per_s: f64,
}

/// Runs one candidate exactly as a campaign with `cfg` would (same target, mode, controller
/// and tolerance) and returns its outcome; classify it with [`Outcome::classify`]. The target is
/// prepared on every call (the reference design for the robot), so this is for single runs. A
/// candidate of the other kind than the target is [`FalsifyError::WrongTarget`].
pub fn evaluate(cfg: &CampaignConfig, cand: &Candidate) -> Result<Outcome, FalsifyError> {
    let tube = |_: usize| cfg.tube.as_ref().map(|t| t.rho.clone());
    Ok(evaluate_target(&cfg.target, cand, cfg.settings(), tube)?.outcome)
}

/// Prepares `target` and runs one candidate on it (a single run: [`evaluate`], [`replay`]). A
/// robot run is held against `tube(grid times of the target)`, when that is a tube.
fn evaluate_target(
    target: &Target,
    cand: &Candidate,
    how: RunSettings,
    tube: impl FnOnce(usize) -> Option<std::sync::Arc<[[f64; 2]]>>,
) -> Result<Evaluation, FalsifyError> {
    fn on<T: CampaignTarget>(
        t: &T,
        cand: &Candidate,
        how: RunSettings,
    ) -> Result<Evaluation, FalsifyError> {
        Ok(t.evaluate(T::candidate_of(cand)?, how))
    }
    match target {
        Target::Robot { sim, gains, scale } => on(
            &RobotTarget::prepare(*sim, *gains, scale)?.held_against(tube),
            cand,
            how,
        ),
        Target::Lti { spec, steps } => on(&LtiTarget::prepare(spec, *steps)?, cand, how),
        Target::Scenario { file, gains, scale } => on(
            &RobotTarget::prepare_file(file, *gains, how.mode, scale)?.held_against(tube),
            cand,
            how,
        ),
    }
}

/// Runs a campaign (or one shard of it) on the current rayon pool.
///
/// The configuration is checked first ([`CampaignConfig::validate`]: among others, a campaign
/// of zero runs and a shard without runs are errors), before the target is prepared.
///
/// Run indices 0..`runs` are grouped into tasks of [`Strategy`]'s size (1 for Monte Carlo); the
/// shard `i/K` takes the tasks whose index is ≡ i (mod K). `stop` is checked before every run:
/// once it is set, the remaining runs are skipped and the result has `complete: false`.
/// `progress` is called from worker threads every ~0.2 % of the runs, at least about once a
/// second while runs finish, and at the end.
pub fn run_campaign(
    cfg: &CampaignConfig,
    progress: impl Fn(Progress) + Sync,
    stop: &AtomicBool,
) -> Result<CampaignResult, FalsifyError> {
    let (shard, strategy) = cfg.checked()?;
    Ok(match &cfg.target {
        Target::Robot { sim, gains, scale } => {
            let t = robot_target(RobotTarget::prepare(*sim, *gains, scale)?, cfg)?;
            campaign::run_on(&t, cfg, shard, strategy, &progress, stop)
        }
        Target::Lti { spec, steps } => {
            let t = LtiTarget::prepare(spec, *steps)?;
            if cfg.mode != Mode::Certified && !t.has_paper_modes() {
                return Err(FalsifyError::Design(
                    "the paper's modes need a cooperative transform G, and this spec has none \
                     that verifies; certified mode runs the error hull alone"
                        .into(),
                ));
            }
            campaign::run_on(&t, cfg, shard, strategy, &progress, stop)
        }
        Target::Scenario { file, gains, scale } => {
            let t = robot_target(
                RobotTarget::prepare_file(file, *gains, cfg.mode, scale)?,
                cfg,
            )?;
            campaign::run_on(&t, cfg, shard, strategy, &progress, stop)
        }
    })
}

/// `t` with the campaign's start draw and tube; a tube of another grid is refused.
fn robot_target(t: RobotTarget, cfg: &CampaignConfig) -> Result<RobotTarget, FalsifyError> {
    if let Some(c) = &cfg.tube {
        if cfg.mode != Mode::Certified || cfg.controller != ControllerKind::Gfbtc {
            return Err(FalsifyError::BadTube(
                "a tube covers the certified GFBTC loop: run --tube in certified mode".into(),
            ));
        }
        if let Some(want) = &c.covers {
            same_loop(t.certified_loop(), want).map_err(FalsifyError::BadTube)?;
        }
    }
    let rho = cfg.tube.as_ref().map(|c| c.rho.clone());
    if let Some(r) = &rho {
        if r.len() != t.grid_times() {
            return Err(FalsifyError::BadTube(format!(
                "the tube has {} grid times, a run of this target {}",
                r.len(),
                t.grid_times()
            )));
        }
    }
    Ok(t.starting(cfg.initial).against(rho))
}

/// Why shards could not be merged.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MergeError {
    /// Nothing to merge.
    #[error("no results to merge")]
    Empty,
    /// A result has another format tag.
    #[error("result {index} has format {found:?}, expected {FORMAT:?}")]
    Format {
        /// Position in the input.
        index: usize,
        /// Its tag.
        found: String,
    },
    /// A result comes from another campaign.
    #[error("result {index} comes from another campaign (config differs from result 0)")]
    ConfigMismatch {
        /// Position in the input.
        index: usize,
    },
    /// A result belongs to a split into another number of shards.
    #[error("result {index} is shard {shard_index}/{found}, expected …/{expected}")]
    ShardCount {
        /// Position in the input.
        index: usize,
        /// Its shard index.
        shard_index: u64,
        /// Its shard count.
        found: u64,
        /// The count of result 0.
        expected: u64,
    },
    /// The same shard appears twice (overlapping shards).
    #[error("shard {shard}/{count} appears more than once")]
    Overlap {
        /// Shard index.
        shard: u64,
        /// Shard count.
        count: u64,
    },
    /// A shard is missing.
    #[error("shard {shard}/{count} is missing")]
    Missing {
        /// Shard index.
        shard: u64,
        /// Shard count.
        count: u64,
    },
}

/// Combines the shards 0/K … (K−1)/K of one campaign into the result of the whole campaign.
/// Checks that every result has the same format and configuration, the same K, and that the
/// shards are disjoint and complete. Counts and histograms add, the worst run and the witness
/// list are re-selected under the same total order as in a single run, so the merge equals the
/// unsharded campaign apart from [`Timing`] (whose wall times add).
pub fn merge(results: &[CampaignResult]) -> Result<CampaignResult, MergeError> {
    let first = results.first().ok_or(MergeError::Empty)?;
    let k = first.shard.count;
    let mut seen = vec![false; k as usize];
    for (i, r) in results.iter().enumerate() {
        if r.format != FORMAT {
            return Err(MergeError::Format {
                index: i,
                found: r.format.clone(),
            });
        }
        if r.config != first.config {
            return Err(MergeError::ConfigMismatch { index: i });
        }
        if r.shard.count != k || r.shard.index >= k {
            return Err(MergeError::ShardCount {
                index: i,
                shard_index: r.shard.index,
                found: r.shard.count,
                expected: k,
            });
        }
        let slot = &mut seen[r.shard.index as usize];
        if *slot {
            return Err(MergeError::Overlap {
                shard: r.shard.index,
                count: k,
            });
        }
        *slot = true;
    }
    if let Some(missing) = seen.iter().position(|s| !s) {
        return Err(MergeError::Missing {
            shard: missing as u64,
            count: k,
        });
    }
    let mut all = Tally::empty();
    let (mut wall, mut threads) = (0.0, 0);
    for r in results {
        all.absorb(r.tally.clone());
        wall += r.timing.wall_seconds;
        threads = threads.max(r.timing.threads);
    }
    let timing = Timing::new(all.runs, wall, threads);
    Ok(CampaignResult {
        format: FORMAT.into(),
        config: first.config.clone(),
        shard: Shard::ALL,
        tally: all,
        timing,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tracking score is minus the larger axis of the settled error (the whole run's when
    /// nothing settled), +∞ without a tracking record; the margin score is the margin.
    #[test]
    fn the_objectives_score_the_outcome() {
        let mut out = Outcome::failed("x".into());
        assert_eq!(Objective::Tracking.score(&out), f64::INFINITY);
        out.margin = 0.25;
        out.tracking = Some(RunTracking {
            all: [0.5, 0.75],
            settled: Some([0.125, 0.0625]),
        });
        assert_eq!(Objective::Margin.score(&out), 0.25);
        assert_eq!(Objective::Tracking.score(&out), -0.125);
        out.tracking = Some(RunTracking {
            all: [0.5, 0.75],
            settled: None,
        });
        assert_eq!(Objective::Tracking.score(&out), -0.75);
        assert_eq!(Objective::Tube.score(&out), f64::INFINITY);
        out.tube = Some(RunTube::of([(2.0, [0.5, 0.25])].into_iter(), &[[1.0, 1.0]]));
        assert_eq!(Objective::Tube.score(&out), -0.5);
        // Without a tube the objective is refused before anything runs.
        let mut c = CampaignConfig::robot(1, Mode::Certified);
        c.strategy = Strategy::Adversarial {
            restarts: 1,
            moves: 1,
        };
        c.objective = Objective::Tube;
        assert!(matches!(c.validate(), Err(FalsifyError::BadTube(_))));
    }

    /// A sample above ρ and a NaN error are violations, one exactly at ρ is not; the settled
    /// ratio looks at t ≥ 2 s only; rows beyond the tube are not compared.
    #[test]
    fn a_run_is_held_against_the_tube_sample_by_sample() {
        let rho = [[1.0, 2.0], [1.0, 2.0], [1.0, 2.0]];
        let errors = [
            (0.0, [1.0, 2.5]),
            (2.0, [0.5, f64::NAN]),
            (3.0, [0.25, 1.0]),
            (4.0, [9.0, 9.0]),
        ];
        let t = RunTube::of(errors.into_iter(), &rho);
        assert_eq!((t.samples, t.violations), (6, 2));
        let first = t.first_violation.unwrap();
        assert_eq!((first.sample, first.axis, first.error), (0, 1, 2.5));
        assert_eq!(t.worst_ratio, f64::INFINITY);
        assert_eq!(t.worst_ratio_settled, f64::INFINITY);
        let t = RunTube::of([(0.0, [0.5, 3.0]), (2.5, [0.75, 1.0])].into_iter(), &rho);
        assert_eq!((t.samples, t.violations), (4, 1));
        assert_eq!((t.worst_ratio, t.worst_ratio_settled), (1.5, 0.75));
    }
}

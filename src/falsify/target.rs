//! What a campaign attacks, as one trait (docs/design.md §7). A prepared [`CampaignTarget`] draws
//! candidate realizations, moves them and runs one; the campaign loop is generic over it. The
//! robot closed loop of section VII ([`super::robot`]) and an LTI observer spec
//! ([`super::lti`]) implement it.
//!
//! The two kinds meet only at the doors: a campaign's configuration names its kind once, and a
//! witness read from JSON holds a [`Candidate`] of either kind, which the target's
//! [`CampaignTarget::candidate_of`] accepts or rejects with a typed error. Inside the loop a
//! candidate always fits its target.

use std::fmt;

use serde::{Deserialize, Serialize, Serializer};

use super::lti::LtiRealization;
use super::FalsifyError;
use crate::robot::{AdmissibilityViolation, ViolationKind};
use crate::sim::{
    BoundCoverage, ControllerKind, Mode, Pattern, Realization, RunSummary, SplitMix64,
};

/// A target prepared once per campaign (reference design, observers, limits) and shared by
/// every run. Each run is a deterministic function of the target, the candidate and the
/// [`RunSettings`].
pub(crate) trait CampaignTarget: Sync {
    /// One realization of the uncertainty, fully describing a run.
    type Candidate: Clone + Send;

    /// A fresh random candidate from `rng` (the Monte Carlo generators of docs/design.md §7).
    fn draw(&self, rng: &mut SplitMix64) -> Self::Candidate;

    /// A local move from `cand`: one or a few parameters perturbed at a random scale, projected
    /// back into the planned limits (admissibility is still decided by the run).
    fn perturb(&self, cand: &Self::Candidate, rng: &mut SplitMix64) -> Self::Candidate;

    /// Runs one candidate. A run that cannot be completed is an [`Outcome`] with a failure,
    /// not an error: it is counted, and the campaign goes on.
    fn evaluate(&self, cand: &Self::Candidate, how: RunSettings) -> Evaluation;

    /// The kind of the target and of its candidates.
    const KIND: TargetKind;

    /// The candidate as a witness stores it.
    fn witness_candidate(cand: &Self::Candidate) -> Candidate;

    /// The candidate inside a witness's candidate, if that is of this target's kind.
    fn own_candidate(cand: &Candidate) -> Option<&Self::Candidate>;

    /// The candidate of a witness: [`FalsifyError::WrongTarget`] if it is of the other kind.
    fn candidate_of(cand: &Candidate) -> Result<&Self::Candidate, FalsifyError> {
        Self::own_candidate(cand).ok_or(FalsifyError::WrongTarget {
            expected: Self::KIND,
            found: cand.kind(),
        })
    }
}

/// What a run needs besides its target and candidate.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RunSettings {
    /// Certified, paper or paper-noise formulas.
    pub mode: Mode,
    /// Controller (robot only).
    pub controller: ControllerKind,
    /// An admissible run escapes when its σ margin is below −tolerance, or (robot) θ or v is
    /// outside its enclosure by more than it (the closed loop is run with it).
    pub tolerance: f64,
}

/// One evaluated run: its outcome and, for the robot, the closed loop's full summary.
pub(crate) struct Evaluation {
    /// How the run ended.
    pub outcome: Outcome,
    /// The summary of a completed robot run (`None` for LTI runs and failed runs).
    pub summary: Option<RunSummary>,
}

/// The kind of a target or candidate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum TargetKind {
    /// The robot closed loop.
    Robot,
    /// An LTI observer spec.
    Lti,
}

impl fmt::Display for TargetKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            TargetKind::Robot => "robot",
            TargetKind::Lti => "LTI",
        })
    }
}

/// A candidate of either target as a witness stores it, fully describing one run (a witness
/// replays it exactly).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
// A robot realization (336 bytes with its speed-proportional slip) is several times an LTI
// one; a candidate is built and moved once per run of milliseconds, so boxing buys nothing.
#[allow(clippy::large_enum_variant)]
pub enum Candidate {
    /// A robot realization of slip, disturbance and noise (src/sim/realization.rs).
    Robot(Realization),
    /// An LTI realization.
    Lti(LtiRealization),
}

impl Candidate {
    /// Which target the candidate is for.
    pub fn kind(&self) -> TargetKind {
        match self {
            Candidate::Robot(_) => TargetKind::Robot,
            Candidate::Lti(_) => TargetKind::Lti,
        }
    }
}

/// One of the three LTI signals.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Signal {
    /// The measurement noise η.
    Noise,
    /// The disturbance Δ.
    Disturbance,
    /// The input v.
    Input,
}

impl fmt::Display for Signal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Signal::Noise => "noise",
            Signal::Disturbance => "disturbance",
            Signal::Input => "input",
        })
    }
}

/// Why a candidate is not admissible. It is never an escape (docs/design.md §7); campaigns count
/// it under [`Inadmissible::key`]. Serialized as its message.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Inadmissible {
    /// Robot: a sample violates (22)–(25) or the noise bounds (the closed loop's exact check;
    /// the first violation of the run).
    Violation(AdmissibilityViolation),
    /// Robot: another reason the closed loop gave (σ(0) outside its box), in its words.
    ClosedLoop(String),
    /// LTI: σ(0) has `found` entries where the spec has `n` states.
    Sigma0Length {
        /// Entries of σ(0).
        found: usize,
        /// The spec's n.
        n: usize,
    },
    /// LTI: σ(0) is outside the initial box (decided exactly).
    Sigma0Outside,
    /// LTI: a signal's pattern is ill formed ([`Pattern::is_valid`]).
    InvalidPattern {
        /// Which signal.
        signal: Signal,
        /// Its pattern.
        pattern: Pattern,
    },
    /// LTI: the intra-period switch fraction θ is not in (0, 1).
    SwitchFraction,
}

impl Inadmissible {
    /// The histogram key of `CampaignResult`'s `inadmissible_reasons`: what was violated,
    /// without sample index and values (`v_t value`, `d_x change to the next sample`,
    /// `σ(0) outside the initial box`, `noise pattern invalid`, …).
    pub fn key(&self) -> String {
        match self {
            Inadmissible::Violation(v) => {
                let what = match v.kind {
                    ViolationKind::Amplitude => "value",
                    ViolationKind::Slope => "change to the next sample",
                };
                format!("{} {what}", v.quantity)
            }
            Inadmissible::InvalidPattern { signal, .. } => format!("{signal} pattern invalid"),
            Inadmissible::ClosedLoop(_)
            | Inadmissible::Sigma0Length { .. }
            | Inadmissible::Sigma0Outside
            | Inadmissible::SwitchFraction => self.to_string(),
        }
    }
}

impl fmt::Display for Inadmissible {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Inadmissible::Violation(v) => v.fmt(f),
            Inadmissible::ClosedLoop(reason) => f.write_str(reason),
            Inadmissible::Sigma0Length { found, n } => {
                write!(f, "sigma0 has {found} entries, n = {n}")
            }
            Inadmissible::Sigma0Outside => f.write_str("σ(0) outside the initial box"),
            Inadmissible::SwitchFraction => f.write_str("switch fraction θ outside (0, 1)"),
            Inadmissible::InvalidPattern { signal, pattern } => {
                write!(f, "{signal} pattern invalid: {pattern:?}")
            }
        }
    }
}

impl Serialize for Inadmissible {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// The samples of admissible runs at which the θ and v enclosures were informative: the heading
/// arc narrower than 2π, the speed interval bounded. A containment check of an uninformative
/// enclosure cannot fail, so it is no evidence; a campaign reports these counts beside its
/// θ/v escapes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct InformativeSamples {
    /// Samples checked.
    pub samples: u64,
    /// Of those, samples whose heading enclosure was informative.
    pub heading: u64,
    /// Of those, samples whose speed enclosure was informative.
    pub speed: u64,
}

impl InformativeSamples {
    /// Adds another count.
    pub fn add(&mut self, o: &InformativeSamples) {
        self.samples += o.samples;
        self.heading += o.heading;
        self.speed += o.speed;
    }
}

/// How one run ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Smallest σ containment margin over the run (negative = outside; −∞ for NaN).
    pub margin: f64,
    /// Samples where σ left its envelope by more than the run's tolerance.
    pub sigma_violations: u64,
    /// Samples where θ or v left its enclosure (robot only).
    pub theta_v_violations: u64,
    /// Periods whose interior points were checked against the observer's period box (LTI,
    /// certified mode; zero otherwise).
    pub between_checked: u64,
    /// Checked periods where a true state between samples left the period box by more than
    /// the run's tolerance.
    pub between_violations: u64,
    /// Smallest margin of the between-sample states to their period boxes (+∞ when none was
    /// checked).
    pub between_margin: f64,
    /// How many samples the θ/v containment could test (robot only; zero for LTI).
    pub informative: InformativeSamples,
    /// `None` if the realization is admissible, else the reason.
    pub inadmissible: Option<Inadmissible>,
    /// The run could not be completed (observer error), with the reason.
    pub failure: Option<String>,
    /// Robot: how often the samples of an admissible run came within 5 % of their bounds
    /// (zero samples for LTI runs and inadmissible or failed runs).
    pub coverage: BoundCoverage,
    /// Robot: the run's largest per-axis tracking error |x − x_d|, |y − y_d| (`None` for LTI
    /// runs and runs that were not completed).
    pub tracking: Option<RunTracking>,
    /// Robot campaigns with `--tube`: the run held against the certified tube, sample by
    /// sample (`None` otherwise).
    pub tube: Option<RunTube>,
}

/// One robot run held against a certified tube: at every grid time t_k both axes'
/// |σ_i(t_k) − σ_d,i(t_k)| against ρ_i(t_k) (a NaN error is a violation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunTube {
    /// Axis samples compared (two per grid time).
    pub samples: u64,
    /// Of those, samples with |σ_i − σ_d,i| > ρ_i (or NaN).
    pub violations: u64,
    /// The largest |σ_i − σ_d,i| / ρ_i over the run (how much of the tube the run used; +∞
    /// for a NaN error).
    pub worst_ratio: f64,
    /// The same over t ≥ [`crate::sim::TRACKING_FROM`] (0 without such a sample).
    pub worst_ratio_settled: f64,
    /// The first sample above the tube (in grid order, x before y), kept in the witness.
    pub first_violation: Option<TubeViolation>,
}

/// A sample of a run above the tube: grid index, axis and the two values (m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TubeViolation {
    /// The grid index k of t_k.
    pub sample: u64,
    /// 0 for x, 1 for y.
    pub axis: u8,
    /// |σ_i(t_k) − σ_d,i(t_k)| of the run (binary64, NaN possible).
    #[serde(with = "super::float")]
    pub error: f64,
    /// ρ_i(t_k) of the tube.
    #[serde(with = "super::float")]
    pub rho: f64,
}

impl RunTube {
    /// `errors` (t_k and |σ − σ_d| per axis, in grid order) against `rho[k]`, over the grid
    /// times both have.
    pub fn of(errors: impl Iterator<Item = (f64, [f64; 2])>, rho: &[[f64; 2]]) -> RunTube {
        let mut t = RunTube {
            samples: 0,
            violations: 0,
            worst_ratio: 0.0,
            worst_ratio_settled: 0.0,
            first_violation: None,
        };
        for (k, ((time, e), r)) in errors.zip(rho).enumerate() {
            for axis in 0..2 {
                t.samples += 1;
                if e[axis].is_nan() || e[axis] > r[axis] {
                    t.violations += 1;
                    t.first_violation.get_or_insert(TubeViolation {
                        sample: k as u64,
                        axis: axis as u8,
                        error: e[axis],
                        rho: r[axis],
                    });
                }
                let ratio = e[axis] / r[axis];
                let ratio = if ratio.is_nan() { f64::INFINITY } else { ratio };
                t.worst_ratio = t.worst_ratio.max(ratio);
                if time >= crate::sim::TRACKING_FROM {
                    t.worst_ratio_settled = t.worst_ratio_settled.max(ratio);
                }
            }
        }
        t
    }
}

/// The largest per-axis tracking errors of one robot run (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunTracking {
    /// Over every sample of the run.
    pub all: [f64; 2],
    /// Over the samples at t ≥ [`crate::sim::TRACKING_FROM`] (`None` if the run had none).
    pub settled: Option<[f64; 2]>,
}

/// The classification of an [`Outcome`] under a tolerance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Class {
    /// The run failed; it counts neither as admissible nor as an escape.
    Failed,
    /// The realization violates (22)–(25) or σ(0) is outside its box: never an escape.
    Inadmissible,
    /// Admissible and contained (σ margin ≥ −tolerance, θ and v contained).
    Contained,
    /// Admissible and escaped: σ margin < −tolerance, or θ/v left its enclosure.
    Escape,
}

/// A [`Class`] with the reason it rests on: the one rule behind [`Outcome::classify`].
pub(crate) enum Status<'a> {
    /// The run failed, with the reason.
    Failed(&'a str),
    /// The realization is inadmissible, with the reason.
    Inadmissible(&'a Inadmissible),
    /// Admissible and contained.
    Contained,
    /// Admissible and escaped.
    Escape,
}

impl Outcome {
    /// Classifies the run: inadmissible (or failed) runs are never escapes (docs/design.md §7).
    pub fn classify(&self, tolerance: f64) -> Class {
        match self.status(tolerance) {
            Status::Failed(_) => Class::Failed,
            Status::Inadmissible(_) => Class::Inadmissible,
            Status::Contained => Class::Contained,
            Status::Escape => Class::Escape,
        }
    }

    /// The classification with its reason: a failure first, then inadmissibility, then the
    /// escape test.
    pub(crate) fn status(&self, tolerance: f64) -> Status<'_> {
        if let Some(f) = &self.failure {
            Status::Failed(f)
        } else if let Some(r) = &self.inadmissible {
            Status::Inadmissible(r)
        } else if self.sigma_escape(tolerance)
            || self.theta_v_violations > 0
            || self.between_violations > 0
            || self.tube.is_some_and(|t| t.violations > 0)
        {
            Status::Escape
        } else {
            Status::Contained
        }
    }

    /// σ left its envelope by more than `tolerance` somewhere (NaN counts as outside).
    pub fn sigma_escape(&self, tolerance: f64) -> bool {
        self.margin.is_nan() || self.margin < -tolerance
    }

    /// A run that could not be completed.
    pub(crate) fn failed(reason: String) -> Self {
        Outcome {
            margin: f64::NAN,
            sigma_violations: 0,
            theta_v_violations: 0,
            between_checked: 0,
            between_violations: 0,
            between_margin: f64::INFINITY,
            informative: InformativeSamples::default(),
            inadmissible: None,
            failure: Some(reason),
            coverage: BoundCoverage::default(),
            tracking: None,
            tube: None,
        }
    }

    /// A candidate that was not run because it is inadmissible: it carries no information
    /// about soundness.
    pub(crate) fn not_run(reason: Inadmissible) -> Self {
        Outcome {
            margin: f64::NAN,
            sigma_violations: 0,
            theta_v_violations: 0,
            between_checked: 0,
            between_violations: 0,
            between_margin: f64::INFINITY,
            informative: InformativeSamples::default(),
            inadmissible: Some(reason),
            failure: None,
            coverage: BoundCoverage::default(),
            tracking: None,
            tube: None,
        }
    }
}

/// A standard normal deviate (Box–Muller), deterministic in the generator.
pub(super) fn normal(rng: &mut SplitMix64) -> f64 {
    let u1 = rng.unit().max(1e-300);
    let u2 = rng.unit();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// One of three step scales (coarse, medium, fine).
pub(super) fn scale(rng: &mut SplitMix64) -> f64 {
    [0.5, 0.1, 0.02][rng.below(3) as usize]
}

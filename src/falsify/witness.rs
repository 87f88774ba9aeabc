//! Replayable witnesses: everything needed to re-run one campaign run bit for bit.

use serde::{Deserialize, Serialize};

use super::robot::RobotTarget;
use super::target::{CampaignTarget, Candidate, Class, Inadmissible, Outcome, TubeViolation};
use super::{float, names, ConfigSummary, FalsifyError, Target, TargetSummary, FORMAT};
use crate::sim::{ControllerKind, Mode, RunSummary, Sample};
use std::sync::Arc;

/// One run of a campaign, self-contained: the campaign it came from (without the shard, which
/// does not affect any run), the run index, the full candidate realization, mode, controller and
/// what the campaign observed. [`replay`] re-runs it and reproduces `margin` exactly (the run
/// is a deterministic function of these fields; JSON numbers are written in shortest
/// round-trip form and read back to the same binary64 values).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Witness {
    /// Format tag (`gtrack-falsify/1`).
    pub format: String,
    /// The campaign that produced it.
    pub config: ConfigSummary,
    /// The run index within the campaign (its randomness derives from (seed, run)).
    pub run: u64,
    /// Observer/enclosure formulas (may be edited to replay the same realization in the other
    /// mode; read in any spelling of [`super::parse_mode`], e.g. `certified`).
    #[serde(deserialize_with = "names::mode")]
    pub mode: Mode,
    /// Controller (robot only; read in any spelling of [`super::parse_controller`]).
    #[serde(deserialize_with = "names::controller")]
    pub controller: ControllerKind,
    /// The realization of slip, disturbance and noise (robot) or of σ(0), Δ, η, v (LTI).
    pub candidate: Candidate,
    /// Smallest σ containment margin (negative = outside the envelope).
    #[serde(with = "float")]
    pub margin: f64,
    /// Samples where σ was outside by more than the tolerance.
    pub sigma_violations: u64,
    /// Samples where θ or v was outside its enclosure (robot only).
    pub theta_v_violations: u64,
    /// Periods where a true state between samples left the period box (LTI; 0 in witnesses
    /// written before the check existed).
    #[serde(default)]
    pub between_violations: u64,
    /// Whether the run is an escape (admissible, and σ or θ/v outside, or above the tube).
    pub escape: bool,
    /// A campaign with `--tube`: the run's first sample above the tube (absent otherwise).
    /// A replay holds the run against that one value of ρ and reproduces it bit for bit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tube_violation: Option<TubeViolation>,
}

impl Witness {
    pub(crate) fn new(
        config: &ConfigSummary,
        run: u64,
        candidate: Candidate,
        out: &Outcome,
    ) -> Self {
        Witness {
            format: FORMAT.into(),
            config: config.clone(),
            run,
            mode: config.mode,
            controller: config.controller,
            candidate,
            margin: out.margin,
            sigma_violations: out.sigma_violations,
            theta_v_violations: out.theta_v_violations,
            between_violations: out.between_violations,
            escape: out.classify(config.tolerance) == Class::Escape,
            tube_violation: out.tube.and_then(|t| t.first_violation),
        }
    }

    /// The tube a replay holds the run against: +∞ everywhere but at the recorded violation
    /// (`None` without one). `n` grid times.
    fn tube_stub(&self, n: usize) -> Option<Arc<[[f64; 2]]>> {
        let v = self.tube_violation?;
        let mut rho = vec![[f64::INFINITY; 2]; n];
        if let Some(row) = rho.get_mut(v.sample as usize) {
            row[usize::from(v.axis.min(1))] = v.rho;
        }
        Some(rho.into())
    }

    /// Pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self)
            // serde_json fails only on a map with non-string keys or a failing `Serialize` impl;
            // a witness has neither (non-finite margins are encoded as strings by `float`).
            .expect("a witness always serializes to JSON")
    }

    /// Reads a witness from JSON.
    pub fn from_json(text: &str) -> Result<Self, FalsifyError> {
        serde_json::from_str(text).map_err(|e| FalsifyError::Json(e.to_string()))
    }
}

/// The result of replaying a witness.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Replay {
    /// Smallest σ margin of the replayed run.
    #[serde(with = "float")]
    pub margin: f64,
    /// σ violations beyond the tolerance.
    pub sigma_violations: u64,
    /// θ/v violations (robot only).
    pub theta_v_violations: u64,
    /// Between-sample violations (LTI).
    pub between_violations: u64,
    /// `None` = admissible.
    pub inadmissible: Option<Inadmissible>,
    /// The replayed run is an escape under the witness's tolerance.
    pub escape: bool,
    /// The full summary of a robot run.
    pub summary: Option<RunSummary>,
    /// The replay is admissible (as every run a campaign keeps as a witness is), its margin
    /// equals the witness's margin bit for bit, and the violation counts and the escape flag
    /// agree.
    pub reproduced: bool,
}

impl Replay {
    /// The replay of `w` whose run ended with `out` (`summary` for a robot run): a failed run
    /// is [`FalsifyError::Observer`].
    fn of(w: &Witness, out: Outcome, summary: Option<RunSummary>) -> Result<Self, FalsifyError> {
        if let Some(f) = out.failure {
            return Err(FalsifyError::Observer(f));
        }
        let escape = out.classify(w.config.tolerance) == Class::Escape;
        let reproduced = out.inadmissible.is_none()
            && out.margin.to_bits() == w.margin.to_bits()
            && out.sigma_violations == w.sigma_violations
            && out.theta_v_violations == w.theta_v_violations
            && out.between_violations == w.between_violations
            && escape == w.escape
            && same_violation(out.tube.and_then(|t| t.first_violation), w.tube_violation);
        Ok(Replay {
            margin: out.margin,
            sigma_violations: out.sigma_violations,
            theta_v_violations: out.theta_v_violations,
            between_violations: out.between_violations,
            inadmissible: out.inadmissible,
            escape,
            summary,
            reproduced,
        })
    }

    /// Pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self)
            // As for a witness: string keys only, non-finite margins encoded by `float`, the
            // inadmissibility reason serialized as its message.
            .expect("a replay always serializes to JSON")
    }
}

/// The same first sample above the tube, bit for bit (a NaN error included, which `==` on the
/// floats would never call equal).
fn same_violation(a: Option<TubeViolation>, b: Option<TubeViolation>) -> bool {
    let key = |v: TubeViolation| (v.sample, v.axis, v.error.to_bits(), v.rho.to_bits());
    a.map(key) == b.map(key)
}

/// Re-runs a witness of either target (docs/design.md §7): same target, realization, mode and
/// controller, hence the same margin bit for bit. `reproduced` says whether it matched what the
/// campaign recorded. A candidate of the other kind than the witness's target is
/// [`FalsifyError::WrongTarget`]; a run that cannot be completed is [`FalsifyError::Observer`].
pub fn replay(w: &Witness) -> Result<Replay, FalsifyError> {
    let how = super::target::RunSettings {
        mode: w.mode,
        controller: w.controller,
        tolerance: w.config.tolerance,
    };
    let target = Target::from_summary(&w.config.target)?;
    let eval = super::evaluate_target(&target, &w.candidate, how, |n| w.tube_stub(n))?;
    Replay::of(w, eval.outcome, eval.summary)
}

/// Re-runs a robot witness to the end with a per-sample log (for `gtrack simulate --replay`
/// figures), as [`replay`] does otherwise: the run is the campaign's (which stops early only
/// when the realization is inadmissible, and a witness's never is), so `reproduced` means the
/// same. A witness of another target is [`FalsifyError::NotRobot`].
pub fn replay_robot(w: &Witness, log: &mut Vec<Sample>) -> Result<Replay, FalsifyError> {
    if !matches!(
        w.config.target,
        TargetSummary::Robot { .. } | TargetSummary::Scenario { .. }
    ) {
        return Err(FalsifyError::NotRobot);
    }
    let target = match Target::from_summary(&w.config.target)? {
        Target::Robot { sim, gains, scale } => RobotTarget::prepare(sim, gains, &scale)?,
        Target::Scenario { file, gains, scale } => {
            RobotTarget::prepare_file(&file, gains, w.mode, &scale)?
        }
        _ => return Err(FalsifyError::NotRobot),
    };
    let target = target.held_against(|n| w.tube_stub(n));
    let r = RobotTarget::candidate_of(&w.candidate)?;
    let summary = target
        .run(r, (w.mode, w.controller, w.config.tolerance), Some(log))
        .map_err(|e| FalsifyError::Observer(e.to_string()))?;
    let mut out = super::robot::outcome(&summary);
    target.hold(&mut out, log);
    Replay::of(w, out, Some(summary))
}

//! The robot closed loop of section VII as a campaign target: realizations of slip,
//! disturbance and noise inside (22)–(25), drawn by the generators of src/sim/realization.rs,
//! moved within the amplitude and slope limits, and run through [`run_with`] against the
//! reference (63)–(64) (docs/design.md §7).

use super::target::{
    normal, scale, CampaignTarget, Candidate, Evaluation, Inadmissible, InformativeSamples,
    Outcome, RunSettings, RunTracking, RunTube, TargetKind,
};
use super::{FalsifyError, InitialDraw};
use crate::exact::Rational;
use crate::reference::{design, DesignOptions, Reference, ReferenceSpec};
use crate::robot::UncertaintyBounds;
use crate::sim::{
    run_with, ControllerKind, Mode, ObserverGains, Realization, RealizationKind, RunOptions,
    RunSummary, Sample, Scenario, ScenarioFile, SimError, SplitMix64,
};
use std::sync::Arc;

/// Robot simulation 1 or 2, prepared: its scenario, the certified reference and the limits of
/// the local moves.
pub(crate) struct RobotTarget {
    /// The paper's gains (the paper's modes, and certified mode with `gains = paper`).
    scenario: Scenario,
    /// The scenario of certified mode.
    certified: Scenario,
    reference: Reference,
    limits: [ChannelLimit; 6],
    /// Where drawn runs start.
    initial: InitialDraw,
    /// The certified tube ρ(t_k) (per axis) every admissible run is held against, if any.
    tube: Option<Arc<[[f64; 2]]>>,
}

impl RobotTarget {
    /// The scenario of simulation `sim` (1 or 2) with its uncertainty bounds multiplied by
    /// `scale` (as `gtrack simulate --scale` does) and the paper's reference (63)–(64),
    /// designed and certified once.
    pub(crate) fn prepare(
        sim: u32,
        gains: ObserverGains,
        scale: &Rational,
    ) -> Result<Self, FalsifyError> {
        let (mut scenario, mut certified) = match sim {
            1 | 2 => (
                Scenario::paper(sim),
                Scenario::for_mode(sim, Mode::Certified, gains),
            ),
            other => return Err(FalsifyError::BadSimulation(other)),
        };
        for s in [&mut scenario, &mut certified] {
            s.bounds = s.bounds.scaled(scale).map_err(|e| FalsifyError::BadScale {
                scale: scale.to_string(),
                reason: e.to_string(),
            })?;
        }
        let reference = design(&ReferenceSpec::paper(), &DesignOptions::default())
            .map(|d| d.reference)
            .map_err(|e| FalsifyError::Reference(e.to_string()))?;
        let limits = channel_limits(&scenario.bounds);
        Ok(RobotTarget {
            scenario,
            certified,
            reference,
            limits,
            initial: InitialDraw::Fixed,
            tube: None,
        })
    }

    /// The closed loop of scenario `file` for a campaign in `mode` (certified mode with
    /// `gains`; the paper's modes with the file's paper set), its bounds times `scale`, and
    /// the file's reference,
    /// designed and certified once. A mode the file has no gain set for is
    /// [`FalsifyError::Spec`].
    pub(crate) fn prepare_file(
        file: &ScenarioFile,
        gains: ObserverGains,
        mode: Mode,
        scale: &Rational,
    ) -> Result<Self, FalsifyError> {
        let mut scenario = file
            .scenario(mode, Some(gains))
            .map_err(|e| FalsifyError::Spec(e.to_string()))?;
        scenario.bounds = scenario
            .bounds
            .scaled(scale)
            .map_err(|e| FalsifyError::BadScale {
                scale: scale.to_string(),
                reason: e.to_string(),
            })?;
        let reference = design(file.reference_spec(), &DesignOptions::default())
            .map(|d| d.reference)
            .map_err(|e| FalsifyError::Reference(e.to_string()))?;
        let limits = channel_limits(&scenario.bounds);
        Ok(RobotTarget {
            certified: scenario.clone(),
            scenario,
            reference,
            limits,
            initial: InitialDraw::Fixed,
            tube: None,
        })
    }

    /// One closed-loop run. Without a log it stops as soon as the realization is known to be
    /// inadmissible (such a run never counts); a logged run (a replay) always goes to the end,
    /// as [`crate::sim::run`] does.
    pub(crate) fn run(
        &self,
        r: &Realization,
        (mode, controller, tolerance): (Mode, ControllerKind, f64),
        log: Option<&mut Vec<Sample>>,
    ) -> Result<RunSummary, SimError> {
        let opts = RunOptions {
            stop_when_inadmissible: log.is_none(),
            tolerance,
            ..RunOptions::default()
        };
        let s = match mode {
            Mode::Certified => &self.certified,
            _ => &self.scenario,
        };
        match r.start {
            None => run_with(s, &self.reference, r, mode, controller, log, opts),
            Some(x0) => {
                let moved = Scenario { x0, ..s.clone() };
                run_with(&moved, &self.reference, r, mode, controller, log, opts)
            }
        }
    }

    /// The target with every run held against the tube `rho` (one row per grid time).
    pub(crate) fn against(mut self, rho: Option<Arc<[[f64; 2]]>>) -> Self {
        self.tube = rho;
        self
    }

    /// The target held against the tube `tube` gives for its number of grid times.
    pub(crate) fn held_against(self, tube: impl FnOnce(usize) -> Option<Arc<[[f64; 2]]>>) -> Self {
        let rho = tube(self.grid_times());
        self.against(rho)
    }

    /// Holds the admissible run of `log` against the target's tube, if it has one.
    pub(crate) fn hold(&self, out: &mut Outcome, log: &[Sample]) {
        if let (Some(rho), None) = (&self.tube, &out.inadmissible) {
            let errors = log
                .iter()
                .map(|x| (x.t, [0, 1].map(|i| (x.truth[i] - x.reference[i]).abs())));
            out.tube = Some(RunTube::of(errors, rho));
        }
    }

    /// The scenario of certified mode (bounds scaled) and the reference it tracks.
    pub(crate) fn certified_loop(&self) -> (&Scenario, &Reference) {
        (&self.certified, &self.reference)
    }

    /// The grid times of one run of the certified scenario (t_0 … t_N).
    pub(crate) fn grid_times(&self) -> usize {
        let s = &self.certified;
        (s.horizon / s.h.to_f64()).round() as usize + 1
    }

    /// The target with drawn runs starting as `initial` says.
    pub(crate) fn starting(mut self, initial: InitialDraw) -> Self {
        self.initial = initial;
        self
    }

    /// A true initial state [x, y, v, θ] of [`InitialDraw::Box`]: σ(0) inside the σ(0) box,
    /// drawn from ranges pulled in by 10⁻⁹ of their widths (the float σ(0) must stay in the
    /// exact box), v = x0[2].
    fn draw_start(&self, rng: &mut SplitMix64) -> [f64; 4] {
        let s = &self.scenario;
        let range = |axis: usize, j: usize| {
            let (lo, hi) = (
                s.sigma0[axis].lower[j].to_f64(),
                s.sigma0[axis].upper[j].to_f64(),
            );
            let pull = 1e-9 * (hi - lo);
            (lo + pull, hi - pull)
        };
        let mut pick = |(lo, hi): (f64, f64)| {
            let u = if rng.unit() < 0.5 {
                if rng.unit() < 0.5 {
                    0.0
                } else {
                    1.0
                }
            } else {
                rng.unit()
            };
            lo + u * (hi - lo)
        };
        let (x, y) = (pick(range(0, 0)), pick(range(1, 0)));
        let (vx, vy) = (range(0, 1), range(1, 1));
        let v = s.x0[2];
        let inside = |th: f64| {
            let (sn, cs) = th.sin_cos();
            let (a, b) = (v * cs, v * sn);
            a >= vx.0 && a <= vx.1 && b >= vy.0 && b <= vy.1
        };
        let th0 = s.x0[3];
        let reach = |dir: f64| heading_reach(|d| inside(th0 + dir * d));
        let (up, down) = (reach(1.0), reach(-1.0));
        let u = pick((-1.0, 1.0));
        let theta = if u >= 0.0 {
            th0 + u * up
        } else {
            th0 + u * down
        };
        [x, y, v, theta]
    }

    /// The move limits of channel `j` of `r`: a speed-proportional shape's target ranges over
    /// [−1, 1] with no rate limit (the generator enforces the rates), any other channel has
    /// the planned limits.
    fn limit(&self, r: &Realization, j: usize) -> ChannelLimit {
        if j < 2 && r.speed_slip.is_some() {
            SHAPE_LIMIT
        } else {
            self.limits[j]
        }
    }

    /// One local move of `r` (see [`CampaignTarget::perturb`]). A speed-proportional
    /// realization stays speed-proportional: its shapes' targets move within [−1, 1] and its
    /// headroom U within [[`MIN_HEADROOM`], [`MAX_HEADROOM`]].
    fn perturb_once(&self, r: &mut Realization, rng: &mut SplitMix64) {
        // A drawn start moves too (one move in 13; no draw at all for the scenario's x0).
        if r.start.is_some() && rng.below(13) == 0 {
            r.start = Some(self.draw_start(rng));
            return;
        }
        let s = scale(rng);
        match rng.below(12) {
            // The headroom U of speed-proportional slip (a no-op for time-function slip).
            11 => move_headroom(r, s, rng),
            // Switch a speed-proportional slip channel (v_t or v_s) off.
            10 => {
                let ch = &mut r.channels[rng.below(2) as usize];
                ch.centre = 0.0;
                ch.amplitude = 0.0;
            }
            // Channel parameters (most moves).
            0..=6 => {
                let j = rng.below(6) as usize;
                let lim = self.limit(r, j);
                let span = lim.hi - lim.lo;
                let ch = &mut r.channels[j];
                match rng.below(5) {
                    0 => ch.centre += s * span * normal(rng),
                    1 => ch.amplitude = (ch.amplitude + s * span * normal(rng)).abs(),
                    2 => ch.omega = (ch.omega * (2.0 * s * normal(rng)).exp()).clamp(1e-3, 50.0),
                    3 => ch.phase += s * std::f64::consts::TAU * normal(rng),
                    _ => {
                        ch.sat_gain = if ch.sat_gain > 0.0 && rng.unit() < 0.5 {
                            0.0
                        } else {
                            (ch.sat_gain.max(1.0) * (s * normal(rng)).exp()).clamp(1.0, 20.0)
                        }
                    }
                }
                project(ch, lim, r.ramp);
            }
            7 => {
                r.ramp = (r.ramp * (s * normal(rng)).exp()).clamp(0.5, 4.5);
                for j in 0..6 {
                    let lim = self.limit(r, j);
                    project(&mut r.channels[j], lim, r.ramp);
                }
            }
            8 => {
                // Noise: flip a level, or change the hold/switch period.
                match rng.below(3) {
                    0 => {
                        let i = rng.below(2) as usize;
                        r.noise_level[i] = -r.noise_level[i];
                    }
                    1 => {
                        let f = (2.0 * s * normal(rng)).exp();
                        if r.noise_switch > 0 {
                            r.noise_switch =
                                ((f64::from(r.noise_switch) * f).round() as u32).clamp(1, 5000);
                        } else {
                            r.noise_hold =
                                ((f64::from(r.noise_hold) * f).round() as u32).clamp(0, 5000);
                        }
                    }
                    _ => {
                        // Switch between constant, held-random and bang-bang noise.
                        match rng.below(3) {
                            0 => (r.noise_hold, r.noise_switch) = (0, 0),
                            1 => (r.noise_hold, r.noise_switch) = (1 + rng.below(200) as u32, 0),
                            _ => (r.noise_hold, r.noise_switch) = (0, 1 + rng.below(1000) as u32),
                        }
                    }
                }
            }
            _ => {
                // New random noise values (held-random noise draws from the seed).
                r.seed = rng.next_u64();
            }
        }
    }
}

impl CampaignTarget for RobotTarget {
    type Candidate = Realization;

    fn draw(&self, rng: &mut SplitMix64) -> Realization {
        let u = rng.unit();
        let kind = if u < 0.35 {
            RealizationKind::Smooth
        } else if u < 0.75 {
            RealizationKind::BangBang
        } else {
            RealizationKind::Adversarial
        };
        // Slip v_t, v_s proportional to the true speed, admissible by construction (also
        // where the speed passes through zero, as in the paper-mode loop).
        let mut r =
            Realization::draw_speed_proportional(kind, rng.next_u64(), &self.scenario.bounds);
        if self.initial == InitialDraw::Box {
            r.start = Some(self.draw_start(rng));
        }
        r
    }

    fn perturb(&self, cand: &Realization, rng: &mut SplitMix64) -> Realization {
        let mut r = cand.clone();
        let k = 1 + rng.below(3);
        for _ in 0..k {
            self.perturb_once(&mut r, rng);
        }
        r
    }

    fn evaluate(&self, r: &Realization, how: RunSettings) -> Evaluation {
        let settings = (how.mode, how.controller, how.tolerance);
        let mut log = self.tube.as_ref().map(|rho| Vec::with_capacity(rho.len()));
        match self.run(r, settings, log.as_mut()) {
            Ok(s) => {
                let mut outcome = outcome(&s);
                if let Some(log) = &log {
                    self.hold(&mut outcome, log);
                }
                Evaluation {
                    outcome,
                    summary: Some(s),
                }
            }
            Err(e) => Evaluation {
                outcome: Outcome::failed(e.to_string()),
                summary: None,
            },
        }
    }

    const KIND: TargetKind = TargetKind::Robot;

    fn witness_candidate(r: &Realization) -> Candidate {
        Candidate::Robot(r.clone())
    }

    fn own_candidate(cand: &Candidate) -> Option<&Realization> {
        match cand {
            Candidate::Robot(r) => Some(r),
            Candidate::Lti(_) => None,
        }
    }
}

/// The outcome of a completed run: its margins, and the closed loop's admissibility verdict
/// with the typed violation when there is one.
pub(super) fn outcome(s: &RunSummary) -> Outcome {
    let inadmissible = match (&s.violation, &s.inadmissible) {
        (Some(v), _) => Some(Inadmissible::Violation(*v)),
        (None, Some(reason)) => Some(Inadmissible::ClosedLoop(reason.clone())),
        (None, None) => None,
    };
    Outcome {
        margin: s.min_margin,
        sigma_violations: s.violations as u64,
        theta_v_violations: s.theta_v_violations as u64,
        between_checked: 0,
        between_violations: 0,
        between_margin: f64::INFINITY,
        informative: InformativeSamples {
            samples: s.samples as u64,
            heading: s.heading_informative as u64,
            speed: s.speed_informative as u64,
        },
        inadmissible,
        failure: None,
        coverage: s.coverage,
        tracking: Some(RunTracking {
            all: s.max_axis_error,
            settled: s.max_axis_error_settled,
        }),
        tube: None,
    }
}

/// Moves the headroom U of a speed-proportional realization log-normally within
/// [[`MIN_HEADROOM`], [`MAX_HEADROOM`]] (no draw and no change for time-function slip).
fn move_headroom(r: &mut Realization, s: f64, rng: &mut SplitMix64) {
    if let Some(sp) = &mut r.speed_slip {
        let moved = sp.headroom * (2.0 * s * normal(rng)).exp();
        sp.headroom = if moved.is_finite() {
            moved.clamp(MIN_HEADROOM, MAX_HEADROOM)
        } else {
            MAX_HEADROOM
        };
    }
}

/// Magnitude and rate limits of one channel, as used by the moves.
#[derive(Clone, Copy, Debug)]
struct ChannelLimit {
    /// Range of the shape c ± a (the ramp multiplies by [0, 1], and 0 is in the range).
    lo: f64,
    hi: f64,
    /// Bound on |q̇|.
    rate: f64,
}

/// The move limits of a speed-proportional shape's target: the range [−1, 1] (the gains
/// already keep a margin to γ₁, γ₂) and no rate limit (the generator enforces (23)).
const SHAPE_LIMIT: ChannelLimit = ChannelLimit {
    lo: -1.0,
    hi: 1.0,
    rate: f64::INFINITY,
};

/// Range of the headroom U (m/s²) under the moves: wider than the draws' ranges, so a chain can
/// trade admissibility for reach.
const MIN_HEADROOM: f64 = 0.02;
/// Upper end of the headroom range under the moves (m/s²).
const MAX_HEADROOM: f64 = 500.0;

/// Slip amplitude caps use this speed (m/s): above the planning speed of the generators, so
/// moves can push slip toward γ|v|; whether it stays below γ|v| is decided by the run.
const MOVE_SPEED_CAP: f64 = 1.5;

/// Safety factor keeping projected values strictly inside the bounds despite rounding.
const INSIDE: f64 = 0.999;

fn channel_limits(b: &UncertaintyBounds) -> [ChannelLimit; 6] {
    let g = |i: usize| b.gamma(i).to_f64();
    let lo = |i: usize| b.d_lower(i).to_f64().min(0.0);
    let hi = |i: usize| b.d_upper(i).to_f64().max(0.0);
    let sym = |m: f64, rate: f64| ChannelLimit {
        lo: -INSIDE * m,
        hi: INSIDE * m,
        rate: INSIDE * rate,
    };
    let rate = |i: usize| lo(i).abs().min(hi(i).abs());
    [
        sym(g(1) * MOVE_SPEED_CAP, g(4)),
        sym(g(2) * MOVE_SPEED_CAP, g(5)),
        sym(g(3), g(6)),
        ChannelLimit {
            lo: INSIDE * lo(1),
            hi: INSIDE * hi(1),
            rate: INSIDE * rate(4),
        },
        ChannelLimit {
            lo: INSIDE * lo(2),
            hi: INSIDE * hi(2),
            rate: INSIDE * rate(5),
        },
        ChannelLimit {
            lo: INSIDE * lo(3),
            hi: INSIDE * hi(3),
            rate: INSIDE * rate(6),
        },
    ]
}

/// Scales the channel so that c ± a stays in the limit range and the rate bound
/// 1.5/T_r·(|c| + a) + a·ω·max(K, 1) (the one of src/sim/realization.rs) stays below the limit.
fn project(ch: &mut crate::sim::Channel, lim: ChannelLimit, ramp: f64) {
    ch.amplitude = ch.amplitude.abs();
    if !ch.centre.is_finite() || !ch.amplitude.is_finite() {
        ch.centre = 0.0;
        ch.amplitude = 0.0;
    }
    if !ch.phase.is_finite() {
        ch.phase = 0.0;
    }
    ch.phase = ch.phase.rem_euclid(std::f64::consts::TAU);
    // Range: c + a ≤ hi and c − a ≥ lo, by shrinking the amplitude first, then the centre.
    let half = 0.5 * (lim.hi - lim.lo);
    ch.amplitude = ch.amplitude.min(half);
    ch.centre = ch
        .centre
        .clamp(lim.lo + ch.amplitude, lim.hi - ch.amplitude);
    let rate = 1.5 / ramp * (ch.centre.abs() + ch.amplitude)
        + ch.amplitude * ch.omega * ch.sat_gain.max(1.0);
    if rate > lim.rate && rate > 0.0 {
        let f = lim.rate / rate;
        ch.centre *= f;
        ch.amplitude *= f;
    }
}

/// The largest d ∈ [0, π] with `inside(d)`, by bisection from d = 0 (0 if `inside(0)` fails):
/// the directions of the σ(0) box's velocity range seen from x0's heading form one arc.
fn heading_reach(inside: impl Fn(f64) -> bool) -> f64 {
    if !inside(0.0) {
        return 0.0;
    }
    let (mut good, mut bad) = (0.0, std::f64::consts::PI);
    if inside(bad) {
        return bad;
    }
    for _ in 0..60 {
        let mid = 0.5 * (good + bad);
        if inside(mid) {
            good = mid;
        } else {
            bad = mid;
        }
    }
    good
}

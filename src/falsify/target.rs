//! What a campaign attacks: the robot closed loop of section VII or an LTI observer spec, the
//! candidate realizations of each, how they are drawn and moved, and how one candidate is
//! evaluated and classified (DESIGN.md §7).

use serde::{Deserialize, Serialize};

use super::FalsifyError;
use crate::exact::Rational;
use crate::interval::{from_rational, Interval};
use crate::observer::{certify, Formulas, Observer, ObserverMatrices, ObserverSpec, RBox};
use crate::reference::{design, DesignOptions, Reference, ReferenceSpec};
use crate::robot::UncertaintyBounds;
use crate::sim::{
    run_containment, run_with, BoxSignal, ControllerKind, LinearPlant, Mode, Pattern, Realization,
    RealizationKind, RunOptions, RunSummary, Sample, Scenario, SplitMix64,
};

/// A pattern of an LTI disturbance, noise or input signal inside its box (a serializable mirror
/// of [`Pattern`], plus the constant at the lower bound).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum PatternSpec {
    /// Uniform random values held for 1..=`max_hold` steps.
    RandomHold {
        /// Longest hold (steps, ≥ 1).
        max_hold: u32,
    },
    /// Upper bound for `high` steps, lower bound for `low` steps, repeated (`high + low ≥ 1`).
    BangBang {
        /// Steps at the upper bound.
        high: u32,
        /// Steps at the lower bound.
        low: u32,
    },
    /// Constant at the upper bound.
    Upper,
    /// Constant at the lower bound.
    Lower,
    /// Constant zero (clamped into the box).
    Zero,
}

impl PatternSpec {
    fn to_pattern(self) -> Pattern {
        match self {
            PatternSpec::RandomHold { max_hold } => Pattern::RandomHold { max_hold },
            PatternSpec::BangBang { high, low } => Pattern::BangBang { high, low },
            PatternSpec::Upper => Pattern::Upper,
            PatternSpec::Lower => Pattern::BangBang { high: 0, low: 1 },
            PatternSpec::Zero => Pattern::Zero,
        }
    }

    fn valid(self) -> bool {
        match self {
            PatternSpec::RandomHold { max_hold } => max_hold >= 1,
            PatternSpec::BangBang { high, low } => u64::from(high) + u64::from(low) >= 1,
            _ => true,
        }
    }
}

/// One signal of an LTI realization: a pattern and the seed of its random values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SignalSpec {
    /// The pattern.
    pub pattern: PatternSpec,
    /// Seed of [`Pattern::RandomHold`]'s values (unused by the other patterns).
    pub seed: u64,
}

/// A realization of the LTI case: the true σ(0) and the disturbance, noise and input signals.
/// Every value the signals produce lies in its (inward-rounded) box, so admissibility reduces
/// to σ(0) ∈ initial box, decided exactly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LtiRealization {
    /// The true initial state σ(0) (length n).
    pub sigma0: Vec<f64>,
    /// Δ_k inside the spec's disturbance box.
    pub disturbance: SignalSpec,
    /// η_k inside the spec's noise box.
    pub noise: SignalSpec,
    /// v_k inside the spec's input box (v ≡ 0 when the spec has none).
    pub input: SignalSpec,
}

/// A candidate of either target, fully describing one run (a witness stores it and replays it
/// exactly).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Candidate {
    /// A robot realization of slip, disturbance and noise (src/sim/realization.rs).
    Robot(Realization),
    /// An LTI realization.
    Lti(LtiRealization),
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
    /// `None` if the realization is admissible, else the reason.
    pub inadmissible: Option<String>,
    /// The run could not be completed (observer error), with the reason.
    pub failure: Option<String>,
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

impl Outcome {
    /// Classifies the run: inadmissible (or failed) runs are never escapes (DESIGN.md §7).
    pub fn classify(&self, tolerance: f64) -> Class {
        if self.failure.is_some() {
            Class::Failed
        } else if self.inadmissible.is_some() {
            Class::Inadmissible
        } else if self.sigma_escape(tolerance) || self.theta_v_violations > 0 {
            Class::Escape
        } else {
            Class::Contained
        }
    }

    /// σ left its envelope by more than `tolerance` somewhere (NaN counts as outside).
    pub fn sigma_escape(&self, tolerance: f64) -> bool {
        self.margin.is_nan() || self.margin < -tolerance
    }

    fn from_summary(s: &RunSummary) -> Self {
        Outcome {
            margin: s.min_margin,
            sigma_violations: s.violations as u64,
            theta_v_violations: s.theta_v_violations as u64,
            inadmissible: s.inadmissible.clone(),
            failure: None,
        }
    }
}

/// Everything a campaign prepares once and shares between runs.
pub(crate) enum Prepared {
    Robot(Box<RobotTarget>),
    Lti(Box<LtiTarget>),
}

pub(crate) struct RobotTarget {
    pub scenario: Scenario,
    pub reference: Reference,
    limits: [ChannelLimit; 6],
}

pub(crate) struct LtiTarget {
    n: usize,
    plant: LinearPlant,
    sampled: Observer,
    paper: Observer,
    paper_noise: Observer,
    initial: RBox,
    init_lo: Vec<f64>,
    init_hi: Vec<f64>,
    disturbance: RBox,
    noise: RBox,
    input: Option<RBox>,
    delta_box: Vec<Interval>,
    steps: usize,
}

/// The scenario of robot simulation `sim` (1 or 2).
pub(crate) fn scenario(sim: u32) -> Result<Scenario, FalsifyError> {
    match sim {
        1 | 2 => Ok(Scenario::paper(sim)),
        other => Err(FalsifyError::BadSimulation(other)),
    }
}

/// The paper's reference (63)–(64), designed and certified once.
pub(crate) fn paper_reference() -> Result<Reference, FalsifyError> {
    design(&ReferenceSpec::paper(), &DesignOptions::default())
        .map(|d| d.reference)
        .map_err(|e| FalsifyError::Reference(e.to_string()))
}

impl Prepared {
    pub(crate) fn robot(sim: u32) -> Result<Self, FalsifyError> {
        let scenario = scenario(sim)?;
        let reference = paper_reference()?;
        let limits = channel_limits(&scenario.bounds);
        Ok(Prepared::Robot(Box::new(RobotTarget {
            scenario,
            reference,
            limits,
        })))
    }

    pub(crate) fn lti(spec: &ObserverSpec, steps: usize) -> Result<Self, FalsifyError> {
        let cert = certify(spec);
        let design = cert.design.ok_or_else(|| {
            let failed: Vec<String> = cert
                .claims
                .iter()
                .filter(|c| !matches!(c.verdict, crate::VerdictLabel::Certified))
                .map(|c| format!("{}: {}", c.name, c.detail))
                .collect();
            FalsifyError::Design(failed.join("; "))
        })?;
        let obs = |e: crate::observer::ObserverError| FalsifyError::Observer(e.to_string());
        let mx = ObserverMatrices {
            a: &spec.a,
            b: &spec.b,
            c: &spec.c,
            l: &design.l,
            g: &design.g,
            h: &spec.sample_period,
            noise: &spec.noise,
        };
        let sampled = Observer::new(&mx, Formulas::CERTIFIED).map_err(obs)?;
        let paper = Observer::new(&mx, Formulas::PAPER).map_err(obs)?;
        let paper_noise = Observer::new(&mx, Formulas::PAPER_NOISE).map_err(obs)?;
        let n = spec.n();
        let plant = LinearPlant::new(
            &spec.a,
            &spec.b,
            &spec.c,
            &spec.sample_period,
            &vec![0.0; n],
        )
        .map_err(|e| FalsifyError::Observer(e.to_string()))?;
        let init_lo = spec
            .initial
            .lower
            .iter()
            .map(|q| from_rational(q).sup())
            .collect();
        let init_hi = spec
            .initial
            .upper
            .iter()
            .map(|q| from_rational(q).inf())
            .collect();
        Ok(Prepared::Lti(Box::new(LtiTarget {
            n,
            plant,
            sampled,
            paper,
            paper_noise,
            initial: spec.initial.clone(),
            init_lo,
            init_hi,
            disturbance: spec.disturbance.clone(),
            noise: spec.noise.clone(),
            input: spec.input.clone(),
            delta_box: box_intervals(&spec.disturbance),
            steps,
        })))
    }

    /// Runs one candidate. A candidate of the wrong kind is a failure, not a panic.
    pub(crate) fn evaluate(
        &self,
        cand: &Candidate,
        mode: Mode,
        controller: ControllerKind,
        tolerance: f64,
    ) -> Outcome {
        match (self, cand) {
            (Prepared::Robot(t), Candidate::Robot(r)) => match t.run(r, mode, controller, None) {
                Ok(s) => Outcome::from_summary(&s),
                Err(e) => failed(e.to_string()),
            },
            (Prepared::Lti(t), Candidate::Lti(r)) => t.evaluate(r, mode, tolerance),
            _ => failed("candidate does not match the target".into()),
        }
    }

    /// A fresh random candidate from `rng` (the Monte Carlo generators of DESIGN.md §7).
    pub(crate) fn draw(&self, rng: &mut SplitMix64) -> Candidate {
        match self {
            Prepared::Robot(t) => {
                let u = rng.unit();
                let kind = if u < 0.4 {
                    RealizationKind::Smooth
                } else if u < 0.8 {
                    RealizationKind::BangBang
                } else {
                    RealizationKind::Adversarial
                };
                let mut r = Realization::draw(kind, rng.next_u64(), &t.scenario.bounds);
                // (22) bounds v_t, v_s by γ|v|: a run whose true speed passes through zero (the
                // paper-mode loop reverses) is admissible only if these two channels vanish
                // there. A third of the draws therefore switch them off; w_s, d and η stay.
                if rng.unit() < SPEED_SLIP_OFF {
                    for ch in &mut r.channels[..2] {
                        ch.centre = 0.0;
                        ch.amplitude = 0.0;
                    }
                }
                Candidate::Robot(r)
            }
            Prepared::Lti(t) => Candidate::Lti(t.draw(rng)),
        }
    }

    /// A local move from `cand`: one or a few parameters perturbed at a random scale, the
    /// result projected back into the planned amplitude and slope limits (admissibility is
    /// still decided by the run).
    pub(crate) fn perturb(&self, cand: &Candidate, rng: &mut SplitMix64) -> Candidate {
        match (self, cand) {
            (Prepared::Robot(t), Candidate::Robot(r)) => {
                let mut r = r.clone();
                let k = 1 + rng.below(3);
                for _ in 0..k {
                    t.perturb(&mut r, rng);
                }
                Candidate::Robot(r)
            }
            (Prepared::Lti(t), Candidate::Lti(r)) => {
                let mut r = r.clone();
                let k = 1 + rng.below(2);
                for _ in 0..k {
                    t.perturb(&mut r, rng);
                }
                Candidate::Lti(r)
            }
            _ => cand.clone(),
        }
    }
}

fn failed(reason: String) -> Outcome {
    Outcome {
        margin: f64::NAN,
        sigma_violations: 0,
        theta_v_violations: 0,
        inadmissible: None,
        failure: Some(reason),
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

/// Fraction of robot draws with the speed-proportional slip channels v_t, v_s switched off.
pub const SPEED_SLIP_OFF: f64 = 1.0 / 3.0;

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

/// A standard normal deviate (Box–Muller), deterministic in the generator.
fn normal(rng: &mut SplitMix64) -> f64 {
    let u1 = rng.unit().max(1e-300);
    let u2 = rng.unit();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// One of three step scales (coarse, medium, fine).
fn scale(rng: &mut SplitMix64) -> f64 {
    [0.5, 0.1, 0.02][rng.below(3) as usize]
}

impl RobotTarget {
    pub(crate) fn run(
        &self,
        r: &Realization,
        mode: Mode,
        controller: ControllerKind,
        log: Option<&mut Vec<Sample>>,
    ) -> Result<RunSummary, crate::sim::SimError> {
        // An inadmissible run never counts: stop it as soon as that is known. A logged run
        // (a replay) always goes to the end.
        let opts = RunOptions {
            stop_when_inadmissible: log.is_none(),
            ..RunOptions::default()
        };
        run_with(
            &self.scenario,
            &self.reference,
            r,
            mode,
            controller,
            log,
            opts,
        )
    }

    fn perturb(&self, r: &mut Realization, rng: &mut SplitMix64) {
        let s = scale(rng);
        match rng.below(11) {
            // Switch a speed-proportional slip channel (v_t or v_s) off.
            10 => {
                let ch = &mut r.channels[rng.below(2) as usize];
                ch.centre = 0.0;
                ch.amplitude = 0.0;
            }
            // Channel parameters (most moves).
            0..=6 => {
                let j = rng.below(6) as usize;
                let lim = self.limits[j];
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
                for (ch, lim) in r.channels.iter_mut().zip(self.limits) {
                    project(ch, lim, r.ramp);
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

/// Scales the channel so that c ± a stays in the limit range and the rate bound
/// 1.5/T_r·(|c| + a) + a·ω·max(K, 1) (the one of src/sim/realization.rs) stays below the limit.
fn project(ch: &mut crate::sim::realization::Channel, lim: ChannelLimit, ramp: f64) {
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

impl LtiTarget {
    fn draw(&self, rng: &mut SplitMix64) -> LtiRealization {
        let corner = rng.unit() < 0.3;
        let sigma0 = (0..self.n)
            .map(|i| {
                let (lo, hi) = (self.init_lo[i], self.init_hi[i]);
                if corner {
                    if rng.unit() < 0.5 {
                        lo
                    } else {
                        hi
                    }
                } else {
                    rng.uniform(lo, hi.max(lo))
                }
            })
            .collect();
        let noise = SignalSpec {
            pattern: random_pattern(rng, [0.2, 0.5, 0.75, 0.875]),
            seed: rng.next_u64(),
        };
        let disturbance = SignalSpec {
            pattern: random_pattern(rng, [0.2, 0.4, 0.6, 0.8]),
            seed: rng.next_u64(),
        };
        let input = SignalSpec {
            pattern: if self.input.is_some() {
                random_pattern(rng, [0.2, 0.4, 0.6, 0.8])
            } else {
                PatternSpec::Zero
            },
            seed: rng.next_u64(),
        };
        LtiRealization {
            sigma0,
            disturbance,
            noise,
            input,
        }
    }

    fn perturb(&self, r: &mut LtiRealization, rng: &mut SplitMix64) {
        let s = scale(rng);
        match rng.below(4) {
            0 if self.n > 0 => {
                let i = rng.below(self.n as u64) as usize;
                let (lo, hi) = (self.init_lo[i], self.init_hi[i].max(self.init_lo[i]));
                r.sigma0[i] = (r.sigma0[i] + s * (hi - lo) * normal(rng)).clamp(lo, hi);
            }
            1 => move_signal(&mut r.noise, rng, s),
            2 => move_signal(&mut r.disturbance, rng, s),
            _ => {
                if self.input.is_some() {
                    move_signal(&mut r.input, rng, s)
                } else {
                    move_signal(&mut r.noise, rng, s)
                }
            }
        }
    }

    /// Admissibility: σ(0) in the initial box (exactly) and valid patterns.
    fn admissible(&self, r: &LtiRealization) -> Option<String> {
        if r.sigma0.len() != self.n {
            return Some(format!(
                "sigma0 has {} entries, n = {}",
                r.sigma0.len(),
                self.n
            ));
        }
        let inside = r
            .sigma0
            .iter()
            .zip(self.initial.lower.iter().zip(&self.initial.upper))
            .all(|(x, (l, u))| Rational::from_f64(*x).is_some_and(|q| q >= *l && q <= *u));
        if !inside {
            return Some("σ(0) outside the initial box".into());
        }
        for (name, sig) in [
            ("noise", &r.noise),
            ("disturbance", &r.disturbance),
            ("input", &r.input),
        ] {
            if !sig.pattern.valid() {
                return Some(format!("{name} pattern invalid: {:?}", sig.pattern));
            }
        }
        None
    }

    fn evaluate(&self, r: &LtiRealization, mode: Mode, tolerance: f64) -> Outcome {
        let inadmissible = self.admissible(r);
        if inadmissible.is_some() {
            // Not run: an inadmissible candidate carries no information about soundness.
            return Outcome {
                margin: f64::NAN,
                sigma_violations: 0,
                theta_v_violations: 0,
                inadmissible,
                failure: None,
            };
        }
        let mut plant = self.plant.clone();
        plant.state.copy_from_slice(&r.sigma0);
        let mut dist = BoxSignal::new(
            &self.disturbance,
            r.disturbance.pattern.to_pattern(),
            r.disturbance.seed,
        );
        let mut noise = BoxSignal::new(&self.noise, r.noise.pattern.to_pattern(), r.noise.seed);
        let mut input_sig = self
            .input
            .as_ref()
            .map(|b| BoxSignal::new(b, r.input.pattern.to_pattern(), r.input.seed));
        let input = |_k: usize, _y: &[f64], v: &mut [f64]| match input_sig.as_mut() {
            Some(sig) => v.copy_from_slice(sig.advance()),
            None => v.iter_mut().for_each(|x| *x = 0.0),
        };
        let res = match mode {
            Mode::Certified => {
                let mut o = self.sampled.clone();
                run_containment(
                    &mut o,
                    &mut plant,
                    &self.initial,
                    &self.delta_box,
                    &mut dist,
                    &mut noise,
                    self.steps,
                    input,
                    tolerance,
                )
            }
            Mode::Paper => {
                let mut o = self.paper.clone();
                run_containment(
                    &mut o,
                    &mut plant,
                    &self.initial,
                    &self.delta_box,
                    &mut dist,
                    &mut noise,
                    self.steps,
                    input,
                    tolerance,
                )
            }
            Mode::PaperNoise => {
                let mut o = self.paper_noise.clone();
                run_containment(
                    &mut o,
                    &mut plant,
                    &self.initial,
                    &self.delta_box,
                    &mut dist,
                    &mut noise,
                    self.steps,
                    input,
                    tolerance,
                )
            }
        };
        match res {
            Ok(c) => Outcome {
                margin: c.worst_margin,
                sigma_violations: c.violations as u64,
                theta_v_violations: 0,
                inadmissible: None,
                failure: None,
            },
            Err(e) => failed(e.to_string()),
        }
    }
}

/// A random pattern; `cuts` are the cumulative probabilities of bang-bang, random hold, upper,
/// lower (the rest is zero).
fn random_pattern(rng: &mut SplitMix64, cuts: [f64; 4]) -> PatternSpec {
    let u = rng.unit();
    if u < cuts[0] {
        PatternSpec::Zero
    } else if u < cuts[1] {
        PatternSpec::BangBang {
            high: 1 + rng.below(1000) as u32,
            low: 1 + rng.below(1000) as u32,
        }
    } else if u < cuts[2] {
        PatternSpec::RandomHold {
            max_hold: 1 + rng.below(200) as u32,
        }
    } else if u < cuts[3] {
        PatternSpec::Upper
    } else {
        PatternSpec::Lower
    }
}

fn move_signal(sig: &mut SignalSpec, rng: &mut SplitMix64, s: f64) {
    let stretch = |x: u32, rng: &mut SplitMix64| {
        ((f64::from(x.max(1)) * (2.0 * s * normal(rng)).exp()).round() as u32).clamp(1, 5000)
    };
    match (sig.pattern, rng.below(4)) {
        (PatternSpec::BangBang { high, low }, 0 | 1) => {
            sig.pattern = PatternSpec::BangBang {
                high: stretch(high, rng),
                low,
            }
        }
        (PatternSpec::BangBang { high, low }, 2) => {
            sig.pattern = PatternSpec::BangBang {
                high,
                low: stretch(low, rng),
            }
        }
        (PatternSpec::RandomHold { max_hold }, 0 | 1) => {
            sig.pattern = PatternSpec::RandomHold {
                max_hold: stretch(max_hold, rng),
            }
        }
        (PatternSpec::RandomHold { .. }, 2) => sig.seed = rng.next_u64(),
        _ => sig.pattern = random_pattern(rng, [0.1, 0.6, 0.75, 0.9]),
    }
}

/// Intervals of an exact box (outward).
fn box_intervals(b: &RBox) -> Vec<Interval> {
    b.lower
        .iter()
        .zip(&b.upper)
        .map(|(l, u)| from_rational(l).convex_hull(from_rational(u)))
        .collect()
}

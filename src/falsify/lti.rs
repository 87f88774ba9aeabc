//! An LTI observer spec as a campaign target (the observer issue's containment case): the
//! true σ(0) inside the initial box and disturbance, noise and input signals inside their boxes
//! ([`Pattern`], [`BoxSignal`]), run through [`run_containment`] against the observer of the
//! campaign's mode (docs/design.md §7). Every value a signal produces lies in its inward-rounded box,
//! so admissibility reduces to σ(0) ∈ initial box, decided exactly, and well-formed patterns.

use serde::{Deserialize, Serialize};

use super::target::{
    normal, scale, CampaignTarget, Candidate, Evaluation, Inadmissible, InformativeSamples,
    Outcome, RunSettings, Signal, TargetKind,
};
use super::FalsifyError;
use crate::exact::Rational;
use crate::interval::{from_rational, Interval};
use crate::observer::hull::{DeltaMode, HullObserver};
use crate::observer::{
    certify, Certification, IntervalObserver, Observer, ObserverError, ObserverMatrices,
    ObserverSpec, RBox, TightObserver,
};
use crate::sim::{
    run_containment_switched, BoundCoverage, BoxSignal, Containment, Disturbance, LinearPlant,
    Mode, Pattern, SplitMix64, SwitchError,
};

/// One signal of an LTI realization: a pattern and the seed of its random values.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SignalSpec {
    /// The pattern.
    pub pattern: Pattern,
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
    /// Intra-period switching of Δ: `None` (witnesses written before it existed) holds Δ_k
    /// over each period.
    #[serde(default)]
    pub switch: Option<IntraSwitch>,
}

/// Δ switching inside every period: [`LtiRealization::disturbance`] on [t_k, t_k + θh), then
/// `second` (inside the same box) on [t_k + θh, t_k + h).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IntraSwitch {
    /// The switch fraction θ ∈ (0, 1).
    pub theta: f64,
    /// Δ over the second part of each period.
    pub second: SignalSpec,
}

/// An LTI spec, prepared: its certified observers, the discretized plant and the boxes.
pub(crate) struct LtiTarget {
    n: usize,
    plant: LinearPlant,
    observers: LtiObservers,
    initial: RBox,
    init_lo: Vec<f64>,
    init_hi: Vec<f64>,
    disturbance: RBox,
    noise: RBox,
    input: Option<RBox>,
    delta_box: Vec<Interval>,
    steps: usize,
}

impl LtiTarget {
    /// Certifies the spec's design (G, E Metzler and Hurwitz), builds its observers and
    /// discretizes the plant, for runs of `steps` sample periods.
    pub(crate) fn prepare(spec: &ObserverSpec, steps: usize) -> Result<Self, FalsifyError> {
        let certification = certified(spec)?;
        let observers = LtiObservers::new(spec, &certification)?;
        let n = spec.n();
        let plant = LinearPlant::new(
            &spec.a,
            &spec.b,
            &spec.c,
            &spec.sample_period,
            &vec![0.0; n],
        )
        .map_err(|e| FalsifyError::Observer(e.to_string()))?;
        let inward = |b: &RBox| -> (Vec<f64>, Vec<f64>) {
            let lo = b.lower.iter().map(|q| from_rational(q).sup()).collect();
            let hi = b.upper.iter().map(|q| from_rational(q).inf()).collect();
            (lo, hi)
        };
        let (init_lo, init_hi) = inward(&spec.initial);
        Ok(LtiTarget {
            n,
            plant,
            observers,
            initial: spec.initial.clone(),
            init_lo,
            init_hi,
            disturbance: spec.disturbance.clone(),
            noise: spec.noise.clone(),
            input: spec.input.clone(),
            delta_box: box_intervals(&spec.disturbance),
            steps,
        })
    }

    /// `true` when the spec has a Metzler design, so that the paper's modes can run.
    pub(crate) fn has_paper_modes(&self) -> bool {
        self.observers.paper.is_some()
    }

    /// Admissibility: σ(0) of length n in the initial box (decided exactly) and well-formed
    /// patterns.
    fn admissible(&self, r: &LtiRealization) -> Result<(), Inadmissible> {
        if r.sigma0.len() != self.n {
            return Err(Inadmissible::Sigma0Length {
                found: r.sigma0.len(),
                n: self.n,
            });
        }
        let inside = r
            .sigma0
            .iter()
            .zip(self.initial.lower.iter().zip(&self.initial.upper))
            .all(|(x, (l, u))| Rational::from_f64(*x).is_some_and(|q| q >= *l && q <= *u));
        if !inside {
            return Err(Inadmissible::Sigma0Outside);
        }
        if r.switch
            .as_ref()
            .is_some_and(|s| !(s.theta > 0.0 && s.theta < 1.0))
        {
            return Err(Inadmissible::SwitchFraction);
        }
        let second = r.switch.as_ref().map(|s| (Signal::Disturbance, &s.second));
        for (signal, spec) in [
            (Signal::Noise, &r.noise),
            (Signal::Disturbance, &r.disturbance),
            (Signal::Input, &r.input),
        ]
        .into_iter()
        .chain(second)
        {
            if !spec.pattern.is_valid() {
                return Err(Inadmissible::InvalidPattern {
                    signal,
                    pattern: spec.pattern.clone(),
                });
            }
        }
        Ok(())
    }

    /// One local move of `r` (see [`CampaignTarget::perturb`]).
    fn perturb_once(&self, r: &mut LtiRealization, rng: &mut SplitMix64) {
        let s = scale(rng);
        match rng.below(4) {
            0 if self.n > 0 => {
                let i = rng.below(self.n as u64) as usize;
                let (lo, hi) = (self.init_lo[i], self.init_hi[i].max(self.init_lo[i]));
                r.sigma0[i] = (r.sigma0[i] + s * (hi - lo) * normal(rng)).clamp(lo, hi);
            }
            1 => move_signal(&mut r.noise, rng, s),
            2 => match r.switch.as_mut() {
                Some(sw) if rng.unit() < 0.5 => {
                    if rng.unit() < 0.5 {
                        move_signal(&mut sw.second, rng, s)
                    } else {
                        sw.theta = (sw.theta + s * normal(rng)).clamp(1e-3, 1.0 - 1e-3);
                    }
                }
                _ => move_signal(&mut r.disturbance, rng, s),
            },
            _ => {
                if self.input.is_some() {
                    move_signal(&mut r.input, rng, s)
                } else {
                    move_signal(&mut r.noise, rng, s)
                }
            }
        }
    }

    /// The truth and the signals of one run of an admissible realization (θ ∈ (0, 1) is
    /// checked by [`LtiTarget::admissible`]).
    fn truth(&self, r: &LtiRealization) -> Result<Truth, SwitchError> {
        let mut plant = self.plant.clone();
        plant.state.copy_from_slice(&r.sigma0);
        if let Some(sw) = &r.switch {
            plant.set_switch(sw.theta)?;
        }
        Ok(Truth {
            plant,
            second: r.switch.as_ref().map(|sw| {
                BoxSignal::new(&self.disturbance, sw.second.pattern.clone(), sw.second.seed)
            }),
            disturbance: BoxSignal::new(
                &self.disturbance,
                r.disturbance.pattern.clone(),
                r.disturbance.seed,
            ),
            noise: BoxSignal::new(&self.noise, r.noise.pattern.clone(), r.noise.seed),
            input: self
                .input
                .as_ref()
                .map(|b| BoxSignal::new(b, r.input.pattern.clone(), r.input.seed)),
        })
    }
}

impl CampaignTarget for LtiTarget {
    type Candidate = LtiRealization;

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
                Pattern::Zero
            },
            seed: rng.next_u64(),
        };
        let switch = (rng.unit() < SWITCH_SHARE).then(|| IntraSwitch {
            theta: 0.02 + 0.96 * rng.unit(),
            second: SignalSpec {
                pattern: random_pattern(rng, [0.1, 0.4, 0.6, 0.8]),
                seed: rng.next_u64(),
            },
        });
        LtiRealization {
            sigma0,
            disturbance,
            noise,
            input,
            switch,
        }
    }

    fn perturb(&self, cand: &LtiRealization, rng: &mut SplitMix64) -> LtiRealization {
        let mut r = cand.clone();
        let k = 1 + rng.below(2);
        for _ in 0..k {
            self.perturb_once(&mut r, rng);
        }
        r
    }

    fn evaluate(&self, r: &LtiRealization, how: RunSettings) -> Evaluation {
        // An inadmissible candidate is not run: it carries no information about soundness.
        let outcome = match self.admissible(r) {
            Err(reason) => Outcome::not_run(reason),
            Ok(()) => match self.truth(r).map_err(|e| e.to_string()).and_then(|t| {
                self.observers
                    .run(how.mode, self, t, how.tolerance)
                    .map_err(|e| e.to_string())
            }) {
                Ok(c) => Outcome {
                    margin: c.worst_margin,
                    sigma_violations: c.violations as u64,
                    theta_v_violations: 0,
                    between_checked: c.between_checked as u64,
                    between_violations: c.between_violations as u64,
                    between_margin: c.between_margin,
                    informative: InformativeSamples::default(),
                    inadmissible: None,
                    failure: None,
                    coverage: BoundCoverage::default(),
                    tracking: None,
                    tube: None,
                },
                Err(e) => Outcome::failed(e),
            },
        };
        Evaluation {
            outcome,
            summary: None,
        }
    }

    const KIND: TargetKind = TargetKind::Lti;

    fn witness_candidate(r: &LtiRealization) -> Candidate {
        Candidate::Lti(r.clone())
    }

    fn own_candidate(cand: &Candidate) -> Option<&LtiRealization> {
        match cand {
            Candidate::Lti(r) => Some(r),
            Candidate::Robot(_) => None,
        }
    }
}

/// The certified design of `spec`, or the claims that failed.
/// The spec's certification when it certifies an envelope (the Metzler design, the error
/// hull, or both); the claims that did not certify otherwise.
fn certified(spec: &ObserverSpec) -> Result<Certification, FalsifyError> {
    let cert = certify(spec);
    if cert.all_certified() && (cert.design.is_some() || cert.hull.is_some()) {
        return Ok(cert);
    }
    let failed: Vec<String> = cert
        .claims
        .iter()
        .filter(|c| {
            !matches!(
                c.verdict,
                crate::VerdictLabel::Certified | crate::VerdictLabel::NotAvailable
            )
        })
        .map(|c| format!("{}: {}", c.name, c.detail))
        .collect();
    Err(FalsifyError::Design(failed.join("; ")))
}

/// The observers of the three modes, built once per campaign. Their construction and the
/// per-mode dispatch are here and nowhere else. Certified mode runs the tight envelope: the
/// error hull of the gain (constant Δ box) intersected with the certified Metzler observer
/// when the spec has a Metzler design, the hull alone otherwise (complex spectra, a gain
/// without a verified transform); its period box is what the between-sample check tests. The
/// paper's modes need the Metzler transform; without one they are `None` and refused.
struct LtiObservers {
    certified: TightObserver,
    paper: Option<Observer>,
    paper_noise: Option<Observer>,
}

impl LtiObservers {
    fn new(spec: &ObserverSpec, cert: &Certification) -> Result<Self, FalsifyError> {
        let obs = |e: ObserverError| FalsifyError::Observer(e.to_string());
        let build = |mode: Mode| -> Result<Option<Observer>, FalsifyError> {
            let Some(design) = &cert.design else {
                return Ok(None);
            };
            let mx = ObserverMatrices {
                a: &spec.a,
                b: &spec.b,
                c: &spec.c,
                l: &design.l,
                g: &design.g,
                h: &spec.sample_period,
                noise: &spec.noise,
            };
            Observer::new(&mx, mode.formulas()).map(Some).map_err(obs)
        };
        // The certification's hull (constant Δ box, what DeltaMode::Constant needs).
        let hull_design = cert.hull.clone().ok_or_else(|| {
            FalsifyError::Observer("the error hull of the gain is not certified".into())
        })?;
        let hull = HullObserver::new(hull_design, DeltaMode::Constant)
            .map_err(|e| obs(ObserverError::Hull(e)))?;
        let certified = TightObserver::new(hull, build(Mode::Certified)?).map_err(obs)?;
        Ok(LtiObservers {
            certified,
            paper: build(Mode::Paper)?,
            paper_noise: build(Mode::PaperNoise)?,
        })
    }

    /// Runs the truth against a fresh copy of the observer of `mode`.
    fn run(
        &self,
        mode: Mode,
        target: &LtiTarget,
        truth: Truth,
        tolerance: f64,
    ) -> Result<Containment, ObserverError> {
        let paper = |o: &Option<Observer>| {
            o.clone().ok_or_else(|| {
                ObserverError::Dimension(
                    "the paper's modes need a cooperative transform G, and this spec has none \
                     that verifies (certified mode runs the error hull alone)"
                        .into(),
                )
            })
        };
        match mode {
            Mode::Certified => truth.contain(self.certified.clone(), target, tolerance),
            Mode::Paper => truth.contain(paper(&self.paper)?, target, tolerance),
            Mode::PaperNoise => truth.contain(paper(&self.paper_noise)?, target, tolerance),
        }
    }
}

/// The share of drawn realizations whose Δ switches inside every period.
const SWITCH_SHARE: f64 = 0.5;

/// The true plant and the signals of one run.
struct Truth {
    plant: LinearPlant,
    disturbance: BoxSignal,
    /// Δ over the second part of each period, when Δ switches inside periods.
    second: Option<BoxSignal>,
    noise: BoxSignal,
    /// `None` when the spec has no input (v ≡ 0).
    input: Option<BoxSignal>,
}

impl Truth {
    /// [`run_containment`] of `obs` over the target's horizon.
    fn contain<O: IntervalObserver>(
        mut self,
        mut obs: O,
        target: &LtiTarget,
        tolerance: f64,
    ) -> Result<Containment, ObserverError> {
        let input_sig = &mut self.input;
        let input = |_k: usize, _y: &[f64], v: &mut [f64]| match input_sig.as_mut() {
            Some(sig) => v.copy_from_slice(sig.advance()),
            None => v.iter_mut().for_each(|x| *x = 0.0),
        };
        let dist = Disturbance {
            first: &mut self.disturbance,
            second: self.second.as_mut(),
        };
        run_containment_switched(
            &mut obs,
            &mut self.plant,
            &target.initial,
            &target.delta_box,
            dist,
            &mut self.noise,
            target.steps,
            input,
            tolerance,
        )
    }
}

/// A random pattern; `cuts` are the cumulative probabilities of zero, bang-bang, random hold
/// and upper (the rest is lower).
fn random_pattern(rng: &mut SplitMix64, cuts: [f64; 4]) -> Pattern {
    let u = rng.unit();
    if u < cuts[0] {
        Pattern::Zero
    } else if u < cuts[1] {
        Pattern::BangBang {
            high: 1 + rng.below(1000) as u32,
            low: 1 + rng.below(1000) as u32,
        }
    } else if u < cuts[2] {
        Pattern::RandomHold {
            max_hold: 1 + rng.below(200) as u32,
        }
    } else if u < cuts[3] {
        Pattern::Upper
    } else {
        Pattern::Lower
    }
}

/// A local move of one signal: stretch a bang-bang phase or a hold length, draw new random
/// values, or switch to a random pattern.
fn move_signal(sig: &mut SignalSpec, rng: &mut SplitMix64, s: f64) {
    let stretch = |x: u32, rng: &mut SplitMix64| {
        ((f64::from(x.max(1)) * (2.0 * s * normal(rng)).exp()).round() as u32).clamp(1, 5000)
    };
    match (sig.pattern.clone(), rng.below(4)) {
        (Pattern::BangBang { high, low }, 0 | 1) => {
            sig.pattern = Pattern::BangBang {
                high: stretch(high, rng),
                low,
            }
        }
        (Pattern::BangBang { high, low }, 2) => {
            sig.pattern = Pattern::BangBang {
                high,
                low: stretch(low, rng),
            }
        }
        (Pattern::RandomHold { max_hold }, 0 | 1) => {
            sig.pattern = Pattern::RandomHold {
                max_hold: stretch(max_hold, rng),
            }
        }
        (Pattern::RandomHold { .. }, 2) => sig.seed = rng.next_u64(),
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

//! Gain optimization on the certified error hull (the paper's stated future work;
//! docs/design.md §6 and §9, `proofs/error-hull.md`).
//!
//! The objective weighs every σ component of the certified ultimate width of the error hull
//! (`WidthBounds::ultimate_upper` of [`certify_hull`]), each divided by its value at the
//! reference gain (the spec's own L or poles):
//!
//! ```text
//! J(L) = Σᵢ wᵢ · Wᵢ(L) / Wᵢ(L_ref),   wᵢ ≥ 0 (default 1), so J(L_ref) = Σᵢ wᵢ.
//! ```
//!
//! Candidates are sets of real poles and conjugate pairs with rational parts and
//! |λ|·h ≤ `max_pole_step`. Each one is placed exactly ([`place_poles`]; p > 1 by a rank-one
//! gain), its characteristic polynomial is checked exactly against ∏(s − pᵢ), and its widths
//! come from [`certify_hull`] (without the time-varying majorant while searching, which does
//! not change the widths); the winner is certified again with the full settings. The search
//! is a heuristic (a Hooke–Jeeves pattern search on the pole magnitudes from a few starts,
//! [`search`]), so the answer is "the best certified design found", never a claim of
//! optimality.
//!
//! With p > 1 outputs a placed gain is rank one and reads a single output combination, so half
//! the evaluation budget goes to a second stage ([`entries`]): a compass search on the n·p
//! entries of L from the pole search's winner, each candidate certified the same way (its hull
//! exists only for a contracting sampled-data error recursion). It replaces the placed winner
//! only when its hull certifies a smaller J with the final settings; the optimized spec then
//! gives `L` instead of `poles`, and `certify` proves A − LC Hurwitz exactly (Routh).
//!
//! [`optimize`] returns the optimized spec with its [`certify`] claims ([`Optimized`], used by
//! `gtrack design --optimize`); [`optimized_gain`] returns only the gain and its certified
//! hull ([`CertifiedGain`]), for callers that choose a gain per run; [`optimized_hull_gain`]
//! does the same from a [`HullSpec`].

mod entries;
mod search;

use super::design::{certify, place_poles, Certification, PlaceError};
use super::hull::{
    certify_hull, continuous_floor_reference, HullDesign, HullError, HullSettings, HullSpec,
};
use super::poles::{pole_polynomial, Pole};
use super::spec::{to_toml, ObserverSpec};
use crate::exact::{char_poly, RMat, Rational};
use entries::{refine_entries, EvaluateGain};
use search::{pattern_search, reference_point, starts, Evaluate, Point};
use std::collections::BTreeMap;
use thiserror::Error;

/// Search settings (checked by [`optimize`] before anything is computed).
#[derive(Clone, Debug, PartialEq)]
pub struct OptimizeSettings {
    /// Weights wᵢ of the objective J, one per σ component: finite, ≥ 0, not all 0. Default
    /// `None`: every wᵢ = 1.
    pub weights: Option<Vec<f64>>,
    /// Largest allowed |λ|·h for every pole (default 1/5); must be > 0.
    pub max_pole_step: Rational,
    /// Most candidates evaluated in the whole search (default 4000); must be ≥ 1.
    pub max_evaluations: usize,
    /// Hull settings while searching. Default: [`HullSettings::default`] without the majorant
    /// and with at most 2¹⁷ lags (a candidate too slow for that is not certified).
    pub search_hull: HullSettings,
    /// Hull settings of the winner's final certification (default [`HullSettings::default`],
    /// the time-varying majorant included).
    pub final_hull: HullSettings,
}

impl Default for OptimizeSettings {
    fn default() -> Self {
        OptimizeSettings {
            weights: None,
            max_pole_step: Rational::from((1, 5)),
            max_evaluations: 4000,
            search_hull: HullSettings {
                majorant: None,
                max_lags: 1 << 17,
                ..HullSettings::default()
            },
            final_hull: HullSettings::default(),
        }
    }
}

impl OptimizeSettings {
    /// The weights for state dimension `n` (all 1 when none are set), validated.
    pub fn resolved_weights(&self, n: usize) -> Result<Vec<f64>, OptimizeError> {
        let w = match &self.weights {
            None => return Ok(vec![1.0; n]),
            Some(w) => w,
        };
        if w.len() != n {
            return Err(OptimizeError::Weights(format!(
                "{} weights given, the state has n = {n} components",
                w.len()
            )));
        }
        if let Some((i, x)) = w
            .iter()
            .enumerate()
            .find(|(_, x)| !(x.is_finite() && **x >= 0.0))
        {
            return Err(OptimizeError::Weights(format!(
                "weight {i} = {x}: every weight must be finite and ≥ 0"
            )));
        }
        if w.iter().all(|x| *x == 0.0) {
            return Err(OptimizeError::Weights("every weight is 0".into()));
        }
        Ok(w.clone())
    }

    fn validate(&self) -> Result<(), OptimizeError> {
        if self.max_pole_step <= 0 {
            return Err(OptimizeError::Settings(format!(
                "max_pole_step = {} must be > 0",
                self.max_pole_step
            )));
        }
        if self.max_evaluations == 0 {
            return Err(OptimizeError::Settings("max_evaluations = 0".into()));
        }
        self.search_hull.validate().map_err(OptimizeError::Hull)?;
        self.final_hull.validate().map_err(OptimizeError::Hull)
    }
}

/// One σ component of a gain's report.
#[derive(Clone, Debug, PartialEq)]
pub struct ComponentWidths {
    /// Certified upper bound of the ultimate width of the error hull.
    pub upper: f64,
    /// Certified lower bound of the sampled-data hull width.
    pub lower: f64,
    /// The continuous-time floor of the same gain (a binary64 reference value, not
    /// certified; [`continuous_floor_reference`]).
    pub floor: f64,
}

/// The certified numbers of one gain.
#[derive(Clone, Debug, PartialEq)]
pub struct GainReport {
    /// The gain L (n×p).
    pub l: RMat,
    /// The poles it was placed at (the reference gain: the spec's poles, `None` for a given L).
    pub poles: Option<Vec<Pole>>,
    /// Per σ component.
    pub components: Vec<ComponentWidths>,
    /// The objective J of the certified upper widths.
    pub objective: f64,
}

/// The optimizer's answer: the best certified design found.
#[derive(Clone, Debug)]
pub struct Optimized {
    /// The input spec with the winning poles: no L, no G, every other section kept; a given
    /// `[lmi]` P is dropped (it belonged to the old E), see [`Optimized::lmi_p_dropped`].
    pub spec: ObserverSpec,
    /// [`certify`] of that spec (the Metzler-transform claims; for a complex spectrum of a
    /// 2 × 2 plant no transform exists and its `transform` claim says so).
    pub certification: Certification,
    /// The winner's error hull, certified with [`OptimizeSettings::final_hull`].
    pub hull: HullDesign,
    /// The reference gain (the spec's own).
    pub reference: GainReport,
    /// The winner.
    pub winner: GainReport,
    /// The weights wᵢ of J.
    pub weights: Vec<f64>,
    /// Distinct candidates evaluated.
    pub evaluated: usize,
    /// Candidates whose hull could not be certified.
    pub rejected: usize,
    /// `true` when the search stopped at [`OptimizeSettings::max_evaluations`].
    pub budget_exhausted: bool,
    /// `true` when the input's `[lmi]` table gave a P, dropped from [`Optimized::spec`].
    pub lmi_p_dropped: bool,
}

impl Optimized {
    /// The optimized spec as TOML ([`to_toml`]) under comment lines that state the objective,
    /// the widths and, when it applies, that the given LMI P was dropped.
    pub fn spec_toml(&self) -> String {
        let widths = |r: &GainReport| {
            let w: Vec<String> = r
                .components
                .iter()
                .map(|c| format!("{:.6}", c.upper))
                .collect();
            w.join(", ")
        };
        let poles = match &self.winner.poles {
            Some(p) => {
                let p: Vec<String> = p.iter().map(|p| p.to_decimal(6)).collect();
                format!("Poles ≈ [{}].", p.join(", "))
            }
            None => "Gain from the entry search (p > 1 outputs), no placed poles.".into(),
        };
        let mut out = format!(
            "# Optimized gain (gtrack design --optimize): the best certified design found, not a\n\
             # proven optimum. {}\n\
             # Objective sum_i w_i W_i / W_i(given gain) = {:.6} (given gain: {:.6}), weights {:?}.\n\
             # Certified error-hull ultimate widths [{}] (given gain: [{}]).\n",
            poles,
            self.winner.objective,
            self.reference.objective,
            self.weights,
            widths(&self.winner),
            widths(&self.reference),
        );
        if self.lmi_p_dropped {
            out.push_str(
                "# [lmi]: the given P belonged to the old E = G(A - LC)G^-1 and was dropped; the\n\
                 # LMI is re-proposed for this design.\n",
            );
        }
        out.push_str(&to_toml(&self.spec));
        out
    }
}

/// Where the search stands (passed to the progress callback after every candidate and every
/// finished start).
#[derive(Clone, Debug, PartialEq)]
pub struct Progress {
    /// Starts finished.
    pub starts_done: usize,
    /// Starts in all.
    pub starts: usize,
    /// Candidates evaluated so far.
    pub evaluated: usize,
    /// The best objective so far (`None` before the first certified candidate).
    pub best: Option<f64>,
}

/// Why the optimizer could not run or found nothing.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum OptimizeError {
    /// Weights of the wrong length, negative, non-finite or all 0.
    #[error("weights: {0}")]
    Weights(String),
    /// A setting outside its documented range.
    #[error("settings: {0}")]
    Settings(String),
    /// Hull settings or shapes the hull refuses.
    #[error("{0}")]
    Hull(HullError),
    /// The spec's own poles or a candidate could not be placed.
    #[error("pole placement: {0}")]
    Placement(#[from] PlaceError),
    /// The exact check det(sI − (A − LC)) = ∏(s − pᵢ) failed for a placed candidate.
    #[error("the gain placed at {poles:?} does not have these poles exactly")]
    PlacementMismatch {
        /// The candidate.
        poles: Vec<Pole>,
    },
    /// The reference gain's hull could not be certified (A − LC not Hurwitz?).
    #[error("the spec's own gain has no certified error hull, so J cannot be normalised: {0}")]
    Reference(HullError),
    /// A weighted component has width 0 at the reference gain.
    #[error("component {component} has weight {weight} but certified width 0 at the given gain")]
    ZeroReference {
        /// The component.
        component: usize,
        /// Its weight.
        weight: f64,
    },
    /// No candidate could be certified (fully, for the best few).
    #[error("no candidate pole set could be certified: {0}")]
    NothingCertified(String),
}

/// A gain chosen by the optimizer and what is certified about it: the library entry point for
/// callers that need only the gain (for example a closed loop choosing a gain per simulation),
/// without the optimized spec and the Metzler-transform claims of [`Optimized`].
///
/// Guarantee: when `poles` is `Some`, `l` is placed exactly at them and det(sI − (A − LC)) =
/// ∏(s − pᵢ) was checked exactly, every |pᵢ|·h ≤ `max_pole_step` exactly; when it is `None`
/// (p > 1 outputs, the entry search of `entries.rs` won), `l` has no rational spectrum and its
/// stability is what the certified hull proves (a contracting sampled-data error recursion);
/// `hull` is the error hull of `l` certified
/// with [`OptimizeSettings::final_hull`], and `winner.components[i].upper` / `.lower` are its
/// certified ultimate widths. `winner.objective` is J of those widths; `floor`s are binary64
/// reference values. The choice among candidates is a heuristic: "best certified found", not
/// a proven optimum.
#[derive(Clone, Debug)]
pub struct CertifiedGain {
    /// The winning gain L (n×p); the same as `winner.l` and `hull.spec().l`.
    pub l: RMat,
    /// The poles L was placed at (sorted; conjugate pairs as two poles); `None` when the
    /// entry search for p > 1 outputs improved on every placed gain.
    pub poles: Option<Vec<Pole>>,
    /// The winner's certified widths and objective.
    pub winner: GainReport,
    /// The reference gain (the spec's own L or poles), which normalises J.
    pub reference: GainReport,
    /// The winner's error hull, certified with [`OptimizeSettings::final_hull`].
    pub hull: HullDesign,
    /// The weights wᵢ of J (all 1 when none were set).
    pub weights: Vec<f64>,
    /// Distinct candidates evaluated.
    pub evaluated: usize,
    /// Candidates whose hull could not be certified.
    pub rejected: usize,
    /// `true` when the search stopped at [`OptimizeSettings::max_evaluations`].
    pub budget_exhausted: bool,
}

/// [`optimize_with_progress`] without progress reports.
pub fn optimize(
    spec: &ObserverSpec,
    settings: &OptimizeSettings,
) -> Result<Optimized, OptimizeError> {
    optimize_with_progress(spec, settings, &mut |_| {})
}

/// Minimizes J (module docs) over real poles and conjugate pairs with |λ|·h ≤
/// `settings.max_pole_step`, for any number of outputs, and returns the winner as an
/// optimized spec with its [`certify`] claims. `progress` is called after every candidate and
/// every finished start.
pub fn optimize_with_progress(
    spec: &ObserverSpec,
    settings: &OptimizeSettings,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Optimized, OptimizeError> {
    let gain = optimized_gain_with_progress(spec, settings, progress)?;
    let (out_spec, lmi_p_dropped) = optimized_spec(spec, gain.poles, &gain.l);
    Ok(Optimized {
        certification: certify(&out_spec),
        spec: out_spec,
        hull: gain.hull,
        reference: gain.reference,
        winner: gain.winner,
        weights: gain.weights,
        evaluated: gain.evaluated,
        rejected: gain.rejected,
        budget_exhausted: gain.budget_exhausted,
        lmi_p_dropped,
    })
}

/// [`optimized_gain_with_progress`] without progress reports: the certified gain that
/// minimises J for `spec` (weights in `settings.weights`, default all 1). See
/// [`CertifiedGain`] for what is certified.
///
/// ```no_run
/// # use gtrack::observer::{optimized_gain, ObserverSpec, OptimizeSettings};
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// let spec = ObserverSpec::from_file(std::path::Path::new("examples/specs/paper-x.toml"))?;
/// let settings = OptimizeSettings {
///     weights: Some(vec![1.0, 0.5]),
///     ..OptimizeSettings::default()
/// };
/// let gain = optimized_gain(&spec, &settings)?;
/// println!("L = {}, poles {:?}", gain.l, gain.poles);
/// # Ok(())
/// # }
/// ```
pub fn optimized_gain(
    spec: &ObserverSpec,
    settings: &OptimizeSettings,
) -> Result<CertifiedGain, OptimizeError> {
    optimized_gain_with_progress(spec, settings, &mut |_| {})
}

/// [`optimized_gain`] for the inputs of an error hull: `reference.l` is the reference gain
/// that normalises J, and every other field (A, B, C, h and the Δ, η, σ(0) boxes) is the
/// plant the candidates are certified for. The same guarantee as [`optimized_gain`]; the
/// winner's `hull.spec()` equals `reference` with L replaced by the winning gain.
pub fn optimized_hull_gain(
    reference: &HullSpec,
    settings: &OptimizeSettings,
) -> Result<CertifiedGain, OptimizeError> {
    optimized_gain(&reference.to_observer_spec(), settings)
}

/// The search of [`optimize_with_progress`], returning only the winning gain and its
/// certified hull (no optimized spec, no [`certify`] claims).
pub fn optimized_gain_with_progress(
    spec: &ObserverSpec,
    settings: &OptimizeSettings,
    progress: &mut dyn FnMut(&Progress),
) -> Result<CertifiedGain, OptimizeError> {
    settings.validate()?;
    let n = spec.n();
    let weights = settings.resolved_weights(n)?;
    let limit = Rational::from(&settings.max_pole_step / &spec.sample_period);
    let (ref_l, ref_start) = reference_gain(spec)?;
    let ref_hull = certify_hull(&hull_spec(spec, &ref_l), &settings.search_hull)
        .map_err(OptimizeError::Reference)?;
    let ref_widths = ref_hull.widths().ultimate_upper;
    if let Some(i) = (0..n).find(|&i| weights[i] > 0.0 && ref_widths[i] == 0.0) {
        return Err(OptimizeError::ZeroReference {
            component: i,
            weight: weights[i],
        });
    }
    let all = starts(n, &limit, ref_start);
    let mut eval = Evaluator {
        spec,
        settings,
        weights: &weights,
        reference: &ref_widths,
        seen: BTreeMap::new(),
        seen_gains: BTreeMap::new(),
        rejected: 0,
        progress,
        at: Progress {
            starts_done: 0,
            starts: all.len(),
            evaluated: 0,
            best: None,
        },
    };
    for start in &all {
        if Evaluate::exhausted(&eval) {
            break;
        }
        pattern_search(start.clone(), &limit, &mut eval)?;
        eval.at.starts_done += 1;
        (eval.progress)(&eval.at);
    }
    let (poles, hull) = eval.final_certification()?;
    let (poles, hull) = eval.refined(poles, hull)?;
    let report_of = |l: &RMat, poles: Option<Vec<Pole>>, hull: &HullDesign| {
        report(spec, l, poles, hull, &weights, &ref_widths)
    };
    let reference = report_of(&ref_l, spec.poles.clone(), &ref_hull)?;
    let winner = report_of(&hull.spec().l, poles.clone(), &hull)?;
    Ok(CertifiedGain {
        l: winner.l.clone(),
        poles,
        winner,
        reference,
        hull,
        weights: weights.clone(),
        evaluated: eval.evaluated(),
        rejected: eval.rejected,
        budget_exhausted: Evaluate::exhausted(&eval) || EvaluateGain::exhausted(&eval),
    })
}

/// The spec's gain (given, or placed at its poles) and the search start it suggests (its
/// poles, or the rounded spectrum of A − LC for a given L).
fn reference_gain(spec: &ObserverSpec) -> Result<(RMat, Option<Point>), OptimizeError> {
    match (&spec.l, &spec.poles) {
        (Some(l), _) => {
            let h = spec
                .a
                .sub(&l.mul(&spec.c).map_err(PlaceError::from)?)
                .map_err(PlaceError::from)?;
            Ok((l.clone(), reference_point(&h)))
        }
        (None, Some(poles)) => Ok((
            place_poles(&spec.a, &spec.c, poles)?,
            Point::of_poles(poles),
        )),
        (None, None) => Err(OptimizeError::Settings(
            "the spec gives neither L nor poles".into(),
        )),
    }
}

/// The hull inputs of `spec` with gain `l`.
fn hull_spec(spec: &ObserverSpec, l: &RMat) -> HullSpec {
    HullSpec {
        a: spec.a.clone(),
        b: spec.b.clone(),
        c: spec.c.clone(),
        l: l.clone(),
        h: spec.sample_period.clone(),
        disturbance: spec.disturbance.clone(),
        noise: spec.noise.clone(),
        initial: spec.initial.clone(),
    }
}

/// J of certified upper widths `w`.
fn objective(weights: &[f64], reference: &[f64], w: &[f64]) -> f64 {
    (0..w.len())
        .filter(|&i| weights[i] > 0.0)
        .map(|i| weights[i] * w[i] / reference[i])
        .sum()
}

/// The report of one certified gain, its floor included.
fn report(
    spec: &ObserverSpec,
    l: &RMat,
    poles: Option<Vec<Pole>>,
    hull: &HullDesign,
    weights: &[f64],
    reference: &[f64],
) -> Result<GainReport, OptimizeError> {
    let floor = continuous_floor_reference(&hull_spec(spec, l)).map_err(OptimizeError::Hull)?;
    let w = hull.widths();
    let components = (0..spec.n())
        .map(|i| ComponentWidths {
            upper: w.ultimate_upper[i],
            lower: w.ultimate_lower[i],
            floor: floor.widths[i],
        })
        .collect();
    Ok(GainReport {
        l: l.clone(),
        poles,
        components,
        objective: objective(weights, reference, &w.ultimate_upper),
    })
}

/// The input spec with the winning poles (or, without poles, the winning gain `l`), no G, and
/// its `[lmi]` table without a given P; `true` when a P was dropped.
fn optimized_spec(spec: &ObserverSpec, poles: Option<Vec<Pole>>, l: &RMat) -> (ObserverSpec, bool) {
    let mut s = spec.clone();
    s.l = poles.is_none().then(|| l.clone());
    s.g = None;
    s.poles = poles;
    let dropped = s.lmi.as_mut().and_then(|l| l.p.take()).is_some();
    (s, dropped)
}

/// How many of the best candidates are tried for the final certification.
const FINAL_TRIES: usize = 3;

/// Places, checks and certifies candidates, remembering each one's objective.
struct Evaluator<'a, 'p> {
    spec: &'a ObserverSpec,
    settings: &'a OptimizeSettings,
    weights: &'a [f64],
    reference: &'a [f64],
    /// Every candidate evaluated (sorted poles) with its objective (`None`: not certified).
    seen: BTreeMap<Vec<Pole>, Option<f64>>,
    /// Every gain of the entry search (its entries) with its objective.
    seen_gains: BTreeMap<Vec<Rational>, Option<f64>>,
    rejected: usize,
    progress: &'p mut dyn FnMut(&Progress),
    at: Progress,
}

impl Evaluator<'_, '_> {
    /// L placed exactly at `poles`, its characteristic polynomial checked exactly.
    fn placed(&self, poles: &[Pole]) -> Result<RMat, OptimizeError> {
        let l = place_poles(&self.spec.a, &self.spec.c, poles)?;
        let exact = l
            .mul(&self.spec.c)
            .and_then(|lc| self.spec.a.sub(&lc))
            .and_then(|h| char_poly(&h))
            .map_err(PlaceError::from)?;
        if pole_polynomial(poles).map_err(PlaceError::from)? != exact {
            return Err(OptimizeError::PlacementMismatch {
                poles: poles.to_vec(),
            });
        }
        Ok(l)
    }

    /// The best few certified candidates, certified again with the final settings; the first
    /// that certifies wins.
    fn final_certification(&self) -> Result<(Vec<Pole>, HullDesign), OptimizeError> {
        let mut ranked: Vec<(&Vec<Pole>, f64)> = self
            .seen
            .iter()
            .filter_map(|(p, v)| v.map(|v| (p, v)))
            .collect();
        ranked.sort_by(|a, b| a.1.total_cmp(&b.1));
        let mut why = String::from("every candidate's hull was refused");
        for (poles, _) in ranked.into_iter().take(FINAL_TRIES) {
            let l = self.placed(poles)?;
            match certify_hull(&hull_spec(self.spec, &l), &self.settings.final_hull) {
                Ok(h) => return Ok((poles.clone(), h)),
                Err(e) => why = format!("final certification of {poles:?}: {e}"),
            }
        }
        Err(OptimizeError::NothingCertified(why))
    }
}

impl Evaluator<'_, '_> {
    /// Distinct candidates evaluated (pole sets and entry-search gains).
    fn evaluated(&self) -> usize {
        self.seen.len() + self.seen_gains.len()
    }

    /// The objective of gain `l` under the search settings (`None`: hull not certified), with
    /// the rejection count updated.
    fn searched(&mut self, l: &RMat) -> Option<f64> {
        match certify_hull(&hull_spec(self.spec, l), &self.settings.search_hull) {
            Ok(h) => Some(objective(
                self.weights,
                self.reference,
                &h.widths().ultimate_upper,
            )),
            Err(_) => {
                self.rejected += 1;
                None
            }
        }
    }

    /// Reports progress after a candidate with objective `v` was recorded.
    fn recorded(&mut self, v: Option<f64>) {
        self.at.evaluated = self.evaluated();
        if let Some(v) = v {
            self.at.best = Some(self.at.best.map_or(v, |b| b.min(v)));
        }
        (self.progress)(&self.at);
    }

    /// For p > 1 outputs, the entry search from the pole search's winner (`poles`, `hull`);
    /// its best gain replaces the winner when it certifies with the final settings and has a
    /// smaller objective. For p = 1 the winner is returned as it is (a one-output gain is
    /// determined by its poles, so the pole search already covers every gain).
    fn refined(
        &mut self,
        poles: Vec<Pole>,
        hull: HullDesign,
    ) -> Result<(Option<Vec<Pole>>, HullDesign), OptimizeError> {
        let value = objective(self.weights, self.reference, &hull.widths().ultimate_upper);
        if self.spec.c.rows() < 2 || EvaluateGain::exhausted(self) {
            return Ok((Some(poles), hull));
        }
        self.at.starts += 1;
        let (l, v) = refine_entries(hull.spec().l.clone(), value, self)?;
        self.at.starts_done += 1;
        (self.progress)(&self.at);
        if v >= value {
            return Ok((Some(poles), hull));
        }
        match certify_hull(&hull_spec(self.spec, &l), &self.settings.final_hull) {
            Ok(h)
                if objective(self.weights, self.reference, &h.widths().ultimate_upper) < value =>
            {
                Ok((None, h))
            }
            _ => Ok((Some(poles), hull)),
        }
    }
}

impl Evaluate for Evaluator<'_, '_> {
    fn value(&mut self, p: &Point) -> Result<Option<f64>, OptimizeError> {
        let poles = p.poles();
        if let Some(v) = self.seen.get(&poles) {
            return Ok(*v);
        }
        let l = self.placed(&poles)?;
        let v = self.searched(&l);
        self.seen.insert(poles, v);
        self.recorded(v);
        Ok(v)
    }

    /// The pole search's share of the budget is spent: all of it for p = 1, half for p > 1
    /// (the other half is the entry search's).
    fn exhausted(&self) -> bool {
        let share = if self.spec.c.rows() > 1 {
            self.settings.max_evaluations.div_ceil(2)
        } else {
            self.settings.max_evaluations
        };
        self.seen.len() >= share
    }
}

impl EvaluateGain for Evaluator<'_, '_> {
    fn gain_value(&mut self, l: &RMat) -> Result<Option<f64>, OptimizeError> {
        let key = l.as_slice().to_vec();
        if let Some(v) = self.seen_gains.get(&key) {
            return Ok(*v);
        }
        let v = self.searched(l);
        self.seen_gains.insert(key, v);
        self.recorded(v);
        Ok(v)
    }

    fn exhausted(&self) -> bool {
        self.evaluated() >= self.settings.max_evaluations
    }
}

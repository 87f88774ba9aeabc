//! Gain optimization (the paper's stated future work, DESIGN.md §6): search real distinct
//! poles of A − LC, respecting |λ|·h ≤ `max_pole_step`, to minimize the *certified* ultimate
//! width of one σ component. Every candidate is certified exactly by [`super::certify`]; the
//! search itself is a heuristic (coordinate moves on a multiplicative grid), so the result is
//! "the best certified design found", never a claim of global optimality.

use super::design::{certify, Certification};
use super::spec::ObserverSpec;
use crate::exact::Rational;

/// Search settings.
#[derive(Clone, Debug, PartialEq)]
pub struct OptimizeSettings {
    /// Index of the σ component whose ultimate width is minimized (default 0, the position).
    pub component: usize,
    /// Largest allowed |λ|·h (default 1/5).
    pub max_pole_step: Rational,
    /// Number of coordinate-descent sweeps (default 60).
    pub sweeps: usize,
}

impl Default for OptimizeSettings {
    fn default() -> Self {
        OptimizeSettings {
            component: 0,
            max_pole_step: Rational::from((1, 5)),
            sweeps: 60,
        }
    }
}

/// The optimizer's answer.
#[derive(Clone, Debug)]
pub struct Optimized {
    /// The spec with the winning poles (L placed, G proposed and verified).
    pub spec: ObserverSpec,
    /// Its full certification.
    pub certification: Certification,
    /// The certified width of the chosen component.
    pub width: Rational,
    /// Candidates certified during the search.
    pub evaluated: usize,
}

/// Why the optimizer could not run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OptimizeError {
    /// Pole placement needs a single output.
    #[error("gain optimization needs a single-output plant (p = 1), got p = {0}")]
    NotSingleOutput(usize),
    /// The component index is out of range.
    #[error("component {0} is out of range (n = {1})")]
    Component(usize, usize),
    /// No candidate certified.
    #[error("no candidate pole set could be certified")]
    NothingCertified,
}

fn width_of(
    spec: &ObserverSpec,
    poles: &[Rational],
    component: usize,
) -> Option<(Rational, Certification)> {
    let mut s = spec.clone();
    s.l = None;
    s.g = None;
    // The LMI table refers to the given design (its P, δ); candidates are judged on the width.
    s.lmi = None;
    s.poles = Some(poles.to_vec());
    let c = certify(&s);
    if !c.all_certified() {
        return None;
    }
    let w = c.design.as_ref()?.width_sigma.get(component)?.clone();
    Some((w, c))
}

/// Minimizes the certified ultimate width of `settings.component` over real distinct poles.
pub fn optimize(
    spec: &ObserverSpec,
    settings: &OptimizeSettings,
) -> Result<Optimized, OptimizeError> {
    let n = spec.n();
    if spec.c.rows() != 1 {
        return Err(OptimizeError::NotSingleOutput(spec.c.rows()));
    }
    if settings.component >= n {
        return Err(OptimizeError::Component(settings.component, n));
    }
    let search = Search {
        spec,
        component: settings.component,
        limit: Rational::from(&settings.max_pole_step / &spec.sample_period),
    };
    let mut evaluated = 0;
    let (mut poles, mut best) = search.first_certified(&mut evaluated)?;
    for _ in 0..settings.sweeps {
        if !search.sweep(&mut poles, &mut best, &mut evaluated) {
            break;
        }
    }
    let mut s = spec.clone();
    s.l = None;
    s.g = None;
    s.lmi = None;
    s.poles = Some(poles);
    Ok(Optimized {
        spec: s,
        width: best.0,
        certification: best.1,
        evaluated,
    })
}

/// The pole search for one spec and component: |λ| ≤ `limit` = max_pole_step / h.
struct Search<'a> {
    spec: &'a ObserverSpec,
    component: usize,
    limit: Rational,
}

impl Search<'_> {
    /// Real, distinct, negative and within the limit.
    fn admissible(&self, p: &[Rational]) -> bool {
        let mut sorted: Vec<&Rational> = p.iter().collect();
        sorted.sort();
        sorted.windows(2).all(|w| w[0] != w[1])
            && p.iter().all(|x| *x < 0 && Rational::from(-x) <= self.limit)
    }

    /// The start: −1, −2, …, −n scaled to a tenth of the limit, halved until a candidate
    /// certifies (at most 41 tries).
    fn first_certified(
        &self,
        evaluated: &mut usize,
    ) -> Result<(Vec<Rational>, (Rational, Certification)), OptimizeError> {
        let n = self.spec.n();
        let base = Rational::from(&self.limit / 10u32);
        let mut poles: Vec<Rational> = (1..=n)
            .map(|k| -Rational::from(&base * (k as u32)) / (n as u32))
            .collect();
        loop {
            *evaluated += 1;
            if let Some(b) = width_of(self.spec, &poles, self.component) {
                return Ok((poles, b));
            }
            for p in poles.iter_mut() {
                *p = Rational::from(&*p / 2u32);
            }
            if *evaluated > 40 {
                return Err(OptimizeError::NothingCertified);
            }
        }
    }

    /// One coordinate-descent sweep: each pole times each factor of [`FACTORS`], rounded to 6
    /// significant digits (clamped to the limit when the move overshoots it); a candidate
    /// replaces the best when its certified width is smaller. `true` when something improved.
    fn sweep(
        &self,
        poles: &mut Vec<Rational>,
        best: &mut (Rational, Certification),
        evaluated: &mut usize,
    ) -> bool {
        let mut improved = false;
        for i in 0..poles.len() {
            for (num, den) in FACTORS {
                let mut cand = poles.clone();
                cand[i] = round_sig(&(&cand[i] * Rational::from((num, den))), 6);
                if !self.admissible(&cand) {
                    cand[i] = -self.limit.clone();
                    if !self.admissible(&cand) {
                        continue;
                    }
                }
                *evaluated += 1;
                if let Some((w, c)) = width_of(self.spec, &cand, self.component) {
                    if w < best.0 {
                        *best = (w, c);
                        *poles = cand;
                        improved = true;
                    }
                }
            }
        }
        improved
    }
}

/// The multiplicative moves of a sweep, as exact fractions.
const FACTORS: [(u32, u32); 6] = [(3, 2), (2, 3), (11, 10), (10, 11), (101, 100), (100, 101)];

/// `q` rounded to `digits` significant decimal digits (to keep the numbers of a candidate
/// short; the rounding is a search move, every candidate is certified as it is). A `q` beyond
/// the binary64 range is kept exact.
fn round_sig(q: &Rational, digits: u32) -> Rational {
    let f = q.to_f64();
    if f == 0.0 {
        return Rational::new();
    }
    if !f.is_finite() {
        return q.clone();
    }
    let txt = format!("{:.*e}", (digits - 1) as usize, f);
    crate::exact::parse_rational(&txt).expect(
        "`{:e}` of a finite f64 is a decimal with an exponent within ±324, which parses exactly",
    )
}

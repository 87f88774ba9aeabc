//! The pole search of [`super::optimize`]: candidates, starts and a pattern search on the
//! magnitudes of the poles. Nothing here is trusted: every candidate is placed, checked and
//! certified by the caller's evaluator.

use super::OptimizeError;
use crate::exact::{parse_rational, RMat, Rational};
use crate::observer::Pole;

/// A candidate pole set as positive magnitudes: the first `reals` entries are real poles −rⱼ,
/// then one (α, β) per conjugate pair −α ± βi. Every entry is a short decimal (six significant
/// digits) so that placed gains stay short.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct Point {
    reals: usize,
    x: Vec<Rational>,
}

impl Point {
    /// The poles (pairs as two conjugate poles), sorted.
    pub(super) fn poles(&self) -> Vec<Pole> {
        let mut out: Vec<Pole> = self.x[..self.reals]
            .iter()
            .map(|r| Pole::real(Rational::from(-r)))
            .collect();
        for pair in self.x[self.reals..].chunks(2) {
            let (alpha, beta) = (Rational::from(-&pair[0]), pair[1].clone());
            out.push(Pole::complex(alpha.clone(), beta.clone()));
            out.push(Pole::complex(alpha, -beta));
        }
        out.sort();
        out
    }

    /// The point of a pole list: reals with re < 0 and pairs with re < 0 (the upper member of
    /// each pair kept); `None` when some real part is ≥ 0 or a pole is unpaired.
    pub(super) fn of_poles(poles: &[Pole]) -> Option<Point> {
        crate::observer::pole_polynomial(poles).ok()?;
        if poles.iter().any(|p| p.re >= 0) {
            return None;
        }
        let mut x: Vec<Rational> = poles
            .iter()
            .filter(|p| p.is_real())
            .map(|p| Rational::from(-&p.re))
            .collect();
        let reals = x.len();
        for p in poles.iter().filter(|p| p.im > 0) {
            x.push(Rational::from(-&p.re));
            x.push(p.im.clone());
        }
        Some(Point { reals, x })
    }

    /// Number of conjugate pairs.
    #[cfg(test)]
    pub(super) fn pairs(&self) -> usize {
        (self.x.len() - self.reals) / 2
    }

    /// Every magnitude > 0, every real pole ≤ `limit`, every pair with α² + β² ≤ `limit`² and
    /// β ≥ α/[`MAX_ALPHA_OVER_BETA`] (a flatter pair is a double real pole in all but its digits;
    /// the real starts cover those).
    fn admissible(&self, limit: &Rational) -> bool {
        let limit2 = Rational::from(limit * limit);
        self.x.iter().all(|v| *v > 0)
            && self.x[..self.reals].iter().all(|r| r <= limit)
            && self.x[self.reals..].chunks(2).all(|ab| {
                Rational::from(&ab[0] * &ab[0]) + Rational::from(&ab[1] * &ab[1]) <= limit2
                    && Rational::from(&ab[1] * MAX_ALPHA_OVER_BETA) >= ab[0]
            })
    }

    /// Coordinate `i` times `factor` (rounded to six digits); a move past the limit is put
    /// back onto it (a real pole at −limit, a pair scaled radially). `None` when the result is
    /// the point itself or not admissible.
    fn moved(&self, i: usize, factor: f64, limit: &Rational) -> Option<Point> {
        let mut c = self.clone();
        c.x[i] = round_sig(c.x[i].to_f64() * factor, 6)?;
        if !c.admissible(limit) {
            if i < c.reals {
                c.x[i] = limit.clone();
            } else {
                let j = c.reals + 2 * ((i - c.reals) / 2);
                c.onto_limit(j, limit)?;
            }
        }
        (c != *self && c.admissible(limit)).then_some(c)
    }

    /// Every coordinate times its factor (rounded to six digits); `None` when the result is the
    /// point itself or a coordinate is not a positive finite number.
    fn scaled(&self, factors: &[f64]) -> Option<Point> {
        let mut c = self.clone();
        for (v, f) in c.x.iter_mut().zip(factors) {
            *v = round_sig(v.to_f64() * f, 6)?;
        }
        (c != *self).then_some(c)
    }

    /// Scales the pair at `j` (α at j, β at j + 1) radially to just inside |λ| = `limit`.
    fn onto_limit(&mut self, j: usize, limit: &Rational) -> Option<()> {
        let (a, b) = (self.x[j].to_f64(), self.x[j + 1].to_f64());
        let s = limit.to_f64() / a.hypot(b) * (1.0 - 1e-6);
        self.x[j] = round_sig(a * s, 6)?;
        self.x[j + 1] = round_sig(b * s, 6)?;
        Some(())
    }

    /// The point scaled into the admissible region (every magnitude times `limit`/|λ|max when
    /// some |λ| exceeds the limit), or `None` when that fails.
    fn clamped(mut self, limit: &Rational) -> Option<Point> {
        if self.admissible(limit) {
            return Some(self);
        }
        let biggest = self
            .poles()
            .iter()
            .map(|p| p.modulus_squared().to_f64().sqrt())
            .fold(0.0, f64::max);
        let s = limit.to_f64() / biggest * (1.0 - 1e-6);
        for v in self.x.iter_mut() {
            *v = round_sig(v.to_f64() * s, 6)?;
        }
        self.admissible(limit).then_some(self)
    }
}

/// The starts of the search: the reference poles (when known), then for every number of
/// conjugate pairs k = 0, …, ⌊n/2⌋ two spreads of magnitudes ρⱼ = s·(j + 1) at the scales
/// s = limit/40 and s = limit/8 (a pair −α ± βi at ρ takes α = 0.866ρ, β = 0.5ρ: damping
/// ratio 0.87). Starts outside the limit are scaled into it.
pub(super) fn starts(n: usize, limit: &Rational, reference: Option<Point>) -> Vec<Point> {
    let mut out: Vec<Point> = reference
        .and_then(|p| p.clamped(limit))
        .into_iter()
        .collect();
    for pairs in 0..=n / 2 {
        let reals = n - 2 * pairs;
        for scale in [40.0, 8.0] {
            let s = limit.to_f64() / scale / (reals + pairs) as f64;
            let rho = |j: usize| s * (j + 1) as f64;
            let mut x: Vec<Option<Rational>> = (0..reals).map(|j| round_sig(rho(j), 6)).collect();
            for j in reals..reals + pairs {
                x.push(round_sig(0.866 * rho(j), 6));
                x.push(round_sig(0.5 * rho(j), 6));
            }
            let point = x
                .into_iter()
                .collect::<Option<Vec<_>>>()
                .and_then(|x| Point { reals, x }.clamped(limit));
            if let Some(p) = point.filter(|p| !out.contains(p)) {
                out.push(p);
            }
        }
    }
    out
}

/// The first candidate estimate of the reference gain's poles: the binary64 eigenvalues of
/// H = A − LC (faer), each part rounded to six digits, pairs where |Im| > 10⁻⁹·scale. `None`
/// when the solver fails or the estimate is not a stable, paired set.
pub(super) fn reference_point(h: &RMat) -> Option<Point> {
    let n = h.rows();
    let f = h.to_f64_rows();
    let m = faer::Mat::<f64>::from_fn(n, n, |i, j| f[i][j]);
    let eig = m.eigen().ok()?;
    let s = eig.S().column_vector();
    let values: Vec<(f64, f64)> = (0..n).map(|i| (s[i].re, s[i].im)).collect();
    let scale = values
        .iter()
        .map(|(r, i)| r.abs().max(i.abs()))
        .fold(1.0, f64::max);
    let mut poles = Vec::with_capacity(n);
    for &(re, im) in &values {
        let re = round_sig(re, 6)?;
        if im.abs() <= 1e-9 * scale {
            poles.push(Pole::real(re));
        } else {
            // The conjugate estimate is rounded to the same magnitude.
            let b = round_sig(im.abs(), 6)?;
            poles.push(Pole::complex(re, if im > 0.0 { b } else { -b }));
        }
    }
    Point::of_poles(&poles)
}

/// What the search needs from an evaluator: the objective of a candidate (`None` when its
/// hull could not be certified) and whether the evaluation budget is spent.
pub(super) trait Evaluate {
    /// The objective of `p` (smaller is better).
    fn value(&mut self, p: &Point) -> Result<Option<f64>, OptimizeError>;
    /// `true` once no more candidates may be evaluated.
    fn exhausted(&self) -> bool;
}

/// A pair −α ± βi needs β ≥ α/1000.
const MAX_ALPHA_OVER_BETA: u32 = 1000;

/// First step factor of the pattern search.
const FIRST_STEP: f64 = 2.0;
/// The search of one start ends when the step factor falls below this.
const LAST_STEP: f64 = 1.001;

/// Hooke–Jeeves pattern search on the magnitudes. An exploratory sweep tries each coordinate
/// times and divided by the step factor and takes the first improving move; after a sweep that
/// improved, pattern moves repeat the sweep's change (the ratio new/old per coordinate, squared
/// after each success) while they improve; after a sweep without improvement the step factor
/// is square-rooted, from [`FIRST_STEP`] down to [`LAST_STEP`]. Returns the best point and
/// value found from `start`, `None` when `start` itself is not certified.
///
/// ## Reference
/// R. Hooke, T. A. Jeeves, "'Direct search' solution of numerical and statistical problems",
/// *J. ACM* 8 (1961) 212–229.
pub(super) fn pattern_search(
    start: Point,
    limit: &Rational,
    eval: &mut dyn Evaluate,
) -> Result<Option<(Point, f64)>, OptimizeError> {
    let Some(value) = eval.value(&start)? else {
        return Ok(None);
    };
    let mut best = (start, value);
    let mut step = FIRST_STEP;
    while step > LAST_STEP && !eval.exhausted() {
        let base = best.0.clone();
        if explore(&mut best, step, limit, eval)? {
            pattern_moves(&base, &mut best, limit, eval)?;
        } else {
            step = step.sqrt();
        }
    }
    Ok(Some(best))
}

/// One exploratory sweep around `best` with step factor `step`; `true` when it improved. The
/// sweep stops early once the evaluation budget is spent.
fn explore(
    best: &mut (Point, f64),
    step: f64,
    limit: &Rational,
    eval: &mut dyn Evaluate,
) -> Result<bool, OptimizeError> {
    let mut improved = false;
    for i in 0..best.0.x.len() {
        for factor in [step, 1.0 / step] {
            if eval.exhausted() {
                return Ok(improved);
            }
            let Some(cand) = best.0.moved(i, factor, limit) else {
                continue;
            };
            if let Some(v) = eval.value(&cand)? {
                if v < best.1 {
                    *best = (cand, v);
                    improved = true;
                    break;
                }
            }
        }
    }
    Ok(improved)
}

/// Most pattern moves after one sweep (the stride squares each time).
const MAX_PATTERN_MOVES: usize = 6;

/// Pattern moves from `base` through `best`: the ratio best/base per coordinate applied again,
/// squared after each improving move, until one does not improve, leaves the region or the
/// evaluation budget is spent.
fn pattern_moves(
    base: &Point,
    best: &mut (Point, f64),
    limit: &Rational,
    eval: &mut dyn Evaluate,
) -> Result<(), OptimizeError> {
    let mut ratio: Vec<f64> = best
        .0
        .x
        .iter()
        .zip(&base.x)
        .map(|(b, a)| b.to_f64() / a.to_f64())
        .collect();
    for _ in 0..MAX_PATTERN_MOVES {
        if eval.exhausted() {
            break;
        }
        let Some(cand) = best.0.scaled(&ratio).filter(|c| c.admissible(limit)) else {
            break;
        };
        match eval.value(&cand)? {
            Some(v) if v < best.1 => *best = (cand, v),
            _ => break,
        }
        ratio.iter_mut().for_each(|r| *r *= *r);
    }
    Ok(())
}

/// `x` rounded to `digits` significant decimal digits, as an exact rational (a search move;
/// every candidate is certified as it is). `None` for a non-finite or zero `x`.
fn round_sig(x: f64, digits: u32) -> Option<Rational> {
    if !x.is_finite() || x == 0.0 {
        return None;
    }
    let txt = format!("{:.*e}", (digits - 1) as usize, x);
    parse_rational(&txt).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth objective with its minimum at a known underdamped pair: (α − 6)² + (β − 4)²
    /// in relative terms, real structures penalised.
    struct Bowl {
        evaluated: usize,
    }

    impl Evaluate for Bowl {
        fn value(&mut self, p: &Point) -> Result<Option<f64>, OptimizeError> {
            self.evaluated += 1;
            let v = match p.pairs() {
                1 => {
                    let (a, b) = (p.x[0].to_f64(), p.x[1].to_f64());
                    (a / 6.0).ln().powi(2) + (b / 4.0).ln().powi(2)
                }
                _ => {
                    1.0 + p
                        .x
                        .iter()
                        .map(|r| (r.to_f64() / 5.0).ln().powi(2))
                        .sum::<f64>()
                }
            };
            Ok(Some(v))
        }
        fn exhausted(&self) -> bool {
            self.evaluated > 10_000
        }
    }

    #[test]
    fn the_search_finds_a_known_pair_and_keeps_the_limit() {
        let limit = Rational::from(200);
        let all = starts(2, &limit, None);
        assert_eq!(all.len(), 4);
        assert!(all.iter().all(|p| p.admissible(&limit)));
        let mut bowl = Bowl { evaluated: 0 };
        let (best, v) = all
            .into_iter()
            .map(|s| pattern_search(s, &limit, &mut bowl).unwrap().unwrap())
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        assert_eq!(best.pairs(), 1);
        assert!(v < 1e-5, "{best:?} {v}");
        let poles = best.poles();
        assert!((poles[0].re.to_f64() + 6.0).abs() < 0.02, "{poles:?}");
        assert!((poles[1].im.to_f64() - 4.0).abs() < 0.02, "{poles:?}");
        // A move past the limit lands on it.
        let p = Point {
            reals: 2,
            x: vec![Rational::from(150), Rational::from(10)],
        };
        let m = p.moved(0, 2.0, &limit).unwrap();
        assert_eq!(m.x[0], limit);
        let pair = Point {
            reals: 0,
            x: vec![Rational::from(150), Rational::from(100)],
        };
        let m = pair.moved(1, 2.0, &limit).unwrap();
        assert!(
            m.admissible(&limit) && m.x[1] > 100 && m.x[0] < 150,
            "{m:?}"
        );
    }

    #[test]
    fn reference_points_round_trip_the_spectrum() {
        // A − LC = [[−2, 1], [−5, 0]]: poles −1 ± 2i.
        let h = RMat::parse(&[&["-2", "1"], &["-5", "0"]]).unwrap();
        let p = reference_point(&h).unwrap();
        assert_eq!(p.pairs(), 1);
        assert_eq!(
            p.poles(),
            vec![Pole::parse("-1-2i").unwrap(), Pole::parse("-1+2i").unwrap()]
        );
        let unstable = RMat::parse(&[&["1", "0"], &["0", "-1"]]).unwrap();
        assert!(reference_point(&unstable).is_none());
    }
}

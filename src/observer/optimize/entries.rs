//! The second stage of [`super::optimize`] for plants with p > 1 outputs: a compass search on
//! the entries of L.
//!
//! Pole placement with p > 1 outputs places a rank-one gain L = L₁wᵀ, which reads one output
//! combination only; a plant measured at several places usually does better with a gain that
//! weighs every output by how much it can be trusted. The n·p entries of L are free, and no
//! rational spectrum describes them, so this stage moves the entries directly, starting from
//! the pole search's winner. Nothing here is trusted: every candidate is certified by the
//! caller's evaluator (its error hull, which needs the sampled-data error recursion to be
//! contracting, so an unstable candidate is simply not certified).

use super::OptimizeError;
use crate::exact::{parse_rational, RMat, Rational};

/// What the entry search needs from an evaluator: the objective of a gain (`None` when its
/// hull could not be certified) and whether the evaluation budget is spent.
pub(super) trait EvaluateGain {
    /// The objective of the gain `l` (smaller is better).
    fn gain_value(&mut self, l: &RMat) -> Result<Option<f64>, OptimizeError>;
    /// `true` once no more candidates may be evaluated.
    fn exhausted(&self) -> bool;
}

/// First relative step of the entry search (a fraction of the row's scale).
const FIRST_STEP: f64 = 0.5;
/// The search ends when the relative step falls below this.
const LAST_STEP: f64 = 1.0 / 512.0;
/// Significant digits of every entry moved (placed gains stay short).
const DIGITS: u32 = 6;

/// Compass search on the entries of `start` (objective `value`): each sweep tries every entry
/// Lᵢⱼ ± step·sᵢ, sᵢ the largest |Lᵢₖ| of row i of `start` (1 for a zero row), and takes the
/// first improving move; a sweep without improvement halves the step, from [`FIRST_STEP`] down
/// to [`LAST_STEP`]. Additive moves relative to the row let an entry that starts at 0 (an
/// output the rank-one gain ignores) grow. Returns the best gain found and its objective.
///
/// ## Reference
/// T. G. Kolda, R. M. Lewis, V. Torczon, "Optimization by direct search: new perspectives on
/// some classical and modern methods", *SIAM Review* 45 (2003) 385–482, §3 (compass search).
pub(super) fn refine_entries(
    start: RMat,
    value: f64,
    eval: &mut dyn EvaluateGain,
) -> Result<(RMat, f64), OptimizeError> {
    let scale: Vec<f64> = (0..start.rows())
        .map(|i| {
            let s = (0..start.cols())
                .map(|j| start[(i, j)].to_f64().abs())
                .fold(0.0, f64::max);
            if s > 0.0 {
                s
            } else {
                1.0
            }
        })
        .collect();
    let mut best = (start, value);
    let mut step = FIRST_STEP;
    while step > LAST_STEP && !eval.exhausted() {
        if !sweep(&mut best, step, &scale, eval)? {
            step /= 2.0;
        }
    }
    Ok(best)
}

/// One sweep over every entry with relative step `step`; `true` when it improved. It stops
/// early once the evaluation budget is spent.
fn sweep(
    best: &mut (RMat, f64),
    step: f64,
    scale: &[f64],
    eval: &mut dyn EvaluateGain,
) -> Result<bool, OptimizeError> {
    let mut improved = false;
    for i in 0..best.0.rows() {
        for j in 0..best.0.cols() {
            for sign in [1.0, -1.0] {
                if eval.exhausted() {
                    return Ok(improved);
                }
                let Some(cand) = moved(&best.0, i, j, sign * step * scale[i]) else {
                    continue;
                };
                if let Some(v) = eval.gain_value(&cand)? {
                    if v < best.1 {
                        *best = (cand, v);
                        improved = true;
                        break;
                    }
                }
            }
        }
    }
    Ok(improved)
}

/// `l` with entry (i, j) moved by `by` and rounded to [`DIGITS`] significant digits (exactly 0
/// when the move lands within a millionth of |by| of 0, so an entry can return to 0); `None`
/// when the rounding gives the entry back unchanged.
fn moved(l: &RMat, i: usize, j: usize, by: f64) -> Option<RMat> {
    let x = l[(i, j)].to_f64() + by;
    let entry = if x.abs() <= by.abs() * 1e-6 {
        Rational::new()
    } else {
        parse_rational(&format!("{:.*e}", (DIGITS - 1) as usize, x)).ok()?
    };
    if entry == l[(i, j)] {
        return None;
    }
    let mut out = l.clone();
    out[(i, j)] = entry;
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A convex bowl in the entries with its minimum at a known gain; gains with an entry
    /// above 100 are "not certified".
    struct Bowl {
        target: [f64; 4],
        evaluated: usize,
    }

    impl EvaluateGain for Bowl {
        fn gain_value(&mut self, l: &RMat) -> Result<Option<f64>, OptimizeError> {
            self.evaluated += 1;
            let x: Vec<f64> = l.as_slice().iter().map(Rational::to_f64).collect();
            if x.iter().any(|v| *v > 100.0) {
                return Ok(None);
            }
            Ok(Some(
                x.iter()
                    .zip(&self.target)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum(),
            ))
        }
        fn exhausted(&self) -> bool {
            self.evaluated >= 5000
        }
    }

    #[test]
    fn the_entry_search_grows_a_zero_column_to_the_minimum() {
        let mut start = RMat::zeros(2, 2);
        start[(0, 0)] = Rational::from(10);
        start[(1, 0)] = Rational::from(40);
        let mut bowl = Bowl {
            target: [12.0, 3.0, 35.0, -8.0],
            evaluated: 0,
        };
        let v0 = bowl.gain_value(&start).unwrap().unwrap();
        let (l, v) = refine_entries(start, v0, &mut bowl).unwrap();
        assert!(v < 0.05 && v < v0, "v = {v}");
        assert!((l[(0, 1)].to_f64() - 3.0).abs() < 0.2, "{l}");
        assert!((l[(1, 1)].to_f64() + 8.0).abs() < 0.2, "{l}");
    }
}

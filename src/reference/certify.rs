//! Exact bound certification for Bernstein polynomials: convex hull plus de Casteljau
//! subdivision (branch and bound), with exact witnesses (docs/design.md §6, erratum E9).
//!
//! Two facts carry everything (derived in `proofs/reference.md`):
//! - convex hull: on a piece, min cₖ ≤ p(t) ≤ max cₖ;
//! - subdivision: the control points of each half are convex combinations of the parent's, so
//!   the hull of a child lies inside the hull of its parent, and the end control points are
//!   exact values of p at the piece ends.
//!
//! ## Reference
//! J. Garloff, *Convergent bounds for the range of multivariate polynomials*, Interval
//! Mathematics 1985, LNCS 212, 37–56 (Bernstein range bounds with subdivision).

use super::bernstein::Bernstein;
use crate::exact::{rational_to_decimal, rational_to_string};
use crate::verdict::Verdict;
use rug::Rational;
use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;

/// A lower bound to prove: p(t) ≥ b (or p(t) > b when `strict`) for all t ∈ [t₀, t_f].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LowerBound {
    /// The bound b.
    pub bound: Rational,
    /// Whether the inequality is strict.
    pub strict: bool,
}

impl LowerBound {
    fn holds(&self, v: &Rational) -> bool {
        if self.strict {
            *v > self.bound
        } else {
            *v >= self.bound
        }
    }
}

/// Proof that p ≥ b on [t₀, t_f]: a partition of [t₀, t_f] into `pieces` subintervals on each of
/// which the smallest control point is ≥ `certified_bound` ≥ b (> b when strict).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BoundCertificate {
    /// min over the partition of the smallest control point: p(t) ≥ this for all t.
    pub certified_bound: Rational,
    /// Number of pieces of the partition (1 = the plain hull test sufficed).
    pub pieces: usize,
}

/// An exact witness that a bound fails: p(`t`) = `value` violates it, t ∈ [t₀, t_f].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BoundViolation {
    /// The witness time (rational, inside [t₀, t_f]).
    pub t: Rational,
    /// The exact value p(t).
    pub value: Rational,
}

struct Piece {
    lower: Rational,
    seq: u64,
    poly: Bernstein,
}

impl PartialEq for Piece {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Piece {}
impl PartialOrd for Piece {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Piece {
    fn cmp(&self, other: &Self) -> Ordering {
        self.lower.cmp(&other.lower).then(self.seq.cmp(&other.seq))
    }
}

fn piece(poly: Bernstein, seq: u64) -> Reverse<Piece> {
    let lower = poly.hull().0.clone();
    Reverse(Piece { lower, seq, poly })
}

/// Decides p ≥ b (or p > b) on the whole interval of `p`, exactly.
///
/// Branch and bound: always split the piece with the smallest hull bound at its midpoint.
/// `Certified` carries the partition bound (a proof by the convex-hull property);
/// `Refuted` carries an exact witness time (an end of some piece, where the end control point is
/// the exact value); `Inconclusive` when `max_pieces` pieces did not decide (e.g. p touches b),
/// with the numbers. Deterministic: the same input gives the same answer.
pub fn check_lower(
    p: &Bernstein,
    bound: &LowerBound,
    max_pieces: usize,
) -> Verdict<BoundCertificate, BoundViolation> {
    for (t, v) in [(p.t0(), p.first()), (p.tf(), p.last())] {
        if !bound.holds(v) {
            return Verdict::Refuted(BoundViolation {
                t: t.clone(),
                value: v.clone(),
            });
        }
    }
    let mut heap = BinaryHeap::new();
    let mut seq = 0u64;
    heap.push(piece(p.clone(), seq));
    loop {
        let Some(Reverse(lowest)) = heap.pop() else {
            // Unreachable: the heap holds the partition, which is never empty.
            return Verdict::Inconclusive {
                reason: "empty partition".to_owned(),
            };
        };
        if bound.holds(&lowest.lower) {
            return Verdict::Certified(BoundCertificate {
                certified_bound: lowest.lower,
                pieces: heap.len() + 1,
            });
        }
        if heap.len() + 1 >= max_pieces {
            return Verdict::Inconclusive {
                reason: format!(
                    "bound {} not decided with {} pieces: smallest hull bound {} on [{}, {}]",
                    rational_to_string(&bound.bound),
                    heap.len() + 1,
                    rational_to_decimal(&lowest.lower, 12),
                    rational_to_decimal(lowest.poly.t0(), 12),
                    rational_to_decimal(lowest.poly.tf(), 12),
                ),
            };
        }
        let (left, right) = lowest.poly.split_half();
        if !bound.holds(left.last()) {
            return Verdict::Refuted(BoundViolation {
                t: left.tf().clone(),
                value: left.last().clone(),
            });
        }
        heap.push(piece(left, seq + 1));
        heap.push(piece(right, seq + 2));
        seq += 2;
    }
}

/// Decides p ≤ b (or p < b) on the whole interval, exactly: [`check_lower`] applied to −p.
/// The certificate's `certified_bound` is then an upper bound of p, the witness value is p(t).
pub fn check_upper(
    p: &Bernstein,
    bound: &Rational,
    strict: bool,
    max_pieces: usize,
) -> Verdict<BoundCertificate, BoundViolation> {
    let neg = LowerBound {
        bound: Rational::from(-bound),
        strict,
    };
    match check_lower(&p.neg(), &neg, max_pieces) {
        Verdict::Certified(c) => Verdict::Certified(BoundCertificate {
            certified_bound: -c.certified_bound,
            pieces: c.pieces,
        }),
        Verdict::Refuted(w) => Verdict::Refuted(BoundViolation {
            t: w.t,
            value: -w.value,
        }),
        Verdict::Inconclusive { reason } => Verdict::Inconclusive { reason },
    }
}

/// A certified enclosure of one extreme value of p on [t₀, t_f]: for the minimum,
/// `certified` ≤ min p ≤ `attained` = p(`at`); for the maximum, p(`at`) = `attained` ≤ max p ≤
/// `certified`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Extreme {
    /// The proved bound (by the convex-hull property on a partition).
    pub certified: Rational,
    /// An exact value of p, attained at `at`.
    pub attained: Rational,
    /// Where `attained` is attained.
    pub at: Rational,
}

/// Encloses min p on [t₀, t_f]: branch and bound until the proved lower bound is within `tol`
/// of the best attained value, or `max_pieces` pieces. The result is rigorous either way; `tol`
/// only governs its tightness.
pub fn min_enclosure(p: &Bernstein, tol: &Rational, max_pieces: usize) -> Extreme {
    let (mut best, mut at) = if p.first() <= p.last() {
        (p.first().clone(), p.t0().clone())
    } else {
        (p.last().clone(), p.tf().clone())
    };
    let mut heap = BinaryHeap::new();
    let mut seq = 0u64;
    heap.push(piece(p.clone(), seq));
    loop {
        let Some(Reverse(lowest)) = heap.pop() else {
            // Unreachable (the partition is never empty); the hull of p is still a valid bound.
            return Extreme {
                certified: p.hull().0.clone(),
                attained: best,
                at,
            };
        };
        let gap = Rational::from(&best - &lowest.lower);
        if gap <= *tol || heap.len() + 1 >= max_pieces {
            return Extreme {
                certified: lowest.lower,
                attained: best,
                at,
            };
        }
        let (left, right) = lowest.poly.split_half();
        if *left.last() < best {
            best = left.last().clone();
            at = left.tf().clone();
        }
        heap.push(piece(left, seq + 1));
        heap.push(piece(right, seq + 2));
        seq += 2;
    }
}

/// Encloses max p on [t₀, t_f]; see [`min_enclosure`] (applied to −p).
pub fn max_enclosure(p: &Bernstein, tol: &Rational, max_pieces: usize) -> Extreme {
    let e = min_enclosure(&p.neg(), tol, max_pieces);
    Extreme {
        certified: -e.certified,
        attained: -e.attained,
        at: e.at,
    }
}

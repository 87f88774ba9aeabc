//! One interface for the interval arithmetics the formulas are written in, so that each formula
//! (the observer step, the lumped-uncertainty bound) is written once and run in any of them.
//!
//! | type | rounding | encloses? | used for |
//! |---|---|---|---|
//! | inari's [`Interval`] | tightest outward (IEEE 1788) | yes, for any inputs | reference, fallback for unbounded inputs |
//! | [`Ends`] = `EndsR<true>` | one-ulp outward step per operation (`proofs/fast-kernel.md`) | yes, for finite inputs | the hot loop |
//! | [`NearestEnds`](super::NearestEnds) = `EndsR<false>` | round to nearest | **no** | the rigor-overhead baseline of the benchmarks |
//!
//! The inclusion property of every operation is that of the implementing type: for inari and
//! [`Ends`] the result contains the exact result for every point of the operands (for `Ends`,
//! when the operands' ends are finite; [`Arith::NEEDS_FINITE`] tells callers to check).

use super::fast::{Coef, EndsR};
use inari::Interval;
use std::ops::{Add, Mul, Neg, Sub};

#[cfg(doc)]
use super::fast::Ends;

/// An interval arithmetic the generic formulas run in (see the module docs for the guarantee).
pub trait Arith:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// The arithmetic's products need finite operand ends (`Ends`): callers check inputs and
    /// results and fall back to inari otherwise.
    const NEEDS_FINITE: bool;
    /// The same set as an inari interval `x` (for `Ends`: its two ends).
    fn of(x: Interval) -> Self;
    /// The point `x`.
    fn point(x: f64) -> Self;
    /// The pair (lo, hi) as stored by a caller. For `EndsR` the pair itself, even when lo > hi
    /// (the paper's bound dynamics can cross; nothing computed from a crossed pair is an
    /// enclosure); for inari the interval [lo, hi], or `ENTIRE` when that is not an interval.
    fn from_ends(lo: f64, hi: f64) -> Self;
    /// `x` in this arithmetic from its ends `(x.inf(), x.sup())` computed beforehand: the same
    /// value as [`Arith::of`]`(x)` whenever `ends` are those ends (an interval type keeps `x`).
    fn of_ends(x: Interval, ends: (f64, f64)) -> Self;
    /// Back to inari (`ENTIRE` when the ends do not form an interval).
    fn to_interval(self) -> Interval;
    /// Lower end.
    fn lo(self) -> f64;
    /// Upper end.
    fn hi(self) -> f64;
    /// Both ends finite.
    fn is_finite(self) -> bool {
        self.lo().is_finite() && self.hi().is_finite()
    }
    /// {|x| : x ∈ self}.
    fn abs(self) -> Self;
    /// The intersection, `None` when empty.
    fn intersect(self, other: Self) -> Option<Self>;
    /// The hull of self ∪ (−self).
    fn symmetric(self) -> Self;
    /// Contains t·x for every t ∈ [0, h] and x ∈ self (h ≥ 0).
    fn scale_from_zero(self, h: f64) -> Self;
    /// self ⊆ other.
    fn subset(self, other: Self) -> bool;
    /// A slightly larger box, the candidate of an a-priori (Picard) enclosure:
    /// [lo − ε, hi + ε] with ε = 0.05·(hi − lo) + 10⁻³⁰⁰ + 10⁻¹⁵·max(|lo|, |hi|). Any inflation
    /// is sound there: only the verified inclusion of the next iterate matters.
    fn inflate(self) -> Self;
    /// c·x for one compiled matrix coefficient (contains a·x for every a in c, x in self).
    fn coef_term(c: Coef, x: Self) -> Self;
    /// acc + c·x (contains a + b·x for every a ∈ acc, b ∈ c, x ∈ self).
    fn coef_accumulate(acc: Self, c: Coef, x: Self) -> Self;
}

/// The ε of [`Arith::inflate`].
#[inline(always)]
fn inflation(lo: f64, hi: f64) -> f64 {
    0.05 * (hi - lo) + 1e-300 + 1e-15 * lo.abs().max(hi.abs())
}

impl<const O: bool> Arith for EndsR<O> {
    const NEEDS_FINITE: bool = true;

    #[inline(always)]
    fn of(x: Interval) -> Self {
        EndsR::<O>::of(x)
    }

    #[inline(always)]
    fn point(x: f64) -> Self {
        EndsR::<O>::point(x)
    }

    #[inline(always)]
    fn from_ends(lo: f64, hi: f64) -> Self {
        EndsR::<O> { lo, hi }
    }

    #[inline(always)]
    fn of_ends(_x: Interval, (lo, hi): (f64, f64)) -> Self {
        EndsR::<O> { lo, hi }
    }

    #[inline(always)]
    fn to_interval(self) -> Interval {
        EndsR::<O>::to_interval(self)
    }

    #[inline(always)]
    fn lo(self) -> f64 {
        self.lo
    }

    #[inline(always)]
    fn hi(self) -> f64 {
        self.hi
    }

    #[inline(always)]
    fn abs(self) -> Self {
        EndsR::<O>::abs(self)
    }

    #[inline(always)]
    fn intersect(self, other: Self) -> Option<Self> {
        EndsR::<O>::intersect(self, other)
    }

    #[inline(always)]
    fn symmetric(self) -> Self {
        EndsR::<O> {
            lo: self.lo.min(-self.hi),
            hi: self.hi.max(-self.lo),
        }
    }

    #[inline(always)]
    fn scale_from_zero(self, h: f64) -> Self {
        EndsR::<O>::scale_from_zero(self, h)
    }

    #[inline(always)]
    fn subset(self, other: Self) -> bool {
        EndsR::<O>::subset(self, other)
    }

    #[inline(always)]
    fn inflate(self) -> Self {
        let eps = inflation(self.lo, self.hi);
        EndsR::<O> {
            lo: self.lo - eps,
            hi: self.hi + eps,
        }
    }

    #[inline(always)]
    fn coef_term(c: Coef, x: Self) -> Self {
        super::fast::term(c, x)
    }

    #[inline(always)]
    fn coef_accumulate(acc: Self, c: Coef, x: Self) -> Self {
        super::fast::accumulate(acc, c, x)
    }
}

/// The coefficient as the inari interval it was compiled from (the ends are stored exactly).
#[inline]
fn coef_interval(c: Coef) -> Interval {
    match c {
        Coef::One => Interval::try_from((1.0, 1.0)).unwrap_or(Interval::ENTIRE),
        Coef::Pos(lo, hi) | Coef::Neg(lo, hi) | Coef::Span(lo, hi) => {
            Interval::try_from((lo, hi)).unwrap_or(Interval::ENTIRE)
        }
    }
}

impl Arith for Interval {
    const NEEDS_FINITE: bool = false;

    #[inline]
    fn of(x: Interval) -> Self {
        x
    }

    #[inline]
    fn point(x: f64) -> Self {
        super::point(x)
    }

    #[inline]
    fn from_ends(lo: f64, hi: f64) -> Self {
        Interval::try_from((lo, hi)).unwrap_or(Interval::ENTIRE)
    }

    #[inline]
    fn of_ends(x: Interval, _ends: (f64, f64)) -> Self {
        x
    }

    #[inline]
    fn to_interval(self) -> Interval {
        self
    }

    #[inline]
    fn lo(self) -> f64 {
        self.inf()
    }

    #[inline]
    fn hi(self) -> f64 {
        self.sup()
    }

    #[inline]
    fn abs(self) -> Self {
        Interval::abs(self)
    }

    #[inline]
    fn intersect(self, other: Self) -> Option<Self> {
        let x = self.intersection(other);
        (!x.is_empty()).then_some(x)
    }

    #[inline]
    fn symmetric(self) -> Self {
        (-self).convex_hull(self)
    }

    #[inline]
    fn scale_from_zero(self, h: f64) -> Self {
        super::point(0.0).convex_hull(super::point(h)) * self
    }

    #[inline]
    fn subset(self, other: Self) -> bool {
        Interval::subset(self, other)
    }

    #[inline]
    fn inflate(self) -> Self {
        let (lo, hi) = (self.inf(), self.sup());
        let eps = inflation(lo, hi);
        Interval::try_from((lo - eps, hi + eps)).unwrap_or(Interval::ENTIRE)
    }

    #[inline]
    fn coef_term(c: Coef, x: Self) -> Self {
        match c {
            Coef::One => x,
            _ => coef_interval(c) * x,
        }
    }

    #[inline]
    fn coef_accumulate(acc: Self, c: Coef, x: Self) -> Self {
        acc + Self::coef_term(c, x)
    }
}

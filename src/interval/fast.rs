//! Outward-rounded kernels on plain `(lo, hi)` pairs for the observer's hot loop
//! (`proofs/fast-kernel.md`).
//!
//! inari rounds every operation to the tightest enclosure; that costs a classification of both
//! operands and an error-free transformation per end. In the observer step the matrices are
//! fixed, small and mostly structured (zeros, ones, integer points, thin diagonals), so a
//! precompiled sparse product with one rounding per accumulated term is several times faster.
//!
//! The rounding rule, used everywhere here: if `c = RN(z)` is the round-to-nearest result of one
//! IEEE 754 operation (`+`, `−`, `×`, or a fused multiply-add, each rounded once) with exact
//! value `z`, then z lies between the two neighbours of c, and `dn(c) = RN(c − δ(c))`,
//! `up(c) = RN(c + δ(c))` with δ(c) = |c|·2⁻⁵² + 2⁻¹⁰⁷⁴ lie at or beyond them, so
//! `dn(c) ≤ z ≤ up(c)` (Lemmas 1 and 2 of the proof; at overflow the step lands on the largest
//! finite float, still on the correct side of `z`). Branch-free, and at most two floats wider per
//! operation than a directed-rounding implementation.
//!
//! Preconditions, checked by the callers: every input end is finite (so no `∞ − ∞` or `0·∞`
//! can arise from inputs). Intermediate overflow gives an infinite end, which is still a valid
//! (unbounded) enclosure; the caller checks the final results for finiteness and falls back to
//! inari when they are not.

use super::arith::Arith;
use super::IMat;
use inari::Interval;

/// An outward-rounded interval `[lo, hi]`: an enclosure (see [`EndsR`]).
pub type Ends = EndsR<true>;

/// [`EndsR`] in plain round-to-nearest arithmetic: not an enclosure (benchmark baseline only).
pub type NearestEnds = EndsR<false>;

/// 2⁻⁵² and the smallest positive *normal* float 2⁻¹⁰²²: δ(c) = |c|·2⁻⁵² + 2⁻¹⁰²² is at least
/// the gap between c and either neighbouring float (`proofs/fast-kernel.md`, Lemma 2). (The
/// smallest subnormal would do as well, but a subnormal operand costs a microcode assist on
/// every operation on common x86 cores: ~40× slower.)
const ULP_FACTOR: f64 = f64::EPSILON;
const ETA: f64 = f64::MIN_POSITIVE;

/// δ(c) ≥ the distance from c to its neighbours, finite for every c (|c| is capped at the
/// largest float first, so ±∞ give a finite δ and NaN stays NaN after the sum).
#[inline(always)]
fn gap_bound(c: f64) -> f64 {
    let a = c.abs().min(f64::MAX);
    if cfg!(target_feature = "fma") {
        a.mul_add(ULP_FACTOR, ETA)
    } else {
        a * ULP_FACTOR + ETA
    }
}

/// The lower end of one rounded result: at or below its predecessor when outward
/// (c − δ(c), rounded, which is ≤ pred(c); −∞ stays −∞, +∞ becomes the largest float, NaN stays
/// NaN). Branch-free, two floats wider at most than a directed rounding.
#[inline(always)]
fn dn<const O: bool>(x: f64) -> f64 {
    if O {
        let y = x - gap_bound(x);
        if y > f64::MAX {
            f64::MAX
        } else {
            y
        }
    } else {
        x
    }
}

/// The upper end of one rounded result: at or above its successor when outward (see [`dn`]).
#[inline(always)]
fn up<const O: bool>(x: f64) -> f64 {
    if O {
        let y = x + gap_bound(x);
        if y < -f64::MAX {
            -f64::MAX
        } else {
            y
        }
    } else {
        x
    }
}

/// Lower end of a·b + c: with a hardware fused multiply-add (one rounding, `target_feature =
/// "fma"`, which `.cargo/config.toml` selects) one step; otherwise the product and the sum are
/// each rounded and stepped (a software `fma` is not trusted on every platform).
#[inline(always)]
fn fma_dn<const O: bool>(a: f64, b: f64, c: f64) -> f64 {
    if cfg!(target_feature = "fma") {
        dn::<O>(a.mul_add(b, c))
    } else {
        dn::<O>(dn::<O>(a * b) + c)
    }
}

/// Upper end of a·b + c (see [`fma_dn`]).
#[inline(always)]
fn fma_up<const O: bool>(a: f64, b: f64, c: f64) -> f64 {
    if cfg!(target_feature = "fma") {
        up::<O>(a.mul_add(b, c))
    } else {
        up::<O>(up::<O>(a * b) + c)
    }
}

/// A closed interval `[lo, hi]` as two floats (`lo ≤ hi` whenever built by this module from
/// finite inputs).
///
/// `OUTWARD = true` ([`Ends`]) steps every rounded end outward: an enclosure. `OUTWARD =
/// false` ([`NearestEnds`]) keeps round-to-nearest ends: the same formulas in plain floating
/// point, **not** an enclosure — the baseline that measures what rigor costs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EndsR<const OUTWARD: bool> {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl<const O: bool> EndsR<O> {
    /// The ends of an inari interval (`[−∞, +∞]` ends stay infinite).
    #[inline]
    pub fn of(x: Interval) -> Self {
        EndsR::<O> {
            lo: x.inf(),
            hi: x.sup(),
        }
    }

    /// The point `x`.
    #[inline]
    pub fn point(x: f64) -> Self {
        EndsR::<O> { lo: x, hi: x }
    }

    /// Both ends finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }

    /// Back to inari: the same set, or `ENTIRE` if the ends are not an interval (NaN).
    #[inline]
    pub fn to_interval(self) -> Interval {
        Interval::try_from((self.lo, self.hi)).unwrap_or(Interval::ENTIRE)
    }

    /// Outward `[0, h]·self` for `h ≥ 0`: contains t·x for all t ∈ [0, h], x ∈ self. The exact
    /// set is [min(0, h·lo), max(0, h·hi)] (the product is linear in t and in x).
    #[inline]
    pub fn scale_from_zero(self, h: f64) -> EndsR<O> {
        EndsR::<O> {
            lo: dn::<O>(h * self.lo).min(0.0),
            hi: up::<O>(h * self.hi).max(0.0),
        }
    }

    /// `self ⊆ other`.
    #[inline]
    pub fn subset(self, other: EndsR<O>) -> bool {
        self.lo >= other.lo && self.hi <= other.hi
    }
}

impl<const O: bool> std::ops::Add for EndsR<O> {
    type Output = EndsR<O>;

    /// Outward sum: contains x + y for all x ∈ self, y ∈ `other`.
    #[inline]
    fn add(self, other: EndsR<O>) -> EndsR<O> {
        EndsR::<O> {
            lo: dn::<O>(self.lo + other.lo),
            hi: up::<O>(self.hi + other.hi),
        }
    }
}

impl<const O: bool> std::ops::Sub for EndsR<O> {
    type Output = EndsR<O>;

    /// Outward difference: contains x − y for all x ∈ self, y ∈ `other`.
    #[inline]
    fn sub(self, other: EndsR<O>) -> EndsR<O> {
        EndsR::<O> {
            lo: dn::<O>(self.lo - other.hi),
            hi: up::<O>(self.hi - other.lo),
        }
    }
}

impl<const O: bool> std::ops::Mul for EndsR<O> {
    type Output = EndsR<O>;

    /// Outward product: contains x·y for all x ∈ self, y ∈ `other`, **for finite ends** (the
    /// callers check; with an infinite end `0·∞` would give a NaN that `min`/`max` drop). The
    /// exact ends are the min and max of the four end products (bilinearity); round to nearest
    /// is monotone, so the min/max of the rounded products are the rounded min/max.
    #[inline]
    fn mul(self, other: EndsR<O>) -> EndsR<O> {
        debug_assert!(
            self.is_finite() && other.is_finite(),
            "Ends::mul needs finite ends"
        );
        let (p1, p2, p3, p4) = (
            self.lo * other.lo,
            self.lo * other.hi,
            self.hi * other.lo,
            self.hi * other.hi,
        );
        EndsR::<O> {
            lo: dn::<O>(p1.min(p2).min(p3.min(p4))),
            hi: up::<O>(p1.max(p2).max(p3.max(p4))),
        }
    }
}

impl<const O: bool> std::ops::Neg for EndsR<O> {
    type Output = EndsR<O>;

    /// −x (exact).
    #[inline]
    fn neg(self) -> EndsR<O> {
        EndsR::<O> {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
}

impl<const O: bool> EndsR<O> {
    /// {|x| : x ∈ self} (exact).
    #[inline]
    pub fn abs(self) -> EndsR<O> {
        if self.lo >= 0.0 {
            self
        } else if self.hi <= 0.0 {
            -self
        } else {
            EndsR::<O> {
                lo: 0.0,
                hi: (-self.lo).max(self.hi),
            }
        }
    }

    /// The intersection, or `None` when it is empty (exact).
    #[inline]
    pub fn intersect(self, other: EndsR<O>) -> Option<EndsR<O>> {
        let e = EndsR::<O> {
            lo: self.lo.max(other.lo),
            hi: self.hi.min(other.hi),
        };
        (e.lo <= e.hi).then_some(e)
    }

    /// The largest magnitude of an end.
    #[inline]
    pub fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }
}

/// One stored matrix entry, classified once when the matrix is compiled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Coef {
    /// The point 1: the term is x itself.
    One,
    /// [a̲, ā] with a̲ > 0 (a point when a̲ = ā): the term's ends are a̲ or ā times x̲ (lower)
    /// and x̄ (upper), the factor chosen by the sign of that end.
    Pos(f64, f64),
    /// [a̲, ā] with ā < 0: the term's ends are a̲ or ā times x̄ (lower) and x̲ (upper).
    Neg(f64, f64),
    /// [a̲, ā] with a̲ ≤ 0 ≤ ā, not the point 0: the four end products.
    Span(f64, f64),
}

impl Coef {
    /// For a signed coefficient, the (factor, end of x) giving the lower and the upper end of
    /// the product: for a̲ > 0 the product a·ξ is increasing in ξ for every a, so its minimum
    /// is at ξ = x̲, where the smallest factor is a̲ if x̲ ≥ 0 and ā otherwise; likewise for the
    /// rest (`proofs/fast-kernel.md`).
    #[inline(always)]
    fn signed_ends<const O: bool>(
        al: f64,
        ah: f64,
        positive: bool,
        x: EndsR<O>,
    ) -> ((f64, f64), (f64, f64)) {
        if positive {
            (
                (if x.lo >= 0.0 { al } else { ah }, x.lo),
                (if x.hi >= 0.0 { ah } else { al }, x.hi),
            )
        } else {
            (
                (if x.hi >= 0.0 { al } else { ah }, x.hi),
                (if x.lo >= 0.0 { ah } else { al }, x.lo),
            )
        }
    }
}

/// A sparse interval matrix compiled for outward products with [`Ends`] vectors. Zero entries
/// (the point 0) are dropped: 0·x = 0 exactly for bounded x, so the product is unchanged.
#[derive(Clone, Debug, PartialEq)]
pub struct SparseMat {
    rows: usize,
    cols: usize,
    /// Row i's entries are `entries[start[i]..start[i + 1]]`.
    start: Vec<usize>,
    entries: Vec<(usize, Coef)>,
}

impl SparseMat {
    /// Compiles `m`; `None` if an entry is unbounded (the kernel needs finite coefficients).
    pub fn compile(m: &IMat) -> Option<Self> {
        let mut start = Vec::with_capacity(m.rows() + 1);
        let mut entries = Vec::new();
        for i in 0..m.rows() {
            start.push(entries.len());
            for (j, a) in m.row(i).iter().enumerate() {
                let (lo, hi) = (a.inf(), a.sup());
                if !(lo.is_finite() && hi.is_finite()) {
                    return None;
                }
                let coef = if lo == 0.0 && hi == 0.0 {
                    continue;
                } else if lo == 1.0 && hi == 1.0 {
                    Coef::One
                } else if lo > 0.0 {
                    Coef::Pos(lo, hi)
                } else if hi < 0.0 {
                    Coef::Neg(lo, hi)
                } else {
                    Coef::Span(lo, hi)
                };
                entries.push((j, coef));
            }
        }
        start.push(entries.len());
        Some(SparseMat {
            rows: m.rows(),
            cols: m.cols(),
            start,
            entries,
        })
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// `out = self·x`: contains A·x for every A in the compiled matrix and x ∈ [x], in the
    /// arithmetic `T` (an enclosure for [`Ends`] and inari's `Interval`). No allocation.
    /// Panics on a shape mismatch.
    #[inline(always)]
    pub fn mul_vec_into<T: Arith>(&self, x: &[T], out: &mut [T]) {
        assert!(
            x.len() == self.cols && out.len() == self.rows,
            "SparseMat::mul_vec_into: shape"
        );
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.row_dot(i, x, None);
        }
    }

    /// `out += self·x` (same inclusion property). No allocation.
    #[inline(always)]
    pub fn mul_vec_add_into<T: Arith>(&self, x: &[T], out: &mut [T]) {
        assert!(
            x.len() == self.cols && out.len() == self.rows,
            "SparseMat::mul_vec_add_into: shape"
        );
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.row_dot(i, x, Some(*o));
        }
    }

    /// Row i times x, plus `acc` when given. The first term of a row without `acc` is exact
    /// (`One`) or one rounding per end; every further term is one fused multiply-add per end
    /// (`Pos`, `Neg`), or a product then a sum (`Span`) or a sum (`One`).
    #[inline(always)]
    fn row_dot<T: Arith>(&self, i: usize, x: &[T], acc: Option<T>) -> T {
        let row = &self.entries[self.start[i]..self.start[i + 1]];
        let mut it = row.iter();
        let mut acc = match acc {
            Some(a) => a,
            None => match it.next() {
                None => return T::point(0.0),
                Some(&(j, c)) => T::coef_term(c, x[j]),
            },
        };
        for &(j, c) in it {
            acc = T::coef_accumulate(acc, c, x[j]);
        }
        acc
    }
}

/// A [`SparseMat`] with R rows and C columns in fixed-size arrays, for the small shapes of the
/// observer's hot loop: the same stored entries in the same order, so
/// [`FixedMat::mul_vec`] performs exactly the operations of [`SparseMat::mul_vec_into`] (the
/// same binary64 results) without the row bookkeeping of a runtime shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedMat<const R: usize, const C: usize> {
    /// Row i's stored entries are `entries[i][..len[i]]` (column, coefficient).
    entries: [[(usize, Coef); C]; R],
    len: [usize; R],
}

impl SparseMat {
    /// The same matrix as a [`FixedMat`]; `None` unless it has exactly R rows and C columns.
    pub fn fixed<const R: usize, const C: usize>(&self) -> Option<FixedMat<R, C>> {
        if self.rows != R || self.cols != C {
            return None;
        }
        let mut entries = [[(0, Coef::One); C]; R];
        let mut len = [0; R];
        for (i, (row, l)) in entries.iter_mut().zip(len.iter_mut()).enumerate() {
            let stored = &self.entries[self.start[i]..self.start[i + 1]];
            for (slot, e) in row.iter_mut().zip(stored) {
                *slot = *e;
            }
            *l = stored.len();
        }
        Some(FixedMat { entries, len })
    }
}

impl<const R: usize, const C: usize> FixedMat<R, C> {
    /// `self·x`: contains A·x for every A in the compiled matrix and x ∈ [x] (outward
    /// rounding; finite input ends, as for [`SparseMat::mul_vec_into`], whose operations it
    /// performs one for one: the first stored entry of a row by the private `term`, the rest
    /// by `accumulate`, an empty row the point 0).
    #[inline(always)]
    pub fn mul_vec(&self, x: &[Ends; C]) -> [Ends; R] {
        let mut out = [Ends::point(0.0); R];
        for ((o, entries), len) in out.iter_mut().zip(&self.entries).zip(self.len) {
            let row = &entries[..len.min(C)];
            if let Some((&(j, c), rest)) = row.split_first() {
                *o = rest
                    .iter()
                    .fold(term(c, x[j]), |acc, &(j, c)| accumulate(acc, c, x[j]));
            }
        }
        out
    }
}

/// The outward product c·x of one coefficient with an interval.
#[inline(always)]
pub(super) fn term<const O: bool>(c: Coef, x: EndsR<O>) -> EndsR<O> {
    match c {
        Coef::One => x,
        Coef::Pos(al, ah) | Coef::Neg(al, ah) => {
            let ((fl, el), (fh, eh)) = Coef::signed_ends(al, ah, matches!(c, Coef::Pos(..)), x);
            EndsR::<O> {
                lo: dn::<O>(fl * el),
                hi: up::<O>(fh * eh),
            }
        }
        Coef::Span(al, ah) => {
            // The exact product's ends are the min and max of the four end products; round to
            // nearest is monotone, so min/max of the rounded products are the rounded min/max.
            let (p1, p2, p3, p4) = (al * x.lo, al * x.hi, ah * x.lo, ah * x.hi);
            EndsR::<O> {
                lo: dn::<O>(p1.min(p2).min(p3.min(p4))),
                hi: up::<O>(p1.max(p2).max(p3.max(p4))),
            }
        }
    }
}

/// `acc + c·x` with one rounding per end for signed coefficients (the loop body of
/// [`SparseMat::mul_vec_into`]).
#[inline(always)]
pub(super) fn accumulate<const O: bool>(acc: EndsR<O>, c: Coef, xj: EndsR<O>) -> EndsR<O> {
    match c {
        Coef::One => acc + xj,
        Coef::Pos(al, ah) | Coef::Neg(al, ah) => {
            let ((fl, el), (fh, eh)) = Coef::signed_ends(al, ah, matches!(c, Coef::Pos(..)), xj);
            EndsR::<O> {
                lo: fma_dn::<O>(fl, el, acc.lo),
                hi: fma_up::<O>(fh, eh, acc.hi),
            }
        }
        Coef::Span(..) => acc + term(c, xj),
    }
}

//! Certified powers of an interval matrix without the wrapping effect, and the Neumann tail
//! witness (`proofs/error-hull.md` §3–§4).
//!
//! Repeated interval multiplication `[M]·[M]·…` widens like ρ(|M|)ʲ, and ρ(|M|) > 1 for
//! stable matrices that are not contractive in a monotone norm (the sampled-data observer of
//! the paper: ρ(|M|) ≈ 1.005, so after 5000 steps the radius is ~10⁸ times the entries).
//! [`PowerSequence`] instead carries a binary64 matrix `P_j` and one scalar radius:
//!
//! ```text
//! P₀ = I,   P_j = fl(M̃·P_{j−1})  (binary64, M̃ the midpoint of [M]: no wrapping),
//! δ_j ≥ max_i Σ_c |(M·P_{j−1} − P_j)_{ic}| for every M ∈ [M],   D_j = δ₁ + … + δ_j,
//! ε_j = κ·D_j.
//! ```
//!
//! The one-step defect is bounded a priori (**Lemma (dot product)**, Higham 2002, Thm 3.1 and
//! §2.1 with gradual underflow): for [M] = M̃ ± R entrywise and a binary64 dot product of n
//! terms summed in any order,
//! |Σ_l M_il P_lc − fl(Σ_l M̃_il P_lc)| ≤ Σ_l R_il|P_lc| + γ_n Σ_l |M̃_il||P_lc| + n·2⁻¹⁰²²,
//! γ_n = nu/(1 − nu), u = 2⁻⁵³ (the absolute term covers the underflow of the n products,
//! each at most 2⁻¹⁰⁷⁵, generously; it is a normal number so that no operand is subnormal).
//! Both sums are evaluated with upward rounding.
//!
//! **Lemma (mid-rad power).** Let κ ≥ 1 and suppose ‖P_j‖∞ + κD_j ≤ κ for j = 1, …, J
//! (checked by [`PowerSequence::advance`] with upward rounding). Then for every M ∈ \[M\] and
//! every j ≤ J: ‖M^j‖∞ ≤ κ and |M^j − P_j| ≤ ε_j entrywise.
//!
//! *Proof.* Fix M ∈ \[M\] and put E_j = M^j − P_j, F_j = M·P_{j−1} − P_j; by the dot-product
//! lemma ‖F_j‖∞ ≤ δ_j. From M^j = M(P_{j−1} + E_{j−1}),
//! E_j = F_j + M·E_{j−1}, hence E_j = Σ_{i=1}^{j} M^{j−i} F_i. Induction on j: if ‖M^s‖ ≤ κ for
//! all s < j (true for j = 1: ‖I‖ = 1 ≤ κ), then ‖E_j‖ ≤ κ Σ_i δ_i = κD_j = ε_j and
//! ‖M^j‖ ≤ ‖P_j‖ + ε_j ≤ κ. Every entry is bounded by the ∞-norm. ∎
//!
//! **Lemma (Neumann witness).** Let T ≥ 0, v ≥ 0 and y ≥ 0 with T(v + y) ≤ y. Then for every
//! T' with 0 ≤ T' ≤ T, Σ_{a≥1} T'^a v converges and is ≤ y. *Proof.* S_N = Σ_{a=1}^{N} T'^a v
//! satisfies S₁ = T'v ≤ T(v + y) ≤ y and S_{N+1} = T'(v + S_N) ≤ T(v + y) ≤ y; a monotone
//! bounded sequence converges. ∎ [`check_neumann_witness`] checks the hypothesis.
//!
//! Upward rounding of sums and products of non-negative floats is done by stepping the
//! round-to-nearest result one float up: for one IEEE 754 operation with exact value z and
//! rounded result c, z lies within half a gap of c, so z ≤ next_up(c) (also at overflow,
//! c = +∞, and at underflow, next_up(0) = 2⁻¹⁰⁷⁴ > z when c = 0).
//!
//! ## Reference
//! The defect-propagation bound is the standard a-posteriori argument for perturbed
//! recurrences (N. J. Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., SIAM
//! 2002, §18 on matrix powers); the Neumann bound is the comparison lemma for non-negative
//! matrices (A. Berman, R. J. Plemmons, *Nonnegative Matrices in the Mathematical Sciences*,
//! SIAM 1994, ch. 6).

use super::convert::point;
use super::matrix::IMat;
use inari::Interval;
use thiserror::Error;

/// An upper bound of the exact sum `a + b` (one rounding, stepped up).
#[inline(always)]
pub(crate) fn add_up(a: f64, b: f64) -> f64 {
    (a + b).next_up()
}

/// An upper bound of the exact product `a·b` (one rounding, stepped up).
#[inline(always)]
pub(crate) fn mul_up(a: f64, b: f64) -> f64 {
    (a * b).next_up()
}

/// Why a power sequence could not be continued, or a tail witness was refused.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum PowerError {
    /// The matrix is not square.
    #[error("matrix powers need a square matrix, got {rows}x{cols}")]
    NotSquare {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// κ must be a finite number ≥ 1.
    #[error("transient bound kappa must be finite and >= 1, got {0}")]
    BadKappa(f64),
    /// An entry or a bound became non-finite.
    #[error("non-finite entry or bound at lag {lag}")]
    NonFinite {
        /// The lag j reached.
        lag: usize,
    },
    /// The check ‖P_j‖∞ + κD_j ≤ κ of the mid-rad lemma failed (κ too small for this matrix,
    /// or the matrix is not power bounded).
    #[error("transient bound exceeded at lag {lag}: ||P|| + kappa*D = {bound} > kappa = {kappa}")]
    KappaExceeded {
        /// The lag j.
        lag: usize,
        /// The upper bound of ‖P_j‖∞ + κD_j.
        bound: f64,
        /// κ.
        kappa: f64,
    },
}

/// Enclosures `P_j ± ε_j` of M^j for every M in an interval matrix, j = 0, 1, 2, … (module
/// docs: the mid-rad lemma). Allocation-free after [`PowerSequence::new`].
#[derive(Clone, Debug)]
pub struct PowerSequence {
    n: usize,
    /// M̃ = mid [M] and R ≥ |[M] − M̃| (row-major).
    mid_m: Vec<f64>,
    rad_m: Vec<f64>,
    /// γ_n rounded up.
    gamma: f64,
    kappa: f64,
    lag: usize,
    /// P_j, row-major.
    p: Vec<f64>,
    next: Vec<f64>,
    /// D_j (upper bound).
    defect_sum: f64,
    /// ε_j = κ·D_j (upper bound).
    radius: f64,
}

impl PowerSequence {
    /// Starts at lag 0 (P₀ = I, ε₀ = 0) for the square interval matrix `m` with the transient
    /// bound `kappa` (a claim checked at every [`advance`](Self::advance)).
    pub fn new(m: &IMat, kappa: f64) -> Result<Self, PowerError> {
        if m.rows() != m.cols() {
            return Err(PowerError::NotSquare {
                rows: m.rows(),
                cols: m.cols(),
            });
        }
        if !(kappa.is_finite() && kappa >= 1.0) {
            return Err(PowerError::BadKappa(kappa));
        }
        if m.as_slice().iter().any(|x| !x.is_common_interval()) {
            return Err(PowerError::NonFinite { lag: 0 });
        }
        let n = m.rows();
        let mut p = vec![0.0; n * n];
        for i in 0..n {
            p[i * n + i] = 1.0;
        }
        let mid_m: Vec<f64> = m.as_slice().iter().map(|x| x.mid()).collect();
        let rad_m: Vec<f64> = m
            .as_slice()
            .iter()
            .zip(&mid_m)
            .map(|(x, c)| {
                let below = (point(*c) - point(x.inf())).sup();
                let above = (point(x.sup()) - point(*c)).sup();
                below.max(above)
            })
            .collect();
        // γ_n = nu/(1 − nu) with u = 2⁻⁵³, rounded up (n·u is exact; 1 − n·u is rounded down).
        let nu = n as f64 * f64::EPSILON / 2.0;
        let gamma = (nu / (1.0 - nu).next_down()).next_up();
        if !(gamma.is_finite() && gamma > 0.0 && gamma < 1.0) {
            return Err(PowerError::NonFinite { lag: 0 });
        }
        Ok(PowerSequence {
            n,
            mid_m,
            rad_m,
            gamma,
            kappa,
            lag: 0,
            next: p.clone(),
            p,
            defect_sum: 0.0,
            radius: 0.0,
        })
    }

    /// Dimension n.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The current lag j.
    pub fn lag(&self) -> usize {
        self.lag
    }

    /// κ.
    pub fn kappa(&self) -> f64 {
        self.kappa
    }

    /// P_j (row-major n×n).
    pub fn mid(&self) -> &[f64] {
        &self.p
    }

    /// ε_j: |M^j − P_j| ≤ ε_j entrywise for every M in the interval matrix.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Moves from lag j to j + 1 and checks the lemma's hypothesis ‖P_{j+1}‖∞ + κD_{j+1} ≤ κ.
    /// On an error the sequence must not be used further.
    pub fn advance(&mut self) -> Result<(), PowerError> {
        let n = self.n;
        let floor = n as f64 * f64::MIN_POSITIVE;
        let mut delta: f64 = 0.0;
        let mut norm: f64 = 0.0;
        // f64::max drops NaN, so finiteness is tracked explicitly.
        let mut finite = true;
        for i in 0..n {
            let mrow = &self.mid_m[i * n..(i + 1) * n];
            let rrow = &self.rad_m[i * n..(i + 1) * n];
            let (mut rad_row, mut abs_row) = (0.0, 0.0);
            for c in 0..n {
                let (mut acc, mut absacc, mut radacc) = (0.0, 0.0, 0.0);
                for l in 0..n {
                    let pl = self.p[l * n + c];
                    acc += mrow[l] * pl;
                    absacc = add_up(absacc, mul_up(mrow[l].abs(), pl.abs()));
                    radacc = add_up(radacc, mul_up(rrow[l], pl.abs()));
                }
                // The dot-product lemma: |M·P − P_next|_ic ≤ radacc + γ_n·absacc + n·2⁻¹⁰²².
                let err = add_up(add_up(radacc, mul_up(self.gamma, absacc)), floor);
                finite &= acc.is_finite() && err.is_finite();
                rad_row = add_up(rad_row, err);
                abs_row = add_up(abs_row, acc.abs());
                self.next[i * n + c] = acc;
            }
            delta = delta.max(rad_row);
            norm = norm.max(abs_row);
        }
        if !finite {
            return Err(PowerError::NonFinite { lag: self.lag + 1 });
        }
        std::mem::swap(&mut self.p, &mut self.next);
        self.lag += 1;
        self.defect_sum = add_up(self.defect_sum, delta);
        self.radius = mul_up(self.kappa, self.defect_sum);
        let bound = add_up(norm, self.radius);
        if !bound.is_finite() {
            return Err(PowerError::NonFinite { lag: self.lag });
        }
        if bound > self.kappa {
            return Err(PowerError::KappaExceeded {
                lag: self.lag,
                bound,
                kappa: self.kappa,
            });
        }
        Ok(())
    }

    /// Upper bounds of |M^j| entrywise (row-major n×n): |P_j| + ε_j rounded up.
    pub fn abs_upper_into(&self, out: &mut [f64]) {
        assert_eq!(
            out.len(),
            self.n * self.n,
            "PowerSequence::abs_upper_into: shape"
        );
        for (o, p) in out.iter_mut().zip(&self.p) {
            *o = add_up(p.abs(), self.radius);
        }
    }

    /// `out` ⊇ M^j·V for every M in the interval matrix and V ∈ `v` (n×q, `out` n×q):
    /// P_j·V in interval arithmetic plus ε_j·Σ_l mag(V_lc)·[−1, 1] in column c. No allocation.
    pub fn mul_into(&self, v: &IMat, out: &mut IMat) {
        let n = self.n;
        assert!(
            v.rows() == n && out.rows() == n && out.cols() == v.cols(),
            "PowerSequence::mul_into: shape"
        );
        for c in 0..v.cols() {
            let mut colmag = 0.0;
            for l in 0..n {
                colmag = add_up(colmag, v[(l, c)].mag());
            }
            let e = mul_up(self.radius, colmag);
            let spread = Interval::try_from((-e, e)).unwrap_or(Interval::ENTIRE);
            for i in 0..n {
                let mut acc = spread;
                for l in 0..n {
                    acc += point(self.p[i * n + l]) * v[(l, c)];
                }
                out[(i, c)] = acc;
            }
        }
    }

    /// `out_i ≥ (|M^j|·x)_i` for x ≥ 0 (entries of `x` must be ≥ 0): (|P_j| + ε_j)·x rounded up.
    pub fn abs_mul_upper(&self, x: &[f64], out: &mut [f64]) {
        let n = self.n;
        assert!(
            x.len() == n && out.len() == n,
            "PowerSequence::abs_mul_upper: shape"
        );
        for (i, o) in out.iter_mut().enumerate() {
            let mut acc = 0.0;
            for (l, xl) in x.iter().enumerate() {
                acc = add_up(
                    acc,
                    mul_up(add_up(self.p[i * n + l].abs(), self.radius), *xl),
                );
            }
            *o = acc;
        }
    }
}

/// A refused Neumann tail witness: the row where T(v + y) ≤ y (or y ≥ 0, or finiteness)
/// failed, with the two sides.
#[derive(Clone, Debug, PartialEq, Error)]
#[error("tail witness refused in row {row}: (T(v + y))_row <= {lhs} is not <= y_row = {rhs}")]
pub struct NeumannRefusal {
    /// The row.
    pub row: usize,
    /// Upper bound of (T(v + y))_row (NaN when an input was invalid).
    pub lhs: f64,
    /// y_row.
    pub rhs: f64,
}

/// Checks the hypothesis of the Neumann-witness lemma (module docs) with upward rounding:
/// T ≥ 0 (row-major n×n), v ≥ 0, y ≥ 0, all finite, and T(v + y) ≤ y. On success,
/// Σ_{a≥1} T'^a v ≤ y for every 0 ≤ T' ≤ T.
pub fn check_neumann_witness(t: &[f64], v: &[f64], y: &[f64]) -> Result<(), NeumannRefusal> {
    let n = v.len();
    assert!(
        t.len() == n * n && y.len() == n,
        "check_neumann_witness: shape"
    );
    let valid = |x: &f64| x.is_finite() && *x >= 0.0;
    if let Some(row) = (0..n).find(|&i| !valid(&v[i]) || !valid(&y[i])) {
        return Err(NeumannRefusal {
            row,
            lhs: f64::NAN,
            rhs: y[row],
        });
    }
    if let Some(p) = t.iter().position(|x| !valid(x)) {
        return Err(NeumannRefusal {
            row: p / n.max(1),
            lhs: f64::NAN,
            rhs: y[p / n.max(1)],
        });
    }
    for i in 0..n {
        let mut lhs = 0.0;
        for l in 0..n {
            lhs = add_up(lhs, mul_up(t[i * n + l], add_up(v[l], y[l])));
        }
        if lhs.is_nan() || lhs > y[i] {
            return Err(NeumannRefusal {
                row: i,
                lhs,
                rhs: y[i],
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_like() -> IMat {
        // A stable non-normal 2×2 matrix with ρ(|M|) > 1 (the pattern of Φ − L_d C).
        IMat::from_f64_rows(&[vec![0.975, 0.001], vec![-0.15, 1.0]])
    }

    #[test]
    fn radius_stays_small_where_interval_powers_wrap() {
        let m = paper_like();
        let mut ps = PowerSequence::new(&m, 8.0).unwrap();
        let mut wrapped = m.clone();
        for _ in 1..3000 {
            ps.advance().unwrap();
            wrapped = wrapped.mul(&m);
        }
        assert!(ps.radius() < 1e-11, "{}", ps.radius());
        assert!(wrapped.max_width() > 1e3 * ps.radius());
    }

    #[test]
    fn kappa_too_small_is_refused() {
        let mut ps = PowerSequence::new(&paper_like(), 1.0).unwrap();
        let err = (0..200).find_map(|_| ps.advance().err());
        assert!(
            matches!(err, Some(PowerError::KappaExceeded { .. })),
            "{err:?}"
        );
    }

    #[test]
    fn neumann_witness() {
        let t = [0.25, 0.0, 0.5, 0.25];
        let v = [1.0, 1.0];
        // Σ T^a v = T(I − T)⁻¹ v = [1/3, 1/3 + 8/9]: y slightly above passes, below fails.
        assert!(check_neumann_witness(&t, &v, &[0.34, 1.23]).is_ok());
        let e = check_neumann_witness(&t, &v, &[0.3, 1.3]).unwrap_err();
        assert_eq!(e.row, 0);
        assert!(check_neumann_witness(&t, &[-1.0, 0.0], &[1.0, 1.0]).is_err());
    }
}

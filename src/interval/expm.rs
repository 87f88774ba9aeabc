//! Rigorous enclosures of the matrix exponential and of the sampled-data integrals
//! (docs/design.md §4):
//!
//! ```text
//! Φ  = e^{Eh},   Γ₀ = ∫₀ʰ e^{E(h−s)} ds,   Γ₁ = ∫₀ʰ e^{E(h−s)} s ds.
//! ```
//!
//! Two routes, both returning interval matrices that contain the exact values:
//!
//! * **diagonal E** (checked exactly): entrywise closed forms Φᵢᵢ = e^{xᵢ}, Γ₀ᵢᵢ = h·φ₁(xᵢ),
//!   Γ₁ᵢᵢ = h²·φ₂(xᵢ) with xᵢ = Eᵢᵢh and φₖ(x) = Σⱼ xʲ/(j+k)!; off-diagonals are exact zeros;
//! * **general E**: Van Loan's block identity
//!   `exp([[E, I, 0], [0, 0, I], [0, 0, 0]]·h) = [[Φ, Γ₀, Γ₁], [0, I, hI], [0, 0, I]]`, the
//!   exponential being enclosed by a Taylor polynomial with a rigorous remainder bound after
//!   scaling by 2⁻ˢ, then squared s times in interval arithmetic.
//!
//! ## Reference
//! C. F. Van Loan, "Computing integrals involving the matrix exponential", *IEEE Trans. Automatic
//! Control* 23(3), 1978, 395–404 (Theorem 1). The remainder bound is the tail of the exponential
//! series, taken column by column: with T ⊇ B^{K+1}/(K+1)! and ρ = ‖B‖∞/(K+2) < 1,
//! |(Σ_{k>K} Bᵏ/k!)_ij| ≤ max_l |T_lj| / (1 − ρ) (`proofs/expm.md`); N. J. Higham,
//! *Functions of Matrices*, SIAM 2008, §10.3 (Taylor series) and §10.3 (scaling and squaring).

use super::convert::{from_rational, point};
use super::matrix::IMat;
use crate::exact::RMat;
use inari::Interval;
use rug::Rational;
use thiserror::Error;

/// Why an enclosure could not be produced.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum ExpmError {
    /// The matrix is not square.
    #[error("matrix exponential needs a square matrix, got {rows}x{cols}")]
    NotSquare {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// The step must be > 0.
    #[error("sample period must be > 0, got {0}")]
    BadStep(String),
    /// Entries are unbounded or the norm is too large to scale.
    #[error("matrix norm bound {0} is not finite or too large for a rigorous enclosure")]
    NormTooLarge(f64),
}

/// Enclosures of Φ, Γ₀, Γ₁ for one sample period.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledDataMatrices {
    /// Φ = e^{Eh}.
    pub phi: IMat,
    /// Γ₀ = ∫₀ʰ e^{E(h−s)} ds.
    pub gamma0: IMat,
    /// Γ₁ = ∫₀ʰ e^{E(h−s)} s ds.
    pub gamma1: IMat,
    /// Which route produced them.
    pub method: ExpmMethod,
}

/// How [`SampledDataMatrices`] were obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExpmMethod {
    /// Entrywise closed forms (E exactly diagonal).
    DiagonalClosedForm,
    /// Van Loan block exponential by Taylor enclosure with scaling and squaring.
    TaylorVanLoan,
}

/// Absolute size of the Taylor remainder we aim for (well below one ulp of O(1) entries).
const TAYLOR_TOL: f64 = 1e-21;
/// Relative size of the matrix-exponential remainder we aim for, per column (2⁻⁶⁰).
const TAYLOR_REL: f64 = 8.673_617_379_884_035e-19;
/// Most Taylor terms tried before giving up on the tolerance (the bound stays rigorous).
const TAYLOR_MAX_TERMS: usize = 60;

/// Encloses e^{A} for every A in the interval matrix `a`.
///
/// The returned matrix contains the exact exponential of each member of `a`. Method: scale by
/// 2⁻ˢ so that ‖B‖∞ ≤ 1/2, enclose e^B by its Taylor polynomial plus a column-wise remainder
/// bound (entries that no walk in the graph of `a` reaches get no remainder, so exact zeros stay
/// exact), then square s times (`proofs/expm.md`). Errors if `a` is not square or its norm
/// bound is not finite (or exceeds 2⁵⁹).
pub fn expm_enclosure(a: &IMat) -> Result<IMat, ExpmError> {
    if a.rows() != a.cols() {
        return Err(ExpmError::NotSquare {
            rows: a.rows(),
            cols: a.cols(),
        });
    }
    let n = a.rows();
    let norm = a.norm_inf_upper();
    if !norm.is_finite() {
        return Err(ExpmError::NormTooLarge(norm));
    }
    // Scale so that ‖B‖ ≤ 1/2: B = A·2⁻ˢ (multiplication by a power of two).
    let mut s: i32 = 0;
    while norm * 2f64.powi(-s) > 0.5 {
        s += 1;
        if s > 60 {
            return Err(ExpmError::NormTooLarge(norm));
        }
    }
    let b = a.scale(point(2f64.powi(-s)));
    let nb = b.norm_inf_upper();
    // Taylor polynomial Σ_{k≤K} Bᵏ/k!, powers accumulated as Tₖ = Tₖ₋₁·B/k, each Tₖ an
    // enclosure of Bᵏ/k! for every B ∈ [B] (inclusion property of `mul` and `scale`).
    //
    // Remainder, column by column (`proofs/expm.md`): Σ_{k>K} Bᵏ/k! = W·B^{K+1}/(K+1)! with
    // W = Σ_{i≥0} Bⁱ (K+1)!/(K+1+i)!, ‖W‖∞ ≤ 1/(1 − ρ), ρ = ‖B‖∞/(K+2) < 1, hence
    // |R_ij| ≤ max_l |(B^{K+1}/(K+1)!)_lj| / (1 − ρ) ≤ max_l mag(T_{K+1})_lj / (1 − ρ).
    // A column whose entries are O(hᵐ) (the Γ₁ block is O(h²)) gets a remainder of that
    // order, so small steps keep their relative accuracy.
    let mut terms = vec![identity(n)];
    let mut partial = identity(n);
    let mut k = 0usize;
    let (remainder, bounding): (Vec<f64>, IMat) = loop {
        k += 1;
        let next = terms[k - 1].mul(&b).scale(point(1.0) / point(k as f64));
        // Candidate: keep T₀ … T_{k−1} (K = k − 1), bound the rest with T_k.
        let r = column_tail_bounds(&next, nb, k - 1);
        let converged = r
            .iter()
            .enumerate()
            .all(|(j, rj)| *rj <= column_tolerance(&partial, j));
        if converged || k > TAYLOR_MAX_TERMS {
            break (r, next);
        }
        partial = partial.add(&next);
        terms.push(next);
    };
    // Sum from the smallest term up: each outward-rounded addition then costs about one ulp of
    // the partial sum so far, so an entry that is O(hᵐ) is not widened by roundings at the
    // scale of the identity. The order changes the width only, not soundness.
    let mut sum = IMat::zeros(n, n);
    for t in terms.iter().rev() {
        sum = sum.add(t);
    }
    // Only entries the remainder can reach get it: R_ij = Σ_l W_il T_lj, and W_il = 0 unless
    // l is reachable from i in the graph of [B] (W is a power series in B), so R_ij = 0 when
    // no such l has T_lj ≠ 0. This keeps exact zero blocks exact (the lower block rows of
    // Van Loan's matrix), which in turn keeps the squarings from adding roundings to them.
    let last = &bounding;
    let reach = reflexive_reach(&b);
    for i in 0..n {
        for (j, rj) in remainder.iter().enumerate() {
            let hit = (0..n).any(|l| reach[i * n + l] && !is_point_zero(last[(l, j)]));
            if hit {
                let rad = Interval::try_from((-rj, *rj)).unwrap_or(Interval::ENTIRE);
                sum[(i, j)] += rad;
            }
        }
    }
    let mut x = sum;
    for _ in 0..s {
        x = x.mul(&x);
    }
    Ok(x)
}

/// `true` for the exact point zero (either sign).
fn is_point_zero(x: Interval) -> bool {
    x.inf() == 0.0 && x.sup() == 0.0
}

/// Reflexive-transitive closure of the graph of the entries of `b` that are not the point
/// zero (row-major n×n booleans): `reach[i·n + l]` iff a walk of length ≥ 0 goes from i to l.
fn reflexive_reach(b: &IMat) -> Vec<bool> {
    let n = b.rows();
    let mut r: Vec<bool> = (0..n * n)
        .map(|p| p / n == p % n || !is_point_zero(b.as_slice()[p]))
        .collect();
    for m in 0..n {
        for i in 0..n {
            if r[i * n + m] {
                for l in 0..n {
                    if r[m * n + l] {
                        r[i * n + l] = true;
                    }
                }
            }
        }
    }
    r
}

/// Per-column bounds r_j ≥ |(Σ_{k>K} Bᵏ/k!)_ij| for all i, given `next` ⊇ B^{K+1}/(K+1)! and
/// ‖B‖∞ ≤ `nb` (rounded up; +∞ when ρ = nb/(K+2) ≥ 1).
fn column_tail_bounds(next: &IMat, nb: f64, big_k: usize) -> Vec<f64> {
    let rho = point(nb) / point((big_k + 2) as f64);
    let n = next.cols();
    if rho.sup().is_nan() || rho.sup() >= 1.0 {
        return vec![f64::INFINITY; n];
    }
    let denom = point(1.0) - rho;
    (0..n)
        .map(|j| {
            let cmax = (0..next.rows())
                .map(|l| next[(l, j)].mag())
                .fold(0.0, f64::max);
            // mag of an empty entry is NaN; f64::max would drop it, so refuse explicitly.
            if (0..next.rows()).any(|l| next[(l, j)].is_empty()) || !cmax.is_finite() {
                f64::INFINITY
            } else {
                (point(cmax) / denom).sup()
            }
        })
        .collect()
}

/// The remainder we aim for in column `j` (a stopping rule only, not part of the proof):
/// 2⁻⁶⁰ times the smallest non-zero magnitude (mig) in that column of the partial sum, or
/// [`TAYLOR_TOL`] if the column has none.
fn column_tolerance(partial: &IMat, j: usize) -> f64 {
    let m = (0..partial.rows())
        .map(|l| partial[(l, j)].mig())
        .filter(|v| *v > 0.0)
        .fold(f64::INFINITY, f64::min);
    if m.is_finite() {
        m * TAYLOR_REL
    } else {
        TAYLOR_TOL
    }
}

fn identity(n: usize) -> IMat {
    let mut m = IMat::zeros(n, n);
    for i in 0..n {
        m[(i, i)] = point(1.0);
    }
    m
}

/// Encloses Φ, Γ₀, Γ₁ for the exact matrix `e` and the exact period `h > 0`.
///
/// Each returned interval matrix contains the exact value of the corresponding matrix function.
pub fn sampled_data_matrices(e: &RMat, h: &Rational) -> Result<SampledDataMatrices, ExpmError> {
    if !e.is_square() {
        return Err(ExpmError::NotSquare {
            rows: e.rows(),
            cols: e.cols(),
        });
    }
    if *h <= 0 {
        return Err(ExpmError::BadStep(h.to_string()));
    }
    let n = e.rows();
    let diagonal = (0..n).all(|i| (0..n).all(|j| i == j || e[(i, j)] == 0));
    if diagonal {
        let hi = from_rational(h);
        // h² converted once from the exact square: 1 ulp instead of the ≈ 2 ulps of hi·hi.
        let h2 = from_rational(&Rational::from(h.square_ref()));
        let mut phi = IMat::zeros(n, n);
        let mut gamma0 = IMat::zeros(n, n);
        let mut gamma1 = IMat::zeros(n, n);
        for i in 0..n {
            let x = Rational::from(&e[(i, i)] * h);
            let xi = from_rational(&x);
            phi[(i, i)] = xi.exp();
            gamma0[(i, i)] = hi * phi_k(xi, 1);
            gamma1[(i, i)] = h2 * phi_k(xi, 2);
        }
        return Ok(SampledDataMatrices {
            phi,
            gamma0,
            gamma1,
            method: ExpmMethod::DiagonalClosedForm,
        });
    }
    // Van Loan block M·h with M = [[E, I, 0], [0, 0, I], [0, 0, 0]].
    let mut m = RMat::zeros(3 * n, 3 * n);
    for i in 0..n {
        for j in 0..n {
            m[(i, j)] = Rational::from(&e[(i, j)] * h);
        }
        m[(i, n + i)] = h.clone();
        m[(n + i, 2 * n + i)] = h.clone();
    }
    let big = expm_enclosure(&IMat::from_exact(&m))?;
    let block = |c0: usize| {
        let mut out = IMat::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                out[(i, j)] = big[(i, c0 + j)];
            }
        }
        out
    };
    Ok(SampledDataMatrices {
        phi: block(0),
        gamma0: block(n),
        gamma1: block(2 * n),
        method: ExpmMethod::TaylorVanLoan,
    })
}

/// Encloses φₖ(x) = Σ_{j≥0} xʲ/(j+k)! (k ≥ 1) for every x in `x`.
///
/// φₖ(x) = ∫₀¹ e^{xt} (1−t)^{k−1}/(k−1)! dt is increasing in x, so the hull of the enclosures
/// at the two endpoints encloses the range. At an endpoint c ∈ [−1, 2] the series is summed
/// to a remainder below 1e−21 with the geometric tail bound; otherwise the closed forms
/// φ₁ = (eᶜ − 1)/c and φ₂ = (eᶜ − 1 − c)/c² are evaluated in interval arithmetic.
///
/// # Panics
/// If `k` is not 1 or 2 (the only orders the sampled-data observer needs).
pub fn phi_k(x: Interval, k: u32) -> Interval {
    assert!(k == 1 || k == 2, "phi_k: only k = 1, 2 are provided");
    if x.is_empty() {
        return x;
    }
    let at = |c: f64| -> Interval {
        if !c.is_finite() {
            return Interval::ENTIRE;
        }
        let ci = point(c);
        // The series has no cancellation for c ≥ 0 and little for c ≥ −1; the closed forms
        // have little for c < −1 (and for large c, where eᶜ dominates).
        if (-1.0..=2.0).contains(&c) {
            phi_series(ci, k)
        } else if k == 1 {
            (ci.exp() - point(1.0)) / ci
        } else {
            (ci.exp() - point(1.0) - ci) / ci.sqr()
        }
    };
    let lo = at(x.inf());
    let hi = at(x.sup());
    lo.convex_hull(hi)
}

fn phi_series(c: Interval, k: u32) -> Interval {
    let mag = point(c.mag());
    // Number of terms J: the smallest with the tail bound below the tolerance.
    // tail(J) = Σ_{j>J} cʲ/(j+k)! ≤ |c|^{J+1}/(J+1+k)! · 1/(1 − |c|/(J+2+k)) when |c| < J+2+k.
    let mut t = point(1.0); // |c|^{j}/(j+k)! · k!  at j = 0
    let mut kfact = point(1.0);
    for i in 1..=k {
        kfact *= point(i as f64);
    }
    let mut terms: u32 = 0;
    let tail = loop {
        t = t * mag / point((terms + 1 + k) as f64);
        let rho = mag / point((terms + 2 + k) as f64);
        let bound = if rho.sup() < 1.0 {
            (t / kfact / (point(1.0) - rho)).sup()
        } else {
            f64::INFINITY
        };
        if bound <= TAYLOR_TOL || terms >= 80 {
            break bound;
        }
        terms += 1;
    };
    // Nested (Horner) evaluation: φₖ(c) = (1/k!)·(1 + c/(k+1)·(1 + c/(k+2)·(1 + …))); the
    // factors c/(k+j) have magnitude < 1, so rounding errors shrink as they propagate outward.
    let mut acc = point(1.0);
    for j in (1..=terms).rev() {
        acc = point(1.0) + acc * c / point((k + j) as f64);
    }
    let r = Interval::try_from((-tail, tail)).unwrap_or(Interval::ENTIRE);
    acc / kfact + r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interval::convert::contains_rational;

    #[test]
    fn paper_e_is_diagonal_closed_form() {
        let e = RMat::parse(&[&["-10", "0"], &["0", "-15"]]).unwrap();
        let h = Rational::from((1, 1000));
        let m = sampled_data_matrices(&e, &h).unwrap();
        assert_eq!(m.method, ExpmMethod::DiagonalClosedForm);
        assert!(m.phi[(0, 0)].contains((-0.01f64).exp()));
        assert_eq!(m.phi[(0, 1)], point(0.0));
        // Γ₀ = (1 − e^{−0.01})/10
        assert!((m.gamma0[(0, 0)].mid() - (1.0 - (-0.01f64).exp()) / 10.0).abs() < 1e-17);
        assert!(m.phi[(1, 1)].wid() <= 4.0 * f64::EPSILON);
        // Diagonal and Van Loan routes agree (their intersection is non-empty and tight).
        let e2 = RMat::parse(&[&["-10", "0"], &["1/1000000000000", "-15"]]).unwrap();
        let v = sampled_data_matrices(&e2, &h).unwrap();
        assert_eq!(v.method, ExpmMethod::TaylorVanLoan);
        for (a, b) in [
            (&m.phi, &v.phi),
            (&m.gamma0, &v.gamma0),
            (&m.gamma1, &v.gamma1),
        ] {
            let d = (a[(0, 0)].mid() - b[(0, 0)].mid()).abs();
            assert!(d < 1e-14, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn phi_series_matches_closed_form_near_the_switch() {
        for c in [
            0.49, 0.5, -0.5, -0.49, 0.51, -0.51, 1e-9, 0.0, -0.99, -1.01, 1.99, 2.01, 7.9, -30.0,
        ] {
            let s = phi_k(point(c), 2);
            // Reference: the closed form where it is well conditioned, the series head otherwise.
            let exact = if c.abs() < 1e-3 {
                0.5 + c / 6.0
            } else {
                (c.exp() - 1.0 - c) / (c * c)
            };
            assert!(
                (s.mid() - exact).abs() < 1e-12 * exact.abs().max(1.0),
                "{c}: {s:?} vs {exact}"
            );
            assert!(s.wid() <= 8.0 * f64::EPSILON * s.mag(), "{c}: {s:?}");
        }
        assert!(contains_rational(phi_k(point(0.0), 1), &Rational::from(1)));
    }

    fn ulp(x: f64) -> f64 {
        let a = x.abs();
        f64::from_bits(a.to_bits() + 1) - a
    }

    /// Regression: the Taylor remainder used to be an absolute 1e−21 added to every entry,
    /// which for h = 10⁻⁵ made Γ₁ ≈ h²/2 = 5e−11 tens of thousands of ulps wide.
    #[test]
    fn small_step_keeps_gamma1_relative_accuracy() {
        let e = RMat::parse(&[&["-10", "1"], &["2", "-15"]]).unwrap();
        for h in [
            Rational::from((1, 100_000)),
            Rational::from((1, 1000)),
            Rational::from((1, 20)),
        ] {
            let m = sampled_data_matrices(&e, &h).unwrap();
            assert_eq!(m.method, ExpmMethod::TaylorVanLoan);
            let g1 = m.gamma1[(0, 0)];
            let h2 = h.to_f64() * h.to_f64() / 2.0;
            assert!((g1.mid() / h2 - 1.0).abs() < 0.5, "{g1:?}");
            assert!(
                g1.wid() <= 16.0 * ulp(g1.mag()),
                "h = {h}: {g1:?} is {} ulps",
                g1.wid() / ulp(g1.mag())
            );
            let g0 = m.gamma0[(1, 1)];
            assert!(g0.wid() <= 16.0 * ulp(g0.mag()), "h = {h}: {g0:?}");
        }
    }

    /// Regression: exact zero blocks of Van Loan's matrix stay exact, and so does e^0 = I.
    #[test]
    fn exact_zeros_stay_exact() {
        let z = expm_enclosure(&IMat::zeros(3, 3)).unwrap();
        assert_eq!(z, identity(3));
        // A nilpotent Jordan block: e^N = I + N + N²/2, upper triangular with exact zeros below.
        let n = IMat::from_f64_rows(&[
            vec![0.0, 4.0, 0.0],
            vec![0.0, 0.0, 4.0],
            vec![0.0, 0.0, 0.0],
        ]);
        let x = expm_enclosure(&n).unwrap();
        for (i, j) in [(1, 0), (2, 0), (2, 1)] {
            assert_eq!(
                (x[(i, j)].inf(), x[(i, j)].sup()),
                (0.0, 0.0),
                "({i}, {j}): {x:?}"
            );
        }
        assert!(x[(0, 2)].contains(8.0) && x[(0, 1)].contains(4.0) && x[(2, 2)].contains(1.0));
    }
}

//! Positive definiteness of a symmetric interval matrix by one floating-point Cholesky
//! factorization with an a-priori error bound (the interval path of docs/design.md §6).
//!
//! Let `[A]` be a symmetric interval matrix, `M` a symmetric binary64 matrix (its midpoint) and
//! `ρ ≥ ‖A − M‖₂` for every `A ∈ [A]`. Form `Ã = fl(M − cI)` (only the diagonal is rounded) and
//! run the floating Cholesky `R̂` of `Ã`. If it runs to completion (every pivot > 0), without
//! underflow or overflow, then `R̂ᵀR̂ = Ã + ΔA` with `|ΔA| ≤ γ_{m+1}|R̂ᵀ||R̂|` and therefore
//!
//! ```text
//! ‖ΔA‖₂ ≤ γ_{m+1}/(1 − γ_{m+1}) · Σᵢ ãᵢᵢ =: ε(Ã),    γ_k = k·u/(1 − k·u),  u = 2⁻⁵³,
//! λ_min(A) ≥ minᵢ(mᵢᵢ − ãᵢᵢ) − ε(Ã) − ρ      for every A ∈ [A].
//! ```
//!
//! Every term on the right is evaluated with outward rounding, so a positive result proves
//! `A ≻ 0` for all `A ∈ [A]`, with that rigorous lower bound on λ_min (`proofs/lmi.md` §4).
//!
//! ## Reference
//! S. M. Rump, "Verification of positive definiteness", *BIT Numerical Mathematics* 46 (2006),
//! 433–452 (the criterion "floating Cholesky of A − cI succeeds with c above an a-priori bound").
//! The backward error bound `|ΔA| ≤ γ_{n+1}|R̂ᵀ||R̂|` for a Cholesky factorization that runs to
//! completion is N. J. Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., SIAM
//! 2002, Theorem 10.3 (its proof uses only the recurrences, not definiteness). gtrack uses the
//! uniform constant γ_{m+1} (Rump refines it per column) and, instead of Rump's underflow term,
//! detects underflow in every product and quotient and then declines to certify.

use crate::interval::{point, IMat, Interval};
use nalgebra::DMatrix;

/// Result of a successful interval positive-definiteness proof.
#[derive(Clone, Debug, PartialEq)]
pub struct IntervalPd {
    /// Rigorous lower bound (> 0) on λ_min(A) for every A in the interval matrix.
    pub lambda_lower: f64,
    /// The shift c used for the Cholesky of M − cI.
    pub shift: f64,
    /// The a-priori bound ε(Ã) on the Cholesky backward error (rounded up).
    pub cholesky_error: f64,
    /// The bound ρ on ‖A − M‖₂ (rounded up).
    pub radius: f64,
}

/// `γ_{m+1}/(1 − γ_{m+1}) · Σ ãᵢᵢ`, rounded up: the bound on ‖ΔA‖₂ for a floating Cholesky of
/// the m × m matrix with diagonal `diag` that ran to completion (Higham Theorem 10.3 with
/// Cauchy–Schwarz, `proofs/lmi.md` §4).
pub fn cholesky_error_bound(diag: &[f64]) -> f64 {
    let m = diag.len() as f64;
    let u = point(2f64.powi(-53));
    let k = point(m + 1.0);
    let one = point(1.0);
    let gamma = k * u / (one - k * u);
    let factor = gamma / (one - gamma);
    let sum = diag
        .iter()
        .fold(point(0.0), |acc, &d| acc + point(d.max(0.0)));
    (factor * sum).sup()
}

/// A float result that left the standard rounding model `fl(x∘y) = (x∘y)(1+δ)`, |δ| ≤ u: a
/// non-finite value, or a product/quotient of nonzero operands that underflowed (|r| below the
/// smallest normal, including a flush to zero).
fn out_of_model(result: f64, a: f64, b: f64) -> bool {
    !result.is_finite() || (a != 0.0 && b != 0.0 && result.abs() < f64::MIN_POSITIVE)
}

/// Floating Cholesky `Ã = R̂ᵀR̂` (Higham Algorithm 10.2, column by column). `true` when it runs
/// to completion with every pivot > 0 inside the rounding model.
fn cholesky_completes(a: &[f64], m: usize) -> bool {
    let mut r = vec![0.0f64; m * m];
    for j in 0..m {
        for i in 0..j {
            let mut s = a[i * m + j];
            for k in 0..i {
                let prod = r[k * m + i] * r[k * m + j];
                if out_of_model(prod, r[k * m + i], r[k * m + j]) {
                    return false;
                }
                s -= prod;
            }
            let q = s / r[i * m + i];
            if out_of_model(q, s, r[i * m + i]) {
                return false;
            }
            r[i * m + j] = q;
        }
        let mut s = a[j * m + j];
        for k in 0..j {
            let prod = r[k * m + j] * r[k * m + j];
            if out_of_model(prod, r[k * m + j], r[k * m + j]) {
                return false;
            }
            s -= prod;
        }
        if s.is_nan() || s <= 0.0 || !s.is_finite() {
            return false;
        }
        r[j * m + j] = s.sqrt();
    }
    true
}

/// Proves that every matrix in the symmetric interval matrix `a` is positive definite, with a
/// rigorous lower bound on λ_min, or says why not (the check is sufficient only: `Err` never
/// means "not positive definite").
///
/// The midpoint M and the shift c are chosen by untrusted floating point (c from a floating
/// eigenvalue estimate); soundness rests only on the inequality in the module docs.
pub fn rump_positive_definite(a: &IMat) -> Result<IntervalPd, String> {
    let m = a.rows();
    if a.cols() != m {
        return Err(format!("matrix is {}x{}, not square", a.rows(), a.cols()));
    }
    if m == 0 {
        return Err("empty matrix".into());
    }
    // Symmetric midpoint and radius bound. Entries (i, j) and (j, i) enclose the same exact
    // value of a symmetric matrix, so their intersection does too.
    let mut mid = vec![0.0f64; m * m];
    let mut row_sums = vec![point(0.0); m];
    for i in 0..m {
        for j in i..m {
            let x = a[(i, j)].intersection(a[(j, i)]);
            if x.is_empty() || !x.is_common_interval() {
                return Err(format!("entry ({i}, {j}) is empty or unbounded: {x:?}"));
            }
            let c = x.mid();
            let r = point((x - point(c)).mag());
            mid[i * m + j] = c;
            mid[j * m + i] = c;
            row_sums[i] += r;
            if i != j {
                row_sums[j] += r;
            }
        }
    }
    // ‖A − M‖₂ ≤ ρ(Rad) ≤ ‖Rad‖_∞ for the symmetric nonnegative radius matrix Rad.
    let radius = row_sums.iter().map(|s| s.sup()).fold(0.0, f64::max);
    // Untrusted estimate of λ_min(M) to pick the shift.
    let lambda_est = DMatrix::from_row_slice(m, m, &mid)
        .symmetric_eigenvalues()
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min);
    let diag: Vec<f64> = (0..m).map(|i| mid[i * m + i]).collect();
    let floor = 2.0 * (cholesky_error_bound(&diag) + radius);
    let mut shifts = Vec::new();
    if lambda_est.is_finite() && lambda_est > floor {
        shifts.extend([0.99 * lambda_est, 0.9 * lambda_est, 0.5 * lambda_est]);
    }
    shifts.push(floor);
    let mut last = String::from("no shift tried");
    for c in shifts {
        let mut at = mid.clone();
        for i in 0..m {
            at[i * m + i] = mid[i * m + i] - c;
        }
        if !cholesky_completes(&at, m) {
            last = format!("floating Cholesky of M - cI failed for c = {c:e}");
            continue;
        }
        let at_diag: Vec<f64> = (0..m).map(|i| at[i * m + i]).collect();
        let eps = cholesky_error_bound(&at_diag);
        // min_i (m_ii − ã_ii), rounded down (exact difference of two floats, enclosed).
        let shift_lower = (0..m)
            .map(|i| (point(mid[i * m + i]) - point(at[i * m + i])).inf())
            .fold(f64::INFINITY, f64::min);
        let lower: Interval = point(shift_lower) - point(eps) - point(radius);
        let lambda_lower = lower.inf();
        if lambda_lower > 0.0 {
            return Ok(IntervalPd {
                lambda_lower,
                shift: c,
                cholesky_error: eps,
                radius,
            });
        }
        last = format!(
            "bound not positive for c = {c:e}: shift {shift_lower:e} - error {eps:e} - radius {radius:e}"
        );
    }
    Err(last)
}

//! The sampled-data ultimate width of the Metzler envelope (`proofs/observer.md`): the width
//! recursion W_{k+1} ≤ M W_k + d in interval arithmetic, and its invariant Ŵ_Z.
//!
//! Split in three so that a checker can use the trusted parts alone: [`width_recursion`]
//! (interval enclosures of M and d from the exact inputs, trusted), [`WidthRecursion::check`]
//! (the interval check M Ŵ + d ≤ Ŵ, M Ŵ < Ŵ and the σ widths sup(|R|Ŵ), trusted) and
//! [`WidthRecursion::propose`] (a float fixed-point iteration that proposes Ŵ, untrusted).

use super::super::spec::{ObserverSpec, RBox};
use super::super::transform::Transform;
use crate::exact::Rational;
use crate::interval::{from_rational, point, sampled_data_matrices, ExpmError, IMat, Interval};
use thiserror::Error;

/// Why the sampled-data width bound could not be established.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum SampledWidthError {
    /// The interval enclosures of Φ, Γ₀, Γ₁ failed.
    #[error(transparent)]
    Expm(#[from] ExpmError),
    /// h‖A‖∞ ≥ 1/2: the a-priori enclosure's Neumann bound does not apply.
    #[error("h·‖A‖∞ = {norm} ≥ 1/2: the sample period is too long for the a-priori enclosure")]
    StepTooLong {
        /// An upper bound of h‖A‖∞.
        norm: f64,
    },
    /// No Ŵ with M Ŵ + d ≤ Ŵ (and M Ŵ < Ŵ) was found.
    #[error("no invariant width bound found: M·Ŵ + d = {check:?} exceeds Ŵ = {candidate:?}")]
    NoInvariant {
        /// Upper bounds of M Ŵ + d.
        check: Vec<f64>,
        /// The candidate Ŵ.
        candidate: Vec<f64>,
    },
}

/// The certified sampled-data width: the invariant Ŵ_Z and the σ widths it bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledWidth {
    /// Ŵ_Z (binary64 values) with M Ŵ_Z + d ≤ Ŵ_Z and M Ŵ_Z < Ŵ_Z, checked in interval
    /// arithmetic.
    pub width_z: Vec<f64>,
    /// sup(|R| Ŵ_Z): upper bounds of the ultimate σ widths.
    pub width_sigma: Vec<f64>,
}

/// The width recursion W_{k+1} ≤ M W_k + d of the Metzler envelope's Z box (M ≥ 0), as
/// interval enclosures of the exact M and d, with |R| for the σ widths.
#[derive(Clone, Debug)]
pub struct WidthRecursion {
    m: IMat,
    d: Vec<Interval>,
    abs_r: IMat,
}

/// The width recursion of the sampled-data observer (`proofs/observer.md`).
///
/// With S the a-priori enclosure of σ over a step, w(S) ≤ (I − h|A|)⁻¹(|R|W + h·(r + |B|w_Δ))
/// and W_{k+1} ≤ Φ W_k + Γ₀ c + Γ₁ |GL| (|CA| w(S) + |CB| w_Δ) =: M W_k + d, with c =
/// `width_input` = |GB|w_Δ + |GL|w_η and r the magnitudes of the rate box. Every returned
/// interval contains the exact entry.
pub fn width_recursion(
    spec: &ObserverSpec,
    t: &Transform,
    cw: &[Rational],
    rate: &RBox,
) -> Result<WidthRecursion, SampledWidthError> {
    let m = sampled_data_matrices(&t.e, &spec.sample_period)?;
    let hi = from_rational(&spec.sample_period);
    let inv_bound = apriori_inverse_bound(&IMat::from_exact(&t.a.abs()), hi)?;
    let wd: Vec<Interval> = spec
        .disturbance
        .widths()
        .iter()
        .map(from_rational)
        .collect();
    let abs_r = IMat::from_exact(&t.r.abs());
    let abs_gl = IMat::from_exact(&t.gl.abs());
    let abs_ca = IMat::from_exact(&t.ca.abs());
    let abs_cb = IMat::from_exact(&t.cb.abs());
    let abs_b = IMat::from_exact(&t.b.abs());
    // S-width affine part: K_s·W + s0, with K_s = inv_bound·|R|, s0 = inv_bound·h(r + |B|w_Δ).
    let bwd = abs_b.mul_vec(&wd);
    let s_in: Vec<Interval> = rate_magnitudes(rate)
        .iter()
        .zip(&bwd)
        .map(|(x, y)| hi * (*x + *y))
        .collect();
    let k_s = inv_bound.mul(&abs_r);
    let s0 = inv_bound.mul_vec(&s_in);
    // M = Φ + Γ₁|GL||CA| K_s ; d = Γ₀c + Γ₁|GL|(|CA|s0 + |CB|w_Δ).
    let g1gl = m.gamma1.mul(&abs_gl);
    let mm = m.phi.add(&g1gl.mul(&abs_ca).mul(&k_s));
    let c_i: Vec<Interval> = cw.iter().map(from_rational).collect();
    let mut inner = abs_ca.mul_vec(&s0);
    let cbw = abs_cb.mul_vec(&wd);
    for (x, y) in inner.iter_mut().zip(&cbw) {
        *x += *y;
    }
    let d: Vec<Interval> = m
        .gamma0
        .mul_vec(&c_i)
        .iter()
        .zip(g1gl.mul_vec(&inner))
        .map(|(a, b)| *a + b)
        .collect();
    Ok(WidthRecursion { m: mm, d, abs_r })
}

impl WidthRecursion {
    /// Checks a claimed invariant Ŵ in interval arithmetic: sup(M Ŵ + d) ≤ Ŵ and
    /// sup(M Ŵ) < Ŵ componentwise. Then every width sequence of the recursion satisfies
    /// W_k ≤ M^k W_0 + Ŵ, and M^k → 0 (M ≥ 0 with M Ŵ < Ŵ, Ŵ > 0), so lim sup W_k ≤ Ŵ; the
    /// σ widths are then ≤ |R| W_k. Returns Ŵ and sup(|R| Ŵ).
    pub fn check(&self, w_hat: &[f64]) -> Result<SampledWidth, SampledWidthError> {
        let fail = || SampledWidthError::NoInvariant {
            check: Vec::new(),
            candidate: w_hat.to_vec(),
        };
        if w_hat.len() != self.d.len() || !w_hat.iter().all(|x| x.is_finite() && *x > 0.0) {
            return Err(fail());
        }
        let ci: Vec<Interval> = w_hat.iter().map(|&x| point(x)).collect();
        let m_ci = self.m.mul_vec(&ci);
        let check: Vec<f64> = m_ci
            .iter()
            .zip(&self.d)
            .map(|(a, b)| (*a + *b).sup())
            .collect();
        let strict = m_ci.iter().zip(w_hat).all(|(a, c)| a.sup() < *c);
        if !(check.iter().zip(w_hat).all(|(a, c)| a <= c) && strict) {
            return Err(SampledWidthError::NoInvariant {
                check,
                candidate: w_hat.to_vec(),
            });
        }
        Ok(SampledWidth {
            width_z: w_hat.to_vec(),
            width_sigma: self.abs_r.mul_vec(&ci).iter().map(|x| x.sup()).collect(),
        })
    }

    /// Proposes Ŵ (untrusted): the floating fixed point of W ← sup(M W + d) from 0, inflated
    /// by a relative 10⁻⁹; [`WidthRecursion::check`] decides.
    pub fn propose(&self) -> Vec<f64> {
        let mut w: Vec<f64> = vec![0.0; self.d.len()];
        for _ in 0..200_000 {
            let wi: Vec<Interval> = w.iter().map(|&x| point(x)).collect();
            let next: Vec<f64> = self
                .m
                .mul_vec(&wi)
                .iter()
                .zip(&self.d)
                .map(|(a, b)| (*a + *b).sup())
                .collect();
            let done = next
                .iter()
                .zip(&w)
                .all(|(a, b)| (a - b).abs() <= 1e-15 * a.abs().max(1e-300));
            w = next;
            if done {
                break;
            }
        }
        w.iter().map(|x| x * (1.0 + 1e-9) + 1e-300).collect()
    }
}

/// Certified bound of the sampled-data ultimate width: Ŵ_Z proposed, then checked.
pub(super) fn sampled_width(
    spec: &ObserverSpec,
    t: &Transform,
    cw: &[Rational],
    rate: &RBox,
) -> Result<SampledWidth, SampledWidthError> {
    let rec = width_recursion(spec, t, cw, rate)?;
    rec.check(&rec.propose())
}

/// An entrywise upper bound (as point intervals) of (I − h|A|)⁻¹, given |A| and h.
///
/// With q = ‖h|A|‖∞ < 1/2: Σ_{k≥1}(h|A|)^k ≤ h|A|·Σ_{j≥0}(h|A|)^j ≤ h|A|·(I + (h|A|)/(1 − q))
/// ≤ h|A|(I + 2h|A|), so (I − h|A|)⁻¹ ≤ I + h|A|(I + 2h|A|) entrywise.
fn apriori_inverse_bound(abs_a: &IMat, hi: Interval) -> Result<IMat, SampledWidthError> {
    let n = abs_a.rows();
    let ha = abs_a.scale(hi);
    let norm = ha.norm_inf_upper();
    if norm >= 0.5 {
        return Err(SampledWidthError::StepTooLong { norm });
    }
    let mut inv_bound = identity(n).add(&ha.mul(&identity(n).add(&ha.scale(point(2.0)))));
    for x in 0..n * n {
        let (i, j) = (x / n, x % n);
        inv_bound[(i, j)] = point(inv_bound[(i, j)].sup());
    }
    Ok(inv_bound)
}

/// max(|r̲ᵢ|, |r̄ᵢ|) of the rate box, as point intervals.
fn rate_magnitudes(rate: &RBox) -> Vec<Interval> {
    rate.upper
        .iter()
        .zip(&rate.lower)
        .map(|(u, l)| {
            let mag = if u.clone().abs() > l.clone().abs() {
                u.clone().abs()
            } else {
                l.clone().abs()
            };
            from_rational(&mag)
        })
        .collect()
}

fn identity(n: usize) -> IMat {
    let mut m = IMat::zeros(n, n);
    for i in 0..n {
        m[(i, i)] = point(1.0);
    }
    m
}

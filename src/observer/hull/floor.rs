//! The continuous-time floor as a **reference value** (binary64 quadrature, not certified):
//! for ė = (A − LC)e + BΔ − Lη with continuous measurement, the interval hull of the
//! reachable error set has the ultimate half-width
//!
//! ```text
//! h_i = ∫₀^∞ Σ_c |(e^{(A−LC)t} B)_{ic}| r_Δ,c dt + ∫₀^∞ Σ_c |(e^{(A−LC)t} L)_{ic}| r_η,c dt
//! ```
//!
//! (docs/design.md §9). It is what the brief's tables call "the floor"; the certified numbers of
//! this module are those of the *sampled-data* hull, which it approaches as h → 0.

use super::{HullError, HullSpec};
use crate::exact::Rational;
use crate::interval::{expm_enclosure, IMat};

/// The reference floor (full widths) with the quadrature that produced it.
#[derive(Clone, Debug, PartialEq)]
pub struct FloorReference {
    /// Ultimate widths 2·h_i per component (binary64 quadrature: a reference, not a bound).
    pub widths: Vec<f64>,
    /// Quadrature step (s).
    pub step: f64,
    /// Horizon reached (s): where ‖e^{(A−LC)t}‖∞ < 1e−10.
    pub horizon: f64,
}

/// Composite Simpson quadrature of the floor integrand with step h/4, e^{(A−LC)δ} taken as
/// the midpoint of its interval enclosure; stops when ‖e^{(A−LC)t}‖∞ < 1e−10 or after 2²⁴
/// steps. Radii are those of the spec's Δ and η boxes.
pub fn continuous_floor_reference(spec: &HullSpec) -> Result<FloorReference, HullError> {
    spec.validate()?;
    let (n, m, p) = (spec.n(), spec.m(), spec.p());
    let f = spec.a.sub(&spec.l.mul(&spec.c)?)?;
    let delta = Rational::from(&spec.h / 4u32);
    let psi = expm_enclosure(&IMat::from_exact(&f.scale(&delta)))?;
    let psi: Vec<f64> = psi.as_slice().iter().map(|x| x.mid()).collect();
    let b = spec.b.to_f64_rows();
    let l = spec.l.to_f64_rows();
    let half = |bx: &crate::observer::spec::RBox| -> Vec<f64> {
        bx.widths().iter().map(|w| w.to_f64() / 2.0).collect()
    };
    let (rd, re) = (half(&spec.disturbance), half(&spec.noise));
    let integrand = |x: &[f64], out: &mut [f64]| {
        for (i, o) in out.iter_mut().enumerate() {
            let row = &x[i * n..(i + 1) * n];
            let mut acc = 0.0;
            for c in 0..m {
                acc += (0..n).map(|k| row[k] * b[k][c]).sum::<f64>().abs() * rd[c];
            }
            for c in 0..p {
                acc += (0..n).map(|k| row[k] * l[k][c]).sum::<f64>().abs() * re[c];
            }
            *o = acc;
        }
    };
    let mut x = vec![0.0; n * n];
    for i in 0..n {
        x[i * n + i] = 1.0;
    }
    let mut next = x.clone();
    let mut phi = vec![0.0; n];
    let mut sum = vec![0.0; n];
    integrand(&x, &mut phi);
    sum.iter_mut().zip(&phi).for_each(|(s, v)| *s += v);
    let d = delta.to_f64();
    let mut steps = 0usize;
    loop {
        steps += 1;
        for i in 0..n {
            for c in 0..n {
                next[i * n + c] = (0..n).map(|k| x[i * n + k] * psi[k * n + c]).sum();
            }
        }
        std::mem::swap(&mut x, &mut next);
        integrand(&x, &mut phi);
        let norm = (0..n)
            .map(|i| x[i * n..(i + 1) * n].iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let last = steps % 2 == 0 && (norm < 1e-10 || steps >= 1 << 24);
        let w = if last {
            1.0
        } else if steps % 2 == 1 {
            4.0
        } else {
            2.0
        };
        sum.iter_mut().zip(&phi).for_each(|(s, v)| *s += w * v);
        if last {
            break;
        }
    }
    Ok(FloorReference {
        widths: sum.iter().map(|s| 2.0 * s * d / 3.0).collect(),
        step: d,
        horizon: steps as f64 * d,
    })
}

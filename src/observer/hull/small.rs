//! The hull step's own arithmetic (σ̂ update, residual check, period box) for the shape of the
//! robot's axes: n = 2 states, m = 1 Δ channel, p = 1 output, in fixed-size arrays.
//!
//! Every function here performs the operations of its general counterpart in
//! [`super::observer`] one for one, in the same order and with the same roundings (the compiled
//! products through [`FixedMat`], which takes the stored entries of the same [`SparseMat`]),
//! so every result is the same binary64 value and every error the same error; only the loop
//! bookkeeping of a runtime shape and the workspace vectors are gone.

use super::design::HullDesign;
use super::observer::{residual_within, HullStepError};
use crate::interval::{Ends, FixedMat, Interval, SparseMat};

/// The constants of one step for n = 2, m = 1, p = 1.
#[derive(Clone, Debug)]
pub(super) struct SmallKernel {
    /// Midpoints of Φ (row-major), Γ_B, L_d and C for the binary64 update.
    phi_f: [f64; 4],
    gamma_b_f: [f64; 2],
    l_d_f: [f64; 2],
    c_f: [f64; 2],
    /// η̃_c, the binary64 centre of the noise box.
    eta: f64,
    /// r_ρ per component.
    budget: [f64; 2],
    c: FixedMat<1, 2>,
    resid: FixedMat<2, 4>,
    period: FixedMat<2, 3>,
}

/// What one step computes before it is committed: σ̂_{k+1} and the box over the period.
pub(super) struct SmallStep {
    pub next: [f64; 2],
    pub period: [Interval; 2],
}

/// The first two entries of `x` (`None` if it is shorter).
fn pair(x: &[f64]) -> Option<[f64; 2]> {
    Some([*x.first()?, *x.get(1)?])
}

impl SmallKernel {
    /// The kernel of a design of shape (2, 1, 1) with its compiled residual, output and period
    /// matrices; `None` for any other shape.
    pub(super) fn new(
        design: &HullDesign,
        (resid, c, period): (&SparseMat, &SparseMat, &SparseMat),
    ) -> Option<Self> {
        let d = &design.disc;
        if (d.n, d.m, d.p) != (2, 1, 1) {
            return None;
        }
        let phi_f = d.phi_f.as_slice().try_into().ok()?;
        Some(SmallKernel {
            phi_f,
            gamma_b_f: pair(&d.gamma_b_f)?,
            l_d_f: pair(&d.l_d_f)?,
            c_f: pair(&d.c_f)?,
            eta: *design.noise.centre.first()?,
            budget: pair(&design.radii.residual)?,
            c: c.fixed()?,
            resid: resid.fixed()?,
            period: period.fixed()?,
        })
    }

    /// σ̂_{k+1} = Φ̃σ̂ + Γ̃_B(v + δc) + L̃_d(y − η̃_c − C̃σ̂) in plain binary64, the operations of
    /// `HullObserver::float_update` in its order.
    #[inline(always)]
    fn float_update(&self, s: [f64; 2], y: f64, v: f64, dc: f64) -> [f64; 2] {
        let cx: f64 = (0..2).map(|i| self.c_f[i] * s[i]).sum();
        let innov = y - self.eta - cx;
        std::array::from_fn(|i| {
            let mut acc = 0.0;
            acc += self.phi_f[2 * i] * s[0];
            acc += self.phi_f[2 * i + 1] * s[1];
            acc += self.gamma_b_f[i] * (v + dc);
            acc += self.l_d_f[i] * innov;
            acc
        })
    }

    /// Encloses the rounding residual of `next` and checks it against r_ρ (the operations and
    /// errors of `HullObserver::check_residual`).
    #[inline(always)]
    fn check_residual(
        &self,
        (s, y, v, dc): ([f64; 2], f64, f64, f64),
        next: [f64; 2],
    ) -> Result<(), HullStepError> {
        if !next.iter().all(|x| x.is_finite()) {
            return Err(HullStepError::NonFinite { what: "sigma_hat" });
        }
        let wx = [Ends::point(s[0]), Ends::point(s[1])];
        let wu = Ends::point(v) + Ends::point(dc);
        let [cx] = self.c.mul_vec(&wx);
        let wi = Ends::point(y) - Ends::point(self.eta) - cx;
        let rho = self.resid.mul_vec(&[wx[0], wx[1], wu, wi]);
        residual_within(&rho, &next, &self.budget)
    }

    /// The box over the period from S_k = σ̂_k ± H_k and v + [Δ] (the operations and errors of
    /// `HullObserver::period_box`).
    #[inline(always)]
    fn period_box(
        &self,
        (s, half): ([f64; 2], [f64; 2]),
        v: f64,
        delta: Interval,
    ) -> Result<[Interval; 2], HullStepError> {
        let w = [
            Ends::point(s[0])
                + Ends {
                    lo: -half[0],
                    hi: half[0],
                },
            Ends::point(s[1])
                + Ends {
                    lo: -half[1],
                    hi: half[1],
                },
            Ends::point(v) + Ends::of(delta),
        ];
        if !w.iter().all(|e| e.is_finite()) {
            return Err(HullStepError::NonFinite {
                what: "period box input",
            });
        }
        let out = self.period.mul_vec(&w);
        if !out.iter().all(|e| e.is_finite()) {
            return Err(HullStepError::NonFinite { what: "period box" });
        }
        Ok(out.map(|e| e.to_interval()))
    }

    /// The σ̂ update, its residual check and the period box of one step from σ̂_k = `s`,
    /// H_k = `half`, the measurement `y`, the input `v`, the Δ box `delta` and its centre `dc`;
    /// nothing is committed. The same values and errors as the general step (module docs).
    #[inline]
    pub(super) fn step(
        &self,
        (s, half): (&[f64], &[f64]),
        (y, v): (f64, f64),
        (delta, dc): (Interval, f64),
    ) -> Result<SmallStep, HullStepError> {
        let (s, half) = (
            pair(s).unwrap_or([f64::NAN; 2]),
            pair(half).unwrap_or([f64::NAN; 2]),
        );
        let next = self.float_update(s, y, v, dc);
        self.check_residual((s, y, v, dc), next)?;
        let period = self.period_box((s, half), v, delta)?;
        Ok(SmallStep { next, period })
    }
}

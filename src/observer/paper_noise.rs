//! Erratum E2 alone: the sampled-data observer of [`super::SampledObserver`] with only the noise
//! term replaced by the paper's (32)–(33) as printed, `+GLη̄` in the upper and `+GLη̲` in the
//! lower bound (DESIGN.md §3). Everything else — the exact discretization Φ, Γ₀, Γ₁, the
//! inter-sample velocity term, the initial box — is the certified pipeline's, so an escape of
//! this observer is attributable to E2 alone (the `paper-noise` mode).
//!
//! Plain `f64` arithmetic with the enclosures' midpoints and sign splits: nothing here is
//! certified, and the bounds may cross (as the paper's can). It exists to answer one question:
//! does the noise term by itself break containment?

use super::paper::PaperState;
use super::sampled::ObserverError;
use super::spec::RBox;
use super::IntervalObserver;
use crate::exact::RMat;
use crate::interval::{sampled_data_matrices, sign_split_f64, IMat, Interval};

/// A matrix with its positive and negative parts (M = M⁺ − M⁻), in f64.
#[derive(Clone, Debug)]
struct Split {
    pos: Vec<Vec<f64>>,
    neg: Vec<Vec<f64>>,
}

impl Split {
    fn of_rows(m: &[Vec<f64>]) -> Self {
        let (pos, neg) = sign_split_f64(m);
        Split { pos, neg }
    }

    fn of_imat(m: &IMat) -> Self {
        let rows: Vec<Vec<f64>> = (0..m.rows())
            .map(|i| m.row(i).iter().map(|x| x.mid()).collect())
            .collect();
        Self::of_rows(&rows)
    }

    /// (M⁺x̲ − M⁻x̄, M⁺x̄ − M⁻x̲) added into (lo, hi).
    fn apply_add(&self, x_lo: &[f64], x_hi: &[f64], lo: &mut [f64], hi: &mut [f64]) {
        for (i, (l, h)) in lo.iter_mut().zip(hi.iter_mut()).enumerate() {
            for j in 0..x_lo.len() {
                let (p, n) = (self.pos[i][j], self.neg[i][j]);
                *l += p * x_lo[j] - n * x_hi[j];
                *h += p * x_hi[j] - n * x_lo[j];
            }
        }
    }
}

/// The sampled-data observer with the paper's noise term (erratum E2 alone); see the module
/// docs. Not certified.
#[derive(Clone, Debug)]
pub struct PaperNoiseObserver {
    n: usize,
    h: f64,
    a: Split,
    b: Split,
    ca: Split,
    cb: Split,
    r: Split,
    g: Split,
    gl: Vec<Vec<f64>>,
    gl_split: Split,
    gb: Split,
    phi: Split,
    gamma0: Split,
    gamma1: Split,
    eta_lo: Vec<f64>,
    eta_hi: Vec<f64>,
    ws: [Vec<f64>; 12],
}

impl PaperNoiseObserver {
    /// Builds it from exact matrices (discretized by the certified enclosures, then rounded to
    /// their midpoints).
    pub fn new(
        a: &RMat,
        b: &RMat,
        c: &RMat,
        l: &RMat,
        g: &RMat,
        h: &crate::exact::Rational,
        noise: &RBox,
    ) -> Result<Self, ObserverError> {
        let dim = |e: crate::exact::ExactError| ObserverError::Dimension(e.to_string());
        let r = g.inverse().map_err(dim)?;
        let e = g
            .mul(&a.sub(&l.mul(c).map_err(dim)?).map_err(dim)?)
            .map_err(dim)?
            .mul(&r)
            .map_err(dim)?;
        let sd = sampled_data_matrices(&e, h).map_err(|e| ObserverError::Expm(e.to_string()))?;
        let gl = g.mul(l).map_err(dim)?.to_f64_rows();
        let n = a.rows();
        let rows = |m: &RMat| Split::of_rows(&m.to_f64_rows());
        Ok(PaperNoiseObserver {
            n,
            h: h.to_f64(),
            a: rows(a),
            b: rows(b),
            ca: rows(&c.mul(a).map_err(dim)?),
            cb: rows(&c.mul(b).map_err(dim)?),
            r: rows(&r),
            g: rows(g),
            gl_split: Split::of_rows(&gl),
            gl,
            gb: rows(&g.mul(b).map_err(dim)?),
            phi: Split::of_imat(&sd.phi),
            gamma0: Split::of_imat(&sd.gamma0),
            gamma1: Split::of_imat(&sd.gamma1),
            eta_lo: noise.lower.iter().map(|q| q.to_f64()).collect(),
            eta_hi: noise.upper.iter().map(|q| q.to_f64()).collect(),
            ws: std::array::from_fn(|_| vec![0.0; n]),
        })
    }
}

impl IntervalObserver for PaperNoiseObserver {
    type State = PaperState;

    /// Z(0) = G[σ(0)] by sign splits (as the certified observer, in f64).
    fn init(&self, sigma0: &RBox) -> PaperState {
        let lo0: Vec<f64> = sigma0.lower.iter().map(|q| q.to_f64()).collect();
        let hi0: Vec<f64> = sigma0.upper.iter().map(|q| q.to_f64()).collect();
        let (mut lo, mut hi) = (vec![0.0; self.n], vec![0.0; self.n]);
        self.g.apply_add(&lo0, &hi0, &mut lo, &mut hi);
        PaperState { lo, hi }
    }

    /// The certified step's formulas (a-priori enclosure, inter-sample velocity term, Φ, Γ₀,
    /// Γ₁) with the noise term of (32)–(33) as printed. No allocation.
    fn step(
        &mut self,
        st: &mut PaperState,
        y: &[f64],
        v: &[f64],
        delta: &[Interval],
    ) -> Result<(), ObserverError> {
        let n = self.n;
        let (m, p) = (v.len(), y.len());
        let [sk_lo, sk_hi, s_lo, s_hi, f_lo, f_hi, a_lo, a_hi, b_lo, b_hi, z_lo, z_hi] =
            &mut self.ws;
        // U = v + [Δ], [ẋ] below: on the stack (m, p ≤ 8).
        let mut ulo = [0.0f64; 8];
        let mut uhi = [0.0f64; 8];
        assert!(
            m <= 8 && p <= 8,
            "PaperNoiseObserver: at most 8 inputs and outputs"
        );
        for j in 0..m {
            ulo[j] = v[j] + delta[j].inf();
            uhi[j] = v[j] + delta[j].sup();
        }
        let (ulo, uhi) = (&ulo[..m], &uhi[..m]);
        // σ box and a few Picard sweeps S = S_k + [0, h](A S + B U) (not verified: this mode
        // certifies nothing).
        sk_lo
            .iter_mut()
            .chain(sk_hi.iter_mut())
            .for_each(|x| *x = 0.0);
        self.r.apply_add(&st.lo, &st.hi, sk_lo, sk_hi);
        s_lo.copy_from_slice(sk_lo);
        s_hi.copy_from_slice(sk_hi);
        for _ in 0..3 {
            f_lo.iter_mut()
                .chain(f_hi.iter_mut())
                .for_each(|x| *x = 0.0);
            self.a.apply_add(s_lo, s_hi, f_lo, f_hi);
            self.b.apply_add(ulo, uhi, f_lo, f_hi);
            for i in 0..n {
                s_lo[i] = sk_lo[i] + (self.h * f_lo[i]).min(0.0);
                s_hi[i] = sk_hi[i] + (self.h * f_hi[i]).max(0.0);
            }
        }
        // [ẋ] = CA S + CB U.
        let mut xd_lo = [0.0f64; 8];
        let mut xd_hi = [0.0f64; 8];
        self.ca
            .apply_add(s_lo, s_hi, &mut xd_lo[..p], &mut xd_hi[..p]);
        self.cb
            .apply_add(ulo, uhi, &mut xd_lo[..p], &mut xd_hi[..p]);
        // [a]: G L y + GB U, and the noise term AS PRINTED: + GLη̄ (upper), + GLη̲ (lower).
        for i in 0..n {
            let gly: f64 = (0..p).map(|j| self.gl[i][j] * y[j]).sum();
            let nhi: f64 = (0..p).map(|j| self.gl[i][j] * self.eta_hi[j]).sum();
            let nlo: f64 = (0..p).map(|j| self.gl[i][j] * self.eta_lo[j]).sum();
            a_lo[i] = gly + nlo;
            a_hi[i] = gly + nhi;
        }
        self.gb.apply_add(ulo, uhi, a_lo, a_hi);
        // [b] = GL [ẋ].
        b_lo.iter_mut()
            .chain(b_hi.iter_mut())
            .for_each(|x| *x = 0.0);
        self.gl_split
            .apply_add(&xd_lo[..p], &xd_hi[..p], b_lo, b_hi);
        // Z⁺ = Φ Z + Γ₀ a + Γ₁ b (sign splits).
        z_lo.iter_mut()
            .chain(z_hi.iter_mut())
            .for_each(|x| *x = 0.0);
        self.phi.apply_add(&st.lo, &st.hi, z_lo, z_hi);
        self.gamma0.apply_add(a_lo, a_hi, z_lo, z_hi);
        self.gamma1.apply_add(b_lo, b_hi, z_lo, z_hi);
        st.lo.copy_from_slice(z_lo);
        st.hi.copy_from_slice(z_hi);
        Ok(())
    }

    /// σ = [R⁺Z̲ − R⁻Z̄, R⁺Z̄ − R⁻Z̲] (E1).
    fn sigma_bounds(&self, st: &PaperState, lo: &mut [f64], hi: &mut [f64]) {
        lo.iter_mut().chain(hi.iter_mut()).for_each(|x| *x = 0.0);
        self.r.apply_add(&st.lo, &st.hi, lo, hi);
    }
}

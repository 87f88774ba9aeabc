//! The time-varying Δ channel: a verified exponential majorant of the lag gains and its O(1)
//! recursion (`proofs/error-hull.md` §6).
//!
//! With a new Δ box of radius r_{c,k} on every period, the Δ part of the half-width is the
//! convolution W^Δ_{k,i} = Σ_c Σ_{j<k} G_{j,ic} r_{c,k−1−j}. The design proposes decay
//! factors μ_l ∈ (0, 1) and coefficients α_{l,ic} of either sign and verifies, in interval
//! arithmetic, for every lag j < K:
//!
//! ```text
//! f_{j,ic} = Σ_l α_{l,ic} μ_l^j  ≥  G_{j,ic}.
//! ```
//!
//! The run time keeps, per channel c and basis term l, the *truncated* sum
//! s_{l,c,k} = Σ_{j<min(k,K)} μ_l^j r_{c,k−1−j}, updated exactly by
//! s_{l,c,k+1} = μ_l s_{l,c,k} + r_{c,k} − [k ≥ K] μ_l^K r_{c,k−K} (a ring buffer holds the last
//! K radii), in outward-rounded interval form. Then, since r ≥ 0,
//!
//! ```text
//! W^Δ_{k,i} ≤ Σ_c ( Σ_l α_{l,ic} s_{l,c,k}  +  y_{ic} · max_{q ≤ k−1−K} r_{c,q} ),
//! ```
//!
//! the second term bounding the lags j ≥ K by the certified tail y (Neumann witness of the
//! tables) times the largest radius that old. α may have either sign because only f ≥ G on
//! j < K is used, never f ≥ 0. Cost per step: O(L·m) for the states and O(n·L·m) for the
//! width; memory K·m for the ring buffer.

use super::tables::{up, up_mul};
use super::HullError;
use crate::interval::{point, Interval};

/// Settings of the majorant proposal (documented defaults).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MajorantSettings {
    /// Decay rates added to the eigenvalue moduli of M, spaced geometrically from the slowest
    /// rate to four times the fastest. Default 4.
    pub extra_rates: usize,
    /// Cutting-plane rounds of the LP proposal. Default 40.
    pub max_rounds: usize,
}

impl Default for MajorantSettings {
    fn default() -> Self {
        MajorantSettings {
            extra_rates: 4,
            max_rounds: 40,
        }
    }
}

impl MajorantSettings {
    /// Checks the ranges: 0 ≤ extra_rates ≤ 32, 1 ≤ max_rounds ≤ 1000.
    pub fn validate(&self) -> Result<(), HullError> {
        if self.extra_rates > 32 || self.max_rounds == 0 || self.max_rounds > 1000 {
            return Err(HullError::Settings(format!(
                "majorant: extra_rates = {}, max_rounds = {}",
                self.extra_rates, self.max_rounds
            )));
        }
        Ok(())
    }
}

/// A verified majorant (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Majorant {
    n: usize,
    m: usize,
    lags: usize,
    mu: Vec<f64>,
    /// ⊇ μ_l^K.
    mu_lags: Vec<Interval>,
    /// α_{l,ic} at (i·m + c)·L + l.
    alpha: Vec<f64>,
    /// y_{ic} (n×m).
    tail: Vec<f64>,
    /// Upper bound of Σ_{j<K} f_{j,ic} + y_{ic} (n×m): the steady state per unit radius.
    steady: Vec<f64>,
}

impl Majorant {
    /// The decay factors μ_l.
    pub fn mu(&self) -> &[f64] {
        &self.mu
    }

    /// The coefficients α_{l,ic} at index (i·m + c)·L + l.
    pub fn alpha(&self) -> &[f64] {
        &self.alpha
    }

    /// Number of basis terms L.
    pub fn terms(&self) -> usize {
        self.mu.len()
    }

    /// The steady state for a constant unit radius in channel c, component i: an upper bound
    /// of Σ_{j<K} f_{j,ic} + y_{ic} (n×m, row-major).
    pub fn steady_unit(&self) -> &[f64] {
        &self.steady
    }
}

/// Verifies f_{j,ic} ≥ G_{j,ic} for every j < K in interval arithmetic (μ_l^j by repeated
/// interval multiplication, which for a scalar has no wrapping effect) and records μ_l^K.
///
/// `gains` is the table of upper bounds G (K×n×m, index (j·n + i)·m + c), `tail` the checked
/// Δ tail witnesses (n×m). Errors name the first lag where the inequality is not proved.
pub(crate) fn verify_majorant(
    gains: &[f64],
    (n, m): (usize, usize),
    mu: &[f64],
    alpha: &[f64],
    tail: &[f64],
) -> Result<Majorant, HullError> {
    let nl = mu.len();
    let lags = gains.len() / (n * m).max(1);
    if alpha.len() != n * m * nl || tail.len() != n * m || gains.len() != lags * n * m {
        return Err(HullError::Majorant("shape of alpha, tail or gains".into()));
    }
    if mu.iter().any(|u| !(u.is_finite() && *u > 0.0 && *u < 1.0)) {
        return Err(HullError::Majorant(format!("mu outside (0, 1): {mu:?}")));
    }
    if alpha.iter().chain(tail).any(|a| !a.is_finite()) {
        return Err(HullError::Majorant("non-finite alpha or tail".into()));
    }
    let mut pw = vec![point(1.0); nl];
    let mut sums = vec![0.0; n * m];
    for j in 0..lags {
        for ic in 0..n * m {
            let a = &alpha[ic * nl..(ic + 1) * nl];
            let f = a
                .iter()
                .zip(&pw)
                .fold(point(0.0), |acc, (al, p)| acc + point(*al) * *p);
            let g = gains[j * n * m + ic];
            if !(f.inf() >= g) {
                return Err(HullError::Majorant(format!(
                    "lag {j}, component {}, channel {}: majorant >= {} is below the gain {g}",
                    ic / m,
                    ic % m,
                    f.inf()
                )));
            }
            sums[ic] = up(sums[ic], f.sup());
        }
        for (p, u) in pw.iter_mut().zip(mu) {
            *p *= point(*u);
        }
    }
    let steady = sums.iter().zip(tail).map(|(s, y)| up(*s, *y)).collect();
    Ok(Majorant {
        n,
        m,
        lags,
        mu: mu.to_vec(),
        mu_lags: pw,
        alpha: alpha.to_vec(),
        tail: tail.to_vec(),
        steady,
    })
}

/// The run-time state of the recursion (allocated once by [`Majorant::new_state`]).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct MajorantState {
    /// Lower and upper ends of s_{l,c} at c·L + l.
    s_lo: Vec<f64>,
    s_hi: Vec<f64>,
    /// The last K radii, slot (k mod K)·m + c.
    ring: Vec<f64>,
    steps: u64,
    /// max_{q ≤ k−1−K} r_{c,q} (m).
    old_max: Vec<f64>,
}

impl Majorant {
    /// The state at k = 0 (all sums zero).
    pub(crate) fn new_state(&self) -> MajorantState {
        let nl = self.mu.len();
        MajorantState {
            s_lo: vec![0.0; self.m * nl],
            s_hi: vec![0.0; self.m * nl],
            ring: vec![0.0; self.lags * self.m],
            steps: 0,
            old_max: vec![0.0; self.m],
        }
    }

    /// One period with Δ radii `r` (m entries, each finite and ≥ 0, checked by the caller).
    /// Keeps [s_lo, s_hi] ∋ s_{l,c,k+1} exactly (module docs) with every operation rounded
    /// outward; s ≥ 0 exactly, so the lower end is clamped at 0. No allocation.
    pub(crate) fn push(&self, st: &mut MajorantState, r: &[f64]) {
        let (m, nl) = (self.m, self.mu.len());
        let slot = (st.steps % self.lags as u64) as usize * m;
        let full = st.steps >= self.lags as u64;
        for c in 0..m {
            let old = if full { st.ring[slot + c] } else { 0.0 };
            st.old_max[c] = st.old_max[c].max(old);
            for l in 0..nl {
                let (u, q) = (self.mu[l], self.mu_lags[l]);
                let k = c * nl + l;
                let hi = up(up_mul(u, st.s_hi[k]), r[c]);
                let hi = (hi - (q.inf() * old).next_down()).next_up();
                let lo = ((u * st.s_lo[k]).next_down() + r[c]).next_down();
                let lo = (lo - up_mul(q.sup(), old)).next_down();
                st.s_hi[k] = hi;
                st.s_lo[k] = lo.max(0.0);
            }
            st.ring[slot + c] = r[c];
        }
        st.steps += 1;
    }

    /// `out_i` ← upper bound of `out_i` + W^Δ_{k,i} (module docs): Σ_c Σ_l α·s with the end of
    /// [s_lo, s_hi] that maximises each product, plus y·max of the old radii.
    pub(crate) fn add_radius(&self, st: &MajorantState, out: &mut [f64]) {
        let (n, m, nl) = (self.n, self.m, self.mu.len());
        for (i, o) in out.iter_mut().enumerate().take(n) {
            let mut acc = *o;
            for c in 0..m {
                let a = &self.alpha[(i * m + c) * nl..(i * m + c + 1) * nl];
                for (l, al) in a.iter().enumerate() {
                    let s = if *al >= 0.0 {
                        st.s_hi[c * nl + l]
                    } else {
                        st.s_lo[c * nl + l]
                    };
                    acc = up(acc, (al * s).next_up());
                }
                acc = up(acc, up_mul(self.tail[i * m + c], st.old_max[c]));
            }
            *o = acc;
        }
    }
}

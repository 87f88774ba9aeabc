//! ℓ₁ convolution bounds of a linear recursion x_{k+1} = A x_k + u_k, x_0 = 0
//! (`proofs/tube.md` §3): |x_k| ≤ Σ_c Σ_{m<k} G_{c,m} s_{c,k−1−m}, with the kernel
//! G_{c,m} ≥ |A^m g_c| (a channel of fixed direction g_c and scalar bound s_c) or
//! G_{c,m} ≥ |A^m|·g_c (a channel whose input lies in the box g_c·s_c), computed from interval
//! powers of the exact A for m < J, and a certified tail for m ≥ J:
//! Σ_{m≥J} |A^m v| ≤ |T|(I − Q)⁻¹|T⁻¹|·|A^J v| with Q = |T⁻¹AT| (ρ(Q) < 1 checked).
//!
//! The sums are evaluated in binary64 round-to-nearest over nonnegative terms and raised by
//! [`dot_upper`]'s rounding bound, so each result is an upper bound of the exact sum.

use super::linear::{comparison, enclose, imul, I2, Q2};
use crate::exact::Rational;
use crate::interval::{from_rational, point, Interval};

/// How a channel enters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Channel {
    /// u = g·s with |s| ≤ bound (g exact, fixed over the period).
    Direction,
    /// u in the box |u| ≤ g·bound (componentwise).
    Box,
}

/// The kernel of one channel: G_{c,m} per component for m < J, and the tail vector.
pub(crate) struct Kernel {
    g: [Vec<f64>; 2],
    tail: [f64; 2],
}

/// The kernels of one recursion (all channels) and the histories of the channels' bounds.
pub(crate) struct Convolution {
    kernels: Vec<Kernel>,
    history: Vec<Vec<f64>>,
    /// max_{j ≤ k−1−J} s_{c,j}, per channel (the tail's input), kept as the history grows.
    old_max: Vec<f64>,
    lags: usize,
}

/// Upper bound of Σ a_i b_i for nonnegative binary64 a_i, b_i computed in round-to-nearest:
/// with n terms, |fl(Σ) − Σ| ≤ γ_n Σ (γ_n = nu/(1 − nu), u = 2⁻⁵³; Higham, Accuracy and
/// Stability, §3.1) plus n·2⁻¹⁰⁷⁴ for products in the subnormal range, so
/// Σ ≤ (fl(Σ) + n·2⁻¹⁰⁷⁴)/(1 − γ_n); γ_n ≤ 2nu for n ≤ 2⁵⁰, and the final division and
/// addition are outward.
pub(crate) fn dot_upper(terms: usize, fl_sum: f64) -> f64 {
    let n = terms as f64;
    let gamma = point(2.0 * n) * point(f64::EPSILON / 2.0);
    let tiny = point(n) * point(f64::from_bits(1));
    ((point(fl_sum) + tiny) / (point(1.0) - gamma)).sup()
}

impl Convolution {
    /// Kernels of A (exact) for the channels (g_c exact, kind), J lags; T proposed from the
    /// continuous matrix `a_cont`. `None` when the tail cannot be certified (ρ(Q) ≥ 1).
    pub(crate) fn new(
        a: &Q2,
        a_cont: [[f64; 2]; 2],
        channels: &[([Rational; 2], Channel)],
        lags: usize,
    ) -> Option<Self> {
        let ai = enclose(a);
        let cmp = comparison(a, a_cont)?;
        let q = cmp.q;
        let det = (point(1.0) - point(q[0][0])) * (point(1.0) - point(q[1][1]))
            - point(q[0][1]) * point(q[1][0]);
        if !(det.inf() > 0.0 && q[0][0] < 1.0 && q[1][1] < 1.0) {
            return None;
        }
        // (I − Q)⁻¹ = [[1 − q22, q12], [q21, 1 − q11]]/det ≥ 0.
        let inv: I2 = [
            [(point(1.0) - point(q[1][1])) / det, point(q[0][1]) / det],
            [point(q[1][0]) / det, (point(1.0) - point(q[0][0])) / det],
        ];
        let tmag: I2 = cmp.t_mag.map(|r| r.map(point));
        let tinv_mag: I2 = cmp.t_inv.map(|r| r.map(|x| point(x.mag())));
        let sum_all = imul(&imul(&tmag, &inv), &tinv_mag);
        let gv: Vec<[Interval; 2]> = channels
            .iter()
            .map(|(g, _)| [from_rational(&g[0]), from_rational(&g[1])])
            .collect();
        let mut kernels: Vec<Kernel> = channels
            .iter()
            .map(|_| Kernel {
                g: [Vec::with_capacity(lags), Vec::with_capacity(lags)],
                tail: [0.0; 2],
            })
            .collect();
        let mut pow: I2 = [[point(1.0), point(0.0)], [point(0.0), point(1.0)]];
        for m in 0..=lags {
            for (c, (_, kind)) in channels.iter().enumerate() {
                let v = image(&pow, gv[c], *kind);
                if m < lags {
                    kernels[c].g[0].push(v[0]);
                    kernels[c].g[1].push(v[1]);
                } else {
                    kernels[c].tail = std::array::from_fn(|i| {
                        (sum_all[i][0] * point(v[0]) + sum_all[i][1] * point(v[1])).sup()
                    });
                }
            }
            pow = imul(&ai, &pow);
        }
        let n = channels.len();
        Some(Convolution {
            kernels,
            history: vec![Vec::new(); n],
            old_max: vec![0.0; n],
            lags,
        })
    }

    /// Appends the channels' bounds s_{c,k} of period k (in channel order).
    pub(crate) fn push(&mut self, s: &[f64]) {
        for (c, v) in s.iter().enumerate() {
            self.history[c].push(*v);
        }
        let k = self.history[0].len();
        if k > self.lags {
            let j = k - 1 - self.lags;
            for c in 0..self.history.len() {
                self.old_max[c] = self.old_max[c].max(self.history[c][j]);
            }
        }
    }

    /// Upper bounds of |x_k| for k = the number of periods pushed.
    pub(crate) fn bound(&self) -> [f64; 2] {
        let k = self.history[0].len();
        let len = k.min(self.lags);
        let mut out = [0.0f64; 2];
        for (c, ker) in self.kernels.iter().enumerate() {
            let h = &self.history[c];
            for i in 0..2 {
                let g = &ker.g[i][..len];
                let mut acc = 0.0f64;
                for (m, gm) in g.iter().enumerate() {
                    acc += gm * h[k - 1 - m];
                }
                let conv = dot_upper(len, acc);
                let tail = (point(ker.tail[i]) * point(self.old_max[c])).sup();
                out[i] = (point(out[i]) + point(conv) + point(tail)).sup();
            }
        }
        out
    }
}

/// Upper bounds of |A^m g| (direction) or |A^m|·|g| (box) from the interval power.
fn image(pow: &I2, g: [Interval; 2], kind: Channel) -> [f64; 2] {
    std::array::from_fn(|i| match kind {
        Channel::Direction => (pow[i][0] * g[0] + pow[i][1] * g[1]).mag(),
        Channel::Box => (point(pow[i][0].mag()) * point(g[0].mag())
            + point(pow[i][1].mag()) * point(g[1].mag()))
        .sup(),
    })
}

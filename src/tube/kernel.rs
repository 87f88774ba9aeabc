//! ℓ₁ convolution bounds of the tube's joint linear recursion per axis
//! (`proofs/tube.md` §3–§4): z_{k+1} = A z_k + Σ_c g_c s_{c,k}, z_0 = 0, z = (e, ε) ∈ ℝ⁴, each
//! channel of fixed direction g_c with |s_{c,k}| ≤ s̄_{c,k}. For an output row c_o,
//!
//! ```text
//! |c_o·z_k| ≤ Σ_c Σ_{m<k} G_{c,o,m} s̄_{c,k−1−m},   G_{c,o,m} ≥ |c_o·A^m g_c|,
//! ```
//!
//! with G from interval images A^m g_c of the exact A for m < J and a certified tail for
//! m ≥ J: the same images for J ≤ m < 2J, and with q ≥ ‖A^J‖_∞ < 1 (interval power),
//! m = iJ + r (i ≥ 2) and ‖y·A‖₁ ≤ ‖y‖₁‖A‖_∞ for a row y,
//! Σ_{m≥2J} |c_o·A^m g| ≤ ‖c_o·A^{2J}‖₁/(1 − q)·Σ_{r<J} ‖A^r g‖_∞; the tail is times the
//! largest s̄ older than J periods.
//!
//! The sums are evaluated in binary64 round-to-nearest over nonnegative terms and raised by
//! [`dot_upper`]'s rounding bound, so each result is an upper bound of the exact sum.

use crate::interval::{point, Interval};

/// The state dimension (e₁, e₂, ε₁, ε₂).
pub(crate) const N: usize = 4;
/// The number of output rows.
pub(crate) const OUTPUTS: usize = 5;

/// An interval 4-vector.
pub(crate) type V4 = [Interval; N];
/// An interval 4×4 matrix.
pub(crate) type I4 = [[Interval; N]; N];

/// How a channel's history enters the bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Channel {
    /// The full convolution Σ_m G_m s̄_{k−1−m}: for the channels whose bound varies and
    /// matters (the clamp's residual, the lumped Δ).
    Convolved,
    /// (Σ_m G_m + tail)·max_j s̄_j: exact for a constant bound, and an upper bound always; for
    /// the small channels (rounding, the reference's jerk, noise of constant bound).
    Crude,
}

/// The kernel of one channel: per output, G_{c,o,m} stored reversed (index J − 1 − m), the
/// sum Σ_{m<J} G_{c,o,m} (upper), and the tail factor.
struct Kernel {
    rev: [Vec<f64>; OUTPUTS],
    sum: [f64; OUTPUTS],
    tail: [f64; OUTPUTS],
    kind: Channel,
}

/// The kernels of one recursion (all channels) and the histories of the channels' bounds.
pub(crate) struct Convolution {
    kernels: Vec<Kernel>,
    history: Vec<Vec<f64>>,
    /// max_{j ≤ k−1−J} s̄_{c,j} (the tail's input), kept as the history grows.
    old_max: Vec<f64>,
    /// max_{j ≤ k−1} s̄_{c,j} (a crude channel's input).
    all_max: Vec<f64>,
    lags: usize,
}

/// Upper bound of Σ a_i b_i for nonnegative binary64 a_i, b_i computed in round-to-nearest
/// in any order of summation: with n terms, |fl(Σ) − Σ| ≤ γ_n Σ (γ_n = nu/(1 − nu),
/// u = 2⁻⁵³; Higham, Accuracy and Stability, §3.1, which holds for every summation tree of
/// depth ≤ n) plus n·2⁻¹⁰⁷⁴ for products in the subnormal range, so
/// Σ ≤ (fl(Σ) + n·2⁻¹⁰⁷⁴)/(1 − γ_n); γ_n ≤ 2nu for n ≤ 2⁵⁰, and the final division and
/// addition are outward.
pub(crate) fn dot_upper(terms: usize, fl_sum: f64) -> f64 {
    let n = terms as f64;
    let gamma = point(2.0 * n) * point(f64::EPSILON / 2.0);
    let tiny = point(n) * point(f64::from_bits(1));
    ((point(fl_sum) + tiny) / (point(1.0) - gamma)).sup()
}

/// Interval matrix product.
pub(crate) fn imul4(a: &I4, b: &I4) -> I4 {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| (0..N).fold(point(0.0), |s, l| s + a[i][l] * b[l][j]))
    })
}

/// Interval matrix–vector product A·v.
pub(crate) fn apply4(a: &I4, v: &V4) -> V4 {
    std::array::from_fn(|i| (0..N).fold(point(0.0), |s, l| s + a[i][l] * v[l]))
}

/// Interval row–matrix product y·A.
pub(crate) fn row_apply4(y: &V4, a: &I4) -> V4 {
    std::array::from_fn(|j| (0..N).fold(point(0.0), |s, l| s + y[l] * a[l][j]))
}

/// Interval dot product.
pub(crate) fn dot4(a: &V4, b: &V4) -> Interval {
    (0..N).fold(point(0.0), |s, l| s + a[l] * b[l])
}

/// An enclosure of A^J (binary powering of the interval enclosure: every product encloses
/// the exact one).
fn power(a: &I4, j: usize) -> I4 {
    let mut result: Option<I4> = None;
    let mut base = *a;
    let mut e = j;
    while e > 0 {
        if e & 1 == 1 {
            result = Some(match result {
                None => base,
                Some(r) => imul4(&r, &base),
            });
        }
        e >>= 1;
        if e > 0 {
            base = imul4(&base, &base);
        }
    }
    result.unwrap_or_else(|| {
        std::array::from_fn(|i| std::array::from_fn(|l| point(if i == l { 1.0 } else { 0.0 })))
    })
}

/// Upper bound of ‖v‖₁.
fn norm1(v: &V4) -> f64 {
    up_sum(v.iter().map(|x| x.mag()))
}

fn up_sum(values: impl Iterator<Item = f64>) -> f64 {
    values.fold(point(0.0), |s, x| s + point(x)).sup()
}

impl Convolution {
    /// Kernels of the enclosure `a` of the exact A for the channels (g_c enclosing the exact
    /// direction, kind) and the output rows, J = `lags`. `None` when the tail cannot be
    /// certified (the bound of ‖A^J‖_∞ is not below 1).
    pub(crate) fn new(
        a: &I4,
        channels: &[(V4, Channel)],
        outputs: &[V4; OUTPUTS],
        lags: usize,
    ) -> Option<Self> {
        let pow = power(a, lags);
        let q = pow
            .iter()
            .map(|row| up_sum(row.iter().map(|x| x.mag())))
            .fold(0.0, f64::max);
        let contracts = q < 1.0;
        if !contracts {
            return None;
        }
        let pow2 = imul4(&pow, &pow);
        let far: [f64; OUTPUTS] = std::array::from_fn(|o| {
            (point(norm1(&row_apply4(&outputs[o], &pow2))) / (point(1.0) - point(q))).sup()
        });
        let kernels = channels
            .iter()
            .map(|(g, kind)| {
                let mut fwd: [Vec<f64>; OUTPUTS] =
                    std::array::from_fn(|_| Vec::with_capacity(lags));
                let mut near = [point(0.0); OUTPUTS];
                let mut norms = point(0.0);
                let mut v = *g;
                for m in 0..2 * lags {
                    for o in 0..OUTPUTS {
                        let gm = dot4(&outputs[o], &v).mag();
                        if m < lags {
                            fwd[o].push(gm);
                        } else {
                            near[o] += point(gm);
                        }
                    }
                    if m < lags {
                        norms += point(v.iter().map(|x| x.mag()).fold(0.0, f64::max));
                    }
                    v = apply4(a, &v);
                }
                let sum = std::array::from_fn(|o| up_sum(fwd[o].iter().copied()));
                let tail = std::array::from_fn(|o| (near[o] + point(far[o]) * norms).sup());
                let rev = fwd.map(|mut f| {
                    f.reverse();
                    f
                });
                Kernel {
                    rev,
                    sum,
                    tail,
                    kind: *kind,
                }
            })
            .collect();
        let n = channels.len();
        Some(Convolution {
            kernels,
            history: vec![Vec::new(); n],
            old_max: vec![0.0; n],
            all_max: vec![0.0; n],
            lags,
        })
    }

    /// Appends the channels' bounds s̄_{c,k} of period k (in channel order).
    pub(crate) fn push(&mut self, s: &[f64]) {
        for (c, v) in s.iter().enumerate() {
            self.history[c].push(*v);
            self.all_max[c] = self.all_max[c].max(*v);
        }
        let k = self.history[0].len();
        if k > self.lags {
            let j = k - 1 - self.lags;
            for c in 0..self.history.len() {
                self.old_max[c] = self.old_max[c].max(self.history[c][j]);
            }
        }
    }

    /// Upper bounds of |c_o·z_k| for k = the number of periods pushed, per output.
    pub(crate) fn bound(&self) -> [f64; OUTPUTS] {
        let k = self.history[0].len();
        let len = k.min(self.lags);
        let mut out = [point(0.0); OUTPUTS];
        for (c, ker) in self.kernels.iter().enumerate() {
            let h = &self.history[c][k - len..k];
            for (o, acc) in out.iter_mut().enumerate() {
                let part = match ker.kind {
                    Channel::Convolved => {
                        let g = &ker.rev[o][self.lags - len..];
                        point(dot_upper(len, dot(g, h)))
                            + point(ker.tail[o]) * point(self.old_max[c])
                    }
                    Channel::Crude => {
                        (point(ker.sum[o]) + point(ker.tail[o])) * point(self.all_max[c])
                    }
                };
                *acc += point(part.sup());
            }
        }
        out.map(|x| x.sup())
    }
}

/// Σ a_i b_i in binary64 with four partial sums (a summation tree of depth ≤ n).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, ra) = a.split_at(a.len() - a.len() % 4);
    let (cb, rb) = b.split_at(ca.len());
    for (x, y) in ca.chunks_exact(4).zip(cb.chunks_exact(4)) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::super::linear::{enclose4, exact_loop, joint_matrix};
    use super::*;
    use crate::exact::Rational;

    /// The joint matrix of the shipped gains (h = 1 ms, K = (25, 10), l = (18, 80), λ₀ = ½),
    /// exactly and as binary64.
    fn joint() -> (I4, [[f64; N]; N], [f64; 2]) {
        let h = Rational::from((1, 1000u32));
        let ex = exact_loop(&h, [25.0, 10.0], [18.0, 80.0]).unwrap();
        let q = joint_matrix(&ex, [25.0, 10.0], 0.5).unwrap();
        let f = q.clone().map(|r| r.map(|x| x.to_f64()));
        (
            enclose4(&q),
            f,
            [ex.gamma[0].to_f64(), ex.gamma[1].to_f64()],
        )
    }

    /// For each output, the input that attains the convolution sum (s_{c,j} = ±s̄ with the sign
    /// of c_o·A^{k−1−j}g_c) drives the binary64 recursion to within rounding of the bound; the
    /// bound must cover it (soundness, also past the J lags where the tail takes over) and may
    /// not exceed it by more than the tail's share (tightness: a wrong kernel or tail fails).
    #[test]
    fn the_bound_covers_and_nearly_attains_the_worst_input() {
        let (a, af, gamma) = joint();
        let g = [
            [point(gamma[0]), point(gamma[1]), point(0.0), point(0.0)],
            [point(0.0), point(1.0), point(0.0), point(-1.0)],
        ];
        let gf = [[gamma[0], gamma[1], 0.0, 0.0], [0.0, 1.0, 0.0, -1.0]];
        let outputs: [V4; OUTPUTS] = std::array::from_fn(|o| {
            std::array::from_fn(|i| {
                point(if o < N {
                    (o == i) as u8 as f64
                } else {
                    [25.0, 10.0, 12.5, 5.0][i]
                })
            })
        });
        let channels = [(g[0], Channel::Convolved), (g[1], Channel::Crude)];
        let (lags, k, sbar) = (1500, 2000, [0.7, 1e-3]);
        let mut conv = Convolution::new(&a, &channels, &outputs, lags).unwrap();
        for _ in 0..k {
            conv.push(&sbar);
        }
        let bound = conv.bound();
        let matvec = |v: &[f64; N]| -> [f64; N] {
            std::array::from_fn(|i| (0..N).map(|l| af[i][l] * v[l]).sum())
        };
        for o in 0..OUTPUTS {
            let c: [f64; N] = std::array::from_fn(|i| outputs[o][i].sup());
            // c·A^m g_c for m < k, per channel.
            let mut resp = vec![[0.0f64; 2]; k];
            for (ch, gc) in gf.iter().enumerate() {
                let mut v = *gc;
                for r in resp.iter_mut() {
                    r[ch] = (0..N).map(|i| c[i] * v[i]).sum();
                    v = matvec(&v);
                }
            }
            let mut z = [0.0f64; N];
            for j in 0..k {
                let m = k - 1 - j;
                let z1 = matvec(&z);
                z = std::array::from_fn(|i| {
                    z1[i]
                        + (0..2)
                            .map(|ch| gf[ch][i] * sbar[ch] * resp[m][ch].signum())
                            .sum::<f64>()
                });
            }
            let attained: f64 = (0..N).map(|i| c[i] * z[i]).sum::<f64>().abs();
            assert!(
                bound[o] >= attained * (1.0 + 1e-9) && bound[o] <= attained * 1.02,
                "output {o}: bound {} against an attained {attained}",
                bound[o]
            );
        }
    }

    /// A tail that cannot be certified (J too short for ‖A^J‖ < 1) is refused.
    #[test]
    fn an_uncertified_tail_is_refused() {
        let (a, _, _) = joint();
        let g = [point(0.0), point(1.0), point(0.0), point(-1.0)];
        let outputs = [g; OUTPUTS];
        assert!(Convolution::new(&a, &[(g, Channel::Convolved)], &outputs, 10).is_none());
    }
}

//! The certified lag tables (trusted; `proofs/error-hull.md` §3–§5).
//!
//! For j = 0, …, K − 1 and the enclosure P_j ± ε_j of M^j ([`PowerSequence`]), the per-lag
//! gains of each input channel, as upper bounds (radius form: a box of radius r in a channel
//! contributes gain·r to the half-width):
//!
//! ```text
//! initial  |M^j| r₀
//! noise    Σ_c |M^j L_d|_{·c} r_η,c
//! residual |M^j| r_ρ
//! Δ        G_{j,ic} ≥ ∫₀ʰ |(M^j e^{A(h−s)} B)_{ic}| ds   (per unit radius, channel c)
//! ```
//!
//! with the Δ gain sign-aware: when the enclosure of (M^j e^{Aτ}B)_{ic} over τ ∈ [0, h]
//! excludes 0, the integrand keeps its sign and the integral is |(M^j Γ_B)_{ic}| (the h²/2 of
//! the double integrator, not h²); otherwise (|M^j| β)_{ic} with β ≥ ∫|e^{A(h−s)}B|.
//!
//! Lower ends: |(M^j Γ_B)_{ic}| ≤ ∫|(M^j e^{A(h−s)}B)_{ic}| (Jensen) and |M^j L_d| are attained
//! by admissible Δ and η, so their sums are a certified lower bound of the sampled-data hull.
//!
//! All sums are rounded up (upper bounds) or down (lower bounds) one operation at a time.

use super::discrete::Discrete;
use super::HullError;
use crate::interval::{check_neumann_witness, IMat, NeumannRefusal, PowerSequence};

/// Radii of the input boxes about the centres the observer uses.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Radii {
    /// r₀ (n): σ(0) box about σ̂₀.
    pub initial: Vec<f64>,
    /// r_η (p).
    pub noise: Vec<f64>,
    /// Design r_Δ (m).
    pub delta: Vec<f64>,
    /// r_ρ (n): the run-time residual budget.
    pub residual: Vec<f64>,
    /// The exact half-widths (η̄ − η̲)/2 and (Δ̄ − Δ̲)/2 rounded **down**, for the lower bound
    /// of the hull (its width depends on the box widths only, not on the centres).
    pub noise_lower: Vec<f64>,
    pub delta_lower: Vec<f64>,
}

/// The least binary64 above `x`: the same value as `x.next_up()` for every `x` that is not
/// NaN (NaN gives a NaN), without its branches (the hot loop of the majorant does about a
/// hundred of these per period).
///
/// Why it equals `next_up`: `z = x + 0.0` is `x` except that −0 becomes +0 (round to
/// nearest). For finite or −∞ `z`, the integer order of the sign-magnitude bit pattern `b`
/// (read as `i64`) gives the successor as `b + 1` when `b ≥ 0` (+0 ↦ the least subnormal,
/// the largest float ↦ +∞) and `b − 1` when `b < 0` (a negative float moves toward 0; the
/// least negative subnormal ↦ −0, −∞ ↦ the most negative finite float): `(b >> 63) | 1` is
/// +1 or −1 by the sign. The only other inputs, +∞ and NaN, fail `z < ∞` and are returned as
/// `z` (+∞, or a NaN), as `next_up` does. Checked against `next_up` on the special values
/// and on random bit patterns (tests below).
#[inline(always)]
pub(crate) fn succ(x: f64) -> f64 {
    let z = x + 0.0;
    let b = z.to_bits() as i64;
    let next = f64::from_bits(b.wrapping_add((b >> 63) | 1) as u64);
    if z < f64::INFINITY {
        next
    } else {
        z
    }
}

/// The greatest binary64 below `x`: `x.next_down()` for every `x` that is not NaN (NaN gives
/// a NaN). `next_down(x) = −next_up(−x)` and negation is exact, so this is [`succ`] mirrored.
#[inline(always)]
pub(crate) fn pred(x: f64) -> f64 {
    -succ(-x)
}

/// An upper bound of a + b: the successor of the round-to-nearest sum (the exact sum lies
/// within one float of it).
#[inline(always)]
pub(crate) fn up(a: f64, b: f64) -> f64 {
    succ(a + b)
}

/// An upper bound of a·b (as [`up`]).
#[inline(always)]
pub(crate) fn up_mul(a: f64, b: f64) -> f64 {
    succ(a * b)
}

/// A lower bound of a + b (round to nearest, stepped down: the mirror of [`up`]).
#[inline(always)]
pub(crate) fn dn(a: f64, b: f64) -> f64 {
    pred(a + b)
}

/// A lower bound of a·b.
#[inline(always)]
pub(crate) fn dn_mul(a: f64, b: f64) -> f64 {
    pred(a * b)
}

/// The certified lag tables of one design (module docs).
#[derive(Clone, Debug)]
pub(crate) struct LagTables {
    /// K: number of lags tabulated.
    pub lags: usize,
    /// κ of the power sequence.
    pub kappa: f64,
    /// Upper bound of |M^K| (n×n).
    pub t_mag: Vec<f64>,
    /// H^fix_k = |M^k| r₀ + Σ_{j<k}(noise_j + residual_j), k < K (K×n).
    pub fixed: Vec<f64>,
    /// Σ_{j<k} Σ_c G_{j,·c} r_Δ,c with the design radii, k < K (K×n).
    pub delta_design: Vec<f64>,
    /// G_{j,ic} per unit radius (K×n×m, index (j·n + i)·m + c), if requested.
    pub unit_gains: Option<Vec<f64>>,
    /// Σ_{j<K}(noise_j + residual_j) (n).
    pub sum_fixed: Vec<f64>,
    /// Σ_{j<K} G_{j,ic} (n×m).
    pub sum_delta_unit: Vec<f64>,
    /// max_{j<K} |M^j| r₀ (n).
    pub init_max: Vec<f64>,
    /// Lower bound of Σ_{j<K}(|M^jΓ_B| r_Δ + |M^jL_d| r_η) (n).
    pub lower: Vec<f64>,
}

/// Builds the tables for exactly `lags` lags with the transient bound `kappa`.
///
/// Guarantee: every stored upper bound is ≥ the exact quantity it names for every M in the
/// enclosure [M] (mid-rad lemma of [`PowerSequence`]), every lower bound ≤ it. Errors if the
/// power sequence refuses κ or a value is not finite.
pub(crate) fn build_tables(
    d: &Discrete,
    r: &Radii,
    kappa: f64,
    lags: usize,
    keep_unit: bool,
) -> Result<LagTables, HullError> {
    let (n, m) = (d.n, d.m);
    let mut ps = PowerSequence::new(&d.m_s, kappa)?;
    let mut t = LagTables {
        lags,
        kappa,
        t_mag: vec![0.0; n * n],
        fixed: Vec::with_capacity(lags * n),
        delta_design: Vec::with_capacity(lags * n),
        unit_gains: keep_unit.then(|| Vec::with_capacity(lags * n * m)),
        sum_fixed: vec![0.0; n],
        sum_delta_unit: vec![0.0; n * m],
        init_max: vec![0.0; n],
        lower: vec![0.0; n],
    };
    let mut ws = LagWork::new(d, r);
    let mut sum_delta_design = vec![0.0; n];
    for lag in 0..lags {
        ws.gains(&ps, d, r);
        for i in 0..n {
            t.fixed.push(up(ws.init[i], t.sum_fixed[i]));
            t.delta_design.push(sum_delta_design[i]);
            t.init_max[i] = t.init_max[i].max(ws.init[i]);
            t.sum_fixed[i] = up(t.sum_fixed[i], up(ws.noise[i], ws.residual[i]));
            t.lower[i] = dn(t.lower[i], ws.lower[i]);
            for c in 0..m {
                let g = ws.delta[i * m + c];
                t.sum_delta_unit[i * m + c] = up(t.sum_delta_unit[i * m + c], g);
                sum_delta_design[i] = up(sum_delta_design[i], up_mul(g, r.delta[c]));
            }
        }
        if let Some(u) = t.unit_gains.as_mut() {
            u.extend_from_slice(&ws.delta);
        }
        let finite = t
            .sum_fixed
            .iter()
            .chain(&sum_delta_design)
            .all(|x| x.is_finite());
        if !finite {
            return Err(HullError::Power(crate::interval::PowerError::NonFinite {
                lag,
            }));
        }
        ps.advance()?;
    }
    // |M^K| = S|M'^K|S⁻¹ entrywise.
    ps.abs_upper_into(&mut ws.absm);
    for i in 0..n {
        for l in 0..n {
            t.t_mag[i * n + l] = up_mul(up_mul(ws.absm[i * n + l], d.scale[i]), 1.0 / d.scale[l]);
        }
    }
    Ok(t)
}

/// Workspace and per-lag gains (allocated once per table build). The power sequence runs on
/// the balanced M' = S⁻¹MS; with z = S⁻¹e, (M^j V)_i = s_i (M'^j S⁻¹V)_i and
/// (|M^j| x)_i = s_i (|M'^j| S⁻¹x)_i, so every gain is computed in z and multiplied by s_i
/// (powers of two; rounded up or down anyway).
struct LagWork {
    absm: Vec<f64>,
    xl: IMat,
    xb: IMat,
    xe: IMat,
    /// S⁻¹r₀ and S⁻¹r_ρ, rounded up.
    init_s: Vec<f64>,
    residual_s: Vec<f64>,
    init: Vec<f64>,
    noise: Vec<f64>,
    residual: Vec<f64>,
    /// Δ gains per unit radius (n×m).
    delta: Vec<f64>,
    lower: Vec<f64>,
}

impl LagWork {
    fn new(d: &Discrete, r: &Radii) -> Self {
        let (n, m, p) = (d.n, d.m, d.p);
        let scaled = |x: &[f64]| {
            x.iter()
                .zip(&d.scale)
                .map(|(v, s)| up_mul(*v, 1.0 / s))
                .collect()
        };
        LagWork {
            absm: vec![0.0; n * n],
            xl: IMat::zeros(n, p),
            xb: IMat::zeros(n, m),
            xe: IMat::zeros(n, m),
            init_s: scaled(&r.initial),
            residual_s: scaled(&r.residual),
            init: vec![0.0; n],
            noise: vec![0.0; n],
            residual: vec![0.0; n],
            delta: vec![0.0; n * m],
            lower: vec![0.0; n],
        }
    }

    /// The gains of the current lag of `ps` (module docs), upper and lower, in σ coordinates.
    fn gains(&mut self, ps: &PowerSequence, d: &Discrete, r: &Radii) {
        let (n, m, p) = (d.n, d.m, d.p);
        ps.abs_upper_into(&mut self.absm);
        ps.mul_into(&d.l_d_s, &mut self.xl);
        ps.mul_into(&d.gamma_b_s, &mut self.xb);
        ps.mul_into(&d.e_b_s, &mut self.xe);
        for i in 0..n {
            let si = d.scale[i];
            let row = &self.absm[i * n..(i + 1) * n];
            let (mut init, mut res) = (0.0, 0.0);
            for l in 0..n {
                init = up(init, up_mul(row[l], self.init_s[l]));
                res = up(res, up_mul(row[l], self.residual_s[l]));
            }
            let (mut noise, mut lower) = (0.0, 0.0);
            for c in 0..p {
                let x = self.xl[(i, c)];
                noise = up(noise, up_mul(x.mag(), r.noise[c]));
                lower = dn(lower, dn_mul(x.mig(), r.noise_lower[c]));
            }
            for c in 0..m {
                let e = self.xe[(i, c)];
                let g = if e.inf() > 0.0 || e.sup() < 0.0 {
                    self.xb[(i, c)].mag()
                } else {
                    (0..n).fold(0.0, |acc, l| up(acc, up_mul(row[l], d.beta_s[l * m + c])))
                };
                self.delta[i * m + c] = up_mul(g, si);
                lower = dn(lower, dn_mul(self.xb[(i, c)].mig(), r.delta_lower[c]));
            }
            self.init[i] = up_mul(init, si);
            self.residual[i] = up_mul(res, si);
            self.noise[i] = up_mul(noise, si);
            self.lower[i] = dn_mul(lower, si).max(0.0);
        }
    }
}

/// The tail witnesses: y with T(v + y) ≤ y for each channel's lag sum v (Neumann lemma of
/// [`PowerSequence`]'s module), so Σ_{j≥K} of the channel's gains is ≤ y.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Tails {
    /// For v = max_{j<K} |M^j| r₀: sup_{k≥K} |M^k| r₀ ≤ y.
    pub initial: Vec<f64>,
    /// For v = Σ_{j<K}(noise_j + residual_j).
    pub fixed: Vec<f64>,
    /// For v = Σ_{j<K} G_{j,·c} per Δ channel c (n×m, column c).
    pub delta_unit: Vec<f64>,
}

/// Checks each tail witness against the tables (upward rounding); the error names the channel.
pub(crate) fn check_tails(t: &LagTables, tails: &Tails, m: usize) -> Result<(), HullError> {
    let refuse = |channel: String, e: NeumannRefusal| HullError::Tail {
        channel,
        why: e.to_string(),
    };
    check_neumann_witness(&t.t_mag, &t.init_max, &tails.initial)
        .map_err(|e| refuse("initial".into(), e))?;
    check_neumann_witness(&t.t_mag, &t.sum_fixed, &tails.fixed)
        .map_err(|e| refuse("fixed".into(), e))?;
    for c in 0..m {
        let v = column(&t.sum_delta_unit, m, c);
        let y = column(&tails.delta_unit, m, c);
        check_neumann_witness(&t.t_mag, &v, &y).map_err(|e| refuse(format!("delta[{c}]"), e))?;
    }
    Ok(())
}

/// Column c of an n×m row-major matrix.
pub(crate) fn column(x: &[f64], m: usize, c: usize) -> Vec<f64> {
    x.iter().skip(c).step_by(m).copied().collect()
}

/// Certified half-widths (radius form) derived from the tables and checked tails.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct HalfWidths {
    /// lim sup_k H_k ≤ this (n): Σ_{j<K} + tails, design Δ radii, no initial term.
    pub ultimate: Vec<f64>,
    /// sup_{k≥K} H_k ≤ this (n): `ultimate` + the initial tail.
    pub after_tables: Vec<f64>,
    /// The certified lower bound of the sampled hull's half-width for every k ≥ K.
    pub lower: Vec<f64>,
}

/// Combines tables, tails and design radii (upward rounding). Only meaningful after
/// [`check_tails`] accepted the tails.
pub(crate) fn half_widths(t: &LagTables, tails: &Tails, delta: &[f64]) -> HalfWidths {
    let n = t.sum_fixed.len();
    let m = delta.len();
    let mut ultimate = vec![0.0; n];
    let mut after = vec![0.0; n];
    for i in 0..n {
        let mut h = up(t.sum_fixed[i], tails.fixed[i]);
        for (c, rc) in delta.iter().enumerate() {
            let g = up(t.sum_delta_unit[i * m + c], tails.delta_unit[i * m + c]);
            h = up(h, up_mul(g, *rc));
        }
        ultimate[i] = h;
        after[i] = up(h, tails.initial[i]);
    }
    HalfWidths {
        ultimate,
        after_tables: after,
        lower: t.lower.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::{pred, succ};
    use proptest::prelude::*;

    /// Same value as std's `next_up` / `next_down` (bit for bit), or both NaN.
    fn same(a: f64, b: f64) -> bool {
        (a.is_nan() && b.is_nan()) || a.to_bits() == b.to_bits()
    }

    #[test]
    fn succ_and_pred_match_std_on_special_values() {
        let specials = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            f64::from_bits(1),
            -f64::from_bits(1),
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            f64::from_bits(0x7fff_ffff_ffff_ffff),
            f64::from_bits(0xfff0_0000_0000_0001),
            1.0,
            -1.0,
            f64::EPSILON,
        ];
        for x in specials {
            assert!(same(succ(x), x.next_up()), "succ({x:e})");
            assert!(same(pred(x), x.next_down()), "pred({x:e})");
        }
    }

    proptest! {
        #[test]
        fn succ_and_pred_match_std_on_random_bits(bits in any::<u64>()) {
            let x = f64::from_bits(bits);
            prop_assert!(same(succ(x), x.next_up()));
            prop_assert!(same(pred(x), x.next_down()));
        }
    }
}

//! Exact discretisation of the sampled-data Luenberger observer, as interval enclosures
//! (`proofs/error-hull.md` §1), and the centres and radii of the input boxes (§2).

use super::{HullError, HullSpec};
use crate::exact::Rational;
use crate::interval::{
    expm_enclosure, from_rational, point, sampled_data_matrices, IMat, Interval,
};
use crate::observer::spec::RBox;

/// Enclosures of the matrices of one sample period and their binary64 midpoints.
#[derive(Clone, Debug)]
pub(crate) struct Discrete {
    pub n: usize,
    pub m: usize,
    pub p: usize,
    /// [C].
    pub c: IMat,
    /// ⊇ h.
    pub h: Interval,
    /// ⊇ Φ = e^{Ah}.
    pub phi: IMat,
    /// ⊇ Γ_B = ∫₀ʰ e^{Aτ}dτ·B.
    pub gamma_b: IMat,
    /// ⊇ L_d = ∫₀ʰ e^{Aτ}dτ·L.
    pub l_d: IMat,
    /// ⊇ {e^{Aτ} : τ ∈ [0, h]} (the between-sample enclosure).
    pub e_s: IMat,
    /// ⊇ {e^{Aτ}B : τ ∈ [0, h]} (the integrand of w_k over the period).
    pub e_b: IMat,
    /// The balancing scale S = diag(s), powers of two: the tables work with M' = S⁻¹MS, whose
    /// entries are of comparable size, so that the single radius ε_j of the power sequence
    /// does not swamp the small entries of M^j (`proofs/error-hull.md` §3).
    pub scale: Vec<f64>,
    /// ⊇ S⁻¹MS, S⁻¹L_d, S⁻¹Γ_B, S⁻¹e^{[0,h]A}B (multiplication by powers of two, outward).
    pub m_s: IMat,
    pub l_d_s: IMat,
    pub gamma_b_s: IMat,
    pub e_b_s: IMat,
    /// β_s ≥ S⁻¹β entrywise (n×m row-major), β ≥ ∫₀ʰ |e^{A(h−s)}B| ds sign-aware: |Γ_B|
    /// where the integrand keeps its sign on the period, h·sup|e^{Aτ}B| elsewhere.
    pub beta_s: Vec<f64>,
    /// Midpoints of Φ, Γ_B, L_d, C (row-major) for the binary64 update of σ̂.
    pub phi_f: Vec<f64>,
    pub gamma_b_f: Vec<f64>,
    pub l_d_f: Vec<f64>,
    pub c_f: Vec<f64>,
}

/// Encloses Φ, Γ_B, L_d, M, e^{[0,h]A}B and β for the exact spec.
///
/// Every returned interval matrix contains the exact matrix it names (inclusion of
/// [`sampled_data_matrices`] for Φ and Γ = ∫₀ʰ e^{A(h−s)} ds = ∫₀ʰ e^{Aτ} dτ, of
/// [`expm_enclosure`] for e^{Aτ} with τ ∈ [0, h], and of interval products).
pub(crate) fn discretise(spec: &HullSpec) -> Result<Discrete, HullError> {
    spec.validate()?;
    let (n, m, p) = (spec.n(), spec.m(), spec.p());
    let sd = sampled_data_matrices(&spec.a, &spec.h)?;
    let a = IMat::from_exact(&spec.a);
    let b = IMat::from_exact(&spec.b);
    let c = IMat::from_exact(&spec.c);
    let l = IMat::from_exact(&spec.l);
    let h = from_rational(&spec.h);
    let gamma_b = sd.gamma0.mul(&b);
    let l_d = sd.gamma0.mul(&l);
    let m_mat = sd.phi.add(&l_d.mul(&c).scale(point(-1.0)));
    // e^{Aτ} for every τ ∈ [0, h]: the exponential of the interval matrix A·[0, h].
    let a_tau = a.scale(point(0.0).convex_hull(h));
    let e_s = expm_enclosure(&a_tau)?;
    let e_b = e_s.mul(&b);
    let beta = abs_integral_bounds(&e_b, &gamma_b, h);
    let finite = [&sd.phi, &gamma_b, &l_d, &m_mat, &e_s, &e_b]
        .iter()
        .all(|x| x.as_slice().iter().all(|v| v.is_common_interval()))
        && beta.iter().all(|v| v.is_finite());
    if !finite {
        return Err(HullError::Dimension(
            "an enclosure of the discretisation is unbounded".into(),
        ));
    }
    let mid = |x: &IMat| x.as_slice().iter().map(|v| v.mid()).collect::<Vec<f64>>();
    let scale = balance(&mid(&m_mat), n);
    let inv: Vec<f64> = scale.iter().map(|x| 1.0 / x).collect();
    let rows_scaled = |x: &IMat| {
        let mut out = x.clone();
        for i in 0..x.rows() {
            for j in 0..x.cols() {
                out[(i, j)] = x[(i, j)] * point(inv[i]);
            }
        }
        out
    };
    let mut m_s = rows_scaled(&m_mat);
    for i in 0..n {
        for j in 0..n {
            m_s[(i, j)] *= point(scale[j]);
        }
    }
    let beta_s = (0..n * m)
        .map(|k| (beta[k] * inv[k / m]).next_up())
        .collect();
    Ok(Discrete {
        l_d_s: rows_scaled(&l_d),
        gamma_b_s: rows_scaled(&gamma_b),
        e_b_s: rows_scaled(&e_b),
        m_s,
        beta_s,
        scale,
        n,
        m,
        p,
        phi_f: mid(&sd.phi),
        gamma_b_f: mid(&gamma_b),
        l_d_f: mid(&l_d),
        c_f: mid(&c),
        c,
        h,
        phi: sd.phi,
        gamma_b,
        l_d,
        e_s,
        e_b,
    })
}

/// Upper bounds of ∫₀ʰ |(e^{Aτ}B)ᵢⱼ| dτ, row-major n × m: |Γ_B|ᵢⱼ where the integrand has a
/// constant sign on the period (then ∫|f| = |∫f|), else h·max|e^{Aτ}B|ᵢⱼ from the enclosure.
fn abs_integral_bounds(e_b: &IMat, gamma_b: &IMat, h: Interval) -> Vec<f64> {
    let (n, m) = (e_b.rows(), e_b.cols());
    let mut beta = vec![0.0; n * m];
    for i in 0..n {
        for j in 0..m {
            let e = e_b[(i, j)];
            beta[i * m + j] = if e.inf() > 0.0 || e.sup() < 0.0 {
                gamma_b[(i, j)].mag()
            } else {
                (h * point(e.mag())).sup()
            };
        }
    }
    beta
}

/// Parlett–Reinsch balancing with powers of two (a proposal: any positive diagonal S is
/// sound): s with S⁻¹|M|S having comparable off-diagonal row and column sums.
///
/// ## Reference
/// B. N. Parlett, C. Reinsch, "Balancing a matrix for calculation of eigenvalues and
/// eigenvectors", *Numer. Math.* 13 (1969), 293–304.
fn balance(m: &[f64], n: usize) -> Vec<f64> {
    let mut s = vec![1.0f64; n];
    for _ in 0..64 {
        let mut changed = false;
        for i in 0..n {
            // Off-diagonal column and row sums of S⁻¹MS: b_li = m_li s_i / s_l.
            let c: f64 = (0..n)
                .filter(|&l| l != i)
                .map(|l| (m[l * n + i] * s[i] / s[l]).abs())
                .sum();
            let r: f64 = (0..n)
                .filter(|&l| l != i)
                .map(|l| (m[i * n + l] * s[l] / s[i]).abs())
                .sum();
            if c == 0.0 || r == 0.0 || !(c.is_finite() && r.is_finite()) {
                continue;
            }
            let (mut f, mut cc, mut rr) = (1.0f64, c, r);
            while cc < rr / 2.0 {
                cc *= 2.0;
                rr /= 2.0;
                f *= 2.0;
            }
            while cc > rr * 2.0 {
                cc /= 2.0;
                rr *= 2.0;
                f /= 2.0;
            }
            if (cc + rr) < 0.95 * (c + r)
                && (s[i] * f).is_normal()
                && s[i] * f < 2f64.powi(500)
                && s[i] * f > 2f64.powi(-500)
            {
                s[i] *= f;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    s
}

/// A box [lo, hi] of exact rationals seen from a binary64 centre: `centre` is the nearest
/// float to (lo + hi)/2 and `radius` a float with [lo, hi] ⊆ centre + [−radius, radius].
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CentredBox {
    pub centre: Vec<f64>,
    pub radius: Vec<f64>,
}

/// Centre and radius of an exact box (inclusion: lo ≥ centre − radius and hi ≤ centre + radius,
/// from exact differences rounded up). A box beyond the binary64 range gets an infinite
/// radius, which the design refuses.
pub(crate) fn centred(b: &RBox) -> CentredBox {
    let mut centre = Vec::with_capacity(b.len());
    let mut radius = Vec::with_capacity(b.len());
    for (lo, hi) in b.lower.iter().zip(&b.upper) {
        let c = (Rational::from(lo + hi) / 2u32).to_f64();
        let Some(cq) = Rational::from_f64(c) else {
            centre.push(0.0);
            radius.push(f64::INFINITY);
            continue;
        };
        // below + above = hi − lo ≥ 0, so the larger one is ≥ 0.
        let below = Rational::from(&cq - lo);
        let above = Rational::from(hi - &cq);
        let r = from_rational(if below > above { &below } else { &above }).sup();
        centre.push(c);
        radius.push(r);
    }
    CentredBox { centre, radius }
}

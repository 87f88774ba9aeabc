//! The two linear error recursions of the tube (`proofs/tube.md` §3–§4), as exact rational
//! matrices enclosed in outward intervals, and the comparison matrices |T⁻¹ M T| they are
//! bounded by.
//!
//! Trusted: every matrix here is the exact one (rational) or an outward enclosure of it; the
//! similarities T are binary64 proposals, and only the interval products T⁻¹·M·T, which contain
//! the exact products for that T, are used.

use crate::exact::Rational;
use crate::interval::{from_rational, point, Interval};

/// A 2×2 exact matrix.
pub(crate) type Q2 = [[Rational; 2]; 2];
/// A 2×2 interval matrix.
pub(crate) type I2 = [[Interval; 2]; 2];
/// A 2×2 matrix of nonnegative upper bounds.
pub(crate) type U2 = [[f64; 2]; 2];

fn qmul(a: &Q2, b: &Q2) -> Q2 {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            Rational::from(&a[i][0] * &b[0][j]) + Rational::from(&a[i][1] * &b[1][j])
        })
    })
}

fn qadd_scaled(a: &Q2, b: &Q2, c: &Rational) -> Q2 {
    std::array::from_fn(|i| std::array::from_fn(|j| a[i][j].clone() + Rational::from(&b[i][j] * c)))
}

fn qident() -> Q2 {
    [
        [Rational::from(1), Rational::new()],
        [Rational::new(), Rational::from(1)],
    ]
}

/// The exact sampled-data matrices of one axis: the closed tracking loop M = Φ − ΓK, the
/// input vector Γ = (h²/2, h), and the controller's point estimator (RK4 of ẋ = A_L x + b,
/// A_L = [[−l₁, 1], [−l₂, 0]]): P, the residual R = P + Q_m·l·C − Φ acting on σ_k, the noise
/// vector Q_m·l and the v_cmd vector Q_m·e₂ − Γ.
pub(crate) struct ExactLoop {
    pub m: Q2,
    pub p: Q2,
    pub r: Q2,
    pub gamma: [Rational; 2],
    pub ly: [Rational; 2],
    pub lv: [Rational; 2],
}

/// Builds [`ExactLoop`] from h and the binary64 gains (exact as given).
pub(crate) fn exact_loop(h: &Rational, k: [f64; 2], l: [f64; 2]) -> Option<ExactLoop> {
    let f = |x: f64| Rational::from_f64(x);
    let (k1, k2, l1, l2) = (f(k[0])?, f(k[1])?, f(l[0])?, f(l[1])?);
    let h2 = Rational::from(h * h) / 2u32;
    let gamma = [h2.clone(), h.clone()];
    let phi: Q2 = [
        [Rational::from(1), h.clone()],
        [Rational::new(), Rational::from(1)],
    ];
    let m: Q2 = std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let kj = if j == 0 { &k1 } else { &k2 };
            phi[i][j].clone() - Rational::from(&gamma[i] * kj)
        })
    });
    // X = h·A_L; P = Σ_{i≤4} X^i/i!, Q_m = h·Σ_{i≤3} X^i/(i+1)!.
    let x: Q2 = [
        [-Rational::from(h * &l1), h.clone()],
        [-Rational::from(h * &l2), Rational::new()],
    ];
    let x2 = qmul(&x, &x);
    let x3 = qmul(&x2, &x);
    let x4 = qmul(&x3, &x);
    let inv = |n: u32| Rational::from((1, n));
    let mut p = qadd_scaled(&qident(), &x, &Rational::from(1));
    p = qadd_scaled(&p, &x2, &inv(2));
    p = qadd_scaled(&p, &x3, &inv(6));
    p = qadd_scaled(&p, &x4, &inv(24));
    let mut qm = qadd_scaled(&qident(), &x, &inv(2));
    qm = qadd_scaled(&qm, &x2, &inv(6));
    qm = qadd_scaled(&qm, &x3, &inv(24));
    let qm: Q2 = std::array::from_fn(|i| std::array::from_fn(|j| Rational::from(&qm[i][j] * h)));
    let ly = [
        Rational::from(&qm[0][0] * &l1) + Rational::from(&qm[0][1] * &l2),
        Rational::from(&qm[1][0] * &l1) + Rational::from(&qm[1][1] * &l2),
    ];
    let lv = [qm[0][1].clone() - &gamma[0], qm[1][1].clone() - &gamma[1]];
    // R = P + (Q_m l)·C − Φ, C = [1, 0].
    let r: Q2 = std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let lc = if j == 0 {
                ly[i].clone()
            } else {
                Rational::new()
            };
            p[i][j].clone() + lc - &phi[i][j]
        })
    });
    Some(ExactLoop {
        m,
        p,
        r,
        gamma,
        ly,
        lv,
    })
}

/// Outward enclosure of an exact matrix.
pub(crate) fn enclose(a: &Q2) -> I2 {
    std::array::from_fn(|i| std::array::from_fn(|j| from_rational(&a[i][j])))
}

/// Interval product.
pub(crate) fn imul(a: &I2, b: &I2) -> I2 {
    std::array::from_fn(|i| std::array::from_fn(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j]))
}

/// Interval inverse of a binary64 matrix (`None` when the determinant's enclosure meets 0).
pub(crate) fn iinv(t: &[[f64; 2]; 2]) -> Option<I2> {
    let a = t.map(|r| r.map(point));
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    if det.contains(0.0) || det.is_empty() {
        return None;
    }
    Some([
        [a[1][1] / det, -a[0][1] / det],
        [-a[1][0] / det, a[0][0] / det],
    ])
}

/// Entrywise magnitudes (upper bounds of |a_ij|).
pub(crate) fn mag(a: &I2) -> U2 {
    a.map(|r| r.map(|x| x.mag()))
}

/// The binary64 matrix as points.
pub(crate) fn points(t: &[[f64; 2]; 2]) -> I2 {
    t.map(|r| r.map(point))
}

/// A similarity T proposed for the 2×2 matrix `a` (binary64; only a proposal): its
/// eigenvectors for distinct real eigenvalues, the real Jordan basis [[b, 0], [α − a₁₁, β]]
/// for complex ones α ± iβ, the Jordan chain [[b, 0], [α − a₁₁, 1]] for a (near) double
/// eigenvalue α. `None` when a₁₂ = 0 (not needed here: the matrices have a₁₂ = 1).
pub(crate) fn similarity(a: [[f64; 2]; 2]) -> Option<[[f64; 2]; 2]> {
    let [[a11, b], [c, d]] = a;
    if b == 0.0 {
        return None;
    }
    let tr = a11 + d;
    let disc = (a11 - d) * (a11 - d) + 4.0 * b * c;
    let alpha = 0.5 * tr;
    let scale = tr.abs().max(1.0);
    if disc > 1e-6 * scale * scale {
        let s = disc.sqrt();
        let (l1, l2) = (alpha + 0.5 * s, alpha - 0.5 * s);
        Some([[b, b], [l1 - a11, l2 - a11]])
    } else if disc < -1e-6 * scale * scale {
        Some([[b, 0.0], [alpha - a11, 0.5 * (-disc).sqrt()]])
    } else {
        Some([[b, 0.0], [alpha - a11, 1.0]])
    }
}

/// The comparison data of one recursion x_{k+1} = M x_k + (inputs) in the coordinates
/// z = T⁻¹x: |T⁻¹MT| (entrywise upper bounds), |T|, T⁻¹ (interval).
pub(crate) struct Comparison {
    pub q: U2,
    pub t_mag: U2,
    pub t_inv: I2,
}

/// [`Comparison`] of the exact matrix `m` with the similarity T proposed from the continuous
/// matrix `a_cont`.
pub(crate) fn comparison(m: &Q2, a_cont: [[f64; 2]; 2]) -> Option<Comparison> {
    let t = similarity(a_cont)?;
    let t_inv = iinv(&t)?;
    let q = mag(&imul(&imul(&t_inv, &enclose(m)), &points(&t)));
    Some(Comparison {
        q,
        t_mag: mag(&points(&t)),
        t_inv,
    })
}

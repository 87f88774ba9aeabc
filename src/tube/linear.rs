//! The tube's linear error recursions (`proofs/tube.md` §3): the exact rational sampled-data
//! matrices of the tracking loop and the point estimator, and the joint 4×4 matrix of
//! z = (e, ε) per axis, enclosed in outward intervals.
//!
//! Trusted: every matrix here is the exact one (rational) or an outward enclosure of it.

use crate::exact::Rational;
use crate::interval::{from_rational, Interval};

/// A 2×2 exact matrix.
pub(crate) type Q2 = [[Rational; 2]; 2];
/// A 2×2 interval matrix.
pub(crate) type I2 = [[Interval; 2]; 2];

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

/// A 4×4 exact matrix.
pub(crate) type Q4 = [[Rational; 4]; 4];

/// The joint matrix of one axis (`proofs/tube.md` §3): with z = (e, ε),
/// A = [[M, −λ₀ΓK], [R, P]], where λ₀ ∈ [0, 1] is the clamp's nominal factor. `None` for a
/// non-finite gain or λ₀.
pub(crate) fn joint_matrix(ex: &ExactLoop, k: [f64; 2], lambda0: f64) -> Option<Q4> {
    let f = |x: f64| Rational::from_f64(x);
    let (k1, k2, l0) = (f(k[0])?, f(k[1])?, f(lambda0)?);
    let gk = |i: usize, j: usize| {
        let kj = if j == 0 { &k1 } else { &k2 };
        -Rational::from(&Rational::from(&ex.gamma[i] * kj) * &l0)
    };
    Some(std::array::from_fn(|i| {
        std::array::from_fn(|j| match (i < 2, j < 2) {
            (true, true) => ex.m[i][j].clone(),
            (true, false) => gk(i, j - 2),
            (false, true) => ex.r[i - 2][j].clone(),
            (false, false) => ex.p[i - 2][j - 2].clone(),
        })
    }))
}

/// Outward enclosure of an exact 4×4 matrix.
pub(crate) fn enclose4(a: &Q4) -> super::kernel::I4 {
    std::array::from_fn(|i| std::array::from_fn(|j| from_rational(&a[i][j])))
}

/// Outward enclosure of an exact matrix.
pub(crate) fn enclose(a: &Q2) -> I2 {
    std::array::from_fn(|i| std::array::from_fn(|j| from_rational(&a[i][j])))
}

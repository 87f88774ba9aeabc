//! Float proposals (untrusted): the table length K and the transient bound κ, the tail
//! witnesses, and the coefficients of the time-varying majorant (a clarabel LP). Nothing here
//! is part of a claim; `tables`, `majorant` and the checker verify every value proposed here.

use super::discrete::Discrete;
use super::majorant::MajorantBasis;
use super::tables::up;
use super::{HullError, HullSpec, MajorantSettings};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// A proposed table length and transient bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PowerProposal {
    /// K (a multiple of 64).
    pub lags: usize,
    /// κ ≥ 1.
    pub kappa: f64,
}

/// Iterates P ← M̃P in binary64 (M̃ the midpoint of [M'] = S⁻¹[M]S, the balanced matrix the
/// tables use) until ‖P‖∞ ≤ tol/2 at a multiple of
/// 64; κ is the largest ‖P‖∞ seen, with a 1/16 margin.
pub(crate) fn propose_powers(
    d: &Discrete,
    tol: f64,
    max_lags: usize,
) -> Result<PowerProposal, HullError> {
    let n = d.n;
    let mm: Vec<f64> = d.m_s.as_slice().iter().map(|x| x.mid()).collect();
    let mut p = vec![0.0; n * n];
    for i in 0..n {
        p[i * n + i] = 1.0;
    }
    let mut next = p.clone();
    let (mut max_norm, mut norm) = (1.0f64, 1.0f64);
    for lag in 1..=max_lags {
        for i in 0..n {
            for c in 0..n {
                next[i * n + c] = (0..n).map(|l| mm[i * n + l] * p[l * n + c]).sum();
            }
        }
        std::mem::swap(&mut p, &mut next);
        norm = (0..n)
            .map(|i| p[i * n..(i + 1) * n].iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        if !norm.is_finite() {
            break;
        }
        max_norm = max_norm.max(norm);
        if lag % 64 == 0 && norm <= tol / 2.0 {
            return Ok(PowerProposal {
                lags: lag,
                kappa: max_norm * 1.0625 + 0.0625,
            });
        }
    }
    Err(HullError::NotConverged {
        lags: max_lags,
        norm,
        tolerance: tol,
    })
}

/// A tail witness candidate: the fixed point of y = T(v + y) by iteration (rounded up), then
/// inflated by 2⁻¹⁰ relative plus the smallest normal float.
pub(crate) fn propose_tail(t: &[f64], v: &[f64]) -> Vec<f64> {
    let n = v.len();
    let mut y = vec![0.0; n];
    let mut next = vec![0.0; n];
    for _ in 0..500 {
        for i in 0..n {
            next[i] = (0..n).fold(0.0, |acc, l| {
                up(acc, (t[i * n + l] * up(v[l], y[l])).next_up())
            });
        }
        let done = next == y;
        std::mem::swap(&mut y, &mut next);
        if done || y.iter().any(|x| !x.is_finite()) {
            break;
        }
    }
    y.iter()
        .map(|x| x * (1.0 + 2f64.powi(-10)) + f64::MIN_POSITIVE)
        .collect()
}

/// The majorant basis from the spectrum of F = A − LC (well conditioned where that of
/// M = Φ − L_d C, clustered near 1 for small h, is not: for an 8-integrator chain the computed
/// eigenvalues of M come out complex): each λ gives the rate −Re λ·h per step (M = e^{Fh} +
/// O(h²)); the slowest rate is also taken 5 % slower, and `extra_rates` rates are spaced
/// geometrically from it to four times the fastest. Each complex pair that turns by at least
/// one radian over the K tabulated lags (|Im λ|·h·K ≥ 1) gives rotations ν e^{iqθ},
/// ν = e^{Re λ·h}, θ = Im λ·h, for q = 1, 2, 4, …, 2·harmonics.
pub(crate) fn propose_basis(
    spec: &HullSpec,
    lags: usize,
    s: &MajorantSettings,
) -> Result<MajorantBasis, HullError> {
    let n = spec.n();
    let f = spec.a.sub(&spec.l.mul(&spec.c)?)?;
    let ff: Vec<f64> = f.to_f64_rows().concat();
    let h = spec.h.to_f64();
    let eig = nalgebra::DMatrix::from_row_slice(n, n, &ff).complex_eigenvalues();
    let mut rates: Vec<f64> = eig.iter().map(|z| -z.re * h).collect();
    if rates.iter().any(|r| !(r.is_finite() && *r > 0.0)) {
        return Err(HullError::Majorant(format!(
            "A - LC has an eigenvalue with real part >= 0 (rates per step {rates:?})"
        )));
    }
    rates.sort_by(f64::total_cmp);
    let (slow, fast) = (0.95 * rates[0], rates[rates.len() - 1] * 4.0);
    rates.push(slow);
    let k = s.extra_rates;
    for q in 0..k {
        let t = (q + 1) as f64 / (k + 1) as f64;
        rates.push(slow * (fast / slow).powf(t));
    }
    rates.push(fast);
    rates.sort_by(f64::total_cmp);
    rates.dedup_by(|a, b| (*a - *b).abs() <= 1e-6 * b.abs());
    let mut rotation = Vec::new();
    if s.harmonics > 0 {
        for z in eig.iter().filter(|z| z.im * h * lags as f64 >= 1.0) {
            let (nu, theta) = ((z.re * h).exp(), z.im * h);
            let multiples = std::iter::once(1).chain((1..=s.harmonics).map(|q| 2 * q));
            for q in multiples {
                let a = theta * q as f64;
                rotation.push((nu * a.cos(), nu * a.sin()));
            }
        }
    }
    // μ = 1 (a moving sum over the last K periods, allowed because the recursion is truncated
    // at K) keeps the LP feasible for gains that do not decay within the tables: the bound
    // ε_j of a structurally zero gain grows with j.
    let mut decay: Vec<f64> = rates.iter().map(|r| (-r).exp()).collect();
    decay.push(1.0);
    Ok(MajorantBasis { decay, rotation })
}

/// Relative margin the LP asks for above each gain (covers the solver's tolerance).
const LP_MARGIN: f64 = 1e-6;
/// Absolute margin above each normalised gain (max gain = 1): lets gains far below the
/// solver's tolerance (the first lags of an integrator chain) be covered without scaling
/// their rows by huge factors. It adds about `LP_ABS · K` to a sum of order 1/(1 − μ).
const LP_ABS: f64 = 1e-9;
/// Largest relative shortfall of an LP answer repaired by the constant term instead of new
/// cuts (the solver's own accuracy is about 10⁻⁸ relative).
const REPAIR: f64 = 1e-4;
/// Rows are divided by max(ĝ_j, this), so the solver's tolerance is relative for the gains
/// that matter and absolute (times this) for the others.
const ROW_FLOOR: f64 = 1e-4;

/// Proposes α (n×m×F, index (i·m + c)·F + f) with Σ_f α_f b_f(j) ≥ G_{j,ic} for j < K, each
/// (i, c) by a cutting-plane LP: minimise Σ_{j<K} f_j over the active lags, add the worst
/// violated lags, repeat. Violations at the level of the solver's tolerance (relative excess
/// below [`REPAIR`]) are covered by raising the coefficient of the constant function μ = 1.
pub(crate) fn propose_alpha(
    gains: &[f64],
    n: usize,
    m: usize,
    basis: &MajorantBasis,
    s: &MajorantSettings,
) -> Result<Vec<f64>, HullError> {
    let lags = gains.len() / (n * m).max(1);
    let nl = basis.functions();
    let x = basis.values_f64(lags);
    let constant = basis.decay.iter().position(|u| *u == 1.0);
    let mut alpha = vec![0.0; n * m * nl];
    let mut g = vec![0.0; lags];
    for i in 0..n {
        for c in 0..m {
            for (j, gj) in g.iter_mut().enumerate() {
                *gj = gains[(j * n + i) * m + c];
            }
            let a = fit_one(&g, &x, nl, constant, s.max_rounds)?;
            alpha[(i * m + c) * nl..(i * m + c + 1) * nl].copy_from_slice(&a);
        }
    }
    Ok(alpha)
}

/// One (i, c) fit (see [`propose_alpha`]); the gains are normalised by their maximum.
fn fit_one(
    g: &[f64],
    x: &[f64],
    nl: usize,
    constant: Option<usize>,
    rounds: usize,
) -> Result<Vec<f64>, HullError> {
    let lags = g.len();
    let gmax = g.iter().copied().fold(0.0, f64::max);
    if gmax == 0.0 || lags == 0 {
        return Ok(vec![0.0; nl]);
    }
    let gh: Vec<f64> = g.iter().map(|v| v / gmax).collect();
    let weights: Vec<f64> = (0..nl)
        .map(|l| (0..lags).map(|j| x[j * nl + l]).sum())
        .collect();
    let stride = (lags / 64).max(1);
    let mut active: Vec<usize> = (0..lags)
        .filter(|j| *j < 8 || j % stride == 0 || *j == lags - 1)
        .collect();
    let mut last = (0usize, 0.0f64);
    for _ in 0..rounds {
        let mut a = solve_lp(x, &gh, &weights, &active, nl)?;
        let f = |j: usize| (0..nl).map(|l| a[l] * x[j * nl + l]).sum::<f64>();
        // Relative excess of the gain over the majorant (> 0: violated).
        let excess = |j: usize| {
            let e = gh[j] * (1.0 + LP_MARGIN / 2.0) + LP_ABS / 2.0 - f(j);
            e / gh[j].max(ROW_FLOOR)
        };
        let viol: Vec<usize> = worst_per_run(lags, excess);
        let worst = viol.iter().map(|j| excess(*j)).fold(0.0, f64::max);
        match constant {
            _ if viol.is_empty() => return Ok(a.iter().map(|v| v * gmax).collect()),
            Some(k) if worst <= REPAIR => {
                // Raise the constant term by the largest absolute shortfall (and a margin).
                let short = (0..lags)
                    .map(|j| gh[j] * (1.0 + LP_MARGIN) + LP_ABS - f(j))
                    .fold(0.0, f64::max);
                a[k] += short * (1.0 + 1e-3) + LP_ABS;
                return Ok(a.iter().map(|v| v * gmax).collect());
            }
            _ => {}
        }
        last = (viol.len(), worst);
        active.extend(viol);
        active.sort_unstable();
        active.dedup();
    }
    Err(HullError::Majorant(format!(
        "the cutting-plane LP did not cover every lag in {rounds} rounds ({} violated runs left, \
         worst relative excess {:.3e}, {} active lags of {lags})",
        last.0,
        last.1,
        active.len()
    )))
}

/// The lag of largest positive excess in each maximal run of lags with excess > 0.
fn worst_per_run(lags: usize, excess: impl Fn(usize) -> f64) -> Vec<usize> {
    let mut out = Vec::new();
    let mut best: Option<(usize, f64)> = None;
    for j in 0..lags {
        let e = excess(j);
        if e > 0.0 {
            if best.is_none_or(|(_, b)| e > b) {
                best = Some((j, e));
            }
        } else if let Some((bj, _)) = best.take() {
            out.push(bj);
        }
    }
    out.extend(best.map(|(bj, _)| bj));
    out
}

/// min wᵀα s.t. Σ_l α_l μ_l^j ≥ ĝ_j(1 + margin) + abs. margin for the active lags (each row
/// divided by max(ĝ_j, [`ROW_FLOOR`])), |α_l| ≤ 10³ (clarabel; the gains are normalised to
/// max 1).
fn solve_lp(
    x: &[f64],
    gh: &[f64],
    weights: &[f64],
    active: &[usize],
    nl: usize,
) -> Result<Vec<f64>, HullError> {
    const BOX: f64 = 1e3;
    let mut rows: Vec<Vec<f64>> = Vec::with_capacity(active.len() + 2 * nl);
    let mut b = Vec::with_capacity(active.len() + 2 * nl);
    for &j in active {
        let scale = 1.0 / gh[j].max(ROW_FLOOR);
        rows.push((0..nl).map(|l| -x[j * nl + l] * scale).collect());
        b.push(-(gh[j] * (1.0 + LP_MARGIN) + LP_ABS) * scale);
    }
    for l in 0..nl {
        for sign in [1.0, -1.0] {
            let mut r = vec![0.0; nl];
            r[l] = sign;
            rows.push(r);
            b.push(BOX);
        }
    }
    let a_csc = CscMatrix::from(&rows);
    let p_csc = CscMatrix::<f64>::zeros((nl, nl));
    let cones = [SupportedConeT::NonnegativeConeT(rows.len())];
    let settings = DefaultSettings {
        verbose: false,
        max_iter: 400,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p_csc, weights, &a_csc, &b, &cones, settings)
        .map_err(|e| HullError::Majorant(format!("LP set-up: {e}")))?;
    solver.solve();
    match solver.solution.status {
        // A reduced-accuracy answer is still a proposal: the cut loop and the verification decide.
        SolverStatus::Solved | SolverStatus::AlmostSolved | SolverStatus::InsufficientProgress => {}
        other => return Err(HullError::Majorant(format!("LP status {other:?}"))),
    }
    let a = solver.solution.x.clone();
    if a.iter().any(|v| !v.is_finite()) {
        return Err(HullError::Majorant("LP returned a non-finite α".into()));
    }
    Ok(a)
}

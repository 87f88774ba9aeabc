//! The **untrusted** proposal: clarabel's PSD cone maximizes a margin t (docs/design.md §6).
//!
//! ```text
//! maximize t  over P (of the requested structure), t
//! s.t.  [[E_zᵀP + PE_z + (γ/δ)I + Q + tI, P], [P, −I/δ]] ⪯ 0     (⇔ N ⪰ tI)
//!       P ⪰ εI,   optionally trace(P) ≤ τ.
//! ```
//!
//! The problem is bounded without the trace constraint: for every symmetric P,
//! `N ⪯ (E_zᵀE_z − γI)/δ − Q` (`proofs/lmi.md` §2), so t ≤ λ_max of that matrix. The trace bound
//! normalizes P when δ is searched (otherwise the margin grows without bound as δ → 0).
//!
//! Nothing computed here is trusted: the returned P is a candidate for [`super::verify`].
//!
//! clarabel's convention (checked against its `svec_to_mat`): constraints are `Ax + s = b`,
//! `s ∈ K`; the PSD cone of dimension k stores the upper triangle column by column,
//! `(0,0), (0,1), (1,1), (0,2), …`, off-diagonal entries multiplied by √2.

use super::{LmiError, LmiProblem, PStructure};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// Settings of the proposal (documented defaults, each validated where it is set).
#[derive(Clone, Debug, PartialEq)]
pub struct ProposalSettings {
    /// Lower bound ε in P ⪰ εI. Default 1e-6.
    pub eps: f64,
    /// Optional bound τ on trace(P). Default `None` (the fixed-δ problem is bounded anyway);
    /// [`super::search_delta`] sets it to 2n unless given.
    pub trace_bound: Option<f64>,
    /// clarabel iteration limit. Default 200.
    pub max_iter: u32,
}

impl Default for ProposalSettings {
    fn default() -> Self {
        ProposalSettings {
            eps: 1e-6,
            trace_bound: None,
            max_iter: 200,
        }
    }
}

/// What clarabel reported, honestly (its status names).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ProposalStatus {
    /// `Solved`.
    Solved,
    /// `AlmostSolved` (reduced accuracy).
    AlmostSolved,
    /// Any other status (infeasible, iteration limit, numerical error, …), by its name.
    Failed {
        /// clarabel's status, e.g. `"MaxIterations"`.
        status: String,
    },
}

/// A candidate P from the solver, with its claimed margin.
#[derive(Clone, Debug, PartialEq)]
pub struct Proposal {
    /// The candidate P (rows; exactly symmetric, of the requested structure).
    pub p: Vec<Vec<f64>>,
    /// The solver's margin t (claimed λ_min(N) ≥ t; not trusted).
    pub t: f64,
    /// The solver status.
    pub status: ProposalStatus,
    /// Interior-point iterations.
    pub iterations: u32,
}

/// Symmetric basis matrices of the structure, as lists of entries `(i, j)` (with `(j, i)`
/// implied) carrying coefficient 1.
fn basis(structure: PStructure, n: usize) -> Vec<Vec<(usize, usize)>> {
    let m = 2 * n;
    let mut out = Vec::new();
    match structure {
        PStructure::Full => {
            for j in 0..m {
                for i in 0..=j {
                    out.push(vec![(i, j)]);
                }
            }
        }
        PStructure::BlockDiagonal => {
            for off in [0, n] {
                for j in 0..n {
                    for i in 0..=j {
                        out.push(vec![(i + off, j + off)]);
                    }
                }
            }
        }
        PStructure::BlockDiagonalShared => {
            for j in 0..n {
                for i in 0..=j {
                    out.push(vec![(i, j), (i + n, j + n)]);
                }
            }
        }
        PStructure::Diagonal => {
            for i in 0..m {
                out.push(vec![(i, i)]);
            }
        }
    }
    out
}

fn dense_of(b: &[(usize, usize)], m: usize) -> Vec<f64> {
    let mut d = vec![0.0; m * m];
    for &(i, j) in b {
        d[i * m + j] = 1.0;
        d[j * m + i] = 1.0;
    }
    d
}

/// svec of a dense symmetric k × k matrix, clarabel's ordering and √2 scaling.
fn svec(d: &[f64], k: usize) -> Vec<f64> {
    let mut v = Vec::with_capacity(k * (k + 1) / 2);
    for j in 0..k {
        for i in 0..=j {
            let x = d[i * k + j];
            v.push(if i == j {
                x
            } else {
                x * std::f64::consts::SQRT_2
            });
        }
    }
    v
}

/// Proposes P for `problem` (untrusted). Errors only when clarabel rejects the problem data;
/// a solver failure is reported in [`Proposal::status`].
pub fn propose(problem: &LmiProblem, settings: &ProposalSettings) -> Result<Proposal, LmiError> {
    let m = 2 * problem.e().rows();
    let delta = problem.delta().to_f64();
    let g_over_d = problem.gamma().to_f64() / delta;
    if !delta.is_finite() || !g_over_d.is_finite() {
        return Err(LmiError::NonFinite {
            what: "delta or gamma/delta",
        });
    }
    let basis = basis(problem.structure(), m / 2);
    let nvar = basis.len() + 1;
    let columns = constraint_columns(problem, &basis, settings);
    let n_rows = columns[nvar - 1].len();
    let b = constant_vector(problem, settings, delta, g_over_d);
    let a = compressed(&columns, n_rows);
    let p_quad = CscMatrix::zeros((nvar, nvar));
    let mut c = vec![0.0; nvar];
    c[nvar - 1] = -1.0;
    let mut cones = vec![
        SupportedConeT::PSDTriangleConeT(2 * m),
        SupportedConeT::PSDTriangleConeT(m),
    ];
    if settings.trace_bound.is_some() {
        cones.push(SupportedConeT::NonnegativeConeT(1));
    }
    let solver_settings = DefaultSettings::<f64> {
        verbose: false,
        max_iter: settings.max_iter,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p_quad, &c, &a, &b, &cones, solver_settings)
        .map_err(|e| LmiError::Solver(format!("{e:?}")))?;
    solver.solve();
    let sol = &solver.solution;
    let status = match sol.status {
        SolverStatus::Solved => ProposalStatus::Solved,
        SolverStatus::AlmostSolved => ProposalStatus::AlmostSolved,
        other => ProposalStatus::Failed {
            status: format!("{other:?}"),
        },
    };
    let mut p = vec![vec![0.0; m]; m];
    for (bk, xk) in basis.iter().zip(&sol.x) {
        for &(i, j) in bk {
            p[i][j] += xk;
            if i != j {
                p[j][i] += xk;
            }
        }
    }
    Ok(Proposal {
        p,
        t: sol.x[nvar - 1],
        status,
        iterations: sol.iterations,
    })
}

/// The columns of A, one per basis matrix B of P and one for t, each with rows
/// [svec(Schur block) | svec(−B) (P ≻ εI) | trace(B) (when trace-bounded)]; the Schur block of B
/// is [[E_zᵀB + BE_z, B], [B, 0]] and that of t is [[I, 0], [0, 0]]. The t column is padded to
/// the full row count.
fn constraint_columns(
    problem: &LmiProblem,
    basis: &[Vec<(usize, usize)>],
    settings: &ProposalSettings,
) -> Vec<Vec<f64>> {
    let m = 2 * problem.e().rows();
    let big = 2 * m;
    let ez = problem.ez().to_f64_rows();
    let n_schur = big * (big + 1) / 2;
    let n_p = m * (m + 1) / 2;
    let n_rows = n_schur + n_p + usize::from(settings.trace_bound.is_some());
    let mut columns: Vec<Vec<f64>> = Vec::with_capacity(basis.len() + 1);
    for b in basis {
        let bd = dense_of(b, m);
        let mut f = vec![0.0; big * big];
        for i in 0..m {
            for j in 0..m {
                // (E_zᵀB + BE_z)_ij = Σ_k ez[k][i] B_kj + B_ik ez[k][j]
                let mut s = 0.0;
                for k in 0..m {
                    s += ez[k][i] * bd[k * m + j] + bd[i * m + k] * ez[k][j];
                }
                f[i * big + j] = s;
                f[i * big + j + m] = bd[i * m + j];
                f[(i + m) * big + j] = bd[i * m + j];
            }
        }
        let mut col = svec(&f, big);
        col.extend(svec(&bd, m).iter().map(|x| -x));
        if settings.trace_bound.is_some() {
            col.push((0..m).map(|i| bd[i * m + i]).sum());
        }
        columns.push(col);
    }
    // The t column: F_t = [[I, 0], [0, 0]].
    let mut ft = vec![0.0; big * big];
    for i in 0..m {
        ft[i * big + i] = 1.0;
    }
    let mut tcol = svec(&ft, big);
    tcol.resize(n_rows, 0.0);
    columns.push(tcol);
    columns
}

/// b = [svec(−F0) | svec(−εI) | τ], F0 = [[(γ/δ)I + Q, 0], [0, −I/δ]].
fn constant_vector(
    problem: &LmiProblem,
    settings: &ProposalSettings,
    delta: f64,
    g_over_d: f64,
) -> Vec<f64> {
    let m = 2 * problem.e().rows();
    let big = 2 * m;
    let q = problem.q().to_f64_rows();
    let mut f0 = vec![0.0; big * big];
    for i in 0..m {
        for j in 0..m {
            f0[i * big + j] = -q[i][j];
        }
        f0[i * big + i] -= g_over_d;
        f0[(i + m) * big + i + m] = 1.0 / delta;
    }
    let mut b = svec(&f0, big);
    let mut eps_i = vec![0.0; m * m];
    for i in 0..m {
        eps_i[i * m + i] = -settings.eps;
    }
    b.extend(svec(&eps_i, m));
    if let Some(tau) = settings.trace_bound {
        b.push(tau);
    }
    b
}

/// The dense columns in clarabel's compressed sparse column form (exact zeros dropped).
fn compressed(columns: &[Vec<f64>], n_rows: usize) -> CscMatrix<f64> {
    let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
    for col in columns {
        for (r, &x) in col.iter().enumerate() {
            if x != 0.0 {
                rowval.push(r);
                nzval.push(x);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(n_rows, columns.len(), colptr, rowval, nzval)
}

//! LMI certification for the observer-error Lyapunov function (paper (41)–(42), (54)–(60)) and
//! the tracking-error Lyapunov equation (52) (docs/design.md §3 E4–E5, §6).
//!
//! The matrix inequality of (41), in the corrected Schur form (erratum E4), is
//!
//! ```text
//! [[E_zᵀP + PE_z + (γ/δ)I + Q,  P   ],
//!  [P,                          −I/δ]]  ⪯ 0,     E_z = diag(E, E),  P ≻ 0,
//! ```
//!
//! which (Schur complement, `proofs/lmi.md` §1) is the same as
//! `N := −(E_zᵀP + PE_z + δP² + (γ/δ)I + Q) ⪰ 0`. gtrack certifies the strict version
//! `N ≻ 0, P ≻ 0`, which is what (59)–(60) need.
//!
//! Trust split (docs/design.md §1):
//!
//! * [`propose`] (untrusted): clarabel's PSD cone maximizes a margin t with `N ⪰ tI`;
//! * [`verify`] / [`verify_exact`] (trusted): the candidate P, whose binary64 entries are exact
//!   rationals, is checked by exact LDLᵀ (`gtrack::exact::positive_definite`), or for large
//!   sizes by the interval path [`verify_interval`] (floating Cholesky with Rump's a-priori bound);
//! * [`certify`] ties both together (with a few exactly re-verified inward perturbations when the
//!   solver's P narrowly fails) and [`search_delta`] searches δ;
//! * [`LmiClaim`] is the serializable, solver-independent form for certificates: its
//!   [`LmiClaim::recheck`] re-derives every witness exactly from the stored numbers alone;
//! * [`lyapunov_exact`] / [`certify_lyapunov`] solve (52) exactly and prove P ≻ 0.

mod claim;
mod lyapunov;
mod propose;
mod rump;
mod schur;
mod verify;

pub use claim::{ClaimError, LmiClaim, LmiRefutationClaim, RefutationKind, CLAIM_VERSION};
pub use lyapunov::{certify_lyapunov, lyapunov_exact, LyapunovCertificate};
pub use propose::{propose, Proposal, ProposalSettings, ProposalStatus};
pub use rump::{cholesky_error_bound, rump_positive_definite, IntervalPd};
pub use schur::{infeasibility_matrix, n_enclosure, n_matrix, schur_matrix};
pub use verify::{
    certify, infeasible_for_every_p, search_delta, verify, verify_exact, verify_interval,
    CertifySettings, DeltaSearch, DeltaSearchSettings, DeltaTrial, LmiOutcome, EXACT_MAX_SIZE,
};

use crate::exact::{positive_definite, ExactError, RMat, Rational};
use crate::verdict::Verdict;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The structure imposed on the decision matrix P (size 2n × 2n, n = size of E).
///
/// The structure constrains the *proposal*; the verification accepts any symmetric P but also
/// checks (exactly) that P has the declared structure, so a certificate states what it claims.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum PStructure {
    /// Any symmetric 2n × 2n matrix.
    Full,
    /// diag(P₁, P₂) with P₁, P₂ symmetric n × n (one block per error e̅, e̲).
    BlockDiagonal,
    /// diag(P₁, P₁): the paper's choice in simulation 1 (P₁ symmetric n × n).
    BlockDiagonalShared,
    /// A diagonal matrix (any positive diagonal).
    Diagonal,
}

impl PStructure {
    /// Does the exact matrix `p` (2n × 2n) have this structure? Returns the first offending
    /// entry `(row, col)` otherwise. Symmetry is checked separately.
    pub fn defect(&self, p: &RMat) -> Option<(usize, usize)> {
        let m = p.rows();
        let n = m / 2;
        for i in 0..m {
            for j in 0..p.cols() {
                let same_block = (i < n) == (j < n);
                let must_vanish = match self {
                    PStructure::Full => false,
                    PStructure::BlockDiagonal | PStructure::BlockDiagonalShared => !same_block,
                    PStructure::Diagonal => i != j,
                };
                if must_vanish && p[(i, j)] != 0 {
                    return Some((i, j));
                }
                if *self == PStructure::BlockDiagonalShared
                    && i < n
                    && j < n
                    && p[(i, j)] != p[(i + n, j + n)]
                {
                    return Some((i + n, j + n));
                }
            }
        }
        None
    }

    /// The label used in spec files and certificates.
    pub fn as_str(&self) -> &'static str {
        match self {
            PStructure::Full => "full",
            PStructure::BlockDiagonal => "block_diagonal",
            PStructure::BlockDiagonalShared => "block_diagonal_shared",
            PStructure::Diagonal => "diagonal",
        }
    }
}

/// Which trusted layer decides positive definiteness of P and N.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum VerifyPath {
    /// Exact rational LDLᵀ: decides, and refutes with a witness vector.
    Exact,
    /// Interval enclosure of N and floating Cholesky with Rump's a-priori bound: can certify,
    /// never refutes (a failure is `Inconclusive`).
    Interval,
    /// Exact when the size 2n of P is at most [`EXACT_MAX_SIZE`], interval above (the crossover
    /// measured in `benches/lmi.rs`).
    Auto,
}

impl VerifyPath {
    /// The path actually used for a P of size `m`.
    pub fn resolve(self, m: usize) -> VerifyPath {
        match self {
            VerifyPath::Auto if m <= EXACT_MAX_SIZE => VerifyPath::Exact,
            VerifyPath::Auto => VerifyPath::Interval,
            other => other,
        }
    }
}

/// Errors of the LMI layer (bad inputs; a false LMI is a [`Verdict::Refuted`], not an error).
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum LmiError {
    /// An exact-layer error (shapes, singularity).
    #[error(transparent)]
    Exact(#[from] ExactError),
    /// A matrix has the wrong shape.
    #[error("{what} must be {expected:?}, got {got:?}")]
    Shape {
        /// Which matrix.
        what: &'static str,
        /// Expected (rows, cols).
        expected: (usize, usize),
        /// Actual (rows, cols).
        got: (usize, usize),
    },
    /// A matrix that must be symmetric is not.
    #[error("{what} is not symmetric at ({row}, {col})")]
    NotSymmetric {
        /// Which matrix.
        what: &'static str,
        /// Row of the first asymmetric entry.
        row: usize,
        /// Column.
        col: usize,
    },
    /// δ must be > 0.
    #[error("delta must be > 0, got {delta}")]
    DeltaNotPositive {
        /// The offending δ (exact text).
        delta: String,
    },
    /// γ must be ≥ 0.
    #[error("gamma must be >= 0, got {gamma}")]
    GammaNegative {
        /// The offending γ (exact text).
        gamma: String,
    },
    /// Q must be positive definite for (60) to bound the error.
    #[error("Q is not positive definite: LDL^T pivot {index} is {pivot}")]
    QNotPositiveDefinite {
        /// Index of the first pivot ≤ 0.
        index: usize,
        /// The pivot (exact text).
        pivot: String,
    },
    /// P does not have the declared structure.
    #[error("P does not have structure {structure}: entry ({row}, {col})")]
    StructureMismatch {
        /// The declared structure.
        structure: &'static str,
        /// Row of the offending entry.
        row: usize,
        /// Column.
        col: usize,
    },
    /// A binary64 input is NaN or infinite.
    #[error("{what} has a non-finite entry")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// The untrusted solver could not even be set up.
    #[error("solver setup failed: {0}")]
    Solver(String),
    /// A search range is empty or not positive.
    #[error("bad delta range [{lo}, {hi}]")]
    BadRange {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
}

/// The problem (41) for one axis: E (n × n), δ > 0, γ ≥ 0, Q ≻ 0 (2n × 2n) and the structure
/// of P. Validated once, at construction.
#[derive(Clone, Debug, PartialEq)]
pub struct LmiProblem {
    e: RMat,
    delta: Rational,
    gamma: Rational,
    q: RMat,
    structure: PStructure,
}

impl LmiProblem {
    /// A problem with Q = I (size 2n) and P free ([`PStructure::Full`]).
    ///
    /// Errors: E not square, δ ≤ 0, γ < 0.
    pub fn new(e: RMat, delta: Rational, gamma: Rational) -> Result<Self, LmiError> {
        if !e.is_square() {
            return Err(LmiError::Shape {
                what: "E",
                expected: (e.rows(), e.rows()),
                got: e.shape(),
            });
        }
        check_delta(&delta)?;
        if gamma < 0 {
            return Err(LmiError::GammaNegative {
                gamma: gamma.to_string(),
            });
        }
        let m = 2 * e.rows();
        Ok(LmiProblem {
            e,
            delta,
            gamma,
            q: RMat::identity(m),
            structure: PStructure::Full,
        })
    }

    /// Replaces Q; it must be 2n × 2n, symmetric and positive definite (checked exactly).
    pub fn with_q(mut self, q: RMat) -> Result<Self, LmiError> {
        let m = self.size();
        if q.shape() != (m, m) {
            return Err(LmiError::Shape {
                what: "Q",
                expected: (m, m),
                got: q.shape(),
            });
        }
        if let Some((row, col)) = q.symmetry_defect() {
            return Err(LmiError::NotSymmetric {
                what: "Q",
                row,
                col,
            });
        }
        if let Verdict::Refuted(r) = positive_definite(&q)? {
            return Err(LmiError::QNotPositiveDefinite {
                index: r.index,
                pivot: r.pivot.to_string(),
            });
        }
        self.q = q;
        Ok(self)
    }

    /// Replaces the structure imposed on P.
    pub fn with_structure(mut self, structure: PStructure) -> Self {
        self.structure = structure;
        self
    }

    /// Replaces δ (must be > 0).
    pub fn with_delta(mut self, delta: Rational) -> Result<Self, LmiError> {
        check_delta(&delta)?;
        self.delta = delta;
        Ok(self)
    }

    /// E (n × n).
    pub fn e(&self) -> &RMat {
        &self.e
    }

    /// E_z = diag(E, E) (2n × 2n), the matrix of the stacked error (55).
    pub fn ez(&self) -> RMat {
        RMat::block_diag(&[&self.e, &self.e])
    }

    /// δ.
    pub fn delta(&self) -> &Rational {
        &self.delta
    }

    /// γ_z.
    pub fn gamma(&self) -> &Rational {
        &self.gamma
    }

    /// Q (2n × 2n).
    pub fn q(&self) -> &RMat {
        &self.q
    }

    /// The structure imposed on P.
    pub fn structure(&self) -> PStructure {
        self.structure
    }

    /// The size 2n of P.
    pub fn size(&self) -> usize {
        2 * self.e.rows()
    }

    /// Checks that `p` is a legal candidate: 2n × 2n, symmetric, of the declared structure.
    pub fn check_candidate(&self, p: &RMat) -> Result<(), LmiError> {
        let m = self.size();
        if p.shape() != (m, m) {
            return Err(LmiError::Shape {
                what: "P",
                expected: (m, m),
                got: p.shape(),
            });
        }
        if let Some((row, col)) = p.symmetry_defect() {
            return Err(LmiError::NotSymmetric {
                what: "P",
                row,
                col,
            });
        }
        if let Some((row, col)) = self.structure.defect(p) {
            return Err(LmiError::StructureMismatch {
                structure: self.structure.as_str(),
                row,
                col,
            });
        }
        Ok(())
    }
}

fn check_delta(delta: &Rational) -> Result<(), LmiError> {
    if *delta <= 0 {
        return Err(LmiError::DeltaNotPositive {
            delta: delta.to_string(),
        });
    }
    Ok(())
}

/// The rigorous γ_z of (58) when the error inputs are bounded by constants: for
/// `0 ≤ Π̄ ≤ w` and `0 ≤ Π̲ ≤ w` componentwise (w ≥ 0, docs/design.md §3 E5),
/// `‖Π‖² = ‖Π̄‖² + ‖Π̲‖² ≤ 2‖w‖²`, so (37)–(40) hold with π₁ = π₂ = 0, π₃ = ‖w‖ and
/// (58) holds with `γ_z = 2π₃² = 2·Σ wᵢ²` (exact; derivation in `proofs/lmi.md` §3).
///
/// For the observer of docs/design.md §4, `w = |GB|·w_Δ + |GL|·w_η` with the widths
/// `w_Δ = Δ̄ − Δ̲` and `w_η = η̄ − η̲` (erratum E2 sign split). Negative entries of `w` are
/// not bounds; they are counted by their square all the same (the caller must pass w ≥ 0).
pub fn derived_gamma(w: &[Rational]) -> Rational {
    let sum: Rational = w.iter().map(|x| Rational::from(x.square_ref())).sum();
    sum * Rational::from(2)
}

/// Certificate that (41) holds strictly for a given P: P ≻ 0 and N ≻ 0.
#[derive(Clone, Debug, PartialEq)]
pub struct LmiCertificate {
    /// The certified P (exact; binary64 values when it came from the solver).
    pub p: RMat,
    /// The trusted path that decided.
    pub path: VerifyPath,
    /// Exact path: the LDLᵀ pivots of P (all > 0). Empty for the interval path.
    pub p_pivots: Vec<Rational>,
    /// Exact path: the LDLᵀ pivots of N (all > 0). Empty for the interval path.
    pub n_pivots: Vec<Rational>,
    /// A rigorous lower bound c ≥ 0 with `N − cI ≻ 0`, i.e. λ_min(N) > c (interval path:
    /// λ_min(N) ≥ c > 0). The margin of (60): `V̇ ≤ −eᵀ(Q + cI)e + γ_z/δ`.
    pub margin: Rational,
    /// Exact path: the LDLᵀ pivots of `N − margin·I` (all > 0), the witness of the margin.
    pub margin_pivots: Vec<Rational>,
    /// A rigorous lower bound on λ_min(P) (> 0 on the interval path; 0 on the exact path, where
    /// the pivots prove P ≻ 0).
    pub p_margin: Rational,
}

impl LmiCertificate {
    /// An exact-path certificate: P, the LDLᵀ pivots of P, of N and of N − cI, and c.
    pub(crate) fn exact(
        p: RMat,
        p_pivots: Vec<Rational>,
        n_pivots: Vec<Rational>,
        (margin, margin_pivots): (Rational, Vec<Rational>),
    ) -> Self {
        LmiCertificate {
            p,
            path: VerifyPath::Exact,
            p_pivots,
            n_pivots,
            margin,
            margin_pivots,
            p_margin: Rational::new(),
        }
    }

    /// The smallest LDLᵀ pivot of N (exact path), `None` on the interval path.
    pub fn min_pivot_n(&self) -> Option<&Rational> {
        self.n_pivots.iter().min()
    }

    /// The smallest LDLᵀ pivot of P (exact path), `None` on the interval path.
    pub fn min_pivot_p(&self) -> Option<&Rational> {
        self.p_pivots.iter().min()
    }
}

/// Why (41) is false: for the given P, or for every P.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum LmiRefutation {
    /// `xᵀPx = value ≤ 0`: P is not positive definite.
    PNotPositiveDefinite {
        /// The vector x (exact).
        witness: Vec<Rational>,
        /// xᵀPx (≤ 0).
        value: Rational,
    },
    /// `xᵀNx = value ≤ 0`: the Schur form (41) is not strictly negative for this P.
    NNotPositiveDefinite {
        /// The vector x (exact).
        witness: Vec<Rational>,
        /// xᵀNx (≤ 0).
        value: Rational,
    },
    /// `xᵀ(E_zᵀE_z − γI − δQ)x = value ≤ 0`: then `xᵀNx ≤ 0` for **every** symmetric P
    /// (`N = (E_zᵀE_z − γI − δQ)/δ − δ(P + E_z/δ)ᵀ(P + E_z/δ)`, `proofs/lmi.md` §2), so (41) is
    /// infeasible at this δ. When also `xᵀ(E_zᵀE_z − γI)x ≤ 0`, it is infeasible for every δ > 0.
    InfeasibleForEveryP {
        /// The vector x (exact).
        witness: Vec<Rational>,
        /// xᵀ(E_zᵀE_z − γI − δQ)x (≤ 0).
        value: Rational,
        /// `true` when xᵀ(E_zᵀE_z − γI)x ≤ 0: infeasible for every δ > 0 as well.
        every_delta: bool,
    },
}

/// M − cI, exactly (the matrix whose positive definiteness proves λ_min(M) > c).
pub(crate) fn shifted_by(m: &RMat, c: &Rational) -> RMat {
    let mut shifted = m.clone();
    for i in 0..m.rows() {
        shifted[(i, i)] -= c;
    }
    shifted
}

//! The serializable LMI claim of a certificate (docs/design.md §6): inputs and witnesses as exact
//! `p/q` strings, re-checked exactly by [`LmiClaim::recheck`] from those strings alone; and the
//! serializable refutation [`LmiRefutationClaim`] (δ and the exact witness vector x), re-checked
//! by [`LmiRefutationClaim::recheck`].

use super::schur::{infeasibility_matrix, n_matrix};
use super::verify::verify_exact;
use super::{
    shifted_by, LmiCertificate, LmiError, LmiProblem, LmiRefutation, PStructure, VerifyPath,
};
use crate::exact::{
    parse_rational, positive_definite, quadratic_form, rational_to_string, ParseError, RMat,
    Rational,
};
use crate::verdict::Verdict;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Version of the [`LmiClaim`] layout.
pub const CLAIM_VERSION: u32 = 1;

/// Why a stored claim was rejected (as opposed to a well-formed claim whose LMI is false, which
/// is a [`Verdict::Refuted`]).
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum ClaimError {
    /// A number failed to parse.
    #[error("field {field}: {source}")]
    Parse {
        /// Which field (e.g. `p[1][1]`).
        field: String,
        /// The parse error.
        source: ParseError,
    },
    /// The stored inputs do not form a valid problem (shape, δ ≤ 0, Q not ≻ 0, P structure…).
    #[error("invalid LMI inputs: {0}")]
    Invalid(#[from] LmiError),
    /// A stored witness differs from the value recomputed exactly from the inputs.
    #[error("witness {field}[{index}] is {stored}, recomputed {recomputed}")]
    WitnessMismatch {
        /// Which witness list.
        field: &'static str,
        /// Index in the list (or the list length when lengths differ).
        index: usize,
        /// The stored value.
        stored: String,
        /// The recomputed value.
        recomputed: String,
    },
    /// The stored margin c is negative or N − cI is not positive definite.
    #[error("margin {margin} is not proved: {why}")]
    MarginNotProved {
        /// The stored margin.
        margin: String,
        /// What failed.
        why: String,
    },
    /// Only exact-path certificates can be stored (the interval path has no pivots).
    #[error("only exact-path certificates can be stored as claims")]
    NotExact,
    /// Unknown layout version.
    #[error("unsupported claim version {0}")]
    UnsupportedVersion(u32),
    /// A stored refutation does not refute: x = 0, a wrong length, a stored value or flag that
    /// differs from the recomputed one, or xᵀMx > 0.
    #[error("not a refutation: {0}")]
    NotARefutation(String),
}

/// The LMI (41) claim as stored in a certificate: inputs (E, δ, γ, Q, structure) and witnesses
/// (P, the LDLᵀ pivots of P, of N and of N − cI, the margin c), all exact text.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LmiClaim {
    /// Layout version ([`CLAIM_VERSION`]).
    pub version: u32,
    /// E (n × n); E_z = diag(E, E).
    pub e: Vec<Vec<String>>,
    /// δ > 0.
    pub delta: String,
    /// γ_z ≥ 0.
    pub gamma: String,
    /// Q (2n × 2n, symmetric, ≻ 0).
    pub q: Vec<Vec<String>>,
    /// The structure of P.
    pub structure: PStructure,
    /// The witness P (2n × 2n).
    pub p: Vec<Vec<String>>,
    /// LDLᵀ pivots of P (all > 0).
    pub p_pivots: Vec<String>,
    /// LDLᵀ pivots of N = −(E_zᵀP + PE_z + δP² + (γ/δ)I + Q) (all > 0).
    pub n_pivots: Vec<String>,
    /// The margin c ≥ 0: N − cI ≻ 0, so λ_min(N) > c.
    pub margin: String,
    /// LDLᵀ pivots of N − cI (all > 0).
    pub margin_pivots: Vec<String>,
}

fn strings(v: &[Rational]) -> Vec<String> {
    v.iter().map(rational_to_string).collect()
}

fn parse(field: impl Fn() -> String, s: &str) -> Result<Rational, ClaimError> {
    parse_rational(s).map_err(|source| ClaimError::Parse {
        field: field(),
        source,
    })
}

fn parse_mat(name: &str, rows: &[Vec<String>]) -> Result<RMat, ClaimError> {
    let mut out = Vec::with_capacity(rows.len());
    for (i, r) in rows.iter().enumerate() {
        let mut row = Vec::with_capacity(r.len());
        for (j, s) in r.iter().enumerate() {
            row.push(parse(|| format!("{name}[{i}][{j}]"), s)?);
        }
        out.push(row);
    }
    RMat::from_rows(out).map_err(|e| ClaimError::Invalid(LmiError::Exact(e)))
}

fn parse_list(name: &str, v: &[String]) -> Result<Vec<Rational>, ClaimError> {
    v.iter()
        .enumerate()
        .map(|(i, s)| parse(|| format!("{name}[{i}]"), s))
        .collect()
}

/// The LDLᵀ pivots of `m` when it is positive definite, required to equal the `stored` ones
/// (field name, stored text); otherwise the verdict to return: refuted by `refute(x, xᵀ m x)`
/// for the exact witness x, or inconclusive.
fn pd_pivots(
    m: &RMat,
    refute: fn(Vec<Rational>, Rational) -> LmiRefutation,
    (field, stored): (&'static str, &[String]),
) -> Result<Result<Vec<Rational>, Verdict<LmiCertificate, LmiRefutation>>, ClaimError> {
    match positive_definite(m).map_err(LmiError::from)? {
        Verdict::Certified(c) => {
            compare(field, &parse_list(field, stored)?, &c.pivots)?;
            Ok(Ok(c.pivots))
        }
        Verdict::Refuted(r) => {
            let value = quadratic_form(m, &r.witness).map_err(LmiError::from)?;
            Ok(Err(Verdict::Refuted(refute(r.witness, value))))
        }
        Verdict::Inconclusive { reason } => Ok(Err(Verdict::Inconclusive { reason })),
    }
}

fn compare(field: &'static str, stored: &[Rational], got: &[Rational]) -> Result<(), ClaimError> {
    if stored.len() != got.len() {
        return Err(ClaimError::WitnessMismatch {
            field,
            index: stored.len(),
            stored: format!("{} entries", stored.len()),
            recomputed: format!("{} entries", got.len()),
        });
    }
    for (index, (s, g)) in stored.iter().zip(got).enumerate() {
        if s != g {
            return Err(ClaimError::WitnessMismatch {
                field,
                index,
                stored: rational_to_string(s),
                recomputed: rational_to_string(g),
            });
        }
    }
    Ok(())
}

impl LmiClaim {
    /// The claim for an exact-path certificate of `problem`.
    pub fn from_certificate(
        problem: &LmiProblem,
        cert: &LmiCertificate,
    ) -> Result<Self, ClaimError> {
        if cert.path != VerifyPath::Exact {
            return Err(ClaimError::NotExact);
        }
        Ok(LmiClaim {
            version: CLAIM_VERSION,
            e: problem.e().to_strings(),
            delta: rational_to_string(problem.delta()),
            gamma: rational_to_string(problem.gamma()),
            q: problem.q().to_strings(),
            structure: problem.structure(),
            p: cert.p.to_strings(),
            p_pivots: strings(&cert.p_pivots),
            n_pivots: strings(&cert.n_pivots),
            margin: rational_to_string(&cert.margin),
            margin_pivots: strings(&cert.margin_pivots),
        })
    }

    /// Verifies `p` for `problem` exactly and returns the claim when certified (the verdict
    /// otherwise).
    pub fn certify(
        problem: &LmiProblem,
        p: &RMat,
    ) -> Result<Result<Self, Verdict<LmiCertificate, LmiRefutation>>, ClaimError> {
        match verify_exact(problem, p)? {
            Verdict::Certified(c) => Ok(Ok(Self::from_certificate(problem, &c)?)),
            other => Ok(Err(other)),
        }
    }

    /// The problem stored in the claim (validated).
    pub fn problem(&self) -> Result<LmiProblem, ClaimError> {
        let e = parse_mat("e", &self.e)?;
        let delta = parse(|| "delta".into(), &self.delta)?;
        let gamma = parse(|| "gamma".into(), &self.gamma)?;
        let q = parse_mat("q", &self.q)?;
        Ok(LmiProblem::new(e, delta, gamma)?
            .with_q(q)?
            .with_structure(self.structure))
    }

    /// Re-verifies the claim from its stored numbers alone, exactly, with no solver and no
    /// floating point: parses every number, rebuilds N, recomputes the LDLᵀ pivots of P, N and
    /// N − cI and requires each to equal the stored witness.
    ///
    /// * `Ok(Certified)`: P ≻ 0, N ≻ 0 and N − cI ≻ 0 are proved and every witness matches;
    /// * `Ok(Refuted)`: the stored P violates the LMI (with the exact witness vector);
    /// * `Err`: malformed, invalid inputs, or a witness that does not match (tampering).
    pub fn recheck(&self) -> Result<Verdict<LmiCertificate, LmiRefutation>, ClaimError> {
        if self.version != CLAIM_VERSION {
            return Err(ClaimError::UnsupportedVersion(self.version));
        }
        let problem = self.problem()?;
        let p = parse_mat("p", &self.p)?;
        problem.check_candidate(&p)?;
        let refute_p = |witness, value| LmiRefutation::PNotPositiveDefinite { witness, value };
        let p_pivots = match pd_pivots(&p, refute_p, ("p_pivots", &self.p_pivots))? {
            Ok(pivots) => pivots,
            Err(verdict) => return Ok(verdict),
        };
        let n = n_matrix(&problem, &p)?;
        let refute_n = |witness, value| LmiRefutation::NNotPositiveDefinite { witness, value };
        let n_pivots = match pd_pivots(&n, refute_n, ("n_pivots", &self.n_pivots))? {
            Ok(pivots) => pivots,
            Err(verdict) => return Ok(verdict),
        };
        let margin = self.recheck_margin(&n)?;
        Ok(Verdict::Certified(LmiCertificate::exact(
            p, p_pivots, n_pivots, margin,
        )))
    }

    /// The stored margin c ≥ 0 with N − cI ≻ 0 re-proved, and the pivots of N − cI (which must
    /// equal the stored ones).
    fn recheck_margin(&self, n: &RMat) -> Result<(Rational, Vec<Rational>), ClaimError> {
        let margin = parse(|| "margin".into(), &self.margin)?;
        if margin < 0 {
            return Err(ClaimError::MarginNotProved {
                margin: self.margin.clone(),
                why: "negative".into(),
            });
        }
        let margin_pivots =
            match positive_definite(&shifted_by(n, &margin)).map_err(LmiError::from)? {
                Verdict::Certified(c) => c.pivots,
                Verdict::Refuted(r) => {
                    return Err(ClaimError::MarginNotProved {
                        margin: self.margin.clone(),
                        why: format!("LDL^T pivot {} of N - cI is {}", r.index, r.pivot),
                    })
                }
                Verdict::Inconclusive { reason } => {
                    return Err(ClaimError::MarginNotProved {
                        margin: self.margin.clone(),
                        why: reason,
                    })
                }
            };
        compare(
            "margin_pivots",
            &parse_list("margin_pivots", &self.margin_pivots)?,
            &margin_pivots,
        )?;
        Ok((margin, margin_pivots))
    }
}

/// Which matrix a stored refutation of (41) proves not positive definite.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum RefutationKind {
    /// P itself: xᵀPx ≤ 0 ([`LmiRefutation::PNotPositiveDefinite`]).
    PNotPositiveDefinite,
    /// N for the given P: xᵀNx ≤ 0 ([`LmiRefutation::NNotPositiveDefinite`]).
    NNotPositiveDefinite,
    /// E_zᵀE_z − γI − δQ: (41) is infeasible for every P at δ
    /// ([`LmiRefutation::InfeasibleForEveryP`]).
    InfeasibleForEveryP,
}

/// A refutation of (41) as stored in a certificate: the δ it is made at and the exact witness
/// vector x with its value xᵀMx ≤ 0. The problem (E, γ, Q, structure) and, for the first two
/// kinds, the refuted P are not stored here: they are the certificate's inputs and witnesses,
/// which [`LmiRefutationClaim::recheck`] is given.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LmiRefutationClaim {
    /// Which matrix is refuted.
    pub kind: RefutationKind,
    /// δ > 0 of the refutation (exact).
    pub delta: String,
    /// The witness vector x ≠ 0 (exact, 2n entries).
    pub x: Vec<String>,
    /// xᵀMx ≤ 0 (exact).
    pub value: String,
    /// For [`RefutationKind::InfeasibleForEveryP`]: xᵀ(E_zᵀE_z − γI)x ≤ 0, so (41) is infeasible
    /// for every δ > 0 as well; `false` for the other kinds.
    pub every_delta: bool,
}

impl LmiRefutationClaim {
    /// The stored form of `r`, a refutation of `problem` (at its δ).
    pub fn new(problem: &LmiProblem, r: &LmiRefutation) -> Self {
        let (kind, x, value, every_delta) = match r {
            LmiRefutation::PNotPositiveDefinite { witness, value } => {
                (RefutationKind::PNotPositiveDefinite, witness, value, false)
            }
            LmiRefutation::NNotPositiveDefinite { witness, value } => {
                (RefutationKind::NNotPositiveDefinite, witness, value, false)
            }
            LmiRefutation::InfeasibleForEveryP {
                witness,
                value,
                every_delta,
            } => (
                RefutationKind::InfeasibleForEveryP,
                witness,
                value,
                *every_delta,
            ),
        };
        LmiRefutationClaim {
            kind,
            delta: rational_to_string(problem.delta()),
            x: strings(x),
            value: rational_to_string(value),
            every_delta,
        }
    }

    /// Re-checks the refutation exactly against `problem` (its δ replaced by the stored one) and
    /// the refuted `p` (required for the first two kinds): recomputes M (P, N, or
    /// E_zᵀE_z − γI − δQ), requires x ≠ 0, xᵀMx = the stored value ≤ 0 and the stored
    /// every-δ flag. xᵀMx ≤ 0 for some x ≠ 0 proves M is not positive definite, and for the
    /// third kind that N ⊁ 0 for every P (`proofs/lmi.md` §2). Returns the problem at the stored
    /// δ and the refutation.
    pub fn recheck(
        &self,
        problem: &LmiProblem,
        p: Option<&RMat>,
    ) -> Result<(LmiProblem, LmiRefutation), ClaimError> {
        let delta = parse(|| "delta".into(), &self.delta)?;
        let problem = problem.clone().with_delta(delta)?;
        let x = parse_list("x", &self.x)?;
        let value = parse(|| "value".into(), &self.value)?;
        let not = |why: String| ClaimError::NotARefutation(why);
        if x.len() != problem.size() || x.iter().all(|v| *v == 0) {
            return Err(not(format!(
                "x must be a non-zero vector of {} entries",
                problem.size()
            )));
        }
        let m = match (self.kind, p) {
            (RefutationKind::PNotPositiveDefinite, Some(p)) => {
                problem.check_candidate(p)?;
                p.clone()
            }
            (RefutationKind::NNotPositiveDefinite, Some(p)) => {
                problem.check_candidate(p)?;
                n_matrix(&problem, p)?
            }
            (RefutationKind::InfeasibleForEveryP, _) => infeasibility_matrix(&problem)?,
            (_, None) => return Err(not("a refutation of a given P without a P".into())),
        };
        let got = quadratic_form(&m, &x).map_err(LmiError::from)?;
        if got != value || got > 0 {
            return Err(not(format!(
                "xᵀMx = {} (stored {}) must equal the stored value and be ≤ 0",
                rational_to_string(&got),
                self.value
            )));
        }
        let every_delta = match self.kind {
            RefutationKind::InfeasibleForEveryP => {
                let s0 = m
                    .add(&problem.q().scale(problem.delta()))
                    .map_err(LmiError::from)?;
                quadratic_form(&s0, &x).map_err(LmiError::from)? <= 0
            }
            _ => false,
        };
        if every_delta != self.every_delta {
            return Err(not(format!(
                "every_delta is {every_delta}, stored {}",
                self.every_delta
            )));
        }
        let refutation = match self.kind {
            RefutationKind::PNotPositiveDefinite => {
                LmiRefutation::PNotPositiveDefinite { witness: x, value }
            }
            RefutationKind::NNotPositiveDefinite => {
                LmiRefutation::NNotPositiveDefinite { witness: x, value }
            }
            RefutationKind::InfeasibleForEveryP => LmiRefutation::InfeasibleForEveryP {
                witness: x,
                value,
                every_delta,
            },
        };
        Ok((problem, refutation))
    }
}

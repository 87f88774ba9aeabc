//! The LMI (41)–(42) claims of an observer certificate (docs/design.md §3 E4–E5, §6).
//!
//! For the certified E (both axes of the paper share it, so (41) and (42) are the same LMI),
//! the `[lmi]` table of the spec asks for: a δ (or a search), a γ (given, or derived from the
//! bounds), Q, the structure of P and optionally a user-supplied P. clarabel proposes P when
//! none is given; the exact layer decides. The γ derived from the bounds is
//! γ_z = 2‖c‖², c = |GB|w_Δ + |GL|w_η (`proofs/lmi.md`): it is always evaluated too, and its
//! verdict is reported beside the requested one (E5).

use super::design::{no_witness_text, Claim, ClaimDetail, ClaimName};
use super::spec::{GammaChoice, LmiSection};
use crate::exact::{rational_to_decimal, RMat, Rational};
use crate::lmi::{
    certify, derived_gamma, infeasible_for_every_p, search_delta, verify_exact, CertifySettings,
    ClaimError, DeltaSearch, DeltaSearchSettings, LmiCertificate, LmiClaim, LmiError, LmiProblem,
    LmiRefutation, VerifyPath,
};
use crate::verdict::{Verdict, VerdictLabel};
use std::fmt;

/// The LMI outcome stored in a certificate: the claim (exact witnesses) when certified.
#[derive(Clone, Debug, PartialEq)]
pub struct LmiRecord {
    /// The claim line of the summary.
    pub claim: Claim,
    /// γ used (given or derived), exact.
    pub gamma: Rational,
    /// The exact claim, re-checkable without a solver, when certified.
    pub witness: Option<LmiClaim>,
}

/// What deciding (41) for one γ gave.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum LmiDecision {
    /// (41) holds for `problem` (with the δ that was given or found).
    Certified {
        /// The problem decided, with its δ.
        problem: Box<LmiProblem>,
        /// The exact (or interval) certificate.
        certificate: Box<LmiCertificate>,
    },
    /// (41) is false for `problem` (for the given P, or for every P at its δ).
    Refuted {
        /// The problem refuted, with the δ of the refutation.
        problem: Box<LmiProblem>,
        /// The exact refutation (with its witness vector x).
        refutation: LmiRefutation,
    },
    /// Not decided; the reason says why.
    Inconclusive {
        /// Why.
        reason: String,
    },
}

impl LmiDecision {
    fn inconclusive(err: impl fmt::Display) -> Self {
        LmiDecision::Inconclusive {
            reason: err.to_string(),
        }
    }

    /// The decision of a verdict on `problem`.
    fn of_verdict(v: Verdict<LmiCertificate, LmiRefutation>, problem: LmiProblem) -> Self {
        match v {
            Verdict::Certified(certificate) => LmiDecision::Certified {
                problem: Box::new(problem),
                certificate: Box::new(certificate),
            },
            Verdict::Refuted(refutation) => LmiDecision::Refuted {
                problem: Box::new(problem),
                refutation,
            },
            Verdict::Inconclusive { reason } => LmiDecision::Inconclusive { reason },
        }
    }

    /// The verdict's kind.
    pub fn label(&self) -> VerdictLabel {
        match self {
            LmiDecision::Certified { .. } => VerdictLabel::Certified,
            LmiDecision::Refuted { .. } => VerdictLabel::Refuted,
            LmiDecision::Inconclusive { .. } => VerdictLabel::Inconclusive,
        }
    }
}

/// The γ_z derived from the bounds and its decision, reported beside a given γ (E5).
#[derive(Clone, Debug, PartialEq)]
pub struct DerivedGammaNote {
    /// γ_z = 2‖|GB|w_Δ + |GL|w_η‖².
    pub gamma: Rational,
    /// (41) decided with it (P searched, never the given one).
    pub decision: LmiDecision,
}

/// The data of the `lmi` claim: the requested γ and its decision, the derived-γ note, and why
/// a certified decision could not be stored as an exact claim (then it is not reported as
/// certified).
#[derive(Clone, Debug, PartialEq)]
pub struct LmiDetail {
    /// The γ decided (given or derived).
    pub gamma: Rational,
    /// Its decision.
    pub decision: LmiDecision,
    /// When γ is given: the derived γ_z and its decision.
    pub derived: Option<DerivedGammaNote>,
    /// Why a certified decision has no exact, re-checkable claim.
    pub not_storable: Option<ClaimError>,
}

impl LmiDetail {
    /// The claim's verdict: a certified decision without an exact, re-checkable claim is not
    /// reported as certified.
    pub fn verdict(&self) -> VerdictLabel {
        match (&self.decision, &self.not_storable) {
            (LmiDecision::Certified { .. }, Some(_)) => VerdictLabel::Inconclusive,
            (d, _) => d.label(),
        }
    }
}

fn dec(q: &Rational, digits: u32) -> String {
    rational_to_decimal(q, digits)
}

impl LmiDetail {
    /// The detail as a certificate states it (`ClaimDetail::certificate_text`): a decision
    /// without a stored exact witness (inconclusive, or certified on the interval path) is
    /// written as [`no_witness_text`], without the solver's reason.
    pub fn certificate_text(&self) -> String {
        struct Text<'a>(&'a LmiDetail);
        impl fmt::Display for Text<'_> {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                self.0.render(f, true)
            }
        }
        Text(self).to_string()
    }

    /// The text; `certificate` leaves out what no checker can re-derive.
    fn render(&self, f: &mut fmt::Formatter<'_>, certificate: bool) -> fmt::Result {
        let gamma = dec(&self.gamma, 8);
        let no_witness = || no_witness_text(ClaimName::Lmi);
        match &self.decision {
            LmiDecision::Certified { .. } if certificate && self.not_storable.is_some() => {
                write!(f, "γ = {gamma}: {}", no_witness())?
            }
            LmiDecision::Certified {
                problem,
                certificate,
            } => write!(
                f,
                "(41) in Schur form holds exactly with γ = {gamma}, δ = {}: P ≻ 0 (min pivot {}), \
                 N − cI ≻ 0 with margin c = {}",
                dec(problem.delta(), 8),
                // The interval path has no pivots (and its claim is not stored: inconclusive).
                match certificate.min_pivot_p() {
                    Some(q) => dec(q, 6),
                    None => String::new(),
                },
                dec(&certificate.margin, 6)
            )?,
            LmiDecision::Refuted {
                problem,
                refutation,
            } => write!(f, "γ = {gamma}: {}", RefutationText(problem, refutation))?,
            LmiDecision::Inconclusive { .. } if certificate => {
                write!(f, "γ = {gamma}: {}", no_witness())?
            }
            LmiDecision::Inconclusive { reason } => {
                write!(f, "γ = {gamma}: not certified: {reason}")?
            }
        }
        if let Some(note) = &self.derived {
            write!(
                f,
                "; with γ_z derived from the bounds (2‖|GB|w_Δ + |GL|w_η‖² = {}): ",
                dec(&note.gamma, 8)
            )?;
            match &note.decision {
                LmiDecision::Certified { certificate: c, .. }
                    if !certificate || c.path == VerifyPath::Exact =>
                {
                    f.write_str("certified")?
                }
                LmiDecision::Refuted {
                    problem,
                    refutation,
                } => write!(f, "refuted — {}", RefutationText(problem, refutation))?,
                LmiDecision::Inconclusive { reason } if !certificate => {
                    write!(f, "inconclusive — {reason}")?
                }
                _ => write!(f, "inconclusive — {}", no_witness())?,
            }
        }
        Ok(())
    }
}

impl fmt::Display for LmiDetail {
    /// The full text, with the solver's reasons (what `gtrack certify` prints).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.render(f, false)
    }
}

/// `[a, b, …]` of 6-digit decimals.
fn dec_vec(v: &[Rational]) -> String {
    let s: Vec<String> = v.iter().map(|q| dec(q, 6)).collect();
    format!("[{}]", s.join(", "))
}

/// The human-readable text of a refutation of (41) for its problem (δ named, witness x shown).
struct RefutationText<'a>(&'a LmiProblem, &'a LmiRefutation);

impl fmt::Display for RefutationText<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let delta = dec(self.0.delta(), 8);
        match self.1 {
            LmiRefutation::PNotPositiveDefinite { witness, value } => write!(
                f,
                "P is not positive definite: x = {} gives xᵀPx = {} ≤ 0",
                dec_vec(witness),
                dec(value, 6)
            ),
            LmiRefutation::NNotPositiveDefinite { witness, value } => write!(
                f,
                "the LMI fails for this P at δ = {delta}: x = {} gives xᵀNx = {} ≤ 0",
                dec_vec(witness),
                dec(value, 6)
            ),
            LmiRefutation::InfeasibleForEveryP {
                witness,
                value,
                every_delta,
            } => write!(
                f,
                "infeasible for every P{}: at δ = {delta}, x = {} gives \
                 xᵀ(E_zᵀE_z − γI − δQ)x = {} ≤ 0{}",
                if *every_delta {
                    " and every δ > 0"
                } else {
                    ""
                },
                dec_vec(witness),
                dec(value, 6),
                if *every_delta {
                    " (and xᵀ(E_zᵀE_z − γI)x ≤ 0)"
                } else {
                    ""
                }
            ),
        }
    }
}

/// The problem (41) the spec's `[lmi]` table asks for with `gamma`: E, δ (the given one; 1 as
/// the starting problem of the δ search when none is given), Q (default I) and the structure.
pub fn lmi_problem(e: &RMat, sec: &LmiSection, gamma: &Rational) -> Result<LmiProblem, LmiError> {
    let delta = match &sec.delta {
        Some(d) => d.clone(),
        None => Rational::from(1),
    };
    let base = LmiProblem::new(e.clone(), delta, gamma.clone())?;
    let base = match &sec.q {
        Some(q) => base.with_q(q.clone())?,
        None => base,
    };
    Ok(base.with_structure(sec.structure.p_structure()))
}

/// Decides (41) for one γ. With a given P it is verified exactly; otherwise clarabel proposes
/// (with δ searched when not given) and the exact layer verifies.
fn decide(e: &RMat, sec: &LmiSection, gamma: &Rational) -> LmiDecision {
    let base = match lmi_problem(e, sec, gamma) {
        Ok(p) => p,
        Err(err) => return LmiDecision::inconclusive(err),
    };
    if let Some(p) = &sec.p {
        return match verify_exact(&base, p) {
            Ok(v) => LmiDecision::of_verdict(v, base),
            Err(err) => LmiDecision::inconclusive(err),
        };
    }
    if sec.delta.is_some() {
        return decide_at_delta(base);
    }
    let settings = DeltaSearchSettings::default();
    if let Some(refuted) = every_delta_refutation(&base) {
        return refuted;
    }
    match search_delta(&base, &settings) {
        Ok(s) => of_search(s, &base, settings.lo),
        Err(err) => LmiDecision::inconclusive(err),
    }
}

/// δ of the every-δ test before a δ search: 10⁻³, the lower end of the default search range.
fn every_delta_test_delta() -> Rational {
    Rational::from((1, 1000))
}

/// The exact every-P, every-δ refutation of (41) at δ = 10⁻³ (no solver), when it exists.
fn every_delta_refutation(base: &LmiProblem) -> Option<LmiDecision> {
    let problem = base.clone().with_delta(every_delta_test_delta()).ok()?;
    match infeasible_for_every_p(&problem) {
        Ok(Some(
            refutation @ LmiRefutation::InfeasibleForEveryP {
                every_delta: true, ..
            },
        )) => Some(LmiDecision::Refuted {
            problem: Box::new(problem),
            refutation,
        }),
        _ => None,
    }
}

/// The solver proposes P at the given δ; an undecided answer is refuted when (41) is
/// infeasible for every P.
fn decide_at_delta(base: LmiProblem) -> LmiDecision {
    match certify(&base, &CertifySettings::default()) {
        Ok(out) => match out.verdict {
            Verdict::Inconclusive { reason } => match infeasible_for_every_p(&base) {
                Ok(Some(refutation)) => LmiDecision::Refuted {
                    problem: Box::new(base),
                    refutation,
                },
                // No every-P refutation (or it could not be computed): the solver's reason stands.
                _ => LmiDecision::Inconclusive { reason },
            },
            other => LmiDecision::of_verdict(other, base),
        },
        Err(err) => LmiDecision::inconclusive(err),
    }
}

/// The decision of a δ search: certified with the winning δ's problem; a refutation (the
/// search's every-δ test) with the problem at the search's lower end `lo`.
fn of_search(s: DeltaSearch, base: &LmiProblem, lo: f64) -> LmiDecision {
    match (s.verdict, s.best_problem) {
        (Verdict::Certified(certificate), Some(problem)) => {
            LmiDecision::of_verdict(Verdict::Certified(certificate), problem)
        }
        (Verdict::Certified(_), None) => LmiDecision::Inconclusive {
            reason: "the δ search certified without naming its δ".into(),
        },
        (Verdict::Refuted(refutation), _) => {
            let at_lo = Rational::from_f64(lo).map(|d| base.clone().with_delta(d));
            match at_lo {
                Some(Ok(problem)) => LmiDecision::Refuted {
                    problem: Box::new(problem),
                    refutation,
                },
                _ => LmiDecision::Inconclusive {
                    reason: "the δ search refuted at a δ that is not a problem".into(),
                },
            }
        }
        (Verdict::Inconclusive { reason }, _) => LmiDecision::Inconclusive { reason },
    }
}

/// The claim `lmi` (the spec's γ) and, when γ is given, the derived-γ verdict folded into its
/// detail (reported honestly but not a requested claim).
pub fn lmi_record(e: &RMat, sec: &LmiSection, width_input: &[Rational]) -> LmiRecord {
    let derived = derived_gamma(width_input);
    let gamma = match &sec.gamma {
        GammaChoice::Given(g) => g.clone(),
        GammaChoice::Derived => derived.clone(),
    };
    let decision = decide(e, sec, &gamma);
    let derived = match sec.gamma {
        GammaChoice::Given(_) => {
            let mut with_derived = sec.clone();
            with_derived.p = None;
            Some(DerivedGammaNote {
                decision: decide(e, &with_derived, &derived),
                gamma: derived,
            })
        }
        GammaChoice::Derived => None,
    };
    let (witness, not_storable) = match &decision {
        LmiDecision::Certified {
            problem,
            certificate,
        } => match LmiClaim::from_certificate(problem, certificate) {
            Ok(w) => (Some(w), None),
            Err(why) => (None, Some(why)),
        },
        _ => (None, None),
    };
    let detail = LmiDetail {
        gamma: gamma.clone(),
        decision,
        derived,
        not_storable,
    };
    LmiRecord {
        claim: Claim::new(ClaimDetail::Lmi(Box::new(detail))),
        gamma,
        witness,
    }
}

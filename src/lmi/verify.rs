//! The **trusted** decision on a candidate P, and the propose → verify loop (docs/design.md §6).
//!
//! Floating point appears here only to *choose* numbers (a margin to try, a perturbation of the
//! solver's P, the next δ); every number reported as certified is then proved in the exact layer
//! (LDLᵀ over the rationals) or in the interval layer (outward rounding with Rump's bound).

use super::propose::{propose, Proposal, ProposalSettings, ProposalStatus};
use super::rump::rump_positive_definite;
use super::schur::{infeasibility_matrix, n_enclosure, n_matrix};
use super::{shifted_by, LmiCertificate, LmiError, LmiProblem, LmiRefutation, VerifyPath};
use crate::exact::{positive_definite, quadratic_form, RMat, Rational};
use crate::interval::IMat;
use crate::verdict::{Verdict, VerdictLabel};
use nalgebra::DMatrix;

/// Largest size 2n of P for which [`VerifyPath::Auto`] uses the exact path (measured in
/// `benches/lmi.rs`: see `proofs/lmi.md` §5 for the numbers behind the choice).
pub const EXACT_MAX_SIZE: usize = 16;

/// The largest dyadic number with `bits` significant bits that is ≤ x (x > 0 finite), else 0.
fn dyadic_floor(x: f64, bits: i32) -> f64 {
    if x.is_nan() || x <= 0.0 || !x.is_finite() {
        return 0.0;
    }
    let step = 2f64.powi(x.log2().floor() as i32 - bits);
    (x / step).floor() * step
}

/// Untrusted estimate of λ_min of a symmetric exact matrix.
fn lambda_min_estimate(a: &RMat) -> f64 {
    let m = a.rows();
    let data: Vec<f64> = a.as_slice().iter().map(Rational::to_f64).collect();
    DMatrix::from_row_slice(m, m, &data)
        .symmetric_eigenvalues()
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min)
}

/// Finds c ≥ 0 with `N − cI ≻ 0` proved by exact LDLᵀ (N ≻ 0 given, with its pivots), trying a
/// few dyadic values below a floating estimate of λ_min(N). Returns c and the pivots of N − cI.
fn exact_margin(n: &RMat, n_pivots: &[Rational]) -> Result<(Rational, Vec<Rational>), LmiError> {
    let est = lambda_min_estimate(n);
    for factor in [0.99, 0.5, 0.1] {
        let c = dyadic_floor(factor * est, 16);
        if c <= 0.0 {
            break;
        }
        // c > 0 and finite here (dyadic_floor returns 0 otherwise), so it is a rational.
        let Some(c) = Rational::from_f64(c) else {
            break;
        };
        if let Verdict::Certified(pd) = positive_definite(&shifted_by(n, &c))? {
            return Ok((c, pd.pivots));
        }
    }
    Ok((Rational::new(), n_pivots.to_vec()))
}

/// Decides (41) for the given P exactly: P ≻ 0 and N ≻ 0 by exact LDLᵀ.
///
/// * `Certified`: every pivot of P and of N is > 0 (so both are positive definite, Sylvester),
///   with a rational margin c ≥ 0 such that `N − cI ≻ 0` (its pivots included);
/// * `Refuted`: a vector x with `xᵀPx ≤ 0` or `xᵀNx ≤ 0` (exact values), so the strict LMI is
///   false for this P.
///
/// Errors: P not 2n × 2n, not symmetric, or not of the problem's structure.
pub fn verify_exact(
    problem: &LmiProblem,
    p: &RMat,
) -> Result<Verdict<LmiCertificate, LmiRefutation>, LmiError> {
    problem.check_candidate(p)?;
    let p_pivots = match positive_definite(p)? {
        Verdict::Certified(c) => c.pivots,
        Verdict::Refuted(r) => {
            let value = quadratic_form(p, &r.witness)?;
            return Ok(Verdict::Refuted(LmiRefutation::PNotPositiveDefinite {
                witness: r.witness,
                value,
            }));
        }
        Verdict::Inconclusive { reason } => return Ok(Verdict::Inconclusive { reason }),
    };
    let n = n_matrix(problem, p)?;
    let n_pivots = match positive_definite(&n)? {
        Verdict::Certified(c) => c.pivots,
        Verdict::Refuted(r) => {
            let value = quadratic_form(&n, &r.witness)?;
            return Ok(Verdict::Refuted(LmiRefutation::NNotPositiveDefinite {
                witness: r.witness,
                value,
            }));
        }
        Verdict::Inconclusive { reason } => return Ok(Verdict::Inconclusive { reason }),
    };
    let margin = exact_margin(&n, &n_pivots)?;
    Ok(Verdict::Certified(LmiCertificate::exact(
        p.clone(),
        p_pivots,
        n_pivots,
        margin,
    )))
}

/// Decides (41) for the given P by the interval path: an interval enclosure of N
/// ([`super::n_enclosure`]) and of P, each proved positive definite by floating Cholesky with
/// Rump's a-priori bound ([`super::rump_positive_definite`]).
///
/// `Certified` carries rigorous lower bounds λ_min(N) ≥ margin > 0 and λ_min(P) ≥ p_margin > 0
/// (no pivots). This path never refutes: a failed check is `Inconclusive` with the numbers (use
/// [`verify_exact`] to decide).
pub fn verify_interval(
    problem: &LmiProblem,
    p: &RMat,
) -> Result<Verdict<LmiCertificate, LmiRefutation>, LmiError> {
    problem.check_candidate(p)?;
    let p_pd = match rump_positive_definite(&IMat::from_exact(p)) {
        Ok(pd) => pd,
        Err(why) => {
            return Ok(Verdict::Inconclusive {
                reason: format!("interval check could not prove P > 0: {why}"),
            })
        }
    };
    let n_pd = match rump_positive_definite(&n_enclosure(problem, p)?) {
        Ok(pd) => pd,
        Err(why) => {
            return Ok(Verdict::Inconclusive {
                reason: format!("interval check could not prove N > 0: {why}"),
            })
        }
    };
    let (Some(margin), Some(p_margin)) = (
        Rational::from_f64(n_pd.lambda_lower),
        Rational::from_f64(p_pd.lambda_lower),
    ) else {
        return Ok(Verdict::Inconclusive {
            reason: format!(
                "interval bounds λ_min(N) ≥ {}, λ_min(P) ≥ {} are not finite numbers",
                n_pd.lambda_lower, p_pd.lambda_lower
            ),
        });
    };
    Ok(Verdict::Certified(LmiCertificate {
        p: p.clone(),
        path: VerifyPath::Interval,
        p_pivots: Vec::new(),
        n_pivots: Vec::new(),
        margin,
        margin_pivots: Vec::new(),
        p_margin,
    }))
}

/// [`verify_exact`] or [`verify_interval`], as chosen by `path` (see [`VerifyPath::resolve`]).
pub fn verify(
    problem: &LmiProblem,
    p: &RMat,
    path: VerifyPath,
) -> Result<Verdict<LmiCertificate, LmiRefutation>, LmiError> {
    match path.resolve(problem.size()) {
        VerifyPath::Interval => verify_interval(problem, p),
        _ => verify_exact(problem, p),
    }
}

/// Exact proof that (41) is infeasible for **every** P at this δ, when it is: a vector x with
/// `xᵀ(E_zᵀE_z − γI − δQ)x ≤ 0` ([`super::infeasibility_matrix`]). `Ok(None)` means that
/// necessary condition holds (no conclusion about feasibility).
pub fn infeasible_for_every_p(problem: &LmiProblem) -> Result<Option<LmiRefutation>, LmiError> {
    let s = infeasibility_matrix(problem)?;
    match positive_definite(&s)? {
        Verdict::Refuted(r) => {
            let value = quadratic_form(&s, &r.witness)?;
            let s0 = s.add(&problem.q().scale(problem.delta()))?;
            let every_delta = quadratic_form(&s0, &r.witness)? <= 0;
            Ok(Some(LmiRefutation::InfeasibleForEveryP {
                witness: r.witness,
                value,
                every_delta,
            }))
        }
        _ => Ok(None),
    }
}

/// Settings of [`certify`].
#[derive(Clone, Debug, PartialEq)]
pub struct CertifySettings {
    /// Settings of the (untrusted) proposal.
    pub proposal: ProposalSettings,
    /// The trusted path. Default [`VerifyPath::Auto`].
    pub path: VerifyPath,
}

impl Default for CertifySettings {
    fn default() -> Self {
        CertifySettings {
            proposal: ProposalSettings::default(),
            path: VerifyPath::Auto,
        }
    }
}

/// The outcome of [`certify`]: the trusted verdict and what the solver said.
#[derive(Clone, Debug, PartialEq)]
pub struct LmiOutcome {
    /// The verdict. `Certified` carries the verified P; `Refuted` is only ever the every-P
    /// certificate [`LmiRefutation::InfeasibleForEveryP`] (a failing candidate does not refute
    /// the problem); `Inconclusive` names the solver status, its margin and the last failure.
    pub verdict: Verdict<LmiCertificate, LmiRefutation>,
    /// The solver's proposal (untrusted), if the solver ran.
    pub proposal: Option<Proposal>,
    /// How many candidates (the solver's P and its perturbations) were verified.
    pub candidates_tried: usize,
}

/// The solver's P and a few nearby binary64 matrices of the same structure: a rounding to a
/// short dyadic grid (cheaper exact arithmetic), the raw value, small inward shifts P + sI and
/// scalings. Each is only a candidate; all are verified exactly.
fn candidates(p: &[Vec<f64>]) -> Vec<Vec<Vec<f64>>> {
    let max_abs = p.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    if max_abs.is_nan() || max_abs <= 0.0 || !max_abs.is_finite() {
        return vec![p.to_vec()];
    }
    let round = |bits: i32| -> Vec<Vec<f64>> {
        let step = 2f64.powi(max_abs.log2().floor() as i32 - bits);
        p.iter()
            .map(|r| r.iter().map(|x| (x / step).round() * step).collect())
            .collect()
    };
    let shift = |s: f64| -> Vec<Vec<f64>> {
        let mut q = p.to_vec();
        for (i, row) in q.iter_mut().enumerate() {
            row[i] += s * max_abs;
        }
        q
    };
    let scale = |s: f64| -> Vec<Vec<f64>> {
        p.iter()
            .map(|r| r.iter().map(|x| x * s).collect())
            .collect()
    };
    vec![
        round(30),
        p.to_vec(),
        shift(1e-9),
        shift(1e-6),
        scale(1.0 - 1e-6),
        scale(1.0 + 1e-6),
        shift(1e-3),
    ]
}

/// Propose (clarabel, untrusted) then verify (trusted) for the problem's fixed δ.
///
/// When the solver's P fails the exact check, nearby binary64 candidates are verified too
/// (still exactly). When no candidate certifies, the exact every-P infeasibility test
/// ([`infeasible_for_every_p`], exact sizes only) may turn the answer into `Refuted`; otherwise it
/// is `Inconclusive` with the solver's claim in the reason.
pub fn certify(problem: &LmiProblem, settings: &CertifySettings) -> Result<LmiOutcome, LmiError> {
    let proposal = propose(problem, &settings.proposal)?;
    let mut tried = 0;
    let mut last = String::new();
    let solved = matches!(
        proposal.status,
        ProposalStatus::Solved | ProposalStatus::AlmostSolved
    );
    if solved {
        for cand in candidates(&proposal.p) {
            let Some(p) = RMat::from_f64_rows(&cand) else {
                last = "candidate has a non-finite entry".into();
                continue;
            };
            tried += 1;
            match verify(problem, &p, settings.path)? {
                Verdict::Certified(c) => {
                    return Ok(LmiOutcome {
                        verdict: Verdict::Certified(c),
                        proposal: Some(proposal),
                        candidates_tried: tried,
                    })
                }
                Verdict::Refuted(r) => last = format!("candidate refuted: {}", describe(&r)),
                Verdict::Inconclusive { reason } => last = reason,
            }
        }
    }
    let exact_ok = settings.path.resolve(problem.size()) == VerifyPath::Exact;
    if exact_ok {
        if let Some(r) = infeasible_for_every_p(problem)? {
            return Ok(LmiOutcome {
                verdict: Verdict::Refuted(r),
                proposal: Some(proposal),
                candidates_tried: tried,
            });
        }
    }
    let reason =
        format!(
        "solver status {:?}, claimed margin t = {:e}; {} candidate(s) verified, none certified{}{}",
        proposal.status,
        proposal.t,
        tried,
        if last.is_empty() { String::new() } else { format!("; last: {last}") },
        if exact_ok {
            "; the every-P necessary condition E_z^T E_z - gamma I - delta Q > 0 holds"
        } else {
            ""
        }
    );
    Ok(LmiOutcome {
        verdict: Verdict::Inconclusive { reason },
        proposal: Some(proposal),
        candidates_tried: tried,
    })
}

fn describe(r: &LmiRefutation) -> String {
    match r {
        LmiRefutation::PNotPositiveDefinite { value, .. } => {
            format!("x^T P x = {:.3e}", value.to_f64())
        }
        LmiRefutation::NNotPositiveDefinite { value, .. } => {
            format!("x^T N x = {:.3e}", value.to_f64())
        }
        LmiRefutation::InfeasibleForEveryP { value, .. } => {
            format!(
                "x^T (Ez^T Ez - gamma I - delta Q) x = {:.3e}",
                value.to_f64()
            )
        }
    }
}

/// Settings of [`search_delta`].
#[derive(Clone, Debug, PartialEq)]
pub struct DeltaSearchSettings {
    /// Lower end of the δ range (> 0). Default 1e-3.
    pub lo: f64,
    /// Upper end of the δ range. Default 1e3.
    pub hi: f64,
    /// Golden-section iterations on ln δ (each one proposal + one verification). Default 16.
    pub iterations: usize,
    /// Settings of each [`certify`] call. If `proposal.trace_bound` is `None` it is set to 2n
    /// (so the margin is bounded over δ; see `proofs/lmi.md` §5).
    pub certify: CertifySettings,
}

impl Default for DeltaSearchSettings {
    fn default() -> Self {
        DeltaSearchSettings {
            lo: 1e-3,
            hi: 1e3,
            iterations: 16,
            certify: CertifySettings::default(),
        }
    }
}

/// One δ tried by [`search_delta`].
#[derive(Clone, Debug, PartialEq)]
pub struct DeltaTrial {
    /// The δ tried (a short dyadic rational).
    pub delta: Rational,
    /// The solver's margin (untrusted), if it solved.
    pub solver_t: Option<f64>,
    /// The trusted verdict at this δ.
    pub label: VerdictLabel,
    /// The certified margin, if certified.
    pub margin: Option<Rational>,
}

/// Result of [`search_delta`].
#[derive(Clone, Debug, PartialEq)]
pub struct DeltaSearch {
    /// The overall verdict: the certificate with the largest certified margin among the δ tried;
    /// `Refuted` only by an every-P, every-δ certificate; else `Inconclusive`.
    pub verdict: Verdict<LmiCertificate, LmiRefutation>,
    /// The problem with the winning δ (for the claim), when certified.
    pub best_problem: Option<LmiProblem>,
    /// Every δ tried, in order.
    pub trials: Vec<DeltaTrial>,
}

/// Searches δ > 0 by golden section on ln δ, guided by the solver's margin; every δ tried is
/// verified exactly (or by the interval path), and the winner is the δ with the largest
/// *certified* margin. A P normalization trace(P) ≤ τ (default 2n) keeps the margin bounded.
///
/// First, the exact test `E_zᵀE_z − γI ≻ 0` is run (exact sizes): when it fails, (41) is
/// infeasible for every δ > 0 and every P, and the answer is `Refuted` without any solver call.
pub fn search_delta(
    problem: &LmiProblem,
    settings: &DeltaSearchSettings,
) -> Result<DeltaSearch, LmiError> {
    let (lo, hi) = (settings.lo, settings.hi);
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return Err(LmiError::BadRange { lo, hi });
    }
    let mut cert_settings = settings.certify.clone();
    if cert_settings.proposal.trace_bound.is_none() {
        cert_settings.proposal.trace_bound = Some(problem.size() as f64);
    }
    if cert_settings.path.resolve(problem.size()) == VerifyPath::Exact {
        if let Some(r) = infeasible_for_every_delta(problem, lo)? {
            return Ok(DeltaSearch {
                verdict: Verdict::Refuted(r),
                best_problem: None,
                trials: Vec::new(),
            });
        }
    }
    let mut trials = DeltaTrials {
        problem,
        settings: &cert_settings,
        trials: Vec::new(),
        best: None,
    };
    golden_section(lo.ln(), hi.ln(), settings.iterations, |u| trials.eval(u))?;
    let DeltaTrials { trials, best, .. } = trials;
    Ok(match best {
        Some((c, pb)) => DeltaSearch {
            verdict: Verdict::Certified(c),
            best_problem: Some(pb),
            trials,
        },
        None => DeltaSearch {
            verdict: Verdict::Inconclusive {
                reason: format!(
                    "no delta in [{lo:e}, {hi:e}] certified after {} trials (best solver margin {:e})",
                    trials.len(),
                    trials
                        .iter()
                        .filter_map(|t| t.solver_t)
                        .fold(f64::NEG_INFINITY, f64::max)
                ),
            },
            best_problem: None,
            trials,
        },
    })
}

/// The every-δ refutation, if any: at the smallest δ of the range the test
/// E_zᵀE_z − γI − δQ is the weakest; if even there some x has xᵀ(E_zᵀE_z − γI)x ≤ 0, no δ > 0
/// works.
fn infeasible_for_every_delta(
    problem: &LmiProblem,
    lo: f64,
) -> Result<Option<LmiRefutation>, LmiError> {
    let lo = Rational::from_f64(lo).ok_or(LmiError::NonFinite {
        what: "delta range",
    })?;
    match infeasible_for_every_p(&problem.clone().with_delta(lo)?)? {
        Some(
            r @ LmiRefutation::InfeasibleForEveryP {
                every_delta: true, ..
            },
        ) => Ok(Some(r)),
        _ => Ok(None),
    }
}

/// The δ tried so far and the certified one with the largest margin.
struct DeltaTrials<'a> {
    problem: &'a LmiProblem,
    settings: &'a CertifySettings,
    trials: Vec<DeltaTrial>,
    best: Option<(LmiCertificate, LmiProblem)>,
}

impl DeltaTrials<'_> {
    /// Tries δ = e^u (floored to a 20-bit dyadic) and returns the solver's margin (−∞ when it
    /// did not solve), which guides the search; the certified margin decides the winner.
    fn eval(&mut self, u: f64) -> Result<f64, LmiError> {
        let d = dyadic_floor(u.exp(), 20);
        let delta = Rational::from_f64(d).ok_or(LmiError::NonFinite { what: "delta" })?;
        let pb = self.problem.clone().with_delta(delta.clone())?;
        let out = certify(&pb, self.settings)?;
        let solver_t = out.proposal.as_ref().and_then(|p| match p.status {
            ProposalStatus::Solved | ProposalStatus::AlmostSolved => Some(p.t),
            _ => None,
        });
        let margin = out.verdict.certificate().map(|c| c.margin.clone());
        self.trials.push(DeltaTrial {
            delta,
            solver_t,
            label: out.verdict.label(),
            margin: margin.clone(),
        });
        if let Verdict::Certified(c) = out.verdict {
            if self.best.as_ref().is_none_or(|(b, _)| c.margin > b.margin) {
                self.best = Some((c, pb));
            }
        }
        Ok(solver_t.unwrap_or(f64::NEG_INFINITY))
    }
}

/// Golden-section search for a maximum of `f` on [a, b], `iterations` steps after the first two
/// evaluations (the points evaluated are what matters to the caller, not the maximum found).
fn golden_section(
    a: f64,
    b: f64,
    iterations: usize,
    mut f: impl FnMut(f64) -> Result<f64, LmiError>,
) -> Result<(), LmiError> {
    let phi = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (a, b);
    let mut x1 = b - phi * (b - a);
    let mut x2 = a + phi * (b - a);
    let mut f1 = f(x1)?;
    let mut f2 = f(x2)?;
    for _ in 0..iterations {
        if f1 >= f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - phi * (b - a);
            f1 = f(x1)?;
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + phi * (b - a);
            f2 = f(x2)?;
        }
    }
    Ok(())
}

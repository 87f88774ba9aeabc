//! Integration and property tests of the LMI layer (paper (41)–(42), (52); docs/design.md §3 E4–E5,
//! §6). Every assertion here would fail if the checked property were false.

use gtrack::exact::{parse_rational, positive_definite, quadratic_form, RMat, Rational};
use gtrack::interval::IMat;
use gtrack::lmi::*;
use gtrack::verdict::{Verdict, VerdictLabel};
use nalgebra::DMatrix;
use proptest::prelude::*;

fn q(s: &str) -> Rational {
    parse_rational(s).unwrap()
}

fn paper_e() -> RMat {
    RMat::parse(&[&["-10", "0"], &["0", "-15"]]).unwrap()
}

fn paper_p() -> RMat {
    RMat::diagonal(&[q("0.1650"), q("0.1076"), q("0.1650"), q("0.1076")])
}

fn paper_problem(gamma: &str) -> LmiProblem {
    LmiProblem::new(paper_e(), q("1"), q(gamma))
        .unwrap()
        .with_structure(PStructure::BlockDiagonalShared)
}

// ---------------------------------------------------------------- the paper's LMI (41)

#[test]
fn paper_p_is_certified_with_hand_computed_n() {
    let pb = paper_problem("2");
    let n = n_matrix(&pb, &paper_p()).unwrap();
    // By hand, δ = 1, γ = 2, Q = I, scalar blocks e, p:  N = −(2ep + p² + 2 + 1):
    //   e = −10, p = 0.1650: 3.3 − 0.027225 − 3 = 0.272775
    //   e = −15, p = 0.1076: 3.228 − 0.01157776 − 3 = 0.21642224
    let expected = RMat::diagonal(&[
        q("0.272775"),
        q("0.21642224"),
        q("0.272775"),
        q("0.21642224"),
    ]);
    assert_eq!(n, expected);
    let v = verify_exact(&pb, &paper_p()).unwrap();
    let c = v.certificate().expect("the paper's P must certify");
    assert_eq!(
        c.n_pivots,
        expected
            .as_slice()
            .iter()
            .step_by(5)
            .cloned()
            .collect::<Vec<_>>()
    );
    assert_eq!(c.min_pivot_n(), Some(&q("0.21642224")));
    assert_eq!(c.min_pivot_p(), Some(&q("0.1076")));
    // The margin is a proved lower bound on λ_min(N) = 0.21642224, and not vacuous.
    assert!(c.margin > 0 && c.margin < q("0.21642224"));
    assert!(c.margin > q("0.2"));
    // The interval path agrees and its margin is also below the true λ_min.
    let vi = verify_interval(&pb, &paper_p()).unwrap();
    let ci = vi.certificate().expect("interval path certifies too");
    assert!(ci.margin > 0 && ci.margin < q("0.21642224"));
    assert!(ci.p_margin > 0 && ci.p_margin <= q("0.1076"));
}

#[test]
fn schur_form_is_the_paper_block_matrix() {
    let pb = paper_problem("2");
    let s = schur_matrix(&pb, &paper_p()).unwrap();
    assert_eq!(s.shape(), (8, 8));
    // Upper-left: 2ep + γ/δ + q = −3.3 + 3 = −0.3 (e = −10, p = 0.165); off-diagonal blocks P;
    // lower-right −I/δ.
    assert_eq!(s[(0, 0)], q("-0.3"));
    assert_eq!(s[(1, 5)], q("0.1076"));
    assert_eq!(s[(5, 1)], q("0.1076"));
    assert_eq!(s[(7, 7)], q("-1"));
    assert_eq!(s[(0, 1)], Rational::new());
}

#[test]
fn scaled_p_is_never_certified() {
    let pb = paper_problem("2");
    let p = paper_p().scale(&Rational::from(200));
    match verify_exact(&pb, &p).unwrap() {
        Verdict::Refuted(LmiRefutation::NNotPositiveDefinite { witness, value }) => {
            assert!(value <= 0);
            assert_eq!(
                quadratic_form(&n_matrix(&pb, &p).unwrap(), &witness).unwrap(),
                value
            );
        }
        other => panic!("expected refutation, got {other:?}"),
    }
    assert!(!verify_interval(&pb, &p).unwrap().is_certified());
    assert!(!verify(&pb, &p, VerifyPath::Auto).unwrap().is_certified());
}

#[test]
fn sign_flipped_entry_is_never_certified() {
    let pb = paper_problem("2");
    for k in 0..4 {
        let mut p = paper_p();
        p[(k, k)] = -p[(k, k)].clone();
        // Keep the shared-block structure legal by flipping the twin entry too.
        let twin = (k + 2) % 4;
        p[(twin, twin)] = p[(k, k)].clone();
        match verify_exact(&pb, &p).unwrap() {
            Verdict::Refuted(LmiRefutation::PNotPositiveDefinite { witness, value }) => {
                assert!(value <= 0);
                assert_eq!(quadratic_form(&p, &witness).unwrap(), value);
            }
            other => panic!("expected P refutation, got {other:?}"),
        }
        assert!(!verify_interval(&pb, &p).unwrap().is_certified());
    }
    // Flipping a single entry breaks the declared structure: rejected at the door.
    let mut p = paper_p();
    p[(0, 0)] = q("-0.1650");
    assert!(matches!(
        verify_exact(&pb, &p),
        Err(LmiError::StructureMismatch { .. })
    ));
}

#[test]
fn gamma_above_threshold_is_never_certified() {
    // For diagonal E the threshold is λ_min(−E)² = 100 (proofs/lmi.md §2).
    for gamma in ["100", "100.0001", "150", "1000"] {
        let pb = paper_problem(gamma);
        assert!(!verify_exact(&pb, &paper_p()).unwrap().is_certified());
        let out = certify(&pb, &CertifySettings::default()).unwrap();
        match &out.verdict {
            Verdict::Refuted(LmiRefutation::InfeasibleForEveryP {
                witness,
                value,
                every_delta,
            }) => {
                assert!(*value <= 0 && *every_delta, "gamma {gamma}");
                let s = infeasibility_matrix(&pb).unwrap();
                assert_eq!(quadratic_form(&s, witness).unwrap(), *value);
            }
            other => panic!("gamma {gamma}: expected every-P refutation, got {other:?}"),
        }
        let search = search_delta(&pb, &DeltaSearchSettings::default()).unwrap();
        assert!(search.verdict.is_refuted(), "gamma {gamma}");
    }
    // Just below the threshold the LMI is feasible (small δ): the δ search certifies it.
    let pb = paper_problem("90");
    let s = search_delta(&pb, &DeltaSearchSettings::default()).unwrap();
    assert!(s.verdict.is_certified(), "{:?}", s.verdict);
}

#[test]
fn paper_problem_proposal_and_search() {
    let pb = paper_problem("2");
    let prop = propose(&pb, &ProposalSettings::default()).unwrap();
    assert_eq!(prop.status, ProposalStatus::Solved);
    // Scalar optimum at δ = 1: max_p (−2ep − p²) − 3 = e² − 3 = 97 for e = −10.
    assert!((prop.t - 97.0).abs() < 1e-3, "t = {}", prop.t);
    let out = certify(&pb, &CertifySettings::default()).unwrap();
    let c = out.verdict.certificate().expect("certified");
    assert!(c.margin > 90);
    assert!(pb.check_candidate(&c.p).is_ok());
    // δ search: every trial verified; the winner has the largest certified margin.
    let s = search_delta(&pb, &DeltaSearchSettings::default()).unwrap();
    let best = s
        .verdict
        .certificate()
        .expect("search certifies")
        .margin
        .clone();
    assert!(s.trials.len() >= 10);
    for t in &s.trials {
        if let Some(m) = &t.margin {
            assert_eq!(t.label, VerdictLabel::Certified);
            assert!(*m <= best);
        }
    }
    let bp = s.best_problem.expect("best problem");
    assert!(verify_exact(&bp, &s.verdict.certificate().unwrap().p)
        .unwrap()
        .is_certified());
}

#[test]
fn derived_gamma_for_the_paper_x_axis_is_reported_honestly() {
    // w = |GB| w_Δ + |GL| w_η, G = [[−2, 0.2], [3, −0.2]], L = [25, 150]ᵀ, B = [0, 1]ᵀ.
    let g = RMat::parse(&[&["-2", "0.2"], &["3", "-0.2"]]).unwrap();
    let l = RMat::parse(&[&["25"], &["150"]]).unwrap();
    let b = RMat::parse(&[&["0"], &["1"]]).unwrap();
    let gb = g.mul(&b).unwrap().abs();
    let gl = g.mul(&l).unwrap().abs();
    assert_eq!(gb, RMat::parse(&[&["0.2"], &["0.2"]]).unwrap());
    assert_eq!(gl, RMat::parse(&[&["20"], &["45"]]).unwrap());
    let w_eta = q("0.2"); // η_x ∈ [−0.1, 0.1]
    for (w_delta, expected) in [("2", "215.44"), ("0", "194")] {
        // w_Δ = 2 (|Δ_x| ≤ 1, a stated bound) : w = [4.4, 9.4], γ = 2(19.36 + 88.36) = 215.44.
        // w_Δ = 0 (noise alone): w = [4, 9], γ = 2·97 = 194.
        let wd = q(w_delta);
        let w: Vec<Rational> = (0..2)
            .map(|i| Rational::from(&gb[(i, 0)] * &wd) + Rational::from(&gl[(i, 0)] * &w_eta))
            .collect();
        let gamma = derived_gamma(&w);
        assert_eq!(gamma, q(expected));
        assert!(gamma > 100);
        let pb = LmiProblem::new(paper_e(), q("1"), gamma)
            .unwrap()
            .with_structure(PStructure::BlockDiagonalShared);
        assert!(verify_exact(&pb, &paper_p()).unwrap().is_refuted());
        let s = search_delta(&pb, &DeltaSearchSettings::default()).unwrap();
        assert!(
            matches!(
                s.verdict,
                Verdict::Refuted(LmiRefutation::InfeasibleForEveryP {
                    every_delta: true,
                    ..
                })
            ),
            "{:?}",
            s.verdict
        );
    }
}

#[test]
fn derived_gamma_is_twice_the_squared_norm() {
    assert_eq!(derived_gamma(&[]), Rational::new());
    assert_eq!(derived_gamma(&[q("1"), q("1")]), q("4")); // the paper's π = 1 per block.
    assert_eq!(derived_gamma(&[q("3"), q("4")]), q("50"));
}

// ---------------------------------------------------------------- inputs validated at the door

#[test]
fn bad_inputs_are_errors() {
    assert!(matches!(
        LmiProblem::new(paper_e(), q("0"), q("2")),
        Err(LmiError::DeltaNotPositive { .. })
    ));
    assert!(matches!(
        LmiProblem::new(paper_e(), q("1"), q("-1")),
        Err(LmiError::GammaNegative { .. })
    ));
    let pb = paper_problem("2");
    let not_pd = RMat::diagonal(&[q("1"), q("1"), q("0"), q("1")]);
    assert!(matches!(
        pb.clone().with_q(not_pd),
        Err(LmiError::QNotPositiveDefinite { .. })
    ));
    let mut asym = RMat::identity(4);
    asym[(0, 1)] = q("0.5");
    assert!(matches!(
        pb.clone().with_q(asym.clone()),
        Err(LmiError::NotSymmetric { .. })
    ));
    let full = pb.clone().with_structure(PStructure::Full);
    assert!(matches!(
        verify_exact(&full, &asym),
        Err(LmiError::NotSymmetric { .. })
    ));
    assert!(matches!(
        verify_exact(&full, &RMat::identity(3)),
        Err(LmiError::Shape { .. })
    ));
}

// ---------------------------------------------------------------- E4: the Schur complement

fn small_rational(k: i32) -> Rational {
    Rational::from((k, 8))
}

prop_compose! {
    /// A Metzler, strictly row-diagonally-dominant (hence Hurwitz) E with entries k/8.
    fn metzler_hurwitz(max_n: usize)(n in 1..=max_n)
        (off in proptest::collection::vec(0i32..=16, n * n), slack in proptest::collection::vec(4i32..=40, n), n in Just(n))
        -> RMat {
        let mut e = RMat::zeros(n, n);
        for i in 0..n {
            let mut row = Rational::new();
            for j in 0..n {
                if i != j {
                    e[(i, j)] = small_rational(off[i * n + j]);
                    row += &e[(i, j)];
                }
            }
            e[(i, i)] = -(row + small_rational(slack[i]));
        }
        e
    }
}

fn random_symmetric(m: usize, vals: &[i32]) -> RMat {
    let mut p = RMat::zeros(m, m);
    let mut k = 0;
    for i in 0..m {
        for j in i..m {
            let v = Rational::from((vals[k % vals.len()], 16));
            p[(i, j)] = v.clone();
            p[(j, i)] = v;
            k += 1;
        }
    }
    p
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// E4: −Schur ≻ 0 ⇔ N ≻ 0 (the strict Schur complement lemma), decided exactly for random
    /// E, δ, γ and symmetric P (not necessarily definite).
    #[test]
    fn schur_complement_equivalence(
        e in metzler_hurwitz(2),
        vals in proptest::collection::vec(-24i32..=24, 10),
        d in 1i32..=16,
        g in 0i32..=64,
    ) {
        let pb = LmiProblem::new(e, Rational::from((d, 4)), Rational::from((g, 4))).unwrap();
        let p = random_symmetric(pb.size(), &vals);
        let s = schur_matrix(&pb, &p).unwrap().neg();
        let n = n_matrix(&pb, &p).unwrap();
        let a = positive_definite(&s).unwrap().is_certified();
        let b = positive_definite(&n).unwrap().is_certified();
        prop_assert_eq!(a, b);
    }
}

// ---------------------------------------------------------------- solver → verifier, random E

/// Untrusted helper for the tests: a diagonal D ≻ 0 with DE + EᵀD ≺ 0 (D = diag(wᵢ/vᵢ),
/// v = (−E)⁻¹1, w = (−Eᵀ)⁻¹1), μ = λ_min(−(DE + EᵀD)) and d = max Dᵢ. Then P = p·diag(D, D)
/// gives N ⪰ (pμ − δp²d² − γ/δ − 1)I (Q = I), which is ≥ 1 for γ < (μ/2d)² at
/// p = 2/(μ − 2d√γ), δ = √γ/(pd).
fn sufficient_data(e: &RMat) -> (f64, f64, Vec<f64>) {
    let n = e.rows();
    let ef = DMatrix::from_row_slice(
        n,
        n,
        &e.as_slice()
            .iter()
            .map(Rational::to_f64)
            .collect::<Vec<_>>(),
    );
    let ones = nalgebra::DVector::from_element(n, 1.0);
    let v = (-ef.clone()).lu().solve(&ones).unwrap();
    let w = (-ef.transpose()).lu().solve(&ones).unwrap();
    let dvec: Vec<f64> = (0..n).map(|i| w[i] / v[i]).collect();
    let dm = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(dvec.clone()));
    let sym = -(&dm * &ef + ef.transpose() * &dm);
    let mu = sym.symmetric_eigenvalues().min();
    let dmax = dvec.iter().cloned().fold(0.0, f64::max);
    (mu, dmax, dvec)
}

fn dyadic(x: f64) -> Rational {
    let step = 2f64.powi(x.abs().log2().floor() as i32 - 20);
    Rational::from_f64((x / step).round() * step).unwrap()
}

/// The problem of the sufficient construction for γ = frac·(μ/2d)² (None when μ ≤ 10⁻³), its
/// P = p·diag(D, D) and p, rounded to dyadic rationals.
fn sufficient_problem(e: &RMat, frac: f64) -> Option<(LmiProblem, RMat, Rational)> {
    let (mu, dmax, dvec) = sufficient_data(e);
    if mu <= 1e-3 {
        return None;
    }
    let gamma = dyadic(frac * (mu / (2.0 * dmax)).powi(2));
    let gf = gamma.to_f64();
    let p = 2.0 / (mu - 2.0 * dmax * gf.sqrt());
    let delta = dyadic(gf.sqrt() / (p * dmax));
    let pb = LmiProblem::new(e.clone(), delta, gamma).unwrap();
    let n = dvec.len();
    let mut pm = RMat::zeros(2 * n, 2 * n);
    for (i, d) in dvec.iter().enumerate() {
        pm[(i, i)] = dyadic(p * d);
        pm[(n + i, n + i)] = dyadic(p * d);
    }
    Some((pb, pm, dyadic(p)))
}

/// The body of `solver_then_verifier_on_random_metzler_hurwitz` for one input.
fn solver_then_verifier(e: RMat, frac: f64, s: u8) -> Result<(), TestCaseError> {
    let Some((pb, p_sufficient, _)) = sufficient_problem(&e, frac) else {
        return Ok(());
    };
    let pb = pb.with_structure(structure_of(s));
    let out = certify(&pb, &CertifySettings::default()).unwrap();
    let solver_failed = out
        .proposal
        .as_ref()
        .is_some_and(|p| matches!(p.status, gtrack::lmi::ProposalStatus::Failed { .. }));
    if solver_failed {
        // The solver is untrusted and may fail (clarabel: InsufficientProgress on rare
        // instances); the verdict must then not be "certified" without a verified P, and the
        // sufficient construction's P = p·diag(D, D) must still certify exactly.
        prop_assert!(!out.verdict.is_refuted());
        prop_assert!(verify_exact(&pb, &p_sufficient).unwrap().is_certified());
    } else {
        prop_assert!(
            out.verdict.is_certified(),
            "{:?} {:?}",
            out.verdict,
            out.proposal
        );
        let c = out.verdict.certificate().unwrap();
        prop_assert!(verify_exact(&pb, &c.p).unwrap().is_certified());
    }

    let frob: Rational = e
        .as_slice()
        .iter()
        .map(|x| Rational::from(x.square_ref()))
        .sum();
    let far = LmiProblem::new(e, Rational::from(1), frob + Rational::from(1))
        .unwrap()
        .with_structure(structure_of(s));
    let out = certify(&far, &CertifySettings::default()).unwrap();
    let refuted_for_all = matches!(
        out.verdict,
        Verdict::Refuted(LmiRefutation::InfeasibleForEveryP {
            every_delta: true,
            ..
        })
    );
    prop_assert!(refuted_for_all, "{:?}", out.verdict);
    if let Some(prop) = &out.proposal {
        if let Some(pf) = RMat::from_f64_rows(&prop.p) {
            if far.check_candidate(&pf).is_ok() {
                prop_assert!(!verify(&far, &pf, VerifyPath::Exact).unwrap().is_certified());
                prop_assert!(!verify(&far, &pf, VerifyPath::Interval)
                    .unwrap()
                    .is_certified());
            }
        }
    }
    Ok(())
}

/// A case CI found (clarabel fails on it): the fallback must use the sufficient P = p·diag(D, D),
/// not p·I, which does not certify this non-symmetric E.
#[test]
fn solver_then_verifier_regression_non_symmetric_e() {
    let r = |p: i32, q: i32| Rational::from((p, q));
    let rows = [
        [r(-39, 8), r(13, 8), r(0, 1)],
        [r(0, 1), r(-1, 1), r(1, 8)],
        [r(15, 8), r(2, 1), r(-35, 8)],
    ];
    let mut e = RMat::zeros(3, 3);
    for (i, row) in rows.iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            e[(i, j)] = x.clone();
        }
    }
    let frac = 0.10869907922095837;
    // Whatever the solver does on this machine, the fallback itself must hold here: p·diag(D, D)
    // certifies, p·I does not.
    let (pb, p_sufficient, p) = sufficient_problem(&e, frac).unwrap();
    assert!(verify_exact(&pb, &p_sufficient).unwrap().is_certified());
    let scaled_identity = RMat::identity(pb.size()).scale(&p);
    assert!(!verify_exact(&pb, &scaled_identity).unwrap().is_certified());
    solver_then_verifier(e, frac, 2).unwrap();
}

fn structure_of(k: u8) -> PStructure {
    match k % 4 {
        0 => PStructure::Full,
        1 => PStructure::BlockDiagonal,
        2 => PStructure::BlockDiagonalShared,
        _ => PStructure::Diagonal,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// γ well below a (computed) sufficient threshold: clarabel's P is certified exactly.
    /// γ above ‖E‖_F² ≥ σ_min(E)²: never certified, and refuted for every P and δ.
    #[test]
    fn solver_then_verifier_on_random_metzler_hurwitz(
        e in metzler_hurwitz(4),
        frac in 0.05f64..0.25,
        s in 0u8..4,
    ) {
        solver_then_verifier(e, frac, s)?;

    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The interval path never certifies what the exact path refutes (soundness), and the two
    /// agree whenever the smallest eigenvalue of P and N is not razor-thin.
    #[test]
    fn exact_and_interval_paths_agree(
        e in metzler_hurwitz(4),
        vals in proptest::collection::vec(-12i32..=12, 36),
        scale in 1i32..=64,
        d in 1i32..=16,
        g in 0i32..=32,
        diag_boost in 0i32..=32,
    ) {
        let pb = LmiProblem::new(e, Rational::from((d, 8)), Rational::from((g, 8))).unwrap();
        let m = pb.size();
        // P = (random symmetric + boost·I)·scale/64: sometimes definite, sometimes not.
        let mut p = random_symmetric(m, &vals);
        for i in 0..m {
            p[(i, i)] += Rational::from((diag_boost, 4));
        }
        let p = p.scale(&Rational::from((scale, 64)));
        let exact = verify_exact(&pb, &p).unwrap();
        let interval = verify_interval(&pb, &p).unwrap();
        if exact.is_refuted() {
            prop_assert!(!interval.is_certified());
        }
        let lmin = |a: &RMat| {
            let data: Vec<f64> = a.as_slice().iter().map(Rational::to_f64).collect();
            DMatrix::from_row_slice(a.rows(), a.rows(), &data).symmetric_eigenvalues().min()
        };
        let n = n_matrix(&pb, &p).unwrap();
        let thin = |x: f64, a: &RMat| x.abs() < 1e-6 * (1.0 + IMat::from_exact(a).norm_inf_upper());
        if !thin(lmin(&p), &p) && !thin(lmin(&n), &n) {
            prop_assert_eq!(exact.is_certified(), interval.is_certified(), "{:?} / {:?}", exact, interval);
        }
    }
}

#[test]
fn rump_check_accepts_and_rejects() {
    let id = IMat::from_exact(&RMat::identity(5));
    let pd = rump_positive_definite(&id).unwrap();
    assert!(pd.lambda_lower > 0.95 && pd.lambda_lower <= 1.0);
    // Indefinite (eigenvalues 3, −1): never certified.
    let ind = IMat::from_exact(&RMat::parse(&[&["1", "2"], &["2", "1"]]).unwrap());
    assert!(rump_positive_definite(&ind).is_err());
    // Singular PSD: never certified.
    let sing = IMat::from_exact(&RMat::parse(&[&["1", "1"], &["1", "1"]]).unwrap());
    assert!(rump_positive_definite(&sing).is_err());
    // Positive definite but by less than the error bound allows: not certified (sufficient only).
    let eps = Rational::from((1, 1u64 << 60));
    let thin = RMat::parse(&[&["1", "1"], &["1", "1"]]).unwrap();
    let mut thin = thin;
    thin[(1, 1)] += &eps;
    assert!(positive_definite(&thin).unwrap().is_certified());
    assert!(rump_positive_definite(&IMat::from_exact(&thin)).is_err());
    // The error bound grows with size and diagonal.
    assert!(cholesky_error_bound(&[1.0; 10]) < cholesky_error_bound(&[1.0; 20]));
    assert!(cholesky_error_bound(&[1.0; 10]) > 10.0 * 11.0 * 2f64.powi(-53));
}

// ---------------------------------------------------------------- Lyapunov (52)

#[test]
fn lyapunov_for_the_paper_gains() {
    // H_r of (18): [[0, 1], [−K₁, −K₂]] with K₁ = 25, K₂ = 10 (Γ_c = 5, ξ = 1).
    let h = RMat::parse(&[&["0", "1"], &["-25", "-10"]]).unwrap();
    let qm = RMat::identity(2);
    let p = lyapunov_exact(&h, &qm).unwrap();
    // HᵀP + PH + Q = 0 exactly.
    let res = h
        .transpose()
        .mul(&p)
        .unwrap()
        .add(&p.mul(&h).unwrap())
        .unwrap()
        .add(&qm)
        .unwrap();
    assert!(res.as_slice().iter().all(|x| *x == 0));
    // By hand for H = [[0,1],[−a,−b]], Q = I: p₁₂ = 1/(2a), p₂₂ = (1+a)/(2ab),
    // p₁₁ = (1+a)/(2b) + b/(2a): a = 25, b = 10 → 3/2, 1/50, 13/250.
    assert_eq!(
        p,
        RMat::parse(&[&["3/2", "1/50"], &["1/50", "13/250"]]).unwrap()
    );
    let c = certify_lyapunov(&h, &qm).unwrap();
    let c = c.certificate().expect("P > 0");
    assert!(c.pivots.iter().all(|x| *x > 0));
    // An unstable H gives a P that is not positive definite (refuted with a witness).
    let unstable = RMat::parse(&[&["0", "1"], &["25", "-10"]]).unwrap();
    match certify_lyapunov(&unstable, &qm).unwrap() {
        Verdict::Refuted(r) => {
            let pu = lyapunov_exact(&unstable, &qm).unwrap();
            assert!(quadratic_form(&pu, &r.witness).unwrap() <= 0);
        }
        other => panic!("expected refutation, got {other:?}"),
    }
    // λ₁ + λ₂ = 0 (eigenvalues ±1): the Kronecker system is singular.
    let sing = RMat::parse(&[&["0", "1"], &["1", "0"]]).unwrap();
    assert!(lyapunov_exact(&sing, &qm).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// For random Hurwitz companion matrices and Q = I, the exact solution satisfies (52)
    /// exactly and is certified positive definite.
    #[test]
    fn lyapunov_random_hurwitz(a in 1i32..=400, b in 1i32..=60, n3 in 0i32..=1) {
        let h = if n3 == 0 {
            RMat::from_rows(vec![
                vec![Rational::new(), Rational::from(1)],
                vec![Rational::from(-a), Rational::from(-b)],
            ]).unwrap()
        } else {
            // Diagonally dominant Metzler 3×3 (Hurwitz).
            let x = Rational::from((a, 100));
            let y = Rational::from((b, 10));
            let d = -(Rational::from(&x + &y) + Rational::from(1));
            RMat::from_rows(vec![
                vec![d.clone(), x.clone(), y.clone()],
                vec![y.clone(), d.clone(), x.clone()],
                vec![x, y, d],
            ]).unwrap()
        };
        let m = h.rows();
        let qm = RMat::identity(m);
        let p = lyapunov_exact(&h, &qm).unwrap();
        let res = h.transpose().mul(&p).unwrap().add(&p.mul(&h).unwrap()).unwrap().add(&qm).unwrap();
        prop_assert!(res.as_slice().iter().all(|x| *x == 0));
        prop_assert!(p.symmetry_defect().is_none());
        prop_assert!(certify_lyapunov(&h, &qm).unwrap().is_certified());
    }
}

// ---------------------------------------------------------------- certificate claims

fn tamper(s: &str) -> String {
    let v = q(s) + Rational::from((1, 1000));
    gtrack::exact::rational_to_string(&v)
}

/// Every single-number alteration of the claim must make `recheck` fail (Err) or stop it from
/// certifying.
fn assert_tamper_evident(claim: &LmiClaim) {
    assert!(claim.recheck().unwrap().is_certified());
    let mut count = 0;
    let check = |c: LmiClaim, what: &str| {
        let r = c.recheck();
        assert!(
            !matches!(r, Ok(Verdict::Certified(_))),
            "tampering {what} went unnoticed"
        );
    };
    for i in 0..claim.e.len() {
        for j in 0..claim.e[i].len() {
            let mut c = claim.clone();
            c.e[i][j] = tamper(&c.e[i][j]);
            check(c, &format!("e[{i}][{j}]"));
            count += 1;
        }
    }
    for (name, m) in [("q", &claim.q), ("p", &claim.p)] {
        for i in 0..m.len() {
            for j in 0..m[i].len() {
                let mut c = claim.clone();
                let target = if name == "q" { &mut c.q } else { &mut c.p };
                target[i][j] = tamper(&target[i][j]);
                check(c, &format!("{name}[{i}][{j}]"));
                count += 1;
            }
        }
    }
    let mut c = claim.clone();
    c.delta = tamper(&c.delta);
    check(c, "delta");
    let mut c = claim.clone();
    c.gamma = tamper(&c.gamma);
    check(c, "gamma");
    let mut c = claim.clone();
    c.margin = tamper(&c.margin);
    check(c, "margin");
    for field in 0..3 {
        let len = [&claim.p_pivots, &claim.n_pivots, &claim.margin_pivots][field].len();
        for k in 0..len {
            let mut c = claim.clone();
            let list = match field {
                0 => &mut c.p_pivots,
                1 => &mut c.n_pivots,
                _ => &mut c.margin_pivots,
            };
            list[k] = tamper(&list[k]);
            check(c, &format!("pivot list {field}[{k}]"));
            count += 1;
        }
    }
    let mut c = claim.clone();
    c.structure = PStructure::Diagonal;
    if claim.structure != PStructure::Diagonal
        && claim
            .p
            .iter()
            .enumerate()
            .any(|(i, r)| r.iter().enumerate().any(|(j, x)| i != j && x != "0"))
    {
        check(c, "structure");
    }
    let mut c = claim.clone();
    c.version += 1;
    check(c, "version");
    assert!(count > 10);
}

#[test]
fn paper_claim_round_trips_and_rejects_every_tampering() {
    let pb = paper_problem("2");
    let claim = LmiClaim::certify(&pb, &paper_p())
        .unwrap()
        .expect("certified");
    let json = serde_json::to_string_pretty(&claim).unwrap();
    let back: LmiClaim = serde_json::from_str(&json).unwrap();
    assert_eq!(back, claim);
    assert!(json.contains("\"p\"") && json.contains("33/200")); // 0.1650 = 33/200 exactly
    let c = back.recheck().unwrap();
    assert_eq!(c.certificate().unwrap().margin, q(&claim.margin));
    assert_tamper_evident(&claim);
    // A claim for a refuted P is never produced.
    let bad = paper_p().scale(&Rational::from(200));
    assert!(LmiClaim::certify(&pb, &bad).unwrap().is_err());
}

#[test]
fn solver_claim_with_full_p_rejects_every_tampering() {
    // A non-diagonal Metzler–Hurwitz E gives a P with nonzero off-diagonal entries.
    let e = RMat::parse(&[&["-3", "1"], &["2", "-4"]]).unwrap();
    let pb = LmiProblem::new(e, q("1/2"), q("1/4")).unwrap();
    let out = certify(&pb, &CertifySettings::default()).unwrap();
    let cert = out.verdict.certificate().expect("certified");
    assert!(cert.p[(0, 1)] != 0);
    let claim = LmiClaim::from_certificate(&pb, cert).unwrap();
    assert_tamper_evident(&claim);
    // Interval-path certificates are not stored as claims (no pivots to re-check).
    let vi = verify_interval(&pb, &cert.p).unwrap();
    assert!(matches!(
        LmiClaim::from_certificate(&pb, vi.certificate().unwrap()),
        Err(ClaimError::NotExact)
    ));
}

#[test]
fn auto_path_switches_at_the_documented_size() {
    assert_eq!(VerifyPath::Auto.resolve(EXACT_MAX_SIZE), VerifyPath::Exact);
    assert_eq!(
        VerifyPath::Auto.resolve(EXACT_MAX_SIZE + 1),
        VerifyPath::Interval
    );
    assert_eq!(VerifyPath::Exact.resolve(1000), VerifyPath::Exact);
}

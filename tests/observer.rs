//! Observer issue: exact design claims, refusals, containment, erratum E2.

use gtrack::exact::char_poly;
use gtrack::exact::{RMat, Rational};
use gtrack::interval::{from_rational, Interval};
use gtrack::observer::hull::{certify_hull, check_hull_certificate, HullSettings, HullSpec};
use gtrack::observer::{
    certify, optimize, optimized_gain, optimized_hull_gain, place_poles, pole_polynomial, Formulas,
    IntervalObserver, Observer, ObserverMatrices, ObserverSpec, OptimizeError, OptimizeSettings,
    Optimized, PlaceError, Pole, RBox,
};
use gtrack::sim::{run_containment, BoxSignal, LinearPlant, Pattern, TOLERANCE};
use gtrack::VerdictLabel;
use proptest::prelude::*;
use std::path::Path;

const PAPER_X: &str = include_str!("../examples/specs/paper-x.toml");

/// The paper spec without its `[lmi]` table (whose P belongs to the given G's ordering of E).
fn without_lmi(text: &str) -> String {
    text.split("[lmi]").next().unwrap().to_string()
}

fn spec(text: &str) -> ObserverSpec {
    ObserverSpec::from_toml(text, Path::new("test.toml")).unwrap()
}

fn q(s: &str) -> Rational {
    gtrack::exact::parse_rational(s).unwrap()
}

/// An observer of the spec's plant with the paper's formulas (`Formulas::PAPER` or
/// `PAPER_NOISE`).
fn paper_observer(s: &ObserverSpec, l: &RMat, g: &RMat, noise: &RBox, f: Formulas) -> Observer {
    let mx = ObserverMatrices {
        a: &s.a,
        b: &s.b,
        c: &s.c,
        l,
        g,
        h: &s.sample_period,
        noise,
    };
    Observer::new(&mx, f).unwrap()
}

fn claim<'a>(c: &'a gtrack::observer::Certification, name: &str) -> &'a gtrack::observer::Claim {
    c.claims
        .iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no claim {name}: {:?}", c.claims))
}

#[test]
fn paper_x_axis_certifies_with_hand_computed_widths() {
    let s = spec(PAPER_X);
    let c = certify(&s);
    assert!(c.all_certified(), "{:#?}", c.claims);
    let d = c.design.unwrap();
    assert_eq!(d.e, RMat::parse(&[&["-10", "0"], &["0", "-15"]]).unwrap());
    assert_eq!(d.r, RMat::parse(&[&["1", "1"], &["15", "10"]]).unwrap());
    assert_eq!(d.gl, RMat::parse(&[&["-20"], &["45"]]).unwrap());
    // By hand: c = |GB|·2 + |GL|·0.2 = [0.4 + 4, 0.4 + 9]; W_Z = [4.4/10, 9.4/15];
    // W_σ = |R| W_Z = [0.44 + 47/75, 6.6 + 94/15] = [16/15, 193/15].
    assert_eq!(d.width_z, vec![q("0.44"), q("47/75")]);
    assert_eq!(d.width_sigma, vec![q("16/15"), q("193/15")]);
    // Noise alone (docs/design.md §6): position width 1.0 m.
    let noise_only = PAPER_X.replace(
        r#"lower = ["-1"], upper = ["1"]"#,
        r#"lower = ["0"], upper = ["0"]"#,
    );
    let d0 = certify(&spec(&noise_only)).design.unwrap();
    assert_eq!(d0.width_sigma[0], q("1"));
    // The sampled-data width is certified and close to (slightly above) the continuous one.
    let sw = d.sampled_width_sigma.unwrap();
    assert!(
        sw[0] >= 16.0 / 15.0 * 0.99 && sw[0] < 16.0 / 15.0 * 1.05,
        "{sw:?}"
    );
}

#[test]
fn proposed_g_from_exact_eigenvectors() {
    let no_g = without_lmi(PAPER_X).replace(r#"G = [["-2", "0.2"], ["3", "-0.2"]]"#, "");
    let c = certify(&spec(&no_g));
    assert!(c.all_certified(), "{:#?}", c.claims);
    let d = c.design.unwrap();
    assert_eq!(d.g_source, gtrack::observer::GSource::ExactEigenvectors);
    assert_eq!(d.e, RMat::diagonal(&[q("-15"), q("-10")]));
}

#[test]
fn refusals_name_the_claim() {
    let cases = [
        // G = I: E = A − LC has E[1][0] = −150 < 0.
        (
            PAPER_X.replace(
                r#"G = [["-2", "0.2"], ["3", "-0.2"]]"#,
                r#"G = [["1", "0"], ["0", "1"]]"#,
            ),
            "E_metzler",
            VerdictLabel::Refuted,
        ),
        // L = [−1, 1]: det(sI − (A − LC)) = s² − s + 1, unstable.
        (
            PAPER_X.replace(r#"L = [["25"], ["150"]]"#, r#"L = [["-1"], ["1"]]"#),
            "A_minus_LC_hurwitz",
            VerdictLabel::Refuted,
        ),
        (
            PAPER_X.replace(
                r#"G = [["-2", "0.2"], ["3", "-0.2"]]"#,
                r#"G = [["1", "2"], ["2", "4"]]"#,
            ),
            "transform_invertible",
            VerdictLabel::Refuted,
        ),
        // A non-observable pair: C = [0, 1] sees only the velocity.
        (
            PAPER_X.replace(r#"C = [["1", "0"]]"#, r#"C = [["0", "1"]]"#),
            "observable",
            VerdictLabel::Refuted,
        ),
    ];
    for (text, name, verdict) in cases {
        let c = certify(&spec(&text));
        assert!(!c.all_certified());
        let cl = claim(&c, name);
        assert_eq!(cl.verdict, verdict, "{cl:?}");
    }
}

/// L = [2, 5] without G: s² + 2s + 5 has complex roots and no 2×2 Metzler transform exists;
/// the error hull certifies the envelope anyway, and the Metzler claim and the LMI (about E)
/// are reported as not available, with the reason.
#[test]
fn complex_spectrum_certifies_through_the_error_hull() {
    let text = PAPER_X
        .replace(r#"L = [["25"], ["150"]]"#, r#"L = [["2"], ["5"]]"#)
        .replace(r#"G = [["-2", "0.2"], ["3", "-0.2"]]"#, "");
    let c = certify(&spec(&text));
    assert!(c.all_certified(), "{:#?}", c.claims);
    assert!(c.design.is_none());
    let t = claim(&c, "transform");
    assert_eq!(t.verdict, VerdictLabel::NotAvailable, "{t:?}");
    assert!(t.detail.to_string().contains("complex"), "{}", t.detail);
    assert_eq!(claim(&c, "lmi").verdict, VerdictLabel::NotAvailable);
    let hull = claim(&c, "error_hull_width");
    assert_eq!(hull.verdict, VerdictLabel::Certified);
    // Within 5 % of the continuous-time floor 0.977 / 2.266 of this gain.
    let w = c.sampled_sigma_upper().unwrap();
    assert!(w[0] < 1.05 * 0.977 && w[1] < 1.05 * 2.266, "{w:?}");
    // A given G must still hold: a wrong one is refuted even though the hull certifies.
    let wrong = text.replace(
        "sample_period",
        "G = [[\"1\", \"0\"], [\"0\", \"1\"]]\nsample_period",
    );
    let c = certify(&spec(&wrong));
    assert!(!c.all_certified());
    assert_eq!(claim(&c, "E_metzler").verdict, VerdictLabel::Refuted);
}

#[test]
fn a_proposed_transform_that_fails_is_not_available_and_the_hull_certifies() {
    // Triple integrator with L = [6, 10, 4]: det(sI − (A − LC)) = (s + 2)(s² + 4s + 2), real
    // but irrational roots −2 ± √2, so the proposed G is snapped float eigenvectors and
    // E = G(A − LC)G⁻¹ is not exactly Metzler. That is gtrack's guess failing, not the user's
    // claim: the transform is not available, the hull certifies, and the certificate verifies.
    let text = CHAIN3
        .replace(
            r#"C = [["1", "0", "0"], ["0", "1", "0"]]"#,
            r#"C = [["1", "0", "0"]]"#,
        )
        .replace(
            r#"poles = ["-5", "-8", "-12"]"#,
            r#"L = [["6"], ["10"], ["4"]]"#,
        )
        .replace(
            r#"noise       = { lower = ["-0.05", "-0.02"], upper = ["0.05", "0.02"] }"#,
            r#"noise       = { lower = ["-0.05"], upper = ["0.05"] }"#,
        );
    let s = spec(&text);
    let c = certify(&s);
    assert!(c.all_certified(), "{:#?}", c.claims);
    assert_eq!(claim(&c, "transform").verdict, VerdictLabel::NotAvailable);
    assert!(claim(&c, "transform")
        .detail
        .to_string()
        .contains("no proposed G verified"));
    assert_eq!(
        claim(&c, "error_hull_width").verdict,
        VerdictLabel::Certified
    );
    let doc = gtrack::certificate::observer_certificate(&s, &c);
    assert!(gtrack::certificate::verify(&doc).unwrap().ok());
}

#[test]
fn pole_placement_is_exact() {
    let placed = without_lmi(PAPER_X)
        .replace(r#"L = [["25"], ["150"]]"#, r#"poles = ["-10", "-15"]"#)
        .replace(r#"G = [["-2", "0.2"], ["3", "-0.2"]]"#, "");
    let c = certify(&spec(&placed));
    assert!(c.all_certified(), "{:#?}", c.claims);
    assert_eq!(
        c.design.unwrap().l,
        RMat::parse(&[&["25"], &["150"]]).unwrap()
    );
}

fn noise_box(lo: &str, hi: &str) -> RBox {
    RBox::new(vec![q(lo)], vec![q(hi)]).unwrap()
}

/// Erratum E2: with the paper's G, L, no disturbance, an exact initial state and noise switching
/// between its bounds, the paper-mode envelope is violated; the certified one holds.
#[test]
fn erratum_e2_paper_mode_is_escaped() {
    let s = spec(PAPER_X);
    let zero = RBox::new(vec![q("0")], vec![q("0")]).unwrap();
    let sigma0 = RBox::new(vec![q("1"), q("2")], vec![q("1"), q("2")]).unwrap();
    let noise = noise_box("-0.1", "0.1");
    let l = s.l.clone().unwrap();
    let g = s.g.clone().unwrap();
    let delta = [from_rational(&q("0"))];
    // +0.1 for 0.8 s, then −0.1 for 0.2 s, repeated (h = 1 ms), 3 s in all; v ≡ 0.
    let pattern = Pattern::BangBang {
        high: 800,
        low: 200,
    };
    let run = |paper: bool| {
        let mut plant = LinearPlant::new(&s.a, &s.b, &s.c, &s.sample_period, &[1.0, 2.0]).unwrap();
        let mut dist = BoxSignal::new(&zero, Pattern::Zero, 1);
        let mut eta = BoxSignal::new(&noise, pattern.clone(), 2);
        let input = |_k: usize, _y: &[f64], v: &mut [f64]| v[0] = 0.0;
        if paper {
            let mut o = paper_observer(&s, &l, &g, &noise, Formulas::PAPER);
            run_containment(
                &mut o, &mut plant, &sigma0, &delta, &mut dist, &mut eta, 3000, input, TOLERANCE,
            )
            .unwrap()
        } else {
            let mx = ObserverMatrices {
                a: &s.a,
                b: &s.b,
                c: &s.c,
                l: &l,
                g: &g,
                h: &s.sample_period,
                noise: &noise,
            };
            let mut o = Observer::certified(&mx).unwrap();
            run_containment(
                &mut o, &mut plant, &sigma0, &delta, &mut dist, &mut eta, 3000, input, TOLERANCE,
            )
            .unwrap()
        }
    };
    let paper = run(true);
    let ours = run(false);
    println!(
        "E2: paper mode worst margin {:.4} m at sample {} (component {}), {} violating samples; certified worst margin {:.3e}",
        paper.worst_margin, paper.worst_sample, paper.worst_component, paper.violations, ours.worst_margin
    );
    assert!(
        paper.violations > 0 && paper.worst_margin < -0.01,
        "{paper:?}"
    );
    assert_eq!(ours.violations, 0, "{ours:?}");
    assert!(ours.worst_margin >= 0.0);
}

/// Erratum E2 alone: the certified sampled-data pipeline with only the noise term as printed
/// (`Formulas::PAPER_NOISE`) is escaped in the same setting, so E2 by itself is unsound (E12 is
/// not needed for the escape).
#[test]
fn erratum_e2_alone_is_escaped() {
    let s = spec(PAPER_X);
    let zero = RBox::new(vec![q("0")], vec![q("0")]).unwrap();
    let sigma0 = RBox::new(vec![q("1"), q("2")], vec![q("1"), q("2")]).unwrap();
    let noise = noise_box("-0.1", "0.1");
    let (l, g) = (s.l.clone().unwrap(), s.g.clone().unwrap());
    let mut plant = LinearPlant::new(&s.a, &s.b, &s.c, &s.sample_period, &[1.0, 2.0]).unwrap();
    let mut dist = BoxSignal::new(&zero, Pattern::Zero, 1);
    let mut eta = BoxSignal::new(
        &noise,
        Pattern::BangBang {
            high: 800,
            low: 200,
        },
        2,
    );
    let mut o = paper_observer(&s, &l, &g, &noise, Formulas::PAPER_NOISE);
    let res = run_containment(
        &mut o,
        &mut plant,
        &sigma0,
        &[from_rational(&q("0"))],
        &mut dist,
        &mut eta,
        3000,
        |_k: usize, _y: &[f64], v: &mut [f64]| v[0] = 0.0,
        TOLERANCE,
    )
    .unwrap();
    println!(
        "E2 alone: worst margin {:.4} m, {} violating samples",
        res.worst_margin, res.violations
    );
    assert!(res.violations > 0 && res.worst_margin < -0.01, "{res:?}");
}

/// The Z-box of (36) already fails in paper mode for constant noise at a bound.
#[test]
fn erratum_e2_z_box_fails_for_constant_noise() {
    let s = spec(PAPER_X);
    let noise = noise_box("-0.1", "0.1");
    let (l, g) = (s.l.clone().unwrap(), s.g.clone().unwrap());
    let mut o = paper_observer(&s, &l, &g, &noise, Formulas::PAPER);
    let sigma0 = RBox::new(vec![q("0"), q("0")], vec![q("0"), q("0")]).unwrap();
    let mut st = o.init(&sigma0);
    let delta = [from_rational(&q("0"))];
    // True σ ≡ 0 (v = 0, Δ = 0), so Z ≡ 0; y = η = +0.1.
    for _ in 0..2000 {
        o.step(&mut st, &[0.1], &[0.0], &delta).unwrap();
    }
    // Z̄₁ → −0.4 < 0 = Z₁: the upper bound is below the true value.
    assert!(st.z[0][1] < -0.3, "{st:?}");
}

/// Builds a random observable single-output plant of size n with a certified design.
fn random_design(n: usize, coeffs: &[i64], poles: &[i64], h_den: u32) -> String {
    // Companion form: x_{i}' = x_{i+1}, x_n' = −Σ a_i x_i; C = e₁ᵀ (observable), B = e_n.
    let mut a = vec![vec!["0".to_string(); n]; n];
    for (i, row) in a.iter_mut().enumerate().take(n - 1) {
        row[i + 1] = "1".into();
    }
    for j in 0..n {
        a[n - 1][j] = format!("{}", -coeffs[j]);
    }
    let fmt = |m: &Vec<Vec<String>>| {
        format!(
            "[{}]",
            m.iter()
                .map(|r| format!(
                    "[{}]",
                    r.iter()
                        .map(|x| format!("\"{x}\""))
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let mut b = vec![vec!["0".to_string()]; n];
    b[n - 1][0] = "1".into();
    let mut c = vec![vec!["0".to_string(); n]];
    c[0][0] = "1".into();
    let init_lo: Vec<String> = (0..n).map(|_| "\"-1\"".into()).collect();
    let init_hi: Vec<String> = (0..n).map(|_| "\"1\"".into()).collect();
    let p: Vec<String> = poles.iter().map(|x| format!("\"{x}\"")).collect();
    format!(
        "[plant]\nA = {}\nB = {}\nC = {}\n[observer]\npoles = [{}]\nsample_period = \"1/{h_den}\"\n[bounds]\ndisturbance = {{ lower = [\"-0.5\"], upper = [\"0.5\"] }}\nnoise = {{ lower = [\"-0.05\"], upper = [\"0.05\"] }}\ninitial = {{ lower = [{}], upper = [{}] }}\n",
        fmt(&a),
        fmt(&b),
        fmt(&c),
        p.join(", "),
        init_lo.join(", "),
        init_hi.join(", ")
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Random certified specs (n = 2, 3, 4), random admissible disturbance and noise sequences:
    /// the exact linear plant stays inside the certified envelope at every sample.
    #[test]
    fn containment_on_random_certified_specs(
        n in 2usize..=4,
        coeffs in proptest::collection::vec(-3i64..=3, 4),
        pole_set in proptest::sample::subsequence(vec![-2i64, -3, -4, -5, -6, -8, -10, -12], 4),
        seed in any::<u64>(),
        bang in any::<bool>(),
    ) {
        let poles = &pole_set[..n];
        let text = random_design(n, &coeffs[..n], poles, 1000);
        let s = spec(&text);
        let c = certify(&s);
        prop_assert!(c.all_certified(), "{:#?}", c.claims);
        let d = c.design.unwrap();
        let mx = ObserverMatrices { a: &s.a, b: &s.b, c: &s.c, l: &d.l, g: &d.g, h: &s.sample_period, noise: &s.noise };
        let mut o = Observer::certified(&mx).unwrap();
        let mut rng = gtrack::sim::SplitMix64::new(seed);
        let x0: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let mut plant = LinearPlant::new(&s.a, &s.b, &s.c, &s.sample_period, &x0).unwrap();
        let pattern = if bang { Pattern::BangBang { high: 37, low: 11 } } else { Pattern::RandomHold { max_hold: 50 } };
        let mut dist = BoxSignal::new(&s.disturbance, pattern.clone(), seed ^ 1);
        let mut eta = BoxSignal::new(&s.noise, pattern, seed ^ 2);
        let delta: Vec<Interval> = vec![from_rational(&s.disturbance.lower[0]).convex_hull(from_rational(&s.disturbance.upper[0]))];
        // A stabilizing-ish input from the measurement keeps states moderate.
        let input = |k: usize, y: &[f64], v: &mut [f64]| v[0] = (k as f64 * 0.01).sin() - 0.5 * y[0];
        let r = run_containment(&mut o, &mut plant, &s.initial, &delta, &mut dist, &mut eta, 1500, input, TOLERANCE).unwrap();
        prop_assert_eq!(r.violations, 0, "{:?}", r);
    }
}

/// The optimizer on `s` with `weights`, and the checks every winner must pass: its poles
/// keep |λ|·h ≤ 1/5 exactly, its L has exactly those poles, its hull record passes the
/// independent checker with the majorant, and its objective is below the reference gain's.
fn optimized(s: &ObserverSpec, weights: Option<Vec<f64>>) -> Optimized {
    let settings = OptimizeSettings {
        weights,
        ..OptimizeSettings::default()
    };
    let opt = optimize(s, &settings).unwrap();
    let poles = opt.spec.poles.clone().unwrap();
    let limit = q("0.2") / &s.sample_period;
    for p in &poles {
        assert!(
            p.re < 0 && p.modulus_squared() <= Rational::from(&limit * &limit),
            "{p}"
        );
    }
    assert_eq!(opt.winner.poles.as_ref(), Some(&poles));
    let h = s.a.sub(&opt.winner.l.mul(&s.c).unwrap()).unwrap();
    assert_eq!(char_poly(&h).unwrap(), pole_polynomial(&poles).unwrap());
    assert_eq!(opt.hull.spec().l, opt.winner.l);
    assert!(opt.hull.majorant().is_some());
    let hull_spec = HullSpec::from_observer_spec(&ObserverSpec {
        l: Some(opt.winner.l.clone()),
        poles: None,
        ..s.clone()
    })
    .unwrap();
    let checked = check_hull_certificate(&hull_spec, &opt.hull.certificate());
    assert!(checked.is_certified(), "{checked:?}");
    for c in opt
        .reference
        .components
        .iter()
        .chain(&opt.winner.components)
    {
        assert!(c.lower <= c.upper && c.floor > 0.0, "{c:?}");
    }
    assert!(
        opt.winner.objective < opt.reference.objective,
        "{} vs {}",
        opt.winner.objective,
        opt.reference.objective
    );
    opt
}

#[test]
fn optimizer_beats_the_paper_gains_on_the_paper_bounds() {
    let s = spec(PAPER_X);
    // The reference is the paper's gain, certified at its error hull (0.26644 / 2.11840).
    let opt = optimized(&s, None);
    assert_eq!(opt.reference.l, s.l.clone().unwrap());
    let r = &opt.reference.components;
    assert!((r[0].upper - 0.26644).abs() < 1e-5 && (r[1].upper - 2.11840).abs() < 1e-5);
    assert_eq!(opt.reference.objective, 2.0);
    // The default objective weighs both components: both widths shrink here.
    let w = &opt.winner.components;
    assert!(w[0].upper < r[0].upper && w[1].upper < r[1].upper, "{w:?}");
    assert!(
        opt.certification.all_certified(),
        "{:#?}",
        opt.certification.claims
    );
    // Every other section is kept; the [lmi] table keeps δ, γ, Q and its structure, not P.
    assert!(opt.lmi_p_dropped);
    let lmi = opt.spec.lmi.as_ref().unwrap();
    assert!(lmi.p.is_none() && lmi.delta == s.lmi.as_ref().unwrap().delta);
    assert_eq!(
        (&opt.spec.disturbance, &opt.spec.noise, &opt.spec.initial),
        (&s.disturbance, &s.noise, &s.initial)
    );
    assert_eq!((&opt.spec.rate, &opt.spec.input), (&s.rate, &s.input));
    let text = opt.spec_toml();
    assert!(text.contains("the given P belonged to the old E"), "{text}");
    assert_eq!(spec(&text), opt.spec);
    // Position alone, velocity alone: each beats the paper gain on its own component.
    for (i, weights) in [(0, vec![1.0, 0.0]), (1, vec![0.0, 1.0])] {
        let o = optimized(&s, Some(weights));
        let (wi, ri) = (
            o.winner.components[i].upper,
            o.reference.components[i].upper,
        );
        assert!(wi < ri, "component {i}: optimized {wi} vs paper {ri}");
        assert_eq!(o.winner.objective, wi / ri);
    }
}
#[test]
fn the_velocity_optimum_of_paper_x_is_an_underdamped_pair() {
    let s = spec(PAPER_X);
    let opt = optimized(&s, Some(vec![0.0, 1.0]));
    let poles = opt.spec.poles.clone().unwrap();
    assert!(poles.iter().all(|p| !p.is_real()), "{poles:?}");
    // The imaginary part matters: the real double pole with the same real part is wider.
    let alpha = poles[0].re.clone();
    let double = ObserverSpec {
        l: Some(place_poles(&s.a, &s.c, &[Pole::real(alpha.clone()), Pole::real(alpha)]).unwrap()),
        poles: None,
        g: None,
        ..s.clone()
    };
    let settings = HullSettings {
        majorant: None,
        ..HullSettings::default()
    };
    let real = certify_hull(&HullSpec::from_observer_spec(&double).unwrap(), &settings).unwrap();
    let (pair_w, real_w) = (
        opt.winner.components[1].upper,
        real.widths().ultimate_upper[1],
    );
    assert!(
        pair_w < real_w,
        "pair {pair_w} vs double real pole {real_w}"
    );
    // The optimized spec writes the pair back and reads it back to an equal spec.
    let text = opt.spec_toml();
    assert!(text.contains("i\", \""), "{text}");
    assert_eq!(spec(&text), opt.spec);
    // certify places the same L exactly (claim `gain`); for a 2 × 2 complex spectrum no
    // Metzler transform exists, and the claim says so.
    let c = &opt.certification;
    assert_eq!(claim(c, "gain").verdict, VerdictLabel::Certified);
    let gain = claim(c, "gain").detail.to_string();
    assert!(gain.contains(&poles[1].to_decimal(10)), "{gain}");
    assert!(claim(c, "transform")
        .detail
        .to_string()
        .contains("complex spectrum"));
}

const CHAIN3: &str = include_str!("../examples/specs/chain3-two-outputs.toml");

#[test]
fn two_output_chain_certifies_end_to_end_with_a_placed_rank_one_gain() {
    let s = spec(CHAIN3);
    assert_eq!((s.n(), s.c.rows()), (3, 2));
    let c = certify(&s);
    assert!(c.all_certified(), "{:#?}", c.claims);
    let d = c.design.as_ref().unwrap();
    // w = e₁ observes the chain alone, so L = L₁e₁ᵀ: the velocity column is 0.
    assert!((0..3).all(|i| d.l[(i, 1)] == 0), "{}", d.l);
    assert_eq!(claim(&c, "gain").verdict, VerdictLabel::Certified);
    let h = s.a.sub(&d.l.mul(&s.c).unwrap()).unwrap();
    assert_eq!(
        char_poly(&h).unwrap(),
        pole_polynomial(s.poles.as_ref().unwrap()).unwrap()
    );
    // The certificate records the poles and re-verifies from its inputs alone.
    let doc = gtrack::certificate::observer_certificate(&s, &c);
    let rep = gtrack::certificate::verify(&doc).unwrap();
    assert!(rep.ok(), "{:?}", rep.checks);
    // Its error hull certifies as well.
    let hull_spec = HullSpec::from_observer_spec(&ObserverSpec {
        l: Some(d.l.clone()),
        poles: None,
        ..s.clone()
    })
    .unwrap();
    assert!(certify_hull(&hull_spec, &HullSettings::default()).is_ok());
}

#[test]
fn placement_with_several_outputs_is_exact_for_real_and_complex_poles() {
    let p = |list: &[&str]| -> Vec<Pole> { list.iter().map(|x| Pole::parse(x).unwrap()).collect() };
    let chain = spec(CHAIN3);
    for poles in [
        p(&["-1", "-2", "-3"]),
        p(&["-7", "-2+3i", "-2-3i"]),
        p(&["-4", "-4", "-4"]),
    ] {
        let l = place_poles(&chain.a, &chain.c, &poles).unwrap();
        let h = chain.a.sub(&l.mul(&chain.c).unwrap()).unwrap();
        assert_eq!(
            char_poly(&h).unwrap(),
            pole_polynomial(&poles).unwrap(),
            "{poles:?}"
        );
    }
    // Velocity measured first, position second: velocity alone does not observe the position,
    // so w = e₂ and the first column of L is 0.
    let a = RMat::parse(&[&["0", "1"], &["0", "0"]]).unwrap();
    let c = RMat::parse(&[&["0", "1"], &["1", "0"]]).unwrap();
    let poles = p(&["-3+1/2i", "-3-1/2i"]);
    let l = place_poles(&a, &c, &poles).unwrap();
    assert!(l[(0, 0)] == 0 && l[(1, 0)] == 0 && l[(0, 1)] == 6, "{l}");
    let h = a.sub(&l.mul(&c).unwrap()).unwrap();
    assert_eq!(char_poly(&h).unwrap(), pole_polynomial(&poles).unwrap());
    // Two decoupled integrators each measured: observable, but no single combination
    // observes them (A = 0 is not cyclic), so rank-one placement is refused, by name.
    let zero = RMat::zeros(2, 2);
    let e = place_poles(&zero, &RMat::identity(2), &p(&["-1", "-2"])).unwrap_err();
    assert!(
        matches!(e, PlaceError::NoObservableCombination { .. }),
        "{e}"
    );
    assert!(e.to_string().contains("give L instead"));
    // Unpaired complex poles are refused before anything is placed.
    let e = place_poles(&a, &c, &p(&["-1+1i", "-2"])).unwrap_err();
    assert!(e.to_string().contains("no conjugate"), "{e}");
}

#[test]
fn optimized_gain_returns_the_certified_winner_without_the_spec() {
    // A mixed objective; the library entry point for a closed loop that picks its gain.
    let s = spec(PAPER_X);
    let settings = OptimizeSettings {
        weights: Some(vec![1.0, 0.5]),
        ..OptimizeSettings::default()
    };
    let g = optimized_gain(&s, &settings).unwrap();
    assert_eq!(g.weights, vec![1.0, 0.5]);
    // One output: the gain is placed at poles (no entry search).
    let poles = g.poles.clone().expect("p = 1: a placed gain");
    assert_eq!(g.winner.poles, g.poles);
    assert_eq!((&g.winner.l, &g.hull.spec().l), (&g.l, &g.l));
    let limit = q("0.2") / &s.sample_period;
    assert!(poles
        .iter()
        .all(|p| p.re < 0 && p.modulus_squared() <= Rational::from(&limit * &limit)));
    let h = s.a.sub(&g.l.mul(&s.c).unwrap()).unwrap();
    assert_eq!(char_poly(&h).unwrap(), pole_polynomial(&poles).unwrap());
    // The hull is the fully certified one and passes the independent checker.
    assert!(g.hull.majorant().is_some());
    let hull_spec = HullSpec::from_observer_spec(&ObserverSpec {
        l: Some(g.l.clone()),
        poles: None,
        ..s.clone()
    })
    .unwrap();
    assert!(check_hull_certificate(&hull_spec, &g.hull.certificate()).is_certified());
    // The objective is J of the hull's own widths, below the paper gain's 1.5.
    let (w, r) = (&g.winner.components, &g.reference.components);
    let j = w[0].upper / r[0].upper + 0.5 * w[1].upper / r[1].upper;
    assert!(
        (g.winner.objective - j).abs() < 1e-12,
        "{} vs {j}",
        g.winner.objective
    );
    assert_eq!(g.reference.objective, 1.5);
    assert!(g.winner.objective < 1.5, "{}", g.winner.objective);
    assert_eq!(w[0].upper, g.hull.widths().ultimate_upper[0]);
    // The same search as `optimize`: the same winner.
    let o = optimize(&s, &settings).unwrap();
    assert_eq!((&o.winner.l, o.evaluated), (&g.l, g.evaluated));
    // From the hull inputs alone (G, rate and [lmi] play no part in the search): the same
    // winner, its hull certified for the same plant and boxes.
    let reference = HullSpec::from_observer_spec(&s).unwrap();
    let from_hull = optimized_hull_gain(&reference, &settings).unwrap();
    assert_eq!(from_hull.l, g.l);
    assert_eq!(
        from_hull.hull.spec(),
        &HullSpec {
            l: g.l.clone(),
            ..reference
        }
    );
}

#[test]
fn the_optimizer_handles_two_outputs() {
    let s = spec(CHAIN3);
    // Half the budget places rank-one gains at poles (they read the position only), the other
    // half moves every entry of L from the best of them.
    let settings = OptimizeSettings {
        max_evaluations: 120,
        ..OptimizeSettings::default()
    };
    let opt = optimize(&s, &settings).unwrap();
    assert!(opt.budget_exhausted && opt.evaluated == 120);
    assert!(opt.winner.objective < opt.reference.objective);
    assert_eq!(opt.winner.components.len(), 3);
    // The entry search won (it replaces the placed winner only when it certifies a smaller
    // objective): no placed poles, and the velocity measurement is used.
    assert_eq!(opt.winner.poles, None);
    assert!(
        (0..3).any(|i| opt.winner.l[(i, 1)] != 0),
        "{}",
        opt.winner.l
    );
    // The optimized spec carries the gain itself, and certify proves A − LC Hurwitz exactly.
    assert_eq!(opt.spec.l.as_ref(), Some(&opt.winner.l));
    assert!(opt.spec.poles.is_none());
    let hurwitz = opt
        .certification
        .claims
        .iter()
        .find(|c| c.name == "A_minus_LC_hurwitz")
        .expect("the Hurwitz claim");
    assert_eq!(hurwitz.verdict, VerdictLabel::Certified);
}

#[test]
fn bad_weights_are_refused_by_name() {
    let s = spec(PAPER_X);
    for (weights, needle) in [
        (vec![1.0], "1 weights given, the state has n = 2"),
        (vec![1.0, -0.5], "weight 1 = -0.5"),
        (vec![f64::NAN, 1.0], "weight 0 = NaN"),
        (vec![0.0, 0.0], "every weight is 0"),
    ] {
        let settings = OptimizeSettings {
            weights: Some(weights),
            ..OptimizeSettings::default()
        };
        let e = optimize(&s, &settings).unwrap_err();
        assert!(
            matches!(e, OptimizeError::Weights(_)) && e.to_string().contains(needle),
            "{e}"
        );
    }
    // The command line: exit 2 with the reason, before any search.
    let gtrack = |args: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_gtrack"))
            .args(args)
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/specs/paper-x.toml");
    for (weights, needle) in [
        ("1,x", "--weights: `x` is not a finite number"),
        ("1,0,1", "weights: 3 weights given, the state has n = 2"),
        ("0,0", "every weight is 0"),
        ("1,-1", "weight 1 = -1"),
        ("-1,1", "weight 0 = -1"),
    ] {
        let (code, err) = gtrack(&["design", path, "--optimize", "--weights", weights]);
        assert_eq!(code, Some(2), "{err}");
        assert!(err.contains(needle), "{weights}: {err}");
    }
}

#[test]
fn bad_complex_pole_syntax_is_refused_with_file_key_and_value() {
    let base = without_lmi(PAPER_X).replace(r#"G = [["-2", "0.2"], ["3", "-0.2"]]"#, "");
    for (poles, key, needle) in [
        (
            r#"["-6.35+3.7j", "-6.35-3.7i"]"#,
            "observer.poles[0]",
            "is not a pole",
        ),
        (
            r#"["-6.35+3.7i", "-6.35+3.7i"]"#,
            "observer.poles",
            "no conjugate",
        ),
        (
            r#"["-6.35+0i", "-6.35-0i"]"#,
            "observer.poles[0]",
            "imaginary part is 0",
        ),
        (
            r#"["3.7i", "-3.7i"]"#,
            "observer.poles[0]",
            "needs a real part",
        ),
    ] {
        let text = base.replace(r#"L = [["25"], ["150"]]"#, &format!("poles = {poles}"));
        let e = ObserverSpec::from_toml(&text, Path::new("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("c.toml: ") && e.contains(&format!("key `{key}`")) && e.contains(needle),
            "{poles}: {e}"
        );
    }
}

#[test]
fn run_matches_repeated_steps_and_checks_lengths() {
    let s = spec(PAPER_X);
    let (l, g) = (s.l.clone().unwrap(), s.g.clone().unwrap());
    let mx = ObserverMatrices {
        a: &s.a,
        b: &s.b,
        c: &s.c,
        l: &l,
        g: &g,
        h: &s.sample_period,
        noise: &s.noise,
    };
    let mut o = Observer::certified(&mx).unwrap();
    let d = vec![from_rational(&q("-1")).convex_hull(from_rational(&q("1")))];
    let ys: Vec<Vec<f64>> = (0..50).map(|k| vec![(k as f64 * 0.01).sin()]).collect();
    let vs = vec![vec![0.2]; 50];
    let ds = vec![d.clone(); 50];
    let env = o.run(&s.initial, &ys, &vs, &ds).unwrap();
    assert_eq!(env.len(), 51);
    let mut o2 = Observer::certified(&mx).unwrap();
    let mut st = o2.initial_state(&s.initial);
    for k in 0..50 {
        o2.step(&mut st, &ys[k], &vs[k], &ds[k]).unwrap();
    }
    let mut last = vec![from_rational(&q("0")); 2];
    o2.sigma_envelope(&st, &mut last);
    assert_eq!(env[50], last);
    assert!(o.run(&s.initial, &ys, &vs[..3], &ds).is_err());
}

/// The fast kernel of `step` and the all-inari `step_inari` compute the same enclosure up to
/// rounding: over 3000 steps with moving inputs the ends stay within 1e−9 relative of each other
/// (both are sound; they differ only in one-ulp roundings, `proofs/fast-kernel.md`).
#[test]
fn fast_step_agrees_with_inari_step() {
    let s = spec(PAPER_X);
    let (l, g) = (s.l.clone().unwrap(), s.g.clone().unwrap());
    let mx = ObserverMatrices {
        a: &s.a,
        b: &s.b,
        c: &s.c,
        l: &l,
        g: &g,
        h: &s.sample_period,
        noise: &s.noise,
    };
    let mut fast = Observer::certified(&mx).unwrap();
    let mut slow = Observer::certified(&mx).unwrap();
    let (mut sf, mut ss) = (
        fast.initial_state(&s.initial),
        slow.initial_state(&s.initial),
    );
    let mut worst = 0.0f64;
    for k in 0..3000 {
        let t = k as f64 * 1e-3;
        let y = [(3.0 * t).sin() + 0.05 * (40.0 * t).cos()];
        let v = [2.0 * (2.0 * t).cos()];
        let d = [from_rational(&q("-1/3")).convex_hull(from_rational(&q("1/2")))];
        fast.step(&mut sf, &y, &v, &d).unwrap();
        slow.step_inari(&mut ss, &y, &v, &d).unwrap();
        for (a, b) in sf.z_box().iter().zip(&ss.z_box()) {
            let scale = 1.0 + a.mag();
            worst = worst
                .max((a.inf() - b.inf()).abs() / scale)
                .max((a.sup() - b.sup()).abs() / scale);
        }
    }
    println!("fast vs inari step: worst relative end difference {worst:.3e}");
    assert!(worst < 1e-9, "{worst:e}");
    assert!(sf
        .z_box()
        .iter()
        .zip(&ss.z_box())
        .all(|(a, b)| a != &Interval::ENTIRE && b.wid() > 0.0));
}

/// A non-diagonal Metzler E = [[−10, 1], [0, −15]] (G = [[1, 0], [−15, 1]], GL = [25, −225]ᵀ
/// of mixed sign, Φ, Γ₀, Γ₁ by the Van Loan route). The one step in the fast arithmetic ran and
/// stays close to the same step in inari (both use the fused Γ₀GL·(y − [η]), which keeps the
/// correlation of the two Z components through the one noise value η_k, constant over the
/// period, so fusing is exact). Both contain the truth over a bang-bang disturbance run.
#[test]
fn fast_step_agrees_with_inari_for_non_diagonal_e() {
    let s = spec(PAPER_X);
    let l = RMat::parse(&[&["25"], &["150"]]).unwrap();
    let g = RMat::parse(&[&["1", "0"], &["-15", "1"]]).unwrap();
    let mx = ObserverMatrices {
        a: &s.a,
        b: &s.b,
        c: &s.c,
        l: &l,
        g: &g,
        h: &s.sample_period,
        noise: &s.noise,
    };
    let mut fast = Observer::certified(&mx).unwrap();
    let mut slow = fast.clone();
    let (mut sf, mut ss) = (
        fast.initial_state(&s.initial),
        slow.initial_state(&s.initial),
    );
    let (mut worst, mut tighter) = (0.0f64, 0.0f64);
    for k in 0..2000 {
        let t = k as f64 * 1e-3;
        let y = [(2.0 * t).sin()];
        let v = [(5.0 * t).cos()];
        let d = [from_rational(&q("-1/2")).convex_hull(from_rational(&q("1/4")))];
        fast.step(&mut sf, &y, &v, &d).unwrap();
        slow.step_inari(&mut ss, &y, &v, &d).unwrap();
        for (a, b) in sf.z_box().iter().zip(&ss.z_box()) {
            let scale = 1.0 + b.mag();
            worst = worst
                .max((a.inf() - b.inf()).abs() / scale)
                .max((a.sup() - b.sup()).abs() / scale);
            tighter = tighter
                .max((a.inf() - b.inf()) / scale)
                .max((b.sup() - a.sup()) / scale);
        }
    }
    println!("non-diagonal E: worst relative difference {worst:.3e}, most tighter {tighter:.3e}");
    assert!(worst > 0.0, "the fast kernel did not run");
    assert!(worst < 1e-2, "{worst:e} {tighter:e}");
    // Containment of the true state with this G (disturbance switching between its bounds).
    let zero_in = RBox::new(vec![q("-1/2")], vec![q("1/4")]).unwrap();
    let mut plant = LinearPlant::new(&s.a, &s.b, &s.c, &s.sample_period, &[1.0, 2.0]).unwrap();
    let mut dist = BoxSignal::new(&zero_in, Pattern::BangBang { high: 37, low: 23 }, 3);
    let mut eta = BoxSignal::new(&s.noise, Pattern::BangBang { high: 50, low: 70 }, 4);
    let sigma0 = RBox::new(vec![q("1"), q("2")], vec![q("1"), q("2")]).unwrap();
    let res = run_containment(
        &mut fast,
        &mut plant,
        &sigma0,
        &[from_rational(&q("-1/2")).convex_hull(from_rational(&q("1/4")))],
        &mut dist,
        &mut eta,
        3000,
        |k: usize, _y: &[f64], v: &mut [f64]| v[0] = (k as f64 * 3e-3).sin(),
        TOLERANCE,
    )
    .unwrap();
    assert_eq!(res.violations, 0, "{res:?}");
}

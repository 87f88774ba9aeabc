//! Property tests of the exact layer (`gtrack::exact`): every identity is checked exactly on
//! random rational inputs, and every predicate is compared with an independent construction.

use gtrack::exact::{
    char_poly, check_hurwitz_witness, metzler, metzler_hurwitz, parse_rational, positive_definite,
    quadratic_form, rational_to_string, routh_hurwitz_matrix, routh_hurwitz_poly, ExactError, Poly,
    RMat, Rational,
};
use gtrack::Verdict;
use proptest::prelude::*;
use rug::ops::Pow;
use rug::Integer;

const CASES: u32 = 256;

/// p/q with |p| ≤ `num`, 1 ≤ q ≤ `den`.
fn rational(num: i64, den: i64) -> impl Strategy<Value = Rational> {
    (-num..=num, 1..=den).prop_map(|(p, q)| Rational::from((p, q)))
}

fn matrix(rows: usize, cols: usize, num: i64, den: i64) -> impl Strategy<Value = RMat> {
    proptest::collection::vec(rational(num, den), rows * cols).prop_map(move |v| {
        RMat::from_rows(v.chunks(cols).map(<[Rational]>::to_vec).collect()).unwrap()
    })
}

fn square(max_n: usize, num: i64, den: i64) -> impl Strategy<Value = RMat> {
    (1..=max_n).prop_flat_map(move |n| matrix(n, n, num, den))
}

fn two_square(max_n: usize) -> impl Strategy<Value = (RMat, RMat)> {
    (1..=max_n).prop_flat_map(|n| (matrix(n, n, 9, 5), matrix(n, n, 9, 5)))
}

fn trace(a: &RMat) -> Rational {
    (0..a.rows()).map(|i| a[(i, i)].clone()).sum()
}

/// p(A) by Horner's rule, exactly.
fn poly_at_matrix(p: &Poly, a: &RMat) -> RMat {
    let n = a.rows();
    let mut acc = RMat::zeros(n, n);
    for c in p.coeffs.iter().rev() {
        acc = acc
            .mul(a)
            .unwrap()
            .add(&RMat::identity(n).scale(c))
            .unwrap();
    }
    acc
}

/// Multiplies two polynomials (coefficients lowest degree first).
fn poly_mul(a: &Poly, b: &Poly) -> Poly {
    let mut c = vec![Rational::new(); a.coeffs.len() + b.coeffs.len() - 1];
    for (i, x) in a.coeffs.iter().enumerate() {
        for (j, y) in b.coeffs.iter().enumerate() {
            c[i + j] += Rational::from(x * y);
        }
    }
    Poly { coeffs: c }
}

/// Leading principal minors all > 0 (Sylvester's criterion), computed by determinants.
fn sylvester_pd(a: &RMat) -> bool {
    (1..=a.rows()).all(|k| {
        let rows: Vec<Vec<Rational>> = (0..k).map(|i| a.row(i)[..k].to_vec()).collect();
        RMat::from_rows(rows).unwrap().det().unwrap() > 0
    })
}

fn symmetric(n: usize) -> impl Strategy<Value = RMat> {
    matrix(n, n, 6, 3).prop_map(|b| b.add(&b.transpose()).unwrap())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// A⁻¹ is a two-sided inverse whenever det A ≠ 0, and inverse fails exactly when det A = 0.
    #[test]
    fn inverse_is_two_sided(a in square(5, 12, 7)) {
        let n = a.rows();
        let det = a.det().unwrap();
        match a.inverse() {
            Ok(inv) => {
                prop_assert!(det != 0);
                prop_assert_eq!(inv.mul(&a).unwrap(), RMat::identity(n));
                prop_assert_eq!(a.mul(&inv).unwrap(), RMat::identity(n));
                prop_assert_eq!(inv.det().unwrap() * &det, Rational::from(1));
            }
            Err(ExactError::Singular { .. }) => prop_assert_eq!(det, 0),
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }

    /// A matrix with a planted linear dependency is singular: det = 0 and no inverse.
    #[test]
    fn planted_dependency_is_singular(
        a in (2..=5usize).prop_flat_map(|n| matrix(n, n, 9, 4)),
        weights in proptest::collection::vec(rational(5, 3), 5),
        target in 0..5usize,
    ) {
        let n = a.rows();
        let t = target % n;
        let mut rows: Vec<Vec<Rational>> = (0..n).map(|i| a.row(i).to_vec()).collect();
        let mut comb = vec![Rational::new(); n];
        for (i, row) in rows.iter().enumerate() {
            if i != t {
                for (c, x) in comb.iter_mut().zip(row) {
                    *c += Rational::from(x * &weights[i]);
                }
            }
        }
        rows[t] = comb;
        let s = RMat::from_rows(rows).unwrap();
        prop_assert_eq!(s.det().unwrap(), 0);
        let singular = matches!(s.inverse(), Err(ExactError::Singular { .. }));
        prop_assert!(singular);
        let b = RMat::column(vec![Rational::from(1); n]);
        prop_assert!(s.solve(&b).is_err());
    }

    /// solve(A, b) satisfies A x = b.
    #[test]
    fn solve_solves(a in square(4, 9, 5), b in proptest::collection::vec(rational(9, 5), 4)) {
        let n = a.rows();
        let b = RMat::column(b[..n].to_vec());
        if let Ok(x) = a.solve(&b) {
            prop_assert_eq!(a.mul(&x).unwrap(), b);
        } else {
            prop_assert_eq!(a.det().unwrap(), 0);
        }
    }

    /// det(AB) = det A · det B, det Aᵀ = det A, det(cA) = cⁿ det A.
    #[test]
    fn det_is_multiplicative((a, b) in two_square(5), c in rational(7, 3)) {
        let n = a.rows();
        let (da, db) = (a.det().unwrap(), b.det().unwrap());
        prop_assert_eq!(a.mul(&b).unwrap().det().unwrap(), Rational::from(&da * &db));
        prop_assert_eq!(a.transpose().det().unwrap(), da.clone());
        prop_assert_eq!(a.scale(&c).det().unwrap(), c.pow(n as u32) * &da);
    }

    /// Cayley–Hamilton: p(A) = 0 exactly for p = det(sI − A); p is monic, c_{n−1} = −tr A,
    /// c₀ = (−1)ⁿ det A; and p is invariant under similarity.
    #[test]
    fn cayley_hamilton((a, t) in two_square(5)) {
        let n = a.rows();
        let p = char_poly(&a).unwrap();
        prop_assert_eq!(p.degree(), n);
        prop_assert_eq!(&p.coeffs[n], &Rational::from(1));
        prop_assert_eq!(&p.coeffs[n - 1], &(-trace(&a)));
        let sign = if n % 2 == 0 { 1 } else { -1 };
        prop_assert_eq!(&p.coeffs[0], &(Rational::from(sign) * a.det().unwrap()));
        prop_assert_eq!(poly_at_matrix(&p, &a), RMat::zeros(n, n));
        if let Ok(ti) = t.inverse() {
            let similar = t.mul(&a).unwrap().mul(&ti).unwrap();
            prop_assert_eq!(char_poly(&similar).unwrap(), p);
        }
    }

    /// The characteristic polynomial of a triangular matrix vanishes at its diagonal entries.
    #[test]
    fn char_poly_vanishes_at_eigenvalues(a in square(5, 9, 4)) {
        let n = a.rows();
        let mut u = a.clone();
        for i in 0..n {
            for j in 0..i {
                u[(i, j)] = Rational::new();
            }
        }
        let p = char_poly(&u).unwrap();
        let expected = Poly::from_roots(&(0..n).map(|i| u[(i, i)].clone()).collect::<Vec<_>>());
        prop_assert_eq!(&p, &expected);
        for i in 0..n {
            prop_assert_eq!(p.eval(&u[(i, i)]), 0);
        }
    }

    /// Routh–Hurwitz on lead·∏(s − rᵢ) with real rational roots: certified iff all rᵢ < 0,
    /// refuted otherwise (never inconclusive), whatever the sign of the leading coefficient.
    #[test]
    fn routh_agrees_with_real_roots(
        roots in proptest::collection::vec(rational(6, 4), 1..=7),
        lead in rational(5, 3).prop_filter("nonzero", |x| *x != 0),
    ) {
        let mut p = Poly::from_roots(&roots);
        for c in &mut p.coeffs {
            *c *= &lead;
        }
        let stable = roots.iter().all(|r| *r < 0);
        // Regression: explicit trailing zero coefficients do not change the verdict (they used
        // to be read as "the zero polynomial").
        let mut padded = p.clone();
        padded.coeffs.extend([Rational::new(), Rational::new()]);
        prop_assert_eq!(routh_hurwitz_poly(&padded).label(), routh_hurwitz_poly(&p).label());
        let v = routh_hurwitz_poly(&p);
        prop_assert_eq!(v.is_certified(), stable, "{:?} roots {:?}", v, roots);
        prop_assert_eq!(v.is_refuted(), !stable);
        if let Verdict::Certified(c) = &v {
            prop_assert_eq!(c.first_column.len(), roots.len() + 1);
            prop_assert!(c.first_column.iter().all(|x| *x > 0));
        }
        if let Verdict::Refuted(r) = &v {
            prop_assert!(r.value <= 0);
            prop_assert_eq!(r.first_column.last(), Some(&r.value));
        }
    }

    /// Routh–Hurwitz with complex pairs: (s² + 2as + a² + b²) has roots −a ± ib, so the product
    /// with real factors is Hurwitz iff every a > 0 and every real root < 0.
    #[test]
    fn routh_agrees_with_complex_pairs(
        real in proptest::collection::vec(rational(6, 3), 0..=3),
        pairs in proptest::collection::vec((rational(6, 3), rational(6, 3)
            .prop_filter("b != 0", |b| *b != 0)), 1..=3),
    ) {
        let mut p = Poly::from_roots(&real);
        for (a, b) in &pairs {
            let quad = Poly {
                coeffs: vec![
                    Rational::from(a.square_ref()) + Rational::from(b.square_ref()),
                    Rational::from(2) * a,
                    Rational::from(1),
                ],
            };
            p = poly_mul(&p, &quad);
        }
        let stable = real.iter().all(|r| *r < 0) && pairs.iter().all(|(a, _)| *a > 0);
        let v = routh_hurwitz_poly(&p);
        prop_assert_eq!(v.is_certified(), stable, "{:?}", v);
        prop_assert_eq!(v.is_refuted(), !stable);
    }

    /// For random Metzler matrices the witness test and Routh–Hurwitz agree, the witness passes
    /// the independent checker, and a tampered witness is rejected.
    #[test]
    fn metzler_hurwitz_agrees_with_routh(
        e in square(4, 12, 3),
        tamper in 0..4usize,
    ) {
        let n = e.rows();
        // Make it Metzler: off-diagonals |·|.
        let mut e = e;
        for i in 0..n {
            for j in 0..n {
                if i != j {
                    e[(i, j)] = Rational::from(e[(i, j)].abs_ref());
                }
            }
        }
        prop_assert!(metzler(&e).unwrap().is_certified());
        let routh = routh_hurwitz_matrix(&e).unwrap();
        let mh = metzler_hurwitz(&e).unwrap();
        prop_assert!(!matches!(mh, Verdict::Inconclusive { .. }), "{:?}", mh);
        prop_assert_eq!(mh.is_certified(), routh.is_certified(), "{:?} vs {:?}", mh, routh);
        if let Verdict::Certified(w) = &mh {
            prop_assert!(w.v.iter().all(|x| *x > 0));
            prop_assert!(w.ev.iter().all(|x| *x == -1));
            prop_assert!(check_hurwitz_witness(&e, &w.v).unwrap().is_ok());
            let mut bad = w.v.clone();
            let k = tamper % n;
            bad[k] = -bad[k].clone();
            prop_assert!(check_hurwitz_witness(&e, &bad).unwrap().is_err());
            bad[k] = Rational::new();
            prop_assert!(check_hurwitz_witness(&e, &bad).unwrap().is_err());
        }
    }

    /// metzler() agrees with a direct scan and names a genuinely negative off-diagonal entry.
    #[test]
    fn metzler_names_a_negative_entry(e in square(4, 3, 2)) {
        let n = e.rows();
        let negative = (0..n).flat_map(|i| (0..n).map(move |j| (i, j)))
            .find(|&(i, j)| i != j && e[(i, j)] < 0);
        match metzler(&e).unwrap() {
            Verdict::Certified(_) => prop_assert!(negative.is_none()),
            Verdict::Refuted(r) => {
                prop_assert_eq!(Some((r.row, r.col)), negative);
                prop_assert_eq!(&r.value, &e[(r.row, r.col)]);
                prop_assert!(r.value < 0);
                // The witness test refuses to decide for a non-Metzler matrix.
                let inconclusive = matches!(
                    metzler_hurwitz(&e).unwrap(), Verdict::Inconclusive { .. });
                prop_assert!(inconclusive);
                prop_assert!(check_hurwitz_witness(&e, &vec![Rational::from(1); n])
                    .unwrap().is_err());
            }
            other => prop_assert!(false, "{:?}", other),
        }
    }

    /// BᵀB + cI (c > 0) is certified positive definite; the pivot product is the determinant.
    #[test]
    fn gram_plus_shift_is_certified(
        (n, b) in (1..=5usize).prop_flat_map(|n| (Just(n), (1..=5usize)
            .prop_flat_map(move |k| matrix(k, n, 9, 4)))),
        c in (1i64..=20, 1i64..=50).prop_map(|(p, q)| Rational::from((p, q))),
    ) {
        let a = b.transpose().mul(&b).unwrap().add(&RMat::identity(n).scale(&c)).unwrap();
        match positive_definite(&a).unwrap() {
            Verdict::Certified(cert) => {
                prop_assert_eq!(cert.pivots.len(), n);
                prop_assert!(cert.pivots.iter().all(|p| *p > 0));
                prop_assert_eq!(&cert.min_pivot, cert.pivots.iter().min().unwrap());
                let prod: Rational = cert.pivots.iter().product();
                prop_assert_eq!(prod, a.det().unwrap());
            }
            other => prop_assert!(false, "{:?}", other),
        }
    }

    /// S − λuuᵀ with uᵀ(S − λuuᵀ)u ≤ 0 planted is refuted, and the witness x ≠ 0 satisfies
    /// xᵀAx = pivot ≤ 0 exactly.
    #[test]
    fn planted_negative_direction_is_refuted(
        (n, b) in (1..=5usize).prop_flat_map(|n| (Just(n), matrix(n, n, 9, 4))),
        u in proptest::collection::vec(rational(9, 4), 5)
            .prop_filter("u != 0", |u| u.iter().any(|x| *x != 0)),
        delta in (0i64..=8, 1i64..=4).prop_map(|(p, q)| Rational::from((p, q))),
    ) {
        let s = b.transpose().mul(&b).unwrap().add(&RMat::identity(n)).unwrap();
        let mut u = u[..n].to_vec();
        if u.iter().all(|x| *x == 0) {
            u[0] = Rational::from(1);
        }
        let usu = quadratic_form(&s, &u).unwrap();
        let uu: Rational = u.iter().map(|x| Rational::from(x.square_ref())).sum();
        let lambda = Rational::from(1 + &delta) * &usu / Rational::from(uu.square_ref());
        let uc = RMat::column(u.clone());
        let a = s.sub(&uc.mul(&uc.transpose()).unwrap().scale(&lambda)).unwrap();
        prop_assert_eq!(quadratic_form(&a, &u).unwrap(), -Rational::from(&delta * &usu));
        match positive_definite(&a).unwrap() {
            Verdict::Refuted(r) => {
                prop_assert!(r.pivot <= 0);
                prop_assert!(r.witness.iter().any(|x| *x != 0));
                prop_assert_eq!(&r.witness[r.index], &Rational::from(1));
                prop_assert_eq!(quadratic_form(&a, &r.witness).unwrap(), r.pivot.clone());
                prop_assert!(r.pivots.iter().all(|p| *p > 0));
                prop_assert_eq!(r.pivots.len(), r.index);
            }
            other => prop_assert!(false, "{:?}", other),
        }
    }

    /// For random symmetric matrices the LDLᵀ verdict agrees with Sylvester's criterion.
    #[test]
    fn ldlt_agrees_with_sylvester(a in (1..=5usize).prop_flat_map(symmetric),
                                  shift in 0i64..=30) {
        let n = a.rows();
        let a = a.add(&RMat::identity(n).scale(&Rational::from(shift))).unwrap();
        let v = positive_definite(&a).unwrap();
        prop_assert_eq!(v.is_certified(), sylvester_pd(&a), "{:?}", v);
        if let Verdict::Refuted(r) = &v {
            prop_assert_eq!(quadratic_form(&a, &r.witness).unwrap(), r.pivot.clone());
        }
    }

    /// Decimal text built from random digits, point position and exponent parses to exactly
    /// digits · 10^(exponent − fraction length).
    #[test]
    fn parse_decimal_is_exact(
        negative in any::<bool>(),
        plus in any::<bool>(),
        digits in "[0-9]{1,30}",
        point in 0..=30usize,
        exp in proptest::option::of(-60i32..=60),
        upper in any::<bool>(),
        signed_exp in any::<bool>(),
    ) {
        let pos = point.min(digits.len());
        let (int_part, frac_part) = digits.split_at(pos);
        let mut text = String::new();
        if negative {
            text.push('-');
        } else if plus {
            text.push('+');
        }
        text.push_str(int_part);
        if pos < digits.len() || point > digits.len() {
            text.push('.');
        }
        text.push_str(frac_part);
        if let Some(e) = exp {
            text.push(if upper { 'E' } else { 'e' });
            if signed_exp && e >= 0 {
                text.push('+');
            }
            text.push_str(&e.to_string());
        }
        let mantissa = Integer::from_str_radix(&digits, 10).unwrap();
        let scale = exp.unwrap_or(0) as i64 - frac_part.len() as i64;
        let ten = Integer::from(10);
        let mut expected = if scale >= 0 {
            Rational::from(mantissa * ten.pow(scale as u32))
        } else {
            Rational::from((mantissa, ten.pow((-scale) as u32)))
        };
        if negative {
            expected = -expected;
        }
        let parsed = parse_rational(&text);
        prop_assert_eq!(parsed.as_ref(), Ok(&expected), "text {}", text);
        // The canonical p/q text parses back to the same value.
        prop_assert_eq!(parse_rational(&rational_to_string(&expected)).unwrap(), expected);
        // Trailing garbage is an error naming the text.
        let bad = format!("{text}x");
        match parse_rational(&bad) {
            Err(e) => prop_assert!(e.to_string().contains(&bad)),
            Ok(v) => prop_assert!(false, "{} parsed as {}", bad, v),
        }
    }

    /// p/q text round-trips for large random numerators and denominators.
    #[test]
    fn fraction_text_round_trips(p in any::<i64>(), q in 1..=i64::MAX, scale in 0u32..=40) {
        let big = Integer::from(10).pow(scale);
        let x = Rational::from((Integer::from(p) * &big, Integer::from(q)));
        let s = rational_to_string(&x);
        prop_assert_eq!(parse_rational(&s).unwrap(), x.clone());
        prop_assert_eq!(parse_rational(&format!("{}/{}", x.numer(), x.denom())).unwrap(), x);
    }

    /// Binary64 matrices are read exactly and written back unchanged.
    #[test]
    fn f64_round_trip(v in proptest::collection::vec(-1e300f64..1e300, 6)) {
        let rows = vec![v[..3].to_vec(), v[3..].to_vec()];
        let m = RMat::from_f64_rows(&rows).unwrap();
        prop_assert_eq!(m.to_f64_rows(), rows);
    }
}

#[test]
fn sign_parts_reconstruct() {
    let a = RMat::parse(&[&["-2", "0.2", "0"], &["3", "-1/7", "5e-3"]]).unwrap();
    let (p, n) = (a.pos_part(), a.neg_part());
    assert!(p.is_nonnegative() && n.is_nonnegative());
    assert_eq!(p.sub(&n).unwrap(), a);
    assert_eq!(p.add(&n).unwrap(), a.abs());
    assert!(!a.is_nonnegative());
}

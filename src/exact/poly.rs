//! Characteristic polynomials and the exact Routh–Hurwitz test.

use super::matrix::{ExactError, RMat};
use crate::verdict::Verdict;
use rug::Rational;

/// A polynomial with exact rational coefficients, lowest degree first:
/// `coeffs[k]` multiplies `s^k`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Poly {
    /// Coefficients, constant term first. The last entry is the leading coefficient.
    pub coeffs: Vec<Rational>,
}

impl Poly {
    /// The polynomial ∏ (s − rᵢ), expanded exactly.
    pub fn from_roots(roots: &[Rational]) -> Poly {
        let mut c = vec![Rational::from(1)];
        for r in roots {
            let mut next = vec![Rational::new(); c.len() + 1];
            for (k, ck) in c.iter().enumerate() {
                next[k + 1] += ck;
                next[k] -= Rational::from(ck * r);
            }
            c = next;
        }
        Poly { coeffs: c }
    }

    /// Degree (the index of the last coefficient).
    pub fn degree(&self) -> usize {
        self.coeffs.len().saturating_sub(1)
    }

    /// p(x), exactly.
    pub fn eval(&self, x: &Rational) -> Rational {
        let mut acc = Rational::new();
        for c in self.coeffs.iter().rev() {
            acc *= x;
            acc += c;
        }
        acc
    }
}

/// The characteristic polynomial det(sI − A), monic of degree n, by the Faddeev–LeVerrier
/// recursion in exact arithmetic (M₀ = 0; Mₖ = A·Mₖ₋₁ + c_{n−k+1} I; c_{n−k} = −tr(A Mₖ)/k).
///
/// ## Reference
/// D. K. Faddeev, V. N. Faddeeva, *Computational Methods of Linear Algebra*, Freeman 1963, §37.
pub fn char_poly(a: &RMat) -> Result<Poly, ExactError> {
    if !a.is_square() {
        return Err(ExactError::NotSquare {
            op: "char_poly",
            rows: a.rows(),
            cols: a.cols(),
        });
    }
    let n = a.rows();
    let mut c = vec![Rational::new(); n + 1];
    c[n] = Rational::from(1);
    let mut m = RMat::zeros(n, n);
    for k in 1..=n {
        let mut next = a.mul(&m)?;
        for i in 0..n {
            next[(i, i)] += &c[n - k + 1];
        }
        let am = a.mul(&next)?;
        let mut trace = Rational::new();
        for i in 0..n {
            trace += &am[(i, i)];
        }
        c[n - k] = -trace / Rational::from(k as u64);
        m = next;
    }
    Ok(Poly { coeffs: c })
}

/// Evidence that a polynomial is Hurwitz: the whole first column of its Routh array, all > 0.
#[derive(Clone, Debug, PartialEq)]
pub struct RouthCertificate {
    /// First column of the Routh array (leading coefficient first), every entry > 0.
    pub first_column: Vec<Rational>,
}

/// Evidence that a polynomial is not Hurwitz: the first non-positive first-column entry.
#[derive(Clone, Debug, PartialEq)]
pub struct RouthRefutation {
    /// Row of the Routh array (0 = leading coefficient row) where the entry is ≤ 0.
    pub row: usize,
    /// That entry.
    pub value: Rational,
    /// The first column computed up to and including `row`.
    pub first_column: Vec<Rational>,
}

/// Exact Routh–Hurwitz test of a **polynomial**: all roots of `p` in the open left half-plane?
/// (For a matrix, [`routh_hurwitz_matrix`] runs this test on its characteristic polynomial.)
///
/// Trailing zero coefficients are ignored (the degree is that of the last non-zero one).
///
/// After normalizing the leading coefficient to be positive, `p` is Hurwitz if and only if every
/// entry of the first column of its Routh array is positive. A zero or negative entry proves that
/// `p` has a root with non-negative real part, so it is a refutation, not an inconclusive case.
///
/// ## Reference
/// F. R. Gantmacher, *The Theory of Matrices*, vol. II, ch. XV §6 (Routh's algorithm).
pub fn routh_hurwitz_poly(p: &Poly) -> Verdict<RouthCertificate, RouthRefutation> {
    // The degree is that of the last non-zero coefficient: explicit trailing zeros (a
    // "leading coefficient" 0) must not be mistaken for the zero polynomial.
    let Some(n) = p.coeffs.iter().rposition(|c| *c != 0) else {
        return Verdict::Inconclusive {
            reason: "the zero polynomial has no roots to test".into(),
        };
    };
    let flip = p.coeffs[n] < 0;
    // a[k] = coefficient of s^(n-k), sign-normalized.
    let a: Vec<Rational> = (0..=n)
        .map(|k| {
            let c = p.coeffs[n - k].clone();
            if flip {
                -c
            } else {
                c
            }
        })
        .collect();
    let mut prev: Vec<Rational> = a.iter().step_by(2).cloned().collect();
    let mut cur: Vec<Rational> = a.iter().skip(1).step_by(2).cloned().collect();
    let mut first_column = vec![prev[0].clone()];
    for row in 1..=n {
        let head = routh_entry(&cur, 0);
        first_column.push(head.clone());
        if head <= 0 {
            return Verdict::Refuted(RouthRefutation {
                row,
                value: head,
                first_column,
            });
        }
        let width = prev
            .len()
            .saturating_sub(1)
            .max(cur.len().saturating_sub(1));
        let next: Vec<Rational> = (0..width)
            .map(|j| {
                let p1 = routh_entry(&prev, j + 1);
                let c1 = routh_entry(&cur, j + 1);
                (Rational::from(&head * &p1) - Rational::from(&prev[0] * &c1)) / &head
            })
            .collect();
        prev = cur;
        cur = next;
    }
    Verdict::Certified(RouthCertificate { first_column })
}

/// Entry `j` of a Routh array row. A row is stored up to its last computed entry; by the
/// array's definition every entry beyond it is exactly zero (the coefficients of degree below
/// zero), so that is what is returned there, not a fallback.
fn routh_entry(row: &[Rational], j: usize) -> Rational {
    match row.get(j) {
        Some(x) => x.clone(),
        None => Rational::new(),
    }
}

/// Exact Hurwitz test of a general square **matrix**: [`routh_hurwitz_poly`] on det(sI − A).
pub fn routh_hurwitz_matrix(
    a: &RMat,
) -> Result<Verdict<RouthCertificate, RouthRefutation>, ExactError> {
    Ok(routh_hurwitz_poly(&char_poly(a)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(n: i64) -> Rational {
        Rational::from(n)
    }

    #[test]
    fn char_poly_of_companion() {
        // A − LC for the double integrator with L = [25, 150]: (s + 10)(s + 15).
        let a = RMat::parse(&[&["-25", "1"], &["-150", "0"]]).unwrap();
        let p = char_poly(&a).unwrap();
        assert_eq!(p, Poly::from_roots(&[q(-10), q(-15)]));
        assert_eq!(p.coeffs, vec![q(150), q(25), q(1)]);
    }

    #[test]
    fn char_poly_vanishes_at_eigenvalues() {
        let a = RMat::parse(&[&["2", "1", "0"], &["0", "3", "1"], &["0", "0", "-1/2"]]).unwrap();
        let p = char_poly(&a).unwrap();
        for r in [q(2), q(3), Rational::from((-1, 2))] {
            assert_eq!(p.eval(&r), 0);
        }
    }

    #[test]
    fn routh_decides() {
        assert!(
            routh_hurwitz_poly(&Poly::from_roots(&[q(-1), q(-2), q(-3), q(-4)])).is_certified()
        );
        // One root at +1 among stable ones.
        let r = routh_hurwitz_poly(&Poly::from_roots(&[q(-1), q(-2), q(1)]));
        assert!(r.is_refuted(), "{r:?}");
        // s² + 1: roots on the imaginary axis → zero in the first column.
        let p = Poly {
            coeffs: vec![q(1), q(0), q(1)],
        };
        assert!(routh_hurwitz_poly(&p).is_refuted());
        // s³ + s² + 2s + 8: all coefficients positive, yet unstable.
        let p = Poly {
            coeffs: vec![q(8), q(2), q(1), q(1)],
        };
        assert!(routh_hurwitz_poly(&p).is_refuted());
        // Negative leading coefficient is normalized.
        let p = Poly {
            coeffs: vec![q(-2), q(-3), q(-1)],
        };
        assert!(routh_hurwitz_poly(&p).is_certified());
    }
}

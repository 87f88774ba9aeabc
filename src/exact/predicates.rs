//! Exact predicates with witnesses: Metzler, Hurwitz (Metzler witness), positive definiteness.

use super::matrix::{ExactError, RMat};
use crate::verdict::Verdict;
use rug::Rational;

/// A Metzler matrix certificate: the smallest off-diagonal entry (≥ 0); `None` for 1×1.
#[derive(Clone, Debug, PartialEq)]
pub struct MetzlerCertificate {
    /// min over i ≠ j of Mᵢⱼ.
    pub min_off_diagonal: Option<Rational>,
}

/// A negative off-diagonal entry: the first one in row-major order.
#[derive(Clone, Debug, PartialEq)]
pub struct NegativeOffDiagonal {
    /// Row.
    pub row: usize,
    /// Column.
    pub col: usize,
    /// The entry (< 0).
    pub value: Rational,
}

/// Is `m` Metzler (every off-diagonal entry ≥ 0)? Decided exactly.
pub fn metzler(m: &RMat) -> Result<Verdict<MetzlerCertificate, NegativeOffDiagonal>, ExactError> {
    if !m.is_square() {
        return Err(ExactError::NotSquare {
            op: "metzler",
            rows: m.rows(),
            cols: m.cols(),
        });
    }
    let mut min: Option<Rational> = None;
    for i in 0..m.rows() {
        for j in 0..m.cols() {
            if i == j {
                continue;
            }
            let v = &m[(i, j)];
            if *v < 0 {
                return Ok(Verdict::Refuted(NegativeOffDiagonal {
                    row: i,
                    col: j,
                    value: v.clone(),
                }));
            }
            if min.as_ref().is_none_or(|x| v < x) {
                min = Some(v.clone());
            }
        }
    }
    Ok(Verdict::Certified(MetzlerCertificate {
        min_off_diagonal: min,
    }))
}

/// Hurwitz certificate for a Metzler matrix E: a vector v > 0 with E v < 0.
#[derive(Clone, Debug, PartialEq)]
pub struct HurwitzWitness {
    /// v = (−E)⁻¹·1, every entry > 0.
    pub v: Vec<Rational>,
    /// E v, every entry < 0 (equal to −1 for the canonical witness).
    pub ev: Vec<Rational>,
}

/// Why a Metzler matrix is not Hurwitz.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum NotHurwitz {
    /// −E is singular, so 0 is an eigenvalue of E.
    Singular,
    /// (−E)⁻¹·1 has a non-positive entry, impossible for a Hurwitz Metzler E.
    WitnessNotPositive {
        /// Index of the entry.
        index: usize,
        /// The entry (≤ 0).
        value: Rational,
    },
}

/// Hurwitz test for a **Metzler** matrix via the witness v = (−E)⁻¹·1.
///
/// For Metzler E: E is Hurwitz ⇔ −E is a non-singular M-matrix ⇔ (−E)⁻¹ ≥ 0 ⇔ there is v > 0
/// with Ev < 0 (`proofs/metzler-hurwitz.md`). So v > 0 (then Ev = −1 < 0) certifies, and −E
/// singular or v with an entry ≤ 0 refutes. A non-Metzler input is `Inconclusive` (use
/// [`super::routh_hurwitz_matrix`]).
///
/// ## Reference
/// A. Berman, R. J. Plemmons, *Nonnegative Matrices in the Mathematical Sciences*, SIAM 1994,
/// ch. 6, Theorem 2.3 (conditions A1, I27, N38).
pub fn metzler_hurwitz(e: &RMat) -> Result<Verdict<HurwitzWitness, NotHurwitz>, ExactError> {
    if !metzler(e)?.is_certified() {
        return Ok(Verdict::Inconclusive {
            reason: "the witness test v = (−E)⁻¹·1 applies to Metzler matrices only".into(),
        });
    }
    let n = e.rows();
    let ones = RMat::column(vec![Rational::from(1); n]);
    let v = match e.neg().solve(&ones) {
        Ok(v) => v,
        Err(ExactError::Singular { .. }) => return Ok(Verdict::Refuted(NotHurwitz::Singular)),
        Err(other) => return Err(other),
    };
    if let Some((index, value)) = v.as_slice().iter().enumerate().find(|(_, x)| **x <= 0) {
        return Ok(Verdict::Refuted(NotHurwitz::WitnessNotPositive {
            index,
            value: value.clone(),
        }));
    }
    let witness = HurwitzWitness {
        v: v.as_slice().to_vec(),
        ev: e.mul(&v)?.as_slice().to_vec(),
    };
    match check_hurwitz_witness(e, &witness.v)? {
        Ok(()) => Ok(Verdict::Certified(witness)),
        Err(reason) => Ok(Verdict::Inconclusive { reason }),
    }
}

/// Re-checks a claimed witness exactly: E Metzler, v > 0 and E v < 0. `Ok(Err(reason))` names
/// the first failing condition. This is what `gtrack verify` runs.
pub fn check_hurwitz_witness(e: &RMat, v: &[Rational]) -> Result<Result<(), String>, ExactError> {
    if let Verdict::Refuted(neg) = metzler(e)? {
        return Ok(Err(format!(
            "E is not Metzler: E[{}][{}] = {} < 0",
            neg.row, neg.col, neg.value
        )));
    }
    if v.len() != e.rows() {
        return Ok(Err(format!(
            "witness has {} entries, E is {}x{}",
            v.len(),
            e.rows(),
            e.cols()
        )));
    }
    if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| **x <= 0) {
        return Ok(Err(format!("witness entry v[{i}] = {x} is not > 0")));
    }
    let ev = e.mul(&RMat::column(v.to_vec()))?;
    if let Some((i, x)) = ev.as_slice().iter().enumerate().find(|(_, x)| **x >= 0) {
        return Ok(Err(format!("(E v)[{i}] = {x} is not < 0")));
    }
    Ok(Ok(()))
}

/// Exact LDLᵀ factorization (no pivoting) of a symmetric matrix: A = L·D·Lᵀ, L unit lower.
#[derive(Clone, Debug, PartialEq)]
pub struct Ldlt {
    /// Unit lower-triangular factor.
    pub l: RMat,
    /// Diagonal pivots d₀, …, d_{n−1}.
    pub pivots: Vec<Rational>,
}

/// Positive-definiteness certificate: all LDLᵀ pivots (> 0).
#[derive(Clone, Debug, PartialEq)]
pub struct PdCertificate {
    /// All pivots, each > 0.
    pub pivots: Vec<Rational>,
    /// The smallest pivot.
    pub min_pivot: Rational,
}

/// Refutation of positive definiteness: a vector x with xᵀAx = pivot ≤ 0.
#[derive(Clone, Debug, PartialEq)]
pub struct NotPositiveDefinite {
    /// Index of the first pivot ≤ 0.
    pub index: usize,
    /// That pivot.
    pub pivot: Rational,
    /// The pivots before it (all > 0).
    pub pivots: Vec<Rational>,
    /// x = L⁻ᵀ e_index (zero beyond `index`), with xᵀ A x = pivot ≤ 0.
    pub witness: Vec<Rational>,
}

/// Exact LDLᵀ of a symmetric matrix, stopping at the first pivot ≤ 0 (returned as `Err(k)` along
/// with the partial factorization).
fn ldlt_partial(a: &RMat) -> Result<(Ldlt, Option<usize>), ExactError> {
    if !a.is_square() {
        return Err(ExactError::NotSquare {
            op: "ldlt",
            rows: a.rows(),
            cols: a.cols(),
        });
    }
    if let Some((row, col)) = a.symmetry_defect() {
        return Err(ExactError::NotSymmetric { row, col });
    }
    let n = a.rows();
    let mut l = RMat::identity(n);
    let mut d: Vec<Rational> = Vec::with_capacity(n);
    for k in 0..n {
        let mut dk = a[(k, k)].clone();
        for j in 0..k {
            dk -= Rational::from(l[(k, j)].square_ref()) * &d[j];
        }
        let positive = dk > 0;
        d.push(dk);
        if !positive {
            return Ok((Ldlt { l, pivots: d }, Some(k)));
        }
        for i in k + 1..n {
            let mut s = a[(i, k)].clone();
            for j in 0..k {
                s -= Rational::from(&l[(i, j)] * &l[(k, j)]) * &d[j];
            }
            l[(i, k)] = s / &d[k];
        }
    }
    Ok((Ldlt { l, pivots: d }, None))
}

/// Is the symmetric matrix `a` positive definite? Decided exactly by LDLᵀ: all pivots > 0
/// certifies (Sylvester: the leading minors are the pivot products); a pivot ≤ 0 refutes with a
/// vector x, xᵀAx ≤ 0, that anyone can check.
pub fn positive_definite(
    a: &RMat,
) -> Result<Verdict<PdCertificate, NotPositiveDefinite>, ExactError> {
    let (f, stop) = ldlt_partial(a)?;
    match stop {
        None => {
            let min_pivot = f
                .pivots
                .iter()
                .min()
                .cloned()
                .unwrap_or_else(|| Rational::from(1));
            Ok(Verdict::Certified(PdCertificate {
                pivots: f.pivots,
                min_pivot,
            }))
        }
        Some(k) => {
            // Solve Lᵀ x = e_k on the leading (k+1)×(k+1) block (unit upper triangular).
            let n = a.rows();
            let mut x = vec![Rational::new(); n];
            x[k] = Rational::from(1);
            for i in (0..k).rev() {
                let mut s = Rational::new();
                for (j, xj) in x.iter().enumerate().take(k + 1).skip(i + 1) {
                    s += Rational::from(&f.l[(j, i)] * xj);
                }
                x[i] = -s;
            }
            let pivot = f.pivots[k].clone();
            Ok(Verdict::Refuted(NotPositiveDefinite {
                index: k,
                pivot,
                pivots: f.pivots[..k].to_vec(),
                witness: x,
            }))
        }
    }
}

/// xᵀ A x, exactly.
pub fn quadratic_form(a: &RMat, x: &[Rational]) -> Result<Rational, ExactError> {
    let xv = RMat::column(x.to_vec());
    let ax = a.mul(&xv)?;
    Ok(ax
        .as_slice()
        .iter()
        .zip(x)
        .map(|(p, q)| Rational::from(p * q))
        .sum())
}

/// The first negative entry of `m` in row-major order, as (row, col, value); `None` when
/// `m ≥ 0` entrywise (decided exactly).
pub fn first_negative(m: &RMat) -> Option<(usize, usize, Rational)> {
    for i in 0..m.rows() {
        for j in 0..m.cols() {
            if m[(i, j)] < 0 {
                return Some((i, j, m[(i, j)].clone()));
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(rows: &[&[&str]]) -> RMat {
        RMat::parse(rows).unwrap()
    }

    #[test]
    fn metzler_names_the_entry() {
        let e = m(&[&["-1", "2"], &["-1/3", "-4"]]);
        match metzler(&e).unwrap() {
            Verdict::Refuted(n) => {
                assert_eq!((n.row, n.col, n.value), (1, 0, Rational::from((-1, 3))))
            }
            other => panic!("{other:?}"),
        }
        let c = metzler(&m(&[&["-5", "1/2"], &["0", "3"]])).unwrap();
        assert_eq!(
            c.certificate().unwrap().min_off_diagonal,
            Some(Rational::new())
        );
    }

    #[test]
    fn metzler_hurwitz_witness() {
        let e = m(&[&["-3", "1"], &["2", "-4"]]);
        let w = metzler_hurwitz(&e).unwrap();
        let w = w.certificate().unwrap();
        assert!(w.ev.iter().all(|x| *x == -1));
        assert!(check_hurwitz_witness(&e, &w.v).unwrap().is_ok());
        // Tampered witness is rejected.
        let mut bad = w.v.clone();
        bad[0] = Rational::from(-1);
        assert!(check_hurwitz_witness(&e, &bad).unwrap().is_err());
        // Unstable Metzler matrix: eigenvalue 1 (−2 ± √(1+8)…) → refuted.
        let u = m(&[&["-1", "2"], &["2", "-1"]]);
        assert!(metzler_hurwitz(&u).unwrap().is_refuted());
        let s = m(&[&["-1", "1"], &["1", "-1"]]);
        assert_eq!(
            metzler_hurwitz(&s).unwrap(),
            Verdict::Refuted(NotHurwitz::Singular)
        );
        // Not Metzler: not decided here.
        assert!(matches!(
            metzler_hurwitz(&m(&[&["-1", "-1"], &["0", "-1"]])).unwrap(),
            Verdict::Inconclusive { .. }
        ));
    }

    #[test]
    fn ldlt_certifies_and_refutes() {
        let p = m(&[&["4", "2"], &["2", "3"]]);
        let c = positive_definite(&p).unwrap();
        assert_eq!(
            c.certificate().unwrap().pivots,
            vec![Rational::from(4), Rational::from(2)]
        );
        let q = m(&[&["1", "2", "0"], &["2", "3", "1"], &["0", "1", "5"]]);
        match positive_definite(&q).unwrap() {
            Verdict::Refuted(r) => {
                assert_eq!(r.index, 1);
                assert_eq!(quadratic_form(&q, &r.witness).unwrap(), r.pivot);
                assert!(r.pivot <= 0);
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            positive_definite(&m(&[&["1", "2"], &["3", "1"]])),
            Err(ExactError::NotSymmetric { .. })
        ));
        // Semidefinite is not definite.
        assert!(positive_definite(&m(&[&["1", "1"], &["1", "1"]]))
            .unwrap()
            .is_refuted());
    }
}

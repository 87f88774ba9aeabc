//! The exact matrices every observer formula is built from, derived once (paper (30)–(34)).
//!
//! Given the plant (A, B, C), the gain L and the transformation G, the observer works with
//! H = A − LC, R = G⁻¹, E = G H R, GL, GB and, for the inter-sample velocity term, CA and CB.
//! The design certificate, the certified sampled-data observer and the paper's observers all
//! start from this one derivation, so a difference between them can only come from the
//! formulas they apply to it, never from a second set-up.
//!
//! Everything here is exact (`rug::Rational`): no rounding, no solver. Whether E is Metzler or
//! Hurwitz is not decided here; that is a claim of [`super::design`] (or a precondition the
//! sampled-data observer checks).

use crate::exact::{ExactError, RMat};
use thiserror::Error;

/// Why the transform could not be derived.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum TransformError {
    /// A matrix has the wrong shape for the plant (the exact layer's message says which).
    #[error("{0}")]
    Shape(#[source] ExactError),
    /// G is singular, so Z = Gσ is not a change of coordinates.
    #[error("G = {g} is singular (det G = 0 exactly)")]
    SingularG {
        /// The offending G.
        g: RMat,
    },
}

/// The exact matrices of the observer for one (A, B, C, L, G).
#[derive(Clone, Debug, PartialEq)]
pub struct Transform {
    /// A (n×n).
    pub a: RMat,
    /// B (n×m).
    pub b: RMat,
    /// C (p×n).
    pub c: RMat,
    /// L (n×p).
    pub l: RMat,
    /// G (n×n), Z = Gσ.
    pub g: RMat,
    /// R = G⁻¹.
    pub r: RMat,
    /// H = A − LC, the error dynamics in σ coordinates.
    pub h: RMat,
    /// E = G(A − LC)R, the error dynamics in Z coordinates.
    pub e: RMat,
    /// GL (n×p).
    pub gl: RMat,
    /// GB (n×m).
    pub gb: RMat,
    /// CA (p×n).
    pub ca: RMat,
    /// CB (p×m).
    pub cb: RMat,
}

impl Transform {
    /// Derives every matrix exactly. Fails on a shape mismatch or a singular G.
    pub fn derive(
        a: &RMat,
        b: &RMat,
        c: &RMat,
        l: &RMat,
        g: &RMat,
    ) -> Result<Self, TransformError> {
        let shape = TransformError::Shape;
        let h = a.sub(&l.mul(c).map_err(shape)?).map_err(shape)?;
        let r = match g.inverse() {
            Ok(r) => r,
            Err(ExactError::Singular { .. }) => {
                return Err(TransformError::SingularG { g: g.clone() })
            }
            Err(e) => return Err(shape(e)),
        };
        let e = g.mul(&h).map_err(shape)?.mul(&r).map_err(shape)?;
        Ok(Transform {
            gl: g.mul(l).map_err(shape)?,
            gb: g.mul(b).map_err(shape)?,
            ca: c.mul(a).map_err(shape)?,
            cb: c.mul(b).map_err(shape)?,
            a: a.clone(),
            b: b.clone(),
            c: c.clone(),
            l: l.clone(),
            g: g.clone(),
            r,
            h,
            e,
        })
    }

    /// State dimension n.
    pub fn n(&self) -> usize {
        self.a.rows()
    }

    /// Inputs m (columns of B).
    pub fn m(&self) -> usize {
        self.b.cols()
    }

    /// Outputs p (rows of C).
    pub fn p(&self) -> usize {
        self.c.rows()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(rows: &[&[&str]]) -> RMat {
        RMat::parse(rows).expect("literal matrix")
    }

    #[test]
    fn paper_x_axis_matrices_are_exact() {
        let t = Transform::derive(
            &m(&[&["0", "1"], &["0", "0"]]),
            &m(&[&["0"], &["1"]]),
            &m(&[&["1", "0"]]),
            &m(&[&["25"], &["150"]]),
            &m(&[&["-2", "0.2"], &["3", "-0.2"]]),
        )
        .expect("paper transform");
        assert_eq!(t.e, m(&[&["-10", "0"], &["0", "-15"]]));
        assert_eq!(t.r, m(&[&["1", "1"], &["15", "10"]]));
        assert_eq!(t.gl, m(&[&["-20"], &["45"]]));
        assert_eq!(t.ca, m(&[&["0", "1"]]));
        assert_eq!(t.cb, m(&[&["0"]]));
    }

    #[test]
    fn singular_g_is_named() {
        let err = Transform::derive(
            &m(&[&["0", "1"], &["0", "0"]]),
            &m(&[&["0"], &["1"]]),
            &m(&[&["1", "0"]]),
            &m(&[&["25"], &["150"]]),
            &m(&[&["1", "2"], &["2", "4"]]),
        )
        .expect_err("singular G");
        assert!(matches!(err, TransformError::SingularG { .. }));
    }
}

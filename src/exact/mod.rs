//! The exact layer (trusted): rational matrices and exact predicates (docs/design.md §1).
//!
//! Everything in this module computes with `rug::Rational` and never rounds, so each predicate
//! decides the mathematical statement about the matrix given. It performs no I/O, calls no solver
//! and contains no `unsafe`.

mod matrix;
mod parse;
mod poly;
mod predicates;

pub use matrix::{ExactError, RMat};
pub use parse::{
    parse_rational, rational_from_f64, rational_to_decimal, rational_to_string, ParseError,
    MAX_EXPONENT,
};
pub use poly::{
    char_poly, routh_hurwitz_matrix, routh_hurwitz_poly, Poly, RouthCertificate, RouthRefutation,
};
pub use predicates::{
    check_hurwitz_witness, first_negative, metzler, metzler_hurwitz, positive_definite,
    quadratic_form, HurwitzWitness, Ldlt, MetzlerCertificate, NegativeOffDiagonal, NotHurwitz,
    NotPositiveDefinite, PdCertificate,
};
pub use rug::Rational;

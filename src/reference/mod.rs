//! The reference trajectory of section VII (paper (62)–(64), docs/design.md §6, erratum E9).
//!
//! - [`Bernstein`]: exact polynomials in Bernstein form on [t₀, t_f] — evaluation, derivative
//!   control points n/(t_f − t₀)·Δα, degree elevation, product, de Casteljau subdivision.
//! - [`BernsteinF64`] / [`Reference::sample`]: allocation-free f64 evaluation of position,
//!   velocity, acceleration and jerk for the simulation loop (untrusted).
//! - [`design`]: end control points fixed exactly, free ones proposed by a clarabel QP
//!   (minimum ∫ ẍ² + ÿ² dt) under linear sufficient conditions for (62), snapped to exact
//!   decimals, then certified.
//! - [`check_lower`] / [`check_upper`]: exact proofs of bounds on the whole interval by the
//!   convex-hull property with subdivision, or an exact witness time refuting them.
//! - [`ReferenceCertificate`]: serializable inputs, control points and claims, with an exact
//!   [`ReferenceCertificate::recheck`].
//! - [`Reference::nominal`]: the flatness maps (5)–(7) and u₁ = v̇_d for the nominal model (8).
//!
//! What is certified (proofs/reference.md): for the stored exact control points, on all of
//! [t₀, t_f], x_min ≤ x_d ≤ x_max, y_min ≤ y_d ≤ y_max, v_min² ≤ ẋ_d² + ẏ_d² ≤ v_max² and (if
//! required) ẋ_d ≥ 0, which with v_d > 0 is exactly θ_d ∈ [−90°, 90°]; and the end conditions
//! hold exactly. The QP is only a proposal: its linear conditions are sufficient, not necessary.

mod bernstein;
mod certificate;
mod certify;
mod curve;
mod design;
mod fast;

pub use bernstein::Bernstein;
pub use certificate::{
    check_constraint, check_end_conditions, polynomial_bound, ClaimVerdict, ConstraintClaim,
    ConstraintKind, ConstraintsText, EndText, ExtremeText, Quantity, RangeClaim, RecheckError,
    RecheckSummary, ReferenceCertificate, Side, SpecText, SCHEMA,
};
pub use certify::{
    check_lower, check_upper, max_enclosure, min_enclosure, BoundCertificate, BoundViolation,
    Extreme, LowerBound,
};
pub use curve::{nominal_from, FlatSample, Nominal, Reference};
pub use design::{
    acceleration_gram, design, end_conflict, propose, snap, snap_proposal, speed_box, Constraints,
    Design, DesignOptions, EndCondition, EndConflict, QpProposal, ReferenceSpec,
};
pub use fast::BernsteinF64;

use crate::exact::{ExactError, ParseError};
use thiserror::Error;

/// Errors of the reference module.
#[derive(Clone, Debug, Error)]
#[non_exhaustive]
pub enum ReferenceError {
    /// The interval [t₀, t_f] is empty or a point.
    #[error("empty interval: t0 = {t0} is not below tf = {tf}")]
    EmptyInterval {
        /// t₀.
        t0: String,
        /// t_f.
        tf: String,
    },
    /// A polynomial without control points.
    #[error("a Bernstein polynomial needs at least one control point")]
    NoControlPoints,
    /// Two polynomials on different intervals.
    #[error("intervals differ: {left:?} vs {right:?}")]
    IntervalMismatch {
        /// [t₀, t_f] of the left operand.
        left: [String; 2],
        /// [t₀, t_f] of the right operand.
        right: [String; 2],
    },
    /// A subdivision point not strictly inside the interval.
    #[error("t = {t} is not strictly inside [{t0}, {tf}]")]
    OutsideInterval {
        /// The point.
        t: String,
        /// t₀.
        t0: String,
        /// t_f.
        tf: String,
    },
    /// The degree is too low for the end conditions (n ≥ 3 needed).
    #[error("degree {degree} is too low (at least 3 for position and velocity at both ends)")]
    DegreeTooLow {
        /// The degree given.
        degree: usize,
    },
    /// A lower bound above its upper bound (or a negative speed bound).
    #[error("invalid bounds for {what}: [{lo}, {hi}]")]
    InvalidBounds {
        /// Which quantity.
        what: &'static str,
        /// Lower bound.
        lo: String,
        /// Upper bound.
        hi: String,
    },
    /// The heading constraint needs v_min > 0 (θ_d is undefined where v_d = 0).
    #[error("heading constraint needs v_min > 0, got {v_min}")]
    HeadingNeedsPositiveSpeed {
        /// The v_min given.
        v_min: String,
    },
    /// The wrong number of control points for an axis.
    #[error("axis {axis}: expected {expected} control points, got {got}")]
    WrongControlCount {
        /// The axis.
        axis: &'static str,
        /// n + 1.
        expected: usize,
        /// Given.
        got: usize,
    },
    /// An exact number failed to parse.
    #[error("{field}: {source}")]
    Parse {
        /// The field.
        field: String,
        /// The parse error.
        source: ParseError,
    },
    /// An exact matrix operation failed (shape).
    #[error(transparent)]
    Exact(#[from] ExactError),
    /// clarabel rejected the problem data.
    #[error("QP setup failed: {message}")]
    QpSetup {
        /// clarabel's message.
        message: String,
    },
    /// clarabel reports the QP infeasible. `end_conflict` is an exact proof that (62) itself is
    /// infeasible with these end conditions; `None` means only the sufficient linear conditions
    /// were shown infeasible (numerically), and (62) may still be satisfiable.
    #[error(
        "reference QP is infeasible ({status}); exact end-condition conflict: {end_conflict:?}"
    )]
    QpInfeasible {
        /// clarabel's status.
        status: String,
        /// Exact conflict of the end conditions with (62), if any.
        end_conflict: Option<Box<EndConflict>>,
    },
    /// clarabel stopped without a solution or infeasibility certificate.
    #[error("reference QP failed: {status}")]
    QpFailed {
        /// clarabel's status.
        status: String,
    },
    /// The solver returned a NaN or infinite control point.
    #[error("QP returned a non-finite value {value} at index {index}")]
    NonFiniteSolution {
        /// Index of the control point.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The snapped curve is not certified: some constraint of (62) is refuted or inconclusive.
    #[error("reference not certified: {}", summary(certificate))]
    NotCertified {
        /// The certificate with the failing claims.
        certificate: Box<ReferenceCertificate>,
    },
}

fn summary(c: &ReferenceCertificate) -> String {
    c.constraints
        .iter()
        .filter(|k| !matches!(k.verdict, ClaimVerdict::Certified { .. }))
        .map(|k| format!("{:?} {}", k.kind, k.verdict.label()))
        .collect::<Vec<_>>()
        .join(", ")
}

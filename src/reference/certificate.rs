//! The serializable reference certificate (docs/design.md §6): inputs and control points as exact
//! strings, the claims about (62), and [`ReferenceCertificate::recheck`], which re-derives every
//! claim from the stored text alone, exactly, without any solver.
//!
//! The control points are the QP's (untrusted) proposal, snapped to exact rationals; they are
//! the witness. Everything else in the record is an exact, deterministic function of the spec,
//! the control points and the two budgets (`max_pieces`, `range_tol`), so the re-check
//! recomputes it and requires equality: an edited bound, piece count, time or value fails.

use super::bernstein::Bernstein;
use super::certify::{check_lower, check_upper, Extreme, LowerBound};
use super::curve::Reference;
use super::design::{Constraints, DesignOptions, EndCondition, ReferenceSpec};
use super::ReferenceError;
use crate::exact::{parse_rational, rational_to_string, Rational};
use crate::verdict::{Verdict, VerdictLabel};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Schema tag of [`ReferenceCertificate`].
pub const SCHEMA: &str = "gtrack.reference/2";

/// A polynomial quantity of the reference on which a bound is proved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Quantity {
    /// x_d (degree n).
    X,
    /// y_d (degree n).
    Y,
    /// ẋ_d (degree n − 1).
    Dx,
    /// ẏ_d (degree n − 1).
    Dy,
    /// v_d² = ẋ_d² + ẏ_d² (degree 2n − 2).
    SpeedSquared,
}

impl Quantity {
    /// The exact Bernstein polynomial of this quantity.
    pub fn polynomial(self, r: &Reference) -> Bernstein {
        match self {
            Quantity::X => r.position().0.clone(),
            Quantity::Y => r.position().1.clone(),
            Quantity::Dx => r.velocity().0.clone(),
            Quantity::Dy => r.velocity().1.clone(),
            Quantity::SpeedSquared => r.speed_squared(),
        }
    }

    /// All quantities, in certificate order.
    pub const ALL: [Quantity; 5] = [
        Quantity::X,
        Quantity::Y,
        Quantity::Dx,
        Quantity::Dy,
        Quantity::SpeedSquared,
    ];
}

/// Which side of a bound.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Side {
    /// quantity ≥ bound.
    AtLeast,
    /// quantity ≤ bound.
    AtMost,
}

/// One constraint of (62), stated on a polynomial quantity (exactly equivalent to (62)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum ConstraintKind {
    /// x_d ≥ x_min.
    XMin,
    /// x_d ≤ x_max.
    XMax,
    /// y_d ≥ y_min.
    YMin,
    /// y_d ≤ y_max.
    YMax,
    /// v_d ≥ v_min, proved as v_d² ≥ v_min² (v_min ≥ 0).
    SpeedMin,
    /// v_d ≤ v_max, proved as v_d² ≤ v_max².
    SpeedMax,
    /// θ_d ∈ [−90°, 90°], proved as ẋ_d ≥ 0; with v_d > 0 (from [`ConstraintKind::SpeedMin`],
    /// v_min > 0) this is equivalent, since atan2(ẏ, ẋ) ∈ [−90°, 90°] ⇔ ẋ ≥ 0 for (ẋ, ẏ) ≠ 0.
    Heading,
}

impl ConstraintKind {
    /// The constraints that apply to `c`, in certificate order.
    pub fn applicable(c: &Constraints) -> Vec<ConstraintKind> {
        let mut v = vec![
            ConstraintKind::XMin,
            ConstraintKind::XMax,
            ConstraintKind::YMin,
            ConstraintKind::YMax,
            ConstraintKind::SpeedMin,
            ConstraintKind::SpeedMax,
        ];
        if c.heading_half_plane {
            v.push(ConstraintKind::Heading);
        }
        v
    }
}

/// The constraint `kind` of `c` as (quantity, side, exact bound on that quantity).
pub fn polynomial_bound(c: &Constraints, kind: ConstraintKind) -> (Quantity, Side, Rational) {
    match kind {
        ConstraintKind::XMin => (Quantity::X, Side::AtLeast, c.x_min.clone()),
        ConstraintKind::XMax => (Quantity::X, Side::AtMost, c.x_max.clone()),
        ConstraintKind::YMin => (Quantity::Y, Side::AtLeast, c.y_min.clone()),
        ConstraintKind::YMax => (Quantity::Y, Side::AtMost, c.y_max.clone()),
        ConstraintKind::SpeedMin => (
            Quantity::SpeedSquared,
            Side::AtLeast,
            Rational::from(c.v_min.square_ref()),
        ),
        ConstraintKind::SpeedMax => (
            Quantity::SpeedSquared,
            Side::AtMost,
            Rational::from(c.v_max.square_ref()),
        ),
        ConstraintKind::Heading => (Quantity::Dx, Side::AtLeast, Rational::new()),
    }
}

/// Exact check of one constraint on the whole interval (hull + subdivision, see
/// [`check_lower`]).
pub fn check_constraint(
    r: &Reference,
    c: &Constraints,
    kind: ConstraintKind,
    max_pieces: usize,
) -> Verdict<super::certify::BoundCertificate, super::certify::BoundViolation> {
    let (quantity, side, bound) = polynomial_bound(c, kind);
    let p = quantity.polynomial(r);
    match side {
        Side::AtLeast => check_lower(
            &p,
            &LowerBound {
                bound,
                strict: false,
            },
            max_pieces,
        ),
        Side::AtMost => check_upper(&p, &bound, false, max_pieces),
    }
}

/// End conditions as exact strings.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct EndText {
    /// (x, y).
    pub position: [String; 2],
    /// (ẋ, ẏ).
    pub velocity: [String; 2],
}

/// Constraint bounds (62) as exact strings.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ConstraintsText {
    /// x_min.
    pub x_min: String,
    /// x_max.
    pub x_max: String,
    /// y_min.
    pub y_min: String,
    /// y_max.
    pub y_max: String,
    /// v_min.
    pub v_min: String,
    /// v_max.
    pub v_max: String,
    /// θ_d ∈ [−90°, 90°] required.
    pub heading_half_plane: bool,
}

/// A [`ReferenceSpec`] as exact strings.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SpecText {
    /// Degree n.
    pub degree: usize,
    /// t₀.
    pub t0: String,
    /// t_f.
    pub tf: String,
    /// Conditions at t₀.
    pub start: EndText,
    /// Conditions at t_f.
    pub end: EndText,
    /// (62).
    pub constraints: ConstraintsText,
}

fn s(q: &Rational) -> String {
    rational_to_string(q)
}

fn parse(field: &str, text: &str) -> Result<Rational, ReferenceError> {
    parse_rational(text).map_err(|source| ReferenceError::Parse {
        field: field.to_owned(),
        source,
    })
}

impl From<&ReferenceSpec> for SpecText {
    fn from(spec: &ReferenceSpec) -> Self {
        let end = |e: &EndCondition| EndText {
            position: [s(&e.position[0]), s(&e.position[1])],
            velocity: [s(&e.velocity[0]), s(&e.velocity[1])],
        };
        let c = &spec.constraints;
        SpecText {
            degree: spec.degree,
            t0: s(&spec.t0),
            tf: s(&spec.tf),
            start: end(&spec.start),
            end: end(&spec.end),
            constraints: ConstraintsText {
                x_min: s(&c.x_min),
                x_max: s(&c.x_max),
                y_min: s(&c.y_min),
                y_max: s(&c.y_max),
                v_min: s(&c.v_min),
                v_max: s(&c.v_max),
                heading_half_plane: c.heading_half_plane,
            },
        }
    }
}

impl SpecText {
    /// Parses every field exactly and validates the spec.
    pub fn parse(&self) -> Result<ReferenceSpec, ReferenceError> {
        let end = |name: &str, e: &EndText| -> Result<EndCondition, ReferenceError> {
            Ok(EndCondition {
                position: [
                    parse(&format!("{name}.position[0]"), &e.position[0])?,
                    parse(&format!("{name}.position[1]"), &e.position[1])?,
                ],
                velocity: [
                    parse(&format!("{name}.velocity[0]"), &e.velocity[0])?,
                    parse(&format!("{name}.velocity[1]"), &e.velocity[1])?,
                ],
            })
        };
        let c = &self.constraints;
        let spec = ReferenceSpec {
            degree: self.degree,
            t0: parse("t0", &self.t0)?,
            tf: parse("tf", &self.tf)?,
            start: end("start", &self.start)?,
            end: end("end", &self.end)?,
            constraints: Constraints {
                x_min: parse("x_min", &c.x_min)?,
                x_max: parse("x_max", &c.x_max)?,
                y_min: parse("y_min", &c.y_min)?,
                y_max: parse("y_max", &c.y_max)?,
                v_min: parse("v_min", &c.v_min)?,
                v_max: parse("v_max", &c.v_max)?,
                heading_half_plane: c.heading_half_plane,
            },
        };
        spec.validate()?;
        Ok(spec)
    }
}

/// The verdict of one claim, as exact strings.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "verdict", rename_all = "snake_case")]
#[non_exhaustive]
pub enum ClaimVerdict {
    /// The quantity satisfies its bound on all of [t₀, t_f]; `certified_bound` is a proved bound
    /// at least as strong (lower: ≥ bound; upper: ≤ bound).
    Certified {
        /// The proved bound (exact).
        certified_bound: String,
        /// Pieces of the subdivision that proved it.
        pieces: usize,
    },
    /// The bound fails: the quantity at time `t` equals `value`, which violates it.
    Refuted {
        /// Witness time (exact, in [t₀, t_f]).
        t: String,
        /// Exact value of the quantity at `t`.
        value: String,
    },
    /// Not decided within the subdivision budget.
    Inconclusive {
        /// Why, with the numbers.
        reason: String,
    },
}

impl ClaimVerdict {
    /// The verdict's kind.
    pub fn label(&self) -> VerdictLabel {
        match self {
            ClaimVerdict::Certified { .. } => VerdictLabel::Certified,
            ClaimVerdict::Refuted { .. } => VerdictLabel::Refuted,
            ClaimVerdict::Inconclusive { .. } => VerdictLabel::Inconclusive,
        }
    }
}

/// One constraint of (62) with its verdict.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ConstraintClaim {
    /// Which constraint.
    pub kind: ConstraintKind,
    /// The bound on the polynomial quantity (v² bounds are squared), exact.
    pub bound: String,
    /// Its verdict.
    pub verdict: ClaimVerdict,
}

/// An enclosure of an extreme value, as exact strings (see [`Extreme`]).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ExtremeText {
    /// Proved bound (min: lower bound of the minimum; max: upper bound of the maximum).
    pub certified: String,
    /// Exact value attained at `at`.
    pub attained: String,
    /// Where.
    pub at: String,
}

impl From<&Extreme> for ExtremeText {
    fn from(e: &Extreme) -> Self {
        ExtremeText {
            certified: s(&e.certified),
            attained: s(&e.attained),
            at: s(&e.at),
        }
    }
}

/// Certified range of one quantity: `min.certified` ≤ min ≤ `min.attained` and
/// `max.attained` ≤ max ≤ `max.certified`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RangeClaim {
    /// The quantity.
    pub quantity: Quantity,
    /// Enclosure of its minimum.
    pub min: ExtremeText,
    /// Enclosure of its maximum.
    pub max: ExtremeText,
}

/// The reference certificate: a self-contained, exactly re-checkable record of the design.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ReferenceCertificate {
    /// [`SCHEMA`].
    pub schema: String,
    /// Inputs.
    pub spec: SpecText,
    /// Subdivision budget used by (and for re-checking) the bound checks.
    pub max_pieces: usize,
    /// Target tightness of the range enclosures (exact), used by (and for re-checking) them.
    pub range_tol: String,
    /// Control points α_{x0} … α_{xn} (exact).
    pub control_x: Vec<String>,
    /// Control points α_{y0} … α_{yn} (exact).
    pub control_y: Vec<String>,
    /// Exact value of ∫ (ẍ_d² + ÿ_d²) dt.
    pub objective: String,
    /// One claim per applicable constraint of (62), in [`ConstraintKind::applicable`] order.
    pub constraints: Vec<ConstraintClaim>,
    /// Certified ranges of x, ẋ, y, ẏ, v², in [`Quantity::ALL`] order.
    pub ranges: Vec<RangeClaim>,
}

/// Counts of re-verified claims.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RecheckSummary {
    /// Constraint claims re-certified.
    pub certified: usize,
    /// Constraint claims whose refutation witness was re-verified.
    pub refuted: usize,
    /// Constraint claims left inconclusive (no claim to verify).
    pub inconclusive: usize,
    /// Range claims re-verified.
    pub ranges: usize,
}

/// Why a certificate does not re-check.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum RecheckError {
    /// Unknown schema.
    #[error("schema `{found}` is not `{SCHEMA}`")]
    Schema {
        /// The stored schema.
        found: String,
    },
    /// An input or control point does not parse, or the spec is invalid.
    #[error("invalid input: {0}")]
    Input(String),
    /// The end conditions do not hold exactly for the stored control points.
    #[error("end condition {which} fails: expected {expected}, control points give {found}")]
    EndCondition {
        /// Which one.
        which: String,
        /// The spec's value.
        expected: String,
        /// The curve's exact value.
        found: String,
    },
    /// The stored objective differs from the exact recomputation.
    #[error("objective {stored} differs from the exact value {recomputed}")]
    Objective {
        /// Stored.
        stored: String,
        /// Recomputed.
        recomputed: String,
    },
    /// The claim list is not one claim per applicable constraint, in order.
    #[error("claims {found:?} do not match the applicable constraints {expected:?}")]
    ClaimSet {
        /// Applicable.
        expected: Vec<ConstraintKind>,
        /// Stored.
        found: Vec<ConstraintKind>,
    },
    /// A claim's bound differs from the spec's.
    #[error("{kind:?}: stored bound {stored} differs from the spec's {expected}")]
    Bound {
        /// The claim.
        kind: ConstraintKind,
        /// Stored.
        stored: String,
        /// From the spec.
        expected: String,
    },
    /// A constraint claim does not re-verify.
    #[error("{kind:?}: {reason}")]
    Claim {
        /// The claim.
        kind: ConstraintKind,
        /// What failed, with the numbers.
        reason: String,
    },
    /// A range claim does not re-verify.
    #[error("range of {quantity:?}: {reason}")]
    Range {
        /// The quantity.
        quantity: Quantity,
        /// What failed, with the numbers.
        reason: String,
    },
}

fn claim_from(
    v: &Verdict<super::certify::BoundCertificate, super::certify::BoundViolation>,
) -> ClaimVerdict {
    match v {
        Verdict::Certified(c) => ClaimVerdict::Certified {
            certified_bound: s(&c.certified_bound),
            pieces: c.pieces,
        },
        Verdict::Refuted(w) => ClaimVerdict::Refuted {
            t: s(&w.t),
            value: s(&w.value),
        },
        Verdict::Inconclusive { reason } => ClaimVerdict::Inconclusive {
            reason: reason.clone(),
        },
        // `Verdict` is non-exhaustive; an unknown outcome is never a certificate.
        #[allow(unreachable_patterns)]
        _ => ClaimVerdict::Inconclusive {
            reason: "unknown verdict".to_owned(),
        },
    }
}

impl ReferenceCertificate {
    /// Checks every applicable constraint of (62) on `reference` exactly and records the
    /// certified ranges of x, ẋ, y, ẏ, v² (tightness `opts.range_tol`).
    pub fn build(spec: &ReferenceSpec, reference: &Reference, opts: &DesignOptions) -> Self {
        let constraints = ConstraintKind::applicable(&spec.constraints)
            .into_iter()
            .map(|kind| {
                let (_, _, bound) = polynomial_bound(&spec.constraints, kind);
                let v = check_constraint(reference, &spec.constraints, kind, opts.max_pieces);
                ConstraintClaim {
                    kind,
                    bound: s(&bound),
                    verdict: claim_from(&v),
                }
            })
            .collect();
        let ranges = Quantity::ALL
            .iter()
            .map(|&quantity| {
                let p = quantity.polynomial(reference);
                RangeClaim {
                    quantity,
                    min: (&super::certify::min_enclosure(&p, &opts.range_tol, opts.max_pieces))
                        .into(),
                    max: (&super::certify::max_enclosure(&p, &opts.range_tol, opts.max_pieces))
                        .into(),
                }
            })
            .collect();
        let (x, y) = reference.position();
        ReferenceCertificate {
            schema: SCHEMA.to_owned(),
            spec: spec.into(),
            max_pieces: opts.max_pieces,
            range_tol: s(&opts.range_tol),
            control_x: x.coeffs().iter().map(s).collect(),
            control_y: y.coeffs().iter().map(s).collect(),
            objective: s(&reference.acceleration_cost()),
            constraints,
            ranges,
        }
    }

    /// `true` when every constraint claim is [`ClaimVerdict::Certified`] (the stored claims;
    /// call [`ReferenceCertificate::recheck`] to verify them).
    pub fn all_certified(&self) -> bool {
        self.constraints
            .iter()
            .all(|c| matches!(c.verdict, ClaimVerdict::Certified { .. }))
    }

    /// The spec and reference rebuilt from the stored exact strings (no claim checked).
    pub fn reference(&self) -> Result<(ReferenceSpec, Reference), ReferenceError> {
        let spec = self.spec.parse()?;
        let n = spec.degree;
        let mut axes = Vec::with_capacity(2);
        for (name, pts) in [("x", &self.control_x), ("y", &self.control_y)] {
            if pts.len() != n + 1 {
                return Err(ReferenceError::WrongControlCount {
                    axis: name,
                    expected: n + 1,
                    got: pts.len(),
                });
            }
            let coeffs = pts
                .iter()
                .enumerate()
                .map(|(k, t)| parse(&format!("control_{name}[{k}]"), t))
                .collect::<Result<Vec<_>, _>>()?;
            axes.push(Bernstein::new(spec.t0.clone(), spec.tf.clone(), coeffs)?);
        }
        let y = axes.pop().ok_or(ReferenceError::NoControlPoints)?;
        let x = axes.pop().ok_or(ReferenceError::NoControlPoints)?;
        Ok((spec, Reference::new(x, y)?))
    }

    /// Re-verifies every claim from the stored strings alone, exactly: the end conditions
    /// (position and velocity at t₀, t_f), the objective, and then every constraint claim and
    /// every range claim recomputed from the stored curve with the stored budgets
    /// ([`ReferenceCertificate::build`]: hull + subdivision, deterministic, no solver) must
    /// equal the stored one — the certified bound and its number of pieces, the refutation's
    /// time and value, the enclosures' bounds, values and times.
    pub fn recheck(&self) -> Result<RecheckSummary, RecheckError> {
        if self.schema != SCHEMA {
            return Err(RecheckError::Schema {
                found: self.schema.clone(),
            });
        }
        let (spec, r) = self
            .reference()
            .map_err(|e| RecheckError::Input(e.to_string()))?;
        check_end_conditions(&spec, &r)?;
        let objective = parse_text(&self.objective, "objective")?;
        let recomputed = r.acceleration_cost();
        if objective != recomputed {
            return Err(RecheckError::Objective {
                stored: self.objective.clone(),
                recomputed: s(&recomputed),
            });
        }
        let opts = DesignOptions {
            max_pieces: self.max_pieces,
            range_tol: parse_text(&self.range_tol, "range_tol")?,
            ..DesignOptions::default()
        };
        let rebuilt = ReferenceCertificate::build(&spec, &r, &opts);
        self.compare_claims(&rebuilt)?;
        let count = |l: VerdictLabel| {
            self.constraints
                .iter()
                .filter(|c| c.verdict.label() == l)
                .count()
        };
        Ok(RecheckSummary {
            certified: count(VerdictLabel::Certified),
            refuted: count(VerdictLabel::Refuted),
            inconclusive: count(VerdictLabel::Inconclusive),
            ranges: self.ranges.len(),
        })
    }

    /// The stored claims equal the recomputed ones, one by one.
    fn compare_claims(&self, rebuilt: &ReferenceCertificate) -> Result<(), RecheckError> {
        let kinds = |c: &ReferenceCertificate| c.constraints.iter().map(|x| x.kind).collect();
        let (expected, found): (Vec<_>, Vec<_>) = (kinds(rebuilt), kinds(self));
        if expected != found {
            return Err(RecheckError::ClaimSet { expected, found });
        }
        let pairs = || self.constraints.iter().zip(&rebuilt.constraints);
        // First the bounds and the verdicts (a claim that does not hold), then the ranges, then
        // the claims' numbers (the certified bound and its pieces, the refutation's t and value).
        for (stored, want) in pairs() {
            if stored.bound != want.bound {
                return Err(RecheckError::Bound {
                    kind: stored.kind,
                    stored: stored.bound.clone(),
                    expected: want.bound.clone(),
                });
            }
            if stored.verdict.label() != want.verdict.label() {
                return Err(claim_mismatch(stored, want));
            }
        }
        self.compare_ranges(rebuilt)?;
        match pairs().find(|(stored, want)| stored.verdict != want.verdict) {
            Some((stored, want)) => Err(claim_mismatch(stored, want)),
            None => Ok(()),
        }
    }

    /// The stored range claims equal the recomputed ones, in [`Quantity::ALL`] order.
    fn compare_ranges(&self, rebuilt: &ReferenceCertificate) -> Result<(), RecheckError> {
        let found: Vec<Quantity> = self.ranges.iter().map(|c| c.quantity).collect();
        if found != Quantity::ALL {
            return Err(RecheckError::Range {
                quantity: found.first().copied().unwrap_or(Quantity::X),
                reason: format!("ranges {found:?} are not {:?}", Quantity::ALL),
            });
        }
        for (stored, want) in self.ranges.iter().zip(&rebuilt.ranges) {
            if stored != want {
                return Err(RecheckError::Range {
                    quantity: stored.quantity,
                    reason: format!("stored {stored:?}, recomputed {want:?}"),
                });
            }
        }
        Ok(())
    }
}

/// A stored constraint claim that is not the recomputed one.
fn claim_mismatch(stored: &ConstraintClaim, want: &ConstraintClaim) -> RecheckError {
    RecheckError::Claim {
        kind: stored.kind,
        reason: format!(
            "the stored claim fails the re-check: stored {:?}, recomputed {:?}",
            stored.verdict, want.verdict
        ),
    }
}

fn parse_text(text: &str, field: &str) -> Result<Rational, RecheckError> {
    parse_rational(text).map_err(|e| RecheckError::Input(format!("{field}: {e}")))
}

/// Exact check that `r` meets the end conditions of `spec` (positions and velocities at t₀ and
/// t_f equal the spec's rationals).
pub fn check_end_conditions(spec: &ReferenceSpec, r: &Reference) -> Result<(), RecheckError> {
    let (x, y) = r.position();
    let (dx, dy) = r.velocity();
    for (t, end, name) in [
        (&spec.t0, &spec.start, "start"),
        (&spec.tf, &spec.end, "end"),
    ] {
        let checks = [
            ("x", x, &end.position[0]),
            ("y", y, &end.position[1]),
            ("dx", dx, &end.velocity[0]),
            ("dy", dy, &end.velocity[1]),
        ];
        for (what, p, expected) in checks {
            let found = p.eval(t);
            if found != *expected {
                return Err(RecheckError::EndCondition {
                    which: format!("{name}.{what}"),
                    expected: s(expected),
                    found: s(&found),
                });
            }
        }
    }
    Ok(())
}

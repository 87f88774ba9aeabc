//! The wheeled mobile robot: kinematics with slip and disturbance (20) on the extended state
//! (8), the bounds (22)–(25) and their admissibility check (E8), flatness maps (5)–(10), and the
//! rigorous lumped-uncertainty and heading/speed enclosures of docs/design.md §5 (E3, E7).
//!
//! | file | content | trust |
//! |---|---|---|
//! | file | content | trust |
//! | `model.rs` | wheel maps (2)–(3), right-hand side (20), ẋ, ẏ, ẍ, ÿ | float (simulated truth) |
//! | `flatness.rs` | (5)–(7), B (9) and saturated B⁻¹ (10), E11 | float (controller) |
//! | `uncertainty.rs` | bounds (22)–(25), η; admissibility of a realization (E8) | exact |
//! | `enclosure.rs` | Δ_x, Δ_y (E7); heading/speed propagation and intersection (E3), on the fast interval sin/cos of [`crate::interval::trig`] | interval |
//!
//! The soundness arguments are written out in `proofs/uncertainty.md`.

mod enclosure;
mod flatness;
mod model;
mod uncertainty;

pub use enclosure::{
    intersect_mod_2pi, intersect_with_velocity, lumped_inari, lumped_nearest, lumped_uncertainty,
    paper_heading_speed, propagate, step_hull, update, CutOutcome, HeadingSpeed, IntersectionInfo,
    LumpedBounds, ModIntersection, PaperHeadingSpeed,
};
pub use flatness::{
    b_apply, b_inverse, b_matrix, inputs_from_flat, state_from_flat, FlatState, FlatnessError,
    SaturatedInverse, V_MIN,
};
pub use model::{
    flat_acceleration, flat_velocity, flat_velocity_values, rhs, rhs_values, rk4_step,
    SlipDisturbance, WheelGeometry,
};
pub use uncertainty::{
    check_admissible, AdmissibilityError, AdmissibilityViolation, AdmissibleCertificate,
    BoundsError, DerivedIntervals, Quantity, UncertaintyBounds, ViolationKind,
};

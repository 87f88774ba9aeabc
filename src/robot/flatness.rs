//! Flatness maps of the robot: states and inputs from the flat outputs (x, y) and their
//! derivatives, (5)–(7), and the input matrix B(θ, v) of (9) with its saturated inverse (10)
//! (erratum E11).
//!
//! Float arithmetic (controller side, docs/design.md §1): nothing here is certified; the observer
//! only needs the commanded value B(θ̂, v̂)·u, which the controller reports exactly as used.

use thiserror::Error;

/// The speed floor v_min = 0.1 m/s used when inverting B (erratum E11; the reference obeys
/// v_d ≥ 0.1 m/s by (62)).
pub const V_MIN: f64 = 0.1;

/// Why the flatness maps (5)–(7) cannot be evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum FlatnessError {
    /// ẋ² + ẏ² = 0 (or not finite): heading and angular rate are undefined.
    #[error("flat velocity ({xd}, {yd}) has zero or non-finite norm: heading undefined")]
    ZeroSpeed {
        /// ẋ.
        xd: f64,
        /// ẏ.
        yd: f64,
    },
}

/// States and inputs recovered from the flat outputs by (5)–(7) and the dynamic extension (8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatState {
    /// X = [x, y, v, θ] of (8), with θ = atan2(ẏ, ẋ) (5) (the quadrant-correct form of the
    /// printed arctan(ẏ/ẋ)) and v = √(ẋ² + ẏ²) (6).
    pub state: [f64; 4],
    /// Angular rate w = (ẋÿ − ẍẏ)/(ẋ² + ẏ²) (7); equals u₂ of (8).
    pub w: f64,
    /// Acceleration u₁ = v̇ = (ẋẍ + ẏÿ)/v of the extension (8).
    pub u1: f64,
}

impl FlatState {
    /// The inputs u = [u₁, u₂] of (8).
    pub fn input(&self) -> [f64; 2] {
        [self.u1, self.w]
    }
}

/// Maps (5)–(7): from `x = [x, ẋ, ẍ]`, `y = [y, ẏ, ÿ]` to the state X = [x, y, v, θ] and the
/// inputs of (8). Errors when ẋ² + ẏ² is zero or not finite.
#[inline]
pub fn state_from_flat(x: [f64; 3], y: [f64; 3]) -> Result<FlatState, FlatnessError> {
    let (xd, yd) = (x[1], y[1]);
    let n2 = xd * xd + yd * yd;
    if !(n2 > 0.0 && n2.is_finite()) {
        return Err(FlatnessError::ZeroSpeed { xd, yd });
    }
    let v = xd.hypot(yd);
    let theta = yd.atan2(xd);
    let w = (xd * y[2] - x[2] * yd) / n2;
    let u1 = (xd * x[2] + yd * y[2]) / v;
    Ok(FlatState {
        state: [x[0], y[0], v, theta],
        w,
        u1,
    })
}

/// B(θ, v) of (9): (ẍ, ÿ) = B·(u₁, u₂) for the slip-free extended model (8),
/// B = [[cos θ, −v sin θ], [sin θ, v cos θ]] (the printed "v_s" is read as v; det B = v).
#[inline]
pub fn b_matrix(theta: f64, v: f64) -> [[f64; 2]; 2] {
    let (s, c) = theta.sin_cos();
    [[c, -v * s], [s, v * c]]
}

/// B(θ, v)·u (float).
#[inline]
pub fn b_apply(theta: f64, v: f64, u: [f64; 2]) -> [f64; 2] {
    let b = b_matrix(theta, v);
    [
        b[0][0] * u[0] + b[0][1] * u[1],
        b[1][0] * u[0] + b[1][1] * u[1],
    ]
}

/// The inverse (10) of B(θ, v) with the speed saturated from below at `v_min` (erratum E11).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SaturatedInverse {
    /// B(θ, v_used)⁻¹ = [[cos θ, sin θ], [−sin θ / v_used, cos θ / v_used]].
    pub inverse: [[f64; 2]; 2],
    /// The speed actually used: max(v, v_min) (v_min also when v is NaN).
    pub v_used: f64,
    /// `true` when v < v_min (or NaN) and the floor was applied; the caller logs it.
    pub saturated: bool,
}

/// B(θ, max(v, v_min))⁻¹ (10), flagging saturation (E11). `v_min` must be > 0 (the caller's
/// contract; [`V_MIN`] is the paper's value).
#[inline]
pub fn b_inverse(theta: f64, v: f64, v_min: f64) -> SaturatedInverse {
    let saturated = v.is_nan() || v < v_min;
    let v_used = if saturated { v_min } else { v };
    let (s, c) = theta.sin_cos();
    SaturatedInverse {
        inverse: [[c, s], [-s / v_used, c / v_used]],
        v_used,
        saturated,
    }
}

/// Inputs u = B(θ, max(v, v_min))⁻¹·a (10) for desired flat accelerations `a`, with the
/// commanded acceleration actually produced by the nominal model, B(θ, v_used)·u, and the
/// saturation flag.
#[inline]
pub fn inputs_from_flat(theta: f64, v: f64, a: [f64; 2], v_min: f64) -> ([f64; 2], [f64; 2], bool) {
    let inv = b_inverse(theta, v, v_min);
    let m = inv.inverse;
    let u = [
        m[0][0] * a[0] + m[0][1] * a[1],
        m[1][0] * a[0] + m[1][1] * a[1],
    ];
    let v_cmd = b_apply(theta, inv.v_used, u);
    (u, v_cmd, inv.saturated)
}

//! Kinematics of the differential-drive robot with slip and disturbance: wheel-speed maps
//! (2)–(3), the uncertain kinematics (20) on the extended state (8), and the flat-output
//! derivatives ẋ, ẏ, ẍ, ÿ (docs/design.md §5).
//!
//! This module is the *float* model of the plant (the simulated truth, docs/design.md §1): it
//! proposes nothing and certifies nothing. The interval enclosures built on the same equations
//! live in [`super::enclosure`].

// The extended state of (8) is X = [x, y, v, θ] (positions, then the speed v added by the
// dynamic extension, then the heading in radians).
/// Index of the speed v in X.
const IV: usize = 2;
/// Index of the heading θ (radians) in X.
const ITHETA: usize = 3;

/// Wheel geometry of the robot: wheel radius r and half axle length b (the wheels are 2b
/// apart), as used by (2)–(3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelGeometry {
    /// Wheel radius r in metres.
    pub r: f64,
    /// Half the distance between the wheels, b, in metres.
    pub b: f64,
}

impl WheelGeometry {
    /// The paper's robot (section VII): r = 0.1 m, b = 0.15 m.
    pub const PAPER: WheelGeometry = WheelGeometry { r: 0.1, b: 0.15 };

    /// Body velocities from wheel angular speeds, (2)–(3): v = r(ω_r + ω_l)/2,
    /// w = r(ω_r − ω_l)/(2b). Returns `(v, w)` in m/s and rad/s (float arithmetic).
    #[inline]
    pub fn body_velocity(&self, omega_right: f64, omega_left: f64) -> (f64, f64) {
        let v = 0.5 * self.r * (omega_right + omega_left);
        let w = self.r * (omega_right - omega_left) / (2.0 * self.b);
        (v, w)
    }

    /// Wheel angular speeds from body velocities, the inverse of (2)–(3):
    /// ω_r = (v + b·w)/r, ω_l = (v − b·w)/r. Returns `(ω_r, ω_l)` in rad/s.
    #[inline]
    pub fn wheel_speeds(&self, v: f64, w: f64) -> (f64, f64) {
        ((v + self.b * w) / self.r, (v - self.b * w) / self.r)
    }
}

/// One instant of a slip/disturbance realization of (20)–(25): the slip velocities v_t
/// (forward), v_s (lateral), w_s (angular), the disturbances d_x, d_y, d_θ, and the time
/// derivatives of all six (needed for ẍ, ÿ and for the slope limits (23), (25)).
///
/// A value of this type is just data; whether it is admissible is decided by
/// [`super::uncertainty::check_admissible`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SlipDisturbance {
    /// Forward slip velocity v_t (m/s), bounded by |v_t| ≤ γ₁|v| (22).
    pub v_t: f64,
    /// Lateral slip velocity v_s (m/s), bounded by |v_s| ≤ γ₂|v| (22).
    pub v_s: f64,
    /// Angular slip velocity w_s (rad/s), bounded by |w_s| ≤ γ₃ (22).
    pub w_s: f64,
    /// Disturbance d_x (m/s) on ẋ, in [d̲₁, d̄₁] (24).
    pub d_x: f64,
    /// Disturbance d_y (m/s) on ẏ, in [d̲₂, d̄₂] (24).
    pub d_y: f64,
    /// Disturbance d_θ (rad/s) on θ̇, in [d̲₃, d̄₃] (24).
    pub d_theta: f64,
    /// v̇_t, bounded by |v̇_t| ≤ γ₄ (23).
    pub dv_t: f64,
    /// v̇_s, bounded by |v̇_s| ≤ γ₅ (23).
    pub dv_s: f64,
    /// ẇ_s, bounded by |ẇ_s| ≤ γ₆ (23).
    pub dw_s: f64,
    /// ḋ_x, in [d̲₄, d̄₄] (25).
    pub dd_x: f64,
    /// ḋ_y, in [d̲₅, d̄₅] (25).
    pub dd_y: f64,
    /// ḋ_θ, in [d̲₆, d̄₆] (25).
    pub dd_theta: f64,
}

impl SlipDisturbance {
    /// No slip, no disturbance: (20) reduces to the nominal model (8).
    pub const ZERO: SlipDisturbance = SlipDisturbance {
        v_t: 0.0,
        v_s: 0.0,
        w_s: 0.0,
        d_x: 0.0,
        d_y: 0.0,
        d_theta: 0.0,
        dv_t: 0.0,
        dv_s: 0.0,
        dw_s: 0.0,
        dd_x: 0.0,
        dd_y: 0.0,
        dd_theta: 0.0,
    };

    /// The six values (no derivatives) in the order v_t, v_s, w_s, d_x, d_y, d_θ: what the
    /// plant (20) itself needs (see [`rhs_values`]).
    #[inline]
    pub fn values(&self) -> [f64; 6] {
        [
            self.v_t,
            self.v_s,
            self.w_s,
            self.d_x,
            self.d_y,
            self.d_theta,
        ]
    }
}

/// Right-hand side of the uncertain kinematics (20) on the extended state (8):
/// with X = [x, y, v, θ] and u = [u₁, u₂],
///
/// ```text
/// ẋ = (v + v_t) cos θ + v_s sin θ + d_x
/// ẏ = (v + v_t) sin θ − v_s cos θ + d_y
/// v̇ = u₁
/// θ̇ = u₂ + w_s + d_θ
/// ```
///
/// Float arithmetic (the simulated truth). With [`SlipDisturbance::ZERO`] this is the nominal
/// model (8).
#[inline]
pub fn rhs(x: &[f64; 4], u: [f64; 2], s: &SlipDisturbance) -> [f64; 4] {
    let (sin, cos) = x[ITHETA].sin_cos();
    rhs_values(x, u, &s.values(), sin, cos)
}

/// [`rhs`] from the six values q = [v_t, v_s, w_s, d_x, d_y, d_θ] and `sin`, `cos` of θ = x[3]
/// supplied by the caller (the closed loop evaluates them cheaply near a known angle).
#[inline]
pub fn rhs_values(x: &[f64; 4], u: [f64; 2], q: &[f64; 6], sin: f64, cos: f64) -> [f64; 4] {
    let [xd, yd] = flat_velocity_values(x, q, sin, cos);
    [xd, yd, u[0], u[1] + q[2] + q[5]]
}

/// The flat-output velocities (ẋ, ẏ) of (20) (= σ₁₂, σ₂₂ of (26)) at state `x` under `s`.
#[inline]
pub fn flat_velocity(x: &[f64; 4], s: &SlipDisturbance) -> [f64; 2] {
    let (sin, cos) = x[ITHETA].sin_cos();
    flat_velocity_values(x, &s.values(), sin, cos)
}

/// [`flat_velocity`] from the six values q = [v_t, v_s, w_s, d_x, d_y, d_θ] and the caller's
/// `sin`, `cos` of θ = x[3].
#[inline]
pub fn flat_velocity_values(x: &[f64; 4], q: &[f64; 6], sin: f64, cos: f64) -> [f64; 2] {
    let w = x[IV] + q[0];
    [w * cos + q[1] * sin + q[3], w * sin - q[1] * cos + q[4]]
}

/// The flat-output accelerations (ẍ, ÿ) along (20) with v̇ = u₁ (docs/design.md §5), obtained by
/// differentiating ẋ, ẏ of (20) in time with θ̇ = u₂ + w_s + d_θ:
///
/// ```text
/// ẍ = cos θ·u₁ − v sin θ·u₂ − v sin θ(w_s + d_θ) + v̇_t cos θ − v_t sin θ·θ̇
///     + v̇_s sin θ + v_s cos θ·θ̇ + ḋ_x
/// ÿ = sin θ·u₁ + v cos θ·u₂ + v cos θ(w_s + d_θ) + v̇_t sin θ + v_t cos θ·θ̇
///     − v̇_s cos θ + v_s sin θ·θ̇ + ḋ_y
/// ```
///
/// Float arithmetic, term by term as written (the interval version groups differently; see
/// [`super::enclosure::lumped_uncertainty`]). With no slip and disturbance this is (9):
/// (ẍ, ÿ) = B(θ, v)·u.
#[inline]
pub fn flat_acceleration(x: &[f64; 4], u: [f64; 2], s: &SlipDisturbance) -> [f64; 2] {
    let (sin, cos) = x[ITHETA].sin_cos();
    let v = x[IV];
    let theta_dot = u[1] + s.w_s + s.d_theta;
    let xdd = cos * u[0] - v * sin * u[1] - v * sin * (s.w_s + s.d_theta) + s.dv_t * cos
        - s.v_t * sin * theta_dot
        + s.dv_s * sin
        + s.v_s * cos * theta_dot
        + s.dd_x;
    let ydd = sin * u[0]
        + v * cos * u[1]
        + v * cos * (s.w_s + s.d_theta)
        + s.dv_t * sin
        + s.v_t * cos * theta_dot
        - s.dv_s * cos
        + s.v_s * sin * theta_dot
        + s.dd_y;
    [xdd, ydd]
}

/// One classical Runge–Kutta step of (20) of length `h` with `u` held constant and the
/// realization given as a function of time (`slip(t)`), starting at time `t`. Float
/// arithmetic; a convenience for tests and the simulator, not a certified integrator.
#[inline]
pub fn rk4_step<F>(x: &[f64; 4], u: [f64; 2], t: f64, h: f64, slip: F) -> [f64; 4]
where
    F: Fn(f64) -> SlipDisturbance,
{
    let add = |a: &[f64; 4], k: &[f64; 4], c: f64| {
        [
            a[0] + c * k[0],
            a[1] + c * k[1],
            a[2] + c * k[2],
            a[3] + c * k[3],
        ]
    };
    let s0 = slip(t);
    let sm = slip(t + 0.5 * h);
    let s1 = slip(t + h);
    let k1 = rhs(x, u, &s0);
    let k2 = rhs(&add(x, &k1, 0.5 * h), u, &sm);
    let k3 = rhs(&add(x, &k2, 0.5 * h), u, &sm);
    let k4 = rhs(&add(x, &k3, h), u, &s1);
    let mut out = *x;
    for i in 0..4 {
        out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}

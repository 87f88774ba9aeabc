//! Flatness-based tracking controllers: FBTC (17) and the guaranteed GFBTC (48).
//!
//! Both apply the per-axis feedback (12)–(13) / (46)–(47) to the Brunovsky chains (11) and map
//! it to the robot inputs through B⁻¹ (10) with the speed floor of erratum E11. Controllers are
//! float code (docs/design.md §1): they certify nothing. What the certified observer needs from them
//! is the commanded flat acceleration v_cmd = B(θ̂, v̂)·u they report, which enters the
//! lumped uncertainty Δ = (ẍ, ÿ) − v_cmd exactly as reported.

use crate::exact::{ExactError, RMat, Rational};
use crate::interval::Interval;
use crate::robot::inputs_from_flat;

/// Gains of one axis: the error dynamics ë + K₂ė + K₁e = 0 of (14)–(16).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisGains {
    /// K₁ = Γ² (16).
    pub k1: f64,
    /// K₂ = 2ξΓ (16).
    pub k2: f64,
}

impl AxisGains {
    /// Gains from bandwidth Γ (rad/s) and damping ξ by (16): K₁ = Γ², K₂ = 2ξΓ, placing both
    /// roots of s² + K₂s + K₁ (14)–(15) at Γ(−ξ ± √(ξ² − 1)).
    pub fn from_bandwidth(gamma: f64, xi: f64) -> Self {
        AxisGains {
            k1: gamma * gamma,
            k2: 2.0 * xi * gamma,
        }
    }

    /// The paper's gains (section VII): Γ = 5 rad/s, ξ = 1 → K₁ = 25, K₂ = 10.
    pub fn paper() -> Self {
        Self::from_bandwidth(5.0, 1.0)
    }
}

/// Exact error-dynamics matrix H = [[0, 1], [−Γ², −2ξΓ]] of (18)–(19) for exact Γ, ξ (for the
/// Lyapunov certificate (52)).
pub fn error_dynamics_matrix(gamma: &Rational, xi: &Rational) -> Result<RMat, ExactError> {
    let k1 = Rational::from(gamma * gamma);
    let k2: Rational = Rational::from(xi * gamma) * 2u32;
    RMat::from_rows(vec![
        vec![Rational::new(), Rational::from(1)],
        vec![-k1, -k2],
    ])
}

/// Gains of both axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackingGains {
    /// x axis (K_x1, K_x2).
    pub x: AxisGains,
    /// y axis (K_y1, K_y2).
    pub y: AxisGains,
}

impl TrackingGains {
    /// Both axes with the paper's gains, [`AxisGains::paper`].
    pub fn paper() -> Self {
        TrackingGains {
            x: AxisGains::paper(),
            y: AxisGains::paper(),
        }
    }
}

/// One sample of the flat reference: `x = [σ_xd, σ̇_xd, σ̈_xd]`, `y = [σ_yd, σ̇_yd, σ̈_yd]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlatReference {
    /// Position, velocity and acceleration of the x reference.
    pub x: [f64; 3],
    /// Position, velocity and acceleration of the y reference.
    pub y: [f64; 3],
}

/// What a controller applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlOutput {
    /// Inputs u = [u₁, u₂] of the extended model (8).
    pub u: [f64; 2],
    /// The feedback values (v_x, v_y) of (12)–(13) or (46)–(47).
    pub feedback: [f64; 2],
    /// The commanded flat acceleration B(θ̂, v̂_used)·u (float), to be handed to the observer
    /// as v_cmd; equals `feedback` up to rounding.
    pub v_cmd: [f64; 2],
    /// `true` when the speed used in B⁻¹ was raised to v_min (erratum E11).
    pub saturated: bool,
}

/// The feedback law (12)–(13) (or (46)–(47) with an estimate) of both axes for the flat state
/// `sigma_x = [σ₁₁, σ₁₂]`, `sigma_y = [σ₂₁, σ₂₂]`: v = σ̈_d − K₂(σ̇ − σ̇_d) − K₁(σ − σ_d).
#[inline]
pub fn feedback(
    reference: &FlatReference,
    sigma_x: [f64; 2],
    sigma_y: [f64; 2],
    gains: &TrackingGains,
) -> [f64; 2] {
    let axis = |r: &[f64; 3], s: [f64; 2], g: &AxisGains| {
        r[2] - g.k2 * (s[1] - r[1]) - g.k1 * (s[0] - r[0])
    };
    [
        axis(&reference.x, sigma_x, &gains.x),
        axis(&reference.y, sigma_y, &gains.y),
    ]
}

/// FBTC (17) at the extended state `state = [x, y, v, θ]`: σ = (x, v cos θ), (y, v sin θ),
/// u = B(θ, max(v, v_min))⁻¹·(feedback). Per erratum E10 the caller feeds the nominal model
/// (8) integrated from the reference start, without measurements or uncertainty.
#[inline]
pub fn fbtc(
    reference: &FlatReference,
    state: &[f64; 4],
    gains: &TrackingGains,
    v_min: f64,
) -> ControlOutput {
    let (x, y, v, theta) = (state[0], state[1], state[2], state[3]);
    let (s, c) = theta.sin_cos();
    let fb = feedback(reference, [x, v * c], [y, v * s], gains);
    let (u, v_cmd, saturated) = inputs_from_flat(theta, v, fb, v_min);
    ControlOutput {
        u,
        feedback: fb,
        v_cmd,
        saturated,
    }
}

/// The interval observer's envelope at one instant, as consumed by GFBTC.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvelopeEstimate {
    /// Enclosures of σ₁₁ (position x) and σ₁₂ (velocity ẋ).
    pub sigma_x: [Interval; 2],
    /// Enclosures of σ₂₁ (position y) and σ₂₂ (velocity ẏ).
    pub sigma_y: [Interval; 2],
    /// Heading enclosure (radians, modulo 2π).
    pub theta: Interval,
    /// Speed enclosure.
    pub v: Interval,
}

/// The centre (43) of an envelope: σ̂ = (σ̲ + σ̄)/2, θ̂ = (θ̲ + θ̄)/2, v̂ = (v̲ + v̄)/2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvelopeCentre {
    /// (σ̂₁₁, σ̂₁₂).
    pub sigma_x: [f64; 2],
    /// (σ̂₂₁, σ̂₂₂).
    pub sigma_y: [f64; 2],
    /// θ̂.
    pub theta: f64,
    /// v̂.
    pub v: f64,
}

/// The centre (43) of `env` (inari's midpoint: finite for bounded intervals; 0 for ENTIRE).
#[inline]
pub fn envelope_centre(env: &EnvelopeEstimate) -> EnvelopeCentre {
    EnvelopeCentre {
        sigma_x: [env.sigma_x[0].mid(), env.sigma_x[1].mid()],
        sigma_y: [env.sigma_y[0].mid(), env.sigma_y[1].mid()],
        theta: env.theta.mid(),
        v: env.v.mid(),
    }
}

/// GFBTC (48): the feedback (46)–(47) at the envelope centre (43), mapped by
/// B̂⁻¹ = B(θ̂, max(v̂, v_min))⁻¹ (10), E11.
#[inline]
pub fn gfbtc(
    reference: &FlatReference,
    env: &EnvelopeEstimate,
    gains: &TrackingGains,
    v_min: f64,
) -> ControlOutput {
    gfbtc_at(reference, &envelope_centre(env), gains, v_min)
}

/// GFBTC (48) at a given point estimate `c` (the envelope's centre in (48); any documented
/// function of the envelope in gtrack's certified loop): the feedback (46)–(47) at c, mapped by
/// B̂⁻¹ = B(θ̂, max(v̂, v_min))⁻¹ (10), E11.
#[inline]
pub fn gfbtc_at(
    reference: &FlatReference,
    c: &EnvelopeCentre,
    gains: &TrackingGains,
    v_min: f64,
) -> ControlOutput {
    let fb = feedback(reference, c.sigma_x, c.sigma_y, gains);
    let (u, v_cmd, saturated) = inputs_from_flat(c.theta, c.v, fb, v_min);
    ControlOutput {
        u,
        feedback: fb,
        v_cmd,
        saturated,
    }
}

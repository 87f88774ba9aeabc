//! Bounds (22)–(25) on slip and disturbance, the noise bounds η̲, η̄, and the admissibility
//! check of a sampled realization (erratum E8).
//!
//! The bounds are kept as exact rationals (as given, e.g. parsed from "0.4") and as tight
//! outward intervals (for the run-time enclosures of [`super::enclosure`]). They are validated
//! once, at construction.

use super::model::SlipDisturbance;
use crate::exact::{parse_rational, ParseError, Rational};
use crate::interval::{from_rational, interval_or_entire, point, Ends, Interval};
use crate::verdict::Verdict;
use std::fmt;
use thiserror::Error;

/// Why a set of bounds is rejected.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum BoundsError {
    /// An uncertainty scale is negative.
    #[error("uncertainty scale {value} is negative; bounds scale by s >= 0")]
    NegativeScale {
        /// The offending scale, exact.
        value: String,
    },
    /// A slip bound γᵢ is negative.
    #[error("gamma{index} = {value} is negative; (22)-(23) need gamma >= 0")]
    NegativeGamma {
        /// 1-based index i of γᵢ.
        index: usize,
        /// The offending value, exact.
        value: String,
    },
    /// γ₁ ≥ 1: the forward slip may cancel the speed, so neither the speed nor the heading can be
    /// recovered from the velocity (docs/design.md §5).
    #[error("gamma1 = {value} must be < 1 for the heading/speed intersection")]
    SlipTooLarge {
        /// The offending value of γ₁, exact.
        value: String,
    },
    /// A lower bound exceeds its upper bound.
    #[error("{quantity}: lower bound {lower} exceeds upper bound {upper}")]
    Inverted {
        /// Which bound pair (`d1` … `d6`, `eta_x`, `eta_y`).
        quantity: &'static str,
        /// The lower bound, exact.
        lower: String,
        /// The upper bound, exact.
        upper: String,
    },
    /// A decimal could not be parsed exactly.
    #[error("{quantity}: {source}")]
    Parse {
        /// Which value was being parsed.
        quantity: &'static str,
        /// The parse error (carries the text).
        source: ParseError,
    },
}

const D_NAMES: [&str; 6] = ["d1", "d2", "d3", "d4", "d5", "d6"];
const ETA_NAMES: [&str; 2] = ["eta_x", "eta_y"];
const GAMMA_NAMES: [&str; 6] = ["gamma1", "gamma2", "gamma3", "gamma4", "gamma5", "gamma6"];

/// The bounds (22)–(25) and the measurement-noise bounds, validated.
///
/// * γ₁ … γ₆: |v_t| ≤ γ₁|v|, |v_s| ≤ γ₂|v|, |w_s| ≤ γ₃ (22); |v̇_t| ≤ γ₄, |v̇_s| ≤ γ₅,
///   |ẇ_s| ≤ γ₆ (23);
/// * d̲ᵢ ≤ dᵢ ≤ d̄ᵢ: i = 1, 2, 3 bound d_x, d_y, d_θ (24); i = 4, 5, 6 bound ḋ_x, ḋ_y, ḋ_θ (25);
/// * η̲ ≤ η ≤ η̄ for the x and y measurements (26).
///
/// Invariants (checked by [`UncertaintyBounds::new`]): every γ ≥ 0, γ₁ < 1, every lower bound ≤
/// its upper bound. Each interval field is the tightest binary64 interval containing the exact
/// value(s), so every enclosure built from them contains the exact-bound result.
#[derive(Clone, Debug, PartialEq)]
pub struct UncertaintyBounds {
    gamma: [Rational; 6],
    d_lower: [Rational; 6],
    d_upper: [Rational; 6],
    eta_lower: [Rational; 2],
    eta_upper: [Rational; 2],
    iv: DerivedIntervals,
}

/// Interval forms of the bounds and of the derived constants used at every step. All are
/// outward enclosures of the exact values computed from the rational bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DerivedIntervals {
    /// [γᵢ↓, γᵢ↑], i = 1..6 (index i − 1).
    pub gamma: [Interval; 6],
    /// [−γᵢ, γᵢ] (outward), the symmetric range of the bounded quantity.
    pub gamma_sym: [Interval; 6],
    /// [d̲ᵢ, d̄ᵢ] (outward), i = 1..6 (index i − 1).
    pub d: [Interval; 6],
    /// [η̲, η̄] (outward) for x (index 0) and y (index 1).
    pub eta: [Interval; 2],
    /// The enclosures of each exact end d̲ᵢ, d̄ᵢ, η̲, η̄ alone (`from_rational`), kept for the
    /// admissibility check, which needs them on every window.
    pub(crate) d_lower: [Interval; 6],
    pub(crate) d_upper: [Interval; 6],
    pub(crate) eta_lower: [Interval; 2],
    pub(crate) eta_upper: [Interval; 2],
    /// [1 − γ₁, 1 + γ₁] ⊇ {(v + v_t)/v : |v_t| ≤ γ₁|v|}.
    pub forward_factor: Interval,
    /// [1 − γ₁, √((1 + γ₁)² + γ₂²)] ⊇ {|(v + v_t, v_s)|/v : v > 0, (22)}, the speed divisor.
    pub speed_divisor: Interval,
    /// √((1 + γ₁)² + γ₂²) (outward): |(v + v_t, −v_s)| ≤ this × |v|.
    pub speed_gain: Interval,
    /// [−β, β] with β = atan(γ₂/(1 − γ₁)) (outward): the slip angle between the heading and the
    /// slip-free velocity direction, docs/design.md §5.
    pub slip_angle: Interval,
    /// Every constant above has magnitude at most 1e3, so the fast path of
    /// [`crate::robot::lumped_uncertainty`] cannot overflow (`proofs/fast-kernel.md`).
    pub fast_ok: bool,
    /// The ends (inf, sup) of the constants the Δ bound reads on every call, computed once:
    /// `gamma_sym`, `d`, `forward_factor`, `speed_gain`.
    pub(crate) ends: ConstantEnds,
}

/// The ends `(inf, sup)` of some [`DerivedIntervals`] (the same values `inf()`, `sup()` give
/// on every call).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ConstantEnds {
    pub gamma_sym: [(f64, f64); 6],
    pub d: [(f64, f64); 6],
    pub forward_factor: (f64, f64),
    pub speed_gain: (f64, f64),
}

impl UncertaintyBounds {
    /// Validates exact bounds and builds their interval forms.
    ///
    /// `gamma[i-1]` = γᵢ; `d_lower[i-1]`, `d_upper[i-1]` = d̲ᵢ, d̄ᵢ; `eta_*[0]` for x, `[1]`
    /// for y. Errors carry the offending value.
    pub fn new(
        gamma: [Rational; 6],
        d_lower: [Rational; 6],
        d_upper: [Rational; 6],
        eta_lower: [Rational; 2],
        eta_upper: [Rational; 2],
    ) -> Result<Self, BoundsError> {
        for (i, g) in gamma.iter().enumerate() {
            if *g < 0 {
                return Err(BoundsError::NegativeGamma {
                    index: i + 1,
                    value: g.to_string(),
                });
            }
        }
        if gamma[0] >= 1 {
            return Err(BoundsError::SlipTooLarge {
                value: gamma[0].to_string(),
            });
        }
        for i in 0..6 {
            if d_lower[i] > d_upper[i] {
                return Err(BoundsError::Inverted {
                    quantity: D_NAMES[i],
                    lower: d_lower[i].to_string(),
                    upper: d_upper[i].to_string(),
                });
            }
        }
        for i in 0..2 {
            if eta_lower[i] > eta_upper[i] {
                return Err(BoundsError::Inverted {
                    quantity: ETA_NAMES[i],
                    lower: eta_lower[i].to_string(),
                    upper: eta_upper[i].to_string(),
                });
            }
        }
        let iv = DerivedIntervals::from_exact(&gamma, &d_lower, &d_upper, &eta_lower, &eta_upper);
        Ok(UncertaintyBounds {
            gamma,
            d_lower,
            d_upper,
            eta_lower,
            eta_upper,
            iv,
        })
    }

    /// Every slip, disturbance and noise bound multiplied by the exact scale `s` ≥ 0 (the
    /// uncertainty sweeps: s = 1 is `self`). Fails as [`Self::new`] does, e.g. when s·γ₁ ≥ 1.
    pub fn scaled(&self, s: &Rational) -> Result<Self, BoundsError> {
        if *s < 0 {
            return Err(BoundsError::NegativeScale {
                value: s.to_string(),
            });
        }
        let m = |v: &Rational| Rational::from(v * s);
        Self::new(
            self.gamma.each_ref().map(m),
            self.d_lower.each_ref().map(m),
            self.d_upper.each_ref().map(m),
            self.eta_lower.each_ref().map(m),
            self.eta_upper.each_ref().map(m),
        )
    }

    /// Parses decimal strings exactly (never through f64) and validates, as [`Self::new`].
    pub fn from_decimals(
        gamma: [&str; 6],
        d_lower: [&str; 6],
        d_upper: [&str; 6],
        eta_lower: [&str; 2],
        eta_upper: [&str; 2],
    ) -> Result<Self, BoundsError> {
        fn parse<const N: usize>(
            text: [&str; N],
            names: [&'static str; N],
        ) -> Result<[Rational; N], BoundsError> {
            let mut out: [Rational; N] = std::array::from_fn(|_| Rational::new());
            for i in 0..N {
                out[i] = parse_rational(text[i]).map_err(|source| BoundsError::Parse {
                    quantity: names[i],
                    source,
                })?;
            }
            Ok(out)
        }
        Self::new(
            parse(gamma, GAMMA_NAMES)?,
            parse(d_lower, D_NAMES)?,
            parse(d_upper, D_NAMES)?,
            parse(eta_lower, ETA_NAMES)?,
            parse(eta_upper, ETA_NAMES)?,
        )
    }

    /// The bounds of the paper's simulation 1 (section VII.A): γ₁ = γ₂ = γ₃ = 0.4,
    /// γ₄ = γ₅ = γ₆ = 0.5, d₁, d₂, d₄, d₅ ∈ [−0.3, 0.3], d₃, d₆ ∈ [−0.25, 0.25],
    /// η_x ∈ [−0.1, 0.1], η_y ∈ [−0.2, 0.2] (exact decimals).
    pub fn simulation_1() -> Self {
        Self::from_decimals(
            ["0.4", "0.4", "0.4", "0.5", "0.5", "0.5"],
            ["-0.3", "-0.3", "-0.25", "-0.3", "-0.3", "-0.25"],
            ["0.3", "0.3", "0.25", "0.3", "0.3", "0.25"],
            ["-0.1", "-0.2"],
            ["0.1", "0.2"],
        )
        .unwrap_or_else(|e| unreachable!("the paper's simulation 1 bounds are valid: {e}"))
    }

    /// The bounds of the paper's simulation 2 (section VII.B): γ₁ = γ₂ = γ₃ = 0.8,
    /// γ₄ = γ₅ = γ₆ = 0.7, d₁, d₂, d₄, d₅ ∈ [−0.6, 0.6], d₃, d₆ ∈ [−0.5, 0.5],
    /// η_x ∈ [−0.5, 0.5], η_y ∈ [−0.4, 0.4] (exact decimals).
    pub fn simulation_2() -> Self {
        Self::from_decimals(
            ["0.8", "0.8", "0.8", "0.7", "0.7", "0.7"],
            ["-0.6", "-0.6", "-0.5", "-0.6", "-0.6", "-0.5"],
            ["0.6", "0.6", "0.5", "0.6", "0.6", "0.5"],
            ["-0.5", "-0.4"],
            ["0.5", "0.4"],
        )
        .unwrap_or_else(|e| unreachable!("the paper's simulation 2 bounds are valid: {e}"))
    }

    /// γᵢ exactly, `i` in 1..=6. Panics on an index outside 1..=6 (a programming error).
    pub fn gamma(&self, i: usize) -> &Rational {
        &self.gamma[i - 1]
    }

    /// d̲ᵢ exactly, `i` in 1..=6.
    pub fn d_lower(&self, i: usize) -> &Rational {
        &self.d_lower[i - 1]
    }

    /// d̄ᵢ exactly, `i` in 1..=6.
    pub fn d_upper(&self, i: usize) -> &Rational {
        &self.d_upper[i - 1]
    }

    /// η̲ exactly; `axis` 0 = x, 1 = y.
    pub fn eta_lower(&self, axis: usize) -> &Rational {
        &self.eta_lower[axis]
    }

    /// η̄ exactly; `axis` 0 = x, 1 = y.
    pub fn eta_upper(&self, axis: usize) -> &Rational {
        &self.eta_upper[axis]
    }

    /// The interval forms and derived constants (outward enclosures of the exact values).
    #[inline]
    pub fn intervals(&self) -> &DerivedIntervals {
        &self.iv
    }
}

impl DerivedIntervals {
    fn from_exact(
        gamma: &[Rational; 6],
        d_lower: &[Rational; 6],
        d_upper: &[Rational; 6],
        eta_lower: &[Rational; 2],
        eta_upper: &[Rational; 2],
    ) -> Self {
        let g: [Interval; 6] = std::array::from_fn(|i| from_rational(&gamma[i]));
        let gamma_sym: [Interval; 6] = std::array::from_fn(|i| (-g[i]).convex_hull(g[i]));
        let (d_lower, d_upper) = (d_lower.each_ref(), d_upper.each_ref());
        let (d_lower, d_upper) = (d_lower.map(from_rational), d_upper.map(from_rational));
        let (eta_lower, eta_upper) = (eta_lower.each_ref(), eta_upper.each_ref());
        let (eta_lower, eta_upper) = (eta_lower.map(from_rational), eta_upper.map(from_rational));
        let d: [Interval; 6] = std::array::from_fn(|i| d_lower[i].convex_hull(d_upper[i]));
        let eta: [Interval; 2] = std::array::from_fn(|i| eta_lower[i].convex_hull(eta_upper[i]));
        let one = point(1.0);
        let forward_factor = one + gamma_sym[0];
        let one_minus = one - g[0];
        let speed_gain = ((one + g[0]).sqr() + g[1].sqr()).sqrt();
        let speed_divisor = one_minus.convex_hull(speed_gain);
        // β = atan(γ₂ / (1 − γ₁)); 1 − γ₁ > 0 by validation. atan is increasing, so the upper
        // end of the enclosure of atan over the quotient enclosure bounds β from above.
        let beta = (g[1] / one_minus).atan().sup();
        let ends = |x: Interval| (x.inf(), x.sup());
        let small = |x: &Interval| x.mag() <= 1e3;
        let fast_ok = g.iter().chain(&gamma_sym).chain(&d).all(small)
            && [forward_factor, speed_gain].iter().all(small);
        DerivedIntervals {
            gamma: g,
            gamma_sym,
            d,
            eta,
            d_lower,
            d_upper,
            eta_lower,
            eta_upper,
            forward_factor,
            speed_divisor,
            speed_gain,
            slip_angle: interval_or_entire(-beta, beta),
            fast_ok,
            ends: ConstantEnds {
                gamma_sym: gamma_sym.map(ends),
                d: d.map(ends),
                forward_factor: ends(forward_factor),
                speed_gain: ends(speed_gain),
            },
        }
    }
}

/// Which quantity of a realization violated its bound (E8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Quantity {
    /// Forward slip v_t.
    SlipForward,
    /// Lateral slip v_s.
    SlipLateral,
    /// Angular slip w_s.
    SlipAngular,
    /// v̇_t.
    SlipForwardRate,
    /// v̇_s.
    SlipLateralRate,
    /// ẇ_s.
    SlipAngularRate,
    /// Disturbance d_x.
    DisturbanceX,
    /// Disturbance d_y.
    DisturbanceY,
    /// Disturbance d_θ.
    DisturbanceTheta,
    /// ḋ_x.
    DisturbanceXRate,
    /// ḋ_y.
    DisturbanceYRate,
    /// ḋ_θ.
    DisturbanceThetaRate,
    /// Measurement noise η_x.
    NoiseX,
    /// Measurement noise η_y.
    NoiseY,
}

impl Quantity {
    /// Every quantity, in declaration order (the order in which [`check_admissible`] checks
    /// the amplitudes of a sample).
    pub const ALL: [Quantity; 14] = [
        Quantity::SlipForward,
        Quantity::SlipLateral,
        Quantity::SlipAngular,
        Quantity::SlipForwardRate,
        Quantity::SlipLateralRate,
        Quantity::SlipAngularRate,
        Quantity::DisturbanceX,
        Quantity::DisturbanceY,
        Quantity::DisturbanceTheta,
        Quantity::DisturbanceXRate,
        Quantity::DisturbanceYRate,
        Quantity::DisturbanceThetaRate,
        Quantity::NoiseX,
        Quantity::NoiseY,
    ];
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Quantity::SlipForward => "v_t",
            Quantity::SlipLateral => "v_s",
            Quantity::SlipAngular => "w_s",
            Quantity::SlipForwardRate => "dv_t/dt",
            Quantity::SlipLateralRate => "dv_s/dt",
            Quantity::SlipAngularRate => "dw_s/dt",
            Quantity::DisturbanceX => "d_x",
            Quantity::DisturbanceY => "d_y",
            Quantity::DisturbanceTheta => "d_theta",
            Quantity::DisturbanceXRate => "dd_x/dt",
            Quantity::DisturbanceYRate => "dd_y/dt",
            Quantity::DisturbanceThetaRate => "dd_theta/dt",
            Quantity::NoiseX => "eta_x",
            Quantity::NoiseY => "eta_y",
        })
    }
}

/// Whether a bound on a value or on its change between samples was violated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ViolationKind {
    /// The sampled value is outside its bound ((22), (24), the noise bound, or the recorded
    /// derivative outside (23), (25)).
    Amplitude,
    /// The change from sample `index` to `index + 1` exceeds h × the derivative bound (a
    /// necessary condition of (23), (25) by the mean-value theorem).
    Slope,
}

/// The first violation found in a realization: which quantity, where, its value and the allowed
/// range. `value` is the sample (or, for [`ViolationKind::Slope`], the difference of consecutive
/// samples, rounded to nearest); `allowed_*` are outward roundings of the exact allowed range:
/// [−b, b] for a symmetric bound |value| ≤ b (the slip bounds (22) with b = γᵢ|v|, the constant
/// γ₃–γ₆ bounds and the γ₄–γ₆ slope limits), the box otherwise. The decision itself was exact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdmissibilityViolation {
    /// The offending quantity.
    pub quantity: Quantity,
    /// Amplitude or slope.
    pub kind: ViolationKind,
    /// Sample index (for a slope, the first of the two samples).
    pub index: usize,
    /// The offending value.
    pub value: f64,
    /// Lower end of the allowed range (rounded down).
    pub allowed_lower: f64,
    /// Upper end of the allowed range (rounded up).
    pub allowed_upper: f64,
}

impl fmt::Display for AdmissibilityViolation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = match self.kind {
            ViolationKind::Amplitude => "value",
            ViolationKind::Slope => "change to the next sample",
        };
        write!(
            f,
            "{} {} at sample {} is {:e}, allowed [{:e}, {:e}]",
            self.quantity, what, self.index, self.value, self.allowed_lower, self.allowed_upper
        )
    }
}

/// What an admissible realization certifies: every sample satisfies (22)–(25) and the noise
/// bounds, and consecutive samples respect the slope limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AdmissibleCertificate {
    /// Number of samples checked.
    pub samples: usize,
    /// How many comparisons were too close for the interval fast path and were decided in
    /// exact rational arithmetic.
    pub exact_decisions: usize,
}

/// Why a realization could not be checked at all.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum AdmissibilityError {
    /// The series have different lengths.
    #[error("series lengths differ: {slip} slip samples, {speed} speeds, {noise} noise samples")]
    LengthMismatch {
        /// Number of slip/disturbance samples.
        slip: usize,
        /// Number of speed samples.
        speed: usize,
        /// Number of noise samples.
        noise: usize,
    },
    /// The sample period is not positive.
    #[error("sample period h = {h} must be > 0")]
    NonPositiveStep {
        /// The offending h, exact.
        h: String,
    },
}

/// Decides `lo ≤ value ≤ hi` where `value`, `lo`, `hi` are enclosed by the given intervals,
/// falling back to the exact decision `exact()` when the enclosures overlap.
struct Decider {
    exact_decisions: usize,
}

impl Decider {
    /// `lo ≤ value ≤ hi` for values and limits given by enclosures; the exact decision
    /// `exact()` when they overlap. The enclosures are [`Ends`] (outward, `proofs/fast-kernel.md`)
    /// or inari intervals converted to them; an empty or NaN end decides `false`.
    #[inline]
    fn within(&mut self, value: Ends, lo: Ends, hi: Ends, exact: impl FnOnce() -> bool) -> bool {
        let valid = |e: Ends| e.lo <= e.hi;
        if !(valid(value) && valid(lo) && valid(hi)) {
            return false;
        }
        if value.lo >= lo.hi && value.hi <= hi.lo {
            return true;
        }
        if value.hi < lo.lo || value.lo > hi.hi {
            return false;
        }
        self.exact_decisions += 1;
        exact()
    }
}

fn exact_f64(x: f64) -> Option<Rational> {
    Rational::from_f64(x)
}

/// Checks a sampled realization against (22)–(25) and the noise bounds (erratum E8).
///
/// `slip[i]`, `speed[i]` (the true v) and `noise[i]` = (η_x, η_y) are the values at t = i·h.
/// At every sample: |v_t| ≤ γ₁|v|, |v_s| ≤ γ₂|v|, |w_s| ≤ γ₃, the recorded derivatives within
/// (23), (25), d within (24), η within its box. Between samples (slope limits, necessary by the
/// mean-value theorem): |Δv_t| ≤ γ₄h, |Δv_s| ≤ γ₅h, |Δw_s| ≤ γ₆h, Δd_x ∈ h[d̲₄, d̄₄],
/// Δd_y ∈ h[d̲₅, d̄₅], Δd_θ ∈ h[d̲₆, d̄₆].
///
/// Every decision is exact: binary64 samples are exact rationals, the bounds are the exact
/// rationals given; an interval fast path decides the clear cases and provably agrees with the
/// exact comparison. A NaN or infinite sample is a violation. Returns the *first* violation
/// (lowest sample index; within a sample, amplitudes before slopes, in [`Quantity`] order), or
/// the certificate. Only samples are checked: admissibility between samples in continuous time
/// is the generator's obligation (this is a necessary condition, not a sufficient one).
pub fn check_admissible(
    bounds: &UncertaintyBounds,
    slip: &[SlipDisturbance],
    speed: &[f64],
    noise: &[[f64; 2]],
    h: &Rational,
) -> Result<Verdict<AdmissibleCertificate, AdmissibilityViolation>, AdmissibilityError> {
    if slip.len() != speed.len() || slip.len() != noise.len() {
        return Err(AdmissibilityError::LengthMismatch {
            slip: slip.len(),
            speed: speed.len(),
            noise: noise.len(),
        });
    }
    if *h <= 0 {
        return Err(AdmissibilityError::NonPositiveStep { h: h.to_string() });
    }
    let lim = Limits::new(bounds, h);
    let mut dec = Decider { exact_decisions: 0 };
    let n = slip.len();
    for i in 0..n {
        let checked = lim
            .amplitudes(&mut dec, i, &slip[i], speed[i], noise[i])
            .and_then(|()| match slip.get(i + 1) {
                Some(next) => lim.slopes(&mut dec, i, &slip[i], next),
                None => Ok(()),
            });
        if let Err(v) = checked {
            return Ok(Verdict::Refuted(v));
        }
    }
    Ok(Verdict::Certified(AdmissibleCertificate {
        samples: n,
        exact_decisions: dec.exact_decisions,
    }))
}

/// The limits of [`check_admissible`] as tight enclosures of the exact bounds, computed once
/// (not per sample), beside the exact bounds that decide the close cases.
struct Limits<'a> {
    bounds: &'a UncertaintyBounds,
    h: &'a Rational,
    /// Enclosures of the bounds' derived intervals (γ, d, η).
    iv: &'a DerivedIntervals,
    gamma_e: [Ends; 6],
    d_lo_e: [Ends; 6],
    d_hi_e: [Ends; 6],
    eta_lo_e: [Ends; 2],
    eta_hi_e: [Ends; 2],
    /// γᵢh (i = 4, 5, 6): the symmetric slope limits per step.
    sym_slope: [Interval; 3],
    sym_slope_e: [Ends; 3],
    /// h·[d̲ᵢ, d̄ᵢ] (i = 4, 5, 6): the box slope limits per step.
    box_allowed: [Interval; 3],
    box_lo_e: [Ends; 3],
    box_hi_e: [Ends; 3],
}

impl<'a> Limits<'a> {
    fn new(bounds: &'a UncertaintyBounds, h: &'a Rational) -> Self {
        let iv = bounds.intervals();
        let h_iv = from_rational(h);
        let (d_lo_iv, d_hi_iv) = (iv.d_lower, iv.d_upper);
        let (eta_lo_iv, eta_hi_iv) = (iv.eta_lower, iv.eta_upper);
        let sym_slope: [Interval; 3] = std::array::from_fn(|k| iv.gamma[3 + k] * h_iv);
        let box_allowed: [Interval; 3] = std::array::from_fn(|k| iv.d[3 + k] * h_iv);
        let box_lo: [Interval; 3] = std::array::from_fn(|k| d_lo_iv[3 + k] * h_iv);
        let box_hi: [Interval; 3] = std::array::from_fn(|k| d_hi_iv[3 + k] * h_iv);
        Limits {
            bounds,
            h,
            iv,
            gamma_e: iv.gamma.map(Ends::of),
            d_lo_e: d_lo_iv.map(Ends::of),
            d_hi_e: d_hi_iv.map(Ends::of),
            eta_lo_e: eta_lo_iv.map(Ends::of),
            eta_hi_e: eta_hi_iv.map(Ends::of),
            sym_slope,
            sym_slope_e: sym_slope.map(Ends::of),
            box_allowed,
            box_lo_e: box_lo.map(Ends::of),
            box_hi_e: box_hi.map(Ends::of),
        }
    }

    /// The amplitude bounds at sample i, in [`Quantity`] order.
    fn amplitudes(
        &self,
        dec: &mut Decider,
        i: usize,
        s: &SlipDisturbance,
        v: f64,
        eta: [f64; 2],
    ) -> Result<(), AdmissibilityViolation> {
        let bounds = self.bounds;
        let amplitude = |q, val, allowed| violation(q, ViolationKind::Amplitude, i, val, allowed);
        // Symmetric slip bounds scaled by |v| (22).
        let abs_v = v.abs();
        for (q, val, gi) in [
            (Quantity::SlipForward, s.v_t, 0),
            (Quantity::SlipLateral, s.v_s, 1),
        ] {
            let bound = self.gamma_e[gi] * Ends::point(abs_v);
            let ok = dec.within(Ends::point(val), -bound, bound, || {
                match (exact_f64(val), exact_f64(abs_v)) {
                    (Some(x), Some(a)) => x.abs() <= Rational::from(&bounds.gamma[gi] * &a),
                    _ => false,
                }
            });
            if !ok {
                return Err(amplitude(q, val, symmetric(bound.to_interval())));
            }
        }
        // Symmetric constant bounds: w_s (γ₃), v̇_t (γ₄), v̇_s (γ₅), ẇ_s (γ₆).
        for (q, val, gi) in [
            (Quantity::SlipAngular, s.w_s, 2),
            (Quantity::SlipForwardRate, s.dv_t, 3),
            (Quantity::SlipLateralRate, s.dv_s, 4),
            (Quantity::SlipAngularRate, s.dw_s, 5),
        ] {
            let g = self.gamma_e[gi];
            let ok = dec.within(Ends::point(val), -g, g, || {
                exact_f64(val).is_some_and(|x| x.abs() <= bounds.gamma[gi])
            });
            if !ok {
                return Err(amplitude(q, val, symmetric(g.to_interval())));
            }
        }
        // Boxes (24), (25) and the noise boxes.
        for (q, val, di) in [
            (Quantity::DisturbanceX, s.d_x, 0),
            (Quantity::DisturbanceY, s.d_y, 1),
            (Quantity::DisturbanceTheta, s.d_theta, 2),
            (Quantity::DisturbanceXRate, s.dd_x, 3),
            (Quantity::DisturbanceYRate, s.dd_y, 4),
            (Quantity::DisturbanceThetaRate, s.dd_theta, 5),
        ] {
            let (lo, hi) = (&bounds.d_lower[di], &bounds.d_upper[di]);
            if !in_box(dec, val, lo, hi, self.d_lo_e[di], self.d_hi_e[di]) {
                return Err(amplitude(q, val, self.iv.d[di]));
            }
        }
        for (axis, q) in [(0, Quantity::NoiseX), (1, Quantity::NoiseY)] {
            let (lo, hi) = (&bounds.eta_lower[axis], &bounds.eta_upper[axis]);
            let (lo_e, hi_e) = (self.eta_lo_e[axis], self.eta_hi_e[axis]);
            if !in_box(dec, eta[axis], lo, hi, lo_e, hi_e) {
                return Err(amplitude(q, eta[axis], self.iv.eta[axis]));
            }
        }
        Ok(())
    }

    /// The slope limits from sample i (values `s`) to sample i + 1 (values `t`).
    fn slopes(
        &self,
        dec: &mut Decider,
        i: usize,
        s: &SlipDisturbance,
        t: &SlipDisturbance,
    ) -> Result<(), AdmissibilityViolation> {
        let (bounds, h) = (self.bounds, self.h);
        let exact_diff = |a: f64, b: f64| match (exact_f64(a), exact_f64(b)) {
            (Some(a), Some(b)) => Some(Rational::from(&b - &a)),
            _ => None,
        };
        for (q, a, b, k) in [
            (Quantity::SlipForward, s.v_t, t.v_t, 0),
            (Quantity::SlipLateral, s.v_s, t.v_s, 1),
            (Quantity::SlipAngular, s.w_s, t.w_s, 2),
        ] {
            let diff = Ends::point(b) - Ends::point(a);
            let lim = self.sym_slope_e[k];
            let ok = dec.within(diff, -lim, lim, || {
                exact_diff(a, b)
                    .is_some_and(|d| d.abs() <= Rational::from(&bounds.gamma[3 + k] * h))
            });
            if !ok {
                return Err(violation(
                    q,
                    ViolationKind::Slope,
                    i,
                    b - a,
                    symmetric(self.sym_slope[k]),
                ));
            }
        }
        for (q, a, b, k) in [
            (Quantity::DisturbanceX, s.d_x, t.d_x, 0),
            (Quantity::DisturbanceY, s.d_y, t.d_y, 1),
            (Quantity::DisturbanceTheta, s.d_theta, t.d_theta, 2),
        ] {
            let diff = Ends::point(b) - Ends::point(a);
            let ok = dec.within(diff, self.box_lo_e[k], self.box_hi_e[k], || {
                exact_diff(a, b).is_some_and(|d| {
                    let lo = Rational::from(&bounds.d_lower[3 + k] * h);
                    let hi = Rational::from(&bounds.d_upper[3 + k] * h);
                    lo <= d && d <= hi
                })
            });
            if !ok {
                return Err(violation(
                    q,
                    ViolationKind::Slope,
                    i,
                    b - a,
                    self.box_allowed[k],
                ));
            }
        }
        Ok(())
    }
}

fn in_box(
    dec: &mut Decider,
    val: f64,
    lo: &Rational,
    hi: &Rational,
    lo_iv: Ends,
    hi_iv: Ends,
) -> bool {
    dec.within(Ends::point(val), lo_iv, hi_iv, || {
        exact_f64(val).is_some_and(|x| *lo <= x && x <= *hi)
    })
}

/// The allowed range [−b, b] of a symmetric bound |value| ≤ b, from an enclosure
/// [b̲, b̄] ∋ b ≥ 0: the hull of −[b̲, b̄] and [b̲, b̄] is [−b̄, b̄] ⊇ [−b, b] (negation is exact).
fn symmetric(bound: Interval) -> Interval {
    (-bound).convex_hull(bound)
}

fn violation(
    quantity: Quantity,
    kind: ViolationKind,
    index: usize,
    value: f64,
    allowed: Interval,
) -> AdmissibilityViolation {
    AdmissibilityViolation {
        quantity,
        kind,
        index,
        value,
        allowed_lower: allowed.inf(),
        allowed_upper: allowed.sup(),
    }
}

#[cfg(test)]
mod tests {
    use super::UncertaintyBounds;
    use crate::exact::Rational;
    use crate::interval::Interval;

    /// The cached ends of the Δ bound's constants are the constants' own `inf`, `sup`, bit for
    /// bit, for both simulations and a scaled copy.
    #[test]
    fn cached_constant_ends_are_the_intervals_ends() {
        let bits = |x: Interval, (lo, hi): (f64, f64)| {
            x.inf().to_bits() == lo.to_bits() && x.sup().to_bits() == hi.to_bits()
        };
        let quarter = Rational::from((1, 4));
        let s1 = UncertaintyBounds::simulation_1();
        let scaled = s1.scaled(&quarter).expect("scaled bounds");
        for b in [s1, UncertaintyBounds::simulation_2(), scaled] {
            let iv = b.intervals();
            let k = &iv.ends;
            assert!((0..6).all(|i| bits(iv.gamma_sym[i], k.gamma_sym[i])));
            assert!((0..6).all(|i| bits(iv.d[i], k.d[i])));
            assert!(bits(iv.forward_factor, k.forward_factor));
            assert!(bits(iv.speed_gain, k.speed_gain));
        }
    }
}

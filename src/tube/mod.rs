//! A certified tracking-error tube for the certified GFBTC closed loop (`proofs/tube.md`).
//!
//! [`certify_tube`] proves, for every admissible realization of a scenario whose uncertainty
//! bounds are multiplied by S (and, with [`Start::OnReference`], its initial box too), that the tracking error
//! e = σ − σ_d of the loop of [`crate::sim::run_with`] (certified mode, GFBTC, the default
//! estimator [`crate::sim::Estimator::LuenbergerInEnvelope`]) satisfies |e_i(t_k)| ≤ ρ_i(t_k)
//! on every grid time of the horizon. The argument is an induction over periods: a one-period
//! bound map F, causal by construction (the bounds at t_{k+1} use those at t_k only), applied
//! to a candidate tube T; the check is F(T_k) ⊆ T_{k+1} with a stated relative margin, every
//! inequality decided in outward-rounded intervals. The candidate and the margins are the
//! certificate's witnesses ([`TubeOutcome::tube`]).
//!
//! Layer: above [`crate::sim`], [`crate::robot`] and [`crate::reference`]; below the
//! certificate writer and the report.

mod bound;
mod kernel;
mod linear;
mod trace;

pub use bound::{DeltaParts, PeriodReport, TubeState};
pub use trace::trace_csv;

use crate::exact::Rational;
use crate::reference::Reference;
use crate::robot::UncertaintyBounds;
use crate::sim::{Mode, Scenario, ScenarioFile};

/// Documented constants of the argument (`proofs/tube.md` §7). The rounding allowances bound
/// the binary64 controller code the loop runs (the feedback, B̂⁻¹ and B̂·u, the point
/// estimator's RK4, the heading filter); each is orders of magnitude above the standard
/// rounding-error bound of that code. Unknown fields are refused (a certificate's input hash
/// is computed over these fields only).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TubeSettings {
    /// The ultimate bound ρ∞ is the largest ρ over grid times t ≥ this (s).
    pub ultimate_from: f64,
    /// Relative inflation of each candidate bound over F's value (the invariance margin).
    pub inflation: f64,
    /// Added to half the heading enclosure's width (its bound A_k, or the switch width W) for
    /// |θ − θ̂| when θ̂ is the enclosure's centre: the width test's and the midpoint's rounding
    /// (rad). Under A4 (endpoints below 2³⁰) each errs by at most a spacing, 2⁻²² ≈ 2.4·10⁻⁷.
    pub centre_rounding: f64,
    /// Growth of the heading enclosure's width per period by outward rounding, times
    /// (1 + h·θ̇̄) (rad, §6.7). Θ + h·(u₂ + [−γ₃, γ₃] + [d̲₃, d̄₃]) rounds each end of Θ + ·
    /// outward by at most one spacing below 2³⁰ (A4), 2·2⁻²³ ≈ 2.4·10⁻⁷ for both, and the
    /// rate's two sums and the product by h by a few units in the last place of
    /// h·(|u₂| + γ₃ + |d₃|), about 10⁻¹⁵·h·θ̇̄: 5·10⁻⁷ is twice the first and 10⁸ times the
    /// second.
    pub heading_width_rounding: f64,
    /// Relative rounding allowance of the feedback and of v_cmd = B̂·B̂⁻¹·w.
    pub command_rounding: f64,
    /// Rounding allowance of one point-estimator step, relative to its operands' size.
    pub estimator_rounding: f64,
    /// Rounding allowance of one heading-filter step, relative to 1 + |θ̂| + π.
    pub filter_rounding: f64,
    /// Growth of the speed enclosure's width per period, relative to 1 + v̄ (outward rounding
    /// of V + h·u₁).
    pub speed_rounding: f64,
    /// Error of the filter's binary64 atan2 (rad).
    pub atan_rounding: f64,
    /// λ₀ ∈ [0, 1], the clamp's nominal factor (§3, §6.1): the clamped estimate is
    /// σ̂ − σ = λ·ε with λ_j ∈ [0, 1] per component; the joint recursion carries the feedback
    /// K·(e + λ₀ε) and the rest, |K(λ − λ₀)ε| ≤ max(λ₀, 1 − λ₀)·K·|ε|, as an input. Any value
    /// in [0, 1] is sound; ½ halves the residual.
    #[serde(default = "default_clamp_nominal")]
    pub clamp_nominal: f64,
}

fn default_clamp_nominal() -> f64 {
    0.5
}

impl Default for TubeSettings {
    fn default() -> Self {
        TubeSettings {
            ultimate_from: 2.0,
            inflation: 1e-9,
            centre_rounding: 1e-6,
            heading_width_rounding: 5e-7,
            command_rounding: 1e-12,
            estimator_rounding: 1e-13,
            filter_rounding: 1e-13,
            speed_rounding: 1e-13,
            atan_rounding: 1e-12,
            clamp_nominal: default_clamp_nominal(),
        }
    }
}

impl TubeSettings {
    /// Whether a certificate's settings may be trusted by a checker: every rounding allowance
    /// the proof's assumption A3 rests on is at least its documented default (a smaller one
    /// is a claim about the float code nobody has argued), `command_rounding` is below ½
    /// (U's denominator 1 − 2ε_r stays positive), the inflation is nonnegative, and ρ∞'s
    /// window [`TubeSettings::ultimate_from`, horizon] is non-empty (otherwise ρ∞ would be the
    /// maximum over no sample). `Err` names the first field that is not, with its value.
    pub fn check_sound(&self, horizon: f64) -> Result<(), String> {
        let d = TubeSettings::default();
        let allowances = [
            ("centre_rounding", self.centre_rounding, d.centre_rounding),
            (
                "heading_width_rounding",
                self.heading_width_rounding,
                d.heading_width_rounding,
            ),
            (
                "command_rounding",
                self.command_rounding,
                d.command_rounding,
            ),
            (
                "estimator_rounding",
                self.estimator_rounding,
                d.estimator_rounding,
            ),
            ("filter_rounding", self.filter_rounding, d.filter_rounding),
            ("speed_rounding", self.speed_rounding, d.speed_rounding),
            ("atan_rounding", self.atan_rounding, d.atan_rounding),
        ];
        for (name, value, least) in allowances {
            if !value.is_finite() || value < least {
                return Err(format!(
                    "settings.{name} = {value:e} is not a finite number at or above the \
                     documented allowance {least:e}"
                ));
            }
        }
        // U = ‖v_cmd‖/(1 − 2ε_r) (§6.1) bounds ‖B̂u‖ only while 2ε_r < 1: a larger allowance
        // is not more conservative there, it flips the sign of U and of the Δ bound.
        if self.command_rounding.is_nan() || self.command_rounding >= 0.5 {
            return Err(format!(
                "settings.command_rounding = {:e} is not below 1/2 (U = ‖v_cmd‖/(1 − 2ε_r))",
                self.command_rounding
            ));
        }
        if !self.inflation.is_finite() || self.inflation < 0.0 {
            return Err(format!(
                "settings.inflation = {:e} is not a finite nonnegative number",
                self.inflation
            ));
        }
        if !(0.0..=1.0).contains(&self.clamp_nominal) {
            return Err(format!(
                "settings.clamp_nominal = {} is outside [0, 1]",
                self.clamp_nominal
            ));
        }
        if !(0.0..=horizon).contains(&self.ultimate_from) {
            return Err(format!(
                "settings.ultimate_from = {} s is outside the horizon [0, {horizon}] s",
                self.ultimate_from
            ));
        }
        Ok(())
    }
}

/// The inequality of the argument that the bounds could not establish.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Inequality {
    /// The initial heading error |θ(0) − θ̂(0)| < π over the initial box (§5; required only
    /// when A_0 ≥ W, i.e. the loop may use the heading filter at t = 0).
    InitialHeading,
    /// v > 0 over the period (§6.2): excess = how far the lower bound is below 0.
    SpeedPositive,
    /// v̂ ≥ v_min (no saturation in B̂⁻¹, §6.2): excess = v_min − lower bound of v̂.
    SpeedSaturation,
    /// (‖ε_v‖ + ‖d‖) ≤ v(1 − γ₁): the estimated velocity's direction is within π/2 of the
    /// true one (§6.6, required only where A ≥ W): excess = ratio − 1.
    DirectionRatio,
    /// The heading filter's innovation stays within (−π, π) (§6.6, required only where
    /// A ≥ W): excess = bound − π.
    HeadingWrap,
    /// Assumption A4 (§1, §6.7): the heading enclosure's endpoints and the filter's θ̂ stay
    /// below 2³⁰ rad in magnitude: excess = the bound − 2³⁰.
    HeadingMagnitude,
    /// A bound became non-finite or the heading bound reached π.
    NonFinite,
    /// The candidate does not contain F of itself (checker only): excess = F − T.
    Invariance,
}

impl Inequality {
    /// A short description for reports.
    pub fn describe(self) -> &'static str {
        match self {
            Inequality::InitialHeading => "initial heading error below π",
            Inequality::SpeedPositive => "wheel speed v > 0",
            Inequality::SpeedSaturation => "speed estimate v̂ ≥ v_min (no saturation)",
            Inequality::DirectionRatio => {
                "(‖ε_v‖ + ‖d‖) ≤ v(1 − γ₁) (estimated velocity direction)"
            }
            Inequality::HeadingWrap => "heading-filter innovation inside (−π, π)",
            Inequality::HeadingMagnitude => "heading endpoints and θ̂ below 2³⁰ rad (A4)",
            Inequality::NonFinite => "finite bounds, heading bound below π",
            Inequality::Invariance => "F(T_k) ⊆ T_{k+1}",
        }
    }
}

/// Where and by how much the argument failed.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TubeFailure {
    /// The inequality.
    pub inequality: Inequality,
    /// Grid time t_k of the failing period (s).
    pub t: f64,
    /// The axis (0 = x, 1 = y) when the inequality is per axis.
    pub axis: Option<usize>,
    /// By how much it fails (units of the inequality; see [`Inequality`]).
    pub excess: f64,
}

impl std::fmt::Display for TubeFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} fails at t = {:.3} s by {:.4e}",
            self.inequality.describe(),
            self.t,
            self.excess
        )?;
        if let Some(a) = self.axis {
            write!(f, " (axis {})", ["x", "y"][a.min(1)])?;
        }
        Ok(())
    }
}

/// The verdict of [`certify_tube`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[non_exhaustive]
pub enum TubeVerdict {
    /// Every admissible trajectory keeps |e_i(t_k)| ≤ rho[k][i] on the grid.
    Certified {
        /// Smallest relative slack min_k (T_{k+1} − F(T_k)) / T_{k+1} over all components.
        margin: f64,
        /// ρ per grid time t_k = k·h, per axis [x, y] (m).
        rho: Vec<[f64; 2]>,
        /// max of ρ over t_k ≥ [`TubeSettings::ultimate_from`], per axis (m).
        rho_ultimate: [f64; 2],
    },
    /// The argument fails: which inequality, where, by how much.
    Inconclusive {
        /// The failure.
        failure: TubeFailure,
    },
}

/// The outcome of [`certify_tube`]: the verdict and the witnesses.
#[derive(Clone, Debug, PartialEq)]
pub struct TubeOutcome {
    /// The uncertainty scale S.
    pub scale: Rational,
    /// The verdict.
    pub verdict: TubeVerdict,
    /// The candidate tube T_0, T_1, … (as far as the argument went).
    pub tube: Vec<TubeState>,
    /// Largest contribution to the Δ bound of each source over the run (m/s²).
    pub delta_max: DeltaParts,
    /// Per period k (from t_k to t_{k+1}, as far as the argument went): the Δ bound's parts
    /// and the command bound.
    pub periods: Vec<PeriodReport>,
    /// Settings used.
    pub settings: TubeSettings,
}

impl TubeOutcome {
    /// Certified?
    pub fn certified(&self) -> bool {
        matches!(self.verdict, TubeVerdict::Certified { .. })
    }
}

/// Errors: the scenario is outside what the argument covers.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TubeError {
    /// A configuration the argument does not cover.
    #[error("tube: unsupported configuration: {0}")]
    Unsupported(String),
    /// The scaled bounds are invalid.
    #[error("tube: bounds: {0}")]
    Bounds(String),
}

/// Where the robot starts, for the tube.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Start {
    /// The scenario's own start: its x0 and σ(0) box as given, not scaled by S (for
    /// `--sim 1|2`, section VII's).
    #[default]
    Paper,
    /// On the reference: x0 is the reference's nominal state at t = 0 and the σ(0) box is
    /// σ_d(0) ± S × the half-widths of the paper's box (S scales the initial box too).
    OnReference,
}

impl Start {
    /// The name on the command line: `paper`, `on-reference`.
    pub fn label(self) -> &'static str {
        match self {
            Start::Paper => "paper",
            Start::OnReference => "on-reference",
        }
    }

    /// Parses `paper` (alias `scenario`: the scenario's own start) or `on-reference`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "paper" | "scenario" => Some(Start::Paper),
            "on-reference" => Some(Start::OnReference),
            _ => None,
        }
    }
}

/// The scenario a tube of `file` is about, before [`tube_scenario`]: the file's certified
/// configuration (its default observer gains, [`ScenarioFile::scenario`]). The command line
/// and the checker of TUBE.json both build the loop this way, from the file's text (the
/// certificate pins it). `heading_estimate_width` (the certificate's W) must be the file's own
/// `controller.heading_switch`, bit for bit: the loop the text describes (`gtrack simulate
/// --scenario`) runs that switch, so a tube of another W would be about another loop
/// (`proofs/tube.md` §7, third review); such a W is refused.
pub fn tube_base(file: &ScenarioFile, heading_estimate_width: f64) -> Result<Scenario, TubeError> {
    if !(heading_estimate_width.is_finite() && heading_estimate_width >= 0.0) {
        return Err(TubeError::Bounds(format!(
            "heading switch {heading_estimate_width}: expected a finite width ≥ 0"
        )));
    }
    let s = file
        .scenario(Mode::Certified, None)
        .map_err(|e| TubeError::Bounds(e.to_string()))?;
    if s.heading_estimate_width.to_bits() != heading_estimate_width.to_bits() {
        return Err(TubeError::Unsupported(format!(
            "heading switch {heading_estimate_width} rad: the scenario's \
             controller.heading_switch is {} rad, and the tube is of the loop the scenario \
             describes (set the switch in the file)",
            s.heading_estimate_width
        )));
    }
    Ok(s)
}

/// The scenario the tube is about: `s` itself for [`Start::Paper`]; for
/// [`Start::OnReference`], `s` started on the reference with its σ(0) box shrunk about σ_d(0)
/// by `scale` (the bounds are not scaled here: [`certify_tube`] scales them). Simulations of
/// this scenario with bounds scaled by `scale` are the trajectories the tube covers.
pub fn tube_scenario(
    s: &Scenario,
    reference: &Reference,
    start: Start,
    scale: &Rational,
) -> Result<Scenario, TubeError> {
    let mut out = s.clone();
    if start == Start::Paper {
        return Ok(out);
    }
    if *scale < 0 {
        return Err(TubeError::Bounds(format!("negative scale {scale}")));
    }
    let n = reference.nominal(0.0);
    out.x0 = [n.x, n.y, n.v, n.theta];
    let polys = [reference.position(), reference.velocity()];
    for axis in 0..2 {
        let b = &s.sigma0[axis];
        let (mut lower, mut upper) = (Vec::new(), Vec::new());
        for (j, (pos_x, pos_y)) in polys.iter().enumerate() {
            let centre = if axis == 0 {
                pos_x.first()
            } else {
                pos_y.first()
            };
            let half = Rational::from(&b.upper[j] - &b.lower[j]) / 2u32 * scale;
            lower.push(Rational::from(centre - &half));
            upper.push(Rational::from(centre + &half));
        }
        out.sigma0[axis] = crate::observer::RBox::new(lower, upper)
            .ok_or(TubeError::Bounds("initial box: lower above upper".into()))?;
    }
    Ok(out)
}

/// The scenario's bounds times `scale`.
fn scaled_bounds(s: &Scenario, scale: &Rational) -> Result<UncertaintyBounds, TubeError> {
    s.bounds
        .scaled(scale)
        .map_err(|e| TubeError::Bounds(e.to_string()))
}

/// Certifies the tracking-error tube of `s` with its uncertainty bounds multiplied by `scale`
/// against `reference` (the one the loop tracks). See the module docs and `proofs/tube.md`.
pub fn certify_tube(
    s: &Scenario,
    reference: &Reference,
    scale: &Rational,
    settings: &TubeSettings,
) -> Result<TubeOutcome, TubeError> {
    settings
        .check_sound(s.horizon)
        .map_err(TubeError::Unsupported)?;
    let bounds = scaled_bounds(s, scale)?;
    let model = bound::Model::new(s, &bounds, reference, settings)?;
    let mut out = TubeOutcome {
        scale: scale.clone(),
        verdict: TubeVerdict::Inconclusive {
            failure: TubeFailure {
                inequality: Inequality::NonFinite,
                t: 0.0,
                axis: None,
                excess: 0.0,
            },
        },
        tube: Vec::with_capacity(model.samples()),
        delta_max: DeltaParts::default(),
        periods: Vec::with_capacity(model.samples()),
        settings: settings.clone(),
    };
    let mut state = match model.initial(s, &bounds) {
        Ok(st) => st,
        Err(failure) => {
            out.verdict = TubeVerdict::Inconclusive { failure };
            return Ok(out);
        }
    };
    out.tube.push(state);
    let mut rho = vec![model.rho(&state)];
    let mut forced = model.forced()?;
    let mut margin = f64::INFINITY;
    for k in 0..model.samples() - 1 {
        match model.step(k, &state, &mut forced) {
            Ok(pb) => {
                let (d, p) = (&mut out.delta_max, &pb.report.delta);
                d.rotation = d.rotation.max(p.rotation);
                d.slip = d.slip.max(p.slip);
                d.disturbance = d.disturbance.max(p.disturbance);
                out.periods.push(pb.report);
                state = inflate(&pb.next, settings.inflation);
                margin = margin.min(slack(&pb.next, &state).map_err(|excess| {
                    TubeError::Unsupported(format!("inflation did not contain F (by {excess})"))
                })?);
                out.tube.push(state);
                rho.push(model.rho(&state));
            }
            Err(failure) => {
                out.verdict = TubeVerdict::Inconclusive { failure };
                return Ok(out);
            }
        }
    }
    let rho_ultimate = ultimate(&rho, s.h.to_f64(), settings.ultimate_from);
    out.verdict = TubeVerdict::Certified {
        margin,
        rho,
        rho_ultimate,
    };
    Ok(out)
}

/// ρ∞: per axis, the largest ρ over grid times k·h ≥ `from` (h the loop's binary64 period).
pub fn ultimate(rho: &[[f64; 2]], h: f64, from: f64) -> [f64; 2] {
    std::array::from_fn(|i| {
        rho.iter()
            .enumerate()
            .filter(|(k, _)| *k as f64 * h >= from - 1e-12)
            .map(|(_, r)| r[i])
            .fold(0.0, f64::max)
    })
}

/// Each upper bound raised by the relative `inflation` (and the speed's lower end lowered):
/// the candidate T_{k+1} from F(T_k).
fn inflate(s: &TubeState, inflation: f64) -> TubeState {
    let up = |x: f64| x * (1.0 + inflation) + f64::MIN_POSITIVE;
    TubeState {
        e: s.e.map(|r| r.map(up)),
        eps: s.eps.map(|r| r.map(up)),
        kq: s.kq.map(up),
        psi: up(s.psi),
        v: [s.v[0] * (1.0 - inflation), up(s.v[1])],
        v_width: up(s.v_width),
        theta_hat: up(s.theta_hat),
        theta_width: up(s.theta_width),
    }
}

/// The invariance check of a candidate tube: F(T_k) ⊆ T_{k+1} for every k; returns the
/// smallest relative slack, or the first failure.
fn invariance_margin(model: &bound::Model, tube: &[TubeState]) -> Result<f64, TubeFailure> {
    let mut margin = f64::INFINITY;
    let mut forced = model.forced().map_err(|_| TubeFailure {
        inequality: Inequality::NonFinite,
        t: 0.0,
        axis: None,
        excess: f64::INFINITY,
    })?;
    for k in 0..tube.len().saturating_sub(1) {
        let f = model.step(k, &tube[k], &mut forced)?.next;
        margin = margin.min(slack(&f, &tube[k + 1]).map_err(|excess| TubeFailure {
            inequality: Inequality::Invariance,
            t: k as f64 * model.h_f(),
            axis: None,
            excess,
        })?);
    }
    Ok(margin)
}

/// min over the components of (T − F)/T (upper bounds; the speed's lower end reversed), or
/// `Err(largest F − T)` when some component of F exceeds T.
fn slack(f: &TubeState, t: &TubeState) -> Result<f64, f64> {
    let mut pairs: Vec<(f64, f64)> = Vec::with_capacity(15);
    for i in 0..2 {
        for j in 0..2 {
            pairs.push((f.e[i][j], t.e[i][j]));
            pairs.push((f.eps[i][j], t.eps[i][j]));
        }
        pairs.push((f.kq[i], t.kq[i]));
    }
    pairs.push((f.psi, t.psi));
    pairs.push((f.v[1], t.v[1]));
    pairs.push((-f.v[0], -t.v[0]));
    pairs.push((f.v_width, t.v_width));
    pairs.push((f.theta_hat, t.theta_hat));
    pairs.push((f.theta_width, t.theta_width));
    let mut worst = f64::INFINITY;
    let mut excess = f64::NEG_INFINITY;
    for (fv, tv) in pairs {
        let inside = fv <= tv;
        if !inside {
            // A NaN on either side is outside by an unbounded amount (`max` would drop it).
            let by = fv - tv;
            excess = if by.is_nan() {
                f64::INFINITY
            } else {
                excess.max(by)
            };
        } else {
            let rel = if tv.abs() > 0.0 {
                (tv - fv) / tv.abs()
            } else {
                f64::INFINITY
            };
            worst = worst.min(rel);
        }
    }
    if excess > f64::NEG_INFINITY {
        Err(excess)
    } else {
        Ok(worst)
    }
}

/// Re-checks a candidate tube: T_0 contains the initial bounds and F(T_k) ⊆ T_{k+1} for every
/// k; returns the margin (the certificate checker's entry point). The candidate must cover the
/// whole horizon.
pub fn check_tube(
    s: &Scenario,
    reference: &Reference,
    scale: &Rational,
    settings: &TubeSettings,
    tube: &[TubeState],
) -> Result<Result<f64, TubeFailure>, TubeError> {
    let bounds = scaled_bounds(s, scale)?;
    let model = bound::Model::new(s, &bounds, reference, settings)?;
    if tube.len() != model.samples() {
        return Err(TubeError::Unsupported(format!(
            "the candidate has {} grid times, the horizon {}",
            tube.len(),
            model.samples()
        )));
    }
    let init = match model.initial(s, &bounds) {
        Ok(i) => i,
        Err(f) => return Ok(Err(f)),
    };
    if let Err(excess) = slack(&init, &tube[0]) {
        return Ok(Err(TubeFailure {
            inequality: Inequality::Invariance,
            t: 0.0,
            axis: None,
            excess,
        }));
    }
    Ok(invariance_margin(&model, tube))
}

/// Re-derives an inconclusive verdict from its witnesses (the checker's entry point for a
/// not-certified TUBE.json): T_0 … T_m pass the check (T_0 ⊇ the initial bounds,
/// F(T_0 … T_k) ⊆ T_{k+1} for k < m, every hypothesis holding) and the step from T_m fails;
/// returns that failure. With no witnesses, the initial bounds must fail (§5). `Ok(Err(why))`
/// when the witnesses do not end in a failure of the argument.
pub fn check_failure(
    s: &Scenario,
    reference: &Reference,
    scale: &Rational,
    settings: &TubeSettings,
    tube: &[TubeState],
) -> Result<Result<TubeFailure, String>, TubeError> {
    let bounds = scaled_bounds(s, scale)?;
    let model = bound::Model::new(s, &bounds, reference, settings)?;
    let init = match (model.initial(s, &bounds), tube.is_empty()) {
        (Err(f), true) => return Ok(Ok(f)),
        (Err(f), false) => return Ok(Err(format!("the initial bounds fail ({f}) before T_0"))),
        (Ok(_), true) => return Ok(Err("no witnesses, and the initial bounds hold".into())),
        (Ok(init), false) => init,
    };
    let last = tube.len() - 1;
    if last + 1 >= model.samples() {
        return Ok(Err(format!(
            "{} witnesses cover the horizon: no step is left to fail",
            tube.len()
        )));
    }
    if let Err(excess) = slack(&init, &tube[0]) {
        return Ok(Err(format!("T_0 misses the initial bounds by {excess:e}")));
    }
    let mut forced = model.forced()?;
    for k in 0..last {
        let next = match model.step(k, &tube[k], &mut forced) {
            Ok(pb) => pb.next,
            Err(f) => return Ok(Err(format!("the argument fails earlier: {f}"))),
        };
        if let Err(excess) = slack(&next, &tube[k + 1]) {
            return Ok(Err(format!("F(T_{k}) ⊄ T_{} by {excess:e}", k + 1)));
        }
    }
    Ok(match model.step(last, &tube[last], &mut forced) {
        Ok(_) => Err(format!("the step from T_{last} does not fail")),
        Err(f) => Ok(f),
    })
}

/// A_0 (`proofs/tube.md` §5): the upper bound of the width of the heading enclosure Θ_0 that
/// every certified-mode run of `s` with its bounds multiplied by `scale` starts from (the
/// loop's own start, computed from the scenario alone; `s` as given to [`certify_tube`]).
pub fn initial_heading_width(s: &Scenario, scale: &Rational) -> Result<f64, TubeError> {
    bound::start_heading_width(s, &scaled_bounds(s, scale)?)
}

/// ρ of a candidate tube per grid time (what it bounds |e_i(t_k)| by).
pub fn tube_rho(
    s: &Scenario,
    reference: &Reference,
    scale: &Rational,
    settings: &TubeSettings,
    tube: &[TubeState],
) -> Result<Vec<[f64; 2]>, TubeError> {
    let bounds = scaled_bounds(s, scale)?;
    let model = bound::Model::new(s, &bounds, reference, settings)?;
    Ok(tube.iter().map(|st| model.rho(st)).collect())
}

/// [`certify_tube`] of [`tube_scenario`]`(s, reference, start, scale)`.
pub fn certify_start(
    s: &Scenario,
    reference: &Reference,
    start: Start,
    scale: &Rational,
    settings: &TubeSettings,
) -> Result<TubeOutcome, TubeError> {
    certify_tube(
        &tube_scenario(s, reference, start, scale)?,
        reference,
        scale,
        settings,
    )
}

/// The result of [`max_scale`].
#[derive(Clone, Debug, PartialEq)]
pub struct MaxScale {
    /// The largest certified scale found (`None`: not even the smallest tried).
    pub certified_scale: Option<Rational>,
    /// The outcome at `certified_scale` (certified), or at the smallest scale tried.
    pub outcome: TubeOutcome,
    /// The outcome at the smallest uncertified scale of the bisection (what failed there).
    pub first_failure: Option<TubeFailure>,
    /// Scales tried, in order, with whether each certified.
    pub tried: Vec<(Rational, bool)>,
}

/// What `--max-scale` claims beside the tube at S*: the largest certified scale found, and the
/// smallest scale tried that the argument did not certify, with its failure (the bisection's
/// upper end, so S* is the largest certified scale at the bisection's resolution).
#[derive(Clone, Debug, PartialEq)]
pub struct ScaleSearch {
    /// S* (`None`: not even S = 0 certified).
    pub certified_scale: Option<Rational>,
    /// The smallest uncertified scale tried and why it failed (`None` when the bracket's upper
    /// end itself certified).
    pub refused: Option<(Rational, TubeFailure)>,
}

impl MaxScale {
    /// The claim of the search ([`ScaleSearch`]).
    pub fn search(&self) -> ScaleSearch {
        let refused = self
            .tried
            .iter()
            .filter(|(_, ok)| !ok)
            .map(|(q, _)| q)
            .min()
            .cloned();
        ScaleSearch {
            certified_scale: self.certified_scale.clone(),
            refused: refused.zip(self.first_failure),
        }
    }
}

/// Bisection on S ∈ [0, `upper`] (`steps` halvings; each step a full [`certify_tube`]): the
/// largest certified S found. Tries `upper` first, then 0, then bisects. S* is a certified
/// scale; certification is not claimed monotone in S, so S* is the largest certified scale
/// *found*, not the supremum.
pub fn max_scale(
    s: &Scenario,
    reference: &Reference,
    start: Start,
    upper: &Rational,
    steps: u32,
    settings: &TubeSettings,
) -> Result<MaxScale, TubeError> {
    let certify = |q: &Rational| certify_start(s, reference, start, q, settings);
    let mut tried = Vec::new();
    let top = certify(upper)?;
    tried.push((upper.clone(), top.certified()));
    if top.certified() {
        return Ok(MaxScale {
            certified_scale: Some(upper.clone()),
            outcome: top,
            first_failure: None,
            tried,
        });
    }
    let mut fail = failure_of(&top);
    let zero = Rational::new();
    let bottom = certify(&zero)?;
    tried.push((zero.clone(), bottom.certified()));
    if !bottom.certified() {
        return Ok(MaxScale {
            certified_scale: None,
            first_failure: failure_of(&bottom),
            outcome: bottom,
            tried,
        });
    }
    let (mut lo, mut hi, mut best) = (zero, upper.clone(), bottom);
    for _ in 0..steps {
        let mid = Rational::from(&lo + &hi) / 2u32;
        let o = certify(&mid)?;
        tried.push((mid.clone(), o.certified()));
        if o.certified() {
            lo = mid;
            best = o;
        } else {
            fail = failure_of(&o);
            hi = mid;
        }
    }
    Ok(MaxScale {
        certified_scale: Some(lo),
        outcome: best,
        first_failure: fail,
        tried,
    })
}

fn failure_of(o: &TubeOutcome) -> Option<TubeFailure> {
    match &o.verdict {
        TubeVerdict::Inconclusive { failure } => Some(*failure),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(x: f64) -> TubeState {
        TubeState {
            e: [[x; 2]; 2],
            eps: [[x; 2]; 2],
            kq: [x; 2],
            psi: x,
            v: [-x, x],
            v_width: x,
            theta_hat: x,
            theta_width: x,
        }
    }

    /// F inside T gives the relative slack; F above T, or a NaN on either side, is refused
    /// (a NaN must never pass as inside).
    #[test]
    fn slack_refuses_excess_and_nan() {
        assert_eq!(slack(&state(1.0), &state(2.0)), Ok(0.5));
        assert_eq!(slack(&state(3.0), &state(2.0)), Err(1.0));
        let mut f = state(1.0);
        f.theta_width = f64::NAN;
        assert_eq!(slack(&f, &state(2.0)), Err(f64::INFINITY));
        let mut t = state(2.0);
        t.psi = f64::NAN;
        assert_eq!(slack(&state(1.0), &t), Err(f64::INFINITY));
    }

    /// The search's claim names the *smallest* uncertified scale tried with the failure
    /// stored for it (the bisection stores the failure of its last, smallest, refused scale),
    /// none when every scale tried certified, and 0 when even S = 0 did not.
    #[test]
    fn the_search_refuses_the_smallest_uncertified_scale_tried() {
        let q = |n: u32, d: u32| Rational::from((n, d));
        let failure = TubeFailure {
            inequality: Inequality::SpeedSaturation,
            t: 4.961,
            axis: None,
            excess: 0.013,
        };
        let outcome = TubeOutcome {
            scale: q(1, 2),
            verdict: TubeVerdict::Inconclusive { failure },
            tube: Vec::new(),
            delta_max: DeltaParts::default(),
            periods: Vec::new(),
            settings: TubeSettings::default(),
        };
        let m = |tried: Vec<(Rational, bool)>, certified: Option<Rational>| MaxScale {
            certified_scale: certified,
            outcome: outcome.clone(),
            first_failure: tried.iter().any(|(_, ok)| !ok).then_some(failure),
            tried,
        };
        let bisected = m(
            vec![
                (q(1, 1), false),
                (q(0, 1), true),
                (q(1, 2), false),
                (q(1, 4), true),
                (q(3, 8), false),
                (q(5, 16), true),
            ],
            Some(q(5, 16)),
        );
        let search = bisected.search();
        assert_eq!(search.certified_scale, Some(q(5, 16)));
        assert_eq!(search.refused, Some((q(3, 8), failure)));
        let all = m(vec![(q(1, 1), true)], Some(q(1, 1))).search();
        assert_eq!(all.refused, None);
        let none = m(vec![(q(1, 1), false), (q(0, 1), false)], None).search();
        assert_eq!(none.certified_scale, None);
        assert_eq!(none.refused, Some((q(0, 1), failure)));
    }
}

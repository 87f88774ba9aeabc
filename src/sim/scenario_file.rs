//! Robot scenario files (TOML): the robot, its bounds, initial boxes, controller and observer
//! gains, timing and reference constraints of one closed-loop simulation, validated once, at
//! the door (docs/scenario-format.md). Past [`ScenarioFile::from_toml`] every value is known
//! to be valid; each rejection names the file, the key, the value as written and why
//! ([`SpecError`], exit 2 on the command line, as for observer specs).
//!
//! The paper's two simulations ship as `examples/scenarios/sim1.toml` and `sim2.toml`;
//! [`ScenarioFile::simulation`] is those files (embedded), so `--sim k` means exactly them.
//!
//! Every number is exact, as in spec files: strings are exact decimals or fractions and bare
//! TOML numbers are taken as written. The quantities the float loop consumes (true initial
//! state, horizon, controller and estimator gains) are the nearest binary64 values of the
//! exact ones; the bounds, boxes, observer gains and the sample period stay exact.

use super::closed_loop::{Mode, ObserverGains, Scenario, HEADING_ESTIMATE_WIDTH};
use crate::control::{AxisGains, TrackingGains};
use crate::exact::{RMat, Rational};
use crate::observer::spec::{Cx, Num, RawBox, Row};
use crate::observer::{RBox, SpecError};
use crate::reference::{Constraints, EndCondition, ReferenceSpec};
use crate::robot::{UncertaintyBounds, WheelGeometry};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: String,
    robot: RawRobot,
    bounds: RawBounds,
    initial: RawInitial,
    controller: RawController,
    observer: RawObserver,
    timing: RawTiming,
    reference: RawReference,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    wheel_radius: Num,
    half_axle: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBounds {
    gamma: Row,
    disturbance: RawBox,
    noise: RawBox,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInitial {
    x: RawBox,
    y: RawBox,
    true_state: Row,
    speed_known: bool,
    speed_range: Row,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxisGains {
    k1: Num,
    k2: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawController {
    x: RawAxisGains,
    y: RawAxisGains,
    estimator_l: Row,
    heading_gain: Num,
    /// Optional; default [`HEADING_ESTIMATE_WIDTH`].
    heading_switch: Option<Num>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct RawGainSet {
    Lx: Vec<Row>,
    Ly: Vec<Row>,
    G: Option<Vec<Row>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObserver {
    default: Spanned<String>,
    optimized: Option<RawGainSet>,
    paper: Option<RawGainSet>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTiming {
    sample_period: Num,
    substeps: Spanned<i64>,
    horizon: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEnd {
    position: Row,
    velocity: Row,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConstraints {
    x: Row,
    y: Row,
    speed: Row,
    heading_half_plane: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawReference {
    degree: Spanned<i64>,
    t0: Num,
    tf: Num,
    start: RawEnd,
    end: RawEnd,
    constraints: RawConstraints,
}

/// One observer gain set of a scenario: L per axis (x, y) and, when the set has one, the
/// cooperative transform G shared by both axes (the Metzler envelope and the paper's modes
/// need it; the error hull does not). Certified when a run builds its observers.
#[derive(Clone, Debug, PartialEq)]
pub struct GainSet {
    /// L_x, L_y (2×1 each).
    pub l: [RMat; 2],
    /// G (2×2), if the set has one.
    pub g: Option<RMat>,
}

/// A validated scenario file: the closed-loop [`Scenario`] for each mode and gain set, and the
/// reference design problem (62) with its end conditions.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioFile {
    /// The scenario with the default gain set.
    base: Scenario,
    /// `[observer.optimized]`, if present.
    optimized: Option<GainSet>,
    /// `[observer.paper]`, if present.
    paper: Option<GainSet>,
    /// `observer.default`.
    default_gains: ObserverGains,
    /// `[reference]`.
    reference: ReferenceSpec,
    /// The file's text (what a falsifier witness records to replay the run).
    text: String,
    /// The file's name, for messages.
    file: PathBuf,
}

/// The shipped scenario files of the paper's simulations 1 and 2.
const SIMULATIONS: [(&str, &str); 2] = [
    (
        "examples/scenarios/sim1.toml",
        include_str!("../../examples/scenarios/sim1.toml"),
    ),
    (
        "examples/scenarios/sim2.toml",
        include_str!("../../examples/scenarios/sim2.toml"),
    ),
];

impl ScenarioFile {
    /// Reads and validates a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, SpecError> {
        let text = std::fs::read_to_string(path).map_err(|e| SpecError::Io {
            file: path.to_owned(),
            why: e.to_string(),
        })?;
        Self::from_toml(&text, path)
    }

    /// The paper's simulation `k` (1 or 2): `examples/scenarios/sim{k}.toml`, embedded in the
    /// library; `None` for any other `k`.
    pub fn simulation(k: u32) -> Option<Self> {
        let (name, text) = SIMULATIONS.get(usize::try_from(k).ok()?.checked_sub(1)?)?;
        Some(
            Self::from_toml(text, Path::new(name))
                .unwrap_or_else(|e| unreachable!("the shipped scenario files are valid: {e}")),
        )
    }

    /// Parses and validates scenario text; `file` is used in error messages only.
    pub fn from_toml(text: &str, file: &Path) -> Result<Self, SpecError> {
        let raw: RawScenario = toml::from_str(text).map_err(|e| SpecError::Syntax {
            file: file.to_owned(),
            why: e.to_string().trim_end().replace('\n', "\n    "),
        })?;
        let cx = Cx { text, file };
        let optimized = raw
            .observer
            .optimized
            .as_ref()
            .map(|s| gain_set(&cx, "observer.optimized", s))
            .transpose()?;
        let paper = raw
            .observer
            .paper
            .as_ref()
            .map(|s| gain_set(&cx, "observer.paper", s))
            .transpose()?;
        let default_gains = default_gains(&cx, &raw.observer, &optimized, &paper)?;
        let base = base_scenario(&cx, &raw)?;
        let reference = reference(&cx, &raw.reference, &base)?;
        let mut out = ScenarioFile {
            base,
            optimized,
            paper,
            default_gains,
            reference,
            text: text.to_owned(),
            file: file.to_owned(),
        };
        out.base = out.with_gains(default_gains)?;
        Ok(out)
    }

    /// The gain set `observer.default` names.
    pub fn default_gains(&self) -> ObserverGains {
        self.default_gains
    }

    /// The gain set `gains`, if the file has it.
    pub fn gain_set(&self, gains: ObserverGains) -> Option<&GainSet> {
        match gains {
            ObserverGains::Paper => self.paper.as_ref(),
            ObserverGains::Optimized => self.optimized.as_ref(),
        }
    }

    /// The scenario a run in `mode` uses, as [`Scenario::for_mode`] chooses for the built-in
    /// simulations: certified mode runs `gains` (the file's default when `None`); the paper's
    /// modes run the `[observer.paper]` set, which must have its G (their formulas need the
    /// cooperative transform). A missing set is an error naming the key.
    pub fn scenario(
        &self,
        mode: Mode,
        gains: Option<ObserverGains>,
    ) -> Result<Scenario, SpecError> {
        let gains = match mode {
            Mode::Certified => gains.unwrap_or(self.default_gains),
            Mode::Paper | Mode::PaperNoise => {
                let cx = Cx {
                    text: &self.text,
                    file: &self.file,
                };
                match &self.paper {
                    Some(set) if set.g.is_some() => {}
                    Some(_) => {
                        return Err(cx.invalid(
                            "observer.paper.G",
                            "absent".into(),
                            &format!("mode {} needs the paper gain set's G", mode.label()),
                        ))
                    }
                    None => {
                        return Err(cx.invalid(
                            "observer.paper",
                            "absent".into(),
                            &format!("mode {} runs the paper gain set", mode.label()),
                        ))
                    }
                }
                ObserverGains::Paper
            }
        };
        self.with_gains(gains)
    }

    /// The base scenario with the gain set `gains` (an error naming the key when absent).
    fn with_gains(&self, gains: ObserverGains) -> Result<Scenario, SpecError> {
        let key = format!("observer.{}", gains.label());
        let set = self.gain_set(gains).ok_or_else(|| SpecError::Invalid {
            file: self.file.clone(),
            key,
            value: "absent".into(),
            why: "the scenario has no such gain set".into(),
        })?;
        Ok(Scenario {
            l: set.l.clone(),
            g: set.g.clone(),
            observer_gains: gains,
            ..self.base.clone()
        })
    }

    /// The reference design problem: degree, [t₀, t_f], end conditions and (62).
    pub fn reference_spec(&self) -> &ReferenceSpec {
        &self.reference
    }

    /// The scenario's name (`name`).
    pub fn name(&self) -> &str {
        &self.base.name
    }

    /// The file's text as read.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The file's name as given (for `--sim k`, `examples/scenarios/sim{k}.toml`).
    pub fn file(&self) -> &Path {
        &self.file
    }
}

/// `observer.default`: `optimized` or `paper`, naming a set the file has.
fn default_gains(
    cx: &Cx<'_>,
    raw: &RawObserver,
    optimized: &Option<GainSet>,
    paper: &Option<GainSet>,
) -> Result<ObserverGains, SpecError> {
    let written = format!("\"{}\"", raw.default.get_ref());
    let gains = match raw.default.get_ref().as_str() {
        "optimized" => ObserverGains::Optimized,
        "paper" => ObserverGains::Paper,
        _ => {
            return Err(cx.invalid(
                "observer.default",
                written,
                "must be \"optimized\" or \"paper\"",
            ))
        }
    };
    let present = match gains {
        ObserverGains::Paper => paper.is_some(),
        ObserverGains::Optimized => optimized.is_some(),
    };
    if !present {
        return Err(cx.invalid(
            "observer.default",
            written,
            &format!(
                "names a gain set the file lacks ([observer.{}])",
                gains.label()
            ),
        ));
    }
    Ok(gains)
}

/// One `[observer.*]` gain set: L_x, L_y 2×1 and an optional 2×2 G.
fn gain_set(cx: &Cx<'_>, key: &str, raw: &RawGainSet) -> Result<GainSet, SpecError> {
    let lx = cx.sized(&format!("{key}.Lx"), &raw.Lx, 2, 1)?;
    let ly = cx.sized(&format!("{key}.Ly"), &raw.Ly, 2, 1)?;
    let g = match &raw.G {
        Some(rows) => Some(cx.sized(&format!("{key}.G"), rows, 2, 2)?),
        None => None,
    };
    Ok(GainSet { l: [lx, ly], g })
}

/// A vector of exactly `len` numbers.
fn exact_vector(cx: &Cx<'_>, key: &str, row: &Row, len: usize) -> Result<Vec<Rational>, SpecError> {
    if row.len() != len {
        return Err(cx.invalid(
            key,
            format!("{} values", row.len()),
            &format!("needs {len} values"),
        ));
    }
    cx.vector(key, row)
}

/// A number that must be > 0 (`strict`) or ≥ 0.
fn nonnegative(cx: &Cx<'_>, key: &str, n: &Num, strict: bool) -> Result<Rational, SpecError> {
    let v = cx.number(key, n)?;
    if strict && v <= 0 {
        return Err(cx.invalid(key, cx.lit(n), "must be > 0"));
    }
    if v < 0 {
        return Err(cx.invalid(key, cx.lit(n), "must be ≥ 0"));
    }
    Ok(v)
}

/// A `[lower, upper]` pair with lower ≤ upper.
fn pair(cx: &Cx<'_>, key: &str, row: &Row) -> Result<[Rational; 2], SpecError> {
    let v = exact_vector(cx, key, row, 2)?;
    if v[0] > v[1] {
        return Err(cx.invalid(
            &format!("{key}[0]"),
            cx.lit(&row[0]),
            &format!("lower bound exceeds upper bound {}", cx.lit(&row[1])),
        ));
    }
    let [lo, hi]: [Rational; 2] = v.try_into().unwrap_or_else(|_| unreachable!("two values"));
    Ok([lo, hi])
}

/// The nearest binary64 value of an exact number (for the float loop); an error when it
/// overflows.
fn float(cx: &Cx<'_>, key: &str, n: &Num, v: &Rational) -> Result<f64, SpecError> {
    let x = rug::Float::with_val_round(53, v, rug::float::Round::Nearest)
        .0
        .to_f64();
    if !x.is_finite() {
        return Err(cx.invalid(key, cx.lit(n), "too large for binary64"));
    }
    Ok(x)
}

/// `[robot]`: r > 0, b > 0.
fn geometry(cx: &Cx<'_>, raw: &RawRobot) -> Result<WheelGeometry, SpecError> {
    let r = nonnegative(cx, "robot.wheel_radius", &raw.wheel_radius, true)?;
    let b = nonnegative(cx, "robot.half_axle", &raw.half_axle, true)?;
    Ok(WheelGeometry {
        r: float(cx, "robot.wheel_radius", &raw.wheel_radius, &r)?,
        b: float(cx, "robot.half_axle", &raw.half_axle, &b)?,
    })
}

/// `[bounds]`: γ₁ … γ₆ ≥ 0 with γ₁ < 1, the six disturbance bounds d₁ … d₆ and the x, y noise
/// box, each lower ≤ upper.
fn bounds(cx: &Cx<'_>, raw: &RawBounds) -> Result<UncertaintyBounds, SpecError> {
    let gamma = exact_vector(cx, "bounds.gamma", &raw.gamma, 6)?;
    for (i, g) in gamma.iter().enumerate() {
        if *g < 0 {
            return Err(cx.invalid(
                &format!("bounds.gamma[{i}]"),
                cx.lit(&raw.gamma[i]),
                "must be ≥ 0 (a bound on a magnitude, (22)–(23))",
            ));
        }
    }
    if gamma[0] >= 1 {
        return Err(cx.invalid(
            "bounds.gamma[0]",
            cx.lit(&raw.gamma[0]),
            "γ₁ must be < 1 (the forward slip may not cancel the speed)",
        ));
    }
    let d = cx.rbox("bounds.disturbance", &raw.disturbance, 6)?;
    let eta = cx.rbox("bounds.noise", &raw.noise, 2)?;
    let arr = |v: Vec<Rational>| -> [Rational; 6] {
        v.try_into().unwrap_or_else(|_| unreachable!("six values"))
    };
    let two = |v: Vec<Rational>| -> [Rational; 2] {
        v.try_into().unwrap_or_else(|_| unreachable!("two values"))
    };
    UncertaintyBounds::new(
        arr(gamma),
        arr(d.lower),
        arr(d.upper),
        two(eta.lower),
        two(eta.upper),
    )
    .map_err(|e| cx.invalid("bounds", "…".into(), &e.to_string()))
}

/// `[initial]`, validated.
struct Initial {
    /// σ(0) boxes per axis.
    sigma0: [RBox; 2],
    /// X(0) = [x, y, v, θ] (θ in radians).
    x0: [f64; 4],
    /// The assumed v(0) range.
    v0: (f64, f64),
}

/// `[initial]`: the σ(0) boxes, the true state [x, y, v, θ in degrees] and the speed range.
fn initial(cx: &Cx<'_>, raw: &RawInitial) -> Result<Initial, SpecError> {
    let sigma0 = [
        cx.rbox("initial.x", &raw.x, 2)?,
        cx.rbox("initial.y", &raw.y, 2)?,
    ];
    let state = exact_vector(cx, "initial.true_state", &raw.true_state, 4)?;
    let mut x0 = [0.0; 4];
    for (i, v) in state.iter().enumerate() {
        x0[i] = float(
            cx,
            &format!("initial.true_state[{i}]"),
            &raw.true_state[i],
            v,
        )?;
    }
    x0[3] = x0[3].to_radians();
    let [lo, hi] = pair(cx, "initial.speed_range", &raw.speed_range)?;
    if lo < 0 {
        return Err(cx.invalid(
            "initial.speed_range[0]",
            cx.lit(&raw.speed_range[0]),
            "must be ≥ 0 (v is the forward wheel speed)",
        ));
    }
    let v0 = (
        float(cx, "initial.speed_range[0]", &raw.speed_range[0], &lo)?,
        float(cx, "initial.speed_range[1]", &raw.speed_range[1], &hi)?,
    );
    Ok(Initial { sigma0, x0, v0 })
}

/// `[controller]`: K₁, K₂ > 0 per axis (s² + K₂s + K₁ Hurwitz), the estimator's l₁, l₂ > 0
/// and the heading filter's gain ≥ 0.
fn controller(
    cx: &Cx<'_>,
    raw: &RawController,
) -> Result<(TrackingGains, [f64; 2], [f64; 2]), SpecError> {
    let axis = |name: &str, g: &RawAxisGains| -> Result<AxisGains, SpecError> {
        let k1 = format!("controller.{name}.k1");
        let k2 = format!("controller.{name}.k2");
        Ok(AxisGains {
            k1: float(cx, &k1, &g.k1, &nonnegative(cx, &k1, &g.k1, true)?)?,
            k2: float(cx, &k2, &g.k2, &nonnegative(cx, &k2, &g.k2, true)?)?,
        })
    };
    let gains = TrackingGains {
        x: axis("x", &raw.x)?,
        y: axis("y", &raw.y)?,
    };
    let l = exact_vector(cx, "controller.estimator_l", &raw.estimator_l, 2)?;
    let mut estimator_l = [0.0; 2];
    for (i, v) in l.iter().enumerate() {
        let key = format!("controller.estimator_l[{i}]");
        if *v <= 0 {
            return Err(cx.invalid(&key, cx.lit(&raw.estimator_l[i]), "must be > 0"));
        }
        estimator_l[i] = float(cx, &key, &raw.estimator_l[i], v)?;
    }
    let hg = nonnegative(cx, "controller.heading_gain", &raw.heading_gain, false)?;
    let heading_gain = float(cx, "controller.heading_gain", &raw.heading_gain, &hg)?;
    let switch = match &raw.heading_switch {
        None => HEADING_ESTIMATE_WIDTH,
        Some(n) => {
            let key = "controller.heading_switch";
            float(cx, key, n, &nonnegative(cx, key, n, false)?)?
        }
    };
    Ok((gains, estimator_l, [heading_gain, switch]))
}

/// `[timing]`: h > 0, substeps ≥ 1, horizon ≥ h.
fn timing(cx: &Cx<'_>, raw: &RawTiming) -> Result<(Rational, usize, f64), SpecError> {
    let h = nonnegative(cx, "timing.sample_period", &raw.sample_period, true)?;
    let n = *raw.substeps.get_ref();
    let substeps = usize::try_from(n)
        .ok()
        .filter(|&n| (1..=1000).contains(&n))
        .ok_or_else(|| cx.invalid("timing.substeps", n.to_string(), "must be in 1..=1000"))?;
    let horizon = nonnegative(cx, "timing.horizon", &raw.horizon, true)?;
    if horizon < h {
        return Err(cx.invalid(
            "timing.horizon",
            cx.lit(&raw.horizon),
            "must be at least one sample period",
        ));
    }
    Ok((
        h,
        substeps,
        float(cx, "timing.horizon", &raw.horizon, &horizon)?,
    ))
}

/// The scenario of the file with a placeholder gain set (replaced by the default's).
fn base_scenario(cx: &Cx<'_>, raw: &RawScenario) -> Result<Scenario, SpecError> {
    if raw.name.trim().is_empty() {
        return Err(cx.invalid("name", format!("\"{}\"", raw.name), "must not be empty"));
    }
    let geometry = geometry(cx, &raw.robot)?;
    let bounds = bounds(cx, &raw.bounds)?;
    let Initial { sigma0, x0, v0 } = initial(cx, &raw.initial)?;
    let (gains, estimator_l, [heading_gain, heading_estimate_width]) =
        controller(cx, &raw.controller)?;
    let (h, substeps, horizon) = timing(cx, &raw.timing)?;
    let zero = || RMat::column(vec![Rational::new(), Rational::new()]);
    Ok(Scenario {
        name: raw.name.clone(),
        geometry,
        bounds,
        sigma0,
        x0,
        l: [zero(), zero()],
        g: None,
        observer_gains: ObserverGains::default(),
        h,
        substeps,
        horizon,
        gains,
        v0,
        v_known: raw.initial.speed_known,
        estimator_l,
        heading_gain,
        heading_estimate_width,
    })
}

/// `[reference]`: degree ≥ 3, t₀ = 0 (the loop starts at t = 0), t_f ≥ the horizon (the loop
/// samples the reference on [0, horizon] only), end conditions and (62), validated by
/// [`ReferenceSpec::validate`].
fn reference(cx: &Cx<'_>, raw: &RawReference, s: &Scenario) -> Result<ReferenceSpec, SpecError> {
    let degree = usize::try_from(*raw.degree.get_ref())
        .ok()
        .filter(|&d| (3..=40).contains(&d))
        .ok_or_else(|| {
            cx.invalid(
                "reference.degree",
                raw.degree.get_ref().to_string(),
                "must be in 3..=40",
            )
        })?;
    let t0 = cx.number("reference.t0", &raw.t0)?;
    if t0 != 0 {
        return Err(cx.invalid(
            "reference.t0",
            cx.lit(&raw.t0),
            "must be 0 (the loop starts at t = 0)",
        ));
    }
    let tf = cx.number("reference.tf", &raw.tf)?;
    if float(cx, "reference.tf", &raw.tf, &tf)? < s.horizon {
        return Err(cx.invalid(
            "reference.tf",
            cx.lit(&raw.tf),
            "must be ≥ timing.horizon (the reference is not defined past t_f)",
        ));
    }
    let end = |key: &str, e: &RawEnd| -> Result<EndCondition, SpecError> {
        let two = |k: &str, row: &Row| -> Result<[Rational; 2], SpecError> {
            let v = exact_vector(cx, &format!("{key}.{k}"), row, 2)?;
            Ok(v.try_into().unwrap_or_else(|_| unreachable!("two values")))
        };
        Ok(EndCondition {
            position: two("position", &e.position)?,
            velocity: two("velocity", &e.velocity)?,
        })
    };
    let c = &raw.constraints;
    let [x_min, x_max] = pair(cx, "reference.constraints.x", &c.x)?;
    let [y_min, y_max] = pair(cx, "reference.constraints.y", &c.y)?;
    let [v_min, v_max] = pair(cx, "reference.constraints.speed", &c.speed)?;
    let spec = ReferenceSpec {
        degree,
        t0,
        tf,
        start: end("reference.start", &raw.start)?,
        end: end("reference.end", &raw.end)?,
        constraints: Constraints {
            x_min,
            x_max,
            y_min,
            y_max,
            v_min,
            v_max,
            heading_half_plane: c.heading_half_plane,
        },
    };
    spec.validate()
        .map_err(|e| cx.invalid("reference", "…".into(), &e.to_string()))?;
    Ok(spec)
}

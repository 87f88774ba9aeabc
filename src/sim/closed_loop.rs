//! The closed loop of the paper's section VII: WMR (20) with slip and disturbance, integrated
//! by RK4 with sub-steps; controller (FBTC (17) or GFBTC (48)) and two per-axis interval
//! observers at the sample period h; heading/speed enclosures and lumped-uncertainty bounds at
//! every step (docs/design.md §4, §5, §7).
//!
//! Two modes share everything except the three places docs/design.md §4 names: `certified` uses the
//! sampled-data observer and the slip-aware heading/speed enclosures; `paper` uses (32)–(33)
//! as printed (E2, E12) and the corner formulas (44)–(45) (E3), also where they feed Δ.
//! The per-step loop allocates nothing (the log is preallocated).

use super::coverage::{bound_coverage, BoundCoverage};
use super::observers::{AxisObserver, AxisObservers};
use super::realization::{GridPlan, NoiseSequence, Realization};
use crate::control::{
    envelope_centre, fbtc, gfbtc_at, ControlOutput, EnvelopeCentre, EnvelopeEstimate,
    FlatReference, TrackingGains,
};
use crate::exact::{parse_rational, RMat, Rational};
use crate::interval::{from_rational, point, Heading, Interval};
use crate::observer::{Formulas, IntervalObserver, Observer, ObserverError, RBox, TightObserver};
use crate::reference::Reference;
use crate::robot::{
    b_apply, check_admissible, flat_velocity, flat_velocity_values, intersect_with_velocity,
    lumped_nearest, lumped_uncertainty, paper_heading_speed, rhs_values, rk4_step, step_hull,
    update, AdmissibilityViolation, CutOutcome, HeadingSpeed, LumpedBounds, SlipDisturbance,
    UncertaintyBounds, WheelGeometry, V_MIN,
};
use crate::verdict::Verdict;

/// Which observer/enclosure formulas run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Mode {
    /// Sound formulas (docs/design.md §4–§5).
    Certified,
    /// The paper's formulas as printed.
    Paper,
    /// Erratum E2 alone: the certified pipeline with only the observer's noise term as printed
    /// ([`Formulas::PAPER_NOISE`]); heading/speed enclosures, Δ bounds and controller as in
    /// `Certified`. For isolating E2; not certified.
    PaperNoise,
}

impl Mode {
    /// The heading/speed enclosures and the Δ bounds built on them are the sound ones of
    /// docs/design.md §5 (everything but `Paper`).
    pub fn sound_enclosures(self) -> bool {
        !matches!(self, Mode::Paper)
    }

    /// The observer is the certified one (only `Certified`).
    pub fn is_certified(self) -> bool {
        matches!(self, Mode::Certified)
    }

    /// The mode's name on the command line: `certified`, `paper`, `paper-noise`.
    pub fn label(self) -> &'static str {
        match self {
            Mode::Certified => "certified",
            Mode::Paper => "paper",
            Mode::PaperNoise => "paper-noise",
        }
    }

    /// The observer formulas of the mode.
    pub fn formulas(self) -> Formulas {
        match self {
            Mode::Certified => Formulas::CERTIFIED,
            Mode::Paper => Formulas::PAPER,
            Mode::PaperNoise => Formulas::PAPER_NOISE,
        }
    }
}

/// Which controller drives the robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum ControllerKind {
    /// (17) fed by the nominal model (erratum E10).
    Fbtc,
    /// (48) fed by the envelope centre (43).
    Gfbtc,
}

/// Everything fixed about one closed-loop simulation: the paper's two
/// ([`Scenario::paper`], [`Scenario::certified`]) or one read from a scenario file
/// ([`super::ScenarioFile`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// "simulation 1", "simulation 2", or a scenario file's name.
    pub name: String,
    /// Wheel radius r and half axle b. The kinematics (20) are written in the body velocities
    /// (v, w), so r and b do not enter the loop's dynamics; they map the commanded (v, u₂) to
    /// wheel angular speeds by (2)–(3), reported as [`RunSummary::peak_wheel_speed`].
    pub geometry: WheelGeometry,
    /// Slip, disturbance and noise bounds (22)–(25).
    pub bounds: UncertaintyBounds,
    /// σ(0) boxes per axis: [position, velocity].
    pub sigma0: [RBox; 2],
    /// The true initial state [x, y, v, θ] (θ in radians).
    pub x0: [f64; 4],
    /// Observer gain per axis (x, y).
    pub l: [RMat; 2],
    /// Cooperative transformation (both axes), when the gains have one: the Metzler envelope
    /// (and the paper's modes) need it; the error hull does not.
    pub g: Option<RMat>,
    /// Which observer gains these are (a label for reports and witnesses).
    pub observer_gains: ObserverGains,
    /// Sample period.
    pub h: Rational,
    /// RK4 sub-steps of the truth per period.
    pub substeps: usize,
    /// Horizon (s).
    pub horizon: f64,
    /// Controller gains (16).
    pub gains: TrackingGains,
    /// Assumed initial speed range (m/s) when `v_known` is false.
    pub v0: (f64, f64),
    /// The controller knows v (the dynamic extension's own state, v(0) = x0[2]).
    pub v_known: bool,
    /// Gain of the controller's point estimator (a Luenberger observer, not certified; its
    /// estimate is clamped into the certified envelope). Default [18, 80]: poles −8, −10,
    /// chosen by the median final error over 80 realizations of each simulation (see the
    /// robot issue's note); the paper's "the feedback gain of the controllers and the observer
    /// have been adjusted" leaves this choice open.
    pub estimator_l: [f64; 2],
    /// Correction gain (1/s) of the controller's heading estimate toward the direction of the
    /// estimated velocity (a complementary filter; not certified). Default [`HEADING_GAIN`].
    pub heading_gain: f64,
    /// θ̂ is the heading enclosure's centre when the enclosure is narrower than this (rad),
    /// otherwise the heading filter's value ([`Estimator`]). Default [`HEADING_ESTIMATE_WIDTH`].
    pub heading_estimate_width: f64,
}

/// The observer gains of a scenario.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum ObserverGains {
    /// The paper's L = [25, 150]ᵀ on both axes with its G (section VII).
    #[default]
    Paper,
    /// Per simulation and axis, the error-hull gain optimizer's choice for the closed loop
    /// ([`Scenario::certified`]); no cooperative transform (complex poles), so the envelope
    /// is the error hull alone.
    Optimized,
}

impl ObserverGains {
    /// The name on the command line: `paper`, `optimized`.
    pub fn label(self) -> &'static str {
        match self {
            ObserverGains::Paper => "paper",
            ObserverGains::Optimized => "optimized",
        }
    }

    /// Parses `paper` or `optimized` (any case).
    pub fn parse(s: &str) -> Option<Self> {
        match s.to_lowercase().as_str() {
            "paper" => Some(ObserverGains::Paper),
            "optimized" | "optimised" => Some(ObserverGains::Optimized),
            _ => None,
        }
    }
}

/// The optimized observer gains [L_x, L_y] of simulation `k`, as exact literals: the winners
/// of `gtrack design examples/specs/loop-sim{k}-{x,y}.toml --optimize --weights 0.2,1` (the
/// loop's typical Δ box, the axis's noise and initial boxes; velocity weighted first, as the
/// velocity widths feed the heading enclosure and the Δ bound). Re-certified (error hull)
/// whenever a run builds its observers.
fn optimized_gains(k: u32) -> [RMat; 2] {
    let col = |a: &str, b: &str| RMat::column(vec![q(a), q(b)]);
    if k == 2 {
        [
            col("111097/5000", "11688280537/80000000"),
            col("30569/1250", "27917574029/156250000"),
        ]
    } else {
        [
            col("142297/5000", "304650672577/1250000000"),
            col("103941/5000", "1273058151781/10000000000"),
        ]
    }
}

/// A decimal literal of this file (each is a valid exact decimal, so parsing cannot fail).
fn q(s: &str) -> Rational {
    parse_rational(s).expect("a valid decimal literal")
}

/// A box from decimal literals of this file (each lower ≤ upper, so it cannot fail).
fn rbox(lo: &[&str], hi: &[&str]) -> RBox {
    RBox::new(
        lo.iter().map(|s| q(s)).collect(),
        hi.iter().map(|s| q(s)).collect(),
    )
    .expect("lower ≤ upper in every literal box")
}

impl Scenario {
    /// Simulation `k` (1 or 2) of section VII, with the paper's L, G and gains (E13: simulation
    /// 2 keeps simulation 1's gains).
    pub fn paper(k: u32) -> Self {
        let bounds = if k == 2 {
            UncertaintyBounds::simulation_2()
        } else {
            UncertaintyBounds::simulation_1()
        };
        Scenario {
            name: format!("simulation {k}"),
            geometry: WheelGeometry::PAPER,
            bounds,
            sigma0: [
                rbox(&["-2", "0.2"], &["4", "4.2"]),
                rbox(&["-2", "0.2"], &["4", "7.47"]),
            ],
            x0: [1.0, 1.0, 7.74, 60f64.to_radians()],
            l: [
                RMat::column(vec![q("25"), q("150")]),
                RMat::column(vec![q("25"), q("150")]),
            ],
            observer_gains: ObserverGains::Paper,
            g: Some(
                RMat::from_rows(vec![vec![q("-2"), q("0.2")], vec![q("3"), q("-0.2")]])
                    .expect("two rows of two entries"),
            ),
            h: q("1/1000"),
            substeps: 10,
            horizon: 5.0,
            gains: TrackingGains::paper(),
            v0: (0.0, 100.0),
            v_known: true,
            estimator_l: [18.0, 80.0],
            heading_gain: HEADING_GAIN,
            heading_estimate_width: HEADING_ESTIMATE_WIDTH,
        }
    }

    /// Simulation `k` with the optimized observer gains ([`ObserverGains::Optimized`]): the
    /// certified configuration of `gtrack simulate`, `paper` and `falsify`.
    pub fn certified(k: u32) -> Self {
        Scenario {
            l: optimized_gains(k),
            g: None,
            observer_gains: ObserverGains::Optimized,
            ..Scenario::paper(k)
        }
    }

    /// Simulation `k` with `gains` for certified mode; the paper's modes run the paper's
    /// gains whatever `gains` says (their formulas need the paper's cooperative transform).
    pub fn for_mode(k: u32, mode: Mode, gains: ObserverGains) -> Self {
        match (mode, gains) {
            (Mode::Certified, ObserverGains::Optimized) => Scenario::certified(k),
            _ => Scenario::paper(k),
        }
    }

    /// The per-axis noise box.
    pub fn noise_box(&self, axis: usize) -> RBox {
        RBox {
            lower: vec![self.bounds.eta_lower(axis).clone()],
            upper: vec![self.bounds.eta_upper(axis).clone()],
        }
    }

    /// Number of sample periods in the horizon.
    pub fn steps(&self) -> usize {
        (self.horizon / self.h.to_f64()).round() as usize
    }
}

/// One logged sample (t_k, before the step).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Sample {
    /// Time.
    pub t: f64,
    /// True state [x, y, v, θ].
    pub truth: [f64; 4],
    /// True flat velocities [ẋ, ẏ].
    pub truth_vel: [f64; 2],
    /// Reference [x_d, y_d, ẋ_d, ẏ_d].
    pub reference: [f64; 4],
    /// Envelope lower ends [x, ẋ, y, ẏ].
    pub env_lo: [f64; 4],
    /// Envelope upper ends [x, ẋ, y, ẏ].
    pub env_hi: [f64; 4],
    /// Heading enclosure [θ̲, θ̄] (unwrapped).
    pub theta: [f64; 2],
    /// Speed enclosure [v̲, v̄].
    pub speed: [f64; 2],
    /// Applied input u = [u₁, u₂].
    pub u: [f64; 2],
    /// Δ_x enclosure.
    pub delta_x: [f64; 2],
    /// Δ_y enclosure.
    pub delta_y: [f64; 2],
    /// Containment margin (min over σ components; negative = outside).
    pub margin: f64,
    /// Heading and speed contained? (Vacuously true where an enclosure is uninformative: read
    /// it with `theta_informative` and `speed_informative`.)
    pub theta_v_ok: bool,
    /// The heading enclosure excludes some angle (narrower than 2π): only then does its
    /// containment test anything.
    pub theta_informative: bool,
    /// The speed enclosure is bounded.
    pub speed_informative: bool,
    /// The true ground speed v + v_t along the heading (the wheel speed v with forward slip).
    pub ground_speed: f64,
    /// Its enclosure [v]·[1 − γ₁, 1 + γ₁] (|v_t| ≤ γ₁|v|, (22)), checked with θ and v.
    pub ground_speed_enc: [f64; 2],
    /// The measured outputs y_k = (x, y) + η_k the observers receive at this sample.
    pub y_meas: [f64; 2],
    /// The point the controller consumes [x̂, ẋ̂, ŷ, ẏ̂, θ̂] ([`Estimator`]; FBTC: its nominal
    /// model's flat state).
    pub estimate: [f64; 5],
    /// Lower ends [x, ẋ, y, ẏ] of a box containing σ(t) for every t in the period that ended
    /// at this sample (the between-sample enclosure; NaN at t = 0 and where the observer has
    /// none: the paper's modes).
    pub period_lo: [f64; 4],
    /// Upper ends of the between-sample enclosure (see `period_lo`).
    pub period_hi: [f64; 4],
    /// v̂ saturated at v_min in B̂⁻¹ (E11).
    pub saturated: bool,
}

/// Summary of one run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunSummary {
    /// Mode.
    pub mode: Mode,
    /// Controller.
    pub controller: ControllerKind,
    /// The point estimate GFBTC consumed (certified and paper-noise modes).
    pub estimator: Estimator,
    /// The observer gains of the run.
    pub observer_gains: ObserverGains,
    /// Realization seed.
    pub seed: u64,
    /// Final position error ‖(x, y) − (x_d, y_d)‖ (m).
    pub final_error: f64,
    /// Maximum position error (m).
    pub max_error: f64,
    /// RMS position error (m).
    pub rms_error: f64,
    /// Largest per-axis tracking error [max |x − x_d|, max |y − y_d|] over the samples of the
    /// run (m; NaN if the truth became NaN).
    pub max_axis_error: [f64; 2],
    /// The same over the samples at t ≥ [`TRACKING_FROM`], after the initial transient (`None`
    /// when the run has no such sample, e.g. it stopped earlier).
    pub max_axis_error_settled: Option<[f64; 2]>,
    /// Envelope widths at the end [x, ẋ, y, ẏ].
    pub end_widths: [f64; 4],
    /// Smallest σ containment margin over the run (negative = escaped).
    pub min_margin: f64,
    /// Time of the smallest margin.
    pub min_margin_t: f64,
    /// Samples where σ left the envelope by more than the tolerance.
    pub violations: usize,
    /// Samples where θ or v left its enclosure (only an informative enclosure can be left).
    pub theta_v_violations: usize,
    /// Samples checked (t_0 … t_N, or up to the stop).
    pub samples: usize,
    /// Samples whose heading enclosure was informative (narrower than 2π): the heading
    /// containment was tested at these only.
    pub heading_informative: usize,
    /// Samples whose speed enclosure was bounded.
    pub speed_informative: usize,
    /// Steps with v̂ saturated (E11).
    pub saturations: usize,
    /// The largest |ω_r| and |ω_l| (rad/s) of the wheel speeds (2)–(3) of the scenario's
    /// geometry at the commanded body velocities (v, u₂), over the steps run (float; a figure of
    /// the run, not a claim).
    pub peak_wheel_speed: [f64; 2],
    /// Steps where a heading/speed intersection was empty (assumptions contradicted).
    pub inconsistent: usize,
    /// The realization's admissibility verdict: `None` = admissible, `Some(reason)` otherwise.
    pub inadmissible: Option<String>,
    /// The refutation behind `inadmissible` when a sample violates (22)–(25) or the noise
    /// bounds (`None` for any other reason), typed for the falsifier; not serialized.
    #[serde(skip)]
    pub violation: Option<AdmissibilityViolation>,
    /// The arithmetic of the observer and Δ bounds; only [`Arithmetic::Outward`] envelopes are
    /// enclosures, so a `Nearest` run certifies nothing whatever its mode.
    pub arithmetic: Arithmetic,
    /// `Some(t)` when the run stopped at time t because its realization had been found
    /// inadmissible ([`RunOptions::stop_when_inadmissible`]); the other figures then cover
    /// [0, t] only.
    pub stopped_at: Option<f64>,
    /// How often the realization's samples came within 5 % of their bounds
    /// ([`super::bound_coverage`]); counted for admissible runs only (zero samples otherwise).
    /// A statistic of the generator's reach, not a claim; not serialized.
    #[serde(skip)]
    pub coverage: BoundCoverage,
}

/// How [`run_with`] runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunOptions {
    /// Stop as soon as the realization is found inadmissible (the admissibility check runs on
    /// windows of [`ADMISSIBILITY_WINDOW`] samples as the run goes). A falsifier wants this:
    /// an inadmissible run never counts. Off by default, so a user's run is always complete.
    pub stop_when_inadmissible: bool,
    /// The arithmetic of the observer step and the Δ bounds (certified and paper-noise modes).
    pub arithmetic: Arithmetic,
    /// A sample violates containment when the truth is outside σ's envelope, or θ, v outside
    /// their enclosures, by more than this (θ, v and the ground speed: this times 1 + |value|,
    /// as the truth integrator's rounding grows with the magnitude). Default [`TOLERANCE`].
    pub tolerance: f64,
    /// The point estimate GFBTC consumes in certified and paper-noise modes (paper mode always
    /// uses the centre (43)).
    pub estimator: Estimator,
}

/// The point estimate GFBTC consumes, a documented function of the certified envelope. It is
/// not certified and needs not be: the certificate is the envelope, and the control law only
/// needs some point of it. θ̂ is the centre of the heading enclosure when that is narrower
/// than `Scenario::heading_estimate_width` (default [`HEADING_ESTIMATE_WIDTH`]), otherwise the heading filter's value; v̂ is the centre of
/// the speed enclosure.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Estimator {
    /// σ̂ is the centre of the envelope (the paper's choice (43)).
    Centre,
    /// σ̂ is a Luenberger observer of each axis (gain `Scenario::estimator_l`) clamped into the
    /// envelope: a point of the envelope that follows the measurements, not the envelope's
    /// shape.
    #[default]
    LuenbergerInEnvelope,
}

impl Estimator {
    /// The name on the command line and in reports: `centre`, `luenberger-in-envelope`.
    pub fn label(self) -> &'static str {
        match self {
            Estimator::Centre => "centre",
            Estimator::LuenbergerInEnvelope => "luenberger-in-envelope",
        }
    }
}

/// The default width (rad) below which the heading enclosure's centre is the controller's θ̂;
/// above it the centre of the arc says little and the heading filter's value is used
/// (`Scenario::heading_estimate_width`).
pub const HEADING_ESTIMATE_WIDTH: f64 = 0.5;

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            stop_when_inadmissible: false,
            arithmetic: Arithmetic::Outward,
            tolerance: TOLERANCE,
            estimator: Estimator::default(),
        }
    }
}

/// Rounding of the observer and Δ-bound arithmetic in a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub enum Arithmetic {
    /// Outward rounding: the envelopes are enclosures (the default; the only certified choice).
    #[default]
    Outward,
    /// The same formulas in plain round-to-nearest f64: **not an enclosure**. The baseline of
    /// the rigor-overhead benchmark (`benches/falsify.rs`); never for a certified claim.
    Nearest,
}

/// Samples per admissibility window of a run (see [`RunOptions`]).
pub const ADMISSIBILITY_WINDOW: usize = 250;

impl RunSummary {
    /// Admissible and contained at every sample.
    pub fn contained(&self) -> bool {
        self.violations == 0 && self.theta_v_violations == 0
    }
}

/// Correction gain (1/s) of the controller's heading estimate.
pub const HEADING_GAIN: f64 = 2.0;

/// The containment tolerance, the one default of every containment check (closed loop, LTI
/// containment, falsifier): a truth outside its envelope by more than this is a violation. It
/// absorbs the truth integrator's own rounding (the simulated truth is a float RK4, accurate to
/// far better than 1e−9 over a run).
pub const TOLERANCE: f64 = 1e-9;

/// Errors of a run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// Observer construction or step failed.
    #[error("observer: {0}")]
    Observer(#[from] ObserverError),
}

fn iv(lo: f64, hi: f64) -> Interval {
    crate::interval::interval_or_entire(lo.min(hi), lo.max(hi))
}

/// One RK4 period of the point observer ẋ̂ = A x̂ + B v + L(y − C x̂) for the double
/// integrator, y and v held.
#[inline]
fn luenberger_step(x: [f64; 2], l: [f64; 2], y: f64, v: f64, h: f64) -> [f64; 2] {
    let f = |s: [f64; 2]| [s[1] + l[0] * (y - s[0]), v + l[1] * (y - s[0])];
    let k1 = f(x);
    let k2 = f([x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]]);
    let k3 = f([x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]]);
    let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]]);
    [
        x[0] + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
        x[1] + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
    ]
}

/// RK4 of the true plant (20) over one sample period with `substeps` sub-steps; `grid` (length
/// 2·substeps + 1) holds the realization's values at the half-sub-step times and `sc0` is
/// (sin θ, cos θ) at the start of the period.
///
/// θ moves little in a period, so the stage angles' sin and cos come from `sc0` by angle
/// addition ([`sin_cos_near`]) instead of 40 libm calls per period.
#[inline]
fn truth_step(x: &[f64; 4], u: [f64; 2], h: f64, grid: &[[f64; 6]], sc0: (f64, f64)) -> [f64; 4] {
    let substeps = (grid.len() - 1) / 2;
    let dt = h / substeps as f64;
    let theta0 = x[3];
    let f = |s: &[f64; 4], q: &[f64; 6]| {
        let (sin, cos) = sin_cos_near(theta0, sc0, s[3]);
        rhs_values(s, u, q, sin, cos)
    };
    let add = |a: &[f64; 4], k: &[f64; 4], c: f64| {
        [
            a[0] + c * k[0],
            a[1] + c * k[1],
            a[2] + c * k[2],
            a[3] + c * k[3],
        ]
    };
    let mut s = *x;
    for k in 0..substeps {
        let (q_t, q_m, q_e) = (&grid[2 * k], &grid[2 * k + 1], &grid[2 * k + 2]);
        let k1 = f(&s, q_t);
        let k2 = f(&add(&s, &k1, 0.5 * dt), q_m);
        let k3 = f(&add(&s, &k2, 0.5 * dt), q_m);
        let k4 = f(&add(&s, &k3, dt), q_e);
        for i in 0..4 {
            s[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    s
}

/// (sin θ, cos θ) from (sin θ₀, cos θ₀) = `sc0`: with δ = θ − θ₀,
/// sin θ = sin θ₀ + (sin θ₀ (cos δ − 1) + cos θ₀ sin δ) and likewise for cos θ, where for
/// |δ| ≤ 1/256 sin δ and cos δ − 1 are their Taylor polynomials to degree 5 and 6 (truncation
/// below |δ|⁷/7! < 3e−21, far under the rounding of the sum); libm beyond. This is the simulated
/// truth (float layer), accurate to a few ulps like libm itself.
#[inline]
fn sin_cos_near(theta0: f64, sc0: (f64, f64), theta: f64) -> (f64, f64) {
    const S3: f64 = 1.0 / 6.0;
    const S5: f64 = 1.0 / 120.0;
    const C2: f64 = 0.5;
    const C4: f64 = 1.0 / 24.0;
    const C6: f64 = 1.0 / 720.0;
    let d = theta - theta0;
    if d.abs() > 1.0 / 256.0 {
        return theta.sin_cos();
    }
    let d2 = d * d;
    let sin_d = d * (1.0 - d2 * (S3 - d2 * S5));
    let cos_d_m1 = -d2 * (C2 - d2 * (C4 - d2 * C6));
    let (s0, c0) = sc0;
    (
        s0 + (s0 * cos_d_m1 + c0 * sin_d),
        c0 + (c0 * cos_d_m1 - s0 * sin_d),
    )
}

/// Reference sample at t (clamped to [0, horizon]) as the controller's [σ, σ̇, σ̈] per axis.
fn flat_ref(reference: &Reference, t: f64, tf: f64) -> FlatReference {
    let s = reference.sample(t.clamp(0.0, tf));
    FlatReference {
        x: [s.x, s.dx, s.ddx],
        y: [s.y, s.dy, s.ddy],
    }
}

/// The admissibility verdict of the samples from `checked − 1` on (the overlap carries the
/// slope limit between windows): `None` if admissible, else the reason (and the typed
/// violation when there is one), with sample indices of the whole run.
fn check_window(
    slips: &[SlipDisturbance],
    speeds: &[f64],
    etas: &[[f64; 2]],
    checked: usize,
    bounds: &UncertaintyBounds,
    h: &Rational,
) -> (Option<String>, Option<AdmissibilityViolation>) {
    let a = checked.saturating_sub(1);
    match check_admissible(bounds, &slips[a..], &speeds[a..], &etas[a..], h) {
        Ok(Verdict::Certified(_)) => (None, None),
        Ok(Verdict::Refuted(mut v)) => {
            v.index += a;
            (Some(v.to_string()), Some(v))
        }
        Ok(Verdict::Inconclusive { reason }) => {
            (Some(format!("admissibility not decided: {reason}")), None)
        }
        Err(e) => (Some(e.to_string()), None),
    }
}

/// Angle distance margin of θ to a heading enclosure (≥ 0 inside, modulo 2π).
fn heading_contains(theta_iv: Interval, theta: f64) -> bool {
    Heading::Arc(theta_iv).contains_angle(theta)
}

/// The first seed in `start..start + tries` whose realization of `kind` is admissible for the
/// certified GFBTC loop of `s` (`None` if there is none). Admissibility depends on the closed
/// loop (|v_t| ≤ γ₁|v| with the true speed), so a seed is a realization of the paper's
/// assumptions only once its run says so; `gtrack paper` shows the first admissible
/// realization from its `--seed` on, chosen by this rule alone (not by any tracking figure).
pub fn first_admissible_seed(
    s: &Scenario,
    reference: &Reference,
    kind: super::RealizationKind,
    start: u64,
    tries: u64,
) -> Result<Option<u64>, SimError> {
    let opts = RunOptions {
        stop_when_inadmissible: true,
        ..RunOptions::default()
    };
    for seed in start..start.saturating_add(tries) {
        let r = Realization::draw(kind, seed, &s.bounds);
        let sum = run_with(
            s,
            reference,
            &r,
            Mode::Certified,
            ControllerKind::Gfbtc,
            None,
            opts,
        )?;
        if sum.inadmissible.is_none() {
            return Ok(Some(seed));
        }
    }
    Ok(None)
}

/// Runs one closed-loop simulation to the end. `log`, when given, receives one [`Sample`] per
/// period (it is cleared and reserved once, before the loop).
pub fn run(
    s: &Scenario,
    reference: &Reference,
    r: &Realization,
    mode: Mode,
    controller: ControllerKind,
    log: Option<&mut Vec<Sample>>,
) -> Result<RunSummary, SimError> {
    run_with(
        s,
        reference,
        r,
        mode,
        controller,
        log,
        RunOptions::default(),
    )
}

/// [`run`] with options. The admissibility verdict is the same either way: the windows of
/// [`ADMISSIBILITY_WINDOW`] samples overlap by one sample (for the slope limits) and are
/// checked in order, so the first violation found is the run's first violation.
pub fn run_with(
    s: &Scenario,
    reference: &Reference,
    r: &Realization,
    mode: Mode,
    controller: ControllerKind,
    log: Option<&mut Vec<Sample>>,
    opts: RunOptions,
) -> Result<RunSummary, SimError> {
    let setup = RunSetup {
        s,
        reference,
        r,
        mode,
        controller,
        opts,
    };
    match mode {
        Mode::Paper => run_loop::<PaperCorners, Observer>(&setup, log),
        Mode::PaperNoise => run_loop::<SoundEnclosures, Observer>(&setup, log),
        Mode::Certified => run_loop::<SoundEnclosures, TightObserver>(&setup, log),
    }
}

/// The velocity box [ẋ] × [ẏ] of envelope ends [x, ẋ, y, ẏ].
fn velocity_box(lo: &[f64; 4], hi: &[f64; 4]) -> [Interval; 2] {
    [iv(lo[1], hi[1]), iv(lo[3], hi[3])]
}

/// The heading/speed enclosure a run starts from: θ ∈ [−π, π] and v ∈ `v_start`, cut by `H`'s
/// start formula with the envelope's velocity box at t = 0. The loop and the tube
/// ([`certified_start_heading`]) both call this, so the tube sees the loop's own Θ₀.
fn start_heading_speed<H: HeadingFormulas>(
    s: &Scenario,
    v_start: Interval,
    vel: [Interval; 2],
) -> HeadingSpeed {
    let hs = HeadingSpeed {
        theta: (-Interval::PI).convex_hull(Interval::PI),
        v: v_start,
    };
    H::start(hs, vel, &s.bounds)
}

/// The heading enclosure Θ₀ at t = 0 of every certified-mode run of `s` (speed known): the
/// loop's own start ([`start_heading_speed`] on the certified envelope's initial velocity box).
/// It depends on the scenario only (the σ(0) box, x0's speed and the bounds), not on the
/// realization, because the loop starts from the envelope, not from the true state.
pub(crate) fn certified_start_heading(s: &Scenario) -> Result<Interval, SimError> {
    let observers = AxisObservers::<TightObserver>::new(s, Mode::Certified, false)?;
    let (mut lo, mut hi) = ([0.0; 4], [0.0; 4]);
    observers.bounds(&mut lo, &mut hi);
    let v_start = point(s.x0[2]);
    let hs = start_heading_speed::<SoundEnclosures>(s, v_start, velocity_box(&lo, &hi));
    Ok(hs.theta)
}

/// What a run is made of (the arguments of [`run_with`]).
struct RunSetup<'a> {
    s: &'a Scenario,
    reference: &'a Reference,
    r: &'a Realization,
    mode: Mode,
    controller: ControllerKind,
    opts: RunOptions,
}

/// The heading/speed formulas of a mode (erratum E3): the sound enclosures of the heading and
/// speed under slip, or the paper's corner formulas (44)–(45) on the envelope's velocity box,
/// also where they feed the Δ bound and the controller. The closed loop is generic over this
/// trait, so a mode is a type, not a runtime branch.
trait HeadingFormulas {
    /// The heading/speed state at t = 0 from the start enclosure and the envelope's velocity
    /// box [ẋ] × [ẏ].
    fn start(hs: HeadingSpeed, vel: [Interval; 2], b: &UncertaintyBounds) -> HeadingSpeed;
    /// The θ and v enclosures reported at a sample.
    fn at_sample(hs: &HeadingSpeed, vel: [Interval; 2]) -> (Interval, Interval);
    /// The θ and v enclosures the Δ bound of the coming period uses.
    fn over_period(
        hs: &HeadingSpeed,
        at_sample: (Interval, Interval),
        u: [f64; 2],
        h: Interval,
        b: &UncertaintyBounds,
    ) -> (Interval, Interval);
    /// The heading/speed state at the next sample, and whether an intersection was empty.
    fn next(
        hs: HeadingSpeed,
        u: [f64; 2],
        h: Interval,
        vel: [Interval; 2],
        b: &UncertaintyBounds,
    ) -> (HeadingSpeed, bool);
    /// The point GFBTC (48) consumes: this mode's estimate of σ, θ, v from the envelope
    /// (`centre_width`: the scenario's `heading_estimate_width`).
    fn estimate(
        env: &EnvelopeEstimate,
        est: &PointEstimate,
        estimator: Estimator,
        centre_width: f64,
    ) -> EnvelopeCentre;
}

/// The sound enclosures of docs/design.md §5 (certified and paper-noise modes).
struct SoundEnclosures;

impl HeadingFormulas for SoundEnclosures {
    fn start(hs: HeadingSpeed, vel: [Interval; 2], b: &UncertaintyBounds) -> HeadingSpeed {
        intersect_with_velocity(hs, vel[0], vel[1], b).0
    }

    fn at_sample(hs: &HeadingSpeed, _vel: [Interval; 2]) -> (Interval, Interval) {
        (hs.theta, hs.v)
    }

    fn over_period(
        hs: &HeadingSpeed,
        _at_sample: (Interval, Interval),
        u: [f64; 2],
        h: Interval,
        b: &UncertaintyBounds,
    ) -> (Interval, Interval) {
        let hull = step_hull(*hs, u, h, b);
        (hull.theta, hull.v)
    }

    fn next(
        hs: HeadingSpeed,
        u: [f64; 2],
        h: Interval,
        vel: [Interval; 2],
        b: &UncertaintyBounds,
    ) -> (HeadingSpeed, bool) {
        let (next, info) = update(hs, u, h, vel[0], vel[1], b);
        let empty =
            info.speed == CutOutcome::Inconsistent || info.heading == CutOutcome::Inconsistent;
        (next, empty)
    }

    /// [`Estimator`]: σ̂ the envelope's centre or the clamped Luenberger estimate, θ̂ the
    /// heading enclosure's centre when it is narrow, v̂ the speed enclosure's centre. The
    /// midpoint of a sound but wide heading arc is no estimate (it is 0 for the full circle).
    fn estimate(
        env: &EnvelopeEstimate,
        est: &PointEstimate,
        estimator: Estimator,
        centre_width: f64,
    ) -> EnvelopeCentre {
        let centre = envelope_centre(env);
        let clamp = |x: f64, i: Interval| x.clamp(i.inf(), i.sup().max(i.inf()));
        let (sigma_x, sigma_y) = match estimator {
            Estimator::Centre => (centre.sigma_x, centre.sigma_y),
            Estimator::LuenbergerInEnvelope => (
                [
                    clamp(est.sigma[0][0], env.sigma_x[0]),
                    clamp(est.sigma[0][1], env.sigma_x[1]),
                ],
                [
                    clamp(est.sigma[1][0], env.sigma_y[0]),
                    clamp(est.sigma[1][1], env.sigma_y[1]),
                ],
            ),
        };
        let theta = if env.theta.wid() < centre_width {
            centre.theta
        } else {
            est.theta
        };
        EnvelopeCentre {
            sigma_x,
            sigma_y,
            theta,
            v: centre.v,
        }
    }
}

/// The paper's corner formulas (44)–(45) (paper mode).
struct PaperCorners;

impl HeadingFormulas for PaperCorners {
    fn start(hs: HeadingSpeed, _vel: [Interval; 2], _b: &UncertaintyBounds) -> HeadingSpeed {
        hs
    }

    fn at_sample(_hs: &HeadingSpeed, vel: [Interval; 2]) -> (Interval, Interval) {
        let p = paper_heading_speed(vel[0], vel[1]);
        (p.theta(), p.v())
    }

    fn over_period(
        _hs: &HeadingSpeed,
        at_sample: (Interval, Interval),
        _u: [f64; 2],
        _h: Interval,
        _b: &UncertaintyBounds,
    ) -> (Interval, Interval) {
        at_sample
    }

    fn next(
        hs: HeadingSpeed,
        _u: [f64; 2],
        _h: Interval,
        _vel: [Interval; 2],
        _b: &UncertaintyBounds,
    ) -> (HeadingSpeed, bool) {
        (hs, false)
    }

    /// The paper: θ̂, v̂ are the midpoints of (44)–(45), σ̂ the envelope's centre (43).
    fn estimate(
        env: &EnvelopeEstimate,
        _est: &PointEstimate,
        _estimator: Estimator,
        _centre_width: f64,
    ) -> EnvelopeCentre {
        envelope_centre(env)
    }
}

/// The controller's own point estimate (certified and paper-noise modes): a Luenberger
/// observer per axis (gain `estimator_l`) and a heading filter; not certified, and clamped into
/// the certified envelope before use.
#[derive(Clone, Copy, Debug)]
struct PointEstimate {
    /// [position, velocity] per axis.
    sigma: [[f64; 2]; 2],
    /// Heading.
    theta: f64,
}

impl PointEstimate {
    /// The centre of the σ(0) box and the heading of its velocity centre.
    fn start(s: &Scenario) -> Self {
        let c = |axis: usize, i: usize| s.sigma0[axis].center()[i].to_f64();
        PointEstimate {
            sigma: [[c(0, 0), c(0, 1)], [c(1, 0), c(1, 1)]],
            theta: c(1, 1).atan2(c(0, 1)),
        }
    }

    /// One period: the per-axis Luenberger step on y and v_cmd, then dead reckoning on u₂
    /// corrected slowly toward the heading of the estimated velocity (a complementary filter).
    fn advance(&mut self, s: &Scenario, y: [f64; 2], out: &ControlOutput, h: f64) {
        for axis in 0..2 {
            self.sigma[axis] =
                luenberger_step(self.sigma[axis], s.estimator_l, y[axis], out.v_cmd[axis], h);
        }
        let seen = self.sigma[1][1].atan2(self.sigma[0][1]);
        let innov = (seen - self.theta + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        self.theta += h * (out.u[1] + s.heading_gain * innov);
    }
}

/// The admissibility record of a run: the realization's samples, checked on windows.
struct Admissibility {
    slips: Vec<SlipDisturbance>,
    speeds: Vec<f64>,
    etas: Vec<[f64; 2]>,
    checked: usize,
}

impl Admissibility {
    fn new(steps: usize) -> Self {
        Admissibility {
            slips: Vec::with_capacity(steps + 1),
            speeds: Vec::with_capacity(steps + 1),
            etas: Vec::with_capacity(steps + 1),
            checked: 0,
        }
    }

    /// Records one sample; at the end of a window (or of the run) checks it and returns the
    /// verdict (reason and typed violation, both `None` when admissible so far), else `None`.
    fn record(
        &mut self,
        slip: SlipDisturbance,
        speed: f64,
        eta: [f64; 2],
        last: bool,
        s: &Scenario,
    ) -> Option<(Option<String>, Option<AdmissibilityViolation>)> {
        self.slips.push(slip);
        self.speeds.push(speed);
        self.etas.push(eta);
        let samples = self.slips.len();
        if samples - self.checked < ADMISSIBILITY_WINDOW && !last {
            return None;
        }
        let verdict = check_window(
            &self.slips,
            &self.speeds,
            &self.etas,
            self.checked,
            &s.bounds,
            &s.h,
        );
        self.checked = samples;
        Some(verdict)
    }
}

/// σ(0) of the realization outside the initial box (the realization is then inadmissible);
/// `plan` is the run's fresh grid cursor (it sets speed-proportional slip at t = 0).
fn start_outside_box(s: &Scenario, r: &Realization, plan: &GridPlan) -> bool {
    let in_box = |b: &RBox, vals: [f64; 2]| {
        vals.iter()
            .zip(b.lower.iter().zip(&b.upper))
            .all(|(v, (l, u))| Rational::from_f64(*v).is_some_and(|q| q >= *l && q <= *u))
    };
    let mut slip0 = r.slip(0.0);
    plan.start_sample(&mut slip0);
    let v0 = flat_velocity(&s.x0, &slip0);
    !in_box(&s.sigma0[0], [s.x0[0], v0[0]]) || !in_box(&s.sigma0[1], [s.x0[1], v0[1]])
}

/// The empty summary of a run.
fn new_summary(setup: &RunSetup<'_>) -> RunSummary {
    RunSummary {
        mode: setup.mode,
        controller: setup.controller,
        estimator: setup.opts.estimator,
        observer_gains: setup.s.observer_gains,
        seed: setup.r.seed,
        final_error: 0.0,
        max_error: 0.0,
        rms_error: 0.0,
        max_axis_error: [0.0; 2],
        max_axis_error_settled: None,
        end_widths: [0.0; 4],
        min_margin: f64::INFINITY,
        min_margin_t: 0.0,
        violations: 0,
        theta_v_violations: 0,
        samples: 0,
        heading_informative: 0,
        speed_informative: 0,
        saturations: 0,
        peak_wheel_speed: [0.0; 2],
        inconsistent: 0,
        inadmissible: None,
        violation: None,
        arithmetic: setup.opts.arithmetic,
        stopped_at: None,
        coverage: BoundCoverage::default(),
    }
}

/// Everything that changes during a run.
struct LoopState<O: IntervalObserver> {
    /// True state [x, y, v, θ].
    x: [f64; 4],
    /// FBTC's nominal model state (E10).
    x_nom: [f64; 4],
    /// Envelope ends of [x, ẋ, y, ẏ].
    lo: [f64; 4],
    hi: [f64; 4],
    /// Heading/speed enclosure.
    hs: HeadingSpeed,
    /// The between-sample enclosure of the period that ended at the current sample (NaN when
    /// there is none).
    period_lo: [f64; 4],
    period_hi: [f64; 4],
    /// The controller's point estimate.
    est: PointEstimate,
    observers: AxisObservers<O>,
}

impl<O: AxisObserver> LoopState<O> {
    fn new<H: HeadingFormulas>(setup: &RunSetup<'_>) -> Result<Self, SimError> {
        let s = setup.s;
        let nearest = setup.opts.arithmetic == Arithmetic::Nearest;
        let observers = AxisObservers::new(s, setup.mode, nearest)?;
        let (mut lo, mut hi) = ([0.0; 4], [0.0; 4]);
        observers.bounds(&mut lo, &mut hi);
        // v is the state of the dynamic extension (8), v̇ = u₁: the controller's own integrator
        // (the commanded wheel speed (2)), so it is known; slip acts through v_t, v_s in (20).
        let v_start = if s.v_known {
            point(s.x0[2])
        } else {
            iv(s.v0.0, s.v0.1)
        };
        let n = setup.reference.nominal(0.0);
        Ok(LoopState {
            x: s.x0,
            x_nom: [n.x, n.y, n.v, n.theta],
            lo,
            hi,
            hs: start_heading_speed::<H>(s, v_start, velocity_box(&lo, &hi)),
            period_lo: [f64::NAN; 4],
            period_hi: [f64::NAN; 4],
            est: PointEstimate::start(s),
            observers,
        })
    }

    /// The envelope's velocity box [ẋ] × [ẏ].
    fn velocity_box(&self) -> [Interval; 2] {
        velocity_box(&self.lo, &self.hi)
    }

    /// The σ containment margin (min over components; −∞ for NaN) of the true σ.
    fn margin(&self, truth_sigma: &[f64; 4]) -> f64 {
        let mut margin = f64::INFINITY;
        for i in 0..4 {
            let m = (truth_sigma[i] - self.lo[i]).min(self.hi[i] - truth_sigma[i]);
            margin = margin.min(if m.is_nan() { f64::NEG_INFINITY } else { m });
        }
        margin
    }

    /// The controller's output at a sample and the point estimate it used [x̂, ẋ̂, ŷ, ẏ̂, θ̂].
    fn control<H: HeadingFormulas>(
        &self,
        setup: &RunSetup<'_>,
        rf: &FlatReference,
        (theta_iv, v_iv): (Interval, Interval),
    ) -> (ControlOutput, [f64; 5]) {
        let s = setup.s;
        match setup.controller {
            ControllerKind::Gfbtc => {
                let env = EnvelopeEstimate {
                    sigma_x: [iv(self.lo[0], self.hi[0]), iv(self.lo[1], self.hi[1])],
                    sigma_y: [iv(self.lo[2], self.hi[2]), iv(self.lo[3], self.hi[3])],
                    theta: theta_iv,
                    v: v_iv,
                };
                let c = H::estimate(
                    &env,
                    &self.est,
                    setup.opts.estimator,
                    s.heading_estimate_width,
                );
                let out = gfbtc_at(rf, &c, &s.gains, V_MIN);
                let e = [
                    c.sigma_x[0],
                    c.sigma_x[1],
                    c.sigma_y[0],
                    c.sigma_y[1],
                    c.theta,
                ];
                (out, e)
            }
            ControllerKind::Fbtc => {
                let o = fbtc(rf, &self.x_nom, &s.gains, V_MIN);
                let [x, y, v, th] = self.x_nom;
                let e = [x, v * th.cos(), y, v * th.sin(), th];
                // The observer is told B(θ̂, v̂)·u at the envelope centre.
                let out = ControlOutput {
                    v_cmd: b_apply(theta_iv.mid(), v_iv.mid(), o.u),
                    ..o
                };
                (out, e)
            }
        }
    }
}

/// The containment figures of the truth at one sample.
#[derive(Clone, Copy, Debug)]
struct SampleCheck {
    /// σ margin (min over components; −∞ for NaN).
    margin: f64,
    /// θ, v and the ground speed contained within the tolerance (vacuous for an
    /// uninformative enclosure).
    theta_v_ok: bool,
    /// The true ground speed v + v_t and its enclosure.
    ground: (f64, Interval),
    /// The heading enclosure is narrower than 2π.
    theta_informative: bool,
    /// The speed enclosure is bounded.
    speed_informative: bool,
}

/// What the loop knows at t_k besides its state, for the log.
struct Logged<'a> {
    t: f64,
    vel: [f64; 2],
    rf: &'a FlatReference,
    th_v: (Interval, Interval),
    out: &'a ControlOutput,
    estimate: [f64; 5],
    lb: &'a LumpedBounds,
    check: SampleCheck,
    eta: [f64; 2],
}

/// One logged sample from the loop's values at t_k.
fn sample_row<O: AxisObserver>(st: &LoopState<O>, l: &Logged<'_>) -> Sample {
    let (theta_iv, v_iv) = l.th_v;
    Sample {
        t: l.t,
        truth: st.x,
        truth_vel: l.vel,
        reference: [l.rf.x[0], l.rf.y[0], l.rf.x[1], l.rf.y[1]],
        env_lo: st.lo,
        env_hi: st.hi,
        theta: [theta_iv.inf(), theta_iv.sup()],
        speed: [v_iv.inf(), v_iv.sup()],
        u: l.out.u,
        delta_x: [l.lb.delta_x.inf(), l.lb.delta_x.sup()],
        delta_y: [l.lb.delta_y.inf(), l.lb.delta_y.sup()],
        margin: l.check.margin,
        theta_v_ok: l.check.theta_v_ok,
        ground_speed: l.check.ground.0,
        ground_speed_enc: [l.check.ground.1.inf(), l.check.ground.1.sup()],
        theta_informative: l.check.theta_informative,
        speed_informative: l.check.speed_informative,
        y_meas: [st.x[0] + l.eta[0], st.x[1] + l.eta[1]],
        estimate: l.estimate,
        period_lo: st.period_lo,
        period_hi: st.period_hi,
        saturated: l.out.saturated,
    }
}

/// Folds one sample's containment and tracking figures into the summary (`settled`: the
/// sample is at t ≥ [`TRACKING_FROM`]).
fn tally_sample(sum: &mut RunSummary, (t, settled): (f64, bool), at: &AtSample, tol: f64) {
    let (c, err) = (at.check, at.err);
    if c.margin < sum.min_margin {
        sum.min_margin = c.margin;
        sum.min_margin_t = t;
    }
    sum.violations += usize::from(c.margin < -tol);
    sum.theta_v_violations += usize::from(!c.theta_v_ok);
    sum.samples += 1;
    sum.heading_informative += usize::from(c.theta_informative);
    sum.speed_informative += usize::from(c.speed_informative);
    sum.max_error = sum.max_error.max(err);
    sum.final_error = err;
    sum.max_axis_error = worst_axis_error(sum.max_axis_error, at.axis_err);
    if settled {
        let so_far = sum.max_axis_error_settled.unwrap_or([0.0; 2]);
        sum.max_axis_error_settled = Some(worst_axis_error(so_far, at.axis_err));
    }
}

/// The per-axis maximum of two tracking errors; a NaN (a truth that became NaN) is kept, so it
/// can never be hidden by a later finite sample.
pub(crate) fn worst_axis_error(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    std::array::from_fn(|i| {
        if a[i].is_nan() || b[i].is_nan() {
            f64::NAN
        } else {
            a[i].max(b[i])
        }
    })
}

/// The tracking error after the initial transient is taken over t ≥ 2 s (the initial box's
/// error dominates before that).
pub const TRACKING_FROM: f64 = 2.0;

/// The closed loop in the heading/speed formulas `H` (see [`run_with`]). The per-step loop
/// allocates nothing (the log and the admissibility record are reserved once).
fn run_loop<H: HeadingFormulas, O: AxisObserver>(
    setup: &RunSetup<'_>,
    mut log: Option<&mut Vec<Sample>>,
) -> Result<RunSummary, SimError> {
    let s = setup.s;
    let steps = s.steps();
    let (h, h_iv) = (s.h.to_f64(), from_rational(&s.h));
    let mut noise = noise_sequence(s, setup.r);
    if let Some(l) = log.as_deref_mut() {
        l.clear();
        l.reserve(steps + 1);
    }
    let mut adm = Admissibility::new(steps);
    let mut grid = vec![[0.0f64; 6]; 2 * s.substeps.max(1) + 1];
    let mut plan = setup.r.grid_plan(0.5 * h / s.substeps.max(1) as f64);
    let mut st = LoopState::<O>::new::<H>(setup)?;
    let mut sum = new_summary(setup);
    // Admissibility: σ(0) in its box, then (22)–(25) on windows as the samples accumulate.
    if start_outside_box(s, setup.r, &plan) {
        sum.inadmissible = Some("σ(0) outside the initial box".into());
        if setup.opts.stop_when_inadmissible {
            sum.stopped_at = Some(0.0);
            return Ok(sum);
        }
    }
    let (mut sq, mut samples) = (0.0, 0usize);
    // First sample at t ≥ TRACKING_FROM, by index (k·h in binary64 may fall just below).
    let settled_from = (TRACKING_FROM / h).round() as usize;
    for k in 0..=steps {
        let t = k as f64 * h;
        // The realization at t (`r.slip(t)` to ~1e−13) and on the coming period's RK4 grid;
        // speed-proportional slip is set now and steered once the period's input is known.
        let mut slip = setup.r.sample_with_grid(t, &mut plan, &mut grid);
        plan.start_sample(&mut slip);
        let sc0 = st.x[3].sin_cos();
        let at = check_sample::<H, O>(setup, &st, t, &slip, sc0);
        tally_sample(&mut sum, (t, k >= settled_from), &at, setup.opts.tolerance);
        sq += at.err * at.err;
        let eta = noise.next_sample();
        samples = k + 1;
        let (out, estimate) = st.control::<H>(setup, &at.rf, at.th_v);
        plan.steer(&mut slip, &mut grid, st.x[2], out.u[0]);
        if record_admissibility(
            setup,
            &mut adm,
            &mut sum,
            (slip, st.x[2], eta),
            (t, k == steps),
        ) {
            break;
        }
        sum.saturations += usize::from(out.saturated);
        peak_wheel_speed(&mut sum.peak_wheel_speed, s.geometry, st.x[2], out.u[1]);
        let lb = delta_bounds::<H, O>(setup, &st, at.th_v, &out, h_iv);
        if let Some(l) = log.as_deref_mut() {
            l.push(log_row(&st, &at, (t, &out, estimate, &lb, eta)));
        }
        if k == steps {
            sum.end_widths = std::array::from_fn(|i| st.hi[i] - st.lo[i]);
            break;
        }
        let period = Period {
            t,
            h,
            h_iv,
            eta,
            grid: &grid,
            sc0,
        };
        let empty = advance::<H, O>(setup, &mut st, &period, &out, &lb)?;
        sum.inconsistent += usize::from(empty);
    }
    sum.rms_error = (sq / samples.max(1) as f64).sqrt();
    if sum.inadmissible.is_none() {
        sum.coverage = bound_coverage(&s.bounds, &adm.slips, &adm.speeds, &adm.etas);
    }
    Ok(sum)
}

/// Raises `peak` to the wheel speeds (2)–(3) of `g` at the body velocities (v, w), in
/// absolute value.
fn peak_wheel_speed(peak: &mut [f64; 2], g: WheelGeometry, v: f64, w: f64) {
    let (right, left) = g.wheel_speeds(v, w);
    peak[0] = peak[0].max(right.abs());
    peak[1] = peak[1].max(left.abs());
}

/// What the loop sees of the truth at a sample.
struct AtSample {
    vel: [f64; 2],
    th_v: (Interval, Interval),
    check: SampleCheck,
    rf: FlatReference,
    /// Tracking error ‖(x, y) − (x_d, y_d)‖.
    err: f64,
    /// Per-axis tracking error [|x − x_d|, |y − y_d|].
    axis_err: [f64; 2],
}

/// The truth's flat velocity, the θ/v enclosures reported, their containment and the tracking
/// error at t_k.
fn check_sample<H: HeadingFormulas, O: AxisObserver>(
    setup: &RunSetup<'_>,
    st: &LoopState<O>,
    t: f64,
    slip: &SlipDisturbance,
    sc0: (f64, f64),
) -> AtSample {
    let s = setup.s;
    let vel = flat_velocity_values(&st.x, &slip.values(), sc0.0, sc0.1);
    let th_v = H::at_sample(&st.hs, st.velocity_box());
    let check = containment(st, (vel, slip.v_t), th_v, (setup.opts.tolerance, &s.bounds));
    let rf = flat_ref(setup.reference, t, s.horizon);
    let axis_err = [(st.x[0] - rf.x[0]).abs(), (st.x[1] - rf.y[0]).abs()];
    let err = (axis_err[0].powi(2) + axis_err[1].powi(2)).sqrt();
    AtSample {
        vel,
        th_v,
        check,
        rf,
        err,
        axis_err,
    }
}

/// The log row of a sample from what the loop saw and did at t_k.
fn log_row<O: AxisObserver>(
    st: &LoopState<O>,
    at: &AtSample,
    (t, out, estimate, lb, eta): (f64, &ControlOutput, [f64; 5], &LumpedBounds, [f64; 2]),
) -> Sample {
    let logged = Logged {
        t,
        vel: at.vel,
        rf: &at.rf,
        th_v: at.th_v,
        out,
        estimate,
        lb,
        check: at.check,
        eta,
    };
    sample_row(st, &logged)
}

/// Records the sample's realization for the windowed admissibility check; `true` when the run
/// is to stop (inadmissible, and the options say so).
fn record_admissibility(
    setup: &RunSetup<'_>,
    adm: &mut Admissibility,
    sum: &mut RunSummary,
    (slip, v, eta): (SlipDisturbance, f64, [f64; 2]),
    (t, last): (f64, bool),
) -> bool {
    if sum.inadmissible.is_some() {
        return false;
    }
    if let Some(verdict) = adm.record(slip, v, eta, last, setup.s) {
        (sum.inadmissible, sum.violation) = verdict;
        if sum.inadmissible.is_some() && setup.opts.stop_when_inadmissible {
            sum.stopped_at = Some(t);
            return true;
        }
    }
    false
}

/// The noise sequence of a run, inside the inward-rounded noise box.
fn noise_sequence(s: &Scenario, r: &Realization) -> NoiseSequence {
    let b = &s.bounds;
    let eta_lo = [
        from_rational(b.eta_lower(0)).sup(),
        from_rational(b.eta_lower(1)).sup(),
    ];
    let eta_hi = [
        from_rational(b.eta_upper(0)).inf(),
        from_rational(b.eta_upper(1)).inf(),
    ];
    NoiseSequence::new(r, eta_lo, eta_hi)
}

/// The containment of the truth at a sample: σ margin, θ and v contained within `tol`, and
/// whether the θ and v enclosures are informative (an enclosure of every heading cannot be
/// left, so its containment is no evidence and is reported apart).
fn containment<O: AxisObserver>(
    st: &LoopState<O>,
    (vel, v_t): ([f64; 2], f64),
    (theta_iv, v_iv): (Interval, Interval),
    (tol, b): (f64, &UncertaintyBounds),
) -> SampleCheck {
    let truth_sigma = [st.x[0], vel[0], st.x[1], vel[1]];
    let margin = st.margin(&truth_sigma);
    // The tolerance absorbs the truth integrator's own rounding, which is relative to the
    // magnitude (a run whose speed grows to 10⁵ m/s drifts by more than 1e−9 absolute).
    let widen = |i: Interval, x: f64| {
        let t = tol * (1.0 + x.abs());
        iv(i.inf() - t, i.sup() + t)
    };
    let ground = (st.x[2] + v_t, v_iv * b.intervals().forward_factor);
    let theta_v_ok = heading_contains(widen(theta_iv, st.x[3]), st.x[3])
        && widen(v_iv, st.x[2]).contains(st.x[2])
        && widen(ground.1, ground.0).contains(ground.0);
    SampleCheck {
        margin,
        theta_v_ok,
        ground,
        theta_informative: heading_informative(theta_iv),
        speed_informative: !v_iv.is_empty() && v_iv.inf().is_finite() && v_iv.sup().is_finite(),
    }
}

/// A heading enclosure excludes some angle: it is not empty and narrower than 2π (its width
/// rounded up, so an arc of exactly 2π is uninformative).
pub(crate) fn heading_informative(theta: Interval) -> bool {
    !theta.is_empty() && (theta.sup() - theta.inf()) < std::f64::consts::TAU
}

/// The Δ enclosure over the coming period (erratum E7).
fn delta_bounds<H: HeadingFormulas, O: AxisObserver>(
    setup: &RunSetup<'_>,
    st: &LoopState<O>,
    th_v: (Interval, Interval),
    out: &ControlOutput,
    h_iv: Interval,
) -> LumpedBounds {
    let b = &setup.s.bounds;
    let (th_d, v_d) = H::over_period(&st.hs, th_v, out.u, h_iv, b);
    if setup.opts.arithmetic == Arithmetic::Nearest {
        lumped_nearest(th_d, v_d, out.u, out.v_cmd, b)
    } else {
        lumped_uncertainty(th_d, v_d, out.u, out.v_cmd, b)
    }
}

/// One sample period of the truth: t_k, h (and its enclosure), the noise η_k, the realization on the RK4 grid and
/// (sin θ, cos θ) at t_k.
struct Period<'a> {
    t: f64,
    h: f64,
    h_iv: Interval,
    eta: [f64; 2],
    grid: &'a [[f64; 6]],
    sc0: (f64, f64),
}

/// From t_k to t_k + h: observer step on y_k = x_k + η_k, the controller's estimate, the
/// heading/speed enclosure, the truth, FBTC's nominal model. Returns whether a heading/speed
/// intersection was empty (assumptions contradicted).
fn advance<H: HeadingFormulas, O: AxisObserver>(
    setup: &RunSetup<'_>,
    st: &mut LoopState<O>,
    p: &Period<'_>,
    out: &ControlOutput,
    lb: &LumpedBounds,
) -> Result<bool, SimError> {
    let s = setup.s;
    let y = [st.x[0] + p.eta[0], st.x[1] + p.eta[1]];
    st.observers.step(y, out.v_cmd, [lb.delta_x, lb.delta_y])?;
    st.est.advance(s, y, out, p.h);
    st.observers.bounds(&mut st.lo, &mut st.hi);
    if !st
        .observers
        .period_bounds(&mut st.period_lo, &mut st.period_hi)
    {
        st.period_lo = [f64::NAN; 4];
        st.period_hi = [f64::NAN; 4];
    }
    let (next, empty) = H::next(st.hs, out.u, p.h_iv, st.velocity_box(), &s.bounds);
    st.hs = next;
    st.x = truth_step(&st.x, out.u, p.h, p.grid, p.sc0);
    if setup.controller == ControllerKind::Fbtc {
        // Nominal model (8) without slip: FBTC's internal state (E10).
        st.x_nom = rk4_step(&st.x_nom, out.u, p.t, p.h, |_| SlipDisturbance::ZERO);
    }
    Ok(empty)
}

//! The causal bound map of the tube (`proofs/tube.md`): the constants of one scenario at one
//! scale ([`Model`]) and the one-period map F from the bounds at t_k to the bounds at t_{k+1}
//! ([`Model::step`]). Every bound is an upper end of an outward-rounded interval expression of
//! nonnegative upper bounds, so each is ≥ the exact expression it stands for.

use super::kernel::{apply4, dot4, row_apply4, Channel, Convolution, I4, OUTPUTS, V4};
use super::linear::{enclose, enclose4, exact_loop, joint_matrix};
use super::{Inequality, TubeError, TubeFailure, TubeSettings};
use crate::exact::Rational;
use crate::interval::{atan2_box, from_rational, point, Heading, Interval};
use crate::reference::{Bernstein, Reference};
use crate::robot::{UncertaintyBounds, V_MIN};
use crate::sim::Scenario;

/// The candidate tube at one grid time t_k: upper bounds of every quantity the argument
/// carries (`proofs/tube.md` §2). Unknown fields are refused (a witness states these bounds
/// and nothing else).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TubeState {
    /// Per axis [x, y], upper bounds of |σ − σ_d| and |σ̇ − σ̇_d| (m, m/s).
    pub e: [[f64; 2]; 2],
    /// Per axis, upper bounds of the point estimator's error |x̂ − σ| (position, velocity).
    pub eps: [[f64; 2]; 2],
    /// Per axis, an upper bound of |K·(e + λ₀ε)| (m/s²): the feedback's nominal part, with
    /// λ₀ = [`TubeSettings::clamp_nominal`] (§6.1).
    pub kq: [f64; 2],
    /// Upper bound of |θ − θ̂_f| (modulo 2π) for the heading filter θ̂_f (rad).
    pub psi: f64,
    /// [v̲, v̄]: the wheel speed v lies in it (m/s).
    pub v: [f64; 2],
    /// Upper bound of the width of the loop's speed enclosure (m/s).
    pub v_width: f64,
    /// Upper bound of |θ̂_f| (rad, for the filter's rounding allowance).
    pub theta_hat: f64,
    /// A_k: while A_k < W (the scenario's `heading_estimate_width`), an upper bound of the
    /// width of the loop's heading enclosure Θ_k; A_k ≥ W claims nothing (rad, §6.7).
    pub theta_width: f64,
}

/// What one period contributed to the lumped Δ (upper bounds, max over the axes), by source.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct DeltaParts {
    /// Rotation and speed-ratio error (B·B̂⁻¹ − I)·v_cmd and the command's rounding.
    pub rotation: f64,
    /// Slip (γ₁ … γ₅ terms).
    pub slip: f64,
    /// Disturbance (v·d_θ and ḋ_x, ḋ_y).
    pub disturbance: f64,
}

/// The reference at one grid time: outward enclosures of σ_d, σ̇_d, σ̈_d per axis and an upper
/// bound of the controller's float reference error combination.
#[derive(Clone, Copy, Debug)]
struct RefAt {
    pos: [Interval; 2],
    vel: [Interval; 2],
    acc: [Interval; 2],
    err: [f64; 2],
}

/// Upper bounds of the uncertainty bounds used (magnitudes).
struct Unc {
    g: [f64; 6],
    d_xy: f64,
    d_theta: f64,
    dd: [f64; 2],
    eta: [f64; 2],
    beta: f64,
    speed_gain: f64,
    one_minus_g1: f64,
}

/// The constants of the bound map of one scenario at one scale.
pub(crate) struct Model {
    /// Per axis, K = [K₁, K₂].
    k: [[f64; 2]; 2],
    /// Per axis, the enclosure of the exact joint matrix A = [[M, −λ₀ΓK], [R, P]] (§3).
    a: [I4; 2],
    /// Per axis, the channel directions (enclosures of the exact vectors), in [`Ch`] order.
    dirs: [[V4; CHANNELS]; 2],
    /// Per axis, the output rows: e₁, e₂, ε₁, ε₂, K·(e + λ₀ε).
    outputs: [[V4; OUTPUTS]; 2],
    unc: Unc,
    jerk: [f64; 2],
    refs: Vec<RefAt>,
    /// Per grid time and axis, upper bounds of |c_o·(A^k z_0 + b_k)| per output over the
    /// initial box: the free response and the response b to the known input R·σ_d(t_j)
    /// (b_{k+1} = A b_k + (0, R σ_d(t_k)), b_0 = 0).
    known: Vec<[[f64; OUTPUTS]; 2]>,
    h: Interval,
    h_f: f64,
    h_err: f64,
    k_h: f64,
    /// The loop's heading switch W (`Scenario::heading_estimate_width`, rad).
    switch_width: f64,
    /// Upper bound of the width of the rate interval u₂ + [−γ₃, γ₃] + [d̲₃, d̄₃] less its
    /// point u₂: wid [−γ₃, γ₃] + wid [d̲₃, d̄₃] of the loop's interval constants (rad/s).
    width_rate: f64,
    /// A_0: an upper bound of the width of the loop's Θ_0 (rad, §5).
    theta0_width: f64,
    /// An upper bound of the magnitude of Θ_0's endpoints (rad, for A4, §6.7).
    theta0_mag: f64,
    settings: TubeSettings,
}

/// A bound of |ψ| that holds trivially (ψ is taken in (−π, π]; the upper end of the enclosure
/// of π): the filter's bound once its analysis failed at a time the loop provably used the
/// centre.
fn psi_trivial() -> f64 {
    Interval::PI.sup()
}

/// Lags of the convolved kernels (the rest is the certified tail).
const LAGS: usize = 2500;

/// The channels of the joint recursion (§3), in push order.
#[derive(Clone, Copy)]
enum Ch {
    /// (Γ, 0): the clamp's residual −K(λ − λ₀)ε and the command's float error r.
    Clamp,
    /// (0, 1, 0, −1): the lumped Δ's velocity part, bound h̄·Δ̄.
    DeltaVel,
    /// (1, 0, −1, 0): the lumped Δ's position part, bound h̄²/2·Δ̄.
    DeltaPos,
    /// (0, 1, 0, 0) and (1, 0, 0, 0): the reference's σ̈_d variation over the period (e only).
    JerkVel,
    JerkPos,
    /// (0, Q_m l): the measurement noise.
    Noise,
    /// (0, Q_m e₂ − Γ): the estimator's RK4 against the exact hold, times v_cmd.
    Command,
    /// (0, 0, 1, 0) and (0, 0, 0, 1): the estimator's float rounding.
    RoundPos,
    RoundVel,
}

const CHANNELS: usize = 9;

impl Ch {
    fn kind(self) -> Channel {
        match self {
            Ch::Clamp | Ch::DeltaVel => Channel::Convolved,
            _ => Channel::Crude,
        }
    }
}

const ALL: [Ch; CHANNELS] = [
    Ch::Clamp,
    Ch::DeltaVel,
    Ch::DeltaPos,
    Ch::JerkVel,
    Ch::JerkPos,
    Ch::Noise,
    Ch::Command,
    Ch::RoundPos,
    Ch::RoundVel,
];

/// The forced part of the joint recursion per axis (its convolution and history).
pub(crate) struct Forced {
    joint: [Convolution; 2],
}

fn up(x: Interval) -> f64 {
    x.sup()
}

fn p(x: f64) -> Interval {
    point(x)
}

/// Upper bound of √(a² + b²) for nonnegative bounds.
fn norm(a: f64, b: f64) -> f64 {
    up((p(a).sqr() + p(b).sqr()).sqrt())
}

/// Interval de Casteljau evaluation of a Bernstein polynomial over the times `t` (an
/// enclosure of p(t) for every t in `t` ∩ [t₀, t_f]).
fn eval_bernstein(b: &Bernstein, t: Interval) -> Interval {
    let t0 = from_rational(b.t0());
    let span = from_rational(&b.span());
    let s = (t - t0) / span;
    let one_minus = p(1.0) - s;
    let mut c: Vec<Interval> = b.coeffs().iter().map(from_rational).collect();
    for r in (1..c.len()).rev() {
        for i in 0..r {
            c[i] = one_minus * c[i] + s * c[i + 1];
        }
    }
    c[0]
}

/// Upper bound of sup |p| over [t₀, t_f] (Bernstein hull).
fn hull_mag(b: &Bernstein) -> f64 {
    let (lo, hi) = b.hull();
    from_rational(lo).mag().max(from_rational(hi).mag())
}

/// Upper bound of wid([−γ₃, γ₃] + [d̲₃, d̄₃]) for the loop's interval constants of `b`.
fn rate_width(b: &UncertaintyBounds) -> f64 {
    let iv = b.intervals();
    let w = |x: Interval| p(x.sup()) - p(x.inf());
    up(w(iv.gamma_sym[2]) + w(iv.d[2]))
}

/// A_0 (`proofs/tube.md` §5): an upper bound of the width of the heading enclosure Θ_0 every
/// certified-mode run of `s` with bounds `bounds` starts from. Θ_0 is computed by the loop's
/// own start ([`crate::sim::certified_start_heading`]); it depends on the scenario, not on the
/// realization.
pub(crate) fn start_heading_width(
    s: &Scenario,
    bounds: &UncertaintyBounds,
) -> Result<f64, TubeError> {
    start_heading(s, bounds).map(|(width, _)| width)
}

/// The loop's Θ_0 (see [`start_heading_width`]): its width and the magnitude of its
/// endpoints, both rounded upward.
fn start_heading(s: &Scenario, bounds: &UncertaintyBounds) -> Result<(f64, f64), TubeError> {
    let mut loop_scenario = s.clone();
    loop_scenario.bounds = bounds.clone();
    let theta0 = crate::sim::certified_start_heading(&loop_scenario)
        .map_err(|e| TubeError::Unsupported(format!("the loop's start: {e}")))?;
    let width = up(p(theta0.sup()) - p(theta0.inf()));
    if theta0.is_empty() || !width.is_finite() {
        return Err(TubeError::Unsupported(format!(
            "the loop's initial heading enclosure {theta0:?} has no finite width"
        )));
    }
    Ok((width, theta0.mag()))
}

fn unc(b: &UncertaintyBounds) -> Unc {
    let iv = b.intervals();
    Unc {
        g: std::array::from_fn(|i| iv.gamma[i].sup()),
        d_xy: norm(iv.d[0].mag(), iv.d[1].mag()),
        d_theta: iv.d[2].mag(),
        dd: [iv.d[3].mag(), iv.d[4].mag()],
        eta: [iv.eta[0].mag(), iv.eta[1].mag()],
        beta: iv.slip_angle.sup(),
        speed_gain: iv.speed_gain.sup(),
        one_minus_g1: (p(1.0) - iv.gamma[0]).inf(),
    }
}

impl Model {
    /// The model of `s` with bounds `bounds` (already scaled) against `reference`.
    pub(crate) fn new(
        s: &Scenario,
        bounds: &UncertaintyBounds,
        reference: &Reference,
        settings: &TubeSettings,
    ) -> Result<Self, TubeError> {
        // A1: v(0) = x0[2]. Checked here, where the certifier and both checkers build the map,
        // so a pinned scenario text that does not know its speed cannot pass the checker.
        if !s.v_known {
            return Err(TubeError::Unsupported(
                "the speed must be known (v_known)".into(),
            ));
        }
        let k = [[s.gains.x.k1, s.gains.x.k2], [s.gains.y.k1, s.gains.y.k2]];
        let bad = || TubeError::Unsupported("non-finite gain or clamp factor".into());
        let lambda0 = settings.clamp_nominal;
        let ex = [
            exact_loop(&s.h, k[0], s.estimator_l).ok_or_else(bad)?,
            exact_loop(&s.h, k[1], s.estimator_l).ok_or_else(bad)?,
        ];
        let a = [
            enclose4(&joint_matrix(&ex[0], k[0], lambda0).ok_or_else(bad)?),
            enclose4(&joint_matrix(&ex[1], k[1], lambda0).ok_or_else(bad)?),
        ];
        let (jx, jy) = reference.derivative(3).ok_or(TubeError::Unsupported(
            "reference without a third derivative".into(),
        ))?;
        let h = from_rational(&s.h);
        let h_f = s.h.to_f64();
        let refs = reference_grid(s, reference, k)?;
        let dirs = std::array::from_fn(|i| {
            let e = &ex[i];
            let g = [from_rational(&e.gamma[0]), from_rational(&e.gamma[1])];
            let ly = [from_rational(&e.ly[0]), from_rational(&e.ly[1])];
            let lv = [from_rational(&e.lv[0]), from_rational(&e.lv[1])];
            let (o, one) = (p(0.0), p(1.0));
            ALL.map(|c| match c {
                Ch::Clamp => [g[0], g[1], o, o],
                Ch::DeltaVel => [o, one, o, -one],
                Ch::DeltaPos => [one, o, -one, o],
                Ch::JerkVel => [o, one, o, o],
                Ch::JerkPos => [one, o, o, o],
                Ch::Noise => [o, o, ly[0], ly[1]],
                Ch::Command => [o, o, lv[0], lv[1]],
                Ch::RoundPos => [o, o, one, o],
                Ch::RoundVel => [o, o, o, one],
            })
        });
        let outputs = std::array::from_fn(|i| output_rows(k[i], lambda0));
        let r_est = [enclose(&ex[0].r), enclose(&ex[1].r)];
        let known = known_responses(s, &a, &outputs, &r_est, &refs);
        let theta0 = start_heading(s, bounds)?;
        Ok(Model {
            k,
            a,
            dirs,
            outputs,
            unc: unc(bounds),
            jerk: [hull_mag(jx), hull_mag(jy)],
            refs,
            known,
            h,
            h_f,
            h_err: (h - p(h_f)).mag(),
            k_h: s.heading_gain,
            switch_width: s.heading_estimate_width,
            width_rate: rate_width(bounds),
            theta0_width: theta0.0,
            theta0_mag: theta0.1,
            settings: settings.clone(),
        })
    }

    /// A fresh (empty) forced part: the kernels of the joint recursion per axis.
    pub(crate) fn forced(&self) -> Result<Forced, TubeError> {
        let conv = |i: usize| {
            let channels: Vec<(V4, Channel)> = ALL
                .iter()
                .map(|c| (self.dirs[i][*c as usize], c.kind()))
                .collect();
            Convolution::new(&self.a[i], &channels, &self.outputs[i], LAGS).ok_or_else(|| {
                TubeError::Unsupported("the joint recursion's tail is not certified".into())
            })
        };
        Ok(Forced {
            joint: [conv(0)?, conv(1)?],
        })
    }

    /// The loop's binary64 sample period.
    pub(crate) fn h_f(&self) -> f64 {
        self.h_f
    }

    /// Number of grid times (steps + 1).
    pub(crate) fn samples(&self) -> usize {
        self.refs.len()
    }

    /// Upper bound of |σ_i − σ_d,i| at a state (per axis, position component of |T|·z).
    pub(crate) fn rho(&self, st: &TubeState) -> [f64; 2] {
        [st.e[0][0], st.e[1][0]]
    }

    /// The bounds at t = 0 for every σ(0) in the scenario's initial box (`proofs/tube.md` §5).
    pub(crate) fn initial(
        &self,
        s: &Scenario,
        bounds: &UncertaintyBounds,
    ) -> Result<TubeState, TubeFailure> {
        let centre = box_centres(s);
        let k0 = &self.known[0];
        let e = k0.map(|o| [o[0], o[1]]);
        let eps = k0.map(|o| [o[2], o[3]]);
        let kq = k0.map(|o| o[4]);
        // θ(0) ≡ arg(σ̇(0) − d) + slip angle; θ̂_f(0) = atan2 of the box centre (the loop's).
        let iv = bounds.intervals();
        let vel = |a: usize| {
            from_rational(&s.sigma0[a].lower[1]).convex_hull(from_rational(&s.sigma0[a].upper[1]))
        };
        let fail = |excess: f64| TubeFailure {
            inequality: Inequality::InitialHeading,
            t: 0.0,
            axis: None,
            excess,
        };
        let th0 = centre[1][1].atan2(centre[0][1]);
        let psi = match atan2_box(vel(0) - iv.d[0], vel(1) - iv.d[1]) {
            Heading::Arc(a) => (a + iv.slip_angle - p(th0)).mag(),
            _ => f64::INFINITY,
        };
        // The filter's bound is needed at t = 0 only when the loop may use the filter there.
        let psi = if psi < std::f64::consts::PI {
            psi
        } else if self.centre_certain(self.theta0_width) {
            psi_trivial()
        } else {
            return Err(fail(psi - std::f64::consts::PI));
        };
        let v0 = s.x0[2];
        Ok(TubeState {
            e,
            eps,
            kq,
            psi,
            v: [v0, v0],
            v_width: 0.0,
            theta_hat: th0.abs(),
            theta_width: self.theta0_width,
        })
    }

    /// Does A < W prove that the loop takes the heading enclosure's centre? (A ≥ the exact
    /// width, so the loop's binary64 width, rounded monotonically, is ≤ A < W.)
    fn centre_certain(&self, theta_width: f64) -> bool {
        theta_width < self.switch_width
    }

    /// Upper bound of |θ_k − θ̂_k| (modulo 2π) at a candidate state (§2): A_k/2 + the
    /// midpoint's rounding when A_k < W (the loop takes the centre), otherwise
    /// max(W/2 + rounding, ψ̄_k) (either branch). Nondecreasing in A_k and ψ̄_k.
    fn heading_error(&self, st: &TubeState) -> f64 {
        let c = p(self.settings.centre_rounding);
        if self.centre_certain(st.theta_width) {
            up(p(0.5) * p(st.theta_width) + c)
        } else {
            up(p(0.5) * p(self.switch_width) + c).max(st.psi)
        }
    }

    /// §6.7: A_{k+1} from A_k. While the bound a = A_k + h·(width_rate) + allowance of the
    /// propagated enclosure stays below 2π (lower end), the intersection does not widen it;
    /// otherwise A_{k+1} = max(a, W) (no claim).
    fn width_next(&self, st: &TubeState, per: &Period) -> f64 {
        let allowance =
            p(self.settings.heading_width_rounding) * (p(1.0) + self.h * p(per.theta_rate));
        let a = up(p(st.theta_width) + self.h * p(self.width_rate) + allowance);
        if a < Interval::TAU.inf() {
            a
        } else {
            a.max(self.switch_width)
        }
    }
}

/// The binary64 centres of the σ(0) boxes (the point estimator's start), per axis.
fn box_centres(s: &Scenario) -> [[f64; 2]; 2] {
    std::array::from_fn(|a| {
        let c = s.sigma0[a].center();
        [c[0].to_f64(), c[1].to_f64()]
    })
}

/// The output rows of one axis with gains `k` (§4): e₁, e₂, ε₁, ε₂ and K·(e + λ₀ε).
fn output_rows(k: [f64; 2], lambda0: f64) -> [V4; OUTPUTS] {
    let (o, one) = (p(0.0), p(1.0));
    let (k1, k2, l0) = (p(k[0]), p(k[1]), p(lambda0));
    [
        [one, o, o, o],
        [o, one, o, o],
        [o, o, one, o],
        [o, o, o, one],
        [k1, k2, l0 * k1, l0 * k2],
    ]
}

/// Per grid time and axis, upper bounds of |c_o·(A^k z_0 + b_k)| (see `Model::known`).
/// z_0 = (σ(0) − σ_d(0), x̂(0) − σ(0)) with σ(0) = c + s, c the box centre and |s| ≤ r its
/// half-widths: c_o·A^k z_0 = y·z_c + (y₁ − y₃, y₂ − y₄)·s with y = c_o·A^k (interval rows,
/// iterated) and z_c = (c − σ_d(0), x̂(0) − c), so the σ(0)-correlation of e(0) and ε(0) is
/// kept. The rows and b are interval recursions: each step encloses the exact one.
fn known_responses(
    s: &Scenario,
    a: &[I4; 2],
    outputs: &[[V4; OUTPUTS]; 2],
    r_est: &[super::linear::I2; 2],
    refs: &[RefAt],
) -> Vec<[[f64; OUTPUTS]; 2]> {
    let centre = box_centres(s);
    let z_c: [V4; 2] = std::array::from_fn(|i| {
        let b = &s.sigma0[i];
        let c = b.center();
        let (c0, c1) = (from_rational(&c[0]), from_rational(&c[1]));
        [
            c0 - refs[0].pos[i],
            c1 - refs[0].vel[i],
            p(centre[i][0]) - c0,
            p(centre[i][1]) - c1,
        ]
    });
    let half: [[f64; 2]; 2] = std::array::from_fn(|i| {
        let b = &s.sigma0[i];
        std::array::from_fn(|j| {
            ((from_rational(&b.upper[j]) - from_rational(&b.lower[j])) / p(2.0)).sup()
        })
    });
    let mut rows = *outputs;
    let mut bias: [V4; 2] = [[p(0.0); 4]; 2];
    let mut out = Vec::with_capacity(refs.len());
    for rf in refs {
        out.push(std::array::from_fn(|i| {
            std::array::from_fn(|o| {
                let y = &rows[i][o];
                let spread =
                    p((y[0] - y[2]).mag()) * p(half[i][0]) + p((y[1] - y[3]).mag()) * p(half[i][1]);
                (p(dot4(y, &z_c[i]).mag()) + spread + p(dot4(&outputs[i][o], &bias[i]).mag())).sup()
            })
        }));
        for i in 0..2 {
            rows[i] = rows[i].map(|y| row_apply4(&y, &a[i]));
            let sd = [rf.pos[i], rf.vel[i]];
            let r = &r_est[i];
            let mut b = apply4(&a[i], &bias[i]);
            b[2] = b[2] + r[0][0] * sd[0] + r[0][1] * sd[1];
            b[3] = b[3] + r[1][0] * sd[0] + r[1][1] * sd[1];
            bias[i] = b;
        }
    }
    out
}

/// The reference enclosures on the grid and the controller's float reference error there.
fn reference_grid(s: &Scenario, r: &Reference, k: [[f64; 2]; 2]) -> Result<Vec<RefAt>, TubeError> {
    let steps = s.steps();
    let tf = r.tf().to_f64();
    if r.t0() != &Rational::new() || s.horizon > tf {
        return Err(TubeError::Unsupported(
            "the reference must span [0, horizon]".into(),
        ));
    }
    // A5 on the grid: t_N = N·h (N = round(horizon/h), the loop's count) must not pass the
    // horizon (≤ t_f), or the last period runs where J̄ (a hull over [t₀, t_f]) bounds no
    // jerk and the loop's reference is clamped to the horizon (third review).
    let t_last = Rational::from(&s.h * steps as u32);
    if Rational::from_f64(s.horizon).is_none_or(|hz| t_last > hz) {
        return Err(TubeError::Unsupported(format!(
            "the last grid time N·h = {t_last} s (N = {steps}) is past the horizon {} s: \
             the sample period must divide the horizon or the grid end below it",
            s.horizon
        )));
    }
    let polys: Vec<(&Bernstein, &Bernstein)> = (0..3)
        .map(|o| r.derivative(o).expect("orders 0..3 exist"))
        .collect();
    let h_f = s.h.to_f64();
    let mut out = Vec::with_capacity(steps + 1);
    for kk in 0..=steps {
        let t_exact = from_rational(&Rational::from(&s.h * kk as u32));
        let t_float = (kk as f64 * h_f).clamp(0.0, s.horizon);
        let t = t_exact.convex_hull(p(t_float));
        let enc = |o: usize, axis: usize| {
            let (px, py) = polys[o];
            eval_bernstein(if axis == 0 { px } else { py }, t)
        };
        let fl = r.sample(t_float);
        let fl_vals = [[fl.x, fl.dx, fl.ddx], [fl.y, fl.dy, fl.ddy]];
        let pos = [enc(0, 0), enc(0, 1)];
        let vel = [enc(1, 0), enc(1, 1)];
        let acc = [enc(2, 0), enc(2, 1)];
        let err = std::array::from_fn(|a| {
            let d = |x: f64, e: Interval| (p(x) - e).mag();
            up(p(d(fl_vals[a][2], acc[a]))
                + p(k[a][1]) * p(d(fl_vals[a][1], vel[a]))
                + p(k[a][0]) * p(d(fl_vals[a][0], pos[a])))
        });
        out.push(RefAt { pos, vel, acc, err });
    }
    Ok(out)
}

/// What one period [t_k, t_{k+1}] of the map used besides the state: the lumped Δ bound by
/// source and the command bound (for the report and `gtrack tube --trace`).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct PeriodReport {
    /// The Δ bound's parts (m/s², max over the axes).
    pub delta: DeltaParts,
    /// Δ̄ per axis [x, y]: the bound of |Δ_i| over the period that drives the recursion
    /// (m/s², the parts summed upward).
    pub delta_bound: [f64; 2],
    /// U ≥ ‖v_cmd‖ (m/s², §6.1).
    pub command: f64,
}

/// The intermediate bounds of one period (for the step and the report).
pub(crate) struct PeriodBounds {
    pub next: TubeState,
    pub report: PeriodReport,
}

/// The command of period k: per axis |w_i| ≤ wbar, |v_cmd,i − w_i| ≤ rbar; U ≥ ‖diag(1, v̂)u‖.
struct Command {
    wbar: [f64; 2],
    rbar: [f64; 2],
    big_u: f64,
}

/// The bounds over the period [t_k, t_{k+1}] (§6.2–§6.3).
struct Period {
    per_lo: f64,
    per_hi: f64,
    u2: f64,
    omega: f64,
    theta_rate: f64,
    parts: DeltaParts,
    delta: [f64; 2],
}

impl Model {
    /// §6.1: the feedback's magnitude and the command's allowance from T_k.
    fn command(&self, k: usize, st: &TubeState) -> Command {
        let cfg = &self.settings;
        let r = &self.refs[k];
        let (e, eps) = (&st.e, &st.eps);
        let mut wbar = [0.0; 2];
        let mut rbar = [0.0; 2];
        for i in 0..2 {
            let kk = self.k[i];
            let ehat = [up(p(e[i][0]) + p(eps[i][0])), up(p(e[i][1]) + p(eps[i][1]))];
            wbar[i] = up(p(r.acc[i].mag()) + p(st.kq[i]) + p(self.clamp_residual(i, st)));
            let size = p(1.0)
                + p(r.acc[i].mag())
                + p(kk[0]) * (p(2.0 * r.pos[i].mag()) + p(ehat[0]))
                + p(kk[1]) * (p(2.0 * r.vel[i].mag()) + p(ehat[1]));
            rbar[i] = up(p(r.err[i]) + p(cfg.command_rounding) * size);
        }
        let vcmd = norm(up(p(wbar[0]) + p(rbar[0])), up(p(wbar[1]) + p(rbar[1])));
        let big_u = up(p(vcmd) / (p(1.0) - p(2.0 * cfg.command_rounding)));
        Command { wbar, rbar, big_u }
    }

    /// §6.1: an upper bound of the clamp's residual |K·(λ − λ₀)ε| (λ_j ∈ [0, 1] per
    /// component): max(λ₀, 1 − λ₀)·(|K₁|ε̄₁ + |K₂|ε̄₂).
    fn clamp_residual(&self, i: usize, st: &TubeState) -> f64 {
        let l0 = p(self.settings.clamp_nominal);
        let m = (p(1.0) - l0).sup().max(l0.sup());
        let kk = self.k[i];
        up(p(m) * (p(kk[0].abs()) * p(st.eps[i][0]) + p(kk[1].abs()) * p(st.eps[i][1])))
    }

    /// §6.2–§6.3: speed over the period (v > 0, no saturation) and the Δ bound by source.
    fn period(&self, k: usize, st: &TubeState, c: &Command) -> Result<Period, TubeFailure> {
        let cfg = &self.settings;
        let u = &self.unc;
        let fail = |inequality, excess| TubeFailure {
            inequality,
            t: k as f64 * self.h_f,
            axis: None,
            excess,
        };
        let per_lo = (p(st.v[0]) - self.h * p(c.big_u)).inf();
        let positive = per_lo > 0.0;
        if !positive {
            return Err(fail(Inequality::SpeedPositive, -per_lo));
        }
        let vhat_lo = (p(st.v[0]) - p(st.v_width)).inf();
        let unsaturated = vhat_lo >= V_MIN;
        if !unsaturated {
            return Err(fail(Inequality::SpeedSaturation, V_MIN - vhat_lo));
        }
        let u2 = up(p(c.big_u) / p(vhat_lo));
        let per_hi = up(p(st.v[1]) + self.h * p(c.big_u));
        let omega = up(p(u.g[2]) + p(u.d_theta));
        let theta_rate = up(p(u2) + p(omega));
        let psi_used = up(p(self.heading_error(st)) + self.h * p(theta_rate));
        let rotation = up(p(psi_used.min(2.0)) * p(c.big_u)
            + (p(st.v_width) + self.h * p(c.big_u)) * p(u2)
            + p(2.0 * cfg.command_rounding) * p(c.big_u));
        let a = p(u.g[3]) + p(u.g[1]) * p(per_hi) * p(theta_rate);
        let b = p(per_hi) * p(u.g[2]) + p(u.g[0]) * p(per_hi) * p(theta_rate) + p(u.g[4]);
        let slip = up((a.sqr() + b.sqr()).sqrt());
        let dist: [f64; 2] = std::array::from_fn(|i| up(p(per_hi) * p(u.d_theta) + p(u.dd[i])));
        let delta = std::array::from_fn(|i| up(p(rotation) + p(slip) + p(dist[i])));
        Ok(Period {
            per_lo,
            per_hi,
            u2,
            omega,
            theta_rate,
            parts: DeltaParts {
                rotation,
                slip,
                disturbance: dist[0].max(dist[1]),
            },
            delta,
        })
    }

    /// §6.4–§6.5: pushes period k's channel bounds and returns |e|, |ε|, |K(e + λ₀ε)| at
    /// t_{k+1}.
    fn errors_next(
        &self,
        k: usize,
        st: &TubeState,
        c: &Command,
        per: &Period,
        forced: &mut Forced,
    ) -> ([[f64; 2]; 2], [[f64; 2]; 2], [f64; 2]) {
        let r = &self.refs[k];
        let u = &self.unc;
        let cfg = &self.settings;
        let (e, eps) = (&st.e, &st.eps);
        let hb = self.h.sup();
        let half_h2 = up(p(hb) * p(hb) / p(2.0));
        let mut e1 = [[0.0; 2]; 2];
        let mut eps1 = [[0.0; 2]; 2];
        let mut kq1 = [0.0; 2];
        for i in 0..2 {
            let sig = [
                up(p(r.pos[i].mag()) + p(e[i][0])),
                up(p(r.vel[i].mag()) + p(e[i][1])),
            ];
            let vc = up(p(c.wbar[i]) + p(c.rbar[i]));
            let size = p(1.0)
                + p(2.0) * (p(sig[0]) + p(sig[1]) + p(eps[i][0]) + p(eps[i][1]))
                + p(u.eta[i])
                + self.h * p(vc);
            let fl = up(p(cfg.estimator_rounding) * size);
            let jerk = up(p(hb) * p(self.jerk[i]));
            let bounds = ALL.map(|ch| match ch {
                Ch::Clamp => up(p(self.clamp_residual(i, st)) + p(c.rbar[i])),
                Ch::DeltaVel => up(p(hb) * p(per.delta[i])),
                Ch::DeltaPos => up(p(half_h2) * p(per.delta[i])),
                Ch::JerkVel => up(p(hb) * p(jerk)),
                Ch::JerkPos => up(p(half_h2) * p(jerk)),
                Ch::Noise => u.eta[i],
                Ch::Command => vc,
                Ch::RoundPos | Ch::RoundVel => fl,
            });
            forced.joint[i].push(&bounds);
            let f = forced.joint[i].bound();
            let kn = &self.known[k + 1][i];
            let out: [f64; OUTPUTS] = std::array::from_fn(|o| up(p(kn[o]) + p(f[o])));
            e1[i] = [out[0], out[1]];
            eps1[i] = [out[2], out[3]];
            kq1[i] = out[4];
        }
        (e1, eps1, kq1)
    }

    /// F at t_{k+1} from T_0 … T_k (`proofs/tube.md` §6); `forced` holds the channel bounds of
    /// periods 0 … k − 1 and receives period k's. `Err` names the first hypothesis of the
    /// argument the bounds fail, with its excess.
    pub(crate) fn step(
        &self,
        k: usize,
        st: &TubeState,
        forced: &mut Forced,
    ) -> Result<PeriodBounds, TubeFailure> {
        let c = self.command(k, st);
        let per = self.period(k, st, &c)?;
        let (e, eps, kq) = self.errors_next(k, st, &c, &per, forced);
        let mut next = TubeState { e, eps, kq, ..*st };
        self.speed_next(k, st, &c, &per, &mut next);
        next.theta_width = self.width_next(st, &per);
        self.heading_magnitude(k, &next)?;
        self.heading_next(k, st, &per, &mut next)?;
        Ok(PeriodBounds {
            next,
            report: PeriodReport {
                delta: per.parts,
                delta_bound: per.delta,
                command: c.big_u,
            },
        })
    }

    /// §6.2: v at t_{k+1} from the integrator v̇ = u₁ and from what σ̇ implies.
    fn speed_next(
        &self,
        k: usize,
        st: &TubeState,
        c: &Command,
        per: &Period,
        next: &mut TubeState,
    ) {
        let u = &self.unc;
        let r1 = &self.refs[k + 1];
        let edot_n = norm(next.e[0][1], next.e[1][1]);
        let vd = (r1.vel[0].sqr() + r1.vel[1].sqr()).sqrt();
        let from_vel_lo = ((p(vd.inf()) - p(edot_n) - p(u.d_xy)) / p(u.speed_gain)).inf();
        let from_vel_hi = up((p(vd.sup()) + p(edot_n) + p(u.d_xy)) / p(u.one_minus_g1));
        next.v = [per.per_lo.max(from_vel_lo), per.per_hi.min(from_vel_hi)];
        next.v_width =
            up(p(st.v_width) + p(self.settings.speed_rounding) * (p(1.0) + p(per.per_hi)));
        next.theta_hat =
            up(p(st.theta_hat) + p(self.h_f) * (p(per.u2) + p(self.k_h) * Interval::PI));
        let _ = c;
    }

    /// §6.6: the heading filter's error at t_{k+1} (`next.theta_width` already set). The
    /// filter's checks are required only when the loop may use the filter at t_{k+1}
    /// (A_{k+1} ≥ W); otherwise a failed check leaves the trivial bound ψ̄_{k+1} = π.
    fn heading_next(
        &self,
        k: usize,
        st: &TubeState,
        per: &Period,
        next: &mut TubeState,
    ) -> Result<(), TubeFailure> {
        if !next_finite(next) {
            return Err(self.failure(k, Inequality::NonFinite, f64::INFINITY));
        }
        match self.filter_next(k, st, per, next) {
            Ok(psi) => next.psi = psi,
            Err(_) if self.centre_certain(next.theta_width) => next.psi = psi_trivial(),
            Err(f) => return Err(f),
        }
        Ok(())
    }

    /// A4 at t_{k+1} (`proofs/tube.md` §6.7): |Θ_{k+1}|, |P_{k+1}| ≤ |Θ_0| + Σ_{j≤k}
    /// (h̄·θ̇̄_j + 9π + 10⁻⁶), with Σ_j h̄·ū₂,j ≤ (h̄/h)·θ̂̄_{k+1} (the filter bound's recursion adds
    /// h·ū₂ each period) and ω̄ for the rest of θ̇̄; and |θ̂_f| ≤ θ̂̄_{k+1}. Both must stay below
    /// 2³⁰.
    fn heading_magnitude(&self, k: usize, next: &TubeState) -> Result<(), TubeFailure> {
        let limit = (1u64 << 30) as f64;
        let periods = p((k + 1) as f64);
        let omega = p(self.unc.g[2]) + p(self.unc.d_theta);
        let per_step = self.h * omega + Interval::PI * p(9.0) + p(1e-6);
        let ends =
            up(p(self.theta0_mag) + self.h / p(self.h_f) * p(next.theta_hat) + periods * per_step);
        let worst = ends.max(next.theta_hat);
        let below = worst < limit;
        if below {
            Ok(())
        } else {
            Err(self.failure(k, Inequality::HeadingMagnitude, worst - limit))
        }
    }

    fn failure(&self, k: usize, inequality: Inequality, excess: f64) -> TubeFailure {
        TubeFailure {
            inequality,
            t: k as f64 * self.h_f,
            axis: None,
            excess,
        }
    }

    /// §6.6: ψ̄_{k+1} by the filter's recursion, or the first of its hypotheses that fails.
    fn filter_next(
        &self,
        k: usize,
        st: &TubeState,
        per: &Period,
        next: &TubeState,
    ) -> Result<f64, TubeFailure> {
        let cfg = &self.settings;
        let u = &self.unc;
        let fail = |inequality, excess| self.failure(k, inequality, excess);
        let ev = norm(next.eps[0][1], next.eps[1][1]);
        let ratio = up((p(ev) + p(u.d_xy)) / (p(next.v[0]) * p(u.one_minus_g1)));
        if !(next.v[0] > 0.0 && ratio <= 1.0) {
            return Err(fail(Inequality::DirectionRatio, ratio - 1.0));
        }
        // asin x ≤ min(πx/2, x/√(1 − x²)) on [0, 1].
        let angle = if ratio < 1.0 {
            let r = p(ratio);
            up((Interval::PI / p(2.0) * r).min(r / (p(1.0) - r.sqr()).sqrt()))
        } else {
            up(Interval::PI / p(2.0))
        };
        let bbar = up(p(u.beta) + p(angle) + self.h * p(per.theta_rate) + p(cfg.atan_rounding));
        let wrap = up(p(st.psi) + p(bbar));
        let gain = p(self.h_f) * p(self.k_h);
        if !(wrap < std::f64::consts::PI && gain.sup() <= 1.0) {
            return Err(fail(Inequality::HeadingWrap, wrap - std::f64::consts::PI));
        }
        let rounding = p(cfg.filter_rounding) * (p(1.0) + p(next.theta_hat) + Interval::PI)
            + p(self.h_err) * (p(per.u2) + p(self.k_h) * Interval::PI);
        let psi =
            up((p(1.0) - gain) * p(st.psi) + self.h * p(per.omega) + gain * p(bbar) + rounding);
        let below_pi = psi < std::f64::consts::PI;
        if !below_pi {
            return Err(fail(Inequality::NonFinite, psi));
        }
        Ok(psi)
    }
}

fn next_finite(s: &TubeState) -> bool {
    s.e.iter()
        .flatten()
        .chain(s.eps.iter().flatten())
        .all(|x| x.is_finite())
        && s.v.iter().all(|x| x.is_finite())
        && s.v_width.is_finite()
        && s.theta_hat.is_finite()
        && s.theta_width.is_finite()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::{design, DesignOptions, ReferenceSpec};

    /// The known part (§4) against the exact free response: for each corner of simulation 1's
    /// σ(0) box (the paper's, not on the reference, so e(0) and ε(0) are both large), z_0 is
    /// propagated by the binary64 joint matrix with the reference's input R·σ_d(t_j); every
    /// output must stay within `known` at every grid time, and the worst corner must come
    /// within 10⁻⁶ (relative) of it while the response is large: a misaligned grid time, a
    /// wrong sign in the σ(0) correlation or a dropped reference input breaks one of the two.
    #[test]
    fn the_known_part_bounds_and_attains_the_free_response() {
        let s = Scenario::certified(1);
        let reference = design(&ReferenceSpec::paper(), &DesignOptions::default())
            .unwrap()
            .reference;
        let model = Model::new(&s, &s.bounds, &reference, &TubeSettings::default()).unwrap();
        let mid = |x: Interval| 0.5 * (x.inf() + x.sup());
        for axis in 0..2 {
            let a: [[f64; 4]; 4] = model.a[axis].map(|r| r.map(mid));
            let ex = exact_loop(&s.h, model.k[axis], s.estimator_l).unwrap();
            let r = ex.r.clone().map(|row| row.map(|x| x.to_f64()));
            let b = &s.sigma0[axis];
            let xhat = box_centres(&s)[axis];
            let rows = output_rows(model.k[axis], 0.5).map(|r| r.map(mid));
            let mut closest = [f64::INFINITY; OUTPUTS];
            for corner in 0..4 {
                let sig: [f64; 2] = std::array::from_fn(|j| {
                    let end = if corner >> j & 1 == 1 {
                        &b.upper[j]
                    } else {
                        &b.lower[j]
                    };
                    end.to_f64()
                });
                let r0 = &model.refs[0];
                let mut z = [
                    sig[0] - mid(r0.pos[axis]),
                    sig[1] - mid(r0.vel[axis]),
                    xhat[0] - sig[0],
                    xhat[1] - sig[1],
                ];
                for (k, rf) in model.refs.iter().enumerate().take(400) {
                    for o in 0..OUTPUTS {
                        let v: f64 = (0..4).map(|i| rows[o][i] * z[i]).sum::<f64>().abs();
                        let bound = model.known[k][axis][o];
                        assert!(
                            v <= bound * (1.0 + 1e-9) + 1e-12,
                            "axis {axis}, corner {corner}, k {k}, output {o}: {v} > {bound}"
                        );
                        if k % 50 == 0 && bound > 1e-3 {
                            closest[o] = closest[o].min((bound - v) / bound);
                        }
                    }
                    let sd = [mid(rf.pos[axis]), mid(rf.vel[axis])];
                    let mut next: [f64; 4] =
                        std::array::from_fn(|i| (0..4).map(|j| a[i][j] * z[j]).sum());
                    next[2] += r[0][0] * sd[0] + r[0][1] * sd[1];
                    next[3] += r[1][0] * sd[0] + r[1][1] * sd[1];
                    z = next;
                }
            }
            for (o, c) in closest.iter().enumerate() {
                assert!(
                    *c < 1e-6,
                    "axis {axis}, output {o}: no corner attains the bound ({c})"
                );
            }
        }
    }
}

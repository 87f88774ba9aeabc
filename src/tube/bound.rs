//! The causal bound map of the tube (`proofs/tube.md`): the constants of one scenario at one
//! scale ([`Model`]) and the one-period map F from the bounds at t_k to the bounds at t_{k+1}
//! ([`Model::step`]). Every bound is an upper end of an outward-rounded interval expression of
//! nonnegative upper bounds, so each is ≥ the exact expression it stands for.

use super::kernel::{Channel, Convolution};
use super::linear::{enclose, exact_loop, imul, ExactLoop, Q2};
use super::{Inequality, TubeError, TubeFailure, TubeSettings};
use crate::exact::Rational;
use crate::interval::{atan2_box, from_rational, point, Heading, Interval};
use crate::reference::{Bernstein, Reference};
use crate::robot::{UncertaintyBounds, V_MIN};
use crate::sim::Scenario;

/// The candidate tube at one grid time t_k: upper bounds of every quantity the argument
/// carries (`proofs/tube.md` §2).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TubeState {
    /// Per axis [x, y], upper bounds of |σ − σ_d| and |σ̇ − σ̇_d| (m, m/s).
    pub e: [[f64; 2]; 2],
    /// Per axis, upper bounds of the point estimator's error |x̂ − σ| (position, velocity).
    pub eps: [[f64; 2]; 2],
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
    /// Per axis, the exact M = Φ − ΓK; and the estimator's P and channel vectors.
    m: [Q2; 2],
    est: ExactLoop,
    unc: Unc,
    jerk: [f64; 2],
    refs: Vec<RefAt>,
    /// Per grid time and axis, enclosures of the free responses M^k e(0) and P^k ε(0) over
    /// the initial box.
    free_e: Vec<[[Interval; 2]; 2]>,
    free_eps: Vec<[[Interval; 2]; 2]>,
    /// Per grid time and axis, an enclosure of the estimator error's response to the known
    /// input R·σ_d(t_j): b_{k+1} = P b_k + R σ_d(t_k), b_0 = 0 (the reference's part of the
    /// R σ_k channel; only e_k goes through the ℓ₁ bound).
    ref_bias: Vec<[[Interval; 2]; 2]>,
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
    l: [f64; 2],
    settings: TubeSettings,
}

/// A bound of |ψ| that holds trivially (ψ is taken in (−π, π]; the upper end of the enclosure
/// of π): the filter's bound once its analysis failed at a time the loop provably used the
/// centre.
fn psi_trivial() -> f64 {
    Interval::PI.sup()
}

/// Lags of the exact kernels (the rest is the certified tail): tracking loop, estimator.
const TRACK_LAGS: usize = 2500;
const EST_LAGS: usize = 1200;

/// The forced parts of the two recursions per axis (their convolutions and histories).
pub(crate) struct Forced {
    track: [Convolution; 2],
    est: [Convolution; 2],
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
    Ok(width)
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
        let k = [[s.gains.x.k1, s.gains.x.k2], [s.gains.y.k1, s.gains.y.k2]];
        let bad = || TubeError::Unsupported("non-finite gain".into());
        let ex = exact_loop(&s.h, k[0], s.estimator_l).ok_or_else(bad)?;
        let ey = exact_loop(&s.h, k[1], s.estimator_l).ok_or_else(bad)?;
        let (jx, jy) = reference.derivative(3).ok_or(TubeError::Unsupported(
            "reference without a third derivative".into(),
        ))?;
        let h = from_rational(&s.h);
        let h_f = s.h.to_f64();
        let refs = reference_grid(s, reference, k)?;
        let (e0, eps0) = initial_boxes(s, &refs[0]);
        let m = [ex.m.clone(), ey.m.clone()];
        let p_est = enclose(&ex.p);
        let free_e = free_responses(&[enclose(&m[0]), enclose(&m[1])], &e0, refs.len());
        let free_eps = free_responses(&[p_est, p_est], &eps0, refs.len());
        let ref_bias = reference_bias(&p_est, &enclose(&ex.r), &refs);
        Ok(Model {
            k,
            m,
            est: ex,
            unc: unc(bounds),
            jerk: [hull_mag(jx), hull_mag(jy)],
            refs,
            free_e,
            free_eps,
            ref_bias,
            h,
            h_f,
            h_err: (h - p(h_f)).mag(),
            k_h: s.heading_gain,
            switch_width: s.heading_estimate_width,
            width_rate: rate_width(bounds),
            theta0_width: start_heading_width(s, bounds)?,
            l: s.estimator_l,
            settings: settings.clone(),
        })
    }

    /// Fresh (empty) forced parts: the kernels of both recursions per axis.
    pub(crate) fn forced(&self) -> Result<Forced, TubeError> {
        let ex = &self.est;
        let no_tail =
            || TubeError::Unsupported("a recursion's tail is not certified (ρ(Q) ≥ 1)".into());
        let track = |i: usize| {
            let k = self.k[i];
            Convolution::new(
                &self.m[i],
                [[0.0, 1.0], [-k[0], -k[1]]],
                &[
                    (ex.gamma.clone(), Channel::Direction),
                    (ex.gamma.clone(), Channel::Box),
                ],
                TRACK_LAGS,
            )
            .ok_or_else(no_tail)
        };
        let col = |j: usize| [ex.r[0][j].clone(), ex.r[1][j].clone()];
        let ones = [Rational::from(1), Rational::from(1)];
        let est = || {
            Convolution::new(
                &ex.p,
                [[-self.l[0], 1.0], [-self.l[1], 0.0]],
                &[
                    (col(0), Channel::Direction),
                    (col(1), Channel::Direction),
                    (ex.ly.clone(), Channel::Direction),
                    (ex.lv.clone(), Channel::Direction),
                    (ex.gamma.clone(), Channel::Box),
                    (ones.clone(), Channel::Box),
                ],
                EST_LAGS,
            )
            .ok_or_else(no_tail)
        };
        Ok(Forced {
            track: [track(0)?, track(1)?],
            est: [est()?, est()?],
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
        let e = self.free_e[0].map(|v| v.map(|x| x.mag()));
        let eps = self.free_eps[0].map(|v| v.map(|x| x.mag()));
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

/// Per axis, the boxes of e(0) = σ(0) − σ_d(0) and ε(0) = x̂(0) − σ(0) over the σ(0) box.
fn initial_boxes(s: &Scenario, r0: &RefAt) -> ([[Interval; 2]; 2], [[Interval; 2]; 2]) {
    let centre = box_centres(s);
    let boxes = |a: usize| -> [Interval; 2] {
        let b = &s.sigma0[a];
        std::array::from_fn(|j| from_rational(&b.lower[j]).convex_hull(from_rational(&b.upper[j])))
    };
    let e0 = std::array::from_fn(|a| {
        let b = boxes(a);
        [b[0] - r0.pos[a], b[1] - r0.vel[a]]
    });
    let eps0 = std::array::from_fn(|a| {
        let b = boxes(a);
        [p(centre[a][0]) - b[0], p(centre[a][1]) - b[1]]
    });
    (e0, eps0)
}

/// Enclosures of A_a^k·x_a(0) for k < n per axis a: interval powers A^k (products of point
/// matrices: only rounding widens them) applied to the initial box.
fn free_responses(a: &[I2M; 2], x0: &[[Interval; 2]; 2], n: usize) -> Vec<[[Interval; 2]; 2]> {
    let mut out = Vec::with_capacity(n);
    let mut pow: [I2M; 2] = [identity(), identity()];
    for _ in 0..n {
        out.push(std::array::from_fn(|i| {
            let m = &pow[i];
            [
                m[0][0] * x0[i][0] + m[0][1] * x0[i][1],
                m[1][0] * x0[i][0] + m[1][1] * x0[i][1],
            ]
        }));
        pow = [imul(&a[0], &pow[0]), imul(&a[1], &pow[1])];
    }
    out
}

type I2M = super::linear::I2;

/// The interval recursion b_{k+1} = P b_k + R σ_d(t_k), b_0 = 0, per axis (see
/// `Model::ref_bias`): every step encloses the exact one (interval arithmetic), so b_k encloses
/// Σ_{j<k} P^{k−1−j} R σ_d(t_j) for the exact P and R.
fn reference_bias(p_est: &I2M, r: &I2M, refs: &[RefAt]) -> Vec<[[Interval; 2]; 2]> {
    let mut out = Vec::with_capacity(refs.len());
    let mut b = [[point(0.0); 2]; 2];
    for rf in refs {
        out.push(b);
        b = std::array::from_fn(|i| {
            let s = [rf.pos[i], rf.vel[i]];
            std::array::from_fn(|j| {
                p_est[j][0] * b[i][0] + p_est[j][1] * b[i][1] + r[j][0] * s[0] + r[j][1] * s[1]
            })
        });
    }
    out
}

fn identity() -> I2M {
    [[p(1.0), p(0.0)], [p(0.0), p(1.0)]]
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

/// The intermediate bounds of one period (for the step and the report).
pub(crate) struct PeriodBounds {
    pub next: TubeState,
    pub delta: DeltaParts,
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
            wbar[i] = up(p(r.acc[i].mag()) + p(kk[0]) * p(ehat[0]) + p(kk[1]) * p(ehat[1]));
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

    /// §6.4–§6.5: pushes period k's channel bounds and returns |e|, |ε| at t_{k+1}.
    fn errors_next(
        &self,
        k: usize,
        st: &TubeState,
        c: &Command,
        per: &Period,
        forced: &mut Forced,
    ) -> ([[f64; 2]; 2], [[f64; 2]; 2]) {
        let r = &self.refs[k];
        let u = &self.unc;
        let cfg = &self.settings;
        let (e, eps) = (&st.e, &st.eps);
        let mut e1 = [[0.0; 2]; 2];
        let mut eps1 = [[0.0; 2]; 2];
        for i in 0..2 {
            let kk = self.k[i];
            let direction = up(p(kk[0]) * p(eps[i][0]) + p(kk[1]) * p(eps[i][1]) + p(c.rbar[i]));
            let varying = up(p(per.delta[i]) + self.h * p(self.jerk[i]));
            forced.track[i].push(&[direction, varying]);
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
            // R σ_k = R σ_d(t_k) (in `ref_bias`) + R e_k (the ℓ₁ channels).
            forced.est[i].push(&[e[i][0], e[i][1], u.eta[i], vc, per.delta[i], fl]);
            let (fe, fx) = (forced.track[i].bound(), forced.est[i].bound());
            let (free, bias) = (&self.free_eps[k + 1][i], &self.ref_bias[k + 1][i]);
            e1[i] = std::array::from_fn(|j| up(p(self.free_e[k + 1][i][j].mag()) + p(fe[j])));
            eps1[i] = std::array::from_fn(|j| up(p(free[j].mag()) + p(bias[j].mag()) + p(fx[j])));
        }
        (e1, eps1)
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
        let (e, eps) = self.errors_next(k, st, &c, &per, forced);
        let mut next = TubeState { e, eps, ..*st };
        self.speed_next(k, st, &c, &per, &mut next);
        next.theta_width = self.width_next(st, &per);
        self.heading_next(k, st, &per, &mut next)?;
        Ok(PeriodBounds {
            next,
            delta: per.parts,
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

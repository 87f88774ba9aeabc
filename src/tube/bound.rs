//! The causal bound map of the tube (`proofs/tube.md`): the constants of one scenario at one
//! scale ([`Model`]) and the one-period map F from the bounds at t_k to the bounds at t_{k+1}
//! ([`Model::step`]). Every bound is an upper end of an outward-rounded interval expression of
//! nonnegative upper bounds, so each is ≥ the exact expression it stands for.

use super::linear::{
    abs_apply, comparison, enclose, exact_loop, imul, inv_apply, mag, mv, Comparison, U2,
};
use super::{Inequality, TubeError, TubeFailure, TubeSettings};
use crate::exact::Rational;
use crate::interval::{atan2_box, from_rational, point, Heading, Interval};
use crate::reference::{Bernstein, Reference};
use crate::robot::{UncertaintyBounds, V_MIN};
use crate::sim::Scenario;

/// The bounds carried from one sample to the next (the candidate tube at one grid time).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TubeState {
    /// Per axis, the tracking error e = (σ − σ_d, σ̇ − σ̇_d) in the coordinates z = T⁻¹e:
    /// upper bounds of |z₁|, |z₂|.
    pub z: [[f64; 2]; 2],
    /// Per axis, the point estimator's error x̂ − σ in its coordinates V⁻¹(x̂ − σ): upper
    /// bounds of both components.
    pub w: [[f64; 2]; 2],
    /// Upper bound of |θ − θ̂_f| (modulo 2π) for the heading filter θ̂_f.
    pub psi: f64,
    /// [v̲, v̄]: the wheel speed v lies in it (and v > 0).
    pub v: [f64; 2],
    /// Upper bound of the width of the loop's speed enclosure.
    pub v_width: f64,
    /// Upper bound of |θ̂_f| (for the filter's rounding allowance).
    pub theta_hat: f64,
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

/// Per axis, the constants of the tracking recursion in z = T⁻¹e.
struct TrackAxis {
    cmp: Comparison,
    /// |T⁻¹ΓK| (the estimation-error channel).
    gk: U2,
    /// |T⁻¹Γ| (inputs constant over the period).
    g: [f64; 2],
    /// |T⁻¹|·Γ (inputs varying within the period).
    g_abs: [f64; 2],
    k: [f64; 2],
}

/// The point estimator's recursion in V⁻¹ coordinates.
struct EstAxis {
    cmp: Comparison,
    /// |V⁻¹R|.
    r: U2,
    /// |V⁻¹Q_m l|, |V⁻¹(Q_m e₂ − Γ)|, |V⁻¹|·Γ.
    ly: [f64; 2],
    lv: [f64; 2],
    g: [f64; 2],
    /// |V⁻¹| row sums (for the rounding allowance).
    rows: [f64; 2],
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
    track: [TrackAxis; 2],
    est: EstAxis,
    unc: Unc,
    jerk: [f64; 2],
    refs: Vec<RefAt>,
    h: Interval,
    h_f: f64,
    h_err: f64,
    k_h: f64,
    settings: TubeSettings,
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

fn track_axis(h: &Rational, k: [f64; 2], l: [f64; 2]) -> Result<(TrackAxis, super::linear::ExactLoop), TubeError> {
    let ex = exact_loop(h, k, l).ok_or(TubeError::Unsupported("non-finite gain".into()))?;
    let cmp = comparison(&ex.m, [[0.0, 1.0], [-k[0], -k[1]]])
        .ok_or(TubeError::Unsupported("no similarity for the tracking loop".into()))?;
    let g = inv_apply(&cmp.t_inv, &ex.gamma);
    let gk: U2 = std::array::from_fn(|j| std::array::from_fn(|l| up(p(g[j]) * p(k[l]))));
    let g_abs = abs_apply(&cmp.t_inv, &ex.gamma);
    Ok((TrackAxis { cmp, gk, g, g_abs, k }, ex))
}

fn est_axis(ex: &super::linear::ExactLoop, l: [f64; 2]) -> Result<EstAxis, TubeError> {
    let cmp = comparison(&ex.p, [[-l[0], 1.0], [-l[1], 0.0]])
        .ok_or(TubeError::Unsupported("no similarity for the point estimator".into()))?;
    let r = mag(&imul(&cmp.t_inv, &enclose(&ex.r)));
    let rows = std::array::from_fn(|i| up(p(cmp.t_inv[i][0].mag()) + p(cmp.t_inv[i][1].mag())));
    Ok(EstAxis {
        ly: inv_apply(&cmp.t_inv, &ex.ly),
        lv: inv_apply(&cmp.t_inv, &ex.lv),
        g: abs_apply(&cmp.t_inv, &ex.gamma),
        r,
        rows,
        cmp,
    })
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
        let (tx, ex) = track_axis(&s.h, k[0], s.estimator_l)?;
        let (ty, _) = track_axis(&s.h, k[1], s.estimator_l)?;
        let est = est_axis(&ex, s.estimator_l)?;
        let (jx, jy) = reference
            .derivative(3)
            .ok_or(TubeError::Unsupported("reference without a third derivative".into()))?;
        let h = from_rational(&s.h);
        let h_f = s.h.to_f64();
        let refs = reference_grid(s, reference, [k[0], k[1]])?;
        Ok(Model {
            track: [tx, ty],
            est,
            unc: unc(bounds),
            jerk: [hull_mag(jx), hull_mag(jy)],
            refs,
            h,
            h_f,
            h_err: (h - p(h_f)).mag(),
            k_h: s.heading_gain,
            settings: settings.clone(),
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
        std::array::from_fn(|i| mv(&self.track[i].cmp.t_mag, st.z[i])[0])
    }

    /// The bounds at t = 0 for every σ(0) in the scenario's initial box (`proofs/tube.md` §5).
    pub(crate) fn initial(&self, s: &Scenario, bounds: &UncertaintyBounds) -> Result<TubeState, TubeFailure> {
        let r0 = &self.refs[0];
        let mut z = [[0.0; 2]; 2];
        let mut w = [[0.0; 2]; 2];
        let mut centre = [[0.0; 2]; 2];
        for axis in 0..2 {
            let b = &s.sigma0[axis];
            let c = b.center();
            let boxes: [Interval; 2] = std::array::from_fn(|j| {
                from_rational(&b.lower[j]).convex_hull(from_rational(&b.upper[j]))
            });
            centre[axis] = [c[0].to_f64(), c[1].to_f64()];
            let e0 = [boxes[0] - r0.pos[axis], boxes[1] - r0.vel[axis]];
            let eps0 = [p(centre[axis][0]) - boxes[0], p(centre[axis][1]) - boxes[1]];
            let ti = &self.track[axis].cmp.t_inv;
            let vi = &self.est.cmp.t_inv;
            z[axis] = std::array::from_fn(|i| (ti[i][0] * e0[0] + ti[i][1] * e0[1]).mag());
            w[axis] = std::array::from_fn(|i| (vi[i][0] * eps0[0] + vi[i][1] * eps0[1]).mag());
        }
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
        let arc = match atan2_box(vel(0) - iv.d[0], vel(1) - iv.d[1]) {
            Heading::Arc(a) => a + iv.slip_angle,
            _ => return Err(fail(f64::INFINITY)),
        };
        let th0 = centre[1][1].atan2(centre[0][1]);
        let psi = (arc - p(th0)).mag();
        if !(psi < std::f64::consts::PI) {
            return Err(fail(psi - std::f64::consts::PI));
        }
        let v0 = s.x0[2];
        Ok(TubeState {
            z,
            w,
            psi,
            v: [v0, v0],
            v_width: 0.0,
            theta_hat: th0.abs(),
        })
    }
}

/// The reference enclosures on the grid and the controller's float reference error there.
fn reference_grid(s: &Scenario, r: &Reference, k: [[f64; 2]; 2]) -> Result<Vec<RefAt>, TubeError> {
    let steps = s.steps();
    let tf = r.tf().to_f64();
    if r.t0() != &Rational::new() || s.horizon > tf {
        return Err(TubeError::Unsupported("the reference must span [0, horizon]".into()));
    }
    let polys: Vec<(&Bernstein, &Bernstein)> =
        (0..3).map(|o| r.derivative(o).expect("orders 0..3 exist")).collect();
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

impl Model {
    /// The map F from the bounds at t_k to those at t_{k+1} (`proofs/tube.md` §6): `Err` names
    /// the first hypothesis of the argument the bounds fail, with its excess.
    pub(crate) fn step(&self, k: usize, st: &TubeState) -> Result<PeriodBounds, TubeFailure> {
        let cfg = &self.settings;
        let (h, hf) = (self.h.sup(), self.h_f);
        let t = k as f64 * hf;
        let fail = |inequality, axis, excess: f64| TubeFailure {
            inequality,
            t,
            axis,
            excess,
        };
        let r = &self.refs[k];
        let u = &self.unc;
        // Tracking and estimation errors in the original coordinates.
        let e: [[f64; 2]; 2] = std::array::from_fn(|i| mv(&self.track[i].cmp.t_mag, st.z[i]));
        let eps: [[f64; 2]; 2] = std::array::from_fn(|i| mv(&self.est.cmp.t_mag, st.w[i]));
        // Feedback magnitude per axis and the command's allowance.
        let mut wbar = [0.0; 2];
        let mut rbar = [0.0; 2];
        for i in 0..2 {
            let kk = self.track[i].k;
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
        // Speed: v > 0 over the period and no saturation of v̂ at v_min.
        let per_lo = (p(st.v[0]) - self.h * p(big_u)).inf();
        if !(per_lo > 0.0) {
            return Err(fail(Inequality::SpeedPositive, None, -per_lo));
        }
        let vhat_lo = (p(st.v[0]) - p(st.v_width)).inf();
        if !(vhat_lo >= V_MIN) {
            return Err(fail(Inequality::SpeedSaturation, None, V_MIN - vhat_lo));
        }
        let u2 = up(p(big_u) / p(vhat_lo));
        let per_hi = up(p(st.v[1]) + self.h * p(big_u));
        let omega = up(p(u.g[2]) + p(u.d_theta));
        let theta_rate = up(p(u2) + p(omega));
        // Δ over the period (§6.3), by source.
        let psi_used = up(p(st.psi.max(cfg.centre_heading)) + self.h * p(theta_rate));
        let rot = up(p(psi_used.min(2.0)) * p(big_u)
            + (p(st.v_width) + self.h * p(big_u)) * p(u2)
            + p(2.0 * cfg.command_rounding) * p(big_u));
        let a = p(u.g[3]) + p(u.g[1]) * p(per_hi) * p(theta_rate);
        let b = p(per_hi) * p(u.g[2]) + p(u.g[0]) * p(per_hi) * p(theta_rate) + p(u.g[4]);
        let slip = up((a.sqr() + b.sqr()).sqrt());
        let dist: [f64; 2] = std::array::from_fn(|i| up(p(per_hi) * p(u.d_theta) + p(u.dd[i])));
        let delta: [f64; 2] = std::array::from_fn(|i| up(p(rot) + p(slip) + p(dist[i])));
        // Tracking error (§6.4) and point-estimator error (§6.5).
        let mut next = *st;
        for i in 0..2 {
            let ta = &self.track[i];
            let varying = up(p(delta[i]) + self.h * p(self.jerk[i]));
            let a1 = mv(&ta.cmp.q, st.z[i]);
            let a2 = mv(&ta.gk, eps[i]);
            next.z[i] = std::array::from_fn(|j| {
                up(p(a1[j]) + p(a2[j]) + p(ta.g_abs[j]) * p(varying) + p(ta.g[j]) * p(rbar[i]))
            });
            let es = &self.est;
            let sig = [up(p(r.pos[i].mag()) + p(e[i][0])), up(p(r.vel[i].mag()) + p(e[i][1]))];
            let b1 = mv(&es.cmp.q, st.w[i]);
            let b2 = mv(&es.r, sig);
            let vc_i = up(p(wbar[i]) + p(rbar[i]));
            let size = p(1.0) + p(2.0) * (p(sig[0]) + p(sig[1]) + p(eps[i][0]) + p(eps[i][1])) + p(u.eta[i]) + self.h * p(vc_i);
            let fl = up(p(cfg.estimator_rounding) * size);
            next.w[i] = std::array::from_fn(|j| {
                up(p(b1[j]) + p(b2[j]) + p(es.ly[j]) * p(u.eta[i]) + p(es.lv[j]) * p(vc_i)
                    + p(es.g[j]) * p(delta[i]) + p(es.rows[j]) * p(fl))
            });
        }
        // Speed at t_{k+1} (§6.2): the integrator and what σ̇ implies.
        let r1 = &self.refs[(k + 1).min(self.refs.len() - 1)];
        let edot: [f64; 2] = std::array::from_fn(|i| mv(&self.track[i].cmp.t_mag, next.z[i])[1]);
        let edot_n = norm(edot[0], edot[1]);
        let vd = (r1.vel[0].sqr() + r1.vel[1].sqr()).sqrt();
        let from_vel_lo = ((p(vd.inf()) - p(edot_n) - p(u.d_xy)) / p(u.speed_gain)).inf();
        let from_vel_hi = up((p(vd.sup()) + p(edot_n) + p(u.d_xy)) / p(u.one_minus_g1));
        next.v = [per_lo.max(from_vel_lo), per_hi.min(from_vel_hi)];
        next.v_width = up(p(st.v_width) + p(cfg.speed_rounding) * (p(1.0) + p(per_hi)));
        next.theta_hat = up(p(st.theta_hat) + p(hf) * (p(u2) + p(self.k_h) * Interval::PI));
        // Heading filter at t_{k+1} (§6.6).
        let eps1: [[f64; 2]; 2] = std::array::from_fn(|i| mv(&self.est.cmp.t_mag, next.w[i]));
        let ev = norm(eps1[0][1], eps1[1][1]);
        let ratio = up((p(ev) + p(u.d_xy)) / (p(next.v[0]) * p(u.one_minus_g1)));
        if !(ratio <= 1.0) || !(next.v[0] > 0.0) {
            return Err(fail(Inequality::DirectionRatio, None, ratio - 1.0));
        }
        let bbar = up(p(u.beta) + Interval::PI / p(2.0) * p(ratio) + self.h * p(theta_rate) + p(cfg.atan_rounding));
        let wrap = up(p(st.psi) + p(bbar));
        if !(wrap < std::f64::consts::PI) {
            return Err(fail(Inequality::HeadingWrap, None, wrap - std::f64::consts::PI));
        }
        let gain = p(hf) * p(self.k_h);
        if !(gain.sup() <= 1.0) {
            return Err(fail(Inequality::HeadingWrap, None, gain.sup() - 1.0));
        }
        let rounding = p(cfg.filter_rounding) * (p(1.0) + p(next.theta_hat) + Interval::PI)
            + p(self.h_err) * (p(u2) + p(self.k_h) * Interval::PI);
        next.psi = up((p(1.0) - gain) * p(st.psi) + self.h * p(omega) + gain * p(bbar) + rounding);
        if !(next.psi < std::f64::consts::PI) || !next_finite(&next) {
            return Err(fail(Inequality::NonFinite, None, next.psi));
        }
        let _ = h;
        Ok(PeriodBounds {
            next,
            delta: DeltaParts {
                rotation: rot,
                slip,
                disturbance: dist[0].max(dist[1]),
            },
        })
    }
}

fn next_finite(s: &TubeState) -> bool {
    s.z.iter().flatten().chain(s.w.iter().flatten()).all(|x| x.is_finite())
        && s.v.iter().all(|x| x.is_finite())
        && s.v_width.is_finite()
        && s.theta_hat.is_finite()
}

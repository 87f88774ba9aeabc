//! Realizations of slip, disturbance and noise inside the bounds (22)–(25) (docs/design.md §7).
//!
//! Each of the six channels q ∈ {v_t, v_s, w_s, d_x, d_y, d_θ} is q(t) = r(t)·s(t): a C¹ ramp
//! r(t) = smoothstep(t/T_r) from 0 to 1 (so slip and disturbance start at zero and the true
//! σ(0) lies in the initial box, docs/design.md §7) times a shape s(t) chosen by the kind:
//!
//! * `Smooth`: s = c + a·sin(ωt + φ) (random centre, amplitude, frequency, phase);
//! * `BangBang`: s = M·sat(K·sin(ωt + φ)), a slope-limited switch between ±M;
//! * `Adversarial`: s = ±M constant (signs from the seed), the worst case of the amplitude
//!   bounds, with noise held at its bounds.
//!
//! Amplitudes are planned from the bounds (|v_t| ≤ γ₁ v_ref, |v_s| ≤ γ₂ v_ref with a planning
//! speed v_ref, d in its box) and slopes from (23), (25) with |q̇| ≤ 1.5/T_r·max|s| + max|ṡ|.
//! Because |v_t| ≤ γ₁|v| depends on the true speed, the realization is *checked after the run*
//! (`robot::check_admissible`); only admissible runs count (erratum E8).
//!
//! [`Realization::draw_speed_proportional`] (the falsifier's draws) makes v_t and v_s
//! state-dependent instead, admissible by construction: the closed loop steers them along the
//! true speed once per period ([`GridPlan::start_sample`], [`GridPlan::steer`],
//! [`SpeedSlip`]), and channels 0 and 1 are only the shapes they aim at. The exact check after
//! the run stays the judge.

use super::rng::SplitMix64;
use super::speed_slip::{PeriodStart, SpeedSlip};
use crate::robot::{SlipDisturbance, UncertaintyBounds};

/// The family of a realization.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum RealizationKind {
    /// Smooth random sinusoids.
    Smooth,
    /// Slope-limited bang-bang at the bounds.
    BangBang,
    /// Constants at the bounds, noise at its bounds.
    Adversarial,
}

/// One channel q(t) = r(t)·(c + a·shape(ωt + φ)).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Channel {
    /// Centre c.
    pub centre: f64,
    /// Amplitude a.
    pub amplitude: f64,
    /// Angular frequency ω (rad/s).
    pub omega: f64,
    /// Phase φ.
    pub phase: f64,
    /// Saturation gain K for bang-bang (0 = plain sine).
    pub sat_gain: f64,
}

impl Channel {
    /// (q, q̇) at time t with ramp duration `tr`.
    #[inline]
    fn eval(&self, t: f64, tr: f64) -> (f64, f64) {
        let (r, dr) = ramp(t, tr);
        let arg = self.omega * t + self.phase;
        let (sn, cs) = arg.sin_cos();
        self.eval_with(sn, cs, r, dr)
    }

    /// (q, q̇) given sin, cos of ωt + φ and the ramp value and slope.
    #[inline]
    fn eval_with(&self, sn: f64, cs: f64, r: f64, dr: f64) -> (f64, f64) {
        let (s, ds) = if self.sat_gain > 0.0 {
            let z = self.sat_gain * sn;
            if z.abs() < 1.0 {
                (
                    self.amplitude * z,
                    self.amplitude * self.sat_gain * self.omega * cs,
                )
            } else {
                (self.amplitude * z.signum(), 0.0)
            }
        } else {
            (self.amplitude * sn, self.amplitude * self.omega * cs)
        };
        let q = r * (self.centre + s);
        let dq = dr * (self.centre + s) + r * ds;
        (q, dq)
    }

    /// Upper bound of |q̇| over all t.
    fn rate_bound(&self, tr: f64) -> f64 {
        let smax = self.centre.abs() + self.amplitude;
        let dsmax = self.amplitude * self.omega * self.sat_gain.max(1.0);
        1.5 / tr * smax + dsmax
    }
}

/// C¹ smoothstep ramp r(t) = 3τ² − 2τ³, τ = t/T_r clamped to [0, 1], and its derivative.
#[inline]
fn ramp(t: f64, tr: f64) -> (f64, f64) {
    if t >= tr {
        return (1.0, 0.0);
    }
    if t <= 0.0 {
        return (0.0, 0.0);
    }
    let s = t / tr;
    (s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s) / tr)
}

/// A full realization: six slip/disturbance channels and the two noise channels.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Realization {
    /// The family.
    pub kind: RealizationKind,
    /// Seed it was drawn from.
    pub seed: u64,
    /// Ramp duration T_r (s).
    pub ramp: f64,
    /// v_t, v_s, w_s, d_x, d_y, d_θ.
    pub channels: [Channel; 6],
    /// Noise: per axis, either a constant level (`hold = 0`) or random values held `hold` steps.
    pub noise_level: [f64; 2],
    /// Noise hold length in steps (0 = constant at `noise_level`).
    pub noise_hold: u32,
    /// Noise bang-bang period in steps (0 = off): switches between ±bound.
    pub noise_switch: u32,
    /// `Some`: v_t, v_s are speed-proportional, admissible by construction
    /// ([`Realization::draw_speed_proportional`]); channels 0 and 1 are then the shapes'
    /// dimensionless targets. `None` (and absent from the JSON): v_t, v_s are time functions
    /// like the other channels.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_slip: Option<SpeedSlip>,
    /// `Some`: the true initial state [x, y, v, θ (rad)] of this run, replacing the scenario's
    /// `x0` (a campaign's `--initial box` draws it with σ(0) in the σ(0) box; the run is judged
    /// inadmissible otherwise). `None` (and absent from the JSON): the scenario's own x0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<[f64; 4]>,
}

/// (magnitude bound, rate bound) per channel v_t, v_s, w_s, d_x, d_y, d_θ, planned inside
/// `bounds` with a 2 % safety margin (slip magnitudes at [`PLANNING_SPEED`]; box channels
/// within the smaller side of their box, so both signs are admissible).
fn planned_limits(bounds: &UncertaintyBounds) -> [(f64, f64); 6] {
    let g = |i: usize| bounds.gamma(i).to_f64();
    let lo = |i: usize| bounds.d_lower(i).to_f64();
    let hi = |i: usize| bounds.d_upper(i).to_f64();
    let m = 0.98;
    let side = |i: usize| lo(i).abs().min(hi(i).abs());
    [
        (m * g(1) * PLANNING_SPEED, m * g(4)),
        (m * g(2) * PLANNING_SPEED, m * g(5)),
        (m * g(3), m * g(6)),
        (m * side(1), m * side(4)),
        (m * side(2), m * side(5)),
        (m * side(3), m * side(6)),
    ]
}

impl Channel {
    /// A channel of `kind` with magnitude bound `mag`, drawn from `rng` (sign, phase, then the
    /// family's parameters, in that order).
    fn draw(kind: RealizationKind, rng: &mut SplitMix64, mag: f64) -> Channel {
        let sign = if rng.unit() < 0.5 { -1.0 } else { 1.0 };
        let phase = rng.uniform(0.0, std::f64::consts::TAU);
        match kind {
            RealizationKind::Smooth => {
                let total = mag * rng.uniform(0.3, 1.0);
                let split = rng.unit();
                Channel {
                    centre: sign * total * split,
                    amplitude: total * (1.0 - split),
                    omega: rng.uniform(0.5, 12.0),
                    phase,
                    sat_gain: 0.0,
                }
            }
            RealizationKind::BangBang => Channel {
                centre: 0.0,
                amplitude: mag,
                omega: rng.uniform(0.5, 6.0),
                phase,
                sat_gain: 4.0,
            },
            RealizationKind::Adversarial => Channel {
                centre: sign * mag,
                amplitude: 0.0,
                omega: 1.0,
                phase: 0.0,
                sat_gain: 0.0,
            },
        }
    }

    /// Enforces the rate bound `rate` with ramp `tr`: slows the shape down, then scales it.
    fn limit_rate(&mut self, rate: f64, tr: f64) {
        while self.rate_bound(tr) > rate && self.omega > 1e-3 {
            self.omega *= 0.8;
        }
        if self.rate_bound(tr) > rate {
            let scale = rate / self.rate_bound(tr);
            self.centre *= scale;
            self.amplitude *= scale;
        }
    }
}

/// Share of the speed-proportional draws that reach for the slip bounds: their headroom U
/// ([`SpeedSlip::headroom`]) is log-uniform in [`HEADROOM_REACH`], the others' in
/// [`HEADROOM_SAFE`]. A shape can stay near |s| = 1 only while |u₁| + U < γ₄/γ₁, and a
/// hard deceleration that starts then makes the run inadmissible (about half of these draws
/// in simulation 2, a quarter in simulation 1); with the safe headroom nearly every run is
/// admissible but the shapes stay below (γ₄/γ₁)/U. The share keeps the campaigns above 98 %
/// admissible (docs/falsify.md has the measurements).
pub const REACH_SHARE: f64 = 0.02;

/// Headroom range U (m/s²) of the draws that reach for the bounds.
pub const HEADROOM_REACH: [f64; 2] = [0.05, 1.0];

/// Headroom range U (m/s²) of the other draws.
pub const HEADROOM_SAFE: [f64; 2] = [30.0, 100.0];

/// Largest slip angle rate etc. are planned against this speed (m/s): slip bounds scale with
/// |v|, and the reference speed stays in [√2, 1.75] after the initial transient.
pub const PLANNING_SPEED: f64 = 0.7;

impl Realization {
    /// Draws a realization of `kind` from `seed`, planned inside `bounds`, with v_t and v_s
    /// time functions planned at [`PLANNING_SPEED`] (admissibility is decided by the run).
    pub fn draw(kind: RealizationKind, seed: u64, bounds: &UncertaintyBounds) -> Self {
        Self::draw_from(kind, seed, bounds, false)
    }

    /// Draws a realization of `kind` from `seed` whose slip v_t, v_s is speed-proportional
    /// and admissible by construction ([`SpeedSlip`], docs/falsify.md): the shapes' targets
    /// are the family's shapes at full scale (|c| + a ≤ 1, no ramp: the unit slips start at 0
    /// and are slope-limited), the gains and rates [`SpeedSlip::planned`] inside `bounds`, the
    /// headroom U as [`REACH_SHARE`] says. The other channels and the noise are drawn as by
    /// [`Realization::draw`] (the stream differs from the first draw on).
    pub fn draw_speed_proportional(
        kind: RealizationKind,
        seed: u64,
        bounds: &UncertaintyBounds,
    ) -> Self {
        Self::draw_from(kind, seed, bounds, true)
    }

    /// [`Realization::draw`] (`speed` false: the original stream, unchanged) or
    /// [`Realization::draw_speed_proportional`].
    fn draw_from(
        kind: RealizationKind,
        seed: u64,
        bounds: &UncertaintyBounds,
        speed: bool,
    ) -> Self {
        let mut rng = SplitMix64::new(seed ^ 0xA5A5_5A5A_0F0F_F0F0);
        let ramp = 1.0 + 2.0 * rng.unit();
        let mut channels = [Channel {
            centre: 0.0,
            amplitude: 0.0,
            omega: 1.0,
            phase: 0.0,
            sat_gain: 0.0,
        }; 6];
        for (i, (ch, (mag, rate))) in channels.iter_mut().zip(planned_limits(bounds)).enumerate() {
            if speed && i < 2 {
                *ch = Channel::draw(kind, &mut rng, 1.0);
            } else {
                *ch = Channel::draw(kind, &mut rng, mag);
                ch.limit_rate(rate, ramp);
            }
        }
        let (noise_hold, noise_switch) = match kind {
            RealizationKind::Smooth => (1 + rng.below(200) as u32, 0),
            RealizationKind::BangBang => (0, 50 + rng.below(950) as u32),
            RealizationKind::Adversarial => (0, 0),
        };
        let nsign = |r: &mut SplitMix64| if r.unit() < 0.5 { -1.0 } else { 1.0 };
        let noise_level = [nsign(&mut rng), nsign(&mut rng)];
        let speed_slip = speed.then(|| {
            let [lo, hi] = if rng.unit() < REACH_SHARE {
                HEADROOM_REACH
            } else {
                HEADROOM_SAFE
            };
            SpeedSlip::planned(bounds, lo * (hi / lo).powf(rng.unit()))
        });
        Realization {
            kind,
            seed,
            ramp,
            channels,
            noise_level,
            noise_hold,
            noise_switch,
            speed_slip,
            start: None,
        }
    }

    /// A fresh cursor for [`Realization::sample_with_grid`] with grid spacing `dt`: the
    /// rotation (sin ω·dt, cos ω·dt) of every channel, and room for the carried phases.
    pub fn grid_plan(&self, dt: f64) -> GridPlan {
        GridPlan {
            dt,
            rot: self.channels.map(|ch| (ch.omega * dt).sin_cos()),
            carried: None,
            speed: self.speed_slip.map(|params| SpeedState {
                params,
                unit: [0.0; 2],
            }),
        }
    }

    /// The sample at t₀ (derivatives included) and the channel values q(t₀ + j·dt),
    /// j = 0..out.len(), in the order v_t, v_s, w_s, d_x, d_y, d_θ, written into `out` without
    /// allocation.
    ///
    /// The sinusoids are advanced by exact-angle rotations, and when t₀ is where the previous
    /// call's grid ended the phases are carried over, so `sin_cos` runs once per channel every
    /// [`RESYNC_PERIODS`] calls instead of once per channel per grid time (which is where the
    /// simulation would otherwise spend its time). Values equal [`Realization::slip`] at the
    /// same times up to the rounding of ≤ 64·`out.len()` rotations (about 1e−13 relative);
    /// after a resynchronization the sample at t₀ is exactly `slip(t₀)`. Derivatives are
    /// computed at t₀ only: the plant (20) needs the values, the admissibility record the sample.
    /// For a speed-proportional realization the v_t, v_s columns and fields hold the shapes'
    /// targets (unramped) until [`GridPlan::start_sample`] and [`GridPlan::steer`] replace them.
    pub fn sample_with_grid(
        &self,
        t0: f64,
        plan: &mut GridPlan,
        out: &mut [[f64; 6]],
    ) -> SlipDisturbance {
        let mut sn = [0.0f64; 6];
        let mut cs = [0.0f64; 6];
        let carried = plan.carried.take().filter(|c| {
            c.since_sync < RESYNC_PERIODS && (c.t_end - t0).abs() <= 1e-12 * t0.abs().max(1.0)
        });
        let since_sync = match carried {
            Some(c) => {
                (sn, cs) = (c.sn, c.cs);
                c.since_sync + 1
            }
            None => {
                for (i, ch) in self.channels.iter().enumerate() {
                    (sn[i], cs[i]) = (ch.omega * t0 + ch.phase).sin_cos();
                }
                0
            }
        };
        let (r0, dr0) = ramp(t0, self.ramp);
        let q0: [(f64, f64); 6] =
            std::array::from_fn(|i| self.channels[i].eval_with(sn[i], cs[i], r0, dr0));
        // Branch-free shape a_s·sin + a_b·sat(K·sin): a_b = 0 for a plain sine, a_s = 0 for a
        // bang-bang channel, which reproduces `Channel::eval_with` exactly (the unused term
        // is an exact zero).
        // Eight lanes (two of them idle) so that the loops below vectorize.
        let lane = |f: &dyn Fn(&Channel) -> f64| -> [f64; 8] {
            std::array::from_fn(|i| self.channels.get(i).map_or(0.0, f))
        };
        let centre = lane(&|ch| ch.centre);
        let amp_sine = lane(&|ch| if ch.sat_gain > 0.0 { 0.0 } else { ch.amplitude });
        let amp_bang = lane(&|ch| if ch.sat_gain > 0.0 { ch.amplitude } else { 0.0 });
        let gain = lane(&|ch| ch.sat_gain);
        // Speed-proportional targets (lanes 0, 1) are not ramped: their shapes start at 0.
        let unramped: [bool; 8] = std::array::from_fn(|i| i < 2 && plan.speed.is_some());
        let rs: [f64; 8] = std::array::from_fn(|i| plan.rot.get(i).map_or(0.0, |r| r.0));
        let rc: [f64; 8] = std::array::from_fn(|i| plan.rot.get(i).map_or(1.0, |r| r.1));
        let mut s8: [f64; 8] = std::array::from_fn(|i| sn.get(i).copied().unwrap_or(0.0));
        let mut c8: [f64; 8] = std::array::from_fn(|i| cs.get(i).copied().unwrap_or(1.0));
        let last = out.len().saturating_sub(1);
        let lanes = GridLanes {
            centre,
            amp_sine,
            amp_bang,
            gain,
            unramped,
            rs,
            rc,
        };
        if t0 >= self.ramp {
            // Past the ramp every grid time t₀ + j·dt ≥ t₀ has r = 1, and 1·q = q exactly.
            lanes.fill::<false>(out, (&mut s8, &mut c8), |_| 1.0);
        } else {
            let r_at = |j: usize| ramp(t0 + j as f64 * plan.dt, self.ramp).0;
            lanes.fill::<true>(out, (&mut s8, &mut c8), r_at);
        }
        sn.copy_from_slice(&s8[..6]);
        cs.copy_from_slice(&c8[..6]);
        plan.carried = Some(Carried {
            t_end: t0 + last as f64 * plan.dt,
            sn,
            cs,
            since_sync,
        });
        slip_from(q0)
    }

    /// Slip and disturbance (and their derivatives) at time t. For a speed-proportional
    /// realization ([`Realization::speed_slip`]) the v_t and v_s fields are the shapes'
    /// targets (dimensionless, as on the grid of [`Realization::sample_with_grid`]): the slip
    /// itself depends on the run, and only the closed loop knows it
    /// ([`GridPlan::start_sample`], [`GridPlan::steer`]).
    #[inline]
    pub fn slip(&self, t: f64) -> SlipDisturbance {
        let speed = self.speed_slip.is_some();
        slip_from(std::array::from_fn(|i| {
            let tr = if speed && i < 2 { 0.0 } else { self.ramp };
            self.channels[i].eval(t, tr)
        }))
    }
}

/// Calls of [`Realization::sample_with_grid`] between two exact `sin_cos` resynchronizations.
pub const RESYNC_PERIODS: u32 = 64;

/// The cursor of [`Realization::sample_with_grid`] (see [`Realization::grid_plan`]): the
/// per-channel rotation for the grid spacing and the phases where the last grid ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridPlan {
    dt: f64,
    rot: [(f64, f64); 6],
    carried: Option<Carried>,
    /// The speed-proportional slip generator and its unit slips' current values.
    speed: Option<SpeedState>,
}

/// The speed-proportional slip of a run: its parameters and the unit slips P₀, P₁ at the
/// current period start (0 at t = 0).
#[derive(Clone, Copy, Debug, PartialEq)]
struct SpeedState {
    params: SpeedSlip,
    unit: [f64; 2],
}

impl GridPlan {
    /// Speed-proportional slip: sets the sample's v_t = a₀·P₀ and v_s = a₁·P₁ at the current
    /// period start, and their rates to NaN until [`GridPlan::steer`] has chosen the period's
    /// slopes (a sample recorded before that is inadmissible, never silently admissible). Does
    /// nothing for time-function slip.
    pub fn start_sample(&self, sample: &mut SlipDisturbance) {
        if let Some(sp) = &self.speed {
            sample.v_t = sp.params.gain[0] * sp.unit[0];
            sample.v_s = sp.params.gain[1] * sp.unit[1];
            sample.dv_t = f64::NAN;
            sample.dv_s = f64::NAN;
        }
    }

    /// Speed-proportional slip, once the input of the coming period is known: chooses the unit
    /// slips' slopes ρᵢ ([`SpeedSlip::slope`], toward the targets at the period end, which
    /// [`Realization::sample_with_grid`] left in the grid's v_t, v_s columns), writes the slip
    /// aᵢ(Pᵢ + ρᵢτ) on the grid times into those columns, the rates aᵢρᵢ into the sample, and
    /// advances the unit slips to the period end. `v` is the true speed at the period start
    /// and `u1` the input held over the period. Does nothing for time-function slip.
    pub fn steer(&mut self, sample: &mut SlipDisturbance, grid: &mut [[f64; 6]], v: f64, u1: f64) {
        let dt = self.dt;
        let (Some(sp), Some(last)) = (&mut self.speed, grid.len().checked_sub(1)) else {
            return;
        };
        let h = last as f64 * dt;
        let p = PeriodStart { v, u1, h };
        // Each column's slope reads only that column's target at the period end, so both
        // slopes are taken before the grid is rewritten (one pass over the grid for both).
        let (a, unit) = (sp.params.gain, sp.unit);
        let rho: [f64; 2] = std::array::from_fn(|i| sp.params.slope(i, p, unit[i], grid[last][i]));
        // A u32 index converts to f64 in one instruction (the same exact integer as usize's).
        for (j, g) in (0u32..).zip(grid.iter_mut()) {
            let t = f64::from(j) * dt;
            g[0] = a[0] * (unit[0] + rho[0] * t);
            g[1] = a[1] * (unit[1] + rho[1] * t);
        }
        sp.unit = std::array::from_fn(|i| unit[i] + rho[i] * h);
        (sample.dv_t, sample.dv_s) = (a[0] * rho[0], a[1] * rho[1]);
    }
}

/// The per-lane constants of [`Realization::sample_with_grid`]'s grid loop (six channels and
/// two idle lanes, so that the loops vectorize).
struct GridLanes {
    centre: [f64; 8],
    amp_sine: [f64; 8],
    amp_bang: [f64; 8],
    gain: [f64; 8],
    unramped: [bool; 8],
    rs: [f64; 8],
    rc: [f64; 8],
}

impl GridLanes {
    /// Writes the grid values from the lanes' (sin, cos) at the first grid time, advancing them
    /// by one rotation per grid time (not past the last). `RAMPED`: each value is multiplied by
    /// the ramp r(t_j) = `r_at(j)` (1 in the unramped lanes); without it r = 1 is taken as
    /// exactly that, the product skipped (1·q = q exactly).
    #[inline(always)]
    fn fill<const RAMPED: bool>(
        &self,
        out: &mut [[f64; 6]],
        (s8, c8): (&mut [f64; 8], &mut [f64; 8]),
        r_at: impl Fn(usize) -> f64,
    ) {
        let last = out.len().saturating_sub(1);
        for (j, o) in out.iter_mut().enumerate() {
            let r = if RAMPED { r_at(j) } else { 1.0 };
            let r8: [f64; 8] = std::array::from_fn(|i| if self.unramped[i] { 1.0 } else { r });
            let mut q = [0.0f64; 8];
            for i in 0..8 {
                let sat = (self.gain[i] * s8[i]).clamp(-1.0, 1.0);
                let v = self.centre[i] + (self.amp_sine[i] * s8[i] + self.amp_bang[i] * sat);
                q[i] = if RAMPED { r8[i] * v } else { v };
            }
            o.copy_from_slice(&q[..6]);
            if j < last {
                // Advance to the next time: sin(a + b), cos(a + b).
                for i in 0..8 {
                    let s_next = s8[i] * self.rc[i] + c8[i] * self.rs[i];
                    c8[i] = c8[i] * self.rc[i] - s8[i] * self.rs[i];
                    s8[i] = s_next;
                }
            }
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Carried {
    t_end: f64,
    sn: [f64; 6],
    cs: [f64; 6],
    since_sync: u32,
}

/// The slip/disturbance record from the six channels' (q, q̇).
#[inline]
fn slip_from(q: [(f64, f64); 6]) -> SlipDisturbance {
    SlipDisturbance {
        v_t: q[0].0,
        v_s: q[1].0,
        w_s: q[2].0,
        d_x: q[3].0,
        d_y: q[4].0,
        d_theta: q[5].0,
        dv_t: q[0].1,
        dv_s: q[1].1,
        dw_s: q[2].1,
        dd_x: q[3].1,
        dd_y: q[4].1,
        dd_theta: q[5].1,
    }
}

/// The noise sequence of a realization (deterministic in the seed; values inside the box given
/// as binary64 ends already rounded inward).
#[derive(Clone, Debug)]
pub struct NoiseSequence {
    rng: SplitMix64,
    held: [f64; 2],
    left: u32,
    k: u64,
    lo: [f64; 2],
    hi: [f64; 2],
    level: [f64; 2],
    hold: u32,
    switch: u32,
}

impl NoiseSequence {
    /// The sequence of `r` inside `[lo, hi]` per axis.
    pub fn new(r: &Realization, lo: [f64; 2], hi: [f64; 2]) -> Self {
        NoiseSequence {
            rng: SplitMix64::new(r.seed ^ 0x05EE_D0F0_015E),
            held: [0.0; 2],
            left: 0,
            k: 0,
            lo,
            hi,
            level: r.noise_level,
            hold: r.noise_hold,
            switch: r.noise_switch,
        }
    }

    /// The next sample η_k.
    #[inline]
    pub fn next_sample(&mut self) -> [f64; 2] {
        let k = self.k;
        self.k += 1;
        let at = |lvl: f64, lo: f64, hi: f64| if lvl > 0.0 { hi } else { lo };
        if self.switch > 0 {
            let flip = (k / u64::from(self.switch)) % 2 == 1;
            return [0, 1].map(|i| {
                let l = if flip { -self.level[i] } else { self.level[i] };
                at(l, self.lo[i], self.hi[i])
            });
        }
        if self.hold == 0 {
            return [0, 1].map(|i| at(self.level[i], self.lo[i], self.hi[i]));
        }
        if self.left == 0 {
            self.left = self.hold;
            for i in 0..2 {
                self.held[i] = self.rng.uniform(self.lo[i], self.hi[i]);
            }
        }
        self.left -= 1;
        self.held
    }
}

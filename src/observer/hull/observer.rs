//! The run-time error-hull observer (`proofs/error-hull.md` §2, §6, §7): σ̂ in binary64, the
//! enclosed rounding residual checked against its budget, the certified half-width looked up
//! (constant Δ boxes) or propagated by the majorant (time-varying boxes), and a certified box
//! over each sample period.

use super::design::HullDesign;
use super::discrete::centred;
use super::majorant::MajorantState;
use super::small::SmallKernel;
use super::tables::{pred, up};
use crate::interval::{point, Ends, IMat, Interval, SparseMat};
use crate::observer::spec::RBox;
use crate::observer::{IntervalObserver, ObserverError};
use std::sync::Arc;
use thiserror::Error;

/// How the Δ boxes given to [`HullObserver::step`] are accounted for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum DeltaMode {
    /// Every period's box has a radius (about its own centre) at most the design radius; the
    /// envelope is the certified design table. A wider box is an error.
    Constant,
    /// Any finite box per period; the Δ part of the width follows the verified majorant
    /// recursion (the design must carry one).
    TimeVarying,
}

/// Why a step (or the observer) was refused. The state is left unchanged on an error (except
/// [`HullStepError::NonFinite`] for the half-width, which marks it invalid).
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum HullStepError {
    /// [`DeltaMode::TimeVarying`] needs a design with a verified majorant.
    #[error("time-varying Delta boxes need a design with a verified majorant")]
    NoMajorant,
    /// The enclosed rounding residual of the σ̂ update left its budget [−r_ρ, r_ρ].
    #[error("rounding residual [{lo}, {hi}] of component {component} exceeds the budget {budget}")]
    ResidualBudget {
        /// Component of σ.
        component: usize,
        /// Lower end of the enclosed residual.
        lo: f64,
        /// Upper end.
        hi: f64,
        /// r_ρ.
        budget: f64,
    },
    /// A Δ box is wider than the design radius ([`DeltaMode::Constant`]).
    #[error("Delta box {channel} has radius {radius} > design radius {design}")]
    DeltaRadius {
        /// Δ channel.
        channel: usize,
        /// Its radius about its centre (rounded up).
        radius: f64,
        /// The design radius.
        design: f64,
    },
    /// A measurement, input, Δ box or result is not finite.
    #[error("non-finite {what}")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
    },
    /// The σ(0) box given to [`HullObserver::initial_state`] is wider than the design box;
    /// the state's envelope is the whole space and it cannot be stepped.
    #[error("the sigma(0) box is wider than the design box; no certified envelope")]
    InitialBoxTooWide,
    /// C·(envelope) and y − [η] do not intersect: the data contradict the bounds.
    #[error("measurement {output} = {y} is inconsistent with the envelope and the noise box")]
    Inconsistent {
        /// Output index.
        output: usize,
        /// The measurement.
        y: f64,
    },
}

/// The state at sample k: σ̂_k, the certified half-width H_k and the box over the last period.
#[derive(Clone, Debug, PartialEq)]
pub struct HullState {
    k: u64,
    sigma_hat: Vec<f64>,
    half: Vec<f64>,
    period: Vec<Interval>,
    valid: bool,
    majorant: Option<MajorantState>,
}

impl HullState {
    /// The sample index k.
    pub fn index(&self) -> u64 {
        self.k
    }

    /// σ̂_k (binary64).
    pub fn sigma_hat(&self) -> &[f64] {
        &self.sigma_hat
    }

    /// The certified half-width H_k: σ(t_k) ∈ σ̂_k + [−H_k, H_k].
    pub fn half_width(&self) -> &[f64] {
        &self.half
    }

    /// A box containing σ(t) for every t in the last period [t_{k−1}, t_k] (the whole space
    /// before the first step).
    pub fn period_enclosure(&self) -> &[Interval] {
        &self.period
    }

    /// `false` when the σ(0) box was wider than the design box.
    pub fn is_valid(&self) -> bool {
        self.valid
    }
}

/// The sampled-data Luenberger observer with the certified error-hull envelope.
#[derive(Clone, Debug)]
pub struct HullObserver {
    design: Arc<HullDesign>,
    mode: DeltaMode,
    ws: Work,
    /// The fixed-shape step of n = 2, m = 1, p = 1 (the same values as the general step).
    small: Option<SmallKernel>,
}

/// The compiled matrices of the hot loop (outward kernel of `crate::interval::fast`) and the
/// workspace; everything allocated once in [`HullObserver::new`].
#[derive(Clone, Debug)]
struct Work {
    /// [Φ | Γ_B | L_d] (n × (n + m + p)): the residual.
    resid: SparseMat,
    /// [C] (p × n).
    c: SparseMat,
    /// [e^{[0,h]A} | [0, h]·e^{[0,h]A}B] (n × (n + m)): the period box.
    period: SparseMat,
    innov: Vec<f64>,
    next: Vec<f64>,
    centre: Vec<f64>,
    radius: Vec<f64>,
    /// [σ̂; v + δc; y − η̃_c − Cσ̂] as outward intervals.
    w: Vec<Ends>,
    cx: Vec<Ends>,
    rho: Vec<Ends>,
    /// [S_k; v + [Δ]].
    w_box: Vec<Ends>,
    out_box: Vec<Ends>,
    s: Vec<Interval>,
}

/// [M₁ | M₂ | …] for interval matrices with the same number of rows.
fn hcat(blocks: &[&IMat]) -> IMat {
    let rows = blocks.first().map_or(0, |b| b.rows());
    let cols: usize = blocks.iter().map(|b| b.cols()).sum();
    let mut data = Vec::with_capacity(rows * cols);
    for i in 0..rows {
        for b in blocks {
            data.extend_from_slice(b.row(i));
        }
    }
    IMat::from_vec(rows, cols, data)
}

impl HullObserver {
    /// An observer for a certified design. Errors if `mode` needs a majorant the design lacks.
    pub fn new(design: Arc<HullDesign>, mode: DeltaMode) -> Result<Self, HullStepError> {
        if mode == DeltaMode::TimeVarying && design.majorant.is_none() {
            return Err(HullStepError::NoMajorant);
        }
        let d = &design.disc;
        let (n, m, p) = (d.n, d.m, d.p);
        let h0 = point(0.0).convex_hull(d.h);
        let compile = |x: &IMat| {
            SparseMat::compile(x).ok_or(HullStepError::NonFinite {
                what: "observer matrices",
            })
        };
        let ze = |k: usize| vec![Ends::point(0.0); k];
        let ws = Work {
            resid: compile(&hcat(&[&d.phi, &d.gamma_b, &d.l_d]))?,
            c: compile(&d.c)?,
            period: compile(&hcat(&[&d.e_s, &d.e_b.scale(h0)]))?,
            innov: vec![0.0; p],
            next: vec![0.0; n],
            centre: vec![0.0; m],
            radius: vec![0.0; m],
            w: ze(n + m + p),
            cx: ze(p),
            rho: ze(n),
            w_box: ze(n + m),
            out_box: ze(n),
            s: vec![point(0.0); n],
        };
        let small = SmallKernel::new(&design, (&ws.resid, &ws.c, &ws.period));
        Ok(HullObserver {
            mode,
            ws,
            design,
            small,
        })
    }

    /// The design.
    pub fn design(&self) -> &HullDesign {
        &self.design
    }

    /// The state at t = 0: σ̂₀ the centre of `sigma0`, H₀ = r₀ of the design. If `sigma0` is
    /// wider than the design box (radius about its centre), the state is marked invalid: its
    /// envelope is the whole space (still an enclosure) and stepping it is an error.
    pub fn initial_state(&self, sigma0: &RBox) -> HullState {
        let d = &self.design;
        let n = d.disc.n;
        let cb = centred(sigma0);
        let valid = sigma0.len() == n
            && cb
                .radius
                .iter()
                .zip(&d.radii.initial)
                .all(|(r, r0)| r <= r0);
        let mut st = HullState {
            k: 0,
            sigma_hat: if sigma0.len() == n {
                cb.centre
            } else {
                vec![0.0; n]
            },
            half: vec![0.0; n],
            period: vec![Interval::ENTIRE; n],
            valid,
            majorant: match self.mode {
                DeltaMode::TimeVarying => d.majorant.as_ref().map(|mj| mj.new_state()),
                _ => None,
            },
        };
        self.update_half(&mut st);
        st
    }

    /// H_k for the state's k and mode (table or majorant), rounded up.
    fn update_half(&self, st: &mut HullState) {
        let d = &self.design;
        match (&self.mode, &st.majorant, &d.majorant) {
            (DeltaMode::TimeVarying, Some(ms), Some(mj)) => {
                let n = d.disc.n;
                let fixed = match usize::try_from(st.k) {
                    Ok(k) if k < d.tables.lags => &d.tables.fixed[k * n..(k + 1) * n],
                    _ => &d.fixed_after[..],
                };
                st.half.copy_from_slice(fixed);
                mj.add_radius(ms, &mut st.half);
            }
            _ => st.half.copy_from_slice(d.half_width(st.k)),
        }
    }

    /// The envelope σ̂_k + [−H_k, H_k] (outward), written into `out` (n). Contains σ(t_k)
    /// for every admissible σ(0), Δ signal and η sequence (`proofs/error-hull.md` Theorem 1).
    pub fn sigma_envelope(&self, state: &HullState, out: &mut [Interval]) {
        for ((o, s), h) in out.iter_mut().zip(&state.sigma_hat).zip(&state.half) {
            *o = if state.valid {
                point(*s) + Interval::try_from((-h, *h)).unwrap_or(Interval::ENTIRE)
            } else {
                Interval::ENTIRE
            };
        }
    }

    /// Checks that C·(envelope) meets y − [η̲, η̄] in every output (docs/design.md §9, consistency):
    /// if not, the data contradict the bounds. Does not change the state.
    pub fn check_measurement(&self, state: &HullState, y: &[f64]) -> Result<(), HullStepError> {
        let d = &self.design;
        let n = d.disc.n;
        for (o, yo) in y.iter().enumerate().take(d.disc.p) {
            let mut cx = point(0.0);
            for i in 0..n {
                let e = point(state.sigma_hat[i])
                    + Interval::try_from((-state.half[i], state.half[i]))
                        .unwrap_or(Interval::ENTIRE);
                cx += d.disc.c[(o, i)] * e;
            }
            let lo = crate::interval::from_rational(&d.spec.noise.lower[o]);
            let hi = crate::interval::from_rational(&d.spec.noise.upper[o]);
            let meas = point(*yo) - lo.convex_hull(hi);
            if state.valid && cx.intersection(meas).is_empty() {
                return Err(HullStepError::Inconsistent { output: o, y: *yo });
            }
        }
        Ok(())
    }
}

impl HullObserver {
    /// One period [t_k, t_k + h]: measurement `y` (p) at t_k, held input `v` (m), the Δ box
    /// `delta` (m) valid on the period. No allocation.
    ///
    /// σ̂ is driven by the centre δc_k of `delta` and the centre η_c of the noise box; the
    /// rounding residual ρ_k of the binary64 update is enclosed and must lie in [−r_ρ, r_ρ];
    /// the box over the period is stored in the state. If σ(t_k) ∈ σ̂_k ± H_k, Δ(t) ∈ `delta`
    /// on the period and η_k is in the noise box, then σ(t_{k+1}) ∈ σ̂_{k+1} ± H_{k+1} and
    /// σ(t) lies in the period box on [t_k, t_{k+1}]. On an error the state is unchanged,
    /// except for a non-finite half-width (an overflow), which marks the state invalid.
    pub fn step(
        &mut self,
        state: &mut HullState,
        y: &[f64],
        v: &[f64],
        delta: &[Interval],
    ) -> Result<(), HullStepError> {
        let (n, m, p) = (self.design.disc.n, self.design.disc.m, self.design.disc.p);
        assert!(
            y.len() == p && v.len() == m && delta.len() == m && state.sigma_hat.len() == n,
            "HullObserver::step: shape"
        );
        if !state.valid {
            return Err(HullStepError::InitialBoxTooWide);
        }
        if !(y.iter().chain(v).all(|x| x.is_finite())) {
            return Err(HullStepError::NonFinite {
                what: "measurement or input",
            });
        }
        self.delta_centres(delta)?;
        if let Some(kernel) = &self.small {
            let ins = ((y[0], v[0]), (delta[0], self.ws.centre[0]));
            let out = kernel.step((&state.sigma_hat, &state.half), ins.0, ins.1)?;
            // Commit.
            state.sigma_hat.copy_from_slice(&out.next);
            state.period.copy_from_slice(&out.period);
        } else {
            self.float_update(state, y, v);
            self.check_residual(state, y, v)?;
            self.period_box(state, v, delta)?;
            // Commit.
            state.sigma_hat.copy_from_slice(&self.ws.next);
            std::mem::swap(&mut state.period, &mut self.ws.s);
        }
        if let (Some(ms), Some(mj)) = (state.majorant.as_mut(), self.design.majorant.as_ref()) {
            mj.push(ms, &self.ws.radius);
        }
        state.k += 1;
        self.update_half(state);
        if !state.half.iter().all(|x| x.is_finite()) {
            // Only an overflow of the majorant sums (radii near f64::MAX) gets here, after the
            // state was advanced: it is marked invalid, so its envelope is the whole space.
            state.valid = false;
            return Err(HullStepError::NonFinite { what: "half-width" });
        }
        Ok(())
    }

    /// δc_k (binary64 midpoints) and radii about them (rounded up); checks the design radius
    /// in [`DeltaMode::Constant`].
    fn delta_centres(&mut self, delta: &[Interval]) -> Result<(), HullStepError> {
        for (c, dl) in delta.iter().enumerate() {
            if !dl.is_common_interval() {
                return Err(HullStepError::NonFinite { what: "Delta box" });
            }
            let mid = dl.mid();
            let below = (point(mid) - point(dl.inf())).sup();
            let above = (point(dl.sup()) - point(mid)).sup();
            let r = below.max(above);
            let design = self.design.radii.delta[c];
            if self.mode == DeltaMode::Constant && r > design {
                return Err(HullStepError::DeltaRadius {
                    channel: c,
                    radius: r,
                    design,
                });
            }
            self.ws.centre[c] = mid;
            self.ws.radius[c] = r;
        }
        Ok(())
    }

    /// σ̂_{k+1} = Φ̃σ̂ + Γ̃_B(v + δc) + L̃_d(y − η̃_c − C̃σ̂) in plain binary64 (into `ws.next`).
    fn float_update(&mut self, st: &HullState, y: &[f64], v: &[f64]) {
        let d = &self.design.disc;
        let (n, m, p) = (d.n, d.m, d.p);
        let eta = &self.design.noise.centre;
        for o in 0..p {
            let cx: f64 = (0..n).map(|i| d.c_f[o * n + i] * st.sigma_hat[i]).sum();
            self.ws.innov[o] = y[o] - eta[o] - cx;
        }
        for i in 0..n {
            let mut acc = 0.0;
            for l in 0..n {
                acc += d.phi_f[i * n + l] * st.sigma_hat[l];
            }
            for c in 0..m {
                acc += d.gamma_b_f[i * m + c] * (v[c] + self.ws.centre[c]);
            }
            for o in 0..p {
                acc += d.l_d_f[i * p + o] * self.ws.innov[o];
            }
            self.ws.next[i] = acc;
        }
    }

    /// Encloses ρ_k = Φσ̂ + Γ_B(v + δc) + L_d(y − η̃_c − Cσ̂) − σ̂_{k+1} (exact matrices, the
    /// binary64 values as given; outward kernel of `crate::interval::fast`, inputs finite) and
    /// checks it against the budget.
    fn check_residual(
        &mut self,
        st: &HullState,
        y: &[f64],
        v: &[f64],
    ) -> Result<(), HullStepError> {
        let d = &self.design;
        let (n, m) = (d.disc.n, d.disc.m);
        let ws = &mut self.ws;
        if !ws.next.iter().all(|x| x.is_finite()) {
            return Err(HullStepError::NonFinite { what: "sigma_hat" });
        }
        let (wx, rest) = ws.w.split_at_mut(n);
        let (wu, wi) = rest.split_at_mut(m);
        for (e, x) in wx.iter_mut().zip(&st.sigma_hat) {
            *e = Ends::point(*x);
        }
        for ((e, vc), dc) in wu.iter_mut().zip(v).zip(&ws.centre) {
            *e = Ends::point(*vc) + Ends::point(*dc);
        }
        ws.c.mul_vec_into(wx, &mut ws.cx);
        for (((e, yo), eta), cx) in wi.iter_mut().zip(y).zip(&d.noise.centre).zip(&ws.cx) {
            *e = Ends::point(*yo) - Ends::point(*eta) - *cx;
        }
        ws.resid.mul_vec_into(&ws.w, &mut ws.rho);
        residual_within(&ws.rho, &ws.next, &d.radii.residual)
    }

    /// The box over [t_k, t_k + h] into `ws.s` (`proofs/error-hull.md` §7): for s ∈ [0, h],
    /// σ(t_k + s) = e^{As}σ(t_k) + ∫₀ˢ e^{Aθ}B u(t_k + s − θ) dθ with u = v + Δ ∈ U, and the
    /// integral is s times a mean of values in the convex box [e^{[0,h]A}B]·U, so
    /// σ(t_k + s) ∈ [e^{[0,h]A}]·S_k + ([0, h]·[e^{[0,h]A}B])·U, S_k = σ̂_k ± H_k (s·E·u =
    /// (s·E)·u and s·E lies in the interval matrix [0, h]·[E]).
    fn period_box(
        &mut self,
        st: &HullState,
        v: &[f64],
        delta: &[Interval],
    ) -> Result<(), HullStepError> {
        let n = self.design.disc.n;
        let ws = &mut self.ws;
        let (wx, wu) = ws.w_box.split_at_mut(n);
        for ((e, c), h) in wx.iter_mut().zip(&st.sigma_hat).zip(&st.half) {
            *e = Ends::point(*c) + Ends { lo: -h, hi: *h };
        }
        for (e, (vc, dc)) in wu.iter_mut().zip(v.iter().zip(delta)) {
            *e = Ends::point(*vc) + Ends::of(*dc);
        }
        if !ws.w_box.iter().all(|e| e.is_finite()) {
            return Err(HullStepError::NonFinite {
                what: "period box input",
            });
        }
        ws.period.mul_vec_into(&ws.w_box, &mut ws.out_box);
        for (s, e) in ws.s.iter_mut().zip(&ws.out_box) {
            if !e.is_finite() {
                return Err(HullStepError::NonFinite { what: "period box" });
            }
            *s = e.to_interval();
        }
        Ok(())
    }
}

impl HullObserver {
    /// Convenience: runs over whole sequences from the σ(0) box and returns the envelope at
    /// t₀, …, t_K (K = `ys.len()`). Allocates the output; the embedded form is
    /// [`HullObserver::step`].
    pub fn run(
        &mut self,
        sigma0: &RBox,
        ys: &[Vec<f64>],
        vs: &[Vec<f64>],
        deltas: &[Vec<Interval>],
    ) -> Result<Vec<Vec<Interval>>, HullStepError> {
        let n = self.design.disc.n;
        let mut st = self.initial_state(sigma0);
        let mut env = vec![point(0.0); n];
        self.sigma_envelope(&st, &mut env);
        let mut out = vec![env.clone()];
        for ((y, v), dl) in ys.iter().zip(vs).zip(deltas) {
            self.step(&mut st, y, v, dl)?;
            self.sigma_envelope(&st, &mut env);
            out.push(env.clone());
        }
        Ok(out)
    }
}

impl IntervalObserver for HullObserver {
    type State = HullState;

    fn init(&self, sigma0: &RBox) -> HullState {
        self.initial_state(sigma0)
    }

    fn step(
        &mut self,
        state: &mut HullState,
        y: &[f64],
        v: &[f64],
        delta: &[Interval],
    ) -> Result<(), ObserverError> {
        HullObserver::step(self, state, y, v, delta).map_err(ObserverError::Hull)
    }

    fn sigma_bounds(&self, state: &HullState, lo: &mut [f64], hi: &mut [f64]) {
        let n = state.sigma_hat.len();
        let (lo, hi) = (&mut lo[..n], &mut hi[..n]);
        if !state.valid {
            lo.fill(f64::NEG_INFINITY);
            hi.fill(f64::INFINITY);
            return;
        }
        let centre_half = state.sigma_hat.iter().zip(&state.half);
        for ((l, u), (s, h)) in lo.iter_mut().zip(hi.iter_mut()).zip(centre_half) {
            *l = pred(s - h);
            *u = up(*s, *h);
        }
    }
}

/// The residual check of one step: for every component i, the enclosure `rho[i]` of the exact
/// update less the stored binary64 `next[i]` lies in [−budget[i], budget[i]] (r_ρ,
/// `proofs/error-hull.md`); the first component that does not is the error. One subtraction
/// (outward) and two comparisons per component, shared by the general and the fixed-shape step.
#[inline(always)]
pub(super) fn residual_within(
    rho: &[Ends],
    next: &[f64],
    budget: &[f64],
) -> Result<(), HullStepError> {
    for (i, (r, nx)) in rho.iter().zip(next).enumerate() {
        let r = *r - Ends::point(*nx);
        // Indexed, not zipped: a budget shorter than the state is a broken design and panics
        // rather than leaving a component unchecked.
        let budget = budget[i];
        if !(r.lo >= -budget && r.hi <= budget) {
            return Err(HullStepError::ResidualBudget {
                component: i,
                lo: r.lo,
                hi: r.hi,
                budget,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{DeltaMode, HullObserver, HullState};
    use crate::interval::{interval_or_entire, Interval};
    use crate::observer::hull::{certify_hull, HullSettings};
    use crate::sim::{axis_hull_spec, Scenario};
    use std::sync::Arc;

    /// The state's values as bit patterns (σ̂, H, the period box's ends, k, validity).
    fn bits(st: &HullState) -> Vec<u64> {
        let ends = st.period.iter().flat_map(|i| [i.inf(), i.sup()]);
        let vals = st.sigma_hat.iter().chain(&st.half).copied().chain(ends);
        vals.map(f64::to_bits)
            .chain([st.k, u64::from(st.valid)])
            .collect()
    }

    /// The fixed-shape step of the robot's axes (n = 2, m = 1, p = 1) gives the general step's
    /// state bit for bit, and the same errors, over a run with varying y, v and Δ boxes
    /// (one of them not finite).
    #[test]
    fn small_kernel_matches_the_general_step() {
        let spec = axis_hull_spec(&Scenario::certified(1), 0);
        let design = Arc::new(certify_hull(&spec, &HullSettings::default()).expect("design"));
        let mut fast = HullObserver::new(design.clone(), DeltaMode::TimeVarying).expect("obs");
        assert!(fast.small.is_some(), "the robot's axis has the fixed shape");
        let mut general = fast.clone();
        general.small = None;
        let mut a = fast.initial_state(&spec.initial);
        let mut b = a.clone();
        for k in 0..400u32 {
            let t = f64::from(k) * 0.01;
            let y = [0.3 * t.sin() + 1e-3 * (7.0 * t).cos()];
            let v = [0.5 * (1.3 * t).cos()];
            let delta = if k == 200 {
                [Interval::ENTIRE]
            } else {
                let c = 0.2 * (0.7 * t).sin();
                [interval_or_entire(c - 0.05 - 0.01 * t, c + 0.04)]
            };
            let (ra, rb) = (
                fast.step(&mut a, &y, &v, &delta),
                general.step(&mut b, &y, &v, &delta),
            );
            assert_eq!(ra, rb, "step {k}");
            assert_eq!(bits(&a), bits(&b), "step {k}");
        }
    }
}

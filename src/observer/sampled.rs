//! The certified sampled-data interval observer (DESIGN.md §4, errata E1, E2, E12).
//!
//! In the coordinates Z = Gσ with E = G(A − LC)G⁻¹ Metzler, the true state satisfies exactly
//!
//! ```text
//! Ż = E Z + G L x(t) + G B (v_k + Δ(t)),      x(t) = Cσ(t),
//! ```
//!
//! and over one period [t_k, t_k + h] (zero-order hold on v_k, y_k = Cσ(t_k) + η_k):
//!
//! ```text
//! Z(t_k + h) ∈ [Φ]·[Z_k] + [Γ₀]·[a_k] + [Γ₁]·[b_k],
//! [a_k] = GL·(y_k − [η]) + GB·(v_k + [Δ]_k),   [b_k] = GL·[ẋ]_k,
//! ```
//!
//! with [ẋ]_k ⊇ {Cσ̇(t) : t ∈ [t_k, t_k + h]} = CA·S + CB·(v_k + [Δ]_k) from an a-priori
//! enclosure S of σ over the step (one verified Picard/inflation step). The inclusion uses
//! e^{E(h−s)} ≥ 0 (E Metzler) and s ≥ 0; the induction is in `proofs/observer.md`. All
//! arithmetic is outward-rounded interval arithmetic; the hot loop [`SampledObserver::step`]
//! allocates nothing.

use super::design::Design;
use super::spec::RBox;
use crate::exact::{RMat, Rational};
use crate::interval::{
    from_rational, point, sampled_data_matrices, EndsR, IMat, Interval, SparseMat,
};
use thiserror::Error;

/// Why an observer could not be built or stepped.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum ObserverError {
    /// Inconsistent dimensions.
    #[error("dimension mismatch: {0}")]
    Dimension(String),
    /// E is not certified Metzler (the sampled-data inclusion needs e^{Et} ≥ 0).
    #[error("E is not certified Metzler; the observer would not be sound")]
    NotMetzler,
    /// Matrix-exponential enclosure failed.
    #[error("enclosure of e^(Eh) failed: {0}")]
    Expm(String),
    /// No a-priori enclosure over the step could be verified (step too long for the dynamics).
    #[error("no a-priori enclosure of the state over one step could be verified")]
    NoAprioriEnclosure,
    /// The error-hull observer refused a step ([`super::hull::HullStepError`]).
    #[error("error-hull observer: {0}")]
    Hull(super::hull::HullStepError),
}

/// The observer's state: the box [Z̲_k, Z̄_k] as an interval vector.
#[derive(Clone, Debug, PartialEq)]
pub struct ObserverState {
    /// Z box, one interval per coordinate.
    pub z: Vec<Interval>,
}

/// The certified sampled-data observer for one LTI plant (any n, m, p).
#[derive(Clone, Debug)]
pub struct SampledObserver {
    n: usize,
    m: usize,
    p: usize,
    h: Interval,
    a: IMat,
    b: IMat,
    ca: IMat,
    cb: IMat,
    r: IMat,
    g: IMat,
    gl: IMat,
    gb: IMat,
    phi: IMat,
    gamma0: IMat,
    gamma1: IMat,
    noise: Vec<Interval>,
    ws: Workspace,
    /// The same step compiled for the fast kernel (`None` if a matrix has an unbounded entry).
    fast: Option<Box<FastStep<true>>>,
    /// The same kernel in round-to-nearest (benchmark baseline, [`Self::with_nearest_rounding`]).
    nearest: Option<Box<FastStep<false>>>,
}

/// The step compiled for the fast kernel (`proofs/fast-kernel.md`): the formulas of the inari
/// path on [`Ends`], one rounding per term, with the constant matrices of the last line fused:
///
/// ```text
/// S ⊇ S_k + [0, h]·([A | B]·[S; U])                    (Picard, as in `picard`)
/// [ẋ] = [CA | CB]·[S; U]
/// Z_{k+1} ∈ [Φ | Γ₀GL | Γ₀ | Γ₁]·[Z_k; y − [η]; GB·U; GL·[ẋ]]
/// ```
///
/// Only factors that are constant over the period are fused: GL(y_k − η_k) is, so
/// Γ₀·GL(y − η) = (Γ₀GL)(y − η) and [Γ₀GL] ∋ Γ₀*·GL for every Γ₀* ∈ [Γ₀]. GB·Δ(s) and
/// GL·ẋ(s) vary within the period; they stay boxes in Z coordinates, multiplied by Γ₀, Γ₁ as
/// the proof needs (e^{E(h−s)} ≥ 0 acting on a box). Fusing Γ₀·GB would be unsound when E is not
/// diagonal: e^{E(h−s)}GB can change sign with s.
#[derive(Clone, Debug)]
struct FastStep<const O: bool> {
    n: usize,
    p: usize,
    r: SparseMat,
    /// [A | B].
    ab: SparseMat,
    /// [CA | CB].
    cab: SparseMat,
    gb: SparseMat,
    gl: SparseMat,
    /// [Φ | Γ₀GL | Γ₀ | Γ₁].
    fused: SparseMat,
    noise: Vec<EndsR<O>>,
    /// Upper end of the enclosure of h (the step's time interval is [0, h] ⊆ [0, h_sup]).
    h_sup: f64,
    sk: Vec<EndsR<O>>,
    s: Vec<EndsR<O>>,
    s_next: Vec<EndsR<O>>,
    f: Vec<EndsR<O>>,
    /// [S; U] (Picard and [ẋ]).
    su: Vec<EndsR<O>>,
    /// U.
    u: Vec<EndsR<O>>,
    /// [ẋ].
    xdot: Vec<EndsR<O>>,
    /// [Z; y − η; GB·U; GL·ẋ].
    w: Vec<EndsR<O>>,
    znew: Vec<EndsR<O>>,
}

/// [M₁ | M₂ | …] for matrices with the same number of rows.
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

impl<const O: bool> FastStep<O> {
    fn compile(o: &SampledObserver) -> Option<Self> {
        let (n, m, p) = (o.n, o.m, o.p);
        let noise: Vec<EndsR<O>> = o.noise.iter().map(|x| EndsR::<O>::of(*x)).collect();
        if !noise.iter().all(|e| e.is_finite()) || !o.h.sup().is_finite() {
            return None;
        }
        let g0gl = o.gamma0.mul(&o.gl);
        let z = |k: usize| vec![EndsR::<O>::point(0.0); k];
        Some(FastStep::<O> {
            n,
            p,
            r: SparseMat::compile(&o.r)?,
            ab: SparseMat::compile(&hcat(&[&o.a, &o.b]))?,
            cab: SparseMat::compile(&hcat(&[&o.ca, &o.cb]))?,
            gb: SparseMat::compile(&o.gb)?,
            gl: SparseMat::compile(&o.gl)?,
            fused: SparseMat::compile(&hcat(&[&o.phi, &g0gl, &o.gamma0, &o.gamma1]))?,
            noise,
            h_sup: o.h.sup(),
            sk: z(n),
            s: z(n),
            s_next: z(n),
            f: z(n),
            su: z(n + m),
            u: z(m),
            xdot: z(p),
            w: z(n + p + n + n),
            znew: z(n),
        })
    }

    /// The step of [`SampledObserver::step`] on finite inputs; `false` (state untouched) if an
    /// input is not finite, no a-priori enclosure was found or a result end is not finite, so
    /// that the caller can take the inari path.
    fn step(&mut self, z: &mut [Interval], y: &[f64], v: &[f64], delta: &[Interval]) -> bool {
        let (n, p) = (self.n, self.p);
        // w = [Z; y − η; GB·U; GL·ẋ] (the last two blocks filled below).
        let (wz, rest) = self.w.split_at_mut(n);
        let (wy, rest) = rest.split_at_mut(p);
        let (wgbu, _) = rest.split_at_mut(n);
        for (e, x) in wz.iter_mut().zip(z.iter()) {
            *e = EndsR::<O>::of(*x);
        }
        for ((ym, yi), eta) in wy.iter_mut().zip(y).zip(&self.noise) {
            *ym = EndsR::<O>::point(*yi) - *eta;
        }
        for ((u, vi), d) in self.u.iter_mut().zip(v).zip(delta) {
            *u = EndsR::<O>::point(*vi) + EndsR::<O>::of(*d);
        }
        let finite = wz
            .iter()
            .chain(wy.iter())
            .chain(&self.u)
            .all(|e| e.is_finite());
        if !finite {
            return false;
        }
        self.gb.mul_vec_into(&self.u, wgbu);
        copy(&mut self.su[n..], &self.u);
        self.r.mul_vec_into(wz, &mut self.sk);
        if !self.picard() {
            return false;
        }
        copy(&mut self.su[..n], &self.s);
        self.cab.mul_vec_into(&self.su, &mut self.xdot);
        self.gl.mul_vec_into(&self.xdot, &mut self.w[n + p + n..]);
        self.fused.mul_vec_into(&self.w, &mut self.znew);
        if !self.znew.iter().all(|e| e.is_finite()) {
            return false;
        }
        for (x, e) in z.iter_mut().zip(&self.znew) {
            *x = e.to_interval();
        }
        true
    }

    /// Ends of the σ envelope R·[Z] (finite Z only; `false` otherwise). Small n: on the stack.
    fn sigma_bounds(&self, z: &[Interval], lo: &mut [f64], hi: &mut [f64]) -> bool {
        const SMALL: usize = 8;
        let n = z.len();
        if n > SMALL {
            return false;
        }
        let mut ze = [EndsR::<O>::point(0.0); SMALL];
        let mut out = [EndsR::<O>::point(0.0); SMALL];
        for (e, x) in ze.iter_mut().zip(z) {
            *e = EndsR::<O>::of(*x);
            if !e.is_finite() {
                return false;
            }
        }
        self.r.mul_vec_into(&ze[..n], &mut out[..n]);
        for (i, e) in out[..n].iter().enumerate() {
            lo[i] = e.lo;
            hi[i] = e.hi;
        }
        true
    }

    /// [`picard`] on [`Ends`]: finds S with S_k + [0, h]·([A | B]·[S; U]) ⊆ S and leaves
    /// S_k + [0, h]·([A | B]·[S; U]) in `self.s` (`self.su` holds U in its last m entries).
    fn picard(&mut self) -> bool {
        let FastStep::<O> {
            n,
            ab,
            sk,
            s,
            s_next,
            f,
            su,
            h_sup,
            ..
        } = self;
        let (n, h) = (*n, *h_sup);
        let mut eval = |x: &[EndsR<O>], out: &mut [EndsR<O>]| {
            copy(&mut su[..n], x);
            ab.mul_vec_into(su, f);
            for ((o, fi), ski) in out.iter_mut().zip(f.iter()).zip(sk.iter()) {
                *o = *ski + fi.scale_from_zero(h);
            }
        };
        eval(sk, s);
        for _ in 0..12 {
            for x in s.iter_mut() {
                *x = inflate(*x);
            }
            eval(s, s_next);
            let done = s_next.iter().zip(s.iter()).all(|(n, o)| n.subset(*o));
            copy(s, s_next);
            if done {
                return true;
            }
        }
        false
    }
}

/// `dst = src` element by element (for the tiny vectors of the hot loop, cheaper than the
/// `memmove` call `copy_from_slice` becomes).
#[inline(always)]
fn copy<const O: bool>(dst: &mut [EndsR<O>], src: &[EndsR<O>]) {
    for (d, s) in dst.iter_mut().zip(src) {
        *d = *s;
    }
}

/// The Picard candidate's inflation S ← S + (0.1·rad(S) + tiny)·[−1, 1]. Any inflation is
/// sound: only the verified inclusion of the next iterate matters.
#[inline]
fn inflate<const O: bool>(x: EndsR<O>) -> EndsR<O> {
    let eps = 0.05 * (x.hi - x.lo) + 1e-300 + 1e-15 * x.lo.abs().max(x.hi.abs());
    EndsR::<O> {
        lo: x.lo - eps,
        hi: x.hi + eps,
    }
}

#[derive(Clone, Debug)]
struct Workspace {
    sk: Vec<Interval>,
    s: Vec<Interval>,
    s_next: Vec<Interval>,
    f: Vec<Interval>,
    bu: Vec<Interval>,
    u: Vec<Interval>,
    ymeas: Vec<Interval>,
    xdot: Vec<Interval>,
    abox: Vec<Interval>,
    bbox: Vec<Interval>,
    znew: Vec<Interval>,
}

/// Exact inputs of a sampled-data observer (for building one outside a spec, e.g. per robot axis).
#[derive(Clone, Debug)]
pub struct ObserverMatrices<'a> {
    /// A (n×n).
    pub a: &'a RMat,
    /// B (n×m).
    pub b: &'a RMat,
    /// C (p×n).
    pub c: &'a RMat,
    /// L (n×p).
    pub l: &'a RMat,
    /// G (n×n), with E = G(A−LC)G⁻¹ certified Metzler.
    pub g: &'a RMat,
    /// Sample period h > 0.
    pub h: &'a Rational,
    /// Noise box [η̲, η̄] (length p).
    pub noise: &'a RBox,
}

impl SampledObserver {
    /// Builds the observer from a certified design. Fails unless E is exactly Metzler.
    pub fn from_design(
        design: &Design,
        a: &RMat,
        b: &RMat,
        c: &RMat,
        h: &Rational,
        noise: &RBox,
    ) -> Result<Self, ObserverError> {
        Self::new(&ObserverMatrices {
            a,
            b,
            c,
            l: &design.l,
            g: &design.g,
            h,
            noise,
        })
    }

    /// Builds the observer from exact matrices; checks E = G(A − LC)G⁻¹ Metzler exactly.
    pub fn new(mx: &ObserverMatrices<'_>) -> Result<Self, ObserverError> {
        let dim = |e: crate::exact::ExactError| ObserverError::Dimension(e.to_string());
        let n = mx.a.rows();
        let (m, p) = (mx.b.cols(), mx.c.rows());
        if mx.noise.len() != p {
            return Err(ObserverError::Dimension(format!(
                "noise box has {} entries, p = {p}",
                mx.noise.len()
            )));
        }
        let r = mx.g.inverse().map_err(dim)?;
        let h_mat = mx.a.sub(&mx.l.mul(mx.c).map_err(dim)?).map_err(dim)?;
        let e = mx.g.mul(&h_mat).map_err(dim)?.mul(&r).map_err(dim)?;
        let metz = crate::exact::metzler(&e).map_err(dim)?;
        if !metz.is_certified() {
            return Err(ObserverError::NotMetzler);
        }
        let sd = sampled_data_matrices(&e, mx.h).map_err(|e| ObserverError::Expm(e.to_string()))?;
        let gl = mx.g.mul(mx.l).map_err(dim)?;
        let gb = mx.g.mul(mx.b).map_err(dim)?;
        let ca = mx.c.mul(mx.a).map_err(dim)?;
        let cb = mx.c.mul(mx.b).map_err(dim)?;
        let z = || vec![point(0.0); n];
        let mut obs = SampledObserver {
            n,
            m,
            p,
            h: from_rational(mx.h),
            a: IMat::from_exact(mx.a),
            b: IMat::from_exact(mx.b),
            ca: IMat::from_exact(&ca),
            cb: IMat::from_exact(&cb),
            r: IMat::from_exact(&r),
            g: IMat::from_exact(mx.g),
            gl: IMat::from_exact(&gl),
            gb: IMat::from_exact(&gb),
            phi: sd.phi,
            gamma0: sd.gamma0,
            gamma1: sd.gamma1,
            noise: mx
                .noise
                .lower
                .iter()
                .zip(&mx.noise.upper)
                .map(|(l, u)| from_rational(l).convex_hull(from_rational(u)))
                .collect(),
            ws: Workspace {
                sk: z(),
                s: z(),
                s_next: z(),
                f: z(),
                bu: z(),
                u: vec![point(0.0); m],
                ymeas: vec![point(0.0); p],
                xdot: vec![point(0.0); p],
                abox: z(),
                bbox: z(),
                znew: z(),
            },
            fast: None,
            nearest: None,
        };
        obs.fast = FastStep::compile(&obs).map(Box::new);
        Ok(obs)
    }

    /// The same observer with the fast kernel in plain round-to-nearest arithmetic: the
    /// formulas of [`SampledObserver::step`] without outward rounding. **Its boxes are not
    /// enclosures**; it exists to measure what rigor costs (the `plain f64` benchmark).
    pub fn with_nearest_rounding(mut self) -> Self {
        self.nearest = FastStep::compile(&self).map(Box::new);
        self
    }

    /// State dimension n.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The initial state: the box G·[σ(0)] (outward), containing Z(0) = Gσ(0) for every
    /// σ(0) in the box.
    pub fn initial_state(&self, sigma0: &RBox) -> ObserverState {
        let s: Vec<Interval> = sigma0
            .lower
            .iter()
            .zip(&sigma0.upper)
            .map(|(l, u)| from_rational(l).convex_hull(from_rational(u)))
            .collect();
        ObserverState {
            z: self.g.mul_vec(&s),
        }
    }

    /// The σ envelope [R⁺Z̲ − R⁻Z̄, R⁺Z̄ − R⁻Z̲] (erratum E1), written into `out` (length n).
    /// Contains σ(t_k) whenever the state's Z box contains Z(t_k).
    #[inline]
    pub fn sigma_envelope(&self, state: &ObserverState, out: &mut [Interval]) {
        self.r.mul_vec_into(&state.z, out);
    }

    /// One period: from the box at t_k to the box at t_k + h, given the measurement `y` (p),
    /// the held input `v` (m) and the disturbance enclosure `delta` (m) valid on the period.
    /// No allocation. If Z(t_k) is in the box, Δ(t) ∈ `delta` on the period and η_k is in the
    /// noise box, the new box contains Z(t_k + h).
    pub fn step(
        &mut self,
        state: &mut ObserverState,
        y: &[f64],
        v: &[f64],
        delta: &[Interval],
    ) -> Result<(), ObserverError> {
        assert!(
            y.len() == self.p
                && v.len() == self.m
                && delta.len() == self.m
                && state.z.len() == self.n,
            "SampledObserver::step: shape"
        );
        let kernel_done = match (self.nearest.as_deref_mut(), self.fast.as_deref_mut()) {
            (Some(k), _) => k.step(&mut state.z, y, v, delta),
            (None, Some(k)) => k.step(&mut state.z, y, v, delta),
            (None, None) => false,
        };
        if kernel_done {
            return Ok(());
        }
        self.step_inari(state, y, v, delta)
    }

    /// The same step entirely in inari's tightest outward rounding: the reference the fast
    /// kernel of [`SampledObserver::step`] is checked against (`proofs/fast-kernel.md`), and its
    /// fallback when an input or result is not finite. Same guarantee, several times slower.
    pub fn step_inari(
        &mut self,
        state: &mut ObserverState,
        y: &[f64],
        v: &[f64],
        delta: &[Interval],
    ) -> Result<(), ObserverError> {
        assert!(
            y.len() == self.p
                && v.len() == self.m
                && delta.len() == self.m
                && state.z.len() == self.n,
            "SampledObserver::step_inari: shape"
        );
        let ws = &mut self.ws;
        for ((u, vi), d) in ws.u.iter_mut().zip(v).zip(delta) {
            *u = point(*vi) + *d;
        }
        // σ box at t_k and the a-priori enclosure S over [t_k, t_k + h]:
        // S ⊇ S_k + [0, h]·(A S + B U)  ⇒  σ(t) ∈ S_k + [0, h]·(A S + B U) on the period.
        self.r.mul_vec_into(&state.z, &mut ws.sk);
        self.b.mul_vec_into(&ws.u, &mut ws.bu);
        let h0 = point(0.0).convex_hull(self.h);
        picard(
            &self.a,
            &ws.sk,
            &ws.bu,
            h0,
            &mut ws.s,
            &mut ws.s_next,
            &mut ws.f,
        )?;
        // [ẋ] = CA·S + CB·U.
        self.ca.mul_vec_into(&ws.s, &mut ws.xdot);
        self.cb.mul_vec_add_into(&ws.u, &mut ws.xdot);
        // [a] = GL(y − [η]) + GB·U ; [b] = GL·[ẋ].
        for ((ym, yi), eta) in ws.ymeas.iter_mut().zip(y).zip(&self.noise) {
            *ym = point(*yi) - *eta;
        }
        self.gl.mul_vec_into(&ws.ymeas, &mut ws.abox);
        self.gb.mul_vec_add_into(&ws.u, &mut ws.abox);
        self.gl.mul_vec_into(&ws.xdot, &mut ws.bbox);
        // Z_{k+1} ∈ Φ[Z_k] + Γ₀[a] + Γ₁[b].
        self.phi.mul_vec_into(&state.z, &mut ws.znew);
        self.gamma0.mul_vec_add_into(&ws.abox, &mut ws.znew);
        self.gamma1.mul_vec_add_into(&ws.bbox, &mut ws.znew);
        state.z.copy_from_slice(&ws.znew);
        Ok(())
    }
}

impl SampledObserver {
    /// Convenience: runs the observer over whole sequences (measurements `ys[k]` (p each),
    /// held inputs `vs[k]` (m each), disturbance boxes `deltas[k]` (m each)) from the σ(0)
    /// box and returns the σ envelope at every sample t₀, …, t_K (K = `ys.len()`). Allocates
    /// the output; the embedded, allocation-free form is [`SampledObserver::step`].
    pub fn run(
        &mut self,
        sigma0: &RBox,
        ys: &[Vec<f64>],
        vs: &[Vec<f64>],
        deltas: &[Vec<Interval>],
    ) -> Result<Vec<Vec<Interval>>, ObserverError> {
        if vs.len() != ys.len() || deltas.len() != ys.len() {
            return Err(ObserverError::Dimension(format!(
                "{} measurements, {} inputs, {} disturbance boxes",
                ys.len(),
                vs.len(),
                deltas.len()
            )));
        }
        let mut state = self.initial_state(sigma0);
        let mut out = Vec::with_capacity(ys.len() + 1);
        let mut env = vec![point(0.0); self.n];
        self.sigma_envelope(&state, &mut env);
        out.push(env.clone());
        for ((y, v), d) in ys.iter().zip(vs).zip(deltas) {
            if y.len() != self.p || v.len() != self.m || d.len() != self.m {
                return Err(ObserverError::Dimension(
                    "a sample has the wrong length".into(),
                ));
            }
            self.step(&mut state, y, v, d)?;
            self.sigma_envelope(&state, &mut env);
            out.push(env.clone());
        }
        Ok(out)
    }
}

/// A-priori enclosure by Picard iteration with inflation: finds S with
/// S_k + [0,h]·(A S + BU) ⊆ S and writes S_k + [0,h]·(A S + BU) into `s`.
///
/// If X ⊆ S for X = S_k + [0,h]·(A S + BU), the solution of σ̇ = Aσ + Bu(t), u(t) ∈ U, from any
/// σ(t_k) ∈ S_k cannot leave S on [t_k, t_k + h] (the first exit time would contradict
/// σ(t) ∈ S_k + (t − t_k)·(A S + BU) ⊆ X ⊆ S by convexity of boxes), hence stays in X.
fn picard(
    a: &IMat,
    sk: &[Interval],
    bu: &[Interval],
    h0: Interval,
    s: &mut [Interval],
    s_next: &mut [Interval],
    f: &mut [Interval],
) -> Result<(), ObserverError> {
    let eval = |x: &[Interval], f: &mut [Interval], out: &mut [Interval]| {
        a.mul_vec_into(x, f);
        for ((o, fi), (ski, bui)) in out.iter_mut().zip(f.iter()).zip(sk.iter().zip(bu)) {
            *o = *ski + h0 * (*fi + *bui);
        }
    };
    eval(sk, f, s);
    for _ in 0..12 {
        // Inflate: S ← S + 0.1·rad(S)·[−1, 1] + tiny.
        for x in s.iter_mut() {
            let rad = 0.5 * x.wid();
            let eps = 0.1 * rad + 1e-300 + 1e-15 * x.mag();
            *x = Interval::try_from((x.inf() - eps, x.sup() + eps)).unwrap_or(Interval::ENTIRE);
        }
        eval(s, f, s_next);
        if s_next.iter().zip(s.iter()).all(|(n, o)| n.subset(*o)) {
            s.copy_from_slice(s_next);
            return Ok(());
        }
        s.copy_from_slice(s_next);
    }
    Err(ObserverError::NoAprioriEnclosure)
}

impl super::IntervalObserver for SampledObserver {
    type State = ObserverState;

    fn init(&self, sigma0: &RBox) -> ObserverState {
        self.initial_state(sigma0)
    }

    fn step(
        &mut self,
        state: &mut ObserverState,
        y: &[f64],
        v: &[f64],
        delta: &[Interval],
    ) -> Result<(), ObserverError> {
        SampledObserver::step(self, state, y, v, delta)
    }

    fn sigma_bounds(&self, state: &ObserverState, lo: &mut [f64], hi: &mut [f64]) {
        let kernel_done = match (self.nearest.as_deref(), self.fast.as_deref()) {
            (Some(k), _) => k.sigma_bounds(&state.z, lo, hi),
            (None, Some(k)) => k.sigma_bounds(&state.z, lo, hi),
            (None, None) => false,
        };
        if kernel_done {
            return;
        }
        for i in 0..self.n {
            let x = dot_row(&self.r, i, &state.z);
            lo[i] = x.inf();
            hi[i] = x.sup();
        }
    }
}

#[inline]
fn dot_row(m: &IMat, i: usize, x: &[Interval]) -> Interval {
    m.row(i)
        .iter()
        .zip(x)
        .fold(point(0.0), |acc, (a, b)| acc + *a * *b)
}

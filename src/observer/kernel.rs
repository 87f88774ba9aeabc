//! The observer step, written once: the certified sampled-data step of `proofs/observer.md`,
//! generic over the arithmetic ([`Arith`]: inari, the fast outward `Ends`, the round-to-nearest
//! baseline), with the paper's formulas as parameters at exactly the places its errata name.
//!
//! In the coordinates Z = Gσ with E = G(A − LC)G⁻¹ Metzler, over one period [t_k, t_k + h]
//! (zero-order hold on v_k, y_k = Cσ(t_k) + η_k), the certified step is
//!
//! ```text
//! S  ⊇ S_k + [0, h]·([A | B]·[S; U]),   S_k = R·[Z_k],  U = v_k + [Δ]_k     (a-priori box)
//! [ẋ] = [CA | CB]·[S; U]                                                     (inter-sample rate)
//! Z_{k+1} ∈ [Φ | Γ₀GL | Γ₀ | Γ₁]·[Z_k; y_k − [η]; GB·U; GL·[ẋ]]
//! ```
//!
//! (DESIGN of the sampled-data observer, errata E1, E2, E12; the induction is in
//! `proofs/observer.md`, the rounding in `proofs/fast-kernel.md`). Only factors constant over
//! the period are fused: GL(y_k − η_k) is, so Γ₀·GL(y − η) = (Γ₀GL)(y − η). GB·Δ(s) and GL·ẋ(s)
//! vary within the period and stay boxes in Z coordinates, multiplied by Γ₀, Γ₁ as the proof
//! needs (e^{E(h−s)} ≥ 0 acting on a box); fusing Γ₀·GB would be unsound for non-diagonal E.
//!
//! The paper's versions ([`Formulas`]) change this step in two places and nowhere else:
//!
//! | parameter | certified | paper as printed |
//! |---|---|---|
//! | [`NoiseTerm`] (E2) | GL·(y − [η]), an enclosure | +GLη̄ in the upper, +GLη̲ in the lower bound (32)–(33) |
//! | [`Integration`] (E12) | the exact discretisation above | one RK4 step of ż = Ez + c per period, y held, no inter-sample term |
//!
//! With the noise term as printed the bounds can cross (for the paper's G, L one Z component
//! does), so no a-priori box can be verified; that variant takes the box of three plain Picard
//! sweeps ([`Apriori::Sweeps`]). Nothing computed with a paper formula is an enclosure.

use super::transform::Transform;
use crate::exact::Rational;
use crate::interval::{from_rational, sampled_data_matrices, Arith, IMat, Interval, SparseMat};

use super::spec::RBox;
use super::ObserverError;

/// The observer's noise term (erratum E2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum NoiseTerm {
    /// GL·(y_k − [η]): the true dynamics carry −GLη, so the term is an enclosure whatever the
    /// signs of GL.
    Sound,
    /// (32)–(33) as printed: +GLη̄ in the upper and +GLη̲ in the lower bound. Unsound unless
    /// GL ≥ 0 (for the paper's G, L: GL = [−20, 45]ᵀ).
    AsPrinted,
}

/// How the bounds are carried from one sample to the next (erratum E12).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Integration {
    /// The exact sampled-data discretisation with the inter-sample rate term.
    SampledData,
    /// The paper's continuous-time bound dynamics (32)–(33), one RK4 step per period with the
    /// measurement held and no inter-sample term, in plain binary64.
    PaperRk4,
}

/// Where the a-priori box S over a period comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Apriori {
    /// A verified Picard enclosure with inflation: S_k + [0, h]·(A S + BU) ⊆ S checked.
    Verified,
    /// This many plain Picard sweeps from S = S_k, not verified (bounds that may cross have no
    /// enclosure to verify).
    Sweeps(u8),
}

/// Which formulas an observer applies (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Formulas {
    /// The noise term (E2).
    pub noise: NoiseTerm,
    /// The integration over a period (E12).
    pub integration: Integration,
    /// The a-priori box of the sampled-data step.
    pub apriori: Apriori,
}

impl Formulas {
    /// Sound formulas: the certified observer.
    pub const CERTIFIED: Formulas = Formulas {
        noise: NoiseTerm::Sound,
        integration: Integration::SampledData,
        apriori: Apriori::Verified,
    };
    /// Erratum E2 alone: the certified step with the noise term as printed (`paper-noise`).
    pub const PAPER_NOISE: Formulas = Formulas {
        noise: NoiseTerm::AsPrinted,
        integration: Integration::SampledData,
        apriori: Apriori::Sweeps(3),
    };
    /// The paper as printed: noise term (E2) and continuous-time integration (E12).
    pub const PAPER: Formulas = Formulas {
        noise: NoiseTerm::AsPrinted,
        integration: Integration::PaperRk4,
        apriori: Apriori::Sweeps(3),
    };

    /// Only the sound formulas give enclosures.
    pub fn is_certified(self) -> bool {
        self == Formulas::CERTIFIED
    }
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

/// The sampled-data step's matrices, enclosed and compiled once (see the module docs).
#[derive(Clone, Debug)]
pub(crate) struct Compiled {
    n: usize,
    m: usize,
    p: usize,
    /// R = G⁻¹ (the σ envelope R·[Z], erratum E1).
    r: SparseMat,
    /// [A | B].
    ab: SparseMat,
    /// [CA | CB].
    cab: SparseMat,
    gb: SparseMat,
    gl: SparseMat,
    /// [Φ | Γ₀GL | Γ₀ | Γ₁].
    fused: SparseMat,
    /// The ends of [η], one pair per output.
    noise_ends: Vec<(f64, f64)>,
    /// The noise term as printed, per Z row: (Γ₀GLη̲, Γ₀GLη̄) at the enclosures' midpoints.
    printed: Vec<(f64, f64)>,
    /// Upper end of the enclosure of h (the period's time interval is [0, h] ⊆ [0, h_sup]).
    h_sup: f64,
}

impl Compiled {
    /// Encloses Φ, Γ₀, Γ₁ of E and compiles every matrix. `Ok(None)` when a matrix has an
    /// unbounded entry (no compiled kernel; the caller reports it).
    pub(crate) fn new(t: &Transform, h: &Rational, noise: &RBox) -> Result<Self, ObserverError> {
        let sd = sampled_data_matrices(&t.e, h).map_err(|e| ObserverError::Expm(e.to_string()))?;
        let ex = IMat::from_exact;
        let g0gl = sd.gamma0.mul(&ex(&t.gl));
        let noise: Vec<Interval> = noise
            .lower
            .iter()
            .zip(&noise.upper)
            .map(|(l, u)| from_rational(l).convex_hull(from_rational(u)))
            .collect();
        let printed = (0..t.n())
            .map(|i| {
                let dot = |end: fn(Interval) -> f64| {
                    g0gl.row(i)
                        .iter()
                        .zip(&noise)
                        .fold(crate::interval::point(0.0), |acc, (c, eta)| {
                            acc + *c * crate::interval::point(end(*eta))
                        })
                        .mid()
                };
                (dot(Interval::inf), dot(Interval::sup))
            })
            .collect();
        let compile = |m: &IMat| SparseMat::compile(m).ok_or(ObserverError::Unbounded);
        Ok(Compiled {
            n: t.n(),
            m: t.m(),
            p: t.p(),
            r: compile(&ex(&t.r))?,
            ab: compile(&hcat(&[&ex(&t.a), &ex(&t.b)]))?,
            cab: compile(&hcat(&[&ex(&t.ca), &ex(&t.cb)]))?,
            gb: compile(&ex(&t.gb))?,
            gl: compile(&ex(&t.gl))?,
            fused: compile(&hcat(&[&sd.phi, &g0gl, &sd.gamma0, &sd.gamma1]))?,
            noise_ends: noise.iter().map(|x| (x.inf(), x.sup())).collect(),
            printed,
            h_sup: from_rational(h).sup(),
        })
    }
}

/// The buffers of one step in arithmetic `T` (allocated once per observer).
#[derive(Clone, Debug)]
pub(crate) struct Workspace<T> {
    sk: Vec<T>,
    s: Vec<T>,
    s_next: Vec<T>,
    f: Vec<T>,
    /// [S; U] (Picard and [ẋ]).
    su: Vec<T>,
    /// U = v + [Δ].
    u: Vec<T>,
    /// [ẋ].
    xdot: Vec<T>,
    /// [Z; y − η; GB·U; GL·ẋ].
    w: Vec<T>,
    znew: Vec<T>,
}

impl<T: Arith> Workspace<T> {
    pub(crate) fn new(k: &Compiled) -> Self {
        let z = |len: usize| vec![T::point(0.0); len];
        let (n, m, p) = (k.n, k.m, k.p);
        Workspace {
            sk: z(n),
            s: z(n),
            s_next: z(n),
            f: z(n),
            su: z(n + m),
            u: z(m),
            xdot: z(p),
            w: z(n + p + n + n),
            znew: z(n),
        }
    }
}

/// How a sampled-data step in a fast arithmetic ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum StepEnd {
    /// The state holds Z_{k+1}.
    Done,
    /// The arithmetic cannot decide (a non-finite end where `T` needs finite ends): state
    /// untouched, take the inari path.
    Fallback,
    /// No a-priori box could be verified (state untouched).
    NoApriori,
}

/// `dst = src` element by element (for the tiny vectors of the hot loop, cheaper than the
/// `memmove` call `copy_from_slice` becomes).
#[inline(always)]
fn copy<T: Copy>(dst: &mut [T], src: &[T]) {
    for (d, s) in dst.iter_mut().zip(src) {
        *d = *s;
    }
}

/// The sampled-data step (module docs) in arithmetic `T`, on the Z bounds `z` ([lo, hi] per
/// coordinate). No allocation. With [`Formulas::CERTIFIED`] and an enclosing `T`: if Z(t_k) ∈ z,
/// Δ(t) ∈
/// `delta` on the period and η_k ∈ [η], the new bounds contain Z(t_k + h).
#[inline(always)]
pub(crate) fn sampled_step<T: Arith>(
    k: &Compiled,
    f: Formulas,
    ws: &mut Workspace<T>,
    z: &mut [[f64; 2]],
    (y, v, delta): (&[f64], &[f64], &[Interval]),
) -> StepEnd {
    let (n, p) = (k.n, k.p);
    // w = [Z; y − η; GB·U; GL·ẋ] (the last two blocks filled below).
    let (wz, rest) = ws.w.split_at_mut(n);
    let (wy, rest) = rest.split_at_mut(p);
    let (wgbu, _) = rest.split_at_mut(n);
    for (e, &[l, h]) in wz.iter_mut().zip(z.iter()) {
        *e = T::from_ends(l, h);
    }
    match f.noise {
        NoiseTerm::Sound => {
            for ((ym, yi), &(el, eh)) in wy.iter_mut().zip(y).zip(&k.noise_ends) {
                *ym = T::point(*yi) - T::from_ends(el, eh);
            }
        }
        NoiseTerm::AsPrinted => {
            for (ym, yi) in wy.iter_mut().zip(y) {
                *ym = T::point(*yi);
            }
        }
    }
    for ((u, vi), d) in ws.u.iter_mut().zip(v).zip(delta) {
        *u = T::point(*vi) + T::of(*d);
    }
    if T::NEEDS_FINITE
        && !wz
            .iter()
            .chain(wy.iter())
            .chain(&ws.u)
            .all(|e| e.is_finite())
    {
        return StepEnd::Fallback;
    }
    k.gb.mul_vec_into(&ws.u, wgbu);
    copy(&mut ws.su[n..], &ws.u);
    k.r.mul_vec_into(wz, &mut ws.sk);
    if !apriori(k, f.apriori, ws) {
        return StepEnd::NoApriori;
    }
    copy(&mut ws.su[..n], &ws.s);
    k.cab.mul_vec_into(&ws.su, &mut ws.xdot);
    k.gl.mul_vec_into(&ws.xdot, &mut ws.w[n + p + n..]);
    k.fused.mul_vec_into(&ws.w, &mut ws.znew);
    if T::NEEDS_FINITE && !ws.znew.iter().all(|e| e.is_finite()) {
        return StepEnd::Fallback;
    }
    for (zi, e) in z.iter_mut().zip(&ws.znew) {
        *zi = [e.lo(), e.hi()];
    }
    if f.noise == NoiseTerm::AsPrinted {
        for (zi, (dl, dh)) in z.iter_mut().zip(&k.printed) {
            zi[0] += dl;
            zi[1] += dh;
        }
    }
    StepEnd::Done
}

/// The a-priori box of the period into `ws.s` (`ws.su` holds U in its last m entries).
///
/// Verified: finds S with X := S_k + [0, h]·([A | B]·[S; U]) ⊆ S and leaves X in `ws.s`. Then the
/// solution of σ̇ = Aσ + Bu(t), u(t) ∈ U, from any σ(t_k) ∈ S_k cannot leave S on the period (a
/// first exit time would contradict σ(t) ∈ S_k + (t − t_k)·(A S + BU) ⊆ X ⊆ S by convexity of
/// boxes), hence stays in X. `false` when 12 inflations do not verify.
#[inline(always)]
fn apriori<T: Arith>(k: &Compiled, how: Apriori, ws: &mut Workspace<T>) -> bool {
    let n = k.n;
    let h = k.h_sup;
    let Workspace {
        sk,
        s,
        s_next,
        f,
        su,
        ..
    } = ws;
    let mut eval = |x: &[T], out: &mut [T]| {
        copy(&mut su[..n], x);
        k.ab.mul_vec_into(su, f);
        for ((o, fi), ski) in out.iter_mut().zip(f.iter()).zip(sk.iter()) {
            *o = *ski + fi.scale_from_zero(h);
        }
    };
    eval(sk, s);
    match how {
        Apriori::Sweeps(sweeps) => {
            for _ in 1..sweeps {
                copy(s_next, s);
                eval(s_next, s);
            }
            true
        }
        Apriori::Verified => {
            for _ in 0..12 {
                for x in s.iter_mut() {
                    *x = x.inflate();
                }
                eval(s, s_next);
                let done = s_next.iter().zip(s.iter()).all(|(nx, o)| nx.subset(*o));
                copy(s, s_next);
                if done {
                    return true;
                }
            }
            false
        }
    }
}

/// The σ bounds R·[Z] in arithmetic `T` (erratum E1: σ ∈ [R⁺Z̲ − R⁻Z̄, R⁺Z̄ − R⁻Z̲] is the
/// tight image of the box), on the stack for n ≤ 8. `false` (outputs untouched) when n > 8 or
/// `T` needs finite ends and an end is not finite.
pub(crate) fn sigma_bounds<T: Arith>(
    k: &Compiled,
    z: &[[f64; 2]],
    out_lo: &mut [f64],
    out_hi: &mut [f64],
) -> bool {
    const SMALL: usize = 8;
    let n = z.len();
    if n > SMALL {
        return false;
    }
    let mut ze = [T::point(0.0); SMALL];
    let mut out = [T::point(0.0); SMALL];
    for (e, &[l, h]) in ze.iter_mut().zip(z) {
        *e = T::from_ends(l, h);
        if T::NEEDS_FINITE && !e.is_finite() {
            return false;
        }
    }
    k.r.mul_vec_into(&ze[..n], &mut out[..n]);
    for ((e, l), h) in out[..n]
        .iter()
        .zip(out_lo.iter_mut())
        .zip(out_hi.iter_mut())
    {
        (*l, *h) = (e.lo(), e.hi());
    }
    true
}

/// The paper's continuous-time bound dynamics (32)–(33) as printed (errata E2 and E12), in
/// plain binary64: each bound evolves by ż = E z + c with c its own constant over the period,
/// integrated by one RK4 step. Not an enclosure.
#[derive(Clone, Debug)]
pub(crate) struct PaperRk4 {
    n: usize,
    h: f64,
    e: Vec<Vec<f64>>,
    gb: Vec<Vec<f64>>,
    gl: Vec<Vec<f64>>,
    eta_lo: Vec<f64>,
    eta_hi: Vec<f64>,
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
    c_hi: Vec<f64>,
    c_lo: Vec<f64>,
}

impl PaperRk4 {
    /// From the exact matrices, rounded to binary64 (the paper's mode is for comparison only).
    pub(crate) fn new(t: &Transform, h: f64, noise: &RBox) -> Self {
        let n = t.n();
        PaperRk4 {
            n,
            h,
            e: t.e.to_f64_rows(),
            gb: t.gb.to_f64_rows(),
            gl: t.gl.to_f64_rows(),
            eta_lo: noise.lower.iter().map(|q| q.to_f64()).collect(),
            eta_hi: noise.upper.iter().map(|q| q.to_f64()).collect(),
            k: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            tmp: vec![0.0; n],
            c_hi: vec![0.0; n],
            c_lo: vec![0.0; n],
        }
    }

    /// One period of (32)–(33) as printed, y and v held.
    pub(crate) fn step(
        &mut self,
        z: &mut [[f64; 2]],
        (y, v, delta): (&[f64], &[f64], &[Interval]),
    ) {
        for i in 0..self.n {
            let mut common = 0.0;
            let (mut dhi, mut dlo) = (0.0, 0.0);
            for (j, vj) in v.iter().enumerate() {
                let gb = self.gb[i][j];
                common += gb * vj;
                // G⁺Δ̄ − G⁻Δ̲ and G⁺Δ̲ − G⁻Δ̄ restricted to the columns B selects.
                dhi += gb.max(0.0) * delta[j].sup() - (-gb).max(0.0) * delta[j].inf();
                dlo += gb.max(0.0) * delta[j].inf() - (-gb).max(0.0) * delta[j].sup();
            }
            let (mut nhi, mut nlo) = (0.0, 0.0);
            for (j, yj) in y.iter().enumerate() {
                let gl = self.gl[i][j];
                common += gl * yj;
                // As printed: + G L η̄ (upper) and + G L η̲ (lower).
                nhi += gl * self.eta_hi[j];
                nlo += gl * self.eta_lo[j];
            }
            self.c_hi[i] = common + dhi + nhi;
            self.c_lo[i] = common + dlo + nlo;
        }
        rk4_affine(
            &self.e,
            &self.c_hi,
            (z, 1),
            self.h,
            &mut self.k,
            &mut self.tmp,
        );
        rk4_affine(
            &self.e,
            &self.c_lo,
            (z, 0),
            self.h,
            &mut self.k,
            &mut self.tmp,
        );
    }
}

/// out = E x + c, with x given by its entries (the right-hand side of the paper's bound
/// dynamics).
#[inline(always)]
fn affine_rhs(e: &[Vec<f64>], c: &[f64], x: impl Fn(usize) -> f64, out: &mut [f64]) {
    let n = out.len();
    for i in 0..n {
        out[i] = c[i] + (0..n).map(|j| e[i][j] * x(j)).sum::<f64>();
    }
}

/// One RK4 step of ż = E z + c (c constant) in place, on the bound `end` (0 lower, 1 upper) of
/// each coordinate of `z`: each bound evolves on its own.
fn rk4_affine(
    e: &[Vec<f64>],
    c: &[f64],
    (z, end): (&mut [[f64; 2]], usize),
    h: f64,
    k: &mut [Vec<f64>; 4],
    tmp: &mut [f64],
) {
    let n = z.len();
    let [k1, k2, k3, k4] = k;
    affine_rhs(e, c, |j| z[j][end], k1);
    for i in 0..n {
        tmp[i] = z[i][end] + 0.5 * h * k1[i];
    }
    affine_rhs(e, c, |j| tmp[j], k2);
    for i in 0..n {
        tmp[i] = z[i][end] + 0.5 * h * k2[i];
    }
    affine_rhs(e, c, |j| tmp[j], k3);
    for i in 0..n {
        tmp[i] = z[i][end] + h * k3[i];
    }
    affine_rhs(e, c, |j| tmp[j], k4);
    for i in 0..n {
        z[i][end] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// The paper's sign-split bounds M⁺x̲ − M⁻x̄, M⁺x̄ − M⁻x̲ in binary64 (the output map (34) with
/// erratum E1, and the initial box (32)); not rounded outward.
pub(crate) fn sign_split_bounds(m: &[Vec<f64>], x: &[[f64; 2]], lo: &mut [f64], hi: &mut [f64]) {
    for i in 0..lo.len() {
        let (mut l, mut h) = (0.0, 0.0);
        for (j, &[x_lo, x_hi]) in x.iter().enumerate() {
            let mij = m[i][j];
            h += mij.max(0.0) * x_hi - (-mij).max(0.0) * x_lo;
            l += mij.max(0.0) * x_lo - (-mij).max(0.0) * x_hi;
        }
        lo[i] = l;
        hi[i] = h;
    }
}

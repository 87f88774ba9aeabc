//! The time-varying Δ channel: a verified majorant of the lag gains by a few decaying
//! exponentials and damped rotations, and its O(1) recursion (`proofs/error-hull.md` §6).
//!
//! With a new Δ box of radius r_{c,k} on every period, the Δ part of the half-width is the
//! convolution W^Δ_{k,i} = Σ_c Σ_{j<k} G_{j,ic} r_{c,k−1−j}. The basis has F functions b_f:
//! μ_l^j (decay factors μ_l ∈ (0, 1]; μ = 1 is a moving sum, finite because the recursion is
//! truncated) and, for each binary64 pair (c_l, s_l) with
//! ν_l e^{iθ_l} = c_l + i s_l, ν_l < 1, the pair ν_l^j cos(jθ_l), ν_l^j sin(jθ_l) (needed for
//! complex spectra: |e^{−t} sin 2t| is majorized tightly only with harmonics). The design
//! proposes coefficients α_{f,ic} of either sign and verifies, for every lag j < K,
//!
//! ```text
//! f_{j,ic} = Σ_f α_{f,ic} b_f(j)  ≥  G_{j,ic}.
//! ```
//!
//! The run time keeps, per channel c and basis term, the *truncated* sum
//! s_{c,k} = Σ_{j<min(k,K)} z^j r_{c,k−1−j} (z = μ_l, or z = c_l + i s_l), updated exactly by
//! s_{c,k+1} = z s_{c,k} + r_{c,k} − [k ≥ K] z^K r_{c,k−K} (a ring buffer holds the last K
//! radii). Decay terms are carried as outward-rounded intervals (a contraction: no wrapping);
//! rotation terms as binary64 pairs with a scalar bound e ≥ |s* − s̃| (an interval rotation
//! would widen by |cos θ| + |sin θ| > 1 per step):
//!
//! ```text
//! e_{k+1} = ν̄ e_k + γ·(Σ |terms of the two dot products|) + 8·2⁻¹⁰²² + ē_K r_{c,k−K},
//! ```
//!
//! ν̄ ≥ |c + is|, γ = 5·10⁻¹⁶ > γ₄ (dot-product lemma of [`crate::interval::PowerSequence`]),
//! ē_K ≥ |z^K − z̃^K| from the verification. Then, since r ≥ 0,
//!
//! ```text
//! W^Δ_{k,i} ≤ Σ_c ( Σ_f α_{f,ic} s_{f,c,k} (each term at its worst end)  +  y_{ic} · max_{q ≤ k−1−K} r_{c,q} ),
//! ```
//!
//! the second term bounding the lags j ≥ K by the certified tail y times the largest radius
//! that old. α may have either sign because only f ≥ G on j < K is used, never f ≥ 0.

use super::tables::{pred, succ, up, up_mul};
use super::HullError;
use crate::interval::{point, Interval};

/// Bound γ > γ₄ = 4u/(1 − 4u), u = 2⁻⁵³, of the dot-product lemma for up to four terms.
const GAMMA4: f64 = 5e-16;
/// Absolute rounding floor of one rotation step (eight products, 2⁻¹⁰²² each, generously).
const ROT_FLOOR: f64 = 8.0 * f64::MIN_POSITIVE;

/// Settings of the majorant proposal (documented defaults).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MajorantSettings {
    /// Decay rates added to the eigenvalue moduli of M, spaced geometrically from the slowest
    /// rate to four times the fastest. Default 4.
    pub extra_rates: usize,
    /// For each complex eigenvalue pair ν e^{±iθ} of M: rotations by θ and by the even
    /// multiples 2θ, 4θ, …, 2·harmonics·θ at modulus ν. Default 3; 0 gives real terms only.
    pub harmonics: usize,
    /// Cutting-plane rounds of the LP proposal. Default 40.
    pub max_rounds: usize,
}

impl Default for MajorantSettings {
    fn default() -> Self {
        MajorantSettings {
            extra_rates: 4,
            harmonics: 3,
            max_rounds: 40,
        }
    }
}

impl MajorantSettings {
    /// Checks the ranges: extra_rates ≤ 32, harmonics ≤ 16, 1 ≤ max_rounds ≤ 1000.
    pub fn validate(&self) -> Result<(), HullError> {
        if self.extra_rates > 32 || self.harmonics > 16 || !(1..=1000).contains(&self.max_rounds) {
            return Err(HullError::Settings(format!("majorant: {self:?}")));
        }
        Ok(())
    }
}

/// The basis of a majorant: decay factors μ_l and rotations (c_l, s_l), binary64 numbers
/// that define the basis functions exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct MajorantBasis {
    /// μ_l ∈ (0, 1]: the functions μ_l^j.
    pub decay: Vec<f64>,
    /// (c_l, s_l) with |c_l + i s_l| < 1: the functions Re and Im of (c_l + i s_l)^j.
    pub rotation: Vec<(f64, f64)>,
}

impl MajorantBasis {
    /// Number of basis functions F = decays + 2 × rotations, in the order μ_1^j, …, then
    /// Re z_1^j, Im z_1^j, Re z_2^j, ….
    pub fn functions(&self) -> usize {
        self.decay.len() + 2 * self.rotation.len()
    }

    /// Binary64 values of the basis functions at lags 0, …, lags − 1 (lag-major, lags × F): for
    /// the proposal only.
    pub(crate) fn values_f64(&self, lags: usize) -> Vec<f64> {
        let f = self.functions();
        let mut out = Vec::with_capacity(lags * f);
        let mut dec = vec![1.0; self.decay.len()];
        let mut rot = vec![(1.0, 0.0); self.rotation.len()];
        for _ in 0..lags {
            out.extend_from_slice(&dec);
            for (x, y) in &rot {
                out.push(*x);
                out.push(*y);
            }
            for (p, u) in dec.iter_mut().zip(&self.decay) {
                *p *= u;
            }
            for ((x, y), (c, s)) in rot.iter_mut().zip(&self.rotation) {
                (*x, *y) = (*c * *x - *s * *y, *s * *x + *c * *y);
            }
        }
        out
    }
}

/// z̃^j of a rotation with the bound e_j ≥ |z^j − z̃^j| (complex modulus), advanced in place.
#[derive(Clone, Copy, Debug, PartialEq)]
struct RotPower {
    x: f64,
    y: f64,
    e: f64,
}

impl RotPower {
    /// z̃^{j+1} = fl(z·z̃^j) with e_{j+1} = ν̄ e_j + γ(|c x| + |s y| + |s x| + |c y|) + floor:
    /// z^{j+1} − z̃^{j+1} = z(z^j − z̃^j) + (z z̃^j − fl(z z̃^j)).
    #[inline]
    fn advance(&mut self, (c, s): (f64, f64), nu: f64) {
        let (x, y) = (self.x, self.y);
        let terms = up(
            up(up_mul(c.abs(), x.abs()), up_mul(s.abs(), y.abs())),
            up(up_mul(s.abs(), x.abs()), up_mul(c.abs(), y.abs())),
        );
        self.e = up(up(up_mul(nu, self.e), up_mul(GAMMA4, terms)), ROT_FLOOR);
        self.x = c * x - s * y;
        self.y = s * x + c * y;
    }
}

/// ν̄ ≥ |c + is| (interval square root, upper end).
fn modulus_upper((c, s): (f64, f64)) -> f64 {
    (point(c).sqr() + point(s).sqr()).sqrt().sup()
}

/// A verified majorant (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Majorant {
    n: usize,
    m: usize,
    lags: usize,
    basis: MajorantBasis,
    /// ⊇ μ_l^K.
    decay_lags: Vec<Interval>,
    /// ν̄_l ≥ |c_l + i s_l| (< 1).
    rot_norm: Vec<f64>,
    /// z̃_l^K and ē_l ≥ |z_l^K − z̃_l^K|.
    rot_lags: Vec<RotPower>,
    /// α_{f,ic} at (i·m + c)·F + f.
    alpha: Vec<f64>,
    /// y_{ic} (n×m).
    tail: Vec<f64>,
    /// Upper bound of Σ_{j<K} f_{j,ic} + y_{ic} (n×m): the steady state per unit radius.
    steady: Vec<f64>,
    /// The run-time constants of [`Majorant::push`] and [`Majorant::add_radius`], derived
    /// from the fields above once: the ends of μ_l^K; per rotation (|c_l|, |s_l|) and
    /// |x̃_K| + |ỹ_K| rounded up; per coefficient pair |α_x| + |α_y| rounded up.
    hot: HotConstants,
}

/// Constants the recursion would otherwise recompute every period (structure of arrays, so the
/// decay loop runs over contiguous slices). Each is the same binary64 value the loop computed
/// from the verified fields before, so the recursion's results are unchanged bit for bit.
#[derive(Clone, Debug, PartialEq)]
struct HotConstants {
    /// inf and sup of [μ_l^K].
    decay_lag_lo: Vec<Lanes>,
    decay_lag_hi: Vec<Lanes>,
    /// μ_l in blocks of [`LANES`] (padded with 0, like the two above).
    decay: Vec<Lanes>,
    /// The rotations' constants, one vector per quantity (so the rotation loop vectorizes).
    rot: RotConstants,
    /// The coefficients of [`Majorant::add_radius`] by term, [`LANES`] outputs side by side:
    /// for output block b (outputs b·LANES …) and channel c, the terms of
    /// `(b·m + c)·T .. (b·m + c + 1)·T`, T = L_d + 3·L_r + 1, in the order the sum takes
    /// them: α of each decay, then per rotation α_x, α_y and up(|α_x|, |α_y|), then the tail
    /// y. Lanes past n hold 0.
    lanes: Vec<[f64; LANES]>,
}

/// Per rotation l, in blocks of [`LANES`] rotations (lanes past L_r hold 0): c_l, s_l, |c_l|,
/// |s_l|, ν̄_l, the parts x̃_K, ỹ_K, ē_K of z̃_l^K and up(|x̃_K|, |ỹ_K|).
#[derive(Clone, Debug, PartialEq)]
struct RotConstants {
    c: Vec<Lanes>,
    s: Vec<Lanes>,
    c_abs: Vec<Lanes>,
    s_abs: Vec<Lanes>,
    nu: Vec<Lanes>,
    lag_x: Vec<Lanes>,
    lag_y: Vec<Lanes>,
    lag_e: Vec<Lanes>,
    lag_mag: Vec<Lanes>,
}

/// [`LANES`] values side by side.
type Lanes = [f64; LANES];

/// `values` in blocks of [`LANES`], the last one padded with 0.
fn in_lanes(values: impl Iterator<Item = f64>) -> Vec<Lanes> {
    let mut out: Vec<Lanes> = Vec::new();
    for (l, v) in values.enumerate() {
        if l % LANES == 0 {
            out.push([0.0; LANES]);
        }
        if let Some(b) = out.last_mut() {
            b[l % LANES] = v;
        }
    }
    out
}

impl RotConstants {
    fn new(rotation: &[(f64, f64)], rot_norm: &[f64], rot_lags: &[RotPower]) -> Self {
        let of = |f: &dyn Fn(f64, f64) -> f64| in_lanes(rotation.iter().map(|(c, s)| f(*c, *s)));
        let lag = |f: &dyn Fn(&RotPower) -> f64| in_lanes(rot_lags.iter().map(f));
        RotConstants {
            c: of(&|c, _| c),
            s: of(&|_, s| s),
            c_abs: of(&|c, _| c.abs()),
            s_abs: of(&|_, s| s.abs()),
            nu: in_lanes(rot_norm.iter().copied()),
            lag_x: lag(&|q| q.x),
            lag_y: lag(&|q| q.y),
            lag_e: lag(&|q| q.e),
            lag_mag: lag(&|q| up(q.x.abs(), q.y.abs())),
        }
    }
}

/// Outputs of [`Majorant::add_radius`] accumulated side by side (independent sums, each with
/// the operations of the scalar sum in the same order, so the loop over lanes vectorizes and
/// every lane's value is unchanged).
const LANES: usize = 4;

/// The coefficient table [`HotConstants::lanes`] (see there) from α, |α_x| + |α_y| and y.
/// (`alpha_rot_mag`: up(|α_x|, |α_y|) of each rotation's coefficient pair, at (i·m + c)·L_r + l.)
fn lane_coefficients(
    (n, m): (usize, usize),
    (nd, nr): (usize, usize),
    alpha: &[f64],
    alpha_rot_mag: &[f64],
    tail: &[f64],
) -> Vec<[f64; LANES]> {
    let (nf, terms) = (nd + 2 * nr, nd + 3 * nr + 1);
    let blocks = n.div_ceil(LANES);
    let mut lanes = vec![[0.0; LANES]; blocks * m * terms];
    for i in 0..n {
        let (b, lane) = (i / LANES, i % LANES);
        for c in 0..m {
            let ic = i * m + c;
            let a = &alpha[ic * nf..(ic + 1) * nf];
            let row = &mut lanes[(b * m + c) * terms..(b * m + c + 1) * terms];
            let (dec, rest) = row.split_at_mut(nd);
            let (rot, last) = rest.split_at_mut(3 * nr);
            for (k, al) in dec.iter_mut().zip(&a[..nd]) {
                k[lane] = *al;
            }
            let mags = &alpha_rot_mag[ic * nr..(ic + 1) * nr];
            for ((k, ab), mag) in rot
                .chunks_exact_mut(3)
                .zip(a[nd..].chunks_exact(2))
                .zip(mags)
            {
                (k[0][lane], k[1][lane], k[2][lane]) = (ab[0], ab[1], *mag);
            }
            last[0][lane] = tail[ic];
        }
    }
    lanes
}

/// `acc_i ← up(acc_i, up_mul(k_i, v))` in every lane.
#[inline(always)]
fn lanes_add(acc: &mut [f64; LANES], k: &[f64; LANES], v: f64) {
    for (a, k) in acc.iter_mut().zip(k) {
        *a = up(*a, succ(k * v));
    }
}

/// As [`lanes_add`] with v = `hi` where k_i ≥ 0 and `lo` elsewhere (the worst end of a
/// decay sum [lo, hi] for the coefficient's sign).
#[inline(always)]
fn lanes_add_end(acc: &mut [f64; LANES], k: &[f64; LANES], lo: f64, hi: f64) {
    for (a, k) in acc.iter_mut().zip(k) {
        let s = if *k >= 0.0 { hi } else { lo };
        *a = up(*a, succ(k * s));
    }
}

impl HotConstants {
    fn new(
        basis: &MajorantBasis,
        (decay_lags, rot_lags, rot_norm): (&[Interval], &[RotPower], &[f64]),
        alpha: &[f64],
        (tail, n, m): (&[f64], usize, usize),
    ) -> Self {
        let (nd, nf) = (basis.decay.len(), basis.functions());
        let alpha_rot_mag: Vec<f64> = alpha
            .chunks_exact(nf.max(1))
            .flat_map(|a| a[nd..].chunks_exact(2).map(|p| up(p[0].abs(), p[1].abs())))
            .collect();
        let dims = (nd, basis.rotation.len());
        HotConstants {
            lanes: lane_coefficients((n, m), dims, alpha, &alpha_rot_mag, tail),
            decay_lag_lo: in_lanes(decay_lags.iter().map(|q| q.inf())),
            decay_lag_hi: in_lanes(decay_lags.iter().map(|q| q.sup())),
            decay: in_lanes(basis.decay.iter().copied()),
            rot: RotConstants::new(&basis.rotation, rot_norm, rot_lags),
        }
    }
}

impl Majorant {
    /// The basis.
    pub fn basis(&self) -> &MajorantBasis {
        &self.basis
    }

    /// The coefficients α_{f,ic} at index (i·m + c)·F + f.
    pub fn alpha(&self) -> &[f64] {
        &self.alpha
    }

    /// Number of basis functions F.
    pub fn terms(&self) -> usize {
        self.basis.functions()
    }

    /// The steady state for a constant unit radius in channel c, component i: an upper bound
    /// of Σ_{j<K} f_{j,ic} + y_{ic} (n×m, row-major).
    pub fn steady_unit(&self) -> &[f64] {
        &self.steady
    }
}

/// Verifies f_{j,ic} ≥ G_{j,ic} for every j < K in interval arithmetic (μ_l^j by repeated
/// scalar interval multiplication, z_l^j as z̃ ± e by [`RotPower`]) and records μ_l^K, z_l^K.
///
/// `gains` is the table of upper bounds G (K×n×m, index (j·n + i)·m + c), `tail` the checked
/// Δ tail witnesses (n×m). Errors name the first lag where the inequality is not proved.
pub(crate) fn verify_majorant(
    gains: &[f64],
    (n, m): (usize, usize),
    basis: &MajorantBasis,
    alpha: &[f64],
    tail: &[f64],
) -> Result<Majorant, HullError> {
    let nf = basis.functions();
    let lags = gains.len() / (n * m).max(1);
    let rot_norm = check_inputs(gains, (n, m), basis, alpha, tail)?;
    let mut dec = vec![point(1.0); basis.decay.len()];
    let mut rot = vec![
        RotPower {
            x: 1.0,
            y: 0.0,
            e: 0.0
        };
        basis.rotation.len()
    ];
    let mut vals = vec![point(0.0); nf];
    let mut sums = vec![0.0; n * m];
    for j in 0..lags {
        basis_values(&dec, &rot, &mut vals);
        for ic in 0..n * m {
            let f = alpha[ic * nf..(ic + 1) * nf]
                .iter()
                .zip(&vals)
                .fold(point(0.0), |acc, (al, b)| acc + point(*al) * *b);
            let g = gains[j * n * m + ic];
            if f.is_empty() || f.inf().is_nan() || f.inf() < g {
                return Err(HullError::Majorant(format!(
                    "lag {j}, component {}, channel {}: majorant >= {} is below the gain {g}",
                    ic / m,
                    ic % m,
                    f.inf()
                )));
            }
            sums[ic] = up(sums[ic], f.sup());
        }
        for (p, u) in dec.iter_mut().zip(&basis.decay) {
            *p *= point(*u);
        }
        for ((r, z), nu) in rot.iter_mut().zip(&basis.rotation).zip(&rot_norm) {
            r.advance(*z, *nu);
        }
    }
    let steady = sums.iter().zip(tail).map(|(s, y)| up(*s, *y)).collect();
    let hot = HotConstants::new(basis, (&dec, &rot, &rot_norm), alpha, (tail, n, m));
    Ok(Majorant {
        n,
        m,
        lags,
        basis: basis.clone(),
        decay_lags: dec,
        rot_norm,
        rot_lags: rot,
        alpha: alpha.to_vec(),
        tail: tail.to_vec(),
        steady,
        hot,
    })
}

/// Shapes, finiteness, μ ∈ (0, 1], and ν̄ < 1 for every rotation (returned).
fn check_inputs(
    gains: &[f64],
    (n, m): (usize, usize),
    basis: &MajorantBasis,
    alpha: &[f64],
    tail: &[f64],
) -> Result<Vec<f64>, HullError> {
    let nf = basis.functions();
    let lags = gains.len() / (n * m).max(1);
    let shapes = alpha.len() == n * m * nf && tail.len() == n * m && gains.len() == lags * n * m;
    if !shapes || lags == 0 || n * m == 0 {
        return Err(HullError::Majorant(
            "shape of alpha, tail or gains (or no lags)".into(),
        ));
    }
    let decay_ok = |u: &f64| u.is_finite() && *u > 0.0 && *u <= 1.0;
    if !basis.decay.iter().all(decay_ok) {
        return Err(HullError::Majorant(format!(
            "decay outside (0, 1]: {:?}",
            basis.decay
        )));
    }
    let rot_norm: Vec<f64> = basis.rotation.iter().map(|z| modulus_upper(*z)).collect();
    if rot_norm.iter().any(|v| v.is_nan() || *v >= 1.0) {
        return Err(HullError::Majorant(format!(
            "rotation modulus >= 1: {rot_norm:?}"
        )));
    }
    if alpha.iter().chain(tail).any(|a| !a.is_finite()) {
        return Err(HullError::Majorant("non-finite alpha or tail".into()));
    }
    Ok(rot_norm)
}

/// Interval values of the basis functions at the current lag (decays, then Re/Im pairs).
fn basis_values(dec: &[Interval], rot: &[RotPower], out: &mut [Interval]) {
    let nd = dec.len();
    out[..nd].copy_from_slice(dec);
    for (l, r) in rot.iter().enumerate() {
        let spread = Interval::try_from((-r.e, r.e)).unwrap_or(Interval::ENTIRE);
        out[nd + 2 * l] = point(r.x) + spread;
        out[nd + 2 * l + 1] = point(r.y) + spread;
    }
}

/// Channel c's values of one quantity of [`MajorantState`] (B blocks per channel), as one
/// slice over the decays or rotations (and the padding lanes after them).
fn channel_lanes(v: &[Lanes], c: usize, blocks: usize) -> &[f64] {
    v[c * blocks..(c + 1) * blocks].as_flattened()
}

/// One channel's rotation sums (x, y, e), as [`Majorant::push`] updates them.
type RotSums<'a> = (&'a mut [Lanes], &'a mut [Lanes], &'a mut [Lanes]);

/// The run-time state of the recursion (allocated once by [`Majorant::new_state`]).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct MajorantState {
    /// Lower and upper ends of the decay sums, in blocks of [`LANES`] decays: block b of
    /// channel c at c·B + b, B = ⌈L_d / LANES⌉.
    s_lo: Vec<Lanes>,
    s_hi: Vec<Lanes>,
    /// Rotation sums z̃ = x + iy with their bounds e, in blocks of [`LANES`] rotations
    /// (`RotConstants`): block b of channel c at c·B + b, B = ⌈L_r / LANES⌉.
    rot_x: Vec<Lanes>,
    rot_y: Vec<Lanes>,
    rot_e: Vec<Lanes>,
    /// The last K radii, slot (k mod K)·m + c.
    ring: Vec<f64>,
    steps: u64,
    /// max_{q ≤ k−1−K} r_{c,q} (m).
    old_max: Vec<f64>,
}

impl Majorant {
    /// The state at k = 0 (all sums zero).
    pub(crate) fn new_state(&self) -> MajorantState {
        let (nd, nr) = (self.basis.decay.len(), self.basis.rotation.len());
        MajorantState {
            s_lo: vec![[0.0; LANES]; self.m * nd.div_ceil(LANES)],
            s_hi: vec![[0.0; LANES]; self.m * nd.div_ceil(LANES)],
            rot_x: vec![[0.0; LANES]; self.m * nr.div_ceil(LANES)],
            rot_y: vec![[0.0; LANES]; self.m * nr.div_ceil(LANES)],
            rot_e: vec![[0.0; LANES]; self.m * nr.div_ceil(LANES)],
            ring: vec![0.0; self.lags * self.m],
            steps: 0,
            old_max: vec![0.0; self.m],
        }
    }

    /// One period with Δ radii `r` (m entries, each finite and ≥ 0, checked by the caller).
    /// Keeps each exact truncated sum inside its enclosure (module docs) with every operation
    /// rounded outward (one float up or down after each round-to-nearest operation, by
    /// [`succ`] and [`pred`]: the exact result lies within one float of it); decay sums are ≥ 0
    /// exactly, so their lower ends are clamped at 0. No allocation.
    pub(crate) fn push(&self, st: &mut MajorantState, r: &[f64]) {
        let (m, nd, nr) = (self.m, self.basis.decay.len(), self.basis.rotation.len());
        if let ([rc], 1, (8, 4)) = (r, m, (nd, nr)) {
            return self.push_one::<2, 1>(st, *rc);
        }
        let slot = (st.steps % self.lags as u64) as usize * m;
        let full = st.steps >= self.lags as u64;
        for (c, &rc) in r.iter().enumerate().take(m) {
            let old = if full { st.ring[slot + c] } else { 0.0 };
            st.old_max[c] = st.old_max[c].max(old);
            let bd = nd.div_ceil(LANES);
            self.push_decays(
                &mut st.s_lo[c * bd..(c + 1) * bd],
                &mut st.s_hi[c * bd..(c + 1) * bd],
                rc,
                old,
            );
            let br = nr.div_ceil(LANES);
            let sums = (
                &mut st.rot_x[c * br..(c + 1) * br],
                &mut st.rot_y[c * br..(c + 1) * br],
                &mut st.rot_e[c * br..(c + 1) * br],
            );
            self.push_rotations(sums, rc, old);
            st.ring[slot + c] = rc;
        }
        st.steps += 1;
    }

    /// [`Majorant::push`] for one Δ channel (m = 1) whose decays and rotations fill `BD` and
    /// `BR` blocks of lanes: the same operations in the same order, with the block counts known
    /// at compile time (so the loops unroll and no slice lengths are reconciled at run time).
    #[inline]
    fn push_one<const BD: usize, const BR: usize>(&self, st: &mut MajorantState, rc: f64) {
        let slot = (st.steps % self.lags as u64) as usize;
        let full = st.steps >= self.lags as u64;
        let old = if full { st.ring[slot] } else { 0.0 };
        st.old_max[0] = st.old_max[0].max(old);
        self.push_decays(&mut st.s_lo[..BD], &mut st.s_hi[..BD], rc, old);
        let sums = (
            &mut st.rot_x[..BR],
            &mut st.rot_y[..BR],
            &mut st.rot_e[..BR],
        );
        self.push_rotations(sums, rc, old);
        st.ring[slot] = rc;
        st.steps += 1;
    }

    /// The decay sums of one channel: [lo, hi] ∋ s with s ← μ s + r − μ^K·old, each end
    /// rounded its own way (upper: μ·hi up, + r up, − inf(μ^K)·old rounded down, result up;
    /// lower: the mirror with sup(μ^K)), so s stays enclosed since s, r, old ≥ 0.
    #[inline]
    fn push_decays(&self, s_lo: &mut [Lanes], s_hi: &mut [Lanes], rc: f64, old: f64) {
        let (hot, b) = (&self.hot, s_lo.len());
        let consts = hot.decay[..b]
            .iter()
            .zip(&hot.decay_lag_lo[..b])
            .zip(&hot.decay_lag_hi[..b]);
        for ((lo, hi), ((u, q_lo), q_hi)) in s_lo.iter_mut().zip(s_hi.iter_mut()).zip(consts) {
            // Copies in and out, so that the lanes are independent of any aliasing.
            let (lo0, hi0) = (*lo, *hi);
            let (mut lo1, mut hi1) = ([0.0; LANES], [0.0; LANES]);
            for l in 0..LANES {
                let h = up(up_mul(u[l], hi0[l]), rc);
                hi1[l] = succ(h - pred(q_lo[l] * old));
                let d = pred(pred(u[l] * lo0[l]) + rc);
                lo1[l] = pred(d - up_mul(q_hi[l], old)).max(0.0);
            }
            (*lo, *hi) = (lo1, hi1);
        }
    }

    /// The rotation sums of one channel: z̃ ← z z̃ + r − z̃^K·old in binary64 with the error
    /// bound e (module docs: two dot products of at most four terms, the dot-product lemma).
    #[inline]
    fn push_rotations(&self, (xs, ys, es): RotSums<'_>, rc: f64, old: f64) {
        let (k, b) = (&self.hot.rot, xs.len());
        let blocks = xs.iter_mut().zip(ys.iter_mut()).zip(es.iter_mut());
        let consts = (k.c[..b].iter().zip(&k.s[..b])).zip(k.c_abs[..b].iter().zip(&k.s_abs[..b]));
        let lags = (k.nu[..b].iter().zip(&k.lag_mag[..b]))
            .zip(k.lag_x[..b].iter().zip(&k.lag_y[..b]).zip(&k.lag_e[..b]));
        for (((xs, ys), es), (((cs, ss), (ca, sa)), ((nu, qmag), ((qx, qy), qe)))) in
            blocks.zip(consts.zip(lags))
        {
            // Copies in and out, so that the lanes are independent of any aliasing.
            let (x0, y0, e0) = (*xs, *ys, *es);
            let (mut x1, mut y1, mut e1) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
            for l in 0..LANES {
                let (x, y) = (x0[l], y0[l]);
                let (xa, ya) = (x.abs(), y.abs());
                let terms = up(
                    up(up(up_mul(ca[l], xa), up_mul(sa[l], ya)), rc),
                    up(
                        up(up_mul(sa[l], xa), up_mul(ca[l], ya)),
                        up_mul(qmag[l], old),
                    ),
                );
                let e = up(up_mul(nu[l], e0[l]), up_mul(GAMMA4, terms));
                e1[l] = up(up(e, ROT_FLOOR), up_mul(qe[l], old));
                x1[l] = cs[l] * x - ss[l] * y + rc - qx[l] * old;
                y1[l] = ss[l] * x + cs[l] * y - qy[l] * old;
            }
            (*xs, *ys, *es) = (x1, y1, e1);
        }
    }

    /// `out_i` ← upper bound of `out_i` + W^Δ_{k,i} (module docs): Σ_c Σ_f α·s with each
    /// product at its worst end (decays: the end of [s_lo, s_hi] by the sign of α; rotations:
    /// a x̃ + b ỹ + (|a| + |b|)e, with |a| + |b| rounded up once at the design), plus y·max of
    /// the old radii; every product and every addition rounded up, in the basis order. Up to
    /// [`LANES`] outputs are summed side by side, each in that order.
    pub(crate) fn add_radius(&self, st: &MajorantState, out: &mut [f64]) {
        let (n, m) = (self.n, self.m);
        let (nd, nr) = (self.basis.decay.len(), self.basis.rotation.len());
        let terms = nd + 3 * nr + 1;
        let blocks = self.hot.lanes.chunks_exact(m * terms);
        let n = n.min(out.len());
        for (outs, block) in out[..n].chunks_mut(LANES).zip(blocks) {
            let mut acc = [0.0; LANES];
            for (a, o) in acc.iter_mut().zip(outs.iter()) {
                *a = *o;
            }
            for (c, k) in block.chunks_exact(terms).enumerate() {
                let (k_dec, rest) = k.split_at(nd);
                let (k_rot, k_tail) = rest.split_at(3 * nr);
                let bd = nd.div_ceil(LANES);
                let ends = channel_lanes(&st.s_lo, c, bd)
                    .iter()
                    .zip(channel_lanes(&st.s_hi, c, bd));
                for (k, (lo, hi)) in k_dec.iter().zip(ends) {
                    lanes_add_end(&mut acc, k, *lo, *hi);
                }
                let br = nr.div_ceil(LANES);
                let sums = channel_lanes(&st.rot_x, c, br)
                    .iter()
                    .zip(channel_lanes(&st.rot_y, c, br))
                    .zip(channel_lanes(&st.rot_e, c, br));
                for (k, ((x, y), e)) in k_rot.chunks_exact(3).zip(sums) {
                    lanes_add(&mut acc, &k[0], *x);
                    lanes_add(&mut acc, &k[1], *y);
                    lanes_add(&mut acc, &k[2], *e);
                }
                lanes_add(&mut acc, &k_tail[0], st.old_max[c]);
            }
            for (o, a) in outs.iter_mut().zip(acc) {
                *o = a;
            }
        }
    }
}

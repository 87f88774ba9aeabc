//! Observer design and its exact certificate (docs/design.md §6, "Cooperative transform" and
//! "Ultimate width"; the paper's assumptions A1–A3 and (30)–(36)).
//!
//! Everything reported as certified here is decided in the exact layer. Floating point (faer)
//! is used only to *propose* a transformation G when none is given, and the proposal is then
//! verified exactly like a user-supplied one.
//!
//! Every check records a typed [`Claim`]; a check that cannot be carried out (an exact-layer
//! error, a refused proposal) records why instead of being skipped, and the design is returned
//! only when every structural claim holds.

mod claim;
mod sampled_width;

pub use claim::{no_witness_text, Claim, ClaimDetail, ClaimName, HullWidths, MetzlerUnavailable};
pub use sampled_width::{width_recursion, SampledWidth, SampledWidthError, WidthRecursion};

use super::poles::{pole_polynomial, Pole, PoleError};
use super::spec::{ObserverSpec, RBox};
use super::transform::{Transform, TransformError};
use crate::exact::{
    char_poly, metzler, metzler_hurwitz, routh_hurwitz_poly, ExactError, Poly, RMat, Rational,
};
use crate::verdict::VerdictLabel;
use std::sync::Arc;
use thiserror::Error;

use super::hull::{certify_hull, continuous_floor_reference, HullDesign, HullSettings, HullSpec};

/// Where the transformation G came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GSource {
    /// Given in the spec.
    Given,
    /// Rows are exact left eigenvectors for exactly rational eigenvalues (E exactly diagonal).
    ExactEigenvectors,
    /// faer's eigenvectors, inverted and rounded to rationals (then verified exactly).
    SnappedEigenvectors,
}

/// Where the gain L came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LSource {
    /// Given in the spec.
    Given,
    /// Placed exactly at the requested poles ([`place_poles`]).
    Placed(Vec<Pole>),
}

/// A verified observer design: the exact matrices of (30)–(34) and the witnesses.
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    /// Observer gain L (n×p).
    pub l: RMat,
    /// How L was obtained.
    pub l_source: LSource,
    /// Transformation G (n×n), Z = Gσ.
    pub g: RMat,
    /// How G was obtained.
    pub g_source: GSource,
    /// R = G⁻¹.
    pub r: RMat,
    /// E = G(A − LC)R, certified Metzler and Hurwitz.
    pub e: RMat,
    /// GL (n×p).
    pub gl: RMat,
    /// GB (n×m).
    pub gb: RMat,
    /// Hurwitz witness v = (−E)⁻¹·1 > 0 with Ev < 0.
    pub hurwitz_v: Vec<Rational>,
    /// Initial box of Z: [G⁺σ̲ − G⁻σ̄, G⁺σ̄ − G⁻σ̲].
    pub z0: RBox,
    /// Ultimate width of the Z box, W_Z∞ = (−E)⁻¹(|GB|w_Δ + |GL|w_η), exact.
    pub width_z: Vec<Rational>,
    /// Ultimate width of the σ box, W_σ∞ = |R| W_Z∞, exact.
    pub width_sigma: Vec<Rational>,
    /// Certified upper bound of the sampled-data ultimate width (σ coordinates), when the spec
    /// gives `bounds.rate`.
    pub sampled_width_sigma: Option<Vec<f64>>,
    /// The invariant Z width Ŵ_Z that proves `sampled_width_sigma` (M·Ŵ_Z + d ≤ Ŵ_Z).
    pub sampled_width_z: Option<Vec<f64>>,
}

/// The outcome of [`certify`]: every claim with its verdict, the certified error hull and,
/// when the Metzler claims hold, the verified Metzler design.
#[derive(Clone, Debug)]
pub struct Certification {
    /// Claims in the order they were checked.
    pub claims: Vec<Claim>,
    /// The Metzler design, present when G, R, E were obtained and E is Metzler and Hurwitz.
    pub design: Option<Design>,
    /// The LMI (41) outcome, when the spec has an `[lmi]` table and E was certified.
    pub lmi: Option<super::lmi_claims::LmiRecord>,
    /// The certified error hull of the gain (constant Δ box of the spec), when A − LC is
    /// Hurwitz and the hull certified.
    pub hull: Option<Arc<HullDesign>>,
}

impl PartialEq for Certification {
    /// Equal claims, Metzler design and LMI record (the hull design is a function of the spec
    /// and is summarised by its claim).
    fn eq(&self, other: &Self) -> bool {
        self.claims == other.claims && self.design == other.design && self.lmi == other.lmi
    }
}

impl Certification {
    /// `true` when no claim is refuted or inconclusive and the envelope is certified: by the
    /// error hull or by the Metzler claims. Claims that do not apply
    /// ([`VerdictLabel::NotAvailable`]) count neither way.
    pub fn all_certified(&self) -> bool {
        let decided = self.claims.iter().all(|c| {
            matches!(
                c.verdict,
                VerdictLabel::Certified | VerdictLabel::NotAvailable
            )
        });
        decided && (self.hull.is_some() || self.design.is_some())
    }

    /// The certified upper bounds of the ultimate σ widths of the envelope gtrack produces
    /// (the error hull ∩ the Metzler envelope): per component the smaller of the hull's
    /// ultimate width and the Metzler sampled-data bound when both exist.
    pub fn sampled_sigma_upper(&self) -> Option<Vec<f64>> {
        let hull = self.hull.as_ref().map(|h| h.widths().ultimate_upper);
        let metzler = self
            .design
            .as_ref()
            .and_then(|d| d.sampled_width_sigma.clone());
        match (hull, metzler) {
            (Some(h), Some(m)) => Some(h.iter().zip(&m).map(|(a, b)| a.min(*b)).collect()),
            (h, m) => h.or(m),
        }
    }
}

/// Exact rank by Gaussian elimination.
pub fn rank(m: &RMat) -> usize {
    let (rows, cols) = m.shape();
    let mut a: Vec<Vec<Rational>> = (0..rows).map(|i| m.row(i).to_vec()).collect();
    let mut r = 0;
    for c in 0..cols {
        let Some(p) = (r..rows).find(|&i| a[i][c] != 0) else {
            continue;
        };
        a.swap(r, p);
        for i in r + 1..rows {
            if a[i][c] == 0 {
                continue;
            }
            let f = Rational::from(&a[i][c] / &a[r][c]);
            for j in c..cols {
                let t = Rational::from(&f * &a[r][j]);
                a[i][j] -= t;
            }
        }
        r += 1;
        if r == rows {
            break;
        }
    }
    r
}

/// The observability matrix [C; CA; …; CA^{n−1}] (np × n), exactly.
pub fn observability_matrix(a: &RMat, c: &RMat) -> Result<RMat, ExactError> {
    let n = a.rows();
    let mut rows = Vec::new();
    let mut block = c.clone();
    for _ in 0..n {
        for i in 0..block.rows() {
            rows.push(block.row(i).to_vec());
        }
        block = block.mul(a)?;
    }
    RMat::from_rows(rows)
}

/// Why exact pole placement failed.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum PlaceError {
    /// The number of poles is not n.
    #[error("need {n} poles, got {got}")]
    PoleCount {
        /// The state dimension.
        n: usize,
        /// Poles given.
        got: usize,
    },
    /// The poles are not closed under conjugation.
    #[error(transparent)]
    Poles(#[from] PoleError),
    /// The observability matrix is singular.
    #[error("(A, C) is not observable: O is singular")]
    NotObservable {
        /// The exact layer's reason.
        #[source]
        source: ExactError,
    },
    /// p > 1 and no output combination of the list tried observes (A, wᵀC).
    #[error(
        "no output combination w among the {tried} tried makes (A, wᵀC) observable (rank-one \
         placement needs a cyclic A); give L instead"
    )]
    NoObservableCombination {
        /// How many combinations were tried.
        tried: usize,
    },
    /// A shape that does not fit (the exact layer says which).
    #[error(transparent)]
    Exact(#[from] ExactError),
}

/// Exact pole placement: L with det(sI − (A − LC)) = ∏(s − pᵢ) for real poles and conjugate
/// pairs (the claim `gain` checks this identity exactly on the result).
///
/// - p = 1: Ackermann's formula for observers, L = q(A)·O⁻¹·e_n with q(s) = ∏(s − pᵢ) (real
///   coefficients: a pair a ± bi contributes s² − 2as + a² + b², [`pole_polynomial`]) and O the
///   observability matrix of (A, C).
/// - p > 1: a rank-one gain L = L₁wᵀ. w is the first of [`output_combinations`] for which
///   (A, wᵀC) is observable (the exact rank of its observability matrix), and L₁ is placed by
///   Ackermann's formula for the single output wᵀy. Then A − LC = A − L₁(wᵀC), so the
///   characteristic polynomial is q. The list is deterministic, so a spec's poles always give
///   the same L.
///
/// ## Reference
/// J. Ackermann, "Der Entwurf linearer Regelungssysteme im Zustandsraum", *Regelungstechnik* 20
/// (1972) 297–300; the observer form is the dual of the state-feedback formula.
pub fn place_poles(a: &RMat, c: &RMat, poles: &[Pole]) -> Result<RMat, PlaceError> {
    let n = a.rows();
    if poles.len() != n {
        return Err(PlaceError::PoleCount {
            n,
            got: poles.len(),
        });
    }
    let q = pole_polynomial(poles)?;
    if c.rows() == 1 {
        return ackermann(a, c, &q);
    }
    let combinations = output_combinations(c.rows(), n);
    for w in &combinations {
        let row = RMat::from_rows(vec![w.clone()])?;
        let cw = row.mul(c)?;
        if rank(&observability_matrix(a, &cw)?) == n {
            return Ok(ackermann(a, &cw, &q)?.mul(&row)?);
        }
    }
    Err(PlaceError::NoObservableCombination {
        tried: combinations.len(),
    })
}

/// Ackermann's formula for one output row `c` (1×n): L = q(A)·O⁻¹·e_n.
fn ackermann(a: &RMat, c: &RMat, q: &Poly) -> Result<RMat, PlaceError> {
    let n = a.rows();
    let o = observability_matrix(a, c)?;
    let oinv = o
        .inverse()
        .map_err(|source| PlaceError::NotObservable { source })?;
    // q(A) = Σ q_k A^k
    let mut qa = RMat::zeros(n, n);
    let mut ak = RMat::identity(n);
    for qk in &q.coeffs {
        qa = qa.add(&ak.scale(qk))?;
        ak = ak.mul(a)?;
    }
    let mut en = RMat::zeros(n, 1);
    en[(n - 1, 0)] = Rational::from(1);
    Ok(qa.mul(&oinv)?.mul(&en)?)
}

/// The output combinations w ∈ ℚᵖ tried by [`place_poles`] for p > 1, in order: the unit
/// vectors e₁, …, e_p (one output alone), the sum of all outputs, then the moment vectors
/// (1, k, k², …, k^{p−1}) for k = 2, …, np + 1. For a cyclic A with (A, C) observable, the
/// combinations that fail are the zeros of det O(w), a nonzero polynomial of degree n in w;
/// along the moment vectors it is a polynomial of degree ≤ n(p − 1) in k, so one of the np
/// values of k succeeds unless it vanishes on the whole moment curve. The list is a heuristic;
/// [`PlaceError::NoObservableCombination`] reports when it is exhausted.
pub fn output_combinations(p: usize, n: usize) -> Vec<Vec<Rational>> {
    let mut out: Vec<Vec<Rational>> = (0..p)
        .map(|i| (0..p).map(|j| Rational::from(u32::from(i == j))).collect())
        .collect();
    out.push(vec![Rational::from(1); p]);
    for k in 2..=(n * p + 1) {
        let k = Rational::from(k as u64);
        let mut w = vec![Rational::from(1)];
        for j in 1..p {
            w.push(Rational::from(&w[j - 1] * &k));
        }
        out.push(w);
    }
    out
}

/// The continued-fraction convergents of `x` with denominators ≤ `max_den`, coarsest first
/// (used only to *guess* exact eigenvalues; every guess is then checked exactly). A float
/// eigenvalue of a larger matrix can be off by 10⁻⁵ relative (n = 8 chains), so the root is
/// often an early convergent (−9 for −8.99998) rather than the last one.
fn convergents(x: f64, max_den: u64) -> Vec<Rational> {
    let Some(exact) = Rational::from_f64(x) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let (mut h0, mut h1) = (rug::Integer::from(0), rug::Integer::from(1));
    let (mut k0, mut k1) = (rug::Integer::from(1), rug::Integer::from(0));
    let mut rem = exact;
    for _ in 0..64 {
        let a = rem.clone().floor().numer().clone();
        let h2 = Rational::from(&a * &h1).numer().clone() + &h0;
        let k2 = Rational::from(&a * &k1).numer().clone() + &k0;
        if k2 > max_den {
            break;
        }
        out.push(Rational::from((h2.clone(), k2.clone())));
        (h0, h1, k0, k1) = (h1, h2, k1, k2);
        let frac = Rational::from(&rem - &a);
        if frac == 0 {
            break;
        }
        rem = frac.recip();
    }
    out
}

/// Exact null vector of a rank-(n−1) square matrix (free variable set to 1).
fn null_vector(m: &RMat) -> Option<Vec<Rational>> {
    let n = m.rows();
    let mut a: Vec<Vec<Rational>> = (0..n).map(|i| m.row(i).to_vec()).collect();
    let mut pivots = Vec::new();
    let mut r = 0;
    for c in 0..n {
        let Some(p) = (r..n).find(|&i| a[i][c] != 0) else {
            continue;
        };
        a.swap(r, p);
        let inv = Rational::from(a[r][c].recip_ref());
        for j in 0..n {
            a[r][j] *= &inv;
        }
        for i in 0..n {
            if i != r && a[i][c] != 0 {
                let f = a[i][c].clone();
                for j in 0..n {
                    let t = Rational::from(&f * &a[r][j]);
                    a[i][j] -= t;
                }
            }
        }
        pivots.push(c);
        r += 1;
    }
    if pivots.len() != n - 1 {
        return None;
    }
    let free = (0..n).find(|c| !pivots.contains(c))?;
    let mut v = vec![Rational::new(); n];
    v[free] = Rational::from(1);
    for (row, &pc) in pivots.iter().enumerate() {
        v[pc] = -a[row][free].clone();
    }
    Some(v)
}

/// Why no transformation G was proposed (the spec gives none).
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum GRefusal {
    /// faer's eigenvalue decomposition failed.
    #[error("the eigenvalue solver failed on A − LC")]
    EigenSolverFailed,
    /// A − LC has a complex spectrum (floating estimate, (re, im) pairs).
    #[error("{}", complex_spectrum(.values))]
    ComplexSpectrum {
        /// The eigenvalue estimates.
        values: Vec<(f64, f64)>,
    },
    /// An exact rational eigenvalue without an exact eigenvector (rank defect ≠ 1).
    #[error("no exact eigenvector for eigenvalue {eigenvalue}")]
    NoExactEigenvector {
        /// The eigenvalue.
        eigenvalue: Rational,
    },
    /// The floating eigenvector matrix could not be inverted.
    #[error("eigenvector matrix is singular: repeated eigenvalues?")]
    SingularEigenvectors,
    /// An entry of the inverted eigenvector matrix is not finite.
    #[error("eigenvector entry {value} is not finite")]
    NonFiniteEntry {
        /// The entry.
        value: f64,
    },
    /// A shape that does not fit (the exact layer says which).
    #[error(transparent)]
    Exact(#[from] ExactError),
}

/// The message of [`GRefusal::ComplexSpectrum`]: for n = 2 no constant G exists at all.
fn complex_spectrum(values: &[(f64, f64)]) -> String {
    if values.len() == 2 {
        format!(
            "A − LC has a complex spectrum {values:?}: every 2×2 Metzler matrix has a real \
             spectrum, so no constant G makes E Metzler; choose real poles"
        )
    } else {
        format!(
            "A − LC has a complex spectrum {values:?}: no transform proposed; a Metzler E \
             with this spectrum may exist for n ≥ 3, so supply G to have it verified"
        )
    }
}

/// Proposes G (untrusted until verified by the claims): exact left eigenvectors when every
/// eigenvalue of H = A − LC is a rational root of `p` = det(sI − H), else faer's eigenvectors
/// inverted and rounded to 12 significant digits.
fn propose_g(h: &RMat, p: &Poly) -> Result<(RMat, GSource), GRefusal> {
    let n = h.rows();
    let f = h.to_f64_rows();
    let m = faer::Mat::<f64>::from_fn(n, n, |i, j| f[i][j]);
    let eig = m.eigen().map_err(|_| GRefusal::EigenSolverFailed)?;
    let s = eig.S().column_vector();
    let values: Vec<(f64, f64)> = (0..n).map(|i| (s[i].re, s[i].im)).collect();
    let scale = values
        .iter()
        .map(|(r, i)| r.abs().max(i.abs()))
        .fold(1.0, f64::max);
    if values.iter().any(|(_, im)| im.abs() > 1e-9 * scale) {
        return Err(GRefusal::ComplexSpectrum { values });
    }
    if let Some(g) = exact_eigenvector_g(h, p, &values)? {
        return Ok((g, GSource::ExactEigenvectors));
    }
    let u = eig.U();
    let v = faer::Mat::<f64>::from_fn(n, n, |i, j| u[(i, j)].re);
    Ok((snapped_inverse(&v)?, GSource::SnappedEigenvectors))
}

/// The exact route: when the rounded eigenvalue estimates are n distinct exact roots of `p`,
/// the rows of G are exact left eigenvectors (null vectors of (H − λI)ᵀ), so E is exactly
/// diagonal. `None` when the estimates are not exact roots (the float route is tried then).
fn exact_eigenvector_g(
    h: &RMat,
    p: &Poly,
    values: &[(f64, f64)],
) -> Result<Option<RMat>, GRefusal> {
    let n = h.rows();
    // For each estimate, the convergent nearest to it among those that are exact roots of p.
    let guesses: Option<Vec<Rational>> = values
        .iter()
        .map(|(re, _)| {
            convergents(*re, 1_000_000)
                .into_iter()
                .filter(|q| p.eval(q) == 0)
                .min_by(|a, b| (a.to_f64() - re).abs().total_cmp(&(b.to_f64() - re).abs()))
        })
        .collect();
    let Some(mut roots) = guesses else {
        return Ok(None);
    };
    roots.sort();
    roots.dedup();
    if roots.len() != n || roots.iter().any(|q| p.eval(q) != 0) {
        return Ok(None);
    }
    let mut rows = Vec::with_capacity(n);
    for q in roots {
        let shifted = h.sub(&RMat::identity(n).scale(&q))?.transpose();
        match null_vector(&shifted) {
            Some(v) => rows.push(v),
            None => return Err(GRefusal::NoExactEigenvector { eigenvalue: q }),
        }
    }
    Ok(Some(RMat::from_rows(rows)?))
}

/// The float route: G = V⁻¹ for faer's eigenvector matrix V, each entry rounded to 12
/// significant decimal digits and read as an exact rational.
fn snapped_inverse(v: &faer::Mat<f64>) -> Result<RMat, GRefusal> {
    use faer::linalg::solvers::DenseSolveCore;
    let inv = v.partial_piv_lu().inverse();
    let vinv: Vec<Vec<f64>> = (0..inv.nrows())
        .map(|i| (0..inv.ncols()).map(|j| inv[(i, j)]).collect())
        .collect();
    if !vinv.iter().flatten().all(|x| x.is_finite()) {
        return Err(GRefusal::SingularEigenvectors);
    }
    let mut rows = Vec::with_capacity(vinv.len());
    for row in &vinv {
        let snapped = row
            .iter()
            .map(|&x| {
                crate::exact::parse_rational(&format!("{x:.11e}"))
                    .map_err(|_| GRefusal::NonFiniteEntry { value: x })
            })
            .collect::<Result<Vec<_>, _>>()?;
        rows.push(snapped);
    }
    Ok(RMat::from_rows(rows)?)
}

/// The exact input of the width dynamics, c = |GB| w_Δ + |GL| w_η (docs/design.md §6).
pub fn width_input(
    gb: &RMat,
    gl: &RMat,
    w_delta: &[Rational],
    w_eta: &[Rational],
) -> Result<Vec<Rational>, ExactError> {
    let a = gb.abs().mul(&RMat::column(w_delta.to_vec()))?;
    let b = gl.abs().mul(&RMat::column(w_eta.to_vec()))?;
    Ok(a.add(&b)?.as_slice().to_vec())
}

/// Initial Z box from the σ box: [G⁺σ̲ − G⁻σ̄, G⁺σ̄ − G⁻σ̲] (exact; the tight image of a box
/// under a linear map, `proofs/sign-split.md`).
pub fn initial_z_box(g: &RMat, sigma0: &RBox) -> Result<RBox, ExactError> {
    let (gp, gn) = (g.pos_part(), g.neg_part());
    let lo = RMat::column(sigma0.lower.clone());
    let hi = RMat::column(sigma0.upper.clone());
    let z_lo = gp.mul(&lo)?.sub(&gn.mul(&hi)?)?;
    let z_hi = gp.mul(&hi)?.sub(&gn.mul(&lo)?)?;
    Ok(RBox {
        lower: z_lo.as_slice().to_vec(),
        upper: z_hi.as_slice().to_vec(),
    })
}

/// Runs every design claim of docs/design.md §6 on a validated spec: observability, the gain,
/// A − LC Hurwitz, the error hull of the gain, then the Metzler claims (G given or proposed)
/// and the LMI.
pub fn certify(spec: &ObserverSpec) -> Certification {
    let mut claims = Vec::new();
    let mut rec = Record(&mut claims);
    let (mut design, mut lmi, mut hull) = (None, None, None);
    if let Ok(front) = front_claims(spec, &mut rec) {
        hull = front
            .hurwitz
            .then(|| hull_claim(spec, &front.l, &mut rec))
            .flatten();
        if let Ok(Some((d, input))) = metzler_claims(spec, front, hull.is_some(), &mut rec) {
            lmi = spec
                .lmi
                .as_ref()
                .map(|sec| super::lmi_claims::lmi_record(&d.e, sec, &input));
            design = Some(d);
        }
    }
    if let Some(rec) = &lmi {
        claims.push(rec.claim.clone());
    } else if spec.lmi.is_some() && design.is_none() && hull.is_some() {
        claims.push(Claim::new(ClaimDetail::LmiNotAvailable));
    }
    Certification {
        claims,
        design,
        lmi,
        hull,
    }
}

/// The design stopped before every structural claim held; the recorded claims say why.
struct Stopped;

/// The claims of one certification, in the order they are checked.
struct Record<'a>(&'a mut Vec<Claim>);

impl Record<'_> {
    /// Records the claim of `detail`.
    fn push(&mut self, detail: ClaimDetail) {
        self.0.push(Claim::new(detail));
    }

    /// Records the claim that stops the design.
    fn stop(&mut self, detail: ClaimDetail) -> Stopped {
        self.push(detail);
        Stopped
    }

    /// The value, or a recorded `claim` that could not be computed and why.
    fn exact<T>(&mut self, claim: ClaimName, r: Result<T, ExactError>) -> Result<T, Stopped> {
        r.map_err(|error| self.stop(ClaimDetail::NotComputed { claim, error }))
    }
}

/// What the claims before the envelope establish: the gain and the error dynamics.
struct Front {
    l: RMat,
    l_source: LSource,
    /// H = A − LC.
    h: RMat,
    /// det(sI − H).
    p: Poly,
    /// A − LC is certified Hurwitz.
    hurwitz: bool,
}

/// Observability, the gain and A − LC Hurwitz.
fn front_claims(spec: &ObserverSpec, rec: &mut Record<'_>) -> Result<Front, Stopped> {
    observability_claim(spec, rec)?;
    let (l, l_source) = gain(spec, rec)?;
    let (h, p) = error_dynamics_claims(spec, &l, &l_source, rec)?;
    let hurwitz = rec.0.last().is_some_and(|c| {
        c.name == ClaimName::AMinusLcHurwitz && c.verdict == VerdictLabel::Certified
    });
    Ok(Front {
        l,
        l_source,
        h,
        p,
        hurwitz,
    })
}

/// The error-hull claim for the gain `l` (the spec's constant Δ box; no majorant, which only
/// time-varying boxes need): the certified design, or `None` with the reason recorded.
fn hull_claim(spec: &ObserverSpec, l: &RMat, rec: &mut Record<'_>) -> Option<Arc<HullDesign>> {
    let hs = HullSpec {
        a: spec.a.clone(),
        b: spec.b.clone(),
        c: spec.c.clone(),
        l: l.clone(),
        h: spec.sample_period.clone(),
        disturbance: spec.disturbance.clone(),
        noise: spec.noise.clone(),
        initial: spec.initial.clone(),
    };
    let settings = HullSettings {
        majorant: None,
        ..HullSettings::default()
    };
    match certify_hull(&hs, &settings) {
        Ok(d) => {
            let w = d.widths();
            rec.push(ClaimDetail::ErrorHullWidth(HullWidths {
                h: spec.sample_period.clone(),
                lags: d.lags(),
                upper: w.ultimate_upper,
                lower: w.ultimate_lower,
                floor: continuous_floor_reference(&hs).ok().map(|f| f.widths),
            }));
            Some(Arc::new(d))
        }
        Err(why) => {
            rec.push(ClaimDetail::ErrorHullNotCertified(why));
            None
        }
    }
}

/// The Metzler claims (G, R, E Metzler and Hurwitz, Z(0), widths); the design and the width
/// input c = |GB|w_Δ + |GL|w_η when all of them hold. Without a given G and without a
/// proposal, the Metzler envelope is not available (`Ok(None)`) when the hull certifies the
/// envelope, and the design stops otherwise.
fn metzler_claims(
    spec: &ObserverSpec,
    front: Front,
    hull_certified: bool,
    rec: &mut Record<'_>,
) -> Result<Option<(Design, Vec<Rational>)>, Stopped> {
    let Front {
        l, l_source, h, p, ..
    } = front;
    let (g, g_source) = match &spec.g {
        Some(g) => (g.clone(), GSource::Given),
        None => match propose_g(&h, &p) {
            // A proposal is gtrack's guess, not the user's claim: when the hull certifies the
            // envelope and the proposal does not make E Metzler and Hurwitz (a snapped float G),
            // the Metzler envelope is not available rather than failed.
            Ok((g, _)) if hull_certified && !proposal_holds(&h, &g) => {
                match MetzlerUnavailable::of(&p) {
                    Some(reason) => {
                        rec.push(ClaimDetail::MetzlerNotAvailable(reason));
                        return Ok(None);
                    }
                    None => (g, GSource::SnappedEigenvectors),
                }
            }
            Ok(found) => found,
            // Not available only when the inputs justify it (MetzlerUnavailable::of).
            Err(why) => match MetzlerUnavailable::of(&p).filter(|_| hull_certified) {
                Some(reason) => {
                    rec.push(ClaimDetail::MetzlerNotAvailable(reason));
                    return Ok(None);
                }
                None => return Err(rec.stop(ClaimDetail::TransformNotProposed(why))),
            },
        },
    };
    let t = transform_claim(spec, &l, &g, g_source, rec)?;
    let hurwitz_v = cooperative_claims(&t, rec)?;
    let z0 = rec.exact(ClaimName::InitialZBox, initial_z_box(&t.g, &spec.initial))?;
    rec.push(ClaimDetail::InitialZBox(z0.clone()));
    let w = width_claims(spec, &t, rec)?;
    let sampled = sampled_claim(spec, &t, &w.input, rec);
    let design = Design {
        l,
        l_source,
        g: t.g,
        g_source,
        r: t.r,
        e: t.e,
        gl: t.gl,
        gb: t.gb,
        hurwitz_v,
        z0,
        width_z: w.z,
        width_sigma: w.sigma,
        sampled_width_sigma: sampled.as_ref().map(|s| s.width_sigma.clone()),
        sampled_width_z: sampled.map(|s| s.width_z),
    };
    Ok(Some((design, w.input)))
}

/// `true` when G is invertible and E = G·H·G⁻¹ is exactly Metzler and Hurwitz (the check of a
/// proposal before its claims are recorded; the claims then decide again).
fn proposal_holds(h: &RMat, g: &RMat) -> bool {
    let e = g.inverse().and_then(|r| g.mul(h)?.mul(&r));
    let Ok(e) = e else {
        return false;
    };
    let is_metzler = matches!(metzler(&e), Ok(v) if v.is_certified());
    is_metzler && matches!(metzler_hurwitz(&e), Ok(v) if v.is_certified())
}

/// A1: the exact rank of the observability matrix (the design goes on either way).
fn observability_claim(spec: &ObserverSpec, rec: &mut Record<'_>) -> Result<(), Stopped> {
    let o = rec.exact(
        ClaimName::Observable,
        observability_matrix(&spec.a, &spec.c),
    )?;
    rec.push(ClaimDetail::Observable {
        rank: rank(&o),
        n: spec.n(),
    });
    Ok(())
}

/// The gain: given, or placed exactly at the spec's poles.
fn gain(spec: &ObserverSpec, rec: &mut Record<'_>) -> Result<(RMat, LSource), Stopped> {
    match (&spec.l, &spec.poles) {
        (Some(l), _) => Ok((l.clone(), LSource::Given)),
        (None, Some(poles)) => match place_poles(&spec.a, &spec.c, poles) {
            Ok(l) => Ok((l, LSource::Placed(poles.clone()))),
            Err(why) => Err(rec.stop(ClaimDetail::GainNotPlaced(why))),
        },
        (None, None) => Err(rec.stop(ClaimDetail::GainMissing)),
    }
}

/// H = A − LC and p = det(sI − H); the placed-gain claim (when placed) and Routh–Hurwitz on p
/// (the design goes on either way: the Metzler–Hurwitz claims on E decide).
fn error_dynamics_claims(
    spec: &ObserverSpec,
    l: &RMat,
    l_source: &LSource,
    rec: &mut Record<'_>,
) -> Result<(RMat, Poly), Stopped> {
    let name = ClaimName::AMinusLcHurwitz;
    let lc = rec.exact(name, l.mul(&spec.c))?;
    let h = rec.exact(name, spec.a.sub(&lc))?;
    let p = rec.exact(name, char_poly(&h))?;
    if let LSource::Placed(poles) = l_source {
        rec.push(ClaimDetail::GainPlaced {
            l: l.clone(),
            poles: poles.clone(),
            char_poly: p.clone(),
        });
    }
    rec.push(ClaimDetail::AMinusLcHurwitz {
        routh: routh_hurwitz_poly(&p),
        char_poly: p.clone(),
    });
    Ok((h, p))
}

/// R = G⁻¹, E = G(A − LC)R, GL, GB derived once ([`Transform::derive`]); a singular G is
/// refuted.
fn transform_claim(
    spec: &ObserverSpec,
    l: &RMat,
    g: &RMat,
    source: GSource,
    rec: &mut Record<'_>,
) -> Result<Transform, Stopped> {
    match Transform::derive(&spec.a, &spec.b, &spec.c, l, g) {
        Ok(t) => {
            rec.push(ClaimDetail::TransformInvertible {
                g: t.g.clone(),
                source,
                r: t.r.clone(),
            });
            Ok(t)
        }
        Err(TransformError::SingularG { g }) => Err(rec.stop(ClaimDetail::TransformSingular { g })),
        Err(TransformError::Shape(error)) => Err(rec.stop(ClaimDetail::NotComputed {
            claim: ClaimName::TransformInvertible,
            error,
        })),
    }
}

/// E Metzler and E Hurwitz; the Hurwitz witness v when both are certified.
fn cooperative_claims(t: &Transform, rec: &mut Record<'_>) -> Result<Vec<Rational>, Stopped> {
    let metz = rec.exact(ClaimName::EMetzler, metzler(&t.e))?;
    let is_metzler = metz.is_certified();
    rec.push(ClaimDetail::EMetzler {
        e: t.e.clone(),
        verdict: metz,
    });
    let hur = rec.exact(ClaimName::EHurwitz, metzler_hurwitz(&t.e))?;
    let witness = hur.certificate().map(|w| w.v.clone());
    rec.push(ClaimDetail::EHurwitz(hur));
    match (is_metzler, witness) {
        (true, Some(v)) => Ok(v),
        _ => Err(Stopped),
    }
}

/// The exact continuous-time widths.
struct Widths {
    /// c = |GB|w_Δ + |GL|w_η.
    input: Vec<Rational>,
    /// W_Z∞ = (−E)⁻¹c.
    z: Vec<Rational>,
    /// W_σ∞ = |R|·W_Z∞.
    sigma: Vec<Rational>,
}

/// The ultimate-width claim (E is Metzler and Hurwitz here, so −E is invertible).
fn width_claims(
    spec: &ObserverSpec,
    t: &Transform,
    rec: &mut Record<'_>,
) -> Result<Widths, Stopped> {
    let name = ClaimName::UltimateWidth;
    let (w_delta, w_eta) = (spec.disturbance.widths(), spec.noise.widths());
    let input = rec.exact(name, width_input(&t.gb, &t.gl, &w_delta, &w_eta))?;
    let z = rec.exact(name, t.e.neg().solve(&RMat::column(input.clone())))?;
    let z = z.as_slice().to_vec();
    let sigma = rec.exact(name, t.r.abs().mul(&RMat::column(z.clone())))?;
    let sigma = sigma.as_slice().to_vec();
    rec.push(ClaimDetail::UltimateWidth {
        width_z: z.clone(),
        width_sigma: sigma.clone(),
    });
    Ok(Widths { input, z, sigma })
}

/// The sampled-data width claim, made only when the spec gives `bounds.rate`.
fn sampled_claim(
    spec: &ObserverSpec,
    t: &Transform,
    input: &[Rational],
    rec: &mut Record<'_>,
) -> Option<SampledWidth> {
    let rate = spec.rate.as_ref()?;
    match sampled_width::sampled_width(spec, t, input, rate) {
        Ok(w) => {
            rec.push(ClaimDetail::SampledUltimateWidth {
                h: spec.sample_period.clone(),
                width_z: w.width_z.clone(),
                width_sigma: w.width_sigma.clone(),
            });
            Some(w)
        }
        Err(why) => {
            rec.push(ClaimDetail::SampledWidthNotFound(why));
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn paper_x() -> ObserverSpec {
        let text = include_str!("../../examples/specs/paper-x.toml");
        ObserverSpec::from_toml(text, Path::new("paper-x.toml")).expect("shipped example")
    }

    #[test]
    fn a_shape_that_does_not_fit_is_a_recorded_claim_not_a_silent_stop() {
        let mut spec = paper_x();
        spec.b = RMat::zeros(3, 1);
        let c = certify(&spec);
        let last = c.claims.last().expect("claims up to the failure");
        assert_eq!(last.name, ClaimName::TransformInvertible);
        assert_eq!(last.verdict, VerdictLabel::Inconclusive);
        assert!(
            matches!(
                last.detail,
                ClaimDetail::NotComputed {
                    error: ExactError::Dimension { .. },
                    ..
                }
            ),
            "{last:?}"
        );
        assert!(last
            .detail
            .to_string()
            .starts_with("not computed: dimension mismatch"));
        assert!(c.design.is_none() && c.lmi.is_none() && !c.all_certified());
    }

    #[test]
    fn name_and_verdict_are_derived_from_the_data() {
        let placed = Claim::new(ClaimDetail::GainPlaced {
            l: RMat::zeros(2, 1),
            poles: vec![
                Pole::real(Rational::from(-1)),
                Pole::real(Rational::from(-2)),
            ],
            char_poly: Poly::from_roots(&[Rational::from(-1), Rational::from(-3)]),
        });
        assert_eq!(
            (placed.name, placed.verdict),
            (ClaimName::Gain, VerdictLabel::Refuted)
        );
        let observable = Claim::new(ClaimDetail::Observable { rank: 2, n: 2 });
        assert_eq!(observable.verdict, VerdictLabel::Certified);
        assert_eq!(
            observable.detail.to_string(),
            "rank of the observability matrix [C; CA; …] is 2 (n = 2), exactly"
        );
        // The name honours padding, as the summary's aligned columns need.
        assert_eq!(format!("[{:<8}]", ClaimName::Lmi), "[lmi     ]");
        assert!(ClaimName::EMetzler == "E_metzler");
    }

    #[test]
    fn a_singular_g_is_refuted_with_the_matrix() {
        let mut spec = paper_x();
        spec.g = Some(RMat::parse(&[&["1", "2"], &["2", "4"]]).expect("literal"));
        let c = certify(&spec);
        let refuted = c
            .claims
            .iter()
            .find(|claim| claim.name == ClaimName::TransformInvertible)
            .expect("the transform claim is recorded");
        assert_eq!(refuted.verdict, VerdictLabel::Refuted);
        // Nothing that needs G is claimed after a singular G.
        assert!(c
            .claims
            .iter()
            .all(|claim| claim.name != ClaimName::EMetzler
                || claim.verdict == VerdictLabel::NotAvailable));
        assert!(!c.all_certified());
        assert_eq!(
            refuted.detail.to_string(),
            "G = [[1, 2], [2, 4]] is singular (det G = 0 exactly)"
        );
    }
}

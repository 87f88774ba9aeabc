//! Observer design and its exact certificate (DESIGN.md §6, "Cooperative transform" and
//! "Ultimate width"; the paper's assumptions A1–A3 and (30)–(36)).
//!
//! Everything reported as certified here is decided in the exact layer. Floating point (faer)
//! is used only to *propose* a transformation G when none is given, and the proposal is then
//! verified exactly like a user-supplied one.

use super::spec::{ObserverSpec, RBox};
use crate::exact::{
    char_poly, metzler, metzler_hurwitz, rational_to_decimal, routh_hurwitz_matrix, ExactError,
    Poly, RMat, Rational,
};
use crate::interval::{from_rational, point, sampled_data_matrices, IMat, Interval};
use crate::verdict::{Verdict, VerdictLabel};

/// One claim of a certificate: a name, its verdict, and a human-readable detail with numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct Claim {
    /// Stable machine name, e.g. `E_metzler`.
    pub name: String,
    /// The verdict.
    pub verdict: VerdictLabel,
    /// What was checked and the numbers.
    pub detail: String,
}

impl Claim {
    fn new(name: &str, verdict: VerdictLabel, detail: impl Into<String>) -> Self {
        Claim {
            name: name.to_owned(),
            verdict,
            detail: detail.into(),
        }
    }
}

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
    /// Placed exactly at the requested poles (Ackermann's formula).
    Placed(Vec<Rational>),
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
}

/// The outcome of [`certify`]: every claim with its verdict and, when all structural claims
/// hold, the verified design.
#[derive(Clone, Debug, PartialEq)]
pub struct Certification {
    /// Claims in the order they were checked.
    pub claims: Vec<Claim>,
    /// The design, present when G, R, E were obtained and E is Metzler and Hurwitz.
    pub design: Option<Design>,
    /// The LMI (41) outcome, when the spec has an `[lmi]` table and E was certified.
    pub lmi: Option<super::lmi_claims::LmiRecord>,
}

impl Certification {
    /// `true` when every claim is certified.
    pub fn all_certified(&self) -> bool {
        !self.claims.is_empty()
            && self
                .claims
                .iter()
                .all(|c| c.verdict == VerdictLabel::Certified)
    }
}

fn dec(q: &Rational) -> String {
    rational_to_decimal(q, 10)
}

fn dec_vec(v: &[Rational]) -> String {
    format!("[{}]", v.iter().map(dec).collect::<Vec<_>>().join(", "))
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

/// Exact pole placement for a single-output pair (A, C) by Ackermann's formula for observers:
/// L = p(A)·O⁻¹·e_n with p(s) = ∏(s − pᵢ) and O the observability matrix. Then
/// det(sI − (A − LC)) = p(s) exactly (checked by the caller's claim).
///
/// ## Reference
/// J. Ackermann, "Der Entwurf linearer Regelungssysteme im Zustandsraum", *Regelungstechnik* 20
/// (1972) 297–300; the observer form is the dual of the state-feedback formula.
pub fn place_poles(a: &RMat, c: &RMat, poles: &[Rational]) -> Result<RMat, String> {
    let n = a.rows();
    if c.rows() != 1 {
        return Err(format!(
            "pole placement needs a single output (p = 1), C has {} rows",
            c.rows()
        ));
    }
    if poles.len() != n {
        return Err(format!("need {n} poles, got {}", poles.len()));
    }
    let o = observability_matrix(a, c).map_err(|e| e.to_string())?;
    let oinv = o
        .inverse()
        .map_err(|_| "(A, C) is not observable: O is singular".to_string())?;
    let p = Poly::from_roots(poles);
    // p(A) = Σ c_k A^k
    let mut pa = RMat::zeros(n, n);
    let mut ak = RMat::identity(n);
    for ck in &p.coeffs {
        pa = pa.add(&ak.scale(ck)).map_err(|e| e.to_string())?;
        ak = ak.mul(a).map_err(|e| e.to_string())?;
    }
    let mut en = RMat::zeros(n, 1);
    en[(n - 1, 0)] = Rational::from(1);
    pa.mul(&oinv)
        .and_then(|m| m.mul(&en))
        .map_err(|e| e.to_string())
}

/// The rational number with the smallest denominator ≤ `max_den` nearest to `x` among the
/// continued-fraction convergents (used only to *guess* exact eigenvalues; every guess is then
/// checked exactly).
fn rational_guess(x: f64, max_den: u64) -> Option<Rational> {
    let exact = Rational::from_f64(x)?;
    let mut best = None;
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
        best = Some(Rational::from((h2.clone(), k2.clone())));
        (h0, h1, k0, k1) = (h1, h2, k1, k2);
        let frac = Rational::from(&rem - &a);
        if frac == 0 {
            break;
        }
        rem = frac.recip();
    }
    best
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

/// A proposal for G (untrusted until verified by the claims).
enum GProposal {
    Found(RMat, GSource),
    Refused(String),
}

fn propose_g(h: &RMat, p: &Poly) -> GProposal {
    let n = h.rows();
    let f = h.to_f64_rows();
    let m = faer::Mat::<f64>::from_fn(n, n, |i, j| f[i][j]);
    let Ok(eig) = m.eigen() else {
        return GProposal::Refused("the eigenvalue solver failed on A − LC".into());
    };
    let s = eig.S().column_vector();
    let values: Vec<(f64, f64)> = (0..n).map(|i| (s[i].re, s[i].im)).collect();
    let scale = values
        .iter()
        .map(|(r, i)| r.abs().max(i.abs()))
        .fold(1.0, f64::max);
    if values.iter().any(|(_, im)| im.abs() > 1e-9 * scale) {
        return GProposal::Refused(if n == 2 {
            format!(
                "A − LC has a complex spectrum {values:?}: every 2×2 Metzler matrix has a real \
                 spectrum, so no constant G makes E Metzler; choose real poles"
            )
        } else {
            format!(
                "A − LC has a complex spectrum {values:?}: no transform proposed; a Metzler E \
                 with this spectrum may exist for n ≥ 3, so supply G to have it verified"
            )
        });
    }
    // Exact route: every eigenvalue is a rational root of the characteristic polynomial.
    let guesses: Option<Vec<Rational>> = values
        .iter()
        .map(|(re, _)| rational_guess(*re, 1_000_000))
        .collect();
    if let Some(mut roots) = guesses {
        roots.sort();
        roots.dedup();
        if roots.len() == n && roots.iter().all(|q| p.eval(q) == 0) {
            // Left eigenvectors: null vectors of (H − λI)ᵀ; rows of G.
            let mut rows = Vec::with_capacity(n);
            for q in &roots {
                let shifted = h.sub(&RMat::identity(n).scale(q)).map(|m| m.transpose());
                match shifted.ok().and_then(|m| null_vector(&m)) {
                    Some(v) => rows.push(v),
                    None => {
                        return GProposal::Refused(format!(
                            "no exact eigenvector for eigenvalue {q}"
                        ))
                    }
                }
            }
            if let Ok(g) = RMat::from_rows(rows) {
                return GProposal::Found(g, GSource::ExactEigenvectors);
            }
        }
    }
    // Float route: G = V⁻¹ from faer, rounded to 12 significant digits.
    let u = eig.U();
    let v = faer::Mat::<f64>::from_fn(n, n, |i, j| u[(i, j)].re);
    use faer::linalg::solvers::DenseSolveCore;
    let Ok(vinv) = v.partial_piv_lu().inverse().try_into_f64() else {
        return GProposal::Refused("eigenvector matrix is singular: repeated eigenvalues?".into());
    };
    let mut rows = Vec::with_capacity(n);
    for i in 0..n {
        let mut row = Vec::with_capacity(n);
        for j in 0..n {
            let x: f64 = vinv[i][j];
            let txt = format!("{x:.11e}");
            match crate::exact::parse_rational(&txt) {
                Ok(q) => row.push(q),
                Err(_) => {
                    return GProposal::Refused(format!("eigenvector entry {x} is not finite"))
                }
            }
        }
        rows.push(row);
    }
    match RMat::from_rows(rows) {
        Ok(g) => GProposal::Found(g, GSource::SnappedEigenvectors),
        Err(e) => GProposal::Refused(e.to_string()),
    }
}

trait TryIntoF64 {
    fn try_into_f64(self) -> Result<Vec<Vec<f64>>, ()>;
}

impl TryIntoF64 for faer::Mat<f64> {
    fn try_into_f64(self) -> Result<Vec<Vec<f64>>, ()> {
        let rows: Vec<Vec<f64>> = (0..self.nrows())
            .map(|i| (0..self.ncols()).map(|j| self[(i, j)]).collect())
            .collect();
        if rows.iter().flatten().all(|x| x.is_finite()) {
            Ok(rows)
        } else {
            Err(())
        }
    }
}

/// The exact input of the width dynamics, c = |GB| w_Δ + |GL| w_η (DESIGN.md §6).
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

/// Runs every design claim of DESIGN.md §6 on a validated spec.
pub fn certify(spec: &ObserverSpec) -> Certification {
    let mut claims = Vec::new();
    let design = certify_into(spec, &mut claims);
    let lmi = match (&spec.lmi, &design) {
        (Some(sec), Some(d)) => {
            let c = width_input(
                &d.gb,
                &d.gl,
                &spec.disturbance.widths(),
                &spec.noise.widths(),
            )
            .ok();
            c.map(|c| super::lmi_claims::lmi_record(&d.e, sec, &c))
        }
        _ => None,
    };
    if let Some(rec) = &lmi {
        claims.push(rec.claim.clone());
    }
    Certification {
        claims,
        design,
        lmi,
    }
}

fn certify_into(spec: &ObserverSpec, claims: &mut Vec<Claim>) -> Option<Design> {
    use VerdictLabel::*;
    let n = spec.n();
    let (a, b, c) = (&spec.a, &spec.b, &spec.c);
    // A1: observability.
    let o = observability_matrix(a, c).ok()?;
    let rk = rank(&o);
    claims.push(Claim::new(
        "observable",
        if rk == n { Certified } else { Refuted },
        format!("rank of the observability matrix [C; CA; …] is {rk} (n = {n}), exactly"),
    ));
    // Gain.
    let (l, l_source) = match (&spec.l, &spec.poles) {
        (Some(l), _) => (l.clone(), LSource::Given),
        (None, Some(poles)) => match place_poles(a, c, poles) {
            Ok(l) => (l, LSource::Placed(poles.clone())),
            Err(why) => {
                claims.push(Claim::new("gain", Refuted, why));
                return None;
            }
        },
        (None, None) => {
            claims.push(Claim::new(
                "gain",
                Inconclusive,
                "neither L nor poles given",
            ));
            return None;
        }
    };
    let h = a.sub(&l.mul(c).ok()?).ok()?;
    let p = char_poly(&h).ok()?;
    if let LSource::Placed(poles) = &l_source {
        let ok = p == Poly::from_roots(poles);
        claims.push(Claim::new(
            "gain",
            if ok { Certified } else { Refuted },
            format!(
                "L = {l} places the poles of A − LC exactly at {}",
                dec_vec(poles)
            ),
        ));
    }
    let routh = routh_hurwitz_matrix(&h).ok()?;
    claims.push(Claim::new(
        "A_minus_LC_hurwitz",
        routh.label(),
        match &routh {
            Verdict::Certified(w) => format!(
                "det(sI − (A − LC)) has coefficients {} (constant first); Routh first column {} > 0",
                dec_vec(&p.coeffs),
                dec_vec(&w.first_column)
            ),
            Verdict::Refuted(r) => format!(
                "Routh array row {} has first-column entry {} ≤ 0: A − LC has an eigenvalue with Re ≥ 0",
                r.row,
                dec(&r.value)
            ),
            Verdict::Inconclusive { reason } => reason.clone(),
        },
    ));
    // Transformation G.
    let (g, g_source) = match &spec.g {
        Some(g) => (g.clone(), GSource::Given),
        None => match propose_g(&h, &p) {
            GProposal::Found(g, src) => (g, src),
            GProposal::Refused(why) => {
                claims.push(Claim::new(
                    "transform",
                    Inconclusive,
                    format!("not certified: {why}"),
                ));
                return None;
            }
        },
    };
    let r = match g.inverse() {
        Ok(r) => r,
        Err(_) => {
            claims.push(Claim::new(
                "transform_invertible",
                Refuted,
                format!("G = {g} is singular (det G = 0 exactly)"),
            ));
            return None;
        }
    };
    claims.push(Claim::new(
        "transform_invertible",
        Certified,
        format!("G = {g} ({g_source:?}); R = G⁻¹ = {r}; G·R = I exactly"),
    ));
    let e = g.mul(&h).ok()?.mul(&r).ok()?;
    let metz = metzler(&e).ok()?;
    claims.push(Claim::new(
        "E_metzler",
        metz.label(),
        match &metz {
            Verdict::Refuted(neg) => format!(
                "E = G(A − LC)G⁻¹ = {e}: off-diagonal E[{}][{}] = {} < 0",
                neg.row,
                neg.col,
                dec(&neg.value)
            ),
            _ => format!("E = G(A − LC)G⁻¹ = {e}: every off-diagonal entry ≥ 0"),
        },
    ));
    let hur = metzler_hurwitz(&e).ok()?;
    claims.push(Claim::new(
        "E_hurwitz",
        hur.label(),
        match &hur {
            Verdict::Certified(w) => format!(
                "witness v = (−E)⁻¹·1 = {} > 0 with E·v = {} < 0",
                dec_vec(&w.v),
                dec_vec(&w.ev)
            ),
            Verdict::Refuted(why) => format!("E is not Hurwitz: {why:?}"),
            Verdict::Inconclusive { reason } => reason.clone(),
        },
    ));
    let (Verdict::Certified(_), Verdict::Certified(hw)) = (&metz, &hur) else {
        return None;
    };
    let gl = g.mul(&l).ok()?;
    let gb = g.mul(b).ok()?;
    let z0 = initial_z_box(&g, &spec.initial).ok()?;
    claims.push(Claim::new(
        "initial_Z_box",
        Certified,
        format!(
            "Z(0) ∈ [{}, {}] (image of the σ(0) box under G)",
            dec_vec(&z0.lower),
            dec_vec(&z0.upper)
        ),
    ));
    let cw = width_input(&gb, &gl, &spec.disturbance.widths(), &spec.noise.widths()).ok()?;
    let width_z = e
        .neg()
        .solve(&RMat::column(cw.clone()))
        .ok()?
        .as_slice()
        .to_vec();
    let width_sigma = r
        .abs()
        .mul(&RMat::column(width_z.clone()))
        .ok()?
        .as_slice()
        .to_vec();
    claims.push(Claim::new(
        "ultimate_width",
        Certified,
        format!(
            "continuous-time: W_Z∞ = (−E)⁻¹(|GB|w_Δ + |GL|w_η) = {}, W_σ∞ = |R|·W_Z∞ = {}",
            dec_vec(&width_z),
            dec_vec(&width_sigma)
        ),
    ));
    let sampled_width_sigma = match &spec.rate {
        None => None,
        Some(rate) => {
            let res = sampled_width(spec, &e, &r, &gl, &cw, rate);
            match res {
                Ok(w) => {
                    claims.push(Claim::new(
                        "sampled_ultimate_width",
                        Certified,
                        format!(
                            "h = {}: every Z-box width sequence of the sampled-data observer is ultimately ≤ Ŵ_Z, σ widths ≤ {:?} (interval-verified invariant)",
                            dec(&spec.sample_period),
                            w
                        ),
                    ));
                    Some(w)
                }
                Err(why) => {
                    claims.push(Claim::new("sampled_ultimate_width", Inconclusive, why));
                    None
                }
            }
        }
    };
    Some(Design {
        l,
        l_source,
        g,
        g_source,
        r,
        e,
        gl,
        gb,
        hurwitz_v: hw.v.clone(),
        z0,
        width_z,
        width_sigma,
        sampled_width_sigma,
    })
}

/// Certified bound of the sampled-data ultimate width (σ coordinates).
///
/// Width recursion of the observer step (`proofs/observer.md`): with S the a-priori enclosure
/// of σ over a step, w(S) ≤ (I − h|A|)⁻¹(|R|W + h·(r + |B|w_Δ)) and
/// W_{k+1} ≤ Φ W_k + Γ₀ c + Γ₁ |GL| (|CA| w(S) + |CB| w_Δ) =: M W_k + d with M ≥ 0.
/// A vector Ŵ > 0 with M Ŵ + d ≤ Ŵ (checked in interval arithmetic) bounds the limit of every
/// width sequence: W_k ≤ M^k W_0 + Ŵ, and M^k → 0 because M Ŵ < Ŵ strictly.
fn sampled_width(
    spec: &ObserverSpec,
    e: &RMat,
    r: &RMat,
    gl: &RMat,
    cw: &[Rational],
    rate: &RBox,
) -> Result<Vec<f64>, String> {
    let n = spec.n();
    let h = &spec.sample_period;
    let m = sampled_data_matrices(e, h).map_err(|e| e.to_string())?;
    let hi = from_rational(h);
    let abs_a = IMat::from_exact(&spec.a.abs());
    // (I − h|A|)⁻¹ ≤ Σ_k (h|A|)^k: bound by the Neumann series with ‖h|A|‖∞ < 1/2.
    let ha = abs_a.scale(hi);
    let q = ha.norm_inf_upper();
    if q >= 0.5 {
        return Err(format!(
            "h·‖A‖∞ = {q} ≥ 1/2: the sample period is too long for the a-priori enclosure"
        ));
    }
    // Upper bound of (I − h|A|)⁻¹: I + h|A|·(I + 2h|A|) entrywise, since Σ_{k≥1}(h|A|)^k
    // ≤ h|A|·Σ_{j≥0}(h|A|)^j ≤ h|A|·(I + (h|A|)/(1 − q)) ≤ h|A|(I + 2h|A|) when q < 1/2.
    let mut inv_bound = identity(n).add(&ha.mul(&identity(n).add(&ha.scale(point(2.0)))));
    for x in 0..n * n {
        let (i, j) = (x / n, x % n);
        inv_bound[(i, j)] = point(inv_bound[(i, j)].sup());
    }
    let abs_r = IMat::from_exact(&r.abs());
    let abs_gl = IMat::from_exact(&gl.abs());
    let abs_ca = IMat::from_exact(&spec.c.mul(&spec.a).map_err(|e| e.to_string())?.abs());
    let abs_cb = IMat::from_exact(&spec.c.mul(&spec.b).map_err(|e| e.to_string())?.abs());
    let abs_b = IMat::from_exact(&spec.b.abs());
    let wd: Vec<Interval> = spec
        .disturbance
        .widths()
        .iter()
        .map(from_rational)
        .collect();
    let rate_hi: Vec<Interval> = rate
        .upper
        .iter()
        .zip(&rate.lower)
        .map(|(u, l)| {
            let mag = if u.clone().abs() > l.clone().abs() {
                u.clone().abs()
            } else {
                l.clone().abs()
            };
            from_rational(&mag)
        })
        .collect();
    // S-width affine part: K_s·W + s0, with K_s = inv_bound·|R|, s0 = inv_bound·h(r + |B|w_Δ).
    let bwd = abs_b.mul_vec(&wd);
    let s_in: Vec<Interval> = rate_hi
        .iter()
        .zip(&bwd)
        .map(|(x, y)| hi * (*x + *y))
        .collect();
    let k_s = inv_bound.mul(&abs_r);
    let s0 = inv_bound.mul_vec(&s_in);
    // M = Φ + Γ₁|GL||CA| K_s ; d = Γ₀c + Γ₁|GL|(|CA|s0 + |CB|w_Δ).
    let g1gl = m.gamma1.mul(&abs_gl);
    let mm = m.phi.add(&g1gl.mul(&abs_ca).mul(&k_s));
    let c_i: Vec<Interval> = cw.iter().map(from_rational).collect();
    let mut inner = abs_ca.mul_vec(&s0);
    let cbw = abs_cb.mul_vec(&wd);
    for (x, y) in inner.iter_mut().zip(&cbw) {
        *x += *y;
    }
    let d: Vec<Interval> = m
        .gamma0
        .mul_vec(&c_i)
        .iter()
        .zip(g1gl.mul_vec(&inner))
        .map(|(a, b)| *a + b)
        .collect();
    // Candidate: iterate W ← sup(M W + d) from 0 in floats-with-intervals, then inflate.
    let mut w: Vec<f64> = vec![0.0; n];
    for _ in 0..200_000 {
        let wi: Vec<Interval> = w.iter().map(|&x| point(x)).collect();
        let next: Vec<f64> = mm
            .mul_vec(&wi)
            .iter()
            .zip(&d)
            .map(|(a, b)| (*a + *b).sup())
            .collect();
        let done = next
            .iter()
            .zip(&w)
            .all(|(a, b)| (a - b).abs() <= 1e-15 * a.abs().max(1e-300));
        w = next;
        if done {
            break;
        }
    }
    let cand: Vec<f64> = w.iter().map(|x| x * (1.0 + 1e-9) + 1e-300).collect();
    let ci: Vec<Interval> = cand.iter().map(|&x| point(x)).collect();
    let check: Vec<f64> = mm
        .mul_vec(&ci)
        .iter()
        .zip(&d)
        .map(|(a, b)| (*a + *b).sup())
        .collect();
    let strict = mm.mul_vec(&ci).iter().zip(&cand).all(|(a, c)| a.sup() < *c);
    if !(check.iter().zip(&cand).all(|(a, c)| a <= c) && strict) {
        return Err(format!(
            "no invariant width bound found: M·Ŵ + d = {check:?} exceeds Ŵ = {cand:?}"
        ));
    }
    let sigma: Vec<f64> = abs_r.mul_vec(&ci).iter().map(|x| x.sup()).collect();
    Ok(sigma)
}

fn identity(n: usize) -> IMat {
    let mut m = IMat::zeros(n, n);
    for i in 0..n {
        m[(i, i)] = point(1.0);
    }
    m
}

//! Typed claims of an observer certificate.
//!
//! A claim is its [`ClaimDetail`]: the kind of statement checked and the exact numbers (or
//! the typed error) the check produced. The stable machine name ([`ClaimName`]), the verdict and
//! the human-readable detail text are all functions of that data, so the text printed by
//! `gtrack certify` and written into the certificate JSON can be regenerated from it.
//!
//! Two renderings: `Display` (what `gtrack certify` prints) and
//! [`ClaimDetail::certificate_text`] (what a certificate states, and what `gtrack verify`
//! regenerates from the checked data). They differ only where the console text carries
//! numbers that no checker can re-derive without a proposer: a proposer's reason for finding no
//! witness (replaced by [`no_witness_text`]) and the binary64 reference floor of the error hull.
//! Bounds are printed rounded outward (upper bounds up, lower bounds down), so a printed bound
//! is as true as the exact one.

use super::{GRefusal, GSource, PlaceError, SampledWidthError};
use crate::exact::{
    rational_to_decimal, ExactError, HurwitzWitness, MetzlerCertificate, NegativeOffDiagonal,
    NotHurwitz, Poly, RMat, Rational, RouthCertificate, RouthRefutation,
};
use crate::observer::hull::HullError;
use crate::observer::{pole_polynomial, LmiDetail, Pole, RBox};
use crate::verdict::{Verdict, VerdictLabel};
use rug::ops::Pow;
use std::fmt;

/// The stable machine name of a claim (the `name` of a claim in the certificate JSON).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ClaimName {
    /// `observable`: assumption A1, (A, C) observable.
    Observable,
    /// `gain`: the observer gain L exists (given, or placed exactly at the requested poles).
    Gain,
    /// `A_minus_LC_hurwitz`: A − LC is Hurwitz.
    AMinusLcHurwitz,
    /// `error_hull_width`: the certified widths of the error-hull envelope of the sampled-data
    /// Luenberger observer (`proofs/error-hull.md`).
    ErrorHullWidth,
    /// `transform`: a transformation G was obtained (given or proposed).
    Transform,
    /// `transform_invertible`: G is invertible, R = G⁻¹.
    TransformInvertible,
    /// `E_metzler`: E = G(A − LC)G⁻¹ is Metzler.
    EMetzler,
    /// `E_hurwitz`: E is Hurwitz (witness v > 0 with Ev < 0).
    EHurwitz,
    /// `initial_Z_box`: the initial box of Z = Gσ.
    InitialZBox,
    /// `ultimate_width`: the exact continuous-time ultimate width.
    UltimateWidth,
    /// `sampled_ultimate_width`: the interval-verified sampled-data ultimate width.
    SampledUltimateWidth,
    /// `lmi`: the LMI (41) of the spec's `[lmi]` table.
    Lmi,
}

impl ClaimName {
    /// The machine name as written in certificates.
    pub fn as_str(self) -> &'static str {
        match self {
            ClaimName::Observable => "observable",
            ClaimName::Gain => "gain",
            ClaimName::AMinusLcHurwitz => "A_minus_LC_hurwitz",
            ClaimName::ErrorHullWidth => "error_hull_width",
            ClaimName::Transform => "transform",
            ClaimName::TransformInvertible => "transform_invertible",
            ClaimName::EMetzler => "E_metzler",
            ClaimName::EHurwitz => "E_hurwitz",
            ClaimName::InitialZBox => "initial_Z_box",
            ClaimName::UltimateWidth => "ultimate_width",
            ClaimName::SampledUltimateWidth => "sampled_ultimate_width",
            ClaimName::Lmi => "lmi",
        }
    }
}

impl fmt::Display for ClaimName {
    /// The machine name; width and alignment flags are honoured (`{:<24}`).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.as_str())
    }
}

impl PartialEq<str> for ClaimName {
    fn eq(&self, other: &str) -> bool {
        self.as_str() == other
    }
}

impl PartialEq<&str> for ClaimName {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

/// What one claim checked, with the numbers (or the typed error) that decide it.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ClaimDetail {
    /// A check whose inputs could not be computed: an exact-layer error (a shape that does not
    /// fit). Never certified.
    NotComputed {
        /// The claim that could not be decided.
        claim: ClaimName,
        /// Why.
        error: ExactError,
    },
    /// A1: the exact rank of the observability matrix [C; CA; …; CA^{n−1}].
    Observable {
        /// Its rank.
        rank: usize,
        /// The state dimension n (observable ⇔ rank = n).
        n: usize,
    },
    /// The spec gives neither L nor poles.
    GainMissing,
    /// Pole placement failed.
    GainNotPlaced(PlaceError),
    /// L placed by Ackermann's formula; certified when det(sI − (A − LC)) = ∏(s − pᵢ) exactly.
    GainPlaced {
        /// The placed gain.
        l: RMat,
        /// The requested poles (real, and conjugate pairs).
        poles: Vec<Pole>,
        /// det(sI − (A − LC)), exactly.
        char_poly: Poly,
    },
    /// Routh–Hurwitz on det(sI − (A − LC)).
    AMinusLcHurwitz {
        /// det(sI − (A − LC)), constant coefficient first.
        char_poly: Poly,
        /// The Routh test's verdict with its first column.
        routh: Verdict<RouthCertificate, RouthRefutation>,
    },
    /// The error-hull envelope σ̂_k ± H_k with its certified ultimate widths.
    ErrorHullWidth(HullWidths),
    /// The error hull could not be certified.
    ErrorHullNotCertified(HullError),
    /// No G was given and none could be proposed.
    TransformNotProposed(GRefusal),
    /// No G was given, none was proposed, the envelope is certified by the error hull, and the
    /// inputs justify that the Metzler envelope does not apply (its claims are not checked).
    MetzlerNotAvailable(MetzlerUnavailable),
    /// det G = 0 exactly.
    TransformSingular {
        /// The singular G.
        g: RMat,
    },
    /// G is invertible and R = G⁻¹ exactly.
    TransformInvertible {
        /// G.
        g: RMat,
        /// Where G came from.
        source: GSource,
        /// R = G⁻¹.
        r: RMat,
    },
    /// E = G(A − LC)G⁻¹ and its Metzler verdict.
    EMetzler {
        /// E.
        e: RMat,
        /// The verdict, with the first negative off-diagonal entry when refuted.
        verdict: Verdict<MetzlerCertificate, NegativeOffDiagonal>,
    },
    /// E Hurwitz by the witness v = (−E)⁻¹·1.
    EHurwitz(Verdict<HurwitzWitness, NotHurwitz>),
    /// Z(0) ∈ [G⁺σ̲ − G⁻σ̄, G⁺σ̄ − G⁻σ̲].
    InitialZBox(RBox),
    /// W_Z∞ = (−E)⁻¹(|GB|w_Δ + |GL|w_η) and W_σ∞ = |R|·W_Z∞, exactly.
    UltimateWidth {
        /// W_Z∞.
        width_z: Vec<Rational>,
        /// W_σ∞.
        width_sigma: Vec<Rational>,
    },
    /// The sampled-data ultimate width bound, interval-verified: Ŵ_Z with M·Ŵ_Z + d ≤ Ŵ_Z.
    SampledUltimateWidth {
        /// The sample period h.
        h: Rational,
        /// The invariant Z width Ŵ_Z (binary64 values).
        width_z: Vec<f64>,
        /// Upper bounds of the σ widths, sup(|R|·Ŵ_Z).
        width_sigma: Vec<f64>,
    },
    /// The sampled-data bound could not be established.
    SampledWidthNotFound(SampledWidthError),
    /// The LMI (41) outcome.
    Lmi(Box<LmiDetail>),
    /// The spec asks for the LMI (41), which is a statement about E = G(A − LC)G⁻¹, but there
    /// is no Metzler transform (the error hull certifies the envelope).
    LmiNotAvailable,
}

impl ClaimDetail {
    /// The claim this detail belongs to.
    pub fn name(&self) -> ClaimName {
        use ClaimDetail as D;
        match self {
            D::NotComputed { claim, .. } => *claim,
            D::Observable { .. } => ClaimName::Observable,
            D::GainMissing | D::GainNotPlaced(_) | D::GainPlaced { .. } => ClaimName::Gain,
            D::AMinusLcHurwitz { .. } => ClaimName::AMinusLcHurwitz,
            D::ErrorHullWidth(_) | D::ErrorHullNotCertified(_) => ClaimName::ErrorHullWidth,
            D::TransformNotProposed(_) | D::MetzlerNotAvailable(_) => ClaimName::Transform,
            D::TransformSingular { .. } | D::TransformInvertible { .. } => {
                ClaimName::TransformInvertible
            }
            D::EMetzler { .. } => ClaimName::EMetzler,
            D::EHurwitz(_) => ClaimName::EHurwitz,
            D::InitialZBox(_) => ClaimName::InitialZBox,
            D::UltimateWidth { .. } => ClaimName::UltimateWidth,
            D::SampledUltimateWidth { .. } | D::SampledWidthNotFound(_) => {
                ClaimName::SampledUltimateWidth
            }
            D::Lmi(_) | D::LmiNotAvailable => ClaimName::Lmi,
        }
    }

    /// The verdict the data decides.
    pub fn verdict(&self) -> VerdictLabel {
        use ClaimDetail as D;
        use VerdictLabel::*;
        match self {
            D::NotComputed { .. }
            | D::GainMissing
            | D::TransformNotProposed(_)
            | D::ErrorHullNotCertified(_)
            | D::SampledWidthNotFound(_) => Inconclusive,
            D::MetzlerNotAvailable(_) | D::LmiNotAvailable => NotAvailable,
            D::ErrorHullWidth(_) => Certified,
            D::Observable { rank, n } => certified_if(rank == n),
            D::GainNotPlaced(_) | D::TransformSingular { .. } => Refuted,
            D::GainPlaced {
                poles, char_poly, ..
            } => certified_if(pole_polynomial(poles).is_ok_and(|q| q == *char_poly)),
            D::AMinusLcHurwitz { routh, .. } => routh.label(),
            D::TransformInvertible { .. }
            | D::InitialZBox(_)
            | D::UltimateWidth { .. }
            | D::SampledUltimateWidth { .. } => Certified,
            D::EMetzler { verdict, .. } => verdict.label(),
            D::EHurwitz(v) => v.label(),
            D::Lmi(d) => d.verdict(),
        }
    }
}

impl ClaimDetail {
    /// The detail as a certificate states it: the `Display` text, except that a proposer's
    /// reason for finding no witness is replaced by [`no_witness_text`] and the error hull's
    /// binary64 reference floor is left out. Everything in it is a function of the inputs and
    /// the stored witnesses, so `gtrack verify` regenerates it from the checked data.
    pub fn certificate_text(&self) -> String {
        use ClaimDetail as D;
        match self {
            D::ErrorHullNotCertified(_)
            | D::TransformNotProposed(_)
            | D::SampledWidthNotFound(_) => no_witness_text(self.name()),
            D::ErrorHullWidth(w) => HullWidths {
                floor: None,
                ..w.clone()
            }
            .to_string(),
            D::Lmi(d) => d.certificate_text(),
            other => other.to_string(),
        }
    }
}

/// The certificate text of a claim whose proposer found no witness (the claim is inconclusive
/// and asserts nothing; `gtrack certify` prints the proposer's reason, the certificate does not).
pub fn no_witness_text(name: ClaimName) -> String {
    let what = match name {
        ClaimName::ErrorHullWidth => "no certified error-hull record",
        ClaimName::Transform => "no transformation G given or proposed",
        ClaimName::SampledUltimateWidth => "no invariant width Ŵ_Z",
        _ => "no verified witness",
    };
    format!(
        "not certified: {what} (the proposer's reason is printed by `gtrack certify`, not stored)"
    )
}

/// Why the Metzler envelope does not apply, as an exact fact about the inputs (no G is given).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum MetzlerUnavailable {
    /// n = 2 and det(sI − (A − LC)) = a₂s² + a₁s + a₀ has discriminant a₁² − 4a₀a₂ < 0
    /// exactly: the spectrum of A − LC is not real, while every 2×2 Metzler matrix M has a real
    /// spectrum ((m₁₁ − m₂₂)² + 4m₁₂m₂₁ ≥ 0), and E = G(A − LC)G⁻¹ has the spectrum of A − LC,
    /// so no G makes E Metzler.
    NotRealSpectrum {
        /// det(sI − (A − LC)), constant coefficient first.
        char_poly: Poly,
        /// a₁² − 4a₀a₂ (< 0).
        discriminant: Rational,
    },
    /// n ≠ 2: no G was given and none was proposed. A Metzler E with this spectrum may exist;
    /// gtrack claims nothing about it.
    NoTransformGiven {
        /// The state dimension.
        n: usize,
    },
}

impl MetzlerUnavailable {
    /// The justification for a spec without G whose A − LC has the characteristic polynomial
    /// `p` (degree n). `None` when n = 2 and the discriminant is ≥ 0: the spectrum is real, a
    /// Metzler E may exist, and its absence is not a fact about the inputs.
    pub fn of(p: &Poly) -> Option<Self> {
        if p.degree() != 2 {
            return Some(MetzlerUnavailable::NoTransformGiven { n: p.degree() });
        }
        let (a0, a1, a2) = (&p.coeffs[0], &p.coeffs[1], &p.coeffs[2]);
        let discriminant = Rational::from(a1 * a1) - Rational::from(4) * Rational::from(a0 * a2);
        (discriminant < 0).then(|| MetzlerUnavailable::NotRealSpectrum {
            char_poly: p.clone(),
            discriminant,
        })
    }
}

impl fmt::Display for MetzlerUnavailable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MetzlerUnavailable::NotRealSpectrum {
                char_poly,
                discriminant,
            } => write!(
                f,
                "det(sI − (A − LC)) has coefficients {} (constant first) and discriminant \
                 a₁² − 4a₀a₂ = {} < 0 exactly: A − LC has a complex spectrum, and every \
                 2×2 Metzler matrix has a real spectrum, so no G makes E Metzler",
                dec_vec(&char_poly.coeffs),
                dec(discriminant)
            ),
            MetzlerUnavailable::NoTransformGiven { n } => write!(
                f,
                "no G given and no proposed G verified (for n = {n} a Metzler E with this \
                 spectrum may exist: supply G to have it verified)"
            ),
        }
    }
}

fn certified_if(ok: bool) -> VerdictLabel {
    if ok {
        VerdictLabel::Certified
    } else {
        VerdictLabel::Refuted
    }
}

/// A rational as a 10-digit decimal (the precision of every claim detail).
fn dec(q: &Rational) -> String {
    rational_to_decimal(q, 10)
}

/// `[a, b, …]` of 10-digit decimals.
fn dec_vec(v: &[Rational]) -> String {
    format!("[{}]", v.iter().map(dec).collect::<Vec<_>>().join(", "))
}

/// A box as the product of its component intervals, `[l₁, u₁] × [l₂, u₂] × …`.
fn box_text(b: &RBox) -> String {
    b.lower
        .iter()
        .zip(&b.upper)
        .map(|(l, u)| format!("[{}, {}]", dec(l), dec(u)))
        .collect::<Vec<_>>()
        .join(" × ")
}

/// The direction a printed bound is rounded in.
#[derive(Clone, Copy)]
enum Rounding {
    /// Upward (an upper bound stays an upper bound).
    Up,
    /// Downward (a lower bound stays a lower bound).
    Down,
}

/// `x` rounded in direction `r` to 7 significant decimal digits, exactly (a non-finite `x` is
/// printed as is). The decimal is computed on the exact rational value of `x`, so an upward
/// rounding is ≥ x and a downward one ≤ x.
fn f64_bound(x: f64, r: Rounding) -> String {
    const DIGITS: i32 = 7;
    let Some(q) = Rational::from_f64(x) else {
        return x.to_string();
    };
    if q == 0 {
        return "0".into();
    }
    // The exponent estimate may be off by one near a power of ten: the result then carries one
    // digit more or less, and is still rounded in direction r.
    let e = x.abs().log10().floor() as i32;
    let k = DIGITS - 1 - e;
    let ten = Rational::from(10);
    let scale = if k >= 0 {
        ten.pow(k as u32)
    } else {
        Rational::from(1) / ten.pow((-k) as u32)
    };
    let scaled = Rational::from(&q * &scale);
    let rounded = match r {
        Rounding::Up => scaled.ceil(),
        Rounding::Down => scaled.floor(),
    };
    rational_to_decimal(&(rounded / scale), DIGITS as u32 + 2)
}

/// `[a, b, …]` of binary64 bounds rounded in direction `r`.
fn f64_vec(v: &[f64], r: Rounding) -> String {
    let s: Vec<String> = v.iter().map(|x| f64_bound(*x, r)).collect();
    format!("[{}]", s.join(", "))
}

impl fmt::Display for ClaimDetail {
    /// The human-readable detail: what was checked and the numbers.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use ClaimDetail as D;
        match self {
            D::NotComputed { error, .. } => write!(f, "not computed: {error}"),
            D::Observable { rank, n } => write!(
                f,
                "rank of the observability matrix [C; CA; …] is {rank} (n = {n}), exactly"
            ),
            D::GainMissing => f.write_str("neither L nor poles given"),
            D::GainNotPlaced(why) => write!(f, "{why}"),
            D::GainPlaced { l, poles, .. } => write!(
                f,
                "L = {l} places the poles of A − LC exactly at [{}]",
                poles
                    .iter()
                    .map(|p| p.to_decimal(10))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            D::AMinusLcHurwitz { char_poly, routh } => fmt_routh(f, char_poly, routh),
            D::ErrorHullWidth(w) => write!(f, "{w}"),
            D::ErrorHullNotCertified(why) => write!(f, "not certified: {why}"),
            D::TransformNotProposed(why) => write!(f, "not certified: {why}"),
            D::MetzlerNotAvailable(why) => write!(
                f,
                "no Metzler envelope (the error hull certifies the envelope): {why}"
            ),
            D::TransformSingular { g } => write!(f, "G = {g} is singular (det G = 0 exactly)"),
            D::TransformInvertible { g, source, r } => {
                write!(f, "G = {g} ({source:?}); R = G⁻¹ = {r}; G·R = I exactly")
            }
            D::EMetzler { e, verdict } => fmt_metzler(f, e, verdict),
            D::EHurwitz(v) => fmt_hurwitz(f, v),
            D::InitialZBox(z0) => write!(
                f,
                "Z(0) ∈ {} (image of the σ(0) box under G)",
                box_text(z0)
            ),
            D::UltimateWidth {
                width_z,
                width_sigma,
            } => write!(
                f,
                "continuous-time: W_Z∞ = (−E)⁻¹(|GB|w_Δ + |GL|w_η) = {}, W_σ∞ = |R|·W_Z∞ = {}",
                dec_vec(width_z),
                dec_vec(width_sigma)
            ),
            D::SampledUltimateWidth {
                h,
                width_z,
                width_sigma,
            } => write!(
                f,
                "h = {}: M·Ŵ_Z + d ≤ Ŵ_Z in interval arithmetic for Ŵ_Z ≤ {}, so every Z-box \
                 width sequence of the sampled-data observer is ultimately ≤ Ŵ_Z and the σ \
                 widths ≤ |R|·Ŵ_Z ≤ {}",
                dec(h),
                f64_vec(width_z, Rounding::Up),
                f64_vec(width_sigma, Rounding::Up)
            ),
            D::SampledWidthNotFound(why) => write!(f, "{why}"),
            D::Lmi(d) => write!(f, "{d}"),
            D::LmiNotAvailable => f.write_str(
                "not checked: (41) is about E = G(A − LC)G⁻¹, and this gain has no Metzler transform",
            ),
        }
    }
}

fn fmt_routh(
    f: &mut fmt::Formatter<'_>,
    p: &Poly,
    routh: &Verdict<RouthCertificate, RouthRefutation>,
) -> fmt::Result {
    match routh {
        Verdict::Certified(w) => write!(
            f,
            "det(sI − (A − LC)) has coefficients {} (constant first); Routh first column {} > 0",
            dec_vec(&p.coeffs),
            dec_vec(&w.first_column)
        ),
        Verdict::Refuted(r) => write!(
            f,
            "Routh array row {} has first-column entry {} ≤ 0: A − LC has an eigenvalue with Re ≥ 0",
            r.row,
            dec(&r.value)
        ),
        Verdict::Inconclusive { reason } => f.write_str(reason),
    }
}

fn fmt_metzler(
    f: &mut fmt::Formatter<'_>,
    e: &RMat,
    verdict: &Verdict<MetzlerCertificate, NegativeOffDiagonal>,
) -> fmt::Result {
    match verdict {
        Verdict::Certified(_) => {
            write!(f, "E = G(A − LC)G⁻¹ = {e}: every off-diagonal entry ≥ 0")
        }
        Verdict::Refuted(neg) => write!(
            f,
            "E = G(A − LC)G⁻¹ = {e}: off-diagonal E[{}][{}] = {} < 0",
            neg.row,
            neg.col,
            dec(&neg.value)
        ),
        Verdict::Inconclusive { reason } => write!(f, "E = G(A − LC)G⁻¹ = {e}: {reason}"),
    }
}

fn fmt_hurwitz(f: &mut fmt::Formatter<'_>, v: &Verdict<HurwitzWitness, NotHurwitz>) -> fmt::Result {
    match v {
        Verdict::Certified(w) => write!(
            f,
            "witness v = (−E)⁻¹·1 = {} > 0 with E·v = {} < 0",
            dec_vec(&w.v),
            dec_vec(&w.ev)
        ),
        Verdict::Refuted(why) => write!(f, "E is not Hurwitz: {why:?}"),
        Verdict::Inconclusive { reason } => f.write_str(reason),
    }
}

/// The certified widths of the error-hull envelope (full widths per σ component).
#[derive(Clone, Debug, PartialEq)]
pub struct HullWidths {
    /// The sample period h.
    pub h: Rational,
    /// Tabulated lags K (the tail beyond is certified by a Neumann witness).
    pub lags: usize,
    /// Upper bound of the ultimate width of the envelope gtrack produces with this gain.
    pub upper: Vec<f64>,
    /// Certified lower bound of the sampled-data hull: no data-independent envelope of this
    /// gain is narrower.
    pub lower: Vec<f64>,
    /// The continuous-time floor (binary64 quadrature; a reference value, not certified).
    pub floor: Option<Vec<f64>>,
}

impl fmt::Display for HullWidths {
    /// The widths (upper bounds rounded up, lower bounds down) and, when present, the
    /// reference floor (rounded to nearest: it is not a bound).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "h = {}: sampled-data error hull, ultimate widths ≤ {} (the hull itself ≥ {}; {} lags, certified tail)",
            dec(&self.h),
            f64_vec(&self.upper, Rounding::Up),
            f64_vec(&self.lower, Rounding::Down),
            self.lags
        )?;
        if let Some(floor) = &self.floor {
            let s: Vec<String> = floor.iter().map(|x| format!("{x:.6}")).collect();
            write!(f, "; continuous-time floor [{}] (reference)", s.join(", "))?;
        }
        Ok(())
    }
}

/// One claim of a certificate: its name, its verdict and its typed detail.
///
/// Built by [`Claim::new`] from the detail alone, so `name` and `verdict` are always those the
/// detail decides; the fields are public for reading.
#[derive(Clone, Debug, PartialEq)]
pub struct Claim {
    /// Stable machine name, e.g. `E_metzler`.
    pub name: ClaimName,
    /// The verdict.
    pub verdict: VerdictLabel,
    /// What was checked and the numbers (`Display` gives the human-readable text).
    pub detail: ClaimDetail,
}

impl Claim {
    /// The claim of a detail: its name and verdict are derived from the data.
    pub fn new(detail: ClaimDetail) -> Self {
        Claim {
            name: detail.name(),
            verdict: detail.verdict(),
            detail,
        }
    }
}

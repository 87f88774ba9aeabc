//! The error-hull certificate: what proves the width claims, as exact decimal strings of
//! binary64 values, and its checker (`proofs/error-hull.md` §8).
//!
//! The checker re-derives everything from the spec and the record alone, in the interval
//! layer: the discretisation, the power sequence with the recorded κ and K (the mid-rad
//! lemma's checks), the lag sums, the recorded tail witnesses (Neumann checks) and, if
//! present, the majorant inequality at every lag. No solver and no float proposal is called.

use super::design::{radii_of, HullDesign, WidthBounds};
use super::discrete::discretise;
use super::majorant::{verify_majorant, MajorantBasis};
use super::tables::{build_tables, check_tails, half_widths, Tails};
use super::HullSpec;
use crate::exact::{parse_rational, Rational};
use crate::verdict::Verdict;
use serde::{Deserialize, Serialize};

/// Version of the record layout.
pub const HULL_CERTIFICATE_VERSION: u32 = 1;

/// The majorant's part of the record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MajorantRecord {
    /// Decay factors μ_l.
    pub decay: Vec<String>,
    /// Rotations (c_l, s_l).
    pub rotation: Vec<[String; 2]>,
    /// α_{f,ic} at index (i·m + c)·F + f (decays first, then Re/Im pairs).
    pub alpha: Vec<String>,
}

/// The record that proves the width claims of one design (every number the exact decimal
/// expansion of a binary64 value).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HullCertificate {
    /// [`HULL_CERTIFICATE_VERSION`].
    pub version: u32,
    /// K: number of tabulated lags.
    pub lags: usize,
    /// κ ≥ sup_{j ≤ K} ‖M^j‖∞ (checked at every lag).
    pub kappa: String,
    /// r_ρ, the per-component residual budget the widths include.
    pub residual_radius: String,
    /// Tail witness for the initial-error term (n).
    pub tail_initial: Vec<String>,
    /// Tail witness for noise + residual (n).
    pub tail_fixed: Vec<String>,
    /// Tail witnesses per Δ channel, per unit radius (m lists of n).
    pub tail_delta: Vec<Vec<String>>,
    /// Claimed upper bound of the ultimate width per component.
    pub width_ultimate_upper: Vec<String>,
    /// Claimed upper bound of the width for every k ≥ K.
    pub width_after_tables_upper: Vec<String>,
    /// Claimed lower bound of the sampled-data hull width (every k ≥ K).
    pub width_ultimate_lower: Vec<String>,
    /// The time-varying majorant, if any.
    pub majorant: Option<MajorantRecord>,
}

/// What a successful check proves (the claimed values, now certified, and the recomputed ones).
#[derive(Clone, Debug, PartialEq)]
pub struct HullClaims {
    /// The claimed bounds (each proved).
    pub claimed: WidthBounds,
    /// The bounds recomputed by the checker (at least as tight as the claims).
    pub recomputed: WidthBounds,
    /// `true` when a majorant was recorded and verified at every lag.
    pub majorant_verified: bool,
}

/// A claim proved false.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum HullRefutation {
    /// A claimed upper bound of the width lies below the certified lower bound of the hull:
    /// some admissible data put the error outside any envelope that narrow.
    UpperBelowHull {
        /// Component of σ.
        component: usize,
        /// The claimed width.
        claimed: f64,
        /// The certified lower bound of the hull width.
        hull_lower: f64,
    },
    /// A claimed lower bound lies above a certified upper bound.
    LowerAboveUpper {
        /// Component of σ.
        component: usize,
        /// The claimed lower bound.
        claimed: f64,
        /// The certified upper bound.
        upper: f64,
    },
}

/// The exact decimal expansion of a finite binary64 value (x = N/2^k = N·5^k/10^k).
pub fn exact_decimal(x: f64) -> String {
    let Some(q) = Rational::from_f64(x) else {
        return x.to_string();
    };
    let k = q.denom().significant_bits().saturating_sub(1);
    let scaled = q.numer().clone() * rug::ops::Pow::pow(rug::Integer::from(5u32), k);
    let neg = scaled < 0;
    let digits = scaled.abs().to_string();
    let k = k as usize;
    let body = if k == 0 {
        digits
    } else if digits.len() > k {
        format!(
            "{}.{}",
            &digits[..digits.len() - k],
            &digits[digits.len() - k..]
        )
    } else {
        format!("0.{}{}", "0".repeat(k - digits.len()), digits)
    };
    if neg {
        format!("-{body}")
    } else {
        body
    }
}

/// Parses an exact decimal that must be a binary64 value.
fn binary64(text: &str, what: &str) -> Result<f64, String> {
    let q = parse_rational(text).map_err(|e| format!("{what}: {e}"))?;
    let x = q.to_f64();
    match Rational::from_f64(x) {
        Some(back) if back == q => Ok(x),
        _ => Err(format!("{what} = {text} is not a binary64 value")),
    }
}

fn binary64s(v: &[String], what: &str) -> Result<Vec<f64>, String> {
    v.iter().map(|s| binary64(s, what)).collect()
}

impl HullDesign {
    /// The record of this design (exact decimals of the binary64 values it holds).
    pub fn certificate(&self) -> HullCertificate {
        let dec = |v: &[f64]| v.iter().map(|x| exact_decimal(*x)).collect::<Vec<_>>();
        let (n, m) = (self.disc.n, self.disc.m);
        let w = self.widths();
        HullCertificate {
            version: HULL_CERTIFICATE_VERSION,
            lags: self.tables.lags,
            kappa: exact_decimal(self.tables.kappa),
            residual_radius: exact_decimal(self.residual_radius()),
            tail_initial: dec(&self.tails.initial),
            tail_fixed: dec(&self.tails.fixed),
            tail_delta: (0..m)
                .map(|c| {
                    (0..n)
                        .map(|i| exact_decimal(self.tails.delta_unit[i * m + c]))
                        .collect()
                })
                .collect(),
            width_ultimate_upper: dec(&w.ultimate_upper),
            width_after_tables_upper: dec(&w.after_tables_upper),
            width_ultimate_lower: dec(&w.ultimate_lower),
            majorant: self.majorant.as_ref().map(|mj| MajorantRecord {
                decay: dec(&mj.basis().decay),
                rotation: mj
                    .basis()
                    .rotation
                    .iter()
                    .map(|(c, s)| [exact_decimal(*c), exact_decimal(*s)])
                    .collect(),
                alpha: dec(mj.alpha()),
            }),
        }
    }
}

/// The record's numbers, parsed.
struct Parsed {
    kappa: f64,
    residual: f64,
    tails: Tails,
    claimed: WidthBounds,
    majorant: Option<(MajorantBasis, Vec<f64>)>,
}

fn parse(cert: &HullCertificate, n: usize, m: usize) -> Result<Parsed, String> {
    if cert.version != HULL_CERTIFICATE_VERSION {
        return Err(format!(
            "record version {} (expected {HULL_CERTIFICATE_VERSION})",
            cert.version
        ));
    }
    let mut delta_unit = vec![0.0; n * m];
    if cert.tail_delta.len() != m {
        return Err(format!("{} Delta tails for m = {m}", cert.tail_delta.len()));
    }
    for (c, col) in cert.tail_delta.iter().enumerate() {
        let y = binary64s(col, "tail_delta")?;
        if y.len() != n {
            return Err(format!("tail_delta[{c}] has {} entries, n = {n}", y.len()));
        }
        for i in 0..n {
            delta_unit[i * m + c] = y[i];
        }
    }
    let p = Parsed {
        kappa: binary64(&cert.kappa, "kappa")?,
        residual: binary64(&cert.residual_radius, "residual_radius")?,
        tails: Tails {
            initial: binary64s(&cert.tail_initial, "tail_initial")?,
            fixed: binary64s(&cert.tail_fixed, "tail_fixed")?,
            delta_unit,
        },
        claimed: WidthBounds {
            ultimate_upper: binary64s(&cert.width_ultimate_upper, "width_ultimate_upper")?,
            after_tables_upper: binary64s(
                &cert.width_after_tables_upper,
                "width_after_tables_upper",
            )?,
            ultimate_lower: binary64s(&cert.width_ultimate_lower, "width_ultimate_lower")?,
        },
        majorant: match &cert.majorant {
            None => None,
            Some(r) => {
                let mut rotation = Vec::with_capacity(r.rotation.len());
                for [c, s] in &r.rotation {
                    rotation.push((binary64(c, "rotation")?, binary64(s, "rotation")?));
                }
                let basis = MajorantBasis {
                    decay: binary64s(&r.decay, "decay")?,
                    rotation,
                };
                Some((basis, binary64s(&r.alpha, "alpha")?))
            }
        },
    };
    let lens = [
        p.tails.initial.len(),
        p.tails.fixed.len(),
        p.claimed.ultimate_upper.len(),
        p.claimed.after_tables_upper.len(),
        p.claimed.ultimate_lower.len(),
    ];
    if lens.iter().any(|l| *l != n) {
        return Err(format!(
            "a per-component list does not have n = {n} entries"
        ));
    }
    if !(p.residual.is_finite() && p.residual > 0.0) {
        return Err(format!(
            "residual_radius = {} must be finite and > 0",
            p.residual
        ));
    }
    Ok(p)
}

/// Re-checks `cert` against `spec` (module docs) and decides each width claim:
///
/// * [`Verdict::Certified`] when every claimed upper bound is ≥ the recomputed certified
///   upper bound, every claimed lower bound ≤ the recomputed lower bound, and the majorant
///   (if recorded) holds at every lag;
/// * [`Verdict::Refuted`] when a claimed upper bound is below the certified lower bound of the
///   hull (or a claimed lower bound above a certified upper bound): the claim is false;
/// * [`Verdict::Inconclusive`] otherwise (a malformed number, κ or a tail witness refused, a
///   claim between the recomputed bounds), with the reason.
pub fn check_hull_certificate(
    spec: &HullSpec,
    cert: &HullCertificate,
) -> Verdict<HullClaims, HullRefutation> {
    let inconclusive = |reason: String| Verdict::Inconclusive { reason };
    let disc = match discretise(spec) {
        Ok(d) => d,
        Err(e) => return inconclusive(e.to_string()),
    };
    let (n, m) = (disc.n, disc.m);
    let p = match parse(cert, n, m) {
        Ok(p) => p,
        Err(e) => return inconclusive(e),
    };
    let radii = match radii_of(spec, &disc, p.residual) {
        Ok((r, _)) => r,
        Err(e) => return inconclusive(e.to_string()),
    };
    let tables = match build_tables(&disc, &radii, p.kappa, cert.lags, p.majorant.is_some()) {
        Ok(t) => t,
        Err(e) => return inconclusive(format!("lag tables: {e}")),
    };
    if let Err(e) = check_tails(&tables, &p.tails, m) {
        return inconclusive(e.to_string());
    }
    let half = half_widths(&tables, &p.tails, &radii.delta);
    let double = |v: &[f64]| v.iter().map(|x| 2.0 * x).collect::<Vec<f64>>();
    let recomputed = WidthBounds {
        ultimate_upper: double(&half.ultimate),
        after_tables_upper: double(&half.after_tables),
        ultimate_lower: double(&half.lower),
    };
    if let Some(r) = refutation(&p.claimed, &recomputed) {
        return Verdict::Refuted(r);
    }
    if let Some(reason) = unproven(&p.claimed, &recomputed) {
        return inconclusive(reason);
    }
    let majorant_verified = match &p.majorant {
        None => false,
        Some((basis, alpha)) => {
            let Some(gains) = tables.unit_gains.as_deref() else {
                return inconclusive("the lag tables kept no Delta gains".into());
            };
            match verify_majorant(gains, (n, m), basis, alpha, &p.tails.delta_unit) {
                Ok(_) => true,
                Err(e) => return inconclusive(e.to_string()),
            }
        }
    };
    Verdict::Certified(HullClaims {
        claimed: p.claimed,
        recomputed,
        majorant_verified,
    })
}

/// A claim the recomputed bounds prove false.
fn refutation(claimed: &WidthBounds, rec: &WidthBounds) -> Option<HullRefutation> {
    let n = rec.ultimate_lower.len();
    for i in 0..n {
        for c in [claimed.ultimate_upper[i], claimed.after_tables_upper[i]] {
            if c < rec.ultimate_lower[i] {
                return Some(HullRefutation::UpperBelowHull {
                    component: i,
                    claimed: c,
                    hull_lower: rec.ultimate_lower[i],
                });
            }
        }
        if claimed.ultimate_lower[i] > rec.ultimate_upper[i] {
            return Some(HullRefutation::LowerAboveUpper {
                component: i,
                claimed: claimed.ultimate_lower[i],
                upper: rec.ultimate_upper[i],
            });
        }
    }
    None
}

/// The first claim the recomputed bounds do not prove, as a reason.
fn unproven(claimed: &WidthBounds, rec: &WidthBounds) -> Option<String> {
    let n = rec.ultimate_lower.len();
    (0..n).find_map(|i| {
        // Parsed claims are finite binary64 values, so `<` decides.
        if claimed.ultimate_upper[i] < rec.ultimate_upper[i] {
            Some(format!(
                "component {i}: claimed ultimate width {} is below the certified upper bound {}",
                claimed.ultimate_upper[i], rec.ultimate_upper[i]
            ))
        } else if claimed.after_tables_upper[i] < rec.after_tables_upper[i] {
            Some(format!(
                "component {i}: claimed width after the tables {} is below the certified bound {}",
                claimed.after_tables_upper[i], rec.after_tables_upper[i]
            ))
        } else if claimed.ultimate_lower[i] > rec.ultimate_lower[i] {
            Some(format!(
                "component {i}: claimed lower bound {} is above the certified lower bound {}",
                claimed.ultimate_lower[i], rec.ultimate_lower[i]
            ))
        } else {
            None
        }
    })
}

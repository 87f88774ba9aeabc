//! [`certify_hull`]: propose (floats, clarabel), then verify (interval layer) the lag tables,
//! their tails and the optional time-varying majorant (`proofs/error-hull.md` §3–§6).

use super::discrete::{centred, discretise, CentredBox, Discrete};
use super::majorant::{verify_majorant, Majorant};
use super::propose::{propose_alpha, propose_basis, propose_powers, propose_tail};
use super::tables::{
    build_tables, check_tails, column, half_widths, up, HalfWidths, LagTables, Radii, Tails,
};
use super::{HullError, HullSettings, HullSpec};
use crate::interval::PowerError;

/// Certified widths (full widths, 2 × the half-widths) per component of σ.
#[derive(Clone, Debug, PartialEq)]
pub struct WidthBounds {
    /// Upper bound of the ultimate width lim sup_k W_k of the envelope (design Δ radius).
    pub ultimate_upper: Vec<f64>,
    /// Upper bound of W_k for every k ≥ K (the ultimate bound plus the decayed initial term).
    pub after_tables_upper: Vec<f64>,
    /// Certified lower bound of the sampled-data hull width (every k ≥ K): no envelope
    /// σ̂_k + [a_k, b_k] with data-independent a, b is narrower.
    pub ultimate_lower: Vec<f64>,
}

/// A certified error-hull design: the verified tables and everything the observer needs.
#[derive(Clone, Debug)]
pub struct HullDesign {
    pub(crate) spec: HullSpec,
    pub(crate) disc: Discrete,
    /// The noise box seen from its binary64 centre η̃_c.
    pub(crate) noise: CentredBox,
    pub(crate) radii: Radii,
    pub(crate) tables: LagTables,
    pub(crate) tails: Tails,
    pub(crate) half: HalfWidths,
    /// H_k with the design Δ radius, k < K (K×n): `fixed + delta_design`, rounded up.
    pub(crate) total: Vec<f64>,
    /// The fixed-input half-width bound for k ≥ K (n): Σ + tails, initial tail included.
    pub(crate) fixed_after: Vec<f64>,
    pub(crate) majorant: Option<Majorant>,
}

impl HullDesign {
    /// The spec it was certified for.
    pub fn spec(&self) -> &HullSpec {
        &self.spec
    }

    /// State dimension n.
    pub fn n(&self) -> usize {
        self.disc.n
    }

    /// Number of tabulated lags K.
    pub fn lags(&self) -> usize {
        self.tables.lags
    }

    /// The verified transient bound κ ≥ sup_{j≤K} ‖M^j‖∞.
    pub fn kappa(&self) -> f64 {
        self.tables.kappa
    }

    /// The run-time residual radius r_ρ (the same for every component).
    pub fn residual_radius(&self) -> f64 {
        // n ≥ 1 (checked by `HullSpec::validate`), so the vector is not empty.
        self.radii.residual[0]
    }

    /// The certified widths.
    pub fn widths(&self) -> WidthBounds {
        let double = |v: &[f64]| v.iter().map(|x| 2.0 * x).collect();
        WidthBounds {
            ultimate_upper: double(&self.half.ultimate),
            after_tables_upper: double(&self.half.after_tables),
            ultimate_lower: double(&self.half.lower),
        }
    }

    /// The verified time-varying majorant, if one was requested.
    pub fn majorant(&self) -> Option<&Majorant> {
        self.majorant.as_ref()
    }

    /// Upper bounds of the exact Δ gain sums Σ_{j<K} G_{j,ic} + y_{ic} per unit radius (n×m):
    /// the steady state of the convolution for a constant unit radius.
    pub fn delta_unit_steady(&self) -> Vec<f64> {
        self.tables
            .sum_delta_unit
            .iter()
            .zip(&self.tails.delta_unit)
            .map(|(s, y)| up(*s, *y))
            .collect()
    }

    /// The envelope half-width H_k with the design Δ radius (n): the table for k < K, the
    /// after-table bound beyond.
    pub fn half_width(&self, k: u64) -> &[f64] {
        let n = self.disc.n;
        match usize::try_from(k) {
            Ok(k) if k < self.tables.lags => &self.total[k * n..(k + 1) * n],
            _ => &self.half.after_tables,
        }
    }
}

/// Certifies the error hull of `spec` (module docs of [`super`]).
///
/// Proposals: K and κ from a float power iteration, the tail witnesses by fixed-point
/// iteration, the majorant by a clarabel LP. Verification: the lag tables (mid-rad lemma),
/// the Neumann witnesses, the majorant at every lag. A refused κ is doubled and a refused tail
/// lengthens the tables (up to `max_lags`); every other failure is an error.
pub fn certify_hull(spec: &HullSpec, settings: &HullSettings) -> Result<HullDesign, HullError> {
    settings.validate()?;
    let disc = discretise(spec)?;
    let (radii, noise) = radii_of(spec, &disc, settings.residual_radius)?;
    let mut prop = propose_powers(&disc, settings.tail_tolerance, settings.max_lags)?;
    let keep = settings.majorant.is_some();
    let (tables, tails) = loop {
        let tables = match build_tables(&disc, &radii, prop.kappa, prop.lags, keep) {
            Err(HullError::Power(PowerError::KappaExceeded { .. })) if prop.kappa < 1e12 => {
                prop.kappa *= 2.0;
                continue;
            }
            other => other?,
        };
        let tails = propose_tails(&tables, disc.m);
        match check_tails(&tables, &tails, disc.m) {
            Ok(()) => break (tables, tails),
            Err(e) if 2 * prop.lags > settings.max_lags => return Err(e),
            Err(_) => prop.lags *= 2,
        }
    };
    let half = half_widths(&tables, &tails, &radii.delta);
    let majorant = match &settings.majorant {
        // Without Δ channels there is nothing to vary.
        Some(ms) if disc.m > 0 => {
            let gains = tables
                .unit_gains
                .as_deref()
                .ok_or_else(|| HullError::Majorant("the lag tables kept no Delta gains".into()))?;
            let basis = propose_basis(spec, tables.lags, ms)?;
            let alpha = propose_alpha(gains, disc.n, disc.m, &basis, ms)?;
            Some(verify_majorant(
                gains,
                (disc.n, disc.m),
                &basis,
                &alpha,
                &tails.delta_unit,
            )?)
        }
        _ => None,
    };
    Ok(assemble(
        spec, disc, noise, radii, tables, tails, half, majorant,
    ))
}

/// The radii of the spec's boxes about their binary64 centres (upper bounds), the design Δ
/// radius with [`DELTA_SLACK`], the exact half-widths rounded down (for lower bounds), and the
/// noise box seen from its centre. Errors if a box lies beyond the binary64 range.
pub(crate) fn radii_of(
    spec: &HullSpec,
    disc: &Discrete,
    residual: f64,
) -> Result<(Radii, CentredBox), HullError> {
    let (initial, noise, delta) = (
        centred(&spec.initial),
        centred(&spec.noise),
        centred(&spec.disturbance),
    );
    let half_down = |b: &crate::observer::spec::RBox| -> Vec<f64> {
        b.widths()
            .iter()
            .map(|w| crate::interval::from_rational(&(w.clone() / 2u32)).inf())
            .collect()
    };
    let radii = Radii {
        initial: initial.radius,
        noise: noise.radius.clone(),
        delta: design_delta_radius(&delta.radius),
        residual: vec![residual; disc.n],
        noise_lower: half_down(&spec.noise),
        delta_lower: half_down(&spec.disturbance),
    };
    let all = [&radii.initial, &radii.noise, &radii.delta];
    if all.iter().any(|r| r.iter().any(|x| !x.is_finite())) {
        return Err(HullError::Dimension(
            "a box is beyond the binary64 range".into(),
        ));
    }
    Ok((radii, noise))
}

/// Relative slack of the design Δ radius: a box computed in binary64 around the design box
/// (its centre rounded, its ends rounded outward) has a radius a few ulps above the exact
/// one; the tables are built for r_Δ·(1 + 2⁻⁴⁰) so that such boxes pass
/// [`super::DeltaMode::Constant`]. The widths grow by the same negligible factor.
pub(crate) const DELTA_SLACK: f64 = 1.0 + 1.0 / (1u64 << 40) as f64;

/// The design Δ radii with [`DELTA_SLACK`], rounded up.
pub(crate) fn design_delta_radius(r: &[f64]) -> Vec<f64> {
    r.iter().map(|x| (x * DELTA_SLACK).next_up()).collect()
}

/// Tail-witness candidates for each channel.
fn propose_tails(t: &LagTables, m: usize) -> Tails {
    let n = t.sum_fixed.len();
    let mut delta_unit = vec![0.0; n * m];
    for c in 0..m {
        let y = propose_tail(&t.t_mag, &column(&t.sum_delta_unit, m, c));
        for i in 0..n {
            delta_unit[i * m + c] = y[i];
        }
    }
    Tails {
        initial: propose_tail(&t.t_mag, &t.init_max),
        fixed: propose_tail(&t.t_mag, &t.sum_fixed),
        delta_unit,
    }
}

/// Puts the verified parts together and precomputes the run-time tables.
#[allow(clippy::too_many_arguments)]
pub(crate) fn assemble(
    spec: &HullSpec,
    disc: Discrete,
    noise: CentredBox,
    radii: Radii,
    mut tables: LagTables,
    tails: Tails,
    half: HalfWidths,
    majorant: Option<Majorant>,
) -> HullDesign {
    let total = tables
        .fixed
        .iter()
        .zip(&tables.delta_design)
        .map(|(f, d)| up(*f, *d))
        .collect();
    let fixed_after = (0..disc.n)
        .map(|i| up(up(tables.sum_fixed[i], tails.fixed[i]), tails.initial[i]))
        .collect();
    // The per-lag unit gains are only needed to fit and verify the majorant.
    tables.unit_gains = None;
    HullDesign {
        spec: spec.clone(),
        disc,
        noise,
        radii,
        tables,
        tails,
        half,
        total,
        fixed_after,
        majorant,
    }
}

//! The error-hull envelope: the sampled-data Luenberger observer with a certified envelope at
//! the floor of its gain (docs/design.md §9, `proofs/error-hull.md`).
//!
//! For an LTI plant σ̇ = Aσ + B(v + Δ), y_k = Cσ(t_k) + η_k of any size and any gain L with
//! A − LC Hurwitz (real or complex spectrum; no Metzler transform is needed), the observer
//!
//! ```text
//! σ̂_{k+1} = Φσ̂_k + Γ_B(v_k + δc_k) + L_d(y_k − η_c − Cσ̂_k),   Φ = e^{Ah}, Γ = ∫₀ʰe^{Aτ}dτ,
//! Γ_B = ΓB, L_d = ΓL
//! ```
//!
//! is run in binary64, and its error e_k = σ(t_k) − σ̂_k obeys exactly
//!
//! ```text
//! e_{k+1} = M e_k + w_k − L_d(η_k − η_c) + ρ_k,   M = Φ − L_d C,
//! w_k = ∫₀ʰ e^{A(h−s)}B(Δ(t_k + s) − δc_k) ds,     ρ_k = the enclosed rounding residual.
//! ```
//!
//! Each input channel is summed separately through certified powers of M
//! ([`crate::interval::PowerSequence`]), so the envelope σ̂_k ± H_k is the interval hull of the
//! reachable error set up to rounding, a certified tail and a run-time residual budget:
//!
//! ```text
//! H_k = |M^k| r₀ + Σ_{j<k} ( G_j r_Δ + |M^j L_d| r_η + |M^j| r_ρ ),
//! G_j = ∫₀ʰ |M^j e^{A(h−s)} B| ds  (sign-aware upper bound).
//! ```
//!
//! Layout: `discrete` (exact discretisation enclosures), `tables` (the certified lag tables,
//! trusted), `propose` (float proposals: κ, table length, tail witnesses, the basis and LP of
//! the majorant — untrusted), `majorant` (the time-varying Δ recursion and its verification),
//! [`HullObserver`] (the run-time step), [`HullCertificate`] and [`check_hull_certificate`]
//! (the record and its checker), [`continuous_floor_reference`] (a binary64 reference value).
//!
//! ## Example
//!
//! ```
//! use gtrack::exact::{parse_rational as q, RMat};
//! use gtrack::interval::Interval;
//! use gtrack::observer::hull::{certify_hull, DeltaMode, HullObserver, HullSettings, HullSpec};
//! use gtrack::observer::RBox;
//! use std::sync::Arc;
//! let b = |lo: &str, hi: &str| RBox::new(vec![q(lo).unwrap()], vec![q(hi).unwrap()]).unwrap();
//! let spec = HullSpec {
//!     a: RMat::parse(&[&["0", "1"], &["0", "0"]]).unwrap(),
//!     b: RMat::parse(&[&["0"], &["1"]]).unwrap(),
//!     c: RMat::parse(&[&["1", "0"]]).unwrap(),
//!     l: RMat::parse(&[&["25"], &["150"]]).unwrap(),
//!     h: q("0.001").unwrap(),
//!     disturbance: b("-1", "1"),
//!     noise: b("-0.1", "0.1"),
//!     initial: RBox::new(
//!         vec![q("-1").unwrap(), q("-1").unwrap()],
//!         vec![q("1").unwrap(), q("1").unwrap()],
//!     )
//!     .unwrap(),
//! };
//! let design = certify_hull(&spec, &HullSettings::default()).unwrap();
//! // The sampled-data hull of paper-x at h = 1 ms: 0.26644 / 2.11839, certified to 1e−5.
//! let w = design.widths();
//! assert!(w.ultimate_lower[0] < 0.26645 && w.ultimate_upper[0] < 0.26645);
//! let mut obs = HullObserver::new(Arc::new(design), DeltaMode::TimeVarying).unwrap();
//! let mut state = obs.initial_state(&spec.initial);
//! let delta = [Interval::try_from((-0.2, 0.6)).unwrap()];
//! obs.step(&mut state, &[0.1], &[0.0], &delta).unwrap();
//! let mut env = [Interval::ENTIRE; 2];
//! obs.sigma_envelope(&state, &mut env);
//! assert!(env[0].wid() < 2.1 && state.period_enclosure()[0].wid() < 2.2);
//! ```

mod certificate;
mod design;
mod discrete;
mod floor;
mod majorant;
mod observer;
mod propose;
mod small;
mod tables;

pub use certificate::{
    check_hull_certificate, exact_decimal, HullCertificate, HullClaims, HullRefutation,
    MajorantRecord, HULL_CERTIFICATE_VERSION,
};
pub use design::{certify_hull, HullDesign, WidthBounds};
pub use floor::{continuous_floor_reference, FloorReference};
pub use majorant::{Majorant, MajorantBasis, MajorantSettings};
pub use observer::{DeltaMode, HullObserver, HullState, HullStepError};

use super::spec::{ObserverSpec, RBox};
use crate::exact::{RMat, Rational};
use thiserror::Error;

/// The exact inputs of the error hull: plant, gain, sample period and bounds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HullSpec {
    /// A (n×n).
    pub a: RMat,
    /// B (n×m): the held input v and the disturbance Δ enter through it.
    pub b: RMat,
    /// C (p×n).
    pub c: RMat,
    /// The gain L (n×p).
    pub l: RMat,
    /// Sample period h > 0.
    pub h: Rational,
    /// The design box of Δ (m): its radius is the constant-box design radius.
    pub disturbance: RBox,
    /// The noise box of η (p), constant.
    pub noise: RBox,
    /// The σ(0) box (n).
    pub initial: RBox,
}

impl HullSpec {
    /// Checks the shapes and h > 0.
    pub fn validate(&self) -> Result<(), HullError> {
        let (n, m, p) = (self.a.rows(), self.b.cols(), self.c.rows());
        let dims = [
            ("A", self.a.shape(), (n, n)),
            ("B", self.b.shape(), (n, m)),
            ("C", self.c.shape(), (p, n)),
            ("L", self.l.shape(), (n, p)),
        ];
        for (name, got, want) in dims {
            if got != want {
                return Err(HullError::Dimension(format!(
                    "{name} is {}x{}, expected {}x{}",
                    got.0, got.1, want.0, want.1
                )));
            }
        }
        let boxes = [
            ("disturbance", self.disturbance.len(), m),
            ("noise", self.noise.len(), p),
            ("initial", self.initial.len(), n),
        ];
        for (name, got, want) in boxes {
            if got != want {
                return Err(HullError::Dimension(format!(
                    "{name} box has {got} entries, expected {want}"
                )));
            }
        }
        if n == 0 || self.h <= 0 {
            return Err(HullError::Dimension(format!(
                "need n >= 1 and h > 0 (n = {n}, h = {})",
                self.h
            )));
        }
        Ok(())
    }

    /// The hull inputs of an observer spec (its L must be given, not poles).
    pub fn from_observer_spec(spec: &ObserverSpec) -> Result<Self, HullError> {
        let l = spec.l.clone().ok_or_else(|| {
            HullError::Dimension("the spec gives poles, not L; place them first".into())
        })?;
        let s = HullSpec {
            a: spec.a.clone(),
            b: spec.b.clone(),
            c: spec.c.clone(),
            l,
            h: spec.sample_period.clone(),
            disturbance: spec.disturbance.clone(),
            noise: spec.noise.clone(),
            initial: spec.initial.clone(),
        };
        s.validate()?;
        Ok(s)
    }

    /// The observer spec with these inputs: L given, no G, no input, rate or `[lmi]` (the
    /// inverse of [`HullSpec::from_observer_spec`]).
    pub fn to_observer_spec(&self) -> ObserverSpec {
        ObserverSpec {
            a: self.a.clone(),
            b: self.b.clone(),
            c: self.c.clone(),
            l: Some(self.l.clone()),
            poles: None,
            g: None,
            sample_period: self.h.clone(),
            disturbance: self.disturbance.clone(),
            noise: self.noise.clone(),
            initial: self.initial.clone(),
            input: None,
            rate: None,
            lmi: None,
        }
    }

    /// State dimension n.
    pub fn n(&self) -> usize {
        self.a.rows()
    }

    /// Δ channels m.
    pub fn m(&self) -> usize {
        self.b.cols()
    }

    /// Outputs p.
    pub fn p(&self) -> usize {
        self.c.rows()
    }
}

/// Settings of [`certify_hull`] (validated, documented defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct HullSettings {
    /// The lag tables stop at the first K (a multiple of 64) with ‖M̃^K‖∞ ≤ this value in the
    /// float proposal; the remaining tail is then certified by a Neumann witness and costs about
    /// this fraction of the width. Default 1e-6; must lie in (0, 1/2].
    pub tail_tolerance: f64,
    /// Radius r_ρ of the per-step rounding-residual budget, per component (absolute). A step
    /// whose enclosed residual leaves [−r_ρ, r_ρ] returns an error. Default 2⁻³⁰ ≈ 9.3e−10
    /// (σ̂ magnitudes up to ~10⁵ stay well inside it).
    pub residual_radius: f64,
    /// Most lags tried before giving up (A − LC not Hurwitz, or too slow for h). Default 2²⁰.
    pub max_lags: usize,
    /// Fit and verify the time-varying Δ majorant ([`DeltaMode::TimeVarying`]). Default
    /// `Some(MajorantSettings::default())`; `None` skips it (constant boxes only).
    pub majorant: Option<MajorantSettings>,
}

impl Default for HullSettings {
    fn default() -> Self {
        HullSettings {
            tail_tolerance: 1e-6,
            residual_radius: 2f64.powi(-30),
            max_lags: 1 << 20,
            majorant: Some(MajorantSettings::default()),
        }
    }
}

impl HullSettings {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), HullError> {
        let bad = |what: &str, v: String| Err(HullError::Settings(format!("{what} = {v}")));
        if !(self.tail_tolerance > 0.0 && self.tail_tolerance <= 0.5) {
            return bad("tail_tolerance", self.tail_tolerance.to_string());
        }
        if !(self.residual_radius.is_finite() && self.residual_radius > 0.0) {
            return bad("residual_radius", self.residual_radius.to_string());
        }
        if self.max_lags < 64 {
            return bad("max_lags", self.max_lags.to_string());
        }
        if let Some(ms) = &self.majorant {
            ms.validate()?;
        }
        Ok(())
    }
}

/// Why the hull could not be certified.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum HullError {
    /// Inconsistent shapes or an invalid spec value.
    #[error("hull spec: {0}")]
    Dimension(String),
    /// A setting outside its documented range.
    #[error("hull settings: {0}")]
    Settings(String),
    /// An exact-layer operation failed.
    #[error("exact arithmetic: {0}")]
    Exact(#[from] crate::exact::ExactError),
    /// The enclosure of e^{Ah} and ∫e^{Aτ}dτ failed.
    #[error("matrix exponential enclosure: {0}")]
    Expm(#[from] crate::interval::ExpmError),
    /// The certified power sequence refused (transient bound or non-finite entries).
    #[error("certified powers of M: {0}")]
    Power(#[from] crate::interval::PowerError),
    /// ‖M^K‖ did not fall below the tolerance within `max_lags` (M not Schur stable, i.e.
    /// A − LC not Hurwitz, or far too slow for the sample period).
    #[error("powers of M did not decay below {tolerance} within {lags} lags (norm {norm})")]
    NotConverged {
        /// Lags tried.
        lags: usize,
        /// ‖M̃^K‖∞ in the float proposal at the end.
        norm: f64,
        /// The tolerance.
        tolerance: f64,
    },
    /// A tail witness was refused even after lengthening the tables.
    #[error("tail witness for channel {channel}: {why}")]
    Tail {
        /// Which channel (`initial`, `fixed`, `delta[c]`).
        channel: String,
        /// The refusal.
        why: String,
    },
    /// The majorant of the time-varying Δ recursion could not be proposed or verified.
    #[error("time-varying majorant: {0}")]
    Majorant(String),
}

//! # gtrack — verified numerics for guaranteed tracking of a wheeled mobile robot
//!
//! gtrack makes the flatness-based tracking controller and interval observer of
//! *Guaranteed Tracking Controller for Wheeled Mobile Robot Based on Flatness and Interval
//! Observer* (equation numbers below are the paper's) provably sound.
//!
//! ## The trust boundary
//!
//! | layer | arithmetic | module | trusted? |
//! |---|---|---|---|
//! | exact | `rug::Rational` | [`exact`] | yes |
//! | interval | `inari::Interval`, outward rounded | [`interval`] | yes |
//! | float | `f64`, faer, clarabel | proposals only | **no** |
//!
//! A result is reported as *certified* only if it was re-derived in the exact or interval layer.
//! A solver's answer is a candidate and the checker decides; a check that cannot decide answers
//! [`Verdict::Inconclusive`] with the reason, never a silent pass.
//!
//! ## The library's face
//!
//! | step | item |
//! |---|---|
//! | read a spec (TOML, exact decimals) | [`observer::ObserverSpec::from_file`] |
//! | certify it: every claim with its verdict | [`observer::certify`] |
//! | write / re-check the certificate | [`certificate::observer_certificate`], [`certificate::verify`] |
//! | run the observer, one allocation-free step at a time | [`observer::Observer::step`] |
//! | read the envelope | [`observer::Observer::sigma_envelope`] |
//! | run it on recorded data, consistency as a result (fault detection) | [`observe::Observe::push`], [`observe::parse_measurements`] |
//! | attack it with admissible realizations | [`falsify::run_campaign`], [`falsify::merge`] |
//! | state a robot scenario (TOML) and run its closed loop | [`sim::ScenarioFile::from_file`], [`sim::run_with`] |
//!
//! Layers, imports flowing one way: [`exact`] and [`interval`] (the trusted base) → [`observer`],
//! [`lmi`] → [`robot`], [`control`], [`reference`] → [`sim`] → [`falsify`] → [`certificate`].
//! Each layer re-exports its items at its root; its files are private. [`paper`] (the
//! reproduction of the paper's section VII behind `gtrack paper`) and [`report`] (figures,
//! HTML, CSV) sit outside the trust boundary and certify nothing.
//!
//! ## Certify an observer spec and verify its certificate
//!
//! ```
//! use gtrack::observer::{certify, ObserverSpec};
//! use gtrack::certificate::{observer_certificate, verify};
//! let text = r#"
//! [plant]
//! A = [["0", "1"], ["0", "0"]]
//! B = [["0"], ["1"]]
//! C = [["1", "0"]]
//! [observer]
//! L = [["25"], ["150"]]
//! G = [["-2", "0.2"], ["3", "-0.2"]]
//! sample_period = "0.001"
//! [bounds]
//! disturbance = { lower = ["0"], upper = ["0"] }
//! noise       = { lower = ["-0.1"], upper = ["0.1"] }
//! initial     = { lower = ["-2", "0.2"], upper = ["4", "4.2"] }
//! "#;
//! let spec = ObserverSpec::from_toml(text, std::path::Path::new("x.toml")).unwrap();
//! let cert = certify(&spec);
//! assert!(cert.all_certified());
//! // The noise alone gives an ultimate position width of exactly 1 m (docs/design.md §6).
//! assert_eq!(cert.design.as_ref().unwrap().width_sigma[0], 1);
//! let doc = observer_certificate(&spec, &cert);
//! assert!(verify(&doc).unwrap().ok());
//! ```
//!
//! ## Observe recorded data
//!
//! The tightest certified envelope of a spec on a measurement CSV (`t`, then `y1…yp` and
//! `u1…um`), with consistency as a result: a row whose measurement no state of the predicted
//! envelope and no noise in its box can explain is marked, and rows after it certify nothing.
//!
//! ```
//! use gtrack::observe::{observe, parse_measurements};
//! use gtrack::observer::ObserverSpec;
//! let spec = ObserverSpec::from_file(std::path::Path::new(concat!(
//!     env!("CARGO_MANIFEST_DIR"),
//!     "/examples/specs/paper-x.toml"
//! )))
//! .unwrap();
//! // x(t) = 1 + t (σ(0) = (1, 1) is in the spec's initial box, Δ = 0), measured with noise
//! // inside ±0.1, then a sensor glitch y = 10 at the fourth row.
//! let csv = "t,y1,u1\n0,1.05,0\n0.001,0.97,0\n0.002,1.09,0\n0.003,10,0\n0.004,1.0,0\n";
//! let data = parse_measurements(csv, &spec).unwrap();
//! let rows = observe(&spec, &data).unwrap();
//! for r in &rows[..3] {
//!     assert!(r.consistent() && r.lo[0] <= 1.0 + r.t && 1.0 + r.t <= r.hi[0]);
//! }
//! assert!(!rows[3].consistent(), "no state of the envelope and no noise explain y = 10");
//! ```
//!
//! ## Run a robot scenario from a file
//!
//! ```
//! use gtrack::reference::{design, DesignOptions};
//! use gtrack::sim::{run_with, ControllerKind, Mode, Realization, RealizationKind, RunOptions, ScenarioFile};
//! let file = ScenarioFile::from_file(std::path::Path::new(concat!(
//!     env!("CARGO_MANIFEST_DIR"),
//!     "/examples/scenarios/sim1.toml"
//! )))
//! .unwrap();
//! let mut s = file.scenario(Mode::Certified, None).unwrap(); // the file's default gains
//! s.horizon = 0.5; // a short run
//! let reference = design(file.reference_spec(), &DesignOptions::default()).unwrap().reference;
//! let r = Realization::draw(RealizationKind::Smooth, 1, &s.bounds);
//! let opts = RunOptions::default();
//! let sum = run_with(&s, &reference, &r, Mode::Certified, ControllerKind::Gfbtc, None, opts).unwrap();
//! assert!(sum.inadmissible.is_none() && sum.contained());
//! assert_eq!(sum.samples, 501);
//! ```
//!
//! ## One allocation-free observer step
//!
//! ```
//! use gtrack::exact::{parse_rational as q, RMat};
//! use gtrack::interval::{from_rational, Interval};
//! use gtrack::observer::{Observer, ObserverMatrices, RBox};
//! let a = RMat::parse(&[&["0", "1"], &["0", "0"]]).unwrap();
//! let b = RMat::parse(&[&["0"], &["1"]]).unwrap();
//! let c = RMat::parse(&[&["1", "0"]]).unwrap();
//! let l = RMat::parse(&[&["25"], &["150"]]).unwrap();
//! let g = RMat::parse(&[&["-2", "0.2"], &["3", "-0.2"]]).unwrap();
//! let (h, noise) = (q("0.001").unwrap(), RBox::new(vec![q("-0.1").unwrap()], vec![q("0.1").unwrap()]).unwrap());
//! let mut obs = Observer::certified(&ObserverMatrices { a: &a, b: &b, c: &c, l: &l, g: &g, h: &h, noise: &noise }).unwrap();
//! let sigma0 = RBox::new(vec![q("0").unwrap(), q("0").unwrap()], vec![q("1").unwrap(), q("1").unwrap()]).unwrap();
//! let mut state = obs.initial_state(&sigma0);
//! let delta: [Interval; 1] = [from_rational(&q("-1").unwrap()).convex_hull(from_rational(&q("1").unwrap()))];
//! obs.step(&mut state, &[0.5], &[0.0], &delta).unwrap();
//! let mut env = [Interval::ENTIRE; 2];
//! obs.sigma_envelope(&state, &mut env);
//! assert!(env[0].wid() > 0.0 && env[0].wid() < 20.0);
//! ```
#![deny(missing_docs)]
#![forbid(unsafe_code)]
// Matrix code reads best with explicit indices (i, j) as in the formulas it implements.
#![allow(clippy::needless_range_loop)]
// Interval notation `[x]`, `[A]_ij` is everywhere in the docs and is not an intra-doc link.
#![allow(rustdoc::broken_intra_doc_links)]

pub mod certificate;
pub mod control;
pub mod exact;
pub mod falsify;
pub mod interval;
pub mod lmi;
pub mod observe;
pub mod observer;
pub mod paper;
pub mod reference;
pub mod report;
pub mod robot;
pub mod sim;
pub mod tube;
pub mod verdict;

pub use verdict::{Verdict, VerdictLabel};

//! The checker (`proofs/checker.md`): re-checks a v2 certificate from its inputs and stored
//! witnesses only, in the exact layer (and the interval layer for the error hull and the
//! sampled-data width). It proposes nothing: no eigen-solver, no LP/SDP solver, no float
//! fixed-point iteration, no call of the certifier. Every claim is rebuilt from the checked
//! numbers in the order the certifier makes them, its verdict and its detail text regenerated
//! ([`ClaimDetail::certificate_text`]) and compared with the stored ones; so is the envelope
//! width and the top-level verdict. Any edited number anywhere fails a check.

use super::format::{
    binary64s, document_hash, input_hash, mat, to_value, vec_of, LmiDecisionText, ObserverDocument,
    ProposedG, ReferenceDocument, Witnesses, FORMAT, VERSION,
};
use super::report::{CertificateError, DocumentVerdict, VerifyReport};
use super::write::decimals;
use crate::exact::{
    char_poly, check_hurwitz_witness, metzler, metzler_hurwitz, rational_to_string,
    routh_hurwitz_poly, ExactError, HurwitzWitness, Poly, RMat, Rational,
};
use crate::lmi::{derived_gamma, LmiRefutation};
use crate::observer::hull::{check_hull_certificate, HullSpec};
use crate::observer::{
    initial_z_box, lmi_problem, no_witness_text, observability_matrix, output_combinations, rank,
    width_input, width_recursion, Claim, ClaimDetail, ClaimName, DerivedGammaNote, GSource,
    GammaChoice, HullWidths, LmiDecision, LmiDetail, LmiSection, MetzlerUnavailable, ObserverSpec,
    PlaceError, RBox, Transform, TransformError,
};
use crate::verdict::{Verdict, VerdictLabel};
use serde_json::Value;

/// Re-verifies a certificate (observer, reference or tube) from its inputs and witnesses alone.
///
/// A document that is not a v2 gtrack certificate, or whose numbers do not parse or have the
/// wrong shape, is an error; a number that does not check is a failed [`super::Check`].
pub fn verify(doc: &Value) -> Result<VerifyReport, CertificateError> {
    let field = |k: &str| doc.get(k).and_then(Value::as_str);
    if field("format") != Some(FORMAT) {
        return Err(CertificateError::Unsupported(format!(
            "format is not {FORMAT}"
        )));
    }
    if doc.get("version").and_then(Value::as_u64) != Some(VERSION) {
        return Err(CertificateError::Unsupported(format!(
            "version must be {VERSION}"
        )));
    }
    let typed = |what: &str| CertificateError::Malformed(what.to_owned());
    let mut rep = match field("kind") {
        Some("observer") => verify_observer(
            &serde_json::from_value(doc.clone()).map_err(|e| typed(&e.to_string()))?,
        )?,
        Some("reference") => verify_reference(
            doc,
            &serde_json::from_value(doc.clone()).map_err(|e| typed(&e.to_string()))?,
        )?,
        // The tube checker checks its own seal.
        Some("tube") => return super::tube::verify_tube(doc),
        _ => {
            return Err(CertificateError::Unsupported(
                "kind is not observer, reference or tube".into(),
            ))
        }
    };
    let seal = document_hash(doc);
    let sealed = field("document_sha256") == Some(seal.as_str());
    rep.push("document_sha256", sealed, format!("recomputed {seal}"));
    Ok(rep)
}

/// The stored Metzler witnesses, parsed.
struct Parsed {
    r: RMat,
    e: RMat,
    gl: RMat,
    gb: RMat,
    v: Vec<Rational>,
    z0: RBox,
    width_z: Vec<Rational>,
    width_sigma: Vec<Rational>,
    sampled: Option<(Vec<f64>, Vec<f64>)>,
    sampled_partial: bool,
}

/// A proposed G and its source (never `Given`).
fn parse_proposed(p: &ProposedG) -> Result<(RMat, GSource), CertificateError> {
    let source = match p.source.as_str() {
        "ExactEigenvectors" => GSource::ExactEigenvectors,
        "SnappedEigenvectors" => GSource::SnappedEigenvectors,
        other => return Err(CertificateError::Malformed(format!("G source {other}"))),
    };
    Ok((mat(&p.g, "proposed_G")?, source))
}

fn parse_witnesses(w: &Witnesses) -> Result<Parsed, CertificateError> {
    let z0 = RBox::new(vec_of(&w.z0.lower, "Z0")?, vec_of(&w.z0.upper, "Z0")?)
        .ok_or_else(|| CertificateError::Malformed("Z0: lower > upper".into()))?;
    let sampled = match (&w.sampled_width_z, &w.sampled_width_sigma) {
        (Some(z), Some(s)) => Some((binary64s(z, "sampled_width_Z")?, binary64s(s, "sigma")?)),
        _ => None,
    };
    Ok(Parsed {
        r: mat(&w.r, "R")?,
        e: mat(&w.e, "E")?,
        gl: mat(&w.gl, "GL")?,
        gb: mat(&w.gb, "GB")?,
        v: vec_of(&w.hurwitz_v, "hurwitz_v")?,
        z0,
        width_z: vec_of(&w.width_z, "width_Z")?,
        width_sigma: vec_of(&w.width_sigma, "width_sigma")?,
        sampled_partial: sampled.is_none()
            && (w.sampled_width_z.is_some() || w.sampled_width_sigma.is_some()),
        sampled,
    })
}

/// A regenerated claim: name, verdict, certificate text.
type Stated = (ClaimName, VerdictLabel, String);

/// The state of one observer check: the inputs, the parsed witnesses, the report and the
/// claims regenerated so far.
struct Checker<'a> {
    spec: &'a ObserverSpec,
    doc: &'a ObserverDocument,
    w: Option<Parsed>,
    placed_l: Option<RMat>,
    proposed_g: Option<(RMat, GSource)>,
    rep: VerifyReport,
    claims: Vec<Stated>,
    /// The hull's certified ultimate widths (recomputed), when the hull claim holds.
    hull_upper: Option<Vec<f64>>,
    /// The Metzler sampled-data σ widths, when that claim holds.
    metzler_sigma: Option<Vec<f64>>,
    /// Every Metzler claim holds (the design exists).
    metzler: bool,
    /// The error-hull record, the proposed G and the LMI section were examined.
    used_hull: bool,
    used_g: bool,
    used_lmi: bool,
}

fn verify_observer(doc: &ObserverDocument) -> Result<VerifyReport, CertificateError> {
    let spec = doc.inputs.to_spec()?;
    let mut ck = Checker {
        spec: &spec,
        doc,
        w: doc.witnesses.as_ref().map(parse_witnesses).transpose()?,
        placed_l: doc
            .placed_l
            .as_ref()
            .map(|l| mat(l, "placed_L"))
            .transpose()?,
        proposed_g: doc.proposed_g.as_ref().map(parse_proposed).transpose()?,
        rep: VerifyReport::default(),
        claims: Vec::new(),
        hull_upper: None,
        metzler_sigma: None,
        metzler: false,
        used_hull: false,
        used_g: false,
        used_lmi: false,
    };
    let hash = input_hash(&to_value(&doc.inputs));
    ck.check(
        "input_sha256",
        hash == doc.input_sha256,
        format!("recomputed {hash}"),
    );
    ck.run();
    ck.finish();
    Ok(ck.rep)
}

impl Checker<'_> {
    /// Records a check; returns whether it passed.
    fn check(&mut self, name: &'static str, ok: bool, detail: impl Into<String>) -> bool {
        self.rep.push(name, ok, detail);
        ok
    }

    fn claim(&mut self, d: ClaimDetail) {
        let c = Claim::new(d);
        self.claims
            .push((c.name, c.verdict, c.detail.certificate_text()));
    }

    /// A claim without a stored witness: inconclusive, asserting nothing.
    fn no_witness(&mut self, name: ClaimName) {
        self.claims
            .push((name, VerdictLabel::Inconclusive, no_witness_text(name)));
    }

    /// The value, or the claim `name` recorded as not computed (the certifier stops there too).
    fn exact<T>(&mut self, name: ClaimName, r: Result<T, ExactError>) -> Option<T> {
        r.map_err(|error| self.claim(ClaimDetail::NotComputed { claim: name, error }))
            .ok()
    }

    /// The claims in the certifier's order, with its stopping rules.
    fn run(&mut self) {
        let Some((l, p, hurwitz)) = self.front() else {
            return;
        };
        let hull = hurwitz && self.hull(&l);
        self.metzler_claims(&l, &p, hull);
        if self.spec.lmi.is_some() && !self.metzler && hull {
            self.claim(ClaimDetail::LmiNotAvailable);
        }
    }

    /// Observability (exact rank), the gain (given, or the stored L placing the poles exactly:
    /// det(sI − (A − LC)) = ∏(s − pᵢ)), Routh–Hurwitz on det(sI − (A − LC)).
    fn front(&mut self) -> Option<(RMat, Poly, bool)> {
        let spec = self.spec;
        let o = self.exact(
            ClaimName::Observable,
            observability_matrix(&spec.a, &spec.c),
        )?;
        let (rank, n) = (rank(&o), spec.n());
        self.claim(ClaimDetail::Observable { rank, n });
        let l = match (&spec.l, &spec.poles, self.placed_l.clone()) {
            (Some(l), _, placed) => {
                self.check("L", placed.is_none(), "L given, none placed");
                l.clone()
            }
            (None, Some(_), Some(l)) => l,
            (None, Some(_), None) => {
                self.not_placed();
                return None;
            }
            (None, None, _) => {
                self.claim(ClaimDetail::GainMissing);
                return None;
            }
        };
        let name = ClaimName::AMinusLcHurwitz;
        let lc = self.exact(name, l.mul(&spec.c))?;
        let h = self.exact(name, spec.a.sub(&lc))?;
        let p = self.exact(name, char_poly(&h))?;
        if let Some(poles) = &spec.poles {
            if spec.l.is_none() {
                self.claim(ClaimDetail::GainPlaced {
                    l: l.clone(),
                    poles: poles.clone(),
                    char_poly: p.clone(),
                });
            }
        }
        let routh = routh_hurwitz_poly(&p);
        let hurwitz = routh.is_certified();
        self.claim(ClaimDetail::AMinusLcHurwitz {
            routh,
            char_poly: p.clone(),
        });
        Some((l, p, hurwitz))
    }

    /// Poles given and no placed L stored: the placement must fail for a reason the inputs
    /// prove exactly (one output and a singular observability matrix; or, with p > 1, no
    /// output combination w of the placement's list makes (A, wᵀC) observable).
    fn not_placed(&mut self) {
        let (a, c, n) = (&self.spec.a, &self.spec.c, self.spec.n());
        let refuted = if c.rows() == 1 {
            match observability_matrix(a, c).and_then(|o| o.inverse()) {
                Err(source) => Some(PlaceError::NotObservable { source }),
                Ok(_) => None,
            }
        } else {
            let tried = output_combinations(c.rows(), n);
            let unobservable = |w: &Vec<Rational>| {
                let cw = RMat::from_rows(vec![w.clone()]).and_then(|r| r.mul(c));
                let o = cw.and_then(|cw| observability_matrix(a, &cw));
                matches!(o, Ok(o) if rank(&o) < n)
            };
            tried
                .iter()
                .all(unobservable)
                .then_some(PlaceError::NoObservableCombination { tried: tried.len() })
        };
        match refuted {
            Some(why) => self.claim(ClaimDetail::GainNotPlaced(why)),
            None => {
                self.check(
                    "placed_L",
                    false,
                    "the placement succeeds: L must be stored",
                );
            }
        }
    }

    /// The error-hull record re-checked in the interval layer (`check_hull_certificate`), its
    /// stored widths required to equal the recomputed ones exactly.
    fn hull(&mut self, l: &RMat) -> bool {
        self.used_hull = true;
        let Some(record) = &self.doc.error_hull else {
            self.no_witness(ClaimName::ErrorHullWidth);
            return false;
        };
        let s = self.spec;
        let hs = HullSpec {
            a: s.a.clone(),
            b: s.b.clone(),
            c: s.c.clone(),
            l: l.clone(),
            h: s.sample_period.clone(),
            disturbance: s.disturbance.clone(),
            noise: s.noise.clone(),
            initial: s.initial.clone(),
        };
        let (ok, why, widths) = match check_hull_certificate(&hs, record) {
            Verdict::Certified(c) if c.claimed == c.recomputed => (
                true,
                "re-checked; stored widths = recomputed".into(),
                Some(c.recomputed),
            ),
            Verdict::Certified(c) => (
                false,
                format!("stored {:?} ≠ {:?}", c.claimed, c.recomputed),
                None,
            ),
            Verdict::Refuted(r) => (false, format!("refuted: {r:?}"), None),
            Verdict::Inconclusive { reason } => (false, reason, None),
        };
        self.check("error_hull", ok, why);
        let Some(w) = widths else {
            self.no_witness(ClaimName::ErrorHullWidth);
            return false;
        };
        self.claim(ClaimDetail::ErrorHullWidth(HullWidths {
            h: s.sample_period.clone(),
            lags: record.lags,
            upper: w.ultimate_upper.clone(),
            lower: w.ultimate_lower,
            floor: None,
        }));
        self.hull_upper = Some(w.ultimate_upper);
        true
    }

    /// G (given, or stored), the transform derived exactly from it, and the stored R, E, GL,
    /// GB equal to it; or, without G, the justified not-available claim.
    fn transform(&mut self, l: &RMat, p: &Poly, hull: bool) -> Option<Transform> {
        let spec = self.spec;
        self.used_g = true;
        let (g, source) = match (&spec.g, self.proposed_g.clone()) {
            (Some(g), proposed) => {
                self.check("G", proposed.is_none(), "G given, none proposed");
                (g.clone(), GSource::Given)
            }
            (None, Some(proposed)) => proposed,
            (None, None) => {
                match MetzlerUnavailable::of(p).filter(|_| hull) {
                    Some(why) => self.claim(ClaimDetail::MetzlerNotAvailable(why)),
                    None => self.no_witness(ClaimName::Transform),
                }
                return None;
            }
        };
        let t = match Transform::derive(&spec.a, &spec.b, &spec.c, l, &g) {
            Ok(t) => t,
            Err(TransformError::SingularG { g }) => {
                self.claim(ClaimDetail::TransformSingular { g });
                return None;
            }
            Err(TransformError::Shape(error)) => {
                let claim = ClaimName::TransformInvertible;
                self.claim(ClaimDetail::NotComputed { claim, error });
                return None;
            }
        };
        self.claim(ClaimDetail::TransformInvertible {
            g: t.g.clone(),
            source,
            r: t.r.clone(),
        });
        if let Some(w) = &self.w {
            let id = RMat::identity(spec.n());
            let r_ok = matches!(t.g.mul(&w.r), Ok(x) if x == id);
            let ok = [r_ok, w.e == t.e, w.gl == t.gl, w.gb == t.gb];
            self.check("R", ok[0], "G·R = I exactly");
            self.check("E", ok[1], "E = G(A − LC)R exactly");
            self.check("GL", ok[2], "GL exactly");
            self.check("GB", ok[3], "GB exactly");
        }
        Some(t)
    }

    /// E Metzler, E Hurwitz (the stored witness v > 0 with E·v = −1, or without witnesses the
    /// exact v = (−E)⁻¹·1), Z(0), the exact widths, the sampled-data width, the LMI.
    fn metzler_claims(&mut self, l: &RMat, p: &Poly, hull: bool) {
        let Some(t) = self.transform(l, p, hull) else {
            return;
        };
        let Some(metz) = self.exact(ClaimName::EMetzler, metzler(&t.e)) else {
            return;
        };
        let is_metzler = metz.is_certified();
        self.claim(ClaimDetail::EMetzler {
            e: t.e.clone(),
            verdict: metz,
        });
        let hur = match self.w.as_ref().map(|w| w.v.clone()) {
            Some(v) => {
                let ev =
                    t.e.mul(&RMat::column(v.clone()))
                        .map(|x| x.as_slice().to_vec());
                let canonical = matches!(&ev, Ok(ev) if ev.iter().all(|x| *x == -1));
                let valid = matches!(check_hurwitz_witness(&t.e, &v), Ok(Ok(())));
                let ok = self.check("hurwitz_v", canonical && valid, "v > 0, E·v = −1 exactly");
                match ev {
                    Ok(ev) if ok => Verdict::Certified(HurwitzWitness { v, ev }),
                    _ => return,
                }
            }
            None => match self.exact(ClaimName::EHurwitz, metzler_hurwitz(&t.e)) {
                Some(v) => v,
                None => return,
            },
        };
        let is_hurwitz = hur.is_certified();
        self.claim(ClaimDetail::EHurwitz(hur));
        if is_metzler && is_hurwitz {
            self.widths(&t);
        }
    }

    /// Z(0), (−E)·W_Z = |GB|w_Δ + |GL|w_η and W_σ = |R|·W_Z exactly, the sampled-data
    /// invariant, then the LMI.
    fn widths(&mut self, t: &Transform) {
        let Some(w) = self.w.take() else {
            self.check(
                "witnesses",
                false,
                "E is Metzler and Hurwitz but no witnesses",
            );
            return;
        };
        let spec = self.spec;
        let Some(z0) = self.exact(ClaimName::InitialZBox, initial_z_box(&t.g, &spec.initial))
        else {
            return;
        };
        self.check("Z0", z0 == w.z0, "Z(0) = [G⁺σ̲ − G⁻σ̄, G⁺σ̄ − G⁻σ̲]");
        self.claim(ClaimDetail::InitialZBox(z0));
        let (wd, we) = (spec.disturbance.widths(), spec.noise.widths());
        let Some(c) = self.exact(
            ClaimName::UltimateWidth,
            width_input(&t.gb, &t.gl, &wd, &we),
        ) else {
            return;
        };
        let col = |v: &[Rational]| RMat::column(v.to_vec());
        let z_ok = matches!(t.e.neg().mul(&col(&w.width_z)), Ok(x) if x.as_slice() == c);
        let s_ok =
            matches!(t.r.abs().mul(&col(&w.width_z)), Ok(x) if x.as_slice() == w.width_sigma);
        let ok = self.check("width_Z", z_ok, "(−E)·W_Z = |GB|w_Δ + |GL|w_η exactly")
            & self.check("width_sigma", s_ok, "W_σ = |R|·W_Z exactly");
        if !ok {
            return;
        }
        self.claim(ClaimDetail::UltimateWidth {
            width_z: w.width_z.clone(),
            width_sigma: w.width_sigma.clone(),
        });
        self.sampled(t, &c, &w);
        self.metzler = true;
        self.w = Some(w);
        if let Some(sec) = &spec.lmi {
            self.lmi(sec, &t.e, &c);
        }
    }

    /// The stored Ŵ_Z checked in interval arithmetic, M·Ŵ_Z + d ≤ Ŵ_Z and M·Ŵ_Z < Ŵ_Z, with
    /// M, d enclosed from the inputs; the stored σ widths must equal sup(|R|·Ŵ_Z).
    fn sampled(&mut self, t: &Transform, c: &[Rational], w: &Parsed) {
        let name = ClaimName::SampledUltimateWidth;
        let Some(rate) = &self.spec.rate else {
            let none = w.sampled.is_none() && !w.sampled_partial;
            self.check(
                "sampled_width_Z",
                none,
                "no rate bound: no sampled-data width",
            );
            return;
        };
        let Some((z, sigma)) = &w.sampled else {
            self.check(
                "sampled_width_Z",
                !w.sampled_partial,
                "Ŵ_Z and σ widths together",
            );
            return self.no_witness(name);
        };
        match width_recursion(self.spec, t, c, rate).and_then(|r| r.check(z)) {
            Ok(sw) if sw.width_sigma == *sigma => {
                self.check(
                    "sampled_width_Z",
                    true,
                    "M·Ŵ_Z + d ≤ Ŵ_Z, M·Ŵ_Z < Ŵ_Z (interval)",
                );
                self.metzler_sigma = Some(sw.width_sigma.clone());
                self.claim(ClaimDetail::SampledUltimateWidth {
                    h: self.spec.sample_period.clone(),
                    width_z: sw.width_z,
                    width_sigma: sw.width_sigma,
                });
            }
            Ok(_) => {
                self.check("sampled_width_Z", false, "σ widths ≠ sup(|R|·Ŵ_Z)");
                self.no_witness(name);
            }
            Err(e) => {
                self.check("sampled_width_Z", false, e.to_string());
                self.no_witness(name);
            }
        }
    }

    /// The LMI claim: γ (given, or 2‖c‖² exactly), each stored decision re-checked exactly
    /// against the problem the inputs define, the claim rebuilt from the checked decisions.
    fn lmi(&mut self, sec: &LmiSection, e: &RMat, c: &[Rational]) {
        self.used_lmi = true;
        let Some(text) = &self.doc.lmi else {
            self.check("lmi", false, "the LMI section is missing");
            return;
        };
        let derived = derived_gamma(c);
        let gamma = match &sec.gamma {
            GammaChoice::Given(g) => g.clone(),
            GammaChoice::Derived => derived.clone(),
        };
        let g_ok = rational_to_string(&gamma) == text.gamma;
        self.check(
            "lmi_gamma",
            g_ok,
            "γ given, or 2‖|GB|w_Δ + |GL|w_η‖² exactly",
        );
        let Some(decision) = self.decision(e, sec, &gamma, &text.decision) else {
            return;
        };
        let note = match (&sec.gamma, &text.derived) {
            (GammaChoice::Given(_), Some(dt)) => {
                let d_ok = rational_to_string(&derived) == dt.gamma;
                self.check(
                    "lmi_gamma_derived",
                    d_ok,
                    "γ_z = 2‖|GB|w_Δ + |GL|w_η‖² exactly",
                );
                let mut searched = sec.clone();
                searched.p = None;
                let Some(d) = self.decision(e, &searched, &derived, &dt.decision) else {
                    return;
                };
                Some(DerivedGammaNote {
                    gamma: derived,
                    decision: d,
                })
            }
            (GammaChoice::Derived, None) => None,
            _ => {
                self.check(
                    "lmi_gamma_derived",
                    false,
                    "derived-γ decision present iff γ given",
                );
                return;
            }
        };
        let detail = LmiDetail {
            gamma,
            decision,
            derived: note,
            not_storable: None,
        };
        self.claim(ClaimDetail::Lmi(Box::new(detail)));
    }

    /// One stored decision of (41) for `gamma`, re-checked exactly; `None` when it fails.
    fn decision(
        &mut self,
        e: &RMat,
        sec: &LmiSection,
        gamma: &Rational,
        text: &LmiDecisionText,
    ) -> Option<LmiDecision> {
        let no_witness = || LmiDecision::Inconclusive {
            reason: "no stored witness".into(),
        };
        let Ok(problem) = lmi_problem(e, sec, gamma) else {
            let ok = matches!(text, LmiDecisionText::NoWitness);
            return self
                .check("lmi_claim", ok, "no problem, no witness")
                .then(no_witness);
        };
        // δ is fixed by the inputs when δ or P is given; otherwise it was searched.
        let fixed_delta = sec.delta.is_some() || sec.p.is_some();
        match text {
            LmiDecisionText::NoWitness => Some(no_witness()),
            LmiDecisionText::Certified { claim } => {
                let same = claim.problem().ok().filter(|cp| {
                    cp.e() == problem.e()
                        && cp.gamma() == problem.gamma()
                        && cp.q() == problem.q()
                        && cp.structure() == problem.structure()
                        && (!fixed_delta || cp.delta() == problem.delta())
                        && sec.p.as_ref().is_none_or(|p| claim.p == p.to_strings())
                });
                let checked = match (same, claim.recheck()) {
                    (Some(cp), Ok(Verdict::Certified(c))) => Some(LmiDecision::Certified {
                        problem: Box::new(cp),
                        certificate: Box::new(c),
                    }),
                    _ => None,
                };
                let why = "the claim is about the inputs' (41); P ≻ 0, N ≻ 0, N − cI ≻ 0 by LDLᵀ";
                self.check("lmi_claim", checked.is_some(), why);
                checked
            }
            LmiDecisionText::Refuted { refutation } => {
                let checked = refutation
                    .recheck(&problem, sec.p.as_ref())
                    .ok()
                    .filter(|(pb, r)| {
                        let every = matches!(
                            r,
                            LmiRefutation::InfeasibleForEveryP {
                                every_delta: true,
                                ..
                            }
                        );
                        if fixed_delta {
                            pb.delta() == problem.delta()
                        } else {
                            every
                        }
                    })
                    .map(|(pb, r)| LmiDecision::Refuted {
                        problem: Box::new(pb),
                        refutation: r,
                    });
                let why = "x ≠ 0 with xᵀMx = the stored value ≤ 0 exactly, at the named δ";
                self.check("lmi_refutation", checked.is_some(), why);
                checked
            }
        }
    }

    /// The stored claims equal the regenerated ones (name, verdict, detail text), the sections
    /// are present exactly when used, the envelope width and the verdict are re-derived.
    fn finish(&mut self) {
        let stored = &self.doc.claims;
        for i in 0..self.claims.len().max(stored.len()) {
            match (self.claims.get(i).cloned(), stored.get(i)) {
                (Some((name, verdict, text)), Some(s)) => {
                    let ok = s.name == name.as_str()
                        && s.verdict == verdict.to_string()
                        && s.detail == text;
                    let why = if ok {
                        format!("{verdict}: {text}")
                    } else {
                        format!(
                            "stored {} {}: {}; regenerated {verdict}: {text}",
                            s.name, s.verdict, s.detail
                        )
                    };
                    self.check(name.as_str(), ok, why);
                }
                (Some((name, ..)), None) => {
                    self.check(name.as_str(), false, "regenerated but not stored");
                }
                (None, Some(s)) => {
                    self.check("claims", false, format!("stored {} is not a claim", s.name));
                }
                (None, None) => {}
            }
        }
        let d = self.doc;
        let sections = (d.error_hull.is_none() || self.used_hull)
            && (d.proposed_g.is_none() || self.used_g)
            && (d.witnesses.is_none() || self.metzler)
            && (d.lmi.is_none() || self.used_lmi);
        self.check(
            "sections",
            sections,
            "every stored record belongs to a checked claim",
        );
        let want = match (&self.hull_upper, &self.metzler_sigma) {
            (Some(h), Some(m)) => Some(h.iter().zip(m).map(|(a, b)| a.min(*b)).collect()),
            (h, m) => h.clone().or(m.clone()),
        };
        let env = d.envelope_sigma_upper == want.as_deref().map(decimals);
        self.check(
            "envelope_sigma_upper",
            env,
            "min(hull width, Metzler sampled width)",
        );
        let all = self
            .claims
            .iter()
            .all(|c| matches!(c.1, VerdictLabel::Certified | VerdictLabel::NotAvailable))
            && (self.hull_upper.is_some() || self.metzler);
        let want = DocumentVerdict::of(all);
        self.rep.stated = Some(d.verdict);
        self.check(
            "verdict",
            d.verdict == want,
            format!("stored {}, re-derived {want}", d.verdict),
        );
    }
}

/// A reference certificate: the body hash, the exact re-check of every claim (recomputed from
/// the stored curve and budgets and required equal), the verdict.
fn verify_reference(
    raw: &Value,
    doc: &ReferenceDocument,
) -> Result<VerifyReport, CertificateError> {
    let mut rep = VerifyReport::default();
    let body = raw
        .get("certificate")
        .ok_or_else(|| CertificateError::Malformed("missing certificate".into()))?;
    let hash_ok = input_hash(body) == doc.input_sha256;
    rep.push("input_sha256", hash_ok, "hash of the certificate body");
    match doc.certificate.recheck() {
        Ok(sum) => rep.push(
            "reference",
            true,
            format!(
                "{} constraint claims re-certified, {} refutations re-verified, {} ranges",
                sum.certified, sum.refuted, sum.ranges
            ),
        ),
        Err(e) => rep.push("reference", false, e.to_string()),
    }
    let want = DocumentVerdict::of(doc.certificate.all_certified());
    rep.stated = Some(doc.verdict);
    rep.push(
        "verdict",
        doc.verdict == want,
        format!("stored {}, re-derived {want}", doc.verdict),
    );
    Ok(rep)
}

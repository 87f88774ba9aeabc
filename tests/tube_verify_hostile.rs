//! Hostile review of `gtrack verify` on tube certificates (TUBE.json): documents edited so that
//! a claim is false or not implied by the checked argument, with both hashes recomputed, so
//! that only the re-check can refuse them. Each test names the check that must refuse the
//! edit; the few edits that are accepted are accepted because the claim stays true (said at
//! each).
//!
//! The base document is the brief's: `gtrack tube --sim 1 --start on-reference --scale
//! 19/1024` (certified); the inconclusive one is simulation 1's paper start at S = 0.

mod tube_common;
use gtrack::certificate::{
    parse_document, seal, tube_certificate, verify, Conclusion, ScenarioText,
};
use gtrack::exact::Rational;
use gtrack::sim::Scenario;
use gtrack::tube::{certify_start, ScaleSearch, Start, TubeSettings, TubeVerdict};
use serde_json::{json, Value};
use std::sync::OnceLock;
use tube_common::{
    assert_malformed, assert_rejected_by, conclusion, reference, resealed, sim_file,
};

/// The certificate of simulation 1 at `scale` with `start` and `settings`; `max` as the
/// `--max-scale` writer passes it (the certified scale; no refused scale).
fn document(
    start: Start,
    scale: Rational,
    settings: &TubeSettings,
    max: Option<&Option<Rational>>,
) -> Value {
    let search = max.map(|c| ScaleSearch {
        certified_scale: c.clone(),
        refused: None,
    });
    let s = Scenario::certified(1);
    let o = certify_start(&s, reference(), start, &scale, settings).unwrap();
    tube_certificate(
        &sim_file(1),
        s.heading_estimate_width,
        reference(),
        start,
        &o,
        search.as_ref(),
    )
    .unwrap()
}

fn s_star() -> Rational {
    Rational::from((19, 1024))
}

/// The brief's certified document (no `certified_scale`).
fn certified() -> &'static Value {
    static D: OnceLock<Value> = OnceLock::new();
    D.get_or_init(|| document(Start::OnReference, s_star(), &TubeSettings::default(), None))
}

/// The same, as `--max-scale` writes it (`certified_scale` = S*).
fn max_scale() -> &'static Value {
    static D: OnceLock<Value> = OnceLock::new();
    D.get_or_init(|| {
        document(
            Start::OnReference,
            s_star(),
            &TubeSettings::default(),
            Some(&Some(s_star())),
        )
    })
}

/// Simulation 1's paper start at S = 0: not certified (`DirectionRatio` at t = 0.003 s).
fn inconclusive() -> &'static Value {
    static D: OnceLock<Value> = OnceLock::new();
    D.get_or_init(|| {
        document(
            Start::Paper,
            Rational::new(),
            &TubeSettings::default(),
            None,
        )
    })
}

#[test]
fn the_untouched_documents_verify() {
    assert_eq!(conclusion(certified()), Conclusion::Verified);
    assert_eq!(conclusion(max_scale()), Conclusion::Verified);
    assert_eq!(
        conclusion(inconclusive()),
        Conclusion::ConsistentNotCertified
    );
    // Re-sealing alone changes nothing.
    assert_eq!(
        conclusion(&resealed(certified(), |_| ())),
        Conclusion::Verified
    );
}

/// Finding: the stated invariance margin was read but never compared with the recomputed
/// one; a certified document claiming 50 % slack (or none at all) verified.
#[test]
fn the_stated_margin_is_the_recomputed_one() {
    let m = certified()["margin"].as_f64().unwrap();
    assert!(m > 0.0);
    for value in [
        json!(0.5),
        json!(m * 2.0),
        json!(f64::from_bits(m.to_bits() + 1)),
        json!(null),
    ] {
        let bad = resealed(certified(), |d| d["margin"] = value.clone());
        assert_rejected_by(&bad, "margin");
    }
}

/// Finding: `certified_scale` was compared with S only when the document says certified; a
/// not-certified document could state that `--max-scale` certified some S, and a certified
/// one that it certified none (`null` was read as absent).
#[test]
fn certified_scale_agrees_with_the_verdict() {
    let bad = resealed(inconclusive(), |d| d["certified_scale"] = json!("19/1024"));
    assert_rejected_by(&bad, "certified_scale");
    let bad = resealed(max_scale(), |d| d["certified_scale"] = json!(null));
    assert_rejected_by(&bad, "certified_scale");
    let bad = resealed(max_scale(), |d| d["certified_scale"] = json!("1/10"));
    assert_rejected_by(&bad, "certified_scale");
    // What `--max-scale` writes when nothing is certified: null beside not_certified.
    let ok = resealed(inconclusive(), |d| d["certified_scale"] = json!(null));
    assert_eq!(conclusion(&ok), Conclusion::ConsistentNotCertified);
}

/// Finding: a not-certified document's ρ, ρ∞ and margin were not looked at; one could carry
/// a tube (ρ = 1 mm everywhere) and be reported consistent.
#[test]
fn a_not_certified_document_states_no_tube() {
    let n = Scenario::certified(1).steps() + 1;
    let bad = resealed(inconclusive(), |d| {
        d["rho"] = json!(vec![[1e-3, 1e-3]; n]);
        d["rho_ultimate"] = json!([1e-3, 1e-3]);
    });
    assert_rejected_by(&bad, "no_tube");
    let bad = resealed(inconclusive(), |d| d["rho_ultimate"] = json!([1e-3, 1e-3]));
    assert_rejected_by(&bad, "no_tube");
    let bad = resealed(inconclusive(), |d| d["margin"] = json!(1e-9));
    assert_rejected_by(&bad, "no_tube");
}

/// Finding: the failure of a not-certified document was only required to be present; its
/// inequality, time, excess and text were not re-derived, and a certified tube relabelled
/// not_certified with an invented failure was "consistent". A certified document could also
/// carry a failure.
#[test]
fn the_stated_failure_is_re_derived() {
    let f = &inconclusive()["failure"];
    assert_eq!(f["inequality"], "direction-ratio");
    let edits: [(&str, Value); 5] = [
        ("inequality", json!("speed-saturation")),
        ("t", json!(4.5)),
        ("axis", json!(1)),
        ("excess", json!("0.001")),
        (
            "text",
            json!("wheel speed v > 0 fails at t = 4.500 s by 1e-3"),
        ),
    ];
    for (field, value) in edits {
        let bad = resealed(inconclusive(), |d| d["failure"][field] = value.clone());
        assert_rejected_by(&bad, "failure");
    }
    // The certified tube relabelled as not certified, with the inconclusive one's failure.
    let bad = resealed(certified(), |d| {
        d["verdict"] = json!("not_certified");
        d["failure"] = f.clone();
        d["rho"] = json!([]);
        d["rho_ultimate"] = json!([0.0, 0.0]);
        d["margin"] = json!(null);
    });
    assert_rejected_by(&bad, "failure");
    // A failure beside a certified verdict.
    let bad = resealed(certified(), |d| d["failure"] = f.clone());
    assert_rejected_by(&bad, "failure");
    // The inconclusive witnesses cut short: the chain no longer ends in the failure.
    let bad = resealed(inconclusive(), |d| {
        let w = d["witnesses"].as_array_mut().unwrap();
        assert!(w.len() > 1, "{} witnesses", w.len());
        w.pop();
    });
    assert_rejected_by(&bad, "failure");
}

/// An argument that fails at t = 0 (simulation 1's paper start at S = 1: no initial heading)
/// has no witnesses; one added is refused by the failure check.
#[test]
fn a_failure_at_the_start_has_no_witnesses() {
    let doc = document(
        Start::Paper,
        Rational::from(1),
        &TubeSettings::default(),
        None,
    );
    assert_eq!(doc["failure"]["inequality"], "initial-heading");
    assert_eq!(doc["witnesses"].as_array().map(Vec::len), Some(0));
    assert_eq!(conclusion(&doc), Conclusion::ConsistentNotCertified);
    let w0 = certified()["witnesses"][0].clone();
    let bad = resealed(&doc, |d| d["witnesses"] = json!([w0]));
    assert_rejected_by(&bad, "failure");
}

/// Finding: fields unknown to the settings and to a witness were dropped when the document
/// was read, and the input hash is computed over the typed inputs, so an unread
/// `settings.horizon` (the input hash left as it was) or a witness's `rho` verified.
#[test]
fn unknown_nested_fields_are_refused() {
    let mut bad = certified().clone();
    bad["inputs"]["settings"]["horizon"] = json!(10.0);
    seal(&mut bad);
    assert_malformed(&bad, "horizon");
    let bad = resealed(certified(), |d| {
        d["witnesses"][7]["rho"] = json!([1e-3, 1e-3])
    });
    assert_malformed(&bad, "rho");
}

/// Finding: a key given twice in the file's text was resolved silently (serde_json keeps the
/// last): a TUBE.json showing ρ∞ = 1 mm before the true ρ∞ verified with `gtrack verify`.
/// `parse_document` (what `gtrack verify` reads with) refuses it; a written document parses
/// to itself.
#[test]
fn a_key_given_twice_is_refused() {
    let text = serde_json::to_string_pretty(certified()).unwrap();
    assert_eq!(&parse_document(&text).unwrap(), certified());
    let at = text.find("\"margin\"").unwrap();
    let twice = format!(
        "{}\"rho_ultimate\": [0.001, 0.001],\n  {}",
        &text[..at],
        &text[at..]
    );
    assert!(serde_json::from_str::<Value>(&twice).is_ok());
    let err = parse_document(&twice).unwrap_err().to_string();
    assert!(err.contains("duplicate key `rho_ultimate`"), "{err}");
    let nested = text.replacen("\"psi\":", "\"psi\": 1e308, \"psi\":", 1);
    assert!(parse_document(&nested).is_err());
}

/// Finding: top-level fields the checker does not know were ignored (sealed, but claims that
/// nothing re-checks, e.g. a `rho_max`).
#[test]
fn unknown_top_level_fields_are_refused() {
    let bad = resealed(certified(), |d| d["rho_max"] = json!([1e-3, 1e-3]));
    assert_malformed(&bad, "rho_max");
}

/// ρ, ρ∞ and the grid are bound to the witnesses: axes swapped, a grid time dropped or added,
/// witnesses dropped or added (the horizon is the scenario's, not the file's).
#[test]
fn rho_and_the_grid_are_bound_to_the_witnesses() {
    let swap = |v: &mut Value| {
        let a = v.as_array_mut().unwrap();
        a.swap(0, 1);
    };
    let bad = resealed(certified(), |d| swap(&mut d["rho"][3000]));
    assert_rejected_by(&bad, "rho");
    let bad = resealed(certified(), |d| swap(&mut d["rho_ultimate"]));
    assert_rejected_by(&bad, "rho_ultimate");
    let bad = resealed(certified(), |d| {
        d["rho"].as_array_mut().unwrap().pop();
    });
    assert_rejected_by(&bad, "rho");
    let bad = resealed(certified(), |d| {
        let r = d["rho"].as_array_mut().unwrap();
        r.push(r[r.len() - 1].clone());
    });
    assert_rejected_by(&bad, "rho");
    for edit in [
        |w: &mut Vec<Value>| {
            w.pop();
        },
        |w: &mut Vec<Value>| w.push(w[w.len() - 1].clone()),
        |w: &mut Vec<Value>| w.clear(),
    ] {
        let bad = resealed(certified(), |d| {
            edit(d["witnesses"].as_array_mut().unwrap());
            d["rho"].as_array_mut().unwrap().truncate(0);
        });
        assert_malformed(&bad, "grid times");
    }
}

/// S as written: the value is what is checked (a non-reduced fraction or a decimal of the same
/// number is the same claim); a negative S or another S is refused.
#[test]
fn the_scale_is_checked_by_value_and_sign() {
    for text in ["38/2048", "0.0185546875"] {
        let ok = resealed(certified(), |d| {
            d["inputs"]["scale"] = json!(text);
            d["scale"] = json!(text);
        });
        assert_eq!(conclusion(&ok), Conclusion::Verified, "{text}");
    }
    let bad = resealed(certified(), |d| d["scale"] = json!("38/2048"));
    assert_rejected_by(&bad, "scale");
    let bad = resealed(certified(), |d| {
        d["inputs"]["scale"] = json!("-19/1024");
        d["scale"] = json!("-19/1024");
    });
    assert_malformed(&bad, "negative scale");
    let bad = resealed(certified(), |d| {
        d["inputs"]["scale"] = json!("20/1024");
        d["scale"] = json!("20/1024");
    });
    assert_rejected_by(&bad, "invariance");
}

/// One simulation's certificate presented as the other's, the start swapped, and the heading
/// switch moved: each is re-run on the edited input and refused.
#[test]
fn simulation_start_and_switch_swaps_are_refused() {
    let sim2_text = json!(ScenarioText::of(&sim_file(2)));
    let bad = resealed(certified(), |d| d["inputs"]["scenario"] = sim2_text.clone());
    assert_rejected_by(&bad, "initial_heading_width");
    assert_rejected_by(&bad, "invariance");
    let bad = resealed(certified(), |d| {
        d["inputs"]["scenario"]["toml"] = json!("name = \"not a scenario\"")
    });
    assert_malformed(&bad, "sim1.toml");
    let bad = resealed(certified(), |d| d["inputs"]["start"] = json!("paper"));
    assert_rejected_by(&bad, "invariance");
    // Another switch than the text's is another loop than the text's (third review,
    // tests/tube_scenario_hostile.rs): refused at the door.
    for w in [0.05, 0.0] {
        let bad = resealed(certified(), |d| {
            d["inputs"]["heading_estimate_width"] = json!(w)
        });
        assert_malformed(&bad, "heading_switch");
    }
    // A negative switch is no loop at all: refused at the door.
    let bad = resealed(certified(), |d| {
        d["inputs"]["heading_estimate_width"] = json!(-1.0)
    });
    assert_malformed(&bad, "heading switch -1");
    // Simulation 2's certificate (at its S*, 43/4096) presented as simulation 1's.
    let s2 = {
        let s = Scenario::certified(2);
        let q = Rational::from((43, 4096));
        let o = certify_start(
            &s,
            reference(),
            Start::OnReference,
            &q,
            &TubeSettings::default(),
        )
        .unwrap();
        let w = s.heading_estimate_width;
        tube_certificate(&sim_file(2), w, reference(), Start::OnReference, &o, None).unwrap()
    };
    assert_eq!(conclusion(&s2), Conclusion::Verified);
    // Its tube passes simulation 1's invariance check (simulation 1 at this smaller S is
    // inside it: a true, looser tube), but the stated A_0 and margin are simulation 2's.
    let sim1_text = json!(ScenarioText::of(&sim_file(1)));
    let bad = resealed(&s2, |d| d["inputs"]["scenario"] = sim1_text.clone());
    assert_rejected_by(&bad, "initial_heading_width");
    assert_rejected_by(&bad, "margin");
    // The paper start's failure presented as the on-reference start's (which certifies at
    // S = 0): the witnesses no longer end in a failure.
    let bad = resealed(inconclusive(), |d| {
        d["inputs"]["start"] = json!("on-reference")
    });
    assert_rejected_by(&bad, "failure");
    // The axes swapped in every witness, in ρ and in ρ∞ (x and y track different references).
    let bad = resealed(certified(), |d| {
        for w in d["witnesses"].as_array_mut().unwrap() {
            for field in ["e", "eps", "kq"] {
                w[field].as_array_mut().unwrap().swap(0, 1);
            }
        }
        for r in d["rho"].as_array_mut().unwrap() {
            r.as_array_mut().unwrap().swap(0, 1);
        }
        d["rho_ultimate"].as_array_mut().unwrap().swap(0, 1);
    });
    assert_rejected_by(&bad, "invariance");
    // A switch so wide that the loop always takes the centre: the same witnesses would prove
    // the claim for that loop, but it is not the loop of the text (switch 0.5): refused.
    let bad = resealed(certified(), |d| {
        d["inputs"]["heading_estimate_width"] = json!(1e308)
    });
    assert_malformed(&bad, "heading_switch");
}

/// An edited input, re-sealed, is the one the argument is re-run on: a larger (documented
/// as conservative) allowance or another reference refuses the old witnesses; a reference
/// that does not span [0, horizon] is refused outright.
#[test]
fn edited_inputs_are_the_ones_re_checked() {
    for (field, value) in [
        ("estimator_rounding", json!(1e-6)),
        ("command_rounding", json!(0.4999)),
        ("centre_rounding", json!(1e300)),
        ("speed_rounding", json!(1e-3)),
        ("clamp_nominal", json!(0.0)),
        ("clamp_nominal", json!(1.0)),
    ] {
        let bad = resealed(certified(), |d| {
            d["inputs"]["settings"][field] = value.clone()
        });
        assert_rejected_by(&bad, "invariance");
    }
    let bad = resealed(certified(), |d| {
        let x = d["inputs"]["reference"]["x"].as_array_mut().unwrap();
        x[3] = x[4].clone();
    });
    assert_rejected_by(&bad, "invariance");
    let bad = resealed(certified(), |d| d["inputs"]["reference"]["tf"] = json!("4"));
    assert_malformed(&bad, "span");
    let bad = resealed(certified(), |d| {
        d["inputs"]["reference"]["t0"] = json!("1/10")
    });
    assert_malformed(&bad, "");
}

/// λ₀ at the ends of [0, 1] is sound (§2: m_λ = 1 bounds |λ − λ₀|): tubes certified with it
/// verify (at S = 1/1000, where both certify).
#[test]
fn clamp_nominal_edges_certify_and_verify() {
    for l0 in [0.0, 1.0] {
        let settings = TubeSettings {
            clamp_nominal: l0,
            ..TubeSettings::default()
        };
        let doc = document(
            Start::OnReference,
            Rational::from((1, 1000)),
            &settings,
            None,
        );
        assert_eq!(doc["verdict"], "certified", "λ₀ = {l0}");
        assert_eq!(conclusion(&doc), Conclusion::Verified, "λ₀ = {l0}");
    }
}

/// The inflation builds the candidate and is not part of the argument: any finite
/// nonnegative value states nothing that the checker must re-derive (the margin is bound to
/// the witnesses instead). Accepted, documented in proofs/tube.md §7.
#[test]
fn the_inflation_is_not_a_claim() {
    let ok = resealed(certified(), |d| {
        d["inputs"]["settings"]["inflation"] = json!(1e300)
    });
    assert_eq!(conclusion(&ok), Conclusion::Verified);
}

/// ρ∞'s window is an input: moved to [4.5 s, 5 s] with ρ∞ recomputed the document verifies,
/// and the check's detail names the window (ρ∞ is the maximum over it, not over t ≥ 2 s).
#[test]
fn the_ultimate_window_is_named() {
    let d0 = certified();
    let n = d0["rho"].as_array().unwrap().len();
    let late: [f64; 2] = std::array::from_fn(|i| {
        (4500..n)
            .map(|k| d0["rho"][k][i].as_f64().unwrap())
            .fold(0.0, f64::max)
    });
    let doc = resealed(d0, |d| {
        d["inputs"]["settings"]["ultimate_from"] = json!(4.5);
        d["rho_ultimate"] = json!(late);
    });
    let rep = verify(&doc).unwrap();
    assert_eq!(rep.conclusion(), Conclusion::Verified);
    let c = rep
        .checks
        .iter()
        .find(|c| c.name == "rho_ultimate")
        .unwrap();
    assert!(c.detail.contains("t ≥ 4.5 s"), "{}", c.detail);
    // (ρ grows toward the end of the run here, so ρ∞ is the same over [2 s, 5 s].) A ρ∞
    // below the window's maximum is refused.
    let bad = resealed(d0, |d| {
        d["inputs"]["settings"]["ultimate_from"] = json!(4.5);
        d["rho_ultimate"] = json!([late[0] * 0.5, late[1]]);
    });
    assert_rejected_by(&bad, "rho_ultimate");
}

/// Huge, negative and out-of-order witness values: refused by the invariance check, except a
/// filter bound ψ̄ = 10³⁰⁸ after t = 0, which is true (|ψ| ≤ π) and unused while A < W.
#[test]
fn extreme_witness_values() {
    let edits: [(usize, &str, Value); 8] = [
        (100, "theta_width", json!(1e308)),
        (100, "v_width", json!(1e308)),
        (100, "theta_hat", json!(1e308)),
        (0, "v_width", json!(-1.0)),
        (0, "theta_width", json!(-1.0)),
        (0, "v", json!([2.0, 1.0])),
        (100, "v", json!([1.4, 1e308])),
        (100, "e", json!([[-1.0, 0.1], [0.1, 0.1]])),
    ];
    for (k, field, value) in edits {
        let bad = resealed(certified(), |d| d["witnesses"][k][field] = value.clone());
        assert_rejected_by(&bad, "invariance");
    }
    let ok = resealed(certified(), |d| {
        for w in d["witnesses"].as_array_mut().unwrap().iter_mut().skip(1) {
            w["psi"] = json!(1e308);
        }
    });
    assert_eq!(conclusion(&ok), Conclusion::Verified);
}

/// The scenario is pinned as text and the checker reads that text, not the build's built-in
/// simulation: a comment added to it changes no number and the re-sealed tube still
/// verifies; larger slip bounds in the text make the same witnesses fail the invariance
/// check, and an invalid bound is a malformed document naming the key.
#[test]
fn the_pinned_scenario_text_is_what_is_checked() {
    let text = certified()["inputs"]["scenario"]["toml"]
        .as_str()
        .unwrap()
        .to_owned();
    let gamma = r#"gamma = ["0.4", "0.4", "0.4", "0.5", "0.5", "0.5"]"#;
    assert!(text.contains(gamma), "simulation 1's slip bounds");
    let commented = format!("{text}\n# a reviewer's comment: no number changes\n");
    let ok = resealed(certified(), |d| {
        d["inputs"]["scenario"]["toml"] = json!(commented.clone())
    });
    assert_ne!(ok["input_sha256"], certified()["input_sha256"]);
    assert_eq!(conclusion(&ok), Conclusion::Verified);
    let wider = text.replace(
        gamma,
        r#"gamma = ["0.8", "0.8", "0.8", "1.0", "1.0", "1.0"]"#,
    );
    let bad = resealed(certified(), |d| {
        d["inputs"]["scenario"]["toml"] = json!(wider.clone())
    });
    assert_rejected_by(&bad, "invariance");
    let invalid = text.replace(
        gamma,
        r#"gamma = ["1.5", "0.4", "0.4", "0.5", "0.5", "0.5"]"#,
    );
    let bad = resealed(certified(), |d| {
        d["inputs"]["scenario"]["toml"] = json!(invalid.clone())
    });
    assert_malformed(&bad, "gamma");
}

/// `--max-scale` states the smallest scale it tried that did not certify (77/4096 for
/// simulation 1, one step of 2⁻¹² above S* = 76/4096) and the failure there; the checker re-runs
/// the argument at that scale. The true statement verifies; a refused scale that is not above
/// S, one at which the argument certifies, and an edited failure are refused.
#[test]
fn the_refused_scale_is_re_derived() {
    let s = Scenario::certified(1);
    let set = TubeSettings::default();
    let above = Rational::from((77, 4096));
    let o = certify_start(&s, reference(), Start::OnReference, &above, &set).unwrap();
    let TubeVerdict::Inconclusive { failure } = o.verdict else {
        panic!("77/4096 certified: S* moved, update the test");
    };
    let search = ScaleSearch {
        certified_scale: Some(s_star()),
        refused: Some((above, failure)),
    };
    let star = certify_start(&s, reference(), Start::OnReference, &s_star(), &set).unwrap();
    let w = s.heading_estimate_width;
    let doc = tube_certificate(
        &sim_file(1),
        w,
        reference(),
        Start::OnReference,
        &star,
        Some(&search),
    )
    .unwrap();
    assert_eq!(doc["refused_scale"]["scale"], "77/4096");
    assert_eq!(conclusion(&doc), Conclusion::Verified);
    for not_above in ["19/1024", "1/100"] {
        let bad = resealed(&doc, |d| d["refused_scale"]["scale"] = json!(not_above));
        assert_rejected_by(&bad, "refused_scale");
    }
    // 1/100 is below S* (a refused scale must be above it); 39/2048 = 78/4096 fails too, but
    // not with the stated failure (another excess).
    let bad = resealed(&doc, |d| d["refused_scale"]["scale"] = json!("39/2048"));
    assert_rejected_by(&bad, "refused_scale");
    let bad = resealed(&doc, |d| {
        d["refused_scale"]["failure"]["excess"] = json!("0.5")
    });
    assert_rejected_by(&bad, "refused_scale");
    // A refused scale at which the argument certifies: simulation 1 at 1/1000 stated as
    // refused beside a tube at 1/2000.
    let low = certify_start(
        &s,
        reference(),
        Start::OnReference,
        &Rational::from((1, 2000)),
        &set,
    )
    .unwrap();
    let mut lie = search.clone();
    lie.certified_scale = Some(Rational::from((1, 2000)));
    lie.refused.as_mut().unwrap().0 = Rational::from((1, 1000));
    let doc = tube_certificate(
        &sim_file(1),
        w,
        reference(),
        Start::OnReference,
        &low,
        Some(&lie),
    )
    .unwrap();
    assert_rejected_by(&doc, "refused_scale");
}

/// Finding (with the pinned scenario): the argument assumes the speed is known (A1, v(0) =
/// x0[2]); only the certifier refused a scenario without it. A pinned text with
/// `speed_known = false` (the loop then starts its speed enclosure from `speed_range`, and
/// its v̂ is not the true speed) was accepted by the checker with the same witnesses. The map
/// itself now refuses it, so the checker reports a malformed document.
#[test]
fn a_pinned_scenario_without_a_known_speed_is_refused() {
    let text = certified()["inputs"]["scenario"]["toml"]
        .as_str()
        .unwrap()
        .to_owned();
    let known = "speed_known = true";
    assert!(text.contains(known));
    let unknown = text.replace(known, "speed_known = false");
    let bad = resealed(certified(), |d| {
        d["inputs"]["scenario"]["toml"] = json!(unknown.clone())
    });
    assert_malformed(&bad, "the speed must be known");
}

/// A TUBE.json of the format before the scenario was pinned (`inputs.simulation`, no
/// `inputs.scenario`) is malformed with a message that says how to get a current one; it is
/// never re-checked against the build's built-in simulation.
#[test]
fn a_certificate_from_before_the_pinned_scenario_is_refused_with_advice() {
    let old = resealed(certified(), |d| {
        let inputs = d["inputs"].as_object_mut().unwrap();
        inputs.remove("scenario");
        inputs.insert("simulation".into(), json!(1));
    });
    assert_malformed(&old, "re-create it with `gtrack tube`");
}

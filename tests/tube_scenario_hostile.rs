//! Third hostile review of TUBE.json: the pinned scenario text (`inputs.scenario.toml`), which
//! the author controls key by key. Each finding's test builds a document whose text (or
//! reference, or switch) describes another loop than the one the argument was run on, with
//! both hashes recomputed, and requires `gtrack verify` (or the certifier) to refuse it; each
//! failed before its fix. The attacks the checker already refused, and the edits it accepts
//! because the claim stays true for the loop the text describes, are tested after them
//! (`proofs/tube.md` §7, "Third review: the pinned scenario").
//!
//! The base document is simulation 1's text started on the reference at S* = 19/1024 (as in
//! tests/tube_verify_hostile.rs).

mod tube_common;
use gtrack::certificate::{tube_certificate, verify, Conclusion};
use gtrack::exact::Rational;
use gtrack::reference::{design, DesignOptions};
use gtrack::sim::ScenarioFile;
use gtrack::tube::{certify_start, tube_base, Start, TubeError, TubeSettings, TubeVerdict};
use serde_json::{json, Value};
use std::path::Path;
use std::sync::OnceLock;
use tube_common::{
    assert_malformed, assert_rejected_by, conclusion, reference, resealed, sim_file,
};

/// The certificate of `file`'s text started as `start` at `scale`, with the file's own heading
/// switch (what `gtrack tube --scenario FILE` writes).
fn document(file: &ScenarioFile, start: Start, scale: Rational) -> Result<Value, TubeError> {
    let w = file.scenario(gtrack::sim::Mode::Certified, None).unwrap();
    let s = tube_base(file, w.heading_estimate_width)?;
    let o = certify_start(&s, reference(), start, &scale, &TubeSettings::default())?;
    tube_certificate(file, w.heading_estimate_width, reference(), start, &o, None)
}

/// Simulation 1 on the reference at S* (certified).
fn certified() -> &'static Value {
    static D: OnceLock<Value> = OnceLock::new();
    D.get_or_init(|| {
        document(&sim_file(1), Start::OnReference, Rational::from((19, 1024))).unwrap()
    })
}

/// The pinned text of [`certified`].
fn text() -> &'static str {
    certified()["inputs"]["scenario"]["toml"].as_str().unwrap()
}

/// `text()` with `from` (which must occur) replaced by `to`.
fn edited(from: &str, to: &str) -> String {
    assert!(text().contains(from), "simulation 1's text has {from}");
    text().replace(from, to)
}

/// [`certified`] with its text replaced by `toml`, both hashes recomputed.
fn with_text(toml: &str) -> Value {
    resealed(certified(), |d| {
        d["inputs"]["scenario"]["toml"] = json!(toml)
    })
}

/// A scenario file of `toml` (named as the shipped one).
fn file_of(toml: &str) -> ScenarioFile {
    ScenarioFile::from_toml(toml, Path::new("examples/scenarios/sim1.toml")).unwrap()
}

#[test]
fn the_untouched_document_verifies() {
    let rep = verify(certified()).unwrap();
    assert_eq!(rep.conclusion(), Conclusion::Verified, "{:?}", rep.failed());
    assert!(rep.checks.iter().any(|c| c.name == "reference"));
}

/// Finding 1: the tube's σ_d is `inputs.reference`, and nothing tied it to the text's
/// `[reference]` problem. A text whose reference ends at (4, 8) instead of (4, 7) (or starts
/// with another velocity, or is of another degree) verified with the old witnesses, although
/// the loop that text describes tracks another curve: its σ is near that curve, not within ρ
/// of the certificate's σ_d (at t = 5 s the two ends are 1 m apart, ρ ≈ 0.18 m). Now the
/// checker's `reference` check requires the inputs' curve to have the text's degree,
/// interval, and end values and slopes, exactly.
#[test]
fn the_reference_is_the_one_of_the_text() {
    let end = r#"end = { position = ["4", "7"], velocity = ["1", "1"] }"#;
    let start = r#"start = { position = ["0", "0"], velocity = ["1", "1"] }"#;
    for toml in [
        edited(
            end,
            r#"end = { position = ["4", "8"], velocity = ["1", "1"] }"#,
        ),
        edited(
            end,
            r#"end = { position = ["4", "7"], velocity = ["1", "0"] }"#,
        ),
        edited(
            start,
            r#"start = { position = ["0", "0"], velocity = ["1", "2"] }"#,
        ),
        edited("degree = 11", "degree = 12"),
        edited("tf = \"5\"", "tf = \"6\""),
    ] {
        assert_rejected_by(&with_text(&toml), "reference");
    }
    // The claim was false for every admissible run of the loop the first text describes: it
    // tracks R₂, the design of its problem, whose own tube at S* certifies |y(5) − y_d,R₂(5)|
    // ≤ ρ₂ ≈ 0.196 m, and y_d,R₂(5) − y_d,R₁(5) = 1 m exactly (the text's end conditions), so
    // |y(5) − y_d,R₁(5)| ≥ 1 − ρ₂ > ρ_y(5) ≈ 0.184 m, the bound the document stated.
    let moved = file_of(&edited(
        end,
        r#"end = { position = ["4", "8"], velocity = ["1", "1"] }"#,
    ));
    let r2 = design(moved.reference_spec(), &DesignOptions::default())
        .unwrap()
        .reference;
    let (y1, y2) = (reference().position().1.last(), r2.position().1.last());
    assert_eq!((y1.to_f64(), y2.to_f64()), (7.0, 8.0));
    let s2 = tube_base(&moved, 0.5).unwrap();
    let q = Rational::from((19, 1024));
    let o = certify_start(&s2, &r2, Start::OnReference, &q, &TubeSettings::default()).unwrap();
    let TubeVerdict::Certified { rho: rho2, .. } = o.verdict else {
        panic!("the moved reference's own tube at S* did not certify")
    };
    let n = rho2.len() - 1;
    let stated = certified()["rho"][n][1].as_f64().unwrap();
    assert!(1.0 - rho2[n][1] > stated, "{} vs {stated}", rho2[n][1]);
    // A comment in the reference section changes no number.
    let ok = with_text(&edited(end, &format!("{end} # the paper's (64)")));
    assert_eq!(conclusion(&ok), Conclusion::Verified);
}

/// Finding 2: the heading switch W was an input apart from the text (`tube_base` replaced the
/// text's `controller.heading_switch` by it), so a verified tube could be about a switch the
/// loop of the text never runs: `gtrack tube --sim 1 --heading-width 0.05` certified and
/// verified while `gtrack simulate --sim 1` runs 0.5, and a text with `heading_switch = "0"`
/// (the loop always takes the heading filter's θ̂) verified with W = 0.5 in the inputs,
/// whose argument proves the centre is taken and leaves the filter unbounded (ψ̄ = π)
/// there. Now W must be the text's switch, bit for bit, for the certifier and the checker.
#[test]
fn the_heading_switch_is_the_one_of_the_text() {
    let err = tube_base(&sim_file(1), 0.05).unwrap_err();
    assert!(err.to_string().contains("heading_switch"), "{err}");
    let always_filter = edited("heading_switch = \"0.5\"", "heading_switch = \"0\"      ");
    assert_malformed(&with_text(&always_filter), "heading_switch");
    for w in [0.05, 0.0, 1e308] {
        let bad = resealed(certified(), |d| {
            d["inputs"]["heading_estimate_width"] = json!(w)
        });
        assert_malformed(&bad, "heading_switch");
    }
    // A text that states its switch is certified with it.
    let narrow = file_of(&edited(
        "heading_switch = \"0.5\"",
        "heading_switch = \"0.05\"",
    ));
    assert!(tube_base(&narrow, 0.05).is_ok());
}

/// Finding 3: the grid is t_k = k·h for k ≤ N = round(horizon/h) (the loop's count), and
/// nothing required t_N ≤ horizon. With h = 3/1999, N = 3332 and t_N = 5.0005 s, past the
/// horizon and the reference's t_f = 5 s: the last period's jerk bound J̄ (a hull over
/// [0, t_f]) bounds nothing there (A5), and the loop measures its last error against the
/// reference clamped to the horizon. Such a tube certified and verified; now the map
/// refuses the grid.
#[test]
fn the_grid_does_not_pass_the_horizon() {
    let q = Rational::from((1, 1000));
    let past = edited("sample_period = \"1/1000\"", "sample_period = \"3/1999\"");
    let err = document(&file_of(&past), Start::OnReference, q.clone()).unwrap_err();
    assert!(err.to_string().contains("past the horizon"), "{err}");
    assert_malformed(&with_text(&past), "past the horizon");
    // A period that ends the grid below the horizon (3/2000: t_N = 4.9995 s) or divides it
    // (1/999) is the loop's grid, and the argument runs.
    for h in ["3/2000", "1/999"] {
        let ok = edited(
            "sample_period = \"1/1000\"",
            &format!("sample_period = \"{h}\""),
        );
        let doc = document(&file_of(&ok), Start::OnReference, q.clone()).unwrap();
        assert_eq!(doc["verdict"], "certified", "h = {h}");
        assert_eq!(conclusion(&doc), Conclusion::Verified, "h = {h}");
    }
}

/// Already refused: a text whose reference is not defined on [0, horizon] (t₀ ≠ 0, t_f below
/// the horizon) is refused by the scenario parser, so the document is malformed; a text whose
/// horizon passes the inputs' reference (horizon = t_f = 6 s, the reference ends at 5 s) is
/// refused by the map ("must span"), whatever the `reference` check says.
#[test]
fn a_reference_not_spanning_the_horizon_is_refused() {
    assert_malformed(
        &with_text(&edited("t0 = \"0\"", "t0 = \"1\"")),
        "reference.t0",
    );
    assert_malformed(
        &with_text(&edited("tf = \"5\"", "tf = \"4\"")),
        "reference.tf",
    );
    let longer = edited("tf = \"5\"", "tf = \"6\"").replace("horizon = \"5\"", "horizon = \"6\"");
    assert_malformed(&with_text(&longer), "span");
}

/// Already refused: bounds the argument was not run with. Each enters the map (the Δ bound,
/// the speed and heading enclosures, A_0), so the old witnesses fail the re-check: γ₁ close to
/// 1, a larger (asymmetric) disturbance box, doubled noise, and huge bounds.
#[test]
fn other_bounds_in_the_text_are_re_checked() {
    let gamma = r#"gamma = ["0.4", "0.4", "0.4", "0.5", "0.5", "0.5"]"#;
    let d = r#"upper = ["0.3", "0.3", "0.25", "0.3", "0.3", "0.25"]"#;
    let noise = r#"noise = { lower = ["-0.1", "-0.2"], upper = ["0.1", "0.2"] }"#;
    for toml in [
        edited(
            gamma,
            r#"gamma = ["0.999", "0.4", "0.4", "0.5", "0.5", "0.5"]"#,
        ),
        edited(d, r#"upper = ["0.9", "0.3", "0.75", "0.3", "0.9", "0.25"]"#),
        edited(
            noise,
            r#"noise = { lower = ["-0.2", "-0.4"], upper = ["0.2", "0.4"] }"#,
        ),
        edited(
            gamma,
            r#"gamma = ["0.4", "1e6", "1e6", "1e6", "1e6", "0.5"]"#,
        ),
    ] {
        let rep = verify(&with_text(&toml)).unwrap();
        assert_eq!(rep.conclusion(), Conclusion::Rejected, "{toml}");
        assert!(rep.failed().contains(&"invariance"), "{:?}", rep.failed());
    }
}

/// Already refused: the loop's gains. Other controller or estimator gains change the exact
/// joint matrix, another heading-filter gain the bound of |θ̂_f| (carried for A4 even where
/// the filter is unused), another sample period the grid, and the old witnesses
/// fail the invariance check (or no longer match the grid); a zero-width or shifted σ(0) box
/// with the on-reference start is replaced by S × its half-widths about σ_d(0), so only its
/// widths matter, and wider ones fail.
#[test]
fn other_loop_keys_in_the_text_are_re_checked() {
    let k = r#"x = { k1 = "25", k2 = "10" }"#;
    let rejected = [
        edited(k, r#"x = { k1 = "16", k2 = "8" }"#),
        edited(
            r#"estimator_l = ["18", "80"]"#,
            r#"estimator_l = ["30", "225"]"#,
        ),
        edited(r#"heading_gain = "2""#, r#"heading_gain = "1e9""#),
        edited(
            r#"x = { lower = ["-2", "0.2"], upper = ["4", "4.2"] }"#,
            r#"x = { lower = ["-4", "0.2"], upper = ["4", "8.2"] }"#,
        ),
    ];
    for toml in rejected {
        let rep = verify(&with_text(&toml)).unwrap();
        assert_eq!(rep.conclusion(), Conclusion::Rejected, "{toml}");
    }
    let shorter = edited("sample_period = \"1/1000\"", "sample_period = \"1/500\"");
    assert_malformed(&with_text(&shorter), "grid times");
    // The paper's gains (with G) as `observer.default`: the loop's certified envelope is then
    // the hull ∩ the Metzler envelope, whose initial velocity box is another, and the loop's
    // own start (which the checker calls, as `LoopState::new` does) gives another Θ_0: the
    // stated A_0 is not the recomputed one.
    let paper = edited(r#"default = "optimized""#, r#"default = "paper""#);
    assert_rejected_by(&with_text(&paper), "initial_heading_width");
}

/// Accepted, because the claim stays true for the loop the text describes: keys that do not
/// touch the trajectory of the loop the theorem is about (the wheel geometry, reported only;
/// the truth's RK4 sub-steps, a simulation detail of the true plant; `speed_range`, unused when
/// the speed is known; the name), and a σ(0) box shifted away from the reference with the
/// on-reference start (only its half-widths are used).
#[test]
fn keys_outside_the_argument_leave_a_true_claim() {
    let accepted = [
        edited(r#"wheel_radius = "0.1""#, r#"wheel_radius = "7""#),
        edited("substeps = 10 ", "substeps = 1  "),
        edited(
            r#"speed_range = ["0", "100"]"#,
            r#"speed_range = ["3", "4"]"#,
        ),
        edited(r#"name = "simulation 1""#, r#"name = "another""#),
        edited(
            r#"x = { lower = ["-2", "0.2"], upper = ["4", "4.2"] }"#,
            r#"x = { lower = ["8", "10.2"], upper = ["14", "14.2"] }"#,
        ),
    ];
    for toml in accepted {
        let rep = verify(&with_text(&toml)).unwrap();
        assert_eq!(
            rep.conclusion(),
            Conclusion::Verified,
            "{:?}: {toml}",
            rep.failed()
        );
    }
}

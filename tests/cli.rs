//! The command line: exit codes 0 / 1 / 2 / 3 and the files it writes.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

mod common;
use common::gtrack;

const SPEC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/specs/paper-x.toml");

#[test]
fn certify_verify_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let cert = dir.path().join("x.cert.json");
    let (code, out, _) = gtrack(&["certify", SPEC, "--out", cert.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("verdict: certified"));
    let (code, out, _) = gtrack(&["verify", cert.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}");
    // Tamper with one witness number: exit 1.
    let text = std::fs::read_to_string(&cert)
        .unwrap()
        .replacen("\"-15\"", "\"-16\"", 1);
    std::fs::write(&cert, text).unwrap();
    let (code, out, _) = gtrack(&["verify", cert.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("REJECTED"));
}

#[test]
fn bad_input_is_exit_2_with_file_key_value() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let text = std::fs::read_to_string(SPEC)
        .unwrap()
        .replace(r#"upper = ["0.1"]"#, r#"upper = ["-0.3"]"#);
    std::fs::write(&bad, text).unwrap();
    let (code, _, err) = gtrack(&["certify", bad.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("bad.toml") && err.contains("bounds.noise.lower[0]") && err.contains("-0.1"),
        "{err}"
    );
    let (code, _, err) = gtrack(&["certify", "/nonexistent/spec.toml"]);
    assert_eq!(code, 2, "{err}");
    let garbage = dir.path().join("g.json");
    std::fs::write(&garbage, "{ not json").unwrap();
    assert_eq!(gtrack(&["verify", garbage.to_str().unwrap()]).0, 2);
}

#[test]
fn not_certified_is_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("unstable.toml");
    let text = std::fs::read_to_string(SPEC)
        .unwrap()
        .replace(r#"L = [["25"], ["150"]]"#, r#"L = [["-1"], ["1"]]"#);
    std::fs::write(&spec, text).unwrap();
    let (code, out, _) = gtrack(&["certify", spec.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("A_minus_LC_hurwitz") && out.contains("NOT certified"));
}

#[test]
fn design_optimize_beats_the_paper_gains_and_its_output_certifies() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("opt.toml");
    let cert = dir.path().join("opt.json");
    let (code, out, err) = gtrack(&[
        "design",
        SPEC,
        "--optimize",
        "--out-spec",
        spec.to_str().unwrap(),
        "--out",
        cert.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    // Progress when stderr is not a terminal (the optimizer reports no steps: a heartbeat).
    assert!(err.contains("design --optimize: "), "{err}");
    assert!(Path::new(&spec).exists() && Path::new(&cert).exists());
    assert_eq!(gtrack(&["certify", spec.to_str().unwrap()]).0, 0);
    assert_eq!(gtrack(&["verify", cert.to_str().unwrap()]).0, 0);
}

#[test]
fn lmi_with_derived_gamma_is_refuted_and_verifies_as_such() {
    let spec = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/specs/paper-x-derived-gamma.toml"
    );
    let dir = tempfile::tempdir().unwrap();
    let cert = dir.path().join("d.json");
    let (code, out, _) = gtrack(&["certify", spec, "--out", cert.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("✗ lmi") && out.contains("every P"), "{out}");
    // The not-certified document is consistent (re-derived without the solver) but not certified.
    let (code, out, _) = gtrack(&["verify", cert.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    assert!(
        out.contains("consistent, but the certificate itself is not_certified"),
        "{out}"
    );
}

#[test]
fn paper_lmi_scaled_p_is_not_certified() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("p200.toml");
    let text = std::fs::read_to_string(SPEC)
        .unwrap()
        .replace("\"0.1650\"", "\"33\"")
        .replace("\"0.1076\"", "\"21.52\"");
    std::fs::write(&spec, text).unwrap();
    let (code, out, _) = gtrack(&["certify", spec.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("✗ lmi"), "{out}");
}

#[test]
fn falsify_finds_the_e2_escape_and_merges_shards() {
    let dir = tempfile::tempdir().unwrap();
    let r = dir.path().join("paper.json");
    let (code, out, err) = gtrack(&[
        "falsify",
        "--spec",
        SPEC,
        "--mode",
        "paper",
        "--runs",
        "60",
        "--out",
        r.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{out}{err}");
    // The summary splits the escapes into σ and θ/v (LTI: σ only).
    let res: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&r).unwrap()).unwrap();
    let escapes = res["escapes"].as_u64().unwrap();
    assert!(escapes > 0);
    assert!(
        out.contains(&format!("escapes {escapes} (σ {escapes}, θ/v 0)")),
        "{out}"
    );
    let (a, b, m) = (
        dir.path().join("a.json"),
        dir.path().join("b.json"),
        dir.path().join("m.json"),
    );
    for (i, p) in [(0, &a), (1, &b)] {
        let shard = format!("{i}/2");
        let (code, out, err) = gtrack(&[
            "falsify",
            "--spec",
            SPEC,
            "--runs",
            "40",
            "--shard",
            &shard,
            "--out",
            p.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{out}{err}");
    }
    let (code, out, _) = gtrack(&[
        "falsify",
        "--merge",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        m.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("runs 40"), "{out}");
    // Merging a shard with itself is refused as bad input.
    assert_eq!(
        gtrack(&[
            "falsify",
            "--merge",
            a.to_str().unwrap(),
            a.to_str().unwrap()
        ])
        .0,
        2
    );
}

#[test]
fn simulate_replays_a_falsifier_witness_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let r = dir.path().join("r.json");
    let (code, out, err) = gtrack(&[
        "falsify",
        "--sim",
        "1",
        "--mode",
        "paper",
        "--runs",
        "4",
        "--out",
        r.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{out}{err}");
    let res: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&r).unwrap()).unwrap();
    let w = dir.path().join("w.json");
    std::fs::write(&w, res["worst"].to_string()).unwrap();
    let (code, out, err) = gtrack(&[
        "simulate",
        "--replay",
        w.to_str().unwrap(),
        "--out",
        dir.path().join("rep").to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{out}{err}");
    let (json, rest) = out.split_once("\nreproduced: ").unwrap();
    let sum: serde_json::Value = serde_json::from_str(json).unwrap();
    assert_eq!(sum["min_margin"].as_f64(), res["worst"]["margin"].as_f64());
    assert!(rest.starts_with("true\n"), "{out}");
    assert!(dir.path().join("rep/xy.png").exists());
}

/// Runs `gtrack falsify` on `args` with stdout and stderr piped, waits for its first progress
/// line on stderr (so its runs have started and its signal handler is in place), sends it
/// SIGTERM, and returns its exit code, stdout and stderr.
fn falsify_then_sigterm(args: &[&str]) -> (Option<i32>, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_gtrack"))
        .arg("falsify")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (tx, rx) = mpsc::channel();
    let stderr = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut all = String::new();
        for line in BufReader::new(stderr).lines() {
            let line = line.unwrap();
            let _ = tx.send(line.clone());
            all.push_str(&line);
            all.push('\n');
        }
        all
    });
    let started = Instant::now();
    loop {
        match rx.recv_timeout(Duration::from_secs(300)) {
            Ok(line) if line.starts_with("falsify: ") => break,
            Ok(_) => {}
            Err(e) => {
                let _ = child.kill();
                panic!("no progress line after {:?}: {e}", started.elapsed());
            }
        }
    }
    let pid = child.id().to_string();
    let sent = Command::new("kill").args(["-TERM", &pid]).status().unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        reader.join().unwrap(),
    )
}

#[test]
fn sigterm_writes_the_partial_result_and_exits_3_and_so_does_its_merge() {
    let dir = tempfile::tempdir().unwrap();
    let r = dir.path().join("part.json");
    // Far more runs than can finish before the signal (a robot run takes milliseconds).
    let (code, out, err) = falsify_then_sigterm(&[
        "--sim",
        "1",
        "--runs",
        "200000",
        "--out",
        r.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(3), "{out}{err}");
    // The progress line of a non-terminal stderr: runs, runs/s, worst margin, ETA.
    let progress = err.lines().find(|l| l.starts_with("falsify: ")).unwrap();
    for part in ["/200000 runs, ", " runs/s, ", "worst margin ", "ETA "] {
        assert!(progress.contains(part), "{progress}");
    }
    assert!(err.contains("stopping:"), "{err}");
    assert!(out.contains("complete false"), "{out}");
    assert!(
        out.contains("no verdict: the campaign is incomplete"),
        "{out}"
    );
    let res: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&r).unwrap()).unwrap();
    assert_eq!(res["complete"], false);
    assert_eq!(res["planned"], 200000);
    let runs = res["runs"].as_u64().unwrap();
    assert!(runs > 0 && runs < 200000, "{runs}");
    assert_eq!(res["escapes"], 0);
    // Merging the stopped part (here the only one) has no verdict either.
    let (code, out, _) = gtrack(&["falsify", "--merge", r.to_str().unwrap()]);
    assert_eq!(code, 3, "{out}");
    assert!(
        out.contains(&format!("({runs} of 200000 planned runs done)")),
        "{out}"
    );
}

#[test]
fn campaigns_of_no_runs_are_bad_input_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let r = dir.path().join("r.json");
    let rs = r.to_str().unwrap();
    for (args, says) in [
        (vec!["--runs", "0"], "at least one run"),
        (
            vec!["--runs", "3", "--shard", "5/8"],
            "shard 5/8 has no runs",
        ),
        (
            vec![
                "--runs",
                "40",
                "--strategy",
                "adversarial",
                "--shard",
                "2/4",
            ],
            "2 task(s) of 32 run(s)",
        ),
    ] {
        let mut all = vec!["falsify", "--spec", SPEC, "--out", rs];
        all.extend(args);
        let (code, out, err) = gtrack(&all);
        assert_eq!(code, 2, "{all:?}: {out}{err}");
        assert!(err.contains(says), "{err}");
        assert!(out.is_empty(), "{out}");
        assert!(!r.exists());
    }
}

#[test]
fn an_unwritable_out_fails_before_any_run() {
    let dir = tempfile::tempdir().unwrap();
    // A path below a regular file cannot be created, whoever runs the test.
    let file = dir.path().join("file");
    std::fs::write(&file, "").unwrap();
    let out_path = file.join("r.json");
    let t0 = Instant::now();
    let (code, out, err) = gtrack(&[
        "falsify",
        "--sim",
        "1",
        "--runs",
        "200000",
        "--out",
        out_path.to_str().unwrap(),
    ]);
    let took = t0.elapsed();
    assert_eq!(code, 2, "{out}{err}");
    assert!(out.is_empty(), "nothing ran: {out}");
    assert!(!err.contains("falsify: "), "no progress: {err}");
    assert!(err.contains("--out: cannot write"), "{err}");
    // 200000 robot runs take minutes; the refusal takes no run at all.
    assert!(took < Duration::from_secs(20), "{took:?}");
    // The same for a merge, and for certify (no summary printed, the error once).
    let (code, out, err) = gtrack(&["certify", SPEC, "--out", out_path.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(out.is_empty(), "{out}");
    assert_eq!(err.matches("os error").count(), 1, "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
}

/// `falsify --scale`: stored in the result, with the worst tracking error printed; a scale the
/// bounds refuse, or one given to an LTI spec, is bad input (exit 2, nothing run).
#[test]
fn falsify_scale_is_recorded_and_checked() {
    let dir = tempfile::tempdir().unwrap();
    let r = dir.path().join("r.json");
    let args = ["falsify", "--sim", "1", "--runs", "2", "--scale", "1/10"];
    let (code, out, err) = gtrack(&[&args[..], &["--out", r.to_str().unwrap()]].concat());
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        out.contains("worst tracking error |σ − σ_d| over the admissible runs: t ≥ 2 s x "),
        "{out}"
    );
    // The campaign's coverage of the bounds is printed, not only written to the JSON.
    assert!(
        out.contains("coverage over the admissible runs' samples: within 5 % of the bound: v_t "),
        "{out}"
    );
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&r).unwrap()).unwrap();
    assert_eq!(v["config"]["target"]["scale"], "1/10");
    assert!(v["worst_tracking_error"]["x"].as_f64().unwrap() > 0.0);
    for (bad, why) in [
        ("-1", "bad scale -1"),
        ("100", "bad scale 100"),
        ("x", "--scale x"),
    ] {
        let (code, out, err) = gtrack(&["falsify", "--sim", "1", "--runs", "2", "--scale", bad]);
        assert_eq!(code, 2, "{bad}: {out}{err}");
        assert!(err.contains(why), "{bad}: {err}");
    }
    let (code, _, err) = gtrack(&["falsify", "--spec", SPEC, "--runs", "2", "--scale", "0.5"]);
    assert_eq!(code, 2);
    assert!(err.contains("--scale applies to robot campaigns"), "{err}");
}

#[test]
fn negative_numbers_reach_the_value_parser() {
    let (code, _, err) = gtrack(&["falsify", "--runs", "-5"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("invalid value '-5' for '--runs <RUNS>'") && !err.contains("unexpected"),
        "{err}"
    );
    let (code, _, err) = gtrack(&["simulate", "--seed", "-1"]);
    assert_eq!(code, 2);
    assert!(err.contains("invalid value '-1' for '--seed"), "{err}");
    let (code, _, err) = gtrack(&["design", SPEC, "--optimize", "--max-pole-step", "-0.1"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--max-pole-step must be > 0, got -0.1"),
        "{err}"
    );
}

/// The `allowed [lo, hi]` range of a violation message, parsed.
fn allowed_range(msg: &str) -> (f64, f64) {
    let (_, rest) = msg.split_once("allowed [").unwrap();
    let (inside, _) = rest.split_once(']').unwrap();
    let (lo, hi) = inside.split_once(", ").unwrap();
    (lo.parse().unwrap(), hi.parse().unwrap())
}

#[test]
fn an_inadmissible_simulation_has_no_verdict() {
    // Paper mode, seed 1: v_t exceeds γ₁|v| at the speed dip.
    let (code, out, err) = gtrack(&["simulate", "--mode", "paper", "--seed", "1"]);
    assert_eq!(code, 3, "{err}");
    assert!(err.starts_with("no verdict: this realization is not admissible: v_t value"));
    let sum: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(sum["inadmissible"].is_string(), "{out}");
    // The allowed range of |v_t| ≤ γ₁|v| is [−b, b], and the value is outside it.
    let (lo, hi) = allowed_range(&err);
    assert!(hi > 0.0 && lo == -hi, "{err}");
    let (_, at) = err.split_once(" at sample ").unwrap();
    let (_, value) = at.split_once(" is ").unwrap();
    let value: f64 = value.split_once(',').unwrap().0.parse().unwrap();
    assert!(value.abs() > hi, "{err}");
    // An admissible one still has its verdict (names in any case).
    let (code, out, err) = gtrack(&[
        "simulate",
        "--sim",
        "2",
        "--seed",
        "2",
        "--mode",
        "Certified",
        "--controller",
        "GFBTC",
        "--realization",
        "Smooth",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    // Contained, and the one remark is that the heading check tested nothing at this
    // uncertainty (its enclosure is wider than 2π throughout).
    assert_eq!(
        err.trim_end(),
        "note: the heading enclosure was uninformative (≥ 2π) at every sample: its containment tested nothing",
        "{err}"
    );
    assert!(out.contains("\"heading_informative\": 0,"), "{out}");
}

#[test]
fn lti_witnesses_replay_and_say_whether_they_reproduced() {
    let dir = tempfile::tempdir().unwrap();
    let r = dir.path().join("r.json");
    let (code, out, err) = gtrack(&[
        "falsify",
        "--spec",
        SPEC,
        "--runs",
        "5",
        "--strategy",
        "MC",
        "--out",
        r.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let res: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&r).unwrap()).unwrap();
    let worst = res["worst"].clone();
    assert_eq!(worst["mode"], "Certified");
    let replay = |w: &serde_json::Value, out_dir: Option<&Path>| {
        let p = dir.path().join("w.json");
        std::fs::write(&p, w.to_string()).unwrap();
        let mut args = vec!["simulate", "--replay", p.to_str().unwrap()];
        if let Some(d) = out_dir {
            args.extend(["--out", d.to_str().unwrap()]);
        }
        gtrack(&args)
    };
    let rep_dir = dir.path().join("rep");
    let (code, out, err) = replay(&worst, Some(&rep_dir));
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("\nreproduced: true\n"), "{out}");
    let (json, _) = out.split_once("\nreproduced: ").unwrap();
    let rep: serde_json::Value = serde_json::from_str(json).unwrap();
    assert_eq!(rep["margin"], worst["margin"]);
    assert!(rep_dir.join("summary.json").exists());
    // The mode as the docs spell it replays the same run.
    let mut lower = worst.clone();
    lower["mode"] = "certified".into();
    lower["config"]["mode"] = "certified".into();
    let (code, out, err) = replay(&lower, None);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("\nreproduced: true\n"), "{out}");
    // An edited witness replays, says so and exits 1.
    let mut edited = worst.clone();
    edited["margin"] = (worst["margin"].as_f64().unwrap() + 1e-9).into();
    let (code, out, err) = replay(&edited, None);
    assert_eq!(code, 1, "{out}{err}");
    assert!(
        out.contains("\nreproduced: false (witness: margin "),
        "{out}"
    );
}

#[test]
fn a_spec_without_lmi_says_lmi_not_requested() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("no-lmi.toml");
    let text = std::fs::read_to_string(SPEC).unwrap();
    let (head, _) = text.split_once("[lmi]").unwrap();
    std::fs::write(&spec, head).unwrap();
    let (code, out, _) = gtrack(&["certify", spec.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("\nlmi: not requested"), "{out}");
    assert!(
        out.contains("verdict: certified (9/9 claims certified; lmi not requested)"),
        "{out}"
    );
    let (code, out, _) = gtrack(&["certify", SPEC]);
    assert_eq!(code, 0, "{out}");
    assert!(!out.contains("not requested"), "{out}");
    assert!(
        out.contains("verdict: certified (10/10 claims certified)\n"),
        "{out}"
    );
}

#[test]
fn help_shows_the_exit_code_table() {
    let (code, out, _) = gtrack(&["--help"]);
    assert_eq!(code, 0);
    for row in [
        "  0  a verdict",
        "  1  a verdict",
        "  2  bad input",
        "  3  no verdict",
    ] {
        assert!(out.contains(row), "{out}");
    }
}

/// `falsify --initial box --tube TUBE.json`: every admissible run of the tube's scenario starts
/// at its own σ(0) in the box and is held against the verified tube at every sample (none
/// above it; the corners reach ρ(0), which is the box's half-width); the result records the
/// tube and the start draw, and the worst run's witness carries its start and replays. A
/// TUBE.json that does not verify, or a campaign at another scale, is bad input (exit 2).
#[test]
fn falsify_holds_box_started_runs_against_a_verified_tube() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    let (tube, result) = (path("tube.json"), path("result.json"));
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/scenarios/tube-sim1.toml"
    );
    let args = [
        "tube",
        "--sim",
        "1",
        "--start",
        "on-reference",
        "--scale",
        "19/1024",
        "--out",
        &tube,
    ];
    let (code, out, err) = gtrack(&args);
    assert_eq!(code, 0, "{out}{err}");
    let campaign = |tube: &str, scale: &str| {
        gtrack(&[
            "falsify",
            "--scenario",
            scenario,
            "--scale",
            scale,
            "--runs",
            "6",
            "--initial",
            "box",
            "--tube",
            tube,
            "--out",
            &result,
        ])
    };
    let (code, out, err) = campaign(&tube, "19/1024");
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("tube (--tube): 6 admissible runs"), "{out}");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&result).unwrap()).unwrap();
    let cert: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&tube).unwrap()).unwrap();
    assert_eq!(r["config"]["tube"], cert["document_sha256"]);
    assert_eq!(r["config"]["initial"], "box");
    let t = &r["tube"];
    assert_eq!(t["runs"], 6);
    assert_eq!(t["violations"], 0);
    assert_eq!(t["samples"], 6 * 2 * 5001);
    let worst = t["worst_ratio"].as_f64().unwrap();
    assert!(worst <= 1.0 && worst > 0.9, "worst ratio {worst}");
    let settled = t["worst_ratio_settled"].as_f64().unwrap();
    assert!(settled > 0.0 && settled < worst, "settled ratio {settled}");
    // Starts differ from run to run and from the scenario's true state.
    let start = &r["worst"]["candidate"]["robot"]["start"];
    assert!(start.is_array(), "{start}");
    assert_ne!(start[0].as_f64().unwrap(), 0.0);
    let witness = path("worst.json");
    std::fs::write(&witness, r["worst"].to_string()).unwrap();
    let (code, out, err) = gtrack(&["simulate", "--replay", &witness]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("reproduced: true"), "{out}");
    // A tube whose ρ was edited no longer verifies: refused before any run.
    let mut bad = cert.clone();
    bad["rho"][3000][0] = serde_json::json!(1.0);
    let edited = path("edited.json");
    std::fs::write(&edited, bad.to_string()).unwrap();
    let (code, _, err) = campaign(&edited, "19/1024");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("does not verify"), "{err}");
    let (code, _, err) = campaign(&tube, "1/100");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("certified at scale"), "{err}");
    // The paper's start of simulation 1 is another loop than the tube's (on the reference).
    let (code, _, err) = gtrack(&[
        "falsify", "--sim", "1", "--scale", "19/1024", "--runs", "2", "--tube", &tube,
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("another loop") && err.contains("sigma(0) box"),
        "{err}"
    );
}

/// `tube --scenario FILE`: the tube of a user's scenario file, here the shipped campaign file
/// that starts simulation 1 on the reference with the σ(0) box of S = 19/1024. Its own start
/// (`--start scenario`) is the same loop as `--sim 1 --start on-reference` at that scale, so
/// the two tubes are the same numbers; the certificate pins the file's text (name and TOML),
/// and a campaign of that file is held against it.
#[test]
fn tube_of_a_scenario_file_pins_its_text() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/scenarios/tube-sim1.toml"
    );
    let (from_file, from_sim) = (path("file.json"), path("sim.json"));
    let tube = |args: &[&str], out: &str| {
        let mut all = vec!["tube", "--scale", "19/1024", "--out", out];
        all.extend_from_slice(args);
        gtrack(&all)
    };
    let (code, out, err) = tube(&["--scenario", scenario, "--start", "scenario"], &from_file);
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        out.contains("tube campaign"),
        "the file's name is printed: {out}"
    );
    let (code, out, err) = tube(&["--sim", "1", "--start", "on-reference"], &from_sim);
    assert_eq!(code, 0, "{out}{err}");
    let read = |p: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let (a, b) = (read(&from_file), read(&from_sim));
    assert_eq!(a["inputs"]["scenario"]["file"], scenario);
    assert_eq!(
        a["inputs"]["scenario"]["toml"],
        std::fs::read_to_string(scenario).unwrap()
    );
    assert!(b["inputs"]["scenario"]["file"]
        .as_str()
        .unwrap()
        .ends_with("examples/scenarios/sim1.toml"));
    assert_eq!(a["inputs"]["start"], "paper");
    assert_eq!(a["rho"], b["rho"]);
    assert_eq!(a["rho_ultimate"], b["rho_ultimate"]);
    let (code, out, err) = gtrack(&["verify", &from_file]);
    assert_eq!(code, 0, "{out}{err}");
    let (code, out, err) = gtrack(&[
        "falsify",
        "--scenario",
        scenario,
        "--scale",
        "19/1024",
        "--runs",
        "2",
        "--tube",
        &from_file,
    ]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("tube (--tube): 2 admissible runs"), "{out}");
    // A file that is not a scenario is bad input naming it.
    let bogus = path("bogus.toml");
    std::fs::write(&bogus, "name = 3\n").unwrap();
    let (code, _, err) = tube(&["--scenario", &bogus], &path("never.json"));
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bogus.toml"), "{err}");
    assert!(!std::path::Path::new(&path("never.json")).exists());
}

/// A reader that leaves early (`gtrack … | head`) ends gtrack by SIGPIPE, quietly, instead of
/// a panic on the next print.
#[test]
fn a_closed_stdout_ends_the_process_quietly() {
    use std::os::unix::process::ExitStatusExt;
    let mut child = Command::new(env!("CARGO_BIN_EXE_gtrack"))
        .args([
            "tube",
            "--sim",
            "1",
            "--start",
            "on-reference",
            "--scale",
            "1/1000",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.signal(), Some(13), "{:?} {err}", out.status);
}

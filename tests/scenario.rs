//! Robot scenario files: the shipped sim1.toml / sim2.toml are the built-in simulations field
//! by field, `--scenario FILE` runs are byte-identical to `--sim k`, bad files are rejected
//! with file/key/value/why (exit 2), and a scenario with another robot and other bounds runs
//! differently and stays contained.

use gtrack::observer::SpecError;
use gtrack::reference::ReferenceSpec;
use gtrack::reference::{design, DesignOptions};
use gtrack::robot::WheelGeometry;
use gtrack::sim::{
    run_with, ControllerKind, Mode, ObserverGains, Realization, RealizationKind, RunOptions,
    Scenario, ScenarioFile,
};
use std::path::{Path, PathBuf};

const SCENARIOS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/scenarios");

fn sim_path(k: u32) -> PathBuf {
    Path::new(SCENARIOS).join(format!("sim{k}.toml"))
}

fn sim_text(k: u32) -> String {
    std::fs::read_to_string(sim_path(k)).unwrap()
}

mod common;
use common::gtrack;

/// The log of one run, as text (NaN-safe to compare).
fn log_text(s: &Scenario, spec: &ReferenceSpec, mode: Mode) -> String {
    let reference = design(spec, &DesignOptions::default()).unwrap().reference;
    let r = Realization::draw(RealizationKind::Smooth, 3, &s.bounds);
    let mut log = Vec::new();
    let opts = RunOptions::default();
    run_with(
        s,
        &reference,
        &r,
        mode,
        ControllerKind::Gfbtc,
        Some(&mut log),
        opts,
    )
    .unwrap();
    format!("{log:?}")
}

#[test]
fn a_run_of_the_file_is_the_run_of_the_built_in_scenario() {
    let f = ScenarioFile::from_file(&sim_path(2)).unwrap();
    for mode in [Mode::Certified, Mode::Paper] {
        let built_in = log_text(
            &Scenario::for_mode(2, mode, ObserverGains::Optimized),
            &ReferenceSpec::paper(),
            mode,
        );
        let from_file = log_text(&f.scenario(mode, None).unwrap(), f.reference_spec(), mode);
        assert!(built_in.len() > 100_000);
        assert!(built_in == from_file, "{mode:?}");
    }
}

/// Asserts every field of two scenarios equal, naming the field that differs.
fn assert_same(a: &Scenario, b: &Scenario) {
    assert_eq!(a.name, b.name, "name");
    assert_eq!(a.geometry, b.geometry, "geometry");
    assert_eq!(a.bounds, b.bounds, "bounds");
    assert_eq!(a.sigma0, b.sigma0, "sigma0");
    assert_eq!(a.x0.map(f64::to_bits), b.x0.map(f64::to_bits), "x0");
    assert_eq!(a.l, b.l, "l");
    assert_eq!(a.g, b.g, "g");
    assert_eq!(a.observer_gains, b.observer_gains, "observer_gains");
    assert_eq!(a.h, b.h, "h");
    assert_eq!(a.substeps, b.substeps, "substeps");
    assert_eq!(a.horizon.to_bits(), b.horizon.to_bits(), "horizon");
    assert_eq!(a.gains, b.gains, "gains");
    assert_eq!(a.v0, b.v0, "v0");
    assert_eq!(a.v_known, b.v_known, "v_known");
    assert_eq!(a.estimator_l, b.estimator_l, "estimator_l");
    assert_eq!(
        a.heading_gain.to_bits(),
        b.heading_gain.to_bits(),
        "heading_gain"
    );
    assert_eq!(a, b);
}

#[test]
fn shipped_files_are_the_built_in_simulations_field_by_field() {
    for k in [1, 2] {
        let f = ScenarioFile::from_file(&sim_path(k)).unwrap();
        assert_eq!(f.default_gains(), ObserverGains::Optimized);
        assert_eq!(f.reference_spec(), &ReferenceSpec::paper());
        for (mode, gains) in [
            (Mode::Certified, None),
            (Mode::Certified, Some(ObserverGains::Optimized)),
            (Mode::Certified, Some(ObserverGains::Paper)),
            (Mode::Paper, None),
            (Mode::PaperNoise, Some(ObserverGains::Optimized)),
        ] {
            let built_in = Scenario::for_mode(k, mode, gains.unwrap_or(ObserverGains::Optimized));
            assert_same(&f.scenario(mode, gains).unwrap(), &built_in);
        }
        assert_same(
            &f.scenario(Mode::Certified, None).unwrap(),
            &Scenario::certified(k),
        );
        assert_same(&f.scenario(Mode::Paper, None).unwrap(), &Scenario::paper(k));
        // The embedded shorthand is the same file.
        let name = format!("examples/scenarios/sim{k}.toml");
        assert_eq!(
            ScenarioFile::simulation(k).unwrap(),
            ScenarioFile::from_toml(&sim_text(k), Path::new(&name)).unwrap()
        );
    }
    assert!(ScenarioFile::simulation(0).is_none());
    assert!(ScenarioFile::simulation(3).is_none());
}

/// The error of `text` parsed as a scenario file named `bad.toml`.
fn error_of(text: &str) -> SpecError {
    ScenarioFile::from_toml(text, Path::new("bad.toml")).unwrap_err()
}

/// The invalid key, value and why, or a panic naming what came instead.
fn invalid(e: &SpecError) -> (&str, &str, &str) {
    match e {
        SpecError::Invalid {
            file,
            key,
            value,
            why,
        } => {
            assert_eq!(file, Path::new("bad.toml"));
            (key.as_str(), value.as_str(), why.as_str())
        }
        other => panic!("expected an invalid value, got {other}"),
    }
}

#[test]
fn a_missing_key_is_named() {
    let text = sim_text(1).replace(
        "half_axle = \"0.15\"     # b (m): the wheels are 2b apart\n",
        "",
    );
    let e = error_of(&text);
    let msg = e.to_string();
    assert!(matches!(e, SpecError::Syntax { .. }), "{msg}");
    assert!(msg.starts_with("bad.toml: "), "{msg}");
    assert!(msg.contains("missing field `half_axle`"), "{msg}");
}

#[test]
fn a_wrong_type_is_named_with_its_line() {
    let text = sim_text(1).replace("substeps = 10", "substeps = \"ten\"");
    let msg = error_of(&text).to_string();
    assert!(msg.starts_with("bad.toml: "), "{msg}");
    assert!(msg.contains("substeps"), "{msg}");
    assert!(msg.contains("line"), "{msg}");
    let text = sim_text(1).replace("speed_known = true", "speed_known = \"yes\"");
    let msg = error_of(&text).to_string();
    assert!(msg.contains("speed_known") && msg.contains("bool"), "{msg}");
}

#[test]
fn an_unknown_key_is_rejected() {
    let text = sim_text(1).replace("[robot]\n", "[robot]\nwheel_base = \"0.3\"\n");
    let msg = error_of(&text).to_string();
    assert!(msg.contains("unknown field `wheel_base`"), "{msg}");
    let text = format!("{}\n[extra]\nx = 1\n", sim_text(1));
    let msg = error_of(&text).to_string();
    assert!(msg.contains("unknown field `extra`"), "{msg}");
}

#[test]
fn out_of_range_values_name_key_value_and_why() {
    let cases: [(&str, &str, &str, &str, &str); 8] = [
        (
            "gamma = [\"0.4\", \"0.4\"",
            "gamma = [\"-0.4\", \"0.4\"",
            "bounds.gamma[0]",
            "\"-0.4\"",
            "≥ 0",
        ),
        (
            "gamma = [\"0.4\", \"0.4\"",
            "gamma = [\"1\", \"0.4\"",
            "bounds.gamma[0]",
            "\"1\"",
            "< 1",
        ),
        (
            "noise = { lower = [\"-0.1\"",
            "noise = { lower = [\"0.3\"",
            "bounds.noise.lower[0]",
            "\"0.3\"",
            "exceeds upper bound",
        ),
        (
            "wheel_radius = \"0.1\"",
            "wheel_radius = \"-0.1\"",
            "robot.wheel_radius",
            "\"-0.1\"",
            "> 0",
        ),
        (
            "sample_period = \"1/1000\"",
            "sample_period = 0",
            "timing.sample_period",
            "0",
            "> 0",
        ),
        (
            "x = [\"0\", \"5\"]",
            "x = [\"6\", \"5\"]",
            "reference.constraints.x[0]",
            "\"6\"",
            "exceeds upper bound",
        ),
        (
            "default = \"optimized\"",
            "default = \"best\"",
            "observer.default",
            "\"best\"",
            "\"optimized\" or \"paper\"",
        ),
        (
            "tf = \"5\"",
            "tf = \"4\"",
            "reference.tf",
            "\"4\"",
            "timing.horizon",
        ),
    ];
    for (from, to, key, value, why) in cases {
        let text = sim_text(1).replacen(from, to, 1);
        assert_ne!(text, sim_text(1), "{from}");
        let e = error_of(&text);
        let (k, v, w) = invalid(&e);
        assert_eq!((k, v), (key, value), "{e}");
        assert!(w.contains(why), "{e}");
        assert!(
            e.to_string()
                .starts_with(&format!("bad.toml: key `{key}` = {value}: ")),
            "{e}"
        );
    }
}

#[test]
fn a_missing_gain_set_is_an_error_for_the_modes_that_need_it() {
    let text = sim_text(1);
    let start = text.find("# The paper's gains").unwrap();
    let end = text.find("[timing]").unwrap();
    let no_paper = format!("{}{}", &text[..start], &text[end..]);
    let f = ScenarioFile::from_toml(&no_paper, Path::new("bad.toml")).unwrap();
    assert!(f.scenario(Mode::Certified, None).is_ok());
    let e = f.scenario(Mode::Paper, None).unwrap_err();
    assert_eq!(invalid(&e).0, "observer.paper", "{e}");
    let e = f
        .scenario(Mode::Certified, Some(ObserverGains::Paper))
        .unwrap_err();
    assert_eq!(invalid(&e).0, "observer.paper", "{e}");
    let e = error_of(&no_paper.replace("default = \"optimized\"", "default = \"paper\""));
    assert_eq!(invalid(&e).0, "observer.default", "{e}");
}

#[test]
fn bad_scenario_files_exit_2_with_file_key_value_why() {
    let dir = std::env::temp_dir().join(format!("gtrack-scenario-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        sim_text(1).replace("half_axle = \"0.15\"", "half_axle = \"-1\""),
    )
    .unwrap();
    let bad = bad.to_str().unwrap();
    for args in [
        vec!["simulate", "--scenario", bad],
        vec!["falsify", "--scenario", bad, "--runs", "1"],
        vec!["paper", "--scenario", bad, "--out", dir.to_str().unwrap()],
    ] {
        let (code, _, err) = gtrack(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            err.contains(&format!(
                "{bad}: key `robot.half_axle` = \"-1\": must be > 0"
            )),
            "{args:?}: {err}"
        );
    }
    let (code, _, err) = gtrack(&["simulate", "--scenario", "/nonexistent/s.toml"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("/nonexistent/s.toml: cannot read"), "{err}");
    let (code, _, err) = gtrack(&[
        "simulate",
        "--sim",
        "2",
        "--scenario",
        &sim_path(1).to_string_lossy(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("cannot be used with"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A gain set whose A − LC is not Hurwitz is refused when the run builds its observers: exit 2,
/// with a message that says the error hull could not be certified for that axis.
#[test]
fn an_unstable_gain_is_refused_with_the_axis_named() {
    let dir = temp_dir("unstable");
    let bad = dir.join("unstable.toml");
    std::fs::write(
        &bad,
        sim_text(1).replace(
            r#"Lx = [["142297/5000"], ["304650672577/1250000000"]]"#,
            r#"Lx = [["-1"], ["1"]]"#,
        ),
    )
    .unwrap();
    let (code, _, err) = gtrack(&["simulate", "--scenario", bad.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("error hull of axis x could not be certified"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A fresh directory under the system's temporary directory.
fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gtrack-scenario-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `simulate` with `args` and `--out dir`: exit code, summary JSON and log bytes.
fn simulate(args: &[&str], dir: &Path) -> (i32, serde_json::Value, Vec<u8>) {
    let mut all = vec!["simulate"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", dir.to_str().unwrap()]);
    let (code, _, err) = gtrack(&all);
    let summary = std::fs::read_to_string(dir.join("summary.json"))
        .unwrap_or_else(|e| panic!("{args:?}: no summary ({e}); stderr: {err}"));
    (
        code,
        serde_json::from_str(&summary).unwrap(),
        std::fs::read(dir.join("log.csv")).unwrap(),
    )
}

#[test]
fn a_scenario_file_run_is_byte_identical_to_the_sim_shorthand() {
    let dir = temp_dir("identical");
    for (k, extra) in [(1, vec![]), (2, vec!["--mode", "paper", "--scale", "1/2"])] {
        let (a, b) = (dir.join(format!("sim{k}")), dir.join(format!("file{k}")));
        let ks = k.to_string();
        let path = sim_path(k);
        let mut by_sim = vec!["--sim", ks.as_str()];
        by_sim.extend_from_slice(&extra);
        let mut by_file = vec!["--scenario", path.to_str().unwrap()];
        by_file.extend_from_slice(&extra);
        let (code_a, sum_a, log_a) = simulate(&by_sim, &a);
        let (code_b, sum_b, log_b) = simulate(&by_file, &b);
        assert_eq!(code_a, code_b, "sim {k}");
        assert!(log_a.len() > 1000, "sim {k}: the log has rows");
        assert!(log_a == log_b, "sim {k}: the logs differ");
        assert_eq!(sum_a, sum_b, "sim {k}");
        assert_eq!(
            std::fs::read(a.join("xy.svg")).unwrap(),
            std::fs::read(b.join("xy.svg")).unwrap()
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn another_robot_and_other_bounds_run_differently_and_stay_contained() {
    let dir = temp_dir("robot");
    let (code0, sum0, log0) = simulate(&["--sim", "1"], &dir.join("sim1"));
    assert_eq!(code0, 0);
    // Another wheel geometry alone: the kinematics (20) are in body velocities, so the log is
    // the same, and the wheel speeds (2)–(3) are those of the new robot.
    let geometry = sim_text(1)
        .replace("wheel_radius = \"0.1\"", "wheel_radius = \"0.05\"")
        .replace("half_axle = \"0.15\"", "half_axle = \"0.3\"");
    let gpath = dir.join("geometry.toml");
    std::fs::write(&gpath, &geometry).unwrap();
    let (code1, sum1, log1) = simulate(&["--scenario", gpath.to_str().unwrap()], &dir.join("g"));
    assert_eq!(code1, 0);
    assert!(log0 == log1, "the geometry does not enter the dynamics");
    let peak = |s: &serde_json::Value, i: usize| s["peak_wheel_speed"][i].as_f64().unwrap();
    for (sum, log, r, b) in [(&sum0, &log0, 0.1, 0.15), (&sum1, &log1, 0.05, 0.3)] {
        // The peak is the largest |ω| of (2)–(3) at the logged (v, u₂), for this robot.
        let geometry = WheelGeometry { r, b };
        let mut want = [0.0f64; 2];
        for row in String::from_utf8_lossy(log).lines().skip(1) {
            let cols: Vec<f64> = row.split(',').map(|c| c.parse().unwrap()).collect();
            let (right, left) = geometry.wheel_speeds(cols[3], cols[24]);
            want = [want[0].max(right.abs()), want[1].max(left.abs())];
        }
        assert_eq!([peak(sum, 0), peak(sum, 1)], want, "r = {r}, b = {b}");
    }
    assert_ne!(peak(&sum0, 0), peak(&sum1, 0));
    // Other bounds as well (half the slip, another noise box): the run differs, and the
    // certified envelope still contains the truth.
    let both = geometry
        .replace(
            "gamma = [\"0.4\", \"0.4\", \"0.4\", \"0.5\", \"0.5\", \"0.5\"]",
            "gamma = [\"0.2\", \"0.2\", \"0.2\", \"0.25\", \"0.25\", \"0.25\"]",
        )
        .replace(
            "noise = { lower = [\"-0.1\", \"-0.2\"], upper = [\"0.1\", \"0.2\"] }",
            "noise = { lower = [\"-0.05\", \"-0.3\"], upper = [\"0.15\", \"0.1\"] }",
        );
    assert_ne!(both, geometry);
    let bpath = dir.join("both.toml");
    std::fs::write(&bpath, &both).unwrap();
    let (code2, sum2, log2) = simulate(&["--scenario", bpath.to_str().unwrap()], &dir.join("b"));
    assert_eq!(code2, 0, "{sum2}");
    assert!(log2 != log0, "other bounds, another run");
    assert_ne!(sum2["final_error"], sum0["final_error"]);
    assert_eq!(sum2["violations"], 0);
    assert_eq!(sum2["theta_v_violations"], 0);
    assert!(sum2["min_margin"].as_f64().unwrap() >= 0.0, "{sum2}");
    assert!(sum2["inadmissible"].is_null(), "{sum2}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn falsify_attacks_a_scenario_file_as_it_attacks_the_simulation() {
    let dir = temp_dir("falsify");
    let run = |target: &[&str], name: &str| -> serde_json::Value {
        let out = dir.join(name);
        let mut args = vec![
            "falsify",
            "--runs",
            "2",
            "--seed",
            "5",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(target);
        let (code, _, err) = gtrack(&args);
        assert_eq!(code, 0, "{args:?}: {err}");
        serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
    };
    let path = sim_path(1);
    let by_sim = run(&["--sim", "1"], "sim.json");
    let by_file = run(&["--scenario", path.to_str().unwrap()], "file.json");
    assert_eq!(by_file["config"]["target"]["kind"], "scenario");
    assert_eq!(by_file["config"]["target"]["gains"], "optimized");
    for key in ["runs", "admissible", "escapes", "worst_margin"] {
        assert_eq!(by_sim[key], by_file[key], "{key}");
    }
    assert_eq!(by_sim["worst"]["candidate"], by_file["worst"]["candidate"]);
    // --scale scales the file's bounds as it scales the simulation's.
    let scaled_sim = run(&["--sim", "1", "--scale", "1/2"], "sim-half.json");
    let scaled_file = run(
        &["--scenario", path.to_str().unwrap(), "--scale", "1/2"],
        "file-half.json",
    );
    assert_eq!(scaled_file["config"]["target"]["scale"], "1/2");
    assert_eq!(scaled_sim["worst_margin"], scaled_file["worst_margin"]);
    assert_ne!(scaled_file["worst_margin"], by_file["worst_margin"]);
    // The witness carries the file's text and replays from it alone.
    let witness = dir.join("witness.json");
    std::fs::write(&witness, by_file["worst"].to_string()).unwrap();
    let (code, out, err) = gtrack(&["simulate", "--replay", witness.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("reproduced: true"), "{out}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_paper_jobs_certificates_of_the_shipped_files_are_the_built_in_specs() {
    use gtrack::observer::GammaChoice;
    use gtrack::paper::{axis_spec, scenario_axis_spec};
    for k in [1, 2] {
        let s = ScenarioFile::simulation(k)
            .unwrap()
            .scenario(Mode::Paper, None)
            .unwrap();
        for axis in 0..2 {
            for gamma in [GammaChoice::Given(2.into()), GammaChoice::Derived] {
                assert_eq!(
                    scenario_axis_spec(&s, axis, &gamma),
                    axis_spec(k, axis, &gamma),
                    "sim {k} axis {axis}"
                );
            }
        }
    }
}

#[test]
fn paper_runs_the_job_on_a_scenario_file() {
    let dir = temp_dir("paper");
    let small = sim_text(1)
        .replace("name = \"simulation 1\"", "name = \"small robot\"")
        .replace("wheel_radius = \"0.1\"", "wheel_radius = \"0.05\"");
    let path = dir.join("small.toml");
    std::fs::write(&path, small).unwrap();
    let out = dir.join("out");
    let (code, stdout, err) = gtrack(&[
        "paper",
        "--scenario",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{err}");
    assert!(out.join("figures/sim1-xy.svg").exists());
    assert!(
        !out.join("figures/sim2-xy.svg").exists(),
        "one scenario, one simulation"
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        html.contains("scenario &quot;small robot&quot;"),
        "the report names the scenario"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let rows = summary["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 6);
    assert!(rows.iter().all(|r| r["sim"] == 1));
    // The small wheels turn twice as fast as the paper's: ω = (v ± b·w)/r with r halved.
    let (code, _, _) = gtrack(&[
        "simulate",
        "--sim",
        "1",
        "--out",
        dir.join("s").to_str().unwrap(),
    ]);
    assert_eq!(code, 0);
    let paper_robot: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("s/summary.json")).unwrap())
            .unwrap();
    let first = &rows[0]["summary"]["peak_wheel_speed"][0];
    let ratio = first.as_f64().unwrap() / paper_robot["peak_wheel_speed"][0].as_f64().unwrap();
    assert!((ratio - 2.0).abs() < 1e-12, "{ratio}");
    for name in ["reference.cert.json", "sim1-x-gamma-2.cert.json"] {
        let (code, out_v, _) = gtrack(&[
            "verify",
            out.join("certificates").join(name).to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{name}: {out_v}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

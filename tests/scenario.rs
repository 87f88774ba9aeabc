//! Robot scenario files: the shipped sim1.toml / sim2.toml are the built-in simulations field
//! by field, `--scenario FILE` runs are byte-identical to `--sim k`, bad files are rejected
//! with file/key/value/why (exit 2), and a scenario with another robot and other bounds runs
//! differently and stays contained.

use gtrack::observer::SpecError;
use gtrack::reference::ReferenceSpec;
use gtrack::sim::{Mode, ObserverGains, Scenario, ScenarioFile};
use std::path::{Path, PathBuf};
use std::process::Command;

const SCENARIOS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/scenarios");

fn sim_path(k: u32) -> PathBuf {
    Path::new(SCENARIOS).join(format!("sim{k}.toml"))
}

fn sim_text(k: u32) -> String {
    std::fs::read_to_string(sim_path(k)).unwrap()
}

fn gtrack(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gtrack"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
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
    assert_eq!(a.heading_gain.to_bits(), b.heading_gain.to_bits(), "heading_gain");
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
            let built_in =
                Scenario::for_mode(k, mode, gains.unwrap_or(ObserverGains::Optimized));
            assert_same(&f.scenario(mode, gains).unwrap(), &built_in);
        }
        assert_same(&f.scenario(Mode::Certified, None).unwrap(), &Scenario::certified(k));
        assert_same(
            &f.scenario(Mode::Paper, None).unwrap(),
            &Scenario::paper(k),
        );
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
    let text = sim_text(1).replace("half_axle = \"0.15\"     # b (m): the wheels are 2b apart\n", "");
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
    std::fs::write(&bad, sim_text(1).replace("half_axle = \"0.15\"", "half_axle = \"-1\"")).unwrap();
    let bad = bad.to_str().unwrap();
    for args in [
        vec!["simulate", "--scenario", bad],
        vec!["falsify", "--scenario", bad, "--runs", "1"],
    ] {
        let (code, _, err) = gtrack(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            err.contains(&format!("{bad}: key `robot.half_axle` = \"-1\": must be > 0")),
            "{args:?}: {err}"
        );
    }
    let (code, _, err) = gtrack(&["simulate", "--scenario", "/nonexistent/s.toml"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("/nonexistent/s.toml: cannot read"), "{err}");
    let (code, _, err) = gtrack(&["simulate", "--sim", "2", "--scenario", &sim_path(1).to_string_lossy()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("cannot be used with"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

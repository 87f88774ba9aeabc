//! `gtrack observe` on recorded data: containment of an exact trajectory the observer was not
//! written for, a glitch flagged at its row (exit 1), bad inputs (exit 2) and streaming.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

const SPEC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/specs/paper-x.toml");
const H: f64 = 0.001;
const NOISE: f64 = 0.1;
const ROWS: usize = 5000;

mod common;
use common::gtrack;

/// A deterministic generator in [0, 1).
struct Xorshift(u64);

impl Xorshift {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// One plant step of the double integrator x1' = x2, x2' = a over `tau`, exactly for a
/// constant acceleration.
fn advance(x: &mut [f64; 2], a: f64, tau: f64) {
    x[0] += x[1] * tau + 0.5 * a * tau * tau;
    x[1] += a * tau;
}

/// The truth at every sample, the truth at each period's switching instant, and the CSV
/// `t,y1,u1`: Δ = ±1 (the box's ends) switching at a random instant inside every period, u
/// held on the period, noise uniform in [−0.1, 0.1] with the ends included now and then.
fn trajectory(glitch_row: Option<usize>) -> (Vec<[f64; 2]>, Vec<[f64; 2]>, String) {
    let mut rng = Xorshift(0x9e37_79b9_7f4a_7c15);
    let mut x = [1.0, 2.0];
    let (mut truth, mut mid) = (Vec::new(), Vec::new());
    let mut csv = String::from("t,y1,u1\n");
    for k in 0..ROWS {
        let t = k as f64 * H;
        let u = (3.0 * t).sin();
        let eta = match k % 97 {
            0 => NOISE,
            1 => -NOISE,
            _ => NOISE * (2.0 * rng.next() - 1.0),
        };
        let mut y = x[0] + eta;
        if glitch_row == Some(k + 1) {
            y += 10.0 * NOISE;
        }
        csv.push_str(&format!("{t},{y},{u}\n"));
        truth.push(x);
        let split = rng.next();
        let sign = if rng.next() < 0.5 { 1.0 } else { -1.0 };
        advance(&mut x, u + sign, split * H);
        mid.push(x);
        advance(&mut x, u - sign, (1.0 - split) * H);
    }
    (truth, mid, csv)
}

/// The envelope CSV's rows as numbers (the last column `consistent` as a bool).
fn envelope(text: &str) -> (Vec<String>, Vec<(Vec<f64>, bool)>) {
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let (last, nums) = f.split_last().unwrap();
            (
                nums.iter().map(|x| x.parse().unwrap()).collect(),
                match *last {
                    "true" => true,
                    "false" => false,
                    other => panic!("consistent = {other}"),
                },
            )
        })
        .collect();
    (header, rows)
}

#[test]
fn exact_trajectory_with_switching_delta_is_contained_and_consistent() {
    let dir = tempfile::tempdir().unwrap();
    let (truth, mid, csv) = trajectory(None);
    let data = dir.path().join("meas.csv");
    let out = dir.path().join("env.csv");
    std::fs::write(&data, &csv).unwrap();
    let (code, _, err) = gtrack(&[
        "observe",
        SPEC,
        "--data",
        data.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--between",
    ]);
    assert_eq!(code, 0, "{err}");
    let (header, rows) = envelope(&std::fs::read_to_string(&out).unwrap());
    assert_eq!(
        header,
        "t,x1_lo,x1_hi,x2_lo,x2_hi,x1_period_lo,x1_period_hi,x2_period_lo,x2_period_hi,consistent"
            .split(',')
            .collect::<Vec<_>>()
    );
    assert_eq!(rows.len(), ROWS);
    let mut final_width = 0.0;
    for (k, (r, consistent)) in rows.iter().enumerate() {
        assert!(consistent, "row {} inconsistent", k + 1);
        assert!((r[0] - k as f64 * H).abs() < 1e-12);
        for i in 0..2 {
            let (lo, hi) = (r[1 + 2 * i], r[2 + 2 * i]);
            assert!(
                lo <= truth[k][i] && truth[k][i] <= hi,
                "row {} x{}",
                k + 1,
                i + 1
            );
            // The period box of row k holds σ on [t_k, t_{k+1}]: at t_k, the switch and t_{k+1}.
            let (plo, phi) = (r[5 + 2 * i], r[6 + 2 * i]);
            let mut inside = vec![truth[k][i], mid[k][i]];
            if k + 1 < ROWS {
                inside.push(truth[k + 1][i]);
            }
            for v in inside {
                assert!(
                    plo <= v && v <= phi,
                    "row {} period box of x{}",
                    k + 1,
                    i + 1
                );
            }
        }
        final_width = r[2] - r[1];
    }
    // Informative: the position envelope settles well inside the initial box's width 6.
    assert!(final_width < 1.0, "final position width {final_width}");
    assert!(err.contains("5000 rows, 0 inconsistent"), "{err}");
}

#[test]
fn glitch_of_ten_noise_bounds_is_flagged_at_its_row() {
    let dir = tempfile::tempdir().unwrap();
    let (_, _, csv) = trajectory(Some(2500));
    let data = dir.path().join("meas.csv");
    let out = dir.path().join("env.csv");
    std::fs::write(&data, &csv).unwrap();
    let (code, _, err) = gtrack(&[
        "observe",
        SPEC,
        "--data",
        data.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("inconsistent: row 2500 (t = 2.499)"), "{err}");
    assert!(err.contains("y1 = "), "{err}");
    assert!(err.contains("certify nothing"), "{err}");
    let (_, rows) = envelope(&std::fs::read_to_string(&out).unwrap());
    assert_eq!(
        rows.len(),
        ROWS,
        "the run keeps going after the inconsistency"
    );
    assert!(rows[..2499].iter().all(|(_, c)| *c));
    assert!(!rows[2499].1, "row 2500 must be marked inconsistent");
}

fn bad_input(csv: &str, want: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("meas.csv");
    std::fs::write(&data, csv).unwrap();
    let (code, out, err) = gtrack(&["observe", SPEC, "--data", data.to_str().unwrap()]);
    assert_eq!(code, 2, "{out}{err}");
    for w in want {
        assert!(err.contains(w), "`{w}` not in: {err}");
    }
}

#[test]
fn bad_inputs_exit_2_naming_the_row() {
    bad_input("t,u1\n0,0\n", &["missing column `y1`"]);
    bad_input("t,y1,y1\n0,0,0\n", &["`y1` appears 2 times"]);
    bad_input("t,y1,w\n0,0,0\n", &["unknown column `w`"]);
    let (_, _, csv) = trajectory(None);
    let mut lines: Vec<String> = csv.lines().map(String::from).collect();
    let mut nan = lines.clone();
    nan[7] = "0.006,abc,0".into();
    bad_input(
        &nan.join("\n"),
        &["row 7, column `y1`: `abc` is not a finite number"],
    );
    let mut inf = lines.clone();
    inf[3] = "0.002,inf,0".into();
    bad_input(&inf.join("\n"), &["row 3, column `y1`: `inf`"]);
    let mut short = lines.clone();
    short[5] = "0.004,1".into();
    bad_input(&short.join("\n"), &["row 5: 2 fields, the header has 3"]);
    lines[10] = "0.0094,1,0".into();
    bad_input(
        &lines.join("\n"),
        &["row 10: t = 0.0094 is not on the sampling grid"],
    );
    bad_input("t,y1,u1\n", &["no data rows"]);
}

/// Runs `gtrack observe --data -`, feeding `csv` after the first data row was answered.
#[test]
fn streaming_stdin_flushes_per_row_and_matches_the_file_run() {
    let dir = tempfile::tempdir().unwrap();
    let (_, _, csv) = trajectory(None);
    let data = dir.path().join("meas.csv");
    std::fs::write(&data, &csv).unwrap();
    let (code, from_file, err) = gtrack(&["observe", SPEC, "--data", data.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");

    let mut child = Command::new(env!("CARGO_BIN_EXE_gtrack"))
        .args(["observe", SPEC, "--data", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            tx.send(line.unwrap()).unwrap();
        }
    });
    let mut lines = csv.lines();
    writeln!(
        stdin,
        "{}\n{}",
        lines.next().unwrap(),
        lines.next().unwrap()
    )
    .unwrap();
    stdin.flush().unwrap();
    // The header and the first row arrive while stdin is still open.
    let wait = Duration::from_secs(60);
    let header = rx.recv_timeout(wait).expect("header before end of input");
    let first = rx
        .recv_timeout(wait)
        .expect("first row before end of input");
    for l in lines {
        writeln!(stdin, "{l}").unwrap();
    }
    drop(stdin);
    let status = child.wait().unwrap();
    reader.join().unwrap();
    let mut streamed = vec![header, first];
    streamed.extend(rx.try_iter());
    assert_eq!(status.code(), Some(0));
    assert_eq!(streamed.join("\n") + "\n", from_file);
}

#[test]
fn streaming_glitch_exits_1_and_bad_row_exits_2() {
    let run = |input: String| {
        let mut child = Command::new(env!("CARGO_BIN_EXE_gtrack"))
            .args(["observe", SPEC, "--data", "-"])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut stdin = child.stdin.take().unwrap();
        let feeder = std::thread::spawn(move || {
            // The child may stop reading at a bad row: a broken pipe is expected then.
            let _ = stdin.write_all(input.as_bytes());
        });
        let out = child.wait_with_output().unwrap();
        feeder.join().unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (_, _, glitched) = trajectory(Some(2500));
    let (code, err) = run(glitched);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("inconsistent: row 2500"), "{err}");
    let (_, _, csv) = trajectory(None);
    let mut lines: Vec<String> = csv.lines().map(String::from).collect();
    lines[42] = "0.041,x,0".into();
    let (code, err) = run(lines.join("\n"));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("row 42, column `y1`"), "{err}");
}

/// One step of the triple integrator x1' = x2, x2' = x3, x3' = j over `tau`, exactly for a
/// constant jerk.
fn advance3(x: &mut [f64; 3], j: f64, tau: f64) {
    x[0] += x[1] * tau + 0.5 * x[2] * tau * tau + j * tau.powi(3) / 6.0;
    x[1] += x[2] * tau + 0.5 * j * tau * tau;
    x[2] += j * tau;
}

#[test]
fn two_outputs_with_the_optimized_full_gain_contain_an_exact_trajectory() {
    // examples/specs/chain3-two-outputs-optimized.toml: position and velocity measured
    // (noise ±0.05, ±0.02), jerk Δ ∈ [−1, 1] switching inside every period, no known input.
    const MIMO: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/specs/chain3-two-outputs-optimized.toml"
    );
    let mut rng = Xorshift(0x2545_f491_4f6c_dd1d);
    let mut x = [0.3, -0.4, 0.5];
    let mut truth = Vec::new();
    let mut csv = String::from("t,y1,y2\n");
    for k in 0..2000 {
        let noise = [
            0.05 * (2.0 * rng.next() - 1.0),
            0.02 * (2.0 * rng.next() - 1.0),
        ];
        csv.push_str(&format!(
            "{},{},{}\n",
            k as f64 * H,
            x[0] + noise[0],
            x[1] + noise[1]
        ));
        truth.push(x);
        let split = rng.next();
        let sign = if rng.next() < 0.5 { 1.0 } else { -1.0 };
        advance3(&mut x, sign, split * H);
        advance3(&mut x, -sign, (1.0 - split) * H);
    }
    let dir = tempfile::tempdir().unwrap();
    let (data, out) = (dir.path().join("meas.csv"), dir.path().join("env.csv"));
    std::fs::write(&data, &csv).unwrap();
    let (code, _, err) = gtrack(&[
        "observe",
        MIMO,
        "--data",
        data.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (header, rows) = envelope(&std::fs::read_to_string(&out).unwrap());
    assert_eq!(header.len(), 1 + 6 + 1);
    for (k, (r, consistent)) in rows.iter().enumerate() {
        assert!(consistent, "row {} inconsistent", k + 1);
        for i in 0..3 {
            assert!(
                r[1 + 2 * i] <= truth[k][i] && truth[k][i] <= r[2 + 2 * i],
                "row {} x{}",
                k + 1,
                i + 1
            );
        }
    }
    // Informative: after the transient the velocity is known to within the optimized
    // certified width (0.0649), well below the rank-one design's 1.46.
    let (r, _) = &rows[1999];
    assert!(r[4] - r[3] < 0.1, "velocity width {}", r[4] - r[3]);
}

/// The `<polyline class="line">` curves and the legend names of an SVG, after checking that it
/// parses as XML.
fn svg_curves(path: &std::path::Path) -> (usize, String) {
    let svg = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap_or_else(|e| panic!("{e}"));
    let curves = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("class") == Some("line"))
        .count();
    let text: String = doc
        .descendants()
        .filter(|n| n.is_text())
        .filter_map(|n| n.text())
        .collect::<Vec<_>>()
        .join("|");
    (curves, text)
}

#[test]
fn figure_draws_one_curve_per_state_bound_and_marks_the_glitch() {
    let dir = tempfile::tempdir().unwrap();
    let (_, _, csv) = trajectory(Some(2500));
    let data = dir.path().join("meas.csv");
    std::fs::write(&data, &csv).unwrap();
    let fig = dir.path().join("env.svg");
    let out = dir.path().join("env.csv");
    let (code, _, err) = gtrack(&[
        "observe",
        SPEC,
        "--data",
        data.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--figure",
        fig.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    let (curves, text) = svg_curves(&fig);
    assert_eq!(curves, 2 * 2, "x1_lo, x1_hi, x2_lo, x2_hi");
    for name in [
        "x1_lo",
        "x1_hi",
        "x2_lo",
        "x2_hi",
        "y1 (measured)",
        "inconsistent row",
    ] {
        assert!(text.contains(name), "{name} in {text}");
    }
    assert!(text.contains("(1 inconsistent)"), "{text}");
    // A spec with three states and two outputs, streamed: three panels, six curves.
    let spec3 = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/specs/chain3-two-outputs.toml"
    );
    let rows: String = (0..200)
        .map(|k| format!("{},0,0\n", k as f64 * H))
        .collect();
    let fig3 = dir.path().join("env3.svg");
    let mut child = Command::new(env!("CARGO_BIN_EXE_gtrack"))
        .args([
            "observe",
            spec3,
            "--data",
            "-",
            "--figure",
            fig3.to_str().unwrap(),
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(format!("t,y1,y2\n{rows}").as_bytes())
        .unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0));
    let (curves, text) = svg_curves(&fig3);
    assert_eq!(curves, 2 * 3);
    assert!(
        text.contains("x3_hi") && text.contains("y2 (measured)"),
        "{text}"
    );
    assert!(!text.contains("inconsistent row"), "{text}");
    // An unwritable figure path is bad input, checked before the run.
    let (code, _, err) = gtrack(&[
        "observe",
        SPEC,
        "--data",
        data.to_str().unwrap(),
        "--figure",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--figure"), "{err}");
}

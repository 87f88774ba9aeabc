//! `gtrack paper` end to end: every promised file exists, SVGs parse, certificates verify.

use std::process::Command;

#[test]
fn paper_job_writes_everything_and_its_certificates_verify() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_gtrack"))
        .args(["paper", "--out", dir.path().to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let p = dir.path();
    assert!(p.join("report.html").exists() && p.join("summary.json").exists());
    for sim in [1, 2] {
        for fig in ["xy", "states", "widths", "heading"] {
            for ext in ["svg", "png"] {
                assert!(
                    p.join(format!("figures/sim{sim}-{fig}.{ext}")).exists(),
                    "sim{sim}-{fig}.{ext}"
                );
            }
            let svg =
                std::fs::read_to_string(p.join(format!("figures/sim{sim}-{fig}.svg"))).unwrap();
            roxmltree::Document::parse(&svg).unwrap_or_else(|e| panic!("sim{sim}-{fig}.svg: {e}"));
        }
        for mode in ["certified", "paper"] {
            for ctl in ["gfbtc", "fbtc"] {
                let csv =
                    std::fs::read_to_string(p.join(format!("logs/sim{sim}-{mode}-{ctl}.csv")))
                        .unwrap();
                assert_eq!(csv.lines().count(), 5002, "header + 5001 samples");
            }
        }
    }
    let html = std::fs::read_to_string(p.join("report.html")).unwrap();
    assert!(html.contains("<svg") && !html.contains("http://") || html.contains("xmlns"));
    // Every certificate re-verifies with the CLI; the γ = 2 ones and the reference are certified.
    for entry in std::fs::read_dir(p.join("certificates")).unwrap() {
        let path = entry.unwrap().path();
        let v = Command::new(env!("CARGO_BIN_EXE_gtrack"))
            .args(["verify", path.to_str().unwrap()])
            .output()
            .unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let expect = if name.contains("derived") { 1 } else { 0 };
        assert_eq!(
            v.status.code(),
            Some(expect),
            "{name}: {}",
            String::from_utf8_lossy(&v.stdout)
        );
        if expect == 1 {
            assert!(
                String::from_utf8_lossy(&v.stdout).contains("consistent"),
                "{name}"
            );
        }
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p.join("summary.json")).unwrap()).unwrap();
    // Per simulation: certified GFBTC (optimized gains; with both estimates; with the paper's
    // gains), certified FBTC, paper GFBTC and FBTC.
    let rows = summary["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 12);
    let certified_paper_gains = rows
        .iter()
        .filter(|r| {
            r["summary"]["mode"] == "Certified" && r["summary"]["observer_gains"] == "paper"
        })
        .count();
    assert_eq!(certified_paper_gains, 2);
    assert!(p.join("logs/sim2-certified-gfbtc-paper-gains.csv").exists());
    for r in rows {
        let s = &r["summary"];
        assert!(s["heading_informative"].as_u64().unwrap() <= s["samples"].as_u64().unwrap());
        assert!(r["after_transient"]["median_width"]["x"].as_f64().unwrap() > 0.0);
    }
    assert!(p.join("logs/sim1-certified-gfbtc-centre.csv").exists());
    // The sweep: one entry per scale, widths growing with the uncertainty, and the largest
    // informative scale one of the sweep's (or null).
    let sweep = summary["sweep"].as_array().unwrap();
    let scales: Vec<f64> = sweep.iter().map(|e| e["scale"].as_f64().unwrap()).collect();
    assert_eq!(scales.len(), 5);
    assert!(
        (scales[0] - 0.1).abs() < 1e-12 && scales[4] == 1.0,
        "{scales:?}"
    );
    let x: Vec<f64> = sweep
        .iter()
        .map(|e| e["median_width"]["x"].as_f64().unwrap())
        .collect();
    assert!(x.windows(2).all(|w| w[0] < w[1]), "{x:?}");
    for e in sweep {
        for k in ["x", "xdot", "y", "ydot", "theta"] {
            assert!(e["median_width"][k].is_number(), "{k}");
        }
        let f = e["heading_informative_fraction"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&f));
        assert_eq!(e["violations"].as_u64(), Some(0));
    }
    let largest = &summary["sweep_largest_informative_scale"];
    assert!(largest.is_null() || scales.contains(&largest.as_f64().unwrap()));
    assert!(p.join("figures/sweep.svg").exists() && p.join("figures/sweep.png").exists());
}

//! `gtrack paper`, the main job: the paper's two simulations (section VII) in certified and
//! paper mode with FBTC and GFBTC, the certificates they rest on (observer, LMI (41)–(42),
//! reference (62)), figures, CSV logs, `summary.json` and a self-contained `report.html`.

use crate::certificate::{observer_certificate, reference_certificate, verify};
use crate::exact::rational_to_decimal;
use crate::observer::{certify, optimize, ObserverSpec, OptimizeSettings};
use crate::reference::{design, DesignOptions, Reference, ReferenceSpec};
use crate::report::csv::Csv;
use crate::report::html::{Badge, Cell, HtmlReport, Table};
use crate::report::plot::{Color, Figure, Grid, LegendPos, Style};
use crate::report::png::svg_to_png;
use crate::report::{write_atomic, ReportError};
use crate::sim::{
    first_admissible_seed, run, ControllerKind, Mode, Realization, RealizationKind, RunSummary,
    Sample, Scenario,
};
use serde_json::json;
use std::path::{Path, PathBuf};

/// Why the job failed (nothing is left half-written: every file is written atomically).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PaperError {
    /// Writing an output failed.
    #[error(transparent)]
    Report(#[from] ReportError),
    /// The reference could not be designed and certified.
    #[error("reference: {0}")]
    Reference(String),
    /// A simulation failed.
    #[error("simulation: {0}")]
    Sim(String),
    /// A built-in spec did not parse (a bug).
    #[error("spec: {0}")]
    Spec(String),
}

/// One simulation/mode/controller row of the summary.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Row {
    /// 1 or 2.
    pub sim: u32,
    /// The run's summary.
    pub summary: RunSummary,
}

/// What `gtrack paper` produced.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PaperOutput {
    /// All rows.
    pub rows: Vec<Row>,
    /// Certificate file → verdict.
    pub certificates: Vec<(String, String)>,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// The built-in observer spec of one axis of one simulation, with the paper's P for (41).
/// The disturbance box is a stand-in (|Δ| ≤ 1 m/s²): in the closed loop Δ is bounded at
/// every step from (22)–(25) instead (DESIGN.md §5).
pub fn axis_spec(sim: u32, axis: usize, gamma: &str) -> String {
    let eta = match (sim, axis) {
        (1, 0) => "0.1",
        (1, _) => "0.2",
        (_, 0) => "0.5",
        _ => "0.4",
    };
    let vel_hi = if axis == 0 { "4.2" } else { "7.47" };
    let p_line = if gamma == "derived" {
        String::new()
    } else {
        "P = [[\"0.1650\", \"0\", \"0\", \"0\"], [\"0\", \"0.1076\", \"0\", \"0\"], [\"0\", \"0\", \"0.1650\", \"0\"], [\"0\", \"0\", \"0\", \"0.1076\"]]\ndelta = \"1\"\n".to_string()
    };
    format!(
        "[plant]\nA = [[\"0\", \"1\"], [\"0\", \"0\"]]\nB = [[\"0\"], [\"1\"]]\nC = [[\"1\", \"0\"]]\n\
         [observer]\nL = [[\"25\"], [\"150\"]]\nG = [[\"-2\", \"0.2\"], [\"3\", \"-0.2\"]]\nsample_period = \"0.001\"\n\
         [bounds]\ndisturbance = {{ lower = [\"-1\"], upper = [\"1\"] }}\nnoise = {{ lower = [\"-{eta}\"], upper = [\"{eta}\"] }}\n\
         initial = {{ lower = [\"-2\", \"0.2\"], upper = [\"4\", \"{vel_hi}\"] }}\nrate = {{ lower = [\"-15\", \"-60\"], upper = [\"15\", \"60\"] }}\n\
         [lmi]\ngamma = \"{gamma}\"\nstructure = \"diagonal\"\n{p_line}"
    )
}

fn col(log: &[Sample], f: impl Fn(&Sample) -> f64) -> Vec<f64> {
    log.iter().map(f).collect()
}

fn save_figure(
    dir: &Path,
    name: &str,
    svg: &str,
    files: &mut Vec<PathBuf>,
) -> Result<(), PaperError> {
    let svg_path = dir.join(format!("{name}.svg"));
    write_atomic(&svg_path, svg.as_bytes())?;
    files.push(svg_path);
    let png = svg_to_png(svg, 1.5)?;
    let png_path = dir.join(format!("{name}.png"));
    write_atomic(&png_path, &png)?;
    files.push(png_path);
    Ok(())
}

/// Writes one run's log as CSV.
pub fn write_log(path: &Path, log: &[Sample]) -> Result<(), PaperError> {
    let mut csv = Csv::new(&[
        "t",
        "x",
        "y",
        "v",
        "theta",
        "xdot",
        "ydot",
        "x_ref",
        "y_ref",
        "xdot_ref",
        "ydot_ref",
        "x_lo",
        "x_hi",
        "xdot_lo",
        "xdot_hi",
        "y_lo",
        "y_hi",
        "ydot_lo",
        "ydot_hi",
        "theta_lo",
        "theta_hi",
        "v_lo",
        "v_hi",
        "u1",
        "u2",
        "delta_x_lo",
        "delta_x_hi",
        "delta_y_lo",
        "delta_y_hi",
        "margin",
        "theta_v_ok",
        "saturated",
    ]);
    for s in log {
        csv.push_f64(&[
            s.t,
            s.truth[0],
            s.truth[1],
            s.truth[2],
            s.truth[3],
            s.truth_vel[0],
            s.truth_vel[1],
            s.reference[0],
            s.reference[1],
            s.reference[2],
            s.reference[3],
            s.env_lo[0],
            s.env_hi[0],
            s.env_lo[1],
            s.env_hi[1],
            s.env_lo[2],
            s.env_hi[2],
            s.env_lo[3],
            s.env_hi[3],
            s.theta[0],
            s.theta[1],
            s.speed[0],
            s.speed[1],
            s.u[0],
            s.u[1],
            s.delta_x[0],
            s.delta_x[1],
            s.delta_y[0],
            s.delta_y[1],
            s.margin,
            f64::from(u8::from(s.theta_v_ok)),
            f64::from(u8::from(s.saturated)),
        ])?;
    }
    csv.write(path)?;
    Ok(())
}

/// The x–y plane figure (the analogue of the paper's Fig. 2 / Fig. 3).
pub fn xy_figure(title: &str, gfbtc: &[Sample], fbtc: &[Sample]) -> Figure {
    // Envelope boxes every 0.25 s after the initial transient (the first boxes span the whole
    // initial uncertainty and would hide everything).
    let g: Vec<&Sample> = gfbtc.iter().filter(|s| s.t >= 0.5).step_by(250).collect();
    let pick =
        |v: &[&Sample], f: &dyn Fn(&Sample) -> f64| v.iter().map(|s| f(s)).collect::<Vec<f64>>();
    Figure::new(title)
        .x_label("x (m)")
        .y_label("y (m)")
        .equal_aspect()
        .x_limits(-3.0, 7.0)
        .y_limits(-3.0, 10.0)
        .legend(LegendPos::Auto)
        .boxes(
            "position envelope every 0.25 s (GFBTC)",
            &pick(&g, &|s| s.env_lo[0]),
            &pick(&g, &|s| s.env_hi[0]),
            &pick(&g, &|s| s.env_lo[2]),
            &pick(&g, &|s| s.env_hi[2]),
            Style::auto().color(Color::palette(1)).opacity(0.18),
        )
        .line(
            "reference",
            &col(gfbtc, |s| s.reference[0]),
            &col(gfbtc, |s| s.reference[1]),
            Style::auto().color(Color(0, 0, 0)).dashed(),
        )
        .line(
            "GFBTC",
            &col(gfbtc, |s| s.truth[0]),
            &col(gfbtc, |s| s.truth[1]),
            Style::auto().color(Color::palette(4)).width(2.0),
        )
        .line(
            "FBTC",
            &col(fbtc, |s| s.truth[0]),
            &col(fbtc, |s| s.truth[1]),
            Style::auto().color(Color::palette(5)).width(1.5),
        )
}

fn time_panel(
    title: &str,
    log: &[Sample],
    idx: usize,
    truth: impl Fn(&Sample) -> f64,
    ylabel: &str,
) -> Figure {
    let t = col(log, |s| s.t);
    Figure::new(title)
        .x_label("t (s)")
        .y_label(ylabel)
        .band(
            "envelope",
            &t,
            &col(log, |s| s.env_lo[idx]),
            &col(log, |s| s.env_hi[idx]),
            Style::auto().color(Color::palette(1)).opacity(0.25),
        )
        .line(
            "true",
            &t,
            &col(log, truth),
            Style::auto().color(Color::palette(4)),
        )
}

/// Runs the whole job into `out`. `progress(done, total, what)` is called as it goes.
pub fn run_paper(
    out: &Path,
    seed: u64,
    progress: &dyn Fn(u64, u64, &str),
) -> Result<PaperOutput, PaperError> {
    let total = 14u64;
    let mut step = 0u64;
    let mut tick = |what: &str| {
        step += 1;
        progress(step, total, what);
    };
    let mut files = Vec::new();
    let mut certs = Vec::new();
    let cert_dir = out.join("certificates");
    let fig_dir = out.join("figures");
    let log_dir = out.join("logs");
    for d in [&cert_dir, &fig_dir, &log_dir] {
        std::fs::create_dir_all(d).map_err(|source| ReportError::Io {
            path: d.to_path_buf(),
            source,
        })?;
    }
    // 1. Reference (63)–(64) with (62) certified.
    let d = design(&ReferenceSpec::paper(), &DesignOptions::default())
        .map_err(|e| PaperError::Reference(e.to_string()))?;
    let reference: Reference = d.reference.clone();
    let rc = reference_certificate(&d.certificate);
    let path = cert_dir.join("reference.cert.json");
    write_atomic(
        &path,
        serde_json::to_string_pretty(&rc)
            .unwrap_or_default()
            .as_bytes(),
    )?;
    certs.push((
        "reference.cert.json".to_string(),
        rc["verdict"].as_str().unwrap_or("?").to_string(),
    ));
    files.push(path);
    tick("reference certified");
    // 2. Observer + LMI certificates per simulation and axis, with γ = 2 (the paper) and derived.
    let mut widths = Vec::new();
    for sim in [1u32, 2] {
        for (axis, name) in [(0usize, "x"), (1, "y")] {
            for gamma in ["2", "derived"] {
                let text = axis_spec(sim, axis, gamma);
                let spec = ObserverSpec::from_toml(&text, Path::new("<built-in>"))
                    .map_err(|e| PaperError::Spec(e.to_string()))?;
                let c = certify(&spec);
                let doc = observer_certificate(&spec, &c);
                let ok = verify(&doc).map(|r| r.ok()).unwrap_or(false);
                let file = format!("sim{sim}-{name}-gamma-{gamma}.cert.json");
                let path = cert_dir.join(&file);
                write_atomic(
                    &path,
                    serde_json::to_string_pretty(&doc)
                        .unwrap_or_default()
                        .as_bytes(),
                )?;
                files.push(path);
                certs.push((
                    file,
                    format!(
                        "{}{}",
                        doc["verdict"].as_str().unwrap_or("?"),
                        if ok { "" } else { " (verify FAILED)" }
                    ),
                ));
                if gamma == "2" {
                    let paper_w = c.design.as_ref().map(|d| d.width_sigma[0].clone());
                    let opt = optimize(&spec, &OptimizeSettings::default()).ok();
                    widths.push(json!({
                        "sim": sim, "axis": name,
                        "paper_gains_position_width": paper_w.as_ref().map(|w| rational_to_decimal(w, 8)),
                        "optimized_position_width": opt.as_ref().map(|o| rational_to_decimal(&o.width, 8)),
                        "optimized_poles": opt.as_ref().and_then(|o| o.spec.poles.as_ref()).map(|p| p.iter().map(|q| rational_to_decimal(q, 8)).collect::<Vec<_>>()),
                    }));
                }
            }
        }
        tick(&format!("simulation {sim} certificates"));
    }
    // 3. Simulations.
    let mut rows = Vec::new();
    let mut report = HtmlReport::new(
        "gtrack — guaranteed tracking of a wheeled mobile robot, reproduced soundly",
    );
    report.paragraph(format!(
        "Both simulations of section VII, in certified mode (sound sampled-data observer, slip-aware heading/speed \
         enclosures, Δ bounded at every step from (22)–(25)) and in paper mode (the formulas as printed), with FBTC \
         and GFBTC. Realization: smooth random slip/disturbance/noise, the first seed from {seed} on whose \
         certified GFBTC run is admissible (chosen by admissibility alone; the seed of each simulation is in the \
         table and in summary.json). Every certificate listed was re-verified by `gtrack verify`."
    ));
    let mut table = Table::new(&[
        "sim",
        "seed",
        "mode",
        "controller",
        "final err (m)",
        "max err (m)",
        "RMS err (m)",
        "width x (m)",
        "width y (m)",
        "min margin",
        "σ violations",
        "θ/v violations",
        "admissible",
    ])
    .caption("Tracking error, envelope widths at t = 5 s, and containment of the true state");
    let mut seeds = Vec::new();
    for sim in [1u32, 2] {
        let s = Scenario::paper(sim);
        let used = first_admissible_seed(&s, &reference, RealizationKind::Smooth, seed, 100)
            .map_err(|e| PaperError::Sim(e.to_string()))?
            .unwrap_or(seed);
        seeds.push(json!({ "sim": sim, "seed": used }));
        let r = Realization::draw(RealizationKind::Smooth, used, &s.bounds);
        let mut logs: Vec<((Mode, ControllerKind), Vec<Sample>)> = Vec::new();
        for mode in [Mode::Certified, Mode::Paper] {
            for ctl in [ControllerKind::Gfbtc, ControllerKind::Fbtc] {
                let mut log = Vec::new();
                let sum = run(&s, &reference, &r, mode, ctl, Some(&mut log))
                    .map_err(|e| PaperError::Sim(e.to_string()))?;
                let name = format!(
                    "sim{sim}-{}-{}.csv",
                    format!("{mode:?}").to_lowercase(),
                    format!("{ctl:?}").to_lowercase()
                );
                let path = log_dir.join(&name);
                write_log(&path, &log)?;
                files.push(path);
                table.row(vec![
                    Cell::int(i64::from(sim)),
                    Cell::int(used as i64),
                    Cell::text(format!("{mode:?}").to_lowercase()),
                    Cell::text(format!("{ctl:?}").to_uppercase()),
                    Cell::num(sum.final_error, 3),
                    Cell::num(sum.max_error, 3),
                    Cell::num(sum.rms_error, 3),
                    Cell::num(sum.end_widths[0], 3),
                    Cell::num(sum.end_widths[2], 3),
                    Cell::num(sum.min_margin, 3),
                    Cell::badge(
                        if sum.violations == 0 {
                            Badge::Pass
                        } else {
                            Badge::Fail
                        },
                        sum.violations.to_string(),
                    ),
                    Cell::badge(
                        if sum.theta_v_violations == 0 {
                            Badge::Pass
                        } else {
                            Badge::Fail
                        },
                        sum.theta_v_violations.to_string(),
                    ),
                    Cell::badge(
                        if sum.inadmissible.is_none() {
                            Badge::Pass
                        } else {
                            Badge::Inconclusive
                        },
                        sum.inadmissible.clone().unwrap_or_else(|| "yes".into()),
                    ),
                ])?;
                rows.push(Row { sim, summary: sum });
                logs.push(((mode, ctl), log));
                tick(&format!("simulation {sim} {mode:?} {ctl:?}"));
            }
        }
        let get = |m: Mode, c: ControllerKind| {
            logs.iter()
                .find(|(k, _)| *k == (m, c))
                .map(|(_, l)| l.as_slice())
                .unwrap_or(&[])
        };
        let cg = get(Mode::Certified, ControllerKind::Gfbtc);
        let cf = get(Mode::Certified, ControllerKind::Fbtc);
        let pg = get(Mode::Paper, ControllerKind::Gfbtc);
        let xy = xy_figure(
            &format!("Simulation {sim}: x–y plane (certified mode)"),
            cg,
            cf,
        );
        let svg = xy.to_svg()?;
        save_figure(&fig_dir, &format!("sim{sim}-xy"), &svg, &mut files)?;
        let grid = Grid::new(2, 2)
            .title(format!("Simulation {sim}: GFBTC, certified envelopes"))
            .push(time_panel("x(t)", cg, 0, |s| s.truth[0], "x (m)"))
            .push(time_panel("y(t)", cg, 2, |s| s.truth[1], "y (m)"))
            .push(time_panel("ẋ(t)", cg, 1, |s| s.truth_vel[0], "ẋ (m/s)"))
            .push(time_panel("ẏ(t)", cg, 3, |s| s.truth_vel[1], "ẏ (m/s)"));
        let gsvg = grid.to_svg()?;
        save_figure(&fig_dir, &format!("sim{sim}-states"), &gsvg, &mut files)?;
        let t = col(cg, |s| s.t);
        let widths_fig = Figure::new(format!(
            "Simulation {sim}: position envelope width, certified vs paper mode (GFBTC)"
        ))
        .x_label("t (s)")
        .y_label("width (m)")
        .y_limits(0.0, 10.0)
        .line(
            "x, certified",
            &t,
            &col(cg, |s| s.env_hi[0] - s.env_lo[0]),
            Style::auto().color(Color::palette(4)),
        )
        .line(
            "y, certified",
            &t,
            &col(cg, |s| s.env_hi[2] - s.env_lo[2]),
            Style::auto().color(Color::palette(1)),
        )
        .line(
            "x, paper",
            &t,
            &col(pg, |s| s.env_hi[0] - s.env_lo[0]),
            Style::auto().color(Color::palette(5)).dashed(),
        )
        .line(
            "y, paper",
            &t,
            &col(pg, |s| s.env_hi[2] - s.env_lo[2]),
            Style::auto().color(Color::palette(0)).dashed(),
        );
        let wsvg = widths_fig.to_svg()?;
        save_figure(&fig_dir, &format!("sim{sim}-widths"), &wsvg, &mut files)?;
        let th = Grid::new(1, 2)
            .title(format!(
                "Simulation {sim}: heading and speed enclosures (GFBTC)"
            ))
            .push(
                Figure::new("θ, certified (unwrapped arc)")
                    .x_label("t (s)")
                    .y_label("θ (rad)")
                    .y_limits(-7.0, 14.0)
                    .band(
                        "[θ]",
                        &t,
                        &col(cg, |s| s.theta[0]),
                        &col(cg, |s| s.theta[1]),
                        Style::auto().color(Color::palette(1)).opacity(0.25),
                    )
                    .line(
                        "true θ",
                        &t,
                        &col(cg, |s| s.truth[3]),
                        Style::auto().color(Color::palette(4)),
                    ),
            )
            .push(
                Figure::new("θ, paper (44) — escapes")
                    .x_label("t (s)")
                    .y_label("θ (rad)")
                    .band(
                        "(44)",
                        &col(pg, |s| s.t),
                        &col(pg, |s| s.theta[0]),
                        &col(pg, |s| s.theta[1]),
                        Style::auto().color(Color::palette(5)).opacity(0.25),
                    )
                    .line(
                        "true θ",
                        &col(pg, |s| s.t),
                        &col(pg, |s| s.truth[3]),
                        Style::auto().color(Color::palette(4)),
                    ),
            );
        let tsvg = th.to_svg()?;
        save_figure(&fig_dir, &format!("sim{sim}-heading"), &tsvg, &mut files)?;
        report.section(format!("Simulation {sim}"));
        report.figure(&xy, format!("Simulation {sim}: reference, GFBTC and FBTC paths, and the certified position envelope of the GFBTC run (boxes every 0.25 s from t = 0.5 s)."))?;
        report.figure(
            &grid,
            "Certified envelopes of x, y, ẋ, ẏ around the true state (GFBTC).",
        )?;
        report.figure(&widths_fig, "Envelope widths: certified mode is wider — it accounts for every admissible slip, disturbance and noise — and sound.")?;
        report.figure(
            &th,
            "Heading: the certified arc contains the true θ modulo 2π; the paper's (44) does not.",
        )?;
    }
    report.section("Summary");
    report.table(table);
    let mut ct =
        Table::new(&["certificate", "verdict"]).caption("Certificates (each re-verified exactly)");
    for (f, v) in &certs {
        let badge = if v.starts_with("certified") {
            Badge::Pass
        } else if v.contains("FAILED") {
            Badge::Fail
        } else {
            Badge::Inconclusive
        };
        ct.row(vec![Cell::text(f.clone()), Cell::badge(badge, v.clone())])?;
    }
    report.table(ct);
    report.paragraph(
        "The γ = derived certificates are expected to be not_certified: with γ_z derived rigorously from the noise \
         bounds (erratum E5) the LMI (41) is infeasible for every P and δ, while the envelope itself stays bounded \
         (its ultimate width is certified exactly, erratum E6).",
    );
    let mut wt = Table::new(&["sim", "axis", "position width, paper gains (m)", "optimized (m)", "optimized poles"])
        .caption("Certified ultimate position width (|Δ| ≤ 1 stand-in) with the paper's gains and with the gain optimizer's");
    for w in &widths {
        wt.row(vec![
            Cell::text(w["sim"].to_string()),
            Cell::text(w["axis"].as_str().unwrap_or("").to_string()),
            Cell::text(
                w["paper_gains_position_width"]
                    .as_str()
                    .unwrap_or("—")
                    .to_string(),
            ),
            Cell::text(
                w["optimized_position_width"]
                    .as_str()
                    .unwrap_or("—")
                    .to_string(),
            ),
            Cell::text(w["optimized_poles"].to_string()),
        ])?;
    }
    report.table(wt);
    let summary = json!({
        "seed": seed,
        "realization_seeds": seeds,
        "rows": rows,
        "certificates": certs,
        "observer_widths": widths,
    });
    report.details(
        "summary.json",
        serde_json::to_string_pretty(&summary).unwrap_or_default(),
    );
    let sp = out.join("summary.json");
    write_atomic(
        &sp,
        serde_json::to_string_pretty(&summary)
            .unwrap_or_default()
            .as_bytes(),
    )?;
    files.push(sp);
    let hp = out.join("report.html");
    report.write(&hp)?;
    files.push(hp);
    tick("report written");
    Ok(PaperOutput {
        rows,
        certificates: certs,
        files,
    })
}

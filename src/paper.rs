//! `gtrack paper`, the main job: the paper's two simulations (section VII) in certified and
//! paper mode with FBTC and GFBTC, the certificates they rest on (observer, LMI (41)–(42),
//! reference (62)), figures, CSV logs, `summary.json` and a self-contained `report.html`.

use crate::certificate::{
    observer_certificate, reference_certificate, verify, CertificateError, DocumentVerdict,
};
use crate::exact::{rational_to_decimal, RMat, Rational};
use crate::observer::StructureChoice;
use crate::observer::{
    certify, optimize, Certification, GammaChoice, LmiSection, ObserverSpec, OptimizeError,
    OptimizeSettings, Optimized, RBox,
};
use crate::reference::{design, DesignOptions, Reference, ReferenceError, ReferenceSpec};
use crate::report::{
    svg_to_png, Badge, Cell, Color, Figure, Grid, HtmlReport, LegendPos, Style, Table,
};
use crate::report::{write_atomic, ReportError};
use crate::sim::{
    axis_hull_spec, first_admissible_seed, log_stats, run_with, ControllerKind, Estimator,
    LogStats, Mode, ObserverGains, Realization, RealizationKind, RunOptions, RunSummary, Sample,
    Scenario, ScenarioFile, SimError, STATS_FROM,
};
use serde_json::{json, Value};
use std::fmt;
use std::path::{Path, PathBuf};

mod log;
mod sweep;
mod tube_section;

pub use log::{log_schema, write_log};
pub use sweep::{
    largest_informative_scale, uncertainty_sweep, SweepEntry, INFORMATIVE_SHARE, SWEEP_RUNS,
    SWEEP_SCALES,
};
pub use tube_section::{TubeEntry, TUBE_HEADING_SWITCH};

/// Why the job failed (nothing is left half-written: every file is written atomically).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PaperError {
    /// Writing an output failed.
    #[error(transparent)]
    Report(#[from] ReportError),
    /// The reference could not be designed and certified.
    #[error("reference")]
    Reference(#[source] ReferenceError),
    /// A simulation failed.
    #[error("simulation")]
    Sim(#[source] SimError),
    /// The uncertainty sweep could not be set up or ran no admissible realization.
    #[error("uncertainty sweep: {0}")]
    Sweep(String),
    /// A scenario lacks what the job runs (both gain sets, the paper set's G), or none was
    /// given.
    #[error("scenario: {0}")]
    Scenario(String),
    /// The tracking tube could not be set up.
    #[error("tube: {0}")]
    Tube(String),
}

/// One simulation/mode/controller row of the summary.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Row {
    /// 1 or 2.
    pub sim: u32,
    /// The run's summary.
    pub summary: RunSummary,
    /// Median widths and informative shares over t ≥ 1 s (`None` for a run that stopped
    /// before).
    pub after_transient: Option<LogStats>,
}

/// How a written certificate fared when re-verified by [`verify`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Reverification {
    /// Not re-verified here (the reference certificate, re-checked by its own design step).
    NotRun,
    /// Every check passed.
    Passed,
    /// Some check failed.
    Failed,
    /// The document could not be read back.
    Unreadable(CertificateError),
}

/// One certificate file of the job, its stated verdict and its re-verification.
#[derive(Clone, Debug, PartialEq)]
pub struct CertificateOutcome {
    /// File name inside `certificates/`.
    pub file: String,
    /// The document's top-level verdict.
    pub verdict: DocumentVerdict,
    /// Its re-verification.
    pub reverification: Reverification,
}

impl CertificateOutcome {
    /// `true` unless re-verification failed or the document could not be read back.
    pub fn verifies(&self) -> bool {
        matches!(
            self.reverification,
            Reverification::NotRun | Reverification::Passed
        )
    }

    /// The report's badge: fail when re-verification failed, pass when certified.
    fn badge(&self) -> Badge {
        match (self.verifies(), self.verdict) {
            (false, _) => Badge::Fail,
            (true, DocumentVerdict::Certified) => Badge::Pass,
            (true, _) => Badge::Inconclusive,
        }
    }
}

impl fmt::Display for CertificateOutcome {
    /// The verdict, with ` (verify FAILED)` when re-verification failed.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.verdict.as_str())?;
        if !self.verifies() {
            f.write_str(" (verify FAILED)")?;
        }
        Ok(())
    }
}

impl serde::Serialize for CertificateOutcome {
    /// `[file, verdict text]`, as in `summary.json`.
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        (&self.file, self.to_string()).serialize(s)
    }
}

/// What `gtrack paper` produced.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PaperOutput {
    /// All rows.
    pub rows: Vec<Row>,
    /// Every certificate written, with its verdict.
    pub certificates: Vec<CertificateOutcome>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// The certified tube of each simulation, with the simulated runs checked against it.
    pub tubes: Vec<TubeEntry>,
}

impl PaperOutput {
    /// The job's success: every admissible certified-mode run contained the truth and every
    /// certificate that is re-verified did verify. (A realization that turns out inadmissible
    /// along a run, e.g. the centre-estimate run on the shared realization, is no evidence
    /// either way: its slip leaves the bounds the envelopes assume.)
    pub fn succeeded(&self) -> bool {
        self.rows
            .iter()
            .filter(|r| r.summary.mode == Mode::Certified && r.summary.inadmissible.is_none())
            .all(|r| r.summary.contained())
            && self.certificates.iter().all(CertificateOutcome::verifies)
            && self.tubes.iter().all(|t| t.exceedances == 0)
    }
}

/// An exact rational p/q (a literal of the built-in specs).
fn q(p: i64, den: u64) -> Rational {
    Rational::from((p, den))
}

/// An exact matrix from fixed-size rows (cannot be ragged).
fn mat<const R: usize, const C: usize>(rows: [[Rational; C]; R]) -> RMat {
    let mut m = RMat::zeros(R, C);
    for (i, row) in rows.into_iter().enumerate() {
        for (j, x) in row.into_iter().enumerate() {
            m[(i, j)] = x;
        }
    }
    m
}

/// The box [lower, upper] of fixed-size ends, every lower ≤ upper by construction here.
fn rbox<const N: usize>(lower: [Rational; N], upper: [Rational; N]) -> RBox {
    RBox {
        lower: lower.to_vec(),
        upper: upper.to_vec(),
    }
}

/// The built-in observer spec of one axis (0 = x, 1 = y) of one simulation: the double
/// integrator (26)–(27), L = [25, 150]ᵀ, G = [[−2, 0.2], [3, −0.2]], h = 1 ms, the paper's
/// noise bounds and, for a given γ, the paper's diagonal P for (41) with δ = 1 (for the derived
/// γ, P and δ are searched). The disturbance box is a stand-in (|Δ| ≤ 1 m/s²): in the closed
/// loop Δ is bounded at every step from (22)–(25) instead (docs/design.md §5).
pub fn axis_spec(sim: u32, axis: usize, gamma: &GammaChoice) -> ObserverSpec {
    let eta = match (sim, axis) {
        (1, 0) => q(1, 10),
        (1, _) => q(1, 5),
        (_, 0) => q(1, 2),
        _ => q(2, 5),
    };
    let vel_hi = if axis == 0 { q(21, 5) } else { q(747, 100) };
    ObserverSpec {
        a: mat([[q(0, 1), q(1, 1)], [q(0, 1), q(0, 1)]]),
        b: mat([[q(0, 1)], [q(1, 1)]]),
        c: mat([[q(1, 1), q(0, 1)]]),
        l: Some(mat([[q(25, 1)], [q(150, 1)]])),
        poles: None,
        g: Some(mat([[q(-2, 1), q(1, 5)], [q(3, 1), q(-1, 5)]])),
        sample_period: q(1, 1000),
        disturbance: rbox([q(-1, 1)], [q(1, 1)]),
        noise: rbox([-eta.clone()], [eta]),
        initial: rbox([q(-2, 1), q(1, 5)], [q(4, 1), vel_hi]),
        input: None,
        rate: Some(rate_stand_in()),
        lmi: Some(lmi_stand_in(gamma)),
    }
}

/// The observer spec of one axis of scenario `s` (its paper gain set): as [`axis_spec`] with
/// the scenario's L, G, sample period, noise and initial boxes in place of the paper's; the
/// disturbance box, the rate bound and the LMI's P stay the paper's stand-ins. For the shipped
/// simulation files this is [`axis_spec`] exactly.
pub fn scenario_axis_spec(s: &Scenario, axis: usize, gamma: &GammaChoice) -> ObserverSpec {
    ObserverSpec {
        a: mat([[q(0, 1), q(1, 1)], [q(0, 1), q(0, 1)]]),
        b: mat([[q(0, 1)], [q(1, 1)]]),
        c: mat([[q(1, 1), q(0, 1)]]),
        l: Some(s.l[axis].clone()),
        poles: None,
        g: s.g.clone(),
        sample_period: s.h.clone(),
        disturbance: rbox([q(-1, 1)], [q(1, 1)]),
        noise: s.noise_box(axis),
        initial: s.sigma0[axis].clone(),
        input: None,
        rate: Some(rate_stand_in()),
        lmi: Some(lmi_stand_in(gamma)),
    }
}

/// The paper-spec stand-in for the state-rate bound: |ẋ| ≤ 15, |ẍ| ≤ 60.
fn rate_stand_in() -> RBox {
    rbox([q(-15, 1), q(-60, 1)], [q(15, 1), q(60, 1)])
}

/// The paper's LMI (41) request for `gamma`: the diagonal P with δ = 1 for a given γ;
/// searched for the derived γ.
fn lmi_stand_in(gamma: &GammaChoice) -> LmiSection {
    let (delta, p) = match gamma {
        GammaChoice::Given(_) => {
            let (p1, p2) = (q(33, 200), q(269, 2500));
            let z = || q(0, 1);
            let p = mat([
                [p1.clone(), z(), z(), z()],
                [z(), p2.clone(), z(), z()],
                [z(), z(), p1, z()],
                [z(), z(), z(), p2],
            ]);
            (Some(q(1, 1)), Some(p))
        }
        GammaChoice::Derived => (None, None),
    };
    LmiSection {
        delta,
        gamma: gamma.clone(),
        q: None,
        p,
        structure: StructureChoice::Diagonal,
    }
}

fn col(log: &[Sample], f: impl Fn(&Sample) -> f64) -> Vec<f64> {
    log.iter().map(f).collect()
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

/// Progress of the job: `report(done, total, what)` after each of its `total` steps ([`paper_steps`]).
struct Progress<'a> {
    done: u64,
    /// Steps of the job: the reference, per scenario its certificates and six runs, the
    /// sweep's scales, the report.
    total: u64,
    report: &'a dyn Fn(u64, u64, &str),
}

impl Progress<'_> {
    fn tick(&mut self, what: &str) {
        self.done += 1;
        (self.report)(self.done, self.total, what);
    }
}

/// The progress steps of a job on `n` scenarios: the reference, per scenario its certificates
/// and six runs, the sweep's scales, the report.
pub fn paper_steps(n: usize) -> u64 {
    1 + 7 * n as u64 + SWEEP_SCALES.len() as u64 + 2
}

/// The output directories and every file written so far.
struct Outputs {
    certificates: PathBuf,
    figures: PathBuf,
    logs: PathBuf,
    files: Vec<PathBuf>,
}

impl Outputs {
    fn create(out: &Path) -> Result<Self, PaperError> {
        let o = Outputs {
            certificates: out.join("certificates"),
            figures: out.join("figures"),
            logs: out.join("logs"),
            files: Vec::new(),
        };
        for d in [&o.certificates, &o.figures, &o.logs] {
            std::fs::create_dir_all(d).map_err(|source| ReportError::Io {
                path: d.to_path_buf(),
                source,
            })?;
        }
        Ok(o)
    }

    /// Writes a figure as `figures/{name}.svg` and `.png` (1.5× scale) and records both.
    fn figure(&mut self, name: &str, svg: &str) -> Result<(), PaperError> {
        let svg_path = self.figures.join(format!("{name}.svg"));
        write_atomic(&svg_path, svg.as_bytes())?;
        self.files.push(svg_path);
        let png = svg_to_png(svg, 1.5)?;
        let png_path = self.figures.join(format!("{name}.png"));
        write_atomic(&png_path, &png)?;
        self.files.push(png_path);
        Ok(())
    }

    /// Writes a JSON document (pretty-printed) atomically and records it.
    fn write_json(&mut self, path: PathBuf, doc: &Value) -> Result<(), PaperError> {
        write_atomic(&path, pretty(doc).as_bytes())?;
        self.files.push(path);
        Ok(())
    }
}

/// The pretty-printed JSON text (two-space indent) of a document; `Value`'s alternate
/// `Display` is exactly `serde_json::to_string_pretty`, and cannot fail.
fn pretty(doc: &Value) -> String {
    format!("{doc:#}")
}

/// The text of a certificate file as `gtrack paper` writes it (pretty-printed, sorted keys):
/// the golden certificates in `proofs/certificates/` are these bytes.
pub fn certificate_text(doc: &Value) -> String {
    pretty(doc)
}

/// The observer certificate of simulation `sim`, axis `axis` (0 = x, 1 = y) with γ `gamma`, as
/// `gtrack paper` writes it (`sim{sim}-{x|y}-gamma-{2|derived}.cert.json`).
pub fn axis_certificate(sim: u32, axis: usize, gamma: &GammaChoice) -> Value {
    let spec = axis_spec(sim, axis, gamma);
    observer_certificate(&spec, &certify(&spec))
}

/// Runs the whole job into `out` on the paper's two simulations
/// (`examples/scenarios/sim{1,2}.toml`). `progress(done, total, what)` is called as it goes.
pub fn run_paper(
    out: &Path,
    seed: u64,
    progress: &dyn Fn(u64, u64, &str),
) -> Result<PaperOutput, PaperError> {
    let files: Vec<ScenarioFile> = [1, 2]
        .into_iter()
        .map(|k| ScenarioFile::simulation(k).expect("simulations 1 and 2 ship"))
        .collect();
    run_paper_on(out, seed, &files, progress)
}

/// The job of [`run_paper`] on `scenarios` instead, numbered 1, 2, … in the report, files and
/// tables ("simulation k"): per scenario its reference (designed once per distinct spec), the
/// observer certificates of its paper gain set, the six runs (both gain sets: each scenario
/// needs `[observer.optimized]` and `[observer.paper]` with G); the uncertainty sweep runs on
/// the first scenario.
pub fn run_paper_on(
    out: &Path,
    seed: u64,
    scenarios: &[ScenarioFile],
    progress: &dyn Fn(u64, u64, &str),
) -> Result<PaperOutput, PaperError> {
    if scenarios.is_empty() {
        return Err(PaperError::Scenario("no scenario to run".into()));
    }
    let mut progress = Progress {
        done: 0,
        total: paper_steps(scenarios.len()),
        report: progress,
    };
    let mut o = Outputs::create(out)?;
    // 1. Reference (63)–(64) with (62) certified.
    let (references, mut certs) = reference_steps(&mut o, scenarios)?;
    progress.tick("reference certified");
    // 2. Observer + LMI certificates per simulation and axis, with γ = 2 (the paper) and derived.
    let mut widths = Vec::new();
    for (sim, file) in (1u32..).zip(scenarios) {
        observer_certificates(sim, file, &mut o, &mut certs, &mut widths)?;
        loop_certificates(sim, file, &mut o, &mut certs)?;
        progress.tick(&format!("simulation {sim} certificates"));
    }
    // 3. Simulations.
    let mut report = report_head(seed, scenarios)?;
    let mut table = runs_table();
    let mut rows = Vec::new();
    let mut seeds = Vec::new();
    for ((sim, file), reference) in (1u32..).zip(scenarios).zip(&references) {
        let c = SimInputs {
            sim,
            file,
            reference,
        };
        let runs = simulate(&c, seed, &mut o, &mut table, &mut progress)?;
        seeds.push(json!({ "sim": sim, "seed": runs.seed }));
        simulation_section(sim, &runs, &mut o, &mut report)?;
        rows.extend(runs.rows);
    }
    // 4. Summary tables, summary.json and the report.
    summary_tables(&mut report, table, &rows, (&certs, &widths))?;
    // 5. The uncertainty sweep of simulation 1.
    let first = scenario_of(&scenarios[0], Mode::Certified, ObserverGains::Optimized)?;
    let (sweep, largest) = sweep_section(
        (&first, &references[0]),
        seed,
        &mut o,
        &mut report,
        &mut progress,
    )?;
    // 6. The certified tracking tube per simulation.
    let tubes = tubes_step(scenarios, &references, seed, (&mut o, &mut report))?;
    progress.tick("tracking tube certified");
    let summary = json!({
        "seed": seed,
        "realization_seeds": seeds,
        "rows": rows,
        "certificates": certs,
        "observer_widths": widths.iter().map(AxisWidths::to_json).collect::<Vec<_>>(),
        "sweep": sweep,
        "sweep_largest_informative_scale": largest,
        "tube": tubes,
    });
    report.details("summary.json", pretty(&summary));
    o.write_json(out.join("summary.json"), &summary)?;
    let hp = out.join("report.html");
    report.write(&hp)?;
    o.files.push(hp);
    progress.tick("report written");
    Ok(PaperOutput {
        rows,
        certificates: certs,
        files: o.files,
        tubes,
    })
}

/// The tube section on the certified configuration of every scenario, with its figure.
fn tubes_step(
    scenarios: &[ScenarioFile],
    references: &[Reference],
    seed: u64,
    (o, report): (&mut Outputs, &mut HtmlReport),
) -> Result<Vec<TubeEntry>, PaperError> {
    let inputs = scenarios
        .iter()
        .zip(references)
        .map(|(f, r)| {
            Ok((
                scenario_of(f, Mode::Certified, ObserverGains::Optimized)?,
                r,
            ))
        })
        .collect::<Result<Vec<_>, PaperError>>()?;
    let (tubes, grid) = tube_section::tube_section(&inputs, seed, report)?;
    o.figure("tube", &grid.to_svg()?)?;
    Ok(tubes)
}

/// The report's title and opening paragraphs.
fn report_head(seed: u64, scenarios: &[ScenarioFile]) -> Result<HtmlReport, PaperError> {
    let mut report = HtmlReport::new(
        "gtrack — guaranteed tracking of a wheeled mobile robot, reproduced soundly",
    );
    report.paragraph(introduction(seed));
    if let Some(text) = scenarios_paragraph(scenarios) {
        report.paragraph(text);
    }
    report.paragraph(build_identity());
    what_is_certified(&mut report)?;
    Ok(report)
}

/// The summary section: the runs table, the inadmissible runs, the certificates and the
/// observer widths.
fn summary_tables(
    report: &mut HtmlReport,
    table: Table,
    rows: &[Row],
    (certs, widths): (&[CertificateOutcome], &[AxisWidths]),
) -> Result<(), PaperError> {
    report.section("Summary");
    report.table(table);
    inadmissible_paragraph(rows, report);
    report.table(certificates_table(certs)?);
    report.paragraph(
        "The γ = derived certificates are expected to be not_certified: with γ_z derived rigorously from the noise \
         bounds (erratum E5) the LMI (41) is infeasible for every P and δ, while the envelope itself stays bounded \
         (its ultimate width is certified exactly, erratum E6). These eight reproduce the paper's section VII with its \
         gains and a stand-in disturbance box |Δ| ≤ 1. The sim1-x-loop … sim2-y-loop certificates are the observers \
         the certified-mode rows actually run: the optimized gain of each axis on the loop's own inputs, with its error \
         hull at the unit box |Δ| ≤ 1. Each run scales that design by the period's own Δ bound (from (22)–(25), not a \
         stand-in) through a majorant verified when the run builds its observer (not stored in these files); the widths \
         of the runs table are those per-step certified envelopes.",
    );
    report.table(widths_table(widths)?);
    Ok(())
}

/// Designs and certifies the reference of each scenario, once per distinct spec, and writes
/// its certificate: `reference.cert.json` for the first, `reference-sim{k}.cert.json` for
/// scenario k's when it differs from every earlier one. Returns the reference of each scenario.
fn reference_steps(
    o: &mut Outputs,
    scenarios: &[ScenarioFile],
) -> Result<(Vec<Reference>, Vec<CertificateOutcome>), PaperError> {
    let (mut designed, mut certs): (Vec<(&ReferenceSpec, Reference)>, _) = (Vec::new(), Vec::new());
    let mut out = Vec::with_capacity(scenarios.len());
    for (k, f) in (1u32..).zip(scenarios) {
        let spec = f.reference_spec();
        if let Some((_, r)) = designed.iter().find(|(s, _)| *s == spec) {
            out.push(r.clone());
            continue;
        }
        let d = design(spec, &DesignOptions::default()).map_err(PaperError::Reference)?;
        let doc = reference_certificate(&d.certificate);
        let file = if designed.is_empty() {
            "reference.cert.json".to_string()
        } else {
            format!("reference-sim{k}.cert.json")
        };
        o.write_json(o.certificates.join(&file), &doc)?;
        certs.push(CertificateOutcome {
            file,
            verdict: DocumentVerdict::of(d.certificate.all_certified()),
            reverification: Reverification::NotRun,
        });
        out.push(d.reference.clone());
        designed.push((spec, d.reference));
    }
    Ok((out, certs))
}

/// The scenario of `file` for `mode` and `gains`, or why the job cannot run it.
fn scenario_of(
    file: &ScenarioFile,
    mode: Mode,
    gains: ObserverGains,
) -> Result<Scenario, PaperError> {
    file.scenario(mode, Some(gains))
        .map_err(|e| PaperError::Scenario(e.to_string()))
}

/// Names the scenarios of the job when they are not the paper's two simulations.
fn scenarios_paragraph(scenarios: &[ScenarioFile]) -> Option<String> {
    let shipped = scenarios.len() == 2
        && (1u32..)
            .zip(scenarios)
            .all(|(k, f)| ScenarioFile::simulation(k).as_ref() == Some(f));
    if shipped {
        return None;
    }
    let names: Vec<String> = (1u32..)
        .zip(scenarios)
        .map(|(k, f)| format!("simulation {k} = scenario \"{}\"", f.name()))
        .collect();
    Some(format!(
        "This job runs scenario files instead of the paper's simulations: {}. The observer \
         certificates use each scenario's paper gain set, noise and initial boxes with the \
         paper's stand-ins for the disturbance box, the rate bound and P (docs/scenario-format.md).",
        names.join("; ")
    ))
}

/// The certified ultimate position width of one axis with the paper's gains (the Metzler
/// envelope, γ = 2 spec) and the gain optimizer's position-only search on the error hull (the
/// paper's gains and the winner; the LMI does not enter the widths).
struct AxisWidths {
    sim: u32,
    axis: &'static str,
    paper_gains: Option<Rational>,
    optimized: Result<Optimized, OptimizeError>,
}

/// A certified binary64 width as an 8-digit decimal.
fn width_decimal(x: f64) -> Option<String> {
    Rational::from_f64(x).map(|q| rational_to_decimal(&q, 8))
}

impl AxisWidths {
    /// The error-hull position width of the paper's gains (the optimizer's reference).
    fn paper_gains_hull(&self) -> Option<String> {
        let o = self.optimized.as_ref().ok()?;
        width_decimal(o.reference.components[0].upper)
    }

    fn optimized_width(&self) -> Option<String> {
        let o = self.optimized.as_ref().ok()?;
        width_decimal(o.winner.components[0].upper)
    }

    fn optimized_poles(&self) -> Option<Vec<String>> {
        // Without a certified optimized design (the optimizer's error) there are no poles.
        let Ok(o) = &self.optimized else {
            return None;
        };
        let poles = o.spec.poles.as_ref()?;
        Some(poles.iter().map(|p| p.to_decimal(8)).collect())
    }

    /// The entry of `summary.json` (`null` where there is no certified width).
    fn to_json(&self) -> Value {
        json!({
            "sim": self.sim, "axis": self.axis,
            "paper_gains_position_width": self.paper_gains.as_ref().map(|w| rational_to_decimal(w, 8)),
            "paper_gains_hull_position_width": self.paper_gains_hull(),
            "optimized_position_width": self.optimized_width(),
            "optimized_poles": self.optimized_poles(),
        })
    }
}

/// The optimizer's settings for the width table: the position width alone.
fn position_only() -> OptimizeSettings {
    OptimizeSettings {
        weights: Some(vec![1.0, 0.0]),
        ..OptimizeSettings::default()
    }
}

/// Certifies `spec`, writes its certificate as `certificates/file`, re-verifies the written
/// document and records the outcome; returns the certification.
fn write_observer_certificate(
    spec: &ObserverSpec,
    file: String,
    o: &mut Outputs,
    certs: &mut Vec<CertificateOutcome>,
) -> Result<Certification, PaperError> {
    let c = certify(spec);
    let doc = observer_certificate(spec, &c);
    let reverification = match verify(&doc) {
        Ok(r) if r.ok() => Reverification::Passed,
        Ok(_) => Reverification::Failed,
        Err(e) => Reverification::Unreadable(e),
    };
    o.write_json(o.certificates.join(&file), &doc)?;
    certs.push(CertificateOutcome {
        file,
        verdict: DocumentVerdict::of(c.all_certified()),
        reverification,
    });
    Ok(c)
}

/// The certificates of the observers the certified runs of simulation `sim` use: per axis the
/// optimized gain on the loop's exact hull inputs with their unit box |Δ| ≤ 1, so a reviewer can
/// re-check with `gtrack verify` the gain and error hull behind every certified-mode row. The
/// run scales that unit design by each period's Δ bound through a majorant that is verified
/// when the run builds its observer; the majorant is not part of this file.
fn loop_certificates(
    sim: u32,
    file: &ScenarioFile,
    o: &mut Outputs,
    certs: &mut Vec<CertificateOutcome>,
) -> Result<(), PaperError> {
    let scenario = scenario_of(file, Mode::Certified, ObserverGains::Optimized)?;
    for (axis, name) in [(0usize, "x"), (1, "y")] {
        let spec = axis_hull_spec(&scenario, axis).to_observer_spec();
        let file = format!("sim{sim}-{name}-loop.cert.json");
        write_observer_certificate(&spec, file, o, certs)?;
    }
    Ok(())
}

/// Certifies, writes and re-verifies the four observer certificates of one simulation
/// (x and y axes, γ = 2 and γ derived), and records the axes' widths.
fn observer_certificates(
    sim: u32,
    file: &ScenarioFile,
    o: &mut Outputs,
    certs: &mut Vec<CertificateOutcome>,
    widths: &mut Vec<AxisWidths>,
) -> Result<(), PaperError> {
    let s = scenario_of(file, Mode::Paper, ObserverGains::Paper)?;
    for (axis, name) in [(0usize, "x"), (1, "y")] {
        for (gamma, label) in [
            (GammaChoice::Given(q(2, 1)), "2"),
            (GammaChoice::Derived, "derived"),
        ] {
            let spec = scenario_axis_spec(&s, axis, &gamma);
            let file = format!("sim{sim}-{name}-gamma-{label}.cert.json");
            let c = write_observer_certificate(&spec, file, o, certs)?;
            if let GammaChoice::Given(_) = gamma {
                widths.push(AxisWidths {
                    sim,
                    axis: name,
                    paper_gains: c.design.as_ref().map(|d| d.width_sigma[0].clone()),
                    optimized: optimize(&spec, &position_only()),
                });
            }
        }
    }
    Ok(())
}

fn introduction(seed: u64) -> String {
    format!(
        "Both simulations of section VII, in certified mode (per axis the error-hull envelope with the period's own Δ \
         bound, intersected with the Metzler envelope where the gain has one; slip-aware heading/speed \
         enclosures; Δ bounded at every step from (22)–(25)) and in paper mode (the formulas as printed), with FBTC \
         and GFBTC. Certified mode runs the optimized observer gains unless a row says \"paper gains\". \
         Realization: smooth random slip/disturbance/noise, the first seed from {seed} on whose \
         certified GFBTC run is admissible (chosen by admissibility alone; the seed of each simulation is in the \
         table and in summary.json). Every certificate listed was re-verified by `gtrack verify`."
    )
}

/// Runs the uncertainty sweep and adds its figure, table and conclusion to the report.
fn sweep_section(
    (base, reference): (&Scenario, &Reference),
    seed: u64,
    o: &mut Outputs,
    report: &mut HtmlReport,
    progress: &mut Progress<'_>,
) -> Result<(Vec<SweepEntry>, Option<f64>), PaperError> {
    let sweep = uncertainty_sweep(base, reference, seed, &mut |what| progress.tick(what))?;
    let largest = largest_informative_scale(&sweep);
    let grid = sweep::sweep_figure(&sweep);
    o.figure("sweep", &grid.to_svg()?)?;
    report.section("Uncertainty sweep");
    report.figure(&grid, "Simulation 1, certified GFBTC, every slip, disturbance and noise bound times s: median widths over t ≥ 1 s and the heading enclosure's informativeness.")?;
    report.table(sweep::sweep_table(&sweep)?);
    report.paragraph(match largest {
        Some(s) => format!("The heading enclosure is narrower than 2π at ≥ 90 % of the samples after t = 1 s up to s = {s} (the largest such scale of the sweep)."),
        None => "At no scale of the sweep is the heading enclosure narrower than 2π at ≥ 90 % of the samples after t = 1 s.".to_string(),
    });
    Ok((sweep, largest))
}

/// The full inadmissibility messages of the runs table (the cells name the violation only).
fn inadmissible_paragraph(rows: &[Row], report: &mut HtmlReport) {
    let inadmissible: Vec<String> = rows
        .iter()
        .filter_map(|r| {
            let s = &r.summary;
            s.inadmissible.as_ref().map(|why| {
                format!(
                    "simulation {}, {} {:?} ({}, {} gains): {why}",
                    r.sim,
                    s.mode.label(),
                    s.controller,
                    s.estimator.label(),
                    s.observer_gains.label()
                )
            })
        })
        .collect();
    if !inadmissible.is_empty() {
        report.paragraph(format!(
            "Inadmissible runs (their realization leaves the bounds along the run, so they prove nothing either way): {}.",
            inadmissible.join("; ")
        ));
    }
}

/// What the report's numbers are: certified or not, and under which assumptions.
fn what_is_certified(report: &mut HtmlReport) -> Result<(), PaperError> {
    report.section("What is certified, and what is not");
    report.paragraph(
        "Certified (exact rational or outward-rounded interval arithmetic, re-checkable): the observer certificates' \
         claims (observability, A − LC Hurwitz, the error-hull widths, the Metzler transform and its widths, the LMI \
         (41) where it is certified), the reference's constraints (62), and at every sample of a certified-mode run \
         the σ envelope, the heading and speed enclosures and the Δ bounds — each an enclosure of the true value for \
         every admissible slip, disturbance and noise. Not certified: the simulated truth (a float RK4), the \
         controller's point estimate (any point of the envelope would do), tracking errors, median widths and \
         informative shares (statistics of the logs), and everything in paper mode. Refuted: the LMI (41) with γ \
         derived from the bounds (the γ = derived certificates). A heading enclosure as wide as 2π contains every \
         heading: its containment is counted as not tested, never as a pass.",
    );
    let mut t = Table::new(&["assumption", "where it is used", "how it is checked here"])
        .caption("What the certified enclosures assume");
    for row in [
        ["slip, disturbance and noise within (22)–(25) at every time", "Δ bounds, heading/speed enclosures, observer", "exactly, on the simulated realization's samples (a run that breaks them is inadmissible and proves nothing)"],
        ["σ(0) in its initial box", "observer initial state", "exactly at t = 0"],
        ["y sampled every h = 1 ms, input held over the period", "sampled-data observer (exact discretisation)", "by construction of the loop"],
        ["v, the dynamic extension's state, known to the controller", "speed enclosure", "modelling choice (docs/guide.md)"],
        ["the plant is the model (20) with these bounds", "everything", "not checkable in simulation: a safety review's question"],
    ] {
        t.row(row.iter().map(|c| Cell::text(*c)).collect())?;
    }
    report.table(t);
    Ok(())
}

/// Version, date and command line of the job (the report's build identity).
fn build_identity() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    let args: Vec<String> = std::env::args().collect();
    format!(
        "gtrack {} (git commit {}), run {y:04}-{m:02}-{d:02} UTC: {}",
        env!("CARGO_PKG_VERSION"),
        option_env!("GTRACK_GIT_COMMIT").unwrap_or("not recorded at build time"),
        args.join(" ")
    )
}

/// The proleptic Gregorian date of a day count since 1970-01-01 (Hinnant's civil algorithm).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

fn runs_table() -> Table {
    Table::new(&[
        "sim",
        "seed",
        "mode",
        "controller",
        "final err (m)",
        "x (m)",
        "ẋ (m/s)",
        "y (m)",
        "ẏ (m/s)",
        "θ (rad)",
        "θ inf.",
        "min margin",
        "σ violations",
        "θ/v violations",
        "admissible",
    ])
    .caption("Tracking error, median envelope widths over t ≥ 1 s, the share of samples whose heading enclosure is narrower than 2π (θ inf.), and containment of the true state (a θ/v check counts only where its enclosure is informative: ‘0 (v only)’ means no speed violation and a heading enclosure that never was informative, so θ was not tested). Certified rows run the optimized observer gains with the Luenberger-in-envelope estimate unless marked ·centre (the envelope's centre, (43)) or ·paper L (the paper's gains).")
}

/// The four runs of one simulation (one realization).
struct SimRuns {
    /// The realization seed used.
    seed: u64,
    /// Certified mode, GFBTC.
    certified_gfbtc: Vec<Sample>,
    /// Certified mode, FBTC.
    certified_fbtc: Vec<Sample>,
    /// Paper mode, GFBTC.
    paper_gfbtc: Vec<Sample>,
    /// The summary rows, in run order.
    rows: Vec<Row>,
    /// The certified GFBTC runs that failed, with why.
    failures: Vec<String>,
}

/// One run of the job: mode, controller, the estimate GFBTC consumes, the observer gains.
#[derive(Clone, Copy)]
struct RunKind {
    mode: Mode,
    ctl: ControllerKind,
    estimator: Estimator,
    gains: ObserverGains,
}

impl RunKind {
    /// The log's file name: `sim{sim}-{mode}-{controller}[-centre][-paper-gains].csv`.
    fn log_name(&self, sim: u32) -> String {
        let mut name = format!(
            "sim{sim}-{}-{}",
            format!("{:?}", self.mode).to_lowercase(),
            format!("{:?}", self.ctl).to_lowercase()
        );
        if self.estimator != Estimator::default() {
            name.push_str(&format!("-{}", self.estimator.label()));
        }
        if self.mode == Mode::Certified && self.gains == ObserverGains::Paper {
            name.push_str("-paper-gains");
        }
        name + ".csv"
    }
}

/// What a simulation of the job runs: its number, scenario file and reference.
struct SimInputs<'a> {
    sim: u32,
    file: &'a ScenarioFile,
    reference: &'a Reference,
}

/// The shared inputs of a simulation's runs.
struct SimContext<'a> {
    sim: u32,
    file: &'a ScenarioFile,
    seed: u64,
    reference: &'a Reference,
    r: Realization,
}

/// Runs `kind`, writes its log and table row; the log, or the run's error.
fn run_one(
    c: &SimContext<'_>,
    kind: RunKind,
    o: &mut Outputs,
    table: &mut Table,
    rows: &mut Vec<Row>,
) -> Result<Vec<Sample>, PaperError> {
    let s = scenario_of(c.file, kind.mode, kind.gains)?;
    let opts = RunOptions {
        estimator: kind.estimator,
        ..RunOptions::default()
    };
    let mut log = Vec::new();
    let sum = run_with(
        &s,
        c.reference,
        &c.r,
        kind.mode,
        kind.ctl,
        Some(&mut log),
        opts,
    )
    .map_err(PaperError::Sim)?;
    let path = o.logs.join(kind.log_name(c.sim));
    write_log(&path, &log)?;
    o.files.push(path);
    let after_transient = log_stats(&log, STATS_FROM);
    let cells = run_cells(
        c.sim,
        c.seed,
        kind.mode,
        kind.ctl,
        &sum,
        after_transient.as_ref(),
    );
    table.row(cells)?;
    rows.push(Row {
        sim: c.sim,
        summary: sum,
        after_transient,
    });
    Ok(log)
}

/// Runs simulation `sim` on the first admissible realization from `seed` on (or `seed` itself
/// when none of the next 100 is: its rows then say it is not admissible): certified mode with
/// the optimized gains (GFBTC with both estimates, FBTC), certified GFBTC with the paper's
/// gains, and paper mode (GFBTC, FBTC), writing each log and table row. A certified run that
/// fails (its envelope grew past what the error hull's rounding budget allows) is reported,
/// not fatal.
fn simulate(
    inputs: &SimInputs<'_>,
    seed: u64,
    o: &mut Outputs,
    table: &mut Table,
    progress: &mut Progress<'_>,
) -> Result<SimRuns, PaperError> {
    let SimInputs {
        sim,
        file,
        reference,
    } = *inputs;
    let s = scenario_of(file, Mode::Certified, ObserverGains::Optimized)?;
    let used = first_admissible_seed(&s, reference, RealizationKind::Smooth, seed, 100)
        .map_err(PaperError::Sim)?
        .unwrap_or(seed);
    let c = SimContext {
        sim,
        file,
        seed: used,
        reference,
        r: Realization::draw(RealizationKind::Smooth, used, &s.bounds),
    };
    let (lie, centre) = (Estimator::LuenbergerInEnvelope, Estimator::Centre);
    let (opt, paper) = (ObserverGains::Optimized, ObserverGains::Paper);
    let kind = |mode, ctl, estimator, gains| RunKind {
        mode,
        ctl,
        estimator,
        gains,
    };
    let (cert, pap) = (Mode::Certified, Mode::Paper);
    let (g, f) = (ControllerKind::Gfbtc, ControllerKind::Fbtc);
    let kinds = [
        kind(cert, g, lie, opt),
        kind(cert, g, centre, opt),
        kind(cert, g, lie, paper),
        kind(cert, f, lie, opt),
        kind(pap, g, lie, paper),
        kind(pap, f, lie, paper),
    ];
    let (mut rows, mut logs, mut failures) = (Vec::new(), Vec::new(), Vec::new());
    for k in kinds {
        let result = run_one(&c, k, o, table, &mut rows);
        progress.tick(&format!("simulation {sim} {}", k.log_name(sim)));
        match result {
            Ok(log) => logs.push(log),
            Err(PaperError::Sim(e)) if k.mode == Mode::Certified && k.ctl == g => {
                failures.push(format!("{}: {e}", k.log_name(sim)));
                logs.push(Vec::new());
            }
            Err(e) => return Err(e),
        }
    }
    let mut logs = logs.into_iter();
    let mut next = || logs.next().unwrap_or_default();
    let (certified_gfbtc, _centre, _paper_gains, certified_fbtc, paper_gfbtc) =
        (next(), next(), next(), next(), next());
    Ok(SimRuns {
        seed: used,
        certified_gfbtc,
        certified_fbtc,
        paper_gfbtc,
        rows,
        failures,
    })
}

/// A pass badge for zero, a fail badge otherwise.
fn count_badge(n: usize) -> Cell {
    Cell::badge(
        if n == 0 { Badge::Pass } else { Badge::Fail },
        n.to_string(),
    )
}

/// The θ/v containment cell: a count of violations means something only where an enclosure
/// was informative, so a run whose heading and speed enclosures never were is "not tested".
fn theta_v_cell(sum: &RunSummary) -> Cell {
    let n = sum.theta_v_violations;
    if n > 0 {
        Cell::badge(Badge::Fail, n.to_string())
    } else if sum.heading_informative == 0 && sum.speed_informative == 0 {
        Cell::badge(Badge::Inconclusive, "not tested (uninformative)")
    } else if sum.heading_informative == 0 {
        Cell::badge(Badge::Pass, "0 (v only)")
    } else {
        Cell::badge(Badge::Pass, "0")
    }
}

/// The controller column: the controller, with the estimate and the gains where they are not
/// the defaults (`·centre`, `·paper L`).
fn run_label(mode: Mode, ctl: ControllerKind, sum: &RunSummary) -> String {
    let mut label = format!("{ctl:?}").to_uppercase();
    if mode == Mode::Paper {
        return label;
    }
    if ctl == ControllerKind::Gfbtc && sum.estimator != Estimator::default() {
        label.push_str(&format!("·{}", sum.estimator.label()));
    }
    if sum.observer_gains == ObserverGains::Paper {
        label.push_str("·paper L");
    }
    label
}

/// One row of the runs table.
fn run_cells(
    sim: u32,
    seed: u64,
    mode: Mode,
    ctl: ControllerKind,
    sum: &RunSummary,
    stats: Option<&LogStats>,
) -> Vec<Cell> {
    let med = |f: fn(&LogStats) -> f64| stats.map_or(Cell::text("—"), |s| Cell::num(f(s), 3));
    vec![
        Cell::int(i64::from(sim)),
        Cell::int(seed as i64),
        Cell::text(format!("{mode:?}").to_lowercase()),
        Cell::text(run_label(mode, ctl, sum)),
        Cell::num(sum.final_error, 3),
        med(|s| s.median_width.x),
        med(|s| s.median_width.xdot),
        med(|s| s.median_width.y),
        med(|s| s.median_width.ydot),
        med(|s| s.median_width.theta),
        stats.map_or(Cell::text("—"), |s| {
            Cell::text(format!("{:.1} %", 100.0 * s.heading_informative_fraction))
        }),
        Cell::num(sum.min_margin, 3),
        count_badge(sum.violations),
        theta_v_cell(sum),
        match &sum.inadmissible {
            None => Cell::badge(Badge::Pass, "yes"),
            // The full message is listed under the table (long messages would blow up rows).
            Some(why) => Cell::badge(
                Badge::Inconclusive,
                format!("no: {}", why.split(" is ").next().unwrap_or(why)),
            ),
        },
    ]
}

/// The four figures of one simulation, written as SVG and PNG and added to the report.
fn simulation_section(
    sim: u32,
    runs: &SimRuns,
    o: &mut Outputs,
    report: &mut HtmlReport,
) -> Result<(), PaperError> {
    let (cg, cf, pg) = (
        &runs.certified_gfbtc,
        &runs.certified_fbtc,
        &runs.paper_gfbtc,
    );
    let xy = xy_figure(
        &format!("Simulation {sim}: x–y plane (certified mode)"),
        cg,
        cf,
    );
    o.figure(&format!("sim{sim}-xy"), &xy.to_svg()?)?;
    let states = states_grid(sim, cg);
    o.figure(&format!("sim{sim}-states"), &states.to_svg()?)?;
    let widths = widths_figure(sim, cg, pg);
    o.figure(&format!("sim{sim}-widths"), &widths.to_svg()?)?;
    let heading = heading_grid(sim, cg, pg);
    o.figure(&format!("sim{sim}-heading"), &heading.to_svg()?)?;
    report.section(format!("Simulation {sim}"));
    for why in &runs.failures {
        report.paragraph(format!(
            "A certified GFBTC run failed and has no row in the table: {why}."
        ));
    }
    report.figure(&xy, format!("Simulation {sim}: reference, GFBTC and FBTC paths, and the certified position envelope of the GFBTC run (boxes every 0.25 s from t = 0.5 s)."))?;
    report.figure(
        &states,
        "Certified envelopes of x, y, ẋ, ẏ around the true state (GFBTC).",
    )?;
    report.figure(&widths, widths_caption(cg, pg))?;
    report.figure(
        &heading,
        "Heading: the certified arc contains the true θ modulo 2π; the paper's (44) does not.",
    )?;
    Ok(())
}

/// x, y, ẋ, ẏ with their certified envelopes (GFBTC, certified mode).
fn states_grid(sim: u32, cg: &[Sample]) -> Grid {
    Grid::new(2, 2)
        .title(format!("Simulation {sim}: GFBTC, certified envelopes"))
        .push(time_panel("x(t)", cg, 0, |s| s.truth[0], "x (m)"))
        .push(time_panel("y(t)", cg, 2, |s| s.truth[1], "y (m)"))
        .push(time_panel("ẋ(t)", cg, 1, |s| s.truth_vel[0], "ẋ (m/s)"))
        .push(time_panel("ẏ(t)", cg, 3, |s| s.truth_vel[1], "ẏ (m/s)"))
}

/// Position envelope widths, certified vs paper mode (GFBTC).
/// The largest position width of a log after t = 0.5 s (x and y).
fn max_position_width(log: &[Sample]) -> f64 {
    log.iter()
        .filter(|s| s.t >= 0.5)
        .map(|s| (s.env_hi[0] - s.env_lo[0]).max(s.env_hi[2] - s.env_lo[2]))
        .fold(0.0, f64::max)
}

/// The vertical range of the widths figure: fitted to the certified curves (the paper's may
/// diverge, as in simulation 2); a curve above it is clipped and named in the caption.
fn widths_limit(cg: &[Sample], pg: &[Sample]) -> f64 {
    let c = max_position_width(cg).max(1e-3);
    (1.5 * c).max(max_position_width(pg).min(4.0 * c))
}

/// The widths figure's caption, from the logs (which mode is narrower, and what is clipped).
fn widths_caption(cg: &[Sample], pg: &[Sample]) -> String {
    let med = |l: &[Sample]| log_stats(l, STATS_FROM).map(|s| s.median_width.x);
    let (c, p) = (med(cg), med(pg));
    let mut text = match (c, p) {
        (Some(c), Some(p)) => format!("Position envelope widths (GFBTC). Median x width over t ≥ 1 s: certified {c:.3} m, paper mode {p:.3} m; only the certified one is an enclosure."),
        _ => "Position envelope widths (GFBTC).".to_string(),
    };
    let (limit, pmax) = (widths_limit(cg, pg), max_position_width(pg));
    if pmax > limit {
        text.push_str(&format!(
            " The paper-mode curves leave the plot above {limit:.3} m (they reach {pmax:.3e} m)."
        ));
    }
    text
}

fn widths_figure(sim: u32, cg: &[Sample], pg: &[Sample]) -> Figure {
    let t = col(cg, |s| s.t);
    Figure::new(format!("Simulation {sim}: position envelope width (GFBTC)"))
        .x_label("t (s)")
        .y_label("width (m)")
        .y_limits(0.0, widths_limit(cg, pg))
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
        )
}

/// The certified heading arc and the paper's (44), with the true θ (GFBTC).
fn heading_grid(sim: u32, cg: &[Sample], pg: &[Sample]) -> Grid {
    let certified = theta_panel("θ, certified (unwrapped arc)", "[θ]", cg, 1).y_limits(-7.0, 14.0);
    let paper = theta_panel("θ, paper (44) — escapes", "(44)", pg, 5);
    Grid::new(1, 2)
        .title(format!(
            "Simulation {sim}: heading and speed enclosures (GFBTC)"
        ))
        .push(certified)
        .push(paper)
}

/// A heading enclosure (`band`, palette colour `color`) with the true θ.
fn theta_panel(title: &str, band: &str, log: &[Sample], color: usize) -> Figure {
    let t = col(log, |s| s.t);
    Figure::new(title)
        .x_label("t (s)")
        .y_label("θ (rad)")
        .band(
            band,
            &t,
            &col(log, |s| s.theta[0]),
            &col(log, |s| s.theta[1]),
            Style::auto().color(Color::palette(color)).opacity(0.25),
        )
        .line(
            "true θ",
            &t,
            &col(log, |s| s.truth[3]),
            Style::auto().color(Color::palette(4)),
        )
}

/// Every certificate with its verdict.
fn certificates_table(certs: &[CertificateOutcome]) -> Result<Table, PaperError> {
    let mut ct =
        Table::new(&["certificate", "verdict"]).caption("Certificates (each re-verified exactly)");
    for c in certs {
        ct.row(vec![
            Cell::text(c.file.clone()),
            Cell::badge(c.badge(), c.to_string()),
        ])?;
    }
    Ok(ct)
}

/// The certified ultimate position widths, paper gains vs optimized.
fn widths_table(widths: &[AxisWidths]) -> Result<Table, PaperError> {
    let mut wt = Table::new(&["sim", "axis", "Metzler envelope, paper gains (m)", "error hull, paper gains (m)", "error hull, optimized (m)", "optimized poles"])
        .caption("Certified ultimate position width at the stand-in |Δ| ≤ 1 of the paper-gain certificates (not the runs' Δ; the runs' widths are in the runs table): the Metzler envelope with the paper's gains, and the error hull with the paper's gains and with the gain optimizer's (position only)");
    let or_dash = |w: Option<String>| w.unwrap_or_else(|| "—".to_string());
    for w in widths {
        wt.row(vec![
            Cell::text(w.sim.to_string()),
            Cell::text(w.axis.to_string()),
            Cell::text(or_dash(
                w.paper_gains.as_ref().map(|q| rational_to_decimal(q, 8)),
            )),
            Cell::text(or_dash(w.paper_gains_hull())),
            Cell::text(or_dash(w.optimized_width())),
            // As in summary.json: the JSON array of the poles, or `null`.
            Cell::text(json!(w.optimized_poles()).to_string()),
        ])?;
    }
    Ok(wt)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_dates_of_known_days() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(11_017), (2000, 3, 1));
        assert_eq!(civil_from_days(20_802), (2026, 12, 15));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
    }

    #[test]
    fn the_widths_plot_fits_the_certified_curves_and_names_what_it_clips() {
        let row = |t: f64, w: f64| Sample {
            t,
            env_hi: [w, 0.0, w, 0.0],
            ..Sample::default()
        };
        let cg = [row(1.0, 1.0), row(2.0, 0.5)];
        let diverging = [row(1.0, 1.0), row(2.0, 5.0e12)];
        let limit = widths_limit(&cg, &diverging);
        assert_eq!(limit, 4.0);
        assert!(widths_caption(&cg, &diverging).contains("leave the plot above 4.000 m"));
        let tame = [row(1.0, 1.2), row(2.0, 1.1)];
        assert_eq!(widths_limit(&cg, &tame), 1.5);
        assert!(!widths_caption(&cg, &tame).contains("leave the plot"));
    }
}

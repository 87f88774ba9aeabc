//! The `gtrack` command line: certify observer gains, re-verify certificates, optimize gains,
//! and reproduce the paper (see `gtrack --help`).

use anyhow::Result;
use clap::{Parser, Subcommand};
use gtrack::certificate::{observer_certificate, verify, Conclusion};
use gtrack::exact::{rational_to_decimal, rational_to_string};
use gtrack::falsify::{
    merge as merge_results, replay, replay_robot, run_campaign, CampaignConfig, CampaignResult,
    CampaignVerdict, Replay, Strategy, TargetSummary, Witness,
};
use gtrack::observer::{
    certify, optimize_with_progress, Certification, ObserverSpec, OptimizeError, OptimizeSettings,
    Optimized, SpecError,
};
use gtrack::report::write_atomic;
use gtrack::sim::{
    ControllerKind, Estimator, Mode, ObserverGains, RealizationKind, RunSummary, Sample,
};
use gtrack::VerdictLabel;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The exit codes of every command, in one table (`gtrack --help`, README).
const EXIT_CODES: &str = "\
Exit codes (the same for every command):
  0  a verdict, and it holds: certified, verified, contained, no escape, every observed
     row consistent
  1  a verdict, and it fails: a claim not certified, a check failed, an escape found,
     a replayed witness that is not reproduced, observed data that contradict the bounds
  2  bad input, nothing concluded: an unreadable or invalid file, option or value, an
     output that cannot be written (checked before any run), a campaign of no runs
  3  no verdict: an inadmissible realization (simulate), a campaign stopped by
     Ctrl-C/SIGTERM or merged from a stopped part, a campaign with no admissible run";

/// gtrack — verified numerics for the guaranteed tracking of a wheeled mobile robot.
///
/// Every "certified" answer is re-derived in exact rational or outward-rounded interval
/// arithmetic; solvers only propose. A long command (falsify, design --optimize, paper) shows
/// progress on stderr: a bar on a terminal, otherwise (a cluster log) one line every few
/// seconds.
#[derive(Parser)]
#[command(name = "gtrack", version, about, after_long_help = EXIT_CODES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Certify an interval observer described by a TOML spec (plant, gains, bounds).
    ///
    /// Checks observability, A − LC Hurwitz, the cooperative transform G (proposed from exact
    /// eigenvectors when absent), E = G(A − LC)G⁻¹ Metzler and Hurwitz with a witness, the
    /// initial Z box and the exact ultimate envelope width. Prints a summary; writes the
    /// certificate JSON with --out. Example:
    ///
    ///   gtrack certify examples/specs/paper-x.toml --out paper-x.cert.json
    Certify {
        /// The spec file (see docs/spec-format.md).
        spec: PathBuf,
        /// Where to write the certificate JSON (written atomically).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Re-check every claim of a certificate from its inputs and witnesses alone, exactly.
    ///
    /// Independent of any solver: recomputes the input hash, each identity (G·R = I,
    /// E = G(A − LC)R, Metzler, Hurwitz witness, widths) and each claim's verdict. Exit 0 only
    /// when every check passes.
    Verify {
        /// The certificate JSON.
        cert: PathBuf,
    },
    /// Optimize the observer gain on the certified error hull of the spec.
    ///
    /// Searches real poles and complex conjugate pairs of A − LC with |λ|·h ≤ --max-pole-step
    /// (any number of outputs; p > 1 by a rank-one gain, then a search on every entry of L
    /// from the best of them, so that every output is used), certifies every candidate's error
    /// hull, and minimizes Σ wᵢ·Wᵢ/Wᵢ(given gain) over the σ components (--weights, default
    /// all 1). Prints, per component, the floor and the certified width at the given and at
    /// the optimized gain; writes the optimized spec, its certificate and its hull record.
    Design(DesignArgs),
    /// One closed-loop run of the paper's simulation 1 or 2.
    ///
    /// Prints the run summary (JSON); with --out writes log.csv, xy.svg/png and summary.json.
    /// Exit 0 if the envelope (σ, θ, v) contained the true state at every sample, 1 if not, 3
    /// (no verdict) if the realization is not admissible.
    Simulate {
        /// Simulation 1 or 2 of section VII: a shorthand for --scenario
        /// examples/scenarios/sim{1,2}.toml.
        #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
        sim: u32,
        /// A robot scenario file (see docs/scenario-format.md) instead of --sim.
        #[arg(long, conflicts_with = "sim")]
        scenario: Option<PathBuf>,
        /// certified (sound formulas), paper (as printed: errata E2, E3, E12), or paper-noise
        /// (the certified pipeline with only the observer's noise term as printed: E2 alone).
        #[arg(long, default_value = "certified")]
        mode: String,
        /// gfbtc (48) or fbtc (17).
        #[arg(long, default_value = "gfbtc")]
        controller: String,
        /// Realization seed.
        #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
        seed: u64,
        /// Realization family: smooth, bangbang or adversarial.
        #[arg(long = "realization", default_value = "smooth")]
        kind: String,
        /// Multiply every slip, disturbance and noise bound by this exact scale (e.g. 1/4 or
        /// 0.25; the sweep of `gtrack paper`); the realization is drawn from the scaled bounds.
        #[arg(long, default_value = "1")]
        scale: String,
        /// The point GFBTC consumes in certified mode: luenberger-in-envelope (a Luenberger
        /// estimate clamped into the certified envelope) or centre (the envelope's centre, the
        /// paper's (43)). Paper mode always uses the centre.
        #[arg(long, default_value = "luenberger-in-envelope")]
        estimator: String,
        /// Observer gains of certified mode: optimized (per axis, the error-hull optimizer's
        /// choice for the loop, see Scenario::certified) or paper (L = [25, 150] with its G,
        /// envelope = error hull ∩ Metzler); default: the scenario's `observer.default`
        /// (optimized for --sim). Paper modes always run the paper's gains.
        #[arg(long)]
        gains: Option<String>,
        /// Output directory for the log and figures.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Re-run a falsifier witness (JSON, robot or LTI) exactly instead and print
        /// `reproduced: true|false` (exit 1 when not reproduced); the other options are ignored.
        #[arg(long)]
        replay: Option<PathBuf>,
    },
    /// Soundness campaign: search admissible uncertainty realizations that escape an envelope.
    ///
    /// Monte Carlo and adversarial search over realizations of slip, disturbance and noise
    /// inside (22)–(25) (or the boxes of an LTI spec); only admissible runs count. Parallel,
    /// deterministic for a seed and shard regardless of threads; shards merge with --merge.
    /// Ctrl-C or SIGTERM stops it between runs and writes the partial result. Exit 0 no escape,
    /// 1 escape found (witnesses in the result), 2 bad input (nothing is run), 3 no verdict
    /// (stopped, a stopped part merged, or no admissible run). See docs/falsify.md.
    Falsify {
        #[command(flatten)]
        campaign: CampaignArgs,
        /// Merge these shard results instead of running.
        #[arg(long, num_args = 1..)]
        merge: Vec<PathBuf>,
        /// Where to write the result JSON (atomically).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Certify a tracking-error tube of the certified GFBTC closed loop (proofs/tube.md).
    ///
    /// Proves, for every admissible realization of simulation N (or of the --scenario file)
    /// with its slip, disturbance and noise bounds multiplied by S (with --start paper the
    /// initial state and box are the scenario's, section VII's for --sim, not scaled; with
    /// --start on-reference the robot starts on the reference and the box is S × the
    /// scenario's about σ_d(0)), that the tracking error
    /// e = σ − σ_d stays within ρ(t) per axis on the simulation's grid: an induction over
    /// periods with a causal one-period bound map F, checked as F(T_k) ⊆ T_{k+1} in
    /// outward-rounded intervals. Prints the verdict, ρ∞ (the largest ρ over t ≥ 2 s, per axis,
    /// in metres), the invariance margin (smallest relative slack of the check) and the
    /// largest Δ contributions (rotation/speed-ratio error, slip, disturbance, m/s²); when the
    /// argument fails, which inequality fails, at which time and by how much.
    /// --max-scale bisects S in [0, --scale] (each step a full certification) and reports the
    /// largest certified S* with ρ∞ at S*. Exit 0 only when certified. TUBE.json pins the
    /// scenario file's text; `gtrack verify TUBE.json` re-checks every claim without a solver.
    /// Today the argument certifies only a start on the reference (the paper's start fails
    /// within the first periods: its heading error is too large); with the loop's default
    /// heading switch (0.5 rad), S* = 19/1024 ≈ 0.0186 for simulation 1 (77/4096 refused):
    ///
    ///   gtrack tube --sim 1 --start on-reference --max-scale --out TUBE.json
    ///   gtrack tube --scenario my-robot.toml --start on-reference --scale 1/100
    Tube(TubeArgs),
    /// The main job: reproduce the paper's simulations soundly and write a report.
    ///
    /// Runs both simulations × certified/paper mode × FBTC/GFBTC, the certificates they rest
    /// on (observer, LMI (41), reference (62)), and writes report.html, figures (SVG + PNG),
    /// CSV logs, certificates and summary.json into --out.
    Paper {
        /// Output directory.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Seed of the uncertainty realizations: each simulation uses the first seed from this
        /// one on whose certified GFBTC run is admissible (chosen by admissibility alone; the
        /// seed used is in the table and in summary.json).
        #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
        seed: u64,
        /// Run the job on these scenario files (docs/scenario-format.md; repeat the option,
        /// each file needs both gain sets) instead of the paper's two simulations.
        #[arg(long)]
        scenario: Vec<PathBuf>,
    },
    /// Run the spec's tightest certified envelope on recorded data; consistency is a result.
    ///
    /// MEAS.csv: header `t, y1..yp` (and `u1..um` for known inputs), rows sampled uniformly at
    /// the spec's sample_period. Writes `t, x1_lo, x1_hi, …, consistent` (to --out, or to
    /// standard output). `--data -` reads standard input and writes each row as soon as it is
    /// computed. Exit 0 when every row is consistent, 1 when the data contradict the spec's
    /// bounds (the first such row is named on stderr; later rows certify nothing), 2 on bad
    /// input. Example:
    ///
    ///   gtrack observe examples/specs/paper-x.toml --data meas.csv --out env.csv
    Observe {
        /// The spec file (see docs/spec-format.md).
        spec: PathBuf,
        /// The measurement CSV, or `-` for standard input (streaming).
        #[arg(long)]
        data: PathBuf,
        /// Where to write the envelope CSV (default: standard output).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Add the between-sample box columns x{i}_period_lo, x{i}_period_hi: an enclosure of
        /// σ(t) on [t_k, t_{k+1}].
        #[arg(long)]
        between: bool,
        /// Also write an SVG figure: per state its envelope bounds over time, the measurements
        /// of the outputs that measure it directly, and the inconsistent rows marked.
        #[arg(long)]
        figure: Option<PathBuf>,
    },
}

/// Writes one run's log.csv, xy.svg, xy.png and summary.json into `dir` (atomically).
fn write_run_outputs(dir: &Path, title: &str, log: &[Sample], sum: &RunReport<'_>) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| BadInput(format!("{}: {e}", dir.display())))?;
    gtrack::paper::write_log(&dir.join("log.csv"), log)?;
    let svg = gtrack::paper::xy_figure(title, log, log).to_svg()?;
    write_atomic(dir.join("xy.svg"), svg.as_bytes())?;
    write_atomic(dir.join("xy.png"), &gtrack::report::svg_to_png(&svg, 1.5)?)?;
    write_atomic(
        dir.join("summary.json"),
        serde_json::to_string_pretty(sum)?.as_bytes(),
    )?;
    println!(
        "wrote {}/{{log.csv, xy.svg, xy.png, summary.json}}",
        dir.display()
    );
    Ok(())
}

/// `--mode`: certified, paper or paper-noise (in any case).
fn parse_mode(s: &str) -> Result<Mode> {
    gtrack::falsify::parse_mode(s).ok_or_else(|| {
        BadInput(format!(
            "--mode must be certified, paper or paper-noise, got {s}"
        ))
        .into()
    })
}

/// `--controller`: gfbtc or fbtc (in any case).
fn parse_controller(s: &str) -> Result<ControllerKind> {
    gtrack::falsify::parse_controller(s)
        .ok_or_else(|| BadInput(format!("--controller must be gfbtc or fbtc, got {s}")).into())
}

/// `--realization`: smooth, bangbang or adversarial (in any case).
fn parse_realization(s: &str) -> Result<RealizationKind> {
    match s.to_lowercase().as_str() {
        "smooth" => Ok(RealizationKind::Smooth),
        "bangbang" => Ok(RealizationKind::BangBang),
        "adversarial" => Ok(RealizationKind::Adversarial),
        _ => Err(BadInput(format!(
            "--realization must be smooth, bangbang or adversarial, got {s}"
        ))
        .into()),
    }
}

/// `--sim`: 1 or 2.
fn check_sim(sim: u32) -> Result<()> {
    if sim != 1 && sim != 2 {
        return Err(BadInput(format!("--sim must be 1 or 2, got {sim}")).into());
    }
    Ok(())
}

/// Fails with bad input unless a file can be written at `path` the way `write_atomic` writes
/// it: `path` names a file, not a directory, in an existing directory where a new file can be
/// created (probed by creating and removing an empty hidden file beside it). Called before a
/// long run, so that its result is not lost at the end; `option` names the flag in the message.
fn check_writable(option: &str, path: &Path) -> Result<()> {
    let cannot =
        |why: String| BadInput(format!("{option}: cannot write {}: {why}", path.display()));
    if path.is_dir() {
        return Err(cannot("it is a directory".into()).into());
    }
    let name = path
        .file_name()
        .ok_or_else(|| cannot("the path has no file name".into()))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut probe_name = std::ffi::OsString::from(".");
    probe_name.push(name);
    probe_name.push(format!(".probe-{}", std::process::id()));
    let probe = dir.join(probe_name);
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
        .map_err(|e| cannot(e.to_string()))?;
    std::fs::remove_file(&probe)
        .map_err(|e| cannot(format!("removing the probe {}: {e}", probe.display())))?;
    Ok(())
}

/// How often a progress line is printed when stderr is not a terminal.
const PROGRESS_EVERY: Duration = Duration::from_secs(5);

/// Progress on stderr: a bar on a terminal; otherwise (a cluster log) one line at the first
/// report and then at most one every [`PROGRESS_EVERY`].
struct Ticker {
    /// The bar, on a terminal.
    bar: Option<indicatif::ProgressBar>,
    /// When the next line is due (`None` before the first line); lines only.
    next_line: Mutex<Option<Instant>>,
    /// What the lines are about (`falsify`, `paper`, …).
    label: &'static str,
}

impl Ticker {
    /// A ticker for `len` steps.
    fn new(label: &'static str, len: u64) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::new(len);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} {msg}",
                )
                .expect("the template is a fixed literal using only indicatif's documented keys"),
            );
            bar
        });
        Ticker {
            bar,
            next_line: Mutex::new(None),
            label,
        }
    }

    /// Step `done` of `total`: the bar's message is `bar_msg`, a line reads
    /// `label: done/total line_msg`; each message is built only when shown.
    fn update(
        &self,
        done: u64,
        total: u64,
        bar_msg: impl FnOnce() -> String,
        line_msg: impl FnOnce() -> String,
    ) {
        if let Some(bar) = &self.bar {
            bar.set_length(total);
            bar.set_position(done);
            bar.set_message(bar_msg());
            return;
        }
        // Progress only: a poisoned lock skips the line.
        let Ok(mut next) = self.next_line.lock() else {
            return;
        };
        let now = Instant::now();
        if next.is_none_or(|t| now >= t) {
            *next = Some(now + PROGRESS_EVERY);
            eprintln!("{}: {done}/{total} {}", self.label, line_msg());
        }
    }

    /// Removes the bar (lines stay in the log).
    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// `secs` as `1h02m`, `3m05s` or `42s` (an estimate: `?` when not finite).
fn short_duration(secs: f64) -> String {
    if !secs.is_finite() || secs < 0.0 {
        return "?".into();
    }
    let s = secs.round() as u64;
    match (s / 3600, s % 3600 / 60, s % 60) {
        (0, 0, s) => format!("{s}s"),
        (0, m, s) => format!("{m}m{s:02}s"),
        (h, m, _) => format!("{h}h{m:02}m"),
    }
}

fn mark(v: VerdictLabel) -> &'static str {
    match v {
        VerdictLabel::Certified => "✓",
        VerdictLabel::Refuted => "✗",
        VerdictLabel::Inconclusive => "?",
        _ => "–",
    }
}

/// Prints a certification: one line per claim, `lmi: not requested` when the spec asked for
/// no LMI (so that a verdict without it is not read as one with it), the verdict line (which
/// counts the LMI as not requested) and the widths.
fn print_summary(title: &str, c: &Certification, lmi_requested: bool) {
    println!("{title}");
    for cl in &c.claims {
        println!("  {} {:<24} {}", mark(cl.verdict), cl.name, cl.detail);
    }
    if !lmi_requested {
        println!("lmi: not requested (the spec has no [lmi] table)");
    }
    let count = |v: VerdictLabel| c.claims.iter().filter(|c| c.verdict == v).count();
    let not_available: Vec<&str> = c
        .claims
        .iter()
        .filter(|c| c.verdict == VerdictLabel::NotAvailable)
        .map(|c| c.name.as_str())
        .collect();
    let mut notes = String::new();
    if !not_available.is_empty() {
        notes += &format!("; not available: {}", not_available.join(", "));
    }
    if !lmi_requested {
        notes += "; lmi not requested";
    }
    println!(
        "verdict: {} ({}/{} claims certified{notes})",
        if c.all_certified() {
            "certified"
        } else {
            "NOT certified"
        },
        count(VerdictLabel::Certified),
        c.claims.len() - not_available.len(),
    );
    print_widths(c);
}

/// The certified widths of the envelope beside their floor, per σ component.
fn print_widths(c: &Certification) {
    let Some(envelope) = c.sampled_sigma_upper() else {
        return;
    };
    let hull = c.hull.as_ref().map(|h| h.widths());
    let floor = c.claims.iter().find_map(|cl| match &cl.detail {
        gtrack::observer::ClaimDetail::ErrorHullWidth(w) => w.floor.clone(),
        _ => None,
    });
    println!("ultimate σ widths of the envelope gtrack produces (error hull ∩ Metzler):");
    println!(
        "  {:<4} {:>14} {:>14} {:>14} {:>14}",
        "σ", "floor (ref.)", "certified", "hull ≥", "Metzler (ct)"
    );
    let cell = |x: Option<f64>| x.map_or("—".to_string(), |x| format!("{x:.6}"));
    for (i, w) in envelope.iter().enumerate() {
        let metzler = c.design.as_ref().map(|d| d.width_sigma[i].to_f64());
        println!(
            "  {:<4} {:>14} {:>14} {:>14} {:>14}",
            i + 1,
            cell(floor.as_ref().map(|f| f[i])),
            format!("{w:.6}"),
            cell(hull.as_ref().map(|h| h.ultimate_lower[i])),
            cell(metzler),
        );
    }
    if let Some(d) = &c.design {
        let w: Vec<String> = d
            .width_sigma
            .iter()
            .map(|q| format!("{} ≈ {}", rational_to_string(q), rational_to_decimal(q, 6)))
            .collect();
        println!(
            "Metzler continuous-time ultimate width (σ), exact: [{}]",
            w.join(", ")
        );
    }
}

/// How a command ended, when it did not fail on bad input (exit 2): see [`EXIT_CODES`].
enum Outcome {
    /// A verdict, and it holds (exit 0).
    Ok,
    /// A verdict, and it fails (exit 1).
    NotCertified,
    /// No verdict (exit 3).
    NoVerdict,
}

impl Outcome {
    /// `Ok` exactly when `ok`, else `NotCertified`.
    fn of(ok: bool) -> Self {
        if ok {
            Outcome::Ok
        } else {
            Outcome::NotCertified
        }
    }

    /// A campaign's verdict as the command's outcome.
    fn of_campaign(v: CampaignVerdict) -> Self {
        match v.exit_code() {
            0 => Outcome::Ok,
            1 => Outcome::NotCertified,
            _ => Outcome::NoVerdict,
        }
    }

    fn exit_code(&self) -> ExitCode {
        ExitCode::from(match self {
            Outcome::Ok => 0,
            Outcome::NotCertified => 1,
            Outcome::NoVerdict => 3,
        })
    }
}

fn load_spec(path: &Path) -> std::result::Result<ObserverSpec, SpecError> {
    ObserverSpec::from_file(path)
}

/// Writes a certificate document (pretty JSON) atomically.
fn write_certificate(path: &Path, doc: &serde_json::Value) -> Result<()> {
    write_atomic(path, serde_json::to_string_pretty(doc)?.as_bytes())?;
    println!("certificate: {}", path.display());
    Ok(())
}

fn run(cli: Cli) -> Result<Outcome> {
    match cli.command {
        Command::Certify { spec, out } => certify_command(&spec, out.as_deref()),
        Command::Verify { cert } => verify_command(&cert),
        Command::Design(args) => design_command(&args),
        Command::Paper {
            out,
            seed,
            scenario,
        } => paper_command(&out, seed, &scenario),
        Command::Tube(args) => tube_command(&args),
        Command::Observe {
            spec,
            data,
            out,
            between,
            figure,
        } => observe_command(&spec, &data, (out.as_deref(), figure.as_deref()), between),
        Command::Falsify {
            campaign: args,
            merge,
            out,
        } => {
            let result = if merge.is_empty() {
                let cfg = campaign_config(&args)?;
                if let Some(out) = &out {
                    check_writable("--out", out)?;
                }
                campaign(&cfg)?
            } else {
                if let Some(out) = &out {
                    check_writable("--out", out)?;
                }
                merged(&merge)?
            };
            report_falsify(&result, out.as_deref())
        }
        Command::Simulate {
            replay: Some(wpath),
            out,
            ..
        } => replay_command(&wpath, out.as_deref()),
        Command::Simulate {
            sim,
            scenario,
            mode,
            controller,
            seed,
            kind,
            scale,
            estimator,
            gains,
            out,
            replay: None,
        } => simulate_command(&SimulateArgs {
            sim,
            scenario: scenario.as_deref(),
            mode: &mode,
            controller: &controller,
            seed,
            kind: &kind,
            scale: &scale,
            estimator: &estimator,
            gains: gains.as_deref(),
            out: out.as_deref(),
        }),
    }
}

/// `gtrack certify`.
fn certify_command(spec: &Path, out: Option<&Path>) -> Result<Outcome> {
    let s = load_spec(spec).map_err(BadInput::from)?;
    if let Some(out) = out {
        check_writable("--out", out)?;
    }
    let c = certify(&s);
    print_summary(
        &format!("gtrack certify {}", spec.display()),
        &c,
        s.lmi.is_some(),
    );
    if let Some(out) = out {
        write_certificate(out, &observer_certificate(&s, &c))?;
    }
    Ok(Outcome::of(c.all_certified()))
}

/// `gtrack observe`: the tight certified envelope on recorded data, row by row.
fn observe_command(
    spec: &Path,
    data: &Path,
    (out, figure): (Option<&Path>, Option<&Path>),
    between: bool,
) -> Result<Outcome> {
    use gtrack::observe::{write_header, write_row, Observe};
    use std::io::Write;
    let s = load_spec(spec).map_err(BadInput::from)?;
    out.map(|o| check_writable("--out", o)).transpose()?;
    figure.map(|f| check_writable("--figure", f)).transpose()?;
    let mut drawn = (Vec::new(), Vec::new());
    let mut run = Observe::new(&s).map_err(|e| BadInput(format!("{}: {e}", spec.display())))?;
    let bad = |e: gtrack::observe::ObserveError| BadInput(format!("{}: {e}", data.display()));
    let io = |e: std::io::Error| BadInput(format!("writing the envelope: {e}"));
    let streaming = data == Path::new("-");
    let mut buf: Vec<u8> = Vec::new();
    let mut sink: Box<dyn Write + '_> = match (streaming, out) {
        (true, Some(p)) => Box::new(
            std::fs::File::create(p)
                .map_err(|e| BadInput(format!("--out {}: {e}", p.display())))?,
        ),
        (true, None) => Box::new(std::io::stdout().lock()),
        (false, _) => Box::new(&mut buf),
    };
    write_header(&mut sink, run.n(), between).map_err(io)?;
    let mut emit = |run: &mut Observe, sample: &gtrack::observe::Sample| -> Result<()> {
        let r = run.push(sample).map_err(bad)?;
        if figure.is_some() {
            drawn.0.push(r.clone());
            drawn.1.push(sample.clone());
        }
        if let (Some(why), 1) = (&r.inconsistency, run.inconsistent_rows()) {
            eprintln!(
                "inconsistent: row {} (t = {}): {why}; the data contradict the spec's bounds, \
                 rows from here on certify nothing",
                r.row, r.t
            );
        }
        write_row(&mut sink, &r, between).map_err(io)?;
        if streaming {
            sink.flush().map_err(io)?;
        }
        Ok(())
    };
    if streaming {
        stdin_samples(&s, &bad, |sample| emit(&mut run, sample))?;
    } else {
        let text = std::fs::read_to_string(data)
            .map_err(|e| BadInput(format!("{}: cannot read: {e}", data.display())))?;
        let meas = gtrack::observe::parse_measurements(&text, &s).map_err(bad)?;
        for sample in &meas.rows {
            emit(&mut run, sample)?;
        }
    }
    drop(sink);
    if run.rows() == 0 {
        return Err(bad(gtrack::observe::ObserveError::Empty).into());
    }
    if let Some(f) = figure {
        let svg = gtrack::observe::envelope_figure(&s, &drawn.0, &drawn.1).to_svg()?;
        write_atomic(f, svg.as_bytes())?;
    }
    if !streaming {
        match out {
            Some(p) => write_atomic(p, &buf)?,
            None => std::io::stdout().write_all(&buf).map_err(io)?,
        }
    }
    eprintln!(
        "observe: {} rows, {} inconsistent{}",
        run.rows(),
        run.inconsistent_rows(),
        match run.first_inconsistency() {
            Some((row, t, _)) => format!(" (first: row {row}, t = {t})"),
            None => String::new(),
        }
    );
    Ok(Outcome::of(run.first_inconsistency().is_none()))
}

/// Reads measurement rows from standard input (header first, blank lines skipped) and hands
/// each parsed sample to `each` as soon as it is read.
fn stdin_samples(
    s: &ObserverSpec,
    bad: &dyn Fn(gtrack::observe::ObserveError) -> BadInput,
    mut each: impl FnMut(&gtrack::observe::Sample) -> Result<()>,
) -> Result<()> {
    use std::io::BufRead;
    let mut lines = std::io::stdin().lock().lines();
    let header = match lines.next() {
        Some(h) => h.map_err(|e| BadInput(format!("stdin: {e}")))?,
        None => return Err(bad(gtrack::observe::ObserveError::Empty).into()),
    };
    let cols = gtrack::observe::Columns::parse(&header, s).map_err(bad)?;
    let mut sample = gtrack::observe::Sample::default();
    for (i, line) in lines.enumerate() {
        let line = line.map_err(|e| BadInput(format!("stdin: {e}")))?;
        if line.trim().is_empty() {
            continue;
        }
        cols.parse_row(&line, i + 1, &mut sample).map_err(bad)?;
        each(&sample)?;
    }
    Ok(())
}

/// The tube of a TUBE.json for `falsify --tube`: re-verified first (a tube that does not verify,
/// or one whose verdict is not certified, is bad input).
fn load_tube(path: &Path) -> Result<gtrack::falsify::TubeClaim> {
    let bad = |why: String| BadInput(format!("--tube {}: {why}", path.display()));
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read: {e}")))?;
    let doc = gtrack::certificate::parse_document(&text)
        .map_err(|e| bad(format!("not a certificate's JSON: {e}")))?;
    if doc["kind"] != "tube" {
        return Err(bad(format!("kind {} is not a tube certificate", doc["kind"])).into());
    }
    let rep = verify(&doc).map_err(|e| bad(e.to_string()))?;
    if rep.conclusion() != Conclusion::Verified {
        return Err(bad(format!(
            "does not verify as certified (failed checks: {:?})",
            rep.failed()
        ))
        .into());
    }
    let d: gtrack::certificate::TubeDocument =
        serde_json::from_value(doc).map_err(|e| bad(format!("malformed: {e}")))?;
    let scale = gtrack::exact::parse_rational(&d.scale).map_err(|e| bad(e.to_string()))?;
    let covers = d.inputs.covered_loop().map_err(|e| bad(e.to_string()))?;
    Ok(gtrack::falsify::TubeClaim {
        rho: d.rho.into(),
        scale,
        document_sha256: d.document_sha256,
        covers: Some(Box::new(covers)),
    })
}

/// `gtrack verify`.
fn verify_command(cert: &Path) -> Result<Outcome> {
    let text = std::fs::read_to_string(cert)
        .map_err(|e| BadInput(format!("{}: cannot read: {e}", cert.display())))?;
    let doc = gtrack::certificate::parse_document(&text)
        .map_err(|e| BadInput(format!("{}: not JSON: {e}", cert.display())))?;
    let rep =
        verify(&doc).map_err(|e| anyhow::Error::new(e).context(cert.display().to_string()))?;
    println!("gtrack verify {}", cert.display());
    for c in &rep.checks {
        let mark = if c.passed() { "✓" } else { "✗" };
        println!("  {} {:<22} {}", mark, c.name, c.detail);
    }
    let conclusion = rep.conclusion();
    println!(
        "result: {}",
        match conclusion {
            Conclusion::Verified => "verified: every claim re-derived, certificate is certified",
            Conclusion::ConsistentNotCertified => {
                "consistent, but the certificate itself is not_certified"
            }
            _ => "REJECTED: some check failed",
        }
    );
    Ok(Outcome::of(conclusion == Conclusion::Verified))
}

/// The options of `gtrack design`.
#[derive(clap::Args)]
struct DesignArgs {
    /// The spec file.
    spec: PathBuf,
    /// Run the gain optimizer (required for now: it is what `design` does).
    #[arg(long)]
    optimize: bool,
    /// Weights of the σ components in the objective, comma separated (n values ≥ 0, not all
    /// 0), e.g. `1,0` for the position alone. Default: all 1.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    weights: Option<Vec<String>>,
    /// Largest |λ|·h allowed, an exact decimal > 0.
    #[arg(long, default_value = "0.2", allow_negative_numbers = true)]
    max_pole_step: String,
    /// Where to write the optimized spec (TOML).
    #[arg(long)]
    out_spec: Option<PathBuf>,
    /// Where to write the optimized design's observer certificate (JSON).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Where to write the optimized gain's error-hull record (JSON, `HullCertificate`).
    #[arg(long)]
    out_hull: Option<PathBuf>,
}

/// `gtrack design --optimize`.
fn design_command(args: &DesignArgs) -> Result<Outcome> {
    if !args.optimize {
        return Err(BadInput(
            "`gtrack design` needs --optimize (the only design mode so far)".into(),
        )
        .into());
    }
    let s = load_spec(&args.spec).map_err(BadInput::from)?;
    let step = gtrack::exact::parse_rational(&args.max_pole_step)
        .map_err(|e| BadInput(format!("--max-pole-step: {e}")))?;
    let weights = match &args.weights {
        None => None,
        Some(list) => Some(parse_weights(list)?),
    };
    if step <= 0 {
        return Err(BadInput(format!(
            "--max-pole-step must be > 0, got {}",
            args.max_pole_step
        ))
        .into());
    }
    for (option, path) in [
        ("--out-spec", &args.out_spec),
        ("--out", &args.out),
        ("--out-hull", &args.out_hull),
    ] {
        if let Some(path) = path {
            check_writable(option, path)?;
        }
    }
    let settings = OptimizeSettings {
        weights,
        max_pole_step: step,
        ..OptimizeSettings::default()
    };
    // Settings errors are input errors, before any search.
    settings
        .resolved_weights(s.n())
        .map_err(|e| BadInput(e.to_string()))?;
    let t0 = std::time::Instant::now();
    let ticker = Ticker::new("design --optimize", 0);
    let res = optimize_with_progress(&s, &settings, &mut |p| {
        let msg = || {
            let best = p.best.map_or("—".to_string(), |b| format!("{b:.6}"));
            format!("starts, {} candidates, best objective {best}", p.evaluated)
        };
        ticker.update(p.starts_done as u64, p.starts as u64, msg, msg);
    });
    ticker.finish();
    let res = match res {
        Ok(r) => r,
        Err(e @ OptimizeError::NothingCertified(_)) => {
            println!("gtrack design --optimize {}: {e}", args.spec.display());
            return Ok(Outcome::NotCertified);
        }
        Err(e) => return Err(BadInput(e.to_string()).into()),
    };
    print_optimized(&args.spec, &res, t0.elapsed().as_secs_f64());
    if let Some(path) = &args.out_spec {
        write_atomic(path, res.spec_toml().as_bytes())?;
        println!("optimized spec: {}", path.display());
    }
    if let Some(path) = &args.out {
        write_certificate(path, &observer_certificate(&res.spec, &res.certification))?;
    }
    if let Some(path) = &args.out_hull {
        let doc = serde_json::to_string_pretty(&res.hull.certificate())?;
        write_atomic(path, doc.as_bytes())?;
        println!("error-hull record: {}", path.display());
    }
    Ok(Outcome::Ok)
}

/// `--weights`: each entry a finite decimal.
fn parse_weights(list: &[String]) -> Result<Vec<f64>> {
    list.iter()
        .map(|w| {
            w.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| BadInput(format!("--weights: `{w}` is not a finite number")).into())
        })
        .collect()
}

/// The result table: per component the floor and the certified width at both gains.
fn print_optimized(spec: &Path, res: &Optimized, seconds: f64) {
    println!(
        "gtrack design --optimize {} ({} candidates certified, {} refused, {seconds:.1} s{})",
        spec.display(),
        res.evaluated - res.rejected,
        res.rejected,
        if res.budget_exhausted {
            ", budget exhausted"
        } else {
            ""
        }
    );
    println!(
        "  objective Σ wᵢ·Wᵢ/Wᵢ(given), weights {:?}: given {:.6}, optimized {:.6} (best found, not a proven optimum)",
        res.weights, res.reference.objective, res.winner.objective
    );
    println!(
        "  {:<10} {:>12} {:>14} {:>12} {:>14}",
        "component", "floor given", "given gain", "floor opt.", "optimized"
    );
    for (i, (g, o)) in res
        .reference
        .components
        .iter()
        .zip(&res.winner.components)
        .enumerate()
    {
        println!(
            "  σ[{i}]{:<6} {:>12.6} {:>14.6} {:>12.6} {:>14.6}",
            "", g.floor, g.upper, o.floor, o.upper
        );
    }
    println!("  (certified upper bounds of the error-hull ultimate width; floors are binary64 reference values)");
    println!("  given L = {}", res.reference.l);
    match &res.spec.poles {
        Some(p) => {
            let p: Vec<String> = p.iter().map(|p| p.to_decimal(6)).collect();
            println!("  optimized poles [{}], L = {}", p.join(", "), res.winner.l);
        }
        None => println!(
            "  optimized L = {} (entry search over every output; no placed poles)",
            res.winner.l
        ),
    }
    if res.lmi_p_dropped {
        println!("  note: the spec's [lmi] P belonged to the given gain's E and is dropped; the LMI is re-proposed");
    }
    let claims = &res.certification.claims;
    let failed = claims.iter().find(|c| {
        !matches!(
            c.verdict,
            VerdictLabel::Certified | VerdictLabel::NotAvailable
        )
    });
    let unavailable = claims
        .iter()
        .find(|c| c.verdict == VerdictLabel::NotAvailable);
    match (failed, unavailable) {
        (Some(c), _) => println!(
            "  note: `certify` of the optimized spec does not certify every claim (first: {}); \
             the error-hull widths above are certified",
            c.name
        ),
        (None, Some(c)) => println!(
            "  note: for the optimized gain some Metzler claims do not apply (first: {}); \
             `certify` certifies its envelope through the error hull",
            c.name
        ),
        (None, None) => {}
    }
}

/// The scenario files of `gtrack paper --scenario`, read and checked to have what the job
/// runs: both gain sets, the paper set with its G.
fn paper_scenarios(paths: &[PathBuf]) -> Result<Vec<gtrack::sim::ScenarioFile>> {
    let mut files = Vec::with_capacity(paths.len());
    for p in paths {
        let f = gtrack::sim::ScenarioFile::from_file(p).map_err(BadInput::from)?;
        for (mode, gains) in [
            (Mode::Certified, ObserverGains::Optimized),
            (Mode::Paper, ObserverGains::Paper),
        ] {
            f.scenario(mode, Some(gains)).map_err(|e| {
                BadInput(format!(
                    "{e} (gtrack paper runs both gain sets of {})",
                    p.display()
                ))
            })?;
        }
        files.push(f);
    }
    Ok(files)
}

/// `gtrack paper`.
fn paper_command(out: &Path, seed: u64, scenarios: &[PathBuf]) -> Result<Outcome> {
    let files = paper_scenarios(scenarios)?;
    let n = if files.is_empty() { 2 } else { files.len() };
    let ticker = Ticker::new("paper", gtrack::paper::paper_steps(n));
    let t0 = Instant::now();
    let tick = |done, total, what: &str| {
        ticker.update(done, total, || what.to_string(), || what.to_string());
    };
    let res = if files.is_empty() {
        gtrack::paper::run_paper(out, seed, &tick)
    } else {
        gtrack::paper::run_paper_on(out, seed, &files, &tick)
    };
    ticker.finish();
    let res = res?;
    println!(
        "gtrack paper --out {} --seed {seed}  ({:.1} s)",
        out.display(),
        t0.elapsed().as_secs_f64()
    );
    println!(
        "{:<4} {:<5} {:<10} {:<6} {:>10} {:>10} {:>9} {:>9} {:>10} {:>6} {:>6}  admissible",
        "sim",
        "seed",
        "mode",
        "ctl",
        "final (m)",
        "max (m)",
        "wid x",
        "wid y",
        "margin",
        "σ viol",
        "θv viol"
    );
    for r in &res.rows {
        let s = &r.summary;
        println!(
            "{:<4} {:<5} {:<10} {:<6} {:>10.3} {:>10.3} {:>9.3} {:>9.3} {:>10.3} {:>6} {:>6}  {}",
            r.sim,
            s.seed,
            format!("{:?}", s.mode).to_lowercase(),
            {
                let mut ctl = format!("{:?}", s.controller).to_uppercase();
                if s.mode != Mode::Paper && s.estimator != Estimator::default() {
                    ctl = format!("{ctl}/{}", s.estimator.label());
                }
                if s.mode == Mode::Certified && s.observer_gains == ObserverGains::Paper {
                    ctl.push_str("/paper-gains");
                }
                ctl
            },
            s.final_error,
            s.max_error,
            s.end_widths[0],
            s.end_widths[2],
            s.min_margin,
            s.violations,
            s.theta_v_violations,
            s.inadmissible.as_deref().unwrap_or("yes")
        );
    }
    for c in &res.certificates {
        println!("certificate {}: {c}", c.file);
    }
    println!("report: {}", out.join("report.html").display());
    Ok(Outcome::of(res.succeeded()))
}

/// The options of a falsification campaign (`gtrack falsify` without `--merge`).
#[derive(clap::Args)]
struct CampaignArgs {
    /// Simulation 1 or 2 of section VII (ignored with --spec).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    sim: u32,
    /// An LTI observer spec to attack instead of the robot.
    #[arg(long)]
    spec: Option<PathBuf>,
    /// A robot scenario file (docs/scenario-format.md) to attack instead of --sim.
    #[arg(long, conflicts_with_all = ["sim", "spec"])]
    scenario: Option<PathBuf>,
    /// certified, paper (errata E2, E3, E12 as printed) or paper-noise (E2 alone).
    #[arg(long, default_value = "certified")]
    mode: String,
    /// gfbtc or fbtc (robot only).
    #[arg(long, default_value = "gfbtc")]
    controller: String,
    /// Observer gains of certified mode (robot only): optimized (the certified
    /// configuration) or paper (L = [25, 150] with its G); default: the scenario's
    /// `observer.default` (optimized for --sim). Paper modes always run the paper's.
    #[arg(long)]
    gains: Option<String>,
    /// Robot only: multiply every slip, disturbance and noise bound by this exact scale (e.g.
    /// 1/10 or 0.1, as `simulate --scale`); realizations are drawn from the scaled bounds and
    /// the scale is stored in the result and its witnesses.
    #[arg(long, default_value = "1", allow_negative_numbers = true)]
    scale: String,
    /// Number of runs (all shards together), ≥ 1.
    #[arg(long, default_value_t = 1000, allow_negative_numbers = true)]
    runs: u64,
    /// Seed of the campaign.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    seed: u64,
    /// This process's shard, i/K (0 ≤ i < K).
    #[arg(long, default_value = "0/1")]
    shard: String,
    /// mc, adversarial or mixed.
    #[arg(long, default_value = "mc")]
    strategy: String,
    /// What adversarial chains minimize: margin (the σ margin, the soundness search) or
    /// tracking (minus the settled tracking error max(|x − x_d|, |y − y_d|) over t ≥ 2 s,
    /// robot only: the worst tracking error to hold against a certified tube) or tube (minus
    /// the largest |σ − σ_d|/ρ over t ≥ 2 s against --tube: a search for a sample above the
    /// tube). Needs --strategy adversarial or mixed.
    #[arg(long, default_value = "margin")]
    objective: String,
    /// Where the runs start (robot only): fixed (the scenario's true state x0) or box (each
    /// run draws its true state with σ(0) in the σ(0) box, half the draws at corners; the
    /// speed stays x0's, which the controller knows; stored in the witness).
    #[arg(long, default_value = "fixed")]
    initial: String,
    /// A verified TUBE.json (`gtrack tube --out`) to hold every admissible robot run against,
    /// sample by sample: a sample above ρ is an escape (exit 1). The tube must be certified at
    /// the campaign's --scale on the same grid; run it on the scenario the tube covers (e.g.
    /// examples/scenarios/tube-sim1.toml for `tube --sim 1 --start on-reference`).
    #[arg(long, value_name = "TUBE.json")]
    tube: Option<PathBuf>,
    /// Random draws at the start of each adversarial chain (default 4).
    #[arg(long)]
    restarts: Option<u32>,
    /// Local moves of each adversarial chain after its draws (default 28).
    #[arg(long)]
    moves: Option<u32>,
}

/// The campaign of the command line, validated.
fn campaign_config(a: &CampaignArgs) -> Result<CampaignConfig> {
    let mode = parse_mode(&a.mode)?;
    let scale = gtrack::exact::parse_rational(&a.scale)
        .map_err(|e| BadInput(format!("--scale {}: {e}", a.scale)))?;
    let gains = a.gains.as_deref().map(parse_gains).transpose()?;
    let mut cfg = match (&a.spec, &a.scenario) {
        (Some(_), _) if scale != 1 => return Err(BadInput(
            "--scale applies to robot campaigns (--sim), not to an LTI --spec (edit its bounds)"
                .into(),
        )
        .into()),
        (Some(p), _) => CampaignConfig::lti(load_spec(p).map_err(BadInput::from)?, mode),
        (None, Some(p)) => {
            let file = gtrack::sim::ScenarioFile::from_file(p).map_err(BadInput::from)?;
            file.scenario(mode, gains).map_err(BadInput::from)?;
            let mut cfg = CampaignConfig::robot(1, mode);
            cfg.target = gtrack::falsify::Target::Scenario {
                gains: gains.unwrap_or(file.default_gains()),
                file: Box::new(file),
                scale,
            };
            cfg
        }
        (None, None) => {
            check_sim(a.sim)?;
            let mut cfg = CampaignConfig::robot(a.sim, mode);
            cfg.target = gtrack::falsify::Target::Robot {
                sim: a.sim,
                gains: gains.unwrap_or(ObserverGains::Optimized),
                scale,
            };
            cfg
        }
    };
    cfg.controller = parse_controller(&a.controller)?;
    cfg.runs = a.runs;
    cfg.seed = a.seed;
    cfg.shard = a
        .shard
        .parse()
        .map_err(|e| BadInput(format!("--shard {}: {e}", a.shard)))?;
    cfg.strategy = a
        .strategy
        .parse()
        .map_err(|e| BadInput(format!("--strategy {}: {e}", a.strategy)))?;
    cfg.strategy = chain_lengths(cfg.strategy, a.restarts, a.moves)?;
    cfg.tube = a.tube.as_deref().map(load_tube).transpose()?;
    cfg.initial = a
        .initial
        .parse()
        .map_err(|e| BadInput(format!("--initial {}: {e}", a.initial)))?;
    cfg.objective = a
        .objective
        .parse()
        .map_err(|e| BadInput(format!("--objective {}: {e}", a.objective)))?;
    cfg.validate().map_err(|e| BadInput(format!("{e}")))?;
    Ok(cfg)
}

/// `strategy` with the chain lengths of `--restarts` and `--moves` (refused for Monte Carlo,
/// which has no chains).
fn chain_lengths(
    strategy: Strategy,
    restarts: Option<u32>,
    moves: Option<u32>,
) -> Result<Strategy> {
    let set = |r: &mut u32, m: &mut u32| {
        *r = restarts.unwrap_or(*r);
        *m = moves.unwrap_or(*m);
    };
    let mut strategy = strategy;
    match &mut strategy {
        Strategy::Adversarial {
            restarts: r,
            moves: m,
        }
        | Strategy::Mixed {
            restarts: r,
            moves: m,
        } => set(r, m),
        _ if restarts.is_some() || moves.is_some() => {
            return Err(BadInput(
                "--restarts and --moves set adversarial chains; --strategy mc has none".into(),
            )
            .into())
        }
        _ => {}
    }
    Ok(strategy)
}

/// Restores the default action of SIGPIPE (Rust ignores it, so `gtrack … | head` would panic
/// on the first print after the reader left): the process ends quietly, as Unix tools do.
/// Results are written atomically, so none is left half written.
fn default_sigpipe() {
    use nix::sys::signal::{signal, SigHandler, Signal};
    // SAFETY: installs the default disposition before any thread exists; no handler runs.
    let _ = unsafe { signal(Signal::SIGPIPE, SigHandler::SigDfl) };
}

/// Sets `stop` on Ctrl-C, SIGTERM (what batch schedulers send before killing a job) or SIGHUP,
/// saying once on stderr that the campaign stops and keeps its partial result.
fn stop_on_signals(stop: Arc<AtomicBool>) {
    let installed = ctrlc::set_handler(move || {
        if !stop.swap(true, Ordering::SeqCst) {
            eprintln!(
                "stopping: finishing the runs in progress; the partial result is reported \
                 (no verdict, exit 3, unless an escape was found)"
            );
        }
    });
    if let Err(e) = installed {
        eprintln!("warning: cannot catch Ctrl-C/SIGTERM ({e}): a stop will lose the result");
    }
}

/// Runs a campaign with progress on stderr; Ctrl-C or SIGTERM stops it between runs (the
/// partial result is still reported and written).
fn campaign(cfg: &CampaignConfig) -> Result<CampaignResult> {
    let stop = Arc::new(AtomicBool::new(false));
    stop_on_signals(stop.clone());
    let ticker = Ticker::new("falsify", cfg.runs);
    let res = run_campaign(
        cfg,
        |p| {
            ticker.update(
                p.done,
                p.total,
                || {
                    format!(
                        "{:.0} runs/s, escapes {}, worst margin {:.4}",
                        p.runs_per_s, p.escapes, p.worst_margin
                    )
                },
                || {
                    let eta = p.total.saturating_sub(p.done) as f64 / p.runs_per_s;
                    format!(
                        "runs, {:.1} runs/s, escapes {}, worst margin {:.4}, ETA {}",
                        p.runs_per_s,
                        p.escapes,
                        p.worst_margin,
                        short_duration(eta)
                    )
                },
            );
        },
        &stop,
    );
    ticker.finish();
    Ok(res.map_err(|e| BadInput(e.to_string()))?)
}

/// Reads and merges shard results.
fn merged(paths: &[PathBuf]) -> Result<CampaignResult> {
    let mut parts = Vec::new();
    for p in paths {
        let text = std::fs::read_to_string(p)
            .map_err(|e| BadInput(format!("{}: cannot read: {e}", p.display())))?;
        parts.push(
            CampaignResult::from_json(&text)
                .map_err(|e| BadInput(format!("{}: {e}", p.display())))?,
        );
    }
    Ok(merge_results(&parts).map_err(|e| BadInput(format!("--merge: {e}")))?)
}

/// Prints a campaign's counts (escapes split into σ and θ/v) and, unless it reached a clean
/// verdict, why not; writes its JSON. The outcome is the result's [`CampaignVerdict`].
fn report_falsify(result: &CampaignResult, out: Option<&Path>) -> Result<Outcome> {
    let json = result.to_json();
    let v: serde_json::Value = serde_json::from_str(&json)?;
    // The counts as the result JSON writes them (its own number format).
    let pick = |k: &str| {
        v.get(k)
            .map(|x| x.to_string())
            .ok_or_else(|| anyhow::anyhow!("the campaign result has no `{k}`"))
    };
    println!(
        "runs {}, admissible {}, escapes {} (σ {}, θ/v {}), worst margin {}, complete {}",
        pick("runs")?,
        pick("admissible")?,
        pick("escapes")?,
        pick("sigma_escapes")?,
        pick("theta_v_escapes")?,
        pick("worst_margin")?,
        pick("complete")?
    );
    for (key, e) in &result.tally.failure_examples {
        let n = result.tally.failures.get(key).copied().unwrap_or(0);
        println!(
            "failed runs ({key}): {n}, neither admissible nor escapes; the first, run {}: {}",
            e.run, e.message
        );
    }
    if result.tally.between_checked > 0 {
        println!(
            "between samples: {} periods checked against the period box, escapes {}, worst margin {}",
            result.tally.between_checked,
            pick("between_escapes")?,
            pick("worst_between_margin")?
        );
    }
    print_robot_statistics(&result.tally);
    let verdict = result.verdict();
    match verdict {
        CampaignVerdict::NoEscape { .. } => {}
        CampaignVerdict::Escape { .. } if result.tally.complete => {}
        CampaignVerdict::Escape { .. } => println!(
            "incomplete: {} of {} planned runs done (the escapes found stand)",
            result.tally.runs, result.tally.planned
        ),
        _ => println!("{verdict}"),
    }
    if let Some(path) = out {
        write_atomic(path, json.as_bytes())?;
        println!("result: {}", path.display());
    }
    Ok(Outcome::of_campaign(verdict))
}

/// The robot campaign's statistics (tracking, informative θ/v samples, coverage of the
/// bounds): observations over the drawn realizations, printed only when there are any.
fn print_robot_statistics(tally: &gtrack::falsify::Tally) {
    if let Some(all) = &tally.worst_tracking_error_all {
        let settled = tally
            .worst_tracking_error
            .map_or_else(|| "no sample".to_owned(), |e| e.to_string());
        println!(
            "worst tracking error |σ − σ_d| over the admissible runs: t ≥ {} s {settled}; whole run {all}",
            gtrack::sim::TRACKING_FROM
        );
    }
    if let Some(t) = &tally.tube {
        println!(
            "tube (--tube): {} admissible runs held against it at {} axis samples, {} samples \
             above it in {} runs; the largest |σ − σ_d| / ρ was {:.4} (t ≥ {} s: {:.4}, so ρ \
             is {:.1}× the worst error there)",
            t.runs,
            t.samples,
            t.violations,
            t.runs_violating,
            t.worst_ratio,
            gtrack::sim::TRACKING_FROM,
            t.worst_ratio_settled,
            1.0 / t.worst_ratio_settled
        );
    }
    let hist = &tally.tracking_histogram;
    if hist.total() > 0 {
        println!(
            "tracking error per admissible run (max of the axes, t ≥ {} s), runs at or below: {hist}",
            gtrack::sim::TRACKING_FROM
        );
    }
    let inf = &tally.theta_v_informative;
    if inf.samples > 0 {
        let pct = |n: u64| 100.0 * n as f64 / inf.samples as f64;
        println!(
            "θ/v checks: heading informative at {} of {} samples ({:.1} %), speed at {} ({:.1} %); \
             an uninformative enclosure cannot be left and is not counted as a pass",
            inf.heading,
            inf.samples,
            pct(inf.heading),
            inf.speed,
            pct(inf.speed)
        );
    }
    if tally.coverage.samples > 0 {
        // The generators' reach (a statistic, not a claim); the rates are in the JSON.
        println!(
            "coverage over the admissible runs' samples: {}",
            tally.coverage
        );
    }
}

/// `gtrack simulate --replay`: re-runs a robot witness with its log and figures, or an LTI
/// witness, and says whether it reproduced what the campaign recorded. Exit 1 when it did not
/// (or, reproduced, when it is an escape), 0 for a reproduced contained run.
fn replay_command(wpath: &Path, out: Option<&Path>) -> Result<Outcome> {
    let text = std::fs::read_to_string(wpath)
        .map_err(|e| BadInput(format!("{}: cannot read: {e}", wpath.display())))?;
    let w = Witness::from_json(&text).map_err(|e| BadInput(format!("{}: {e}", wpath.display())))?;
    let bad = |e: gtrack::falsify::FalsifyError| BadInput(format!("{}: {e}", wpath.display()));
    let rep = if let TargetSummary::Robot { .. } | TargetSummary::Scenario { .. } = w.config.target
    {
        let mut log = Vec::new();
        let rep = replay_robot(&w, &mut log).map_err(bad)?;
        let sum = rep
            .summary
            .as_ref()
            .expect("a robot replay always carries its run summary");
        println!("{}", serde_json::to_string_pretty(sum)?);
        print_reproduced(&w, &rep);
        if let Some(dir) = out {
            let report = RunReport {
                summary: sum,
                after_transient: gtrack::sim::log_stats(&log, gtrack::sim::STATS_FROM),
            };
            write_run_outputs(dir, "Replayed witness", &log, &report)?;
        }
        rep
    } else {
        let rep = replay(&w).map_err(bad)?;
        println!("{}", rep.to_json());
        print_reproduced(&w, &rep);
        if let Some(dir) = out {
            std::fs::create_dir_all(dir)
                .map_err(|e| BadInput(format!("{}: {e}", dir.display())))?;
            write_atomic(dir.join("summary.json"), rep.to_json().as_bytes())?;
            println!("wrote {}/summary.json", dir.display());
        }
        rep
    };
    Ok(if !rep.reproduced {
        Outcome::NotCertified
    } else {
        Outcome::of(!rep.escape)
    })
}

/// `reproduced: true`, or `reproduced: false` with what the witness recorded beside what the
/// replay found.
fn print_reproduced(w: &Witness, rep: &Replay) {
    if rep.reproduced {
        println!("reproduced: true");
        return;
    }
    let admissible = |r: bool| if r { "admissible" } else { "inadmissible" };
    println!(
        "reproduced: false (witness: margin {:e}, σ violations {}, θ/v violations {}, escape {}, \
         admissible; replay: margin {:e}, σ violations {}, θ/v violations {}, escape {}, {})",
        w.margin,
        w.sigma_violations,
        w.theta_v_violations,
        w.escape,
        rep.margin,
        rep.sigma_violations,
        rep.theta_v_violations,
        rep.escape,
        admissible(rep.inadmissible.is_none())
    );
}

/// The options of `gtrack simulate` (without `--replay`).
struct SimulateArgs<'a> {
    sim: u32,
    scenario: Option<&'a Path>,
    mode: &'a str,
    controller: &'a str,
    seed: u64,
    kind: &'a str,
    scale: &'a str,
    estimator: &'a str,
    gains: Option<&'a str>,
    out: Option<&'a Path>,
}

/// `--gains`: optimized or paper (in any case).
fn parse_gains(s: &str) -> Result<gtrack::sim::ObserverGains> {
    gtrack::sim::ObserverGains::parse(s)
        .ok_or_else(|| BadInput(format!("--gains must be optimized or paper, got {s}")).into())
}

/// `--estimator`: centre or luenberger-in-envelope (in any case).
fn parse_estimator(s: &str) -> Result<Estimator> {
    match s.to_lowercase().as_str() {
        "centre" | "center" => Ok(Estimator::Centre),
        "luenberger-in-envelope" | "luenberger" => Ok(Estimator::LuenbergerInEnvelope),
        _ => Err(BadInput(format!(
            "--estimator must be centre or luenberger-in-envelope, got {s}"
        ))
        .into()),
    }
}

/// The scenario file of a run: `--scenario FILE`, or the shipped file of `--sim 1|2`.
fn load_scenario(sim: u32, scenario: Option<&Path>) -> Result<gtrack::sim::ScenarioFile> {
    match scenario {
        Some(p) => Ok(gtrack::sim::ScenarioFile::from_file(p).map_err(BadInput::from)?),
        None => {
            check_sim(sim)?;
            gtrack::sim::ScenarioFile::simulation(sim)
                .ok_or_else(|| BadInput(format!("--sim must be 1 or 2, got {sim}")).into())
        }
    }
}

/// The scenario `file` runs in `mode` with `gains` (`None`: the file's default), its bounds
/// scaled by `--scale`.
fn scaled_scenario(
    file: &gtrack::sim::ScenarioFile,
    mode: Mode,
    gains: Option<gtrack::sim::ObserverGains>,
    scale: &str,
) -> Result<gtrack::sim::Scenario> {
    let q = gtrack::exact::parse_rational(scale)
        .map_err(|e| BadInput(format!("--scale {scale}: {e}")))?;
    let mut s = file.scenario(mode, gains).map_err(BadInput::from)?;
    s.bounds = s
        .bounds
        .scaled(&q)
        .map_err(|e| BadInput(format!("--scale {scale}: {e}")))?;
    Ok(s)
}

/// `gtrack tube`: certify one scale, or bisect for S* (`--max-scale`).
/// The options of `gtrack tube`.
#[derive(clap::Args)]
struct TubeArgs {
    /// Simulation 1 or 2 (its certified configuration: optimized observer gains): a
    /// shorthand for --scenario examples/scenarios/sim{1,2}.toml.
    #[arg(long, default_value_t = 1)]
    sim: u32,
    /// A robot scenario file (docs/scenario-format.md) instead of --sim: the tube is about its
    /// certified configuration (default observer gains) tracking the reference its
    /// `[reference]` designs. The file's text is pinned in the certificate.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Uncertainty scale S, an exact decimal (with --max-scale: the upper end of the
    /// bisection).
    #[arg(long, default_value = "1")]
    scale: String,
    /// Bisect for the largest certified scale S* in [0, --scale] (12 halvings). TUBE.json then
    /// states `certified_scale` and `refused_scale`, the smallest scale tried that did not
    /// certify and why; `gtrack verify` re-runs the argument there.
    #[arg(long)]
    max_scale: bool,
    /// Where the robot starts: `paper` (alias `scenario`: the scenario's own x0 and σ(0) box,
    /// not scaled; section VII's for --sim) or `on-reference` (on the reference, σ(0) box =
    /// σ_d(0) ± S × the scenario's half-widths).
    #[arg(long, default_value = "paper")]
    start: String,
    /// Where to write the tube certificate JSON (atomically).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Where to write the bounds the argument carried, per grid time, as CSV (atomically):
    /// ρ, the velocity and estimator error bounds, the feedback bound |K(e + ½ε)|, the heading
    /// width bound A, the speed range, and per period the command bound U and the lumped Δ
    /// bound by source (rotation, slip, disturbance) and per axis. With --max-scale, at S*.
    /// Shows where the bound grows, e.g. why a scale is not certified.
    #[arg(long)]
    trace: Option<PathBuf>,
}

fn tube_command(a: &TubeArgs) -> Result<Outcome> {
    let (scale, max, out) = (a.scale.as_str(), a.max_scale, a.out.as_deref());
    let file = load_scenario(a.sim, a.scenario.as_deref())?;
    let start = gtrack::tube::Start::parse(&a.start).ok_or_else(|| {
        BadInput(format!(
            "--start {}: expected paper, scenario or on-reference",
            a.start
        ))
    })?;
    let q = gtrack::exact::parse_rational(scale)
        .map_err(|e| BadInput(format!("--scale {scale}: {e}")))?;
    if let Some(out) = out {
        check_writable("--out", out)?;
    }
    if let Some(trace) = &a.trace {
        check_writable("--trace", trace)?;
    }
    // The loop's heading switch W is the scenario's `controller.heading_switch`: the tube is
    // about the loop the file describes (to certify another W, copy the file and set it).
    let switch = file
        .scenario(Mode::Certified, None)
        .map_err(BadInput::from)?
        .heading_estimate_width;
    let s = gtrack::tube::tube_base(&file, switch)?;
    let reference = gtrack::reference::design(
        file.reference_spec(),
        &gtrack::reference::DesignOptions::default(),
    )
    .map_err(|e| anyhow::Error::new(e).context("reference"))?
    .reference;
    let settings = gtrack::tube::TubeSettings::default();
    let (outcome, certified_scale) = if max {
        let m =
            gtrack::tube::max_scale(&s, &reference, start, &q, TUBE_BISECTION_STEPS, &settings)?;
        for (sc, ok) in &m.tried {
            println!(
                "S = {:<12} {}",
                nearest_f64(sc),
                if *ok { "certified" } else { "not certified" }
            );
        }
        match (&m.certified_scale, &m.first_failure) {
            (Some(c), _) => println!("S* = {} ({})", nearest_f64(c), c),
            (None, _) => println!("S*: nothing certified, not even S = 0"),
        }
        if let Some(f) = &m.first_failure {
            println!("at the smallest uncertified scale tried: {f}");
        }
        let search = m.search();
        (m.outcome, Some(search))
    } else {
        (
            gtrack::tube::certify_start(&s, &reference, start, &q, &settings)?,
            None,
        )
    };
    print_tube(&s, &outcome);
    if let Some(trace) = &a.trace {
        write_atomic(
            trace,
            gtrack::tube::trace_csv(&outcome, s.h.to_f64()).as_bytes(),
        )?;
        println!("trace: {}", trace.display());
    }
    if let Some(out) = out {
        let doc = gtrack::certificate::tube_certificate(
            &file,
            switch,
            &reference,
            start,
            &outcome,
            certified_scale.as_ref(),
        )?;
        write_certificate(out, &doc)?;
    }
    Ok(Outcome::of(outcome.certified()))
}

/// Bisection steps of `gtrack tube --max-scale` (resolution 2⁻¹² of the upper end).
const TUBE_BISECTION_STEPS: u32 = 12;

/// The binary64 nearest to `q`, for display (`Rational::to_f64` rounds toward zero, which
/// prints 1/50 as 0.019999999999999997).
fn nearest_f64(q: &gtrack::exact::Rational) -> f64 {
    let f = q.to_f64();
    let g = if *q > 0 { f.next_up() } else { f.next_down() };
    use gtrack::exact::Rational;
    match (Rational::from_f64(f), Rational::from_f64(g)) {
        (Some(a), Some(b)) if Rational::from(q - &b).abs() < Rational::from(q - &a).abs() => g,
        _ => f,
    }
}

/// The summary of a tube outcome on standard output.
fn print_tube(s: &gtrack::sim::Scenario, o: &gtrack::tube::TubeOutcome) {
    println!(
        "{}, S = {} ({}), heading switch {} rad",
        s.name,
        nearest_f64(&o.scale),
        o.scale,
        s.heading_estimate_width
    );
    match &o.verdict {
        gtrack::tube::TubeVerdict::Certified {
            margin,
            rho,
            rho_ultimate,
        } => {
            let max0 = rho
                .iter()
                .fold([0.0f64; 2], |m, r| [m[0].max(r[0]), m[1].max(r[1])]);
            println!("verdict: certified (invariance margin {margin:.3e})");
            println!(
                "rho_ultimate (t >= {} s): x {:.6} m, y {:.6} m",
                o.settings.ultimate_from, rho_ultimate[0], rho_ultimate[1]
            );
            println!(
                "rho max over the run:     x {:.6} m, y {:.6} m",
                max0[0], max0[1]
            );
        }
        gtrack::tube::TubeVerdict::Inconclusive { failure } => {
            println!("verdict: inconclusive: {failure}");
        }
        _ => println!("verdict: unknown"),
    }
    print_heading_width(s.heading_estimate_width, s.h.to_f64(), &o.tube);
    let d = &o.delta_max;
    println!(
        "largest Δ bound by source (m/s²): rotation/speed ratio {:.4}, slip {:.4}, disturbance {:.4}",
        d.rotation, d.slip, d.disturbance
    );
}

/// The a priori width bound A_k of the loop's heading enclosure: A_0, its last value, and up to
/// which grid time it proves that the loop uses the enclosure's centre (A_k < W).
fn print_heading_width(w: f64, h: f64, tube: &[gtrack::tube::TubeState]) {
    let (Some(first), Some(last)) = (tube.first(), tube.last()) else {
        return;
    };
    let centre = tube.iter().take_while(|st| st.theta_width < w).count();
    let until = if centre == tube.len() {
        "the whole run".to_string()
    } else if centre == 0 {
        "no grid time".to_string()
    } else {
        format!("t ≤ {:.3} s", (centre - 1) as f64 * h)
    };
    println!(
        "heading enclosure width bound: A_0 {:.4} rad, A at t = {:.3} s {:.4} rad; centre branch proved for {until}",
        first.theta_width,
        (tube.len() - 1) as f64 * h,
        last.theta_width
    );
}

/// `gtrack simulate`.
fn simulate_command(a: &SimulateArgs<'_>) -> Result<Outcome> {
    let file = load_scenario(a.sim, a.scenario)?;
    let mode = parse_mode(a.mode)?;
    let controller = parse_controller(a.controller)?;
    let kind = parse_realization(a.kind)?;
    let opts = gtrack::sim::RunOptions {
        estimator: parse_estimator(a.estimator)?,
        ..Default::default()
    };
    let gains = a.gains.map(parse_gains).transpose()?;
    let s = scaled_scenario(&file, mode, gains, a.scale)?;
    let reference = gtrack::reference::design(
        file.reference_spec(),
        &gtrack::reference::DesignOptions::default(),
    )
    .map_err(|e| anyhow::Error::new(e).context("reference"))?
    .reference;
    let r = gtrack::sim::Realization::draw(kind, a.seed, &s.bounds);
    let mut log = Vec::new();
    let sum = gtrack::sim::run_with(&s, &reference, &r, mode, controller, Some(&mut log), opts)?;
    let report = RunReport {
        summary: &sum,
        after_transient: gtrack::sim::log_stats(&log, gtrack::sim::STATS_FROM),
    };
    println!("{}", serde_json::to_string_pretty(&report)?);
    if let Some(dir) = a.out {
        let title = format!(
            "{}, {mode:?}, {controller:?}, seed {}, scale {}",
            capitalized(file.name()),
            a.seed,
            a.scale
        );
        write_run_outputs(dir, &title, &log, &report)?;
    }
    if let Some(why) = &sum.inadmissible {
        eprintln!("no verdict: this realization is not admissible: {why}");
        return Ok(Outcome::NoVerdict);
    }
    if sum.heading_informative == 0 {
        eprintln!(
            "note: the heading enclosure was uninformative (≥ 2π) at every sample: its containment tested nothing"
        );
    }
    Ok(Outcome::of(sum.contained()))
}

/// `name` with its first letter upper-cased ("simulation 1" → "Simulation 1").
fn capitalized(name: &str) -> String {
    let mut c = name.chars();
    match c.next() {
        Some(f) => f.to_uppercase().chain(c).collect(),
        None => String::new(),
    }
}

/// A run's summary with its figures after the transient (`summary.json` of `simulate`).
#[derive(serde::Serialize)]
struct RunReport<'a> {
    #[serde(flatten)]
    summary: &'a RunSummary,
    /// Median widths and informative shares over t ≥ 1 s.
    after_transient: Option<gtrack::sim::LogStats>,
}

/// A bad-input error: exit code 2.
#[derive(Debug)]
struct BadInput(String);

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

impl From<SpecError> for BadInput {
    fn from(e: SpecError) -> Self {
        BadInput(e.to_string())
    }
}

/// An error and its causes, each printed once: a cause whose text the message already shows
/// (an error that formats its source into its own message) is not repeated.
fn describe(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let part = cause.to_string();
        if text.is_empty() {
            text = part;
        } else if !text.contains(&part) {
            text.push_str(": ");
            text.push_str(&part);
        }
    }
    text
}

fn main() -> ExitCode {
    default_sigpipe();
    let cli = Cli::parse();
    match run(cli) {
        Ok(outcome) => outcome.exit_code(),
        Err(e) => {
            eprintln!("error: {}", describe(&e));
            ExitCode::from(2)
        }
    }
}

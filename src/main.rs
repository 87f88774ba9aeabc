//! The `gtrack` command line: certify observer gains, re-verify certificates, optimize gains,
//! and reproduce the paper (see `gtrack --help`).

use anyhow::Result;
use clap::{Parser, Subcommand};
use gtrack::certificate::{observer_certificate, verify, Conclusion};
use gtrack::exact::{rational_to_decimal, rational_to_string};
use gtrack::falsify::{
    merge as merge_results, replay, replay_robot, run_campaign, CampaignConfig, CampaignResult,
    CampaignVerdict, Replay, TargetSummary, Witness,
};
use gtrack::observer::{
    certify, optimize, Certification, ObserverSpec, OptimizeSettings, SpecError,
};
use gtrack::report::write_atomic;
use gtrack::sim::{ControllerKind, Mode, RealizationKind, RunSummary, Sample};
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
  0  a verdict, and it holds: certified, verified, contained, no escape
  1  a verdict, and it fails: a claim not certified, a check failed, an escape found,
     a replayed witness that is not reproduced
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
    /// Optimize the observer poles to minimize the certified ultimate width.
    ///
    /// Searches real distinct poles of A − LC with |λ|·h ≤ --max-pole-step (single-output
    /// plants), certifies every candidate exactly, prints the given gains' width beside the
    /// optimized one, and writes the optimized spec and its certificate.
    Design {
        /// The spec file.
        spec: PathBuf,
        /// Run the gain optimizer (required for now: it is what `design` does).
        #[arg(long)]
        optimize: bool,
        /// Index of the σ component whose width is minimized (0 = position).
        #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
        component: usize,
        /// Largest |λ|·h allowed, an exact decimal > 0.
        #[arg(long, default_value = "0.2", allow_negative_numbers = true)]
        max_pole_step: String,
        /// Where to write the optimized spec (TOML).
        #[arg(long)]
        out_spec: Option<PathBuf>,
        /// Where to write the optimized design's certificate (JSON).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// One closed-loop run of the paper's simulation 1 or 2.
    ///
    /// Prints the run summary (JSON); with --out writes log.csv, xy.svg/png and summary.json.
    /// Exit 0 if the envelope (σ, θ, v) contained the true state at every sample, 1 if not, 3
    /// (no verdict) if the realization is not admissible.
    Simulate {
        /// Simulation 1 or 2 of section VII.
        #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
        sim: u32,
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
    },
}

/// Writes one run's log.csv, xy.svg, xy.png and summary.json into `dir` (atomically).
fn write_run_outputs(dir: &Path, title: &str, log: &[Sample], sum: &RunSummary) -> Result<()> {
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

/// Runs `work` while showing that it is alive (it reports no steps of its own): a spinner on a
/// terminal, else a line now and one every [`PROGRESS_EVERY`] with the time elapsed.
fn with_heartbeat<T>(what: &str, work: impl FnOnce() -> T) -> T {
    let t0 = Instant::now();
    if std::io::stderr().is_terminal() {
        let spinner = indicatif::ProgressBar::new_spinner();
        spinner.set_message(what.to_string());
        spinner.enable_steady_tick(Duration::from_millis(120));
        let out = work();
        spinner.finish_and_clear();
        return out;
    }
    let (done_tx, done_rx) = std::sync::mpsc::channel::<()>();
    std::thread::scope(|scope| {
        scope.spawn(move || {
            eprintln!("{what}");
            // Ends when `done_tx` is dropped (the work returned or panicked).
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) =
                done_rx.recv_timeout(PROGRESS_EVERY)
            {
                eprintln!(
                    "{what} ({} elapsed)",
                    short_duration(t0.elapsed().as_secs_f64())
                );
            }
        });
        let out = work();
        drop(done_tx);
        out
    })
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
        Command::Design {
            spec,
            optimize: opt,
            component,
            max_pole_step,
            out_spec,
            out,
        } => {
            if !opt {
                return Err(BadInput(
                    "`gtrack design` needs --optimize (the only design mode so far)".into(),
                )
                .into());
            }
            design_command(&spec, component, &max_pole_step, out_spec, out)
        }
        Command::Paper { out, seed } => paper_command(&out, seed),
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
            mode,
            controller,
            seed,
            kind,
            out,
            replay: None,
        } => simulate_command(sim, &mode, &controller, seed, &kind, out.as_deref()),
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

/// `gtrack verify`.
fn verify_command(cert: &Path) -> Result<Outcome> {
    let text = std::fs::read_to_string(cert)
        .map_err(|e| BadInput(format!("{}: cannot read: {e}", cert.display())))?;
    let doc: serde_json::Value = serde_json::from_str(&text)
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

/// `gtrack design --optimize`.
fn design_command(
    spec: &Path,
    component: usize,
    max_pole_step: &str,
    out_spec: Option<PathBuf>,
    out: Option<PathBuf>,
) -> Result<Outcome> {
    let s = load_spec(spec).map_err(BadInput::from)?;
    let step = gtrack::exact::parse_rational(max_pole_step)
        .map_err(|e| BadInput(format!("--max-pole-step: {e}")))?;
    if step <= 0 {
        return Err(BadInput(format!("--max-pole-step must be > 0, got {max_pole_step}")).into());
    }
    for (option, path) in [("--out-spec", &out_spec), ("--out", &out)] {
        if let Some(path) = path {
            check_writable(option, path)?;
        }
    }
    let settings = OptimizeSettings {
        component,
        max_pole_step: step,
        ..OptimizeSettings::default()
    };
    let (given, res) = with_heartbeat(
        "design --optimize: certifying the given gains, then searching the poles",
        || (certify(&s), optimize(&s, &settings)),
    );
    let given_w = given
        .design
        .as_ref()
        .and_then(|d| d.width_sigma.get(component));
    let res = res.map_err(|e| BadInput(e.to_string()))?;
    println!(
        "gtrack design --optimize {} ({} candidates certified)",
        spec.display(),
        res.evaluated
    );
    match given_w {
        Some(w) => println!(
            "  given gains:     width σ[{component}] = {} ≈ {}",
            rational_to_string(w),
            rational_to_decimal(w, 8)
        ),
        None => println!("  given gains:     not certified"),
    }
    let poles: Vec<String> = res
        .spec
        .poles
        .iter()
        .flatten()
        .map(|q| rational_to_decimal(q, 8))
        .collect();
    println!(
        "  optimized gains: width σ[{component}] = {} ≈ {} (poles {})",
        rational_to_string(&res.width),
        rational_to_decimal(&res.width, 8),
        poles.join(", ")
    );
    if let Some(d) = &res.certification.design {
        println!("  L = {}", d.l);
    }
    if let Some(path) = out_spec {
        write_atomic(&path, gtrack::observer::to_toml(&res.spec).as_bytes())?;
        println!("optimized spec: {}", path.display());
    }
    if let Some(path) = out {
        write_certificate(&path, &observer_certificate(&res.spec, &res.certification))?;
    }
    Ok(Outcome::Ok)
}

/// `gtrack paper`.
fn paper_command(out: &Path, seed: u64) -> Result<Outcome> {
    let ticker = Ticker::new("paper", 14);
    let t0 = Instant::now();
    let res = gtrack::paper::run_paper(out, seed, &|done, total, what| {
        ticker.update(done, total, || what.to_string(), || what.to_string());
    });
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
            format!("{:?}", s.controller).to_uppercase(),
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
    /// certified, paper (errata E2, E3, E12 as printed) or paper-noise (E2 alone).
    #[arg(long, default_value = "certified")]
    mode: String,
    /// gfbtc or fbtc (robot only).
    #[arg(long, default_value = "gfbtc")]
    controller: String,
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
}

/// The campaign of the command line, validated.
fn campaign_config(a: &CampaignArgs) -> Result<CampaignConfig> {
    let mode = parse_mode(&a.mode)?;
    let mut cfg = match &a.spec {
        Some(p) => CampaignConfig::lti(load_spec(p).map_err(BadInput::from)?, mode),
        None => {
            check_sim(a.sim)?;
            CampaignConfig::robot(a.sim, mode)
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
    cfg.validate().map_err(|e| BadInput(format!("{e}")))?;
    Ok(cfg)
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

/// `gtrack simulate --replay`: re-runs a robot witness with its log and figures, or an LTI
/// witness, and says whether it reproduced what the campaign recorded. Exit 1 when it did not
/// (or, reproduced, when it is an escape), 0 for a reproduced contained run.
fn replay_command(wpath: &Path, out: Option<&Path>) -> Result<Outcome> {
    let text = std::fs::read_to_string(wpath)
        .map_err(|e| BadInput(format!("{}: cannot read: {e}", wpath.display())))?;
    let w = Witness::from_json(&text).map_err(|e| BadInput(format!("{}: {e}", wpath.display())))?;
    let bad = |e: gtrack::falsify::FalsifyError| BadInput(format!("{}: {e}", wpath.display()));
    let rep = if let TargetSummary::Robot { .. } = w.config.target {
        let mut log = Vec::new();
        let rep = replay_robot(&w, &mut log).map_err(bad)?;
        let sum = rep
            .summary
            .as_ref()
            .expect("a robot replay always carries its run summary");
        println!("{}", serde_json::to_string_pretty(sum)?);
        print_reproduced(&w, &rep);
        if let Some(dir) = out {
            write_run_outputs(dir, "Replayed witness", &log, sum)?;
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

/// `gtrack simulate`.
fn simulate_command(
    sim: u32,
    mode: &str,
    controller: &str,
    seed: u64,
    kind: &str,
    out: Option<&Path>,
) -> Result<Outcome> {
    check_sim(sim)?;
    let mode = parse_mode(mode)?;
    let controller = parse_controller(controller)?;
    let kind = parse_realization(kind)?;
    let reference = gtrack::reference::design(
        &gtrack::reference::ReferenceSpec::paper(),
        &gtrack::reference::DesignOptions::default(),
    )
    .map_err(|e| anyhow::Error::new(e).context("reference"))?
    .reference;
    let s = gtrack::sim::Scenario::paper(sim);
    let r = gtrack::sim::Realization::draw(kind, seed, &s.bounds);
    let mut log = Vec::new();
    let sum = gtrack::sim::run(&s, &reference, &r, mode, controller, Some(&mut log))?;
    println!("{}", serde_json::to_string_pretty(&sum)?);
    if let Some(dir) = out {
        let title = format!("Simulation {sim}, {mode:?}, {controller:?}, seed {seed}");
        write_run_outputs(dir, &title, &log, &sum)?;
    }
    if let Some(why) = &sum.inadmissible {
        eprintln!("no verdict: this realization is not admissible: {why}");
        return Ok(Outcome::NoVerdict);
    }
    Ok(Outcome::of(sum.contained()))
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
    let cli = Cli::parse();
    match run(cli) {
        Ok(outcome) => outcome.exit_code(),
        Err(e) => {
            eprintln!("error: {}", describe(&e));
            ExitCode::from(2)
        }
    }
}

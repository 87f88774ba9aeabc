//! The `gtrack` command line: certify observer gains, re-verify certificates, optimize gains,
//! and reproduce the paper (see `gtrack --help`).

use anyhow::Result;
use clap::{Parser, Subcommand};
use gtrack::certificate::{observer_certificate, verify, Conclusion};
use gtrack::exact::{rational_to_decimal, rational_to_string};
use gtrack::falsify::{merge as merge_results, run_campaign, CampaignConfig, CampaignResult};
use gtrack::observer::{
    certify, optimize_with_progress, Certification, ObserverSpec, OptimizeError, OptimizeSettings,
    Optimized, Progress, SpecError,
};
use gtrack::report::write_atomic;
use gtrack::sim::{ControllerKind, Mode, RealizationKind, RunSummary, Sample};
use gtrack::VerdictLabel;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// gtrack — verified numerics for the guaranteed tracking of a wheeled mobile robot.
///
/// Every "certified" answer is re-derived in exact rational or outward-rounded interval
/// arithmetic; solvers only propose. Exit codes: 0 = everything certified / verified,
/// 1 = something is not certified (the output says which claim and why), 2 = bad input.
#[derive(Parser)]
#[command(name = "gtrack", version, about, long_about = None)]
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
    /// (any number of outputs; p > 1 by a rank-one gain), certifies every candidate's error
    /// hull, and minimizes Σ wᵢ·Wᵢ/Wᵢ(given gain) over the σ components (--weights, default
    /// all 1). Prints, per component, the floor and the certified width at the given and at
    /// the optimized gain; writes the optimized spec, its certificate and its hull record.
    Design(DesignArgs),
    /// One closed-loop run of the paper's simulation 1 or 2.
    ///
    /// Prints the run summary (JSON); with --out writes log.csv, xy.svg/png and summary.json.
    /// Exit 0 if the envelope (σ, θ, v) contained the true state at every sample, 1 if not.
    Simulate {
        /// Simulation 1 or 2 of section VII.
        #[arg(long, default_value_t = 1)]
        sim: u32,
        /// certified (sound formulas), paper (as printed: errata E2, E3, E12), or paper-noise
        /// (the certified pipeline with only the observer's noise term as printed: E2 alone).
        #[arg(long, default_value = "certified")]
        mode: String,
        /// gfbtc (48) or fbtc (17).
        #[arg(long, default_value = "gfbtc")]
        controller: String,
        /// Realization seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Realization family: smooth, bangbang or adversarial.
        #[arg(long = "realization", default_value = "smooth")]
        kind: String,
        /// Output directory for the log and figures.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Re-run a falsifier witness (JSON) exactly instead; the other options are ignored.
        #[arg(long)]
        replay: Option<PathBuf>,
    },
    /// Soundness campaign: search admissible uncertainty realizations that escape an envelope.
    ///
    /// Monte Carlo and adversarial search over realizations of slip, disturbance and noise
    /// inside (22)–(25) (or the boxes of an LTI spec); only admissible runs count. Parallel,
    /// deterministic for a seed and shard regardless of threads; shards merge with --merge.
    /// Exit 0 no escape, 1 escape found (witnesses in the result), 2 bad input.
    /// See docs/falsify.md.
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
        #[arg(long, default_value_t = 1)]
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

/// `--mode`: certified, paper or paper-noise.
fn parse_mode(s: &str) -> Result<Mode> {
    match s {
        "certified" => Ok(Mode::Certified),
        "paper" => Ok(Mode::Paper),
        "paper-noise" => Ok(Mode::PaperNoise),
        other => Err(BadInput(format!(
            "--mode must be certified, paper or paper-noise, got {other}"
        ))
        .into()),
    }
}

/// `--controller`: gfbtc or fbtc.
fn parse_controller(s: &str) -> Result<ControllerKind> {
    match s {
        "gfbtc" => Ok(ControllerKind::Gfbtc),
        "fbtc" => Ok(ControllerKind::Fbtc),
        other => Err(BadInput(format!("--controller must be gfbtc or fbtc, got {other}")).into()),
    }
}

/// `--realization`: smooth, bangbang or adversarial.
fn parse_realization(s: &str) -> Result<RealizationKind> {
    match s {
        "smooth" => Ok(RealizationKind::Smooth),
        "bangbang" => Ok(RealizationKind::BangBang),
        "adversarial" => Ok(RealizationKind::Adversarial),
        other => Err(BadInput(format!(
            "--realization must be smooth, bangbang or adversarial, got {other}"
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

/// A progress bar of `len` steps in the style of every long subcommand.
fn progress_bar(len: u64) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} {msg}",
        )
        .expect("the template is a fixed literal using only indicatif's documented keys"),
    );
    bar
}

fn mark(v: VerdictLabel) -> &'static str {
    match v {
        VerdictLabel::Certified => "✓",
        VerdictLabel::Refuted => "✗",
        VerdictLabel::Inconclusive => "?",
    }
}

fn print_summary(title: &str, c: &Certification) {
    println!("{title}");
    for cl in &c.claims {
        println!("  {} {:<24} {}", mark(cl.verdict), cl.name, cl.detail);
    }
    let ok = c
        .claims
        .iter()
        .filter(|c| c.verdict == VerdictLabel::Certified)
        .count();
    println!(
        "verdict: {} ({ok}/{} claims certified)",
        if c.all_certified() {
            "certified"
        } else {
            "NOT certified"
        },
        c.claims.len()
    );
    if let Some(d) = &c.design {
        let w: Vec<String> = d
            .width_sigma
            .iter()
            .map(|q| format!("{} ≈ {}", rational_to_string(q), rational_to_decimal(q, 6)))
            .collect();
        println!("ultimate envelope width (σ): [{}]", w.join(", "));
        if let Some(s) = &d.sampled_width_sigma {
            println!("sampled-data ultimate width bound (σ): {s:?}");
        }
    }
}

enum Outcome {
    Ok,
    NotCertified,
}

impl Outcome {
    /// `Ok` exactly when `ok`.
    fn of(ok: bool) -> Self {
        if ok {
            Outcome::Ok
        } else {
            Outcome::NotCertified
        }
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
        Command::Paper { out, seed } => paper_command(&out, seed),
        Command::Falsify {
            campaign: args,
            merge,
            out,
        } => {
            let result = if merge.is_empty() {
                campaign(&campaign_config(&args)?)?
            } else {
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
    let c = certify(&s);
    print_summary(&format!("gtrack certify {}", spec.display()), &c);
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
    #[arg(long, value_delimiter = ',')]
    weights: Option<Vec<String>>,
    /// Largest |λ|·h allowed, an exact decimal.
    #[arg(long, default_value = "0.2")]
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
    let mut progress = DesignProgress::new();
    let res = optimize_with_progress(&s, &settings, &mut |p| progress.update(p));
    progress.finish();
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

/// The progress of the search on stderr: an indicatif bar over the starts on a terminal,
/// else one line every 3 s.
struct DesignProgress {
    bar: Option<indicatif::ProgressBar>,
    last: std::time::Instant,
}

impl DesignProgress {
    fn new() -> Self {
        use std::io::IsTerminal;
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = progress_bar(0);
            b.enable_steady_tick(std::time::Duration::from_millis(200));
            b
        });
        DesignProgress {
            bar,
            last: std::time::Instant::now(),
        }
    }

    fn update(&mut self, p: &Progress) {
        let best = p.best.map_or("—".to_string(), |b| format!("{b:.6}"));
        let msg = format!("{} candidates, best objective {best}", p.evaluated);
        match &self.bar {
            Some(b) => {
                b.set_length(p.starts as u64);
                b.set_position(p.starts_done as u64);
                b.set_message(msg);
            }
            None if self.last.elapsed().as_secs_f64() >= 3.0 => {
                let start = (p.starts_done + 1).min(p.starts);
                eprintln!("design: start {start}/{}, {msg}", p.starts);
                self.last = std::time::Instant::now();
            }
            None => {}
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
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
    let poles: Vec<String> = res
        .spec
        .poles
        .iter()
        .flatten()
        .map(|p| p.to_decimal(6))
        .collect();
    println!("  given L = {}", res.reference.l);
    println!(
        "  optimized poles [{}], L = {}",
        poles.join(", "),
        res.winner.l
    );
    if res.lmi_p_dropped {
        println!("  note: the spec's [lmi] P belonged to the given gain's E and is dropped; the LMI is re-proposed");
    }
    let first = res
        .certification
        .claims
        .iter()
        .find(|c| c.verdict != VerdictLabel::Certified);
    if let Some(c) = first {
        println!(
            "  note: the Metzler-transform claims of `certify` do not all hold for the optimized \
             gain (first: {}); the error-hull widths above are certified",
            c.name
        );
    }
}

/// `gtrack paper`.
fn paper_command(out: &Path, seed: u64) -> Result<Outcome> {
    let bar = progress_bar(14);
    let t0 = std::time::Instant::now();
    let res = gtrack::paper::run_paper(out, seed, &|done, total, what| {
        bar.set_length(total);
        bar.set_position(done);
        bar.set_message(what.to_string());
    });
    bar.finish_and_clear();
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
    #[arg(long, default_value_t = 1)]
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
    /// Number of runs (all shards together).
    #[arg(long, default_value_t = 1000)]
    runs: u64,
    /// Seed of the campaign.
    #[arg(long, default_value_t = 1)]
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
    Ok(cfg)
}

/// Runs a campaign with a progress bar; Ctrl-C stops it between runs (the partial result is
/// still reported and written).
fn campaign(cfg: &CampaignConfig) -> Result<CampaignResult> {
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // Without a handler (one is already installed) Ctrl-C simply ends the process.
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let bar = progress_bar(cfg.runs);
    let res = run_campaign(
        cfg,
        |p| {
            bar.set_length(p.total);
            bar.set_position(p.done);
            bar.set_message(format!(
                "{:.0} runs/s, escapes {}, worst margin {:.4}",
                p.runs_per_s, p.escapes, p.worst_margin
            ));
        },
        &stop,
    );
    bar.finish_and_clear();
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

/// Prints a campaign's counts, writes its JSON; `NotCertified` when an escape was found.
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
        "runs {}, admissible {}, escapes {}, worst margin {}, complete {}",
        pick("runs")?,
        pick("admissible")?,
        pick("escapes")?,
        pick("worst_margin")?,
        pick("complete")?
    );
    if let Some(path) = out {
        write_atomic(path, json.as_bytes())?;
        println!("result: {}", path.display());
    }
    Ok(Outcome::of(result.exit_code() == 0))
}

/// `gtrack simulate --replay`.
fn replay_command(wpath: &Path, out: Option<&Path>) -> Result<Outcome> {
    let text = std::fs::read_to_string(wpath)
        .map_err(|e| BadInput(format!("{}: cannot read: {e}", wpath.display())))?;
    let w = gtrack::falsify::Witness::from_json(&text)
        .map_err(|e| BadInput(format!("{}: {e}", wpath.display())))?;
    let mut log = Vec::new();
    let sum = gtrack::falsify::replay_robot(&w, &mut log)
        .map_err(|e| BadInput(format!("{}: {e}", wpath.display())))?;
    println!("{}", serde_json::to_string_pretty(&sum)?);
    if let Some(dir) = out {
        write_run_outputs(dir, "Replayed witness", &log, &sum)?;
    }
    Ok(Outcome::of(sum.contained()))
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
        eprintln!("note: this realization is not admissible: {why}");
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
        Ok(Outcome::Ok) => ExitCode::SUCCESS,
        Ok(Outcome::NotCertified) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {}", describe(&e));
            ExitCode::from(2)
        }
    }
}

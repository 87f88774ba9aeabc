//! The `gtrack` command line: certify observer gains, re-verify certificates, optimize gains,
//! and reproduce the paper (see `gtrack --help`).

use anyhow::Result;
use clap::{Parser, Subcommand};
use gtrack::certificate::{observer_certificate, verify};
use gtrack::exact::rational_to_decimal;
use gtrack::observer::{
    certify, optimize, Certification, ObserverSpec, OptimizeSettings, SpecError,
};
use gtrack::report::write_atomic;
use gtrack::VerdictLabel;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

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
        #[arg(long, default_value_t = 0)]
        component: usize,
        /// Largest |λ|·h allowed, an exact decimal.
        #[arg(long, default_value = "0.2")]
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
fn write_run_outputs(
    dir: &Path,
    title: &str,
    log: &[gtrack::sim::Sample],
    sum: &gtrack::sim::RunSummary,
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| BadInput(format!("{}: {e}", dir.display())))?;
    gtrack::paper::write_log(&dir.join("log.csv"), log)?;
    let svg = gtrack::paper::xy_figure(title, log, log).to_svg()?;
    write_atomic(dir.join("xy.svg"), svg.as_bytes())?;
    write_atomic(
        dir.join("xy.png"),
        &gtrack::report::png::svg_to_png(&svg, 1.5)?,
    )?;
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
fn parse_mode(s: &str) -> Result<gtrack::sim::Mode> {
    match s {
        "certified" => Ok(gtrack::sim::Mode::Certified),
        "paper" => Ok(gtrack::sim::Mode::Paper),
        "paper-noise" => Ok(gtrack::sim::Mode::PaperNoise),
        other => Err(BadInput(format!(
            "--mode must be certified, paper or paper-noise, got {other}"
        ))
        .into()),
    }
}

/// `--controller`: gfbtc or fbtc.
fn parse_controller(s: &str) -> Result<gtrack::sim::ControllerKind> {
    match s {
        "gfbtc" => Ok(gtrack::sim::ControllerKind::Gfbtc),
        "fbtc" => Ok(gtrack::sim::ControllerKind::Fbtc),
        other => Err(BadInput(format!("--controller must be gfbtc or fbtc, got {other}")).into()),
    }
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
            .map(|q| {
                format!(
                    "{} ≈ {}",
                    gtrack::exact::rational_to_string(q),
                    rational_to_decimal(q, 6)
                )
            })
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

fn load_spec(path: &Path) -> std::result::Result<ObserverSpec, SpecError> {
    ObserverSpec::from_file(path)
}

fn run(cli: Cli) -> Result<Outcome> {
    match cli.command {
        Command::Certify { spec, out } => {
            let s = load_spec(&spec).map_err(BadInput::from)?;
            let c = certify(&s);
            print_summary(&format!("gtrack certify {}", spec.display()), &c);
            if let Some(out) = out {
                let doc = observer_certificate(&s, &c);
                write_atomic(&out, serde_json::to_string_pretty(&doc)?.as_bytes())?;
                println!("certificate: {}", out.display());
            }
            Ok(if c.all_certified() {
                Outcome::Ok
            } else {
                Outcome::NotCertified
            })
        }
        Command::Verify { cert } => {
            let text = std::fs::read_to_string(&cert)
                .map_err(|e| BadInput(format!("{}: cannot read: {e}", cert.display())))?;
            let doc: serde_json::Value = serde_json::from_str(&text)
                .map_err(|e| BadInput(format!("{}: not JSON: {e}", cert.display())))?;
            let rep = verify(&doc).map_err(|e| BadInput(format!("{}: {e}", cert.display())))?;
            println!("gtrack verify {}", cert.display());
            for (what, ok, detail) in &rep.checks {
                println!("  {} {:<22} {}", if *ok { "✓" } else { "✗" }, what, detail);
            }
            let certified = doc.get("verdict").and_then(|v| v.as_str()) == Some("certified");
            println!(
                "result: {}",
                match (rep.ok(), certified) {
                    (true, true) => "verified: every claim re-derived, certificate is certified",
                    (true, false) => "consistent, but the certificate itself is not_certified",
                    _ => "REJECTED: some check failed",
                }
            );
            Ok(if rep.ok() && certified {
                Outcome::Ok
            } else {
                Outcome::NotCertified
            })
        }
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
            let s = load_spec(&spec).map_err(BadInput::from)?;
            let step = gtrack::exact::parse_rational(&max_pole_step)
                .map_err(|e| BadInput(format!("--max-pole-step: {e}")))?;
            let settings = OptimizeSettings {
                component,
                max_pole_step: step,
                ..OptimizeSettings::default()
            };
            let given = certify(&s);
            let given_w = given
                .design
                .as_ref()
                .and_then(|d| d.width_sigma.get(component).cloned());
            let res = optimize(&s, &settings).map_err(|e| BadInput(e.to_string()))?;
            println!(
                "gtrack design --optimize {} ({} candidates certified)",
                spec.display(),
                res.evaluated
            );
            match &given_w {
                Some(w) => println!(
                    "  given gains:     width σ[{component}] = {} ≈ {}",
                    gtrack::exact::rational_to_string(w),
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
                gtrack::exact::rational_to_string(&res.width),
                rational_to_decimal(&res.width, 8),
                poles.join(", ")
            );
            if let Some(d) = &res.certification.design {
                println!("  L = {}", d.l);
            }
            if let Some(path) = out_spec {
                write_atomic(&path, gtrack::observer::spec::to_toml(&res.spec).as_bytes())?;
                println!("optimized spec: {}", path.display());
            }
            if let Some(path) = out {
                let doc = observer_certificate(&res.spec, &res.certification);
                write_atomic(&path, serde_json::to_string_pretty(&doc)?.as_bytes())?;
                println!("certificate: {}", path.display());
            }
            Ok(Outcome::Ok)
        }
        Command::Paper { out, seed } => {
            let bar = indicatif::ProgressBar::new(14);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} {msg}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            let t0 = std::time::Instant::now();
            let res = gtrack::paper::run_paper(&out, seed, &|done, total, what| {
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
            for (f, v) in &res.certificates {
                println!("certificate {f}: {v}");
            }
            println!("report: {}", out.join("report.html").display());
            // The job succeeds when every certified-mode run contained the truth and every
            // certificate that should verify did.
            let ok = res
                .rows
                .iter()
                .filter(|r| r.summary.mode == gtrack::sim::Mode::Certified)
                .all(|r| r.summary.contained())
                && res.certificates.iter().all(|(_, v)| !v.contains("FAILED"));
            Ok(if ok {
                Outcome::Ok
            } else {
                Outcome::NotCertified
            })
        }
        Command::Falsify {
            sim,
            spec,
            mode,
            controller,
            runs,
            seed,
            shard,
            strategy,
            merge,
            out,
        } => {
            use gtrack::falsify::{
                merge as merge_results, run_campaign, CampaignConfig, CampaignResult,
            };
            let result = if !merge.is_empty() {
                let mut parts = Vec::new();
                for p in &merge {
                    let text = std::fs::read_to_string(p)
                        .map_err(|e| BadInput(format!("{}: cannot read: {e}", p.display())))?;
                    parts.push(
                        CampaignResult::from_json(&text)
                            .map_err(|e| BadInput(format!("{}: {e}", p.display())))?,
                    );
                }
                merge_results(&parts).map_err(|e| BadInput(format!("--merge: {e}")))?
            } else {
                let mode = parse_mode(&mode)?;
                let mut cfg = match &spec {
                    Some(p) => CampaignConfig::lti(load_spec(p).map_err(BadInput::from)?, mode),
                    None => {
                        if sim != 1 && sim != 2 {
                            return Err(BadInput(format!("--sim must be 1 or 2, got {sim}")).into());
                        }
                        CampaignConfig::robot(sim, mode)
                    }
                };
                cfg.controller = parse_controller(&controller)?;
                cfg.runs = runs;
                cfg.seed = seed;
                cfg.shard = shard
                    .parse()
                    .map_err(|e| BadInput(format!("--shard {shard}: {e}")))?;
                cfg.strategy = strategy
                    .parse()
                    .map_err(|e| BadInput(format!("--strategy {strategy}: {e}")))?;
                let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
                {
                    let stop = stop.clone();
                    // Ctrl-C stops the campaign between runs; the partial result is written.
                    let _ = ctrlc::set_handler(move || {
                        stop.store(true, std::sync::atomic::Ordering::SeqCst)
                    });
                }
                let bar = indicatif::ProgressBar::new(runs);
                bar.set_style(
                    indicatif::ProgressStyle::with_template(
                        "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} {msg}",
                    )
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                );
                let res = run_campaign(
                    &cfg,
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
                res.map_err(|e| BadInput(e.to_string()))?
            };
            let json = result.to_json();
            let v: serde_json::Value = serde_json::from_str(&json)?;
            let pick = |k: &str| v.get(k).map(|x| x.to_string()).unwrap_or_default();
            println!(
                "runs {}, admissible {}, escapes {}, worst margin {}, complete {}",
                pick("runs"),
                pick("admissible"),
                pick("escapes"),
                pick("worst_margin"),
                pick("complete")
            );
            if let Some(path) = out {
                write_atomic(&path, json.as_bytes())?;
                println!("result: {}", path.display());
            }
            Ok(if result.exit_code() == 0 {
                Outcome::Ok
            } else {
                Outcome::NotCertified
            })
        }
        Command::Simulate {
            replay: Some(wpath),
            out,
            ..
        } => {
            let text = std::fs::read_to_string(&wpath)
                .map_err(|e| BadInput(format!("{}: cannot read: {e}", wpath.display())))?;
            let w = gtrack::falsify::Witness::from_json(&text)
                .map_err(|e| BadInput(format!("{}: {e}", wpath.display())))?;
            let mut log = Vec::new();
            let sum = gtrack::falsify::replay_robot(&w, &mut log)
                .map_err(|e| BadInput(format!("{}: {e}", wpath.display())))?;
            println!("{}", serde_json::to_string_pretty(&sum)?);
            if let Some(dir) = out {
                write_run_outputs(&dir, "Replayed witness", &log, &sum)?;
            }
            Ok(if sum.contained() {
                Outcome::Ok
            } else {
                Outcome::NotCertified
            })
        }
        Command::Simulate {
            sim,
            mode,
            controller,
            seed,
            kind,
            out,
            replay: None,
        } => {
            if sim != 1 && sim != 2 {
                return Err(BadInput(format!("--sim must be 1 or 2, got {sim}")).into());
            }
            let mode = parse_mode(&mode)?;
            let controller = parse_controller(&controller)?;
            let kind = match kind.as_str() {
                "smooth" => gtrack::sim::RealizationKind::Smooth,
                "bangbang" => gtrack::sim::RealizationKind::BangBang,
                "adversarial" => gtrack::sim::RealizationKind::Adversarial,
                other => {
                    return Err(BadInput(format!(
                        "--realization must be smooth, bangbang or adversarial, got {other}"
                    ))
                    .into())
                }
            };
            let reference = gtrack::reference::design(
                &gtrack::reference::ReferenceSpec::paper(),
                &gtrack::reference::DesignOptions::default(),
            )
            .map_err(|e| anyhow::anyhow!("reference: {e}"))?
            .reference;
            let s = gtrack::sim::Scenario::paper(sim);
            let r = gtrack::sim::Realization::draw(kind, seed, &s.bounds);
            let mut log = Vec::new();
            let sum = gtrack::sim::run(&s, &reference, &r, mode, controller, Some(&mut log))?;
            println!("{}", serde_json::to_string_pretty(&sum)?);
            if let Some(dir) = out {
                let title = format!("Simulation {sim}, {mode:?}, {controller:?}, seed {seed}");
                write_run_outputs(&dir, &title, &log, &sum)?;
            }
            let admissible = sum.inadmissible.is_none();
            if !admissible {
                eprintln!(
                    "note: this realization is not admissible: {}",
                    sum.inadmissible.as_deref().unwrap_or("")
                );
            }
            Ok(if sum.contained() {
                Outcome::Ok
            } else {
                Outcome::NotCertified
            })
        }
    }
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(Outcome::Ok) => ExitCode::SUCCESS,
        Ok(Outcome::NotCertified) => ExitCode::from(1),
        Err(e) => {
            if let Some(b) = e.downcast_ref::<BadInput>() {
                eprintln!("error: {b}");
                ExitCode::from(2)
            } else {
                eprintln!("error: {e:#}");
                ExitCode::from(2)
            }
        }
    }
}

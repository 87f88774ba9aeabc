//! The tracking-tube section of `gtrack paper`: per simulation the largest uncertainty scale S*
//! at which [`crate::tube`] certifies a tracking-error tube, ρ∞ there, what fails above it, what
//! fails at the paper's own start, and a figure of the certified tube over simulated GFBTC runs
//! at S* (which it must contain).
//!
//! The tube is certified for the configuration its argument covers (`proofs/tube.md`): the
//! robot starts on the reference with an initial box S × the paper's, and the controller's
//! heading switch is [`TUBE_HEADING_SWITCH`]. Nothing here is claimed for the paper's start.

use super::PaperError;
use crate::exact::Rational;
use crate::reference::Reference;
use crate::report::{Cell, Color, Figure, Grid, Style, Table};
use crate::sim::{Sample, Scenario};
use crate::tube::{
    certify_start, max_scale, tube_scenario, Start, TubeFailure, TubeSettings, TubeVerdict,
};
use serde::Serialize;

/// The heading switch of the tube's configuration (rad): θ̂ is the heading enclosure's centre
/// only when the enclosure is narrower than this (see `Scenario::heading_estimate_width`). The
/// loop's default, so the tube covers the controller as every other run of the report is
/// configured (a switch of 0.05 rad certifies a smaller S* with a narrower tube,
/// `proofs/tube.md` §8).
pub const TUBE_HEADING_SWITCH: f64 = crate::sim::HEADING_ESTIMATE_WIDTH;

/// Halvings of the bisection on S ∈ [0, 1].
const TUBE_BISECTION_STEPS: u32 = 12;

/// Simulated runs drawn over the tube in the figure (and checked against it).
const TUBE_RUNS: usize = 3;

/// The tube of one simulation.
#[derive(Clone, Debug, Serialize)]
pub struct TubeEntry {
    /// 1 or 2.
    pub sim: u32,
    /// The largest certified scale found (exact text), `None` when not even S = 0 certifies.
    pub certified_scale: Option<String>,
    /// S* as a float.
    pub certified_scale_f64: Option<f64>,
    /// ρ∞ per axis at S* (m).
    pub rho_ultimate: Option<[f64; 2]>,
    /// What fails at the smallest uncertified scale tried (above S*).
    pub failure_above: Option<String>,
    /// What fails for the paper's start at S = 0.
    pub paper_start: Option<String>,
    /// Largest |σ − σ_d| per axis over the simulated runs at S* (t ≥ 2 s), m.
    pub observed_settled: Option<[f64; 2]>,
    /// Samples of the simulated runs outside the tube (must be 0).
    pub exceedances: usize,
}

/// Certifies the tubes of both simulations, runs the figure's simulations, and adds the section.
pub(super) fn tube_section(
    sims: &[(Scenario, &Reference)],
    seed: u64,
    report: &mut crate::report::HtmlReport,
) -> Result<(Vec<TubeEntry>, Grid), PaperError> {
    let mut entries = Vec::new();
    let mut grid = Grid::new(1, sims.len().max(1))
        .title("Certified tracking-error tube at S* and simulated GFBTC runs (on the reference)");
    for (sim, (base, reference)) in (1u32..).zip(sims) {
        let (entry, fig) = one_simulation(sim, base, reference, seed)?;
        entries.push(entry);
        grid = grid.push(fig);
    }
    report.section("Guaranteed tracking: the certified tube");
    report.figure(&grid, "|x − x_d| and |y − y_d| of admissible GFBTC runs at S* (all bounds S* × (22)–(25), start on the reference, the loop's default heading switch) under the certified tube ρ(t) of each axis.")?;
    report.table(tube_table(&entries)?);
    report.paragraph(sentence(&entries));
    Ok((entries, grid))
}

/// The tube, the runs and the entry of one simulation.
fn one_simulation(
    sim: u32,
    base: &Scenario,
    reference: &Reference,
    seed: u64,
) -> Result<(TubeEntry, Figure), PaperError> {
    let tube_err = |e: crate::tube::TubeError| PaperError::Tube(e.to_string());
    let mut s = base.clone();
    s.heading_estimate_width = TUBE_HEADING_SWITCH;
    let settings = TubeSettings::default();
    let one = Rational::from(1);
    let m = max_scale(
        &s,
        reference,
        Start::OnReference,
        &one,
        TUBE_BISECTION_STEPS,
        &settings,
    )
    .map_err(tube_err)?;
    let paper = certify_start(&s, reference, Start::Paper, &Rational::new(), &settings)
        .map_err(tube_err)?;
    let failure_text = |f: Option<TubeFailure>| f.map(|f| f.to_string());
    let paper_start = match paper.verdict {
        TubeVerdict::Inconclusive { failure } => Some(failure.to_string()),
        _ => None,
    };
    let mut entry = TubeEntry {
        sim,
        certified_scale: m.certified_scale.as_ref().map(|q| q.to_string()),
        certified_scale_f64: m.certified_scale.as_ref().map(Rational::to_f64),
        rho_ultimate: None,
        failure_above: failure_text(m.first_failure),
        paper_start,
        observed_settled: None,
        exceedances: 0,
    };
    let mut fig = Figure::new(format!("simulation {sim}"))
        .x_label("t (s)")
        .y_label("tracking error (m)");
    if let (
        Some(scale),
        TubeVerdict::Certified {
            rho, rho_ultimate, ..
        },
    ) = (&m.certified_scale, &m.outcome.verdict)
    {
        entry.rho_ultimate = Some(*rho_ultimate);
        let runs = runs_at(&s, reference, scale, seed)?;
        let h = s.h.to_f64();
        let t: Vec<f64> = (0..rho.len()).map(|k| k as f64 * h).collect();
        for axis in 0..2 {
            let name = ["ρ x", "ρ y"][axis];
            let r: Vec<f64> = rho.iter().map(|r| r[axis]).collect();
            fig = fig.line(
                name,
                &t,
                &r,
                Style::auto().color(Color::palette(axis)).dashed(),
            );
        }
        let (observed, exceed, fig2) = overlay(fig, &runs, rho);
        fig = fig2;
        entry.observed_settled = Some(observed);
        entry.exceedances = exceed;
    }
    Ok((entry, fig))
}

/// The first [`TUBE_RUNS`] admissible GFBTC runs (smooth realizations from `seed` on) of the
/// tube's scenario at `scale` (bounds and initial box scaled).
fn runs_at(
    s: &Scenario,
    reference: &Reference,
    scale: &Rational,
    seed: u64,
) -> Result<Vec<Vec<Sample>>, PaperError> {
    let mut scaled = tube_scenario(s, reference, Start::OnReference, scale)
        .map_err(|e| PaperError::Tube(e.to_string()))?;
    scaled.bounds = scaled
        .bounds
        .scaled(scale)
        .map_err(|e| PaperError::Tube(e.to_string()))?;
    Ok(
        super::sweep::admissible_runs(&scaled, reference, seed, TUBE_RUNS)?
            .into_iter()
            .map(|(_, _, log)| log)
            .collect(),
    )
}

/// Adds each run's |σ − σ_d| per axis to `fig`; returns the largest error over t ≥ 2 s per axis
/// and the number of samples above the tube.
fn overlay(mut fig: Figure, runs: &[Vec<Sample>], rho: &[[f64; 2]]) -> ([f64; 2], usize, Figure) {
    let (mut observed, mut exceed) = ([0.0f64; 2], 0usize);
    for (j, log) in runs.iter().enumerate() {
        let t: Vec<f64> = log.iter().map(|s| s.t).collect();
        for axis in 0..2 {
            let e: Vec<f64> = log
                .iter()
                .map(|s| (s.truth[axis] - s.reference[axis]).abs())
                .collect();
            for (k, (s, v)) in log.iter().zip(&e).enumerate() {
                if rho.get(k).is_some_and(|r| *v > r[axis]) {
                    exceed += 1;
                }
                if s.t >= crate::sim::TRACKING_FROM {
                    observed[axis] = observed[axis].max(*v);
                }
            }
            let label = if j == 0 {
                ["|x − x_d|", "|y − y_d|"][axis]
            } else {
                ""
            };
            fig = fig.line(label, &t, &e, Style::auto().color(Color::palette(axis)));
        }
    }
    (observed, exceed, fig)
}

/// The tube table: S*, ρ∞, the observed worst error, and what fails.
fn tube_table(entries: &[TubeEntry]) -> Result<Table, crate::report::ReportError> {
    let mut t = Table::new(&["sim", "S*", "ρ∞ x / y (m)", "observed x / y, t ≥ 2 s (m)", "above S*", "paper start (S = 0)"])
        .caption("The certified tube: S* is the largest certified uncertainty scale found by bisection (each step a full certification); ρ∞ the largest tube radius over t ≥ 2 s; observed: the worst error of the simulated runs at S*.");
    let pair =
        |p: Option<[f64; 2]>| p.map_or("—".to_string(), |[x, y]| format!("{x:.4} / {y:.4}"));
    for e in entries {
        t.row(vec![
            Cell::text(e.sim.to_string()),
            Cell::text(match (&e.certified_scale, e.certified_scale_f64) {
                (Some(q), Some(f)) => format!("{q} ≈ {f:.4}"),
                _ => "none".to_string(),
            }),
            Cell::text(pair(e.rho_ultimate)),
            Cell::text(pair(e.observed_settled)),
            Cell::text(e.failure_above.clone().unwrap_or_else(|| "—".into())),
            Cell::text(e.paper_start.clone().unwrap_or_else(|| "certified".into())),
        ])?;
    }
    Ok(t)
}

/// What is and is not guaranteed, in one paragraph.
fn sentence(entries: &[TubeEntry]) -> String {
    let scales: Vec<String> = entries
        .iter()
        .map(|e| match e.certified_scale_f64 {
            Some(s) => format!("S* ≈ {s:.4} for simulation {}", e.sim),
            None => format!("no certified scale for simulation {}", e.sim),
        })
        .collect();
    format!(
        "Guaranteed: for every slip, disturbance and noise within S* times the bounds (22)–(25), a start on the \
         reference inside S* times the paper's initial box and the heading switch at {TUBE_HEADING_SWITCH} rad, the \
         tracking error stays inside the tube at every sample ({}; proofs/tube.md). Not guaranteed: anything at \
         larger uncertainty, and the paper's own start at any scale (the heading error at t = 0 breaks the \
         argument, last column). A certified envelope is not a certified tracking: the runs table above \
         gives the tracking errors of single realizations at the full bounds, which prove nothing about the next.",
        scales.join(", ")
    )
}

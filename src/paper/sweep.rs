//! The uncertainty sweep of `gtrack paper`: simulation 1 (or the job's first scenario) in
//! certified mode (GFBTC, the optimized gains of [`Scenario::certified`]) with every
//! slip, disturbance and noise bound multiplied by a scale s, and what the envelope says at
//! each s (median widths after the transient, the fraction of informative headings).
//!
//! Each scale pools the logs of the first [`SWEEP_RUNS`] admissible realizations from the
//! job's seed on (realizations are drawn from the scaled bounds), so one lucky draw does not
//! decide a figure.

use super::PaperError;
use crate::exact::{parse_rational, rational_to_decimal};
use crate::reference::Reference;
use crate::report::{Cell, ReportError};
use crate::report::{Color, Figure, Grid, Style, Table};
use crate::sim::{
    first_admissible_seed, log_stats, run, ControllerKind, LogStats, Mode, Realization,
    RealizationKind, RunSummary, Sample, Scenario, STATS_FROM,
};
use serde::Serialize;

/// The scales of the sweep, exact.
pub const SWEEP_SCALES: [&str; 5] = ["1/10", "1/4", "1/2", "3/4", "1"];

/// Admissible realizations pooled per scale.
pub const SWEEP_RUNS: usize = 5;

/// The heading is "informative" for the sweep's summary when at least this fraction of the
/// samples after the transient have an arc narrower than 2π.
pub const INFORMATIVE_SHARE: f64 = 0.9;

/// One scale of the sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepEntry {
    /// The scale s (as a float; exact in `scale_exact`).
    pub scale: f64,
    /// The scale, exact.
    pub scale_exact: String,
    /// The realization seeds pooled.
    pub seeds: Vec<u64>,
    /// Fraction of pooled samples (t ≥ 1 s) whose heading enclosure is narrower than 2π.
    pub heading_informative_fraction: f64,
    /// Median widths over the pooled samples (t ≥ 1 s).
    pub median_width: crate::sim::MedianWidths,
    /// The largest final tracking error of the pooled runs (m).
    pub final_error_max: f64,
    /// Samples where σ, θ or v left its enclosure, over the pooled runs (must be 0).
    pub violations: usize,
}

/// Runs the sweep on `base` (the certified scenario of simulation 1 in `gtrack paper`) with
/// its bounds scaled (progress through `tick` once per scale).
pub fn uncertainty_sweep(
    base: &Scenario,
    reference: &Reference,
    seed: u64,
    tick: &mut dyn FnMut(&str),
) -> Result<Vec<SweepEntry>, PaperError> {
    let mut out = Vec::new();
    for exact in SWEEP_SCALES {
        let scale = parse_rational(exact).map_err(|e| PaperError::Sweep(e.to_string()))?;
        let mut s = base.clone();
        s.bounds = s
            .bounds
            .scaled(&scale)
            .map_err(|e| PaperError::Sweep(e.to_string()))?;
        out.push(one_scale(&s, reference, seed, exact)?);
        tick(&format!("sweep s = {exact}"));
    }
    Ok(out)
}

/// The first `count` admissible certified GFBTC runs of `s` (smooth realizations from `seed`
/// on, each the first admissible seed after the previous one; fewer when 100 seeds in a row
/// are inadmissible): each run's seed, summary and log.
pub(super) fn admissible_runs(
    s: &Scenario,
    reference: &Reference,
    seed: u64,
    count: usize,
) -> Result<Vec<(u64, RunSummary, Vec<Sample>)>, PaperError> {
    let mut out = Vec::new();
    let mut next = seed;
    while out.len() < count {
        let Some(used) = first_admissible_seed(s, reference, RealizationKind::Smooth, next, 100)
            .map_err(PaperError::Sim)?
        else {
            break;
        };
        let r = Realization::draw(RealizationKind::Smooth, used, &s.bounds);
        let mut log = Vec::new();
        let sum = run(
            s,
            reference,
            &r,
            Mode::Certified,
            ControllerKind::Gfbtc,
            Some(&mut log),
        )
        .map_err(PaperError::Sim)?;
        out.push((used, sum, log));
        next = used + 1;
    }
    Ok(out)
}

/// The pooled runs of one scale.
fn one_scale(
    s: &Scenario,
    reference: &Reference,
    seed: u64,
    exact: &str,
) -> Result<SweepEntry, PaperError> {
    let (mut pooled, mut seeds) = (Vec::<Sample>::new(), Vec::new());
    let (mut final_error_max, mut violations) = (0.0f64, 0usize);
    for (used, sum, log) in admissible_runs(s, reference, seed, SWEEP_RUNS)? {
        final_error_max = final_error_max.max(sum.final_error);
        violations += sum.violations + sum.theta_v_violations;
        pooled.extend(log);
        seeds.push(used);
    }
    let stats: LogStats = log_stats(&pooled, STATS_FROM)
        .ok_or_else(|| PaperError::Sweep(format!("no admissible run at s = {exact}")))?;
    let q = parse_rational(exact).map_err(|e| PaperError::Sweep(e.to_string()))?;
    Ok(SweepEntry {
        scale: q.to_f64(),
        scale_exact: rational_to_decimal(&q, 6),
        seeds,
        heading_informative_fraction: stats.heading_informative_fraction,
        median_width: stats.median_width,
        final_error_max,
        violations,
    })
}

/// The largest scale of the sweep at which the heading is informative at ≥
/// [`INFORMATIVE_SHARE`] of the samples (`None` if at none).
pub fn largest_informative_scale(entries: &[SweepEntry]) -> Option<f64> {
    entries
        .iter()
        .filter(|e| e.heading_informative_fraction >= INFORMATIVE_SHARE)
        .map(|e| e.scale)
        .fold(None, |m: Option<f64>, s| Some(m.map_or(s, |m| m.max(s))))
}

/// The sweep as a table.
pub(super) fn sweep_table(entries: &[SweepEntry]) -> Result<Table, ReportError> {
    let mut t = Table::new(&[
        "s",
        "runs",
        "x (m)",
        "ẋ (m/s)",
        "y (m)",
        "ẏ (m/s)",
        "θ (rad)",
        "Δ_x (m/s²)",
        "θ informative",
        "final err max (m)",
        "violations",
    ])
    .caption("Uncertainty sweep, simulation 1, certified GFBTC: median widths over t ≥ 1 s (pooled runs) and the share of samples whose heading enclosure is narrower than 2π");
    for e in entries {
        let w = &e.median_width;
        t.row(vec![
            Cell::text(e.scale_exact.clone()),
            Cell::int(e.seeds.len() as i64),
            Cell::num(w.x, 3),
            Cell::num(w.xdot, 3),
            Cell::num(w.y, 3),
            Cell::num(w.ydot, 3),
            Cell::num(w.theta, 3),
            Cell::num(w.delta_x, 3),
            Cell::text(format!("{:.1} %", 100.0 * e.heading_informative_fraction)),
            Cell::num(e.final_error_max, 3),
            Cell::int(e.violations as i64),
        ])?;
    }
    Ok(t)
}

/// The sweep as a figure: widths against s, and the heading's width and informative share.
pub(super) fn sweep_figure(entries: &[SweepEntry]) -> Grid {
    let s: Vec<f64> = entries.iter().map(|e| e.scale).collect();
    let w = |f: fn(&SweepEntry) -> f64| entries.iter().map(f).collect::<Vec<f64>>();
    let style = |c: usize| Style::auto().color(Color::palette(c)).marker(3.0);
    let widths = Figure::new("median envelope widths")
        .x_label("uncertainty scale s")
        .y_label("width (m, m/s)")
        .line("x", &s, &w(|e| e.median_width.x), style(0))
        .line("y", &s, &w(|e| e.median_width.y), style(1))
        .line("ẋ", &s, &w(|e| e.median_width.xdot), style(2))
        .line("ẏ", &s, &w(|e| e.median_width.ydot), style(3));
    let heading = Figure::new("heading enclosure")
        .x_label("uncertainty scale s")
        .y_label("median width (rad) / informative share × 2π")
        .line(
            "median θ width",
            &s,
            &w(|e| e.median_width.theta.min(20.0)),
            style(4),
        )
        .line(
            "informative share × 2π",
            &s,
            &w(|e| e.heading_informative_fraction * std::f64::consts::TAU),
            style(5),
        )
        .line(
            "2π",
            &s,
            &vec![std::f64::consts::TAU; s.len()],
            Style::auto().color(Color::palette(6)).dashed(),
        );
    Grid::new(1, 2)
        .title("Simulation 1, certified GFBTC: what the envelope says as the uncertainty shrinks")
        .push(widths)
        .push(heading)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(scale: f64, informative: f64) -> SweepEntry {
        SweepEntry {
            scale,
            scale_exact: scale.to_string(),
            seeds: vec![1],
            heading_informative_fraction: informative,
            median_width: crate::sim::MedianWidths {
                x: 0.0,
                xdot: 0.0,
                y: 0.0,
                ydot: 0.0,
                theta: 0.0,
                v: 0.0,
                delta_x: 0.0,
                delta_y: 0.0,
            },
            final_error_max: 0.0,
            violations: 0,
        }
    }

    #[test]
    fn largest_informative_scale_needs_the_share() {
        let e = [
            entry(0.1, 1.0),
            entry(0.5, 0.95),
            entry(0.75, 0.89),
            entry(1.0, 0.0),
        ];
        assert_eq!(largest_informative_scale(&e), Some(0.5));
        assert_eq!(largest_informative_scale(&e[2..]), None);
    }
}

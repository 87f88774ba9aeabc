//! The order-independent reduction of runs: counts, histograms, the worst run and the witness
//! list. A campaign result embeds its tally; merging shards absorbs their tallies.
//!
//! Counts and histograms add; the worst run and the witnesses are selected under the total
//! order [`rank`] (smaller margin first, then smaller run index). Each of these operations is
//! associative and commutative, so absorbing tallies in any order gives the same tally.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use super::target::{CampaignTarget, Class, InformativeSamples, Outcome, Status};
use super::{float, ConfigSummary, SearchStats, Witness, MAX_WITNESSES};
use crate::robot::Quantity;
use crate::sim::BoundCoverage;
use std::fmt;

/// The counts and selected runs of a campaign or shard (embedded in `CampaignResult`, whose
/// JSON lists these fields in this order).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tally {
    /// Every planned run of the shard was done (false after a stop, e.g. Ctrl-C).
    pub complete: bool,
    /// Runs planned in this shard.
    pub planned: u64,
    /// Runs done.
    pub runs: u64,
    /// Admissible runs (the only ones that count).
    pub admissible: u64,
    /// Inadmissible runs.
    pub inadmissible: u64,
    /// Inadmissible runs by reason ([`super::Inadmissible::key`]: `v_t value`,
    /// `d_x change to the next sample`, `σ(0) outside the initial box`, …).
    pub inadmissible_reasons: BTreeMap<String, u64>,
    /// Runs that failed (observer error), neither admissible nor escapes.
    pub failed: u64,
    /// Failures by reason: the summary of the error message (`observer`, …).
    pub failures: BTreeMap<String, u64>,
    /// Per failure reason, the failed run with the smallest index and its whole message, so a
    /// failure can be looked into (empty in results written before it existed).
    #[serde(default)]
    pub failure_examples: BTreeMap<String, FailureExample>,
    /// Admissible runs that escaped (σ or θ/v).
    pub escapes: u64,
    /// Admissible runs whose σ margin is below −tolerance.
    pub sigma_escapes: u64,
    /// Admissible runs where θ or v left its enclosure.
    pub theta_v_escapes: u64,
    /// Admissible runs where a true state between samples left its period box (LTI,
    /// certified mode).
    #[serde(default)]
    pub between_escapes: u64,
    /// Periods of the admissible runs whose interior points were checked (zero when the
    /// observer claims no period box: the paper's modes, the robot).
    #[serde(default)]
    pub between_checked: u64,
    /// Smallest margin of a between-sample state to its period box over the admissible runs
    /// (`None` when no period was checked).
    #[serde(default, with = "float::option")]
    pub worst_between_margin: Option<f64>,
    /// The samples of the admissible runs at which the θ/v containment could fail (robot;
    /// zero for LTI): θ/v escapes are evidence only in proportion to these.
    #[serde(default)]
    pub theta_v_informative: InformativeSamples,
    /// Smallest σ margin over the admissible runs (`None` if there were none): the margin of
    /// `worst`.
    #[serde(with = "float::option")]
    pub worst_margin: Option<f64>,
    /// Robot: the largest per-axis tracking error |x − x_d|, |y − y_d| over the admissible
    /// runs at t ≥ [`crate::sim::TRACKING_FROM`] (`None` for LTI, with no admissible run, and
    /// in results written before it existed).
    #[serde(default)]
    pub worst_tracking_error: Option<TrackingError>,
    /// Robot: the same over the whole run, initial transient included.
    #[serde(default)]
    pub worst_tracking_error_all: Option<TrackingError>,
    /// Robot: the admissible runs counted by their settled tracking error (a distribution,
    /// where the two fields above give only its maximum; empty for LTI and in results written
    /// before it existed).
    #[serde(default)]
    pub tracking_histogram: TrackingHistogram,
    /// The admissible run with the smallest margin (ties: smallest index).
    pub worst: Option<Witness>,
    /// Escapes with the smallest margins (ties: smallest index), at most [`MAX_WITNESSES`].
    pub witnesses: Vec<Witness>,
    /// Adversarial search counters.
    pub search: SearchStats,
    /// How close the admissible runs' samples came to the bounds (robot; empty for LTI).
    #[serde(default)]
    pub coverage: Coverage,
    /// Robot campaigns with `--tube`: the admissible runs held against the certified tube
    /// (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tube: Option<TubeTally>,
}

/// The admissible runs of a campaign held against a certified tube, sample by sample. A run
/// with a violation is an escape (and a witness): the tube claimed it could not happen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TubeTally {
    /// Admissible runs compared.
    pub runs: u64,
    /// Axis samples compared (two per grid time).
    pub samples: u64,
    /// Samples above the tube.
    pub violations: u64,
    /// Runs with at least one.
    pub runs_violating: u64,
    /// The largest |σ_i − σ_d,i| / ρ_i over every compared sample.
    #[serde(with = "float")]
    pub worst_ratio: f64,
    /// The same over the samples at t ≥ [`crate::sim::TRACKING_FROM`].
    #[serde(with = "float")]
    pub worst_ratio_settled: f64,
}

impl TubeTally {
    fn add(&mut self, o: &TubeTally) {
        self.runs += o.runs;
        self.samples += o.samples;
        self.violations += o.violations;
        self.runs_violating += o.runs_violating;
        self.worst_ratio = self.worst_ratio.max(o.worst_ratio);
        self.worst_ratio_settled = self.worst_ratio_settled.max(o.worst_ratio_settled);
    }
}

/// How close the admissible runs came to the bounds (22)–(25) and the noise bounds: per
/// quantity, the samples within 5 % of its bound and those at half of it or beyond
/// ([`crate::sim::bound_coverage`]) among all samples of the admissible robot runs. A statistic of the generators' reach, not a claim.
/// Counts add over runs and shards, and each `fraction` is recomputed from them, so the
/// reduction is order independent like the rest of the tally. Empty for LTI campaigns.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Coverage {
    /// Samples of admissible runs counted.
    pub samples: u64,
    /// Per quantity, in [`Quantity::ALL`] order (`v_t`, `v_s`, `w_s`, `dv_t/dt`, …, `eta_y`).
    pub near_bound: Vec<NearBound>,
}

/// The near-bound count of one quantity in a [`Coverage`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NearBound {
    /// The quantity as [`Quantity`] displays it (`v_t`, `d_x`, `eta_y`, …).
    pub quantity: String,
    /// Samples within 5 % of the bound.
    pub samples: u64,
    /// `samples` over the coverage's samples.
    pub fraction: f64,
    /// Samples at half the bound or beyond ([`crate::sim::HALF_BOUND`]; 0 in results written
    /// before this count existed).
    #[serde(default)]
    pub half_samples: u64,
    /// `half_samples` over the coverage's samples.
    #[serde(default)]
    pub half_fraction: f64,
}

impl Coverage {
    /// Adds the counts of one run.
    fn add_run(&mut self, c: &BoundCoverage) {
        if c.samples == 0 {
            return;
        }
        let names = Quantity::ALL.map(|q| q.to_string());
        let counts = names.iter().enumerate().map(|(i, name)| Counts {
            name,
            near: c.near[i],
            half: c.half[i],
        });
        self.add(c.samples, counts);
    }

    /// Adds `samples` samples with the given counts per quantity name (a quantity not listed
    /// yet is appended), then recomputes the fractions.
    fn add<'a>(&mut self, samples: u64, counts: impl Iterator<Item = Counts<'a>>) {
        self.samples += samples;
        for c in counts {
            match self.near_bound.iter_mut().find(|e| e.quantity == c.name) {
                Some(e) => {
                    e.samples += c.near;
                    e.half_samples += c.half;
                }
                None => self.near_bound.push(NearBound {
                    quantity: c.name.to_owned(),
                    samples: c.near,
                    fraction: 0.0,
                    half_samples: c.half,
                    half_fraction: 0.0,
                }),
            }
        }
        let total = self.samples;
        let of_total = |n: u64| {
            if total > 0 {
                n as f64 / total as f64
            } else {
                0.0
            }
        };
        for e in &mut self.near_bound {
            (e.fraction, e.half_fraction) = (of_total(e.samples), of_total(e.half_samples));
        }
    }

    /// Adds another tally's coverage.
    fn absorb(&mut self, o: &Coverage) {
        let counts = o.near_bound.iter().map(|e| Counts {
            name: &e.quantity,
            near: e.samples,
            half: e.half_samples,
        });
        self.add(o.samples, counts);
    }

    /// The fraction of quantity `name` (`None` if it was not counted).
    pub fn fraction(&self, name: &str) -> Option<f64> {
        self.near_bound
            .iter()
            .find(|e| e.quantity == name)
            .map(|e| e.fraction)
    }
}

/// One quantity's counts, as [`Coverage::add`] takes them.
struct Counts<'a> {
    name: &'a str,
    near: u64,
    half: u64,
}

/// The amplitude quantities of the one-line summary (the rates are in the JSON).
const SUMMARY_QUANTITIES: [&str; 8] = [
    "v_t", "v_s", "w_s", "d_x", "d_y", "d_theta", "eta_x", "eta_y",
];

impl fmt::Display for Coverage {
    /// `within 5 % of the bound: v_t 3.12 %, v_s 2.00 %, …; at half of it or beyond: v_t
    /// 40.1 %, …` over the amplitude quantities, or `no admissible robot samples`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.samples == 0 {
            return f.write_str("no admissible robot samples");
        }
        let entries = || {
            SUMMARY_QUANTITIES
                .iter()
                .filter_map(|name| self.near_bound.iter().find(|e| e.quantity == *name))
        };
        f.write_str("within 5 % of the bound:")?;
        for (i, e) in entries().enumerate() {
            let sep = if i == 0 { " " } else { ", " };
            write!(f, "{sep}{} {:.2} %", e.quantity, 100.0 * e.fraction)?;
        }
        f.write_str("; at half of it or beyond:")?;
        for (i, e) in entries().enumerate() {
            let sep = if i == 0 { " " } else { ", " };
            write!(f, "{sep}{} {:.1} %", e.quantity, 100.0 * e.half_fraction)?;
        }
        Ok(())
    }
}

/// One failed run: its index in the campaign and its error message.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FailureExample {
    /// Run index (the campaign's seed and this index determine the realization).
    pub run: u64,
    /// The error message of the run.
    pub message: String,
}

/// Upper edges (m) of the bins of a [`TrackingHistogram`]; one more bin holds the errors above
/// the last edge.
pub const TRACKING_EDGES: [f64; 8] = [0.01, 0.05, 0.1, 0.2, 0.5, 1.0, 10.0, 100.0];

/// Admissible robot runs counted by their settled tracking error e = max(|x − x_d|, |y − y_d|)
/// over t ≥ [`crate::sim::TRACKING_FROM`]: `runs[i]` counts e ≤ `edges[i]` (and above the
/// previous edge), the last entry e above the last edge or NaN (a diverged truth is never
/// hidden in a low bin). The edges are fixed ([`TRACKING_EDGES`]), so counts add over runs and
/// shards in any order. A statistic of the campaign, not a claim.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrackingHistogram {
    /// Upper edges of the bins, m (empty when no run was counted).
    pub edges: Vec<f64>,
    /// Runs per bin: `edges.len() + 1` entries (empty when no run was counted).
    pub runs: Vec<u64>,
}

impl TrackingHistogram {
    fn ensure_bins(&mut self) {
        if self.runs.is_empty() {
            self.edges = TRACKING_EDGES.to_vec();
            self.runs = vec![0; TRACKING_EDGES.len() + 1];
        }
    }

    /// Counts one run whose settled error is `e` (m).
    fn add(&mut self, e: f64) {
        self.ensure_bins();
        let bin = TRACKING_EDGES
            .iter()
            .position(|&edge| e <= edge)
            .unwrap_or(TRACKING_EDGES.len());
        self.runs[bin] += 1;
    }

    /// Adds the counts of another histogram (same fixed edges, or empty).
    fn absorb(&mut self, o: &TrackingHistogram) {
        if o.runs.is_empty() {
            return;
        }
        self.ensure_bins();
        for (a, b) in self.runs.iter_mut().zip(&o.runs) {
            *a += b;
        }
    }

    /// Runs counted.
    pub fn total(&self) -> u64 {
        self.runs.iter().sum()
    }

    /// Runs with a settled error at most `edge` (m), which must be one of the edges; `None`
    /// otherwise.
    pub fn at_most(&self, edge: f64) -> Option<u64> {
        let i = self.edges.iter().position(|&e| e == edge)?;
        Some(self.runs[..=i].iter().sum())
    }
}

impl fmt::Display for TrackingHistogram {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let total = self.total().max(1) as f64;
        let mut below = 0;
        for (i, (edge, n)) in self.edges.iter().zip(&self.runs).enumerate() {
            below += n;
            let sep = if i == 0 { "" } else { ", " };
            write!(
                f,
                "{sep}≤ {edge} m {below} ({:.1} %)",
                100.0 * below as f64 / total
            )?;
        }
        if let (Some(last), Some(n)) = (self.edges.last(), self.runs.last()) {
            write!(f, "; > {last} m {n}")?;
        }
        Ok(())
    }
}

/// Per-axis tracking errors (m): |x − x_d| and |y − y_d| (a NaN, a truth that became NaN, is
/// written `"nan"`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackingError {
    /// The x axis.
    #[serde(with = "float")]
    pub x: f64,
    /// The y axis.
    #[serde(with = "float")]
    pub y: f64,
}

impl TrackingError {
    fn of([x, y]: [f64; 2]) -> Self {
        TrackingError { x, y }
    }

    /// The per-axis maximum (NaN kept on its axis: it can never be hidden); commutative and
    /// associative, so the worst over runs does not depend on their order.
    fn worst(a: Option<Self>, b: Option<Self>) -> Option<Self> {
        let max = |p: f64, q: f64| {
            if p.is_nan() || q.is_nan() {
                f64::NAN
            } else {
                p.max(q)
            }
        };
        match (a, b) {
            (Some(a), Some(b)) => Some(TrackingError {
                x: max(a.x, b.x),
                y: max(a.y, b.y),
            }),
            (x, None) => x,
            (None, y) => y,
        }
    }
}

impl fmt::Display for TrackingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "x {:.4} m, y {:.4} m", self.x, self.y)
    }
}

/// Order of runs: smaller margin first, then smaller index (a total order).
fn rank(margin: f64, run: u64) -> (TotalF64, u64) {
    (TotalF64(margin), run)
}

/// An `f64` under IEEE 754 `totalOrder` (NaN included).
#[derive(Clone, Copy, PartialEq)]
pub(super) struct TotalF64(pub f64);
impl Eq for TotalF64 {}
impl PartialOrd for TotalF64 {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for TotalF64 {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}

/// Histogram key of a failure. Failures are observer or closed-loop errors, which carry no key
/// of their own: their messages read `summary: detail` (or `… at sample k …`), and the key is
/// the summary.
fn failure_key(reason: &str) -> String {
    if let Some((head, _)) = reason.split_once(" at sample ") {
        head.to_owned()
    } else if let Some((head, _)) = reason.split_once(": ") {
        head.to_owned()
    } else {
        reason.to_owned()
    }
}

impl Tally {
    /// No runs yet, complete.
    pub(super) fn empty() -> Self {
        Tally {
            complete: true,
            planned: 0,
            runs: 0,
            admissible: 0,
            inadmissible: 0,
            inadmissible_reasons: BTreeMap::new(),
            failed: 0,
            failures: BTreeMap::new(),
            failure_examples: BTreeMap::new(),
            escapes: 0,
            sigma_escapes: 0,
            theta_v_escapes: 0,
            between_escapes: 0,
            between_checked: 0,
            worst_between_margin: None,
            theta_v_informative: InformativeSamples::default(),
            worst_margin: None,
            worst_tracking_error: None,
            worst_tracking_error_all: None,
            tracking_histogram: TrackingHistogram::default(),
            worst: None,
            witnesses: Vec::new(),
            search: SearchStats::default(),
            coverage: Coverage::default(),
            tube: None,
        }
    }

    /// Counts run `run` of candidate `cand` with outcome `out`, and returns its class.
    pub(super) fn record<T: CampaignTarget>(
        &mut self,
        cfg: &ConfigSummary,
        run: u64,
        cand: &T::Candidate,
        out: &Outcome,
    ) -> Class {
        self.runs += 1;
        let status = out.status(cfg.tolerance);
        match status {
            Status::Failed(reason) => {
                self.failed += 1;
                let key = failure_key(reason);
                *self.failures.entry(key.clone()).or_default() += 1;
                self.keep_failure_example(
                    key,
                    FailureExample {
                        run,
                        message: reason.to_owned(),
                    },
                );
                return Class::Failed;
            }
            Status::Inadmissible(reason) => {
                self.inadmissible += 1;
                *self.inadmissible_reasons.entry(reason.key()).or_default() += 1;
                return Class::Inadmissible;
            }
            Status::Contained | Status::Escape => {}
        }
        self.admissible += 1;
        self.coverage.add_run(&out.coverage);
        self.theta_v_informative.add(&out.informative);
        self.record_between(out);
        self.record_tracking(out);
        if let Some(t) = &out.tube {
            let run = TubeTally {
                runs: 1,
                samples: t.samples,
                violations: t.violations,
                runs_violating: u64::from(t.violations > 0),
                worst_ratio: t.worst_ratio,
                worst_ratio_settled: t.worst_ratio_settled,
            };
            self.tube.get_or_insert_with(TubeTally::default).add(&run);
        }
        let witness = || Witness::new(cfg, run, T::witness_candidate(cand), out);
        if self.is_better_than_worst(out.margin, run) {
            self.set_worst(witness());
        }
        if matches!(status, Status::Escape) {
            self.escapes += 1;
            self.sigma_escapes += u64::from(out.sigma_escape(cfg.tolerance));
            self.theta_v_escapes += u64::from(out.theta_v_violations > 0);
            self.between_escapes += u64::from(out.between_violations > 0);
            self.push_witness(witness());
            Class::Escape
        } else {
            Class::Contained
        }
    }

    /// Keeps `e` as the example of failure reason `key` if its run index is the smallest yet
    /// (a minimum: commutative and associative).
    fn keep_failure_example(&mut self, key: String, e: FailureExample) {
        let slot = self
            .failure_examples
            .entry(key)
            .or_insert_with(|| e.clone());
        if e.run < slot.run {
            *slot = e;
        }
    }

    /// Counts the checked periods of an admissible run and its between-sample margin.
    fn record_between(&mut self, out: &Outcome) {
        self.between_checked += out.between_checked;
        if out.between_checked > 0 {
            self.worst_between_margin =
                min_margin(self.worst_between_margin, Some(out.between_margin));
        }
    }

    /// Folds the tracking errors of an admissible run into the worst ones.
    fn record_tracking(&mut self, out: &Outcome) {
        if let Some(t) = &out.tracking {
            let all = Some(TrackingError::of(t.all));
            self.worst_tracking_error_all =
                TrackingError::worst(self.worst_tracking_error_all, all);
            if let Some([x, y]) = t.settled {
                // NaN on either axis goes to the top bin (`max` would drop it).
                let e = if x.is_nan() || y.is_nan() {
                    f64::NAN
                } else {
                    x.max(y)
                };
                self.tracking_histogram.add(e);
            }
            let settled = t.settled.map(TrackingError::of);
            self.worst_tracking_error = TrackingError::worst(self.worst_tracking_error, settled);
        }
    }

    fn is_better_than_worst(&self, margin: f64, run: u64) -> bool {
        self.worst
            .as_ref()
            .is_none_or(|w| rank(margin, run) < rank(w.margin, w.run))
    }

    fn set_worst(&mut self, w: Witness) {
        self.worst_margin = Some(w.margin);
        self.worst = Some(w);
    }

    fn push_witness(&mut self, w: Witness) {
        let key = rank(w.margin, w.run);
        if self.witnesses.len() >= MAX_WITNESSES
            && self
                .witnesses
                .last()
                .is_some_and(|l| rank(l.margin, l.run) <= key)
        {
            return;
        }
        let pos = self
            .witnesses
            .partition_point(|x| rank(x.margin, x.run) < key);
        self.witnesses.insert(pos, w);
        self.witnesses.truncate(MAX_WITNESSES);
    }

    /// Adds the runs of another tally (another task or shard).
    pub(super) fn absorb(&mut self, o: Tally) {
        self.complete &= o.complete;
        self.planned += o.planned;
        self.runs += o.runs;
        self.admissible += o.admissible;
        self.inadmissible += o.inadmissible;
        self.failed += o.failed;
        self.escapes += o.escapes;
        self.sigma_escapes += o.sigma_escapes;
        self.theta_v_escapes += o.theta_v_escapes;
        self.between_escapes += o.between_escapes;
        self.between_checked += o.between_checked;
        self.worst_between_margin = min_margin(self.worst_between_margin, o.worst_between_margin);
        self.worst_tracking_error =
            TrackingError::worst(self.worst_tracking_error, o.worst_tracking_error);
        self.worst_tracking_error_all =
            TrackingError::worst(self.worst_tracking_error_all, o.worst_tracking_error_all);
        self.tracking_histogram.absorb(&o.tracking_histogram);
        self.theta_v_informative.add(&o.theta_v_informative);
        for (k, v) in o.inadmissible_reasons {
            *self.inadmissible_reasons.entry(k).or_default() += v;
        }
        for (k, v) in o.failures {
            *self.failures.entry(k).or_default() += v;
        }
        for (k, e) in o.failure_examples {
            self.keep_failure_example(k, e);
        }
        self.search.add(&o.search);
        self.coverage.absorb(&o.coverage);
        if let Some(t) = &o.tube {
            self.tube.get_or_insert_with(TubeTally::default).add(t);
        }
        if let Some(w) = o.worst {
            if self.is_better_than_worst(w.margin, w.run) {
                self.set_worst(w);
            }
        }
        for w in o.witnesses {
            self.push_witness(w);
        }
    }
}

/// The smaller of two optional margins (NaN, which the runs never produce, is kept).
fn min_margin(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(x), Some(y)) => Some(if y < x || y.is_nan() { y } else { x }),
        (x, None) => x,
        (None, y) => y,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(samples: u64, near_vt: u64, half_vt: u64) -> BoundCoverage {
        let mut c = BoundCoverage {
            samples,
            ..BoundCoverage::default()
        };
        (c.near[0], c.half[0]) = (near_vt, half_vt);
        c
    }

    #[test]
    fn coverage_counts_add_over_runs_and_shards_in_any_order() {
        let (a, b) = (run(100, 1, 40), run(300, 3, 20));
        let mut ab = Coverage::default();
        ab.add_run(&a);
        ab.add_run(&b);
        // An inadmissible run (no samples) adds nothing.
        ab.add_run(&BoundCoverage::default());
        let vt = &ab.near_bound[0];
        assert_eq!((ab.samples, vt.samples, vt.half_samples), (400, 4, 60));
        assert_eq!((vt.fraction, vt.half_fraction), (0.01, 0.15));
        assert_eq!(ab.fraction("v_t"), Some(0.01));
        // Shards merge to the same tally whichever comes first.
        let (mut sa, mut sb) = (Coverage::default(), Coverage::default());
        sa.add_run(&a);
        sb.add_run(&b);
        let mut ba = sb.clone();
        ba.absorb(&sa);
        sa.absorb(&sb);
        assert_eq!(sa, ab);
        assert_eq!(ba, ab);
        let line = ab.to_string();
        assert!(
            line.starts_with("within 5 % of the bound: v_t 1.00 %, v_s 0.00 %"),
            "{line}"
        );
        assert!(
            line.contains("; at half of it or beyond: v_t 15.0 %, v_s 0.0 %"),
            "{line}"
        );
        assert_eq!(
            Coverage::default().to_string(),
            "no admissible robot samples"
        );
    }

    /// Per reason, the failure kept is the one with the smallest run index, whichever shard or
    /// run order delivers them; absorbing an empty tally changes nothing.
    #[test]
    fn failure_examples_keep_the_first_run_per_reason_in_any_order() {
        let ex = |run: u64, m: &str| FailureExample {
            run,
            message: m.to_owned(),
        };
        let mut a = Tally::empty();
        a.keep_failure_example("observer".into(), ex(7, "observer: late"));
        a.keep_failure_example("observer".into(), ex(3, "observer: early"));
        let mut b = Tally::empty();
        b.keep_failure_example("observer".into(), ex(5, "observer: middle"));
        b.keep_failure_example("closed loop".into(), ex(9, "closed loop: x"));
        let (mut ab, mut ba) = (a.clone(), b.clone());
        ab.absorb(b.clone());
        ba.absorb(a.clone());
        assert_eq!(ab.failure_examples, ba.failure_examples);
        assert_eq!(ab.failure_examples["observer"], ex(3, "observer: early"));
        assert_eq!(ab.failure_examples["closed loop"], ex(9, "closed loop: x"));
        let before = ab.failure_examples.clone();
        ab.absorb(Tally::empty());
        assert_eq!(ab.failure_examples, before);
        assert_eq!(failure_key("observer at sample 12: residual"), "observer");
    }

    #[test]
    fn coverage_written_before_the_half_counts_still_parses() {
        let old = r#"{"samples":10,"near_bound":[{"quantity":"v_t","samples":1,"fraction":0.1}]}"#;
        let c: Coverage = serde_json::from_str(old).unwrap();
        assert_eq!(c.near_bound[0].half_samples, 0);
        assert_eq!(c.fraction("v_t"), Some(0.1));
    }
}

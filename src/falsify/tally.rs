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
    /// Admissible runs that escaped (σ or θ/v).
    pub escapes: u64,
    /// Admissible runs whose σ margin is below −tolerance.
    pub sigma_escapes: u64,
    /// Admissible runs where θ or v left its enclosure.
    pub theta_v_escapes: u64,
    /// The samples of the admissible runs at which the θ/v containment could fail (robot;
    /// zero for LTI): θ/v escapes are evidence only in proportion to these.
    #[serde(default)]
    pub theta_v_informative: InformativeSamples,
    /// Smallest σ margin over the admissible runs (`None` if there were none): the margin of
    /// `worst`.
    #[serde(with = "float::option")]
    pub worst_margin: Option<f64>,
    /// The admissible run with the smallest margin (ties: smallest index).
    pub worst: Option<Witness>,
    /// Escapes with the smallest margins (ties: smallest index), at most [`MAX_WITNESSES`].
    pub witnesses: Vec<Witness>,
    /// Adversarial search counters.
    pub search: SearchStats,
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
            escapes: 0,
            sigma_escapes: 0,
            theta_v_escapes: 0,
            theta_v_informative: InformativeSamples::default(),
            worst_margin: None,
            worst: None,
            witnesses: Vec::new(),
            search: SearchStats::default(),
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
                *self.failures.entry(failure_key(reason)).or_default() += 1;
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
        self.theta_v_informative.add(&out.informative);
        let witness = || Witness::new(cfg, run, T::witness_candidate(cand), out);
        if self.is_better_than_worst(out.margin, run) {
            self.set_worst(witness());
        }
        if matches!(status, Status::Escape) {
            self.escapes += 1;
            self.sigma_escapes += u64::from(out.sigma_escape(cfg.tolerance));
            self.theta_v_escapes += u64::from(out.theta_v_violations > 0);
            self.push_witness(witness());
            Class::Escape
        } else {
            Class::Contained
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
        self.theta_v_informative.add(&o.theta_v_informative);
        for (k, v) in o.inadmissible_reasons {
            *self.inadmissible_reasons.entry(k).or_default() += v;
        }
        for (k, v) in o.failures {
            *self.failures.entry(k).or_default() += v;
        }
        self.search.add(&o.search);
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

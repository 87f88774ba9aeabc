//! The campaign loop, generic over the [`CampaignTarget`]: tasks of Monte Carlo draws or
//! adversarial chains, run in parallel and reduced in task order (module doc of
//! [`super`] for why the result does not depend on the thread count).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use rayon::prelude::*;

use super::tally::{Tally, TotalF64};
use super::target::{CampaignTarget, Class, RunSettings};
use super::FORMAT;
use super::{CampaignConfig, CampaignResult, ConfigSummary, Progress, Shard, Strategy, Timing};
use crate::sim::SplitMix64;

/// The generator of run `run`: a function of (seed, run) only.
fn run_rng(seed: u64, run: u64) -> SplitMix64 {
    let base = SplitMix64::new(seed ^ 0x6A09_E667_F3BC_C908).next_u64();
    let mut g = SplitMix64::new(base ^ run.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    g.next_u64();
    g
}

/// Most time between two progress reports (ms), however slow the runs or large the campaign.
const REPORT_AT_LEAST_EVERY_MS: u64 = 1000;

/// Shared state of the progress reports.
struct Live<'a, F> {
    done: AtomicU64,
    escapes: AtomicU64,
    worst: Mutex<f64>,
    total: u64,
    every: u64,
    start: Instant,
    /// Milliseconds from `start` to the latest report.
    last_report_ms: AtomicU64,
    progress: &'a F,
}

impl<F: Fn(Progress) + Sync> Live<'_, F> {
    fn note(&self, class: Class, margin: f64) {
        if class == Class::Escape {
            self.escapes.fetch_add(1, Ordering::Relaxed);
        }
        if matches!(class, Class::Escape | Class::Contained) {
            // Progress only: a poisoned lock skips this report's worst margin.
            if let Ok(mut w) = self.worst.lock() {
                if margin < *w || margin.is_nan() {
                    *w = margin;
                }
            }
        }
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if done % self.every == 0 || done == self.total || self.report_is_due() {
            self.report(done);
        }
    }

    /// More than [`REPORT_AT_LEAST_EVERY_MS`] since the latest report; the thread that finds
    /// it so claims the report (the others see the updated time).
    fn report_is_due(&self) -> bool {
        let now = self.start.elapsed().as_millis() as u64;
        let last = self.last_report_ms.load(Ordering::Relaxed);
        now >= last + REPORT_AT_LEAST_EVERY_MS
            && self
                .last_report_ms
                .compare_exchange(last, now, Ordering::Relaxed, Ordering::Relaxed)
                .is_ok()
    }

    fn report(&self, done: u64) {
        let elapsed = self.start.elapsed();
        self.last_report_ms
            .fetch_max(elapsed.as_millis() as u64, Ordering::Relaxed);
        let secs = elapsed.as_secs_f64();
        (self.progress)(Progress {
            done,
            total: self.total,
            escapes: self.escapes.load(Ordering::Relaxed),
            // Progress only (never part of a result): NaN if the lock was poisoned.
            worst_margin: self.worst.lock().map(|w| *w).unwrap_or(f64::NAN),
            runs_per_s: if secs > 0.0 { done as f64 / secs } else { 0.0 },
        });
    }
}

/// Everything the tasks of one campaign share.
struct Campaign<'a, T, F> {
    target: &'a T,
    how: RunSettings,
    summary: &'a ConfigSummary,
    seed: u64,
    stop: &'a AtomicBool,
    live: &'a Live<'a, F>,
}

impl<T: CampaignTarget, F: Fn(Progress) + Sync> Campaign<'_, T, F> {
    /// Runs `cand` as run `run`, counts it in `t` and reports it; returns its class and margin.
    /// The second value is the objective's score (by default the margin).
    fn run_one(&self, t: &mut Tally, run: u64, cand: &T::Candidate) -> (Class, f64) {
        let out = self.target.evaluate(cand, self.how).outcome;
        let class = t.record::<T>(self.summary, run, cand, &out);
        self.live.note(class, out.margin);
        (class, self.summary.objective.score(&out))
    }

    /// A Monte Carlo block: independent draws for runs `first..end`.
    fn block(&self, first: u64, end: u64) -> Tally {
        let mut t = Tally::empty();
        t.planned = end - first;
        for run in first..end {
            if self.stop.load(Ordering::Relaxed) {
                t.complete = false;
                break;
            }
            let cand = self.target.draw(&mut run_rng(self.seed, run));
            self.run_one(&mut t, run, &cand);
        }
        t
    }

    /// An adversarial chain over runs `first..end`: `restarts` draws (the best admissible one
    /// is kept, strictly better only), then local moves from the current point, a move taken
    /// when it is admissible and its score (the objective's: by default the margin) is not
    /// larger (ties accepted).
    fn chain(&self, first: u64, end: u64, restarts: u32) -> Tally {
        let mut t = Tally::empty();
        t.planned = end - first;
        t.search.chains = 1;
        // The current point of the chain: its candidate, admissibility and score.
        let mut cur: Option<(T::Candidate, bool, f64)> = None;
        for (j, run) in (first..end).enumerate() {
            if self.stop.load(Ordering::Relaxed) {
                t.complete = false;
                break;
            }
            let mut rng = run_rng(self.seed, run);
            let restart = (j as u64) < u64::from(restarts);
            let cand = match (&cur, restart) {
                (Some((c, _, _)), false) => self.target.perturb(c, &mut rng),
                _ => self.target.draw(&mut rng),
            };
            let (class, score) = self.run_one(&mut t, run, &cand);
            let ok = matches!(class, Class::Contained | Class::Escape);
            let improves = match &cur {
                None => true,
                Some((_, cur_ok, cur_s)) => ok && (!cur_ok || TotalF64(score) <= TotalF64(*cur_s)),
            };
            if !restart {
                t.search.moves += 1;
                if improves {
                    t.search.accepted += 1;
                } else if class == Class::Inadmissible {
                    t.search.rejected_inadmissible += 1;
                } else {
                    t.search.rejected_worse += 1;
                }
            }
            let take = match &cur {
                None => true,
                Some((_, cur_ok, cur_s)) if restart => {
                    ok && (!cur_ok || TotalF64(score) < TotalF64(*cur_s))
                }
                Some(_) => improves,
            };
            if take {
                cur = Some((cand, ok, score));
            }
        }
        t
    }
}

/// Runs the tasks of `shard` of a campaign on `target` (validated configuration) on the current
/// rayon pool, and reduces them in task order.
pub(super) fn run_on<T: CampaignTarget, F: Fn(Progress) + Sync>(
    target: &T,
    cfg: &CampaignConfig,
    shard: Shard,
    strategy: Strategy,
    progress: &F,
    stop: &AtomicBool,
) -> CampaignResult {
    let summary = cfg.summary();
    let per = strategy.per_task();
    let tasks = cfg.runs.div_ceil(per);
    let mine: Vec<u64> = (shard.index..tasks).step_by(shard.count as usize).collect();
    let span = |t: u64| (t * per, ((t + 1) * per).min(cfg.runs));
    let total: u64 = mine
        .iter()
        .map(|&t| {
            let (a, b) = span(t);
            b - a
        })
        .sum();
    let start = Instant::now();
    let live = Live {
        done: AtomicU64::new(0),
        escapes: AtomicU64::new(0),
        worst: Mutex::new(f64::INFINITY),
        total,
        every: (total / 500).max(1),
        start,
        last_report_ms: AtomicU64::new(0),
        progress,
    };
    let campaign = Campaign {
        target,
        how: cfg.settings(),
        summary: &summary,
        seed: cfg.seed,
        stop,
        live: &live,
    };
    let tallies: Vec<Tally> = mine
        .par_iter()
        .map(|&t| {
            let (a, b) = span(t);
            let chain = match strategy {
                Strategy::MonteCarlo => None,
                Strategy::Adversarial { restarts, .. } => Some(restarts),
                Strategy::Mixed { restarts, .. } => (t % 2 == 1).then_some(restarts),
            };
            match chain {
                None => campaign.block(a, b),
                Some(restarts) => campaign.chain(a, b, restarts),
            }
        })
        .collect();
    let mut all = Tally::empty();
    for t in tallies {
        all.absorb(t);
    }
    let wall = start.elapsed().as_secs_f64();
    live.report(all.runs);
    let timing = Timing::new(all.runs, wall, rayon::current_num_threads() as u64);
    CampaignResult {
        format: FORMAT.into(),
        config: summary,
        shard,
        tally: all,
        timing,
    }
}

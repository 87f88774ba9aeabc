//! Cost of soundness campaigns (docs/design.md §7): one full admissible closed-loop run (simulation 1,
//! 5 s horizon, h = 1 ms, 10 RK4 sub-steps, certified mode, GFBTC) with time-function slip and
//! with the falsifier's speed-proportional slip, the same loop with the observer and Δ
//! arithmetic in plain round-to-nearest f64 (`Arithmetic::Nearest`, the rigor-overhead
//! baseline) and the ratio of the two (printed), and the throughput of 2-thread Monte Carlo
//! campaigns in *admissible* runs/s (criterion's elements/s; inadmissible runs cost time but
//! count as nothing).
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use gtrack::falsify::{run_campaign, CampaignConfig, Strategy};
use gtrack::reference::{design, DesignOptions, Reference, ReferenceSpec};
use gtrack::sim::{
    run_with, Arithmetic, ControllerKind, Mode, Realization, RealizationKind, RunOptions,
    RunSummary, Scenario, SimError,
};
use std::hint::black_box;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// The first admissible realization drawn by `draw` from seeds 0, 1, …
fn first_admissible(
    s: &Scenario,
    reference: &Reference,
    draw: impl Fn(u64) -> Realization,
) -> Realization {
    (0..100)
        .map(draw)
        .find(|r| {
            one_run(s, reference, r, RunOptions::default()).is_ok_and(|x| x.inadmissible.is_none())
        })
        .expect("an admissible realization")
}

fn one_run(
    s: &Scenario,
    reference: &Reference,
    r: &Realization,
    opts: RunOptions,
) -> Result<RunSummary, SimError> {
    run_with(
        s,
        reference,
        r,
        Mode::Certified,
        ControllerKind::Gfbtc,
        None,
        opts,
    )
}

/// Wall time (s) of one call of `f`.
fn elapsed(f: impl FnOnce()) -> f64 {
    let start = Instant::now();
    f();
    start.elapsed().as_secs_f64()
}

fn runs(c: &mut Criterion) {
    let reference = design(&ReferenceSpec::paper(), &DesignOptions::default())
        .expect("paper reference")
        .reference;
    let s = Scenario::paper(1);
    let smooth = first_admissible(&s, &reference, |seed| {
        Realization::draw(RealizationKind::Smooth, seed, &s.bounds)
    });
    let speed = first_admissible(&s, &reference, |seed| {
        Realization::draw_speed_proportional(RealizationKind::Smooth, seed, &s.bounds)
    });
    let nearest = RunOptions {
        arithmetic: Arithmetic::Nearest,
        ..RunOptions::default()
    };
    let mut g = c.benchmark_group("falsify");
    g.sample_size(20);
    let cases = [
        ("certified", &smooth, RunOptions::default()),
        ("round-to-nearest twin", &smooth, nearest),
        (
            "certified, speed-proportional slip",
            &speed,
            RunOptions::default(),
        ),
    ];
    for (name, r, opts) in cases {
        g.bench_function(format!("closed-loop run, sim 1, {name}, GFBTC"), |b| {
            b.iter(|| one_run(&s, &reference, black_box(r), opts))
        });
    }
    g.finish();
    // The rigor overhead as one number: both loops timed alternately on the same realization.
    let (mut cert, mut near) = (Vec::new(), Vec::new());
    for _ in 0..15 {
        cert.push(elapsed(|| {
            black_box(one_run(&s, &reference, &smooth, RunOptions::default())).ok();
        }));
        near.push(elapsed(|| {
            black_box(one_run(&s, &reference, &smooth, nearest)).ok();
        }));
    }
    cert.sort_by(f64::total_cmp);
    near.sort_by(f64::total_cmp);
    let (tc, tn) = (cert[7], near[7]);
    println!(
        "certified run {:.2} ms, round-to-nearest twin {:.2} ms: certified / nearest = {:.3} \
         (medians of 15 alternating runs)",
        1e3 * tc,
        1e3 * tn,
        tc / tn
    );
}

fn campaigns(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("thread pool");
    let mut g = c.benchmark_group("falsify campaign");
    g.sample_size(10);
    for sim in [1, 2] {
        // 32 Monte Carlo runs on 2 threads (includes the reference design of its preparation).
        let mut cfg = CampaignConfig::robot(sim, Mode::Certified);
        cfg.runs = 32;
        cfg.strategy = Strategy::MonteCarlo;
        let go = || pool.install(|| run_campaign(&cfg, |_| {}, &AtomicBool::new(false)));
        // Deterministic for its seed: the admissible count is the same in every iteration.
        let admissible = go().expect("campaign").tally.admissible;
        g.throughput(Throughput::Elements(admissible));
        g.bench_function(
            format!("sim {sim}, certified, mc, 2 threads (admissible runs)"),
            |b| b.iter(go),
        );
    }
    g.finish();
}

criterion_group!(benches, runs, campaigns);
criterion_main!(benches);

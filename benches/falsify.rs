//! Cost of soundness campaigns (DESIGN.md §7): one full admissible closed-loop run (simulation 1,
//! 5 s horizon, h = 1 ms, 10 RK4 sub-steps, certified mode, GFBTC), the same loop with the
//! observer and Δ arithmetic in plain round-to-nearest f64 (`Arithmetic::Nearest`, the
//! rigor-overhead baseline), and the throughput of a 2-thread Monte Carlo campaign (reported by
//! criterion as runs/s).
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use gtrack::falsify::{run_campaign, CampaignConfig};
use gtrack::reference::{design, DesignOptions, ReferenceSpec};
use gtrack::sim::{
    run, run_with, Arithmetic, ControllerKind, Mode, Realization, RealizationKind, RunOptions,
    Scenario,
};
use std::hint::black_box;
use std::sync::atomic::AtomicBool;

fn bench(c: &mut Criterion) {
    let reference = design(&ReferenceSpec::paper(), &DesignOptions::default())
        .expect("paper reference")
        .reference;
    let s = Scenario::paper(1);
    // The first admissible smooth realization.
    let real = (0..100)
        .map(|seed| Realization::draw(RealizationKind::Smooth, seed, &s.bounds))
        .find(|r| {
            run(
                &s,
                &reference,
                r,
                Mode::Certified,
                ControllerKind::Gfbtc,
                None,
            )
            .is_ok_and(|x| x.inadmissible.is_none())
        })
        .expect("an admissible realization");
    let mut g = c.benchmark_group("falsify");
    g.sample_size(20);
    for mode in [Mode::Certified, Mode::Paper] {
        g.bench_function(format!("closed-loop run, sim 1, {mode:?}, GFBTC"), |b| {
            b.iter(|| {
                run(
                    &s,
                    &reference,
                    black_box(&real),
                    mode,
                    ControllerKind::Gfbtc,
                    None,
                )
            })
        });
    }
    let nearest = RunOptions {
        arithmetic: Arithmetic::Nearest,
        ..RunOptions::default()
    };
    g.bench_function("closed-loop run, sim 1, plain f64 baseline, GFBTC", |b| {
        b.iter(|| {
            run_with(
                &s,
                &reference,
                black_box(&real),
                Mode::Certified,
                ControllerKind::Gfbtc,
                None,
                nearest,
            )
        })
    });
    g.bench_function("reference design (once per campaign)", |b| {
        b.iter(|| design(&ReferenceSpec::paper(), &DesignOptions::default()).is_ok())
    });
    // A campaign of 16 runs on 2 threads (includes the reference design of its preparation).
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("thread pool");
    let mut cfg = CampaignConfig::robot(1, Mode::Certified);
    cfg.runs = 16;
    g.throughput(Throughput::Elements(cfg.runs));
    g.sample_size(10);
    g.bench_function("campaign, sim 1, certified, 2 threads", |b| {
        b.iter(|| pool.install(|| run_campaign(&cfg, |_| {}, &AtomicBool::new(false))))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

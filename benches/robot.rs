//! Cost of the per-step robot enclosures: Δ_x, Δ_y (E7) and the heading/speed update (§5).
use criterion::{criterion_group, criterion_main, Criterion};
use gtrack::interval::trig::{atan2_box_fast, sin_cos};
use gtrack::interval::{atan2_box, point, Interval};
use gtrack::robot::{lumped_uncertainty, step_hull, update, HeadingSpeed, UncertaintyBounds};
use std::hint::black_box;

fn iv(a: f64, b: f64) -> Interval {
    Interval::try_from((a, b)).unwrap()
}

fn bench(c: &mut Criterion) {
    let b = UncertaintyBounds::simulation_1();
    let prev = HeadingSpeed {
        theta: iv(0.9, 1.6),
        v: iv(6.5, 8.0),
    };
    let (u, cmd, h) = ([-3.0, 0.4], [1.0, -2.0], point(1e-3));
    let (vx, vy) = (iv(3.0, 4.0), iv(5.8, 7.0));
    c.bench_function("lumped_uncertainty", |bn| {
        bn.iter(|| lumped_uncertainty(black_box(prev.theta), black_box(prev.v), u, cmd, &b))
    });
    c.bench_function("heading_speed_update", |bn| {
        bn.iter(|| update(black_box(prev), u, h, black_box(vx), black_box(vy), &b))
    });
    c.bench_function("step: hull + delta + update", |bn| {
        bn.iter(|| {
            let p = black_box(prev);
            let hull = step_hull(p, u, h, &b);
            let d = lumped_uncertainty(hull.theta, hull.v, u, cmd, &b);
            let (next, info) = update(p, u, h, black_box(vx), black_box(vy), &b);
            (d, next, info)
        })
    });
    c.bench_function("fast sin_cos", |bn| {
        bn.iter(|| sin_cos(black_box(prev.theta)))
    });
    c.bench_function("inari sin+cos", |bn| {
        bn.iter(|| {
            let t = black_box(prev.theta);
            (t.sin(), t.cos())
        })
    });
    c.bench_function("atan2_box", |bn| {
        bn.iter(|| atan2_box(black_box(vx), black_box(vy)))
    });
    c.bench_function("atan2_box_fast", |bn| {
        bn.iter(|| atan2_box_fast(black_box(vx), black_box(vy)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! One certified observer step (n = 2, both axes): the Metzler kernel (fast kernel and the
//! all-inari reference) and, beside it, the error-hull step of the closed loop (time-varying Δ
//! boxes: σ̂ update, residual check, period box and the majorant recursion); and one
//! paper-mode step.

use criterion::{criterion_group, criterion_main, Criterion};
use gtrack::exact::{parse_rational, RMat};
use gtrack::interval::{from_rational, Interval};
use gtrack::observer::hull::{certify_hull, DeltaMode, HullObserver, HullSettings, HullSpec};
use gtrack::observer::{Formulas, IntervalObserver, Observer, ObserverMatrices, RBox};
use gtrack::sim::Scenario;
use std::hint::black_box;
use std::sync::Arc;

fn q(s: &str) -> gtrack::exact::Rational {
    parse_rational(s).unwrap()
}

fn bench(c: &mut Criterion) {
    let a = RMat::parse(&[&["0", "1"], &["0", "0"]]).unwrap();
    let b = RMat::parse(&[&["0"], &["1"]]).unwrap();
    let cm = RMat::parse(&[&["1", "0"]]).unwrap();
    let l = RMat::parse(&[&["25"], &["150"]]).unwrap();
    let g = RMat::parse(&[&["-2", "0.2"], &["3", "-0.2"]]).unwrap();
    let h = q("0.001");
    let noise = RBox::new(vec![q("-0.1")], vec![q("0.1")]).unwrap();
    let sigma0 = RBox::new(vec![q("-2"), q("0.2")], vec![q("4"), q("4.2")]).unwrap();
    let mx = ObserverMatrices {
        a: &a,
        b: &b,
        c: &cm,
        l: &l,
        g: &g,
        h: &h,
        noise: &noise,
    };
    let mut ox = Observer::certified(&mx).unwrap();
    let mut oy = ox.clone();
    let mut sx = ox.initial_state(&sigma0);
    let mut sy = sx.clone();
    let delta: [Interval; 1] = [from_rational(&q("-1")).convex_hull(from_rational(&q("1")))];
    c.bench_function(
        "certified Metzler observer step, both axes (n = 2)",
        |bch| {
            bch.iter(|| {
                ox.step(&mut sx, black_box(&[1.0]), black_box(&[0.5]), &delta)
                    .unwrap();
                oy.step(&mut sy, black_box(&[1.0]), black_box(&[0.5]), &delta)
                    .unwrap();
            })
        },
    );
    let (mut ix, mut isx) = (ox.clone(), ox.initial_state(&sigma0));
    let (mut iy, mut isy) = (ox.clone(), ox.initial_state(&sigma0));
    c.bench_function(
        "certified Metzler observer step_inari, both axes (n = 2)",
        |bch| {
            bch.iter(|| {
                ix.step_inari(&mut isx, black_box(&[1.0]), black_box(&[0.5]), &delta)
                    .unwrap();
                iy.step_inari(&mut isy, black_box(&[1.0]), black_box(&[0.5]), &delta)
                    .unwrap();
            })
        },
    );
    let mut px = Observer::new(&mx, Formulas::PAPER).unwrap();
    let mut ps = px.init(&sigma0);
    c.bench_function("paper-mode observer step, one axis (n = 2)", |bch| {
        bch.iter(|| {
            px.step(&mut ps, black_box(&[1.0]), black_box(&[0.5]), &delta)
                .unwrap()
        })
    });
}

/// The error-hull observer of one axis of simulation 1's certified configuration (optimized
/// gain, the axis's noise and σ(0) boxes, design Δ box [−1, 1]), as the closed loop builds it.
fn hull_observer(s: &Scenario, axis: usize) -> HullObserver {
    let spec = HullSpec {
        a: RMat::parse(&[&["0", "1"], &["0", "0"]]).unwrap(),
        b: RMat::parse(&[&["0"], &["1"]]).unwrap(),
        c: RMat::parse(&[&["1", "0"]]).unwrap(),
        l: s.l[axis].clone(),
        h: s.h.clone(),
        disturbance: RBox::new(vec![q("-1")], vec![q("1")]).unwrap(),
        noise: s.noise_box(axis),
        initial: s.sigma0[axis].clone(),
    };
    let design = certify_hull(&spec, &HullSettings::default()).expect("certified hull");
    HullObserver::new(Arc::new(design), DeltaMode::TimeVarying).expect("majorant")
}

fn hull(c: &mut Criterion) {
    let s = Scenario::certified(1);
    let mut obs = [hull_observer(&s, 0), hull_observer(&s, 1)];
    let mut st = [
        obs[0].initial_state(&s.sigma0[0]),
        obs[1].initial_state(&s.sigma0[1]),
    ];
    // Past the lag tables' start-up, as in most of a run.
    let delta: [Interval; 1] = [from_rational(&q("-1")).convex_hull(from_rational(&q("1")))];
    for _ in 0..1000 {
        for axis in 0..2 {
            obs[axis]
                .step(&mut st[axis], &[1.0], &[0.5], &delta)
                .unwrap();
        }
    }
    c.bench_function(
        "error-hull observer step, both axes (sim 1, time-varying Delta)",
        |bch| {
            bch.iter(|| {
                for axis in 0..2 {
                    obs[axis]
                        .step(&mut st[axis], black_box(&[1.0]), black_box(&[0.5]), &delta)
                        .unwrap();
                }
            })
        },
    );
}

criterion_group!(benches, bench, hull);
criterion_main!(benches);

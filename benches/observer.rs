//! One certified observer step (n = 2, both axes; fast kernel and the all-inari reference) and
//! one paper-mode step.

use criterion::{criterion_group, criterion_main, Criterion};
use gtrack::exact::{parse_rational, RMat};
use gtrack::interval::{from_rational, Interval};
use gtrack::observer::{Formulas, IntervalObserver, Observer, ObserverMatrices, RBox};
use std::hint::black_box;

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
    c.bench_function("certified observer step, both axes (n = 2)", |bch| {
        bch.iter(|| {
            ox.step(&mut sx, black_box(&[1.0]), black_box(&[0.5]), &delta)
                .unwrap();
            oy.step(&mut sy, black_box(&[1.0]), black_box(&[0.5]), &delta)
                .unwrap();
        })
    });
    let (mut ix, mut isx) = (ox.clone(), ox.initial_state(&sigma0));
    let (mut iy, mut isy) = (ox.clone(), ox.initial_state(&sigma0));
    c.bench_function("certified observer step_inari, both axes (n = 2)", |bch| {
        bch.iter(|| {
            ix.step_inari(&mut isx, black_box(&[1.0]), black_box(&[0.5]), &delta)
                .unwrap();
            iy.step_inari(&mut isy, black_box(&[1.0]), black_box(&[0.5]), &delta)
                .unwrap();
        })
    });
    let mut px = Observer::new(&mx, Formulas::PAPER).unwrap();
    let mut ps = px.init(&sigma0);
    c.bench_function("paper-mode observer step, one axis (n = 2)", |bch| {
        bch.iter(|| {
            px.step(&mut ps, black_box(&[1.0]), black_box(&[0.5]), &delta)
                .unwrap()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Embed the certified observer in your own control loop with the allocation-free `step`.
//!
//! The paper's x axis (double integrator, L = [25, 150], G = [[−2, 0.2], [3, −0.2]]) observes a
//! simulated cart driven by a PD law on the envelope centre; at every sample the true state is
//! checked against the certified envelope.
//!
//! Run: `cargo run --example embedded_loop`

use gtrack::exact::{parse_rational, RMat};
use gtrack::interval::{from_rational, point, Interval};
use gtrack::observer::{Observer, ObserverMatrices, RBox};

fn q(s: &str) -> gtrack::exact::Rational {
    parse_rational(s).expect("exact decimal")
}

fn main() {
    let a = RMat::parse(&[&["0", "1"], &["0", "0"]]).expect("A");
    let b = RMat::parse(&[&["0"], &["1"]]).expect("B");
    let c = RMat::parse(&[&["1", "0"]]).expect("C");
    let l = RMat::parse(&[&["25"], &["150"]]).expect("L");
    let g = RMat::parse(&[&["-2", "0.2"], &["3", "-0.2"]]).expect("G");
    let h = q("0.001");
    let noise = RBox::new(vec![q("-0.1")], vec![q("0.1")]).expect("noise box");
    let sigma0 = RBox::new(vec![q("-2"), q("-1")], vec![q("2"), q("1")]).expect("initial box");
    let mx = ObserverMatrices {
        a: &a,
        b: &b,
        c: &c,
        l: &l,
        g: &g,
        h: &h,
        noise: &noise,
    };
    let mut obs = Observer::certified(&mx).expect("E is Metzler");
    let mut state = obs.initial_state(&sigma0);
    // Your disturbance bound: |Δ| ≤ 0.3 m/s².
    let delta = [from_rational(&q("-0.3")).convex_hull(from_rational(&q("0.3")))];
    let (mut x, mut xd) = (1.5f64, -0.5f64);
    let mut env = [point(0.0); 2];
    let mut worst = f64::INFINITY;
    for k in 0..5000 {
        obs.sigma_envelope(&state, &mut env);
        worst = worst
            .min((x - env[0].inf()).min(env[0].sup() - x))
            .min((xd - env[1].inf()).min(env[1].sup() - xd));
        // Your controller: PD on the envelope centre, towards x = 0.
        let v = -4.0 * env[0].mid() - 4.0 * env[1].mid();
        let t = k as f64 * 1e-3;
        let eta = 0.1 * (37.0 * t).sin();
        let dist = 0.3 * (3.0 * t).cos();
        obs.step(&mut state, &[x + eta], &[v], &delta)
            .expect("step");
        // The plant (exact for a double integrator with held input).
        let acc = v + dist;
        x += xd * 1e-3 + 0.5 * acc * 1e-6;
        xd += acc * 1e-3;
    }
    let w: Vec<f64> = env.iter().map(|i: &Interval| i.wid()).collect();
    println!(
        "final envelope widths {w:?}, worst containment margin {worst:.3e} (≥ 0 means contained)"
    );
    assert!(worst >= -1e-9);
}

//! Measures the error-hull envelope on the brief's cases: certified widths, their certified
//! lower bound, the continuous-time floor (reference), the majorant's steady state, the time
//! to certify and to check, and the cost of one observer step.
//!
//! Run with `cargo run --release --example error_hull`.

use gtrack::exact::{parse_rational as q, RMat};
use gtrack::interval::Interval;
use gtrack::observer::hull::{
    certify_hull, check_hull_certificate, continuous_floor_reference, DeltaMode, HullObserver,
    HullSettings, HullSpec,
};
use gtrack::observer::RBox;
use std::sync::Arc;
use std::time::Instant;

fn rbox(lo: &[&str], hi: &[&str]) -> RBox {
    RBox::new(
        lo.iter().map(|s| q(s).expect("decimal")).collect(),
        hi.iter().map(|s| q(s).expect("decimal")).collect(),
    )
    .expect("box")
}

/// A chain of n integrators, y = σ₁, Δ on the last state, L from the coefficients of
/// Π(s + pᵢ) (observer companion form: char. poly of A − LC is sⁿ + l₁sⁿ⁻¹ + … + lₙ).
fn chain(name: &str, poles: &[i64]) -> (String, HullSpec) {
    let n = poles.len();
    let mut coef = vec![1i64];
    for p in poles {
        let mut next = vec![0i64; coef.len() + 1];
        for (k, c) in coef.iter().enumerate() {
            next[k] += c;
            next[k + 1] += c * p;
        }
        coef = next;
    }
    let mut a = RMat::zeros(n, n);
    for i in 0..n - 1 {
        a[(i, i + 1)] = 1.into();
    }
    let mut b = RMat::zeros(n, 1);
    b[(n - 1, 0)] = 1.into();
    let mut c = RMat::zeros(1, n);
    c[(0, 0)] = 1.into();
    let mut l = RMat::zeros(n, 1);
    for i in 0..n {
        l[(i, 0)] = coef[i + 1].into();
    }
    let z = vec!["-1"; n];
    let o = vec!["1"; n];
    let spec = HullSpec {
        a,
        b,
        c,
        l,
        h: q("0.001").expect("h"),
        disturbance: rbox(&["-1"], &["1"]),
        noise: rbox(&["-0.1"], &["0.1"]),
        initial: rbox(&z, &o),
    };
    (name.to_owned(), spec)
}

/// The fastest of `reps` runs of `f` (the machine may be shared; the minimum is the closest
/// to the unloaded time), in milliseconds, with the last result.
fn best_of<T>(reps: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..reps {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64() * 1e3);
        out = Some(r);
    }
    (best, out.expect("reps >= 1"))
}

fn main() {
    let mut cases = vec![
        chain("paper-x  L=[25,150]", &[10, 15]),
        chain("triple   L=[9,26,24]", &[2, 3, 4]),
    ];
    let (_, mut cx) = chain("complex", &[1, 1]);
    cx.l = RMat::parse(&[&["2"], &["5"]]).expect("L");
    cases.push(("complex  L=[2,5]".to_owned(), cx));
    cases.push(chain("chain-8  poles 2..9", &[2, 3, 4, 5, 6, 7, 8, 9]));
    for (name, spec) in &cases {
        let reps = if spec.n() > 4 { 3 } else { 10 };
        let (t_cert, design) = best_of(reps, || certify_hull(spec, &HullSettings::default()));
        let design = match design {
            Ok(d) => d,
            Err(e) => {
                println!("{name}: with the majorant: {e}");
                let plain = HullSettings {
                    majorant: None,
                    ..HullSettings::default()
                };
                match certify_hull(spec, &plain) {
                    Ok(d) => d,
                    Err(e) => {
                        println!("{name}: not certified: {e}");
                        continue;
                    }
                }
            }
        };
        let plain = HullSettings {
            majorant: None,
            ..HullSettings::default()
        };
        let (t_tables, no_maj) = best_of(reps, || certify_hull(spec, &plain));
        let cert = design.certificate();
        let (t_check, verdict) = best_of(reps, || check_hull_certificate(spec, &cert));
        let floor = continuous_floor_reference(spec).expect("floor");
        let w = design.widths();
        println!(
            "== {name}: K = {}, kappa = {:.4}",
            design.lags(),
            design.kappa()
        );
        println!("   certified width (upper) {:?}", w.ultimate_upper);
        println!("   certified hull  (lower) {:?}", w.ultimate_lower);
        println!("   after-table bound       {:?}", w.after_tables_upper);
        println!("   continuous floor (ref.) {:?}", floor.widths);
        let ratio: Vec<f64> = w
            .ultimate_upper
            .iter()
            .zip(&floor.widths)
            .map(|(a, b)| a / b)
            .collect();
        println!("   upper / floor           {ratio:?}");
        if let Some(mj) = design.majorant() {
            let exact = design.delta_unit_steady();
            let r: Vec<f64> = mj
                .steady_unit()
                .iter()
                .zip(&exact)
                .map(|(a, b)| a / b)
                .collect();
            println!(
                "   majorant: L = {}, steady / exact sum = {r:?}",
                mj.terms()
            );
        }
        println!(
            "   certify (tables+majorant) {:.2} ms, tables only {:.2} ms ({}), check {:.2} ms ({})",
            t_cert,
            t_tables,
            if no_maj.is_ok() { "ok" } else { "failed" },
            t_check,
            verdict.label()
        );
        let design = Arc::new(design);
        for mode in [DeltaMode::Constant, DeltaMode::TimeVarying] {
            let Ok(mut obs) = HullObserver::new(Arc::clone(&design), mode) else {
                continue;
            };
            let mut st = obs.initial_state(&spec.initial);
            let d = [Interval::try_from((-0.5, 0.5)).expect("box")];
            let steps = 20_000;
            let (ms, ()) = best_of(10, || {
                for k in 0..steps {
                    let y = [1e-3 * (k % 97) as f64];
                    obs.step(&mut st, &y, &[0.0], &d).expect("step");
                }
            });
            println!(
                "   step ({mode:?}): {:.0} ns, half-width at k = {}: {:?}",
                ms * 1e6 / steps as f64,
                st.index(),
                st.half_width()
            );
        }
    }
}

//! `gtrack observe` as a library call on a 5 000-row data set (the paper's x-axis spec,
//! `examples/specs/paper-x.toml`): the whole call (certification of the spec, then the tight
//! observer over every row), and the streaming part alone (one [`Observe::push`] per row on an
//! observer built once).
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use gtrack::observe::{observe, parse_measurements, Measurements, Observe};
use gtrack::observer::ObserverSpec;
use std::hint::black_box;
use std::path::Path;

const SPEC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/specs/paper-x.toml");
const H: f64 = 0.001;
const ROWS: usize = 5000;

/// The CSV `t,y1,u1` of the double integrator driven by u = sin 3t plus a Δ that switches
/// between ±1 (the box's ends) inside every period, measured with noise in [−0.1, 0.1]
/// (a deterministic xorshift; exact plant steps for a constant acceleration).
fn data_csv() -> String {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let advance = |x: &mut [f64; 2], a: f64, tau: f64| {
        x[0] += x[1] * tau + 0.5 * a * tau * tau;
        x[1] += a * tau;
    };
    let mut x = [1.0, 2.0];
    let mut csv = String::from("t,y1,u1\n");
    for k in 0..ROWS {
        let t = k as f64 * H;
        let u = (3.0 * t).sin();
        let y = x[0] + 0.1 * (2.0 * next() - 1.0);
        csv.push_str(&format!("{t},{y},{u}\n"));
        let split = next();
        let sign = if next() < 0.5 { 1.0 } else { -1.0 };
        advance(&mut x, u + sign, split * H);
        advance(&mut x, u - sign, (1.0 - split) * H);
    }
    csv
}

fn bench(c: &mut Criterion) {
    let text = std::fs::read_to_string(SPEC).expect("spec");
    let spec = ObserverSpec::from_toml(&text, Path::new(SPEC)).expect("spec parses");
    let data: Measurements = parse_measurements(&data_csv(), &spec).expect("data parse");
    let mut g = c.benchmark_group("observe");
    g.sample_size(10);
    g.throughput(Throughput::Elements(ROWS as u64));
    g.bench_function(
        "observe 5000 rows (paper x spec, incl. certification)",
        |b| b.iter(|| observe(&spec, black_box(&data)).expect("observe")),
    );
    let built = Observe::new(&spec).expect("certified spec");
    g.bench_function(
        "observe 5000 rows (streaming only, observer built once)",
        |b| {
            b.iter(|| {
                let mut run = built.clone();
                for s in &data.rows {
                    black_box(run.push(s).expect("row"));
                }
                run.inconsistent_rows()
            })
        },
    );
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

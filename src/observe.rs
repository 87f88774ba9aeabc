//! Run the tightest certified envelope of a spec on recorded data (`gtrack observe`), with
//! consistency as a result: interval-observer fault detection.
//!
//! The data are a CSV with a header: `t`, one column per output `y1, …, yp` and, when the
//! plant has known inputs, one per input `u1, …, um` (in any order, each exactly once). The
//! rows must be sampled uniformly at the spec's sample period h:
//! |t_k − t_0 − k·h| ≤ [`SAMPLING_TOLERANCE`]·max(1, |t_k|) for the k-th row (k from 0).
//!
//! The envelope of row k is the enclosure of σ(t_k) *predicted before* y_k is used: the error
//! hull of the spec's gain ([`HullObserver`], constant Δ box = the spec's `bounds.disturbance`)
//! intersected with the Metzler envelope when the gain has a cooperative transform
//! ([`TightObserver`]). It contains σ(t_k) whenever σ(t_0) is in `bounds.initial`, Δ(t) is in
//! `bounds.disturbance` at every t and every η_j (j < k) is in `bounds.noise`. The input u_k
//! is held on [t_k, t_{k+1}] and enters as B(u + Δ).
//!
//! **Consistency.** Row k is *consistent* when the two envelopes meet and, for every output
//! o, C_o·[x_k] ∩ (y_k,o − [η̲_o, η̄_o]) ≠ ∅, decided in the interval layer (C and the
//! noise box enclosed outward). An empty intersection proves that the assumptions are
//! violated by the data (a fault, a glitch, a wrong model or noise outside its box). After the
//! first inconsistent row the observer keeps running on its own predicted envelope (no
//! re-initialisation), but that envelope was derived from assumptions the data have just
//! refuted: **rows after the first inconsistency certify nothing**, and the runner records
//! which row that was ([`Observe::first_inconsistency`]).
//!
//! The optional period box of row k encloses σ(t) on [t_k, t_{k+1}] (the hull's
//! between-sample enclosure, available once y_k and u_k are in).

use crate::exact::Rational;
use crate::interval::{from_rational, point, Interval};
use crate::observer::hull::{DeltaMode, HullObserver};
use crate::observer::{
    certify, Formulas, Observer, ObserverMatrices, ObserverSpec, TightObserver, TightState,
};
use std::io::Write;

/// Relative tolerance of the sampling check: |t_k − t_0 − k·h| ≤ 1e-9·max(1, |t_k|).
pub const SAMPLING_TOLERANCE: f64 = 1e-9;

/// A problem with the data or the spec: which row (data row r is line r + 1 of the file, the
/// header being line 1), which column, which value, and why.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ObserveError {
    /// The header is missing, names an unknown or duplicate column, or lacks one.
    #[error("header: {why}")]
    Header {
        /// Why it is rejected.
        why: String,
    },
    /// A row with the wrong number of fields.
    #[error("row {row}: {found} fields, the header has {expected}")]
    Fields {
        /// Data row (1-based).
        row: usize,
        /// Fields found.
        found: usize,
        /// Fields in the header.
        expected: usize,
    },
    /// A field that is not a finite number.
    #[error("row {row}, column `{column}`: `{value}` is not a finite number")]
    Value {
        /// Data row (1-based).
        row: usize,
        /// Column name.
        column: String,
        /// The field as written.
        value: String,
    },
    /// A time off the uniform grid t_0 + k·h.
    #[error(
        "row {row}: t = {t} is not on the sampling grid: expected t_0 + {k}·h = {expected} \
         (h = {h}, tolerance {tolerance:e})"
    )]
    Sampling {
        /// Data row (1-based).
        row: usize,
        /// The time as read.
        t: f64,
        /// The row's index k.
        k: usize,
        /// t_0 + k·h.
        expected: f64,
        /// The sample period h (rounded to binary64).
        h: f64,
        /// The allowed deviation at this row.
        tolerance: f64,
    },
    /// No data rows.
    #[error("no data rows after the header")]
    Empty,
    /// The spec has no certified envelope to run.
    #[error("the spec has no certified envelope: {why}")]
    NotCertified {
        /// Why.
        why: String,
    },
    /// An observer step refused (e.g. a rounding residual over its certified budget).
    #[error("row {row}: the observer step failed: {why}")]
    Step {
        /// Data row (1-based).
        row: usize,
        /// The observer's error.
        why: String,
    },
}

/// Which column of the header holds what.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Columns {
    names: Vec<String>,
    t: usize,
    y: Vec<usize>,
    u: Vec<usize>,
}

impl Columns {
    /// Parses a header line for a spec with `p` outputs and `m` inputs. `t` and `y1..yp` are
    /// required; `u1..um` all or none (none: the known input is 0), and all when the spec
    /// declares `bounds.input`.
    pub fn parse(line: &str, spec: &ObserverSpec) -> Result<Self, ObserveError> {
        let (p, m) = (spec.c.rows(), spec.b.cols());
        let names: Vec<String> = line.split(',').map(|s| s.trim().to_owned()).collect();
        let find = |want: &str| -> Result<Option<usize>, ObserveError> {
            let hits: Vec<usize> = (0..names.len()).filter(|&i| names[i] == want).collect();
            match hits.len() {
                0 => Ok(None),
                1 => Ok(Some(hits[0])),
                _ => Err(ObserveError::Header {
                    why: format!("column `{want}` appears {} times", hits.len()),
                }),
            }
        };
        let need = |want: &str| {
            find(want)?.ok_or_else(|| ObserveError::Header {
                why: format!("missing column `{want}` (expected t, y1..y{p}, optionally u1..u{m})"),
            })
        };
        let t = need("t")?;
        let y = (1..=p)
            .map(|o| need(&format!("y{o}")))
            .collect::<Result<Vec<_>, _>>()?;
        let u_found = (1..=m)
            .map(|c| find(&format!("u{c}")))
            .collect::<Result<Vec<_>, _>>()?;
        let u: Vec<usize> = u_found.iter().flatten().copied().collect();
        if (!u.is_empty() && u.len() != m) || (u.is_empty() && spec.input.is_some()) {
            return Err(ObserveError::Header {
                why: format!("the spec has {m} input(s): give all of u1..u{m} or none (none only when the spec declares no bounds.input)"),
            });
        }
        if let Some(extra) = names
            .iter()
            .enumerate()
            .find(|(i, _)| *i != t && !y.contains(i) && !u.contains(i))
        {
            return Err(ObserveError::Header {
                why: format!("unknown column `{}`", extra.1),
            });
        }
        Ok(Columns { names, t, y, u })
    }

    /// Parses data row `row` (1-based) into `out`, reusing its buffers.
    pub fn parse_row(&self, line: &str, row: usize, out: &mut Sample) -> Result<(), ObserveError> {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != self.names.len() {
            return Err(ObserveError::Fields {
                row,
                found: fields.len(),
                expected: self.names.len(),
            });
        }
        let num = |i: usize| -> Result<f64, ObserveError> {
            match fields[i].parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                _ => Err(ObserveError::Value {
                    row,
                    column: self.names[i].clone(),
                    value: fields[i].to_owned(),
                }),
            }
        };
        out.row = row;
        out.t = num(self.t)?;
        out.y.clear();
        for &i in &self.y {
            out.y.push(num(i)?);
        }
        out.u.clear();
        for &i in &self.u {
            out.u.push(num(i)?);
        }
        Ok(())
    }
}

/// One measurement row: time, outputs (p) and known inputs (m, or empty for none).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sample {
    /// Data row (line `row + 1` of the file), for messages.
    pub row: usize,
    /// t_k (s).
    pub t: f64,
    /// y_k (p).
    pub y: Vec<f64>,
    /// u_k (m), empty when the data give no inputs (then u = 0).
    pub u: Vec<f64>,
}

/// A parsed, sampling-checked measurement file.
#[derive(Clone, Debug, PartialEq)]
pub struct Measurements {
    /// The rows in order.
    pub rows: Vec<Sample>,
}

/// Parses a whole measurement CSV for `spec` (header, finite numbers, uniform sampling at the
/// spec's period). Blank lines are skipped; data row r is line r + 1 of the text.
pub fn parse_measurements(text: &str, spec: &ObserverSpec) -> Result<Measurements, ObserveError> {
    let mut lines = text.lines();
    let header = lines.next().ok_or(ObserveError::Empty)?;
    let cols = Columns::parse(header, spec)?;
    let mut clock = Clock::new(spec);
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let mut s = Sample::default();
        cols.parse_row(line, i + 1, &mut s)?;
        clock.check(s.row, s.t)?;
        rows.push(s);
    }
    if rows.is_empty() {
        return Err(ObserveError::Empty);
    }
    Ok(Measurements { rows })
}

/// The uniform-sampling check, one row at a time.
#[derive(Clone, Debug)]
pub struct Clock {
    h: f64,
    t0: Option<f64>,
    k: usize,
}

impl Clock {
    /// A clock at the spec's sample period.
    pub fn new(spec: &ObserverSpec) -> Self {
        Clock {
            h: spec.sample_period.to_f64(),
            t0: None,
            k: 0,
        }
    }

    /// Checks that `t` of data row `row` is t_0 + k·h within the tolerance (the first row
    /// sets t_0) and advances k.
    pub fn check(&mut self, row: usize, t: f64) -> Result<(), ObserveError> {
        let t0 = *self.t0.get_or_insert(t);
        let expected = t0 + self.k as f64 * self.h;
        let tolerance = SAMPLING_TOLERANCE * t.abs().max(1.0);
        if (t - expected).abs() > tolerance {
            return Err(ObserveError::Sampling {
                row,
                t,
                k: self.k,
                expected,
                h: self.h,
                tolerance,
            });
        }
        self.k += 1;
        Ok(())
    }
}

/// Why a row is inconsistent.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Inconsistency {
    /// C_o·[x] and y_o − [η] are disjoint; `gap` is a lower bound (interval layer) on the
    /// distance between them.
    Output {
        /// Output index (1-based, as in the header's `y` columns).
        output: usize,
        /// The measurement.
        y: f64,
        /// The enclosure of C_o·[x] (`lo`, `hi`).
        predicted: (f64, f64),
        /// Lower bound on the distance between C_o·[x] and y_o − [η].
        gap: f64,
    },
    /// The error-hull and Metzler envelopes do not meet.
    EnvelopesDisjoint,
}

impl std::fmt::Display for Inconsistency {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Inconsistency::Output {
                output,
                y,
                predicted,
                gap,
            } => write!(
                f,
                "y{output} = {y} is at least {gap:e} outside C·[x] + [eta] \
                 (C·[x] = [{}, {}])",
                predicted.0, predicted.1
            ),
            Inconsistency::EnvelopesDisjoint => {
                f.write_str("the error-hull and Metzler envelopes do not meet")
            }
        }
    }
}

/// One envelope row: σ(t_k) ∈ [lo, hi] (certified while every earlier row was consistent).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvelopeRow {
    /// Data row (as in the [`Sample`]).
    pub row: usize,
    /// t_k.
    pub t: f64,
    /// Lower ends (n).
    pub lo: Vec<f64>,
    /// Upper ends (n).
    pub hi: Vec<f64>,
    /// A box containing σ(t) on [t_k, t_{k+1}] (`lo`, `hi` per state).
    pub period: Vec<(f64, f64)>,
    /// `None` when the row is consistent, else why not.
    pub inconsistency: Option<Inconsistency>,
}

impl EnvelopeRow {
    /// `true` when the row is consistent.
    pub fn consistent(&self) -> bool {
        self.inconsistency.is_none()
    }
}

/// The streaming runner: one [`Observe::push`] per measurement row.
#[derive(Clone, Debug)]
pub struct Observe {
    obs: TightObserver,
    state: TightState,
    delta: Vec<Interval>,
    c: Vec<Vec<Interval>>,
    noise: Vec<Interval>,
    zero_u: Vec<f64>,
    clock: Clock,
    rows: usize,
    first: Option<(usize, f64, Inconsistency)>,
    inconsistent_rows: usize,
}

impl Observe {
    /// Certifies `spec` and builds its tight observer at σ(t_0) ∈ `bounds.initial`. Fails when
    /// the error hull of the spec's gain is not certified.
    pub fn new(spec: &ObserverSpec) -> Result<Self, ObserveError> {
        let cert = certify(spec);
        let not = |why: String| ObserveError::NotCertified { why };
        let hull = cert.hull.clone().ok_or_else(|| {
            not("the error hull of the gain is not certified (run gtrack certify)".into())
        })?;
        let hull = HullObserver::new(hull, DeltaMode::Constant).map_err(|e| not(e.to_string()))?;
        let metzler = match &cert.design {
            Some(d) => Some(
                Observer::new(
                    &ObserverMatrices {
                        a: &spec.a,
                        b: &spec.b,
                        c: &spec.c,
                        l: &d.l,
                        g: &d.g,
                        h: &spec.sample_period,
                        noise: &spec.noise,
                    },
                    Formulas::CERTIFIED,
                )
                .map_err(|e| not(e.to_string()))?,
            ),
            None => None,
        };
        let obs = TightObserver::new(hull, metzler).map_err(|e| not(e.to_string()))?;
        let state = obs.initial_state(&spec.initial);
        let hull_of =
            |lo: &Rational, hi: &Rational| from_rational(lo).convex_hull(from_rational(hi));
        let delta: Vec<Interval> = (spec.disturbance.lower.iter())
            .zip(&spec.disturbance.upper)
            .map(|(l, u)| hull_of(l, u))
            .collect();
        let noise: Vec<Interval> = (spec.noise.lower.iter())
            .zip(&spec.noise.upper)
            .map(|(l, u)| hull_of(l, u))
            .collect();
        let c: Vec<Vec<Interval>> = (0..spec.c.rows())
            .map(|o| {
                (0..spec.n())
                    .map(|i| from_rational(&spec.c[(o, i)]))
                    .collect()
            })
            .collect();
        Ok(Observe {
            obs,
            state,
            delta,
            c,
            noise,
            zero_u: vec![0.0; spec.b.cols()],
            clock: Clock::new(spec),
            rows: 0,
            first: None,
            inconsistent_rows: 0,
        })
    }

    /// State dimension n.
    pub fn n(&self) -> usize {
        self.c.first().map_or(0, Vec::len)
    }

    /// Processes the next row: checks its sampling, reports the envelope of σ(t_k) predicted
    /// before y_k with the row's consistency, then steps the observer with y_k and u_k.
    pub fn push(&mut self, s: &Sample) -> Result<EnvelopeRow, ObserveError> {
        let row = s.row;
        self.clock.check(row, s.t)?;
        let n = self.n();
        let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
        self.obs.bounds(&self.state, &mut lo, &mut hi);
        let inconsistency = self.check(&lo, &hi, &s.y);
        let u = if s.u.is_empty() { &self.zero_u } else { &s.u };
        self.obs
            .step(&mut self.state, &s.y, u, &self.delta)
            .map_err(|e| ObserveError::Step {
                row,
                why: e.to_string(),
            })?;
        let period = (self.obs.period_enclosure(&self.state).iter())
            .map(|i| (i.inf(), i.sup()))
            .collect();
        self.rows += 1;
        if let Some(why) = &inconsistency {
            self.inconsistent_rows += 1;
            if self.first.is_none() {
                self.first = Some((row, s.t, why.clone()));
            }
        }
        Ok(EnvelopeRow {
            row,
            t: s.t,
            lo,
            hi,
            period,
            inconsistency,
        })
    }

    /// The first output whose C_o·[lo, hi] misses y_o − [η_o], or the two envelopes'
    /// disjointness (interval layer).
    fn check(&self, lo: &[f64], hi: &[f64], y: &[f64]) -> Option<Inconsistency> {
        if !self.obs.consistent(&self.state, None) {
            return Some(Inconsistency::EnvelopesDisjoint);
        }
        let x: Vec<Interval> = lo
            .iter()
            .zip(hi)
            .map(|(l, h)| Interval::try_from((*l, *h)).unwrap_or(Interval::ENTIRE))
            .collect();
        for (o, (row, yo)) in self.c.iter().zip(y).enumerate() {
            let cx = row
                .iter()
                .zip(&x)
                .fold(point(0.0), |acc, (c, xi)| acc + *c * *xi);
            let meas = point(*yo) - self.noise[o];
            if cx.intersection(meas).is_empty() {
                let gap = (point(cx.inf()) - point(meas.sup()))
                    .inf()
                    .max((point(meas.inf()) - point(cx.sup())).inf());
                return Some(Inconsistency::Output {
                    output: o + 1,
                    y: *yo,
                    predicted: (cx.inf(), cx.sup()),
                    gap,
                });
            }
        }
        None
    }

    /// Rows processed so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The first inconsistent row: (row, t, why). Rows after it certify nothing.
    pub fn first_inconsistency(&self) -> Option<&(usize, f64, Inconsistency)> {
        self.first.as_ref()
    }

    /// How many rows were inconsistent.
    pub fn inconsistent_rows(&self) -> usize {
        self.inconsistent_rows
    }
}

/// Runs the observer over parsed measurements.
pub fn observe(spec: &ObserverSpec, data: &Measurements) -> Result<Vec<EnvelopeRow>, ObserveError> {
    let mut run = Observe::new(spec)?;
    data.rows.iter().map(|s| run.push(s)).collect()
}

/// Writes the envelope CSV header: `t`, `x1_lo, x1_hi, …`, with `between` the period-box
/// columns `x1_period_lo, x1_period_hi, …`, then `consistent`.
pub fn write_header(w: &mut impl Write, n: usize, between: bool) -> std::io::Result<()> {
    let mut line = String::from("t");
    for i in 1..=n {
        line.push_str(&format!(",x{i}_lo,x{i}_hi"));
    }
    if between {
        for i in 1..=n {
            line.push_str(&format!(",x{i}_period_lo,x{i}_period_hi"));
        }
    }
    line.push_str(",consistent");
    writeln!(w, "{line}")
}

/// Writes one envelope row (binary64 values in their shortest round-trip form, so the
/// written bounds are exactly the computed ones).
pub fn write_row(w: &mut impl Write, r: &EnvelopeRow, between: bool) -> std::io::Result<()> {
    let mut line = format!("{}", r.t);
    for (l, h) in r.lo.iter().zip(&r.hi) {
        line.push_str(&format!(",{l},{h}"));
    }
    if between {
        for (l, h) in &r.period {
            line.push_str(&format!(",{l},{h}"));
        }
    }
    line.push_str(if r.consistent() { ",true" } else { ",false" });
    writeln!(w, "{line}")
}

/// The outputs of `spec` that measure state `i` directly: those o whose row of C is the unit
/// vector eᵢ (exactly), 0-based.
fn outputs_of_state(spec: &ObserverSpec, i: usize) -> Vec<usize> {
    (0..spec.c.rows())
        .filter(|&o| (0..spec.n()).all(|j| spec.c[(o, j)] == u8::from(i == j)))
        .collect()
}

/// The envelope figure of an observed run (`gtrack observe --figure`): one panel per state
/// xᵢ with its certified lower and upper bound over time (one curve each), the measurements
/// y_o of the outputs that measure xᵢ directly (C's row o is eᵢ), and the inconsistent rows
/// marked (at the measurement where the panel has one, else at the envelope's centre).
/// `rows` and `samples` are the run's, in order (`samples[k]` produced `rows[k]`). A drawing
/// of the computed bounds, not a further claim: after the first inconsistent row the bounds
/// certify nothing (see the module documentation).
pub fn envelope_figure(
    spec: &ObserverSpec,
    rows: &[EnvelopeRow],
    samples: &[Sample],
) -> crate::report::Grid {
    use crate::report::{Color, Figure, Grid, LegendPos, Style};
    let n = spec.n();
    let t: Vec<f64> = rows.iter().map(|r| r.t).collect();
    let bad: Vec<usize> = (0..rows.len()).filter(|&k| !rows[k].consistent()).collect();
    let mut grid = Grid::new(n, 1).panel_size(720.0, 260.0).title(format!(
        "Certified envelope on {} rows ({} inconsistent)",
        rows.len(),
        bad.len()
    ));
    for i in 0..n {
        let lo: Vec<f64> = rows.iter().map(|r| r.lo[i]).collect();
        let hi: Vec<f64> = rows.iter().map(|r| r.hi[i]).collect();
        let mut fig = Figure::new(format!("x{}", i + 1))
            .x_label("t (s)")
            .y_label(format!("x{}", i + 1))
            .legend(LegendPos::Auto)
            .line(
                format!("x{}_lo", i + 1),
                &t,
                &lo,
                Style::auto().color(Color::palette(0)),
            )
            .line(
                format!("x{}_hi", i + 1),
                &t,
                &hi,
                Style::auto().color(Color::palette(1)),
            );
        let measured = outputs_of_state(spec, i);
        for &o in &measured {
            let y: Vec<f64> = samples.iter().map(|s| s.y[o]).collect();
            fig = fig.points(
                format!("y{} (measured)", o + 1),
                &t,
                &y,
                Style::auto()
                    .color(Color(90, 90, 90))
                    .marker(1.2)
                    .opacity(0.6),
            );
        }
        if !bad.is_empty() {
            let at = |k: usize| match measured.first() {
                Some(&o) => samples[k].y[o],
                None => 0.5 * (rows[k].lo[i] + rows[k].hi[i]),
            };
            let bt: Vec<f64> = bad.iter().map(|&k| t[k]).collect();
            let by: Vec<f64> = bad.iter().map(|&k| at(k)).collect();
            fig = fig.points(
                "inconsistent row",
                &bt,
                &by,
                Style::auto().color(Color(214, 39, 40)).marker(4.0),
            );
        }
        grid = grid.push(fig);
    }
    grid
}

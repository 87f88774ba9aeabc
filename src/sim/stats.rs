//! Figures of a run's log that a reader compares across runs: the median envelope widths after
//! the initial transient and the fraction of samples whose heading enclosure carries
//! information. They describe float logs of certified enclosures; they are statistics, not
//! certified numbers themselves.

use super::closed_loop::Sample;

/// Median widths over the selected samples (m, m/s, rad, m/s²).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MedianWidths {
    /// Position x.
    pub x: f64,
    /// Velocity ẋ.
    pub xdot: f64,
    /// Position y.
    pub y: f64,
    /// Velocity ẏ.
    pub ydot: f64,
    /// Heading enclosure (∞ or ≥ 2π means uninformative).
    pub theta: f64,
    /// Speed enclosure.
    pub v: f64,
    /// Lumped uncertainty Δ_x enclosure.
    pub delta_x: f64,
    /// Lumped uncertainty Δ_y enclosure.
    pub delta_y: f64,
}

/// The log figures of one run over t ≥ `from`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LogStats {
    /// The start of the window (s).
    pub from: f64,
    /// Samples in the window.
    pub samples: usize,
    /// The median widths in the window.
    pub median_width: MedianWidths,
    /// Fraction of the window's samples whose heading enclosure is narrower than 2π.
    pub heading_informative_fraction: f64,
    /// Fraction of the window's samples whose speed enclosure is bounded.
    pub speed_informative_fraction: f64,
}

/// The start of the window the reports use: after the initial transient, whose widths are
/// those of the initial boxes.
pub const STATS_FROM: f64 = 1.0;

/// The median of `v` (the mean of the two middle values for an even count; NaN sorts last
/// under IEEE 754 total order, so it only shows when most values are NaN). `None` if empty.
pub fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// The figures of `log` over t ≥ `from`; `None` when no sample lies in the window.
pub fn log_stats(log: &[Sample], from: f64) -> Option<LogStats> {
    let sel: Vec<&Sample> = log.iter().filter(|s| s.t >= from).collect();
    let width = |f: &dyn Fn(&Sample) -> [f64; 2]| {
        median(
            sel.iter()
                .map(|s| {
                    let [lo, hi] = f(s);
                    hi - lo
                })
                .collect(),
        )
    };
    let env = |i: usize| move |s: &Sample| [s.env_lo[i], s.env_hi[i]];
    let median_width = MedianWidths {
        x: width(&env(0))?,
        xdot: width(&env(1))?,
        y: width(&env(2))?,
        ydot: width(&env(3))?,
        theta: width(&|s| s.theta)?,
        v: width(&|s| s.speed)?,
        delta_x: width(&|s| s.delta_x)?,
        delta_y: width(&|s| s.delta_y)?,
    };
    let fraction =
        |f: &dyn Fn(&Sample) -> bool| sel.iter().filter(|s| f(s)).count() as f64 / sel.len() as f64;
    Some(LogStats {
        from,
        samples: sel.len(),
        median_width,
        heading_informative_fraction: fraction(&|s| s.theta_informative),
        speed_informative_fraction: fraction(&|s| s.speed_informative),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(vec![4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(Vec::new()), None);
    }

    #[test]
    fn stats_use_only_the_window_and_count_informative_samples() {
        let row = |t: f64, w: f64, informative: bool| Sample {
            t,
            env_lo: [0.0; 4],
            env_hi: [w, 2.0 * w, 3.0 * w, 4.0 * w],
            theta: [0.0, if informative { 1.0 } else { 7.0 }],
            theta_informative: informative,
            speed_informative: true,
            ..Sample::default()
        };
        // The transient sample (t < 1) is wide and would move every median if counted.
        let log = [
            row(0.5, 100.0, false),
            row(1.0, 1.0, true),
            row(1.5, 2.0, true),
            row(2.0, 3.0, false),
        ];
        let s = log_stats(&log, 1.0).expect("three samples");
        assert_eq!(s.samples, 3);
        assert_eq!(s.median_width.x, 2.0);
        assert_eq!(s.median_width.ydot, 8.0);
        assert_eq!(s.median_width.theta, 1.0);
        assert!((s.heading_informative_fraction - 2.0 / 3.0).abs() < 1e-15);
        assert_eq!(s.speed_informative_fraction, 1.0);
        assert!(log_stats(&log, 3.0).is_none());
    }
}

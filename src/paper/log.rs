//! The CSV log of one closed-loop run: one row per sample t_k, the columns of [`COLUMNS`]
//! (name, unit, meaning), documented for users in `docs/log-format.md`.

use super::PaperError;
use crate::report::Csv;
use crate::sim::Sample;
use std::path::Path;

/// A log column: its name, its unit, and how it is read from a sample.
struct Column {
    name: &'static str,
    unit: &'static str,
    value: fn(&Sample) -> f64,
}

const fn col(name: &'static str, unit: &'static str, value: fn(&Sample) -> f64) -> Column {
    Column { name, unit, value }
}

fn flag(b: bool) -> f64 {
    f64::from(u8::from(b))
}

/// Every column of the log in order (the first 32 are the columns of earlier versions).
const COLUMNS: [Column; 58] = [
    col("t", "s", |s| s.t),
    col("x", "m", |s| s.truth[0]),
    col("y", "m", |s| s.truth[1]),
    col("v", "m/s", |s| s.truth[2]),
    col("theta", "rad", |s| s.truth[3]),
    col("xdot", "m/s", |s| s.truth_vel[0]),
    col("ydot", "m/s", |s| s.truth_vel[1]),
    col("x_ref", "m", |s| s.reference[0]),
    col("y_ref", "m", |s| s.reference[1]),
    col("xdot_ref", "m/s", |s| s.reference[2]),
    col("ydot_ref", "m/s", |s| s.reference[3]),
    col("x_lo", "m", |s| s.env_lo[0]),
    col("x_hi", "m", |s| s.env_hi[0]),
    col("xdot_lo", "m/s", |s| s.env_lo[1]),
    col("xdot_hi", "m/s", |s| s.env_hi[1]),
    col("y_lo", "m", |s| s.env_lo[2]),
    col("y_hi", "m", |s| s.env_hi[2]),
    col("ydot_lo", "m/s", |s| s.env_lo[3]),
    col("ydot_hi", "m/s", |s| s.env_hi[3]),
    col("theta_lo", "rad", |s| s.theta[0]),
    col("theta_hi", "rad", |s| s.theta[1]),
    col("v_lo", "m/s", |s| s.speed[0]),
    col("v_hi", "m/s", |s| s.speed[1]),
    col("u1", "m/s^2", |s| s.u[0]),
    col("u2", "rad/s", |s| s.u[1]),
    col("delta_x_lo", "m/s^2", |s| s.delta_x[0]),
    col("delta_x_hi", "m/s^2", |s| s.delta_x[1]),
    col("delta_y_lo", "m/s^2", |s| s.delta_y[0]),
    col("delta_y_hi", "m/s^2", |s| s.delta_y[1]),
    col("margin", "m or m/s", |s| s.margin),
    col("theta_v_ok", "0/1", |s| flag(s.theta_v_ok)),
    col("saturated", "0/1", |s| flag(s.saturated)),
    col("theta_informative", "0/1", |s| flag(s.theta_informative)),
    col("v_informative", "0/1", |s| flag(s.speed_informative)),
    col("ground_speed", "m/s", |s| s.ground_speed),
    col("ground_speed_lo", "m/s", |s| s.ground_speed_enc[0]),
    col("ground_speed_hi", "m/s", |s| s.ground_speed_enc[1]),
    col("y_meas_x", "m", |s| s.y_meas[0]),
    col("y_meas_y", "m", |s| s.y_meas[1]),
    col("x_hat", "m", |s| s.estimate[0]),
    col("xdot_hat", "m/s", |s| s.estimate[1]),
    col("y_hat", "m", |s| s.estimate[2]),
    col("ydot_hat", "m/s", |s| s.estimate[3]),
    col("theta_hat", "rad", |s| s.estimate[4]),
    col("x_period_lo", "m", |s| s.period_lo[0]),
    col("x_period_hi", "m", |s| s.period_hi[0]),
    col("xdot_period_lo", "m/s", |s| s.period_lo[1]),
    col("xdot_period_hi", "m/s", |s| s.period_hi[1]),
    col("y_period_lo", "m", |s| s.period_lo[2]),
    col("y_period_hi", "m", |s| s.period_hi[2]),
    col("ydot_period_lo", "m/s", |s| s.period_lo[3]),
    col("ydot_period_hi", "m/s", |s| s.period_hi[3]),
    col("x_width", "m", |s| s.env_hi[0] - s.env_lo[0]),
    col("xdot_width", "m/s", |s| s.env_hi[1] - s.env_lo[1]),
    col("y_width", "m", |s| s.env_hi[2] - s.env_lo[2]),
    col("ydot_width", "m/s", |s| s.env_hi[3] - s.env_lo[3]),
    col("theta_width", "rad", |s| s.theta[1] - s.theta[0]),
    col("v_width", "m/s", |s| s.speed[1] - s.speed[0]),
];

/// The (name, unit) of every column, in order: the schema of [`write_log`].
pub fn log_schema() -> Vec<(&'static str, &'static str)> {
    COLUMNS.iter().map(|c| (c.name, c.unit)).collect()
}

/// Writes one run's log as CSV (atomically; columns and units in [`log_schema`]).
pub fn write_log(path: &Path, log: &[Sample]) -> Result<(), PaperError> {
    let names: Vec<&str> = COLUMNS.iter().map(|c| c.name).collect();
    let mut csv = Csv::new(&names);
    let mut row = [0.0; COLUMNS.len()];
    for s in log {
        for (v, c) in row.iter_mut().zip(&COLUMNS) {
            *v = (c.value)(s);
        }
        csv.push_f64(&row)?;
    }
    csv.write(path)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_every_column_has_a_unit() {
        let schema = log_schema();
        let mut names: Vec<&str> = schema.iter().map(|(n, _)| *n).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), schema.len());
        assert!(schema.iter().all(|(_, u)| !u.is_empty()));
    }

    #[test]
    fn columns_read_the_field_they_name() {
        let s = Sample {
            t: 0.25,
            y_meas: [1.5, -2.5],
            estimate: [1.0, 2.0, 3.0, 4.0, 5.0],
            period_lo: [-1.0, -2.0, -3.0, -4.0],
            period_hi: [1.0, 2.0, 3.0, 4.0],
            env_lo: [0.0, 0.0, 1.0, 0.0],
            env_hi: [0.5, 0.0, 3.0, 0.0],
            theta_informative: true,
            ..Sample::default()
        };
        let get = |name: &str| {
            let c = COLUMNS.iter().find(|c| c.name == name).expect(name);
            (c.value)(&s)
        };
        assert_eq!(get("y_meas_y"), -2.5);
        assert_eq!(get("theta_hat"), 5.0);
        assert_eq!(get("ydot_period_lo"), -4.0);
        assert_eq!(get("y_width"), 2.0);
        assert_eq!(get("theta_informative"), 1.0);
        assert_eq!(get("v_informative"), 0.0);
    }
}

//! The per-grid-time bounds of a tube outcome as CSV (`gtrack tube --trace`): what the
//! argument carried at each t_k and what each period's Δ and command bounds were, so a user
//! can see where the bound grows.

use super::{TubeOutcome, TubeState};

/// The columns of [`trace_csv`], in order (units in the names).
pub const TRACE_COLUMNS: [&str; 22] = [
    "t_s",
    "rho_x_m",
    "rho_y_m",
    "e_vel_x_mps",
    "e_vel_y_mps",
    "eps_x_m",
    "eps_vel_x_mps",
    "eps_y_m",
    "eps_vel_y_mps",
    "feedback_x_mps2",
    "feedback_y_mps2",
    "heading_width_bound_rad",
    "heading_filter_error_rad",
    "speed_lo_mps",
    "speed_hi_mps",
    "command_bound_mps2",
    "delta_rotation_mps2",
    "delta_slip_mps2",
    "delta_disturbance_mps2",
    "delta_bound_x_mps2",
    "delta_bound_y_mps2",
    "period_reported",
];

fn state_fields(st: &TubeState) -> [f64; 14] {
    [
        st.e[0][0],
        st.e[1][0],
        st.e[0][1],
        st.e[1][1],
        st.eps[0][0],
        st.eps[0][1],
        st.eps[1][0],
        st.eps[1][1],
        st.kq[0],
        st.kq[1],
        st.theta_width,
        st.psi,
        st.v[0],
        st.v[1],
    ]
}

/// One row per grid time t_k = k·`h` of `o.tube` (the bounds at t_k) with the bounds of the
/// period that starts there (`period_reported` = 0 and empty period columns for the last
/// grid time, whose period the argument did not reach or which ends the horizon). Numbers in
/// shortest round-trip form, so the written bounds are the computed ones.
pub fn trace_csv(o: &TubeOutcome, h: f64) -> String {
    let mut out = TRACE_COLUMNS.join(",");
    out.push('\n');
    for (k, st) in o.tube.iter().enumerate() {
        let mut row: Vec<String> = vec![format!("{}", k as f64 * h)];
        row.extend(state_fields(st).iter().map(|x| format!("{x}")));
        match o.periods.get(k) {
            Some(p) => {
                let d = &p.delta;
                row.extend(
                    [
                        p.command,
                        d.rotation,
                        d.slip,
                        d.disturbance,
                        p.delta_bound[0],
                        p.delta_bound[1],
                    ]
                    .iter()
                    .map(|x| format!("{x}")),
                );
                row.push("1".into());
            }
            None => {
                row.extend(std::iter::repeat_n(String::new(), 6));
                row.push("0".into());
            }
        }
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

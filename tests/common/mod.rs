//! Helpers shared by the integration tests that run the `gtrack` binary.

use std::process::Command;

/// Runs `gtrack` with `args`: exit code (−1 when killed by a signal), stdout, stderr.
pub fn gtrack(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gtrack"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

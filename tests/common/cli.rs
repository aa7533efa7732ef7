//! Running the `spheroflow` binary as a user does (tests/outputs.rs, tests/bench_tiling.rs).

use std::process::Command;

/// Run `spheroflow` with `args`: whether it succeeded, and what it wrote to stdout and stderr.
pub fn spheroflow(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_spheroflow"))
        .args(args)
        .output()
        .expect("spheroflow starts");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

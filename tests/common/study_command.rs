//! Running `spheroflow study` and reading a finished run's marker (tests/study.rs,
//! tests/slurm.rs).

use spheroflow::commands::study::DoneMarker;
use std::path::Path;
use std::process::{Command, Output};

/// Run `spheroflow study FILE --out OUT ARGS...`.
pub fn study(file: &Path, out: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spheroflow"))
        .arg("study")
        .arg(file)
        .arg("--out")
        .arg(out)
        .args(args)
        .output()
        .expect("the binary starts")
}

/// The `done.ron` a finished run left in `folder`.
pub fn marker(folder: &Path) -> DoneMarker {
    ron::from_str(&std::fs::read_to_string(folder.join("done.ron")).unwrap()).unwrap()
}

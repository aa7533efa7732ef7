//! A command started as several processes by a launcher (`mpirun -np N`, `srun -n N`) that would
//! only run N copies of itself is refused before it writes anything, by the first process only.
//! The launcher is stood in for by the variables Open MPI's `mpirun` sets for each process.

use std::process::{Command, Output};

/// `spheroflow ARGS` as process `rank` of `size` started by mpirun.
fn as_process(rank: usize, size: usize, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spheroflow"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .env("OMPI_COMM_WORLD_RANK", rank.to_string())
        .env("OMPI_COMM_WORLD_SIZE", size.to_string())
        .output()
        .expect("spheroflow starts")
}

/// A study on 3 processes would be three studies into one folder: the first process refuses it
/// with the reason and what to do, the others say nothing, all fail, and no folder is made.
#[test]
fn a_study_started_as_several_processes_is_refused_by_the_first() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    let args = ["study", "scenarios/paper/study_tiny.ron", "--out", out.to_str().unwrap()];
    let first = as_process(0, 3, &args);
    let stderr = String::from_utf8_lossy(&first.stderr);
    assert!(!first.status.success());
    assert!(stderr.contains("`spheroflow study` was started as 3 processes"), "{stderr}");
    assert!(stderr.contains("only `run` and `bench` split one bed over processes"), "{stderr}");
    let second = as_process(2, 3, &args);
    assert!(!second.status.success());
    assert!(second.stderr.is_empty(), "{}", String::from_utf8_lossy(&second.stderr));
    assert!(!out.exists(), "nothing is written");
}

/// One process is any run: the variables of a launcher that started only this one change nothing.
#[test]
fn one_launched_process_runs_as_any_other() {
    let out = as_process(0, 1, &["check", "scenarios/settle_small.ron"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// Without MPI in the build, `run` on two processes would be two copies of one run writing into
/// one folder: refused, naming the feature that splits the bed.
#[cfg(not(feature = "mpi"))]
#[test]
fn a_run_of_a_build_without_mpi_on_two_processes_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let first = as_process(0, 2, &["run", "scenarios/settle_small.ron", "--out", out.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&first.stderr);
    assert!(!first.status.success());
    assert!(stderr.contains("this build has no MPI"), "{stderr}");
    assert!(stderr.contains("--features mpi"), "{stderr}");
    assert!(!out.exists(), "nothing is written");
}

//! One bed over several MPI processes (issue 14; `cargo test --features mpi --test mpi`, with
//! Debian's OpenMPI): `mpirun -np N spheroflow run` must give the serial run's final state bit
//! for bit, and the same log, whatever N. The reference is the serial run of the same binary:
//! a decomposed bed sums every contact in the whole bed's order
//! (`spheroflow_systems::decomposed_bed`), so any difference at all is a defect, and the
//! comparison is exact. Each bed is also split over a process count whose blocks are unequal in
//! x and y, and oversubscribed on a two-core machine (the state cannot depend on the timing).
#![cfg(feature = "mpi")]

use std::path::Path;
use std::process::{Command, Output};

fn spheroflow() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spheroflow"))
}

/// `mpirun -np N spheroflow ARGS`, allowed to run as root (a CI container) and to put more
/// processes than cores on the machine.
fn mpirun(n: usize) -> Command {
    let mut c = Command::new("mpirun");
    c.args(["--oversubscribe", "-np", &n.to_string(), env!("CARGO_BIN_EXE_spheroflow")])
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1");
    c
}

fn hash_of(output: &Output) -> String {
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&output.stderr));
    stdout
        .lines()
        .find_map(|l| l.strip_prefix("final state hash "))
        .unwrap_or_else(|| panic!("no hash in {stdout}"))
        .to_string()
}

/// Run `scenario` with `set` into `out`: on one process (`None`) or under mpirun on `n`.
fn run(processes: Option<usize>, scenario: &str, set: &[&str], out: &Path) -> String {
    let mut c = match processes {
        Some(n) => mpirun(n),
        None => spheroflow(),
    };
    c.current_dir(env!("CARGO_MANIFEST_DIR")).arg("run").arg(scenario);
    for s in set {
        c.args(["--set", s]);
    }
    hash_of(&c.args(["--threads", "1", "--out"]).arg(out).output().expect("the run starts"))
}

/// `spheroflow run` on 1 process and under mpirun on each of `counts`: equal final states and
/// logs.
fn same_on(counts: &[usize], scenario: &str, set: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let serial = dir.path().join("serial");
    let reference = run(None, scenario, set, &serial);
    let log = std::fs::read_to_string(serial.join("log.csv")).unwrap();
    for &n in counts {
        let out = dir.path().join(format!("np{n}"));
        assert_eq!(run(Some(n), scenario, set, &out), reference, "{scenario} on {n} processes");
        assert_eq!(
            std::fs::read_to_string(out.join("log.csv")).unwrap(),
            log,
            "log of {scenario} on {n} processes"
        );
    }
}

/// The README's settling bed, 3 000 rods dropped into a 0.06 m box, for 0.05 s (5 000 steps,
/// about 20 neighbour builds with particles moving between blocks): on 2 (2 × 1 blocks), 3
/// (3 × 1) and 4 (2 × 2) processes.
#[test]
fn a_settling_bed_gives_the_serial_bits_on_two_three_and_four_processes() {
    same_on(&[2, 3, 4], "scenarios/settle_small.ron", &["end_time=0.05"]);
}

/// The CI study's 300 rods with the paper's gas (3 × 3 × 12 cells, k–ε), 0.03 s: each process
/// maps and drags the rods it owns and the processes add their cell sums exactly, so the gas every
/// process solves, and the run, keep the serial bits.
#[test]
fn a_fluidised_bed_gives_the_serial_bits_on_two_and_four_processes() {
    same_on(
        &[2, 4],
        "scenarios/paper/bed_tiny.ron",
        &[
            "end_time=0.03",
            "gas=Some(GasSpec(cell_size: 0.015, inflow_velocity: 2.89, time_step: 1.0e-4))",
        ],
    );
}

/// Five processes would cut the 0.06 m box into blocks 12 mm wide (5 × 1 or 1 × 5), thinner
/// than the rods' 13.5 mm reach (L + 3 skin): refused before the run, with both numbers, and
/// nothing already in the output folder (a finished run's log and checkpoint) lost or changed.
#[test]
fn too_many_processes_for_the_box_are_refused_with_the_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    run(None, "scenarios/settle_small.ron", &["end_time=0.01"], &out);
    let files = ["log.csv", "final.ckpt", "scenario.ron"];
    let before: Vec<Vec<u8>> = files.iter().map(|f| std::fs::read(out.join(f)).unwrap()).collect();
    let output = mpirun(5)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["run", "scenarios/settle_small.ron", "--threads", "1", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "{stderr}");
    assert!(
        stderr.contains("5 processes cannot split this box") && stderr.contains("1.2000e-2") && stderr.contains("1.3500e-2"),
        "{stderr}"
    );
    for (file, before) in files.iter().zip(before) {
        assert_eq!(std::fs::read(out.join(file)).unwrap(), before, "the refused run changed {file}");
    }
}

/// A run stopped on some number of processes continues on another, bit for bit as if it had not
/// stopped: its checkpoint holds the list the whole bed would hold on one process (made again
/// from the last build), and each process takes its part. The settling bed to 0.1 s uninterrupted
/// on one process is the reference; the same bed run to 0.05 s and continued to 0.1 s must reach
/// its final state from 4 processes continued on 2, from 1 on 3, and from 2 on 1.
#[test]
fn a_run_continues_on_another_number_of_processes_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = "scenarios/settle_small.ron";
    let reference = run(None, scenario, &["end_time=0.1"], &dir.path().join("whole"));
    for (before, after) in [(Some(4), Some(2)), (None, Some(3)), (Some(2), None)] {
        let out = dir.path().join(format!("{before:?}_{after:?}"));
        run(before, scenario, &["end_time=0.05"], &out);
        let mut c = match after {
            Some(n) => mpirun(n),
            None => spheroflow(),
        };
        c.current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(["run", scenario, "--set", "end_time=0.1", "--threads", "1", "--resume"])
            .arg(&out);
        assert_eq!(
            hash_of(&c.output().unwrap()),
            reference,
            "stopped on {before:?} processes, continued on {after:?}"
        );
    }
}

/// The same with the gas, stopped between two coupling steps (0.02053 s is step 2053; the gas
/// steps every 10): the checkpoint must hold every rod's hydrodynamic force as the process that
/// evaluated it at step 2050 left it, though rods have migrated since.
#[test]
fn a_fluidised_run_continues_between_couplings_on_another_number_of_processes() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = "scenarios/paper/bed_tiny.ron";
    let gas = "gas=Some(GasSpec(cell_size: 0.015, inflow_velocity: 2.89, time_step: 1.0e-4))";
    let reference = run(None, scenario, &["end_time=0.03", gas], &dir.path().join("whole"));
    let out = dir.path().join("four_then_two");
    run(Some(4), scenario, &["end_time=0.02053", gas], &out);
    let mut c = mpirun(2);
    c.current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "run",
            scenario,
            "--set",
            "end_time=0.03",
            "--set",
            gas,
            "--threads",
            "1",
            "--resume",
        ])
        .arg(&out);
    assert_eq!(hash_of(&c.output().unwrap()), reference, "stopped on 4 processes, continued on 2");
}

/// SIGUSR1 to mpirun (which passes it on to every process; a batch job asks for it before its time
/// runs out) stops all the processes at one step with one checkpoint and one message, and the run
/// continued from it on one process ends in the uninterrupted run's state.
#[test]
fn a_signal_stops_every_process_at_one_step_with_a_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = "scenarios/settle_small.ron";
    let reference = run(None, scenario, &["end_time=0.15"], &dir.path().join("whole"));
    let out = dir.path().join("stopped");
    let child = mpirun(2)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["run", scenario, "--set", "end_time=0.15", "--threads", "1", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("mpirun starts");
    // Once the run has logged a few lines it is stepping on both processes.
    let started = std::time::Instant::now();
    while std::fs::read_to_string(out.join("log.csv")).map_or(0, |log| log.lines().count()) < 4 {
        assert!(started.elapsed().as_secs() < 60, "the run logs within a minute");
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    let signalled = Command::new("kill").args(["-USR1", &child.id().to_string()]).status().unwrap();
    assert!(signalled.success());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(128 + 10), "{stderr}");
    assert_eq!(
        stderr.matches("stopped by signal 10").count(),
        1,
        "one message, the first process's: {stderr}"
    );
    assert!(out.join("checkpoint.ckpt").exists(), "{stderr}");
    let mut c = spheroflow();
    c.current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["run", scenario, "--set", "end_time=0.15", "--threads", "1", "--resume"])
        .arg(&out);
    assert_eq!(hash_of(&c.output().unwrap()), reference, "continued on one process");
}

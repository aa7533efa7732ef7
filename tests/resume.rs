//! Runs that survive: a run killed (SIGKILL) at arbitrary moments, or stopped by SIGTERM, or
//! stopped by a full disk, and continued with `run --resume`, ends bit for bit where the run that
//! was never stopped ends — the same final state hash and byte-identical log, samples, frames,
//! collections, analyses and final checkpoint — and so does a run continued from each of several
//! kept checkpoints. The reference for "the same" is the uninterrupted run of the same binary:
//! the claim tested is exact equality, so there is no tolerance.
//!
//! The scenario is coupled (gas with k–ε, two-way) with both lift and pitching torque (Zastawny)
//! and samples the bed, so the checkpoint must carry the particles with their held hydrodynamic
//! forces, the neighbour list and contact histories, the gas and turbulence fields and the
//! analyses' running sums: leaving out any one of them changes the continued run's bits.

#[path = "common/checkpoint_file.rs"]
mod checkpoint_file;

use checkpoint_file::{CHECKPOINT_HEADER, checkpoint_file};
use spheroflow::input::parse::read_scenario;
use spheroflow::input::validate::validate;
use spheroflow::output::sample_file::{SAMPLES_FILE, SampleReader};
use spheroflow::run::checkpoint::Checkpoint;
use spheroflow::run::run_folder::{CHECKPOINT_FILE, FINAL_CHECKPOINT, KEPT_CHECKPOINTS};
use spheroflow::run::run_loop::kept_checkpoint_name;
use spheroflow::run::simulation::Simulation;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

/// 300 paper rods fluidised by the paper's gas with lift and torque for `end_time`, sampled
/// every 0.002 s from 0.004 s, a frame every 0.01 s, a checkpoint every `checkpoint` s.
fn scenario(end_time: f64, checkpoint: f64, keep: bool) -> String {
    format!(
        "Scenario(
    domain: DomainSpec(size: (0.045, 0.045, 0.18)),
    particles: ParticleSpec(
        shape: Spherocylinder(length: 0.012, diameter: 0.003),
        density: 1395.0,
        creation: RandomInsertion(count: 300, seed: 3, region: Some(RegionSpec(min: (0.0, 0.0, 0.0), max: (0.045, 0.045, 0.09)))),
    ),
    contact: ContactSpec(normal_stiffness: 1.0e4, restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    wall_contact: ContactSpec(normal_stiffness: 1.0e4, restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    rolling: Epsd2,
    time_step: 1.0e-5,
    end_time: {end_time},
    output: OutputSpec(vtk_interval: Some(0.01), log_interval: 0.001, sampling: Some(SamplingSpec(interval: 0.002, start: 0.004)),
        checkpoint_interval: Some({checkpoint}), keep_checkpoints: {keep}),
    gas: Some(GasSpec(cell_size: 0.015, inflow_velocity: 2.89, time_step: 1.0e-4, forces: (lift: Some((closure: Zastawny(()))), pitching_torque: Some((closure: Zastawny(())))))),
)
"
    )
}

fn binary() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spheroflow"))
}

fn write_scenario(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("coupled.ron");
    std::fs::write(&path, text).unwrap();
    path
}

/// `spheroflow run SCENARIO` with `args`, waited for.
fn run(scenario: &Path, args: &[&str]) -> Output {
    binary().arg("run").arg(scenario).args(args).output().unwrap()
}

/// The final state hash a successful run printed.
fn hash_of(output: &Output) -> String {
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "the run fails: {}\n{stdout}",
        String::from_utf8_lossy(&output.stderr)
    );
    stdout
        .lines()
        .find_map(|l| l.strip_prefix("final state hash "))
        .unwrap_or_else(|| panic!("no hash printed: {stdout}"))
        .to_string()
}

/// Every file under `dir` (relative path → bytes), the kept checkpoints aside.
fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                if path.file_name().is_some_and(|n| n != KEPT_CHECKPOINTS) {
                    stack.push(path);
                }
            } else {
                out.push((path.strip_prefix(dir).unwrap().to_path_buf(), std::fs::read(&path).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// The run in `b` left exactly the files of the run in `a`, byte for byte.
fn assert_same_outputs(a: &Path, b: &Path) {
    let (fa, fb) = (files(a), files(b));
    let names = |f: &[(PathBuf, Vec<u8>)]| f.iter().map(|(p, _)| p.clone()).collect::<Vec<_>>();
    assert_eq!(names(&fa), names(&fb), "the two runs left different files");
    for ((name, x), (_, y)) in fa.iter().zip(&fb) {
        assert!(x == y, "{} differs between {} and {}", name.display(), a.display(), b.display());
    }
}

/// The uninterrupted run of `scenario` into `dir/run` on 2 threads, and its hash.
fn reference(scenario: &Path, dir: &Path) -> (PathBuf, String) {
    let (out, hash, _) = timed_reference(scenario, dir);
    (out, hash)
}

/// [`reference`], with its wall time.
fn timed_reference(scenario: &Path, dir: &Path) -> (PathBuf, String, Duration) {
    let out = dir.join("run");
    let start = std::time::Instant::now();
    let output = run(scenario, &["--out", out.to_str().unwrap(), "--threads", "2"]);
    (out, hash_of(&output), start.elapsed())
}

/// Wait until the run writing `out` has logged `lines` lines after its header (it is stepping,
/// so its signal handlers are in place), or has ended.
fn wait_for_log(out: &Path, lines: usize, child: &mut std::process::Child) {
    while child.try_wait().unwrap().is_none() {
        let logged = std::fs::read_to_string(out.join("log.csv")).map_or(0, |t| t.lines().count());
        if logged > lines {
            return;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// What a killed run left in `out` is whole: each file a run writes parses completely (the
/// scenario, each checkpoint by its checksum, each log line with all its columns, each XML
/// file to its closing tag, the sample file to its last whole record). Two things may be left
/// that are not outputs: temporaries of atomic writes in flight (`*.tmp`, removed by the next
/// run), and an incomplete last sample record, which the reader reports and `--resume` cuts off.
fn assert_whole(out: &Path) {
    if !out.exists() {
        return;
    }
    for entry in std::fs::read_dir(out).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if path.is_dir() || name.ends_with(".tmp") {
            continue;
        }
        let bytes = std::fs::read(&path).unwrap();
        if name.ends_with(".ckpt") {
            Checkpoint::read(&path).unwrap_or_else(|e| panic!("a killed run left a broken checkpoint: {e}"));
        } else if name == "scenario.ron" {
            read_scenario(&path).unwrap_or_else(|e| panic!("a killed run left a broken scenario: {e}"));
        } else if name == "log.csv" {
            let text = String::from_utf8(bytes).unwrap();
            assert!(text.is_empty() || text.ends_with('\n'), "log.csv ends inside a line");
            let columns = text.lines().next().map_or(0, |h| h.split(',').count());
            assert!(text.lines().all(|l| l.split(',').count() == columns), "a log line lacks columns");
        } else if name.ends_with(".vtp") || name.ends_with(".vti") || name.ends_with(".pvd") {
            assert!(bytes.trim_ascii_end().ends_with(b"</VTKFile>"), "{name} is cut short");
        } else if name == SAMPLES_FILE {
            SampleReader::open(&path).unwrap_or_else(|e| panic!("a killed run left a broken sample file: {e}"));
        }
    }
}

/// A fixed sequence of pseudo-random delays (a 64-bit LCG, so the test is the same every time)
/// between `lo` and `hi` milliseconds.
fn delays(count: usize, lo: u64, hi: u64) -> Vec<u64> {
    let mut state: u64 = 0x853c_49e6_748f_ea9b;
    (0..count)
        .map(|_| {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            lo + (state >> 33) % (hi - lo)
        })
        .collect()
}

#[test]
fn runs_killed_at_random_moments_resume_to_the_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write_scenario(dir.path(), &scenario(0.3, 0.002, false));
    let (reference, expected, wall) = timed_reference(&scenario, &dir.path().join("reference"));
    // Delays between 3 % and 12 % of the reference's wall time: twelve of them add up to less
    // than the single-threaded runs need, on a fast machine as on a slow one, so the run is
    // still going at nearly every kill.
    let wall_ms = wall.as_millis() as u64;
    let out = dir.path().join("killed").join("run");
    let mut kills = 0;
    for delay in delays(12, (wall_ms * 3 / 100).max(20), (wall_ms * 12 / 100).max(40)) {
        let mut command = binary();
        command.arg("run").arg(&scenario);
        if out.join("scenario.ron").is_file() {
            command.arg("--resume").arg(&out);
        } else {
            command.arg("--out").arg(&out);
        }
        let mut child = command
            .args(["--threads", "1"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay));
        let finished = child.try_wait().unwrap();
        if finished.is_none() {
            child.kill().unwrap();
            kills += 1;
        }
        child.wait().unwrap();
        assert_whole(&out);
        if let Some(status) = finished {
            assert!(status.success(), "a run ended by itself with {status}");
            break;
        }
    }
    assert!(
        kills >= 8,
        "only {kills} runs were still going when killed: the test kills too late"
    );
    let resumed = run(&scenario, &["--resume", out.to_str().unwrap(), "--threads", "1"]);
    assert_eq!(hash_of(&resumed), expected, "the final state after {kills} kills");
    assert_same_outputs(&reference, &out);
}

#[test]
fn a_run_continued_from_each_kept_checkpoint_ends_as_the_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write_scenario(dir.path(), &scenario(0.03, 0.005, true));
    let (reference, expected) = reference(&scenario, &dir.path().join("reference"));
    let kept: Vec<u64> = (1..=5).map(|k| k * 500).collect();
    for step in &kept {
        assert!(
            reference.join(KEPT_CHECKPOINTS).join(kept_checkpoint_name(*step)).is_file(),
            "no checkpoint of step {step}"
        );
    }
    for step in kept {
        // The reference folder as it stands, continued from the checkpoint of `step`: what was
        // written after that step is cut back and written again.
        let copy = dir.path().join(format!("from_{step}")).join("run");
        std::fs::create_dir_all(&copy).unwrap();
        for (name, bytes) in files(&reference) {
            std::fs::create_dir_all(copy.join(&name).parent().unwrap()).unwrap();
            std::fs::write(copy.join(&name), bytes).unwrap();
        }
        let source = reference.join(KEPT_CHECKPOINTS).join(kept_checkpoint_name(step));
        let checkpoint = copy.join(KEPT_CHECKPOINTS).join(kept_checkpoint_name(step));
        std::fs::create_dir_all(checkpoint.parent().unwrap()).unwrap();
        std::fs::copy(&source, &checkpoint).unwrap();
        // Remove what only a run past `step` writes, so the continued run must write it again.
        std::fs::remove_file(copy.join(FINAL_CHECKPOINT)).unwrap();
        std::fs::remove_dir_all(copy.join("analysis")).unwrap();
        for entry in std::fs::read_dir(&copy).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let frame_step = name
                .strip_prefix("particles_")
                .or_else(|| name.strip_prefix("gas_"))
                .and_then(|rest| rest.split('.').next())
                .and_then(|n| n.parse::<u64>().ok());
            if frame_step.is_some_and(|s| s > step) {
                std::fs::remove_file(&path).unwrap();
            }
        }
        let resumed = run(&scenario, &["--resume", checkpoint.to_str().unwrap(), "--threads", "1"]);
        assert_eq!(hash_of(&resumed), expected, "continued from step {step}");
        assert_same_outputs(&reference, &copy);
    }
}

#[test]
fn sigterm_stops_with_a_checkpoint_that_resumes_to_the_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let text = scenario(0.3, 1.0, false);
    let scenario = write_scenario(dir.path(), &text);
    let (reference, expected) = reference(&scenario, &dir.path().join("reference"));
    // The folder first holds a finished run of another bed (seed 4), whose final checkpoint a
    // fresh run must remove, so that --resume cannot take it.
    let out = dir.path().join("stopped").join("run");
    let other = dir.path().join("other.ron");
    std::fs::write(
        &other,
        text.replace("seed: 3", "seed: 4").replace("end_time: 0.3", "end_time: 0.01"),
    )
    .unwrap();
    hash_of(&run(&other, &["--out", out.to_str().unwrap()]));
    let mut child = binary()
        .arg("run")
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .args(["--threads", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_log(&out, 20, &mut child);
    let status = Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    let stopped = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&stopped.stderr);
    assert_eq!(stopped.status.code(), Some(128 + 15), "exit status after SIGTERM: {stderr}");
    assert!(stderr.contains("stopped by signal 15") && stderr.contains("--resume"), "{stderr}");
    // The checkpoint interval (1 s) is past the end: this checkpoint is the signal's.
    let checkpoint = Checkpoint::read(&out.join(CHECKPOINT_FILE)).expect("the signal's checkpoint");
    assert!(
        checkpoint.step >= 20 && checkpoint.step < 30_000,
        "stopped at step {}",
        checkpoint.step
    );
    assert!(
        !out.join(FINAL_CHECKPOINT).exists(),
        "the other run's final checkpoint is still there"
    );
    let resumed = run(&scenario, &["--resume", out.to_str().unwrap(), "--threads", "2"]);
    assert_eq!(hash_of(&resumed), expected);
    assert_same_outputs(&reference, &out);
}

#[test]
fn a_run_that_came_to_rest_is_finished_when_resumed() {
    // A bed that stops at rest ends before end_time; continuing it must not step on past rest.
    let dir = tempfile::tempdir().unwrap();
    let text = scenario(0.3, 1.0, false)
        .replace("    gas: Some(GasSpec(cell_size: 0.015, inflow_velocity: 2.89, time_step: 1.0e-4, forces: (lift: Some((closure: Zastawny(()))), pitching_torque: Some((closure: Zastawny(())))))),\n", "")
        .replace("    output:", "    stop_when_at_rest: Some(0.05),\n    output:");
    let scenario = write_scenario(dir.path(), &text);
    let (out, expected) = reference(&scenario, &dir.path().join("reference"));
    let log = std::fs::read(out.join("log.csv")).unwrap();
    let stopped_at = Checkpoint::read(&out.join(FINAL_CHECKPOINT)).unwrap().step;
    assert!(stopped_at < 30_000, "the bed did not come to rest before the end");
    let resumed = run(&scenario, &["--resume", out.to_str().unwrap()]);
    assert_eq!(hash_of(&resumed), expected);
    assert!(String::from_utf8_lossy(&resumed.stdout).contains("ran 0 steps"));
    assert_eq!(std::fs::read(out.join("log.csv")).unwrap(), log, "the continued run logged more");
    assert_eq!(Checkpoint::read(&out.join(FINAL_CHECKPOINT)).unwrap().step, stopped_at);
}

#[test]
fn a_full_disk_stops_the_run_with_the_last_checkpoint_intact() {
    // A file-size limit (`ulimit -f`, with SIGXFSZ ignored so the write fails with EFBIG instead
    // of killing the process) stands in for a full disk: the sample file grows past it mid-run.
    let dir = tempfile::tempdir().unwrap();
    // Without frames, so that the sample file is the largest file the run writes.
    let text = scenario(0.03, 0.005, false).replace("vtk_interval: Some(0.01), ", "");
    let scenario = write_scenario(dir.path(), &text);
    let (reference, expected) = reference(&scenario, &dir.path().join("reference"));
    let samples = std::fs::metadata(reference.join(SAMPLES_FILE)).unwrap().len();
    let largest_other = files(&reference)
        .iter()
        .filter(|(name, _)| name != Path::new(SAMPLES_FILE))
        .map(|(_, bytes)| bytes.len() as u64)
        .max()
        .unwrap();
    // Room for every other file, not for the whole sample file.
    let limit_blocks = largest_other / 1024 + 1;
    assert!(limit_blocks * 1024 < samples, "the limit must cut the sample file");
    let out = dir.path().join("full").join("run");
    let command = format!(
        "trap '' XFSZ; ulimit -f {limit_blocks}; exec '{}' run '{}' --out '{}' --threads 1",
        env!("CARGO_BIN_EXE_spheroflow"),
        scenario.display(),
        out.display()
    );
    let failed = Command::new("bash").args(["-c", &command]).output().unwrap();
    let stderr = String::from_utf8_lossy(&failed.stderr);
    assert!(!failed.status.success(), "the run should fail at the limit");
    assert!(stderr.contains(SAMPLES_FILE) && stderr.contains("File too large"), "{stderr}");
    assert!(stderr.contains("its last checkpoint") && stderr.contains("is intact"), "{stderr}");
    let last = Checkpoint::read(&out.join(CHECKPOINT_FILE)).expect("the last checkpoint is intact");
    assert!(last.step > 0);
    assert_whole(&out);
    let resumed = run(&scenario, &["--resume", out.to_str().unwrap(), "--threads", "1"]);
    assert_eq!(hash_of(&resumed), expected);
    assert_same_outputs(&reference, &out);
}

#[test]
fn resume_refuses_another_scenario_and_a_corrupted_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let text = scenario(0.01, 0.005, false);
    let scenario = write_scenario(dir.path(), &text);
    let (out, _) = reference(&scenario, &dir.path().join("reference"));
    let log = std::fs::read(out.join("log.csv")).unwrap();

    let other = dir.path().join("other.ron");
    std::fs::write(&other, text.replace("inflow_velocity: 2.89", "inflow_velocity: 3.0")).unwrap();
    let refused = run(&other, &["--resume", out.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(!refused.status.success());
    assert!(
        stderr.contains("gas.inflow_velocity") && stderr.contains("not the scenario of the run"),
        "{stderr}"
    );

    let mut bytes = std::fs::read(out.join(FINAL_CHECKPOINT)).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x55;
    std::fs::write(out.join(FINAL_CHECKPOINT), &bytes).unwrap();
    let refused = run(&scenario, &["--resume", out.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(!refused.status.success());
    assert!(stderr.contains("checksum mismatch"), "{stderr}");

    let missing = run(&scenario, &["--resume", dir.path().join("nowhere").to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&missing.stderr).contains("no such run folder"));
    assert_eq!(std::fs::read(out.join("log.csv")).unwrap(), log, "a refused resume changed the log");
}

#[test]
fn a_checkpoint_whose_neighbour_list_names_missing_particles_is_refused() {
    // A checkpoint with a valid checksum but an impossible neighbour list (a crafted file, or
    // one from a build with a bug) must be refused with a reason, not panic or run.
    let dir = tempfile::tempdir().unwrap();
    let scenario = write_scenario(dir.path(), &scenario(0.01, 0.005, false));
    let (out, _) = reference(&scenario, &dir.path().join("reference"));
    let path = out.join(FINAL_CHECKPOINT);
    let mut checkpoint = Checkpoint::read(&path).unwrap();
    checkpoint.neighbours.order[0] = 100_000;
    let plan = validate(read_scenario(&scenario).unwrap(), &scenario).unwrap();
    let refused = Simulation::resume(plan, checkpoint, &path, 1).err().expect("refused");
    assert!(refused.to_string().contains("particle order"), "{refused}");
}

/// A checkpoint of format 2, written before the neighbour list gave each particle its own share
/// of the skin, still continues a run. Format 2's payload is format 3's without its last field,
/// the shares, so a format-2 file is made here from this build's checkpoint by dropping that
/// field and writing version 2 (with the length and checksum of the shorter payload). It reads
/// as the same checkpoint with no shares, and the run resumed from it is bit for bit the run
/// resumed from the same checkpoint with every share skin/2, the one skin a format-2 list was
/// built with.
#[test]
fn a_format_2_checkpoint_resumes_as_a_list_with_one_skin() {
    let dir = tempfile::tempdir().unwrap();
    let short = write_scenario(dir.path(), &scenario(0.005, 0.005, false));
    let (out, _) = reference(&short, &dir.path().join("reference"));
    let checkpoint = Checkpoint::read(&out.join(FINAL_CHECKPOINT)).unwrap();
    let n = checkpoint.particles.len();
    assert_eq!(checkpoint.neighbour_shares.len(), n, "format 3 keeps a share per particle");

    let without = Checkpoint {
        neighbour_shares: Vec::new(),
        ..checkpoint.clone()
    };
    let newer = dir.path().join("without_shares.ckpt");
    without.write(&newer).unwrap();
    let bytes = std::fs::read(&newer).unwrap();
    // The payload's last byte is the empty list's length, 0.
    let payload = &bytes[CHECKPOINT_HEADER..bytes.len() - 1];
    assert_eq!(bytes[bytes.len() - 1], 0);
    let format_2 = dir.path().join("format_2.ckpt");
    std::fs::write(&format_2, checkpoint_file(2, payload)).unwrap();
    let read = Checkpoint::read(&format_2).unwrap();
    assert_eq!(read, without);

    let longer = write_scenario(dir.path(), &scenario(0.008, 0.005, false));
    let plan = || validate(read_scenario(&longer).unwrap(), &longer).unwrap();
    let skin = plan().scenario.neighbour_skin;
    let one_skin = Checkpoint {
        neighbour_shares: vec![0.5 * skin; n],
        ..checkpoint
    };
    let hashes: Vec<u64> = [read, one_skin]
        .into_iter()
        .map(|c| {
            let mut sim = Simulation::resume(plan(), c, &format_2, 2).unwrap();
            sim.steps(300);
            sim.state_hash()
        })
        .collect();
    assert_eq!(hashes[0], hashes[1]);
}

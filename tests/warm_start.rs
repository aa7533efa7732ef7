//! Warm starts: a study's cases branching from one shared drag-only state at t0
//! (`warm_start: Some(WarmStart(time: T0))`), and the refusals around them.
//!
//! The reference is the cold-started study of the same cases: a checkpoint holds the whole state
//! and a run continued from one is bit for bit the run that did not stop (tests/resume.rs), so
//! the drag-only case warm-started at t0 must end in exactly the cold case's state and take
//! exactly its samples after t0, while a case with a torque must not (its torque only acts
//! after t0). Runs are deterministic, so hashes and samples are compared exactly.

#[path = "common/stop_by_signal.rs"]
mod stop_by_signal;

use spheroflow::commands::study::DoneMarker;
use spheroflow::output::sample_file::SampleReader;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use stop_by_signal::terminated_after_log_lines;
use tempfile::TempDir;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join("study").join(name)
}

fn spheroflow(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spheroflow"))
        .args(args)
        .output()
        .expect("the binary starts")
}

fn study(file: &Path, out: &Path) -> Output {
    spheroflow(&["study".as_ref(), file.as_os_str(), "--out".as_ref(), out.as_os_str()])
}

fn text(o: &Output) -> String {
    format!(
        "stdout:\n{}\nstderr:\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn marker(folder: &Path) -> DoneMarker {
    ron::from_str(&std::fs::read_to_string(folder.join("done.ron")).unwrap()).unwrap()
}

/// The mini bed and base with `warm` (the `warm_start` field, or empty) and `cases`; every
/// case samples every 0.5 ms from 1 ms.
fn write_study(dir: &Path, name: &str, warm: &str, cases: &[(&str, &str)]) -> PathBuf {
    let sampling = r#""output.sampling": "Some(SamplingSpec(interval: 0.0005, start: 0.001))""#;
    let cases: Vec<String> = cases
        .iter()
        .map(|(case, set)| {
            let set = if set.is_empty() {
                sampling.to_string()
            } else {
                format!("{sampling}, {set}")
            };
            format!("        Case(name: {case:?}, set: {{{set}}}),")
        })
        .collect();
    let file = dir.join(name);
    let study = format!(
        "Study(\n    bed: {:?},\n    base: {:?},\n{warm}    cases: [\n{}\n    ],\n)\n",
        fixture("bed_mini.ron").display().to_string(),
        fixture("case_mini.ron").display().to_string(),
        cases.join("\n")
    );
    std::fs::write(&file, study).unwrap();
    file
}

const CASES: [(&str, &str); 2] = [
    ("Drag", ""),
    ("T_Sanj", r#""gas.forces.pitching_torque": "Some((closure: Sanjeevi(())))""#),
];
const WARM: &str = "    warm_start: Some(WarmStart(time: 0.002)),\n";

/// The warm-started study against the cold one: the shared run is drag only and ends at t0; the
/// warm Drag case ends in the cold Drag case's state, bit for bit, and its samples are exactly the
/// cold case's samples from t0 on (its sampling, set to start at 1 ms, starts at t0 = 2 ms); the
/// torque case differs from its cold twin, and equals, bit for bit, the cold case whose torque is
/// switched on at t0 (`gas.forces.from`: its set's run condition keeps it off until then); each
/// case records the state it continued and its time, and the summary says so.
#[test]
fn a_warm_started_case_continues_the_shared_state_exactly() {
    let tmp = TempDir::new().unwrap();
    let switched = (
        "T_Sanj_from_t0",
        r#""gas.forces.pitching_torque": "Some((closure: Sanjeevi(())))", "gas.forces.from": "{\"pitching_torque\": 0.002}""#,
    );
    let cold_file = write_study(tmp.path(), "cold.ron", "", &[CASES[0], CASES[1], switched]);
    let warm_file = write_study(tmp.path(), "warm.ron", WARM, &CASES);
    let (cold, warm) = (tmp.path().join("cold"), tmp.path().join("warm"));
    let o = study(&cold_file, &cold);
    assert!(o.status.success(), "{}", text(&o));
    let o = study(&warm_file, &warm);
    assert!(o.status.success(), "{}", text(&o));

    let shared = marker(&warm.join("warm_start"));
    assert_eq!(shared.steps, 200, "the shared run ends at t0 = 2 ms");
    assert_eq!(shared.bed_state_hash, Some(marker(&warm.join("bed")).state_hash));
    let shared_scenario = std::fs::read_to_string(warm.join("warm_start").join("scenario.ron")).unwrap();
    assert!(shared_scenario.contains("torque: None"), "{shared_scenario}");
    assert!(shared_scenario.contains("sampling: None"), "{shared_scenario}");

    for (case, _) in CASES {
        let m = marker(&warm.join(case));
        assert_eq!(m.steps, 500, "{case}: steps count from t = 0");
        assert_eq!(m.bed_state_hash, Some(shared.state_hash), "{case} starts from the shared state");
        let record = m.warm_start.unwrap_or_else(|| panic!("{case} records its warm start"));
        assert_eq!(record.time, 0.002);
        assert_eq!(record.state, Path::new("..").join("warm_start").join("final.ckpt"));
        let log = std::fs::read_to_string(warm.join(case).join("log.csv")).unwrap();
        let first_time: f64 = log.lines().nth(1).unwrap().split(',').nth(1).unwrap().parse().unwrap();
        assert!(first_time > 0.002, "{case}: the log starts after t0: {first_time}");
    }
    assert_eq!(
        marker(&warm.join("Drag")).state_hash,
        marker(&cold.join("Drag")).state_hash,
        "the drag-only case continues the shared state bit for bit"
    );
    assert_ne!(
        marker(&warm.join("T_Sanj")).state_hash,
        marker(&cold.join("T_Sanj")).state_hash,
        "the torque acts from t0 only in the warm-started case"
    );
    assert_eq!(
        marker(&warm.join("T_Sanj")).state_hash,
        marker(&cold.join("T_Sanj_from_t0")).state_hash,
        "a torque switched on at t0 is the warm-started case"
    );

    let cold_samples = SampleReader::open(&cold.join("Drag").join("samples.bin")).unwrap();
    let warm_samples = SampleReader::open(&warm.join("Drag").join("samples.bin")).unwrap();
    assert_eq!(warm_samples.header().start, 0.002);
    let skip = cold_samples.times().len() - warm_samples.times().len();
    assert_eq!(&cold_samples.times()[skip..], warm_samples.times());
    let read = |r: &SampleReader, from: usize| -> Vec<_> { r.samples(from..r.times().len()).unwrap().map(Result::unwrap).collect() };
    assert_eq!(read(&cold_samples, skip), read(&warm_samples, 0));

    let summary = std::fs::read_to_string(warm.join("summary.md")).unwrap();
    assert!(summary.contains("Warm start: every case branches at t = 0.002 s"), "{summary}");
    assert!(text(&o).contains("warm_start: ran 200 steps"), "{}", text(&o));

    // A second invocation skips the shared run with the rest.
    let again = study(&warm_file, &warm);
    assert!(again.status.success(), "{}", text(&again));
    assert!(text(&again).contains("warm_start: skipped"), "{}", text(&again));
}

/// Warm starts that cannot be made are refused before anything runs, each saying what is wrong.
#[test]
fn impossible_warm_starts_are_refused_before_anything_runs() {
    let tmp = TempDir::new().unwrap();
    let refusals = [
        (
            "at_end",
            "    warm_start: Some(WarmStart(time: 0.005)),\n",
            &CASES[..],
            "is not before the case's end_time 0.005 s",
        ),
        (
            "after_end",
            "    warm_start: Some(WarmStart(time: 0.5)),\n",
            &CASES[..],
            "is not before the case's end_time",
        ),
        (
            "zero",
            "    warm_start: Some(WarmStart(time: 0.0)),\n",
            &CASES[..],
            "must be a time after the start",
        ),
        (
            "between_steps",
            "    warm_start: Some(WarmStart(time: 0.0020004)),\n",
            &CASES[..],
            "is not a whole number of time steps",
        ),
        (
            "own_step",
            WARM,
            &[("Fine", r#""time_step": "5.0e-6""#)][..],
            "a warm start continues the state with its own time step",
        ),
        (
            "folder",
            WARM,
            &[("warm_start", "")][..],
            "is the folder of the shared warm-start state",
        ),
        (
            "unknown_field",
            "    warm_start: Some(WarmStart(at: 0.002)),\n",
            &CASES[..],
            "Unexpected field named `at` in `WarmStart`, expected `time`",
        ),
    ];
    for (name, warm, cases, says) in refusals {
        let file = write_study(tmp.path(), &format!("{name}.ron"), warm, cases);
        let out = tmp.path().join(name);
        let o = study(&file, &out);
        assert!(!o.status.success(), "{name} was accepted");
        assert!(text(&o).contains(says), "{name}: {}", text(&o));
        assert!(!out.join("bed").exists(), "{name}: the bed was made before the refusal");
    }
}

/// `check` says where a warm-started case starts; a scenario warm-started from a state it cannot
/// continue is refused by `check` with the field and the reason: a state at the scenario's end
/// (nothing to run), one past it, and one without the gas the scenario has.
#[test]
fn a_warm_start_the_scenario_cannot_continue_is_refused() {
    let tmp = TempDir::new().unwrap();
    let file = write_study(tmp.path(), "warm.ron", WARM, &CASES[..1]);
    let out = tmp.path().join("out");
    let o = study(&file, &out);
    assert!(o.status.success(), "{}", text(&o));
    let base = std::fs::read_to_string(out.join("Drag").join("scenario.ron")).unwrap();
    let write = |name: &str, state: &Path, end: &str| {
        let scenario = base
            .replace("../warm_start/final.ckpt", &state.display().to_string())
            .replace("end_time: 0.005", &format!("end_time: {end}"));
        assert_ne!(scenario, base);
        let path = tmp.path().join(name);
        std::fs::write(&path, scenario).unwrap();
        path
    };
    let check = spheroflow(&["check".as_ref(), out.join("Drag").join("scenario.ron").as_os_str()]);
    assert!(check.status.success(), "{}", text(&check));
    assert!(
        text(&check).contains("warm start                   the state of ../warm_start/final.ckpt at t = 0.002 s: steps from 200 on"),
        "{}",
        text(&check)
    );
    let shared = out.join("warm_start").join("final.ckpt");
    let bed = out.join("bed").join("final.ckpt");
    for (name, state, end, says) in [
        (
            "at_end.ron",
            &shared,
            "0.002",
            "where the scenario ends (end_time 0.002 s): there is nothing to run",
        ),
        ("past_end.ron", &shared, "0.0015", "past the scenario's end at step 150"),
        ("no_gas.ron", &bed, "1.0", "it has no gas, the scenario has one"),
    ] {
        let path = write(name, state, end);
        let o = spheroflow(&["check".as_ref(), path.as_os_str()]);
        assert!(!o.status.success(), "{name} was accepted");
        assert!(
            text(&o).contains("particles.creation.path") && text(&o).contains(says),
            "{name}: {}",
            text(&o)
        );
    }
}

/// A warm-started case stopped by SIGTERM leaves a checkpoint, and the same command then ends it
/// in the state of the case never stopped (exact equality of the state hash and steps) with the
/// same sample records: the continued run's sampling starts at the warm start as the first run's
/// did.
#[test]
fn a_stopped_warm_started_case_continues_to_the_same_state() {
    let tmp = TempDir::new().unwrap();
    let cases = [("Long", r#""end_time": "0.3""#)];
    let file = write_study(tmp.path(), "warm.ron", WARM, &cases);
    let (reference, stopped) = (tmp.path().join("reference"), tmp.path().join("stopped"));
    let o = study(&file, &reference);
    assert!(o.status.success(), "{}", text(&o));
    let args = [OsStr::new("study"), file.as_os_str(), OsStr::new("--out"), stopped.as_os_str()];
    let out = terminated_after_log_lines(&args, &stopped.join("Long").join("log.csv"), 20);
    assert_eq!(out.status.code(), Some(128 + 15), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(stopped.join("Long").join("checkpoint.ckpt").is_file());
    let o = study(&file, &stopped);
    assert!(o.status.success(), "{}", text(&o));
    let (a, b) = (marker(&reference.join("Long")), marker(&stopped.join("Long")));
    assert_eq!((a.state_hash, a.steps), (b.state_hash, b.steps));
    let read = |dir: &Path| {
        let r = SampleReader::open(&dir.join("Long").join("samples.bin")).unwrap();
        (
            r.times().to_vec(),
            r.samples(0..r.times().len()).unwrap().map(Result::unwrap).collect::<Vec<_>>(),
        )
    };
    assert_eq!(read(&reference), read(&stopped));
}

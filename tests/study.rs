//! `spheroflow study`: a bed made once, cases run from it, resumed without redoing finished
//! work, the same results whatever `--jobs`, and bad study files refused before anything is
//! written.
//!
//! Most tests use a study smaller than the CI one: the 60-rod bed of `tests/study/bed_mini.ron`
//! and 0.005 s cases of `tests/study/case_mini.ron`, written into a temporary folder with absolute
//! paths to those files. The seven-case study of `scenarios/paper/study_tiny.ron` runs once, end
//! to end. Runs are deterministic whatever the thread count, so state hashes are compared exactly.

#[path = "common/stop_by_signal.rs"]
mod stop_by_signal;
#[path = "common/study_command.rs"]
mod study_command;

use spheroflow::commands::study::Study;
use spheroflow::input::parse::read_scenario;
use spheroflow::input::scenario::{CreationSpec, Scenario};
use spheroflow_systems::drag_closure::ReynoldsConvention;
use spheroflow_systems::lift::{LiftClosure, LiftModel};
use spheroflow_systems::pitching_torque::{TorqueClosure, TorqueModel};
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use stop_by_signal::terminated_after_log_lines;
use study_command::{marker, study};
use tempfile::TempDir;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn fixture(name: &str) -> PathBuf {
    root().join("tests").join("study").join(name)
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Write a study over the mini bed and base (or the given ones) with the given cases.
fn write_study(dir: &Path, base: &str, cases: &str) -> PathBuf {
    let file = dir.join("study.ron");
    let text = format!(
        "Study(\n    bed: {:?},\n    base: {:?},\n    cases: [\n{cases}\n    ],\n)\n",
        fixture("bed_mini.ron").display().to_string(),
        fixture(base).display().to_string()
    );
    std::fs::write(&file, text).unwrap();
    file
}

/// The base scenario a case starts from, with its particles taken from the bed.
fn base_from_bed(file: &str) -> Scenario {
    let mut base = read_scenario(&fixture(file)).unwrap();
    base.particles.creation = CreationSpec::Checkpoint {
        path: Path::new("..").join("bed").join("final.ckpt"),
    };
    base
}

fn assert_success(o: &Output) {
    assert!(o.status.success(), "study failed:\nstdout:\n{}\nstderr:\n{}", stdout(o), stderr(o));
}

const MINI_CASES: &str = r#"        Case(name: "Drag"),
        Case(name: "L_Zast", set: {"gas.forces.lift": "Some((closure: Zastawny(())))"}),
        Case(name: "T_Sanj", set: {"gas.forces.pitching_torque": "Some((closure: Sanjeevi(())))"}),"#;

/// The CI study: the bed and all seven force cases of SPEC §6 run end to end (two at a time),
/// each folder holds what a run writes plus its marker, each case's `scenario.ron` is the base
/// with exactly its case's lift and torque and the bed as its start, and the summary has one row
/// per case with a mean pressure drop (every case has a gas).
#[test]
fn tiny_study_runs_the_seven_force_cases_end_to_end() {
    let tmp = TempDir::new().unwrap();
    let out = tmp.path().join("out");
    let file = root().join("scenarios").join("paper").join("study_tiny.ron");
    let started = std::time::Instant::now();
    let o = study(&file, &out, &["--jobs", "2"]);
    assert_success(&o);
    eprintln!("tiny study: {:.1} s\n{}", started.elapsed().as_secs_f64(), stdout(&o));

    let mut base = read_scenario(&root().join("scenarios").join("paper").join("case_tiny.ron")).unwrap();
    base.particles.creation = CreationSpec::Checkpoint {
        path: Path::new("..").join("bed").join("final.ckpt"),
    };
    let lift = |closure| {
        Some(LiftModel {
            closure,
            voidage_factor: false,
        })
    };
    let zastawny_lift = || lift(LiftClosure::Zastawny(Default::default()));
    let sanjeevi_lift = || lift(LiftClosure::Sanjeevi(Default::default()));
    let zastawny_torque = || {
        Some(TorqueModel {
            closure: TorqueClosure::Zastawny(Default::default()),
        })
    };
    let sanjeevi_torque = || {
        Some(TorqueModel {
            closure: TorqueClosure::Sanjeevi(Default::default()),
        })
    };
    let cases = [
        ("Drag", None, None),
        ("L_Zast", zastawny_lift(), None),
        ("L_Sanj", sanjeevi_lift(), None),
        ("T_Zast", None, zastawny_torque()),
        ("T_Sanj", None, sanjeevi_torque()),
        ("All_Zast", zastawny_lift(), zastawny_torque()),
        ("All_Sanj", sanjeevi_lift(), sanjeevi_torque()),
    ];
    assert!(out.join("bed").join("final.ckpt").is_file() && out.join("bed").join("done.ron").is_file());
    let mut hashes = Vec::new();
    for (name, lift, torque) in cases {
        let folder = out.join(name);
        for f in ["log.csv", "final.ckpt", "scenario.ron", "done.ron", "particles.pvd", "gas.pvd"] {
            assert!(folder.join(f).is_file(), "{name}/{f} missing");
        }
        let mut expected = base.clone();
        let gas = expected.gas.as_mut().unwrap();
        gas.forces.lift = lift;
        gas.forces.pitching_torque = torque;
        assert_eq!(
            read_scenario(&folder.join("scenario.ron")).unwrap(),
            expected,
            "{name}/scenario.ron"
        );
        hashes.push(marker(&folder).state_hash);
    }
    hashes.sort_unstable();
    hashes.dedup();
    assert_eq!(hashes.len(), 7, "every force case ends in its own state");

    // A case folder's scenario.ron runs alone: its checkpoint path resolves from the folder.
    let check = Command::new(env!("CARGO_BIN_EXE_spheroflow"))
        .arg("check")
        .arg(out.join("L_Zast").join("scenario.ron"))
        .output()
        .unwrap();
    assert!(check.status.success(), "{}", stderr(&check));

    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 7, "{csv}");
    for (row, (name, ..)) in rows.iter().zip(cases) {
        assert!(row.starts_with(&format!("{name},")), "{row}");
        let pressure: f64 = row.rsplit(',').next().unwrap().parse().unwrap();
        assert!(pressure > 0.0, "{row}");
    }
    assert!(std::fs::read_to_string(out.join("summary.md")).unwrap().contains("| All_Sanj |"));

    // What issue 5 needs from every case: the samples and the run's own analyses (made as it
    // sampled), and the study's overlays and findings over the seven cases.
    for (name, ..) in cases {
        let analysis = out.join(name).join("analysis");
        assert!(out.join(name).join("samples.bin").is_file(), "{name}/samples.bin missing");
        for f in [
            "occupancy.csv",
            "velocity_profiles.csv",
            "orientation_distribution.csv",
            "orientation_map.csv",
            "angular_momentum_map.csv",
            "time_series.csv",
            "summary.md",
        ] {
            assert!(analysis.join(f).is_file(), "{name}/analysis/{f} missing");
        }
    }
    let overlays = out.join("analysis");
    for f in [
        "summary.csv",
        "summary.md",
        "orientation_distribution.png",
        "orientation_maps.png",
        "angular_momentum_maps.png",
        "velocity_profile_z_0.0675m.png",
    ] {
        assert!(overlays.join(f).is_file(), "analysis/{f} missing");
    }
    let findings = std::fs::read_to_string(overlays.join("summary.md")).unwrap();
    let verdicts = findings
        .lines()
        .filter(|l| l.starts_with("- ") && (l.ends_with(": holds") || l.ends_with(": does not hold")))
        .count();
    assert_eq!(
        verdicts, 20,
        "every finding of the paper (16) and of the orientation shares (4) is judged from the seven cases:\n{findings}"
    );
}

/// With `block`, the findings are judged against the scatter between blocks: each case's
/// `analysis/blocks.md` is written and each finding gives its block means with their errors. A
/// case with no force beside drag (named as a lift case) is the drag case itself, so "lift raises
/// v_z" differs by exactly zero and is within the scatter, never holds; a bad block length is
/// refused before anything runs.
#[test]
fn a_study_with_blocks_judges_its_findings_against_the_scatter() {
    let tmp = TempDir::new().unwrap();
    let sampled = r#"set: {"output.sampling": "Some(SamplingSpec(interval: 0.0002, start: 0.001))"}"#;
    let cases = format!("        Case(name: \"Drag\", {sampled}),\n        Case(name: \"L_Zast\", {sampled}),");
    let file = write_study(tmp.path(), "case_mini.ron", &cases);
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace("    cases: [", "    block: Some(0.001),\n    cases: [");
    std::fs::write(&file, &text).unwrap();
    let out = tmp.path().join("out");
    assert_success(&study(&file, &out, &[]));
    assert!(out.join("Drag").join("analysis").join("blocks.md").is_file());
    let findings = std::fs::read_to_string(out.join("analysis").join("summary.md")).unwrap();
    let lift = findings
        .lines()
        .find(|l| l.starts_with("- Zastawny lift raises v_z in the middle of the bed"))
        .unwrap();
    assert!(lift.contains("difference 0 ± ") && lift.contains("(4 blocks)"), "{lift}");
    assert!(lift.ends_with(": within scatter"), "{lift}");
    assert!(
        findings.contains("Judged against the scatter between blocks of 0.001 s"),
        "{findings}"
    );

    std::fs::write(&file, text.replace("block: Some(0.001)", "block: Some(0.0)")).unwrap();
    let o = study(&file, &tmp.path().join("bad"), &[]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("block = 0 s: the blocks must be a time > 0"), "{}", stderr(&o));
    assert!(!tmp.path().join("bad").join("bed").exists());
}

/// Resume: a second invocation runs nothing and rewrites no marker; with one case's marker
/// deleted (an interrupted case) only that case runs again: from its checkpoint when it left one,
/// else from the bed, to the same state, and not while its folder holds a file no run writes
/// (that case fails, the others are skipped).
/// A case added to the study runs alone; a case whose keys changed since its run is refused
/// before anything runs.
#[test]
fn resume_skips_finished_runs_and_reruns_only_an_interrupted_case() {
    let tmp = TempDir::new().unwrap();
    let file = write_study(tmp.path(), "case_mini.ron", MINI_CASES);
    let out = tmp.path().join("out");
    assert_success(&study(&file, &out, &[]));
    let names = ["bed", "Drag", "L_Zast", "T_Sanj"];
    let read_markers = || {
        names
            .map(|n| {
                let path = out.join(n).join("done.ron");
                (std::fs::read(&path).unwrap(), std::fs::metadata(&path).unwrap().modified().unwrap())
            })
            .to_vec()
    };
    let first = read_markers();

    let again = study(&file, &out, &[]);
    assert_success(&again);
    let report = stdout(&again);
    for n in names {
        assert!(report.contains(&format!("{n}: skipped")), "{report}");
    }
    assert_eq!(read_markers(), first, "markers untouched");

    let interrupted = out.join("L_Zast");
    let old = marker(&interrupted);
    // Killed after its last checkpoint (here the final one) but before its marker: continued
    // from the checkpoint, to the same state and step count.
    std::fs::remove_file(interrupted.join("done.ron")).unwrap();
    let continued = study(&file, &out, &[]);
    assert_success(&continued);
    assert!(stdout(&continued).contains("L_Zast: ran"), "{}", stdout(&continued));
    let again = marker(&interrupted);
    assert_eq!((again.state_hash, again.steps), (old.state_hash, old.steps));
    // Killed before any checkpoint: cleared and run again, unless it holds a file no run writes.
    std::fs::remove_file(interrupted.join("done.ron")).unwrap();
    std::fs::remove_file(interrupted.join("final.ckpt")).unwrap();
    std::fs::write(interrupted.join("notes.txt"), "mine").unwrap();
    let refused = study(&file, &out, &[]);
    assert!(!refused.status.success());
    assert!(stderr(&refused).contains("notes.txt"), "{}", stderr(&refused));
    assert!(stdout(&refused).contains("L_Zast: FAILED") && stdout(&refused).contains("Drag: skipped"));
    assert!(interrupted.join("notes.txt").is_file() && interrupted.join("log.csv").is_file());
    std::fs::remove_file(interrupted.join("notes.txt")).unwrap();
    let resumed = study(&file, &out, &[]);
    assert_success(&resumed);
    let report = stdout(&resumed);
    assert!(report.contains("L_Zast: ran"), "{report}");
    for n in ["bed", "Drag", "T_Sanj"] {
        assert!(report.contains(&format!("{n}: skipped")), "{report}");
    }
    let new = marker(&interrupted);
    assert_eq!(new.state_hash, old.state_hash);
    assert_eq!(new.steps, old.steps);
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");

    let added = format!("{MINI_CASES}\n        Case(name: \"New\", set: {{\"gas.inflow_velocity\": \"2.5\"}}),");
    let file = write_study(tmp.path(), "case_mini.ron", &added);
    let grown = study(&file, &out, &[]);
    assert_success(&grown);
    let report = stdout(&grown);
    assert!(report.contains("New: ran") && report.contains("L_Zast: skipped"), "{report}");
    assert_eq!(std::fs::read_to_string(out.join("summary.csv")).unwrap().lines().count(), 5);

    let markers = read_markers();
    let changed = MINI_CASES.replace("Sanjeevi(())", "Zastawny(())");
    let file = write_study(tmp.path(), "case_mini.ron", &changed);
    let refused = study(&file, &out, &[]);
    assert!(!refused.status.success());
    let err = stderr(&refused);
    assert!(
        err.contains("come from other scenarios") && err.contains("T_Sanj") && !err.contains("Drag"),
        "{err}"
    );
    assert_eq!(read_markers(), markers, "nothing rerun");
}

/// SIGTERM stops a study: the case going on writes a checkpoint and stops, no further case
/// starts, the study exits with 128 + 15 saying so, and running the same command again continues
/// the stopped case from its checkpoint and runs the rest, to the states of a study never
/// stopped (same final state hashes and step counts, the claim being exact equality).
#[test]
fn a_study_stopped_by_sigterm_continues_to_the_same_states() {
    let tmp = TempDir::new().unwrap();
    let cases = r#"        Case(name: "Long", set: {"end_time": "0.3"}),
        Case(name: "Drag"),"#;
    let file = write_study(tmp.path(), "case_mini.ron", cases);
    let (reference, stopped) = (tmp.path().join("reference"), tmp.path().join("stopped"));
    assert_success(&study(&file, &reference, &["--jobs", "1"]));
    let args = [
        OsStr::new("study"),
        file.as_os_str(),
        OsStr::new("--out"),
        stopped.as_os_str(),
        OsStr::new("--jobs"),
        OsStr::new("1"),
    ];
    let out = terminated_after_log_lines(&args, &stopped.join("Long").join("log.csv"), 20);
    let said = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(128 + 15), "{said}");
    assert!(said.contains("study stopped by signal 15"), "{said}");
    assert!(
        stopped.join("Long").join("checkpoint.ckpt").is_file(),
        "the stopped case left no checkpoint"
    );
    assert!(!stopped.join("Long").join("done.ron").exists() && !stopped.join("Drag").join("done.ron").exists());
    assert_success(&study(&file, &stopped, &["--jobs", "1"]));
    for n in ["bed", "Long", "Drag"] {
        let (a, b) = (marker(&reference.join(n)), marker(&stopped.join(n)));
        assert_eq!((a.state_hash, a.steps), (b.state_hash, b.steps), "{n}");
    }
}

/// `--jobs 2` runs cases side by side on split threads and ends in the same states as `--jobs 1`.
#[test]
fn jobs_do_not_change_the_results() {
    let tmp = TempDir::new().unwrap();
    let file = write_study(tmp.path(), "case_mini.ron", MINI_CASES);
    let (one, two) = (tmp.path().join("one"), tmp.path().join("two"));
    assert_success(&study(&file, &one, &["--jobs", "1"]));
    assert_success(&study(&file, &two, &["--jobs", "2"]));
    for n in ["bed", "Drag", "L_Zast", "T_Sanj"] {
        assert_eq!(marker(&one.join(n)).state_hash, marker(&two.join(n)).state_hash, "{n}");
    }
}

/// Keys other than the force sets: the Reynolds convention, the coupling interval (gas step),
/// a nested default the base does not write (`gas.k_epsilon.c_mu`) and a top-level key. Each
/// case's scenario is the base with exactly that field changed, and each changes the result.
#[test]
fn a_study_can_vary_any_key() {
    let tmp = TempDir::new().unwrap();
    let file = write_study(
        tmp.path(),
        "case_mini.ron",
        r#"        Case(name: "Base"),
        Case(name: "Superficial", set: {"gas.forces.drag.reynolds": "Superficial"}),
        Case(name: "Coupling_2e-4", set: {"gas.time_step": "2.0e-4"}),
        Case(name: "C_mu", set: {"gas.k_epsilon.c_mu": "0.1"}),
        Case(name: "Slower", set: {"gas.inflow_velocity": "2.0", "end_time": "0.004"}),"#,
    );
    let out = tmp.path().join("out");
    let loaded = Study::load(&file, &out).unwrap();
    let base = base_from_bed("case_mini.ron");
    let with = |change: &dyn Fn(&mut Scenario)| {
        let mut s = base.clone();
        change(&mut s);
        s
    };
    let expected = [
        base.clone(),
        with(&|s| s.gas.as_mut().unwrap().forces.drag.reynolds = ReynoldsConvention::Superficial),
        with(&|s| s.gas.as_mut().unwrap().time_step = 2.0e-4),
        with(&|s| s.gas.as_mut().unwrap().k_epsilon.c_mu = 0.1),
        with(&|s| {
            s.gas.as_mut().unwrap().inflow_velocity = 2.0;
            s.end_time = 0.004;
        }),
    ];
    for (case, expected) in loaded.cases.iter().zip(&expected) {
        assert_eq!(&case.scenario, expected, "{}", case.name);
    }

    assert_success(&study(&file, &out, &["--jobs", "2"]));
    let hashes: Vec<u64> = loaded.cases.iter().map(|c| marker(&out.join(&c.name)).state_hash).collect();
    for (k, c) in loaded.cases.iter().enumerate().skip(1) {
        assert_eq!(read_scenario(&out.join(&c.name).join("scenario.ron")).unwrap(), expected[k]);
        assert_ne!(hashes[k], hashes[0], "{} changed nothing", c.name);
    }
    assert_eq!(marker(&out.join("Slower")).steps, 400);
}

/// Bad study files: each is refused with its own message naming the place (file:line:column, or
/// the case and key), a non-zero exit and no panic, before the output folder is created.
#[test]
fn bad_study_files_are_refused_before_anything_is_written() {
    let tmp = TempDir::new().unwrap();
    let bed = format!("{:?}", fixture("bed_mini.ron").display().to_string());
    let base = format!("{:?}", fixture("case_mini.ron").display().to_string());
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "unknown key",
            format!(
                r#"Study(bed: {bed}, base: {base}, cases: [Case(name: "Drag"), Case(name: "Bad", set: {{"gas.lfit": "Some(Zastawny(()))"}})])"#
            ),
            vec!["case `Bad`, key `gas.lfit`", "`gas` has no field `lfit`", "forces"],
        ),
        (
            "key through None",
            format!(
                r#"Study(bed: {bed}, base: {base}, cases: [Case(name: "Bad", set: {{"gas.forces.pitching_torque.closure": "Zastawny(())"}})])"#
            ),
            vec![
                "case `Bad`, key `gas.forces.pitching_torque.closure`",
                "`gas.forces.pitching_torque` is `None`",
            ],
        ),
        (
            "key through an absent gas",
            format!(
                r#"Study(bed: {bed}, base: {bed}, cases: [Case(name: "Bad", set: {{"gas.forces.lift": "Some((closure: Zastawny(())))"}})])"#
            ),
            vec!["key `gas.forces.lift`", "`gas` is `None`"],
        ),
        (
            "misspelt value",
            format!(
                r#"Study(bed: {bed}, base: {base}, cases: [Case(name: "Bad", set: {{"gas.forces.lift": "Some((closure: Zastwny(())))"}})])"#
            ),
            vec![
                "key `gas.forces.lift`",
                "`Some((closure: Zastwny(())))` does not fit there",
                "Zastwny",
            ],
        ),
        (
            "value that opens other fields",
            format!(
                r#"Study(bed: {bed}, base: {base}, cases: [Case(name: "Bad", set: {{"gas.cell_size": "0.015, inflow_velocity: 9.0"}})])"#
            ),
            vec!["key `gas.cell_size`", "is not one RON value"],
        ),
        (
            "refused value",
            format!(r#"Study(bed: {bed}, base: {base}, cases: [Case(name: "Bad", set: {{"gas.inflow_velocity": "-1.0"}})])"#),
            vec!["case `Bad`: refused before the run", "gas.inflow_velocity = -1"],
        ),
        (
            "creation set by the case",
            format!(r#"Study(bed: {bed}, base: {base}, cases: [Case(name: "Bad", set: {{"particles.creation.count": "5"}})])"#),
            vec!["key `particles.creation.count`", "sets `particles.creation` itself"],
        ),
        (
            "key set twice",
            format!(
                "Study(bed: {bed}, base: {base}, cases: [Case(name: \"Bad\", set: {{\"end_time\": \"0.1\",\n \"end_time\": \"0.2\"}})])"
            ),
            vec!["study.ron:2:", "key `end_time` is set twice"],
        ),
        (
            "duplicate names",
            format!(r#"Study(bed: {bed}, base: {base}, cases: [Case(name: "Drag"), Case(name: "drag")])"#),
            vec!["case name `drag` is used twice"],
        ),
        (
            "unsafe name",
            format!(r#"Study(bed: {bed}, base: {base}, cases: [Case(name: "../escape")])"#),
            vec!["case name `../escape` is not a safe folder name"],
        ),
        (
            "name with a space",
            format!(r#"Study(bed: {bed}, base: {base}, cases: [Case(name: "a b")])"#),
            vec!["case name `a b` is not a safe folder name"],
        ),
        (
            "empty name",
            format!(r#"Study(bed: {bed}, base: {base}, cases: [Case(name: "")])"#),
            vec!["a case name cannot be empty"],
        ),
        (
            "the bed's folder",
            format!(r#"Study(bed: {bed}, base: {base}, cases: [Case(name: "Bed")])"#),
            vec!["case name `Bed` is the folder of the bed"],
        ),
        (
            "no cases",
            format!(r#"Study(bed: {bed}, base: {base}, cases: [])"#),
            vec!["it lists no cases"],
        ),
        (
            "unknown case field",
            format!(r#"Study(bed: {bed}, base: {base}, cases: [Case(name: "Bad", sets: {{"end_time": "0.1"}})])"#),
            vec!["study.ron:1:", "Unexpected field named `sets` in `Case`", "`set`"],
        ),
        (
            "missing bed",
            format!(r#"Study(bed: "no_such_bed.ron", base: {base}, cases: [Case(name: "Drag")])"#),
            vec!["bed scenario", "cannot read", "no_such_bed.ron"],
        ),
        (
            "missing base",
            format!(r#"Study(bed: {bed}, base: "no_such_base.ron", cases: [Case(name: "Drag")])"#),
            vec!["base scenario", "cannot read", "no_such_base.ron"],
        ),
        (
            "base with an unknown field",
            format!(r#"Study(bed: {bed}, base: "study.ron", cases: [Case(name: "Drag")])"#),
            vec!["base scenario", "study.ron:1:1"],
        ),
        (
            "malformed study",
            format!("Study(\n    bed: {bed}\n    base: {base},\n    cases: [],\n)"),
            vec!["study.ron:3:5:"],
        ),
        (
            "unknown study field",
            format!("Study(bed: {bed}, base: {base},\n  case: [])"),
            vec!["study.ron:2:", "case"],
        ),
        ("empty study file", String::new(), vec!["study.ron:1:1:"]),
    ];
    for (what, text, expected) in cases {
        let dir = tmp.path().join(what.replace(' ', "_"));
        std::fs::create_dir(&dir).unwrap();
        let file = dir.join("study.ron");
        std::fs::write(&file, text).unwrap();
        let out = dir.join("out");
        let o = study(&file, &out, &[]);
        let err = stderr(&o);
        assert!(!o.status.success(), "{what}: accepted");
        assert!(!err.contains("panicked"), "{what}: {err}");
        for e in expected {
            assert!(err.contains(e), "{what}: `{e}` not in\n{err}");
        }
        assert!(!out.exists(), "{what}: output written");
    }

    let o = study(&tmp.path().join("none.ron"), &tmp.path().join("out"), &[]);
    assert!(
        !o.status.success() && stderr(&o).contains("cannot read study file"),
        "{}",
        stderr(&o)
    );
    let file = write_study(tmp.path(), "case_mini.ron", MINI_CASES);
    let o = study(&file, &tmp.path().join("out"), &["--jobs", "0"]);
    assert!(!o.status.success() && stderr(&o).contains("--jobs = 0"), "{}", stderr(&o));
    assert!(!tmp.path().join("out").exists());
}

/// What only the bed can tell: a case whose particles do not match the bed's (here its density)
/// is refused once the bed is made, before any case starts or any case folder is created.
#[test]
fn a_case_that_does_not_fit_the_bed_is_refused_before_any_case_runs() {
    let tmp = TempDir::new().unwrap();
    let file = write_study(
        tmp.path(),
        "case_mini.ron",
        r#"        Case(name: "Drag"),
        Case(name: "Lighter", set: {"particles.density": "1000.0"}),"#,
    );
    let out = tmp.path().join("out");
    let o = study(&file, &out, &[]);
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        err.contains("case `Lighter`: refused before the run") && err.contains("particles.creation.path"),
        "{err}"
    );
    assert!(out.join("bed").join("done.ron").is_file(), "the bed is made and kept");
    assert!(!out.join("Drag").exists() && !out.join("Lighter").exists(), "no case folder");
}

/// A finished case whose `end_time` is raised goes on from its final state instead of being
/// refused, and ends in the state of a study run to the later end at once (exact equality of the
/// state hash and steps: a checkpoint holds the whole state). Any other change is still refused.
#[test]
fn a_finished_case_goes_on_when_its_end_time_is_raised() {
    let tmp = TempDir::new().unwrap();
    let short = write_study(tmp.path(), "case_mini.ron", r#"        Case(name: "Drag"),"#);
    let out = tmp.path().join("out");
    assert_success(&study(&short, &out, &[]));
    let longer = r#"        Case(name: "Drag", set: {"end_time": "0.008"}),"#;
    let direct = tmp.path().join("direct");
    std::fs::create_dir_all(&direct).unwrap();
    let long = write_study(&direct, "case_mini.ron", longer);
    assert_success(&study(&long, &direct.join("out"), &[]));
    let o = study(&long, &out, &[]);
    assert_success(&o);
    assert!(stderr(&o).contains("Drag started"), "{}", stderr(&o));
    let (extended, reference) = (marker(&out.join("Drag")), marker(&direct.join("out").join("Drag")));
    assert_eq!((extended.state_hash, extended.steps), (reference.state_hash, reference.steps));
    assert_eq!(extended.steps, 800);

    let other = write_study(
        tmp.path(),
        "case_mini.ron",
        r#"        Case(name: "Drag", set: {"end_time": "0.01", "contact.friction": "0.3"}),"#,
    );
    let o = study(&other, &out, &[]);
    assert!(!o.status.success(), "a case with another friction went on from the old state");
    assert!(stderr(&o).contains("finished runs come from other scenarios"), "{}", stderr(&o));
}

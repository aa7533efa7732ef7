//! The validation harness (`spheroflow validate`), run end to end on the one case small enough
//! for CI, `validation/terminal_velocity`: one rod in rising gas at three incidences and one
//! swinging about broadside, each checked against the closures' predictions (the case file
//! states each reference, its source and why its tolerance is what it is). Also: a second
//! invocation skips what finished and writes the same report, bad cases are refused with what is
//! wrong, runs chain (`from`, and `warm` for the whole state), the sweep, statistics and occupancy
//! checks read their runs, and a stopped validation says how to continue it.

#[path = "common/stop_by_signal.rs"]
mod stop_by_signal;

use std::path::Path;
use std::process::{Command, Output};
use stop_by_signal::terminated_after_log_lines;

fn validate(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spheroflow"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("validate")
        .args(args)
        .output()
        .expect("spheroflow runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Every check of the terminal-velocity case passes, the report names each and links its
/// figures, which are PNG files; run again, every run is skipped and the report is the same.
#[test]
fn terminal_velocity_case_passes_through_the_harness() {
    let dir = tempfile::tempdir().unwrap();
    let runs = dir.path().join("runs");
    let results = dir.path().join("results");
    let args = [
        "validation/terminal_velocity",
        "--runs",
        runs.to_str().unwrap(),
        "--results",
        results.to_str().unwrap(),
        "--threads",
        "1",
    ];
    let first = validate(&args);
    assert!(first.status.success(), "{}\n{}", text(&first.stdout), text(&first.stderr));
    assert!(
        text(&first.stdout).contains("terminal_velocity: 4 of 4 checks pass"),
        "{}",
        text(&first.stdout)
    );
    let report_file = results.join("terminal_velocity.md");
    let report = std::fs::read_to_string(&report_file).unwrap();
    assert_eq!(report.matches("| pass |").count(), 4, "{report}");
    for figure in ["alpha_0_velocity", "alpha_45_velocity", "alpha_90_velocity", "turning_swing"] {
        assert!(report.contains(&format!("terminal_velocity/{figure}.png")), "{figure} not linked");
        let bytes = std::fs::read(results.join("terminal_velocity").join(format!("{figure}.png"))).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{figure} is not a PNG");
    }
    let second = validate(&args);
    assert!(second.status.success(), "{}", text(&second.stderr));
    assert_eq!(
        text(&second.stderr).matches("finished before, skipped").count(),
        4,
        "{}",
        text(&second.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(&report_file).unwrap(),
        report,
        "the report changed without a new run"
    );
}

/// A folder that is not a case is refused, naming the cases beside it.
#[test]
fn an_unknown_case_is_refused_with_the_known_ones() {
    let out = validate(&["validation/no_such_case", "--runs", "/nonexistent"]);
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(err.contains("validation/no_such_case is not a validation case"), "{err}");
    assert!(err.contains("terminal_velocity"), "{err}");
}

fn write_case(dir: &Path, text: &str) {
    let case = dir.join("broken");
    std::fs::create_dir_all(&case).unwrap();
    std::fs::write(case.join("case.ron"), text).unwrap();
}

/// A check that reads a run the case does not list, a run that starts from a later one, a warm
/// run without a run to continue, a zero tolerance, a comparison of other than two runs, a key
/// the scenario does not have and a syntax error are each refused before anything runs, with the
/// file.
#[test]
fn bad_cases_are_refused_before_anything_runs() {
    let column = Path::new(env!("CARGO_MANIFEST_DIR")).join("validation/terminal_velocity/column.ron");
    let column = column.to_str().unwrap();
    let cases = [
        (
            format!(
                r#"Validation(title: "t", about: "a", runs: [Run(name: "a", scenario: "{column}")],
                   checks: [TerminalVelocity((run: "b", tolerance: 0.01, source: "s"))])"#
            ),
            "a check reads run `b`, which the case does not list",
        ),
        (
            format!(
                r#"Validation(title: "t", about: "a", runs: [Run(name: "a", scenario: "{column}", from: Some("c")), Run(name: "c", scenario: "{column}")],
                   checks: [TerminalVelocity((run: "a", tolerance: 0.01, source: "s"))])"#
            ),
            "run `a` starts from `c`, which is not a run listed before it",
        ),
        (
            format!(
                r#"Validation(title: "t", about: "a", runs: [Run(name: "a", scenario: "{column}", warm: true)],
                   checks: [TerminalVelocity((run: "a", tolerance: 0.01, source: "s"))])"#
            ),
            "run `a` is `warm: true` without `from`",
        ),
        (
            format!(
                r#"Validation(title: "t", about: "a", runs: [Run(name: "a", scenario: "{column}")],
                   checks: [SameStatistics((runs: ["a"], from: 0.0, block: 0.1, sigmas: 2.0, source: "s"))])"#
            ),
            "SameStatistics.runs lists 1 runs: it compares two",
        ),
        (
            format!(
                r#"Validation(title: "t", about: "a", runs: [Run(name: "a", scenario: "{column}")],
                   checks: [TerminalVelocity((run: "a", tolerance: 0.0, source: "s"))])"#
            ),
            "TerminalVelocity.tolerance = 0: must be a finite number > 0",
        ),
        (
            format!(
                r#"Validation(title: "t", about: "a", runs: [Run(name: "a", scenario: "{column}", set: {{"gas.no_such_key": "1"}})],
                   checks: [TerminalVelocity((run: "a", tolerance: 0.01, source: "s"))])"#
            ),
            "no_such_key",
        ),
        (
            r#"Validation(title: "t", about: "a", runs: [Run(name: "a" scenario: "x")], checks: [])"#.to_string(),
            "case.ron:1:",
        ),
    ];
    for (case, expected) in cases {
        let dir = tempfile::tempdir().unwrap();
        write_case(dir.path(), &case);
        let runs = dir.path().join("runs");
        let out = validate(&[dir.path().join("broken").to_str().unwrap(), "--runs", runs.to_str().unwrap()]);
        assert!(!out.status.success(), "{case}");
        assert!(text(&out.stderr).contains(expected), "{case}\n{}", text(&out.stderr));
        assert!(!runs.join("broken").exists(), "something ran for {case}");
    }
}

/// Every case of the suite reads and passes the checks made before anything runs, so a long
/// case is not found broken hours into its run.
#[test]
fn every_case_of_the_suite_loads() {
    let suite = Path::new(env!("CARGO_MANIFEST_DIR")).join("validation");
    let cases = spheroflow::validation::cases_named(&[suite]).expect("every case loads");
    let names: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["fluidised_bed", "minimum_fluidisation", "terminal_velocity", "warm_start"]);
}

/// The case in `case`, loaded, and the options that run it into `runs` on one thread.
fn case_on_one_thread(case: &Path, runs: &Path) -> (spheroflow::validation::ValidationCase, spheroflow::validation::CaseOptions) {
    let options = spheroflow::validation::CaseOptions {
        runs: runs.to_path_buf(),
        threads: 1,
        progress: false,
        stop: None,
    };
    (spheroflow::validation::ValidationCase::load(case).unwrap(), options)
}

/// A run `from` another starts from that run's final state: the second run's first sample is the
/// first run's last, bit for bit, and its marker records the state it started from; run again,
/// both are skipped.
#[test]
fn a_run_from_another_starts_from_its_final_state() {
    use spheroflow::output::sample_file::SampleReader;
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("chain");
    std::fs::create_dir_all(&case).unwrap();
    std::fs::write(
        case.join("fall.ron"),
        r#"Scenario(
    domain: DomainSpec(size: (0.03, 0.03, 0.06)),
    particles: ParticleSpec(shape: Spherocylinder(length: 0.012, diameter: 0.003), density: 1395.0,
        creation: Explicit(particles: [ExplicitParticle(position: (0.015, 0.015, 0.03), axis: (1.0, 0.0, 1.0), angular_velocity: (0.0, 5.0, 0.0))])),
    contact: ContactSpec(restitution: 0.5, friction: 0.3),
    wall_contact: ContactSpec(restitution: 0.5, friction: 0.3),
    time_step: 1.0e-5,
    end_time: 2.0e-3,
    output: OutputSpec(log_interval: 1.0e-3, sampling: Some(SamplingSpec(interval: 1.0e-3, start: 0.0))),
)"#,
    )
    .unwrap();
    std::fs::write(
        case.join("case.ron"),
        r#"Validation(title: "chain", about: "two runs, the second from the first",
    runs: [Run(name: "first", scenario: "fall.ron"), Run(name: "second", scenario: "fall.ron", from: Some("first"))],
    checks: [TerminalVelocity((run: "second", tolerance: 0.01, source: "not evaluated here"))])"#,
    )
    .unwrap();
    let (loaded, options) = case_on_one_thread(&case, &dir.path().join("runs"));
    let runs = spheroflow::validation::run_case(&loaded, &options).unwrap();
    let (first, second) = (&runs[0], &runs[1]);
    assert_eq!(second.marker.bed_state_hash, Some(first.marker.state_hash));
    let last_of_first = {
        let reader = SampleReader::open(&first.folder.join("samples.bin")).unwrap();
        let n = reader.times().len();
        reader.samples(n - 1..n).unwrap().next().unwrap().unwrap()
    };
    let first_of_second = SampleReader::open(&second.folder.join("samples.bin"))
        .unwrap()
        .samples(0..1)
        .unwrap()
        .next()
        .unwrap()
        .unwrap();
    assert_eq!(
        first_of_second.particles, last_of_first.particles,
        "the second run did not start where the first ended"
    );
    let again = spheroflow::validation::run_case(&loaded, &options).unwrap();
    assert_eq!(again[1].marker, second.marker, "a finished run was made again");
}

/// The sweep check reads every run of a chain of inflow steps, in order: a 60-rod bed settled,
/// then held at 0.5, 4 and 0.5 m/s for 0.06 s each (too short for a steady bed: this tests the
/// harness, the physics is the long case's). Its points are the steps' velocities, in the order
/// run, with their mean Δp less the gas column, which is larger at 4 m/s than at 0.5 m/s.
#[test]
fn a_sweep_check_reads_its_chain_of_runs() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("sweep");
    std::fs::create_dir_all(&case).unwrap();
    let study = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/study");
    let (bed, base) = (study.join("bed_mini.ron"), study.join("case_mini.ron"));
    let step = |name: &str, from: &str, u: f64| {
        format!(
            r#"Run(name: "{name}", scenario: "{}", from: Some("{from}"), set: {{"gas.inflow_velocity": "{u}", "end_time": "0.06", "output.vtk_interval": "None"}})"#,
            base.display()
        )
    };
    std::fs::write(
        case.join("case.ron"),
        format!(
            r#"Validation(title: "sweep", about: "a short sweep",
    runs: [Run(name: "bed", scenario: "{}"), {}, {}, {}],
    checks: [MinimumFluidisation((runs: ["up_050", "up_400", "down_050"], from: 0.03, reference: 1.0, tolerance: 0.5, source: "none"))])"#,
            bed.display(),
            step("up_050", "bed", 0.5),
            step("up_400", "up_050", 4.0),
            step("down_050", "up_400", 0.5)
        ),
    )
    .unwrap();
    let (loaded, options) = case_on_one_thread(&case, &dir.path().join("runs"));
    let runs = spheroflow::validation::run_case(&loaded, &options).unwrap();
    let read: Vec<_> = runs[1..].iter().collect();
    let outcome = loaded.spec.checks[0].evaluate(&read).unwrap();
    let points = outcome.notes.iter().find(|n| n.starts_with("points")).unwrap();
    let values: Vec<f64> = points.split(['(', ',', ')']).filter_map(|t| t.trim().parse::<f64>().ok()).collect();
    assert_eq!(values.len(), 6, "{points}");
    assert_eq!([values[0], values[2], values[4]], [0.5, 4.0, 0.5], "{points}");
    assert!(values[1] < values[3], "packed Δp {} against fluidised {}", values[1], values[3]);
    assert_eq!(outcome.figures.len(), 1);
}

/// A warm run continues its source's whole state, so a drag-only run warm-started from a
/// drag-only run ends as the run made in one go, and `SameStatistics` finds every block mean of
/// the two equal (0.00 combined errors apart); against a run at a sixth of the inflow its Δp
/// lies many combined errors away and the check fails. The occupancy check on the same samples
/// counts every rod (the layers' `⟨n_p⟩` times the cells per layer add up to the 60 rods); the
/// mini bed barely moves in 3 ms, so its rods all lie in the bottom layer: there is no dip and
/// the check fails, with the empty top layers within any limit.
#[test]
fn a_warm_run_continues_the_state_and_same_statistics_compares_block_means() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("warm");
    std::fs::create_dir_all(&case).unwrap();
    let study = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/study");
    let (bed, base) = (study.join("bed_mini.ron"), study.join("case_mini.ron"));
    let sampled = r#""output.sampling": "Some(SamplingSpec(interval: 0.0002, start: 0.002))", "output.vtk_interval": "None""#;
    std::fs::write(
        case.join("case.ron"),
        format!(
            r#"Validation(title: "warm", about: "a warm start",
    runs: [
        Run(name: "bed", scenario: "{bed}"),
        Run(name: "cold", scenario: "{base}", from: Some("bed"), set: {{{sampled}}}),
        Run(name: "slow", scenario: "{base}", from: Some("bed"), set: {{{sampled}, "gas.inflow_velocity": "0.5"}}),
        Run(name: "shared", scenario: "{base}", from: Some("bed"), set: {{"end_time": "0.002", "output.vtk_interval": "None"}}),
        Run(name: "warm", scenario: "{base}", from: Some("shared"), warm: true, set: {{{sampled}}}),
    ],
    checks: [
        SameStatistics((runs: ["cold", "warm"], from: 0.002, block: 0.001, sigmas: 2.0, source: "the same run")),
        SameStatistics((runs: ["cold", "slow"], from: 0.002, block: 0.001, sigmas: 2.0, source: "another inflow")),
        Occupancy((run: "cold", from: 0.002, dip_below: 0.01, dilute_above: 0.08, dilute_limit: 1.0, source: "the top layer")),
    ])"#,
            bed = bed.display(),
            base = base.display()
        ),
    )
    .unwrap();
    let (loaded, options) = case_on_one_thread(&case, &dir.path().join("runs"));
    let runs = spheroflow::validation::run_case(&loaded, &options).unwrap();
    let (cold, slow, warm) = (&runs[1], &runs[2], &runs[4]);
    assert_eq!(warm.marker.state_hash, cold.marker.state_hash, "the warm run ends as the cold one");
    assert_eq!(warm.marker.warm_start.as_ref().map(|w| w.time), Some(0.002));
    let same = loaded.spec.checks[0].evaluate(&[cold, warm]).unwrap();
    assert!(same.pass, "{same:?}");
    assert!(
        same.measured.starts_with("largest difference 0.00 combined errors"),
        "{}",
        same.measured
    );
    let other = loaded.spec.checks[1].evaluate(&[cold, slow]).unwrap();
    assert!(!other.pass, "{other:?}");
    assert!(other.measured.ends_with("(mean Δp)"), "{}", other.measured);
    let top = loaded.spec.checks[2].evaluate(&[cold]).unwrap();
    let layers = top.notes.iter().find(|n| n.starts_with("⟨n_p⟩ per layer")).unwrap();
    let counted: f64 = layers
        .split(", ")
        .map(|l| l.rsplit(": ").next().unwrap().parse::<f64>().unwrap())
        .sum::<f64>()
        * 4.0;
    assert!(
        (counted - 60.0).abs() < 0.05,
        "{counted} rods counted over 2 × 2 cells per layer: {layers}"
    );
    assert!(!top.pass, "{top:?}");
    assert!(top.measured.starts_with("15.00 below 0.01 m against 0.00"), "{}", top.measured);
    assert!(top.measured.contains("at most 0.00 above 0.08 m"), "{}", top.measured);
    assert_eq!(top.figures.len(), 1);
}

/// SIGTERM stops `spheroflow validate`: the run going on writes a checkpoint and the command
/// exits with 128 + 15, naming the case, the run and the command that continues it (not `run
/// --resume`, which does not know the case); the same command then continues the run to the
/// state of a run never stopped (exact equality of the final state hash).
#[test]
fn a_validation_stopped_by_sigterm_says_how_to_continue() {
    let dir = tempfile::tempdir().unwrap();
    let study = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/study");
    let write = |name: &str| {
        let case = dir.path().join(name);
        std::fs::create_dir_all(&case).unwrap();
        std::fs::write(
            case.join("case.ron"),
            format!(
                r#"Validation(title: "stop", about: "a run stopped",
    runs: [Run(name: "bed", scenario: "{}"), Run(name: "long", scenario: "{}", from: Some("bed"), set: {{"end_time": "0.3", "output.vtk_interval": "None"}})],
    checks: [MeanPressureDrop((run: "long", from: 0.1, block: 0.1, tolerance: 1.0, source: "not read"))])"#,
                study.join("bed_mini.ron").display(),
                study.join("case_mini.ron").display()
            ),
        )
        .unwrap();
        case
    };
    let (reference, stopped) = (write("reference"), write("stopped"));
    let runs = dir.path().join("runs");
    let results = dir.path().join("results");
    let args = |case: &Path| -> Vec<String> {
        [
            case.to_str().unwrap(),
            "--runs",
            runs.to_str().unwrap(),
            "--results",
            results.to_str().unwrap(),
            "--threads",
            "1",
        ]
        .map(str::to_string)
        .to_vec()
    };
    let reference_run = Command::new(env!("CARGO_BIN_EXE_spheroflow"))
        .arg("validate")
        .args(args(&reference))
        .output()
        .unwrap();
    assert!(reference_run.status.code().is_some(), "{}", text(&reference_run.stderr));
    let validate = [vec!["validate".to_string()], args(&stopped)].concat();
    let out = terminated_after_log_lines(&validate, &runs.join("stopped").join("long").join("log.csv"), 20);
    let said = text(&out.stderr);
    assert_eq!(out.status.code(), Some(128 + 15), "{said}");
    assert!(
        said.contains("validation case stopped stopped by signal 15")
            && said.contains("of run long")
            && said.contains("the same `spheroflow validate` command with the same --runs continues it"),
        "{said}"
    );
    assert!(!said.contains("--resume"), "{said}");
    Command::new(env!("CARGO_BIN_EXE_spheroflow"))
        .arg("validate")
        .args(args(&stopped))
        .output()
        .unwrap();
    let marker = |case: &str| -> spheroflow::commands::study::DoneMarker {
        ron::from_str(&std::fs::read_to_string(runs.join(case).join("long").join("done.ron")).unwrap()).unwrap()
    };
    assert_eq!(marker("stopped").state_hash, marker("reference").state_hash);
}

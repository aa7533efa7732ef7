//! The validation harness (`spheroflow validate`), run end to end on the one case small enough
//! for CI, `validation/terminal_velocity`: one rod in rising gas at three incidences and one
//! swinging about broadside, each checked against the closures' predictions (the case file
//! states each reference, its source and why its tolerance is what it is). Also: a second
//! invocation skips what finished and writes the same report, and bad cases are refused with
//! what is wrong.

use std::path::Path;
use std::process::{Command, Output};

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

/// A check that reads a run the case does not list, a run that starts from a later one, a zero
/// tolerance, a key the scenario does not have and a syntax error are each refused before
/// anything runs, with the file.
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
    assert_eq!(names, ["fluidised_bed", "terminal_velocity"]);
}

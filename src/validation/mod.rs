//! The validation suite: long checks of the whole model against answers someone else derived
//! (`validation/NAME/case.ron`, README "Validation").
//!
//! A case names its runs (scenario files with keys set, each optionally starting from an earlier
//! run's final state) and its checks, each with a reference, its source and a tolerance.
//! [`run_case`] runs what has not finished (continuing interrupted runs from their checkpoints,
//! skipping finished ones), evaluates every check on the finished runs and [`write_report`]
//! writes `results/NAME.md` with the numbers, pass or fail, and the figures as PNG.

pub mod case;
pub mod check;
pub mod finished_run;
pub mod minimum_fluidisation;
pub mod occupancy_profile;
pub mod outcome;
pub mod pressure_drop;
pub mod report;
pub mod same_statistics;
pub mod terminal_velocity;

pub use case::{CaseOptions, ValidationCase, run_case};
use finished_run::FinishedRun;
pub use report::write_report;

use anyhow::Result;
use std::path::{Path, PathBuf};

/// What one case's validation came to.
#[derive(Clone, Debug)]
pub struct CaseResult {
    /// The case.
    pub name: String,
    /// Its report and figures, the report first.
    pub files: Vec<PathBuf>,
    /// Checks that pass, of all its checks.
    pub passed: usize,
    /// All its checks.
    pub checks: usize,
}

/// The cases `paths` name: a case folder names itself, a folder of cases (such as
/// `validation/`) names every case in it. Every case is read and checked before any runs.
pub fn cases_named(paths: &[PathBuf]) -> Result<Vec<ValidationCase>> {
    let mut cases = Vec::new();
    for path in paths {
        let inside = case::cases_in(path);
        if path.join(case::CASE_FILE).is_file() || inside.is_empty() {
            cases.push(ValidationCase::load(path)?);
        } else {
            for folder in inside {
                cases.push(ValidationCase::load(&folder)?);
            }
        }
    }
    Ok(cases)
}

/// Run `case` (what has not finished), evaluate its checks and write its report into
/// `results` (default: the `results` folder beside the case folder).
pub fn validate_case(case: &ValidationCase, options: &CaseOptions, results: Option<&Path>) -> Result<CaseResult> {
    let runs = run_case(case, options)?;
    let outcomes = case
        .spec
        .checks
        .iter()
        .map(|check| {
            let read: Vec<&FinishedRun> = check
                .runs()
                .into_iter()
                .map(|name| {
                    runs.iter()
                        .find(|r| r.name == name)
                        .expect("checks name listed runs (checked on loading)")
                })
                .collect();
            check.evaluate(&read)
        })
        .collect::<Result<Vec<_>>>()?;
    let default_results = case.folder.parent().unwrap_or(Path::new(".")).join("results");
    let files = write_report(case, &runs, &outcomes, results.unwrap_or(&default_results))?;
    Ok(CaseResult {
        name: case.name.clone(),
        files,
        passed: outcomes.iter().filter(|o| o.pass).count(),
        checks: outcomes.len(),
    })
}

//! `spheroflow validate`: the validation cases named, one after another, each against its
//! reference, with its report.

use super::options::{threads, watch_signals};
use crate::validation::{CaseOptions, cases_named, validate_case};
use anyhow::Result;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// `spheroflow validate`: every case named, one after another; SIGINT and SIGTERM stop the run
/// going on with a checkpoint.
pub fn validate_cases(paths: &[PathBuf], runs: PathBuf, results: Option<&Path>, threads_requested: Option<usize>) -> Result<()> {
    let cases = cases_named(paths)?;
    let options = CaseOptions {
        runs,
        threads: threads(threads_requested)?,
        progress: std::io::stderr().is_terminal(),
        stop: Some(watch_signals()?),
    };
    let mut failed = Vec::new();
    for case in &cases {
        let result = validate_case(case, &options, results)?;
        println!(
            "{}: {} of {} checks pass; report {}",
            result.name,
            result.passed,
            result.checks,
            result.files[0].display()
        );
        if result.passed < result.checks {
            failed.push(result.name);
        }
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(anyhow::anyhow!("checks failed in {}", failed.join(", ")))
    }
}

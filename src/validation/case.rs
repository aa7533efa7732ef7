//! A validation case as written (`validation/NAME/case.ron`) and how its runs are made.
//!
//! `Validation(title: "...", about: "...", runs: [Run(...), ...], checks: [...])`. Each run is a
//! scenario file (relative to the case folder) with keys set by their dotted paths, as a study's
//! case; `from: Some("NAME")` starts it from the final state of an earlier run of the case
//! (its particles, or with `warm: true` its whole state, gas and time included).
//! Runs go into `RUNS/NAME/RUN`, one after another in the order written. A finished run (its
//! `done.ron` written for the same scenario text and, with `from`, the same start state) is
//! skipped; an interrupted one continues from its checkpoint; a finished run of another scenario
//! is refused, naming the folder to remove.

use super::check::Check;
use super::finished_run::FinishedRun;
use crate::commands::study::{Status, check_name, run_into, status, text_hash};
use crate::input::key_settings::{KeySettings, resolved_text, set_keys};
use crate::input::parse::{read_ron, read_scenario};
use crate::input::scenario::{CreationSpec, Scenario};
use crate::input::validate::validate;
use crate::run::run_folder::FINAL_CHECKPOINT;
use crate::run::run_loop::{RunOptions, RunStopped};
use anyhow::{Context, Result, bail};
use serde::Deserialize;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;
use std::time::Instant;

/// The file of a case inside its folder.
pub const CASE_FILE: &str = "case.ron";

/// A case file as written.
#[derive(Debug, Deserialize)]
#[serde(rename = "Validation", deny_unknown_fields)]
pub struct CaseSpec {
    /// One line: what is validated.
    pub title: String,
    /// What the case shows and why its runs are set up as they are (the report's first paragraph).
    pub about: String,
    /// The runs, made in this order.
    pub runs: Vec<RunSpec>,
    /// The checks, evaluated once every run has finished.
    pub checks: Vec<Check>,
}

/// One run of a case: `Run(name: "...", scenario: "...", from: Some("..."), set: {...})`.
#[derive(Debug, Deserialize)]
#[serde(rename = "Run", deny_unknown_fields)]
pub struct RunSpec {
    /// Name, also its folder: letters, digits, `_` and `-`.
    pub name: String,
    /// Scenario file, relative to the case folder.
    pub scenario: PathBuf,
    /// An earlier run whose final state this one starts from (its `particles.creation` is replaced).
    #[serde(default)]
    pub from: Option<String>,
    /// With `from`: continue that run's whole state, its gas and time included (a warm start),
    /// instead of starting its particles in a new gas at t = 0.
    #[serde(default)]
    pub warm: bool,
    /// Keys to set, dotted path to RON text, in the order written.
    #[serde(default)]
    pub set: KeySettings,
}

/// A case read and checked.
#[derive(Debug)]
pub struct ValidationCase {
    /// Its name: the name of its folder.
    pub name: String,
    /// Its folder.
    pub folder: PathBuf,
    /// The case as written.
    pub spec: CaseSpec,
    /// Each run's scenario with its keys set, in the order of `spec.runs` (its
    /// `particles.creation` is replaced when the run starts `from` another).
    pub scenarios: Vec<Scenario>,
}

/// How a case runs.
#[derive(Clone, Debug)]
pub struct CaseOptions {
    /// Folder holding each case's runs as `RUNS/NAME/RUN`.
    pub runs: PathBuf,
    /// Threads of each run.
    pub threads: usize,
    /// Show a progress bar.
    pub progress: bool,
    /// Set to a signal number to stop: the run going on writes a checkpoint and stops.
    pub stop: Option<Arc<AtomicUsize>>,
}

impl ValidationCase {
    /// Read the case in `folder`; refuse a folder without a case file (naming the cases beside
    /// it), bad names, a `from` that names no earlier run, a run whose scenario cannot be read or
    /// whose keys cannot be set, and a check that names no run. (A run's scenario is checked in
    /// full when it is about to run: one starting from another's state needs that state.)
    pub fn load(folder: &Path) -> Result<Self> {
        let file = folder.join(CASE_FILE);
        if !file.is_file() {
            let parent = folder.parent().unwrap_or(Path::new("."));
            let known = cases_in(parent);
            bail!(
                "{} is not a validation case: it has no {CASE_FILE}{}",
                folder.display(),
                if known.is_empty() {
                    String::new()
                } else {
                    format!(
                        " (the cases in {} are: {})",
                        parent.display(),
                        known
                            .iter()
                            .map(|p| p.file_name().unwrap_or_default().to_string_lossy())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                }
            );
        }
        let spec: CaseSpec = read_ron(&file, "a validation case starts with `Validation(`")?;
        let refuse = |message: String| anyhow::anyhow!("{}: {message}", file.display());
        if spec.runs.is_empty() {
            return Err(refuse("it lists no runs".into()));
        }
        let mut names = BTreeSet::new();
        for run in &spec.runs {
            if let Some(message) = check_name(&run.name, "run") {
                return Err(refuse(message));
            }
            if let Some(from) = &run.from
                && !names.contains(&from.to_ascii_lowercase())
            {
                return Err(refuse(format!(
                    "run `{}` starts from `{from}`, which is not a run listed before it",
                    run.name
                )));
            }
            if run.warm && run.from.is_none() {
                return Err(refuse(format!(
                    "run `{}` is `warm: true` without `from`: a warm start continues the state of an earlier run",
                    run.name
                )));
            }
            if !names.insert(run.name.to_ascii_lowercase()) {
                return Err(refuse(format!("run name `{}` is used twice", run.name)));
            }
        }
        let scenarios = spec
            .runs
            .iter()
            .map(|run| {
                let file = folder.join(&run.scenario);
                set_keys(&read_scenario(&file)?, &run.set).map_err(|e| refuse(format!("run `{}`: {}: {e}", run.name, file.display())))
            })
            .collect::<Result<Vec<_>>>()?;
        if spec.checks.is_empty() {
            return Err(refuse("it lists no checks".into()));
        }
        for check in &spec.checks {
            if let Some(missing) = check.runs().into_iter().find(|name| !spec.runs.iter().any(|r| r.name == *name)) {
                return Err(refuse(format!("a check reads run `{missing}`, which the case does not list")));
            }
            check.check_settings().map_err(refuse)?;
        }
        let name = folder
            .canonicalize()
            .ok()
            .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
            .unwrap_or_else(|| "case".into());
        Ok(Self {
            name,
            folder: folder.to_path_buf(),
            spec,
            scenarios,
        })
    }
}

/// The case folders (holding a case file) directly inside `folder`, by name.
pub fn cases_in(folder: &Path) -> Vec<PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(folder)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.join(CASE_FILE).is_file())
                .collect()
        })
        .unwrap_or_default();
    found.sort();
    found
}

/// Make every run of `case` that has not finished, in order, and return them all finished.
pub fn run_case(case: &ValidationCase, options: &CaseOptions) -> Result<Vec<FinishedRun>> {
    let root = options.runs.join(&case.name);
    std::fs::create_dir_all(&root).with_context(|| format!("cannot create {}", root.display()))?;
    let root = root.canonicalize().with_context(|| format!("cannot resolve {}", root.display()))?;
    let mut finished: Vec<FinishedRun> = Vec::new();
    for (run, scenario) in case.spec.runs.iter().zip(&case.scenarios) {
        let file = case.folder.join(&run.scenario);
        let context = || format!("validation case {}, run {}", case.name, run.name);
        let mut scenario = scenario.clone();
        let source = match &run.from {
            Some(from) => {
                let source = finished
                    .iter()
                    .find(|r| r.name.eq_ignore_ascii_case(from))
                    .context("a run starts from one not made before it")?;
                let path = source.folder.join(FINAL_CHECKPOINT);
                scenario.particles.creation = if run.warm {
                    CreationSpec::WarmStart { path }
                } else {
                    CreationSpec::Checkpoint { path }
                };
                Some(source.marker.state_hash)
            }
            None => None,
        };
        let plan = validate(scenario, &file).with_context(context)?;
        let hash = text_hash(&resolved_text(&plan.scenario).context("cannot write out the scenario")?);
        let folder = root.join(&run.name);
        let marker = match status(&folder, hash, true, &plan.scenario) {
            Status::Done(marker) if marker.bed_state_hash == source => {
                eprintln!("validation {}: {} finished before, skipped", case.name, run.name);
                marker
            }
            Status::Done(_) | Status::Changed => bail!(
                "{}: {} holds a finished run of another scenario or start state than the case's now; remove it to run it again, or choose other --runs",
                context(),
                folder.display()
            ),
            Status::Extended(marker) if marker.bed_state_hash != source => bail!(
                "{}: {} holds a finished run of another start state than the case's now; remove it to run it again, or choose other --runs",
                context(),
                folder.display()
            ),
            Status::Pending | Status::Extended(_) => {
                eprintln!("validation {}: {} started", case.name, run.name);
                let start = Instant::now();
                let run_options = RunOptions {
                    threads: options.threads,
                    progress: options.progress,
                    stop: options.stop.clone(),
                    processes: Default::default(),
                };
                let marker =
                    run_into(plan.clone(), &folder, run_options, hash, source, true).map_err(|e| match e.downcast::<RunStopped>() {
                        Ok(RunStopped::Interrupted {
                            signal, time, checkpoint, ..
                        }) => RunStopped::ValidationInterrupted {
                            signal,
                            case: case.name.clone(),
                            run: run.name.clone(),
                            time,
                            checkpoint,
                        }
                        .into(),
                        Ok(other) => anyhow::Error::from(other).context(context()),
                        Err(e) => e.context(context()),
                    })?;
                eprintln!(
                    "validation {}: {} finished in {:.1} s",
                    case.name,
                    run.name,
                    start.elapsed().as_secs_f64()
                );
                marker
            }
        };
        finished.push(FinishedRun {
            name: run.name.clone(),
            folder,
            plan,
            marker,
        });
    }
    Ok(finished)
}

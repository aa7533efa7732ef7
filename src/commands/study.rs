//! Studies: one settled bed, then a list of named variants of a base scenario run from it.
//!
//! A study file names a bed scenario (run once), a base scenario and the cases; each case sets
//! scenario keys by their dotted path (`gas.forces.lift`, `gas.forces.drag.reynolds`, `time_step`) to RON text.
//! The keys are walked through the base's own structure ([`crate::input::key_path`]), so any key can be
//! varied, a list element too (`[n]`), and a key the scenario does not have is refused by name;
//! the result goes through [`validate`], and every case starts from the
//! bed's `final.ckpt`. Everything that can be checked is checked before anything runs.
//!
//! Output (`STUDY_OUT`): `bed/` and one folder per case, each a normal run folder whose
//! `scenario.ron` runs alone with `spheroflow run`, plus `done.ron` ([`DoneMarker`]) written
//! atomically once the run has finished, and `summary.csv` / `summary.md` over the finished cases.
//! Rerunning the study skips every run whose marker is there; a folder without one is an
//! interrupted run: it is cleared and run again from the start. A marker written for another
//! scenario text (the study, the base, the bed or the program changed since) is refused, never
//! mixed: the message names the folder to remove.

use crate::analysis::study_analysis::StudyAnalysis;
use crate::commands::analyze::{block_summaries, whole_run_analysis};
use crate::input::error::{Problem, ScenarioError};
use crate::input::key_settings::{KeySettings, resolved_text, set_keys};
use crate::input::parse::read_scenario;
use crate::input::scenario::{CreationSpec, Scenario};
use crate::input::validate::{RunPlan, validate};
use crate::output::atomic::write_atomic;
use crate::run::resume::resume_point;
use crate::run::run_folder::{ANALYSIS_DIR, FINAL_CHECKPOINT, KEPT_CHECKPOINTS, SCENARIO_FILE};
use crate::run::run_loop::{RunOptions, RunStopped, RunSummary, Start, is_run_file, run_with, stop_signal};
use crate::run::warm_start::{
    WARM_START_FOLDER, WarmStartRecord, WarmStartSpec, case_refusal, drag_only, shared_state_from_case, time_refusal,
};
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicUsize;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

/// Folder of the shared bed inside the study's output.
pub const BED_FOLDER: &str = "bed";
/// Completion marker of a run folder.
pub const DONE_MARKER: &str = "done.ron";
/// Longest case name.
pub const MAX_NAME_LENGTH: usize = 64;

/// A study file as written: `Study(bed: "...", base: "...", warm_start: Some(WarmStart(time: T0)),
/// cases: [Case(...), ...])`.
#[derive(Debug, Deserialize)]
#[serde(rename = "Study", deny_unknown_fields)]
pub struct StudySpec {
    /// Scenario that makes the shared bed (path relative to the study file).
    pub bed: PathBuf,
    /// Scenario of every case before its keys are set (relative to the study file); its
    /// `particles.creation` is replaced by the bed's checkpoint.
    pub base: PathBuf,
    /// Branch every case from one shared drag-only state of the base at this time (optional;
    /// without it every case starts from the bed).
    #[serde(default)]
    pub warm_start: Option<WarmStartSpec>,
    /// Judge the findings against the scatter between blocks of this many seconds of each case's
    /// samples (optional; without it they compare the means over the whole window).
    #[serde(default)]
    pub block: Option<f64>,
    /// The variants.
    pub cases: Vec<CaseSpec>,
}

/// One variant of the base scenario: `Case(name: "...", set: {...})`.
#[derive(Debug, Deserialize)]
#[serde(rename = "Case", deny_unknown_fields)]
pub struct CaseSpec {
    /// Name, also the name of its output folder: letters, digits, `_` and `-`.
    pub name: String,
    /// Keys to set, dotted path to RON text, applied in the order written.
    #[serde(default)]
    pub set: KeySettings,
}

/// Why a study cannot start.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The study file could not be read.
    #[error("cannot read study file {}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The study file is not valid RON of a study.
    #[error("{}:{line}:{column}: {message}", file.display())]
    Syntax {
        /// The file.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// The study as a whole is refused (no cases, bad or repeated names, a changed output).
    #[error("study {}: {message}", file.display())]
    Study {
        /// The study file.
        file: PathBuf,
        /// Why.
        message: String,
    },
    /// The bed or base scenario is refused.
    #[error("study {}, {role} scenario", file.display())]
    Scenario {
        /// The study file.
        file: PathBuf,
        /// `bed` or `base`.
        role: &'static str,
        /// The scenario's error.
        source: Box<ScenarioError>,
    },
    /// A case is refused.
    #[error("study {}, case `{case}`{}: {message}", file.display(), key.as_ref().map(|k| format!(", key `{k}`")).unwrap_or_default())]
    Case {
        /// The study file.
        file: PathBuf,
        /// The case.
        case: String,
        /// The key at fault, where one is.
        key: Option<String>,
        /// Why.
        message: String,
    },
}

/// A case ready to run: its scenario with the keys set and the bed as its start.
#[derive(Clone, Debug)]
pub struct PreparedCase {
    /// Name and folder.
    pub name: String,
    /// The keys it sets, as written.
    pub set: KeySettings,
    /// The scenario; `particles.creation` is `Checkpoint(path: "../bed/final.ckpt")`, or with a
    /// warm start `WarmStart(path: "../warm_start/final.ckpt")`, relative to the case's folder.
    pub scenario: Scenario,
    /// Hash of the scenario as written out (see [`text_hash`]).
    pub hash: u64,
}

/// A study read and checked, ready to run into its output folder.
#[derive(Clone, Debug)]
pub struct Study {
    /// The study file.
    pub file: PathBuf,
    /// The output folder.
    pub out: PathBuf,
    /// The bed's plan.
    pub bed: RunPlan,
    /// Hash of the bed scenario as written out.
    pub bed_hash: u64,
    /// The bed's checkpoint by an absolute path: the runs starting from it are checked against
    /// it there, since their own relative path only resolves from their folder once that exists.
    pub bed_checkpoint: PathBuf,
    /// The shared drag-only run the cases branch from, with a warm start.
    pub warm_start: Option<SharedStart>,
    /// Length of the blocks the findings are judged against (s).
    pub block: Option<f64>,
    /// The cases, in the order of the file.
    pub cases: Vec<PreparedCase>,
}

/// The shared run of a warm-started study: the base with drag alone, from the bed to `time`.
#[derive(Clone, Debug)]
pub struct SharedStart {
    /// The time the cases branch at (s).
    pub time: f64,
    /// The run, in the folder [`WARM_START_FOLDER`].
    pub run: PreparedCase,
    /// Its final checkpoint by an absolute path, that the cases are checked against.
    pub checkpoint: PathBuf,
}

/// What a finished run leaves in `done.ron`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DoneMarker {
    /// Hash of the scenario text the run was made from.
    pub scenario_hash: u64,
    /// State hash of the state the run started from: the bed's, or with a warm start the shared
    /// run's (`None` for the bed).
    pub bed_state_hash: Option<u64>,
    /// The state a warm-started run continued, and its time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warm_start: Option<WarmStartRecord>,
    /// Steps of the run (over all the invocations that made it).
    pub steps: u64,
    /// Simulated time of the run (s): steps × time step.
    pub simulated_seconds: f64,
    /// Wall time of the invocation that finished the run (s).
    pub wall_seconds: f64,
    /// Particle-steps per second of wall time.
    pub throughput: f64,
    /// Hash of the final state.
    pub state_hash: u64,
    /// The run ended early because the bed came to rest.
    pub came_to_rest: bool,
}

/// How the study runs.
#[derive(Clone, Debug)]
pub struct StudyOptions {
    /// Cases run at the same time.
    pub jobs: usize,
    /// Threads of each run (default: the machine's threads split among the jobs).
    pub threads: Option<usize>,
    /// Show a progress bar (only with one job).
    pub progress: bool,
    /// Set to a signal number (non-zero) to stop the study: the runs going on write a checkpoint
    /// and stop, no further case starts, and the study ends with [`RunStopped::StudyInterrupted`].
    pub stop: Option<Arc<AtomicUsize>>,
    /// Which of the study's runs this invocation makes.
    pub part: StudyPart,
}

/// Which runs of a study one invocation makes. A cluster runs the parts as separate jobs
/// ([`crate::commands::slurm`]); each part keeps the study's rules (skip what finished, resume
/// what was interrupted, refuse what another scenario made).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StudyPart {
    /// The bed, the shared warm start, every case, then the summary and the analyses.
    All,
    /// The bed and the shared warm start only.
    Shared,
    /// One case, once the shared runs have finished; no summary (collect it after the last case).
    Case(String),
}

/// What became of one run of the study.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Run now.
    Ran(DoneMarker),
    /// Finished before; left alone.
    Skipped(DoneMarker),
    /// Failed; the message says why.
    Failed(String),
}

/// What an invocation of the study did.
#[derive(Clone, Debug)]
pub struct StudyReport {
    /// The bed.
    pub bed: Outcome,
    /// The shared run of a warm start.
    pub warm_start: Option<Outcome>,
    /// The cases, in the order of the file.
    pub cases: Vec<(String, Outcome)>,
    /// The summary files written (none when only a part of the study ran).
    pub summary: Option<[PathBuf; 2]>,
    /// The study's analysis files (overlays, summary with the findings); empty when no case sampled.
    pub analysis: Vec<PathBuf>,
}

/// The default output folder of a study: `out/<file stem>`.
pub fn default_output(study: &Path) -> PathBuf {
    Path::new("out").join(study.file_stem().unwrap_or_default())
}

/// 64-bit FNV-1a of a text: the identity of a scenario in the markers.
pub fn text_hash(text: &str) -> u64 {
    text.bytes()
        .fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

/// `a` is `b` or a field inside it (`gas` of `gas.forces.lift`).
fn within(b: &str, a: &str) -> bool {
    a == b || a.strip_prefix(b).is_some_and(|rest| rest.starts_with('.'))
}

/// The key the study sets itself.
const CREATION_KEY: &str = "particles.creation";

/// The bed's checkpoint, relative to a case's folder.
fn bed_checkpoint_from_case() -> PathBuf {
    Path::new("..").join(BED_FOLDER).join(FINAL_CHECKPOINT)
}

/// `creation` (a `Checkpoint` or a `WarmStart`) pointing at `path`.
fn pointed_at(creation: &CreationSpec, path: &Path) -> CreationSpec {
    let path = path.to_path_buf();
    match creation {
        CreationSpec::WarmStart { .. } => CreationSpec::WarmStart { path },
        _ => CreationSpec::Checkpoint { path },
    }
}

/// Why `name`, the name of a `what` (`case`, `run`), cannot name its folder, if it cannot.
pub(crate) fn check_name(name: &str, what: &str) -> Option<String> {
    if name.is_empty() {
        return Some(format!("a {what} name cannot be empty"));
    }
    if name.len() > MAX_NAME_LENGTH {
        return Some(format!("{what} name `{name}` is longer than {MAX_NAME_LENGTH} characters"));
    }
    if !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        return Some(format!(
            "{what} name `{name}` is not a safe folder name: use letters, digits, `_` and `-` only"
        ));
    }
    None
}

impl Study {
    /// Read the study at `file`, check it, its bed, its base and every case, to run into `out`.
    pub fn load(file: &Path, out: &Path) -> Result<Self, StudyError> {
        let text = std::fs::read_to_string(file).map_err(|source| StudyError::Io {
            file: file.to_path_buf(),
            source,
        })?;
        let spec: StudySpec = ron::from_str(&text).map_err(|e| StudyError::Syntax {
            file: file.to_path_buf(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })?;
        let study_error = |message: String| StudyError::Study {
            file: file.to_path_buf(),
            message,
        };
        if spec.cases.is_empty() {
            return Err(study_error("it lists no cases".into()));
        }
        if let Some(block) = spec.block.filter(|b| !(b.is_finite() && *b > 0.0)) {
            return Err(study_error(format!("block = {block} s: the blocks must be a time > 0")));
        }
        let mut seen = BTreeSet::new();
        for case in &spec.cases {
            if let Some(message) = check_name(&case.name, "case") {
                return Err(study_error(message));
            }
            if case.name.eq_ignore_ascii_case(BED_FOLDER) || case.name.eq_ignore_ascii_case(WARM_START_FOLDER) {
                return Err(study_error(format!(
                    "case name `{}` is the folder of the {}: choose another",
                    case.name,
                    if case.name.eq_ignore_ascii_case(BED_FOLDER) {
                        "bed"
                    } else {
                        "shared warm-start state"
                    }
                )));
            }
            if !seen.insert(case.name.to_ascii_lowercase()) {
                return Err(study_error(format!(
                    "case name `{}` is used twice (names differing only in case count as the same folder)",
                    case.name
                )));
            }
        }
        let dir = file.parent().unwrap_or(Path::new("."));
        let bed_file = dir.join(&spec.bed);
        let bed = read_scenario(&bed_file)
            .and_then(|s| validate(s, &bed_file))
            .map_err(|source| StudyError::Scenario {
                file: file.to_path_buf(),
                role: "bed",
                source: Box::new(source),
            })?;
        let bed_hash = text_hash(&resolved_text(&bed.scenario).map_err(|e| study_error(format!("cannot write out the bed: {e}")))?);
        let base_file = dir.join(&spec.base);
        let base = read_scenario(&base_file).map_err(|source| StudyError::Scenario {
            file: file.to_path_buf(),
            role: "base",
            source: Box::new(source),
        })?;
        let bed_checkpoint = absolute_checkpoint(file, out, BED_FOLDER)?;
        let bed_start = CreationSpec::Checkpoint {
            path: bed_checkpoint_from_case(),
        };
        let warm_start = match spec.warm_start {
            None => None,
            Some(w) => {
                if let Some(message) = time_refusal(w.time, &base) {
                    return Err(study_error(message));
                }
                let shared = CaseSpec {
                    name: WARM_START_FOLDER.into(),
                    set: KeySettings::default(),
                };
                Some(SharedStart {
                    time: w.time,
                    run: prepare_case(file, &drag_only(&base, w.time), shared, (&bed_start, &bed_checkpoint), out)?,
                    checkpoint: absolute_checkpoint(file, out, WARM_START_FOLDER)?,
                })
            }
        };
        let case_start = match &warm_start {
            None => (bed_start.clone(), bed_checkpoint.clone()),
            Some(w) => (
                CreationSpec::WarmStart {
                    path: shared_state_from_case(),
                },
                w.checkpoint.clone(),
            ),
        };
        let cases = spec
            .cases
            .into_iter()
            .map(|case| prepare_case(file, &base, case, (&case_start.0, &case_start.1), out))
            .collect::<Result<Vec<_>, _>>()?;
        if let Some(w) = &warm_start {
            for case in &cases {
                if let Some(message) = case_refusal(w.time, &case.scenario, &w.run.scenario) {
                    return Err(StudyError::Case {
                        file: file.to_path_buf(),
                        case: case.name.clone(),
                        key: Some("warm_start".into()),
                        message,
                    });
                }
            }
        }
        Ok(Self {
            file: file.to_path_buf(),
            out: out.to_path_buf(),
            bed,
            bed_hash,
            bed_checkpoint,
            warm_start,
            block: spec.block,
            cases,
        })
    }

    /// The folder of a case.
    pub fn case_folder(&self, name: &str) -> PathBuf {
        self.out.join(name)
    }

    /// The plan of a case, the checkpoint it starts from (the bed's, or the shared run's) read
    /// and checked against its particles.
    fn case_plan(&self, case: &PreparedCase) -> Result<RunPlan, StudyError> {
        let start = self.warm_start.as_ref().map_or(&self.bed_checkpoint, |w| &w.checkpoint);
        case_plan_at(case, start, &self.case_folder(&case.name)).map_err(|problems| refused(&self.file, case, &problems))
    }
}

/// The final checkpoint of the run in `out/folder`, by an absolute path.
fn absolute_checkpoint(study: &Path, out: &Path, folder: &str) -> Result<PathBuf, StudyError> {
    std::path::absolute(out.join(folder).join(FINAL_CHECKPOINT)).map_err(|e| StudyError::Study {
        file: study.to_path_buf(),
        message: format!("cannot resolve the output folder {}: {e}", out.display()),
    })
}

fn refused(study: &Path, case: &PreparedCase, problems: &[Problem]) -> StudyError {
    StudyError::Case {
        file: study.to_path_buf(),
        case: case.name.clone(),
        key: None,
        message: format!(
            "refused before the run:\n{}",
            problems.iter().map(|p| format!("  - {p}")).collect::<Vec<_>>().join("\n")
        ),
    }
}

/// Validate a case with its particles (or, warm-started, its whole state) taken from
/// `start_checkpoint`; the plan keeps the case's own (relative) creation, which is what its
/// `scenario.ron` says.
fn case_plan_at(case: &PreparedCase, start_checkpoint: &Path, folder: &Path) -> Result<RunPlan, Vec<Problem>> {
    let mut scenario = case.scenario.clone();
    scenario.particles.creation = pointed_at(&case.scenario.particles.creation, start_checkpoint);
    match validate(scenario, &folder.join("scenario.ron")) {
        Ok(mut plan) => {
            plan.scenario.particles.creation = case.scenario.particles.creation.clone();
            Ok(plan)
        }
        Err(ScenarioError::Invalid { problems, .. }) => Err(problems),
        Err(other) => Err(vec![Problem {
            field: "scenario".into(),
            value: "-".into(),
            reason: other.to_string(),
        }]),
    }
}

/// Set a case's keys on the resolved base, start it as `start` says (its creation relative to
/// the case's folder, and the checkpoint by an absolute path) and check everything that does
/// not need that checkpoint itself.
fn prepare_case(
    study: &Path,
    base: &Scenario,
    case: CaseSpec,
    start: (&CreationSpec, &Path),
    out: &Path,
) -> Result<PreparedCase, StudyError> {
    let error = |key: Option<&str>, message: String| StudyError::Case {
        file: study.to_path_buf(),
        case: case.name.clone(),
        key: key.map(str::to_string),
        message,
    };
    for (key, _) in &case.set.0 {
        if within(key, CREATION_KEY) || within(CREATION_KEY, key) {
            return Err(error(
                Some(key),
                format!(
                    "every case starts from the study's shared state (the bed's {FINAL_CHECKPOINT}, or the warm start's): the study sets `{CREATION_KEY}` itself"
                ),
            ));
        }
    }
    let mut scenario = set_keys(base, &case.set).map_err(|e| error(Some(&e.key), e.message))?;
    scenario.particles.creation = start.0.clone();
    let hash = text_hash(&resolved_text(&scenario).map_err(|e| error(None, format!("cannot write out the scenario: {e}")))?);
    let prepared = PreparedCase {
        name: case.name.clone(),
        set: case.set.clone(),
        scenario,
        hash,
    };
    if let Err(problems) = case_plan_at(&prepared, start.1, &out.join(&case.name)) {
        // The start's checkpoint is checked against the case once it is made.
        let rest: Vec<Problem> = problems.into_iter().filter(|p| p.field != format!("{CREATION_KEY}.path")).collect();
        if !rest.is_empty() {
            return Err(refused(study, &prepared, &rest));
        }
    }
    Ok(prepared)
}

/// Where a run folder stands.
pub(crate) enum Status {
    /// Finished, from the same scenario.
    Done(DoneMarker),
    /// Finished from the same scenario with an earlier `end_time`: it goes on from its final
    /// state to the later end.
    Extended(DoneMarker),
    /// Finished from another scenario.
    Changed,
    /// Not started or interrupted.
    Pending,
}

/// The state of the run folder of `scenario`, whose text hashes to `hash`; `needs_checkpoint`: a
/// finished run also needs its `final.ckpt` (the bed's, which the cases start from).
pub(crate) fn status(folder: &Path, hash: u64, needs_checkpoint: bool, scenario: &Scenario) -> Status {
    let Some(marker) = std::fs::read_to_string(folder.join(DONE_MARKER))
        .ok()
        .and_then(|text| ron::from_str::<DoneMarker>(&text).ok())
    else {
        return Status::Pending;
    };
    if marker.scenario_hash != hash {
        if extends(folder, scenario) {
            Status::Extended(marker)
        } else {
            Status::Changed
        }
    } else if needs_checkpoint && !folder.join(FINAL_CHECKPOINT).is_file() {
        Status::Pending
    } else {
        Status::Done(marker)
    }
}

/// Whether the finished run in `folder` is the run of `scenario` with an earlier end: its
/// `scenario.ron` is `scenario` apart from an `end_time` that `scenario` raises, and its final
/// state is there to go on from (as `run --resume` would).
fn extends(folder: &Path, scenario: &Scenario) -> bool {
    folder.join(FINAL_CHECKPOINT).is_file()
        && read_scenario(&folder.join(SCENARIO_FILE)).is_ok_and(|mut ran| {
            let earlier = ran.end_time < scenario.end_time;
            ran.end_time = scenario.end_time;
            earlier && ran == *scenario
        })
}

/// Files a run writes into its folder (see [`is_run_file`]), and `done.ron`; an interrupted
/// run's folder holds only these (and the folders of its analyses and kept checkpoints).
fn written_by_a_run(name: &str) -> bool {
    name == DONE_MARKER || is_run_file(name)
}

/// Empty the folder of an interrupted run, refusing to touch a folder holding anything else.
fn clear_run_folder(folder: &Path) -> Result<()> {
    let entries = match std::fs::read_dir(folder) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", folder.display())),
    };
    let mut ours = Vec::new();
    let mut folders = Vec::new();
    let mut foreign = Vec::new();
    for entry in entries {
        let entry = entry.with_context(|| format!("cannot read {}", folder.display()))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if entry.file_type().is_ok_and(|t| t.is_file()) && written_by_a_run(&name) {
            ours.push(entry.path());
        } else if entry.file_type().is_ok_and(|t| t.is_dir()) && (name == ANALYSIS_DIR || name == KEPT_CHECKPOINTS) {
            folders.push(entry.path());
        } else {
            foreign.push(name);
        }
    }
    if !foreign.is_empty() {
        bail!(
            "{} holds an unfinished run and files no run writes ({}): move them away or remove the folder",
            folder.display(),
            foreign.join(", ")
        );
    }
    for path in ours {
        std::fs::remove_file(&path).with_context(|| format!("cannot remove {}", path.display()))?;
    }
    for dir in folders {
        std::fs::remove_dir_all(&dir).with_context(|| format!("cannot remove {}", dir.display()))?;
    }
    Ok(())
}

fn marker_of(
    summary: &RunSummary,
    plan_time_step: f64,
    scenario_hash: u64,
    bed_state_hash: Option<u64>,
    warm_start: Option<WarmStartRecord>,
) -> DoneMarker {
    DoneMarker {
        scenario_hash,
        bed_state_hash,
        warm_start,
        steps: summary.last_step,
        simulated_seconds: summary.last_step as f64 * plan_time_step,
        wall_seconds: summary.wall_seconds,
        throughput: summary.throughput,
        state_hash: summary.state_hash,
        came_to_rest: summary.came_to_rest,
    }
}

/// Run `plan` into `folder` and write its marker: with `may_resume`, continued from the
/// folder's checkpoint when an interrupted run of the same scenario left one that is not past
/// its end (see [`resume_point`]), else afresh in the cleared folder.
pub(crate) fn run_into(
    plan: RunPlan,
    folder: &Path,
    options: RunOptions,
    hash: u64,
    bed_state_hash: Option<u64>,
    may_resume: bool,
) -> Result<DoneMarker> {
    let resumable = if may_resume { resume_point(&plan, folder).ok() } else { None };
    let start = match resumable {
        Some((_, Start::Resume { checkpoint, path })) if checkpoint.step <= plan.steps => Start::Resume { checkpoint, path },
        _ => {
            clear_run_folder(folder)?;
            Start::Fresh
        }
    };
    let dt = plan.scenario.time_step;
    let warm_start = WarmStartRecord::of_plan(&plan);
    let summary = run_with(plan, folder, &options, start)?;
    let marker = marker_of(&summary, dt, hash, bed_state_hash, warm_start);
    let text = ron::ser::to_string_pretty(&marker, ron::ser::PrettyConfig::default()).context("cannot encode the marker")?;
    let path = folder.join(DONE_MARKER);
    write_atomic(&path, text.as_bytes()).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(marker)
}

/// Run the study: the bed unless finished, then every unfinished case, `options.jobs` at a time.
/// Refuses before running anything when a finished folder comes from another scenario or a
/// case does not fit the bed; a case that fails is reported and the others go on.
pub fn run_study(study: &Study, options: &StudyOptions) -> Result<StudyReport> {
    if options.jobs == 0 {
        bail!("--jobs = 0: at least one job is needed");
    }
    if options.threads == Some(0) {
        bail!("--threads = 0: at least one thread is needed");
    }
    let study_error = |message: String| StudyError::Study {
        file: study.file.clone(),
        message,
    };
    let selected: Vec<&PreparedCase> = match &options.part {
        StudyPart::All => study.cases.iter().collect(),
        StudyPart::Shared => Vec::new(),
        StudyPart::Case(name) => match study.cases.iter().find(|c| &c.name == name) {
            Some(case) => vec![case],
            None => {
                return Err(study_error(format!(
                    "it has no case `{name}` (its cases: {})",
                    study.cases.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
                ))
                .into());
            }
        },
    };
    std::fs::create_dir_all(&study.out).with_context(|| format!("cannot create output folder {}", study.out.display()))?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let bed_folder = study.out.join(BED_FOLDER);
    let bed_status = status(&bed_folder, study.bed_hash, true, &study.bed.scenario);
    let statuses: Vec<Status> = selected
        .iter()
        .map(|c| status(&study.case_folder(&c.name), c.hash, false, &c.scenario))
        .collect();
    let warm_folder = study.out.join(WARM_START_FOLDER);
    let warm_status = study
        .warm_start
        .as_ref()
        .map(|w| status(&warm_folder, w.run.hash, true, &w.run.scenario));
    let mut changed: Vec<PathBuf> = Vec::new();
    if matches!(bed_status, Status::Changed) {
        changed.push(bed_folder.clone());
    }
    if matches!(warm_status, Some(Status::Changed)) {
        changed.push(warm_folder.clone());
    }
    changed.extend(
        selected
            .iter()
            .zip(&statuses)
            .filter(|(_, s)| matches!(s, Status::Changed))
            .map(|(c, _)| study.case_folder(&c.name)),
    );
    if !changed.is_empty() {
        return Err(study_error(format!(
            "finished runs come from other scenarios than the study's now (the study, its scenarios or the program changed since): {}; remove them to run them again, or choose another --out",
            changed.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
        ))
        .into());
    }

    if let StudyPart::Case(name) = &options.part {
        let unfinished = |folder: &Path, status: &Status| (!matches!(status, Status::Done(_))).then(|| folder.display().to_string());
        let waiting: Vec<String> = unfinished(&bed_folder, &bed_status)
            .into_iter()
            .chain(warm_status.as_ref().and_then(|s| unfinished(&warm_folder, s)))
            .collect();
        if !waiting.is_empty() {
            return Err(study_error(format!(
                "case {name} starts from the shared runs, and {} has not finished: run `spheroflow study {} --out {} --shared` first",
                waiting.join(" and "),
                study.file.display(),
                study.out.display()
            ))
            .into());
        }
    }
    let (bed, bed_state) = match bed_status {
        Status::Done(marker) => {
            eprintln!("study: bed finished before, skipped");
            let state = marker.state_hash;
            (Outcome::Skipped(marker), state)
        }
        Status::Changed | Status::Pending | Status::Extended(_) => {
            eprintln!("study: bed started");
            let start = Instant::now();
            let bed_options = RunOptions {
                threads: options.threads.unwrap_or(cores),
                progress: options.progress,
                stop: options.stop.clone(),
                processes: Default::default(),
            };
            let marker = run_into(study.bed.clone(), &bed_folder, bed_options, study.bed_hash, None, true)
                .with_context(|| format!("study {}: the bed failed", study.file.display()))?;
            eprintln!("study: bed finished in {:.1} s", start.elapsed().as_secs_f64());
            let state = marker.state_hash;
            (Outcome::Ran(marker), state)
        }
    };
    // A run interrupted before this invocation started from the state there was then; when that
    // state is made again now, it starts again from the new one.
    let bed_kept = matches!(bed, Outcome::Skipped(_));
    let (warm_start, start_state, start_kept, start_folder) = match (&study.warm_start, warm_status) {
        (Some(shared), Some(warm_status)) => {
            let (outcome, state, kept) = match warm_status {
                Status::Done(marker) if marker.bed_state_hash == Some(bed_state) => {
                    eprintln!("study: {WARM_START_FOLDER} finished before, skipped");
                    let state = marker.state_hash;
                    (Outcome::Skipped(marker), state, bed_kept)
                }
                Status::Done(m) | Status::Extended(m) if m.bed_state_hash != Some(bed_state) => {
                    return Err(study_error(format!(
                        "the shared warm-start state in {} was made from another bed than the one in {} now: remove it to make it again",
                        warm_folder.display(),
                        bed_folder.display()
                    ))
                    .into());
                }
                Status::Done(_) | Status::Changed | Status::Pending | Status::Extended(_) => {
                    eprintln!("study: {WARM_START_FOLDER} started (drag only, to t = {} s)", shared.time);
                    let start = Instant::now();
                    let plan = case_plan_at(&shared.run, &study.bed_checkpoint, &warm_folder)
                        .map_err(|problems| refused(&study.file, &shared.run, &problems))?;
                    let warm_options = RunOptions {
                        threads: options.threads.unwrap_or(cores),
                        progress: options.progress,
                        stop: options.stop.clone(),
                        processes: Default::default(),
                    };
                    let marker = run_into(plan, &warm_folder, warm_options, shared.run.hash, Some(bed_state), bed_kept)
                        .with_context(|| format!("study {}: the shared warm-start run failed", study.file.display()))?;
                    eprintln!("study: {WARM_START_FOLDER} finished in {:.1} s", start.elapsed().as_secs_f64());
                    let state = marker.state_hash;
                    (Outcome::Ran(marker), state, false)
                }
            };
            (Some(outcome), state, kept, &warm_folder)
        }
        _ => (None, bed_state, bed_kept, &bed_folder),
    };
    let other_start: Vec<&str> = selected
        .iter()
        .zip(&statuses)
        .filter(|(_, s)| matches!(s, Status::Done(m) | Status::Extended(m) if m.bed_state_hash != Some(start_state)))
        .map(|(c, _)| c.name.as_str())
        .collect();
    if !other_start.is_empty() {
        return Err(study_error(format!(
            "cases {} were run from another state than the one in {} now: remove their folders to run them again",
            other_start.join(", "),
            start_folder.display()
        ))
        .into());
    }
    let mut pending = Vec::new();
    for (index, (case, status)) in selected.iter().zip(&statuses).enumerate() {
        if matches!(status, Status::Pending | Status::Extended(_)) {
            pending.push((index, study.case_plan(case)?));
        }
    }

    let threads = options.threads.unwrap_or((cores / options.jobs).max(1));
    let progress = options.progress && options.jobs == 1;
    let mut outcomes: Vec<Option<Outcome>> = statuses
        .into_iter()
        .zip(&selected)
        .map(|(s, c)| match s {
            Status::Done(m) => {
                eprintln!("study: {} finished before, skipped", c.name);
                Some(Outcome::Skipped(m))
            }
            _ => None,
        })
        .collect();
    let stopped = || stop_signal(&options.stop).is_some();
    let workers = options.jobs.min(pending.len());
    let queue = Mutex::new(pending.into_iter());
    let results = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    if stopped() {
                        break;
                    }
                    let next = queue.lock().unwrap_or_else(PoisonError::into_inner).next();
                    let Some((index, plan)) = next else { break };
                    let case = selected[index];
                    eprintln!("study: {} started", case.name);
                    let start = Instant::now();
                    let run_options = RunOptions {
                        threads,
                        progress,
                        stop: options.stop.clone(),
                        processes: Default::default(),
                    };
                    let outcome = match run_into(
                        plan,
                        &study.case_folder(&case.name),
                        run_options,
                        case.hash,
                        Some(start_state),
                        start_kept,
                    ) {
                        Ok(marker) => {
                            eprintln!("study: {} finished in {:.1} s", case.name, start.elapsed().as_secs_f64());
                            Outcome::Ran(marker)
                        }
                        Err(e) => {
                            eprintln!("study: {} failed: {e:#}", case.name);
                            Outcome::Failed(format!("{e:#}"))
                        }
                    };
                    results.lock().unwrap_or_else(PoisonError::into_inner).push((index, outcome));
                }
            });
        }
    });
    for (index, outcome) in results.into_inner().unwrap_or_else(PoisonError::into_inner) {
        outcomes[index] = Some(outcome);
    }
    let cases: Vec<(String, Outcome)> = selected
        .iter()
        .zip(outcomes)
        .map(|(c, o)| (c.name.clone(), o.unwrap_or_else(|| Outcome::Failed("not run".into()))))
        .collect();
    if options.part != StudyPart::All {
        if let Some(signal) = stop_signal(&options.stop) {
            return Err(RunStopped::StudyInterrupted { signal }.into());
        }
        return Ok(StudyReport {
            bed,
            warm_start,
            cases,
            summary: None,
            analysis: Vec::new(),
        });
    }
    let summary = Some(write_summary(study, &bed, warm_start.as_ref(), &cases)?);
    if let Some(signal) = stop_signal(&options.stop) {
        return Err(RunStopped::StudyInterrupted { signal }.into());
    }
    let analysis = write_study_analysis(study, &cases)?;
    Ok(StudyReport {
        bed,
        warm_start,
        cases,
        summary,
        analysis,
    })
}

/// The analyses of the finished cases that sampled, overlaid into `STUDY_OUT/analysis/` with the
/// study's findings; the files written (none when no case sampled).
pub(crate) fn write_study_analysis(study: &Study, cases: &[(String, Outcome)]) -> Result<Vec<PathBuf>> {
    let mut analyses = Vec::new();
    let mut blocks = Vec::new();
    for (name, outcome) in cases {
        if matches!(outcome, Outcome::Failed(_)) {
            continue;
        }
        let folder = study.case_folder(name);
        if let Some(analysis) =
            whole_run_analysis(&folder).with_context(|| format!("cannot analyse case {name} in {}", folder.display()))?
        {
            analyses.push((name.clone(), analysis));
            if let Some(block) = study.block {
                let summaries =
                    block_summaries(&folder, None, block).with_context(|| format!("cannot cut case {name} into blocks of {block} s"))?;
                summaries.write(&folder.join(ANALYSIS_DIR), name)?;
                blocks.push(summaries);
            }
        }
    }
    if analyses.is_empty() {
        return Ok(Vec::new());
    }
    let dir = study.out.join(ANALYSIS_DIR);
    let mut analysis = StudyAnalysis::new(analyses)?;
    if study.block.is_some() {
        analysis = analysis.with_blocks(blocks)?;
    }
    Ok(analysis.write(&dir)?)
}

/// Column of the pressure drop in a run's `log.csv` (see [`crate::output::run_log::GAS_COLUMNS`]).
const PRESSURE_DROP_COLUMN: &str = "pressure_drop_Pa";

/// Mean of the pressure drop over the lines of a run's log, when it has a gas.
pub fn mean_pressure_drop(log: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(log).ok()?;
    let mut lines = text.lines();
    let column = lines.next()?.split(',').position(|c| c == PRESSURE_DROP_COLUMN)?;
    let values: Vec<f64> = lines.filter_map(|l| l.split(',').nth(column)?.parse().ok()).collect();
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

/// One row of the summary.
struct Row {
    name: String,
    set: String,
    marker: DoneMarker,
    pressure_drop: Option<f64>,
}

fn csv_quote(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

/// Write `summary.csv` and `summary.md` over the finished cases.
pub(crate) fn write_summary(
    study: &Study,
    bed: &Outcome,
    warm_start: Option<&Outcome>,
    cases: &[(String, Outcome)],
) -> Result<[PathBuf; 2]> {
    let rows: Vec<Row> = study
        .cases
        .iter()
        .zip(cases)
        .filter_map(|(case, (_, outcome))| match outcome {
            Outcome::Ran(m) | Outcome::Skipped(m) => Some(Row {
                name: case.name.clone(),
                set: case.set.0.iter().map(|(k, v)| format!("{k} = {v}")).collect::<Vec<_>>().join("; "),
                marker: m.clone(),
                pressure_drop: mean_pressure_drop(&study.case_folder(&case.name).join("log.csv")),
            }),
            Outcome::Failed(_) => None,
        })
        .collect();
    // A warm-started case simulated from its warm start's time on.
    let per_simulated = |m: &DoneMarker| m.wall_seconds / (m.simulated_seconds - m.warm_start.as_ref().map_or(0.0, |w| w.time));
    let mut csv =
        String::from("case,set,steps,simulated_s,wall_s,wall_s_per_simulated_s,particle_steps_per_s,state_hash,mean_pressure_drop_Pa\n");
    for r in &rows {
        let m = &r.marker;
        csv.push_str(&format!(
            "{},{},{},{:.9e},{:.6e},{:.6e},{:.6e},{:016x},{}\n",
            r.name,
            csv_quote(&r.set),
            m.steps,
            m.simulated_seconds,
            m.wall_seconds,
            per_simulated(m),
            m.throughput,
            m.state_hash,
            r.pressure_drop.map(|p| format!("{p:.6e}")).unwrap_or_default()
        ));
    }
    let mut md = format!("# Study {}\n\n", study.file.display());
    if let Outcome::Ran(m) | Outcome::Skipped(m) = bed {
        md.push_str(&format!(
            "Bed: {} steps, {:.4} s simulated, {:.1} s wall, final state hash `{:016x}`.\n\n",
            m.steps, m.simulated_seconds, m.wall_seconds, m.state_hash
        ));
    }
    if let (Some(shared), Some(Outcome::Ran(m) | Outcome::Skipped(m))) = (&study.warm_start, warm_start) {
        md.push_str(&format!(
            "Warm start: every case branches at t = {} s from the shared drag-only state in `{WARM_START_FOLDER}/` ({} steps from the bed, {:.1} s wall, state hash `{:016x}`); their steps and simulated time below count from t = 0, their wall seconds per simulated second from t0.\n\n",
            shared.time, m.steps, m.wall_seconds, m.state_hash
        ));
    }
    md.push_str(
        "| case | set | steps | simulated (s) | wall (s) | wall s per simulated s | particle-steps/s | state hash | mean Δp (Pa) |\n",
    );
    md.push_str("|---|---|---|---|---|---|---|---|---|\n");
    for r in &rows {
        let m = &r.marker;
        md.push_str(&format!(
            "| {} | {} | {} | {:.4} | {:.1} | {:.1} | {:.3e} | `{:016x}` | {} |\n",
            r.name,
            if r.set.is_empty() {
                "—".to_string()
            } else {
                format!("`{}`", r.set.replace('|', "\\|"))
            },
            m.steps,
            m.simulated_seconds,
            m.wall_seconds,
            per_simulated(m),
            m.throughput,
            m.state_hash,
            r.pressure_drop.map(|p| format!("{p:.1}")).unwrap_or_else(|| "—".into())
        ));
    }
    let unfinished: Vec<&str> = cases
        .iter()
        .filter(|(_, o)| matches!(o, Outcome::Failed(_)))
        .map(|(n, _)| n.as_str())
        .collect();
    if !unfinished.is_empty() {
        md.push_str(&format!("\nNot finished: {}.\n", unfinished.join(", ")));
    }
    let paths = [study.out.join("summary.csv"), study.out.join("summary.md")];
    for (path, text) in paths.iter().zip([csv, md]) {
        write_atomic(path, text.as_bytes()).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(paths)
}

impl StudyReport {
    /// Names of the cases that failed.
    pub fn failed(&self) -> Vec<&str> {
        self.cases
            .iter()
            .filter(|(_, o)| matches!(o, Outcome::Failed(_)))
            .map(|(n, _)| n.as_str())
            .collect()
    }

    /// One line per run (ran, skipped or failed, with its wall time and state hash) and where the
    /// summary is.
    pub fn render(&self) -> String {
        let line = |name: &str, outcome: &Outcome| match outcome {
            Outcome::Ran(m) => format!(
                "{name}: ran {} steps in {:.1} s, state hash {:016x}\n",
                m.steps, m.wall_seconds, m.state_hash
            ),
            Outcome::Skipped(m) => format!("{name}: skipped (finished before), state hash {:016x}\n", m.state_hash),
            Outcome::Failed(e) => format!("{name}: FAILED: {e}\n"),
        };
        let mut text = line(BED_FOLDER, &self.bed);
        if let Some(shared) = &self.warm_start {
            text.push_str(&line(WARM_START_FOLDER, shared));
        }
        for (name, outcome) in &self.cases {
            text.push_str(&line(name, outcome));
        }
        if let Some([csv, md]) = &self.summary {
            text.push_str(&format!("summary in {} and {}\n", csv.display(), md.display()));
        }
        if let Some(first) = self.analysis.first() {
            let dir = first.parent().unwrap_or(first);
            text.push_str(&format!(
                "analyses of the cases, overlaid, in {} ({} files)\n",
                dir.display(),
                self.analysis.len()
            ));
        }
        text
    }
}

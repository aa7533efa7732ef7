//! Where `spheroflow run SCENARIO --resume PATH` continues: the run folder and the checkpoint,
//! checked against the scenario. A run continues only the scenario it ran (its `end_time` may
//! change, to stop earlier or go on longer); PATH is the run's output folder, whose latest
//! checkpoint is taken, or one checkpoint file in it (or in its `checkpoints/` folder).

use crate::input::key_path::differences;
use crate::input::parse::read_scenario;
use crate::input::scenario::Scenario;
use crate::input::validate::RunPlan;
use crate::run::checkpoint::Checkpoint;
use crate::run::run_folder::{CHECKPOINT_FILE, FINAL_CHECKPOINT, KEPT_CHECKPOINTS, SCENARIO_FILE};
use crate::run::run_loop::Start;
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

/// The output folder and start of the run of `plan` continued from `path`. A folder with the
/// run's scenario and no checkpoint yet starts afresh ([`Start::Fresh`]).
pub fn resume_point(plan: &RunPlan, path: &Path) -> Result<(PathBuf, Start)> {
    let (folder, file) = if path.is_file() {
        let here = |p: Option<&Path>| p.filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf();
        let parent = here(path.parent());
        let folder = if parent.file_name().is_some_and(|n| n == KEPT_CHECKPOINTS) {
            here(parent.parent())
        } else {
            parent
        };
        (folder, Some(path.to_path_buf()))
    } else if path.is_dir() {
        (path.to_path_buf(), None)
    } else {
        bail!("--resume {}: no such run folder or checkpoint", path.display());
    };
    let stored = folder.join(SCENARIO_FILE);
    if !stored.is_file() {
        bail!(
            "--resume {}: {} holds no run to continue (it has no {SCENARIO_FILE})",
            path.display(),
            folder.display()
        );
    }
    let ran = read_scenario(&stored).with_context(|| format!("--resume {}: the run's scenario", path.display()))?;
    if let Some(keys) = differing_keys(&ran, &plan.scenario) {
        bail!(
            "--resume {}: {} is not the scenario of the run in {} (it differs in {}); a run continues only the scenario it ran, apart from end_time",
            path.display(),
            plan.file.display(),
            folder.display(),
            keys.join(", ")
        );
    }
    let candidates = match file {
        Some(file) => vec![file],
        None => [CHECKPOINT_FILE, FINAL_CHECKPOINT]
            .iter()
            .map(|name| folder.join(name))
            .filter(|p| p.is_file())
            .collect(),
    };
    let mut latest: Option<(Checkpoint, PathBuf)> = None;
    for candidate in candidates {
        let checkpoint = Checkpoint::read(&candidate).with_context(|| format!("--resume {}", path.display()))?;
        if latest.as_ref().is_none_or(|(c, _)| checkpoint.step > c.step) {
            latest = Some((checkpoint, candidate));
        }
    }
    let start = match latest {
        Some((checkpoint, path)) => Start::Resume {
            checkpoint: Box::new(checkpoint),
            path,
        },
        None => Start::Fresh,
    };
    Ok((folder, start))
}

/// The keys in which `a` and `b` differ, apart from `end_time`; `None` when they do not.
fn differing_keys(a: &Scenario, b: &Scenario) -> Option<Vec<String>> {
    let mut b = b.clone();
    b.end_time = a.end_time;
    if *a == b {
        return None;
    }
    let mut keys: Vec<String> = differences(a, &b).iter().map(ToString::to_string).collect();
    if keys.is_empty() {
        keys.push("its settings".into());
    }
    Some(keys)
}

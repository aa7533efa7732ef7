//! The names in a run's output folder, in one place: the run writes them, and `resume`, the
//! analyses, studies, validation cases and `render` find them there.

use std::path::Path;

/// Name of the resolved scenario a run leaves in its output folder.
pub const SCENARIO_FILE: &str = "scenario.ron";

/// Name of the checkpoint a run leaves in its output folder at its end.
pub const FINAL_CHECKPOINT: &str = "final.ckpt";

/// Name of the checkpoint a run writes at `output.checkpoint_interval` and when stopped by a
/// signal, replaced each time.
pub const CHECKPOINT_FILE: &str = "checkpoint.ckpt";

/// Folder of the checkpoints kept with `output.keep_checkpoints`.
pub const KEPT_CHECKPOINTS: &str = "checkpoints";

/// Name of the checkpoint of the last state that passed the stability guards, written when a
/// guard stops the run.
pub const LAST_GOOD_CHECKPOINT: &str = "last_good.ckpt";

/// Name of the particle frame of that state.
pub const LAST_GOOD_FRAME: &str = "last_good.vtp";

/// Name of the run log in the output folder.
pub const LOG_FILE: &str = "log.csv";

/// Folder of a run's analysis outputs.
pub const ANALYSIS_DIR: &str = "analysis";

/// The name a run's analyses carry in headings and legends: its folder's name.
pub fn run_name(run_dir: &Path) -> String {
    run_dir
        .canonicalize()
        .ok()
        .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| run_dir.display().to_string())
}

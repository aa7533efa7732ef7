//! What the subcommands share: the scenario with the `--set` keys applied and checked, the
//! `--threads` count, and the signals that stop a run with a checkpoint.

use crate::input::key_settings::{KeySettings, set_keys};
use crate::input::parse::read_scenario;
use crate::input::validate::{RunPlan, validate};
use anyhow::{Context, Result};
use signal_hook::consts::{SIGINT, SIGTERM, SIGUSR1};
use signal_hook::flag;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize};

/// The scenario at `path` with the `--set` keys applied, checked.
pub fn plan(path: &Path, set: &[String]) -> Result<RunPlan> {
    let keys = KeySettings::from_arguments(set).map_err(|e| anyhow::anyhow!("--set {e}"))?;
    let scenario = set_keys(&read_scenario(path)?, &keys).map_err(|e| anyhow::anyhow!("{}: --set {e}", path.display()))?;
    Ok(validate(scenario, path)?)
}

/// The worker threads asked for by `--threads` (all cores by default); 0 is refused.
pub fn threads(requested: Option<usize>) -> Result<usize> {
    match requested {
        Some(0) => anyhow::bail!("--threads = 0: at least one thread is needed"),
        Some(n) => Ok(n),
        None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
    }
}

/// A flag that SIGINT, SIGTERM and SIGUSR1 set to their number, for a run to stop at with a
/// checkpoint; a second signal ends the process at once. SIGUSR1 is the one `mpirun` passes on to
/// the processes of an MPI job (it ends them on SIGINT and SIGTERM), and the one a batch job asks
/// for before its time runs out (Slurm's `--signal=USR1@120`).
pub fn watch_signals() -> Result<Arc<AtomicUsize>> {
    let stop = Arc::new(AtomicUsize::new(0));
    let pending = Arc::new(AtomicBool::new(false));
    for signal in [SIGINT, SIGTERM, SIGUSR1] {
        flag::register_conditional_shutdown(signal, 128 + signal, Arc::clone(&pending)).context("cannot watch for signals")?;
        flag::register(signal, Arc::clone(&pending)).context("cannot watch for signals")?;
        flag::register_usize(signal, Arc::clone(&stop), signal as usize).context("cannot watch for signals")?;
    }
    Ok(stop)
}

//! `spheroflow run`: a checked plan run afresh or continued, with a progress bar on a terminal,
//! stopped with a checkpoint by SIGINT or SIGTERM, and its summary printed.

use super::options::{threads, watch_signals};
use crate::input::validate::RunPlan;
use crate::run::processes::Processes;
use crate::run::resume::resume_point;
use crate::run::run_loop::{RunOptions, RunStopped, Start, default_output, run_with};
use crate::run::simulation::SetupError;
use anyhow::Result;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// `spheroflow run`: afresh into `out` (default: `out/<scenario name>`), or continuing the run at
/// `resume`; SIGINT and SIGTERM stop it with a checkpoint (a second signal ends it at once).
///
/// On the processes of an MPI job (`processes`), every process runs its block of the bed and the
/// first writes the outputs; the others write theirs into a temporary folder they remove. A
/// signal that reaches any of them (mpirun passes SIGINT and SIGTERM on to all) stops them all at
/// the same step, with the first process's checkpoint.
pub fn run(
    plan: RunPlan,
    scenario: &Path,
    out: Option<PathBuf>,
    resume: Option<&Path>,
    threads_requested: Option<usize>,
    processes: Processes,
) -> Result<()> {
    let (out, start) = match resume {
        Some(path) => resume_point(&plan, path)?,
        None => (out.unwrap_or_else(|| default_output(scenario)), Start::Fresh),
    };
    let group = processes.0.clone();
    if !processes.writes_outputs() {
        let scratch = std::env::temp_dir().join(format!("spheroflow-process-{}-{}", processes.rank(), std::process::id()));
        let options = RunOptions {
            threads: threads(threads_requested)?,
            progress: false,
            stop: Some(watch_signals()?),
            processes,
        };
        let result = run_with(plan, &scratch, &options, start);
        let _ = std::fs::remove_dir_all(&scratch);
        // A signal's stop, a guard's and the refusal of a bed too thin for the processes are every
        // process's, and the first reports them.
        return result.map(|_| ()).map_err(|e| {
            if let Some(stop) = e.downcast_ref::<RunStopped>() {
                RunStopped::WithTheFirstProcess { code: stop.exit_code() }.into()
            } else if refused_split(&e) {
                reported_by_the_first(group.as_deref());
                RunStopped::WithTheFirstProcess { code: 1 }.into()
            } else {
                e
            }
        });
    }
    match &start {
        Start::Resume { checkpoint, path } => eprintln!("continuing from {} (step {})", path.display(), checkpoint.step),
        Start::Fresh if resume.is_some() => eprintln!("{} holds no checkpoint yet: starting from the beginning", out.display()),
        Start::Fresh => {}
    }
    let options = RunOptions {
        threads: threads(threads_requested)?,
        progress: std::io::stderr().is_terminal(),
        stop: Some(watch_signals()?),
        processes,
    };
    let summary = match run_with(plan, &out, &options, start) {
        Err(e) if refused_split(&e) => {
            eprintln!("error: {e:#}");
            reported_by_the_first(group.as_deref());
            return Err(RunStopped::WithTheFirstProcess { code: 1 }.into());
        }
        result => result?,
    };
    println!(
        "ran {} steps to t = {:.6} s in {:.1} s ({:.3e} particle-steps/s){}; output in {}",
        summary.steps,
        summary.time,
        summary.wall_seconds,
        summary.throughput,
        if summary.came_to_rest { ", bed at rest" } else { "" },
        out.display()
    );
    println!("final state hash {:016x}", summary.state_hash);
    Ok(())
}

/// Whether `e` is the refusal of a bed too thin for the processes, which every process of an MPI
/// job comes to at set-up, before any exchange.
fn refused_split(e: &anyhow::Error) -> bool {
    matches!(e.downcast_ref::<SetupError>(), Some(SetupError::Decomposition(_)))
}

/// The processes of `group` meet once the first has written its report of a refusal, so that
/// none ends before the report is out: mpirun ends the whole job as soon as one process fails,
/// and it could otherwise end the first before it had said why.
fn reported_by_the_first(group: Option<&dyn spheroflow_systems::process_group::ProcessGroup>) {
    if let Some(group) = group {
        group.any(false);
    }
}

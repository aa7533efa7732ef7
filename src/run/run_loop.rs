//! The run loop: step the simulation to its end time, with a progress bar, the energy log, VTK
//! frames at their interval, the samples for the analyses, the stability guards, checkpoints of
//! the whole state at their interval and on SIGINT/SIGTERM, and a final checkpoint. Every file is
//! whole at every moment, so a run that stops midway keeps what it wrote, and a run continued from
//! a checkpoint (`--resume`) writes bit for bit what the uninterrupted run would have.

use crate::input::validate::RunPlan;
use crate::output::atomic::{TEMPORARY_SUFFIX, remove_if_present, remove_temporaries, write_atomic};
use crate::output::sample_file::SAMPLES_FILE;
use crate::output::vtk::particles_vtp;
use crate::run::cadence::{Cadence, Event};
use crate::run::checkpoint::Checkpoint;
use crate::run::processes::Processes;
use crate::run::run_folder::{
    CHECKPOINT_FILE, FINAL_CHECKPOINT, KEPT_CHECKPOINTS, LAST_GOOD_CHECKPOINT, LAST_GOOD_FRAME, LOG_FILE, SCENARIO_FILE,
};
use crate::run::run_outputs::RunOutputs;
use crate::run::simulation::Simulation;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use spheroflow_systems::decomposed_bed::DecomposedBed;
use spheroflow_systems::stability::Instability;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// How a run went.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// Steps taken by this invocation.
    pub steps: u64,
    /// Step reached: the steps of the whole run, over every invocation that continued it.
    pub last_step: u64,
    /// Simulated time reached (s).
    pub time: f64,
    /// Wall time (s).
    pub wall_seconds: f64,
    /// Particle-steps per second of wall time.
    pub throughput: f64,
    /// Hash of the final state (see [`Simulation::state_hash`]).
    pub state_hash: u64,
    /// The run ended early because the bed came to rest.
    pub came_to_rest: bool,
}

/// How a run is carried out.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Worker threads.
    pub threads: usize,
    /// Show a progress bar on the terminal.
    pub progress: bool,
    /// Set to a signal number (non-zero) to stop the run: it writes a checkpoint of the state
    /// after the step in progress and stops with [`RunStopped::Interrupted`].
    pub stop: Option<Arc<AtomicUsize>>,
    /// The processes the bed is split over (one, unless an MPI job's).
    pub processes: Processes,
}

/// Where a run starts.
#[derive(Clone, Debug)]
pub enum Start {
    /// From the scenario's initial state, with new outputs.
    Fresh,
    /// From a checkpoint a run of the same scenario wrote into the output folder, continuing
    /// its outputs.
    Resume {
        /// The checkpoint.
        checkpoint: Box<Checkpoint>,
        /// Its file.
        path: PathBuf,
    },
}

/// Why a run stopped before its end, with what it left for the user.
#[derive(Debug, thiserror::Error)]
pub enum RunStopped {
    /// A signal asked the run to stop.
    #[error(
        "stopped by signal {signal} after step {step} (t = {time:.6} s); the state is in {}: continue with `spheroflow run SCENARIO --resume {}`",
        checkpoint.display(),
        folder.display()
    )]
    Interrupted {
        /// The signal number.
        signal: usize,
        /// Steps completed.
        step: u64,
        /// Simulated time (s).
        time: f64,
        /// The checkpoint written.
        checkpoint: PathBuf,
        /// The output folder.
        folder: PathBuf,
    },
    /// A signal asked a study to stop: its runs going on stopped with a checkpoint.
    #[error(
        "study stopped by signal {signal}: the runs that were going on left checkpoints, and the next run of the same command continues them"
    )]
    StudyInterrupted {
        /// The signal number.
        signal: usize,
    },
    /// A signal asked `spheroflow validate` to stop: the run going on stopped with a checkpoint.
    #[error(
        "validation case {case} stopped by signal {signal} at t = {time:.6} s of run {run}: its state is in {}; the same `spheroflow validate` command with the same --runs continues it, and skips the runs that finished",
        checkpoint.display()
    )]
    ValidationInterrupted {
        /// The signal number.
        signal: usize,
        /// The case.
        case: String,
        /// The run that stopped.
        run: String,
        /// Simulated time it reached (s).
        time: f64,
        /// The checkpoint written.
        checkpoint: PathBuf,
    },
    /// A stop or a refusal that every process of an MPI job came to together, which the first
    /// process reports: the others end with its exit status and say nothing more.
    #[error("stopped with the first process, which says why (exit status {code})")]
    WithTheFirstProcess {
        /// The exit status.
        code: u8,
    },
    /// A stability guard failed.
    #[error("{instability}\n{left}")]
    Unstable {
        /// What failed.
        instability: Instability,
        /// Where the last state that passed the guards was written, or why it could not be.
        left: String,
    },
}

impl RunStopped {
    /// The exit status the command ends with: 128 + the signal (as a shell reports a process
    /// ended by it), 3 for an instability.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Interrupted { signal, .. } | Self::StudyInterrupted { signal } | Self::ValidationInterrupted { signal, .. } => {
                (128 + *signal).min(255) as u8
            }
            Self::Unstable { .. } => 3,
            Self::WithTheFirstProcess { code } => *code,
        }
    }
}

/// Run `plan` afresh into `out` on `threads` threads; `progress` shows a bar on the terminal.
pub fn run(plan: RunPlan, out: &Path, threads: usize, progress: bool) -> Result<RunSummary> {
    let options = RunOptions {
        threads,
        progress,
        stop: None,
        processes: Processes::default(),
    };
    run_with(plan, out, &options, Start::Fresh)
}

/// The last checkpoint a run holds in memory, the state a failed guard replays from, and its
/// file (`None` before the first).
type LastCheckpoint = Option<(Checkpoint, PathBuf)>;

/// The signal a stop flag holds, once one has been received.
pub fn stop_signal(stop: &Option<Arc<AtomicUsize>>) -> Option<usize> {
    stop.as_ref().map(|s| s.load(Ordering::SeqCst)).filter(|&s| s != 0)
}

/// The signal to stop on, agreed by every process of the run: the largest any of them has
/// received, so that all stop at the same step with one checkpoint (a signal reaches the
/// processes of an MPI job at different steps).
fn agreed_stop_signal(options: &RunOptions) -> Option<usize> {
    let signal = stop_signal(&options.stop);
    match &options.processes.0 {
        Some(group) => Some(group.max(signal.unwrap_or(0) as f64) as usize).filter(|&s| s != 0),
        None => signal,
    }
}

/// Run `plan` into `out` from `start`.
///
/// The resolved scenario is written first, and the temporaries of writes a kill interrupted are
/// removed. The steps between two output events run in one go; after them come the events due
/// ([`Cadence`]), in this order: the log line, the sample, the frame, the stability guards (every
/// coupling step; every [`crate::run::cadence::GUARD_INTERVAL_WITHOUT_GAS`] steps without gas; and before every
/// checkpoint), then the checkpoint. A stop request is honoured between steps. When a guard
/// fails, the state of the last check that passed is made again by replaying from the last
/// checkpoint (the run is deterministic) and written as [`LAST_GOOD_CHECKPOINT`] and
/// [`LAST_GOOD_FRAME`].
pub fn run_with(plan: RunPlan, out: &Path, options: &RunOptions, start: Start) -> Result<RunSummary> {
    // A bed that cannot be split over the processes is refused before anything is written.
    if let Some(group) = &options.processes.0 {
        Simulation::split_of(&plan, group.size())?;
    }
    prepare_folder(&plan, out)?;
    let cadence = Cadence::of(&plan);
    let mut run = Running::begin(plan, out, options, start, &cadence)?;
    let mut step = run.first_step;
    while step < cadence.last_step && !run.came_to_rest {
        if let Some(signal) = agreed_stop_signal(options) {
            return Err(run.interrupted(signal));
        }
        let next = cadence.next_after(step);
        run.sim.steps(next - step);
        step = next;
        for event in [Event::Log, Event::Sample, Event::Frame, Event::Guards, Event::Checkpoint] {
            if cadence.due(event, step, run.came_to_rest) {
                run.event(event)?;
            }
        }
    }
    run.finish()
}

/// Split `sim`'s bed over `processes`, when there are several, and say how (the first process).
fn split_over(sim: &mut Simulation, processes: &Processes) -> Result<()> {
    let Some(group) = &processes.0 else {
        return Ok(());
    };
    sim.decompose(Arc::clone(group))?;
    if let Some(split) = sim.resource::<DecomposedBed>().map(|bed| *bed.split())
        && processes.writes_outputs()
    {
        let ([px, py], w) = (split.blocks(), split.block_width());
        eprintln!(
            "the bed is split over {} processes: {px} × {py} blocks in x–y of {:.4e} × {:.4e} m (`spheroflow check --ranks {}` gives the particles of each)",
            split.ranks(),
            w.x,
            w.y,
            split.ranks()
        );
    }
    Ok(())
}

/// Write the resolved scenario of `plan` into `out` and remove the temporaries of writes a kill
/// interrupted.
fn prepare_folder(plan: &RunPlan, out: &Path) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create output folder {}", out.display()))?;
    let resolved = ron::ser::to_string_pretty(&plan.scenario, ron::ser::PrettyConfig::default()).context("cannot encode the scenario")?;
    write_atomic(&out.join(SCENARIO_FILE), resolved.as_bytes()).with_context(|| format!("cannot write into {}", out.display()))?;
    for dir in [out.to_path_buf(), out.join(KEPT_CHECKPOINTS)] {
        remove_temporaries(&dir, is_run_file).with_context(|| format!("cannot clear unfinished writes in {}", dir.display()))?;
    }
    Ok(())
}

/// A run under way: the simulation, its outputs, and what the loop keeps between events.
struct Running<'a> {
    sim: Simulation,
    outputs: RunOutputs,
    out: &'a Path,
    options: &'a RunOptions,
    /// The plan as given, for replaying to the last good state.
    replay_plan: RunPlan,
    /// The last checkpoint written (or resumed from).
    last: LastCheckpoint,
    /// The step this invocation started from, and its particles.
    first_step: u64,
    particles: u64,
    /// The bed came to rest (the run ends).
    came_to_rest: bool,
    /// The last step whose state passed the guards.
    good_step: u64,
    bar: ProgressBar,
    clock: Instant,
}

impl<'a> Running<'a> {
    /// The simulation of `plan` at `start`, with its outputs created or continued. A fresh run
    /// checks its initial state against the guards and writes its first sample and frame.
    fn begin(plan: RunPlan, out: &'a Path, options: &'a RunOptions, start: Start, cadence: &Cadence) -> Result<Self> {
        let replay_plan = plan.clone();
        let (mut sim, outputs, last, came_to_rest) = match start {
            Start::Fresh => {
                remove_checkpoints(out)?;
                let guards = plan.scenario.guards;
                let mut sim = Simulation::new(plan, options.threads)?;
                split_over(&mut sim, &options.processes)?;
                if let Err(instability) = sim.in_pool(|sim| sim.check_stability(&guards)) {
                    let left = "the initial state fails the guards: nothing was run".to_string();
                    return Err(RunStopped::Unstable { instability, left }.into());
                }
                let n = sim.particle_count();
                let mut outputs = RunOutputs::create(out, &sim.plan, n)?;
                if cadence.due(Event::Sample, sim.step_count(), false) {
                    outputs.sample(&mut sim)?;
                }
                if cadence.has_frames() {
                    outputs.frame(&mut sim)?;
                }
                (sim, outputs, None, false)
            }
            Start::Resume { checkpoint, path } => {
                let progress = checkpoint.progress.clone().with_context(|| {
                    format!(
                        "{} was not written by a run, so there are no outputs to continue; start a new run from it with particles.creation: Checkpoint(path: ...)",
                        path.display()
                    )
                })?;
                let at_rest = progress.came_to_rest;
                let mut sim = Simulation::resume(plan, (*checkpoint).clone(), &path, options.threads)?;
                split_over(&mut sim, &options.processes)?;
                let n = sim.particle_count();
                // The other processes of an MPI job write into an empty folder of their own.
                let outputs = if options.processes.writes_outputs() {
                    RunOutputs::resume(out, &sim.plan, n, progress)?
                } else {
                    RunOutputs::create(out, &sim.plan, n)?
                };
                (sim, outputs, Some((*checkpoint, path)), at_rest)
            }
        };
        let first_step = sim.step_count();
        let bar = if options.progress {
            ProgressBar::new(cadence.last_step - first_step)
        } else {
            ProgressBar::hidden()
        };
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {percent:>3}% t = {msg} | elapsed {elapsed_precise} | ETA {eta_precise}")
                .expect("valid template"),
        );
        Ok(Self {
            particles: sim.particle_count() as u64,
            sim,
            outputs,
            out,
            options,
            replay_plan,
            last,
            first_step,
            came_to_rest,
            good_step: first_step,
            bar,
            clock: Instant::now(),
        })
    }

    /// Make `event` at the step reached.
    fn event(&mut self, event: Event) -> Result<()> {
        let result = match event {
            Event::Log => self.log(),
            Event::Sample => self.outputs.sample(&mut self.sim),
            Event::Frame => self.outputs.frame(&mut self.sim),
            Event::Guards => return self.guards(),
            Event::Checkpoint => {
                let keep = self.sim.plan.scenario.output.keep_checkpoints;
                write_checkpoint(&mut self.sim, &mut self.outputs, self.out, keep, &mut self.last)
            }
        };
        result.map_err(|e| output_failed(e, &self.last))
    }

    /// Write the log line and move the progress bar; the bed has come to rest when its rms speed
    /// is below `stop_when_at_rest`.
    fn log(&mut self) -> Result<()> {
        let line = self.outputs.log(&mut self.sim)?;
        let step = self.sim.step_count();
        let elapsed = self.clock.elapsed().as_secs_f64();
        let last_step = self.replay_plan.steps;
        self.bar.set_position(step - self.first_step);
        self.bar.set_message(format!(
            "{:.4} s of {:.4} s | {:.3e} particle-steps/s",
            self.sim.time(),
            last_step as f64 * self.sim.plan.scenario.time_step,
            ((step - self.first_step) * self.particles) as f64 / elapsed
        ));
        if self
            .sim
            .plan
            .scenario
            .stop_when_at_rest
            .is_some_and(|v| line.energy.rms_speed() < v)
        {
            self.came_to_rest = true;
        }
        Ok(())
    }

    /// Check the guards; on a failure stop with the instability and the last good state.
    fn guards(&mut self) -> Result<()> {
        let guards = self.sim.plan.scenario.guards;
        if let Err(instability) = self.sim.in_pool(|sim| sim.check_stability(&guards)) {
            self.bar.finish_and_clear();
            let good_step = self.good_step;
            let left = match last_good(self.replay_plan.clone(), &self.last, good_step, self.options.threads, self.out) {
                Ok(left) => left,
                Err(e) => format!("the last state that passed the guards (step {good_step}) could not be written: {e:#}"),
            };
            return Err(RunStopped::Unstable { instability, left }.into());
        }
        self.good_step = self.sim.step_count();
        Ok(())
    }

    /// Stop on `signal` with a checkpoint of the state reached.
    fn interrupted(&mut self, signal: usize) -> anyhow::Error {
        self.bar.finish_and_clear();
        let path = self.out.join(CHECKPOINT_FILE);
        if let Err(e) = write_checkpoint(&mut self.sim, &mut self.outputs, self.out, false, &mut self.last) {
            return output_failed(e, &self.last);
        }
        RunStopped::Interrupted {
            signal,
            step: self.sim.step_count(),
            time: self.sim.time(),
            checkpoint: path,
            folder: self.out.to_path_buf(),
        }
        .into()
    }

    /// Close the outputs and write the final checkpoint, which supersedes the last interval one.
    fn finish(mut self) -> Result<RunSummary> {
        self.bar.finish_and_clear();
        let wall_seconds = self.clock.elapsed().as_secs_f64();
        let taken = self.sim.step_count() - self.first_step;
        let mut checkpoint = self.sim.checkpoint();
        let mut progress = self.outputs.progress();
        progress.came_to_rest = self.came_to_rest;
        checkpoint.progress = Some(progress);
        self.outputs.finish().map_err(|e| output_failed(e, &self.last))?;
        checkpoint
            .write(&self.out.join(FINAL_CHECKPOINT))
            .map_err(|e| output_failed(e.into(), &self.last))?;
        let interval = self.out.join(CHECKPOINT_FILE);
        remove_if_present(&interval).with_context(|| format!("cannot remove {}", interval.display()))?;
        Ok(RunSummary {
            steps: taken,
            last_step: self.sim.step_count(),
            time: self.sim.time(),
            wall_seconds,
            throughput: (taken * self.particles) as f64 / wall_seconds,
            state_hash: self.sim.state_hash(),
            came_to_rest: self.came_to_rest,
        })
    }
}

/// Flush `outputs`, write the state of `sim` with their progress as [`CHECKPOINT_FILE`] (and,
/// with `keep`, into [`KEPT_CHECKPOINTS`]), and remember it as the last checkpoint.
fn write_checkpoint(sim: &mut Simulation, outputs: &mut RunOutputs, out: &Path, keep: bool, last: &mut LastCheckpoint) -> Result<()> {
    outputs.sync()?;
    let mut checkpoint = sim.checkpoint();
    checkpoint.progress = Some(outputs.progress());
    let path = out.join(CHECKPOINT_FILE);
    let mut paths = vec![path.clone()];
    if keep {
        let dir = out.join(KEPT_CHECKPOINTS);
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        paths.push(dir.join(kept_checkpoint_name(checkpoint.step)));
    }
    checkpoint.write_to(&paths)?;
    *last = Some((checkpoint, path));
    Ok(())
}

/// Remove the checkpoints an earlier run left in `out` (interval, final, kept, last good), so that
/// a fresh run's folder never pairs its outputs with another run's state.
fn remove_checkpoints(out: &Path) -> Result<()> {
    for name in [CHECKPOINT_FILE, FINAL_CHECKPOINT, LAST_GOOD_CHECKPOINT, LAST_GOOD_FRAME] {
        let path = out.join(name);
        remove_if_present(&path).with_context(|| format!("cannot remove the old {}", path.display()))?;
    }
    let kept = out.join(KEPT_CHECKPOINTS);
    if kept.is_dir() {
        std::fs::remove_dir_all(&kept).with_context(|| format!("cannot remove the old {}", kept.display()))?;
    }
    Ok(())
}

/// Whether `name` is a file a run writes into its output folder, or the temporary of one.
pub fn is_run_file(name: &str) -> bool {
    let name = name.strip_suffix(TEMPORARY_SUFFIX).unwrap_or(name);
    matches!(
        name,
        SCENARIO_FILE
            | LOG_FILE
            | "particles.pvd"
            | "gas.pvd"
            | FINAL_CHECKPOINT
            | CHECKPOINT_FILE
            | LAST_GOOD_CHECKPOINT
            | LAST_GOOD_FRAME
            | SAMPLES_FILE
    ) || (name.starts_with("particles_") && name.ends_with(".vtp"))
        || (name.starts_with("gas_") && name.ends_with(".vti"))
        || (name.starts_with("step_") && name.ends_with(".ckpt"))
}

/// File name of the kept checkpoint of `step`.
pub fn kept_checkpoint_name(step: u64) -> String {
    format!("step_{step:012}.ckpt")
}

/// An output that could not be written, with what the run leaves behind.
fn output_failed(e: anyhow::Error, last: &LastCheckpoint) -> anyhow::Error {
    let left = match last {
        Some((c, path)) => format!(
            "the run stopped; its last checkpoint, of step {}, is intact in {}",
            c.step,
            path.display()
        ),
        None => "the run stopped before its first checkpoint".to_string(),
    };
    e.context(left)
}

/// Make the state of `good_step` again by replaying `plan` from the last checkpoint (or from the
/// start), write it as [`LAST_GOOD_CHECKPOINT`] and [`LAST_GOOD_FRAME`] in `out`, and say where.
fn last_good(plan: RunPlan, last: &LastCheckpoint, good_step: u64, threads: usize, out: &Path) -> Result<String> {
    let mut sim = match last {
        Some((c, path)) => Simulation::resume(plan, c.clone(), path, threads)?,
        None => Simulation::new(plan, threads)?,
    };
    sim.steps(good_step.saturating_sub(sim.step_count()));
    let (last_good, frame) = (out.join(LAST_GOOD_CHECKPOINT), out.join(LAST_GOOD_FRAME));
    sim.checkpoint().write(&last_good)?;
    let encoding = sim.plan.scenario.output.vtk_format;
    write_atomic(&frame, &particles_vtp(&sim.snapshot(), encoding)).with_context(|| format!("cannot write {}", frame.display()))?;
    Ok(format!(
        "the last state that passed the guards (step {good_step}, t = {:.6} s) is in {} (particles: {})",
        sim.time(),
        last_good.display(),
        frame.display()
    ))
}

/// The default output folder of a scenario: `out/<file stem>`.
pub fn default_output(scenario: &Path) -> PathBuf {
    Path::new("out").join(scenario.file_stem().unwrap_or_default())
}

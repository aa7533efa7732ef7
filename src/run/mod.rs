//! A plan to a run: the world and its step schedule, the initial particles, the run loop and
//! what it writes as it goes, checkpoints, resuming a run, warm starts, and the names of the
//! files in a run's folder.

pub mod cadence;
pub mod checkpoint;
pub mod insertion;
pub mod launcher;
pub mod processes;
pub mod resume;
pub mod run_folder;
pub mod run_loop;
pub mod run_outputs;
pub mod simulation;
pub mod warm_start;

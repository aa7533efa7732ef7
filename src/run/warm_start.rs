//! Warm starts: cases that branch from one shared, drag-only fluidised state at a time t0
//! instead of each fluidising the settled bed again (a study's `warm_start`). The shared run is
//! the base scenario with every force model beyond drag switched off, run from the bed to t0;
//! each case then continues its whole state (`particles.creation: WarmStart(path: ...)`) with
//! its own models from t0 to its end.

use crate::input::scenario::{CreationSpec, Scenario};
use crate::input::validate::RunPlan;
use crate::run::run_folder::FINAL_CHECKPOINT;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Folder of the shared run inside the study's output.
pub const WARM_START_FOLDER: &str = "warm_start";

/// A study's `warm_start: Some(WarmStart(time: T0))`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(rename = "WarmStart", deny_unknown_fields)]
pub struct WarmStartSpec {
    /// Simulated time of the shared state the cases branch from (s), after the bed's start-up.
    pub time: f64,
}

/// What a warm-started run records in its `done.ron`: the state it continued and its time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WarmStartRecord {
    /// The checkpoint continued, as the scenario names it.
    pub state: PathBuf,
    /// The time of that state (s): its step × the time step.
    pub time: f64,
}

impl WarmStartRecord {
    /// The warm start of `plan`, when its particles come from one (the checkpoint read by
    /// `validate`).
    pub fn of_plan(plan: &RunPlan) -> Option<Self> {
        match (&plan.scenario.particles.creation, &plan.checkpoint) {
            (CreationSpec::WarmStart { path }, Some(state)) => Some(Self {
                state: path.clone(),
                time: state.step as f64 * state.time_step,
            }),
            _ => None,
        }
    }
}

/// The shared run's scenario: `base` with drag alone (every other force model off),
/// ending at `time` and not sampled (the cases sample from their start).
pub fn drag_only(base: &Scenario, time: f64) -> Scenario {
    let mut shared = base.clone();
    if let Some(gas) = &mut shared.gas {
        gas.forces = gas.forces.drag_only();
    }
    shared.end_time = time;
    shared.output.sampling = None;
    shared
}

/// Why the shared state cannot be made at `time` by a run of `base`, if it cannot: a time that is
/// not after the start, or not a whole number of its time steps.
pub fn time_refusal(time: f64, base: &Scenario) -> Option<String> {
    let dt = base.time_step;
    if !(time.is_finite() && time > 0.0) {
        return Some(format!("warm_start.time = {time} s: it must be a time after the start, > 0"));
    }
    let steps = time / dt;
    if (steps - steps.round()).abs() > 1e-6 * steps.max(1.0) {
        return Some(format!(
            "warm_start.time = {time} s is not a whole number of time steps of {dt} s ({steps:.3} steps)"
        ));
    }
    None
}

/// Why `case` cannot branch at `time` from the shared state of `shared`, if it cannot: the state
/// would be at or after the case's end, or the case steps with another time step than the state
/// was made with.
pub fn case_refusal(time: f64, case: &Scenario, shared: &Scenario) -> Option<String> {
    if time >= case.end_time {
        return Some(format!(
            "warm_start.time = {time} s is not before the case's end_time {} s: the shared state must come before the case ends",
            case.end_time
        ));
    }
    if case.time_step != shared.time_step {
        return Some(format!(
            "the case steps with time_step {} s, the shared state is made with {} s: a warm start continues the state with its own time step",
            case.time_step, shared.time_step
        ));
    }
    None
}

/// The shared state's checkpoint, relative to a case's folder.
pub fn shared_state_from_case() -> PathBuf {
    Path::new("..").join(WARM_START_FOLDER).join(FINAL_CHECKPOINT)
}

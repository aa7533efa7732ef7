//! When a run's output events fall: after which steps the log line, the sample, the VTK frame,
//! the stability guards and the checkpoint are due. The scenario gives intervals of simulated
//! time; each becomes a whole number of steps (at least 1), and an event is due at the steps that
//! are multiples of it. The run loop runs the steps between two events in one go and then the
//! events due, in the order of [`Event`].

use crate::input::validate::{RunPlan, SamplingPlan};

/// DEM steps between guard checks in a run without gas (with gas: every coupling step).
pub const GUARD_INTERVAL_WITHOUT_GAS: u64 = 10;

/// Steps in an interval of simulated time (at least 1): `max(1, round(interval / Δt))`.
pub fn steps_in(interval: f64, dt: f64) -> u64 {
    ((interval / dt).round() as u64).max(1)
}

/// An output event after a step, in the order the run loop makes them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event {
    /// A line of the energy log (and the progress bar); it tells whether the bed came to rest.
    Log,
    /// A sample for the analyses.
    Sample,
    /// A VTK frame.
    Frame,
    /// The stability guards.
    Guards,
    /// A checkpoint of the whole state.
    Checkpoint,
}

/// The steps of a run's output events.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cadence {
    /// The run's last step.
    pub last_step: u64,
    log: u64,
    guards: u64,
    frame: Option<u64>,
    checkpoint: Option<u64>,
    sampling: Option<SamplingPlan>,
}

impl Cadence {
    /// The events of `plan`: the log every `output.log_interval` and at the last step, frames
    /// every `output.vtk_interval`, checkpoints every `output.checkpoint_interval`, the guards
    /// every coupling step (every [`GUARD_INTERVAL_WITHOUT_GAS`] steps without gas) and the
    /// samples of the sampling plan.
    pub fn of(plan: &RunPlan) -> Self {
        let (output, dt) = (&plan.scenario.output, plan.scenario.time_step);
        Self {
            last_step: plan.steps,
            log: steps_in(output.log_interval, dt),
            guards: plan.gas.as_ref().map_or(GUARD_INTERVAL_WITHOUT_GAS, |g| g.coupling.interval),
            frame: output.vtk_interval.map(|i| steps_in(i, dt)),
            checkpoint: output.checkpoint_interval.map(|i| steps_in(i, dt)),
            sampling: plan.sampling,
        }
    }

    /// Whether the run writes VTK frames.
    pub fn has_frames(&self) -> bool {
        self.frame.is_some()
    }

    /// The first step after `step` at which an event is due (at most the last step). No more
    /// than the guard interval passes between two, so a stop request waits at most that long.
    pub fn next_after(&self, step: u64) -> u64 {
        let next_multiple = |every: u64| (step / every + 1) * every;
        [Some(self.log), Some(self.guards), self.frame, self.checkpoint]
            .into_iter()
            .flatten()
            .map(next_multiple)
            .chain(self.sampling.map(|s| s.next_sample_after(step)))
            .fold(self.last_step, u64::min)
    }

    /// Whether `event` is due after `step`, the bed having come to rest there or not. At rest
    /// the run ends: its state is framed and checked, and the final checkpoint takes the place
    /// of an interval one, as it does at the last step. The guards also run before every
    /// checkpoint, so that no checkpoint holds a state that fails them.
    pub fn due(&self, event: Event, step: u64, at_rest: bool) -> bool {
        let every = |interval: Option<u64>| interval.is_some_and(|e| step.is_multiple_of(e));
        match event {
            Event::Log => every(Some(self.log)) || step == self.last_step,
            Event::Sample => self.sampling.is_some_and(|s| s.samples_at(step)),
            Event::Frame => every(self.frame) || (self.has_frames() && at_rest),
            Event::Checkpoint => every(self.checkpoint) && step < self.last_step && !at_rest,
            Event::Guards => every(Some(self.guards)) || self.due(Event::Checkpoint, step, at_rest) || step == self.last_step || at_rest,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1000 steps; the log every 100, guards every 10, frames every 250, checkpoints every 400,
    /// samples every 30 from step 60: each event's steps listed by hand.
    fn cadence() -> Cadence {
        Cadence {
            last_step: 1000,
            log: 100,
            guards: 10,
            frame: Some(250),
            checkpoint: Some(400),
            sampling: Some(SamplingPlan { first_step: 60, every: 30 }),
        }
    }

    fn steps_of(event: Event, at_rest: bool) -> Vec<u64> {
        let c = cadence();
        (1..=c.last_step).filter(|&s| c.due(event, s, at_rest)).collect()
    }

    #[test]
    fn intervals_become_whole_steps() {
        assert_eq!(steps_in(0.01, 1e-4), 100);
        assert_eq!(steps_in(1.6e-4, 1e-4), 2, "rounded to the nearest step");
        assert_eq!(steps_in(1.4e-4, 1e-4), 1, "rounded to the nearest step");
        assert_eq!(steps_in(1e-6, 1e-4), 1, "at least one step");
    }

    #[test]
    fn each_event_falls_on_the_multiples_of_its_interval() {
        assert_eq!(steps_of(Event::Log, false), (1..=10).map(|k| 100 * k).collect::<Vec<_>>());
        assert_eq!(steps_of(Event::Frame, false), [250, 500, 750, 1000]);
        assert_eq!(
            steps_of(Event::Checkpoint, false),
            [400, 800],
            "not at the last step: the final one is written"
        );
        assert_eq!(steps_of(Event::Guards, false), (1..=100).map(|k| 10 * k).collect::<Vec<_>>());
        assert_eq!(steps_of(Event::Sample, false), (60..=1000).step_by(30).collect::<Vec<_>>());
    }

    #[test]
    fn a_bed_at_rest_is_framed_and_checked_but_not_checkpointed() {
        let c = cadence();
        assert!(c.due(Event::Frame, 123, true));
        assert!(c.due(Event::Guards, 123, true));
        assert!(!c.due(Event::Checkpoint, 400, true));
        assert!(!c.due(Event::Log, 123, true), "the log line is what tells rest");
    }

    #[test]
    fn the_next_event_is_the_nearest_of_all_and_never_past_the_end() {
        let c = cadence();
        assert_eq!(c.next_after(0), 10);
        assert_eq!(c.next_after(55), 60, "the first sample");
        assert_eq!(c.next_after(61), 70);
        assert_eq!(c.next_after(995), 1000);
        let sparse = Cadence {
            guards: 1000,
            log: 1000,
            frame: None,
            checkpoint: Some(400),
            sampling: None,
            ..c
        };
        assert_eq!(sparse.next_after(0), 400);
        assert_eq!(sparse.next_after(800), 1000);
        // Every step between two events of `next_after` has none due.
        let mut step = 0;
        while step < c.last_step {
            let next = c.next_after(step);
            for s in step + 1..next {
                let due = [Event::Log, Event::Sample, Event::Frame, Event::Guards, Event::Checkpoint];
                assert!(!due.iter().any(|&e| c.due(e, s, false)), "step {s} skipped");
            }
            step = next;
        }
    }
}

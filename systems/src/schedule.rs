//! The step as an ordered graph of phases (ARCHITECTURE "The step").
//!
//! `Gather → IntegrateFirstHalf → Neighbours → Contacts → Publish → VoidFraction → FluidSolve →
//! Hydrodynamics → Collect → IntegrateSecondHalf → Clock`. Force models are systems placed in a
//! phase; a scenario decides at start-up which models exist, and only those are added, so the
//! printed schedule is exactly what runs. Each model's systems form its set ([`ForceSet`]),
//! which a run condition can keep off until a given step ([`Switch`]).

use crate::contact::compute_contacts;
use crate::decomposed_bed::update_decomposed_neighbours;
use crate::hydrodynamics::is_coupling_step;
use crate::integrate::{integrate_first_half, integrate_second_half};
use crate::neighbours::update_neighbours;
use crate::particle_arrays::gather_particles;
use crate::time::{SimulationClock, advance_clock};
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{ScheduleLabel, SingleThreadedExecutor};
use bevy_ecs::system::ScheduleSystem;

/// Label of the schedule that runs one DEM step.
#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
pub struct DemStep;

/// The phases of one DEM step, run in this order.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    /// Copy the particle components into the arrays the step advances, when they are newer.
    Gather,
    /// Half kick, drift and free-rotor update.
    IntegrateFirstHalf,
    /// Verlet-list maintenance.
    Neighbours,
    /// Particle–particle and particle–wall contact forces.
    Contacts,
    /// Copy pose and velocity from the arrays into the components the gas systems read (coupling
    /// steps only).
    Publish,
    /// Void fraction of the gas cells (coupling steps only).
    VoidFraction,
    /// Gas solve (coupling steps only).
    FluidSolve,
    /// Drag, lift, pressure and hydrodynamic torque (coupling steps only).
    Hydrodynamics,
    /// Take the hydrodynamic forces from the components into the arrays (coupling steps only).
    Collect,
    /// Half kick with the new forces.
    IntegrateSecondHalf,
    /// Clock advance.
    Clock,
}

impl Phase {
    /// All phases in execution order.
    pub const ORDER: [Phase; 11] = [
        Phase::Gather,
        Phase::IntegrateFirstHalf,
        Phase::Neighbours,
        Phase::Contacts,
        Phase::Publish,
        Phase::VoidFraction,
        Phase::FluidSolve,
        Phase::Hydrodynamics,
        Phase::Collect,
        Phase::IntegrateSecondHalf,
        Phase::Clock,
    ];
}

/// Whether the particles move.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Motion {
    /// Particles move under their forces (default).
    #[default]
    Free,
    /// Particles stay where they were created (e.g. a fixed packed bed).
    Frozen,
}

/// When a system runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cadence {
    /// Every DEM step.
    EveryStep,
    /// Only on coupling steps (every `coupling_interval` DEM steps).
    CouplingSteps,
}

/// The set of a force model's systems, named by the model's key (`lift`): the card's "force
/// cases as system sets toggled on or off".
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ForceSet(pub &'static str);

/// A force model's set and when it is on: from the start (`from_step: None`) or from a DEM step
/// on, by the run condition `step ≥ from_step` on every system of the set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Switch {
    /// The set.
    pub set: ForceSet,
    /// The first DEM step the set runs on, if not the first.
    pub from_step: Option<u64>,
}

/// The systems placed in each phase, by name, in the order they were added.
#[derive(Clone, Debug, Default)]
pub struct SystemCatalog {
    /// `(phase, system name, cadence)` entries.
    pub entries: Vec<(Phase, String, Cadence)>,
    /// The systems that belong to a force model's set, by name, with its switch.
    pub switches: Vec<(String, Switch)>,
}

/// A system waiting in the builder: when it runs and the force set it belongs to, if any.
type Placed = (ScheduleSystem, Cadence, Option<Switch>);

/// Builds the step schedule: the core DEM systems plus whatever force models add.
pub struct StepBuilder {
    phases: Vec<(Phase, Vec<Placed>)>,
    switch: Option<Switch>,
    timed: bool,
}

impl Default for StepBuilder {
    fn default() -> Self {
        Self::new()
    }
}

/// Wall time spent in each phase, accumulated over the steps run with timings on, and the part
/// of it spent in sections that run on one thread ([`serial_time`](crate::serial_time)).
#[derive(Resource, Debug, Default)]
pub struct PhaseTimings {
    last: Option<std::time::Instant>,
    /// Seconds per phase, in [`Phase::ORDER`] order.
    pub seconds: [f64; Phase::ORDER.len()],
    /// Seconds per phase in sections that run on one thread.
    pub serial_seconds: [f64; Phase::ORDER.len()],
    /// Seconds between the last phase of a step and the first of the next (outside the step).
    pub between_steps: f64,
}

impl PhaseTimings {
    /// Charge the time since the previous lap to `phase`, and the one-thread sections since then.
    fn lap(&mut self, phase: Phase) {
        let now = std::time::Instant::now();
        let serial = crate::serial_time::take();
        crate::serial_time::start();
        if let (Some(last), Some(k)) = (self.last, Phase::ORDER.iter().position(|p| *p == phase)) {
            self.seconds[k] += (now - last).as_secs_f64();
            self.serial_seconds[k] += serial;
        }
        self.last = Some(now);
    }

    /// Charge the time since the previous lap to what lies between two steps.
    fn mark_step_start(&mut self) {
        let now = std::time::Instant::now();
        crate::serial_time::take();
        if let Some(last) = self.last {
            self.between_steps += (now - last).as_secs_f64();
        }
        self.last = Some(now);
    }

    /// Forget the start mark (call before timing a new batch of steps).
    pub fn restart(&mut self) {
        *self = Self::default();
    }
}

/// The `k`-th slot of a phase: systems in one phase run in the order they were added.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct PhaseSlot(Phase, usize);

impl StepBuilder {
    /// The phases in order with the DEM core (integration, neighbours, contacts, clock).
    pub fn new() -> Self {
        Self::with_motion(Motion::Free)
    }

    /// The DEM core; with [`Motion::Frozen`] the integrators are left out, so particles keep
    /// their place (a fixed bed) while every force on them is still computed.
    pub fn with_motion(motion: Motion) -> Self {
        let mut builder = Self {
            phases: Phase::ORDER.iter().map(|p| (*p, Vec::new())).collect(),
            switch: None,
            timed: false,
        };
        builder.add(Phase::Gather, gather_particles);
        if motion == Motion::Free {
            builder.add(Phase::IntegrateFirstHalf, integrate_first_half);
        }
        builder
            .add(Phase::Neighbours, update_neighbours)
            .add(Phase::Contacts, compute_contacts);
        if motion == Motion::Free {
            builder.add(Phase::IntegrateSecondHalf, integrate_second_half);
        }
        builder.add(Phase::Clock, advance_clock);
        builder
    }

    /// The neighbour phase of a process of a decomposed bed
    /// ([`update_decomposed_neighbours`]) in place of the serial one.
    pub fn decomposed(&mut self) -> &mut Self {
        if let Some((_, systems)) = self.phases.iter_mut().find(|(p, _)| *p == Phase::Neighbours) {
            systems.clear();
        }
        self.add(Phase::Neighbours, update_decomposed_neighbours)
    }

    /// Add a system at the end of a phase, to run every step.
    pub fn add<M>(&mut self, phase: Phase, system: impl IntoSystem<(), (), M> + 'static) -> &mut Self {
        self.add_with(phase, system, Cadence::EveryStep)
    }

    /// Add a system at the end of a phase, to run only on coupling steps.
    pub fn add_coupled<M>(&mut self, phase: Phase, system: impl IntoSystem<(), (), M> + 'static) -> &mut Self {
        self.add_with(phase, system, Cadence::CouplingSteps)
    }

    fn add_with<M>(&mut self, phase: Phase, system: impl IntoSystem<(), (), M> + 'static, cadence: Cadence) -> &mut Self {
        let system: ScheduleSystem = Box::new(IntoSystem::into_system(system));
        let switch = self.switch;
        if let Some((_, systems)) = self.phases.iter_mut().find(|(p, _)| *p == phase) {
            systems.push((system, cadence, switch));
        }
        self
    }

    /// Add the systems that `add` adds into the force model set of `switch`, so they run only
    /// when it is on.
    pub fn in_set(&mut self, switch: Switch, add: impl FnOnce(&mut Self)) -> &mut Self {
        let outer = self.switch.replace(switch);
        add(self);
        self.switch = outer;
        self
    }

    /// Also time every phase into [`PhaseTimings`] (which must then be a resource of the world).
    pub fn with_timings(mut self) -> Self {
        self.timed = true;
        self
    }

    /// The finished schedule and the catalogue of its systems.
    pub fn finish(self) -> (Schedule, SystemCatalog) {
        let mut schedule = Schedule::new(DemStep);
        schedule.set_executor(SingleThreadedExecutor::new());
        for pair in Phase::ORDER.windows(2) {
            schedule.configure_sets(pair[0].before(pair[1]));
        }
        let mut catalog = SystemCatalog::default();
        if self.timed {
            schedule.add_systems((|mut t: ResMut<PhaseTimings>| t.mark_step_start()).before(Phase::ORDER[0]));
        }
        for (phase, systems) in self.phases {
            // Slot usize::MAX follows every system of the phase (the timing lap goes there).
            schedule.configure_sets(PhaseSlot(phase, usize::MAX).in_set(phase));
            for (k, (system, cadence, switch)) in systems.into_iter().enumerate() {
                let name = system.name().to_string();
                catalog.entries.push((phase, name.clone(), cadence));
                schedule.configure_sets(PhaseSlot(phase, k).in_set(phase).before(PhaseSlot(phase, usize::MAX)));
                if k > 0 {
                    schedule.configure_sets(PhaseSlot(phase, k - 1).before(PhaseSlot(phase, k)));
                }
                let mut placed = system.in_set(PhaseSlot(phase, k));
                if cadence == Cadence::CouplingSteps {
                    placed = placed.run_if(is_coupling_step);
                }
                if let Some(switch) = switch {
                    placed = placed.in_set(switch.set);
                    if let Some(from) = switch.from_step {
                        placed = placed.run_if(move |clock: Res<SimulationClock>| clock.step >= from);
                    }
                    catalog.switches.push((name, switch));
                }
                schedule.add_systems(placed);
            }
            if self.timed {
                schedule.add_systems(
                    (move |mut t: ResMut<PhaseTimings>| t.lap(phase))
                        .in_set(phase)
                        .after(PhaseSlot(phase, usize::MAX)),
                );
            }
        }
        (schedule, catalog)
    }
}

//! A scenario turned into a running simulation: the ECS world, the step schedule and the thread
//! pool the systems' data-parallel loops run on.

use crate::input::scenario::CreationSpec;
use crate::input::validate::{RunPlan, continuation_mismatch};
use crate::output::sample::{ParticleSample, Sample};
use crate::run::checkpoint::{Checkpoint, CheckpointError, ParticleRecord};
use crate::run::insertion::{InsertionError, insert};
use bevy_ecs::prelude::*;
use glam::{DQuat, DVec3};
use spheroflow_systems::ForceModels;
use spheroflow_systems::boundary_half_cells::pressure_drop;
use spheroflow_systems::components::{AngularMomentum, ContactForce, HydroForce, Pose, Velocity};
use spheroflow_systems::contact::ContactResults;
use spheroflow_systems::decomposed_bed::{DecomposedBed, EvaluatedRows, publish_bed_state, whole_bed_list};
use spheroflow_systems::decomposition::{Decomposition, largest_reach};
use spheroflow_systems::diagnostics::BedEnergy;
use spheroflow_systems::free_rotor;
use spheroflow_systems::gas_fields::GasFields;
use spheroflow_systems::gas_settings::GasSettings;
use spheroflow_systems::hydrodynamics::{SlipState, VoidFractionState, map_void_fraction, solve_gas};
use spheroflow_systems::integrate::Gravity;
use spheroflow_systems::k_epsilon::KEpsilonSettings;
use spheroflow_systems::neighbours::NeighbourList;
use spheroflow_systems::particle_arrays::{ParticleArrays, collect_hydrodynamic_forces, publish_motion};
use spheroflow_systems::process_group::ProcessGroup;
use spheroflow_systems::schedule::{ForceSet, Motion, Phase, PhaseTimings, StepBuilder, Switch, SystemCatalog};
use spheroflow_systems::shape::{MassProperties, Shape};
use spheroflow_systems::stability::{GuardSpec, Instability, check_stability};
use spheroflow_systems::time::{SimulationClock, TimeStep};
use spheroflow_systems::turbulence::solve_turbulence;
use spheroflow_systems::turbulence_fields::TurbulenceFields;
use spheroflow_systems::void_fraction::SolidVolumeMapper;
use std::path::Path;
use std::sync::Arc;

/// Why a simulation could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// Random insertion failed.
    #[error(transparent)]
    Insertion(#[from] InsertionError),
    /// The initial checkpoint is unreadable.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// The checkpoint does not match the scenario.
    #[error("checkpoint {path}: {reason}")]
    Mismatch {
        /// The file.
        path: String,
        /// What differs.
        reason: String,
    },
    /// The thread pool could not be created.
    #[error("cannot start {threads} threads: {reason}")]
    Threads {
        /// Requested threads.
        threads: usize,
        /// The reason.
        reason: String,
    },
    /// The bed cannot be split over the processes of the run.
    #[error("the bed cannot be split over the processes: {0}")]
    Decomposition(String),
}

/// The state of one particle at creation.
#[derive(Clone, Copy, Debug)]
pub struct ParticleInit {
    /// Centre (m).
    pub position: DVec3,
    /// Orientation.
    pub orientation: DQuat,
    /// Velocity (m/s).
    pub velocity: DVec3,
    /// Angular momentum (kg m²/s).
    pub angular_momentum: DVec3,
    /// Contact force of the previous step (zero for new particles).
    pub contact: ContactForce,
}

/// A world, its step schedule and its thread pool.
///
/// While it steps, the particle state lives in the [`ParticleArrays`] resource; the particle
/// components are brought up to date when the world is read through [`Self::world`] or
/// [`Self::world_mut`], and components changed through [`Self::world_mut`] are taken up by the
/// next step.
pub struct Simulation {
    /// The ECS world: particle entities and model resources.
    world: World,
    schedule: Schedule,
    /// The systems of the step, by phase.
    pub catalog: SystemCatalog,
    /// The resolved scenario.
    pub plan: RunPlan,
    pool: Arc<rayon::ThreadPool>,
}

/// A copy of one particle's state, for outputs.
#[derive(Clone, Copy, Debug)]
pub struct ParticleSnapshot {
    /// Shape.
    pub shape: Shape,
    /// Pose.
    pub pose: Pose,
    /// Velocity.
    pub velocity: Velocity,
    /// Angular momentum.
    pub angular_momentum: DVec3,
    /// Contact force and torque.
    pub contact: ContactForce,
    /// Hydrodynamic forces.
    pub hydro: HydroForce,
}

impl Simulation {
    /// Build the simulation a plan describes, creating its particles, on `threads` threads; a
    /// warm start continues its checkpoint's whole state as [`Simulation::resume`] does.
    pub fn new(mut plan: RunPlan, threads: usize) -> Result<Self, SetupError> {
        let mut history = None;
        let checked = plan.checkpoint.take();
        if let CreationSpec::WarmStart { path } = &plan.scenario.particles.creation {
            let path = plan.base_dir().join(path);
            let checkpoint = match checked {
                Some(c) => c,
                None => Checkpoint::read(&path)?,
            };
            return Self::resume(plan, checkpoint, &path, threads);
        }
        let particles: Vec<ParticleInit> = match &plan.scenario.particles.creation {
            CreationSpec::RandomInsertion { count, region, seed } => {
                let region = region.map(|r| (r.min, r.max)).unwrap_or((plan.domain.min, plan.domain.max));
                insert(&plan.shape, *count, region, &plan.domain, *seed)?
                    .into_iter()
                    .map(|(position, orientation)| ParticleInit::at_rest(position, orientation))
                    .collect()
            }
            CreationSpec::Explicit { particles } => particles
                .iter()
                .map(|p| {
                    let orientation = DQuat::from_rotation_arc(DVec3::Z, p.axis.normalize());
                    let inertia = plan.mass;
                    let axis = orientation * DVec3::Z;
                    // L = I ω with I = I_t 1 + (I_a − I_t) u uᵀ in the lab frame.
                    let angular_momentum = inertia.transverse * p.angular_velocity
                        + (inertia.axial - inertia.transverse) * p.angular_velocity.dot(axis) * axis;
                    ParticleInit {
                        velocity: p.velocity,
                        angular_momentum,
                        ..ParticleInit::at_rest(p.position, orientation)
                    }
                })
                .collect(),
            CreationSpec::Checkpoint { path } | CreationSpec::WarmStart { path } => {
                // `validate` has read and checked it; a plan built without it reads it here.
                let checkpoint = match checked {
                    Some(c) => c,
                    None => {
                        let c = Checkpoint::read(&plan.base_dir().join(path))?;
                        if let Some(reason) = c.mismatch(&plan.shape, plan.scenario.particles.density, &plan.domain) {
                            return Err(SetupError::Mismatch {
                                path: path.display().to_string(),
                                reason,
                            });
                        }
                        c
                    }
                };
                let particles = ParticleInit::from_checkpoint(&checkpoint);
                history = Some((checkpoint.pair_history, checkpoint.wall_history));
                particles
            }
        };
        let mut sim = Self::with_particles(plan, &particles, threads)?;
        if let Some(history) = history {
            let n = particles.len();
            sim.world.resource_mut::<NeighbourList>().restore_history(n, history);
        }
        Ok(sim)
    }

    /// Build the simulation of `plan` with the given particles (its creation rule is not used).
    pub fn with_particles(plan: RunPlan, particles: &[ParticleInit], threads: usize) -> Result<Self, SetupError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| SetupError::Threads {
                threads,
                reason: e.to_string(),
            })?;
        let mut world = World::new();
        world.insert_resource(TimeStep {
            dt: plan.scenario.time_step,
        });
        world.insert_resource(SimulationClock::default());
        world.insert_resource(Gravity(plan.scenario.gravity));
        world.insert_resource(plan.domain);
        world.insert_resource(plan.laws);
        world.insert_resource(ParticleArrays::default());
        world.insert_resource(NeighbourList::new(plan.scenario.neighbour_skin, plan.scenario.time_step));
        world.insert_resource(ContactResults::default());
        let mass: MassProperties = plan.mass;
        let particle = |p: &ParticleInit| {
            (
                plan.shape,
                mass,
                Pose {
                    position: p.position,
                    orientation: p.orientation,
                },
                Velocity {
                    linear: p.velocity,
                    angular: free_rotor::angular_velocity(p.orientation, p.angular_momentum, &mass),
                },
                AngularMomentum(p.angular_momentum),
                p.contact,
                HydroForce::default(),
            )
        };
        // The gas the drag saw is kept only where there is a gas: a bed without one does not
        // carry its 64 bytes a particle.
        if plan.gas.is_some() {
            world.spawn_batch(particles.iter().map(|p| (particle(p), SlipState::default())).collect::<Vec<_>>());
        } else {
            world.spawn_batch(particles.iter().map(particle).collect::<Vec<_>>());
        }
        if let Some(g) = &plan.gas {
            let mut fields = GasFields::new(g.grid, g.settings.inflow_velocity);
            if let Some(model) = &g.k_epsilon {
                fields.turbulence = Some(TurbulenceFields::inflow(&g.grid, &g.settings, model));
                world.insert_resource(*model);
            }
            world.insert_resource(fields);
            world.insert_resource(g.settings);
            world.insert_resource(g.coupling);
            world.insert_resource(VoidFractionState {
                mapper: SolidVolumeMapper::new(g.void_fraction),
                solid: Vec::new(),
            });
        }
        world.insert_resource(plan.scenario.motion);
        let (schedule, catalog) = Self::build_schedule(&mut world, plan.gas.as_ref().map(|g| &g.forces), false);
        Ok(Self {
            world,
            schedule,
            catalog,
            plan,
            pool: Arc::new(pool),
        })
    }

    /// How `plan`'s bed splits over `processes` processes ([`Decomposition::plan`]) and the ghost
    /// reach; refused, with the numbers, when a block would be thinner than the reach.
    pub fn split_of(plan: &RunPlan, processes: usize) -> Result<(Decomposition, f64), SetupError> {
        let reach = largest_reach(plan.shape.length(), plan.scenario.neighbour_skin);
        let split = Decomposition::plan(&plan.domain, processes, reach).map_err(|e| SetupError::Decomposition(e.to_string()))?;
        Ok((split, reach))
    }

    /// Run this process's block of the bed, one of `group`'s ([`DecomposedBed`]): the bed split
    /// as [`Decomposition::plan`] splits it, refused when a block would be thinner than the
    /// contact reach. The gas, if any, is solved whole on every process; each process maps and
    /// drags the particles it owns, and the processes add their cell sums exactly.
    pub fn decompose(&mut self, group: Arc<dyn ProcessGroup>) -> Result<(), SetupError> {
        let (split, reach) = Self::split_of(&self.plan, group.size())?;
        self.world.insert_resource(DecomposedBed::new(group, split, reach));
        self.world.insert_resource(EvaluatedRows::default());
        let timed = self.world.contains_resource::<PhaseTimings>();
        (self.schedule, self.catalog) = Self::build_schedule(&mut self.world, self.plan.gas.as_ref().map(|g| &g.forces), timed);
        Ok(())
    }

    /// The step: the DEM core, and with a gas (`forces`) the coupling with its force models; on
    /// one process of a decomposed bed, with its neighbour phase.
    fn build_schedule(world: &mut World, forces: Option<&ForceModels>, timed: bool) -> (Schedule, SystemCatalog) {
        let motion = world.get_resource::<Motion>().copied().unwrap_or_default();
        let mut builder = StepBuilder::with_motion(motion);
        if world.contains_resource::<DecomposedBed>() {
            builder.decomposed();
        }
        if let Some(forces) = forces {
            builder.add_coupled(Phase::Publish, publish_motion);
            builder
                .add_coupled(Phase::VoidFraction, map_void_fraction)
                .add_coupled(Phase::FluidSolve, solve_gas);
            if world.contains_resource::<KEpsilonSettings>() {
                builder.add_coupled(Phase::FluidSolve, solve_turbulence);
            }
            // The registry's order: the drag first, which writes drag and pressure and resets
            // lift, torque and the exchange; the models after it add to them (the builder runs
            // a phase in the order added). Each model's systems form its set, on from the step of
            // its `from` time.
            let dt = world.resource::<TimeStep>().dt;
            for (key, model) in forces.active() {
                let switch = Switch {
                    set: ForceSet(key),
                    from_step: forces.from.get(key).map(|t| (t / dt).round() as u64),
                };
                builder.in_set(switch, |step| model.install(world, step));
            }
            builder.add_coupled(Phase::Collect, collect_hydrodynamic_forces);
        }
        let (mut schedule, catalog) = if timed { builder.with_timings() } else { builder }.finish();
        schedule.initialize(world).expect("the step graph has no cycles");
        (schedule, catalog)
    }

    /// Time every phase of the step into the [`PhaseTimings`] resource from now on.
    pub fn enable_timings(&mut self) {
        self.world.insert_resource(PhaseTimings::default());
        (self.schedule, self.catalog) = Self::build_schedule(&mut self.world, self.plan.gas.as_ref().map(|g| &g.forces), true);
    }

    /// The world, with the particle components holding the current state.
    pub fn world(&mut self) -> &World {
        self.publish();
        &self.world
    }

    /// The world to change, with the particle components holding the current state; whatever is
    /// changed in them is what the next step starts from.
    pub fn world_mut(&mut self) -> &mut World {
        self.publish();
        self.world.resource_mut::<ParticleArrays>().live = false;
        &mut self.world
    }

    /// A resource of the world, as it stands. The particle components may be behind the live
    /// state: read them through [`Self::world`].
    pub fn resource<R: Resource>(&self) -> Option<&R> {
        self.world.get_resource::<R>()
    }

    /// Copy the arrays' state into the particle components, when they are behind.
    fn publish(&mut self) {
        let pool = Arc::clone(&self.pool);
        pool.install(|| publish_bed_state(&mut self.world));
    }

    /// Start the phase timings afresh (see [`Self::enable_timings`]).
    pub fn restart_timings(&mut self) {
        self.world.resource_mut::<PhaseTimings>().restart();
    }

    /// Advance one DEM step.
    pub fn step(&mut self) {
        self.steps(1);
    }

    /// Advance `n` DEM steps, all in one visit to the thread pool (a visit costs a hand-over to a
    /// worker and back).
    pub fn steps(&mut self, n: u64) {
        let (world, schedule) = (&mut self.world, &mut self.schedule);
        self.pool.install(|| {
            for _ in 0..n {
                schedule.run(world);
            }
        });
    }

    /// Run `f` on this simulation inside its thread pool, so that the parallel loops of `f` use
    /// the `--threads` workers the steps use (already awake) rather than the global pool.
    pub fn in_pool<R: Send>(&mut self, f: impl FnOnce(&mut Self) -> R + Send) -> R {
        let pool = Arc::clone(&self.pool);
        pool.install(|| f(self))
    }

    /// The stability guards on the state as it stands, against `limits`
    /// ([`spheroflow_systems::stability`]), on the current rayon pool (run it inside
    /// [`Self::in_pool`] for the run's workers).
    pub fn check_stability(&mut self, limits: &GuardSpec) -> Result<(), Instability> {
        check_stability(&mut self.world, self.plan.shape.width(), limits)
    }

    /// Steps completed.
    pub fn step_count(&self) -> u64 {
        self.world.resource::<SimulationClock>().step
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.step_count() as f64 * self.plan.scenario.time_step
    }

    /// Number of particles.
    pub fn particle_count(&mut self) -> usize {
        self.world.query::<&Pose>().iter(&self.world).len()
    }

    /// Names of the systems in the order the schedule runs them.
    pub fn system_order(&self) -> Vec<String> {
        self.schedule
            .systems()
            .map(|systems| systems.map(|(_, s)| s.name().to_string()).collect())
            .unwrap_or_default()
    }

    /// Energies and speeds of the bed.
    pub fn energy(&mut self) -> BedEnergy {
        self.publish();
        let g = self.plan.scenario.gravity;
        BedEnergy::measure(&mut self.world, g)
    }

    /// Pressure drop across the bed (Pa), see [`pressure_drop`]; `None` without gas.
    pub fn pressure_drop(&self) -> Option<f64> {
        let settings = self.world.get_resource::<GasSettings>()?;
        self.world.get_resource::<GasFields>().map(|gas| pressure_drop(gas, settings))
    }

    /// Copy of every particle's state, in index order.
    pub fn snapshot(&mut self) -> Vec<ParticleSnapshot> {
        self.publish();
        let mut q = self
            .world
            .query::<(&Shape, &Pose, &Velocity, &AngularMomentum, &ContactForce, &HydroForce)>();
        q.iter(&self.world)
            .map(|(shape, pose, velocity, l, contact, hydro)| ParticleSnapshot {
                shape: *shape,
                pose: *pose,
                velocity: *velocity,
                angular_momentum: l.0,
                contact: *contact,
                hydro: *hydro,
            })
            .collect()
    }

    /// FNV-1a hash of the bits of every position, orientation, velocity and angular momentum:
    /// equal hashes mean bit-identical states.
    pub fn state_hash(&mut self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for p in self.snapshot() {
            let q = p.pose.orientation;
            let values = [
                p.pose.position.to_array(),
                p.velocity.linear.to_array(),
                p.angular_momentum.to_array(),
            ]
            .into_iter()
            .flatten()
            .chain([q.x, q.y, q.z, q.w]);
            for v in values {
                for b in v.to_bits().to_le_bytes() {
                    h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
                }
            }
        }
        h
    }

    /// The complete state as a checkpoint (without the run's progress, which the run loop adds).
    pub fn checkpoint(&mut self) -> Checkpoint {
        let particles: Vec<ParticleRecord> = self
            .snapshot()
            .iter()
            .map(|p| ParticleRecord {
                shape: p.shape,
                position: p.pose.position,
                orientation: p.pose.orientation,
                velocity: p.velocity.linear,
                angular_velocity: p.velocity.angular,
                angular_momentum: p.angular_momentum,
                contact: p.contact,
                hydro: p.hydro,
            })
            .collect();
        let arrays = self.world.resource::<ParticleArrays>();
        // Before the first step the arrays are empty: their order is the query order.
        let identity: Vec<u32>;
        let order = if arrays.order.len() == particles.len() {
            &arrays.order
        } else {
            identity = (0..particles.len() as u32).collect();
            &identity
        };
        let list = self.world.resource::<NeighbourList>();
        // A decomposed bed's processes each hold a part of the list: the checkpoint holds the
        // whole bed's, made again from the last build.
        let (pair_history, wall_history, neighbours, neighbour_shares) = if self.world.contains_resource::<DecomposedBed>() {
            let (state, shares, (pairs, walls)) = whole_bed_list(&self.world);
            (pairs, walls, state, shares)
        } else {
            let (pair_history, wall_history) = list.export_history(order);
            (pair_history, wall_history, list.state(order), list.shares().to_vec())
        };
        Checkpoint {
            step: self.step_count(),
            time_step: self.plan.scenario.time_step,
            density: self.plan.scenario.particles.density,
            particles,
            pair_history,
            wall_history,
            neighbours,
            gas: self.world.get_resource::<GasFields>().cloned(),
            progress: None,
            neighbour_shares,
        }
    }

    /// The simulation of `plan` in the state `checkpoint` holds, to continue the run that wrote
    /// it: the particles with the forces they carry between steps, the step counter, the
    /// neighbour list exactly as it stood and the gas. Stepping it gives bit for bit what the run
    /// would have given had it not stopped. A checkpoint of other particles, another time step, a
    /// step past the plan's end, a gas on another grid or with another turbulence model, or an
    /// inconsistent neighbour list is refused with the reason.
    pub fn resume(plan: RunPlan, checkpoint: Checkpoint, path: &Path, threads: usize) -> Result<Self, SetupError> {
        let refuse = |reason: String| SetupError::Mismatch {
            path: path.display().to_string(),
            reason,
        };
        if let Some(reason) = checkpoint.mismatch(&plan.shape, plan.scenario.particles.density, &plan.domain) {
            return Err(refuse(reason));
        }
        if let Some(reason) = continuation_mismatch(&checkpoint, plan.scenario.time_step, plan.steps, plan.gas.as_ref()) {
            return Err(refuse(reason));
        }
        let particles = ParticleInit::from_checkpoint(&checkpoint);
        let n = particles.len();
        let mut sim = Self::with_particles(plan, &particles, threads)?;
        let world = &mut sim.world;
        let mut q = world.query::<(&mut Velocity, &mut HydroForce)>();
        for ((mut velocity, mut hydro), record) in q.iter_mut(world).zip(&checkpoint.particles) {
            velocity.angular = record.angular_velocity;
            *hydro = record.hydro;
        }
        world.resource_mut::<SimulationClock>().step = checkpoint.step;
        let mut arrays = std::mem::take(world.resource_mut::<ParticleArrays>().as_mut());
        world
            .resource_mut::<NeighbourList>()
            .restore_state(&mut arrays, n, checkpoint.neighbours, checkpoint.neighbour_shares)
            .map_err(refuse)?;
        *world.resource_mut::<ParticleArrays>() = arrays;
        if let Some(gas) = checkpoint.gas {
            world.insert_resource(gas);
        }
        Ok(sim)
    }
}

impl ParticleInit {
    /// The particles of a checkpoint, with their velocities and last contact forces.
    pub fn from_checkpoint(checkpoint: &Checkpoint) -> Vec<Self> {
        checkpoint
            .particles
            .iter()
            .map(|p| Self {
                position: p.position,
                orientation: p.orientation,
                velocity: p.velocity,
                angular_momentum: p.angular_momentum,
                contact: p.contact,
            })
            .collect()
    }

    /// A particle at rest with no force history.
    pub fn at_rest(position: DVec3, orientation: DQuat) -> Self {
        Self {
            position,
            orientation,
            velocity: DVec3::ZERO,
            angular_momentum: DVec3::ZERO,
            contact: ContactForce::default(),
        }
    }
}

/// Samples are taken of a simulation here, so that `sample.rs`, which the analyses and the
/// checkpoint read, does not depend on the simulation.
impl Sample {
    /// The current state of `sim` with its pressure drop ([`Simulation::pressure_drop`]), as a
    /// run samples it.
    pub fn take(sim: &mut Simulation) -> Self {
        let pressure_drop = sim.pressure_drop();
        Self::of(sim, pressure_drop)
    }

    /// The current state of `sim`, rounded to single precision.
    pub fn of(sim: &mut Simulation, pressure_drop: Option<f64>) -> Self {
        let time = sim.time();
        let particles = sim
            .snapshot()
            .iter()
            .map(|p| ParticleSample {
                position: p.pose.position.as_vec3(),
                axis: p.pose.axis().as_vec3(),
                velocity: p.velocity.linear.as_vec3(),
                angular_momentum: p.angular_momentum.as_vec3(),
            })
            .collect();
        Self {
            time,
            pressure_drop,
            particles,
        }
    }
}

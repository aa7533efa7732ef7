//! The coupling of particles and gas (SPEC §4–5): at every coupling step the void fraction is
//! mapped from the particles, the gas advances one step, and the drag and pressure-gradient
//! forces on the particles are recomputed and held until the next coupling step.
//!
//! Drag is evaluated with the gas velocity and void fraction of the cell holding the particle's
//! centre; its reaction goes to that same cell as the semi-implicit exchange
//! `β = Σ K_p / V_cell`, `β ū_p = Σ K_p v_p / V_cell` (Eq. 8), which the next gas step uses.
//!
//! The sums over particles into cells (solid volume, exchange) are exact ([`crate::exact_sum`]),
//! so they do not depend on the order of the particles. In a decomposed bed
//! ([`CoupledParticles`]) each process maps and drags the particles it owns, and the processes add
//! their cell sums: every process then holds the whole bed's fields, bit for bit those of one
//! process, and solves the same gas (replicated).

use crate::boundary_half_cells;
use crate::components::{HydroForce, Pose, Velocity};
use crate::decomposed_bed::{DecomposedBed, EvaluatedRows};
use crate::drag_closure::{DragOptions, GasProperties, ReynoldsConvention, ShapeDrag, incidence_angle, reynolds_number};
use crate::exchange_sums::{ParticleTerm, spread_exactly};
use crate::gas_fields::{GasFields, MomentumExchange};
use crate::gas_settings::GasSettings;
use crate::interpolation::{GasInterpolation, Reading};
use crate::particle_arrays::{PARTICLE_CHUNK, ParticleArrays};
use crate::process_group::ProcessGroup;
use crate::serial_time::on_one_thread;
use crate::shape::Shape;
use crate::time::SimulationClock;
use crate::vans::advance_gas;
use crate::void_fraction::{SolidVolumeMapper, void_fraction};
use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemParam;
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Whether the gas feels the particles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum CouplingMode {
    /// Particles and gas act on each other (default).
    #[default]
    TwoWay,
    /// The particles feel the gas, the gas does not feel them (void fraction 1, no exchange).
    OneWay,
}

/// How and how often particles and gas are coupled.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Coupling {
    /// DEM steps per gas step.
    pub interval: u64,
    /// One- or two-way.
    pub mode: CouplingMode,
    /// Drag closure options.
    pub drag: DragOptions,
    /// Smallest void fraction the gas sees.
    pub void_floor: f64,
    /// How the gas is read at a particle and its reaction spread back.
    pub interpolation: GasInterpolation,
}

/// The void-fraction mapping and its per-cell solid volume.
#[derive(Resource, Debug)]
pub struct VoidFractionState {
    /// The mapping of particle volume to cells.
    pub mapper: SolidVolumeMapper,
    /// Solid volume per cell at the last coupling step (m³).
    pub solid: Vec<f64>,
}

/// Run condition: this DEM step is a coupling step (steps 0, N, 2N, …).
pub fn is_coupling_step(clock: Res<SimulationClock>, coupling: Res<Coupling>) -> bool {
    clock.step.is_multiple_of(coupling.interval)
}

/// The particles whose coupling this process evaluates: every particle, unless the bed is
/// decomposed over processes, where each evaluates those it owns (their components hold the
/// current motion, [`crate::particle_arrays::publish_motion`]) and adds its cell sums to the other
/// processes' ([`Self::group`]). Force models skip the rows [`Self::couples`] refuses; their
/// forces are filled in from the owners when the state is published
/// ([`crate::decomposed_bed::publish_bed_state`]).
#[derive(SystemParam)]
pub struct CoupledParticles<'w> {
    arrays: Option<Res<'w, ParticleArrays>>,
    bed: Option<Res<'w, DecomposedBed>>,
}

impl CoupledParticles<'_> {
    /// Whether this process evaluates the particle of query row `row`.
    #[inline]
    pub fn couples(&self, row: usize) -> bool {
        match (&self.bed, &self.arrays) {
            (Some(_), Some(arrays)) => arrays.owns_row(row),
            _ => true,
        }
    }

    /// The processes whose cell sums are added to this one's; none for a bed on one process.
    pub fn group(&self) -> Option<&dyn ProcessGroup> {
        self.bed.as_ref().map(|bed| bed.group())
    }
}

/// Each table of a query's `contiguous_iter` (or `_mut`) with the query row of its first
/// particle, so that a system over the tables can ask [`CoupledParticles::couples`] about the
/// row `first + r` of its `r`-th particle; `len` gives a table's particle count.
pub fn with_first_rows<T>(tables: impl Iterator<Item = T>, len: impl Fn(&T) -> usize) -> impl Iterator<Item = (usize, T)> {
    tables.scan(0, move |next, table| {
        let first = *next;
        *next += len(&table);
        Some((first, table))
    })
}

/// Map particle volume to the gas cells and update the void fraction (two-way coupling only).
pub fn map_void_fraction(
    particles: Query<(&Pose, &Shape)>,
    coupled: CoupledParticles,
    coupling: Res<Coupling>,
    mut state: ResMut<VoidFractionState>,
    mut gas: ResMut<GasFields>,
) {
    if coupling.mode == CouplingMode::OneWay {
        return;
    }
    let state = state.as_mut();
    let gas = gas.as_mut();
    let mapped = |row: usize| coupled.couples(row);
    // The components' own columns when the particles fill one table (a bed of one kind of
    // particle); otherwise a copy of them, table after table, in the query's order.
    let tables: Vec<(&[Pose], &[Shape])> = particles.contiguous_iter().expect("particle components are table-stored").collect();
    if let [(poses, shapes)] = tables.as_slice() {
        state
            .mapper
            .map_part(&gas.grid, poses, shapes, &mapped, coupled.group(), &mut state.solid);
    } else {
        let (poses, shapes): (Vec<Pose>, Vec<Shape>) = on_one_thread(|| {
            tables
                .iter()
                .flat_map(|(poses, shapes)| poses.iter().copied().zip(shapes.iter().copied()))
                .unzip()
        });
        state
            .mapper
            .map_part(&gas.grid, &poses, &shapes, &mapped, coupled.group(), &mut state.solid);
    }
    on_one_thread(|| void_fraction(&gas.grid, &state.solid, coupling.void_floor, &mut gas.void_fraction));
    if gas.last_solve.is_none() {
        // The first mapping is the initial state, not a change over one gas step.
        gas.void_fraction_old.clone_from(&gas.void_fraction);
    }
}

/// Advance the gas by one step.
pub fn solve_gas(mut gas: ResMut<GasFields>, settings: Res<GasSettings>) {
    advance_gas(&mut gas, &settings);
}

/// The gas a particle feels: the index of the cell holding its centre, that cell's void
/// fraction `ε_f`, and the slip `v' = u_f − v_p` of the cell-centre gas velocity over the
/// particle velocity. Drag, lift and torque all use it, so they see the same gas.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalGas {
    /// Cell of the particle's centre (nearest cell when it sits on the boundary).
    pub cell: usize,
    /// Void fraction `ε_f` of that cell.
    pub voidage: f64,
    /// Slip `v' = u_f − v_p` (m/s).
    pub slip: DVec3,
}

/// What the drag saw at a particle on the last coupling step: the gas there ([`LocalGas`]),
/// the volume-equivalent diameter `d_v`, the Reynolds number in the drag's convention and the
/// incidence `α`. Written by [`compute_drag`] and read by the force models that run after it in
/// the same phase (lift, torque), so they see the same gas and do not evaluate it again.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct SlipState {
    /// The gas at the particle.
    pub gas: LocalGas,
    /// Volume-equivalent diameter `d_v` (m).
    pub diameter: f64,
    /// Particle Reynolds number in the drag's convention.
    pub reynolds: f64,
    /// Incidence `α ∈ [0, π/2]` between the axis and the slip (rad).
    pub incidence: f64,
}

impl SlipState {
    /// The state of a particle of shape `shape` with unit axis `axis` in the gas `gas`, with the
    /// Reynolds number in the convention `reynolds`: what [`compute_drag`] records, for a
    /// particle evaluated on its own.
    pub fn new(shape: &Shape, properties: &GasProperties, reynolds: ReynoldsConvention, axis: DVec3, gas: LocalGas) -> Self {
        let diameter = shape.volume_equivalent_diameter();
        Self {
            gas,
            diameter,
            reynolds: reynolds_number(properties, diameter, gas.slip.length(), gas.voidage, reynolds),
            incidence: incidence_angle(axis, gas.slip),
        }
    }
}

impl SlipState {
    /// The state of a particle evaluated on its own, in slip `slip` and void fraction `voidage`
    /// (of no cell in particular): what the lift and torque models' own `force` and `torque`
    /// evaluate.
    pub fn at(shape: &Shape, properties: &GasProperties, reynolds: ReynoldsConvention, axis: DVec3, slip: DVec3, voidage: f64) -> Self {
        Self::new(shape, properties, reynolds, axis, LocalGas { cell: 0, voidage, slip })
    }
}

impl Default for SlipState {
    /// No gas seen yet: zero slip in clear gas.
    fn default() -> Self {
        Self {
            gas: LocalGas {
                cell: 0,
                voidage: 1.0,
                slip: DVec3::ZERO,
            },
            diameter: 0.0,
            reynolds: 0.0,
            incidence: 0.0,
        }
    }
}

impl LocalGas {
    /// The gas at a particle as `interpolation` reads it (void fraction and cell-centre velocity
    /// of its cell, or blended over the cells around its centre, [`crate::interpolation`]), with
    /// where it read them.
    pub fn read(fields: &GasFields, interpolation: GasInterpolation, pose: &Pose, velocity: &Velocity) -> (Self, Reading) {
        Self::read_with(fields, interpolation, pose, velocity, |c| fields.cell_velocity(c))
    }

    /// [`Self::read`] with the cell-centre gas velocity of cell `c` given by `centre_velocity(c)`
    /// (worked out once per cell instead of once per particle, [`CellGas`]).
    fn read_with(
        fields: &GasFields,
        interpolation: GasInterpolation,
        pose: &Pose,
        velocity: &Velocity,
        centre_velocity: impl Fn(usize) -> DVec3,
    ) -> (Self, Reading) {
        let reading = interpolation.reading(&fields.grid, pose.position);
        let gas = Self {
            cell: reading.cell,
            voidage: reading.sample(|c| fields.void_fraction[c]),
            slip: reading.sample(centre_velocity) - velocity.linear,
        };
        (gas, reading)
    }
}

/// Cells per parallel task of [`CellGas::of`].
const CELL_CHUNK: usize = 512;

/// The gas of every cell as the particles read it, worked out once per coupling step: the
/// cell-centre velocity ([`GasFields::cell_velocity`]) and the pressure gradient
/// ([`boundary_half_cells::pressure_gradient`]). A bed has several particles per cell (4.5 per
/// cell on average in the paper's), so this is cheaper than evaluating both per particle, and
/// gives the same numbers.
struct CellGas {
    velocity: Vec<DVec3>,
    pressure_gradient: Vec<DVec3>,
}

impl CellGas {
    fn of(fields: &GasFields, settings: &GasSettings) -> Self {
        let (velocity, pressure_gradient) = (0..fields.grid.cell_count())
            .into_par_iter()
            .with_min_len(CELL_CHUNK)
            .map(|c| (fields.cell_velocity(c), boundary_half_cells::pressure_gradient(fields, settings, c)))
            .unzip();
        Self {
            velocity,
            pressure_gradient,
        }
    }
}

/// Append one table's per-particle results to those of the tables before it, in table order.
/// A bed of one kind of particle is one table: its results are moved into place, not copied.
pub fn append_table<T>(all: &mut Vec<T>, table: Vec<T>) {
    if all.is_empty() {
        *all = table;
    } else {
        all.extend(table);
    }
}

/// Add `−F_p / V_cell` of every particle to the explicit force density of its cell, summed
/// exactly over the particles and the processes of `group` ([`spread_exactly`]): the reaction the
/// gas feels of particle forces other than drag (`f_explicit` of the gas momentum equation). Each
/// term is a particle's centre and its force `F_p`, handed to the cells `interpolation` reads the
/// gas from there (the trilinear weights spread it); `None` stands for a particle another process
/// evaluates.
pub fn add_explicit_reaction(
    gas: &mut GasFields,
    interpolation: GasInterpolation,
    forces: &[ParticleTerm<3>],
    group: Option<&dyn ProcessGroup>,
) {
    let volume = gas.grid.cell_volume();
    // Each cell's `Σ F_p`, divided by the cell's volume once.
    let sums = spread_exactly(&gas.grid, interpolation, forces, 0, group);
    for (c, explicit) in gas.exchange.explicit_force.iter_mut().enumerate() {
        *explicit -= DVec3::new(sums.value(c, 0), sums.value(c, 1), sums.value(c, 2)) / volume;
    }
}

/// Drag and pressure-gradient force on every particle; gather the exchange for the next gas step.
///
/// Runs first in the `Hydrodynamics` phase and starts it afresh: it writes `drag` and `pressure`
/// and resets `lift` and `torque` to zero, and starts the exchange with `explicit_force` zero.
/// The force models added after it in the phase (lift, torques) add to those fields and to the
/// exchange, so two models of one kind sum instead of overwriting each other.
///
/// The exchange `β = Σ K_p / V_cell`, `β ū_p = Σ K_p v_p / V_cell` (Eq. 8) is summed exactly over
/// the particles this process evaluates ([`CoupledParticles`]) and then over the processes; in a
/// decomposed bed it also records which rows it evaluated ([`EvaluatedRows`]).
pub fn compute_drag(
    mut particles: Query<(&Pose, &Velocity, &Shape, &mut HydroForce, &mut SlipState)>,
    coupled: CoupledParticles,
    evaluated: Option<ResMut<EvaluatedRows>>,
    settings: Res<GasSettings>,
    coupling: Res<Coupling>,
    mut gas: ResMut<GasFields>,
) {
    let properties = settings.properties();
    let fields = &*gas;
    if let Some(mut evaluated) = evaluated {
        let rows = particles.iter().len() as u32;
        evaluated.0 = (0..rows).filter(|&row| coupled.couples(row as usize)).collect();
    }
    // The flow-independent part of the closure, worked out once for the bed's shape.
    let Some(bed_shape) = particles.iter().next().map(|(_, _, shape, _, _)| ShapeDrag::new(shape)) else {
        gas.exchange = MomentumExchange::zero(gas.grid.cell_count());
        return;
    };
    let cell_gas = CellGas::of(fields, &settings);
    // Each particle's term of the exchange, `K_p` and `K_p v_p` at its centre.
    let mut terms: Vec<ParticleTerm<4>> = Vec::new();
    let tables = particles.contiguous_iter_mut().expect("particle components are table-stored");
    for (start, (poses, velocities, shapes, mut hydro, mut state)) in with_first_rows(tables, |(poses, ..)| poses.len()) {
        let chunk: Vec<ParticleTerm<4>> = (
            poses,
            velocities,
            shapes,
            hydro.bypass_change_detection(),
            state.bypass_change_detection(),
        )
            .into_par_iter()
            .enumerate()
            .with_min_len(PARTICLE_CHUNK)
            .map(|(r, (pose, velocity, shape, hydro, state))| {
                if !coupled.couples(start + r) {
                    return None;
                }
                let closure = if *shape == bed_shape.shape {
                    bed_shape
                } else {
                    ShapeDrag::new(shape)
                };
                let (local, reading) = LocalGas::read_with(fields, coupling.interpolation, pose, velocity, |c| cell_gas.velocity[c]);
                let d = closure.drag(&properties, &coupling.drag, pose.axis(), local.slip, local.voidage);
                *state = SlipState {
                    gas: local,
                    diameter: d.diameter,
                    reynolds: d.reynolds,
                    incidence: d.incidence,
                };
                *hydro = HydroForce {
                    drag: d.force,
                    pressure: -shape.volume() * reading.sample(|c| cell_gas.pressure_gradient[c]),
                    lift: DVec3::ZERO,
                    torque: DVec3::ZERO,
                };
                let [x, y, z] = (d.coefficient * velocity.linear).to_array();
                Some((pose.position, [d.coefficient, x, y, z]))
            })
            .collect();
        append_table(&mut terms, chunk);
    }
    let gas = gas.as_mut();
    let cells = gas.grid.cell_count();
    let mut exchange = MomentumExchange::zero(cells);
    if coupling.mode == CouplingMode::TwoWay {
        let volume = gas.grid.cell_volume();
        // Each cell's `Σ K_p` and `Σ K_p v_p`, divided by the cell's volume once.
        let sums = spread_exactly(&gas.grid, coupling.interpolation, &terms, 1, coupled.group());
        for c in 0..cells {
            exchange.beta[c] = sums.value(c, 0) / volume;
            exchange.beta_velocity[c] = DVec3::new(sums.value(c, 1), sums.value(c, 2), sums.value(c, 3)) / volume;
        }
    }
    gas.exchange = exchange;
}

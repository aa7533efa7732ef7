//! Stability guards: after every coupling step the run checks that the state is still one the
//! models can be trusted with, and stops with the step, the time, the particle or cell, the
//! quantity and its value when it is not (issue 6).
//!
//! The checks, in the order they are made (the first that fails is reported):
//! 1. every gas quantity is finite: the face velocities, pressure, void fraction and, with k–ε,
//!    k, ε and the eddy viscosity (in that order, each from its lowest face or cell);
//! 2. every particle quantity is finite — position, orientation, velocity, angular velocity,
//!    angular momentum, contact force and torque, hydrodynamic forces and torque — and every
//!    particle centre lies in the box: the lowest particle index that fails either (for one
//!    particle, a non-finite quantity first);
//! 3. the deepest particle–particle or particle–wall overlap, over the particle width, is within
//!    [`GuardSpec::max_overlap`];
//! 4. the largest gas Courant number is within [`GuardSpec::max_cfl`] and the convection
//!    scheme's bound;
//! 5. the last pressure solve converged, unless [`GuardSpec::stop_on_unconverged_pressure`] is
//!    off.
//!
//! The particle and contact scans, O(N) reads of memory, run in parallel on the current rayon
//! pool as a search for the first offender (for the overlap, the deepest, ties to the lowest
//! entry), so the report is the same whatever the number of threads; the gas scans, a few
//! thousand cells, run on one thread.

use crate::components::{AngularMomentum, ContactForce, HydroForce, Pose, Velocity};
use crate::contact::{ContactResults, OverlapContact};
use crate::decomposed_bed::publish_bed_state;
use crate::domain::Domain;
use crate::gas_fields::GasFields;
use crate::gas_settings::GasSettings;
use crate::neighbours::NeighbourList;
use crate::particle_arrays::ParticleArrays;
use crate::time::{SimulationClock, TimeStep};
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt;

/// The limits of the stability guards (scenario key `guards`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GuardSpec {
    /// Largest overlap of a particle–particle or particle–wall contact over the particle width
    /// `2R`, in (0, 1]. Default 0.1: the runs of the settling and fluidisation benchmarks (Hooke
    /// contacts, 10⁴ N/m, ≥ 10 steps per collision) never log more than 0.032 at their log times
    /// (`settle_small`: rods dropped onto the bed), so 0.1 is three times the deepest overlap a
    /// resolved contact reaches here, and an overlap beyond it means a collision the time step or
    /// the stiffness does not resolve.
    #[serde(default = "default_max_overlap")]
    pub max_overlap: f64,
    /// Largest gas Courant number `C = Δt_gas Σ_a max|u_a| / h_a` of a cell, the maximum taken
    /// over the two faces of the cell normal to each axis `a`. Default 1: the gas momentum is
    /// advanced by forward Euler with first-order upwind convection ([`crate::vans`]),
    /// which makes the new face velocity a weighted mean of its old upwind neighbours, and so
    /// bounded, exactly while `C ≤ 1`; above it the shortest waves grow every step. The explicit
    /// diffusion takes a further `2 ν Δt Σ 1/h_a²` of the margin, which is small for a gas: 4e-5
    /// for air in the paper's cells (ν = 1.5e-5 m²/s, Δt = 1e-4 s, h = 15 mm), 2e-3 more with an
    /// eddy viscosity of 1e-3 Pa s, the order of the paper's k–ε inflow. With the second-order
    /// convection `gas.convection: VanLeer` the guard holds the scheme's bound ½ where that is
    /// lower ([`crate::convection::Convection::courant_limit`]).
    #[serde(default = "default_max_cfl")]
    pub max_cfl: f64,
    /// Stop when the pressure solve of a gas step did not reach its tolerance within its
    /// iteration cap (default `true`): the velocities of that step do not satisfy continuity.
    #[serde(default = "default_stop_on_unconverged_pressure")]
    pub stop_on_unconverged_pressure: bool,
}

fn default_max_overlap() -> f64 {
    0.1
}

fn default_max_cfl() -> f64 {
    1.0
}

fn default_stop_on_unconverged_pressure() -> bool {
    true
}

impl Default for GuardSpec {
    fn default() -> Self {
        Self {
            max_overlap: default_max_overlap(),
            max_cfl: default_max_cfl(),
            stop_on_unconverged_pressure: default_stop_on_unconverged_pressure(),
        }
    }
}

/// Particles one thread scans in a row.
const CHUNK: usize = 4096;

/// A particle quantity the guards check for finiteness.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParticleQuantity {
    /// Centre of mass (m).
    Position,
    /// Orientation quaternion (x, y, z, w).
    Orientation,
    /// Velocity (m/s).
    Velocity,
    /// Angular velocity (rad/s).
    AngularVelocity,
    /// Angular momentum (kg m²/s).
    AngularMomentum,
    /// Contact force (N).
    ContactForce,
    /// Contact torque (N m).
    ContactTorque,
    /// Drag force (N).
    DragForce,
    /// Pressure-gradient force (N).
    PressureForce,
    /// Lift force (N).
    LiftForce,
    /// Hydrodynamic torque (N m).
    HydrodynamicTorque,
}

impl ParticleQuantity {
    /// Name and unit.
    fn describe(self) -> (&'static str, &'static str) {
        match self {
            Self::Position => ("position", "m"),
            Self::Orientation => ("orientation quaternion (x, y, z, w)", ""),
            Self::Velocity => ("velocity", "m/s"),
            Self::AngularVelocity => ("angular velocity", "rad/s"),
            Self::AngularMomentum => ("angular momentum", "kg m²/s"),
            Self::ContactForce => ("contact force", "N"),
            Self::ContactTorque => ("contact torque", "N m"),
            Self::DragForce => ("drag force", "N"),
            Self::PressureForce => ("pressure-gradient force", "N"),
            Self::LiftForce => ("lift force", "N"),
            Self::HydrodynamicTorque => ("hydrodynamic torque", "N m"),
        }
    }
}

/// A gas quantity the guards check for finiteness.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GasQuantity {
    /// x-velocity on an x-face (m/s).
    VelocityX,
    /// y-velocity on a y-face (m/s).
    VelocityY,
    /// z-velocity on a z-face (m/s).
    VelocityZ,
    /// Pressure in a cell (Pa).
    Pressure,
    /// Void fraction of a cell.
    VoidFraction,
    /// Turbulent kinetic energy k of a cell (m²/s²).
    TurbulentKineticEnergy,
    /// Dissipation rate ε of a cell (m²/s³).
    Dissipation,
    /// Eddy viscosity μ_t of a cell (Pa s).
    EddyViscosity,
}

impl GasQuantity {
    /// Name, unit and whether it lives on faces (normal to the given axis) or in cells.
    fn describe(self) -> (&'static str, &'static str, Option<usize>) {
        match self {
            Self::VelocityX => ("gas x-velocity", "m/s", Some(0)),
            Self::VelocityY => ("gas y-velocity", "m/s", Some(1)),
            Self::VelocityZ => ("gas z-velocity", "m/s", Some(2)),
            Self::Pressure => ("gas pressure", "Pa", None),
            Self::VoidFraction => ("void fraction", "", None),
            Self::TurbulentKineticEnergy => ("turbulent kinetic energy k", "m²/s²", None),
            Self::Dissipation => ("turbulent dissipation rate ε", "m²/s³", None),
            Self::EddyViscosity => ("eddy viscosity", "Pa s", None),
        }
    }
}

/// The other side of an overlapping contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OverlapPartner {
    /// Another particle (its index).
    Particle(usize),
    /// A wall of the box, numbered as [`Domain::walls`]: x−, x+, y−, y+, z− (bottom), z+ (top).
    Wall(usize),
}

/// What a guard found wrong.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Failure {
    /// A particle quantity is NaN or infinite.
    NonFiniteParticle {
        /// Particle index (its place in the checkpoint and the outputs).
        particle: usize,
        /// The quantity.
        quantity: ParticleQuantity,
        /// Its components (an orientation's x, y, z, w).
        value: [f64; 4],
    },
    /// A gas quantity is NaN or infinite.
    NonFiniteGas {
        /// The quantity.
        quantity: GasQuantity,
        /// Flat index into its field (faces or cells).
        index: usize,
        /// `(i, j, k)` of the face or cell.
        at: [usize; 3],
        /// Its value.
        value: f64,
    },
    /// A particle centre left the box.
    OutsideDomain {
        /// Particle index.
        particle: usize,
        /// Its centre (m).
        position: DVec3,
        /// The box.
        domain: Domain,
    },
    /// A contact overlaps by more than the limit.
    Overlap {
        /// Particle index (the lower of the two for a particle pair).
        particle: usize,
        /// The other particle or the wall.
        partner: OverlapPartner,
        /// Overlap (m).
        overlap: f64,
        /// Overlap over the particle width.
        over_width: f64,
        /// The particle width 2R (m).
        width: f64,
        /// [`GuardSpec::max_overlap`].
        limit: f64,
    },
    /// A gas cell's Courant number is above the limit.
    Courant {
        /// Flat cell index.
        cell: usize,
        /// `(i, j, k)` of the cell.
        at: [usize; 3],
        /// Per axis, the face velocity of largest magnitude of the cell (m/s).
        velocity: DVec3,
        /// The Courant number.
        courant: f64,
        /// Gas time step (s).
        time_step: f64,
        /// Cell size (m).
        spacing: DVec3,
        /// [`GuardSpec::max_cfl`].
        limit: f64,
    },
    /// The pressure solve of the last gas step did not converge.
    PressureNotConverged {
        /// Iterations taken.
        iterations: usize,
        /// Final relative residual.
        residual: f64,
        /// Tolerance asked for.
        tolerance: f64,
    },
    /// In a decomposed bed, a guard tripped on another process (which reports what).
    OnAnotherProcess {
        /// The lowest process whose guard tripped.
        process: usize,
    },
}

/// A stability guard tripped: when, and what.
#[derive(Clone, Debug, PartialEq)]
pub struct Instability {
    /// DEM steps completed.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// What failed (boxed: the error stays a pointer wide on the path that passes).
    pub failure: Box<Failure>,
}

impl std::error::Error for Instability {}

/// A vector as `(x, y, z)` with four significant digits.
struct Vector(DVec3);

impl fmt::Display for Vector {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        write!(f, "({:.4e}, {:.4e}, {:.4e})", v.x, v.y, v.z)
    }
}

const WALL_NAMES: [&str; 6] = [
    "the x− side wall",
    "the x+ side wall",
    "the y− side wall",
    "the y+ side wall",
    "the distributor (bottom wall, z−)",
    "the top wall (z+)",
];

impl fmt::Display for Instability {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "stability guard tripped at step {} (t = {:.6} s): ", self.step, self.time)?;
        match *self.failure {
            Failure::NonFiniteParticle { particle, quantity, value } => {
                let (name, unit) = quantity.describe();
                let shown = if quantity == ParticleQuantity::Orientation {
                    format!("({}, {}, {}, {})", value[0], value[1], value[2], value[3])
                } else {
                    format!("({}, {}, {}) {unit}", value[0], value[1], value[2])
                };
                write!(f, "particle {particle}: {name} is not finite: {shown}")
            }
            Failure::NonFiniteGas {
                quantity,
                index,
                at,
                value,
            } => {
                let (name, unit, axis) = quantity.describe();
                let place = match axis {
                    Some(a) => format!("{}-face", ["x", "y", "z"][a]),
                    None => "cell".to_string(),
                };
                let [i, j, k] = at;
                write!(f, "{name} is not finite in {place} ({i}, {j}, {k}) (index {index}): {value} {unit}")
            }
            Failure::OutsideDomain {
                particle,
                position,
                domain,
            } => write!(
                f,
                "particle {particle} left the box: its centre is at {} m, the box spans {} .. {} m",
                Vector(position),
                Vector(domain.min),
                Vector(domain.max)
            ),
            Failure::Overlap {
                particle,
                partner,
                overlap,
                over_width,
                width,
                limit,
            } => {
                let with = match partner {
                    OverlapPartner::Particle(other) => format!("particles {particle} and {other} overlap"),
                    OverlapPartner::Wall(wall) => {
                        format!("particle {particle} overlaps {}", WALL_NAMES.get(wall).copied().unwrap_or("a wall"))
                    }
                };
                write!(
                    f,
                    "{with} by {:.4} mm, {:.1} % of the particle width {:.4} mm (limit {:.1} %): the collision is not resolved; lower time_step or raise the stiffness",
                    overlap * 1e3,
                    100.0 * over_width,
                    width * 1e3,
                    100.0 * limit
                )
            }
            Failure::Courant {
                at,
                velocity,
                courant,
                time_step,
                spacing,
                limit,
                ..
            } => {
                let [i, j, k] = at;
                write!(
                    f,
                    "gas Courant number {courant:.3} in cell ({i}, {j}, {k}) is above the limit {limit} (face velocities up to {} m/s, gas time step {time_step:e} s, cells {} m): the explicit gas step is unstable; lower gas.time_step",
                    Vector(velocity),
                    Vector(spacing)
                )
            }
            Failure::PressureNotConverged {
                iterations,
                residual,
                tolerance,
            } => write!(
                f,
                "the gas pressure solve did not converge: relative residual {residual:.3e} after {iterations} iterations (tolerance {tolerance:e}); the gas velocities of this step do not conserve mass"
            ),
            Failure::OnAnotherProcess { process } => write!(f, "a guard tripped on process {process} of the decomposed bed"),
        }
    }
}

/// Check the state of `world`, a bed of particles `width` wide (`2R`), against `limits` (see the
/// module documentation for the order of the checks). Runs on the current rayon thread pool;
/// changes nothing but, when the live state fails its first scan, the particle components,
/// which it brings up to date with the live state to find the particle at fault.
pub fn check_stability(world: &mut World, width: f64, limits: &GuardSpec) -> Result<(), Instability> {
    let mut failure = first_failure(world, width, limits);
    // The processes of a decomposed bed stop together: each learns the lowest that failed.
    if let Some(bed) = world.get_resource::<crate::decomposed_bed::DecomposedBed>() {
        let group = bed.group();
        let failed = group.max(if failure.is_some() {
            -(group.rank() as f64)
        } else {
            f64::NEG_INFINITY
        });
        if failure.is_none() && failed.is_finite() {
            failure = Some(Failure::OnAnotherProcess {
                process: (-failed) as usize,
            });
        }
    }
    match failure {
        None => Ok(()),
        Some(failure) => {
            let step = world.resource::<SimulationClock>().step;
            Err(Instability {
                step,
                time: step as f64 * world.resource::<TimeStep>().dt,
                failure: Box::new(failure),
            })
        }
    }
}

fn first_failure(world: &mut World, width: f64, limits: &GuardSpec) -> Option<Failure> {
    // The gas first: a non-finite gas value reaches the drag of every particle in its cell
    // within one coupling step, so it is the cause where both are found.
    if let Some(gas) = world.get_resource::<GasFields>()
        && let Some(f) = non_finite_gas(gas)
    {
        return Some(f);
    }
    let domain = *world.get_resource::<Domain>()?;
    if let Some(f) = particle_failure(world, &domain) {
        return Some(f);
    }
    if let Some(f) = deepest_overlap(world, width, limits.max_overlap) {
        return Some(f);
    }
    let gas = world.get_resource::<GasFields>()?;
    let settings = world.get_resource::<GasSettings>()?;
    if let Some(f) = courant(
        gas,
        settings.time_step,
        limits.max_cfl.min(settings.numerics.convection.courant_limit()),
    ) {
        return Some(f);
    }
    match gas.last_solve {
        Some(report) if limits.stop_on_unconverged_pressure && !report.converged => Some(Failure::PressureNotConverged {
            iterations: report.iterations,
            residual: report.relative_residual,
            tolerance: settings.pressure_tolerance,
        }),
        _ => None,
    }
}

/// The first particle, in index order, with a non-finite quantity or a centre outside the box
/// (for one particle, a non-finite quantity first).
fn particle_failure(world: &mut World, domain: &Domain) -> Option<Failure> {
    // The live state passes as a whole in one scan; only a bed that fails it is searched in the
    // components for the first particle and quantity at fault.
    let mut passes = world.get_resource::<ParticleArrays>().and_then(|a| a.finite_and_inside(domain)) == Some(true);
    // The processes of a decomposed bed search together: publishing the state is collective.
    if let Some(bed) = world.get_resource::<crate::decomposed_bed::DecomposedBed>() {
        passes = !bed.group().any(!passes);
    }
    if passes {
        return None;
    }
    publish_bed_state(world);
    let world = &*world;
    let mut query = world.try_query::<(&Pose, &Velocity, &AngularMomentum, &ContactForce, &HydroForce)>()?;
    // Every particle has the same components, so the table chunks hold the particles in index
    // order, as the snapshot and the checkpoint list them.
    let mut start = 0;
    for (poses, velocities, momenta, contacts, hydro) in query.contiguous_iter(world).ok()? {
        let non_finite = |r: usize| {
            let vector = |quantity, v: DVec3| (!v.is_finite()).then_some((quantity, [v.x, v.y, v.z, 0.0]));
            let q = poses[r].orientation;
            let (velocity, h) = (&velocities[r], &hydro[r]);
            vector(ParticleQuantity::Position, poses[r].position)
                .or_else(|| (!q.is_finite()).then_some((ParticleQuantity::Orientation, [q.x, q.y, q.z, q.w])))
                .or_else(|| vector(ParticleQuantity::Velocity, velocity.linear))
                .or_else(|| vector(ParticleQuantity::AngularVelocity, velocity.angular))
                .or_else(|| vector(ParticleQuantity::AngularMomentum, momenta[r].0))
                .or_else(|| vector(ParticleQuantity::ContactForce, contacts[r].force))
                .or_else(|| vector(ParticleQuantity::ContactTorque, contacts[r].torque))
                .or_else(|| vector(ParticleQuantity::DragForce, h.drag))
                .or_else(|| vector(ParticleQuantity::PressureForce, h.pressure))
                .or_else(|| vector(ParticleQuantity::LiftForce, h.lift))
                .or_else(|| vector(ParticleQuantity::HydrodynamicTorque, h.torque))
        };
        // NaN and ±inf carry through a sum, so a finite sum of all the values clears a particle in
        // one test; a sum of finite values that overflowed is told apart by `non_finite`.
        let sum_is_finite = |r: usize| {
            let (pose, velocity, c, h) = (&poses[r], &velocities[r], &contacts[r], &hydro[r]);
            let q = pose.orientation;
            let sum = pose.position
                + velocity.linear
                + velocity.angular
                + momenta[r].0
                + c.force
                + c.torque
                + h.drag
                + h.pressure
                + h.lift
                + h.torque;
            (sum.element_sum() + q.x + q.y + q.z + q.w).is_finite()
        };
        let scan = |r: usize| {
            let bad = if sum_is_finite(r) { None } else { non_finite(r) };
            match bad {
                Some((quantity, value)) => Some(Failure::NonFiniteParticle {
                    particle: start + r,
                    quantity,
                    value,
                }),
                None if !domain.contains(poses[r].position) => Some(Failure::OutsideDomain {
                    particle: start + r,
                    position: poses[r].position,
                    domain: *domain,
                }),
                None => None,
            }
        };
        // Each thread scans whole chunks one particle after the other: a parallel search per
        // particle costs more than the test it makes.
        let n = poses.len();
        let found = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .find_map_first(|chunk| (chunk * CHUNK..n.min((chunk + 1) * CHUNK)).find_map(scan));
        if found.is_some() {
            return found;
        }
        start += poses.len();
    }
    None
}

/// `(i, j, k)` of entry `index` of a field laid out on `dims` with `i` fastest.
fn coordinates(dims: [usize; 3], index: usize) -> [usize; 3] {
    [index % dims[0], (index / dims[0]) % dims[1], index / (dims[0] * dims[1])]
}

/// The first non-finite gas value: the fields in the order of [`GasQuantity`], each from its
/// lowest index.
fn non_finite_gas(gas: &GasFields) -> Option<Failure> {
    let dims = gas.grid.dims;
    let face_dims = |a: usize| {
        let mut d = dims;
        d[a] += 1;
        d
    };
    let mut fields: Vec<(GasQuantity, &[f64], [usize; 3])> = vec![
        (GasQuantity::VelocityX, &gas.u, face_dims(0)),
        (GasQuantity::VelocityY, &gas.v, face_dims(1)),
        (GasQuantity::VelocityZ, &gas.w, face_dims(2)),
        (GasQuantity::Pressure, &gas.pressure, dims),
        (GasQuantity::VoidFraction, &gas.void_fraction, dims),
    ];
    if let Some(t) = &gas.turbulence {
        fields.extend([
            (GasQuantity::TurbulentKineticEnergy, &t.k[..], dims),
            (GasQuantity::Dissipation, &t.epsilon[..], dims),
            (GasQuantity::EddyViscosity, &t.eddy_viscosity[..], dims),
        ]);
    }
    fields.into_iter().find_map(|(quantity, values, layout)| {
        if sum_is_finite(values) {
            return None;
        }
        let index = values.iter().position(|v| !v.is_finite())?;
        Some(Failure::NonFiniteGas {
            quantity,
            index,
            at: coordinates(layout, index),
            value: values[index],
        })
    })
}

/// Whether the sum of `values` is finite, which it is when every value is (NaN and ±inf carry
/// through a sum; a sum of finite values that overflowed is told apart by the caller's search),
/// summed in eight lanes the compiler keeps in vector registers.
fn sum_is_finite(values: &[f64]) -> bool {
    let mut lanes = [0.0; 8];
    let mut chunks = values.chunks_exact(8);
    for chunk in &mut chunks {
        for (lane, v) in lanes.iter_mut().zip(chunk) {
            *lane += v;
        }
    }
    (lanes.iter().sum::<f64>() + chunks.remainder().iter().sum::<f64>()).is_finite()
}

/// The deepest overlap when it is over `limit` times the width; particle indices are query rows.
fn deepest_overlap(world: &World, width: f64, limit: f64) -> Option<Failure> {
    let results = world.get_resource::<ContactResults>()?;
    let list = world.get_resource::<NeighbourList>()?;
    let order = &world.get_resource::<ParticleArrays>()?.order;
    // The largest overlap alone is a plain maximum; which contact has it is only looked for
    // when it is over the limit.
    if results.max_overlap() / width <= limit {
        return None;
    }
    let deepest = results.deepest_overlap()?;
    let over_width = deepest.overlap / width;
    // The results are those of the last contact evaluation, against the list it used; a list
    // rebuilt since (it is not, between steps) would not match and is not reported.
    let row = |k: u32| order.get(k as usize).map(|&r| r as usize);
    let (particle, partner) = match deepest.contact {
        OverlapContact::Pair(k) if results.pairs.len() == list.pairs.len() => {
            let pair = list.pairs.get(k)?;
            let (a, b) = (row(pair.first)?, row(pair.second)?);
            (a.min(b), OverlapPartner::Particle(a.max(b)))
        }
        OverlapContact::Wall(k) if results.walls.len() == list.wall_pairs.len() => {
            let pair = list.wall_pairs.get(k)?;
            (row(pair.particle)?, OverlapPartner::Wall(pair.wall as usize))
        }
        _ => return None,
    };
    Some(Failure::Overlap {
        particle,
        partner,
        overlap: deepest.overlap,
        over_width,
        width,
        limit,
    })
}

/// The cell of largest Courant number (the first of equal ones) when it is above `limit`.
fn courant(gas: &GasFields, time_step: f64, limit: f64) -> Option<Failure> {
    let grid = &gas.grid;
    let h = grid.spacing;
    let [nx, ny, nz] = grid.dims;
    let [cx, cy, cz] = (time_step / h).to_array();
    // Row by row, the faces of cell (i, j, k) at fixed offsets from the row's first ones.
    let (mut cell, mut number) = (0, f64::NEG_INFINITY);
    for k in 0..nz {
        for j in 0..ny {
            let (x, y, z) = (gas.x_face(0, j, k), gas.y_face(0, j, k), gas.z_face(0, j, k));
            let row = grid.flat(0, j, k);
            for i in 0..nx {
                let c = cx * gas.u[x + i].abs().max(gas.u[x + i + 1].abs())
                    + cy * gas.v[y + i].abs().max(gas.v[y + i + nx].abs())
                    + cz * gas.w[z + i].abs().max(gas.w[z + i + nx * ny].abs());
                if c > number {
                    (cell, number) = (row + i, c);
                }
            }
        }
    }
    (number > limit).then(|| {
        let at @ [i, j, k] = grid.coords(cell);
        // Per axis, the face velocity of larger magnitude of the cell's two faces normal to it.
        let larger = |a: f64, b: f64| if b.abs() > a.abs() { b } else { a };
        let velocity = DVec3::new(
            larger(gas.u[gas.x_face(i, j, k)], gas.u[gas.x_face(i + 1, j, k)]),
            larger(gas.v[gas.y_face(i, j, k)], gas.v[gas.y_face(i, j + 1, k)]),
            larger(gas.w[gas.z_face(i, j, k)], gas.w[gas.z_face(i, j, k + 1)]),
        );
        Failure::Courant {
            cell,
            at,
            velocity,
            courant: number,
            time_step,
            spacing: h,
            limit,
        }
    })
}

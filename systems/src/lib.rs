//! The spheroflow model: the components, resources and systems of one CFD-DEM step for
//! spherocylinders (Mema et al. 2019). Each file holds one idea; the physics each implements is
//! in `shared/SPEC.md`, cited beside the code.

pub mod boundary_half_cells;
pub mod components;
pub mod conservative_convection;
pub mod contact;
pub mod contact_law;
pub mod convection;
pub mod diagnostics;
pub mod domain;
pub mod drag_closure;
pub mod elliptic;
mod face_stencil;
pub mod fitted_range;
pub mod fluid_grid;
pub mod free_rotor;
pub mod gas_fields;
pub mod hydrodynamics;
pub mod integrate;
pub mod interpolation;
pub mod lanes;
pub mod lift;
pub mod lift_torque_closure;
#[cfg(test)]
mod manufactured;
pub mod multigrid;
pub mod neighbours;
pub mod particle_arrays;
pub mod pitching_torque;
pub mod pressure_poisson;
pub mod rotational_torque;
pub mod schedule;
pub mod segment;
pub mod serial_time;
pub mod shape;
pub mod time;
pub mod turbulence;
pub mod vans;
pub mod viscous_stress;
pub mod void_fraction;
pub mod wall_function;

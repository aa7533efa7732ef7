//! The spheroflow model: the components, resources and systems of one CFD-DEM step for
//! spherocylinders (Mema et al. 2019). Each file holds one idea; the physics each implements is
//! in `shared/SPEC.md`, cited beside the code.

#[macro_use]
mod force_models;

pub mod boundary_half_cells;
pub mod components;
pub mod conservative_convection;
pub mod contact;
pub mod contact_law;
pub mod convection;
pub mod decomposed_bed;
pub mod decomposition;
pub mod diagnostics;
pub mod domain;
mod drag;
pub mod drag_closure;
pub mod elliptic;
pub mod exact_sum;
pub mod exchange_sums;
mod face_stencil;
pub mod face_void_fractions;
pub mod fitted_range;
pub mod fluid_grid;
pub mod force_model;
pub mod free_rotor;
pub mod gas_fields;
pub mod gas_settings;
pub mod grouping;
pub mod hydrodynamics;
pub mod integrate;
pub mod interpolation;
pub mod k_epsilon;
pub mod lanes;
pub mod lift_torque_closure;
#[cfg(test)]
mod manufactured;
pub mod multigrid;
pub mod neighbours;
pub mod particle_arrays;
pub mod pressure_poisson;
pub mod process_group;
pub mod schedule;
pub mod scratch;
pub mod segment;
pub mod serial_time;
pub mod shape;
pub mod stability;
pub mod time;
pub mod turbulence;
pub mod turbulence_fields;
pub mod vans;
pub mod viscous_stress;
pub mod void_fraction;
pub mod wall_function;

force_models! {
    /// The drag and pressure-gradient force (SPEC §5: Hölzer & Sommerfeld with the Di Felice
    /// voidage correction), always on: its Reynolds convention and lengthwise sphericity.
    always drag: drag_closure::DragOptions,
    /// Lift (SPEC §5, Eqs. 13–14): `Some((closure: Zastawny(())))` or `Sanjeevi(())` with the
    /// paper's coefficients, or a fit's own; `voidage_factor: true` multiplies it by the Di
    /// Felice factor `ε_f^(2−χ)` (off: the paper's choice).
    lift in lift: LiftModel,
    /// Hydrodynamic pitching torque (SPEC §5, Eqs. 17–18): `Some((closure: Zastawny(())))` or
    /// `Sanjeevi(())`, or a fit's own coefficients.
    pitching_torque in pitching_torque: TorqueModel,
    /// Rotational (spin) drag torque `T_R = −(ρ_f/2) (d_v/2)⁵ C_R(Re_R) |Ω| Ω`:
    /// `Some((closure: Stokes))` or `Some((closure: PowerLaw((r: [r1, r2, r3, r4]))))`.
    rotational_torque in rotational_torque: RotationalTorqueModel,
    /// Rotational (Magnus) lift `F_M = (π/8) ρ_f d_v² |v'| C_LR (Ω × v_r)/|Ω|`:
    /// `Some((closure: OesterleBuiDinh))` or `Some((closure: RubinowKeller))`.
    magnus_lift in magnus_lift: MagnusLiftModel,
}

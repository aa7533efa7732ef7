//! What a force model is: a parameter struct that a scenario names under `gas.forces`, its
//! check, and how it puts its systems into the step (ARCHITECTURE: force models are systems
//! plugged into the step). Every model is listed once, in the crate's `force_models` module.
//!
//! A model's systems run in the `Hydrodynamics` phase on coupling steps, after the drag, which
//! starts the phase afresh (it writes drag and pressure and resets lift, torque and the
//! exchange); the others add to what it wrote, in the order the registry lists them.
//!
//! In a bed split over processes a system evaluates only the particles this process owns: it
//! takes [`CoupledParticles`](crate::hydrodynamics::CoupledParticles) and skips the rows its
//! `couples` refuses (a table's rows start where
//! [`with_first_rows`](crate::hydrodynamics::with_first_rows) says), and it hands its reaction on
//! the gas, each particle's centre and force, to
//! [`add_explicit_reaction`](crate::hydrodynamics::add_explicit_reaction), which sums it exactly
//! over the particles and the processes. The lift and torque models show both.

use crate::fitted_range::FittedRange;
use crate::schedule::StepBuilder;
use bevy_ecs::prelude::*;

/// A value a model refuses, before the run.
#[derive(Clone, Debug, PartialEq)]
pub struct Refusal {
    /// The field below the model's key (`closure coefficient 3`), empty for the model itself.
    pub field: String,
    /// The value as given.
    pub value: String,
    /// Why, with the limit.
    pub reason: String,
}

impl Refusal {
    /// Refuse `value` of `field` for `reason`.
    pub fn new(field: impl Into<String>, value: impl std::fmt::Display, reason: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// Refuse every coefficient of `coefficients` that is not a finite number, as
/// `{field} coefficient k` (counted from 1).
pub fn finite_coefficients(field: &str, coefficients: &[f64]) -> Vec<Refusal> {
    coefficients
        .iter()
        .enumerate()
        .filter(|(_, c)| !c.is_finite())
        .map(|(k, c)| Refusal::new(format!("{field} coefficient {}", k + 1), c, "must be a finite number"))
        .collect()
}

/// One coefficient of a model's law over the Reynolds number and the incidence, with the
/// published coefficients of one fit: a column of `spheroflow closures` and its figure.
#[derive(Clone, Copy, Debug)]
pub struct ClosureColumn {
    /// The column's name in the table and its figure's file (`cl_zastawny`).
    pub name: &'static str,
    /// The quantity, as the figure's axis names it (`lift coefficient C_L`).
    pub quantity: &'static str,
    /// The fit: its publication and the Reynolds numbers of its data.
    pub fit: FittedRange,
    /// The coefficient at the Reynolds number `re` and the incidence `alpha` (rad).
    pub coefficient: fn(f64, f64) -> f64,
}

/// A hydrodynamic force model: its parameters are the struct that implements it.
pub trait ForceModel {
    /// The law and its source, in one line, as `check` prints it.
    fn describe(&self) -> String;

    /// The parameters it refuses, each with its limit; none when every value is acceptable.
    fn check(&self) -> Vec<Refusal>;

    /// Put its resources into the world and its systems into the step.
    fn install(&self, world: &mut World, step: &mut StepBuilder);

    /// The Reynolds numbers its fit was made for, where it is a fit: `check` says whether the
    /// inflow lies inside them.
    fn fitted_range(&self) -> Option<FittedRange> {
        None
    }

    /// The coefficients of its law over `(Re, α)` with their published coefficients, one
    /// [`ClosureColumn`] per fit, for `spheroflow closures`; none for a law that is not a
    /// function of those two (the drag's own columns depend on the shape and the voidage too).
    fn closure_columns() -> Vec<ClosureColumn>
    where
        Self: Sized,
    {
        Vec::new()
    }
}

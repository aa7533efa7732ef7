//! The checks a validation case can make, each against a reference with its source, and what a
//! check found.

use super::finished_run::FinishedRun;
use super::minimum_fluidisation::MinimumFluidisation;
use super::occupancy_profile::Occupancy;
use super::outcome::CheckOutcome;
use super::pressure_drop::{BubblingPeriod, MeanPressureDrop};
use super::same_statistics::SameStatistics;
use super::terminal_velocity::{Broadside, TerminalVelocity};
use anyhow::Result;
use serde::Deserialize;

/// One check of a case file.
#[derive(Debug, Deserialize)]
pub enum Check {
    /// A rod's terminal slip against the drag closure's force balance.
    TerminalVelocity(TerminalVelocity),
    /// A rod turned broadside by the pitching torque, swinging about it as the fit predicts.
    Broadside(Broadside),
    /// The time-mean pressure drop of a fluidised bed against its buoyant weight per area.
    MeanPressureDrop(MeanPressureDrop),
    /// The dominant period of the pressure drop against a reference period.
    BubblingPeriod(BubblingPeriod),
    /// `U_mf` from a sweep of runs at stepped inflow velocities.
    MinimumFluidisation(MinimumFluidisation),
    /// The occupancy profile's dip at the bottom and dilute top (Fig. 5), with the bed height.
    Occupancy(Occupancy),
    /// Two runs whose block-mean statistics agree within their scatter.
    SameStatistics(SameStatistics),
}

impl Check {
    /// The runs the check reads.
    pub fn runs(&self) -> Vec<&str> {
        match self {
            Self::TerminalVelocity(c) => vec![&c.run],
            Self::Broadside(c) => vec![&c.run],
            Self::MeanPressureDrop(c) => vec![&c.run],
            Self::BubblingPeriod(c) => vec![&c.run],
            Self::MinimumFluidisation(c) => c.runs.iter().map(String::as_str).collect(),
            Self::SameStatistics(c) => c.runs.iter().map(String::as_str).collect(),
            Self::Occupancy(c) => vec![&c.run],
        }
    }

    /// Refuse settings no run could satisfy meaningfully (a tolerance ≤ 0, an empty window), with
    /// the value and its limit.
    pub fn check_settings(&self) -> Result<(), String> {
        match self {
            Self::TerminalVelocity(c) => positive("TerminalVelocity.tolerance", c.tolerance),
            Self::Broadside(c) => {
                positive("Broadside.tolerance", c.tolerance).and(positive("Broadside.centre_tolerance_deg", c.centre_tolerance_deg))
            }
            Self::MeanPressureDrop(c) => {
                positive("MeanPressureDrop.tolerance", c.tolerance).and(positive("MeanPressureDrop.block", c.block))
            }
            Self::BubblingPeriod(c) => {
                positive("BubblingPeriod.tolerance", c.tolerance).and(positive("BubblingPeriod.reference", c.reference))
            }
            Self::MinimumFluidisation(c) => positive("MinimumFluidisation.tolerance", c.tolerance)
                .and(positive("MinimumFluidisation.reference", c.reference))
                .and(if c.runs.len() < 3 {
                    Err(format!(
                        "MinimumFluidisation.runs lists {} runs: a sweep needs at least 3",
                        c.runs.len()
                    ))
                } else {
                    Ok(())
                }),
            Self::Occupancy(c) => positive("Occupancy.dip_below", c.dip_below)
                .and(positive("Occupancy.dilute_above", c.dilute_above))
                .and(positive("Occupancy.dilute_limit", c.dilute_limit)),
            Self::SameStatistics(c) => positive("SameStatistics.sigmas", c.sigmas)
                .and(positive("SameStatistics.block", c.block))
                .and(if c.runs.len() == 2 {
                    Ok(())
                } else {
                    Err(format!("SameStatistics.runs lists {} runs: it compares two", c.runs.len()))
                }),
        }
    }

    /// Evaluate the check on its finished runs (`runs`: those [`Self::runs`] names, in order).
    pub fn evaluate(&self, runs: &[&FinishedRun]) -> Result<CheckOutcome> {
        match self {
            Self::TerminalVelocity(c) => c.evaluate(runs[0]),
            Self::Broadside(c) => c.evaluate(runs[0]),
            Self::MeanPressureDrop(c) => c.evaluate(runs[0]),
            Self::BubblingPeriod(c) => c.evaluate(runs[0]),
            Self::MinimumFluidisation(c) => c.evaluate(runs),
            Self::SameStatistics(c) => c.evaluate(runs),
            Self::Occupancy(c) => c.evaluate(runs[0]),
        }
    }
}

fn positive(field: &str, value: f64) -> Result<(), String> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(format!("{field} = {value}: must be a finite number > 0"))
    }
}

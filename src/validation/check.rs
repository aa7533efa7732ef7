//! The checks a validation case can make, each against a reference with its source, and what a
//! check found.

use super::finished_run::FinishedRun;
use super::outcome::CheckOutcome;
use super::pressure_drop::{BubblingPeriod, MeanPressureDrop};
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
}

impl Check {
    /// The run the check reads.
    pub fn run(&self) -> &str {
        match self {
            Self::TerminalVelocity(c) => &c.run,
            Self::Broadside(c) => &c.run,
            Self::MeanPressureDrop(c) => &c.run,
            Self::BubblingPeriod(c) => &c.run,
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
        }
    }

    /// Evaluate the check on its finished run.
    pub fn evaluate(&self, run: &FinishedRun) -> Result<CheckOutcome> {
        match self {
            Self::TerminalVelocity(c) => c.evaluate(run),
            Self::Broadside(c) => c.evaluate(run),
            Self::MeanPressureDrop(c) => c.evaluate(run),
            Self::BubblingPeriod(c) => c.evaluate(run),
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

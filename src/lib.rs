//! spheroflow: CFD-DEM of spherocylinders in gas-fluidised beds. This crate is the application
//! around the model in `spheroflow-systems`, in folders by role: `input` (scenario files to a
//! checked plan, key paths), `run` (the plan to a world and a step schedule, the run loop,
//! checkpoints and resuming), `output` (VTK, the log, samples, figures), `analysis` (the paper's
//! analyses of the samples), `validation` (the long cases against their references) and
//! `commands` (what the subcommands of the command line do).

pub mod analysis;
pub mod commands;
pub mod input;
pub mod output;
pub mod run;
pub mod validation;

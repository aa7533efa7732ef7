//! spheroflow: CFD-DEM of spherocylinders in gas-fluidised beds. This crate is the application
//! around the model in `spheroflow-systems`: scenario files to a world and a step schedule, the
//! run loop, outputs and checkpoints, and the command line.

pub mod analysis;
pub mod analyze;
pub mod atomic;
pub mod bench;
pub mod check;
pub mod checkpoint;
pub mod closure_plot;
pub mod closures;
pub mod error;
pub mod insertion;
pub mod key_path;
pub mod key_settings;
pub mod moved_keys;
pub mod parse;
pub mod plot;
pub mod render;
pub mod resume;
pub mod run;
pub mod run_folder;
pub mod run_log;
pub mod run_outputs;
pub mod sample;
pub mod sample_file;
pub mod scenario;
pub mod segment_overlap;
pub mod simulation;
pub mod stability;
pub mod study;
pub mod validate;
pub mod validation;
pub mod vtk;
pub mod vtk_encoding;
pub mod vtk_read;
pub mod warm_start;

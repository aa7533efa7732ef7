//! What a run and the analyses write: VTK frames and their encodings, the log, samples, PNG
//! figures and renders of the bed, all written atomically.

pub mod atomic;
pub mod closure_plot;
pub mod closure_table;
pub mod plot;
pub mod render;
pub mod run_log;
pub mod sample;
pub mod sample_file;
pub mod vtk;
pub mod vtk_encoding;
pub mod vtk_read;

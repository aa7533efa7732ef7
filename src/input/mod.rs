//! Scenario files to a checked plan: the scenario's structure, reading RON with errors that name
//! the place, the checks of every value against its limit, key paths for `--set` and studies,
//! and the keys that moved.

pub mod error;
pub mod key_path;
pub mod key_settings;
pub mod moved_keys;
pub mod parse;
pub mod scenario;
pub mod segment_overlap;
pub mod validate;

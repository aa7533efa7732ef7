//! What the subcommands do, one file each (`run`, `check`'s report, `bench`, `closures`,
//! `analyze`, `study`, `validate`), and what they share (`options`); `render` is
//! [`crate::output::render`].

pub mod analyze;
pub mod bench;
pub mod check;
pub mod closures;
pub mod options;
pub mod run;
pub mod study;
pub mod validate;

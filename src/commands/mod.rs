//! What the subcommands do, one file each (`run`, `check`'s report, `bench`, `closures`,
//! `analyze`, `study` with its `study_collect` and `slurm`, `validate`), and what they share (`options`); `render` is
//! [`crate::output::render`].

pub mod analyze;
pub mod bench;
pub mod check;
pub mod closures;
pub mod options;
pub mod run;
pub mod slurm;
pub mod study;
pub mod study_collect;
pub mod validate;

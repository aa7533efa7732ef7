//! Errors a user can meet: unreadable or malformed files, unphysical values, failed runs.

use std::fmt;
use std::path::PathBuf;

/// One refused value: where it is, what it is, and the limit it breaks.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// Dotted path of the field in the scenario (`particles.density`).
    pub field: String,
    /// The value as given.
    pub value: String,
    /// Why it is refused, with the limit.
    pub reason: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {}: {}", self.field, self.value, self.reason)
    }
}

/// Why a scenario (or another RON input, such as a coefficient fit) cannot be read or run.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read {}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file is not a valid scenario (syntax, type, unknown or missing field).
    #[error("{}:{line}:{column}: {message}{}", file.display(), field.as_ref().map(|f| format!(" (in field `{f}`)")).unwrap_or_default())]
    Syntax {
        /// The file.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message.
        message: String,
        /// The field the error sits in, where it can be told.
        field: Option<String>,
    },
    /// Values outside their physical or numerical limits.
    #[error("{}: refused before the run:\n{}", file.display(), problems.iter().map(|p| format!("  - {p}")).collect::<Vec<_>>().join("\n"))]
    Invalid {
        /// The file.
        file: PathBuf,
        /// Every refused value.
        problems: Vec<Problem>,
    },
}

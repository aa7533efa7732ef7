//! Reading RON files (scenarios, coefficient fits): text to a value, with errors that name file,
//! line, column and field (the innermost field on the path of the part being read, from
//! [`crate::input::key_path`]).

use crate::input::error::ScenarioError;
use crate::input::key_path::parse_with_path;
use crate::input::moved_keys::moved_gas_field;
use crate::input::scenario::Scenario;
use serde::de::DeserializeOwned;
use std::path::Path;

/// How a scenario file starts, said when the file is empty.
const SCENARIO_START: &str = "a scenario starts with `Scenario(`";

/// Read and parse the scenario at `path` (no validation of values yet).
pub fn read_scenario(path: &Path) -> Result<Scenario, ScenarioError> {
    read_ron(path, SCENARIO_START)
}

/// Parse scenario text; `path` is only used in messages.
pub fn parse_scenario(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
    parse_ron(text, path, SCENARIO_START)
}

/// Read the RON file at `path` as a `T`; `start` says what the file should look like, for the
/// message about an empty one.
pub fn read_ron<T: DeserializeOwned>(path: &Path, start: &str) -> Result<T, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    parse_ron(&text, path, start)
}

/// Parse RON text as a `T`; `path` is only used in messages, `start` as in [`read_ron`].
pub fn parse_ron<T: DeserializeOwned>(text: &str, path: &Path, start: &str) -> Result<T, ScenarioError> {
    if text.trim().is_empty() {
        return Err(ScenarioError::Syntax {
            file: path.to_path_buf(),
            line: 1,
            column: 1,
            message: format!("the file is empty; {start}"),
            field: None,
        });
    }
    parse_with_path(text).map_err(|failure| {
        let (e, at) = (failure.error, failure.at);
        let (line, column) = (e.span.start.line, e.span.start.col);
        let in_field = at.as_ref().and_then(|p| p.last_field()).map(str::to_string);
        let offset = offset_of(text, line, column);
        let open = unclosed_brackets(text);
        // Errors about a field name already name it; for the others, say which field the
        // position sits in.
        let names_field = matches!(
            e.code,
            ron::Error::NoSuchStructField { .. } | ron::Error::MissingStructField { .. } | ron::Error::DuplicateStructField { .. }
        );
        let decimal_for_integer = matches!(e.code, ron::Error::ExpectedComma) && text[offset..].starts_with('.');
        let (message, field) = if open > 0 {
            (
                format!("the file ends with {open} bracket(s) still open ({}): is it truncated?", e.code),
                None,
            )
        } else if decimal_for_integer {
            ("expected a whole number, found a decimal point".to_string(), in_field)
        } else if let Some(moved) = moved_field(&e.code) {
            (format!("{}: {moved}", e.code), None)
        } else {
            (e.code.to_string(), if names_field { None } else { in_field })
        };
        ScenarioError::Syntax {
            file: path.to_path_buf(),
            line,
            column,
            message,
            field,
        }
    })
}

/// Where a field of the gas that the text names, and that no longer exists there, has moved.
fn moved_field(code: &ron::Error) -> Option<String> {
    match code {
        ron::Error::NoSuchStructField {
            found, outer: Some(outer), ..
        } if outer == "GasSpec" => moved_gas_field(found),
        _ => None,
    }
}

/// Brackets `(`, `[`, `{` left open at the end of the text, outside strings and comments.
fn unclosed_brackets(text: &str) -> usize {
    let bytes = text.as_bytes();
    let (mut depth, mut k) = (0i64, 0);
    while k < bytes.len() {
        match bytes[k] {
            b'"' => {
                k += 1;
                while k < bytes.len() && bytes[k] != b'"' {
                    k += if bytes[k] == b'\\' { 2 } else { 1 };
                }
            }
            b'/' if bytes.get(k + 1) == Some(&b'/') => {
                while k < bytes.len() && bytes[k] != b'\n' {
                    k += 1;
                }
            }
            b'/' if bytes.get(k + 1) == Some(&b'*') => {
                k += 2;
                while k + 1 < bytes.len() && !(bytes[k] == b'*' && bytes[k + 1] == b'/') {
                    k += 1;
                }
                k += 1;
            }
            b'(' | b'[' | b'{' => depth += 1,
            b')' | b']' | b'}' => depth -= 1,
            _ => {}
        }
        k += 1;
    }
    depth.max(0) as usize
}

/// Byte offset of a 1-based line and column (clamped to the text).
fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let line_start: usize = text.split_inclusive('\n').take(line.saturating_sub(1)).map(str::len).sum();
    let in_line = text[line_start.min(text.len())..]
        .lines()
        .next()
        .map_or(0, |l| l.char_indices().nth(column.saturating_sub(1)).map_or(l.len(), |(i, _)| i));
    (line_start + in_line).min(text.len())
}

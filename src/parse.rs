//! Reading a scenario file: RON to [`Scenario`], with errors that name file, line, column and field.

use crate::error::ScenarioError;
use crate::scenario::Scenario;
use std::path::Path;

/// Read and parse the scenario at `path` (no validation of values yet).
pub fn read_scenario(path: &Path) -> Result<Scenario, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    parse_scenario(&text, path)
}

/// Parse scenario text; `path` is only used in messages.
pub fn parse_scenario(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
    ron::from_str(text).map_err(|e| {
        let (line, column) = (e.span.start.line, e.span.start.col);
        ScenarioError::Syntax {
            file: path.to_path_buf(),
            line,
            column,
            message: e.code.to_string(),
            field: enclosing_field(text, line, column),
        }
    })
}

/// The name of the innermost `name: value` field that contains the given position, found by
/// scanning back for the nearest `identifier:` at the same nesting depth or above.
fn enclosing_field(text: &str, line: usize, column: usize) -> Option<String> {
    let offset: usize = text.split_inclusive('\n').take(line.saturating_sub(1)).map(str::len).sum::<usize>()
        + text
            .lines()
            .nth(line.saturating_sub(1))
            .map_or(0, |l| l.char_indices().nth(column.saturating_sub(1)).map_or(l.len(), |(i, _)| i));
    let before = text.get(..offset.min(text.len()))?;
    let bytes = before.as_bytes();
    let mut depth = 0i32;
    let mut k = bytes.len();
    while k > 0 {
        k -= 1;
        match bytes[k] {
            b')' | b']' | b'}' => depth += 1,
            b'(' | b'[' | b'{' => depth -= 1,
            b':' if depth <= 0 => {
                let name: String = before[..k]
                    .trim_end()
                    .chars()
                    .rev()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect::<Vec<_>>()
                    .into_iter()
                    .rev()
                    .collect();
                if !name.is_empty() {
                    return Some(name);
                }
            }
            _ => {}
        }
    }
    None
}

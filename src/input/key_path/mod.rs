//! Keys of a scenario by their path through its structure: `gas.forces.drag.reynolds`,
//! `particles.creation.particles[3].position`. One typed model of a key, serde-driven, serves
//! `--set` and a study's cases ([`set`]), the `--resume` check ([`differences`]) and the field a
//! syntax error sits in ([`parse_with_path`]).
//!
//! A key is walked through the value's own `Serialize` and `Deserialize`: the fields of a struct
//! are the names serde gives it, `Some(...)`, newtype structs and newtype variants are looked
//! through, and `[n]` is the element of a list or tuple. The value at the key is read with ron
//! into the type the field has, so a value that does not fit is refused by that type.

mod leaves;
mod walk;

use serde::Serialize;
use serde::de::DeserializeOwned;
use std::fmt;
use std::str::FromStr;
use walk::{At, Walk};

/// One part of a key path.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Step {
    /// A field of a struct, or an entry of a map with text keys.
    Field(String),
    /// An element of a list or tuple, from 0.
    Index(usize),
}

impl fmt::Display for Step {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Step::Field(name) => f.write_str(name),
            Step::Index(index) => write!(f, "[{index}]"),
        }
    }
}

/// A path from the top of a value to one part of it: fields joined by `.`, elements as `[n]`.
#[derive(Clone, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
pub struct KeyPath(
    /// The steps, from the top.
    pub Vec<Step>,
);

impl KeyPath {
    /// The name of the last field on the path (the innermost named field), if any.
    pub fn last_field(&self) -> Option<&str> {
        self.0.iter().rev().find_map(|step| match step {
            Step::Field(name) => Some(name.as_str()),
            Step::Index(_) => None,
        })
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, step) in self.0.iter().enumerate() {
            if k > 0 && matches!(step, Step::Field(_)) {
                f.write_str(".")?;
            }
            write!(f, "{step}")?;
        }
        Ok(())
    }
}

impl FromStr for KeyPath {
    type Err = KeyPathError;

    /// `name(.name | [n])*`, where a name is letters, digits and `_`.
    fn from_str(text: &str) -> Result<Self, KeyPathError> {
        let bad = || KeyPathError::BadKey(text.to_string());
        let mut steps = Vec::new();
        for part in text.split('.') {
            let (name, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
            if name.is_empty() || !name.chars().all(|c| c.is_alphanumeric() || c == '_') {
                return Err(bad());
            }
            steps.push(Step::Field(name.to_string()));
            while !rest.is_empty() {
                let (index, after) = rest.strip_prefix('[').and_then(|r| r.split_once(']')).ok_or_else(bad)?;
                steps.push(Step::Index(index.parse().map_err(|_| bad())?));
                rest = after;
            }
        }
        Ok(Self(steps))
    }
}

/// Why a key could not be set.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum KeyPathError {
    /// The key is not names joined by `.` with `[n]` elements.
    #[error(
        "`{0}` is not a key path: it must be field names joined by `.`, a list element as `[n]` (e.g. `gas.forces.drag.reynolds`, `particles.creation.particles[3].position`)"
    )]
    BadKey(String),
    /// A part of the key names no field of its struct or entry of its map.
    #[error("{} has no field `{field}` (its fields: {})", describe(parent), if fields.is_empty() { "none".to_string() } else { fields.join(", ") })]
    NoField {
        /// Where the struct is (empty for the top level).
        parent: KeyPath,
        /// The missing field.
        field: String,
        /// The fields it has.
        fields: Vec<String>,
    },
    /// The key goes through a value that is `None`.
    #[error("`{parent}` is `None`, so it has no `{below}` to set: set `{parent}` itself (e.g. to `Some(...)`)")]
    ThroughNone {
        /// Where the `None` is.
        parent: KeyPath,
        /// The step below it.
        below: Step,
    },
    /// The key goes into a value that has no parts of that kind.
    #[error("`{parent}` is {what}, which has no `{below}` to set")]
    NothingInside {
        /// Where the value is.
        parent: KeyPath,
        /// What it is (`a number`, `a list`, ...).
        what: &'static str,
        /// The step below it.
        below: Step,
    },
    /// An element past the end of a list.
    #[error("`{parent}` has {len} element(s), so it has no `[{index}]`")]
    NoElement {
        /// Where the list is.
        parent: KeyPath,
        /// The element asked for.
        index: usize,
        /// How many there are.
        len: usize,
    },
    /// The new value cannot be read as the type of the field.
    #[error("`{value}` does not fit there: {reason}")]
    DoesNotFit {
        /// The value as given.
        value: String,
        /// The reader's reason, with the position in the value.
        reason: String,
    },
    /// The new value is followed by more text.
    #[error("`{value}` is not one RON value: {reason}")]
    NotOneValue {
        /// The value as given.
        value: String,
        /// The reader's reason, with the position in the value.
        reason: String,
    },
    /// The walk never came to the key (an element past the end of a tuple).
    #[error("`{0}` names nothing there is")]
    NotReached(KeyPath),
    /// The value could not be written out and read back.
    #[error("the value cannot be written out to set a key in it: {0}")]
    Unwritable(String),
}

fn describe(parent: &KeyPath) -> String {
    if parent.0.is_empty() {
        "the top level".to_string()
    } else {
        format!("`{parent}`")
    }
}

/// `value` with the part at `key` read from the RON text `text`, as the type that part has;
/// every other part is kept as it is.
pub fn set<T: Serialize + DeserializeOwned>(value: &T, key: &KeyPath, text: &str) -> Result<T, KeyPathError> {
    let unwritable = |e: &dyn fmt::Display| KeyPathError::Unwritable(e.to_string());
    let written = ron::to_string(value).map_err(|e| unwritable(&e))?;
    let walk = Walk::setting(key.0.clone(), text.trim());
    let mut deserializer = ron::Deserializer::from_str(&written).map_err(|e| unwritable(&e))?;
    let result = T::deserialize(At::new(&mut deserializer, &walk));
    if let Some(refusal) = walk.refusal() {
        return Err(refusal);
    }
    let changed = result.map_err(|e| unwritable(&e))?;
    if !walk.reached() {
        return Err(KeyPathError::NotReached(key.clone()));
    }
    Ok(changed)
}

/// Why a RON text could not be read: ron's error, and the path of the part being read when it
/// arose (`None` at the top level, or before or after the value).
#[derive(Debug)]
pub struct ReadFailure {
    /// The error, with its position in the text.
    pub error: ron::error::SpannedError,
    /// Where in the value it arose.
    pub at: Option<KeyPath>,
}

/// Read the RON `text` as a `T`, or say why not and in which part.
pub fn parse_with_path<T: DeserializeOwned>(text: &str) -> Result<T, Box<ReadFailure>> {
    let failure = |error, at| Box::new(ReadFailure { error, at });
    let mut deserializer = ron::Deserializer::from_str(text).map_err(|e| failure(e, None))?;
    let walk = Walk::tracking();
    let value = T::deserialize(At::new(&mut deserializer, &walk))
        .map_err(|e| failure(deserializer.span_error(e), walk.path_at_error().map(KeyPath)))?;
    deserializer.end().map_err(|e| failure(deserializer.span_error(e), None))?;
    Ok(value)
}

/// The keys at which `a` and `b` differ, in `a`'s order, then those only `b` has: where a part
/// differs (another enum variant, `None` against `Some`, a list of another length), the parts
/// below it are not listed again. Empty when they serialise alike, or when either cannot be
/// written out.
pub fn differences<T: Serialize>(a: &T, b: &T) -> Vec<KeyPath> {
    let (Ok(a), Ok(b)) = (leaves::leaves(a), leaves::leaves(b)) else {
        return Vec::new();
    };
    let in_b: std::collections::BTreeMap<&Vec<Step>, &String> = b.iter().map(|(path, text)| (path, text)).collect();
    let in_a: std::collections::BTreeSet<&Vec<Step>> = a.iter().map(|(path, _)| path).collect();
    let mut differing: Vec<Vec<Step>> = a
        .iter()
        .filter(|(path, text)| in_b.get(path) != Some(&text))
        .map(|(path, _)| path.clone())
        .collect();
    differing.extend(b.iter().filter(|(path, _)| !in_a.contains(path)).map(|(path, _)| path.clone()));
    // Each path is one leaf entry (`leaves` joins the parts at one path), so no key repeats.
    differing
        .iter()
        .filter(|path| !differing.iter().any(|other| other.len() < path.len() && path.starts_with(other)))
        .map(|path| KeyPath(path.clone()))
        .collect()
}

#[cfg(test)]
mod tests;

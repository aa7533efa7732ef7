//! Scenario keys set by their dotted path (`gas.forces.lift`, `gas.forces.drag.reynolds`, `time_step`) to RON
//! text: the cases of a study, and `--set KEY=VALUE` of `spheroflow run` and `bench`.
//!
//! Each key is walked through the scenario's own structure ([`crate::input::key_path`]), so a default the
//! file leaves out can be set too, a list element is addressed as `[n]`, and a key the scenario
//! does not have is refused by name with the fields there are.

use crate::input::key_path::{KeyPath, KeyPathError, set};
use crate::input::moved_keys::moved_gas_field;
use crate::input::scenario::Scenario;
use serde::de::{MapAccess, Visitor};
use serde::{Deserialize, Deserializer};
use std::fmt;

/// Keys to set, in order: `{"gas.forces.lift": "Some((closure: Zastawny(())))", ...}` in a study file; a key given
/// twice is refused.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct KeySettings(
    /// `(key path, RON text)` pairs.
    pub Vec<(String, String)>,
);

impl KeySettings {
    /// Keys from `KEY=VALUE` arguments (the value is RON text and may itself hold `=`); a key given
    /// twice or an argument without `=` is refused.
    pub fn from_arguments(arguments: &[String]) -> Result<Self, KeyError> {
        let mut keys: Vec<(String, String)> = Vec::new();
        for argument in arguments {
            let Some((key, value)) = argument.split_once('=') else {
                return Err(KeyError {
                    key: argument.clone(),
                    message: "expected KEY=VALUE, e.g. gas.forces.lift=Some((closure: Zastawny(())))".into(),
                });
            };
            let key = key.trim().to_string();
            if keys.iter().any(|(k, _)| *k == key) {
                return Err(KeyError {
                    key,
                    message: "is set twice".into(),
                });
            }
            keys.push((key, value.trim().to_string()));
        }
        Ok(Self(keys))
    }
}

impl<'de> Deserialize<'de> for KeySettings {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Keys;
        impl<'de> Visitor<'de> for Keys {
            type Value = KeySettings;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a map from key paths to RON text, e.g. {\"gas.forces.lift\": \"Some((closure: Zastawny(())))\"}")
            }
            fn visit_map<M: MapAccess<'de>>(self, mut map: M) -> Result<KeySettings, M::Error> {
                let mut keys = Vec::new();
                while let Some((key, value)) = map.next_entry::<String, String>()? {
                    if keys.iter().any(|(k, _)| *k == key) {
                        return Err(serde::de::Error::custom(format!("key `{key}` is set twice")));
                    }
                    keys.push((key, value));
                }
                Ok(KeySettings(keys))
            }
        }
        deserializer.deserialize_map(Keys)
    }
}

/// A key that could not be set, and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("key `{key}`: {message}")]
pub struct KeyError {
    /// The key path as given.
    pub key: String,
    /// Why.
    pub message: String,
}

/// A scenario written out with every default filled in, as a run writes its `scenario.ron`.
pub fn resolved_text(scenario: &Scenario) -> Result<String, ron::Error> {
    ron::ser::to_string_pretty(scenario, ron::ser::PrettyConfig::default())
}

/// Why a key could not be set, with where it has moved if it names a field that moved.
fn with_moved_key(error: KeyPathError) -> String {
    match &error {
        KeyPathError::NoField { parent, field, .. } if parent.to_string() == "gas" => match moved_gas_field(field) {
            Some(moved) => format!("{error}; {moved}"),
            None => error.to_string(),
        },
        _ => error.to_string(),
    }
}

/// `scenario` with every key of `keys` set, in order. The values' limits are not checked here:
/// the result goes through [`crate::input::validate`] like any scenario.
pub fn set_keys(scenario: &Scenario, keys: &KeySettings) -> Result<Scenario, KeyError> {
    let mut scenario = scenario.clone();
    for (key, value) in &keys.0 {
        let error = |message: String| KeyError { key: key.clone(), message };
        let path: KeyPath = key.parse().map_err(|e| error(with_moved_key(e)))?;
        scenario = set(&scenario, &path, value).map_err(|e| error(with_moved_key(e)))?;
    }
    Ok(scenario)
}

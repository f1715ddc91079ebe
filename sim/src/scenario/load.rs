//! Reading a scenario: TOML text -> `--set` overrides -> finiteness check -> typed `Scenario`
//! (errors name the file and the dotted key) -> range checks.

use std::path::{Path, PathBuf};

use toml::{Table, Value};

use super::{Scenario, builtin, shape, validate};
use crate::check::Invalid;
use crate::error::ScenarioError;
use crate::files;
use crate::limits;

/// One `--set dotted.key=value` override. The value is read as a TOML value (`1.5`, `true`,
/// `[1, 2]`, `"text"`); anything that is not valid TOML is taken as a string.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// The argument as given.
    pub arg: String,
    /// Dotted key path.
    pub key: Vec<String>,
    /// The value.
    pub value: Value,
}

impl std::str::FromStr for Override {
    type Err = ScenarioError;

    fn from_str(arg: &str) -> Result<Self, Self::Err> {
        let bad = |reason: &str| ScenarioError::Override {
            arg: arg.to_string(),
            reason: reason.to_string(),
        };
        if arg.len() > limits::MAX_OVERRIDE_BYTES {
            return Err(ScenarioError::Override {
                arg: format!("{}...", arg.chars().take(40).collect::<String>()),
                reason: format!(
                    "{} bytes long; at most {} are accepted",
                    arg.len(),
                    limits::MAX_OVERRIDE_BYTES
                ),
            });
        }
        let (key, raw) = arg.split_once('=').ok_or_else(|| bad("expected dotted.key=value"))?;
        let depth = key.split('.').count();
        if depth > limits::MAX_KEY_DEPTH {
            return Err(ScenarioError::Override {
                arg: format!("{}...", arg.chars().take(40).collect::<String>()),
                reason: format!(
                    "the key has {depth} segments; at most {} are accepted",
                    limits::MAX_KEY_DEPTH
                ),
            });
        }
        let key: Vec<String> = key.trim().split('.').map(|s| s.trim().to_string()).collect();
        if key.iter().any(|k| k.is_empty()) {
            return Err(bad("empty key segment"));
        }
        let raw = raw.trim();
        let value = toml::from_str::<Table>(&format!("v = {raw}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| Value::String(raw.to_string()));
        Ok(Self {
            arg: arg.to_string(),
            key,
            value,
        })
    }
}

fn apply(table: &mut Table, o: &Override) -> Result<(), ScenarioError> {
    let Some((last, parents)) = o.key.split_last() else {
        return Err(ScenarioError::Override {
            arg: o.arg.clone(),
            reason: "empty key".to_string(),
        });
    };
    if o.key.len() > limits::MAX_KEY_DEPTH {
        return Err(ScenarioError::Override {
            arg: o.arg.clone(),
            reason: format!("more than {} key segments", limits::MAX_KEY_DEPTH),
        });
    }
    let mut cur = table;
    for (depth, seg) in parents.iter().enumerate() {
        let entry = cur.entry(seg.clone()).or_insert_with(|| Value::Table(Table::new()));
        cur = entry.as_table_mut().ok_or_else(|| ScenarioError::Override {
            arg: o.arg.clone(),
            reason: format!("`{}` is not a table", o.key[..=depth].join(".")),
        })?;
    }
    cur.insert(last.clone(), o.value.clone());
    Ok(())
}

/// Finds the first NaN or infinite float, returning its dotted key.
fn non_finite(value: &Value, key: &str) -> Option<(String, f64)> {
    match value {
        Value::Float(f) if !f.is_finite() => Some((key.to_string(), *f)),
        Value::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(i, v)| non_finite(v, &format!("{key}[{i}]"))),
        Value::Table(t) => t.iter().find_map(|(k, v)| {
            let sub = if key.is_empty() {
                k.clone()
            } else {
                format!("{key}.{k}")
            };
            non_finite(v, &sub)
        }),
        _ => None,
    }
}

fn key_error(path: &Path, e: Invalid) -> ScenarioError {
    ScenarioError::Key {
        path: path.to_path_buf(),
        key: e.key,
        reason: e.reason,
    }
}

/// The airframe file exists as a regular file of at most [`limits::MAX_URDF_BYTES`]; the
/// message says what a relative path was relative to.
fn check_airframe(scenario: &Scenario, written: &Path, from_override: bool) -> Result<(), Invalid> {
    let Some(resolved) = &scenario.airframe else {
        return Ok(());
    };
    files::check_regular(resolved, limits::MAX_URDF_BYTES).map_err(|e| {
        let what = if e.kind() == std::io::ErrorKind::NotFound {
            "no such file".to_string()
        } else {
            e.to_string()
        };
        let whence = if written.is_absolute() {
            String::new()
        } else if from_override {
            format!(
                " (`{}` from --set is relative to the working folder)",
                written.display()
            )
        } else {
            format!(
                " (`{}` is relative to the scenario's folder {})",
                written.display(),
                scenario
                    .source
                    .parent()
                    .map_or_else(|| ".".into(), |p| p.display().to_string())
            )
        };
        Invalid::new("airframe", format!("{}: {what}{whence}", resolved.display()))
    })?;
    Ok(())
}

/// Parses and validates scenario text. `path` names the source in errors and supplies the
/// default scenario name (its file stem).
pub fn load_str(text: &str, path: &Path, overrides: &[Override]) -> Result<Scenario, ScenarioError> {
    let mut table: Table = toml::from_str(text).map_err(|e| ScenarioError::Syntax {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })?;
    for o in overrides {
        apply(&mut table, o)?;
    }
    let value = Value::Table(table);
    if let Some((key, v)) = non_finite(&value, "") {
        return Err(ScenarioError::Key {
            path: path.to_path_buf(),
            key,
            reason: format!("must be a finite number, got {v}"),
        });
    }
    let mut scenario: Scenario = serde_path_to_error::deserialize(value.clone()).map_err(|e| {
        let key = e.path().to_string();
        ScenarioError::Key {
            path: path.to_path_buf(),
            key: if key == "." { "(top level)".to_string() } else { key },
            reason: e.into_inner().to_string(),
        }
    })?;
    // Serde reads a struct from an array by position: compare with the schema's own shape.
    // (A scenario that cannot be serialized back, which the schema does not produce, skips it.)
    if let Ok(typed) = Value::try_from(&scenario) {
        shape::same_shape(&value, &typed, "").map_err(|e| key_error(path, e))?;
    }
    // A `--set airframe=PATH` is relative to the working folder; the file's own key to the file.
    let from_override = overrides.iter().any(|o| o.key == ["airframe"]);
    let written = scenario.airframe.clone();
    if let Some(a) = scenario.airframe.take().filter(|_| !from_override) {
        let base = path.parent().unwrap_or(Path::new(""));
        scenario.airframe = Some(if a.is_absolute() { a } else { base.join(a) });
    } else if from_override {
        scenario.airframe = overrides
            .iter()
            .rev()
            .find(|o| o.key == ["airframe"])
            .and_then(|o| o.value.as_str().map(Into::into));
    }
    scenario.source = path.to_path_buf();
    scenario.world.resolve_paths(path.parent().unwrap_or(Path::new("")));
    if scenario.name.is_empty() {
        scenario.name = path
            .file_stem()
            .map_or_else(|| "scenario".to_string(), |s| s.to_string_lossy().into_owned());
    }
    validate::validate(&scenario).map_err(|e| key_error(path, e))?;
    check_airframe(&scenario, &written.unwrap_or_default(), from_override).map_err(|e| key_error(path, e))?;
    Ok(scenario)
}

/// Loads a scenario from a file, or from the built-in scenarios when `name` is not a file
/// (`paper_sensor_fault`). Returns the scenario and the path it was read from. A file must be
/// a regular file of at most [`limits::MAX_SCENARIO_BYTES`].
pub fn load(name: &str, overrides: &[Override]) -> Result<(Scenario, PathBuf), ScenarioError> {
    let path = PathBuf::from(name);
    if std::fs::metadata(&path).is_ok() {
        let text = files::read_text(&path, limits::MAX_SCENARIO_BYTES).map_err(|source| ScenarioError::Io {
            path: path.clone(),
            source,
        })?;
        return Ok((load_str(&text, &path, overrides)?, path));
    }
    if let Some((file, text)) = builtin(name) {
        // Relative paths in a built-in scenario (its airframe) resolve against the source tree.
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("assets/scenarios")
            .join(file);
        return Ok((load_str(text, &path, overrides)?, path));
    }
    if path.extension().is_some() || name.contains('/') {
        return Err(ScenarioError::Io {
            path,
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        });
    }
    Err(ScenarioError::NotFound {
        name: name.to_string(),
        known: super::BUILTIN.iter().map(|(n, _, _)| *n).collect::<Vec<_>>().join(", "),
    })
}

//! Reading a scenario: TOML text -> `--set` overrides -> finiteness check -> typed `Scenario`
//! (errors name the file and the dotted key) -> range checks.

use std::path::{Path, PathBuf};

use toml::{Table, Value};

use super::{Scenario, shape, validate};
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
        // A value is one TOML value: `x\nduration=1` must not set a second key.
        let value = match toml::from_str::<Table>(&format!("v = {raw}")) {
            Ok(mut t) if t.len() == 1 => t.remove("v").unwrap_or_else(|| Value::String(raw.to_string())),
            Ok(_) => {
                return Err(bad(
                    "the value is more than one TOML value (a line break starts another key); quote a string that holds one",
                ));
            }
            Err(_) if raw.contains(['\n', '\r']) => {
                return Err(bad("the value has a line break and is not one TOML value"));
            }
            Err(_) => Value::String(raw.to_string()),
        };
        Ok(Self {
            arg: arg.to_string(),
            key,
            value,
        })
    }
}

/// A key segment: a table key with optional array indices, `rotor[0]` -> ("rotor", [0]).
fn segment(seg: &str) -> Result<(&str, Vec<usize>), String> {
    let Some(open) = seg.find('[') else {
        return Ok((seg, Vec::new()));
    };
    let (name, mut rest) = seg.split_at(open);
    let mut indices = Vec::new();
    while let Some(inner) = rest.strip_prefix('[') {
        let close = inner.find(']').ok_or_else(|| format!("`{seg}`: missing `]`"))?;
        let i = inner[..close]
            .trim()
            .parse::<usize>()
            .map_err(|_| format!("`{seg}`: `{}` is not an array index", &inner[..close]))?;
        indices.push(i);
        rest = &inner[close + 1..];
    }
    if name.is_empty() || !rest.is_empty() {
        return Err(format!("`{seg}`: expected `name` or `name[index]`"));
    }
    Ok((name, indices))
}

/// Sets the value at `o.key` in `table`: missing tables are created, array elements
/// (`faults.rotor[0].start_s`) must exist.
fn apply(table: &mut Table, o: &Override) -> Result<(), ScenarioError> {
    let bad = |reason: String| ScenarioError::Override {
        arg: o.arg.clone(),
        reason,
    };
    let (last, parents) = o.key.split_last().ok_or_else(|| bad("empty key".into()))?;
    let mut cur = table;
    let mut path = String::new();
    for seg in parents {
        let (name, indices) = segment(seg).map_err(&bad)?;
        let mut value = if indices.is_empty() {
            cur.entry(name.to_string())
                .or_insert_with(|| Value::Table(Table::new()))
        } else {
            cur.get_mut(name)
                .ok_or_else(|| bad(format!("`{}` does not exist, so it has no elements", join(&path, name))))?
        };
        path = join(&path, name);
        for &i in &indices {
            value = element(value, i, &mut path).map_err(&bad)?;
        }
        cur = value
            .as_table_mut()
            .ok_or_else(|| bad(format!("`{path}` is not a table")))?;
    }
    let (name, indices) = segment(last).map_err(&bad)?;
    let Some((&final_index, inner)) = indices.split_last() else {
        cur.insert(name.to_string(), o.value.clone());
        return Ok(());
    };
    let mut value = cur
        .get_mut(name)
        .ok_or_else(|| bad(format!("`{}` does not exist, so it has no elements", join(&path, name))))?;
    path = join(&path, name);
    for &i in inner {
        value = element(value, i, &mut path).map_err(&bad)?;
    }
    *element(value, final_index, &mut path).map_err(&bad)? = o.value.clone();
    Ok(())
}

fn join(path: &str, name: &str) -> String {
    if path.is_empty() {
        name.to_string()
    } else {
        format!("{path}.{name}")
    }
}

/// Element `i` of the array at `path` (which becomes `path[i]`).
fn element<'v>(value: &'v mut Value, i: usize, path: &mut String) -> Result<&'v mut Value, String> {
    let Value::Array(items) = value else {
        return Err(format!("`{path}` is not an array (it is a {})", value.type_str()));
    };
    let n = items.len();
    let item = items
        .get_mut(i)
        .ok_or_else(|| format!("`{path}[{i}]`: index out of range (`{path}` has {n} elements)"))?;
    path.push_str(&format!("[{i}]"));
    Ok(item)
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
    let base = path.parent().unwrap_or(Path::new(""));
    for (i, v) in scenario.vehicles.iter_mut().enumerate() {
        // As the top-level key: relative to the file, or to the working folder from --set.
        let set_here = overrides
            .iter()
            .any(|o| o.key.len() == 2 && o.key[0] == format!("vehicles[{i}]") && o.key[1] == "airframe");
        if let Some(a) = v.airframe.as_mut().filter(|a| a.is_relative() && !set_here) {
            *a = base.join(&*a);
        }
    }
    scenario.source = path.to_path_buf();
    scenario.world.resolve_paths(base);
    if scenario.name.is_empty() {
        scenario.name = path
            .file_stem()
            .map_or_else(|| "scenario".to_string(), |s| s.to_string_lossy().into_owned());
    }
    validate::validate(&scenario).map_err(|e| key_error(path, e))?;
    check_airframe(&scenario, &written.unwrap_or_default(), from_override).map_err(|e| key_error(path, e))?;
    for (i, view) in scenario
        .vehicle_views()
        .map_err(|e| key_error(path, e))?
        .iter()
        .enumerate()
    {
        if scenario.vehicles[i].airframe.is_some() {
            check_airframe(view, view.airframe.as_deref().unwrap_or(Path::new("")), false)
                .map_err(|e| key_error(path, Invalid::new(format!("vehicles[{i}].{}", e.key), e.reason)))?;
        }
    }
    Ok(scenario)
}

/// Where scenario names that are not files come from: the built-in scenarios of a program.
/// The core has none of its own; the `quadsim` application passes its table, a downstream its
/// own, and [`NoBuiltins`] accepts files only.
pub trait Resolver {
    /// The TOML text of the built-in scenario `name`, and the path it counts as read from
    /// (relative paths in it, such as its airframe, resolve against that path's folder).
    fn resolve(&self, name: &str) -> Option<(std::borrow::Cow<'static, str>, PathBuf)>;

    /// The built-in names, for the message when a name is unknown.
    fn names(&self) -> Vec<String>;
}

/// A [`Resolver`] without built-in scenarios: only files load.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoBuiltins;

impl Resolver for NoBuiltins {
    fn resolve(&self, _name: &str) -> Option<(std::borrow::Cow<'static, str>, PathBuf)> {
        None
    }

    fn names(&self) -> Vec<String> {
        Vec::new()
    }
}

/// Loads a scenario from a file, or through `builtins` when `name` is not a file
/// (`paper_sensor_fault`). Returns the scenario and the path it was read from. A file must be
/// a regular file of at most [`limits::MAX_SCENARIO_BYTES`].
pub fn load_with(
    name: &str,
    overrides: &[Override],
    builtins: &dyn Resolver,
) -> Result<(Scenario, PathBuf), ScenarioError> {
    let path = PathBuf::from(name);
    if std::fs::metadata(&path).is_ok() {
        let text = files::read_text(&path, limits::MAX_SCENARIO_BYTES).map_err(|source| ScenarioError::Io {
            path: path.clone(),
            source,
        })?;
        return Ok((load_str(&text, &path, overrides)?, path));
    }
    if let Some((text, path)) = builtins.resolve(name) {
        return Ok((load_str(&text, &path, overrides)?, path));
    }
    if path.extension().is_some() || name.contains('/') {
        return Err(ScenarioError::Io {
            path,
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        });
    }
    Err(ScenarioError::NotFound {
        name: name.to_string(),
        known: builtins.names().join(", "),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"
duration = 5.0
airframe = "x_quad.urdf"
[plant]
kind = "rigid"
[[faults.rotor]]
rotor = 1
start_s = 1.0
effect = { kind = "failure" }
[[faults.rotor]]
rotor = 2
start_s = 2.0
effect = { kind = "loss_of_effectiveness", fraction = 0.2 }
[world]
obstacles = [
    { name = "a", shape = { kind = "sphere", radius_m = 0.5 }, position_m = [1.0, 0.0, 1.0] },
    { name = "b", shape = { kind = "sphere", radius_m = 0.5 }, position_m = [2.0, 0.0, 1.0] },
    { name = "c", shape = { kind = "sphere", radius_m = 0.5 }, position_m = [3.0, 0.0, 1.0] },
]
"#;

    fn load_with(sets: &[&str]) -> Result<Scenario, ScenarioError> {
        let o: Vec<Override> = sets.iter().map(|s| s.parse().unwrap()).collect();
        load_str(
            TEXT,
            Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/t.toml")),
            &o,
        )
    }

    #[test]
    fn set_on_an_array_element_changes_that_element_only() {
        let base = load_with(&[]).unwrap();
        let sc = load_with(&[
            "faults.rotor[1].start_s=6",
            "faults.rotor[1].effect.fraction=0.4",
            "world.obstacles[2].position_m=[1,2,3]",
        ])
        .unwrap();
        assert_eq!(sc.faults.rotor[0], base.faults.rotor[0]);
        assert_eq!(sc.faults.rotor[1].start_s, 6.0);
        assert_eq!(
            sc.faults.rotor[1].effect,
            crate::faults::RotorEffect::LossOfEffectiveness { fraction: 0.4 }
        );
        assert_eq!(sc.world.obstacles[..2], base.world.obstacles[..2]);
        assert_eq!(sc.world.obstacles[2].position_m, [1.0, 2.0, 3.0]);
        assert_eq!(sc.world.obstacles[2].name.as_deref(), Some("c"));
        // A whole element can be replaced too.
        let sc = load_with(&["faults.rotor[0]={ rotor = 3, start_s = 4.0, effect = { kind = \"failure\" } }"]).unwrap();
        assert_eq!(sc.faults.rotor[0].rotor, 3);
        assert_eq!(sc.faults.rotor[1], base.faults.rotor[1]);
    }

    fn override_error(set: &str) -> String {
        match load_with(&[set]) {
            Err(e @ ScenarioError::Override { .. }) => e.to_string(),
            other => panic!("expected an override error for {set}, got {other:?}"),
        }
    }

    #[test]
    fn bad_array_paths_name_the_key() {
        let e = override_error("faults.rotor[2].start_s=6");
        assert!(
            e.contains("`faults.rotor[2]`") && e.contains("out of range") && e.contains("2 elements"),
            "{e}"
        );
        let e = override_error("world.obstacles[7]=1");
        assert!(e.contains("`world.obstacles[7]`") && e.contains("3 elements"), "{e}");
        let e = override_error("duration[0]=1");
        assert!(e.contains("`duration` is not an array"), "{e}");
        let e = override_error("faults.sensor[0].start_s=1");
        assert!(e.contains("`faults.sensor` does not exist"), "{e}");
        let e = override_error("faults.rotor[x].start_s=1");
        assert!(e.contains("not an array index"), "{e}");
        let e = override_error("faults.rotor[0]x.start_s=1");
        assert!(e.contains("`rotor[0]x`"), "{e}");
    }
}

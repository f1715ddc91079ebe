//! Where a Python `Simulation` gets its scenario: a file, a built-in name, or TOML text, with
//! overrides given as `key=value` strings or a mapping of dotted keys to Python values.

use std::path::{Path, PathBuf};

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use quadsim::scenario::{Override, Resolver, Scenario, load_str};

use crate::error::scenario_error;

/// The text of a scenario and the path it counts as read from.
#[derive(Debug, Clone)]
pub struct Source {
    /// TOML text.
    pub text: String,
    /// The file (or the built-in's place in the source tree) relative paths resolve against.
    pub path: PathBuf,
}

impl Source {
    /// A scenario file or a built-in name, as `quadsim run NAME` takes it.
    pub fn named(name: &str) -> PyResult<Self> {
        let path = PathBuf::from(name);
        if std::fs::metadata(&path).is_ok() {
            let text = quadsim::files::read_text(&path, quadsim::limits::MAX_SCENARIO_BYTES).map_err(|source| {
                scenario_error(quadsim::ScenarioError::Io {
                    path: path.clone(),
                    source,
                })
            })?;
            return Ok(Self { text, path });
        }
        match quadsim::builtin::Builtins.resolve(name) {
            Some((text, path)) => Ok(Self {
                text: text.into_owned(),
                path,
            }),
            // The loader's own message: no such file, or an unknown name with the known ones.
            None => Err(scenario_error(quadsim::scenario::load(name, &[]).err().unwrap_or(
                quadsim::ScenarioError::NotFound {
                    name: name.to_string(),
                    known: quadsim::builtin::Builtins.names().join(", "),
                },
            ))),
        }
    }

    /// TOML text given directly; relative paths in it resolve against the working folder.
    pub fn text(text: String) -> Self {
        Self {
            text,
            path: PathBuf::from("<toml>"),
        }
    }

    /// The scenario with `overrides` applied, validated.
    pub fn load(&self, overrides: &[Override]) -> PyResult<Scenario> {
        load_str(&self.text, Path::new(&self.path), overrides).map_err(scenario_error)
    }
}

/// Overrides from Python: `None`, a sequence of `"dotted.key=value"` strings, or a mapping of
/// dotted keys to values (numbers, booleans, strings, lists, dicts).
pub fn overrides(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Override>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Vec::new());
    };
    if let Ok(map) = obj.cast::<PyDict>() {
        let mut out = Vec::with_capacity(map.len());
        for (k, v) in map.iter() {
            let key: String = k
                .extract()
                .map_err(|_| PyValueError::new_err(format!("override key {k} is not a string")))?;
            let value =
                toml_value(&v).map_err(|reason| PyValueError::new_err(format!("override `{key}`: {reason}")))?;
            // Through the same parser as `--set`, so that keys are checked alike.
            let mut o: Override = format!("{key}=0").parse().map_err(scenario_error)?;
            o.arg = format!("{key}={value}");
            o.value = value;
            out.push(o);
        }
        return Ok(out);
    }
    if obj.is_instance_of::<PyString>() {
        return Err(PyValueError::new_err(
            "overrides: expected a list of \"key=value\" strings or a dict, got one string",
        ));
    }
    let mut out = Vec::new();
    for item in obj.try_iter()? {
        let item = item?;
        let s: String = item
            .extract()
            .map_err(|_| PyValueError::new_err(format!("override {item} is not a \"key=value\" string")))?;
        out.push(s.parse().map_err(scenario_error)?);
    }
    Ok(out)
}

/// A Python value as a TOML value.
fn toml_value(v: &Bound<'_, PyAny>) -> Result<toml::Value, String> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract::<bool>().map_err(|e| e.to_string())?));
    }
    if v.is_instance_of::<PyInt>() {
        let i: i64 = v.extract().map_err(|_| format!("integer {v} does not fit 64 bits"))?;
        return Ok(toml::Value::Integer(i));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract::<f64>().map_err(|e| e.to_string())?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract::<String>().map_err(|e| e.to_string())?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            let k: String = k.extract().map_err(|_| format!("table key {k} is not a string"))?;
            let value = toml_value(&x).map_err(|e| format!("{k}: {e}"))?;
            t.insert(k, value);
        }
        return Ok(toml::Value::Table(t));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() || v.hasattr("tolist").unwrap_or(false) {
        let list = if v.hasattr("tolist").unwrap_or(false) {
            v.call_method0("tolist").map_err(|e| e.to_string())?
        } else {
            v.clone()
        };
        if !(list.is_instance_of::<PyList>() || list.is_instance_of::<PyTuple>()) {
            return toml_value(&list);
        }
        let mut out = Vec::new();
        for (i, x) in list.try_iter().map_err(|e| e.to_string())?.enumerate() {
            let x = x.map_err(|e| e.to_string())?;
            out.push(toml_value(&x).map_err(|e| format!("[{i}]: {e}"))?);
        }
        return Ok(toml::Value::Array(out));
    }
    // numpy scalars and other numbers.
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    Err(format!(
        "cannot be written in a scenario (a {})",
        v.get_type().name().map_or_else(|_| "?".to_string(), |n| n.to_string())
    ))
}

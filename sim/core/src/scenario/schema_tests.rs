//! The committed schema and reference are current, cover every shipped scenario, document only
//! keys the loader accepts, and state the validator's bounds.

use std::path::{Path, PathBuf};

use serde_json::Value;
use toml::Table;

use super::reference::{self, Row};
use super::{Override, bounds, load_str, schema};
use crate::error::ScenarioError;

const REGENERATE: &str = "regenerate with `cargo run -- schema > docs/scenario.schema.json && \
                          cargo run -- schema --markdown > docs/scenario-reference.md` \
                          (or run this test with QUADSIM_BLESS=1)";

/// The project root (this crate is `sim/core/`).
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The committed file equals the generated text; `QUADSIM_BLESS=1` rewrites it instead.
fn assert_current(file: &str, generated: &str) {
    let path = root().join(file);
    if std::env::var_os("QUADSIM_BLESS").is_some() {
        std::fs::write(&path, generated).expect("writes the generated file");
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    if committed != generated {
        let line = committed
            .lines()
            .zip(generated.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| committed.lines().count().min(generated.lines().count()));
        panic!("{file} is stale (first difference at line {}): {REGENERATE}", line + 1);
    }
}

#[test]
fn the_committed_schema_and_reference_are_current() {
    assert_current("docs/scenario.schema.json", &super::schema_text());
    assert_current("docs/scenario-reference.md", &reference::reference_text());
}

/// The dotted keys of a TOML table, `[]` for array elements that are tables; arrays of
/// values are one key.
fn dotted(table: &Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => {
                out.push(key.clone());
                dotted(t, &key, out);
            }
            toml::Value::Array(items) if items.iter().any(toml::Value::is_table) => {
                out.push(key.clone());
                for item in items {
                    if let toml::Value::Table(t) = item {
                        dotted(t, &format!("{key}[]"), out);
                    }
                }
            }
            _ => out.push(key),
        }
    }
}

/// Every scenario the project ships: every file of `assets/scenarios/` (the application's
/// built-in scenarios are among them).
fn shipped() -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = Vec::new();
    let dir = root().join("assets/scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("assets/scenarios exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    for f in files {
        out.push((f.display().to_string(), std::fs::read_to_string(&f).expect("reads")));
    }
    out
}

#[test]
fn every_key_of_every_shipped_scenario_is_documented() {
    let documented = reference::keys(&schema());
    let shipped = shipped();
    assert!(
        shipped.len() >= 10,
        "found {} scenarios in assets/scenarios",
        shipped.len()
    );
    for (name, text) in shipped {
        let table: Table = toml::from_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut keys = Vec::new();
        dotted(&table, "", &mut keys);
        for k in keys {
            // A vehicle's section has the keys of the top-level one (documented there once).
            let k = match k.strip_prefix("vehicles[].") {
                Some(rest)
                    if super::vehicles::PER_VEHICLE
                        .iter()
                        .any(|s| rest.starts_with(&format!("{s}."))) =>
                {
                    rest.to_string()
                }
                _ => k,
            };
            assert!(documented.contains(&k), "{name}: key `{k}` is not in the reference");
        }
    }
}

/// Scenarios to probe keys in: the paper plant, the rigid plant, and one of each array element
/// and tagged kind (a key inside one only loads where its table exists).
fn probe_bases() -> Vec<String> {
    let urdf = root().join("urdf/x_quad.urdf");
    let mesh = root().join("assets/meshes/pyramid.obj");
    let rigid = format!(
        "duration = 1.0\nairframe = {:?}\n[plant]\nkind = \"rigid\"\n",
        urdf.display().to_string()
    );
    let mut bases = vec!["duration = 1.0\n".to_string(), rigid.clone()];
    let paper_elements = [
        "[[faults.sensor]]\nchannel = \"gyro_p\"\nstart_s = 0.5\nsignal = { shape = \"sine\", amplitude = 0.1, frequency_hz = 1.0 }\n",
        "[[faults.actuator]]\nchannel = \"roll\"\nstart_s = 0.5\nsignal = { shape = \"sine\", amplitude = 0.1, frequency_hz = 1.0 }\n",
        "[[faults.sensor]]\nchannel = \"roll\"\nstart_s = 0.5\nsignal = { shape = \"ramp\", value = 0.1, duration_s = 1.0 }\n",
        "[[faults.actuator]]\nchannel = \"roll\"\nstart_s = 0.5\nsignal = { shape = \"ramp\", value = 0.1, duration_s = 1.0 }\n",
        "[[reference.steps]]\ntime_s = 0.5\naxis = \"x\"\nvalue = 1.0\n",
        "[[pushes]]\nforce_n = [1.0, 0.0, 0.0]\nstart_s = 0.5\nduration_s = 0.1\n",
        "[[payloads]]\nmass_kg = 0.1\n",
        "[[reference.waypoints]]\ntime_s = 0.5\nposition_m = [1.0, 0.0, 1.0]\n",
        "[[sensors.camera]]\nname = \"front\"\nwidth = 64\nheight = 48\nfov_deg = 60.0\nrate_hz = 10.0\n",
        "[[sensors.camera]]\nname = \"front\"\nwidth = 64\nheight = 48\nfov_deg = 60.0\nrate_hz = 10.0\n[[faults.camera]]\ncamera = \"front\"\nstart_s = 0.5\neffect = { kind = \"noise\", sigma_rgb = 5.0, sigma_depth_m = 0.1 }\n",
        "[[sensors.camera]]\nname = \"front\"\nwidth = 64\nheight = 48\nfov_deg = 60.0\nrate_hz = 10.0\n[[faults.camera]]\ncamera = \"front\"\nstart_s = 0.5\neffect = { kind = \"smudge\", radius_px = 5.0, strength = 0.5 }\n",
        "[reference.trajectory]\nkind = \"circle\"\ncentre_m = [0.0, 0.0, 1.0]\nradius_m = 1.0\nperiod_s = 4.0\n",
        "[reference.trajectory]\nkind = \"figure_eight\"\ncentre_m = [0.0, 0.0, 1.0]\nhalf_size_m = [1.0, 0.5]\nperiod_s = 4.0\n",
        "[reference.trajectory]\nkind = \"min_snap\"\nwaypoints = [{ time_s = 0.0, position_m = [0.0, 0.0, 1.0] }, { time_s = 1.0, position_m = [1.0, 0.0, 1.0] }]\n",
    ];
    let rigid_elements = [
        "[[faults.rotor]]\nrotor = 1\nstart_s = 0.5\neffect = { kind = \"failure\" }\n".to_string(),
        "[[faults.rotor]]\nrotor = 1\nstart_s = 0.5\neffect = { kind = \"loss_of_effectiveness\", fraction = 0.5 }\n".into(),
        "[[faults.rotor]]\nrotor = 1\nstart_s = 0.5\neffect = { kind = \"stuck\", speed_rad_s = 100.0 }\n".into(),
        "[[faults.rotor]]\nrotor = 1\nstart_s = 0.5\neffect = { kind = \"time_constant\", time_constant_s = 0.1 }\n".into(),
        "[plant.rigid.battery]\nenabled = true\n[[faults.battery]]\nstart_s = 0.5\ncells_lost = 1\n".into(),
        "[[wind.layers]]\nkind = \"constant\"\nvelocity_m_s = [1.0, 0.0, 0.0]\n".into(),
        "[[wind.layers]]\nkind = \"gust\"\nstart_s = 0.1\nduration_s = 0.5\npeak_m_s = [1.0, 0.0, 0.0]\n".into(),
        "[[wind.layers]]\nkind = \"dryden\"\nintensity_m_s = [1.0, 1.0, 1.0]\nscale_length_m = [10.0, 10.0, 10.0]\nairspeed_m_s = 3.0\n".into(),
        "[[world.obstacles]]\nshape = { kind = \"box\", size_m = [1.0, 1.0, 1.0] }\nposition_m = [3.0, 0.0, 1.0]\n".into(),
        "[[world.obstacles]]\nshape = { kind = \"cylinder\", radius_m = 0.5, length_m = 1.0 }\nposition_m = [3.0, 0.0, 1.0]\n".into(),
        "[[world.obstacles]]\nshape = { kind = \"sphere\", radius_m = 0.5 }\nposition_m = [3.0, 0.0, 1.0]\n".into(),
        format!(
            "[[world.obstacles]]\nshape = {{ kind = \"mesh\", path = {:?} }}\nposition_m = [3.0, 0.0, 0.0]\n",
            mesh.display().to_string()
        ),
    ];
    bases.extend(paper_elements.iter().map(|e| format!("duration = 1.0\n{e}")));
    bases.extend(rigid_elements.iter().map(|e| format!("{rigid}{e}")));
    bases
}

fn set(key: &str, value: &str) -> Override {
    format!("{}={value}", key.replace("[]", "[0]"))
        .parse()
        .unwrap_or_else(|e| panic!("{key}={value}: {e}"))
}

/// Loads `base` with the overrides; the scenario file is named `probe.toml` in the crate root.
fn try_load(base: &str, overrides: &[Override]) -> Result<super::Scenario, ScenarioError> {
    load_str(base, &root().join("probe.toml"), overrides)
}

/// Every documented key that has a default, written at its default, loads: the scenario keys
/// through the loader (unknown keys are errors there), the controller's through the section
/// parser of the built-in that reads it (the loader hands `[controller]` to the registry).
#[test]
fn every_documented_key_at_its_default_is_accepted() {
    let tables = reference::tables(&schema());
    let bases = probe_bases();
    let mut probed = 0;
    for t in &tables {
        for row in t
            .rows
            .iter()
            .filter(|r| r.default_value.is_some() && !r.ty.starts_with("table"))
        {
            let value = reference::toml_value(row.default_value.as_ref().expect("filtered"));
            if let Some(rest) = row.key.strip_prefix("controller.") {
                probe_controller_key(rest, row);
                probed += 1;
                continue;
            }
            let overrides = with_siblings(&tables, &row.key, &value);
            let errors: Vec<String> = bases
                .iter()
                .map(|b| try_load(b, &overrides))
                .filter_map(Result::err)
                .map(|e| e.to_string())
                .collect();
            assert!(
                errors.len() < bases.len(),
                "`{}` = {value} loads in no probe scenario: {errors:#?}",
                row.key
            );
            probed += 1;
        }
    }
    assert!(probed > 150, "only {probed} keys probed");
}

/// `key = value`, with the other keys its table requires at their defaults, and so on up
/// the tables that their parents require (a key its table requires cannot be written alone).
fn with_siblings(tables: &[reference::Table], key: &str, value: &str) -> Vec<Override> {
    let row = |k: &str| tables.iter().flat_map(|t| &t.rows).find(|r| r.key == k);
    let mut overrides = Vec::new();
    let mut k = key.to_string();
    while let Some(r) = row(&k).filter(|r| r.required_in_table) {
        let table = tables
            .iter()
            .find(|t| t.rows.iter().any(|x| x.key == k))
            .expect("found");
        for sibling in table.rows.iter().filter(|s| s.required_in_table && s.key != r.key) {
            let v = reference::toml_value(sibling.default_value.as_ref().expect("required rows have one"));
            overrides.push(set(&sibling.key, &v));
        }
        match k.rsplit_once('.') {
            Some((parent, _)) => k = parent.to_string(),
            None => break,
        }
    }
    // The key itself last, so that no sibling table overwrites it.
    overrides.push(set(key, value));
    overrides
}

fn probe_controller_key(rest: &str, row: &Row) {
    let mut segments = rest.split('.');
    let section = segments.next().expect("a section");
    let mut value = row.default_value.clone().expect("has a default");
    let inner: Vec<&str> = segments.collect();
    for seg in inner.iter().rev() {
        let mut m = serde_json::Map::new();
        m.insert((*seg).to_string(), value);
        value = Value::Object(m);
    }
    if section == "kind" {
        assert!(
            try_load(
                &format!(
                    "duration = 1.0\n[controller]\nkind = {}\n",
                    reference::toml_value(&value)
                ),
                &[]
            )
            .is_ok()
        );
        return;
    }
    quadsim_controllers::schema::parse_section(section, &value)
        .unwrap_or_else(|e| panic!("`{}` at its default is rejected: {e}", row.key));
}

/// A value just past a bound (or the excluded bound itself).
fn past(b: &bounds::Bound) -> Vec<f64> {
    let mut out = Vec::new();
    if let Some(lo) = b.min {
        out.push(if b.min_exclusive { lo } else { lo - 1.0 });
    }
    if let Some(hi) = b.max {
        out.push(hi + hi.abs().max(1.0) * 0.5);
    }
    out
}

/// Writes `x` as `key` would take it: a 3-vector for `[]` keys of arrays of values.
fn probe_value(key: &str, x: f64, integer: bool) -> String {
    let v = if integer {
        format!("{}", x as i64)
    } else {
        format!("{x:?}")
    };
    if key.ends_with("[]") {
        format!("[{v}, {v}, {v}]").replace("[[", "[")
    } else {
        v
    }
}

/// Every bound of the table is the loader's: a value past it is rejected naming the key, and
/// the schema carries it.
#[test]
fn every_bound_is_enforced_by_the_loader_and_in_the_schema() {
    let root_schema = schema();
    let tables = reference::tables(&root_schema);
    let bases = probe_bases();
    for b in bounds::BOUNDS {
        let ptr = bounds::locate(&root_schema, b.key).unwrap_or_else(|| panic!("`{}` is not in the schema", b.key));
        let node = root_schema.pointer(&bounds::deref(&root_schema, ptr)).expect("located");
        let integer = node.get("type").and_then(Value::as_str) == Some("integer");
        assert!(
            node.get("minimum")
                .or(node.get("exclusiveMinimum"))
                .or(node.get("maximum"))
                .is_some(),
            "`{}`: no bound in the schema",
            b.key
        );
        // `a.b[]` (a vector) is written whole at `a.b`; `a[].b` in the first element.
        let (key, elements) = match b.key.strip_suffix("[]") {
            Some(k) => (k, 2),
            None => (b.key, 1),
        };
        let pairs = if elements == 2 && key.ends_with("window_s") {
            2
        } else {
            3
        };
        for x in past(b) {
            let v = probe_value(b.key, x, integer);
            let v = if pairs == 2 {
                v.replacen(&format!(", {}", probe_value("", x, integer)), "", 1)
            } else {
                v
            };
            let o = with_siblings(&tables, key, &v);
            let named = bases.iter().any(|base| match try_load(base, &o) {
                Err(ScenarioError::Key { key: k, .. }) => {
                    let k = k.replace("[0]", "[]").replace("[1]", "[]").replace("[2]", "[]");
                    k.starts_with(b.key.trim_end_matches("[]"))
                }
                _ => false,
            });
            assert!(
                named,
                "`{key}` = {v} (past the bound of {}) is not rejected naming it",
                b.key
            );
        }
    }
}

#[test]
fn keys_name_units_and_the_table_headings_are_unique() {
    let tables = reference::tables(&schema());
    let mut headings: Vec<&str> = tables.iter().map(|t| t.heading.as_str()).collect();
    headings.sort_unstable();
    let n = headings.len();
    headings.dedup();
    assert_eq!(headings.len(), n, "duplicate headings");
    // Every float key of the scenario (outside the controllers' gains) states a unit in its
    // name or the first sentence of its doc comment, or says it is dimensionless.
    let missing: Vec<String> = tables
        .iter()
        .flat_map(|t| &t.rows)
        .filter(|r| !r.key.starts_with("controller.") && r.ty.contains("float"))
        .filter(|r| {
            r.unit.is_empty()
                && !["dimensionless", "unit of the channel", "units of the channel"]
                    .iter()
                    .any(|d| r.meaning.contains(d))
        })
        .map(|r| format!("`{}`: {}", r.key, r.meaning))
        .collect();
    assert!(missing.is_empty(), "keys that state no unit:\n{}", missing.join("\n"));
}

#[test]
fn a_missing_table_default_is_not_mistaken_for_an_optional_key() {
    // `[vehicle]` written needs every key: the reference says so, and the loader agrees.
    let tables = reference::tables(&schema());
    let mass = tables
        .iter()
        .flat_map(|t| &t.rows)
        .find(|r| r.key == "vehicle.mass_kg")
        .expect("documented");
    assert!(
        mass.required_in_table && mass.default.contains("required in it"),
        "{mass:?}"
    );
    let e = try_load("duration = 1.0\n[vehicle]\nmass_kg = 1.0\n", &[]).expect_err("incomplete [vehicle]");
    assert!(e.to_string().contains("vehicle"), "{e}");
    assert!(Path::new(&root().join("docs")).is_dir());
}

/// The README's scenario example loads, and its keys are documented.
#[test]
fn the_readme_scenario_example_loads() {
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let section = readme.split("## Scenario files").nth(1).expect("a scenario section");
    let example = section
        .split("```toml\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("a toml block");
    let sc = try_load(example, &[]).unwrap_or_else(|e| panic!("README example: {e}"));
    assert_eq!(sc.controller.kind, "baseline");
    assert_eq!(sc.faults.sensor.len(), 1);
}

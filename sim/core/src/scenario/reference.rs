//! `docs/scenario-reference.md`: the scenario keys as tables, generated from the JSON Schema
//! ([`super::schema`]) so that it cannot disagree with the loader: one section per TOML table,
//! a row per key with its dotted name, type, unit, default, allowed values and meaning.

use serde_json::Value;

use super::bounds::{self, deref};

/// One key of the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Dotted key, `[]` for every element of an array (`faults.rotor[].start_s`).
    pub key: String,
    /// TOML type (`float`, `array of 3 floats`, `table`, ...).
    pub ty: String,
    /// Unit (from the key's suffix, e.g. `_m_s` is m/s; empty when the name carries none: the
    /// meaning then states it).
    pub unit: String,
    /// Default, or `required`.
    pub default: String,
    /// The default as JSON (`None` where there is none).
    pub default_value: Option<Value>,
    /// The key must be written whenever its table is (it has a default only through the
    /// table's: `[vehicle]` left out is the paper airframe, written it needs every key).
    pub required_in_table: bool,
    /// Allowed values or range.
    pub allowed: String,
    /// What it means (its doc comment).
    pub meaning: String,
}

/// One TOML table of the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Heading, e.g. `[plant.rigid]`, `[[faults.sensor]]`, `world.obstacles[].shape, kind = "box"`.
    pub heading: String,
    /// What the table is (its type's doc comment).
    pub intro: String,
    /// Its keys.
    pub rows: Vec<Row>,
}

/// Units of key suffixes, longest first (the project's naming convention: SI units in names).
const SUFFIX_UNITS: &[(&str, &str)] = &[
    ("_per_s", "(channel unit)/s"),
    ("_1_s2", "1/s^2"),
    ("_1_s", "1/s"),
    ("_rad_s2", "rad/s^2"),
    ("_rad_s", "rad/s"),
    ("_m_s2", "m/s^2"),
    ("_m_s3", "m/s^3"),
    ("_m_s", "m/s"),
    ("_kg_m3", "kg/m^3"),
    ("_kg_m2", "kg m^2"),
    ("_nm_s2", "N m s^2"),
    ("_n_s2", "N s^2"),
    ("_nm", "N m"),
    ("_n", "N"),
    ("_m2", "m^2"),
    ("_hz", "Hz"),
    ("_deg", "deg"),
    ("_rad", "rad"),
    ("_kg", "kg"),
    ("_s", "s"),
    ("_m", "m"),
    ("_rgb", "linear RGB"),
    ("_mah", "mAh"),
    ("_ohm", "ohm"),
    ("_v", "V"),
];

/// Units of keys whose type is shared by channels of different units (the IMU settings).
const KEY_UNITS: &[(&str, &str)] = &[
    ("sensors.gyro.bias", "rad/s"),
    ("sensors.gyro.noise_density", "rad/s/sqrt(Hz)"),
    ("sensors.gyro.bias_random_walk", "rad/s^2/sqrt(Hz)"),
    ("sensors.accel.bias", "m/s^2"),
    ("sensors.accel.noise_density", "m/s^2/sqrt(Hz)"),
    ("sensors.accel.bias_random_walk", "m/s^3/sqrt(Hz)"),
    // Not linear RGB (the `_rgb` suffix): levels of the 8-bit image.
    ("faults.camera[].effect.sigma_rgb", "levels (0..255)"),
];

/// Units a doc comment may state at the end of its first sentence (`Simulated time, s.`).
const DOC_UNITS: &[&str] = &[
    "s",
    "m",
    "m/s",
    "m/s^2",
    "Hz",
    "rad",
    "rad/s",
    "rad/s^2",
    "deg",
    "degrees",
    "kg",
    "N",
    "N m",
    "px",
    "1/s",
    "1/s^2",
    "1/s^3",
    "kg m^2",
    "m^2",
    "kg/m^3",
    "N s^2",
    "N m s^2",
    "deg/s",
    "(rad/s)/rad",
    "(m/s)/m",
    "(m/s^2)/m",
    "(m/s^2)/(m/s)",
    "(m/s^2)/(m/s^2)",
    "normalised",
];

/// The unit of a key: `KEY_UNITS`, else the one its name states, or else the one its doc comment's first sentence ends with
/// (`Frame width, px (even).`); empty if neither does.
pub fn unit_of(key: &str, doc: &str) -> String {
    if let Some((_, u)) = KEY_UNITS.iter().find(|(k, _)| *k == key) {
        return (*u).to_string();
    }
    let name = key.rsplit('.').next().unwrap_or(key).trim_end_matches("[]");
    if let Some((_, u)) = SUFFIX_UNITS.iter().find(|(s, _)| name.ends_with(s)) {
        return (*u).to_string();
    }
    if doc.contains("dimensionless") {
        return "1".into();
    }
    let first = doc.split(". ").next().unwrap_or("").trim_end_matches('.');
    let Some((_, tail)) = first.rsplit_once(", ") else {
        return String::new();
    };
    let tail = tail.split(" (").next().unwrap_or(tail).trim();
    if tail == "normalised" {
        "1".into()
    } else if DOC_UNITS.contains(&tail) {
        tail.to_string()
    } else {
        String::new()
    }
}

fn join(path: &str, name: &str) -> String {
    if path.is_empty() {
        name.to_string()
    } else {
        format!("{path}.{name}")
    }
}

/// Doc text on one line, rustdoc links reduced to code spans, table pipes escaped.
fn prose(v: Option<&Value>) -> String {
    let text = v.and_then(Value::as_str).unwrap_or("");
    let text = text
        .replace("[`", "`")
        .replace("`]", "`")
        .replace("\n\n", " ")
        .replace('\n', " ")
        .replace('|', "\\|");
    text.trim().to_string()
}

/// A value as TOML writes it (JSON null as `none`, tables as `(table)`).
pub fn toml_value(v: &Value) -> String {
    match v {
        Value::Null => "none".into(),
        Value::String(s) => format!("\"{s}\""),
        Value::Array(items) => format!("[{}]", items.iter().map(toml_value).collect::<Vec<_>>().join(", ")),
        Value::Number(n) => match n.as_f64() {
            Some(x) if n.is_f64() && x.fract() == 0.0 && x.abs() < 1e15 => format!("{x:.1}"),
            _ => n.to_string(),
        },
        Value::Object(m) => format!(
            "{{ {} }}",
            m.iter()
                .map(|(k, v)| format!("{k} = {}", toml_value(v)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Value::Bool(b) => b.to_string(),
    }
}

/// A bound as written in the reference (integral values without a fraction).
fn num(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e5 {
        format!("{x:.0}")
    } else {
        format!("{x:e}").replace("e0", "").replace(".0e", "e")
    }
}

/// The properties of the object at `ptr`, merged over its `allOf` parts, each as
/// (name, pointer); and the names it requires.
fn properties(root: &Value, ptr: &str) -> (Vec<(String, String)>, Vec<String>) {
    let mut props = Vec::new();
    let mut required = Vec::new();
    let ptr = deref(root, ptr.to_string());
    let Some(node) = root.pointer(&ptr) else {
        return (props, required);
    };
    if let Some(p) = node.get("properties").and_then(Value::as_object) {
        props.extend(p.keys().map(|k| (k.clone(), format!("{ptr}/properties/{k}"))));
    }
    if let Some(r) = node.get("required").and_then(Value::as_array) {
        required.extend(r.iter().filter_map(Value::as_str).map(String::from));
    }
    let parts = node.get("allOf").and_then(Value::as_array).map_or(0, Vec::len);
    for i in 0..parts {
        let (p, r) = properties(root, &format!("{ptr}/allOf/{i}"));
        props.extend(p);
        required.extend(r);
    }
    (props, required)
}

fn is_table(root: &Value, ptr: &str) -> bool {
    let ptr = deref(root, ptr.to_string());
    let Some(node) = root.pointer(&ptr) else { return false };
    node.get("properties").is_some() || (node.get("allOf").is_some() && !properties(root, &ptr).0.is_empty())
}

/// The variants of a tagged enum at `ptr` (objects under `oneOf`), as pointers.
fn variants(root: &Value, ptr: &str) -> Vec<String> {
    let ptr = deref(root, ptr.to_string());
    let n = root
        .pointer(&ptr)
        .and_then(|n| n.get("oneOf"))
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    let v: Vec<String> = (0..n).map(|i| format!("{ptr}/oneOf/{i}")).collect();
    if !v.is_empty() && v.iter().all(|p| is_table(root, p)) {
        v
    } else {
        Vec::new()
    }
}

/// The tag name and value of a variant (the property with a `const`).
fn tag_of(root: &Value, variant: &str) -> Option<(String, String)> {
    properties(root, variant).0.into_iter().find_map(|(name, p)| {
        let node = root.pointer(&deref(root, p))?;
        let c = node.get("const").or_else(|| node.get("enum").and_then(|e| e.get(0)))?;
        Some((name, c.as_str()?.to_string()))
    })
}

/// Values of a string enum at `ptr`, with their descriptions.
fn enum_values(root: &Value, ptr: &str) -> Vec<(String, String)> {
    let ptr = deref(root, ptr.to_string());
    let Some(node) = root.pointer(&ptr) else {
        return Vec::new();
    };
    if let Some(e) = node.get("enum").and_then(Value::as_array) {
        return e
            .iter()
            .filter_map(Value::as_str)
            .map(|s| (s.to_string(), String::new()))
            .collect();
    }
    if let Some(c) = node.get("const").and_then(Value::as_str) {
        return vec![(c.to_string(), String::new())];
    }
    let Some(list) = node.get("oneOf").and_then(Value::as_array) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for v in list {
        let desc = prose(v.get("description")).trim_end_matches('.').to_string();
        if let Some(c) = v.get("const").and_then(Value::as_str) {
            out.push((c.to_string(), desc));
        } else if let Some(e) = v.get("enum").and_then(Value::as_array) {
            out.extend(
                e.iter()
                    .filter_map(Value::as_str)
                    .map(|s| (s.to_string(), desc.clone())),
            );
        } else {
            return Vec::new();
        }
    }
    out
}

/// The TOML type of a leaf schema.
fn type_name(root: &Value, ptr: &str) -> String {
    let ptr = deref(root, ptr.to_string());
    let Some(node) = root.pointer(&ptr) else {
        return String::new();
    };
    let types: Vec<&str> = match node.get("type") {
        Some(Value::String(s)) => vec![s.as_str()],
        Some(Value::Array(a)) => a.iter().filter_map(Value::as_str).filter(|t| *t != "null").collect(),
        _ => Vec::new(),
    };
    let scalar = |t: &str| {
        match t {
            "number" => "float",
            "integer" => "integer",
            "boolean" => "boolean",
            "string" => "string",
            "object" => "table",
            other => other,
        }
        .to_string()
    };
    match types.as_slice() {
        ["array"] => {
            let item = type_name(root, &format!("{ptr}/items"));
            let n = node.get("minItems").zip(node.get("maxItems"));
            match n {
                Some((a, b)) if a == b => format!("array of {a} {item}s"),
                _ => format!("array of {item}s"),
            }
        }
        [t] => scalar(t),
        [] if !enum_values(root, &ptr).is_empty() => "string".into(),
        many => many.iter().map(|t| scalar(t)).collect::<Vec<_>>().join(" or "),
    }
}

/// Allowed values / range of the key at `ptr` (enum values, the schema's bounds with their
/// [`crate::limits`] constant, the validator's other rules).
fn allowed(root: &Value, key: &str, ptr: &str) -> String {
    let ptr = deref(root, ptr.to_string());
    let mut parts = Vec::new();
    let values = enum_values(root, &ptr);
    if !values.is_empty() {
        parts.push(
            values
                .iter()
                .map(|(v, _)| format!("`\"{v}\"`"))
                .collect::<Vec<_>>()
                .join(", "),
        );
    }
    // Bounds of the key itself, or of its elements.
    let bounded = [ptr.clone(), deref(root, format!("{ptr}/items"))];
    for (i, p) in bounded.iter().enumerate() {
        let Some(node) = root.pointer(p) else { continue };
        let lo = node
            .get("minimum")
            .and_then(Value::as_f64)
            .map(|x| format!(">= {}", num(x)));
        let lo = lo.or_else(|| {
            node.get("exclusiveMinimum")
                .and_then(Value::as_f64)
                .map(|x| format!("> {}", num(x)))
        });
        let hi = node
            .get("maximum")
            .and_then(Value::as_f64)
            .map(|x| format!("<= {}", num(x)));
        let range: Vec<String> = lo.into_iter().chain(hi).collect();
        if range.is_empty() {
            continue;
        }
        let element_key = if i == 0 { key.to_string() } else { format!("{key}[]") };
        let source = bounds::bound(&element_key)
            .map(|b| b.source)
            .filter(|s| !s.is_empty())
            .map(|s| format!(" ({s})"))
            .unwrap_or_default();
        let each = if i == 0 { "" } else { "each " };
        parts.push(format!("{each}{}{source}", range.join(", ")));
    }
    parts.extend(bounds::rules(key).map(String::from));
    parts.join("; ")
}

/// A sub-table found while walking a table, walked after it.
struct Pending {
    /// Its dotted key.
    key: String,
    /// Pointer of its schema.
    target: String,
    /// Its section heading.
    heading: String,
    /// The enclosing default of its keys.
    default: Option<Value>,
    /// The variants of a tagged table (empty for a plain one).
    variants: Vec<String>,
}

/// Walks the table at `ptr` (dotted `path`, `defaults` from an enclosing default), appending
/// its section and those of its sub-tables to `out`.
fn walk(
    root: &Value,
    ptr: &str,
    path: &str,
    heading: String,
    intro: String,
    defaults: Option<&Value>,
    out: &mut Vec<Table>,
) {
    let index = out.len();
    out.push(Table {
        heading,
        intro,
        rows: Vec::new(),
    });
    let (props, required) = properties(root, ptr);
    let mut later: Vec<Pending> = Vec::new();
    for (name, p) in &props {
        let key = join(path, name);
        let node = root.pointer(p).cloned().unwrap_or(Value::Null);
        let target = deref(root, p.clone());
        let target_node = root.pointer(&target).cloned().unwrap_or(Value::Null);
        let description = node.get("description").or_else(|| target_node.get("description"));
        let mut meaning = prose(description);
        let default = defaults
            .and_then(|d| d.get(name))
            .or_else(|| node.get("default"))
            .or_else(|| target_node.get("default"))
            .cloned();
        // A key the table requires may still have a default through the table's own default
        // (`[vehicle]` left out is the paper airframe; written, it needs every key).
        let from_table = defaults.and_then(|d| d.get(name)).is_some();
        let default_text = match (&default, required.contains(name)) {
            (Some(d), true) if from_table => format!("`{}` without the table; required in it", toml_value(d)),
            (Some(d), _) => toml_value(d),
            (None, true) => "**required**".to_string(),
            (None, false) => "none".to_string(),
        };
        let items = deref(root, format!("{target}/items"));
        let tagged = variants(root, &target);
        let (ty, unit, default_text) =
            if path == "vehicles[]" && name != "airframe" && super::vehicles::PER_VEHICLE.contains(&name.as_str()) {
                // A vehicle's section has the top-level section's keys: documented there once.
                let whole = if name == "payloads" || name == "pushes" {
                    format!("[[{name}]]")
                } else {
                    format!("[{name}]")
                };
                (
                    format!("as the top-level `{whole}`"),
                    String::new(),
                    "the top-level one".to_string(),
                )
            } else if is_table(root, &target) {
                later.push(Pending {
                    key: key.clone(),
                    target: target.clone(),
                    heading: format!("[{key}]"),
                    default: default.clone(),
                    variants: Vec::new(),
                });
                ("table".to_string(), String::new(), String::new())
            } else if !tagged.is_empty() {
                later.push(Pending {
                    key: key.clone(),
                    target: target.clone(),
                    heading: key.clone(),
                    default: None,
                    variants: tagged,
                });
                ("table, one of the kinds below".to_string(), String::new(), default_text)
            } else if target_node.get("type").and_then(Value::as_str) == Some("array")
                && (is_table(root, &items) || !variants(root, &items).is_empty())
            {
                later.push(Pending {
                    key: format!("{key}[]"),
                    target: items.clone(),
                    heading: format!("[[{key}]]"),
                    default: None,
                    variants: variants(root, &items),
                });
                ("array of tables".to_string(), String::new(), default_text)
            } else {
                let unit = unit_of(&key, &meaning);
                let values = enum_values(root, &target);
                if values.iter().any(|(_, d)| !d.is_empty()) {
                    let list: Vec<String> = values.iter().map(|(v, d)| format!("`{v}`: {d}")).collect();
                    meaning = format!("{meaning} {}", list.join("; ")).trim().to_string();
                }
                (type_name(root, &target), unit, default_text)
            };
        let allowed = if ty == "table" {
            String::new()
        } else {
            allowed(root, &key, &target)
        };
        out[index].rows.push(Row {
            key,
            ty,
            unit,
            default: default_text,
            default_value: default.filter(|d| !d.is_null()),
            required_in_table: from_table && required.contains(name),
            allowed,
            meaning,
        });
    }
    for p in later {
        let intro = prose(root.pointer(&p.target).and_then(|n| n.get("description")));
        if p.variants.is_empty() {
            walk(root, &p.target, &p.key, p.heading, intro, p.default.as_ref(), out);
            continue;
        }
        for v in p.variants {
            let variant_intro = prose(root.pointer(&v).and_then(|n| n.get("description")));
            let (tag, value) = tag_of(root, &v).unwrap_or_default();
            let h = format!("{} with {tag} = \"{value}\"", p.heading);
            walk(root, &v, &p.key, h, variant_intro, None, out);
        }
    }
}

/// The sections of the reference for the schema `root`.
pub fn tables(root: &Value) -> Vec<Table> {
    let mut out = Vec::new();
    let intro = prose(root.get("description"));
    walk(root, "", "", "Top level".into(), intro, None, &mut out);
    out
}

/// Every documented key (dotted, `[]` for elements), in reference order.
pub fn keys(root: &Value) -> Vec<String> {
    tables(root).into_iter().flat_map(|t| t.rows).map(|r| r.key).collect()
}

/// The Markdown of `docs/scenario-reference.md` for the schema `root`.
pub fn markdown(root: &Value) -> String {
    let mut s = String::from(
        "# Scenario key reference\n\n\
         <!-- Generated from the scenario types by `quadsim schema --markdown` \
         (sim/core/src/scenario/reference.rs); do not edit by hand. -->\n\n\
         Every key a scenario file accepts, generated from the types the loader reads (the same \
         source as the JSON Schema [`scenario.schema.json`](scenario.schema.json)). Keys are \
         dotted as `--set` takes them; `[]` stands for an element of an array \
         (`--set 'faults.rotor[0].start_s=6'`). Unknown keys are errors. The unit column is the \
         unit the key's name states (`_m_s` is m/s, `_hz` Hz, ...); where a name states none, the \
         meaning says it. \"allowed\" lists the values and the ranges the loader checks (with \
         the constant of `sim/core/src/limits.rs` where one applies); `quadsim check` reports the \
         first violation with its key.\n",
    );
    for t in tables(root) {
        s.push_str(&format!("\n## {}\n\n", t.heading));
        // A doc comment that only names its table (`[rates]`.) says nothing the heading does not.
        let bare = t.intro.trim_end_matches('.').trim_matches('`');
        if !t.intro.is_empty() && bare != t.heading.as_str() {
            s.push_str(&format!("{}\n\n", t.intro));
        }
        if t.rows.is_empty() {
            s.push_str("No keys besides the tag.\n");
            continue;
        }
        s.push_str("| key | type | unit | default | allowed | meaning |\n|---|---|---|---|---|---|\n");
        for r in &t.rows {
            let code = |x: &str| if x.is_empty() { String::new() } else { format!("`{x}`") };
            let default = if r.default.starts_with("**")
                || r.default.starts_with('`')
                || r.default.is_empty()
                || r.default == "none"
            {
                r.default.clone()
            } else {
                code(&r.default)
            };
            s.push_str(&format!(
                "| `{}` | {} | {} | {} | {} | {} |\n",
                r.key, r.ty, r.unit, default, r.allowed, r.meaning
            ));
        }
    }
    s
}

/// [`markdown`] of the scenario schema: the text of `docs/scenario-reference.md`.
pub fn reference_text() -> String {
    markdown(&super::schema())
}

//! The JSON Schema of a scenario file (`quadsim schema`, `docs/scenario.schema.json`),
//! derived from the scenario types (`schemars::JsonSchema`): their serde attributes give the
//! keys, types, tags and defaults, their doc comments the meaning and units. The validator's
//! bounds ([`super::bounds::BOUNDS`]) are added as `minimum` / `maximum`, and `[controller]`
//! comes from the built-in registry ([`quadsim_controllers::schema`]).

use std::borrow::Cow;

use schemars::generate::SchemaSettings;
use schemars::{JsonSchema, Schema, SchemaGenerator, json_schema};
use serde_json::Value;

use super::{ControllerSection, Scenario, bounds};

impl JsonSchema for ControllerSection {
    fn schema_name() -> Cow<'static, str> {
        "ControllerSection".into()
    }

    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        let default_kind = ControllerSection::default().kind;
        quadsim_controllers::schema::controller_schema(generator, &default_kind).unwrap_or_else(|e| {
            // Only reachable if a built-in section lost its schema (a test guards it): keep the
            // table open rather than fail.
            json_schema!({ "type": "object", "description": format!("(schema unavailable: {e})") })
        })
    }
}

/// The schema, JSON Schema draft 7 (the draft taplo / Even Better TOML and most editors read).
pub fn schema() -> Value {
    let generator = SchemaSettings::draft07().into_generator();
    let mut root = generator.into_root_schema_for::<Scenario>();
    root.insert("title".into(), "quadsim scenario".into());
    let mut value = root.to_value();
    bounds::annotate(&mut value);
    value
}

/// [`schema`] as the text of `docs/scenario.schema.json` (pretty JSON, final newline).
pub fn schema_text() -> String {
    let mut text = serde_json::to_string_pretty(&schema()).unwrap_or_default();
    text.push('\n');
    text
}

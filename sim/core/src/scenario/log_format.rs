//! `log.format` and `[log.mcap]`: the files a run's time series is written to. The core only
//! names and checks them; the writers of the formats other than CSV live in the app crate.

use std::borrow::Cow;
use std::fmt;

use schemars::{JsonSchema, Schema, SchemaGenerator, json_schema};
use serde::de::{self, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::check::{Checked, Invalid};

/// One format of the run log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum LogFormat {
    /// `log.csv`: a header row of plain names, then one row of numbers per logged step, each the
    /// shortest text that reads back to the same double (units in `log.columns.json`).
    Csv,
    /// `log.mcap`: typed protobuf messages in the schemas Foxglove and PlotJuggler read (the
    /// state, measurements, references and commands, true faults and health; the vehicle's
    /// pose as transforms; the world as a 3D scene), units in the channel metadata.
    Mcap,
}

impl LogFormat {
    /// The file name of this format in a run folder.
    pub fn file_name(self) -> &'static str {
        match self {
            LogFormat::Csv => "log.csv",
            LogFormat::Mcap => "log.mcap",
        }
    }
}

/// `log.format`: one format (`"csv"`) or a list of distinct ones (`["csv", "mcap"]`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogFormats(Vec<LogFormat>);

impl Default for LogFormats {
    fn default() -> Self {
        Self(vec![LogFormat::Csv])
    }
}

impl LogFormats {
    /// These formats (in the order given).
    pub fn new(formats: Vec<LogFormat>) -> Self {
        Self(formats)
    }

    /// True when `format` is among them.
    pub fn has(&self, format: LogFormat) -> bool {
        self.0.contains(&format)
    }

    /// The formats, in the order given.
    pub fn as_slice(&self) -> &[LogFormat] {
        &self.0
    }

    /// True for the default (CSV only), which scenario files leave out.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

impl Serialize for LogFormats {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.0.as_slice() {
            [one] => one.serialize(s),
            many => many.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for LogFormats {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct OneOrMany;
        impl<'de> Visitor<'de> for OneOrMany {
            type Value = LogFormats;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a log format (\"csv\" or \"mcap\") or a list of them")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<LogFormats, E> {
                LogFormat::deserialize(de::value::StrDeserializer::new(v)).map(|f| LogFormats(vec![f]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<LogFormats, A::Error> {
                let mut formats = Vec::new();
                while let Some(f) = seq.next_element::<LogFormat>()? {
                    formats.push(f);
                }
                Ok(LogFormats(formats))
            }
        }
        d.deserialize_any(OneOrMany)
    }
}

impl JsonSchema for LogFormats {
    fn schema_name() -> Cow<'static, str> {
        "LogFormats".into()
    }

    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        let one = generator.subschema_for::<LogFormat>();
        json_schema!({
            "description": "One log format or a list of distinct ones.",
            "anyOf": [one, { "type": "array", "items": one, "minItems": 1, "uniqueItems": true }]
        })
    }
}

/// Number type of the scalar fields of the MCAP log's messages.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum McapPrecision {
    /// 32-bit floats (7 significant digits; 0.1 mm at 1 km): the plotted series, about a quarter
    /// of the CSV's size. Time `t`, transforms and the scene are always 64-bit.
    #[default]
    F32,
    /// 64-bit floats: every value exactly as in the CSV, about 0.4 of its size.
    F64,
}

/// `[log.mcap]`: how `log.mcap` is written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct McapConfig {
    /// Number type of the scalar fields (`f32` or `f64`).
    pub precision: McapPrecision,
    /// Rate of the vehicle pose transforms (`foxglove.FrameTransform`), Hz; at most the log's
    /// rate (every logged row then has one).
    pub transform_hz: f64,
    /// zstd compression level of the chunks, 1 (fastest) to 19 (smallest).
    pub compression_level: u32,
}

impl Default for McapConfig {
    fn default() -> Self {
        Self {
            precision: McapPrecision::F32,
            transform_hz: 100.0,
            compression_level: 3,
        }
    }
}

impl McapConfig {
    /// True for the defaults, which scenario files leave out.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// Checks `log.format` and `[log.mcap]`.
pub fn check(formats: &LogFormats, mcap: &McapConfig) -> Checked {
    let list = formats.as_slice();
    if list.is_empty() {
        return Err(Invalid::new(
            "log.format",
            "give at least one format (\"csv\" or \"mcap\")",
        ));
    }
    for (i, f) in list.iter().enumerate() {
        if list[..i].contains(f) {
            return Err(Invalid::new(
                "log.format",
                format!("`{}` is listed twice", f.file_name()),
            ));
        }
    }
    let hz = mcap.transform_hz;
    if !(hz.is_finite() && hz > 0.0 && hz <= 10_000.0) {
        return Err(Invalid::new(
            "log.mcap.transform_hz",
            format!("must be in (0, 10000] Hz, got {hz}"),
        ));
    }
    if !(1..=19).contains(&mcap.compression_level) {
        return Err(Invalid::new(
            "log.mcap.compression_level",
            format!("must be from 1 to 19, got {}", mcap.compression_level),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Deserialize, Serialize)]
    struct Holder {
        format: LogFormats,
    }

    #[test]
    fn a_format_is_a_name_or_a_list_and_round_trips() {
        let one: Holder = toml::from_str("format = \"mcap\"").unwrap();
        assert_eq!(one.format.as_slice(), [LogFormat::Mcap]);
        assert_eq!(toml::to_string(&one).unwrap().trim(), "format = \"mcap\"");
        let two: Holder = toml::from_str("format = [\"csv\", \"mcap\"]").unwrap();
        assert_eq!(two.format.as_slice(), [LogFormat::Csv, LogFormat::Mcap]);
        let back: Holder = toml::from_str(&toml::to_string(&two).unwrap()).unwrap();
        assert_eq!(back.format, two.format);
        let bad = toml::from_str::<Holder>("format = \"hdf5\"").unwrap_err().to_string();
        assert!(bad.contains("hdf5") && bad.contains("csv"), "{bad}");
        assert!(toml::from_str::<Holder>("format = 3").is_err());
    }

    #[test]
    fn bad_lists_and_settings_name_their_key() {
        let mcap = McapConfig::default();
        let empty = LogFormats::new(vec![]);
        assert_eq!(check(&empty, &mcap).unwrap_err().key, "log.format");
        let twice = LogFormats::new(vec![LogFormat::Mcap, LogFormat::Mcap]);
        assert!(check(&twice, &mcap).unwrap_err().reason.contains("twice"));
        let ok = LogFormats::default();
        for (hz, level, key) in [
            (f64::NAN, 3, "log.mcap.transform_hz"),
            (0.0, 3, "log.mcap.transform_hz"),
            (100.0, 0, "log.mcap.compression_level"),
            (100.0, 20, "log.mcap.compression_level"),
        ] {
            let m = McapConfig {
                transform_hz: hz,
                compression_level: level,
                ..Default::default()
            };
            assert_eq!(check(&ok, &m).unwrap_err().key, key);
        }
        assert!(check(&ok, &mcap).is_ok());
    }
}

//! Reading a `log.mcap` back into the rows of its vehicles ([`Recording`]s with the CSV log's
//! columns, in its order), for `quadsim render` of a run logged as MCAP and for the tests.
//! Only quadsim's own scalar channels are read (schema `quadsim.*`, whose metadata says which
//! CSV column each field is); the scene and transforms are skipped.

use std::collections::BTreeMap;
use std::path::Path;

use quadsim_core::log::{ColumnInfo, Recording};

use super::{COLUMN_INDEX_KEY, COLUMNS_KEY, proto};
use crate::error::SimError;

/// The error of an MCAP log at `path` that cannot be used, and why.
pub(crate) fn unusable(path: &Path, message: String) -> SimError {
    SimError::RunFile {
        path: path.to_path_buf(),
        what: "MCAP log",
        message,
    }
}

/// The bytes of the MCAP log at `path` (a regular file of at most
/// [`quadsim_core::limits::MAX_LOG_BYTES`]).
pub(crate) fn read_file(path: &Path) -> Result<Vec<u8>, SimError> {
    quadsim_core::files::read_bytes(path, quadsim_core::limits::MAX_LOG_BYTES)
        .map_err(|e| unusable(path, format!("cannot read: {e}")))
}

/// The messages of `bytes` (read from `path`), in file order; a file cut short (no end
/// magic) is read up to its last whole record.
pub(crate) fn messages<'a>(path: &Path, bytes: &'a [u8]) -> Result<mcap::MessageStream<'a>, SimError> {
    let options = enumset::EnumSet::only(mcap::read::Options::IgnoreEndMagic);
    mcap::MessageStream::new_with_options(bytes, options).map_err(|e| unusable(path, e.to_string()))
}

/// One scalar channel of a vehicle.
struct Channel {
    index: Vec<usize>,
    fields: Vec<ColumnInfo>,
    rows: Vec<Vec<f64>>,
}

/// The vehicles' rows of the MCAP log at `path`, by topic prefix (`vehicle` for a one-vehicle
/// run, the vehicle names of a fleet). A file cut short (a killed run: no summary at the end)
/// is read up to its last whole chunk.
pub fn read_mcap(path: &Path) -> Result<BTreeMap<String, Recording>, SimError> {
    let bad = |message: String| unusable(path, message);
    let bytes = read_file(path)?;
    let stream = messages(path, &bytes)?;
    let mut channels: BTreeMap<(String, u16), Channel> = BTreeMap::new();
    let mut values = Vec::new();
    for message in stream {
        let message = match message {
            Ok(m) => m,
            // A file cut while written ends in a partial record: keep what came before it.
            Err(_) => break,
        };
        let ch = &message.channel;
        if !ch.schema.as_ref().is_some_and(|s| s.name.starts_with("quadsim.")) {
            continue;
        }
        let Some((vehicle, _)) = ch.topic.trim_start_matches('/').split_once('/') else {
            continue;
        };
        let key = (vehicle.to_string(), ch.id);
        if !channels.contains_key(&key) {
            let parse = |k: &str| {
                ch.metadata
                    .get(k)
                    .ok_or_else(|| bad(format!("channel {} has no `{k}` metadata", ch.topic)))
            };
            let index: Vec<usize> = serde_json::from_str(parse(COLUMN_INDEX_KEY)?)
                .map_err(|e| bad(format!("channel {}: `{COLUMN_INDEX_KEY}`: {e}", ch.topic)))?;
            let fields: Vec<ColumnInfo> = serde_json::from_str(parse(COLUMNS_KEY)?)
                .map_err(|e| bad(format!("channel {}: `{COLUMNS_KEY}`: {e}", ch.topic)))?;
            if index.len() != fields.len() || index.is_empty() {
                return Err(bad(format!("channel {}: its metadata lists do not match", ch.topic)));
            }
            channels.insert(
                key.clone(),
                Channel {
                    index,
                    fields,
                    rows: Vec::new(),
                },
            );
        }
        let c = channels.get_mut(&key).expect("inserted above");
        proto::decode(&message.data, c.fields.len(), &mut values)
            .map_err(|e| bad(format!("channel {} message {}: {e}", ch.topic, message.sequence)))?;
        c.rows.push(values.clone());
    }
    let mut by_vehicle: BTreeMap<String, Vec<Channel>> = BTreeMap::new();
    for ((vehicle, _), c) in channels {
        by_vehicle.entry(vehicle).or_default().push(c);
    }
    let mut out = BTreeMap::new();
    for (vehicle, chans) in by_vehicle {
        out.insert(
            vehicle.clone(),
            assemble(&chans).map_err(|m| bad(format!("vehicle `{vehicle}`: {m}")))?,
        );
    }
    if out.is_empty() {
        return Err(bad(
            "no quadsim log channels (not a quadsim log, or a run that logged no rows)".into(),
        ));
    }
    Ok(out)
}

/// One vehicle's channels into rows with the CSV's columns (the time from the first channel).
fn assemble(chans: &[Channel]) -> Result<Recording, String> {
    let width = 1 + chans.iter().map(|c| c.index.len() - 1).sum::<usize>();
    let mut names = vec![String::new(); width];
    for c in chans {
        for (&i, f) in c.index.iter().zip(&c.fields) {
            let slot = names
                .get_mut(i)
                .ok_or(format!("column index {i} beyond the {width} columns"))?;
            *slot = f.name.clone();
        }
    }
    if names.iter().any(String::is_empty) {
        return Err("its channels do not cover every column".into());
    }
    let rows = chans.iter().map(|c| c.rows.len()).min().unwrap_or(0);
    let mut rec = Recording::new(names);
    rec.reserve(rows);
    let mut row = vec![0.0; width];
    for k in 0..rows {
        for c in chans {
            for (&i, v) in c.index.iter().zip(&c.rows[k]) {
                row[i] = *v;
            }
        }
        rec.push(&row);
    }
    Ok(rec)
}

//! `quadsim watch RUN_DIR`: a finished run's `log.mcap` served as the live view serves a
//! running one, at a pace. Every channel of the file (the vehicles' topics, transforms, scene)
//! is advertised as written, and its messages are sent in time order.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::hub::{ChannelInfo, Hub};
use super::pacer::{Pace, Pacer};
use crate::error::SimError;
use crate::mcap_log::{messages, read_file, unusable};

/// A message of the file: channel, time (ns), payload.
type Timed = (u32, u64, Vec<u8>);

/// The MCAP file of the run folder `dir`: its own `log.mcap`, or for a fleet vehicle's
/// folder the fleet's.
pub fn mcap_of(dir: &Path) -> Result<PathBuf, SimError> {
    let (file, _) = crate::run_log::mcap_of(dir);
    if file.is_file() {
        return Ok(file);
    }
    Err(unusable(
        &file,
        "the run has no log.mcap: fly it with `--set 'log.format=[\"csv\",\"mcap\"]'` to watch it \
         afterwards"
            .into(),
    ))
}

/// A file's channels and its messages in time order.
#[derive(Debug)]
pub struct Loaded {
    /// The channels, in the order they first appear.
    pub channels: Vec<ChannelInfo>,
    /// The messages: channel, time (ns), payload.
    pub messages: Vec<Timed>,
}

/// Reads `path`'s channels and its messages in time order. A file cut short is read up to
/// its last whole chunk.
pub fn load(path: &Path) -> Result<Loaded, SimError> {
    let bytes = read_file(path)?;
    let stream = messages(path, &bytes)?;
    let mut seen: Vec<u16> = Vec::new();
    let mut channels = Vec::new();
    let mut messages = Vec::new();
    for m in stream {
        let Ok(m) = m else { break };
        let ch = &m.channel;
        if !seen.contains(&ch.id) {
            seen.push(ch.id);
            let (schema_name, schema_encoding, schema): (String, String, Arc<[u8]>) = match &ch.schema {
                Some(s) => (s.name.clone(), s.encoding.clone(), Arc::from(&s.data[..])),
                None => (String::new(), String::new(), Arc::from(&[][..])),
            };
            channels.push(ChannelInfo {
                id: u32::from(ch.id),
                topic: ch.topic.clone(),
                encoding: ch.message_encoding.clone(),
                schema_name,
                schema_encoding,
                schema,
                latched: ch.topic == "/scene",
            });
        }
        messages.push((u32::from(ch.id), m.log_time, m.data.into_owned()));
    }
    if messages.is_empty() {
        return Err(unusable(path, "no messages in it".into()));
    }
    // A fleet's vehicles are written a chunk at a time each: put them on one clock.
    messages.sort_by_key(|m| m.1);
    Ok(Loaded { channels, messages })
}

/// Sends `messages` (from [`load`]) to `hub` at `pace`: latched ones (the scene) first, then
/// the rest at their times. Stops early once `cancel` is set.
pub fn play(messages: &[Timed], hub: &Hub, pace: Pace, cancel: Option<&std::sync::atomic::AtomicBool>) {
    let mut pacer = match pace {
        Pace::Factor(f) => Some(Pacer::new(f)),
        Pace::Max => None,
    };
    for (channel, t, data) in messages {
        if cancel.is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed)) {
            return;
        }
        if let Some(p) = &mut pacer {
            p.wait_for(*t as f64 * 1e-9);
        }
        hub.publish(*channel, *t, data);
        hub.time(*t);
    }
}

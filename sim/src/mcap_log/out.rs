//! [`Outputs`]: where the writer thread's records go: the `log.mcap` file, the live view's
//! hub (`--live`), or both, with one numbering of schemas and channels for all of them.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
#[cfg(feature = "live")]
use std::sync::Arc;

/// A writer-thread result; the error is the message the run reports.
pub(super) type Result2<T> = Result<T, String>;

fn mcap_err(e: mcap::McapError) -> String {
    e.to_string()
}

/// The MCAP file and the ids its writer gave our schemas and channels.
struct FileOut {
    writer: mcap::Writer<BufWriter<File>>,
    /// The file's schema id of our schema `i + 1`.
    schemas: Vec<u16>,
    /// The file's channel id of our channel `i`.
    channels: Vec<u16>,
}

/// A schema as the live view advertises it with its channels.
#[cfg(feature = "live")]
struct LiveSchema {
    name: String,
    encoding: String,
    data: Arc<[u8]>,
}

/// The destinations of the records; see the module documentation.
pub(super) struct Outputs {
    file: Option<FileOut>,
    #[cfg(feature = "live")]
    live: Option<Arc<crate::live::Hub>>,
    #[cfg(feature = "live")]
    schemas: Vec<LiveSchema>,
    schema_count: u16,
    channel_count: u16,
    /// The last time sent to the live view, ns.
    #[cfg(feature = "live")]
    last_time_ns: Option<u64>,
}

/// The live view's clock goes out at most this often, ns of simulation time.
#[cfg(feature = "live")]
const TIME_EVERY_NS: u64 = 10_000_000;

impl Outputs {
    /// Records into `file` (an MCAP writer) and, with the `live` feature, `live`.
    pub(super) fn new(
        file: Option<mcap::Writer<BufWriter<File>>>,
        #[cfg(feature = "live")] live: Option<Arc<crate::live::Hub>>,
    ) -> Self {
        Self {
            file: file.map(|writer| FileOut {
                writer,
                schemas: Vec::new(),
                channels: Vec::new(),
            }),
            #[cfg(feature = "live")]
            live,
            #[cfg(feature = "live")]
            schemas: Vec::new(),
            schema_count: 0,
            channel_count: 0,
            #[cfg(feature = "live")]
            last_time_ns: None,
        }
    }

    /// A metadata record (the file only: the live view has no place for it).
    pub(super) fn metadata(&mut self, name: &str, metadata: BTreeMap<String, String>) -> Result2<()> {
        if let Some(f) = &mut self.file {
            f.writer
                .write_metadata(&mcap::records::Metadata {
                    name: name.into(),
                    metadata,
                })
                .map_err(mcap_err)?;
        }
        Ok(())
    }

    /// A schema; returns its id (from 1).
    pub(super) fn add_schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> Result2<u16> {
        if let Some(f) = &mut self.file {
            let id = f.writer.add_schema(name, encoding, data).map_err(mcap_err)?;
            f.schemas.push(id);
        }
        #[cfg(feature = "live")]
        self.schemas.push(LiveSchema {
            name: name.into(),
            encoding: encoding.into(),
            data: data.into(),
        });
        self.schema_count += 1;
        Ok(self.schema_count)
    }

    /// A channel of schema `schema` (an id of [`Outputs::add_schema`]); returns its id.
    pub(super) fn add_channel(
        &mut self,
        schema: u16,
        topic: &str,
        encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result2<u16> {
        let index = usize::from(schema).checked_sub(1).ok_or("a channel without a schema")?;
        if let Some(f) = &mut self.file {
            let id = f
                .writer
                .add_channel(f.schemas[index], topic, encoding, metadata)
                .map_err(mcap_err)?;
            f.channels.push(id);
        }
        let id = self.channel_count;
        #[cfg(feature = "live")]
        if let Some(hub) = &self.live {
            let s = &self.schemas[index];
            hub.advertise(crate::live::ChannelInfo {
                id: u32::from(id),
                topic: topic.into(),
                encoding: encoding.into(),
                schema_name: s.name.clone(),
                schema_encoding: s.encoding.clone(),
                schema: s.data.clone(),
                latched: topic == "/scene",
            });
        }
        self.channel_count = self.channel_count.checked_add(1).ok_or("too many channels")?;
        Ok(id)
    }

    /// Whether a message on `channel` goes anywhere now: into the file, or to a live view
    /// with a subscriber (a live view nobody watches costs no encoding).
    pub(super) fn wanted(&self, channel: u16) -> bool {
        #[cfg(feature = "live")]
        if self.file.is_none() {
            return self
                .live
                .as_ref()
                .is_some_and(|h| h.has_subscriptions() && h.has_room(u32::from(channel)));
        }
        let _ = channel;
        self.file.is_some()
    }

    /// A message on `channel` at `time_ns` (simulation time).
    pub(super) fn write(&mut self, channel: u16, sequence: u32, time_ns: u64, data: &[u8]) -> Result2<()> {
        if let Some(f) = &mut self.file {
            f.writer
                .write_to_known_channel(
                    &mcap::records::MessageHeader {
                        channel_id: f.channels[usize::from(channel)],
                        sequence,
                        log_time: time_ns,
                        publish_time: time_ns,
                    },
                    data,
                )
                .map_err(mcap_err)?;
        }
        #[cfg(feature = "live")]
        if let Some(hub) = &self.live {
            hub.publish(u32::from(channel), time_ns, data);
        }
        Ok(())
    }

    /// The simulation clock reached `time_ns` (the live view's time; the file has none).
    pub(super) fn time(&mut self, time_ns: u64) {
        #[cfg(feature = "live")]
        if let Some(hub) = &self.live
            && self
                .last_time_ns
                .is_none_or(|last| time_ns >= last.saturating_add(TIME_EVERY_NS))
        {
            self.last_time_ns = Some(time_ns);
            hub.time(time_ns);
        }
        #[cfg(not(feature = "live"))]
        let _ = time_ns;
    }

    /// Writes the file's summary and closes it.
    pub(super) fn finish(self) -> Result2<()> {
        if let Some(mut f) = self.file {
            f.writer.finish().map_err(mcap_err)?;
            use std::io::Write as _;
            f.writer.into_inner().flush().map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

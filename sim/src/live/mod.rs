//! The live view: a run's messages (the same ones as `log.mcap`: the vehicles' topics, their
//! transforms, the 3D scene) served over the Foxglove WebSocket protocol while it flies
//! (`quadsim run … --live`), or a finished run's (`quadsim watch RUN_DIR`).
//!
//! - [`hub`]: the channels and one bounded, drop-oldest queue per client; the MCAP writer
//!   thread publishes into it and never waits.
//! - [`server`]: the WebSocket server (a thread per connection, with limits on connections,
//!   handshake time, client message size and stalls).
//! - [`protocol`]: the protocol's messages.
//! - [`pacer`]: real time or a factor, as a row sink; nothing simulated reads a clock, so the
//!   run's results are the same with or without the live view, at any pace.
//! - [`watch`]: replaying a finished run's `log.mcap`.

pub mod hub;
pub mod pacer;
pub mod protocol;
pub mod server;
pub mod watch;

pub use hub::{ChannelInfo, Hub, HubStats};
pub use pacer::{Pace, Pacer};
pub use server::Server;

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use crate::error::Error;

/// The default address of the live view (loopback only).
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";
/// The default most connections at once.
pub const DEFAULT_MAX_CLIENTS: usize = 16;
/// The greatest `max_clients`.
pub const MAX_MAX_CLIENTS: usize = 1024;
/// The longest `wait_s`, s.
pub const MAX_WAIT_S: f64 = 86_400.0;

/// How the live view is served.
#[derive(Debug, Clone, Copy)]
pub struct LiveOptions {
    /// Where to listen.
    pub addr: SocketAddr,
    /// The most connections at once.
    pub max_clients: usize,
    /// The pace of the run.
    pub pace: Pace,
    /// Before the first row, wait up to this long for a viewer to subscribe (0: never wait).
    pub wait_s: f64,
}

/// A live view being served; see the module documentation.
#[derive(Debug)]
pub struct Live {
    hub: Arc<Hub>,
    server: Server,
    options: LiveOptions,
}

impl Live {
    /// Checks `options` and starts the server.
    pub fn start(options: LiveOptions) -> Result<Live, Error> {
        let bad = |option: &str, reason: String| Error::Option {
            option: option.into(),
            reason,
        };
        if !(1..=MAX_MAX_CLIENTS).contains(&options.max_clients) {
            return Err(bad(
                "--live-max-clients",
                format!("give 1 to {MAX_MAX_CLIENTS}, got {}", options.max_clients),
            ));
        }
        if !(options.wait_s.is_finite() && (0.0..=MAX_WAIT_S).contains(&options.wait_s)) {
            return Err(bad(
                "--live-wait",
                format!("give 0 to {MAX_WAIT_S} s, got {}", options.wait_s),
            ));
        }
        let hub = Arc::new(Hub::new(&format!("quadsim {}", env!("CARGO_PKG_VERSION"))));
        let server = Server::bind(options.addr, options.max_clients, hub.clone())
            .map_err(|e| bad("--live-addr", format!("cannot listen on {}: {e}", options.addr)))?;
        Ok(Live { hub, server, options })
    }

    /// The hub the run's messages go to.
    pub fn hub(&self) -> Arc<Hub> {
        self.hub.clone()
    }

    /// The address clients connect to, as a URL.
    pub fn url(&self) -> String {
        format!("ws://{}", self.server.addr())
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.server.addr()
    }

    /// Its options.
    pub fn options(&self) -> &LiveOptions {
        &self.options
    }

    /// The pacing sink of a run (`None` at `Pace::Max` without a wait), for the first vehicle.
    pub fn pacer(&self) -> Option<LivePacer> {
        let pacer = match self.options.pace {
            Pace::Factor(f) => Some(Pacer::new(f)),
            Pace::Max => None,
        };
        (pacer.is_some() || self.options.wait_s > 0.0).then(|| LivePacer {
            pacer,
            wait: Duration::from_secs_f64(self.options.wait_s),
            hub: Some(self.hub.clone()),
        })
    }

    /// Ends the view: clients get what is queued for them (a few seconds at most), then
    /// every connection closes. Returns what it counted.
    pub fn finish(self) -> LiveStats {
        let hub = self.hub.stats();
        let connections = self.server.stats.clone();
        self.server.shutdown();
        let n = |a: &std::sync::atomic::AtomicU64| a.load(std::sync::atomic::Ordering::Relaxed);
        LiveStats {
            published: hub.published,
            dropped: hub.dropped,
            served: n(&connections.served),
            refused: n(&connections.refused),
            closed: n(&connections.failed),
        }
    }
}

/// What a live view counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LiveStats {
    /// Messages published.
    pub published: u64,
    /// Messages lost from slow clients' queues.
    pub dropped: u64,
    /// Connections served (handshakes that succeeded).
    pub served: u64,
    /// Connections closed at once because the most clients were connected.
    pub refused: u64,
    /// Connections closed for a bad or slow handshake, an oversized or bad frame, or a stall.
    pub closed: u64,
}

impl std::fmt::Display for LiveStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} messages published, {} dropped from slow clients' queues; connections: {} served, \
             {} refused, {} closed for misbehaviour",
            self.published, self.dropped, self.served, self.refused, self.closed
        )
    }
}

/// The run's pacer with the optional wait for a first viewer before the first row (in
/// [`RowSink::columns`](crate::runner::RowSink::columns): it is the last sink of the first
/// vehicle).
#[derive(Debug)]
pub struct LivePacer {
    pacer: Option<Pacer>,
    wait: Duration,
    /// Set until the wait is over.
    hub: Option<Arc<Hub>>,
}

impl crate::runner::RowSink for LivePacer {
    fn columns(&mut self, columns: &[String]) -> Result<(), crate::error::SimError> {
        // The last sink: the logs before it have advertised their channels, and no row has
        // gone yet.
        if let Some(hub) = self.hub.take()
            && !self.wait.is_zero()
        {
            hub.wait_for_subscriber(self.wait);
        }
        match &mut self.pacer {
            Some(p) => p.columns(columns),
            None => Ok(()),
        }
    }

    fn row(&mut self, row: &[f64]) -> Result<(), crate::error::SimError> {
        match &mut self.pacer {
            Some(p) => p.row(row),
            None => Ok(()),
        }
    }
}

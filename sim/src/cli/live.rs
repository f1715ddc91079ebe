//! The live view's options (`quadsim run … --live`) and `quadsim watch RUN_DIR`.

use std::net::SocketAddr;
use std::path::Path;
use std::sync::atomic::AtomicBool;

use crate::error::Error;
use crate::live::{self, Live, LiveOptions, Pace};

/// Where and how fast the live view serves.
#[derive(clap::Args, Debug, Clone)]
pub struct ServeArgs {
    /// Address of the live view, IP:PORT (loopback unless another address is named here;
    /// port 0 picks a free port).
    #[arg(long, default_value = live::DEFAULT_ADDR, value_name = "IP:PORT")]
    pub live_addr: SocketAddr,
    /// Pace: simulated seconds per wall second (1 = real time), or `max` (as fast as it goes).
    #[arg(long, default_value = "1", value_name = "FACTOR|max")]
    pub pace: Pace,
    /// Wait up to this long for a viewer to subscribe before starting (0: never wait).
    #[arg(long, default_value_t = 0.0, value_name = "SECONDS")]
    pub live_wait: f64,
    /// The most connections at once (the ones beyond are closed).
    #[arg(long, default_value_t = live::DEFAULT_MAX_CLIENTS, value_name = "N")]
    pub live_max_clients: usize,
}

impl ServeArgs {
    /// Checks the options and starts the server; prints the address to connect to.
    pub fn start(&self) -> Result<Live, Error> {
        let live = Live::start(LiveOptions {
            addr: self.live_addr,
            max_clients: self.live_max_clients,
            pace: self.pace,
            wait_s: self.live_wait,
        })?;
        eprintln!(
            "live: {} (Foxglove: Open connection > Foxglove WebSocket; pace {})",
            live.url(),
            match self.pace {
                Pace::Factor(f) => format!("{f}x real time"),
                Pace::Max => "max".into(),
            }
        );
        Ok(live)
    }
}

/// `--live` and its options.
#[derive(clap::Args, Debug, Clone)]
pub struct LiveArgs {
    /// Serve the run over the Foxglove WebSocket protocol while it flies (the messages of
    /// `log.mcap`, whatever `log.format` says; the results are the same as without it).
    #[arg(long)]
    pub live: bool,
    #[command(flatten)]
    pub serve: ServeArgs,
}

impl LiveArgs {
    /// The live view, when asked for.
    pub fn start(&self) -> Result<Option<Live>, Error> {
        self.live.then(|| self.serve.start()).transpose()
    }
}

/// Ends a live view and says what it served.
pub fn finish(live: Live) {
    eprintln!("live: {}", live.finish());
}

/// `quadsim watch`: serves the run folder `dir`'s `log.mcap` at the pace of `args`.
pub fn watch(dir: &Path, args: &ServeArgs, cancel: &AtomicBool) -> Result<(), Error> {
    let path = live::watch::mcap_of(dir)?;
    let loaded = live::watch::load(&path)?;
    let live = args.start()?;
    let hub = live.hub();
    // Every channel in one advertisement: a viewer subscribes to all it wants at once.
    hub.advertise_all(loaded.channels);
    let messages = loaded.messages;
    if args.live_wait > 0.0 {
        hub.wait_for_subscriber(std::time::Duration::from_secs_f64(args.live_wait));
    }
    let span_s = messages.last().map_or(0.0, |m| m.1 as f64 * 1e-9);
    eprintln!("watch: {} ({} messages, {span_s:.2} s)", path.display(), messages.len());
    live::watch::play(&messages, &hub, args.pace, Some(cancel));
    finish(live);
    Ok(())
}

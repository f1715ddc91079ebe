//! [`Server`]: the live view's WebSocket server, synchronous, a thread per connection.
//!
//! Guards, so that no client can stall, slow or crash the run:
//! - at most `max_clients` connections at once (a handshake counts): the ones beyond are
//!   closed as soon as they are accepted;
//! - a handshake must finish within [`HANDSHAKE`]; garbage instead of one closes the connection;
//! - a client's message or frame above [`MAX_CLIENT_MESSAGE_BYTES`] closes it;
//! - a client that stops reading fills its socket, then its queue in the [`Hub`] loses its
//!   oldest messages; one whose socket has taken nothing for [`STALL`] is closed.
//!
//! The simulation never waits for any of these threads: it only hands its messages to the
//! hub (see [`super::hub`]).

use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use tungstenite::handshake::server::{ErrorResponse, Request, Response};
use tungstenite::protocol::WebSocketConfig;
use tungstenite::{Message, WebSocket};

use super::hub::{Client, Hub, Outgoing};
use super::protocol::{self, ClientOp, SUBPROTOCOL};

/// The longest a handshake may take.
pub const HANDSHAKE: Duration = Duration::from_secs(5);
/// The largest message or frame a client may send, bytes.
pub const MAX_CLIENT_MESSAGE_BYTES: usize = 1 << 20;
/// A client whose socket takes nothing for this long is closed.
pub const STALL: Duration = Duration::from_secs(10);
/// How long a client thread waits for input before it looks at its queue.
const POLL: Duration = Duration::from_millis(5);
/// Bytes tungstenite may hold for a client beyond what its socket took.
const WRITE_BUFFER_MAX: usize = 8 << 20;
/// How long [`Server::shutdown`] lets clients take what is queued for them.
const DRAIN: Duration = Duration::from_secs(3);

/// Counters of a server's connections.
#[derive(Debug, Default)]
pub struct ConnectionStats {
    /// Connections served (handshakes that succeeded).
    pub served: AtomicU64,
    /// Connections closed at once because `max_clients` were open.
    pub refused: AtomicU64,
    /// Connections closed for a bad or slow handshake, an oversized or bad frame, or a stall.
    pub failed: AtomicU64,
}

/// A running server; see the module documentation.
#[derive(Debug)]
pub struct Server {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    active: Arc<AtomicUsize>,
    accept: Option<JoinHandle<()>>,
    hub: Arc<Hub>,
    /// Its connection counters.
    pub stats: Arc<ConnectionStats>,
}

/// Decrements the connection count when a client thread ends.
struct Active(Arc<AtomicUsize>);

impl Drop for Active {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

impl Server {
    /// Binds `addr` (port 0: a free port) and starts accepting clients of `hub`.
    pub fn bind(addr: SocketAddr, max_clients: usize, hub: Arc<Hub>) -> io::Result<Server> {
        let listener = TcpListener::bind(addr)?;
        let addr = listener.local_addr()?;
        let stop = Arc::new(AtomicBool::new(false));
        let active = Arc::new(AtomicUsize::new(0));
        let stats = Arc::new(ConnectionStats::default());
        let accept = {
            let (stop, active, stats, hub) = (stop.clone(), active.clone(), stats.clone(), hub.clone());
            std::thread::Builder::new()
                .name("live-accept".into())
                .spawn(move || accept_loop(&listener, max_clients, &stop, &active, &stats, &hub))?
        };
        Ok(Server {
            addr,
            stop,
            active,
            accept: Some(accept),
            hub,
            stats,
        })
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Connections open now (handshakes included).
    pub fn connections(&self) -> usize {
        self.active.load(Ordering::SeqCst)
    }

    /// Closes the hub, lets the clients take what is queued for them (a few seconds at most),
    /// then stops accepting.
    pub fn shutdown(mut self) {
        self.stop_now(DRAIN);
    }

    fn stop_now(&mut self, drain: Duration) {
        self.hub.close();
        let until = Instant::now() + drain;
        while self.active.load(Ordering::SeqCst) > 0 && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(10));
        }
        self.stop.store(true, Ordering::SeqCst);
        // Wake the accept loop.
        let _ = TcpStream::connect_timeout(&self.addr, Duration::from_millis(200));
        if let Some(t) = self.accept.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if self.accept.is_some() {
            self.stop_now(Duration::ZERO);
        }
    }
}

fn accept_loop(
    listener: &TcpListener,
    max_clients: usize,
    stop: &AtomicBool,
    active: &Arc<AtomicUsize>,
    stats: &Arc<ConnectionStats>,
    hub: &Arc<Hub>,
) {
    for stream in listener.incoming() {
        if stop.load(Ordering::SeqCst) {
            break;
        }
        let Ok(stream) = stream else {
            // Out of descriptors or a connection reset before accept: wait a little.
            std::thread::sleep(Duration::from_millis(20));
            continue;
        };
        if active.load(Ordering::SeqCst) >= max_clients {
            stats.refused.fetch_add(1, Ordering::Relaxed);
            drop(stream);
            continue;
        }
        active.fetch_add(1, Ordering::SeqCst);
        let guard = Active(active.clone());
        let (hub, stats) = (hub.clone(), stats.clone());
        // A failed spawn drops the closure, and with it the guard.
        let _ = std::thread::Builder::new().name("live-client".into()).spawn(move || {
            let _guard = guard;
            if serve(stream, &hub, &stats).is_err() {
                stats.failed.fetch_add(1, Ordering::Relaxed);
            }
        });
    }
}

/// A connection whose reads give up after a deadline (the handshake's), and otherwise pass a
/// timeout (the poll) through as `WouldBlock`.
struct Conn {
    stream: TcpStream,
    until: Option<Instant>,
}

fn would_block(e: &io::Error) -> bool {
    matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut)
}

impl Read for Conn {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        loop {
            match self.stream.read(buf) {
                Err(e) if would_block(&e) => match self.until {
                    Some(u) if Instant::now() < u => continue,
                    Some(_) => return Err(io::Error::new(io::ErrorKind::TimedOut, "handshake too slow")),
                    None => return Err(io::Error::from(io::ErrorKind::WouldBlock)),
                },
                r => return r,
            }
        }
    }
}

impl Write for Conn {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.stream.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.stream.flush()
    }
}

/// Picks the Foxglove subprotocol when the client offers it.
#[allow(clippy::result_large_err)] // tungstenite's callback signature
fn choose_subprotocol(req: &Request, mut resp: Response) -> Result<Response, ErrorResponse> {
    let offered = req
        .headers()
        .get_all("sec-websocket-protocol")
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|p| p.trim() == SUBPROTOCOL);
    if offered {
        resp.headers_mut().insert(
            "sec-websocket-protocol",
            tungstenite::http::HeaderValue::from_static(SUBPROTOCOL),
        );
    }
    Ok(resp)
}

fn config() -> WebSocketConfig {
    WebSocketConfig::default()
        .max_message_size(Some(MAX_CLIENT_MESSAGE_BYTES))
        .max_frame_size(Some(MAX_CLIENT_MESSAGE_BYTES))
        .max_write_buffer_size(WRITE_BUFFER_MAX)
}

/// One connection, from its handshake to its end; the reason it ended badly.
fn serve(stream: TcpStream, hub: &Hub, stats: &ConnectionStats) -> Result<(), String> {
    let _ = stream.set_nodelay(true);
    stream.set_read_timeout(Some(POLL)).map_err(|e| e.to_string())?;
    stream
        .set_write_timeout(Some(Duration::from_secs(1)))
        .map_err(|e| e.to_string())?;
    let conn = Conn {
        stream,
        until: Some(Instant::now() + HANDSHAKE),
    };
    let mut ws = tungstenite::accept_hdr_with_config(conn, choose_subprotocol, Some(config()))
        .map_err(|e| format!("handshake: {e}"))?;
    ws.get_mut().until = None;
    stats.served.fetch_add(1, Ordering::Relaxed);
    let client = hub.join();
    let result = session(&mut ws, hub, &client);
    hub.leave(&client);
    let _ = ws.close(None);
    let _ = ws.flush();
    result
}

/// Why a session ends.
enum End {
    /// The client closed, or the hub did and everything went out.
    Done,
    /// An error on the connection.
    Failed(String),
}

fn session(ws: &mut WebSocket<Conn>, hub: &Hub, client: &Client) -> Result<(), String> {
    let mut stalled_since: Option<Instant> = None;
    loop {
        match ws.read() {
            Ok(Message::Text(text)) => reply(ws, hub, client, text.as_str()),
            Ok(Message::Binary(_)) => send_status(ws, 1, "this server takes no client messages"),
            Ok(Message::Close(_)) => return Ok(()),
            Ok(_) => {}
            Err(tungstenite::Error::Io(e)) if would_block(&e) => {}
            Err(tungstenite::Error::ConnectionClosed | tungstenite::Error::AlreadyClosed) => return Ok(()),
            Err(e) => return Err(e.to_string()),
        }
        if let Some(since) = stalled_since {
            // The socket took nothing last time: only try to get rid of what is buffered; the
            // hub's queue meanwhile loses its oldest messages.
            match ws.flush() {
                Ok(()) => stalled_since = None,
                Err(tungstenite::Error::Io(e)) if would_block(&e) => {
                    if since.elapsed() > STALL {
                        return Err("the client took nothing for too long".into());
                    }
                    continue;
                }
                Err(e) => return Err(e.to_string()),
            }
        }
        let Some(batch) = client.take(Duration::ZERO) else {
            return Ok(());
        };
        if batch.is_empty() {
            continue;
        }
        match send(ws, batch) {
            Ok(()) => {}
            Err(End::Done) => return Ok(()),
            Err(End::Failed(e)) if e == "stall" => stalled_since = Some(Instant::now()),
            Err(End::Failed(e)) => return Err(e),
        }
    }
}

fn send(ws: &mut WebSocket<Conn>, batch: Vec<Outgoing>) -> Result<(), End> {
    let stall = |e: tungstenite::Error| match e {
        tungstenite::Error::Io(e) if would_block(&e) => End::Failed("stall".into()),
        tungstenite::Error::WriteBufferFull(_) => End::Failed("stall".into()),
        tungstenite::Error::ConnectionClosed | tungstenite::Error::AlreadyClosed => End::Done,
        e => End::Failed(e.to_string()),
    };
    for m in batch {
        let frame = match m {
            Outgoing::Text(t) => Message::text(t.to_string()),
            Outgoing::Data(sub, t, p) => Message::binary(protocol::message_data(sub, t, &p)),
            Outgoing::Time(t) => Message::binary(protocol::time(t)),
        };
        ws.write(frame).map_err(stall)?;
    }
    ws.flush().map_err(stall)
}

fn send_status(ws: &mut WebSocket<Conn>, level: u8, message: &str) {
    let _ = ws.write(Message::text(protocol::status(level, message)));
}

fn reply(ws: &mut WebSocket<Conn>, hub: &Hub, client: &Client, text: &str) {
    match protocol::parse(text) {
        Ok(ClientOp::Subscribe(subs)) => {
            for (id, channel) in subs {
                if let Err(e) = hub.subscribe(client, id, channel) {
                    send_status(ws, 1, &e);
                }
            }
        }
        Ok(ClientOp::Unsubscribe(ids)) => {
            for id in ids {
                hub.unsubscribe(client, id);
            }
        }
        Err(e) => send_status(ws, 1, &e),
    }
}

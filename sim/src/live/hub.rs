//! [`Hub`]: the channels of the live view and one bounded queue per connected client.
//!
//! The writer thread publishes into the hub and never waits: a message goes into the queue of
//! each client subscribed to its channel, and a full queue loses its oldest message (counted).
//! The client threads ([`super::server`]) empty their own queues onto their sockets. So a
//! client that never reads costs the run at most a queue's memory, and nothing of its time.

use std::collections::{BTreeMap, VecDeque};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::Duration;

use super::protocol;

/// The most messages waiting for one client.
pub const QUEUE_MESSAGES: usize = 4096;
/// The most bytes waiting for one client.
pub const QUEUE_BYTES: usize = 32 << 20;
/// [`Hub::wait_for_subscriber`] waits this long after the last subscription.
pub const SUBSCRIPTIONS_SETTLE: Duration = Duration::from_millis(300);
/// Time messages are sent at most this often, ns of simulation time.
const TIME_EVERY_NS: u64 = 10_000_000;

/// A channel as the live view advertises it.
#[derive(Debug, Clone)]
pub struct ChannelInfo {
    /// Its id in the protocol.
    pub id: u32,
    /// Its topic (`/vehicle/state`, ...).
    pub topic: String,
    /// Message encoding (`protobuf`).
    pub encoding: String,
    /// Schema name (`quadsim.State`, `foxglove.SceneUpdate`, ...).
    pub schema_name: String,
    /// Schema encoding (`protobuf`: the schema is a `FileDescriptorSet`).
    pub schema_encoding: String,
    /// The schema's bytes.
    pub schema: Arc<[u8]>,
    /// Whether a late subscriber receives every message sent so far (the `/scene`, written
    /// once at the start).
    pub latched: bool,
}

/// What a client thread sends next.
#[derive(Debug, Clone)]
pub enum Outgoing {
    /// A JSON message.
    Text(Arc<str>),
    /// A message of a subscription: its id, the simulation time in ns, the payload.
    Data(u32, u64, Arc<[u8]>),
    /// The simulation clock, ns.
    Time(u64),
}

impl Outgoing {
    fn bytes(&self) -> usize {
        match self {
            Outgoing::Text(t) => t.len(),
            Outgoing::Data(_, _, p) => p.len() + 13,
            Outgoing::Time(_) => 9,
        }
    }
}

/// A client's queue and subscriptions.
#[derive(Debug, Default)]
struct ClientState {
    /// Subscription id -> channel id.
    subscriptions: BTreeMap<u32, u32>,
    queue: VecDeque<Outgoing>,
    queued_bytes: usize,
    closed: bool,
}

impl ClientState {
    fn push(&mut self, m: Outgoing, dropped: &AtomicU64) {
        self.queued_bytes += m.bytes();
        self.queue.push_back(m);
        while self.queue.len() > QUEUE_MESSAGES || self.queued_bytes > QUEUE_BYTES {
            // The oldest message that is not the last one goes (a single message above the
            // byte bound still goes out).
            let Some(old) = self.queue.pop_front() else { break };
            self.queued_bytes -= old.bytes();
            dropped.fetch_add(1, Ordering::Relaxed);
            if self.queue.len() <= 1 {
                break;
            }
        }
    }

    fn subscription_of(&self, channel: u32) -> Option<u32> {
        self.subscriptions
            .iter()
            .find_map(|(&sub, &ch)| (ch == channel).then_some(sub))
    }
}

/// One connected client, shared by the hub and its thread.
#[derive(Debug, Default)]
pub struct Client {
    state: Mutex<ClientState>,
    ready: Condvar,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl Client {
    /// Waits up to `timeout` for something to send, then takes all of it. Returns `None` once
    /// the hub is closed and the queue empty.
    pub fn take(&self, timeout: Duration) -> Option<Vec<Outgoing>> {
        let mut s = lock(&self.state);
        if s.queue.is_empty() && !s.closed {
            s = self
                .ready
                .wait_timeout(s, timeout)
                .unwrap_or_else(std::sync::PoisonError::into_inner)
                .0;
        }
        if s.queue.is_empty() && s.closed {
            return None;
        }
        s.queued_bytes = 0;
        Some(s.queue.drain(..).collect())
    }

    /// Whether the hub has closed (the run is over).
    pub fn closed(&self) -> bool {
        lock(&self.state).closed
    }
}

/// The hub's channels, latched messages and clients.
#[derive(Debug, Default)]
struct Inner {
    channels: Vec<ChannelInfo>,
    /// The messages of latched channels so far: (channel, time ns, payload).
    latched: Vec<(u32, u64, Arc<[u8]>)>,
    clients: Vec<Arc<Client>>,
    last_time_ns: Option<u64>,
    subscribed: bool,
    /// When the last subscription came.
    last_subscribe: Option<std::time::Instant>,
    closed: bool,
}

/// The live view's channels and clients; see the module documentation.
#[derive(Debug)]
pub struct Hub {
    inner: Mutex<Inner>,
    subscribed: Condvar,
    name: String,
    /// Messages lost because a client's queue was full.
    dropped: AtomicU64,
    /// Messages published.
    published: AtomicU64,
    /// Subscriptions open now, over all clients.
    subscriptions: AtomicUsize,
}

/// What the hub counted over a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HubStats {
    /// Messages published.
    pub published: u64,
    /// Messages a full client queue lost.
    pub dropped: u64,
}

impl Hub {
    /// An empty hub; `name` is the server's name in its `serverInfo`.
    pub fn new(name: &str) -> Self {
        Self {
            inner: Mutex::new(Inner::default()),
            subscribed: Condvar::new(),
            name: name.into(),
            dropped: AtomicU64::new(0),
            published: AtomicU64::new(0),
            subscriptions: AtomicUsize::new(0),
        }
    }

    /// Counters so far.
    pub fn stats(&self) -> HubStats {
        HubStats {
            published: self.published.load(Ordering::Relaxed),
            dropped: self.dropped.load(Ordering::Relaxed),
        }
    }

    /// Whether any client subscribes to anything now.
    pub fn has_subscriptions(&self) -> bool {
        self.subscriptions.load(Ordering::Relaxed) > 0
    }

    /// Whether a message on `channel` would reach a client now: some client subscribed to it
    /// has room in its queue. When every subscriber's queue is full, a message published now
    /// would only push out an older one, so a view without a file skips encoding it (it counts
    /// as dropped).
    pub fn has_room(&self, channel: u32) -> bool {
        let inner = lock(&self.inner);
        let mut subscribed = false;
        for c in &inner.clients {
            let s = lock(&c.state);
            if s.subscription_of(channel).is_some() {
                if s.queue.len() < QUEUE_MESSAGES && s.queued_bytes < QUEUE_BYTES {
                    return true;
                }
                subscribed = true;
            }
        }
        if subscribed {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
        false
    }

    /// A new channel, advertised to every client.
    pub fn advertise(&self, channel: ChannelInfo) {
        self.advertise_all(vec![channel]);
    }

    /// New channels, advertised to every client in one message.
    pub fn advertise_all(&self, channels: Vec<ChannelInfo>) {
        if channels.is_empty() {
            return;
        }
        let mut inner = lock(&self.inner);
        let text: Arc<str> = protocol::advertise(&channels).into();
        for c in &inner.clients {
            lock(&c.state).push(Outgoing::Text(text.clone()), &self.dropped);
            c.ready.notify_one();
        }
        inner.channels.extend(channels);
    }

    /// A message on `channel` at `time_ns`, queued for every client subscribed to it.
    pub fn publish(&self, channel: u32, time_ns: u64, data: &[u8]) {
        self.published.fetch_add(1, Ordering::Relaxed);
        let mut inner = lock(&self.inner);
        let latched = inner.channels.iter().any(|c| c.id == channel && c.latched);
        let mut payload: Option<Arc<[u8]>> = None;
        if latched {
            let p: Arc<[u8]> = data.into();
            inner.latched.push((channel, time_ns, p.clone()));
            payload = Some(p);
        }
        for c in &inner.clients {
            let mut s = lock(&c.state);
            if let Some(sub) = s.subscription_of(channel) {
                let p = payload.get_or_insert_with(|| data.into()).clone();
                // No wake-up: client threads look at their queue every few ms.
                s.push(Outgoing::Data(sub, time_ns, p), &self.dropped);
            }
        }
    }

    /// The simulation clock, sent to every client at most every 10 ms of simulation time.
    pub fn time(&self, time_ns: u64) {
        let mut inner = lock(&self.inner);
        if inner
            .last_time_ns
            .is_some_and(|last| time_ns < last.saturating_add(TIME_EVERY_NS))
        {
            return;
        }
        inner.last_time_ns = Some(time_ns);
        for c in &inner.clients {
            lock(&c.state).push(Outgoing::Time(time_ns), &self.dropped);
        }
    }

    /// A new client: it is sent the server's info and every channel so far.
    pub fn join(&self) -> Arc<Client> {
        let mut inner = lock(&self.inner);
        let client = Arc::new(Client::default());
        {
            let mut s = lock(&client.state);
            s.push(Outgoing::Text(protocol::server_info(&self.name).into()), &self.dropped);
            if !inner.channels.is_empty() {
                s.push(
                    Outgoing::Text(protocol::advertise(&inner.channels).into()),
                    &self.dropped,
                );
            }
            if let Some(t) = inner.last_time_ns {
                s.push(Outgoing::Time(t), &self.dropped);
            }
            s.closed = inner.closed;
        }
        inner.clients.push(client.clone());
        client
    }

    /// A client went away.
    pub fn leave(&self, client: &Arc<Client>) {
        lock(&self.inner).clients.retain(|c| !Arc::ptr_eq(c, client));
        let mut s = lock(&client.state);
        self.subscriptions.fetch_sub(s.subscriptions.len(), Ordering::Relaxed);
        s.subscriptions.clear();
    }

    /// `client` subscribes to `channel` as `subscription`; the reason when it cannot.
    pub fn subscribe(&self, client: &Client, subscription: u32, channel: u32) -> Result<(), String> {
        let mut inner = lock(&self.inner);
        if !inner.channels.iter().any(|c| c.id == channel) {
            return Err(format!("no channel {channel}"));
        }
        let mut s = lock(&client.state);
        if s.subscriptions.contains_key(&subscription) {
            return Err(format!("subscription id {subscription} is in use"));
        }
        if s.subscription_of(channel).is_some() {
            return Err(format!("channel {channel} is already subscribed"));
        }
        s.subscriptions.insert(subscription, channel);
        self.subscriptions.fetch_add(1, Ordering::Relaxed);
        for (ch, t, p) in &inner.latched {
            if *ch == channel {
                s.push(Outgoing::Data(subscription, *t, p.clone()), &self.dropped);
            }
        }
        drop(s);
        client.ready.notify_one();
        inner.subscribed = true;
        inner.last_subscribe = Some(std::time::Instant::now());
        self.subscribed.notify_all();
        Ok(())
    }

    /// `client` ends `subscription` (unknown ids are ignored, as the protocol allows).
    pub fn unsubscribe(&self, client: &Client, subscription: u32) {
        if lock(&client.state).subscriptions.remove(&subscription).is_some() {
            self.subscriptions.fetch_sub(1, Ordering::Relaxed);
        }
    }

    /// Waits up to `timeout` for a first subscription by any client, then until no new
    /// subscription has come for [`SUBSCRIPTIONS_SETTLE`] (a viewer subscribes to its topics
    /// one message after another); whether there was one.
    pub fn wait_for_subscriber(&self, timeout: Duration) -> bool {
        let until = std::time::Instant::now() + timeout;
        let mut inner = lock(&self.inner);
        loop {
            let now = std::time::Instant::now();
            if inner.closed || now >= until {
                return inner.subscribed;
            }
            let wait = match inner.last_subscribe {
                Some(last) if now >= last + SUBSCRIPTIONS_SETTLE => return true,
                Some(last) => last + SUBSCRIPTIONS_SETTLE - now,
                None => until - now,
            };
            inner = self
                .subscribed
                .wait_timeout(inner, wait.min(until - now))
                .unwrap_or_else(std::sync::PoisonError::into_inner)
                .0;
        }
    }

    /// The run is over: clients send what they have queued, then close.
    pub fn close(&self) {
        let mut inner = lock(&self.inner);
        inner.closed = true;
        for c in &inner.clients {
            lock(&c.state).closed = true;
            c.ready.notify_one();
        }
        self.subscribed.notify_all();
    }

    /// Whether [`Hub::close`] was called.
    pub fn is_closed(&self) -> bool {
        lock(&self.inner).closed
    }

    /// The number of connected clients.
    pub fn clients(&self) -> usize {
        lock(&self.inner).clients.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(id: u32, latched: bool) -> ChannelInfo {
        ChannelInfo {
            id,
            topic: format!("/t{id}"),
            encoding: "protobuf".into(),
            schema_name: "x.Y".into(),
            schema_encoding: "protobuf".into(),
            schema: Arc::from(&b"abc"[..]),
            latched,
        }
    }

    #[test]
    fn a_channel_has_room_while_a_subscriber_s_queue_is_not_full() {
        let hub = Hub::new("test");
        hub.advertise(channel(0, false));
        hub.advertise(channel(1, false));
        let c = hub.join();
        c.take(Duration::ZERO).unwrap();
        assert!(!hub.has_room(0), "nobody subscribed");
        hub.subscribe(&c, 1, 0).unwrap();
        for i in 0..QUEUE_MESSAGES as u64 {
            assert!(hub.has_room(0), "message {i}");
            hub.publish(0, i, b"x");
        }
        assert!(!hub.has_room(0), "the queue is full");
        assert!(!hub.has_room(1), "channel 1 has no subscriber");
        let dropped = hub.stats().dropped;
        assert_eq!(dropped, 1, "a refusal to a full subscriber counts as a dropped message");
        assert_eq!(c.take(Duration::ZERO).unwrap().len(), QUEUE_MESSAGES);
        assert!(hub.has_room(0), "drained");
    }

    #[test]
    fn only_subscribed_channels_reach_a_client_and_a_full_queue_drops_the_oldest() {
        let hub = Hub::new("test");
        hub.advertise(channel(0, false));
        hub.advertise(channel(1, false));
        let c = hub.join();
        let first = c.take(Duration::ZERO).unwrap();
        assert_eq!(first.len(), 2, "serverInfo and advertise");
        hub.subscribe(&c, 7, 1).unwrap();
        assert!(hub.subscribe(&c, 7, 0).is_err(), "a reused subscription id");
        assert!(hub.subscribe(&c, 8, 1).is_err(), "a channel subscribed twice");
        assert!(hub.subscribe(&c, 9, 5).is_err(), "an unknown channel");
        let n = QUEUE_MESSAGES as u64 + 10;
        for i in 0..n {
            hub.publish(0, i, b"zero");
            hub.publish(1, i, &i.to_le_bytes());
        }
        let got = c.take(Duration::ZERO).unwrap();
        assert_eq!(got.len(), QUEUE_MESSAGES);
        assert_eq!(hub.stats().dropped, 10);
        match (&got[0], got.last().unwrap()) {
            (Outgoing::Data(7, 10, p), Outgoing::Data(7, last, _)) => {
                assert_eq!(&p[..], &10u64.to_le_bytes());
                assert_eq!(*last, n - 1);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_late_subscriber_gets_the_latched_messages_and_close_ends_the_queue() {
        let hub = Hub::new("test");
        hub.advertise(channel(0, true));
        hub.publish(0, 0, b"scene");
        let c = hub.join();
        c.take(Duration::ZERO).unwrap();
        hub.subscribe(&c, 1, 0).unwrap();
        let got = c.take(Duration::ZERO).unwrap();
        assert!(matches!(&got[..], [Outgoing::Data(1, 0, p)] if &p[..] == b"scene"));
        assert!(hub.wait_for_subscriber(Duration::ZERO));
        hub.close();
        assert!(c.take(Duration::from_secs(5)).is_none());
    }
}

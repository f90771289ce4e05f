//! `hsim run --live`: the run's messages served over the Foxglove WebSocket protocol by the
//! Foxglove SDK's own server, on the same topics and schemas as the log, paced so that
//! simulated time runs `speed` times faster than the wall clock (docs/foxglove.md).

use super::writer::{MessageSink, Topic, ENCODING};
use crate::Error;
use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{
    ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer,
    WebSocketServerHandle,
};
use mcap::McapError;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Default port of the live view (Foxglove's usual one).
pub const DEFAULT_PORT: u16 = 8765;

/// Default ratio of simulated to wall time: a 2500 s run plays in about a minute.
pub const DEFAULT_SPEED: f64 = 40.0;

/// Simulated seconds per wall-clock second: a number from [`Speed::MIN`] to [`Speed::MAX`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Speed(f64);

impl Speed {
    /// The slowest pace: a simulated second every 11.6 days of wall time.
    pub const MIN: f64 = 1e-6;
    /// The fastest: a 2500 s run in 2.5 us of wall time, in practice no pacing at all.
    pub const MAX: f64 = 1e9;

    /// `speed`, or a usage error naming `--speed` when it is outside [`Speed::MIN`],
    /// [`Speed::MAX`] (NaN included).
    pub fn new(speed: f64) -> Result<Self, Error> {
        if (Self::MIN..=Self::MAX).contains(&speed) {
            return Ok(Self(speed));
        }
        Err(Error::Usage {
            option: "--speed",
            reason: format!(
                "must be a number from {:e} to {:e} simulated seconds per wall-clock second \
                 (got {speed:?})",
                Self::MIN,
                Self::MAX
            ),
        })
    }

    /// The ratio.
    pub fn get(self) -> f64 {
        self.0
    }

    /// The wall time from the start of the view to simulated time `ns` (nanoseconds), if a
    /// `Duration` holds it.
    fn wall(self, ns: u64) -> Option<Duration> {
        Duration::try_from_secs_f64(ns as f64 * 1e-9 / self.0).ok()
    }
}

impl Default for Speed {
    fn default() -> Self {
        Self(DEFAULT_SPEED)
    }
}

/// Where and how fast to serve.
#[derive(Debug, Clone, Copy)]
pub struct LiveOptions {
    /// Port on localhost (0: any free port).
    pub port: u16,
    /// Simulated seconds per wall-clock second.
    pub speed: Speed,
    /// Set (by SIGINT or SIGTERM) to stop waiting: for a client, and between paced messages.
    pub stop: Option<&'static AtomicBool>,
}

impl Default for LiveOptions {
    fn default() -> Self {
        Self {
            port: DEFAULT_PORT,
            speed: Speed::default(),
            stop: None,
        }
    }
}

/// Sets a flag when a client first subscribes to a channel.
struct Subscribed(AtomicBool);

impl ServerListener for Subscribed {
    fn on_subscribe(&self, _client: Client, _channel: ChannelView) {
        self.0.store(true, Ordering::SeqCst);
    }
}

/// How often /world and the latest /vehicle are sent again, for clients that join late.
const REPEAT: Duration = Duration::from_secs(1);

/// The longest single sleep of a wait: the stop flag is looked at this often.
const SLICE: Duration = Duration::from_millis(50);

/// Waits shorter than this are not slept.
const MIN_SLEEP: Duration = Duration::from_millis(2);

/// How long the stopping server waits for its clients to take the close frame; then they are
/// dropped (a client that stopped reading would otherwise hold the stop for as long as it stays
/// connected).
const CLOSE_GRACE: Duration = Duration::from_millis(500);

/// The SDK's WebSocket server with one channel per topic, paced by simulated time.
pub struct LiveView {
    /// Owns the channels: they close when it is dropped.
    _context: Arc<Context>,
    server: Option<WebSocketServerHandle>,
    channels: Vec<Arc<RawChannel>>,
    speed: Speed,
    stop: Option<&'static AtomicBool>,
    started: Instant,
    /// The latest /world, /vehicle and /field messages, and when they were last sent.
    world: Vec<u8>,
    field: Vec<u8>,
    vehicle: Vec<u8>,
    repeated: Instant,
    port: u16,
}

impl LiveView {
    /// Starts the server on localhost with the log's channels (`extra` names the extra fields
    /// of /state).
    pub fn start(opts: LiveOptions, extra: &[&str]) -> Result<Self, foxglove::FoxgloveError> {
        let ctx = Context::new();
        let mut channels = Vec::with_capacity(Topic::ALL.len());
        for topic in Topic::ALL {
            let (name, data) = topic.schema(extra);
            let ch = ChannelBuilder::new(topic.name())
                .context(&ctx)
                .message_encoding(ENCODING)
                .schema(Schema::new(name, ENCODING, data))
                .build_raw()?;
            channels.push(ch);
        }
        let listener = Arc::new(Subscribed(AtomicBool::new(false)));
        let server = WebSocketServer::new()
            .name(format!("hsim {}", super::HSIM_VERSION))
            .context(&ctx)
            .bind("127.0.0.1", opts.port)
            .listener(listener.clone())
            .message_backlog_size(1 << 16)
            .start_blocking()?;
        let port = server.port();
        let now = Instant::now();
        let mut view = Self {
            _context: ctx,
            server: Some(server),
            channels,
            speed: opts.speed,
            stop: opts.stop,
            started: now,
            world: Vec::new(),
            field: Vec::new(),
            vehicle: Vec::new(),
            repeated: now,
            port,
        };
        view.wait_for_subscriber(&listener);
        view.started = Instant::now();
        Ok(view)
    }

    /// Waits until a client subscribes to a channel (then half a second more, for the rest of
    /// its subscriptions), or until SIGINT or SIGTERM.
    fn wait_for_subscriber(&self, listener: &Subscribed) {
        crate::errln!(
            "live: serving on ws://127.0.0.1:{} (Foxglove: Open connection, Foxglove WebSocket); \
             the run starts when a client subscribes",
            self.port
        );
        while !listener.0.load(Ordering::SeqCst) && !self.stopped() {
            std::thread::sleep(Duration::from_millis(20));
        }
        self.wait_until(Instant::now().checked_add(Duration::from_millis(500)));
    }

    /// Whether SIGINT or SIGTERM came.
    fn stopped(&self) -> bool {
        self.stop.is_some_and(|s| s.load(Ordering::SeqCst))
    }

    /// Sleeps until `due` (None: a time too far to represent, never reached), in slices that
    /// end as soon as the stop flag is set.
    fn wait_until(&self, due: Option<Instant>) {
        while !self.stopped() {
            let left = due.map_or(SLICE, |d| d.saturating_duration_since(Instant::now()));
            if left < MIN_SLEEP {
                return;
            }
            std::thread::sleep(left.min(SLICE));
        }
    }

    fn publish(&self, topic: Topic, ns: u64, data: &[u8]) {
        self.channels[topic.index()].log_with_meta(data, PartialMetadata::with_log_time(ns));
    }

    /// Sleeps until the wall clock reaches simulated time `ns` at the chosen speed; once the
    /// stop flag is set, not at all, so the rest of the run's messages go out at once.
    fn pace(&self, ns: u64) {
        let due = self
            .speed
            .wall(ns)
            .and_then(|d| self.started.checked_add(d));
        self.wait_until(due);
    }

    /// Stops the server: clients get [`CLOSE_GRACE`] to take the close frame, then their tasks
    /// are aborted.
    pub fn stop(mut self) {
        self.close();
    }

    fn close(&mut self) {
        let Some(server) = self.server.take() else {
            return;
        };
        let shutdown = server.stop();
        // The SDK's graceful stop waits for every client; dropping its handle aborts them. A
        // runtime of our own times the wait (the SDK's runtime is not public); without one the
        // clients are dropped at once.
        let timer = tokio::runtime::Builder::new_current_thread()
            .enable_time()
            .build();
        match timer {
            Ok(rt) => {
                // The timer is made inside the runtime: it needs the runtime's time driver.
                let waited =
                    rt.block_on(async { tokio::time::timeout(CLOSE_GRACE, shutdown.wait()).await });
                if waited.is_err() {
                    crate::errln!("live: a client did not take the close in time; dropped");
                }
            }
            Err(_) => drop(shutdown),
        }
    }
}

impl MessageSink for LiveView {
    fn message(&mut self, topic: Topic, ns: u64, data: &[u8]) -> Result<(), McapError> {
        match topic {
            Topic::World => self.world = data.to_vec(),
            Topic::Vehicle => self.vehicle = data.to_vec(),
            Topic::Field => self.field = data.to_vec(),
            Topic::State => self.pace(ns),
            _ => {}
        }
        self.publish(topic, ns, data);
        if self.repeated.elapsed() >= REPEAT {
            self.repeated = Instant::now();
            self.publish(Topic::World, ns, &self.world);
            if !self.vehicle.is_empty() {
                self.publish(Topic::Vehicle, ns, &self.vehicle);
            }
            if !self.field.is_empty() {
                self.publish(Topic::Field, ns, &self.field);
            }
        }
        Ok(())
    }
}

/// Stops the server as [`LiveView::stop`] does.
impl Drop for LiveView {
    fn drop(&mut self) {
        self.close();
    }
}

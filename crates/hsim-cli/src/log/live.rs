//! `hsim run --live`: the run's messages served over the Foxglove WebSocket protocol by the
//! Foxglove SDK's own server, on the same topics and schemas as the log, paced so that
//! simulated time runs `speed` times faster than the wall clock (docs/foxglove.md).

use super::writer::{MessageSink, Topic, ENCODING};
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

/// Where and how fast to serve.
#[derive(Debug, Clone, Copy)]
pub struct LiveOptions {
    /// Port on localhost (0: any free port).
    pub port: u16,
    /// Simulated seconds per wall-clock second.
    pub speed: f64,
    /// Set (by Ctrl-C) to stop waiting for a client.
    pub stop: Option<&'static AtomicBool>,
}

impl Default for LiveOptions {
    fn default() -> Self {
        Self {
            port: DEFAULT_PORT,
            speed: DEFAULT_SPEED,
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

/// The SDK's WebSocket server with one channel per topic, paced by simulated time.
pub struct LiveView {
    /// Owns the channels: they close when it is dropped.
    _context: Arc<Context>,
    server: Option<WebSocketServerHandle>,
    channels: Vec<Arc<RawChannel>>,
    speed: f64,
    started: Instant,
    /// The latest /world and /vehicle messages, and when they were last sent.
    world: Vec<u8>,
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
            started: now,
            world: Vec::new(),
            vehicle: Vec::new(),
            repeated: now,
            port,
        };
        view.wait_for_subscriber(&listener, opts.stop);
        view.started = Instant::now();
        Ok(view)
    }

    /// Waits until a client subscribes to a channel (then half a second more, for the rest of
    /// its subscriptions), or until Ctrl-C.
    fn wait_for_subscriber(&self, listener: &Subscribed, stop: Option<&AtomicBool>) {
        crate::errln!(
            "live: serving on ws://127.0.0.1:{} (Foxglove: Open connection, Foxglove WebSocket); \
             the run starts when a client subscribes",
            self.port
        );
        while !listener.0.load(Ordering::SeqCst) {
            if stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(Duration::from_millis(500));
    }

    fn publish(&self, topic: Topic, ns: u64, data: &[u8]) {
        self.channels[topic.index()].log_with_meta(data, PartialMetadata::with_log_time(ns));
    }

    /// Sleeps until the wall clock reaches simulated time `ns` at the chosen speed.
    fn pace(&self, ns: u64) {
        let due = self.started + Duration::from_secs_f64(ns as f64 * 1e-9 / self.speed);
        let now = Instant::now();
        if due > now + Duration::from_millis(2) {
            std::thread::sleep(due - now);
        }
    }

    /// Stops the server and waits for its tasks.
    pub fn stop(mut self) {
        if let Some(s) = self.server.take() {
            s.stop().wait_blocking();
        }
    }
}

impl MessageSink for LiveView {
    fn message(&mut self, topic: Topic, ns: u64, data: &[u8]) -> Result<(), McapError> {
        match topic {
            Topic::World => self.world = data.to_vec(),
            Topic::Vehicle => self.vehicle = data.to_vec(),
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
        }
        Ok(())
    }
}

/// Stops the server gracefully and waits for its tasks.
impl Drop for LiveView {
    fn drop(&mut self) {
        if let Some(s) = self.server.take() {
            s.stop().wait_blocking();
        }
    }
}

//! `hsim run --live`: the run's messages served over the Foxglove WebSocket protocol by the
//! Foxglove SDK's own server, on the same topics and schemas as the log, paced so that
//! simulated time runs `speed` times faster than the wall clock (docs/foxglove.md).
//!
//! The server advertises the run's time range and its simulated time (Foxglove's timeline),
//! takes Foxglove's play, pause, speed and seek requests ([`Control`]), and, through a
//! [`Tunable`], exposes the scenario's keys in Foxglove's Parameters panel. A run's messages
//! are kept as it computes ([`LiveSink`]) and sent by a player, paced ([`LiveView::play`]), so
//! seeks are served from memory. What to run again (a new parameter, a seek before what memory
//! keeps) is the session's to decide (`crate::session`).

mod control;
mod sink;

pub use control::{Control, Request, Tunable};
pub use sink::LiveSink;

use super::writer::{Topic, ENCODING};
use crate::Error;
use control::{Listener, Parameters, Playback};
use foxglove::{
    ChannelBuilder, Context, RawChannel, Schema, WebSocketServer, WebSocketServerHandle,
};
use sink::{Feed, FeedGuard, Player};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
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

    /// The wall time that `ns` nanoseconds of simulated time take, if a `Duration` holds it.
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
    /// Simulated seconds per wall-clock second, until Foxglove's speed menu sets another.
    pub speed: Speed,
    /// Set (by SIGINT or SIGTERM) to stop waiting: for a client, and between paced messages.
    pub stop: Option<&'static AtomicBool>,
    /// Keep serving once the run has played to its end, for seeks and new parameters, until
    /// SIGINT or SIGTERM.
    pub stay: bool,
}

impl Default for LiveOptions {
    fn default() -> Self {
        Self {
            port: DEFAULT_PORT,
            speed: Speed::default(),
            stop: None,
            stay: false,
        }
    }
}

/// The log's channels as served, with the extra /state fields their schemas were made for.
struct Channels {
    extra: Vec<&'static str>,
    /// /state has the field z (a run in space).
    space: bool,
    list: Vec<Arc<RawChannel>>,
}

/// How often /world and the latest /vehicle are sent again, for clients that join late.
pub(super) const REPEAT: Duration = Duration::from_secs(1);

/// The longest single wait: the stop flag is looked at this often.
pub(super) const SLICE: Duration = Duration::from_millis(50);

/// The simulated time goes to the clients at most this often: time messages share the
/// control queue of a client, which the SDK closes when it overflows.
pub(super) const TIME_EVERY: Duration = Duration::from_millis(20);

/// Waits shorter than this are not slept.
pub(super) const MIN_SLEEP: Duration = Duration::from_millis(2);

/// How long the stopping server waits for its clients to take the close frame; then they are
/// dropped (a client that stopped reading would otherwise hold the stop for as long as it stays
/// connected).
const CLOSE_GRACE: Duration = Duration::from_millis(500);

/// The SDK's WebSocket server, serving one run after another (each through a [`LiveSink`]).
pub struct LiveView {
    context: Arc<Context>,
    server: Option<WebSocketServerHandle>,
    control: Arc<Control>,
    tunable: Arc<dyn Tunable>,
    channels: Mutex<Option<Channels>>,
    /// The current run's messages, from its sink to its player; after the end, what a seek
    /// replays.
    feed: Mutex<Feed>,
    /// Signalled when the feed changes.
    fed: Condvar,
    stop: Option<&'static AtomicBool>,
    stay: bool,
    port: u16,
}

impl LiveView {
    /// Starts the server on localhost with the time range 0 to `end` (ns) and `tunable`'s
    /// parameters. The channels come with the first run's sink.
    pub fn start(
        opts: LiveOptions,
        end: u64,
        tunable: Arc<dyn Tunable>,
    ) -> Result<Self, foxglove::FoxgloveError> {
        let context = Context::new();
        let control = Arc::new(Control::new(opts.speed, end));
        let parameters = Parameters {
            control: control.clone(),
            tunable: tunable.clone(),
        };
        let server = WebSocketServer::new()
            .name(format!("hsim {}", super::HSIM_VERSION))
            .context(&context)
            .bind("127.0.0.1", opts.port)
            .capabilities([foxglove::websocket::Capability::Time])
            .playback_time_range(0, end)
            .listener(Arc::new(Listener(control.clone())))
            .parameter_handler(Arc::new(parameters))
            .message_backlog_size(1 << 16)
            .start_blocking()?;
        let port = server.port();
        Ok(Self {
            context,
            server: Some(server),
            control,
            tunable,
            channels: Mutex::new(None),
            feed: Mutex::new(Feed::default()),
            fed: Condvar::new(),
            stop: opts.stop,
            stay: opts.stay,
            port,
        })
    }

    /// The port it serves on.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// The playback state and the flag that ends a run.
    pub fn control(&self) -> &Control {
        &self.control
    }

    /// Whether SIGINT or SIGTERM came.
    fn stopped(&self) -> bool {
        self.stop.is_some_and(|s| s.load(Ordering::SeqCst))
    }

    /// Whether the current run is to stop playing: a signal or a request came.
    fn halted(&self) -> bool {
        self.stopped() || self.control.abandon.load(Ordering::SeqCst)
    }

    fn feed(&self) -> FeedGuard<'_> {
        // Each change to the feed is whole before the guard is let go.
        self.feed.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Waits for the feed to change, at most a [`SLICE`].
    fn wait_fed<'g>(&self, f: FeedGuard<'g>) -> FeedGuard<'g> {
        let (f, _) = self
            .fed
            .wait_timeout(f, SLICE)
            .unwrap_or_else(|e| e.into_inner());
        f
    }

    /// Before a run: it is served from simulated time `from` (ns) on.
    pub fn begin(&self, from: u64) {
        let mut g = self.control.lock();
        g.skip = from;
        g.now = 0;
        g.ended = false;
        self.feed().reset();
        // A request that came between two runs stops the next one at once.
        self.control
            .abandon
            .store(g.request.is_some(), Ordering::SeqCst);
    }

    /// The sink of a run whose /state has the extra fields `extra`, into the channels of the
    /// run before if their schemas fit, else new ones (the first time, once a client
    /// subscribes); [`LiveView::play`] sends what it takes.
    pub fn sink(
        &self,
        extra: &[&'static str],
        space: bool,
    ) -> Result<LiveSink<'_>, foxglove::FoxgloveError> {
        let mut slot = self.channels.lock().unwrap_or_else(|e| e.into_inner());
        let first = slot.is_none();
        if slot
            .as_ref()
            .is_none_or(|c| c.extra != extra || c.space != space)
        {
            *slot = None; // the old channels close before the new ones open
            *slot = Some(Channels {
                extra: extra.to_vec(),
                space,
                list: self.open_channels(extra, space)?,
            });
        }
        drop(slot);
        if first {
            self.wait_for_subscriber();
        }
        self.control.lock().anchor = (Instant::now(), 0);
        Ok(LiveSink::new(self))
    }

    /// The channels of the current run.
    fn channel_list(&self) -> Vec<Arc<RawChannel>> {
        let slot = self.channels.lock().unwrap_or_else(|e| e.into_inner());
        slot.as_ref().map(|c| c.list.clone()).unwrap_or_default()
    }

    /// Plays the current run as its sink feeds it (on a thread of its own while the run
    /// computes), paced as playback says, until its end; false when a request or a signal
    /// ended it first.
    pub fn play(&self) -> bool {
        let skip = self.control.lock().skip;
        Player::new(self, self.channel_list(), skip).play()
    }

    /// After the end: plays the run again from `from` (ns) on, as playback says.
    fn replay(&self, from: u64) {
        let mut player = Player::new(self, self.channel_list(), 0);
        if player.seek_to(from) {
            player.play();
        }
    }

    fn open_channels(
        &self,
        extra: &[&str],
        space: bool,
    ) -> Result<Vec<Arc<RawChannel>>, foxglove::FoxgloveError> {
        let mut channels = Vec::with_capacity(Topic::ALL.len());
        for topic in Topic::ALL {
            let (name, data) = topic.schema(extra, space);
            let ch = ChannelBuilder::new(topic.name())
                .context(&self.context)
                .message_encoding(ENCODING)
                .schema(Schema::new(name, ENCODING, data))
                .build_raw()?;
            channels.push(ch);
        }
        Ok(channels)
    }

    /// Waits until a client subscribes to a channel (then half a second more, for the rest of
    /// its subscriptions), or until SIGINT or SIGTERM.
    fn wait_for_subscriber(&self) {
        crate::errln!(
            "live: serving on ws://127.0.0.1:{} (Foxglove: Open connection, Foxglove WebSocket); \
             the run starts when a client subscribes",
            self.port
        );
        while !self.control.subscribed.load(Ordering::SeqCst) && !self.stopped() {
            std::thread::sleep(Duration::from_millis(20));
        }
        let due = Instant::now() + Duration::from_millis(500);
        while !self.stopped() && Instant::now() < due {
            std::thread::sleep(MIN_SLEEP.max(Duration::from_millis(20)));
        }
    }

    /// After a run: `ended` is its end time (ns) when it played to its end. Returns what to
    /// run next, if anything: a request that came, or (with `stay`, after the end) the next
    /// one to come before SIGINT or SIGTERM; meanwhile a seek replays the run's history.
    pub fn next(&self, ended: Option<u64>) -> Option<Request> {
        let mut g = self.control.lock();
        if let Some(t) = ended {
            self.ended(&mut g, t);
        }
        loop {
            if self.stopped() {
                return None;
            }
            if let Some(r) = g.request.take() {
                return Some(r);
            }
            if !(self.stay && g.ended) {
                return None;
            }
            if let Some(from) = g.seek.take() {
                let end = g.now;
                g.ended = false;
                drop(g);
                self.replay(from);
                g = self.control.lock();
                if g.request.is_none() {
                    self.ended(&mut g, end);
                }
                continue;
            }
            g = self.wait(g, SLICE);
        }
    }

    /// The run has played to its end at `t` (ns): Foxglove's bar says so.
    fn ended(&self, g: &mut Playback, t: u64) {
        g.ended = true;
        g.now = t;
        if let Some(server) = &self.server {
            server.broadcast_playback_state(g.state(false));
        }
    }

    /// After new parameters were taken: Foxglove's panels start afresh and its Parameters
    /// panel shows the values.
    pub fn retuned(&self) {
        if let Some(server) = &self.server {
            server.clear_session(None);
            server.publish_parameter_values(self.tunable.parameters());
        }
    }

    fn wait<'g>(&self, g: MutexGuard<'g, Playback>, at_most: Duration) -> MutexGuard<'g, Playback> {
        let (g, _) = self
            .control
            .changed
            .wait_timeout(g, at_most)
            .unwrap_or_else(|e| e.into_inner());
        g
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

/// Stops the server as [`LiveView::stop`] does.
impl Drop for LiveView {
    fn drop(&mut self) {
        self.close();
    }
}

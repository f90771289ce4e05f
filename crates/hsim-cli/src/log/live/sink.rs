//! One run's messages into the live view, paced as playback says, with the run's history for
//! seeks back (docs/foxglove.md, "Playback and parameters").

use super::control::Request;
use super::{LiveView, MIN_SLEEP, REPEAT, SLICE, TIME_EVERY};
use crate::log::writer::{MessageSink, Topic};
use foxglove::{PartialMetadata, RawChannel};
use mcap::McapError;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Instant;

/// Most bytes of messages a run keeps for seeks back (512 MiB); a seek back to a time past
/// them reruns the scenario from t = 0 instead.
const HISTORY_BYTES: usize = 512 << 20;

/// Every message of the run so far, in the order it came, for seeks back: one buffer of bytes
/// and an index into it.
#[derive(Default)]
pub(super) struct History {
    index: Vec<(Topic, u64, std::ops::Range<usize>)>,
    bytes: Vec<u8>,
    /// A message did not fit: the history ends before the run's latest time.
    full: bool,
}

impl History {
    /// Keeps a message; false when it does not fit.
    fn push(&mut self, topic: Topic, ns: u64, data: &[u8]) -> bool {
        if self.full || self.bytes.len() + data.len() > HISTORY_BYTES {
            self.full = true;
            return false;
        }
        let start = self.bytes.len();
        self.bytes.extend_from_slice(data);
        self.index.push((topic, ns, start..self.bytes.len()));
        true
    }

    /// The first message at or after `ns`, if the history reaches that far.
    fn from(&self, ns: u64) -> Option<usize> {
        let i = self.index.partition_point(|e| e.1 < ns);
        (i < self.index.len() || !self.full).then_some(i)
    }

    /// The latest message on `topic` before message `i`.
    fn latest_before(&self, i: usize, topic: Topic) -> Vec<u8> {
        let found = self.index[..i].iter().rev().find(|e| e.0 == topic);
        found.map_or_else(Vec::new, |e| self.bytes[e.2.clone()].to_vec())
    }
}

/// What the pacing makes of a /state message.
enum Gate {
    /// Sent, on time.
    Send,
    /// The first sent after a seek: the latest /world, /vehicle and /field go before it.
    Resume,
    /// Not sent: it lies before a seek's time, or the run is being abandoned.
    Drop,
    /// A seek came: playback goes on from this time.
    Seek(u64),
}

/// One run's messages into the [`LiveView`], paced by simulated time, as playback says. A seek
/// back replays the run's [`History`]; a seek forward skips what the run computes until then.
pub struct LiveSink<'v> {
    view: &'v LiveView,
    channels: Vec<Arc<RawChannel>>,
    history: History,
    /// The history's message being replayed, while a seek back plays.
    cursor: Option<usize>,
    /// Messages before this time (ns) are not sent.
    skip_until: u64,
    /// Between a seek and the first /state at or past its time.
    skipping: bool,
    /// The latest /world, /vehicle and /field messages, and when they were last sent.
    world: Vec<u8>,
    field: Vec<u8>,
    vehicle: Vec<u8>,
    repeated: Instant,
    /// When the simulated time was last broadcast.
    timed: Option<Instant>,
    /// A replayed message's bytes.
    scratch: Vec<u8>,
}

impl<'v> LiveSink<'v> {
    /// A sink into `view`'s `channels` with `history`, sending from `skip` (ns) on.
    pub(super) fn new(
        view: &'v LiveView,
        channels: Vec<Arc<RawChannel>>,
        history: History,
        skip: u64,
    ) -> Self {
        Self {
            view,
            channels,
            history,
            cursor: None,
            skip_until: skip,
            skipping: skip > 0,
            world: Vec::new(),
            field: Vec::new(),
            vehicle: Vec::new(),
            repeated: Instant::now(),
            timed: None,
            scratch: Vec::new(),
        }
    }
}

impl LiveSink<'_> {
    fn publish(&self, topic: Topic, ns: u64, data: &[u8]) {
        self.channels[topic.index()].log_with_meta(data, PartialMetadata::with_log_time(ns));
    }

    /// Serves the history from the cursor on, then `live` (the newest message, already in the
    /// history when `in_history`), as playback says.
    pub(super) fn play(&mut self, live: Option<(Topic, u64, &[u8])>, in_history: bool) {
        loop {
            let end = self.history.index.len() - usize::from(live.is_some() && in_history);
            let served = match (self.cursor, live) {
                (Some(i), _) if i < end => {
                    let (topic, ns, range) = self.history.index[i].clone();
                    let mut data = std::mem::take(&mut self.scratch);
                    data.clear();
                    data.extend_from_slice(&self.history.bytes[range]);
                    let served = self.serve(topic, ns, &data);
                    self.scratch = data;
                    served.or_else(|| {
                        self.cursor = Some(i + 1);
                        None
                    })
                }
                (_, Some((topic, ns, data))) => {
                    self.cursor = None;
                    match self.serve(topic, ns, data) {
                        None => return,
                        seek => seek,
                    }
                }
                (_, None) => {
                    self.cursor = None;
                    return;
                }
            };
            if let Some(seek) = served {
                if !self.seek_to(seek) {
                    return;
                }
            }
        }
    }

    /// Playback goes on from `ns`: from the history when it reaches that far back, else from
    /// the run as it computes; past a full history, by a rerun (false: the run is abandoned).
    pub(super) fn seek_to(&mut self, ns: u64) -> bool {
        let newest = self.history.index.last().map_or(0, |e| e.1);
        self.skip_until = ns;
        self.skipping = true;
        if ns > newest && !self.history.full {
            self.cursor = None;
            return true;
        }
        let Some(i) = self.history.from(ns) else {
            let control = &self.view.control;
            control.ask(&mut control.lock(), Request::Rerun { from: ns });
            return false;
        };
        self.cursor = Some(i);
        self.world = self.history.latest_before(i, Topic::World);
        self.vehicle = self.history.latest_before(i, Topic::Vehicle);
        self.field = self.history.latest_before(i, Topic::Field);
        true
    }

    /// One message, paced; a seek that came instead of it.
    fn serve(&mut self, topic: Topic, ns: u64, data: &[u8]) -> Option<u64> {
        match topic {
            Topic::World => self.world = data.to_vec(),
            Topic::Vehicle => self.vehicle = data.to_vec(),
            Topic::Field => self.field = data.to_vec(),
            _ => {}
        }
        match topic {
            Topic::State => match self.gate(ns) {
                Gate::Drop => return None,
                Gate::Seek(t) => return Some(t),
                Gate::Resume => {
                    self.repeat(ns);
                    self.timed = None;
                }
                Gate::Send => {}
            },
            // The path comes once, at the end: it is sent whatever was skipped.
            Topic::Trajectory => {}
            _ if self.skipping || ns < self.skip_until => return None,
            _ => {}
        }
        if topic == Topic::State && self.timed.is_none_or(|t| t.elapsed() >= TIME_EVERY) {
            if let Some(server) = &self.view.server {
                self.timed = Some(Instant::now());
                server.broadcast_time(ns);
            }
        }
        self.publish(topic, ns, data);
        if self.repeated.elapsed() >= REPEAT {
            self.repeat(ns);
        }
        None
    }

    /// Waits until the /state at `ns` is due: while paused, and until the wall clock reaches
    /// `ns` at the chosen speed. Once the stop flag is set, nothing waits, so the rest of the
    /// run goes out at once.
    fn gate(&mut self, ns: u64) -> Gate {
        let control = &self.view.control;
        let mut g = control.lock();
        let mut resumed = false;
        loop {
            if self.view.stopped() {
                g.now = ns;
                self.skipping = false;
                return Gate::Send;
            }
            if control.abandon.load(Ordering::SeqCst) {
                return Gate::Drop;
            }
            if let Some(seek) = g.seek.take() {
                return Gate::Seek(seek);
            }
            if ns < self.skip_until {
                return Gate::Drop;
            }
            if self.skipping {
                self.skipping = false;
                resumed = true;
                g.now = ns;
                g.reanchor();
            }
            let left = match g.paused {
                true => SLICE,
                false => {
                    let (at, from) = g.anchor;
                    let due = g
                        .speed
                        .wall(ns.saturating_sub(from))
                        .and_then(|d| at.checked_add(d));
                    due.map_or(SLICE, |d| d.saturating_duration_since(Instant::now()))
                }
            };
            if !g.paused && left < MIN_SLEEP {
                g.now = ns;
                return if resumed { Gate::Resume } else { Gate::Send };
            }
            g = self.view.wait(g, left.min(SLICE));
        }
    }

    /// The latest /world, /vehicle and /field again, at `ns`.
    fn repeat(&mut self, ns: u64) {
        self.repeated = Instant::now();
        self.publish(Topic::World, ns, &self.world);
        if !self.vehicle.is_empty() {
            self.publish(Topic::Vehicle, ns, &self.vehicle);
        }
        if !self.field.is_empty() {
            self.publish(Topic::Field, ns, &self.field);
        }
    }
}

impl MessageSink for LiveSink<'_> {
    fn message(&mut self, topic: Topic, ns: u64, data: &[u8]) -> Result<(), McapError> {
        let kept = self.history.push(topic, ns, data);
        if !self.view.control.abandon.load(Ordering::Relaxed) {
            self.play(Some((topic, ns, data)), kept);
        }
        Ok(())
    }
}

/// The run's history goes back to the view, for seeks once the run has ended.
impl Drop for LiveSink<'_> {
    fn drop(&mut self) {
        let history = std::mem::take(&mut self.history);
        *self.view.history.lock().unwrap_or_else(|e| e.into_inner()) = history;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn history() -> History {
        let mut h = History::default();
        for (topic, ns, data) in [
            (Topic::World, 0, b"w0".as_slice()),
            (Topic::State, 0, b"s0"),
            (Topic::State, 10, b"s1"),
            (Topic::World, 10, b"w1"),
            (Topic::State, 20, b"s2"),
        ] {
            assert!(h.push(topic, ns, data));
        }
        h
    }

    #[test]
    fn a_seek_back_finds_the_first_message_at_its_time_and_the_world_before_it() {
        let h = history();
        assert_eq!(h.from(0), Some(0));
        assert_eq!(h.from(10), Some(2));
        assert_eq!(h.from(15), Some(4));
        // Past the newest message: the run has not computed it yet, and nothing is missing.
        assert_eq!(h.from(25), Some(5));
        assert_eq!(h.latest_before(2, Topic::World), b"w0");
        assert_eq!(h.latest_before(4, Topic::World), b"w1");
        assert!(h.latest_before(4, Topic::Vehicle).is_empty());
        let (_, _, r) = h.index[4].clone();
        assert_eq!(&h.bytes[r], b"s2");
    }

    #[test]
    fn a_full_history_keeps_nothing_more_and_cannot_serve_a_seek_past_it() {
        let mut h = history();
        h.full = true;
        assert!(!h.push(Topic::State, 30, b"s3"));
        assert_eq!(h.index.len(), 5);
        assert_eq!(h.from(15), Some(4));
        assert_eq!(h.from(25), None);
    }
}

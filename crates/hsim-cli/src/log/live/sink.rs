//! One run's messages into the live view (docs/foxglove.md, "Playback and parameters"). The
//! writer thread's [`LiveSink`] keeps every message in the run's [`Feed`] as it comes, without
//! waiting: the run computes at full speed. A [`Player`] on a thread of its own sends them,
//! paced as playback says: a seek within what has been computed moves it through the history,
//! a seek past it waits for the run to get there.

use super::control::Request;
use super::{LiveView, MIN_SLEEP, REPEAT, SLICE, TIME_EVERY};
use crate::log::writer::{MessageSink, Topic};
use foxglove::{PartialMetadata, RawChannel};
use mcap::McapError;
use std::sync::{Arc, MutexGuard};
use std::time::Instant;

/// Most bytes of messages a run keeps (512 MiB). When they are full the run waits until the
/// player has sent them all, then keeps the latest /world, /vehicle and /field and starts
/// again; a seek back to a time before what is kept reruns the scenario.
const HISTORY_BYTES: usize = 512 << 20;

/// The messages of the run so far, in the order they came: one buffer of bytes and an index.
#[derive(Default)]
pub(super) struct History {
    index: Vec<(Topic, u64, std::ops::Range<usize>)>,
    bytes: Vec<u8>,
    /// After a trim: the time of the first message kept since (earlier ones are gone).
    trimmed_at: Option<u64>,
    trimmed: bool,
}

impl History {
    /// Whether `len` more bytes fit.
    fn fits(&self, len: usize) -> bool {
        self.bytes.len() + len <= HISTORY_BYTES || self.index.is_empty()
    }

    fn push(&mut self, topic: Topic, ns: u64, data: &[u8]) {
        if self.trimmed && self.trimmed_at.is_none() {
            self.trimmed_at = Some(ns);
        }
        let start = self.bytes.len();
        self.bytes.extend_from_slice(data);
        self.index.push((topic, ns, start..self.bytes.len()));
    }

    /// Forgets every message but the latest /world, /vehicle and /field.
    fn trim(&mut self) {
        let n = self.index.len();
        let kept: Vec<_> = [Topic::World, Topic::Vehicle, Topic::Field]
            .into_iter()
            .map(|t| (t, self.latest_before(n, t)))
            .collect();
        let at = self.index.last().map_or(0, |e| e.1);
        self.index.clear();
        self.bytes.clear();
        for (topic, data) in kept.iter().filter(|(_, d)| !d.is_empty()) {
            self.push(*topic, at, data);
        }
        self.trimmed = true;
        self.trimmed_at = None;
    }

    /// The first message at or after `ns` (the end of the history when past it); None when
    /// `ns` lies before what is kept.
    fn from(&self, ns: u64) -> Option<usize> {
        if self.trimmed_at.is_some_and(|t| ns < t) || (self.trimmed && self.trimmed_at.is_none()) {
            return None;
        }
        Some(self.index.partition_point(|e| e.1 < ns))
    }

    /// The latest message on `topic` before message `i`.
    fn latest_before(&self, i: usize, topic: Topic) -> Vec<u8> {
        let found = self.index[..i].iter().rev().find(|e| e.0 == topic);
        found.map_or_else(Vec::new, |e| self.bytes[e.2.clone()].to_vec())
    }

    fn newest(&self) -> Option<u64> {
        self.index.last().map(|e| e.1)
    }
}

/// A run's messages between the writer thread and the player.
#[derive(Default)]
pub(super) struct Feed {
    history: History,
    /// Every message of the run is in.
    done: bool,
    /// How many messages the player has taken.
    taken: usize,
}

impl Feed {
    /// Empty, for a new run.
    pub(super) fn reset(&mut self) {
        *self = Feed::default();
    }
}

/// The writer thread's side: every message into the [`Feed`]; dropped, the run is complete.
pub struct LiveSink<'v> {
    view: &'v LiveView,
}

impl<'v> LiveSink<'v> {
    pub(super) fn new(view: &'v LiveView) -> Self {
        Self { view }
    }
}

impl MessageSink for LiveSink<'_> {
    fn message(&mut self, topic: Topic, ns: u64, data: &[u8]) -> Result<(), McapError> {
        let view = self.view;
        let mut f = view.feed();
        if !f.history.fits(data.len()) {
            // Full: once the player has sent it all (or stopped), start again.
            while f.taken < f.history.index.len() && !view.halted() {
                f = view.wait_fed(f);
            }
            f.history.trim();
            f.taken = f.history.index.len();
        }
        f.history.push(topic, ns, data);
        drop(f);
        view.fed.notify_all();
        Ok(())
    }
}

impl Drop for LiveSink<'_> {
    fn drop(&mut self) {
        self.view.feed().done = true;
        self.view.fed.notify_all();
    }
}

/// What the pacing makes of a /state message.
enum Gate {
    /// Sent, on time.
    Send,
    /// The first sent after a seek: the latest /world, /vehicle and /field go before it.
    Resume,
    /// Not sent: it lies before a seek's time.
    Drop,
    /// A seek came: playback goes on from this time.
    Seek(u64),
    /// A request or a signal ends the playing.
    Halt,
}

/// The player's side: the feed's messages sent from a cursor, paced by simulated time.
pub(super) struct Player<'v> {
    view: &'v LiveView,
    channels: Vec<Arc<RawChannel>>,
    cursor: usize,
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
    /// The message being sent.
    scratch: Vec<u8>,
}

impl<'v> Player<'v> {
    /// A player into `channels`, sending from `skip` (ns) on.
    pub(super) fn new(view: &'v LiveView, channels: Vec<Arc<RawChannel>>, skip: u64) -> Self {
        Self {
            view,
            channels,
            cursor: 0,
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

    /// Sends the feed to the run's end; false when a request or a signal ended it first.
    pub(super) fn play(&mut self) -> bool {
        loop {
            let Some((topic, ns)) = self.take() else {
                return !self.view.halted();
            };
            let data = std::mem::take(&mut self.scratch);
            let served = self.serve(topic, ns, &data);
            self.scratch = data;
            match served {
                Ok(None) => self.cursor += 1,
                Ok(Some(seek)) => {
                    if !self.seek_to(seek) {
                        return false;
                    }
                }
                Err(()) => return false,
            }
        }
    }

    /// The message at the cursor, its bytes in the scratch buffer, once the run has computed
    /// it; None at the run's end, or when a request or a signal came.
    fn take(&mut self) -> Option<(Topic, u64)> {
        let view = self.view;
        loop {
            if view.halted() {
                return None;
            }
            let mut f = view.feed();
            if let Some((topic, ns, range)) = f.history.index.get(self.cursor).cloned() {
                self.scratch.clear();
                self.scratch.extend_from_slice(&f.history.bytes[range]);
                f.taken = f.taken.max(self.cursor + 1);
                return Some((topic, ns));
            }
            if f.done {
                return None;
            }
            // At what the run has computed: a seek may come meanwhile.
            let f = view.wait_fed(f);
            drop(f);
            let seek = view.control.lock().seek.take();
            if let Some(seek) = seek {
                if !self.seek_to(seek) {
                    return None;
                }
            }
        }
    }

    /// Playback goes on from `ns`: from the history when the run has computed that far, else
    /// once it has; before what is kept, by a rerun (false: this run is abandoned).
    pub(super) fn seek_to(&mut self, ns: u64) -> bool {
        self.skip_until = ns;
        self.skipping = true;
        let f = self.view.feed();
        let Some(i) = f.history.from(ns) else {
            drop(f);
            let control = &self.view.control;
            control.ask(&mut control.lock(), Request::Rerun { from: ns });
            return false;
        };
        self.cursor = i;
        if f.history.newest().is_some_and(|t| ns <= t) {
            self.world = f.history.latest_before(i, Topic::World);
            self.vehicle = f.history.latest_before(i, Topic::Vehicle);
            self.field = f.history.latest_before(i, Topic::Field);
        }
        true
    }

    fn publish(&self, topic: Topic, ns: u64, data: &[u8]) {
        self.channels[topic.index()].log_with_meta(data, PartialMetadata::with_log_time(ns));
    }

    /// One message, paced: Ok(None) when sent or passed over, Ok(Some(t)) for a seek to t
    /// that came instead, Err when a request or a signal ends the playing.
    fn serve(&mut self, topic: Topic, ns: u64, data: &[u8]) -> Result<Option<u64>, ()> {
        match topic {
            Topic::World => self.world = data.to_vec(),
            Topic::Vehicle => self.vehicle = data.to_vec(),
            Topic::Field => self.field = data.to_vec(),
            _ => {}
        }
        match topic {
            Topic::State => match self.gate(ns) {
                Gate::Drop => return Ok(None),
                Gate::Seek(t) => return Ok(Some(t)),
                Gate::Halt => return Err(()),
                Gate::Resume => {
                    self.repeat(ns);
                    self.timed = None;
                }
                Gate::Send => {}
            },
            // The path comes once, at the end: it is sent whatever was skipped.
            Topic::Trajectory => {}
            _ if self.skipping || ns < self.skip_until => return Ok(None),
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
        Ok(None)
    }

    /// Waits until the /state at `ns` is due: while paused, and until the wall clock reaches
    /// `ns` at the chosen speed.
    fn gate(&mut self, ns: u64) -> Gate {
        let control = &self.view.control;
        let mut g = control.lock();
        let mut resumed = false;
        loop {
            if self.view.halted() {
                return Gate::Halt;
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

/// The feed's guard, for [`LiveView`]'s waits.
pub(super) type FeedGuard<'a> = MutexGuard<'a, Feed>;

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
            h.push(topic, ns, data);
        }
        h
    }

    #[test]
    fn a_seek_back_finds_the_first_message_at_its_time_and_the_world_before_it() {
        let h = history();
        assert_eq!(h.from(0), Some(0));
        assert_eq!(h.from(10), Some(2));
        assert_eq!(h.from(15), Some(4));
        // Past the newest message: the run has not computed it yet.
        assert_eq!(h.from(25), Some(5));
        assert_eq!(h.latest_before(2, Topic::World), b"w0");
        assert_eq!(h.latest_before(4, Topic::World), b"w1");
        assert!(h.latest_before(4, Topic::Vehicle).is_empty());
        let (_, _, r) = h.index[4].clone();
        assert_eq!(&h.bytes[r], b"s2");
    }

    #[test]
    fn a_trimmed_history_keeps_the_latest_world_and_serves_no_seek_before_what_it_kept() {
        let mut h = history();
        h.trim();
        assert_eq!(h.index.len(), 1);
        assert_eq!(h.from(5), None);
        h.push(Topic::State, 30, b"s3");
        assert_eq!(h.from(25), None);
        assert_eq!(h.from(30), Some(1));
        assert_eq!(h.latest_before(1, Topic::World), b"w1");
    }
}

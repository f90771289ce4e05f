//! The MCAP log of a run and its live view (docs/log-format.md, docs/foxglove.md). The run's
//! thread turns the samples it keeps into flat [`Record`]s ([`LogFront`], an observer of the
//! engine); a writer thread encodes them into protobuf messages ([`Encoder`]) for the MCAP file
//! ([`McapSink`]) and the live view ([`live::LiveView`]), so that logging overlaps the
//! simulation. A sweep's runs in one view have their own file ([`ensemble`]).

pub mod ensemble;
pub mod field;
pub mod foxglove;
pub mod live;
pub mod state;
pub mod trajectory;
mod writer;

pub use field::FieldArea;
pub use trajectory::Trajectory;
pub use writer::{Encoder, Header, McapSink, MessageSink, Topic, World, ENCODING};

use controllers::{JumpKind, Logic, Outcome, Snapshot, TakeSnapshot};
use hybrid_core::{Observer, Sample, Termination};
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};

/// Version string recorded in every log.
pub const HSIM_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Simulated seconds to MCAP nanoseconds.
pub fn nanos(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

/// One thing to log.
// Nearly every record is a sample: boxing samples to shrink the rare others would allocate per
// sample in the simulation's thread.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Record {
    /// A sample of the solution.
    Sample(Snapshot),
    /// A jump (its samples before and after come as two [`Record::Sample`]s just before it).
    Jump {
        /// The logic state at (t, j).
        before: JumpSide,
        /// The logic state at (t, j + 1).
        after: JumpSide,
        /// Which part of D fired.
        kind: JumpKind,
    },
    /// The run's outcome, written as metadata at the end.
    Outcome(Box<Outcome>),
}

/// One side of a jump, as /events reports it.
#[derive(Debug, Clone, Copy)]
pub struct JumpSide {
    /// Hybrid time.
    pub time: hybrid_core::HybridTime,
    /// The logic state.
    pub logic: Logic,
}

/// The outcome as MCAP metadata (string values).
pub fn outcome_metadata(o: &Outcome) -> BTreeMap<String, String> {
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
    [
        ("status", o.status.as_str().to_string()),
        ("termination", o.termination.as_str().to_string()),
        ("final_distance", format!("{}", o.final_distance)),
        ("converged", o.converged.to_string()),
        ("collided", o.collided.to_string()),
        ("min_clearance", opt(o.min_clearance)),
        ("jumps_d1a", o.jumps.d1a.to_string()),
        ("jumps_d1b", o.jumps.d1b.to_string()),
        ("jumps_d2", o.jumps.d2.to_string()),
        ("jumps_d3", o.jumps.d3.to_string()),
        ("jumps", o.jumps.total().to_string()),
        ("first_arrival", opt(o.first_arrival)),
        ("t_end", format!("{}", o.t_end)),
        ("steps", o.steps.to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

const BATCH: usize = 1024;

/// The observer in front of a log: keeps one sample per 1 / rate simulated seconds (the first
/// step at or after each sample time), every jump, and the first and last points, and hands
/// them in batches to the writer thread. Batches are recycled: no allocation per sample once
/// the first few exist.
pub struct LogFront<S> {
    snap: S,
    period: f64,
    /// Index of the next sample time and the time itself, (index) * period.
    next_sample: u64,
    next_t: f64,
    batch: Vec<Record>,
    tx: Option<SyncSender<Vec<Record>>>,
    recycled: Receiver<Vec<Record>>,
}

impl<S> LogFront<S> {
    fn push(&mut self, r: Record) {
        self.batch.push(r);
        if self.batch.len() >= BATCH {
            self.flush();
        }
    }

    fn flush(&mut self) {
        if self.batch.is_empty() {
            return;
        }
        let next = self
            .recycled
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(BATCH));
        let full = std::mem::replace(&mut self.batch, next);
        // A writer that has stopped (after an error) reports it when joined.
        if self.tx.as_ref().is_some_and(|tx| tx.send(full).is_err()) {
            self.tx = None;
        }
    }

    /// Sends what is left with the run's outcome and closes the channel.
    pub fn close(mut self, outcome: &Outcome) {
        self.push(Record::Outcome(Box::new(outcome.clone())));
        self.flush();
    }
}

impl<const N: usize, S: TakeSnapshot<N>> Observer<N, Logic, JumpKind> for LogFront<S> {
    fn on_start(&mut self, s: Sample<'_, N, Logic>) {
        self.push(Record::Sample(self.snap.take(s.time, s.x, s.d)));
        self.next_sample = 1;
        self.next_t = self.period;
    }

    #[inline]
    fn on_step(&mut self, s: Sample<'_, N, Logic>) -> ControlFlow<()> {
        if s.time.t >= self.next_t {
            self.push(Record::Sample(self.snap.take(s.time, s.x, s.d)));
            self.next_sample = (s.time.t / self.period).floor() as u64 + 1;
            self.next_t = self.next_sample as f64 * self.period;
        }
        ControlFlow::Continue(())
    }

    fn on_jump(&mut self, b: Sample<'_, N, Logic>, a: Sample<'_, N, Logic>, e: &JumpKind) {
        // The sampled controller's clock is not an event of its logic: no /events entry, and
        // the samples of /state stay at the log's rate (their j counts the samples too).
        if *e == JumpKind::Sample {
            return;
        }
        self.push(Record::Sample(self.snap.take(b.time, b.x, b.d)));
        self.push(Record::Sample(self.snap.take(a.time, a.x, a.d)));
        let side = |s: Sample<'_, N, Logic>| JumpSide {
            time: s.time,
            logic: *s.d,
        };
        self.push(Record::Jump {
            before: side(b),
            after: side(a),
            kind: *e,
        });
    }

    fn on_end(&mut self, s: Sample<'_, N, Logic>, _t: Termination) {
        self.push(Record::Sample(self.snap.take(s.time, s.x, s.d)));
    }
}

/// What the writer thread hands back: the sink and the run's outcome.
pub type Finished<S> = Result<(S, Option<Outcome>), mcap::McapError>;

/// Runs `simulate` with a [`LogFront`] (logging at `rate` samples per simulated second) while
/// `log` encodes on a scoped thread; returns what `simulate` returned and the finished sink.
pub fn with_background_log<S, T, R>(
    log: Encoder<S>,
    snap: T,
    rate: f64,
    simulate: impl FnOnce(LogFront<T>) -> R,
) -> (R, Finished<S>)
where
    S: MessageSink + Send,
{
    let (tx, rx) = sync_channel::<Vec<Record>>(4);
    let (back_tx, back_rx) = sync_channel::<Vec<Record>>(4);
    std::thread::scope(|scope| {
        let writer = scope.spawn(move || {
            let mut log = log;
            for mut batch in rx {
                // By reference: a record is a few hundred bytes, not worth moving out.
                for r in &batch {
                    log.record(r)?;
                }
                batch.clear();
                let _ = back_tx.try_send(batch);
            }
            log.finish()
        });
        let front = LogFront {
            snap,
            period: 1.0 / rate,
            next_sample: 0,
            next_t: 0.0,
            batch: Vec::with_capacity(BATCH),
            tx: Some(tx),
            recycled: back_rx,
        };
        let r = simulate(front);
        let w = writer.join().unwrap_or_else(|_| {
            Err(mcap::McapError::Io(std::io::Error::other(
                "the log writer thread panicked",
            )))
        });
        (r, w)
    })
}

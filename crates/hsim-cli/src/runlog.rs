//! Reading an hsim log back: the scenario, the outcome, the jumps and the /state samples (for
//! `hsim inspect` and `hsim plot`); or a sweep's runs in one file ([`Ensemble`], for `hsim plot`).

use crate::log::state::{StateSample, SCHEMA_NAME};
use crate::log::trajectory::{extra_names, Trajectory};
use crate::scenario::{ScenarioFile, SpaceFile};
use crate::{outln, Error};
use prost::Message;
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::path::Path;

mod check;
mod ensemble;

pub use check::{Covered, Damage, LogRecord};
pub use ensemble::{Disc, Ensemble, EnsembleRun, Point};

/// One /events entry.
#[derive(Debug, Clone, Serialize)]
pub struct Event {
    /// Simulated time (s).
    pub t: f64,
    /// Which set fired.
    pub kind: String,
    /// The full message.
    pub message: String,
}

/// The resolved scenario of a log: in the plane or in space.
#[derive(Debug, Clone)]
pub enum Parameters {
    /// A run in the plane.
    Plane(Box<ScenarioFile>),
    /// A run in space.
    Space(Box<SpaceFile>),
}

impl Parameters {
    /// Reads the JSON of the metadata's `parameters`: a scenario in space where its points
    /// have three coordinates.
    fn from_json(text: &str) -> Option<Self> {
        match serde_json::from_str::<ScenarioFile>(text) {
            Ok(p) => Some(Parameters::Plane(Box::new(p))),
            Err(_) => serde_json::from_str::<SpaceFile>(text)
                .ok()
                .map(|p| Parameters::Space(Box::new(p))),
        }
    }

    /// The scenario in the plane (None in space).
    pub fn plane(&self) -> Option<&ScenarioFile> {
        match self {
            Parameters::Plane(p) => Some(p),
            Parameters::Space(_) => None,
        }
    }

    /// The outcome's settings.
    pub fn outcome(&self) -> &controllers::OutcomeParams {
        match self {
            Parameters::Plane(p) => &p.outcome,
            Parameters::Space(p) => &p.outcome,
        }
    }
}

/// What a log holds, read back.
#[derive(Debug, Clone, Serialize)]
pub struct RunLog {
    /// The file.
    pub file: String,
    /// Metadata "scenario" (hsim version, revision, parameters as JSON).
    pub scenario: BTreeMap<String, String>,
    /// The scenario the run used, every default filled in (metadata "scenario", "parameters").
    #[serde(skip)]
    pub parameters: Parameters,
    /// The attached scenario file as given.
    pub scenario_toml: String,
    /// Metadata "outcome".
    pub outcome: BTreeMap<String, String>,
    /// Every jump.
    pub events: Vec<Event>,
    /// Every /state sample (omitted from JSON output).
    #[serde(skip)]
    pub states: Vec<StateSample>,
    /// Message counts by topic.
    pub topics: BTreeMap<String, u64>,
    /// Every /state sample with the law's own states, and every jump, as columns (read by
    /// [`read_trajectory`] only).
    #[serde(skip)]
    pub trajectory: Option<Trajectory>,
}

impl RunLog {
    /// The run's name.
    pub fn name(&self) -> &str {
        self.scenario
            .get("name")
            .map_or(self.file.as_str(), String::as_str)
    }
}

/// Which /state samples a read keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Samples {
    /// None (`hsim inspect`): memory does not grow with the log.
    None,
    /// About this many, evenly spaced, plus every sample where q, p or c changes and the one
    /// before it (so that step plots keep their edges), plus the last (`hsim plot`).
    Decimated(usize),
    /// Every one.
    All,
}

/// /state samples kept while the file streams past: when the buffer is full, every other
/// evenly spaced sample is dropped and the stride doubles; samples at edges stay.
struct Kept {
    policy: Samples,
    window: Option<(f64, f64)>,
    kept: Vec<(StateSample, bool)>,
    last: Option<StateSample>,
    stride: u64,
    seen: u64,
}

impl Kept {
    fn new(policy: Samples, window: Option<(f64, f64)>) -> Self {
        Self {
            policy,
            window,
            kept: Vec::new(),
            last: None,
            stride: 1,
            seen: 0,
        }
    }

    fn push(&mut self, s: StateSample) {
        if self.window.is_some_and(|(t0, t1)| s.t < t0 || s.t > t1) {
            return;
        }
        let max = match self.policy {
            Samples::None => return,
            Samples::All => usize::MAX,
            Samples::Decimated(max) => max.max(2),
        };
        let changed = self
            .last
            .is_some_and(|p| p.q != s.q || p.p != s.p || p.c != s.c);
        if changed {
            let same = |a: &StateSample, b: &StateSample| a.t == b.t && a.j == b.j;
            if let Some(p) = self.last {
                if self.kept.last().is_none_or(|(k, _)| !same(k, &p)) {
                    self.kept.push((p, true));
                }
            }
        }
        if changed || self.seen.is_multiple_of(self.stride) {
            self.kept.push((s, changed));
        }
        self.seen += 1;
        self.last = Some(s);
        if self.kept.iter().filter(|(_, edge)| !edge).count() > 2 * max {
            let mut k = 0;
            self.kept.retain(|(_, edge)| {
                k += usize::from(!edge);
                *edge || k % 2 == 1
            });
            self.stride *= 2;
        }
    }

    fn finish(mut self) -> Vec<StateSample> {
        if let Some(l) = self.last.filter(|_| self.policy != Samples::None) {
            if self
                .kept
                .last()
                .is_none_or(|(k, _)| k.t != l.t || k.j != l.j)
            {
                self.kept.push((l, false));
            }
        }
        self.kept.into_iter().map(|(s, _)| s).collect()
    }
}

/// What a linear read of the file has collected so far.
struct Collected {
    /// Topic and message encoding of each channel.
    topics_by_channel: BTreeMap<u16, (String, Encoding)>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    scenario_toml: Option<String>,
    events: Vec<Event>,
    states: Kept,
    topics: BTreeMap<String, u64>,
    messages: u64,
    /// The first /world message (protobuf): an ensemble's source and obstacles.
    world: Option<Vec<u8>>,
    /// The path of each `/runs/<run id>/trajectory` message (an ensemble's), with its run id.
    paths: Vec<(String, Vec<Point>)>,
    /// The trajectory, when asked for: every protobuf /state and /events message.
    trajectory: Option<Trajectory>,
}

impl Collected {
    /// Takes one record of the file.
    fn record(&mut self, r: mcap::records::Record<'_>) -> Result<(), String> {
        use mcap::records::Record;
        match r {
            Record::Channel(c) => {
                let enc = match c.message_encoding.as_str() {
                    "json" => Encoding::Json,
                    _ => Encoding::Protobuf,
                };
                self.topics_by_channel.insert(c.id, (c.topic, enc));
            }
            Record::Metadata(m) => {
                self.metadata.insert(m.name, m.metadata);
            }
            Record::Schema { header, data } if header.name == SCHEMA_NAME => {
                if let Some(t) = self.trajectory.as_mut() {
                    let names = extra_names(&data).map_err(|e| format!("{SCHEMA_NAME}: {e}"))?;
                    *t = Trajectory::new(names);
                }
            }
            Record::Attachment { header, data, .. } if header.name == "scenario.toml" => {
                self.scenario_toml = Some(String::from_utf8_lossy(&data).into_owned());
            }
            Record::Message { header, data } => {
                let (topic, enc) = self
                    .topics_by_channel
                    .get(&header.channel_id)
                    .cloned()
                    .unwrap_or((String::new(), Encoding::Protobuf));
                self.message(&topic, enc, header.log_time, &data)?;
                *self.topics.entry(topic).or_insert(0) += 1;
                self.messages += 1;
            }
            _ => {}
        }
        Ok(())
    }

    fn message(
        &mut self,
        topic: &str,
        enc: Encoding,
        log_time: u64,
        data: &[u8],
    ) -> Result<(), String> {
        if let (Some(t), Encoding::Protobuf) = (self.trajectory.as_mut(), enc) {
            match topic {
                "/state" => t.push_state(data).map_err(|e| format!("/state: {e}"))?,
                "/events" => t
                    .push_event(log_time, data)
                    .map_err(|e| format!("/events: {e}"))?,
                _ => {}
            }
        }
        match topic {
            "/events" => {
                let (kind, message) = enc.event(data).map_err(|e| format!("/events: {e}"))?;
                self.events.push(Event {
                    t: log_time as f64 * 1e-9,
                    kind,
                    message,
                });
            }
            "/state" if self.states.policy != Samples::None => {
                let s = enc.state(data).map_err(|e| format!("/state: {e}"))?;
                self.states.push(s)
            }
            "/world" if self.world.is_none() && enc == Encoding::Protobuf => {
                self.world = Some(data.to_vec());
            }
            _ => {
                if let Some(id) = ensemble::run_of_topic(topic) {
                    let path = ensemble::path(data).map_err(|e| format!("{topic}: {e}"))?;
                    self.paths.push((id.to_string(), path));
                }
            }
        }
        Ok(())
    }
}

/// How a channel's messages are encoded: protobuf since hsim writes through the Foxglove SDK;
/// JSON in the logs of earlier versions, which stay readable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Protobuf,
    Json,
}

/// The fields of foxglove.Log that hsim reads back from a JSON log.
#[derive(serde::Deserialize)]
struct JsonLog {
    name: String,
    message: String,
}

impl Encoding {
    fn event(self, data: &[u8]) -> Result<(String, String), String> {
        match self {
            Encoding::Protobuf => foxglove::messages::Log::decode(data)
                .map(|l| (l.name, l.message))
                .map_err(|e| e.to_string()),
            Encoding::Json => serde_json::from_slice::<JsonLog>(data)
                .map(|l| (l.name, l.message))
                .map_err(|e| e.to_string()),
        }
    }

    fn state(self, data: &[u8]) -> Result<StateSample, String> {
        match self {
            Encoding::Protobuf => StateSample::decode(data).map_err(|e| e.to_string()),
            Encoding::Json => serde_json::from_slice(data).map_err(|e| e.to_string()),
        }
    }
}

/// Reads `path` with every /state sample ([`read_with`]).
pub fn read(path: &Path) -> Result<RunLog, Error> {
    read_with(path, Samples::All)
}

/// Reads `path` in one pass, keeping the /state samples `samples` says: memory is bounded by a
/// chunk and the samples kept, not by the file. A file that is not a complete hsim log is
/// [`Error::NotALog`], saying what is missing and how far it could be read.
pub fn read_with(path: &Path, samples: Samples) -> Result<RunLog, Error> {
    read_window(path, samples, None)
}

/// [`read_with`], keeping only the /state samples with t0 <= t <= t1 when `window` is
/// (t0, t1): the policy's budget is spent on that stretch (`hsim plot --t-range`).
///
/// Every length in the file is checked against what holds it before anything is allocated
/// (`check::walk`), and every CRC it carries (chunks, attachment, data and summary sections)
/// before its bytes are used: a damaged log is [`Error::DamagedLog`], naming the record.
pub fn read_window(
    path: &Path,
    samples: Samples,
    window: Option<(f64, f64)>,
) -> Result<RunLog, Error> {
    match read_file(path, samples, window, false)? {
        Log::Run(log) => Ok(*log),
        Log::Ensemble(_) => Err(Error::NotALog {
            path: path.to_path_buf(),
            reason: "a sweep's runs in one file (metadata `sweep`), not a run's log".into(),
        }),
    }
}

/// Reads `path` as [`read_with`] does without keeping [`StateSample`]s, and with its
/// [`RunLog::trajectory`]: every /state sample with the law's own states and every jump, as
/// a run asked for its trajectory gives them ([`crate::runner::RunOptions::trajectory`]).
pub fn read_trajectory(path: &Path) -> Result<RunLog, Error> {
    match read_file(path, Samples::None, None, true)? {
        Log::Run(log) => Ok(*log),
        Log::Ensemble(_) => Err(Error::NotALog {
            path: path.to_path_buf(),
            reason: "a sweep's runs in one file (metadata `sweep`), not a run's log".into(),
        }),
    }
}

/// What an hsim file holds: a run's log, or a sweep's runs in one file (`hsim sweep
/// --mcap-ensemble`).
#[derive(Debug, Clone)]
pub enum Log {
    /// A run's log.
    Run(Box<RunLog>),
    /// A sweep's runs in one file.
    Ensemble(Ensemble),
}

/// Reads `path` as [`read_with`] does, and also an ensemble file: which one it is, by its
/// metadata (`scenario` for a run's log, else `sweep`). An ensemble's runs each need their
/// metadata record `runs/<run id>`, with a status.
pub fn read_log(path: &Path, samples: Samples) -> Result<Log, Error> {
    read_file(path, samples, None, false)
}

fn read_file(
    path: &Path,
    samples: Samples,
    window: Option<(f64, f64)>,
    trajectory: bool,
) -> Result<Log, Error> {
    let meta = std::fs::metadata(path).map_err(|e| Error::read(path, e))?;
    if !meta.is_file() {
        return Err(Error::NotALog {
            path: path.to_path_buf(),
            reason: "not a regular file".into(),
        });
    }
    let mut file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    let layout = check::walk(path, &mut file, meta.len())?;
    file.rewind().map_err(|e| Error::read(path, e))?;
    let mut got = Collected {
        topics_by_channel: BTreeMap::new(),
        metadata: BTreeMap::new(),
        scenario_toml: None,
        events: Vec::new(),
        states: Kept::new(samples, window),
        topics: BTreeMap::new(),
        messages: 0,
        world: None,
        paths: Vec::new(),
        trajectory: trajectory.then(Trajectory::default),
    };
    Pass {
        path,
        layout: &layout,
        size: meta.len(),
        offset: 0,
    }
    .read(&mut file, &mut got)?;
    finish(path, got)
}

/// One pass of the `mcap` crate's linear reader over a walked file, with every CRC checked.
struct Pass<'a> {
    path: &'a Path,
    layout: &'a check::Layout,
    size: u64,
    /// Bytes handed to the reader so far.
    offset: u64,
}

impl Pass<'_> {
    fn read(&mut self, file: &mut std::fs::File, got: &mut Collected) -> Result<(), Error> {
        use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
        use std::io::Read;
        let mut reader = LinearReader::new_with_options(
            LinearReaderOptions::default()
                .with_prevalidate_chunk_crcs(true)
                .with_validate_data_section_crc(true)
                .with_validate_summary_section_crc(true)
                .with_record_length_limit(self.layout.longest),
        );
        // The summary repeats what the data section holds: its records are only checked.
        let mut in_summary = false;
        while let Some(event) = reader.next_event() {
            match event.map_err(|e| self.reader_error(e, got))? {
                LinearReadEvent::ReadRequest(need) => {
                    let left = self.size - self.offset;
                    if need as u64 > left {
                        let damage = check::Damage::Unreadable(format!(
                            "the reader asks for {need} bytes at byte {}, the file holds {left}",
                            self.offset
                        ));
                        return Err(self.damaged(damage));
                    }
                    let n = file
                        .read(reader.insert(need))
                        .map_err(|e| Error::read(self.path, e))?;
                    reader.notify_read(n);
                    self.offset += n as u64;
                }
                LinearReadEvent::Record { data, opcode } => {
                    if !in_summary {
                        self.record(opcode, data, got)?;
                    }
                    in_summary |= opcode == mcap::records::op::DATA_END;
                }
            }
        }
        Ok(())
    }

    /// Parses a record of the data section that `got` uses.
    fn record(&self, opcode: u8, data: &[u8], got: &mut Collected) -> Result<(), Error> {
        use mcap::records::op;
        // The /state schema only for a trajectory: it names the law's own states.
        let schema = opcode == op::SCHEMA && got.trajectory.is_some();
        if ![op::CHANNEL, op::METADATA, op::ATTACHMENT, op::MESSAGE].contains(&opcode) && !schema {
            return Ok(());
        }
        check::fields(opcode, data).map_err(|d| self.damaged(d))?;
        let r = mcap::parse_record(opcode, data).map_err(|e| self.reader_error(e, got))?;
        got.record(r).map_err(|e| Error::NotALog {
            path: self.path.to_path_buf(),
            reason: format!("{e}, {}", self.so_far(got)),
        })
    }

    fn so_far(&self, got: &Collected) -> String {
        format!("after {} messages and {} bytes", got.messages, self.offset)
    }

    /// The record being read is damaged.
    fn damaged(&self, damage: check::Damage) -> Error {
        check::damaged(self.path, self.layout.at(self.offset), damage)
    }

    /// What an error of the `mcap` crate says of the file.
    fn reader_error(&self, e: mcap::McapError, got: &Collected) -> Error {
        use check::{Covered, Damage};
        use mcap::McapError as M;
        let crc = |covered, saved, calculated| Damage::Crc {
            covered,
            saved,
            calculated,
        };
        let (record, damage) = match e {
            M::BadChunkCrc { saved, calculated } => (
                self.layout.at(self.offset),
                crc(Covered::Chunk, saved, calculated),
            ),
            M::BadAttachmentCrc { saved, calculated } => (
                self.layout.at(self.offset),
                crc(Covered::Attachment, saved, calculated),
            ),
            M::BadDataCrc { saved, calculated } => {
                let unchecked = self.layout.unchecked();
                let covered = Covered::DataSection { unchecked };
                let record = self.layout.first(mcap::records::op::DATA_END);
                (record, crc(covered, saved, calculated))
            }
            M::BadSummaryCrc { saved, calculated } => (
                self.layout.first(mcap::records::op::FOOTER),
                crc(Covered::SummarySection, saved, calculated),
            ),
            M::DecompressionError(e) => (self.layout.at(self.offset), Damage::Decompression(e)),
            // The file is read here, not by the reader: its I/O errors are a decoder's.
            M::Io(e) => (
                self.layout.at(self.offset),
                Damage::Decompression(e.to_string()),
            ),
            M::UnsupportedCompression(_) => {
                return Error::NotALog {
                    path: self.path.to_path_buf(),
                    reason: format!("{e}, {}", self.so_far(got)),
                }
            }
            e => (self.layout.at(self.offset), Damage::Unreadable(causes(&e))),
        };
        check::damaged(self.path, record, damage)
    }
}

/// An error and its causes, "error: cause: cause".
fn causes(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text = format!("{text}: {c}");
        cause = c.source();
    }
    text
}

fn finish(path: &Path, mut got: Collected) -> Result<Log, Error> {
    let not = |reason: &str| Error::NotALog {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    };
    if !got.metadata.contains_key("scenario") && got.metadata.contains_key("sweep") {
        let file = path.display().to_string();
        return ensemble::finish(file, got.metadata, got.world.as_deref(), got.paths)
            .map(Log::Ensemble)
            .map_err(|reason| not(&reason));
    }
    let scenario = got
        .metadata
        .remove("scenario")
        .ok_or_else(|| not("no `scenario` metadata"))?;
    let parameters = scenario
        .get("parameters")
        .and_then(|p| Parameters::from_json(p))
        .ok_or_else(|| not("the `scenario` metadata has no readable `parameters`"))?;
    let outcome = got
        .metadata
        .remove("outcome")
        .ok_or_else(|| not("no `outcome` metadata: the run did not finish writing it"))?;
    Ok(Log::Run(Box::new(RunLog {
        file: path.display().to_string(),
        scenario,
        parameters,
        scenario_toml: got.scenario_toml.unwrap_or_default(),
        outcome,
        events: got.events,
        states: got.states.finish(),
        topics: got.topics,
        trajectory: got.trajectory,
    })))
}

/// `hsim inspect`: the scenario, the outcome and the jumps of a log, as text or JSON.
pub fn inspect(path: &Path, json: bool, out: &mut dyn Write) -> Result<(), Error> {
    let log = read_with(path, Samples::None)?;
    if json {
        let text = serde_json::to_string_pretty(&log).map_err(|e| Error::Stdout(e.into()))?;
        return outln!(out, "{text}");
    }
    let get = |m: &BTreeMap<String, String>, k: &str| m.get(k).cloned().unwrap_or_default();
    outln!(
        out,
        "{}: run {:?}, hsim {} (revision {})",
        log.file,
        log.name(),
        get(&log.scenario, "hsim_version"),
        get(&log.scenario, "git_revision")
    )?;
    outln!(out, "\noutcome:")?;
    for (k, v) in &log.outcome {
        outln!(out, "  {k:<16} {v}")?;
    }
    outln!(out, "\njumps ({}):", log.events.len())?;
    for e in &log.events {
        outln!(out, "  {}", e.message)?;
    }
    outln!(out, "\nmessages:")?;
    for (t, n) in &log.topics {
        outln!(out, "  {t:<12} {n}")?;
    }
    outln!(
        out,
        "\nscenario ({}):\n{}",
        get(&log.scenario, "scenario_file"),
        log.scenario_toml.trim_end()
    )
}

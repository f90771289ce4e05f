//! From records to messages, and from messages to an MCAP file (docs/log-format.md).
//! [`Encoder`] turns the flat [`Record`]s of a run into protobuf messages on the log's topics
//! and hands them to a [`MessageSink`]: the MCAP file ([`McapSink`]), the live view
//! (`super::live`), or both. It knows the run only through records, so it is the same for
//! every controller.

use super::field::{self, FieldArea};
use super::foxglove::{self as fg, timestamp};
use super::state;
use super::{nanos, outcome_metadata, JumpSide, Record, HSIM_VERSION};
use crate::scenario::LogCompression;
use controllers::space::{Signal3, Sphere};
use controllers::{JumpKind, Obstacle, Outcome, Signal, Snapshot};
use foxglove::messages::{log::Level, FrameTransform, Grid, Log, PosesInFrame, SceneUpdate};
use foxglove::Encode;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, McapError, WriteOptions, Writer};
use prost::Message;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// Most poses kept for /trajectory: the path is decimated by doubling its stride when full.
const TRAJECTORY_POSES: usize = 4000;

/// The log's topics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topic {
    /// hsim.State, every sample.
    State,
    /// foxglove.FrameTransform map -> vehicle, every sample.
    Tf,
    /// foxglove.SceneUpdate: the source and the obstacles or spheres, at t = 0 and while they
    /// move.
    World,
    /// foxglove.Log: one per jump.
    Events,
    /// foxglove.SceneUpdate: the heading arrow and the sensor disc, when c changes.
    Vehicle,
    /// foxglove.PosesInFrame: the decimated path, at the end.
    Trajectory,
    /// foxglove.Grid: the field J at t = 0, once.
    Field,
}

impl Topic {
    /// Every topic, in channel order.
    pub const ALL: [Topic; 7] = [
        Topic::State,
        Topic::Tf,
        Topic::World,
        Topic::Events,
        Topic::Vehicle,
        Topic::Trajectory,
        Topic::Field,
    ];

    /// The topic's name.
    pub fn name(self) -> &'static str {
        match self {
            Topic::State => "/state",
            Topic::Tf => "/tf",
            Topic::World => "/world",
            Topic::Events => "/events",
            Topic::Vehicle => "/vehicle",
            Topic::Trajectory => "/trajectory",
            Topic::Field => "/field",
        }
    }

    /// The schema's name and data (a protobuf FileDescriptorSet); `extra` names the extra
    /// fields of /state, which has the field z for a run in `space`.
    pub fn schema(self, extra: &[&str], space: bool) -> (String, Cow<'static, [u8]>) {
        let sdk = match self {
            Topic::State => {
                let schema = state::schema(extra, space);
                return (state::SCHEMA_NAME.into(), Cow::Owned(schema));
            }
            Topic::Tf => FrameTransform::get_schema(),
            Topic::World | Topic::Vehicle => SceneUpdate::get_schema(),
            Topic::Events => Log::get_schema(),
            Topic::Trajectory => PosesInFrame::get_schema(),
            Topic::Field => Grid::get_schema(),
        };
        // Every SDK message type has a schema.
        let s = sdk.expect("the Foxglove SDK ships a schema for each message type");
        (s.name, s.data)
    }

    pub(crate) fn index(self) -> usize {
        self as usize
    }
}

/// The message encoding of every channel.
pub const ENCODING: &str = "protobuf";

/// Where encoded messages go.
pub trait MessageSink {
    /// One message on `topic` at log time `ns`.
    fn message(&mut self, topic: Topic, ns: u64, data: &[u8]) -> Result<(), McapError>;
}

impl<S: MessageSink> MessageSink for Option<S> {
    fn message(&mut self, topic: Topic, ns: u64, data: &[u8]) -> Result<(), McapError> {
        match self {
            Some(s) => s.message(topic, ns, data),
            None => Ok(()),
        }
    }
}

impl<A: MessageSink, B: MessageSink> MessageSink for (A, B) {
    fn message(&mut self, topic: Topic, ns: u64, data: &[u8]) -> Result<(), McapError> {
        self.0.message(topic, ns, data)?;
        self.1.message(topic, ns, data)
    }
}

/// What the log needs to know of the run before it starts.
pub struct Header<'a> {
    /// Names of the controller's extra states (the extra fields of /state).
    pub extra_names: Vec<&'static str>,
    /// The obstacles and the signal, drawn on /world and /field.
    pub world: World<'a>,
    /// Where /field samples the signal.
    pub field: FieldArea,
    /// The scenario file's name, for /events.
    pub source_file: String,
    /// The scenario's text, attached.
    pub scenario_text: String,
    /// Metadata "scenario".
    pub metadata: BTreeMap<String, String>,
    /// Chunk compression of the file.
    pub compression: LogCompression,
}

impl Header<'_> {
    /// The run is in space.
    pub fn in_space(&self) -> bool {
        matches!(self.world, World::Space { .. })
    }
}

/// What /world and /field draw: a run's obstacles and signal.
#[derive(Debug, Clone, Copy)]
pub enum World<'a> {
    /// In the plane: discs and the plane's signal (its source may move).
    Plane {
        /// The obstacles.
        obstacles: &'a [Obstacle],
        /// The signal.
        signal: &'a Signal,
    },
    /// In space (docs/model.md §10): spheres and the signal in three variables.
    Space {
        /// The spheres.
        spheres: &'a [Sphere],
        /// The signal.
        signal: &'a Signal3,
    },
}

impl World<'_> {
    /// /world at t = 0.
    pub(crate) fn scene(&self) -> SceneUpdate {
        self.scene_at(0)
    }

    /// /world at `ns`: the source and the obstacles where they are then (docs/model.md §2.1,
    /// §10.9).
    fn scene_at(&self, ns: u64) -> SceneUpdate {
        match self {
            World::Plane { obstacles, signal } => {
                fg::world(ns, obstacles, signal.target_at(ns as f64 * 1e-9))
            }
            World::Space { spheres, signal } => fg::world3(ns, spheres, signal.target),
        }
    }

    /// /field.
    fn grid(&self, area: &FieldArea) -> Grid {
        match self {
            World::Plane { signal, .. } => field::grid(area, signal),
            World::Space { signal, .. } => field::grid3(area, signal),
        }
    }

    /// A copy of the obstacles and the signal when any of them moves: an obstacle or the source
    /// in the plane, a sphere in space.
    fn moving(&self) -> Option<MovingWorld> {
        match *self {
            World::Plane { obstacles, signal }
                if obstacles.iter().any(Obstacle::moves) || signal.moves() =>
            {
                Some(MovingWorld::Plane(obstacles.to_vec(), signal.clone()))
            }
            World::Space { spheres, signal } if spheres.iter().any(Sphere::moves) => {
                Some(MovingWorld::Space(spheres.to_vec(), *signal))
            }
            _ => None,
        }
    }
}

/// The obstacles and the signal of a [`World`] that moves, kept by the encoder for /world at
/// every sample.
enum MovingWorld {
    /// In the plane.
    Plane(Vec<Obstacle>, Signal),
    /// In space.
    Space(Vec<Sphere>, Signal3),
}

impl MovingWorld {
    /// The world it keeps.
    fn world(&self) -> World<'_> {
        match self {
            MovingWorld::Plane(obstacles, signal) => World::Plane { obstacles, signal },
            MovingWorld::Space(spheres, signal) => World::Space { spheres, signal },
        }
    }
}

/// Turns records into messages for a sink.
pub struct Encoder<S> {
    sink: S,
    buf: Vec<u8>,
    tf: FrameTransform,
    source_file: String,
    last_logged: Option<(u64, u64)>,
    /// Sensor radius last drawn on /vehicle.
    drawn_c: Option<f64>,
    /// The decimated path: (position, (heading, pitch)), every `path_stride`-th sample.
    path: Vec<([f64; 3], (f64, f64))>,
    path_stride: u64,
    samples: u64,
    outcome: Option<Outcome>,
    /// With moving obstacles, a moving source or moving spheres: the obstacles and the signal,
    /// for /world at every sample, and the time /world was last sent.
    moving: Option<(MovingWorld, u64)>,
    /// A run in space: /vehicle draws the sensor as a ball.
    space: bool,
}

impl<S: MessageSink> Encoder<S> {
    /// Starts the messages of a run on `sink` with /world and /field.
    pub fn new(sink: S, header: &Header<'_>) -> Result<Self, McapError> {
        let mut e = Self {
            sink,
            buf: Vec::with_capacity(1024),
            tf: fg::frame_transform(),
            source_file: header.source_file.clone(),
            last_logged: None,
            drawn_c: None,
            path: Vec::with_capacity(TRAJECTORY_POSES),
            path_stride: 1,
            samples: 0,
            outcome: None,
            moving: header.world.moving().map(|w| (w, 0)),
            space: header.in_space(),
        };
        e.send(Topic::World, 0, &header.world.scene())?;
        e.send(Topic::Field, 0, &header.world.grid(&header.field))?;
        Ok(e)
    }

    fn send<M: Message>(&mut self, topic: Topic, ns: u64, msg: &M) -> Result<(), McapError> {
        self.buf.clear();
        // A Vec grows as needed: encoding into it cannot fail.
        let _ = Message::encode(msg, &mut self.buf);
        self.sink.message(topic, ns, &self.buf)
    }

    /// Takes one record.
    pub fn record(&mut self, r: &Record) -> Result<(), McapError> {
        match r {
            Record::Sample(s) => self.sample(s),
            Record::Jump {
                before,
                after,
                kind,
            } => self.jump(*before, *after, *kind),
            Record::Outcome(o) => {
                self.outcome = Some((**o).clone());
                Ok(())
            }
        }
    }

    /// /state and /tf for a sample, /vehicle when c changed; a repeated (t, j) or a sample with
    /// a non-finite number (which no panel can draw) is not written.
    fn sample(&mut self, s: &Snapshot) -> Result<(), McapError> {
        let ns = nanos(s.time.t);
        if self.last_logged == Some((ns, s.time.j)) || !s.is_finite() {
            return Ok(());
        }
        self.buf.clear();
        state::encode(ns, s, &mut self.buf);
        self.sink.message(Topic::State, ns, &self.buf)?;
        // Taken out and put back, so that its frame names are not allocated again.
        let mut tf = std::mem::take(&mut self.tf);
        let at = [s.position[0], s.position[1], s.z];
        fg::set_frame_transform(&mut tf, ns, at, (s.heading, s.pitch));
        let sent = self.send(Topic::Tf, ns, &tf);
        self.tf = tf;
        sent?;
        self.move_world(ns)?;
        if self.drawn_c != Some(s.c) {
            let scene = match self.space {
                true => fg::vehicle3(ns, s.c),
                false => fg::vehicle(ns, s.c),
            };
            self.send(Topic::Vehicle, ns, &scene)?;
            self.drawn_c = Some(s.c);
        }
        self.keep_pose(at, (s.heading, s.pitch));
        self.last_logged = Some((ns, s.time.j));
        Ok(())
    }

    /// /world again at `ns` when obstacles, spheres or the source move and it was last sent
    /// earlier.
    fn move_world(&mut self, ns: u64) -> Result<(), McapError> {
        let Some((world, sent)) = self.moving.take() else {
            return Ok(());
        };
        let r = match ns > sent {
            true => self.send(Topic::World, ns, &world.world().scene_at(ns)),
            false => Ok(()),
        };
        self.moving = Some((world, ns.max(sent)));
        r
    }

    /// Every `path_stride`-th sample goes into the path; when it is full, every other pose is
    /// dropped and the stride doubles.
    fn keep_pose(&mut self, pos: [f64; 3], attitude: (f64, f64)) {
        if self.samples.is_multiple_of(self.path_stride) {
            if self.path.len() == TRAJECTORY_POSES {
                let mut k = 0;
                self.path.retain(|_| {
                    k += 1;
                    k % 2 == 1
                });
                self.path_stride *= 2;
            }
            if self.samples.is_multiple_of(self.path_stride) {
                self.path.push((pos, attitude));
            }
        }
        self.samples += 1;
    }

    /// The /events entry of a jump.
    fn jump(&mut self, b: JumpSide, a: JumpSide, kind: JumpKind) -> Result<(), McapError> {
        let ns = nanos(b.time.t);
        let r = |s: &JumpSide| {
            s.logic
                .stored
                .map_or("none".to_string(), |r| r.0.to_string())
        };
        let (lb, la) = (&b.logic, &a.logic);
        let message = format!(
            "{} at t = {:.6} s, j = {} -> {}: q {} -> {}, p {} -> {}, c {} -> {}, r {} -> {}",
            kind.as_str(),
            b.time.t,
            b.time.j,
            a.time.j,
            lb.q.number(),
            la.q.number(),
            lb.p(),
            la.p(),
            lb.c,
            la.c,
            r(&b),
            r(&a),
        );
        let log = Log {
            timestamp: Some(timestamp(ns)),
            level: Level::Info as i32,
            message,
            name: kind.as_str().into(),
            file: self.source_file.clone(),
            line: 0,
        };
        self.send(Topic::Events, ns, &log)
    }

    /// Writes /trajectory and returns the sink with the run's outcome (None if the run sent
    /// none).
    pub fn finish(mut self) -> Result<(S, Option<Outcome>), McapError> {
        let ns = self.last_logged.map_or(0, |(ns, _)| ns);
        let traj = fg::trajectory(ns, &self.path);
        self.send(Topic::Trajectory, ns, &traj)?;
        Ok((self.sink, self.outcome))
    }
}

/// How hsim writes every MCAP file: its library string, and `compression` of its chunks at
/// level 1 on the writing thread (no worker threads, so that the bytes never depend on them).
pub(crate) fn write_options(compression: LogCompression) -> WriteOptions {
    WriteOptions::new()
        .library(format!("hsim {HSIM_VERSION}"))
        .compression(match compression {
            LogCompression::Zstd => Some(mcap::Compression::Zstd),
            LogCompression::Lz4 => Some(mcap::Compression::Lz4),
            LogCompression::None => None,
        })
        .compression_level(1)
        .compression_threads(0)
}

/// An MCAP file: schemas, channels, metadata and attachment at the start, messages as they
/// come, the outcome and the summary at the end.
pub struct McapSink<W: Write + Seek> {
    writer: Writer<W>,
    channels: [u16; Topic::ALL.len()],
    seq: u32,
}

impl<W: Write + Seek> McapSink<W> {
    /// Opens the log on `w` and writes the schemas, channels, metadata and attachment.
    pub fn new(w: W, header: &Header<'_>) -> Result<Self, McapError> {
        let mut writer = write_options(header.compression).create(w)?;
        let mut channels = [0u16; Topic::ALL.len()];
        let mut schema_ids: BTreeMap<String, u16> = BTreeMap::new();
        for topic in Topic::ALL {
            let (name, data) = topic.schema(&header.extra_names, header.in_space());
            let id = match schema_ids.get(&name) {
                Some(id) => *id,
                None => {
                    let id = writer.add_schema(&name, ENCODING, &data)?;
                    schema_ids.insert(name, id);
                    id
                }
            };
            channels[topic.index()] =
                writer.add_channel(id, topic.name(), ENCODING, &BTreeMap::new())?;
        }
        writer.write_metadata(&Metadata {
            name: "scenario".into(),
            metadata: header.metadata.clone(),
        })?;
        writer.attach(&Attachment {
            log_time: 0,
            create_time: 0,
            name: "scenario.toml".into(),
            media_type: "application/toml".into(),
            data: Cow::Borrowed(header.scenario_text.as_bytes()),
        })?;
        Ok(Self {
            writer,
            channels,
            seq: 0,
        })
    }

    /// Writes the outcome (when there is one), finishes the file (summary, indexes, CRCs) and
    /// returns the writer's sink.
    pub fn finish(mut self, outcome: Option<&Outcome>) -> Result<W, McapError> {
        if let Some(o) = outcome {
            self.writer.write_metadata(&Metadata {
                name: "outcome".into(),
                metadata: outcome_metadata(o),
            })?;
        }
        self.writer.finish()?;
        Ok(self.writer.into_inner())
    }
}

impl<W: Write + Seek> MessageSink for McapSink<W> {
    #[inline]
    fn message(&mut self, topic: Topic, ns: u64, data: &[u8]) -> Result<(), McapError> {
        self.seq = self.seq.wrapping_add(1);
        let header = MessageHeader {
            channel_id: self.channels[topic.index()],
            sequence: self.seq,
            log_time: ns,
            publish_time: ns,
        };
        self.writer.write_to_known_channel(&header, data)
    }
}

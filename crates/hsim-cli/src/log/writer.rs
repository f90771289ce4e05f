//! The MCAP writer of one run: channels, schemas, metadata and attachment at the start, then
//! records as they come, then /trajectory and the outcome (docs/log-format.md). It knows the
//! run only through flat [`Record`]s, so it is the same for every controller.

use super::foxglove::{
    ArrowPrimitive, Color, CylinderPrimitive, FrameTransform, Log, Pose, PosesInFrame, Quaternion,
    SceneEntity, SceneUpdate, SpherePrimitive, Timestamp, Vector3,
};
use super::state::{self, StateMsg};
use super::{nanos, outcome_metadata, JumpSide, Record, HSIM_VERSION};
use controllers::{JumpKind, Obstacle, Outcome, Snapshot, Vec2};
use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, McapError, WriteOptions, Writer};
use serde::Serialize;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::{Seek, Write};

const LOG_SCHEMA: &str = include_str!("../../schemas/foxglove/Log.json");
const SCENE_UPDATE_SCHEMA: &str = include_str!("../../schemas/foxglove/SceneUpdate.json");
const FRAME_TRANSFORM_SCHEMA: &str = include_str!("../../schemas/foxglove/FrameTransform.json");
const POSES_IN_FRAME_SCHEMA: &str = include_str!("../../schemas/foxglove/PosesInFrame.json");

/// Most poses kept for /trajectory: the path is decimated by doubling its stride when full.
const TRAJECTORY_POSES: usize = 4000;

/// What the log needs to know of the run before it starts.
pub struct Header<'a> {
    /// Names of the controller's extra states (the extra fields of /state).
    pub extra_names: Vec<&'static str>,
    /// The obstacles and the source, drawn on /world.
    pub obstacles: &'a [Obstacle],
    /// The source.
    pub target: Vec2,
    /// The scenario file's name, for /events.
    pub source_file: String,
    /// The scenario's text, attached.
    pub scenario_text: String,
    /// Metadata "scenario".
    pub metadata: BTreeMap<String, String>,
}

/// Channel ids.
struct Channels {
    state: u16,
    tf: u16,
    events: u16,
    vehicle: u16,
    trajectory: u16,
}

/// Writes one run's MCAP log.
pub struct McapLog<W: Write + Seek> {
    writer: Writer<W>,
    ch: Channels,
    buf: Vec<u8>,
    seq: u32,
    extra_names: Vec<&'static str>,
    source_file: String,
    last_logged: Option<(u64, u64)>,
    /// Sensor radius last drawn on /vehicle.
    drawn_c: Option<f64>,
    /// The decimated path: (position, heading), every `path_stride`-th sample.
    path: Vec<(Vec2, f64)>,
    path_stride: u64,
    samples: u64,
    outcome: Option<Outcome>,
}

fn add_channels<W: Write + Seek>(
    w: &mut Writer<W>,
    extra: &[&str],
) -> Result<(Channels, u16), McapError> {
    let schema = serde_json::to_vec(&state::schema(extra)).map_err(|e| McapError::Io(e.into()))?;
    let none = BTreeMap::new();
    let state_id = w.add_schema("hsim.State", "jsonschema", &schema)?;
    let tf_id = w.add_schema(
        "foxglove.FrameTransform",
        "jsonschema",
        FRAME_TRANSFORM_SCHEMA.as_bytes(),
    )?;
    let scene_id = w.add_schema(
        "foxglove.SceneUpdate",
        "jsonschema",
        SCENE_UPDATE_SCHEMA.as_bytes(),
    )?;
    let log_id = w.add_schema("foxglove.Log", "jsonschema", LOG_SCHEMA.as_bytes())?;
    let state = w.add_channel(state_id, "/state", "json", &none)?;
    let tf = w.add_channel(tf_id, "/tf", "json", &none)?;
    let world = w.add_channel(scene_id, "/world", "json", &none)?;
    let events = w.add_channel(log_id, "/events", "json", &none)?;
    let vehicle = w.add_channel(scene_id, "/vehicle", "json", &none)?;
    let poses_id = w.add_schema(
        "foxglove.PosesInFrame",
        "jsonschema",
        POSES_IN_FRAME_SCHEMA.as_bytes(),
    )?;
    let trajectory = w.add_channel(poses_id, "/trajectory", "json", &none)?;
    Ok((
        Channels {
            state,
            tf,
            events,
            vehicle,
            trajectory,
        },
        world,
    ))
}

/// /world: the source and the obstacles in frame `map`.
fn world(obstacles: &[Obstacle], target: Vec2) -> SceneUpdate {
    let mut e = SceneEntity::new(0, "map", "world", false);
    e.spheres.push(SpherePrimitive {
        pose: Pose::planar(target[0], target[1], 0.0),
        size: Vector3 {
            x: 0.08,
            y: 0.08,
            z: 0.08,
        },
        color: Color {
            r: 0.1,
            g: 0.7,
            b: 0.2,
            a: 1.0,
        },
    });
    e.cylinders = obstacles
        .iter()
        .map(|o| CylinderPrimitive {
            pose: Pose::planar(o.center[0], o.center[1], 0.0),
            size: Vector3 {
                x: 2.0 * o.radius,
                y: 2.0 * o.radius,
                z: 0.02,
            },
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: Color {
                r: 0.8,
                g: 0.2,
                b: 0.2,
                a: 0.9,
            },
        })
        .collect();
    SceneUpdate {
        deletions: vec![],
        entities: vec![e],
    }
}

/// /vehicle, in the frame "vehicle" (frame-locked, so it moves with /tf): a heading arrow and
/// the sensor disc of radius c.
fn vehicle(ns: u64, c: f64) -> SceneUpdate {
    let mut e = SceneEntity::new(ns, "vehicle", "vehicle", true);
    e.metadata.push(super::foxglove::KeyValuePair {
        key: "sensor_radius".into(),
        value: format!("{c}"),
    });
    let origin = Pose {
        position: Vector3::planar(0.0, 0.0),
        orientation: Quaternion::IDENTITY,
    };
    e.arrows.push(ArrowPrimitive {
        pose: origin,
        shaft_length: 0.08,
        shaft_diameter: 0.01,
        head_length: 0.03,
        head_diameter: 0.025,
        color: Color {
            r: 1.0,
            g: 0.8,
            b: 0.1,
            a: 1.0,
        },
    });
    e.cylinders.push(CylinderPrimitive {
        pose: origin,
        size: Vector3 {
            x: 2.0 * c,
            y: 2.0 * c,
            z: 0.005,
        },
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: Color {
            r: 0.2,
            g: 0.5,
            b: 1.0,
            a: 0.25,
        },
    });
    SceneUpdate {
        deletions: vec![],
        entities: vec![e],
    }
}

impl<W: Write + Seek> McapLog<W> {
    /// Opens the log on `w` and writes the schemas, channels, /world, metadata and attachment.
    pub fn new(w: W, header: Header<'_>) -> Result<Self, McapError> {
        let opts = WriteOptions::new()
            .library(format!("hsim {HSIM_VERSION}"))
            .compression_level(1)
            .compression_threads(0);
        let mut writer = opts.create(w)?;
        let (ch, world_ch) = add_channels(&mut writer, &header.extra_names)?;
        writer.write_metadata(&Metadata {
            name: "scenario".into(),
            metadata: header.metadata,
        })?;
        writer.attach(&Attachment {
            log_time: 0,
            create_time: 0,
            name: "scenario.toml".into(),
            media_type: "application/toml".into(),
            data: Cow::Borrowed(header.scenario_text.as_bytes()),
        })?;
        let mut log = Self {
            writer,
            ch,
            buf: Vec::with_capacity(1024),
            seq: 0,
            extra_names: header.extra_names,
            source_file: header.source_file,
            last_logged: None,
            drawn_c: None,
            path: Vec::with_capacity(TRAJECTORY_POSES),
            path_stride: 1,
            samples: 0,
            outcome: None,
        };
        log.message(world_ch, 0, &world(header.obstacles, header.target))?;
        Ok(log)
    }

    fn message<T: Serialize>(&mut self, channel: u16, ns: u64, msg: &T) -> Result<(), McapError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, msg).map_err(|e| McapError::Io(e.into()))?;
        self.seq = self.seq.wrapping_add(1);
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.seq,
            log_time: ns,
            publish_time: ns,
        };
        self.writer.write_to_known_channel(&header, &self.buf)
    }

    /// Writes one record.
    pub fn record(&mut self, r: Record) -> Result<(), McapError> {
        match r {
            Record::Sample(s) => self.sample(&s),
            Record::Jump {
                before,
                after,
                kind,
            } => self.jump(before, after, kind),
            Record::Outcome(o) => {
                self.outcome = Some(*o);
                Ok(())
            }
        }
    }

    /// /state and /tf for a sample, /vehicle when c changed; a repeated (t, j) or a sample with
    /// a non-finite number (JSON has no NaN) is not written.
    fn sample(&mut self, s: &Snapshot) -> Result<(), McapError> {
        let ns = nanos(s.time.t);
        if self.last_logged == Some((ns, s.time.j)) || !s.is_finite() {
            return Ok(());
        }
        let names = std::mem::take(&mut self.extra_names);
        let r = self.message(
            self.ch.state,
            ns,
            &StateMsg {
                ns,
                s,
                names: &names,
            },
        );
        self.extra_names = names;
        r?;
        let tf = FrameTransform {
            timestamp: Timestamp::of(ns),
            parent_frame_id: "map",
            child_frame_id: "vehicle",
            translation: Vector3::planar(s.position[0], s.position[1]),
            rotation: Quaternion::yaw(s.heading),
        };
        self.message(self.ch.tf, ns, &tf)?;
        if self.drawn_c != Some(s.c) {
            self.message(self.ch.vehicle, ns, &vehicle(ns, s.c))?;
            self.drawn_c = Some(s.c);
        }
        self.keep_pose(s.position, s.heading);
        self.last_logged = Some((ns, s.time.j));
        Ok(())
    }

    /// Every `path_stride`-th sample goes into the path; when it is full, every other pose is
    /// dropped and the stride doubles.
    fn keep_pose(&mut self, pos: Vec2, heading: f64) {
        if self.samples % self.path_stride == 0 {
            if self.path.len() == TRAJECTORY_POSES {
                let mut k = 0;
                self.path.retain(|_| {
                    k += 1;
                    k % 2 == 1
                });
                self.path_stride *= 2;
            }
            if self.samples % self.path_stride == 0 {
                self.path.push((pos, heading));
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
            timestamp: Timestamp::of(ns),
            level: 2,
            message,
            name: kind.as_str().into(),
            file: self.source_file.clone(),
            line: 0,
        };
        self.message(self.ch.events, ns, &log)
    }

    /// Writes /trajectory and the outcome, finishes the file (summary, indexes, CRCs) and
    /// returns the writer's sink.
    pub fn finish(mut self) -> Result<W, McapError> {
        let ns = self.last_logged.map_or(0, |(ns, _)| ns);
        let traj = PosesInFrame {
            timestamp: Timestamp::of(ns),
            frame_id: "map",
            poses: self
                .path
                .iter()
                .map(|(p, h)| Pose::planar(p[0], p[1], *h))
                .collect(),
        };
        self.message(self.ch.trajectory, ns, &traj)?;
        if let Some(o) = &self.outcome {
            let metadata = outcome_metadata(o);
            self.writer.write_metadata(&Metadata {
                name: "outcome".into(),
                metadata,
            })?;
        }
        self.writer.finish()?;
        Ok(self.writer.into_inner())
    }
}

//! The MCAP log of one run (../shared/spec/LOGS.md), written by an observer of the engine.

use controllers::{FlowLaw, HybridController, JumpKind, Logic, Outcome, Vec2};
use hybrid_core::{HybridTime, Observer, Sample, State, Termination};
use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, WriteOptions, Writer};
use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;
use serde_json::json;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};

const LOG_SCHEMA: &str = include_str!("../schemas/foxglove/Log.json");
const SCENE_UPDATE_SCHEMA: &str = include_str!("../schemas/foxglove/SceneUpdate.json");
const FRAME_TRANSFORM_SCHEMA: &str = include_str!("../schemas/foxglove/FrameTransform.json");
const POSES_IN_FRAME_SCHEMA: &str = include_str!("../schemas/foxglove/PosesInFrame.json");

/// Most poses kept for /trajectory: the path is decimated by doubling its stride when full.
const TRAJECTORY_POSES: usize = 4000;

/// Version string recorded in every log.
pub const HSIM_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Simulated seconds to MCAP nanoseconds.
fn nanos(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

#[derive(Serialize)]
struct Timestamp {
    sec: u64,
    nsec: u64,
}

impl Timestamp {
    fn of(ns: u64) -> Self {
        Self {
            sec: ns / 1_000_000_000,
            nsec: ns % 1_000_000_000,
        }
    }
}

#[derive(Serialize)]
struct Xyz {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Serialize)]
struct Quaternion {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

#[derive(Serialize)]
struct Pose {
    position: Xyz,
    orientation: Quaternion,
}

/// A foxglove.PosesInFrame payload.
#[derive(Serialize)]
struct PosesInFrame {
    timestamp: Timestamp,
    frame_id: &'static str,
    poses: Vec<Pose>,
}

/// A foxglove.FrameTransform payload.
#[derive(Serialize)]
struct FrameTransform {
    timestamp: Timestamp,
    parent_frame_id: &'static str,
    child_frame_id: &'static str,
    translation: Xyz,
    rotation: Quaternion,
}

/// The /vehicle scene in the frame "vehicle" (frame-locked, so it moves with /tf): a heading
/// arrow and the sensor disc of radius c.
fn vehicle_message(ns: u64, c: f64) -> serde_json::Value {
    let ident = json!({"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0});
    json!({
        "deletions": [],
        "entities": [{
            "timestamp": Timestamp::of(ns),
            "frame_id": "vehicle",
            "id": "vehicle",
            "lifetime": {"sec": 0, "nsec": 0},
            "frame_locked": true,
            "metadata": [{"key": "sensor_radius", "value": format!("{c}")}],
            "arrows": [{
                "pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": ident},
                "shaft_length": 0.08,
                "shaft_diameter": 0.01,
                "head_length": 0.03,
                "head_diameter": 0.025,
                "color": {"r": 1.0, "g": 0.8, "b": 0.1, "a": 1.0}
            }],
            "cubes": [],
            "spheres": [],
            "cylinders": [{
                "pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": ident},
                "size": {"x": 2.0 * c, "y": 2.0 * c, "z": 0.005},
                "bottom_scale": 1.0,
                "top_scale": 1.0,
                "color": {"r": 0.2, "g": 0.5, "b": 1.0, "a": 0.25}
            }],
            "lines": [],
            "triangles": [],
            "texts": [],
            "models": []
        }]
    })
}

/// The outcome as MCAP metadata (string values).
pub fn outcome_metadata(o: &Outcome) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert("status".into(), o.status.as_str().into());
    m.insert("termination".into(), o.termination.into());
    m.insert("final_distance".into(), format!("{}", o.final_distance));
    m.insert("converged".into(), o.converged.to_string());
    m.insert("collided".into(), o.collided.to_string());
    m.insert(
        "min_clearance".into(),
        o.min_clearance.map_or(String::new(), |c| format!("{c}")),
    );
    m.insert("jumps_d1a".into(), o.jumps.d1a.to_string());
    m.insert("jumps_d1b".into(), o.jumps.d1b.to_string());
    m.insert("jumps_d2".into(), o.jumps.d2.to_string());
    m.insert("jumps_d3".into(), o.jumps.d3.to_string());
    m.insert("jumps".into(), o.jumps.total().to_string());
    m.insert(
        "first_arrival".into(),
        o.first_arrival.map_or(String::new(), |t| format!("{t}")),
    );
    m.insert("t_end".into(), format!("{}", o.t_end));
    m.insert("steps".into(), o.steps.to_string());
    m
}

/// The JSON schema of hsim.State for a controller whose extra states are `names` (LOGS.md
/// schema rules: every property typed, no nullable types, no arrays of arrays, q a oneOf of
/// consts).
pub fn state_schema(names: &[&str]) -> serde_json::Value {
    let num = |d: &str| json!({"type": "number", "description": d});
    let mut props = serde_json::Map::new();
    props.insert(
        "timestamp".into(),
        json!({
            "type": "object",
            "title": "time",
            "description": "Simulated time (same instant as the log time)",
            "properties": {
                "sec": {"type": "integer", "minimum": 0},
                "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}
            },
            "required": ["sec", "nsec"]
        }),
    );
    props.insert("t".into(), num("Ordinary time t (s)"));
    props.insert(
        "j".into(),
        json!({"type": "integer", "minimum": 0, "description": "Jump counter j"}),
    );
    props.insert("x".into(), num("Vehicle position x (m)"));
    props.insert("y".into(), num("Vehicle position y (m)"));
    props.insert("heading".into(), num("Vehicle heading (rad)"));
    props.insert(
        "q".into(),
        json!({
            "description": "Mode q: 1 passes the stored obstacle below, 2 above",
            "oneOf": [
                {"title": "below", "const": 1},
                {"title": "above", "const": 2}
            ]
        }),
    );
    props.insert(
        "p".into(),
        json!({"type": "integer", "minimum": 0, "description": "Obstacles handled p"}),
    );
    props.insert(
        "r".into(),
        json!({"type": "integer", "minimum": -1, "description": "Index of the stored obstacle (-1: none)"}),
    );
    props.insert("c".into(), num("Sensor radius c (m)"));
    props.insert("J".into(), num("Signal J at the vehicle"));
    props.insert(
        "J_q".into(),
        num("Localization function J_q at the vehicle"),
    );
    props.insert("distance".into(), num("Distance to the source (m)"));
    for n in names {
        props.insert((*n).into(), num("Controller state"));
    }
    let required: Vec<String> = props.keys().cloned().collect();
    json!({
        "title": "hsim.State",
        "description": "State of an hsim run on hybrid time (t, j)",
        "type": "object",
        "properties": props,
        "required": required
    })
}

/// One /state payload, serialised without intermediate allocation.
struct StateMsg<'a, const N: usize> {
    ns: u64,
    t: f64,
    j: u64,
    pos: Vec2,
    heading: f64,
    logic: &'a Logic,
    signal: f64,
    jq: f64,
    distance: f64,
    names: &'a [&'static str],
    extra: &'a [f64],
}

impl<const N: usize> Serialize for StateMsg<'_, N> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(None)?;
        m.serialize_entry("timestamp", &Timestamp::of(self.ns))?;
        m.serialize_entry("t", &self.t)?;
        m.serialize_entry("j", &self.j)?;
        m.serialize_entry("x", &self.pos[0])?;
        m.serialize_entry("y", &self.pos[1])?;
        m.serialize_entry("heading", &self.heading)?;
        m.serialize_entry("q", &self.logic.q)?;
        m.serialize_entry("p", &self.logic.p)?;
        m.serialize_entry("r", &self.logic.r.map_or(-1, |i| i as i64))?;
        m.serialize_entry("c", &self.logic.c)?;
        m.serialize_entry("J", &self.signal)?;
        m.serialize_entry("J_q", &self.jq)?;
        m.serialize_entry("distance", &self.distance)?;
        for (n, v) in self.names.iter().zip(self.extra) {
            m.serialize_entry(n, v)?;
        }
        m.end()
    }
}

/// The writer with its reusable payload buffer and sequence counter.
struct Sink<W: Write + Seek> {
    writer: Writer<W>,
    buf: Vec<u8>,
    seq: u32,
}

impl<W: Write + Seek> Sink<W> {
    fn write<T: Serialize>(
        &mut self,
        channel: u16,
        ns: u64,
        msg: &T,
    ) -> Result<(), mcap::McapError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, msg).map_err(|e| {
            mcap::McapError::Io(std::io::Error::new(std::io::ErrorKind::InvalidData, e))
        })?;
        self.seq = self.seq.wrapping_add(1);
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.seq,
            log_time: ns,
            publish_time: ns,
        };
        self.writer.write_to_known_channel(&header, &self.buf)
    }
}

/// Writes a run into an MCAP file: /state and /tf for every sample it is given, /state before
/// and after and /events at every jump, /world at t = 0, the scenario as metadata and
/// attachment. [`Decimator`] decides which samples reach it.
pub struct McapLogger<'a, W: Write + Seek, L, const N: usize> {
    sink: Sink<W>,
    ctrl: &'a HybridController<L>,
    state_ch: u16,
    tf_ch: u16,
    events_ch: u16,
    extra_idx: Vec<usize>,
    extra_names: Vec<&'static str>,
    extra: Vec<f64>,
    last_logged: Option<(u64, u64)>,
    source_file: String,
    error: Option<mcap::McapError>,
    vehicle_ch: u16,
    trajectory_ch: u16,
    /// Sensor radius last drawn on /vehicle.
    drawn_c: Option<f64>,
    /// The decimated path: (log time, position, heading), every `path_stride`-th sample.
    path: Vec<(u64, Vec2, f64)>,
    path_stride: u64,
    samples: u64,
    outcome: Option<Outcome>,
}

impl<'a, W: Write + Seek, L: FlowLaw<N>, const N: usize> McapLogger<'a, W, L, N> {
    /// Opens the log on `w` and writes the schemas, channels, /world, metadata and attachment.
    pub fn new(
        w: W,
        ctrl: &'a HybridController<L>,
        source_file: &str,
        scenario_text: &str,
        metadata: BTreeMap<String, String>,
    ) -> Result<Self, mcap::McapError> {
        let opts = WriteOptions::new()
            .library(format!("hsim {HSIM_VERSION}"))
            .compression_level(1)
            .compression_threads(0);
        let mut writer = opts.create(w)?;
        let names = ctrl.law.state_names();
        let (extra_idx, extra_names): (Vec<usize>, Vec<&'static str>) = names
            .iter()
            .enumerate()
            .filter(|(_, n)| !matches!(**n, "x" | "y" | "heading"))
            .map(|(i, n)| (i, *n))
            .unzip();
        let schema = serde_json::to_vec(&state_schema(&extra_names)).expect("static schema");
        let no_meta = BTreeMap::new();
        let state_schema_id = writer.add_schema("hsim.State", "jsonschema", &schema)?;
        let state_ch = writer.add_channel(state_schema_id, "/state", "json", &no_meta)?;
        let tf_schema = writer.add_schema(
            "foxglove.FrameTransform",
            "jsonschema",
            FRAME_TRANSFORM_SCHEMA.as_bytes(),
        )?;
        let tf_ch = writer.add_channel(tf_schema, "/tf", "json", &no_meta)?;
        let world_schema = writer.add_schema(
            "foxglove.SceneUpdate",
            "jsonschema",
            SCENE_UPDATE_SCHEMA.as_bytes(),
        )?;
        let world_ch = writer.add_channel(world_schema, "/world", "json", &no_meta)?;
        let log_schema = writer.add_schema("foxglove.Log", "jsonschema", LOG_SCHEMA.as_bytes())?;
        let events_ch = writer.add_channel(log_schema, "/events", "json", &no_meta)?;
        let vehicle_ch = writer.add_channel(world_schema, "/vehicle", "json", &no_meta)?;
        let poses_schema = writer.add_schema(
            "foxglove.PosesInFrame",
            "jsonschema",
            POSES_IN_FRAME_SCHEMA.as_bytes(),
        )?;
        let trajectory_ch = writer.add_channel(poses_schema, "/trajectory", "json", &no_meta)?;

        writer.write_metadata(&Metadata {
            name: "scenario".into(),
            metadata,
        })?;
        writer.attach(&Attachment {
            log_time: 0,
            create_time: 0,
            name: "scenario.toml".into(),
            media_type: "application/toml".into(),
            data: Cow::Borrowed(scenario_text.as_bytes()),
        })?;

        let mut me = Self {
            sink: Sink {
                writer,
                buf: Vec::with_capacity(1024),
                seq: 0,
            },
            ctrl,
            state_ch,
            tf_ch,
            events_ch,
            extra: vec![0.0; extra_idx.len()],
            extra_idx,
            extra_names,
            last_logged: None,
            source_file: source_file.to_string(),
            error: None,
            vehicle_ch,
            trajectory_ch,
            drawn_c: None,
            path: Vec::with_capacity(TRAJECTORY_POSES),
            path_stride: 1,
            samples: 0,
            outcome: None,
        };
        let world = me.world_message();
        me.sink.write(world_ch, 0, &world)?;
        Ok(me)
    }

    fn world_message(&self) -> serde_json::Value {
        let ts = json!({"sec": 0, "nsec": 0});
        let ident = json!({"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0});
        let target = self.ctrl.setting.signal.target();
        let cylinders: Vec<serde_json::Value> = self
            .ctrl
            .setting
            .obstacles
            .iter()
            .map(|o| {
                json!({
                    "pose": {"position": {"x": o.center[0], "y": o.center[1], "z": 0.0}, "orientation": ident},
                    "size": {"x": 2.0 * o.radius, "y": 2.0 * o.radius, "z": 0.02},
                    "bottom_scale": 1.0,
                    "top_scale": 1.0,
                    "color": {"r": 0.8, "g": 0.2, "b": 0.2, "a": 0.9}
                })
            })
            .collect();
        json!({
            "deletions": [],
            "entities": [{
                "timestamp": ts,
                "frame_id": "map",
                "id": "world",
                "lifetime": {"sec": 0, "nsec": 0},
                "frame_locked": false,
                "metadata": [],
                "arrows": [],
                "cubes": [],
                "spheres": [{
                    "pose": {"position": {"x": target[0], "y": target[1], "z": 0.0}, "orientation": ident},
                    "size": {"x": 0.08, "y": 0.08, "z": 0.08},
                    "color": {"r": 0.1, "g": 0.7, "b": 0.2, "a": 1.0}
                }],
                "cylinders": cylinders,
                "lines": [],
                "triangles": [],
                "texts": [],
                "models": []
            }]
        })
    }

    fn write_state(&mut self, s: Sample<'_, N, Logic>) -> Result<(), mcap::McapError> {
        let ns = nanos(s.time.t);
        if self.last_logged == Some((ns, s.time.j)) {
            return Ok(());
        }
        let setting = &self.ctrl.setting;
        let pos = self.ctrl.law.position(s.x);
        let heading = self.ctrl.law.heading(s.x);
        let signal = setting
            .signal
            .value(&setting.perturbation.measured_at(&pos));
        let jq = setting.localization(&pos, s.d.q, s.d);
        let distance = (pos - setting.signal.target()).norm();
        for (slot, &i) in self.extra.iter_mut().zip(&self.extra_idx) {
            *slot = s.x[i];
        }
        // serde_json writes non-finite numbers as null, which the schema forbids: such a sample
        // (the last one of a diverged run, or J_q inside a wedge) is not logged.
        let all_finite = [pos[0], pos[1], heading, signal, jq, distance, s.d.c]
            .iter()
            .chain(&self.extra)
            .all(|v| v.is_finite());
        if !all_finite {
            return Ok(());
        }
        let msg = StateMsg::<N> {
            ns,
            t: s.time.t,
            j: s.time.j,
            pos,
            heading,
            logic: s.d,
            signal,
            jq,
            distance,
            names: &self.extra_names,
            extra: &self.extra,
        };
        self.sink.write(self.state_ch, ns, &msg)?;
        let (sh, ch) = (0.5 * heading).sin_cos();
        let tf = FrameTransform {
            timestamp: Timestamp::of(ns),
            parent_frame_id: "map",
            child_frame_id: "vehicle",
            translation: Xyz {
                x: pos[0],
                y: pos[1],
                z: 0.0,
            },
            rotation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: sh,
                w: ch,
            },
        };
        self.sink.write(self.tf_ch, ns, &tf)?;
        if self.drawn_c != Some(s.d.c) {
            let v = vehicle_message(ns, s.d.c);
            self.sink.write(self.vehicle_ch, ns, &v)?;
            self.drawn_c = Some(s.d.c);
        }
        if self.samples % self.path_stride == 0 {
            if self.path.len() == TRAJECTORY_POSES {
                // Full: keep every other pose and sample half as often from now on.
                let mut k = 0;
                self.path.retain(|_| {
                    k += 1;
                    k % 2 == 1
                });
                self.path_stride *= 2;
            }
            if self.samples % self.path_stride == 0 {
                self.path.push((ns, pos, heading));
            }
        }
        self.samples += 1;
        self.last_logged = Some((ns, s.time.j));
        Ok(())
    }

    /// Records the run's outcome, written as the metadata record "outcome" at the end.
    pub fn set_outcome(&mut self, o: Outcome) {
        self.outcome = Some(o);
    }

    fn trajectory_message(&self) -> PosesInFrame {
        let ns = self.last_logged.map_or(0, |(ns, _)| ns);
        let poses = self
            .path
            .iter()
            .map(|(_, p, h)| {
                let (sh, ch) = (0.5 * h).sin_cos();
                Pose {
                    position: Xyz {
                        x: p[0],
                        y: p[1],
                        z: 0.0,
                    },
                    orientation: Quaternion {
                        x: 0.0,
                        y: 0.0,
                        z: sh,
                        w: ch,
                    },
                }
            })
            .collect();
        PosesInFrame {
            timestamp: Timestamp::of(ns),
            frame_id: "map",
            poses,
        }
    }

    fn keep(&mut self, r: Result<(), mcap::McapError>) {
        if let Err(e) = r {
            if self.error.is_none() {
                self.error = Some(e);
            }
        }
    }

    /// Writes /trajectory and the outcome, finishes the file (summary, indexes, CRCs) and
    /// returns the writer's sink.
    pub fn finish(mut self) -> Result<W, mcap::McapError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let ns = self.last_logged.map_or(0, |(ns, _)| ns);
        let traj = self.trajectory_message();
        self.sink.write(self.trajectory_ch, ns, &traj)?;
        if let Some(o) = &self.outcome {
            self.sink.writer.write_metadata(&Metadata {
                name: "outcome".into(),
                metadata: outcome_metadata(o),
            })?;
        }
        self.sink.writer.finish()?;
        Ok(self.sink.writer.into_inner())
    }
}

/// What a log records: samples of the solution and jumps.
pub trait LogSink<const N: usize> {
    /// A sample of the solution.
    fn state(&mut self, s: Sample<'_, N, Logic>);
    /// A jump, with the state before and after.
    fn jump(&mut self, before: Sample<'_, N, Logic>, after: Sample<'_, N, Logic>, e: JumpKind);
}

impl<W: Write + Seek, L: FlowLaw<N>, const N: usize> LogSink<N> for McapLogger<'_, W, L, N> {
    fn state(&mut self, s: Sample<'_, N, Logic>) {
        if self.error.is_none() {
            let r = self.write_state(s);
            self.keep(r);
        }
    }

    fn jump(&mut self, b: Sample<'_, N, Logic>, a: Sample<'_, N, Logic>, e: JumpKind) {
        if self.error.is_some() {
            return;
        }
        let r = self.write_state(b);
        self.keep(r);
        let r = self.write_state(a);
        self.keep(r);
        let ns = nanos(b.time.t);
        let msg = json!({
            "timestamp": Timestamp::of(ns),
            "level": 2,
            "message": format!(
                "{} at t = {:.6} s, j = {} -> {}: q {} -> {}, p {} -> {}, c {} -> {}, r {} -> {}",
                e.as_str(), b.time.t, b.time.j, a.time.j, b.d.q, a.d.q, b.d.p, a.d.p, b.d.c, a.d.c,
                b.d.r.map_or("none".to_string(), |i| i.to_string()),
                a.d.r.map_or("none".to_string(), |i| i.to_string()),
            ),
            "name": e.as_str(),
            "file": self.source_file,
            "line": 0
        });
        let r = self.sink.write(self.events_ch, ns, &msg);
        self.keep(r);
    }
}

/// The observer in front of a log: passes on one sample per 1 / rate simulated seconds (the
/// first step at or after each sample time), every jump, and the first and last points.
pub struct Decimator<S> {
    sink: S,
    period: f64,
    next_sample: u64,
}

impl<S> Decimator<S> {
    /// A decimator at `rate` samples per simulated second in front of `sink`.
    pub fn new(sink: S, rate: f64) -> Self {
        Self {
            sink,
            period: 1.0 / rate,
            next_sample: 0,
        }
    }

    /// The sink behind it.
    pub fn into_inner(self) -> S {
        self.sink
    }
}

impl<const N: usize, S: LogSink<N>> Observer<N, Logic, JumpKind> for Decimator<S> {
    fn on_start(&mut self, s: Sample<'_, N, Logic>) {
        self.sink.state(s);
        self.next_sample = 1;
    }

    #[inline]
    fn on_step(&mut self, s: Sample<'_, N, Logic>) {
        if s.time.t < self.next_sample as f64 * self.period {
            return;
        }
        self.sink.state(s);
        self.next_sample = (s.time.t / self.period).floor() as u64 + 1;
    }

    fn on_jump(&mut self, b: Sample<'_, N, Logic>, a: Sample<'_, N, Logic>, e: &JumpKind) {
        self.sink.jump(b, a, *e);
    }

    fn on_end(&mut self, s: Sample<'_, N, Logic>, _t: Termination) {
        self.sink.state(s);
    }
}

/// One record on its way to the writer thread.
enum Record<const N: usize> {
    State(HybridTime, State<N>, Logic),
    Jump(HybridTime, State<N>, Logic, State<N>, Logic, JumpKind),
    Outcome(Box<Outcome>),
}

const BATCH: usize = 4096;

/// A sink that hands records in batches to a writer on another thread, so that serialising and
/// compressing the log overlaps the simulation. Batches are recycled: no allocation per sample
/// once the first few batches exist.
pub struct ChannelSink<const N: usize> {
    batch: Vec<Record<N>>,
    tx: Option<SyncSender<Vec<Record<N>>>>,
    recycled: Receiver<Vec<Record<N>>>,
}

impl<const N: usize> ChannelSink<N> {
    fn push(&mut self, r: Record<N>) {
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
        if let Some(tx) = &self.tx {
            // A writer that has stopped (after an error) reports it when joined.
            if tx.send(full).is_err() {
                self.tx = None;
            }
        }
    }

    /// Sends what is left with the run's outcome and closes the channel.
    pub fn close(mut self, outcome: &Outcome) {
        self.push(Record::Outcome(Box::new(outcome.clone())));
        self.flush();
        self.tx = None;
    }
}

impl<const N: usize> LogSink<N> for ChannelSink<N> {
    #[inline]
    fn state(&mut self, s: Sample<'_, N, Logic>) {
        self.push(Record::State(s.time, *s.x, *s.d));
    }

    fn jump(&mut self, b: Sample<'_, N, Logic>, a: Sample<'_, N, Logic>, e: JumpKind) {
        self.push(Record::Jump(b.time, *b.x, *b.d, *a.x, *a.d, e));
    }
}

/// Runs `simulate` with a [`ChannelSink`] while `logger` writes on a scoped thread; returns what
/// `simulate` returned and the finished logger's sink.
pub fn with_background_log<'a, W, L, const N: usize, R>(
    logger: McapLogger<'a, W, L, N>,
    simulate: impl FnOnce(ChannelSink<N>) -> R,
) -> (R, Result<W, mcap::McapError>)
where
    W: Write + Seek + Send,
    L: FlowLaw<N> + Sync,
{
    let (tx, rx) = sync_channel::<Vec<Record<N>>>(4);
    let (back_tx, back_rx) = sync_channel::<Vec<Record<N>>>(4);
    std::thread::scope(|scope| {
        let writer = scope.spawn(move || {
            let mut logger = logger;
            for mut batch in rx {
                for r in batch.drain(..) {
                    match r {
                        Record::State(time, x, d) => logger.state(Sample { time, x: &x, d: &d }),
                        Record::Jump(time, xb, db, xa, da, e) => logger.jump(
                            Sample {
                                time,
                                x: &xb,
                                d: &db,
                            },
                            Sample {
                                time: HybridTime::new(time.t, time.j + 1),
                                x: &xa,
                                d: &da,
                            },
                            e,
                        ),
                        Record::Outcome(o) => logger.set_outcome(*o),
                    }
                }
                let _ = back_tx.try_send(batch);
            }
            logger.finish()
        });
        let sink = ChannelSink {
            batch: Vec::with_capacity(BATCH),
            tx: Some(tx),
            recycled: back_rx,
        };
        let r = simulate(sink);
        let w = writer.join().unwrap_or_else(|_| {
            Err(mcap::McapError::Io(std::io::Error::other(
                "the log writer thread panicked",
            )))
        });
        (r, w)
    })
}

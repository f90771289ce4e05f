//! The Foxglove message types hsim writes, as typed payloads in their JSON encoding
//! (docs/log-format.md). Field names and shapes are those of the `@foxglove/schemas` JSON
//! schemas shipped under `schemas/foxglove/`, against which CI validates every message.

use serde::Serialize;

/// A time in seconds and nanoseconds.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Timestamp {
    /// Whole seconds.
    pub sec: u64,
    /// Nanoseconds.
    pub nsec: u64,
}

impl Timestamp {
    /// The timestamp of `ns` nanoseconds.
    pub fn of(ns: u64) -> Self {
        Self {
            sec: ns / 1_000_000_000,
            nsec: ns % 1_000_000_000,
        }
    }
}

/// A point or vector in 3D.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl Vector3 {
    /// (x, y, 0).
    pub fn planar(x: f64, y: f64) -> Self {
        Self { x, y, z: 0.0 }
    }
}

/// A rotation.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Quaternion {
    /// No rotation.
    pub const IDENTITY: Self = Self {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };

    /// A rotation by `heading` about z.
    pub fn yaw(heading: f64) -> Self {
        let (s, c) = (0.5 * heading).sin_cos();
        Self {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }
}

/// A position and orientation.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Pose {
    /// Position.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

impl Pose {
    /// At (x, y, 0) with heading `heading`.
    pub fn planar(x: f64, y: f64, heading: f64) -> Self {
        Self {
            position: Vector3::planar(x, y),
            orientation: Quaternion::yaw(heading),
        }
    }
}

/// An RGBA colour, components in [0, 1].
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Alpha.
    pub a: f64,
}

/// A key and value attached to an entity.
#[derive(Debug, Clone, Serialize)]
pub struct KeyValuePair {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}

/// foxglove.ArrowPrimitive.
#[derive(Debug, Clone, Serialize)]
pub struct ArrowPrimitive {
    /// Where the arrow starts, pointing along +x.
    pub pose: Pose,
    /// Shaft length.
    pub shaft_length: f64,
    /// Shaft diameter.
    pub shaft_diameter: f64,
    /// Head length.
    pub head_length: f64,
    /// Head diameter.
    pub head_diameter: f64,
    /// Colour.
    pub color: Color,
}

/// foxglove.SpherePrimitive.
#[derive(Debug, Clone, Serialize)]
pub struct SpherePrimitive {
    /// Centre.
    pub pose: Pose,
    /// Diameters.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// foxglove.CylinderPrimitive.
#[derive(Debug, Clone, Serialize)]
pub struct CylinderPrimitive {
    /// Centre.
    pub pose: Pose,
    /// Diameters and height.
    pub size: Vector3,
    /// Scale of the bottom face.
    pub bottom_scale: f64,
    /// Scale of the top face.
    pub top_scale: f64,
    /// Colour.
    pub color: Color,
}

/// A kind of primitive hsim never draws (always an empty list).
#[derive(Debug, Clone, Serialize)]
pub enum Unused {}

/// foxglove.SceneEntity, with the primitives hsim uses.
#[derive(Debug, Clone, Serialize)]
pub struct SceneEntity {
    /// Time of the entity.
    pub timestamp: Timestamp,
    /// Frame.
    pub frame_id: &'static str,
    /// Identifier.
    pub id: &'static str,
    /// Zero: forever.
    pub lifetime: Timestamp,
    /// Moves with its frame.
    pub frame_locked: bool,
    /// Extra values.
    pub metadata: Vec<KeyValuePair>,
    /// Arrows.
    pub arrows: Vec<ArrowPrimitive>,
    /// Cubes (none).
    pub cubes: Vec<Unused>,
    /// Spheres.
    pub spheres: Vec<SpherePrimitive>,
    /// Cylinders.
    pub cylinders: Vec<CylinderPrimitive>,
    /// Lines (none).
    pub lines: Vec<Unused>,
    /// Triangles (none).
    pub triangles: Vec<Unused>,
    /// Texts (none).
    pub texts: Vec<Unused>,
    /// Models (none).
    pub models: Vec<Unused>,
}

impl SceneEntity {
    /// An entity with no primitives yet.
    pub fn new(ns: u64, frame_id: &'static str, id: &'static str, frame_locked: bool) -> Self {
        Self {
            timestamp: Timestamp::of(ns),
            frame_id,
            id,
            lifetime: Timestamp::of(0),
            frame_locked,
            metadata: Vec::new(),
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: Vec::new(),
            texts: Vec::new(),
            models: Vec::new(),
        }
    }
}

/// foxglove.SceneUpdate.
#[derive(Debug, Clone, Serialize)]
pub struct SceneUpdate {
    /// Deletions (none).
    pub deletions: Vec<Unused>,
    /// Entities to add or replace.
    pub entities: Vec<SceneEntity>,
}

/// foxglove.FrameTransform.
#[derive(Debug, Clone, Serialize)]
pub struct FrameTransform {
    /// Time.
    pub timestamp: Timestamp,
    /// Parent frame.
    pub parent_frame_id: &'static str,
    /// Child frame.
    pub child_frame_id: &'static str,
    /// Translation.
    pub translation: Vector3,
    /// Rotation.
    pub rotation: Quaternion,
}

/// foxglove.PosesInFrame.
#[derive(Debug, Clone, Serialize)]
pub struct PosesInFrame {
    /// Time.
    pub timestamp: Timestamp,
    /// Frame.
    pub frame_id: &'static str,
    /// Poses.
    pub poses: Vec<Pose>,
}

/// foxglove.Log.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct Log {
    /// Time.
    #[serde(skip_deserializing, default = "zero")]
    pub timestamp: Timestamp,
    /// Severity (2: info).
    pub level: u8,
    /// The text.
    pub message: String,
    /// Source name (the jump kind).
    pub name: String,
    /// Source file (the scenario file).
    pub file: String,
    /// Source line (0).
    pub line: u32,
}

fn zero() -> Timestamp {
    Timestamp::of(0)
}

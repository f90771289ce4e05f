//! The Foxglove messages hsim writes, built from the Foxglove SDK's own types
//! (`foxglove::messages`) and sent in their protobuf encoding (docs/log-format.md). The SDK
//! supplies each type's schema, a protobuf file descriptor set.

use controllers::space::{Sphere, Vec3};
use controllers::{Obstacle, Vec2};
use foxglove::messages::{
    line_primitive, ArrowPrimitive, Color, CylinderPrimitive, Duration, FrameTransform,
    KeyValuePair, LinePrimitive, Point3, Pose, PosesInFrame, Quaternion, SceneEntity, SceneUpdate,
    SpherePrimitive, Timestamp, Vector3,
};

/// The timestamp of `ns` simulated nanoseconds (from t = 0).
pub fn timestamp(ns: u64) -> Timestamp {
    // u32 seconds reach 136 years of simulated time; t_final is validated far below that.
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

fn planar(x: f64, y: f64) -> Vector3 {
    Vector3 { x, y, z: 0.0 }
}

/// A rotation by `heading` about z.
pub fn yaw(heading: f64) -> Quaternion {
    let (s, c) = (0.5 * heading).sin_cos();
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: s,
        w: c,
    }
}

/// The rotation of a vehicle with `heading` (yaw about z) and `pitch` (nose up, about the
/// rotated y axis, negative): R = Rz(psi) Ry(-theta), which takes the body's x axis to
/// (cos theta cos psi, cos theta sin psi, sin theta), the direction of docs/model.md (10.8).
/// At pitch 0 it is [`yaw`], to the bit.
pub fn attitude(heading: f64, pitch: f64) -> Quaternion {
    let (sz, cz) = (0.5 * heading).sin_cos();
    let (sp, cp) = (0.5 * pitch).sin_cos();
    // qz(psi) qy(-theta); `+ 0.0` makes a -0 product +0, as `yaw` writes it.
    Quaternion {
        x: sz * sp + 0.0,
        y: -cz * sp + 0.0,
        z: sz * cp,
        w: cz * cp,
    }
}

fn pose(x: f64, y: f64, heading: f64) -> Pose {
    pose3(x, y, 0.0, (heading, 0.0))
}

fn pose3(x: f64, y: f64, z: f64, (heading, pitch): (f64, f64)) -> Pose {
    Pose {
        position: Some(Vector3 { x, y, z }),
        orientation: Some(attitude(heading, pitch)),
    }
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

fn entity(ns: u64, frame_id: &str, id: &str, frame_locked: bool) -> SceneEntity {
    SceneEntity {
        timestamp: Some(timestamp(ns)),
        frame_id: frame_id.into(),
        id: id.into(),
        lifetime: Some(Duration::new(0, 0)),
        frame_locked,
        ..Default::default()
    }
}

fn disc(x: f64, y: f64, diameter: f64, height: f64, color: Color) -> CylinderPrimitive {
    CylinderPrimitive {
        pose: Some(pose(x, y, 0.0)),
        size: Some(Vector3 {
            x: diameter,
            y: diameter,
            z: height,
        }),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: Some(color),
    }
}

fn ball(centre: Vec3, diameter: f64, color: Color) -> SpherePrimitive {
    SpherePrimitive {
        pose: Some(pose3(centre[0], centre[1], centre[2], (0.0, 0.0))),
        size: Some(Vector3 {
            x: diameter,
            y: diameter,
            z: diameter,
        }),
        color: Some(color),
    }
}

/// The source's marker on /world.
fn source(target: Vec3) -> SpherePrimitive {
    ball(target, 0.08, color(0.1, 0.7, 0.2, 1.0))
}

/// /world at `ns`: the source and the obstacles where they are then, in frame `map`.
pub fn world(ns: u64, obstacles: &[Obstacle], target: Vec2) -> SceneUpdate {
    let t = ns as f64 * 1e-9;
    let mut e = entity(ns, "map", "world", false);
    e.spheres.push(source(Vec3::new(target[0], target[1], 0.0)));
    e.cylinders = obstacles
        .iter()
        .map(|o| {
            let red = color(0.8, 0.2, 0.2, 0.9);
            let c = o.position(t);
            disc(c[0], c[1], 2.0 * o.radius, 0.02, red)
        })
        .collect();
    SceneUpdate {
        deletions: vec![],
        entities: vec![e],
    }
}

/// /world in space at `ns` (docs/model.md §10): the source and the spheres where they are then
/// (§10.9), in frame `map`, after the source's marker in the order of the scenario's
/// `[[obstacles]]`.
pub fn world3(ns: u64, spheres: &[Sphere], target: Vec3) -> SceneUpdate {
    let t = ns as f64 * 1e-9;
    let mut e = entity(ns, "map", "world", false);
    e.spheres.push(source(target));
    let red = color(0.8, 0.2, 0.2, 0.9);
    let balls = (spheres.iter()).map(|o| ball(o.center_at(t), 2.0 * o.radius, red));
    e.spheres.extend(balls);
    SceneUpdate {
        deletions: vec![],
        entities: vec![e],
    }
}

/// /vehicle in space, in the frame "vehicle" (frame-locked): the vehicle's marker and the
/// sensor ball of radius c.
pub fn vehicle3(ns: u64, c: f64) -> SceneUpdate {
    let mut e = entity(ns, "vehicle", "vehicle", true);
    e.metadata.push(KeyValuePair {
        key: "sensor_radius".into(),
        value: format!("{c}"),
    });
    e.spheres
        .push(ball(Vec3::zeros(), 0.03, color(1.0, 0.8, 0.1, 1.0)));
    e.spheres
        .push(ball(Vec3::zeros(), 2.0 * c, color(0.2, 0.5, 1.0, 0.25)));
    SceneUpdate {
        deletions: vec![],
        entities: vec![e],
    }
}

/// /vehicle, in the frame "vehicle" (frame-locked, so it moves with /tf): a heading arrow and
/// the sensor disc of radius c.
pub fn vehicle(ns: u64, c: f64) -> SceneUpdate {
    let mut e = entity(ns, "vehicle", "vehicle", true);
    e.metadata.push(KeyValuePair {
        key: "sensor_radius".into(),
        value: format!("{c}"),
    });
    e.arrows.push(ArrowPrimitive {
        pose: Some(pose(0.0, 0.0, 0.0)),
        shaft_length: 0.08,
        shaft_diameter: 0.01,
        head_length: 0.03,
        head_diameter: 0.025,
        color: Some(color(1.0, 0.8, 0.1, 1.0)),
    });
    e.cylinders
        .push(disc(0.0, 0.0, 2.0 * c, 0.005, color(0.2, 0.5, 1.0, 0.25)));
    SceneUpdate {
        deletions: vec![],
        entities: vec![e],
    }
}

/// The /tf message, kept and updated in place for every sample so that its frame names are
/// not allocated again.
pub fn frame_transform() -> FrameTransform {
    FrameTransform {
        timestamp: Some(timestamp(0)),
        parent_frame_id: "map".into(),
        child_frame_id: "vehicle".into(),
        translation: Some(planar(0.0, 0.0)),
        rotation: Some(yaw(0.0)),
    }
}

/// Sets `tf` to the vehicle at (x, y, z) with (heading, pitch) at `ns` (z = 0 and pitch 0 in
/// the plane).
#[inline]
pub fn set_frame_transform(
    tf: &mut FrameTransform,
    ns: u64,
    [x, y, z]: [f64; 3],
    (heading, pitch): (f64, f64),
) {
    tf.timestamp = Some(timestamp(ns));
    tf.translation = Some(Vector3 { x, y, z });
    tf.rotation = Some(attitude(heading, pitch));
}

/// /trajectory: the decimated path of (x, y, z) and (heading, pitch) in frame `map`.
pub fn trajectory(ns: u64, path: &[([f64; 3], (f64, f64))]) -> PosesInFrame {
    PosesInFrame {
        timestamp: Some(timestamp(ns)),
        frame_id: "map".into(),
        poses: path
            .iter()
            .map(|([x, y, z], h)| pose3(*x, *y, *z, *h))
            .collect(),
    }
}

/// A path drawn as one line strip in frame `map`, `px` screen pixels wide, in `rgba`: the one
/// entity `id` of a sweep's `/runs/<run id>/trajectory` at `ns` (docs/foxglove.md).
pub fn path_line(
    ns: u64,
    id: &str,
    path: &[[f64; 3]],
    px: f64,
    [r, g, b, a]: [f64; 4],
) -> SceneUpdate {
    let mut e = entity(ns, "map", id, false);
    e.lines.push(LinePrimitive {
        r#type: line_primitive::Type::LineStrip as i32,
        pose: Some(pose(0.0, 0.0, 0.0)),
        thickness: px,
        scale_invariant: true,
        points: path.iter().map(|&[x, y, z]| Point3 { x, y, z }).collect(),
        color: Some(color(r, g, b, a)),
        colors: vec![],
        indices: vec![],
    });
    SceneUpdate {
        deletions: vec![],
        entities: vec![e],
    }
}

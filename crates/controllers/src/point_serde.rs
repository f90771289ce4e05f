//! Points of the plane in scenario files: exactly two numbers `[x, y]`, with a message that says
//! so (nalgebra's own format would accept the shape but report the length confusingly).

use crate::geometry::Vec2;
use serde::de::Error;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

fn point<E: Error>(v: &[f64]) -> Result<Vec2, E> {
    match *v {
        [x, y] => Ok(Vec2::new(x, y)),
        _ => Err(E::custom(format!(
            "expected a point [x, y] of 2 numbers, got {} numbers",
            v.len()
        ))),
    }
}

/// Serialises `v` as `[x, y]`.
pub fn serialize<S: Serializer>(v: &Vec2, s: S) -> Result<S::Ok, S::Error> {
    [v[0], v[1]].serialize(s)
}

/// Reads `[x, y]`.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec2, D::Error> {
    point(&Vec::<f64>::deserialize(d)?)
}

/// An optional point.
pub mod option {
    use super::*;

    /// Serialises `Some(v)` as `[x, y]`.
    pub fn serialize<S: Serializer>(v: &Option<Vec2>, s: S) -> Result<S::Ok, S::Error> {
        v.map(|v| [v[0], v[1]]).serialize(s)
    }

    /// Reads `[x, y]`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec2>, D::Error> {
        Option::<Vec<f64>>::deserialize(d)?
            .map(|v| point(&v))
            .transpose()
    }
}

/// A list of points.
pub mod list {
    use super::*;

    /// Serialises as `[[x, y], ...]`.
    pub fn serialize<S: Serializer>(v: &[Vec2], s: S) -> Result<S::Ok, S::Error> {
        let pts: Vec<[f64; 2]> = v.iter().map(|p| [p[0], p[1]]).collect();
        pts.serialize(s)
    }

    /// Reads `[[x, y], ...]`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec2>, D::Error> {
        Vec::<Vec<f64>>::deserialize(d)?
            .iter()
            .map(|v| point(v))
            .collect()
    }
}

/// An optional list of points.
pub mod option_list {
    use super::*;

    /// Serialises as `[[x, y], ...]`.
    pub fn serialize<S: Serializer>(v: &Option<Vec<Vec2>>, s: S) -> Result<S::Ok, S::Error> {
        v.as_ref()
            .map(|v| v.iter().map(|p| [p[0], p[1]]).collect::<Vec<_>>())
            .serialize(s)
    }

    /// Reads `[[x, y], ...]`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<Vec2>>, D::Error> {
        Option::<Vec<Vec<f64>>>::deserialize(d)?
            .map(|l| l.iter().map(|v| point(v)).collect())
            .transpose()
    }
}

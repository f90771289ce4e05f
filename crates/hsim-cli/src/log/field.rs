//! /field: the signal J (docs/model.md §2.3, (2.1)-(2.10)) sampled once, at t = 0, on a grid
//! of square cells over the part of the plane a run is about (its start, the source over the
//! run, the obstacles with their sensor range), as a `foxglove.Grid` with one float32 field
//! `J` that the 3D panel colours (docs/log-format.md).

use super::foxglove::timestamp;
use controllers::space::{Setting3, Signal3, Vec3};
use controllers::{Setting, Signal, Vec2};
use foxglove::messages::packed_element_field::NumericType;
use foxglove::messages::{Grid, PackedElementField, Pose, Quaternion, Vector2, Vector3};

/// Cells along the longer side of the grid.
pub const CELLS: u32 = 128;

/// Instants at which a moving source or obstacle is placed to find the area.
const INSTANTS: usize = 64;

/// Height of the grid under the plane (m): beneath the obstacles' discs and the path.
const BELOW: f64 = -0.02;

/// Where /field samples J: `columns` x `rows` square cells of side `cell` from the corner
/// `origin`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldArea {
    /// The corner of least x and y.
    pub origin: Vec2,
    /// The side of a cell (m).
    pub cell: f64,
    /// Cells along x.
    pub columns: u32,
    /// Cells along y.
    pub rows: u32,
}

impl FieldArea {
    /// The area around a run from `start` to `t_final`: every point of the source's and the
    /// obstacles' motions and the obstacles' sensor ranges, with a margin of 15 % of the
    /// larger side (at least 1 m wide).
    pub fn around(setting: &Setting, start: Vec2, t_final: f64) -> Self {
        let mut b = Bounds::at(start);
        let c0 = setting.sensor.c0;
        for k in 0..=INSTANTS {
            let t = t_final * k as f64 / INSTANTS as f64;
            b.grow(setting.signal.target_at(t), 0.0);
            for o in &setting.obstacles {
                b.grow(o.position(t), o.radius + c0);
            }
        }
        Self::with_margin(b)
    }

    /// The area of a run in space (docs/model.md §10), seen from above: the horizontal
    /// positions of the start, the source and the spheres with their sensor range, a moving
    /// sphere at the instants of the plane's (§10.9).
    pub fn around_space(setting: &Setting3, start: Vec3, t_final: f64) -> Self {
        let xy = |p: &Vec3| Vec2::new(p[0], p[1]);
        let mut b = Bounds::at(xy(&start));
        b.grow(xy(&setting.signal.target), 0.0);
        for k in 0..=INSTANTS {
            let t = t_final * k as f64 / INSTANTS as f64;
            for o in &setting.obstacles {
                b.grow(xy(&o.center_at(t)), o.radius + setting.sensor.c0);
            }
        }
        Self::with_margin(b)
    }

    /// The square cells over `b` with a margin of 15 % of its larger side (at least 1 m).
    fn with_margin(b: Bounds) -> Self {
        let side = (b.hi - b.lo).max().max(1.0);
        let margin = 0.15 * side;
        let (lo, hi) = (b.lo.add_scalar(-margin), b.hi.add_scalar(margin));
        let cell = (hi - lo).max() / CELLS as f64;
        let count = |w: f64| ((w / cell).ceil() as u32).clamp(1, CELLS);
        Self {
            origin: lo,
            cell,
            columns: count(hi[0] - lo[0]),
            rows: count(hi[1] - lo[1]),
        }
    }

    /// The centre of cell (i, k), column i from the least x, row k from the least y.
    pub fn centre(&self, i: u32, k: u32) -> Vec2 {
        self.origin + Vec2::new(i as f64 + 0.5, k as f64 + 0.5) * self.cell
    }
}

/// A bounding box of points (with a radius) in the plane; non-finite points are left out.
struct Bounds {
    lo: Vec2,
    hi: Vec2,
}

impl Bounds {
    fn at(p: Vec2) -> Self {
        Self { lo: p, hi: p }
    }

    fn grow(&mut self, p: Vec2, r: f64) {
        if p.iter().all(|v| v.is_finite()) && r.is_finite() {
            self.lo = self.lo.inf(&p.add_scalar(-r));
            self.hi = self.hi.sup(&p.add_scalar(r));
        }
    }
}

/// /field at t = 0: J at each cell's centre as float32 (little-endian, row by row from the
/// least y), in frame `map`, just under the plane.
pub fn grid(area: &FieldArea, signal: &Signal) -> Grid {
    grid_of(area, 0.0, |p| signal.value(0.0, p))
}

/// /field in space: J on the horizontal plane through the source, at the source's height
/// (just under it).
pub fn grid3(area: &FieldArea, signal: &Signal3) -> Grid {
    let z = signal.target[2];
    grid_of(area, z, |p| signal.value(&Vec3::new(p[0], p[1], z)))
}

/// The grid of `value` over `area`, drawn just under height `z`.
fn grid_of(area: &FieldArea, z: f64, value: impl Fn(&Vec2) -> f64) -> Grid {
    let mut data = Vec::with_capacity(4 * (area.columns * area.rows) as usize);
    for k in 0..area.rows {
        for i in 0..area.columns {
            let j = value(&area.centre(i, k)) as f32;
            data.extend_from_slice(&j.to_le_bytes());
        }
    }
    Grid {
        timestamp: Some(timestamp(0)),
        frame_id: "map".into(),
        pose: Some(Pose {
            position: Some(Vector3 {
                x: area.origin[0],
                y: area.origin[1],
                z: z + BELOW,
            }),
            orientation: Some(Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            }),
        }),
        column_count: area.columns,
        cell_size: Some(Vector2 {
            x: area.cell,
            y: area.cell,
        }),
        row_stride: 4 * area.columns,
        cell_stride: 4,
        fields: vec![PackedElementField {
            name: "J".into(),
            offset: 0,
            r#type: NumericType::Float32 as i32,
        }],
        data: data.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_area_holds_the_start_the_source_and_the_obstacles() {
        let o = controllers::Obstacle::fixed(Vec2::new(1.0, 2.0), 0.1);
        let s = Setting::new(Signal::default(), vec![o]);
        let a = FieldArea::around(&s, Vec2::new(-0.5, 0.5), 10.0);
        let far = a.origin + Vec2::new(a.columns as f64, a.rows as f64) * a.cell;
        for p in [
            Vec2::new(-0.5, 0.5),
            Vec2::new(3.0, 0.0),
            Vec2::new(1.0, 2.2),
        ] {
            assert!(p[0] > a.origin[0] && p[1] > a.origin[1], "{p:?} {a:?}");
            assert!(p[0] < far[0] && p[1] < far[1], "{p:?} {a:?}");
        }
        assert_eq!(a.columns.max(a.rows), CELLS);
        let g = grid(&a, &s.signal);
        assert_eq!(g.data.len() as u32, 4 * a.columns * a.rows);
        let at = |i: u32, k: u32| {
            let b = 4 * (k * a.columns + i) as usize;
            f32::from_le_bytes(g.data[b..b + 4].try_into().unwrap())
        };
        let want = s.signal.value(0.0, &a.centre(3, 5)) as f32;
        assert_eq!(at(3, 5), want);
    }
}

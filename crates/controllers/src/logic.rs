//! Sensing, obstacle memory and the logic state (q, p, r, c) (MODEL.md section 3, thesis [5.9]).

use crate::{Obstacle, Vec2};

/// How obstacles become known to the controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SensorMode {
    /// A sensor disc of radius c around the vehicle (the thesis).
    Range,
    /// Every obstacle is known from t = 0 (the setting of Poveda et al., ACC 2018): the stored
    /// obstacle is always the nearest one by distance to its surface, changed by a D1a jump when
    /// another becomes nearer by more than `margin`. No D1b or D3 jumps.
    Known {
        /// Hysteresis margin (m) of the change of stored obstacle.
        margin: f64,
    },
}

/// The sensor: initial radius c0, shrink factor eta and release factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensor {
    /// Sensing variant.
    pub mode: SensorMode,
    /// Initial (and restored) sensor radius c0 > 0.
    pub c0: f64,
    /// Shrink factor eta in (0, 1) applied when two obstacles are in range (D1b).
    pub eta: f64,
    /// The stored obstacle is forgotten (D3) once nothing is within `release * c0`; 1 is the
    /// thesis literally (and chatters), the default 2 does not.
    pub release: f64,
}

impl Default for Sensor {
    fn default() -> Self {
        Self {
            mode: SensorMode::Range,
            c0: 0.1,
            eta: 0.9,
            release: 2.0,
        }
    }
}

/// Hysteresis of the mode switch (MODEL.md section 4): flow in mode q while
/// J_q <= mu J_{3-q}, jump (D2) when J_q >= (mu - lambda) J_{3-q}.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hysteresis {
    /// mu > 1.
    pub mu: f64,
    /// lambda > 0 with mu - lambda > 1.
    pub lambda: f64,
}

impl Default for Hysteresis {
    fn default() -> Self {
        Self {
            mu: 1.1,
            lambda: 0.09,
        }
    }
}

/// The discrete state every controller carries (MODEL.md section 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Logic {
    /// Mode q in {1, 2}: 1 passes the stored obstacle below, 2 above.
    pub q: u8,
    /// Number of obstacles being handled: 0 or 1.
    pub p: u8,
    /// Index of the stored obstacle (its centre and radius, as the sensor saw them).
    pub r: Option<usize>,
    /// Current sensor radius c.
    pub c: f64,
}

impl Logic {
    /// The initial logic state: mode `q`, nothing stored, c = c0.
    pub fn initial(q: u8, sensor: &Sensor) -> Self {
        Self {
            q,
            p: 0,
            r: None,
            c: sensor.c0,
        }
    }

    /// The initial logic state of a vehicle at `x`: as [`Logic::initial`], except that with
    /// known obstacles the nearest one is stored from the start.
    pub fn initial_at(q: u8, sensor: &Sensor, x: &Vec2, obstacles: &[Obstacle]) -> Self {
        let mut l = Self::initial(q, sensor);
        if let SensorMode::Known { .. } = sensor.mode {
            if let Some(i) = nearest(x, obstacles) {
                l.p = 1;
                l.r = Some(i);
            }
        }
        l
    }
}

/// The obstacle with the smallest clearance from `x`, if any.
#[inline]
fn nearest(x: &Vec2, obstacles: &[Obstacle]) -> Option<usize> {
    let mut best = f64::INFINITY;
    let mut idx = None;
    for (i, o) in obstacles.iter().enumerate() {
        let cl = o.clearance(x);
        if cl < best {
            best = cl;
            idx = Some(i);
        }
    }
    idx
}

/// Which part of the jump set D fired.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JumpKind {
    /// One obstacle in range that is not the stored one: store it.
    D1a,
    /// Two or more obstacles in range: shrink the sensor.
    D1b,
    /// The other mode's localization function is enough lower: switch q.
    D2,
    /// Nothing in range of the release radius: forget the stored obstacle.
    D3,
}

impl JumpKind {
    /// All kinds, in jump priority order.
    pub const ALL: [JumpKind; 4] = [JumpKind::D1b, JumpKind::D1a, JumpKind::D3, JumpKind::D2];

    /// The name used in logs and tables.
    pub fn as_str(self) -> &'static str {
        match self {
            JumpKind::D1a => "D1a",
            JumpKind::D1b => "D1b",
            JumpKind::D2 => "D2",
            JumpKind::D3 => "D3",
        }
    }
}

/// The detection set P(x, c) = { i : |x - r_i| <= c + b_i } [5.9], summarised without
/// allocating: its size, its only member when there is one, and its member nearest to x (by
/// distance to the surface).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// |P(x, c)|.
    pub count: usize,
    /// The member with the smallest clearance, if any.
    pub nearest: Option<usize>,
}

impl Detection {
    /// Computes P(x, c) over `obstacles`.
    #[inline]
    pub fn of(x: &Vec2, c: f64, obstacles: &[Obstacle]) -> Self {
        let mut count = 0;
        let mut nearest = None;
        let mut best = f64::INFINITY;
        for (i, o) in obstacles.iter().enumerate() {
            let reach = c + o.radius;
            let d2 = (x - o.center).norm_squared();
            if d2 <= reach * reach {
                count += 1;
                let clearance = d2.sqrt() - o.radius;
                if clearance < best {
                    best = clearance;
                    nearest = Some(i);
                }
            }
        }
        Self { count, nearest }
    }

    /// The only member, when |P| = 1.
    pub fn single(&self) -> Option<usize> {
        if self.count == 1 {
            self.nearest
        } else {
            None
        }
    }
}

/// The sensing part of the jump set, D1b, D1a and D3 in jump priority order (MODEL.md section 3),
/// or None. D2 depends on the localization function and is checked by the caller.
#[inline]
pub fn sensing_jump(
    x: &Vec2,
    logic: &Logic,
    sensor: &Sensor,
    obstacles: &[Obstacle],
) -> Option<JumpKind> {
    if obstacles.is_empty() {
        return None;
    }
    if let SensorMode::Known { margin } = sensor.mode {
        let i = nearest(x, obstacles)?;
        return match logic.r {
            None => Some(JumpKind::D1a),
            Some(r) if r != i && obstacles[i].clearance(x) < obstacles[r].clearance(x) - margin => {
                Some(JumpKind::D1a)
            }
            _ => None,
        };
    }
    let det = Detection::of(x, logic.c, obstacles);
    if det.count >= 2 {
        return Some(JumpKind::D1b);
    }
    if let Some(i) = det.single() {
        if logic.p == 0 || logic.r != Some(i) {
            return Some(JumpKind::D1a);
        }
    }
    if logic.p >= 1 && Detection::of(x, sensor.release * sensor.c0, obstacles).count == 0 {
        return Some(JumpKind::D3);
    }
    None
}

/// The update of a sensing jump (continuous states never change at a jump).
///
/// D1b deviates from MODEL.md in one case: when the shrunk radius eta c sees no obstacle at all,
/// MODEL.md keeps c (c+ = c), which leaves the state in D1b and jumps forever. hsim stores the
/// nearest obstacle of P(x, c) and keeps the shrunk radius (docs/model.md).
pub fn sensing_update(
    kind: JumpKind,
    x: &Vec2,
    logic: &Logic,
    sensor: &Sensor,
    obstacles: &[Obstacle],
) -> Logic {
    let mut next = *logic;
    match kind {
        JumpKind::D1b => {
            let before = Detection::of(x, logic.c, obstacles);
            next.c = sensor.eta * logic.c;
            let after = Detection::of(x, next.c, obstacles);
            match after.count {
                0 => {
                    next.p = 1;
                    next.r = before.nearest;
                }
                1 => {
                    next.p = 1;
                    next.r = after.nearest;
                }
                _ => {}
            }
        }
        JumpKind::D1a => {
            next.p = 1;
            next.r = match sensor.mode {
                SensorMode::Range => Detection::of(x, logic.c, obstacles).single(),
                SensorMode::Known { .. } => nearest(x, obstacles),
            };
        }
        JumpKind::D3 => {
            next.p = 0;
            next.r = None;
            next.c = sensor.c0;
        }
        JumpKind::D2 => next.q = 3 - logic.q,
    }
    next
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obstacles() -> Vec<Obstacle> {
        vec![
            Obstacle {
                center: Vec2::new(0.0, 0.0),
                radius: 0.1,
            },
            Obstacle {
                center: Vec2::new(0.5, 0.0),
                radius: 0.1,
            },
        ]
    }

    #[test]
    fn detection_set_touches_discs() {
        let obs = obstacles();
        // |x - r_0| = 0.2 = c + b: on the edge, detected.
        let d = Detection::of(&Vec2::new(-0.2, 0.0), 0.1, &obs);
        assert_eq!((d.count, d.single()), (1, Some(0)));
        let d = Detection::of(&Vec2::new(-0.2001, 0.0), 0.1, &obs);
        assert_eq!(d.count, 0);
        // Between the two: both within 0.25 + 0.1.
        let d = Detection::of(&Vec2::new(0.24, 0.0), 0.2, &obs);
        assert_eq!((d.count, d.nearest, d.single()), (2, Some(0), None));
        // No obstacles at all.
        assert_eq!(Detection::of(&Vec2::zeros(), 1.0, &[]).count, 0);
    }

    #[test]
    fn d1a_stores_a_new_obstacle_and_only_a_new_one() {
        let obs = obstacles();
        let s = Sensor::default();
        let x = Vec2::new(-0.15, 0.0);
        let l0 = Logic::initial(1, &s);
        assert_eq!(sensing_jump(&x, &l0, &s, &obs), Some(JumpKind::D1a));
        let l1 = sensing_update(JumpKind::D1a, &x, &l0, &s, &obs);
        assert_eq!((l1.p, l1.r, l1.q, l1.c), (1, Some(0), 1, 0.1));
        // Stored already: no jump.
        assert_eq!(sensing_jump(&x, &l1, &s, &obs), None);
        // A different obstacle in range: D1a again.
        let y = Vec2::new(0.68, 0.0);
        assert_eq!(sensing_jump(&y, &l1, &s, &obs), Some(JumpKind::D1a));
        assert_eq!(sensing_update(JumpKind::D1a, &y, &l1, &s, &obs).r, Some(1));
    }

    #[test]
    fn d1b_shrinks_until_one_obstacle_is_left() {
        let obs = obstacles();
        let s = Sensor::default();
        // At x = 0.24 the clearances are 0.14 (first) and 0.16 (second).
        let x = Vec2::new(0.24, 0.0);
        let mut l = Logic {
            c: 0.2,
            ..Logic::initial(1, &s)
        };
        // 0.2, 0.18 and 0.162 all see both; 0.1458 sees only the first.
        for want_c in [0.18, 0.162, 0.1458] {
            assert_eq!(sensing_jump(&x, &l, &s, &obs), Some(JumpKind::D1b));
            l = sensing_update(JumpKind::D1b, &x, &l, &s, &obs);
            assert!((l.c - want_c).abs() < 1e-12, "c = {}", l.c);
        }
        assert_eq!((l.p, l.r), (1, Some(0)));
        assert_eq!(sensing_jump(&x, &l, &s, &obs), None);
    }

    #[test]
    fn d1b_seeing_nothing_after_shrinking_stores_the_nearest_and_keeps_the_shrunk_radius() {
        let obs = obstacles();
        let s = Sensor::default();
        // Midway: clearances 0.15 and 0.15 (nearest by index order on a tie: the first).
        let x = Vec2::new(0.25, 0.0);
        let l = Logic {
            c: 0.16,
            ..Logic::initial(1, &s)
        };
        assert_eq!(sensing_jump(&x, &l, &s, &obs), Some(JumpKind::D1b));
        let l = sensing_update(JumpKind::D1b, &x, &l, &s, &obs);
        assert!((l.c - 0.144).abs() < 1e-15);
        assert_eq!((l.p, l.r), (1, Some(0)));
        // Not in D1b any more: no endless jumping.
        assert_eq!(sensing_jump(&x, &l, &s, &obs), None);
    }

    #[test]
    fn d3_forgets_once_nothing_is_within_the_release_radius() {
        let obs = obstacles();
        let s = Sensor::default();
        let l = Logic {
            p: 1,
            r: Some(0),
            c: 0.09,
            q: 2,
        };
        // 0.29 from the centre: inside release * c0 + b = 0.3, outside c + b.
        assert_eq!(sensing_jump(&Vec2::new(-0.29, 0.0), &l, &s, &obs), None);
        let x = Vec2::new(-0.31, 0.0);
        assert_eq!(sensing_jump(&x, &l, &s, &obs), Some(JumpKind::D3));
        let l = sensing_update(JumpKind::D3, &x, &l, &s, &obs);
        assert_eq!((l.p, l.r, l.c, l.q), (0, None, 0.1, 2));
        // With release = 1 the stored obstacle is forgotten right at the detection circle.
        let s1 = Sensor { release: 1.0, ..s };
        let l = Logic {
            p: 1,
            r: Some(0),
            c: 0.1,
            q: 1,
        };
        assert_eq!(
            sensing_jump(&Vec2::new(-0.21, 0.0), &l, &s1, &obs),
            Some(JumpKind::D3)
        );
    }

    #[test]
    fn known_obstacles_store_the_nearest_and_change_with_a_margin() {
        let obs = obstacles();
        let s = Sensor {
            mode: SensorMode::Known { margin: 0.05 },
            ..Sensor::default()
        };
        // Far from both, the nearest (the first) is stored from the start.
        let x = Vec2::new(-2.0, 1.0);
        let l = Logic::initial_at(1, &s, &x, &obs);
        assert_eq!((l.p, l.r), (1, Some(0)));
        assert_eq!(sensing_jump(&x, &l, &s, &obs), None);
        // Slightly nearer the second: within the margin, no change.
        let y = Vec2::new(0.27, 0.0);
        assert_eq!(sensing_jump(&y, &l, &s, &obs), None);
        // Clearly nearer the second: D1a stores it.
        let z = Vec2::new(0.4, 0.0);
        assert_eq!(sensing_jump(&z, &l, &s, &obs), Some(JumpKind::D1a));
        let l2 = sensing_update(JumpKind::D1a, &z, &l, &s, &obs);
        assert_eq!((l2.p, l2.r, l2.c), (1, Some(1), l.c));
        assert_eq!(sensing_jump(&z, &l2, &s, &obs), None);
    }

    #[test]
    fn d2_update_switches_mode_only() {
        let obs = obstacles();
        let s = Sensor::default();
        let l = Logic {
            p: 1,
            r: Some(0),
            c: 0.1,
            q: 1,
        };
        let n = sensing_update(JumpKind::D2, &Vec2::zeros(), &l, &s, &obs);
        assert_eq!(n, Logic { q: 2, ..l });
    }
}

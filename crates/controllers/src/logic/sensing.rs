//! Sensing (docs/model.md §3): the detection set P(x, c) (3.1), the sensing part of the jump
//! set (D1b, D1a, D3; (3.2)-(3.4)) and its update of the logic state (3.5).

//!
//! Every function here is generic over the obstacle ([`Body`]): the same code senses discs in
//! the plane and spheres in space (§10).

use super::{JumpKind, Logic, ObstacleId, SensorMode};
use crate::environment::Body;
use crate::Sensor;

/// The obstacle with the smallest clearance from `x` at time t, if any.
pub(crate) fn nearest<B: Body>(t: f64, x: &B::Point, obstacles: &[B]) -> Option<ObstacleId> {
    let mut best = f64::INFINITY;
    let mut idx = None;
    for (i, o) in obstacles.iter().enumerate() {
        let cl = o.clearance(t, x);
        if cl < best {
            best = cl;
            idx = Some(ObstacleId(i));
        }
    }
    idx
}

/// The detection set P(x, c) = { i : |x - r_i| <= c + b_i } (3.1), summarised without
/// allocating: its size, its only member when there is one, and its member nearest to x (by
/// distance to the surface).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// |P(x, c)|.
    pub count: usize,
    /// The member with the smallest clearance, if any.
    pub nearest: Option<ObstacleId>,
}

impl Detection {
    /// Computes P(x, c) over `obstacles` at their positions at time t.
    #[inline]
    pub fn of<B: Body>(t: f64, x: &B::Point, c: f64, obstacles: &[B]) -> Self {
        let mut count = 0;
        let mut nearest = None;
        let mut best = f64::INFINITY;
        for (i, o) in obstacles.iter().enumerate() {
            let reach = c + o.radius();
            let d2 = o.distance_sq(t, x);
            if d2 <= reach * reach {
                count += 1;
                let clearance = d2.sqrt() - o.radius();
                if clearance < best {
                    best = clearance;
                    nearest = Some(ObstacleId(i));
                }
            }
        }
        Self { count, nearest }
    }

    /// The only member, when |P| = 1.
    pub fn single(&self) -> Option<ObstacleId> {
        if self.count == 1 {
            self.nearest
        } else {
            None
        }
    }
}

/// The sensing part of the jump set, D1b, D1a and D3 in jump priority order (docs/model.md §3,
/// (3.2)-(3.4)), or None. D2 depends on the localization function and is checked by the caller.
#[inline(always)]
pub fn sensing_jump<B: Body>(
    t: f64,
    x: &B::Point,
    logic: &Logic,
    sensor: &Sensor,
    obstacles: &[B],
) -> Option<JumpKind> {
    // No obstacles: nothing to sense, inline, without the frame of the detection loops.
    if obstacles.is_empty() {
        return None;
    }
    sensing_jump_among(t, x, logic, sensor, obstacles)
}

/// [`sensing_jump`] with at least one obstacle.
#[inline(never)]
fn sensing_jump_among<B: Body>(
    t: f64,
    x: &B::Point,
    logic: &Logic,
    sensor: &Sensor,
    obstacles: &[B],
) -> Option<JumpKind> {
    if sensor.mode == SensorMode::Known {
        let i = nearest(t, x, obstacles)?;
        let clearance = |id: ObstacleId| obstacles[id.0].clearance(t, x);
        return match logic.stored {
            None => Some(JumpKind::D1a),
            Some(r) if r != i && clearance(i) < clearance(r) - sensor.margin => Some(JumpKind::D1a),
            _ => None,
        };
    }
    let det = Detection::of(t, x, logic.c, obstacles);
    if det.count >= 2 {
        return Some(JumpKind::D1b);
    }
    if let Some(i) = det.single() {
        if logic.stored != Some(i) {
            return Some(JumpKind::D1a);
        }
    }
    if logic.stored.is_some()
        && Detection::of(t, x, sensor.release * sensor.c0, obstacles).count == 0
    {
        return Some(JumpKind::D3);
    }
    None
}

/// The update of a jump of `kind` on the logic state (continuous states never change at a
/// jump; docs/model.md §3, (3.5)).
///
/// D1b deviates from the specification in one case: when the shrunk radius eta c sees no
/// obstacle at all, keeping c (c+ = c) would leave the state in D1b and jump forever. hsim
/// stores the nearest obstacle of P(x, c) and keeps the shrunk radius (docs/model.md §8, item 8).
pub fn sensing_update<B: Body>(
    t: f64,
    kind: JumpKind,
    x: &B::Point,
    logic: &Logic,
    sensor: &Sensor,
    obstacles: &[B],
) -> Logic {
    let mut next = *logic;
    match kind {
        JumpKind::D1b => {
            let before = Detection::of(t, x, logic.c, obstacles);
            next.c = sensor.eta * logic.c;
            let after = Detection::of(t, x, next.c, obstacles);
            match after.count {
                0 => next.stored = before.nearest,
                1 => next.stored = after.nearest,
                _ => {}
            }
        }
        JumpKind::D1a => {
            next.stored = match sensor.mode {
                SensorMode::Range => Detection::of(t, x, logic.c, obstacles).single(),
                SensorMode::Known => nearest(t, x, obstacles),
            };
        }
        JumpKind::D3 => {
            next.stored = None;
            next.c = sensor.c0;
        }
        JumpKind::D2 => next.q = logic.q.other(),
        // The held sample is the caller's (Setting::jump).
        JumpKind::Sample => {}
    }
    next
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Vec2;
    use crate::{Hysteresis, Mode, Obstacle};

    fn obstacles() -> Vec<Obstacle> {
        vec![
            Obstacle::fixed(Vec2::new(0.0, 0.0), 0.1),
            Obstacle::fixed(Vec2::new(0.5, 0.0), 0.1),
        ]
    }

    #[test]
    fn detection_set_touches_discs() {
        let obs = obstacles();
        // |x - r_0| = 0.2 = c + b: on the edge, detected.
        let d = Detection::of(0.0, &Vec2::new(-0.2, 0.0), 0.1, &obs);
        assert_eq!((d.count, d.single()), (1, Some(ObstacleId(0))));
        let d = Detection::of(0.0, &Vec2::new(-0.2001, 0.0), 0.1, &obs);
        assert_eq!(d.count, 0);
        // Between the two: both within 0.25 + 0.1.
        let d = Detection::of(0.0, &Vec2::new(0.24, 0.0), 0.2, &obs);
        assert_eq!(
            (d.count, d.nearest, d.single()),
            (2, Some(ObstacleId(0)), None)
        );
        // No obstacles at all.
        let none: &[Obstacle] = &[];
        assert_eq!(Detection::of(0.0, &Vec2::zeros(), 1.0, none).count, 0);
    }

    #[test]
    fn d1a_stores_a_new_obstacle_and_only_a_new_one() {
        let obs = obstacles();
        let s = Sensor::default();
        let x = Vec2::new(-0.15, 0.0);
        let l0 = Logic::initial(Mode::Below, &s);
        assert_eq!(sensing_jump(0.0, &x, &l0, &s, &obs), Some(JumpKind::D1a));
        let l1 = sensing_update(0.0, JumpKind::D1a, &x, &l0, &s, &obs);
        assert_eq!(
            (l1.p(), l1.stored, l1.q, l1.c),
            (1, Some(ObstacleId(0)), Mode::Below, 0.1)
        );
        // Stored already: no jump.
        assert_eq!(sensing_jump(0.0, &x, &l1, &s, &obs), None);
        // A different obstacle in range: D1a again.
        let y = Vec2::new(0.68, 0.0);
        assert_eq!(sensing_jump(0.0, &y, &l1, &s, &obs), Some(JumpKind::D1a));
        assert_eq!(
            sensing_update(0.0, JumpKind::D1a, &y, &l1, &s, &obs).stored,
            Some(ObstacleId(1))
        );
    }

    #[test]
    fn d1b_shrinks_until_one_obstacle_is_left() {
        let obs = obstacles();
        let s = Sensor::default();
        // At x = 0.24 the clearances are 0.14 (first) and 0.16 (second).
        let x = Vec2::new(0.24, 0.0);
        let mut l = Logic {
            held: None,
            c: 0.2,
            ..Logic::initial(Mode::Below, &s)
        };
        // 0.2, 0.18 and 0.162 all see both; 0.1458 sees only the first.
        for want_c in [0.18, 0.162, 0.1458] {
            assert_eq!(sensing_jump(0.0, &x, &l, &s, &obs), Some(JumpKind::D1b));
            l = sensing_update(0.0, JumpKind::D1b, &x, &l, &s, &obs);
            assert!((l.c - want_c).abs() < 1e-12, "c = {}", l.c);
        }
        assert_eq!((l.p(), l.stored), (1, Some(ObstacleId(0))));
        assert_eq!(sensing_jump(0.0, &x, &l, &s, &obs), None);
    }

    #[test]
    fn d1b_seeing_nothing_after_shrinking_stores_the_nearest_and_keeps_the_shrunk_radius() {
        let obs = obstacles();
        let s = Sensor::default();
        // Midway: clearances 0.15 and 0.15 (nearest by index order on a tie: the first).
        let x = Vec2::new(0.25, 0.0);
        let l = Logic {
            held: None,
            c: 0.16,
            ..Logic::initial(Mode::Below, &s)
        };
        assert_eq!(sensing_jump(0.0, &x, &l, &s, &obs), Some(JumpKind::D1b));
        let l = sensing_update(0.0, JumpKind::D1b, &x, &l, &s, &obs);
        assert!((l.c - 0.144).abs() < 1e-15);
        assert_eq!((l.p(), l.stored), (1, Some(ObstacleId(0))));
        // Not in D1b any more: no endless jumping.
        assert_eq!(sensing_jump(0.0, &x, &l, &s, &obs), None);
    }

    #[test]
    fn d3_forgets_once_nothing_is_within_the_release_radius() {
        let obs = obstacles();
        let s = Sensor::default();
        let l = Logic {
            held: None,
            stored: Some(ObstacleId(0)),
            c: 0.09,
            q: Mode::Above,
        };
        // 0.29 from the centre: inside release * c0 + b = 0.3, outside c + b.
        assert_eq!(
            sensing_jump(0.0, &Vec2::new(-0.29, 0.0), &l, &s, &obs),
            None
        );
        let x = Vec2::new(-0.31, 0.0);
        assert_eq!(sensing_jump(0.0, &x, &l, &s, &obs), Some(JumpKind::D3));
        let l = sensing_update(0.0, JumpKind::D3, &x, &l, &s, &obs);
        assert_eq!((l.p(), l.stored, l.c, l.q), (0, None, 0.1, Mode::Above));
        // With release = 1 the stored obstacle is forgotten right at the detection circle.
        let s1 = Sensor { release: 1.0, ..s };
        let l = Logic {
            held: None,
            stored: Some(ObstacleId(0)),
            c: 0.1,
            q: Mode::Below,
        };
        assert_eq!(
            sensing_jump(0.0, &Vec2::new(-0.21, 0.0), &l, &s1, &obs),
            Some(JumpKind::D3)
        );
    }

    #[test]
    fn known_obstacles_store_the_nearest_and_change_with_a_margin() {
        let obs = obstacles();
        let s = Sensor {
            mode: SensorMode::Known,
            margin: 0.05,
            ..Sensor::default()
        };
        // Far from both, the nearest (the first) is stored from the start.
        let x = Vec2::new(-2.0, 1.0);
        let l = Logic::initial_at(0.0, Mode::Below, &s, &x, &obs);
        assert_eq!((l.p(), l.stored), (1, Some(ObstacleId(0))));
        assert_eq!(sensing_jump(0.0, &x, &l, &s, &obs), None);
        // Slightly nearer the second: within the margin, no change.
        let y = Vec2::new(0.27, 0.0);
        assert_eq!(sensing_jump(0.0, &y, &l, &s, &obs), None);
        // Clearly nearer the second: D1a stores it.
        let z = Vec2::new(0.4, 0.0);
        assert_eq!(sensing_jump(0.0, &z, &l, &s, &obs), Some(JumpKind::D1a));
        let l2 = sensing_update(0.0, JumpKind::D1a, &z, &l, &s, &obs);
        assert_eq!((l2.p(), l2.stored, l2.c), (1, Some(ObstacleId(1)), l.c));
        assert_eq!(sensing_jump(0.0, &z, &l2, &s, &obs), None);
    }

    #[test]
    fn parameter_ranges() {
        assert!(Sensor::default().validate().is_ok());
        let bad = |s: Sensor| s.validate().unwrap_err().field;
        assert_eq!(
            bad(Sensor {
                eta: 1.0,
                ..Sensor::default()
            }),
            "eta"
        );
        assert_eq!(
            bad(Sensor {
                c0: 0.0,
                ..Sensor::default()
            }),
            "c0"
        );
        assert_eq!(
            bad(Sensor {
                release: 0.5,
                ..Sensor::default()
            }),
            "release"
        );
        assert!(Hysteresis::default().validate().is_ok());
        let h = Hysteresis {
            mu: 1.1,
            lambda: 0.1,
            ..Hysteresis::default()
        };
        assert_eq!(h.validate().unwrap_err().field, "lambda");
        let h = Hysteresis {
            mu: 1.0,
            lambda: 0.1,
            ..Hysteresis::default()
        };
        assert_eq!(h.validate().unwrap_err().field, "mu");
        let h = Hysteresis {
            band: -0.1,
            ..Hysteresis::default()
        };
        assert_eq!(h.validate().unwrap_err().field, "band");
        assert_eq!(Mode::from_number(2).unwrap(), Mode::Above);
        assert!(Mode::from_number(3).is_err());
        assert_eq!(Mode::Below.other().other(), Mode::Below);
    }

    #[test]
    fn d2_update_switches_mode_only() {
        let obs = obstacles();
        let s = Sensor::default();
        let l = Logic {
            held: None,
            stored: Some(ObstacleId(0)),
            c: 0.1,
            q: Mode::Below,
        };
        let n = sensing_update(0.0, JumpKind::D2, &Vec2::zeros(), &l, &s, &obs);
        assert_eq!(
            n,
            Logic {
                held: None,
                q: Mode::Above,
                ..l
            }
        );
    }
}

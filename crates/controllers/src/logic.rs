//! Sensing, obstacle memory and the logic state (q, p, r, c) (docs/model.md §3, (3.1)-(3.5)).

use crate::{Held, Obstacle, Vec2};
use hybrid_core::param::{at_least, non_negative, open_interval, positive, ParamError};

/// How obstacles become known to the controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum SensorMode {
    /// A sensor disc of radius c around the vehicle (the thesis).
    #[default]
    Range,
    /// Every obstacle is known from t = 0 (the setting of Poveda et al., ACC 2018): the stored
    /// obstacle is always the nearest one by distance to its surface, changed by a D1a jump when
    /// another becomes nearer by more than [`Sensor::margin`]. No D1b or D3 jumps.
    Known,
}

/// The sensor: initial radius c0, shrink factor eta and release factor (docs/model.md §3).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
    /// With [`SensorMode::Known`]: hysteresis margin (m) of the change of stored obstacle.
    pub margin: f64,
}

impl Default for Sensor {
    fn default() -> Self {
        Self {
            mode: SensorMode::Range,
            c0: 0.1,
            eta: 0.9,
            release: 2.0,
            margin: 0.05,
        }
    }
}

impl Sensor {
    /// c0 > 0, eta in (0, 1), release >= 1, margin >= 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("c0", self.c0)?;
        open_interval("eta", self.eta, 0.0, 1.0)?;
        at_least("release", self.release, 1.0)?;
        non_negative("margin", self.margin)
    }
}

/// Hysteresis of the mode switch (docs/model.md §4, (4.4)): flow in mode q while
/// J_q <= mu J_{3-q}, jump (D2) when J_q >= (mu - lambda) J_{3-q}.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Hysteresis {
    /// mu > 1.
    pub mu: f64,
    /// lambda > 0 with mu - lambda > 1.
    pub lambda: f64,
    /// Absolute margin beta >= 0 added to both thresholds (docs/model.md §4, (4.6)): a switch
    /// needs J_q >= (mu - lambda) J_{3-q} + beta. 0 (the default) is the thesis's rule.
    pub band: f64,
}

impl Default for Hysteresis {
    fn default() -> Self {
        Self {
            mu: 1.1,
            lambda: 0.09,
            band: 0.0,
        }
    }
}

impl Hysteresis {
    /// mu > 1, lambda > 0, mu - lambda > 1 and beta >= 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("band", self.band)?;
        at_least("mu", self.mu, 1.0)?;
        if self.mu == 1.0 {
            return Err(ParamError::new("mu", "must be > 1 (got 1)"));
        }
        positive("lambda", self.lambda)?;
        if self.mu - self.lambda <= 1.0 {
            return Err(ParamError::new(
                "lambda",
                format!(
                    "mu - lambda must be > 1 (got {} - {} = {})",
                    self.mu,
                    self.lambda,
                    self.mu - self.lambda
                ),
            ));
        }
        Ok(())
    }
}

/// The mode q: which way round the stored obstacle the vehicle goes (docs/model.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Mode {
    /// q = 1: pass the stored obstacle below (the wedge W_1 opens upwards).
    #[default]
    Below,
    /// q = 2: pass it above (the wedge W_2 opens downwards).
    Above,
}

impl Mode {
    /// The other mode (the D2 jump map, q+ = 3 - q).
    #[inline]
    pub fn other(self) -> Self {
        match self {
            Mode::Below => Mode::Above,
            Mode::Above => Mode::Below,
        }
    }

    /// q as the thesis numbers it, 1 or 2 (for logs and scenario files).
    pub fn number(self) -> u8 {
        match self {
            Mode::Below => 1,
            Mode::Above => 2,
        }
    }

    /// The mode numbered `q` (1 or 2).
    pub fn from_number(q: u8) -> Result<Self, ParamError> {
        match q {
            1 => Ok(Mode::Below),
            2 => Ok(Mode::Above),
            _ => Err(ParamError::new("q0", format!("must be 1 or 2 (got {q})"))),
        }
    }
}

/// An obstacle, by its index in the setting's list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ObstacleId(pub usize);

/// The discrete state every controller carries (docs/model.md §3): the mode q, the stored
/// obstacle r (p = 1 exactly when one is stored) and the sensor radius c.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Logic {
    /// Mode q.
    pub q: Mode,
    /// The stored obstacle r (its centre and radius, as the sensor saw them), if any.
    pub stored: Option<ObstacleId>,
    /// Current sensor radius c.
    pub c: f64,
    /// With sampled-data control, what the controller holds since its last sample (docs/model.md
    /// §6.5); None in continuous time.
    pub held: Option<Held>,
}

impl Logic {
    /// The initial logic state: mode `q`, nothing stored, c = c0.
    pub fn initial(q: Mode, sensor: &Sensor) -> Self {
        Self {
            q,
            stored: None,
            c: sensor.c0,
            held: None,
        }
    }

    /// The initial logic state of a vehicle at `x`: as [`Logic::initial`], except that with
    /// known obstacles the nearest one is stored from the start.
    pub fn initial_at(t: f64, q: Mode, sensor: &Sensor, x: &Vec2, obstacles: &[Obstacle]) -> Self {
        let mut l = Self::initial(q, sensor);
        if sensor.mode == SensorMode::Known {
            l.stored = nearest(t, x, obstacles);
        }
        l
    }

    /// p, the number of obstacles being handled: 0 or 1.
    #[inline]
    pub fn p(&self) -> u8 {
        u8::from(self.stored.is_some())
    }
}

/// The obstacle with the smallest clearance from `x` at time t, if any.
#[inline]
fn nearest(t: f64, x: &Vec2, obstacles: &[Obstacle]) -> Option<ObstacleId> {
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

/// Which part of the jump set D fired.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum JumpKind {
    /// One obstacle in range that is not the stored one: store it.
    D1a,
    /// Two or more obstacles in range: shrink the sensor.
    D1b,
    /// The other mode's localization function is enough lower: switch q.
    D2,
    /// Nothing in range of the release radius: forget the stored obstacle.
    D3,
    /// Sampled-data control: the controller's next sample is due (docs/model.md §6.5).
    Sample,
}

impl JumpKind {
    /// The name used in logs and tables.
    pub fn as_str(self) -> &'static str {
        match self {
            JumpKind::D1a => "D1a",
            JumpKind::D1b => "D1b",
            JumpKind::D2 => "D2",
            JumpKind::D3 => "D3",
            JumpKind::Sample => "sample",
        }
    }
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
    pub fn of(t: f64, x: &Vec2, c: f64, obstacles: &[Obstacle]) -> Self {
        let mut count = 0;
        let mut nearest = None;
        let mut best = f64::INFINITY;
        for (i, o) in obstacles.iter().enumerate() {
            let reach = c + o.radius;
            let d2 = (x - o.position(t)).norm_squared();
            if d2 <= reach * reach {
                count += 1;
                let clearance = d2.sqrt() - o.radius;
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
pub fn sensing_jump(
    t: f64,
    x: &Vec2,
    logic: &Logic,
    sensor: &Sensor,
    obstacles: &[Obstacle],
) -> Option<JumpKind> {
    // No obstacles: nothing to sense, inline, without the frame of the detection loops.
    if obstacles.is_empty() {
        return None;
    }
    sensing_jump_among(t, x, logic, sensor, obstacles)
}

/// [`sensing_jump`] with at least one obstacle.
#[inline(never)]
fn sensing_jump_among(
    t: f64,
    x: &Vec2,
    logic: &Logic,
    sensor: &Sensor,
    obstacles: &[Obstacle],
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
pub fn sensing_update(
    t: f64,
    kind: JumpKind,
    x: &Vec2,
    logic: &Logic,
    sensor: &Sensor,
    obstacles: &[Obstacle],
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
        assert_eq!(Detection::of(0.0, &Vec2::zeros(), 1.0, &[]).count, 0);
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

//! The flow set C, the jump set D in priority order (D1b, D1a, D3 from [`super::sensing`], then
//! D2 of (4.4)-(4.6)), the jump map and the quiet radius of (1.2), on the shared
//! [`crate::Setting`] (docs/model.md §3 to §4, and §6.5 for sampled-data control).

use super::sensing::{sensing_jump, sensing_update};
use super::{JumpKind, Logic, SensorMode};
use crate::geometry::Vec2;
use crate::{Localization, Motion, Setting};
use hybrid_core::Sets;

impl Setting {
    /// (J_q, J_{3-q}) at x, or None where no switching applies (nothing stored, or the smooth
    /// law). With sampled-data control, as the controller measured them at its last sample.
    #[inline(always)]
    fn both_modes(&self, t: f64, x: &Vec2, logic: &Logic) -> Option<(f64, f64)> {
        // Nothing stored (most of a run): no call, no frame.
        if logic.stored.is_none() || self.localization == Localization::Smooth {
            return None;
        }
        self.stored_modes(t, x, logic)
    }

    /// [`Setting::both_modes`] with an obstacle stored, out of line.
    #[inline(never)]
    fn stored_modes(&self, t: f64, x: &Vec2, logic: &Logic) -> Option<(f64, f64)> {
        let q = logic.q;
        Some(match &logic.held {
            None => (
                self.localization(t, x, q, logic),
                self.localization(t, x, q.other(), logic),
            ),
            Some(h) => (
                self.held_localization(h, q, logic),
                self.held_localization(h, q.other(), logic),
            ),
        })
    }

    /// Whether a sampled controller's next sample is due at t (never in continuous time).
    #[inline]
    fn sample_due(&self, t: f64, logic: &Logic) -> bool {
        match (&logic.held, &self.sampling) {
            (Some(h), Some(s)) => t >= s.time(h.k + 1),
            _ => false,
        }
    }

    /// Where and when the sensing logic looks: the last sample's (t_k, sensed position) with
    /// sampled-data control, (t, x) itself otherwise.
    #[inline(always)]
    fn sensing_point<'a>(&self, t: f64, x: &'a Vec2, logic: &'a Logic) -> (f64, &'a Vec2) {
        match &logic.held {
            Some(h) => (h.t, &h.sensed),
            None => (t, x),
        }
    }

    /// Which part of D the state is in, in jump priority order D1b, D1a, D3, D2 (docs/model.md
    /// §3), or None outside D.
    /// With sampled-data control a due sample comes first, and the rest is decided on what the
    /// controller holds.
    #[inline]
    pub fn jump_kind(&self, t: f64, x: &Vec2, logic: &Logic) -> Option<JumpKind> {
        if self.sample_due(t, logic) {
            return Some(JumpKind::Sample);
        }
        let (ts, xs) = self.sensing_point(t, x, logic);
        sensing_jump(ts, xs, logic, &self.sensor, &self.obstacles).or_else(|| {
            self.both_modes(t, x, logic)
                .filter(|&j| self.hysteresis.switch_due(j))
                .map(|_| JumpKind::D2)
        })
    }

    /// Membership in C and D at x. C: no sensing jump pending and, in mode q with an obstacle
    /// stored, J_q <= mu J_{3-q} (docs/model.md §4, (4.5)).
    /// With sampled-data control, C also ends and D begins at the next sample time.
    #[inline]
    pub fn sets(&self, t: f64, x: &Vec2, logic: &Logic) -> Sets {
        let due = self.sample_due(t, logic);
        let (ts, xs) = self.sensing_point(t, x, logic);
        if due || sensing_jump(ts, xs, logic, &self.sensor, &self.obstacles).is_some() {
            return Sets {
                flow: false,
                jump: true,
            };
        }
        match self.both_modes(t, x, logic) {
            None => Sets::FLOW,
            Some(j) => Sets {
                flow: self.hysteresis.keeps(j),
                jump: self.hysteresis.switch_due(j),
            },
        }
    }

    /// The jump map on the logic state for a jump of `kind` at (t, x). A sample takes the next
    /// measurement (its command is the caller's); with sampled-data control the other jumps act
    /// on what the controller holds.
    pub fn jump(&self, t: f64, kind: JumpKind, x: &Vec2, logic: &Logic) -> Logic {
        match (kind, &logic.held, &self.sampling) {
            (JumpKind::Sample, Some(h), Some(s)) => Logic {
                held: Some(self.sample(s, h.k + 1, x)),
                ..*logic
            },
            (_, Some(h), _) => {
                sensing_update(h.t, kind, &h.sensed, logic, &self.sensor, &self.obstacles)
            }
            _ => sensing_update(t, kind, x, logic, &self.sensor, &self.obstacles),
        }
    }

    /// The radius of the disc around the position `pos` in which the sets cannot change while
    /// `logic` does not (docs/model.md (1.2)): with range sensing, nothing stored, no sampled
    /// data and every obstacle standing still, the sets are those of flow until the detection
    /// set (3.1) gains a member, so the disc reaches 0.999 of the way to the nearest detection
    /// circle |x - r_i| = c + b_i, less 1e-9 m: far more than the rounding of (3.1)'s test at
    /// any point inside. None where that does not apply, or no disc is left.
    #[inline(never)]
    pub fn quiet_radius(&self, pos: &Vec2, logic: &Logic) -> Option<f64> {
        let applies = logic.stored.is_none()
            && logic.held.is_none()
            && self.sampling.is_none()
            && self.sensor.mode == SensorMode::Range;
        if !applies {
            return None;
        }
        let mut gap = f64::INFINITY;
        for o in &self.obstacles {
            if o.motion != Motion::Static {
                return None;
            }
            gap = gap.min((pos - o.center).norm() - (logic.c + o.radius));
        }
        let r = 0.999 * gap - 1e-9;
        (r > 0.0).then_some(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Mode, Obstacle, ObstacleId, Signal};

    /// A point above the axis in front of the obstacle at (1, 0), mode 1 (below) with the
    /// obstacle stored: J_1 is about 3 % above J_2, past the default band of (4.4).
    fn above_the_axis(band: f64) -> (Setting, Vec2, Logic) {
        let mut s = Setting::new(
            Signal::default(),
            vec![Obstacle::fixed(Vec2::new(1.0, 0.0), 0.1)],
        );
        s.hysteresis.band = band;
        let logic = Logic {
            held: None,
            q: Mode::Below,
            stored: Some(ObstacleId(0)),
            c: 0.1,
        };
        (s, Vec2::new(0.75, 0.01), logic)
    }

    #[test]
    fn an_absolute_band_widens_both_thresholds() {
        let (s, x, logic) = above_the_axis(0.0);
        let (j1, j2) = (
            s.localization(0.0, &x, Mode::Below, &logic),
            s.localization(0.0, &x, Mode::Above, &logic),
        );
        assert!(j1 > 1.01 * j2 && j1 < 1.1 * j2, "J_1 {j1}, J_2 {j2}");
        let sets = s.sets(0.0, &x, &logic);
        assert!(sets.jump && sets.flow);
        assert_eq!(s.jump_kind(0.0, &x, &logic), Some(JumpKind::D2));
        // (4.6): with beta = 1 the switch needs J_1 >= 1.01 J_2 + 1, which it is not.
        let (s, x, logic) = above_the_axis(1.0);
        let sets = s.sets(0.0, &x, &logic);
        assert!(!sets.jump && sets.flow);
        assert_eq!(s.jump_kind(0.0, &x, &logic), None);
    }
}

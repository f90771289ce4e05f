//! The setting in space (docs/model.md §10.1, §10.2): the signal, the spheres and the
//! parameters of sensing, hysteresis and barrier, validated in one place, and what they decide:
//! the localization functions on the prisms, the flow and jump sets and the jump map.

use super::{Motion3, Signal3, Sphere, Tube, Vec3};
use crate::geometry::Vec2;
use crate::logic::{sensing_jump, sensing_update};
use crate::setting::{validate_delta, validate_logic, Dimension};
use crate::{
    barrier, Barrier, Hysteresis, JumpKind, Localization, Logic, Mode, Sensor, SensorMode,
};
use hybrid_core::param::{finite, ParamError};
use hybrid_core::Sets;
use std::f64::consts::FRAC_1_SQRT_2;

/// What every controller in space shares: the signal, the spheres (unknown to the controller
/// except through its sensor), and the parameters of sensing, hysteresis and barrier.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting3 {
    /// The signal J and its source.
    pub signal: Signal3,
    /// The spheres.
    pub obstacles: Vec<Sphere>,
    /// Sensor parameters; the detection set is of balls of radius c + b_i (§10.1).
    pub sensor: Sensor,
    /// Hysteresis of the mode switch.
    pub hysteresis: Hysteresis,
    /// Barrier and wedge distance, of the prisms (10.2).
    pub barrier: Barrier,
    /// Hybrid (prisms and switching) or smooth (radial barrier, no switching).
    pub localization: Localization,
    /// The adversarial signal (off by default).
    pub perturbation: Tube,
}

impl Setting3 {
    /// The default setting around `signal` and `obstacles`: Table A.1 sensing, barrier and
    /// hysteresis, the hybrid localization.
    pub fn new(signal: Signal3, obstacles: Vec<Sphere>) -> Self {
        Self {
            signal,
            obstacles,
            sensor: Sensor::default(),
            hysteresis: Hysteresis::default(),
            barrier: Barrier::default(),
            localization: Localization::Hybrid,
            perturbation: Tube::default(),
        }
    }

    /// Every parameter in range, with fields named as in the plane's scenario format, and
    /// sqrt(2) b_max <= delta < (c0 + b_min) / sqrt(3/2), so that each sphere lies inside both
    /// prisms and the box around it inside its detection ball (§10.2).
    pub fn validate(&self) -> Result<(), ParamError> {
        self.signal.validate().map_err(|e| e.within("signal"))?;
        for (i, o) in self.obstacles.iter().enumerate() {
            o.validate()
                .map_err(|e| e.within(&format!("obstacles[{i}]")))?;
            if let Some(j) = self.obstacles[..i].iter().position(|p| p == o) {
                let m = format!("is the same sphere as obstacles[{j}]");
                return Err(ParamError::new(format!("obstacles[{i}]"), m));
            }
        }
        validate_logic(&self.sensor, &self.hysteresis, &self.barrier)?;
        self.perturbation
            .validate()
            .map_err(|e| e.within("perturbation"))?;
        let radii = self.obstacles.iter().map(|o| o.radius);
        validate_delta(&self.barrier, &self.sensor, radii, Dimension::Space)
    }

    /// Every sphere's centre within [`crate::MAX_POSITION`] of the origin along each axis over
    /// a run from 0 to `t_final` ([`Sphere::validate_until`]), for a valid setting
    /// (docs/model.md §10.9).
    pub fn validate_until(&self, t_final: f64) -> Result<(), ParamError> {
        for (i, o) in self.obstacles.iter().enumerate() {
            o.validate_until(t_final)
                .map_err(|e| e.within(&format!("obstacles[{i}]")))?;
        }
        Ok(())
    }

    /// Whether any sphere moves (docs/model.md §10.9).
    pub fn spheres_move(&self) -> bool {
        self.obstacles.iter().any(Sphere::moves)
    }

    /// Where a run may start: outside every sphere and farther than c0 from its surface with
    /// range sensing; a source outside every sphere; all at t = 0.
    pub fn validate_start(&self, start: &Vec3) -> Result<(), ParamError> {
        finite("vehicle.start", start.as_slice())?;
        let margin = match self.sensor.mode {
            SensorMode::Range => self.sensor.c0,
            SensorMode::Known => 0.0,
        };
        for (i, o) in self.obstacles.iter().enumerate() {
            let fail = |what: &str, key: &str, cl: f64| {
                let c = o.center_at(0.0);
                let when = if o.moves() { " at t = 0" } else { "" };
                let m = format!(
                    "{what} obstacles[{i}] (centre [{}, {}, {}]{when}, radius {}): distance to \
                     its surface {cl:.6}",
                    c[0], c[1], c[2], o.radius
                );
                Err(ParamError::new(key, m))
            };
            let cl = o.clearance(0.0, start);
            if cl <= 0.0 {
                return fail("lies inside or on", "vehicle.start", cl);
            }
            if cl <= margin {
                return fail("is within the sensor radius c0 of", "vehicle.start", cl);
            }
            let cl = o.clearance(0.0, &self.signal.target);
            if cl <= 0.0 {
                return fail("lies inside or on", "signal.target", cl);
            }
        }
        Ok(())
    }

    /// The stored sphere of `logic`.
    #[inline]
    pub fn stored(&self, logic: &Logic) -> Option<&Sphere> {
        logic.stored.map(|id| &self.obstacles[id.0])
    }

    /// The localization function J_q(x) = J(x) + [p >= 1] B(d_q(x; r(t))) (10.2) at time t:
    /// with the hybrid localization, d_q is the distance to the prism of mode q around the
    /// stored sphere where it is at t (§10.9); with the smooth one, B of the clearance to the
    /// sphere (§6.4 in space).
    #[inline]
    pub fn localization(&self, t: f64, x: &Vec3, q: Mode, logic: &Logic) -> f64 {
        let j = self.signal.value(x);
        match self.stored(logic) {
            Some(o) => j + self.stored_barrier(t, x, q, o),
            None => j,
        }
    }

    /// The barrier part [p >= 1] B(d_q(x; r(t))) of J_q at (t, x) (10.2): 0 with nothing
    /// stored.
    #[inline]
    pub fn barrier_term(&self, t: f64, x: &Vec3, logic: &Logic) -> f64 {
        match self.stored(logic) {
            Some(o) => self.stored_barrier(t, x, logic.q, o),
            None => 0.0,
        }
    }

    /// The barrier of the stored sphere `o` at (t, x).
    #[inline(never)]
    fn stored_barrier(&self, t: f64, x: &Vec3, q: Mode, o: &Sphere) -> f64 {
        match self.localization {
            Localization::Hybrid => barrier(self.prism_distance(t, x, q, o), self.barrier.rho),
            Localization::Smooth => barrier(o.clearance(t, x), self.barrier.rho),
        }
    }

    /// d_q(x; r(t)) of (10.2): the distance from x to the prism W_q x [r3 - h, r3 + h] around
    /// the sphere `o` where it is at t (§10.9), h = delta / sqrt(2), from the plane's d_q of
    /// (x1, x2) and the height out of the slab. Within the slab's heights it is the plane's d_q
    /// itself.
    #[inline]
    fn prism_distance(&self, t: f64, x: &Vec3, q: Mode, o: &Sphere) -> f64 {
        let c = o.center_at(t);
        let (p, r) = (Vec2::new(x[0], x[1]), Vec2::new(c[0], c[1]));
        let across = self.barrier.distance(&p, &r, q);
        let above = (x[2] - c[2]).abs() - self.barrier.delta * FRAC_1_SQRT_2;
        match above > 0.0 {
            true => (across * across + above * above).sqrt(),
            false => across,
        }
    }

    /// (J_q, J_{3-q}) at (t, x), or None where no switching applies (nothing stored, or the
    /// smooth law).
    #[inline]
    fn both_modes(&self, t: f64, x: &Vec3, logic: &Logic) -> Option<(f64, f64)> {
        if logic.stored.is_none() || self.localization == Localization::Smooth {
            return None;
        }
        let q = logic.q;
        Some((
            self.localization(t, x, q, logic),
            self.localization(t, x, q.other(), logic),
        ))
    }

    /// Which part of D the state is in, in jump priority order D1b, D1a, D3, D2 (§3, §4), or
    /// None outside D.
    #[inline]
    pub fn jump_kind(&self, t: f64, x: &Vec3, logic: &Logic) -> Option<JumpKind> {
        sensing_jump(t, x, logic, &self.sensor, &self.obstacles).or_else(|| {
            self.both_modes(t, x, logic)
                .filter(|&j| self.hysteresis.switch_due(j))
                .map(|_| JumpKind::D2)
        })
    }

    /// Membership in C and D at x, as in the plane (§4, (4.4)-(4.6)).
    #[inline]
    pub fn sets(&self, t: f64, x: &Vec3, logic: &Logic) -> Sets {
        if sensing_jump(t, x, logic, &self.sensor, &self.obstacles).is_some() {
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

    /// The jump map on the logic state for a jump of `kind` at (t, x) (3.5).
    pub fn jump(&self, t: f64, kind: JumpKind, x: &Vec3, logic: &Logic) -> Logic {
        sensing_update(t, kind, x, logic, &self.sensor, &self.obstacles)
    }

    /// The radius of the ball around `pos` in which the sets cannot change while `logic` does
    /// not ((1.2) in space): with range sensing and nothing stored, 0.999 of the way to the
    /// nearest detection sphere |x - r_i| = c + b_i, less 1e-9 m. None where that does not
    /// apply (a sphere that has a motion, §10.9, as in the plane), or no ball is left.
    #[inline(never)]
    pub fn quiet_radius(&self, pos: &Vec3, logic: &Logic) -> Option<f64> {
        if logic.stored.is_some() || self.sensor.mode != SensorMode::Range {
            return None;
        }
        let mut gap = f64::INFINITY;
        for o in &self.obstacles {
            if o.motion != Motion3::Static {
                return None;
            }
            gap = gap.min((pos - o.center).norm() - (logic.c + o.radius));
        }
        let r = 0.999 * gap - 1e-9;
        (r > 0.0).then_some(r)
    }

    /// Smallest clearance at time t from x to any sphere's surface (infinity without spheres).
    #[inline]
    pub fn clearance(&self, t: f64, x: &Vec3) -> f64 {
        self.obstacles
            .iter()
            .map(|o| o.clearance(t, x))
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ObstacleId;

    #[test]
    fn the_prism_is_the_wedge_within_the_slab_and_ends_above_it() {
        let o = Sphere::new(Vec3::new(1.0, 0.0, 2.0), 0.1);
        let s = Setting3::new(Signal3::quadratic(Vec3::new(3.0, 0.0, 2.0)), vec![o]);
        let h = s.barrier.delta * FRAC_1_SQRT_2;
        let planar = |x: f64, y: f64| {
            s.barrier
                .distance(&Vec2::new(x, y), &Vec2::new(1.0, 0.0), Mode::Below)
        };
        for z in [2.0, 2.0 + 0.5 * h, 2.0 - h] {
            let d = s.prism_distance(0.0, &Vec3::new(0.7, -0.2, z), Mode::Below, &o);
            assert_eq!(d, planar(0.7, -0.2));
        }
        // Above the wedge's inside (horizontal distance 0), the distance is the height above
        // the slab: finite, so a vehicle may pass over the sphere.
        let d = s.prism_distance(0.0, &Vec3::new(1.0, 0.3, 2.5), Mode::Below, &o);
        assert_eq!(planar(1.0, 0.3), 0.0);
        assert!((d - (0.5 - h)).abs() < 1e-15, "{d}");
        // Beyond an edge: both parts.
        let d = s.prism_distance(0.0, &Vec3::new(0.7, -0.2, 2.0 + h + 0.1), Mode::Below, &o);
        let a = planar(0.7, -0.2);
        assert!((d - (a * a + 0.01).sqrt()).abs() < 1e-15, "{d}");
        // The sphere's own points are inside both prisms: J_q infinite on it.
        let logic = Logic {
            q: Mode::Below,
            stored: Some(ObstacleId(0)),
            c: 0.1,
            held: None,
        };
        for p in [
            Vec3::new(1.1, 0.0, 2.0),
            Vec3::new(1.0, 0.0, 2.1),
            Vec3::new(1.0, 0.1, 2.0),
        ] {
            for q in [Mode::Below, Mode::Above] {
                assert_eq!(
                    s.localization(0.0, &p, q, &logic),
                    f64::INFINITY,
                    "{p:?} {q:?}"
                );
            }
        }
    }

    #[test]
    fn delta_keeps_the_box_inside_the_detection_ball() {
        let o = Sphere::new(Vec3::new(1.0, 0.0, 0.0), 0.1);
        let mut s = Setting3::new(Signal3::quadratic(Vec3::new(3.0, 0.0, 0.0)), vec![o]);
        assert!(s.validate().is_ok());
        // (c0 + b) / sqrt(3/2) = 0.1633: the plane would take 0.17, space does not.
        s.barrier.delta = 0.17;
        let e = s.validate().unwrap_err();
        assert_eq!(e.field, "barrier.delta");
        assert!(e.reason.contains("over sqrt(3/2)"), "{e}");
        s.sensor.mode = SensorMode::Known;
        assert!(s.validate().is_ok());
    }
}

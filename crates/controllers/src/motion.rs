//! How an obstacle moves (docs/model.md §2.1, (2.3)-(2.5)): not at all (the thesis), at a constant
//! velocity, on a circular orbit, or round a closed polyline at a constant speed. Every motion is
//! a known function of time, so the sets and the flow map stay functions of (t, x, d).

use crate::environment::{in_plane, within_plane, MAX_POSITION};
use crate::geometry::Vec2;
use hybrid_core::param::{finite, non_negative, positive, ParamError};
use nalgebra::SVector;

/// The motion of an obstacle's centre r_i(t).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Motion {
    /// r_i(t) = r_i(0) (the thesis).
    #[default]
    Static,
    /// r_i(t) = c + v (t - t_c) (2.3): through the obstacle's `center` c at t = t_c.
    Linear {
        /// v (m/s).
        velocity: Vec2,
        /// t_c (s), when the obstacle is at its `center` (0 by default).
        at: f64,
    },
    /// r_i(t) = o + R (cos(phi + w t), sin(phi + w t)) (2.4).
    Orbit {
        /// The orbit's centre o.
        center: Vec2,
        /// R > 0 (m).
        radius: f64,
        /// w (rad/s), positive counter-clockwise.
        rate: f64,
        /// phi (rad), the angle at t = 0.
        phase: f64,
    },
    /// Round the closed polyline w_0, w_1, ..., w_{n-1}, w_0 at the speed v, from the arc length
    /// s_0 at t = 0 (2.5).
    Path(Polyline),
}

/// A closed polyline travelled at a constant speed, with its cumulative arc lengths computed
/// once.
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    waypoints: Vec<Vec2>,
    /// cumulative[k]: the arc length from w_0 to w_k; the last entry is the loop's length.
    cumulative: Vec<f64>,
    speed: f64,
    start: f64,
}

impl Polyline {
    /// The loop through `waypoints` (at least two, not all the same point) at `speed` >= 0 m/s,
    /// starting `start` m along it from the first waypoint (negative: before it).
    pub fn new(waypoints: Vec<Vec2>, speed: f64, start: f64) -> Result<Self, ParamError> {
        let p = Self::unchecked(waypoints, speed, start);
        p.validate()?;
        Ok(p)
    }

    /// The loop as given, checked later by [`Polyline::validate`] (so that a scenario's errors
    /// name their key).
    pub(crate) fn unchecked(waypoints: Vec<Vec2>, speed: f64, start: f64) -> Self {
        let mut cumulative = Vec::with_capacity(waypoints.len() + 1);
        let mut s = 0.0;
        cumulative.push(s);
        for k in 0..waypoints.len() {
            s += (waypoints[(k + 1) % waypoints.len()] - waypoints[k]).norm();
            cumulative.push(s);
        }
        Self {
            waypoints,
            cumulative,
            speed,
            start,
        }
    }

    /// At least two waypoints in the plane of [`MAX_POSITION`], a loop of length > 0,
    /// speed >= 0 and a finite start.
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.waypoints.len() < 2 {
            return Err(ParamError::new(
                "waypoints",
                format!("needs at least 2 points (got {})", self.waypoints.len()),
            ));
        }
        for (k, w) in self.waypoints.iter().enumerate() {
            in_plane(&format!("waypoints[{k}]"), w)?;
        }
        if self.length() <= 0.0 {
            return Err(ParamError::new(
                "waypoints",
                "are all the same point: the loop has length 0",
            ));
        }
        non_negative("speed", self.speed)?;
        finite("start", &[self.start])
    }

    /// The waypoints.
    pub fn waypoints(&self) -> &[Vec2] {
        &self.waypoints
    }

    /// The speed (m/s).
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// The arc length at t = 0 (m).
    pub fn start(&self) -> f64 {
        self.start
    }

    /// The loop's length (m).
    pub fn length(&self) -> f64 {
        self.cumulative[self.cumulative.len() - 1]
    }

    /// The point at arc length s (any finite s: the loop repeats), (2.5).
    pub fn at(&self, s: f64) -> Vec2 {
        // s modulo the length, exactly (fmod), in [0, length].
        let s = s.rem_euclid(self.length());
        // The last segment k < n with cumulative[k] <= s, by bisection over the cumulative
        // lengths: a long path costs log2(n) comparisons a position.
        let n = self.waypoints.len();
        let k = self.cumulative[1..n].partition_point(|&c| c <= s);
        let (a, b) = (self.waypoints[k], self.waypoints[(k + 1) % n]);
        let seg = self.cumulative[k + 1] - self.cumulative[k];
        if seg <= 0.0 {
            return a;
        }
        a + (b - a) * ((s - self.cumulative[k]) / seg)
    }
}

impl Motion {
    /// Every parameter finite, each named by its own field; R > 0 for an orbit, and the whole
    /// circle in the plane of [`MAX_POSITION`]; a polyline as [`Polyline::validate`]. Where a
    /// linear motion takes the centre, and whether an angle or an arc length overflows, depend
    /// on the horizon: [`Motion::validate_until`].
    pub fn validate(&self) -> Result<(), ParamError> {
        match self {
            Motion::Static => Ok(()),
            Motion::Path(p) => p.validate(),
            Motion::Linear { velocity, at } => validate_linear(velocity.as_slice(), *at),
            Motion::Orbit {
                center,
                radius,
                rate,
                phase,
            } => validate_orbit(center, *radius, *rate, *phase),
        }
    }

    /// The centre stays finite and in the plane of [`MAX_POSITION`] over a run from 0 to
    /// `t_final` (a valid motion, [`Motion::validate`], starting at `c0`): a linear motion at
    /// both ends of the run (a segment is farthest out at an end), an orbit's angle
    /// phi + w t and a path's arc length s + v t finite at its end (both are monotone in t).
    pub fn validate_until(&self, c0: Vec2, t_final: f64) -> Result<(), ParamError> {
        match self {
            Motion::Static => Ok(()),
            Motion::Linear { .. } => linear_until(|t| self.position(c0, t), t_final),
            Motion::Orbit { rate, phase, .. } if !(phase + rate * t_final).is_finite() => {
                Err(overflow("rate", "the angle phase + rate t", t_final))
            }
            Motion::Path(p) if !(p.start + p.speed * t_final).is_finite() => {
                Err(overflow("speed", "the arc length start + speed t", t_final))
            }
            Motion::Orbit { .. } | Motion::Path(_) => Ok(()),
        }
    }

    /// Whether the centre moves at all.
    pub fn moves(&self) -> bool {
        match self {
            Motion::Static => false,
            Motion::Linear { velocity, .. } => velocity.norm_squared() > 0.0,
            Motion::Orbit { rate, .. } => *rate != 0.0,
            Motion::Path(p) => p.speed > 0.0,
        }
    }

    /// The centre at t = 0 of a motion that defines it itself (orbit and path), or None (static
    /// and linear: the obstacle's `center` is its position at t = 0).
    pub fn start(&self) -> Option<Vec2> {
        match self {
            Motion::Static | Motion::Linear { .. } => None,
            Motion::Orbit { .. } | Motion::Path(_) => Some(self.position(Vec2::zeros(), 0.0)),
        }
    }

    /// r_i(t) for an obstacle whose `center` is `c0`.
    #[inline(always)]
    pub fn position(&self, c0: Vec2, t: f64) -> Vec2 {
        match self {
            Motion::Static => c0,
            Motion::Linear { velocity, at } => c0 + velocity * (t - at),
            Motion::Orbit {
                center,
                radius,
                rate,
                phase,
            } => {
                let (s, c) = crate::elementary::sin_cos(phase + rate * t);
                center + Vec2::new(c, s) * *radius
            }
            Motion::Path(p) => p.at(p.start + p.speed * t),
        }
    }

    /// The speed of the centre (m/s), constant for every motion.
    pub fn speed(&self) -> f64 {
        match self {
            Motion::Static => 0.0,
            Motion::Linear { velocity, .. } => velocity.norm(),
            Motion::Orbit { radius, rate, .. } => radius * rate.abs(),
            Motion::Path(p) => p.speed,
        }
    }
}

/// A linear motion's own checks, in the plane (2.3) or in space (10.20): the velocity and the
/// time t_c finite, each named by its field.
pub(crate) fn validate_linear(velocity: &[f64], at: f64) -> Result<(), ParamError> {
    finite("velocity", velocity)?;
    finite("at", &[at])
}

/// An orbit's own checks, in the plane (2.4) or in space (10.21), where its circle is
/// horizontal: the centre in range, R > 0, the whole circle within [`MAX_POSITION`] of the
/// origin along each axis, the rate and the phase finite.
pub(crate) fn validate_orbit<const D: usize>(
    center: &SVector<f64, D>,
    radius: f64,
    rate: f64,
    phase: f64,
) -> Result<(), ParamError> {
    in_plane("center", center)?;
    positive("radius", radius)?;
    let reach = center[0].abs().max(center[1].abs()) + radius;
    if reach > MAX_POSITION {
        let m = format!(
            "{radius:?} round {} reaches {reach:e} m from the origin along an axis: at most \
             {MAX_POSITION:e} m, so that distances keep their precision",
            coordinates(center)
        );
        return Err(ParamError::new("radius", m));
    }
    finite("rate", &[rate])?;
    finite("phase", &[phase])
}

/// A linear motion's centre, `position` at t, within [`MAX_POSITION`] of the origin along each
/// axis over a run from 0 to `t_final`: at both ends (a segment is farthest out at an end).
pub(crate) fn linear_until<const D: usize>(
    position: impl Fn(f64) -> SVector<f64, D>,
    t_final: f64,
) -> Result<(), ParamError> {
    for t in [0.0, t_final] {
        let p = position(t);
        if !within_plane(&p) {
            let m = format!(
                "takes the centre to {} at t = {t} s: it must stay within {MAX_POSITION:e} m of \
                 the origin along each axis, so that distances keep their precision",
                coordinates(&p)
            );
            return Err(ParamError::new("", m));
        }
    }
    Ok(())
}

/// The error of an angle or arc length, `what`, that is no longer finite at `t_final`.
pub(crate) fn overflow(field: &str, what: &str, t_final: f64) -> ParamError {
    let m = format!("makes {what} overflow by t = {t_final} s, the end of the run");
    ParamError::new(field, m)
}

/// A point as `[x, y]` or `[x, y, z]`, each coordinate as Debug writes it.
fn coordinates<const D: usize>(p: &SVector<f64, D>) -> String {
    let c: Vec<String> = p.iter().map(|c| format!("{c:?}")).collect();
    format!("[{}]", c.join(", "))
}

/// The `motion` table of an obstacle in a scenario file, as written.
#[cfg(feature = "serde")]
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum MotionTable {
    /// Does not move (the default).
    // A struct variant: serde checks its keys (it has none) as it does the other kinds'.
    Static {},
    /// At a constant velocity, through the obstacle's `center` at t = `at`.
    Linear {
        /// Velocity (m/s).
        #[serde(with = "crate::point_serde")]
        #[cfg_attr(feature = "schema", schemars(with = "[f64; 2]"))]
        velocity: Vec2,
        /// When the obstacle is at its `center` (s), default 0.
        #[serde(default)]
        at: f64,
    },
    /// On a circle; the obstacle's `center` is not given (it is where the orbit puts it at 0).
    Orbit {
        /// The orbit's centre.
        #[serde(with = "crate::point_serde")]
        #[cfg_attr(feature = "schema", schemars(with = "[f64; 2]"))]
        center: Vec2,
        /// The orbit's radius (m).
        radius: f64,
        /// Angular rate (rad/s), positive counter-clockwise.
        rate: f64,
        /// Angle at t = 0 (rad), default 0.
        #[serde(default)]
        phase: f64,
    },
    /// Round a closed polyline; the obstacle's `center` is not given.
    Path {
        /// The corners, in order; the last joins the first.
        #[serde(with = "crate::point_serde::list")]
        #[cfg_attr(feature = "schema", schemars(with = "Vec<[f64; 2]>", length(min = 2)))]
        waypoints: Vec<Vec2>,
        /// Speed along the loop (m/s).
        speed: f64,
        /// Arc length from the first waypoint at t = 0 (m), default 0.
        #[serde(default)]
        start: f64,
    },
}

/// The motion as written; its ranges are checked by [`Motion::validate`], with the setting.
#[cfg(feature = "serde")]
impl From<MotionTable> for Motion {
    fn from(t: MotionTable) -> Self {
        match t {
            MotionTable::Static {} => Motion::Static,
            MotionTable::Linear { velocity, at } => Motion::Linear { velocity, at },
            MotionTable::Orbit {
                center,
                radius,
                rate,
                phase,
            } => Motion::Orbit {
                center,
                radius,
                rate,
                phase,
            },
            MotionTable::Path {
                waypoints,
                speed,
                start,
            } => Motion::Path(Polyline::unchecked(waypoints, speed, start)),
        }
    }
}

#[cfg(feature = "serde")]
impl From<&Motion> for MotionTable {
    fn from(m: &Motion) -> Self {
        match m {
            Motion::Static => MotionTable::Static {},
            Motion::Linear { velocity, at } => MotionTable::Linear {
                velocity: *velocity,
                at: *at,
            },
            Motion::Orbit {
                center,
                radius,
                rate,
                phase,
            } => MotionTable::Orbit {
                center: *center,
                radius: *radius,
                rate: *rate,
                phase: *phase,
            },
            Motion::Path(p) => MotionTable::Path {
                waypoints: p.waypoints.clone(),
                speed: p.speed,
                start: p.start,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_motion_is_where_its_formula_says() {
        let c0 = Vec2::new(1.0, 2.0);
        assert_eq!(Motion::Static.position(c0, 7.0), c0);
        let lin = Motion::Linear {
            velocity: Vec2::new(0.5, -0.25),
            at: 0.0,
        };
        assert_eq!(lin.position(c0, 4.0), Vec2::new(3.0, 1.0));
        // Through c0 at t = 2 instead.
        let late = Motion::Linear {
            velocity: Vec2::new(0.5, -0.25),
            at: 2.0,
        };
        assert_eq!(late.position(c0, 2.0), c0);
        assert_eq!(late.position(c0, 0.0), Vec2::new(0.0, 2.5));
        let orbit = Motion::Orbit {
            center: Vec2::new(1.0, 0.0),
            radius: 2.0,
            rate: std::f64::consts::FRAC_PI_2,
            phase: 0.0,
        };
        // A quarter turn a second, counter-clockwise from (3, 0).
        assert!((orbit.position(c0, 0.0) - Vec2::new(3.0, 0.0)).norm() < 1e-15);
        assert!((orbit.position(c0, 1.0) - Vec2::new(1.0, 2.0)).norm() < 1e-15);
        assert!((orbit.position(c0, 2.0) - Vec2::new(-1.0, 0.0)).norm() < 1e-15);
        assert_eq!(orbit.start().unwrap(), orbit.position(c0, 0.0));
    }

    #[test]
    fn a_polyline_is_travelled_at_its_speed_and_loops() {
        // A unit square, 4 m round, at 0.5 m/s from 0.25 m along the first side.
        let sq = vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ];
        let p = Polyline::new(sq, 0.5, 0.25).unwrap();
        assert_eq!(p.length(), 4.0);
        let m = Motion::Path(p);
        let at = |t: f64| m.position(Vec2::zeros(), t);
        assert!((at(0.0) - Vec2::new(0.25, 0.0)).norm() < 1e-15);
        assert!((at(1.5) - Vec2::new(1.0, 0.0)).norm() < 1e-15);
        assert!((at(3.0) - Vec2::new(1.0, 0.75)).norm() < 1e-15);
        assert!((at(7.5) - Vec2::new(0.0, 0.0)).norm() < 1e-12);
        // One loop later, the same point.
        assert!((at(3.0 + 8.0) - at(3.0)).norm() < 1e-12);
        assert_eq!(m.speed(), 0.5);
    }

    #[test]
    fn a_degenerate_polyline_is_refused() {
        let e = Polyline::new(vec![Vec2::new(1.0, 1.0)], 1.0, 0.0).unwrap_err();
        assert_eq!(e.field, "waypoints");
        let e = Polyline::new(vec![Vec2::new(1.0, 1.0); 3], 1.0, 0.0).unwrap_err();
        assert!(e.reason.contains("length 0"), "{e}");
        let e = Polyline::new(vec![Vec2::zeros(), Vec2::x()], -1.0, 0.0).unwrap_err();
        assert_eq!(e.field, "speed");
    }
}

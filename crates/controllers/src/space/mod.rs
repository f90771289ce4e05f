//! Source seeking in space (docs/model.md §10): spherical obstacles, the signal in three
//! variables, the setting that decides the jumps, and two vehicles with the hybrid ESC law: the
//! point mass (§10.3) and the unicycle in space, at constant speed with steered yaw and pitch
//! (§10.7), joined to the setting by one [`SpaceController`]; and data-enabled extremum seeking
//! ([`des`], §10.8).
//!
//! The logic state and its sensing are the plane's ([`crate::Logic`], written once over
//! [`crate::environment::Body`]); each wedge of the plane becomes a prism, the wedge times a
//! slab around the sphere's height, whose distance is the plane's wedge distance where the
//! slab's heights are (§10.2); the law's rates in x1 and x2 are the planar law's own
//! ([`crate::point_mass`]). A point-mass run in space restricted to a plane is the run in the
//! plane, to the bit (§10.4).

mod controller;
pub mod des;
mod gradient;
mod kernel;
mod motion;
mod outcome;
mod point_mass;
mod setting;
mod unicycle;

pub use controller::{measured, position, SpaceController, SpaceLaw};
pub use des::{with_des3_law, Des3Law, Des3Params, WithDes3Law};
pub use kernel::{Flow3, UnicycleFlow3};
pub use motion::Motion3;
#[cfg(feature = "serde")]
pub use motion::Motion3Table;
pub use outcome::SpaceOutcomeObserver;
pub use point_mass::{PointMass3Esc, PointMass3Params};
pub use setting::Setting3;
pub use unicycle::{Unicycle3Esc, Unicycle3Params};

/// The line-holding adversarial signal in space (docs/model.md (10.7)): e = epsilon s(x) with
/// s(x) = (0, x2 - c2, x3 - c3) inside the round tube (x2 - c2)^2 + (x3 - c3)^2 <= h^2 around
/// the line through c along x1, 0 outside; subtracted from the vehicle's velocity. It pulls the
/// vehicle back onto the line in both transverse axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tube {
    /// epsilon >= 0 (0: no perturbation).
    pub epsilon: f64,
    /// A point c of the line.
    pub center: Vec3,
    /// The tube's radius h > 0 (m).
    pub half_width: f64,
}

impl Default for Tube {
    /// Off, around the line through (0.6, 0, 0) with h = 0.05, the plane's (5.3) lifted.
    fn default() -> Self {
        Self {
            epsilon: 0.0,
            center: Vec3::new(0.6, 0.0, 0.0),
            half_width: 0.05,
        }
    }
}

impl Tube {
    /// epsilon >= 0, a centre in range, h > 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("epsilon", self.epsilon)?;
        in_plane("center", &self.center)?;
        positive("half_width", self.half_width)
    }

    /// e(x) (10.7).
    #[inline]
    pub fn velocity(&self, x: &Vec3) -> Vec3 {
        let (u, w) = (x[1] - self.center[1], x[2] - self.center[2]);
        match self.epsilon > 0.0 && u * u + w * w <= self.half_width * self.half_width {
            true => Vec3::new(0.0, self.epsilon * u, self.epsilon * w),
            false => Vec3::zeros(),
        }
    }
}

use crate::environment::{chords, in_plane, swept_clearance, Body};
use hybrid_core::param::{non_negative, positive, ParamError};

/// A point or vector of space.
pub type Vec3 = nalgebra::Vector3<f64>;

/// A ball the vehicle must not enter: centre r_i(t) and radius b_i (docs/model.md §10.1). The
/// centre moves by `motion` ([`Motion3::Static`] by default, §10.1) from `center` (§10.9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre: r_i(0), except for a linear motion, which passes it at its time `at`; an orbit
    /// sets it to where it puts the sphere at t = 0.
    pub center: Vec3,
    /// Radius b_i > 0.
    pub radius: f64,
    /// How the centre moves (docs/model.md §10.9).
    pub motion: Motion3,
}

impl Sphere {
    /// The sphere of `center` and `radius`, standing still.
    pub fn new(center: Vec3, radius: f64) -> Self {
        Self {
            center,
            radius,
            motion: Motion3::Static,
        }
    }

    /// The sphere of `radius` moving by `motion` from `center` (10.20); an orbit places the
    /// sphere itself (10.21), and its `center` is where the orbit is at t = 0.
    pub fn moving(center: Vec3, radius: f64, motion: Motion3) -> Self {
        Self {
            center: motion.start().unwrap_or(center),
            radius,
            motion,
        }
    }

    /// A centre within [`crate::MAX_POSITION`] of the origin along each axis, a radius > 0 and
    /// a valid motion ([`Motion3::validate`], its errors under `motion`). An orbit places the
    /// centre itself: its `center` is not the user's, and a bad value is the motion's error.
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.motion.start().is_none() {
            in_plane("center", &self.center)?;
        }
        positive("radius", self.radius)?;
        self.motion.validate().map_err(|e| e.within("motion"))
    }

    /// The centre within [`crate::MAX_POSITION`] of the origin along each axis at every time of
    /// a run from 0 to `t_final`, for a valid sphere ([`Motion3::validate_until`]).
    pub fn validate_until(&self, t_final: f64) -> Result<(), ParamError> {
        self.motion
            .validate_until(self.center, t_final)
            .map_err(|e| e.within("motion"))
    }

    /// Whether the sphere moves.
    pub fn moves(&self) -> bool {
        self.motion.moves()
    }

    /// The centre r_i(t) ((10.20), (10.21)); a static sphere's `center` itself.
    #[inline(always)]
    pub fn center_at(&self, t: f64) -> Vec3 {
        match self.motion {
            Motion3::Static => self.center,
            _ => self.moving_center(t),
        }
    }

    /// r_i(t) of a moving sphere, out of line, so that the static path keeps its code.
    #[cold]
    #[inline(never)]
    fn moving_center(&self, t: f64) -> Vec3 {
        self.motion.position(self.center, t)
    }

    /// |x - r_i(t)| - b_i (negative inside).
    #[inline]
    pub fn clearance(&self, t: f64, x: &Vec3) -> f64 {
        (x - self.center_at(t)).norm() - self.radius
    }

    /// The smallest clearance between two steps (docs/model.md §10.9): the vehicle moving
    /// straight from `p0` at `t0` to `p1` at `t1` and the centre along its motion, as the closest
    /// approach of their relative path to the centre. A linear motion makes that path a segment;
    /// an orbit's is taken as chords, each at most a quarter of the radius long (at most
    /// [`crate::MAX_CHORDS`] a step), as in the plane.
    pub fn swept_clearance(&self, t0: f64, p0: &Vec3, t1: f64, p1: &Vec3) -> f64 {
        let straight = matches!(self.motion, Motion3::Static | Motion3::Linear { .. });
        let chords = chords(straight, self.motion.speed(), t1 - t0, self.radius);
        let center = |t: f64| self.center_at(t);
        swept_clearance(self.radius, chords, center, (t0, p0), (t1, p1))
    }
}

impl Body for Sphere {
    type Point = Vec3;

    #[inline(always)]
    fn radius(&self) -> f64 {
        self.radius
    }

    #[inline(always)]
    fn distance_sq(&self, t: f64, x: &Vec3) -> f64 {
        (x - self.center_at(t)).norm_squared()
    }

    #[inline(always)]
    fn clearance(&self, t: f64, x: &Vec3) -> f64 {
        Sphere::clearance(self, t, x)
    }
}

/// The shape of J in space (docs/model.md (10.1)): the plane's quadratic and Gaussian, of the
/// distance in three coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Field3 {
    /// J(x) = |x - x*|^2.
    Quadratic,
    /// J(x) = A (1 - exp(-|x - x*|^2 / (2 s^2))).
    Gaussian {
        /// A > 0.
        amplitude: f64,
        /// s > 0 (m).
        width: f64,
    },
}

/// The signal J in space, to be minimised, with its source x* standing still.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Signal3 {
    /// The field.
    pub field: Field3,
    /// The source x*.
    pub target: Vec3,
}

impl Signal3 {
    /// The quadratic around `target`.
    pub fn quadratic(target: Vec3) -> Self {
        Self {
            field: Field3::Quadratic,
            target,
        }
    }

    /// A target within [`crate::MAX_POSITION`] of the origin along each axis, and the field's
    /// parameters > 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        in_plane("target", &self.target)?;
        match self.field {
            Field3::Quadratic => Ok(()),
            Field3::Gaussian { amplitude, width } => {
                positive("amplitude", amplitude)?;
                positive("width", width)
            }
        }
    }

    /// J(x) (10.1): the same operations as the plane's field, so that at x3 = x3* the value is
    /// the plane's to the bit (|x - x*|^2 adds 0 last).
    #[inline]
    pub fn value(&self, x: &Vec3) -> f64 {
        let r2 = (x - self.target).norm_squared();
        match self.field {
            Field3::Quadratic => r2,
            Field3::Gaussian { amplitude, width } => {
                amplitude * (1.0 - crate::elementary::exp(r2 * (-0.5 / (width * width))))
            }
        }
    }
}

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
mod outcome;
mod point_mass;
mod setting;
mod unicycle;

pub use controller::{measured, position, SpaceController, SpaceLaw};
pub use des::{with_des3_law, Des3Law, Des3Params, WithDes3Law};
pub use kernel::Flow3;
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

use crate::environment::{in_plane, Body};
use hybrid_core::param::{non_negative, positive, ParamError};

/// A point or vector of space.
pub type Vec3 = nalgebra::Vector3<f64>;

/// A ball the vehicle must not enter: centre r_i and radius b_i, standing still (docs/model.md
/// §10.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre r_i.
    pub center: Vec3,
    /// Radius b_i > 0.
    pub radius: f64,
}

impl Sphere {
    /// The sphere of `center` and `radius`.
    pub fn new(center: Vec3, radius: f64) -> Self {
        Self { center, radius }
    }

    /// A centre within [`crate::MAX_POSITION`] of the origin along each axis and a radius > 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        in_plane("center", &self.center)?;
        positive("radius", self.radius)
    }

    /// |x - r_i| - b_i (negative inside).
    #[inline]
    pub fn clearance(&self, x: &Vec3) -> f64 {
        (x - self.center).norm() - self.radius
    }
}

impl Body for Sphere {
    type Point = Vec3;

    #[inline(always)]
    fn radius(&self) -> f64 {
        self.radius
    }

    #[inline(always)]
    fn distance_sq(&self, _t: f64, x: &Vec3) -> f64 {
        (x - self.center).norm_squared()
    }

    #[inline(always)]
    fn clearance(&self, _t: f64, x: &Vec3) -> f64 {
        Sphere::clearance(self, x)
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

//! The adversarial signal e = epsilon s(x) (docs/model.md §5, (5.1), (5.2)).

use crate::Vec2;
use hybrid_core::param::{finite, non_negative, ParamError};

/// Which components of s are active where.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum Window {
    /// Each component looks only at its own coordinate (the thesis).
    PerAxis,
    /// Both components active only inside the rectangle.
    Box,
}

/// Where the perturbation enters the closed loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum Entry {
    /// Subtracted from the vehicle's velocity (the thesis).
    Velocity,
    /// J is measured at x + e.
    Measurement,
}

/// e = epsilon s(x), with s_i(x) = x_i - centre_i inside the window and 0 outside.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct Perturbation {
    /// Size epsilon >= 0 (0 switches it off).
    pub epsilon: f64,
    /// Centre of the window and point the perturbation pulls towards.
    #[cfg_attr(feature = "serde", serde(with = "crate::point_serde"))]
    pub center: Vec2,
    /// Half-widths of the window.
    #[cfg_attr(feature = "serde", serde(with = "crate::point_serde"))]
    pub half_width: Vec2,
    /// Window shape.
    pub window: Window,
    /// Where it enters.
    pub enters: Entry,
}

impl Default for Perturbation {
    fn default() -> Self {
        Self {
            epsilon: 0.0,
            center: Vec2::new(0.6, 0.0),
            half_width: Vec2::new(0.15, 0.05),
            window: Window::PerAxis,
            enters: Entry::Velocity,
        }
    }
}

impl Perturbation {
    /// epsilon >= 0, a finite centre and half-widths >= 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("epsilon", self.epsilon)?;
        finite("center", self.center.as_slice())?;
        for h in self.half_width.iter() {
            if !(h.is_finite() && *h >= 0.0) {
                return Err(ParamError::new(
                    "half_width",
                    format!("must be >= 0 (got {:?})", self.half_width.as_slice()),
                ));
            }
        }
        Ok(())
    }

    /// s(x) (docs/model.md §5, (5.1), the window read as an absolute value).
    #[inline]
    pub fn s(&self, x: &Vec2) -> Vec2 {
        let dx = x - self.center;
        let in0 = dx[0].abs() <= self.half_width[0];
        let in1 = dx[1].abs() <= self.half_width[1];
        match self.window {
            Window::PerAxis => {
                Vec2::new(if in0 { dx[0] } else { 0.0 }, if in1 { dx[1] } else { 0.0 })
            }
            Window::Box => {
                if in0 && in1 {
                    dx
                } else {
                    Vec2::zeros()
                }
            }
        }
    }

    /// e(x) = epsilon s(x).
    #[inline]
    pub fn e(&self, x: &Vec2) -> Vec2 {
        if self.epsilon == 0.0 {
            Vec2::zeros()
        } else {
            self.s(x) * self.epsilon
        }
    }

    /// The part subtracted from the velocity.
    #[inline]
    pub fn velocity(&self, x: &Vec2) -> Vec2 {
        match self.enters {
            Entry::Velocity => self.e(x),
            Entry::Measurement => Vec2::zeros(),
        }
    }

    /// The point at which J is measured.
    #[inline]
    pub fn measured_at(&self, x: &Vec2) -> Vec2 {
        match self.enters {
            Entry::Velocity => *x,
            Entry::Measurement => x + self.e(x),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_axis_window_is_an_absolute_value_per_component() {
        let p = Perturbation {
            epsilon: 0.5,
            ..Default::default()
        };
        // Both inside.
        let s = p.s(&Vec2::new(0.7, 0.02));
        assert!((s[0] - 0.1).abs() < 1e-15 && (s[1] - 0.02).abs() < 1e-15);
        // x1 inside, x2 outside: only the first component.
        let s = p.s(&Vec2::new(0.5, 0.3));
        assert!((s[0] + 0.1).abs() < 1e-15 && s[1] == 0.0);
        // Far away on both: nothing (the printed "or" would make this x - 0.6).
        assert_eq!(p.s(&Vec2::new(2.0, 1.0)), Vec2::zeros());
        assert!((p.e(&Vec2::new(0.7, 0.02))[0] - 0.05).abs() < 1e-15);
    }

    #[test]
    fn box_window_needs_both_coordinates_inside() {
        let p = Perturbation {
            epsilon: 1.0,
            window: Window::Box,
            ..Default::default()
        };
        assert_eq!(p.s(&Vec2::new(0.5, 0.3)), Vec2::zeros());
        let s = p.s(&Vec2::new(0.5, 0.01));
        assert!((s[0] + 0.1).abs() < 1e-15 && (s[1] - 0.01).abs() < 1e-15);
    }

    #[test]
    fn entry_point_selects_velocity_or_measurement() {
        let x = Vec2::new(0.7, 0.0);
        let v = Perturbation {
            epsilon: 1.0,
            ..Default::default()
        };
        assert!((v.velocity(&x)[0] - 0.1).abs() < 1e-15);
        assert_eq!(v.measured_at(&x), x);
        let m = Perturbation {
            epsilon: 1.0,
            enters: Entry::Measurement,
            ..Default::default()
        };
        assert_eq!(m.velocity(&x), Vec2::zeros());
        assert!((m.measured_at(&x)[0] - 0.8).abs() < 1e-15);
    }
}

//! The DES law's parameters (docs/model.md §6.3, (6.4)-(6.6); Table A.1) and their validation:
//! the order of the basis, the barrier model, the acceleration and the gains.

use super::grid;
use crate::geometry::Vec2;
use crate::Setting;
use hybrid_core::param::{finite, non_negative, positive, ParamError};

/// Largest polynomial order supported (45 weights).
pub const MAX_ORDER: usize = 8;
pub(super) const MAX_WEIGHTS: usize = (MAX_ORDER + 1) * (MAX_ORDER + 2) / 2;

/// Number of monomials z1^i z2^j with i + j <= m.
pub const fn weights_for_order(m: usize) -> usize {
    (m + 1) * (m + 2) / 2
}

/// What the weights learn where an obstacle is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum BarrierModel {
    /// The weights learn the signal J only; the controller adds the exact gradient of its own
    /// barrier B(d_q(z; r)): grad J_q ~ grad(b(z)^T w) + grad B. (hsim's default,
    /// docs/model.md §8, item 13.)
    #[default]
    Known,
    /// The specification literally: the weights learn the whole localization function J_q,
    /// barrier included, from y = J_q(z) and y_k = J_q(z_k).
    Learned,
}

/// How z follows the model's projected gradient (docs/model.md §6.3, (6.7)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum Acceleration {
    /// The first-order flow (6.4) (the thesis).
    #[default]
    None,
    /// Heavy ball: dz/dt = v, dv/dt = stiffness^2 F(z) - damping v.
    HeavyBall,
    /// Nesterov's ODE: dz/dt = v, dv/dt = stiffness^2 F(z) - 3 v / (t + t0).
    Nesterov,
}

/// Gains of the DES law.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct DesParams {
    /// Polynomial order m (2, 4, 6 or 8 in the thesis; any 1..=8 here).
    pub order: usize,
    /// kappa: rate of the projected gradient flow of z.
    pub kappa: f64,
    /// gamma: adaptation gain of the weights.
    pub gamma: f64,
    /// alpha1: weight of the real-time term.
    pub alpha1: f64,
    /// alpha2: weight of the recorded-data term.
    pub alpha2: f64,
    /// Centre z_c of the navigation set F.
    #[cfg_attr(feature = "serde", serde(with = "crate::point_serde"))]
    #[cfg_attr(feature = "schema", schemars(with = "[f64; 2]"))]
    pub nav_center: Vec2,
    /// Radius r_ns of the navigation set F.
    pub nav_radius: f64,
    /// The monomials are formed of (z - z_c) / scale (docs/controllers.md: unscaled high-order
    /// monomials make Psi vanishingly small). None: r_ns / sqrt(2), which maps the default
    /// data grid onto about [-1, 1]^2 ([`DesParams::scale`]).
    pub scale: Option<f64>,
    /// Whether the barrier is learned with the signal or added exactly.
    #[cfg_attr(feature = "serde", serde(rename = "barrier_model"))]
    pub barrier: BarrierModel,
    /// First-order flow, heavy ball or Nesterov (6.7).
    pub acceleration: Acceleration,
    /// Stiffness k_m (1/s) of the accelerated flows.
    pub stiffness: f64,
    /// Damping c (1/s) of the heavy ball; None: 2 sqrt(2) k_m, critical on a quadratic J.
    pub damping: Option<f64>,
    /// t0 (s) of Nesterov's damping 3 / (t + t0).
    pub nesterov_t0: f64,
}

impl Default for DesParams {
    fn default() -> Self {
        Self {
            order: 2,
            kappa: 5.0,
            gamma: 20.0,
            alpha1: 1.0,
            alpha2: 1.0,
            nav_center: Vec2::zeros(),
            nav_radius: 5.0,
            scale: None,
            barrier: BarrierModel::Known,
            acceleration: Acceleration::None,
            stiffness: 5.0,
            damping: None,
            nesterov_t0: 0.1,
        }
    }
}

impl DesParams {
    /// Order 1 to [`MAX_ORDER`], kappa and gamma > 0, alpha1 and alpha2 >= 0, a finite
    /// navigation centre, r_ns > 0 and a scale > 0 where given.
    pub fn validate(&self) -> Result<(), ParamError> {
        if !(1..=MAX_ORDER).contains(&self.order) {
            return Err(ParamError::new(
                "order",
                format!(
                    "must be an integer from 1 to {MAX_ORDER} (got {})",
                    self.order
                ),
            ));
        }
        positive("kappa", self.kappa)?;
        positive("gamma", self.gamma)?;
        non_negative("alpha1", self.alpha1)?;
        non_negative("alpha2", self.alpha2)?;
        finite("nav_center", self.nav_center.as_slice())?;
        positive("nav_radius", self.nav_radius)?;
        if let Some(s) = self.scale {
            positive("scale", s)?;
        }
        positive("stiffness", self.stiffness)?;
        if let Some(c) = self.damping {
            positive("damping", c)?;
        }
        positive("nesterov_t0", self.nesterov_t0)
    }

    /// The law in `setting`: in continuous time without vehicle limits, and with the barrier
    /// learned only around obstacles that stay put.
    pub fn validate_setting(&self, setting: &Setting) -> Result<(), ParamError> {
        if setting.sampling.is_some() || setting.limits != crate::Limits::default() {
            return Err(ParamError::new(
                "kind",
                "= \"des\" runs in continuous time without vehicle limits: [sampling], \
                 vehicle.max_speed and vehicle.max_turn_rate apply to hybrid_esc and smooth_esc",
            ));
        }
        if self.barrier == BarrierModel::Learned && setting.obstacles_move() {
            return Err(ParamError::new(
                "barrier_model",
                "\"learned\" fits the barrier to data recorded around obstacles that stay put; \
                 with moving obstacles use \"known\"",
            ));
        }
        Ok(())
    }

    /// The states the acceleration adds: the velocity v (2), or none.
    pub fn velocity_states(&self) -> usize {
        match self.acceleration {
            Acceleration::None => 0,
            Acceleration::HeavyBall | Acceleration::Nesterov => 2,
        }
    }

    /// The damping of the velocity at time t (6.7).
    pub(super) fn damping_at(&self, t: f64) -> f64 {
        match self.acceleration {
            Acceleration::Nesterov => 3.0 / (t + self.nesterov_t0),
            _ => self
                .damping
                .unwrap_or(2.0 * std::f64::consts::SQRT_2 * self.stiffness),
        }
    }

    /// The scale of the monomials: the given one, or r_ns / sqrt(2).
    pub fn scale(&self) -> f64 {
        self.scale
            .unwrap_or(self.nav_radius / std::f64::consts::SQRT_2)
    }

    /// The half-width of the default data grid: 0.99 r_ns / sqrt(2), the square inscribed in F
    /// with a 1 % margin.
    pub fn default_grid_half_width(&self) -> f64 {
        0.99 * self.nav_radius / std::f64::consts::SQRT_2
    }

    /// The default recorded data: an (m + 1) x (m + 1) grid over the square inscribed in F.
    pub fn default_grid(&self) -> Vec<Vec2> {
        grid(
            self.nav_center,
            self.default_grid_half_width(),
            self.order + 1,
        )
    }
}

//! Nonholonomic unicycle hybrid extremum seeking H_nh (docs/model.md §6.2, (6.3)).
//!
//! The thesis's printed unicycle flow map cannot be decoded; hsim uses forward-velocity source
//! seeking with constant turning (Zhang, Arnold, Ghods, Siranosian and Krstic, Systems & Control
//! Letters 2007), written for minimisation.

use crate::{Dither, FlowLaw, Logic, Setting, Vec2};
use hybrid_core::param::{finite, positive, ParamError};
use hybrid_core::{Integrator, State};

/// Gains of the unicycle law (docs/model.md §6.2: c_g = 0.8 gives the point mass's averaged
/// rate with a = 0.01).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct UnicycleParams {
    /// Dither frequency w (rad/s).
    pub omega: f64,
    /// Dither amplitude a.
    pub a: f64,
    /// Gradient gain c_g.
    pub c_g: f64,
    /// Washout rate h (1/s).
    pub h: f64,
    /// Frequency reduction factor k1: the turning rate is w / k1.
    pub k1: f64,
}

impl Default for UnicycleParams {
    fn default() -> Self {
        Self {
            omega: 1000.0,
            a: 0.01,
            c_g: 0.8,
            h: 1.0,
            k1: 8.0,
        }
    }
}

impl UnicycleParams {
    /// Every gain finite and > 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("omega", self.omega)?;
        positive("a", self.a)?;
        positive("c_g", self.c_g)?;
        positive("h", self.h)?;
        positive("k1", self.k1)
    }
}

/// The default initial heading theta(0) (rad).
pub const DEFAULT_HEADING: f64 = 0.1;

/// The unicycle hybrid ESC law. Continuous state (x1, x2, theta, nu): position, heading and the
/// washout filter of the measurement.
///
/// - u = -c_g (J_q(x) - nu) sin wt + a w cos wt        (forward speed)
/// - dx/dt = u (cos theta, sin theta) - epsilon s(x)
/// - dtheta/dt = w0 = w / k1
/// - dnu/dt = h (J_q(x) - nu)
#[derive(Debug, Clone, PartialEq)]
pub struct UnicycleEsc {
    params: UnicycleParams,
    theta0: f64,
    dither: Dither,
    /// (sin, cos) of w0 t, tabulated like the dither: the heading turns at the constant rate
    /// w0 = w / k1 and no jump changes it, so theta(t) = theta0 + w0 t (docs/model.md §6.2).
    turn: Dither,
    /// (sin theta0, cos theta0).
    start_heading: (f64, f64),
}

impl UnicycleEsc {
    /// The law with gains `params` and initial heading `theta0`, its dither tabulated for
    /// `integrator` ([`Dither::for_integrator`]).
    pub fn new(
        params: UnicycleParams,
        theta0: f64,
        integrator: &Integrator,
    ) -> Result<Self, ParamError> {
        params.validate()?;
        finite("heading", &[theta0])?;
        Ok(Self {
            params,
            theta0,
            dither: Dither::for_integrator(params.omega, integrator),
            turn: Dither::for_integrator(params.omega / params.k1, integrator),
            start_heading: theta0.sin_cos(),
        })
    }

    /// The gains.
    pub fn params(&self) -> &UnicycleParams {
        &self.params
    }
}

impl FlowLaw<4> for UnicycleEsc {
    #[inline]
    fn flow_map(&self, t: f64, x: &State<4>, logic: &Logic, setting: &Setting) -> State<4> {
        let p = &self.params;
        let (s, c) = self.dither.sin_cos(t);
        let (jq, e) = setting.measure(t, &Vec2::new(x[0], x[1]), logic);
        let u = -p.c_g * (jq - x[3]) * s + p.a * p.omega * c;
        // sin and cos of theta(t) = theta0 + w0 t by the angle sum, from the table of w0 t:
        // no sin/cos per stage (x[2] integrates the same heading, for the log).
        let (sw, cw) = self.turn.sin_cos(t);
        let (s0, c0) = self.start_heading;
        let (sh, ch) = (s0 * cw + c0 * sw, c0 * cw - s0 * sw);
        State::<4>::new(
            u * ch - e[0],
            u * sh - e[1],
            p.omega / p.k1,
            p.h * (jq - x[3]),
        )
    }

    #[inline]
    fn position(&self, x: &State<4>) -> Vec2 {
        Vec2::new(x[0], x[1])
    }

    #[inline]
    fn heading(&self, x: &State<4>) -> f64 {
        x[2]
    }

    /// x(0) = x0, theta(0) = theta0, nu(0) = J(x0).
    fn initial_state(&self, start: &Vec2, setting: &Setting) -> State<4> {
        let j0 = setting.signal_measured(0.0, start);
        State::<4>::new(start[0], start[1], self.theta0, j0)
    }

    fn state_names(&self) -> Vec<&'static str> {
        vec!["x", "y", "heading", "nu"]
    }
}

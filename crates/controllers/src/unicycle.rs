//! Nonholonomic unicycle hybrid extremum seeking H_nh (MODEL.md section 6.2).
//!
//! The thesis's printed unicycle flow map cannot be decoded; hsim uses forward-velocity source
//! seeking with constant turning (Zhang, Arnold, Ghods, Siranosian and Krstic, Systems & Control
//! Letters 2007), written for minimisation.

use crate::{Dither, FlowLaw, Logic, Setting, Vec2};
use hybrid_core::State;

/// The unicycle hybrid ESC law. Continuous state (x1, x2, theta, nu): position, heading and the
/// washout filter of the measurement.
///
/// - u = -c_g (J_q(x) - nu) sin wt + a w cos wt        (forward speed)
/// - dx/dt = u (cos theta, sin theta) - epsilon s(x)
/// - dtheta/dt = w0 = w / k1
/// - dnu/dt = h (J_q(x) - nu)
#[derive(Debug, Clone, PartialEq)]
pub struct UnicycleEsc {
    /// Dither amplitude a.
    pub a: f64,
    /// Gradient gain c_g.
    pub c_g: f64,
    /// Washout rate h (1/s).
    pub h: f64,
    /// Frequency reduction factor k1: the turning rate is w / k1.
    pub k1: f64,
    /// Initial heading theta(0) (rad).
    pub theta0: f64,
    dither: Dither,
}

impl UnicycleEsc {
    /// The law with dither frequency `omega` (rad/s), a table of `points` dither values per
    /// period (2 per RK4 step; 0 for none), and a, c_g, h, k1, theta0.
    pub fn new(omega: f64, points: usize, a: f64, c_g: f64, h: f64, k1: f64, theta0: f64) -> Self {
        Self {
            a,
            c_g,
            h,
            k1,
            theta0,
            dither: Dither::new(omega, points),
        }
    }

    /// Dither frequency w (rad/s).
    pub fn omega(&self) -> f64 {
        self.dither.omega()
    }
}

impl Default for UnicycleEsc {
    /// MODEL.md 6.2: c_g = 0.8 gives the point mass's averaged rate with a = 0.01.
    fn default() -> Self {
        Self::new(1000.0, 64, 0.01, 0.8, 1.0, 8.0, 0.1)
    }
}

impl FlowLaw<4> for UnicycleEsc {
    #[inline]
    fn flow_map(&self, t: f64, x: &State<4>, logic: &Logic, setting: &Setting) -> State<4> {
        let (s, c) = self.dither.sin_cos(t);
        let pos = Vec2::new(x[0], x[1]);
        let jq = setting.localization(&pos, logic.q, logic);
        let e = setting.perturbation.velocity(&pos);
        let w = self.dither.omega();
        let u = -self.c_g * (jq - x[3]) * s + self.a * w * c;
        let (sh, ch) = x[2].sin_cos();
        State::<4>::new(
            u * ch - e[0],
            u * sh - e[1],
            w / self.k1,
            self.h * (jq - x[3]),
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
        let j0 = setting
            .signal
            .value(&setting.perturbation.measured_at(start));
        State::<4>::new(start[0], start[1], self.theta0, j0)
    }

    fn state_names(&self) -> Vec<&'static str> {
        vec!["x", "y", "heading", "nu"]
    }
}

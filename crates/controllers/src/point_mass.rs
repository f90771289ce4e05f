//! Point-mass hybrid extremum seeking H_pm (MODEL.md section 6.1, thesis [5.1]-[5.6]).

use crate::{Dither, FlowLaw, Logic, Setting, Vec2};
use hybrid_core::State;

/// The point-mass hybrid ESC law. Continuous state (x1, x2, xi1, xi2): the (dithered) position
/// and the gradient filter.
///
/// - dx/dt  = a w (cos wt, -sin wt) - k xi - epsilon s(x)
/// - dxi/dt = -wbar (xi - (2/a) (sin wt, cos wt) J_q(x))
///
/// Descent on J_q (the thesis prints "+ k x"; see docs/model.md).
#[derive(Debug, Clone, PartialEq)]
pub struct PointMassEsc {
    /// Filter rate wbar (1/s).
    pub omega_bar: f64,
    /// Dither amplitude a.
    pub a: f64,
    /// Descent gain k.
    pub k: f64,
    dither: Dither,
}

impl PointMassEsc {
    /// The law with dither frequency `omega` (rad/s), a table of `points` dither values per
    /// period (2 per RK4 step; 0 for none) and the gains wbar, a, k.
    pub fn new(omega: f64, points: usize, omega_bar: f64, a: f64, k: f64) -> Self {
        Self {
            omega_bar,
            a,
            k,
            dither: Dither::new(omega, points),
        }
    }

    /// Dither frequency w (rad/s).
    pub fn omega(&self) -> f64 {
        self.dither.omega()
    }
}

impl Default for PointMassEsc {
    /// Table A.1 of the thesis, dither table for RK4 at 32 steps per period.
    fn default() -> Self {
        Self::new(1000.0, 64, 1.0, 0.01, 0.002)
    }
}

impl FlowLaw<4> for PointMassEsc {
    #[inline]
    fn flow_map(&self, t: f64, x: &State<4>, logic: &Logic, setting: &Setting) -> State<4> {
        let (s, c) = self.dither.sin_cos(t);
        let pos = Vec2::new(x[0], x[1]);
        let jq = setting.localization(&pos, logic.q, logic);
        let e = setting.perturbation.velocity(&pos);
        let aw = self.a * self.dither.omega();
        let g = 2.0 / self.a * jq;
        State::<4>::new(
            aw * c - self.k * x[2] - e[0],
            -aw * s - self.k * x[3] - e[1],
            -self.omega_bar * (x[2] - g * s),
            -self.omega_bar * (x[3] - g * c),
        )
    }

    #[inline]
    fn position(&self, x: &State<4>) -> Vec2 {
        Vec2::new(x[0], x[1])
    }

    /// x(0) = x0 + a (0, 1) (the dither's value at t = 0), xi(0) = 0.
    fn initial_state(&self, start: &Vec2, _setting: &Setting) -> State<4> {
        State::<4>::new(start[0], start[1] + self.a, 0.0, 0.0)
    }

    fn state_names(&self) -> Vec<&'static str> {
        vec!["x", "y", "xi_x", "xi_y"]
    }
}

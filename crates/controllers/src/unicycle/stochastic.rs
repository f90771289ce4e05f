//! The unicycle law with a stochastic dither (docs/model.md §6.6, (6.14)).

use super::UnicycleEsc;
use crate::controller::by_lane_kernel;
use crate::geometry::{State, Vec2};
use crate::{FlowLaw, Logic, PhaseNoise, Setting};

/// The unicycle law with a stochastic dither (docs/model.md §6.6, (6.14)): the phase
/// phi(t) = w t + sigma B(t) drives the speed's dither, the demodulation and the heading
/// theta = theta0 + phi / k1, and the state holds the mean position m, so that the vehicle is at
/// m + D(phi) with the bounded dither displacement D of (6.14). Its own type, so that the
/// sinusoidal law's hot loop has no branch for it. Continuous state (m_x, m_y, nu).
#[derive(Debug, Clone, PartialEq)]
pub struct StochasticUnicycleEsc {
    pub(super) law: UnicycleEsc,
    pub(super) noise: PhaseNoise,
}

impl StochasticUnicycleEsc {
    /// The phase phi(t), its (sin, cos) and the heading's (sin, cos) at time t.
    fn phase(&self, t: f64) -> (f64, (f64, f64), (f64, f64)) {
        let phi = self.noise.phase(self.law.params.omega, t);
        let heading = self.law.theta0 + phi / self.law.params.k1;
        (phi, phi.sin_cos(), heading.sin_cos())
    }

    /// The dither displacement D(phi) = a int_0^phi cos(psi) (cos, sin)(theta0 + psi / k1) dpsi
    /// in closed form (6.14).
    fn displacement(&self, phi: f64) -> Vec2 {
        let p = &self.law.params;
        let (a, th0) = (p.a, self.law.theta0);
        let alpha = 1.0 + 1.0 / p.k1;
        let beta = 1.0 - 1.0 / p.k1;
        let (s0, c0) = th0.sin_cos();
        let (sa, ca) = (th0 + alpha * phi).sin_cos();
        // (sin(beta phi - theta0) + sin theta0) / beta and (cos(beta phi - theta0) - cos theta0)
        // / beta, written through sin(beta phi / 2) / beta so that k1 = 1 (beta = 0) is finite.
        let half = 0.5 * beta * phi;
        let ratio = if half.abs() < 1e-8 {
            0.5 * phi
        } else {
            half.sin() / beta
        };
        let (sm, cm) = (half - th0).sin_cos();
        Vec2::new(
            0.5 * a * ((sa - s0) / alpha + 2.0 * ratio * cm),
            0.5 * a * ((c0 - ca) / alpha - 2.0 * ratio * sm),
        )
    }
}

impl FlowLaw<3> for StochasticUnicycleEsc {
    by_lane_kernel!(3);

    #[inline]
    fn flow_map(&self, t: f64, x: &State<3>, logic: &Logic, setting: &Setting) -> State<3> {
        let p = &self.law.params;
        let (phi, (s, _), (sh, ch)) = self.phase(t);
        let d = self.displacement(phi);
        let (jq, e) = setting.measure(t, &Vec2::new(x[0] + d[0], x[1] + d[1]), logic);
        let u = -p.c_g * (jq - x[2]) * s;
        State::<3>::new(u * ch - e[0], u * sh - e[1], p.h * (jq - x[2]))
    }

    /// m + D(phi(t)).
    #[inline]
    fn position(&self, t: f64, x: &State<3>) -> Vec2 {
        Vec2::new(x[0], x[1]) + self.displacement(self.noise.phase(self.law.params.omega, t))
    }

    /// theta0 + phi(t) / k1.
    #[inline]
    fn heading(&self, t: f64, _x: &State<3>) -> f64 {
        self.law.theta0 + self.noise.phase(self.law.params.omega, t) / self.law.params.k1
    }

    /// m(0) = x0 (D(phi(0)) = 0: the vehicle starts at x0), nu(0) = J(x0).
    fn initial_state(&self, start: &Vec2, setting: &Setting) -> State<3> {
        State::<3>::new(start[0], start[1], setting.signal_measured(0.0, start))
    }

    fn state_names(&self) -> Vec<&'static str> {
        vec!["m_x", "m_y", "nu"]
    }
}

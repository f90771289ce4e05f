//! Point-mass hybrid extremum seeking H_pm (docs/model.md §6.1, (6.1), (6.2)).

mod lockstep;

#[cfg(target_arch = "x86_64")]
pub(crate) use lockstep::Cached;
pub(crate) use lockstep::LaneParams;

use crate::controller::LaneCache;
use crate::geometry::{State, Vec2};
use crate::{Dither, FlowLaw, Held, HybridController, Logic, PhaseNoise, Setting};
use hybrid_core::param::{positive, ParamError};
use hybrid_core::Integrator;

/// Gains of the point-mass law (Table A.1 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct PointMassParams {
    /// Dither frequency w (rad/s).
    pub omega: f64,
    /// Filter rate wbar (1/s).
    pub omega_bar: f64,
    /// Dither amplitude a (m).
    pub a: f64,
    /// Descent gain k.
    pub k: f64,
}

impl Default for PointMassParams {
    fn default() -> Self {
        Self {
            omega: 1000.0,
            omega_bar: 1.0,
            a: 0.01,
            k: 0.002,
        }
    }
}

impl PointMassParams {
    /// Every gain finite and > 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("omega", self.omega)?;
        positive("omega_bar", self.omega_bar)?;
        positive("a", self.a)?;
        positive("k", self.k)
    }
}

/// The point-mass hybrid ESC law. Continuous state (x1, x2, xi1, xi2): the (dithered) position
/// and the gradient filter.
///
/// - dx/dt  = a w (cos wt, -sin wt) - k xi - epsilon s(x)
/// - dxi/dt = -wbar (xi - (2/a) (sin wt, cos wt) J_q(x))
///
/// Descent on J_q (the thesis prints "+ k x"; docs/model.md §8, item 1).
#[derive(Debug, Clone, PartialEq)]
pub struct PointMassEsc {
    params: PointMassParams,
    dither: Dither,
}

impl PointMassEsc {
    /// The law with gains `params`, its dither tabulated for `integrator` where the RK4 stages
    /// fall on a fixed grid of the dither period ([`Dither::for_integrator`]).
    pub fn new(params: PointMassParams, integrator: &Integrator) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params,
            dither: Dither::for_integrator(params.omega, integrator),
        })
    }

    /// The law with the stochastic dither w t + `noise` (docs/model.md §6.6).
    pub fn with_phase_noise(self, noise: PhaseNoise) -> StochasticPointMassEsc {
        StochasticPointMassEsc { law: self, noise }
    }

    /// The gains.
    pub fn params(&self) -> &PointMassParams {
        &self.params
    }
}

impl PointMassEsc {
    /// The commanded velocity a w (cos wt, -sin wt) - k xi, saturated (docs/model.md (6.9)).
    #[inline]
    fn velocity(&self, (s, c): (f64, f64), x: &State<4>, setting: &Setting) -> Vec2 {
        let p = &self.params;
        let aw = p.a * p.omega;
        setting
            .limits
            .velocity(Vec2::new(aw * c - p.k * x[2], -aw * s - p.k * x[3]))
    }

    /// The vehicle at velocity `v` under the perturbation `e`, the filter driven by J_q.
    #[inline]
    fn rates(&self, (s, c): (f64, f64), x: &State<4>, v: Vec2, jq: f64, e: Vec2) -> State<4> {
        let p = &self.params;
        let g = 2.0 / p.a * jq;
        State::<4>::new(
            v[0] - e[0],
            v[1] - e[1],
            -p.omega_bar * (x[2] - g * s),
            -p.omega_bar * (x[3] - g * c),
        )
    }
}

impl FlowLaw<4> for PointMassEsc {
    /// The position is (x1, x2) of the state.
    const POSITION_IS_STATE: bool = true;

    #[inline]
    fn flow_map(&self, t: f64, x: &State<4>, logic: &Logic, setting: &Setting) -> State<4> {
        let sc = self.dither.sin_cos(t);
        let (jq, e) = setting.measure(t, &Vec2::new(x[0], x[1]), logic);
        self.rates(sc, x, self.velocity(sc, x, setting), jq, e)
    }

    fn command(&self, t: f64, x: &State<4>, _jq: f64, setting: &Setting) -> Vec2 {
        self.velocity(self.dither.sin_cos(t), x, setting)
    }

    /// Between samples: the held velocity, and the filter demodulating J_q as held
    /// (docs/model.md (6.10)).
    fn held_flow_map(
        &self,
        t: f64,
        x: &State<4>,
        logic: &Logic,
        held: &Held,
        setting: &Setting,
    ) -> State<4> {
        let (jq, e) = setting.held_measure(t, &Vec2::new(x[0], x[1]), logic, held);
        self.rates(self.dither.sin_cos(t), x, held.u, jq, e)
    }

    /// One RK4 step of K point-mass runs at once (docs/model.md §1.4), the state's components
    /// as columns across the lanes (structure of arrays) so that (6.1)-(6.2), J and the
    /// perturbation run in SIMD registers, in the scalar code's operations; one dither value
    /// for the lanes at lane 0's time, and a stored obstacle's barrier added lane by lane.
    /// Lanes the columns do not cover (sampled, saturated, another signal or entry point, an
    /// expression) make the batch step lane by lane.
    #[inline(always)]
    fn rk4_lanes<const K: usize>(
        cache: &mut LaneCache,
        c: &[&HybridController<Self>; K],
        t: &[f64; K],
        x: &[State<4>; K],
        d: &[&Logic; K],
        h: &[f64; K],
    ) -> [State<4>; K] {
        lockstep::rk4_lanes(cache, c, t, x, d, h)
    }

    /// The dithered position: the state's first two components.
    #[inline]
    fn position(&self, _t: f64, x: &State<4>) -> Vec2 {
        Vec2::new(x[0], x[1])
    }

    /// x(0) = x0 + a (0, 1) (the dither's value at t = 0), xi(0) = 0.
    fn initial_state(&self, start: &Vec2, _setting: &Setting) -> State<4> {
        State::<4>::new(start[0], start[1] + self.params.a, 0.0, 0.0)
    }

    fn state_names(&self) -> Vec<&'static str> {
        vec!["x", "y", "xi_x", "xi_y"]
    }
}

/// The point-mass law with a stochastic dither (docs/model.md §6.6, (6.13)): the state holds the
/// mean position m, the vehicle is at m + a (sin phi, cos phi), and m moves by the descent alone,
/// so that no derivative of the Brownian phase enters. Its own type, so that the sinusoidal law's
/// hot loop has no branch for it.
#[derive(Debug, Clone, PartialEq)]
pub struct StochasticPointMassEsc {
    law: PointMassEsc,
    noise: PhaseNoise,
}

impl StochasticPointMassEsc {
    /// (sin phi(t), cos phi(t)).
    fn dither(&self, t: f64) -> (f64, f64) {
        self.noise.sin_cos(self.law.params.omega, t)
    }
}

impl FlowLaw<4> for StochasticPointMassEsc {
    #[inline]
    fn flow_map(&self, t: f64, x: &State<4>, logic: &Logic, setting: &Setting) -> State<4> {
        let p = &self.law.params;
        let sc = self.dither(t);
        let pos = Vec2::new(x[0] + p.a * sc.0, x[1] + p.a * sc.1);
        let (jq, e) = setting.measure(t, &pos, logic);
        let v = Vec2::new(-p.k * x[2], -p.k * x[3]);
        self.law.rates(sc, x, v, jq, e)
    }

    /// m + a (sin phi(t), cos phi(t)).
    #[inline]
    fn position(&self, t: f64, x: &State<4>) -> Vec2 {
        let (s, c) = self.dither(t);
        let a = self.law.params.a;
        Vec2::new(x[0] + a * s, x[1] + a * c)
    }

    /// m(0) = x0, so that the vehicle starts at x0 + a (0, 1), as with the sinusoid.
    fn initial_state(&self, start: &Vec2, _setting: &Setting) -> State<4> {
        State::<4>::new(start[0], start[1], 0.0, 0.0)
    }

    fn state_names(&self) -> Vec<&'static str> {
        vec!["m_x", "m_y", "xi_x", "xi_y"]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_gains_are_typed_errors() {
        let rk4 = Integrator::Rk4 { h: 1e-4 };
        assert!(PointMassEsc::new(PointMassParams::default(), &rk4).is_ok());
        let p = PointMassParams {
            k: -1.0,
            ..Default::default()
        };
        let e = PointMassEsc::new(p, &rk4).unwrap_err();
        assert_eq!(e.field, "k");
        assert!(e.reason.contains("> 0"), "{e}");
    }
}

//! Point-mass hybrid extremum seeking H_pm (docs/model.md §6.1, (6.1), (6.2)).

mod kernel;
mod stochastic;

use kernel::Flow;
pub use stochastic::StochasticPointMassEsc;

use crate::geometry::{State, Vec2};
use crate::{Dither, FlowLaw, Held, Logic, PhaseNoise, Setting};
use hybrid_core::param::{positive, ParamError};
use hybrid_core::{Integrator, Real};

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

/// The gains of (6.1)-(6.2) on the lanes of `R`, as the law combines them: a w, -a w, 2 / a,
/// -wbar and k. The one copy of the law's rates, for the scalar flow map and the kernel alike.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Gains<R> {
    aw: R,
    neg_aw: R,
    two_over_a: R,
    neg_wbar: R,
    k: R,
}

impl<R: Real> Gains<R> {
    /// Lane i's gains from `p(i)`.
    #[inline(always)]
    pub(crate) fn lanes<'p>(p: impl Fn(usize) -> &'p PointMassParams) -> Self {
        let aw = |i: usize| p(i).a * p(i).omega;
        Self {
            aw: R::from_fn(aw),
            neg_aw: R::from_fn(|i| -aw(i)),
            two_over_a: R::from_fn(|i| 2.0 / p(i).a),
            neg_wbar: R::from_fn(|i| -p(i).omega_bar),
            k: R::from_fn(|i| p(i).k),
        }
    }

    /// The commanded velocity a w (cos wt, -sin wt) - k xi before saturation (6.1), at the
    /// dither (s, c) = (sin wt, cos wt).
    #[inline(always)]
    pub(crate) fn velocity(&self, (s, c): (R, R), xi: [R; 2]) -> [R; 2] {
        [
            self.aw * c - self.k * xi[0],
            self.neg_aw * s - self.k * xi[1],
        ]
    }

    /// The rates (6.1)-(6.2): the vehicle at velocity `v` under the perturbation `e`, the
    /// filter driven by J_q = `jq`.
    #[inline(always)]
    pub(crate) fn rates(&self, (s, c): (R, R), xi: [R; 2], v: [R; 2], jq: R, e: [R; 2]) -> [R; 4] {
        let g = self.two_over_a * jq;
        [
            v[0] - e[0],
            v[1] - e[1],
            self.neg_wbar * (xi[0] - g * s),
            self.neg_wbar * (xi[1] - g * c),
        ]
    }
}

impl PointMassEsc {
    /// The gains as [`Gains`] of one f64.
    #[inline(always)]
    fn gains(&self) -> Gains<f64> {
        Gains::lanes(|_| &self.params)
    }

    /// The commanded velocity, saturated (docs/model.md (6.9)).
    #[inline]
    fn velocity(&self, sc: (f64, f64), x: &State<4>, setting: &Setting) -> Vec2 {
        let [v0, v1] = self.gains().velocity(sc, [x[2], x[3]]);
        setting.limits.velocity(Vec2::new(v0, v1))
    }

    /// The vehicle at velocity `v` under the perturbation `e`, the filter driven by J_q.
    #[inline]
    fn rates(&self, sc: (f64, f64), x: &State<4>, v: Vec2, jq: f64, e: Vec2) -> State<4> {
        let r = self
            .gains()
            .rates(sc, [x[2], x[3]], [v[0], v[1]], jq, [e[0], e[1]]);
        State::<4>::from(r)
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

    // The law's own kernel: its `kernel::Flow` as columns.
    crate::controller::columns_kernel!(Flow, 4, 2);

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

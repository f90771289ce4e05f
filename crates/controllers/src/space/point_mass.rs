//! The point mass in space with the hybrid ESC law (docs/model.md §10.3, (10.4)-(10.6)), and its
//! controller's flow kernel.

use super::controller::measured;
use super::kernel::Flow3;
use super::{Setting3, SpaceController, SpaceLaw, Vec3};
use crate::columns::{Columns, LawKernel};
use crate::geometry::State;
use crate::point_mass::Gains;
use crate::{Dither, Logic, PointMassParams};
use hybrid_core::param::{non_negative, ParamError};
use hybrid_core::{Integrator, LaneFlow, Real};

/// Gains of the point-mass law in space: the plane's (Table A.1 by default) and the vertical
/// dither's amplitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointMass3Params {
    /// The gains of the horizontal channels, as in the plane (§6.1).
    pub plane: PointMassParams,
    /// Amplitude a_z >= 0 (m) of the vertical dither a_z sin(2 w t / 3) (10.4). 0 leaves the
    /// vertical channel off: x3 and xi3 stay where they start, and the law is the plane's.
    pub a_z: f64,
}

impl Default for PointMass3Params {
    /// The plane's gains, and a_z = a.
    fn default() -> Self {
        let plane = PointMassParams::default();
        Self {
            plane,
            a_z: plane.a,
        }
    }
}

impl PointMass3Params {
    /// The plane's gains valid, and a_z finite and >= 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.plane.validate()?;
        non_negative("a_z", self.a_z)
    }
}

/// The vertical dither's frequency w_z = 2 w / 3 (10.4): neither w, which would put the x3
/// gradient on the x1 channel, nor w / 2, whose second-order terms would bias the x2 channel
/// (docs/model.md §10.3).
#[inline(always)]
fn vertical_omega(omega: f64) -> f64 {
    omega * (2.0 / 3.0)
}

/// The vertical channel of (10.4)-(10.5) on the lanes of `R`: the dither's gains a_z w_z,
/// 2 / a_z, and the plane's -wbar and k.
#[derive(Debug, Clone, Copy)]
pub(super) struct Vertical<R> {
    aw: R,
    two_over_a: R,
    neg_wbar: R,
    k: R,
}

impl<R: Real> Vertical<R> {
    /// Lane i's vertical gains from `p(i)` (a_z > 0 on every lane).
    #[inline(always)]
    pub(super) fn lanes<'p>(p: impl Fn(usize) -> &'p PointMass3Params) -> Self {
        Self {
            aw: R::from_fn(|i| p(i).a_z * vertical_omega(p(i).plane.omega)),
            two_over_a: R::from_fn(|i| 2.0 / p(i).a_z),
            neg_wbar: R::from_fn(|i| -p(i).plane.omega_bar),
            k: R::from_fn(|i| p(i).plane.k),
        }
    }

    /// (dx3/dt, dxi3/dt) at the vertical dither (s, c) = (sin w_z t, cos w_z t) (10.4), (10.5).
    #[inline(always)]
    pub(super) fn rates(&self, (s, c): (R, R), xi: R, jq: R) -> [R; 2] {
        let g = self.two_over_a * jq;
        [self.aw * c - self.k * xi, self.neg_wbar * (xi - g * s)]
    }
}

/// The point-mass hybrid ESC law in space. Continuous state (x1, x2, x3, xi1, xi2, xi3): the
/// dithered position and the gradient filter.
///
/// - (dx1, dx2, dxi1, dxi2)/dt: the plane's law (6.1)-(6.2) on J_q of the position in space;
/// - dx3/dt  = a_z w_z cos(w_z t) - k xi3 - e3, with w_z = 2 w / 3;
/// - dxi3/dt = -wbar (xi3 - (2 / a_z) sin(w_z t) J_q(x)).
#[derive(Debug, Clone)]
pub struct PointMass3Esc {
    params: PointMass3Params,
    pub(super) dither: Dither,
    /// The horizontal channels' gains, as the plane's law combines them.
    gains: Gains<f64>,
    /// The vertical dither at w_z and its channel's gains, None where a_z = 0.
    pub(super) vertical: Option<(Dither, Vertical<f64>)>,
}

impl PointMass3Esc {
    /// The law with gains `params`, its dithers tabulated for `integrator`.
    pub fn new(params: PointMass3Params, integrator: &Integrator) -> Result<Self, ParamError> {
        params.validate()?;
        let omega = params.plane.omega;
        let vertical = (params.a_z > 0.0).then(|| {
            let dither = Dither::for_integrator(vertical_omega(omega), integrator);
            (dither, Vertical::lanes(|_| &params))
        });
        Ok(Self {
            params,
            dither: Dither::for_integrator(omega, integrator),
            gains: Gains::lanes(|_| &params.plane),
            vertical,
        })
    }

    /// The gains.
    pub fn params(&self) -> &PointMass3Params {
        &self.params
    }
}

impl SpaceLaw<6> for PointMass3Esc {
    /// x(0) = x0 + (0, a, 0) (the dithers' values at t = 0), xi(0) = 0.
    fn initial_state(&self, start: &Vec3, _setting: &Setting3) -> State<6> {
        State::<6>::from([
            start[0],
            start[1] + self.params.plane.a,
            start[2],
            0.0,
            0.0,
            0.0,
        ])
    }

    /// The flow map (10.4)-(10.5).
    #[inline]
    fn flow_map(&self, t: f64, x: &State<6>, d: &Logic, setting: &Setting3) -> State<6> {
        let (jq, e) = measured(setting, t, x, d);
        let (sc, g) = (self.dither.sin_cos(t), &self.gains);
        let xi = [x[3], x[4]];
        let [d1, d2, f1, f2] = g.rates(sc, xi, g.velocity(sc, xi), jq, [e[0], e[1]]);
        let [d3, f3] = match &self.vertical {
            Some((dither, v)) => v.rates(dither.sin_cos(t), x[5], jq),
            None => [0.0, 0.0],
        };
        State::<6>::from([d1, d2, d3 - e[2], f1, f2, f3])
    }

    fn state_names(&self) -> [&'static str; 6] {
        ["x", "y", "z", "xi_x", "xi_y", "xi_z"]
    }
}

/// The kernel (docs/model.md §1.4): the columns of [`Flow3`] where every lane's vertical channel
/// is on, the lanes one by one otherwise.
impl LaneFlow<6> for SpaceController {
    type Kernel<'a, R: Real> = LawKernel<'a, Columns<R, Flow3<'a, R>, 6, 4>, 6, SpaceController>;

    #[inline]
    fn kernel<'a, R: Real>(sys: &[&'a Self], d: &[&'a Logic]) -> Self::Kernel<'a, R> {
        LawKernel::new(Flow3::gather(sys, d).map(Columns::new), sys, d)
    }
}

//! The point mass in space with the hybrid ESC law (docs/model.md §10.3, (10.4)-(10.6)), and the
//! controller that joins it to [`Setting3`] into a hybrid system.

use super::kernel::Flow3;
use super::{Setting3, Vec3};
use crate::columns::{Columns, LawKernel};
use crate::geometry::State;
use crate::point_mass::Gains;
use crate::{Dither, JumpKind, Logic, Mode, PointMassParams};
use hybrid_core::param::{non_negative, ParamError};
use hybrid_core::{HybridSystem, Integrator, LaneFlow, QuietRegion, Real, Sets};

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

    /// The flow map (10.4)-(10.5) with J_q = `jq` and the perturbation's velocity `e`.
    #[inline]
    fn rates(&self, t: f64, x: &State<6>, jq: f64, e: &Vec3) -> State<6> {
        let (sc, g) = (self.dither.sin_cos(t), &self.gains);
        let xi = [x[3], x[4]];
        let [d1, d2, f1, f2] = g.rates(sc, xi, g.velocity(sc, xi), jq, [e[0], e[1]]);
        let [d3, f3] = match &self.vertical {
            Some((dither, v)) => v.rates(dither.sin_cos(t), x[5], jq),
            None => [0.0, 0.0],
        };
        State::<6>::from([d1, d2, d3 - e[2], f1, f2, f3])
    }

    /// x(0) = x0 + (0, a, 0) (the dithers' values at t = 0), xi(0) = 0.
    fn initial_state(&self, start: &Vec3) -> State<6> {
        State::<6>::from([
            start[0],
            start[1] + self.params.plane.a,
            start[2],
            0.0,
            0.0,
            0.0,
        ])
    }
}

/// The point mass in space joined to the shared hybrid logic (§10.3): a [`HybridSystem`] over
/// (x1, x2, x3, xi1, xi2, xi3) whose discrete state is the plane's [`Logic`].
#[derive(Debug, Clone)]
pub struct SpaceController {
    /// The flow law.
    pub law: PointMass3Esc,
    /// The shared setting.
    pub setting: Setting3,
    /// Start position x0.
    pub start: Vec3,
    /// Initial mode q(0).
    pub q0: Mode,
}

impl SpaceController {
    /// The controller of `law` in `setting` from `start`, checked: the setting's parameters
    /// and the start and source against the spheres.
    pub fn new(
        law: PointMass3Esc,
        setting: Setting3,
        start: Vec3,
        q0: Mode,
    ) -> Result<Self, ParamError> {
        setting.validate()?;
        setting.validate_start(&start)?;
        Ok(Self {
            law,
            setting,
            start,
            q0,
        })
    }

    /// The initial state (x(0), logic(0)).
    pub fn initial(&self) -> (State<6>, Logic) {
        let s = &self.setting;
        let x0 = self.law.initial_state(&self.start);
        let logic = Logic::initial_at(0.0, self.q0, &s.sensor, &self.start, &s.obstacles);
        (x0, logic)
    }

    /// The vehicle's position: the state's first three components.
    #[inline]
    pub fn position(x: &State<6>) -> Vec3 {
        Vec3::new(x[0], x[1], x[2])
    }
}

impl HybridSystem<6> for SpaceController {
    type Discrete = Logic;
    type Event = JumpKind;

    #[inline]
    fn flow_map(&self, t: f64, x: &State<6>, d: &Logic) -> State<6> {
        let pos = Self::position(x);
        let jq = self.setting.localization(&pos, d.q, d);
        self.law
            .rates(t, x, jq, &self.setting.perturbation.velocity(&pos))
    }

    #[inline]
    fn sets(&self, t: f64, x: &State<6>, d: &Logic) -> Sets {
        self.setting.sets(t, &Self::position(x), d)
    }

    /// The sets and, while nothing is stored and no sphere is in range, the ball of positions
    /// in which that stays so ([`Setting3::quiet_radius`]).
    #[inline(always)]
    fn sets_with_region(&self, t: f64, x: &State<6>, d: &Logic) -> (Sets, Option<QuietRegion<6>>) {
        let sets = self.sets(t, x, d);
        if sets != Sets::FLOW {
            return (sets, None);
        }
        let region = self.setting.quiet_radius(&Self::position(x), d);
        let region = region.map(|r| QuietRegion {
            center: *x,
            weights: State::<6>::from_fn(|i, _| if i < 3 { 1.0 } else { 0.0 }),
            radius_sq: r * r,
            sets,
        });
        (sets, region)
    }

    fn jump_map(&self, t: f64, x: &State<6>, d: &Logic) -> (State<6>, Logic, JumpKind) {
        let pos = Self::position(x);
        // Called only on D, so a kind exists; D2 is the last resort of the priority order.
        let kind = self.setting.jump_kind(t, &pos, d).unwrap_or(JumpKind::D2);
        (*x, self.setting.jump(t, kind, &pos, d), kind)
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

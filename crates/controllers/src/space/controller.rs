//! The controller in space (docs/model.md §10): a flow law joined to [`Setting3`] into a hybrid
//! system, written once for every law of six states whose first three are the position.

use super::point_mass::PointMass3Esc;
use super::{Setting3, Vec3};
use crate::geometry::State;
use crate::{JumpKind, Logic, Mode};
use hybrid_core::param::ParamError;
use hybrid_core::{HybridSystem, QuietRegion, Sets};

/// A flow law in space: N continuous states, the first three the vehicle's position x, the
/// rest the law's own (docs/model.md §10.3, §10.7).
pub trait SpaceLaw<const N: usize> {
    /// The state at t = 0 of a run from `start` in `setting`.
    fn initial_state(&self, start: &Vec3, setting: &Setting3) -> State<N>;

    /// The flow map at (t, x, d) in `setting`. A dithered law reads J_q at the position and t
    /// (10.2) and the perturbation's velocity e (10.7) through [`measured`].
    fn flow_map(&self, t: f64, x: &State<N>, d: &Logic, setting: &Setting3) -> State<N>;

    /// The states' names for logs: "x", "y", "z", then the law's own ("heading" and "pitch"
    /// for an orientation).
    fn state_names(&self) -> [&'static str; N];

    /// The vehicle's heading (yaw) and pitch in radians, (0, 0) for a vehicle without an
    /// orientation.
    fn attitude(&self, _x: &State<N>) -> (f64, f64) {
        (0.0, 0.0)
    }
}

/// What a dithered law measures at (t, x, d): J_q at the position (10.2), with the stored
/// sphere where it is at t (§10.9), and the perturbation's velocity e there (10.7).
#[inline(always)]
pub fn measured<const N: usize>(
    setting: &Setting3,
    t: f64,
    x: &State<N>,
    d: &Logic,
) -> (f64, Vec3) {
    let pos = position(x);
    (
        setting.localization(t, &pos, d.q, d),
        setting.perturbation.velocity(&pos),
    )
}

/// The vehicle's position: the state's first three components.
#[inline(always)]
pub fn position<const N: usize>(x: &State<N>) -> Vec3 {
    Vec3::new(x[0], x[1], x[2])
}

/// The weights of a ball of positions as a ball of states: 1 on the first three components.
#[inline(always)]
pub(super) fn position_weights<const N: usize>() -> State<N> {
    State::<N>::from_fn(|i, _| if i < 3 { 1.0 } else { 0.0 })
}

/// A law in space joined to the shared hybrid logic (§10.3, §10.7): a [`HybridSystem`] over the
/// law's N states whose discrete state is the plane's [`Logic`]. The point mass by default.
#[derive(Debug, Clone)]
pub struct SpaceController<L = PointMass3Esc> {
    /// The flow law.
    pub law: L,
    /// The shared setting.
    pub setting: Setting3,
    /// Start position x0.
    pub start: Vec3,
    /// Initial mode q(0).
    pub q0: Mode,
}

impl<L> SpaceController<L> {
    /// The controller of `law` in `setting` from `start`, checked: the setting's parameters
    /// and the start and source against the spheres.
    pub fn new(law: L, setting: Setting3, start: Vec3, q0: Mode) -> Result<Self, ParamError> {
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
    pub fn initial<const N: usize>(&self) -> (State<N>, Logic)
    where
        L: SpaceLaw<N>,
    {
        let s = &self.setting;
        let x0 = self.law.initial_state(&self.start, s);
        let logic = Logic::initial_at(0.0, self.q0, &s.sensor, &self.start, &s.obstacles);
        (x0, logic)
    }

    /// The vehicle's position: the state's first three components.
    #[inline]
    pub fn position<const N: usize>(x: &State<N>) -> Vec3 {
        position(x)
    }
}

impl<const N: usize, L: SpaceLaw<N>> HybridSystem<N> for SpaceController<L> {
    type Discrete = Logic;
    type Event = JumpKind;

    #[inline]
    fn flow_map(&self, t: f64, x: &State<N>, d: &Logic) -> State<N> {
        self.law.flow_map(t, x, d, &self.setting)
    }

    #[inline]
    fn sets(&self, t: f64, x: &State<N>, d: &Logic) -> Sets {
        self.setting.sets(t, &position(x), d)
    }

    /// The sets and, while nothing is stored and no sphere is in range, the ball of positions
    /// in which that stays so ([`Setting3::quiet_radius`]).
    #[inline(always)]
    fn sets_with_region(&self, t: f64, x: &State<N>, d: &Logic) -> (Sets, Option<QuietRegion<N>>) {
        let sets = self.sets(t, x, d);
        if sets != Sets::FLOW {
            return (sets, None);
        }
        let region = self.setting.quiet_radius(&position(x), d);
        let region = region.map(|r| QuietRegion {
            center: *x,
            weights: position_weights(),
            radius_sq: r * r,
            sets,
        });
        (sets, region)
    }

    fn jump_map(&self, t: f64, x: &State<N>, d: &Logic) -> (State<N>, Logic, JumpKind) {
        let pos = position(x);
        // Called only on D, so a kind exists; D2 is the last resort of the priority order.
        let kind = self.setting.jump_kind(t, &pos, d).unwrap_or(JumpKind::D2);
        (*x, self.setting.jump(t, kind, &pos, d), kind)
    }
}

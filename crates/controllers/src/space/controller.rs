//! The controller in space (docs/model.md §10): a flow law joined to [`Setting3`] into a hybrid
//! system, written once for every law of six states whose first three are the position.

use super::point_mass::PointMass3Esc;
use super::{Setting3, Vec3};
use crate::geometry::State;
use crate::{JumpKind, Logic, Mode};
use hybrid_core::param::ParamError;
use hybrid_core::{HybridSystem, QuietRegion, Sets};

/// A flow law in space: six continuous states, the first three the vehicle's position x, the
/// rest the law's own (docs/model.md §10.3, §10.7). What it needs from the setting is J_q at the
/// position (10.2) and the perturbation's velocity e (10.7), both computed by the controller.
pub trait SpaceLaw {
    /// The state at t = 0 of a run from `start` in `setting`.
    fn initial_state(&self, start: &Vec3, setting: &Setting3) -> State<6>;

    /// The flow map at (t, x) with J_q(x) = `jq` and the perturbation's velocity `e`.
    fn flow_rates(&self, t: f64, x: &State<6>, jq: f64, e: &Vec3) -> State<6>;

    /// The states' names for logs: "x", "y", "z", then the law's own ("heading" and "pitch"
    /// for an orientation).
    fn state_names(&self) -> [&'static str; 6];
}

/// The vehicle's position: the state's first three components.
#[inline(always)]
pub(super) fn position(x: &State<6>) -> Vec3 {
    Vec3::new(x[0], x[1], x[2])
}

/// A law in space joined to the shared hybrid logic (§10.3, §10.7): a [`HybridSystem`] over the
/// law's six states whose discrete state is the plane's [`Logic`]. The point mass by default.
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

impl<L: SpaceLaw> SpaceController<L> {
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
    pub fn initial(&self) -> (State<6>, Logic) {
        let s = &self.setting;
        let x0 = self.law.initial_state(&self.start, s);
        let logic = Logic::initial_at(0.0, self.q0, &s.sensor, &self.start, &s.obstacles);
        (x0, logic)
    }

    /// The vehicle's position: the state's first three components.
    #[inline]
    pub fn position(x: &State<6>) -> Vec3 {
        position(x)
    }
}

impl<L: SpaceLaw> HybridSystem<6> for SpaceController<L> {
    type Discrete = Logic;
    type Event = JumpKind;

    #[inline]
    fn flow_map(&self, t: f64, x: &State<6>, d: &Logic) -> State<6> {
        let pos = position(x);
        let jq = self.setting.localization(&pos, d.q, d);
        let e = self.setting.perturbation.velocity(&pos);
        self.law.flow_rates(t, x, jq, &e)
    }

    #[inline]
    fn sets(&self, t: f64, x: &State<6>, d: &Logic) -> Sets {
        self.setting.sets(t, &position(x), d)
    }

    /// The sets and, while nothing is stored and no sphere is in range, the ball of positions
    /// in which that stays so ([`Setting3::quiet_radius`]).
    #[inline(always)]
    fn sets_with_region(&self, t: f64, x: &State<6>, d: &Logic) -> (Sets, Option<QuietRegion<6>>) {
        let sets = self.sets(t, x, d);
        if sets != Sets::FLOW {
            return (sets, None);
        }
        let region = self.setting.quiet_radius(&position(x), d);
        let region = region.map(|r| QuietRegion {
            center: *x,
            weights: State::<6>::from_fn(|i, _| if i < 3 { 1.0 } else { 0.0 }),
            radius_sq: r * r,
            sets,
        });
        (sets, region)
    }

    fn jump_map(&self, t: f64, x: &State<6>, d: &Logic) -> (State<6>, Logic, JumpKind) {
        let pos = position(x);
        // Called only on D, so a kind exists; D2 is the last resort of the priority order.
        let kind = self.setting.jump_kind(t, &pos, d).unwrap_or(JumpKind::D2);
        (*x, self.setting.jump(t, kind, &pos, d), kind)
    }
}

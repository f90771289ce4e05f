//! The hybrid controller (docs/model.md §1, §6): a controller-specific flow map ([`FlowLaw`])
//! joined to the shared setting and its jump logic ([`crate::logic`]) into a
//! [`hybrid_core::HybridSystem`], with its flow kernel for single runs and lockstep lanes (§1.4).

use crate::geometry::{State, Vec2};
use crate::{Held, JumpKind, Logic, Mode, Setting, Work};
use hybrid_core::param::ParamError;
use hybrid_core::{FlowKernel, HybridSystem, LaneFlow, QuietRegion, Real, Sets, SimConfig};

/// The controller-specific part: a flow map over a continuous state in R^N that contains the
/// vehicle's position.
pub trait FlowLaw<const N: usize> {
    /// The flow map of the continuous state, with the logic state held constant.
    fn flow_map(&self, t: f64, x: &State<N>, logic: &Logic, setting: &Setting) -> State<N>;
    /// The vehicle's position at time t (where J is measured): part of the state, or with a
    /// stochastic dither the state's mean position plus the dither (docs/model.md §6.6).
    fn position(&self, t: f64, x: &State<N>) -> Vec2;
    /// Whether [`FlowLaw::position`] is the state's first two components at every t, so that
    /// a region of positions is a region of states (the sets' quiet region, docs/model.md
    /// (1.2)).
    const POSITION_IS_STATE: bool = false;
    /// The vehicle's heading in radians at time t (0 for vehicles without one).
    fn heading(&self, _t: f64, _x: &State<N>) -> f64 {
        0.0
    }
    /// The initial continuous state for a vehicle starting at `start`.
    fn initial_state(&self, start: &Vec2, setting: &Setting) -> State<N>;
    /// Names of the components of the continuous state, for logs (called once per run).
    fn state_names(&self) -> Vec<&'static str>;
    /// Sampled-data control (docs/model.md §6.5): the command the vehicle holds until the next
    /// sample, from the state and J_q at the sample (the point mass's velocity; the unicycle's
    /// forward speed in the first component). The default, zero, is for laws that refuse
    /// sampled data when they are built (DES).
    fn command(&self, _t: f64, _x: &State<N>, _jq: f64, _setting: &Setting) -> Vec2 {
        Vec2::zeros()
    }
    /// The flow map between samples: the vehicle under the held command, the controller's
    /// states driven by J_q as held. The default is the continuous flow map.
    fn held_flow_map(
        &self,
        t: f64,
        x: &State<N>,
        logic: &Logic,
        _held: &Held,
        setting: &Setting,
    ) -> State<N> {
        self.flow_map(t, x, logic, setting)
    }
    /// The law's flow kernel (docs/model.md §1.4): the RK4 step of `R::LANES` controllers of
    /// this law, lane i `c[i]` with logic state `d[i]`, each lane
    /// `hybrid_core::rk4_step` of its controller to the last bit. A law without a kernel of its
    /// own gives [`hybrid_core::ByLane`] (`by_lane_kernel!`), its lanes one after the other.
    type Kernel<'a, R: Real>: FlowKernel<N, R>
    where
        Self: 'a;

    /// The kernel of the controllers `c` with logic states `d` (both `R::LANES` long).
    fn kernel<'a, R: Real>(
        c: &[&'a HybridController<Self>],
        d: &[&'a Logic],
    ) -> Self::Kernel<'a, R>
    where
        Self: Sized;
}

/// A flow law joined to the shared hybrid logic: a [`HybridSystem`] whose discrete state is
/// [`Logic`] and whose jump events are [`JumpKind`]s. The flow and jump sets are the same for
/// every controller; continuous states never change at a jump.
#[derive(Debug, Clone)]
pub struct HybridController<L> {
    /// The flow law.
    pub law: L,
    /// The shared setting.
    pub setting: Setting,
    /// Start position x0.
    pub start: Vec2,
    /// Initial mode q(0).
    pub q0: Mode,
}

impl<const N: usize, L: FlowLaw<N>> HybridSystem<N> for HybridController<L> {
    type Discrete = Logic;
    type Event = JumpKind;

    #[inline]
    fn flow_map(&self, t: f64, x: &State<N>, d: &Logic) -> State<N> {
        match &d.held {
            None => self.law.flow_map(t, x, d, &self.setting),
            Some(h) => self.law.held_flow_map(t, x, d, h, &self.setting),
        }
    }

    #[inline]
    fn sets(&self, t: f64, x: &State<N>, d: &Logic) -> Sets {
        self.setting.sets(t, &self.law.position(t, x), d)
    }

    /// The sets and, while nothing is stored and no obstacle is in range, the disc of positions
    /// in which that stays so (docs/model.md (1.2), [`Setting::quiet_radius`]).
    #[inline(always)]
    fn sets_with_region(&self, t: f64, x: &State<N>, d: &Logic) -> (Sets, Option<QuietRegion<N>>) {
        let sets = self.sets(t, x, d);
        if !L::POSITION_IS_STATE || sets != Sets::FLOW {
            return (sets, None);
        }
        let region = self.setting.quiet_radius(&Vec2::new(x[0], x[1]), d);
        let region = region.map(|r| QuietRegion {
            center: *x,
            weights: State::<N>::from_fn(|i, _| if i < 2 { 1.0 } else { 0.0 }),
            radius_sq: r * r,
            sets,
        });
        (sets, region)
    }

    fn jump_map(&self, t: f64, x: &State<N>, d: &Logic) -> (State<N>, Logic, JumpKind) {
        let pos = self.law.position(t, x);
        // Called only on D, so a kind exists; D2 is the last resort of the priority order.
        let kind = self.setting.jump_kind(t, &pos, d).unwrap_or(JumpKind::D2);
        let mut next = self.setting.jump(t, kind, &pos, d);
        self.hold_command(t, x, &mut next);
        (*x, next, kind)
    }
}

impl<const N: usize, L: FlowLaw<N>> LaneFlow<N> for HybridController<L> {
    type Kernel<'a, R: Real>
        = L::Kernel<'a, R>
    where
        Self: 'a;

    #[inline]
    fn kernel<'a, R: Real>(sys: &[&'a Self], d: &[&'a Logic]) -> Self::Kernel<'a, R> {
        L::kernel(sys, d)
    }
}

impl<L> HybridController<L> {
    /// The controller of `law` in `setting` from `start`, checked: the setting's parameters and
    /// the start and source against the obstacles (the law checked its own gains when it was
    /// built).
    pub fn new(law: L, setting: Setting, start: Vec2, q0: Mode) -> Result<Self, ParamError> {
        setting.validate()?;
        setting.validate_start(&start)?;
        Ok(Self {
            law,
            setting,
            start,
            q0,
        })
    }

    /// The work a run under `sim` plans: its integrator steps and its controller's samples.
    pub fn work(&self, sim: &SimConfig) -> Work {
        Work::plan(sim, self.setting.sampling.as_ref())
    }

    /// The initial state (x(0), logic(0)); with sampled-data control the first sample is taken
    /// at t = 0.
    pub fn initial<const N: usize>(&self) -> (State<N>, Logic)
    where
        L: FlowLaw<N>,
    {
        let s = &self.setting;
        let x0 = self.law.initial_state(&self.start, s);
        let mut logic = Logic::initial_at(0.0, self.q0, &s.sensor, &self.start, &s.obstacles);
        logic.held = s.sampling.map(|sm| s.sample(&sm, 0, &self.start));
        self.hold_command(0.0, &x0, &mut logic);
        (x0, logic)
    }

    /// With sampled-data control, the command the vehicle holds from the jump at t: the law's,
    /// from the state at t and J_q as the controller holds it (docs/model.md (6.10)).
    fn hold_command<const N: usize>(&self, t: f64, x: &State<N>, logic: &mut Logic)
    where
        L: FlowLaw<N>,
    {
        if let Some(mut h) = logic.held {
            let jq = self.setting.held_localization(&h, logic.q, logic);
            h.u = self.law.command(t, x, jq, &self.setting);
            logic.held = Some(h);
        }
    }
}

/// The [`FlowLaw`] kernel of a law without one of its own: [`hybrid_core::ByLane`], each lane's
/// RK4 step through the law's scalar flow map (`by_lane_kernel!(N)` inside the impl).
macro_rules! by_lane_kernel {
    ($n:expr) => {
        type Kernel<'a, R: hybrid_core::Real> =
            hybrid_core::ByLane<'a, $n, $crate::HybridController<Self>>;

        fn kernel<'a, R: hybrid_core::Real>(
            c: &[&'a $crate::HybridController<Self>],
            d: &[&'a $crate::Logic],
        ) -> Self::Kernel<'a, R> {
            hybrid_core::ByLane::new(c, d)
        }
    };
}
pub(crate) use by_lane_kernel;

/// The [`FlowLaw`] kernel of a law with a [`crate::columns::ColumnFlow`] `$flow` of `$n` states
/// and `$m` looked-up values (`columns_kernel!(Flow, N, M)` inside the impl): its columns where
/// `$flow::gather` covers every lane, otherwise its lanes one after the other.
macro_rules! columns_kernel {
    ($flow:ident, $n:expr, $m:expr) => {
        type Kernel<'a, R: hybrid_core::Real> = $crate::columns::LawKernel<
            'a,
            $crate::columns::Columns<R, $flow<'a, R>, $n, $m>,
            $n,
            $crate::HybridController<Self>,
        >;

        fn kernel<'a, R: hybrid_core::Real>(
            c: &[&'a $crate::HybridController<Self>],
            d: &[&'a $crate::Logic],
        ) -> Self::Kernel<'a, R> {
            let cols = $flow::gather(c, d).map($crate::columns::Columns::new);
            $crate::columns::LawKernel::new(cols, c, d)
        }
    };
}
pub(crate) use columns_kernel;

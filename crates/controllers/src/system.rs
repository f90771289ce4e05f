//! The hybrid controller: one shared jump logic (MODEL.md sections 3 to 5) joined to a
//! controller-specific flow map.

use crate::logic::{sensing_jump, sensing_update};
use crate::{
    barrier, Barrier, Hysteresis, JumpKind, Logic, Obstacle, Outcome, OutcomeObserver,
    OutcomeParams, Perturbation, Sensor, Signal, Vec2,
};
use hybrid_core::{simulate, HybridSystem, Observer, SimConfig, Solution, State};

/// How the barrier enters the localization function.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Localization {
    /// J_q = J + B(d_q): the wedge distance of mode q, with hysteresis switching (the hybrid
    /// controllers, MODEL.md section 4).
    Hybrid,
    /// J_s = J + B(|x - r| - b): a radial barrier around the stored obstacle and no switching
    /// (the smooth baseline of MODEL.md section 6.4).
    Smooth,
}

/// Everything the controllers share: the environment and the parameters of sensing, barrier,
/// hysteresis and perturbation.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    /// The signal J and its source.
    pub signal: Signal,
    /// The obstacles (unknown to the controller except through the sensor).
    pub obstacles: Vec<Obstacle>,
    /// Sensor parameters.
    pub sensor: Sensor,
    /// Hysteresis of the mode switch.
    pub hysteresis: Hysteresis,
    /// Barrier and wedge distance.
    pub barrier: Barrier,
    /// Adversarial signal.
    pub perturbation: Perturbation,
    /// Hybrid (wedges and switching) or smooth (radial barrier, no switching).
    pub localization: Localization,
}

impl Setting {
    /// The localization function J_q(x) = J(x) + [p >= 1] B(d_q(x; r)) (MODEL.md section 4,
    /// [5.7]), measured at the vehicle's position x (moved by the perturbation when it enters the
    /// measurement).
    #[inline]
    pub fn localization(&self, x: &Vec2, q: u8, logic: &Logic) -> f64 {
        self.localization_at(&self.perturbation.measured_at(x), q, logic)
    }

    /// J_q at the point `m` itself, with no perturbation (used for recorded data).
    #[inline]
    pub fn localization_at(&self, m: &Vec2, q: u8, logic: &Logic) -> f64 {
        self.signal.value(m) + self.barrier_term(m, q, logic)
    }

    /// The barrier part [p >= 1] B(d_q(m; r)) of the localization function at `m`: the wedge of
    /// mode q (hybrid) or the radial barrier (smooth). The controller builds it itself from the
    /// stored obstacle, so it is known exactly.
    #[inline]
    pub fn barrier_term(&self, m: &Vec2, q: u8, logic: &Logic) -> f64 {
        match (logic.p, logic.r) {
            (1.., Some(i)) => {
                let o = &self.obstacles[i];
                match self.localization {
                    Localization::Hybrid => self.barrier.value(m, &o.center, q),
                    Localization::Smooth => barrier(o.clearance(m), self.barrier.rho),
                }
            }
            _ => 0.0,
        }
    }

    /// (J_q, J_{3-q}) at x, or None where no switching applies (nothing stored, or the smooth
    /// law).
    #[inline]
    fn both_modes(&self, x: &Vec2, logic: &Logic) -> Option<(f64, f64)> {
        if logic.p == 0 || logic.r.is_none() || self.localization == Localization::Smooth {
            return None;
        }
        Some((
            self.localization(x, logic.q, logic),
            self.localization(x, 3 - logic.q, logic),
        ))
    }

    /// D2 on (J_q, J_{3-q}): J_q >= (mu - lambda) J_{3-q}. Where J_{3-q} is infinite as well
    /// there is nothing to switch to, and no jump.
    #[inline]
    fn switch_due(&self, (jq, jo): (f64, f64)) -> bool {
        jo.is_finite() && jq >= (self.hysteresis.mu - self.hysteresis.lambda) * jo
    }

    /// Which part of D the state is in, in jump priority order D1b, D1a, D3, D2 (MODEL.md
    /// section 3), or None outside D.
    #[inline]
    pub fn jump_kind(&self, x: &Vec2, logic: &Logic) -> Option<JumpKind> {
        sensing_jump(x, logic, &self.sensor, &self.obstacles).or_else(|| {
            self.both_modes(x, logic)
                .filter(|&j| self.switch_due(j))
                .map(|_| JumpKind::D2)
        })
    }

    /// (in C, in D) at x. C: no sensing jump pending and, in mode q with an obstacle stored,
    /// J_q <= mu J_{3-q} (MODEL.md section 4; the sensing conditions of thesis [5.10]).
    #[inline]
    pub fn sets(&self, x: &Vec2, logic: &Logic) -> (bool, bool) {
        if sensing_jump(x, logic, &self.sensor, &self.obstacles).is_some() {
            return (false, true);
        }
        match self.both_modes(x, logic) {
            None => (true, false),
            Some((jq, jo)) => (jq <= self.hysteresis.mu * jo, self.switch_due((jq, jo))),
        }
    }

    /// Membership in the flow set C.
    #[inline]
    pub fn in_flow_set(&self, x: &Vec2, logic: &Logic) -> bool {
        self.sets(x, logic).0
    }

    /// The jump map on the logic state for a jump of `kind` at x.
    pub fn jump(&self, kind: JumpKind, x: &Vec2, logic: &Logic) -> Logic {
        sensing_update(kind, x, logic, &self.sensor, &self.obstacles)
    }

    /// Smallest clearance from `x` to any obstacle's surface (infinity without obstacles).
    #[inline]
    pub fn clearance(&self, x: &Vec2) -> f64 {
        self.obstacles
            .iter()
            .map(|o| o.clearance(x))
            .fold(f64::INFINITY, f64::min)
    }
}

/// The controller-specific part: a flow map over a continuous state in R^N that contains the
/// vehicle's position.
pub trait FlowLaw<const N: usize> {
    /// The flow map of the continuous state, with the logic state held constant.
    fn flow_map(&self, t: f64, x: &State<N>, logic: &Logic, setting: &Setting) -> State<N>;
    /// The vehicle's position (where J is measured).
    fn position(&self, x: &State<N>) -> Vec2;
    /// The vehicle's heading in radians (0 for vehicles without one).
    fn heading(&self, _x: &State<N>) -> f64 {
        0.0
    }
    /// The initial continuous state for a vehicle starting at `start`.
    fn initial_state(&self, start: &Vec2, setting: &Setting) -> State<N>;
    /// Names of the components of the continuous state, for logs (called once per run).
    fn state_names(&self) -> Vec<&'static str>;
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
    pub q0: u8,
}

impl<const N: usize, L: FlowLaw<N>> HybridSystem<N> for HybridController<L> {
    type Discrete = Logic;
    type Event = JumpKind;

    #[inline]
    fn flow_map(&self, t: f64, x: &State<N>, d: &Logic) -> State<N> {
        self.law.flow_map(t, x, d, &self.setting)
    }

    #[inline]
    fn flow_set(&self, _t: f64, x: &State<N>, d: &Logic) -> bool {
        self.setting.in_flow_set(&self.law.position(x), d)
    }

    #[inline]
    fn jump_set(&self, _t: f64, x: &State<N>, d: &Logic) -> bool {
        self.setting.jump_kind(&self.law.position(x), d).is_some()
    }

    #[inline]
    fn sets(&self, _t: f64, x: &State<N>, d: &Logic) -> (bool, bool) {
        self.setting.sets(&self.law.position(x), d)
    }

    fn jump_map(&self, _t: f64, x: &State<N>, d: &Logic) -> (State<N>, Logic, JumpKind) {
        let pos = self.law.position(x);
        // Called only on D, so a kind exists; D2 is the last resort of the priority order.
        let kind = self.setting.jump_kind(&pos, d).unwrap_or(JumpKind::D2);
        (*x, self.setting.jump(kind, &pos, d), kind)
    }
}

impl<L> HybridController<L> {
    /// The initial state (x(0), logic(0)).
    pub fn initial<const N: usize>(&self) -> (State<N>, Logic)
    where
        L: FlowLaw<N>,
    {
        let s = &self.setting;
        (
            self.law.initial_state(&self.start, s),
            Logic::initial_at(self.q0, &s.sensor, &self.start, &s.obstacles),
        )
    }
}

/// Simulates `ctrl` under `sim`, streams the solution to `obs`, and returns the outcome of
/// MODEL.md section 7 with the solution's end.
pub fn run<const N: usize, L, O>(
    ctrl: &HybridController<L>,
    sim: &SimConfig,
    params: &OutcomeParams,
    obs: &mut O,
) -> (Outcome, Solution<N, Logic>)
where
    L: FlowLaw<N>,
    O: Observer<N, Logic, JumpKind>,
{
    let (x0, d0) = ctrl.initial::<N>();
    let mut outcome = OutcomeObserver::new(ctrl, sim.t_final, *params);
    let sol = simulate(ctrl, x0, d0, sim, &mut (&mut outcome, obs));
    (outcome.finish(&sol), sol)
}

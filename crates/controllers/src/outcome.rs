//! The outcome of a run (docs/model.md §7), computed by an observer that sees every
//! integration step.

use crate::geometry::{State, Vec2};
use crate::{FlowLaw, HybridController, JumpKind, Logic};
use hybrid_core::param::{positive, ParamError};
use hybrid_core::{Ball, Observer, Quiet, Sample, Solution, Termination};
use std::ops::ControlFlow;

/// Parameters of the outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct OutcomeParams {
    /// Converged means final_distance <= tolerance.
    pub tolerance: f64,
    /// The final position is the mean over the last `window` seconds.
    pub window: f64,
}

impl Default for OutcomeParams {
    fn default() -> Self {
        Self {
            tolerance: 0.05,
            window: 1.0,
        }
    }
}

impl OutcomeParams {
    /// tolerance > 0 and window > 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("tolerance", self.tolerance)?;
        positive("window", self.window)
    }
}

/// The status of a run (docs/model.md §7). A collision is the first terminal event: a run that
/// entered an obstacle is `Collided` whatever came after it (a non-finite state, the Zeno guard,
/// an error), unless it was cancelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum Status {
    /// Reached t_final within tolerance, no collision.
    Converged,
    /// Reached t_final outside the tolerance, no collision.
    NotConverged,
    /// Entered an obstacle at some integration step (whatever ended the run after that).
    Collided,
    /// A state became non-finite (or the flow map did, for the adaptive integrator).
    Diverged,
    /// Jumped without end at one instant.
    Zeno,
    /// Ended early for another reason (j_max, outside C and D, step size underflow, step
    /// limit, step collapse).
    Error,
    /// Stopped from outside (an interrupt) before t_final.
    Cancelled,
}

impl Status {
    /// The name used in outputs.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Converged => "converged",
            Status::NotConverged => "not_converged",
            Status::Collided => "collided",
            Status::Diverged => "diverged",
            Status::Zeno => "zeno",
            Status::Error => "error",
            Status::Cancelled => "cancelled",
        }
    }
}

/// Jumps by the part of D that fired.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct JumpCounts {
    /// New obstacle stored.
    pub d1a: u64,
    /// Sensor shrunk.
    pub d1b: u64,
    /// Mode switched.
    pub d2: u64,
    /// Obstacle forgotten.
    pub d3: u64,
}

impl JumpCounts {
    /// All jumps.
    pub fn total(&self) -> u64 {
        self.d1a + self.d1b + self.d2 + self.d3
    }

    pub(crate) fn add(&mut self, k: JumpKind) {
        match k {
            JumpKind::D1a => self.d1a += 1,
            JumpKind::D1b => self.d1b += 1,
            JumpKind::D2 => self.d2 += 1,
            JumpKind::D3 => self.d3 += 1,
            // The controller's clock, not its logic: not counted.
            JumpKind::Sample => {}
        }
    }
}

/// What a run reports besides its termination cause (docs/model.md §7).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Outcome {
    /// converged, not_converged, collided, diverged, zeno, error or cancelled.
    pub status: Status,
    /// Why the solution ended.
    pub termination: Termination,
    /// Distance from the source of the mean position over the last `window` seconds; for a
    /// source that moves, the mean over that window of the distance to where it is.
    pub final_distance: f64,
    /// final_distance <= tolerance at t_final.
    pub converged: bool,
    /// The vehicle entered an obstacle at some integration step, or a moving obstacle passed
    /// over it between two steps.
    pub collided: bool,
    /// Smallest distance to an obstacle's surface over all steps, and the deepest point of a
    /// moving obstacle's crossing between steps (negative: inside); null without obstacles.
    pub min_clearance: Option<f64>,
    /// Jumps by kind.
    pub jumps: JumpCounts,
    /// First time the vehicle was within tolerance of the source.
    pub first_arrival: Option<f64>,
    /// Ordinary time at the end.
    pub t_end: f64,
    /// Accepted integrator steps.
    pub steps: u64,
}

/// Computes the [`Outcome`] while the run streams past; O(1) memory.
pub struct OutcomeObserver<'a, L> {
    ctrl: &'a HybridController<L>,
    params: OutcomeParams,
    /// The tolerance squared, for the arrival test.
    tolerance_sq: f64,
    window_start: f64,
    target: Vec2,
    min_clearance: f64,
    jumps: JumpCounts,
    first_arrival: Option<f64>,
    last: Option<(f64, Vec2)>,
    weighted_sum: Vec2,
    weight: f64,
    /// The source moves: the distance is to where it is at each step, and the final distance
    /// the window's mean of it.
    source_moves: bool,
    /// The window's integral of the distance to a moving source.
    distance_sum: f64,
    /// Some obstacle moves: steps are also checked for crossings between them.
    moving: bool,
}

impl<'a, L> OutcomeObserver<'a, L> {
    /// An observer for a run of `ctrl` that should end at `t_final`.
    pub fn new(ctrl: &'a HybridController<L>, t_final: f64, params: OutcomeParams) -> Self {
        Self {
            ctrl,
            params,
            tolerance_sq: params.tolerance * params.tolerance,
            window_start: t_final - params.window,
            target: ctrl.setting.signal.target_at(0.0),
            min_clearance: f64::INFINITY,
            jumps: JumpCounts::default(),
            first_arrival: None,
            last: None,
            weighted_sum: Vec2::zeros(),
            weight: 0.0,
            source_moves: ctrl.setting.signal.moves(),
            distance_sum: 0.0,
            moving: ctrl.setting.obstacles_move(),
        }
    }

    /// A moving obstacle can pass over the vehicle between two steps, at neither of which the
    /// vehicle is inside it (docs/model.md §7): where the clearance at the step's end, less how
    /// far the vehicle and the obstacle moved, could fall below the minimum and below 0, the
    /// step is checked along its relative path ([`crate::Obstacle::swept_clearance`]), and a
    /// crossing counts with its deepest point.
    #[inline(never)]
    fn between_steps(&mut self, t: f64, pos: Vec2) {
        let Some((t0, p0)) = self.last else { return };
        if t <= t0 {
            return;
        }
        let moved = (pos - p0).norm();
        for o in self.ctrl.setting.obstacles.iter().filter(|o| o.moves()) {
            let floor = self.min_clearance.min(0.0);
            let near = o.radius + moved + o.motion.speed() * (t - t0) + floor;
            if near <= 0.0 || (pos - o.position(t)).norm_squared() >= near * near {
                continue;
            }
            let cl = o.swept_clearance(t0, &p0, t, &pos);
            if cl < floor {
                self.min_clearance = cl;
            }
        }
    }

    /// The disc of positions around the last point seen in which no step can lower the
    /// clearance to a (static) obstacle or arrive: 0.999 of the least margin, less 1e-9 m (far
    /// more than the rounding of either test), as a ball of the states whose first two
    /// components are the position. None where no margin is left.
    ///
    /// A moving source, not yet reached, is at least `d` = its distance less the tolerance
    /// away; the disc then has at most half of `d` for radius, and the steps go unseen only
    /// until the source can have moved the other half (the second number: the end of that
    /// time, infinite for a source that stands).
    #[inline(never)]
    fn keep_within<const N: usize>(&self) -> Option<(Ball<N>, f64)> {
        let (t, pos) = self.last?;
        let mut gap = f64::INFINITY;
        for o in &self.ctrl.setting.obstacles {
            gap = gap.min((pos - o.center).norm() - o.radius - self.min_clearance);
        }
        let signal = &self.ctrl.setting.signal;
        let mut until = f64::INFINITY;
        match (self.first_arrival, self.source_moves) {
            (Some(_), _) => {}
            (None, false) => gap = gap.min((pos - self.target).norm() - self.params.tolerance),
            (None, true) => {
                let d = (pos - signal.target_at(t)).norm() - self.params.tolerance;
                gap = gap.min(0.5 * d);
                until = t + 0.5 * d / signal.motion.speed();
            }
        }
        let r = 0.999 * gap - 1e-9;
        let ball = Ball {
            center: State::<N>::from_fn(|i, _| if i < 2 { pos[i] } else { 0.0 }),
            weights: State::<N>::from_fn(|i, _| if i < 2 { 1.0 } else { 0.0 }),
            radius_sq: r * r,
        };
        (r > 0.0 && until > t).then_some((ball, until))
    }

    #[inline]
    fn visit(&mut self, t: f64, pos: Vec2) {
        // Clearance to each obstacle, with the square root taken only for an obstacle that can
        // lower the minimum.
        for o in &self.ctrl.setting.obstacles {
            let d2 = (pos - o.position(t)).norm_squared();
            let bound = self.min_clearance + o.radius;
            if bound <= 0.0 || d2 < bound * bound {
                let cl = d2.sqrt() - o.radius;
                if cl < self.min_clearance {
                    self.min_clearance = cl;
                }
            }
        }
        if self.moving {
            self.between_steps(t, pos);
        }
        if self.source_moves {
            return self.visit_moving_source(t, pos);
        }
        if self.first_arrival.is_none() && (pos - self.target).norm_squared() <= self.tolerance_sq {
            self.first_arrival = Some(t);
        }
        if let Some((t_prev, p_prev)) = self.last {
            if t > self.window_start && t > t_prev {
                let from = t_prev.max(self.window_start);
                let w = t - from;
                self.weighted_sum += (p_prev + pos) * (0.5 * w);
                self.weight += w;
            }
        }
        self.last = Some((t, pos));
    }

    /// The arrival and the window's mean distance for a source that moves (docs/model.md §7):
    /// the distance at each step is to the source x*(t) where it is then, and the final
    /// distance is the mean of |x(t) - x*(t)| over the window (trapezoids), the tracking error.
    #[inline(never)]
    fn visit_moving_source(&mut self, t: f64, pos: Vec2) {
        let signal = &self.ctrl.setting.signal;
        let distance = |t: f64, p: &Vec2| (p - signal.target_at(t)).norm();
        let d = distance(t, &pos);
        if self.first_arrival.is_none() && d <= self.params.tolerance {
            self.first_arrival = Some(t);
        }
        if let Some((t_prev, p_prev)) = self.last {
            if t > self.window_start && t > t_prev {
                let from = t_prev.max(self.window_start);
                let w = t - from;
                self.distance_sum += (distance(t_prev, &p_prev) + d) * (0.5 * w);
                self.weight += w;
            }
        }
        self.last = Some((t, pos));
    }

    /// The outcome, given how the solution ended.
    pub fn finish<const N: usize>(&self, sol: &Solution<N, Logic>) -> Outcome
    where
        L: FlowLaw<N>,
    {
        let last_pos = self.ctrl.law.position(sol.time.t, &sol.x);
        let mean = if self.weight > 0.0 && sol.termination == Termination::TFinal {
            self.weighted_sum / self.weight
        } else {
            last_pos
        };
        let final_distance = match self.source_moves {
            true if self.weight > 0.0 && sol.termination == Termination::TFinal => {
                self.distance_sum / self.weight
            }
            true => (last_pos - self.ctrl.setting.signal.target_at(sol.time.t)).norm(),
            false => (mean - self.target).norm(),
        };
        Outcome::judge(
            sol,
            final_distance,
            self.min_clearance,
            self.jumps,
            self.first_arrival,
            self.params.tolerance,
        )
    }
}

impl Outcome {
    /// The outcome of the solution `sol` from what an observer measured of it: the final
    /// distance, the least clearance (infinite without obstacles), the jumps and the first
    /// arrival within `tolerance` (docs/model.md §7; the same rule in the plane and in space).
    pub(crate) fn judge<const N: usize>(
        sol: &Solution<N, Logic>,
        final_distance: f64,
        min_clearance: f64,
        jumps: JumpCounts,
        first_arrival: Option<f64>,
        tolerance: f64,
    ) -> Outcome {
        let collided = min_clearance < 0.0;
        let converged = sol.termination == Termination::TFinal
            && final_distance.is_finite()
            && final_distance <= tolerance;
        // The collision came first: whatever ended the run after it (docs/model.md §7).
        let status = match sol.termination {
            Termination::Cancelled => Status::Cancelled,
            _ if collided => Status::Collided,
            Termination::NonFinite => Status::Diverged,
            Termination::Zeno => Status::Zeno,
            Termination::TFinal if converged => Status::Converged,
            Termination::TFinal => Status::NotConverged,
            Termination::JMax
            | Termination::OutsideSets
            | Termination::StepSizeUnderflow
            | Termination::StepLimit
            | Termination::StepCollapse => Status::Error,
        };
        Outcome {
            status,
            termination: sol.termination,
            final_distance,
            converged: converged && !collided,
            collided,
            min_clearance: min_clearance.is_finite().then_some(min_clearance),
            jumps,
            first_arrival,
            t_end: sol.time.t,
            steps: sol.steps,
        }
    }
}

impl<const N: usize, L: FlowLaw<N>> Observer<N, Logic, JumpKind> for OutcomeObserver<'_, L> {
    fn on_start(&mut self, s: Sample<'_, N, Logic>) {
        self.visit(s.time.t, self.ctrl.law.position(s.time.t, s.x));
    }
    #[inline]
    fn on_step(&mut self, s: Sample<'_, N, Logic>) -> ControlFlow<()> {
        self.visit(s.time.t, self.ctrl.law.position(s.time.t, s.x));
        ControlFlow::Continue(())
    }
    fn on_jump(&mut self, _b: Sample<'_, N, Logic>, _a: Sample<'_, N, Logic>, e: &JumpKind) {
        self.jumps.add(*e);
    }
    /// Before the final window, a step changes the outcome only where it lowers the clearance
    /// to an obstacle or arrives; otherwise only the last of them counts, which the window's
    /// mean starts from. So steps may go unseen until the window starts and, while some
    /// obstacle's clearance or the arrival is still to watch, inside the disc around the last
    /// point seen where neither can happen (`OutcomeObserver::keep_within`). Moving obstacles
    /// are checked between every two steps: every step is seen. A moving source not yet
    /// reached shortens the disc and the stretch (`OutcomeObserver::keep_within`).
    #[inline(always)]
    fn quiet(&self) -> Quiet<N> {
        let watched = !self.ctrl.setting.obstacles.is_empty() || self.first_arrival.is_none();
        let within = match (watched, L::POSITION_IS_STATE) {
            _ if self.moving => return Quiet::NONE,
            (false, _) => None,
            (true, false) => return Quiet::NONE,
            (true, true) => match self.keep_within() {
                Some(b) => Some(b),
                None => return Quiet::NONE,
            },
        };
        let until = within.map_or(f64::INFINITY, |w| w.1);
        Quiet {
            until: self.window_start.min(until),
            within: within.map(|w| w.0),
        }
    }
    /// The last unseen step: the one `OutcomeObserver::visit` of each would have kept.
    fn on_quiet(&mut self, s: Sample<'_, N, Logic>, _steps: u64) {
        self.visit(s.time.t, self.ctrl.law.position(s.time.t, s.x));
    }
}

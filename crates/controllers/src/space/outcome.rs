//! A run in space and its outcome (docs/model.md §7, §10.5): the plane's rule of judgement on
//! the distance and clearances in three coordinates.

use super::controller::{position, position_weights};
use super::{Setting3, SpaceController, SpaceLaw, Vec3};
use crate::environment::distance_to_segment;
use crate::geometry::State;
use crate::run::Judged;
use crate::{JumpCounts, JumpKind, Logic, Outcome, OutcomeParams, Work};
use hybrid_core::param::ParamError;
use hybrid_core::{Ball, HybridSystem, LaneFlow, Observer, Quiet, Sample, SimConfig, Solution};
use std::ops::ControlFlow;

/// Runs in space are judged as in the plane (docs/model.md §7, §10.5), on the distance and
/// clearances in three coordinates; their work is planned without sampled data.
impl<const N: usize, L> Judged<N> for SpaceController<L>
where
    L: SpaceLaw<N>,
    SpaceController<L>: LaneFlow<N> + HybridSystem<N, Discrete = Logic, Event = JumpKind>,
{
    type Judge<'a>
        = SpaceOutcomeObserver<'a>
    where
        L: 'a;

    /// The spheres within [`crate::MAX_POSITION`] over the horizon (§10.9), and the planned
    /// work.
    fn check_run(&self, sim: &SimConfig) -> Result<(), ParamError> {
        self.setting.validate_until(sim.t_final)?;
        Work::plan(sim, None).check(sim)
    }

    fn start_state(&self) -> (State<N>, Logic) {
        self.initial::<N>()
    }

    fn judge(&self, t_final: f64, params: OutcomeParams) -> SpaceOutcomeObserver<'_> {
        SpaceOutcomeObserver::new(self, t_final, params)
    }

    fn verdict(judge: &SpaceOutcomeObserver<'_>, sol: &Solution<N, Logic>) -> Outcome {
        judge.finish(sol)
    }
}

/// Computes the [`Outcome`] of a run in space while it streams past; O(1) memory. The least
/// clearance is that of the segments between the steps' positions, which the spheres, standing
/// still, cannot cross unseen; for a moving sphere, that of the relative path between two steps
/// ([`crate::space::Sphere::swept_clearance`], docs/model.md §10.9), so that a sphere passing
/// over the vehicle between two steps is a collision. It reads the setting and the first three
/// states alone, so it serves every law in space.
pub struct SpaceOutcomeObserver<'a> {
    setting: &'a Setting3,
    params: OutcomeParams,
    window_start: f64,
    min_clearance: f64,
    jumps: JumpCounts,
    first_arrival: Option<f64>,
    last: Option<(f64, Vec3)>,
    weighted_sum: Vec3,
    weight: f64,
    /// Some sphere moves: its clearance is checked along each step, every step seen (§10.9).
    moving: bool,
}

impl<'a> SpaceOutcomeObserver<'a> {
    /// An observer for a run of `ctrl` that should end at `t_final`.
    pub fn new<L>(ctrl: &'a SpaceController<L>, t_final: f64, params: OutcomeParams) -> Self {
        Self {
            setting: &ctrl.setting,
            params,
            window_start: t_final - params.window,
            min_clearance: f64::INFINITY,
            jumps: JumpCounts::default(),
            first_arrival: None,
            last: None,
            weighted_sum: Vec3::zeros(),
            weight: 0.0,
            moving: ctrl.setting.spheres_move(),
        }
    }

    /// The ball of positions around the last point seen in which no step can lower the least
    /// clearance or arrive: 0.999 of the least margin, less 1e-9 m (far more than the rounding
    /// of either test), as a ball of the states whose first three components are the position.
    /// None where no margin is left.
    fn keep_within<const N: usize>(&self) -> Option<Ball<N>> {
        let (t, pos) = self.last?;
        let mut gap = f64::INFINITY;
        for o in &self.setting.obstacles {
            gap = gap.min(o.clearance(t, &pos) - self.min_clearance);
        }
        if self.first_arrival.is_none() {
            let target = self.setting.signal.target;
            gap = gap.min((pos - target).norm() - self.params.tolerance);
        }
        let r = 0.999 * gap - 1e-9;
        let ball = Ball {
            center: State::<N>::from_fn(|i, _| if i < 3 { pos[i] } else { 0.0 }),
            weights: position_weights(),
            radius_sq: r * r,
        };
        (r > 0.0).then_some(ball)
    }

    fn visit(&mut self, t: f64, pos: Vec3) {
        let from = self.last.map_or(pos, |(_, p)| p);
        let reach = (pos - from).norm();
        if self.moving {
            self.between_steps(t, pos, reach);
        }
        // A sphere with a motion that does not move (zero velocity or rate) is where its
        // `center` says at every t: checked here, as a static one.
        for o in self.setting.obstacles.iter().filter(|o| !o.moves()) {
            // Only a sphere the step's segment can bring nearer than the least clearance.
            let bound = self.min_clearance + o.radius + reach;
            if bound > 0.0 && (pos - o.center).norm_squared() >= bound * bound {
                continue;
            }
            let cl = distance_to_segment(&(from - o.center), &(pos - o.center)) - o.radius;
            self.min_clearance = self.min_clearance.min(cl);
        }
        let target = self.setting.signal.target;
        let tolerance_sq = self.params.tolerance * self.params.tolerance;
        if self.first_arrival.is_none() && (pos - target).norm_squared() <= tolerance_sq {
            self.first_arrival = Some(t);
        }
        if let Some((t_prev, p_prev)) = self.last {
            if t > self.window_start && t > t_prev {
                let w = t - t_prev.max(self.window_start);
                self.weighted_sum += (p_prev + pos) * (0.5 * w);
                self.weight += w;
            }
        }
        self.last = Some((t, pos));
    }

    /// The least clearance to each moving sphere over the step from the last point seen to
    /// `pos` at t, `reach` long (docs/model.md §10.9): where the clearance at the step's end, less
    /// how far the vehicle and the sphere moved, could fall below the minimum, the closest
    /// approach of their relative path ([`crate::space::Sphere::swept_clearance`]); at the first
    /// point, the clearance there.
    #[inline(never)]
    fn between_steps(&mut self, t: f64, pos: Vec3, reach: f64) {
        let (t0, p0) = self.last.unwrap_or((t, pos));
        for o in self.setting.obstacles.iter().filter(|o| o.moves()) {
            let dt = (t - t0).max(0.0);
            let near = o.radius + reach + o.motion.speed() * dt + self.min_clearance;
            // near <= 0: no point of the step can come nearer than the minimum.
            if near <= 0.0 || (pos - o.center_at(t)).norm_squared() >= near * near {
                continue;
            }
            let cl = o.swept_clearance(t0, &p0, t, &pos);
            self.min_clearance = self.min_clearance.min(cl);
        }
    }

    /// The outcome, given how the solution ended: the final distance is that of the mean
    /// position over the window (of the last position if the run ended early).
    pub fn finish<const N: usize>(&self, sol: &Solution<N, Logic>) -> Outcome {
        let last = position(&sol.x);
        let complete = sol.termination == hybrid_core::Termination::TFinal;
        let mean = match self.weight > 0.0 && complete {
            true => self.weighted_sum / self.weight,
            false => last,
        };
        let distance = (mean - self.setting.signal.target).norm();
        let jumps = self.jumps;
        let tolerance = self.params.tolerance;
        Outcome::judge(
            sol,
            distance,
            self.min_clearance,
            jumps,
            self.first_arrival,
            tolerance,
        )
    }
}

impl<const N: usize> Observer<N, Logic, JumpKind> for SpaceOutcomeObserver<'_> {
    fn on_start(&mut self, s: Sample<'_, N, Logic>) {
        self.visit(s.time.t, position(s.x));
    }
    #[inline]
    fn on_step(&mut self, s: Sample<'_, N, Logic>) -> ControlFlow<()> {
        self.visit(s.time.t, position(s.x));
        ControlFlow::Continue(())
    }
    fn on_jump(&mut self, _b: Sample<'_, N, Logic>, _a: Sample<'_, N, Logic>, e: &JumpKind) {
        self.jumps.add(*e);
    }
    /// Before the final window, a step changes the outcome only where it lowers the least
    /// clearance or arrives; otherwise only the last of them counts. So steps may go unseen
    /// until the window starts, inside the ball around the last point seen where neither can
    /// happen (`SpaceOutcomeObserver::keep_within`): the segments between them lie in it.
    /// Moving spheres are checked between every two steps: every step is seen (§10.9).
    #[inline]
    fn quiet(&self) -> Quiet<N> {
        if self.moving {
            return Quiet::NONE;
        }
        match self.keep_within() {
            Some(ball) => Quiet {
                until: self.window_start,
                within: Some(ball),
            },
            None => Quiet::NONE,
        }
    }
    /// The last unseen step: the one `SpaceOutcomeObserver::visit` of each would have kept.
    fn on_quiet(&mut self, s: Sample<'_, N, Logic>, _steps: u64) {
        self.visit(s.time.t, position(s.x));
    }
}

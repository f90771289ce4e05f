//! The simulation loop: flows, jumps, event location, priority and termination
//! (docs/model.md §1.3).

use crate::integrator::{Dopri5, Rk4, StepError, Stepper};
use crate::{
    FlowKernel, HybridSystem, HybridTime, Integrator, LaneFlow, Observer, ParamError, Priority,
    Sample, SimConfig, SplitMix64, State,
};

/// Why a solution ended. Always reported, never swallowed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum Termination {
    /// t reached t_final.
    TFinal,
    /// j reached j_max.
    JMax,
    /// The state is in neither C nor D.
    #[cfg_attr(feature = "serde", serde(rename = "outside_c_and_d"))]
    OutsideSets,
    /// A component of the state is not finite, or the adaptive integrator's trial steps were
    /// not finite at any step size (the flow map is not finite at or just ahead of the state).
    NonFinite,
    /// More than `max_jumps_per_instant` consecutive jumps without flow.
    Zeno,
    /// The adaptive integrator needed a step below its minimum.
    StepSizeUnderflow,
    /// An observer stopped the run.
    Cancelled,
    /// The run took `max_steps` integrator steps before t_final.
    StepLimit,
    /// The adaptive step collapsed: its mean over [`crate::STEP_FLOOR_WINDOW`] consecutive
    /// steps fell below the floor [`SimConfig::min_mean_step`], far below the step the run
    /// planned.
    StepCollapse,
}

impl Termination {
    /// A stable lower-case name for logs and tables.
    pub fn as_str(self) -> &'static str {
        match self {
            Termination::TFinal => "t_final",
            Termination::JMax => "j_max",
            Termination::OutsideSets => "outside_c_and_d",
            Termination::NonFinite => "non_finite",
            Termination::Zeno => "zeno",
            Termination::StepSizeUnderflow => "step_size_underflow",
            Termination::Cancelled => "cancelled",
            Termination::StepLimit => "step_limit",
            Termination::StepCollapse => "step_collapse",
        }
    }
}

/// The end of a solution and what it cost.
#[derive(Debug, Clone)]
pub struct Solution<const N: usize, D> {
    /// Hybrid time of the last point.
    pub time: HybridTime,
    /// Last continuous state.
    pub x: State<N>,
    /// Last discrete state.
    pub d: D,
    /// Why it ended.
    pub termination: Termination,
    /// Accepted integrator steps.
    pub steps: u64,
}

pub(crate) fn is_finite<const N: usize>(x: &State<N>) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// Computes one solution of `sys` from (x0, d0) with the integrator `cfg.integrator` and streams
/// it to `obs`. Fails, before anything runs, if `cfg` is invalid.
///
/// Each iteration either jumps (the state is in D and the priority rule says so) or takes one
/// integrator step. When the end of a step would be in D (jump priority), outside C, or not
/// finite, the first such instant inside the step is located by bisection on the integrator's
/// interpolant to `event_tol`, and the step is cut there, so that the jump happens at the
/// crossing and not at the end of the step.
pub fn simulate<const N: usize, S, O>(
    sys: &S,
    x0: State<N>,
    d0: S::Discrete,
    cfg: &SimConfig,
    obs: &mut O,
) -> Result<Solution<N, S::Discrete>, ParamError>
where
    S: HybridSystem<N>,
    O: Observer<N, S::Discrete, S::Event>,
{
    match cfg.integrator {
        Integrator::Rk4 { h } => simulate_with(sys, Rk4::new(h), x0, d0, cfg, obs),
        Integrator::Dopri5(opts) => simulate_with(sys, Dopri5::<N>::new(opts), x0, d0, cfg, obs),
    }
}

/// As [`simulate`], with an integrator of the caller's own ([`Stepper`]); `cfg.integrator` is
/// checked but not used.
pub fn simulate_with<const N: usize, S, I, O>(
    sys: &S,
    stepper: I,
    x0: State<N>,
    d0: S::Discrete,
    cfg: &SimConfig,
    obs: &mut O,
) -> Result<Solution<N, S::Discrete>, ParamError>
where
    S: HybridSystem<N>,
    I: Stepper<N>,
    O: Observer<N, S::Discrete, S::Event>,
{
    cfg.validate()?;
    Ok(Run::new(sys, stepper, x0, d0, cfg).solve(obs))
}

/// As [`simulate`], with every RK4 flow step taken by the system's flow kernel
/// ([`LaneFlow::kernel`], one lane of `f64`), gathered once after each jump: the same solution
/// to the last bit, as the kernel is the system's RK4 step. While a step ends finite inside the
/// quiet region of the point it starts from (docs/model.md (1.2)) the next one follows at once,
/// with no sets, end checks or priority, all of which it would pass. With the adaptive
/// integrator, [`simulate`] itself.
pub fn simulate_fused<const N: usize, S, O>(
    sys: &S,
    x0: State<N>,
    d0: S::Discrete,
    cfg: &SimConfig,
    obs: &mut O,
) -> Result<Solution<N, S::Discrete>, ParamError>
where
    S: LaneFlow<N>,
    O: Observer<N, S::Discrete, S::Event>,
{
    match cfg.integrator {
        Integrator::Rk4 { h } => {
            cfg.validate()?;
            Ok(Run::new(sys, Rk4::new(h), x0, d0, cfg).solve_fused(obs))
        }
        Integrator::Dopri5(_) => simulate(sys, x0, d0, cfg, obs),
    }
}

/// The state of one solution while it is computed.
pub(crate) struct Run<'a, const N: usize, S: HybridSystem<N>, I> {
    pub(crate) sys: &'a S,
    pub(crate) stepper: I,
    pub(crate) cfg: &'a SimConfig,
    pub(crate) t: f64,
    j: u64,
    pub(crate) x: State<N>,
    pub(crate) d: S::Discrete,
    rng: SplitMix64,
    steps: u64,
    /// The step count at which the end checks next look at it: `max_steps`, or the end of the
    /// step floor's window.
    check_at: u64,
    /// Where the step floor's current window began.
    window_t: f64,
    jumps_here: u64,
    /// (C, D) membership of the current point, when the last step already computed it.
    known_sets: Option<crate::Sets>,
    /// Where the sets are known not to change until the next jump (docs/model.md (1.2)).
    quiet: Option<crate::QuietRegion<N>>,
}

/// What one iteration of the loop did.
pub(crate) enum Next {
    Continue,
    End(crate::Termination),
}

/// What the current point calls for, before any flow step.
pub(crate) enum Decision {
    /// A jump was taken.
    Jumped,
    /// The solution ends.
    End(crate::Termination),
    /// A flow step is due; entering D ends it when `stop_on_d`.
    Flow { stop_on_d: bool },
}

impl<const N: usize, S: LaneFlow<N>> Run<'_, N, S, Rk4> {
    /// [`Run::solve`] with every flow step by the system's kernel, gathered anew after each
    /// jump (the discrete state it holds changes only there).
    fn solve_fused<O: Observer<N, S::Discrete, S::Event>>(
        mut self,
        obs: &mut O,
    ) -> Solution<N, S::Discrete> {
        obs.on_start(self.sample());
        let termination = loop {
            let d = self.d.clone();
            let mut kernel = S::kernel::<f64>(&[self.sys], &[&d]);
            if let Some(end) = self.until_jump(&mut kernel, obs) {
                break end;
            }
        };
        self.finish(termination, obs)
    }

    /// Iterations of the solution while its discrete state is the kernel's: the end, or None
    /// after a jump.
    fn until_jump<K, O>(&mut self, kernel: &mut K, obs: &mut O) -> Option<crate::Termination>
    where
        K: FlowKernel<N, f64>,
        O: Observer<N, S::Discrete, S::Event>,
    {
        loop {
            match self.decide(obs) {
                Decision::Jumped => return None,
                Decision::End(t) => return Some(t),
                Decision::Flow { stop_on_d } => {
                    if let Next::End(t) = self.kernel_steps(kernel, stop_on_d, obs) {
                        return Some(t);
                    }
                }
            }
        }
    }

    /// One flow step by the kernel and, while each ends finite inside the quiet region of the
    /// point the first started from, the next ones: up to a step that leaves the region
    /// (accepted as [`Run::accept`] does, with `stop_on_d`), the end checks' next stop, or an
    /// observer's. Steps inside the region that the observers' [`Observer::quiet`] lets pass
    /// are left unseen ([`Run::unseen_steps`]); the last of them reaches the observers in
    /// [`Observer::on_quiet`] before the next point they see.
    #[inline(always)]
    fn kernel_steps<K, O>(&mut self, kernel: &mut K, stop_on_d: bool, obs: &mut O) -> Next
    where
        K: FlowKernel<N, f64>,
        O: Observer<N, S::Discrete, S::Event>,
    {
        let region = self.quiet_flow();
        loop {
            // The observers are asked only where the step could go unseen.
            let quiet = region.as_ref().map(|_| obs.quiet());
            let (unseen, next) = match (&region, &quiet) {
                (Some(q), Some(quiet)) if quiet.until > self.t => {
                    self.unseen_steps(kernel, q, quiet)
                }
                _ => (0, self.kernel_step(kernel)),
            };
            if unseen > 0 {
                obs.on_quiet(self.sample(), unseen);
            }
            let Some((t_new, x_new)) = next else {
                return Next::Continue;
            };
            match region.filter(|q| is_finite(&x_new) && q.contains(&x_new)) {
                Some(q) => self.accept_quiet(t_new, x_new, &q),
                None => {
                    self.accept(t_new, x_new, stop_on_d);
                    return self.observe_step(obs);
                }
            }
            if let Next::End(t) = self.observe_step(obs) {
                return Next::End(t);
            }
            if !self.may_step() {
                return Next::Continue;
            }
        }
    }

    /// The next flow step by the kernel, not yet accepted.
    #[inline(always)]
    fn kernel_step<K: FlowKernel<N, f64>>(&mut self, kernel: &mut K) -> Option<(f64, State<N>)> {
        let t_new = self.stepper.next_time(self.t, self.cfg.t_final);
        let x_new = kernel.step(self.t, &self.x.into(), t_new - self.t);
        Some((t_new, State::<N>::from(x_new)))
    }

    /// Flow steps by the kernel, each accepted unseen while it ends finite inside the quiet
    /// region `region` and `quiet` lets it pass, in local variables: how many, and the first
    /// step that is not (not accepted), or None where the end checks stop first.
    #[inline(always)]
    fn unseen_steps<K: FlowKernel<N, f64>>(
        &mut self,
        kernel: &mut K,
        region: &crate::QuietRegion<N>,
        quiet: &crate::Quiet<N>,
    ) -> (u64, Option<(f64, State<N>)>) {
        let planar =
            |w: &State<N>| N >= 2 && w.iter().enumerate().all(|(i, &w)| w == f64::from(i < 2));
        let (n, next) =
            match planar(&region.weights) && quiet.within.is_none_or(|b| planar(&b.weights)) {
                true => self.unseen_loop::<K, true>(kernel, region, quiet),
                false => self.unseen_loop::<K, false>(kernel, region, quiet),
            };
        if n > 0 {
            self.known_sets = Some(region.sets);
            self.jumps_here = 0;
        }
        (n, next)
    }

    /// The loop of [`Run::unseen_steps`], run by the kernel as one stretch ([`Unseen`]).
    #[inline(always)]
    fn unseen_loop<K: FlowKernel<N, f64>, const PLANAR: bool>(
        &mut self,
        kernel: &mut K,
        region: &crate::QuietRegion<N>,
        quiet: &crate::Quiet<N>,
    ) -> (u64, Option<(f64, State<N>)>) {
        let (grid, t, x, n, next) = kernel.stretch(Unseen::<N, PLANAR> {
            grid: self.stepper.clone(),
            t: self.t,
            x: self.x,
            t_final: self.cfg.t_final,
            room: self.check_at - self.steps,
            region,
            quiet,
        });
        self.stepper = grid;
        (self.t, self.x, self.steps) = (t, x, self.steps + n);
        (n, next)
    }
}

/// The steps of [`Run::unseen_steps`] from (t, x) on the grid `grid`, in local variables, each
/// accepted unseen while it ends finite inside the quiet region and the observers' `quiet` lets
/// it pass, up to `room` of them or t_final. `PLANAR`: the region's and the observers' balls
/// weigh the first two components by 1 and no other (a position's disc), so that their tests
/// are two squares, the same sums as the weighted ones.
struct Unseen<'r, const N: usize, const PLANAR: bool> {
    grid: Rk4,
    t: f64,
    x: State<N>,
    t_final: f64,
    room: u64,
    region: &'r crate::QuietRegion<N>,
    quiet: &'r crate::Quiet<N>,
}

/// The grid, time and state after the steps taken, how many, and the first step that is not
/// taken (not accepted), or None where t_final or the room stops first.
type UnseenEnd<const N: usize> = (Rk4, f64, State<N>, u64, Option<(f64, State<N>)>);

impl<const N: usize, const PLANAR: bool> Unseen<'_, N, PLANAR> {
    /// Whether x lies in the ball of centre c, weights w and squared radius r_sq.
    #[inline(always)]
    fn inside(c: &State<N>, w: &State<N>, r_sq: f64, x: &State<N>) -> bool {
        match PLANAR {
            true => {
                let (u, v) = (x[0] - c[0], x[1] - c[1]);
                u * u + v * v < r_sq
            }
            false => crate::Ball {
                center: *c,
                weights: *w,
                radius_sq: r_sq,
            }
            .contains(x),
        }
    }
}

impl<const N: usize, const PLANAR: bool> crate::Stretch<N, f64> for Unseen<'_, N, PLANAR> {
    type Output = UnseenEnd<N>;

    #[inline(always)]
    fn run<F: FnMut(f64, &[f64; N], f64) -> [f64; N]>(self, mut step: F) -> UnseenEnd<N> {
        let Unseen {
            mut grid,
            mut t,
            mut x,
            t_final,
            room,
            region,
            quiet,
        } = self;
        let mut n = 0;
        let next = loop {
            if !(t < t_final && n < room) {
                break None;
            }
            let t_new = grid.next_time(t, t_final);
            let x_new = State::<N>::from(step(t, &x.into(), t_new - t));
            let lets = t_new < quiet.until
                && quiet
                    .within
                    .as_ref()
                    .is_none_or(|b| Self::inside(&b.center, &b.weights, b.radius_sq, &x_new));
            let quiet_region =
                Self::inside(&region.center, &region.weights, region.radius_sq, &x_new);
            if !(is_finite(&x_new) && quiet_region && lets) {
                break Some((t_new, x_new));
            }
            (t, x, n) = (t_new, x_new, n + 1);
        };
        (grid, t, x, n, next)
    }
}

impl<'a, const N: usize, S: HybridSystem<N>, I: Stepper<N>> Run<'a, N, S, I> {
    pub(crate) fn new(
        sys: &'a S,
        mut stepper: I,
        x0: State<N>,
        d0: S::Discrete,
        cfg: &'a SimConfig,
    ) -> Self {
        stepper.reset(cfg.t0);
        let seed = match cfg.priority {
            Priority::Random { seed } => seed,
            _ => 0,
        };
        Self {
            sys,
            stepper,
            cfg,
            t: cfg.t0,
            j: 0,
            x: x0,
            d: d0,
            rng: SplitMix64::new(seed),
            steps: 0,
            check_at: match cfg.min_mean_step() {
                Some(_) => crate::STEP_FLOOR_WINDOW.min(cfg.max_steps),
                None => cfg.max_steps,
            },
            window_t: cfg.t0,
            jumps_here: 0,
            known_sets: None,
            quiet: None,
        }
    }

    pub(crate) fn sample(&self) -> Sample<'_, N, S::Discrete> {
        Sample {
            time: HybridTime::new(self.t, self.j),
            x: &self.x,
            d: &self.d,
        }
    }

    fn solve<O: Observer<N, S::Discrete, S::Event>>(
        mut self,
        obs: &mut O,
    ) -> Solution<N, S::Discrete> {
        obs.on_start(self.sample());
        let termination = loop {
            if let Next::End(t) = self.iterate(obs) {
                break t;
            }
        };
        self.finish(termination, obs)
    }

    /// The end of the solution: the observers see it, and its last point is returned.
    pub(crate) fn finish<O: Observer<N, S::Discrete, S::Event>>(
        self,
        termination: crate::Termination,
        obs: &mut O,
    ) -> Solution<N, S::Discrete> {
        obs.on_end(self.sample(), termination);
        Solution {
            time: HybridTime::new(self.t, self.j),
            x: self.x,
            d: self.d,
            termination,
            steps: self.steps,
        }
    }

    /// One jump or one flow step, or the reason to stop.
    #[inline(always)]
    pub(crate) fn iterate<O: Observer<N, S::Discrete, S::Event>>(&mut self, obs: &mut O) -> Next {
        match self.decide(obs) {
            Decision::Jumped => Next::Continue,
            Decision::End(t) => Next::End(t),
            Decision::Flow { stop_on_d } => match self.flow_step(stop_on_d) {
                Err(StepError::Underflow) => Next::End(crate::Termination::StepSizeUnderflow),
                Err(StepError::NonFinite) => Next::End(crate::Termination::NonFinite),
                Ok(()) => self.observe_step(obs),
            },
        }
    }

    /// The end checks, the sets of the current point and the priority rule: a jump (taken
    /// here), the end of the solution, or a flow step to take, and whether entering D ends it.
    #[inline(always)]
    pub(crate) fn decide<O: Observer<N, S::Discrete, S::Event>>(
        &mut self,
        obs: &mut O,
    ) -> Decision {
        use crate::Termination as T;
        // A point whose sets the last step computed is known to be finite.
        if self.known_sets.is_none() && !is_finite(&self.x) {
            return Decision::End(T::NonFinite);
        }
        if self.t >= self.cfg.t_final {
            return Decision::End(T::TFinal);
        }
        if self.j >= self.cfg.j_max {
            return Decision::End(T::JMax);
        }
        if self.steps >= self.check_at {
            if let Some(end) = self.check_steps() {
                return Decision::End(end);
            }
        }
        let sets = match self.known_sets.take() {
            Some(s) => s,
            None => self.sets_at(self.t, self.x),
        };
        if !sets.flow && !sets.jump {
            return Decision::End(T::OutsideSets);
        }
        let jump = sets.jump
            && match self.cfg.priority {
                Priority::Jump => true,
                Priority::Flow => !sets.flow,
                Priority::Random { .. } => !sets.flow || self.rng.next_bool(),
            };
        if jump {
            return match self.jump(obs) {
                Next::Continue => Decision::Jumped,
                Next::End(t) => Decision::End(t),
            };
        }
        // Flow. Entering D ends a step under jump priority; under random priority only a step
        // that started outside D; under flow priority only leaving C (or D \ C) does.
        let stop_on_d = match self.cfg.priority {
            Priority::Jump => true,
            Priority::Flow => false,
            Priority::Random { .. } => !sets.jump,
        };
        Decision::Flow { stop_on_d }
    }

    /// The observers see the accepted step; one of them may stop the run.
    #[inline(always)]
    pub(crate) fn observe_step<O: Observer<N, S::Discrete, S::Event>>(
        &mut self,
        obs: &mut O,
    ) -> Next {
        match obs.on_step(self.sample()).is_break() {
            true => Next::End(crate::Termination::Cancelled),
            false => Next::Continue,
        }
    }

    /// At `check_at` steps: the step limit, or the step floor at the end of its window (the
    /// mean step over the window against [`SimConfig::min_mean_step`]), and the next window.
    #[cold]
    #[inline(never)]
    fn check_steps(&mut self) -> Option<crate::Termination> {
        if self.steps >= self.cfg.max_steps {
            return Some(crate::Termination::StepLimit);
        }
        let floor = self.cfg.min_mean_step()?;
        let window = crate::STEP_FLOOR_WINDOW;
        if (self.t - self.window_t) / (window as f64) < floor {
            return Some(crate::Termination::StepCollapse);
        }
        self.window_t = self.t;
        self.check_at = (self.steps + window).min(self.cfg.max_steps);
        None
    }

    fn jump<O: Observer<N, S::Discrete, S::Event>>(&mut self, obs: &mut O) -> Next {
        if self.jumps_here >= self.cfg.max_jumps_per_instant {
            return Next::End(crate::Termination::Zeno);
        }
        let (x_new, d_new, event) = self.sys.jump_map(self.t, &self.x, &self.d);
        let after = Sample {
            time: HybridTime::new(self.t, self.j + 1),
            x: &x_new,
            d: &d_new,
        };
        obs.on_jump(self.sample(), after, &event);
        self.x = x_new;
        self.d = d_new;
        self.j += 1;
        self.jumps_here += 1;
        self.quiet = None;
        self.stepper.reset(self.t);
        Next::Continue
    }

    /// One integrator step, cut at the first event inside it.
    #[inline(always)]
    fn flow_step(&mut self, stop_on_d: bool) -> Result<(), StepError> {
        let (t_new, x_new) =
            self.stepper
                .step(self.sys, self.t, &self.x, &self.d, self.cfg.t_final)?;
        self.accept(t_new, x_new, stop_on_d);
        Ok(())
    }

    /// Takes the step from (self.t, self.x) to (t_new, x_new) that the stepper computed, cut at
    /// the first event inside it.
    #[inline(always)]
    pub(crate) fn accept(&mut self, mut t_new: f64, mut x_new: State<N>, stop_on_d: bool) {
        let (t, x) = (self.t, self.x);
        let fires = |s: crate::Sets| !s.flow || (stop_on_d && s.jump);
        let end_sets = is_finite(&x_new).then(|| self.sets_at(t_new, x_new));
        self.known_sets = end_sets;
        if end_sets.is_none_or(fires) {
            if let Some(tau) = self.locate(t_new - t, fires) {
                x_new = self.stepper.interpolate(self.sys, t, &x, &self.d, tau);
                t_new = t + tau;
                self.stepper.reset(t_new);
                self.known_sets = None;
            }
        }
        self.advance(t_new, x_new);
    }

    /// Moves the solution to the end (t_new, x_new) of an accepted flow step.
    #[inline(always)]
    fn advance(&mut self, t_new: f64, x_new: State<N>) {
        self.t = t_new;
        self.x = x_new;
        self.steps += 1;
        self.jumps_here = 0;
    }

    /// The current point's quiet region where its sets are those of flow alone (docs/model.md
    /// (1.2)): a flow step that ends finite inside it fires nothing and needs no sets.
    #[inline(always)]
    pub(crate) fn quiet_flow(&self) -> Option<crate::QuietRegion<N>> {
        self.quiet
            .filter(|q| q.sets == crate::Sets::FLOW && q.contains(&self.x))
    }

    /// [`Run::accept`] for a step that ends finite inside the quiet region `q` of the point it
    /// starts from: the end's sets are the region's, nothing fires, nothing is located.
    #[inline(always)]
    pub(crate) fn accept_quiet(&mut self, t_new: f64, x_new: State<N>, q: &crate::QuietRegion<N>) {
        self.known_sets = Some(q.sets);
        self.advance(t_new, x_new);
    }

    /// [`Run::accept_quiet`] for `steps` steps in a row, which ended at (t_new, x_new).
    #[inline(always)]
    pub(crate) fn accept_quiet_steps(
        &mut self,
        t_new: f64,
        x_new: State<N>,
        steps: u64,
        sets: crate::Sets,
    ) {
        self.known_sets = Some(sets);
        (self.t, self.x, self.steps, self.jumps_here) = (t_new, x_new, self.steps + steps, 0);
    }

    /// How many steps the solution may take before its end checks are due (the step limit,
    /// the step floor's window).
    #[inline(always)]
    pub(crate) fn room(&self) -> u64 {
        self.check_at.saturating_sub(self.steps)
    }

    /// The jump counter j of the current point.
    #[inline(always)]
    pub(crate) fn j(&self) -> u64 {
        self.j
    }

    /// Whether the end checks let the solution take another flow step with the sets it has:
    /// t before t_final and fewer than `max_steps` steps, the step floor's window not yet
    /// ended (j does not change while it flows).
    #[inline(always)]
    pub(crate) fn may_step(&self) -> bool {
        self.t < self.cfg.t_final && self.steps < self.check_at
    }

    /// The sets at (t, x): those of the quiet region where x lies in it, otherwise evaluated
    /// (and the system's new region kept).
    #[inline(always)]
    fn sets_at(&mut self, t: f64, x: State<N>) -> crate::Sets {
        if let Some(q) = self.quiet.as_ref().filter(|q| q.contains(&x)) {
            return q.sets;
        }
        let (sets, region) = self.sys.sets_with_region(t, &x, &self.d);
        self.quiet = region;
        sets
    }

    /// Bisection inside the step of length `h` just taken from (self.t, self.x) for the first
    /// instant where `fires` (or the state is not finite), on the integrator's interpolant to
    /// `event_tol`. None when the event is at the end of the step itself.
    fn locate(&self, h: f64, fires: impl Fn(crate::Sets) -> bool) -> Option<f64> {
        let (t, x, d) = (self.t, &self.x, &self.d);
        let (mut lo, mut hi) = (0.0, h);
        while hi - lo > self.cfg.event_tol {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            let xm = self.stepper.interpolate(self.sys, t, x, d, mid);
            if !is_finite(&xm) || fires(self.sys.sets(t + mid, &xm, d)) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        (hi < h).then_some(hi)
    }
}

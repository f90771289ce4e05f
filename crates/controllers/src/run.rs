//! The run (docs/model.md §1, §7): a controller simulated under a configuration, alone
//! ([`run`]) or K at a time in lockstep ([`run_lockstep`], §1.4), with the outcome of §7. Both
//! take any [`Judged`] controller: in the plane a [`HybridController`], in space a
//! [`crate::space::SpaceController`].

use crate::geometry::State;
use crate::{FlowLaw, HybridController, JumpKind, Logic, Outcome, OutcomeObserver, OutcomeParams};
use hybrid_core::param::ParamError;
use hybrid_core::{simulate_fused, HybridSystem, LaneFlow, Observer, Real, SimConfig, Solution};

/// A controller whose runs are judged by docs/model.md §7: what it checks before a run, where
/// it starts, and the observer that judges the run while it streams past.
pub trait Judged<const N: usize>:
    LaneFlow<N> + HybridSystem<N, Discrete = Logic, Event = JumpKind>
{
    /// The observer of the outcome, O(1) memory.
    type Judge<'a>: Observer<N, Logic, JumpKind>
    where
        Self: 'a;
    /// Fails if a run under `sim` cannot be made: an obstacle that leaves the plane of
    /// [`crate::MAX_POSITION`] within the horizon, or planned work beyond `sim.max_steps`
    /// ([`crate::Work`]).
    fn check_run(&self, sim: &SimConfig) -> Result<(), ParamError>;
    /// The initial state (x(0), logic(0)).
    fn start_state(&self) -> (State<N>, Logic);
    /// The observer of a run that should end at `t_final`.
    fn judge(&self, t_final: f64, params: OutcomeParams) -> Self::Judge<'_>;
    /// The outcome `judge` saw, given how the solution ended.
    fn verdict(judge: &Self::Judge<'_>, sol: &Solution<N, Logic>) -> Outcome;
}

impl<const N: usize, L: FlowLaw<N>> Judged<N> for HybridController<L> {
    type Judge<'a>
        = OutcomeObserver<'a, L>
    where
        L: 'a;

    fn check_run(&self, sim: &SimConfig) -> Result<(), ParamError> {
        self.setting.validate_until(sim.t_final)?;
        self.work(sim).check(sim)
    }

    fn start_state(&self) -> (State<N>, Logic) {
        self.initial::<N>()
    }

    fn judge(&self, t_final: f64, params: OutcomeParams) -> OutcomeObserver<'_, L> {
        OutcomeObserver::new(self, t_final, params)
    }

    fn verdict(judge: &OutcomeObserver<'_, L>, sol: &Solution<N, Logic>) -> Outcome {
        judge.finish(sol)
    }
}

/// Simulates `ctrl` under `sim`, streams the solution to `obs`, and returns the outcome of
/// docs/model.md §7 with the solution's end. Every RK4 flow step is the law's flow kernel's
/// (docs/model.md §1.4; [`hybrid_core::simulate_fused`]). Fails before anything runs if `sim`
/// or `params` is invalid, or [`Judged::check_run`] fails.
pub fn run<const N: usize, S, O>(
    ctrl: &S,
    sim: &SimConfig,
    params: &OutcomeParams,
    obs: &mut O,
) -> Result<(Outcome, Solution<N, Logic>), ParamError>
where
    S: Judged<N>,
    O: Observer<N, Logic, JumpKind>,
{
    params.validate().map_err(|e| e.within("outcome"))?;
    ctrl.check_run(sim)?;
    let (x0, d0) = ctrl.start_state();
    let mut outcome = ctrl.judge(sim.t_final, *params);
    let sol = simulate_fused(ctrl, x0, d0, sim, &mut (&mut outcome, obs))?;
    Ok((S::verdict(&outcome, &sol), sol))
}

/// One run of a lockstep batch ([`run_lockstep`]): what [`run`] takes.
pub struct LockstepRun<'a, S, O> {
    /// The controller.
    pub ctrl: &'a S,
    /// The simulation configuration (RK4).
    pub sim: &'a SimConfig,
    /// How the outcome is judged.
    pub params: OutcomeParams,
    /// The run's own observer.
    pub obs: O,
}

/// What [`run_lockstep`] hands back for each run: what [`run`] returns, and the run's observer.
pub type LockstepResult<const N: usize, O> = Result<(Outcome, Solution<N, Logic>, O), ParamError>;

/// Simulates `runs` in lockstep, K lanes at a time (the lanes of `R`: `R::LANES` is K;
/// docs/model.md §1.4), and hands each run's result to `done` with its index as it ends. Each
/// result is the one [`run`] gives for that run, to the last bit.
pub fn run_lockstep<'a, const N: usize, const K: usize, R, S, O, F>(
    runs: impl IntoIterator<Item = LockstepRun<'a, S, O>>,
    mut done: F,
) where
    R: Real,
    S: Judged<N> + 'a,
    O: Observer<N, Logic, JumpKind>,
    F: FnMut(usize, LockstepResult<N, O>),
{
    let mut jobs = Vec::new();
    let mut ids = Vec::new();
    for (id, r) in runs.into_iter().enumerate() {
        let valid = r.params.validate().map_err(|e| e.within("outcome"));
        if let Err(e) = valid.and_then(|()| r.ctrl.check_run(r.sim)) {
            done(id, Err(e));
            continue;
        }
        let (x0, d0) = r.ctrl.start_state();
        let outcome = r.ctrl.judge(r.sim.t_final, r.params);
        ids.push(id);
        jobs.push(hybrid_core::Job {
            sys: r.ctrl,
            x0,
            d0,
            cfg: r.sim,
            obs: (outcome, r.obs),
        });
    }
    hybrid_core::simulate_lockstep::<N, K, R, _, _, _>(jobs, |i, r| {
        done(
            ids[i],
            r.map(|(sol, (outcome, obs))| (S::verdict(&outcome, &sol), sol, obs)),
        )
    });
}

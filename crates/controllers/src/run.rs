//! The run (docs/model.md §1, §7): a controller simulated under a configuration, alone
//! ([`run`]) or K at a time in lockstep ([`run_lockstep`], §1.4), with the outcome of §7.

use crate::{FlowLaw, HybridController, JumpKind, Logic, Outcome, OutcomeObserver, OutcomeParams};
use hybrid_core::param::ParamError;
use hybrid_core::{simulate_fused, Observer, Real, SimConfig, Solution};

/// Simulates `ctrl` under `sim`, streams the solution to `obs`, and returns the outcome of
/// docs/model.md §7 with the solution's end. Every RK4 flow step is the law's flow kernel's
/// (docs/model.md §1.4; [`hybrid_core::simulate_fused`]). Fails before anything runs if `sim` or `params` is
/// invalid, an obstacle leaves the plane of [`crate::MAX_POSITION`] within the horizon, or the
/// run's planned work is more than `sim.max_steps` ([`crate::Work`]).
pub fn run<const N: usize, L, O>(
    ctrl: &HybridController<L>,
    sim: &SimConfig,
    params: &OutcomeParams,
    obs: &mut O,
) -> Result<(Outcome, Solution<N, Logic>), ParamError>
where
    L: FlowLaw<N>,
    O: Observer<N, Logic, JumpKind>,
{
    params.validate().map_err(|e| e.within("outcome"))?;
    ctrl.setting.validate_until(sim.t_final)?;
    ctrl.work(sim).check(sim)?;
    let (x0, d0) = ctrl.initial::<N>();
    let mut outcome = OutcomeObserver::new(ctrl, sim.t_final, *params);
    let sol = simulate_fused(ctrl, x0, d0, sim, &mut (&mut outcome, obs))?;
    Ok((outcome.finish(&sol), sol))
}

/// One run of a lockstep batch ([`run_lockstep`]): what [`run`] takes.
pub struct LockstepRun<'a, L, O> {
    /// The controller.
    pub ctrl: &'a HybridController<L>,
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
pub fn run_lockstep<'a, const N: usize, const K: usize, R, L, O, F>(
    runs: impl IntoIterator<Item = LockstepRun<'a, L, O>>,
    mut done: F,
) where
    R: Real,
    L: FlowLaw<N> + 'a,
    O: Observer<N, Logic, JumpKind>,
    F: FnMut(usize, LockstepResult<N, O>),
{
    let mut jobs = Vec::new();
    let mut ids = Vec::new();
    for (id, r) in runs.into_iter().enumerate() {
        let valid = r.params.validate().map_err(|e| e.within("outcome"));
        if let Err(e) = valid.and_then(|()| r.ctrl.setting.validate_until(r.sim.t_final)) {
            done(id, Err(e));
            continue;
        }
        if let Err(e) = r.ctrl.work(r.sim).check(r.sim) {
            done(id, Err(e));
            continue;
        }
        let (x0, d0) = r.ctrl.initial::<N>();
        let outcome = OutcomeObserver::new(r.ctrl, r.sim.t_final, r.params);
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
            r.map(|(sol, (outcome, obs))| (outcome.finish(&sol), sol, obs)),
        )
    });
}

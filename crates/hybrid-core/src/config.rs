//! Settings of one simulation: horizon, jump limits, jump priority and integrator
//! (docs/model.md §1.2, §1.3).

use crate::param::{positive, ParamError};
use crate::Integrator;

/// What to do where the state is in both C and D (HyEQ's rule; docs/model.md §1.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Priority {
    /// Jump whenever the state is in D (HyEQ rule 1; the default).
    Jump,
    /// Flow whenever the state is in C; jump only from D \ C (HyEQ rule 2).
    Flow,
    /// In C ∩ D, toss a coin from a generator seeded with `seed` (HyEQ rule 3): the same seed
    /// gives the same solution.
    Random {
        /// Seed of the generator.
        seed: u64,
    },
}

/// Settings of one simulation. Build it with [`SimConfig::new`] and the `with_*` methods;
/// [`crate::simulate`] checks it with [`SimConfig::validate`] before it runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Initial ordinary time.
    pub t0: f64,
    /// Stop when t reaches this (s).
    pub t_final: f64,
    /// Stop when j reaches this.
    pub j_max: u64,
    /// Rule for C ∩ D.
    pub priority: Priority,
    /// Integrator for flows.
    pub integrator: Integrator,
    /// Zeno guard: more consecutive jumps than this without flow in between end the run.
    pub max_jumps_per_instant: u64,
    /// Event location stops bisecting when the bracket is shorter than this (s).
    pub event_tol: f64,
    /// Most integrator steps: a run that needs more ends with [`crate::Termination::StepLimit`]
    /// (a stiff system whose adaptive step collapses, a horizon far longer than intended).
    pub max_steps: u64,
    /// The adaptive step's floor, as a fraction of the largest step `h_max`: an adaptive run
    /// whose mean step over [`STEP_FLOOR_WINDOW`] consecutive steps falls below
    /// `step_floor * h_max` ends with [`crate::Termination::StepCollapse`], long before
    /// `max_steps`. 0 switches it off; it does not apply to a fixed step or to an unbounded
    /// `h_max` ([`SimConfig::min_mean_step`]).
    pub step_floor: f64,
}

/// The default step limit: 10^9 steps, about a minute of a point-mass run and 80 times the
/// longest shipped scenario.
pub const DEFAULT_MAX_STEPS: u64 = 1_000_000_000;

/// The default [`SimConfig::step_floor`]: a mean step 1000 times below the largest step.
pub const DEFAULT_STEP_FLOOR: f64 = 1e-3;

/// The steps over which the mean step is compared with the floor ([`SimConfig::step_floor`]).
pub const STEP_FLOOR_WINDOW: u64 = 100_000;

impl SimConfig {
    /// Defaults: t0 = 0, jump priority, j_max = 10^6, at most 100 jumps at one instant, events
    /// located to 1e-12 s, at most [`DEFAULT_MAX_STEPS`] steps, the step floor at
    /// [`DEFAULT_STEP_FLOOR`].
    pub fn new(t_final: f64, integrator: Integrator) -> Self {
        Self {
            t0: 0.0,
            t_final,
            j_max: 1_000_000,
            priority: Priority::Jump,
            integrator,
            max_jumps_per_instant: 100,
            event_tol: 1e-12,
            max_steps: DEFAULT_MAX_STEPS,
            step_floor: DEFAULT_STEP_FLOOR,
        }
    }

    /// With the adaptive step's floor at `ratio` times the largest step (0: none).
    pub fn with_step_floor(mut self, ratio: f64) -> Self {
        self.step_floor = ratio;
        self
    }

    /// The integrator steps the run plans: `(t_final - t0) / h` for RK4, `(t_final - t0) /
    /// h_max` for dopri5 (a lower bound: a stiff flow takes more, up to the step floor). Jumps
    /// and the steps they cut short come on top.
    pub fn planned_steps(&self) -> f64 {
        let h = match self.integrator {
            Integrator::Rk4 { h } => h,
            Integrator::Dopri5(o) => o.h_max,
        };
        (self.t_final - self.t0) / h
    }

    /// The smallest mean step an adaptive run may keep over [`STEP_FLOOR_WINDOW`] steps:
    /// `step_floor * h_max`. None for a fixed step, a floor of 0 or an unbounded `h_max`.
    pub fn min_mean_step(&self) -> Option<f64> {
        match self.integrator {
            Integrator::Dopri5(o) if self.step_floor > 0.0 && o.h_max.is_finite() => {
                Some(self.step_floor * o.h_max)
            }
            _ => None,
        }
    }

    /// With at most `n` integrator steps.
    pub fn with_max_steps(mut self, n: u64) -> Self {
        self.max_steps = n;
        self
    }

    /// With the jump priority rule `priority`.
    pub fn with_priority(mut self, priority: Priority) -> Self {
        self.priority = priority;
        self
    }

    /// With at most `j_max` jumps.
    pub fn with_j_max(mut self, j_max: u64) -> Self {
        self.j_max = j_max;
        self
    }

    /// With the Zeno guard at `n` consecutive jumps.
    pub fn with_max_jumps_per_instant(mut self, n: u64) -> Self {
        self.max_jumps_per_instant = n;
        self
    }

    /// With events located to `tol` seconds.
    pub fn with_event_tolerance(mut self, tol: f64) -> Self {
        self.event_tol = tol;
        self
    }

    /// Checks every setting: a finite horizon after t0, a valid integrator, a Zeno guard of at
    /// least one jump, a positive event tolerance and a step floor in [0, 1). Field names are
    /// those of the scenario format's `[integrator]` table where one exists.
    pub fn validate(&self) -> Result<(), ParamError> {
        crate::param::finite("t0", &[self.t0])?;
        if !(self.t_final.is_finite() && self.t_final > self.t0) {
            return Err(ParamError::new(
                "t_final",
                format!(
                    "must be finite and after t0 = {} (got {})",
                    self.t0, self.t_final
                ),
            ));
        }
        self.integrator.validate()?;
        if self.max_jumps_per_instant == 0 {
            return Err(ParamError::new("max_jumps_per_instant", "must be >= 1"));
        }
        positive("event_tolerance", self.event_tol)?;
        if !(0.0..1.0).contains(&self.step_floor) {
            return Err(ParamError::new(
                "step_floor",
                format!("must be >= 0 and < 1 (got {})", self.step_floor),
            ));
        }
        Ok(())
    }
}

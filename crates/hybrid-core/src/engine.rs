//! The simulation loop: flows, jumps, event location, priority and termination
//! (MODEL.md section 1).

use crate::integrator::{Dopri5, Rk4, Stepper};
use crate::{HybridSystem, HybridTime, Integrator, Observer, Sample, SplitMix64, State};

/// What to do where the state is in both C and D (HyEQ's rule).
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

/// Settings of one simulation.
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
}

impl SimConfig {
    /// Defaults: jump priority, j_max = 10^6, at most 100 jumps at one instant, events located to
    /// 1e-12 s.
    pub fn new(t_final: f64, integrator: Integrator) -> Self {
        Self {
            t0: 0.0,
            t_final,
            j_max: 1_000_000,
            priority: Priority::Jump,
            integrator,
            max_jumps_per_instant: 100,
            event_tol: 1e-12,
        }
    }
}

/// Why a solution ended. Always reported, never swallowed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Termination {
    /// t reached t_final.
    TFinal,
    /// j reached j_max.
    JMax,
    /// The state is in neither C nor D.
    OutsideSets,
    /// A component of the state is not finite.
    NonFinite,
    /// More than `max_jumps_per_instant` consecutive jumps without flow.
    Zeno,
    /// The adaptive integrator needed a step below its minimum.
    StepSizeUnderflow,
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
    /// Steps cut short at a located event.
    pub located_events: u64,
}

fn is_finite<const N: usize>(x: &State<N>) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// Computes one solution of `sys` from (x0, d0) and streams it to `obs`.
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
) -> Solution<N, S::Discrete>
where
    S: HybridSystem<N>,
    O: Observer<N, S::Discrete, S::Event>,
{
    match cfg.integrator {
        Integrator::Rk4 { h } => run(sys, Rk4::new(h), x0, d0, cfg, obs),
        Integrator::Dopri5(opts) => run(sys, Dopri5::<N>::new(opts), x0, d0, cfg, obs),
    }
}

fn run<const N: usize, S, I, O>(
    sys: &S,
    mut stepper: I,
    x0: State<N>,
    d0: S::Discrete,
    cfg: &SimConfig,
    obs: &mut O,
) -> Solution<N, S::Discrete>
where
    S: HybridSystem<N>,
    I: Stepper<N>,
    O: Observer<N, S::Discrete, S::Event>,
{
    let mut t = cfg.t0;
    let mut j: u64 = 0;
    let mut x = x0;
    let mut d = d0;
    let mut rng = match cfg.priority {
        Priority::Random { seed } => SplitMix64::new(seed),
        _ => SplitMix64::new(0),
    };
    let mut steps: u64 = 0;
    let mut located: u64 = 0;
    let mut jumps_here: u64 = 0;
    // (C, D) membership of the current point, when the last step already computed it.
    let mut known_sets: Option<(bool, bool)> = None;
    stepper.reset(t);
    obs.on_start(Sample {
        time: HybridTime::new(t, j),
        x: &x,
        d: &d,
    });

    let termination = loop {
        // A point whose sets the last step computed is known to be finite.
        if known_sets.is_none() && !is_finite(&x) {
            break Termination::NonFinite;
        }
        if t >= cfg.t_final {
            break Termination::TFinal;
        }
        if j >= cfg.j_max {
            break Termination::JMax;
        }
        let (in_c, in_d) = known_sets.take().unwrap_or_else(|| sys.sets(t, &x, &d));
        if !in_c && !in_d {
            break Termination::OutsideSets;
        }
        let jump = in_d
            && match cfg.priority {
                Priority::Jump => true,
                Priority::Flow => !in_c,
                Priority::Random { .. } => !in_c || rng.next_bool(),
            };
        if jump {
            if jumps_here >= cfg.max_jumps_per_instant {
                break Termination::Zeno;
            }
            let (x_new, d_new, event) = sys.jump_map(t, &x, &d);
            obs.on_jump(
                Sample {
                    time: HybridTime::new(t, j),
                    x: &x,
                    d: &d,
                },
                Sample {
                    time: HybridTime::new(t, j + 1),
                    x: &x_new,
                    d: &d_new,
                },
                &event,
            );
            x = x_new;
            d = d_new;
            j += 1;
            jumps_here += 1;
            stepper.reset(t);
            continue;
        }

        // Flow. Entering D ends a step under jump priority; under random priority only a step
        // that started outside D; under flow priority only leaving C (or D \ C) does.
        let stop_on_d = match cfg.priority {
            Priority::Jump => true,
            Priority::Flow => false,
            Priority::Random { .. } => !in_d,
        };
        let fires = |c: bool, dd: bool| !c || (stop_on_d && dd);
        let trigger = |tt: f64, xx: &State<N>| {
            if !is_finite(xx) {
                return true;
            }
            let (c, dd) = sys.sets(tt, xx, &d);
            fires(c, dd)
        };
        let (mut t_new, mut x_new) = match stepper.step(sys, t, &x, &d, cfg.t_final) {
            Ok(p) => p,
            Err(_) => break Termination::StepSizeUnderflow,
        };
        let end_sets = is_finite(&x_new).then(|| sys.sets(t_new, &x_new, &d));
        if end_sets.is_none_or(|(c, dd)| fires(c, dd)) {
            let (mut lo, mut hi) = (0.0, t_new - t);
            let h = hi;
            while hi - lo > cfg.event_tol {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                let xm = stepper.interpolate(sys, t, &x, &d, mid);
                if trigger(t + mid, &xm) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            if hi < h {
                x_new = stepper.interpolate(sys, t, &x, &d, hi);
                t_new = t + hi;
                stepper.reset(t_new);
                located += 1;
            } else {
                known_sets = end_sets;
            }
        } else {
            known_sets = end_sets;
        }
        t = t_new;
        x = x_new;
        steps += 1;
        jumps_here = 0;
        obs.on_step(Sample {
            time: HybridTime::new(t, j),
            x: &x,
            d: &d,
        });
    };

    obs.on_end(
        Sample {
            time: HybridTime::new(t, j),
            x: &x,
            d: &d,
        },
        termination,
    );
    Solution {
        time: HybridTime::new(t, j),
        x,
        d,
        termination,
        steps,
        located_events: located,
    }
}

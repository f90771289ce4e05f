//! `hybrid-core`: a generic engine for hybrid dynamical systems.
//!
//! A hybrid system H = (C, F, D, G) (docs/model.md §1, Goebel-Sanfelice-Teel) is given by
//! implementing [`HybridSystem`]: a flow map F, a jump map G, and the flow set C and jump set D,
//! over a continuous state `x` in R^N and a discrete state `d`. [`simulate`] computes one
//! solution on hybrid time (t, j) with a fixed-step RK4 or an adaptive Dormand-Prince 5(4)
//! integrator (or any [`Stepper`] through [`simulate_with`]), locates jump events inside a step,
//! applies the jump priority rule where C and D overlap, and streams every accepted step and
//! every jump to an [`Observer`], which may also stop the run. Nothing is stored unless an
//! observer stores it, so a run of 10^8 steps needs O(1) memory.
//!
//! The engine knows nothing about what the states mean: obstacles, controllers and logs live in
//! other crates.
//!
//! # Example: the bouncing ball
//!
//! Height and velocity flow under gravity; at the floor the velocity is reversed and damped.
//!
//! ```
//! use hybrid_core::{simulate, HybridSystem, Integrator, Recorder, Sets, SimConfig, State};
//!
//! struct Ball;
//! impl HybridSystem<2> for Ball {
//!     type Discrete = ();
//!     type Event = ();
//!     fn flow_map(&self, _t: f64, x: &State<2>, _d: &()) -> State<2> {
//!         State::<2>::new(x[1], -9.81)
//!     }
//!     fn sets(&self, _t: f64, x: &State<2>, _d: &()) -> Sets {
//!         Sets { flow: x[0] >= 0.0, jump: x[0] <= 0.0 && x[1] < 0.0 }
//!     }
//!     fn jump_map(&self, _t: f64, x: &State<2>, _d: &()) -> (State<2>, (), ()) {
//!         (State::<2>::new(0.0, -0.8 * x[1]), (), ())
//!     }
//! }
//!
//! let cfg = SimConfig::new(5.0, Integrator::Rk4 { h: 1e-3 });
//! let mut rec = Recorder::default();
//! simulate(&Ball, State::<2>::new(1.0, 0.0), (), &cfg, &mut rec).unwrap();
//! // The first impact from 1 m is at sqrt(2 / 9.81) = 0.4515 s.
//! let (first, _) = rec.jumps[0];
//! assert!((first.t - (2.0f64 / 9.81).sqrt()).abs() < 1e-9);
//! assert_eq!(first.j, 0);
//! ```

// The engine needs no unsafe code, and a change that adds some does not build.
#![forbid(unsafe_code)]

mod config;
mod engine;
mod integrator;
mod kernel;
mod lockstep;
mod observer;
pub mod param;
mod real;
mod rng;
mod system;
mod time;

pub use config::{Priority, SimConfig, DEFAULT_MAX_STEPS, DEFAULT_STEP_FLOOR, STEP_FLOOR_WINDOW};
pub use engine::simulate_fused;
pub use engine::{simulate, simulate_with, Solution, Termination};
pub use integrator::{rk4_step, Dopri5, Dopri5Options, Integrator, Rk4, StepError, Stepper};
pub use kernel::{ByLane, FlowKernel, LaneFlow, OneStep, Stretch};
pub use lockstep::{simulate_lockstep, Job};
pub use observer::{Ball, Observer, Quiet, Recorder, Sample};
pub use param::ParamError;
pub use real::{axpy, rk4, F64x4, Mask4, Real, Stage, MAX_LANES};
pub use rng::SplitMix64;
pub use system::{HybridSystem, QuietRegion, Sets};
pub use time::HybridTime;

/// The continuous state type used throughout: a stack-allocated vector of `N` reals.
pub type State<const N: usize> = nalgebra::SVector<f64, N>;

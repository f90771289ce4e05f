//! `hybrid-core`: a generic engine for hybrid dynamical systems.
//!
//! A hybrid system H = (C, F, D, G) (MODEL.md section 1, Goebel-Sanfelice-Teel) is given by
//! implementing [`HybridSystem`]: a flow map F and flow set C, a jump map G and jump set D, over a
//! continuous state `x` in R^N and a discrete state `d`. [`simulate`] computes one solution on
//! hybrid time (t, j) with a fixed-step RK4 or an adaptive Dormand-Prince 5(4) integrator,
//! locates jump events inside a step, applies the jump priority rule where C and D overlap, and
//! streams every accepted step and every jump to an [`Observer`]. Nothing is stored unless an
//! observer stores it, so a run of 10^8 steps needs O(1) memory.
//!
//! The engine knows nothing about what the states mean: obstacles, controllers and logs live in
//! other crates.

mod engine;
mod integrator;
mod observer;
mod rng;
mod system;
mod time;

pub use engine::{simulate, Priority, SimConfig, Solution, Termination};
pub use integrator::{Dopri5Options, Integrator};
pub use observer::{Observer, Recorder, Sample};
pub use rng::SplitMix64;
pub use system::HybridSystem;
pub use time::HybridTime;

/// The continuous state type used throughout: a stack-allocated vector of `N` reals.
pub type State<const N: usize> = nalgebra::SVector<f64, N>;

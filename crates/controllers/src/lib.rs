//! `controllers`: the vehicles, extremum-seeking laws and obstacle logic of hsim.
//!
//! Every controller shares one implementation of the sensing, obstacle memory and mode switching
//! of docs/model.md §3 to §5 ([`Setting`], [`Logic`]); only the flow map differs, supplied by a
//! [`FlowLaw`] (§6). [`HybridController`] joins the two into a [`hybrid_core::HybridSystem`],
//! and [`run`] simulates it and reports the outcome of §7.
//!
//! One module per job: the setting and its validation (`setting`), the jump logic of §3-§4 (flow
//! set, jump sets D1-D3, jump map, quiet radius; `logic`), what the controller measures (§5,
//! §6.5; `measurement`), the controller (`controller`) and the run (`run`).
//!
//! Every parameter type validates itself (`validate() -> Result<(), ParamError>`, field names
//! as in the scenario format), and the laws' constructors check their gains, so a program using
//! this crate gets the checks of the `hsim` command line. With the `serde` feature the parameter
//! types (de)serialise in the scenario format's shape.
//!
//! Nothing here knows about files or logs: output goes through [`hybrid_core::Observer`]s, and
//! [`Snapshotter`] gives flat samples for whoever records them.
//!
//! # Example: a point-mass run
//!
//! ```
//! use controllers::{run, HybridController, Mode, OutcomeParams, PointMassEsc, PointMassParams};
//! use controllers::{Setting, Signal, Vec2};
//! use hybrid_core::{Integrator, SimConfig};
//!
//! let params = PointMassParams { k: 0.02, ..Default::default() }; // ten times Table A.1's rate
//! let h = std::f64::consts::TAU / params.omega / 32.0; // 32 RK4 steps per dither period
//! let sim = SimConfig::new(200.0, Integrator::Rk4 { h });
//! let law = PointMassEsc::new(params, &sim.integrator)?;
//! let setting = Setting::new(Signal::default(), vec![]); // source at (3, 0), no obstacles
//! let ctrl = HybridController::new(law, setting, Vec2::new(-0.5, 0.5), Mode::Below)?;
//! let (outcome, _) = run::<4, _, _>(&ctrl, &sim, &OutcomeParams::default(), &mut ())?;
//! assert!(outcome.converged, "{outcome:?}");
//! # Ok::<(), controllers::ParamError>(())
//! ```

// Unsafe code lives only where a kernel enters vector code (lanes.rs), each block with its SAFETY
// argument; a function whose safety rests on a processor check takes the check's proof
// (`lanes::Avx2`).
#![deny(unsafe_op_in_unsafe_fn, clippy::undocumented_unsafe_blocks)]

mod barrier;
mod columns;
mod controller;
mod des;
mod dither;
mod elementary;
mod environment;
mod expr;
mod geometry;
mod lanes;
mod logic;
mod measurement;
mod motion;
mod outcome;
mod perturbation;
mod point_mass;
#[cfg(feature = "serde")]
pub mod point_serde;
mod run;
mod sampling;
mod setting;
pub mod signal;
mod snapshot;
pub mod space;
mod unicycle;
mod work;

pub use barrier::{barrier, thesis_distance, wedge_distance, Barrier, DistanceKind};
pub use controller::{FlowLaw, HybridController};
pub use des::{
    check_richness, grid, weights_for_order, with_des_law, Acceleration, BarrierModel, DesError,
    DesLaw, DesParams, PoorData, WithDesLaw, MAX_ORDER,
};
pub use dither::{Dither, PhaseNoise, MAX_NOISE_POINTS};
pub use environment::{Body, Obstacle, DEFAULT_RADIUS, MAX_CHORDS, MAX_POSITION};
pub use expr::{Expr, ExprError};
pub use geometry::Vec2;
pub use hybrid_core::ParamError;
pub use logic::{Detection, Hysteresis, JumpKind, Logic, Mode, ObstacleId, Sensor, SensorMode};
pub use motion::{Motion, Polyline};
pub use outcome::{JumpCounts, Outcome, OutcomeObserver, OutcomeParams, Status};
pub use perturbation::{Entry, Perturbation, Shape};
pub use point_mass::{PointMassEsc, PointMassParams, StochasticPointMassEsc};
pub use run::{run, run_lockstep, Judged, LockstepResult, LockstepRun};
pub use sampling::{gaussian, Held, Limits, Sampling};
pub use setting::{Localization, Setting};
pub use signal::{Field, Signal, DEFAULT_TARGET};
pub use snapshot::{Snapshot, Snapshotter, SpaceSnapshotter, TakeSnapshot, MAX_EXTRA};
pub use unicycle::{StochasticUnicycleEsc, UnicycleEsc, UnicycleParams, DEFAULT_HEADING};
pub use work::{Work, SAMPLE_STEPS};

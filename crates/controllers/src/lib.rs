//! `controllers`: the vehicles, extremum-seeking laws and obstacle logic of hsim.
//!
//! Every controller shares one implementation of the sensing, obstacle memory and mode switching
//! of MODEL.md sections 3 to 5 ([`Setting`], [`Logic`]); only the flow map differs, supplied by a
//! [`FlowLaw`]. [`HybridController`] joins the two into a [`hybrid_core::HybridSystem`], and
//! [`run`] simulates it and reports the outcome of MODEL.md section 7.
//!
//! Nothing here knows about files or logs: output goes through [`hybrid_core::Observer`]s.

mod barrier;
mod des;
mod dither;
mod environment;
mod logic;
mod outcome;
mod perturbation;
mod point_mass;
mod system;
mod unicycle;

pub use barrier::{barrier, wedge_distance, Barrier, DistanceKind};
pub use des::{
    check_richness, weights_for_order, BarrierModel, DesLaw, DesParams, PoorData, MAX_ORDER,
};
pub use dither::Dither;
pub use environment::{Obstacle, Signal};
pub use logic::{Detection, Hysteresis, JumpKind, Logic, Sensor, SensorMode};
pub use outcome::{JumpCounts, Outcome, OutcomeObserver, OutcomeParams, Status};
pub use perturbation::{Entry, Perturbation, Window};
pub use point_mass::PointMassEsc;
pub use system::{run, FlowLaw, HybridController, Localization, Setting};
pub use unicycle::UnicycleEsc;

/// A point or vector of the plane.
pub type Vec2 = nalgebra::Vector2<f64>;

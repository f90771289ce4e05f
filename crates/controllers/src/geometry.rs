//! The plane and the state space: the two aliases every module of the crate uses.

/// A point or vector of the plane.
pub type Vec2 = nalgebra::Vector2<f64>;

/// A continuous state in R^N (the engine's, re-exported here so that the crate's modules take
/// both aliases from one place).
pub use hybrid_core::State;

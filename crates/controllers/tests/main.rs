//! The integration tests of the controllers crate, one module a file, built as one test binary:
//! linked and optimised once, where a binary for each file took the release profile's
//! whole-program optimisation once for each.

mod common;

mod des;
mod lockstep;
mod moving;
mod point_mass;
mod quiet;
mod sampling;
mod smooth_vs_hybrid;
mod space;
mod space_des;
mod space_moving;
mod space_unicycle;
mod stochastic;
mod unicycle;

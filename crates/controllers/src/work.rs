//! What a run costs, counted before it runs (docs/scenario-format.md, "Limits on work"): its
//! integrator steps and its controller samples, in the unit of `integrator.max_steps`, a point
//! mass's RK4 step. (A log's samples, at most one a step, have their own bound in hsim.)

use crate::Sampling;
use hybrid_core::param::ParamError;
use hybrid_core::{Integrator, SimConfig};

/// What one controller sample costs in integrator steps: the step it cuts, its location by
/// bisection and the jump (about 38,000 instructions against about 800 for a point mass's RK4
/// step, and about 4 us of wall time).
pub const SAMPLE_STEPS: f64 = 64.0;

/// The work of a run, each source counted on its own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Work {
    /// Integrator steps: the span over the RK4 step, or over dopri5's largest step (a lower
    /// bound, [`SimConfig::planned_steps`]).
    pub steps: f64,
    /// Samples of sampled-data control: rate x span + 1, each a jump at its instant.
    pub samples: f64,
}

impl Work {
    /// The work of a run under `sim`, with sampled-data control `sampling` if any.
    pub fn plan(sim: &SimConfig, sampling: Option<&Sampling>) -> Self {
        let span = sim.t_final - sim.t0;
        Self {
            steps: sim.planned_steps(),
            samples: sampling.map_or(0.0, |s| (s.rate * span).floor() + 1.0),
        }
    }

    /// Everything, in integrator steps.
    pub fn total(&self) -> f64 {
        self.steps + SAMPLE_STEPS * self.samples
    }

    /// At most `sim.max_steps` (a NaN total is refused too); an error names the larger source:
    /// `t_final` for the steps, `sampling.rate` for the samples.
    pub fn check(&self, sim: &SimConfig) -> Result<(), ParamError> {
        let total = self.total();
        if total <= sim.max_steps as f64 {
            return Ok(());
        }
        let key = match SAMPLE_STEPS * self.samples > self.steps {
            true => "sampling.rate",
            false => "t_final",
        };
        let m = format!(
            "the run needs about {total:.3e} integrator steps of work, more than \
             integrator.max_steps = {}: {}; lower {key}, or if that is intended, raise \
             integrator.max_steps",
            sim.max_steps,
            self.parts(sim)
        );
        Err(ParamError::new(key, m))
    }

    /// The sources of work in words.
    fn parts(&self, sim: &SimConfig) -> String {
        let bound = match sim.integrator {
            Integrator::Rk4 { .. } => "t_final / step",
            Integrator::Dopri5(_) => "at least t_final / max_step",
        };
        let mut s = format!("{:.3e} steps ({bound})", self.steps);
        if self.samples > 0.0 {
            s += &format!(
                ", {:.3e} controller samples (sampling.rate x t_final, {SAMPLE_STEPS} steps \
                 each)",
                self.samples
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_source_of_work_counts_and_the_larger_is_named() {
        let sim = SimConfig::new(20.0, Integrator::Rk4 { h: 1e-3 });
        let alone = Work::plan(&sim, None);
        assert_eq!(alone.total(), 20_000.0);
        alone.check(&sim).unwrap();
        // 1 MHz over 20 s: 2e7 samples, about 1.3e9 steps of work.
        let fast = Sampling {
            rate: 1e6,
            j_noise: 0.0,
            range_noise: 0.0,
            seed: 0,
        };
        let w = Work::plan(&sim, Some(&fast));
        assert_eq!(w.samples, 2e7 + 1.0);
        assert_eq!(w.check(&sim).unwrap_err().field, "sampling.rate");
        let longer = SimConfig::new(2e6, Integrator::Rk4 { h: 1e-3 });
        let steps = Work::plan(&longer, Some(&Sampling { rate: 1e-3, ..fast }));
        assert_eq!(steps.check(&longer).unwrap_err().field, "t_final");
    }
}

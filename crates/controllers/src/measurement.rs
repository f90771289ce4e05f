//! What the controller measures (docs/model.md §4, (4.1); §5, (5.5); §6.5, (6.10)): the
//! localization function J_q and the signal J as the perturbation lets the controller see them,
//! the perturbation's velocity, and the samples of sampled-data control.
//!
//! The perturbation itself is [`crate::Perturbation`] (perturbation.rs) and the sampling
//! schedule and noise [`crate::Sampling`] (sampling.rs); this module joins them to the setting.

use crate::geometry::Vec2;
use crate::{
    barrier, Entry, Held, Localization, Logic, Mode, Obstacle, ObstacleId, Sampling, Setting,
};

impl Setting {
    /// The stored obstacle of `logic`.
    #[inline]
    pub fn stored(&self, logic: &Logic) -> Option<&Obstacle> {
        logic.stored.map(|ObstacleId(i)| &self.obstacles[i])
    }

    /// The localization function J_q(x) = J(x) + [p >= 1] B(d_q(x; r)) (docs/model.md §4,
    /// (4.1)), as the controller measures it at time t from the vehicle's position x: at the
    /// point the perturbation moves x to, plus what it adds to the output (docs/model.md §5,
    /// (5.5)).
    #[inline(always)]
    pub fn localization(&self, t: f64, x: &Vec2, q: Mode, logic: &Logic) -> f64 {
        self.measured(t, x, |m| self.localization_at(t, m, q, logic))
    }

    /// The signal J alone as the controller measures it at time t from x (docs/model.md §5).
    #[inline(always)]
    pub fn signal_measured(&self, t: f64, x: &Vec2) -> f64 {
        self.measured(t, x, |m| self.signal.value(t, m))
    }

    /// `value` as the controller measures it at time t from x, by the perturbation's entry
    /// point (5.5): at x, at x +- e, or at x with e added to the output. Where e does not enter
    /// the measurement nothing is added (not even 0.0), so that the hot loop does no extra work.
    #[inline(always)]
    fn measured(&self, t: f64, x: &Vec2, value: impl Fn(&Vec2) -> f64) -> f64 {
        let p = &self.perturbation;
        match p.enters {
            Entry::Velocity => value(x),
            Entry::Output => value(x) + p.output(t, x),
            Entry::Measurement | Entry::MeasurementMinus => value(&p.measured_at(t, x)),
        }
    }

    /// What an extremum-seeking law sees at the vehicle's position `x`: J_q(x) (measured where
    /// the perturbation says) and the perturbation e subtracted from its velocity (docs/model.md
    /// §5).
    #[inline(always)]
    pub fn measure(&self, t: f64, x: &Vec2, logic: &Logic) -> (f64, Vec2) {
        (
            self.localization(t, x, logic.q, logic),
            self.perturbation.velocity(t, x),
        )
    }

    /// J_q at the point `m` itself at time t, with no perturbation (used for recorded data).
    #[inline]
    pub fn localization_at(&self, t: f64, m: &Vec2, q: Mode, logic: &Logic) -> f64 {
        // Nothing stored: J itself, not J + 0 (the same number, as no signal gives -0, but one
        // dependent add less on the stage's path).
        let j = self.signal.value(t, m);
        match self.stored(logic) {
            Some(o) => j + self.stored_barrier(t, m, q, o),
            None => j,
        }
    }

    /// The barrier part [p >= 1] B(d_q(m; r)) of the localization function at `m`: the wedge of
    /// mode q (hybrid) or the radial barrier (smooth). The controller builds it itself from the
    /// stored obstacle, so it is known exactly; a moving obstacle is taken where it is at time t.
    #[inline(always)]
    pub fn barrier_term(&self, t: f64, m: &Vec2, q: Mode, logic: &Logic) -> f64 {
        // Nothing stored: 0, inline, without the frame of the barrier's own code.
        match self.stored(logic) {
            Some(o) => self.stored_barrier(t, m, q, o),
            None => 0.0,
        }
    }

    /// The barrier of the stored obstacle `o` at `m`.
    #[inline(never)]
    fn stored_barrier(&self, t: f64, m: &Vec2, q: Mode, o: &Obstacle) -> f64 {
        match self.localization {
            Localization::Hybrid => self.barrier.value(m, &o.position(t), q),
            Localization::Smooth => barrier(o.clearance(t, m), self.barrier.rho),
        }
    }

    /// J_q as the sampled controller measured it at its last sample `h` (docs/model.md (6.10)):
    /// the noisy J at x(t_k) and the barrier from where its range sensor saw the obstacles.
    pub fn held_localization(&self, h: &Held, q: Mode, logic: &Logic) -> f64 {
        h.j + self.barrier_term(h.t, &h.sensed, q, logic)
    }

    /// What a sampled law sees between samples, as [`Setting::measure`] in continuous time:
    /// J_q as held at its last sample `h`, and the perturbation's velocity at (t, x) (the
    /// environment's, not sampled).
    pub fn held_measure(&self, t: f64, x: &Vec2, logic: &Logic, h: &Held) -> (f64, Vec2) {
        (
            self.held_localization(h, logic.q, logic),
            self.perturbation.velocity(t, x),
        )
    }

    /// The sample k of a vehicle at x (its command is the law's, filled in by the caller).
    pub fn sample(&self, sampling: &Sampling, k: u64, x: &Vec2) -> Held {
        let t = sampling.time(k);
        Held {
            k,
            t,
            sensed: x + sampling.range_noise_at(k),
            j: self.signal_measured(t, x) + sampling.j_noise_at(k),
            u: Vec2::zeros(),
        }
    }
}

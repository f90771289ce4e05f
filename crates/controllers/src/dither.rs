//! The dither (sin wt, cos wt) of the extremum-seeking laws, without a sin or cos per stage.

use crate::gaussian;
use hybrid_core::param::{non_negative, positive, ParamError};
use hybrid_core::Integrator;
use std::f64::consts::TAU;

/// sin(wt) and cos(wt). With a fixed-step integrator whose stages fall on multiples of
/// period / `points`, the values come from a table computed once (exact to the last bit of the
/// library's sin and cos); any other t computes them, with the phase first reduced to [0, 2 pi)
/// so that long runs stay on the library's fast path.
#[derive(Debug, Clone, PartialEq)]
pub struct Dither {
    omega: f64,
    quantum: f64,
    inv_quantum: f64,
    /// How far from a grid point a time may be and still read the table: 1e-6 of the spacing.
    tolerance: f64,
    inv_len: f64,
    /// The table's length less one when it is a power of two (an index modulo it is a mask).
    mask: Option<i64>,
    table: Vec<(f64, f64)>,
}

/// Brownian phase noise (docs/model.md §6.6, (6.12)): sigma B(t), with the standard Brownian
/// motion B drawn on a grid of spacing dt from (seed, k) and joined by straight lines.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseNoise {
    sigma: f64,
    inv_dt: f64,
    path: Vec<f64>,
}

/// Most grid points of a phase-noise path (32 MB of f64).
pub const MAX_NOISE_POINTS: usize = 1 << 22;

impl PhaseNoise {
    /// sigma B(t) for t in [0, t_final] on a grid of spacing `dt` (widened so that the path has
    /// at most [`MAX_NOISE_POINTS`] points); None for sigma = 0 (the sinusoid, to the bit).
    pub fn new(sigma: f64, seed: u64, t_final: f64, dt: f64) -> Result<Option<Self>, ParamError> {
        non_negative("phase_noise", sigma)?;
        positive("t_final", t_final)?;
        positive("dt", dt)?;
        if sigma == 0.0 {
            return Ok(None);
        }
        let dt = dt.max(t_final / (MAX_NOISE_POINTS - 2) as f64);
        let n = (t_final / dt).ceil() as usize + 2;
        let step = dt.sqrt();
        let mut path = Vec::with_capacity(n);
        let mut b = 0.0;
        for k in 0..n {
            path.push(b);
            b += step * gaussian(seed, k as u64, 3);
        }
        Ok(Some(Self {
            sigma,
            inv_dt: 1.0 / dt,
            path,
        }))
    }

    /// The grid spacing (s).
    pub fn dt(&self) -> f64 {
        1.0 / self.inv_dt
    }

    /// sin and cos of the phase w t + sigma B(t) (6.12), with w t first reduced to [0, 2 pi).
    #[inline]
    pub fn sin_cos(&self, omega: f64, t: f64) -> (f64, f64) {
        let phase = omega * t;
        (phase - TAU * (phase / TAU).floor() + self.at(t)).sin_cos()
    }

    /// The phase w t + sigma B(t) itself, unreduced (the stochastic unicycle's heading turns
    /// at a fraction of it).
    #[inline]
    pub fn phase(&self, omega: f64, t: f64) -> f64 {
        omega * t + self.at(t)
    }

    /// sigma B(t), linear between grid points (held at the last point beyond t_final).
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        let u = (t.max(0.0) * self.inv_dt).min((self.path.len() - 1) as f64);
        let k = (u as usize).min(self.path.len() - 2);
        let f = u - k as f64;
        self.sigma * (self.path[k] + f * (self.path[k + 1] - self.path[k]))
    }
}

impl Dither {
    /// Whether `other` gives the same values at every t: the same frequency and table.
    #[inline]
    pub fn same_as(&self, other: &Dither) -> bool {
        self.omega == other.omega && self.table.len() == other.table.len()
    }

    /// A dither of frequency `omega` (rad/s) with a table of `points` values per period (0: no
    /// table). For RK4 at s steps per period, the stages fall on multiples of period / (2 s).
    pub fn new(omega: f64, points: usize) -> Self {
        let period = TAU / omega;
        let quantum = if points > 0 {
            period / points as f64
        } else {
            period
        };
        let table = (0..points)
            .map(|k| (TAU * k as f64 / points as f64).sin_cos())
            .collect();
        Self {
            omega,
            quantum,
            inv_quantum: 1.0 / quantum,
            tolerance: 1e-6 * quantum,
            inv_len: 1.0 / points.max(1) as f64,
            mask: points.is_power_of_two().then(|| points as i64 - 1),
            table,
        }
    }

    /// A dither of frequency `omega` tabulated for `integrator`: with RK4 at a step that divides
    /// the period into a whole number s of steps, the stages fall on multiples of period / (2 s)
    /// and a table of 2 s values serves them; otherwise (or above 10^6 points) no table.
    pub fn for_integrator(omega: f64, integrator: &Integrator) -> Self {
        let points = match integrator {
            Integrator::Rk4 { h } if *h > 0.0 => 2.0 * TAU / omega / h,
            _ => 0.0,
        };
        let whole = (1.0..=1e6).contains(&points) && (points - points.round()).abs() < 1e-9;
        Self::new(omega, if whole { points.round() as usize } else { 0 })
    }

    /// Frequency w (rad/s).
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// (sin wt, cos wt).
    #[inline]
    pub fn sin_cos(&self, t: f64) -> (f64, f64) {
        match self.grid_index(t).and_then(|k| self.tabulated(k)) {
            Some(v) => v,
            None => self.computed(t),
        }
    }

    /// (sin wt, cos wt) and t's grid index, as [`Dither::sin_cos`] gives them, where t is
    /// expected at the grid index `guess` (the next stage of a step on the grid): the table's
    /// value there if t is within the grid's tolerance of it (then `guess` is the index
    /// [`Dither::grid_index`] finds), otherwise [`Dither::sin_cos`] itself.
    #[inline(always)]
    pub(crate) fn sin_cos_near(&self, t: f64, guess: i64) -> ((f64, f64), Option<i64>) {
        let near = t >= 0.0 && (t - guess as f64 * self.quantum).abs() <= self.tolerance;
        if let Some(v) = near.then(|| self.tabulated(guess)).flatten() {
            return (v, Some(guess));
        }
        let k = self.grid_index(t);
        match k.and_then(|k| self.tabulated(k)) {
            Some(v) => (v, k),
            None => (self.computed(t), None),
        }
    }

    /// [`Dither::sin_cos`] with t's grid index, where t has one.
    #[inline(always)]
    pub(crate) fn sin_cos_indexed(&self, t: f64) -> ((f64, f64), Option<i64>) {
        let k = self.grid_index(t);
        match k.and_then(|k| self.tabulated(k)) {
            Some(v) => (v, k),
            None => (self.computed(t), None),
        }
    }

    /// The index k of t on the table's grid (t = k period / points to a millionth of the
    /// spacing), or None without a table, before 0 or off the grid. Through i64, which x86-64
    /// converts in one instruction each way (u64 takes a dozen), and with a cast rather than
    /// round() (a library call on baseline x86-64).
    #[inline(always)]
    pub(crate) fn grid_index(&self, t: f64) -> Option<i64> {
        if self.table.is_empty() || t < 0.0 {
            return None;
        }
        let k = (t * self.inv_quantum + 0.5) as i64;
        ((t - k as f64 * self.quantum).abs() <= self.tolerance).then_some(k)
    }

    /// The table's value at grid index k >= 0 (k modulo the table's length: a mask for a power
    /// of two, otherwise without %, a division).
    #[inline(always)]
    pub(crate) fn tabulated(&self, k: i64) -> Option<(f64, f64)> {
        if let Some(m) = self.mask {
            return self.table.get((k & m) as usize).copied();
        }
        let n = self.table.len() as i64;
        let mut i = k - (k as f64 * self.inv_len) as i64 * n;
        if i >= n {
            i -= n;
        } else if i < 0 {
            i += n;
        }
        self.table.get(i as usize).copied()
    }

    /// sin and cos of w t computed, the phase first reduced to [0, 2 pi). Out of line and cold:
    /// inlined beside a table lookup, the compiler may evaluate it on every call and then
    /// choose (the intrinsics have no side effects), which costs what the table saves.
    #[cold]
    #[inline(never)]
    pub(crate) fn computed(&self, t: f64) -> (f64, f64) {
        let phase = self.omega * t;
        (phase - TAU * (phase / TAU).floor()).sin_cos()
    }

    /// Whether `other` has a table on the same grid, so that one [`Dither::grid_index`] serves
    /// both.
    #[inline]
    pub(crate) fn same_grid(&self, other: &Dither) -> bool {
        !self.table.is_empty() && !other.table.is_empty() && self.quantum == other.quantum
    }

    /// The same grid with every tabulated (sin, cos) mapped by `f` (for example an angle added
    /// by the angle sum, so that the sum is taken once per point rather than once per stage).
    pub(crate) fn map_table(&self, f: impl Fn((f64, f64)) -> (f64, f64)) -> Dither {
        Dither {
            table: self.table.iter().map(|&v| f(v)).collect(),
            ..self.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_phase_noise_is_a_brownian_path_by_seed() {
        let dt = 1e-3;
        let n = PhaseNoise::new(2.0, 9, 100.0, dt).unwrap().unwrap();
        assert_eq!(n.at(0.0), 0.0);
        // Increments over dt: mean 0, variance sigma^2 dt.
        let inc: Vec<f64> = (0..100_000)
            .map(|k| n.at((k + 1) as f64 * dt) - n.at(k as f64 * dt))
            .collect();
        let mean = inc.iter().sum::<f64>() / inc.len() as f64;
        let var = inc.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / inc.len() as f64;
        assert!(
            mean.abs() < 5e-4 && (var / (4.0 * dt) - 1.0).abs() < 0.02,
            "{mean} {var}"
        );
        // Linear between grid points; the same seed, the same path; another, another.
        let mid = n.at(10.5 * dt);
        assert!((mid - 0.5 * (n.at(10.0 * dt) + n.at(11.0 * dt))).abs() < 1e-12);
        let again = PhaseNoise::new(2.0, 9, 100.0, dt).unwrap().unwrap();
        assert_eq!(again, n);
        let other = PhaseNoise::new(2.0, 10, 100.0, dt).unwrap().unwrap();
        assert_ne!(other.at(50.0), n.at(50.0));
        // sigma = 0 is the sinusoid itself.
        assert!(PhaseNoise::new(0.0, 9, 100.0, dt).unwrap().is_none());
        // A long run at a fine step is held to the cap.
        let big = PhaseNoise::new(1.0, 1, 2500.0, 1e-5).unwrap().unwrap();
        assert!(big.path.len() <= MAX_NOISE_POINTS && big.dt() > 1e-5);
    }

    #[test]
    fn table_and_direct_values_agree() {
        let d = Dither::new(1000.0, 64);
        let plain = Dither::new(1000.0, 0);
        let h = TAU / 1000.0 / 32.0;
        for n in [0u64, 1, 2, 31, 32, 63, 64, 1_000_001, 12_732_000] {
            for t in [n as f64 * h, n as f64 * h + 0.5 * h] {
                let (s, c) = d.sin_cos(t);
                let (ps, pc) = plain.sin_cos(t);
                let (es, ec) = (1000.0 * t).sin_cos();
                assert!((s - es).abs() < 1e-8 && (c - ec).abs() < 1e-8, "t = {t}");
                assert!((ps - es).abs() < 1e-8 && (pc - ec).abs() < 1e-8, "t = {t}");
            }
        }
        // Off the grid: computed.
        let t = 0.123456789;
        let (s, c) = d.sin_cos(t);
        assert!((s - (1000.0 * t).sin()).abs() < 1e-12 && (c - (1000.0 * t).cos()).abs() < 1e-12);
    }
}

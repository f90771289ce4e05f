//! The dither (sin wt, cos wt) of the extremum-seeking laws, without a sin or cos per stage.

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
    inv_len: f64,
    table: Vec<(f64, f64)>,
}

impl Dither {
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
            inv_len: 1.0 / points.max(1) as f64,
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
        if !self.table.is_empty() && t >= 0.0 {
            // Nearest table point, with casts rather than round() and % (library calls and a
            // division on baseline x86-64).
            let k = (t * self.inv_quantum + 0.5) as u64;
            if (t - k as f64 * self.quantum).abs() <= 1e-6 * self.quantum {
                let n = self.table.len() as u64;
                let mut i = k - (k as f64 * self.inv_len) as u64 * n;
                if i >= n {
                    i -= n;
                }
                return self.table[i as usize];
            }
        }
        let phase = self.omega * t;
        (phase - TAU * (phase / TAU).floor()).sin_cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

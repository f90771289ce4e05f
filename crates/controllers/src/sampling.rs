//! A real robot's limits and sampled-data control (docs/model.md §6.5, (6.9)-(6.11)): saturation
//! of the commanded velocity and turn rate, a controller and sensor that run at a rate f_s with a
//! zero-order hold in between, and seeded Gaussian noise on what the sensors report.

use crate::geometry::Vec2;
use hybrid_core::param::{non_negative, positive, ParamError};

/// Saturation of the vehicle's commands (6.9). None: no limit (the default, the thesis).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Limits {
    /// Largest speed (m/s): the point mass's |velocity|, the unicycle's |forward speed|.
    pub max_speed: Option<f64>,
    /// Largest turn rate (rad/s), the unicycle only.
    pub max_turn_rate: Option<f64>,
}

impl Limits {
    /// Every limit given finite and > 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        if let Some(v) = self.max_speed {
            positive("max_speed", v)?;
        }
        if let Some(w) = self.max_turn_rate {
            positive("max_turn_rate", w)?;
        }
        Ok(())
    }

    /// `v` scaled down to |v| <= max_speed (direction kept).
    pub fn velocity(&self, v: Vec2) -> Vec2 {
        match self.max_speed {
            Some(m) if v.norm_squared() > m * m => v * (m / v.norm()),
            _ => v,
        }
    }

    /// `u` clamped to [-max_speed, max_speed].
    pub fn speed(&self, u: f64) -> f64 {
        match self.max_speed {
            Some(m) => u.clamp(-m, m),
            None => u,
        }
    }

    /// The turn rate `w` clamped to [-max_turn_rate, max_turn_rate].
    pub fn turn_rate(&self, w: f64) -> f64 {
        match self.max_turn_rate {
            Some(m) => w.clamp(-m, m),
            None => w,
        }
    }
}

/// Sampled-data control (6.10): the controller and its sensors run at `rate` Hz; the vehicle
/// holds the last command in between. Noise (6.11) is drawn once per sample from `seed`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Sampling {
    /// f_s (Hz), > 0.
    pub rate: f64,
    /// Standard deviation of the additive Gaussian noise on J (default 0).
    #[cfg_attr(feature = "serde", serde(default))]
    pub j_noise: f64,
    /// Standard deviation (m) of the error of the position the range sensor measures the
    /// obstacles from, per axis (default 0).
    #[cfg_attr(feature = "serde", serde(default))]
    pub range_noise: f64,
    /// Seed of the noise (default 0).
    #[cfg_attr(feature = "serde", serde(default))]
    pub seed: u64,
}

impl Sampling {
    /// rate > 0, noise levels >= 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("rate", self.rate)?;
        non_negative("j_noise", self.j_noise)?;
        non_negative("range_noise", self.range_noise)
    }

    /// t_k = k / f_s.
    #[inline]
    pub fn time(&self, k: u64) -> f64 {
        k as f64 / self.rate
    }

    /// The noise on J at sample k.
    pub fn j_noise_at(&self, k: u64) -> f64 {
        if self.j_noise == 0.0 {
            return 0.0;
        }
        self.j_noise * gaussian(self.seed, k, 0)
    }

    /// The error of the range sensor's position at sample k.
    pub fn range_noise_at(&self, k: u64) -> Vec2 {
        if self.range_noise == 0.0 {
            return Vec2::zeros();
        }
        Vec2::new(gaussian(self.seed, k, 1), gaussian(self.seed, k, 2)) * self.range_noise
    }
}

/// What the controller holds from sample k to sample k + 1 (6.10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Held {
    /// The sample's index k.
    pub k: u64,
    /// t_k.
    pub t: f64,
    /// Where the range sensor measured the obstacles from: x(t_k) plus its error.
    pub sensed: Vec2,
    /// J at x(t_k) plus its noise.
    pub j: f64,
    /// The command the vehicle holds (the point mass's velocity; the unicycle's forward speed
    /// in the first component).
    pub u: Vec2,
}

/// A standard normal number that depends only on (seed, k, channel): SplitMix64's finaliser on
/// the three, then Box-Muller. Counter-based, so a sample's noise does not depend on how many
/// were drawn before it (or on the thread that runs the scenario).
pub fn gaussian(seed: u64, k: u64, channel: u64) -> f64 {
    let mix = |mut z: u64| {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    let base = mix(mix(seed) ^ k.wrapping_mul(0xD1B5_4A32_D192_ED03) ^ (channel << 56));
    let unit = |z: u64| ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let (u1, u2) = (unit(base), unit(mix(base)));
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_noise_is_standard_normal_and_reproducible() {
        let n = 200_000u64;
        let xs: Vec<f64> = (0..n).map(|k| gaussian(7, k, 0)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        // Standard errors: 1/sqrt(n) = 0.0022 for the mean, about 0.0032 for the variance.
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.015, "variance {var}");
        let within = xs.iter().filter(|x| x.abs() < 1.0).count() as f64 / n as f64;
        assert!((within - 0.6827).abs() < 0.005, "P(|x| < 1) = {within}");
        // The same (seed, k, channel), the same number; another seed or channel, another.
        assert_eq!(gaussian(7, 12345, 0), xs[12345]);
        assert_ne!(gaussian(8, 12345, 0), xs[12345]);
        assert_ne!(gaussian(7, 12345, 1), xs[12345]);
        // Neighbouring samples are uncorrelated.
        let lag: f64 = xs.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / n as f64;
        assert!(lag.abs() < 0.01, "lag-1 correlation {lag}");
    }

    #[test]
    fn saturation_keeps_the_direction_and_the_limit() {
        let l = Limits {
            max_speed: Some(0.22),
            max_turn_rate: Some(2.84),
        };
        let v = l.velocity(Vec2::new(3.0, 4.0));
        assert!((v.norm() - 0.22).abs() < 1e-15 && (v[1] / v[0] - 4.0 / 3.0).abs() < 1e-12);
        assert_eq!(l.velocity(Vec2::new(0.1, 0.1)), Vec2::new(0.1, 0.1));
        assert_eq!((l.speed(-5.0), l.speed(0.1)), (-0.22, 0.1));
        assert_eq!((l.turn_rate(125.0), l.turn_rate(-1.0)), (2.84, -1.0));
        let none = Limits::default();
        assert_eq!(none.velocity(Vec2::new(30.0, 40.0)), Vec2::new(30.0, 40.0));
    }
}

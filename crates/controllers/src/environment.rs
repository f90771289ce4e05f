use crate::Vec2;

/// The signal J to be minimised (MODEL.md section 2), measured only at the vehicle's position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Signal {
    /// J(x) = |x - x*|^2.
    Quadratic {
        /// The source x*.
        target: Vec2,
    },
    /// J(x) = A (1 - exp(-|x - x*|^2 / (2 s^2))).
    Gaussian {
        /// The source x*.
        target: Vec2,
        /// A > 0.
        amplitude: f64,
        /// s > 0.
        width: f64,
    },
}

impl Signal {
    /// The source x*.
    pub fn target(&self) -> Vec2 {
        match *self {
            Signal::Quadratic { target } | Signal::Gaussian { target, .. } => target,
        }
    }

    /// J(x) >= 0.
    #[inline]
    pub fn value(&self, x: &Vec2) -> f64 {
        match *self {
            Signal::Quadratic { target } => (x - target).norm_squared(),
            Signal::Gaussian {
                target,
                amplitude,
                width,
            } => amplitude * (1.0 - (-(x - target).norm_squared() / (2.0 * width * width)).exp()),
        }
    }
}

/// A disc the vehicle must not enter: centre r_i and radius b_i.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle {
    /// Centre r_i.
    pub center: Vec2,
    /// Radius b_i > 0.
    pub radius: f64,
}

impl Obstacle {
    /// Signed distance from `x` to the obstacle's surface (negative inside).
    #[inline]
    pub fn clearance(&self, x: &Vec2) -> f64 {
        (x - self.center).norm() - self.radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signals_vanish_at_the_target_and_are_positive_elsewhere() {
        let t = Vec2::new(3.0, 0.0);
        let q = Signal::Quadratic { target: t };
        let g = Signal::Gaussian {
            target: t,
            amplitude: 2.0,
            width: 0.5,
        };
        assert_eq!(q.value(&t), 0.0);
        assert_eq!(g.value(&t), 0.0);
        let x = Vec2::new(1.0, 1.0);
        assert!((q.value(&x) - 5.0).abs() < 1e-15);
        let want = 2.0 * (1.0 - (-5.0f64 / 0.5).exp());
        assert!((g.value(&x) - want).abs() < 1e-15);
    }
}

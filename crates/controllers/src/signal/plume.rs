//! The steady plume of a point source in a uniform wind (docs/model.md §2.3, (2.6)): the
//! solution of the two-dimensional advection-diffusion equation
//! u dc/dxi = K (d^2c/dxi^2 + d^2c/deta^2) + Q delta(x - s) (Carslaw and Jaeger, *Conduction of
//! Heat in Solids*, §10.5; the plume model of infotaxis, Vergassola, Villermaux and Shraiman,
//! Nature 445, 2007):
//!
//! c(x) = Q / (2 pi K) exp(u xi / (2K)) K0(u rho / (2K)),
//!
//! xi the distance downwind of the source s, K0 the modified Bessel function of the second kind
//! and rho = sqrt(|x - s|^2 + r0^2) its distance regularised by the source's radius r0, so that
//! c and its gradient are finite everywhere.

use crate::elementary::exp;
use crate::geometry::Vec2;
use hybrid_core::param::{finite, positive, ParamError};

/// A plume's parameters (docs/model.md §2.3, (2.6)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plume {
    /// Q > 0: the emission rate.
    pub rate: f64,
    /// u > 0 (m/s): the wind's speed.
    pub speed: f64,
    /// The direction the wind blows toward (rad, from the x1 axis, counter-clockwise).
    pub direction: f64,
    /// K > 0 (m^2/s): the eddy diffusivity.
    pub diffusivity: f64,
    /// r0 > 0 (m): the source's radius.
    pub radius: f64,
}

impl Default for Plume {
    /// Q = 1, u = 0.5 m/s toward +x1, K = 0.1 m^2/s, r0 = 0.05 m.
    fn default() -> Self {
        Self {
            rate: 1.0,
            speed: 0.5,
            direction: 0.0,
            diffusivity: 0.1,
            radius: 0.05,
        }
    }
}

impl Plume {
    /// Every parameter finite; Q, u, K and r0 > 0, and the plume's exponent u r0 / (2K) at
    /// most 1e6 (beyond it the field vanishes off its axis in rounding).
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("rate", self.rate)?;
        positive("wind.speed", self.speed)?;
        finite("wind.direction", &[self.direction])?;
        positive("diffusivity", self.diffusivity)?;
        positive("radius", self.radius)?;
        let a = self.speed * self.radius / (2.0 * self.diffusivity);
        if a > 1e6 {
            let m = format!("u r0 / (2K) = {a:e}: at most 1e6, or the plume is a line");
            return Err(ParamError::new("diffusivity", m));
        }
        Ok(())
    }

    /// The plume's frame, computed once: the unit vector downwind, a = u / (2K), Q / (2 pi K)
    /// and r0^2.
    pub fn frame(&self) -> Frame {
        let (s, c) = self.direction.sin_cos();
        Frame {
            downwind: Vec2::new(c, s),
            a: self.speed / (2.0 * self.diffusivity),
            scale: self.rate / (std::f64::consts::TAU * self.diffusivity),
            r0_sq: self.radius * self.radius,
        }
    }

    /// The concentration c at `d`, the position relative to the source (2.6).
    pub fn concentration(&self, d: &Vec2) -> f64 {
        self.frame().concentration(d)
    }

    /// The largest concentration, on the axis downwind of the source at about u r0^2 / (2K)
    /// (golden-section search: c is unimodal along the axis).
    pub fn peak(&self) -> (f64, f64) {
        let f = self.frame();
        let (w, a, r0) = (f.downwind, f.a, self.radius);
        let on_axis = |xi: f64| f.concentration(&(w * xi));
        let (mut lo, mut hi) = (0.0, 4.0 * r0.max(a * r0 * r0) + r0);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..200 {
            let (m1, m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
            if on_axis(m1) < on_axis(m2) {
                lo = m1;
            } else {
                hi = m2;
            }
        }
        let xi = 0.5 * (lo + hi);
        (xi, on_axis(xi).max(on_axis(0.0)))
    }
}

/// A plume's constants in the form its evaluation uses ([`Plume::frame`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// The unit vector downwind.
    pub downwind: Vec2,
    /// a = u / (2K) (1/m).
    pub a: f64,
    /// Q / (2 pi K).
    pub scale: f64,
    /// r0^2.
    pub r0_sq: f64,
}

impl Frame {
    /// The concentration c at `d`, the position relative to the source (2.6), with one
    /// exponential: near the source (a rho <= 2) as Q/(2 pi K) exp(a xi) K0(a rho), where
    /// a xi <= a rho <= 2; farther as Q/(2 pi K) exp(a (xi - rho)) [exp(a rho) K0(a rho)], both
    /// factors at most 1 and 1.3.
    #[inline]
    pub fn concentration(&self, d: &Vec2) -> f64 {
        let (a, rho) = (self.a, (d.norm_squared() + self.r0_sq).sqrt());
        let xi = d.dot(&self.downwind);
        let z = a * rho;
        match z <= 2.0 {
            true => self.scale * exp(a * xi) * k0_near(z),
            false => self.scale * exp(a * (xi - rho)) * k0_far_scaled(z),
        }
    }
}

/// exp(z) K0(z) for z > 0, by the polynomial approximations 9.8.5 (with 9.8.1 for I0) and 9.8.6
/// of Abramowitz and Stegun (relative error below 2e-7).
#[inline]
pub fn k0_scaled(z: f64) -> f64 {
    match z <= 2.0 {
        true => k0_near(z) * exp(z),
        false => k0_far_scaled(z),
    }
}

/// K0(z) for 0 < z <= 2 (Abramowitz and Stegun 9.8.5, with 9.8.1 for I0).
#[inline]
fn k0_near(z: f64) -> f64 {
    let h = 0.25 * z * z;
    let t = (z / 3.75) * (z / 3.75);
    let i0 = 1.0
        + t * (3.5156229
            + t * (3.0899424
                + t * (1.2067492 + t * (0.2659732 + t * (0.0360768 + t * 0.0045813)))));
    let p = -0.57721566
        + h * (0.42278420
            + h * (0.23069756
                + h * (0.03488590 + h * (0.00262698 + h * (0.00010750 + h * 0.0000074)))));
    -(0.5 * z).ln() * i0 + p
}

/// exp(z) K0(z) for z > 2 (Abramowitz and Stegun 9.8.6): the polynomial in y = 2/z in Estrin's
/// scheme (five dependent operations where Horner's rule takes twelve), divided by sqrt(z) as
/// multiplied by sqrt(y/2), which runs beside the polynomial.
#[inline]
fn k0_far_scaled(z: f64) -> f64 {
    let y = 2.0 / z;
    let (y2, rsqrt) = (y * y, (0.5 * y).sqrt());
    let y4 = y2 * y2;
    let low = (1.25331414 - 0.07832358 * y) + y2 * (0.02189568 - 0.01062446 * y);
    let high = (0.00587872 - 0.00251540 * y) + y2 * 0.00053208;
    (low + y4 * high) * rsqrt
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn k0_matches_tabulated_values() {
        // K0 from Abramowitz and Stegun, Table 9.8 (exp(z) K0(z) at z = 0.5, 1, 2, 5, 10).
        let table = [
            (0.5, 0.924419071 * 0.5f64.exp()),
            (1.0, 1.144463080),
            (2.0, 0.841568215),
            (5.0, 0.547807564),
            (10.0, 0.391631934),
        ];
        for (z, want) in table {
            let got = k0_scaled(z);
            assert!(
                (got / want - 1.0).abs() < 3e-7,
                "z = {z}: {got} against {want}"
            );
        }
        // Both branches meet at z = 2 to the approximations' accuracy.
        let (a, b) = (k0_scaled(2.0), k0_scaled(2.0 + 1e-12));
        assert!((a / b - 1.0).abs() < 4e-7);
    }

    #[test]
    fn the_plume_is_carried_downwind_and_peaks_near_its_source() {
        let p = Plume::default();
        let up = p.concentration(&Vec2::new(-1.0, 0.0));
        let down = p.concentration(&Vec2::new(1.0, 0.0));
        let across = p.concentration(&Vec2::new(1.0, 0.5));
        assert!(down > 100.0 * up, "downwind {down}, upwind {up}");
        assert!(down > across && across > 0.0);
        let (xi, c) = p.peak();
        let a = p.frame().a;
        assert!(
            xi > 0.0 && xi < 2.0 * a * p.radius * p.radius + p.radius,
            "peak at {xi}"
        );
        for d in [Vec2::zeros(), Vec2::new(0.02, 0.01), Vec2::new(0.3, 0.0)] {
            assert!(p.concentration(&d) <= c);
        }
        // Finite at the source itself, with a finite gradient (central differences).
        let e = 1e-6;
        let g = (p.concentration(&Vec2::new(e, 0.0)) - p.concentration(&Vec2::new(-e, 0.0))) / e;
        assert!(c.is_finite() && g.is_finite());
    }
}

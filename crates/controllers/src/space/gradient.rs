//! The exact gradient of the barrier term of J_q in space (docs/model.md §10.8, (10.15)): what a
//! law that adds grad B itself, such as DES (§6.3, item 13 of §8), needs of the prisms of (10.2)
//! or of the smooth baseline's ball.

use super::{Setting3, Vec3};
use crate::barrier::wedge_axis;
use crate::{DistanceKind, Localization, Logic, Mode};
use std::f64::consts::FRAC_1_SQRT_2;

impl Setting3 {
    /// grad_x of [`Setting3::barrier_term`] at (t, x) (10.15): B'(d) grad d with d the distance
    /// of (10.2) about the stored sphere's centre at t (§10.9) (or the clearance to the ball with
    /// the smooth localization). Zero with nothing
    /// stored and where d >= rho; zero also where d <= 0, inside the prism, where B is
    /// infinite and has no gradient (the flow set keeps the vehicle out: J_q is infinite there).
    pub fn barrier_gradient(&self, t: f64, x: &Vec3, logic: &Logic) -> Vec3 {
        let Some(o) = self.stored(logic) else {
            return Vec3::zeros();
        };
        let c = o.center_at(t);
        let (d, grad) = match self.localization {
            Localization::Hybrid => self.prism_distance_gradient(x, logic.q, &c),
            Localization::Smooth => ball_distance_gradient(x, &c, o.radius),
        };
        let rho = self.barrier.rho;
        if d <= 0.0 || d >= rho {
            return Vec3::zeros();
        }
        grad * barrier_slope(d, rho)
    }

    /// d_q of (10.2) and its gradient: the planar distance a of (x1, x2) and the height
    /// s = |x3 - r3| - h out of the slab, d = sqrt(a^2 + s^2) where s > 0, d = a within it.
    fn prism_distance_gradient(&self, x: &Vec3, q: Mode, c: &Vec3) -> (f64, Vec3) {
        let (a, g) = self.planar_distance_gradient(x, q, c);
        let dz = x[2] - c[2];
        let s = dz.abs() - self.barrier.delta * FRAC_1_SQRT_2;
        if s <= 0.0 {
            return (a, Vec3::new(g[0], g[1], 0.0));
        }
        let d = (a * a + s * s).sqrt();
        let g = Vec3::new(a * g[0], a * g[1], s * dz.signum()) / d;
        (d, g)
    }

    /// The plane's d_q^W of (x1, x2) about the centre's (c1, c2), exact (4.2) or the thesis's
    /// (4.3), and its gradient in (x1, x2).
    fn planar_distance_gradient(&self, x: &Vec3, q: Mode, c: &Vec3) -> (f64, [f64; 2]) {
        let b = &self.barrier;
        let u = x[0] - c[0];
        match b.distance {
            DistanceKind::Wedge => {
                let (r2, delta) = (c[1], b.delta);
                let v = wedge_axis(x[1], r2 - delta, r2 + delta, q);
                wedge_uv_gradient(u, v, axis_sign(q))
            }
            DistanceKind::Thesis => {
                let dy = x[1] - c[1];
                thesis_gradient(u, dy, b.ds.unwrap_or(b.delta), q)
            }
        }
    }
}

/// dv/dx2 of the wedge's axis offset v: +1 for W_1, -1 for W_2 ([`wedge_axis`]).
fn axis_sign(q: Mode) -> f64 {
    match q {
        Mode::Below => 1.0,
        Mode::Above => -1.0,
    }
}

/// (4.2) from the offsets (u, v) and its gradient in (x1, x2), with dv/dx2 = `sv`: 0 inside the
/// wedge, the vertex's distance below it, a side's elsewhere.
fn wedge_uv_gradient(u: f64, v: f64, sv: f64) -> (f64, [f64; 2]) {
    let au = u.abs();
    if v >= au {
        (0.0, [0.0, 0.0])
    } else if v <= -au {
        let d = (u * u + v * v).sqrt();
        (d, [u / d, sv * v / d])
    } else {
        let d = (au - v) * FRAC_1_SQRT_2;
        (d, [u.signum() * FRAC_1_SQRT_2, -sv * FRAC_1_SQRT_2])
    }
}

/// (4.3) from u = x1 - r1, dy = x2 - r2, and its gradient in (x1, x2).
fn thesis_gradient(u: f64, dy: f64, ds: f64, q: Mode) -> (f64, [f64; 2]) {
    let sw = axis_sign(q);
    let w = sw * dy + ds;
    if w.abs() < u.abs() {
        let d = (u.abs() - w) * FRAC_1_SQRT_2;
        return (d, [u.signum() * FRAC_1_SQRT_2, -sw * FRAC_1_SQRT_2]);
    }
    let r = (u * u + dy * dy).sqrt();
    match r - ds > 0.0 {
        true => (r - ds, [u / r, dy / r]),
        false => (0.0, [0.0, 0.0]),
    }
}

/// The smooth baseline's distance |x - c| - b to the ball of centre c and radius b, and its
/// gradient.
fn ball_distance_gradient(x: &Vec3, c: &Vec3, b: f64) -> (f64, Vec3) {
    let v = x - c;
    let r = v.norm();
    match r > 0.0 {
        true => (r - b, v / r),
        false => (-b, Vec3::zeros()),
    }
}

/// B'(d) = 2 (d - rho) ln(rho / d) - (d - rho)^2 / d for 0 < d < rho, of B in (4.1).
fn barrier_slope(d: f64, rho: f64) -> f64 {
    let e = d - rho;
    2.0 * e * (rho / d).ln() - e * e / d
}

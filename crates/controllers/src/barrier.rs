//! The barrier B and the distance d_q to the forbidden wedge W_q (docs/model.md §4, (4.1)-(4.3)).

use crate::geometry::Vec2;
use crate::Mode;
use hybrid_core::param::{positive, ParamError};
use std::f64::consts::FRAC_1_SQRT_2;

/// How d_q is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum DistanceKind {
    /// Exact Euclidean distance to the 90-degree wedge W_q (the default, (4.2)).
    #[default]
    Wedge,
    /// The piecewise formula printed in the thesis, sign typos fixed, with tolerance
    /// [`Barrier::ds`] ((4.3)).
    Thesis,
}

/// Parameters of the barrier term of the localization function.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Barrier {
    /// rho > 0: B vanishes beyond distance rho.
    pub rho: f64,
    /// Half-diagonal delta of the box around the stored obstacle (>= sqrt(2) b).
    pub delta: f64,
    /// Exact wedge or thesis variant.
    pub distance: DistanceKind,
    /// With [`DistanceKind::Thesis`]: the tolerance d_s (default: delta).
    pub ds: Option<f64>,
}

impl Default for Barrier {
    fn default() -> Self {
        Self {
            rho: 1.0,
            delta: 0.15,
            distance: DistanceKind::Wedge,
            ds: None,
        }
    }
}

impl Barrier {
    /// rho > 0, delta > 0, d_s > 0 where given. (delta against the obstacles' radii is checked
    /// by [`crate::Setting::validate`].)
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("rho", self.rho)?;
        positive("delta", self.delta)?;
        if let Some(ds) = self.ds {
            positive("ds", ds)?;
        }
        Ok(())
    }

    /// B(d_q(x; r)) for mode `q` and a stored obstacle centred at `r` (4.1).
    #[inline]
    pub fn value(&self, x: &Vec2, r: &Vec2, q: Mode) -> f64 {
        barrier(self.distance(x, r, q), self.rho)
    }

    /// d_q(x; r), exact (4.2) or as the thesis prints it (4.3).
    #[inline]
    pub fn distance(&self, x: &Vec2, r: &Vec2, q: Mode) -> f64 {
        match self.distance {
            DistanceKind::Wedge => wedge_distance(x, r, self.delta, q),
            DistanceKind::Thesis => thesis_distance(x, r, self.ds.unwrap_or(self.delta), q),
        }
    }
}

/// B(d) = (d - rho)^2 ln(rho / d) for 0 < d <= rho, 0 for d > rho, +infinity for d <= 0
/// (docs/model.md §4, (4.1)). C^1 at d = rho.
#[inline]
pub fn barrier(d: f64, rho: f64) -> f64 {
    if d <= 0.0 {
        f64::INFINITY
    } else if d > rho {
        0.0
    } else {
        (d - rho) * (d - rho) * (rho / d).ln()
    }
}

/// Exact distance from `x` to the wedge W_q around an obstacle centred at `r` (docs/model.md §4,
/// (4.2)). W_1 is the upward 90-degree wedge with vertex (r1, r2 - delta) (mode 1 passes
/// below), W_2 the downward wedge with vertex (r1, r2 + delta) (mode 2 passes above). Zero
/// inside the wedge.
#[inline]
pub fn wedge_distance(x: &Vec2, r: &Vec2, delta: f64, q: Mode) -> f64 {
    let u = x[0] - r[0];
    wedge_distance_uv(u, wedge_axis(x[1], r[1] - delta, r[1] + delta, q))
}

/// The offset along the axis of the wedge W_q, positive towards its inside, at height `x2`:
/// x2 - below for W_1 (vertex height `below` = r2 - delta), above - x2 for W_2 (`above` =
/// r2 + delta).
#[inline(always)]
pub(crate) fn wedge_axis(x2: f64, below: f64, above: f64, q: Mode) -> f64 {
    match q {
        Mode::Below => x2 - below,
        Mode::Above => above - x2,
    }
}

/// [`wedge_distance`] from the offsets to the wedge's vertex: u across the wedge's axis, v
/// along it (positive towards its inside).
#[inline(always)]
pub(crate) fn wedge_distance_uv(u: f64, v: f64) -> f64 {
    let au = u.abs();
    if v >= au {
        0.0
    } else if v <= -au {
        (u * u + v * v).sqrt()
    } else {
        (au - v) * FRAC_1_SQRT_2
    }
}

/// The thesis's printed d_q with its typos fixed: with u = x1 - r1 and w = x2 - r2 + d_s
/// (q = 1) or w = r2 - x2 + d_s (q = 2), d_q = (|u| - w) / sqrt(2) where |w| < |u|, and the
/// distance to the centre less d_s elsewhere (never below zero).
pub fn thesis_distance(x: &Vec2, r: &Vec2, ds: f64, q: Mode) -> f64 {
    let u = x[0] - r[0];
    let dy = x[1] - r[1];
    let w = match q {
        Mode::Below => dy + ds,
        Mode::Above => -dy + ds,
    };
    if w.abs() < u.abs() {
        (u.abs() - w) * FRAC_1_SQRT_2
    } else {
        ((u * u + dy * dy).sqrt() - ds).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: Vec2 = Vec2::new(1.0, 0.0);
    const DELTA: f64 = 0.15;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn barrier_values_and_continuity() {
        assert_eq!(barrier(0.0, 1.0), f64::INFINITY);
        assert_eq!(barrier(-0.1, 1.0), f64::INFINITY);
        assert_eq!(barrier(1.5, 1.0), 0.0);
        assert_eq!(barrier(1.0, 1.0), 0.0);
        assert!(close(barrier(0.5, 1.0), 0.25 * 2f64.ln()));
        // rho other than 1 uses ln(rho / d).
        assert!(close(barrier(0.5, 2.0), 2.25 * 4f64.ln()));
        // C^1 at rho: the one-sided slope tends to zero.
        let h = 1e-6;
        let slope = (barrier(1.0, 1.0) - barrier(1.0 - h, 1.0)) / h;
        assert!(slope.abs() < 1e-5, "slope {slope}");
        // Monotone decreasing on (0, rho].
        let mut prev = f64::INFINITY;
        for k in 1..=100 {
            let b = barrier(k as f64 / 100.0, 1.0);
            assert!(b <= prev);
            prev = b;
        }
    }

    #[test]
    fn wedge_mode_1_every_region() {
        // Vertex of W_1 at (1, -0.15).
        // Inside the wedge (above the vertex, within the 90-degree cone): zero.
        assert_eq!(
            wedge_distance(&Vec2::new(1.0, 0.0), &R, DELTA, Mode::Below),
            0.0
        );
        assert_eq!(
            wedge_distance(&Vec2::new(1.3, 1.0), &R, DELTA, Mode::Below),
            0.0
        );
        // On the boundary line v = |u|: zero.
        assert!(close(
            wedge_distance(&Vec2::new(1.2, 0.05), &R, DELTA, Mode::Below),
            0.0
        ));
        // Below the vertex, inside the opposite cone: distance to the vertex.
        assert!(close(
            wedge_distance(&Vec2::new(1.0, -0.65), &R, DELTA, Mode::Below),
            0.5
        ));
        assert!(close(
            wedge_distance(&Vec2::new(1.3, -0.55), &R, DELTA, Mode::Below),
            0.5
        ));
        // Beside a side: perpendicular distance (|u| - v) / sqrt(2).
        let x = Vec2::new(1.5, -0.15); // u = 0.5, v = 0
        assert!(close(
            wedge_distance(&x, &R, DELTA, Mode::Below),
            0.5 / 2f64.sqrt()
        ));
        let x = Vec2::new(0.5, 0.05); // u = -0.5, v = 0.2
        assert!(close(
            wedge_distance(&x, &R, DELTA, Mode::Below),
            0.3 / 2f64.sqrt()
        ));
    }

    #[test]
    fn wedge_mode_2_is_the_mirror_image() {
        for &(px, py) in &[
            (1.0, 0.0),
            (1.5, -0.15),
            (0.5, 0.05),
            (1.3, -0.55),
            (0.2, 0.9),
        ] {
            let a = wedge_distance(&Vec2::new(px, py), &R, DELTA, Mode::Below);
            let b = wedge_distance(&Vec2::new(px, -py), &R, DELTA, Mode::Above);
            assert!(close(a, b), "({px}, {py}): {a} vs {b}");
        }
        // Above the obstacle is free for mode 2 (it passes above) but forbidden for mode 1.
        let above = Vec2::new(1.0, 0.5);
        assert_eq!(wedge_distance(&above, &R, DELTA, Mode::Below), 0.0);
        assert!(close(wedge_distance(&above, &R, DELTA, Mode::Above), 0.35));
    }

    #[test]
    fn the_obstacle_disc_lies_inside_both_wedges() {
        // delta = 1.5 b >= sqrt(2) b: every point of the disc of radius b has d_q = 0.
        let b = 0.1;
        for k in 0..64 {
            let a = k as f64 * std::f64::consts::TAU / 64.0;
            let p = R + Vec2::new(a.cos(), a.sin()) * b;
            assert_eq!(wedge_distance(&p, &R, 1.5 * b, Mode::Below), 0.0);
            assert_eq!(wedge_distance(&p, &R, 1.5 * b, Mode::Above), 0.0);
        }
    }

    #[test]
    fn thesis_variant_agrees_with_the_wedge_beside_the_sides() {
        for &(px, py) in &[(1.5, -0.15), (0.5, 0.05), (1.6, 0.1)] {
            let x = Vec2::new(px, py);
            for q in [Mode::Below, Mode::Above] {
                let w = wedge_distance(&x, &R, DELTA, q);
                let t = thesis_distance(&x, &R, DELTA, q);
                if w > 0.0
                    && (x[0] - R[0]).abs()
                        > (x[1] - R[1] + if q == Mode::Below { DELTA } else { -DELTA }).abs()
                {
                    assert!(close(w, t), "({px}, {py}) q={q:?}: {w} vs {t}");
                }
            }
        }
        // Elsewhere it is the distance to the centre less d_s.
        let x = Vec2::new(1.0, -0.65);
        assert!(close(thesis_distance(&x, &R, DELTA, Mode::Below), 0.5));
        assert_eq!(thesis_distance(&R, &R, DELTA, Mode::Below), 0.0);
    }

    #[test]
    fn barrier_value_uses_the_chosen_distance() {
        let b = Barrier::default();
        let x = Vec2::new(1.5, -0.15);
        let d = 0.5 / 2f64.sqrt();
        assert!(close(b.value(&x, &R, Mode::Below), barrier(d, 1.0)));
        assert_eq!(b.value(&R, &R, Mode::Below), f64::INFINITY);
    }
}

//! The field J under the path: a heat map of J sampled on a raster over the plane's extent
//! (docs/model.md §2.3, (2.1)-(2.10)), coloured by rank so that a quadratic's slow rise and a
//! plume's thin wake both show, with a few contour lines between colour bands.

use super::{draw_err, Plane};
use controllers::{Field, Signal, Vec2};
use plotters::prelude::*;
use std::ops::Range;

/// Cells of the raster along the longer side of the plane.
pub const CELLS: usize = 160;

/// Colour steps of the map (each a band of about the same area).
const LEVELS: usize = 24;

/// Viridis at nine evenly spaced points (matplotlib's table), from 0 to 1.
const VIRIDIS: [(f64, f64, f64); 9] = [
    (68.0, 1.0, 84.0),
    (72.0, 40.0, 120.0),
    (62.0, 73.0, 137.0),
    (49.0, 104.0, 142.0),
    (38.0, 130.0, 142.0),
    (31.0, 158.0, 137.0),
    (53.0, 183.0, 121.0),
    (110.0, 206.0, 88.0),
    (253.0, 231.0, 37.0),
];

/// J on a raster of `nx` x `ny` cells over `xr` x `yr`, each value at its cell's centre, row by
/// row from the lowest y.
pub struct Raster {
    nx: usize,
    ny: usize,
    x0: f64,
    y0: f64,
    dx: f64,
    dy: f64,
    /// The colour step of each cell, None where J is not finite.
    levels: Vec<Option<u8>>,
}

impl Raster {
    /// Samples `signal` at time `t` over the plane `xr` x `yr`, of `aspect` = width / height.
    pub fn sample(signal: &Signal, t: f64, xr: &Range<f64>, yr: &Range<f64>) -> Self {
        let aspect = (xr.end - xr.start) / (yr.end - yr.start);
        let (nx, ny) = if aspect >= 1.0 {
            (
                CELLS,
                ((CELLS as f64 / aspect).round() as usize).clamp(1, CELLS),
            )
        } else {
            (
                ((CELLS as f64 * aspect).round() as usize).clamp(1, CELLS),
                CELLS,
            )
        };
        let dx = (xr.end - xr.start) / nx as f64;
        let dy = (yr.end - yr.start) / ny as f64;
        let mut values = Vec::with_capacity(nx * ny);
        for k in 0..ny {
            for i in 0..nx {
                let x = Vec2::new(
                    xr.start + (i as f64 + 0.5) * dx,
                    yr.start + (k as f64 + 0.5) * dy,
                );
                values.push(signal.value(t, &x));
            }
        }
        Self {
            nx,
            ny,
            x0: xr.start,
            y0: yr.start,
            dx,
            dy,
            levels: by_rank(&values),
        }
    }

    /// Cells (not rects) in the raster.
    pub fn cells(&self) -> usize {
        self.nx * self.ny
    }

    /// The raster as rects: each row's runs of one colour step merged into one rect.
    fn rects(&self, tint: f64) -> Vec<Rectangle<(f64, f64)>> {
        let mut out = Vec::new();
        for k in 0..self.ny {
            let row = &self.levels[k * self.nx..(k + 1) * self.nx];
            let (ya, yb) = (
                self.y0 + k as f64 * self.dy,
                self.y0 + (k + 1) as f64 * self.dy,
            );
            let mut i = 0;
            while i < self.nx {
                let run = row[i..].iter().take_while(|l| **l == row[i]).count();
                if let Some(level) = row[i] {
                    let xa = self.x0 + i as f64 * self.dx;
                    let xb = self.x0 + (i + run) as f64 * self.dx;
                    let style = colour(level, tint).filled();
                    out.push(Rectangle::new([(xa, yb), (xb, ya)], style));
                }
                i += run;
            }
        }
        out
    }

    /// The boundaries between colour steps `every` steps apart: for each, the cell edges where
    /// the step changes across, as segments.
    fn contours(&self, every: u8) -> Vec<PathElement<(f64, f64)>> {
        let band = |l: Option<u8>| l.map(|l| l / every);
        let at = |i: usize, k: usize| band(self.levels[k * self.nx + i]);
        let style = RGBColor(255, 255, 255).mix(0.55).stroke_width(1);
        let mut out = Vec::new();
        for k in 0..self.ny {
            for i in 0..self.nx {
                let (xa, ya) = (self.x0 + i as f64 * self.dx, self.y0 + k as f64 * self.dy);
                let (xb, yb) = (xa + self.dx, ya + self.dy);
                if i + 1 < self.nx && differ(at(i, k), at(i + 1, k)) {
                    out.push(PathElement::new(vec![(xb, ya), (xb, yb)], style));
                }
                if k + 1 < self.ny && differ(at(i, k), at(i, k + 1)) {
                    out.push(PathElement::new(vec![(xa, yb), (xb, yb)], style));
                }
            }
        }
        out
    }
}

fn differ(a: Option<u8>, b: Option<u8>) -> bool {
    matches!((a, b), (Some(a), Some(b)) if a != b)
}

/// Each value's colour step by its rank among the finite values (ties share their middle
/// rank): every step covers about the same area, whatever the field's scale.
fn by_rank(values: &[f64]) -> Vec<Option<u8>> {
    let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    values
        .iter()
        .map(|v| {
            if !v.is_finite() {
                return None;
            }
            let lo = sorted.partition_point(|s| s < v);
            let hi = sorted.partition_point(|s| s <= v);
            let rank = 0.5 * (lo + hi - 1) as f64 / (n.max(2) - 1) as f64;
            Some(((rank * LEVELS as f64) as usize).min(LEVELS - 1) as u8)
        })
        .collect()
}

/// The colour of step `level`: viridis reversed (low J bright), mixed with white so that the
/// paths and obstacles drawn over it stay legible (`tint` of the colour, 1 - `tint` of white).
fn colour(level: u8, tint: f64) -> RGBColor {
    let u = 1.0 - (level as f64 + 0.5) / LEVELS as f64;
    let s = u * (VIRIDIS.len() - 1) as f64;
    let k = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - k as f64;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    let mix = |p: f64, q: f64| {
        let c = p + f * (q - p);
        (255.0 + tint * (c - 255.0)).round() as u8
    };
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// How strongly the field is drawn: lighter for the default quadratic, which says little beyond
/// where the source is.
fn tint(signal: &Signal) -> f64 {
    match signal.field {
        Field::Quadratic => 0.3,
        _ => 0.5,
    }
}

/// Draws the heat map of `signal` at time `t` over the plane, with a contour every quarter of
/// its colour steps. Returns the number of cells sampled.
pub fn draw_field(
    plane: &mut Plane<'_>,
    signal: &Signal,
    t: f64,
    xr: &Range<f64>,
    yr: &Range<f64>,
) -> Result<usize, String> {
    let raster = Raster::sample(signal, t, xr, yr);
    plane
        .draw_series(raster.rects(tint(signal)))
        .map_err(draw_err)?;
    plane
        .draw_series(raster.contours((LEVELS / 4) as u8))
        .map_err(draw_err)?;
    Ok(raster.cells())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_spread_over_every_step_and_ties_share_one() {
        let v: Vec<f64> = (0..240).map(|k| (k as f64).powi(3)).collect();
        let l = by_rank(&v);
        assert_eq!(l[0], Some(0));
        assert_eq!(l[239], Some(LEVELS as u8 - 1));
        for s in 0..LEVELS as u8 {
            assert_eq!(l.iter().filter(|x| **x == Some(s)).count(), 10);
        }
        let flat = by_rank(&[1.0, 1.0, f64::NAN, 1.0]);
        assert_eq!(flat, vec![Some(12), Some(12), None, Some(12)]);
    }

    #[test]
    fn colours_run_from_yellow_to_purple() {
        assert_eq!(colour(0, 1.0), RGBColor(229, 227, 46));
        let last = colour(LEVELS as u8 - 1, 1.0);
        assert!(last.0 < 80 && last.1 < 20 && last.2 > 80, "{last:?}");
        assert_eq!(colour(5, 0.0), RGBColor(255, 255, 255));
    }
}

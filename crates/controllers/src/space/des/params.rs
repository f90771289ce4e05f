//! The gains of DES in space (docs/model.md §10.8), their validation, the basis's exponents, the
//! default data grid over the cube inscribed in the navigation ball, and the sufficient-richness
//! check (10.16).

use crate::des::rank;
use crate::space::Vec3;
use crate::{Acceleration, BarrierModel, DesParams, PoorData};
use hybrid_core::param::{finite, ParamError};

/// Largest polynomial order supported in space (20 weights).
pub const MAX_ORDER3: usize = 3;
/// Largest number of weights in space, n for m = [`MAX_ORDER3`].
pub const MAX_WEIGHTS3: usize = weights_for_order3(MAX_ORDER3);

/// Number of monomials z1^i z2^j z3^k with i + j + k <= m: (m + 1)(m + 2)(m + 3) / 6 (10.12).
pub const fn weights_for_order3(m: usize) -> usize {
    (m + 1) * (m + 2) * (m + 3) / 6
}

/// Gains of DES in space: the plane's (§6.3) where they apply, and a centre z_c in space. The
/// barrier is always the exact one of the stored sphere ([`BarrierModel::Known`]), and the
/// flow is first-order ([`Acceleration::None`]); the other variants are refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Des3Params {
    /// The plane's gains: order m (1..=3 here), kappa, gamma, alpha1, alpha2, r_ns, the scale,
    /// the barrier model and the acceleration. Its `nav_center` is not read.
    pub plane: DesParams,
    /// Centre z_c of the navigation ball F.
    pub nav_center: Vec3,
}

impl Default for Des3Params {
    /// The plane's defaults (m = 2, kappa = 5, gamma = 20, alpha1 = alpha2 = 1, r_ns = 5),
    /// centred at the origin.
    fn default() -> Self {
        Self {
            plane: DesParams::default(),
            nav_center: Vec3::zeros(),
        }
    }
}

impl Des3Params {
    /// Order 1 to [`MAX_ORDER3`], the plane's gains in range, a finite centre, the exact
    /// barrier and the first-order flow.
    pub fn validate(&self) -> Result<(), ParamError> {
        let p = &self.plane;
        if !(1..=MAX_ORDER3).contains(&p.order) {
            let m = format!("must be 1, 2 or 3 in space (got {})", p.order);
            return Err(ParamError::new("order", m));
        }
        p.validate()?;
        finite("nav_center", self.nav_center.as_slice())?;
        if p.barrier != BarrierModel::Known {
            let m = "DES in space adds the exact gradient of the stored sphere's barrier: only \
                     \"known\" is supported";
            return Err(ParamError::new("barrier_model", m));
        }
        if p.acceleration != Acceleration::None {
            let m = "DES in space is the first-order flow (10.13): only \"none\" is supported";
            return Err(ParamError::new("acceleration", m));
        }
        Ok(())
    }

    /// The order m.
    pub fn order(&self) -> usize {
        self.plane.order
    }

    /// The scale of the monomials: the given one, or r_ns / sqrt(3), which maps the cube
    /// inscribed in F onto [-1, 1]^3.
    pub fn scale(&self) -> f64 {
        let p = &self.plane;
        p.scale.unwrap_or(p.nav_radius / 3f64.sqrt())
    }

    /// The half-width of the default data grid: 0.99 r_ns / sqrt(3), the cube inscribed in F
    /// with a 1 % margin.
    pub fn default_grid_half_width(&self) -> f64 {
        0.99 * self.plane.nav_radius / 3f64.sqrt()
    }

    /// The default recorded data (10.17): an (m + 1)^3 grid over the cube inscribed in F.
    pub fn default_grid(&self) -> Vec<Vec3> {
        grid3(
            self.nav_center,
            self.default_grid_half_width(),
            self.order() + 1,
        )
    }
}

/// A `size`^3 grid (size >= 2) over the cube of half-width `half` centred at `center`, in x1,
/// then x2, then x3. The coordinates are half (2i - size + 1) / (size - 1), exact mirror images
/// of each other, and along x3 they come in mirror pairs (-a, a, -a', a', ..., then 0 for an
/// odd size), so that sums over the grid of terms odd in x3 - c3 cancel to an exact 0 (§10.8,
/// the plane inside).
pub fn grid3(center: Vec3, half: f64, size: usize) -> Vec<Vec3> {
    let last = (size - 1) as f64;
    let f = |i: usize| half * (2.0 * i as f64 - last) / last;
    let paired = |k: usize| match k % 2 {
        0 => k / 2,
        _ => size - 1 - k / 2,
    };
    let mut out = Vec::with_capacity(size * size * size);
    for a in 0..size {
        for b in 0..size {
            for k in 0..size {
                out.push(center + Vec3::new(f(a), f(b), f(paired(k))));
            }
        }
    }
    out
}

/// The exponents (i, j, k) of z1^i z2^j z3^k, i + j + k <= m, in basis order: by total degree,
/// then by falling i, then by falling j.
pub(super) fn exponents3(order: usize) -> Vec<[usize; 3]> {
    let mut exps = Vec::with_capacity(weights_for_order3(order));
    for d in 0..=order {
        for i in (0..=d).rev() {
            for j in (0..=d - i).rev() {
                exps.push([i, j, d - i - j]);
            }
        }
    }
    exps
}

/// Checks sufficient richness before a run (10.16): the data matrix D = [b(z_1) ... b(z_K)] of
/// the scaled basis at the recorded points must have rank n, one per weight.
pub fn check_richness3(params: &Des3Params, data: &[Vec3]) -> Result<(), PoorData> {
    let n = weights_for_order3(params.order());
    let exps = exponents3(params.order());
    let scale = params.scale();
    let mut rows: Vec<Vec<f64>> = data
        .iter()
        .map(|z| {
            let u = (z - params.nav_center) / scale;
            let mono = |e: &[usize; 3]| (0..3).map(|c| u[c].powi(e[c] as i32)).product();
            exps.iter().map(mono).collect()
        })
        .collect();
    let r = rank(&mut rows, n);
    match r < n {
        true => Err(PoorData {
            rank: r,
            needed: n,
            points: data.len(),
        }),
        false => Ok(()),
    }
}

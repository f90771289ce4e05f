//! The recorded data of the DES law (docs/model.md §6.3): the grid of data points, the basis's
//! exponents and the sufficient-richness check rank(D) = n before a run.

use super::{weights_for_order, DesParams};
use crate::geometry::Vec2;
use hybrid_core::param::ParamError;

/// A `size` x `size` grid (size >= 2) over the square of half-width `half` centred at `center`,
/// row by row in x.
pub fn grid(center: Vec2, half: f64, size: usize) -> Vec<Vec2> {
    let f = |i: usize| -half + 2.0 * half * i as f64 / (size - 1) as f64;
    (0..size)
        .flat_map(|a| (0..size).map(move |b| center + Vec2::new(f(a), f(b))))
        .collect()
}

/// Why a DES law cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesError {
    /// A gain out of range, or a state dimension that does not fit the order.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The recorded data are not sufficiently rich.
    #[error(transparent)]
    PoorData(#[from] PoorData),
}

/// The recorded data are not sufficiently rich: rank(D) < n.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error(
    "recorded data are not sufficiently rich: rank(D) = {rank} with {points} points, but the \
     basis needs rank {needed} (one per weight)"
)]
pub struct PoorData {
    /// Rank of the data matrix D = [b(z_1) ... b(z_K)].
    pub rank: usize,
    /// Number of weights n.
    pub needed: usize,
    /// Number of data points K.
    pub points: usize,
}

/// The exponents (i, j) of the monomials z1^i z2^j, i + j <= m, in basis order.
pub(super) fn exponents(order: usize) -> Vec<(i32, i32)> {
    let mut exps = Vec::with_capacity(weights_for_order(order));
    for d in 0..=order as i32 {
        for i in (0..=d).rev() {
            exps.push((i, d - i));
        }
    }
    exps
}

/// Checks sufficient richness before a run: the data matrix D = [b(z_1) ... b(z_K)] of the
/// (scaled) basis at the recorded points must have rank n, one per weight.
pub fn check_richness(params: &DesParams, data: &[Vec2]) -> Result<(), PoorData> {
    let n = weights_for_order(params.order);
    let exps = exponents(params.order);
    let mut rows: Vec<Vec<f64>> = data
        .iter()
        .map(|z| {
            let u = (z - params.nav_center) / params.scale();
            exps.iter()
                .map(|&(i, j)| u[0].powi(i) * u[1].powi(j))
                .collect()
        })
        .collect();
    let r = rank(&mut rows, n);
    if r < n {
        Err(PoorData {
            rank: r,
            needed: n,
            points: data.len(),
        })
    } else {
        Ok(())
    }
}

/// Rank by Gaussian elimination with partial pivoting, relative tolerance 1e-10, of the first
/// `n` columns of `rows` (which it overwrites).
pub(crate) fn rank(rows: &mut [Vec<f64>], n: usize) -> usize {
    let max = rows
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0f64, |a, b| a.max(b.abs()));
    let tol = 1e-10 * max.max(f64::MIN_POSITIVE);
    let mut rank = 0;
    for col in 0..n {
        let Some(p) = (rank..rows.len()).max_by(|&a, &b| {
            rows[a][col]
                .abs()
                .partial_cmp(&rows[b][col].abs())
                .unwrap_or(std::cmp::Ordering::Equal)
        }) else {
            break;
        };
        if rows[p][col].abs() <= tol {
            continue;
        }
        rows.swap(rank, p);
        let (done, rest) = rows.split_at_mut(rank + 1);
        let pivot = &done[rank];
        for row in rest {
            let f = row[col] / pivot[col];
            if f != 0.0 {
                for (x, pv) in row[col..n].iter_mut().zip(&pivot[col..n]) {
                    *x -= f * pv;
                }
            }
        }
        rank += 1;
    }
    rank
}

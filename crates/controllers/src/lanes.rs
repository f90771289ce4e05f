//! The point mass's lockstep RK4 step on four lanes in AVX2 registers (docs/model.md §1.4,
//! docs/performance.md "Sweeps in lockstep"): (6.1)-(6.2), the quadratic J and the
//! perturbation's window, one f64 lane per run, in the scalar flow map's operations and order,
//! so that each lane is the scalar step to the last bit (AVX2 has no fused multiply-add; IEEE
//! addition, multiplication and comparison round as the scalar instructions do).

use std::arch::x86_64::*;

/// Four lanes of one f64 each.
pub(crate) type L4 = [f64; 4];

/// The parameters of four point-mass lanes, as `Columns` gathers them.
pub(crate) type Params4 = crate::point_mass::LaneParams<4>;

/// The four state components of four lanes, as registers.
#[derive(Clone, Copy)]
struct State4([__m256d; 4]);

#[inline]
#[target_feature(enable = "avx2")]
fn load(a: &L4) -> __m256d {
    // SAFETY: `a` is four f64s; the load is unaligned.
    unsafe { _mm256_loadu_pd(a.as_ptr()) }
}

#[inline]
#[target_feature(enable = "avx2")]
fn store(v: __m256d) -> L4 {
    let mut a = [0.0; 4];
    // SAFETY: `a` is four f64s; the store is unaligned.
    unsafe { _mm256_storeu_pd(a.as_mut_ptr(), v) };
    a
}

/// x + k w, component by component.
#[inline]
#[target_feature(enable = "avx2")]
fn axpy(x: &State4, k: &State4, w: __m256d) -> State4 {
    State4(std::array::from_fn(|j| {
        _mm256_add_pd(x.0[j], _mm256_mul_pd(k.0[j], w))
    }))
}

/// The flow map of four lanes with the dither (s, co) and, where some lane has a stored
/// obstacle, the barriers `barrier` (0 in lanes without one), as `PointMassEsc::flow_map`
/// computes it.
#[inline]
#[target_feature(enable = "avx2")]
fn flow(p: &Params4, x: &State4, s: __m256d, co: __m256d, barrier: Option<__m256d>) -> State4 {
    let [x0, x1, xi0, xi1] = x.0;
    let u = _mm256_sub_pd(x0, load(&p.target[0]));
    let v = _mm256_sub_pd(x1, load(&p.target[1]));
    // J, or J + B; J + 0 is J in a lane without a stored obstacle (J is never -0), as the
    // scalar code takes J itself there.
    let j = _mm256_add_pd(_mm256_mul_pd(u, u), _mm256_mul_pd(v, v));
    let j = match barrier {
        Some(b) => _mm256_add_pd(j, b),
        None => j,
    };
    let dx0 = _mm256_sub_pd(x0, load(&p.center[0]));
    let dx1 = _mm256_sub_pd(x1, load(&p.center[1]));
    let sign = _mm256_set1_pd(-0.0);
    let a0 = _mm256_andnot_pd(sign, dx0);
    let a1 = _mm256_andnot_pd(sign, dx1);
    let le = |a: __m256d, w: &L4| _mm256_cmp_pd::<_CMP_LE_OQ>(a, load(w));
    let m0 = _mm256_and_pd(le(a0, &p.w1), le(a1, &p.w2_for_1));
    let m1 = _mm256_and_pd(le(a1, &p.w2), le(a0, &p.w1_for_2));
    let eps = load(&p.epsilon);
    let e0 = _mm256_and_pd(m0, _mm256_mul_pd(dx0, eps));
    let e1 = _mm256_and_pd(m1, _mm256_mul_pd(dx1, eps));
    let k = load(&p.k);
    let g = _mm256_mul_pd(load(&p.two_over_a), j);
    let neg_wbar = load(&p.neg_wbar);
    let v0 = _mm256_sub_pd(_mm256_mul_pd(load(&p.aw), co), _mm256_mul_pd(k, xi0));
    let v1 = _mm256_sub_pd(_mm256_mul_pd(load(&p.neg_aw), s), _mm256_mul_pd(k, xi1));
    State4([
        _mm256_sub_pd(v0, e0),
        _mm256_sub_pd(v1, e1),
        _mm256_mul_pd(neg_wbar, _mm256_sub_pd(xi0, _mm256_mul_pd(g, s))),
        _mm256_mul_pd(neg_wbar, _mm256_sub_pd(xi1, _mm256_mul_pd(g, co))),
    ])
}

/// The stored obstacles' barriers of four lanes at a stage.
pub(crate) enum Barriers4<'a> {
    /// No lane has an obstacle stored.
    None,
    /// Every stored obstacle's wedge barrier is in these columns.
    Wedges(&'a Wedges4),
    /// Lane by lane: `f(stage, x1, x2)`, 0 in lanes without a stored obstacle.
    Each(&'a mut dyn FnMut(usize, &L4, &L4) -> L4),
}

/// The wedge barriers B(d_q(x; r)) of four lanes' standing stored obstacles (docs/model.md §4,
/// (4.1)-(4.2)) as columns: the obstacle's r1; the wedge's vertex height, r2 - delta in mode 1
/// and r2 + delta in mode 2; whether the lane is in mode 1; rho; and whether the lane has an
/// obstacle stored (the masks all ones or all zeros).
#[derive(Default)]
pub(crate) struct Wedges4 {
    pub r1: L4,
    pub vertex: L4,
    pub below: L4,
    pub rho: L4,
    pub stored: L4,
}

/// The mask of a lane: all ones where `on`.
pub(crate) fn mask(on: bool) -> f64 {
    f64::from_bits(if on { u64::MAX } else { 0 })
}

/// [`crate::barrier::Barrier::value`] of four lanes at the positions (x0, x1), as the scalar
/// `wedge_distance` and `barrier` compute it (with [`crate::ln::ln4`]), and 0 in lanes without
/// a stored obstacle.
#[inline]
#[target_feature(enable = "avx2")]
fn wedge_barriers(w: &Wedges4, x0: __m256d, x1: __m256d) -> __m256d {
    let sign = _mm256_set1_pd(-0.0);
    let u = _mm256_sub_pd(x0, load(&w.r1));
    let vertex = load(&w.vertex);
    let v = _mm256_blendv_pd(
        _mm256_sub_pd(vertex, x1),
        _mm256_sub_pd(x1, vertex),
        load(&w.below),
    );
    let au = _mm256_andnot_pd(sign, u);
    let inside = _mm256_cmp_pd::<_CMP_GE_OQ>(v, au);
    let beyond = _mm256_cmp_pd::<_CMP_LE_OQ>(v, _mm256_xor_pd(sign, au));
    let round = _mm256_sqrt_pd(_mm256_add_pd(_mm256_mul_pd(u, u), _mm256_mul_pd(v, v)));
    let side = _mm256_mul_pd(
        _mm256_sub_pd(au, v),
        _mm256_set1_pd(std::f64::consts::FRAC_1_SQRT_2),
    );
    let d = _mm256_blendv_pd(side, round, beyond);
    let d = _mm256_blendv_pd(d, _mm256_setzero_pd(), inside);
    let rho = load(&w.rho);
    let zero = _mm256_setzero_pd();
    let at_or_below = _mm256_cmp_pd::<_CMP_LE_OQ>(d, zero);
    let past = _mm256_cmp_pd::<_CMP_GT_OQ>(d, rho);
    let valid = _mm256_and_pd(
        _mm256_cmp_pd::<_CMP_GT_OQ>(d, zero),
        _mm256_cmp_pd::<_CMP_LE_OQ>(d, rho),
    );
    let ratio = _mm256_blendv_pd(_mm256_set1_pd(1.0), _mm256_div_pd(rho, d), valid);
    let gap = _mm256_sub_pd(d, rho);
    let b = _mm256_mul_pd(_mm256_mul_pd(gap, gap), crate::ln::ln4(ratio));
    let b = _mm256_blendv_pd(b, zero, past);
    let b = _mm256_blendv_pd(b, _mm256_set1_pd(f64::INFINITY), at_or_below);
    _mm256_and_pd(b, load(&w.stored))
}

/// One RK4 step of four lanes from the state columns `x` (x[j][i]: component j of lane i) with
/// steps `h`, the dither `sc[stage]` = (sin, cos) at the stage times t, t + h/2 and t + h, and
/// the stored obstacles' barriers `barriers`, as `hybrid_core::rk4_step` computes each lane.
#[target_feature(enable = "avx2")]
pub(crate) fn rk4_step4(
    p: &Params4,
    x: &[L4; 4],
    h: &L4,
    sc: &[[L4; 2]; 3],
    barriers: Barriers4<'_>,
) -> [L4; 4] {
    let x = State4(std::array::from_fn(|j| load(&x[j])));
    let h_v = load(h);
    let half = _mm256_mul_pd(_mm256_set1_pd(0.5), h_v);
    let mut barriers = barriers;
    let mut stage = |n: usize, at: &State4, dither: &[L4; 2]| {
        let b = match &mut barriers {
            Barriers4::None => None,
            Barriers4::Wedges(w) => Some(wedge_barriers(w, at.0[0], at.0[1])),
            Barriers4::Each(f) => Some(load(&f(n, &store(at.0[0]), &store(at.0[1])))),
        };
        flow(p, at, load(&dither[0]), load(&dither[1]), b)
    };
    let k1 = stage(0, &x, &sc[0]);
    let k2 = stage(1, &axpy(&x, &k1, half), &sc[1]);
    let k3 = stage(1, &axpy(&x, &k2, half), &sc[1]);
    let k4 = stage(2, &axpy(&x, &k3, h_v), &sc[2]);
    let w = _mm256_div_pd(h_v, _mm256_set1_pd(6.0));
    let two = _mm256_set1_pd(2.0);
    std::array::from_fn(|j| {
        let sum = _mm256_add_pd(
            _mm256_add_pd(k1.0[j], _mm256_mul_pd(_mm256_add_pd(k2.0[j], k3.0[j]), two)),
            k4.0[j],
        );
        store(_mm256_add_pd(x.0[j], _mm256_mul_pd(sum, w)))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Barrier, Mode, Vec2};

    /// The lanes' wedge barriers are `Barrier::value` lane for lane, to the bit: inside the
    /// wedge (infinite), beyond rho (zero), on the round and the straight parts of the distance,
    /// and 0 in lanes without a stored obstacle.
    #[test]
    fn wedge_barriers_are_the_scalar_barrier_to_the_bit() {
        if !std::is_x86_feature_detected!("avx2") {
            return;
        }
        let mut rng = hybrid_core::SplitMix64::new(3);
        let mut unit = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let mut seen = [0; 3];
        for _ in 0..20_000 {
            let mut w = Wedges4::default();
            let (mut x0, mut x1, mut want) = ([0.0; 4], [0.0; 4], [0.0; 4]);
            for i in 0..4 {
                let b = Barrier {
                    rho: 0.2 + unit(),
                    delta: 0.05 + 0.2 * unit(),
                    ..Default::default()
                };
                let r = Vec2::new(4.0 * unit() - 2.0, 4.0 * unit() - 2.0);
                let q = if unit() < 0.5 {
                    Mode::Below
                } else {
                    Mode::Above
                };
                let x = r + Vec2::new(3.0 * unit() - 1.5, 3.0 * unit() - 1.5);
                let stored = unit() < 0.8;
                (x0[i], x1[i]) = (x[0], x[1]);
                w.r1[i] = r[0];
                (w.vertex[i], w.below[i]) = match q {
                    Mode::Below => (r[1] - b.delta, mask(true)),
                    Mode::Above => (r[1] + b.delta, mask(false)),
                };
                (w.rho[i], w.stored[i]) = (b.rho, mask(stored));
                want[i] = if stored { b.value(&x, &r, q) } else { 0.0 };
                let kind = match want[i] {
                    v if v.is_infinite() => 0,
                    0.0 => 1,
                    _ => 2,
                };
                seen[kind] += 1;
            }
            // SAFETY: AVX2 is present.
            let got = unsafe { store(wedge_barriers(&w, load(&x0), load(&x1))) };
            for i in 0..4 {
                assert_eq!(
                    got[i].to_bits(),
                    want[i].to_bits(),
                    "lane {i}: {x0:?} {x1:?}"
                );
            }
        }
        assert!(seen.iter().all(|&n| n > 1000), "{seen:?}");
    }
}

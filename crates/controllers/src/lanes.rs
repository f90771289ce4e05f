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

/// The dither (sin, cos) of four lanes at the three stage times t, t + h/2 and t + h of a step:
/// one value per stage for lanes that share it, or each lane's own.
#[derive(Clone, Copy)]
pub(crate) enum StageDither {
    Shared([(f64, f64); 3]),
    Own([[L4; 2]; 3]),
}

impl StageDither {
    /// The dither at the step's end (the next step's start), in the same form.
    pub(crate) fn end(&self) -> EndDither {
        match self {
            StageDither::Shared(v) => EndDither::Shared(v[2]),
            StageDither::Own(v) => EndDither::Own(v[2]),
        }
    }
}

/// The dither of four lanes at one time, as [`StageDither`] holds it.
#[derive(Clone, Copy)]
pub(crate) enum EndDither {
    Shared((f64, f64)),
    Own([L4; 2]),
}

/// Proof that the processor runs AVX2 instructions: made only by [`Avx2::detect`], so a
/// function that takes one needs no check of its own and no `unsafe` at its call.
#[derive(Clone, Copy)]
pub(crate) struct Avx2(());

impl Avx2 {
    /// The proof, where the processor has AVX2.
    pub(crate) fn detect() -> Option<Self> {
        std::is_x86_feature_detected!("avx2").then_some(Avx2(()))
    }
}

/// One RK4 step of four lanes from the state columns `x` (x[j][i]: component j of lane i) with
/// steps `h`, the dither `sc` at the stage times, and `barrier(stage, x1, x2)` the stored
/// obstacles' barriers at a stage (called only when `stored`), as `hybrid_core::rk4_step`
/// computes each lane.
#[inline]
pub(crate) fn rk4_step4(
    _: Avx2,
    p: &Params4,
    x: &[L4; 4],
    h: &L4,
    sc: &StageDither,
    stored: bool,
    barrier: &mut dyn FnMut(usize, &L4, &L4) -> L4,
) -> [L4; 4] {
    // SAFETY: the `Avx2` token proves that the processor has AVX2.
    unsafe { rk4_step4_avx2(p, x, h, sc, stored, barrier) }
}

/// [`rk4_step4`] compiled for AVX2.
#[target_feature(enable = "avx2")]
fn rk4_step4_avx2(
    p: &Params4,
    x: &[L4; 4],
    h: &L4,
    sc: &StageDither,
    stored: bool,
    barrier: &mut dyn FnMut(usize, &L4, &L4) -> L4,
) -> [L4; 4] {
    let x = State4(std::array::from_fn(|j| load(&x[j])));
    let h_v = load(h);
    let half = _mm256_mul_pd(_mm256_set1_pd(0.5), h_v);
    let dither = |n: usize| match sc {
        StageDither::Shared(v) => (_mm256_set1_pd(v[n].0), _mm256_set1_pd(v[n].1)),
        StageDither::Own(v) => (load(&v[n][0]), load(&v[n][1])),
    };
    let mut stage = |n: usize, at: &State4| {
        let b = stored.then(|| load(&barrier(n, &store(at.0[0]), &store(at.0[1]))));
        let (s, co) = dither(n);
        flow(p, at, s, co, b)
    };
    let k1 = stage(0, &x);
    let k2 = stage(1, &axpy(&x, &k1, half));
    let k3 = stage(1, &axpy(&x, &k2, half));
    let k4 = stage(2, &axpy(&x, &k3, h_v));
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

//! The one place where a flow kernel enters vector code (docs/model.md §1.4,
//! docs/performance.md "Sweeps in lockstep"): a kernel over lanes ([`hybrid_core::F64x4`]) is
//! written in plain lane-by-lane arithmetic, and [`wide`] runs it compiled for AVX2 where the
//! processor has it, so that the compiler keeps four lanes in one register. AVX2 has no fused
//! multiply-add, and Rust fuses none unasked: each lane computes exactly what the scalar kernel
//! computes, to the last bit.

use hybrid_core::Real;

/// Proof that the processor runs AVX2 instructions: made only by [`Avx2::detect`], so that
/// [`wide`] needs no check of its own and no `unsafe` at its callers.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx2(());

impl Avx2 {
    /// The proof, where the kernel computes with lanes of `R` and the processor has AVX2.
    pub(crate) fn detect<R: Real>() -> Option<Self> {
        #[cfg(target_arch = "x86_64")]
        if R::LANES > 1 && std::is_x86_feature_detected!("avx2") {
            return Some(Avx2(()));
        }
        None
    }
}

/// `f()`, compiled for AVX2 where `avx2` proves the processor has it (everything `f` inlines
/// with it); `f()` as it is otherwise.
#[inline(always)]
pub(crate) fn wide<T>(avx2: Option<Avx2>, f: impl FnOnce() -> T) -> T {
    #[cfg(target_arch = "x86_64")]
    if let Some(Avx2(())) = avx2 {
        // SAFETY: an `Avx2` exists only where the processor has AVX2.
        return unsafe { with_avx2(f) };
    }
    let _ = avx2;
    f()
}

/// `f()` compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn with_avx2<T>(f: impl FnOnce() -> T) -> T {
    f()
}

//! Flow kernels (docs/model.md §1.4): a system's RK4 step over the lanes of a [`Real`], gathered
//! once for a stretch of steps in which no lane's discrete state changes. A single run is one
//! lane of `f64`; runs in lockstep are the lanes of a wider type. The engine takes every RK4 flow
//! step of [`crate::simulate_fused`] and of [`crate::simulate_lockstep`] through one.

use crate::real::{Real, MAX_LANES};
use crate::{rk4_step, HybridSystem, State};

/// A system's RK4 step on the lanes of `R`, each lane its own system and discrete state.
pub trait FlowKernel<const N: usize, R: Real> {
    /// One classical RK4 step of size h from (t, x), x's components each across the lanes:
    /// lane i must be [`rk4_step`] of lane i's system and discrete state, to the last bit.
    fn step(&mut self, t: R, x: &[R; N], h: R) -> [R; N];

    /// The loop `stretch`, each of its steps by this kernel's [`FlowKernel::step`]. A kernel
    /// compiled in variants (for what its lanes have) overrides it to choose the variant once
    /// for the whole stretch rather than at every step: its discrete states hold throughout.
    #[inline(always)]
    fn stretch<S: Stretch<N, R>>(&mut self, stretch: S) -> S::Output {
        stretch.run(
            #[inline(always)]
            |t, x, h| self.step(t, x, h),
        )
    }
}

/// A loop of flow steps taken by one kernel (the engine's quiet stretches, docs/model.md §1.4),
/// handed to [`FlowKernel::stretch`] so that the kernel's variant is chosen outside it.
pub trait Stretch<const N: usize, R: Real> {
    /// What the loop gives back.
    type Output;

    /// The loop, each step of size h from (t, x) by `step(t, x, h)`.
    fn run<F: FnMut(R, &[R; N], R) -> [R; N]>(self, step: F) -> Self::Output;
}

/// One step: a kernel's [`FlowKernel::step`] as a stretch of one, for kernels whose `step` is
/// their [`FlowKernel::stretch`].
pub struct OneStep<const N: usize, R> {
    /// The step's start time, state and size.
    pub t: R,
    pub x: [R; N],
    pub h: R,
}

impl<const N: usize, R: Real> Stretch<N, R> for OneStep<N, R> {
    type Output = [R; N];

    #[inline(always)]
    fn run<F: FnMut(R, &[R; N], R) -> [R; N]>(self, mut step: F) -> [R; N] {
        step(self.t, &self.x, self.h)
    }
}

/// A hybrid system that gathers its flow into kernels.
pub trait LaneFlow<const N: usize>: HybridSystem<N> + Sized {
    /// The kernel of `R::LANES` copies of the system.
    type Kernel<'a, R: Real>: FlowKernel<N, R>
    where
        Self: 'a;

    /// The kernel of the lanes `sys[i]` with discrete states `d[i]`, both `R::LANES` long, valid
    /// while those discrete states hold.
    fn kernel<'a, R: Real>(sys: &[&'a Self], d: &[&'a Self::Discrete]) -> Self::Kernel<'a, R>;
}

/// The kernel of any system: each lane's [`rk4_step`] with its own flow map, one lane after the
/// other (a system's kernel for the cases its own does not cover).
pub struct ByLane<'a, const N: usize, S: HybridSystem<N>> {
    sys: [&'a S; MAX_LANES],
    d: [&'a S::Discrete; MAX_LANES],
}

impl<'a, const N: usize, S: HybridSystem<N>> ByLane<'a, N, S> {
    /// The lanes `sys[i]` with discrete states `d[i]` (at least one, at most [`MAX_LANES`]).
    pub fn new(sys: &[&'a S], d: &[&'a S::Discrete]) -> Self {
        let pick = |i: usize| i.min(sys.len() - 1);
        Self {
            sys: std::array::from_fn(|i| sys[pick(i)]),
            d: std::array::from_fn(|i| d[pick(i)]),
        }
    }
}

impl<const N: usize, R: Real, S: HybridSystem<N>> FlowKernel<N, R> for ByLane<'_, N, S> {
    #[inline]
    fn step(&mut self, t: R, x: &[R; N], h: R) -> [R; N] {
        let mut out = [[0.0; MAX_LANES]; N];
        for i in 0..R::LANES {
            let xi = State::<N>::from_fn(|j, _| x[j].lane(i));
            let y = rk4_step(self.sys[i], t.lane(i), &xi, self.d[i], h.lane(i));
            for (j, o) in out.iter_mut().enumerate() {
                o[i] = y[j];
            }
        }
        std::array::from_fn(|j| R::from_fn(|i| out[j][i]))
    }
}

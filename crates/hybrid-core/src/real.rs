//! The numbers a flow kernel computes with (docs/model.md §1.4): one `f64` for a single run, or
//! a group of lanes, one run each, for runs in lockstep. A kernel written once over [`Real`]
//! computes every lane with the operations, in the order, that the single run uses, so that each
//! lane is the single run to the last bit: IEEE addition, subtraction, multiplication, division,
//! comparison and absolute value round alike in a scalar and a vector register, and Rust never
//! fuses a multiply and an add unless asked to.

use std::ops::{Add, BitAnd, Div, Mul, Neg, Sub};

/// The most lanes a [`Real`] holds: the width a kernel's per-lane data is sized for.
pub const MAX_LANES: usize = 4;

/// A real number, or several side by side (lanes), with the operations a flow kernel needs.
/// Every operation is lane by lane, and on each lane exactly the `f64` operation.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// How many lanes one value holds (at most [`MAX_LANES`]).
    const LANES: usize;
    /// The lanes' truth values of a comparison.
    type Mask: Copy + BitAnd<Output = Self::Mask>;

    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// Lane i `f(i)`.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// The value of lane i.
    fn lane(self, i: usize) -> f64;
    /// |x|, lane by lane.
    fn abs(self) -> Self;
    /// x <= y, lane by lane (false where either is NaN).
    fn le(self, other: Self) -> Self::Mask;
    /// `v` on the lanes where `m` holds, +0.0 on the others (`if m { v } else { 0.0 }`).
    fn masked(m: Self::Mask, v: Self) -> Self;
    /// Whether every lane equals `other`'s (`==` on every lane).
    fn all_eq(self, other: Self) -> bool;
    /// Whether every lane is below `other`'s (`<` on every lane).
    fn all_lt(self, other: Self) -> bool;
    /// Whether every lane is finite.
    fn all_finite(self) -> bool;
}

impl Real for f64 {
    const LANES: usize = 1;
    type Mask = bool;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _i: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn le(self, other: Self) -> bool {
        self <= other
    }
    #[inline(always)]
    fn masked(m: bool, v: Self) -> Self {
        if m {
            v
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn all_eq(self, other: Self) -> bool {
        self == other
    }
    #[inline(always)]
    fn all_lt(self, other: Self) -> bool {
        self < other
    }
    #[inline(always)]
    fn all_finite(self) -> bool {
        self.is_finite()
    }
}

/// Four f64 lanes, one run each, in plain arrays that the compiler keeps in vector registers
/// (one AVX2 register, where a kernel is compiled for AVX2; two SSE2 registers otherwise).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(align(32))]
pub struct F64x4(pub [f64; 4]);

/// The lanes' truth values of a comparison of [`F64x4`]s.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mask4(pub [bool; 4]);

/// `[f(0), f(1), f(2), f(3)]`, written out so that it is always inlined (`array::from_fn` may
/// not be, and then the lanes leave the vector registers).
#[inline(always)]
fn four<T>(mut f: impl FnMut(usize) -> T) -> [T; 4] {
    [f(0), f(1), f(2), f(3)]
}

impl BitAnd for Mask4 {
    type Output = Mask4;
    #[inline(always)]
    fn bitand(self, o: Mask4) -> Mask4 {
        Mask4(four(|i| self.0[i] & o.0[i]))
    }
}

macro_rules! lanewise {
    ($($tr:ident $f:ident $op:tt),*) => {$(
        impl std::ops::$tr for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $f(self, o: F64x4) -> F64x4 {
                F64x4(four(|i| self.0[i] $op o.0[i]))
            }
        }
    )*};
}
lanewise!(Add add +, Sub sub -, Mul mul *, Div div /);

impl Neg for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn neg(self) -> F64x4 {
        F64x4(four(|i| -self.0[i]))
    }
}

impl Real for F64x4 {
    const LANES: usize = 4;
    type Mask = Mask4;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        F64x4([v; 4])
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        F64x4(four(f))
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        self.0[i]
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F64x4(four(|i| self.0[i].abs()))
    }
    #[inline(always)]
    fn le(self, o: Self) -> Mask4 {
        Mask4(four(|i| self.0[i] <= o.0[i]))
    }
    #[inline(always)]
    fn masked(m: Mask4, v: Self) -> Self {
        F64x4(four(|i| if m.0[i] { v.0[i] } else { 0.0 }))
    }
    #[inline(always)]
    fn all_eq(self, o: Self) -> bool {
        (0..4).fold(true, |all, i| all & (self.0[i] == o.0[i]))
    }
    #[inline(always)]
    fn all_lt(self, o: Self) -> bool {
        (0..4).fold(true, |all, i| all & (self.0[i] < o.0[i]))
    }
    #[inline(always)]
    fn all_finite(self) -> bool {
        (0..4).fold(true, |all, i| all & self.0[i].is_finite())
    }
}

/// x + k w, component by component: the state at an RK4 stage.
#[inline(always)]
pub fn axpy<R: Real, const N: usize>(x: &[R; N], k: &[R; N], w: R) -> [R; N] {
    let mut out = *x;
    for j in 0..N {
        out[j] = x[j] + k[j] * w;
    }
    out
}

/// Which of the four stages of a classical RK4 step: at t, twice at t + h/2, at t + h.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// k1, at t.
    Start,
    /// k2, at t + h/2.
    Middle,
    /// k3, at t + h/2 again.
    SecondMiddle,
    /// k4, at t + h.
    End,
}

/// One classical RK4 step of size h from (t, x) (docs/model.md §1.2), the flow map of a stage
/// given by `f(stage, t_stage, x_stage)`: the one copy of the method's stages, for a single run
/// (`f64`) and for lanes alike. A kernel's `f` is an `#[inline(always)]` closure: one that is
/// not inlined runs outside the kernel's vector code.
#[inline(always)]
pub fn rk4<R: Real, const N: usize>(
    t: R,
    x: &[R; N],
    h: R,
    mut f: impl FnMut(Stage, R, &[R; N]) -> [R; N],
) -> [R; N] {
    let half = R::splat(0.5) * h;
    let t_half = t + half;
    let k1 = f(Stage::Start, t, x);
    let k2 = f(Stage::Middle, t_half, &axpy(x, &k1, half));
    let k3 = f(Stage::SecondMiddle, t_half, &axpy(x, &k2, half));
    let k4 = f(Stage::End, t + h, &axpy(x, &k3, h));
    let w = h / R::splat(6.0);
    let two = R::splat(2.0);
    let mut out = *x;
    for j in 0..N {
        out[j] = x[j] + (k1[j] + (k2[j] + k3[j]) * two + k4[j]) * w;
    }
    out
}

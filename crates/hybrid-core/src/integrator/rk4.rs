//! Classical fourth-order Runge-Kutta on a fixed grid (docs/model.md §1.2); its stages are
//! [`crate::rk4`]'s.

use super::{StepError, Stepper};
use crate::{HybridSystem, State};

/// One classical RK4 step of size h from (t, x) with d fixed: [`crate::rk4`] over one `f64`,
/// with the system's flow map at each stage.
#[inline(always)]
pub fn rk4_step<const N: usize, S: HybridSystem<N>>(
    sys: &S,
    t: f64,
    x: &State<N>,
    d: &S::Discrete,
    h: f64,
) -> State<N> {
    let f = |_, t, x: &[f64; N]| sys.flow_map(t, &State::<N>::from(*x), d).into();
    State::<N>::from(crate::rk4(t, &(*x).into(), h, f))
}

/// Fixed-step RK4 on the grid t0 + n h anchored at the first reset.
#[derive(Debug, Clone)]
pub struct Rk4 {
    h: f64,
    /// 1e-9 h: a step shorter than this is a sliver.
    sliver: f64,
    anchor: Option<f64>,
    /// Index of the last grid point at or before the current time (an i64, which converts to
    /// f64 in one instruction where a u64 takes several; the grid has far fewer than 2^53
    /// points).
    n: i64,
}

impl Rk4 {
    /// RK4 with step `h` (s), anchored at the first reset.
    pub fn new(h: f64) -> Self {
        Self {
            h,
            sliver: 1e-9 * h,
            anchor: None,
            n: 0,
        }
    }
}

impl Rk4 {
    /// The end of the next step from t: the next grid point (skipping one closer than a
    /// sliver, after an event), or t_end if that is closer than a sliver. Advances the grid.
    #[inline(always)]
    pub fn next_time(&mut self, t: f64, t_end: f64) -> f64 {
        let anchor = self.anchor.unwrap_or(t);
        self.n += 1;
        let mut t_next = anchor + self.n as f64 * self.h;
        // Back onto the grid after an event: skip a grid point closer than a sliver.
        if t_next <= t + self.sliver {
            self.n += 1;
            t_next = anchor + self.n as f64 * self.h;
        }
        // Do not leave a sliver of a step before t_end.
        if t_next >= t_end - self.sliver {
            t_next = t_end;
        }
        t_next
    }
}

impl Rk4 {
    /// The grid as the lockstep driver's quiet rounds take it, once anchored: the anchor, the
    /// index of the last grid point, the step and the sliver.
    #[inline(always)]
    pub(crate) fn grid(&self) -> Option<(f64, i64, f64, f64)> {
        Some((self.anchor?, self.n, self.h, self.sliver))
    }

    /// The grid `steps` grid points on, after steps taken outside [`Rk4::next_time`], each to
    /// the next grid point, none skipped or cut.
    #[inline(always)]
    pub(crate) fn skip(&mut self, steps: u64) {
        self.n += steps as i64;
    }
}

impl<const N: usize> Stepper<N> for Rk4 {
    fn reset(&mut self, t: f64) {
        match self.anchor {
            None => {
                self.anchor = Some(t);
                self.n = 0;
            }
            Some(a) => self.n = ((t - a) / self.h).floor().max(0.0) as i64,
        }
    }

    #[inline]
    fn step<S: HybridSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        x: &State<N>,
        d: &S::Discrete,
        t_end: f64,
    ) -> Result<(f64, State<N>), StepError> {
        let t_next = self.next_time(t, t_end);
        Ok((t_next, rk4_step(sys, t, x, d, t_next - t)))
    }

    /// A fresh RK4 step of size tau: a fourth-order accurate state inside the step.
    fn interpolate<S: HybridSystem<N>>(
        &self,
        sys: &S,
        t: f64,
        x: &State<N>,
        d: &S::Discrete,
        tau: f64,
    ) -> State<N> {
        rk4_step(sys, t, x, d, tau)
    }
}

//! Adaptive Dormand-Prince 5(4) with its fourth-order continuous extension (docs/model.md §1.2).

use super::{Dopri5Options, StepError, Stepper};
use crate::{HybridSystem, State};

// Dormand-Prince 5(4) tableau (Dormand and Prince 1980; Hairer, Norsett, Wanner, "Solving ODEs I").
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Continuous extension (dense output) coefficients, as in Hairer's DOPRI5.
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Adaptive Dormand-Prince 5(4), first same as last, with dense output of the last step.
#[derive(Debug, Clone)]
pub struct Dopri5<const N: usize> {
    opts: Dopri5Options,
    h: f64,
    fsal: Option<State<N>>,
    /// Dense output of the last accepted step: y(theta) = r1 + theta (r2 + (1 - theta) (r3 +
    /// theta (r4 + (1 - theta) r5))), theta = tau / h_last.
    rcont: [State<N>; 5],
    h_last: f64,
}

impl<const N: usize> Dopri5<N> {
    /// The method with tolerances and step bounds `opts`.
    pub fn new(opts: Dopri5Options) -> Self {
        Self {
            opts,
            h: opts.h_init.min(opts.h_max),
            fsal: None,
            rcont: [State::<N>::zeros(); 5],
            h_last: 0.0,
        }
    }

    fn error_norm(&self, x: &State<N>, x_new: &State<N>, err: &State<N>) -> f64 {
        let mut acc = 0.0;
        for i in 0..N {
            let sc = self.opts.atol + self.opts.rtol * x[i].abs().max(x_new[i].abs());
            let e = err[i] / sc;
            acc += e * e;
        }
        (acc / N.max(1) as f64).sqrt()
    }
}

impl<const N: usize> Stepper<N> for Dopri5<N> {
    fn reset(&mut self, _t: f64) {
        self.fsal = None;
    }

    fn step<S: HybridSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        x: &State<N>,
        d: &S::Discrete,
        t_end: f64,
    ) -> Result<(f64, State<N>), StepError> {
        let k1 = match self.fsal {
            Some(k) => k,
            None => sys.flow_map(t, x, d),
        };
        loop {
            let mut h = self.h.min(self.opts.h_max);
            let mut last = false;
            if t + h >= t_end - 1e-12 * h.max(t_end.abs() * f64::EPSILON) {
                h = t_end - t;
                last = true;
            }
            if h < self.opts.h_min && !last {
                return Err(StepError::Underflow);
            }
            let k2 = sys.flow_map(t + C2 * h, &(x + k1 * (A21 * h)), d);
            let k3 = sys.flow_map(t + C3 * h, &(x + (k1 * A31 + k2 * A32) * h), d);
            let k4 = sys.flow_map(t + C4 * h, &(x + (k1 * A41 + k2 * A42 + k3 * A43) * h), d);
            let k5 = sys.flow_map(
                t + C5 * h,
                &(x + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h),
                d,
            );
            let k6 = sys.flow_map(
                t + h,
                &(x + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h),
                d,
            );
            let x_new = x + (k1 * A71 + k3 * A73 + k4 * A74 + k5 * A75 + k6 * A76) * h;
            let t_new = if last { t_end } else { t + h };
            let k7 = sys.flow_map(t_new, &x_new, d);
            let err = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
            let en = self.error_norm(x, &x_new, &err);
            if en.is_finite() && en <= 1.0 {
                let ydiff = x_new - x;
                let bspl = k1 * h - ydiff;
                self.rcont = [
                    *x,
                    ydiff,
                    bspl,
                    ydiff - k7 * h - bspl,
                    (k1 * D1 + k3 * D3 + k4 * D4 + k5 * D5 + k6 * D6 + k7 * D7) * h,
                ];
                self.h_last = h;
                self.fsal = Some(k7);
                let factor = if en == 0.0 {
                    5.0
                } else {
                    (0.9 * en.powf(-0.2)).clamp(0.2, 5.0)
                };
                if !last {
                    self.h = h * factor;
                }
                return Ok((t_new, x_new));
            }
            let factor = if en.is_finite() {
                (0.9 * en.powf(-0.2)).clamp(0.2, 1.0)
            } else {
                0.2
            };
            self.h = h * factor;
            if self.h < self.opts.h_min {
                // A trial that is not finite even this short: the flow map itself is not.
                return Err(match en.is_finite() {
                    true => StepError::Underflow,
                    false => StepError::NonFinite,
                });
            }
        }
    }

    fn interpolate<S: HybridSystem<N>>(
        &self,
        _sys: &S,
        _t: f64,
        _x: &State<N>,
        _d: &S::Discrete,
        tau: f64,
    ) -> State<N> {
        let theta = tau / self.h_last;
        let theta1 = 1.0 - theta;
        let r = &self.rcont;
        r[0] + (r[1] + (r[2] + (r[3] + r[4] * theta1) * theta) * theta1) * theta
    }
}

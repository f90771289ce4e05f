//! Integrators for the flow (docs/model.md §1.2): the [`Stepper`] trait the engine drives, and
//! two implementations, fixed-step [`Rk4`] and adaptive [`Dopri5`] with dense output. Neither
//! allocates. Another method is added by implementing [`Stepper`] and passing it to
//! [`crate::simulate_with`].

mod dopri5;
mod rk4;

pub use dopri5::Dopri5;
pub use rk4::{rk4_step, Rk4};

use crate::{HybridSystem, ParamError, State};

/// Which integrator the engine uses during flows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Classical fixed-step fourth-order Runge-Kutta with step `h` seconds on the grid
    /// t = t0 + n h, computed from n so that long runs do not accumulate rounding in t. A step
    /// cut short by an event, or a jump, is followed by a partial step back onto the grid.
    Rk4 {
        /// Step size in seconds (> 0).
        h: f64,
    },
    /// Adaptive Dormand-Prince 5(4) with its fourth-order continuous extension.
    Dopri5(Dopri5Options),
}

/// Tolerances and step bounds of the adaptive integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5Options {
    /// Relative tolerance per component.
    pub rtol: f64,
    /// Absolute tolerance per component.
    pub atol: f64,
    /// First trial step (s).
    pub h_init: f64,
    /// Largest step (s).
    pub h_max: f64,
    /// Smallest step (s); below it the run ends with [`crate::Termination::StepSizeUnderflow`].
    pub h_min: f64,
}

impl Default for Dopri5Options {
    fn default() -> Self {
        Self {
            rtol: 1e-8,
            atol: 1e-10,
            h_init: 1e-3,
            h_max: f64::INFINITY,
            h_min: 1e-14,
        }
    }
}

impl Integrator {
    /// Checks the step sizes and tolerances.
    pub fn validate(&self) -> Result<(), ParamError> {
        use crate::param::positive;
        match self {
            Integrator::Rk4 { h } => positive("step", *h),
            Integrator::Dopri5(o) => {
                positive("rtol", o.rtol)?;
                positive("atol", o.atol)?;
                // The largest step may be infinite (no bound), never zero or NaN.
                if o.h_max.is_nan() || o.h_max <= 0.0 {
                    return Err(ParamError::new(
                        "max_step",
                        format!("must be > 0 (got {})", o.h_max),
                    ));
                }
                positive("h_min", o.h_min)?;
                positive("h_init", o.h_init)?;
                if o.h_max < o.h_min {
                    return Err(ParamError::new(
                        "max_step",
                        format!("must be >= h_min = {} (got {})", o.h_min, o.h_max),
                    ));
                }
                Ok(())
            }
        }
    }
}

/// Why a [`Stepper`] could not take a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepError {
    /// The adaptive integrator could not meet its tolerance above `h_min` (the run ends with
    /// [`crate::Termination::StepSizeUnderflow`]).
    Underflow,
    /// The trial steps were not finite down to `h_min`: the flow map is not finite at or just
    /// ahead of the state, and no step size gives a finite step (the run ends with
    /// [`crate::Termination::NonFinite`], as a fixed-step method's run does).
    NonFinite,
}

/// A one-step method as the engine sees it. The engine calls [`Stepper::reset`] at the start,
/// after every jump and after a step cut short at a located event; [`Stepper::step`] for every
/// step of a flow; and [`Stepper::interpolate`] to locate an event inside the last step.
pub trait Stepper<const N: usize> {
    /// Forget everything carried between steps (FSAL stage, grid anchor) and restart at `t`:
    /// called at the start, after every jump and after a step cut short by event location.
    fn reset(&mut self, t: f64);

    /// Advance from (t, x) with d fixed, never beyond `t_end`. Returns the end time and state of
    /// an accepted step, or why no step could be taken.
    fn step<S: HybridSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        x: &State<N>,
        d: &S::Discrete,
        t_end: f64,
    ) -> Result<(f64, State<N>), StepError>;

    /// The state at t + tau, 0 < tau <= h, inside the step just taken from (t, x).
    fn interpolate<S: HybridSystem<N>>(
        &self,
        sys: &S,
        t: f64,
        x: &State<N>,
        d: &S::Discrete,
        tau: f64,
    ) -> State<N>;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Sets;

    /// dx/dt = A x with A the generator of a rotation: exact solution known.
    struct Rotation;
    impl HybridSystem<2> for Rotation {
        type Discrete = ();
        type Event = ();
        fn flow_map(&self, _t: f64, x: &State<2>, _d: &()) -> State<2> {
            State::<2>::new(-x[1], x[0])
        }
        fn sets(&self, _: f64, _: &State<2>, _: &()) -> Sets {
            Sets {
                flow: true,
                jump: false,
            }
        }
        fn jump_map(&self, _: f64, x: &State<2>, _: &()) -> (State<2>, (), ()) {
            (*x, (), ())
        }
    }

    #[test]
    fn dopri5_meets_tolerance_and_dense_output_is_accurate() {
        let mut st = Dopri5::<2>::new(Dopri5Options {
            rtol: 1e-10,
            atol: 1e-12,
            ..Default::default()
        });
        let mut t = 0.0;
        let mut x = State::<2>::new(1.0, 0.0);
        while t < 10.0 {
            let (tn, xn) = st.step(&Rotation, t, &x, &(), 10.0).unwrap();
            for k in 1..=4 {
                let tau = (tn - t) * k as f64 / 4.0;
                let xi = st.interpolate(&Rotation, t, &x, &(), tau);
                let s = t + tau;
                assert!((xi[0] - s.cos()).abs() < 1e-8, "dense output at {s}");
                assert!((xi[1] - s.sin()).abs() < 1e-8, "dense output at {s}");
            }
            t = tn;
            x = xn;
        }
        assert_eq!(t, 10.0);
        assert!((x[0] - 10f64.cos()).abs() < 1e-8);
        assert!((x[1] - 10f64.sin()).abs() < 1e-8);
    }

    #[test]
    fn rk4_is_fourth_order() {
        let err = |h: f64| {
            let mut st = Rk4::new(h);
            Stepper::<2>::reset(&mut st, 0.0);
            let mut t = 0.0;
            let mut x = State::<2>::new(1.0, 0.0);
            while t < 1.0 {
                let (tn, xn) = st.step(&Rotation, t, &x, &(), 1.0).unwrap();
                t = tn;
                x = xn;
            }
            assert_eq!(t, 1.0);
            ((x[0] - 1f64.cos()).powi(2) + (x[1] - 1f64.sin()).powi(2)).sqrt()
        };
        let ratio = err(0.01) / err(0.005);
        assert!((14.0..18.0).contains(&ratio), "error ratio {ratio}");
    }
}

//! Nonholonomic unicycle hybrid extremum seeking H_nh (docs/model.md §6.2, (6.3)).
//!
//! The thesis's printed unicycle flow map cannot be decoded; hsim uses forward-velocity source
//! seeking with constant turning (Zhang, Arnold, Ghods, Siranosian and Krstic, Systems & Control
//! Letters 2007), written for minimisation.

mod kernel;
mod stochastic;

use kernel::Flow;
pub use stochastic::StochasticUnicycleEsc;

use crate::geometry::{State, Vec2};
use crate::{Dither, FlowLaw, Held, Logic, PhaseNoise, Setting};
use hybrid_core::param::{finite, positive, ParamError};
use hybrid_core::{Integrator, Real};

/// Gains of the unicycle law (docs/model.md §6.2: c_g = 0.8 gives the point mass's averaged
/// rate with a = 0.01).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct UnicycleParams {
    /// Dither frequency w (rad/s).
    pub omega: f64,
    /// Dither amplitude a.
    pub a: f64,
    /// Gradient gain c_g.
    pub c_g: f64,
    /// Washout rate h (1/s).
    pub h: f64,
    /// Frequency reduction factor k1: the turning rate is w / k1.
    pub k1: f64,
}

impl Default for UnicycleParams {
    fn default() -> Self {
        Self {
            omega: 1000.0,
            a: 0.01,
            c_g: 0.8,
            h: 1.0,
            k1: 8.0,
        }
    }
}

impl UnicycleParams {
    /// Every gain finite and > 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("omega", self.omega)?;
        positive("a", self.a)?;
        positive("c_g", self.c_g)?;
        positive("h", self.h)?;
        positive("k1", self.k1)
    }
}

/// The default initial heading theta(0) (rad).
pub const DEFAULT_HEADING: f64 = 0.1;

/// The unicycle hybrid ESC law. Continuous state (x1, x2, theta, nu): position, heading and the
/// washout filter of the measurement.
///
/// - u = -c_g (J_q(x) - nu) sin wt + a w cos wt        (forward speed)
/// - dx/dt = u (cos theta, sin theta) - epsilon s(x)
/// - dtheta/dt = w0 = w / k1
/// - dnu/dt = h (J_q(x) - nu)
#[derive(Debug, Clone, PartialEq)]
pub struct UnicycleEsc {
    params: UnicycleParams,
    theta0: f64,
    dither: Dither,
    /// (sin, cos) of the heading theta(t) = theta0 + w0 t, tabulated like the dither: the
    /// heading turns at the constant rate w0 = w / k1 and no jump changes it (docs/model.md
    /// §6.2). The table holds theta0 + w0 t_k by the angle sum from w0 t_k; off the grid the
    /// sum is taken of the computed sin and cos of w0 t.
    heading: Dither,
    /// The heading's table lies on the dither's grid: one grid index serves both.
    shared_grid: bool,
    /// The turn rate w0 = w / k1 and the dither's speed amplitude a w, computed once (the same
    /// numbers the stages would compute).
    w0: f64,
    aw: f64,
    /// (sin theta0, cos theta0).
    start_heading: (f64, f64),
}

impl UnicycleEsc {
    /// The law with gains `params` and initial heading `theta0`, its dither tabulated for
    /// `integrator` ([`Dither::for_integrator`]).
    pub fn new(
        params: UnicycleParams,
        theta0: f64,
        integrator: &Integrator,
    ) -> Result<Self, ParamError> {
        params.validate()?;
        finite("heading", &[theta0])?;
        let start_heading = theta0.sin_cos();
        let dither = Dither::for_integrator(params.omega, integrator);
        let heading = Dither::for_integrator(params.omega / params.k1, integrator)
            .map_table(|sc| angle_sum(start_heading, sc));
        Ok(Self {
            params,
            theta0,
            shared_grid: dither.same_grid(&heading),
            w0: params.omega / params.k1,
            aw: params.a * params.omega,
            dither,
            heading,
            start_heading,
        })
    }

    /// The law with the stochastic dither w t + `noise` (docs/model.md §6.6).
    pub fn with_phase_noise(self, noise: PhaseNoise) -> StochasticUnicycleEsc {
        StochasticUnicycleEsc { law: self, noise }
    }

    /// The gains.
    pub fn params(&self) -> &UnicycleParams {
        &self.params
    }
}

/// The gains of (6.3) on the lanes of `R`, as the law combines them: -c_g, a w, h and the turn
/// rate w0 = w / k1. The one copy of the law's unsaturated rates, for the scalar flow map and
/// the kernel alike.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Gains<R> {
    neg_cg: R,
    aw: R,
    h: R,
    w0: R,
}

impl<R: Real> Gains<R> {
    /// Lane i's gains from its law `law(i)`.
    #[inline(always)]
    pub(crate) fn lanes<'p>(law: impl Fn(usize) -> &'p UnicycleEsc) -> Self {
        Self {
            neg_cg: R::from_fn(|i| -law(i).params.c_g),
            aw: R::from_fn(|i| law(i).aw),
            h: R::from_fn(|i| law(i).params.h),
            w0: R::from_fn(|i| law(i).w0),
        }
    }

    /// The turn rate w0 = w / k1.
    #[inline(always)]
    pub(crate) fn turn_rate(&self) -> R {
        self.w0
    }

    /// The rates (6.3) at the unsaturated forward speed u = (J_q - nu) g + a w cos wt,
    /// g = -c_g sin wt, at the dither (s, c) = (sin wt, cos wt), with the heading's
    /// (sin, cos) and rate `heading`, under the perturbation `e`: u (cos theta, sin theta) is
    /// distributed as (J_q - nu) (g cos theta) + a w cos wt cos theta, so that J_q, the end of
    /// the stage's chain of dependent operations, reaches the rate through one multiply and one
    /// add (the rest depends on t alone and is computed beside it; docs/performance.md).
    #[inline(always)]
    pub(crate) fn rates(
        &self,
        (s, c): (R, R),
        ((sh, ch), rate): ((R, R), R),
        nu: R,
        jq: R,
        e: [R; 2],
    ) -> [R; 4] {
        let g = self.neg_cg * s;
        let base = self.aw * c;
        let dj = jq - nu;
        [
            dj * (g * ch) + (base * ch - e[0]),
            dj * (g * sh) + (base * sh - e[1]),
            rate,
            self.h * dj,
        ]
    }

    /// The vehicle at forward speed u along the heading whose (sin, cos) and rate are `heading`,
    /// under the perturbation e, the washout `nu` driven by J_q (between samples, (6.10): u and
    /// J_q as held).
    #[inline(always)]
    pub(crate) fn speed_rates(
        &self,
        ((sh, ch), rate): ((R, R), R),
        u: R,
        nu: R,
        jq: R,
        e: [R; 2],
    ) -> [R; 4] {
        [u * ch - e[0], u * sh - e[1], rate, self.h * (jq - nu)]
    }
}

impl UnicycleEsc {
    /// The gains as [`Gains`] of one f64.
    #[inline(always)]
    fn gains(&self) -> Gains<f64> {
        Gains::lanes(|_| self)
    }

    /// Whether the heading turns at w0 itself: no turn rate limit below it (docs/model.md
    /// (6.9)).
    #[inline(always)]
    fn turns_freely(&self, setting: &Setting) -> bool {
        !matches!(setting.limits.max_turn_rate, Some(m) if self.w0.abs() > m)
    }

    /// sin and cos of the heading theta(t) = theta0 + w0 t, with the turn rate w0 = w / k1 or
    /// its saturation (docs/model.md (6.9)), and that rate. Unsaturated, from the heading's
    /// table, at the dither's grid index `k` when the grids are one: no sin/cos per stage.
    #[inline(always)]
    fn heading_at(&self, t: f64, k: Option<i64>, setting: &Setting) -> ((f64, f64), f64) {
        if !self.turns_freely(setting) {
            let rate = setting.limits.turn_rate(self.w0);
            return (self.saturated_heading(t, rate), rate);
        }
        (self.free_heading(t, k), self.w0)
    }

    /// sin and cos of theta0 + w0 t, from the heading's table (at the dither's grid index `k`
    /// where the grids are one), or computed by the angle sum.
    #[inline(always)]
    fn free_heading(&self, t: f64, k: Option<i64>) -> (f64, f64) {
        let k = match self.shared_grid {
            true => k,
            false => self.heading.grid_index(t),
        };
        match k.and_then(|k| self.heading.tabulated(k)) {
            Some(sc) => sc,
            None => angle_sum(self.start_heading, self.heading.computed(t)),
        }
    }

    /// The dither's and the free heading's (sin, cos) at t, as the flow map looks them up
    /// ((sin wt, cos wt, sin theta, cos theta)), and t's grid index on the dither's grid; t is
    /// expected at the index `guess` where given ([`Dither::sin_cos_near`]).
    #[inline(always)]
    fn trig(&self, t: f64, guess: Option<i64>) -> ([f64; 4], Option<i64>) {
        let ((s, c), k) = match guess {
            Some(g) => self.dither.sin_cos_near(t, g),
            None => self.dither.sin_cos_indexed(t),
        };
        let (sh, ch) = self.free_heading(t, k);
        ([s, c, sh, ch], k)
    }

    /// Whether `other` looks up the same dither and heading at every t.
    #[inline]
    fn same_trig(&self, other: &UnicycleEsc) -> bool {
        self.dither.same_as(&other.dither)
            && self.heading.same_as(&other.heading)
            && self.theta0.to_bits() == other.theta0.to_bits()
    }

    /// (sin wt, cos wt) from the table at grid index `k`, or computed.
    #[inline(always)]
    fn dither_at(&self, t: f64, k: Option<i64>) -> (f64, f64) {
        match k.and_then(|k| self.dither.tabulated(k)) {
            Some(sc) => sc,
            None => self.dither.computed(t),
        }
    }

    /// sin and cos of theta0 + rate t, out of line: the unsaturated flow map keeps no frame for it.
    #[inline(never)]
    fn saturated_heading(&self, t: f64, rate: f64) -> (f64, f64) {
        (self.theta0 + rate * t).sin_cos()
    }

    /// The forward speed for the dither's (sin, cos).
    #[inline(always)]
    fn speed_with(&self, (s, c): (f64, f64), x: &State<4>, jq: f64, setting: &Setting) -> f64 {
        let p = &self.params;
        setting.limits.speed(-p.c_g * (jq - x[3]) * s + self.aw * c)
    }

    /// The vehicle at forward speed u along the heading whose (sin, cos) and rate are `heading`,
    /// under the perturbation e, the washout driven by J_q.
    #[inline(always)]
    fn rates(
        &self,
        ((sh, ch), rate): ((f64, f64), f64),
        x: &State<4>,
        u: f64,
        jq: f64,
        e: Vec2,
    ) -> State<4> {
        // x[2] integrates the same heading, for the log.
        let r = self
            .gains()
            .speed_rates(((sh, ch), rate), u, x[3], jq, [e[0], e[1]]);
        State::<4>::from(r)
    }
}

impl FlowLaw<4> for UnicycleEsc {
    /// The position is (x1, x2) of the state.
    const POSITION_IS_STATE: bool = true;

    #[inline]
    fn flow_map(&self, t: f64, x: &State<4>, logic: &Logic, setting: &Setting) -> State<4> {
        let (jq, e) = setting.measure(t, &Vec2::new(x[0], x[1]), logic);
        let k = self.dither.grid_index(t);
        let sc = self.dither_at(t, k);
        if setting.limits.max_speed.is_some() {
            let u = self.speed_with(sc, x, jq, setting);
            return self.rates(self.heading_at(t, k, setting), x, u, jq, e);
        }
        let heading = self.heading_at(t, k, setting);
        State::<4>::from(self.gains().rates(sc, heading, x[3], jq, [e[0], e[1]]))
    }

    fn command(&self, t: f64, x: &State<4>, jq: f64, setting: &Setting) -> Vec2 {
        Vec2::new(self.speed_with(self.dither.sin_cos(t), x, jq, setting), 0.0)
    }

    /// Between samples: the held forward speed along the turning heading, and the washout
    /// driven by J_q as held (docs/model.md (6.10)).
    fn held_flow_map(
        &self,
        t: f64,
        x: &State<4>,
        logic: &Logic,
        held: &Held,
        setting: &Setting,
    ) -> State<4> {
        let (jq, e) = setting.held_measure(t, &Vec2::new(x[0], x[1]), logic, held);
        let heading = self.heading_at(t, self.dither.grid_index(t), setting);
        self.rates(heading, x, held.u[0], jq, e)
    }

    // The law's own kernel: its `kernel::Flow` as columns.
    crate::controller::columns_kernel!(Flow, 4, 4);

    #[inline]
    fn position(&self, _t: f64, x: &State<4>) -> Vec2 {
        Vec2::new(x[0], x[1])
    }

    #[inline]
    fn heading(&self, _t: f64, x: &State<4>) -> f64 {
        x[2]
    }

    /// x(0) = x0, theta(0) = theta0, nu(0) = J(x0).
    fn initial_state(&self, start: &Vec2, setting: &Setting) -> State<4> {
        let j0 = setting.signal_measured(0.0, start);
        State::<4>::new(start[0], start[1], self.theta0, j0)
    }

    fn state_names(&self) -> Vec<&'static str> {
        vec!["x", "y", "heading", "nu"]
    }
}

/// sin and cos of theta0 + phi from those of theta0 and of phi.
#[inline(always)]
fn angle_sum((s0, c0): (f64, f64), (s, c): (f64, f64)) -> (f64, f64) {
    (s0 * c + c0 * s, c0 * c - s0 * s)
}

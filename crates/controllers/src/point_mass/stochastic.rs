//! The point-mass law with a stochastic dither (docs/model.md §6.6, (6.13)) and its flow kernel
//! (§1.4): the lanes' phases looked up at the stage times, the rates written once for a single
//! run and for runs in lockstep.

use super::{Gains, PointMassEsc};
use crate::columns::{lane, ColumnFlow, Flags, Measure, Memos, Variant};
use crate::geometry::{State, Vec2};
use crate::{FlowLaw, HybridController, Logic, PhaseNoise, Setting};
use hybrid_core::{Real, MAX_LANES};

/// The point-mass law with a stochastic dither (docs/model.md §6.6, (6.13)): the state holds the
/// mean position m, the vehicle is at m + a (sin phi, cos phi), and m moves by the descent alone,
/// so that no derivative of the Brownian phase enters. Its own type, so that the sinusoidal law's
/// hot loop has no branch for it.
#[derive(Debug, Clone, PartialEq)]
pub struct StochasticPointMassEsc {
    pub(super) law: PointMassEsc,
    pub(super) noise: PhaseNoise,
}

impl StochasticPointMassEsc {
    /// (sin phi(t), cos phi(t)).
    #[inline(always)]
    fn dither(&self, t: f64) -> (f64, f64) {
        self.noise.sin_cos(self.law.params.omega, t)
    }
}

impl FlowLaw<4> for StochasticPointMassEsc {
    crate::controller::columns_kernel!(Flow, 4, 2);

    /// (6.13): m' = -k xi - e at the vehicle m + a (sin phi, cos phi), xi as the sinusoid's
    /// filter demodulating with (sin phi, cos phi).
    #[inline]
    fn flow_map(&self, t: f64, x: &State<4>, logic: &Logic, setting: &Setting) -> State<4> {
        let p = &self.law.params;
        let sc = self.dither(t);
        let pos = Vec2::new(x[0] + p.a * sc.0, x[1] + p.a * sc.1);
        let (jq, e) = setting.measure(t, &pos, logic);
        let v = Vec2::new(-p.k * x[2], -p.k * x[3]);
        self.law.rates(sc, x, v, jq, e)
    }

    /// m + a (sin phi(t), cos phi(t)).
    #[inline]
    fn position(&self, t: f64, x: &State<4>) -> Vec2 {
        let (s, c) = self.dither(t);
        let a = self.law.params.a;
        Vec2::new(x[0] + a * s, x[1] + a * c)
    }

    /// m(0) = x0, so that the vehicle starts at x0 + a (0, 1), as with the sinusoid.
    fn initial_state(&self, start: &Vec2, _setting: &Setting) -> State<4> {
        State::<4>::new(start[0], start[1], 0.0, 0.0)
    }

    fn state_names(&self) -> Vec<&'static str> {
        vec!["m_x", "m_y", "xi_x", "xi_y"]
    }
}

/// What the flow map (6.13) of every lane reads: gains, a, -k and the measurement as lanes of
/// `R`, and each lane's law for its phase.
pub struct Flow<'a, R: Real> {
    gains: Gains<R>,
    a: R,
    neg_k: R,
    measure: Measure<'a, R>,
    laws: [&'a StochasticPointMassEsc; MAX_LANES],
}

impl<'a, R: Real> Flow<'a, R> {
    /// The lanes' flow, or None if a lane is outside what the columns cover: a held sample, or
    /// a measurement [`Measure::of`] does not cover.
    fn gather(c: &[&'a HybridController<StochasticPointMassEsc>], d: &[&'a Logic]) -> Option<Self> {
        let lane = |i: usize| lane(c, d, i);
        let measure = Measure::of(c, d)?;
        if measure.held.is_some() {
            return None;
        }
        let params = |i: usize| &lane(i).0.law.law.params;
        Some(Flow {
            gains: Gains::lanes(params),
            a: R::from_fn(|i| params(i).a),
            neg_k: R::from_fn(|i| -params(i).k),
            measure,
            laws: std::array::from_fn(|i| &lane(i).0.law),
        })
    }
}

impl<R: Real> ColumnFlow<R, 4, 2> for Flow<'_, R> {
    /// Each lane has a phase path of its own.
    #[inline(always)]
    fn shared(&self) -> bool {
        false
    }

    /// (sin phi(t), cos phi(t)) of lane i; the phase is on no grid.
    #[inline(always)]
    fn look(&self, i: usize, t: f64, _guess: Option<i64>) -> ([f64; 2], Option<i64>) {
        let (s, c) = self.laws[i].dither(t);
        ([s, c], None)
    }

    #[inline(always)]
    fn flags(&self) -> Flags {
        self.measure.flags()
    }

    /// The flow map (6.13) of every lane at its time `t` with (sin phi, cos phi) = `[s, c]`, as
    /// [`StochasticPointMassEsc::flow_map`] computes it, operation for operation (no lane holds
    /// a sample: `V::HELD` is never set).
    #[inline(always)]
    fn rates<V: Variant>(&self, t: R, x: &[R; 4], [s, c]: [R; 2], memos: &mut Memos) -> [R; 4] {
        let pos = [x[0] + self.a * s, x[1] + self.a * c];
        let (jq, e) = self.measure.at::<V>(t, pos, memos);
        let v = [self.neg_k * x[2], self.neg_k * x[3]];
        self.gains.rates((s, c), [x[2], x[3]], v, jq, e)
    }
}

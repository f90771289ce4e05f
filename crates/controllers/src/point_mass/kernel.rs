//! The point mass's flow kernel (docs/model.md §1.4, §6.1): RK4 steps of [`PointMassEsc`] on the
//! lanes of a [`Real`], one f64 for a single run or four for runs in lockstep, with the law's
//! gains, the quadratic signal and the perturbation's window gathered once for a stretch of steps
//! in which no lane's logic state changes. The law's rates are [`Gains`]' (the scalar flow map's
//! own), the stages [`crate::columns::Columns`]', the measurement [`Measure`]'s: each lane
//! computes what `hybrid_core::rk4_step` of its controller computes, to the last bit.

use super::{Gains, PointMassEsc};
use crate::columns::{lane, ColumnFlow, Flags, Measure, Memos, Variant};
use crate::{Dither, HybridController, Logic};
use hybrid_core::{Real, MAX_LANES};

/// What the flow map of every lane reads: gains and measurement as lanes of `R`, and per lane
/// what stays scalar (the dither's table, a stored obstacle's barrier).
pub struct Flow<'a, R: Real> {
    gains: Gains<R>,
    measure: Measure<'a, R>,
    /// Each lane's dither.
    dithers: [&'a Dither; MAX_LANES],
    /// Every lane's dither is lane 0's.
    shared: bool,
}

impl<'a, R: Real> Flow<'a, R> {
    /// The lanes' flow, or None if a lane is outside what the columns cover.
    pub(super) fn gather(
        c: &[&'a HybridController<PointMassEsc>],
        d: &[&'a Logic],
    ) -> Option<Self> {
        let lane = |i: usize| lane(c, d, i);
        if !(0..R::LANES).all(|i| lane(i).0.setting.limits.max_speed.is_none()) {
            return None;
        }
        let measure = Measure::of(c, d)?;
        let dithers: [&Dither; MAX_LANES] = std::array::from_fn(|i| &lane(i).0.law.dither);
        Some(Flow {
            gains: Gains::lanes(|i| &lane(i).0.law.params),
            measure,
            shared: (1..R::LANES).all(|i| dithers[i].same_as(dithers[0])),
            dithers,
        })
    }
}

impl<'a, R: Real> ColumnFlow<R, 4, 2> for Flow<'a, R> {
    #[inline(always)]
    fn shared(&self) -> bool {
        self.shared
    }

    /// (sin, cos) of lane i's dither at t ([`Dither::sin_cos_near`] where t is expected at the
    /// grid index `guess`).
    #[inline(always)]
    fn look(&self, i: usize, t: f64, guess: Option<i64>) -> ([f64; 2], Option<i64>) {
        let d = self.dithers[i];
        let ((s, c), k) = match guess {
            Some(g) => d.sin_cos_near(t, g),
            None => d.sin_cos_indexed(t),
        };
        ([s, c], k)
    }

    #[inline(always)]
    fn flags(&self) -> Flags {
        self.measure.flags()
    }

    /// The flow map (6.1)-(6.2) of every lane at its time `t` with the dither `[s, c]`: J_q and
    /// the perturbation ([`Measure::at`]) and the law's rates; between samples (`V::HELD`), the
    /// held velocity and J_q (6.10).
    #[inline(always)]
    fn rates<V: Variant>(&self, t: R, x: &[R; 4], [s, c]: [R; 2], memos: &mut Memos) -> [R; 4] {
        let sc = (s, c);
        let xi = [x[2], x[3]];
        if let (true, Some(held)) = (V::HELD, &self.measure.held) {
            let e = self.measure.e::<V>([x[0], x[1]]);
            return self.gains.rates(sc, xi, held.u, held.jq, e);
        }
        let (jq, e) = self.measure.at::<V>(t, [x[0], x[1]], memos);
        self.gains.rates(sc, xi, self.gains.velocity(sc, xi), jq, e)
    }
}

//! The unicycle's flow kernel (docs/model.md §1.4, §6.2): RK4 steps of [`UnicycleEsc`] on the
//! lanes of a [`Real`], one f64 for a single run or four for runs in lockstep, with the law's
//! gains, the quadratic signal and the perturbation's window gathered once for a stretch of steps
//! in which no lane's logic state changes. The law's rates are [`Gains`]' (the scalar flow map's
//! own), the dither's and the heading's (sin, cos) [`UnicycleEsc::trig`]'s, the stages
//! [`crate::columns::Columns`]', the measurement [`Measure`]'s: each lane computes what
//! `hybrid_core::rk4_step` of its controller computes, to the last bit.

use super::{Gains, UnicycleEsc};
use crate::columns::{lane, ColumnFlow, Flags, Measure, Memos, Variant};
use crate::{HybridController, Logic};
use hybrid_core::{Real, MAX_LANES};

/// What the flow map of every lane reads: gains and measurement as lanes of `R`, and per lane
/// what stays scalar (the dither's and the heading's tables, a stored obstacle's barrier).
pub struct Flow<'a, R: Real> {
    gains: Gains<R>,
    measure: Measure<'a, R>,
    /// Each lane's law, for its dither and heading.
    laws: [&'a UnicycleEsc; MAX_LANES],
    /// Every lane's looks up what lane 0's does.
    shared: bool,
}

impl<'a, R: Real> Flow<'a, R> {
    /// The lanes' flow, or None if a lane is outside what the columns cover.
    pub(super) fn gather(c: &[&'a HybridController<UnicycleEsc>], d: &[&'a Logic]) -> Option<Self> {
        let lane = |i: usize| lane(c, d, i);
        let covered = |i: usize| {
            let st = &lane(i).0.setting;
            st.limits.max_speed.is_none() && lane(i).0.law.turns_freely(st)
        };
        if !(0..R::LANES).all(covered) {
            return None;
        }
        let measure = Measure::of(c, d)?;
        let laws: [&UnicycleEsc; MAX_LANES] = std::array::from_fn(|i| &lane(i).0.law);
        Some(Flow {
            gains: Gains::lanes(|i| laws[i]),
            measure,
            shared: (1..R::LANES).all(|i| laws[i].same_trig(laws[0])),
            laws,
        })
    }
}

impl<'a, R: Real> ColumnFlow<R, 4, 4> for Flow<'a, R> {
    #[inline(always)]
    fn shared(&self) -> bool {
        self.shared
    }

    /// (sin wt, cos wt, sin theta, cos theta) of lane i at t ([`UnicycleEsc::trig`]).
    #[inline(always)]
    fn look(&self, i: usize, t: f64, guess: Option<i64>) -> ([f64; 4], Option<i64>) {
        self.laws[i].trig(t, guess)
    }

    #[inline(always)]
    fn flags(&self) -> Flags {
        self.measure.flags()
    }

    /// The flow map (6.3) of every lane at its time `t` with the dither and the heading
    /// (sin wt, cos wt, sin theta, cos theta): J_q and the perturbation ([`Measure::at`]) and the
    /// law's rates; between samples (`V::HELD`), the held forward speed along the heading and the
    /// washout driven by J_q as held (6.10).
    #[inline(always)]
    fn rates<V: Variant>(
        &self,
        t: R,
        x: &[R; 4],
        [s, c, sh, ch]: [R; 4],
        memos: &mut Memos,
    ) -> [R; 4] {
        if let (true, Some(held)) = (V::HELD, &self.measure.held) {
            let e = self.measure.e::<V>([x[0], x[1]]);
            let heading = ((sh, ch), self.gains.turn_rate());
            return self.gains.speed_rates(heading, held.u[0], x[3], held.jq, e);
        }
        let (jq, e) = self.measure.at::<V>(t, [x[0], x[1]], memos);
        let heading = ((sh, ch), self.gains.turn_rate());
        self.gains.rates((s, c), heading, x[3], jq, e)
    }
}

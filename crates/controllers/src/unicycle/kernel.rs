//! The unicycle's flow kernel (docs/model.md §1.4, §6.2): RK4 steps of [`UnicycleEsc`] on the
//! lanes of a [`Real`], one f64 for a single run or four for runs in lockstep, with the law's
//! gains, the quadratic signal and the perturbation's window gathered once for a stretch of steps
//! in which no lane's logic state changes. The law's rates are [`Gains`]' (the scalar flow map's
//! own), the dither's and the heading's (sin, cos) [`UnicycleEsc::trig`]'s, the stages
//! [`hybrid_core::rk4`]'s, the measurement [`Measure`]'s: each lane computes what
//! `hybrid_core::rk4_step` of its controller computes, to the last bit.

use super::{Gains, UnicycleEsc};
use crate::columns::{at_stage, memos, LawKernel, Measure, Memos, StageLookup};
use crate::lanes::{wide, Avx2};
use crate::{HybridController, Logic};
use hybrid_core::{rk4, FlowKernel, Real, MAX_LANES};

/// [`UnicycleEsc`]'s kernel: its own [`Columns`] where they cover every lane, otherwise the lanes
/// one after the other through the scalar flow map.
pub type UnicycleKernel<'a, R> = LawKernel<'a, Columns<'a, R>, UnicycleEsc>;

impl<'a, R: Real> UnicycleKernel<'a, R> {
    /// The kernel of the controllers `c` with logic states `d`.
    pub(crate) fn of(c: &[&'a HybridController<UnicycleEsc>], d: &[&'a Logic]) -> Self {
        LawKernel::new(Columns::gather(c, d), c, d)
    }
}

impl<R: Real> FlowKernel<4, R> for Columns<'_, R> {
    #[inline(always)]
    fn step(&mut self, t: R, x: &[R; 4], h: R) -> [R; 4] {
        Columns::step(self, t, x, h)
    }
}

/// The unicycle lanes as columns: gains and measurement as lanes of `R`, and per lane what
/// stays scalar (the dither's and the heading's tables, a stored obstacle's barrier).
pub struct Columns<'a, R: Real> {
    flow: Flow<'a, R>,
    /// The stage times' values at the last step's end.
    lookup: StageLookup<4>,
    /// What each lane's evaluations of its signal share, beside the flow's shared numbers.
    memos: Memos,
    avx2: Option<Avx2>,
}

/// What the flow map of every lane reads: gains and measurement as lanes of `R`, and per lane
/// what stays scalar.
struct Flow<'a, R: Real> {
    gains: Gains<R>,
    measure: Measure<'a, R>,
    laws: Laws<'a>,
}

impl<'a, R: Real> Columns<'a, R> {
    /// The columns, or None if a lane is outside what they cover.
    fn gather(c: &[&'a HybridController<UnicycleEsc>], d: &[&'a Logic]) -> Option<Self> {
        let lane = |i: usize| (c[i.min(c.len() - 1)], d[i.min(d.len() - 1)]);
        let covered = |i: usize| {
            let (ci, di) = lane(i);
            let st = &ci.setting;
            di.held.is_none() && st.limits.max_speed.is_none() && ci.law.turns_freely(st)
        };
        if !(0..R::LANES).all(covered) {
            return None;
        }
        let measure = Measure::gather(|i| (&lane(i).0.setting, lane(i).1))?;
        let laws: [&UnicycleEsc; MAX_LANES] = std::array::from_fn(|i| &lane(i).0.law);
        let flow = Flow {
            gains: Gains::lanes(|i| laws[i]),
            measure,
            laws: Laws {
                shared: (1..R::LANES).all(|i| laws[i].same_trig(laws[0])),
                laws,
            },
        };
        Some(Columns {
            flow,
            lookup: StageLookup::new(),
            memos: memos(),
            avx2: Avx2::detect::<R>(),
        })
    }

    /// One RK4 step, in vector registers where the lanes are several ([`wide`]): the dither
    /// and the heading at the three stage times ([`StageLookup`]), then the stages, compiled
    /// for what the lanes have: a stored obstacle, a perturbation (each costs nothing where no
    /// lane has it). Every closure inlines into `wide`'s AVX2 code: one not inlined would be
    /// compiled without it.
    #[inline(always)]
    fn step(&mut self, t: R, x: &[R; 4], h: R) -> [R; 4] {
        let Columns {
            flow,
            lookup,
            memos,
            avx2,
        } = self;
        wide(
            *avx2,
            #[inline(always)]
            move || {
                let laws = &flow.laws;
                let trig = lookup.step(
                    laws.shared,
                    t,
                    h,
                    #[inline(always)]
                    |i, t, guess| laws.laws[i].trig(t, guess),
                );
                match (flow.measure.any_stored, flow.measure.perturbed) {
                    (false, false) => flow.stages::<false, false>(t, x, h, &trig, memos),
                    (false, true) => flow.stages::<false, true>(t, x, h, &trig, memos),
                    (true, false) => flow.stages::<true, false>(t, x, h, &trig, memos),
                    (true, true) => flow.stages::<true, true>(t, x, h, &trig, memos),
                }
            },
        )
    }
}

impl<R: Real> Flow<'_, R> {
    /// The four stages with the dither and the heading `trig` at t, t + h/2 and t + h.
    #[inline(always)]
    fn stages<const STORED: bool, const PERTURBED: bool>(
        &self,
        t: R,
        x: &[R; 4],
        h: R,
        trig: &[[R; 4]; 3],
        memos: &mut Memos,
    ) -> [R; 4] {
        rk4(
            t,
            x,
            h,
            #[inline(always)]
            |stage, ts, xs| self.flow::<STORED, PERTURBED>(ts, xs, at_stage(trig, stage), memos),
        )
    }

    /// The flow map (6.3) of every lane at its time `t` with the dither and the heading
    /// (sin wt, cos wt, sin theta, cos theta): J_q and the perturbation ([`Measure::at`]) and the
    /// law's rates.
    #[inline(always)]
    fn flow<const STORED: bool, const PERTURBED: bool>(
        &self,
        t: R,
        x: &[R; 4],
        [s, c, sh, ch]: [R; 4],
        memos: &mut Memos,
    ) -> [R; 4] {
        let (jq, e) = self.measure.at::<STORED, PERTURBED>(t, [x[0], x[1]], memos);
        let heading = ((sh, ch), self.gains.turn_rate());
        self.gains.rates((s, c), heading, x[3], jq, e)
    }
}

/// Each lane's law, for its dither and heading; `shared`: every lane's look up what lane 0's
/// does.
struct Laws<'a> {
    laws: [&'a UnicycleEsc; MAX_LANES],
    shared: bool,
}

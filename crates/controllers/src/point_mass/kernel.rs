//! The point mass's flow kernel (docs/model.md §1.4, §6.1): RK4 steps of [`PointMassEsc`] on the
//! lanes of a [`Real`], one f64 for a single run or four for runs in lockstep, with the law's
//! gains, the quadratic signal and the perturbation's window gathered once for a stretch of steps
//! in which no lane's logic state changes. The law's rates are [`Gains`]' (the scalar flow map's
//! own), the stages [`hybrid_core::rk4`]'s, the measurement [`Measure`]'s: each lane computes
//! what `hybrid_core::rk4_step` of its controller computes, to the last bit.

use super::{Gains, PointMassEsc};
use crate::columns::{at_stage, memos, LawKernel, Measure, Memos, StageLookup};
use crate::lanes::{wide, Avx2};
use crate::{Dither, HybridController, Logic};
use hybrid_core::{rk4, FlowKernel, Real, MAX_LANES};

/// [`PointMassEsc`]'s kernel: its own [`Columns`] where they cover every lane, otherwise the lanes
/// one after the other through the scalar flow map.
pub type PointMassKernel<'a, R> = LawKernel<'a, Columns<'a, R>, PointMassEsc>;

impl<'a, R: Real> PointMassKernel<'a, R> {
    /// The kernel of the controllers `c` with logic states `d`.
    pub(crate) fn of(c: &[&'a HybridController<PointMassEsc>], d: &[&'a Logic]) -> Self {
        LawKernel::new(Columns::gather(c, d), c, d)
    }
}

impl<R: Real> FlowKernel<4, R> for Columns<'_, R> {
    #[inline(always)]
    fn step(&mut self, t: R, x: &[R; 4], h: R) -> [R; 4] {
        Columns::step(self, t, x, h)
    }
}

/// The point-mass lanes as columns: gains and measurement as lanes of `R`, and per lane what
/// stays scalar (the dither's table, a stored obstacle's barrier).
pub struct Columns<'a, R: Real> {
    flow: Flow<'a, R>,
    /// The stage times' values at the last step's end.
    lookup: StageLookup<2>,
    /// What each lane's evaluations of its signal share, beside the flow's shared numbers.
    memos: Memos,
    avx2: Option<Avx2>,
}

/// What the flow map of every lane reads: gains and measurement as lanes of `R`, and per lane
/// what stays scalar.
struct Flow<'a, R: Real> {
    gains: Gains<R>,
    measure: Measure<'a, R>,
    dithers: Dithers<'a>,
}

impl<'a, R: Real> Columns<'a, R> {
    /// The columns, or None if a lane is outside what they cover.
    fn gather(c: &[&'a HybridController<PointMassEsc>], d: &[&'a Logic]) -> Option<Self> {
        let lane = |i: usize| (c[i.min(c.len() - 1)], d[i.min(d.len() - 1)]);
        let covered = |i: usize| {
            let (ci, di) = lane(i);
            di.held.is_none() && ci.setting.limits.max_speed.is_none()
        };
        if !(0..R::LANES).all(covered) {
            return None;
        }
        let measure = Measure::gather(|i| (&lane(i).0.setting, lane(i).1))?;
        let dithers: [&Dither; MAX_LANES] = std::array::from_fn(|i| &lane(i).0.law.dither);
        let flow = Flow {
            gains: Gains::lanes(|i| &lane(i).0.law.params),
            measure,
            dithers: Dithers {
                shared: (1..R::LANES).all(|i| dithers[i].same_as(dithers[0])),
                dithers,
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
    /// at the three stage times ([`StageLookup`]), then the stages, compiled for what the lanes
    /// have: a stored obstacle, a perturbation (each costs nothing where no lane has it). Every
    /// closure inlines into `wide`'s AVX2 code: one not inlined would be compiled without it.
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
                let d = &flow.dithers;
                let sc = lookup.step(
                    d.shared,
                    t,
                    h,
                    #[inline(always)]
                    |i, t, guess| d.at(i, t, guess),
                );
                match (flow.measure.any_stored, flow.measure.perturbed) {
                    (false, false) => flow.stages::<false, false>(t, x, h, &sc, memos),
                    (false, true) => flow.stages::<false, true>(t, x, h, &sc, memos),
                    (true, false) => flow.stages::<true, false>(t, x, h, &sc, memos),
                    (true, true) => flow.stages::<true, true>(t, x, h, &sc, memos),
                }
            },
        )
    }
}

impl<R: Real> Flow<'_, R> {
    /// The four stages with the dither `sc` at t, t + h/2 and t + h.
    #[inline(always)]
    fn stages<const STORED: bool, const PERTURBED: bool>(
        &self,
        t: R,
        x: &[R; 4],
        h: R,
        sc: &[[R; 2]; 3],
        memos: &mut Memos,
    ) -> [R; 4] {
        rk4(
            t,
            x,
            h,
            #[inline(always)]
            |stage, ts, xs| self.flow::<STORED, PERTURBED>(ts, xs, at_stage(sc, stage), memos),
        )
    }

    /// The flow map (6.1)-(6.2) of every lane at its time `t` with the dither `sc`: J_q and the
    /// perturbation ([`Measure::at`]) and the law's rates.
    #[inline(always)]
    fn flow<const STORED: bool, const PERTURBED: bool>(
        &self,
        t: R,
        x: &[R; 4],
        [s, c]: [R; 2],
        memos: &mut Memos,
    ) -> [R; 4] {
        let sc = (s, c);
        let (jq, e) = self.measure.at::<STORED, PERTURBED>(t, [x[0], x[1]], memos);
        let xi = [x[2], x[3]];
        self.gains.rates(sc, xi, self.gains.velocity(sc, xi), jq, e)
    }
}

/// Each lane's dither; `shared`: every lane's is lane 0's.
struct Dithers<'a> {
    dithers: [&'a Dither; MAX_LANES],
    shared: bool,
}

impl Dithers<'_> {
    /// (sin, cos) of lane i's dither at t, and t's grid index, where t is expected at the index
    /// `guess` (where given: [`Dither::sin_cos_near`]).
    #[inline(always)]
    fn at(&self, i: usize, t: f64, guess: Option<i64>) -> ([f64; 2], Option<i64>) {
        let d = self.dithers[i];
        let ((s, c), k) = match guess {
            Some(g) => d.sin_cos_near(t, g),
            None => d.sin_cos_indexed(t),
        };
        ([s, c], k)
    }
}

//! The point mass's flow kernel (docs/model.md §1.4, §6.1): RK4 steps of [`PointMassEsc`] on the
//! lanes of a [`Real`], one f64 for a single run or four for runs in lockstep, with the law's
//! gains, the quadratic signal and the perturbation's window gathered once for a stretch of steps
//! in which no lane's logic state changes. The law's rates are [`Gains`]' (the scalar flow map's
//! own), the stages [`hybrid_core::rk4`]'s, the window [`Window`]'s: each lane computes what
//! `hybrid_core::rk4_step` of its controller computes, to the last bit.

use super::{Gains, PointMassEsc};
use crate::barrier::{wedge_axis, wedge_distance_uv};
use crate::geometry::Vec2;
use crate::lanes::{wide, Avx2, Wide};
use crate::perturbation::Window;
use crate::{
    barrier, DistanceKind, Dither, Entry, HybridController, Localization, Logic, Motion, Signal,
};
use hybrid_core::{rk4, ByLane, FlowKernel, Real, Stage, StageFlow, MAX_LANES};

/// [`PointMassEsc`]'s kernel: its own columns where they cover every lane, otherwise the lanes
/// one after the other through the scalar flow map.
pub enum PointMassKernel<'a, R: Real> {
    /// The columns of every lane.
    Columns(Columns<'a, R>),
    /// Sampled data, saturation, a signal other than the quadratic, a perturbation that is an
    /// expression or enters elsewhere than the velocity: lane by lane.
    ByLane(ByLane<'a, 4, HybridController<PointMassEsc>>),
}

impl<'a, R: Real> PointMassKernel<'a, R> {
    /// The kernel of the controllers `c` with logic states `d`.
    pub(crate) fn new(c: &[&'a HybridController<PointMassEsc>], d: &[&'a Logic]) -> Self {
        match Columns::gather(c, d) {
            Some(cols) => PointMassKernel::Columns(cols),
            None => PointMassKernel::ByLane(ByLane::new(c, d)),
        }
    }
}

impl<R: Real> FlowKernel<4, R> for PointMassKernel<'_, R> {
    #[inline(always)]
    fn step(&mut self, t: R, x: &[R; 4], h: R) -> [R; 4] {
        match self {
            PointMassKernel::Columns(c) => c.step(t, x, h),
            PointMassKernel::ByLane(b) => b.step(t, x, h),
        }
    }
}

/// The point-mass lanes as columns: gains, source and window as lanes of `R`, and per lane what
/// stays scalar (the dither's table, a stored obstacle's barrier).
pub struct Columns<'a, R: Real> {
    gains: Gains<R>,
    target: [R; 2],
    window: Window<R>,
    /// Some lane's perturbation is on (epsilon > 0).
    perturbed: bool,
    /// Each lane's stored obstacle, as its barrier is evaluated; some lane has one.
    barriers: [LaneBarrier<'a>; MAX_LANES],
    any_stored: bool,
    /// Each lane's dither; every lane's is lane 0's.
    dithers: [&'a Dither; MAX_LANES],
    shared_dither: bool,
    /// The end of the last step: its time (NaN before the first step), the dither there (the
    /// next step's start) and its grid index where the lanes share it.
    last_t: R,
    last_dither: (R, R),
    last_index: Option<i64>,
    avx2: Option<Avx2>,
}

impl<'a, R: Real> Columns<'a, R> {
    /// The columns, or None if a lane is outside what they cover.
    fn gather(c: &[&'a HybridController<PointMassEsc>], d: &[&'a Logic]) -> Option<Self> {
        let lane = |i: usize| (c[i.min(c.len() - 1)], d[i.min(d.len() - 1)]);
        let mut target = [Vec2::zeros(); MAX_LANES];
        for (i, target) in target.iter_mut().enumerate().take(R::LANES) {
            let (ci, di) = lane(i);
            let st = &ci.setting;
            let Signal::Quadratic { target: r } = st.signal else {
                return None;
            };
            let covered = di.held.is_none()
                && st.limits.max_speed.is_none()
                && st.perturbation.enters == Entry::Velocity;
            if !covered {
                return None;
            }
            *target = r;
        }
        let window = Window::lanes(|i| &lane(i).0.setting.perturbation)?;
        let barriers = std::array::from_fn(|i| LaneBarrier::of(lane(i).0, lane(i).1));
        let dithers = std::array::from_fn(|i| &lane(i).0.law.dither);
        Some(Columns {
            gains: Gains::lanes(|i| &lane(i).0.law.params),
            target: [R::from_fn(|i| target[i][0]), R::from_fn(|i| target[i][1])],
            window,
            perturbed: (0..R::LANES).any(|i| lane(i).0.setting.perturbation.epsilon != 0.0),
            any_stored: (0..R::LANES).any(|i| !matches!(barriers[i], LaneBarrier::None)),
            barriers,
            shared_dither: (1..R::LANES).all(|i| dithers[i].same_as(dithers[0])),
            dithers,
            last_t: R::splat(f64::NAN),
            last_dither: (R::splat(0.0), R::splat(0.0)),
            last_index: None,
            avx2: Avx2::detect::<R>(),
        })
    }

    /// (sin, cos) of every lane's dither at its time `t`, and the grid index where the lanes
    /// share it: one lookup for all where they share a dither and a time (near the index
    /// `guess`, where given: [`Dither::sin_cos_near`]).
    #[inline(always)]
    fn dither(&self, t: R, guess: Option<i64>) -> ((R, R), Option<i64>) {
        // One lane shares everything with itself.
        if R::LANES == 1 || (self.shared_dither && t.all_eq(R::splat(t.lane(0)))) {
            let d = self.dithers[0];
            let ((s, c), k) = match guess {
                Some(g) => d.sin_cos_near(t.lane(0), g),
                None => d.sin_cos_indexed(t.lane(0)),
            };
            return ((R::splat(s), R::splat(c)), k);
        }
        let mut v = [(0.0, 0.0); MAX_LANES];
        for (i, v) in v.iter_mut().enumerate().take(R::LANES) {
            *v = self.dithers[i].sin_cos(t.lane(i));
        }
        ((R::from_fn(|i| v[i].0), R::from_fn(|i| v[i].1)), None)
    }

    /// One RK4 step: the dither at the three stage times (the start's kept from the last
    /// step's end where this step starts there, the others looked up next to the one before),
    /// then the stages, compiled for what the lanes have: a stored obstacle, a perturbation
    /// (each costs nothing where no lane has it).
    #[inline(always)]
    fn step(&mut self, t: R, x: &[R; 4], h: R) -> [R; 4] {
        let (start, k) = match self.last_t.all_eq(t) {
            true => (self.last_dither, self.last_index),
            false => self.dither(t, None),
        };
        // The stage times as `hybrid_core::rk4` sums them.
        let t_end = t + h;
        let (middle, k) = self.dither(t + R::splat(0.5) * h, k.map(|k| k + 1));
        let (end, k) = self.dither(t_end, k.map(|k| k + 1));
        (self.last_t, self.last_dither, self.last_index) = (t_end, end, k);
        let sc = [start, middle, end];
        match (self.any_stored, self.perturbed) {
            (false, false) => self.stages::<false, false>(t, x, h, &sc),
            (false, true) => self.stages::<false, true>(t, x, h, &sc),
            (true, false) => self.stages::<true, false>(t, x, h, &sc),
            (true, true) => self.stages::<true, true>(t, x, h, &sc),
        }
    }

    /// The four stages with the dither `sc` at t, t + h/2 and t + h, in vector registers where
    /// the lanes are several ([`wide`]).
    #[inline(always)]
    fn stages<const STORED: bool, const PERTURBED: bool>(
        &self,
        t: R,
        x: &[R; 4],
        h: R,
        sc: &[(R, R); 3],
    ) -> [R; 4] {
        let step = Step::<R, STORED, PERTURBED> {
            cols: self,
            t,
            x: *x,
            h,
            sc: *sc,
        };
        match R::LANES {
            1 => step.run(),
            _ => wide(self.avx2, step),
        }
    }

    /// The flow map (6.1)-(6.2) of every lane at its time `t` with the dither `sc`: J =
    /// |x - x*|^2, plus a stored obstacle's barrier on the lanes that have one (J + 0 is J on
    /// the others: J is never -0), the window's perturbation (0 on every lane unless
    /// `PERTURBED`) and the law's rates.
    #[inline(always)]
    fn flow<const STORED: bool, const PERTURBED: bool>(
        &self,
        t: R,
        x: &[R; 4],
        sc: (R, R),
    ) -> [R; 4] {
        let (u, v) = (x[0] - self.target[0], x[1] - self.target[1]);
        let mut jq = u * u + v * v;
        if STORED {
            let b = |i: usize| self.barriers[i].value(t.lane(i), x[0].lane(i), x[1].lane(i));
            jq = jq + R::from_fn(b);
        }
        let e = match PERTURBED {
            true => self.window.e([x[0], x[1]]),
            false => [R::splat(0.0); 2],
        };
        let xi = [x[2], x[3]];
        self.gains.rates(sc, xi, self.gains.velocity(sc, xi), jq, e)
    }
}

/// One RK4 step of the columns `cols` from (t, x) of size h with the dither `sc` at its stage
/// times, as one computation for [`wide`] and as the stages' flow for [`hybrid_core::rk4`].
struct Step<'c, 'a, R: Real, const STORED: bool, const PERTURBED: bool> {
    cols: &'c Columns<'a, R>,
    t: R,
    x: [R; 4],
    h: R,
    sc: [(R, R); 3],
}

impl<R: Real, const STORED: bool, const PERTURBED: bool> Wide
    for Step<'_, '_, R, STORED, PERTURBED>
{
    type Output = [R; 4];
    #[inline(always)]
    fn run(self) -> [R; 4] {
        let (t, x, h) = (self.t, self.x, self.h);
        rk4(t, &x, h, self)
    }
}

impl<R: Real, const STORED: bool, const PERTURBED: bool> StageFlow<R, 4>
    for Step<'_, '_, R, STORED, PERTURBED>
{
    #[inline(always)]
    fn at(&mut self, stage: Stage, t: R, x: &[R; 4]) -> [R; 4] {
        let sc = match stage {
            Stage::Start => self.sc[0],
            Stage::Middle | Stage::SecondMiddle => self.sc[1],
            Stage::End => self.sc[2],
        };
        self.cols.flow::<STORED, PERTURBED>(t, x, sc)
    }
}

/// A lane's stored obstacle as the kernel evaluates its barrier: for a static obstacle with the
/// hybrid localization and the wedge distance, from the wedge's vertex computed once, in the
/// operations of [`crate::Barrier::value`]; otherwise through [`crate::Setting::barrier_term`]
/// itself (docs/model.md §4, (4.1)-(4.3)).
#[derive(Clone, Copy)]
enum LaneBarrier<'a> {
    /// Nothing stored: no barrier.
    None,
    /// u = x1 - r1, and v = x2 - (r2 - delta) in mode 1, (r2 + delta) - x2 in mode 2: the
    /// vertices of the two wedges.
    Wedge {
        r1: f64,
        below: f64,
        above: f64,
        rho: f64,
        logic: &'a Logic,
    },
    /// Any other barrier.
    Other(&'a HybridController<PointMassEsc>, &'a Logic),
}

impl<'a> LaneBarrier<'a> {
    fn of(c: &'a HybridController<PointMassEsc>, d: &'a Logic) -> Self {
        let st = &c.setting;
        let Some(o) = st.stored(d) else {
            return LaneBarrier::None;
        };
        let wedge = st.localization == Localization::Hybrid
            && st.barrier.distance == DistanceKind::Wedge
            && matches!(o.motion, Motion::Static);
        if !wedge {
            return LaneBarrier::Other(c, d);
        }
        // A static obstacle's position at every t is its centre.
        let (r, delta) = (o.center, st.barrier.delta);
        LaneBarrier::Wedge {
            r1: r[0],
            below: r[1] - delta,
            above: r[1] + delta,
            rho: st.barrier.rho,
            logic: d,
        }
    }

    /// The barrier term of J_q at position (x1, x2) and time t, as
    /// [`crate::Setting::barrier_term`] computes it for the lane's controller and logic.
    #[inline(always)]
    fn value(&self, t: f64, x1: f64, x2: f64) -> f64 {
        match *self {
            LaneBarrier::None => 0.0,
            LaneBarrier::Wedge {
                r1,
                below,
                above,
                rho,
                logic,
            } => barrier(
                wedge_distance_uv(x1 - r1, wedge_axis(x2, below, above, logic.q)),
                rho,
            ),
            LaneBarrier::Other(c, d) => c.setting.barrier_term(t, &Vec2::new(x1, x2), d.q, d),
        }
    }
}

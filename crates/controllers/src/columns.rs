//! What the extremum-seeking laws' flow kernels share (docs/model.md §1.4): one RK4 step of a
//! law's lanes as columns, written once ([`Columns`] of the law's [`ColumnFlow`]), the measurement
//! of the lanes ([`Measure`]: J_q of the quadratic signal, each lane's stored obstacle's barrier,
//! and the perturbation's window) and the lookups at a step's three stage times
//! ([`StageLookup`]). Each computes, on every lane, what the scalar flow map computes through
//! [`crate::Setting::measure`], operation for operation.

use crate::barrier::{wedge_axis, wedge_distance_uv};
use crate::geometry::Vec2;
use crate::lanes::{wide, Avx2};
use crate::perturbation::Window;
use crate::signal::Memo;
use crate::{
    barrier, DistanceKind, Entry, HybridController, Localization, Logic, Motion, Setting, Signal,
};
use hybrid_core::{
    rk4, ByLane, FlowKernel, HybridSystem, OneStep, Real, Stage, Stretch, MAX_LANES,
};

/// A law's kernel: its own columns `C` where they cover every lane, otherwise the lanes one
/// after the other through the scalar flow map of the system `S` (what the columns leave out:
/// limits, lanes of which some hold a sample and others do not, a perturbation that is an
/// expression or enters elsewhere than the velocity; in space, a vertical channel turned off).
// Not boxed: a kernel is gathered after every jump, and the hot loop allocates nothing.
#[allow(clippy::large_enum_variant)]
pub enum LawKernel<'a, C, const N: usize, S: HybridSystem<N>> {
    /// The columns of every lane.
    Columns(C),
    /// Lane by lane.
    ByLane(ByLane<'a, N, S>),
}

impl<'a, C, const N: usize, S: HybridSystem<N>> LawKernel<'a, C, N, S> {
    /// The columns `cols` where they cover the controllers `c` with discrete states `d`, or
    /// those lane by lane.
    pub(crate) fn new(cols: Option<C>, c: &[&'a S], d: &[&'a S::Discrete]) -> Self {
        match cols {
            Some(cols) => LawKernel::Columns(cols),
            None => LawKernel::ByLane(ByLane::new(c, d)),
        }
    }
}

impl<R: Real, C: FlowKernel<N, R>, const N: usize, S: HybridSystem<N>> FlowKernel<N, R>
    for LawKernel<'_, C, N, S>
{
    #[inline(always)]
    fn step(&mut self, t: R, x: &[R; N], h: R) -> [R; N] {
        self.stretch(OneStep { t, x: *x, h })
    }

    #[inline(always)]
    fn stretch<T: Stretch<N, R>>(&mut self, stretch: T) -> T::Output {
        match self {
            LawKernel::Columns(c) => c.stretch(stretch),
            LawKernel::ByLane(b) => b.stretch(stretch),
        }
    }
}

/// Lane i's controller and logic state among the lanes `c`, `d`; a lane past them is the last
/// one (an empty slot of a batch computes a copy, which is dropped).
#[inline]
pub(crate) fn lane<'a, L>(
    c: &[&'a HybridController<L>],
    d: &[&'a Logic],
    i: usize,
) -> (&'a HybridController<L>, &'a Logic) {
    (c[i.min(c.len() - 1)], d[i.min(d.len() - 1)])
}

/// A law's flow map on the lanes of `R` (docs/model.md §1.4), written once for a single run and
/// for runs in lockstep: what it looks up at a step's stage times, M numbers at a time (the
/// dither's sin and cos, the unicycle's heading), and its rates at a stage given those.
pub(crate) trait ColumnFlow<R: Real, const N: usize, const M: usize> {
    /// Every lane's [`ColumnFlow::look`] gives lane 0's.
    fn shared(&self) -> bool;

    /// Lane i's values at time t and t's grid index, where t is expected at the index `guess`
    /// (where given).
    fn look(&self, i: usize, t: f64, guess: Option<i64>) -> ([f64; M], Option<i64>);

    /// What the lanes have, which says what the stages are compiled for.
    fn flags(&self) -> Flags;

    /// The flow map of every lane at its time `t` and state `x` with the values `v` looked up
    /// at t, compiled for the variant `V`: between samples, as held ([`Measure::held`]), where
    /// `V::HELD`; a stored obstacle's barrier where `V::STORED`, the perturbation where
    /// `V::PERTURBED`, a signal other than the fixed quadratic where `V::FIELD`.
    fn rates<V: Variant>(&self, t: R, x: &[R; N], v: [R; M], memos: &mut Memos) -> [R; N];
}

/// What a kernel's lanes have, from which the variant of its stages is chosen ([`Variant`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Flags {
    /// Every lane holds a sample.
    pub(crate) held: bool,
    /// Some lane has a stored obstacle.
    pub(crate) stored: bool,
    /// Some lane's perturbation is on.
    pub(crate) perturbed: bool,
    /// Some lane's signal is other than the quadratic around a fixed source.
    pub(crate) field: bool,
}

/// What a kernel's stages are compiled for (docs/model.md §1.4), chosen once for a stretch of
/// steps from what its lanes have: each flag costs nothing where it is false.
pub(crate) trait Variant {
    /// Every lane holds a sample: its rates use the held command and J_q (6.10).
    const HELD: bool;
    /// Some lane has a stored obstacle, whose barrier enters J_q (4.1).
    const STORED: bool;
    /// Some lane's perturbation is on.
    const PERTURBED: bool;
    /// Some lane's signal is other than the quadratic around a fixed source.
    const FIELD: bool;
}

/// The variant of the four flags.
pub(crate) struct Compiled<const H: bool, const S: bool, const P: bool, const F: bool>;

impl<const H: bool, const S: bool, const P: bool, const F: bool> Variant for Compiled<H, S, P, F> {
    const HELD: bool = H;
    const STORED: bool = S;
    const PERTURBED: bool = P;
    const FIELD: bool = F;
}

/// A law's lanes as columns: its [`ColumnFlow`] `F`, the lookups at the stage times and the
/// signal's memos.
pub struct Columns<R: Real, F, const N: usize, const M: usize> {
    flow: F,
    /// The stage times' values at the last step's end.
    lookup: StageLookup<M>,
    /// What each lane's evaluations of its signal share, beside the flow's shared numbers.
    memos: Memos,
    avx2: Option<Avx2>,
    lanes: std::marker::PhantomData<R>,
}

impl<R: Real, F, const N: usize, const M: usize> Columns<R, F, N, M> {
    /// The columns of the flow `flow`, nothing looked up yet.
    pub(crate) fn new(flow: F) -> Self {
        Columns {
            flow,
            lookup: StageLookup::new(),
            memos: memos(),
            avx2: Avx2::detect::<R>(),
            lanes: std::marker::PhantomData,
        }
    }
}

impl<R: Real, F: ColumnFlow<R, N, M>, const N: usize, const M: usize> FlowKernel<N, R>
    for Columns<R, F, N, M>
{
    #[inline(always)]
    fn step(&mut self, t: R, x: &[R; N], h: R) -> [R; N] {
        self.stretch(OneStep { t, x: *x, h })
    }

    /// The stretch `s`, in vector registers where the lanes are several ([`wide`]), each step
    /// [`step`]: compiled for what the lanes have (held samples, a stored obstacle, a
    /// perturbation; each costs nothing where no lane has it), the variant chosen once for the
    /// stretch. Every closure inlines into `wide`'s AVX2 code: one not inlined would be
    /// compiled without it.
    #[inline(always)]
    fn stretch<S: Stretch<N, R>>(&mut self, s: S) -> S::Output {
        let Columns {
            flow,
            lookup,
            memos,
            avx2,
            ..
        } = self;
        wide(
            *avx2,
            #[inline(always)]
            move || {
                let m = flow.flags();
                // The lookup's last end in a local, which the loop can keep in registers.
                let mut look = *lookup;
                macro_rules! run {
                    ($held:literal, $stored:literal, $perturbed:literal) => {
                        match m.field {
                            true => s.run(
                                #[inline(always)]
                                |t, x, h| {
                                    step::<R, F, N, M, Compiled<$held, $stored, $perturbed, true>>(
                                        flow, &mut look, memos, t, x, h,
                                    )
                                },
                            ),
                            false => s.run(
                                #[inline(always)]
                                |t, x, h| {
                                    step::<R, F, N, M, Compiled<$held, $stored, $perturbed, false>>(
                                        flow, &mut look, memos, t, x, h,
                                    )
                                },
                            ),
                        }
                    };
                }
                // Held lanes measure nothing between samples: no barrier to compile in.
                let out = match (m.held, m.stored, m.perturbed) {
                    (true, _, false) => run!(true, false, false),
                    (true, _, true) => run!(true, false, true),
                    (false, false, false) => run!(false, false, false),
                    (false, false, true) => run!(false, false, true),
                    (false, true, false) => run!(false, true, false),
                    (false, true, true) => run!(false, true, true),
                };
                *lookup = look;
                out
            },
        )
    }
}

/// One RK4 step of `flow`: the values at the three stage times ([`StageLookup`]), then the
/// stages.
#[inline(always)]
fn step<R, F, const N: usize, const M: usize, V: Variant>(
    flow: &F,
    lookup: &mut StageLookup<M>,
    memos: &mut Memos,
    t: R,
    x: &[R; N],
    h: R,
) -> [R; N]
where
    R: Real,
    F: ColumnFlow<R, N, M>,
{
    let v = lookup.step(
        flow.shared(),
        t,
        h,
        #[inline(always)]
        |i, t, guess| flow.look(i, t, guess),
    );
    stages::<R, F, N, M, V>(flow, t, x, h, &v, memos)
}

/// The four stages of `flow` with the values `v` at t, t + h/2 and t + h.
#[inline(always)]
fn stages<R, F, const N: usize, const M: usize, V: Variant>(
    flow: &F,
    t: R,
    x: &[R; N],
    h: R,
    v: &[[R; M]; 3],
    memos: &mut Memos,
) -> [R; N]
where
    R: Real,
    F: ColumnFlow<R, N, M>,
{
    rk4(
        t,
        x,
        h,
        #[inline(always)]
        |stage, ts, xs| flow.rates::<V>(ts, xs, at_stage(v, stage), memos),
    )
}

/// J_q and the perturbation e of lanes whose signal is the quadratic and whose perturbation is
/// a window that enters the velocity: source and window as lanes of `R`, each lane's stored
/// obstacle's barrier in scalar code.
pub(crate) struct Measure<'a, R: Real> {
    /// Each lane's signal, where some lane's is not the quadratic around a fixed source: J is
    /// then computed lane by lane by [`Signal::value`].
    signals: Option<[&'a Signal; MAX_LANES]>,
    target: [R; 2],
    window: Window<R>,
    /// Some lane's perturbation is on (epsilon > 0).
    pub(crate) perturbed: bool,
    /// Each lane's stored obstacle, as its barrier is evaluated; some lane has one.
    barriers: [LaneBarrier<'a>; MAX_LANES],
    pub(crate) any_stored: bool,
    /// What every lane holds between samples, where every lane holds one (sampled-data
    /// control, docs/model.md (6.10)).
    pub(crate) held: Option<HeldLanes<R>>,
}

/// What the lanes hold between samples (docs/model.md (6.10)): J_q as sampled, with the stored
/// obstacle's barrier at the sensed position ([`Setting::held_localization`]), and the command.
#[derive(Clone, Copy)]
pub(crate) struct HeldLanes<R> {
    pub(crate) jq: R,
    pub(crate) u: [R; 2],
}

impl<R: Real> HeldLanes<R> {
    /// What lane i's setting and logic state `lane(i)` hold, or None if a lane holds no sample.
    fn gather<'a>(lane: impl Fn(usize) -> (&'a Setting, &'a Logic)) -> Option<Self> {
        let mut jq = [0.0; MAX_LANES];
        let mut u = [[0.0; 2]; MAX_LANES];
        for i in 0..R::LANES {
            let (st, d) = lane(i);
            let h = d.held.as_ref()?;
            jq[i] = st.held_localization(h, d.q, d);
            u[i] = [h.u[0], h.u[1]];
        }
        Some(HeldLanes {
            jq: R::from_fn(|i| jq[i]),
            u: [R::from_fn(|i| u[i][0]), R::from_fn(|i| u[i][1])],
        })
    }
}

impl<'a, R: Real> Measure<'a, R> {
    /// The measurement of the controllers `c` with logic states `d`, or None if a lane's
    /// perturbation enters elsewhere than the velocity, or is an expression, or if some lanes
    /// hold a sample and others do not.
    #[inline]
    pub(crate) fn of<L>(c: &[&'a HybridController<L>], d: &[&'a Logic]) -> Option<Self> {
        let lane = |i: usize| {
            let (c, d) = lane(c, d, i);
            (&c.setting, d)
        };
        let mut target = [Vec2::zeros(); MAX_LANES];
        for (i, target) in target.iter_mut().enumerate().take(R::LANES) {
            let st = lane(i).0;
            if st.perturbation.enters != Entry::Velocity {
                return None;
            }
            *target = st.signal.target;
        }
        let window = Window::lanes(|i| &lane(i).0.perturbation)?;
        let barriers = std::array::from_fn(|i| LaneBarrier::of(lane(i).0, lane(i).1));
        let quadratic = (0..R::LANES).all(|i| lane(i).0.signal.is_static_quadratic());
        let held = match (0..R::LANES).any(|i| lane(i).1.held.is_some()) {
            true => Some(HeldLanes::gather(lane)?),
            false => None,
        };
        Some(Measure {
            held,
            signals: (!quadratic)
                .then(|| std::array::from_fn(|i| &lane(i.min(R::LANES - 1)).0.signal)),
            target: [R::from_fn(|i| target[i][0]), R::from_fn(|i| target[i][1])],
            window,
            perturbed: (0..R::LANES).any(|i| lane(i).0.perturbation.epsilon != 0.0),
            any_stored: (0..R::LANES).any(|i| !matches!(barriers[i], LaneBarrier::None)),
            barriers,
        })
    }

    /// What the lanes have ([`ColumnFlow::flags`]).
    #[inline(always)]
    pub(crate) fn flags(&self) -> Flags {
        Flags {
            held: self.held.is_some(),
            stored: self.any_stored,
            perturbed: self.perturbed,
            field: self.signals.is_some(),
        }
    }

    /// (J_q, e) of every lane at its time `t` and position `p`: J = |p - x*|^2 (each lane's own
    /// signal where `V::FIELD`), plus a stored obstacle's barrier on the lanes that have one
    /// (J + 0 is J on the others: J is never -0) where `V::STORED`, and the window's
    /// perturbation (0 on every lane unless `V::PERTURBED`).
    #[inline(always)]
    pub(crate) fn at<V: Variant>(&self, t: R, p: [R; 2], memos: &mut Memos) -> (R, [R; 2]) {
        if let (true, Some(signals)) = (V::FIELD, &self.signals) {
            return (self.fields::<V>(signals, t, p, memos), self.e::<V>(p));
        }
        let (u, v) = (p[0] - self.target[0], p[1] - self.target[1]);
        let mut jq = u * u + v * v;
        if V::STORED {
            let mut b = [0.0; MAX_LANES];
            for (i, b) in b.iter_mut().enumerate().take(R::LANES) {
                *b = self.barriers[i].value(t.lane(i), p[0].lane(i), p[1].lane(i));
            }
            jq = jq + R::from_fn(|i| b[i]);
        }
        (jq, self.e::<V>(p))
    }

    /// The window's perturbation (0 on every lane unless `V::PERTURBED`).
    #[inline(always)]
    pub(crate) fn e<V: Variant>(&self, p: [R; 2]) -> [R; 2] {
        match V::PERTURBED {
            true => self.window.e(p),
            false => [R::splat(0.0); 2],
        }
    }

    /// J_q of each lane by its own signal, as [`Setting::localization_at`] computes it: J,
    /// plus the stored obstacle's barrier where the lane has one (docs/model.md (4.1)).
    #[inline(always)]
    fn fields<V: Variant>(
        &self,
        signals: &[&Signal; MAX_LANES],
        t: R,
        p: [R; 2],
        memos: &mut Memos,
    ) -> R {
        let mut jq = [0.0; MAX_LANES];
        for (i, jq) in jq.iter_mut().enumerate().take(R::LANES) {
            let (t, x) = (t.lane(i), Vec2::new(p[0].lane(i), p[1].lane(i)));
            *jq = signals[i].value_in(t, &x, &mut memos[i]);
            let b = &self.barriers[i];
            if V::STORED && !matches!(b, LaneBarrier::None) {
                *jq += b.value(t, x[0], x[1]);
            }
        }
        R::from_fn(|i| jq[i])
    }
}

/// What each lane's evaluations of its signal share ([`Signal::value_in`]): kept by a kernel
/// beside its measurement, so that the measurement stays shared (and its numbers in
/// registers) while the memos change.
pub(crate) type Memos = [Memo; MAX_LANES];

/// No lane's memo.
pub(crate) fn memos() -> Memos {
    std::array::from_fn(|_| Memo::new())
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
    Other(&'a Setting, &'a Logic),
}

impl<'a> LaneBarrier<'a> {
    fn of(st: &'a Setting, d: &'a Logic) -> Self {
        let Some(o) = st.stored(d) else {
            return LaneBarrier::None;
        };
        let wedge = st.localization == Localization::Hybrid
            && st.barrier.distance == DistanceKind::Wedge
            && matches!(o.motion, Motion::Static);
        if !wedge {
            return LaneBarrier::Other(st, d);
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
    /// [`crate::Setting::barrier_term`] computes it for the lane's setting and logic.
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
            LaneBarrier::Other(st, d) => st.barrier_term(t, &Vec2::new(x1, x2), d.q, d),
        }
    }
}

/// What a kernel looks up at the three stage times of an RK4 step (t, t + h/2, t + h), M numbers
/// at a time (the dither's sin and cos, for example), each next to the grid index of the one
/// before, with the end's kept for the next step's start where that step starts there.
#[derive(Clone, Copy)]
pub(crate) struct StageLookup<const M: usize> {
    /// The end of the last step where the lanes shared it.
    last: Option<StageEnd<M>>,
}

/// The end of a step: its time, the values looked up there and its grid index.
type StageEnd<const M: usize> = (f64, [f64; M], Option<i64>);

impl<const M: usize> StageLookup<M> {
    /// Nothing looked up yet.
    pub(crate) fn new() -> Self {
        Self { last: None }
    }

    /// The values at the stage times of the step of size h from t on every lane, by
    /// `look(i, t, guess)`: lane i's values at time t and t's grid index, where t is expected
    /// at the index `guess` (where given). One lookup for every lane where there is one lane,
    /// or `shared` (every lane's `look` gives lane 0's) and the lanes share t and h, so that
    /// their stage times are one; otherwise a lookup for each lane.
    #[inline(always)]
    pub(crate) fn step<R: Real>(
        &mut self,
        shared: bool,
        t: R,
        h: R,
        look: impl Fn(usize, f64, Option<i64>) -> ([f64; M], Option<i64>),
    ) -> [[R; M]; 3] {
        let (t0, h0) = (t.lane(0), h.lane(0));
        let one_time = t.all_eq(R::splat(t0)) && h.all_eq(R::splat(h0));
        if R::LANES == 1 || shared && one_time {
            let start = match self.last {
                Some((end, v, k)) if end == t0 => Some((v, k)),
                _ => None,
            };
            let (v, end) = stage_values(
                t0,
                h0,
                start,
                #[inline(always)]
                |t, guess| look(0, t, guess),
            );
            self.last = Some(end);
            return v.map(|v| v.map(R::splat));
        }
        self.last = None;
        let mut lanes = [[[0.0; M]; 3]; MAX_LANES];
        for (i, lane) in lanes.iter_mut().enumerate().take(R::LANES) {
            let (t, h) = (t.lane(i), h.lane(i));
            *lane = stage_values(
                t,
                h,
                None,
                #[inline(always)]
                |t, g| look(i, t, g),
            )
            .0;
        }
        let col = |s: usize, j: usize| R::from_fn(|i| lanes[i][s][j]);
        std::array::from_fn(|s| std::array::from_fn(|j| col(s, j)))
    }
}

/// The values at the stage times of the step of size h from t, by `look` (the start's `start`
/// where given), and the end: its time, values and grid index.
#[inline(always)]
fn stage_values<const M: usize>(
    t: f64,
    h: f64,
    start: Option<([f64; M], Option<i64>)>,
    look: impl Fn(f64, Option<i64>) -> ([f64; M], Option<i64>),
) -> ([[f64; M]; 3], StageEnd<M>) {
    let (v0, k) = match start {
        Some(v) => v,
        None => look(t, None),
    };
    // The stage times as `hybrid_core::rk4` sums them.
    let t_end = t + h;
    let (v1, k) = look(t + 0.5 * h, k.map(|k| k + 1));
    let (v2, k) = look(t_end, k.map(|k| k + 1));
    ([v0, v1, v2], (t_end, v2, k))
}

/// The value of `stage` among the values at the three stage times `v` (both middle stages are
/// at t + h/2).
#[inline(always)]
pub(crate) fn at_stage<T: Copy>(v: &[T; 3], stage: Stage) -> T {
    match stage {
        Stage::Start => v[0],
        Stage::Middle | Stage::SecondMiddle => v[1],
        Stage::End => v[2],
    }
}

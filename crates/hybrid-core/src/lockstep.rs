//! Many solutions in lockstep (docs/model.md §1.4): the runs of a sweep advance one RK4 step at
//! a time together, and the system's flow kernel ([`LaneFlow::kernel`]) computes the step of
//! all of them at once, the lanes of a [`Real`] (structure of arrays, in SIMD registers).
//!
//! Everything else is each lane's own, and exactly the scalar engine's: the end checks, the
//! sets, the jump priority, the jumps, and a step that contains an event, which is located by
//! bisection on that lane's own interpolant and cut there; the lane then jumps and takes its
//! partial step back onto the grid in scalar code within the same round. A lane that ends is
//! refilled from the queue at once. As long as the kernel's step ([`crate::FlowKernel`]) is, bit
//! for bit, each lane's RK4 step, every solution is the scalar engine's to the last bit, whatever
//! the lanes it shared a batch with.
//!
//! Between the lanes' jumps the driver runs rounds with the lanes' systems and discrete states
//! gathered once, and a lane whose step ends inside its quiet region (docs/model.md (1.2))
//! accepts it with no sets, end checks or priority: it would pass them all; its observer sees
//! it only where the observer's [`Observer::quiet`] asks, and the last unseen one in
//! [`Observer::on_quiet`] before anything else. The rounds end at
//! the first jump, end or t_final of a lane. A slot the queue can no longer fill computes a copy
//! of another lane's step, which is dropped.

use crate::engine::{Decision, Next, Run};
use crate::{
    FlowKernel, HybridSystem, Integrator, LaneFlow, Observer, ParamError, Real, Rk4, SimConfig,
    Solution, State, MAX_LANES,
};

/// One solution to compute: what [`crate::simulate`] takes, with the integrator RK4.
pub struct Job<'a, const N: usize, S: HybridSystem<N>, O> {
    /// The system.
    pub sys: &'a S,
    /// Initial continuous state.
    pub x0: State<N>,
    /// Initial discrete state.
    pub d0: S::Discrete,
    /// The configuration; its integrator must be RK4.
    pub cfg: &'a SimConfig,
    /// Its observer.
    pub obs: O,
}

struct Lane<'a, const N: usize, S: HybridSystem<N>, O> {
    id: usize,
    run: Run<'a, N, S, Rk4>,
    obs: O,
    /// Set once the lane has decided to flow (to whether entering D ends its step), until it
    /// takes the step: a lane is decided once per step.
    stop_on_d: Option<bool>,
    /// The observer's [`Observer::quiet`], and how many quiet steps it has not seen.
    quiet: crate::Quiet<N>,
    unseen: u64,
}

/// Computes the solutions of `jobs` in lockstep, L lanes at a time (the lanes of `R`, so that
/// `R::LANES` is L), and hands each to `done`
/// (with its index in `jobs` and its observer) as it ends; a job whose configuration is invalid
/// or whose integrator is not RK4 gets its error there, and runs not at all. The order in which
/// solutions end depends on the batch; each solution does not.
pub fn simulate_lockstep<'a, const N: usize, const L: usize, R, S, O, F>(
    jobs: impl IntoIterator<Item = Job<'a, N, S, O>>,
    mut done: F,
) where
    R: Real,
    S: LaneFlow<N> + 'a,
    O: Observer<N, S::Discrete, S::Event>,
    F: FnMut(usize, Result<(Solution<N, S::Discrete>, O), ParamError>),
{
    const { assert!(R::LANES == L, "L is the lanes of R") };
    let mut queue = jobs.into_iter().enumerate();
    let mut lanes: [Option<Lane<'a, N, S, O>>; L] = std::array::from_fn(|_| None);
    loop {
        for slot in lanes.iter_mut() {
            prepare(slot, &mut queue, &mut done);
        }
        if lanes.iter().all(Option::is_none) {
            return;
        }
        let ends = rounds::<N, L, R, S, O>(&mut lanes);
        for (slot, e) in lanes.iter_mut().zip(ends) {
            if let Some(t) = e {
                end(slot, t, &mut done);
            }
        }
    }
}

impl<const N: usize, S: HybridSystem<N>, O: Observer<N, S::Discrete, S::Event>> Lane<'_, N, S, O> {
    /// The lane's step of a round of [`rounds`] to (t_new, x_new), planned with `stop_on_d`:
    /// without sets where it ends finite inside the lane's quiet `region` (its next decision,
    /// the same flow, is left to be taken), otherwise accepted, settled and followed by the next
    /// decision (`stop_on_d` and `region` renewed). Returns whether the lane can take the next
    /// round with the discrete state it had, and how it ended if it did.
    #[inline(always)]
    fn round_step(
        &mut self,
        t_new: f64,
        x_new: State<N>,
        stop_on_d: &mut bool,
        region: &mut Option<crate::QuietRegion<N>>,
    ) -> (bool, Option<crate::Termination>) {
        // Undecided, until the lane decides below.
        self.stop_on_d = None;
        let inside =
            |q: &crate::QuietRegion<N>| crate::engine::is_finite(&x_new) && q.contains(&x_new);
        if let Some(q) = region.filter(inside) {
            if self.quiet.lets(t_new, &x_new) {
                self.run.accept_quiet(t_new, x_new, &q);
                self.unseen += 1;
                return (self.run.may_step(), None);
            }
            self.show_quiet();
            self.run.accept_quiet(t_new, x_new, &q);
            let next = self.run.observe_step(&mut self.obs);
            self.quiet = self.obs.quiet();
            return match next {
                Next::End(e) => (false, Some(e)),
                Next::Continue => (self.run.may_step(), None),
            };
        }
        self.show_quiet();
        let j = self.run.j();
        self.run.accept(t_new, x_new, *stop_on_d);
        let next = match self.settle(t_new) {
            Next::Continue if self.run.j() == j => self.decide_flow(),
            next => next,
        };
        // Asked only where the lane's next steps could go unseen; every step is seen until
        // then.
        self.quiet = match self.run.quiet_flow() {
            Some(_) => self.obs.quiet(),
            None => crate::Quiet::NONE,
        };
        match next {
            Next::End(e) => (false, Some(e)),
            // A lane that jumped (its discrete state is no longer the gathered one) or does not
            // flow next: the caller takes it on.
            Next::Continue => match self.stop_on_d {
                Some(s) if self.run.j() == j => {
                    (*stop_on_d, *region) = (s, self.run.quiet_flow());
                    (true, None)
                }
                _ => (false, None),
            },
        }
    }

    /// The last of the quiet steps the observer has not seen, handed to it
    /// ([`Observer::on_quiet`]) before anything else reaches it.
    #[inline(always)]
    fn show_quiet(&mut self) {
        if self.unseen > 0 {
            self.obs.on_quiet(self.run.sample(), self.unseen);
            self.unseen = 0;
        }
    }

    /// The lane's next decision, where it is to flow (then `stop_on_d` is set) or to end; a
    /// jump leaves `stop_on_d` unset for the caller.
    #[inline(always)]
    fn decide_flow(&mut self) -> Next {
        self.show_quiet();
        self.stop_on_d = None;
        match self.run.decide(&mut self.obs) {
            Decision::Jumped => Next::Continue,
            Decision::Flow { stop_on_d } => {
                self.stop_on_d = Some(stop_on_d);
                Next::Continue
            }
            Decision::End(t) => Next::End(t),
        }
    }

    /// After the lane's flow step towards `target` was accepted: the observers see it, and a
    /// step cut at an event is followed by the lane's jumps and its partial step back to the
    /// grid point it was heading for, in scalar code, so that it stays in step with the batch.
    #[inline(always)]
    fn settle(&mut self, target: f64) -> Next {
        let mut next = self.run.observe_step(&mut self.obs);
        while let Next::Continue = next {
            if self.run.t >= target {
                break;
            }
            next = self.run.iterate(&mut self.obs);
        }
        next
    }
}

/// Rounds of lockstep steps while every lane flows and keeps its discrete state, with the
/// lanes' systems and discrete states gathered once into the system's flow kernel. A lane that flows inside its quiet region
/// (docs/model.md (1.2)) and whose step ends finite inside it accepts the step without sets,
/// end checks or priority, all of which it would pass (the region's sets are flow alone, j
/// does not change); every other lane accepts its step and decides its next one as ever. The
/// rounds stop after one in which a lane jumps, ends, or reaches t_final or its step limit; the
/// caller then takes the lanes on as usual. An empty slot computes a copy of the first lane's
/// step, which is dropped. Returns how each lane that ended did.
fn rounds<'a, const N: usize, const L: usize, R, S, O>(
    lanes: &mut [Option<Lane<'a, N, S, O>>; L],
) -> [Option<crate::Termination>; L]
where
    R: Real,
    S: LaneFlow<N> + 'a,
    O: Observer<N, S::Discrete, S::Event>,
{
    let mut ends = [None; L];
    let mut ls = lanes.each_mut().map(Option::as_mut);
    // An empty slot (the queue is done) computes a copy of the first lane, which is dropped.
    let Some(first) = ls.iter().position(Option::is_some) else {
        return ends;
    };
    let pick = |i: usize| match ls[if ls[i].is_some() { i } else { first }].as_deref() {
        Some(l) => l,
        None => unreachable!("the first lane is there"),
    };
    let sys: [&S; L] = std::array::from_fn(|i| pick(i).run.sys);
    let d: [S::Discrete; L] = std::array::from_fn(|i| pick(i).run.d.clone());
    let d: [&S::Discrete; L] = std::array::from_fn(|i| &d[i]);
    let mut kernel = S::kernel::<R>(&sys, &d);
    let mut regions = ls
        .each_ref()
        .map(|l| l.as_ref().and_then(|l| l.run.quiet_flow()));
    let mut stops = ls
        .each_ref()
        .map(|l| match l.as_ref().map(|l| l.stop_on_d) {
            Some(Some(s)) => s,
            Some(None) => unreachable!("every lane flows"),
            None => false,
        });
    // Rounds until the lane form is tried again, after a try that took few steps (a lane
    // near an obstacle or its observer's ball): trying costs a gathering of every lane.
    let mut wait = 0u32;
    loop {
        if wait == 0 {
            let steps = quiet_rounds::<N, L, R, S, O, _>(&mut ls, &regions, &mut kernel);
            wait = if steps < 16 { 32 } else { 0 };
        } else {
            wait -= 1;
        }
        let (mut t, mut h, mut t_next) = ([0.0; L], [0.0; L], [0.0; L]);
        let mut x = [State::<N>::zeros(); L];
        for (i, l) in ls.iter_mut().enumerate() {
            if let Some(l) = l {
                let r = &mut l.run;
                t_next[i] = r.stepper.next_time(r.t, r.cfg.t_final);
                (t[i], h[i], x[i]) = (r.t, t_next[i] - r.t, r.x);
            }
        }
        for i in (0..L).filter(|&i| ls[i].is_none()) {
            (t[i], h[i], x[i]) = (t[first], h[first], x[first]);
        }
        let xs: [R; N] = std::array::from_fn(|j| R::from_fn(|i| x[i][j]));
        let x_new = kernel.step(R::from_fn(|i| t[i]), &xs, R::from_fn(|i| h[i]));
        let x_new: [State<N>; L] =
            std::array::from_fn(|i| State::<N>::from_fn(|j, _| x_new[j].lane(i)));
        let mut go_on = true;
        for (i, l) in ls.iter_mut().enumerate() {
            if let Some(l) = l {
                let (more, end) = l.round_step(t_next[i], x_new[i], &mut stops[i], &mut regions[i]);
                (go_on, ends[i]) = (go_on && more, end);
            }
        }
        if !go_on {
            return ends;
        }
    }
}

/// The lanes' state, grid, quiet region and observers' [`crate::Quiet`] in lane form, for
/// [`quiet_rounds`].
struct QuietLanes<const N: usize, R> {
    t: R,
    x: [R; N],
    /// The grid: anchor, index of the last point (as f64: exact below 2^53), step, sliver.
    anchor: R,
    n: R,
    h: R,
    sliver: R,
    t_final: R,
    /// Steps every lane may take before its end checks are due.
    room: u64,
    /// The quiet regions, and the balls the observers keep to (radius infinite: none).
    region: (R, [R; N], [R; N]),
    until: R,
    within: (R, [R; N], [R; N]),
}

impl<const N: usize, R: Real> QuietLanes<N, R> {
    /// The lanes in lane form, where every slot holds a lane whose step may go unseen: in
    /// its quiet region, on an anchored grid, its observer's quiet time ahead.
    fn gather<S: HybridSystem<N>, O: Observer<N, S::Discrete, S::Event>, const L: usize>(
        ls: &[Option<&mut Lane<'_, N, S, O>>; L],
        regions: &[Option<crate::QuietRegion<N>>; L],
    ) -> Option<Self> {
        // The cheap tests first: most rounds near an obstacle fail one.
        for (l, q) in ls.iter().zip(regions) {
            let l = l.as_deref()?;
            if q.is_none() || l.quiet.until <= l.run.t {
                return None;
            }
        }
        let mut lanes = [None; L];
        for i in 0..L {
            let (l, q) = (ls[i].as_deref()?, regions[i].as_ref()?);
            lanes[i] = Some((l, q, l.run.stepper.grid()?));
        }
        let lane = |i: usize| match lanes[i] {
            Some(v) => v,
            None => unreachable!("every lane was gathered"),
        };
        let within = |i: usize| match lane(i).0.quiet.within {
            Some(b) => (b.radius_sq, b.center, b.weights),
            None => (f64::INFINITY, State::<N>::zeros(), State::<N>::zeros()),
        };
        let region = |i: usize| (lane(i).1.radius_sq, lane(i).1.center, lane(i).1.weights);
        Some(Self {
            t: R::from_fn(|i| lane(i).0.run.t),
            x: std::array::from_fn(|j| R::from_fn(|i| lane(i).0.run.x[j])),
            anchor: R::from_fn(|i| lane(i).2 .0),
            n: R::from_fn(|i| lane(i).2 .1 as f64),
            h: R::from_fn(|i| lane(i).2 .2),
            sliver: R::from_fn(|i| lane(i).2 .3),
            t_final: R::from_fn(|i| lane(i).0.run.cfg.t_final),
            room: (0..L).map(|i| lane(i).0.run.room()).min().unwrap_or(0),
            region: Self::ball(region),
            until: R::from_fn(|i| lane(i).0.quiet.until),
            within: Self::ball(within),
        })
    }

    /// The balls (radius_sq, center, weights) `f(i)` of the lanes, in lane form.
    #[inline(always)]
    fn ball(f: impl Fn(usize) -> (f64, State<N>, State<N>)) -> (R, [R; N], [R; N]) {
        let b: [(f64, State<N>, State<N>); MAX_LANES] =
            std::array::from_fn(|i| f(i.min(R::LANES - 1)));
        (
            R::from_fn(|i| b[i].0),
            std::array::from_fn(|j| R::from_fn(|i| b[i].1[j])),
            std::array::from_fn(|j| R::from_fn(|i| b[i].2[j])),
        )
    }

    /// Whether every lane's x lies inside its ball (radius_sq, center, weights), in the
    /// operations of [`crate::QuietRegion::contains`] and [`crate::Ball::contains`] (a weight
    /// of 0 adds 0 to the sum of a finite x).
    #[inline(always)]
    fn inside(x: &[R; N], (radius_sq, center, weights): &(R, [R; N], [R; N])) -> bool {
        let mut sum = R::splat(0.0);
        for j in 0..N {
            let u = x[j] - center[j];
            sum = sum + weights[j] * u * u;
        }
        sum.all_lt(*radius_sq)
    }
}

/// The loop of [`quiet_rounds`], run by the kernel as one stretch: the lanes' time, state and
/// the steps taken.
impl<const N: usize, R: Real> crate::Stretch<N, R> for QuietLanes<N, R> {
    type Output = (R, [R; N], u64);

    #[inline(always)]
    fn run<F: FnMut(R, &[R; N], R) -> [R; N]>(self, mut step: F) -> (R, [R; N], u64) {
        let q = self;
        let (mut t, mut x, mut n, mut steps) = (q.t, q.x, q.n, 0);
        while steps < q.room {
            let n_next = n + R::splat(1.0);
            // As `Rk4::next_time`: the next grid point, unless a sliver or t_final is near.
            let t_next = q.anchor + n_next * q.h;
            if !((t + q.sliver).all_lt(t_next) && t_next.all_lt(q.t_final - q.sliver)) {
                break;
            }
            let x_next = step(t, &x, t_next - t);
            let finite = x_next.iter().all(|c| c.all_finite());
            let unseen = t_next.all_lt(q.until) && Self::inside(&x_next, &q.within);
            if !(finite && Self::inside(&x_next, &q.region) && unseen) {
                break;
            }
            (t, x, n, steps) = (t_next, x_next, n_next, steps + 1);
        }
        (t, x, steps)
    }
}

/// Steps of every lane together, in lane form, while each lane's ends finite inside its quiet
/// region, on its grid (no sliver, not at t_final), before its end checks and where its
/// observer lets it go unseen ([`crate::Quiet::lets`]): nothing per lane but the kernel's step
/// and these tests in `R`'s operations, each the scalar test's on every lane. The first step
/// that some lane cannot take so is dropped, and taken again, to the same bits, by the round
/// that follows. Each lane then holds the last step taken, unseen. Returns how many steps.
#[inline(always)]
fn quiet_rounds<const N: usize, const L: usize, R, S, O, K>(
    ls: &mut [Option<&mut Lane<'_, N, S, O>>; L],
    regions: &[Option<crate::QuietRegion<N>>; L],
    kernel: &mut K,
) -> u64
where
    R: Real,
    S: HybridSystem<N>,
    O: Observer<N, S::Discrete, S::Event>,
    K: FlowKernel<N, R>,
{
    let Some(q) = QuietLanes::<N, R>::gather(ls, regions) else {
        return 0;
    };
    let (t, x, steps) = kernel.stretch(q);
    if steps == 0 {
        return 0;
    }
    for (i, l) in ls.iter_mut().enumerate() {
        if let (Some(l), Some(region)) = (l, &regions[i]) {
            let xi = State::<N>::from_fn(|j, _| x[j].lane(i));
            l.run.accept_quiet_steps(t.lane(i), xi, steps, region.sets);
            l.run.stepper.skip(steps);
            l.unseen += steps;
        }
    }
    steps
}

/// Brings the lane in `slot` to its next flow step: its jumps are taken, and a lane that ends
/// is handed to `done` and replaced from `queue` until one flows or the queue is empty. A lane
/// that has decided its flow step already (`stop_on_d` set) is left as it is: deciding again
/// would evaluate its sets again and, under random priority, draw again.
fn prepare<'a, const N: usize, S, O, F>(
    slot: &mut Option<Lane<'a, N, S, O>>,
    queue: &mut impl Iterator<Item = (usize, Job<'a, N, S, O>)>,
    done: &mut F,
) where
    S: LaneFlow<N> + 'a,
    O: Observer<N, S::Discrete, S::Event>,
    F: FnMut(usize, Result<(Solution<N, S::Discrete>, O), ParamError>),
{
    loop {
        let Some(lane) = slot else {
            match start(queue, done) {
                Some(l) => *slot = Some(l),
                None => return,
            }
            continue;
        };
        if lane.stop_on_d.is_some() {
            return;
        }
        match lane.decide_flow() {
            Next::End(t) => end(slot, t, done),
            // Flows: decided; otherwise it jumped, and decides again.
            Next::Continue if lane.stop_on_d.is_some() => return,
            Next::Continue => {}
        }
    }
}

/// The next job of `queue` that can run, started; those that cannot are handed to `done` with
/// their error.
fn start<'a, const N: usize, S, O, F>(
    queue: &mut impl Iterator<Item = (usize, Job<'a, N, S, O>)>,
    done: &mut F,
) -> Option<Lane<'a, N, S, O>>
where
    S: LaneFlow<N> + 'a,
    O: Observer<N, S::Discrete, S::Event>,
    F: FnMut(usize, Result<(Solution<N, S::Discrete>, O), ParamError>),
{
    for (id, mut job) in queue.by_ref() {
        let h = match (job.cfg.validate(), job.cfg.integrator) {
            (Err(e), _) => {
                done(id, Err(e));
                continue;
            }
            (Ok(()), Integrator::Rk4 { h }) => h,
            (Ok(()), Integrator::Dopri5(_)) => {
                let reason = "lockstep runs need the fixed-step RK4 integrator";
                done(id, Err(ParamError::new("integrator", reason)));
                continue;
            }
        };
        let run = Run::new(job.sys, Rk4::new(h), job.x0, job.d0, job.cfg);
        job.obs.on_start(run.sample());
        return Some(Lane {
            id,
            run,
            quiet: job.obs.quiet(),
            obs: job.obs,
            stop_on_d: None,
            unseen: 0,
        });
    }
    None
}

/// The lane in `slot` ends with `termination`: its solution goes to `done`, the slot is freed.
fn end<'a, const N: usize, S, O, F>(
    slot: &mut Option<Lane<'a, N, S, O>>,
    termination: crate::Termination,
    done: &mut F,
) where
    S: LaneFlow<N> + 'a,
    O: Observer<N, S::Discrete, S::Event>,
    F: FnMut(usize, Result<(Solution<N, S::Discrete>, O), ParamError>),
{
    if let Some(mut lane) = slot.take() {
        lane.show_quiet();
        let solution = lane.run.finish(termination, &mut lane.obs);
        done(lane.id, Ok((solution, lane.obs)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{simulate, Recorder, Sets, Termination};

    /// A bouncing ball whose floor restitution `k` differs between lanes; below a bounce
    /// speed of `stop` it leaves C and D (an `outside_c_and_d` end, early).
    /// With `quiet`, the ball bounds a quiet region above the floor (heights in (0, 2 x1): no
    /// set changes there), and counts its sets' evaluations.
    struct Ball {
        k: f64,
        stop: f64,
        quiet: bool,
        evaluations: std::cell::Cell<u64>,
    }
    impl Ball {
        fn new(k: f64, stop: f64, quiet: bool) -> Self {
            let evaluations = std::cell::Cell::new(0);
            Ball {
                k,
                stop,
                quiet,
                evaluations,
            }
        }
    }
    impl HybridSystem<2> for Ball {
        type Discrete = u32;
        type Event = ();
        fn flow_map(&self, _t: f64, x: &State<2>, _d: &u32) -> State<2> {
            State::<2>::new(x[1], -9.81 - 0.1 * x[1])
        }
        fn sets(&self, _t: f64, x: &State<2>, _d: &u32) -> Sets {
            let slow = x[0] <= 0.0 && x[1].abs() < self.stop;
            Sets {
                flow: x[0] >= 0.0 && !slow,
                jump: x[0] <= 0.0 && x[1] < 0.0 && !slow,
            }
        }
        fn sets_with_region(
            &self,
            t: f64,
            x: &State<2>,
            d: &u32,
        ) -> (Sets, Option<crate::QuietRegion<2>>) {
            self.evaluations.set(self.evaluations.get() + 1);
            let sets = self.sets(t, x, d);
            let region = (self.quiet && x[0] > 0.0).then(|| crate::QuietRegion {
                center: *x,
                weights: State::<2>::new(1.0, 0.0),
                radius_sq: x[0] * x[0],
                sets,
            });
            (sets, region)
        }
        fn jump_map(&self, _t: f64, x: &State<2>, d: &u32) -> (State<2>, u32, ()) {
            (State::<2>::new(0.0, -self.k * x[1]), d + 1, ())
        }
    }
    impl LaneFlow<2> for Ball {
        type Kernel<'a, R: Real> = crate::ByLane<'a, 2, Ball>;
        fn kernel<'a, R: Real>(sys: &[&'a Self], d: &[&'a u32]) -> Self::Kernel<'a, R> {
            crate::ByLane::new(sys, d)
        }
    }

    #[test]
    fn lockstep_solutions_are_the_scalar_ones_to_the_bit() {
        // Every other ball with a quiet region, so that batches mix lanes with and without.
        let balls: Vec<Ball> = (0..11)
            .map(|i| Ball::new(0.5 + 0.04 * i as f64, 0.5, i % 2 == 0))
            .collect();
        let cfg = SimConfig::new(6.0, Integrator::Rk4 { h: 1e-3 });
        let start = |i: usize| State::<2>::new(0.5 + 0.1 * i as f64, 0.0);
        let jobs = balls.iter().enumerate().map(|(i, sys)| Job {
            sys,
            x0: start(i),
            d0: 0,
            cfg: &cfg,
            obs: Recorder::<2, u32, ()>::default(),
        });
        let mut got = Vec::new();
        simulate_lockstep::<2, 4, crate::F64x4, _, _, _>(jobs, |i, r| got.push((i, r.unwrap())));
        assert_eq!(got.len(), balls.len());
        let mut ends = std::collections::BTreeSet::new();
        for (i, (sol, rec)) in got {
            let in_lockstep = balls[i].evaluations.replace(0);
            let mut want = Recorder::<2, u32, ()>::default();
            let s = simulate(&balls[i], start(i), 0, &cfg, &mut want).unwrap();
            // The same sets evaluated: where the region answers, neither evaluates them.
            assert_eq!(in_lockstep, balls[i].evaluations.get(), "lane {i}");
            if balls[i].quiet {
                assert!(
                    in_lockstep * 10 < s.steps,
                    "lane {i}: {in_lockstep} of {}",
                    s.steps
                );
            }
            assert_eq!(
                (sol.time, sol.x, sol.d, sol.steps),
                (s.time, s.x, s.d, s.steps)
            );
            assert_eq!(sol.termination, s.termination);
            assert_eq!(rec.jumps, want.jumps, "lane {i}");
            assert_eq!(rec.times, want.times, "lane {i}");
            assert_eq!(rec.states, want.states, "lane {i}");
            assert_eq!(rec.discrete, want.discrete, "lane {i}");
            ends.insert(format!("{:?}", s.termination));
        }
        // Some lanes end early (and are refilled), some at t_final.
        assert!(
            ends.contains(&format!("{:?}", Termination::OutsideSets)),
            "{ends:?}"
        );
        assert!(
            ends.contains(&format!("{:?}", Termination::TFinal)),
            "{ends:?}"
        );
    }

    #[test]
    fn lockstep_refuses_an_adaptive_integrator() {
        let ball = Ball::new(0.8, 0.1, false);
        let cfg = SimConfig::new(1.0, Integrator::Dopri5(Default::default()));
        let job = Job {
            sys: &ball,
            x0: State::<2>::new(1.0, 0.0),
            d0: 0,
            cfg: &cfg,
            obs: (),
        };
        let mut errors = Vec::new();
        simulate_lockstep::<2, 4, crate::F64x4, _, _, _>([job], |i, r| errors.push((i, r.err())));
        assert_eq!(errors.len(), 1);
        assert_eq!(
            errors[0].1.as_ref().map(|e| e.field.as_str()),
            Some("integrator")
        );
    }
}

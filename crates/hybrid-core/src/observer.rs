use crate::engine::Termination;
use crate::{HybridTime, State};
use std::ops::ControlFlow;

/// Which steps inside a quiet region an observer can do without ([`Observer::quiet`]): every
/// step that ends before `until` and, where a ball `within` is given, inside it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quiet<const N: usize> {
    /// Steps that end before this time need not be seen...
    pub until: f64,
    /// ...if they end inside this ball.
    pub within: Option<Ball<N>>,
}

/// A ball of states: every x with sum_i w_i (x_i - c_i)^2 < radius_sq (w the weights, c the
/// centre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ball<const N: usize> {
    /// Its centre.
    pub center: State<N>,
    /// Which components count, and how much (0: the component does not count).
    pub weights: State<N>,
    /// Its squared radius, in the weighted norm.
    pub radius_sq: f64,
}

impl<const N: usize> Ball<N> {
    /// Whether `x` lies inside the ball.
    #[inline(always)]
    pub fn contains(&self, x: &State<N>) -> bool {
        let mut sum = 0.0;
        for i in 0..N {
            if self.weights[i] != 0.0 {
                let u = x[i] - self.center[i];
                sum += self.weights[i] * u * u;
            }
        }
        sum < self.radius_sq
    }
}

impl<const N: usize> Quiet<N> {
    /// Every step is to be seen.
    pub const NONE: Quiet<N> = Quiet {
        until: f64::NEG_INFINITY,
        within: None,
    };
    /// No step is needed.
    pub const ALL: Quiet<N> = Quiet {
        until: f64::INFINITY,
        within: None,
    };

    /// What two observers can both do without: the earlier time, and the one ball either
    /// keeps to (two balls: every step is seen).
    #[inline(always)]
    pub fn and(self, other: Quiet<N>) -> Quiet<N> {
        let until = self.until.min(other.until);
        match (self.within, other.within) {
            (Some(_), Some(_)) => Quiet::NONE,
            (w, None) | (None, w) => Quiet { until, within: w },
        }
    }

    /// Whether a step ending at (t, x) may go unseen.
    #[inline(always)]
    pub fn lets(&self, t: f64, x: &State<N>) -> bool {
        t < self.until && self.within.as_ref().is_none_or(|b| b.contains(x))
    }
}

/// One point of a solution as an observer sees it: hybrid time and the full state.
#[derive(Debug)]
pub struct Sample<'a, const N: usize, D> {
    /// Hybrid time of the point.
    pub time: HybridTime,
    /// Continuous state.
    pub x: &'a State<N>,
    /// Discrete state.
    pub d: &'a D,
}

impl<const N: usize, D> Clone for Sample<'_, N, D> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<const N: usize, D> Copy for Sample<'_, N, D> {}

/// Streaming output of a simulation (docs/model.md §1.3): the engine calls it at the start, after
/// every accepted integrator step, at every jump (with the state before and after, at the same t,
/// with j and j + 1) and at the end. Whatever is recorded is the observer's business. An
/// observer that needs steps only from some time on, or outside some ball, says so
/// ([`Observer::quiet`]): steps
/// inside a quiet region before then reach it in batch form, the last of them
/// ([`Observer::on_quiet`]).
///
/// [`Observer::on_step`] may stop the run by returning [`ControlFlow::Break`]: the solution then
/// ends with [`Termination::Cancelled`] (an interrupt, a wall-clock budget, a condition met).
pub trait Observer<const N: usize, D, E> {
    /// The initial point.
    fn on_start(&mut self, _start: Sample<'_, N, D>) {}
    /// An accepted integrator step ending at `end`. `Break` ends the run (cancelled).
    fn on_step(&mut self, end: Sample<'_, N, D>) -> ControlFlow<()>;
    /// A jump from `before` (j) to `after` (j + 1), both at the same t.
    fn on_jump(&mut self, before: Sample<'_, N, D>, after: Sample<'_, N, D>, event: &E);
    /// The last point and why the solution ended.
    fn on_end(&mut self, _last: Sample<'_, N, D>, _termination: Termination) {}
    /// Which steps the observer can do without seeing one by one (docs/model.md §1.3): where
    /// the engine knows that no set can change (a quiet region), it may leave unseen a step
    /// that [`Quiet::lets`] pass, and hands the observer the last of such steps, in
    /// [`Observer::on_quiet`], before anything else. Asked again after every step the observer
    /// sees. The default, [`Quiet::NONE`]: every step is seen.
    #[inline(always)]
    fn quiet(&self) -> Quiet<N> {
        Quiet::NONE
    }
    /// The end of the last of `steps` steps left unseen ([`Observer::quiet`]), before the next
    /// point the observer sees.
    fn on_quiet(&mut self, _last: Sample<'_, N, D>, _steps: u64) {}
}

/// Observes nothing, and needs no step.
impl<const N: usize, D, E> Observer<N, D, E> for () {
    fn on_step(&mut self, _end: Sample<'_, N, D>) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
    fn on_jump(&mut self, _b: Sample<'_, N, D>, _a: Sample<'_, N, D>, _e: &E) {}
    #[inline(always)]
    fn quiet(&self) -> Quiet<N> {
        Quiet::ALL
    }
}

impl<const N: usize, D, E, O: Observer<N, D, E> + ?Sized> Observer<N, D, E> for &mut O {
    fn on_start(&mut self, s: Sample<'_, N, D>) {
        (**self).on_start(s)
    }
    fn on_step(&mut self, s: Sample<'_, N, D>) -> ControlFlow<()> {
        (**self).on_step(s)
    }
    fn on_jump(&mut self, b: Sample<'_, N, D>, a: Sample<'_, N, D>, e: &E) {
        (**self).on_jump(b, a, e)
    }
    fn on_end(&mut self, s: Sample<'_, N, D>, t: Termination) {
        (**self).on_end(s, t)
    }
    #[inline(always)]
    fn quiet(&self) -> Quiet<N> {
        (**self).quiet()
    }
    fn on_quiet(&mut self, s: Sample<'_, N, D>, steps: u64) {
        (**self).on_quiet(s, steps)
    }
}

/// Every observer is called; the run stops if any of them says so.
#[inline]
fn both(a: ControlFlow<()>, b: ControlFlow<()>) -> ControlFlow<()> {
    if a.is_break() || b.is_break() {
        ControlFlow::Break(())
    } else {
        ControlFlow::Continue(())
    }
}

/// Two observers side by side, called in order.
impl<const N: usize, D, E, A: Observer<N, D, E>, B: Observer<N, D, E>> Observer<N, D, E>
    for (A, B)
{
    fn on_start(&mut self, s: Sample<'_, N, D>) {
        self.0.on_start(s);
        self.1.on_start(s);
    }
    fn on_step(&mut self, s: Sample<'_, N, D>) -> ControlFlow<()> {
        both(self.0.on_step(s), self.1.on_step(s))
    }
    fn on_jump(&mut self, b: Sample<'_, N, D>, a: Sample<'_, N, D>, e: &E) {
        self.0.on_jump(b, a, e);
        self.1.on_jump(b, a, e);
    }
    fn on_end(&mut self, s: Sample<'_, N, D>, t: Termination) {
        self.0.on_end(s, t);
        self.1.on_end(s, t);
    }
    /// The second's first: where it needs every step, the first is not asked.
    #[inline(always)]
    fn quiet(&self) -> Quiet<N> {
        match self.1.quiet() {
            q if q.until == f64::NEG_INFINITY => Quiet::NONE,
            q => self.0.quiet().and(q),
        }
    }
    fn on_quiet(&mut self, s: Sample<'_, N, D>, steps: u64) {
        self.0.on_quiet(s, steps);
        self.1.on_quiet(s, steps);
    }
}

/// Three observers side by side, called in order.
impl<const N: usize, D, E, A, B, C> Observer<N, D, E> for (A, B, C)
where
    A: Observer<N, D, E>,
    B: Observer<N, D, E>,
    C: Observer<N, D, E>,
{
    fn on_start(&mut self, s: Sample<'_, N, D>) {
        self.0.on_start(s);
        self.1.on_start(s);
        self.2.on_start(s);
    }
    fn on_step(&mut self, s: Sample<'_, N, D>) -> ControlFlow<()> {
        both(
            both(self.0.on_step(s), self.1.on_step(s)),
            self.2.on_step(s),
        )
    }
    fn on_jump(&mut self, b: Sample<'_, N, D>, a: Sample<'_, N, D>, e: &E) {
        self.0.on_jump(b, a, e);
        self.1.on_jump(b, a, e);
        self.2.on_jump(b, a, e);
    }
    fn on_end(&mut self, s: Sample<'_, N, D>, t: Termination) {
        self.0.on_end(s, t);
        self.1.on_end(s, t);
        self.2.on_end(s, t);
    }
    /// The last's first: where one needs every step, those before it are not asked.
    #[inline(always)]
    fn quiet(&self) -> Quiet<N> {
        let none = |q: &Quiet<N>| q.until == f64::NEG_INFINITY;
        let c = self.2.quiet();
        if none(&c) {
            return Quiet::NONE;
        }
        let b = self.1.quiet();
        if none(&b) {
            return Quiet::NONE;
        }
        self.0.quiet().and(b).and(c)
    }
    fn on_quiet(&mut self, s: Sample<'_, N, D>, steps: u64) {
        self.0.on_quiet(s, steps);
        self.1.on_quiet(s, steps);
        self.2.on_quiet(s, steps);
    }
}

/// Stores every point of the solution: the start, every step and the state after every jump (the
/// state before a jump is the point recorded just before it). Meant for tests and short runs;
/// long runs should use a decimating observer instead.
#[derive(Debug, Clone)]
pub struct Recorder<const N: usize, D, E> {
    /// Hybrid times, one per recorded point.
    pub times: Vec<HybridTime>,
    /// Continuous states, one per recorded point.
    pub states: Vec<State<N>>,
    /// Discrete states, one per recorded point.
    pub discrete: Vec<D>,
    /// Every jump: its hybrid time before the jump and the event.
    pub jumps: Vec<(HybridTime, E)>,
    /// How the solution ended, once it has.
    pub termination: Option<Termination>,
}

impl<const N: usize, D, E> Default for Recorder<N, D, E> {
    fn default() -> Self {
        Self {
            times: Vec::new(),
            states: Vec::new(),
            discrete: Vec::new(),
            jumps: Vec::new(),
            termination: None,
        }
    }
}

impl<const N: usize, D: Clone, E: Clone> Recorder<N, D, E> {
    fn push(&mut self, s: Sample<'_, N, D>) {
        self.times.push(s.time);
        self.states.push(*s.x);
        self.discrete.push(s.d.clone());
    }
}

impl<const N: usize, D: Clone, E: Clone> Observer<N, D, E> for Recorder<N, D, E> {
    fn on_start(&mut self, s: Sample<'_, N, D>) {
        self.push(s);
    }
    fn on_step(&mut self, s: Sample<'_, N, D>) -> ControlFlow<()> {
        self.push(s);
        ControlFlow::Continue(())
    }
    fn on_jump(&mut self, b: Sample<'_, N, D>, a: Sample<'_, N, D>, e: &E) {
        self.jumps.push((b.time, e.clone()));
        self.push(a);
    }
    fn on_end(&mut self, _s: Sample<'_, N, D>, t: Termination) {
        self.termination = Some(t);
    }
}

use crate::State;

/// Membership of a point in the flow set C and the jump set D.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sets {
    /// The point is in C.
    pub flow: bool,
    /// The point is in D.
    pub jump: bool,
}

impl Sets {
    /// In C and not in D: flow alone.
    pub const FLOW: Sets = Sets {
        flow: true,
        jump: false,
    };
}

/// A region around a point in which a system's sets are known to stay what they are there, as
/// long as its discrete state does not change (docs/model.md §1.3, (1.2)): every x' with
/// sum_i weights[i] (x'_i - center_i)^2 < radius_sq has the sets `sets`, at any time. The
/// engine checks the points of later steps against it instead of evaluating the sets, and
/// forgets it at the next jump.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuietRegion<const N: usize> {
    /// The point where the region was computed.
    pub center: State<N>,
    /// Which components count, and how much (for example 1 for a position's, 0 for the rest).
    pub weights: State<N>,
    /// The squared radius of the region, in the weighted norm.
    pub radius_sq: f64,
    /// The sets at every point of the region.
    pub sets: Sets,
}

impl<const N: usize> QuietRegion<N> {
    /// Whether `x` lies inside the region.
    #[inline(always)]
    pub fn contains(&self, x: &State<N>) -> bool {
        let mut sum = 0.0;
        for i in 0..N {
            let u = x[i] - self.center[i];
            sum += self.weights[i] * u * u;
        }
        sum < self.radius_sq
    }
}

/// A hybrid system H = (C, F, D, G) over a continuous state `x` in R^N and a discrete state `d`
/// (docs/model.md §1, (1.1)):
///
/// - flow:  (x, d) in C  =>  dx/dt = F(t, x, d), with d constant;
/// - jump:  (x, d) in D  =>  (x, d)+ = G(t, x, d).
///
/// C and D are given together by [`HybridSystem::sets`], since they usually share their work;
/// [`HybridSystem::flow_set`] and [`HybridSystem::jump_set`] read one of them. The
/// implementation must be cheap to call: the engine evaluates the flow map at every integrator
/// stage and the sets at the end of every step.
pub trait HybridSystem<const N: usize> {
    /// The discrete part of the state (modes, counters, memories). It changes only at jumps.
    type Discrete: Clone;
    /// What a jump reports about itself (for example which part of D fired); `()` if nothing.
    type Event: Clone;

    /// The flow map F(t, x, d): the time derivative of `x` while flowing.
    fn flow_map(&self, t: f64, x: &State<N>, d: &Self::Discrete) -> State<N>;

    /// Membership in the flow set C and the jump set D.
    fn sets(&self, t: f64, x: &State<N>, d: &Self::Discrete) -> Sets;

    /// The jump map G(t, x, d), called only at points of D. Returns the state after the jump and
    /// the event describing it.
    fn jump_map(
        &self,
        t: f64,
        x: &State<N>,
        d: &Self::Discrete,
    ) -> (State<N>, Self::Discrete, Self::Event);

    /// The sets at (t, x, d), with, where the system can bound one, a [`QuietRegion`] around x
    /// in which they stay the same until the next jump. The default: the sets, and no region.
    /// A region must be sound: the engine does not evaluate the sets inside it.
    #[inline(always)]
    fn sets_with_region(
        &self,
        t: f64,
        x: &State<N>,
        d: &Self::Discrete,
    ) -> (Sets, Option<QuietRegion<N>>) {
        (self.sets(t, x, d), None)
    }

    /// Membership in the flow set C.
    fn flow_set(&self, t: f64, x: &State<N>, d: &Self::Discrete) -> bool {
        self.sets(t, x, d).flow
    }

    /// Membership in the jump set D.
    fn jump_set(&self, t: f64, x: &State<N>, d: &Self::Discrete) -> bool {
        self.sets(t, x, d).jump
    }
}

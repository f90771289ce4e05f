use crate::State;

/// Membership of a point in the flow set C and the jump set D.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sets {
    /// The point is in C.
    pub flow: bool,
    /// The point is in D.
    pub jump: bool,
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

    /// Membership in the flow set C.
    fn flow_set(&self, t: f64, x: &State<N>, d: &Self::Discrete) -> bool {
        self.sets(t, x, d).flow
    }

    /// Membership in the jump set D.
    fn jump_set(&self, t: f64, x: &State<N>, d: &Self::Discrete) -> bool {
        self.sets(t, x, d).jump
    }
}

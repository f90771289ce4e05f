use crate::State;

/// A hybrid system H = (C, F, D, G) over a continuous state `x` in R^N and a discrete state `d`
/// (MODEL.md section 1):
///
/// - flow:  (x, d) in C  =>  dx/dt = F(t, x, d), with d constant;
/// - jump:  (x, d) in D  =>  (x, d)+ = G(t, x, d).
///
/// The implementation must be cheap to call: the engine evaluates the flow map at every
/// integrator stage and the two sets at the end of every step.
pub trait HybridSystem<const N: usize> {
    /// The discrete part of the state (modes, counters, memories). It changes only at jumps.
    type Discrete: Clone;
    /// What a jump reports about itself (for example which part of D fired); `()` if nothing.
    type Event: Clone;

    /// The flow map F(t, x, d): the time derivative of `x` while flowing.
    fn flow_map(&self, t: f64, x: &State<N>, d: &Self::Discrete) -> State<N>;

    /// Membership in the flow set C.
    fn flow_set(&self, t: f64, x: &State<N>, d: &Self::Discrete) -> bool;

    /// Membership in the jump set D.
    fn jump_set(&self, t: f64, x: &State<N>, d: &Self::Discrete) -> bool;

    /// Membership in (C, D) together. The engine calls this once per accepted step; override it
    /// when the two sets share work.
    #[inline]
    fn sets(&self, t: f64, x: &State<N>, d: &Self::Discrete) -> (bool, bool) {
        (self.flow_set(t, x, d), self.jump_set(t, x, d))
    }

    /// The jump map G(t, x, d), called only at points of D. Returns the state after the jump and
    /// the event describing it.
    fn jump_map(
        &self,
        t: f64,
        x: &State<N>,
        d: &Self::Discrete,
    ) -> (State<N>, Self::Discrete, Self::Event);
}

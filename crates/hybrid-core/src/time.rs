/// A point of hybrid time: ordinary time `t` and jump counter `j`.
///
/// Along a solution, t and j never decrease; a flow advances t with j fixed, a jump advances j by
/// one with t fixed (docs/model.md §1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridTime {
    /// Ordinary (continuous) time in seconds.
    pub t: f64,
    /// Number of jumps so far.
    pub j: u64,
}

impl HybridTime {
    /// A hybrid time point.
    pub fn new(t: f64, j: u64) -> Self {
        Self { t, j }
    }
}

//! The signal J that the laws drive down (docs/model.md §2, §2.3): its field, the source x* it
//! leads to, and how that source moves. J is measured only at the vehicle's position.
//!
//! Every field is written as it is at t = 0 (for a linear motion, at the time `at` the source
//! passes its `target`) and moves with its source: J(t, x) = F(x - (x*(t) - x*_0)) (2.10). The
//! quadratic, the Gaussian and the plume are centred on the source; a mixture's peaks, a grid
//! and an expression are written in the plane's own coordinates.

use crate::elementary::exp;
use crate::geometry::Vec2;
use crate::{Expr, Motion};
use hybrid_core::param::{positive, ParamError};
use std::sync::Arc;

mod grid;
mod plume;
#[cfg(feature = "serde")]
mod table;

pub use grid::{Grid, GridFileError, Patch, MAX_FILE_BYTES, MIN_SIDE};
pub use plume::{k0_scaled, Frame, Plume};
#[cfg(feature = "serde")]
pub use table::{reading_files_from, Holds, PeakTable, SignalKind, SignalTable, WindTable};

/// The default source x* = (3, 0) of the thesis's studies.
pub const DEFAULT_TARGET: Vec2 = Vec2::new(3.0, 0.0);

/// Most peaks of a mixture.
pub const MAX_PEAKS: usize = 64;

/// The signal J to be minimised (docs/model.md §2, §2.3), measured only at the vehicle's position.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "SignalTable", into = "SignalTable")
)]
pub struct Signal {
    /// The field F, as it is when the source is at `target`.
    pub field: Field,
    /// The source x*_0: where the distance of a run is measured to, at t = 0 (at `at` for a
    /// linear motion).
    pub target: Vec2,
    /// How the source moves (it does not, by default), as an obstacle's centre does (§2.1).
    pub motion: Motion,
}

/// The shape of J (docs/model.md §2.3, (2.1), (2.2), (2.6)-(2.9)). With a tag of its own (rather
/// than one in a niche of its variants), so that the evaluation's dispatch loads a byte.
#[derive(Debug, Clone, PartialEq)]
#[repr(u8)]
pub enum Field {
    /// J(x) = |x - x*|^2 (2.1).
    Quadratic,
    /// J(x) = A (1 - exp(-|x - x*|^2 / (2 s^2))) (2.2).
    Gaussian {
        /// A > 0.
        amplitude: f64,
        /// s > 0 (m).
        width: f64,
    },
    /// J(x) = sum_k A_k (1 - exp(-|x - c_k|^2 / (2 s_k^2))) (2.7): a local minimum at each
    /// peak far enough from the others.
    Mixture(Mixture),
    /// J(x) = c_peak - c(x - x*) (2.6): a plume from the source x*.
    Plume(PlumeField),
    /// J(x) from a grid of values, interpolated (2.8).
    Grid(GridField),
    /// J(x) = f(x1, x2, t), an expression (2.9).
    Expression(Arc<Expr>),
}

/// A grid and what its values are.
#[derive(Debug, Clone, PartialEq)]
pub struct GridField {
    /// The interpolated values G.
    pub grid: Grid,
    /// J = G, or J = max G - G for a concentration.
    pub concentration: bool,
}

impl GridField {
    /// J at `x` (2.8): G(x), or max G - G(x) for a concentration.
    #[inline]
    pub fn value(&self, x: &Vec2) -> f64 {
        self.value_in(x, &mut Patch::new())
    }

    /// [`GridField::value`] through `patch` ([`Grid::value_in`]).
    #[inline(always)]
    pub fn value_in(&self, x: &Vec2, patch: &mut Patch) -> f64 {
        let g = self.grid.value_in(x, patch);
        match self.concentration {
            true => self.grid.max() - g,
            false => g,
        }
    }

    /// The node where J is least (the first of equals): a grid's default source.
    pub fn least(&self) -> Vec2 {
        let g = &self.grid;
        let mut best = (f64::INFINITY, 0);
        for (k, &v) in g.values().iter().enumerate() {
            let j = if self.concentration { g.max() - v } else { v };
            if j < best.0 {
                best = (j, k);
            }
        }
        let (i, k) = (best.1 % g.nx(), best.1 / g.nx());
        g.origin() + g.spacing().component_mul(&Vec2::new(i as f64, k as f64))
    }
}

/// One peak of a mixture: c_k, A_k > 0 and s_k > 0 (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// c_k.
    pub center: Vec2,
    /// A_k > 0.
    pub amplitude: f64,
    /// s_k > 0.
    pub width: f64,
}

/// A mixture's peaks (a slice of them, by `Deref`), each with -1/(2 s_k^2) found once.
#[derive(Debug, Clone, PartialEq)]
pub struct Mixture {
    peaks: Arc<[Peak]>,
    /// (c_k, A_k, -1/(2 s_k^2)) of each peak, for the evaluation.
    terms: Arc<[(Vec2, f64, f64)]>,
}

impl Mixture {
    /// The mixture of `peaks`.
    pub fn new(peaks: Arc<[Peak]>) -> Self {
        let term = |p: &Peak| (p.center, p.amplitude, -0.5 / (p.width * p.width));
        let terms = peaks.iter().map(term).collect();
        Self { peaks, terms }
    }
}

impl std::ops::Deref for Mixture {
    type Target = [Peak];
    fn deref(&self) -> &[Peak] {
        &self.peaks
    }
}

impl From<Vec<Peak>> for Mixture {
    fn from(peaks: Vec<Peak>) -> Self {
        Self::new(peaks.into())
    }
}

impl From<Arc<[Peak]>> for Mixture {
    fn from(peaks: Arc<[Peak]>) -> Self {
        Self::new(peaks)
    }
}

impl FromIterator<Peak> for Mixture {
    fn from_iter<I: IntoIterator<Item = Peak>>(peaks: I) -> Self {
        Self::new(peaks.into_iter().collect())
    }
}

/// A plume with its peak concentration found once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlumeField {
    plume: Plume,
    /// Its constants, for the evaluation.
    frame: Frame,
    /// c_peak, the largest concentration.
    peak: f64,
}

impl PlumeField {
    /// The field of `plume`, with its peak.
    pub fn new(plume: Plume) -> Self {
        let peak = plume.peak().1;
        Self {
            plume,
            frame: plume.frame(),
            peak,
        }
    }

    /// The plume's parameters.
    pub fn plume(&self) -> &Plume {
        &self.plume
    }

    /// c_peak.
    pub fn peak(&self) -> f64 {
        self.peak
    }
}

impl Default for Signal {
    /// The quadratic signal with its source at (3, 0).
    fn default() -> Self {
        Signal::quadratic(DEFAULT_TARGET)
    }
}

impl Signal {
    /// J(x) = |x - target|^2 around a source that does not move.
    pub fn quadratic(target: Vec2) -> Self {
        Self::fixed(Field::Quadratic, target)
    }

    /// The field `field` with its source at `target`, not moving.
    pub fn fixed(field: Field, target: Vec2) -> Self {
        Self {
            field,
            target,
            motion: Motion::Static,
        }
    }

    /// The quadratic around a source that does not move: the laws' kernels compute it in
    /// lane form.
    pub fn is_static_quadratic(&self) -> bool {
        matches!(self.field, Field::Quadratic) && matches!(self.motion, Motion::Static)
    }

    /// Each parameter of the field finite and in range, the motion valid; errors name their
    /// key.
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.motion.start().is_none() {
            crate::environment::in_plane("target", &self.target)?;
        }
        self.motion.validate().map_err(|e| e.within("motion"))?;
        match &self.field {
            // A grid is checked as it is built (Grid::new).
            Field::Quadratic | Field::Expression(_) | Field::Grid(_) => Ok(()),
            Field::Gaussian { amplitude, width } => {
                positive("amplitude", *amplitude)?;
                positive("width", *width)
            }
            Field::Mixture(m) => validate_peaks(m),
            Field::Plume(p) => p.plume.validate(),
        }
    }

    /// The source stays in the plane over a run from 0 to `t_final`.
    pub fn validate_until(&self, t_final: f64) -> Result<(), ParamError> {
        self.motion
            .validate_until(self.target, t_final)
            .map_err(|e| e.within("motion"))
    }

    /// J finite at the start `x` (an expression can be undefined there).
    pub fn validate_at(&self, x: &Vec2, key: &str) -> Result<(), ParamError> {
        let j = self.value(0.0, x);
        if j.is_finite() {
            return Ok(());
        }
        let m = format!("J = {j} at {key} [{}, {}] at t = 0", x[0], x[1]);
        let field = match self.field {
            Field::Expression(_) => "expression",
            _ => "",
        };
        Err(ParamError::new(field, m))
    }

    /// Whether the source moves.
    pub fn moves(&self) -> bool {
        self.motion.moves()
    }

    /// The source x*(t) (docs/model.md §2.3, (2.10)).
    #[inline(always)]
    pub fn target_at(&self, t: f64) -> Vec2 {
        match self.motion {
            Motion::Static => self.target,
            _ => self.motion.position(self.target, t),
        }
    }

    /// J(t, x) (docs/model.md §2.3, (2.1)-(2.10)): the quadratic around a fixed source inline,
    /// every other field in a call (so that the code that asks stays small).
    #[inline]
    pub fn value(&self, t: f64, x: &Vec2) -> f64 {
        match self.is_static_quadratic() {
            true => (x - self.target).norm_squared(),
            false => self.value_of_field(t, x),
        }
    }

    /// [`Signal::value`] of a field other than the static quadratic.
    #[inline(never)]
    fn value_of_field(&self, t: f64, x: &Vec2) -> f64 {
        self.evaluate(
            t,
            x,
            |t| self.shift(t),
            |g: &GridField, x: &Vec2| g.value(x),
        )
    }

    /// [`Signal::value`], with what one run's evaluations share kept in `memo` (a moving
    /// source's recent positions, a grid's cell): the same number, for less.
    #[inline(always)]
    pub fn value_in(&self, t: f64, x: &Vec2, memo: &mut Memo) -> f64 {
        let Memo { shifts, patch } = memo;
        let shift = |t| shifts.shift(t, || self.shift(t));
        self.evaluate(
            t,
            x,
            shift,
            #[inline(always)]
            |g: &GridField, x: &Vec2| g.value_in(x, patch),
        )
    }

    /// The source's shift x*(t) - x*_0 (2.10): out of line, so that the kernels that look it up
    /// in a [`Memo`] keep only the lookup inline.
    #[inline(never)]
    fn shift(&self, t: f64) -> Vec2 {
        self.motion.position(self.target, t) - self.target
    }

    /// J(t, x) with the source's shift x*(t) - x*_0 at t by `shift` (2.10) and a grid's value
    /// by `grid`.
    #[inline(always)]
    fn evaluate(
        &self,
        t: f64,
        x: &Vec2,
        shift: impl FnOnce(f64) -> Vec2,
        grid: impl FnOnce(&GridField, &Vec2) -> f64,
    ) -> f64 {
        match self.motion {
            Motion::Static => self.field_value(t, x, grid),
            _ => self.field_value(t, &(x - shift(t)), grid),
        }
    }

    /// F(t, x), the field as written, with a grid's value by `grid`: inlined into the kernels,
    /// the costly arms calls.
    #[inline(always)]
    fn field_value(&self, t: f64, x: &Vec2, grid: impl FnOnce(&GridField, &Vec2) -> f64) -> f64 {
        let r2 = || (x - self.target).norm_squared();
        match &self.field {
            Field::Quadratic => r2(),
            Field::Gaussian { amplitude, width } => {
                gaussian(*amplitude, -0.5 / (width * width), r2())
            }
            Field::Mixture(m) => mixture(&m.terms, x),
            Field::Plume(p) => p.peak - p.frame.concentration(&(x - self.target)),
            Field::Grid(g) => grid(g, x),
            Field::Expression(e) => e.eval(x[0], x[1], t),
        }
    }
}

/// What a run's evaluations of its signal share ([`Signal::value_in`]): the source's shift at
/// the two latest times asked, and a grid's polynomial on the latest cell.
#[derive(Debug, Clone, Default)]
pub struct Memo {
    shifts: Shifts,
    patch: Patch,
}

impl Memo {
    /// Nothing kept.
    pub const fn new() -> Self {
        Self {
            shifts: Shifts::new(),
            patch: Patch::new(),
        }
    }
}

/// A moving source's shift at the two latest times asked, the newer first: an RK4 step asks
/// at t, twice at t + h/2 and at t + h, and the next step starts at t + h, so two of its four
/// are new, and each of the others is the newer entry.
#[derive(Debug, Clone)]
struct Shifts {
    /// (t, x*(t) - x*_0); t NaN for none.
    kept: [(f64, Vec2); 2],
}

impl Default for Shifts {
    fn default() -> Self {
        Self::new()
    }
}

impl Shifts {
    const fn new() -> Self {
        Self {
            kept: [(f64::NAN, Vec2::new(0.0, 0.0)); 2],
        }
    }

    /// The shift at t: kept, or computed by `shift` and kept as the newer entry.
    #[inline(always)]
    fn shift(&mut self, t: f64, shift: impl FnOnce() -> Vec2) -> Vec2 {
        // The same t gives the same shift (NaN, the empty entries' t, never matches).
        let [newer, older] = self.kept;
        if newer.0 == t {
            return newer.1;
        }
        if older.0 == t {
            return older.1;
        }
        let v = shift();
        self.kept = [(t, v), newer];
        v
    }
}

/// A (1 - exp(c r^2)) (2.2) with c = -1/(2 s^2) < 0, r^2 the distance squared: c depends on s
/// alone, so that its division (where it is not found once) runs beside r^2's operations
/// rather than after them (a stage's position waits on the previous stage's J).
#[inline(always)]
fn gaussian(amplitude: f64, c: f64, r2: f64) -> f64 {
    amplitude * (1.0 - exp(r2 * c))
}

/// sum_k A_k (1 - exp(-|x - c_k|^2 / (2 s_k^2))) (2.7), from each peak's (c_k, A_k,
/// -1/(2 s_k^2)): the peaks independent of each other, so that their exponentials overlap.
#[inline(always)]
fn mixture(terms: &[(Vec2, f64, f64)], x: &Vec2) -> f64 {
    let mut j = 0.0;
    for (center, amplitude, c) in terms {
        j += gaussian(*amplitude, *c, (x - center).norm_squared());
    }
    j
}

/// One to [`MAX_PEAKS`] peaks, each with a centre in the plane and A_k, s_k > 0.
fn validate_peaks(peaks: &[Peak]) -> Result<(), ParamError> {
    if peaks.is_empty() || peaks.len() > MAX_PEAKS {
        let m = format!("{} peaks: from 1 to {MAX_PEAKS}", peaks.len());
        return Err(ParamError::new("peaks", m));
    }
    for (k, p) in peaks.iter().enumerate() {
        let at = |e: ParamError| e.within(&format!("peaks[{k}]"));
        crate::environment::in_plane("center", &p.center).map_err(at)?;
        positive("amplitude", p.amplitude).map_err(at)?;
        positive("width", p.width).map_err(at)?;
    }
    Ok(())
}

/// The centre of the mixture's largest peak (the first of equals): its default source.
pub fn strongest(peaks: &[Peak]) -> Option<Vec2> {
    let mut best: Option<&Peak> = None;
    for p in peaks {
        if best.is_none_or(|b| p.amplitude > b.amplitude) {
            best = Some(p);
        }
    }
    best.map(|p| p.center)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signals_vanish_at_the_target_and_are_positive_elsewhere() {
        let t = Vec2::new(3.0, 0.0);
        let q = Signal::quadratic(t);
        let field = Field::Gaussian {
            amplitude: 2.0,
            width: 0.5,
        };
        let g = Signal::fixed(field, t);
        assert_eq!(q.value(0.0, &t), 0.0);
        assert_eq!(g.value(0.0, &t), 0.0);
        let x = Vec2::new(1.0, 1.0);
        assert!((q.value(0.0, &x) - 5.0).abs() < 1e-15);
        let want = 2.0 * (1.0 - (-5.0f64 / 0.5).exp());
        assert!((g.value(0.0, &x) - want).abs() < 1e-15);
    }

    #[test]
    fn a_mixture_has_a_local_minimum_at_each_separated_peak() {
        let peaks: Arc<[Peak]> = Arc::from(vec![
            Peak {
                center: Vec2::new(3.0, 0.0),
                amplitude: 2.0,
                width: 0.5,
            },
            Peak {
                center: Vec2::new(0.0, 2.0),
                amplitude: 1.0,
                width: 0.5,
            },
        ]);
        assert_eq!(strongest(&peaks), Some(Vec2::new(3.0, 0.0)));
        let s = Signal::fixed(Field::Mixture(peaks.into()), Vec2::new(3.0, 0.0));
        for c in [Vec2::new(3.0, 0.0), Vec2::new(0.0, 2.0)] {
            let j = s.value(0.0, &c);
            for d in [Vec2::new(0.05, 0.0), Vec2::new(0.0, -0.05)] {
                assert!(s.value(0.0, &(c + d)) > j && s.value(0.0, &(c - d)) > j);
            }
        }
        assert!(s.value(0.0, &Vec2::new(3.0, 0.0)) < s.value(0.0, &Vec2::new(0.0, 2.0)));
    }

    #[test]
    fn a_moving_source_carries_its_field() {
        let motion = Motion::Linear {
            velocity: Vec2::new(0.0, 0.1),
            at: 0.0,
        };
        let s = Signal {
            field: Field::Quadratic,
            target: Vec2::new(3.0, 0.0),
            motion,
        };
        assert_eq!(s.target_at(10.0), Vec2::new(3.0, 1.0));
        assert_eq!(s.value(10.0, &Vec2::new(3.0, 1.0)), 0.0);
        assert!((s.value(10.0, &Vec2::new(3.0, 0.0)) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn an_expression_gives_the_quadratic() {
        let e = Expr::parse("(x1 - 3)^2 + x2^2").unwrap();
        let s = Signal::fixed(Field::Expression(Arc::new(e)), DEFAULT_TARGET);
        let q = Signal::default();
        for x in [
            Vec2::new(0.0, 0.0),
            Vec2::new(2.5, -1.25),
            Vec2::new(3.0, 0.0),
        ] {
            assert!((s.value(1.0, &x) - q.value(1.0, &x)).abs() < 1e-12);
        }
    }
}

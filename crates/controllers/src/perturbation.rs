//! The adversarial signal e = epsilon s(x, t) and where it enters the loop (docs/model.md §5,
//! (5.1) to (5.5)).

use crate::geometry::Vec2;
use crate::Expr;
use hybrid_core::param::{finite, non_negative, ParamError};

/// The shape s of the signal: which reading of the thesis's (5.12)-(5.13) (docs/model.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum Shape {
    /// The printed band (5.1): each component looks only at its own coordinate,
    /// s_i = x_i - c_i where |x_i - c_i| <= h_i.
    #[cfg_attr(feature = "serde", serde(alias = "band"))]
    PerAxis,
    /// (5.2): both components of x - c, active only inside the rectangle.
    Box,
    /// The line-holding signal (5.3): s = (0, x2 - c2) where |x2 - c2| <= h2; it holds a path
    /// on the line x2 = c2 through the obstacle.
    Line,
    /// s1 and s2 given as expressions of x1, x2 and t (5.4).
    Expression,
}

/// Where the perturbation enters the closed loop (docs/model.md §5, (5.5)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum Entry {
    /// Subtracted from the vehicle's velocity (the thesis).
    Velocity,
    /// J (the whole J_q) is measured at x + e.
    #[cfg_attr(feature = "serde", serde(alias = "measurement_plus"))]
    Measurement,
    /// J is measured at x - e.
    MeasurementMinus,
    /// The output is perturbed: y = J_q(x) + epsilon (s1 + s2).
    Output,
}

/// e = epsilon s(x, t) (docs/model.md §5).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Perturbation {
    /// Size epsilon >= 0 (0 switches it off).
    pub epsilon: f64,
    /// Centre c of the window and point the perturbation pulls towards.
    #[cfg_attr(feature = "serde", serde(with = "crate::point_serde"))]
    #[cfg_attr(feature = "schema", schemars(with = "[f64; 2]"))]
    pub center: Vec2,
    /// Half-widths h of the window.
    #[cfg_attr(feature = "serde", serde(with = "crate::point_serde"))]
    #[cfg_attr(feature = "schema", schemars(with = "[f64; 2]"))]
    pub half_width: Vec2,
    /// The reading of s.
    #[cfg_attr(feature = "serde", serde(alias = "window"))]
    pub shape: Shape,
    /// Where it enters.
    pub enters: Entry,
    /// s1 for [`Shape::Expression`].
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub s1: Option<Expr>,
    /// s2 for [`Shape::Expression`].
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub s2: Option<Expr>,
}

impl Default for Perturbation {
    fn default() -> Self {
        Self {
            epsilon: 0.0,
            center: Vec2::new(0.6, 0.0),
            half_width: Vec2::new(0.15, 0.05),
            shape: Shape::PerAxis,
            enters: Entry::Velocity,
            s1: None,
            s2: None,
        }
    }
}

impl Perturbation {
    /// epsilon >= 0, a finite centre, half-widths >= 0, and s1 and s2 given exactly when the
    /// shape is an expression, neither of them a constant that is not finite (`1/0`).
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("epsilon", self.epsilon)?;
        finite("center", self.center.as_slice())?;
        for h in self.half_width.iter() {
            if !(h.is_finite() && *h >= 0.0) {
                return Err(ParamError::new(
                    "half_width",
                    format!("must be >= 0 (got {:?})", self.half_width.as_slice()),
                ));
            }
        }
        let expression = self.shape == Shape::Expression;
        for (name, e) in [("s1", &self.s1), ("s2", &self.s2)] {
            match (expression, e) {
                (true, None) => {
                    return Err(ParamError::new(
                        name,
                        "is required with shape = \"expression\" (use \"0\" for none)",
                    ))
                }
                (false, Some(_)) => {
                    return Err(ParamError::new(
                        name,
                        "is used only with shape = \"expression\"",
                    ))
                }
                _ => {}
            }
            if let Some(v) = e
                .as_ref()
                .and_then(Expr::constant)
                .filter(|v| !v.is_finite())
            {
                let m = format!("is the constant {v}: the perturbation must be finite");
                return Err(ParamError::new(name, m));
            }
        }
        Ok(())
    }

    /// s1 and s2 finite at the point `x` at time t (an expression that is not, such as
    /// `ln(x1)` at x1 < 0, would end the run at once); `at` names the point in the error.
    pub fn validate_at(&self, t: f64, x: &Vec2, at: &str) -> Result<(), ParamError> {
        for (name, e) in [("s1", &self.s1), ("s2", &self.s2)] {
            let Some(e) = e else { continue };
            let v = e.eval(x[0], x[1], t);
            if !v.is_finite() {
                let m = format!(
                    "is {v} at {at} [{}, {}], t = {t}: the perturbation must be finite there",
                    x[0], x[1]
                );
                return Err(ParamError::new(name, m));
            }
        }
        Ok(())
    }

    /// s(x, t) (docs/model.md §5, (5.1) to (5.4)).
    #[inline]
    pub fn s(&self, t: f64, x: &Vec2) -> Vec2 {
        let dx = x - self.center;
        let in0 = dx[0].abs() <= self.half_width[0];
        let in1 = dx[1].abs() <= self.half_width[1];
        let pick = |inside: bool, v: f64| if inside { v } else { 0.0 };
        match self.shape {
            Shape::PerAxis => Vec2::new(pick(in0, dx[0]), pick(in1, dx[1])),
            Shape::Box => {
                if in0 && in1 {
                    dx
                } else {
                    Vec2::zeros()
                }
            }
            Shape::Line => Vec2::new(0.0, pick(in1, dx[1])),
            Shape::Expression => {
                let f = |e: &Option<Expr>| e.as_ref().map_or(0.0, |e| e.eval(x[0], x[1], t));
                Vec2::new(f(&self.s1), f(&self.s2))
            }
        }
    }

    /// e(x, t) = epsilon s(x, t): for a window shape, `Window::e` (the kernels' own).
    #[inline(always)]
    pub fn e(&self, t: f64, x: &Vec2) -> Vec2 {
        match Window::<f64>::lanes(|_| self) {
            Some(w) => {
                let [e0, e1] = w.e([x[0], x[1]]);
                Vec2::new(e0, e1)
            }
            None if self.epsilon == 0.0 => Vec2::zeros(),
            None => self.s(t, x) * self.epsilon,
        }
    }

    /// The part subtracted from the velocity.
    #[inline(always)]
    pub fn velocity(&self, t: f64, x: &Vec2) -> Vec2 {
        match self.enters {
            Entry::Velocity => self.e(t, x),
            _ => Vec2::zeros(),
        }
    }

    /// The point at which J is measured.
    #[inline(always)]
    pub fn measured_at(&self, t: f64, x: &Vec2) -> Vec2 {
        match self.enters {
            Entry::Measurement => x + self.e(t, x),
            Entry::MeasurementMinus => x - self.e(t, x),
            Entry::Velocity | Entry::Output => *x,
        }
    }

    /// What is added to the measured output y.
    #[inline(always)]
    pub fn output(&self, t: f64, x: &Vec2) -> f64 {
        match self.enters {
            Entry::Output => self.e(t, x).sum(),
            _ => 0.0,
        }
    }
}

/// The window of (5.1)-(5.3) on the lanes of `R` as four half-widths, so that e = epsilon s(x)
/// is four compares on every lane: e1 = epsilon dx1 where |dx1| <= w1 and |dx2| <= w2_for_1,
/// e2 = epsilon dx2 where |dx2| <= w2 and |dx1| <= w1_for_2, +0.0 elsewhere (epsilon 0 s where
/// s is 0, as epsilon > 0). Per axis: (h1, inf, h2, inf); box: (h1, h2, h2, h1); line:
/// (-1, -, h2, inf). With epsilon = 0 every half-width is -1: no lane is inside.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Window<R> {
    center: [R; 2],
    epsilon: R,
    w1: R,
    w2_for_1: R,
    w2: R,
    w1_for_2: R,
}

impl<R: hybrid_core::Real> Window<R> {
    /// The window of lane i's perturbation `p(i)`, or None where one is an expression.
    #[inline(always)]
    pub(crate) fn lanes<'p>(p: impl Fn(usize) -> &'p Perturbation) -> Option<Self> {
        let mut w = [[0.0; hybrid_core::MAX_LANES]; 4];
        for i in 0..R::LANES {
            let p = p(i);
            let (h1, h2, inf) = (p.half_width[0], p.half_width[1], f64::INFINITY);
            let lane = match p.shape {
                Shape::Expression => return None,
                _ if p.epsilon == 0.0 => [-1.0; 4],
                Shape::PerAxis => [h1, inf, h2, inf],
                Shape::Box => [h1, h2, h2, h1],
                Shape::Line => [-1.0, inf, h2, inf],
            };
            for (col, v) in w.iter_mut().zip(lane) {
                col[i] = v;
            }
        }
        let col = |k: usize| R::from_fn(|i| w[k][i]);
        Some(Self {
            center: [
                R::from_fn(|i| p(i).center[0]),
                R::from_fn(|i| p(i).center[1]),
            ],
            epsilon: R::from_fn(|i| p(i).epsilon),
            w1: col(0),
            w2_for_1: col(1),
            w2: col(2),
            w1_for_2: col(3),
        })
    }

    /// e(x) on every lane at the position (x1, x2).
    #[inline(always)]
    pub(crate) fn e(&self, x: [R; 2]) -> [R; 2] {
        let (dx0, dx1) = (x[0] - self.center[0], x[1] - self.center[1]);
        let (a0, a1) = (dx0.abs(), dx1.abs());
        let m0 = a0.le(self.w1) & a1.le(self.w2_for_1);
        let m1 = a1.le(self.w2) & a0.le(self.w1_for_2);
        [
            R::masked(m0, dx0 * self.epsilon),
            R::masked(m1, dx1 * self.epsilon),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with(shape: Shape, enters: Entry, epsilon: f64) -> Perturbation {
        Perturbation {
            epsilon,
            shape,
            enters,
            ..Default::default()
        }
    }

    #[test]
    fn per_axis_window_is_an_absolute_value_per_component() {
        let p = with(Shape::PerAxis, Entry::Velocity, 0.5);
        // Both inside.
        let s = p.s(0.0, &Vec2::new(0.7, 0.02));
        assert!((s[0] - 0.1).abs() < 1e-15 && (s[1] - 0.02).abs() < 1e-15);
        // x1 inside, x2 outside: only the first component.
        let s = p.s(0.0, &Vec2::new(0.5, 0.3));
        assert!((s[0] + 0.1).abs() < 1e-15 && s[1] == 0.0);
        // Far away on both: nothing (the printed "or" would make this x - 0.6).
        assert_eq!(p.s(0.0, &Vec2::new(2.0, 1.0)), Vec2::zeros());
        assert!((p.e(0.0, &Vec2::new(0.7, 0.02))[0] - 0.05).abs() < 1e-15);
    }

    #[test]
    fn box_window_needs_both_coordinates_inside() {
        let p = with(Shape::Box, Entry::Velocity, 1.0);
        assert_eq!(p.s(0.0, &Vec2::new(0.5, 0.3)), Vec2::zeros());
        let s = p.s(0.0, &Vec2::new(0.5, 0.01));
        assert!((s[0] + 0.1).abs() < 1e-15 && (s[1] - 0.01).abs() < 1e-15);
    }

    #[test]
    fn line_shape_acts_on_x2_only_and_everywhere_along_the_line() {
        let p = with(Shape::Line, Entry::Velocity, 1.0);
        assert_eq!(p.s(0.0, &Vec2::new(-5.0, 0.03)), Vec2::new(0.0, 0.03));
        assert_eq!(p.s(0.0, &Vec2::new(0.6, 0.06)), Vec2::zeros());
    }

    #[test]
    fn expression_shape_matches_the_named_line_shape() {
        let line = with(Shape::Line, Entry::Velocity, 0.4);
        let expr = Perturbation {
            shape: Shape::Expression,
            s1: Some(Expr::parse("0").unwrap()),
            s2: Some(Expr::parse("x2 * (abs(x2) <= 0.05)").unwrap()),
            ..line.clone()
        };
        expr.validate().unwrap();
        for (x1, x2) in [(-0.5, 0.0), (0.3, 0.049), (1.0, -0.02), (2.0, 0.051)] {
            let x = Vec2::new(x1, x2);
            assert_eq!(line.e(3.0, &x), expr.e(3.0, &x), "at {x:?}");
        }
        // Time enters through t.
        let moving = Perturbation {
            s1: Some(Expr::parse("t").unwrap()),
            ..expr
        };
        assert_eq!(moving.s(2.5, &Vec2::zeros())[0], 2.5);
    }

    #[test]
    fn expressions_are_required_exactly_with_the_expression_shape() {
        let missing = with(Shape::Expression, Entry::Velocity, 1.0);
        assert_eq!(missing.validate().unwrap_err().field, "s1");
        let stray = Perturbation {
            s2: Some(Expr::parse("1").unwrap()),
            ..Default::default()
        };
        assert_eq!(stray.validate().unwrap_err().field, "s2");
    }

    #[test]
    fn entry_point_selects_velocity_measurement_or_output() {
        let x = Vec2::new(0.7, 0.0);
        let v = with(Shape::PerAxis, Entry::Velocity, 1.0);
        assert!((v.velocity(0.0, &x)[0] - 0.1).abs() < 1e-15);
        assert_eq!((v.measured_at(0.0, &x), v.output(0.0, &x)), (x, 0.0));
        let m = with(Shape::PerAxis, Entry::Measurement, 1.0);
        assert_eq!(m.velocity(0.0, &x), Vec2::zeros());
        assert!((m.measured_at(0.0, &x)[0] - 0.8).abs() < 1e-15);
        let minus = with(Shape::PerAxis, Entry::MeasurementMinus, 1.0);
        assert!((minus.measured_at(0.0, &x)[0] - 0.6).abs() < 1e-15);
        let out = with(Shape::PerAxis, Entry::Output, 2.0);
        assert_eq!(
            (out.velocity(0.0, &x), out.measured_at(0.0, &x)),
            (Vec2::zeros(), x)
        );
        assert!((out.output(0.0, &x) - 0.2).abs() < 1e-15);
    }
}

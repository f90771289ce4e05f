//! The obstacles (docs/model.md §2, §2.1); the signal is in [`crate::signal`].

use crate::geometry::Vec2;
use crate::Motion;
use hybrid_core::param::{finite, positive, ParamError};

/// The default obstacle radius b = 0.1 of Table A.1.
pub const DEFAULT_RADIUS: f64 = 0.1;

#[cfg(feature = "serde")]
fn default_radius() -> f64 {
    DEFAULT_RADIUS
}

/// Largest size (m) of a coordinate of an obstacle's centre at any time of a run. A double
/// resolves 1.2e-7 m at 1e9 m, so clearances to discs of centimetres keep their precision, and
/// squared distances stay far from overflow.
pub const MAX_POSITION: f64 = 1e9;

/// Every coordinate of `p` (in the plane or in space) finite and at most [`MAX_POSITION`] in
/// size.
pub(crate) fn within_plane<const D: usize>(p: &nalgebra::SVector<f64, D>) -> bool {
    p.iter().all(|c| c.abs() <= MAX_POSITION)
}

/// `p`, the value of `field` (in the plane or in space), is finite and within [`MAX_POSITION`]
/// of the origin in each coordinate.
pub(crate) fn in_plane<const D: usize>(
    field: &str,
    p: &nalgebra::SVector<f64, D>,
) -> Result<(), ParamError> {
    finite(field, p.as_slice())?;
    if within_plane(p) {
        return Ok(());
    }
    let m = format!(
        "{:?} lies more than {MAX_POSITION:e} m from the origin along an axis: at most that, so \
         that distances to the obstacle keep their precision",
        p.as_slice()
    );
    Err(ParamError::new(field, m))
}

/// A disc the vehicle must not enter: centre r_i(t) and radius b_i (docs/model.md §2). The
/// centre moves by `motion` ([`Motion::Static`] by default, the thesis) from `center`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "ObstacleTable", into = "ObstacleTable")
)]
pub struct Obstacle {
    /// Centre: r_i(0), except for a linear motion, which passes it at its time `at`.
    pub center: Vec2,
    /// Radius b_i > 0.
    pub radius: f64,
    /// How the centre moves (docs/model.md §2.1).
    pub motion: Motion,
}

/// An `[[obstacles]]` entry of a scenario file, as written.
#[cfg(feature = "serde")]
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ObstacleTable {
    /// Centre at t = 0; not given with an orbit or a path, which place the obstacle themselves.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "crate::point_serde::option"
    )]
    #[cfg_attr(feature = "schema", schemars(with = "Option<[f64; 2]>"))]
    pub center: Option<Vec2>,
    /// Radius (default 0.1).
    #[serde(default = "default_radius")]
    pub radius: f64,
    /// How the obstacle moves (default: it does not).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<crate::motion::MotionTable>,
}

#[cfg(feature = "serde")]
impl TryFrom<ObstacleTable> for Obstacle {
    type Error = String;
    fn try_from(t: ObstacleTable) -> Result<Self, String> {
        let motion = t.motion.map_or(Motion::Static, Motion::from);
        let center =
            match (t.center, motion.start()) {
                (Some(c), None) => c,
                (None, Some(c)) => c,
                (None, None) => return Err("missing field `center`".into()),
                (Some(_), Some(_)) => return Err(
                    "an obstacle with an orbit or a path takes no `center`: its motion places it"
                        .into(),
                ),
            };
        Ok(Obstacle {
            center,
            radius: t.radius,
            motion,
        })
    }
}

#[cfg(feature = "serde")]
impl From<Obstacle> for ObstacleTable {
    fn from(o: Obstacle) -> Self {
        ObstacleTable {
            center: o.motion.start().is_none().then_some(o.center),
            radius: o.radius,
            motion: (o.motion != Motion::Static).then(|| (&o.motion).into()),
        }
    }
}

impl Obstacle {
    /// A disc that does not move.
    pub fn fixed(center: Vec2, radius: f64) -> Self {
        Self {
            center,
            radius,
            motion: Motion::Static,
        }
    }

    /// A centre in the plane of [`MAX_POSITION`], a radius > 0 and a valid motion, each error
    /// naming its own field. An orbit or a path places the centre itself: its `center` is not
    /// the user's, and a bad value is the motion's error (`motion.rate`).
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.motion.start().is_none() {
            in_plane("center", &self.center)?;
        }
        positive("radius", self.radius)?;
        self.motion.validate().map_err(|e| e.within("motion"))
    }

    /// The centre finite and in the plane of [`MAX_POSITION`] at every time of a run from 0
    /// to `t_final`, for a valid obstacle ([`Motion::validate_until`]).
    pub fn validate_until(&self, t_final: f64) -> Result<(), ParamError> {
        self.motion
            .validate_until(self.center, t_final)
            .map_err(|e| e.within("motion"))
    }

    /// The smallest clearance between two steps of a run (docs/model.md §7): the vehicle
    /// moving straight from `p0` at `t0` to `p1` at `t1` and the centre along its motion, as
    /// the closest approach of their relative path to the centre. A linear motion makes that
    /// path a segment; an orbit's or a path's course is taken as chords, each at most a
    /// quarter of the radius long (at most [`MAX_CHORDS`] a step).
    pub fn swept_clearance(&self, t0: f64, p0: &Vec2, t1: f64, p1: &Vec2) -> f64 {
        let straight = matches!(self.motion, Motion::Static | Motion::Linear { .. });
        let chords = chords(straight, self.motion.speed(), t1 - t0, self.radius);
        let center = |t: f64| self.position(t);
        swept_clearance(self.radius, chords, center, (t0, p0), (t1, p1))
    }

    /// Whether the obstacle moves.
    pub fn moves(&self) -> bool {
        self.motion.moves()
    }

    /// The centre r_i(t) (docs/model.md §2.1).
    #[inline(always)]
    pub fn position(&self, t: f64) -> Vec2 {
        match self.motion {
            Motion::Static => self.center,
            _ => self.moving_position(t),
        }
    }

    /// r_i(t) of a moving obstacle, out of line: inlined, the orbit's and the path's code would
    /// cost every caller registers and spills even where all obstacles stand still.
    #[cold]
    #[inline(never)]
    fn moving_position(&self, t: f64) -> Vec2 {
        self.motion.position(self.center, t)
    }

    /// Signed distance at time t from `x` to the obstacle's surface (negative inside).
    #[inline]
    pub fn clearance(&self, t: f64, x: &Vec2) -> f64 {
        (x - self.position(t)).norm() - self.radius
    }
}

/// What the sensing logic of docs/model.md §3 asks of an obstacle, in the plane or in space
/// (§10): its radius and, at time t, its centre's squared distance and its surface's signed
/// distance from a point. The logic is written once over this trait, for discs and spheres.
pub trait Body {
    /// A point of the space the obstacle is in.
    type Point;
    /// The radius b_i.
    fn radius(&self) -> f64;
    /// |x - r_i(t)|^2.
    fn distance_sq(&self, t: f64, x: &Self::Point) -> f64;
    /// |x - r_i(t)| - b_i (negative inside).
    fn clearance(&self, t: f64, x: &Self::Point) -> f64;
}

impl Body for Obstacle {
    type Point = Vec2;

    #[inline(always)]
    fn radius(&self) -> f64 {
        self.radius
    }

    #[inline(always)]
    fn distance_sq(&self, t: f64, x: &Vec2) -> f64 {
        (x - self.position(t)).norm_squared()
    }

    #[inline(always)]
    fn clearance(&self, t: f64, x: &Vec2) -> f64 {
        Obstacle::clearance(self, t, x)
    }
}

/// Most chords of an orbit's or a path's course in one step of [`Obstacle::swept_clearance`].
pub const MAX_CHORDS: usize = 256;

/// How many chords a swept check takes of a centre's course at `speed` over a step `dt`
/// (docs/model.md §7): one for a straight course, else each at most a quarter of the radius
/// long, at most [`MAX_CHORDS`].
pub(crate) fn chords(straight: bool, speed: f64, dt: f64, radius: f64) -> usize {
    match straight {
        true => 1,
        // as usize saturates, and takes NaN to 0.
        false => ((4.0 * speed * dt / radius).ceil() as usize).clamp(1, MAX_CHORDS),
    }
}

/// The smallest clearance between two steps of a run, in the plane or in space (docs/model.md
/// §7, §10.9): the vehicle moving straight from `p0` at `t0` to `p1` at `t1` and the centre
/// along `center`, as the closest approach of their relative path to the centre, taken as
/// `chords` segments of equal time.
pub(crate) fn swept_clearance<const D: usize>(
    radius: f64,
    chords: usize,
    center: impl Fn(f64) -> nalgebra::SVector<f64, D>,
    (t0, p0): (f64, &nalgebra::SVector<f64, D>),
    (t1, p1): (f64, &nalgebra::SVector<f64, D>),
) -> f64 {
    let dt = t1 - t0;
    let relative = |k: usize| {
        if k == chords {
            return p1 - center(t1);
        }
        let f = k as f64 / chords as f64;
        p0 + (p1 - p0) * f - center(t0 + dt * f)
    };
    let mut a = p0 - center(t0);
    let mut nearest = f64::INFINITY;
    for k in 1..=chords {
        let b = relative(k);
        nearest = nearest.min(distance_to_segment(&a, &b));
        a = b;
    }
    nearest - radius
}

/// The distance from the origin to the segment from `a` to `b`, in the plane or in space.
pub(crate) fn distance_to_segment<const D: usize>(
    a: &nalgebra::SVector<f64, D>,
    b: &nalgebra::SVector<f64, D>,
) -> f64 {
    let u = b - a;
    let uu = u.norm_squared();
    let s = if uu > 0.0 {
        (-a.dot(&u) / uu).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + u * s).norm()
}

/// The schema of an obstacle is the schema of the entry as written.
#[cfg(feature = "schema")]
impl schemars::JsonSchema for Obstacle {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Obstacle".into()
    }

    /// The entry as written, with `center` required unless the motion is an orbit or a path,
    /// and refused with those.
    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let mut s = ObstacleTable::json_schema(generator);
        let kinds = |k: &[&str]| {
            serde_json::json!({ "required": ["motion"], "properties": { "motion": {
                "required": ["kind"], "properties": { "kind": { "enum": k } } } } })
        };
        s.insert(
            "oneOf".into(),
            serde_json::json!([
                { "required": ["center"], "not": kinds(&["orbit", "path"]) },
                { "not": { "required": ["center"] }, "allOf": [kinds(&["orbit", "path"])] }
            ]),
        );
        s
    }
}

//! The unicycle in space with the hybrid ESC law (docs/model.md §10.7, (10.8)-(10.10)): constant
//! forward speed, the yaw and pitch rates steered by extremum seeking, in the manner of the first
//! scheme of Cochran, Siranosian, Ghods and Krstic (IEEE T-RO 2009).

use super::controller::measured;
use super::kernel::UnicycleFlow3;
use super::{Setting3, SpaceController, SpaceLaw, Vec3};
use crate::columns::{Columns, LawKernel};
use crate::elementary::sin_cos;
use crate::geometry::State;
use crate::{Dither, Logic};
use hybrid_core::param::{finite, non_negative, positive, ParamError};
use hybrid_core::{Integrator, LaneFlow, Real};

/// Gains of the unicycle in space (docs/model.md §10.7). The defaults make the vehicle reach the
/// two spheres' source of §10.6 within about 100 s and stay within 0.05 m of it.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Unicycle3Params {
    /// Forward speed v > 0 (m/s), constant. Default 0.05.
    pub speed: f64,
    /// Yaw dither frequency w > 0 (rad/s); the pitch dither's is 2 w / 3. Default 2000.
    pub omega: f64,
    /// Yaw dither amplitude a > 0 (rad): the heading swings by a sin wt. Default 1.
    pub a: f64,
    /// Gradient gain c_g > 0 (rad/s per unit of J) of the yaw rate; the pitch rate's is scaled
    /// from it (10.9). Default 3e6.
    pub c_g: f64,
    /// Washout rate h > 0 (1/s) of the measurement. Default 500.
    pub h: f64,
    /// Pitch dither amplitude a_p >= 0 (rad). 0 leaves the pitch channel off: the pitch stays
    /// where it starts. Default 1.
    pub a_pitch: f64,
}

impl Default for Unicycle3Params {
    fn default() -> Self {
        Self {
            speed: 0.05,
            omega: 2000.0,
            a: 1.0,
            c_g: 3e6,
            h: 500.0,
            a_pitch: 1.0,
        }
    }
}

impl Unicycle3Params {
    /// Every gain finite and > 0, a_pitch finite and >= 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("speed", self.speed)?;
        positive("omega", self.omega)?;
        positive("a", self.a)?;
        positive("c_g", self.c_g)?;
        positive("h", self.h)?;
        non_negative("a_pitch", self.a_pitch)
    }
}

/// The pitch dither's frequency w_p = 2 w / 3 (10.9), the point mass's vertical one (§10.3) and
/// for the same reasons.
#[inline(always)]
fn pitch_omega(omega: f64) -> f64 {
    omega * (2.0 / 3.0)
}

/// One steering channel of (10.9): the rate (a w + c xi) cos wt of an angle, whose dither is
/// a sin wt and whose demodulated term c xi cos wt turns the angle down the gradient.
#[derive(Debug, Clone)]
pub(super) struct Steering {
    pub(super) dither: Dither,
    pub(super) gains: SteeringLanes<f64>,
}

impl Steering {
    /// The channel of amplitude `a` and gain `c` at the frequency of `dither`.
    fn new(dither: Dither, a: f64, c: f64) -> Self {
        let aw = a * dither.omega();
        Self {
            dither,
            gains: SteeringLanes { aw, c },
        }
    }

    /// The angle's rate at t with the washed-out measurement xi = J_q - nu.
    #[inline(always)]
    fn rate(&self, t: f64, xi: f64) -> f64 {
        let (_, c) = self.dither.sin_cos(t);
        self.gains.rate(c, xi)
    }
}

/// The gains a w and c of a steering channel (10.9) on the lanes of `R`: one f64 for the scalar
/// flow map, as many as the kernel's lanes.
#[derive(Debug, Clone, Copy)]
pub(super) struct SteeringLanes<R> {
    /// a w.
    aw: R,
    /// c.
    c: R,
}

impl<R: Real> SteeringLanes<R> {
    /// Lane i's gains from its channel `s(i)`.
    #[inline(always)]
    pub(super) fn of<'s>(s: impl Fn(usize) -> &'s Steering) -> Self {
        Self {
            aw: R::from_fn(|i| s(i).gains.aw),
            c: R::from_fn(|i| s(i).gains.c),
        }
    }

    /// The rate (a w + c xi) cos wt with the dither's cosine `c` at t.
    #[inline(always)]
    pub(super) fn rate(&self, c: R, xi: R) -> R {
        (self.aw + self.c * xi) * c
    }
}

/// The unicycle hybrid ESC law in space (docs/model.md §10.7). Continuous state
/// (x1, x2, x3, psi, theta, nu): the position, the heading (yaw) psi, the pitch theta and the
/// washout filter nu of the measurement.
///
/// - dx/dt     = v (cos theta cos psi, cos theta sin psi, sin theta) - e(x)
/// - dpsi/dt   = (a w + c_g xi) cos wt,             xi = J_q(x) - nu
/// - dtheta/dt = (a_p w_p + c_p xi) cos w_p t,      w_p = 2 w / 3, c_p = c_g (a / a_p) (w_p / w)
/// - dnu/dt    = h xi
#[derive(Debug, Clone)]
pub struct Unicycle3Esc {
    params: Unicycle3Params,
    /// (psi(0), theta(0)).
    pub(super) attitude: (f64, f64),
    pub(super) yaw: Steering,
    /// None where a_p = 0.
    pub(super) pitch: Option<Steering>,
}

impl Unicycle3Esc {
    /// The law with gains `params`, starting at the heading `heading` and the pitch `pitch`
    /// (rad), its dithers tabulated for `integrator` ([`Dither::for_integrator`]).
    pub fn new(
        params: Unicycle3Params,
        heading: f64,
        pitch: f64,
        integrator: &Integrator,
    ) -> Result<Self, ParamError> {
        params.validate()?;
        finite("heading", &[heading])?;
        finite("pitch", &[pitch])?;
        let p = &params;
        let yaw = Steering::new(Dither::for_integrator(p.omega, integrator), p.a, p.c_g);
        let pitch_channel = (p.a_pitch > 0.0).then(|| {
            let w_p = pitch_omega(p.omega);
            let c_p = p.c_g * (p.a / p.a_pitch) * (w_p / p.omega);
            Steering::new(Dither::for_integrator(w_p, integrator), p.a_pitch, c_p)
        });
        Ok(Self {
            params,
            attitude: (heading, pitch),
            yaw,
            pitch: pitch_channel,
        })
    }

    /// The gains.
    pub fn params(&self) -> &Unicycle3Params {
        &self.params
    }
}

impl SpaceLaw<6> for Unicycle3Esc {
    /// x(0) = x0, (psi, theta)(0) as given, nu(0) = J(x0).
    fn initial_state(&self, start: &Vec3, setting: &Setting3) -> State<6> {
        let (psi, theta) = self.attitude;
        let j0 = setting.signal.value(start);
        State::<6>::from([start[0], start[1], start[2], psi, theta, j0])
    }

    /// (10.8)-(10.10). With the pitch channel off and theta = 0, cos theta = 1 and
    /// sin theta = 0 exactly: x3 stays where it starts.
    #[inline]
    fn flow_map(&self, t: f64, x: &State<6>, d: &Logic, setting: &Setting3) -> State<6> {
        let (jq, e) = measured(setting, t, x, d);
        let xi = jq - x[5];
        let (sy, cy) = sin_cos(x[3]);
        let (sp, cp) = sin_cos(x[4]);
        let v = self.params.speed;
        let pitch = match &self.pitch {
            Some(p) => p.rate(t, xi),
            None => 0.0,
        };
        State::<6>::from([
            v * cp * cy - e[0],
            v * cp * sy - e[1],
            v * sp - e[2],
            self.yaw.rate(t, xi),
            pitch,
            self.params.h * xi,
        ])
    }

    fn state_names(&self) -> [&'static str; 6] {
        ["x", "y", "z", "heading", "pitch", "nu"]
    }

    /// (psi, theta).
    fn attitude(&self, x: &State<6>) -> (f64, f64) {
        (x[3], x[4])
    }
}

/// The kernel (docs/model.md §1.4): the columns of [`UnicycleFlow3`] where every lane's pitch
/// channel is on or every lane's off, the lanes one by one otherwise.
impl LaneFlow<6> for SpaceController<Unicycle3Esc> {
    type Kernel<'a, R: Real> =
        LawKernel<'a, Columns<R, UnicycleFlow3<'a, R>, 6, 4>, 6, SpaceController<Unicycle3Esc>>;

    #[inline]
    fn kernel<'a, R: Real>(sys: &[&'a Self], d: &[&'a Logic]) -> Self::Kernel<'a, R> {
        LawKernel::new(UnicycleFlow3::gather(sys, d).map(Columns::new), sys, d)
    }
}

//! The flow kernels in space (docs/model.md §1.4, §10.3, §10.7): RK4 steps of
//! [`super::PointMass3Esc`] and of [`Unicycle3Esc`] on the lanes of a [`Real`], one f64 for a
//! single run or four for runs in lockstep. What both measure, J_q and the tube's velocity, is
//! [`Sensing3`]'s; the point mass's horizontal rates are the plane's [`Gains`]', the stages
//! [`crate::columns::Columns`]'; each lane computes what `hybrid_core::rk4_step` of its
//! [`SpaceController`] computes, to the last bit.

use super::point_mass::Vertical;
use super::unicycle::{SteeringLanes, Unicycle3Esc};
use super::{Field3, Setting3, SpaceController, Vec3};
use crate::columns::{ColumnFlow, Flags, Memos, Variant};
use crate::point_mass::Gains;
use crate::{Dither, Logic};
use hybrid_core::{Real, MAX_LANES};

/// What the lanes measure (10.2), (10.7): the source as lanes of `R`, and per lane its setting
/// and logic state, for a stored sphere's barrier, another field or the tube, in scalar code.
pub(crate) struct Sensing3<'a, R: Real> {
    target: [R; 3],
    /// Each lane's setting and logic state.
    lanes: [(&'a Setting3, &'a Logic); MAX_LANES],
    /// What the lanes have (never `held`: no law in space samples).
    pub(super) flags: Flags,
}

impl<'a, R: Real> Sensing3<'a, R> {
    /// The sensing of the controllers `c` with logic states `d`.
    fn gather<L>(c: &[&'a SpaceController<L>], d: &[&'a Logic]) -> Self {
        let lanes: [(&Setting3, &Logic); MAX_LANES] =
            std::array::from_fn(|i| (&lane3(c, i).setting, d[i.min(d.len() - 1)]));
        let setting = |i: usize| lanes[i].0;
        let flags = Flags {
            held: false,
            stored: (0..R::LANES).any(|i| lanes[i].1.stored.is_some()),
            perturbed: (0..R::LANES).any(|i| setting(i).perturbation.epsilon > 0.0),
            field: (0..R::LANES).any(|i| setting(i).signal.field != Field3::Quadratic),
        };
        let target = |k: usize| R::from_fn(|i| setting(i).signal.target[k]);
        Self {
            target: [target(0), target(1), target(2)],
            lanes,
            flags,
        }
    }

    /// J_q of every lane at its time `t` and position `p` (10.2): the quadratic as lanes, plus
    /// each lane's stored sphere's barrier, the sphere where it is at the lane's t (§10.9), where
    /// `V::STORED` (J + 0 is J on the others: J is never -0); each lane's own field where
    /// `V::FIELD`.
    #[inline(always)]
    pub(super) fn localization<V: Variant>(&self, t: R, p: [R; 3]) -> R {
        if V::FIELD {
            return self.by_lane(t, p, |s, d, t, x| s.localization(t, x, d.q, d));
        }
        let (u, v, w) = (
            p[0] - self.target[0],
            p[1] - self.target[1],
            p[2] - self.target[2],
        );
        let j = u * u + v * v + w * w;
        match V::STORED {
            true => j + self.by_lane(t, p, |s, d, t, x| s.barrier_term(t, x, d)),
            false => j,
        }
    }

    /// `f` of each lane's setting, logic state, time in `t` and position in `p`, in scalar code.
    #[inline(always)]
    fn by_lane(&self, t: R, p: [R; 3], f: impl Fn(&Setting3, &Logic, f64, &Vec3) -> f64) -> R {
        let mut v = [0.0; MAX_LANES];
        for (i, v) in v.iter_mut().enumerate().take(R::LANES) {
            let (s, d) = self.lanes[i];
            let x = Vec3::new(p[0].lane(i), p[1].lane(i), p[2].lane(i));
            *v = f(s, d, t.lane(i), &x);
        }
        R::from_fn(|i| v[i])
    }

    /// The tube's velocity e of every lane (10.7), 0 unless `V::PERTURBED`.
    #[inline(always)]
    pub(super) fn perturbation<V: Variant>(&self, p: [R; 3]) -> [R; 3] {
        if !V::PERTURBED {
            return [R::splat(0.0); 3];
        }
        let mut e = [[0.0; 3]; MAX_LANES];
        for (i, e) in e.iter_mut().enumerate().take(R::LANES) {
            let x = Vec3::new(p[0].lane(i), p[1].lane(i), p[2].lane(i));
            let v = self.lanes[i].0.perturbation.velocity(&x);
            *e = [v[0], v[1], v[2]];
        }
        std::array::from_fn(|k| R::from_fn(|i| e[i][k]))
    }
}

/// Two dithers' (sin, cos) at t, the second looked up at the first's grid index (both tables
/// have the grid of the RK4 stages), and that index.
#[inline(always)]
fn look_two(h: &Dither, z: &Dither, t: f64, guess: Option<i64>) -> ([f64; 4], Option<i64>) {
    let ((s, c), k) = match guess {
        Some(g) => h.sin_cos_near(t, g),
        None => h.sin_cos_indexed(t),
    };
    let ((sz, cz), _) = match k {
        Some(k) => z.sin_cos_near(t, k),
        None => z.sin_cos_indexed(t),
    };
    ([s, c, sz, cz], k)
}

/// Every lane's pair of dithers is lane 0's.
fn shared_pairs(dithers: &[(&Dither, &Dither); MAX_LANES], lanes: usize) -> bool {
    let same = |(h, z): (&Dither, &Dither)| h.same_as(dithers[0].0) && z.same_as(dithers[0].1);
    (1..lanes).all(|i| same(dithers[i]))
}

/// A law's rates in space on the lanes of `R` (docs/model.md §1.4): its gains as lanes, and its
/// flow map given what the lanes measure and their two dithers' (sin, cos) at the stage's time.
pub(crate) trait Rates3<R: Real> {
    /// The flow map of every lane at its time `t` and state `x`, compiled for the variant `V`.
    fn rates<V: Variant>(&self, sensing: &Sensing3<'_, R>, t: R, x: &[R; 6], v: [R; 4]) -> [R; 6];
}

/// A law's columns in space: its gains `G` ([`Rates3`]), what the lanes measure, and each lane's
/// two dithers, the second looked up at the first's grid index.
pub struct SpaceFlow<'a, R: Real, G> {
    gains: G,
    sensing: Sensing3<'a, R>,
    dithers: [(&'a Dither, &'a Dither); MAX_LANES],
    /// Every lane's dithers are lane 0's.
    shared: bool,
}

impl<'a, R: Real, G> SpaceFlow<'a, R, G> {
    /// The columns of the controllers `c` with logic states `d`, the gains `gains` and each
    /// lane's two dithers `dithers`.
    fn new<L>(
        gains: G,
        c: &[&'a SpaceController<L>],
        d: &[&'a Logic],
        dithers: [(&'a Dither, &'a Dither); MAX_LANES],
    ) -> Self {
        Self {
            gains,
            sensing: Sensing3::gather(c, d),
            shared: shared_pairs(&dithers, R::LANES),
            dithers,
        }
    }
}

impl<'a, R: Real, G: Rates3<R>> ColumnFlow<R, 6, 4> for SpaceFlow<'a, R, G> {
    #[inline(always)]
    fn shared(&self) -> bool {
        self.shared
    }

    /// The (sin, cos) of lane i's two dithers at t.
    #[inline(always)]
    fn look(&self, i: usize, t: f64, guess: Option<i64>) -> ([f64; 4], Option<i64>) {
        let (first, second) = self.dithers[i];
        look_two(first, second, t, guess)
    }

    #[inline(always)]
    fn flags(&self) -> Flags {
        self.sensing.flags
    }

    #[inline(always)]
    fn rates<V: Variant>(&self, t: R, x: &[R; 6], v: [R; 4], _memos: &mut Memos) -> [R; 6] {
        self.gains.rates::<V>(&self.sensing, t, x, v)
    }
}

/// The point mass's columns: its horizontal gains (the plane's) and its vertical channel's, its
/// dithers the horizontal and the vertical one.
pub type Flow3<'a, R> = SpaceFlow<'a, R, PointMassLanes<R>>;

/// The point mass's gains as lanes of `R`.
pub struct PointMassLanes<R> {
    plane: Gains<R>,
    vertical: Vertical<R>,
}

impl<'a, R: Real> Flow3<'a, R> {
    /// The lanes' flow, or None if a lane's vertical channel is off (a planar run, which the
    /// lanes take one by one).
    pub(super) fn gather(c: &[&'a SpaceController], d: &[&'a Logic]) -> Option<Self> {
        let law = |i: usize| &lane3(c, i).law;
        let mut dithers = [(&law(0).dither, &law(0).dither); MAX_LANES];
        for (i, pair) in dithers.iter_mut().enumerate() {
            let (z, _) = law(i).vertical.as_ref()?;
            *pair = (&law(i).dither, z);
        }
        let gains = PointMassLanes {
            plane: Gains::lanes(|i| &law(i).params().plane),
            vertical: Vertical::lanes(|i| law(i).params()),
        };
        Some(SpaceFlow::new(gains, c, d, dithers))
    }
}

impl<R: Real> Rates3<R> for PointMassLanes<R> {
    /// The flow map (10.4)-(10.5) of every lane with the dithers `[s, c, sz, cz]`.
    #[inline(always)]
    fn rates<V: Variant>(&self, s: &Sensing3<'_, R>, t: R, x: &[R; 6], v: [R; 4]) -> [R; 6] {
        let p = [x[0], x[1], x[2]];
        let (jq, e) = (s.localization::<V>(t, p), s.perturbation::<V>(p));
        let (sc, g, xi) = ((v[0], v[1]), &self.plane, [x[3], x[4]]);
        let [d1, d2, f1, f2] = g.rates(sc, xi, g.velocity(sc, xi), jq, [e[0], e[1]]);
        let [d3, f3] = self.vertical.rates((v[2], v[3]), x[5], jq);
        [d1, d2, d3 - e[2], f1, f2, f3]
    }
}

/// Lane i's controller among `c`; a lane past them is the last one (an empty slot of a batch
/// computes a copy, which is dropped).
#[inline]
fn lane3<'a, L>(c: &[&'a SpaceController<L>], i: usize) -> &'a SpaceController<L> {
    c[i.min(c.len() - 1)]
}

/// The unicycle's columns: its speed, washout rate and steering gains, its dithers the yaw's
/// and the pitch's (the yaw's twice where the pitch channel is off).
pub type UnicycleFlow3<'a, R> = SpaceFlow<'a, R, UnicycleLanes<R>>;

/// The unicycle's gains as lanes of `R`.
pub struct UnicycleLanes<R> {
    speed: R,
    h: R,
    yaw: SteeringLanes<R>,
    /// The pitch channel's gains, or where every lane's pitch channel is off, (sin, cos) of
    /// each lane's pitch, which then never changes.
    pitch: Result<SteeringLanes<R>, (R, R)>,
}

impl<'a, R: Real> UnicycleFlow3<'a, R> {
    /// The lanes' flow, or None if some lanes' pitch channel is on and others' off (which the
    /// lanes take one by one).
    pub(super) fn gather(c: &[&'a SpaceController<Unicycle3Esc>], d: &[&'a Logic]) -> Option<Self> {
        let law = |i: usize| &lane3(c, i).law;
        let pitched = law(0).pitch.is_some();
        if (1..R::LANES).any(|i| law(i).pitch.is_some() != pitched) {
            return None;
        }
        let dithers: [(&Dither, &Dither); MAX_LANES] = std::array::from_fn(|i| {
            let yaw = &law(i).yaw.dither;
            (yaw, law(i).pitch.as_ref().map_or(yaw, |p| &p.dither))
        });
        let params = |i: usize| law(i).params();
        let gains = UnicycleLanes {
            speed: R::from_fn(|i| params(i).speed),
            h: R::from_fn(|i| params(i).h),
            yaw: SteeringLanes::of(|i| &law(i).yaw),
            pitch: match pitched {
                true => Ok(SteeringLanes::of(|i| {
                    law(i).pitch.as_ref().unwrap_or(&law(i).yaw)
                })),
                false => Err(sin_cos_lanes(R::from_fn(|i| law(i).attitude.1))),
            },
        };
        Some(SpaceFlow::new(gains, c, d, dithers))
    }
}

/// (sin a, cos a) of every lane by [`crate::elementary::sin_cos`], the scalar law's own.
#[inline(always)]
fn sin_cos_lanes<R: Real>(a: R) -> (R, R) {
    let mut v = [(0.0, 0.0); MAX_LANES];
    for (i, v) in v.iter_mut().enumerate().take(R::LANES) {
        *v = crate::elementary::sin_cos(a.lane(i));
    }
    (R::from_fn(|i| v[i].0), R::from_fn(|i| v[i].1))
}

impl<R: Real> Rates3<R> for UnicycleLanes<R> {
    /// The flow map (10.8)-(10.10) of every lane with the dithers' cosines `v[1]`, `v[3]`, in
    /// the operations of [`Unicycle3Esc`]'s.
    #[inline(always)]
    fn rates<V: Variant>(&self, s: &Sensing3<'_, R>, t: R, x: &[R; 6], v: [R; 4]) -> [R; 6] {
        let p = [x[0], x[1], x[2]];
        let (jq, e) = (s.localization::<V>(t, p), s.perturbation::<V>(p));
        let xi = jq - x[5];
        let (sy, cy) = sin_cos_lanes(x[3]);
        // With the channel off the pitch stays theta(0), to the bit: its rate is 0.
        let ((sp, cp), pitch) = match &self.pitch {
            Ok(pitch) => (sin_cos_lanes(x[4]), pitch.rate(v[3], xi)),
            Err(fixed) => (*fixed, R::splat(0.0)),
        };
        let speed = self.speed;
        [
            speed * cp * cy - e[0],
            speed * cp * sy - e[1],
            speed * sp - e[2],
            self.yaw.rate(v[1], xi),
            pitch,
            self.h * xi,
        ]
    }
}

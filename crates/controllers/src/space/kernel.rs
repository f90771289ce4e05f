//! The point mass's flow kernel in space (docs/model.md §1.4, §10.3): RK4 steps of
//! [`PointMass3Esc`] on the lanes of a [`Real`], one f64 for a single run or four for runs in
//! lockstep. The horizontal rates are the plane's [`Gains`]', the stages
//! [`crate::columns::Columns`]'; each lane computes what `hybrid_core::rk4_step` of its
//! [`SpaceController`] computes, to the last bit.

use super::point_mass::Vertical;
use super::{Field3, SpaceController, Vec3};
use crate::columns::{ColumnFlow, Flags, Memos, Variant};
use crate::point_mass::Gains;
use crate::{Dither, Logic};
use hybrid_core::{Real, MAX_LANES};

/// What the flow map of every lane reads: the gains and the source as lanes of `R`, and per
/// lane what stays scalar (the dithers' tables, a stored sphere's barrier, the tube).
pub struct Flow3<'a, R: Real> {
    gains: Gains<R>,
    vertical: Vertical<R>,
    target: [R; 3],
    /// Each lane's controller and logic state.
    lanes: [(&'a SpaceController, &'a Logic); MAX_LANES],
    /// Each lane's horizontal and vertical dither.
    dithers: [(&'a Dither, &'a Dither); MAX_LANES],
    /// Every lane's dithers are lane 0's.
    shared: bool,
    flags: Flags,
}

impl<'a, R: Real> Flow3<'a, R> {
    /// The lanes' flow, or None if a lane's vertical channel is off (a planar run, which the
    /// lanes take one by one).
    pub(super) fn gather(c: &[&'a SpaceController], d: &[&'a Logic]) -> Option<Self> {
        let lane = |i: usize| (c[i.min(c.len() - 1)], d[i.min(d.len() - 1)]);
        let lanes: [(&SpaceController, &Logic); MAX_LANES] = std::array::from_fn(lane);
        let mut dithers = [(&lanes[0].0.law.dither, &lanes[0].0.law.dither); MAX_LANES];
        for (i, (c, _)) in lanes.iter().enumerate() {
            let (z, _) = c.law.vertical.as_ref()?;
            dithers[i] = (&c.law.dither, z);
        }
        let same = |(h, z): (&Dither, &Dither)| h.same_as(dithers[0].0) && z.same_as(dithers[0].1);
        let setting = |i: usize| &lanes[i].0.setting;
        let flags = Flags {
            held: false,
            stored: (0..R::LANES).any(|i| lanes[i].1.stored.is_some()),
            perturbed: (0..R::LANES).any(|i| setting(i).perturbation.epsilon > 0.0),
            field: (0..R::LANES).any(|i| setting(i).signal.field != Field3::Quadratic),
        };
        let target = |k: usize| R::from_fn(|i| setting(i).signal.target[k]);
        Some(Flow3 {
            gains: Gains::lanes(|i| &lanes[i].0.law.params().plane),
            vertical: Vertical::lanes(|i| lanes[i].0.law.params()),
            target: [target(0), target(1), target(2)],
            shared: (1..R::LANES).all(|i| same(dithers[i])),
            lanes,
            dithers,
            flags,
        })
    }

    /// J_q of every lane at its time `t` and position `p` (10.2): the quadratic as lanes, plus
    /// each lane's stored sphere's barrier, the sphere where it is at the lane's t (§10.9), where
    /// `V::STORED` (J + 0 is J on the others: J is never -0); each lane's own field where
    /// `V::FIELD`.
    #[inline(always)]
    fn localization<V: Variant>(&self, t: R, p: [R; 3]) -> R {
        if V::FIELD {
            return self.by_lane(t, p, |c, d, t, x| c.setting.localization(t, x, d.q, d));
        }
        let (u, v, w) = (
            p[0] - self.target[0],
            p[1] - self.target[1],
            p[2] - self.target[2],
        );
        let j = u * u + v * v + w * w;
        match V::STORED {
            true => j + self.by_lane(t, p, |c, d, t, x| c.setting.barrier_term(t, x, d)),
            false => j,
        }
    }

    /// `f` of each lane's controller, logic state, time in `t` and position in `p`, in scalar
    /// code.
    #[inline(always)]
    fn by_lane(
        &self,
        t: R,
        p: [R; 3],
        f: impl Fn(&SpaceController, &Logic, f64, &Vec3) -> f64,
    ) -> R {
        let mut v = [0.0; MAX_LANES];
        for (i, v) in v.iter_mut().enumerate().take(R::LANES) {
            let (c, d) = self.lanes[i];
            let x = Vec3::new(p[0].lane(i), p[1].lane(i), p[2].lane(i));
            *v = f(c, d, t.lane(i), &x);
        }
        R::from_fn(|i| v[i])
    }

    /// The tube's velocity e of every lane (10.7), 0 unless `V::PERTURBED`.
    #[inline(always)]
    fn perturbation<V: Variant>(&self, p: [R; 3]) -> [R; 3] {
        if !V::PERTURBED {
            return [R::splat(0.0); 3];
        }
        let mut e = [[0.0; 3]; MAX_LANES];
        for (i, e) in e.iter_mut().enumerate().take(R::LANES) {
            let x = Vec3::new(p[0].lane(i), p[1].lane(i), p[2].lane(i));
            let v = self.lanes[i].0.setting.perturbation.velocity(&x);
            *e = [v[0], v[1], v[2]];
        }
        std::array::from_fn(|k| R::from_fn(|i| e[i][k]))
    }
}

impl<'a, R: Real> ColumnFlow<R, 6, 4> for Flow3<'a, R> {
    #[inline(always)]
    fn shared(&self) -> bool {
        self.shared
    }

    /// (sin wt, cos wt, sin w_z t, cos w_z t) of lane i's dithers at t, the vertical one looked
    /// up at the horizontal one's grid index (both tables have the grid of the RK4 stages).
    #[inline(always)]
    fn look(&self, i: usize, t: f64, guess: Option<i64>) -> ([f64; 4], Option<i64>) {
        let (h, z) = self.dithers[i];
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

    #[inline(always)]
    fn flags(&self) -> Flags {
        self.flags
    }

    /// The flow map (10.4)-(10.5) of every lane with the dithers `[s, c, sz, cz]`.
    #[inline(always)]
    fn rates<V: Variant>(&self, t: R, x: &[R; 6], v: [R; 4], _memos: &mut Memos) -> [R; 6] {
        let p = [x[0], x[1], x[2]];
        let (jq, e) = (self.localization::<V>(t, p), self.perturbation::<V>(p));
        let (sc, g, xi) = ((v[0], v[1]), &self.gains, [x[3], x[4]]);
        let [d1, d2, f1, f2] = g.rates(sc, xi, g.velocity(sc, xi), jq, [e[0], e[1]]);
        let [d3, f3] = self.vertical.rates((v[2], v[3]), x[5], jq);
        [d1, d2, d3 - e[2], f1, f2, f3]
    }
}

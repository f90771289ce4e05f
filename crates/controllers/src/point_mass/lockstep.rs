//! The point mass's lockstep step (docs/model.md §1.4): K lanes of [`PointMassEsc`] stepped
//! together by RK4, the state's components as columns across the lanes so that (6.1)-(6.2), J
//! and the perturbation run in SIMD registers, bit for bit the scalar step; on x86_64 with AVX2
//! four lanes at once in registers ([`crate::lanes`]), with what stays the same from one step to
//! the next kept in a [`Cached`].

use super::PointMassEsc;
use crate::controller::LaneCache;
use crate::geometry::{State, Vec2};
#[cfg(target_arch = "x86_64")]
use crate::lanes::{rk4_step4, Avx2, EndDither, StageDither, L4};
#[cfg(target_arch = "x86_64")]
use crate::{
    barrier,
    barrier::{wedge_axis, wedge_distance_uv},
    DistanceKind, Localization, Motion, ObstacleId,
};
use crate::{Entry, HybridController, Logic, Shape, Signal};

/// [`PointMassEsc`]'s `FlowLaw::rk4_lanes` (see there).
#[inline(always)]
pub(super) fn rk4_lanes<const K: usize>(
    cache: &mut LaneCache,
    c: &[&HybridController<PointMassEsc>; K],
    t: &[f64; K],
    x: &[State<4>; K],
    d: &[&Logic; K],
    h: &[f64; K],
) -> [State<4>; K] {
    #[cfg(target_arch = "x86_64")]
    if let (4, Some(avx2)) = (K, Avx2::detect()) {
        let c4: [&HybridController<PointMassEsc>; 4] = std::array::from_fn(|i| c[i]);
        let (t4, x4, h4): (L4, [State<4>; 4], L4) = (
            std::array::from_fn(|i| t[i]),
            std::array::from_fn(|i| x[i]),
            std::array::from_fn(|i| h[i]),
        );
        let d4: [&Logic; 4] = std::array::from_fn(|i| d[i]);
        if let Some(out) = step_avx2(avx2, cache, &c4, &t4, &x4, &d4, &h4) {
            // K is 4 here: i % 4 is i.
            return std::array::from_fn(|i| out[i % 4]);
        }
    }
    let _ = cache;
    let Some(cols) = Columns::gather(c, d) else {
        return hybrid_core::lanes_step(c, t, x, d, h);
    };
    let half: [f64; K] = std::array::from_fn(|i| 0.5 * h[i]);
    let t_half: [f64; K] = std::array::from_fn(|i| t[i] + half[i]);
    let t_end: [f64; K] = std::array::from_fn(|i| t[i] + h[i]);
    let x0: Soa<K> = std::array::from_fn(|j| std::array::from_fn(|i| x[i][j]));
    // The dither at the three stage times (the second and third stages share theirs).
    let (sc1, sc2, sc4) = (
        cols.dither(c, t),
        cols.dither(c, &t_half),
        cols.dither(c, &t_end),
    );
    let k1 = cols.flow(c, d, t, &x0, &sc1);
    let k2 = cols.flow(c, d, &t_half, &axpy(&x0, &k1, &half), &sc2);
    let k3 = cols.flow(c, d, &t_half, &axpy(&x0, &k2, &half), &sc2);
    let k4 = cols.flow(c, d, &t_end, &axpy(&x0, &k3, h), &sc4);
    // x + (k1 + (k2 + k3) * 2 + k4) * (h / 6), as rk4_step.
    let mut out = [State::<4>::zeros(); K];
    for (i, o) in out.iter_mut().enumerate() {
        let w = h[i] / 6.0;
        for j in 0..4 {
            o[j] = x0[j][i] + (k1[j][i] + (k2[j][i] + k3[j][i]) * 2.0 + k4[j][i]) * w;
        }
    }
    out
}

/// The four components of the point mass's state (x1, x2, xi1, xi2), each a column across K
/// lanes.
type Soa<const K: usize> = [[f64; K]; 4];

/// x + k * w, component by component and lane by lane (nalgebra's `x + k * w`).
#[inline(always)]
fn axpy<const K: usize>(x: &Soa<K>, k: &Soa<K>, w: &[f64; K]) -> Soa<K> {
    std::array::from_fn(|j| std::array::from_fn(|i| x[j][i] + k[j][i] * w[i]))
}

/// The parameters of K point-mass lanes as columns: the law's gains as the scalar code combines
/// them, the quadratic signal's source and the perturbation's window as thresholds (below).
pub(crate) struct LaneParams<const K: usize> {
    /// a w, its negative, 2 / a, -wbar and k.
    pub aw: [f64; K],
    pub neg_aw: [f64; K],
    pub two_over_a: [f64; K],
    pub neg_wbar: [f64; K],
    pub k: [f64; K],
    pub target: [[f64; K]; 2],
    pub epsilon: [f64; K],
    pub center: [[f64; K]; 2],
    /// The window of (5.1)-(5.3) as four half-widths, so that the perturbation is four compares
    /// on every lane: s1 = dx1 where |dx1| <= w1 and |dx2| <= w2_for_1, s2 = dx2 where
    /// |dx2| <= w2 and |dx1| <= w1_for_2. Per axis: (h1, inf, h2, inf); box: (h1, h2, h2, h1);
    /// line: (-1, -, h2, inf). With epsilon = 0 every half-width is -1: no lane is inside.
    pub w1: [f64; K],
    pub w2_for_1: [f64; K],
    pub w2: [f64; K],
    pub w1_for_2: [f64; K],
}

/// K point-mass lanes for [`PointMassEsc`]'s lockstep step: their parameters, and what their
/// logic states and dithers say about the batch.
struct Columns<const K: usize> {
    p: LaneParams<K>,
    /// The lane has a stored obstacle, and its barrier; some lane has.
    stored: [bool; K],
    any_stored: bool,
    /// Some lane's dither is not lane 0's.
    other_dither: bool,
}

impl<const K: usize> Columns<K> {
    /// The columns, or None if a lane is outside what they cover.
    #[inline(always)]
    fn gather(c: &[&HybridController<PointMassEsc>; K], d: &[&Logic; K]) -> Option<Self> {
        let zero = [0.0; K];
        let mut cols = Columns {
            p: LaneParams {
                aw: zero,
                neg_aw: zero,
                two_over_a: zero,
                neg_wbar: zero,
                k: zero,
                target: [zero; 2],
                epsilon: zero,
                center: [zero; 2],
                w1: zero,
                w2_for_1: zero,
                w2: zero,
                w1_for_2: zero,
            },
            stored: [false; K],
            any_stored: false,
            other_dither: false,
        };
        for i in 0..K {
            let (law, st) = (&c[i].law.params, &c[i].setting);
            let p = &st.perturbation;
            let Signal::Quadratic { target } = st.signal else {
                return None;
            };
            let covered = d[i].held.is_none()
                && st.limits.max_speed.is_none()
                && p.enters == Entry::Velocity
                && p.shape != Shape::Expression;
            if !covered {
                return None;
            }
            let aw = law.a * law.omega;
            (cols.p.aw[i], cols.p.neg_aw[i]) = (aw, -aw);
            cols.p.two_over_a[i] = 2.0 / law.a;
            (cols.p.neg_wbar[i], cols.p.k[i]) = (-law.omega_bar, law.k);
            for j in 0..2 {
                cols.p.target[j][i] = target[j];
                cols.p.center[j][i] = p.center[j];
            }
            cols.p.epsilon[i] = p.epsilon;
            let (h1, h2, inf) = (p.half_width[0], p.half_width[1], f64::INFINITY);
            let w = match p.shape {
                _ if p.epsilon == 0.0 => [-1.0; 4],
                Shape::PerAxis => [h1, inf, h2, inf],
                Shape::Box => [h1, h2, h2, h1],
                _ => [-1.0, inf, h2, inf],
            };
            [
                cols.p.w1[i],
                cols.p.w2_for_1[i],
                cols.p.w2[i],
                cols.p.w1_for_2[i],
            ] = w;
            cols.stored[i] = d[i].stored.is_some();
            cols.any_stored |= cols.stored[i];
            cols.other_dither |= !c[i].law.dither.same_as(&c[0].law.dither);
        }
        Some(cols)
    }

    /// (sin, cos) of the dither of every lane at its time t[i]: one value for the lanes at lane
    /// 0's time when the lanes share a dither.
    #[inline(always)]
    fn dither(&self, c: &[&HybridController<PointMassEsc>; K], t: &[f64; K]) -> [[f64; K]; 2] {
        let shared = c[0].law.dither.sin_cos(t[0]);
        let mut sc = [[shared.0; K], [shared.1; K]];
        let own = (1..K).fold(self.other_dither, |a, i| a | (t[i] != t[0]));
        if own {
            for i in 1..K {
                (sc[0][i], sc[1][i]) = c[i].law.dither.sin_cos(t[i]);
            }
        }
        sc
    }

    /// The flow map (6.1)-(6.2) of every lane at its time t[i] with the dither `sc`, as
    /// `PointMassEsc::flow_map` computes it: J = |x - target|^2 plus a stored obstacle's
    /// barrier, the perturbation e = epsilon s(x) (zero, not 0 s, where it is off or outside
    /// its window), the velocity and the filter.
    #[inline(always)]
    fn flow(
        &self,
        c: &[&HybridController<PointMassEsc>; K],
        d: &[&Logic; K],
        t: &[f64; K],
        x: &Soa<K>,
        sc: &[[f64; K]; 2],
    ) -> Soa<K> {
        let (s, co) = (&sc[0], &sc[1]);
        let mut jq = [0.0; K];
        for (i, j) in jq.iter_mut().enumerate() {
            let (u, v) = (x[0][i] - self.p.target[0][i], x[1][i] - self.p.target[1][i]);
            *j = u * u + v * v;
        }
        if self.any_stored {
            for i in 0..K {
                if self.stored[i] {
                    let pos = Vec2::new(x[0][i], x[1][i]);
                    jq[i] += c[i].setting.barrier_term(t[i], &pos, d[i].q, d[i]);
                }
            }
        }
        let mut out = [[0.0; K]; 4];
        for i in 0..K {
            let dx0 = x[0][i] - self.p.center[0][i];
            let dx1 = x[1][i] - self.p.center[1][i];
            let (a0, a1) = (dx0.abs(), dx1.abs());
            let m0 = (a0 <= self.p.w1[i]) & (a1 <= self.p.w2_for_1[i]);
            let m1 = (a1 <= self.p.w2[i]) & (a0 <= self.p.w1_for_2[i]);
            let eps = self.p.epsilon[i];
            let e0 = if m0 { dx0 * eps } else { 0.0 };
            let e1 = if m1 { dx1 * eps } else { 0.0 };
            let (xi0, xi1) = (x[2][i], x[3][i]);
            let g = self.p.two_over_a[i] * jq[i];
            out[0][i] = (self.p.aw[i] * co[i] - self.p.k[i] * xi0) - e0;
            out[1][i] = (self.p.neg_aw[i] * s[i] - self.p.k[i] * xi1) - e1;
            out[2][i] = self.p.neg_wbar[i] * (xi0 - g * s[i]);
            out[3][i] = self.p.neg_wbar[i] * (xi1 - g * co[i]);
        }
        out
    }
}

/// The point mass's lanes as the AVX2 step takes them ([`crate::lanes`]), kept from one
/// lockstep step to the next while the same four controllers flow with the same obstacles
/// stored, and the dither at the end of the last step (the next step's start).
#[cfg(target_arch = "x86_64")]
pub(crate) struct Cached {
    keys: [usize; 4],
    stored: [Option<ObstacleId>; 4],
    cols: Columns<4>,
    barriers: [LaneBarrier; 4],
    /// The last step's times and steps, and its dither at the end (the next step's start).
    last: Option<(L4, L4, EndDither)>,
}

#[cfg(target_arch = "x86_64")]
impl Cached {
    /// The dither at the end of the last step where this step starts there (every lane's
    /// t[i] is its last t[i] + h[i], the sum the last step's stage took).
    #[inline(always)]
    fn start_dither(&self, t: &L4) -> Option<EndDither> {
        let (lt, lh, end) = self.last?;
        (0..4).all(|i| lt[i] + lh[i] == t[i]).then_some(end)
    }

    /// The stage dithers of lanes that share a dither, the time t and the step h.
    #[inline(always)]
    fn shared_dither(
        &self,
        c: &[&HybridController<PointMassEsc>; 4],
        t: f64,
        h: f64,
    ) -> [(f64, f64); 3] {
        let dither = &c[0].law.dither;
        let first = match self.start_dither(&[t; 4]) {
            Some(EndDither::Shared(v)) => v,
            Some(EndDither::Own(v)) => (v[0][0], v[1][0]),
            None => dither.sin_cos(t),
        };
        [first, dither.sin_cos(t + 0.5 * h), dither.sin_cos(t + h)]
    }

    /// The stage dithers of lanes at their own times and steps.
    #[inline(always)]
    fn own_dither(&self, c: &[&HybridController<PointMassEsc>; 4], t: &L4, h: &L4) -> [[L4; 2]; 3] {
        let [_, t_half, t_end] = stage_times(t, h);
        let first = match self.start_dither(t) {
            Some(EndDither::Own(v)) => v,
            Some(EndDither::Shared((s, co))) => [[s; 4], [co; 4]],
            None => self.cols.dither(c, t),
        };
        [
            first,
            self.cols.dither(c, &t_half),
            self.cols.dither(c, &t_end),
        ]
    }
}

/// The stage times t, t + h/2 and t + h of four lanes, each as `hybrid_core::rk4_step` sums it.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn stage_times(t: &L4, h: &L4) -> [L4; 3] {
    let half: L4 = std::array::from_fn(|i| 0.5 * h[i]);
    [
        *t,
        std::array::from_fn(|i| t[i] + half[i]),
        std::array::from_fn(|i| t[i] + h[i]),
    ]
}

/// A lane's stored obstacle as the AVX2 step evaluates its barrier: for a static obstacle with
/// the hybrid localization and the wedge distance, from the wedge's vertex computed once, in
/// the operations of [`crate::Barrier::value`]; otherwise through
/// [`Setting::barrier_term`] itself (docs/model.md §4, (4.1)-(4.3)).
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
enum LaneBarrier {
    /// Nothing stored: no barrier.
    None,
    /// u = x1 - r1, and v = x2 - (r2 - delta) in mode 1, (r2 + delta) - x2 in mode 2: the
    /// vertices of the two wedges.
    Wedge {
        r1: f64,
        below: f64,
        above: f64,
        rho: f64,
    },
    /// Any other barrier.
    Other,
}

#[cfg(target_arch = "x86_64")]
impl LaneBarrier {
    fn of(c: &HybridController<PointMassEsc>, d: &Logic) -> Self {
        let st = &c.setting;
        let Some(o) = st.stored(d) else {
            return LaneBarrier::None;
        };
        let wedge = st.localization == Localization::Hybrid
            && st.barrier.distance == DistanceKind::Wedge
            && matches!(o.motion, Motion::Static);
        if !wedge {
            return LaneBarrier::Other;
        }
        // A static obstacle's position at every t is its centre.
        let (r, delta) = (o.center, st.barrier.delta);
        LaneBarrier::Wedge {
            r1: r[0],
            below: r[1] - delta,
            above: r[1] + delta,
            rho: st.barrier.rho,
        }
    }

    /// The barrier term of J_q at position (x1, x2) and time t, as
    /// [`Setting::barrier_term`] computes it for the lane's controller `c` and logic `d`.
    #[inline(always)]
    fn value(
        &self,
        c: &HybridController<PointMassEsc>,
        d: &Logic,
        t: f64,
        x1: f64,
        x2: f64,
    ) -> f64 {
        match *self {
            LaneBarrier::None => 0.0,
            LaneBarrier::Wedge {
                r1,
                below,
                above,
                rho,
            } => barrier(
                wedge_distance_uv(x1 - r1, wedge_axis(x2, below, above, d.q)),
                rho,
            ),
            LaneBarrier::Other => c.setting.barrier_term(t, &Vec2::new(x1, x2), d.q, d),
        }
    }
}

/// The controllers' addresses: which runs the lanes hold.
#[cfg(target_arch = "x86_64")]
fn keys(c: &[&HybridController<PointMassEsc>; 4]) -> [usize; 4] {
    std::array::from_fn(|i| std::ptr::from_ref(c[i]) as usize)
}

/// One RK4 step of four point-mass lanes in AVX2 registers, the lanes' columns from `cache`
/// (gathered anew when a lane or its stored obstacle changed); None where the columns do not
/// cover a lane.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn step_avx2(
    avx2: Avx2,
    cache: &mut LaneCache,
    c: &[&HybridController<PointMassEsc>; 4],
    t: &L4,
    x: &[State<4>; 4],
    d: &[&Logic; 4],
    h: &L4,
) -> Option<[State<4>; 4]> {
    let stored: [Option<ObstacleId>; 4] = std::array::from_fn(|i| d[i].stored);
    let held = d.iter().any(|d| d.held.is_some());
    let fresh = match &cache.point_mass {
        Some(k) => held || k.keys != keys(c) || k.stored != stored,
        None => true,
    };
    if fresh {
        cache.point_mass = Columns::gather(c, d).map(|cols| Cached {
            keys: keys(c),
            stored,
            cols,
            barriers: std::array::from_fn(|i| LaneBarrier::of(c[i], d[i])),
            last: None,
        });
    }
    let k = cache.point_mass.as_mut()?;
    // Lanes that share a dither, a time and a step share every stage's dither value: the
    // columns' own test, once for the step.
    let shared = !k.cols.other_dither && (1..4).all(|i| t[i] == t[0] && h[i] == h[0]);
    let sc = match shared {
        true => StageDither::Shared(k.shared_dither(c, t[0], h[0])),
        false => StageDither::Own(k.own_dither(c, t, h)),
    };
    k.last = Some((*t, *h, sc.end()));
    let xs: [L4; 4] = std::array::from_fn(|j| std::array::from_fn(|i| x[i][j]));
    let out = match k.cols.any_stored {
        true => {
            let times = stage_times(t, h);
            let barriers = &k.barriers;
            let mut barrier = |n: usize, x0: &L4, x1: &L4| -> L4 {
                std::array::from_fn(|i| barriers[i].value(c[i], d[i], times[n][i], x0[i], x1[i]))
            };
            rk4_step4(avx2, &k.cols.p, &xs, h, &sc, true, &mut barrier)
        }
        false => rk4_step4(avx2, &k.cols.p, &xs, h, &sc, false, &mut |_, _, _| [0.0; 4]),
    };
    Some(std::array::from_fn(|i| {
        State::<4>::new(out[0][i], out[1][i], out[2][i], out[3][i])
    }))
}

//! Flat samples of a run for logs and live views: what a controller supplies to be recorded
//! (docs/log-format.md, topic /state). Nothing here knows about any file format.

use crate::geometry::{State, Vec2};
use crate::{FlowLaw, HybridController, Logic, Mode, ObstacleId};
use hybrid_core::HybridTime;

/// Most controller states a snapshot carries besides position and heading (DES of order 8 has
/// 45 weights).
pub const MAX_EXTRA: usize = 47;

/// One sample of a run as a log records it: plain data, `Copy`, no allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Snapshot {
    /// Hybrid time.
    pub time: HybridTime,
    /// Vehicle position (x1, x2).
    pub position: Vec2,
    /// Height x3 in space (docs/model.md §10); 0 in the plane.
    pub z: f64,
    /// Vehicle heading (rad; 0 without one).
    pub heading: f64,
    /// Vehicle pitch (rad): the unicycle's in space, 0 otherwise.
    pub pitch: f64,
    /// Mode q.
    pub q: Mode,
    /// Stored obstacle r (p = 1 when there is one).
    pub stored: Option<ObstacleId>,
    /// Sensor radius c.
    pub c: f64,
    /// J at the vehicle (where it is measured).
    pub signal: f64,
    /// J_q at the vehicle.
    pub localization: f64,
    /// Distance to the source.
    pub distance: f64,
    extra: [f64; MAX_EXTRA],
    n_extra: usize,
}

impl Snapshot {
    /// The controller's own states, in the order of [`Snapshotter::extra_names`].
    pub fn extra(&self) -> &[f64] {
        &self.extra[..self.n_extra]
    }

    /// Every number is finite (a log format without NaN cannot record the others).
    pub fn is_finite(&self) -> bool {
        [
            self.position[0],
            self.position[1],
            self.z,
            self.heading,
            self.signal,
            self.localization,
            self.distance,
            self.c,
        ]
        .iter()
        .chain(self.extra())
        .all(|v| v.is_finite())
    }
}

/// What takes the snapshots of one run at state dimension N: the log's front end is generic
/// over it, so that it records a run in the plane and a run in space alike.
pub trait TakeSnapshot<const N: usize> {
    /// Names of the extra states, in the order of [`Snapshot::extra`].
    fn extra_names(&self) -> &[&'static str];
    /// The snapshot of (x, d) at `time`.
    fn take(&self, time: HybridTime, x: &State<N>, d: &Logic) -> Snapshot;
}

/// Takes snapshots of one controller's run; which states are "extra" is worked out once.
#[derive(Debug, Clone)]
pub struct Snapshotter<'a, L> {
    ctrl: &'a HybridController<L>,
    extra_idx: Vec<usize>,
    extra_names: Vec<&'static str>,
}

impl<'a, L> Snapshotter<'a, L> {
    /// The snapshotter of `ctrl`, whose law has state dimension N.
    pub fn new<const N: usize>(ctrl: &'a HybridController<L>) -> Self
    where
        L: FlowLaw<N>,
    {
        let (extra_idx, extra_names) = ctrl
            .law
            .state_names()
            .into_iter()
            .enumerate()
            .filter(|(_, n)| !matches!(*n, "x" | "y" | "heading"))
            .take(MAX_EXTRA)
            .unzip();
        Self {
            ctrl,
            extra_idx,
            extra_names,
        }
    }

    /// Names of the extra states (the controller's own, besides x, y and heading).
    pub fn extra_names(&self) -> &[&'static str] {
        &self.extra_names
    }

    /// The snapshot of (x, d) at `time`.
    pub fn take<const N: usize>(&self, time: HybridTime, x: &State<N>, d: &Logic) -> Snapshot
    where
        L: FlowLaw<N>,
    {
        let setting = &self.ctrl.setting;
        let pos = self.ctrl.law.position(time.t, x);
        let mut extra = [0.0; MAX_EXTRA];
        for (slot, &i) in extra.iter_mut().zip(&self.extra_idx) {
            *slot = x[i];
        }
        Snapshot {
            time,
            position: pos,
            z: 0.0,
            heading: self.ctrl.law.heading(time.t, x),
            pitch: 0.0,
            q: d.q,
            stored: d.stored,
            c: d.c,
            signal: setting.signal_measured(time.t, &pos),
            localization: setting.localization(time.t, &pos, d.q, d),
            distance: (pos - setting.signal.target_at(time.t)).norm(),
            extra,
            n_extra: self.extra_idx.len(),
        }
    }
}

impl<const N: usize, L: FlowLaw<N>> TakeSnapshot<N> for Snapshotter<'_, L> {
    fn extra_names(&self) -> &[&'static str] {
        Snapshotter::extra_names(self)
    }

    #[inline]
    fn take(&self, time: HybridTime, x: &State<N>, d: &Logic) -> Snapshot {
        Snapshotter::take(self, time, x, d)
    }
}

/// Takes snapshots of a run in space (docs/model.md §10): the height in [`Snapshot::z`], the
/// attitude in [`Snapshot::heading`] and [`Snapshot::pitch`], and as the extra states every
/// state after the position but the heading (the point mass's gradient filter (xi_x, xi_y,
/// xi_z); the unicycle's pitch and washout filter).
#[derive(Debug, Clone)]
pub struct SpaceSnapshotter<'a, L = crate::space::PointMass3Esc> {
    ctrl: &'a crate::space::SpaceController<L>,
    extra_idx: Vec<usize>,
    extra_names: Vec<&'static str>,
}

impl<'a, L> SpaceSnapshotter<'a, L> {
    /// The snapshotter of `ctrl`, whose law has state dimension N.
    pub fn new<const N: usize>(ctrl: &'a crate::space::SpaceController<L>) -> Self
    where
        L: crate::space::SpaceLaw<N>,
    {
        let (extra_idx, extra_names) = (ctrl.law.state_names().into_iter().enumerate())
            .skip(3)
            .filter(|(_, n)| *n != "heading")
            .take(MAX_EXTRA)
            .unzip();
        Self {
            ctrl,
            extra_idx,
            extra_names,
        }
    }
}

impl<const N: usize, L: crate::space::SpaceLaw<N>> TakeSnapshot<N> for SpaceSnapshotter<'_, L> {
    fn extra_names(&self) -> &[&'static str] {
        &self.extra_names
    }

    fn take(&self, time: HybridTime, x: &State<N>, d: &Logic) -> Snapshot {
        let setting = &self.ctrl.setting;
        let pos = crate::space::position(x);
        let mut extra = [0.0; MAX_EXTRA];
        for (slot, &i) in extra.iter_mut().zip(&self.extra_idx) {
            *slot = x[i];
        }
        let (heading, pitch) = self.ctrl.law.attitude(x);
        Snapshot {
            time,
            position: Vec2::new(pos[0], pos[1]),
            z: pos[2],
            heading,
            pitch,
            q: d.q,
            stored: d.stored,
            c: d.c,
            signal: setting.signal.value(&pos),
            localization: setting.localization(time.t, &pos, d.q, d),
            distance: (pos - setting.signal.target).norm(),
            extra,
            n_extra: self.extra_idx.len(),
        }
    }
}

//! The hybrid controller: one shared jump logic (docs/model.md §3 to §5) joined to a
//! controller-specific flow map (§6).

use crate::logic::{sensing_jump, sensing_update};
use crate::{
    barrier, Barrier, Entry, Held, Hysteresis, JumpKind, Limits, Logic, Mode, Motion, Obstacle,
    ObstacleId, Outcome, OutcomeObserver, OutcomeParams, Perturbation, Sampling, Sensor,
    SensorMode, Signal, Vec2, Work,
};
use hybrid_core::param::ParamError;
use hybrid_core::{
    simulate, HybridSystem, LaneFlow, Observer, QuietRegion, Sets, SimConfig, Solution, State,
};

/// How the barrier enters the localization function.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Localization {
    /// J_q = J + B(d_q): the wedge distance of mode q, with hysteresis switching (the hybrid
    /// controllers, docs/model.md §4).
    Hybrid,
    /// J_s = J + B(|x - r| - b): a radial barrier around the stored obstacle and no switching
    /// (the smooth baseline of docs/model.md §6.4).
    Smooth,
}

/// Everything the controllers share: the environment and the parameters of sensing, barrier,
/// hysteresis and perturbation.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    /// The signal J and its source.
    pub signal: Signal,
    /// The obstacles (unknown to the controller except through the sensor).
    pub obstacles: Vec<Obstacle>,
    /// Sensor parameters.
    pub sensor: Sensor,
    /// Hysteresis of the mode switch.
    pub hysteresis: Hysteresis,
    /// Barrier and wedge distance.
    pub barrier: Barrier,
    /// Adversarial signal.
    pub perturbation: Perturbation,
    /// Hybrid (wedges and switching) or smooth (radial barrier, no switching).
    pub localization: Localization,
    /// Saturation of the vehicle's commands (none by default; docs/model.md §6.5).
    pub limits: Limits,
    /// Sampled-data control, None (the default) for continuous time (docs/model.md §6.5).
    pub sampling: Option<Sampling>,
}

impl Setting {
    /// The default setting around `signal` and `obstacles`: Table A.1 sensing, barrier and
    /// hysteresis, no perturbation, the hybrid localization.
    pub fn new(signal: Signal, obstacles: Vec<Obstacle>) -> Self {
        Self {
            signal,
            obstacles,
            sensor: Sensor::default(),
            hysteresis: Hysteresis::default(),
            barrier: Barrier::default(),
            perturbation: Perturbation::default(),
            localization: Localization::Hybrid,
            limits: Limits::default(),
            sampling: None,
        }
    }

    /// Every parameter in range, with fields named as in the scenario format (`sensor.eta`,
    /// `obstacles[1].radius`), and delta >= sqrt(2) b for every obstacle, so that each disc lies
    /// inside both wedges (docs/model.md §4).
    pub fn validate(&self) -> Result<(), ParamError> {
        self.signal.validate().map_err(|e| e.within("signal"))?;
        for (i, o) in self.obstacles.iter().enumerate() {
            o.validate()
                .map_err(|e| e.within(&format!("obstacles[{i}]")))?;
        }
        self.sensor.validate().map_err(|e| e.within("sensor"))?;
        self.hysteresis
            .validate()
            .map_err(|e| e.within("hysteresis"))?;
        self.barrier.validate().map_err(|e| e.within("barrier"))?;
        self.perturbation
            .validate()
            .map_err(|e| e.within("perturbation"))?;
        self.limits.validate().map_err(|e| e.within("vehicle"))?;
        if let Some(s) = &self.sampling {
            s.validate().map_err(|e| e.within("sampling"))?;
        }
        self.validate_delta()?;
        self.validate_obstacles()
    }

    /// Every obstacle's centre finite and in the plane of [`crate::MAX_POSITION`] over a run
    /// from 0 to `t_final` ([`Obstacle::validate_until`]), for a valid setting.
    pub fn validate_until(&self, t_final: f64) -> Result<(), ParamError> {
        for (i, o) in self.obstacles.iter().enumerate() {
            o.validate_until(t_final)
                .map_err(|e| e.within(&format!("obstacles[{i}]")))?;
        }
        Ok(())
    }

    /// sqrt(2) b_max <= delta < c0 + b_min (docs/model.md §4): each disc lies inside both wedges,
    /// and the box around an obstacle lies inside its detection circle, so that the obstacle is
    /// stored before the vehicle can enter the box, where both J_q are infinite.
    fn validate_delta(&self) -> Result<(), ParamError> {
        let delta = self.barrier.delta;
        let b_max = self.obstacles.iter().map(|o| o.radius).fold(0.0, f64::max);
        let b_min = self
            .obstacles
            .iter()
            .map(|o| o.radius)
            .fold(f64::INFINITY, f64::min);
        let low = std::f64::consts::SQRT_2 * b_max;
        let high = self.sensor.c0 + b_min;
        let reason = if delta < low {
            format!(
                "must be >= sqrt(2) times the largest obstacle radius ({low}), so that the disc \
                 lies inside both wedges (got {delta})"
            )
        } else if self.sensor.mode == SensorMode::Range && delta >= high {
            format!(
                "must be < c0 + the smallest obstacle radius ({high}), so that an obstacle is \
                 detected before the vehicle reaches the box where both J_q are infinite (got \
                 {delta})"
            )
        } else {
            return Ok(());
        };
        Err(ParamError::new("barrier.delta", reason))
    }

    /// No two obstacles are the same disc (overlapping discs are allowed: docs/scenario-format.md).
    fn validate_obstacles(&self) -> Result<(), ParamError> {
        for (i, o) in self.obstacles.iter().enumerate() {
            if let Some(j) = self.obstacles[..i].iter().position(|p| p == o) {
                return Err(ParamError::new(
                    format!("obstacles[{i}]"),
                    format!("is the same disc as obstacles[{j}]"),
                ));
            }
        }
        Ok(())
    }

    /// Where a run may start: outside every obstacle and farther than c0 from its surface (the
    /// sensor first sees an obstacle from outside, docs/model.md §3); a source outside every
    /// obstacle; and a perturbation expression finite there at t = 0.
    pub fn validate_start(&self, start: &Vec2) -> Result<(), ParamError> {
        hybrid_core::param::finite("vehicle.start", start.as_slice())?;
        self.perturbation
            .validate_at(0.0, start, "vehicle.start")
            .map_err(|e| e.within("perturbation"))?;
        let target = self.signal.target();
        for (i, o) in self.obstacles.iter().enumerate() {
            let at = |what: &str, p: &Vec2, margin: f64, key: &str| {
                let cl = o.clearance(0.0, p);
                let c = o.position(0.0);
                let when = if o.moves() { " at t = 0" } else { "" };
                (cl <= margin).then(|| {
                    ParamError::new(
                        key,
                        format!(
                            "{what} obstacles[{i}] (centre [{}, {}]{when}, radius {}): distance \
                             to its surface {cl:.6}",
                            c[0], c[1], o.radius
                        ),
                    )
                })
            };
            let sensed = self.sensor.mode == SensorMode::Range;
            let start_margin = if sensed { self.sensor.c0 } else { 0.0 };
            let inside = "lies inside or on";
            if let Some(e) = at(inside, start, 0.0, "vehicle.start") {
                return Err(e);
            }
            if let Some(e) = at(
                "is within the sensor radius c0 of",
                start,
                start_margin,
                "vehicle.start",
            ) {
                return Err(e);
            }
            if let Some(e) = at(inside, &target, 0.0, "signal.target") {
                return Err(e);
            }
        }
        Ok(())
    }

    /// Whether any obstacle moves (docs/model.md §2.1).
    pub fn obstacles_move(&self) -> bool {
        self.obstacles.iter().any(Obstacle::moves)
    }

    /// The stored obstacle of `logic`.
    #[inline]
    pub fn stored(&self, logic: &Logic) -> Option<&Obstacle> {
        logic.stored.map(|ObstacleId(i)| &self.obstacles[i])
    }

    /// The localization function J_q(x) = J(x) + [p >= 1] B(d_q(x; r)) (docs/model.md §4,
    /// (4.1)), as the controller measures it at time t from the vehicle's position x: at the
    /// point the perturbation moves x to, plus what it adds to the output (docs/model.md §5,
    /// (5.5)).
    #[inline(always)]
    pub fn localization(&self, t: f64, x: &Vec2, q: Mode, logic: &Logic) -> f64 {
        self.measured(t, x, |m| self.localization_at(t, m, q, logic))
    }

    /// The signal J alone as the controller measures it at time t from x (docs/model.md §5).
    #[inline(always)]
    pub fn signal_measured(&self, t: f64, x: &Vec2) -> f64 {
        self.measured(t, x, |m| self.signal.value(m))
    }

    /// `value` as the controller measures it at time t from x, by the perturbation's entry
    /// point (5.5): at x, at x +- e, or at x with e added to the output. Where e does not enter
    /// the measurement nothing is added (not even 0.0), so that the hot loop does no extra work.
    #[inline(always)]
    fn measured(&self, t: f64, x: &Vec2, value: impl Fn(&Vec2) -> f64) -> f64 {
        let p = &self.perturbation;
        match p.enters {
            Entry::Velocity => value(x),
            Entry::Output => value(x) + p.output(t, x),
            Entry::Measurement | Entry::MeasurementMinus => value(&p.measured_at(t, x)),
        }
    }

    /// What an extremum-seeking law sees at the vehicle's position `x`: J_q(x) (measured where
    /// the perturbation says) and the perturbation e subtracted from its velocity (docs/model.md
    /// §5).
    #[inline(always)]
    pub fn measure(&self, t: f64, x: &Vec2, logic: &Logic) -> (f64, Vec2) {
        (
            self.localization(t, x, logic.q, logic),
            self.perturbation.velocity(t, x),
        )
    }

    /// J_q at the point `m` itself at time t, with no perturbation (used for recorded data).
    #[inline]
    pub fn localization_at(&self, t: f64, m: &Vec2, q: Mode, logic: &Logic) -> f64 {
        // Nothing stored: J itself, not J + 0 (the same number, as no signal gives -0, but one
        // dependent add less on the stage's path).
        let j = self.signal.value(m);
        match self.stored(logic) {
            Some(o) => j + self.stored_barrier(t, m, q, o),
            None => j,
        }
    }

    /// The barrier part [p >= 1] B(d_q(m; r)) of the localization function at `m`: the wedge of
    /// mode q (hybrid) or the radial barrier (smooth). The controller builds it itself from the
    /// stored obstacle, so it is known exactly; a moving obstacle is taken where it is at time t.
    #[inline(always)]
    pub fn barrier_term(&self, t: f64, m: &Vec2, q: Mode, logic: &Logic) -> f64 {
        // Nothing stored: 0, inline, without the frame of the barrier's own code.
        match self.stored(logic) {
            Some(o) => self.stored_barrier(t, m, q, o),
            None => 0.0,
        }
    }

    /// The barrier of the stored obstacle `o` at `m`.
    #[inline(never)]
    fn stored_barrier(&self, t: f64, m: &Vec2, q: Mode, o: &Obstacle) -> f64 {
        match self.localization {
            Localization::Hybrid => self.barrier.value(m, &o.position(t), q),
            Localization::Smooth => barrier(o.clearance(t, m), self.barrier.rho),
        }
    }

    /// (J_q, J_{3-q}) at x, or None where no switching applies (nothing stored, or the smooth
    /// law). With sampled-data control, as the controller measured them at its last sample.
    #[inline(always)]
    fn both_modes(&self, t: f64, x: &Vec2, logic: &Logic) -> Option<(f64, f64)> {
        // Nothing stored (most of a run): no call, no frame.
        if logic.stored.is_none() || self.localization == Localization::Smooth {
            return None;
        }
        self.stored_modes(t, x, logic)
    }

    /// [`Setting::both_modes`] with an obstacle stored, out of line.
    #[inline(never)]
    fn stored_modes(&self, t: f64, x: &Vec2, logic: &Logic) -> Option<(f64, f64)> {
        let q = logic.q;
        Some(match &logic.held {
            None => (
                self.localization(t, x, q, logic),
                self.localization(t, x, q.other(), logic),
            ),
            Some(h) => (
                self.held_localization(h, q, logic),
                self.held_localization(h, q.other(), logic),
            ),
        })
    }

    /// J_q as the sampled controller measured it at its last sample `h` (docs/model.md (6.10)):
    /// the noisy J at x(t_k) and the barrier from where its range sensor saw the obstacles.
    #[inline]
    pub fn held_localization(&self, h: &Held, q: Mode, logic: &Logic) -> f64 {
        h.j + self.barrier_term(h.t, &h.sensed, q, logic)
    }

    /// What a sampled law sees between samples, as [`Setting::measure`] in continuous time:
    /// J_q as held at its last sample `h`, and the perturbation's velocity at (t, x) (the
    /// environment's, not sampled).
    #[inline]
    pub fn held_measure(&self, t: f64, x: &Vec2, logic: &Logic, h: &Held) -> (f64, Vec2) {
        (
            self.held_localization(h, logic.q, logic),
            self.perturbation.velocity(t, x),
        )
    }

    /// The sample k of a vehicle at x (its command is the law's, filled in by the caller).
    pub fn sample(&self, sampling: &Sampling, k: u64, x: &Vec2) -> Held {
        let t = sampling.time(k);
        Held {
            k,
            t,
            sensed: x + sampling.range_noise_at(k),
            j: self.signal_measured(t, x) + sampling.j_noise_at(k),
            u: Vec2::zeros(),
        }
    }

    /// Whether a sampled controller's next sample is due at t (never in continuous time).
    #[inline]
    fn sample_due(&self, t: f64, logic: &Logic) -> bool {
        match (&logic.held, &self.sampling) {
            (Some(h), Some(s)) => t >= s.time(h.k + 1),
            _ => false,
        }
    }

    /// Where and when the sensing logic looks: the last sample's (t_k, sensed position) with
    /// sampled-data control, (t, x) itself otherwise.
    #[inline(always)]
    fn sensing_point<'a>(&self, t: f64, x: &'a Vec2, logic: &'a Logic) -> (f64, &'a Vec2) {
        match &logic.held {
            Some(h) => (h.t, &h.sensed),
            None => (t, x),
        }
    }

    /// D2 on (J_q, J_{3-q}): J_q >= (mu - lambda) J_{3-q} + beta ((4.4), (4.6)). Where J_{3-q}
    /// is infinite as well there is nothing to switch to, and no jump.
    #[inline]
    fn switch_due(&self, (jq, jo): (f64, f64)) -> bool {
        let h = &self.hysteresis;
        jo.is_finite() && jq >= (h.mu - h.lambda) * jo + h.band
    }

    /// Which part of D the state is in, in jump priority order D1b, D1a, D3, D2 (docs/model.md
    /// §3), or None outside D.
    /// With sampled-data control a due sample comes first, and the rest is decided on what the
    /// controller holds.
    #[inline]
    pub fn jump_kind(&self, t: f64, x: &Vec2, logic: &Logic) -> Option<JumpKind> {
        if self.sample_due(t, logic) {
            return Some(JumpKind::Sample);
        }
        let (ts, xs) = self.sensing_point(t, x, logic);
        sensing_jump(ts, xs, logic, &self.sensor, &self.obstacles).or_else(|| {
            self.both_modes(t, x, logic)
                .filter(|&j| self.switch_due(j))
                .map(|_| JumpKind::D2)
        })
    }

    /// Membership in C and D at x. C: no sensing jump pending and, in mode q with an obstacle
    /// stored, J_q <= mu J_{3-q} (docs/model.md §4, (4.5)).
    /// With sampled-data control, C also ends and D begins at the next sample time.
    #[inline]
    pub fn sets(&self, t: f64, x: &Vec2, logic: &Logic) -> Sets {
        let due = self.sample_due(t, logic);
        let (ts, xs) = self.sensing_point(t, x, logic);
        if due || sensing_jump(ts, xs, logic, &self.sensor, &self.obstacles).is_some() {
            return Sets {
                flow: false,
                jump: true,
            };
        }
        match self.both_modes(t, x, logic) {
            None => Sets::FLOW,
            Some((jq, jo)) => Sets {
                flow: jq <= self.hysteresis.mu * jo + self.hysteresis.band,
                jump: self.switch_due((jq, jo)),
            },
        }
    }

    /// The jump map on the logic state for a jump of `kind` at (t, x). A sample takes the next
    /// measurement (its command is the caller's); with sampled-data control the other jumps act
    /// on what the controller holds.
    pub fn jump(&self, t: f64, kind: JumpKind, x: &Vec2, logic: &Logic) -> Logic {
        match (kind, &logic.held, &self.sampling) {
            (JumpKind::Sample, Some(h), Some(s)) => Logic {
                held: Some(self.sample(s, h.k + 1, x)),
                ..*logic
            },
            (_, Some(h), _) => {
                sensing_update(h.t, kind, &h.sensed, logic, &self.sensor, &self.obstacles)
            }
            _ => sensing_update(t, kind, x, logic, &self.sensor, &self.obstacles),
        }
    }

    /// The radius of the disc around the position `pos` in which the sets cannot change while
    /// `logic` does not (docs/model.md (1.2)): with range sensing, nothing stored, no sampled
    /// data and every obstacle standing still, the sets are those of flow until the detection
    /// set (3.1) gains a member, so the disc reaches 0.999 of the way to the nearest detection
    /// circle |x - r_i| = c + b_i, less 1e-9 m: far more than the rounding of (3.1)'s test at
    /// any point inside. None where that does not apply, or no disc is left.
    #[inline(never)]
    pub fn quiet_radius(&self, pos: &Vec2, logic: &Logic) -> Option<f64> {
        let applies = logic.stored.is_none()
            && logic.held.is_none()
            && self.sampling.is_none()
            && self.sensor.mode == SensorMode::Range;
        if !applies {
            return None;
        }
        let mut gap = f64::INFINITY;
        for o in &self.obstacles {
            if o.motion != Motion::Static {
                return None;
            }
            gap = gap.min((pos - o.center).norm() - (logic.c + o.radius));
        }
        let r = 0.999 * gap - 1e-9;
        (r > 0.0).then_some(r)
    }

    /// Smallest clearance at time t from `x` to any obstacle's surface (infinity without
    /// obstacles).
    #[inline]
    pub fn clearance(&self, t: f64, x: &Vec2) -> f64 {
        self.obstacles
            .iter()
            .map(|o| o.clearance(t, x))
            .fold(f64::INFINITY, f64::min)
    }
}

/// The controller-specific part: a flow map over a continuous state in R^N that contains the
/// vehicle's position.
pub trait FlowLaw<const N: usize> {
    /// The flow map of the continuous state, with the logic state held constant.
    fn flow_map(&self, t: f64, x: &State<N>, logic: &Logic, setting: &Setting) -> State<N>;
    /// The vehicle's position at time t (where J is measured): part of the state, or with a
    /// stochastic dither the state's mean position plus the dither (docs/model.md §6.6).
    fn position(&self, t: f64, x: &State<N>) -> Vec2;
    /// Whether [`FlowLaw::position`] is the state's first two components at every t, so that
    /// a region of positions is a region of states (the sets' quiet region, docs/model.md
    /// (1.2)).
    const POSITION_IS_STATE: bool = false;
    /// The vehicle's heading in radians at time t (0 for vehicles without one).
    fn heading(&self, _t: f64, _x: &State<N>) -> f64 {
        0.0
    }
    /// The initial continuous state for a vehicle starting at `start`.
    fn initial_state(&self, start: &Vec2, setting: &Setting) -> State<N>;
    /// Names of the components of the continuous state, for logs (called once per run).
    fn state_names(&self) -> Vec<&'static str>;
    /// Sampled-data control (docs/model.md §6.5): the command the vehicle holds until the next
    /// sample, from the state and J_q at the sample (the point mass's velocity; the unicycle's
    /// forward speed in the first component). The default, zero, is for laws that refuse
    /// sampled data when they are built (DES).
    fn command(&self, _t: f64, _x: &State<N>, _jq: f64, _setting: &Setting) -> Vec2 {
        Vec2::zeros()
    }
    /// The flow map between samples: the vehicle under the held command, the controller's
    /// states driven by J_q as held. The default is the continuous flow map.
    fn held_flow_map(
        &self,
        t: f64,
        x: &State<N>,
        logic: &Logic,
        _held: &Held,
        setting: &Setting,
    ) -> State<N> {
        self.flow_map(t, x, logic, setting)
    }
    /// One RK4 step of K controllers of this law at once, for runs in lockstep
    /// (docs/model.md §1.4): lane i must be `hybrid_core::rk4_step` of `lanes[i]` to the last
    /// bit. The default steps them lane by lane; a law overrides it to step its lanes together,
    /// across SIMD registers.
    #[inline(always)]
    fn rk4_lanes<const K: usize>(
        cache: &mut LaneCache,
        lanes: &[&HybridController<Self>; K],
        t: &[f64; K],
        x: &[State<N>; K],
        d: &[&Logic; K],
        h: &[f64; K],
    ) -> [State<N>; K]
    where
        Self: Sized,
    {
        let _ = cache;
        hybrid_core::lanes_step(lanes, t, x, d, h)
    }
}

/// A flow law joined to the shared hybrid logic: a [`HybridSystem`] whose discrete state is
/// [`Logic`] and whose jump events are [`JumpKind`]s. The flow and jump sets are the same for
/// every controller; continuous states never change at a jump.
#[derive(Debug, Clone)]
pub struct HybridController<L> {
    /// The flow law.
    pub law: L,
    /// The shared setting.
    pub setting: Setting,
    /// Start position x0.
    pub start: Vec2,
    /// Initial mode q(0).
    pub q0: Mode,
}

impl<const N: usize, L: FlowLaw<N>> HybridSystem<N> for HybridController<L> {
    type Discrete = Logic;
    type Event = JumpKind;

    #[inline]
    fn flow_map(&self, t: f64, x: &State<N>, d: &Logic) -> State<N> {
        match &d.held {
            None => self.law.flow_map(t, x, d, &self.setting),
            Some(h) => self.law.held_flow_map(t, x, d, h, &self.setting),
        }
    }

    #[inline]
    fn sets(&self, t: f64, x: &State<N>, d: &Logic) -> Sets {
        self.setting.sets(t, &self.law.position(t, x), d)
    }

    /// The sets and, while nothing is stored and no obstacle is in range, the disc of positions
    /// in which that stays so (docs/model.md (1.2), [`Setting::quiet_radius`]).
    #[inline(always)]
    fn sets_with_region(&self, t: f64, x: &State<N>, d: &Logic) -> (Sets, Option<QuietRegion<N>>) {
        let sets = self.sets(t, x, d);
        if !L::POSITION_IS_STATE || sets != Sets::FLOW {
            return (sets, None);
        }
        let region = self.setting.quiet_radius(&Vec2::new(x[0], x[1]), d);
        let region = region.map(|r| QuietRegion {
            center: *x,
            weights: State::<N>::from_fn(|i, _| if i < 2 { 1.0 } else { 0.0 }),
            radius_sq: r * r,
            sets,
        });
        (sets, region)
    }

    fn jump_map(&self, t: f64, x: &State<N>, d: &Logic) -> (State<N>, Logic, JumpKind) {
        let pos = self.law.position(t, x);
        // Called only on D, so a kind exists; D2 is the last resort of the priority order.
        let kind = self.setting.jump_kind(t, &pos, d).unwrap_or(JumpKind::D2);
        let mut next = self.setting.jump(t, kind, &pos, d);
        self.hold_command(t, x, &mut next);
        (*x, next, kind)
    }
}

/// What a law keeps from one lockstep step to the next ([`FlowLaw::rk4_lanes`]): the point
/// mass's lanes gathered into registers' columns, until a lane or its stored obstacle changes.
#[derive(Default)]
pub struct LaneCache {
    #[cfg(target_arch = "x86_64")]
    pub(crate) point_mass: Option<crate::point_mass::Cached>,
}

impl<const N: usize, L: FlowLaw<N>> LaneFlow<N> for HybridController<L> {
    type LaneCache = LaneCache;

    #[inline(always)]
    fn rk4_lanes<const K: usize>(
        cache: &mut LaneCache,
        lanes: &[&Self; K],
        t: &[f64; K],
        x: &[State<N>; K],
        d: &[&Logic; K],
        h: &[f64; K],
    ) -> [State<N>; K] {
        L::rk4_lanes(cache, lanes, t, x, d, h)
    }
}

impl<L> HybridController<L> {
    /// The controller of `law` in `setting` from `start`, checked: the setting's parameters and
    /// the start and source against the obstacles (the law checked its own gains when it was
    /// built).
    pub fn new(law: L, setting: Setting, start: Vec2, q0: Mode) -> Result<Self, ParamError> {
        setting.validate()?;
        setting.validate_start(&start)?;
        Ok(Self {
            law,
            setting,
            start,
            q0,
        })
    }

    /// The work a run under `sim` plans: its integrator steps and its controller's samples.
    pub fn work(&self, sim: &SimConfig) -> Work {
        Work::plan(sim, self.setting.sampling.as_ref())
    }

    /// The initial state (x(0), logic(0)); with sampled-data control the first sample is taken
    /// at t = 0.
    pub fn initial<const N: usize>(&self) -> (State<N>, Logic)
    where
        L: FlowLaw<N>,
    {
        let s = &self.setting;
        let x0 = self.law.initial_state(&self.start, s);
        let mut logic = Logic::initial_at(0.0, self.q0, &s.sensor, &self.start, &s.obstacles);
        logic.held = s.sampling.map(|sm| s.sample(&sm, 0, &self.start));
        self.hold_command(0.0, &x0, &mut logic);
        (x0, logic)
    }

    /// With sampled-data control, the command the vehicle holds from the jump at t: the law's,
    /// from the state at t and J_q as the controller holds it (docs/model.md (6.10)).
    fn hold_command<const N: usize>(&self, t: f64, x: &State<N>, logic: &mut Logic)
    where
        L: FlowLaw<N>,
    {
        if let Some(mut h) = logic.held {
            let jq = self.setting.held_localization(&h, logic.q, logic);
            h.u = self.law.command(t, x, jq, &self.setting);
            logic.held = Some(h);
        }
    }
}

/// Simulates `ctrl` under `sim`, streams the solution to `obs`, and returns the outcome of
/// docs/model.md §7 with the solution's end. Fails before anything runs if `sim` or `params` is
/// invalid, an obstacle leaves the plane of [`crate::MAX_POSITION`] within the horizon, or the
/// run's planned work is more than `sim.max_steps` ([`Work`]).
pub fn run<const N: usize, L, O>(
    ctrl: &HybridController<L>,
    sim: &SimConfig,
    params: &OutcomeParams,
    obs: &mut O,
) -> Result<(Outcome, Solution<N, Logic>), ParamError>
where
    L: FlowLaw<N>,
    O: Observer<N, Logic, JumpKind>,
{
    params.validate().map_err(|e| e.within("outcome"))?;
    ctrl.setting.validate_until(sim.t_final)?;
    ctrl.work(sim).check(sim)?;
    let (x0, d0) = ctrl.initial::<N>();
    let mut outcome = OutcomeObserver::new(ctrl, sim.t_final, *params);
    let sol = simulate(ctrl, x0, d0, sim, &mut (&mut outcome, obs))?;
    Ok((outcome.finish(&sol), sol))
}

/// One run of a lockstep batch ([`run_lockstep`]): what [`run`] takes.
pub struct LockstepRun<'a, L, O> {
    /// The controller.
    pub ctrl: &'a HybridController<L>,
    /// The simulation configuration (RK4).
    pub sim: &'a SimConfig,
    /// How the outcome is judged.
    pub params: OutcomeParams,
    /// The run's own observer.
    pub obs: O,
}

/// What [`run_lockstep`] hands back for each run: what [`run`] returns, and the run's observer.
pub type LockstepResult<const N: usize, O> = Result<(Outcome, Solution<N, Logic>, O), ParamError>;

/// Simulates `runs` in lockstep, K lanes at a time (docs/model.md §1.4), and hands each run's
/// result to `done` with its index as it ends. Each result is the one [`run`] gives for that
/// run, to the last bit.
pub fn run_lockstep<'a, const N: usize, const K: usize, L, O, F>(
    runs: impl IntoIterator<Item = LockstepRun<'a, L, O>>,
    mut done: F,
) where
    L: FlowLaw<N> + 'a,
    O: Observer<N, Logic, JumpKind>,
    F: FnMut(usize, LockstepResult<N, O>),
{
    let mut jobs = Vec::new();
    let mut ids = Vec::new();
    for (id, r) in runs.into_iter().enumerate() {
        let valid = r.params.validate().map_err(|e| e.within("outcome"));
        if let Err(e) = valid.and_then(|()| r.ctrl.setting.validate_until(r.sim.t_final)) {
            done(id, Err(e));
            continue;
        }
        if let Err(e) = r.ctrl.work(r.sim).check(r.sim) {
            done(id, Err(e));
            continue;
        }
        let (x0, d0) = r.ctrl.initial::<N>();
        let outcome = OutcomeObserver::new(r.ctrl, r.sim.t_final, r.params);
        ids.push(id);
        jobs.push(hybrid_core::Job {
            sys: r.ctrl,
            x0,
            d0,
            cfg: r.sim,
            obs: (outcome, r.obs),
        });
    }
    hybrid_core::simulate_lockstep::<N, K, _, _, _>(jobs, |i, r| {
        done(
            ids[i],
            r.map(|(sol, (outcome, obs))| (outcome.finish(&sol), sol, obs)),
        )
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point above the axis in front of the obstacle at (1, 0), mode 1 (below) with the
    /// obstacle stored: J_1 is about 3 % above J_2, past the default band of (4.4).
    fn above_the_axis(band: f64) -> (Setting, Vec2, Logic) {
        let mut s = Setting::new(
            Signal::default(),
            vec![Obstacle::fixed(Vec2::new(1.0, 0.0), 0.1)],
        );
        s.hysteresis.band = band;
        let logic = Logic {
            held: None,
            q: Mode::Below,
            stored: Some(ObstacleId(0)),
            c: 0.1,
        };
        (s, Vec2::new(0.75, 0.01), logic)
    }

    #[test]
    fn an_absolute_band_widens_both_thresholds() {
        let (s, x, logic) = above_the_axis(0.0);
        let (j1, j2) = (
            s.localization(0.0, &x, Mode::Below, &logic),
            s.localization(0.0, &x, Mode::Above, &logic),
        );
        assert!(j1 > 1.01 * j2 && j1 < 1.1 * j2, "J_1 {j1}, J_2 {j2}");
        let sets = s.sets(0.0, &x, &logic);
        assert!(sets.jump && sets.flow);
        assert_eq!(s.jump_kind(0.0, &x, &logic), Some(JumpKind::D2));
        // (4.6): with beta = 1 the switch needs J_1 >= 1.01 J_2 + 1, which it is not.
        let (s, x, logic) = above_the_axis(1.0);
        let sets = s.sets(0.0, &x, &logic);
        assert!(!sets.jump && sets.flow);
        assert_eq!(s.jump_kind(0.0, &x, &logic), None);
    }
}

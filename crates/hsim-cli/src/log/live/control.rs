//! What Foxglove asks of playback and of the parameters, shared by the server's callbacks, the
//! pacing of [`super::LiveSink`] and the session (docs/foxglove.md, "Playback and parameters").

use super::Speed;
use foxglove::websocket::{
    AnyClient, ChannelView, Client, GetParametersResponder, Parameter, ParameterHandler,
    ParameterValue, PlaybackCommand, PlaybackControlRequest, PlaybackState, PlaybackStatus,
    ServerListener, SetParametersResponder,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::Instant;

/// The scenario's keys as parameters of Foxglove's Parameters panel.
pub trait Tunable: Send + Sync + 'static {
    /// Every parameter, with the value the next run will use.
    fn parameters(&self) -> Vec<Parameter>;
    /// Sets `name` to `value` for the next run, or says why not in the loader's words (then
    /// nothing changes).
    fn set(&self, name: &str, value: &ParameterValue) -> Result<(), String>;
}

/// What Foxglove asked that the current run cannot give: the session runs again.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Request {
    /// Run again from t = 0 and serve from simulated time `from` (ns) on: a seek back, a seek
    /// or a play after the end.
    Rerun {
        /// Where the stream continues.
        from: u64,
    },
    /// Parameters changed: run the new scenario from t = 0, its panels afresh.
    Retuned,
}

/// Playback as Foxglove set it, shared by the server's callbacks and the pacing.
pub(super) struct Playback {
    pub(super) paused: bool,
    pub(super) speed: Speed,
    /// Simulated time (ns) of the latest /state served.
    pub(super) now: u64,
    /// The wall instant and the simulated time that pacing counts from.
    pub(super) anchor: (Instant, u64),
    /// A seek the pacing has not taken yet.
    pub(super) seek: Option<u64>,
    /// Where the next run's stream starts (ns): what lies before is simulated, not sent.
    pub(super) skip: u64,
    /// What the session is to do once the current run has stopped.
    pub(super) request: Option<Request>,
    /// The run played to its end.
    pub(super) ended: bool,
}

impl Playback {
    /// The state Foxglove's playback bar shows.
    pub(super) fn state(&self, did_seek: bool) -> PlaybackState {
        let status = match (self.ended && self.seek.is_none(), self.paused) {
            (true, _) => PlaybackStatus::Ended,
            (false, true) => PlaybackStatus::Paused,
            (false, false) => PlaybackStatus::Playing,
        };
        PlaybackState {
            status,
            current_time: self.seek.unwrap_or(self.now),
            playback_speed: self.speed.get() as f32,
            did_seek,
            request_id: None,
        }
    }

    /// Pacing counts from now and the latest time served.
    pub(super) fn reanchor(&mut self) {
        self.anchor = (Instant::now(), self.now);
    }
}

/// The playback state and the flags that the run and the session watch.
pub struct Control {
    pub(super) playback: Mutex<Playback>,
    pub(super) changed: Condvar,
    /// Set when the current run is to stop because a [`Request`] came; its observer ends it.
    pub(super) abandon: AtomicBool,
    pub(super) subscribed: AtomicBool,
    /// The end of the time range (ns).
    pub(super) end: u64,
}

impl Control {
    pub(super) fn new(speed: Speed, end: u64) -> Self {
        Self {
            playback: Mutex::new(Playback {
                paused: false,
                speed,
                now: 0,
                anchor: (Instant::now(), 0),
                seek: None,
                skip: 0,
                request: None,
                ended: false,
            }),
            changed: Condvar::new(),
            abandon: AtomicBool::new(false),
            subscribed: AtomicBool::new(false),
            end,
        }
    }

    /// Set while the current run is to stop: for the run's observer to look at.
    pub fn abandoned(&self) -> &AtomicBool {
        &self.abandon
    }

    pub(super) fn lock(&self) -> MutexGuard<'_, Playback> {
        // The state stays consistent under every panic of a holder (each change is one store).
        self.playback.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Asks the session for `r` and stops the current run.
    pub(super) fn ask(&self, g: &mut Playback, r: Request) {
        // New parameters rerun from t = 0 anyway; a seek does not undo them.
        if g.request != Some(Request::Retuned) {
            g.request = Some(r);
        }
        self.abandon.store(true, Ordering::SeqCst);
        self.changed.notify_all();
    }

    /// Play, pause, a speed and a seek from Foxglove's playback bar.
    fn on_request(&self, req: &PlaybackControlRequest) -> PlaybackState {
        let mut g = self.lock();
        if let Ok(speed) = Speed::new(f64::from(req.playback_speed)) {
            if speed != g.speed {
                g.speed = speed;
                g.reanchor();
            }
        }
        match req.playback_command {
            PlaybackCommand::Pause => g.paused = true,
            PlaybackCommand::Play if g.paused => {
                g.paused = false;
                g.reanchor();
            }
            PlaybackCommand::Play => {}
        }
        let seek = req.seek_time.map(|t| t.min(self.end));
        match (seek, g.ended, req.playback_command) {
            (Some(t), _, _) => g.seek = Some(t),
            // Play at the end plays the run again.
            (None, true, PlaybackCommand::Play) => g.seek = Some(0),
            (None, _, _) => {}
        }
        self.changed.notify_all();
        g.state(seek.is_some())
    }
}

/// The server's callbacks: the first subscription, and the playback requests.
pub(super) struct Listener(pub(super) Arc<Control>);

impl ServerListener for Listener {
    fn on_subscribe(&self, _client: Client, _channel: ChannelView) {
        self.0.subscribed.store(true, Ordering::SeqCst);
    }

    fn on_playback_control_request(&self, req: PlaybackControlRequest) -> Option<PlaybackState> {
        Some(self.0.on_request(&req))
    }
}

/// Foxglove's Parameters panel: reads the [`Tunable`]; a value it takes reruns the scenario, a
/// value it refuses goes back to the client as an error status and changes nothing.
pub(super) struct Parameters {
    pub(super) control: Arc<Control>,
    pub(super) tunable: Arc<dyn Tunable>,
}

impl Parameters {
    /// The current values of `names` (every parameter when empty).
    fn values(&self, names: &[String]) -> Vec<Parameter> {
        let all = self.tunable.parameters();
        if names.is_empty() {
            return all;
        }
        all.into_iter()
            .filter(|p| names.contains(&p.name))
            .collect()
    }
}

impl ParameterHandler for Parameters {
    fn get(
        &self,
        _client: AnyClient,
        names: Vec<String>,
        _request_id: Option<String>,
        responder: GetParametersResponder,
    ) {
        responder.respond(self.values(&names));
    }

    fn set(
        &self,
        client: AnyClient,
        parameters: Vec<Parameter>,
        _request_id: Option<String>,
        responder: SetParametersResponder,
    ) {
        let mut changed = false;
        for p in &parameters {
            let Some(value) = &p.value else { continue };
            match self.tunable.set(&p.name, value) {
                Ok(()) => changed = true,
                Err(m) => client.send_error(format!("{m} (refused; the run goes on)")),
            }
        }
        if changed {
            let mut g = self.control.lock();
            self.control.ask(&mut g, Request::Retuned);
        }
        let names: Vec<String> = parameters.into_iter().map(|p| p.name).collect();
        responder.respond(self.values(&names));
    }
}

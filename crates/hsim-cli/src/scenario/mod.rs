//! Scenario files: TOML in, a validated [`Scenario`] out (docs/scenario-format.md lists every
//! key, its unit, default and range). The parameters are checked by the library types
//! themselves; this module adds the file, line and key to their errors.

mod controller;
mod file;
mod integrator;
mod locate;
pub mod space;
mod space_des;

pub use controller::Controller;
pub use file::{
    ControllerKind, ControllerTable, IntegratorTable, LogCompression, LogSpec, Method,
    PriorityRule, ScenarioFile, VehicleKind, VehicleTable,
};
pub use locate::{toml_error, Locator};
pub use space::{Controller3, Dimension, Space, SpaceFile};

use crate::Error;
use controllers::{Mode, OutcomeParams, ParamError, PhaseNoise, Sampling, Setting, Vec2, Work};
use hybrid_core::SimConfig;
use std::path::{Path, PathBuf};

/// A validated scenario, ready to run.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Run name: the output is `<name>.mcap`.
    pub name: String,
    /// The file it came from (for a sweep's run: the base scenario).
    pub path: PathBuf,
    /// The scenario as given, attached to the log.
    pub source: Source,
    /// What runs: a vehicle in the plane or in space, with its setting.
    pub system: System,
    /// Engine settings.
    pub sim: SimConfig,
    /// Outcome settings.
    pub outcome: OutcomeParams,
    /// Log settings.
    pub log: LogSpec,
}

/// What a scenario runs: in the plane (docs/model.md §1-§9) or in space (§10).
#[derive(Debug, Clone)]
pub enum System {
    /// Points [x, y].
    Plane(Box<Plane>),
    /// Points [x, y, z].
    Space(Box<Space>),
}

/// A scenario in the plane, validated.
#[derive(Debug, Clone)]
pub struct Plane {
    /// The controller and its gains.
    pub controller: Controller,
    /// Environment, sensing, barrier, hysteresis and perturbation.
    pub setting: Setting,
    /// Start position x0.
    pub start: Vec2,
    /// Initial mode.
    pub q0: Mode,
    /// Every parameter with its default filled in: recorded in the log's metadata.
    pub resolved: ScenarioFile,
}

impl Scenario {
    /// The scenario in the plane (None in space).
    pub fn plane(&self) -> Option<&Plane> {
        match &self.system {
            System::Plane(p) => Some(p),
            System::Space(_) => None,
        }
    }

    /// The scenario in space (None in the plane).
    pub fn space(&self) -> Option<&Space> {
        match &self.system {
            System::Space(s) => Some(s),
            System::Plane(_) => None,
        }
    }

    /// Every parameter with its default filled in, as JSON (the log's metadata `parameters`).
    pub fn resolved_json(&self) -> serde_json::Result<String> {
        match &self.system {
            System::Plane(p) => serde_json::to_string(&p.resolved),
            System::Space(s) => serde_json::to_string(&s.resolved),
        }
    }

    /// Every parameter with its default filled in, as a TOML table.
    pub fn resolved_table(&self) -> Result<toml::Table, toml::ser::Error> {
        match &self.system {
            System::Plane(p) => toml::Table::try_from(&p.resolved),
            System::Space(s) => toml::Table::try_from(&s.resolved),
        }
    }
}

/// The text of a scenario as it was given.
#[derive(Debug, Clone)]
pub enum Source {
    /// A file's own text.
    Text(String),
    /// A table built by a sweep (written out as TOML only when a log needs it).
    Table(toml::Table),
}

impl Source {
    /// The scenario as TOML text.
    pub fn text(&self) -> String {
        match self {
            Source::Text(t) => t.clone(),
            Source::Table(t) => toml::to_string(t).unwrap_or_default(),
        }
    }
}

impl Scenario {
    /// This scenario with the dotted `key` (`perturbation.epsilon`, `obstacles[1].center`) set
    /// to `value`, as a sweep sets a key: into the table of the scenario as given, validated by
    /// the loader. Errors name the file and the key.
    pub fn with_key(&self, key: &str, value: toml::Value) -> Result<Scenario, Error> {
        let mut table = match &self.source {
            Source::Table(t) => t.clone(),
            Source::Text(text) => {
                toml::from_str(text).map_err(|e| toml_error(&self.path, text, &e))?
            }
        };
        crate::keys::set(&mut table, key, value)
            .map_err(|m| Error::invalid(&self.path, 0, key, m))?;
        from_table(table, &self.path).map_err(|e| Error::invalid(&self.path, 0, e.field, e.reason))
    }
}

/// Longest run name: the log's temporary name `.<name>.mcap.tmp` must fit a file name.
pub const MAX_NAME_LEN: usize = 200;

/// Most obstacles in one scenario.
pub const MAX_OBSTACLES: usize = 10_000;

/// Largest scenario file read (bytes): a scenario is a few kilobytes.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// Reads a file of at most [`MAX_FILE_BYTES`] as text.
pub fn read_text(path: &Path) -> Result<String, Error> {
    let meta = std::fs::metadata(path).map_err(|e| Error::read(path, e))?;
    if !meta.is_file() {
        return Err(Error::invalid(path, 0, "", "not a regular file"));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(Error::invalid(
            path,
            0,
            "",
            format!(
                "{} bytes is more than a scenario or sweep file may have ({MAX_FILE_BYTES})",
                meta.len()
            ),
        ));
    }
    std::fs::read_to_string(path).map_err(|e| Error::read(path, e))
}

/// Reads, parses and validates a scenario file.
pub fn load(path: &Path) -> Result<Scenario, Error> {
    let text = read_text(path)?;
    parse(path, &text)
}

/// Parses and validates scenario text; `path` names it in errors and gives the default name.
pub fn parse(path: &Path, text: &str) -> Result<Scenario, Error> {
    let loc = Locator::new(path, text);
    let located = |e: ParamError| loc.error(&e.field, e.reason);
    let source = Source::Text(text.to_string());
    // A text that is no TOML table (a syntax error, an integer beyond i64 that a u64 key
    // takes) is read as in the plane, whose reader reports it as before.
    let dimension = match toml::from_str::<toml::Table>(text) {
        Ok(table) => space::dimension(&table)
            .and_then(|d| space_only(&table, d))
            .map_err(located)?,
        Err(_) => Dimension::Plane,
    };
    match dimension {
        Dimension::Plane => {
            let file: ScenarioFile = reading_files_beside(path, || toml::from_str(text))
                .map_err(|e| toml_error(path, text, &e))?;
            build(file, path, source).map_err(located)
        }
        Dimension::Space => {
            let file: SpaceFile = toml::from_str(text).map_err(|e| toml_error(path, text, &e))?;
            build_space(file, path, source).map_err(located)
        }
    }
}

/// Validates a scenario given as a TOML table (a sweep's run): errors name the key only.
pub fn from_table(table: toml::Table, origin: &Path) -> Result<Scenario, ParamError> {
    if space_only(&table, space::dimension(&table)?)? == Dimension::Space {
        let file: SpaceFile = match toml::Value::Table(table.clone()).try_into() {
            Ok(f) => f,
            Err(e) => return Err(type_error::<SpaceFile>(&table, &e)),
        };
        return build_space(file, origin, Source::Table(table));
    }
    let read = || toml::Value::Table(table.clone()).try_into();
    let file: ScenarioFile = match reading_files_beside(origin, read) {
        Ok(f) => f,
        Err(e) => return Err(type_error::<ScenarioFile>(&table, &e)),
    };
    build(file, origin, Source::Table(table))
}

/// `dimension` itself, after refusing in space the keys of the plane only.
fn space_only(table: &toml::Table, dimension: Dimension) -> Result<Dimension, ParamError> {
    if dimension == Dimension::Space {
        space::plane_only_motion(table)?;
    }
    Ok(dimension)
}

/// `read` with the files a scenario names (a grid signal's) taken beside the scenario `path`.
fn reading_files_beside<T>(path: &Path, read: impl FnOnce() -> T) -> T {
    let dir = path.parent().unwrap_or(Path::new(""));
    controllers::signal::reading_files_from(dir, read)
}

/// The type error `e` of `table`, with the key it is at: a table's own errors carry no place,
/// so the table is read again as text, whose errors do.
fn type_error<F: serde::de::DeserializeOwned>(
    table: &toml::Table,
    e: &toml::de::Error,
) -> ParamError {
    let message = e.message().trim().to_string();
    let Ok(text) = toml::to_string(table) else {
        return ParamError::new("", message);
    };
    match toml::from_str::<F>(&text) {
        Err(e) => match toml_error(Path::new(""), &text, &e) {
            Error::Invalid { at, message } => ParamError::new(at.key, message),
            other => ParamError::new("", other.to_string()),
        },
        Ok(_) => ParamError::new("", message),
    }
}

/// The run name: given, or the file's stem; a plain file name.
fn run_name(given: Option<&String>, path: &Path) -> Result<String, ParamError> {
    let name = match given {
        Some(n) => n.clone(),
        None => path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "run".into()),
    };
    let plain = name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if name.is_empty() || !plain || name.starts_with('.') {
        return Err(ParamError::new(
            "name",
            format!("must be a file name of letters, digits, '_', '-' or '.' (got {name:?})"),
        ));
    }
    if name.len() > MAX_NAME_LEN {
        return Err(ParamError::new(
            "name",
            format!("is {} characters long; at most {MAX_NAME_LEN}", name.len()),
        ));
    }
    Ok(name)
}

/// The run's steps and samples within `integrator.max_steps` ([`Work`]); the error gives the
/// log's size too.
fn check_work(
    sampling: Option<&Sampling>,
    log: &LogSpec,
    sim: &SimConfig,
) -> Result<(), ParamError> {
    let work = Work::plan(sim, sampling);
    work.check(sim).map_err(|e| {
        let log_mb = log_samples(log, sim) * LOG_SAMPLE_BYTES * 1e-6;
        let log = format!("a log of about {log_mb:.3e} MB at log.rate = {}", log.rate);
        ParamError::new(e.field, format!("{} ({log})", e.reason))
    })
}

/// Most samples a log may hold: about 12.5 GB.
pub const MAX_LOG_SAMPLES: f64 = 1e8;

/// The size of a logged sample, bytes: /state and /tf, compressed.
const LOG_SAMPLE_BYTES: f64 = 125.0;

/// The samples a log holds: `t_final` x `log.rate`, at most one a step.
fn log_samples(log: &LogSpec, sim: &SimConfig) -> f64 {
    (sim.t_final * log.rate).min(sim.planned_steps())
}

/// A positive rate, and a log of at most [`MAX_LOG_SAMPLES`] samples (at most one per step).
fn check_log(log: &LogSpec, sim: &SimConfig) -> Result<(), ParamError> {
    hybrid_core::param::positive("log.rate", log.rate)?;
    let samples = log_samples(log, sim);
    if samples > MAX_LOG_SAMPLES {
        let m = format!(
            "gives a log of about {samples:.3e} samples ({:.3e} GB) over t_final = {} s; at most \
             {MAX_LOG_SAMPLES:e}: lower log.rate",
            samples * LOG_SAMPLE_BYTES * 1e-9,
            sim.t_final
        );
        return Err(ParamError::new("log.rate", m));
    }
    Ok(())
}

/// Checks every table of `file` and builds the scenario.
fn build(mut file: ScenarioFile, path: &Path, source: Source) -> Result<Scenario, ParamError> {
    let name = run_name(file.name.as_ref(), path)?;
    hybrid_core::param::positive("t_final", file.t_final)?;
    let v = &file.vehicle;
    hybrid_core::param::finite("vehicle.start", v.start.as_slice())?;
    if file.obstacles.len() > MAX_OBSTACLES {
        let m = format!(
            "{} obstacles; at most {MAX_OBSTACLES}",
            file.obstacles.len()
        );
        return Err(ParamError::new("obstacles", m));
    }
    let gains = controller::Gains::parse(v.kind, &file.controller)?;
    let mut sim = integrator::build(&file.integrator, file.t_final, gains.omega())?;
    // j_max bounds the logic's jumps; a sampled controller's samples come on top of it.
    if let Some(s) = &file.sampling {
        s.validate().map_err(|e| e.within("sampling"))?;
        let samples = (s.rate * file.t_final).ceil();
        if samples.is_finite() && samples < 1e15 {
            sim.j_max = sim.j_max.saturating_add(samples as u64 + 1);
        }
    }
    check_work(file.sampling.as_ref(), &file.log, &sim)?;
    let controller = gains.law(&sim.integrator, v.heading)?;
    let controller = match &file.dither {
        None => controller,
        Some(d)
            if d.phase_noise > 0.0
                && (file.sampling.is_some() || v.limits()? != Default::default()) =>
        {
            return Err(ParamError::new(
                "dither.phase_noise",
                "a stochastic dither runs in continuous time without vehicle limits: not with \
                 [sampling], vehicle.max_speed or vehicle.max_turn_rate",
            ));
        }
        Some(d) => {
            // The Brownian path on the RK4 grid (for dopri5, 32 points a dither period).
            let dt = match sim.integrator {
                hybrid_core::Integrator::Rk4 { h } => h,
                _ => std::f64::consts::TAU / gains.omega().unwrap_or(1.0) / 32.0,
            };
            let noise = PhaseNoise::new(d.phase_noise, d.seed, file.t_final, dt)
                .map_err(|e| e.within("dither"))?;
            controller.with_phase_noise(noise)?
        }
    };
    let setting = Setting {
        signal: file.signal.clone(),
        obstacles: file.obstacles.clone(),
        sensor: file.sensor,
        hysteresis: file.hysteresis,
        barrier: file.barrier,
        perturbation: file.perturbation.clone(),
        localization: gains.localization,
        limits: v.limits()?,
        sampling: file.sampling,
    };
    setting.validate()?;
    setting.validate_until(file.t_final)?;
    setting.validate_start(&v.start)?;
    if let Controller::Des(p, _) = &controller {
        p.validate_setting(&setting)
            .map_err(|e| e.within("controller"))?;
    }
    file.outcome.validate().map_err(|e| e.within("outcome"))?;
    check_log(&file.log, &sim)?;
    let (start, q0) = (v.start, gains.q0);
    file.name = Some(name.clone());
    file.controller = gains.resolved;
    let (outcome, log) = (file.outcome, file.log);
    let plane = Plane {
        controller,
        setting,
        start,
        q0,
        resolved: file,
    };
    Ok(Scenario {
        name,
        path: path.to_path_buf(),
        source,
        system: System::Plane(Box::new(plane)),
        sim,
        outcome,
        log,
    })
}

/// Checks a scenario file in space and builds the scenario (docs/model.md §10).
fn build_space(mut file: SpaceFile, path: &Path, source: Source) -> Result<Scenario, ParamError> {
    let name = run_name(file.name.as_ref(), path)?;
    hybrid_core::param::positive("t_final", file.t_final)?;
    if file.obstacles.len() > MAX_OBSTACLES {
        let m = format!(
            "{} obstacles; at most {MAX_OBSTACLES}",
            file.obstacles.len()
        );
        return Err(ParamError::new("obstacles", m));
    }
    file.name = Some(name.clone());
    let (outcome, log) = (file.outcome, file.log);
    let (space, sim) = space::build(file, integrator::build)?;
    check_work(None, &log, &sim)?;
    check_log(&log, &sim)?;
    Ok(Scenario {
        name,
        path: path.to_path_buf(),
        source,
        system: System::Space(Box::new(space)),
        sim,
        outcome,
        log,
    })
}

#[cfg(test)]
mod tests;

//! `hsim run --live`: one scenario served to Foxglove run after run (docs/foxglove.md, "Playback
//! and parameters"). The scenario as given runs first. A parameter set in Foxglove's Parameters
//! panel is validated as the loader validates a file ([`Tuner`]) and reruns the scenario with
//! it. Seeks are served from the run's messages in memory; a seek to before what memory keeps
//! runs the scenario again from t = 0 and sends from the seek's time on (runs are
//! deterministic: the rerun is the same run). A log, if asked for, is the log of the latest run
//! that played to its end.

use crate::log::live::{LiveOptions, LiveView, Request, Tunable};
use crate::log::nanos;
use crate::runner::{run_scenario, RunOptions, RunReport};
use crate::scenario::Scenario;
use crate::Error;
use controllers::Status;
use foxglove::websocket::{Parameter, ParameterValue};
use indicatif::ProgressBar;
use std::path::Path;
use std::sync::{Arc, Mutex};

/// Runs `sc` live as `opts` says, with its log in `out_dir` (when given), until a run ends and
/// nothing more is asked (or, with `opts.stay`, until SIGINT or SIGTERM). `on_end` gets each
/// run that played to its end. Returns whether any did.
pub fn run_live(
    sc: &Scenario,
    opts: LiveOptions,
    out_dir: Option<&Path>,
    bar: Option<&ProgressBar>,
    mut on_end: impl FnMut(&RunReport) -> Result<(), Error>,
) -> Result<bool, Error> {
    let tuner = Arc::new(Tuner::new(sc)?);
    let live_error = |source| Error::Live {
        port: opts.port,
        source,
    };
    let view = LiveView::start(opts, nanos(sc.sim.t_final), tuner.clone()).map_err(live_error)?;
    let mut current = sc.clone();
    let mut from = 0;
    let mut any = false;
    loop {
        view.begin(from);
        let run = RunOptions {
            out_dir,
            bar,
            stop: opts.stop,
            live: Some(&view),
            trajectory: false,
        };
        let report = run_scenario(&current, run)?;
        let ended = report.outcome.status != Status::Cancelled;
        if ended {
            any = true;
            on_end(&report)?;
        }
        match view.next(ended.then(|| nanos(report.outcome.t_end))) {
            Some(Request::Rerun { from: t }) => from = t,
            Some(Request::Retuned) => {
                current = tuner.next_scenario();
                from = 0;
                view.retuned();
            }
            None => break,
        }
    }
    view.stop();
    Ok(any)
}

/// The sections whose keys are parameters: the ones a sweep sets. The horizon (the timeline's
/// range), the integrator and the log are not.
const TUNABLE: [&str; 11] = [
    "vehicle",
    "controller",
    "signal",
    "obstacles",
    "sensor",
    "hysteresis",
    "barrier",
    "perturbation",
    "dither",
    "sampling",
    "outcome",
];

/// The scenario's numeric and boolean keys as Foxglove parameters, by their dotted names
/// (`perturbation.epsilon`, `obstacles[1].center`), with the values of the next run; a value is
/// set into the scenario as a sweep sets it and validated by the loader ([`Scenario::with_key`]).
pub struct Tuner {
    /// The scenario of the next run: the one given, with the values set since.
    next: Mutex<Scenario>,
}

impl Tuner {
    /// The parameters of `sc`.
    pub fn new(sc: &Scenario) -> Result<Self, Error> {
        Ok(Self {
            next: Mutex::new(sc.clone()),
        })
    }

    /// The scenario with every value set so far.
    pub fn next_scenario(&self) -> Scenario {
        self.lock().clone()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Scenario> {
        // Each change replaces the whole scenario at once: it is whole after any panic.
        self.next.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The parameters' names and values, in the order of the resolved scenario.
    pub fn values(&self) -> Vec<(String, toml::Value)> {
        let resolved = self.lock().resolved_table();
        let mut out = Vec::new();
        if let Ok(t) = resolved {
            for (k, v) in t.iter().filter(|(k, _)| TUNABLE.contains(&k.as_str())) {
                leaves(k, v, &mut out);
            }
        }
        out
    }
}

/// The numeric, numeric-array and boolean leaves of `v`, named from `path`.
fn leaves(path: &str, v: &toml::Value, out: &mut Vec<(String, toml::Value)>) {
    use toml::Value as V;
    match v {
        V::Integer(_) | V::Float(_) | V::Boolean(_) => out.push((path.to_string(), v.clone())),
        V::Array(a) if !a.is_empty() && a.iter().all(|x| x.is_integer() || x.is_float()) => {
            out.push((path.to_string(), v.clone()))
        }
        V::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                leaves(&format!("{path}[{i}]"), x, out);
            }
        }
        V::Table(t) => {
            for (k, x) in t {
                leaves(&format!("{path}.{k}"), x, out);
            }
        }
        V::String(_) | V::Datetime(_) => {}
    }
}

/// A TOML value as a Foxglove parameter.
fn parameter(name: &str, v: &toml::Value) -> Parameter {
    match v {
        toml::Value::Integer(i) => Parameter::integer(name, *i),
        toml::Value::Boolean(b) => Parameter::bool(name, *b),
        toml::Value::Array(a) => {
            Parameter::float64_array(name, a.iter().filter_map(number).collect::<Vec<_>>())
        }
        _ => Parameter::float64(name, number(v).unwrap_or(f64::NAN)),
    }
}

fn number(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// A value from Foxglove as TOML, in the type of the key's current value `like` where it
/// fits (Foxglove sends whole floats as integers and back); the loader judges the rest.
fn to_toml(v: &ParameterValue, like: &toml::Value) -> Result<toml::Value, String> {
    use toml::Value as V;
    Ok(match (v, like) {
        (ParameterValue::Integer(i), V::Float(_)) => V::Float(*i as f64),
        (ParameterValue::Integer(i), _) => V::Integer(*i),
        (ParameterValue::Float64(f), V::Integer(_)) if f.fract() == 0.0 && f.abs() < 9e15 => {
            V::Integer(*f as i64)
        }
        (ParameterValue::Float64(f), _) => V::Float(*f),
        (ParameterValue::Bool(b), _) => V::Boolean(*b),
        (ParameterValue::String(s), _) => V::String(s.clone()),
        (ParameterValue::Array(a), V::Array(l)) => V::Array(
            a.iter()
                .enumerate()
                .map(|(i, x)| to_toml(x, l.get(i).unwrap_or(&V::Float(0.0))))
                .collect::<Result<_, _>>()?,
        ),
        (ParameterValue::Array(a), _) => V::Array(
            a.iter()
                .map(|x| to_toml(x, &V::Float(0.0)))
                .collect::<Result<_, _>>()?,
        ),
        (ParameterValue::Dict(_), _) => return Err("a table is not a value of this key".into()),
    })
}

impl Tunable for Tuner {
    fn parameters(&self) -> Vec<Parameter> {
        self.values().iter().map(|(k, v)| parameter(k, v)).collect()
    }

    fn set(&self, name: &str, value: &ParameterValue) -> Result<(), String> {
        let values = self.values();
        let Some((_, like)) = values.iter().find(|(k, _)| k == name) else {
            return Err(format!("`{name}` is not a parameter of this scenario"));
        };
        let v = to_toml(value, like)?;
        let mut next = self.lock();
        // A message the loader gives, naming the file and key, as `hsim run` would.
        *next = next.with_key(name, v).map_err(|e| e.to_string())?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tuner() -> Tuner {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/pm_two_obstacles.toml");
        Tuner::new(&crate::scenario::load(&path).unwrap()).unwrap()
    }

    #[test]
    fn the_parameters_are_the_keys_a_sweep_sets_with_their_values() {
        let t = tuner();
        let v = t.values();
        let get = |k: &str| v.iter().find(|(n, _)| n == k).map(|(_, x)| x.clone());
        assert_eq!(get("perturbation.epsilon"), Some(toml::Value::Float(0.0)));
        assert_eq!(get("controller.k"), Some(toml::Value::Float(0.002)));
        assert_eq!(get("sensor.c0"), Some(toml::Value::Float(0.1)));
        assert_eq!(get("hysteresis.mu"), Some(toml::Value::Float(1.1)));
        let start = get("vehicle.start").unwrap();
        assert_eq!(start.as_array().unwrap().len(), 2);
        assert!(get("signal.target").is_some());
        assert!(get("obstacles[1].radius").is_some());
        assert!(get("t_final").is_none() && get("log.rate").is_none());
    }

    #[test]
    fn a_value_the_loader_takes_changes_the_next_run_and_one_it_refuses_changes_nothing() {
        let t = tuner();
        t.set("perturbation.epsilon", &ParameterValue::Float64(0.25))
            .unwrap();
        assert_eq!(
            t.next_scenario()
                .plane()
                .unwrap()
                .resolved
                .perturbation
                .epsilon,
            0.25
        );
        // Foxglove sends a whole float as an integer.
        t.set("perturbation.epsilon", &ParameterValue::Integer(1))
            .unwrap();
        assert_eq!(
            t.next_scenario()
                .plane()
                .unwrap()
                .resolved
                .perturbation
                .epsilon,
            1.0
        );
        let e = t
            .set("sensor.eta", &ParameterValue::Float64(1.5))
            .unwrap_err();
        assert!(e.contains("sensor.eta"), "{e}");
        assert_eq!(t.next_scenario().plane().unwrap().resolved.sensor.eta, 0.9);
        assert_eq!(
            t.next_scenario()
                .plane()
                .unwrap()
                .resolved
                .perturbation
                .epsilon,
            1.0
        );
        let e = t
            .set("log.rate", &ParameterValue::Float64(5.0))
            .unwrap_err();
        assert!(e.contains("not a parameter"), "{e}");
        t.set(
            "vehicle.start",
            &ParameterValue::Array(vec![
                ParameterValue::Float64(-1.0),
                ParameterValue::Integer(1),
            ]),
        )
        .unwrap();
        assert_eq!(
            t.next_scenario().plane().unwrap().start,
            controllers::Vec2::new(-1.0, 1.0)
        );
    }
}

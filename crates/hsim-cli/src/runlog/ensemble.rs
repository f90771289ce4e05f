//! A sweep's runs in one file, read back (docs/foxglove.md, "A sweep's runs in one view"): the
//! source and the obstacles of /world, each run's path from `/runs/<run id>/trajectory`, and the
//! metadata records `sweep` and `runs/<run id>` (for `hsim plot`).

use controllers::Status;
use foxglove::messages::SceneUpdate;
use prost::Message;
use std::collections::BTreeMap;

/// A point of the plane (m).
pub type Point = [f64; 2];

/// A disc of the plane: its centre and radius (m).
pub type Disc = (Point, f64);

/// One run of an ensemble file.
#[derive(Debug, Clone)]
pub struct EnsembleRun {
    /// Its run id, as in the sweep's summary.
    pub id: String,
    /// Its outcome (the metadata record's `status`).
    pub status: Status,
    /// Its metadata record `runs/<run id>`: the swept keys' values and the outcome.
    pub metadata: BTreeMap<String, String>,
    /// Its path, as the line strip holds it.
    pub path: Vec<Point>,
}

/// What an ensemble file holds, read back.
#[derive(Debug, Clone)]
pub struct Ensemble {
    /// The file.
    pub file: String,
    /// The metadata record `sweep`: the sweep's name and file, the run count, the swept keys.
    pub sweep: BTreeMap<String, String>,
    /// The source, where /world puts it (none without /world).
    pub source: Option<Point>,
    /// The obstacles of /world.
    pub obstacles: Vec<Disc>,
    /// Every run, in the file's order (the summary's).
    pub runs: Vec<EnsembleRun>,
}

impl Ensemble {
    /// The sweep's name (the file's when the record has none).
    pub fn name(&self) -> &str {
        self.sweep
            .get("name")
            .map_or(self.file.as_str(), String::as_str)
    }
}

/// The run id of a topic `/runs/<run id>/trajectory`.
pub(super) fn run_of_topic(topic: &str) -> Option<&str> {
    topic
        .strip_prefix("/runs/")?
        .strip_suffix("/trajectory")
        .filter(|id| !id.is_empty())
}

/// Every point of every line of a run's SceneUpdate.
pub(super) fn path(data: &[u8]) -> Result<Vec<Point>, String> {
    let u = SceneUpdate::decode(data).map_err(|e| e.to_string())?;
    Ok(u.entities
        .iter()
        .flat_map(|e| &e.lines)
        .flat_map(|l| &l.points)
        .map(|p| [p.x, p.y])
        .collect())
}

/// The source (its sphere) and the obstacles (their discs, diameter = size x) of /world.
fn world(data: &[u8]) -> Result<(Option<Point>, Vec<Disc>), String> {
    let u = SceneUpdate::decode(data).map_err(|e| e.to_string())?;
    let at = |pose: &Option<foxglove::messages::Pose>| {
        let p = pose.as_ref().and_then(|p| p.position.as_ref());
        p.map_or([0.0, 0.0], |p| [p.x, p.y])
    };
    let source = u
        .entities
        .iter()
        .flat_map(|e| &e.spheres)
        .map(|s| at(&s.pose))
        .next();
    let obstacles = u
        .entities
        .iter()
        .flat_map(|e| &e.cylinders)
        .map(|c| (at(&c.pose), 0.5 * c.size.as_ref().map_or(0.0, |s| s.x)))
        .collect();
    Ok((source, obstacles))
}

/// A status as the metadata writes it.
fn status(text: &str) -> Option<Status> {
    serde_json::from_value(serde_json::Value::String(text.to_string())).ok()
}

/// The ensemble of `file` from what its pass collected: the `sweep` record, /world's first
/// message and each run's path with its record `runs/<run id>`. A run without its record or
/// with a status hsim does not write is an error's reason.
pub(super) fn finish(
    file: String,
    mut metadata: BTreeMap<String, BTreeMap<String, String>>,
    world_message: Option<&[u8]>,
    paths: Vec<(String, Vec<Point>)>,
) -> Result<Ensemble, String> {
    let sweep = metadata.remove("sweep").unwrap_or_default();
    let (source, obstacles) = match world_message {
        Some(data) => world(data).map_err(|e| format!("/world: {e}"))?,
        None => (None, Vec::new()),
    };
    let runs = paths
        .into_iter()
        .map(|(id, path)| {
            let name = format!("runs/{id}");
            let metadata = metadata
                .remove(&name)
                .ok_or_else(|| format!("run {id} has no metadata record `{name}`"))?;
            let text = metadata.get("status").map_or("", String::as_str);
            let status = status(text)
                .ok_or_else(|| format!("the record `{name}` has no known status ({text:?})"))?;
            Ok(EnsembleRun {
                id,
                status,
                metadata,
                path,
            })
        })
        .collect::<Result<_, String>>()?;
    Ok(Ensemble {
        file,
        sweep,
        source,
        obstacles,
        runs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_topic_names_its_run() {
        assert_eq!(run_of_topic("/runs/00ab/trajectory"), Some("00ab"));
        assert_eq!(run_of_topic("/runs//trajectory"), None);
        assert_eq!(run_of_topic("/trajectory"), None);
        assert_eq!(run_of_topic("/world"), None);
    }

    #[test]
    fn statuses_read_as_written() {
        for s in [Status::Converged, Status::NotConverged, Status::Cancelled] {
            assert_eq!(status(s.as_str()), Some(s));
        }
        assert_eq!(status("held"), None);
    }
}

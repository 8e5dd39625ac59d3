//! The views a scene asks for: a camera file (ParaView's `.pvcc`) under the flags, the
//! frames of an orbit or of a path through key cameras (a TOML file), and the time steps of
//! a series.

use std::path::{Path, PathBuf};

use crate::camera::Camera;
use crate::camera::path::{Key, along, orbit};
use crate::error::{Error, Result};
use crate::io::pvcc::{self, SavedCamera};

use super::SceneSpec;

/// Which time steps of a `.pvd` collection or a `--series` to render: one (`3`), all
/// (`"all"`) or a range with both ends included (`"0:2"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "StepText", into = "StepText")]
pub enum StepSpec {
    One(usize),
    All,
    Range(usize, usize),
}

/// A step choice as scene files write it: a number or a string.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(untagged)]
enum StepText {
    Number(usize),
    Text(String),
}

impl StepSpec {
    /// The steps chosen of `count`, checked against it.
    pub fn steps(self, count: usize) -> Result<Vec<usize>> {
        let (a, b) = match self {
            StepSpec::One(n) => (n, n),
            StepSpec::All => (0, count.saturating_sub(1)),
            StepSpec::Range(a, b) => (a, b),
        };
        if count == 0 || b >= count {
            return Err(Error::Usage(format!(
                "step {self}: the series has {count} steps (0 to {})",
                count.saturating_sub(1)
            )));
        }
        Ok((a..=b).collect())
    }

    /// Whether this asks for more than the one step a single image shows.
    pub fn is_series(self) -> bool {
        !matches!(self, StepSpec::One(_))
    }
}

impl std::fmt::Display for StepSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepSpec::One(n) => write!(f, "{n}"),
            StepSpec::All => write!(f, "all"),
            StepSpec::Range(a, b) => write!(f, "{a}:{b}"),
        }
    }
}

impl std::str::FromStr for StepSpec {
    type Err = Error;
    fn from_str(text: &str) -> Result<StepSpec> {
        let bad = || {
            Error::Usage(format!(
                "step '{text}': N, all, or A:B (from step A to step B, both included, A <= B)"
            ))
        };
        let number = |s: &str| s.trim().parse::<usize>().map_err(|_| bad());
        match text.trim() {
            "all" => Ok(StepSpec::All),
            t => match t.split_once(':') {
                Some((a, b)) => {
                    let (a, b) = (number(a)?, number(b)?);
                    if a > b {
                        return Err(bad());
                    }
                    Ok(StepSpec::Range(a, b))
                }
                None => number(t).map(StepSpec::One),
            },
        }
    }
}

impl TryFrom<StepText> for StepSpec {
    type Error = Error;
    fn try_from(text: StepText) -> Result<StepSpec> {
        match text {
            StepText::Number(n) => Ok(StepSpec::One(n)),
            StepText::Text(t) => t.parse(),
        }
    }
}

impl From<StepSpec> for StepText {
    fn from(step: StepSpec) -> StepText {
        match step {
            StepSpec::One(n) => StepText::Number(n),
            other => StepText::Text(other.to_string()),
        }
    }
}

/// A camera file's camera as scene entries.
fn camera_entries(saved: &SavedCamera) -> SceneSpec {
    SceneSpec {
        camera_position: Some(saved.position),
        focal_point: Some(saved.focal_point),
        view_up: Some(saved.view_up),
        view_angle: Some(saved.view_angle),
        parallel_projection: Some(saved.parallel_projection),
        parallel_scale: Some(saved.parallel_scale),
        ..SceneSpec::default()
    }
}

impl SceneSpec {
    /// The first option that asks for many frames (an orbit, a camera path, frames, a frame
    /// rate, a series, many steps), as the command line names it, if any.
    pub fn many_frames_option(&self) -> Option<&'static str> {
        [
            ("--orbit", self.orbit.is_some()),
            ("--camera-path", self.camera_path.is_some()),
            ("--frames", self.frames.is_some()),
            ("--fps", self.fps.is_some()),
            ("--series", self.series.is_some()),
            (
                "--step all or A:B",
                self.step.is_some_and(|s| s.is_series()),
            ),
        ]
        .into_iter()
        .find(|(_, set)| *set)
        .map(|(flag, _)| flag)
    }

    /// A scene file's entries under the flags' (`flags` override `file`), with the camera
    /// file either names (`camera`, the flags' first) between them: its camera replaces the
    /// scene file's, and the flags' camera entries replace its.
    pub fn layered(file: SceneSpec, flags: SceneSpec) -> Result<SceneSpec> {
        let camera_file = flags.camera.clone().or_else(|| file.camera.clone());
        let base = match &camera_file {
            Some(path) => file.overlaid_by(camera_entries(&pvcc::read(path)?)),
            None => file,
        };
        Ok(base.overlaid_by(flags))
    }
}

/// A key of a camera path file: a camera file, entries that override it (or the scene's
/// camera where neither sets them), and its time.
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
struct KeySpec {
    /// A ParaView camera file, relative to the path file's folder.
    camera: Option<PathBuf>,
    camera_position: Option<[f64; 3]>,
    focal_point: Option<[f64; 3]>,
    view_up: Option<[f64; 3]>,
    view_angle: Option<f64>,
    parallel_scale: Option<f64>,
    time: Option<f64>,
}

/// A camera path file: `[[key]]` tables in order.
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct PathFile {
    key: Vec<KeySpec>,
}

/// The most frames a scene may ask for (an orbit, a path, a series).
pub const MAX_FRAMES: usize = 100_000;

/// Reads a camera path file into keys, each filled from `base` where it leaves entries
/// open (a key with a camera file takes that file's camera first).
pub fn read_camera_path(path: &Path, base: &Camera) -> Result<Vec<Key>> {
    let bytes = crate::io::read_bounded(path, 16 << 20, "a camera path file")?;
    let text = String::from_utf8_lossy(&bytes);
    let file: PathFile = toml::from_str(&text).map_err(|e| {
        let place = e.span().map_or(crate::Place::File, |span| {
            crate::Place::Line(1 + text[..span.start].matches('\n').count())
        });
        Error::parse(path, place, e.message().to_string())
    })?;
    if file.key.is_empty() {
        return Err(Error::parse(
            path,
            crate::Place::File,
            "no [[key]] camera: a path needs at least one",
        ));
    }
    let folder = path.parent().unwrap_or(Path::new("."));
    let mut keys = Vec::with_capacity(file.key.len());
    for (i, k) in file.key.iter().enumerate() {
        let mut camera = *base;
        if let Some(file) = &k.camera {
            let saved = pvcc::read(&folder.join(file))?;
            camera = Camera {
                position: saved.position,
                focal_point: saved.focal_point,
                view_up: saved.view_up,
                view_angle: saved.view_angle,
                parallel_scale: saved.parallel_projection.then_some(saved.parallel_scale),
                ..camera
            };
        }
        camera.position = k.camera_position.unwrap_or(camera.position);
        camera.focal_point = k.focal_point.unwrap_or(camera.focal_point);
        camera.view_up = k.view_up.unwrap_or(camera.view_up);
        camera.view_angle = k.view_angle.unwrap_or(camera.view_angle);
        if k.parallel_scale.is_some() {
            camera.parallel_scale = k.parallel_scale;
        }
        camera
            .validate()
            .map_err(|e| Error::parse(path, crate::Place::File, format!("key {i}: {e}")))?;
        keys.push(Key {
            camera,
            time: k.time,
        });
    }
    let timed = keys.iter().filter(|k| k.time.is_some()).count();
    let increasing = keys
        .windows(2)
        .all(|w| w[0].time.zip(w[1].time).is_some_and(|(a, b)| a < b));
    if timed != 0
        && (timed != keys.len()
            || !increasing
            || keys.iter().any(|k| !k.time.is_some_and(f64::is_finite)))
    {
        return Err(Error::parse(
            path,
            crate::Place::File,
            "key times: give every key a finite time, increasing, or none",
        ));
    }
    Ok(keys)
}

/// Every frame's camera: `base` alone, an orbit of `orbit` frames, or `frames` along a
/// camera path (default 60).
pub fn frame_cameras(
    base: Camera,
    orbit_frames: Option<usize>,
    camera_path: Option<&Path>,
    frames: Option<usize>,
) -> Result<Vec<Camera>> {
    let check = |n: usize, what: &str| {
        if (1..=MAX_FRAMES).contains(&n) {
            Ok(n)
        } else {
            Err(Error::Usage(format!(
                "{what} = {n}: from 1 to {MAX_FRAMES} frames"
            )))
        }
    };
    match (orbit_frames, camera_path) {
        (Some(_), Some(_)) => Err(Error::Usage(
            "orbit and camera-path: choose one way to move the camera".into(),
        )),
        (Some(n), None) => {
            if frames.is_some() {
                return Err(Error::Usage(
                    "frames: an orbit's frame count is its own (--orbit N)".into(),
                ));
            }
            Ok(orbit(&base, check(n, "orbit")?))
        }
        (None, Some(path)) => {
            let keys = read_camera_path(path, &base)?;
            let cameras = along(&keys, check(frames.unwrap_or(60), "frames")?);
            for (i, camera) in cameras.iter().enumerate() {
                camera.validate().map_err(|e| {
                    Error::Usage(format!(
                        "{}: frame {i} between the keys: {e} (move a key off the path's line through the focal point)",
                        path.display()
                    ))
                })?;
            }
            Ok(cameras)
        }
        (None, None) => match frames {
            Some(_) => Err(Error::Usage(
                "frames: only a camera path (--camera-path) is sampled in frames".into(),
            )),
            None => Ok(vec![base]),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_read_from_flags_and_scene_files_alike() {
        for (text, toml_text, step) in [
            ("3", "step = 3", StepSpec::One(3)),
            ("all", "step = \"all\"", StepSpec::All),
            ("0:2", "step = \"0:2\"", StepSpec::Range(0, 2)),
        ] {
            assert_eq!(text.parse::<StepSpec>().unwrap(), step);
            let spec: SceneSpec = toml::from_str(toml_text).unwrap();
            assert_eq!(spec.step, Some(step));
            assert!(spec.to_toml().contains(toml_text), "{}", spec.to_toml());
        }
        assert_eq!(StepSpec::All.steps(3).unwrap(), vec![0, 1, 2]);
        assert_eq!(StepSpec::Range(1, 2).steps(3).unwrap(), vec![1, 2]);
        assert!(StepSpec::Range(1, 3).steps(3).is_err());
        assert!(StepSpec::One(0).steps(0).is_err());
        for bad in ["2:1", "x", "1:", "-1"] {
            assert!(bad.parse::<StepSpec>().is_err(), "{bad}");
        }
    }
}

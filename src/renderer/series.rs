//! A time series: the steps a scene names (of a `.pvd` collection at `step` "all" or "A:B",
//! or the files a `series` glob matches), loaded one after the other, each sharing the
//! previous step's mesh and index where its nodes and cells are the same; and the one
//! density window over all of them.

use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::io::{ArraySpec, LoadOptions, LoadReport, TimeChoice, collection, series};
use crate::scene::{MAX_FRAMES, SceneSpec, StepSpec, first_look_window};

use super::{Field, Progress};

/// One step: its file and how to read it.
#[derive(Debug, Clone)]
pub struct Step {
    /// The step's number in the series, from 0.
    pub index: usize,
    pub path: PathBuf,
    /// The `.pvd` collection's time; None for a file of a glob.
    pub time: Option<f64>,
    pub options: LoadOptions,
}

/// The steps `spec` asks for, or None for a single field (no `series`, and a `step` that
/// is one step or none).
pub fn steps(spec: &SceneSpec) -> Result<Option<Vec<Step>>> {
    let options = spec.load_options();
    if let Some(pattern) = &spec.series {
        if spec.time.is_some() {
            return Err(Error::Usage(
                "series and time: the files of a series have no times; choose them by step".into(),
            ));
        }
        let files = series::files(pattern)?;
        let chosen = spec.step.unwrap_or(StepSpec::All).steps(files.len())?;
        return Ok(Some(
            chosen
                .into_iter()
                .map(|index| Step {
                    index,
                    path: files[index].clone(),
                    time: None,
                    options,
                })
                .collect(),
        ));
    }
    let (Some(step), Some(path)) = (spec.step, &spec.field) else {
        return Ok(None);
    };
    if !step.is_series() {
        return Ok(None);
    }
    if crate::io::extension_of(path).as_deref() != Some("pvd") {
        return Err(Error::Usage(format!(
            "step {step}: {} is one file; a series is a .pvd collection or --series 'GLOB'",
            path.display()
        )));
    }
    if spec.time.is_some() {
        return Err(Error::Usage(format!(
            "step {step} and time: choose the steps by one of them"
        )));
    }
    let times = collection::timesteps(path)?;
    let chosen = step.steps(times.len())?;
    if chosen.len() > MAX_FRAMES {
        return Err(Error::Usage(format!(
            "step {step}: more than {MAX_FRAMES} steps"
        )));
    }
    Ok(Some(
        chosen
            .into_iter()
            .map(|index| Step {
                index,
                path: path.clone(),
                time: Some(times[index].0),
                options: LoadOptions {
                    time: TimeChoice::Step(index),
                    ..options
                },
            })
            .collect(),
    ))
}

impl Step {
    /// Loads the step, sharing `previous`'s mesh where the cells are the same.
    pub fn load(&self, array: &ArraySpec, previous: Option<&Field>) -> Result<(Field, LoadReport)> {
        Field::load_reusing(&self.path, array, &self.options, previous)
    }
}

/// The union of the steps' first-look windows ([`first_look_window`]): one density window
/// for the whole series. Reads every step (sharing one mesh where the cells are the same).
pub fn window(steps: &[Step], array: &ArraySpec, progress: &dyn Progress) -> Result<[f64; 2]> {
    progress.start("series: value range", steps.len() as u64);
    let mut range = [f64::INFINITY, f64::NEG_INFINITY];
    let mut previous: Option<Field> = None;
    for step in steps {
        let (field, _) = step.load(array, previous.as_ref())?;
        if let Some([lo, hi]) = first_look_window(&field) {
            range = [range[0].min(lo), range[1].max(hi)];
        }
        previous = Some(field);
        progress.advance(1);
    }
    progress.finish();
    if range[0] > range[1] {
        return Err(Error::Usage(
            "series: no step has a finite value to make a window of".into(),
        ));
    }
    Ok(range)
}

//! The scene entries pass 1 depends on, which a saved illumination keeps: a run that reads
//! the illumination takes them from it, refusing an entry it sets otherwise; the entries of
//! pass 2 (camera, size, samples, absorption along camera rays, display) stay free.

use crate::error::{Error, Result};

use super::SceneSpec;

/// Applies `$do!(field, ...)` to every pass-1 entry of a scene but the time step (which
/// `time` and `step` choose together, compared as one), then to the `$extra` fields given.
macro_rules! compared_entries {
    ($do:ident $(, $extra:ident)*) => {
        $do!(
            array,
            range,
            log,
            above,
            colormap,
            colormap_points,
            opacity,
            bands,
            clip_planes,
            clip_box,
            sigma,
            kappa,
            phase,
            lights,
            optical,
            bins,
            rays,
            estimator,
            seed,
            reflectance,
            grid_interpolation,
            samples,
            sample_interpolation,
            slab_thickness,
            nan,
            cell_data
            $(, $extra)*
        )
    };
}

/// A built-in colour map's name as ParaView writes it (names are read in any case and in
/// short forms); other colour-map entries as they are.
fn canonical_colour_map(spec: &SceneSpec) -> SceneSpec {
    let colormap = spec
        .colormap
        .as_ref()
        .map(|text| crate::io::preset::built_in(text).map_or_else(|| text.clone(), |map| map.name));
    SceneSpec {
        colormap,
        ..spec.clone()
    }
}

/// An entry as the message about it shows it: its JSON, without the photometric files'
/// checksums (a flag's light has none until the file is read).
fn shown(value: &impl serde::Serialize) -> String {
    let mut json = serde_json::to_value(value).expect("scene entries serialise");
    strip_checksums(&mut json);
    json.to_string()
}

fn strip_checksums(json: &mut serde_json::Value) {
    match json {
        serde_json::Value::Object(map) => {
            map.remove("checksum");
            map.values_mut().for_each(strip_checksums);
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(strip_checksums),
        _ => {}
    }
}

impl SceneSpec {
    /// The scene of one run: the scene file (if any), a camera file under the options, the
    /// options (`over`); with a saved illumination, the pass-1 entries it was made with.
    /// With it, whether the first look fills what is left open: always, except under a
    /// scene file that sets the window (as every printed scene does, which so keeps the
    /// plain defaults it was written with).
    pub fn of_run(
        scene_file: Option<&std::path::Path>,
        over: SceneSpec,
        illumination: Option<&std::path::Path>,
    ) -> Result<(SceneSpec, bool)> {
        let from_file = match scene_file {
            Some(path) => SceneSpec::read(path)?,
            None => SceneSpec::default(),
        };
        let first_look = scene_file.is_none() || from_file.range.is_none();
        let mut spec = SceneSpec::layered(from_file, over)?;
        if let Some(path) = illumination {
            let header = crate::pass::illumination::Illumination::read_header(path)?;
            if !header.settings.is_empty() {
                let saved = SceneSpec::parse(&header.settings, path)?;
                spec = spec.taking_pass1_from(&saved, path)?;
            }
        }
        Ok((spec, first_look))
    }

    /// The entries pass 1 depends on, the others left open.
    pub fn pass1_entries(&self) -> SceneSpec {
        macro_rules! keep {
            ($($field:ident),*) => {
                SceneSpec { $($field: self.$field.clone(),)* ..SceneSpec::default() }
            };
        }
        compared_entries!(keep, time, step)
    }

    /// This spec with the pass-1 entries of `saved` (a saved illumination's); refused, naming
    /// both values, where this spec sets an entry to another value (a colour map by its
    /// canonical name; the time step by `time` and `step` together).
    pub fn taking_pass1_from(
        mut self,
        saved: &SceneSpec,
        file: &std::path::Path,
    ) -> Result<SceneSpec> {
        let mut conflicts = Vec::new();
        let (ours, theirs) = (canonical_colour_map(&self), canonical_colour_map(saved));
        macro_rules! compare {
            ($($field:ident),*) => {
                $(
                    if let (Some(a), Some(b)) = (&ours.$field, &theirs.$field) {
                        let (a, b) = (shown(a), shown(b));
                        if a != b {
                            conflicts.push(format!(
                                "{}: {b} (file) vs {a} (this run)",
                                stringify!($field).replace('_', "-")
                            ));
                        }
                    }
                )*
            };
        }
        compared_entries!(compare);
        let step = |s: &SceneSpec| (s.time, s.step);
        let given =
            |(time, step): (Option<f64>, Option<super::StepSpec>)| time.is_some() || step.is_some();
        if given(step(&self)) && given(step(saved)) && step(&self) != step(saved) {
            let show = |s: &SceneSpec| match (s.time, s.step) {
                (Some(t), _) => format!("time {t}"),
                (None, Some(n)) => format!("step {n}"),
                (None, None) => "the first step".into(),
            };
            conflicts.push(format!(
                "time step: {} (file) vs {} (this run)",
                show(saved),
                show(&self)
            ));
        }
        macro_rules! take {
            ($($field:ident),*) => {
                $(
                    if saved.$field.is_some() {
                        self.$field = saved.$field.clone();
                    }
                )*
            };
        }
        compared_entries!(take);
        if given(step(saved)) {
            (self.time, self.step) = step(saved);
        }
        if conflicts.is_empty() {
            Ok(self)
        } else {
            Err(Error::Usage(format!(
                "{} holds pass 1 made with other settings; leave these out or run pass 1 again: {}",
                file.display(),
                conflicts.join("; ")
            )))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour::GreyOrColour;
    use std::path::Path;

    #[test]
    fn a_saved_run_s_entries_fill_and_contradictions_are_refused() {
        let saved = SceneSpec {
            sigma: Some(3.0),
            rays: Some(100_000),
            optical: Some([14, 14, 14]),
            kappa: Some(GreyOrColour::Grey(0.5)),
            size: Some([64, 64]),
            ..SceneSpec::default()
        }
        .pass1_entries();
        assert_eq!(saved.size, None, "the size is pass 2's");
        let run = SceneSpec {
            rays: Some(100_000),
            size: Some([32, 16]),
            ..SceneSpec::default()
        };
        let taken = run
            .clone()
            .taking_pass1_from(&saved, Path::new("a.illum"))
            .unwrap();
        assert_eq!(taken.sigma, Some(3.0));
        assert_eq!(taken.optical, Some([14, 14, 14]));
        assert_eq!(taken.size, Some([32, 16]));
        let other = SceneSpec {
            sigma: Some(4.0),
            rays: Some(5),
            ..run
        };
        let error = other
            .taking_pass1_from(&saved, Path::new("a.illum"))
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("sigma: 3.0 (file) vs 4.0 (this run)"),
            "{error}"
        );
        assert!(
            error.contains("rays: 100000 (file) vs 5 (this run)"),
            "{error}"
        );
        assert!(error.contains("a.illum"), "{error}");
        // A colour map in another spelling is the same; the time step is time and step.
        let saved = SceneSpec {
            colormap: Some("Cool to Warm".into()),
            time: Some(1.5),
            ..SceneSpec::default()
        };
        let run = SceneSpec {
            colormap: Some("cool-to-warm".into()),
            ..SceneSpec::default()
        };
        let taken = run.taking_pass1_from(&saved, Path::new("a.illum")).unwrap();
        assert_eq!((taken.time, taken.step), (Some(1.5), None));
        let other_step = SceneSpec {
            step: Some(crate::scene::StepSpec::One(0)),
            ..SceneSpec::default()
        };
        let error = other_step
            .taking_pass1_from(&saved, Path::new("a.illum"))
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("time step: time 1.5 (file) vs step 0 (this run)"),
            "{error}"
        );
    }
}

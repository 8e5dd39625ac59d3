//! The scene entries pass 1 depends on, which a saved illumination keeps: a run that reads
//! the illumination takes them from it, refusing an entry it sets otherwise; the entries of
//! pass 2 (camera, size, samples, absorption along camera rays, display) stay free.

use crate::error::{Error, Result};

use super::SceneSpec;

/// Applies `$do!(field)` to every pass-1 entry of a scene.
macro_rules! pass1_entries {
    ($do:ident) => {
        $do!(
            array,
            range,
            log,
            above,
            colormap,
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
            cell_data,
            time,
            step
        )
    };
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
    /// The entries pass 1 depends on, the others left open.
    pub fn pass1_entries(&self) -> SceneSpec {
        macro_rules! keep {
            ($($field:ident),*) => {
                SceneSpec { $($field: self.$field.clone(),)* ..SceneSpec::default() }
            };
        }
        pass1_entries!(keep)
    }

    /// This spec with the pass-1 entries of `saved` (a saved illumination's); refused, naming
    /// both values, where this spec sets an entry to another value.
    pub fn taking_pass1_from(
        mut self,
        saved: &SceneSpec,
        file: &std::path::Path,
    ) -> Result<SceneSpec> {
        let mut conflicts = Vec::new();
        macro_rules! take {
            ($($field:ident),*) => {
                $(
                    if let (Some(ours), Some(theirs)) = (&self.$field, &saved.$field) {
                        let (ours, theirs) = (shown(ours), shown(theirs));
                        if ours != theirs {
                            conflicts.push(format!(
                                "{}: {theirs} (file) vs {ours} (this run)",
                                stringify!($field).replace('_', "-")
                            ));
                        }
                    }
                    if saved.$field.is_some() {
                        self.$field = saved.$field.clone();
                    }
                )*
            };
        }
        pass1_entries!(take);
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
            .taking_pass1_from(&saved, std::path::Path::new("a.illum"))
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
            .taking_pass1_from(&saved, std::path::Path::new("a.illum"))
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
    }
}

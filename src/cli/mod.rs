//! The binary's own modules: the command line's definitions, its progress bars, and the
//! commands other than rendering, each of which calls the library and prints.

use std::sync::Arc;

use meshhaze::Result;
use meshhaze::io::{ArraySpec, read_surfaces};
use meshhaze::renderer::Field;
use meshhaze::scene::SceneSpec;
use meshhaze::surface::Surfaces;

use args::{RenderArgs, usage};

pub mod args;
pub mod fields;
pub mod progress;
pub mod studies;

/// Prints what was done on stderr, a line at a time after the program's name.
pub fn note(text: impl std::fmt::Display) {
    for line in text.to_string().lines() {
        eprintln!("meshhaze: {line}");
    }
}

/// What every rendering command starts from: the scene spec (file, then flags), the field
/// loaded and indexed, the surfaces.
pub struct Inputs {
    pub spec: SceneSpec,
    pub field: Field,
    pub surfaces: Option<Arc<Surfaces>>,
}

pub fn load_inputs(args: &RenderArgs) -> Result<Inputs> {
    if let Some(threads) = args.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build_global()
            .map_err(|e| usage(format!("--threads {threads}: {e}")))?;
    }
    let from_file = match &args.scene {
        Some(path) => SceneSpec::read(path)?,
        None => SceneSpec::default(),
    };
    let spec = from_file.overlaid_by(args.spec()?);
    let Some(path) = spec.field.clone() else {
        return Err(usage(
            "no field: give FIELD (a mesh or grid file) or field = \"...\" in --scene",
        ));
    };
    let array: ArraySpec = match &spec.array {
        Some(text) => text.parse().map_err(usage)?,
        None => ArraySpec::default(),
    };
    let (field, report) = Field::load(&path, &array, &spec.load_options())?;
    note(report);
    let surfaces = match spec.surfaces.as_deref() {
        Some(paths) if !paths.is_empty() => {
            let mut meshes = read_surfaces(paths)?;
            if let Some(r) = spec.reflectance {
                meshes.override_reflectance(r.rgb());
            }
            Some(Arc::new(Surfaces::new(meshes)))
        }
        _ => None,
    };
    Ok(Inputs {
        spec,
        field,
        surfaces,
    })
}

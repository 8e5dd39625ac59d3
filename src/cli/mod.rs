//! The binary's own modules: the command line's definitions, its progress bars, and the
//! commands other than rendering, each of which calls the library and prints.

use std::path::PathBuf;
use std::sync::Arc;

use meshhaze::Result;
use meshhaze::io::{ArraySpec, read_surfaces};
use meshhaze::pass::illumination::Illumination;
use meshhaze::renderer::Field;
use meshhaze::scene::SceneSpec;
use meshhaze::surface::Surfaces;

use args::{RenderArgs, usage};

pub mod args;
pub mod fields;
pub mod progress;
pub mod render;
pub mod studies;
pub mod view;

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

/// The scene the flags describe: the scene file (`--scene`), a camera file (`--camera`),
/// the flags; with `--illumination`, the pass-1 entries the file was made with. Sets the
/// thread count first. With it, whether the first look fills what is left open: always,
/// except under a scene file that sets the window (as every `--print-scene` file does,
/// which so keeps the plain defaults it was written with).
pub fn scene_spec(args: &RenderArgs) -> Result<(SceneSpec, bool)> {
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
    let first_look = args.scene.is_none() || from_file.range.is_none();
    let mut spec = SceneSpec::layered(from_file, args.spec()?)?;
    if let Some(path) = &args.illumination {
        let header = Illumination::read_header(path)?;
        if !header.settings.is_empty() {
            let saved = SceneSpec::parse(&header.settings, path)?;
            spec = spec.taking_pass1_from(&saved, path)?;
        }
    }
    Ok((spec, first_look))
}

/// The array a spec names.
pub fn array_of(spec: &SceneSpec) -> Result<ArraySpec> {
    match &spec.array {
        Some(text) => text.parse().map_err(usage),
        None => Ok(ArraySpec::default()),
    }
}

/// The field file a spec names.
pub fn field_path(spec: &SceneSpec) -> Result<PathBuf> {
    spec.field.clone().ok_or_else(|| {
        usage("no field: give FIELD (a mesh or grid file), --series 'GLOB' or field = \"...\" in --scene")
    })
}

/// Loads the field a spec names, printing what loading decided.
pub fn load_field(spec: &SceneSpec) -> Result<Field> {
    let (field, report) = Field::load(&field_path(spec)?, &array_of(spec)?, &spec.load_options())?;
    note(report);
    Ok(field)
}

/// The surfaces a spec names, with its reflectance.
pub fn load_surfaces(spec: &SceneSpec) -> Result<Option<Arc<Surfaces>>> {
    match spec.surfaces.as_deref() {
        Some(paths) if !paths.is_empty() => {
            let mut meshes = read_surfaces(paths)?;
            if let Some(r) = spec.reflectance {
                meshes.override_reflectance(r.rgb());
            }
            Ok(Some(Arc::new(Surfaces::new(meshes))))
        }
        _ => Ok(None),
    }
}

/// The first option of `spec` that asks for many frames (an orbit, a camera path, frames, a
/// frame rate, a series, many steps), if any.
pub fn many_frames_option(spec: &SceneSpec) -> Option<&'static str> {
    [
        ("--orbit", spec.orbit.is_some()),
        ("--camera-path", spec.camera_path.is_some()),
        ("--frames", spec.frames.is_some()),
        ("--fps", spec.fps.is_some()),
        ("--series", spec.series.is_some()),
        (
            "--step all or A:B",
            spec.step.is_some_and(|s| s.is_series()),
        ),
    ]
    .into_iter()
    .find(|(_, set)| *set)
    .map(|(flag, _)| flag)
}

/// The inputs of a study (`compare`, `converge`): one view of one field, with the library's
/// plain defaults (no first look: a study measures the method, not a picture).
pub fn load_inputs(args: &RenderArgs) -> Result<Inputs> {
    let (spec, _) = scene_spec(args)?;
    let one_view =
        many_frames_option(&spec).or(args.save_camera.is_some().then_some("--save-camera"));
    if let Some(flag) = one_view {
        return Err(usage(format!(
            "{flag}: a study renders one view of one field"
        )));
    }
    let field = load_field(&spec)?;
    let surfaces = load_surfaces(&spec)?;
    Ok(Inputs {
        spec,
        field,
        surfaces,
    })
}

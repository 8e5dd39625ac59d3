//! The binary's own modules: the command line's definitions, its progress bars, and the
//! commands other than rendering, each of which calls the library and prints.

use std::path::PathBuf;
use std::sync::Arc;

use meshhaze::Result;
use meshhaze::renderer::{Field, load_surfaces};
use meshhaze::scene::SceneSpec;
use meshhaze::surface::Surfaces;

use args::{RenderArgs, usage};

pub mod args;
pub mod fields;
pub mod merge;
pub mod progress;
pub mod ranks;
pub mod render;
pub mod studies;
pub mod view;

/// Set on MPI ranks but the first: only rank 0 prints.
static SILENT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// From now on, [`note`] prints nothing.
pub fn silence_notes() {
    SILENT.store(true, std::sync::atomic::Ordering::Relaxed);
}

/// Prints what was done on stderr, a line at a time after the program's name.
pub fn note(text: impl std::fmt::Display) {
    if SILENT.load(std::sync::atomic::Ordering::Relaxed) {
        return;
    }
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
    SceneSpec::of_run(
        args.scene.as_deref(),
        args.spec()?,
        args.illumination.as_deref(),
    )
}

/// The field file a spec names.
pub fn field_path(spec: &SceneSpec) -> Result<PathBuf> {
    spec.field.clone().ok_or_else(|| {
        usage("no field: give FIELD (a mesh or grid file), --series 'GLOB' or field = \"...\" in --scene")
    })
}

/// Loads the field a spec names, printing what loading decided.
pub fn load_field(spec: &SceneSpec) -> Result<Field> {
    let (field, report) = Field::load(
        &field_path(spec)?,
        &spec.array_spec()?,
        &spec.load_options(),
    )?;
    note(report);
    Ok(field)
}

/// The inputs of a study (`compare`, `converge`): one view of one field, with the library's
/// plain defaults (no first look: a study measures the method, not a picture).
pub fn load_inputs(args: &RenderArgs) -> Result<Inputs> {
    let (spec, _) = scene_spec(args)?;
    let one_view = spec
        .many_frames_option()
        .or(args.save_camera.is_some().then_some("--save-camera"));
    if let Some(flag) = one_view {
        return Err(usage(format!(
            "{flag}: a study renders one view of one field"
        )));
    }
    if args.part.is_some() {
        return Err(usage(
            "--part: a study runs its own passes; a part of pass 1 is run by `meshhaze FIELD ... --part K/N --save-illumination PART`",
        ));
    }
    let field = load_field(&spec)?;
    let surfaces = load_surfaces(&spec)?;
    Ok(Inputs {
        spec,
        field,
        surfaces,
    })
}

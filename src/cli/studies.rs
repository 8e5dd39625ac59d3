//! `meshhaze converge` and `compare`: the studies of many renders, run by the library, their
//! tables printed.

use std::path::Path;

use meshhaze::Result;
use meshhaze::renderer::Field;
use meshhaze::scene::{Method, Scene};
use meshhaze::study::{compare, converge};

use super::args::{CompareArgs, ConvergeArgs, usage};
use super::progress::Bars;
use super::ranks::Ranks;
use super::{load_inputs, note};
use meshhaze::pass::share::Together;

/// `meshhaze converge`, on this process or shared among MPI's `ranks` (each render's work
/// shared as a render's is; rank 0 writes and prints, its seconds in the table).
pub fn converge(args: &ConvergeArgs, ranks: &Ranks) -> Result<()> {
    let together = (ranks.size() > 1).then_some(ranks as &dyn Together);
    make_out_dir(&args.out_dir)?;
    let inputs = load_inputs(&args.scene)?;
    if inputs.field.as_mesh().is_none() {
        return Err(usage(
            "converge studies a tet mesh; a voxel grid is compared with `meshhaze compare`",
        ));
    }
    let bars = Bars::new(args.scene.quiet || !ranks.is_root());
    let bounds = inputs.surfaces.as_ref().map(|s| s.bounds());
    let base = Scene::resolve(inputs.spec.clone(), &inputs.field, bounds)?;
    let (width, height) = (base.camera.width, base.camera.height);
    let read = |path: &Path| converge::read_reference(path, width, height);
    let reference = match args.reference.as_slice() {
        [one] => converge::Reference::single(read(one)?),
        [a, b] => converge::Reference::from_halves(&read(a)?, &read(b)?),
        _ => {
            let run = converge::PathTracedReference::render(
                &inputs.field,
                inputs.surfaces.as_ref(),
                &inputs.spec,
                (args.reference_spp / 2).max(1),
                &args.out_dir,
                &bars,
                together,
            )?;
            for (half, seconds) in run.seconds.iter().enumerate() {
                note(format!(
                    "reference half {}: {} spp in {seconds:.1} s",
                    half + 1,
                    run.spp
                ));
            }
            run.reference
        }
    };
    note(format!(
        "reference noise {:.2} % relative RMSE{}",
        100.0 * reference.relative_noise(),
        if reference.noise_variance > 0.0 {
            " (subtracted)"
        } else {
            " (unknown: one image)"
        }
    ));
    let sweep = converge::Sweep {
        rays: args.sweep_rays.clone(),
        estimators: args.sweep_estimator.clone(),
        split_noise: args.split_noise,
        optical: args.sweep_optical.clone(),
        bins: args.sweep_bins.clone(),
        spp: args.sweep_spp.clone(),
    };
    let points = converge::sweep(
        &inputs.field,
        inputs.surfaces.as_ref(),
        &inputs.spec,
        &sweep,
        &reference,
        &bars,
        together,
    )?;
    if !converge::writes(together) {
        return Ok(());
    }
    let table = converge::write_outputs(&args.out_dir, &points, &reference)?;
    print!("{table}");
    note(format!(
        "wrote converge.csv, converge.md, converge.png, converge.svg in {}",
        args.out_dir.display()
    ));
    Ok(())
}

/// `meshhaze compare FIELD [SURFACES] --grid 32,64,128 --out-dir DIR`.
pub fn compare(args: &CompareArgs) -> Result<()> {
    make_out_dir(&args.out_dir)?;
    let inputs = load_inputs(&args.scene)?;
    let Field::Mesh(mesh) = &inputs.field else {
        return Err(usage(
            "compare renders a tet mesh against grid versions of it; give a mesh",
        ));
    };
    let bounds = inputs.surfaces.as_ref().map(|s| s.bounds());
    let scene = Scene::resolve(inputs.spec.clone(), &inputs.field, bounds)?;
    if scene.method != Method::TwoPass {
        return Err(usage("compare uses the two-pass method"));
    }
    let bars = Bars::new(args.scene.quiet);
    let comparison = compare::compare(mesh, &scene, inputs.surfaces.as_ref(), &args.grid, &bars)?;
    let command: Vec<String> = std::env::args().collect();
    let table = compare::write_outputs(&args.out_dir, &comparison, &command.join(" "))?;
    print!("{table}");
    note(format!(
        "wrote compare.md, compare.csv, difference_N.png and sheet.png in {}",
        args.out_dir.display()
    ));
    Ok(())
}

/// The folder a study writes into, made before any work.
fn make_out_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| meshhaze::Error::io(dir, e))
}

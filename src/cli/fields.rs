//! `meshhaze info`, `resample` and `tetrahedralize`: a field file described, sampled on a grid
//! or another mesh's nodes, or its scattered samples written as a mesh. Each calls the
//! library and prints.

use std::path::Path;
use std::time::Instant;

use meshhaze::Result;
use meshhaze::field::resample;
use meshhaze::io::{
    FieldFile, FieldMesh, LoadReport, check_output, read_mesh_data, write_grid, write_mesh,
};
use meshhaze::renderer::Progress;
use meshhaze::report::info::FieldInfo;
use meshhaze::scene::FieldSource;

use super::args::{FieldArgs, InfoArgs, ResampleArgs, TetrahedralizeArgs, numbers, usage};
use super::note;
use super::progress::Bars;

/// A field file as the flags of `info`, `resample` and `tetrahedralize` say, its load
/// decisions printed.
fn load_field(args: &FieldArgs) -> Result<FieldFile> {
    let spec = args.array.clone().unwrap_or_default();
    let options = args.input.options()?;
    let file = FieldFile::load(&args.field, &spec, &options)?;
    note(LoadReport::of(&args.field, &file, &spec, &options));
    Ok(file)
}

fn load_mesh(args: &FieldArgs) -> Result<FieldMesh> {
    match load_field(args)? {
        FieldFile::Mesh(m) => Ok(m),
        FieldFile::Grid(_) => Err(usage(format!(
            "{}: a voxel grid; this command takes a mesh",
            args.field.display()
        ))),
    }
}

pub fn info(args: &InfoArgs) -> Result<()> {
    let file = load_field(&args.field)?;
    let source: &dyn FieldSource = match &file {
        FieldFile::Mesh(m) => m,
        FieldFile::Grid(g) => g,
    };
    let transfer = args.field.window().fill_transfer(source)?;
    print!("{}", FieldInfo::new(&file, transfer));
    Ok(())
}

/// `meshhaze tetrahedralize SAMPLES -o mesh.vtu`.
pub fn tetrahedralize(args: &TetrahedralizeArgs) -> Result<()> {
    check_output(&args.output, &["vtu", "vtk"], "the mesh")?;
    let loaded = load_mesh(&args.field)?;
    let Some(scatter) = &loaded.scatter else {
        return Err(usage(format!(
            "{}: already a mesh with volume cells; tetrahedralize takes scattered samples",
            loaded.path.display()
        )));
    };
    println!("{scatter}");
    write_mesh(
        &args.output,
        loaded.mesh.nodes(),
        &loaded.mesh.tets().collect::<Vec<_>>(),
        &[(&loaded.field.name, loaded.field.values())],
    )?;
    note(format!("wrote {}", args.output.display()));
    Ok(())
}

/// `meshhaze resample FIELD --onto MESH -o out.vtu`.
fn resample_onto(args: &ResampleArgs, onto: &Path) -> Result<()> {
    check_output(&args.output, &["vtu", "vtk"], "the mesh")?;
    let loaded = load_mesh(&args.field)?;
    let target = read_mesh_data(onto)?;
    if target.tets.is_empty() {
        return Err(usage(format!(
            "{}: no tetrahedra to resample onto",
            onto.display()
        )));
    }
    let index = meshhaze::accel::MeshIndex::build(&loaded.mesh);
    let bars = Bars::new(args.quiet);
    let start = Instant::now();
    let nodes = &target.nodes;
    let progress: &dyn Progress = &bars;
    progress.start("resampling", nodes.len() as u64);
    let (values, outside) = resample::onto_points(
        &loaded.mesh,
        &loaded.field,
        &index,
        nodes,
        args.outside,
        &|n| progress.advance(n),
    );
    progress.finish();
    // The target's own scalar point arrays go along; the new array is last.
    let mut arrays = target.scalar_point_arrays_except(&loaded.field.name);
    arrays.push((&loaded.field.name, &values));
    write_mesh(&args.output, nodes, &target.tets, &arrays)?;
    note(format!(
        "'{}' at the {} nodes of {} in {:.2} s ({outside} outside the field's mesh, set to {}); wrote {}",
        loaded.field.name,
        nodes.len(),
        onto.display(),
        start.elapsed().as_secs_f64(),
        args.outside,
        args.output.display()
    ));
    Ok(())
}

/// `meshhaze resample FIELD --grid N -o out.vti|out.vol`.
pub fn resample(args: &ResampleArgs) -> Result<()> {
    let grid = match (&args.grid, &args.onto) {
        (_, Some(onto)) => return resample_onto(args, onto),
        (Some(grid), None) => grid,
        (None, None) => return Err(usage("resample needs --grid N or --onto MESH")),
    };
    check_output(&args.output, &["vti", "vol"], "the grid")?;
    let dims = match *numbers(grid, "--grid", &[1, 3])?.as_slice() {
        [n] => [n; 3],
        [a, b, c] => [a, b, c],
        _ => return Err(usage(format!("--grid '{grid}': one or three numbers"))),
    };
    if dims
        .iter()
        .any(|&n| n < 2.0 || n.fract() != 0.0 || n > 4096.0)
    {
        return Err(usage(format!(
            "--grid '{grid}': whole numbers from 2 to 4096 per axis"
        )));
    }
    let dims = dims.map(|n| n as usize);
    let loaded = load_mesh(&args.field)?;
    let transfer = args.field.window().fill_transfer(&loaded)?;
    let index = meshhaze::accel::MeshIndex::build(&loaded.mesh);
    let bars = Bars::new(args.quiet);
    let progress: &dyn Progress = &bars;
    let start = Instant::now();
    progress.start("resampling", dims.iter().product::<usize>() as u64);
    let grid = resample::resample(
        &loaded.mesh,
        &loaded.field,
        &index,
        loaded.mesh.bounds(),
        dims,
        &|n| progress.advance(n),
    )?;
    progress.finish();
    let seconds = start.elapsed().as_secs_f64();
    write_grid(&args.output, &grid, &transfer)?;
    note(format!(
        "resampled '{}' at {}x{}x{} points in {seconds:.2} s ({} outside the mesh); wrote {}",
        grid.name,
        dims[0],
        dims[1],
        dims[2],
        grid.missing(),
        args.output.display()
    ));
    Ok(())
}

//! The meshhaze command line: parse, call the library, print. Rendering (`meshhaze FIELD
//! [SURFACE...] -o out.png`) keeps the top level; other jobs are subcommands.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use std::sync::Mutex;

use clap::{Args, Parser, Subcommand, ValueEnum};
use glam::DVec3;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use meshhaze::accel::MeshIndex;
use meshhaze::field::{Outside, Scale, Transfer};
use meshhaze::io::image::{Exposure, write_image};
use meshhaze::io::{
    ArraySpec, Association, FieldFile, FieldMesh, GridFile, read_surfaces, vtk_legacy,
};
use meshhaze::io::{CellData, LoadOptions, NanPolicy, TimeChoice};
use meshhaze::light::{Light, Spot};
use meshhaze::optics::grid_medium::GridMedium;
use meshhaze::optics::medium::TetMedium;
use meshhaze::pass::illumination::Illumination;
use meshhaze::pass::twopass::{self, Progress};
use meshhaze::report::RunReport;
use meshhaze::report::converge;
use meshhaze::report::{format_bytes, peak_memory_bytes};
use meshhaze::scatter::{Arrangement, Interpolation, ScatterOptions, ScatterReport};
use meshhaze::scene::FieldSource;
use meshhaze::scene::{Method, Scene, SceneSpec};
use meshhaze::surface::{Surfaces, luminance};

#[derive(Parser)]
#[command(
    name = "meshhaze",
    version,
    about = "Scalar fields on tetrahedral meshes as physically lit haze",
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    render: RenderArgs,
}

/// `meshhaze FIELD [SURFACE...] -o out.png`: the two-pass haze render.
#[derive(Args)]
struct RenderArgs {
    /// The field: a mesh (.vtk, .vtu, TetGen .node/.ele), a voxel grid (.vti, .nrrd, .nhdr,
    /// STRUCTURED_POINTS .vtk) or scattered samples (.csv, .tsv, .txt, .xyz, POLYDATA .vtk,
    /// .node alone); may also come from --scene.
    field: Option<PathBuf>,
    /// Solid surfaces: OBJ (.obj) or glTF (.gltf, .glb) files; a floor receives the haze's shadow.
    surfaces: Vec<PathBuf>,
    /// Diffuse reflectance R or R,G,B (its luminance) replacing the surfaces' materials.
    #[arg(long)]
    reflectance: Option<String>,
    /// twopass (default: the two-pass method) or pathtrace (the unbiased reference).
    #[arg(long)]
    method: Option<String>,
    /// The image: .png (exposed, sRGB) or .exr (linear radiance).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// The array: NAME, NAME:K or NAME:magnitude, then @point or @cell where both exist;
    /// a cell array is averaged to the nodes by volume or, with --cell-data constant, kept
    /// per cell (default: the first point array).
    #[arg(long)]
    array: Option<String>,
    /// The value window LO,HI mapped to density 0..1 (default: the data range).
    #[arg(long, value_parser = parse_range, allow_hyphen_values = true)]
    range: Option<(f64, f64)>,
    /// Map the window logarithmically.
    #[arg(long)]
    log: bool,
    /// What values above the window become (default clamp).
    #[arg(long, value_enum)]
    above: Option<OutsideArg>,
    /// Scattering coefficient at density 1 (1/m). Default: scaled to the field.
    #[arg(long)]
    sigma: Option<f64>,
    /// Absorption coefficient at density 1 (1/m). Default: scaled to the field.
    #[arg(long)]
    kappa: Option<f64>,
    /// Absorption used in pass 2 only (one illumination, several looks).
    #[arg(long)]
    kappa_render: Option<f64>,
    /// isotropic | haze | rayleigh | hg:G | schlick:K | schlick2:R,K,K2 (default haze).
    #[arg(long, allow_hyphen_values = true)]
    phase: Option<String>,
    /// A sun: direction of travel DX,DY,DZ and irradiance E in W/m^2 (default 1). Repeatable.
    #[arg(long, allow_hyphen_values = true)]
    sun: Vec<String>,
    /// A lamp: X,Y,Z,I (W/sr), optionally a spot AX,AY,AZ,ANGLE,EXP. Repeatable.
    #[arg(long, allow_hyphen_values = true)]
    lamp: Vec<String>,
    /// A uniform sky of radiance L (W/(m^2 sr)) from all directions. Repeatable.
    #[arg(long)]
    sky: Vec<f64>,
    /// Optical voxels: N along every axis, or NX,NY,NZ (default: about cbrt(min(cells/8, rays/40)) along the longest).
    #[arg(long)]
    optical: Option<String>,
    /// Direction bins NTHETA,NPHI (default from the phase function: 1 for isotropic).
    #[arg(long)]
    bins: Option<String>,
    /// Photons of pass 1 (default 500000).
    #[arg(long)]
    rays: Option<u64>,
    /// How pass 1 scores scattered power: track-length (default: every part of a flight
    /// scores its integral of sigma_s) or collision (each scattering scores its power).
    #[arg(long)]
    estimator: Option<String>,
    /// Camera position X,Y,Z (default: framed on the field's bounds).
    #[arg(long, allow_hyphen_values = true)]
    camera_position: Option<String>,
    /// The point the camera looks at, X,Y,Z (default: the centre of the bounds).
    #[arg(long, allow_hyphen_values = true)]
    focal_point: Option<String>,
    /// The camera's up direction X,Y,Z (default +z).
    #[arg(long, allow_hyphen_values = true)]
    view_up: Option<String>,
    /// Vertical view angle in degrees (default 30).
    #[arg(long)]
    view_angle: Option<f64>,
    /// Image size WxH (default 512x512).
    #[arg(long)]
    size: Option<String>,
    /// Samples per pixel: 1 = the pixel centre, more = stratified jitter.
    #[arg(long)]
    spp: Option<u32>,
    /// Radiance seen by rays that escape (default: the sky's, else 0). Lights nothing.
    #[arg(long)]
    background: Option<f64>,
    /// PNG exposure in EV (default: automatic from the 99.5th percentile, printed).
    #[arg(long, allow_hyphen_values = true)]
    exposure: Option<f64>,
    /// Seed of every random stream (default 1).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores). The image does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// A scene file (TOML) with any of these settings; flags override it.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Print the effective scene (TOML) to stdout; without -o, print only.
    #[arg(long)]
    print_scene: bool,
    /// Write a JSON report of the run.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Save the pass-1 result, the surfaces' store included (versioned, checksummed, with the
    /// fingerprints of mesh and surfaces).
    #[arg(long)]
    save_illumination: Option<PathBuf>,
    /// Skip pass 1 and use a saved illumination (refused if made for another mesh, medium or
    /// surfaces; the camera may differ).
    #[arg(long)]
    illumination: Option<PathBuf>,
    /// For a voxel-grid field (.vti, STRUCTURED_POINTS): nearest or trilinear (default).
    #[arg(long)]
    grid_interpolation: Option<String>,
    #[command(flatten)]
    input: InputArgs,
    /// No progress bars.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Describe a field file: nodes, cells by type, arrays, bounds, mesh quality, memory, load time.
    Info(InfoArgs),
    /// Error against run time: a converged reference, then sweeps of the two-pass method
    /// (rays x optical resolution x bins) and of the path tracer (spp), into --out-dir.
    Converge(Box<ConvergeArgs>),
    /// Sample a field on a regular grid of N points per axis over its bounds: .vti (the
    /// values, VTK ImageData) or .vol (the density, Mitsuba 3's grid format); or, with
    /// --onto MESH, at another mesh's nodes (.vtu).
    Resample(ResampleArgs),
    /// Build the mesh of scattered samples (3D Delaunay, layers or slab, as in rendering)
    /// and write it with the field at its nodes (.vtu or legacy .vtk).
    Tetrahedralize(TetrahedralizeArgs),
    /// Render the mesh and grid versions of its field (same scene and seed) and compare:
    /// compare.md, compare.csv, difference images and a side-by-side sheet in --out-dir.
    Compare(Box<CompareArgs>),
}

#[derive(Args)]
struct ResampleArgs {
    #[command(flatten)]
    field: FieldArgs,
    /// Points per axis: N, or NX,NY,NZ.
    #[arg(long, required_unless_present = "onto", conflicts_with = "onto")]
    grid: Option<String>,
    /// Interpolate the field at this mesh's nodes instead (.vtk, .vtu, .node/.ele).
    #[arg(long)]
    onto: Option<PathBuf>,
    /// With --onto: the value of nodes outside the field's mesh (default 0; NaN allowed).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    outside: f64,
    /// The output: .vti or .vol for --grid, .vtu or .vtk for --onto.
    #[arg(short, long)]
    output: PathBuf,
    /// No progress bar.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(Args)]
struct TetrahedralizeArgs {
    #[command(flatten)]
    field: FieldArgs,
    /// The mesh file: .vtu or legacy .vtk.
    #[arg(short, long)]
    output: PathBuf,
}

#[derive(Args)]
struct CompareArgs {
    #[command(flatten)]
    scene: RenderArgs,
    /// Grid points per axis of each grid version.
    #[arg(long, value_delimiter = ',', default_values_t = [32usize, 64, 128])]
    grid: Vec<usize>,
    /// Where compare.md, compare.csv, difference_N.png and sheet.png go.
    #[arg(long)]
    out_dir: PathBuf,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum OutsideArg {
    /// Values above the window have density 1.
    Clamp,
    /// Values above the window have density 0 (show only a part of the field).
    Cut,
}

/// The field and how its values become density.
#[derive(Args)]
struct FieldArgs {
    /// The field: a mesh (.vtk, .vtu, TetGen .node/.ele), a voxel grid (.vti, .nrrd, .nhdr,
    /// STRUCTURED_POINTS .vtk) or scattered samples (.csv, .tsv, .txt, .xyz, POLYDATA .vtk,
    /// .node alone).
    field: PathBuf,
    /// The array to render: NAME, NAME:K (component K) or NAME:magnitude, then @point or
    /// @cell where both exist; for TetGen the attribute index; cell arrays are averaged to
    /// the nodes by volume. Default: the first point array, else the first cell array
    /// (vectors as their magnitude).
    #[arg(long)]
    array: Option<ArraySpec>,
    /// The value window LO,HI mapped linearly to density 0..1 (default: the data range).
    #[arg(long, value_parser = parse_range, allow_hyphen_values = true)]
    range: Option<(f64, f64)>,
    /// Map the window logarithmically: rho = ln(v/lo) / ln(hi/lo).
    #[arg(long)]
    log: bool,
    /// What values above the window become.
    #[arg(long, value_enum, default_value = "clamp")]
    above: OutsideArg,
    #[command(flatten)]
    input: InputArgs,
}

/// How a file becomes a field: non-finite values, and how scattered samples (a table,
/// POLYDATA, a `.node` file alone, vertex cells) become cells.
#[derive(Args)]
struct InputArgs {
    /// NaN or infinite values of a mesh's field: refuse (default, naming the first),
    /// zero, or skip-cells (leave out the tets that touch one).
    #[arg(long, value_enum)]
    nan: Option<NanPolicy>,
    /// A cell array as the field: nodal (default: averaged to the nodes weighted by
    /// volume, then linear in each tet) or constant (each cell's own value, exact).
    #[arg(long, value_enum)]
    cell_data: Option<CellData>,
    /// For a .pvd collection: the time step at this time (default: the first).
    #[arg(long, conflicts_with = "step", allow_hyphen_values = true)]
    time: Option<f64>,
    /// For a .pvd collection: the N-th time step, from 0, in increasing time.
    #[arg(long)]
    step: Option<usize>,
    /// Scattered samples: auto (layers if on a few horizontal planes, a slab if on one
    /// plane, else volume), volume (3D Delaunay), layers or slab.
    #[arg(long, value_enum)]
    samples: Option<Arrangement>,
    /// Scattered samples on layers: natural (Sibson, default) or barycentric interpolation
    /// of each layer onto the common triangulation.
    #[arg(long, value_enum)]
    interpolation: Option<Interpolation>,
    /// Scattered samples on one plane: the slab's thickness (default 1/20 of their extent).
    #[arg(long)]
    slab_thickness: Option<f64>,
}

impl InputArgs {
    fn options(&self) -> LoadOptions {
        LoadOptions {
            scatter: ScatterOptions {
                arrangement: self.samples.unwrap_or_default(),
                interpolation: self.interpolation.unwrap_or_default(),
                slab_thickness: self.slab_thickness,
            },
            nan: self.nan.unwrap_or_default(),
            cell_data: self.cell_data.unwrap_or_default(),
            time: TimeChoice::from_flags(self.time, self.step),
        }
    }
}

/// For a .pvd collection: which of its time steps was read.
fn note_time_step(path: &Path, choice: TimeChoice) {
    let is_pvd = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("pvd"));
    if let Ok(steps) = is_pvd
        .then(|| meshhaze::io::collection::timesteps(path))
        .transpose()
        && let Some(steps) = steps
    {
        let times: Vec<f64> = steps.iter().map(|(t, _)| *t).collect();
        if let Some(i) = choice.index(&times) {
            eprintln!(
                "meshhaze: {}: step {i} of {} (time {}, {} part{}); choose with --time or --step",
                path.display(),
                times.len(),
                times[i],
                steps[i].1.len(),
                if steps[i].1.len() == 1 { "" } else { "s" }
            );
        }
    }
}

#[derive(Args)]
struct ConvergeArgs {
    #[command(flatten)]
    scene: RenderArgs,
    /// Where converge.csv, converge.md, converge.png, converge.svg (and reference.exr) go.
    #[arg(long)]
    out_dir: PathBuf,
    /// A converged reference image (.exr), or two independent ones A.exr,B.exr whose
    /// difference measures the reference's own noise (subtracted from every error); default:
    /// path-traced in two halves of --reference-spp / 2 each.
    #[arg(long, value_delimiter = ',', num_args = 1..=2)]
    reference: Vec<PathBuf>,
    /// Paths per pixel of the path-traced reference (both halves together).
    #[arg(long, default_value_t = 256)]
    reference_spp: u32,
    /// Photons of the two-pass points.
    #[arg(long, value_delimiter = ',', default_values_t = [20_000u64, 80_000, 320_000, 1_280_000])]
    sweep_rays: Vec<u64>,
    /// Optical cells along every axis (default: the scene's).
    #[arg(long, value_delimiter = ',')]
    sweep_optical: Vec<usize>,
    /// Direction bins as NTHETAxNPHI (default: the scene's).
    #[arg(long, value_delimiter = ',')]
    sweep_bins: Vec<String>,
    /// Pass 1's estimators of the two-pass points, track-length and/or collision (default:
    /// the scene's).
    #[arg(long, value_delimiter = ',')]
    sweep_estimator: Vec<String>,
    /// Render every two-pass point twice (seeds s and s + 1) to split its error into noise
    /// and bias; the reach table then says where the bias stops a family.
    #[arg(long)]
    split_noise: bool,
    /// Paths per pixel of the path-tracer points.
    #[arg(long, value_delimiter = ',', default_values_t = [1u32, 4, 16, 64])]
    sweep_spp: Vec<u32>,
}

#[derive(Args)]
struct InfoArgs {
    #[command(flatten)]
    field: FieldArgs,
}

fn parse_range(text: &str) -> Result<(f64, f64), String> {
    let (lo, hi) = text
        .split_once(',')
        .ok_or_else(|| format!("'{text}' is not LO,HI"))?;
    let number = |s: &str| {
        s.trim()
            .parse::<f64>()
            .map_err(|_| format!("'{s}' is not a number"))
    };
    Ok((number(lo)?, number(hi)?))
}

impl FieldArgs {
    fn load(&self) -> anyhow::Result<FieldFile> {
        let spec = self.array.clone().unwrap_or_default();
        let options = self.input.options();
        let loaded = FieldFile::load(&self.field, &spec, &options)?;
        note_time_step(&self.field, options.time);
        if spec.name.is_none() {
            note_first_array(&loaded);
        }
        note_field(&loaded, &options);
        Ok(loaded)
    }

    fn load_mesh(&self) -> anyhow::Result<FieldMesh> {
        match self.load()? {
            FieldFile::Mesh(m) => Ok(m),
            FieldFile::Grid(_) => anyhow::bail!(
                "{}: a voxel grid; this command takes a mesh",
                self.field.display()
            ),
        }
    }

    fn transfer(&self, loaded: &dyn FieldSource) -> anyhow::Result<Transfer> {
        let (lo, hi) = self.range.unwrap_or_else(|| loaded.range());
        let scale = if self.log { Scale::Log } else { Scale::Linear };
        let above = match self.above {
            OutsideArg::Clamp => Outside::Clamp,
            OutsideArg::Cut => Outside::Cut,
        };
        Ok(Transfer::new(lo, hi, scale, above)?)
    }
}

fn info(args: &InfoArgs) -> anyhow::Result<()> {
    let loaded = match args.field.load()? {
        FieldFile::Mesh(m) => m,
        FieldFile::Grid(g) => return grid_info(&args.field, &g),
    };
    let start = Instant::now();
    let index = MeshIndex::build(&loaded.mesh);
    let index_time = start.elapsed();
    let transfer = args.field.transfer(&loaded)?;
    let mesh = &loaded.mesh;
    let stats = mesh.stats();

    println!("file: {}", loaded.path.display());
    if let Some(scatter) = &loaded.scatter {
        print_scatter(scatter);
    }
    println!("nodes: {}", mesh.nodes().len());
    println!("cells:");
    for (&cell_type, &count) in &loaded.cell_counts {
        println!(
            "  {count} {} (VTK type {cell_type})",
            vtk_legacy::cell_type_name(cell_type)
        );
    }
    if loaded.skipped_cells > 0 {
        println!(
            "  ({} cells of dimension 0-2 skipped: not part of the volume)",
            loaded.skipped_cells
        );
    }
    for (&cell_type, &count) in &loaded.split_cells {
        if cell_type == meshhaze::mesh::split::POLYHEDRON {
            println!(
                "  ({count} polyhedra split into {} tets around a node at the mean of each one's vertices: triangles and quads (cut through their smallest vertex) joined to it, larger faces fanned from a node at their own centre)",
                loaded.polyhedron_tets
            );
            continue;
        }
        let tets = meshhaze::mesh::split::tets_per_cell(cell_type);
        let how = match cell_type {
            meshhaze::mesh::split::HEXAHEDRON
            | meshhaze::mesh::split::VOXEL
            | meshhaze::mesh::split::QUADRATIC_HEXAHEDRON => " around a centre node",
            _ => "",
        };
        if tets == 1 {
            println!(
                "  ({count} {}: the tet of each one's corners)",
                vtk_legacy::cell_type_name(cell_type)
            );
            continue;
        }
        println!(
            "  ({count} {} split into {tets} tets each{how}: {} tets)",
            vtk_legacy::cell_type_name(cell_type),
            count * tets
        );
    }
    if let Some(p) = &loaded.parents {
        println!("  ({})", parent_note(p));
    }
    print_arrays(&loaded.arrays);
    let (lo, hi) = loaded.field.range();
    let source = match (loaded.source, loaded.field.cell_values().is_some()) {
        (Association::Point, _) => "",
        (Association::Cell, false) => " (cell data averaged to the nodes, weighted by volume)",
        (Association::Cell, true) => " (cell data, constant per cell)",
    };
    println!(
        "field: '{}'{source}, range [{lo:.6e}, {hi:.6e}]",
        loaded.field.name
    );
    let (w_lo, w_hi) = transfer.window();
    let empty = (0..mesh.tet_count() as u32)
        .filter(|&t| meshhaze::optics::medium::is_empty_tet(mesh, &loaded.field, &transfer, t))
        .count();
    println!(
        "density: window [{w_lo:.6e}, {w_hi:.6e}], {:?} scale, above the window {:?}; {empty} of {} tets are empty (density 0 throughout)",
        transfer.scale(),
        transfer.above(),
        mesh.tet_count()
    );
    print_bounds(mesh.bounds());
    println!(
        "tets: {} inverted (fixed), {} degenerate (zero volume), {} boundary faces, {} non-manifold faces",
        stats.inverted_fixed, stats.degenerate, stats.boundary_faces, stats.non_manifold_faces
    );
    match mesh.validate() {
        Ok(()) => println!("invariants: ok (orientation, symmetric face links, boundary, bounds)"),
        Err(error) => println!("invariants: FAILED: {error}"),
    }
    let quality = mesh.quality();
    println!(
        "quality: volume {:.6e} m^3 (tets {:.3e} to {:.3e}); mean ratio min {:.4}, mean {:.4}; {} tets below 0.1",
        quality.total_volume,
        quality.min_volume,
        quality.max_volume,
        quality.min_quality,
        quality.mean_quality,
        quality.poor_tets
    );
    let per_tet = |bytes: usize| bytes as f64 / mesh.tet_count().max(1) as f64;
    let (mesh_bytes, field_bytes, index_bytes) = (
        mesh.memory_bytes(),
        loaded.field.memory_bytes(),
        index.memory_bytes(),
    );
    println!(
        "memory: mesh + adjacency {} ({:.1} B/tet), field {}, BVHs {} ({:.1} B/tet); total {:.1} B/tet; peak resident {}",
        format_bytes(mesh_bytes as u64),
        per_tet(mesh_bytes),
        format_bytes(field_bytes as u64),
        format_bytes(index_bytes as u64),
        per_tet(index_bytes),
        per_tet(mesh_bytes + field_bytes + index_bytes),
        peak_memory_bytes().map_or("unknown".into(), format_bytes)
    );
    println!(
        "time: read {:.3} s, mesh (field, Hilbert renumbering, orientation, adjacency) {:.3} s, BVHs {:.3} s",
        loaded.times.read.as_secs_f64(),
        loaded.times.mesh.as_secs_f64(),
        index_time.as_secs_f64()
    );
    Ok(())
}

/// Comma-separated numbers, exactly `n` of them (or any count in `counts`).
fn numbers(text: &str, what: &str, counts: &[usize]) -> anyhow::Result<Vec<f64>> {
    let values: Vec<f64> = text
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| anyhow::anyhow!("{what} '{text}': expected comma-separated numbers"))?;
    if !counts.contains(&values.len()) {
        anyhow::bail!(
            "{what} '{text}': expected {} numbers",
            counts
                .iter()
                .map(|c| c.to_string())
                .collect::<Vec<_>>()
                .join(" or ")
        );
    }
    Ok(values)
}

fn vector(text: &Option<String>, what: &str) -> anyhow::Result<Option<[f64; 3]>> {
    text.as_deref()
        .map(|t| numbers(t, what, &[3]).map(|v| [v[0], v[1], v[2]]))
        .transpose()
}

impl RenderArgs {
    /// The flags as a partial scene (what they leave open stays None).
    fn spec(&self) -> anyhow::Result<SceneSpec> {
        let mut lights = Vec::new();
        for sun in &self.sun {
            let v = numbers(sun, "--sun", &[3, 4])?;
            lights.push(Light::Sun {
                direction: [v[0], v[1], v[2]],
                irradiance: v.get(3).copied().unwrap_or(1.0),
            });
        }
        for lamp in &self.lamp {
            let v = numbers(lamp, "--lamp", &[4, 9])?;
            let spot = (v.len() == 9).then(|| Spot {
                axis: [v[4], v[5], v[6]],
                angle: v[7],
                exponent: v[8],
            });
            lights.push(Light::Lamp {
                position: [v[0], v[1], v[2]],
                intensity: v[3],
                spot,
            });
        }
        lights.extend(self.sky.iter().map(|&radiance| Light::Sky { radiance }));
        let optical = match self.optical.as_deref() {
            None => None,
            Some(text) => {
                let v = numbers(text, "--optical", &[1, 3])?;
                if v.iter().any(|&x| x < 1.0 || x.fract() != 0.0) {
                    anyhow::bail!("--optical '{text}': cell counts are whole numbers >= 1");
                }
                Some(if v.len() == 1 {
                    [v[0] as usize; 3]
                } else {
                    [v[0] as usize, v[1] as usize, v[2] as usize]
                })
            }
        };
        let bins = self
            .bins
            .as_deref()
            .map(|t| numbers(t, "--bins", &[2]).map(|v| [v[0] as usize, v[1] as usize]))
            .transpose()?;
        let size = match self.size.as_deref() {
            None => None,
            Some(text) => {
                let (w, h) = text
                    .split_once(['x', 'X'])
                    .ok_or_else(|| anyhow::anyhow!("--size '{text}': expected WxH"))?;
                Some([w.trim().parse()?, h.trim().parse()?])
            }
        };
        let reflectance = self
            .reflectance
            .as_deref()
            .map(|t| {
                numbers(t, "--reflectance", &[1, 3]).map(|v| {
                    if v.len() == 3 {
                        luminance([v[0], v[1], v[2]])
                    } else {
                        v[0]
                    }
                })
            })
            .transpose()?;
        Ok(SceneSpec {
            method: self.method.clone(),
            field: self.field.clone(),
            surfaces: (!self.surfaces.is_empty()).then(|| self.surfaces.clone()),
            reflectance,
            array: self.array.clone(),
            range: self.range.map(|(lo, hi)| [lo, hi]),
            log: self.log.then_some(true),
            above: self.above.map(|a| match a {
                OutsideArg::Clamp => "clamp".to_string(),
                OutsideArg::Cut => "cut".to_string(),
            }),
            sigma: self.sigma,
            kappa: self.kappa,
            kappa_render: self.kappa_render,
            phase: self.phase.clone(),
            lights: (!lights.is_empty()).then_some(lights),
            optical,
            bins,
            rays: self.rays,
            estimator: self.estimator.clone(),
            camera_position: vector(&self.camera_position, "--camera-position")?,
            focal_point: vector(&self.focal_point, "--focal-point")?,
            view_up: vector(&self.view_up, "--view-up")?,
            view_angle: self.view_angle,
            size,
            spp: self.spp,
            background: self.background,
            exposure: self.exposure,
            seed: self.seed,
            grid_interpolation: self.grid_interpolation.clone(),
            samples: self.input.samples,
            sample_interpolation: self.input.interpolation,
            slab_thickness: self.input.slab_thickness,
            nan: self.input.nan,
            cell_data: self.input.cell_data,
            time: self.input.time,
            step: self.input.step,
        })
    }
}

/// Progress bars on stderr, one per stage.
struct Bars {
    quiet: bool,
    bar: Mutex<Option<ProgressBar>>,
}

impl Progress for Bars {
    fn start(&self, stage: &str, total: u64) {
        if self.quiet {
            return;
        }
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        bar.set_style(
            ProgressStyle::with_template(
                "{msg:18} [{bar:40}] {percent:>3}% {elapsed_precise} (eta {eta})",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar.set_message(stage.to_string());
        *self.bar.lock().expect("not poisoned") = Some(bar);
    }

    fn advance(&self, n: u64) {
        if let Some(bar) = self.bar.lock().expect("not poisoned").as_ref() {
            bar.inc(n);
        }
    }

    fn finish(&self) {
        if let Some(bar) = self.bar.lock().expect("not poisoned").take() {
            bar.finish();
        }
    }
}

/// What a render and a convergence study share: the thread pool, the scene spec (file,
/// then flags), the field and the surfaces.
struct Inputs {
    spec: SceneSpec,
    loaded: FieldFile,
    surfaces: Option<Surfaces>,
    load_time: f64,
}

fn load_inputs(args: &RenderArgs) -> anyhow::Result<Inputs> {
    if let Some(threads) = args.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build_global()?;
    }
    let from_file = match &args.scene {
        Some(path) => SceneSpec::read(path)?,
        None => SceneSpec::default(),
    };
    let spec = from_file.overlaid_by(args.spec()?);
    let Some(field) = spec.field.clone() else {
        anyhow::bail!("no field: give FIELD (a mesh or grid file) or field = \"...\" in --scene");
    };
    let start = Instant::now();
    let array: ArraySpec = match &spec.array {
        Some(text) => text.parse().map_err(|e: String| anyhow::anyhow!(e))?,
        None => ArraySpec::default(),
    };
    let options = spec.load_options();
    let loaded = FieldFile::load(&field, &array, &options)?;
    note_time_step(&field, options.time);
    if array.name.is_none() {
        note_first_array(&loaded);
    }
    note_field(&loaded, &options);
    let load_time = start.elapsed().as_secs_f64();
    let surfaces = match spec.surfaces.as_deref() {
        Some(paths) if !paths.is_empty() => {
            let mut meshes = read_surfaces(paths)?;
            if let Some(r) = spec.reflectance {
                meshes.override_reflectance(r);
            }
            Some(Surfaces::new(meshes))
        }
        _ => None,
    };
    Ok(Inputs {
        spec,
        loaded,
        surfaces,
        load_time,
    })
}

fn render(args: &RenderArgs) -> anyhow::Result<()> {
    if args.output.is_none() && !args.print_scene {
        anyhow::bail!("no output: give -o IMAGE.png or IMAGE.exr (or --print-scene)");
    }
    let start = Instant::now();
    let Inputs {
        spec,
        loaded,
        surfaces,
        load_time,
    } = load_inputs(args)?;
    let source: &dyn FieldSource = match &loaded {
        FieldFile::Mesh(m) => m,
        FieldFile::Grid(g) => g,
    };
    let scene = Scene::resolve(spec, source, surfaces.as_ref().map(Surfaces::bounds))?;
    if args.print_scene {
        print!("{}", scene.spec.to_toml());
    }
    let Some(output) = &args.output else {
        return Ok(());
    };
    let bars = Bars {
        quiet: args.quiet,
        bar: Mutex::new(None),
    };
    if scene.method == Method::PathTrace
        && (args.illumination.is_some() || args.save_illumination.is_some())
    {
        anyhow::bail!("--method pathtrace has no pass 1: it neither reads nor writes illumination");
    }
    let t = Instant::now();
    let (index, grid_medium) = match &loaded {
        FieldFile::Mesh(m) => (Some(MeshIndex::build_deferred(&m.mesh)), None),
        FieldFile::Grid(g) => (
            None,
            Some(GridMedium::new(
                &g.grid,
                scene.grid_interpolation,
                scene.transfer,
            )?),
        ),
    };
    let index_time = t.elapsed().as_secs_f64();
    let surfaces = surfaces.as_ref();
    // Only a run that reads or writes an illumination needs its header (the fingerprints).
    let header =
        (args.illumination.is_some() || args.save_illumination.is_some()).then(|| {
            match (&loaded, &index, &grid_medium) {
                (FieldFile::Mesh(m), Some(index), _) => twopass::illumination_header(
                    &TetMedium::new(&m.mesh, &m.field, index, scene.transfer),
                    &scene,
                    surfaces,
                ),
                (_, _, Some(medium)) => twopass::illumination_header(medium, &scene, surfaces),
                _ => unreachable!("a mesh has an index, a grid a medium"),
            }
        });
    let (saved, illumination_read) = match (&args.illumination, &header) {
        (Some(path), Some(header)) => {
            let t = Instant::now();
            let saved = Illumination::load(path, header, &scene.phase)?;
            (Some(saved), t.elapsed().as_secs_f64())
        }
        _ => (None, 0.0),
    };
    let mut result = match (&loaded, &index, &grid_medium, scene.method) {
        (FieldFile::Mesh(m), Some(index), _, Method::TwoPass) => {
            twopass::run(m, index, &scene, saved, surfaces, &bars)
        }
        (FieldFile::Mesh(m), Some(index), _, Method::PathTrace) => {
            twopass::run_pathtrace(m, index, &scene, surfaces, &bars)
        }
        (FieldFile::Grid(g), _, Some(medium), method) => {
            let report = RunReport::new(g, &scene);
            if method == Method::TwoPass {
                twopass::run_medium(
                    medium,
                    &scene,
                    scene.sphere,
                    saved,
                    surfaces,
                    &bars,
                    report,
                    start,
                )
            } else {
                twopass::pathtrace_medium(medium, &scene, surfaces, &bars, report, start)
            }
        }
        _ => unreachable!("a mesh has an index, a grid a medium"),
    };
    match (&args.save_illumination, &result.illumination, &header) {
        (Some(path), Some(illumination), Some(header)) => illumination.save(path, header)?,
        (Some(path), None, _) => eprintln!(
            "meshhaze: warning: {} not written: this scene ran no pass 1 ({})",
            path.display(),
            result.pass1_skipped.unwrap_or("none was needed")
        ),
        _ => {}
    }
    let exposure = match scene.exposure {
        Some(ev) => Exposure::Ev(ev),
        None => Exposure::Auto,
    };
    let ev = write_image(output, &result.image, exposure)?;
    let report = &mut result.report;
    report.timings.load = load_time;
    report.timings.index = index_time;
    report.timings.illumination_read = illumination_read;
    report.memory.index = index.as_ref().map_or(0, MeshIndex::memory_bytes);
    report.memory.peak_resident = peak_memory_bytes();
    report.exposure_ev = ev;
    if !args.quiet {
        let e = &report.energy;
        if let Some(pass1) = &report.pass1 {
            eprintln!(
                "meshhaze: pass 1: {} photons, {} interceptions in {:.2} s; energy (W): emitted {:.6e}, absorbed {:.6e}, escaped {:.6e}",
                pass1.photons,
                pass1.interceptions,
                pass1.seconds,
                e.emitted,
                e.absorbed_medium,
                e.escaped
            );
        }
        eprintln!(
            "meshhaze: pass 2: {} camera rays in {:.2} s",
            report.pass2.camera_rays, report.pass2.seconds
        );
    }
    if let Some(ev) = ev {
        eprintln!(
            "meshhaze: wrote {} (exposure {ev:+.2} EV{})",
            output.display(),
            if scene.exposure.is_none() {
                ", automatic"
            } else {
                ""
            }
        );
    } else {
        eprintln!("meshhaze: wrote {} (linear radiance)", output.display());
    }
    if let Some(path) = &args.report {
        report.timings.total = start.elapsed().as_secs_f64();
        report.write(path)?;
    }
    Ok(())
}

fn converge(args: &ConvergeArgs) -> anyhow::Result<()> {
    let Inputs {
        spec,
        loaded,
        surfaces,
        ..
    } = load_inputs(&args.scene)?;
    let FieldFile::Mesh(loaded) = loaded else {
        anyhow::bail!(
            "converge studies a tet mesh; a voxel grid is compared with `meshhaze compare`"
        );
    };
    let index = MeshIndex::build(&loaded.mesh);
    let bars = Bars {
        quiet: args.scene.quiet,
        bar: Mutex::new(None),
    };
    let bounds = surfaces.as_ref().map(Surfaces::bounds);
    let base = Scene::resolve(spec.clone(), &loaded, bounds)?;
    let (width, height) = (base.camera.width, base.camera.height);
    let reference = match args.reference.as_slice() {
        [one] => converge::Reference::single(converge::read_reference(one, width, height)?),
        [a, b] => converge::Reference::from_halves(
            &converge::read_reference(a, width, height)?,
            &converge::read_reference(b, width, height)?,
        ),
        _ => {
            let spp = (args.reference_spp / 2).max(1);
            std::fs::create_dir_all(&args.out_dir)?;
            let mut halves = Vec::new();
            for (half, name) in ["reference_a.exr", "reference_b.exr"].iter().enumerate() {
                let scene = Scene::resolve(
                    SceneSpec {
                        method: Some("pathtrace".into()),
                        spp: Some(spp),
                        seed: Some(base.seed ^ (0x5eed + half as u64)),
                        ..spec.clone()
                    },
                    &loaded,
                    bounds,
                )?;
                let result =
                    twopass::run_pathtrace(&loaded, &index, &scene, surfaces.as_ref(), &bars);
                write_image(&args.out_dir.join(name), &result.image, Exposure::Auto)?;
                eprintln!(
                    "meshhaze: reference half {}: {spp} spp in {:.1} s",
                    half + 1,
                    result.report.pass2.seconds
                );
                halves.push(result.image);
            }
            let reference = converge::Reference::from_halves(&halves[0].pixels, &halves[1].pixels);
            let mean = meshhaze::pass::render::Image {
                pixels: reference.pixels.clone(),
                ..halves[0].clone()
            };
            write_image(&args.out_dir.join("reference.exr"), &mean, Exposure::Auto)?;
            reference
        }
    };
    eprintln!(
        "meshhaze: reference noise {:.2} % relative RMSE{}",
        100.0 * reference.relative_noise(),
        if reference.noise_variance > 0.0 {
            " (subtracted)"
        } else {
            " (unknown: one image)"
        }
    );
    let bins = args
        .sweep_bins
        .iter()
        .map(|t| {
            let (a, b) = t
                .split_once(['x', 'X'])
                .ok_or_else(|| anyhow::anyhow!("--sweep-bins '{t}': expected NTHETAxNPHI"))?;
            Ok([a.trim().parse()?, b.trim().parse()?])
        })
        .collect::<anyhow::Result<Vec<[usize; 2]>>>()?;
    let estimators = args
        .sweep_estimator
        .iter()
        .map(|text| text.parse())
        .collect::<meshhaze::Result<Vec<_>>>()?;
    let sweep = converge::Sweep {
        rays: args.sweep_rays.clone(),
        estimators,
        split_noise: args.split_noise,
        optical: args.sweep_optical.clone(),
        bins,
        spp: args.sweep_spp.clone(),
    };
    let points = converge::sweep(
        &loaded,
        &index,
        &spec,
        surfaces.as_ref(),
        &sweep,
        &reference,
        &bars,
    )?;
    converge::write_outputs(&args.out_dir, &points, &reference)?;
    print!(
        "{}",
        std::fs::read_to_string(args.out_dir.join("converge.md"))?
    );
    eprintln!(
        "meshhaze: wrote converge.csv, converge.md, converge.png, converge.svg in {}",
        args.out_dir.display()
    );
    Ok(())
}

/// Says which array is rendered when none was named.
fn note_first_array(loaded: &FieldFile) {
    let (name, which) = match loaded {
        FieldFile::Mesh(m) if m.source == Association::Cell => {
            (&m.field.name, "the first array, there being no point array")
        }
        FieldFile::Mesh(m) => (&m.field.name, "the first point array"),
        FieldFile::Grid(g) => (&g.grid.name, "the first array"),
    };
    eprintln!("meshhaze: rendering '{name}' ({which}; choose another with --array)");
}

/// Says how a mesh's field was made: from cell data, with non-finite values replaced or
/// their tets left out, and when `--cell-data constant` has nothing to act on.
fn note_field(loaded: &FieldFile, options: &LoadOptions) {
    let FieldFile::Mesh(m) = loaded else {
        return;
    };
    match m.source {
        Association::Cell => eprintln!("meshhaze: {}", cell_data_note(m)),
        Association::Point if options.cell_data == CellData::Constant => eprintln!(
            "meshhaze: '{}' is point data: --cell-data constant applies to cell arrays only",
            m.field.name
        ),
        Association::Point => {}
    }
    if let Some(p) = &m.parents {
        eprintln!("meshhaze: {}", parent_note(p));
    }
    let n = m.non_finite;
    if n.values > 0 {
        eprintln!(
            "meshhaze: '{}' has {} non-finite values: {}",
            m.field.name,
            n.values,
            match (n.policy, m.scatter.is_some()) {
                (NanPolicy::SkipCells, true) => "those samples left out (--nan skip-cells)".into(),
                (NanPolicy::SkipCells, false) => format!(
                    "{} tets that touch them left out (--nan skip-cells)",
                    n.tets_left_out
                ),
                _ => "taken as 0 (--nan zero)".to_string(),
            }
        );
    }
}

/// How a cell array became the field.
fn cell_data_note(m: &meshhaze::io::FieldMesh) -> String {
    if m.field.cell_values().is_some() {
        format!(
            "'{}' is cell data: each cell's value, constant over its tets (--cell-data constant)",
            m.field.name
        )
    } else {
        format!(
            "'{}' is cell data: averaged to the nodes, weighted by the tets' volumes (--cell-data nodal, the default; --cell-data constant keeps each cell's value)",
            m.field.name
        )
    }
}

/// Which split cells keep their own function, and how closely rays follow it.
fn parent_note(p: &meshhaze::io::ParentReport) -> String {
    let cells: Vec<String> = p
        .cells
        .iter()
        .map(|(shape, n)| format!("{n} {}", shape.name()))
        .collect();
    let estimate = if p.estimated > 0 {
        format!(
            "; for {} of them (distorted, curved, pyramids, 20-node hexahedra) it is an estimate (curved quadratic cells are walked straight, through their corners)",
            p.estimated
        )
    } else {
        String::new()
    };
    format!(
        "split cells keep their own function inside their tets: {}; rays follow it in linear pieces within {:e} of the transfer window (or of the data range, if wider){estimate}",
        cells.join(", "),
        meshhaze::optics::VALUE_TOLERANCE
    )
}

fn print_bounds(b: meshhaze::geometry::Bounds) {
    println!(
        "bounds: x [{:.6}, {:.6}]  y [{:.6}, {:.6}]  z [{:.6}, {:.6}]",
        b.min.x, b.max.x, b.min.y, b.max.y, b.min.z, b.max.z
    );
}

fn print_arrays(arrays: &[meshhaze::io::DataArray]) {
    println!("arrays:");
    for array in arrays {
        let association = match array.association {
            Association::Point => "point",
            Association::Cell => "cell",
        };
        let (lo, hi) = array.range(None);
        let what = if array.components == 1 {
            "range"
        } else {
            "magnitude range"
        };
        let nan = match array.first_non_finite {
            Some((i, place)) => {
                let count = array.values.iter().filter(|v| !v.is_finite()).count();
                format!(
                    ", {count} non-finite value{}, the first at tuple {} ({place})",
                    if count == 1 { "" } else { "s" },
                    i / array.components
                )
            }
            None => String::new(),
        };
        println!(
            "  '{}' ({association}, {} component{}): {what} [{lo:.6e}, {hi:.6e}]{nan}",
            array.name,
            array.components,
            if array.components == 1 { "" } else { "s" }
        );
    }
}

/// How scattered samples became the mesh.
fn print_scatter(r: &ScatterReport) {
    println!(
        "samples: {} points, {} duplicates merged (their values averaged)",
        r.samples, r.duplicates
    );
    println!("  arranged as {:?}: {}", r.arrangement, r.reason);
    match r.arrangement {
        Arrangement::Layers => println!(
            "  {} horizontal layers, each triangulated and interpolated onto a common triangulation ({} of its nodes outside a layer's hull: prisms there left out)",
            r.layers, r.undefined_layer_nodes
        ),
        Arrangement::Slab => println!(
            "  one plane: a slab {:.6e} thick (--slab-thickness)",
            r.slab_thickness
        ),
        _ => println!("  3D Delaunay tetrahedralisation; linear in each tet, 0 outside the hull"),
    }
    println!(
        "  {} nodes, {} tets, volume {:.6e}, built in {:.3} s",
        r.nodes, r.tets, r.hull_volume, r.seconds
    );
}

fn grid_info(field: &FieldArgs, file: &GridFile) -> anyhow::Result<()> {
    let grid = &file.grid;
    let transfer = field.transfer(file)?;
    println!("file: {}", file.path.display());
    let [nx, ny, nz] = grid.dims;
    println!(
        "grid: {nx}x{ny}x{nz} points, origin {}, spacing {}; values at {:?} ({} samples, {} without data)",
        grid.origin,
        grid.spacing,
        grid.sampling,
        grid.values().len(),
        grid.missing()
    );
    print_arrays(&file.arrays);
    let (lo, hi) = grid.range();
    println!("field: '{}', range [{lo:.6e}, {hi:.6e}]", grid.name);
    let (w_lo, w_hi) = transfer.window();
    println!(
        "density: window [{w_lo:.6e}, {w_hi:.6e}], {:?} scale, above the window {:?}",
        transfer.scale(),
        transfer.above()
    );
    print_bounds(grid.bounds());
    println!(
        "memory: values {}; peak resident {}",
        format_bytes(grid.memory_bytes() as u64),
        peak_memory_bytes().map_or("unknown".into(), format_bytes)
    );
    println!("time: read {:.3} s", file.times.read.as_secs_f64());
    Ok(())
}

/// Writes tets and point arrays as .vtu or legacy .vtk, by the output's extension.
fn write_mesh(
    path: &Path,
    nodes: &[DVec3],
    tets: &[[u32; 4]],
    arrays: &[(&str, &[f64])],
) -> anyhow::Result<()> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("vtu") => meshhaze::io::vtu::write(path, nodes, tets, arrays)?,
        Some("vtk") => vtk_legacy::write(path, nodes, tets, arrays)?,
        _ => anyhow::bail!(
            "{}: write .vtu (VTK XML) or .vtk (legacy VTK)",
            path.display()
        ),
    }
    Ok(())
}

/// `meshhaze tetrahedralize SAMPLES -o mesh.vtu`.
fn tetrahedralize(args: &TetrahedralizeArgs) -> anyhow::Result<()> {
    let loaded = args.field.load_mesh()?;
    let Some(scatter) = &loaded.scatter else {
        anyhow::bail!(
            "{}: already a mesh with volume cells; tetrahedralize takes scattered samples",
            loaded.path.display()
        );
    };
    print_scatter(scatter);
    write_mesh(
        &args.output,
        loaded.mesh.nodes(),
        &loaded.mesh.tets().collect::<Vec<_>>(),
        &[(&loaded.field.name, loaded.field.values())],
    )?;
    eprintln!("meshhaze: wrote {}", args.output.display());
    Ok(())
}

/// `meshhaze resample FIELD --onto MESH -o out.vtu`.
fn resample_onto(args: &ResampleArgs, onto: &Path) -> anyhow::Result<()> {
    let loaded = args.field.load_mesh()?;
    let target = meshhaze::io::read_mesh_data(onto)?;
    if target.tets.is_empty() {
        anyhow::bail!("{}: no tetrahedra to resample onto", onto.display());
    }
    let index = MeshIndex::build(&loaded.mesh);
    let bars = Bars {
        quiet: args.quiet,
        bar: Mutex::new(None),
    };
    let start = Instant::now();
    let nodes = &target.nodes;
    bars.start("resampling", nodes.len() as u64);
    let mut values = meshhaze::field::resample::sample_points(
        &loaded.mesh,
        &loaded.field,
        &index,
        nodes,
        &|n| bars.advance(n),
    );
    bars.finish();
    let outside = values.iter().filter(|v| v.is_nan()).count();
    for v in values.iter_mut().filter(|v| v.is_nan()) {
        *v = args.outside;
    }
    // The target's own scalar point arrays go along; the new array is last.
    let mut arrays: Vec<(&str, &[f64])> = target
        .arrays
        .iter()
        .filter(|a| a.association == Association::Point && a.components == 1)
        .filter(|a| a.name != loaded.field.name)
        .map(|a| (a.name.as_str(), a.values.as_slice()))
        .collect();
    arrays.push((&loaded.field.name, &values));
    write_mesh(&args.output, nodes, &target.tets, &arrays)?;
    eprintln!(
        "meshhaze: '{}' at the {} nodes of {} in {:.2} s ({outside} outside the field's mesh, set to {}); wrote {}",
        loaded.field.name,
        nodes.len(),
        onto.display(),
        start.elapsed().as_secs_f64(),
        args.outside,
        args.output.display()
    );
    Ok(())
}

/// `meshhaze resample FIELD --grid N -o out.vti|out.vol`.
fn resample(args: &ResampleArgs) -> anyhow::Result<()> {
    let grid = match (&args.grid, &args.onto) {
        (_, Some(onto)) => return resample_onto(args, onto),
        (Some(grid), None) => grid,
        (None, None) => anyhow::bail!("resample needs --grid N or --onto MESH"),
    };
    let loaded = args.field.load_mesh()?;
    let transfer = args.field.transfer(&loaded)?;
    let dims = match numbers(grid, "--grid", &[1, 3])?.as_slice() {
        [n] => [*n; 3],
        [a, b, c] => [*a, *b, *c],
        _ => unreachable!("one or three numbers"),
    };
    if dims
        .iter()
        .any(|&n| n < 2.0 || n.fract() != 0.0 || n > 4096.0)
    {
        anyhow::bail!("--grid '{grid}': whole numbers from 2 to 4096 per axis");
    }
    let dims = dims.map(|n| n as usize);
    let index = MeshIndex::build(&loaded.mesh);
    let bars = Bars {
        quiet: args.quiet,
        bar: Mutex::new(None),
    };
    let start = Instant::now();
    bars.start("resampling", dims.iter().product::<usize>() as u64);
    let grid = meshhaze::field::resample::resample(
        &loaded.mesh,
        &loaded.field,
        &index,
        loaded.mesh.bounds(),
        dims,
        &|n| bars.advance(n),
    )?;
    bars.finish();
    let seconds = start.elapsed().as_secs_f64();
    let extension = args
        .output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("vti") => meshhaze::io::vti::write(&args.output, &grid)?,
        Some("vol") => meshhaze::io::vol::write(&args.output, &grid, &transfer)?,
        _ => anyhow::bail!(
            "{}: write .vti (VTK ImageData, the values) or .vol (Mitsuba 3, the density)",
            args.output.display()
        ),
    }
    eprintln!(
        "meshhaze: resampled '{}' at {}x{}x{} points in {seconds:.2} s ({} outside the mesh); wrote {}",
        grid.name,
        dims[0],
        dims[1],
        dims[2],
        grid.missing(),
        args.output.display()
    );
    Ok(())
}

/// `meshhaze compare FIELD [SURFACES] --grid 32,64,128 --out-dir DIR`.
fn compare(args: &CompareArgs) -> anyhow::Result<()> {
    let Inputs {
        spec,
        loaded,
        surfaces,
        ..
    } = load_inputs(&args.scene)?;
    let FieldFile::Mesh(loaded) = loaded else {
        anyhow::bail!("compare renders a tet mesh against grid versions of it; give a mesh");
    };
    let index = MeshIndex::build(&loaded.mesh);
    let scene = Scene::resolve(spec, &loaded, surfaces.as_ref().map(Surfaces::bounds))?;
    if scene.method != Method::TwoPass {
        anyhow::bail!("compare uses the two-pass method");
    }
    let bars = Bars {
        quiet: args.scene.quiet,
        bar: Mutex::new(None),
    };
    let comparison = meshhaze::report::compare::compare(
        &loaded,
        &index,
        &scene,
        surfaces.as_ref(),
        &args.grid,
        scene.grid_interpolation,
        &bars,
    )?;
    let command: Vec<String> = std::env::args().collect();
    meshhaze::report::compare::write_outputs(&args.out_dir, &comparison, &command.join(" "))?;
    print!(
        "{}",
        std::fs::read_to_string(args.out_dir.join("compare.md"))?
    );
    eprintln!(
        "meshhaze: wrote compare.md, compare.csv, difference_N.png and sheet.png in {}",
        args.out_dir.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Some(Command::Info(args)) => info(args),
        Some(Command::Converge(args)) => converge(args),
        Some(Command::Resample(args)) => resample(args),
        Some(Command::Tetrahedralize(args)) => tetrahedralize(args),
        Some(Command::Compare(args)) => compare(args),
        None => render(&cli.render),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("meshhaze: error: {error:#}");
            ExitCode::FAILURE
        }
    }
}

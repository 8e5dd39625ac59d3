//! The meshhaze command line: parse, call the library, print. Rendering (`meshhaze FIELD
//! [SURFACE...] -o out.png`) keeps the top level; other jobs are subcommands.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand, ValueEnum};

use meshhaze::accel::MeshIndex;
use meshhaze::field::{Outside, Scale, Transfer};
use meshhaze::io::{ArraySpec, Association, FieldMesh, vtk_legacy};
use meshhaze::report::{format_bytes, peak_memory_bytes};

#[derive(Parser)]
#[command(
    name = "meshhaze",
    version,
    about = "Scalar fields on tetrahedral meshes as physically lit haze"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Describe a field file: nodes, cells by type, arrays, bounds, mesh quality, memory, load time.
    Info(InfoArgs),
}

#[derive(Clone, Copy, ValueEnum)]
enum OutsideArg {
    /// Values above the window have density 1.
    Clamp,
    /// Values above the window have density 0 (show only a part of the field).
    Cut,
}

/// The field and how its values become density.
#[derive(Args)]
struct FieldArgs {
    /// The field: a legacy VTK unstructured grid (.vtk) or a TetGen mesh (.node/.ele).
    field: PathBuf,
    /// The point array to render: NAME, NAME:K (component K) or NAME:magnitude; for TetGen
    /// the attribute index. Default: the first point array (vectors as their magnitude).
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
    fn load(&self) -> anyhow::Result<FieldMesh> {
        let spec = self.array.clone().unwrap_or_default();
        let loaded = FieldMesh::load(&self.field, &spec)?;
        if spec.name.is_none() {
            eprintln!(
                "meshhaze: rendering '{}' (the first point array; choose another with --array)",
                loaded.field.name
            );
        }
        Ok(loaded)
    }

    fn transfer(&self, loaded: &FieldMesh) -> anyhow::Result<Transfer> {
        let (lo, hi) = self.range.unwrap_or_else(|| loaded.field.range());
        let scale = if self.log { Scale::Log } else { Scale::Linear };
        let above = match self.above {
            OutsideArg::Clamp => Outside::Clamp,
            OutsideArg::Cut => Outside::Cut,
        };
        Ok(Transfer::new(lo, hi, scale, above)?)
    }
}

fn info(args: &InfoArgs) -> anyhow::Result<()> {
    let loaded = args.field.load()?;
    let start = Instant::now();
    let index = MeshIndex::build(&loaded.mesh);
    let index_time = start.elapsed();
    let transfer = args.field.transfer(&loaded)?;
    let mesh = &loaded.mesh;
    let stats = mesh.stats();

    println!("file: {}", loaded.path.display());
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
    println!("arrays:");
    for array in &loaded.arrays {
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
            Some((i, place)) => format!(
                ", non-finite value at tuple {} ({place})",
                i / array.components
            ),
            None => String::new(),
        };
        println!(
            "  '{}' ({association}, {} component{}): {what} [{lo:.6e}, {hi:.6e}]{nan}",
            array.name,
            array.components,
            if array.components == 1 { "" } else { "s" }
        );
    }
    let (lo, hi) = loaded.field.range();
    println!("field: '{}', range [{lo:.6e}, {hi:.6e}]", loaded.field.name);
    let (w_lo, w_hi) = transfer.window();
    let empty = mesh
        .tets()
        .iter()
        .filter(|tet| {
            tet.iter()
                .all(|&n| transfer.density(loaded.field.value(n)) == 0.0)
        })
        .count();
    println!(
        "density: window [{w_lo:.6e}, {w_hi:.6e}], {:?} scale, above the window {:?}; {empty} of {} tets are empty (density 0 at all four nodes)",
        transfer.scale(),
        transfer.above(),
        mesh.tet_count()
    );
    let b = mesh.bounds();
    println!(
        "bounds: x [{:.6}, {:.6}]  y [{:.6}, {:.6}]  z [{:.6}, {:.6}]",
        b.min.x, b.max.x, b.min.y, b.max.y, b.min.z, b.max.z
    );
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
        "time: read {:.3} s, orientation + adjacency {:.3} s, BVHs {:.3} s",
        loaded.times.read.as_secs_f64(),
        loaded.times.mesh.as_secs_f64(),
        index_time.as_secs_f64()
    );
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Info(args) => info(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("meshhaze: error: {error:#}");
            ExitCode::FAILURE
        }
    }
}

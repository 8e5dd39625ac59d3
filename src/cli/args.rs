//! The command line's words: clap's definitions of every command and flag, and how the
//! rendering flags become a partial scene ([`RenderArgs::spec`]), the typed configuration
//! the library takes. Nothing here renders.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use meshhaze::Error;
use meshhaze::colour::{GreyOrColour, Rgb};
use meshhaze::field::Outside;
use meshhaze::image::display::{ExposureKey, ToneCurve};
use meshhaze::io::{ArraySpec, CellData, LoadOptions, NanPolicy, TimeChoice};
use meshhaze::light::{Light, Spot};
use meshhaze::optics::grid_medium::GridInterpolation;
use meshhaze::pass::share::Part;
use meshhaze::pass::tally::Estimator;
use meshhaze::scatter::{Arrangement, Interpolation, ScatterOptions};
use meshhaze::scene::BandSpec;
use meshhaze::scene::{Method, PhaseSpec, SceneSpec, StepSpec};

#[derive(Parser)]
#[command(
    name = "meshhaze",
    version,
    about = "Scalar fields on tetrahedral meshes as physically lit haze",
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub render: RenderArgs,
}

/// `meshhaze FIELD [SURFACE...] -o out.png`: the two-pass haze render.
#[derive(Args)]
pub struct RenderArgs {
    /// The field: a mesh (.vtk, .vtu, TetGen .node/.ele), a voxel grid (.vti, .nrrd, .nhdr,
    /// STRUCTURED_POINTS .vtk) or scattered samples (.csv, .tsv, .txt, .xyz, POLYDATA .vtk,
    /// .node alone); may also come from --scene.
    pub field: Option<PathBuf>,
    /// Solid surfaces: OBJ (.obj) or glTF (.gltf, .glb) files; a floor receives the haze's shadow.
    pub surfaces: Vec<PathBuf>,
    /// Diffuse reflectance replacing the surfaces' materials: R (grey), R,G,B or R:G:B (linear),
    /// or #RRGGBB (sRGB).
    #[arg(long)]
    pub reflectance: Option<String>,
    /// twopass (default: the two-pass method) or pathtrace (the unbiased reference).
    #[arg(long, value_parser = typed::<Method>)]
    pub method: Option<Method>,
    /// The image: .png (exposed, sRGB) or .exr (linear radiance).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// The array: NAME, NAME:K or NAME:magnitude, then @point or @cell where both exist;
    /// a cell array is averaged to the nodes by volume or, with --cell-data constant, kept
    /// per cell (default: the first point array).
    #[arg(long)]
    pub array: Option<String>,
    /// The value window LO,HI mapped to density 0..1 (default: the data range).
    #[arg(long, value_parser = parse_range, allow_hyphen_values = true)]
    pub range: Option<(f64, f64)>,
    /// Map the window logarithmically.
    #[arg(long)]
    pub log: bool,
    /// What values above the window become (default clamp).
    #[arg(long, value_enum)]
    pub above: Option<OutsideArg>,
    /// The haze's scattering colour by value: a built-in map (cool-to-warm, viridis, inferno,
    /// plasma, black-body, jet, rainbow, grayscale, or ParaView's names), a ParaView preset
    /// file (.json), or one colour (#RRGGBB or R:G:B). Read over the --range window.
    #[arg(long)]
    pub colormap: Option<String>,
    /// The density's factor at evenly spaced points of the --range window, F0,F1,...,
    /// each in [0, 1], linear between them (PyVista's opacity transfer; 2 to 1024 values).
    /// "1,0" makes the low values the densest.
    #[arg(long, allow_hyphen_values = true)]
    pub opacity: Option<String>,
    /// Only values in [LO, HI] are haze, scattering COLOR (#RRGGBB or R:G:B; default: the
    /// colour map's colour). Repeatable; a value in several bands takes the first one's colour.
    #[arg(long, allow_hyphen_values = true)]
    pub band: Vec<String>,
    /// Keep the haze on the side of the plane through (PX, PY, PZ) that the normal
    /// (NX, NY, NZ) points to, as ParaView's Clip (repeatable: the haze is kept where every
    /// plane keeps it).
    #[arg(long, allow_hyphen_values = true)]
    pub clip_plane: Vec<String>,
    /// Keep the haze inside the box X0,Y0,Z0,X1,Y1,Z1.
    #[arg(long, allow_hyphen_values = true)]
    pub clip_box: Option<String>,
    /// Scattering coefficient at density 1 (1/m). Default: scaled to the field.
    #[arg(long)]
    pub sigma: Option<f64>,
    /// Absorption coefficient at density 1 (1/m), K or KR:KG:KB per channel. Default: scaled
    /// to the field.
    #[arg(long, value_parser = absorption)]
    pub kappa: Option<GreyOrColour>,
    /// Absorption used in pass 2 only (one illumination, several looks), K or KR:KG:KB.
    #[arg(long, value_parser = absorption)]
    pub kappa_render: Option<GreyOrColour>,
    /// isotropic | haze | rayleigh | hg:G | schlick:K | schlick2:R,K,K2 (default haze).
    #[arg(long, allow_hyphen_values = true, value_parser = typed::<PhaseSpec>)]
    pub phase: Option<PhaseSpec>,
    /// A sun: direction of travel DX,DY,DZ, irradiance E in W/m^2 (default 1) and a colour
    /// (#RRGGBB or R:G:B, default white). Repeatable.
    #[arg(long, allow_hyphen_values = true)]
    pub sun: Vec<String>,
    /// A lamp: X,Y,Z,I (W/sr), optionally a spot AX,AY,AZ,ANGLE,EXP, optionally a colour.
    /// Repeatable.
    #[arg(long, allow_hyphen_values = true)]
    pub lamp: Vec<String>,
    /// A goniometric lamp from an IES LM-63 (.ies) or EULUMDAT (.ldt) file:
    /// FILE@X,Y,Z[,AX,AY,AZ,ROLL][,SCALE][,COLOR]
    /// (split at the last @): at (X, Y, Z), the file's nadir along A (default 0,0,-1), its
    /// C = 0 plane ROLL degrees about it, the file's candela times SCALE (default 1/683 W/sr
    /// per cd). Repeatable.
    #[arg(long, allow_hyphen_values = true)]
    pub lamp_ies: Vec<String>,
    /// A uniform sky of radiance L (W/(m^2 sr)) from all directions, optionally L,COLOR.
    /// Repeatable.
    #[arg(long)]
    pub sky: Vec<String>,
    /// Optical voxels: N along every axis, or NX,NY,NZ (default: about cbrt(min(cells, rays/40)) along the longest, at least 6 along every axis).
    #[arg(long)]
    pub optical: Option<String>,
    /// Direction bins NTHETA,NPHI (default from the phase function: 1 for isotropic).
    #[arg(long)]
    pub bins: Option<String>,
    /// Photons of pass 1 (default 500000).
    #[arg(long)]
    pub rays: Option<u64>,
    /// How pass 1 scores scattered power: track-length (default: every part of a flight
    /// scores its integral of sigma_s) or collision (each scattering scores its power).
    #[arg(long, value_parser = typed::<Estimator>)]
    pub estimator: Option<Estimator>,
    /// Camera position X,Y,Z (default: framed on the field's bounds).
    #[arg(long, allow_hyphen_values = true)]
    pub camera_position: Option<String>,
    /// The point the camera looks at, X,Y,Z (default: the centre of the bounds).
    #[arg(long, allow_hyphen_values = true)]
    pub focal_point: Option<String>,
    /// The camera's up direction X,Y,Z (default +z).
    #[arg(long, allow_hyphen_values = true)]
    pub view_up: Option<String>,
    /// Vertical view angle in degrees (default 30).
    #[arg(long)]
    pub view_angle: Option<f64>,
    /// A ParaView camera file (.pvcc, from "Save Camera"; PyVista writes them too); the
    /// camera flags given beside it override it.
    #[arg(long)]
    pub camera: Option<PathBuf>,
    /// Parallel projection, the view S metres high from its centre to its top edge
    /// (ParaView's parallel scale).
    #[arg(long, conflicts_with = "perspective")]
    pub parallel_scale: Option<f64>,
    /// Perspective projection, where a camera file or scene asks for a parallel one.
    #[arg(long)]
    pub perspective: bool,
    /// Write the (first) camera as a ParaView camera file (.pvcc) that ParaView and PyVista
    /// read.
    #[arg(long)]
    pub save_camera: Option<PathBuf>,
    /// N frames orbiting the focal point about view up, at the camera's distance and
    /// elevation, from one pass 1.
    #[arg(long)]
    pub orbit: Option<usize>,
    /// A camera path (TOML: [[key]] tables of camera_position, focal_point, view_up,
    /// view_angle, parallel_scale, camera = "key.pvcc", time), interpolated over --frames.
    #[arg(long)]
    pub camera_path: Option<PathBuf>,
    /// Frames of a camera path (default 60).
    #[arg(long)]
    pub frames: Option<usize>,
    /// Frames per second of an animated PNG (-o NAME.apng; default 24).
    #[arg(long)]
    pub fps: Option<f64>,
    /// A time series of files, one step each: a glob such as 'step*.vtu' (quoted), in natural
    /// order; renders --step all by default.
    #[arg(long)]
    pub series: Option<String>,
    /// Image size WxH (default 512x512).
    #[arg(long)]
    pub size: Option<String>,
    /// Samples per pixel: 1 = the pixel centre, more = stratified jitter.
    #[arg(long)]
    pub spp: Option<u32>,
    /// Adaptive sampling with this tolerance (e.g. 0.02): above one sample per pixel, a pixel
    /// whose 8 neighbours' centre samples are within 2 % of its own keeps one sample and the
    /// others take --spp; at one, pixel centres are interpolated from a coarser lattice of
    /// them where it agrees within 2 %. Two-pass method only.
    #[arg(long)]
    pub adaptive: Option<f64>,
    /// Radiance seen by rays that escape: L or a colour (#RRGGBB, R:G:B; default: the sky's,
    /// else 0). Lights nothing.
    #[arg(long)]
    pub background: Option<String>,
    /// PNG exposure in EV (default: automatic, the haze's 99.5th percentile shown at 0.9;
    /// printed).
    #[arg(long, allow_hyphen_values = true)]
    pub exposure: Option<f64>,
    /// The PNG's tone curve: aces (default: ACES filmic, Narkowicz's fit), reinhard, or clip
    /// (linear, clipped at white).
    #[arg(long, value_parser = typed::<ToneCurve>)]
    pub tonemap: Option<ToneCurve>,
    /// What an automatic exposure keys on: haze (default: the haze's brightest at 0.9, the
    /// image's brightest at most 0.75) or image (the image's brightest at 0.9).
    #[arg(long, value_parser = typed::<ExposureKey>)]
    pub exposure_key: Option<ExposureKey>,
    /// The colour a PNG shows where rays leave the scene, seen through the haze: #RRGGBB,
    /// R:G:B (linear) or none (default: ParaView's grey-blue #52576E; none with a sky or
    /// --background).
    #[arg(long)]
    pub backdrop: Option<String>,
    /// Draw the legend into the PNG: the colour bar over the --range window with ticks, the
    /// array's name and the bands, as ParaView's scalar bar.
    #[arg(long)]
    pub legend: bool,
    /// Seed of every random stream (default 1).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores). The image does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// A scene file (TOML) with any of these settings; flags override it.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Print the effective scene (TOML) to stdout; without -o, print only.
    #[arg(long)]
    pub print_scene: bool,
    /// Write a JSON report of the run.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Save the pass-1 result, the surfaces' store included (versioned, checksummed, with the
    /// fingerprints of mesh and surfaces).
    #[arg(long)]
    pub save_illumination: Option<PathBuf>,
    /// Skip pass 1 and use a saved illumination (refused if made for another mesh, medium or
    /// surfaces; the camera may differ).
    #[arg(long)]
    pub illumination: Option<PathBuf>,
    /// Run part K of N of pass 1's photons (K from 1; one task of a job array) and save it
    /// with --save-illumination as a part file for `meshhaze merge`; an image (-o, only if
    /// asked) shows part K's light alone.
    #[arg(long, value_name = "K/N", value_parser = parse_part)]
    pub part: Option<Part>,
    /// For a voxel-grid field (.vti, STRUCTURED_POINTS): nearest or trilinear (default).
    #[arg(long, value_parser = typed::<GridInterpolation>)]
    pub grid_interpolation: Option<GridInterpolation>,
    #[command(flatten)]
    pub input: InputArgs,
    /// No progress bars.
    #[arg(short, long)]
    pub quiet: bool,
}

#[derive(Subcommand)]
pub enum Command {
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
    /// Explore the haze in a browser: pass 1 once (or --illumination), then every camera
    /// move is a pass 2 alone. Serves http://127.0.0.1:PORT/ and opens it.
    View(Box<ViewArgs>),
    /// Add the part files of one pass 1 (`--part K/N --save-illumination`, parts 1 to N in
    /// any order) into the illumination one whole run saves, the same bytes.
    Merge(MergeArgs),
}

#[derive(Args)]
pub struct MergeArgs {
    /// The part files, each part of the pass once.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// The illumination to write (read by --illumination).
    #[arg(short, long)]
    pub output: PathBuf,
}

#[derive(Args)]
pub struct ViewArgs {
    #[command(flatten)]
    pub scene: RenderArgs,
    /// The port (0: any free port).
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// The address to listen on; anything but loopback lets others render.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: std::net::IpAddr,
    /// Print the URL without opening a browser.
    #[arg(long)]
    pub no_browser: bool,
}

#[derive(Args)]
pub struct ResampleArgs {
    #[command(flatten)]
    pub field: FieldArgs,
    /// Points per axis: N, or NX,NY,NZ.
    #[arg(long, required_unless_present = "onto", conflicts_with = "onto")]
    pub grid: Option<String>,
    /// Interpolate the field at this mesh's nodes instead (.vtk, .vtu, .node/.ele).
    #[arg(long)]
    pub onto: Option<PathBuf>,
    /// With --onto: the value of nodes outside the field's mesh (default 0; NaN allowed).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub outside: f64,
    /// The output: .vti or .vol for --grid, .vtu or .vtk for --onto.
    #[arg(short, long)]
    pub output: PathBuf,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
}

#[derive(Args)]
pub struct TetrahedralizeArgs {
    #[command(flatten)]
    pub field: FieldArgs,
    /// The mesh file: .vtu or legacy .vtk.
    #[arg(short, long)]
    pub output: PathBuf,
}

#[derive(Args)]
pub struct CompareArgs {
    #[command(flatten)]
    pub scene: RenderArgs,
    /// Grid points per axis of each grid version.
    #[arg(long, value_delimiter = ',', default_values_t = [32usize, 64, 128])]
    pub grid: Vec<usize>,
    /// Where compare.md, compare.csv, difference_N.png and sheet.png go.
    #[arg(long)]
    pub out_dir: PathBuf,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OutsideArg {
    /// Values above the window have density 1.
    Clamp,
    /// Values above the window have density 0 (show only a part of the field).
    Cut,
}

/// The field and how its values become density.
#[derive(Args)]
pub struct FieldArgs {
    /// The field: a mesh (.vtk, .vtu, TetGen .node/.ele), a voxel grid (.vti, .nrrd, .nhdr,
    /// STRUCTURED_POINTS .vtk) or scattered samples (.csv, .tsv, .txt, .xyz, POLYDATA .vtk,
    /// .node alone).
    pub field: PathBuf,
    /// The array to render: NAME, NAME:K (component K) or NAME:magnitude, then @point or
    /// @cell where both exist; for TetGen the attribute index; cell arrays are averaged to
    /// the nodes by volume. Default: the first point array, else the first cell array
    /// (vectors as their magnitude).
    #[arg(long)]
    pub array: Option<ArraySpec>,
    /// The value window LO,HI mapped linearly to density 0..1 (default: the data range).
    #[arg(long, value_parser = parse_range, allow_hyphen_values = true)]
    pub range: Option<(f64, f64)>,
    /// Map the window logarithmically: rho = ln(v/lo) / ln(hi/lo).
    #[arg(long)]
    pub log: bool,
    /// What values above the window become.
    #[arg(long, value_enum, default_value = "clamp")]
    pub above: OutsideArg,
    #[command(flatten)]
    pub input: InputArgs,
}

/// How a file becomes a field: non-finite values, and how scattered samples (a table,
/// POLYDATA, a `.node` file alone, vertex cells) become cells.
#[derive(Args)]
pub struct InputArgs {
    /// NaN or infinite values of a mesh's field: refuse (default, naming the first),
    /// zero, or skip-cells (leave out the tets that touch one).
    #[arg(long, value_enum)]
    pub nan: Option<NanPolicy>,
    /// A cell array as the field: nodal (default: averaged to the nodes weighted by
    /// volume, then linear in each tet) or constant (each cell's own value, exact).
    #[arg(long, value_enum)]
    pub cell_data: Option<CellData>,
    /// For a .pvd collection: the time step at this time (default: the first).
    #[arg(long, conflicts_with = "step", allow_hyphen_values = true)]
    pub time: Option<f64>,
    /// For a .pvd collection (or --series): the N-th time step, from 0, in increasing time;
    /// all, or A:B (both included) for one frame each.
    #[arg(long, value_parser = typed::<StepSpec>)]
    pub step: Option<StepSpec>,
    /// Scattered samples: auto (layers if on a few horizontal planes, a slab if on one
    /// plane, else volume), volume (3D Delaunay), layers or slab.
    #[arg(long, value_enum)]
    pub samples: Option<Arrangement>,
    /// Scattered samples on layers: natural (Sibson, default) or barycentric interpolation
    /// of each layer onto the common triangulation.
    #[arg(long, value_enum)]
    pub interpolation: Option<Interpolation>,
    /// Scattered samples on one plane: the slab's thickness (default 1/20 of their extent).
    #[arg(long)]
    pub slab_thickness: Option<f64>,
}

impl OutsideArg {
    pub fn outside(self) -> Outside {
        match self {
            OutsideArg::Clamp => Outside::Clamp,
            OutsideArg::Cut => Outside::Cut,
        }
    }
}

impl InputArgs {
    /// How these flags load one field; a series of steps is refused (only rendering makes
    /// a frame of each).
    pub fn options(&self) -> meshhaze::Result<LoadOptions> {
        let step = match self.step {
            Some(StepSpec::One(n)) => Some(n),
            Some(series) => {
                return Err(usage(format!(
                    "--step {series}: this command reads one step (--step N or --time T)"
                )));
            }
            None => None,
        };
        Ok(LoadOptions {
            scatter: ScatterOptions {
                arrangement: self.samples.unwrap_or_default(),
                interpolation: self.interpolation.unwrap_or_default(),
                slab_thickness: self.slab_thickness,
            },
            nan: self.nan.unwrap_or_default(),
            cell_data: self.cell_data.unwrap_or_default(),
            time: TimeChoice::from_flags(self.time, step),
        })
    }
}

#[derive(Args)]
pub struct ConvergeArgs {
    #[command(flatten)]
    pub scene: RenderArgs,
    /// Where converge.csv, converge.md, converge.png, converge.svg (and reference.exr) go.
    #[arg(long)]
    pub out_dir: PathBuf,
    /// A converged reference image (.exr), or two independent ones A.exr,B.exr whose
    /// difference measures the reference's own noise (subtracted from every error); default:
    /// path-traced in two halves of --reference-spp / 2 each.
    #[arg(long, value_delimiter = ',', num_args = 1..=2)]
    pub reference: Vec<PathBuf>,
    /// Paths per pixel of the path-traced reference (both halves together).
    #[arg(long, default_value_t = 256)]
    pub reference_spp: u32,
    /// Photons of the two-pass points.
    #[arg(long, value_delimiter = ',', default_values_t = [20_000u64, 80_000, 320_000, 1_280_000])]
    pub sweep_rays: Vec<u64>,
    /// Optical cells along every axis (default: the scene's).
    #[arg(long, value_delimiter = ',')]
    pub sweep_optical: Vec<usize>,
    /// Direction bins as NTHETAxNPHI (default: the scene's).
    #[arg(long, value_delimiter = ',', value_parser = parse_bins)]
    pub sweep_bins: Vec<[usize; 2]>,
    /// Pass 1's estimators of the two-pass points, track-length and/or collision (default:
    /// the scene's).
    #[arg(long, value_delimiter = ',', value_parser = typed::<Estimator>)]
    pub sweep_estimator: Vec<Estimator>,
    /// Render every two-pass point twice (seeds s and s + 1) to split its error into noise
    /// and bias; the reach table then says where the bias stops a family.
    #[arg(long)]
    pub split_noise: bool,
    /// Paths per pixel of the path-tracer points.
    #[arg(long, value_delimiter = ',', default_values_t = [1u32, 4, 16, 64])]
    pub sweep_spp: Vec<u32>,
}

#[derive(Args)]
pub struct InfoArgs {
    #[command(flatten)]
    pub field: FieldArgs,
}

/// K/N, 1 <= K <= N, as the part (K - 1) of N.
fn parse_part(text: &str) -> Result<Part, String> {
    let bad = || format!("'{text}': expected K/N with 1 <= K <= N, e.g. 3/8");
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let k: u64 = k.trim().parse().map_err(|_| bad())?;
    let count: u64 = n.trim().parse().map_err(|_| bad())?;
    if k == 0 || k > count {
        return Err(bad());
    }
    Ok(Part {
        index: k - 1,
        count,
    })
}

/// NTHETAxNPHI.
fn parse_bins(text: &str) -> Result<[usize; 2], String> {
    let bad = || format!("'{text}': expected NTHETAxNPHI");
    let (a, b) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    Ok([
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    ])
}

/// LO,HI.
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

pub fn numbers(text: &str, what: &str, counts: &[usize]) -> meshhaze::Result<Vec<f64>> {
    let values: Vec<f64> = text
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| usage(format!("{what} '{text}': expected comma-separated numbers")))?;
    if !counts.contains(&values.len()) {
        return Err(usage(format!(
            "{what} '{text}': expected {} numbers",
            counts
                .iter()
                .map(|c| c.to_string())
                .collect::<Vec<_>>()
                .join(" or ")
        )));
    }
    Ok(values)
}

/// Comma-separated numbers (one of `counts` of them), then optionally a colour (an item that
/// starts with `#` or holds `:`): the numbers and the colour, None without one.
fn numbers_and_optional_colour(
    text: &str,
    what: &str,
    counts: &[usize],
) -> meshhaze::Result<(Vec<f64>, Option<Rgb>)> {
    match text.rsplit_once(',') {
        Some((head, last)) if Rgb::looks_like_colour(last.trim()) => {
            let colour =
                Rgb::parse(last.trim()).map_err(|e| usage(format!("{what} '{text}': {e}")))?;
            Ok((numbers(head, what, counts)?, Some(colour)))
        }
        _ => Ok((numbers(text, what, counts)?, None)),
    }
}

/// A light's numbers and its colour (white where none is given).
fn numbers_and_colour(
    text: &str,
    what: &str,
    counts: &[usize],
) -> meshhaze::Result<(Vec<f64>, Rgb)> {
    numbers_and_optional_colour(text, what, counts).map(|(v, c)| (v, c.unwrap_or(Rgb::WHITE)))
}

pub fn usage(message: impl Into<String>) -> Error {
    Error::Usage(message.into())
}

fn vector(text: &Option<String>, what: &str) -> meshhaze::Result<Option<[f64; 3]>> {
    text.as_deref()
        .map(|t| numbers(t, what, &[3]).map(|v| [v[0], v[1], v[2]]))
        .transpose()
}

/// An absorption coefficient: K, or KR:KG:KB per channel (1/m; not a display colour).
fn absorption(text: &str) -> Result<GreyOrColour, String> {
    if text.starts_with('#') {
        return Err(format!(
            "'{text}': absorption is K or KR:KG:KB in 1/m, not a display colour"
        ));
    }
    GreyOrColour::parse(text).map_err(|e| e.to_string())
}

/// A flag's value through the library's own parser (its message on failure).
fn typed<T: std::str::FromStr<Err = Error>>(text: &str) -> Result<T, String> {
    text.parse().map_err(|e: Error| e.to_string())
}

impl RenderArgs {
    /// The flags as a partial scene (what they leave open stays None).
    pub fn spec(&self) -> meshhaze::Result<SceneSpec> {
        // With --series the files are the field: every positional file is a surface.
        let surfaces: Vec<PathBuf> = match (&self.series, &self.field) {
            (Some(_), Some(first)) => std::iter::once(first.clone())
                .chain(self.surfaces.iter().cloned())
                .collect(),
            _ => self.surfaces.clone(),
        };
        let mut lights = Vec::new();
        for sun in &self.sun {
            let (v, color) = numbers_and_colour(sun, "--sun", &[3, 4])?;
            lights.push(Light::Sun {
                direction: [v[0], v[1], v[2]],
                irradiance: v.get(3).copied().unwrap_or(1.0),
                color,
            });
        }
        for lamp in &self.lamp {
            let (v, color) = numbers_and_colour(lamp, "--lamp", &[4, 9])?;
            let spot = (v.len() == 9).then(|| Spot {
                axis: [v[4], v[5], v[6]],
                angle: v[7],
                exponent: v[8],
            });
            lights.push(Light::Lamp {
                position: [v[0], v[1], v[2]],
                intensity: v[3],
                spot,
                color,
            });
        }
        for text in &self.lamp_ies {
            let (file, rest) = text.rsplit_once('@').ok_or_else(|| {
                usage(format!(
                    "--lamp-ies '{text}': write FILE@X,Y,Z[,AX,AY,AZ,ROLL][,SCALE][,COLOR]"
                ))
            })?;
            let (v, color) = numbers_and_colour(rest, "--lamp-ies", &[3, 4, 7, 8])?;
            let (axis, roll) = if v.len() >= 7 {
                ([v[3], v[4], v[5]], v[6])
            } else {
                ([0.0, 0.0, -1.0], 0.0)
            };
            let scale = if v.len() == 4 || v.len() == 8 {
                v[v.len() - 1]
            } else {
                meshhaze::light::CANDELA_TO_WATT_PER_SR
            };
            lights.push(Light::Goniometric {
                position: [v[0], v[1], v[2]],
                file: PathBuf::from(file),
                axis,
                roll,
                scale,
                color,
                checksum: 0,
                table: None,
            });
        }
        for sky in &self.sky {
            let (v, color) = numbers_and_colour(sky, "--sky", &[1])?;
            lights.push(Light::Sky {
                radiance: v[0],
                color,
            });
        }
        let bands = self
            .band
            .iter()
            .map(|text| {
                let (v, color) = numbers_and_optional_colour(text, "--band", &[2])?;
                Ok(BandSpec {
                    range: [v[0], v[1]],
                    color,
                })
            })
            .collect::<meshhaze::Result<Vec<_>>>()?;
        let six = |text: &str, what: &str| -> meshhaze::Result<[f64; 6]> {
            numbers(text, what, &[6]).map(|v| [v[0], v[1], v[2], v[3], v[4], v[5]])
        };
        let clip_planes = self
            .clip_plane
            .iter()
            .map(|t| six(t, "--clip-plane"))
            .collect::<meshhaze::Result<Vec<_>>>()?;
        let clip_box = self
            .clip_box
            .as_deref()
            .map(|t| six(t, "--clip-box"))
            .transpose()?;
        let background = self
            .background
            .as_deref()
            .map(GreyOrColour::parse)
            .transpose()?;
        let optical = match self.optical.as_deref() {
            None => None,
            Some(text) => {
                let v = numbers(text, "--optical", &[1, 3])?;
                if v.iter().any(|&x| x < 1.0 || x.fract() != 0.0) {
                    return Err(usage(format!(
                        "--optical '{text}': cell counts are whole numbers >= 1"
                    )));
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
                let bad = || usage(format!("--size '{text}': expected WxH"));
                let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
                Some([
                    w.trim().parse().map_err(|_| bad())?,
                    h.trim().parse().map_err(|_| bad())?,
                ])
            }
        };
        let reflectance = self
            .reflectance
            .as_deref()
            .map(|t| {
                if Rgb::looks_like_colour(t) {
                    return Rgb::parse(t).map(GreyOrColour::Colour);
                }
                numbers(t, "--reflectance", &[1, 3]).map(|v| {
                    if v.len() == 3 {
                        GreyOrColour::of(Rgb([v[0], v[1], v[2]]))
                    } else {
                        GreyOrColour::Grey(v[0])
                    }
                })
            })
            .transpose()?;
        Ok(SceneSpec {
            method: self.method,
            field: self.series.is_none().then(|| self.field.clone()).flatten(),
            surfaces: (!surfaces.is_empty()).then_some(surfaces),
            reflectance,
            array: self.array.clone(),
            range: self.range.map(|(lo, hi)| [lo, hi]),
            log: self.log.then_some(true),
            above: self.above.map(OutsideArg::outside),
            colormap: self.colormap.clone(),
            colormap_points: None,
            opacity: self
                .opacity
                .as_deref()
                .map(|text| {
                    text.split(',')
                        .map(|x| x.trim().parse::<f64>())
                        .collect::<Result<Vec<_>, _>>()
                        .map_err(|_| {
                            usage(format!(
                                "--opacity '{text}': expected comma-separated numbers"
                            ))
                        })
                })
                .transpose()?,
            bands: (!bands.is_empty()).then_some(bands),
            clip_planes: (!clip_planes.is_empty()).then_some(clip_planes),
            clip_box,
            sigma: self.sigma,
            kappa: self.kappa,
            kappa_render: self.kappa_render,
            phase: self.phase.clone(),
            lights: (!lights.is_empty()).then_some(lights),
            optical,
            bins,
            rays: self.rays,
            estimator: self.estimator,
            camera_position: vector(&self.camera_position, "--camera-position")?,
            focal_point: vector(&self.focal_point, "--focal-point")?,
            view_up: vector(&self.view_up, "--view-up")?,
            view_angle: self.view_angle,
            camera: self.camera.clone(),
            parallel_projection: if self.perspective {
                Some(false)
            } else {
                self.parallel_scale.map(|_| true)
            },
            parallel_scale: self.parallel_scale,
            orbit: self.orbit,
            camera_path: self.camera_path.clone(),
            frames: self.frames,
            fps: self.fps,
            size,
            spp: self.spp,
            adaptive: self.adaptive,
            background,
            backdrop: self.backdrop.clone(),
            exposure: self.exposure,
            tonemap: self.tonemap,
            exposure_key: self.exposure_key,
            legend: self.legend.then_some(true),
            seed: self.seed,
            grid_interpolation: self.grid_interpolation,
            samples: self.input.samples,
            sample_interpolation: self.input.interpolation,
            slab_thickness: self.input.slab_thickness,
            nan: self.input.nan,
            cell_data: self.input.cell_data,
            time: self.input.time,
            step: self.input.step,
            series: self.series.clone(),
        })
    }
}

impl FieldArgs {
    /// The density window these flags set, as a partial scene.
    pub fn window(&self) -> SceneSpec {
        SceneSpec {
            range: self.range.map(|(lo, hi)| [lo, hi]),
            log: Some(self.log),
            above: Some(self.above.outside()),
            ..SceneSpec::default()
        }
    }
}

//! The JSON report of a run: every parameter (the filled-in scene), timings per stage,
//! photons and interceptions, memory per structure, what was left out, and the energy
//! bookkeeping in watts.

use std::path::Path;

use crate::camera::Camera;
use crate::image::display::DisplayStats;
use crate::io::{FieldMesh, GridFile, write_atomically};
use crate::pass::energize::{EnergizeStats, EnergyBalance};
use crate::pass::render::RenderStats;
use crate::scene::{FieldSource, Scene, SceneSpec};

#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Timings {
    pub load: f64,
    pub index: f64,
    pub empty_space_skipping: f64,
    /// Shadow rays from the nodes to the suns and lamps (direct single scattering).
    pub node_shadows: f64,
    pub density_integrals: f64,
    pub pass1: f64,
    pub radiance_conversion: f64,
    /// A saved illumination read, checked and converted to radiance (`--illumination`).
    pub illumination_read: f64,
    /// The tet BVH of the walked mesh, built by the first point location that needed it, in
    /// the stage that did (0 if none did).
    pub tet_bvh: f64,
    pub pass2: f64,
    /// The run from start to end: the library's report sums load, index, preparation,
    /// illumination and pass 2; the command line's is the wall-clock time from reading its
    /// flags to the image written.
    pub total: f64,
}

#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Memory {
    pub mesh: usize,
    pub field: usize,
    pub index: usize,
    /// The sub-mesh of non-empty tets and its BVHs.
    pub empty_space_skipping: usize,
    pub node_shadows: usize,
    pub illumination: usize,
    pub surfaces: usize,
    pub peak_resident: Option<u64>,
}

#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct FieldSummary {
    pub path: String,
    pub array: String,
    /// Mesh nodes, or grid samples.
    pub nodes: usize,
    /// Tets, or voxels walked.
    pub cells: usize,
    /// "tetrahedra", or "grid NXxNYxNZ, nearest|trilinear".
    pub kind: String,
    pub range: [f64; 2],
}

impl FieldSummary {
    pub fn of_mesh(loaded: &FieldMesh) -> FieldSummary {
        let (lo, hi) = loaded.field.range();
        FieldSummary {
            path: loaded.path.display().to_string(),
            array: loaded.field.name.clone(),
            nodes: loaded.mesh.nodes().len(),
            cells: loaded.mesh.tet_count(),
            kind: "tetrahedra".into(),
            range: [lo, hi],
        }
    }

    pub fn of_grid(file: &GridFile) -> FieldSummary {
        let (lo, hi) = file.grid.range();
        let [nx, ny, nz] = file.grid.dims;
        FieldSummary {
            path: file.path.display().to_string(),
            array: file.grid.name.clone(),
            nodes: file.grid.values().len(),
            cells: file.cell_count(),
            kind: format!(
                "grid of {nx}x{ny}x{nz} points, values at {:?}",
                file.grid.sampling
            ),
            range: [lo, hi],
        }
    }
}

#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Optical {
    pub cells: [usize; 3],
    pub bins: [usize; 2],
    /// Lines integrated along z for S_j.
    pub density_lines: usize,
}

/// The scene's surfaces: what was loaded and the store pass 1 fills.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct SurfaceReport {
    pub triangles: usize,
    pub parts: Vec<String>,
    pub bvh_build_seconds: f64,
    /// Cells of the irradiance store (each with two sides), and their target edge (m).
    pub store_cells: usize,
    pub store_cell_size: f64,
}

#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct RunReport {
    pub meshhaze_version: String,
    pub scene: SceneSpec,
    pub field: FieldSummary,
    pub optical: Optical,
    pub timings: Timings,
    pub pass1: Option<EnergizeStats>,
    pub pass2: RenderStats,
    /// Shadow rays from nodes to suns and lamps, for pass 2's direct single scattering.
    pub shadow_rays: u64,
    /// Shadow rays from cells' centres that tested the node depths' interpolation.
    pub shadow_cell_tests: u64,
    /// Cells where pass 2 traces exact shadow rays (summed over the suns and lamps), where
    /// the node depths' interpolation missed an exact shadow ray at the cell's centre.
    pub refined_shadow_cells: u64,
    pub energy: EnergyBalance,
    pub memory: Memory,
    pub surfaces: Option<SurfaceReport>,
    pub left_out: Vec<String>,
    pub exposure_ev: Option<f64>,
    /// What the PNG display made of the (first) image.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub display: Option<DisplayStats>,
    /// Every frame of an orbit, a camera path or a series (none for a single view, which
    /// the entries above describe; for several, they describe the first frame).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub frames: Vec<FrameReport>,
    /// Under MPI (`mpirun -np N`, N > 1), what each rank spent, rank 0 first.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub ranks: Vec<RankReport>,
}

/// One MPI rank's share of a run: its pass 1 (its chunks, the sums' adding included), its
/// node shadows (its nodes and cells), its pass 2 (its rows), each summed over the steps and
/// frames, and its peak memory.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct RankReport {
    pub rank: u64,
    pub pass1_seconds: f64,
    pub node_shadows_seconds: f64,
    pub pass2_seconds: f64,
    pub peak_resident: Option<u64>,
}

/// One frame of many: its file, step, camera and what it cost.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FrameReport {
    pub index: usize,
    /// The file written (for an animated PNG, the animation).
    pub file: std::path::PathBuf,
    /// The series step and its time (a `.pvd`'s), for a series.
    pub step: Option<usize>,
    pub time: Option<f64>,
    pub camera: Camera,
    /// Pass 1 and the node shadows for this frame's step (0 for a frame that reuses the
    /// step's illumination).
    pub illumination_seconds: f64,
    /// Loading the step (0 for a frame that reuses it), and whether its mesh and index were
    /// the previous step's.
    pub load_seconds: f64,
    pub mesh_reused: bool,
    pub pass2_seconds: f64,
    pub camera_rays: u64,
}

impl RunReport {
    /// The report of a run on `field` (of `field_bytes`) with `scene`, before any stage.
    pub fn new(field: FieldSummary, field_bytes: usize, scene: &Scene) -> RunReport {
        RunReport {
            meshhaze_version: env!("CARGO_PKG_VERSION").into(),
            scene: scene.spec.clone(),
            field,
            optical: Optical {
                cells: scene.grid.dims,
                bins: [scene.bins.n_theta, scene.bins.n_phi],
                density_lines: 0,
            },
            memory: Memory {
                field: field_bytes,
                ..Default::default()
            },
            ..Default::default()
        }
    }

    pub fn write(&self, path: &Path) -> crate::Result<()> {
        let text = serde_json::to_string_pretty(self).expect("reports serialise");
        write_atomically(path, |out| out.write_all(text.as_bytes()))
    }
}

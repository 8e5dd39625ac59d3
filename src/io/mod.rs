//! Readers and writers. A reader turns a file into [`MeshData`] (nodes, tets, the cells it
//! skipped, the arrays it found); [`FieldMesh::load`] then builds the mesh and picks the field.
//! Nodes without volume cells (a table of samples, POLYDATA, a `.node` file alone, a mesh of
//! vertex cells) are scattered samples: the mesh is built from them by [`crate::scatter`].

mod cells;
pub mod collection;
pub mod eulumdat;
pub mod frames;
pub mod gltf;
pub mod gmsh;
pub mod ies;
pub mod image;
mod load_report;
pub mod memory;
pub mod nrrd;
pub mod obj;
pub mod preset;
pub mod pvcc;
pub mod samples;
mod scanner;
pub mod series;
pub mod tetgen;
pub mod vol;
pub mod vti;
pub mod vtk_legacy;
mod vtk_xml;
pub mod vtu;

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use glam::DVec3;

use crate::error::{Error, Place, Result};
use crate::field::grid::{Sampling, VoxelGrid};
use crate::field::parent::NO_PARENT;
use crate::field::{NodalField, ParentCell, ParentCells, Shape};
use crate::mesh::TetMesh;
use crate::mesh::renumber::Renumbering;
use crate::scatter::{self, ScatterOptions, ScatterReport};
pub use collection::TimeChoice;
pub use load_report::{DefaultArray, FieldOrigin, LoadReport, TimeStep, parent_note};

/// Which data an array is attached to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Association {
    Point,
    Cell,
}

/// A named array read from a file, component-interleaved (x0 y0 z0 x1 ...).
#[derive(Debug, Clone)]
pub struct DataArray {
    pub name: String,
    pub association: Association,
    pub components: usize,
    pub values: Vec<f64>,
    /// The first value that is NaN or infinite: its index in `values` and where it is.
    pub first_non_finite: Option<(usize, Place)>,
}

impl DataArray {
    pub fn tuples(&self) -> usize {
        self.values.len() / self.components.max(1)
    }

    /// (min, max) over the finite values of component `c`, or of the magnitude if `c` is None.
    pub fn range(&self, component: Option<usize>) -> (f64, f64) {
        (0..self.tuples())
            .map(|i| self.scalar(i, component))
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    }

    /// Tuple i reduced to a scalar: component c, or the Euclidean magnitude.
    pub fn scalar(&self, i: usize, component: Option<usize>) -> f64 {
        let tuple = &self.values[i * self.components..(i + 1) * self.components];
        match component {
            Some(c) => tuple[c],
            None if self.components == 1 => tuple[0],
            None => tuple.iter().map(|v| v * v).sum::<f64>().sqrt(),
        }
    }
}

/// A VTK cell type and how many cells of it a file holds.
pub type CellCounts = BTreeMap<u8, usize>;

/// What a reader found in a file.
#[derive(Debug, Clone, Default)]
pub struct MeshData {
    pub nodes: Vec<DVec3>,
    pub tets: Vec<[u32; 4]>,
    /// For each tet, its index among all the file's cells (where cell arrays are indexed).
    pub tet_cells: Vec<u32>,
    /// Every cell in the file by VTK cell type number (tets included).
    pub cell_counts: CellCounts,
    /// Cells of dimension 0 to 2 (vertices, lines, boundary triangles), skipped.
    pub skipped_cells: usize,
    /// Hexahedra, voxels, wedges, pyramids, polyhedra and quadratic cells split into tets,
    /// by VTK type.
    pub split_cells: CellCounts,
    /// The tets the polyhedra were split into (their number varies with their faces).
    pub polyhedron_tets: usize,
    /// The split cells, whose own functions give the value inside their tets.
    pub parents: Vec<ParentCell>,
    /// Empty, or per tet: the index of its cell in `parents` ([`NO_PARENT`] for a tet
    /// that is a cell of the file).
    pub tet_parents: Vec<u32>,
    pub arrays: Vec<DataArray>,
    /// For a regular grid (STRUCTURED_POINTS, ImageData): its lattice, instead of cells.
    pub lattice: Option<Lattice>,
}

impl MeshData {
    /// The point arrays of one component other than `except`, as a writer takes them: what a
    /// mesh carries along when a field is resampled onto it.
    pub fn scalar_point_arrays_except<'a>(&'a self, except: &str) -> Vec<(&'a str, &'a [f64])> {
        self.arrays
            .iter()
            .filter(|a| a.association == Association::Point && a.components == 1)
            .filter(|a| a.name != except)
            .map(|a| (a.name.as_str(), a.values.as_slice()))
            .collect()
    }

    /// Keeps the tets (and their cell indices and parents) for which
    /// `keep(tet, cell, parent)` holds (parent: an index into `parents`, or [`NO_PARENT`]).
    pub fn retain_tets(&mut self, mut keep: impl FnMut(&[u32; 4], u32, u32) -> bool) {
        let kept: Vec<bool> = (0..self.tets.len())
            .map(|t| {
                let parent = self.tet_parents.get(t).copied().unwrap_or(NO_PARENT);
                keep(&self.tets[t], self.tet_cells[t], parent)
            })
            .collect();
        let mut flags = kept.iter();
        self.tets.retain(|_| *flags.next().expect("a flag per tet"));
        let mut flags = kept.iter();
        self.tet_cells
            .retain(|_| *flags.next().expect("a flag per tet"));
        if !self.tet_parents.is_empty() {
            let mut flags = kept.iter();
            self.tet_parents
                .retain(|_| *flags.next().expect("a flag per tet"));
        }
    }
}

/// The lattice of a regular grid: points per axis, the first point, the spacing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lattice {
    pub dims: [usize; 3],
    pub origin: DVec3,
    pub spacing: DVec3,
}

impl Default for Lattice {
    /// VTK's defaults: one point, at the origin, spacing 1.
    fn default() -> Lattice {
        Lattice {
            dims: [1; 3],
            origin: DVec3::ZERO,
            spacing: DVec3::ONE,
        }
    }
}

/// Which array (and which part of it) becomes the field: `NAME`, `NAME:K` (component K,
/// 0-based), `NAME:magnitude`, each optionally followed by `@point` or `@cell` where a file
/// has both under one name. Vector arrays default to their magnitude.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ArraySpec {
    pub name: Option<String>,
    pub component: Option<usize>,
    pub association: Option<Association>,
}

impl std::str::FromStr for ArraySpec {
    type Err = String;
    fn from_str(text: &str) -> std::result::Result<ArraySpec, String> {
        let (text, association) = match text.rsplit_once('@') {
            Some((name, "point")) => (name, Some(Association::Point)),
            Some((name, "cell")) => (name, Some(Association::Cell)),
            _ => (text, None),
        };
        let (name, component) = match text.rsplit_once(':') {
            Some((name, "magnitude")) => (name, None),
            Some((name, k)) if k.parse::<usize>().is_ok() => (name, k.parse().ok()),
            _ => (text, None),
        };
        if name.is_empty() {
            return Err(format!("'{text}' names no array"));
        }
        Ok(ArraySpec {
            name: Some(name.to_string()),
            component,
            association,
        })
    }
}

/// What a mesh field's NaN and infinite values become.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum NanPolicy {
    /// Refuse the file, naming the first offending node or cell and where it is.
    #[default]
    Refuse,
    /// Take them as 0.
    Zero,
    /// Leave out every tet that touches one (a node's value, or the cell's own).
    SkipCells,
}

/// How a cell array becomes the field.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum CellData {
    /// Averaged to the nodes weighted by volume ([`cell_to_nodes`]), then linear in each tet.
    #[default]
    Nodal,
    /// Each cell's own value, constant over its tets (exact per segment).
    Constant,
}

/// How a field file becomes a field.
#[derive(Debug, Clone, Copy, Default)]
pub struct LoadOptions {
    /// For scattered samples: how they become cells.
    pub scatter: ScatterOptions,
    pub nan: NanPolicy,
    /// For a cell array: averaged to the nodes, or constant per cell.
    pub cell_data: CellData,
    /// For a `.pvd` collection: which time step.
    pub time: TimeChoice,
}

/// What was done with non-finite values of the field's array.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NonFinite {
    /// Values that were NaN or infinite (at nodes or on cells in use).
    pub values: usize,
    /// Tets left out for them (`skip-cells`).
    pub tets_left_out: usize,
    /// What was done with them.
    pub policy: NanPolicy,
}

/// The split cells whose own functions carry the field (node values, or cell data averaged
/// to the nodes as with `--cell-data nodal`, not `--cell-data constant`): how many of each
/// shape, and how many of them the walk's bound is only an estimate for: cells whose map is
/// not affine (distorted hexahedra, curved quadratic cells, every pyramid) and 20-node
/// hexahedra (quartic along a line). Along a ray the value in the others is a polynomial of
/// degree at most 3, which the walk's linear pieces follow within a stated bound.
#[derive(Debug, Clone, PartialEq)]
pub struct ParentReport {
    pub cells: BTreeMap<Shape, usize>,
    pub estimated: usize,
}

impl ParentReport {
    fn of(parents: &ParentCells, nodes: &[DVec3]) -> ParentReport {
        let mut report = ParentReport {
            cells: BTreeMap::new(),
            estimated: 0,
        };
        for cell in parents.cells() {
            *report.cells.entry(cell.shape).or_default() += 1;
            if !(cell.is_affine(nodes) && cell.shape.cubic_along_lines()) {
                report.estimated += 1;
            }
        }
        report
    }
}

/// Time spent in each stage of loading.
#[derive(Debug, Clone, Default)]
pub struct LoadTimes {
    pub read: Duration,
    pub mesh: Duration,
}

/// A loaded field: the mesh, the chosen nodal field, and what the file held.
#[derive(Debug, Clone)]
pub struct FieldMesh {
    pub path: PathBuf,
    /// Shared by the steps of a series whose cells are the same.
    pub mesh: std::sync::Arc<TetMesh>,
    /// The fingerprint of the nodes and cells the mesh was built from, in the file's order
    /// ([`topology_fingerprint`]).
    pub topology: u64,
    pub field: NodalField,
    pub cell_counts: CellCounts,
    pub skipped_cells: usize,
    /// Cells split into tets, by VTK type ([`crate::mesh::split`]).
    pub split_cells: CellCounts,
    /// The tets the polyhedra were split into.
    pub polyhedron_tets: usize,
    /// For node values on split cells: the cells whose own functions give the value.
    pub parents: Option<ParentReport>,
    /// Every array of the file, the chosen one included.
    pub arrays: Vec<DataArray>,
    pub times: LoadTimes,
    /// For scattered samples: how the mesh was built from them.
    pub scatter: Option<Box<ScatterReport>>,
    /// Where the field's array lives: at the nodes, or on the cells (then averaged to the
    /// nodes by volume, or constant per tet: [`CellData`]).
    pub source: Association,
    pub non_finite: NonFinite,
}

/// A regular grid read from a file, with the array chosen as its field.
pub struct GridFile {
    pub path: PathBuf,
    pub grid: VoxelGrid,
    /// Every array of the file, the chosen one included.
    pub arrays: Vec<DataArray>,
    pub times: LoadTimes,
}

/// What a field file holds: a mesh, or a regular grid.
// One value per run: the variants' size difference costs nothing worth a box.
#[allow(clippy::large_enum_variant)]
pub enum FieldFile {
    Mesh(FieldMesh),
    Grid(GridFile),
}

impl FieldFile {
    /// Reads a field file of any supported kind, as `options` say.
    pub fn load(path: &Path, spec: &ArraySpec, options: &LoadOptions) -> Result<FieldFile> {
        let start = Instant::now();
        let data = read_mesh_data_at(path, options.time)?;
        FieldFile::from_data(path, data, spec, options, start.elapsed())
    }

    /// Reads a field file as [`FieldFile::load`] does, sharing `previous`'s mesh where the
    /// file's nodes and cells are the same as the ones it was built from (the next step of
    /// a series): only the values are new.
    pub fn load_reusing(
        path: &Path,
        spec: &ArraySpec,
        options: &LoadOptions,
        previous: Option<&FieldMesh>,
    ) -> Result<FieldFile> {
        let start = Instant::now();
        let data = read_mesh_data_at(path, options.time)?;
        let read = start.elapsed();
        match previous {
            Some(previous) if data.lattice.is_none() => {
                FieldMesh::from_data_reusing(path, data, spec, options, read, Some(previous))
                    .map(FieldFile::Mesh)
            }
            _ => FieldFile::from_data(path, data, spec, options, read),
        }
    }

    /// What a reader found made into a field: a grid, or the mesh (renumbered, oriented, with
    /// adjacency) and its chosen array; `read` is the time reading took.
    pub fn from_data(
        path: &Path,
        data: MeshData,
        spec: &ArraySpec,
        options: &LoadOptions,
        read: Duration,
    ) -> Result<FieldFile> {
        if data.lattice.is_some() {
            GridFile::from_data(path, data, spec, read).map(FieldFile::Grid)
        } else {
            FieldMesh::from_data(path, data, spec, options, read).map(FieldFile::Mesh)
        }
    }
}

impl GridFile {
    /// Reads a grid file (legacy STRUCTURED_POINTS `.vtk`, `.vti`).
    pub fn load(path: &Path, spec: &ArraySpec) -> Result<GridFile> {
        let start = Instant::now();
        let data = read_mesh_data(path)?;
        let read = start.elapsed();
        GridFile::from_data(path, data, spec, read)
    }

    fn from_data(
        path: &Path,
        data: MeshData,
        spec: &ArraySpec,
        read: Duration,
    ) -> Result<GridFile> {
        let Some(lattice) = data.lattice else {
            return Err(Error::Usage(format!(
                "{}: a mesh, not a regular grid",
                path.display()
            )));
        };
        let start = Instant::now();
        let (array, name) = choose_array(path, &data.arrays, spec, true)?;
        let sampling = match array.association {
            Association::Point => Sampling::Points,
            Association::Cell => Sampling::Cells,
        };
        if let Some((index, place)) = array.first_non_finite {
            let v = array.values[index];
            if v.is_infinite() {
                return Err(Error::parse(
                    path,
                    place,
                    format!(
                        "array '{}' has an infinite value at sample {}",
                        array.name,
                        index / array.components
                    ),
                ));
            }
        }
        let values = (0..array.tuples())
            .map(|i| array.scalar(i, spec.component))
            .collect();
        let grid = VoxelGrid::new(
            name,
            lattice.dims,
            lattice.origin,
            lattice.spacing,
            sampling,
            values,
        )
        .map_err(|e| Error::parse(path, Place::File, e.to_string()))?;
        Ok(GridFile {
            path: path.to_path_buf(),
            grid,
            arrays: data.arrays,
            times: LoadTimes {
                read,
                mesh: start.elapsed(),
            },
        })
    }
}

impl FieldMesh {
    /// Reads a mesh file (or scattered samples) with the default [`LoadOptions`] and builds
    /// its mesh.
    pub fn load(path: &Path, spec: &ArraySpec) -> Result<FieldMesh> {
        let start = Instant::now();
        let data = read_mesh_data(path)?;
        FieldMesh::from_data(path, data, spec, &LoadOptions::default(), start.elapsed())
    }

    fn from_data(
        path: &Path,
        data: MeshData,
        spec: &ArraySpec,
        options: &LoadOptions,
        read: Duration,
    ) -> Result<FieldMesh> {
        FieldMesh::from_data_reusing(path, data, spec, options, read, None)
    }

    fn from_data_reusing(
        path: &Path,
        mut data: MeshData,
        spec: &ArraySpec,
        options: &LoadOptions,
        read: Duration,
        previous: Option<&FieldMesh>,
    ) -> Result<FieldMesh> {
        if data.lattice.is_some() {
            return Err(Error::Usage(format!(
                "{}: a regular grid, not a mesh (it renders as a voxel grid)",
                path.display()
            )));
        }
        let start = Instant::now();
        let (mut field, source, non_finite) =
            select_field(path, &mut data, spec, options.nan, options.cell_data)?;
        let report = if data.tets.is_empty() {
            let built =
                scatter::build(&data.nodes, field.values(), &options.scatter).map_err(|e| {
                    Error::unsupported(
                        path,
                        format!("no volume cells, so the nodes are scattered samples; {e}"),
                    )
                })?;
            data.nodes = built.nodes;
            data.tets = built.tets;
            field = NodalField::new(field.name.clone(), built.values);
            Some(Box::new(built.report))
        } else {
            None
        };
        // The cells as the file gives them (scattered samples: as triangulated).
        let topology = topology_fingerprint(&data.nodes, &data.tets);
        // Near in space, near in memory (the file's numbering is not kept).
        let renumbering = Renumbering::along_hilbert(&data.nodes, &data.tets);
        let (nodes, tets, values) = renumbering.apply(&data.nodes, &data.tets, field.values());
        let field = match field.cell_values() {
            Some(per_tet) => NodalField::constant_per_tet(
                field.name.clone(),
                values,
                renumbering
                    .tets
                    .iter()
                    .map(|&t| per_tet[t as usize])
                    .collect(),
            ),
            None => NodalField::new(field.name.clone(), values)
                .with_parents(parent_cells(&data, &renumbering)),
        };
        // The range over the nodes the cells use (the others hold 0 for the values they lack).
        let used = nodes_in_use(
            nodes.len(),
            &tets,
            field.parents().iter().flat_map(|p| p.cells()),
        );
        let field = field.with_range_over(&used);
        let parents = field.parents().map(|p| ParentReport::of(p, &nodes));
        // The same nodes and cells make the same mesh: share it.
        let mesh = match previous {
            Some(p) if p.topology == topology && p.mesh.nodes().len() == nodes.len() => {
                std::sync::Arc::clone(&p.mesh)
            }
            _ => std::sync::Arc::new(TetMesh::new(nodes, tets)?),
        };
        let times = LoadTimes {
            read,
            mesh: start.elapsed(),
        };
        Ok(FieldMesh {
            path: path.to_path_buf(),
            topology,
            mesh,
            field,
            cell_counts: data.cell_counts,
            skipped_cells: data.skipped_cells,
            split_cells: data.split_cells,
            polyhedron_tets: data.polyhedron_tets,
            parents,
            arrays: data.arrays,
            times,
            scatter: report,
            source,
            non_finite,
        })
    }
}

/// FNV-1a of the node coordinates' bits and the tets' node indices: equal for the steps of
/// a series on one mesh.
pub fn topology_fingerprint(nodes: &[glam::DVec3], tets: &[[u32; 4]]) -> u64 {
    let mut hash = crate::hash::Fnv1a::default();
    hash.u64(nodes.len() as u64).u64(tets.len() as u64);
    for p in nodes {
        hash.f64(p.x).f64(p.y).f64(p.z);
    }
    for t in tets {
        hash.u64(u64::from(t[0]) | (u64::from(t[1]) << 32))
            .u64(u64::from(t[2]) | (u64::from(t[3]) << 32));
    }
    hash.finish()
}

/// Reads any supported mesh file by its extension (a `.pvd` at its first time step).
pub fn read_mesh_data(path: &Path) -> Result<MeshData> {
    read_mesh_data_at(path, TimeChoice::First)
}

/// Reads any supported mesh file by its extension, a `.pvd` at the chosen time step.
pub fn read_mesh_data_at(path: &Path, time: TimeChoice) -> Result<MeshData> {
    match extension_of(path).as_deref() {
        Some("pvtu") => collection::read_pvtu(path),
        Some("pvd") => collection::read_pvd(path, time).map(|(data, _, _)| data),
        Some("vtk") => vtk_legacy::read(path),
        Some("vti") => vti::read(path),
        Some("vtu") => vtu::read(path),
        Some("msh") => gmsh::read(path),
        Some("nrrd" | "nhdr") => nrrd::read(path),
        Some("node" | "ele") => tetgen::read(path),
        Some("csv" | "tsv" | "txt" | "xyz") => samples::read(path),
        _ => Err(Error::unsupported(
            path,
            "unknown file type: meshhaze reads legacy VTK (.vtk), VTK XML (.vtu, .pvtu, .pvd, .vti), Gmsh (.msh 4.1, 2.2), NRRD (.nrrd, .nhdr), TetGen (.node + .ele, or .node alone) and sample tables (.csv, .tsv, .txt, .xyz)",
        )),
    }
}

/// Reads surface files (`.obj`, `.gltf`, `.glb`) into one set of triangles.
pub fn read_surfaces(paths: &[PathBuf]) -> Result<crate::surface::SurfaceMeshes> {
    let mut all = crate::surface::SurfaceMeshes::default();
    for path in paths {
        let meshes = match extension_of(path).as_deref() {
            Some("obj") => obj::read(path)?,
            Some("gltf" | "glb") => gltf::read(path)?,
            _ => {
                return Err(Error::unsupported(
                    path,
                    "unknown surface type: meshhaze reads OBJ (.obj) and glTF (.gltf, .glb)",
                ));
            }
        };
        all.append(meshes);
    }
    Ok(all)
}

/// A photometric file's intensity table, by its extension: IES LM-63 (`.ies`) or
/// EULUMDAT (`.ldt`); a file over 16 MiB is refused before it is read (a photometric file
/// is kilobytes).
pub fn read_photometry(path: &Path) -> Result<crate::light::goniometric::Intensities> {
    let parse = match extension_of(path).as_deref() {
        Some("ies") => ies::parse,
        Some("ldt") => eulumdat::parse,
        _ => {
            return Err(Error::Usage(format!(
                "{}: a photometric file is .ies (IES LM-63) or .ldt (EULUMDAT)",
                path.display()
            )));
        }
    };
    let bytes = read_bounded(path, 16 << 20, "a photometric file")?;
    parse(&String::from_utf8_lossy(&bytes), path)
}

/// `token` (on `line` of `path`) as a finite number, or an error saying which `what` it is.
fn finite_number(path: &Path, line: usize, what: &str, token: &str) -> Result<f64> {
    token
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| {
            Error::parse(
                path,
                Place::Line(line),
                format!("{what}: '{token}' is not a finite number"),
            )
        })
}

/// `v` (read on `line` of `path`) as a whole number from `min` to `max`.
fn whole_count(
    path: &Path,
    line: usize,
    what: &str,
    v: f64,
    min: usize,
    max: usize,
) -> Result<usize> {
    if v.fract() == 0.0 && v >= min as f64 && v <= max as f64 {
        Ok(v as usize)
    } else {
        Err(Error::parse(
            path,
            Place::Line(line),
            format!("{what} {v}: a whole number from {min} to {max}"),
        ))
    }
}

/// Reads a whole file of at most `max` bytes, refusing a larger one before reading it
/// (`what` names the kind of file in the message).
pub fn read_bounded(path: &Path, max: u64, what: &str) -> Result<Vec<u8>> {
    let size = std::fs::metadata(path)
        .map_err(|e| Error::io(path, e))?
        .len();
    if size > max {
        return Err(Error::parse(
            path,
            Place::File,
            format!("{size} bytes; {what} is refused above {max}"),
        ));
    }
    read_file(path)
}

/// Reads a whole file, naming it in the error.
pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// Picks the array named by `spec` (default: the first point array, else the first cell
/// array) as the nodal field. A cell array is averaged to the nodes weighted by volume
/// ([`cell_to_nodes`]). Refuses arrays of the wrong length; non-finite values are refused,
/// zeroed, or their tets left out of `data`, as `nan` says. For samples (no tets) they are
/// kept, for the caller to leave out under `skip-cells`. With [`CellData::Constant`] a cell
/// array also gives each tet its cell's value.
pub fn select_field(
    path: &Path,
    data: &mut MeshData,
    spec: &ArraySpec,
    nan: NanPolicy,
    cell_data: CellData,
) -> Result<(NodalField, Association, NonFinite)> {
    // Without volume cells (samples) there is nothing for cell values to live on.
    let (array, name) = choose_array(path, &data.arrays, spec, !data.tets.is_empty())?;
    let association = array.association;
    let what = match association {
        Association::Point => "node",
        Association::Cell => "cell",
    };
    let expected = match association {
        Association::Point => data.nodes.len(),
        Association::Cell => data.cell_counts.values().sum(),
    };
    if array.tuples() != expected {
        return Err(Error::unsupported(
            path,
            format!(
                "array '{}' has {} tuples but the mesh has {expected} {what}s",
                array.name,
                array.tuples(),
            ),
        ));
    }
    let mut values: Vec<f64> = (0..array.tuples())
        .map(|i| array.scalar(i, spec.component))
        .collect();
    // Only the values the tets use count (skipped cells and unused nodes may hold
    // anything); samples use all their values.
    let used: Vec<usize> = match association {
        Association::Point if data.tets.is_empty() => (0..values.len()).collect(),
        Association::Point => {
            // A split cell's nodes all carry its function, in its tets or not.
            let with_tets = data
                .tet_parents
                .iter()
                .filter(|&&p| p != NO_PARENT)
                .map(|&p| &data.parents[p as usize]);
            let used = nodes_in_use(values.len(), &data.tets, with_tets);
            (0..values.len()).filter(|&i| used[i]).collect()
        }
        Association::Cell => data.tet_cells.iter().map(|&c| c as usize).collect(),
    };
    let bad = used.iter().filter(|&&i| !values[i].is_finite()).count();
    let mut non_finite = NonFinite {
        values: bad,
        tets_left_out: 0,
        policy: nan,
    };
    if bad > 0 {
        match nan {
            NanPolicy::Refuse => {
                let first = used
                    .iter()
                    .copied()
                    .find(|&i| !values[i].is_finite())
                    .unwrap_or(0);
                // The reader's place is that of the array's first non-finite component.
                let place = array
                    .first_non_finite
                    .filter(|&(i, _)| i / array.components == first)
                    .map_or(Place::File, |(_, p)| p);
                return Err(Error::parse(
                    path,
                    place,
                    format!(
                        "array '{}' has a non-finite value ({}) at {what} {first} (--nan zero or --nan skip-cells to go on)",
                        array.name, values[first]
                    ),
                ));
            }
            NanPolicy::Zero => {
                for v in values.iter_mut().filter(|v| !v.is_finite()) {
                    *v = 0.0;
                }
            }
            NanPolicy::SkipCells if data.tets.is_empty() => {
                // Scattered samples without a value are left out before their cells are
                // built (the field holds finite values only).
                let kept: Vec<usize> = (0..values.len())
                    .filter(|&i| values[i].is_finite())
                    .collect();
                data.nodes = kept.iter().map(|&i| data.nodes[i]).collect();
                values = kept.iter().map(|&i| values[i]).collect();
            }
            NanPolicy::SkipCells => {
                let array_name = array.name.clone();
                let before = data.tets.len();
                // A split cell goes as a whole: its function uses all its nodes.
                let whole: Vec<bool> = data
                    .parents
                    .iter()
                    .map(|c| c.nodes().iter().all(|&n| values[n as usize].is_finite()))
                    .collect();
                data.retain_tets(|tet, cell, parent| match association {
                    Association::Point => {
                        tet.iter().all(|&n| values[n as usize].is_finite())
                            && (parent == NO_PARENT || whole[parent as usize])
                    }
                    Association::Cell => values[cell as usize].is_finite(),
                });
                non_finite.tets_left_out = before - data.tets.len();
                if data.tets.is_empty() {
                    return Err(Error::unsupported(
                        path,
                        format!("every tet touches a non-finite value of '{array_name}'"),
                    ));
                }
            }
        }
    }
    // Values no tet uses (now) take no part: 0 rather than NaN in the field.
    if !data.tets.is_empty() {
        for v in values.iter_mut().filter(|v| !v.is_finite()) {
            *v = 0.0;
        }
    }
    let field = match association {
        Association::Point => NodalField::new(name, values),
        Association::Cell => {
            let per_tet: Vec<f64> = data.tet_cells.iter().map(|&c| values[c as usize]).collect();
            let averaged = cell_to_nodes(&data.nodes, &data.tets, &per_tet);
            // Mid-edge nodes in no tet take the mean of their edge's corners, so a quadratic
            // cell shows the cell data linear between its corners.
            let in_tet = nodes_in_use(data.nodes.len(), &data.tets, []);
            let mut at_nodes = averaged.clone();
            for cell in &data.parents {
                let Some((first, edges)) = cell.shape.mid_edges() else {
                    continue;
                };
                for (k, &(i, j)) in edges.iter().enumerate() {
                    let mid = cell.nodes[first + k] as usize;
                    if !in_tet[mid] {
                        let (a, b) = (cell.nodes[i] as usize, cell.nodes[j] as usize);
                        at_nodes[mid] = 0.5 * (averaged[a] + averaged[b]);
                    }
                }
            }
            match cell_data {
                CellData::Nodal => NodalField::new(name, at_nodes),
                CellData::Constant => NodalField::constant_per_tet(name, at_nodes, per_tet),
            }
        }
    };
    Ok((field, association, non_finite))
}

/// Which of `count` nodes the cells use: the tets' corners and every node of `parents`.
fn nodes_in_use<'a>(
    count: usize,
    tets: &[[u32; 4]],
    parents: impl IntoIterator<Item = &'a ParentCell>,
) -> Vec<bool> {
    let mut used = vec![false; count];
    for &n in tets.iter().flatten() {
        used[n as usize] = true;
    }
    for cell in parents {
        for &n in cell.nodes() {
            used[n as usize] = true;
        }
    }
    used
}

/// The parent cells of the renumbered tets, their nodes renumbered (None without split
/// cells).
fn parent_cells(data: &MeshData, renumbering: &Renumbering) -> Option<ParentCells> {
    if data.tet_parents.is_empty() {
        return None;
    }
    let rank = renumbering.node_ranks();
    let cells: Vec<ParentCell> = data
        .parents
        .iter()
        .map(|c| c.with_nodes_renamed(|n| rank[n as usize]))
        .collect();
    let of_tet = renumbering
        .tets
        .iter()
        .map(|&t| data.tet_parents[t as usize])
        .collect();
    ParentCells::new(&cells, of_tet)
}

/// Cell values averaged to the nodes, weighted by volume (ParaView's Cell Data to Point
/// Data, with weights):
///   v_n = sum_{t ∋ n} |V_t| c_t / sum_{t ∋ n} |V_t|,
/// the plain mean where all the tets around a node are flat; 0 at nodes no tet uses. A
/// field constant over the cells around a node keeps its value there.
pub fn cell_to_nodes(nodes: &[DVec3], tets: &[[u32; 4]], per_tet: &[f64]) -> Vec<f64> {
    let mut weighted = vec![0.0; nodes.len()];
    let mut weight = vec![0.0; nodes.len()];
    let mut sum = vec![0.0; nodes.len()];
    let mut count = vec![0u32; nodes.len()];
    for (tet, &c) in tets.iter().zip(per_tet) {
        let [a, b, cc, d] = tet.map(|n| nodes[n as usize]);
        let volume = crate::geometry::orient3d(a, b, cc, d).abs() / 6.0;
        for &n in tet {
            let n = n as usize;
            weighted[n] += volume * c;
            weight[n] += volume;
            sum[n] += c;
            count[n] += 1;
        }
    }
    (0..nodes.len())
        .map(|n| match (weight[n] > 0.0, count[n]) {
            (true, _) => weighted[n] / weight[n],
            (false, 0) => 0.0,
            (false, k) => sum[n] / f64::from(k),
        })
        .collect()
}

/// The array named by `spec` (default: the first point array, else the first cell array
/// where `cells_allowed`) and the field's name (with the component or "magnitude"). A wrong
/// name lists the arrays that exist; a name shared by a point and a cell array needs
/// `@point` or `@cell`.
fn choose_array<'a>(
    path: &Path,
    arrays: &'a [DataArray],
    spec: &ArraySpec,
    cells_allowed: bool,
) -> Result<(&'a DataArray, String)> {
    let usable: Vec<&DataArray> = arrays
        .iter()
        .filter(|a| cells_allowed || a.association == Association::Point)
        .filter(|a| {
            spec.association
                .is_none_or(|wanted| a.association == wanted)
        })
        .collect();
    let list = || {
        let names: Vec<String> = arrays
            .iter()
            .map(|a| {
                let kind = match a.association {
                    Association::Point => "point",
                    Association::Cell => "cell",
                };
                let plural = if a.components == 1 { "" } else { "s" };
                format!("'{}' ({kind}, {} component{plural})", a.name, a.components)
            })
            .collect();
        if names.is_empty() {
            "the file has no arrays".to_string()
        } else {
            format!("arrays: {}", names.join(", "))
        }
    };
    let array = match &spec.name {
        Some(name) => {
            let named: Vec<&&DataArray> = usable.iter().filter(|a| &a.name == name).collect();
            match named.as_slice() {
                [a] => **a,
                [_, _, ..] => {
                    return Err(Error::Usage(format!(
                        "{}: '{name}' names a point array and a cell array; say '{name}@point' or '{name}@cell'",
                        path.display()
                    )));
                }
                [] if !cells_allowed
                    && arrays
                        .iter()
                        .any(|a| &a.name == name && a.association == Association::Cell) =>
                {
                    return Err(Error::Usage(format!(
                        "{}: '{name}' is a cell array, and these samples have no volume cells to carry it; {}",
                        path.display(),
                        list()
                    )));
                }
                [] => {
                    return Err(Error::Usage(format!(
                        "{}: no {}array '{name}'; {}",
                        path.display(),
                        match spec.association {
                            Some(Association::Point) => "point ",
                            Some(Association::Cell) => "cell ",
                            None => "",
                        },
                        list()
                    )));
                }
            }
        }
        None => *usable
            .iter()
            .find(|a| a.association == Association::Point)
            .or(usable.first())
            .ok_or_else(|| Error::unsupported(path, format!("no array to render ({})", list())))?,
    };
    if let Some(c) = spec.component.filter(|&c| c >= array.components) {
        return Err(Error::Usage(format!(
            "{}: array '{}' has {} components; component {c} does not exist",
            path.display(),
            array.name,
            array.components
        )));
    }
    let name = match (spec.component, array.components) {
        (Some(c), _) => format!("{}:{c}", array.name),
        (None, 1) => array.name.clone(),
        (None, _) => format!("{}:magnitude", array.name),
    };
    Ok((array, name))
}

/// Writes a file atomically: into a temporary file beside it, then renamed over it, so a
/// reader never sees half a file and a failed write leaves the old file intact.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let temp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let file = std::fs::File::create(&temp)?;
        let mut out = std::io::BufWriter::new(file);
        write(&mut out)?;
        out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&temp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temp);
    }
    result.map_err(|e| Error::io(path, e))
}

/// The lower-case extension of a path, if any.
pub fn extension_of(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

/// Checks an output path before any work is done: its extension is one of `extensions`
/// (any, if empty), and the folder it goes into exists. `what` names the output in the
/// error ("the image", "the report").
pub fn check_output(path: &Path, extensions: &[&str], what: &str) -> Result<()> {
    if !extensions.is_empty()
        && !extension_of(path).is_some_and(|e| extensions.contains(&e.as_str()))
    {
        return Err(Error::Usage(format!(
            "{}: {what} is written as {}",
            path.display(),
            extensions
                .iter()
                .map(|e| format!(".{e}"))
                .collect::<Vec<_>>()
                .join(" or ")
        )));
    }
    if path.is_dir() {
        return Err(Error::Usage(format!(
            "{}: {what} names a folder, not a file",
            path.display()
        )));
    }
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(Error::io(
            path,
            std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!("no folder {} to write {what} into", dir.display()),
            ),
        ));
    }
    Ok(())
}

/// Writes tets and point arrays as `.vtu` (VTK XML) or legacy `.vtk`, by the extension.
pub fn write_mesh(
    path: &Path,
    nodes: &[DVec3],
    tets: &[[u32; 4]],
    arrays: &[(&str, &[f64])],
) -> Result<()> {
    match extension_of(path).as_deref() {
        Some("vtu") => vtu::write(path, nodes, tets, arrays),
        Some("vtk") => vtk_legacy::write(path, nodes, tets, arrays),
        _ => Err(Error::Usage(format!(
            "{}: write .vtu (VTK XML) or .vtk (legacy VTK)",
            path.display()
        ))),
    }
}

/// Writes a grid as `.vti` (VTK ImageData, the values) or `.vol` (Mitsuba 3's grid, the
/// density through `transfer`), by the extension.
pub fn write_grid(path: &Path, grid: &VoxelGrid, transfer: &crate::field::Transfer) -> Result<()> {
    match extension_of(path).as_deref() {
        Some("vti") => vti::write(path, grid),
        Some("vol") => vol::write(path, grid, transfer),
        _ => Err(Error::Usage(format!(
            "{}: write .vti (VTK ImageData, the values) or .vol (Mitsuba 3, the density)",
            path.display()
        ))),
    }
}

//! What `meshhaze info` tells of a field file: nodes, cells by kind and how they were split,
//! arrays, the field and its density window, bounds, mesh invariants and quality, memory and
//! load times. [`FieldInfo`] gathers it; its `Display` is the text.

use std::fmt;
use std::time::{Duration, Instant};

use crate::accel::MeshIndex;
use crate::field::Transfer;
use crate::geometry::Bounds;
use crate::io::{Association, DataArray, FieldFile, FieldMesh, GridFile};
use crate::mesh::cell::CellKind;
use crate::optics::medium::is_empty_tet;

use super::{format_bytes, peak_memory_bytes};

/// A field file described, with the density window `transfer`; a mesh's BVHs are built
/// whole to measure them.
pub enum FieldInfo<'a> {
    Mesh {
        loaded: &'a FieldMesh,
        transfer: Transfer,
        index: Box<MeshIndex>,
        index_time: Duration,
    },
    Grid {
        file: &'a GridFile,
        transfer: Transfer,
    },
}

impl<'a> FieldInfo<'a> {
    pub fn new(file: &'a FieldFile, transfer: Transfer) -> FieldInfo<'a> {
        match file {
            FieldFile::Mesh(loaded) => {
                let start = Instant::now();
                let index = Box::new(MeshIndex::build(&loaded.mesh));
                FieldInfo::Mesh {
                    loaded,
                    transfer,
                    index,
                    index_time: start.elapsed(),
                }
            }
            FieldFile::Grid(file) => FieldInfo::Grid { file, transfer },
        }
    }
}

impl fmt::Display for FieldInfo<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FieldInfo::Mesh {
                loaded,
                transfer,
                index,
                index_time,
            } => mesh_info(f, loaded, transfer, index, *index_time),
            FieldInfo::Grid { file, transfer } => grid_info(f, file, transfer),
        }
    }
}

fn mesh_info(
    f: &mut fmt::Formatter<'_>,
    loaded: &FieldMesh,
    transfer: &Transfer,
    index: &MeshIndex,
    index_time: Duration,
) -> fmt::Result {
    let mesh = &loaded.mesh;
    let stats = mesh.stats();
    writeln!(f, "file: {}", loaded.path.display())?;
    if let Some(scatter) = &loaded.scatter {
        writeln!(f, "{scatter}")?;
    }
    writeln!(f, "nodes: {}", mesh.nodes().len())?;
    writeln!(f, "cells:")?;
    for (&code, &count) in &loaded.cell_counts {
        writeln!(
            f,
            "  {count} {} (VTK type {code})",
            CellKind::from_vtk(code).name()
        )?;
    }
    if loaded.skipped_cells > 0 {
        writeln!(
            f,
            "  ({} cells of dimension 0-2 skipped: not part of the volume)",
            loaded.skipped_cells
        )?;
    }
    for (&code, &count) in &loaded.split_cells {
        let kind = CellKind::from_vtk(code);
        if kind == CellKind::Polyhedron {
            writeln!(
                f,
                "  ({count} polyhedra split into {} tets around a node at the mean of each one's vertices: triangles and quads (cut through their smallest vertex) joined to it, larger faces fanned from a node at their own centre)",
                loaded.polyhedron_tets
            )?;
            continue;
        }
        let tets = kind.tets_per_split().unwrap_or(1);
        if tets == 1 {
            writeln!(
                f,
                "  ({count} {}: the tet of each one's corners)",
                kind.name()
            )?;
            continue;
        }
        let how = if kind.splits_around_centre() {
            " around a centre node"
        } else {
            ""
        };
        writeln!(
            f,
            "  ({count} {} split into {tets} tets each{how}: {} tets)",
            kind.name(),
            count * tets
        )?;
    }
    if let Some(p) = &loaded.parents {
        writeln!(f, "  ({})", crate::io::parent_note(p))?;
    }
    write_arrays(f, &loaded.arrays)?;
    let (lo, hi) = loaded.field.range();
    let source = match (loaded.source, loaded.field.cell_values().is_some()) {
        (Association::Point, _) => "",
        (Association::Cell, false) => " (cell data averaged to the nodes, weighted by volume)",
        (Association::Cell, true) => " (cell data, constant per cell)",
    };
    writeln!(
        f,
        "field: '{}'{source}, range [{lo:.6e}, {hi:.6e}]",
        loaded.field.name
    )?;
    let (w_lo, w_hi) = transfer.window();
    let empty = (0..mesh.tet_count() as u32)
        .filter(|&t| is_empty_tet(mesh, &loaded.field, transfer, t))
        .count();
    writeln!(
        f,
        "density: window [{w_lo:.6e}, {w_hi:.6e}], {:?} scale, above the window {:?}; {empty} of {} tets are empty (density 0 throughout)",
        transfer.scale(),
        transfer.above(),
        mesh.tet_count()
    )?;
    write_bounds(f, mesh.bounds())?;
    writeln!(
        f,
        "tets: {} inverted (fixed), {} degenerate (zero volume), {} boundary faces, {} non-manifold faces",
        stats.inverted_fixed, stats.degenerate, stats.boundary_faces, stats.non_manifold_faces
    )?;
    match mesh.validate() {
        Ok(()) => writeln!(
            f,
            "invariants: ok (orientation, symmetric face links, boundary, bounds)"
        )?,
        Err(error) => writeln!(f, "invariants: FAILED: {error}")?,
    }
    let quality = mesh.quality();
    writeln!(
        f,
        "quality: volume {:.6e} m^3 (tets {:.3e} to {:.3e}); mean ratio min {:.4}, mean {:.4}; {} tets below 0.1",
        quality.total_volume,
        quality.min_volume,
        quality.max_volume,
        quality.min_quality,
        quality.mean_quality,
        quality.poor_tets
    )?;
    let per_tet = |bytes: usize| bytes as f64 / mesh.tet_count().max(1) as f64;
    let (mesh_bytes, field_bytes, index_bytes) = (
        mesh.memory_bytes(),
        loaded.field.memory_bytes(),
        index.memory_bytes(),
    );
    writeln!(
        f,
        "memory: mesh + adjacency {} ({:.1} B/tet), field {}, BVHs {} ({:.1} B/tet); total {:.1} B/tet; peak resident {}",
        format_bytes(mesh_bytes as u64),
        per_tet(mesh_bytes),
        format_bytes(field_bytes as u64),
        format_bytes(index_bytes as u64),
        per_tet(index_bytes),
        per_tet(mesh_bytes + field_bytes + index_bytes),
        peak_memory_bytes().map_or("unknown".into(), format_bytes)
    )?;
    writeln!(
        f,
        "time: read {:.3} s, mesh (field, Hilbert renumbering, orientation, adjacency) {:.3} s, BVHs {:.3} s",
        loaded.times.read.as_secs_f64(),
        loaded.times.mesh.as_secs_f64(),
        index_time.as_secs_f64()
    )
}

fn grid_info(f: &mut fmt::Formatter<'_>, file: &GridFile, transfer: &Transfer) -> fmt::Result {
    let grid = &file.grid;
    writeln!(f, "file: {}", file.path.display())?;
    let [nx, ny, nz] = grid.dims;
    writeln!(
        f,
        "grid: {nx}x{ny}x{nz} points, origin {}, spacing {}; values at {:?} ({} samples, {} without data)",
        grid.origin,
        grid.spacing,
        grid.sampling,
        grid.values().len(),
        grid.missing()
    )?;
    write_arrays(f, &file.arrays)?;
    let (lo, hi) = grid.range();
    writeln!(f, "field: '{}', range [{lo:.6e}, {hi:.6e}]", grid.name)?;
    let (w_lo, w_hi) = transfer.window();
    writeln!(
        f,
        "density: window [{w_lo:.6e}, {w_hi:.6e}], {:?} scale, above the window {:?}",
        transfer.scale(),
        transfer.above()
    )?;
    write_bounds(f, grid.bounds())?;
    writeln!(
        f,
        "memory: values {}; peak resident {}",
        format_bytes(grid.memory_bytes() as u64),
        peak_memory_bytes().map_or("unknown".into(), format_bytes)
    )?;
    writeln!(f, "time: read {:.3} s", file.times.read.as_secs_f64())
}

fn write_bounds(f: &mut fmt::Formatter<'_>, b: Bounds) -> fmt::Result {
    writeln!(
        f,
        "bounds: x [{:.6}, {:.6}]  y [{:.6}, {:.6}]  z [{:.6}, {:.6}]",
        b.min.x, b.max.x, b.min.y, b.max.y, b.min.z, b.max.z
    )
}

fn write_arrays(f: &mut fmt::Formatter<'_>, arrays: &[DataArray]) -> fmt::Result {
    writeln!(f, "arrays:")?;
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
        writeln!(
            f,
            "  '{}' ({association}, {} component{}): {what} [{lo:.6e}, {hi:.6e}]{nan}",
            array.name,
            array.components,
            if array.components == 1 { "" } else { "s" }
        )?;
    }
    Ok(())
}

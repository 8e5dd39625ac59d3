//! TetGen `.node` + `.ele` meshes (how a Delaunay tetrahedralisation made elsewhere arrives).
//!
//! `.node`: `<points> <dim = 3> <attributes> <boundary markers 0|1>`, then
//! `index x y z [attribute...] [marker]`. `.ele`: `<tets> <nodes per tet = 4 or 10>
//! <region 0|1>`, then `index n1 n2 n3 n4 [n5 ... n10] [region]`. `#` starts a comment anywhere; blank lines are free.
//! Indices start at 0 or 1 (TetGen's `-z`); the base is that of the first `.node` record and
//! `.ele` uses the same. The node attributes become point arrays named `0`, `1`, ...
//! 10-node (quadratic) tets (`-o2`) list their six mid-edge nodes after the corners in
//! TetGen's own order: each is matched to the edge whose midpoint it sits on (TetGen puts
//! them there), so no order is assumed, and a node that sits on no edge's midpoint is refused.
//! They are walked as their corner tet and keep their quadratic function, like VTK's (type
//! 24). A `.node` file
//! given without a `.ele` beside it holds scattered samples (its attributes are their values).

use std::path::{Path, PathBuf};

use glam::DVec3;

use super::scanner::Scanner;
use super::{Association, DataArray, MeshData, read_file};
use crate::error::Result;
use crate::field::ParentCell;
use crate::field::parent::{MAX_NODES, NO_PARENT};
use crate::mesh::cell::{CellKind, QUADRATIC_TETRA_EDGES};
use crate::mesh::split;

/// The `.node` and `.ele` paths for a path naming either (or their common stem).
pub fn paths(path: &Path) -> (PathBuf, PathBuf) {
    (path.with_extension("node"), path.with_extension("ele"))
}

fn number(s: &mut Scanner, what: &str) -> Result<f64> {
    let at = s.pos();
    let (token, start) = s
        .token_skipping_comments()
        .ok_or_else(|| s.error_at(at, format!("unexpected end of file: expected {what}")))?;
    let text = String::from_utf8_lossy(token);
    text.parse::<f64>()
        .map_err(|_| s.error_at(start, format!("expected {what}, found '{text}'")))
}

fn integer(s: &mut Scanner, what: &str) -> Result<usize> {
    let at = s.pos();
    let value = number(s, what)?;
    if value < 0.0 || value.fract() != 0.0 || value > u32::MAX as f64 {
        return Err(s.error_at(
            at,
            format!("expected {what} (a non-negative integer), found {value}"),
        ));
    }
    Ok(value as usize)
}

/// Reads `name.node` and `name.ele`.
pub fn read(path: &Path) -> Result<MeshData> {
    let (node_path, ele_path) = paths(path);
    let node_bytes = read_file(&node_path)?;
    // A `.node` file named alone, without its `.ele`, holds scattered samples.
    let samples_only = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("node"))
        && !ele_path.exists();
    if samples_only {
        return parse(&node_path, &node_bytes, None);
    }
    let ele_bytes = read_file(&ele_path)?;
    parse(&node_path, &node_bytes, Some((&ele_path, &ele_bytes)))
}

/// Parses the bytes of a `.node` file and of its `.ele` file (None: the nodes are scattered
/// samples); the paths name them in errors.
pub fn parse(node_path: &Path, node_bytes: &[u8], ele: Option<(&Path, &[u8])>) -> Result<MeshData> {
    let mut s = Scanner::new(node_path, node_bytes);
    if s.at_end() {
        return Err(s.error_at(0, "the file is empty"));
    }
    let n = integer(&mut s, "the number of points")?;
    let header_at = s.pos();
    let dim = integer(&mut s, "the dimension")?;
    if dim != 3 {
        return Err(s.error_at(
            header_at,
            format!("dimension {dim}: meshhaze reads 3D meshes"),
        ));
    }
    let n_attributes = integer(&mut s, "the number of attributes")?;
    let n_markers = integer(&mut s, "the number of boundary markers")?;
    if n_markers > 1 {
        return Err(s.error_at(
            header_at,
            format!("{n_markers} boundary markers per point (0 or 1 allowed)"),
        ));
    }
    let per_record = 4 + n_attributes + n_markers;
    s.check_room(n.saturating_mul(per_record), 0, "points")?;
    let mut nodes = Vec::with_capacity(n);
    let mut attributes = vec![Vec::with_capacity(n); n_attributes];
    let mut first_non_finite = vec![None; n_attributes];
    let mut base = 0;
    for i in 0..n {
        s.skip_whitespace_and_comments();
        let at = s.pos();
        let index = integer(&mut s, "a point index")?;
        if i == 0 {
            if index > 1 {
                return Err(s.error_at(
                    at,
                    format!("the first point has index {index}; indices start at 0 or 1"),
                ));
            }
            base = index;
        } else if index != base + i {
            return Err(s.error_at(
                at,
                format!(
                    "point index {index} where {} was expected (indices are consecutive)",
                    base + i
                ),
            ));
        }
        let p = DVec3::new(
            number(&mut s, "x")?,
            number(&mut s, "y")?,
            number(&mut s, "z")?,
        );
        if !p.is_finite() {
            return Err(s.error_at(at, format!("point {index} has a non-finite coordinate")));
        }
        nodes.push(p);
        for (k, values) in attributes.iter_mut().enumerate() {
            let at = s.pos();
            let v = number(&mut s, "a point attribute")?;
            if !v.is_finite() && first_non_finite[k].is_none() {
                first_non_finite[k] = Some((i, s.place(at)));
            }
            values.push(v);
        }
        if n_markers == 1 {
            number(&mut s, "a boundary marker")?;
        }
    }
    let arrays = attributes
        .into_iter()
        .zip(first_non_finite)
        .enumerate()
        .map(|(k, (values, first_non_finite))| DataArray {
            name: k.to_string(),
            association: Association::Point,
            components: 1,
            values,
            first_non_finite,
        })
        .collect();

    let Some((ele_path, ele_bytes)) = ele else {
        return Ok(MeshData {
            nodes,
            arrays,
            ..MeshData::default()
        });
    };
    let mut s = Scanner::new(ele_path, ele_bytes);
    if s.at_end() {
        return Err(s.error_at(0, "the file is empty"));
    }
    let n_tets = integer(&mut s, "the number of tetrahedra")?;
    let header_at = s.pos();
    let per_tet = integer(&mut s, "the number of nodes per tetrahedron")?;
    if per_tet != 4 && per_tet != 10 {
        return Err(s.error_at(
            header_at,
            format!("{per_tet} nodes per tetrahedron (4 or 10 expected)"),
        ));
    }
    let n_regions = integer(&mut s, "the number of region attributes")?;
    if n_regions > 1 {
        return Err(s.error_at(
            header_at,
            format!("{n_regions} region attributes (0 or 1 allowed)"),
        ));
    }
    s.check_room(
        n_tets.saturating_mul(1 + per_tet + n_regions),
        0,
        "tetrahedra",
    )?;
    let mut data = MeshData::default();
    for i in 0..n_tets {
        s.skip_whitespace_and_comments();
        let at = s.pos();
        let index = integer(&mut s, "a tetrahedron index")?;
        if index != base + i {
            return Err(s.error_at(
                at,
                format!("tetrahedron index {index} where {} was expected", base + i),
            ));
        }
        let mut cell = [0u32; 10];
        for slot in &mut cell[..per_tet] {
            let at = s.pos();
            let node = integer(&mut s, "a node index")?;
            if node < base || node - base >= n {
                return Err(s.error_at(at, format!("tetrahedron {index} references node {node} but the .node file has indices {base} to {}", base + n - 1)));
            }
            *slot = (node - base) as u32;
        }
        if n_regions == 1 {
            number(&mut s, "a region attribute")?;
        }
        if per_tet == 4 {
            data.tets.push([cell[0], cell[1], cell[2], cell[3]]);
            data.tet_parents.push(NO_PARENT);
        } else {
            let cell = in_vtk_order(cell, &nodes)
                .map_err(|problem| s.error_at(at, format!("tetrahedron {index}: {problem}")))?;
            split::split(CellKind::QuadraticTetra, &cell, 0, &mut data.tets);
            data.tet_parents
                .resize(data.tets.len(), data.parents.len() as u32);
            data.parents
                .extend(ParentCell::of_cell(CellKind::QuadraticTetra, cell));
        }
        data.tet_cells.resize(data.tets.len(), i as u32);
    }
    let cell_type = if per_tet == 4 {
        CellKind::Tetra
    } else {
        CellKind::QuadraticTetra
    }
    .vtk_code();
    data.cell_counts.insert(cell_type, n_tets);
    if per_tet == 10 {
        data.split_cells.insert(cell_type, n_tets);
    }
    Ok(MeshData {
        nodes,
        arrays,
        ..data
    })
}

/// A TetGen 10-node tet in VTK's order: the corners, then the node at the midpoint of each
/// of VTK's edges (0,1), (1,2), (0,2), (0,3), (1,3), (2,3), found by position: the nearest
/// midpoint, within 1e-3 of its edge's length plus the rounding of coordinates printed
/// with few digits or far from the origin (1e-9 of their size).
fn in_vtk_order(cell: [u32; 10], nodes: &[DVec3]) -> std::result::Result<[u32; MAX_NODES], String> {
    let at = |k: usize| nodes[cell[k] as usize];
    let mut vtk = [u32::MAX; MAX_NODES];
    vtk[..4].copy_from_slice(&cell[..4]);
    for (m, &node) in cell.iter().enumerate().skip(4) {
        let p = nodes[node as usize];
        let off = |&(i, j): &(usize, usize)| p.distance(0.5 * (at(i) + at(j)));
        let edge = (0..6)
            .min_by(|&a, &b| {
                let edges = &QUADRATIC_TETRA_EDGES;
                off(&edges[a]).total_cmp(&off(&edges[b]))
            })
            .filter(|&e| {
                let (i, j) = QUADRATIC_TETRA_EDGES[e];
                let rounding = 1e-9 * p.abs().max_element();
                off(&(i, j)) <= 1e-3 * at(i).distance(at(j)) + rounding
            })
            .ok_or_else(|| {
                format!(
                    "its node {} is at no edge's midpoint (TetGen puts -o2 nodes there)",
                    m + 1
                )
            })?;
        if vtk[4 + edge] != u32::MAX {
            return Err(format!(
                "two of its nodes are at the midpoint of one edge (node {})",
                m + 1
            ));
        }
        vtk[4 + edge] = node;
    }
    vtk[10..].fill(0);
    Ok(vtk)
}

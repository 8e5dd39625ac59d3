//! TetGen `.node` + `.ele` meshes (how a Delaunay tetrahedralisation made elsewhere arrives).
//!
//! `.node`: `<points> <dim = 3> <attributes> <boundary markers 0|1>`, then
//! `index x y z [attribute...] [marker]`. `.ele`: `<tets> <nodes per tet = 4> <region 0|1>`,
//! then `index n1 n2 n3 n4 [region]`. `#` starts a comment anywhere; blank lines are free.
//! Indices start at 0 or 1 (TetGen's `-z`); the base is that of the first `.node` record and
//! `.ele` uses the same. The node attributes become point arrays named `0`, `1`, ...
//! 10-node (quadratic) tets are refused for now. A `.node` file given without a `.ele` beside
//! it holds scattered samples (its attributes are their values).

use std::path::{Path, PathBuf};

use glam::DVec3;

use super::scanner::Scanner;
use super::{Association, DataArray, MeshData, read_file};
use crate::error::{Error, Result};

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
    if per_tet == 10 {
        return Err(Error::unsupported(
            ele_path,
            "10-node (quadratic) tetrahedra are not supported yet",
        ));
    }
    if per_tet != 4 {
        return Err(s.error_at(
            header_at,
            format!("{per_tet} nodes per tetrahedron (4 expected)"),
        ));
    }
    let n_regions = integer(&mut s, "the number of region attributes")?;
    if n_regions > 1 {
        return Err(s.error_at(
            header_at,
            format!("{n_regions} region attributes (0 or 1 allowed)"),
        ));
    }
    s.check_room(n_tets.saturating_mul(5 + n_regions), 0, "tetrahedra")?;
    let mut tets = Vec::with_capacity(n_tets);
    for i in 0..n_tets {
        let at = s.pos();
        let index = integer(&mut s, "a tetrahedron index")?;
        if index != base + i {
            return Err(s.error_at(
                at,
                format!("tetrahedron index {index} where {} was expected", base + i),
            ));
        }
        let mut tet = [0u32; 4];
        for slot in &mut tet {
            let at = s.pos();
            let node = integer(&mut s, "a node index")?;
            if node < base || node - base >= n {
                return Err(s.error_at(at, format!("tetrahedron {index} references node {node} but the .node file has indices {base} to {}", base + n - 1)));
            }
            *slot = (node - base) as u32;
        }
        tets.push(tet);
        if n_regions == 1 {
            number(&mut s, "a region attribute")?;
        }
    }
    let mut cell_counts = super::CellCounts::new();
    cell_counts.insert(10, tets.len());
    Ok(MeshData {
        nodes,
        tet_cells: (0..tets.len() as u32).collect(),
        tets,
        cell_counts,
        arrays,
        ..MeshData::default()
    })
}

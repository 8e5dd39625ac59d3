//! The cell-to-tets collector every mesh reader shares: a file's cell list (offsets into a
//! connectivity, a VTK type per cell, a polyhedron's connectivity being its face stream)
//! becomes tets: tetra kept, the kinds [`crate::mesh::split`] takes split (with the nodes it
//! adds at cell centres, and each cell's own function kept as its parent), cells of dimension
//! 0 to 2 skipped and counted, other volume cells refused with their types and counts.

use std::collections::HashMap;
use std::path::Path;

use glam::DVec3;

use super::{Association, MeshData};
use crate::error::{Error, Place, Result};
use crate::field::ParentCell;
use crate::field::parent::{MAX_NODES, NO_PARENT};
use crate::mesh::cell::CellKind;
use crate::mesh::split;

/// The tets of a cell list (n + 1 offsets into the connectivity, a VTK type per cell; a
/// polyhedron's connectivity is its face stream): tetra kept, the cells of
/// [`crate::mesh::split`] split, cells of dimension 0 to 2 skipped and counted, other volume
/// cells refused with their types and counts. `node_place(c, k)` locates the k-th node of
/// cell c, `types_place` the cell types, for errors.
pub(super) fn collect_tets(
    path: &Path,
    data: &mut MeshData,
    (offsets, connectivity, types): (&[u64], &[u64], &[u64]),
    node_place: &dyn Fn(usize, usize) -> Place,
    types_place: Place,
) -> Result<()> {
    let mut refused = Vec::new();
    let original_nodes = data.nodes.len();
    // The nodes added at the centres of split hexahedra and polyhedra (and of polyhedra's
    // larger faces), as weighted sums of their nodes.
    let mut centres = Centres::default();
    // The nodes at the centres of polyhedra's faces of 5 or more points, by their points.
    let mut face_centres: HashMap<Vec<u64>, u32> = HashMap::new();
    for (c, &cell_type) in types.iter().enumerate() {
        let cell_type = u8::try_from(cell_type).map_err(|_| {
            Error::parse(
                path,
                types_place,
                format!("cell {c} has type {cell_type}, not a VTK cell type"),
            )
        })?;
        *data.cell_counts.entry(cell_type).or_default() += 1;
        let kind = CellKind::from_vtk(cell_type);
        let (a, b) = (offsets[c] as usize, offsets[c + 1] as usize);
        // The cell's nodes, checked against the file's points.
        let cell_nodes = || -> Result<[u32; MAX_NODES]> {
            let mut nodes = [0u32; MAX_NODES];
            for (k, &node) in connectivity[a..b].iter().enumerate() {
                if node >= original_nodes as u64 {
                    return Err(Error::parse(
                        path,
                        node_place(c, k),
                        format!(
                            "cell {c} references point {node} but the file has {original_nodes} points"
                        ),
                    ));
                }
                nodes[k] = node as u32;
            }
            Ok(nodes)
        };
        if kind == CellKind::Tetra {
            if b - a != 4 {
                return Err(Error::parse(
                    path,
                    node_place(c, 0),
                    format!("cell {c} is a tetra with {} points", b - a),
                ));
            }
            let nodes = cell_nodes()?;
            data.tets.push([nodes[0], nodes[1], nodes[2], nodes[3]]);
            data.tet_cells.push(c as u32);
            data.tet_parents.push(NO_PARENT);
        } else if let Some(n) = kind.node_count().filter(|_| kind.is_split()) {
            if b - a != n {
                return Err(Error::parse(
                    path,
                    node_place(c, 0),
                    format!(
                        "cell {c} is a {} with {} points ({n} expected)",
                        kind.name(),
                        b - a
                    ),
                ));
            }
            let nodes = cell_nodes()?;
            let centre = (original_nodes + centres.len()) as u32;
            if kind.splits_around_centre() {
                centres.push(centre_weights(
                    &nodes,
                    kind == CellKind::QuadraticHexahedron,
                ));
            }
            let before = data.tets.len();
            split::split(kind, &nodes[..n], centre, &mut data.tets);
            let added = data.tets.len() - before;
            data.tet_cells.extend(std::iter::repeat_n(c as u32, added));
            let parent = u32::try_from(data.parents.len())
                .map_err(|_| Error::unsupported(path, "more than 2^32 split cells"))?;
            data.parents.push(
                ParentCell::of_cell(kind, nodes)
                    .expect("a kind the split takes has a function of its own"),
            );
            data.tet_parents.extend(std::iter::repeat_n(parent, added));
            *data.split_cells.entry(cell_type).or_default() += 1;
        } else if kind == CellKind::Polyhedron {
            let faces = split::polyhedron_faces(&connectivity[a..b], original_nodes).map_err(
                |(k, what)| {
                    Error::parse(
                        path,
                        node_place(c, k),
                        format!("cell {c} (a polyhedron): {what}"),
                    )
                },
            )?;
            let mut vertices: Vec<u64> = faces.concat();
            vertices.sort_unstable();
            vertices.dedup();
            let centre = (original_nodes + centres.len()) as u32;
            centres.push_mean(vertices.into_iter());
            let mut face_centre = |face: &[u64]| {
                let mut key: Vec<u64> = face.to_vec();
                key.sort_unstable();
                *face_centres.entry(key).or_insert_with(|| {
                    centres.push_mean(face.iter().copied());
                    (original_nodes + centres.len() - 1) as u32
                })
            };
            let before = data.tets.len();
            split::split_polyhedron(
                &faces,
                centre,
                &data.nodes,
                &mut face_centre,
                &mut data.tets,
            );
            let added = data.tets.len() - before;
            data.tet_cells.extend(std::iter::repeat_n(c as u32, added));
            data.tet_parents
                .extend(std::iter::repeat_n(NO_PARENT, added));
            data.polyhedron_tets += added;
            *data.split_cells.entry(cell_type).or_default() += 1;
        } else if let CellKind::LowerDimensional(_) = kind {
            data.skipped_cells += 1;
        } else {
            refused.push(cell_type);
        }
    }
    add_centres(data, original_nodes, &centres)?;
    if !refused.is_empty() {
        let listed: Vec<String> = data
            .cell_counts
            .iter()
            .filter(|&(&t, _)| matches!(CellKind::from_vtk(t), CellKind::Unsupported(_)))
            .map(|(&t, &n)| format!("{n} {} (type {t})", CellKind::from_vtk(t).name()))
            .collect();
        return Err(Error::unsupported(
            path,
            format!(
                "cells other than tetrahedra, hexahedra, voxels, wedges, pyramids, polyhedra and the quadratic tetrahedra (10-node), hexahedra (20-node), wedges (15-node) and pyramids (13-node) are not supported yet: {} (and {} tetra); split them into tetrahedra first",
                listed.join(", "),
                data.cell_counts
                    .get(&CellKind::Tetra.vtk_code())
                    .copied()
                    .unwrap_or(0)
            ),
        ));
    }
    Ok(())
}

/// A hexahedron's centre, node for node: `(node, weight)` pairs whose weighted sums give
/// its position and values there, x(1/2, 1/2, 1/2) and u(1/2, 1/2, 1/2): the mean of the
/// corners for a linear one, -1/4 of each corner and +1/4 of each mid-edge node for a
/// 20-node one (its serendipity functions there).
fn centre_weights(
    nodes: &[u32; MAX_NODES],
    quadratic: bool,
) -> impl Iterator<Item = (u32, f64)> + '_ {
    let count = if quadratic { 20 } else { 8 };
    nodes[..count].iter().enumerate().map(move |(k, &n)| {
        let w = match (quadratic, k < 8) {
            (false, _) => 0.125,
            (true, true) => -0.25,
            (true, false) => 0.25,
        };
        (n, w)
    })
}

/// The nodes added at the centres of split hexahedra and polyhedra, each a weighted sum of
/// the cell's nodes (position and values alike).
#[derive(Default)]
struct Centres {
    weights: Vec<(u32, f64)>,
    /// Per centre, the end of its weights.
    ends: Vec<usize>,
}

impl Centres {
    fn len(&self) -> usize {
        self.ends.len()
    }

    fn push(&mut self, weights: impl IntoIterator<Item = (u32, f64)>) {
        self.weights.extend(weights);
        self.ends.push(self.weights.len());
    }

    /// A centre at the mean of `nodes`.
    fn push_mean(&mut self, nodes: impl ExactSizeIterator<Item = u64>) {
        let weight = 1.0 / nodes.len() as f64;
        self.push(nodes.map(|n| (n as u32, weight)));
    }

    fn iter(&self) -> impl Iterator<Item = &[(u32, f64)]> {
        let starts = std::iter::once(0).chain(self.ends.iter().copied());
        starts.zip(&self.ends).map(|(a, &b)| &self.weights[a..b])
    }
}

/// The centre nodes of split hexahedra and polyhedra, and every point array (of the file's
/// node count) given the value there.
fn add_centres(data: &mut MeshData, original: usize, centres: &Centres) -> Result<()> {
    if centres.len() == 0 {
        return Ok(());
    }
    if original + centres.len() > u32::MAX as usize {
        return Err(Error::InvalidMesh(format!(
            "{original} nodes and {} cell centres are more than 2^32",
            centres.len()
        )));
    }
    for weights in centres.iter() {
        let centre: DVec3 = weights
            .iter()
            .map(|&(n, w)| w * data.nodes[n as usize])
            .sum();
        data.nodes.push(centre);
    }
    for array in &mut data.arrays {
        if array.association != Association::Point || array.tuples() != original {
            continue;
        }
        let c = array.components;
        for weights in centres.iter() {
            for k in 0..c {
                let value = weights
                    .iter()
                    .map(|&(n, w)| w * array.values[n as usize * c + k])
                    .sum::<f64>();
                array.values.push(value);
            }
        }
    }
    Ok(())
}

//! Conforming splits of hexahedra, voxels, wedges, pyramids and their quadratic forms into
//! tets.
//!
//! Every quad face is cut by the diagonal through its vertex of smallest global index, a
//! rule both cells sharing the face apply alike, so the tets of neighbouring cells meet face
//! to face (no cracks) whatever the cells' orientations:
//! - pyramid: its base cut so, and each half joined to the apex (2 tets);
//! - wedge: relabelled so that its smallest vertex is a0 (bottom a0 a1 a2, top b0 b1 b2);
//!   (a0, b0, b1, b2), and the pyramid (a1, a2, b2, b1; a0) cut through its base (3 tets);
//! - hexahedron and voxel: a node added at the centroid, and each face's two triangles joined
//!   to it (12 tets); the centre takes the cell's own value there (the mean of the corner
//!   values for a linear one, -1/4 of the corners' plus 1/4 of the mid-edge nodes' for a
//!   20-node one);
//! - polyhedron (faces given): a node added at the mean of its vertices, and one at the mean
//!   of each face's vertices where the face has 5 or more, or is a quad with three points on
//!   a line (shared by the two cells on it); each takes the mean of those vertices' values.
//!   Triangles are joined to the cell's node as they are, other quads cut as above, the rest
//!   fanned from their own node (so that collinear vertices, where a neighbour's edge was
//!   split, make no flat tet). The value
//!   inside is linear per tet, not VTK's mean value coordinates: exact for a linear field,
//!   the split shows for others. The cell is taken as star-shaped about its node, as CFD
//!   cells are;
//! - quadratic tetra (10 nodes): the tet of its corners; a quadratic hexahedron (20 nodes),
//!   wedge (15 nodes) or pyramid (13 nodes): split as the linear cell of its corners. Their
//!   mid-edge nodes carry their functions, not their geometry: a curved one is walked
//!   straight.
//!
//! The split serves the walk and the point location. The value inside each tet is that of
//! the cell it came from ([`crate::field::ParentCell::of_cell`]), not linear per tet, so
//! a quadratic cell needs no more tets than its corners make, and its faces meet a
//! neighbour's, linear or quadratic, corner to corner.

use glam::DVec3;

use super::cell::{CellKind, VOXEL_AS_HEXAHEDRON};
use crate::geometry::orient2d;

/// The two triangles of quad (a, b, c, d) (in cyclic order), cut through its smallest
/// vertex.
fn quad(q: [u32; 4]) -> [[u32; 3]; 2] {
    let [a, b, c, d] = q;
    if a.min(c) < b.min(d) {
        [[a, b, c], [a, c, d]]
    } else {
        [[a, b, d], [b, c, d]]
    }
}

/// The pyramid over `base` (a quad) with apex `apex`, as 2 tets.
fn pyramid(base: [u32; 4], apex: u32) -> [[u32; 4]; 2] {
    quad(base).map(|[a, b, c]| [a, b, c, apex])
}

/// The tets of a cell of `kind` with nodes `v` (VTK order), [`CellKind::tets_per_split`] of
/// them; `centre` is the index of the node added at a hexahedron's centroid. Orientation is
/// left to the mesh. Only kinds the split takes ([`CellKind::is_split`]) are given.
pub fn split(kind: CellKind, v: &[u32], centre: u32, out: &mut Vec<[u32; 4]>) {
    debug_assert!(kind.is_split(), "{kind:?} is not split");
    match kind {
        CellKind::QuadraticTetra => out.push([v[0], v[1], v[2], v[3]]),
        CellKind::Pyramid | CellKind::QuadraticPyramid => {
            out.extend(pyramid([v[0], v[1], v[2], v[3]], v[4]))
        }
        CellKind::Wedge | CellKind::QuadraticWedge => {
            let k = (0..6).min_by_key(|&i| v[i]).expect("six nodes");
            // Relabel so that the smallest vertex is a0: rotate, and swap the two
            // triangles if it is on the top one.
            let (bottom, top) = if k < 3 { (0, 3) } else { (3, 0) };
            let r = k % 3;
            let a = [0, 1, 2].map(|i| v[bottom + (r + i) % 3]);
            let b = [0, 1, 2].map(|i| v[top + (r + i) % 3]);
            out.push([a[0], b[0], b[1], b[2]]);
            out.extend(pyramid([a[1], a[2], b[2], b[1]], a[0]));
        }
        CellKind::Hexahedron | CellKind::Voxel | CellKind::QuadraticHexahedron => {
            let h: [u32; 8] = if kind == CellKind::Voxel {
                VOXEL_AS_HEXAHEDRON.map(|k| v[k])
            } else {
                std::array::from_fn(|k| v[k])
            };
            for face in [
                [0, 1, 2, 3],
                [4, 5, 6, 7],
                [0, 1, 5, 4],
                [1, 2, 6, 5],
                [2, 3, 7, 6],
                [3, 0, 4, 7],
            ] {
                out.extend(pyramid(face.map(|i| h[i]), centre));
            }
        }
        CellKind::Tetra
        | CellKind::Polyhedron
        | CellKind::LowerDimensional(_)
        | CellKind::Unsupported(_) => {}
    }
}

/// The faces of a polyhedron from VTK's face stream: the number of faces, then each face as
/// its number of points and their indices. Checked: at least 4 faces, each of at least 3
/// distinct points below `points`, the stream used up exactly, and each edge on exactly two
/// faces (a closed surface, so that its tets leave no gap). The error gives the stream entry
/// where it shows.
pub fn polyhedron_faces(stream: &[u64], points: usize) -> Result<Vec<&[u64]>, (usize, String)> {
    let count = |k: usize, what: &dyn Fn() -> String| {
        stream
            .get(k)
            .map(|&n| n as usize)
            .ok_or_else(|| (k, format!("the face stream ends before {}", what())))
    };
    let n_faces = count(0, &|| "the number of faces".into())?;
    if n_faces < 4 {
        return Err((0, format!("{n_faces} faces (a polyhedron has at least 4)")));
    }
    let mut faces = Vec::new();
    let mut k = 1;
    for f in 0..n_faces {
        let n = count(k, &|| format!("face {f}'s point count"))?;
        if n < 3 || n > stream.len() - k - 1 {
            return Err((
                k,
                format!(
                    "face {f} has {n} points ({} entries remain in the stream)",
                    stream.len() - k - 1
                ),
            ));
        }
        let face = &stream[k + 1..k + 1 + n];
        if let Some(i) = face.iter().position(|&v| v >= points as u64) {
            return Err((
                k + 1 + i,
                format!(
                    "face {f} references point {} but the file has {points} points",
                    face[i]
                ),
            ));
        }
        if let Some(i) = first_repeat(face) {
            return Err((k + 1 + i, format!("face {f} lists point {} twice", face[i])));
        }
        faces.push(face);
        k += 1 + n;
    }
    if k != stream.len() {
        return Err((
            k,
            format!(
                "the {n_faces} faces end at entry {k} but the stream has {}",
                stream.len()
            ),
        ));
    }
    let mut edges: Vec<(u64, u64)> = faces
        .iter()
        .flat_map(|face| {
            (0..face.len()).map(|i| {
                let (a, b) = (face[i], face[(i + 1) % face.len()]);
                (a.min(b), a.max(b))
            })
        })
        .collect();
    edges.sort_unstable();
    for run in edges.chunk_by(|x, y| x == y) {
        if run.len() != 2 {
            let (a, b) = run[0];
            return Err((
                0,
                format!(
                    "the faces are not closed: edge ({a}, {b}) is on {} of them (2 expected)",
                    run.len()
                ),
            ));
        }
    }
    Ok(faces)
}

/// The position of the first point of `face` that an earlier one repeats: by pairs on a
/// small face, through a sorted copy on a large one (a file's face may be long).
fn first_repeat(face: &[u64]) -> Option<usize> {
    if face.len() <= 16 {
        return (1..face.len()).find(|&i| face[..i].contains(&face[i]));
    }
    let mut sorted: Vec<(u64, usize)> = face.iter().copied().zip(0..).collect();
    sorted.sort_unstable();
    sorted
        .windows(2)
        .filter(|w| w[0].0 == w[1].0)
        .map(|w| w[1].1)
        .min()
}

/// Whether a, b and c lie on one line: exactly, by their projections on the three
/// coordinate planes (so whatever their order).
fn collinear(a: DVec3, b: DVec3, c: DVec3) -> bool {
    let flat = |i: usize, j: usize| orient2d([a[i], a[j]], [b[i], b[j]], [c[i], c[j]]) == 0.0;
    flat(0, 1) && flat(1, 2) && flat(2, 0)
}

/// The tets of a polyhedron with `faces` (indices of `nodes`, as [`polyhedron_faces`]
/// checked them) around the node `centre`: a triangle joined to it, a quad cut through its
/// smallest vertex ([`quad`]), a larger face, or a quad whose cut would leave a flat
/// triangle (three of its points on a line), fanned from its own node `face_centre(face)`.
/// Each choice depends on the face alone, so a face shared with another cell is cut alike
/// from both sides.
pub fn split_polyhedron(
    faces: &[&[u64]],
    centre: u32,
    nodes: &[DVec3],
    face_centre: &mut dyn FnMut(&[u64]) -> u32,
    out: &mut Vec<[u32; 4]>,
) {
    let flat =
        |[a, b, c]: [u32; 3]| collinear(nodes[a as usize], nodes[b as usize], nodes[c as usize]);
    for &face in faces {
        let at = |i: usize| face[i % face.len()] as u32;
        let halves = (face.len() == 4).then(|| quad([at(0), at(1), at(2), at(3)]));
        match (face.len(), halves) {
            (3, _) => out.push([at(0), at(1), at(2), centre]),
            (4, Some(halves)) if !halves.into_iter().any(flat) => {
                out.extend(halves.map(|[a, b, c]| [a, b, c, centre]))
            }
            (n, _) => {
                let middle = face_centre(face);
                out.extend((0..n).map(|i| [at(i), at(i + 1), middle, centre]));
            }
        }
    }
}

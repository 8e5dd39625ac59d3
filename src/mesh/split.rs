//! Conforming splits of hexahedra, voxels, wedges and pyramids into tets.
//!
//! Every quad face is cut by the diagonal through its vertex of smallest global index, a
//! rule both cells sharing the face apply alike, so the tets of neighbouring cells meet face
//! to face (no cracks) whatever the cells' orientations:
//! - pyramid: its base cut so, and each half joined to the apex (2 tets);
//! - wedge: relabelled so that its smallest vertex is a0 (bottom a0 a1 a2, top b0 b1 b2);
//!   (a0, b0, b1, b2), and the pyramid (a1, a2, b2, b1; a0) cut through its base (3 tets);
//! - hexahedron and voxel: a node added at the centroid, and each face's two triangles joined
//!   to it (12 tets); the centre takes the mean of the corner values, which is the trilinear
//!   function's value there.
//!
//! Inside a split cell the field is linear per tet: exact for fields linear in the cell,
//! an approximation of the cell's own trilinear (or, for a pyramid, rational) function
//! otherwise.

/// VTK cell types this module splits.
pub const HEXAHEDRON: u8 = 12;
pub const VOXEL: u8 = 11;
pub const WEDGE: u8 = 13;
pub const PYRAMID: u8 = 14;

/// The number of nodes of a splittable VTK cell type.
pub fn node_count(cell_type: u8) -> Option<usize> {
    match cell_type {
        HEXAHEDRON | VOXEL => Some(8),
        WEDGE => Some(6),
        PYRAMID => Some(5),
        _ => None,
    }
}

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

/// The tets of a cell of `cell_type` with nodes `v` (VTK order); `centre` is the index of
/// the node added at a hexahedron's centroid. Orientation is left to the mesh.
pub fn split(cell_type: u8, v: &[u32], centre: u32, out: &mut Vec<[u32; 4]>) {
    match cell_type {
        PYRAMID => out.extend(pyramid([v[0], v[1], v[2], v[3]], v[4])),
        WEDGE => {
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
        HEXAHEDRON | VOXEL => {
            let h: [u32; 8] = if cell_type == VOXEL {
                [v[0], v[1], v[3], v[2], v[4], v[5], v[7], v[6]]
            } else {
                [v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]]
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
        _ => unreachable!("only splittable types are split"),
    }
}

//! Conforming splits of hexahedra, voxels, wedges, pyramids and quadratic tets into tets.
//!
//! Every quad face is cut by the diagonal through its vertex of smallest global index, a
//! rule both cells sharing the face apply alike, so the tets of neighbouring cells meet face
//! to face (no cracks) whatever the cells' orientations:
//! - pyramid: its base cut so, and each half joined to the apex (2 tets);
//! - wedge: relabelled so that its smallest vertex is a0 (bottom a0 a1 a2, top b0 b1 b2);
//!   (a0, b0, b1, b2), and the pyramid (a1, a2, b2, b1; a0) cut through its base (3 tets);
//! - hexahedron and voxel: a node added at the centroid, and each face's two triangles joined
//!   to it (12 tets); the centre takes the mean of the corner values, which is the trilinear
//!   function's value there;
//! - quadratic tetra (10 nodes): cut at its mid-edge nodes into the 4 corner tets and the
//!   inner octahedron, which is cut along its shortest diagonal into 4 (8 tets, no node
//!   added). Each face is cut into its 4 sub-triangles, whatever the neighbour, so the split
//!   conforms.
//!
//! Inside a split cell the field is linear per tet: exact for fields linear in the cell,
//! an approximation of the cell's own trilinear (or, for a pyramid, rational, or for a
//! quadratic tet, quadratic) function otherwise. For quadratic tets the difference is bounded
//! by [`quadratic_error_bound`].

use glam::{DMat3, DVec3};

/// VTK cell types this module splits.
pub const HEXAHEDRON: u8 = 12;
pub const VOXEL: u8 = 11;
pub const WEDGE: u8 = 13;
pub const PYRAMID: u8 = 14;
pub const QUADRATIC_TETRA: u8 = 24;

/// The number of nodes of a splittable VTK cell type.
pub fn node_count(cell_type: u8) -> Option<usize> {
    match cell_type {
        HEXAHEDRON | VOXEL => Some(8),
        WEDGE => Some(6),
        PYRAMID => Some(5),
        QUADRATIC_TETRA => Some(10),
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

/// The number of tets [`split`] makes of a cell of a splittable type.
pub fn tets_per_cell(cell_type: u8) -> usize {
    match cell_type {
        PYRAMID => 2,
        WEDGE => 3,
        QUADRATIC_TETRA => 8,
        HEXAHEDRON | VOXEL => 12,
        _ => unreachable!("only splittable types are split"),
    }
}

/// The mid-edge node of each edge of a VTK quadratic tetra, by its local index: nodes 4..9
/// sit on edges (0,1), (1,2), (0,2), (0,3), (1,3), (2,3).
pub const QUADRATIC_TETRA_EDGES: [(usize, usize); 6] =
    [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)];

/// The 8 tets of a quadratic tetra with nodes `v` (VTK order) at `positions`: the corner tets,
/// and the inner octahedron cut along its shortest diagonal (the first of equal ones).
fn quadratic_tetra(v: &[u32], positions: &[DVec3]) -> [[u32; 4]; 8] {
    // The octahedron's three diagonals join opposite mid-edge nodes; for each, the other
    // four mid-edge nodes in cyclic order around it (consecutive ones share a corner).
    const DIAGONALS: [((usize, usize), [usize; 4]); 3] = [
        ((4, 9), [5, 8, 7, 6]),
        ((5, 7), [4, 6, 9, 8]),
        ((6, 8), [4, 5, 9, 7]),
    ];
    let length = |(a, b): (usize, usize)| {
        positions[v[a] as usize].distance_squared(positions[v[b] as usize])
    };
    let &((a, b), ring) = DIAGONALS
        .iter()
        .min_by(|x, y| length(x.0).total_cmp(&length(y.0)))
        .expect("three diagonals");
    let t = |l: [usize; 4]| l.map(|i| v[i]);
    [
        t([0, 4, 6, 7]),
        t([4, 1, 5, 8]),
        t([6, 5, 2, 9]),
        t([7, 8, 9, 3]),
        t([a, b, ring[0], ring[1]]),
        t([a, b, ring[1], ring[2]]),
        t([a, b, ring[2], ring[3]]),
        t([a, b, ring[3], ring[0]]),
    ]
}

/// The tets of a cell of `cell_type` with nodes `v` (VTK order) at `positions`; `centre` is
/// the index of the node added at a hexahedron's centroid. Orientation is left to the mesh.
pub fn split(cell_type: u8, v: &[u32], centre: u32, positions: &[DVec3], out: &mut Vec<[u32; 4]>) {
    match cell_type {
        QUADRATIC_TETRA => out.extend(quadratic_tetra(v, positions)),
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

/// How far the linear function on the 8 tets of a straight-sided quadratic tetra can be
/// from the tetra's own quadratic function u (the 10 shape functions, values `u` in VTK
/// order). With H the (constant) Hessian of u, for x in a sub-tet with vertices v_i and
/// barycentric weights w_i, Taylor's formula at x gives exactly
///   u(x) - sum w_i u(v_i) = -1/2 sum w_i (v_i - x)^T H (v_i - x),
/// and sum w_i |v_i - x|^2 = R^2 - |x - c|^2 <= R^2 (c, R: the sub-tet's circumcentre and
/// radius) as well as <= max_i |v_i - x|^2 <= h^2 (h: its longest edge), so
///   |u - linear| <= 1/2 |H|_F min(R^2, h^2),
/// maximised over the 8 sub-tets (|H|_F, the Frobenius norm, bounds the spectral norm). None
/// for a flat tetra. For a curved one (mid-edge nodes off their edges) the shape functions
/// live on the curved cell, so this is an estimate: H of the straight tetra through its
/// corners, the reach of the 8 tets through its nodes.
pub fn quadratic_error_bound(v: &[u32], positions: &[DVec3], u: &[f64]) -> Option<f64> {
    let p = |i: usize| positions[v[i] as usize];
    let value = |i: usize| u[v[i] as usize];
    // Barycentric gradients: the rows of the inverse of [p1 - p0, p2 - p0, p3 - p0]^T.
    let edges = DMat3::from_cols(p(1) - p(0), p(2) - p(0), p(3) - p(0)).transpose();
    let det = edges.determinant();
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inverse = edges.inverse();
    let g1 = inverse.col(0);
    let g2 = inverse.col(1);
    let g3 = inverse.col(2);
    let g = [-(g1 + g2 + g3), g1, g2, g3];
    let outer = |a: DVec3, b: DVec3| DMat3::from_cols(a * b.x, a * b.y, a * b.z);
    // u = sum_i u_i w_i (2 w_i - 1) + sum_(i,j) 4 u_ij w_i w_j, so
    // H = sum_i 4 u_i g_i g_i^T + sum_(i,j) 4 u_ij (g_i g_j^T + g_j g_i^T).
    let mut hessian = DMat3::ZERO;
    for (i, gi) in g.iter().enumerate() {
        hessian += outer(*gi, *gi) * (4.0 * value(i));
    }
    for (k, &(i, j)) in QUADRATIC_TETRA_EDGES.iter().enumerate() {
        hessian += (outer(g[i], g[j]) + outer(g[j], g[i])) * (4.0 * value(4 + k));
    }
    let norm = hessian
        .to_cols_array()
        .iter()
        .map(|x| x * x)
        .sum::<f64>()
        .sqrt();
    let mut tets = Vec::with_capacity(8);
    split(QUADRATIC_TETRA, v, 0, positions, &mut tets);
    let reach = tets
        .iter()
        .map(|tet| {
            let q = tet.map(|n| positions[n as usize]);
            let longest = (0..4)
                .flat_map(|i| (i + 1..4).map(move |j| (i, j)))
                .map(|(i, j)| q[i].distance_squared(q[j]))
                .fold(0.0, f64::max);
            circumradius_squared(q).map_or(longest, |r2| r2.min(longest))
        })
        .fold(0.0, f64::max);
    Some(0.5 * norm * reach)
}

/// The squared circumradius of a tet, None if it is flat.
fn circumradius_squared(q: [DVec3; 4]) -> Option<f64> {
    let (a, b, c) = (q[1] - q[0], q[2] - q[0], q[3] - q[0]);
    let det = 2.0 * a.dot(b.cross(c));
    if det == 0.0 {
        return None;
    }
    let centre = (a.length_squared() * b.cross(c)
        + b.length_squared() * c.cross(a)
        + c.length_squared() * a.cross(b))
        / det;
    Some(centre.length_squared())
}

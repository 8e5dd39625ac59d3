//! Parent cells: the hexahedra, wedges, pyramids and quadratic tets that were split into tets
//! for the walk ([`crate::mesh::split`]) keep their own function inside. With reference
//! coordinates r and the cell's shape functions N_k (the isoparametric map
//! x(r) = sum_k N_k(r) x_k), the value at x is
//!   u(x) = sum_k N_k(r(x)) u_k,
//! r(x) found by Newton's method on x(r) = x from the point's place in its sub-tet (exact at
//! once where the map is affine). The split only serves the walk and the point location: on
//! cells with planar faces the field does not show it. Where a cell's faces are not planar
//! (a distorted hexahedron, a curved quadratic tet) its sub-tets reach a little beyond or
//! short of its own shape: there the function is extended a little (up to
//! [`REFERENCE_SLACK`]), and two such cells may differ slightly on the face they share.
//! Where the map cannot place a point at all (a folded or flat cell), the tet's own linear
//! value stands.
//!
//! Shape functions (VTK's parametric cells):
//! - hexahedron, r in [0, 1]^3: N_k = prod_a (r_a or 1 - r_a), trilinear (a voxel is stored
//!   in hexahedron order);
//! - wedge: N = lambda_i(r, s) (1 - t) on the first triangle, lambda_i(r, s) t on the second,
//!   lambda = (1 - r - s, r, s);
//! - pyramid: the base's bilinear functions times (1 - t), and t at the apex (vtkPyramid);
//! - quadratic tetra: lambda_i (2 lambda_i - 1) at the corners and 4 lambda_i lambda_j at the
//!   mid-edge nodes, lambda = (1 - r - s - t, r, s, t);
//! - quadratic (20-node, serendipity) hexahedron, with xi = 2 r - 1 in [-1, 1]^3 and a node's
//!   own coordinates c: 1/8 (1 + xi.c_x)(1 + eta.c_y)(1 + zeta.c_z)(xi.c_x + eta.c_y +
//!   zeta.c_z - 2) at the corners, 1/4 (1 - xi^2)(1 + eta.c_y)(1 + zeta.c_z) at a mid-edge
//!   node on an x edge (and likewise for y and z edges);
//! - quadratic (15-node) wedge, with zeta = 2 t - 1 and c = -1 below, +1 above:
//!   1/2 L (2 L - 1)(1 + zeta.c) - 1/2 L (1 - zeta^2) at the corners, 2 L_a L_b (1 + zeta.c)
//!   on the triangles' edges, L (1 - zeta^2) on the vertical edges;
//! - quadratic (13-node) pyramid, vtkQuadraticPyramid's: with (a, b, c) = 2 r - 1 in
//!   [-1, 1]^3 and, at base corner k, A = a.a_k, B = b.b_k (a_k, b_k = -+1):
//!   -1/16 (1 + A)(1 + B)(1 - c)(4 - 3 A - 3 B + 2 A B + 2 c - A c - B c + 2 A B c) at the
//!   corners, c (1 + c) / 2 at the apex, 1/8 (1 - a^2)(1 + B)(1 - c)(2 - B (1 + c)) on the
//!   base's edges along a (and likewise along b), 1/4 (1 + A)(1 + B)(1 - c^2) on the edges to
//!   the apex. Like the linear pyramid's, the map collapses the top face r_z = 1 to the
//!   apex; on the base it is the 8-node serendipity quad, on each side face the 6-node
//!   quadratic triangle, so it meets 20-node hexahedra and 10-node tets conformingly.
//!
//! Where the map is affine (a parallelepiped, a wedge whose triangles are translates of each
//! other, a straight quadratic tetra) r is linear along a ray, so the value is a polynomial of
//! degree at most 3 in the ray's parameter; on a distorted or curved cell (and on every
//! pyramid, whose map collapses at the apex) it is not.

use glam::{DMat3, DVec3};

use crate::mesh::TetMesh;
pub use crate::mesh::cell::MAX_NODES;
use crate::mesh::cell::{
    CellKind, QUADRATIC_HEXAHEDRON_EDGES, QUADRATIC_PYRAMID_EDGES, QUADRATIC_TETRA_EDGES,
    QUADRATIC_WEDGE_EDGES, VOXEL_AS_HEXAHEDRON,
};

/// The kinds of parent cell, by their shape functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Shape {
    Hexahedron,
    Wedge,
    Pyramid,
    QuadraticTetra,
    QuadraticHexahedron,
    QuadraticWedge,
    QuadraticPyramid,
}

/// The reference corners of a VTK hexahedron, r in {0, 1}^3: the bottom quad, then the top.
const HEXAHEDRON_CORNERS: [[usize; 3]; 8] = [
    [0, 0, 0],
    [1, 0, 0],
    [1, 1, 0],
    [0, 1, 0],
    [0, 0, 1],
    [1, 0, 1],
    [1, 1, 1],
    [0, 1, 1],
];

/// How far (in reference coordinates) a point may lie outside its cell's reference shape
/// and still take the cell's function.
pub const REFERENCE_SLACK: f64 = 0.25;

/// Newton iterations before the map is taken as converged (affine maps need one).
const NEWTON_STEPS: usize = 12;

impl Shape {
    pub fn node_count(self) -> usize {
        self.kind()
            .node_count()
            .expect("a shape's kind has a node count")
    }

    pub fn name(self) -> &'static str {
        match self {
            Shape::Hexahedron => "hexahedra (trilinear)",
            Shape::Wedge => "wedges (linear x linear)",
            Shape::Pyramid => "pyramids (VTK's collapsed trilinear)",
            Shape::QuadraticTetra => "quadratic tetra (10-node)",
            Shape::QuadraticHexahedron => "quadratic hexahedra (20-node serendipity)",
            Shape::QuadraticWedge => "quadratic wedges (15-node)",
            Shape::QuadraticPyramid => "quadratic pyramids (13-node, vtkQuadraticPyramid's)",
        }
    }

    /// For quadratic shapes, the mid-edge nodes: the first one's local index, and the corners
    /// of each one's edge.
    pub fn mid_edges(self) -> Option<(usize, &'static [(usize, usize)])> {
        self.kind().mid_edges()
    }

    /// The cell kind of this shape (a voxel's is the hexahedron's).
    pub fn kind(self) -> CellKind {
        match self {
            Shape::Hexahedron => CellKind::Hexahedron,
            Shape::Wedge => CellKind::Wedge,
            Shape::Pyramid => CellKind::Pyramid,
            Shape::QuadraticTetra => CellKind::QuadraticTetra,
            Shape::QuadraticHexahedron => CellKind::QuadraticHexahedron,
            Shape::QuadraticWedge => CellKind::QuadraticWedge,
            Shape::QuadraticPyramid => CellKind::QuadraticPyramid,
        }
    }

    /// The shape whose functions a cell of `kind` carries (None for the tetra, linear by
    /// itself, and for kinds the split does not take).
    pub fn of_kind(kind: CellKind) -> Option<Shape> {
        match kind {
            CellKind::Hexahedron | CellKind::Voxel => Some(Shape::Hexahedron),
            CellKind::Wedge => Some(Shape::Wedge),
            CellKind::Pyramid => Some(Shape::Pyramid),
            CellKind::QuadraticTetra => Some(Shape::QuadraticTetra),
            CellKind::QuadraticHexahedron => Some(Shape::QuadraticHexahedron),
            CellKind::QuadraticWedge => Some(Shape::QuadraticWedge),
            CellKind::QuadraticPyramid => Some(Shape::QuadraticPyramid),
            _ => None,
        }
    }

    /// For the serendipity cells, whose functions change sign: an upper bound of the maximum
    /// over the cell of sum_k |N_k| (5 at the hexahedron's centre, exactly; 11/3 at the
    /// wedge's (1/3, 1/3, 1/2), rounded up; 7/2 at the pyramid's (1/2, 1/2, 1/4), exactly,
    /// though a pyramid, whose map is never affine, is always judged by
    /// [`Shape::lebesgue_extended`]; a unit test checks all on a 61-point grid per axis).
    /// None where the functions are nonnegative or a tighter bound is used.
    pub fn lebesgue(self) -> Option<f64> {
        match self {
            Shape::QuadraticHexahedron => Some(5.0),
            Shape::QuadraticWedge => Some(3.7),
            Shape::QuadraticPyramid => Some(3.5),
            _ => None,
        }
    }

    /// Whether the cell's function is a polynomial of degree at most 3 along any line where
    /// its map is affine (not the 20-node hexahedron: x^2 y z is among its terms; not the
    /// quadratic pyramid, whose corners carry a b c^2 and whose map is never affine).
    pub fn cubic_along_lines(self) -> bool {
        !matches!(self, Shape::QuadraticHexahedron | Shape::QuadraticPyramid)
    }

    /// An upper bound of the maximum of sum_k |N_k| over the reference cell widened by
    /// [`REFERENCE_SLACK`], where a cell whose sub-tets reach past it (not affine) extends
    /// its function: exact for the linear shapes (1.5^3, 3, 2.25 x 1.25 + 1/4), measured on
    /// a 47-point grid per axis and rounded up for the quadratic ones (a unit test checks
    /// all on a finer grid).
    pub fn lebesgue_extended(self) -> f64 {
        match self {
            Shape::Hexahedron => 3.375,
            Shape::Wedge => 3.0,
            Shape::Pyramid => 3.0625,
            Shape::QuadraticTetra => 11.5,
            Shape::QuadraticHexahedron => 14.9,
            Shape::QuadraticWedge => 13.4,
            Shape::QuadraticPyramid => 16.1,
        }
    }

    /// Whether r lies in the reference cell, widened by [`REFERENCE_SLACK`] (a sub-tet of a
    /// cell with non-planar faces reaches a little beyond the cell's own shape).
    pub fn holds(self, r: DVec3) -> bool {
        let (lo, hi) = (-REFERENCE_SLACK, 1.0 + REFERENCE_SLACK);
        let unit = |x: f64| (lo..=hi).contains(&x);
        match self {
            Shape::Hexahedron
            | Shape::Pyramid
            | Shape::QuadraticHexahedron
            | Shape::QuadraticPyramid => unit(r.x) && unit(r.y) && unit(r.z),
            Shape::Wedge | Shape::QuadraticWedge => {
                r.x >= lo && r.y >= lo && r.x + r.y <= hi && unit(r.z)
            }
            Shape::QuadraticTetra => r.min_element() >= lo && r.element_sum() <= hi,
        }
    }

    /// The reference coordinates of local node k.
    pub fn reference(self, k: usize) -> DVec3 {
        let hex = |k: usize| DVec3::from(HEXAHEDRON_CORNERS[k].map(|c| c as f64));
        const TRIANGLE: [[f64; 2]; 3] = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        const TETRA: [[f64; 3]; 4] = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        match self {
            Shape::Hexahedron => hex(k),
            Shape::Wedge => {
                let [r, s] = TRIANGLE[k % 3];
                DVec3::new(r, s, (k / 3) as f64)
            }
            Shape::Pyramid if k == 4 => DVec3::new(0.5, 0.5, 1.0),
            Shape::Pyramid => hex(k),
            Shape::QuadraticTetra if k < 4 => DVec3::from(TETRA[k]),
            Shape::QuadraticTetra => {
                let (i, j) = QUADRATIC_TETRA_EDGES[k - 4];
                0.5 * (DVec3::from(TETRA[i]) + DVec3::from(TETRA[j]))
            }
            Shape::QuadraticHexahedron if k < 8 => hex(k),
            Shape::QuadraticHexahedron => {
                let (i, j) = QUADRATIC_HEXAHEDRON_EDGES[k - 8];
                0.5 * (hex(i) + hex(j))
            }
            Shape::QuadraticWedge if k < 6 => Shape::Wedge.reference(k),
            Shape::QuadraticWedge => {
                let (i, j) = QUADRATIC_WEDGE_EDGES[k - 6];
                0.5 * (Shape::Wedge.reference(i) + Shape::Wedge.reference(j))
            }
            Shape::QuadraticPyramid if k < 5 => Shape::Pyramid.reference(k),
            Shape::QuadraticPyramid if k < 9 => {
                let (i, j) = QUADRATIC_PYRAMID_EDGES[k - 5];
                0.5 * (hex(i) + hex(j))
            }
            // Halfway up from a base corner in the collapsed cube (VTK's parametric
            // coordinates): the middle of the edge to the apex.
            Shape::QuadraticPyramid => hex(k - 9) + DVec3::new(0.0, 0.0, 0.5),
        }
    }

    /// The shape functions N_k(r) and their gradients dN_k/dr, k < `node_count`.
    pub fn functions(self, r: DVec3) -> ([f64; MAX_NODES], [DVec3; MAX_NODES]) {
        let mut n = [0.0; MAX_NODES];
        let mut g = [DVec3::ZERO; MAX_NODES];
        self.fill_functions(r, &mut n, &mut g);
        (n, g)
    }

    /// [`Shape::functions`] into `n` and `g` (their first `node_count` entries), so that a
    /// loop reuses its arrays.
    fn fill_functions(self, r: DVec3, n: &mut [f64; MAX_NODES], g: &mut [DVec3; MAX_NODES]) {
        let hex = |k: usize| DVec3::from(HEXAHEDRON_CORNERS[k].map(|c| c as f64));
        // A factor that is r_a at 1 and 1 - r_a at 0, with its derivative.
        let factor = |c: f64, x: f64| if c > 0.5 { (x, 1.0) } else { (1.0 - x, -1.0) };
        match self {
            Shape::Hexahedron => {
                // Per axis: the factors (1 - r_a, r_a) and their derivatives (-1, 1).
                let f = [[1.0 - r.x, r.x], [1.0 - r.y, r.y], [1.0 - r.z, r.z]];
                const D: [f64; 2] = [-1.0, 1.0];
                for (k, &[i, j, l]) in HEXAHEDRON_CORNERS.iter().enumerate() {
                    let (fx, fy, fz) = (f[0][i], f[1][j], f[2][l]);
                    n[k] = fx * fy * fz;
                    g[k] = DVec3::new(D[i] * fy * fz, fx * D[j] * fz, fx * fy * D[l]);
                }
            }
            Shape::Wedge => {
                let lambda = [1.0 - r.x - r.y, r.x, r.y];
                let grad = [(-1.0, -1.0), (1.0, 0.0), (0.0, 1.0)];
                for k in 0..6 {
                    let (l, (gr, gs)) = (lambda[k % 3], grad[k % 3]);
                    let (h, dh) = factor((k / 3) as f64, r.z);
                    n[k] = l * h;
                    g[k] = DVec3::new(gr * h, gs * h, l * dh);
                }
            }
            Shape::Pyramid => {
                for k in 0..4 {
                    let c = self.reference(k);
                    let (fx, dx) = factor(c.x, r.x);
                    let (fy, dy) = factor(c.y, r.y);
                    let (fz, dz) = (1.0 - r.z, -1.0);
                    n[k] = fx * fy * fz;
                    g[k] = DVec3::new(dx * fy * fz, fx * dy * fz, fx * fy * dz);
                }
                n[4] = r.z;
                g[4] = DVec3::Z;
            }
            Shape::QuadraticTetra => {
                let lambda = [1.0 - r.x - r.y - r.z, r.x, r.y, r.z];
                let grad = [DVec3::NEG_ONE, DVec3::X, DVec3::Y, DVec3::Z];
                for i in 0..4 {
                    n[i] = lambda[i] * (2.0 * lambda[i] - 1.0);
                    g[i] = (4.0 * lambda[i] - 1.0) * grad[i];
                }
                for (k, &(i, j)) in QUADRATIC_TETRA_EDGES.iter().enumerate() {
                    n[4 + k] = 4.0 * lambda[i] * lambda[j];
                    g[4 + k] = 4.0 * (lambda[j] * grad[i] + lambda[i] * grad[j]);
                }
            }
            Shape::QuadraticHexahedron => {
                // In xi = 2 r - 1; d/dr = 2 d/dxi.
                let xi = 2.0 * r - DVec3::ONE;
                for k in 0..20 {
                    let c = 2.0 * self.reference(k) - DVec3::ONE;
                    let f = DVec3::ONE + xi * c;
                    if k < 8 {
                        let sum = xi.dot(c) - 2.0;
                        let product = f.x * f.y * f.z;
                        n[k] = 0.125 * product * sum;
                        let d = DVec3::new(c.x * f.y * f.z, f.x * c.y * f.z, f.x * f.y * c.z);
                        g[k] = 0.25 * (d * sum + product * c);
                    } else {
                        // The axis along the edge has c = 0 there.
                        let q = DVec3::new(
                            if c.x == 0.0 { 1.0 - xi.x * xi.x } else { f.x },
                            if c.y == 0.0 { 1.0 - xi.y * xi.y } else { f.y },
                            if c.z == 0.0 { 1.0 - xi.z * xi.z } else { f.z },
                        );
                        let dq = DVec3::new(
                            if c.x == 0.0 { -2.0 * xi.x } else { c.x },
                            if c.y == 0.0 { -2.0 * xi.y } else { c.y },
                            if c.z == 0.0 { -2.0 * xi.z } else { c.z },
                        );
                        n[k] = 0.25 * q.x * q.y * q.z;
                        g[k] =
                            0.5 * DVec3::new(dq.x * q.y * q.z, q.x * dq.y * q.z, q.x * q.y * dq.z);
                    }
                }
            }
            Shape::QuadraticWedge => {
                let lambda = [1.0 - r.x - r.y, r.x, r.y];
                let grad = [(-1.0, -1.0), (1.0, 0.0), (0.0, 1.0)];
                let zeta = 2.0 * r.z - 1.0;
                // Corners: below (c = -1), then above (c = +1).
                for k in 0..6 {
                    let (l, (gr, gs)) = (lambda[k % 3], grad[k % 3]);
                    let c = if k < 3 { -1.0 } else { 1.0 };
                    let (h, bubble) = (1.0 + zeta * c, 1.0 - zeta * zeta);
                    n[k] = 0.5 * l * (2.0 * l - 1.0) * h - 0.5 * l * bubble;
                    let dl = 0.5 * (4.0 * l - 1.0) * h - 0.5 * bubble;
                    let dzeta = 0.5 * l * (2.0 * l - 1.0) * c + l * zeta;
                    g[k] = DVec3::new(dl * gr, dl * gs, 2.0 * dzeta);
                }
                for (k, &(a, b)) in QUADRATIC_WEDGE_EDGES.iter().enumerate() {
                    let node = 6 + k;
                    if k < 6 {
                        // An edge of a triangle: a, b on the same level.
                        let (a, b) = (a % 3, b % 3);
                        let c = if k < 3 { -1.0 } else { 1.0 };
                        let h = 1.0 + zeta * c;
                        let (la, lb) = (lambda[a], lambda[b]);
                        n[node] = 2.0 * la * lb * h;
                        let d = |i: usize| (grad[i].0, grad[i].1);
                        let (dar, das) = d(a);
                        let (dbr, dbs) = d(b);
                        g[node] = DVec3::new(
                            2.0 * h * (dar * lb + la * dbr),
                            2.0 * h * (das * lb + la * dbs),
                            2.0 * 2.0 * la * lb * c,
                        );
                    } else {
                        // A vertical edge at corner a.
                        let l = lambda[a];
                        let (gr, gs) = grad[a];
                        let bubble = 1.0 - zeta * zeta;
                        n[node] = l * bubble;
                        g[node] = DVec3::new(gr * bubble, gs * bubble, 2.0 * l * (-2.0 * zeta));
                    }
                }
            }
            Shape::QuadraticPyramid => {
                // In (a, b, c) = 2 r - 1; d/dr = 2 d/d(a, b, c).
                let [a, b, c] = (2.0 * r - DVec3::ONE).to_array();
                // A base corner's signs (a_k, b_k).
                let signs = |k: usize| {
                    let h = hex(k);
                    (2.0 * h.x - 1.0, 2.0 * h.y - 1.0)
                };
                for k in 0..4 {
                    let (sa, sb) = signs(k);
                    let (u, v) = (sa * a, sb * b);
                    let p = 4.0 - 3.0 * u - 3.0 * v + 2.0 * u * v + 2.0 * c - u * c - v * c
                        + 2.0 * u * v * c;
                    let (du, dv) = ((1.0 + v) * (1.0 - c), (1.0 + u) * (1.0 - c));
                    n[k] = -(1.0 + u) * du * p / 16.0;
                    let dn_du = -du * (p + (1.0 + u) * (-3.0 + 2.0 * v - c + 2.0 * v * c)) / 16.0;
                    let dn_dv = -dv * (p + (1.0 + v) * (-3.0 + 2.0 * u - c + 2.0 * u * c)) / 16.0;
                    let dn_dc =
                        -(1.0 + u) * (1.0 + v) * (-p + (1.0 - c) * (2.0 - u - v + 2.0 * u * v))
                            / 16.0;
                    g[k] = 2.0 * DVec3::new(sa * dn_du, sb * dn_dv, dn_dc);
                }
                n[4] = 0.5 * c * (1.0 + c);
                g[4] = DVec3::new(0.0, 0.0, 1.0 + 2.0 * c);
                for (k, &(i, j)) in QUADRATIC_PYRAMID_EDGES[..4].iter().enumerate() {
                    let node = 5 + k;
                    let (si, ti) = signs(i);
                    // Along a (the corners' b signs agree) or along b; `along` is the
                    // coordinate that varies on the edge, `across` the one that stays at the
                    // edge's sign `side`.
                    let along_a = ti == signs(j).1;
                    let (along, across, side) = if along_a { (a, b, ti) } else { (b, a, si) };
                    let w = side * across;
                    let bubble = 1.0 - along * along;
                    let tail = 2.0 - w * (1.0 + c);
                    n[node] = bubble * (1.0 + w) * (1.0 - c) * tail / 8.0;
                    let d_along = -2.0 * along * (1.0 + w) * (1.0 - c) * tail / 8.0;
                    let d_w = bubble * (1.0 - c) * (tail - (1.0 + w) * (1.0 + c)) / 8.0;
                    let d_c = bubble * (1.0 + w) * (-2.0 + 2.0 * w * c) / 8.0;
                    let (d_a, d_b) = if along_a {
                        (d_along, side * d_w)
                    } else {
                        (side * d_w, d_along)
                    };
                    g[node] = 2.0 * DVec3::new(d_a, d_b, d_c);
                }
                for k in 0..4 {
                    let (sa, sb) = signs(k);
                    let (u, v) = (1.0 + sa * a, 1.0 + sb * b);
                    let bubble = 1.0 - c * c;
                    n[9 + k] = 0.25 * u * v * bubble;
                    g[9 + k] = 2.0
                        * DVec3::new(
                            0.25 * sa * v * bubble,
                            0.25 * sb * u * bubble,
                            -0.5 * c * u * v,
                        );
                }
            }
        }
    }
}

/// One parent cell: its shape and its nodes in VTK order (a voxel's in hexahedron order).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParentCell {
    pub shape: Shape,
    pub nodes: [u32; MAX_NODES],
}

impl ParentCell {
    /// The parent cell of a cell of `kind` with nodes `v` (VTK order; a voxel's put in
    /// hexahedron order); None for a kind without a function of its own.
    pub fn of_cell(kind: CellKind, v: [u32; MAX_NODES]) -> Option<ParentCell> {
        let shape = Shape::of_kind(kind)?;
        let nodes = if kind == CellKind::Voxel {
            std::array::from_fn(|k| VOXEL_AS_HEXAHEDRON.get(k).map_or(0, |&i| v[i]))
        } else {
            v
        };
        Some(ParentCell { shape, nodes })
    }

    pub fn nodes(&self) -> &[u32] {
        &self.nodes[..self.shape.node_count()]
    }

    /// The same cell with its nodes renamed by `rename` (the slots past its node count
    /// stay 0).
    pub fn with_nodes_renamed(&self, rename: impl Fn(u32) -> u32) -> ParentCell {
        let mut nodes = [0; MAX_NODES];
        for (new, &old) in nodes.iter_mut().zip(self.nodes()) {
            *new = rename(old);
        }
        ParentCell {
            shape: self.shape,
            nodes,
        }
    }

    /// The reference coordinates r of p and the value there, sum_k N_k(r) u_k, by Newton's
    /// method from `guess`: steps r <- r - J(r)^-1 (x(r) - p) until |x(r) - p| is below
    /// 1e-10 of the cell's size |J|_F. Positions are taken relative to the cell's first node,
    /// so that rounding scales with the cell, not with its distance from the origin. An exact
    /// guess (an affine map) settles at once, to rounding. None where Newton does not settle
    /// (a folded or flat cell, a pyramid's apex), leaves the cell by more than
    /// [`REFERENCE_SLACK`] or meets a value that is not finite: the caller then keeps the
    /// tet's own linear value.
    pub fn evaluate(
        &self,
        positions: &[DVec3],
        values: &[f64],
        p: DVec3,
        guess: DVec3,
    ) -> Option<(DVec3, f64)> {
        let origin = positions[self.nodes[0] as usize];
        let target = p - origin;
        let mut r = guess;
        let mut n = [0.0; MAX_NODES];
        let mut g = [DVec3::ZERO; MAX_NODES];
        for _ in 0..=NEWTON_STEPS {
            self.shape.fill_functions(r, &mut n, &mut g);
            let mut x = DVec3::ZERO;
            let mut jacobian = DMat3::ZERO;
            for (k, &node) in self.nodes().iter().enumerate() {
                let q = positions[node as usize] - origin;
                x += n[k] * q;
                jacobian += DMat3::from_cols(q * g[k].x, q * g[k].y, q * g[k].z);
            }
            let residual = x - target;
            let size = jacobian.x_axis.length_squared()
                + jacobian.y_axis.length_squared()
                + jacobian.z_axis.length_squared();
            if residual.length_squared() <= 1e-20 * size {
                let value = self.blend(&n, values);
                return (self.shape.holds(r) && value.is_finite()).then_some((r, value));
            }
            let det = jacobian.determinant();
            if det == 0.0 || !det.is_finite() {
                return None;
            }
            r -= jacobian.inverse() * residual;
            if !r.is_finite() {
                return None;
            }
        }
        None
    }

    /// sum_k N_k u_k for shape function values N.
    fn blend(&self, n: &[f64; MAX_NODES], values: &[f64]) -> f64 {
        self.nodes()
            .iter()
            .zip(n)
            .map(|(&node, w)| w * values[node as usize])
            .sum()
    }

    /// Values whose range holds the cell's whole range: the node values where the shape
    /// functions are nonnegative (hexahedron, wedge, pyramid); for a quadratic tetra its
    /// Bernstein coefficients, u_i at the corners and 2 u_ij - (u_i + u_j) / 2 at the edges
    /// (u = sum of them times the quadratic Bernstein polynomials, which are nonnegative and
    /// sum to 1); for the serendipity cells, with m the middle and h the half-width of the
    /// node values, m -+ Lambda h, since u - m = sum N_k (u_k - m) and sum |N_k| <= Lambda
    /// ([`Shape::lebesgue`]). With `extended` (a cell that is not affine, whose function is
    /// extended a little past it), m -+ Lambda' h with the bound over the widened cell
    /// ([`Shape::lebesgue_extended`]).
    pub fn hull_values(&self, values: &[f64], extended: bool) -> ([f64; MAX_NODES], usize) {
        let count = self.shape.node_count();
        let mut out = [0.0; MAX_NODES];
        for (o, &n) in out.iter_mut().zip(self.nodes()) {
            *o = values[n as usize];
        }
        let lambda = match extended {
            true => Some(self.shape.lebesgue_extended()),
            false => self.shape.lebesgue(),
        };
        if let Some(lambda) = lambda {
            let (lo, hi) = out[..count]
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                    (lo.min(v), hi.max(v))
                });
            let (middle, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            out[0] = middle - lambda * half;
            out[1] = middle + lambda * half;
            return (out, 2);
        }
        if self.shape == Shape::QuadraticTetra {
            for (k, &(i, j)) in QUADRATIC_TETRA_EDGES.iter().enumerate() {
                out[4 + k] = 2.0 * out[4 + k] - 0.5 * (out[i] + out[j]);
            }
        }
        (out, count)
    }

    /// Whether x(r) is affine: every node where the affine map through four of them puts it
    /// (within 1e-9 of the cell's size, plus the rounding of its coordinates). A pyramid's
    /// map never is.
    pub fn is_affine(&self, positions: &[DVec3]) -> bool {
        let basis: [usize; 4] = match self.shape {
            Shape::Hexahedron | Shape::QuadraticHexahedron => [0, 1, 3, 4],
            Shape::Wedge | Shape::QuadraticTetra | Shape::QuadraticWedge => [0, 1, 2, 3],
            Shape::Pyramid | Shape::QuadraticPyramid => return false,
        };
        // Relative to the first basis node: rounding then scales with the cell.
        let at =
            |k: usize| positions[self.nodes[k] as usize] - positions[self.nodes[basis[0]] as usize];
        let r = |k: usize| self.shape.reference(k) - self.shape.reference(basis[0]);
        let x = DMat3::from_cols(at(basis[1]), at(basis[2]), at(basis[3]));
        let reference = DMat3::from_cols(r(basis[1]), r(basis[2]), r(basis[3]));
        let linear = x * reference.inverse();
        let size = (0..self.shape.node_count())
            .map(|k| at(k).length())
            .fold(0.0, f64::max);
        // Coordinates far from the origin carry their own rounding, whatever the cell's size.
        let rounding =
            4.0 * f64::EPSILON * positions[self.nodes[basis[0]] as usize].abs().max_element();
        (0..self.shape.node_count())
            .all(|k| (linear * r(k)).distance(at(k)) <= 1e-9 * size + rounding)
    }
}

/// No parent: the tet is a cell of the file.
pub const NO_PARENT: u32 = u32::MAX;

/// The parent cells of a mesh's tets.
#[derive(Debug, Clone, PartialEq)]
pub struct ParentCells {
    /// The cells that have tets.
    cells: Vec<ParentCell>,
    /// Per tet: the index of its parent cell, or [`NO_PARENT`].
    of_tet: Vec<u32>,
}

impl ParentCells {
    /// The parents `of_tet` names (an index into `cells` per tet, or [`NO_PARENT`]); cells
    /// without tets are left out. None when no tet has a parent.
    pub fn new(cells: &[ParentCell], mut of_tet: Vec<u32>) -> Option<ParentCells> {
        let mut index = vec![NO_PARENT; cells.len()];
        let mut kept = Vec::new();
        for c in of_tet.iter_mut().filter(|c| **c != NO_PARENT) {
            let slot = &mut index[*c as usize];
            if *slot == NO_PARENT {
                *slot = kept.len() as u32;
                kept.push(cells[*c as usize]);
            }
            *c = *slot;
        }
        (!kept.is_empty()).then_some(ParentCells {
            cells: kept,
            of_tet,
        })
    }

    pub fn cells(&self) -> &[ParentCell] {
        &self.cells
    }

    /// The parent cell of tet t, if it has one.
    #[inline]
    pub fn of_tet(&self, t: u32) -> Option<&ParentCell> {
        match self.of_tet[t as usize] {
            NO_PARENT => None,
            c => Some(&self.cells[c as usize]),
        }
    }

    /// The index of the parent cell of tet t, if it has one (tets of one cell share it).
    #[inline]
    pub fn index_of_tet(&self, t: u32) -> Option<u32> {
        match self.of_tet[t as usize] {
            NO_PARENT => None,
            c => Some(c),
        }
    }

    /// The same parents for the tets `kept` of the mesh (in that order).
    pub fn on_tets(&self, kept: &[u32]) -> Option<ParentCells> {
        ParentCells::new(
            &self.cells,
            kept.iter().map(|&t| self.of_tet[t as usize]).collect(),
        )
    }

    /// The value of the parent of tet t at p (a point of t), None if t has no parent or the
    /// parent's map cannot place p ([`ParentCell::evaluate`]).
    pub fn value(&self, mesh: &TetMesh, values: &[f64], t: u32, p: DVec3) -> Option<f64> {
        let cell = self.of_tet(t)?;
        let guess = self.guess(mesh, t, p);
        cell.evaluate(mesh.nodes(), values, p, guess)
            .map(|(_, value)| value)
    }

    /// Where p's barycentric weights in tet t put it among the reference coordinates of t's
    /// corners in t's parent (a node that is not the parent's own is a hexahedron's centre,
    /// at r = (1/2, 1/2, 1/2)): exact where the parent's map is affine.
    pub fn guess(&self, mesh: &TetMesh, t: u32, p: DVec3) -> DVec3 {
        let cell = self.of_tet(t).expect("a tet with a parent");
        let weights = mesh.barycentric(t, p).unwrap_or([0.25; 4]);
        mesh.tet(t)
            .iter()
            .zip(weights)
            .map(|(&node, w)| {
                let local = cell.nodes().iter().position(|&n| n == node);
                w * local.map_or(DVec3::splat(0.5), |k| cell.shape.reference(k))
            })
            .sum()
    }

    pub fn memory_bytes(&self) -> usize {
        self.cells.capacity() * std::mem::size_of::<ParentCell>()
            + self.of_tet.capacity() * std::mem::size_of::<u32>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SHAPES: [Shape; 7] = [
        Shape::Hexahedron,
        Shape::Wedge,
        Shape::Pyramid,
        Shape::QuadraticTetra,
        Shape::QuadraticHexahedron,
        Shape::QuadraticWedge,
        Shape::QuadraticPyramid,
    ];

    /// sum_k |N_k| over the widened reference cell stays within each shape's extended bound,
    /// on a grid finer than the one it was measured on, and reaches it.
    #[test]
    fn the_extended_lebesgue_bounds_hold() {
        let (lo, hi) = (-REFERENCE_SLACK, 1.0 + REFERENCE_SLACK);
        for shape in SHAPES {
            let bound = shape.lebesgue_extended();
            let worst = largest_lebesgue(shape, (lo, hi), |r| shape.holds(r));
            assert!(worst <= bound && worst > 0.99 * bound, "{shape:?}: {worst}");
        }
    }

    /// The largest sum_k |N_k| of `shape` on a 61-point grid per axis over [lo, hi]^3, at
    /// the points `inside` keeps.
    fn largest_lebesgue(shape: Shape, (lo, hi): (f64, f64), inside: impl Fn(DVec3) -> bool) -> f64 {
        let steps = 60;
        let mut worst: f64 = 0.0;
        for i in 0..=steps {
            for j in 0..=steps {
                for k in 0..=steps {
                    let r = DVec3::splat(lo)
                        + DVec3::new(i as f64, j as f64, k as f64) / steps as f64 * (hi - lo);
                    if inside(r) {
                        let (n, _) = shape.functions(r);
                        worst = worst.max(n[..shape.node_count()].iter().map(|x| x.abs()).sum());
                    }
                }
            }
        }
        worst
    }

    /// The reference coordinates are VTK's parametric coordinates, node for node
    /// (vtkQuadraticHexahedron's, vtkQuadraticWedge's and vtkQuadraticPyramid's tables, but
    /// for the pyramid's apex, which the collapsed cube puts anywhere on r_z = 1: VTK lists
    /// (0, 0, 1)): so, with the Kronecker property, the node orders are VTK's.
    #[test]
    fn quadratic_reference_nodes_are_vtks() {
        let hexahedron: [[f64; 3]; 20] = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
            [0.0, 1.0, 1.0],
            [0.5, 0.0, 0.0],
            [1.0, 0.5, 0.0],
            [0.5, 1.0, 0.0],
            [0.0, 0.5, 0.0],
            [0.5, 0.0, 1.0],
            [1.0, 0.5, 1.0],
            [0.5, 1.0, 1.0],
            [0.0, 0.5, 1.0],
            [0.0, 0.0, 0.5],
            [1.0, 0.0, 0.5],
            [1.0, 1.0, 0.5],
            [0.0, 1.0, 0.5],
        ];
        let wedge: [[f64; 3]; 15] = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [0.0, 1.0, 1.0],
            [0.5, 0.0, 0.0],
            [0.5, 0.5, 0.0],
            [0.0, 0.5, 0.0],
            [0.5, 0.0, 1.0],
            [0.5, 0.5, 1.0],
            [0.0, 0.5, 1.0],
            [0.0, 0.0, 0.5],
            [1.0, 0.0, 0.5],
            [0.0, 1.0, 0.5],
        ];
        let pyramid: [[f64; 3]; 13] = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.5, 0.5, 1.0],
            [0.5, 0.0, 0.0],
            [1.0, 0.5, 0.0],
            [0.5, 1.0, 0.0],
            [0.0, 0.5, 0.0],
            [0.0, 0.0, 0.5],
            [1.0, 0.0, 0.5],
            [1.0, 1.0, 0.5],
            [0.0, 1.0, 0.5],
        ];
        for (shape, table) in [
            (Shape::QuadraticHexahedron, &hexahedron[..]),
            (Shape::QuadraticWedge, &wedge[..]),
            (Shape::QuadraticPyramid, &pyramid[..]),
        ] {
            for (k, &p) in table.iter().enumerate() {
                assert_eq!(shape.reference(k), DVec3::from(p), "{shape:?} {k}");
            }
        }
    }

    /// The 13-node pyramid's functions are vtkQuadraticPyramid's: its weights at three
    /// parametric points, printed by VTK 9.7.2's Python InterpolationFunctions.
    #[test]
    fn quadratic_pyramid_functions_are_vtks() {
        let samples: [([f64; 3], [f64; 13]); 3] = [
            (
                [0.3, 0.2, 0.1],
                [
                    -0.074592, -0.201312, -0.126792, -0.172872, -0.08, 0.568512, 0.179712,
                    0.160272, 0.387072, 0.2016, 0.0864, 0.0216, 0.0504,
                ],
            ),
            (
                [0.8, 0.35, 0.6],
                [
                    -0.128128, -0.203008, -0.168448, -0.107968, 0.12, 0.136448, 0.186368, 0.105728,
                    0.099008, 0.1248, 0.4992, 0.2688, 0.0672,
                ],
            ),
            (
                [0.1, 0.7, 0.3],
                [
                    -0.167832, -0.070392, -0.094472, -0.102312, -0.12, 0.084672, 0.072912,
                    0.155232, 0.402192, 0.2268, 0.0252, 0.0588, 0.5292,
                ],
            ),
        ];
        for (r, expected) in samples {
            let (n, _) = Shape::QuadraticPyramid.functions(DVec3::from(r));
            for k in 0..13 {
                assert!((n[k] - expected[k]).abs() < 1e-14, "{r:?} N{k} = {}", n[k]);
            }
        }
        let apex = Shape::QuadraticPyramid
            .functions(DVec3::new(0.0, 0.0, 1.0))
            .0;
        assert_eq!(apex[4], 1.0);
    }

    /// On its base the 13-node pyramid is the 20-node hexahedron's bottom face (the 8-node
    /// serendipity quad); on its side face (0, 1, 4) the 6-node quadratic triangle, in the
    /// face's barycentric coordinates: so it meets those cells and 10-node tets without a
    /// jump. (The other side faces are this one turned.)
    #[test]
    fn quadratic_pyramid_faces_are_the_serendipity_quad_and_the_quadratic_triangle() {
        let pyramid = Shape::QuadraticPyramid;
        for (x, y) in [(0.3, 0.8), (0.55, 0.1), (0.9, 0.45)] {
            let on_base = pyramid.functions(DVec3::new(x, y, 0.0)).0;
            let hexahedron = Shape::QuadraticHexahedron
                .functions(DVec3::new(x, y, 0.0))
                .0;
            for (p, h) in [
                (0, 0),
                (1, 1),
                (2, 2),
                (3, 3),
                (5, 8),
                (6, 9),
                (7, 10),
                (8, 11),
            ] {
                assert!(
                    (on_base[p] - hexahedron[h]).abs() < 1e-14,
                    "N{p} at ({x}, {y})"
                );
            }
            assert!(on_base[4].abs() + on_base[9..].iter().map(|w| w.abs()).sum::<f64>() < 1e-14);
            // The side face r_y = 0: lambda = ((1 - t)(1 - r), (1 - t) r, t) at nodes 0, 1, 4.
            let (r, t) = (x, 0.8 * y);
            let side = pyramid.functions(DVec3::new(r, 0.0, t)).0;
            let lambda = [(1.0 - t) * (1.0 - r), (1.0 - t) * r, t];
            let mut triangle = [0.0; 13];
            for (node, l) in [0, 1, 4].into_iter().zip(lambda) {
                triangle[node] = l * (2.0 * l - 1.0);
            }
            for (node, (i, j)) in [(5, (0, 1)), (9, (0, 2)), (10, (1, 2))] {
                triangle[node] = 4.0 * lambda[i] * lambda[j];
            }
            for k in 0..13 {
                assert!(
                    (side[k] - triangle[k]).abs() < 1e-14,
                    "N{k} at ({r}, 0, {t})"
                );
            }
        }
    }

    /// Past a cell's face the function is extended, and the extended hull holds it (the
    /// cell's own does not).
    #[test]
    fn the_extended_hull_holds_values_just_outside_a_cell() {
        let shape = Shape::QuadraticWedge;
        let positions: Vec<DVec3> = (0..15).map(|k| shape.reference(k)).collect();
        let cell = ParentCell {
            shape,
            nodes: std::array::from_fn(|k| if k < 15 { k as u32 } else { 0 }),
        };
        let outside = DVec3::new(0.5, -0.125, 0.5);
        let (n, _) = shape.functions(outside);
        // Node values +-1 following the signs of the functions there: the largest value.
        let values: Vec<f64> = n[..15].iter().map(|w| w.signum()).collect();
        assert!(n[..15].iter().map(|w| w.abs()).sum::<f64>() > shape.lebesgue().unwrap());
        let p: DVec3 = (0..15).map(|k| n[k] * positions[k]).sum();
        let (_, value) = cell.evaluate(&positions, &values, p, outside).unwrap();
        let top = |extended| {
            let (hull, count) = cell.hull_values(&values, extended);
            hull[..count].iter().copied().fold(f64::MIN, f64::max)
        };
        assert!(value > top(false), "{value}");
        assert!(value <= top(true), "{value}");
    }

    /// sum_k |N_k| stays within each serendipity shape's stated bound on a grid finer than
    /// the one it was measured on (and reaches it: the bound is not loose).
    #[test]
    fn the_lebesgue_bounds_hold() {
        for shape in [
            Shape::QuadraticHexahedron,
            Shape::QuadraticWedge,
            Shape::QuadraticPyramid,
        ] {
            let bound = shape.lebesgue().unwrap();
            let worst = largest_lebesgue(shape, (0.0, 1.0), |r| {
                shape != Shape::QuadraticWedge || r.x + r.y <= 1.0
            });
            assert!(worst <= bound && worst > 0.95 * bound, "{shape:?}: {worst}");
        }
    }

    /// N_k(r_j) = delta_kj, sum_k N_k = 1 and sum_k grad N_k = 0 everywhere, and each
    /// gradient matches central differences.
    #[test]
    fn shape_functions_interpolate_their_nodes_sum_to_one_and_have_their_gradients() {
        for shape in SHAPES {
            let count = shape.node_count();
            for j in 0..count {
                let (n, _) = shape.functions(shape.reference(j));
                for (k, &nk) in n.iter().enumerate().take(count) {
                    let expected = if k == j { 1.0 } else { 0.0 };
                    assert!((nk - expected).abs() < 1e-14, "{shape:?} N{k}(r{j}) = {nk}");
                }
            }
            let r = DVec3::new(0.21, 0.17, 0.33);
            let (n, g) = shape.functions(r);
            assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-14, "{shape:?}");
            assert!(g.iter().sum::<DVec3>().length() < 1e-13, "{shape:?}");
            let h = 1e-6;
            for (k, gradient) in g.iter().enumerate().take(count) {
                let numeric = DVec3::from([DVec3::X, DVec3::Y, DVec3::Z].map(|e| {
                    (shape.functions(r + h * e).0[k] - shape.functions(r - h * e).0[k]) / (2.0 * h)
                }));
                assert!((numeric - *gradient).length() < 1e-8, "{shape:?} grad N{k}");
            }
        }
    }

    /// A twisted hexahedron (not affine): Newton finds the reference point of any x(r).
    #[test]
    fn the_inverse_map_of_a_distorted_hexahedron_recovers_the_reference_point() {
        let mut positions: Vec<DVec3> = (0..8).map(|k| Shape::Hexahedron.reference(k)).collect();
        positions[6] += DVec3::new(0.3, 0.4, 0.2);
        positions[1] += DVec3::new(0.1, -0.1, 0.05);
        let cell = ParentCell {
            shape: Shape::Hexahedron,
            nodes: std::array::from_fn(|k| if k < 8 { k as u32 } else { 0 }),
        };
        assert!(!cell.is_affine(&positions));
        // Node values of the function r + 2 s t (in the hexahedron's span).
        let n_values: Vec<f64> = (0..8)
            .map(|k| {
                let c = Shape::Hexahedron.reference(k);
                c.x + 2.0 * c.y * c.z
            })
            .collect();
        for r in [
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::new(0.9, 0.95, 0.99),
            DVec3::ZERO,
            DVec3::ONE,
        ] {
            let (n, _) = Shape::Hexahedron.functions(r);
            let x: DVec3 = (0..8).map(|k| n[k] * positions[k]).sum();
            let (found, value) = cell
                .evaluate(&positions, &n_values, x, DVec3::splat(0.5))
                .expect("inside the cell");
            assert!((value - (r.x + 2.0 * r.y * r.z)).abs() < 1e-9, "{value}");
            assert!((found - r).length() < 1e-9, "{r} -> {found}");
        }
    }

    #[test]
    fn affine_maps_are_told_from_distorted_ones() {
        let skew = DMat3::from_cols(
            DVec3::new(2.0, 0.1, 0.0),
            DVec3::new(0.3, 1.0, 0.2),
            DVec3::new(0.0, -0.4, 0.7),
        );
        // Far from the origin, down to millimetre cells: rounding scales with the cell.
        let origin = DVec3::new(1e6, -2e6, 3e5);
        for (shape, scale) in [
            Shape::Hexahedron,
            Shape::Wedge,
            Shape::QuadraticTetra,
            Shape::QuadraticHexahedron,
            Shape::QuadraticWedge,
        ]
        .into_iter()
        .flat_map(|shape| [(shape, 1.0), (shape, 1e-3)])
        {
            let mut positions: Vec<DVec3> = (0..shape.node_count())
                .map(|k| origin + scale * (skew * shape.reference(k)))
                .collect();
            let cell = ParentCell {
                shape,
                nodes: std::array::from_fn(|k| (k % shape.node_count()) as u32),
            };
            assert!(cell.is_affine(&positions), "{shape:?} {scale}");
            // An affine map places any point from the exact guess at once.
            let r = DVec3::new(0.2, 0.1, 0.3);
            let p = origin + scale * (skew * r);
            let values: Vec<f64> = (0..shape.node_count()).map(|k| k as f64).collect();
            let (found, _) = cell.evaluate(&positions, &values, p, r).unwrap();
            // (Millimetres at 1e6 keep only about 7 digits within the cell.)
            assert!(
                (found - r).length() < 1e-9 / scale,
                "{shape:?} {scale}: {found}"
            );
            let last = positions.len() - 1;
            positions[last] += DVec3::splat(1e-3 * scale);
            assert!(!cell.is_affine(&positions), "{shape:?} {scale} moved");
        }
    }

    /// The Bernstein coefficients of a quadratic tetra bound its values; its node values do
    /// not (the quadratic overshoots them along an edge).
    #[test]
    fn the_hull_of_a_quadratic_tetra_holds_its_overshoot() {
        let shape = Shape::QuadraticTetra;
        let cell = ParentCell {
            shape,
            nodes: std::array::from_fn(|k| k as u32),
        };
        // 0 at the corners except 1 at corner 1, 1 at the mid-edge node of (0, 1):
        // u = 3 s - 2 s^2 along that edge, 1.125 at s = 3/4.
        let mut values = [0.0; 10];
        values[1] = 1.0;
        values[4] = 1.0;
        let peak = cell.blend(&shape.functions(DVec3::new(0.75, 0.0, 0.0)).0, &values);
        assert!((peak - 1.125).abs() < 1e-14, "{peak}");
        let (hull, count) = cell.hull_values(&values, false);
        let max = hull[..count].iter().copied().fold(f64::MIN, f64::max);
        assert!(max >= peak, "{max}");
        assert!(values.iter().copied().fold(f64::MIN, f64::max) < peak);
    }
}

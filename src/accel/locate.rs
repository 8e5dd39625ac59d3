//! Point location: jump and walk, with a BVH behind it.
//!
//! - Jump: a uniform grid over the mesh's bounds, about one cell per four tets, holds in each
//!   cell a tet whose centroid lies in it.
//! - Walk: from that tet towards p, through a face that p lies strictly beyond (exact
//!   orientation of p against the face), trying the faces from a rotating start; it stops
//!   at a non-degenerate tet containing p. A walk that reaches the boundary (p outside, or
//!   a non-convex mesh in between), an empty grid cell or [`MAX_WALK`] steps hands p to the
//!   BVH (obvhs BVH2, PLOC, over the tets' padded boxes), whose answer is exact too. Either
//!   way the tet returned contains p; which of several tets sharing a face is returned may
//!   differ between the two.
//!
//! p is in tet (v0, v1, v2, v3) when replacing any one vertex by p keeps the orientation
//! non-negative: orient3d(.., p, ..) >= 0 for all four (exact predicates). The test is
//! inclusive, so a point on a face, edge or vertex inside the mesh is always found (in one
//! of the tets that share it). Degenerate tets are left out: they hold no volume.

use std::time::Duration;

use glam::DVec3;
use obvhs::BvhBuildParams;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::builder::build_bvh2;

use super::frame::Frame;
use crate::geometry::orient3d;
use crate::mesh::TetMesh;

/// Exact inclusive containment of p in tet t.
pub fn tet_contains(mesh: &TetMesh, t: u32, p: DVec3) -> bool {
    let [a, b, c, d] = mesh.tet_points(t);
    orient3d(p, b, c, d) >= 0.0
        && orient3d(a, p, c, d) >= 0.0
        && orient3d(a, b, p, d) >= 0.0
        && orient3d(a, b, c, p) >= 0.0
}

/// Steps a walk may take before the BVH answers instead.
pub const MAX_WALK: usize = 48;

/// A grid of seed tets (jump) and a BVH over the non-degenerate tets of a mesh.
pub struct TetLocator {
    bvh: Bvh2,
    /// Tet of each BVH primitive.
    tets: Vec<u32>,
    frame: Frame,
    seeds: SeedGrid,
}

/// A uniform grid over the mesh's bounds with, per cell, a tet whose centroid lies in it
/// (`u32::MAX` for none).
struct SeedGrid {
    min: DVec3,
    /// Cells per unit length along each axis.
    scale: DVec3,
    dims: [usize; 3],
    tets: Vec<u32>,
}

impl SeedGrid {
    fn build(mesh: &TetMesh) -> SeedGrid {
        let bounds = mesh.bounds();
        let extent = bounds.diagonal().max(DVec3::splat(f64::MIN_POSITIVE));
        // About one cell per four tets, the cells as cubic as the box allows.
        let cells = (mesh.tet_count() / 4).clamp(1, 1 << 24) as f64;
        let h = (extent.x * extent.y * extent.z / cells)
            .cbrt()
            .max(f64::MIN_POSITIVE);
        let dims = [0, 1, 2].map(|k| ((extent[k] / h).ceil() as usize).clamp(1, 1 << 10));
        let scale = DVec3::new(
            dims[0] as f64 / extent.x,
            dims[1] as f64 / extent.y,
            dims[2] as f64 / extent.z,
        );
        let mut grid = SeedGrid {
            min: bounds.min,
            scale,
            dims,
            tets: vec![u32::MAX; dims[0] * dims[1] * dims[2]],
        };
        let degenerate = mesh.degenerate_tets();
        for t in 0..mesh.tet_count() as u32 {
            if degenerate.binary_search(&t).is_ok() {
                continue;
            }
            let centroid = 0.25 * mesh.tet_points(t).iter().sum::<DVec3>();
            if let Some(cell) = grid.cell(centroid)
                && grid.tets[cell] == u32::MAX
            {
                grid.tets[cell] = t;
            }
        }
        grid
    }

    /// The cell holding p, if p is in the bounds.
    fn cell(&self, p: DVec3) -> Option<usize> {
        let q = (p - self.min) * self.scale;
        let mut index = 0;
        for k in (0..3).rev() {
            // Also refuses NaN.
            if !(q[k] >= 0.0 && q[k] <= self.dims[k] as f64) {
                return None;
            }
            index = index * self.dims[k] + (q[k] as usize).min(self.dims[k] - 1);
        }
        Some(index)
    }

    fn seed(&self, p: DVec3) -> Option<u32> {
        self.cell(p)
            .map(|c| self.tets[c])
            .filter(|&t| t != u32::MAX)
    }

    fn memory_bytes(&self) -> usize {
        self.tets.capacity() * 4
    }
}

impl TetLocator {
    pub fn build(mesh: &TetMesh) -> TetLocator {
        let frame = Frame::new(mesh.bounds());
        let degenerate = mesh.degenerate_tets();
        let tets: Vec<u32> = (0..mesh.tet_count() as u32)
            .filter(|t| degenerate.binary_search(t).is_err())
            .collect();
        let aabbs: Vec<_> = tets
            .iter()
            .map(|&t| frame.aabb(&mesh.tet_points(t)))
            .collect();
        let mut build_time = Duration::ZERO;
        let bvh = build_bvh2(&aabbs, BvhBuildParams::fast_build(), &mut build_time);
        let seeds = SeedGrid::build(mesh);
        TetLocator {
            bvh,
            tets,
            frame,
            seeds,
        }
    }

    /// The walk from the seed tet of p's cell to a non-degenerate tet containing p, or None
    /// (no seed, the boundary reached, or too many steps).
    fn walk_to(&self, mesh: &TetMesh, p: DVec3) -> Option<u32> {
        let mut t = self.seeds.seed(p)?;
        let degenerate = mesh.degenerate_tets();
        for step in 0..MAX_WALK {
            let v = mesh.tet_points(t);
            let mut beyond = None;
            for k in 0..4 {
                let f = (k + step) & 3;
                let mut w = v;
                w[f] = p;
                if orient3d(w[0], w[1], w[2], w[3]) < 0.0 {
                    beyond = Some(f as u8);
                    break;
                }
            }
            match beyond {
                None if degenerate.binary_search(&t).is_err() => return Some(t),
                // A flat tet "contains" points off its plane: step through it.
                None => {
                    let f = (step & 3) as u8;
                    t = mesh
                        .neighbour(crate::mesh::FaceRef { tet: t, face: f })?
                        .tet;
                }
                Some(face) => t = mesh.neighbour(crate::mesh::FaceRef { tet: t, face })?.tet,
            }
        }
        None
    }

    /// Calls `visit` with every tet whose box contains p until it returns false.
    fn candidates(&self, p: DVec3, mut visit: impl FnMut(u32) -> bool) {
        if self.tets.is_empty() {
            return;
        }
        self.bvh.point_traverse(self.frame.local(p), |bvh, node| {
            let node = &bvh.nodes[node as usize];
            (node.first_index..node.first_index + node.prim_count).all(|i| {
                let prim = bvh.primitive_indices[i as usize];
                visit(self.tets[prim as usize])
            })
        });
    }

    /// A tet that contains p, or None outside the mesh.
    pub fn locate(&self, mesh: &TetMesh, p: DVec3) -> Option<u32> {
        if let Some(t) = self.walk_to(mesh, p) {
            return Some(t);
        }
        let mut found = None;
        self.candidates(p, |t| {
            if tet_contains(mesh, t, p) {
                found = Some(t);
                false
            } else {
                true
            }
        });
        found
    }

    /// Every tet that contains p (several when p is on a shared face, edge or vertex).
    pub fn locate_all(&self, mesh: &TetMesh, p: DVec3, out: &mut Vec<u32>) {
        out.clear();
        self.candidates(p, |t| {
            if tet_contains(mesh, t, p) {
                out.push(t);
            }
            true
        });
    }

    pub fn memory_bytes(&self) -> usize {
        self.bvh.nodes.capacity() * std::mem::size_of::<obvhs::bvh2::node::Bvh2Node>()
            + self.bvh.primitive_indices.capacity() * 4
            + self.tets.capacity() * 4
            + self.seeds.memory_bytes()
    }
}

//! Point location: a BVH (obvhs BVH2, PLOC) over the tets' padded boxes, and an exact
//! containment test in f64 for the tets of the leaves the point falls in.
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

/// A BVH over the non-degenerate tets of a mesh.
pub struct TetLocator {
    bvh: Bvh2,
    /// Tet of each BVH primitive.
    tets: Vec<u32>,
    frame: Frame,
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
        TetLocator { bvh, tets, frame }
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
    }
}

//! Where a ray enters the mesh from outside: a BVH over the boundary faces (the outer
//! surface and the walls of holes), and the exact crossing test of [`super::line`], which is
//! the same test the walk uses inside, so entering and walking agree on every face.

use std::time::Duration;

use glam::DVec3;
use obvhs::BvhBuildParams;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::builder::build_bvh2;
use obvhs::ray::{Ray as BvhRay, RayHit};

use super::frame::Frame;
use super::line::{Line, Side, crossing};
use crate::geometry::Bounds;
use crate::mesh::{FaceRef, TetMesh};

/// The boundary BVH's build: leaves of at most 2 faces, and a traversal step counted as one
/// face test where obvhs's `fast_build` counts three (two leaves are merged when
/// A_parent (n - c) <= A_left n_left + A_right n_right, c that cost): a face's exact test
/// (up to three Plücker sides) costs more than the fast build assumes, so fewer leaves are
/// merged and a ray tests fewer faces for a few more boxes.
const BOUNDARY_BVH: BvhBuildParams = BvhBuildParams {
    max_prims_per_leaf: 2,
    collapse_traversal_cost: 1.0,
    ..BvhBuildParams::fast_build()
};

/// A boundary face through which a line enters the mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Entry {
    pub face: FaceRef,
    /// The line's sides of the face's edges a -> b, b -> c, c -> a (its nodes as listed):
    /// all -1 against its outward normal (the usual case), all +1 for a face of a degenerate
    /// tet crossed the other way (its orientation is arbitrary).
    pub sides: [Side; 3],
    pub t: f64,
}

pub struct BoundaryIndex {
    bvh: Bvh2,
    /// The faces in the BVH's leaf order (primitive k of a leaf is face k), so a leaf's
    /// faces, with their nodes, lie together in memory.
    faces: Vec<BoundaryFace>,
    frame: Frame,
    bounds: Bounds,
}

/// A boundary face as the entry test reads it: its nodes at hand, not behind its tet's
/// record.
#[derive(Debug, Clone, Copy)]
struct BoundaryFace {
    face: FaceRef,
    nodes: [u32; 3],
    /// A face of a degenerate tet: entered in either direction.
    either_way: bool,
}

impl BoundaryIndex {
    pub fn build(mesh: &TetMesh) -> BoundaryIndex {
        let frame = Frame::new(mesh.bounds());
        let boundary = mesh.boundary_faces();
        let aabbs: Vec<_> = boundary
            .iter()
            .map(|&f| frame.aabb(&mesh.face_nodes(f).map(|n| mesh.nodes()[n as usize])))
            .collect();
        let mut build_time = Duration::ZERO;
        let bvh = build_bvh2(&aabbs, BOUNDARY_BVH, &mut build_time);
        let degenerate = mesh.degenerate_tets();
        let faces = bvh
            .primitive_indices
            .iter()
            .map(|&i| {
                let face = boundary[i as usize];
                BoundaryFace {
                    face,
                    nodes: mesh.face_nodes(face),
                    either_way: degenerate.binary_search(&face.tet).is_ok(),
                }
            })
            .collect();
        let bounds = mesh.bounds();
        let margin = 1e-6 * bounds.diagonal().max_element().max(0.0);
        let bounds = Bounds {
            min: bounds.min - DVec3::splat(margin),
            max: bounds.max + DVec3::splat(margin),
        };
        BoundaryIndex {
            bvh,
            faces,
            frame,
            bounds,
        }
    }

    /// The exact crossing of `line` with the face in leaf slot k, if the line enters there.
    /// The sides are found one at a time: a crossing needs all three of one sign, and an
    /// entry (but through a degenerate tet's face) a negative one, so most faces a ray's
    /// boxes hold are refused after the first or second.
    #[inline]
    fn entry(&self, mesh: &TetMesh, line: &Line, k: usize) -> Option<Entry> {
        let face = &self.faces[k];
        let [a, b, c] = face.nodes.map(|n| line.point(n, mesh.nodes()[n as usize]));
        let first = line.side_of(&a, &b);
        if first.sign == 0 || (first.sign > 0 && !face.either_way) {
            return None; // no crossing, or leaving through this face, not entering
        }
        let second = line.side_of(&b, &c);
        if second.sign != first.sign {
            return None;
        }
        let sides = [first, second, line.side_of(&c, &a)];
        let (_, weights) = crossing(sides)?;
        Some(Entry {
            face: face.face,
            sides,
            t: line.param_of(weights, [&a, &b, &c]),
        })
    }

    /// The first boundary face with t in [t_floor - tolerance, t_max] where `line` enters
    /// the mesh (of several at the same t, the lowest [`FaceRef`]), skipping the faces in
    /// `exclude` (just entered: the loop guard of faces that coincide). The small tolerance
    /// lets a ray re-enter through a face that coincides with the one it left by (duplicated
    /// nodes) although rounding puts it a few ulps behind.
    pub(crate) fn first_entry(
        &self,
        mesh: &TetMesh,
        line: &Line,
        t_floor: f64,
        t_max: f64,
        exclude: &[Option<FaceRef>],
    ) -> Option<Entry> {
        if self.faces.is_empty() {
            return None;
        }
        let (box_in, box_out) = self.bounds.clip_ray(line.origin, line.direction)?;
        let (t_start, t_end) = (t_floor.max(box_in), t_max.min(box_out));
        if t_start > t_end {
            return None;
        }
        let tolerance = 1e-12 * (t_floor.abs() + (box_out - box_in).abs());
        let speed = line.speed();
        let start = line.origin + t_start * line.direction;
        let ray = BvhRay::new(
            self.frame.local(start),
            (line.direction / speed).as_vec3().into(),
            0.0,
            (((t_end - t_start) * speed) * (1.0 + 1e-6)) as f32 + 1e-30,
        );
        let mut best: Option<Entry> = None;
        let mut hit = RayHit::none();
        self.bvh.ray_traverse(ray, &mut hit, |_, prim| {
            let Some(entry) = self.entry(mesh, line, prim) else {
                return f32::INFINITY;
            };
            let in_range = entry.t >= t_floor - tolerance && entry.t <= t_max;
            // The nearest; of entries at one t (coinciding faces, a flat tet's two sides),
            // the lowest face, so the answer does not depend on the tree's visiting order.
            let better =
                best.is_none_or(|b| entry.t < b.t || (entry.t == b.t && entry.face < b.face));
            if !in_range || !better || exclude.contains(&Some(entry.face)) {
                return f32::INFINITY;
            }
            best = Some(entry);
            // Cull boxes beyond this hit, with a margin for f32 rounding.
            ((entry.t - t_start).max(0.0) * speed * (1.0 + 1e-6)) as f32 + self.frame.pad()
        });
        best
    }

    pub fn memory_bytes(&self) -> usize {
        self.bvh.nodes.capacity() * std::mem::size_of::<obvhs::bvh2::node::Bvh2Node>()
            + self.bvh.primitive_indices.capacity() * 4
            + self.faces.capacity() * std::mem::size_of::<BoundaryFace>()
    }
}

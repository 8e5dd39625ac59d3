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
use super::line::{Line, crossing};
use crate::geometry::Bounds;
use crate::mesh::{FaceRef, TetMesh};

/// A boundary face through which a line enters the mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Entry {
    pub face: FaceRef,
    /// +1 when the line crosses the face against its outward normal (the usual case); -1
    /// for a face of a degenerate tet crossed the other way (its orientation is arbitrary).
    pub parity: i8,
    pub t: f64,
    /// Barycentric weights of the crossing point on the face's three nodes.
    pub weights: [f64; 3],
}

pub struct BoundaryIndex {
    bvh: Bvh2,
    faces: Vec<FaceRef>,
    /// Faces of degenerate tets: entered in either direction.
    either_way: Vec<bool>,
    frame: Frame,
    bounds: Bounds,
}

impl BoundaryIndex {
    pub fn build(mesh: &TetMesh) -> BoundaryIndex {
        let frame = Frame::new(mesh.bounds());
        let faces = mesh.boundary_faces().to_vec();
        let degenerate = mesh.degenerate_tets();
        let either_way = faces
            .iter()
            .map(|f| degenerate.binary_search(&f.tet).is_ok())
            .collect();
        let aabbs: Vec<_> = faces
            .iter()
            .map(|&f| frame.aabb(&mesh.face_nodes(f).map(|n| mesh.nodes()[n as usize])))
            .collect();
        let mut build_time = Duration::ZERO;
        let bvh = build_bvh2(&aabbs, BvhBuildParams::fast_build(), &mut build_time);
        let bounds = mesh.bounds();
        let margin = 1e-6 * bounds.diagonal().max_element().max(0.0);
        let bounds = Bounds {
            min: bounds.min - DVec3::splat(margin),
            max: bounds.max + DVec3::splat(margin),
        };
        BoundaryIndex {
            bvh,
            faces,
            either_way,
            frame,
            bounds,
        }
    }

    /// The exact crossing of `line` with boundary face i, if the line enters there.
    fn entry(&self, mesh: &TetMesh, line: &Line, i: usize) -> Option<Entry> {
        let face = self.faces[i];
        let ids = mesh.face_nodes(face);
        let p = ids.map(|n| mesh.nodes()[n as usize]);
        let (sign, weights) = crossing([
            line.side(ids[0], p[0], ids[1], p[1]),
            line.side(ids[1], p[1], ids[2], p[2]),
            line.side(ids[2], p[2], ids[0], p[0]),
        ])?;
        if sign > 0 && !self.either_way[i] {
            return None; // leaving through this face, not entering
        }
        Some(Entry {
            face,
            parity: -sign,
            t: line.param_of(weights, p),
            weights,
        })
    }

    /// The first boundary face with t in [t_floor - tolerance, t_max] where `line` enters
    /// the mesh, skipping the faces in `exclude` (just entered: the loop guard of faces that
    /// coincide). The small tolerance lets a ray re-enter through a face that coincides with
    /// the one it left by (duplicated nodes) although rounding puts it a few ulps behind.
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
        let speed = line.direction.length();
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
            let i = self.bvh.primitive_indices[prim] as usize;
            let Some(entry) = self.entry(mesh, line, i) else {
                return f32::INFINITY;
            };
            let in_range = entry.t >= t_floor - tolerance && entry.t <= t_max;
            let better = best.is_none_or(|b| entry.t < b.t);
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
            + self.faces.capacity() * std::mem::size_of::<FaceRef>()
            + self.either_way.capacity()
    }
}

//! The f32 frame of the BVHs. obvhs works in f32; meshes far from the origin (1e6 m with
//! millimetre cells) would lose their cells in f32 rounding, so every BVH is built in
//! coordinates relative to the mesh centre, and boxes are padded by more than the rounding
//! of those coordinates. The exact f64 tests decide; the f32 boxes only have to never miss.

use glam::{DVec3, Vec3A};
use obvhs::aabb::Aabb;

use crate::geometry::Bounds;

#[derive(Debug, Clone, Copy)]
pub(crate) struct Frame {
    center: DVec3,
    /// Padding added to every box, in local units.
    pad: f32,
}

impl Frame {
    pub fn new(bounds: Bounds) -> Frame {
        let center = if bounds.is_empty() {
            DVec3::ZERO
        } else {
            bounds.center()
        };
        let extent = if bounds.is_empty() {
            0.0
        } else {
            bounds.diagonal().max_element()
        };
        // f32 rounding of local coordinates is below 6e-8 * extent; pad well beyond it.
        let pad = (1e-6 * extent) as f32 + f32::MIN_POSITIVE;
        Frame { center, pad }
    }

    pub fn pad(&self) -> f32 {
        self.pad
    }

    #[inline]
    pub fn local(&self, p: DVec3) -> Vec3A {
        (p - self.center).as_vec3().into()
    }

    /// The padded f32 box of a set of f64 points.
    pub fn aabb(&self, points: &[DVec3]) -> Aabb {
        let mut min = Vec3A::splat(f32::INFINITY);
        let mut max = Vec3A::splat(f32::NEG_INFINITY);
        for &p in points {
            let q = self.local(p);
            min = min.min(q);
            max = max.max(q);
        }
        Aabb::new(min - self.pad, max + self.pad)
    }
}

//! The medium the passes trace through: coefficients, and the [`Medium`] interface (walk a
//! ray into segments along which the field value is linear; bounds; a fingerprint), so that
//! the tet field and, later, a voxel grid share one tracer.

use std::ops::ControlFlow;

use crate::accel::{MeshIndex, Ray, Segment, TetWalker};
use crate::field::{NodalField, Transfer};
use crate::geometry::Bounds;
use crate::hash::Fnv1a;
use crate::mesh::TetMesh;

/// Coefficients at relative density 1 (1/m): sigma_s = sigma rho, sigma_a = kappa rho.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Coefficients {
    pub sigma: f64,
    pub kappa: f64,
}

impl Coefficients {
    pub fn sigma_t(&self) -> f64 {
        self.sigma + self.kappa
    }

    /// sigma / (sigma + kappa), 0 for an empty medium.
    pub fn albedo(&self) -> f64 {
        if self.sigma_t() > 0.0 {
            self.sigma / self.sigma_t()
        } else {
            0.0
        }
    }
}

/// A participating medium whose value is linear along each walked segment.
pub trait Medium: Sync {
    fn bounds(&self) -> Bounds;

    fn transfer(&self) -> &Transfer;

    /// Visits, in order, the segments of `ray` within [t_min, t_max] until `visit` breaks.
    /// `hint`: a cell known to contain the point at t_min, if any.
    fn walk(
        &self,
        ray: Ray,
        t_min: f64,
        t_max: f64,
        hint: Option<u32>,
        visit: &mut dyn FnMut(&Segment) -> ControlFlow<()>,
    );

    /// Identifies geometry, values and transfer (saved illumination must match it).
    fn fingerprint(&self) -> u64;
}

/// The tets a ray must walk: those whose density is not zero everywhere, as a mesh of
/// their own (same nodes). Rays cross the empty space between them in one jump, through the
/// boundary BVH, as they cross the holes of a mesh: exact, since rho = 0 there adds nothing.
/// A tet is empty when all its values lie below the window (or at lo of a proper window), or
/// above it when the transfer cuts there; the value is linear inside, so rho is 0 throughout.
/// None when no tet is empty (walk the mesh itself).
pub fn occupied_submesh(
    mesh: &TetMesh,
    field: &NodalField,
    transfer: &Transfer,
) -> Option<TetMesh> {
    let (lo, hi) = transfer.window();
    let cut = transfer.above() == crate::field::Outside::Cut;
    let empty = |tet: &[u32; 4]| {
        let values = tet.map(|n| field.value(n));
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        max < lo || (lo < hi && max <= lo) || (cut && min > hi)
    };
    let occupied: Vec<[u32; 4]> = mesh.tets().iter().filter(|t| !empty(t)).copied().collect();
    if occupied.len() == mesh.tet_count() {
        return None;
    }
    Some(TetMesh::new(mesh.nodes().to_vec(), occupied).expect("a subset of a valid mesh is valid"))
}

/// The tetrahedral field as a medium.
pub struct TetMedium<'a> {
    walker: TetWalker<'a>,
    transfer: Transfer,
    fingerprint: u64,
}

impl<'a> TetMedium<'a> {
    pub fn new(
        mesh: &'a TetMesh,
        field: &'a NodalField,
        index: &'a MeshIndex,
        transfer: Transfer,
    ) -> TetMedium<'a> {
        let mut hash = Fnv1a::default();
        for p in mesh.nodes() {
            hash.f64(p.x).f64(p.y).f64(p.z);
        }
        for tet in mesh.tets() {
            for &n in tet {
                hash.u64(u64::from(n));
            }
        }
        for &v in field.values() {
            hash.f64(v);
        }
        let (lo, hi) = transfer.window();
        hash.f64(lo)
            .f64(hi)
            .bytes(format!("{:?}{:?}", transfer.scale(), transfer.above()).as_bytes());
        TetMedium {
            walker: TetWalker::new(mesh, field.values(), index),
            transfer,
            fingerprint: hash.finish(),
        }
    }
}

impl TetMedium<'_> {
    /// The mesh this medium walks.
    pub fn mesh(&self) -> &TetMesh {
        self.walker.mesh
    }
}

impl Medium for TetMedium<'_> {
    fn bounds(&self) -> Bounds {
        self.walker.mesh.bounds()
    }

    fn transfer(&self) -> &Transfer {
        &self.transfer
    }

    fn walk(
        &self,
        ray: Ray,
        t_min: f64,
        t_max: f64,
        hint: Option<u32>,
        visit: &mut dyn FnMut(&Segment) -> ControlFlow<()>,
    ) {
        for segment in self.walker.walk_from(hint, ray, t_min, t_max) {
            if visit(&segment).is_break() {
                return;
            }
        }
    }

    fn fingerprint(&self) -> u64 {
        self.fingerprint
    }
}

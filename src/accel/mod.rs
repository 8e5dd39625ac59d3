//! Acceleration structures: point location (a BVH over tets), the boundary
//! BVH where rays enter, the exact cell-to-cell ray walk, and the walk through regular grids.

mod boundary;
pub(crate) mod frame;
pub mod grid_walk;
mod line;
pub mod locate;
pub mod walk;

use std::time::{Duration, Instant};

pub use boundary::BoundaryIndex;
pub use locate::TetLocator;
pub use walk::{Ray, Segment, SegmentCorners, TetWalker, Walk};

use crate::mesh::TetMesh;

/// The index of a mesh: both BVHs, and how long they took to build.
pub struct MeshIndex {
    pub locator: TetLocator,
    pub boundary: BoundaryIndex,
    pub build_time: Duration,
}

impl MeshIndex {
    /// Both BVHs and the seed grid, built now.
    pub fn build(mesh: &TetMesh) -> MeshIndex {
        MeshIndex::build_with(mesh, TetLocator::build)
    }

    /// The boundary BVH and the seed grid now, the tet BVH when a point location first needs
    /// it ([`TetLocator::build_deferred`]): a render whose walks all start outside the bounds
    /// of the nodes that tets use, or in known tets, never builds it. `build_time` is then
    /// that of the rest (the tet BVH's: [`TetLocator::bvh_build_time`]).
    pub fn build_deferred(mesh: &TetMesh) -> MeshIndex {
        MeshIndex::build_with(mesh, TetLocator::build_deferred)
    }

    fn build_with(mesh: &TetMesh, locator: fn(&TetMesh) -> TetLocator) -> MeshIndex {
        let start = Instant::now();
        let locator = locator(mesh);
        let boundary = BoundaryIndex::build(mesh);
        MeshIndex {
            locator,
            boundary,
            build_time: start.elapsed(),
        }
    }

    /// A tet containing p, or None outside the mesh.
    pub fn locate(&self, mesh: &TetMesh, p: glam::DVec3) -> Option<u32> {
        self.locator.locate(mesh, p)
    }

    /// A tet containing p, the walk starting at `near` ([`TetLocator::locate_near`]).
    pub fn locate_near(&self, mesh: &TetMesh, p: glam::DVec3, near: Option<u32>) -> Option<u32> {
        self.locator.locate_near(mesh, p, near)
    }

    /// A tet containing each point, as `locate` finds it ([`TetLocator::locate_many`]).
    pub fn locate_many(&self, mesh: &TetMesh, points: &[glam::DVec3]) -> Vec<Option<u32>> {
        self.locator.locate_many(mesh, points)
    }

    pub fn memory_bytes(&self) -> usize {
        self.locator.memory_bytes() + self.boundary.memory_bytes()
    }
}

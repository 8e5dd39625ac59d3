//! Point location: jump and walk, with a BVH behind it.
//!
//! - Jump: a uniform grid over the mesh's bounds, about one cell per two tets, holds in each
//!   cell the tet whose centroid lies in it nearest its centre (a cell without a centroid:
//!   the seed of the nearest cell of its row that has one).
//! - Walk: from that tet towards p, through a face that p lies strictly beyond (exact
//!   orientation of p against the face), trying the faces from a rotating start; it stops
//!   at a non-degenerate tet containing p. A walk that reaches the boundary (p outside, or
//!   a non-convex mesh in between), an empty grid cell or [`MAX_WALK`] steps hands p to the
//!   BVH (obvhs BVH2, PLOC, over the tets' padded boxes), whose answer is exact too. Either
//!   way the tet returned contains p; which of several tets sharing a face is returned may
//!   differ between the two. The BVH may be built on the first query that needs it
//!   ([`TetLocator::build_deferred`]): a point outside the bounds of the nodes that tets use
//!   is refused without it, so renders whose walks all start outside those bounds or in a
//!   known tet never build it.
//! - A caller whose queries come close together (a grid's voxels along a row) may start the
//!   walk at the previous answer instead ([`TetLocator::locate_near`]).
//!
//! p is in tet (v0, v1, v2, v3) when replacing any one vertex by p keeps the orientation
//! non-negative: orient3d(.., p, ..) >= 0 for all four (exact predicates). The test is
//! inclusive, so a point on a face, edge or vertex inside the mesh is always found (in one
//! of the tets that share it). Degenerate tets are left out: they hold no volume.

use std::sync::OnceLock;
use std::time::{Duration, Instant};

use glam::DVec3;
use obvhs::BvhBuildParams;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::builder::build_bvh2;

use super::frame::Frame;
use crate::cache::prefetch;
use crate::geometry::{Bounds, orient3d, orient3d_semi_static, orient3d_static_bound};
use crate::mesh::{FaceRef, TetMesh};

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

/// Queries [`TetLocator::locate_many`] walks at once.
const LANES: usize = 8;

/// How many queries ahead of the one it starts [`TetLocator::locate_many`] asks memory for
/// a query's seed: the seed grid is larger than the caches, and its entry must arrive
/// before the walk can ask for the seed tet's record.
const SEED_LOOKAHEAD: usize = 2 * LANES;

/// What one step of a walk towards p found in tet t.
enum WalkStep {
    /// t is non-degenerate and contains p.
    Found,
    /// p lies beyond a face of t (or t is flat): the tet across it, the face of that tet p
    /// is known to lie strictly inside of (None after a flat tet), and the face of t.
    Next(u32, Option<u8>, u8),
    /// That face is on the boundary.
    Stopped,
}

/// The corners (i, j, k) of each face's orientation against a point: replacing corner f of
/// a tet (v0, v1, v2, v3) by p gives the orientation
///   orient3d(.., p, ..) = orient3d(p, v_i, v_j, v_k) = det[v_i - p; v_j - p; v_k - p]
/// (p moved to the front by transpositions, each one's sign taken back by swapping two of
/// the others), so the four orientations of one step share the differences v - p.
const FACE_CORNERS: [[usize; 3]; 4] = [[1, 2, 3], [2, 0, 3], [0, 1, 3], [1, 0, 2]];

/// A point to locate, with the semi-static bound of its orientations against nodes in a
/// box: every v - p of a node v in it is at most m componentwise (m the largest
/// |corner - p|), so [`orient3d_static_bound`] of m and (m, m, m) (a permanent of at most
/// 6 m^3) bounds the first stage's error bound of each of them.
#[derive(Debug, Clone, Copy)]
struct Query {
    p: DVec3,
    static_bound: f64,
}

impl Query {
    fn new(p: DVec3, nodes: &Bounds) -> Query {
        let m = (nodes.min - p)
            .abs()
            .max((nodes.max - p).abs())
            .max_element();
        Query {
            p,
            static_bound: orient3d_static_bound(m, DVec3::splat(m)),
        }
    }
}

/// Whether p lies strictly beyond face f of the tet with corners v, d = v - p: the
/// orientation with p in place of corner f is negative, by the exact sign (the semi-static
/// filter, then the filtered stage on d, the adaptive predicate where neither decides).
#[inline(always)]
fn beyond_face(v: &[DVec3; 4], d: &[DVec3; 4], q: &Query, f: usize) -> bool {
    let [i, j, k] = FACE_CORNERS[f];
    orient3d_semi_static(d[i], d[j], d[k], q.static_bound)
        .unwrap_or_else(|| orient3d(q.p, v[i], v[j], v[k]))
        < 0.0
}

/// Step `step` of a visibility walk towards p, in tet t: through the first face (from a
/// start that rotates with the step) that p lies strictly beyond ([`beyond_face`]).
/// `entry`, the face the walk came in through, is not tested again: p lay strictly beyond
/// it from the other side, so (the predicate being exact) strictly inside from this one.
#[inline]
fn walk_step(mesh: &TetMesh, t: u32, q: &Query, step: usize, entry: Option<u8>) -> WalkStep {
    let v = mesh.tet_points(t);
    let d = v.map(|corner| corner - q.p);
    let beyond = (0..4)
        .map(|k| (k + step) & 3)
        .filter(|&f| entry != Some(f as u8))
        .find(|&f| beyond_face(&v, &d, q, f));
    let (face, crossed) = match beyond {
        None if mesh.degenerate_tets().binary_search(&t).is_err() => return WalkStep::Found,
        // A flat tet "contains" points off its plane: step through it.
        None => (step & 3, false),
        Some(face) => (face, true),
    };
    match mesh.neighbour(FaceRef {
        tet: t,
        face: face as u8,
    }) {
        Some(next) => WalkStep::Next(next.tet, crossed.then_some(next.face), face as u8),
        None => WalkStep::Stopped,
    }
}

/// One walk of [`TetLocator::locate_many`]: the index of its point and the point, the tet it
/// is in and the face it came in through, its step there, and whether that tet's nodes were
/// asked of memory yet.
#[derive(Clone, Copy)]
struct Lane {
    index: usize,
    query: Query,
    tet: u32,
    entry: Option<u8>,
    step: usize,
    nodes_asked: bool,
}

/// A grid of seed tets (jump) and a BVH over the non-degenerate tets of a mesh.
pub struct TetLocator {
    /// Built at once or by the first query that needs it, from the mesh the queries give.
    bvh: OnceLock<TetBvh>,
    frame: Frame,
    /// The bounds of the nodes that tets use (a sub-mesh keeps all the nodes of its mesh):
    /// no tet holds a point outside them.
    bounds: Bounds,
    seeds: SeedGrid,
    /// The mesh's tets and nodes, to check that queries pass the mesh it was built for.
    counts: (usize, usize),
}

/// The BVH over a mesh's non-degenerate tets (obvhs BVH2, PLOC, over their padded boxes).
struct TetBvh {
    bvh: Bvh2,
    /// Tet of each BVH primitive.
    tets: Vec<u32>,
    build_time: Duration,
}

impl TetBvh {
    /// Single-threaded (obvhs without its `parallel` feature, no rayon here): a rayon worker
    /// may build it inside `OnceLock::get_or_init`, where a nested parallel job could steal
    /// work that waits on the same lock.
    fn build(mesh: &TetMesh, frame: &Frame) -> TetBvh {
        let start = Instant::now();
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
        TetBvh {
            bvh,
            tets,
            build_time: start.elapsed(),
        }
    }
}

/// A uniform grid over the mesh's bounds with, per cell, the tet whose centroid lies in it
/// nearest its centre (the first in tet order of equally near ones); a cell that holds no
/// centroid takes the seed of the nearest cell along its row that does (`u32::MAX` where
/// none in the row does). A query's walk starts at its cell's seed.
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
        // About one cell per two tets, the cells as cubic as the box allows.
        let cells = (mesh.tet_count() / 2).clamp(1, 1 << 24) as f64;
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
        // Squared distance of each cell's seed's centroid from the cell's centre, in cells.
        let mut nearest = vec![f64::INFINITY; grid.tets.len()];
        for t in 0..mesh.tet_count() as u32 {
            if degenerate.binary_search(&t).is_ok() {
                continue;
            }
            let centroid = 0.25 * mesh.tet_points(t).iter().sum::<DVec3>();
            if let Some(cell) = grid.cell(centroid) {
                let q = (centroid - grid.min) * grid.scale;
                let off_centre = (q - q.floor() - DVec3::splat(0.5)).length_squared();
                if off_centre < nearest[cell] {
                    nearest[cell] = off_centre;
                    grid.tets[cell] = t;
                }
            }
        }
        grid.fill_rows();
        grid
    }

    /// Gives each cell without a seed the seed of the nearest cell of its row (along x)
    /// that has one, the lower one of two equally near.
    fn fill_rows(&mut self) {
        let nx = self.dims[0];
        // Distance (in cells) to the nearest seeded cell below each cell of a row, and its
        // seed.
        let mut below = vec![(usize::MAX, u32::MAX); nx];
        for row in self.tets.chunks_exact_mut(nx) {
            below.fill((usize::MAX, u32::MAX));
            let mut last = None;
            for x in 0..nx {
                if row[x] != u32::MAX {
                    last = Some((x, row[x]));
                }
                if let Some((at, seed)) = last {
                    below[x] = (x - at, seed);
                }
            }
            let mut next = None;
            for x in (0..nx).rev() {
                if row[x] != u32::MAX {
                    next = Some((x, row[x]));
                    continue;
                }
                let above = next.map_or((usize::MAX, u32::MAX), |(at, seed)| (at - x, seed));
                row[x] = if below[x].0 <= above.0 {
                    below[x].1
                } else {
                    above.1
                };
            }
        }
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

    /// Asks the memory system for the seed of p's cell.
    #[inline(always)]
    fn prefetch_seed(&self, p: DVec3) {
        if let Some(cell) = self.cell(p) {
            prefetch(&self.tets[cell]);
        }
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
    /// The seed grid and the BVH, both built now.
    pub fn build(mesh: &TetMesh) -> TetLocator {
        let locator = TetLocator::build_deferred(mesh);
        locator.tet_bvh(mesh);
        locator
    }

    /// The seed grid now, the BVH on the first query that needs it (a point inside the
    /// mesh's bounds that no walk placed). Every query must then pass this same mesh.
    pub fn build_deferred(mesh: &TetMesh) -> TetLocator {
        TetLocator {
            bvh: OnceLock::new(),
            frame: Frame::new(mesh.bounds()),
            bounds: Bounds::from_points(mesh.tets().flatten().map(|n| &mesh.nodes()[n as usize])),
            seeds: SeedGrid::build(mesh),
            counts: (mesh.tet_count(), mesh.nodes().len()),
        }
    }

    /// Whether the BVH has been built (a deferred one may never be).
    pub fn bvh_built(&self) -> bool {
        self.bvh.get().is_some()
    }

    /// How long the BVH took to build, if it has been.
    pub fn bvh_build_time(&self) -> Option<Duration> {
        self.bvh.get().map(|b| b.build_time)
    }

    fn tet_bvh(&self, mesh: &TetMesh) -> &TetBvh {
        debug_assert_eq!(
            (mesh.tet_count(), mesh.nodes().len()),
            self.counts,
            "a query on another mesh than the locator's"
        );
        self.bvh.get_or_init(|| TetBvh::build(mesh, &self.frame))
    }

    /// The walk from tet `start` to a non-degenerate tet containing p, or None (the
    /// boundary reached, or too many steps).
    fn walk_from(&self, mesh: &TetMesh, start: u32, query: &Query) -> Option<u32> {
        let (mut t, mut entry) = (start, None);
        for step in 0..MAX_WALK {
            match walk_step(mesh, t, query, step, entry) {
                WalkStep::Found => return Some(t),
                WalkStep::Next(next, face, through) => {
                    // The next tet's new node is asked for before its record arrives.
                    mesh.prefetch_across(FaceRef {
                        tet: t,
                        face: through,
                    });
                    (t, entry) = (next, face);
                }
                WalkStep::Stopped => return None,
            }
        }
        None
    }

    /// Calls `visit` with every tet whose box contains p until it returns false; none for a
    /// p outside the nodes' bounds (no tet can hold it), without the BVH.
    fn candidates(&self, mesh: &TetMesh, p: DVec3, mut visit: impl FnMut(u32) -> bool) {
        if !self.bounds.contains(p) {
            return;
        }
        let TetBvh { bvh, tets, .. } = self.tet_bvh(mesh);
        if tets.is_empty() {
            return;
        }
        bvh.point_traverse(self.frame.local(p), |bvh, node| {
            let node = &bvh.nodes[node as usize];
            (node.first_index..node.first_index + node.prim_count).all(|i| {
                let prim = bvh.primitive_indices[i as usize];
                visit(tets[prim as usize])
            })
        });
    }

    /// A tet that contains p, or None outside the mesh.
    pub fn locate(&self, mesh: &TetMesh, p: DVec3) -> Option<u32> {
        self.locate_near(mesh, p, None)
    }

    /// [`TetLocator::locate`], the walk starting at tet `near` (a tet of this mesh) where one
    /// is given (the tet
    /// of a point close to p: the previous voxel of a row, the previous point along a
    /// curve), else at the seed of p's grid cell; a walk from `near` that fails starts again
    /// from the seed. Queries closer to each other than the seed grid's cells (a grid's
    /// voxels along a row) then take a step or two each, in tets the cache holds; scattered
    /// ones do better from the seed.
    pub fn locate_near(&self, mesh: &TetMesh, p: DVec3, near: Option<u32>) -> Option<u32> {
        let query = Query::new(p, &self.bounds);
        let walked = near
            .and_then(|t| self.walk_from(mesh, t, &query))
            .or_else(|| self.walk_from(mesh, self.seeds.seed(p)?, &query));
        walked.or_else(|| self.locate_in_bvh(mesh, p))
    }

    /// A tet containing each of `points`, the same that [`TetLocator::locate`] finds (the
    /// same walks from the same seeds), with [`LANES`] walks interleaved: each step of one
    /// asks memory for the next tet's record and for the one node it does not share with
    /// the tet before (a walk's seed: its record, then its nodes), and lets the others work
    /// meanwhile, so the cache misses of scattered queries overlap instead of adding up. Each
    /// query's seed-grid entry is asked for [`SEED_LOOKAHEAD`] queries before its walk starts.
    pub fn locate_many(&self, mesh: &TetMesh, points: &[DVec3]) -> Vec<Option<u32>> {
        let mut found = vec![None; points.len()];
        let mut lanes: [Option<Lane>; LANES] = [None; LANES];
        for &p in points.iter().take(SEED_LOOKAHEAD) {
            self.seeds.prefetch_seed(p);
        }
        let mut next = 0;
        loop {
            let mut busy = false;
            for lane in &mut lanes {
                let mut refilled = false;
                while lane.is_none() && next < points.len() {
                    let (index, p) = (next, points[next]);
                    next += 1;
                    if let Some(&ahead) = points.get(index + SEED_LOOKAHEAD) {
                        self.seeds.prefetch_seed(ahead);
                    }
                    match self.seeds.seed(p) {
                        Some(tet) => {
                            mesh.prefetch_tet(tet);
                            *lane = Some(Lane {
                                index,
                                query: Query::new(p, &self.bounds),
                                tet,
                                entry: None,
                                step: 0,
                                nodes_asked: false,
                            });
                            refilled = true;
                        }
                        None => found[index] = self.locate_in_bvh(mesh, p),
                    }
                }
                let Some(walk) = lane else { continue };
                busy = true;
                // The record just asked for is not here yet: let the other walks go first.
                if refilled {
                    continue;
                }
                if !walk.nodes_asked {
                    mesh.prefetch_nodes(walk.tet);
                    walk.nodes_asked = true;
                    continue;
                }
                match walk_step(mesh, walk.tet, &walk.query, walk.step, walk.entry) {
                    WalkStep::Found => {
                        found[walk.index] = Some(walk.tet);
                        *lane = None;
                    }
                    WalkStep::Next(tet, entry, through) if walk.step + 1 < MAX_WALK => {
                        // The next tet's nodes are the crossed face's, just read, and the
                        // node across it, which this tet's record names: both its record
                        // and that node are asked for now, so its step can come next round.
                        mesh.prefetch_tet(tet);
                        mesh.prefetch_across(FaceRef {
                            tet: walk.tet,
                            face: through,
                        });
                        walk.tet = tet;
                        walk.entry = entry;
                        walk.step += 1;
                        walk.nodes_asked = true;
                    }
                    _ => {
                        found[walk.index] = self.locate_in_bvh(mesh, walk.query.p);
                        *lane = None;
                    }
                }
            }
            if !busy {
                return found;
            }
        }
    }

    /// A tet containing p found by the BVH (exact, inclusive), None outside the mesh.
    fn locate_in_bvh(&self, mesh: &TetMesh, p: DVec3) -> Option<u32> {
        let mut found = None;
        self.candidates(mesh, p, |t| {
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
        self.candidates(mesh, p, |t| {
            if tet_contains(mesh, t, p) {
                out.push(t);
            }
            true
        });
    }

    /// Bytes of the seed grid and of the BVH if built.
    pub fn memory_bytes(&self) -> usize {
        let bvh = self.bvh.get().map_or(0, |TetBvh { bvh, tets, .. }| {
            bvh.nodes.capacity() * std::mem::size_of::<obvhs::bvh2::node::Bvh2Node>()
                + bvh.primitive_indices.capacity() * 4
                + tets.capacity() * 4
        });
        bvh + self.seeds.memory_bytes()
    }
}

#[cfg(test)]
mod tests {
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    use super::*;
    use crate::geometry::orient3d_filtered;
    use crate::geometry::test_points::{first_stage_bound, of_case};

    /// Each face's orientation from the shared differences has the sign of the orientation
    /// with p put in the face's corner, for the four faces of 20,000 tets: p in general
    /// position, rounded onto a face's plane or an edge's line (the filters cannot decide),
    /// at a corner (exact zeros), with 1e6 offsets in half of the cases; the semi-static
    /// bound of p against the tet's box is never below the first stage's.
    #[test]
    fn a_face_s_orientation_from_shared_differences_is_the_exact_one() {
        let mut rng = StdRng::seed_from_u64(5);
        let (mut zeros, mut negatives, mut filter_failed, mut static_decided) = (0, 0, 0, 0);
        for case in 0..20_000 {
            let mut random = || of_case(&mut rng, case);
            let v = [random(), random(), random(), random()];
            let p = match case % 5 {
                0 | 1 => random(),
                2 => v[0] + (v[1] - v[0]) * 0.3 + (v[2] - v[0]) * 0.45,
                3 => v[1] + (v[3] - v[1]) * 0.5,
                _ => v[case % 4],
            };
            let d = v.map(|q| q - p);
            let query = Query::new(p, &Bounds::from_points(&v));
            for f in 0..4 {
                let mut w = v;
                w[f] = p;
                let exact = orient3d(w[0], w[1], w[2], w[3]);
                zeros += usize::from(exact == 0.0);
                negatives += usize::from(exact < 0.0);
                let [i, j, k] = FACE_CORNERS[f];
                filter_failed += usize::from(orient3d_filtered(d[i], d[j], d[k]).is_none());
                assert_eq!(
                    beyond_face(&v, &d, &query, f),
                    exact < 0.0,
                    "{v:?} {p} face {f}"
                );
                assert!(
                    first_stage_bound(d[i], d[j], d[k]) <= query.static_bound,
                    "{v:?} {p} face {f}: the semi-static bound is below the first stage's"
                );
                static_decided += usize::from(exact.abs() > query.static_bound);
            }
        }
        assert!(zeros > 10_000, "only {zeros} exact zeros");
        assert!(negatives > 10_000, "only {negatives} negative orientations");
        assert!(
            filter_failed > zeros + 1_000,
            "only {filter_failed} cases reached the adaptive stage ({zeros} exact zeros)"
        );
        // The general cases (two in five) are mostly decided by the semi-static filter.
        assert!(
            static_decided > 25_000,
            "only {static_decided} decided semi-statically"
        );
    }

    /// On a jittered lattice of 6^3 cubes of 6 tets each, with cubes left out at the start
    /// and inside of rows, every cell's seed is the tet whose centroid lies in it nearest
    /// its centre (the first of equally near ones), and every cell without a centroid has
    /// the seed of the nearest such cell of its row (the lower one of two equally near), by
    /// brute force.
    #[test]
    fn each_cell_seeds_the_tet_nearest_its_centre_and_empty_cells_borrow_along_the_row() {
        let mut rng = StdRng::seed_from_u64(3);
        let n = 6;
        let id = |x: usize, y: usize, z: usize| (x + (n + 1) * (y + (n + 1) * z)) as u32;
        let mut nodes = Vec::new();
        for z in 0..=n {
            for y in 0..=n {
                for x in 0..=n {
                    let jitter = DVec3::new(rng.random(), rng.random(), rng.random()) - 0.5;
                    nodes.push(DVec3::new(x as f64, y as f64, z as f64) + 0.2 * jitter);
                }
            }
        }
        let mut tets = Vec::new();
        for (x, y, z) in
            (0..n).flat_map(|z| (0..n).flat_map(move |y| (0..n).map(move |x| (x, y, z))))
        {
            // Cubes left out, so that cells hold no centroid: at the start of rows (only
            // cells above them have a seed) and inside them.
            if (x < 2 && y < 3) || (x == 4 && z > 2) {
                continue;
            }
            let corner = |dx, dy, dz| id(x + dx, y + dy, z + dz);
            let steps = [(1, 0, 0), (0, 1, 0), (0, 0, 1)];
            for (a, b) in [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)] {
                let (sa, sb) = (steps[a], steps[b]);
                let ab = (sa.0 + sb.0, sa.1 + sb.1, sa.2 + sb.2);
                tets.push([
                    corner(0, 0, 0),
                    corner(sa.0, sa.1, sa.2),
                    corner(ab.0, ab.1, ab.2),
                    corner(1, 1, 1),
                ]);
            }
        }
        let mesh = TetMesh::new(nodes, tets).unwrap();
        let grid = SeedGrid::build(&mesh);
        let cells = grid.tets.len();
        let mut best: Vec<Option<(f64, u32)>> = vec![None; cells];
        for t in 0..mesh.tet_count() as u32 {
            let centroid = 0.25 * mesh.tet_points(t).iter().sum::<DVec3>();
            let cell = grid.cell(centroid).unwrap();
            let q = (centroid - grid.min) * grid.scale;
            let off = (q - q.floor() - DVec3::splat(0.5)).length_squared();
            if best[cell].is_none_or(|(d, _)| off < d) {
                best[cell] = Some((off, t));
            }
        }
        let nx = grid.dims[0];
        let (mut borrowed, mut own) = (0, 0);
        for cell in 0..cells {
            let expected = match best[cell] {
                Some((_, t)) => {
                    own += 1;
                    t
                }
                None => {
                    borrowed += 1;
                    let (row, x) = (cell / nx * nx, cell % nx);
                    (0..nx)
                        .filter_map(|k| best[row + k].map(|(_, t)| (x.abs_diff(k), k, t)))
                        .min()
                        .map_or(u32::MAX, |(_, _, t)| t)
                }
            };
            assert_eq!(grid.tets[cell], expected, "cell {cell}");
        }
        assert!(
            own > 200 && borrowed > 20,
            "{own} seeded, {borrowed} borrowed"
        );
    }
}

//! The tetrahedral mesh: nodes, positively oriented tets, face neighbours and the boundary.
//!
//! Conventions (fixed here, used everywhere):
//! - a tet `[v0, v1, v2, v3]` is positive when `orient3d(v0, v1, v2, v3) > 0`, i.e.
//!   `(v1 - v0) . ((v2 - v0) x (v3 - v0)) > 0`; inverted input tets are fixed on load by
//!   swapping `v2` and `v3`, and counted;
//! - face `f` of a tet is the face opposite vertex `f`; [`FACE_VERTICES`] lists its vertices
//!   counter-clockwise seen from outside, so their normal by the right-hand rule points out;
//! - degenerate tets (exactly zero volume by the exact predicate, including repeated nodes)
//!   stay in the topology so that faces around them are still shared (the walk passes through
//!   them with zero length), are counted, and are excluded from point location.

mod adjacency;
pub mod cell;
mod quality;
pub mod renumber;
pub mod split;

pub use quality::QualityStats;

use glam::DVec3;

use crate::cache::prefetch;
use crate::error::{Error, Result};
use crate::geometry::{Bounds, orient3d};
use crate::huge_pages;

/// Local vertex indices of face `f` (opposite vertex `f`), counter-clockwise seen from
/// outside a positive tet.
pub const FACE_VERTICES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// The largest number of tets a mesh may have: a face link packs `tet << 2 | face` into 32
/// bits, with `u32::MAX` meaning "no neighbour".
pub const MAX_TETS: usize = (u32::MAX >> 2) as usize;

/// One face of one tet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct FaceRef {
    pub tet: u32,
    pub face: u8,
}

/// A face link packed into 32 bits: `tet << 2 | face`, or [`FaceLink::NONE`] on the boundary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(transparent)]
pub(crate) struct FaceLink(u32);

impl FaceLink {
    pub(crate) const NONE: FaceLink = FaceLink(u32::MAX);

    pub(crate) fn new(face: FaceRef) -> FaceLink {
        FaceLink(face.tet << 2 | u32::from(face.face))
    }

    pub(crate) fn get(self) -> Option<FaceRef> {
        (self != FaceLink::NONE).then_some(FaceRef {
            tet: self.0 >> 2,
            face: (self.0 & 3) as u8,
        })
    }
}

/// One tet as the walk reads it: its nodes, its face links and, across each face, the
/// neighbour's node off that face (the one at the neighbour's local index of the face; it
/// may lie on the face in a degenerate neighbour; u32::MAX on the boundary), side by side
/// in 48 bytes (one or two cache lines, both asked for at once). The node across lets a step
/// ask for the next tet's one new corner together with its record, before either has
/// arrived, instead of after the record (two misses in a row).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(16))]
struct TetCell {
    nodes: [u32; 4],
    links: [FaceLink; 4],
    across: [u32; 4],
}

/// What loading did to the input cells.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct BuildStats {
    /// Tets given with negative orientation and fixed by a vertex swap.
    pub inverted_fixed: usize,
    /// Tets of exactly zero volume (flat, or with a repeated node).
    pub degenerate: usize,
    /// Faces with no neighbour: the mesh boundary (outer surface and the walls of holes).
    pub boundary_faces: usize,
    /// Faces claimed by more than two tets; treated as boundary faces of each.
    pub non_manifold_faces: usize,
}

/// A tetrahedral mesh with face adjacency. Build it with [`TetMesh::new`].
#[derive(Debug, Clone)]
pub struct TetMesh {
    nodes: Vec<DVec3>,
    cells: Vec<TetCell>,
    boundary: Vec<FaceRef>,
    degenerate: Vec<u32>,
    bounds: Bounds,
    stats: BuildStats,
}

impl TetMesh {
    /// Builds the mesh: checks indices, orients every tet positively, finds degenerate tets
    /// and builds face adjacency in O(n log n).
    pub fn new(nodes: Vec<DVec3>, mut tets: Vec<[u32; 4]>) -> Result<TetMesh> {
        if tets.len() > MAX_TETS {
            return Err(Error::InvalidMesh(format!(
                "{} tets; meshhaze handles at most {MAX_TETS}",
                tets.len()
            )));
        }
        if let Some(i) = nodes.iter().position(|p| !p.is_finite()) {
            return Err(Error::InvalidMesh(format!(
                "node {i} has a non-finite coordinate {}",
                nodes[i]
            )));
        }
        for (t, tet) in tets.iter().enumerate() {
            if let Some(&n) = tet.iter().find(|&&n| n as usize >= nodes.len()) {
                return Err(Error::InvalidMesh(format!(
                    "tet {t} references node {n} but the mesh has {} nodes",
                    nodes.len()
                )));
            }
        }
        let mut stats = BuildStats::default();
        let mut degenerate = Vec::new();
        for (t, tet) in tets.iter_mut().enumerate() {
            let [a, b, c, d] = tet.map(|n| nodes[n as usize]);
            let v6 = orient3d(a, b, c, d);
            if v6 < 0.0 {
                tet.swap(2, 3);
                stats.inverted_fixed += 1;
            } else if v6 == 0.0 {
                degenerate.push(t as u32);
            }
        }
        stats.degenerate = degenerate.len();
        let adjacency = adjacency::build(&tets);
        stats.boundary_faces = adjacency.boundary.len();
        stats.non_manifold_faces = adjacency.non_manifold_faces;
        let bounds = Bounds::from_points(&nodes);
        let across = |links: &[FaceLink; 4]| {
            links.map(|link| {
                link.get()
                    .map_or(u32::MAX, |n| tets[n.tet as usize][n.face as usize])
            })
        };
        let cells = huge_pages::collect(tets.iter().zip(&adjacency.neighbours).map(
            |(&nodes, links)| TetCell {
                nodes,
                links: *links,
                across: across(links),
            },
        ));
        Ok(TetMesh {
            nodes,
            cells,
            boundary: adjacency.boundary,
            degenerate,
            bounds,
            stats,
        })
    }

    pub fn nodes(&self) -> &[DVec3] {
        &self.nodes
    }

    /// The node indices of every tet, in tet order.
    pub fn tets(&self) -> impl ExactSizeIterator<Item = [u32; 4]> + Clone + '_ {
        self.cells.iter().map(|cell| cell.nodes)
    }

    /// The node indices of tet t.
    #[inline]
    pub fn tet(&self, t: u32) -> [u32; 4] {
        self.cells[t as usize].nodes
    }

    pub fn tet_count(&self) -> usize {
        self.cells.len()
    }

    /// The four corner positions of tet `t`.
    #[inline]
    pub fn tet_points(&self, t: u32) -> [DVec3; 4] {
        self.tet(t).map(|n| self.nodes[n as usize])
    }

    /// The node indices of face `face` of tet `t`, counter-clockwise seen from outside.
    #[inline]
    pub fn face_nodes(&self, face: FaceRef) -> [u32; 3] {
        let tet = self.tet(face.tet);
        FACE_VERTICES[face.face as usize].map(|i| tet[i])
    }

    /// Asks the memory system for what a walk through tet t needs next, across each face
    /// but `except`: the neighbour's record, and the position and the entry of `values` of
    /// its node off the shared face.
    #[inline(always)]
    pub fn prefetch_neighbours(&self, t: u32, except: u8, values: &[f64]) {
        let cell = &self.cells[t as usize];
        for f in 0..4 {
            if f as u8 != except {
                if let Some(next) = cell.links[f].get() {
                    self.prefetch_tet(next.tet);
                    let node = cell.across[f] as usize;
                    prefetch(&self.nodes[node]);
                    if let Some(value) = values.get(node) {
                        prefetch(value);
                    }
                }
            }
        }
    }

    /// Asks the memory system for tet t's record (nodes, face links, nodes across): its
    /// first and its last field, which may lie on two cache lines.
    #[inline(always)]
    pub fn prefetch_tet(&self, t: u32) {
        let cell = &self.cells[t as usize];
        prefetch(cell);
        prefetch(&cell.across[3]);
    }

    /// Asks the memory system for the position of the node across `face` (the one node of
    /// the tet beyond it that the face's own tet lacks), read from the face's tet's record:
    /// a step through the face can ask for it with the next tet's record, not after it.
    #[inline(always)]
    pub fn prefetch_across(&self, face: FaceRef) {
        let node = self.cells[face.tet as usize].across[face.face as usize];
        if let Some(position) = self.nodes.get(node as usize) {
            prefetch(position);
        }
    }

    /// Asks the memory system for the positions of tet t's nodes.
    #[inline(always)]
    pub fn prefetch_nodes(&self, t: u32) {
        for n in self.cells[t as usize].nodes {
            prefetch(&self.nodes[n as usize]);
        }
    }

    /// The tet face on the other side of `face`, or None on the boundary.
    #[inline]
    pub fn neighbour(&self, face: FaceRef) -> Option<FaceRef> {
        self.cells[face.tet as usize].links[face.face as usize].get()
    }

    /// Faces with no neighbour (outer surface and the walls of holes).
    pub fn boundary_faces(&self) -> &[FaceRef] {
        &self.boundary
    }

    /// Tets of exactly zero volume, in increasing order.
    pub fn degenerate_tets(&self) -> &[u32] {
        &self.degenerate
    }

    pub fn bounds(&self) -> Bounds {
        self.bounds
    }

    pub fn stats(&self) -> &BuildStats {
        &self.stats
    }

    /// Volume of tet `t` (non-negative: tets are stored positively oriented).
    pub fn volume(&self, t: u32) -> f64 {
        let [a, b, c, d] = self.tet_points(t);
        orient3d(a, b, c, d) / 6.0
    }

    /// Barycentric coordinates of `p` in tet `t`: weights w with sum 1 and
    /// p = sum w_i v_i; w_i = V(p replacing v_i) / V. None for a degenerate tet.
    pub fn barycentric(&self, t: u32, p: DVec3) -> Option<[f64; 4]> {
        let [a, b, c, d] = self.tet_points(t);
        // Relative coordinates keep the products small for meshes far from the origin.
        let (b, c, d, p) = (b - a, c - a, d - a, p - a);
        let volume6 = b.dot(c.cross(d));
        if volume6 == 0.0 {
            return None;
        }
        let w1 = p.dot(c.cross(d)) / volume6;
        let w2 = b.dot(p.cross(d)) / volume6;
        let w3 = b.dot(c.cross(p)) / volume6;
        Some([1.0 - w1 - w2 - w3, w1, w2, w3])
    }

    /// Bytes held by the mesh (nodes, tets, adjacency, boundary list).
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.nodes.capacity() * size_of::<DVec3>()
            + self.cells.capacity() * size_of::<TetCell>()
            + self.boundary.capacity() * size_of::<FaceRef>()
            + self.degenerate.capacity() * size_of::<u32>()
    }

    /// Checks every invariant the walk and the point location rely on:
    /// node indices in range, positive or zero orientation (zero only for the listed
    /// degenerate tets), symmetric face links between tets that share exactly that face
    /// with opposite orientation, the node across each face the neighbour's node off it
    /// (none on the boundary), the boundary list equal to the faces without neighbour, and
    /// bounds that contain every node.
    pub fn validate(&self) -> Result<()> {
        let fail = |message: String| Err(Error::InvalidMesh(message));
        let mut degenerate = self.degenerate.iter().peekable();
        for (t, tet) in self.tets().enumerate() {
            if let Some(&n) = tet.iter().find(|&&n| n as usize >= self.nodes.len()) {
                return fail(format!("tet {t} references missing node {n}"));
            }
            let v6 = self.volume(t as u32);
            let listed = degenerate.next_if_eq(&&(t as u32)).is_some();
            if v6 < 0.0 || (v6 == 0.0) != listed {
                return fail(format!(
                    "tet {t} has volume {v6} (listed as degenerate: {listed})"
                ));
            }
        }
        let mut boundary = Vec::new();
        for t in 0..self.cells.len() as u32 {
            for f in 0..4u8 {
                let here = FaceRef { tet: t, face: f };
                let Some(there) = self.neighbour(here) else {
                    if self.cells[t as usize].across[f as usize] != u32::MAX {
                        return fail(format!(
                            "tet {t} face {f} is on the boundary but names a node across"
                        ));
                    }
                    boundary.push(here);
                    continue;
                };
                if self.neighbour(there) != Some(here) {
                    return fail(format!("the link of tet {t} face {f} is not symmetric"));
                }
                let off_face = self.tet(there.tet)[there.face as usize];
                if self.cells[t as usize].across[f as usize] != off_face {
                    return fail(format!(
                        "tet {t} face {f}: the node across is not node {off_face} of tet {} (its node off face {})",
                        there.tet, there.face
                    ));
                }
                let mut a = self.face_nodes(here);
                let b = self.face_nodes(there);
                let mut sorted = (a, b);
                sorted.0.sort_unstable();
                sorted.1.sort_unstable();
                // Between positive tets b is a reversed rotation of a (opposite orientation);
                // a degenerate tet's orientation is arbitrary.
                a.reverse();
                let rotations = [a, [a[1], a[2], a[0]], [a[2], a[0], a[1]]];
                let flat = |t: u32| self.degenerate.binary_search(&t).is_ok();
                let oriented = rotations.contains(&b) || flat(here.tet) || flat(there.tet);
                if sorted.0 != sorted.1 || !oriented {
                    return fail(format!(
                        "tet {t} face {f} {:?} and tet {} face {} {b:?} are not one face seen from both sides",
                        self.face_nodes(here),
                        there.tet,
                        there.face
                    ));
                }
            }
        }
        let mut listed = self.boundary.clone();
        listed.sort_unstable();
        if listed != boundary {
            return fail("the boundary list differs from the faces without neighbour".into());
        }
        if let Some(i) = self.nodes.iter().position(|&p| !self.bounds.contains(p)) {
            return fail(format!("node {i} lies outside the mesh bounds"));
        }
        Ok(())
    }

    /// Shape statistics over all tets (see [`QualityStats`]).
    pub fn quality(&self) -> QualityStats {
        QualityStats::of(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_tets(flip_second: bool) -> TetMesh {
        let nodes = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
            DVec3::Z,
            DVec3::new(1.0, 1.0, 1.0),
        ];
        let second = if flip_second {
            [1, 2, 4, 3]
        } else {
            [1, 2, 3, 4]
        };
        TetMesh::new(nodes, vec![[0, 1, 2, 3], second]).unwrap()
    }

    #[test]
    fn inverted_tets_are_fixed_and_counted() {
        for flip in [false, true] {
            let mesh = two_tets(flip);
            mesh.validate().unwrap();
            assert!(mesh.volume(0) > 0.0 && mesh.volume(1) > 0.0);
            // [1,2,3,4] is positive as given; [1,2,4,3] is inverted.
            assert_eq!(mesh.stats().inverted_fixed, usize::from(flip));
        }
    }

    #[test]
    fn the_shared_face_links_both_ways_and_the_rest_is_boundary() {
        let mesh = two_tets(false);
        let shared = FaceRef { tet: 0, face: 0 };
        let there = mesh.neighbour(shared).unwrap();
        assert_eq!(there.tet, 1);
        assert_eq!(mesh.neighbour(there), Some(shared));
        assert_eq!(mesh.boundary_faces().len(), 6);
    }

    #[test]
    fn degenerate_tets_are_listed_not_refused() {
        let nodes = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)];
        let mesh = TetMesh::new(nodes, vec![[0, 1, 2, 3], [0, 0, 1, 2]]).unwrap();
        assert_eq!(mesh.degenerate_tets(), &[0, 1]);
        mesh.validate().unwrap();
        assert_eq!(mesh.barycentric(0, DVec3::ZERO), None);
    }

    #[test]
    fn an_index_out_of_range_is_named() {
        let err = TetMesh::new(vec![DVec3::ZERO; 4], vec![[0, 1, 2, 7]]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "invalid mesh: tet 0 references node 7 but the mesh has 4 nodes"
        );
    }

    #[test]
    fn barycentric_coordinates_reproduce_the_point() {
        let mesh = two_tets(false);
        let p = DVec3::new(0.1, 0.2, 0.3);
        let w = mesh.barycentric(0, p).unwrap();
        let back: DVec3 = (0..4).map(|i| w[i] * mesh.tet_points(0)[i]).sum();
        assert!((back - p).length() < 1e-15);
    }

    #[test]
    fn validate_catches_a_broken_link() {
        let mut mesh = two_tets(false);
        mesh.cells[1].links = [FaceLink::NONE; 4];
        assert!(mesh.validate().is_err());
    }

    /// Each face's node across is the neighbour's node off the shared face (what a step
    /// asks for ahead of entering the neighbour), and validate checks it.
    #[test]
    fn the_node_across_each_face_is_the_neighbours_new_corner() {
        let mut mesh = two_tets(false);
        let mut linked = 0;
        for t in 0..2u32 {
            for f in 0..4u8 {
                let Some(there) = mesh.neighbour(FaceRef { tet: t, face: f }) else {
                    assert_eq!(mesh.cells[t as usize].across[f as usize], u32::MAX);
                    continue;
                };
                let across = mesh.cells[t as usize].across[f as usize];
                assert!(!mesh.tet(t).contains(&across), "tet {t} face {f}");
                assert!(mesh.tet(there.tet).contains(&across));
                linked += 1;
            }
        }
        assert_eq!(linked, 2);
        mesh.validate().unwrap();
        let face = (0..4)
            .find(|&f| mesh.cells[0].links[f].get().is_some())
            .unwrap();
        let kept = mesh.cells[0].across[face];
        mesh.cells[0].across[face] = mesh.tet(0)[face];
        let message = mesh.validate().unwrap_err().to_string();
        assert!(message.contains("the node across"), "{message}");
        mesh.cells[0].across[face] = kept;
        let boundary = (0..4)
            .find(|&f| mesh.cells[0].links[f].get().is_none())
            .unwrap();
        mesh.cells[0].across[boundary] = 4;
        let message = mesh.validate().unwrap_err().to_string();
        assert!(message.contains("on the boundary"), "{message}");
    }
}

//! The ray walk: the ordered segments of a ray through the tets of a mesh, by stepping from
//! tet to tet through face neighbours.
//!
//! In each tet the line's side of the six edges ([`super::line`]) tells which face it leaves
//! through (the one face whose three directed edges all have the tet's parity) and where: the
//! sides are the barycentric weights of the exit point, which give its parameter t and the
//! field value there. The neighbour across that face starts with exactly that t and value, so
//! segments are contiguous and the value along each is linear: the integral of any transfer
//! of it is exact per segment.
//!
//! Where the ray leaves the mesh through a boundary face it looks, through the boundary BVH,
//! for the next face where it enters again (non-convex meshes, holes). A walk can also start
//! inside: the point at t_min is located by the BVH (or given, with its tet, by a caller
//! that already knows it) and the walk starts in a tet that contains it and that the line
//! crosses. Segments of zero length (a ray through an edge or vertex touches the tets around
//! it in a point) are walked but not reported.
//!
//! Degenerate (flat) tets keep their place in the adjacency. Their vertex order is
//! arbitrary, so the parity of each tet — whether the line leaves through faces it crosses
//! along or against their listed normal — is taken from the face it entered by; positive
//! tets always have parity +1.

use glam::DVec3;

use super::MeshIndex;
use super::boundary::Entry;
use super::line::{Line, LinePoint, Side, crossing, crossing_sign};
use crate::mesh::{FACE_VERTICES, FaceRef, TetMesh};

/// A ray o + t d, t in units of |d| (d need not be normalised).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub origin: DVec3,
    pub direction: DVec3,
}

impl Ray {
    pub fn new(origin: DVec3, direction: DVec3) -> Ray {
        Ray { origin, direction }
    }

    pub fn at(&self, t: f64) -> DVec3 {
        self.origin + t * self.direction
    }
}

/// The part of a ray inside one tet: t in [t_in, t_out], along which the field value goes
/// linearly from v_in to v_out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub tet: u32,
    pub t_in: f64,
    pub t_out: f64,
    pub v_in: f64,
    pub v_out: f64,
    /// The barycentric weights of the points of the segment, where the walk through the
    /// tets gave them (None for segments made otherwise: voxels, pieces of a parent cell).
    pub corners: Option<SegmentCorners>,
}

impl Segment {
    /// The value at parameter t (linear along the segment).
    pub fn value_at(&self, t: f64) -> f64 {
        lerp_value(self.t_in, self.v_in, self.t_out, self.v_out, t)
    }
}

/// The barycentric weights of the line's points in a tet, from the two face crossings that
/// bound its passage: at t[0] (where it enters) and t[1] (where it leaves) the weights of
/// the tet's corners `nodes` are `weights[0]` and `weights[1]`, and between them they are
/// linear in t, as the point is. They come from the sides that place the crossings, so
/// they cost the walk no solve; a segment cut short (at t_max, or by a caller) keeps them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentCorners {
    pub nodes: [u32; 4],
    pub t: [f64; 2],
    pub weights: [[f64; 4]; 2],
}

impl SegmentCorners {
    /// The weights at parameter t (clamped to the passage):
    ///   w(t) = w0 + s (w1 - w0),  s = (t - t0) / (t1 - t0).
    #[inline]
    pub fn weights_at(&self, t: f64) -> [f64; 4] {
        let [t0, t1] = self.t;
        let [w0, w1] = self.weights;
        fraction_along(t0, t1, t)
            .map_or(w0, |s| std::array::from_fn(|k| w0[k] + s * (w1[k] - w0[k])))
    }
}

/// How far t lies from t0 toward t1, clamped to [0, 1]: s = (t - t0) / (t1 - t0); None for
/// an empty passage (t1 <= t0), where everything takes its value at t0.
#[inline]
fn fraction_along(t0: f64, t1: f64, t: f64) -> Option<f64> {
    (t1 > t0).then(|| ((t - t0) / (t1 - t0)).clamp(0.0, 1.0))
}

fn lerp_value(t0: f64, v0: f64, t1: f64, v1: f64, t: f64) -> f64 {
    fraction_along(t0, t1, t).map_or(v0, |s| v0 + s * (v1 - v0))
}

/// Local vertex pairs of the six edges of a tet.
const EDGES: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];

/// The walk's view of the tet it is in: four slots, each holding one corner (its node,
/// position and p - o, projection (p - o) . d on the ray and field value), the line's sides
/// of the directed edges between slots, and which slot holds each local corner of the tet.
///
/// A tet entered through a face shares three corners, and the three edges between them, with
/// the tet before: those slots are kept, and only the slot of the corner left behind is
/// refilled, so each step loads one new node and evaluates three predicates. Sides are pure
/// functions of an edge (see [`super::line`]), so keeping them gives the same bits as
/// computing them again.
#[derive(Debug, Clone, Copy)]
struct TetView {
    corner: [LinePoint; 4],
    projection: [f64; 4],
    value: [f64; 4],
    /// `side[a][b]`: the side of the edge from the corner in slot a to the one in slot b.
    side: [[Side; 4]; 4],
    /// `slot[k]`: the slot of the tet's local corner k.
    slot: [usize; 4],
}

impl TetView {
    const EMPTY: TetView = TetView {
        corner: [LinePoint {
            node: u32::MAX,
            position: DVec3::ZERO,
            relative: DVec3::ZERO,
        }; 4],
        projection: [0.0; 4],
        value: [0.0; 4],
        side: [[Side {
            sign: 0,
            value: 0.0,
        }; 4]; 4],
        slot: [0, 1, 2, 3],
    };

    /// Puts `node` in slot s: its position and p - o, its projection on the line and its
    /// value.
    #[inline(always)]
    fn load(&mut self, s: usize, node: u32, line: &Line, mesh: &TetMesh, values: &[f64]) {
        let corner = line.point(node, mesh.nodes()[node as usize]);
        self.corner[s] = corner;
        self.projection[s] = corner.relative.dot(line.direction);
        self.value[s] = values[node as usize];
    }

    /// Computes the line's side of the edge between slots a and b, kept in both directions.
    #[inline(always)]
    fn find_side(&mut self, a: usize, b: usize, line: &Line) {
        let side = line.side_of(&self.corner[a], &self.corner[b]);
        self.side[a][b] = side;
        self.side[b][a] = side.reversed();
    }

    /// The slots of face f's corners. Faces and slots are below 4: the masks change no
    /// index, and spare the bounds checks of the hottest lookups of the walk.
    #[inline(always)]
    fn face_slots(&self, f: u8) -> [usize; 3] {
        FACE_VERTICES[usize::from(f & 3)].map(|k| self.slot[k] & 3)
    }

    /// The sides of face f's directed edges a -> b, b -> c, c -> a.
    #[inline(always)]
    fn face_sides(&self, f: u8) -> [Side; 3] {
        let [a, b, c] = self.face_slots(f);
        [self.side[a][b], self.side[b][c], self.side[c][a]]
    }

    /// The common sign of face f's three sides, 0 if the line does not cross it.
    #[inline(always)]
    fn sign(&self, f: u8) -> i8 {
        crossing_sign(self.face_sides(f))
    }

    /// The crossing point of face f, which the line crosses: the crossing's barycentric
    /// weights w applied to the face's corners,
    ///   t = sum w_i (p_i - o) . d / (sum w_i |d|^2),   v = sum w_i v_i,
    /// and w by slot (0 on the slot off the face).
    #[inline(always)]
    fn crossing_point(&self, f: u8, length_squared: f64) -> FacePoint {
        let w = crossing(self.face_sides(f)).map_or([1.0, 0.0, 0.0], |(_, w)| w);
        let slots = self.face_slots(f);
        let total: f64 = w.iter().sum();
        let along: f64 = (0..3).map(|i| w[i] * self.projection[slots[i]]).sum();
        let value: f64 = (0..3).map(|i| w[i] * self.value[slots[i]]).sum();
        let mut weights = [0.0; 4];
        for i in 0..3 {
            weights[slots[i]] = w[i];
        }
        FacePoint {
            t: along / (total * length_squared),
            v: value,
            weights,
        }
    }

    /// The nodes in the slots.
    #[inline(always)]
    fn nodes(&self) -> [u32; 4] {
        self.corner.map(|c| c.node)
    }
}

/// Where the line crosses a face of the viewed tet: its parameter, the field value, and the
/// barycentric weights by slot.
#[derive(Debug, Clone, Copy)]
struct FacePoint {
    t: f64,
    v: f64,
    weights: [f64; 4],
}

/// Where the line passes through a tet: the face it enters by and the face it leaves by.
#[derive(Debug, Clone, Copy)]
struct TetCrossing {
    entry_face: u8,
    t_in: f64,
    v_in: f64,
    t_out: f64,
    v_out: f64,
}

/// Everything a walk needs: the mesh, the node values and the mesh's index; for a field
/// constant per tet, the value of each tet (then each segment has v_in = v_out = its tet's).
#[derive(Clone, Copy)]
pub struct TetWalker<'a> {
    pub mesh: &'a TetMesh,
    pub values: &'a [f64],
    pub index: &'a MeshIndex,
    pub cell_values: Option<&'a [f64]>,
}

impl<'a> TetWalker<'a> {
    pub fn new(mesh: &'a TetMesh, values: &'a [f64], index: &'a MeshIndex) -> TetWalker<'a> {
        debug_assert_eq!(values.len(), mesh.nodes().len());
        TetWalker {
            mesh,
            values,
            index,
            cell_values: None,
        }
    }

    /// The walker of a field constant in each tet t at `per_tet[t]`.
    pub fn constant_per_tet(self, per_tet: &'a [f64]) -> TetWalker<'a> {
        debug_assert_eq!(per_tet.len(), self.mesh.tet_count());
        TetWalker {
            cell_values: Some(per_tet),
            ..self
        }
    }

    /// The segments of `ray` for t in [t_min, t_max]. t_min may be -inf (the whole line
    /// ahead of the mesh) and t_max +inf.
    pub fn walk(&self, ray: Ray, t_min: f64, t_max: f64) -> Walk<'a> {
        self.walk_from(None, ray, t_min, t_max)
    }

    /// As [`TetWalker::walk`], with a tet that is known to contain the point at t_min (a
    /// scattering event inside the medium): no point location is needed when it is right.
    pub fn walk_from(&self, tet: Option<u32>, ray: Ray, t_min: f64, t_max: f64) -> Walk<'a> {
        let line = Line::new(ray.origin, ray.direction, &self.mesh.bounds());
        let mut walk = Walk {
            walker: *self,
            line,
            t_max,
            state: State::Done,
            recent_entries: [None; 2],
            steps: 0,
            step_limit: 4 * self.mesh.tet_count() + 64,
            recoveries: 0,
            length_squared: ray.direction.length_squared(),
            view: TetView::EMPTY,
        };
        if t_min <= t_max {
            walk.state = walk.start(t_min, tet);
        }
        walk
    }

    /// The value at the crossing with weights w on face f of tet t.
    fn face_value(&self, face: FaceRef, weights: [f64; 3]) -> f64 {
        let nodes = self.mesh.face_nodes(face);
        (0..3)
            .map(|i| weights[i] * self.values[nodes[i] as usize])
            .sum()
    }
}

#[derive(Debug, Clone, Copy)]
enum State {
    Inside {
        tet: u32,
        entry_face: u8,
        parity: i8,
        t: f64,
        v: f64,
        /// The crossing of the face entered by, as the tet before found it (its exit face,
        /// whose corners keep their slots): parameter and barycentric weights by slot. None
        /// where the walk starts or enters from outside; the entry face's crossing in this
        /// tet's view gives them then.
        entry: Option<FacePoint>,
    },
    Outside {
        t: f64,
    },
    Done,
}

/// The iterator of a ray's segments (see the module doc).
pub struct Walk<'a> {
    walker: TetWalker<'a>,
    line: Line,
    t_max: f64,
    state: State,
    /// The last boundary faces entered, never entered again right away.
    recent_entries: [Option<FaceRef>; 2],
    steps: usize,
    step_limit: usize,
    recoveries: usize,
    /// |d|^2 of the ray's direction.
    length_squared: f64,
    /// The last tet looked at.
    view: TetView,
}

impl Walk<'_> {
    /// Times the walk found no exit face and had to locate itself again (never happens with
    /// exact predicates on a valid mesh; counted so tests and reports can show it).
    pub fn recoveries(&self) -> usize {
        self.recoveries
    }

    /// Makes `self.view` the view of tet t: the corners t shares with the tet viewed before
    /// keep their slots and edge sides, the others are loaded into the free slots and their
    /// edges' sides computed (see [`super::line`]).
    #[inline(always)]
    fn look_at(&mut self, t: u32) {
        let mesh = self.walker.mesh;
        let nodes = mesh.tet(t);
        let view = &mut self.view;
        let mut taken = [false; 4];
        let mut found = [false; 4];
        for (k, &node) in nodes.iter().enumerate() {
            if let Some(s) = (0..4).find(|&s| !taken[s] && view.corner[s].node == node) {
                view.slot[k] = s;
                taken[s] = true;
                found[k] = true;
            }
        }
        let mut fresh = [false; 4];
        for k in 0..4 {
            if found[k] {
                continue;
            }
            let s = taken.iter().position(|&used| !used).unwrap_or(0);
            taken[s] = true;
            fresh[s] = true;
            view.slot[k] = s;
            view.load(s, nodes[k], &self.line, mesh, self.walker.values);
        }
        for (i, j) in EDGES {
            let (a, b) = (view.slot[i], view.slot[j]);
            if fresh[a] || fresh[b] {
                view.find_side(a, b, &self.line);
            }
        }
    }

    /// Makes `self.view` the view of tet t entered through its face `entry_face` from the
    /// tet viewed before: the face's three corners are found in their slots, and only the
    /// corner opposite it is loaded, into the fourth slot, with its three edges' sides. Each
    /// corner's data and each edge's sides are those [`Walk::look_at`] gives (slots holding
    /// the same node may be swapped), found without its searches. Where the face's corners
    /// are not each found in a slot, three distinct slots (the view was of another tet, or
    /// holds a repeated node twice), it is [`Walk::look_at`]. Returns whether the face's
    /// corners kept their slots, so that anything given by slot at the face still holds.
    #[inline(always)]
    fn look_across(&mut self, t: u32, entry_face: u8) -> bool {
        let mesh = self.walker.mesh;
        let nodes = mesh.tet(t);
        let view = &mut self.view;
        // The slot holding `node` if exactly one does (one comparison per slot, no search);
        // 4 or more, or a slot that does not hold it, when none or several do, except for a
        // node held in slot 0 and one other, which gives the other (see below).
        // (Written out, not as array maps: LLVM left `map` out of line here, a call per step.)
        let slot_holding = |node: u32| {
            usize::from(view.corner[1].node == node)
                + 2 * usize::from(view.corner[2].node == node)
                + 3 * usize::from(view.corner[3].node == node)
        };
        let face = FACE_VERTICES[entry_face as usize];
        let shared = [
            slot_holding(nodes[face[0]]),
            slot_holding(nodes[face[1]]),
            slot_holding(nodes[face[2]]),
        ];
        let found = (0..3).all(|i| {
            view.corner
                .get(shared[i])
                .is_some_and(|c| c.node == nodes[face[i]])
        });
        if !found || shared[0] == shared[1] || shared[1] == shared[2] || shared[0] == shared[2] {
            self.look_at(t);
            return false;
        }
        // The slots are 0..4, so the free one is what the three shared ones leave of 0+1+2+3.
        let free = 6 - shared[0] - shared[1] - shared[2];
        // A face node also held in slot 0 was found in its other slot and leaves slot 0
        // free: the view holds it twice, and weights by slot would go to the wrong copy.
        if face.iter().any(|&k| nodes[k] == view.corner[free].node) {
            self.look_at(t);
            return false;
        }
        for i in 0..3 {
            view.slot[face[i]] = shared[i];
        }
        let e = entry_face as usize;
        view.slot[e] = free;
        view.load(free, nodes[e], &self.line, mesh, self.walker.values);
        for s in shared {
            view.find_side(free, s, &self.line);
        }
        true
    }

    /// Entry and exit of the line through a positive tet, if it crosses it.
    fn tet_crossing(&mut self, t: u32) -> Option<TetCrossing> {
        self.look_at(t);
        let view = &self.view;
        let entry_face = (0..4u8).find(|&f| view.sign(f) == -1)?;
        let exit_face = (0..4u8).find(|&f| view.sign(f) == 1)?;
        let entry = view.crossing_point(entry_face, self.length_squared);
        let exit = view.crossing_point(exit_face, self.length_squared);
        Some(TetCrossing {
            entry_face,
            t_in: entry.t,
            v_in: entry.v,
            t_out: exit.t,
            v_out: exit.v,
        })
    }

    /// The state for a walk that starts at t_min: inside a tet that contains the point there
    /// and that the line crosses (the given one if it qualifies), else outside.
    fn start(&mut self, t_min: f64, hint: Option<u32>) -> State {
        if !t_min.is_finite() {
            return State::Outside { t: t_min };
        }
        let p = self.line.origin + t_min * self.line.direction;
        let scale = self.walker.mesh.bounds().diagonal().length() / self.line.direction.length();
        let tolerance = 1e-9 * (t_min.abs() + scale);
        let qualifies =
            |c: &TetCrossing| c.t_in <= t_min + tolerance && c.t_out >= t_min - tolerance;
        if let Some(t) = hint {
            if let Some(c) = self.tet_crossing(t).filter(qualifies) {
                return self.inside_at(t, c, t_min);
            }
        }
        let mut candidates = Vec::new();
        self.walker
            .index
            .locator
            .locate_all(self.walker.mesh, p, &mut candidates);
        let best = candidates
            .iter()
            .filter_map(|&t| self.tet_crossing(t).filter(qualifies).map(|c| (t, c)))
            .max_by(|a, b| a.1.t_out.total_cmp(&b.1.t_out));
        match best {
            Some((t, c)) => self.inside_at(t, c, t_min),
            None => State::Outside { t: t_min },
        }
    }

    fn inside_at(&self, tet: u32, c: TetCrossing, t: f64) -> State {
        State::Inside {
            tet,
            entry_face: c.entry_face,
            parity: 1,
            t,
            v: lerp_value(c.t_in, c.v_in, c.t_out, c.v_out, t),
            entry: None,
        }
    }

    fn enter(&mut self, entry: Entry, t_floor: f64) -> State {
        self.recent_entries = [Some(entry.face), self.recent_entries[0]];
        State::Inside {
            tet: entry.face.tet,
            entry_face: entry.face.face,
            parity: entry.parity,
            t: entry.t.max(t_floor),
            v: self.walker.face_value(entry.face, entry.weights),
            entry: None,
        }
    }
}

impl Iterator for Walk<'_> {
    type Item = Segment;

    #[inline(always)]
    fn next(&mut self) -> Option<Segment> {
        loop {
            match self.state {
                State::Done => return None,
                State::Outside { t } => {
                    self.state = match self.walker.index.boundary.first_entry(
                        self.walker.mesh,
                        &self.line,
                        t,
                        self.t_max,
                        &self.recent_entries,
                    ) {
                        Some(entry) => self.enter(entry, t),
                        None => State::Done,
                    };
                }
                State::Inside {
                    tet,
                    entry_face,
                    parity,
                    t,
                    v,
                    entry,
                } => {
                    self.steps += 1;
                    if self.steps > self.step_limit {
                        self.recoveries += 1;
                        self.state = State::Done;
                        continue;
                    }
                    self.walker
                        .mesh
                        .prefetch_neighbours(tet, entry_face, self.walker.values);
                    let kept_slots = self.look_across(tet, entry_face);
                    let view = &self.view;
                    // The parity is the opposite of the sign of the face we came in by.
                    let signs = [view.sign(0), view.sign(1), view.sign(2), view.sign(3)];
                    let parity = match signs[entry_face as usize] {
                        0 => parity,
                        sign => -sign,
                    };
                    // The first face other than the entry crossed with the parity: every
                    // face's test is made and the first chosen from the bits, since which
                    // face it is cannot be predicted (a search would mispredict its exit).
                    let exit_bit =
                        |f: u8| u8::from((f != entry_face) & (signs[f as usize] == parity)) << f;
                    let exits = exit_bit(0) | exit_bit(1) | exit_bit(2) | exit_bit(3);
                    let exit_face = (exits != 0).then(|| exits.trailing_zeros() as u8);
                    let Some(exit_face) = exit_face else {
                        self.recoveries += 1;
                        self.state = self.start(t, None);
                        if let State::Inside { tet: again, .. } = self.state {
                            if again == tet {
                                self.state = State::Outside { t };
                            }
                        }
                        continue;
                    };
                    let exit = FaceRef {
                        tet,
                        face: exit_face,
                    };
                    let leaving = view.crossing_point(exit_face, self.length_squared);
                    let (t_out, v_out) = (leaving.t.max(t), leaving.v);
                    let entering = match entry {
                        Some(entry) if kept_slots => entry,
                        _ => view.crossing_point(entry_face, self.length_squared),
                    };
                    let corners = Some(SegmentCorners {
                        nodes: view.nodes(),
                        t: [entering.t, leaving.t],
                        weights: [entering.weights, leaving.weights],
                    });
                    let segment = if t_out >= self.t_max {
                        self.state = State::Done;
                        Segment {
                            tet,
                            t_in: t,
                            t_out: self.t_max,
                            v_in: v,
                            v_out: lerp_value(t, v, t_out, v_out, self.t_max),
                            corners,
                        }
                    } else {
                        self.state = match self.walker.mesh.neighbour(exit) {
                            Some(next) => State::Inside {
                                tet: next.tet,
                                entry_face: next.face,
                                parity,
                                t: t_out,
                                v: v_out,
                                entry: Some(leaving),
                            },
                            None => State::Outside { t: t_out },
                        };
                        Segment {
                            tet,
                            t_in: t,
                            t_out,
                            v_in: v,
                            v_out,
                            corners,
                        }
                    };
                    if segment.t_out > segment.t_in {
                        return Some(match self.walker.cell_values {
                            Some(per_tet) => Segment {
                                v_in: per_tet[tet as usize],
                                v_out: per_tet[tet as usize],
                                ..segment
                            },
                            None => segment,
                        });
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit cube cut into the six Kuhn tets around its diagonal from (0,0,0) to (1,1,1).
    fn kuhn_cube() -> TetMesh {
        let nodes: Vec<DVec3> = (0..8)
            .map(|i| DVec3::new((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2 & 1) as f64))
            .collect();
        let axes = [
            [1, 2, 4],
            [1, 4, 2],
            [2, 1, 4],
            [2, 4, 1],
            [4, 1, 2],
            [4, 2, 1],
        ];
        let tets = axes
            .iter()
            .map(|&[a, b, _]| [0, a, a + b, 7])
            .collect::<Vec<[u32; 4]>>();
        TetMesh::new(nodes, tets).unwrap()
    }

    /// A view holding one node in two slots (a tet repeating a node) makes the step across
    /// a face fall back to the search, and says so (weights by slot carried over the face
    /// would not hold), and the view is still the one computed afresh. The repeated node
    /// sits in slots 1 and 3, then in slots 0 and 3 (where a sum of slot numbers alone would
    /// take slot 3 for the only one), and tet 1 shares the face (1, 2, 4) with tet 0.
    #[test]
    fn a_view_with_a_repeated_node_steps_across_a_face_as_from_nothing() {
        let nodes = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
            DVec3::Z,
            DVec3::new(0.3, 0.3, 0.3),
        ];
        for repeating in [[4, 1, 2, 1], [1, 4, 2, 1]] {
            let mesh = TetMesh::new(nodes.clone(), vec![repeating, [2, 1, 4, 0]]).unwrap();
            let values = vec![0.5, 1.0, -2.0, 3.0, 0.25];
            let index = MeshIndex::build(&mesh);
            let walker = TetWalker::new(&mesh, &values, &index);
            let ray = Ray::new(DVec3::new(-1.0, 0.2, 0.3), DVec3::new(1.0, 0.05, 0.02));
            for face in 0..4 {
                let mut across = walker.walk(ray, f64::INFINITY, f64::NEG_INFINITY);
                across.look_at(0);
                let held: Vec<u32> = across.view.corner.iter().map(|c| c.node).collect();
                assert_eq!(held.iter().filter(|&&n| n == 1).count(), 2, "{held:?}");
                assert!(!across.look_across(1, face), "{repeating:?} face {face}");
                let mut fresh = walker.walk(ray, f64::INFINITY, f64::NEG_INFINITY);
                fresh.look_at(1);
                let (a, b) = (&across.view, &fresh.view);
                for i in 0..4 {
                    let (sa, sb) = (a.slot[i], b.slot[i]);
                    assert_eq!(a.corner[sa], b.corner[sb]);
                    assert_eq!(a.value[sa].to_bits(), b.value[sb].to_bits());
                    for j in (0..4).filter(|&j| j != i) {
                        let (x, y) = (a.side[sa][a.slot[j]], b.side[sb][b.slot[j]]);
                        assert_eq!((x.sign, x.value.to_bits()), (y.sign, y.value.to_bits()));
                    }
                }
            }
        }
    }

    /// The view of tet `to` reached from the view of `from` (searched, and across the shared
    /// face), and computed from nothing, agree bit for bit on every corner and every directed
    /// edge side; the step across keeps the shared face's corners in their slots.
    #[test]
    fn a_view_carried_over_from_a_neighbour_equals_one_computed_afresh() {
        let mesh = kuhn_cube();
        let values: Vec<f64> = mesh
            .nodes()
            .iter()
            .map(|p| p.x - 2.0 * p.y + 0.5 * p.z)
            .collect();
        let index = MeshIndex::build(&mesh);
        let walker = TetWalker::new(&mesh, &values, &index);
        let rays = [
            Ray::new(DVec3::new(-1.0, 0.3, 0.6), DVec3::new(1.0, 0.1, -0.2)),
            // Through the shared diagonal and through a vertex: ties broken by perturbation.
            Ray::new(DVec3::new(-0.5, -0.5, -0.5), DVec3::ONE),
            Ray::new(DVec3::new(-1.0, 0.0, 0.0), DVec3::new(1.0, 0.5, 0.25)),
        ];
        let mut pairs = 0;
        for ray in rays {
            for from in 0..mesh.tet_count() as u32 {
                for face in 0..4 {
                    let Some(next) = mesh.neighbour(FaceRef { tet: from, face }) else {
                        continue;
                    };
                    let mut carried = walker.walk(ray, f64::INFINITY, f64::NEG_INFINITY);
                    carried.look_at(from);
                    carried.look_at(next.tet);
                    let mut across = walker.walk(ray, f64::INFINITY, f64::NEG_INFINITY);
                    across.look_at(from);
                    let before = across.view.corner.map(|c| c.node);
                    assert!(across.look_across(next.tet, next.face));
                    for k in FACE_VERTICES[next.face as usize] {
                        let node = mesh.tet(next.tet)[k];
                        let slot = across.view.slot[k];
                        assert_eq!(before[slot], node, "the face's corner moved");
                    }
                    let mut fresh = walker.walk(ray, f64::INFINITY, f64::NEG_INFINITY);
                    fresh.look_at(next.tet);
                    for (a, b) in [(&carried.view, &fresh.view), (&across.view, &fresh.view)] {
                        for i in 0..4 {
                            let (sa, sb) = (a.slot[i], b.slot[i]);
                            assert_eq!(a.corner[sa], b.corner[sb]);
                            assert_eq!(a.projection[sa].to_bits(), b.projection[sb].to_bits());
                            assert_eq!(a.value[sa].to_bits(), b.value[sb].to_bits());
                            for j in (0..4).filter(|&j| j != i) {
                                let (x, y) = (a.side[sa][a.slot[j]], b.side[sb][b.slot[j]]);
                                assert_eq!(
                                    (x.sign, x.value.to_bits()),
                                    (y.sign, y.value.to_bits())
                                );
                            }
                        }
                    }
                    pairs += 1;
                }
            }
        }
        assert_eq!(pairs, 3 * 12, "6 tets with 2 inner faces each, per ray");
    }
}

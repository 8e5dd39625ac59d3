//! The ray walk: the ordered segments of a ray through the tets of a mesh, by stepping from
//! tet to tet through face neighbours.
//!
//! The walk carries the face it entered the current tet by (its gate, with the line's sides
//! of the face's three edges). The line's sides of the three edges from the tet's fourth
//! corner to the gate's corners ([`super::line`]) tell which face it leaves through; that
//! face's three sides (two of them new, one the gate's) are the barycentric weights of the
//! exit point, which give its parameter t and the field value there. The neighbour across
//! that face starts with exactly that t and value, so segments are contiguous and the value
//! along each is linear: the integral of any transfer of it is exact per segment.
//!
//! Where the ray leaves the mesh through a boundary face it looks, through the boundary BVH,
//! for the next face where it enters again (non-convex meshes, holes). A walk can also start
//! inside: the point at t_min is located by the BVH (or given, with its tet, by a caller
//! that already knows it) and the walk starts in a tet that contains it and that the line
//! crosses. Segments of zero length (a ray through an edge or vertex touches the tets around
//! it in a point) are walked but not reported.
//!
//! Degenerate (flat) tets keep their place in the adjacency. Their vertex order is
//! arbitrary, but the rule that finds the exit face uses no orientation of the tet, only the
//! sense in which the line crossed the gate (see [`Gate::exit`]), so they need nothing of
//! their own.

use glam::DVec3;

use super::MeshIndex;
use super::boundary::Entry;
use super::line::{Line, LinePoint, Side, crossing_sign, crossing_weights};
use crate::geometry::length_of;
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

    /// |d|, the length travelled per unit of t ([`length_of`]: no overflow or underflow
    /// for any finite d).
    pub fn speed(&self) -> f64 {
        length_of(self.direction)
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

/// The corner after corner i of a face, cyclically: edge i of a face runs from corner i to
/// corner `NEXT[i]`.
const NEXT: [usize; 3] = [1, 2, 0];

/// A mesh node as the walk sees it: as the line's predicates see it, its projection
/// [`Line::projection`] ((p - o) . 2^e d) on the ray and its field value.
#[derive(Debug, Clone, Copy)]
struct Corner {
    point: LinePoint,
    projection: f64,
    value: f64,
}

impl Corner {
    #[inline(always)]
    fn new(line: &Line, node: u32, position: DVec3, value: f64) -> Corner {
        let point = line.point(node, position);
        Corner {
            point,
            projection: line.projection(&point),
            value,
        }
    }
}

/// Where the line crosses a face: its parameter, the field value and the barycentric
/// weights of the face's three corners.
#[derive(Debug, Clone, Copy)]
struct FacePoint {
    t: f64,
    v: f64,
    weights: [f64; 3],
}

impl FacePoint {
    /// Where the line crosses, with sign `sense`, the face of corners P0, P1, P2 whose
    /// projections [`Line::projection`] and values are given, from the sides P(P0 -> P1),
    /// P(P1 -> P2), P(P2 -> P0): the weights w of [`crossing_weights`] (summing to 1) and
    ///   t = sum w_i (p_i - o) . d / |d|^2 ([`Line::param`]),   v = sum w_i v_i.
    #[inline(always)]
    fn crossed(
        projections: [f64; 3],
        values: [f64; 3],
        sense: i8,
        sides: [f64; 3],
        line: &Line,
    ) -> FacePoint {
        let weights = crossing_weights(sense, sides);
        let along: f64 = (0..3).map(|i| weights[i] * projections[i]).sum();
        let value: f64 = (0..3).map(|i| weights[i] * values[i]).sum();
        FacePoint {
            t: line.param(along),
            v: value,
            weights,
        }
    }

    /// [`FacePoint::crossed`] for the face of `corners`.
    #[inline(always)]
    fn of_face(corners: &[Corner; 3], sense: i8, sides: [f64; 3], line: &Line) -> FacePoint {
        FacePoint::crossed(
            corners.map(|c| c.projection),
            corners.map(|c| c.value),
            sense,
            sides,
            line,
        )
    }
}

/// The face through which the walk entered the tet it is in: its corners P0, P1, P2 in an
/// order in which the line's sides of the three edges P_i -> P_{i+1} have one sign, the
/// `sense` of the crossing (+1 when the line crosses along the normal that (P0, P1, P2)
/// define by the right-hand rule); the values of those sides; and the crossing point.
///
/// This is all a step needs: the tet's fourth corner and its three edges to the gate's
/// corners give the face it leaves by ([`Gate::exit`]), which is the next tet's gate. Each
/// step therefore loads one node and evaluates two or three predicates, and the sides of the
/// shared face are carried over, bit for bit what computing them again would give (sides
/// are pure functions of an edge, see [`super::line`]).
#[derive(Debug, Clone, Copy)]
struct Gate {
    corners: [Corner; 3],
    /// `sides[i]`: P(P_i -> P_{i+1}); its sign (after tie-breaking) is `sense`, also where
    /// the value is 0.
    sides: [f64; 3],
    sense: i8,
    crossing: FacePoint,
}

/// How the line leaves the tet: through the face (A, P_i, P_{i+1}) of the apex A and the
/// gate's corners i and i + 1, with the sides of that face's two edges from the apex,
/// P(A -> P_i) and P(A -> P_{i+1}).
#[derive(Debug, Clone, Copy)]
struct Exit {
    i: usize,
    apex_sides: [Side; 2],
}

impl Gate {
    const NONE: Gate = Gate {
        corners: [Corner {
            point: LinePoint {
                node: u32::MAX,
                position: DVec3::ZERO,
                relative: DVec3::ZERO,
            },
            projection: 0.0,
            value: 0.0,
        }; 3],
        sides: [0.0; 3],
        sense: 0,
        crossing: FacePoint {
            t: 0.0,
            v: 0.0,
            weights: [1.0, 0.0, 0.0],
        },
    };

    /// The gate of a face with corners (P0, P1, P2) and the line's sides of P0 -> P1,
    /// P1 -> P2, P2 -> P0, if the line crosses it (the three signs agree and are not 0).
    #[inline(always)]
    fn new(corners: [Corner; 3], sides: [Side; 3], line: &Line) -> Option<Gate> {
        let sense = crossing_sign(sides);
        (sense != 0).then(|| {
            let sides = sides.map(|s| s.value);
            Gate {
                corners,
                sides,
                sense,
                crossing: FacePoint::of_face(&corners, sense, sides, line),
            }
        })
    }

    /// The face through which the line leaves a tet entered by this gate, whose fourth
    /// corner (the apex) is A: the face (A, P_i, P_{i+1}) for the i with
    ///   sign P(A -> P_i) = sense  and  sign P(A -> P_{i+1}) = -sense.
    /// The boundary of the tet (P0, P1, P2, A), oriented as the gate is, is the gate and the
    /// faces (P_{i+1}, P_i, A). A line crosses a closed oriented surface as often along as
    /// against its orientation, and a line crosses two faces of a tet (of a flat one too),
    /// so it leaves by the face it crosses with -sense: the one whose sides
    /// -P(P_i -> P_{i+1}), -P(A -> P_i) and P(A -> P_{i+1}) all have sign -sense, the first
    /// of which holds for every i. No orientation of the tet enters the rule, so flat tets
    /// need no parity. With exact signs exactly one i qualifies; None if none does (a mesh
    /// whose face links are wrong, or predicates out of their range).
    ///
    /// The sides are computed as the rule asks for them, two or three of the three (on
    /// average 7/3 where the exit faces are equally likely). With a = sign P(A -> P_0):
    /// a = sense leaves i = 0 (P(A -> P_1) with -sense) or i = 1 (P(A -> P_1) with sense
    /// and P(A -> P_2) with -sense); a = -sense with P(A -> P_2) of sense is i = 2; else
    /// only i = 1 remains (P(A -> P_2) with -sense and P(A -> P_1) with sense). Signs that
    /// fit none give None. The answer is the first i of the three tests made in full,
    /// whatever the signs.
    #[inline(always)]
    fn exit(&self, apex: &Corner, line: &Line) -> Option<Exit> {
        exit_by_sides(self.sense, |j| {
            line.side_of(&apex.point, &self.corners[j].point)
        })
    }

    /// Makes this gate the next tet's: the face (A, P_i, P_{i+1}) the line leaves by (see
    /// [`Gate::exit`]). The apex takes the place of the corner left behind, k = i + 2, which
    /// keeps the face's cyclic order (P_i, P_{i+1}, A); the sides of its two new edges,
    /// P(P_{i+1} -> A) = -P(A -> P_{i+1}) and P(A -> P_i), take theirs, and P(P_i -> P_{i+1})
    /// stays. All three have sign `sense`. Returns k.
    ///
    /// The new face's sides, projections and values are chosen slot by slot, as values, and
    /// the crossing is computed from them before they are stored: written at the variable
    /// slots and read back as a whole, they would wait for the stores (a load that spans
    /// two stores is not forwarded).
    #[inline(always)]
    fn advance(&mut self, apex: Corner, exit: &Exit, line: &Line) -> usize {
        let j = NEXT[exit.i];
        let k = NEXT[j];
        let [to_i, to_j] = exit.apex_sides.map(|side| side.value);
        let (old_sides, old_corners) = (self.sides, &self.corners);
        let sides: [f64; 3] = std::array::from_fn(|m| {
            if m == j {
                -to_j
            } else if m == k {
                to_i
            } else {
                old_sides[m]
            }
        });
        let of_slot = |m: usize| if m == k { &apex } else { &old_corners[m] };
        let projections: [f64; 3] = std::array::from_fn(|m| of_slot(m).projection);
        let values: [f64; 3] = std::array::from_fn(|m| of_slot(m).value);
        self.crossing = FacePoint::crossed(projections, values, self.sense, sides, line);
        self.sides = sides;
        self.corners[k] = apex;
        k
    }
}

/// The rule of [`Gate::exit`] for a gate crossed with `sense`, on the sides P(A -> P_j) that
/// `side(j)` gives: each asked for at most once, and only where the rule needs it.
#[inline(always)]
fn exit_by_sides(sense: i8, mut side: impl FnMut(usize) -> Side) -> Option<Exit> {
    let s = sense;
    let a0 = side(0);
    if a0.sign == s {
        let a1 = side(1);
        if a1.sign == -s {
            return Some(Exit {
                i: 0,
                apex_sides: [a0, a1],
            });
        }
        if a1.sign != s {
            return None;
        }
        let a2 = side(2);
        return (a2.sign == -s).then_some(Exit {
            i: 1,
            apex_sides: [a1, a2],
        });
    }
    let a2 = side(2);
    if a0.sign == -s && a2.sign == s {
        return Some(Exit {
            i: 2,
            apex_sides: [a2, a0],
        });
    }
    if a2.sign != -s {
        return None;
    }
    let a1 = side(1);
    (a1.sign == s).then_some(Exit {
        i: 1,
        apex_sides: [a1, a2],
    })
}

/// The local face of a tet (corners `nodes`) entered by `entry_face` that is opposite its
/// corner `node`, one of the entry face's: the corner holding it other than the apex (a tet
/// that repeats the node holds it also as the apex, in the entry face's slot). None if no
/// other corner holds it (face links that do not match the tets).
#[inline(always)]
fn face_opposite(nodes: [u32; 4], entry_face: u8, node: u32) -> Option<u8> {
    let held = (0..4).fold(0u8, |bits, k| bits | u8::from(nodes[k] == node) << k)
        & !(1 << (entry_face & 3));
    (held != 0).then(|| held.trailing_zeros() as u8)
}

/// Where the line passes through a positive tet: the face it enters by, as a gate, and
/// where it leaves.
#[derive(Debug, Clone, Copy)]
struct TetCrossing {
    entry_face: u8,
    gate: Gate,
    t_out: f64,
    v_out: f64,
}

impl TetCrossing {
    fn t_in(&self) -> f64 {
        self.gate.crossing.t
    }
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
            gate: Gate::NONE,
        };
        if t_min <= t_max {
            walk.state = walk.start(t_min, tet);
        }
        walk
    }
}

#[derive(Debug, Clone, Copy)]
enum State {
    /// In tet `tet`, entered through its face `entry_face` (the walk's gate), at t with
    /// value v.
    Inside {
        tet: u32,
        entry_face: u8,
        t: f64,
        v: f64,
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
    /// The face the walk entered its tet by, while it is inside.
    gate: Gate,
}

impl Walk<'_> {
    /// Times the walk found no exit face and had to locate itself again (never happens with
    /// exact predicates on a valid mesh; counted so tests and reports can show it).
    pub fn recoveries(&self) -> usize {
        self.recoveries
    }

    #[inline(always)]
    fn corner(&self, node: u32) -> Corner {
        let i = node as usize;
        Corner::new(
            &self.line,
            node,
            self.walker.mesh.nodes()[i],
            self.walker.values[i],
        )
    }

    /// Entry and exit of the line through a positive tet, if it crosses it: the faces of
    /// sign -1 and +1 (the first of each), from the sides of its six edges.
    fn tet_crossing(&self, t: u32) -> Option<TetCrossing> {
        let corners = self.walker.mesh.tet(t).map(|node| self.corner(node));
        // sides[a][b]: the side of the edge from corner a to corner b (the diagonal unused).
        let mut sides = [[Side::TIE; 4]; 4];
        for (a, b) in EDGES {
            let side = self.line.side_of(&corners[a].point, &corners[b].point);
            sides[a][b] = side;
            sides[b][a] = side.reversed();
        }
        let face_sides = |f: u8| {
            let [a, b, c] = FACE_VERTICES[f as usize];
            [sides[a][b], sides[b][c], sides[c][a]]
        };
        let face_corners = |f: u8| FACE_VERTICES[f as usize].map(|k| corners[k]);
        let sign = |f: u8| crossing_sign(face_sides(f));
        let entry_face = (0..4u8).find(|&f| sign(f) == -1)?;
        let exit_face = (0..4u8).find(|&f| sign(f) == 1)?;
        let gate = Gate::new(face_corners(entry_face), face_sides(entry_face), &self.line)?;
        let exit_sides = face_sides(exit_face).map(|s| s.value);
        let exit = FacePoint::of_face(&face_corners(exit_face), 1, exit_sides, &self.line);
        Some(TetCrossing {
            entry_face,
            gate,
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
        let scale = self.walker.mesh.bounds().diagonal().length() / self.line.speed();
        let tolerance = 1e-9 * (t_min.abs() + scale);
        let qualifies =
            |c: &TetCrossing| c.t_in() <= t_min + tolerance && c.t_out >= t_min - tolerance;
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

    fn inside_at(&mut self, tet: u32, c: TetCrossing, t: f64) -> State {
        self.gate = c.gate;
        State::Inside {
            tet,
            entry_face: c.entry_face,
            t,
            v: lerp_value(c.t_in(), c.gate.crossing.v, c.t_out, c.v_out, t),
        }
    }

    /// Inside the tet of a boundary face the line enters by, at t no earlier than t_floor.
    fn enter(&mut self, entry: Entry, t_floor: f64) -> State {
        self.recent_entries = [Some(entry.face), self.recent_entries[0]];
        let corners = self
            .walker
            .mesh
            .face_nodes(entry.face)
            .map(|node| self.corner(node));
        let Some(gate) = Gate::new(corners, entry.sides, &self.line) else {
            // Not reached: the boundary's test found these sides crossing. Were it reached,
            // the walk would look for the next entry from t_floor.
            return State::Outside { t: t_floor };
        };
        self.gate = gate;
        // The segment starts where its gate is crossed, with that crossing's value (the
        // entry's t, which chose the face, is the same point).
        State::Inside {
            tet: entry.face.tet,
            entry_face: entry.face.face,
            t: gate.crossing.t.max(t_floor),
            v: gate.crossing.v,
        }
    }

    /// After a step that found no way on: located again at t, or outside if the location
    /// gives the same tet back.
    fn recover(&mut self, tet: u32, t: f64) {
        self.recoveries += 1;
        self.state = self.start(t, None);
        if let State::Inside { tet: again, .. } = self.state {
            if again == tet {
                self.state = State::Outside { t };
            }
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
                    t,
                    v,
                } => {
                    self.steps += 1;
                    if self.steps > self.step_limit {
                        self.recoveries += 1;
                        self.state = State::Done;
                        continue;
                    }
                    let mesh = self.walker.mesh;
                    mesh.prefetch_neighbours(tet, entry_face, self.walker.values);
                    let nodes = mesh.tet(tet);
                    debug_assert!(
                        {
                            let mut face = mesh.face_nodes(FaceRef {
                                tet,
                                face: entry_face,
                            });
                            let mut gate = self.gate.corners.map(|c| c.point.node);
                            face.sort_unstable();
                            gate.sort_unstable();
                            face == gate
                        },
                        "the gate is not tet {tet}'s face {entry_face}"
                    );
                    let apex = self.corner(nodes[usize::from(entry_face & 3)]);
                    let Some(exit) = self.gate.exit(&apex, &self.line) else {
                        self.recover(tet, t);
                        continue;
                    };
                    let left_behind = self.gate.corners[NEXT[NEXT[exit.i]]].point.node;
                    let Some(face) = face_opposite(nodes, entry_face, left_behind) else {
                        self.recover(tet, t);
                        continue;
                    };
                    let exit_face = FaceRef { tet, face };
                    let entering = self.gate.crossing;
                    let k = self.gate.advance(apex, &exit, &self.line);
                    let leaving = self.gate.crossing;
                    let (t_out, v_out) = (leaving.t.max(t), leaving.v);
                    // The tet's corners as the gate now holds them, and the one left behind:
                    // the entry point has weight 0 on the apex (now in slot k), the exit
                    // point on the corner left behind.
                    let mut entry_weights = [
                        entering.weights[0],
                        entering.weights[1],
                        entering.weights[2],
                        entering.weights[k],
                    ];
                    entry_weights[k] = 0.0;
                    let [a, b, c] = self.gate.corners.map(|corner| corner.point.node);
                    let [wa, wb, wc] = leaving.weights;
                    let corners = Some(SegmentCorners {
                        nodes: [a, b, c, left_behind],
                        t: [entering.t, leaving.t],
                        weights: [entry_weights, [wa, wb, wc, 0.0]],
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
                        self.state = match mesh.neighbour(exit_face) {
                            Some(next) => State::Inside {
                                tet: next.tet,
                                entry_face: next.face,
                                t: t_out,
                                v: v_out,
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
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    use super::*;
    use crate::geometry::Bounds;

    /// The line's sides of the face (a, b, c), in that order: a -> b, b -> c, c -> a.
    fn sides_of(line: &Line, [a, b, c]: [&Corner; 3]) -> [Side; 3] {
        [
            line.side_of(&a.point, &b.point),
            line.side_of(&b.point, &c.point),
            line.side_of(&c.point, &a.point),
        ]
    }

    /// For every sense and every signs of the apex's three sides (-1, 0, +1, consistent with
    /// a line or not), the step's rule asks for each side at most once and answers as the
    /// three tests made in full, the first match taken; where it answers, the two sides of
    /// the face left by are the ones given.
    #[test]
    fn the_exit_rule_on_demand_answers_as_all_three_tests_for_any_signs() {
        let mut answered = 0;
        for sense in [-1i8, 1] {
            for code in 0..27 {
                let signs: [i8; 3] = [code % 3, code / 3 % 3, code / 9].map(|d| d as i8 - 1);
                let given = signs.map(|sign| Side {
                    sign,
                    value: f64::from(sign) * 0.75,
                });
                let expected = (0..3).find(|&i| signs[i] == sense && signs[NEXT[i]] == -sense);
                let mut asked = [0; 3];
                let exit = exit_by_sides(sense, |j| {
                    asked[j] += 1;
                    given[j]
                });
                assert!(asked.iter().all(|&n| n <= 1), "{signs:?}: asked {asked:?}");
                assert_eq!(
                    exit.map(|e| e.i),
                    expected,
                    "sense {sense}, signs {signs:?}"
                );
                if let Some(exit) = exit {
                    assert_eq!(
                        exit.apex_sides,
                        [given[exit.i], given[NEXT[exit.i]]],
                        "{signs:?}"
                    );
                    assert!(asked.iter().sum::<i32>() >= 2);
                    answered += 1;
                }
            }
        }
        // Of the 27 sign triples, 9 fit a face for each sense: each face fixes two signs and
        // leaves the third free, and no triple fits two faces.
        assert_eq!(answered, 2 * 9, "answered {answered}");
    }

    /// Tets of every kind a walk meets: positive, flat with the fourth corner inside and
    /// outside the others' triangle (exactly coplanar: integer coordinates), and repeating a
    /// node; corners as nodes 0..4 (a repeated node keeps its index).
    fn tets() -> Vec<([u32; 4], [DVec3; 4])> {
        let p = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
        vec![
            (
                [0, 1, 2, 3],
                [p(0., 0., 0.), p(1., 0., 0.), p(0., 1., 0.), p(0., 0., 1.)],
            ),
            (
                [3, 0, 2, 1],
                [
                    p(0.2, 0.1, 3.),
                    p(4., 0.3, 0.),
                    p(0., 4., 1.),
                    p(1., 1., 5.),
                ],
            ),
            (
                [0, 1, 2, 3],
                [p(0., 0., 0.), p(4., 0., 0.), p(0., 4., 0.), p(1., 1., 0.)],
            ),
            (
                [0, 1, 2, 3],
                [p(0., 0., 0.), p(4., 0., 0.), p(0., 4., 0.), p(5., 5., 0.)],
            ),
            (
                [0, 1, 2, 1],
                [p(0., 0., 0.), p(1., 0., 0.), p(0., 1., 0.), p(1., 0., 0.)],
            ),
            (
                [2, 0, 2, 1],
                [p(0., 1., 0.), p(0., 0., 0.), p(0., 1., 0.), p(1., 0., 3.)],
            ),
        ]
    }

    /// Entered by any face it crosses, with the gate in the face's listed order, a tet is left
    /// by the face the signs of all four listed faces give (the one face but the entry whose
    /// sign is the entry's negated), for lines in general position and through corners and
    /// edges (exact ties, broken by the perturbation); and the gate passed on equals, bit for
    /// bit, the gate made afresh of that face in the order it holds it.
    #[test]
    fn the_gate_rule_leaves_by_the_face_that_all_four_faces_signs_give() {
        let mut rng = StdRng::seed_from_u64(11);
        let mut checked = 0;
        for (nodes, points) in tets() {
            let bounds = Bounds::from_points(&points);
            for case in 0..4000 {
                let w: [f64; 4] = std::array::from_fn(|_| rng.random_range(0.0..1.0));
                let total: f64 = w.iter().sum();
                let inside: DVec3 = (0..4).map(|k| w[k] / total * points[k]).sum();
                // A quarter of the lines through a corner, a quarter through an edge's middle.
                let through = match case % 4 {
                    0 => points[case / 4 % 4],
                    1 => 0.5 * (points[case / 4 % 4] + points[(case / 4 + 1) % 4]),
                    _ => inside,
                };
                let direction = DVec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                let origin = through - 10.0 * direction;
                let line = Line::new(origin, direction, &bounds);
                let corners: [Corner; 4] =
                    std::array::from_fn(|k| Corner::new(&line, nodes[k], points[k], k as f64));
                let listed = |f: usize| {
                    let [a, b, c] = FACE_VERTICES[f].map(|k| &corners[k]);
                    sides_of(&line, [a, b, c])
                };
                for f in 0..4 {
                    let Some(gate) =
                        Gate::new(FACE_VERTICES[f].map(|k| corners[k]), listed(f), &line)
                    else {
                        continue;
                    };
                    let expected: Vec<usize> = (0..4)
                        .filter(|&g| g != f && crossing_sign(listed(g)) == -gate.sense)
                        .collect();
                    assert_eq!(expected.len(), 1, "{nodes:?} face {f}: {expected:?}");
                    let exit = gate.exit(&corners[f], &line).expect("an exit");
                    let left_behind = gate.corners[NEXT[NEXT[exit.i]]].point.node;
                    let face = face_opposite(nodes, f as u8, left_behind);
                    assert_eq!(face, Some(expected[0] as u8), "{nodes:?} entered by {f}");

                    let mut passed = gate;
                    let k = passed.advance(corners[f], &exit, &line);
                    assert_eq!(passed.corners[k].point.node, nodes[f], "the apex's slot");
                    let held = passed.corners;
                    let fresh =
                        Gate::new(held, sides_of(&line, [&held[0], &held[1], &held[2]]), &line)
                            .expect("the face left by is crossed");
                    assert_eq!(fresh.sense, gate.sense);
                    let bits = |g: &Gate| {
                        (
                            g.sides.map(f64::to_bits),
                            g.corners.map(|c| c.point.node),
                            [g.crossing.t, g.crossing.v].map(f64::to_bits),
                            g.crossing.weights.map(f64::to_bits),
                        )
                    };
                    assert_eq!(bits(&passed), bits(&fresh));
                    checked += 1;
                }
            }
        }
        assert!(checked > 20_000, "{checked} entries checked");
    }
}

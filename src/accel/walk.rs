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
use super::line::{Line, Side, crossing, crossing_sign};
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
}

impl Segment {
    /// The value at parameter t (linear along the segment).
    pub fn value_at(&self, t: f64) -> f64 {
        lerp_value(self.t_in, self.v_in, self.t_out, self.v_out, t)
    }
}

fn lerp_value(t0: f64, v0: f64, t1: f64, v1: f64, t: f64) -> f64 {
    if t1 > t0 {
        let s = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        v0 + s * (v1 - v0)
    } else {
        v0
    }
}

/// Local vertex pairs of the six edges of a tet.
const EDGES: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];

/// The local edge joining local vertices i and j, and whether it runs j -> i.
const fn edge_between(i: usize, j: usize) -> (usize, bool) {
    let mut e = 0;
    while e < 6 {
        if EDGES[e].0 == i && EDGES[e].1 == j {
            return (e, false);
        }
        if EDGES[e].0 == j && EDGES[e].1 == i {
            return (e, true);
        }
        e += 1;
    }
    panic!("not an edge");
}

/// For each face, its three directed edges (a -> b, b -> c, c -> a) as local edges.
const FACE_EDGES: [[(usize, bool); 3]; 4] = {
    let mut table = [[(0, false); 3]; 4];
    let mut f = 0;
    while f < 4 {
        let v = FACE_VERTICES[f];
        table[f] = [
            edge_between(v[0], v[1]),
            edge_between(v[1], v[2]),
            edge_between(v[2], v[0]),
        ];
        f += 1;
    }
    table
};

/// The line's sides of a tet's six edges, read per face.
struct FaceCrossings([Side; 6]);

impl FaceCrossings {
    fn face_sides(&self, f: u8) -> [Side; 3] {
        FACE_EDGES[f as usize].map(|(e, reversed)| {
            if reversed {
                self.0[e].reversed()
            } else {
                self.0[e]
            }
        })
    }

    /// The common sign of face f's three sides, 0 if the line does not cross it.
    fn sign(&self, f: u8) -> i8 {
        crossing_sign(self.face_sides(f))
    }

    /// The barycentric weights of the crossing point of a face the line crosses.
    fn weights(&self, f: u8) -> [f64; 3] {
        crossing(self.face_sides(f)).map_or([1.0, 0.0, 0.0], |(_, w)| w)
    }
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

/// Everything a walk needs: the mesh, the node values and the mesh's index.
#[derive(Clone, Copy)]
pub struct TetWalker<'a> {
    pub mesh: &'a TetMesh,
    pub values: &'a [f64],
    pub index: &'a MeshIndex,
}

impl<'a> TetWalker<'a> {
    pub fn new(mesh: &'a TetMesh, values: &'a [f64], index: &'a MeshIndex) -> TetWalker<'a> {
        debug_assert_eq!(values.len(), mesh.nodes().len());
        TetWalker {
            mesh,
            values,
            index,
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
        let line = Line::new(ray.origin, ray.direction);
        let mut walk = Walk {
            walker: *self,
            line,
            t_max,
            state: State::Done,
            recent_entries: [None; 2],
            steps: 0,
            step_limit: 4 * self.mesh.tet_count() + 64,
            recoveries: 0,
            edge_cache: [(
                u64::MAX,
                Side {
                    sign: 0,
                    value: 0.0,
                },
            ); 6],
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
    /// Canonical sides (lower node index first) of the last tet's edges, keyed by node pair.
    edge_cache: [(u64, Side); 6],
}

impl Walk<'_> {
    /// Times the walk found no exit face and had to locate itself again (never happens with
    /// exact predicates on a valid mesh; counted so tests and reports can show it).
    pub fn recoveries(&self) -> usize {
        self.recoveries
    }

    /// The line's sides of the six edges of tet t (see [`super::line`]), and how it crosses
    /// each face. Sides are pure functions of an edge, so the three edges of the face the walk
    /// came in by are taken from the previous tet's cache instead of computed again.
    fn crossings(&mut self, t: u32) -> FaceCrossings {
        let mesh = self.walker.mesh;
        let nodes = mesh.tets()[t as usize];
        let p = nodes.map(|n| mesh.nodes()[n as usize]);
        let mut cache = [(
            u64::MAX,
            Side {
                sign: 0,
                value: 0.0,
            },
        ); 6];
        let sides: [Side; 6] = std::array::from_fn(|e| {
            let (i, j) = EDGES[e];
            let (lo, hi) = if nodes[i] < nodes[j] { (i, j) } else { (j, i) };
            let key = (u64::from(nodes[lo]) << 32) | u64::from(nodes[hi]);
            let canonical = match self.edge_cache.iter().find(|c| c.0 == key) {
                Some(&(_, side)) => side,
                None => self.line.side(nodes[lo], p[lo], nodes[hi], p[hi]),
            };
            cache[e] = (key, canonical);
            if lo == i {
                canonical
            } else {
                canonical.reversed()
            }
        });
        self.edge_cache = cache;
        FaceCrossings(sides)
    }

    fn face_param(&self, face: FaceRef, weights: [f64; 3]) -> f64 {
        let mesh = self.walker.mesh;
        let points = mesh.face_nodes(face).map(|n| mesh.nodes()[n as usize]);
        self.line.param_of(weights, points)
    }

    /// Entry and exit of the line through a positive tet, if it crosses it.
    fn tet_crossing(&mut self, t: u32) -> Option<TetCrossing> {
        let faces = self.crossings(t);
        let find = |sign: i8| {
            (0..4u8)
                .find(|&f| faces.sign(f) == sign)
                .map(|f| (f, faces.weights(f)))
        };
        let (entry_face, w_in) = find(-1)?;
        let (exit_face, w_out) = find(1)?;
        let entry = FaceRef {
            tet: t,
            face: entry_face,
        };
        let exit = FaceRef {
            tet: t,
            face: exit_face,
        };
        Some(TetCrossing {
            entry_face,
            t_in: self.face_param(entry, w_in),
            v_in: self.walker.face_value(entry, w_in),
            t_out: self.face_param(exit, w_out),
            v_out: self.walker.face_value(exit, w_out),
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
        }
    }
}

impl Iterator for Walk<'_> {
    type Item = Segment;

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
                } => {
                    self.steps += 1;
                    if self.steps > self.step_limit {
                        self.recoveries += 1;
                        self.state = State::Done;
                        continue;
                    }
                    let faces = self.crossings(tet);
                    // The parity is the opposite of the sign of the face we came in by.
                    let parity = match faces.sign(entry_face) {
                        0 => parity,
                        sign => -sign,
                    };
                    let exit = (0..4u8)
                        .find(|&f| f != entry_face && faces.sign(f) == parity)
                        .map(|f| (f, faces.weights(f)));
                    let Some((exit_face, weights)) = exit else {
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
                    let t_out = self.face_param(exit, weights).max(t);
                    let v_out = self.walker.face_value(exit, weights);
                    let segment = if t_out >= self.t_max {
                        self.state = State::Done;
                        Segment {
                            tet,
                            t_in: t,
                            t_out: self.t_max,
                            v_in: v,
                            v_out: lerp_value(t, v, t_out, v_out, self.t_max),
                        }
                    } else {
                        self.state = match self.walker.mesh.neighbour(exit) {
                            Some(next) => State::Inside {
                                tet: next.tet,
                                entry_face: next.face,
                                parity,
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
                        }
                    };
                    if segment.t_out > segment.t_in {
                        return Some(segment);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_edges_run_around_each_face() {
        for f in 0..4 {
            let v = FACE_VERTICES[f];
            for k in 0..3 {
                let (e, reversed) = FACE_EDGES[f][k];
                let (a, b) = if reversed {
                    (EDGES[e].1, EDGES[e].0)
                } else {
                    EDGES[e]
                };
                assert_eq!((a, b), (v[k], v[(k + 1) % 3]));
            }
        }
    }
}

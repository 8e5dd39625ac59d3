//! The 3D Delaunay tetrahedralisation of scattered points: Bowyer–Watson incremental
//! insertion with exact predicates, in biased randomised insertion order.
//!
//! - The convex hull is closed by *ghost* tets: each hull face with the vertex at infinity
//!   ([`INFINITE`]). A ghost tet is "positive" in the sense that replacing its infinite vertex
//!   by any point strictly outside the hull face gives a positive tet.
//! - A tet conflicts with a new point p when p lies strictly inside its circumsphere
//!   ([`insphere`] > 0). A ghost conflicts when p lies strictly outside its hull face, or in
//!   the face's plane and strictly inside the face's circumcircle. The circle test is exact:
//!   the circle is the trace of the circumsphere of the finite tet behind the face on that
//!   plane, so it is that tet's in-sphere sign.
//! - The cavity (the conflicting tets, connected through faces) is replaced by the cone from
//!   p over its boundary. No cone tet is flat, ties included (a lattice is full of them):
//!   across a face between a conflicting and a non-conflicting tet, the power of p with
//!   respect to the two circumspheres differs in sign, and the difference of two sphere
//!   powers is an affine function vanishing on the face's plane, so p lies strictly on the
//!   conflicting side. The same holds for ghosts with the coplanar rule. (Debug builds
//!   check it for every cone tet.)
//! - Point location walks from the last new tet through faces that p lies beyond
//!   (visibility walk, trying the faces from one chosen by a cheap random number); in a
//!   Delaunay triangulation such a walk never returns to a tet, and with the Hilbert-sorted
//!   insertion order it is a few steps long.
//! - A point equal to an inserted vertex is merged into it and counted.

use glam::DVec3;

use crate::geometry::{insphere, orient2d, orient3d};
use crate::mesh::FACE_VERTICES;

use super::order::brio;

/// The vertex at infinity of ghost tets.
const INFINITE: u32 = u32::MAX;
/// The vertices of a tet slot that is free for reuse.
const FREE: [u32; 4] = [u32::MAX - 1; 4];

/// Why points have no tetrahedralisation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DelaunayError {
    #[error("{0} distinct points span no volume (at least 4 not in one plane are needed)")]
    TooFewPoints(usize),
    #[error("all {0} distinct points lie on one line")]
    Collinear(usize),
    #[error("all {0} distinct points lie in one plane")]
    Coplanar(usize),
    #[error("point {index} is not finite ({point})")]
    NonFinite { index: usize, point: DVec3 },
    #[error("{0} points are more than a tetrahedralisation indexes (2^30)")]
    TooManyPoints(usize),
    #[error("the tetrahedralisation needs more than 2^30 tets (after {0} points)")]
    TooManyTets(usize),
}

/// The Delaunay tetrahedralisation of a point set.
#[derive(Debug, Clone)]
pub struct Tetrahedralization {
    /// Positive tets (see [`crate::mesh`]) over indices into the input points. Points that
    /// repeat an earlier point appear in no tet.
    pub tets: Vec<[u32; 4]>,
    /// For every input point, the input point it was merged into (itself if distinct).
    pub representative: Vec<u32>,
    /// Input points merged into an earlier equal point.
    pub duplicates: usize,
    /// Faces of the convex hull.
    pub hull_faces: usize,
}

/// Tetrahedralises `points` (Delaunay, exact predicates), inserted in the BRIO order of
/// [`brio`] with a fixed seed, so the result is reproducible.
pub fn tetrahedralize(points: &[DVec3]) -> Result<Tetrahedralization, DelaunayError> {
    if points.len() > 1 << 30 {
        return Err(DelaunayError::TooManyPoints(points.len()));
    }
    if let Some(index) = points.iter().position(|p| !p.is_finite()) {
        return Err(DelaunayError::NonFinite {
            index,
            point: points[index],
        });
    }
    let order = brio(points, 0x5eed);
    let start = initial_simplex(points, &order)?;
    // The builder numbers points by insertion rank, so that points inserted one after the
    // other (near each other along the curve) lie next to each other in memory.
    let mut rank = vec![u32::MAX; points.len()];
    for (r, &i) in order.iter().enumerate() {
        rank[i as usize] = r as u32;
    }
    let ranked: Vec<DVec3> = order.iter().map(|&i| points[i as usize]).collect();
    let mut builder = Builder::new(&ranked, start.map(|i| rank[i as usize]));
    let mut representative: Vec<u32> = (0..points.len() as u32).collect();
    for (r, &i) in order.iter().enumerate() {
        if start.contains(&i) {
            continue;
        }
        if let Some(existing) = builder.insert(r as u32)? {
            representative[i as usize] = order[existing as usize];
        }
    }
    let duplicates = representative
        .iter()
        .enumerate()
        .filter(|&(i, &r)| r as usize != i)
        .count();
    let (mut tets, hull_faces) = builder.finish();
    for tet in &mut tets {
        *tet = tet.map(|r| order[r as usize]);
    }
    Ok(Tetrahedralization {
        tets,
        representative,
        duplicates,
        hull_faces,
    })
}

/// Four points of `order` that span a positive tet: the first point, the first distinct
/// from it, the first off their line, the first off their plane.
fn initial_simplex(points: &[DVec3], order: &[u32]) -> Result<[u32; 4], DelaunayError> {
    let distinct = || {
        let mut seen: Vec<DVec3> = points.to_vec();
        seen.sort_unstable_by(|a, b| a.to_array().partial_cmp(&b.to_array()).unwrap());
        seen.dedup();
        seen.len()
    };
    let p = |i: u32| points[i as usize];
    let Some(&a) = order.first() else {
        return Err(DelaunayError::TooFewPoints(0));
    };
    let Some(&b) = order.iter().find(|&&i| p(i) != p(a)) else {
        return Err(DelaunayError::TooFewPoints(distinct()));
    };
    let Some(&c) = order.iter().find(|&&i| !collinear(p(a), p(b), p(i))) else {
        return Err(if distinct() < 4 {
            DelaunayError::TooFewPoints(distinct())
        } else {
            DelaunayError::Collinear(distinct())
        });
    };
    let Some(&d) = order
        .iter()
        .find(|&&i| orient3d(p(a), p(b), p(c), p(i)) != 0.0)
    else {
        return Err(if distinct() < 4 {
            DelaunayError::TooFewPoints(distinct())
        } else {
            DelaunayError::Coplanar(distinct())
        });
    };
    Ok(if orient3d(p(a), p(b), p(c), p(d)) > 0.0 {
        [a, b, c, d]
    } else {
        [a, b, d, c]
    })
}

/// Whether three points lie on one line, exactly: their projections on all three
/// coordinate planes are collinear.
fn collinear(a: DVec3, b: DVec3, c: DVec3) -> bool {
    let xy = |p: DVec3| [p.x, p.y];
    let yz = |p: DVec3| [p.y, p.z];
    let zx = |p: DVec3| [p.z, p.x];
    orient2d(xy(a), xy(b), xy(c)) == 0.0
        && orient2d(yz(a), yz(b), yz(c)) == 0.0
        && orient2d(zx(a), zx(b), zx(c)) == 0.0
}

/// A face link `tet << 2 | face`.
type Link = u32;

/// Tet slots (finite and ghost) that a [`Link`] can address.
const MAX_SLOTS: usize = 1 << 30;

fn link(tet: u32, face: usize) -> Link {
    tet << 2 | face as u32
}

/// A new tet and the slot of its apex (the vertex shared by a fan of new tets).
#[derive(Clone, Copy)]
struct FanTet {
    tet: u32,
    apex: usize,
}

/// A cavity boundary face: the cavity tet's vertices with the face's far vertex replaced by
/// the new point, which face that is, and the tet outside it.
#[derive(Clone, Copy)]
struct ConeTet {
    vertices: [u32; 4],
    face: usize,
    outside: Link,
}

struct Builder<'a> {
    points: &'a [DVec3],
    tets: Vec<[u32; 4]>,
    links: Vec<[Link; 4]>,
    free: Vec<u32>,
    /// Per tet: `2 epoch` when in the current cavity, `2 epoch + 1` when tested and not.
    stamp: Vec<u32>,
    epoch: u32,
    last: u32,
    random: u32,
    cavity: Vec<u32>,
    stack: Vec<u32>,
    cone: Vec<ConeTet>,
    fan: Vec<FanTet>,
    edges: EdgeTable,
}

impl<'a> Builder<'a> {
    /// The tet `start` and the four ghosts on its faces.
    fn new(points: &'a [DVec3], start: [u32; 4]) -> Builder<'a> {
        let capacity = points.len() * 7 + 16;
        let mut builder = Builder {
            points,
            tets: Vec::with_capacity(capacity),
            links: Vec::with_capacity(capacity),
            free: Vec::new(),
            stamp: Vec::with_capacity(capacity),
            epoch: 0,
            last: 0,
            random: 0x9e37_79b9,
            cavity: Vec::new(),
            stack: Vec::new(),
            cone: Vec::new(),
            fan: Vec::new(),
            edges: EdgeTable::default(),
        };
        let first = builder.allocate(start);
        for (f, face) in FACE_VERTICES.iter().enumerate() {
            let ghost =
                builder.allocate([start[face[0]], start[face[1]], start[face[2]], INFINITE]);
            builder.links[first as usize][f] = link(ghost, 3);
            builder.links[ghost as usize][3] = link(first, f);
            builder.fan.push(FanTet {
                tet: ghost,
                apex: 3,
            });
        }
        builder.link_fan();
        builder
    }

    fn allocate(&mut self, vertices: [u32; 4]) -> u32 {
        if let Some(t) = self.free.pop() {
            self.tets[t as usize] = vertices;
            t
        } else {
            self.tets.push(vertices);
            self.links.push([u32::MAX; 4]);
            self.stamp.push(0);
            (self.tets.len() - 1) as u32
        }
    }

    fn point(&self, v: u32) -> DVec3 {
        self.points[v as usize]
    }

    /// The orientation of four finite vertices ([`orient3d`]).
    fn orient(&self, v: [u32; 4]) -> f64 {
        orient3d(
            self.point(v[0]),
            self.point(v[1]),
            self.point(v[2]),
            self.point(v[3]),
        )
    }

    /// Inserts point `p` (a rank); returns the vertex it repeats, if it does.
    fn insert(&mut self, p: u32) -> Result<Option<u32>, DelaunayError> {
        let start = self.locate(p);
        let vertices = self.tets[start as usize];
        if let Some(&same) = vertices
            .iter()
            .find(|&&v| v != INFINITE && self.point(v) == self.point(p))
        {
            return Ok(Some(same));
        }
        self.epoch += 1;
        self.grow_cavity(start, p);
        self.cone_faces(p);
        let growth = self.cone.len().saturating_sub(self.cavity.len());
        if self.tets.len() - self.free.len() + growth > MAX_SLOTS {
            return Err(DelaunayError::TooManyTets(p as usize));
        }
        self.fill_cavity();
        Ok(None)
    }

    /// The tet where the walk towards p stops: a finite tet containing p, or a ghost whose
    /// hull face p lies strictly beyond.
    fn locate(&mut self, p: u32) -> u32 {
        let q = self.point(p);
        let mut t = self.last;
        if let Some(k) = self.tets[t as usize].iter().position(|&v| v == INFINITE) {
            t = self.links[t as usize][k] >> 2;
        }
        'walk: loop {
            let v = self.tets[t as usize];
            if v.contains(&INFINITE) {
                return t;
            }
            self.random ^= self.random << 13;
            self.random ^= self.random >> 17;
            self.random ^= self.random << 5;
            let first = (self.random & 3) as usize;
            for k in 0..4 {
                let f = (first + k) & 3;
                let mut w = v.map(|i| self.point(i));
                w[f] = q;
                if orient3d(w[0], w[1], w[2], w[3]) < 0.0 {
                    t = self.links[t as usize][f] >> 2;
                    continue 'walk;
                }
            }
            return t;
        }
    }

    /// Whether tet t conflicts with p (see the module doc).
    fn conflicts(&self, t: u32, p: u32) -> bool {
        let v = self.tets[t as usize];
        match v.iter().position(|&i| i == INFINITE) {
            None => {
                let [a, b, c, d] = v.map(|i| self.point(i));
                insphere(a, b, c, d, self.point(p)) > 0.0
            }
            Some(k) => {
                let mut w = v;
                w[k] = p;
                let side = self.orient(w);
                if side != 0.0 {
                    return side > 0.0;
                }
                let behind = self.links[t as usize][k] >> 2;
                let [a, b, c, d] = self.tets[behind as usize].map(|i| self.point(i));
                insphere(a, b, c, d, self.point(p)) > 0.0
            }
        }
    }

    /// The conflict region of p, grown through faces from tet `start`.
    fn grow_cavity(&mut self, start: u32, p: u32) {
        self.cavity.clear();
        self.stack.clear();
        self.stamp[start as usize] = 2 * self.epoch;
        self.cavity.push(start);
        self.stack.push(start);
        self.expand(p);
    }

    /// Takes in every conflicting tet reachable from the tets on the stack.
    fn expand(&mut self, p: u32) {
        let inside = 2 * self.epoch;
        while let Some(t) = self.stack.pop() {
            for f in 0..4 {
                let n = self.links[t as usize][f] >> 2;
                let mark = self.stamp[n as usize];
                if mark == inside || mark == inside + 1 {
                    continue;
                }
                if self.conflicts(n, p) {
                    self.stamp[n as usize] = inside;
                    self.cavity.push(n);
                    self.stack.push(n);
                } else {
                    self.stamp[n as usize] = inside + 1;
                }
            }
        }
    }

    /// Collects the cone over the cavity boundary into `self.cone`.
    fn cone_faces(&mut self, p: u32) {
        let inside = 2 * self.epoch;
        self.cone.clear();
        for &t in &self.cavity {
            for f in 0..4 {
                let outside = self.links[t as usize][f];
                if self.stamp[(outside >> 2) as usize] == inside {
                    continue;
                }
                let mut vertices = self.tets[t as usize];
                vertices[f] = p;
                self.cone.push(ConeTet {
                    vertices,
                    face: f,
                    outside,
                });
            }
        }
        debug_assert!(
            self.cone.iter().all(|c| !self.is_flat(c.vertices)),
            "a flat cone tet (see the module doc)"
        );
    }

    /// A finite tet of zero or negative volume, or a ghost whose finite face is a line.
    fn is_flat(&self, v: [u32; 4]) -> bool {
        match v.iter().position(|&i| i == INFINITE) {
            None => self.orient(v) <= 0.0,
            Some(k) => {
                let [a, b, c] = [1, 2, 3].map(|s| self.point(v[(k + s) & 3]));
                collinear(a, b, c)
            }
        }
    }

    /// Replaces the cavity by the cone from p over its boundary.
    fn fill_cavity(&mut self) {
        for i in 0..self.cavity.len() {
            let t = self.cavity[i];
            self.tets[t as usize] = FREE;
            self.free.push(t);
        }
        self.fan.clear();
        for i in 0..self.cone.len() {
            let cone = self.cone[i];
            let t = self.allocate(cone.vertices);
            self.stamp[t as usize] = 0;
            self.links[t as usize][cone.face] = cone.outside;
            self.links[(cone.outside >> 2) as usize][(cone.outside & 3) as usize] =
                link(t, cone.face);
            self.fan.push(FanTet {
                tet: t,
                apex: cone.face,
            });
            if !cone.vertices.contains(&INFINITE) {
                self.last = t;
            }
        }
        self.link_fan();
    }

    /// Links the faces through the apex of the tets in `self.fan` to each other: the face
    /// opposite slot j of a fan tet contains the apex and the edge of the two other slots,
    /// and exactly two fan tets share each such edge.
    fn link_fan(&mut self) {
        self.edges.reset(self.fan.len() * 3);
        for i in 0..self.fan.len() {
            let FanTet { tet, apex } = self.fan[i];
            let v = self.tets[tet as usize];
            for j in (0..4).filter(|&j| j != apex) {
                let mut others = (0..4).filter(|&s| s != apex && s != j).map(|s| v[s]);
                let (a, b) = (others.next().unwrap(), others.next().unwrap());
                let key = u64::from(a.min(b)) << 32 | u64::from(a.max(b));
                if let Some(other) = self.edges.take_or_insert(key, link(tet, j)) {
                    self.links[tet as usize][j] = other;
                    self.links[(other >> 2) as usize][(other & 3) as usize] = link(tet, j);
                }
            }
        }
    }

    /// The finite tets and the number of hull faces.
    fn finish(self) -> (Vec<[u32; 4]>, usize) {
        let mut tets = Vec::with_capacity(self.tets.len());
        let mut hull_faces = 0;
        for v in self.tets {
            if v == FREE {
                continue;
            }
            if v.contains(&INFINITE) {
                hull_faces += 1;
            } else {
                tets.push(v);
            }
        }
        (tets, hull_faces)
    }
}

/// Open-addressing table from an edge key to the first face link seen with it; each key is
/// inserted at most twice (then taken out).
#[derive(Default)]
struct EdgeTable {
    keys: Vec<u64>,
    values: Vec<Link>,
    mask: usize,
    /// 64 - log2(table size): the multiplicative hash's top bits index the table.
    shift: u32,
}

impl EdgeTable {
    const EMPTY: u64 = u64::MAX;

    fn reset(&mut self, entries: usize) {
        let size = (entries * 2).next_power_of_two().max(16);
        if self.keys.len() < size || self.keys.len() > 4 * size {
            self.keys = vec![Self::EMPTY; size];
            self.values = vec![0; size];
        } else {
            self.keys.fill(Self::EMPTY);
        }
        self.mask = self.keys.len() - 1;
        self.shift = 64 - self.keys.len().trailing_zeros();
    }

    /// The value stored under `key`, removed; or None after storing `value` under it.
    fn take_or_insert(&mut self, key: u64, value: Link) -> Option<Link> {
        let mut slot = (key.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> self.shift) as usize;
        loop {
            let k = self.keys[slot];
            if k == key {
                // A tombstone that no probe sequence of another key can stop at wrongly.
                self.keys[slot] = u64::MAX - 1;
                return Some(self.values[slot]);
            }
            if k == Self::EMPTY {
                self.keys[slot] = key;
                self.values[slot] = value;
                return None;
            }
            slot = (slot + 1) & self.mask;
        }
    }
}

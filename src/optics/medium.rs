//! The medium the passes trace through: coefficients, and the [`Medium`] interface (walk a
//! ray into segments along which the field value is linear; bounds; a fingerprint), so that
//! the tet field and, later, a voxel grid share one tracer.

use std::ops::ControlFlow;

use glam::DVec3;

use super::clip::ClipRegion;
use super::pieces;
use crate::accel::{MeshIndex, Ray, Segment, TetWalker};
use crate::colour::Rgb;
use crate::field::{NodalField, ParentCells, Transfer};
use crate::geometry::Bounds;
use crate::hash::Fnv1a;
use crate::mesh::TetMesh;

/// Coefficients at relative density 1 (1/m): sigma_s = sigma rho, sigma_a,c = kappa_c rho.
/// Absorption may differ by channel (`--kappa KR:KG:KB`): `kappa` is the smallest channel's,
/// the one flights are sampled with (sigma_t = sigma + kappa), and `extra_kappa` what each
/// channel absorbs beyond it (>= 0), carried as a weight exp(-extra_c int rho ds); grey
/// absorption has extra_kappa = 0.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Coefficients {
    pub sigma: f64,
    pub kappa: f64,
    pub extra_kappa: Rgb,
}

impl Coefficients {
    /// Grey absorption.
    pub fn grey(sigma: f64, kappa: f64) -> Coefficients {
        Coefficients {
            sigma,
            kappa,
            extra_kappa: Rgb::BLACK,
        }
    }

    /// Absorption per channel: the smallest channel samples, the rest is extra.
    pub fn new(sigma: f64, kappa: Rgb) -> Coefficients {
        let least = kappa.min();
        Coefficients {
            sigma,
            kappa: least,
            extra_kappa: kappa.map(|k| k - least),
        }
    }

    /// Whether every channel absorbs alike.
    pub fn is_grey(&self) -> bool {
        self.extra_kappa == Rgb::BLACK
    }

    /// kappa per channel.
    pub fn kappa_rgb(&self) -> Rgb {
        Rgb::grey(self.kappa) + self.extra_kappa
    }

    /// sigma + kappa_c per channel.
    pub fn sigma_t_rgb(&self) -> Rgb {
        Rgb::grey(self.sigma_t()) + self.extra_kappa
    }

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

    /// tau = sigma_t int rho ds over the segment [t_min, t_max] of `ray`, exactly (rho is
    /// linear on every walked segment); the walk stops once tau exceeds `limit` (the value
    /// returned is then only known to exceed it). `hint`: a cell known to hold the point at
    /// t_min. By default [`optical_depth_by_walk`]; a medium may give the same bits without a
    /// call per segment.
    fn optical_depth(
        &self,
        sigma_t: f64,
        ray: Ray,
        span: (f64, f64),
        hint: Option<u32>,
        limit: f64,
    ) -> f64 {
        optical_depth_by_walk(self, sigma_t, ray, span, hint, limit)
    }

    /// The segments of a whole flight, `ray` within [0, t_max], into `segments` (cleared
    /// first), and its optical depth; the passes then sample a collision in them without
    /// walking again (`pass::flight::collide_in`). The segments keep no corner weights: a
    /// flight needs only their parameters, values and cells, and the copy into the record
    /// then writes a third of the bytes. `hint`: a cell known to hold the ray's origin. By
    /// default [`record_flight_by_walk`]; a medium may give the same without a call per
    /// segment.
    fn record_flight(
        &self,
        sigma_t: f64,
        ray: Ray,
        t_max: f64,
        hint: Option<u32>,
        segments: &mut Vec<Segment>,
    ) -> f64 {
        record_flight_by_walk(self, sigma_t, ray, t_max, hint, segments)
    }

    /// Identifies geometry, values and transfer (saved illumination must match it).
    fn fingerprint(&self) -> u64;

    /// The nodes that the cells use (None for a node no cell uses): where attributes live
    /// that are interpolated like the value (see [`Medium::node_weights`]).
    fn node_sites(&self) -> Vec<Option<NodeSite>>;

    /// The nodes of `cell` and their weights at p (in the cell), so that an attribute a given
    /// at the nodes interpolates to sum w_i a_i (barycentric in a tet, as the value is in a
    /// tet that has no parent cell; attributes stay barycentric in a parent's tets too).
    fn node_weights(&self, cell: u32, p: DVec3) -> NodeWeights;

    /// Every cell's centre, by cell index, where the node shadows test their interpolation
    /// (`pass::node_shadows`). By default none: a voxel grid's trilinear shadows are not
    /// tested.
    fn cell_centres(&self) -> Vec<DVec3> {
        Vec::new()
    }
}

/// The optical depth of one walked segment of a ray whose direction has length `speed`:
///   sigma_t (t_out - t_in) |d| mean_density(v_in, v_out),
/// exact since v is linear along it. Every sum of a ray's depth adds these in the walk's
/// order, so the sums agree bit for bit however the segments reach them.
#[inline]
fn segment_depth(s: &Segment, sigma_t: f64, speed: f64, transfer: &Transfer) -> f64 {
    sigma_t * (s.t_out - s.t_in) * speed * transfer.mean_density(s.v_in, s.v_out)
}

/// The visitor that adds each segment's [`segment_depth`] to `tau`, in the walk's order,
/// and stops the walk once tau exceeds `limit`.
fn summing_depth<'a>(
    sigma_t: f64,
    ray: &Ray,
    transfer: &'a Transfer,
    limit: f64,
    tau: &'a mut f64,
) -> impl FnMut(&Segment) -> ControlFlow<()> + 'a {
    let speed = ray.speed();
    move |s| {
        *tau += segment_depth(s, sigma_t, speed, transfer);
        if *tau > limit {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// The visitor that records a flight into `segments` (cleared first): each segment without
/// its corners, its depth added to `tau` by [`summing_depth`] (with no limit).
fn recording_flight<'a>(
    sigma_t: f64,
    ray: &Ray,
    transfer: &'a Transfer,
    tau: &'a mut f64,
    segments: &'a mut Vec<Segment>,
) -> impl FnMut(&Segment) -> ControlFlow<()> + 'a {
    segments.clear();
    let mut sum = summing_depth(sigma_t, ray, transfer, f64::INFINITY, tau);
    move |s| {
        segments.push(Segment {
            corners: None,
            ..*s
        });
        sum(s)
    }
}

/// [`Medium::optical_depth`] as the sum over the segments [`Medium::walk`] visits of their
/// depths, sigma_t (t_out - t_in) |d| mean_density(v_in, v_out).
pub fn optical_depth_by_walk<M: Medium + ?Sized>(
    medium: &M,
    sigma_t: f64,
    ray: Ray,
    (t_min, t_max): (f64, f64),
    hint: Option<u32>,
    limit: f64,
) -> f64 {
    let transfer = medium.transfer();
    let mut tau = 0.0;
    medium.walk(
        ray,
        t_min,
        t_max,
        hint,
        &mut summing_depth(sigma_t, &ray, transfer, limit, &mut tau),
    );
    tau
}

/// [`Medium::record_flight`] from the segments [`Medium::walk`] visits, each pushed without
/// its corners, with tau summed as in [`optical_depth_by_walk`].
pub fn record_flight_by_walk<M: Medium + ?Sized>(
    medium: &M,
    sigma_t: f64,
    ray: Ray,
    t_max: f64,
    hint: Option<u32>,
    segments: &mut Vec<Segment>,
) -> f64 {
    let transfer = medium.transfer();
    let mut tau = 0.0;
    medium.walk(
        ray,
        0.0,
        t_max,
        hint,
        &mut recording_flight(sigma_t, &ray, transfer, &mut tau, segments),
    );
    tau
}

/// A node, and one cell that uses it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeSite {
    pub position: DVec3,
    pub cell: u32,
    /// The centroid of that cell: a ray that must see the node as a point of the cell (the
    /// limit from inside, also on the boundary and for rays along a face) starts a tiny step
    /// from the node toward it.
    pub inside: DVec3,
}

impl NodeSite {
    /// The node moved by 1e-9 of the way toward the cell's centroid: inside the cell.
    pub fn start(&self) -> DVec3 {
        self.position + 1e-9 * (self.inside - self.position)
    }
}

/// Up to eight (node, weight) pairs whose weights sum to 1.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NodeWeights {
    pub count: usize,
    pub nodes: [u32; 8],
    pub weights: [f64; 8],
}

impl NodeWeights {
    /// A tet's four corners with their weights.
    #[inline]
    pub fn of_tet(nodes: [u32; 4], weights: [f64; 4]) -> NodeWeights {
        let mut out = NodeWeights {
            count: 4,
            ..Default::default()
        };
        out.nodes[..4].copy_from_slice(&nodes);
        out.weights[..4].copy_from_slice(&weights);
        out
    }

    /// The weights at parameter t of `segment`, the point x = ray(t) on it: from the corner
    /// weights the walk found at the tet's faces where it gave them (linear in t, no solve),
    /// else [`Medium::node_weights`] of the segment's cell at x.
    #[inline]
    pub fn on_segment(medium: &dyn Medium, segment: &Segment, t: f64, x: DVec3) -> NodeWeights {
        match &segment.corners {
            Some(corners) => NodeWeights::of_tet(corners.nodes, corners.weights_at(t)),
            None => medium.node_weights(segment.tet, x),
        }
    }

    /// The pairs.
    pub fn iter(&self) -> impl Iterator<Item = (u32, f64)> + '_ {
        (0..self.count).map(|i| (self.nodes[i], self.weights[i]))
    }
}

/// Whether the density of tet t is 0 throughout: all its values lie below the window (or
/// at lo of a proper window), or above it when the transfer cuts there. The value is linear
/// inside a tet, so its corners' values decide; a tet with a parent cell is judged by values
/// that bound the parent's function ([`crate::field::ParentCell::hull_values`]), over the
/// slightly widened cell where it is not affine (its sub-tets reach past it).
pub fn is_empty_tet(mesh: &TetMesh, field: &NodalField, transfer: &Transfer, t: u32) -> bool {
    match (
        field.cell_values(),
        field.parents().and_then(|p| p.of_tet(t)),
    ) {
        (Some(per_tet), _) => transfer.is_empty_over(&[per_tet[t as usize]]),
        (None, Some(parent)) => {
            let extended = !parent.is_affine(mesh.nodes());
            let (hull, count) = parent.hull_values(field.values(), extended);
            transfer.is_empty_over(&hull[..count])
        }
        (None, None) => transfer.is_empty_over(&mesh.tet(t).map(|n| field.value(n))),
    }
}

/// The least share of a mesh's tets that must be empty for rays to jump over them: below
/// it, building the sub-mesh of the others and its index (about as long as indexing the mesh
/// itself) costs more than the walks save, and rays walk the empty tets (rho = 0 adds
/// nothing to their depths).
pub const MIN_EMPTY_SHARE: f64 = 0.1;

/// The empty tets of a mesh ([`occupied_submesh`]).
pub struct Occupancy {
    /// How many tets have density 0 everywhere.
    pub empty: usize,
    /// The bounds of the other tets' nodes (empty where every tet is empty).
    pub occupied_bounds: Bounds,
    /// The sub-mesh of the others and the field as it sees it, where at least
    /// [`MIN_EMPTY_SHARE`] of the tets are empty.
    pub submesh: Option<(TetMesh, NodalField)>,
}

/// The tets a ray must walk: those whose density is not zero everywhere
/// ([`is_empty_tet`]), as a mesh of their own (same nodes) where enough tets are empty.
/// Rays cross the empty space between them in one jump, through the boundary BVH, as they
/// cross the holes of a mesh: exact, since rho = 0 there adds nothing.
pub fn occupied_submesh(mesh: &TetMesh, field: &NodalField, transfer: &Transfer) -> Occupancy {
    let kept: Vec<u32> = (0..mesh.tet_count() as u32)
        .filter(|&t| !is_empty_tet(mesh, field, transfer, t))
        .collect();
    let empty = mesh.tet_count() - kept.len();
    let occupied_bounds = Bounds::from_points(
        kept.iter()
            .flat_map(|&t| mesh.tet(t))
            .map(|n| &mesh.nodes()[n as usize]),
    );
    if empty == 0 || (empty as f64) < MIN_EMPTY_SHARE * mesh.tet_count() as f64 {
        return Occupancy {
            empty,
            occupied_bounds,
            submesh: None,
        };
    }
    let tets = kept.iter().map(|&t| mesh.tet(t)).collect();
    let submesh =
        TetMesh::new(mesh.nodes().to_vec(), tets).expect("a subset of a valid mesh is valid");
    Occupancy {
        empty,
        occupied_bounds,
        submesh: Some((submesh, field.on_tets(&kept))),
    }
}

/// The tetrahedral field as a medium. In a tet split from a cell the value is the cell's
/// own function ([`crate::field::parent`]); rays follow it in linear pieces through the
/// cubic that four of its points along the segment give ([`super::pieces`]).
pub struct TetMedium<'a> {
    walker: TetWalker<'a>,
    parents: Option<&'a ParentCells>,
    transfer: Transfer,
    /// The error allowed in the value along pieces of a parent cell's function.
    tolerance: f64,
    /// The field (for its fingerprint, computed when asked for).
    field: &'a NodalField,
    /// Where the haze is kept (None: everywhere).
    clip: Option<&'a ClipRegion>,
}

impl<'a> TetMedium<'a> {
    /// The medium of `field` on `mesh` through `transfer` (cheap: it refers to them).
    pub fn new(
        mesh: &'a TetMesh,
        field: &'a NodalField,
        index: &'a MeshIndex,
        transfer: Transfer,
    ) -> TetMedium<'a> {
        let walker = TetWalker::new(mesh, field.values(), index);
        TetMedium {
            walker: match field.cell_values() {
                Some(per_tet) => walker.constant_per_tet(per_tet),
                None => walker,
            },
            parents: field.parents(),
            tolerance: pieces::tolerance(transfer.window(), field.range()),
            transfer,
            field,
            clip: None,
        }
    }

    /// The same medium kept inside `clip` (0 outside).
    pub fn with_clip(mut self, clip: Option<&'a ClipRegion>) -> TetMedium<'a> {
        self.clip = clip;
        self
    }

    /// FNV-1a over the nodes' coordinates, the tets' nodes, the values (per node, and per
    /// tet where constant), the parent cells (shape and nodes), the transfer's window, scale,
    /// rule above it and colours ([`hash_colour_and_clip`]), and the clip region.
    pub fn fingerprint_of(
        mesh: &TetMesh,
        field: &NodalField,
        transfer: &Transfer,
        clip: Option<&ClipRegion>,
    ) -> u64 {
        let mut hash = Fnv1a::default();
        for p in mesh.nodes() {
            hash.f64(p.x).f64(p.y).f64(p.z);
        }
        for tet in mesh.tets() {
            for n in tet {
                hash.u64(u64::from(n));
            }
        }
        for &v in field.values() {
            hash.f64(v);
        }
        for &v in field.cell_values().unwrap_or_default() {
            hash.f64(v);
        }
        if let Some(parents) = field.parents() {
            for t in 0..mesh.tet_count() as u32 {
                match parents.of_tet(t) {
                    Some(cell) => {
                        hash.u64(cell.shape as u64);
                        for &n in cell.nodes() {
                            hash.u64(u64::from(n));
                        }
                    }
                    None => {
                        hash.u64(u64::MAX);
                    }
                }
            }
        }
        let (lo, hi) = transfer.window();
        hash.f64(lo)
            .f64(hi)
            .bytes(format!("{:?}{:?}", transfer.scale(), transfer.above()).as_bytes());
        hash_colour_and_clip(&mut hash, transfer, clip);
        hash.finish()
    }
}

/// Adds to a medium's fingerprint what a grey, unclipped medium lacks (so its fingerprint
/// stays what it was): the bands (ends and colours), the colour map's table, the opacity
/// table's factors, the clip region's planes.
pub fn hash_colour_and_clip(hash: &mut Fnv1a, transfer: &Transfer, clip: Option<&ClipRegion>) {
    for b in transfer.bands() {
        hash.bytes(b"band").f64(b.lo).f64(b.hi);
        if let Some(c) = b.colour {
            hash.f64(c.0[0]).f64(c.0[1]).f64(c.0[2]);
        }
    }
    if let crate::field::Tint::Map(table) = transfer.tint() {
        hash.bytes(b"map");
        for c in table.entries() {
            hash.f64(c.0[0]).f64(c.0[1]).f64(c.0[2]);
        }
    }
    if let Some(factors) = transfer.opacity() {
        hash.bytes(b"opacity");
        for &f in factors {
            hash.f64(f);
        }
    }
    if let Some(clip) = clip {
        hash.bytes(b"clip");
        clip.hash_into(hash);
    }
}

/// Most tets of one parent cell walked as one span (a hexahedron has 12).
const SPAN_CELLS: usize = 16;

/// Consecutive segments of a ray in the tets of one parent cell: from t0, tet `cells[k].0`
/// up to t = `cells[k].1`.
struct ParentSpan {
    parent: Option<u32>,
    t0: f64,
    cells: [(u32, f64); SPAN_CELLS],
    count: usize,
}

impl TetMedium<'_> {
    /// Visits the pieces of a span: the parent's value at four points of it, followed within
    /// the tolerance ([`pieces`]). Newton's method starts at the ends from their places in
    /// their tets, and inside from the line between the ends' reference points (exact where
    /// the parent's map is affine).
    fn visit_span(
        &self,
        span: &ParentSpan,
        ray: Ray,
        visit: &mut dyn FnMut(&Segment) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let parents = self.parents.expect("spans only where there are parents");
        let (mesh, values) = (self.walker.mesh, self.walker.values);
        let cells = &span.cells[..span.count];
        let (first, last) = (cells[0].0, cells[cells.len() - 1].0);
        let cell = parents.of_tet(first).expect("a tet with a parent");
        let (t0, t1) = (span.t0, cells[cells.len() - 1].1);
        let at = |s: f64| ray.at(t0 + s * (t1 - t0));
        let end = |tet: u32, p: DVec3| {
            cell.evaluate(mesh.nodes(), values, p, parents.guess(mesh, tet, p))
        };
        // Where the parent's map cannot place a point, the tet's own linear value.
        let linear = |tet: u32, p: DVec3| {
            let weights = mesh.barycentric(tet, p).unwrap_or([0.25; 4]);
            (0..4)
                .map(|i| weights[i] * values[mesh.tet(tet)[i] as usize])
                .sum::<f64>()
        };
        let tet_at = |s: f64| {
            let t = t0 + s * (t1 - t0);
            cells[cells
                .partition_point(|&(_, end)| end < t)
                .min(cells.len() - 1)]
            .0
        };
        let (start, stop) = (end(first, at(0.0)), end(last, at(1.0)));
        let f: [f64; 4] = std::array::from_fn(|i| {
            let s = i as f64 / 3.0;
            let placed = match (i, start, stop) {
                (0, _, _) => start,
                (3, _, _) => stop,
                (_, Some((r0, _)), Some((r3, _))) => cell
                    .evaluate(mesh.nodes(), values, at(s), r0.lerp(r3, s))
                    .or_else(|| end(tet_at(s), at(s))),
                _ => end(tet_at(s), at(s)),
            };
            placed.map_or_else(|| linear(tet_at(s), at(s)), |(_, value)| value)
        });
        pieces::visit_cubic_pieces(t0, cells, f, self.tolerance, visit)
    }

    /// [`Medium::walk`] with a visitor of any type: the walker's segments, or where tets
    /// have a parent cell the pieces of the parent's spans. The other walks of this medium
    /// (its optical depth, a flight's record) give their own visitors, which are inlined
    /// here instead of called once per segment.
    fn visit_segments(
        &self,
        ray: Ray,
        t_min: f64,
        t_max: f64,
        hint: Option<u32>,
        mut visit: impl FnMut(&Segment) -> ControlFlow<()>,
    ) {
        // Inside a clip region only its span of the ray is walked; a hint holds for t_min
        // only if the span starts there.
        let (t_min, t_max, hint) = match self.clip {
            None => (t_min, t_max, hint),
            Some(clip) => match clip.span(&ray, t_min, t_max) {
                None => return,
                Some((a, b)) => (a, b, hint.filter(|_| a == t_min)),
            },
        };
        let Some(parents) = self.parents else {
            for segment in self.walker.walk_from(hint, ray, t_min, t_max) {
                if visit(&segment).is_break() {
                    return;
                }
            }
            return;
        };
        // The segments of one crossing of a parent cell, walked as one span.
        let mut span = ParentSpan {
            parent: None,
            t0: 0.0,
            cells: [(0, 0.0); SPAN_CELLS],
            count: 0,
        };
        for segment in self.walker.walk_from(hint, ray, t_min, t_max) {
            let parent = parents.index_of_tet(segment.tet);
            let joins = span.count > 0
                && parent == span.parent
                && span.count < SPAN_CELLS
                && segment.t_in == span.cells[span.count - 1].1;
            if !joins && span.count > 0 && self.visit_span(&span, ray, &mut visit).is_break() {
                return;
            }
            if parent.is_none() {
                span.count = 0;
                if visit(&segment).is_break() {
                    return;
                }
                continue;
            }
            if !joins {
                (span.parent, span.t0, span.count) = (parent, segment.t_in, 0);
            }
            span.cells[span.count] = (segment.tet, segment.t_out);
            span.count += 1;
        }
        if span.count > 0 {
            let _ = self.visit_span(&span, ray, &mut visit);
        }
    }

    /// The mesh this medium walks.
    pub fn mesh(&self) -> &TetMesh {
        self.walker.mesh
    }

    /// The index the walks use.
    pub fn index(&self) -> &MeshIndex {
        self.walker.index
    }
}

impl Medium for TetMedium<'_> {
    fn bounds(&self) -> Bounds {
        self.walker.mesh.bounds()
    }

    /// The walk's segments summed by a visitor known at compile time
    /// (`visit_segments`), not called through `walk`'s `dyn` once per segment
    /// (node shadows' rays are nearly all walk): the same segments and terms in the same
    /// order as [`optical_depth_by_walk`], so the same bits.
    fn optical_depth(
        &self,
        sigma_t: f64,
        ray: Ray,
        (t_min, t_max): (f64, f64),
        hint: Option<u32>,
        limit: f64,
    ) -> f64 {
        let mut tau = 0.0;
        let visit = summing_depth(sigma_t, &ray, &self.transfer, limit, &mut tau);
        self.visit_segments(ray, t_min, t_max, hint, visit);
        tau
    }

    /// As the optical depth: the same segments and bits as [`record_flight_by_walk`].
    fn record_flight(
        &self,
        sigma_t: f64,
        ray: Ray,
        t_max: f64,
        hint: Option<u32>,
        segments: &mut Vec<Segment>,
    ) -> f64 {
        let mut tau = 0.0;
        let visit = recording_flight(sigma_t, &ray, &self.transfer, &mut tau, segments);
        self.visit_segments(ray, 0.0, t_max, hint, visit);
        tau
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
        self.visit_segments(ray, t_min, t_max, hint, visit);
    }

    fn fingerprint(&self) -> u64 {
        TetMedium::fingerprint_of(self.walker.mesh, self.field, &self.transfer, self.clip)
    }

    fn node_sites(&self) -> Vec<Option<NodeSite>> {
        let mesh = self.walker.mesh;
        let mut sites = vec![None; mesh.nodes().len()];
        for (cell, tet) in mesh.tets().enumerate() {
            let corners = tet.map(|n| mesh.nodes()[n as usize]);
            let inside = 0.25 * (corners[0] + corners[1] + corners[2] + corners[3]);
            for (&n, &position) in tet.iter().zip(&corners) {
                sites[n as usize].get_or_insert(NodeSite {
                    position,
                    cell: cell as u32,
                    inside,
                });
            }
        }
        sites
    }

    /// The tets' centroids.
    fn cell_centres(&self) -> Vec<DVec3> {
        let mesh = self.walker.mesh;
        mesh.tets()
            .map(|tet| 0.25 * tet.iter().map(|&n| mesh.nodes()[n as usize]).sum::<DVec3>())
            .collect()
    }

    fn node_weights(&self, cell: u32, p: DVec3) -> NodeWeights {
        let mesh = self.walker.mesh;
        let tet = mesh.tet(cell);
        // Clamped to [0, 1] and renormalised: p on a face may come out a rounding error
        // outside. A flat tet gives equal weights.
        let weights = mesh.barycentric(cell, p).map_or([0.25; 4], |w| {
            let w = w.map(|x| x.clamp(0.0, 1.0));
            let sum: f64 = w.iter().sum();
            if sum > 0.0 {
                w.map(|x| x / sum)
            } else {
                [0.25; 4]
            }
        });
        NodeWeights::of_tet(tet, weights)
    }
}

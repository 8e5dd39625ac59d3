//! Samples on horizontal layers, or on one plane, triangulated in 2D (spade) and stacked
//! into prisms, each prism split into three tets.
//!
//! - Layers: every layer is triangulated on its own and its value is interpolated
//!   (natural-neighbour or barycentric, both exact for linear fields) at the vertices of
//!   one common triangulation of all the layers' plan positions. Where a common vertex lies
//!   outside a layer's hull the layer has no value there, and the prisms touching it are
//!   left out (the density is 0 outside the data, as outside a 3D hull).
//! - Slab: the points of one plane, extruded by ±thickness/2 along its normal, with the
//!   sample's value through the thickness.
//! - The prism over triangle (a, b, c), a < b < c by common vertex index, with a', b', c'
//!   one layer up, is cut into (a, b, c, c'), (a, b, b', c'), (a, a', b', c'): each
//!   side quad is cut by the diagonal from its lower-index bottom vertex, which the
//!   neighbouring prism over the same edge chooses too, so the tets are conforming.

use glam::DVec3;
use rayon::prelude::*;
use spade::{
    DelaunayTriangulation, FloatTriangulation, HasPosition, HierarchyHintGenerator, Point2,
    Triangulation,
};

use super::{Interpolation, ScatterError, ScatterField, ScatterReport};
use crate::geometry::{Bounds, orient3d};

/// Points off the plane by at most this fraction of the samples' extent count as on it.
pub const PLANAR_TOLERANCE: f64 = 1e-9;

#[derive(Debug, Clone, Copy)]
struct Site {
    xy: Point2<f64>,
    value: f64,
}

impl HasPosition for Site {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.xy
    }
}

type Plane = DelaunayTriangulation<Site, (), (), (), HierarchyHintGenerator<f64>>;

/// The Delaunay triangulation of distinct sites, vertex i being site i.
fn triangulate(sites: Vec<Site>, what: &str) -> Result<Plane, ScatterError> {
    let count = sites.len();
    let plane = Plane::bulk_load_stable(sites)
        .map_err(|e| ScatterError::Layers(format!("{what}: 2D triangulation failed ({e:?})")))?;
    if plane.num_vertices() != count {
        return Err(ScatterError::Layers(format!(
            "{what}: {} of {count} points share a plan position with another",
            count - plane.num_vertices()
        )));
    }
    if plane.num_inner_faces() == 0 {
        return Err(ScatterError::Layers(format!(
            "{what}: the {count} points lie on one line"
        )));
    }
    Ok(plane)
}

fn triangles(plane: &Plane) -> Vec<[u32; 3]> {
    plane
        .inner_faces()
        .map(|f| f.vertices().map(|v| v.fix().index() as u32))
        .collect()
}

/// Stacks the layers at `levels` (ascending z) of `points` into prisms.
pub fn stack(
    points: &[DVec3],
    values: &[f64],
    levels: &[f64],
    interpolation: Interpolation,
) -> Result<ScatterField, ScatterError> {
    let mut per_level: Vec<Vec<Site>> = vec![Vec::new(); levels.len()];
    for (p, &value) in points.iter().zip(values) {
        let Ok(k) = levels.binary_search_by(|z| z.total_cmp(&p.z)) else {
            return Err(ScatterError::Layers(format!(
                "a sample at z = {} is on none of the layers",
                p.z
            )));
        };
        per_level[k].push(Site {
            xy: Point2::new(p.x, p.y),
            value,
        });
    }
    let mut plan: Vec<[f64; 2]> = points.iter().map(|p| [p.x, p.y]).collect();
    plan.sort_unstable_by_key(|xy| xy.map(f64::to_bits));
    plan.dedup();
    let m = plan.len();
    if levels.len().saturating_mul(m) > 1 << 30 {
        return Err(ScatterError::Layers(format!(
            "{} layers of {m} plan positions are more nodes than meshhaze indexes (2^30)",
            levels.len()
        )));
    }
    let common = triangulate(
        plan.iter()
            .map(|&[x, y]| Site {
                xy: Point2::new(x, y),
                value: 0.0,
            })
            .collect(),
        "the common triangulation of the layers",
    )?;
    let layer_values: Vec<Vec<f64>> = per_level
        .into_par_iter()
        .zip(levels.par_iter())
        .map(|(sites, z)| {
            let plane = triangulate(sites, &format!("the layer at z = {z}"))?;
            let natural = plane.natural_neighbor();
            let barycentric = plane.barycentric();
            Ok(plan
                .iter()
                .map(|&[x, y]| {
                    let at = Point2::new(x, y);
                    let value = |v: spade::handles::VertexHandle<Site>| v.data().value;
                    match interpolation {
                        Interpolation::Natural => natural.interpolate(value, at),
                        Interpolation::Barycentric => barycentric.interpolate(value, at),
                    }
                    .unwrap_or(f64::NAN)
                })
                .collect())
        })
        .collect::<Result<_, ScatterError>>()?;
    let nodes: Vec<DVec3> = levels
        .iter()
        .flat_map(|&z| plan.iter().map(move |&[x, y]| DVec3::new(x, y, z)))
        .collect();
    let node_values: Vec<f64> = layer_values.into_iter().flatten().collect();
    let undefined = node_values.iter().filter(|v| v.is_nan()).count();
    let tets = prisms(&triangles(&common), levels.len() - 1, m, &nodes, |n| {
        !node_values[n].is_nan()
    });
    let layer_nodes = nodes.len();
    let mut field = compact(nodes, node_values, tets);
    field.report.layer_nodes = layer_nodes;
    field.report.undefined_layer_nodes = undefined;
    Ok(field)
}

/// Whether `points` lie on one plane, and not on one line (within [`PLANAR_TOLERANCE`] of
/// their extent).
pub fn coplanar(points: &[DVec3]) -> bool {
    let extent = Bounds::from_points(points).diagonal().max_element();
    plane_axes(points).is_some_and(|(_, _, n)| {
        let a = points[0];
        points
            .iter()
            .all(|p| (*p - a).dot(n).abs() <= PLANAR_TOLERANCE * extent)
    })
}

/// Whether `points` lie on one line (within [`PLANAR_TOLERANCE`] of their extent).
pub fn collinear(points: &[DVec3]) -> bool {
    plane_axes(points).is_none()
}

/// In-plane axes and normal from a wide triangle of `points`: the first point, the point
/// farthest from it, the point farthest from their line; None if all lie on a line (within
/// [`PLANAR_TOLERANCE`] of their extent).
fn plane_axes(points: &[DVec3]) -> Option<(DVec3, DVec3, DVec3)> {
    let extent = Bounds::from_points(points).diagonal().max_element();
    let a = *points.first()?;
    let farthest = |key: &dyn Fn(DVec3) -> f64| {
        points
            .iter()
            .copied()
            .max_by(|p, q| key(*p).total_cmp(&key(*q)))
    };
    let b = farthest(&|p| (p - a).length_squared())?;
    let u = (b - a).try_normalize()?;
    let c = farthest(&|p| (p - a).cross(u).length_squared())?;
    if (c - a).cross(u).length() <= PLANAR_TOLERANCE * extent {
        return None;
    }
    let n = u.cross(c - a).try_normalize()?;
    Some((u, n.cross(u), n))
}

/// The slab of `points` projected on their plane, `thickness` thick.
pub fn slab(
    points: &[DVec3],
    values: &[f64],
    thickness: f64,
) -> Result<ScatterField, ScatterError> {
    if !(thickness > 0.0 && thickness.is_finite()) {
        return Err(ScatterError::Layers(format!(
            "slab thickness {thickness}: a positive length is needed"
        )));
    }
    let (u, v, n) = plane_axes(points).ok_or_else(|| {
        ScatterError::Layers(format!(
            "the {} distinct points lie on one line: no plane for a slab",
            points.len()
        ))
    })?;
    let a = points[0];
    let plane = triangulate(
        points
            .iter()
            .zip(values)
            .map(|(p, &value)| Site {
                xy: Point2::new((*p - a).dot(u), (*p - a).dot(v)),
                value,
            })
            .collect(),
        "the slab's plane",
    )?;
    let half = 0.5 * thickness * n;
    let nodes: Vec<DVec3> = points
        .iter()
        .map(|p| *p - (*p - a).dot(n) * n - half)
        .chain(points.iter().map(|p| *p - (*p - a).dot(n) * n + half))
        .collect();
    let node_values: Vec<f64> = values.iter().chain(values).copied().collect();
    let tets = prisms(&triangles(&plane), 1, points.len(), &nodes, |_| true);
    Ok(compact(nodes, node_values, tets))
}

/// The conforming split of the prisms over `triangles` between consecutive layers of `m`
/// nodes each (node `k m + i` is vertex i on layer k), where all six nodes are `defined`.
fn prisms(
    triangles: &[[u32; 3]],
    slabs: usize,
    m: usize,
    nodes: &[DVec3],
    defined: impl Fn(usize) -> bool,
) -> Vec<[u32; 4]> {
    let up = m as u32;
    let mut tets = Vec::with_capacity(triangles.len() * slabs * 3);
    for k in 0..slabs {
        for triangle in triangles {
            let mut sorted = *triangle;
            sorted.sort_unstable();
            let [a, b, c] = sorted.map(|i| (k * m) as u32 + i);
            if ![a, b, c, a + up, b + up, c + up]
                .iter()
                .all(|&i| defined(i as usize))
            {
                continue;
            }
            for mut tet in [
                [a, b, c, c + up],
                [a, b, b + up, c + up],
                [a, a + up, b + up, c + up],
            ] {
                let [p, q, r, s] = tet.map(|i| nodes[i as usize]);
                if orient3d(p, q, r, s) < 0.0 {
                    tet.swap(2, 3);
                }
                tets.push(tet);
            }
        }
    }
    tets
}

/// Keeps the nodes that some tet uses, renumbered in order.
fn compact(nodes: Vec<DVec3>, values: Vec<f64>, mut tets: Vec<[u32; 4]>) -> ScatterField {
    let mut used = vec![false; nodes.len()];
    for &n in tets.iter().flatten() {
        used[n as usize] = true;
    }
    let mut index = vec![u32::MAX; nodes.len()];
    let mut kept_nodes = Vec::new();
    let mut kept_values = Vec::new();
    for i in (0..nodes.len()).filter(|&i| used[i]) {
        index[i] = kept_nodes.len() as u32;
        kept_nodes.push(nodes[i]);
        kept_values.push(values[i]);
    }
    for tet in &mut tets {
        *tet = tet.map(|n| index[n as usize]);
    }
    ScatterField {
        nodes: kept_nodes,
        tets,
        values: kept_values,
        report: ScatterReport::default(),
    }
}

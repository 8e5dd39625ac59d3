//! A mesh field sampled on a regular grid: the value at each lattice point by point location
//! in the tets (BVH, exact containment) and barycentric interpolation, so a field linear in
//! the mesh is reproduced exactly at every point; points outside every tet get NaN (no data).

use rayon::prelude::*;

use super::NodalField;
use super::grid::{Sampling, VoxelGrid};
use crate::accel::MeshIndex;
use crate::error::Result;
use crate::geometry::Bounds;
use crate::mesh::TetMesh;

/// The most points a resampled grid may have.
pub const MAX_POINTS: usize = 1 << 30;

/// The field at n[0] x n[1] x n[2] points spanning `bounds` (each n >= 2), z-slices in
/// parallel (each point on its own: the result does not depend on the thread count);
/// `progress(points)` after each slice.
pub fn resample(
    mesh: &TetMesh,
    field: &NodalField,
    index: &MeshIndex,
    bounds: Bounds,
    n: [usize; 3],
    progress: &(dyn Fn(u64) + Sync),
) -> Result<VoxelGrid> {
    let n = n.map(|k| k.max(2));
    let points = n.iter().try_fold(1usize, |a, &k| a.checked_mul(k));
    if points.is_none_or(|p| p > MAX_POINTS) {
        return Err(crate::Error::Usage(format!(
            "a grid of {}x{}x{} points: at most {MAX_POINTS} points (8 GiB of values)",
            n[0], n[1], n[2]
        )));
    }
    let spacing = bounds.diagonal()
        / glam::DVec3::new((n[0] - 1) as f64, (n[1] - 1) as f64, (n[2] - 1) as f64);
    // A flat axis still needs a positive spacing.
    let spacing = spacing.max(glam::DVec3::splat(f64::MIN_POSITIVE));
    let slices: Vec<Vec<f64>> = (0..n[2])
        .into_par_iter()
        .map(|k| {
            let mut slice = Vec::with_capacity(n[0] * n[1]);
            // Each walk starts at the tet of the point before it in its row, or above it for
            // a row's first (in this slice only, so that the answers do not depend on the
            // threads).
            let (mut near, mut row_start) = (None, None);
            for j in 0..n[1] {
                for i in 0..n[0] {
                    if i == 0 {
                        near = row_start;
                    }
                    // The last point of an axis is the bound itself, not origin + (n-1) h.
                    let at = |c: usize, count: usize, axis: usize| {
                        if c + 1 == count {
                            bounds.max[axis]
                        } else {
                            bounds.min[axis] + c as f64 * spacing[axis]
                        }
                    };
                    let p = glam::DVec3::new(at(i, n[0], 0), at(j, n[1], 1), at(k, n[2], 2));
                    let tet = index.locate_near(mesh, p, near);
                    near = tet.or(near);
                    if i == 0 {
                        row_start = near;
                    }
                    let value = tet
                        .and_then(|t| field.interpolate(mesh, t, p))
                        .unwrap_or(f64::NAN);
                    slice.push(value);
                }
            }
            progress((n[0] * n[1]) as u64);
            slice
        })
        .collect();
    VoxelGrid::new(
        field.name.clone(),
        n,
        bounds.min,
        spacing,
        Sampling::Points,
        slices.concat(),
    )
}

/// The field at arbitrary `points` (e.g. another mesh's nodes), NaN outside every tet; in
/// parallel chunks, `progress(points)` after each.
pub fn sample_points(
    mesh: &TetMesh,
    field: &NodalField,
    index: &MeshIndex,
    points: &[glam::DVec3],
    progress: &(dyn Fn(u64) + Sync),
) -> Vec<f64> {
    const CHUNK: usize = 4096;
    points
        .par_chunks(CHUNK)
        .flat_map_iter(|chunk| {
            let tets = index.locate_many(mesh, chunk);
            let values: Vec<f64> = chunk
                .iter()
                .zip(tets)
                .map(|(&p, t)| {
                    t.and_then(|t| field.interpolate(mesh, t, p))
                        .unwrap_or(f64::NAN)
                })
                .collect();
            progress(chunk.len() as u64);
            values
        })
        .collect()
}

/// The field at `points` (the nodes of another mesh, say), `outside` where no tet holds a
/// point; with the count of those. `progress(points)` as [`sample_points`] calls it.
pub fn onto_points(
    mesh: &TetMesh,
    field: &NodalField,
    index: &MeshIndex,
    points: &[glam::DVec3],
    outside: f64,
    progress: &(dyn Fn(u64) + Sync),
) -> (Vec<f64>, usize) {
    let mut values = sample_points(mesh, field, index, points, progress);
    let mut missing = 0;
    for v in values.iter_mut().filter(|v| v.is_nan()) {
        *v = outside;
        missing += 1;
    }
    (values, missing)
}

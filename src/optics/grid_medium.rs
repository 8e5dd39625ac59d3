//! A voxel grid as a medium, so that both tracers render it unchanged (DESIGN.md §5).
//!
//! `nearest`: each sample owns the box around it (cut at the midplanes between samples and
//! at the grid's box), the value is constant there and the optical depth of every segment is
//! exact. `trilinear`: the cells are the boxes between samples (with half cells at the border
//! for cell-centred data, where the value is held constant outward); along a ray inside one
//! cell the trilinear value is a cubic f(s). It is walked as linear pieces through points of
//! the cubic ([`super::pieces`]), so that the value is never off by more than 1e-4 of the
//! wider of the transfer window and the data range (up to 256 pieces per cell; 64 before
//! 2026-12-16); a field that is linear along the ray (a linear field, which trilinear
//! interpolation reproduces) has f'' = 0 and is walked exactly, in one piece.
//! A sample without data (NaN) takes a value below the window: density 0.

use std::ops::ControlFlow;

use glam::DVec3;

use super::clip::ClipRegion;
use super::medium::{Medium, NodeSite, NodeWeights};
use super::pieces;
use crate::accel::grid_walk::{AxisPlanes, RectilinearGrid};
use crate::accel::{Ray, Segment};
use crate::error::{Error, Result};
use crate::field::Transfer;
use crate::field::grid::{Lattice, VoxelGrid};
use crate::geometry::Bounds;
use crate::hash::Fnv1a;

/// How values are read between samples; in scene files "nearest" or "trilinear".
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GridInterpolation {
    Nearest,
    Trilinear,
}

impl std::str::FromStr for GridInterpolation {
    type Err = Error;
    fn from_str(text: &str) -> Result<GridInterpolation> {
        match text {
            "nearest" => Ok(GridInterpolation::Nearest),
            "trilinear" => Ok(GridInterpolation::Trilinear),
            _ => Err(Error::Usage(format!(
                "grid interpolation '{text}': use nearest or trilinear"
            ))),
        }
    }
}

pub struct GridMedium {
    grid: Lattice,
    interpolation: GridInterpolation,
    cells: RectilinearGrid,
    /// Per axis and cell: the samples at its two ends (equal for nearest and for border
    /// half cells).
    ends: [Vec<(usize, usize)>; 3],
    /// Per axis: the samples' coordinates.
    coordinates: [Vec<f64>; 3],
    /// Index steps of a sample along x, y and z in `values`.
    strides: [usize; 3],
    /// The values, NaN replaced by a value below the window.
    values: Vec<f64>,
    transfer: Transfer,
    tolerance: f64,
    fingerprint: u64,
    /// Where the haze is kept (None: everywhere).
    clip: Option<ClipRegion>,
}

impl GridMedium {
    /// Refuses a grid with fewer than two lattice points along an axis (it has no volume).
    pub fn new(
        grid: &VoxelGrid,
        interpolation: GridInterpolation,
        transfer: Transfer,
    ) -> Result<GridMedium> {
        if grid.dims.iter().any(|&n| n < 2) {
            return Err(Error::InvalidMesh(format!(
                "grid dimensions {:?}: a grid to render needs two points per axis",
                grid.dims
            )));
        }
        let samples = grid.samples();
        let bounds = grid.bounds();
        let (lo, hi) = transfer.window();
        let width = (hi - lo).abs().max(grid.range().1 - grid.range().0);
        let below = lo - width.max(1.0);
        let values: Vec<f64> = grid
            .values()
            .iter()
            .map(|&v| if v.is_nan() { below } else { v })
            .collect();
        let mut axes = Vec::new();
        let mut ends: Vec<Vec<(usize, usize)>> = Vec::new();
        for (k, &n) in samples.iter().enumerate() {
            let (e0, e1) = (bounds.min[k], bounds.max[k]);
            let s = |i: usize| grid.sample_position([i, i, i])[k];
            let (mut planes, mut axis_ends) = (vec![e0], Vec::new());
            match interpolation {
                GridInterpolation::Nearest => {
                    for i in 0..n {
                        axis_ends.push((i, i));
                        planes.push(if i + 1 < n {
                            0.5 * (s(i) + s(i + 1))
                        } else {
                            e1
                        });
                    }
                }
                GridInterpolation::Trilinear => {
                    if s(0) > e0 {
                        axis_ends.push((0, 0));
                        planes.push(s(0));
                    }
                    for i in 0..n.saturating_sub(1) {
                        axis_ends.push((i, i + 1));
                        planes.push(s(i + 1));
                    }
                    if s(n - 1) < e1 {
                        axis_ends.push((n - 1, n - 1));
                        planes.push(e1);
                    }
                    // Rounding may put the last sample a hair beyond the box: end at the box.
                    *planes.last_mut().expect("planes") = e1;
                }
            }
            axes.push(AxisPlanes::new(planes).ok_or_else(|| {
                Error::InvalidMesh(format!("grid axis {k}: samples not increasing"))
            })?);
            ends.push(axis_ends);
        }
        let [x, y, z]: [AxisPlanes; 3] = axes.try_into().expect("three axes");
        let mut hash = Fnv1a::default();
        for k in 0..3 {
            hash.u64(grid.dims[k] as u64)
                .f64(grid.origin[k])
                .f64(grid.spacing[k]);
        }
        for &v in grid.values() {
            hash.f64(v);
        }
        hash.bytes(
            format!(
                "{:?}{:?}{lo}{hi}{:?}{:?}",
                grid.sampling,
                interpolation,
                transfer.scale(),
                transfer.above()
            )
            .as_bytes(),
        );
        super::medium::hash_colour_and_clip(&mut hash, &transfer, None);
        let fingerprint = hash.finish();
        Ok(GridMedium {
            grid: grid.lattice(),
            interpolation,
            cells: RectilinearGrid { axes: [x, y, z] },
            ends: ends.try_into().expect("three axes"),
            coordinates: [0, 1, 2].map(|k| {
                (0..samples[k])
                    .map(|i| grid.sample_position([i; 3])[k])
                    .collect()
            }),
            strides: [1, samples[0], samples[0] * samples[1]],
            values,
            transfer,
            tolerance: pieces::tolerance((lo, hi), grid.range()),
            fingerprint,
            clip: None,
        })
    }

    /// The same medium kept inside `clip` (0 outside); its fingerprint says so.
    pub fn with_clip(mut self, clip: Option<ClipRegion>) -> GridMedium {
        if let Some(region) = &clip {
            let mut hash = Fnv1a::default();
            hash.u64(self.fingerprint).bytes(b"clip");
            region.hash_into(&mut hash);
            self.fingerprint = hash.finish();
        }
        self.clip = clip;
        self
    }

    pub fn interpolation(&self) -> GridInterpolation {
        self.interpolation
    }

    /// The value at p in cell `c` (trilinear between the cell's end samples).
    fn value_in(&self, c: [usize; 3], p: DVec3) -> f64 {
        let mut corners = [(0usize, 0usize, 0.0f64); 3];
        for k in 0..3 {
            let (i0, i1) = self.ends[k][c[k]];
            let u = if i0 == i1 {
                0.0
            } else {
                let (a, b) = (self.coordinates[k][i0], self.coordinates[k][i1]);
                ((p[k] - a) / (b - a)).clamp(0.0, 1.0)
            };
            corners[k] = (i0, i1, u);
        }
        let [(x0, x1, u), (y0, y1, v), (z0, z1, w)] = corners;
        let [sx, sy, sz] = self.strides;
        let at = |i: usize, j: usize, k: usize| self.values[i * sx + j * sy + k * sz];
        let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
        let face = |k| {
            lerp(
                lerp(at(x0, y0, k), at(x1, y0, k), u),
                lerp(at(x0, y1, k), at(x1, y1, k), u),
                v,
            )
        };
        if z0 == z1 {
            face(z0)
        } else {
            lerp(face(z0), face(z1), w)
        }
    }
}

impl Medium for GridMedium {
    fn bounds(&self) -> Bounds {
        self.cells.bounds()
    }

    fn transfer(&self) -> &Transfer {
        &self.transfer
    }

    fn walk(
        &self,
        ray: Ray,
        t_min: f64,
        t_max: f64,
        _hint: Option<u32>,
        visit: &mut dyn FnMut(&Segment) -> ControlFlow<()>,
    ) {
        let (t_min, t_max) = match &self.clip {
            None => (t_min, t_max),
            Some(clip) => match clip.span(&ray, t_min, t_max) {
                None => return,
                Some(span) => span,
            },
        };
        self.cells.walk(ray, t_min, t_max, &mut |c, t0, t1| {
            let tet = self.cells.cell_index(c);
            let value = |t: f64| self.value_in(c, ray.at(t));
            if self.interpolation == GridInterpolation::Nearest {
                let v = value(0.5 * (t0 + t1));
                return visit(&Segment {
                    tet,
                    t_in: t0,
                    t_out: t1,
                    v_in: v,
                    v_out: v,
                    corners: None,
                });
            }
            let f = [0.0, 1.0, 2.0, 3.0].map(|i| value(t0 + i / 3.0 * (t1 - t0)));
            pieces::visit_cubic_pieces(t0, &[(tet, t1)], f, self.tolerance, visit)
        });
    }

    fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    /// Samples that some cell with density interpolates from; the others are left out (None).
    /// A cell of eight samples is empty by [`Transfer::is_empty_over`] (its interpolated
    /// values lie between its samples' smallest and largest).
    fn node_sites(&self) -> Vec<Option<NodeSite>> {
        let [nx, ny, nz] = self.grid.samples();
        let mut needed = vec![false; nx * ny * nz];
        let index = |i: usize, j: usize, k: usize| i + nx * (j + ny * k);
        let step = |n: usize| if n > 1 { 1 } else { 0 };
        for k in 0..nz.saturating_sub(step(nz)).max(1) {
            for j in 0..ny.saturating_sub(step(ny)).max(1) {
                for i in 0..nx.saturating_sub(step(nx)).max(1) {
                    let corners = [0, 1, 2, 3, 4, 5, 6, 7].map(|c| {
                        index(
                            i + (c & 1) * step(nx),
                            j + (c >> 1 & 1) * step(ny),
                            k + (c >> 2 & 1) * step(nz),
                        )
                    });
                    if !self
                        .transfer
                        .is_empty_over(&corners.map(|c| self.values[c]))
                    {
                        for c in corners {
                            needed[c] = true;
                        }
                    }
                }
            }
        }
        let needed = |i: usize, j: usize, k: usize| needed[index(i, j, k)];
        let mut sites = Vec::with_capacity(nx * ny * nz);
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    if !needed(i, j, k) {
                        sites.push(None);
                        continue;
                    }
                    let position = self.grid.sample_position([i, j, k]);
                    let c = [0, 1, 2].map(|a| self.cells.axes[a].interval(position[a]));
                    let inside = DVec3::from([0, 1, 2].map(|a| {
                        let axis = &self.cells.axes[a];
                        0.5 * (axis.plane(c[a]) + axis.plane(c[a] + 1))
                    }));
                    sites.push(Some(NodeSite {
                        position,
                        cell: self.cells.cell_index(c),
                        inside,
                    }));
                }
            }
        }
        sites
    }

    /// Trilinear weights of the eight samples around p (clamped at the border), whatever
    /// the interpolation of the values.
    fn node_weights(&self, _cell: u32, p: DVec3) -> NodeWeights {
        let samples = self.grid.samples();
        let first = self.grid.sample_position([0; 3]);
        let mut axis = [(0usize, 0usize, 0.0f64); 3];
        for k in 0..3 {
            if samples[k] == 1 {
                continue;
            }
            let x = (p[k] - first[k]) / self.grid.spacing[k];
            let i = (x.floor().max(0.0) as usize).min(samples[k] - 2);
            axis[k] = (i, i + 1, (x - i as f64).clamp(0.0, 1.0));
        }
        let mut out = NodeWeights::default();
        for corner in 0..8 {
            let pick = |k: usize| {
                let (i0, i1, u) = axis[k];
                if corner >> k & 1 == 0 {
                    (i0, 1.0 - u)
                } else {
                    (i1, u)
                }
            };
            let [(i, a), (j, b), (k, c)] = [pick(0), pick(1), pick(2)];
            out.nodes[corner] = self.grid.sample_index([i, j, k]) as u32;
            out.weights[corner] = a * b * c;
        }
        out.count = 8;
        out
    }
}

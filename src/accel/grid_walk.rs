//! The ray walk through a rectilinear grid (3D DDA, Amanatides and Woo 1987): the cells are
//! the boxes between consecutive planes of each axis, and a ray steps from cell to cell at
//! the nearest plane crossing, t = (plane - o) / d, computed from the plane itself at every
//! step (no accumulated increments, so a crossing's t does not drift along a long ray).
//!
//! Ties: a point exactly on a plane belongs to the cell above it (half-open cells, the last
//! one closed), so a ray lying in a plane walks the cells on one side, always the same one;
//! where two or three crossings coincide (a ray through a grid edge or point) all those axes
//! step at once, so no segment of zero length is reported.

use std::ops::ControlFlow;

use super::Ray;
use crate::geometry::Bounds;

/// The planes of one axis, strictly increasing (at least two).
#[derive(Debug, Clone, PartialEq)]
pub struct AxisPlanes(Vec<f64>);

impl AxisPlanes {
    /// None unless there are at least two planes and they are finite and increasing.
    pub fn new(planes: Vec<f64>) -> Option<AxisPlanes> {
        let increasing = planes.windows(2).all(|w| w[0] < w[1]);
        (planes.len() >= 2 && increasing && planes.iter().all(|p| p.is_finite()))
            .then_some(AxisPlanes(planes))
    }

    pub fn intervals(&self) -> usize {
        self.0.len() - 1
    }

    pub fn plane(&self, j: usize) -> f64 {
        self.0[j]
    }

    /// The interval j with plane j <= x < plane j + 1 (the last one closed), clamped to the
    /// first or last interval outside.
    pub fn interval(&self, x: f64) -> usize {
        let above = self.0.partition_point(|&p| p <= x);
        above.clamp(1, self.intervals()) - 1
    }
}

/// A grid of cells between axis planes.
#[derive(Debug, Clone, PartialEq)]
pub struct RectilinearGrid {
    pub axes: [AxisPlanes; 3],
}

impl RectilinearGrid {
    pub fn bounds(&self) -> Bounds {
        let [x, y, z] = &self.axes;
        Bounds {
            min: glam::DVec3::new(x.0[0], y.0[0], z.0[0]),
            max: glam::DVec3::new(x.0[x.intervals()], y.0[y.intervals()], z.0[z.intervals()]),
        }
    }

    pub fn cells(&self) -> [usize; 3] {
        self.axes.each_ref().map(AxisPlanes::intervals)
    }

    /// The index of cell (i, j, k), x fastest.
    pub fn cell_index(&self, [i, j, k]: [usize; 3]) -> u32 {
        let [nx, ny, _] = self.cells();
        (i + nx * (j + ny * k)) as u32
    }

    /// Visits, in order, the cells that the part [t_min, t_max] of `ray` crosses, with the
    /// parameters where it enters and leaves each, until `visit` breaks.
    pub fn walk(
        &self,
        ray: Ray,
        t_min: f64,
        t_max: f64,
        visit: &mut dyn FnMut([usize; 3], f64, f64) -> ControlFlow<()>,
    ) {
        let (o, d) = (ray.origin.to_array(), ray.direction.to_array());
        let bounds = self.bounds();
        let (lo, hi) = (bounds.min.to_array(), bounds.max.to_array());
        // Clip to the grid's box (slab test); a ray parallel to an axis must lie within it.
        let (mut t_start, mut t_end) = (t_min, t_max);
        for k in 0..3 {
            if d[k] == 0.0 {
                if o[k] < lo[k] || o[k] > hi[k] {
                    return;
                }
            } else {
                let (a, b) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
                t_start = t_start.max(a.min(b));
                t_end = t_end.min(a.max(b));
            }
        }
        if t_start.is_nan() || t_end.is_nan() || t_start >= t_end {
            return;
        }
        // The cell the ray is in just after t_start: the interval of the point there,
        // moved on while the ray has already left it at t_start.
        let mut cell = [0usize; 3];
        for k in 0..3 {
            let axis = &self.axes[k];
            let mut j = axis.interval(o[k] + t_start * d[k]);
            if d[k] > 0.0 {
                while j + 1 < axis.intervals() && (axis.0[j + 1] - o[k]) / d[k] <= t_start {
                    j += 1;
                }
            } else if d[k] < 0.0 {
                while j > 0 && (axis.0[j] - o[k]) / d[k] <= t_start {
                    j -= 1;
                }
            }
            cell[k] = j;
        }
        let mut t = t_start;
        loop {
            let crossing = |k: usize, j: usize| -> f64 {
                let axis = &self.axes[k];
                if d[k] > 0.0 {
                    (axis.0[j + 1] - o[k]) / d[k]
                } else if d[k] < 0.0 {
                    (axis.0[j] - o[k]) / d[k]
                } else {
                    f64::INFINITY
                }
            };
            let next = [0, 1, 2].map(|k| crossing(k, cell[k]));
            let t_out = next[0].min(next[1]).min(next[2]).min(t_end);
            if t_out > t && visit(cell, t, t_out).is_break() {
                return;
            }
            if t_out >= t_end {
                return;
            }
            for k in 0..3 {
                if next[k] == t_out {
                    if d[k] > 0.0 {
                        if cell[k] + 1 == self.axes[k].intervals() {
                            return;
                        }
                        cell[k] += 1;
                    } else {
                        if cell[k] == 0 {
                            return;
                        }
                        cell[k] -= 1;
                    }
                }
            }
            t = t.max(t_out);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn unit_grid(n: usize) -> RectilinearGrid {
        let planes = || AxisPlanes::new((0..=n).map(|i| i as f64 / n as f64).collect()).unwrap();
        RectilinearGrid {
            axes: [planes(), planes(), planes()],
        }
    }

    fn cells_and_length(grid: &RectilinearGrid, ray: Ray) -> (Vec<[usize; 3]>, f64) {
        let mut cells = Vec::new();
        let mut length = 0.0;
        grid.walk(ray, 0.0, f64::INFINITY, &mut |c, a, b| {
            cells.push(c);
            length += (b - a) * ray.speed();
            ControlFlow::Continue(())
        });
        (cells, length)
    }

    #[test]
    fn a_diagonal_through_grid_points_steps_all_axes_at_once() {
        let grid = unit_grid(4);
        let ray = Ray::new(DVec3::splat(-1.0), DVec3::ONE);
        let (cells, length) = cells_and_length(&grid, ray);
        assert_eq!(cells, (0..4).map(|i| [i; 3]).collect::<Vec<_>>());
        assert!((length - 3f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn a_ray_in_a_grid_plane_walks_the_cells_above_it() {
        let grid = unit_grid(4);
        let ray = Ray::new(DVec3::new(-0.5, 0.5, 0.25), DVec3::X);
        let (cells, length) = cells_and_length(&grid, ray);
        assert_eq!(cells, (0..4).map(|i| [i, 2, 1]).collect::<Vec<_>>());
        assert!((length - 1.0).abs() < 1e-12);
        // On the top face of the box: the last cells, closed.
        let top = Ray::new(DVec3::new(0.1, 0.1, 1.0), DVec3::Y);
        assert_eq!(cells_and_length(&grid, top).0.last(), Some(&[0, 3, 3]));
        // Outside the box, parallel to it: nothing.
        let outside = Ray::new(DVec3::new(0.1, 0.1, 1.0 + 1e-12), DVec3::Y);
        assert!(cells_and_length(&grid, outside).0.is_empty());
    }

    #[test]
    fn starting_inside_and_backwards() {
        let grid = unit_grid(4);
        let ray = Ray::new(DVec3::new(0.5, 0.6, 0.6), -DVec3::X);
        let (cells, length) = cells_and_length(&grid, ray);
        assert_eq!(cells, vec![[1, 2, 2], [0, 2, 2]]);
        assert!((length - 0.5).abs() < 1e-12);
    }
}

//! The optical voxels: a regular grid of cells over the field's bounds, coarser than the
//! mesh (DESIGN.md §3), and S_j = int over C_j of sigma_s dV.

use glam::DVec3;
use rayon::prelude::*;

use crate::accel::Ray;
use crate::geometry::Bounds;
use crate::optics::medium::Medium;

/// Where a point lies between the centres of the cells of an [`OpticalGrid`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CentreFrame {
    /// The cells below along each axis.
    pub lo: [usize; 3],
    /// The cells above along each axis (equal to `lo` at the grid's upper edges).
    pub hi: [usize; 3],
    /// The fraction of the way from the lower centre to the upper one.
    pub f: [f64; 3],
}

impl CentreFrame {
    /// The trilinear interpolation of the values at the frame's eight corners (corner k
    /// takes the upper cell along axis a where bit a of k is set, as
    /// [`OpticalGrid::frame_cells`] lists them):
    ///   sum_k w_k v_k,  w_k = prod over a of (f_a if bit a of k is set, else 1 - f_a),
    /// as seven nested blends a (1 - f) + b f (along x, then y, then z), which give that sum
    /// up to rounding: each term keeps its weight, so a large value with a small weight
    /// adds only its own rounding (the form a + f (b - a) would add that of the large value).
    #[inline]
    pub fn interpolate<T>(&self, v: &[T; 8]) -> T
    where
        T: Copy + std::ops::Add<Output = T> + std::ops::Mul<f64, Output = T>,
    {
        let [fx, fy, fz] = self.f;
        let blend = |a: T, b: T, f: f64| a * (1.0 - f) + b * f;
        let x: [T; 4] = std::array::from_fn(|i| blend(v[2 * i], v[2 * i + 1], fx));
        let y = [blend(x[0], x[1], fy), blend(x[2], x[3], fy)];
        blend(y[0], y[1], fz)
    }
}

/// The grid's placement as [`CentreFrames::at`] reads it (from [`OpticalGrid::centre_frames`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CentreFrames {
    min: DVec3,
    cell_size: DVec3,
    /// The last cell's index along each axis, as a float.
    last: [f64; 3],
    dims: [usize; 3],
}

impl CentreFrames {
    /// Where p lies between cell centres: the lower and upper cells along each axis and
    /// the fractions between them, r - floor(r) with r = (p - min) / h - 1/2 clamped to
    /// [0, n - 1] (so at the grid's edges the frame holds on to the outer centres).
    #[inline]
    pub fn at(&self, p: DVec3) -> CentreFrame {
        let rel = (p - self.min) / self.cell_size - DVec3::splat(0.5);
        let mut lo = [0usize; 3];
        let mut hi = [0usize; 3];
        let mut f = [0.0; 3];
        for a in 0..3 {
            let r = rel[a].clamp(0.0, self.last[a]);
            // r >= 0 (or NaN, which gives 0 either way): truncation is the floor (no libm
            // call), through u32 (the grid has far fewer cells) for a fast conversion.
            let below = r as u32;
            lo[a] = below as usize;
            hi[a] = (lo[a] + 1).min(self.dims[a] - 1);
            f[a] = r - f64::from(below);
        }
        CentreFrame { lo, hi, f }
    }
}

/// A plane that a ray crosses less than this (in cell sizes) before the end of a stretch
/// that [`CellWalk::parts`] is given is rounding: the stretch ends in the cell before it.
pub const ROUNDING_CELLS: f64 = 1e-9;

/// The optical cells along one ray, in order: a 3D DDA over the grid's planes, advanced
/// stretch by stretch (the segments of a flight's walk). The ray parameter of the next plane
/// along each axis is t_a = t_0 + (plane - r_a(t_0)) / (dr_a/dt), r = (p - min) / h in cells;
/// beyond the grid's last plane along an axis the walk stays in the outer cell. Planes are
/// found once per ray, so consecutive stretches agree on which side of a plane they are.
#[derive(Debug, Clone)]
pub struct CellWalk {
    dims: [usize; 3],
    /// The current cell's integer coordinates.
    cell: [usize; 3],
    /// t of the next plane along each axis (infinite: none).
    next: [f64; 3],
    /// t between planes along each axis.
    spacing: [f64; 3],
    /// The direction of travel along each axis in cells.
    up: [bool; 3],
    /// [`ROUNDING_CELLS`] in t.
    rounding: f64,
}

impl CellWalk {
    /// Starts at the point of `ray` at t0, in the cell that holds it (clamped into the grid).
    pub fn new(grid: &OpticalGrid, ray: &Ray, t0: f64) -> CellWalk {
        let size = grid.cell_size();
        let r = (ray.at(t0) - DVec3::from(grid.min)) / size;
        let rate = ray.direction / size;
        let mut walk = CellWalk {
            dims: grid.dims,
            cell: [0; 3],
            next: [f64::INFINITY; 3],
            spacing: [f64::INFINITY; 3],
            up: [true; 3],
            rounding: ROUNDING_CELLS / rate.length(),
        };
        for a in 0..3 {
            let last = grid.dims[a] - 1;
            let cell = (r[a].max(0.0) as usize).min(last);
            walk.cell[a] = cell;
            let d = rate[a];
            if d > 0.0 && cell < last {
                walk.next[a] = t0 + ((cell + 1) as f64 - r[a]) / d;
                walk.spacing[a] = 1.0 / d;
            } else if d < 0.0 && cell > 0 {
                // From a point on the cell's lower plane the plane is crossed at once.
                walk.next[a] = t0 + (cell as f64 - r[a]) / d;
                walk.spacing[a] = -1.0 / d;
                walk.up[a] = false;
            }
        }
        walk
    }

    /// Calls `visit(cell, t0, t1)` for each part of the stretch [t_in, t_out] of the ray in
    /// one cell, in order (t_in at or after the end of the last stretch; planes crossed in
    /// between, over empty space, are passed). A plane within rounding ([`ROUNDING_CELLS`])
    /// before either end of the stretch counts as after it: where a flight ends on a surface
    /// that lies on a plane, the stretches that rounding puts past the plane score before it.
    /// (The tolerance is in cells: at coordinates so large that adjacent floats lie more than
    /// 1e-9 cells apart it no longer covers rounding.)
    pub fn parts(
        &mut self,
        grid: &OpticalGrid,
        t_in: f64,
        t_out: f64,
        mut visit: impl FnMut(usize, f64, f64),
    ) {
        if t_in.is_nan() || t_out.is_nan() {
            return;
        }
        // Every comparison is false for NaN (a grid of zero extent): no plane is crossed then.
        loop {
            let a = self.nearest();
            if !self.next[a].is_finite() || self.next[a] >= t_in - self.rounding {
                break;
            }
            self.cross(a);
        }
        let mut from = t_in;
        loop {
            let a = self.nearest();
            let plane = self.next[a];
            if !plane.is_finite() || plane >= t_out - self.rounding {
                visit(grid.index(self.cell), from, t_out);
                return;
            }
            if plane > from {
                visit(grid.index(self.cell), from, plane);
                from = plane;
            }
            self.cross(a);
        }
    }

    fn nearest(&self) -> usize {
        let n = &self.next;
        if n[0] <= n[1] && n[0] <= n[2] {
            0
        } else if n[1] <= n[2] {
            1
        } else {
            2
        }
    }

    /// Steps into the next cell along axis a.
    fn cross(&mut self, a: usize) {
        if self.up[a] {
            self.cell[a] += 1;
            self.next[a] = if self.cell[a] + 1 < self.dims[a] {
                self.next[a] + self.spacing[a]
            } else {
                f64::INFINITY
            };
        } else {
            self.cell[a] = self.cell[a].saturating_sub(1);
            self.next[a] = if self.cell[a] > 0 {
                self.next[a] + self.spacing[a]
            } else {
                f64::INFINITY
            };
        }
    }
}

/// The fewest optical cells along an axis the field extends along: with one cell across a
/// slab 0.2 m thick (tau 1 through it) the pixels along its edges were 12 % too bright
/// against the path tracer, with 14 x 14 x 6 cells 6 % (and 3 % with 28 x 28 x 6).
pub const MIN_CELLS_PER_AXIS: usize = 6;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OpticalGrid {
    pub min: [f64; 3],
    pub max: [f64; 3],
    pub dims: [usize; 3],
}

impl OpticalGrid {
    pub fn new(bounds: Bounds, dims: [usize; 3]) -> OpticalGrid {
        OpticalGrid {
            min: bounds.min.to_array(),
            max: bounds.max.to_array(),
            dims: dims.map(|d| d.max(1)),
        }
    }

    /// The default resolution: about cbrt(min(cells, photons / 40)) cells along the longest
    /// axis (8 to 64), and proportionally fewer along the others, so that a cell receives some
    /// tens of photons (a finer grid than the photons can fill only adds noise) and is no
    /// smaller than the field's cells; but at least [`MIN_CELLS_PER_AXIS`] along every axis
    /// the field extends along, so that a thin slab's light is resolved across it. The
    /// voxels' bias is a ring along hard boundaries, first order in their size (see
    /// docs/accuracy.md): on its scenes at 500,000 photons, the rest of the code the same,
    /// a limit of cells / 8 gave a bias of 1.8 to 11.1 %, this one 1.1 to 8.6 %.
    pub fn for_field(bounds: Bounds, cells: usize, photons: u64) -> OpticalGrid {
        let target = (cells as f64).min(photons as f64 / 40.0);
        let along_longest = (target.cbrt().round() as usize).clamp(8, 64);
        let extent = bounds.diagonal();
        let longest = extent.max_element().max(f64::MIN_POSITIVE);
        let dims = extent.to_array().map(|e| {
            let proportional = (e / longest * along_longest as f64).round() as usize;
            if e > 0.0 {
                proportional.max(MIN_CELLS_PER_AXIS)
            } else {
                1
            }
        });
        OpticalGrid::new(bounds, dims)
    }

    pub fn count(&self) -> usize {
        self.dims.iter().product()
    }

    pub fn cell_size(&self) -> DVec3 {
        (DVec3::from(self.max) - DVec3::from(self.min)) / DVec3::from(self.dims.map(|d| d as f64))
    }

    pub fn cell_volume(&self) -> f64 {
        let s = self.cell_size();
        s.x * s.y * s.z
    }

    /// The cell containing p (points on the upper faces belong to the last cell), or None.
    #[inline]
    pub fn cell_of(&self, p: DVec3) -> Option<usize> {
        let rel = (p - DVec3::from(self.min)) / self.cell_size();
        let mut index = [0usize; 3];
        for a in 0..3 {
            let r = rel[a];
            if !(r >= 0.0 && r <= self.dims[a] as f64) {
                return None;
            }
            index[a] = (r as usize).min(self.dims[a] - 1);
        }
        Some(self.index(index))
    }

    /// The index of the cell with integer coordinates `cell` (x fastest).
    #[inline]
    pub fn index(&self, cell: [usize; 3]) -> usize {
        cell[0] + self.dims[0] * (cell[1] + self.dims[1] * cell[2])
    }

    /// Where p lies between cell centres (see [`CentreFrames::at`]).
    pub fn centre_frame(&self, p: DVec3) -> CentreFrame {
        self.centre_frames().at(p)
    }

    /// What [`CentreFrames::at`] needs, computed once for many points.
    pub fn centre_frames(&self) -> CentreFrames {
        CentreFrames {
            min: DVec3::from(self.min),
            cell_size: self.cell_size(),
            last: self.dims.map(|d| (d - 1) as f64),
            dims: self.dims,
        }
    }

    /// The eight cells around a frame (corner k takes the upper cell along axis a where bit
    /// a of k is set).
    #[inline]
    pub fn frame_cells(&self, frame: &CentreFrame) -> [usize; 8] {
        std::array::from_fn(|k| {
            self.index(std::array::from_fn(|a| {
                if k >> a & 1 == 1 {
                    frame.hi[a]
                } else {
                    frame.lo[a]
                }
            }))
        })
    }

    /// S_j / sigma = int over C_j of rho dV for every cell (m^3), by exact line integrals of
    /// rho along z (the value is linear on every walked segment; segments are cut at cell
    /// boundaries) on a k x k grid of lines per cell column, midpoint rule across them. The
    /// error is O((h/k)^2) in x and y only, and zero for density constant in x and y. With
    /// three channels, int over C_j of rho C_c dV for each channel c in turn (cell * 3 + c),
    /// C each part's density-weighted mean colour ([`crate::field::Transfer::mean_colour`]).
    pub fn density_integrals(&self, medium: &dyn Medium, channels: usize) -> (Vec<f64>, usize) {
        let [nx, ny, nz] = self.dims;
        let k = ((40_000.0 / (nx * ny) as f64).sqrt().ceil() as usize).clamp(2, 16);
        let size = self.cell_size();
        let (min, max) = (DVec3::from(self.min), DVec3::from(self.max));
        let transfer = medium.transfer();
        let columns: Vec<Vec<f64>> = (0..nx * ny)
            .into_par_iter()
            .map(|column| {
                let (ix, iy) = (column % nx, column / nx);
                let mut sums = vec![0.0; nz * channels];
                for sub in 0..k * k {
                    let x = min.x + size.x * (ix as f64 + ((sub % k) as f64 + 0.5) / k as f64);
                    let y = min.y + size.y * (iy as f64 + ((sub / k) as f64 + 0.5) / k as f64);
                    let ray = Ray::new(DVec3::new(x, y, min.z), DVec3::Z);
                    medium.walk(ray, f64::NEG_INFINITY, f64::INFINITY, None, &mut |s| {
                        // Cut [t_in, t_out] (z - min.z) at the cells' z boundaries.
                        let mut t = s.t_in.max(0.0);
                        let end = s.t_out.min(max.z - min.z);
                        while t < end {
                            let cell = ((t / size.z) as usize).min(nz - 1);
                            let next = (((cell + 1) as f64) * size.z).min(end);
                            let next = if next <= t { end } else { next };
                            let (va, vb) = (s.value_at(t), s.value_at(next));
                            let integral = (next - t) * transfer.mean_density(va, vb);
                            if channels == 1 {
                                sums[cell] += integral;
                            } else {
                                let colour = transfer.mean_colour(va, vb);
                                for (c, sum) in
                                    sums[cell * channels..][..channels].iter_mut().enumerate()
                                {
                                    *sum += integral * colour.0[c];
                                }
                            }
                            t = next;
                        }
                        std::ops::ControlFlow::Continue(())
                    });
                }
                let area = size.x * size.y / (k * k) as f64;
                sums.iter_mut().for_each(|s| *s *= area);
                sums
            })
            .collect();
        let mut integrals = vec![0.0; self.count() * channels];
        for (column, sums) in columns.iter().enumerate() {
            for (iz, s) in sums.chunks_exact(channels).enumerate() {
                let at = self.index([column % nx, column / nx, iz]) * channels;
                integrals[at..at + channels].copy_from_slice(s);
            }
        }
        (integrals, k * k * nx * ny)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_over(max: DVec3, cells: usize, photons: u64) -> [usize; 3] {
        OpticalGrid::for_field(
            Bounds {
                min: DVec3::ZERO,
                max,
            },
            cells,
            photons,
        )
        .dims
    }

    /// The longest axis gets cbrt(min(cells, photons / 40)) cells (8 to 64), the others
    /// their share but at least six; a flat axis one.
    #[test]
    fn the_default_resolution_follows_the_photons_and_resolves_thin_axes() {
        // 500,000 photons allow 12,500 voxels: 23 along a cube's axes, whatever the mesh
        // holds beyond that.
        assert_eq!(grid_over(DVec3::ONE, 1_000_000, 500_000), [23; 3]);
        // A small mesh: no more voxels than cells.
        assert_eq!(grid_over(DVec3::ONE, 1_000, 4_000_000), [10; 3]);
        // A slab 0.2 thick: six across, not one.
        assert_eq!(
            grid_over(DVec3::new(2.0, 2.0, 0.2), 20_000, 500_000),
            [23, 23, 6]
        );
        // A flat field keeps one cell across.
        assert_eq!(
            grid_over(DVec3::new(1.0, 1.0, 0.0), 20_000, 500_000),
            [23, 23, 1]
        );
        // Few photons: at least 8 along the longest axis.
        assert_eq!(grid_over(DVec3::ONE, 1_000_000, 1_000), [8; 3]);
    }
}

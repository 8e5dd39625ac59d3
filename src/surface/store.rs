//! The irradiance store on surfaces: only light that scattered or bounced before arriving
//! (and the sky's, which has no shadow-ray term), by cell and side, as pass 1 deposits it.
//! Each triangle is cut into k(k+1)/2 cells on a k x k grid in its barycentric coordinates,
//! with k = ceil(sqrt(area) / cell size), so the resolution follows each surface's area:
//! a cell is a square of the grid (area 2A/k^2) or, along the long edge, half of one (A/k^2).
//! A cell's irradiance is its deposited power over its area (W/m^2). A hit does not take its
//! cell's value (the cells would show as facets wherever the stored light has a gradient) but
//! the interpolation of the grid's corners: corner v takes the irradiance of the cells that
//! contain it,
//!   E_v = sum_c P_c / sum_c A_c,
//! and a point is bilinear in its cell's four corners in the grid coordinates (b1 k, b2 k)
//! (linear in the three of a half cell). The result is continuous on each triangle, exact for
//! a constant irradiance and, in a cell whose corners are each surrounded by four squares
//! (off the two short edges and at least one square from the half cells), for a linear one
//! (the cells around such a corner lie symmetric about it); Lambertian radiance R E / pi.

use super::{SurfaceHit, Surfaces};
use crate::colour::Rgb;

#[derive(Debug, Clone)]
pub struct SurfaceStore {
    /// Per triangle: subdivision k and the index of its first cell.
    k: Vec<u32>,
    first: Vec<u32>,
    /// Power per cell and side: [2 * cell + side] (W per channel).
    power: Vec<Rgb>,
    pub cell_size: f64,
}

impl SurfaceStore {
    pub fn new(surfaces: &Surfaces, cell_size: f64) -> SurfaceStore {
        let mut k = Vec::with_capacity(surfaces.meshes.triangles.len());
        let mut first = Vec::with_capacity(k.capacity());
        let mut cells = 0u32;
        for tri in &surfaces.meshes.triangles {
            let n = subdivision(tri, cell_size);
            k.push(n);
            first.push(cells);
            cells += n * (n + 1) / 2;
        }
        SurfaceStore {
            k,
            first,
            power: vec![Rgb::BLACK; 2 * cells as usize],
            cell_size,
        }
    }

    pub fn cells(&self) -> usize {
        self.power.len() / 2
    }

    /// The cells [`SurfaceStore::new`] would make, without making them.
    pub fn cell_count(surfaces: &Surfaces, cell_size: f64) -> usize {
        surfaces
            .meshes
            .triangles
            .iter()
            .map(|tri| {
                let k = subdivision(tri, cell_size) as usize;
                k * (k + 1) / 2
            })
            .sum()
    }

    /// The power per cell and side (W), [2 * cell + side]: what pass 1 deposited, and what a
    /// saved illumination keeps.
    pub fn power(&self) -> &[Rgb] {
        &self.power
    }

    /// The store of the same surfaces and cell size with the power a saved illumination
    /// kept ([`SurfaceStore::power`]); the store unchanged if the power does not fit it.
    pub fn with_power(self, power: Vec<Rgb>) -> Result<SurfaceStore, SurfaceStore> {
        if power.len() == self.power.len() {
            Ok(SurfaceStore { power, ..self })
        } else {
            Err(self)
        }
    }

    /// The cell of a hit, with its row i and column j on the triangle's grid.
    fn locate(&self, hit: &SurfaceHit) -> (usize, u32, u32, u32) {
        let t = hit.triangle as usize;
        let k = self.k[t];
        let mut i = ((hit.b1 * f64::from(k)) as u32).min(k - 1);
        let mut j = ((hit.b2 * f64::from(k)) as u32).min(k - 1);
        while i + j > k - 1 {
            if i > j { i -= 1 } else { j -= 1 }
        }
        (self.cell(t, i, j), i, j, k)
    }

    /// The index of cell (i, j) of triangle t (i + j <= k - 1).
    fn cell(&self, t: usize, i: u32, j: u32) -> usize {
        // Rows hold k, k - 1, ... cells: row i starts at i k - i (i - 1) / 2.
        let row_start = i * self.k[t] - i * i.saturating_sub(1) / 2;
        (self.first[t] + row_start + j) as usize
    }

    /// The index of a hit's cell on a side (0: the front, where the normal points; 1: back).
    pub fn index(&self, hit: &SurfaceHit, side: usize) -> usize {
        2 * self.locate(hit).0 + side
    }

    /// Adds pass-1 deposits: the power per entry (index from [`SurfaceStore::index`], W).
    pub fn deposit(&mut self, deposits: &[Rgb]) {
        for (power, &w) in self.power.iter_mut().zip(deposits) {
            *power += w;
        }
    }

    /// Stored irradiance (W/m^2) at a hit on a side, interpolated between the corners of its
    /// cell (see the module doc).
    pub fn irradiance(&self, surfaces: &Surfaces, hit: &SurfaceHit, side: usize) -> Rgb {
        let (_, i, j, k) = self.locate(hit);
        let t = hit.triangle as usize;
        let square_area = 2.0 * surfaces.triangle(hit.triangle).area() / f64::from(k).powi(2);
        let corner = |a: u32, b: u32| self.corner_irradiance(t, (a, b), side, square_area);
        let half = i + j + 1 == k;
        let k = f64::from(k);
        let u = (hit.b1 * k - f64::from(i)).clamp(0.0, 1.0);
        let w = (hit.b2 * k - f64::from(j)).clamp(0.0, 1.0);
        if half {
            // A half cell along the long edge: corners (i, j), (i + 1, j), (i, j + 1).
            let excess = (u + w - 1.0).max(0.0);
            let (u, w) = (u - 0.5 * excess, w - 0.5 * excess);
            (1.0 - u - w) * corner(i, j) + u * corner(i + 1, j) + w * corner(i, j + 1)
        } else {
            let low = (1.0 - u) * corner(i, j) + u * corner(i + 1, j);
            let high = (1.0 - u) * corner(i, j + 1) + u * corner(i + 1, j + 1);
            (1.0 - w) * low + w * high
        }
    }

    /// E_v = sum P_c / sum A_c over the cells of triangle t that contain corner (a, b) of its
    /// grid (a + b <= k): the cells (i, j) of rows a - 1 and a and columns b - 1 and b that
    /// exist (i + j <= k - 1). Each contains the corner: a half cell (i + j = k - 1) misses
    /// only its corner (i + 1, j + 1), where a + b would be k + 1.
    fn corner_irradiance(&self, t: usize, (a, b): (u32, u32), side: usize, square: f64) -> Rgb {
        let k = self.k[t];
        debug_assert!(a + b <= k, "corner ({a}, {b}) off a grid of {k}");
        let (mut power, mut area) = (Rgb::BLACK, 0.0);
        for i in a.saturating_sub(1)..=a.min(k - 1) {
            for j in b.saturating_sub(1)..=b.min(k - 1) {
                if i + j > k - 1 {
                    continue;
                }
                power += self.power[2 * self.cell(t, i, j) + side];
                area += if i + j == k - 1 { 0.5 * square } else { square };
            }
        }
        if area > 0.0 { power / area } else { Rgb::BLACK }
    }

    pub fn memory_bytes(&self) -> usize {
        self.power.capacity() * 24 + self.k.capacity() * 4 + self.first.capacity() * 4
    }
}

/// k of a triangle's k x k grid: ceil(sqrt(area) / cell size), 1 to 1024.
fn subdivision(tri: &super::Triangle, cell_size: f64) -> u32 {
    ((tri.area().sqrt() / cell_size).ceil() as u32).clamp(1, 1024)
}

#[cfg(test)]
mod tests {
    use glam::DVec3;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    use super::*;
    use crate::surface::{Material, SurfaceMeshes, Triangle};

    /// A floor of two triangles, 6 m by 4 m at z = -1, with cells about 0.2 m wide.
    fn floor() -> (Surfaces, SurfaceStore) {
        let corner = |x: f64, y: f64| DVec3::new(x, y, -1.0);
        let triangle = |vertices| Triangle {
            vertices,
            uv: None,
            material: 0,
        };
        let surfaces = Surfaces::new(SurfaceMeshes {
            triangles: vec![
                triangle([corner(-3.0, -2.0), corner(3.0, -2.0), corner(3.0, 2.0)]),
                triangle([corner(-3.0, -2.0), corner(3.0, 2.0), corner(-3.0, 2.0)]),
            ],
            materials: vec![Material {
                reflectance: Rgb::grey(0.8),
                texture: None,
            }],
            ..Default::default()
        });
        let store = SurfaceStore::new(&surfaces, 0.2);
        (surfaces, store)
    }

    /// Deposits the power of irradiance `e` on every cell of both sides: e at the cell's
    /// centroid times its area (exact for a linear e), in channel R, twice that in G and 0 in
    /// B (the channels are interpolated alike).
    fn deposit_field(surfaces: &Surfaces, store: &mut SurfaceStore, e: impl Fn(DVec3) -> f64) {
        for t in 0..store.k.len() {
            let tri = surfaces.triangle(t as u32);
            let k = store.k[t];
            let square = 2.0 * tri.area() / f64::from(k).powi(2);
            for i in 0..k {
                for j in 0..k - i {
                    let half = i + j == k - 1;
                    let offset = if half { 1.0 / 3.0 } else { 0.5 };
                    let k = f64::from(k);
                    let centroid = point(
                        tri,
                        (f64::from(i) + offset) / k,
                        (f64::from(j) + offset) / k,
                    );
                    let area = if half { 0.5 * square } else { square };
                    let cell = store.cell(t, i, j);
                    for side in 0..2 {
                        let p = e(centroid) * area;
                        store.power[2 * cell + side] = Rgb([p, 2.0 * p, 0.0]);
                    }
                }
            }
        }
    }

    fn random_hit(rng: &mut StdRng, triangle: u32) -> SurfaceHit {
        let (mut b1, mut b2) = (rng.random::<f64>(), rng.random::<f64>());
        if b1 + b2 > 1.0 {
            (b1, b2) = (1.0 - b1, 1.0 - b2);
        }
        SurfaceHit {
            t: 1.0,
            triangle,
            b1,
            b2,
        }
    }

    /// The point with barycentric coordinates (b1, b2) on a triangle (as a hit's).
    fn point(triangle: &Triangle, b1: f64, b2: f64) -> DVec3 {
        let [v0, v1, v2] = triangle.vertices;
        (1.0 - b1 - b2) * v0 + b1 * v1 + b2 * v2
    }

    /// A constant irradiance comes back everywhere, edges and half cells included; a linear
    /// one exactly in every cell whose four corners are each surrounded by four squares (where
    /// the cells' values alone are off by the gradient times up to half a cell).
    #[test]
    fn the_interpolated_irradiance_is_exact_for_constant_and_linear_light() {
        let (surfaces, mut store) = floor();
        let mut rng = StdRng::seed_from_u64(3);
        deposit_field(&surfaces, &mut store, |_| 2.5);
        for n in 0..20_000 {
            let hit = random_hit(&mut rng, n % 2);
            for side in 0..2 {
                let [e, e2, e3] = store.irradiance(&surfaces, &hit, side).0;
                assert!((e - 2.5).abs() < 1e-12, "{hit:?}: {e}");
                assert!((e2 - 5.0).abs() < 1e-12 && e3 == 0.0, "{hit:?}: {e2} {e3}");
            }
        }
        let linear = |p: DVec3| 3.0 + 0.5 * p.x - 0.25 * p.y;
        deposit_field(&surfaces, &mut store, linear);
        let mut interior = 0;
        for n in 0..20_000 {
            let hit = random_hit(&mut rng, n % 2);
            let (_, i, j, k) = store.locate(&hit);
            if i == 0 || j == 0 || i + j + 4 > k {
                continue;
            }
            interior += 1;
            let e = store.irradiance(&surfaces, &hit, 1).0[0];
            let want = linear(point(surfaces.triangle(hit.triangle), hit.b1, hit.b2));
            assert!((e - want).abs() < 1e-12 * want, "{hit:?}: {e} vs {want}");
        }
        assert!(interior > 10_000, "only {interior} hits off the edges");
    }

    /// Noisy deposits still give an irradiance without jumps: on both sides of the grid's
    /// lines b1 = m / k and b2 = m / k, on both triangles and both sides, through squares and
    /// the half cells along the long edge, the values meet (the cells alone jump there).
    #[test]
    fn the_interpolated_irradiance_is_continuous_across_cells() {
        let (surfaces, mut store) = floor();
        let mut rng = StdRng::seed_from_u64(4);
        for p in store.power.iter_mut() {
            *p = Rgb::grey(rng.random::<f64>());
        }
        let gap = 1e-12;
        let (mut jumps_before, mut checked, mut largest) = (0, 0, 0f64);
        for n in 0..40_000 {
            let (triangle, side, across_b1) = (n % 2, (n / 2 % 2) as usize, n / 4 % 2 == 0);
            let k = f64::from(store.k[triangle as usize]);
            // A point on a grid line (b1 or b2 = m / k), then one a hair to each side of it.
            let m = f64::from(rng.random_range(1..store.k[triangle as usize]));
            let along = rng.random::<f64>() * (1.0 - m / k);
            let hit = |offset: f64| {
                let (b1, b2) = if across_b1 {
                    (m / k + offset, along)
                } else {
                    (along, m / k + offset)
                };
                SurfaceHit {
                    t: 1.0,
                    triangle,
                    b1,
                    b2,
                }
            };
            let (below, above) = (hit(-gap), hit(gap));
            if above.b1 + above.b2 > 1.0 {
                continue;
            }
            checked += 1;
            let (e0, e1) = (
                store.irradiance(&surfaces, &below, side).0[0],
                store.irradiance(&surfaces, &above, side).0[0],
            );
            largest = largest.max((e0 - e1).abs() / e0.max(e1));
            let cell_value = |hit: &SurfaceHit| store.power[2 * store.locate(hit).0 + side];
            jumps_before += usize::from(cell_value(&below) != cell_value(&above));
        }
        assert!(
            largest < 1e-8,
            "a jump of {largest} (relative) across a grid line"
        );
        assert!(
            checked > 20_000 && jumps_before > checked / 2,
            "{checked} {jumps_before}"
        );
    }
}

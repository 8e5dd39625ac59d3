//! The irradiance store on surfaces: only light that scattered or bounced before arriving
//! (and the sky's, which has no shadow-ray term), by cell and side, as pass 1 deposits it.
//! Each triangle is cut into k(k+1)/2 cells on a k x k grid in its barycentric coordinates,
//! with k = ceil(sqrt(area) / cell size), so the resolution follows each surface's area:
//! a cell is a square of the grid (area 2A/k^2) or, along the long edge, half of one (A/k^2).
//! Irradiance E = deposited power / cell area (W/m^2); Lambertian radiance R E / pi.

use super::{SurfaceHit, Surfaces};

#[derive(Debug, Clone)]
pub struct SurfaceStore {
    /// Per triangle: subdivision k and the index of its first cell.
    k: Vec<u32>,
    first: Vec<u32>,
    /// Power per cell and side: [2 * cell + side] (W).
    power: Vec<f64>,
    pub cell_size: f64,
}

impl SurfaceStore {
    pub fn new(surfaces: &Surfaces, cell_size: f64) -> SurfaceStore {
        let mut k = Vec::with_capacity(surfaces.meshes.triangles.len());
        let mut first = Vec::with_capacity(k.capacity());
        let mut cells = 0u32;
        for tri in &surfaces.meshes.triangles {
            let n = ((tri.area().sqrt() / cell_size).ceil() as u32).clamp(1, 1024);
            k.push(n);
            first.push(cells);
            cells += n * (n + 1) / 2;
        }
        SurfaceStore {
            k,
            first,
            power: vec![0.0; 2 * cells as usize],
            cell_size,
        }
    }

    pub fn cells(&self) -> usize {
        self.power.len() / 2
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
        // Rows hold k, k - 1, ... cells: row i starts at i k - i (i - 1) / 2.
        let row_start = i * k - i * i.saturating_sub(1) / 2;
        let index = self.first[t] + row_start + j;
        (index as usize, i, j, k)
    }

    /// The index of a hit's cell on a side (0: the front, where the normal points; 1: back).
    pub fn index(&self, hit: &SurfaceHit, side: usize) -> usize {
        2 * self.locate(hit).0 + side
    }

    /// Adds pass-1 deposits (index from [`SurfaceStore::index`], power in W).
    pub fn deposit(&mut self, deposits: impl IntoIterator<Item = (u32, f64)>) {
        for (index, w) in deposits {
            self.power[index as usize] += w;
        }
    }

    /// Stored irradiance (W/m^2) at a hit on a side.
    pub fn irradiance(&self, surfaces: &Surfaces, hit: &SurfaceHit, side: usize) -> f64 {
        let (cell, i, j, k) = self.locate(hit);
        let area = surfaces.triangle(hit.triangle).area();
        let k2 = f64::from(k) * f64::from(k);
        let cell_area = if i + j + 1 == k {
            area / k2
        } else {
            2.0 * area / k2
        };
        if cell_area > 0.0 {
            self.power[2 * cell + side] / cell_area
        } else {
            0.0
        }
    }

    pub fn memory_bytes(&self) -> usize {
        self.power.capacity() * 8 + self.k.capacity() * 4 + self.first.capacity() * 4
    }
}

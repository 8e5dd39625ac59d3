//! The optical-voxel store where the two passes meet (DESIGN.md §3): scattered power by
//! incoming-direction bin, S_j, and the in-scattered radiance by outgoing bin,
//!   Ls[j][n] = sum_m Phi[m][n] P[j][m] / S_j      (W / (m^2 sr) per unit sigma_s path).

use glam::DVec3;

use super::optical_grid::OpticalGrid;
use crate::optics::bins::DirectionBins;

#[derive(Debug, Clone)]
pub struct Illumination {
    pub grid: OpticalGrid,
    pub bins: DirectionBins,
    /// P[j * bins + m]: power scattered in cell j by light arriving along bin m (W).
    pub power: Vec<f64>,
    /// S_j = int over C_j of sigma_s dV (m^2).
    pub sigma_s_volume: Vec<f64>,
    /// Ls[j * bins + n] (W / (m^2 sr)).
    radiance: Vec<f32>,
}

impl Illumination {
    /// The store from pass 1's deposits, converted to radiance with the phase matrix.
    pub fn new(grid: OpticalGrid, bins: DirectionBins, power: Vec<f64>, sigma_s_volume: Vec<f64>, phase_matrix: &[f64]) -> Illumination {
        let nb = bins.count();
        let mut radiance = vec![0f32; power.len()];
        for j in 0..grid.count() {
            let s = sigma_s_volume[j];
            if s <= 0.0 {
                continue;
            }
            let p = &power[j * nb..(j + 1) * nb];
            if p.iter().all(|&x| x == 0.0) {
                continue;
            }
            for n in 0..nb {
                let sum: f64 = (0..nb).map(|m| phase_matrix[m * nb + n] * p[m]).sum();
                radiance[j * nb + n] = (sum / s) as f32;
            }
        }
        Illumination { grid, bins, power, sigma_s_volume, radiance }
    }

    /// Ls at p leaving along unit w_out: trilinear over the centres of cells that hold
    /// medium (weights renormalised over them, so the edge of the haze is not darkened by
    /// empty neighbours), bilinear between bin centres in direction.
    pub fn radiance(&self, p: DVec3, w_out: DVec3) -> f64 {
        let nb = self.bins.count();
        let directions = self.bins.interpolation(w_out);
        let mut total = 0.0;
        let mut weight = 0.0;
        for (cell, w) in self.grid.trilinear(p) {
            if w == 0.0 || self.sigma_s_volume[cell] <= 0.0 {
                continue;
            }
            let base = cell * nb;
            let l: f64 = if nb == 1 {
                f64::from(self.radiance[base])
            } else {
                directions.iter().map(|&(n, wd)| wd * f64::from(self.radiance[base + n])).sum()
            };
            total += w * l;
            weight += w;
        }
        if weight > 0.0 { total / weight } else { 0.0 }
    }

    pub fn memory_bytes(&self) -> usize {
        self.power.capacity() * 8 + self.sigma_s_volume.capacity() * 8 + self.radiance.capacity() * 4
    }
}

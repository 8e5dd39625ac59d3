//! Direction bins on the sphere (DESIGN.md §3): n_theta parallels equal in cos(theta) (theta
//! from +z) times n_phi meridians, so every bin has the solid angle 4 pi / (n_theta n_phi).
//! Also the phase matrix Phi[m][n], the mean of p(w_in . w_out) over B_m x B_n.

use std::f64::consts::PI;

use glam::DVec3;
use rayon::prelude::*;

use super::phase::Phase;

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct DirectionBins {
    pub n_theta: usize,
    pub n_phi: usize,
}

impl DirectionBins {
    pub const ONE: DirectionBins = DirectionBins {
        n_theta: 1,
        n_phi: 1,
    };

    pub fn count(&self) -> usize {
        self.n_theta * self.n_phi
    }

    /// Solid angle of every bin, 4 pi / count (sr).
    pub fn solid_angle(&self) -> f64 {
        4.0 * PI / self.count() as f64
    }

    /// (cos theta, phi in [0, 2 pi)) of a unit direction.
    fn coordinates(w: DVec3) -> (f64, f64) {
        let phi = w.y.atan2(w.x);
        (
            w.z.clamp(-1.0, 1.0),
            if phi < 0.0 { phi + 2.0 * PI } else { phi },
        )
    }

    /// The bin of unit direction w.
    #[inline]
    pub fn bin(&self, w: DVec3) -> usize {
        let (mu, phi) = Self::coordinates(w);
        let i = (((mu + 1.0) * 0.5 * self.n_theta as f64) as usize).min(self.n_theta - 1);
        let j = ((phi / (2.0 * PI) * self.n_phi as f64) as usize).min(self.n_phi - 1);
        i * self.n_phi + j
    }

    /// The direction at fractional position (a, b) in [0, 1]^2 of bin m (uniform in solid
    /// angle for uniform (a, b)).
    pub fn direction_in(&self, m: usize, a: f64, b: f64) -> DVec3 {
        let (i, j) = (m / self.n_phi, m % self.n_phi);
        let mu = -1.0 + 2.0 * (i as f64 + a) / self.n_theta as f64;
        let phi = 2.0 * PI * (j as f64 + b) / self.n_phi as f64;
        let r = (1.0 - mu * mu).max(0.0).sqrt();
        DVec3::new(r * phi.cos(), r * phi.sin(), mu)
    }

    /// Bilinear interpolation between bin centres in (cos theta, phi), wrapping in phi and
    /// clamping in cos theta: up to four (bin, weight) pairs with weights summing to 1.
    pub fn interpolation(&self, w: DVec3) -> [(usize, f64); 4] {
        let (mu, phi) = Self::coordinates(w);
        let x =
            ((mu + 1.0) * 0.5 * self.n_theta as f64 - 0.5).clamp(0.0, (self.n_theta - 1) as f64);
        let y = phi / (2.0 * PI) * self.n_phi as f64 - 0.5;
        let (i0, fx) = (x.floor() as usize, x - x.floor());
        let i1 = (i0 + 1).min(self.n_theta - 1);
        let y0 = y.floor();
        let fy = y - y0;
        let wrap = |j: f64| (j.rem_euclid(self.n_phi as f64) as usize).min(self.n_phi - 1);
        let (j0, j1) = (wrap(y0), wrap(y0 + 1.0));
        [
            (i0 * self.n_phi + j0, (1.0 - fx) * (1.0 - fy)),
            (i0 * self.n_phi + j1, (1.0 - fx) * fy),
            (i1 * self.n_phi + j0, fx * (1.0 - fy)),
            (i1 * self.n_phi + j1, fx * fy),
        ]
    }

    /// Phi[m][n] = mean over w_in in B_m, w_out in B_n of p(w_in . w_out) (1/sr), by a
    /// q x q stratified midpoint rule in each bin; each row is then scaled so that
    /// sum_n Phi[m][n] |B_n| = 1 exactly (what scatters out of B_m is all redistributed).
    pub fn phase_matrix(&self, phase: &Phase, q: usize) -> Vec<f64> {
        let n = self.count();
        if phase.is_isotropic() {
            return vec![1.0 / (4.0 * PI); n * n];
        }
        let points: Vec<Vec<DVec3>> = (0..n)
            .map(|m| {
                (0..q * q)
                    .map(|k| {
                        let (a, b) = ((k / q) as f64 + 0.5, (k % q) as f64 + 0.5);
                        self.direction_in(m, a / q as f64, b / q as f64)
                    })
                    .collect()
            })
            .collect();
        // Rows in parallel: each is computed and scaled on its own, so the bits do not
        // depend on the threads.
        let mut matrix = vec![0.0; n * n];
        matrix.par_chunks_mut(n).enumerate().for_each(|(m, row)| {
            for (k, entry) in row.iter_mut().enumerate() {
                let mut sum = 0.0;
                for a in &points[m] {
                    for b in &points[k] {
                        sum += phase.value(a.dot(*b));
                    }
                }
                *entry = sum / (q * q * q * q) as f64;
            }
            let total: f64 = row.iter().sum::<f64>() * self.solid_angle();
            if total > 0.0 {
                row.iter_mut().for_each(|v| *v /= total);
            }
        });
        matrix
    }

    /// The default resolution for a phase function: one bin when isotropic, else parallels
    /// enough to resolve the lobe's width, about 4 + 12 |mean cosine|, and twice as many
    /// meridians.
    pub fn for_phase(phase: &Phase) -> DirectionBins {
        if phase.is_isotropic() {
            return DirectionBins::ONE;
        }
        let n_theta = (4.0 + 12.0 * phase.mean_cosine().abs()).round() as usize;
        DirectionBins {
            n_theta,
            n_phi: 2 * n_theta,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optics::phase::Lobe;

    #[test]
    fn bins_cover_the_sphere_with_equal_solid_angle() {
        let bins = DirectionBins {
            n_theta: 6,
            n_phi: 12,
        };
        let mut counts = vec![0usize; bins.count()];
        let n = 600_000;
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..n {
            let mu = 2.0 * next() - 1.0;
            let phi = 2.0 * PI * next();
            let r = (1.0 - mu * mu).sqrt();
            counts[bins.bin(DVec3::new(r * phi.cos(), r * phi.sin(), mu))] += 1;
        }
        let expected = n as f64 / bins.count() as f64;
        for c in counts {
            assert!(
                (c as f64 - expected).abs() < 5.0 * expected.sqrt(),
                "{c} vs {expected}"
            );
        }
        for m in 0..bins.count() {
            assert_eq!(bins.bin(bins.direction_in(m, 0.5, 0.5)), m);
        }
    }

    #[test]
    fn interpolation_weights_sum_to_one_and_hit_bin_centres() {
        let bins = DirectionBins {
            n_theta: 5,
            n_phi: 8,
        };
        for m in 0..bins.count() {
            let centre = bins.direction_in(m, 0.5, 0.5);
            let w = bins.interpolation(centre);
            assert!((w.iter().map(|x| x.1).sum::<f64>() - 1.0).abs() < 1e-12);
            let at_m: f64 = w.iter().filter(|x| x.0 == m).map(|x| x.1).sum();
            assert!((at_m - 1.0).abs() < 1e-9, "bin {m}: {w:?}");
        }
    }

    #[test]
    fn phase_matrix_rows_conserve_energy_and_follow_the_lobe() {
        let bins = DirectionBins {
            n_theta: 6,
            n_phi: 12,
        };
        let phase = Phase::lobe(Lobe::HenyeyGreenstein(0.6));
        let phi = bins.phase_matrix(&phase, 4);
        let n = bins.count();
        for m in 0..n {
            let row: f64 = phi[m * n..(m + 1) * n].iter().sum::<f64>() * bins.solid_angle();
            assert!((row - 1.0).abs() < 1e-12);
            // Forward scattering: the largest entry of a row is its own bin.
            let max = (0..n)
                .max_by(|&a, &b| phi[m * n + a].total_cmp(&phi[m * n + b]))
                .unwrap();
            assert_eq!(max, m);
        }
    }
}

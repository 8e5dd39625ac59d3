//! Tet shape quality: the mean ratio
//!   eta = 12 (3 V)^(2/3) / sum_{i<j} l_ij^2,
//! which is 1 for the regular tet and falls to 0 as the tet flattens into a sliver, a needle
//! or a cap (Liu & Joe 1994). Slivers matter here because the walk crosses them with very
//! short segments, and users want to know how many their mesher left.

use super::TetMesh;

/// Shape statistics of a mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct QualityStats {
    pub total_volume: f64,
    pub min_volume: f64,
    pub max_volume: f64,
    /// Smallest and mean mean-ratio over non-degenerate tets.
    pub min_quality: f64,
    pub mean_quality: f64,
    /// Tets with mean ratio below 0.1 (slivers and needles), degenerate ones included.
    pub poor_tets: usize,
}

/// The mean ratio of the tet with corners p (see the module doc).
pub fn mean_ratio(p: [glam::DVec3; 4], volume: f64) -> f64 {
    let mut sum_sq = 0.0;
    for i in 0..4 {
        for j in i + 1..4 {
            sum_sq += (p[i] - p[j]).length_squared();
        }
    }
    if sum_sq == 0.0 {
        return 0.0;
    }
    12.0 * (3.0 * volume.abs()).powf(2.0 / 3.0) / sum_sq
}

impl QualityStats {
    pub(super) fn of(mesh: &TetMesh) -> QualityStats {
        let mut stats = QualityStats {
            total_volume: 0.0,
            min_volume: f64::INFINITY,
            max_volume: 0.0,
            min_quality: f64::INFINITY,
            mean_quality: 0.0,
            poor_tets: 0,
        };
        let mut counted = 0usize;
        for t in 0..mesh.tet_count() as u32 {
            let volume = mesh.volume(t);
            let quality = mean_ratio(mesh.tet_points(t), volume);
            stats.total_volume += volume;
            stats.min_volume = stats.min_volume.min(volume);
            stats.max_volume = stats.max_volume.max(volume);
            if quality < 0.1 {
                stats.poor_tets += 1;
            }
            if volume > 0.0 {
                stats.min_quality = stats.min_quality.min(quality);
                stats.mean_quality += quality;
                counted += 1;
            }
        }
        if counted > 0 {
            stats.mean_quality /= counted as f64;
        } else {
            stats.min_quality = 0.0;
        }
        if mesh.tet_count() == 0 {
            stats.min_volume = 0.0;
        }
        stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn the_regular_tet_has_mean_ratio_one() {
        let p = [
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(1.0, -1.0, -1.0),
            DVec3::new(-1.0, 1.0, -1.0),
            DVec3::new(-1.0, -1.0, 1.0),
        ];
        let volume = crate::geometry::orient3d(p[0], p[1], p[2], p[3]).abs() / 6.0;
        assert!((mean_ratio(p, volume) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_sliver_has_mean_ratio_near_zero() {
        let p = [
            DVec3::ZERO,
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 1e-4),
            DVec3::new(0.0, 1.0, 0.0),
        ];
        let volume = crate::geometry::orient3d(p[0], p[1], p[2], p[3]).abs() / 6.0;
        assert!(mean_ratio(p, volume) < 1e-2);
    }
}

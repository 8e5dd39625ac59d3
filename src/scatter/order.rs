//! Insertion order for incremental Delaunay: biased randomised insertion order (BRIO,
//! Amenta, Choi & Rote 2003) with each round sorted along a 3D Hilbert curve.
//!
//! A point goes into round r with probability 2^-(R-r) (the last round holds about half of
//! the points, the one before a quarter, ...): each round is a random sample that roughly
//! doubles the set, which keeps the expected cavity sizes of a random order, and the Hilbert
//! sort inside a round keeps every point location walk a few steps from the last one.

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use crate::geometry::Bounds;
use crate::hilbert::{BITS, hilbert_index};

/// Rounds at most; the first holds the points left over by the geometric draw.
const ROUNDS: u32 = 32;

/// A BRIO permutation of the point indices, reproducible from `seed`.
pub fn brio(points: &[DVec3], seed: u64) -> Vec<u32> {
    let bounds = Bounds::from_points(points.iter().filter(|p| p.is_finite()));
    let extent = bounds.diagonal().max_element();
    let scale = if extent > 0.0 {
        f64::from((1u32 << BITS) - 1) / extent
    } else {
        0.0
    };
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let rounds: Vec<u32> = points
        .iter()
        .map(|_| ROUNDS - 1 - rng.random::<u32>().trailing_zeros().min(ROUNDS - 1))
        .collect();
    let mut keyed: Vec<(u64, u32)> = points
        .par_iter()
        .zip(rounds.par_iter())
        .enumerate()
        .map(|(i, (p, &round))| {
            let q = if p.is_finite() {
                ((*p - bounds.min) * scale).as_uvec3().to_array()
            } else {
                [0; 3]
            };
            (u64::from(round) << (3 * BITS) | hilbert_index(q), i as u32)
        })
        .collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brio_is_a_permutation() {
        let points: Vec<DVec3> = (0..1000)
            .map(|i| {
                DVec3::new(
                    f64::from(i % 10),
                    f64::from(i / 10 % 10),
                    f64::from(i / 100),
                )
            })
            .collect();
        let mut order = brio(&points, 7);
        assert_eq!(order, brio(&points, 7));
        order.sort_unstable();
        assert_eq!(order, (0..1000).collect::<Vec<u32>>());
    }
}

//! Insertion order for incremental Delaunay: biased randomised insertion order (BRIO,
//! Amenta, Choi & Rote 2003) with each round sorted along a 3D Hilbert curve.
//!
//! A point goes into round r with probability 2^-(R-r) (the last round holds about half of
//! the points, the one before a quarter, ...): each round is a random sample that roughly
//! doubles the set, which keeps the expected cavity sizes of a random order, and the Hilbert
//! sort inside a round keeps every point location walk a few steps from the last one.

use glam::DVec3;
use rand::{Rng, SeedableRng};

use crate::hilbert::{KEY_BITS, hilbert_keys, order_by};

/// Rounds at most; the first holds the points left over by the geometric draw.
const ROUNDS: u32 = 32;

/// A BRIO permutation of the point indices, reproducible from `seed`.
pub fn brio(points: &[DVec3], seed: u64) -> Vec<u32> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let keys: Vec<u64> = hilbert_keys(points)
        .into_iter()
        .map(|key| {
            let round = ROUNDS - 1 - rng.random::<u32>().trailing_zeros().min(ROUNDS - 1);
            u64::from(round) << KEY_BITS | key
        })
        .collect();
    order_by(&keys)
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

//! Positions along a 3D Hilbert curve: the order that puts points near each other in space
//! near each other in memory (Delaunay insertion, mesh renumbering).

use glam::DVec3;
use rayon::prelude::*;

use crate::geometry::Bounds;

/// Bits per axis of a key.
const BITS: u32 = 19;
/// Bits of a key (3 x 19 = 57): the bits above stay free (BRIO puts its round there).
pub const KEY_BITS: u32 = 3 * BITS;

/// The Hilbert key of each point: its position along the curve over the points' bounding
/// cube, quantised to 2^19 per axis (non-finite points get key 0).
pub fn hilbert_keys(points: &[DVec3]) -> Vec<u64> {
    let key = key_in_bounding_cube(points);
    points.par_iter().map(key).collect()
}

/// The key of a point along the curve over the bounding cube of `points` (see
/// [`hilbert_keys`]).
fn key_in_bounding_cube(points: &[DVec3]) -> impl Fn(&DVec3) -> u64 + Sync {
    let bounds = Bounds::from_points(points.iter().filter(|p| p.is_finite()));
    let extent = bounds.diagonal().max_element();
    let scale = if extent > 0.0 {
        f64::from((1u32 << BITS) - 1) / extent
    } else {
        0.0
    };
    move |p: &DVec3| {
        if p.is_finite() {
            hilbert_index(((*p - bounds.min) * scale).as_uvec3().to_array())
        } else {
            0
        }
    }
}

/// The indices sorted by `keys`, ties in index order.
pub fn order_by(keys: &[u64]) -> Vec<u32> {
    let mut keyed: Vec<(u64, u32)> = keys.iter().zip(0u32..).map(|(&k, i)| (k, i)).collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// The indices of `points` sorted along a 3D Hilbert curve over their bounding cube
/// (ties in index order): neighbours in space become neighbours in memory.
pub fn hilbert_order(points: &[DVec3]) -> Vec<u32> {
    order_by(&hilbert_keys(points))
}

/// [`hilbert_order`] on the calling thread alone, for a task that already runs beside
/// others (a parallel job of its own would let this thread take up another task meanwhile).
pub fn hilbert_order_serial(points: &[DVec3]) -> Vec<u32> {
    let key = key_in_bounding_cube(points);
    let mut keyed: Vec<(u64, u32)> = points
        .iter()
        .zip(0u32..)
        .map(|(p, i)| (key(p), i))
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// The position of lattice point `x` (each coordinate below 2^BITS) along the 3D Hilbert
/// curve (Skilling 2004: the coordinates are turned into the curve's "transpose" by
/// undoing the excess rotations and Gray-coding, then interleaved bit by bit).
fn hilbert_index(mut x: [u32; 3]) -> u64 {
    let top = 1u32 << (BITS - 1);
    let mut q = top;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    x[1] ^= x[0];
    x[2] ^= x[1];
    let mut t = 0;
    q = top;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    for v in &mut x {
        *v ^= t;
    }
    let mut index = 0u64;
    for bit in (0..BITS).rev() {
        for v in x {
            index = index << 1 | u64::from(v >> bit & 1);
        }
    }
    index
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Consecutive cells of the curve are face neighbours: the 8^3 lattice visited in key
    /// order moves by exactly one step along one axis each time.
    #[test]
    fn hilbert_curve_steps_to_face_neighbours() {
        let n = 8u32;
        let shift = BITS - 3;
        let mut cells: Vec<(u64, [u32; 3])> = (0..n * n * n)
            .map(|i| {
                let c = [i % n, i / n % n, i / (n * n)];
                (hilbert_index(c.map(|v| v << shift)), c)
            })
            .collect();
        cells.sort_unstable();
        cells.dedup_by_key(|c| c.0);
        assert_eq!(cells.len(), 512, "keys are distinct");
        for pair in cells.windows(2) {
            let step: u32 = (0..3).map(|k| pair[0].1[k].abs_diff(pair[1].1[k])).sum();
            assert_eq!(step, 1, "{:?} -> {:?}", pair[0].1, pair[1].1);
        }
    }

    #[test]
    fn the_order_is_a_permutation() {
        let points: Vec<DVec3> = (0..1000)
            .map(|i| {
                DVec3::new(
                    f64::from(i % 10),
                    f64::from(i / 10 % 10),
                    f64::from(i / 100),
                )
            })
            .collect();
        let mut order = hilbert_order(&points);
        order.sort_unstable();
        assert_eq!(order, (0..1000).collect::<Vec<u32>>());
    }

    /// The order on one thread is the parallel one, ties (repeated points, non-finite ones
    /// at key 0) in index order included.
    #[test]
    fn the_serial_order_is_the_parallel_one() {
        let mut points: Vec<DVec3> = (0..3000)
            .map(|i| {
                let i = f64::from(i % 2000);
                DVec3::new((i * 0.37).sin(), (i * 0.11).cos() * 3.0, i * 1e-3)
            })
            .collect();
        points[17] = DVec3::new(f64::NAN, 0.0, 0.0);
        points[2500] = DVec3::splat(f64::INFINITY);
        let serial = hilbert_order_serial(&points);
        assert_eq!(serial, hilbert_order(&points));
        assert_eq!(
            serial[0], 17,
            "a non-finite point takes key 0, the first index first"
        );
    }
}

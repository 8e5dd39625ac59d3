//! Random streams: one per photon chunk (pass 1) and one per pixel (pass 2, the path
//! tracer), each from (seed, stream index), so that no result depends on which thread ran
//! which stream or on how many threads there are.

use rand::SeedableRng;
use rand::rngs::StdRng;

/// The random stream for (seed, stream index), decorrelated by SplitMix64 finalisation:
/// z = seed ^ (stream * 0x9e3779b97f4a7c15), then z ^= z >> 30, z *= 0xbf58476d1ce4e5b9,
/// z ^= z >> 27, z *= 0x94d049bb133111eb, and the generator seeded with z ^ (z >> 31).
pub fn stream_rng(seed: u64, stream: u64) -> StdRng {
    let mut z = seed ^ stream.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    StdRng::seed_from_u64(z ^ (z >> 31))
}

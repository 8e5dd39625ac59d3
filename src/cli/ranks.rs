//! The processes one render (or `converge`) runs on: this one alone, or, built with
//! `--features mpi` and started by `mpirun -np N meshhaze ...`, MPI's N ranks. Every rank
//! loads the mesh and prepares the scene; pass 1's chunks are shared in blocks and its exact
//! sums added on every rank (all-reduce), so each holds the whole illumination; the node
//! shadows' nodes and cells are shared interleaved and added so too; pass 2's rows are
//! shared interleaved and the images added on rank 0, which alone writes files and prints.
//!
//! The sums are exact integers ([`meshhaze::pass::exact_sum`]), and each pixel comes from
//! one rank (the others add +0): the image, the illumination and the report's figures are
//! the same bytes for any N, and those of a run without MPI.
//!
//! MPI has no 128-bit integers: a sum n is sent as its four 32-bit limbs, each in a u64,
//! whose sums over up to 2^32 ranks are exact; n is then sum_k S_k 2^(32 k) modulo 2^128,
//! the two's-complement sum. (Where one process's sum would saturate, past 2^46 photon
//! weights, this one wraps: no pass comes near.)

use meshhaze::image::Image;
use meshhaze::pass::share::{Part, Together};
use meshhaze::report::RankReport;

#[cfg(feature = "mpi")]
use mpi::collective::SystemOperation;
#[cfg(feature = "mpi")]
use mpi::traits::*;

/// This process's place among the ranks.
pub struct Ranks {
    #[cfg(feature = "mpi")]
    world: Option<(
        mpi::environment::Universe,
        mpi::topology::SimpleCommunicator,
    )>,
    rank: u64,
    size: u64,
}

/// The four 32-bit limbs of n (two's complement), lowest first.
#[cfg(any(feature = "mpi", test))]
fn limbs(n: i128) -> [u64; 4] {
    let u = n as u128;
    std::array::from_fn(|k| ((u >> (32 * k)) & 0xffff_ffff) as u64)
}

/// The two's-complement sum of the numbers whose limbs summed to `sums`.
#[cfg(any(feature = "mpi", test))]
fn from_limb_sums(sums: &[u64]) -> i128 {
    sums.iter().enumerate().fold(0u128, |n, (k, &s)| {
        n.wrapping_add(u128::from(s).wrapping_shl(32 * k as u32))
    }) as i128
}

impl Ranks {
    /// MPI's ranks where the binary has them and MPI started it; else this process alone.
    pub fn start() -> Ranks {
        #[cfg(feature = "mpi")]
        if let Some(universe) = mpi::initialize() {
            let world = universe.world();
            let (rank, size) = (world.rank() as u64, world.size() as u64);
            return Ranks {
                world: Some((universe, world)),
                rank,
                size,
            };
        }
        Ranks {
            #[cfg(feature = "mpi")]
            world: None,
            rank: 0,
            size: 1,
        }
    }

    pub fn size(&self) -> u64 {
        self.size
    }

    pub fn rank(&self) -> u64 {
        self.rank
    }

    /// Rank 0: the one that writes and prints.
    pub fn is_root(&self) -> bool {
        self.rank == 0
    }

    /// The ranks' images, added on rank 0 (each pixel rendered by one rank, 0 in the others).
    pub fn add_images(&self, image: &mut Image) {
        for plane in [&mut image.pixels, &mut image.haze, &mut image.see_through] {
            self.add_floats_on_root(plane);
        }
    }

    /// The ranks' reports of their own work, on rank 0 (empty without MPI).
    pub fn gather(&self, own: RankReport) -> Vec<RankReport> {
        if self.size == 1 {
            return Vec::new();
        }
        let values = [
            own.pass1_seconds,
            own.node_shadows_seconds,
            own.pass2_seconds,
            own.peak_resident.map_or(-1.0, |b| b as f64),
        ];
        let gathered = self.gather_floats(&values);
        gathered
            .chunks_exact(4)
            .enumerate()
            .map(|(rank, v)| RankReport {
                rank: rank as u64,
                pass1_seconds: v[0],
                node_shadows_seconds: v[1],
                pass2_seconds: v[2],
                peak_resident: (v[3] >= 0.0).then_some(v[3] as u64),
            })
            .collect()
    }

    /// Ends every rank, with `code` (where a rank fails, the others may wait in a
    /// collective step: this is what keeps them from hanging).
    pub fn abort(&self, code: u8) -> ! {
        #[cfg(feature = "mpi")]
        if let Some((_, world)) = &self.world {
            world.abort(i32::from(code));
        }
        std::process::exit(i32::from(code))
    }

    /// Every rank's `values`, added, in each (all-reduce), in blocks of 2^22.
    #[cfg(feature = "mpi")]
    fn add_all<T: Equivalence + Copy>(&self, values: &mut [T]) {
        if let Some((_, world)) = &self.world {
            for block in values.chunks_mut(1 << 22) {
                let send = block.to_vec();
                world.all_reduce_into(&send[..], block, SystemOperation::sum());
            }
        }
    }

    /// One process has nothing to add.
    #[cfg(not(feature = "mpi"))]
    fn add_all<T>(&self, _values: &mut [T]) {}

    fn add_floats_on_root(&self, values: &mut [f32]) {
        #[cfg(feature = "mpi")]
        if let Some((_, world)) = &self.world {
            let root = world.process_at_rank(0);
            for block in values.chunks_mut(1 << 26) {
                if self.is_root() {
                    let mut sums = vec![0f32; block.len()];
                    root.reduce_into_root(&block[..], &mut sums[..], SystemOperation::sum());
                    block.copy_from_slice(&sums);
                } else {
                    root.reduce_into(&block[..], SystemOperation::sum());
                }
            }
        }
        #[cfg(not(feature = "mpi"))]
        let _ = values;
    }

    fn gather_floats(&self, values: &[f64]) -> Vec<f64> {
        #[cfg(feature = "mpi")]
        if let Some((_, world)) = &self.world {
            let root = world.process_at_rank(0);
            if self.is_root() {
                let mut all = vec![0f64; values.len() * self.size as usize];
                root.gather_into_root(values, &mut all[..]);
                return all;
            }
            root.gather_into(values);
            return Vec::new();
        }
        values.to_vec()
    }
}

/// Every rank's arrays added on every rank (all-reduce); without MPI, nothing to add.
impl Together for Ranks {
    fn part(&self) -> Part {
        Part {
            index: self.rank,
            count: self.size,
        }
    }

    fn add_integers(&self, values: &mut [i128]) {
        #[cfg(feature = "mpi")]
        if let Some((_, world)) = &self.world {
            // In blocks of 2^20 sums (32 MB of limbs each way), far below MPI's int counts.
            for block in values.chunks_mut(1 << 20) {
                let send: Vec<u64> = block.iter().flat_map(|&n| limbs(n)).collect();
                let mut sums = vec![0u64; send.len()];
                world.all_reduce_into(&send[..], &mut sums[..], SystemOperation::sum());
                for (n, s) in block.iter_mut().zip(sums.chunks_exact(4)) {
                    *n = from_limb_sums(s);
                }
            }
        }
        #[cfg(not(feature = "mpi"))]
        let _ = values;
    }

    fn add_counts(&self, values: &mut [u64]) {
        self.add_all(values);
    }

    fn add_floats(&self, values: &mut [f32]) {
        self.add_all(values);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limb_sums_give_the_twos_complement_sum() {
        let numbers: [i128; 5] = [i128::MAX / 7, -3, 1 << 100, -(1 << 90) + 12_345, 0];
        let mut sums = [0u64; 4];
        for n in numbers {
            for (s, l) in sums.iter_mut().zip(limbs(n)) {
                *s += l;
            }
        }
        assert_eq!(
            from_limb_sums(&sums),
            numbers.iter().fold(0i128, |a, &b| a.wrapping_add(b))
        );
        assert_eq!(from_limb_sums(&limbs(-1)), -1);
    }
}

//! Mitsuba 3's binary grid format (`.vol`, as its `gridvolume` reads it): "VOL", version 3,
//! encoding 1 (float32), the resolution, one channel, the bounding box (six float32), then
//! the values x fastest, all little-endian. Mitsuba puts sample i at the centre of voxel i of
//! that box, min + (i + 1/2) (max - min) / n, so for values at lattice points the box is the
//! lattice grown by half a spacing on every side (a cell-centred grid's box is its own).
//! The values written are relative densities rho in [0, 1] (the transfer applied; a sample
//! without data is 0), since Mitsuba scales one density by sigma_t.

use std::path::Path;

use super::write_atomically;
use crate::error::Result;
use crate::field::Transfer;
use crate::field::grid::{Sampling, VoxelGrid};

pub fn write(path: &Path, grid: &VoxelGrid, transfer: &Transfer) -> Result<()> {
    let [nx, ny, nz] = grid.samples();
    let bounds = grid.bounds();
    let grow = match grid.sampling {
        Sampling::Points => 0.5 * grid.spacing,
        Sampling::Cells => glam::DVec3::ZERO,
    };
    let (min, max) = (bounds.min - grow, bounds.max + grow);
    let mut bytes = Vec::with_capacity(48 + 4 * grid.values().len());
    bytes.extend_from_slice(b"VOL");
    bytes.push(3);
    for n in [1, nx, ny, nz, 1] {
        bytes.extend_from_slice(&(n as i32).to_le_bytes());
    }
    for c in [min.x, min.y, min.z, max.x, max.y, max.z] {
        bytes.extend_from_slice(&(c as f32).to_le_bytes());
    }
    for &v in grid.values() {
        let rho = if v.is_nan() { 0.0 } else { transfer.density(v) };
        bytes.extend_from_slice(&(rho as f32).to_le_bytes());
    }
    write_atomically(path, |out| out.write_all(&bytes))
}

/// A `.vol` file's contents.
#[derive(Debug, Clone, PartialEq)]
pub struct Vol {
    pub resolution: [usize; 3],
    pub min: [f32; 3],
    pub max: [f32; 3],
    pub values: Vec<f32>,
}

/// Reads a one-channel float32 `.vol` (as [`write`] writes them).
pub fn read(path: &Path) -> Result<Vol> {
    use crate::error::{Error, Place};
    let bytes = super::read_file(path)?;
    let bad = |at: usize, m: String| Error::parse(path, Place::Byte(at), m);
    if bytes.len() < 48 || &bytes[..3] != b"VOL" || bytes[3] != 3 {
        return Err(bad(0, "not a version-3 VOL file".into()));
    }
    let int = |i: usize| i32::from_le_bytes(bytes[4 + 4 * i..8 + 4 * i].try_into().unwrap());
    let float = |at: usize| f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
    if int(0) != 1 || int(4) != 1 {
        return Err(bad(4, "expected float32 data with one channel".into()));
    }
    let res = [int(1), int(2), int(3)];
    if res.iter().any(|&n| n < 1) {
        return Err(bad(8, format!("resolution {res:?}")));
    }
    let res = res.map(|n| n as usize);
    let count = res[0] * res[1] * res[2];
    if bytes.len() != 48 + 4 * count {
        return Err(bad(
            48,
            format!(
                "{count} values need {} bytes, the file has {}",
                48 + 4 * count,
                bytes.len()
            ),
        ));
    }
    let min = [float(24), float(28), float(32)];
    let max = [float(36), float(40), float(44)];
    let values = (0..count).map(|i| float(48 + 4 * i)).collect();
    Ok(Vol {
        resolution: res,
        min,
        max,
        values,
    })
}

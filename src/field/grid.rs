//! A field on a regular grid (a voxel image): values at the lattice points, or at the centres
//! of the cells between them, as the file says. NaN marks a sample without data (a point
//! outside the mesh it was resampled from); the medium gives it density 0.

use glam::DVec3;

use crate::error::{Error, Result};
use crate::geometry::Bounds;

/// Where a grid's values sit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Sampling {
    /// At the lattice points: dims values per axis.
    Points,
    /// At the centres of the cells between lattice points: dims - 1 values per axis.
    Cells,
}

/// A regular lattice of `dims` points from `origin` with `spacing`, and values on it.
#[derive(Debug, Clone, PartialEq)]
pub struct VoxelGrid {
    /// What the values are (the array name).
    pub name: String,
    /// Lattice points along each axis (the file's DIMENSIONS / WholeExtent + 1).
    pub dims: [usize; 3],
    pub origin: DVec3,
    pub spacing: DVec3,
    pub sampling: Sampling,
    /// x fastest, then y, then z.
    values: Vec<f64>,
    range: (f64, f64),
}

impl VoxelGrid {
    /// A grid; refuses dims below 1 (2 for cell data), spacing that is not finite and > 0,
    /// and a value count that does not match.
    pub fn new(
        name: impl Into<String>,
        dims: [usize; 3],
        origin: DVec3,
        spacing: DVec3,
        sampling: Sampling,
        values: Vec<f64>,
    ) -> Result<VoxelGrid> {
        let invalid = |m: String| Error::InvalidMesh(m);
        let least = match sampling {
            Sampling::Points => 1,
            Sampling::Cells => 2,
        };
        if dims.iter().any(|&n| n < least) {
            return Err(invalid(format!(
                "grid dimensions {dims:?}: at least {least} points per axis"
            )));
        }
        if !(origin.is_finite() && spacing.is_finite() && spacing.min_element() > 0.0) {
            return Err(invalid(format!(
                "grid origin {origin} and spacing {spacing}: finite, spacing > 0"
            )));
        }
        let samples = sample_dims(dims, sampling);
        let expected = samples
            .iter()
            .try_fold(1usize, |a, &n| a.checked_mul(n))
            .ok_or_else(|| invalid(format!("grid dimensions {dims:?} overflow")))?;
        if values.len() != expected {
            return Err(invalid(format!(
                "grid {}x{}x{} of {sampling:?} needs {expected} values, found {}",
                samples[0],
                samples[1],
                samples[2],
                values.len()
            )));
        }
        let range = values
            .iter()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        let range = if range.0 <= range.1 {
            range
        } else {
            (0.0, 0.0)
        };
        Ok(VoxelGrid {
            name: name.into(),
            dims,
            origin,
            spacing,
            sampling,
            values,
            range,
        })
    }

    /// Where the grid's samples lie, without its values.
    pub fn lattice(&self) -> Lattice {
        Lattice {
            dims: self.dims,
            origin: self.origin,
            spacing: self.spacing,
            sampling: self.sampling,
        }
    }

    /// Samples along each axis.
    pub fn samples(&self) -> [usize; 3] {
        self.lattice().samples()
    }

    /// Position of sample (i, j, k): a lattice point, or a cell centre.
    pub fn sample_position(&self, ijk: [usize; 3]) -> DVec3 {
        self.lattice().sample_position(ijk)
    }

    /// Index of sample (i, j, k) in [`VoxelGrid::values`].
    pub fn sample_index(&self, ijk: [usize; 3]) -> usize {
        self.lattice().sample_index(ijk)
    }

    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// (min, max) of the finite values ((0, 0) if there is none).
    pub fn range(&self) -> (f64, f64) {
        self.range
    }

    /// The box the grid covers: from the first to the last lattice point.
    pub fn bounds(&self) -> Bounds {
        let last = self.dims.map(|n| (n - 1) as f64);
        Bounds {
            min: self.origin,
            max: self.origin + self.spacing * DVec3::from(last),
        }
    }

    /// Values that are NaN (samples without data).
    pub fn missing(&self) -> usize {
        self.values.iter().filter(|v| v.is_nan()).count()
    }

    pub fn memory_bytes(&self) -> usize {
        self.values.capacity() * 8
    }
}

/// A grid's geometry: `dims` lattice points from `origin` with `spacing`, and where its
/// samples sit on them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lattice {
    pub dims: [usize; 3],
    pub origin: DVec3,
    pub spacing: DVec3,
    pub sampling: Sampling,
}

impl Lattice {
    /// Samples along each axis: dims for point data, dims - 1 for cell data.
    pub fn samples(&self) -> [usize; 3] {
        sample_dims(self.dims, self.sampling)
    }

    /// Position of sample (i, j, k): origin + spacing (i, j, k), shifted by half a cell for
    /// cell data.
    pub fn sample_position(&self, [i, j, k]: [usize; 3]) -> DVec3 {
        let shift = match self.sampling {
            Sampling::Points => 0.0,
            Sampling::Cells => 0.5,
        };
        self.origin
            + self.spacing * DVec3::new(i as f64 + shift, j as f64 + shift, k as f64 + shift)
    }

    /// Index of sample (i, j, k) in the values, x fastest: i + nx (j + ny k).
    pub fn sample_index(&self, [i, j, k]: [usize; 3]) -> usize {
        let [nx, ny, _] = self.samples();
        i + nx * (j + ny * k)
    }
}

fn sample_dims(dims: [usize; 3], sampling: Sampling) -> [usize; 3] {
    match sampling {
        Sampling::Points => dims,
        Sampling::Cells => dims.map(|n| n.saturating_sub(1)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_data_sits_at_cell_centres_and_counts_are_checked() {
        let grid = VoxelGrid::new(
            "v",
            [3, 2, 2],
            DVec3::ZERO,
            DVec3::new(1.0, 2.0, 4.0),
            Sampling::Cells,
            vec![1.0, 2.0],
        )
        .unwrap();
        assert_eq!(grid.samples(), [2, 1, 1]);
        assert_eq!(grid.sample_position([1, 0, 0]), DVec3::new(1.5, 1.0, 2.0));
        assert_eq!(grid.bounds().max, DVec3::new(2.0, 2.0, 4.0));
        let short = VoxelGrid::new(
            "v",
            [3, 2, 2],
            DVec3::ZERO,
            DVec3::ONE,
            Sampling::Points,
            vec![0.0; 11],
        );
        assert!(short.unwrap_err().to_string().contains("needs 12 values"));
    }
}

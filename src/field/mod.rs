//! The density function: node values interpolated linearly in each tet, and the transfer
//! that maps a value to a relative density.

pub mod grid;
pub mod resample;
mod transfer;

pub use transfer::{DensityPiece, Outside, Scale, Transfer};

use glam::DVec3;

use crate::mesh::TetMesh;

/// A scalar value per mesh node (P1 field): inside a tet the value is the barycentric
/// blend of its four node values, so along a straight segment it is linear.
#[derive(Debug, Clone)]
pub struct NodalField {
    /// What the values are: the array name, with the component or "magnitude" if chosen.
    pub name: String,
    values: Vec<f64>,
    range: (f64, f64),
}

impl NodalField {
    /// A field from finite node values (the readers refuse NaN and infinities before this).
    pub fn new(name: impl Into<String>, values: Vec<f64>) -> NodalField {
        debug_assert!(values.iter().all(|v| v.is_finite()));
        let range = values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        NodalField {
            name: name.into(),
            values,
            range,
        }
    }

    pub fn values(&self) -> &[f64] {
        &self.values
    }

    #[inline]
    pub fn value(&self, node: u32) -> f64 {
        self.values[node as usize]
    }

    /// (min, max) over the nodes; (inf, -inf) for an empty field.
    pub fn range(&self) -> (f64, f64) {
        self.range
    }

    /// The interpolated value at p in tet t: sum_i w_i v_i with barycentric weights w.
    /// None for a degenerate tet.
    pub fn interpolate(&self, mesh: &TetMesh, t: u32, p: DVec3) -> Option<f64> {
        let w = mesh.barycentric(t, p)?;
        let nodes = mesh.tet(t);
        Some((0..4).map(|i| w[i] * self.value(nodes[i])).sum())
    }

    pub fn memory_bytes(&self) -> usize {
        self.values.capacity() * std::mem::size_of::<f64>()
    }
}

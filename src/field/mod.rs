//! The density function: node values interpolated linearly in each tet (or by the shape
//! functions of the cell a tet was split from), and the transfer that maps a value to a
//! relative density.

pub mod grid;
pub mod parent;
pub mod resample;
mod transfer;

pub use parent::{ParentCell, ParentCells, Shape};
pub use transfer::{
    Band, DensityPiece, MAX_BANDS, MAX_OPACITY_KNOTS, Outside, Scale, Tint, Transfer,
};

use glam::DVec3;

use crate::mesh::TetMesh;

/// A scalar value per mesh node (P1 field): inside a tet the value is the barycentric
/// blend of its four node values, so along a straight segment it is linear. Cell data may
/// instead be constant per tet (`--cell-data constant`): then each tet has its own value and
/// the node values (their volume-weighted averages) serve only where a value at a node is
/// asked for. Tets split from a hexahedron, wedge, pyramid or quadratic tet take the value of
/// that parent cell's own function instead ([`ParentCells`]).
#[derive(Debug, Clone)]
pub struct NodalField {
    /// What the values are: the array name, with the component or "magnitude" if chosen.
    pub name: String,
    values: Vec<f64>,
    /// For a field constant per tet: the value of each tet.
    cell_values: Option<Vec<f64>>,
    /// For node values on split cells: the cells whose shape functions they feed.
    parents: Option<ParentCells>,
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
            cell_values: None,
            parents: None,
            range,
        }
    }

    /// The same node values, inside the tets that have one given by their parent cell's
    /// function. The range stays that of the node values (a quadratic cell may overshoot
    /// it; empty-space skipping bounds that with [`ParentCell::hull_values`]).
    pub fn with_parents(self, parents: Option<ParentCells>) -> NodalField {
        debug_assert!(parents.is_none() || self.cell_values.is_none());
        NodalField { parents, ..self }
    }

    /// The same field with its range taken over the nodes that are `used` only (values no
    /// cell uses, set to 0, take no part).
    pub fn with_range_over(self, used: &[bool]) -> NodalField {
        if self.cell_values.is_some() {
            return self;
        }
        let range = self
            .values
            .iter()
            .zip(used)
            .filter(|(_, u)| **u)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (&v, _)| {
                (lo.min(v), hi.max(v))
            });
        NodalField { range, ..self }
    }

    /// A field constant in each tet t at `per_tet[t]`, with `values` at the nodes; its range
    /// is that of the tets' values.
    pub fn constant_per_tet(
        name: impl Into<String>,
        values: Vec<f64>,
        per_tet: Vec<f64>,
    ) -> NodalField {
        let range = NodalField::new("", per_tet.clone()).range;
        NodalField {
            name: name.into(),
            values,
            cell_values: Some(per_tet),
            parents: None,
            range,
        }
    }

    /// For a field constant per tet, the value of each tet.
    pub fn cell_values(&self) -> Option<&[f64]> {
        self.cell_values.as_deref()
    }

    /// For node values on split cells: the parent cells of the tets.
    pub fn parents(&self) -> Option<&ParentCells> {
        self.parents.as_ref()
    }

    /// The same field on the tets `kept` of its mesh (in that order), as a sub-mesh with the
    /// same nodes sees it.
    pub fn on_tets(&self, kept: &[u32]) -> NodalField {
        NodalField {
            name: self.name.clone(),
            values: self.values.clone(),
            cell_values: self
                .cell_values
                .as_ref()
                .map(|c| kept.iter().map(|&t| c[t as usize]).collect()),
            parents: self.parents.as_ref().and_then(|p| p.on_tets(kept)),
            range: self.range,
        }
    }

    pub fn values(&self) -> &[f64] {
        &self.values
    }

    #[inline]
    pub fn value(&self, node: u32) -> f64 {
        self.values[node as usize]
    }

    /// (min, max) over the nodes (over the tets for a field constant per tet); (inf, -inf)
    /// for an empty field.
    pub fn range(&self) -> (f64, f64) {
        self.range
    }

    /// The interpolated value at p in tet t: sum_i w_i v_i with barycentric weights w (the
    /// tet's own value for a field constant per tet, its parent cell's function where it has
    /// one). None for a degenerate tet (unless the field is constant per tet, or the tet has
    /// a parent).
    pub fn interpolate(&self, mesh: &TetMesh, t: u32, p: DVec3) -> Option<f64> {
        if let Some(per_tet) = &self.cell_values {
            return Some(per_tet[t as usize]);
        }
        if let Some(value) = self
            .parents
            .as_ref()
            .and_then(|parents| parents.value(mesh, &self.values, t, p))
        {
            return Some(value);
        }
        let w = mesh.barycentric(t, p)?;
        let nodes = mesh.tet(t);
        Some((0..4).map(|i| w[i] * self.value(nodes[i])).sum())
    }

    pub fn memory_bytes(&self) -> usize {
        (self.values.capacity() + self.cell_values.as_ref().map_or(0, Vec::capacity))
            * std::mem::size_of::<f64>()
            + self.parents.as_ref().map_or(0, ParentCells::memory_bytes)
    }
}

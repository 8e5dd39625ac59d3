//! Cell kinds, the one home of what every reader, the split and the parent cells' functions
//! know of a cell: its VTK type code, its name, its node count, its mid-edge nodes, and how
//! it becomes tets ([`super::split`] does the splitting).

/// The most nodes a cell meshhaze splits has (the 20-node hexahedron).
pub const MAX_NODES: usize = 20;

/// A VTK cell type, as meshhaze treats it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum CellKind {
    Tetra,
    Voxel,
    Hexahedron,
    Wedge,
    Pyramid,
    QuadraticTetra,
    QuadraticHexahedron,
    QuadraticWedge,
    QuadraticPyramid,
    /// Faces given in the cell's face stream.
    Polyhedron,
    /// A cell of dimension 0 to 2 (vertices, lines, boundary triangles, markers): not part
    /// of the volume, skipped and counted.
    LowerDimensional(u8),
    /// Another volume cell (prisms, triquadratic and Lagrange cells, ...): refused.
    Unsupported(u8),
}

/// The mid-edge nodes of VTK's quadratic tetra (nodes 4..9), by the corners of their edges.
pub const QUADRATIC_TETRA_EDGES: [(usize, usize); 6] =
    [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)];

/// The mid-edge nodes of VTK's quadratic hexahedron (nodes 8..19).
pub const QUADRATIC_HEXAHEDRON_EDGES: [(usize, usize); 12] = [
    (0, 1),
    (1, 2),
    (2, 3),
    (3, 0),
    (4, 5),
    (5, 6),
    (6, 7),
    (7, 4),
    (0, 4),
    (1, 5),
    (2, 6),
    (3, 7),
];

/// The mid-edge nodes of VTK's quadratic wedge (nodes 6..14).
pub const QUADRATIC_WEDGE_EDGES: [(usize, usize); 9] = [
    (0, 1),
    (1, 2),
    (2, 0),
    (3, 4),
    (4, 5),
    (5, 3),
    (0, 3),
    (1, 4),
    (2, 5),
];

/// The mid-edge nodes of VTK's quadratic pyramid (nodes 5..12): the base's ring, then the
/// edges to the apex.
pub const QUADRATIC_PYRAMID_EDGES: [(usize, usize); 8] = [
    (0, 1),
    (1, 2),
    (2, 3),
    (3, 0),
    (0, 4),
    (1, 4),
    (2, 4),
    (3, 4),
];

/// A voxel's nodes (x fastest, then y, then z) in hexahedron order (cyclic around each face).
pub const VOXEL_AS_HEXAHEDRON: [usize; 8] = [0, 1, 3, 2, 4, 5, 7, 6];

impl CellKind {
    /// The kind of VTK cell type `code`.
    pub fn from_vtk(code: u8) -> CellKind {
        match code {
            10 => CellKind::Tetra,
            11 => CellKind::Voxel,
            12 => CellKind::Hexahedron,
            13 => CellKind::Wedge,
            14 => CellKind::Pyramid,
            24 => CellKind::QuadraticTetra,
            25 => CellKind::QuadraticHexahedron,
            26 => CellKind::QuadraticWedge,
            27 => CellKind::QuadraticPyramid,
            42 => CellKind::Polyhedron,
            // 31 and 32 are wedges (quadratic-linear, biquadratic-quadratic): volume cells.
            1..=9 | 21..=23 | 28 | 30 | 34..=36 | 68..=70 | 75..=77 => {
                CellKind::LowerDimensional(code)
            }
            _ => CellKind::Unsupported(code),
        }
    }

    /// VTK's type code.
    pub fn vtk_code(self) -> u8 {
        match self {
            CellKind::Tetra => 10,
            CellKind::Voxel => 11,
            CellKind::Hexahedron => 12,
            CellKind::Wedge => 13,
            CellKind::Pyramid => 14,
            CellKind::QuadraticTetra => 24,
            CellKind::QuadraticHexahedron => 25,
            CellKind::QuadraticWedge => 26,
            CellKind::QuadraticPyramid => 27,
            CellKind::Polyhedron => 42,
            CellKind::LowerDimensional(code) | CellKind::Unsupported(code) => code,
        }
    }

    /// VTK's name of the type ("tetra", "quadratic hexahedron", ...).
    pub fn name(self) -> &'static str {
        match self.vtk_code() {
            1 => "vertex",
            2 => "poly-vertex",
            3 => "line",
            4 => "poly-line",
            5 => "triangle",
            6 => "triangle strip",
            7 => "polygon",
            8 => "pixel",
            9 => "quad",
            10 => "tetra",
            11 => "voxel",
            12 => "hexahedron",
            13 => "wedge",
            14 => "pyramid",
            15 => "pentagonal prism",
            16 => "hexagonal prism",
            21 => "quadratic edge",
            22 => "quadratic triangle",
            23 => "quadratic quad",
            24 => "quadratic tetra",
            25 => "quadratic hexahedron",
            26 => "quadratic wedge",
            27 => "quadratic pyramid",
            28 => "biquadratic quad",
            29 => "triquadratic hexahedron",
            30 => "quadratic-linear quad",
            31 => "quadratic-linear wedge",
            32 => "biquadratic-quadratic wedge",
            33 => "biquadratic-quadratic hexahedron",
            34 => "biquadratic triangle",
            35 => "cubic line",
            36 => "quadratic polygon",
            37 => "triquadratic pyramid",
            42 => "polyhedron",
            68..=70 => "Lagrange curve/triangle/quad",
            71 => "Lagrange tetra",
            72 => "Lagrange hexahedron",
            73 => "Lagrange wedge",
            74 => "Lagrange pyramid",
            75..=81 => "Bezier cell",
            _ => "unknown cell type",
        }
    }

    /// The nodes of a tetra or of a cell the split takes (None for the others: a
    /// polyhedron's count is its own).
    pub fn node_count(self) -> Option<usize> {
        match self {
            CellKind::Tetra => Some(4),
            CellKind::Hexahedron | CellKind::Voxel => Some(8),
            CellKind::Wedge => Some(6),
            CellKind::Pyramid => Some(5),
            CellKind::QuadraticTetra => Some(10),
            CellKind::QuadraticHexahedron => Some(20),
            CellKind::QuadraticWedge => Some(15),
            CellKind::QuadraticPyramid => Some(13),
            CellKind::Polyhedron | CellKind::LowerDimensional(_) | CellKind::Unsupported(_) => None,
        }
    }

    /// Whether [`super::split::split`] takes it (a fixed-size cell other than the tetra).
    pub fn is_split(self) -> bool {
        self != CellKind::Tetra && self.node_count().is_some()
    }

    /// The tets the split makes of one cell: 2 for a pyramid, 3 for a wedge, 12 for a
    /// hexahedron or voxel (around a centre node), 1 for a quadratic tetra (its corners);
    /// quadratic cells as their linear ones. None for the others (a polyhedron's count
    /// depends on its faces).
    pub fn tets_per_split(self) -> Option<usize> {
        match self {
            CellKind::Tetra | CellKind::QuadraticTetra => Some(1),
            CellKind::Pyramid | CellKind::QuadraticPyramid => Some(2),
            CellKind::Wedge | CellKind::QuadraticWedge => Some(3),
            CellKind::Hexahedron | CellKind::Voxel | CellKind::QuadraticHexahedron => Some(12),
            CellKind::Polyhedron | CellKind::LowerDimensional(_) | CellKind::Unsupported(_) => None,
        }
    }

    /// Whether the split adds a node at the cell's centre (hexahedra and voxels).
    pub fn splits_around_centre(self) -> bool {
        matches!(
            self,
            CellKind::Hexahedron | CellKind::Voxel | CellKind::QuadraticHexahedron
        )
    }

    /// For quadratic cells, the mid-edge nodes: the first one's local index, and the corners
    /// of each one's edge.
    pub fn mid_edges(self) -> Option<(usize, &'static [(usize, usize)])> {
        match self {
            CellKind::QuadraticTetra => Some((4, &QUADRATIC_TETRA_EDGES)),
            CellKind::QuadraticHexahedron => Some((8, &QUADRATIC_HEXAHEDRON_EDGES)),
            CellKind::QuadraticWedge => Some((6, &QUADRATIC_WEDGE_EDGES)),
            CellKind::QuadraticPyramid => Some((5, &QUADRATIC_PYRAMID_EDGES)),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every code maps to a kind and back; the kinds that become tets have their node counts
    /// and split sizes, and the mid-edge tables name distinct edges between corners.
    #[test]
    fn every_vtk_code_round_trips_and_the_tables_agree() {
        for code in 0..=u8::MAX {
            let kind = CellKind::from_vtk(code);
            assert_eq!(kind.vtk_code(), code);
            assert_eq!(kind.node_count().is_some(), kind.tets_per_split().is_some());
            if let Some((first, edges)) = kind.mid_edges() {
                assert_eq!(first + edges.len(), kind.node_count().unwrap(), "{kind:?}");
                let mut sorted: Vec<(usize, usize)> =
                    edges.iter().map(|&(a, b)| (a.min(b), a.max(b))).collect();
                sorted.sort_unstable();
                sorted.dedup();
                assert_eq!(sorted.len(), edges.len(), "{kind:?}: an edge twice");
                assert!(edges.iter().all(|&(a, b)| a < first && b < first && a != b));
            }
        }
        assert_eq!(
            CellKind::from_vtk(31),
            CellKind::Unsupported(31),
            "a volume wedge"
        );
        assert_eq!(CellKind::from_vtk(5), CellKind::LowerDimensional(5));
        assert_eq!(CellKind::Hexahedron.tets_per_split(), Some(12));
        assert!(CellKind::Voxel.is_split() && !CellKind::Tetra.is_split());
        assert_eq!(CellKind::QuadraticPyramid.name(), "quadratic pyramid");
    }
}

//! A field ready to render: a tet mesh with its index (point location and the boundary), or
//! a voxel grid; loaded once, shared by every renderer made of it ([`Field`] is a cheap
//! handle), with what loading it decided ([`LoadReport`]).

use std::path::Path;
use std::sync::Arc;

use crate::accel::MeshIndex;
use crate::error::Result;
use crate::geometry::Bounds;
use crate::io::{ArraySpec, FieldFile, FieldMesh, GridFile, LoadOptions, LoadReport};
use crate::report::FieldSummary;
use crate::scene::FieldSource;

/// A tet mesh's field and the index its walks and point locations use.
pub struct IndexedMesh {
    pub loaded: FieldMesh,
    /// Shared, with the mesh, by the steps of a series whose cells are the same.
    pub index: Arc<MeshIndex>,
}

/// A field ready to render, behind a shared handle (cloning it copies no data).
#[derive(Clone)]
pub enum Field {
    Mesh(Arc<IndexedMesh>),
    Grid(Arc<GridFile>),
}

impl Field {
    /// Reads a field file as `options` say, and indexes it. With the field, what loading
    /// decided: which array and time step, how cells and values were treated.
    pub fn load(
        path: &Path,
        array: &ArraySpec,
        options: &LoadOptions,
    ) -> Result<(Field, LoadReport)> {
        let file = FieldFile::load(path, array, options)?;
        let report = LoadReport::of(path, &file, array, options);
        Ok((Field::from(file), report))
    }

    /// Reads a field file as [`Field::load`] does, sharing `previous`'s mesh and index where
    /// the file's nodes and cells are the ones `previous` was built from (the steps of a
    /// series on one mesh): then only the values are new.
    pub fn load_reusing(
        path: &Path,
        array: &ArraySpec,
        options: &LoadOptions,
        previous: Option<&Field>,
    ) -> Result<(Field, LoadReport)> {
        let before = previous.and_then(Field::as_mesh);
        let file = FieldFile::load_reusing(path, array, options, before.map(|m| &m.loaded))?;
        let report = LoadReport::of(path, &file, array, options);
        let field = match (file, before) {
            (FieldFile::Mesh(loaded), Some(before))
                if Arc::ptr_eq(&loaded.mesh, &before.loaded.mesh) =>
            {
                Field::Mesh(Arc::new(IndexedMesh {
                    loaded,
                    index: Arc::clone(&before.index),
                }))
            }
            (file, _) => Field::from(file),
        };
        Ok((field, report))
    }

    /// Whether this field shares its mesh with `other` (a series' steps on one mesh).
    pub fn shares_mesh_with(&self, other: &Field) -> bool {
        match (self, other) {
            (Field::Mesh(a), Field::Mesh(b)) => Arc::ptr_eq(&a.loaded.mesh, &b.loaded.mesh),
            _ => false,
        }
    }

    /// A loaded mesh, indexed now (the tet BVH is built by the first point location that
    /// needs it: [`MeshIndex::build_deferred`]).
    pub fn mesh(loaded: FieldMesh) -> Field {
        let index = Arc::new(MeshIndex::build_deferred(&loaded.mesh));
        Field::Mesh(Arc::new(IndexedMesh { loaded, index }))
    }

    pub fn grid(file: GridFile) -> Field {
        Field::Grid(Arc::new(file))
    }

    /// The mesh and its index, for a mesh field.
    pub fn as_mesh(&self) -> Option<&IndexedMesh> {
        match self {
            Field::Mesh(m) => Some(m),
            Field::Grid(_) => None,
        }
    }

    /// What a run report says of the field.
    pub fn summary(&self) -> FieldSummary {
        match self {
            Field::Mesh(m) => FieldSummary::of_mesh(&m.loaded),
            Field::Grid(g) => FieldSummary::of_grid(g),
        }
    }

    /// Seconds spent reading the file and building the mesh or grid from it.
    pub fn load_seconds(&self) -> f64 {
        let times = match self {
            Field::Mesh(m) => &m.loaded.times,
            Field::Grid(g) => &g.times,
        };
        (times.read + times.mesh).as_secs_f64()
    }

    /// Seconds spent building the mesh's index (0 for a grid).
    pub fn index_seconds(&self) -> f64 {
        self.as_mesh()
            .map_or(0.0, |m| m.index.build_time.as_secs_f64())
    }

    /// Bytes of the mesh's index (0 for a grid).
    pub fn index_bytes(&self) -> usize {
        self.as_mesh().map_or(0, |m| m.index.memory_bytes())
    }

    fn source(&self) -> &dyn FieldSource {
        match self {
            Field::Mesh(m) => &m.loaded,
            Field::Grid(g) => &**g,
        }
    }
}

impl From<FieldFile> for Field {
    fn from(file: FieldFile) -> Field {
        match file {
            FieldFile::Mesh(m) => Field::mesh(m),
            FieldFile::Grid(g) => Field::grid(g),
        }
    }
}

impl FieldSource for Field {
    fn bounds(&self) -> Bounds {
        self.source().bounds()
    }

    fn values(&self) -> &[f64] {
        self.source().values()
    }

    fn range(&self) -> (f64, f64) {
        self.source().range()
    }

    fn cell_count(&self) -> usize {
        self.source().cell_count()
    }

    fn memory_bytes(&self) -> usize {
        self.source().memory_bytes()
    }
}

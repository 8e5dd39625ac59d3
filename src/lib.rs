//! meshhaze renders scalar fields sampled on the nodes of tetrahedral meshes as physically
//! lit haze. See DESIGN.md (physics, conventions) and docs/ for the decisions made here.
//!
//! Data flows one way: [`io`] (files) -> [`mesh`] and [`field`] -> [`accel`] (point
//! location, the ray walk) -> passes -> image -> report.
//!
//! ```
//! use glam::DVec3;
//! use meshhaze::accel::{MeshIndex, Ray, TetWalker};
//! use meshhaze::io::{ArraySpec, FieldMesh};
//!
//! // Two tets; the field "pressure" is 0.5, 1.5, 2.5, 3.5, 4.5 at the five nodes.
//! let path = std::path::Path::new("tests/data/tiny_field_scalars_lut.vtk");
//! let loaded = FieldMesh::load(path, &"pressure".parse::<ArraySpec>().unwrap())?;
//! let index = MeshIndex::build(&loaded.mesh);
//! // (A field constant per tet, `--cell-data constant`, would add
//! // `.constant_per_tet(per_tet)`; `TetMedium::new` does that itself.)
//! let walker = TetWalker::new(&loaded.mesh, loaded.field.values(), &index);
//!
//! // A ray up the z axis through (0.2, 0.2): tet 0 for z in [0, 0.6], tet 1 up to z = 1.
//! let ray = Ray::new(DVec3::new(0.2, 0.2, -1.0), DVec3::Z);
//! let segments: Vec<_> = walker.walk(ray, 0.0, f64::INFINITY).collect();
//! assert_eq!(segments.iter().map(|s| s.tet).collect::<Vec<_>>(), [0, 1]);
//! assert!((segments[1].t_out - segments[0].t_in - 1.0).abs() < 1e-12);
//! // In tet 0 the field is 0.5 + x + 2y + 3z: its integral over the first segment is exact.
//! let s = segments[0];
//! assert!(((s.t_out - s.t_in) * 0.5 * (s.v_in + s.v_out) - 1.2).abs() < 1e-12);
//! # Ok::<(), meshhaze::Error>(())
//! ```

pub mod accel;
pub(crate) mod cache;
pub mod camera;
pub mod colour;
pub mod error;
pub mod field;
pub mod geometry;
pub mod hash;
pub mod hilbert;
pub(crate) mod huge_pages;
pub mod image;
pub mod io;
pub mod legend;
pub mod light;
pub mod mesh;
pub mod optics;
pub mod pass;
pub mod renderer;
pub mod report;
pub mod scatter;
pub mod scene;
pub mod study;
pub mod surface;
pub mod viewer;

pub use error::{Error, ErrorClass, Place, Result};

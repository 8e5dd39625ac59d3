//! meshhaze renders scalar fields sampled on the nodes of tetrahedral meshes as physically
//! lit haze. See DESIGN.md (physics, conventions) and docs/ for the decisions made here.
//!
//! Data flows one way: [`io`] (files) -> [`mesh`] and [`field`] -> [`accel`] (point
//! location, the ray walk) -> passes -> image -> report.

pub mod accel;
pub mod error;
pub mod field;
pub mod geometry;
pub mod io;
pub mod mesh;
pub mod report;

pub use error::{Error, Place, Result};

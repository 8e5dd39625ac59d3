//! Optics of the medium: phase functions, direction bins on the sphere, the medium's
//! coefficients and the medium interface the passes walk through.

pub mod bins;
pub mod grid_medium;
pub mod medium;
pub mod phase;
pub mod pieces;

pub use pieces::VALUE_TOLERANCE;

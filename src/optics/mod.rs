//! Optics of the medium: what an optical depth does to light, phase functions, direction
//! bins on the sphere, the medium's coefficients and the medium interface the passes walk
//! through.

pub mod bins;
pub mod clip;
pub mod depth;
pub mod directions;
pub mod grid_medium;
pub mod medium;
pub mod phase;
pub mod pieces;

pub use pieces::VALUE_TOLERANCE;

//! The passes: energization (pass 1) into the optical-voxel store, rendering (pass 2) from it,
//! and the exact free-flight sampling both rely on.

pub mod direct;
pub mod energize;
pub mod exact_sum;
pub mod flight;
pub mod illumination;
pub mod limits;
pub mod node_shadows;
pub mod optical_grid;
pub mod parts;
pub mod pathtrace;
pub mod render;
pub mod share;
pub mod streams;
pub mod tally;

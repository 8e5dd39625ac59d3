//! Optics of the medium: phase functions (more of the medium's coefficients and the
//! direction bins on the sphere come with the two-pass tracer).

pub mod phase;

//! The cut-offs the passes share, so that pass 1, pass 2, the shadow rays and the path tracer
//! stop light at the same points.

/// Transmittance below which a camera ray or a shadow ray stops: what it would still add is
/// below 1e-9 of the background, of the light, or of the brightest in-scattering it meets.
pub const T_CUTOFF: f64 = 1e-9;

/// Scatterings after which a path is cut (counted as `truncated` in pass 1): bounds the time
/// of albedo-1 media of huge optical thickness.
pub const MAX_SCATTERINGS: u32 = 100_000;

//! The image a render makes (one linear radiance channel, W/(m^2 sr) per pixel) and how two
//! images are measured against each other ([`metrics`]). Writing and reading image files is
//! [`crate::io::image`]'s.

pub mod metrics;

/// A single-channel radiance image, row-major from the top-left pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<f32>,
}

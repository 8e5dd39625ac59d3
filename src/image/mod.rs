//! The image a render makes (linear radiance in three channels, R, G, B, W/(m^2 sr) per
//! pixel) and how two images are measured against each other ([`metrics`]). Writing and
//! reading image files is [`crate::io::image`]'s.

pub mod display;
pub mod metrics;

/// A radiance image, row-major from the top-left pixel, each pixel's channels R, G, B in turn
/// (`pixels` holds 3 width height values); the metrics run over every channel of every pixel.
/// A render also keeps, for the display, the largest channel of each pixel's haze
/// radiance (the part the haze scattered before any surface) and its transmittance to the background
/// (R, G, B); an image read from a file has neither (empty planes).
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<f32>,
    /// Width height values, or none.
    pub haze: Vec<f32>,
    /// 3 width height values, or none.
    pub see_through: Vec<f32>,
}

impl Image {
    /// Values per pixel.
    pub const CHANNELS: usize = 3;

    /// An image of radiance alone (no haze or see-through planes).
    pub fn of_radiance(width: usize, height: usize, pixels: Vec<f32>) -> Image {
        Image {
            width,
            height,
            pixels,
            haze: Vec::new(),
            see_through: Vec::new(),
        }
    }

    /// The channels of pixel (x, y).
    pub fn pixel(&self, x: usize, y: usize) -> [f32; 3] {
        let at = Self::CHANNELS * (y * self.width + x);
        [self.pixels[at], self.pixels[at + 1], self.pixels[at + 2]]
    }

    /// Each pixel's channels, in pixel order.
    pub fn rgb(&self) -> impl Iterator<Item = [f32; 3]> + '_ {
        self.pixels
            .chunks_exact(Self::CHANNELS)
            .map(|c| [c[0], c[1], c[2]])
    }
}

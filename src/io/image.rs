//! Images out: `.exr` = linear float32 RGB radiance (W / (m^2 sr)); `.png` = the display's
//! values ([`crate::image::display`]: exposure, tone curve, backdrop, sRGB), 8 bit a channel.
//! Both written atomically.

use std::path::Path;

use exr::prelude::{Encoding, Image as ExrImage, LineOrder, SpecificChannels, Vec2, WritableImage};

use super::write_atomically;
use crate::error::{Error, Result};
use crate::image::Image;
use crate::image::display::{Display, to_srgb8};
use crate::legend::Legend;

/// Encodes 8-bit sRGB pixels (r, g, b row by row from the top left) as a PNG marked sRGB.
pub fn encode_png(rgb: &[u8], width: usize, height: usize) -> std::io::Result<Vec<u8>> {
    let mut encoded = Vec::new();
    let mut encoder = png::Encoder::new(&mut encoded, width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
    writer
        .write_image_data(rgb)
        .map_err(std::io::Error::other)?;
    writer.finish().map_err(std::io::Error::other)?;
    Ok(encoded)
}

/// Writes 8-bit sRGB pixels (see [`encode_png`]) as a PNG, atomically.
pub fn write_png(path: &Path, rgb: &[u8], width: usize, height: usize) -> Result<()> {
    let encoded = encode_png(rgb, width, height).map_err(|e| Error::io(path, e))?;
    write_atomically(path, |out| out.write_all(&encoded))
}

/// The image as a PNG shows it: exposed (the EV `display` chooses), tone-mapped,
/// sRGB-encoded 8-bit pixels with the legend drawn over them; with the EV used.
pub fn display_pixels(
    image: &Image,
    display: &Display,
    legend: Option<&Legend>,
) -> Result<(Vec<u8>, f64)> {
    let ev = display.ev(&[image]);
    let mut rgb = to_srgb8(image, display, ev);
    if let Some(legend) = legend {
        legend.draw(&mut rgb, image.width, image.height)?;
    }
    Ok((rgb, ev))
}

/// The image's linear radiance as an EXR file's bytes: float32 R, G, B, blocks in
/// increasing order, so the same image always gives the same bytes.
pub fn encode_exr(image: &Image) -> std::io::Result<Vec<u8>> {
    let (w, pixels) = (image.width, &image.pixels);
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        let at = Image::CHANNELS * (y * w + x);
        (pixels[at], pixels[at + 1], pixels[at + 2])
    });
    let mut buffer = std::io::Cursor::new(Vec::new());
    // Blocks in increasing order (exr sorts what its threads compress). With the default
    // unspecified order they were written as the threads finished them.
    let encoding = Encoding {
        line_order: LineOrder::Increasing,
        ..Encoding::FAST_LOSSLESS
    };
    ExrImage::from_encoded_channels((image.width, image.height), encoding, channels)
        .write()
        .to_buffered(&mut buffer)
        .map_err(std::io::Error::other)?;
    Ok(buffer.into_inner())
}

/// Writes the image by the file's extension; returns the EV used (PNG) or None (EXR). A
/// legend, if any, is drawn on a PNG's display values (an EXR keeps the radiance alone).
pub fn write_image(
    path: &Path,
    image: &Image,
    display: &Display,
    legend: Option<&Legend>,
) -> Result<Option<f64>> {
    match super::extension_of(path).as_deref() {
        Some("png") => {
            let (rgb, ev) = display_pixels(image, display, legend)?;
            write_png(path, &rgb, image.width, image.height)?;
            Ok(Some(ev))
        }
        Some("exr") => {
            let encoded = encode_exr(image).map_err(|e| Error::io(path, e))?;
            write_atomically(path, |out| out.write_all(&encoded))?;
            Ok(None)
        }
        _ => Err(Error::Usage(format!(
            "{}: the image must be .png or .exr",
            path.display()
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour::linear_to_srgb;
    use crate::image::display::ToneCurve;

    /// Exposure `ev`, clipped: the display of old.
    fn clipped(ev: Option<f64>) -> Display {
        Display {
            exposure: ev,
            curve: ToneCurve::Clip,
            key: crate::image::display::ExposureKey::Image,
            backdrop: None,
        }
    }

    #[test]
    fn srgb_matches_the_standard_at_its_knots() {
        assert_eq!(linear_to_srgb(0.0), 0.0);
        assert!((linear_to_srgb(1.0) - 1.0).abs() < 1e-12);
        assert!((linear_to_srgb(0.18) - 0.4613).abs() < 1e-3);
    }

    #[test]
    fn png_and_exr_are_written_and_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let image = Image::of_radiance(
            3,
            2,
            vec![
                0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 0.5, 0.0, 1.0, 0.125, 0.25, 0.0, 3.0, 0.0, 0.0, 0.0,
                1.0, 0.0,
            ],
        );
        let ev = write_image(
            &dir.path().join("a.png"),
            &image,
            &clipped(Some(-2.0)),
            None,
        )
        .unwrap();
        assert_eq!(ev, Some(-2.0));
        let decoder = png::Decoder::new(std::io::BufReader::new(
            std::fs::File::open(dir.path().join("a.png")).unwrap(),
        ));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        reader.next_frame(&mut buf).unwrap();
        // Every channel of every pixel: radiance v times 2^-2, sRGB-encoded.
        let expected: Vec<u8> = image
            .pixels
            .iter()
            .map(|&v| (linear_to_srgb(f64::from(v) * 0.25) * 255.0).round() as u8)
            .collect();
        assert_eq!(buf, expected);
        assert_eq!(buf[3], (linear_to_srgb(0.25) * 255.0).round() as u8); // pixel 1's red: 1.0 * 2^-2
        write_image(&dir.path().join("a.exr"), &image, &clipped(None), None).unwrap();
        let back = exr::prelude::read_first_rgba_layer_from_file(
            dir.path().join("a.exr"),
            |resolution, _| vec![0f32; 3 * resolution.width() * resolution.height()],
            |pixels, position, (r, g, b, _a): (f32, f32, f32, f32)| {
                let at = 3 * (position.y() * 3 + position.x());
                pixels[at..at + 3].copy_from_slice(&[r, g, b]);
            },
        )
        .unwrap();
        assert_eq!(back.layer_data.channel_data.pixels, image.pixels);
    }

    /// An image of many blocks is written with its blocks in order, so the file's bytes are
    /// a function of the image: the header says increasing order (lineOrder 0) and the
    /// offset table that follows it (attributes name\0 type\0 size value, ended by an empty
    /// name) increases.
    #[test]
    fn an_exr_of_many_blocks_is_written_in_block_order() {
        let dir = tempfile::tempdir().unwrap();
        let (width, height) = (300, 200);
        let image = Image::of_radiance(
            width,
            height,
            (0..3 * width * height)
                .map(|i| (i % 97) as f32 * 0.01)
                .collect(),
        );
        let path = dir.path().join("many.exr");
        write_image(&path, &image, &clipped(None), None).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let mut at = 8;
        let (mut chunks, mut line_order) = (None, None);
        loop {
            let name_end = at + bytes[at..].iter().position(|&b| b == 0).unwrap();
            if name_end == at {
                at += 1;
                break;
            }
            let name = std::str::from_utf8(&bytes[at..name_end]).unwrap();
            let type_end =
                name_end + 1 + bytes[name_end + 1..].iter().position(|&b| b == 0).unwrap();
            let size = i32::from_le_bytes(bytes[type_end + 1..type_end + 5].try_into().unwrap());
            let value = type_end + 5;
            if name == "chunkCount" {
                chunks = Some(i32::from_le_bytes(
                    bytes[value..value + 4].try_into().unwrap(),
                ));
            }
            if name == "lineOrder" {
                line_order = Some(bytes[value]);
            }
            at = value + size as usize;
        }
        assert_eq!(line_order, Some(0), "not INCREASING_Y");
        let chunks = chunks.expect("a chunkCount attribute") as usize;
        assert!(chunks >= 12, "only {chunks} blocks");
        let offsets: Vec<u64> = (0..chunks)
            .map(|i| u64::from_le_bytes(bytes[at + 8 * i..at + 8 * i + 8].try_into().unwrap()))
            .collect();
        assert!(
            offsets.windows(2).all(|w| w[0] < w[1]),
            "blocks out of order: {offsets:?}"
        );
        write_image(&dir.path().join("again.exr"), &image, &clipped(None), None).unwrap();
        assert_eq!(std::fs::read(dir.path().join("again.exr")).unwrap(), bytes);
    }
}

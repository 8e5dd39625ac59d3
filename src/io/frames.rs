//! Writing the frames of an orbit, a camera path or a time series with one exposure: as
//! numbered files named as ParaView's SaveAnimation names them (`frames.0000.png`, ...), or
//! as one animated PNG (`.apng`, which browsers play).
//!
//! With a fixed exposure (or EXR frames, which keep radiance), every frame is written as it
//! comes; an automatic exposure over all frames needs them all first, so their radiance is
//! held until [`FrameWriter::finish`], within [`MAX_HELD_BYTES`] (as are an animation's
//! encoded frames).

use std::path::{Path, PathBuf};

use super::image::write_image;
use super::{extension_of, write_atomically};
use crate::error::{Error, Result};
use crate::image::Image;
use crate::image::display::{Display, to_srgb8};
use crate::legend::Legend;

/// Frames per second of an animated PNG unless told.
pub const DEFAULT_FPS: f64 = 24.0;

/// The most bytes of frames held for an automatic exposure over all of them.
pub const MAX_HELD_BYTES: usize = 4 << 30;

/// Where frame `index` of `count` goes: `path` itself for one frame; for several, the names
/// ParaView's SaveAnimation gives, `stem.0000.ext`, `stem.0001.ext`, ... (more digits past
/// 10000 frames).
pub fn frame_path(path: &Path, index: usize, count: usize) -> PathBuf {
    if count <= 1 {
        return path.to_path_buf();
    }
    let digits = (count - 1).to_string().len().max(4);
    let stem = path.file_stem().unwrap_or_default().to_string_lossy();
    let name = match path.extension() {
        Some(ext) => format!("{stem}.{index:0digits$}.{}", ext.to_string_lossy()),
        None => format!("{stem}.{index:0digits$}"),
    };
    path.with_file_name(name)
}

/// Writes frames one at a time as they are rendered.
pub struct FrameWriter {
    path: PathBuf,
    count: usize,
    display: Display,
    legend: Option<Legend>,
    fps: f64,
    animated: bool,
    exr: bool,
    /// Frames waiting for the automatic exposure over all of them.
    held: Vec<Image>,
    /// An animation's encoded frames (8-bit RGB).
    encoded: Vec<Vec<u8>>,
    size: Option<(usize, usize)>,
    written: Vec<PathBuf>,
    ev: Option<f64>,
}

impl FrameWriter {
    /// A writer of `count` frames of `width` x `height` to `path` (`.png`, `.exr`, `.apng`);
    /// refused where an automatic exposure would hold more than [`MAX_HELD_BYTES`].
    pub fn new(
        path: &Path,
        count: usize,
        (width, height): (usize, usize),
        display: Display,
        legend: Option<Legend>,
        fps: f64,
    ) -> Result<FrameWriter> {
        let extension = extension_of(path);
        let animated = extension.as_deref() == Some("apng");
        if !(fps.is_finite() && (0.001..=1000.0).contains(&fps)) {
            return Err(Error::Usage(format!(
                "fps = {fps}: from 0.001 to 1000 frames per second"
            )));
        }
        let exr = extension.as_deref() == Some("exr");
        let holds = display.exposure.is_none() && !exr;
        // Radiance, haze and see-through: 7 floats a pixel.
        let bytes = count.saturating_mul(width * height).saturating_mul(28);
        if holds && count > 1 && bytes > MAX_HELD_BYTES {
            return Err(Error::Usage(format!(
                "{count} frames of {width}x{height} hold {:.1} GiB for one automatic exposure over all of them (at most {} GiB): give --exposure EV to write each frame as it is made",
                bytes as f64 / f64::from(1 << 30),
                MAX_HELD_BYTES >> 30
            )));
        }
        // An animation is encoded in memory: its frames' 3 bytes a pixel.
        let encoded = count.saturating_mul(width * height).saturating_mul(3);
        if animated && encoded > MAX_HELD_BYTES {
            return Err(Error::Usage(format!(
                "{count} frames of {width}x{height} make an animated PNG of up to {:.1} GiB (at most {} GiB): write numbered frames (-o NAME.png) instead",
                encoded as f64 / f64::from(1 << 30),
                MAX_HELD_BYTES >> 30
            )));
        }
        Ok(FrameWriter {
            path: path.to_path_buf(),
            count,
            display,
            legend,
            fps,
            animated,
            exr,
            held: Vec::new(),
            encoded: Vec::new(),
            size: None,
            written: Vec::new(),
            ev: None,
        })
    }

    /// Takes the next frame (all of one size).
    pub fn push(&mut self, image: Image) -> Result<()> {
        let size = (image.width, image.height);
        if *self.size.get_or_insert(size) != size {
            return Err(Error::Usage(format!(
                "{}: every frame has the size of the first ({:?}), not {size:?}",
                self.path.display(),
                self.size
            )));
        }
        match self.display.exposure {
            // EXR frames keep radiance: no exposure.
            _ if self.exr => self.emit(&image, 0.0),
            Some(ev) => self.emit(&image, ev),
            None => {
                self.held.push(image);
                Ok(())
            }
        }
    }

    /// Writes frame `image` (the next) at exposure `ev`, or encodes it for the animation.
    fn emit(&mut self, image: &Image, ev: f64) -> Result<()> {
        self.ev = Some(ev);
        let display = self.display.at(ev);
        if self.animated {
            let mut rgb = to_srgb8(image, &display, ev);
            if let Some(legend) = &self.legend {
                legend.draw(&mut rgb, image.width, image.height)?;
            }
            self.encoded.push(rgb);
            return Ok(());
        }
        let at = frame_path(&self.path, self.written.len(), self.count);
        let used = write_image(&at, image, &display, self.legend.as_ref())?;
        self.ev = used;
        self.written.push(at);
        Ok(())
    }

    /// Writes what is held (with the automatic exposure over every frame) and the animation;
    /// returns the EV used (None for EXR) and the files written.
    pub fn finish(mut self) -> Result<(Option<f64>, Vec<PathBuf>)> {
        if !self.held.is_empty() {
            let held = std::mem::take(&mut self.held);
            let ev = self.display.ev(&held.iter().collect::<Vec<_>>());
            for image in &held {
                self.emit(image, ev)?;
            }
        }
        if self.animated {
            let Some((width, height)) = self.size else {
                return Err(Error::Usage(format!(
                    "{}: no frames to write",
                    self.path.display()
                )));
            };
            write_apng(&self.path, &self.encoded, width, height, self.fps)?;
            self.written.push(self.path.clone());
        }
        Ok((self.ev, self.written))
    }
}

/// Writes frames of 8-bit RGB as one animated PNG (APNG), each shown 1 / fps s, looping,
/// atomically. The first frame is also the still image of viewers without APNG.
fn write_apng(
    path: &Path,
    frames: &[Vec<u8>],
    width: usize,
    height: usize,
    fps: f64,
) -> Result<()> {
    let failed = |e: png::EncodingError| Error::io(path, std::io::Error::other(e));
    let (numerator, denominator) = frame_delay(fps);
    let mut encoded = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut encoded, width as u32, height as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        encoder
            .set_animated(frames.len() as u32, 0)
            .map_err(failed)?;
        encoder
            .set_frame_delay(numerator, denominator)
            .map_err(failed)?;
        let mut writer = encoder.write_header().map_err(failed)?;
        for frame in frames {
            writer.write_image_data(frame).map_err(failed)?;
        }
        writer.finish().map_err(failed)?;
    }
    write_atomically(path, |out| out.write_all(&encoded))
}

/// A frame's delay 1 / fps s as APNG's fraction of u16s: 1000 / round(1000 fps) in lowest
/// terms (halved until the denominator fits).
fn frame_delay(fps: f64) -> (u16, u16) {
    let gcd = |mut a: u64, mut b: u64| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    let (mut n, mut d) = (1000u64, (fps * 1000.0).round().max(1.0) as u64);
    let g = gcd(n, d);
    (n, d) = (n / g, d / g);
    while d > u64::from(u16::MAX) || n > u64::from(u16::MAX) {
        (n, d) = ((n / 2).max(1), (d / 2).max(1));
    }
    (n as u16, d as u16)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_named_as_paraview_names_them() {
        let p = Path::new("out/frames.png");
        assert_eq!(frame_path(p, 3, 1), p);
        assert_eq!(frame_path(p, 3, 12), Path::new("out/frames.0003.png"));
        assert_eq!(frame_path(p, 7, 20_000), Path::new("out/frames.00007.png"));
        assert_eq!(frame_delay(24.0), (1, 24));
        assert_eq!(frame_delay(29.97), (100, 2997));
        assert_eq!(frame_delay(0.5), (2, 1));
    }
}

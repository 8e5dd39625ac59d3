//! How a radiance image becomes display values, in this order: the exposure (a factor
//! 2^EV), the tone curve (per channel), the backdrop seen through the haze, the sRGB
//! encoding:
//!   d_c = min(1, curve(2^EV L_c) + T_c B_c),
//! with T the pixel's transmittance to the background and B the backdrop's linear colour. The
//! backdrop is a display colour, not light: it lights nothing and does not change with the
//! exposure (the physical `background` radiance is part of L).

use crate::colour::{Rgb, linear_to_srgb};
use crate::error::{Error, Result};

use super::Image;

/// The tone curve from exposed radiance x >= 0 to display values in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ToneCurve {
    /// min(x, 1): linear up to white, clipped above.
    #[default]
    Clip,
    /// Reinhard's x / (1 + x).
    Reinhard,
    /// Narkowicz's fit of the ACES filmic curve (RRT and sRGB ODT), 2015:
    ///   x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14), clamped to [0, 1].
    /// Linear-looking in the shadows, a shoulder that rolls highlights off instead of
    /// clipping them.
    Aces,
}

impl ToneCurve {
    pub const NAMES: &str = "clip, reinhard or aces";

    pub fn name(self) -> &'static str {
        match self {
            ToneCurve::Clip => "clip",
            ToneCurve::Reinhard => "reinhard",
            ToneCurve::Aces => "aces",
        }
    }

    /// The display value of exposed radiance `x`.
    pub fn apply(self, x: f64) -> f64 {
        let x = x.max(0.0);
        match self {
            ToneCurve::Clip => x.min(1.0),
            ToneCurve::Reinhard => x / (1.0 + x),
            ToneCurve::Aces => {
                (x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
            }
        }
    }

    /// The exposed radiance the curve shows as `y` in (0, 1): y (clip), y / (1 - y)
    /// (Reinhard), and for the ACES fit the positive root of
    ///   (2.43 y - 2.51) x^2 + (0.59 y - 0.03) x + 0.14 y = 0.
    pub fn inverse(self, y: f64) -> f64 {
        match self {
            ToneCurve::Clip => y,
            ToneCurve::Reinhard => y / (1.0 - y),
            ToneCurve::Aces => {
                let (a, b, c) = (2.43 * y - 2.51, 0.59 * y - 0.03, 0.14 * y);
                (-b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)
            }
        }
    }
}

/// What the automatic exposure keys on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ExposureKey {
    /// The haze's radiance, with a ceiling for the brightest pixels (a lit floor).
    Haze,
    /// Every pixel's radiance.
    #[default]
    Image,
}

impl ExposureKey {
    pub fn name(self) -> &'static str {
        match self {
            ExposureKey::Haze => "haze",
            ExposureKey::Image => "image",
        }
    }
}

impl std::str::FromStr for ExposureKey {
    type Err = Error;
    fn from_str(text: &str) -> Result<ExposureKey> {
        [ExposureKey::Haze, ExposureKey::Image]
            .into_iter()
            .find(|k| k.name() == text)
            .ok_or_else(|| Error::Usage(format!("exposure key '{text}': use haze or image")))
    }
}

impl std::str::FromStr for ToneCurve {
    type Err = Error;
    fn from_str(text: &str) -> Result<ToneCurve> {
        [ToneCurve::Clip, ToneCurve::Reinhard, ToneCurve::Aces]
            .into_iter()
            .find(|c| c.name() == text)
            .ok_or_else(|| Error::Usage(format!("tone curve '{text}': use {}", ToneCurve::NAMES)))
    }
}

/// Every choice between radiance and display values.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Display {
    /// Exposure in EV: radiance times 2^EV before the curve; None: automatic
    /// ([`auto_exposure`]).
    pub exposure: Option<f64>,
    pub curve: ToneCurve,
    /// What an automatic exposure keys on.
    pub key: ExposureKey,
    /// The colour seen where the image sees through to the background (linear display
    /// values); None: nothing added.
    pub backdrop: Option<Rgb>,
}

impl Display {
    /// The exposure (EV) for `images`: the one set, or the automatic one over all of them.
    pub fn ev(&self, images: &[&Image]) -> f64 {
        self.exposure
            .unwrap_or_else(|| auto_exposure(images, self.curve, self.key))
    }

    /// The same display with its exposure fixed at `ev`.
    pub fn at(self, ev: f64) -> Display {
        Display {
            exposure: Some(ev),
            ..self
        }
    }
}

/// The display value the automatic exposure gives the key radiance (before the backdrop).
pub const KEY_DISPLAY: f64 = 0.9;

/// The display value the brightest pixels may reach under the haze's key.
pub const CEILING_DISPLAY: f64 = 0.75;

/// The percentile of the key radiance and of the ceiling.
pub const KEY_PERCENTILE: f64 = 0.995;

/// The exposure (EV) for `images` through `curve`. Keyed on the image: the 99.5th
/// percentile of every pixel's largest channel shown as [`KEY_DISPLAY`]. Keyed on the haze:
/// the 99.5th percentile of the haze's radiance (each pixel's largest channel, over the
/// pixels the haze lights) shown as [`KEY_DISPLAY`], unless that would show the image's
/// 99.5th percentile (a lit floor) above [`CEILING_DISPLAY`]: the lower of the two
/// exposures; images without haze planes or haze are keyed on the image. One exposure for
/// many frames is the key over all their pixels.
pub fn auto_exposure(images: &[&Image], curve: ToneCurve, key: ExposureKey) -> f64 {
    let haze: Vec<f32> = match key {
        ExposureKey::Image => Vec::new(),
        ExposureKey::Haze => images
            .iter()
            .flat_map(|i| i.haze.iter().copied())
            .filter(|v| *v > 0.0 && v.is_finite())
            .collect(),
    };
    let all: Vec<f32> = images
        .iter()
        .flat_map(|i| i.rgb())
        .map(|[r, g, b]| r.max(g).max(b))
        .filter(|v| v.is_finite())
        .collect();
    let ev = |values: Vec<f32>, display: f64| {
        percentile(values, KEY_PERCENTILE)
            .filter(|&v| v > 0.0)
            .map(|v| (curve.inverse(display) / f64::from(v)).log2())
    };
    let scene = if haze.is_empty() {
        ev(all, KEY_DISPLAY)
    } else {
        ev(all, CEILING_DISPLAY)
    };
    match (ev(haze, KEY_DISPLAY), scene) {
        (Some(haze), Some(scene)) => haze.min(scene),
        (haze, scene) => haze.or(scene).unwrap_or(0.0),
    }
}

/// What a display made of an image, as shares of its pixels: for reports, and to check
/// that a default image shows its haze.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct DisplayStats {
    /// The exposure used (EV).
    pub ev: f64,
    pub curve: ToneCurve,
    /// Pixels whose haze radiance is at least 5 % of the haze's key (its 99.5th
    /// percentile): where the haze shows.
    pub haze: f64,
    /// Pixels with a channel at full white (255).
    pub clipped: f64,
    /// Pixels that see more than 95 % of the background (the backdrop shows).
    pub background: f64,
}

impl DisplayStats {
    /// The shares for `image` under `display` at exposure `ev`.
    pub fn of(image: &Image, display: &Display, ev: f64) -> DisplayStats {
        let pixels = (image.width * image.height).max(1) as f64;
        let share = |n: usize| n as f64 / pixels;
        let positive: Vec<f32> = image.haze.iter().copied().filter(|v| *v > 0.0).collect();
        let key = percentile(positive, KEY_PERCENTILE).unwrap_or(0.0);
        let haze = image
            .haze
            .iter()
            .filter(|&&v| key > 0.0 && v >= 0.05 * key)
            .count();
        let shown = to_srgb8(image, display, ev);
        let clipped = shown
            .chunks_exact(Image::CHANNELS)
            .filter(|p| p.contains(&255))
            .count();
        let background = image
            .see_through
            .chunks_exact(Image::CHANNELS)
            .filter(|t| t.iter().sum::<f32>() > 3.0 * 0.95)
            .count();
        DisplayStats {
            ev,
            curve: display.curve,
            haze: share(haze),
            clipped: share(clipped),
            background: share(background),
        }
    }
}

/// The p-quantile of `values` (the value at rank floor(p n)), None for none.
fn percentile(mut values: Vec<f32>, p: f64) -> Option<f32> {
    if values.is_empty() {
        return None;
    }
    let k = ((values.len() as f64 * p) as usize).min(values.len() - 1);
    let (_, &mut value, _) = values.select_nth_unstable_by(k, f32::total_cmp);
    Some(value)
}

/// The image's 8-bit sRGB values (R, G, B per pixel) under `display`, at exposure `ev`.
pub fn to_srgb8(image: &Image, display: &Display, ev: f64) -> Vec<u8> {
    let scale = 2f64.powf(ev);
    let encode = |d: f64| (linear_to_srgb(d) * 255.0).round() as u8;
    match display.backdrop {
        Some(backdrop) if image.see_through.len() == image.pixels.len() => image
            .pixels
            .iter()
            .zip(&image.see_through)
            .enumerate()
            .map(|(i, (&l, &t))| {
                let b = backdrop.0[i % Image::CHANNELS];
                encode(display.curve.apply(f64::from(l) * scale) + f64::from(t) * b)
            })
            .collect(),
        _ => image
            .pixels
            .iter()
            .map(|&l| encode(display.curve.apply(f64::from(l) * scale)))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_curve_rises_from_0_to_at_most_1_and_inverts() {
        for curve in [ToneCurve::Clip, ToneCurve::Reinhard, ToneCurve::Aces] {
            assert_eq!(curve.apply(0.0), 0.0, "{curve:?}");
            let mut last = 0.0;
            for i in 1..2000 {
                let x = f64::from(i) * 0.01;
                let y = curve.apply(x);
                assert!(y >= last && y <= 1.0, "{curve:?} at {x}: {y}");
                last = y;
            }
            for d in [0.1, 0.5, KEY_DISPLAY] {
                let x = curve.inverse(d);
                assert!((curve.apply(x) - d).abs() < 1e-9, "{curve:?}: {d} -> {x}");
            }
            assert_eq!(curve.name().parse::<ToneCurve>().unwrap(), curve);
        }
        // Narkowicz's fit at 0.18 (0.2669) and 1 (2.54 / 3.16).
        assert!((ToneCurve::Aces.apply(0.18) - 0.086_724 / 0.324_932).abs() < 1e-12);
        assert!((ToneCurve::Aces.apply(1.0) - 2.54 / 3.16).abs() < 1e-12);
        assert!("filmic".parse::<ToneCurve>().is_err());
    }

    fn image(pixels: Vec<f32>, haze: Vec<f32>, see_through: Vec<f32>) -> Image {
        Image {
            width: haze.len().max(1),
            height: 1,
            pixels,
            haze,
            see_through,
        }
    }

    /// The key is the haze's, not the brighter floor's; without haze planes, the whole image's.
    #[test]
    fn the_automatic_exposure_keys_on_the_haze() {
        // Four pixels: floor at 8, floor at 8, haze at 0.5 over the floor, background.
        let pixels = vec![8.0, 8.0, 8.0, 8.0, 8.0, 8.0, 8.5, 8.5, 8.5, 0.0, 0.0, 0.0];
        let lit = image(pixels.clone(), vec![0.0, 0.0, 0.5, 0.0], vec![0.0; 12]);
        // The haze's key would show the floor at 8 / 0.5 * 0.9: the ceiling holds it at 0.97.
        let ev = auto_exposure(&[&lit], ToneCurve::Clip, ExposureKey::Haze);
        assert!((2f64.powf(ev) * 8.5 - CEILING_DISPLAY).abs() < 1e-9, "{ev}");
        let dim_floor: Vec<f32> = pixels.iter().map(|v| v / 32.0).collect();
        let under = image(dim_floor, vec![0.0, 0.0, 0.5, 0.0], vec![0.0; 12]);
        let ev = auto_exposure(&[&under], ToneCurve::Clip, ExposureKey::Haze);
        assert!((2f64.powf(ev) * 0.5 - KEY_DISPLAY).abs() < 1e-9, "{ev}");
        // Keyed on the image, clipped: the 99.5th percentile of every pixel at 0.9, exactly.
        let ev = auto_exposure(&[&lit], ToneCurve::Clip, ExposureKey::Image);
        assert_eq!(ev, (0.9f64 / 8.5).log2());
        let plain = Image::of_radiance(4, 1, pixels);
        let ev = auto_exposure(&[&plain], ToneCurve::Clip, ExposureKey::Haze);
        assert!((2f64.powf(ev) * 8.5 - KEY_DISPLAY).abs() < 1e-9, "{ev}");
        // Two frames: one key over both.
        let dim = image(vec![0.0; 12], vec![0.0, 0.0, 0.25, 0.0], vec![0.0; 12]);
        let both = auto_exposure(&[&dim, &lit], ToneCurve::Clip, ExposureKey::Haze);
        assert_eq!(
            both,
            auto_exposure(&[&lit], ToneCurve::Clip, ExposureKey::Haze)
        );
        assert_eq!(auto_exposure(&[], ToneCurve::Aces, ExposureKey::Haze), 0.0);
    }

    #[test]
    fn the_backdrop_shows_as_much_as_the_pixel_sees_through() {
        let backdrop = Rgb([0.2, 0.4, 0.6]);
        let img = image(
            vec![0.0, 0.0, 0.0, 0.5, 0.5, 0.5],
            vec![0.0, 0.5],
            vec![1.0, 1.0, 1.0, 0.5, 0.25, 0.0],
        );
        let display = Display {
            exposure: None,
            curve: ToneCurve::Clip,
            key: ExposureKey::Image,
            backdrop: Some(backdrop),
        };
        let encode = |d: f64| (linear_to_srgb(d) * 255.0).round() as u8;
        assert_eq!(
            to_srgb8(&img, &display, 0.0),
            vec![
                encode(0.2),
                encode(0.4),
                encode(0.6),
                encode(0.5 + 0.5 * 0.2),
                encode(0.5 + 0.25 * 0.4),
                encode(0.5)
            ]
        );
        let none = Display {
            backdrop: None,
            ..display
        };
        assert_eq!(to_srgb8(&img, &none, 0.0)[..3], [0, 0, 0]);
    }
}

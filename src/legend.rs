//! The legend drawn into a PNG (`--legend`), as ParaView's scalar bar: a vertical bar of the
//! medium's scattering colour C(v) over the transfer's window, the value rising upward
//! (logarithmically on a log scale), values outside every band (no haze) drawn
//! dark, ticks at the window's ends and between them (round values; decades on a log scale),
//! the array's name above, and each band's range beside it. It is drawn on the exposed,
//! sRGB-encoded pixels; the EXR's radiance is never touched. Also owns the font that every
//! drawing of text uses (DejaVu Sans, embedded).

use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::colour::linear_to_srgb;
use crate::error::{Error, Result};
use crate::field::{Scale, Transfer};

/// DejaVu Sans (its licence in assets/), for every text drawn into an image.
pub static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// What a legend shows: the array's name and the transfer it reads colours from.
#[derive(Debug, Clone)]
pub struct Legend {
    pub title: String,
    pub transfer: Transfer,
}

/// The bar's value at fraction f in [0, 1] of its height from the bottom.
fn value_at(transfer: &Transfer, f: f64) -> f64 {
    let (lo, hi) = transfer.window();
    match transfer.scale() {
        Scale::Linear => lo + f * (hi - lo),
        Scale::Log => lo * (hi / lo).powf(f),
    }
}

/// Where value v lies on the bar, as a fraction of its height from the bottom.
fn fraction_of(transfer: &Transfer, v: f64) -> f64 {
    let (lo, hi) = transfer.window();
    if hi <= lo {
        return 0.5;
    }
    match transfer.scale() {
        Scale::Linear => (v - lo) / (hi - lo),
        Scale::Log => (v / lo).ln() / (hi / lo).ln(),
    }
}

/// Tick values: the window's ends and round values between them (1, 2 or 5 times a power of
/// ten apart, about five in all), or the decades inside a log window.
pub fn ticks(transfer: &Transfer) -> Vec<f64> {
    let (lo, hi) = transfer.window();
    let mut ticks = vec![lo];
    if hi > lo {
        let inner: Vec<f64> = match transfer.scale() {
            Scale::Log => {
                let (a, b) = (lo.log10().ceil() as i32, hi.log10().floor() as i32);
                (a..=b).map(|k| 10f64.powi(k)).collect()
            }
            Scale::Linear => {
                let raw = (hi - lo) / 4.0;
                let magnitude = 10f64.powf(raw.log10().floor());
                let step = [1.0, 2.0, 5.0, 10.0]
                    .iter()
                    .map(|m| m * magnitude)
                    .find(|&s| s >= raw)
                    .unwrap_or(10.0 * magnitude);
                let first = (lo / step).ceil() as i64;
                let last = (hi / step).floor() as i64;
                (first..=last).map(|k| k as f64 * step).collect()
            }
        };
        // Inner ticks too close to an end would overlap its label.
        let gap = 0.08;
        ticks.extend(inner.into_iter().filter(|&v| {
            let f = fraction_of(transfer, v);
            f > gap && f < 1.0 - gap
        }));
        ticks.push(hi);
    }
    ticks
}

/// A value as a label: at most four significant digits, no trailing zeros.
pub fn label(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let magnitude = v.abs().log10();
    if !(-3.0..5.0).contains(&magnitude) {
        return format!("{v:.2e}");
    }
    let decimals = (3 - magnitude.floor() as i32).clamp(0, 6) as usize;
    let text = format!("{v:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

impl Legend {
    /// Draws the legend at the right of an image of `width` x `height` sRGB pixels (`rgb`,
    /// three bytes a pixel, row by row), scaled to the image's height.
    pub fn draw(&self, rgb: &mut [u8], width: usize, height: usize) -> Result<()> {
        let drawing = |e: String| Error::Usage(format!("legend: {e}"));
        let scale = (height as f64 / 512.0).clamp(0.5, 4.0);
        let px = |v: f64| (v * scale).round() as i32;
        let (bar_w, margin) = (px(18.0), px(14.0));
        let text_w = px(70.0);
        let x0 = width as i32 - margin - text_w - bar_w;
        let (y0, y1) = (px(40.0), height as i32 - px(30.0));
        if x0 < 0 || y1 - y0 < 20 {
            return Ok(()); // too small an image to hold a legend
        }
        let t = &self.transfer;
        // A dark panel under the legend, so its text reads over a bright image.
        let left = if t.bands().is_empty() {
            x0 - px(30.0)
        } else {
            x0 - px(80.0)
        }
        .max(0);
        let (top, bottom) = (
            (y0 - px(34.0)).max(0),
            (y1 + px(16.0)).min(height as i32 - 1),
        );
        let right = (width as i32 - px(4.0)).max(left);
        for y in top..=bottom {
            for x in left..right {
                let at = 3 * (y as usize * width + x as usize);
                for c in &mut rgb[at..at + 3] {
                    *c = (f64::from(*c) * 0.3).round() as u8;
                }
            }
        }
        // The bar, row by row from the top (the window's high end).
        for y in y0..=y1 {
            let f = f64::from(y1 - y) / f64::from(y1 - y0);
            let v = value_at(t, f);
            let in_bands = t.bands().is_empty() || t.bands().iter().any(|b| b.lo <= v && v <= b.hi);
            let colour = if in_bands {
                t.colour(v)
                    .0
                    .map(|c| (linear_to_srgb(c) * 255.0).round() as u8)
            } else {
                [40, 40, 40]
            };
            for x in x0..x0 + bar_w {
                let at = 3 * (y as usize * width + x as usize);
                rgb[at..at + 3].copy_from_slice(&colour);
            }
        }
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
        let area =
            BitMapBackend::with_buffer(rgb, (width as u32, height as u32)).into_drawing_area();
        let white = RGBColor(235, 235, 235);
        let outline = ShapeStyle::from(&white).stroke_width(1);
        area.draw(&Rectangle::new(
            [(x0 - 1, y0 - 1), (x0 + bar_w, y1 + 1)],
            outline,
        ))
        .map_err(|e| drawing(e.to_string()))?;
        let font = ("sans-serif", px(13.0).max(8)).into_font().color(&white);
        let title = ("sans-serif", px(15.0).max(9)).into_font().color(&white);
        area.draw_text(&self.title, &title, (x0 - px(20.0), y0 - px(26.0)))
            .map_err(|e| drawing(e.to_string()))?;
        for v in ticks(t) {
            let y = y1 - (fraction_of(t, v) * f64::from(y1 - y0)).round() as i32;
            area.draw(&PathElement::new(
                [(x0 + bar_w, y), (x0 + bar_w + px(5.0), y)],
                outline,
            ))
            .map_err(|e| drawing(e.to_string()))?;
            area.draw_text(&label(v), &font, (x0 + bar_w + px(8.0), y - px(7.0)))
                .map_err(|e| drawing(e.to_string()))?;
        }
        // Each band's range, left of the bar at its middle.
        for b in t.bands() {
            let (lo, hi) = t.window();
            let (a, z) = (b.lo.clamp(lo, hi), b.hi.clamp(lo, hi));
            let middle = 0.5 * (fraction_of(t, a) + fraction_of(t, z));
            let y = y1 - (middle * f64::from(y1 - y0)).round() as i32;
            let text = format!("{}–{}", label(b.lo), label(b.hi));
            let right = x0 - px(6.0);
            let estimate = (text.chars().count() as f64 * 7.5 * scale) as i32;
            area.draw_text(&text, &font, (right - estimate, y - px(7.0)))
                .map_err(|e| drawing(e.to_string()))?;
        }
        area.present().map_err(|e| drawing(e.to_string()))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::Outside;

    #[test]
    fn ticks_are_round_and_keep_the_window_s_ends() {
        let t = Transfer::new(2.0, 60.0, Scale::Linear, Outside::Clamp).unwrap();
        assert_eq!(ticks(&t), vec![2.0, 20.0, 40.0, 60.0]);
        let log = Transfer::new(0.5, 2000.0, Scale::Log, Outside::Clamp).unwrap();
        assert_eq!(ticks(&log), vec![0.5, 1.0, 10.0, 100.0, 1000.0, 2000.0]);
        let step = Transfer::new(3.0, 3.0, Scale::Linear, Outside::Clamp).unwrap();
        assert_eq!(ticks(&step), vec![3.0]);
        assert_eq!(label(0.18503), "0.185");
        assert_eq!(label(62.4797), "62.48");
        assert_eq!(label(20.0), "20");
        assert_eq!(label(-1.5), "-1.5");
        assert_eq!(label(1.0e-7), "1.00e-7");
    }

    /// The bar shows the map's colours from the bottom (low values) up, dark where no band
    /// holds the value, and leaves the rest of the image alone.
    #[test]
    fn the_bar_shows_the_colours_of_the_window() {
        use crate::colour::Rgb;
        use crate::field::Band;
        let t = Transfer::new(0.0, 10.0, Scale::Linear, Outside::Clamp)
            .unwrap()
            .with_bands(&[Band {
                lo: 5.0,
                hi: 10.0,
                colour: Some(Rgb([1.0, 0.0, 0.0])),
            }])
            .unwrap();
        let legend = Legend {
            title: "T".into(),
            transfer: t,
        };
        let (w, h) = (300, 256);
        let mut rgb = vec![0u8; 3 * w * h];
        legend.draw(&mut rgb, w, h).unwrap();
        let pixel = |x: usize, y: usize| &rgb[3 * (y * w + x)..3 * (y * w + x) + 3];
        let scale = 0.5;
        let x = w - (14.0 * scale) as usize - (70.0 * scale) as usize - (18.0 * scale) as usize + 4;
        assert_eq!(pixel(x, 40), [255, 0, 0], "the top: the red band");
        assert_eq!(pixel(x, 220), [40, 40, 40], "the bottom: no haze");
        assert_eq!(pixel(5, 128), [0, 0, 0], "the image itself");
        // Under the panel an image is darkened to 0.3 of itself.
        let mut white = vec![255u8; 3 * w * h];
        legend.draw(&mut white, w, h).unwrap();
        let at = 3 * (20 * w + (x - 12));
        assert_eq!(&white[at..at + 3], [77, 77, 77], "the panel");
        assert_eq!(
            &white[3 * 128 * w..3 * 128 * w + 3],
            [255, 255, 255],
            "left alone"
        );
    }
}

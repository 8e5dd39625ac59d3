//! Colour in the light transport: [`Rgb`], a triple of linear Rec.709 (sRGB primaries)
//! channels that weights, powers, reflectances and radiances carry; the sRGB transfer curve
//! between display values and linear ones; how colours are written on the command line; and
//! colour maps ([`map`]), which turn a field's value into the medium's scattering colour.
//!
//! Extinction stays grey: a colour scales what scatters or reflects per channel, so every
//! channel follows the same paths and the operations below are channel by channel. A white
//! colour (1, 1, 1) multiplies by exactly 1 in every channel, so grey scenes keep their bits.

pub mod map;

use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Sub};

use crate::error::{Error, Result};

/// Three linear channels (R, G, B), serialised as `[r, g, b]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(from = "[f64; 3]", into = "[f64; 3]")]
pub struct Rgb(pub [f64; 3]);

impl From<[f64; 3]> for Rgb {
    fn from(c: [f64; 3]) -> Rgb {
        Rgb(c)
    }
}

impl From<Rgb> for [f64; 3] {
    fn from(c: Rgb) -> [f64; 3] {
        c.0
    }
}

impl Rgb {
    pub const BLACK: Rgb = Rgb([0.0; 3]);
    pub const WHITE: Rgb = Rgb([1.0; 3]);

    /// The same value in every channel.
    pub const fn grey(v: f64) -> Rgb {
        Rgb([v, v, v])
    }

    pub fn map(self, f: impl Fn(f64) -> f64) -> Rgb {
        Rgb(self.0.map(f))
    }

    /// The largest channel.
    pub fn max(self) -> f64 {
        self.0[0].max(self.0[1]).max(self.0[2])
    }

    /// The smallest channel.
    pub fn min(self) -> f64 {
        self.0[0].min(self.0[1]).min(self.0[2])
    }

    /// Whether every channel is the same.
    pub fn is_grey(self) -> bool {
        self.0[0] == self.0[1] && self.0[1] == self.0[2]
    }

    pub fn is_finite(self) -> bool {
        self.0.iter().all(|c| c.is_finite())
    }

    /// Channel by channel a / b, 0 where b is 0 (a channel that carries nothing).
    pub fn ratio(self, b: Rgb) -> Rgb {
        Rgb(std::array::from_fn(|c| {
            if b.0[c] != 0.0 {
                self.0[c] / b.0[c]
            } else {
                0.0
            }
        }))
    }

    /// Parses a colour as the command line writes one: `#RRGGBB` (display sRGB, 8 bits a
    /// channel, decoded to linear) or `R:G:B` (linear, each finite and >= 0).
    pub fn parse(text: &str) -> Result<Rgb> {
        let bad = |why: &str| Error::Usage(format!("colour '{text}': {why}"));
        if let Some(hex) = text.strip_prefix('#') {
            if hex.len() != 6 || !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
                return Err(bad("write #RRGGBB with six hexadecimal digits"));
            }
            let channel = |i: usize| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).unwrap();
            return Ok(Rgb(std::array::from_fn(|i| {
                srgb_to_linear(f64::from(channel(i)) / 255.0)
            })));
        }
        let parts: Vec<&str> = text.split(':').collect();
        if parts.len() != 3 {
            return Err(bad("write #RRGGBB or R:G:B (three linear values)"));
        }
        let mut rgb = [0.0; 3];
        for (out, part) in rgb.iter_mut().zip(&parts) {
            *out = part
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| bad(&format!("'{part}' is not a finite number >= 0")))?;
        }
        Ok(Rgb(rgb))
    }

    /// Whether a list item is a colour rather than a number: it starts with `#` or holds `:`.
    pub fn looks_like_colour(text: &str) -> bool {
        text.starts_with('#') || text.contains(':')
    }

    /// Checks that every channel is finite and in [0, max] (`what` names the colour).
    pub fn check_range(self, what: &str, max: f64) -> Result<Rgb> {
        if self
            .0
            .iter()
            .all(|c| c.is_finite() && (0.0..=max).contains(c))
        {
            Ok(self)
        } else {
            let upper = if max.is_finite() {
                format!("in [0, {max}]")
            } else {
                "finite and >= 0".to_string()
            };
            Err(Error::Usage(format!(
                "{what} {:?}: every channel must be {upper}",
                self.0
            )))
        }
    }
}

/// `{:e}`: one number for a grey value, else (r, g, b), each with the format's precision.
impl std::fmt::LowerExp for Rgb {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let one = |f: &mut std::fmt::Formatter<'_>, v: f64| match f.precision() {
            Some(p) => write!(f, "{v:.p$e}"),
            None => write!(f, "{v:e}"),
        };
        if self.is_grey() {
            return one(f, self.0[0]);
        }
        write!(f, "(")?;
        for (i, &v) in self.0.iter().enumerate() {
            if i > 0 {
                write!(f, ", ")?;
            }
            one(f, v)?;
        }
        write!(f, ")")
    }
}

impl Add for Rgb {
    type Output = Rgb;
    #[inline]
    fn add(self, b: Rgb) -> Rgb {
        Rgb([self.0[0] + b.0[0], self.0[1] + b.0[1], self.0[2] + b.0[2]])
    }
}

impl Sub for Rgb {
    type Output = Rgb;
    #[inline]
    fn sub(self, b: Rgb) -> Rgb {
        Rgb([self.0[0] - b.0[0], self.0[1] - b.0[1], self.0[2] - b.0[2]])
    }
}

impl AddAssign for Rgb {
    #[inline]
    fn add_assign(&mut self, b: Rgb) {
        *self = *self + b;
    }
}

impl Mul for Rgb {
    type Output = Rgb;
    #[inline]
    fn mul(self, b: Rgb) -> Rgb {
        Rgb([self.0[0] * b.0[0], self.0[1] * b.0[1], self.0[2] * b.0[2]])
    }
}

impl MulAssign for Rgb {
    #[inline]
    fn mul_assign(&mut self, b: Rgb) {
        *self = *self * b;
    }
}

/// Scalar times colour: the scalar's product with each channel (s * c, in that order).
impl Mul<Rgb> for f64 {
    type Output = Rgb;
    #[inline]
    fn mul(self, c: Rgb) -> Rgb {
        Rgb([self * c.0[0], self * c.0[1], self * c.0[2]])
    }
}

/// Colour times scalar: each channel's product with it (c * s, in that order).
impl Mul<f64> for Rgb {
    type Output = Rgb;
    #[inline]
    fn mul(self, s: f64) -> Rgb {
        Rgb([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
}

impl MulAssign<f64> for Rgb {
    #[inline]
    fn mul_assign(&mut self, s: f64) {
        *self = *self * s;
    }
}

impl Div<f64> for Rgb {
    type Output = Rgb;
    #[inline]
    fn div(self, s: f64) -> Rgb {
        Rgb([self.0[0] / s, self.0[1] / s, self.0[2] / s])
    }
}

/// A value that is grey or coloured, as scene files write one: a number (every channel) or
/// `[r, g, b]` (linear).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(untagged)]
pub enum GreyOrColour {
    Grey(f64),
    Colour(Rgb),
}

impl GreyOrColour {
    pub fn rgb(self) -> Rgb {
        match self {
            GreyOrColour::Grey(v) => Rgb::grey(v),
            GreyOrColour::Colour(c) => c,
        }
    }

    /// The grey form where every channel is the same, so grey values stay numbers.
    pub fn of(c: Rgb) -> GreyOrColour {
        if c.is_grey() {
            GreyOrColour::Grey(c.0[0])
        } else {
            GreyOrColour::Colour(c)
        }
    }

    /// Parses a number (grey) or a colour ([`Rgb::parse`]).
    pub fn parse(text: &str) -> Result<GreyOrColour> {
        if Rgb::looks_like_colour(text) {
            return Rgb::parse(text).map(GreyOrColour::Colour);
        }
        text.trim()
            .parse::<f64>()
            .map(GreyOrColour::Grey)
            .map_err(|_| {
                Error::Usage(format!(
                    "'{text}' is neither a number nor a colour (#RRGGBB, R:G:B)"
                ))
            })
    }
}

/// A number as Rust writes it, or [r, g, b].
impl std::fmt::Display for GreyOrColour {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GreyOrColour::Grey(v) => write!(f, "{v}"),
            GreyOrColour::Colour(c) => write!(f, "[{}, {}, {}]", c.0[0], c.0[1], c.0[2]),
        }
    }
}

/// The sRGB decoding of a display value c in [0, 1] (IEC 61966-2-1):
///   c / 12.92 for c <= 0.04045, else ((c + 0.055) / 1.055)^2.4.
pub fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The sRGB encoding of a linear value, clamped to [0, 1] first:
///   12.92 c for c <= 0.0031308, else 1.055 c^(1/2.4) - 0.055.
pub fn linear_to_srgb(linear: f64) -> f64 {
    let c = linear.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_parse_as_written() {
        assert_eq!(Rgb::parse("#ffffff").unwrap(), Rgb::WHITE);
        assert_eq!(Rgb::parse("#000000").unwrap(), Rgb::BLACK);
        let c = Rgb::parse("#FF8000").unwrap();
        assert_eq!(c.0[0], 1.0);
        // 0x80 = 128: ((128/255 + 0.055) / 1.055)^2.4 = 0.21586...
        assert!((c.0[1] - 0.215_860_5).abs() < 1e-6, "{c:?}");
        assert_eq!(Rgb::parse("0.5:0:2").unwrap(), Rgb([0.5, 0.0, 2.0]));
        for bad in [
            "#fff", "#gg0000", "1:2", "1:-1:0", "a:b:c", "1:2:3:4", "#1234567", "nan:0:0",
        ] {
            assert!(Rgb::parse(bad).is_err(), "{bad}");
        }
        assert!(Rgb::looks_like_colour("#102030") && Rgb::looks_like_colour("1:0:0"));
        assert!(!Rgb::looks_like_colour("0.5"));
    }

    #[test]
    fn the_srgb_curve_is_its_own_inverse_and_meets_its_knots() {
        for i in 0..=1000 {
            let c = f64::from(i) / 1000.0;
            assert!((linear_to_srgb(srgb_to_linear(c)) - c).abs() < 1e-12, "{c}");
        }
        assert!((srgb_to_linear(0.040_45) - 0.040_45 / 12.92).abs() < 1e-15);
        // The two pieces meet (continuity to 1e-7 at the knot, as the standard's constants give).
        let above = ((0.040_45f64 + 0.055) / 1.055).powf(2.4);
        assert!((above - 0.040_45 / 12.92).abs() < 1e-7);
        assert!((linear_to_srgb(2.0) - 1.0).abs() < 1e-15);
        assert_eq!(linear_to_srgb(-1.0), 0.0);
    }

    #[test]
    fn white_multiplies_by_exactly_one() {
        let x = Rgb([0.1, 1e-300, 7.3e12]);
        assert_eq!(x * Rgb::WHITE, x);
        assert_eq!(0.3 * Rgb::WHITE, Rgb::grey(0.3));
        assert_eq!(Rgb::grey(0.3).ratio(Rgb::grey(0.3)), Rgb::WHITE);
        assert_eq!(
            Rgb([1.0, 0.0, 2.0]).ratio(Rgb([2.0, 0.0, 4.0])),
            Rgb([0.5, 0.0, 0.5])
        );
    }
}

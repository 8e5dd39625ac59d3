//! Colour maps: display-sRGB control points over a value, interpolated in a colour space as
//! VTK's vtkColorTransferFunction does (so as ParaView does when it applies a preset), and the
//! table the transport reads them through.
//!
//! A map's control points x_0 < ... < x_n are rescaled to [0, 1] (x' = (x - x_0) / (x_n - x_0))
//! as ParaView rescales a preset to the data range; the map is then read at the transfer's
//! coordinate of a value, its place in the window (linear, or logarithmic on a log scale).
//! Between two points the colour is interpolated in the map's space:
//! - `RGB`: linearly in display sRGB;
//! - `HSV`: linearly in hue, saturation and value, hue in [0, 1] without wrapping round
//!   (ParaView turns VTK's HSVWrap off);
//! - `Lab`: linearly in CIE L*a*b* (D65 white, VTK's reference white (0.9505, 1, 1.089));
//! - `Diverging`: Moreland's diverging interpolation in Msh space ("Diverging Color Maps for
//!   Scientific Visualization", 2009) with VTK's constants: two saturated ends (s > 0.05)
//!   more than 0.33 pi of hue apart meet at an unsaturated white of M = max(M_1, M_2, 88),
//!   and the hue of an unsaturated end is spun by s sqrt(M_u^2 - M^2) / (M sin s) away
//!   from the saturated one's (toward it in purple hues, below -0.3 pi);
//! - `Step`: the colour of the first point at or above the value (VTK's step).
//!
//! Outside [x_0, x_n] the end colours hold (ParaView's default of clamping).

use super::{Rgb, linear_to_srgb, srgb_to_linear};
use crate::error::{Error, Result};

/// The space a map interpolates in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColourSpace {
    Rgb,
    Hsv,
    Lab,
    Diverging,
    Step,
}

impl ColourSpace {
    /// The space a ParaView preset's "ColorSpace" names (case as ParaView writes it, any
    /// case accepted).
    pub fn from_preset_name(name: &str) -> Option<ColourSpace> {
        match name.to_ascii_lowercase().as_str() {
            "rgb" => Some(ColourSpace::Rgb),
            "hsv" => Some(ColourSpace::Hsv),
            "lab" | "cielab" | "lab/ciede2000" => Some(ColourSpace::Lab),
            "diverging" => Some(ColourSpace::Diverging),
            "step" => Some(ColourSpace::Step),
            _ => None,
        }
    }
}

/// A colour map: control points (x, display sRGB in [0, 1]) in increasing x.
#[derive(Debug, Clone, PartialEq)]
pub struct ColourMap {
    pub name: String,
    pub space: ColourSpace,
    points: Vec<(f64, [f64; 3])>,
    /// A constant map made from a linear colour keeps it exactly.
    linear_constant: Option<Rgb>,
}

impl ColourMap {
    /// A map from control points, checked: at least one, x finite and non-decreasing,
    /// channels in [0, 1]. A map of one point is constant; where all points share one x, u = 0
    /// takes the first colour and every u > 0 the last.
    pub fn new(name: &str, space: ColourSpace, points: Vec<(f64, [f64; 3])>) -> Result<ColourMap> {
        let bad = |why: String| Err(Error::Usage(format!("colour map '{name}': {why}")));
        if points.is_empty() {
            return bad("has no control points".into());
        }
        for (i, (x, rgb)) in points.iter().enumerate() {
            if !x.is_finite() {
                return bad(format!("control point {i} has x = {x}"));
            }
            if !rgb.iter().all(|c| (0.0..=1.0).contains(c)) {
                return bad(format!(
                    "control point {i} has colour {rgb:?}, outside [0, 1]"
                ));
            }
            if i > 0 && *x < points[i - 1].0 {
                return bad(format!(
                    "control point {i} (x = {x}) comes before the one ahead of it (x = {})",
                    points[i - 1].0
                ));
            }
        }
        Ok(ColourMap {
            name: name.to_string(),
            space,
            points,
            linear_constant: None,
        })
    }

    /// The constant map of one linear colour (each channel in [0, 1]).
    pub fn constant(colour: Rgb) -> Result<ColourMap> {
        let colour = colour.check_range("a constant colour map's colour", 1.0)?;
        ColourMap::new(
            "constant",
            ColourSpace::Rgb,
            vec![(0.0, colour.0.map(linear_to_srgb))],
        )
        .map(|mut m| {
            // Kept exactly: the constant colour is linear already (encoding and decoding
            // would round it).
            m.linear_constant = Some(colour);
            m
        })
    }

    /// The first and last control points' x, as the map was given.
    pub fn range(&self) -> (f64, f64) {
        (self.points[0].0, self.points[self.points.len() - 1].0)
    }

    /// The control points rescaled to [0, 1].
    pub fn points(&self) -> impl Iterator<Item = (f64, [f64; 3])> + '_ {
        let (x0, x1) = (self.points[0].0, self.points[self.points.len() - 1].0);
        self.points.iter().map(move |&(x, rgb)| {
            let u = if x1 > x0 { (x - x0) / (x1 - x0) } else { 0.0 };
            (u, rgb)
        })
    }

    /// The display colour at u in [0, 1] of the rescaled map (clamped outside).
    pub fn display(&self, u: f64) -> [f64; 3] {
        let points: Vec<(f64, [f64; 3])> = self.points().collect();
        let u = if u.is_nan() { 0.0 } else { u.clamp(0.0, 1.0) };
        let last = points.len() - 1;
        if points.len() == 1 || u <= points[0].0 {
            return points[0].1;
        }
        if u >= points[last].0 {
            return points[last].1;
        }
        if self.space == ColourSpace::Step {
            // VTK's step: the colour of the first point at or above u.
            return points[points.partition_point(|p| p.0 < u)].1;
        }
        // The first point above u; u lies in [x_{k-1}, x_k), x_k > x_{k-1}.
        let k = points.partition_point(|p| p.0 <= u);
        let ((xa, a), (xb, b)) = (points[k - 1], points[k]);
        interpolate(self.space, a, b, (u - xa) / (xb - xa))
    }

    /// The linear colour at u (the display colour decoded).
    pub fn linear(&self, u: f64) -> Rgb {
        if let Some(c) = self.linear_constant {
            return c;
        }
        Rgb(self.display(u).map(srgb_to_linear))
    }
}

/// Display colour between a (s = 0) and b (s = 1) in `space`.
fn interpolate(space: ColourSpace, a: [f64; 3], b: [f64; 3], s: f64) -> [f64; 3] {
    let lerp3 =
        |p: [f64; 3], q: [f64; 3], s: f64| std::array::from_fn(|i| p[i] + s * (q[i] - p[i]));
    match space {
        ColourSpace::Rgb => lerp3(a, b, s),
        // Between two points, the upper one's (a point itself keeps its own: see `display`).
        ColourSpace::Step => b,
        ColourSpace::Hsv => hsv_to_rgb(lerp3(rgb_to_hsv(a), rgb_to_hsv(b), s)),
        ColourSpace::Lab => lab_to_rgb(lerp3(rgb_to_lab(a), rgb_to_lab(b), s)),
        ColourSpace::Diverging => diverging(a, b, s),
    }
}

/// Moreland's diverging interpolation (see the module doc), as VTK implements it.
fn diverging(a: [f64; 3], b: [f64; 3], mut s: f64) -> [f64; 3] {
    use std::f64::consts::PI;
    let (mut m1, mut m2) = (rgb_to_msh(a), rgb_to_msh(b));
    if m1[1] > 0.05 && m2[1] > 0.05 && angle_between(m1[2], m2[2]) > 0.33 * PI {
        let middle = m1[0].max(m2[0]).max(88.0);
        if s < 0.5 {
            m2 = [middle, 0.0, 0.0];
            s *= 2.0;
        } else {
            m1 = [middle, 0.0, 0.0];
            s = 2.0 * s - 1.0;
        }
    }
    if m1[1] < 0.05 && m2[1] > 0.05 {
        m1[2] = adjust_hue(m2, m1[0]);
    } else if m2[1] < 0.05 && m1[1] > 0.05 {
        m2[2] = adjust_hue(m1, m2[0]);
    }
    let msh: [f64; 3] = std::array::from_fn(|i| (1.0 - s) * m1[i] + s * m2[i]);
    msh_to_rgb(msh)
}

/// The hue difference in [0, pi].
fn angle_between(h1: f64, h2: f64) -> f64 {
    use std::f64::consts::PI;
    let mut d = (h1 - h2).abs();
    if d > PI {
        d = 2.0 * PI - d;
    }
    d
}

/// The hue an unsaturated colour of magnitude `unsaturated_m` takes next to saturated `msh`.
fn adjust_hue(msh: [f64; 3], unsaturated_m: f64) -> f64 {
    use std::f64::consts::PI;
    if msh[0] >= unsaturated_m - 0.1 {
        return msh[2];
    }
    let spin =
        msh[1] * (unsaturated_m * unsaturated_m - msh[0] * msh[0]).sqrt() / (msh[0] * msh[1].sin());
    if msh[2] > -0.3 * PI {
        msh[2] + spin
    } else {
        msh[2] - spin
    }
}

fn rgb_to_msh(rgb: [f64; 3]) -> [f64; 3] {
    let [l, a, b] = rgb_to_lab(rgb);
    let m = (l * l + a * a + b * b).sqrt();
    let s = if m > 0.0 {
        (l / m).clamp(-1.0, 1.0).acos()
    } else {
        0.0
    };
    let h = if s > 0.0 { b.atan2(a) } else { 0.0 };
    [m, s, h]
}

fn msh_to_rgb([m, s, h]: [f64; 3]) -> [f64; 3] {
    lab_to_rgb([m * s.cos(), m * s.sin() * h.cos(), m * s.sin() * h.sin()])
}

/// VTK's reference white (D65).
const WHITE_XYZ: [f64; 3] = [0.9505, 1.0, 1.089];

/// Display sRGB to CIE L*a*b* (through linear sRGB and XYZ, VTK's matrices).
fn rgb_to_lab(rgb: [f64; 3]) -> [f64; 3] {
    let [r, g, b] = rgb.map(srgb_to_linear);
    let xyz = [
        0.4124 * r + 0.3576 * g + 0.1805 * b,
        0.2126 * r + 0.7152 * g + 0.0722 * b,
        0.0193 * r + 0.1192 * g + 0.9505 * b,
    ];
    let f = |t: f64| {
        if t > 0.008856 {
            t.cbrt()
        } else {
            7.787 * t + 16.0 / 116.0
        }
    };
    let [fx, fy, fz]: [f64; 3] = std::array::from_fn(|i| f(xyz[i] / WHITE_XYZ[i]));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// CIE L*a*b* to display sRGB; a colour outside the gamut is scaled down by its largest
/// channel and clamped at 0, as VTK does.
fn lab_to_rgb([l, a, b]: [f64; 3]) -> [f64; 3] {
    let fy = (l + 16.0) / 116.0;
    let (fx, fz) = (a / 500.0 + fy, fy - b / 200.0);
    let inverse = |t: f64| {
        let cube = t * t * t;
        if cube > 0.008856 {
            cube
        } else {
            (t - 16.0 / 116.0) / 7.787
        }
    };
    let [x, y, z]: [f64; 3] = std::array::from_fn(|i| inverse([fx, fy, fz][i]) * WHITE_XYZ[i]);
    let linear = [
        3.2406 * x - 1.5372 * y - 0.4986 * z,
        -0.9689 * x + 1.8758 * y + 0.0415 * z,
        0.0557 * x - 0.2040 * y + 1.0570 * z,
    ];
    let encode = |c: f64| {
        if c > 0.003_130_8 {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        } else {
            12.92 * c
        }
    };
    let mut rgb = linear.map(encode);
    let largest = rgb[0].max(rgb[1]).max(rgb[2]);
    if largest > 1.0 {
        rgb = rgb.map(|c| c / largest);
    }
    rgb.map(|c| c.max(0.0))
}

fn rgb_to_hsv([r, g, b]: [f64; 3]) -> [f64; 3] {
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let v = max;
    let s = if max > 0.0 { (max - min) / max } else { 0.0 };
    if s == 0.0 {
        return [0.0, 0.0, v];
    }
    let delta = max - min;
    let mut h = if r == max {
        (g - b) / delta
    } else if g == max {
        2.0 + (b - r) / delta
    } else {
        4.0 + (r - g) / delta
    } / 6.0;
    if h < 0.0 {
        h += 1.0;
    }
    [h, s, v]
}

fn hsv_to_rgb([h, s, v]: [f64; 3]) -> [f64; 3] {
    let h6 = (h * 6.0).rem_euclid(6.0);
    let sector = h6.floor();
    let f = h6 - sector;
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    match sector as u32 {
        0 => [v, t, p],
        1 => [q, v, p],
        2 => [p, v, t],
        3 => [p, q, v],
        4 => [t, p, v],
        _ => [v, p, q],
    }
}

/// Entries of a [`ColourTable`]: the map sampled at u = k / (N - 1).
pub const TABLE_ENTRIES: usize = 1024;

/// A colour map sampled in linear colour for the transport: `at(u)` interpolates linearly
/// between the N = 1024 samples, so a constant map gives its colour exactly and a map's
/// colour is within the table's resolution of [`ColourMap::linear`] elsewhere.
#[derive(Debug, Clone, PartialEq)]
pub struct ColourTable {
    entries: Box<[Rgb]>,
}

impl ColourTable {
    pub fn of(map: &ColourMap) -> ColourTable {
        let entries = (0..TABLE_ENTRIES)
            .map(|k| map.linear(k as f64 / (TABLE_ENTRIES - 1) as f64))
            .collect();
        ColourTable { entries }
    }

    /// The linear colour at u (clamped to [0, 1]; NaN reads as 0).
    #[inline]
    pub fn at(&self, u: f64) -> Rgb {
        let u = if u.is_nan() { 0.0 } else { u.clamp(0.0, 1.0) };
        let x = u * (TABLE_ENTRIES - 1) as f64;
        let k = (x as usize).min(TABLE_ENTRIES - 2);
        let f = x - k as f64;
        let (a, b) = (self.entries[k], self.entries[k + 1]);
        a + (b - a) * f
    }

    /// The samples, for fingerprints.
    pub fn entries(&self) -> &[Rgb] {
        &self.entries
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_point(space: ColourSpace, a: [f64; 3], b: [f64; 3]) -> ColourMap {
        ColourMap::new("test", space, vec![(0.0, a), (1.0, b)]).unwrap()
    }

    #[test]
    fn a_map_is_exact_at_its_control_points_and_clamps_outside() {
        let points = vec![
            (-2.0, [0.0, 0.0, 1.0]),
            (0.0, [0.5, 0.5, 0.5]),
            (6.0, [1.0, 0.0, 0.0]),
        ];
        for space in [
            ColourSpace::Rgb,
            ColourSpace::Lab,
            ColourSpace::Hsv,
            ColourSpace::Step,
        ] {
            let map = ColourMap::new("m", space, points.clone()).unwrap();
            assert_eq!(map.display(0.0), [0.0, 0.0, 1.0]);
            let at_middle = map.display(0.25);
            for (got, want) in at_middle.iter().zip([0.5, 0.5, 0.5]) {
                assert!((got - want).abs() < 1e-3, "{space:?}: {at_middle:?}");
            }
            assert_eq!(map.display(1.0), [1.0, 0.0, 0.0]);
            assert_eq!(map.display(-3.0), [0.0, 0.0, 1.0]);
            assert_eq!(map.display(7.0), [1.0, 0.0, 0.0]);
        }
        let rgb = two_point(ColourSpace::Rgb, [0.0, 0.2, 1.0], [1.0, 0.4, 0.0]);
        assert_eq!(rgb.display(0.25), [0.25, 0.25, 0.75]);
        // Step, as VTK steps: red to blue at 0.5 is blue above 0 (the point at or above).
        let step = ColourMap::new(
            "step",
            ColourSpace::Step,
            vec![
                (0.0, [1.0, 0.0, 0.0]),
                (0.5, [0.0, 1.0, 0.0]),
                (1.0, [0.0, 0.0, 1.0]),
            ],
        )
        .unwrap();
        assert_eq!(step.display(0.0), [1.0, 0.0, 0.0]);
        assert_eq!(step.display(0.2), [0.0, 1.0, 0.0]);
        assert_eq!(step.display(0.5), [0.0, 1.0, 0.0]);
        assert_eq!(step.display(0.7), [0.0, 0.0, 1.0]);
    }

    #[test]
    fn lab_and_hsv_round_trip() {
        for rgb in [
            [0.1, 0.7, 0.3],
            [1.0, 1.0, 1.0],
            [0.0, 0.0, 0.0],
            [0.9, 0.05, 0.6],
        ] {
            let back = lab_to_rgb(rgb_to_lab(rgb));
            let hsv = hsv_to_rgb(rgb_to_hsv(rgb));
            for i in 0..3 {
                assert!((back[i] - rgb[i]).abs() < 2e-4, "lab {rgb:?} -> {back:?}");
                assert!((hsv[i] - rgb[i]).abs() < 1e-12, "hsv {rgb:?} -> {hsv:?}");
            }
        }
    }

    /// Cool to Warm's ends in Diverging space meet at a white of M = 88 (its L* about 88).
    #[test]
    fn diverging_ends_meet_at_white() {
        let map = two_point(
            ColourSpace::Diverging,
            [0.23137254902, 0.298039215686, 0.752941176471],
            [0.705882352941, 0.0156862745098, 0.149019607843],
        );
        let middle = map.display(0.5);
        let lab = rgb_to_lab(middle);
        assert!(
            (lab[0] - 88.0).abs() < 0.1 && lab[1].abs() < 0.1 && lab[2].abs() < 0.1,
            "{lab:?}"
        );
    }

    #[test]
    fn the_table_follows_the_map() {
        let map = two_point(ColourSpace::Lab, [0.1, 0.2, 0.9], [0.9, 0.8, 0.1]);
        let table = ColourTable::of(&map);
        for i in 0..=200 {
            let u = f64::from(i) / 200.0;
            let (a, b) = (table.at(u), map.linear(u));
            assert!((a - b).map(f64::abs).max() < 1e-5, "{u}: {a:?} {b:?}");
        }
        assert_eq!(table.at(f64::NAN), table.at(0.0));
        let white = ColourTable::of(&ColourMap::constant(Rgb::WHITE).unwrap());
        for i in 0..=100 {
            assert_eq!(white.at(f64::from(i) / 100.0), Rgb::WHITE);
        }
    }

    #[test]
    fn bad_maps_are_refused() {
        let map = |points| ColourMap::new("m", ColourSpace::Rgb, points);
        assert!(map(vec![]).is_err());
        assert!(map(vec![(1.0, [0.0; 3]), (0.0, [1.0; 3])]).is_err());
        assert!(map(vec![(0.0, [1.5, 0.0, 0.0])]).is_err());
        assert!(map(vec![(f64::NAN, [0.0; 3])]).is_err());
        assert!(ColourMap::constant(Rgb([2.0, 0.0, 0.0])).is_err());
    }
}

//! The first look of a field never seen before: what the front-ends (the command line, and
//! every program that shows a user a field) fill in before [`super::Scene::resolve`] where
//! the user leaves them open, so that the image shows where the field is high and where it
//! is low. The library's own defaults stay the plain ones (the window over the whole range,
//! linear, white haze), which the closed-form tests rely on.
//!
//! - The window: from the 2nd to the 98th percentile of the values, so that a few extreme
//!   nodes (a stress singularity, a charge) neither make the rest transparent nor fog it.
//! - Logarithmic where the window is positive and spans two decades or more (1/r fields,
//!   stresses, concentrations); linear otherwise (pressures, temperatures).
//! - The colour map: ParaView's default, Cool to Warm, over the window.
//! - The display: the ACES tone curve, the exposure keyed on the haze (with a ceiling for
//!   a lit floor), and ParaView's default background colour as the backdrop where rays
//!   leave the scene (none behind a sky or a background radiance).

use super::{FieldSource, SceneSpec};
use crate::image::display::{ExposureKey, ToneCurve};

/// The colour map of the first look.
pub const FIRST_LOOK_COLOUR_MAP: &str = "Cool to Warm";

/// The first look's backdrop: ParaView's default background colour (0.32, 0.34, 0.43).
pub const FIRST_LOOK_BACKDROP: &str = "#52576E";

/// The window's percentiles.
pub const WINDOW_PERCENTILES: [f64; 2] = [0.02, 0.98];

/// The span hi / lo from which a positive window is logarithmic.
pub const LOG_SPAN: f64 = 100.0;

/// The most values the percentiles look at (evenly strided beyond that).
const MAX_SAMPLES: usize = 1 << 20;

/// The first look's window of a field: its values' 2nd to 98th percentile (the whole range
/// where those are equal); None without a finite value.
pub fn first_look_window(field: &dyn FieldSource) -> Option<[f64; 2]> {
    let values = field.values();
    let stride = values.len().div_ceil(MAX_SAMPLES).max(1);
    let mut finite: Vec<f64> = values
        .iter()
        .step_by(stride)
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    finite.sort_by(f64::total_cmp);
    let (&first, &last) = (finite.first()?, finite.last()?);
    let at = |p: f64| finite[((finite.len() - 1) as f64 * p).round() as usize];
    let [lo, hi] = WINDOW_PERCENTILES.map(at);
    Some(if lo < hi { [lo, hi] } else { [first, last] })
}

/// Whether the first look maps the window [lo, hi] logarithmically.
pub fn first_look_is_log([lo, hi]: [f64; 2]) -> bool {
    lo > 0.0 && hi / lo >= LOG_SPAN
}

impl SceneSpec {
    /// Fills the window, its scale, the colour map and the display where the spec leaves
    /// them open (the scale only with the window: a window the user gives keeps the linear
    /// default).
    pub fn fill_first_look(&mut self, field: &dyn FieldSource) {
        if self.range.is_none()
            && let Some(window) = first_look_window(field)
        {
            self.range = Some(window);
            self.log.get_or_insert(first_look_is_log(window));
        }
        if self.colormap_points.is_none() {
            self.colormap
                .get_or_insert_with(|| FIRST_LOOK_COLOUR_MAP.into());
        }
        self.tonemap.get_or_insert(ToneCurve::Aces);
        self.exposure_key.get_or_insert(ExposureKey::Haze);
        let sky = self
            .lights
            .iter()
            .flatten()
            .any(|l| matches!(l, crate::light::Light::Sky { .. }));
        let backdrop = if self.background.is_some() || sky {
            "none"
        } else {
            FIRST_LOOK_BACKDROP
        };
        self.backdrop.get_or_insert_with(|| backdrop.into());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour::map::ColourTable;
    use crate::field::{Outside, Scale, Tint};
    use crate::geometry::Bounds;

    struct Values(Vec<f64>);

    impl FieldSource for Values {
        fn bounds(&self) -> Bounds {
            Bounds::from_points([])
        }
        fn values(&self) -> &[f64] {
            &self.0
        }
        fn range(&self) -> (f64, f64) {
            (0.0, 1.0)
        }
        fn cell_count(&self) -> usize {
            self.0.len()
        }
        fn memory_bytes(&self) -> usize {
            0
        }
    }

    /// A colour map by its control points is the map a preset of the same points makes, and
    /// the first look keeps it (it fills a colour map only where none is given).
    #[test]
    fn a_colour_map_by_control_points_is_the_presets_and_the_first_look_keeps_it() {
        let field = Values(vec![0.0, 1.0]);
        let points = vec![[0.0, 1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 1.0]];
        let mut spec = SceneSpec {
            range: Some([0.0, 1.0]),
            colormap_points: Some(points),
            ..SceneSpec::default()
        };
        spec.fill_first_look(&field);
        assert_eq!(spec.colormap, None);
        let by_points = spec.fill_transfer(&field).unwrap();
        let preset = br#"[{"Name": "red-blue", "ColorSpace": "RGB", "RGBPoints": [0, 1, 0, 0, 1, 0, 0, 1]}]"#;
        let map = crate::io::preset::parse(preset, std::path::Path::new("preset")).unwrap();
        let by_preset = crate::field::Transfer::new(0.0, 1.0, Scale::Linear, Outside::Clamp)
            .unwrap()
            .with_tint(Tint::Map(std::sync::Arc::new(ColourTable::of(&map[0]))));
        for v in [0.0, 0.2, 0.5, 0.9, 1.0] {
            assert_eq!(by_points.colour(v), by_preset.colour(v), "at {v}");
        }
        assert_eq!(by_points.colour(0.0).0, [1.0, 0.0, 0.0]);
        assert!(spec.colour_note().contains("custom (2 control points)"));
        spec.colormap_points = Some(vec![[0.0, 2.0, 0.0, 0.0]]);
        assert!(
            spec.fill_transfer(&field).is_err(),
            "a channel above 1 is refused"
        );
    }

    #[test]
    fn the_window_leaves_out_the_extremes_and_goes_logarithmic_over_decades() {
        // 1/r^3 from r = 1 to 100: six decades, a few huge values near r = 1.
        let decaying = Values(
            (1..=1000)
                .map(|i| 1.0 / (0.1 * f64::from(i)).powi(3))
                .collect(),
        );
        let mut spec = SceneSpec::default();
        spec.fill_first_look(&decaying);
        let [lo, hi] = spec.range.unwrap();
        assert!(
            hi < 1.0 / 0.1f64.powi(3) / 50.0 && lo > 1e-6,
            "[{lo}, {hi}]"
        );
        assert_eq!(spec.log, Some(true));
        assert_eq!(spec.colormap.as_deref(), Some(FIRST_LOOK_COLOUR_MAP));
        // A pressure: 101325 Pa plus a little.
        let pressure = Values((0..1000).map(|i| 101_325.0 + f64::from(i)).collect());
        let mut spec = SceneSpec::default();
        spec.fill_first_look(&pressure);
        assert_eq!(spec.log, Some(false));
        let [lo, hi] = spec.range.unwrap();
        assert!(
            (lo - 101_345.0).abs() < 1.5 && (hi - 102_304.0).abs() < 1.5,
            "[{lo}, {hi}]"
        );
        // What the user sets stays; a constant field keeps its one value.
        let mut given = SceneSpec {
            range: Some([1.0, 1e6]),
            colormap: Some("none".into()),
            ..SceneSpec::default()
        };
        given.fill_first_look(&decaying);
        assert_eq!((given.range, given.log), (Some([1.0, 1e6]), None));
        assert_eq!(given.colormap.as_deref(), Some("none"));
        let mut constant = SceneSpec::default();
        constant.fill_first_look(&Values(vec![2.0; 10]));
        assert_eq!(constant.range, Some([2.0, 2.0]));
    }
}

//! ParaView colour-map presets: the JSON that ParaView's preset export writes (a list of
//! objects, or one object, each with "Name", "ColorSpace", "RGBPoints" = [x, r, g, b, ...] in
//! display sRGB, and optionally "NanColor" and "Points", the opacity, which haze does not use:
//! its density is the transfer's), and the maps built into meshhaze, which are ParaView's own
//! presets in that format (src/colour/presets.json, extracted by tools/extract_presets.py).

use std::path::Path;

use serde::Deserialize;

use crate::colour::map::{ColourMap, ColourSpace};
use crate::error::{Error, Place, Result};

/// The built-in maps: ParaView's presets of these names.
const BUILT_IN: &str = include_str!("../colour/presets.json");

/// A preset file larger than this is refused before it is read (ParaView's whole preset
/// library is about 1 MB).
const MAX_PRESET_BYTES: u64 = 64 << 20;

#[derive(Deserialize)]
#[serde(untagged)]
enum PresetFile {
    Many(Vec<Preset>),
    One(Preset),
}

#[derive(Deserialize)]
struct Preset {
    #[serde(rename = "Name")]
    name: Option<String>,
    #[serde(rename = "ColorSpace")]
    color_space: Option<String>,
    #[serde(rename = "RGBPoints")]
    rgb_points: Option<Vec<f64>>,
    #[serde(rename = "NanColor")]
    nan_color: Option<Vec<f64>>,
}

/// The short names the command line also takes for built-in maps (any case; the full
/// ParaView names work too, and the names ParaView gave the matplotlib maps before 6.1).
const ALIASES: &[(&str, &str)] = &[
    ("cool-to-warm", "Cool to Warm"),
    ("coolwarm", "Cool to Warm"),
    ("viridis", "Viridis"),
    ("viridis (matplotlib)", "Viridis"),
    ("inferno", "Inferno"),
    ("inferno (matplotlib)", "Inferno"),
    ("plasma", "Plasma"),
    ("plasma (matplotlib)", "Plasma"),
    ("black-body", "Black-Body Radiation"),
    ("blackbody", "Black-Body Radiation"),
    ("jet", "Jet"),
    ("rainbow", "Rainbow Uniform"),
    ("rainbow-uniform", "Rainbow Uniform"),
    ("grayscale", "Grayscale"),
    ("greyscale", "Grayscale"),
    ("gray", "Grayscale"),
    ("grey", "Grayscale"),
];

/// The names of the built-in maps, as ParaView names them.
pub fn built_in_names() -> Vec<String> {
    built_in_maps().into_iter().map(|m| m.name).collect()
}

fn built_in_maps() -> Vec<ColourMap> {
    parse(BUILT_IN.as_bytes(), Path::new("built-in colour maps")).expect("the built-in maps parse")
}

/// The built-in map `name` names: a ParaView name or an alias, in any case.
pub fn built_in(name: &str) -> Option<ColourMap> {
    let wanted = ALIASES
        .iter()
        .find(|(alias, _)| alias.eq_ignore_ascii_case(name))
        .map_or(name, |(_, full)| full);
    built_in_maps()
        .into_iter()
        .find(|m| m.name.eq_ignore_ascii_case(wanted))
}

/// Every map of a preset file, in the file's order.
pub fn read(path: &Path) -> Result<Vec<ColourMap>> {
    let bytes = super::read_bounded(path, MAX_PRESET_BYTES, "a colour-map preset file")?;
    parse(&bytes, path)
}

/// The maps of preset JSON `bytes` (`path` names them in errors).
pub fn parse(bytes: &[u8], path: &Path) -> Result<Vec<ColourMap>> {
    let file: PresetFile = serde_json::from_slice(bytes).map_err(|e| {
        Error::parse(
            path,
            Place::Line(e.line()),
            format!("not a ParaView colour-map preset: {e}"),
        )
    })?;
    let presets = match file {
        PresetFile::Many(list) => list,
        PresetFile::One(one) => vec![one],
    };
    if presets.is_empty() {
        return Err(Error::parse(path, Place::File, "holds no preset"));
    }
    presets
        .into_iter()
        .enumerate()
        .map(|(i, p)| map_of(p, i, path))
        .collect()
}

fn map_of(preset: Preset, index: usize, path: &Path) -> Result<ColourMap> {
    let name = preset.name.unwrap_or_else(|| format!("preset {index}"));
    let bad = |why: String| {
        Error::parse(
            path,
            Place::File,
            format!("preset {index} ('{name}'): {why}"),
        )
    };
    let space_name = preset.color_space.as_deref().unwrap_or("RGB");
    let space = ColourSpace::from_preset_name(space_name).ok_or_else(|| {
        bad(format!(
            "ColorSpace '{space_name}': meshhaze interpolates in RGB, HSV, Lab, Diverging and Step"
        ))
    })?;
    let values = preset
        .rgb_points
        .ok_or_else(|| bad("has no RGBPoints (an indexed or opacity-only preset)".into()))?;
    if values.is_empty() || values.len() % 4 != 0 {
        return Err(bad(format!(
            "RGBPoints holds {} numbers; it lists x, r, g, b for each point",
            values.len()
        )));
    }
    let points = values
        .chunks_exact(4)
        .map(|p| (p[0], [p[1], p[2], p[3]]))
        .collect();
    // NaN values hold no haze in meshhaze (they are refused or their cells left out), so a
    // NanColor is only checked.
    if let Some(nan) = preset.nan_color.as_deref()
        && nan.len() < 3
    {
        return Err(bad(format!("NanColor {nan:?} is not r, g, b")));
    }
    ColourMap::new(&name, space, points).map_err(|e| bad(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_built_in_map_parses_and_its_aliases_find_it() {
        let names = built_in_names();
        assert!(names.len() >= 8, "{names:?}");
        for (alias, full) in ALIASES {
            assert_eq!(built_in(alias).unwrap().name, *full, "{alias}");
        }
        assert!(built_in("no such map").is_none());
        let grey = built_in("grayscale").unwrap();
        assert_eq!(grey.display(0.0), [0.0; 3]);
        assert_eq!(grey.display(1.0), [1.0; 3]);
    }

    #[test]
    fn bad_presets_say_what_is_wrong() {
        let path = Path::new("p.json");
        for (text, says) in [
            ("{", "line 1"),
            ("[]", "holds no preset"),
            (r#"[{"Name": "a"}]"#, "has no RGBPoints"),
            (
                r#"[{"Name": "a", "RGBPoints": [0, 1, 1]}]"#,
                "holds 3 numbers",
            ),
            (
                r#"[{"Name": "a", "ColorSpace": "XYZ", "RGBPoints": [0, 1, 1, 1]}]"#,
                "ColorSpace 'XYZ'",
            ),
            (
                r#"[{"Name": "a", "RGBPoints": [1, 1, 1, 1, 0, 0, 0, 0]}]"#,
                "comes before",
            ),
            (
                r#"[{"Name": "a", "RGBPoints": [0, 2, 1, 1]}]"#,
                "outside [0, 1]",
            ),
        ] {
            let error = parse(text.as_bytes(), path).unwrap_err().to_string();
            assert!(
                error.contains(says) && error.contains("p.json"),
                "{text}: {error}"
            );
        }
        let one = parse(br#"{"Name": "c", "RGBPoints": [0, 0.2, 0.6, 0.4]}"#, path).unwrap();
        assert_eq!(one[0].display(0.7), [0.2, 0.6, 0.4]);
    }
}

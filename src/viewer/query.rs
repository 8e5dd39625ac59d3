//! The viewer's request parameters: a query string (`camera_position=1,2,3&size=640x480&...`)
//! read over the served view, every value checked, and a scene file's entries for a relight
//! checked against what a relight may change. A request is refused with one message that
//! names the parameter, the value and the rule.

use crate::colour::Rgb;
use crate::image::display::ToneCurve;
use crate::renderer::{VIEW_ENTRIES, View};
use crate::scene::SceneSpec;

/// The longest side of an image the viewer renders.
pub const MAX_SIDE: usize = 8192;
/// The most samples per pixel the viewer renders.
pub const MAX_SPP: u32 = 4096;
/// The most camera samples (width x height x spp) of one image: 8192 x 8192 at 32 spp.
pub const MAX_SAMPLES: u64 = 1 << 31;
/// The largest exposure, up or down (EV).
pub const MAX_EV: f64 = 64.0;
/// A relight's photons at most.
pub const MAX_RELIGHT_RAYS: u64 = 1_000_000_000;
/// A relight's optical voxels at most, and voxels times direction bins at most.
pub const MAX_RELIGHT_CELLS: usize = 1 << 21;
pub const MAX_RELIGHT_VALUES: usize = 1 << 27;

/// What a `/render` request returns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// The display's values (exposure, tone curve, legend), 8-bit sRGB.
    Png,
    /// Linear radiance, float32 RGB.
    Exr,
}

/// The parameters a view request may set, in the order the page and the docs list them.
pub const VIEW_PARAMETERS: [&str; 13] = [
    "camera_position",
    "focal_point",
    "view_up",
    "view_angle",
    "parallel_scale",
    "size",
    "spp",
    "adaptive",
    "kappa_render",
    "exposure",
    "tonemap",
    "legend",
    "format",
];

/// A view request: the served view with what the query sets, and the format asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewQuery {
    pub view: View,
    pub format: Format,
}

/// Reads `query` (the part of a URL after `?`, percent-encoded) over `base`: every
/// parameter at most once, each one known and its value valid, and the whole view valid
/// ([`View::validate`]).
pub fn parse_view(query: &str, base: &View) -> Result<ViewQuery, String> {
    let mut view = base.clone();
    let mut format = Format::Png;
    let mut seen: Vec<String> = Vec::new();
    for (key, value) in form_urlencoded::parse(query.as_bytes()) {
        if seen.iter().any(|k| *k == key) {
            return Err(format!("{key}: given twice"));
        }
        seen.push(key.to_string());
        let value = value.trim();
        let camera = &mut view.camera;
        match &*key {
            "camera_position" => camera.position = vector(&key, value)?,
            "focal_point" => camera.focal_point = vector(&key, value)?,
            "view_up" => camera.view_up = vector(&key, value)?,
            "view_angle" => {
                camera.view_angle = number(&key, value)?;
                if !(camera.view_angle > 0.0 && camera.view_angle < 180.0) {
                    return Err(format!(
                        "view_angle = {value}: degrees in (0, 180) are a perspective view"
                    ));
                }
            }
            "parallel_scale" => camera.parallel_scale = parallel_scale(value)?,
            "size" => (camera.width, camera.height) = size(value)?,
            "spp" => view.spp = spp(value)?,
            "adaptive" => {
                view.adaptive = match value {
                    "none" => None,
                    _ => match number(&key, value)? {
                        tol if (0.0..=1.0).contains(&tol) => Some(tol),
                        _ => {
                            return Err(format!(
                                "adaptive = {value}: a tolerance from 0 to 1, or none"
                            ));
                        }
                    },
                }
            }
            "kappa_render" => view.kappa_render = coefficients(&key, value)?,
            "exposure" => {
                view.display.exposure = match value {
                    "auto" => None,
                    _ => match number(&key, value)? {
                        ev if ev.abs() <= MAX_EV => Some(ev),
                        _ => {
                            return Err(format!(
                                "exposure = {value}: EV from -{MAX_EV} to {MAX_EV}, or auto"
                            ));
                        }
                    },
                }
            }
            "tonemap" => {
                view.display.curve = match value {
                    "clip" => ToneCurve::Clip,
                    "reinhard" => ToneCurve::Reinhard,
                    "aces" => ToneCurve::Aces,
                    _ => {
                        return Err(format!("tonemap = {value}: one of {}", ToneCurve::NAMES));
                    }
                }
            }
            "legend" => view.legend = flag(&key, value)?,
            "format" => {
                format = match value {
                    "png" => Format::Png,
                    "exr" => Format::Exr,
                    _ => return Err(format!("format = {value}: png or exr")),
                }
            }
            _ => {
                return Err(format!(
                    "{key}: not a parameter (known: {})",
                    VIEW_PARAMETERS.join(", ")
                ));
            }
        }
    }
    view.validate().map_err(|e| e.to_string())?;
    // The whole view, whatever set it (the query or the served scene), within the limits.
    let (w, h) = (view.camera.width, view.camera.height);
    if w.max(h) > MAX_SIDE || view.spp > MAX_SPP {
        return Err(format!(
            "{w}x{h} at {} spp: at most {MAX_SIDE} pixels a side and {MAX_SPP} spp (give size and spp)",
            view.spp
        ));
    }
    let samples = (w * h) as u64 * u64::from(view.spp);
    if samples > MAX_SAMPLES {
        return Err(format!(
            "{w}x{h} at {} spp is {samples} samples: at most {MAX_SAMPLES} in one image",
            view.spp
        ));
    }
    Ok(ViewQuery { view, format })
}

/// A finite number.
fn number(key: &str, value: &str) -> Result<f64, String> {
    match value.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(format!("{key} = {value}: a finite number")),
    }
}

/// Three finite numbers, `X,Y,Z`.
fn vector(key: &str, value: &str) -> Result<[f64; 3], String> {
    let wrong = || format!("{key} = {value}: three finite numbers X,Y,Z");
    let parts: Vec<&str> = value.split(',').map(str::trim).collect();
    let [x, y, z] = parts[..] else {
        return Err(wrong());
    };
    let [x, y, z] = [x, y, z].map(|s| number(key, s));
    Ok([
        x.map_err(|_| wrong())?,
        y.map_err(|_| wrong())?,
        z.map_err(|_| wrong())?,
    ])
}

/// The half-height of a parallel view (m, finite and > 0), or `none` for perspective.
fn parallel_scale(value: &str) -> Result<Option<f64>, String> {
    if value == "none" {
        return Ok(None);
    }
    match value.parse::<f64>() {
        Ok(s) if s > 0.0 && s.is_finite() => Ok(Some(s)),
        _ => Err(format!(
            "parallel_scale = {value}: a finite half-height > 0 (m), or none for perspective"
        )),
    }
}

/// `WxH`, each side from 1 to [`MAX_SIDE`].
fn size(value: &str) -> Result<(usize, usize), String> {
    let side = |s: &str| {
        s.trim()
            .parse::<usize>()
            .ok()
            .filter(|n| (1..=MAX_SIDE).contains(n))
    };
    match value.split_once(['x', 'X']) {
        Some((w, h)) => match (side(w), side(h)) {
            (Some(w), Some(h)) => Ok((w, h)),
            _ => Err(format!(
                "size = {value}: WxH with each side from 1 to {MAX_SIDE} pixels"
            )),
        },
        None => Err(format!("size = {value}: WxH, e.g. 640x480")),
    }
}

/// Samples per pixel, from 1 to [`MAX_SPP`].
fn spp(value: &str) -> Result<u32, String> {
    match value.parse::<u32>() {
        Ok(n) if (1..=MAX_SPP).contains(&n) => Ok(n),
        _ => Err(format!(
            "spp = {value}: from 1 to {MAX_SPP} samples per pixel"
        )),
    }
}

/// An absorption coefficient (1/m): `K` for every channel or `R,G,B`, finite and >= 0.
fn coefficients(key: &str, value: &str) -> Result<Rgb, String> {
    let parts: Vec<&str> = value.split(',').map(str::trim).collect();
    let values: Vec<f64> = match parts[..] {
        [k] => vec![number(key, k)?; 3],
        [r, g, b] => vec![number(key, r)?, number(key, g)?, number(key, b)?],
        _ => return Err(format!("{key} = {value}: K or R,G,B (1/m)")),
    };
    if values.iter().any(|k| *k < 0.0) {
        return Err(format!("{key} = {value}: coefficients are >= 0 (1/m)"));
    }
    Ok(Rgb([values[0], values[1], values[2]]))
}

/// `0`, `1`, `false` or `true`.
fn flag(key: &str, value: &str) -> Result<bool, String> {
    match value {
        "1" | "true" => Ok(true),
        "0" | "false" => Ok(false),
        _ => Err(format!("{key} = {value}: 0 or 1")),
    }
}

/// A relight's body read as scene-file entries, refused where it sets what a relight may
/// not change or asks for more than the limits.
pub fn parse_relight(body: &[u8]) -> Result<SceneSpec, String> {
    let text = std::str::from_utf8(body).map_err(|e| format!("relight: not UTF-8: {e}"))?;
    let over =
        SceneSpec::parse(text, std::path::Path::new("relight")).map_err(|e| e.to_string())?;
    if let Some(entry) = refused_by_relight(&over) {
        return Err(format!(
            "relight: {entry} is not a relight's: a relight changes the colour map, bands, lights and medium (the view comes with each render)"
        ));
    }
    if let Some(rays) = over.rays
        && rays > MAX_RELIGHT_RAYS
    {
        return Err(format!(
            "relight: rays = {rays}: at most {MAX_RELIGHT_RAYS} photons"
        ));
    }
    let cells = over.optical.map_or(1, |d| {
        d.iter()
            .map(|&n| n.max(1))
            .fold(1usize, usize::saturating_mul)
    });
    let bins = over
        .bins
        .map_or(1, |[t, p]| t.max(1).saturating_mul(p.max(1)));
    if cells > MAX_RELIGHT_CELLS || cells.saturating_mul(bins) > MAX_RELIGHT_VALUES {
        return Err(format!(
            "relight: {cells} optical voxels x {bins} direction bins: at most {MAX_RELIGHT_CELLS} voxels and {MAX_RELIGHT_VALUES} voxels x bins"
        ));
    }
    Ok(over)
}

/// The scene file's entries a relight refuses: those that choose the field, the surfaces
/// or the frames, which the viewer loaded once, and the view's, which each render gives.
fn refused_by_relight(spec: &SceneSpec) -> Option<&'static str> {
    const LOADED_ONCE: &[&str] = &[
        "field",
        "surfaces",
        "reflectance",
        "array",
        "cell_data",
        "nan",
        "samples",
        "sample_interpolation",
        "slab_thickness",
        "time",
        "step",
        "series",
        "method",
        "orbit",
        "camera_path",
        "frames",
        "fps",
    ];
    let set = spec.entries_set();
    LOADED_ONCE
        .iter()
        .chain(VIEW_ENTRIES)
        .find(|name| set.iter().any(|s| s == *name))
        .copied()
}

/// A file that a relight's entries may name and the served scene does not: a `colormap`
/// that is neither the served one, a built-in map's name, `none` nor a colour (so possibly
/// a preset file), or a goniometric lamp's photometric file. Decided from the text alone: a
/// request never makes the viewer read, or look for, a file.
pub fn new_file(over: &SceneSpec, served: &SceneSpec) -> Option<String> {
    if let Some(map) = &over.colormap
        && served.colormap.as_ref() != Some(map)
        && map != crate::scene::NO_COLOUR_MAP
        && !Rgb::looks_like_colour(map)
        && crate::io::preset::built_in(map).is_none()
    {
        return Some(format!("colormap = {map:?}"));
    }
    let files = |spec: &SceneSpec| -> Vec<std::path::PathBuf> {
        spec.lights
            .iter()
            .flatten()
            .filter_map(|light| match light {
                crate::light::Light::Goniometric { file, .. } => Some(file.clone()),
                _ => None,
            })
            .collect()
    };
    let known = files(served);
    files(over)
        .into_iter()
        .find(|f| !known.contains(f))
        .map(|f| format!("file = {:?}", f.display().to_string()))
}

/// The spec with every file it names (field, surfaces, a colour-map preset, photometric
/// files) made absolute, so that a scene file renders from wherever it is saved.
pub fn with_absolute_paths(mut spec: SceneSpec) -> SceneSpec {
    let absolute = |p: std::path::PathBuf| std::path::absolute(&p).unwrap_or(p);
    spec.field = spec.field.map(absolute);
    spec.surfaces = spec
        .surfaces
        .map(|paths| paths.into_iter().map(absolute).collect());
    if let Some(map) = &spec.colormap
        && std::path::Path::new(map).is_file()
    {
        spec.colormap = Some(absolute(map.into()).display().to_string());
    }
    for light in spec.lights.iter_mut().flatten() {
        if let crate::light::Light::Goniometric { file, .. } = light {
            *file = absolute(file.clone());
        }
    }
    spec
}

/// The view's own entries written into a scene spec ([`View::write_into`], with the
/// projection and adaptive sampling), so that `--scene` renders that view.
pub fn spec_with_view(mut spec: SceneSpec, view: &View) -> SceneSpec {
    view.write_into(&mut spec);
    // The view's entries replace a camera file, which would override them.
    spec.camera = None;
    spec.parallel_projection = Some(view.camera.parallel_scale.is_some());
    spec.parallel_scale = view.camera.parallel_scale;
    spec.adaptive = view.adaptive;
    spec.legend = Some(view.legend);
    spec
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use crate::image::display::Display;

    fn base() -> View {
        View {
            camera: Camera {
                position: [0.0, -4.0, 0.0],
                focal_point: [0.0, 0.0, 0.0],
                view_up: [0.0, 0.0, 1.0],
                view_angle: 30.0,
                parallel_scale: None,
                width: 64,
                height: 48,
            },
            spp: 2,
            seed: 7,
            background: Rgb([0.0; 3]),
            kappa_render: Rgb([1.0; 3]),
            display: Display::default(),
            legend: false,
            adaptive: None,
        }
    }

    #[test]
    fn an_empty_query_is_the_served_view() {
        let q = parse_view("", &base()).unwrap();
        assert_eq!(q.view, base());
        assert_eq!(q.format, Format::Png);
    }

    #[test]
    fn every_parameter_reaches_the_view() {
        let q = parse_view(
            "camera_position=1%2C2%2C3&focal_point=0,0,0.5&view_up=0,1,0&view_angle=45\
             &parallel_scale=1.5&size=320x200&spp=16&kappa_render=0.5,1,2&exposure=-1.5\
             &tonemap=aces&legend=1&format=exr",
            &base(),
        )
        .unwrap();
        let c = q.view.camera;
        assert_eq!(c.position, [1.0, 2.0, 3.0]);
        assert_eq!(c.focal_point, [0.0, 0.0, 0.5]);
        assert_eq!(c.view_up, [0.0, 1.0, 0.0]);
        assert_eq!(c.view_angle, 45.0);
        assert_eq!(c.parallel_scale, Some(1.5));
        assert_eq!((c.width, c.height), (320, 200));
        assert_eq!(q.view.spp, 16);
        assert_eq!(q.view.kappa_render, Rgb([0.5, 1.0, 2.0]));
        assert_eq!(q.view.display.exposure, Some(-1.5));
        assert_eq!(q.view.display.curve, ToneCurve::Aces);
        assert!(q.view.legend);
        assert_eq!(q.format, Format::Exr);
        assert_eq!(q.view.seed, 7, "the seed is the served one");
    }

    #[test]
    fn bad_values_are_refused_with_the_parameter_named() {
        for (query, names) in [
            ("spp=0", "spp = 0"),
            ("spp=-3", "spp = -3"),
            ("spp=100000", "spp = 100000"),
            ("size=0x10", "size = 0x10"),
            ("size=8193x10", "size = 8193x10"),
            ("size=640", "size = 640"),
            ("view_angle=NaN", "view_angle = NaN"),
            ("view_angle=180", "view_angle = 180"),
            ("camera_position=1,2", "camera_position = 1,2"),
            ("camera_position=inf,0,0", "camera_position = inf,0,0"),
            ("focal_point=0,-4,0", "focal point equals the position"),
            ("view_up=0,1,0", "parallel to the view direction"),
            ("kappa_render=-1", "kappa_render = -1"),
            ("kappa_render=1,2", "kappa_render = 1,2"),
            ("exposure=nan", "exposure = nan"),
            ("parallel_scale=0", "parallel_scale = 0"),
            ("tonemap=filmic", "tonemap = filmic"),
            ("legend=yes", "legend = yes"),
            ("format=jpg", "format = jpg"),
            ("zoom=2", "zoom: not a parameter"),
            ("adaptive=2", "adaptive = 2"),
            ("spp=1&spp=2", "spp: given twice"),
        ] {
            let error = parse_view(query, &base()).unwrap_err();
            assert!(error.contains(names), "{query}: {error}");
        }
    }

    #[test]
    fn a_relight_reads_no_file_the_served_scene_does_not_name() {
        let served = SceneSpec {
            colormap: Some("tests/data/constant_preset.json".into()),
            ..SceneSpec::default()
        };
        let over = |map: &str| SceneSpec {
            colormap: Some(map.into()),
            ..SceneSpec::default()
        };
        assert_eq!(new_file(&over("viridis"), &served), None);
        assert_eq!(new_file(&over("#336699"), &served), None);
        assert_eq!(
            new_file(&over("tests/data/constant_preset.json"), &served),
            None
        );
        assert!(new_file(&over("tests/data/two_point_presets.json"), &served).is_some());
        assert!(new_file(&over("/etc/passwd"), &served).is_some());
    }

    #[test]
    fn a_downloaded_scene_names_its_files_absolutely() {
        let spec = with_absolute_paths(SceneSpec {
            field: Some("meshes/dipole.vtk".into()),
            surfaces: Some(vec!["meshes/floor.obj".into()]),
            colormap: Some("tests/data/constant_preset.json".into()),
            ..SceneSpec::default()
        });
        let here = std::env::current_dir().unwrap();
        assert_eq!(spec.field, Some(here.join("meshes/dipole.vtk")));
        assert_eq!(spec.surfaces, Some(vec![here.join("meshes/floor.obj")]));
        let map = std::path::PathBuf::from(spec.colormap.unwrap());
        assert_eq!(map, here.join("tests/data/constant_preset.json"));
        let named = with_absolute_paths(SceneSpec {
            colormap: Some("viridis".into()),
            ..SceneSpec::default()
        });
        assert_eq!(named.colormap.as_deref(), Some("viridis"));
    }

    #[test]
    fn a_relight_refuses_what_the_viewer_loaded_once() {
        let spec = SceneSpec {
            sigma: Some(2.0),
            ..SceneSpec::default()
        };
        assert_eq!(refused_by_relight(&spec), None);
        let spec = SceneSpec {
            array: Some("p".into()),
            ..spec
        };
        assert_eq!(refused_by_relight(&spec), Some("array"));
    }
}

//! A render's scene: everything a run needs, as a TOML file (`--scene`), from flags (which
//! override the file), and with defaults derived from the field for whatever is left open.
//! [`SceneSpec`] is the partial form (every entry optional); [`Scene::resolve`] fills it
//! in and types it; the filled spec is what `--print-scene` writes, so a run can be repeated.

use std::path::PathBuf;

use glam::DVec3;

use crate::camera::Camera;
use crate::colour::map::{ColourMap, ColourSpace, ColourTable};
use crate::colour::{GreyOrColour, Rgb};
use crate::error::{Error, Result};
use crate::field::{Band, Outside, Scale, Tint, Transfer};
use crate::geometry::Bounds;
use crate::image::display::{Display, ExposureKey, ToneCurve};
use crate::io::{CellData, LoadOptions, NanPolicy, TimeChoice};
use crate::io::{FieldMesh, GridFile};
use crate::light::{Light, SceneSphere};
use crate::optics::bins::DirectionBins;
use crate::optics::clip::{ClipRegion, HalfSpace};
use crate::optics::grid_medium::GridInterpolation;
use crate::optics::medium::{Coefficients, Medium};
use crate::optics::phase::Phase;
use crate::pass::energize::Energize;
use crate::pass::optical_grid::OpticalGrid;
use crate::pass::render::RenderSettings;
use crate::pass::tally::Estimator;
use crate::scatter::{Arrangement, Interpolation, ScatterOptions};

mod framing;
mod look;
mod saved;
mod views;

pub use look::{FIRST_LOOK_COLOUR_MAP, first_look_is_log, first_look_window};
pub use views::{MAX_FRAMES, StepSpec, read_camera_path};

/// The partial scene: a TOML file or the flags of one run.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SceneSpec {
    /// "twopass" (default) or "pathtrace" (the reference).
    pub method: Option<Method>,
    pub field: Option<PathBuf>,
    /// Solid surfaces (OBJ, glTF).
    pub surfaces: Option<Vec<PathBuf>>,
    /// Diffuse reflectance replacing the surfaces' materials: a number or [r, g, b] (linear).
    pub reflectance: Option<GreyOrColour>,
    pub array: Option<String>,
    pub range: Option<[f64; 2]>,
    pub log: Option<bool>,
    /// "clamp" or "cut".
    pub above: Option<Outside>,
    /// The medium's scattering colour by value: a built-in map's name, a ParaView preset
    /// file, or one colour ("#RRGGBB" or "R:G:B").
    pub colormap: Option<String>,
    /// A colour map given by its control points instead, as ParaView's RGBPoints: rows
    /// [x, r, g, b] in increasing x, display sRGB in [0, 1], interpolated in RGB (a
    /// matplotlib colour map sampled by the Python package); `colormap` then names it.
    pub colormap_points: Option<Vec<[f64; 4]>>,
    /// The density's factor by the value's coordinate in the window (PyVista's opacity
    /// transfer): values in [0, 1] at evenly spaced coordinates, linear between them.
    pub opacity: Option<Vec<f64>>,
    /// Only values inside these intervals are haze, each scattering its colour if it has one.
    pub bands: Option<Vec<BandSpec>>,
    /// Haze kept on the side of each plane its normal points to: [px, py, pz, nx, ny, nz].
    pub clip_planes: Option<Vec<[f64; 6]>>,
    /// Haze kept inside the box [x0, y0, z0, x1, y1, z1].
    pub clip_box: Option<[f64; 6]>,
    pub sigma: Option<f64>,
    /// A number, or [r, g, b] for absorption that differs by channel.
    pub kappa: Option<GreyOrColour>,
    pub kappa_render: Option<GreyOrColour>,
    /// isotropic | haze | rayleigh | hg:G | schlick:K | schlick2:R,K,K2
    pub phase: Option<PhaseSpec>,
    pub lights: Option<Vec<Light>>,
    pub optical: Option<[usize; 3]>,
    pub bins: Option<[usize; 2]>,
    pub rays: Option<u64>,
    /// How pass 1 scores scattered power: "track-length" (default) or "collision".
    pub estimator: Option<Estimator>,
    pub camera_position: Option<[f64; 3]>,
    pub focal_point: Option<[f64; 3]>,
    pub view_up: Option<[f64; 3]>,
    pub view_angle: Option<f64>,
    /// A ParaView camera file (.pvcc) whose camera the camera entries of the flags override.
    pub camera: Option<PathBuf>,
    /// Parallel projection (ParaView's CameraParallelProjection) instead of perspective.
    pub parallel_projection: Option<bool>,
    /// Half the height of a parallel view (m).
    pub parallel_scale: Option<f64>,
    /// Frames of an orbit about the focal point around view up.
    pub orbit: Option<usize>,
    /// A camera path file (TOML, [[key]] cameras) sampled in `frames` frames.
    pub camera_path: Option<PathBuf>,
    pub frames: Option<usize>,
    /// Frames per second of an animated PNG (default 24).
    pub fps: Option<f64>,
    pub size: Option<[usize; 2]>,
    pub spp: Option<u32>,
    /// Adaptive sampling's tolerance: a pixel whose neighbours' centre samples differ from
    /// its own by at most this share keeps one sample; at one sample per pixel, centres are
    /// interpolated where their lattice agrees within it (two-pass method only).
    pub adaptive: Option<f64>,
    /// A number or [r, g, b] (linear).
    pub background: Option<GreyOrColour>,
    /// The display colour seen through the haze where rays leave the scene: "#RRGGBB",
    /// "R:G:B" (linear) or "none" (the background radiance alone).
    pub backdrop: Option<String>,
    pub exposure: Option<f64>,
    /// "clip", "reinhard" or "aces" (the tone curve of PNG images).
    pub tonemap: Option<ToneCurve>,
    /// What an automatic exposure keys on: "haze" or "image".
    pub exposure_key: Option<ExposureKey>,
    /// Draw the legend (colour bar, ticks, the array's name, bands) into a PNG.
    pub legend: Option<bool>,
    pub seed: Option<u64>,
    /// For a voxel-grid field: "nearest" or "trilinear" (default).
    pub grid_interpolation: Option<GridInterpolation>,
    /// For scattered samples: how they become cells.
    pub samples: Option<Arrangement>,
    /// For scattered samples on layers: how a layer's value is carried onto the common
    /// triangulation.
    pub sample_interpolation: Option<Interpolation>,
    /// For scattered samples on one plane: the slab's thickness (m).
    pub slab_thickness: Option<f64>,
    /// A mesh field's NaN and infinite values: refuse, zero or skip-cells.
    pub nan: Option<NanPolicy>,
    /// A cell array: averaged to the nodes (nodal) or constant per cell.
    pub cell_data: Option<CellData>,
    /// For a `.pvd` collection: the time step at this time.
    pub time: Option<f64>,
    /// For a `.pvd` collection or a series: the N-th time step (from 0, in increasing time),
    /// "all", or "A:B" (both included), one frame each.
    pub step: Option<StepSpec>,
    /// A series of field files, one time step each: a glob (`step*.vtu`), in natural order.
    pub series: Option<String>,
}

macro_rules! overlay {
    ($base:expr, $over:expr, $($field:ident),*) => {
        SceneSpec { $($field: $over.$field.or($base.$field)),* }
    };
}

impl SceneSpec {
    /// Reads a scene file.
    pub fn read(path: &std::path::Path) -> Result<SceneSpec> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        SceneSpec::parse(&text, path)
    }

    /// Parses a scene's TOML text (`path` names where it came from in errors, with the line).
    pub fn parse(text: &str, path: &std::path::Path) -> Result<SceneSpec> {
        toml::from_str(text).map_err(|e| {
            let place = e.span().map_or(crate::Place::File, |span| {
                crate::Place::Line(1 + text[..span.start].matches('\n').count())
            });
            Error::parse(path, place, e.message().to_string())
        })
    }

    /// This spec with every entry that `over` sets replaced by `over`'s.
    pub fn overlaid_by(self, over: SceneSpec) -> SceneSpec {
        overlay!(
            self,
            over,
            method,
            field,
            surfaces,
            reflectance,
            array,
            range,
            log,
            above,
            colormap,
            colormap_points,
            opacity,
            bands,
            clip_planes,
            clip_box,
            sigma,
            kappa,
            kappa_render,
            phase,
            lights,
            optical,
            bins,
            rays,
            estimator,
            camera_position,
            focal_point,
            view_up,
            view_angle,
            camera,
            parallel_projection,
            parallel_scale,
            orbit,
            camera_path,
            frames,
            fps,
            size,
            spp,
            adaptive,
            background,
            backdrop,
            exposure,
            tonemap,
            exposure_key,
            legend,
            seed,
            grid_interpolation,
            samples,
            sample_interpolation,
            slab_thickness,
            nan,
            cell_data,
            time,
            step,
            series
        )
    }

    /// The array the spec names (`NAME`, `NAME:K`, `NAME:magnitude`, `@point` or `@cell`),
    /// or the file's default.
    pub fn array_spec(&self) -> Result<crate::io::ArraySpec> {
        match &self.array {
            Some(text) => text.parse().map_err(Error::Usage),
            None => Ok(crate::io::ArraySpec::default()),
        }
    }

    /// How the field file becomes a field.
    pub fn load_options(&self) -> LoadOptions {
        LoadOptions {
            scatter: ScatterOptions {
                arrangement: self.samples.unwrap_or_default(),
                interpolation: self.sample_interpolation.unwrap_or_default(),
                slab_thickness: self.slab_thickness,
            },
            nan: self.nan.unwrap_or_default(),
            cell_data: self.cell_data.unwrap_or_default(),
            time: TimeChoice::from_flags(
                self.time,
                match self.step {
                    Some(StepSpec::One(n)) => Some(n),
                    _ => None,
                },
            ),
        }
    }

    /// The value-to-density map: the window (default: the field's range), its scale and
    /// what lies above it, each filled in where the spec leaves it open.
    pub fn fill_transfer(&mut self, field: &dyn FieldSource) -> Result<Transfer> {
        let (lo, hi) = field.range();
        let [lo, hi] = *self.range.get_or_insert([lo, hi]);
        let scale = if *self.log.get_or_insert(false) {
            Scale::Log
        } else {
            Scale::Linear
        };
        let above = *self.above.get_or_insert(Outside::Clamp);
        let bands: Vec<Band> = self
            .bands
            .iter()
            .flatten()
            .map(|b| Band {
                lo: b.range[0],
                hi: b.range[1],
                colour: b.color,
            })
            .collect();
        let tint = match (&self.colormap_points, self.colormap.as_deref()) {
            (Some(points), name) => {
                let points = points.iter().map(|p| (p[0], [p[1], p[2], p[3]])).collect();
                let map = ColourMap::new(name.unwrap_or("custom"), ColourSpace::Rgb, points)?;
                Tint::Map(std::sync::Arc::new(ColourTable::of(&map)))
            }
            (None, None) => Tint::White,
            (None, Some(spec)) if spec.eq_ignore_ascii_case(NO_COLOUR_MAP) => Tint::White,
            (None, Some(spec)) => {
                Tint::Map(std::sync::Arc::new(ColourTable::of(&colour_map(spec)?)))
            }
        };
        let transfer = Transfer::new(lo, hi, scale, above)?
            .with_bands(&bands)?
            .with_tint(tint);
        match &self.opacity {
            Some(factors) => transfer.with_opacity(factors),
            None => Ok(transfer),
        }
    }

    /// What the scene's colour options choose, for reports and illumination headers:
    /// "white", or the colour map and the bands.
    pub fn colour_note(&self) -> String {
        let mut parts = Vec::new();
        if let Some(points) = &self.colormap_points {
            let name = self.colormap.as_deref().unwrap_or("custom");
            parts.push(format!(
                "colour map {name} ({} control points)",
                points.len()
            ));
        } else if let Some(map) = self
            .colormap
            .as_ref()
            .filter(|m| !m.eq_ignore_ascii_case(NO_COLOUR_MAP))
        {
            parts.push(format!("colour map {map}"));
        }
        for b in self.bands.iter().flatten() {
            parts.push(match b.color {
                Some(c) => format!("band [{}, {}] {:?}", b.range[0], b.range[1], c.0),
                None => format!("band [{}, {}]", b.range[0], b.range[1]),
            });
        }
        if parts.is_empty() {
            "white".into()
        } else {
            parts.join("; ")
        }
    }

    /// The names of every entry a scene file may hold.
    pub fn entry_names() -> Vec<String> {
        match serde_json::to_value(SceneSpec::default()).expect("a scene always serialises") {
            serde_json::Value::Object(entries) => {
                entries.into_iter().map(|(name, _)| name).collect()
            }
            _ => unreachable!("a scene serialises as a table"),
        }
    }

    /// The names of the entries that are set, as scene files name them.
    pub fn entries_set(&self) -> Vec<String> {
        match serde_json::to_value(self).expect("a scene always serialises") {
            serde_json::Value::Object(entries) => entries
                .into_iter()
                .filter(|(_, value)| !value.is_null())
                .map(|(name, _)| name)
                .collect(),
            _ => unreachable!("a scene serialises as a table"),
        }
    }

    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a scene always serialises")
    }
}

/// A band as scene files write it: `range = [lo, hi]`, optionally `color = [r, g, b]`
/// (linear; without it, the colour map's colour, or white).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BandSpec {
    pub range: [f64; 2],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<Rgb>,
}

/// The colour map that names none: the haze scatters white (one channel, unless other
/// options are in colour).
pub const NO_COLOUR_MAP: &str = "none";

/// The colour map `spec` names: one colour (`#RRGGBB`, `R:G:B`), a built-in map (ParaView's
/// name or a short one, any case), or a ParaView preset file (its first map).
pub fn colour_map(spec: &str) -> Result<ColourMap> {
    if Rgb::looks_like_colour(spec) && !std::path::Path::new(spec).is_file() {
        return ColourMap::constant(Rgb::parse(spec)?);
    }
    if let Some(map) = crate::io::preset::built_in(spec) {
        return Ok(map);
    }
    let path = std::path::Path::new(spec);
    if path.is_file() {
        let maps = crate::io::preset::read(path)?;
        return Ok(maps.into_iter().next().expect("a preset file holds a map"));
    }
    Err(Error::Usage(format!(
        "colour map '{spec}': not a colour (#RRGGBB, R:G:B), a built-in map ({}) or a preset file",
        crate::io::preset::built_in_names().join(", ")
    )))
}

/// How the image is computed; in scene files "twopass" or "pathtrace".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    #[default]
    /// The two-pass method over optical voxels.
    TwoPass,
    /// The unbiased reference path tracer.
    PathTrace,
}

impl std::str::FromStr for Method {
    type Err = Error;
    fn from_str(text: &str) -> Result<Method> {
        match text {
            "twopass" => Ok(Method::TwoPass),
            "pathtrace" => Ok(Method::PathTrace),
            other => Err(Error::Usage(format!(
                "method '{other}': use twopass or pathtrace"
            ))),
        }
    }
}

/// A phase function as the user wrote it (`haze`, `hg:0.6`, `schlick2:0.9,0.8,-0.4`, ...):
/// checked when read, and written back as the same text (a saved illumination's header
/// names it so).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct PhaseSpec {
    text: String,
    phase: Phase,
}

impl PhaseSpec {
    pub fn phase(&self) -> Phase {
        self.phase
    }

    pub fn text(&self) -> &str {
        &self.text
    }
}

impl std::str::FromStr for PhaseSpec {
    type Err = Error;
    fn from_str(text: &str) -> Result<PhaseSpec> {
        Ok(PhaseSpec {
            text: text.to_string(),
            phase: text.parse()?,
        })
    }
}

impl TryFrom<String> for PhaseSpec {
    type Error = Error;
    fn try_from(text: String) -> Result<PhaseSpec> {
        text.parse()
    }
}

impl From<PhaseSpec> for String {
    fn from(spec: PhaseSpec) -> String {
        spec.text
    }
}

/// A scene with every choice made and typed.
#[derive(Debug, Clone)]
pub struct Scene {
    pub method: Method,
    /// The filled-in spec (what `--print-scene` writes).
    pub spec: SceneSpec,
    pub transfer: Transfer,
    /// Where the haze is kept (`--clip-plane`, `--clip-box`); None: everywhere.
    pub clip: Option<ClipRegion>,
    pub coefficients: Coefficients,
    /// Absorption used in pass 2 (the paper's "one illumination, several looks").
    pub render_coefficients: Coefficients,
    pub phase: Phase,
    pub lights: Vec<Light>,
    pub sphere: SceneSphere,
    pub grid: OpticalGrid,
    pub bins: DirectionBins,
    pub rays: u64,
    pub estimator: Estimator,
    pub camera: Camera,
    /// Every frame's camera (the first is `camera`; one for a single view).
    pub cameras: Vec<Camera>,
    pub render: RenderSettings,
    /// Exposure (None: automatic), tone curve and backdrop of PNG images.
    pub display: Display,
    pub seed: u64,
    /// How a voxel-grid field is read between samples (a mesh ignores it).
    pub grid_interpolation: GridInterpolation,
}

/// What a scene needs of its field: where it lies, its values, how many cells it has, and
/// what a report says of it. A tet mesh and a voxel grid both provide it.
pub trait FieldSource {
    fn bounds(&self) -> Bounds;
    /// The values the medium is made of: per node, per tet for a field constant per tet,
    /// per voxel or grid point (NaN: a sample without data).
    fn values(&self) -> &[f64];
    /// (min, max) of the finite values.
    fn range(&self) -> (f64, f64);
    /// Cells of the medium (tets, voxels), for the default optical resolution.
    fn cell_count(&self) -> usize;
    /// Bytes the field's values take.
    fn memory_bytes(&self) -> usize;
}

impl FieldSource for FieldMesh {
    fn bounds(&self) -> Bounds {
        self.mesh.bounds()
    }

    fn memory_bytes(&self) -> usize {
        self.field.memory_bytes()
    }

    fn values(&self) -> &[f64] {
        self.field.cell_values().unwrap_or(self.field.values())
    }

    fn range(&self) -> (f64, f64) {
        self.field.range()
    }

    fn cell_count(&self) -> usize {
        self.mesh.tet_count()
    }
}

impl FieldSource for GridFile {
    fn bounds(&self) -> Bounds {
        self.grid.bounds()
    }

    fn memory_bytes(&self) -> usize {
        self.grid.memory_bytes()
    }

    fn values(&self) -> &[f64] {
        self.grid.values()
    }

    fn range(&self) -> (f64, f64) {
        self.grid.range()
    }

    fn cell_count(&self) -> usize {
        self.grid
            .dims
            .iter()
            .map(|&n| n.saturating_sub(1).max(1))
            .product()
    }
}

impl Scene {
    /// Fills in the spec for a loaded field. The spec's array must be the one `loaded` was
    /// loaded with.
    pub fn resolve(
        spec: SceneSpec,
        loaded: &dyn FieldSource,
        surfaces: Option<Bounds>,
    ) -> Result<Scene> {
        let mut spec = spec;
        let method = *spec.method.get_or_insert_default();
        let field_bounds = loaded.bounds();
        // Lights and the default camera cover the field and the surfaces.
        let bounds = match surfaces {
            Some(s) if !s.is_empty() => Bounds {
                min: field_bounds.min.min(s.min),
                max: field_bounds.max.max(s.max),
            },
            _ => field_bounds,
        };
        if let Some(r) = spec.reflectance {
            r.rgb().check_range("reflectance", 1.0)?;
        }
        let extent = field_bounds.diagonal().max_element().max(f64::MIN_POSITIVE);

        let transfer = spec.fill_transfer(loaded)?;
        let mut planes: Vec<HalfSpace> = spec
            .clip_planes
            .iter()
            .flatten()
            .map(|p| HalfSpace {
                point: DVec3::new(p[0], p[1], p[2]),
                normal: DVec3::new(p[3], p[4], p[5]),
            })
            .collect();
        if let Some(b) = spec.clip_box {
            planes.extend(ClipRegion::box_planes(
                DVec3::new(b[0], b[1], b[2]),
                DVec3::new(b[3], b[4], b[5]),
            )?);
        }
        let clip = ClipRegion::new(planes)?;

        // Default coefficients: optical depth 2 across the longest extent at the mean node
        // (or tet, or voxel) density, albedo 0.8.
        let values = loaded.values();
        let mean_density = values
            .iter()
            .filter(|v| !v.is_nan())
            .map(|&v| transfer.density(v))
            .sum::<f64>()
            / values.len().max(1) as f64;
        let sigma_t = 2.0 / (extent * mean_density.max(0.01));
        let sigma = *spec.sigma.get_or_insert(0.8 * sigma_t);
        let kappa = *spec.kappa.get_or_insert(GreyOrColour::Grey(0.2 * sigma_t));
        let kappa_render = *spec.kappa_render.get_or_insert(kappa);
        for (name, value) in [
            ("sigma", Rgb::grey(sigma)),
            ("kappa", kappa.rgb()),
            ("kappa-render", kappa_render.rgb()),
        ] {
            if !value.0.iter().all(|v| *v >= 0.0 && v.is_finite()) {
                return Err(Error::Usage(format!(
                    "{name} = {:?}: coefficients are finite and >= 0 (1/m)",
                    value.0
                )));
            }
        }
        let phase = spec
            .phase
            .get_or_insert_with(|| "haze".parse().expect("a known phase function"))
            .phase();

        // The floor: the plane through the surfaces' lowest point.
        let floor = surfaces.filter(|s| !s.is_empty());
        let lights = spec
            .lights
            .get_or_insert_with(|| {
                let direction = match floor {
                    Some(floor) => framing::sun_beside(field_bounds, floor.min.z),
                    None => framing::SUN_WITHOUT_FLOOR,
                };
                vec![Light::Sun {
                    direction,
                    irradiance: 1.0,
                    color: Rgb::WHITE,
                }]
            })
            .clone();
        let mut lights = lights;
        for light in &mut lights {
            if let Light::Goniometric {
                file,
                table,
                checksum,
                ..
            } = light
                && table.is_none()
            {
                let read = crate::io::read_photometry(file)?;
                *checksum = read.checksum;
                *table = Some(std::sync::Arc::new(read));
            }
            light.validate()?;
        }
        spec.lights = Some(lights.clone());
        let sphere = SceneSphere {
            center: bounds.center(),
            radius: 0.5 * bounds.diagonal().length().max(f64::MIN_POSITIVE),
        };

        let rays = *spec.rays.get_or_insert(500_000);
        let estimator = *spec.estimator.get_or_insert_default();
        let grid = match spec.optical {
            Some(dims) => OpticalGrid::new(field_bounds, dims),
            None => OpticalGrid::for_field(field_bounds, loaded.cell_count(), rays),
        };
        spec.optical = Some(grid.dims);
        let bins = match spec.bins {
            Some([n_theta, n_phi]) if n_theta >= 1 && n_phi >= 1 => {
                DirectionBins { n_theta, n_phi }
            }
            Some(b) => {
                return Err(Error::Usage(format!(
                    "bins = {b:?}: both counts must be >= 1"
                )));
            }
            None => DirectionBins::for_phase(&phase),
        };
        spec.bins = Some([bins.n_theta, bins.n_phi]);

        let [width, height] = *spec.size.get_or_insert([512, 512]);
        // Frame the haze: large, with room around it for its shadow on a floor.
        let margin = if floor.is_some() { 1.25 } else { 1.05 };
        let framing = Camera::framing(field_bounds, margin, width.max(1), height.max(1));
        // A parallel scale alone asks for a parallel view.
        let parallel = *spec
            .parallel_projection
            .get_or_insert(spec.parallel_scale.is_some());
        let camera = Camera {
            position: *spec.camera_position.get_or_insert(framing.position),
            focal_point: *spec.focal_point.get_or_insert(framing.focal_point),
            view_up: *spec.view_up.get_or_insert(framing.view_up),
            view_angle: *spec.view_angle.get_or_insert(framing.view_angle),
            // A parallel view as high as the haze's bounding sphere with the framing's
            // margin, by default.
            parallel_scale: parallel.then(|| {
                *spec
                    .parallel_scale
                    .get_or_insert(0.5 * margin * field_bounds.diagonal().length())
            }),
            width,
            height,
        };
        camera.validate()?;
        let cameras =
            views::frame_cameras(camera, spec.orbit, spec.camera_path.as_deref(), spec.frames)?;
        let seed = *spec.seed.get_or_insert(1);
        let sky = crate::light::sky_radiance(&lights);
        let backdrop = match spec.backdrop.get_or_insert_with(|| "none".into()).as_str() {
            "none" => None,
            text => Some(Rgb::parse(text)?.check_range("backdrop", 1.0)?),
        };
        let display = Display {
            exposure: spec.exposure,
            curve: *spec.tonemap.get_or_insert_default(),
            key: *spec.exposure_key.get_or_insert_default(),
            backdrop,
        };
        if let Some(tol) = spec.adaptive
            && !(tol.is_finite() && (0.0..=1.0).contains(&tol))
        {
            return Err(Error::Usage(format!(
                "adaptive = {tol}: a tolerance from 0 to 1 (0.02: 2 %)"
            )));
        }
        if spec.adaptive.is_some() && spec.method == Some(Method::PathTrace) {
            return Err(Error::Usage(
                "adaptive: the path tracer's samples are noisy, so its pixels are never smooth; adaptive sampling is the two-pass method's"
                    .into(),
            ));
        }
        let render = RenderSettings {
            adaptive: spec.adaptive,
            spp: (*spec.spp.get_or_insert(1)).max(1),
            // Escaping camera rays see the sky, if there is one.
            background: spec
                .background
                .get_or_insert(GreyOrColour::of(sky))
                .rgb()
                .check_range("background", f64::INFINITY)?,
            seed,
            rows: crate::pass::share::Part::WHOLE,
        };
        let grid_interpolation = spec
            .grid_interpolation
            .unwrap_or(GridInterpolation::Trilinear);
        Ok(Scene {
            method,
            grid_interpolation,
            display,
            spec,
            transfer,
            clip,
            coefficients: Coefficients::new(sigma, kappa.rgb()),
            render_coefficients: Coefficients::new(sigma, kappa_render.rgb()),
            phase,
            lights,
            sphere,
            grid,
            bins,
            rays,
            estimator,
            camera,
            cameras,
            render,
            seed,
        })
    }
}

impl Scene {
    /// Whether any colour option is set: a colour map or a band's colour, a light's colour,
    /// a reflectance in colour. Then pass 1's store keeps three channels (a white map's too:
    /// it goes through the colour path and gives the grey values in each).
    pub fn is_chromatic(&self) -> bool {
        self.transfer.is_coloured()
            || !self.coefficients.is_grey()
            || self.lights.iter().any(|l| l.colour() != Rgb::WHITE)
            || matches!(self.spec.reflectance, Some(GreyOrColour::Colour(_)))
    }

    /// The store's channels: 3 in colour, else 1.
    pub fn channels(&self) -> usize {
        if self.is_chromatic() { 3 } else { 1 }
    }

    /// How far rays leaving a surface start off it (m): 1e-7 of the scene's radius.
    pub fn surface_offset(&self) -> f64 {
        1e-7 * self.sphere.radius
    }

    /// The same scene with its seeds (pass 1's and the pixels') moved on by `k`: other random
    /// numbers, to measure the Monte-Carlo noise.
    pub fn reseeded(&self, k: u64) -> Scene {
        let seed = self.seed.wrapping_add(k);
        Scene {
            seed,
            render: RenderSettings {
                seed: self.render.seed.wrapping_add(k),
                ..self.render
            },
            ..self.clone()
        }
    }

    /// Pass 1 through `medium` as this scene sets it: its coefficients, phase function,
    /// photons, seed and estimator, its lights aimed at the scene's sphere, no surfaces.
    pub fn pass1<'a>(&'a self, medium: &'a dyn Medium) -> Energize<'a> {
        Energize {
            medium,
            coefficients: self.coefficients,
            phase: self.phase,
            lights: &self.lights,
            sphere: self.sphere,
            grid: self.grid,
            bins: self.bins,
            photons: self.rays,
            seed: self.seed,
            estimator: self.estimator,
            channels: self.channels(),
            surfaces: None,
            surface_offset: self.surface_offset(),
        }
    }
}

impl Light {
    /// Checks a light's numbers (finite, non-negative powers, a non-zero direction).
    pub fn validate(&self) -> Result<()> {
        let power = |x: f64| x >= 0.0 && x.is_finite();
        let direction = |d: [f64; 3]| DVec3::from(d).length() > 0.0 && DVec3::from(d).is_finite();
        let (valid, rule) = match *self {
            Light::Sun {
                direction: d,
                irradiance,
                ..
            } => (
                direction(d) && power(irradiance),
                "a sun needs a non-zero direction and a finite irradiance >= 0",
            ),
            Light::Lamp {
                position,
                intensity,
                spot,
                ..
            } => (
                DVec3::from(position).is_finite()
                    && power(intensity)
                    && spot.is_none_or(|s| {
                        direction(s.axis) && s.angle > 0.0 && s.angle <= 180.0 && power(s.exponent)
                    }),
                "a lamp needs a finite position and intensity >= 0; a spot a non-zero axis, a cone angle in (0, 180] and an exponent >= 0",
            ),
            Light::Sky { radiance, .. } => (power(radiance), "a sky needs a finite radiance >= 0"),
            Light::Goniometric {
                position,
                axis,
                roll,
                scale,
                ref table,
                ..
            } => (
                DVec3::from(position).is_finite()
                    && direction(axis)
                    && roll.is_finite()
                    && power(scale)
                    && table.is_some(),
                "a goniometric lamp needs a finite position, a non-zero axis, a finite roll, a scale >= 0 and its table",
            ),
        };
        self.colour()
            .check_range(&format!("light {self:?}: its colour"), f64::INFINITY)?;
        if valid {
            Ok(())
        } else {
            Err(Error::Usage(format!("light {self:?}: {rule}")))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scene file with every named choice as `--print-scene` wrote them before they were
    /// typed reads into the enums and writes back the same text; an unknown name is refused
    /// at its line.
    #[test]
    fn scene_files_keep_their_strings_and_refuse_unknown_names() {
        let text = "method = \"pathtrace\"\nabove = \"cut\"\nphase = \"schlick2:0.9,0.8,-0.4\"\nestimator = \"collision\"\ngrid_interpolation = \"nearest\"\n";
        let spec: SceneSpec = toml::from_str(text).unwrap();
        assert_eq!(spec.method, Some(Method::PathTrace));
        assert_eq!(spec.above, Some(Outside::Cut));
        assert_eq!(spec.estimator, Some(Estimator::Collision));
        assert_eq!(spec.grid_interpolation, Some(GridInterpolation::Nearest));
        assert_eq!(
            spec.phase.as_ref().map(PhaseSpec::text),
            Some("schlick2:0.9,0.8,-0.4")
        );
        assert_eq!(spec.phase.unwrap().phase(), Phase::haze());
        let again: SceneSpec = toml::from_str(text).unwrap();
        let written = again.to_toml();
        for line in text.lines() {
            assert!(written.contains(line), "{line} in {written}");
        }
        // Each name reads the same through the flags' parser (FromStr) and scene files (serde).
        #[derive(serde::Serialize, serde::Deserialize)]
        struct Names {
            method: Method,
            estimator: Estimator,
            grid_interpolation: GridInterpolation,
        }
        for (method, estimator, interpolation) in [
            ("twopass", "track-length", "trilinear"),
            ("pathtrace", "collision", "nearest"),
        ] {
            let text = format!(
                "method = \"{method}\"\nestimator = \"{estimator}\"\ngrid_interpolation = \"{interpolation}\"\n"
            );
            let names: Names = toml::from_str(&text).unwrap();
            assert_eq!(names.method, method.parse::<Method>().unwrap());
            assert_eq!(names.estimator, estimator.parse::<Estimator>().unwrap());
            assert_eq!(names.estimator.name(), estimator);
            assert_eq!(
                names.grid_interpolation,
                interpolation.parse::<GridInterpolation>().unwrap()
            );
            assert_eq!(toml::to_string(&names).unwrap(), text);
        }
        for (text, what) in [
            ("method = \"twopass\"\nabove = \"wrap\"\n", "clamp"),
            ("phase = \"hg:2\"\n", "phase 'hg:2'"),
            ("estimator = \"tracklength\"\n", "track-length"),
        ] {
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("s.toml");
            std::fs::write(&path, text).unwrap();
            let error = SceneSpec::read(&path).unwrap_err().to_string();
            assert!(error.contains(what), "{text}: {error}");
            assert!(error.contains("s.toml: line "), "{error}");
        }
    }
}

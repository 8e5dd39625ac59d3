//! The renderer: one prepared scene (a field loaded and indexed once, its surfaces, lights
//! and medium), illuminated once by pass 1 or from a saved illumination, then rendered from
//! any number of views by pass 2 alone, or by the reference path tracer. Every program that
//! renders (the command line first) drives this type; it assembles the run report from the
//! statistics the passes return.
//!
//! ```
//! use std::sync::{Arc, OnceLock};
//! use meshhaze::io::{ArraySpec, LoadOptions};
//! use meshhaze::renderer::{Field, Renderer, Silent};
//! use meshhaze::scene::{Scene, SceneSpec};
//!
//! let path = std::path::Path::new("tests/data/tiny_field_scalars_lut.vtk");
//! let (field, _) = Field::load(path, &ArraySpec::default(), &LoadOptions::default())?;
//! let spec = SceneSpec { rays: Some(2_000), size: Some([16, 12]), ..SceneSpec::default() };
//! let scene = Scene::resolve(spec, &field, None)?;
//! let mut renderer = Renderer::new(field, None, scene)?;
//! renderer.illuminate(&Silent)?;
//! let front = renderer.render(&renderer.default_view(), &Silent)?;
//! let mut side = renderer.default_view();
//! side.camera.position = [3.0, 0.5, 0.5];
//! let other = renderer.render(&side, &Silent)?;
//! assert_eq!((front.image.width, other.image.height), (16, 12));
//! # Ok::<(), meshhaze::Error>(())
//! ```

mod field;
pub mod series;

use std::path::Path;
use std::sync::{Arc, OnceLock};
use std::time::Instant;

pub use field::{Field, IndexedMesh};

use crate::accel::MeshIndex;
use crate::camera::Camera;
use crate::colour::Rgb;
use crate::error::{Error, Result};
use crate::field::NodalField;
use crate::image::Image;
use crate::image::display::Display;
use crate::io::image::{display_pixels, encode_exr, encode_png, write_image};
use crate::legend::Legend;
use crate::light::SceneSphere;
use crate::mesh::TetMesh;
use crate::optics::grid_medium::GridMedium;
use crate::optics::medium::{Coefficients, MIN_EMPTY_SHARE, Medium, TetMedium, occupied_submesh};
use crate::pass::direct::DirectLight;
use crate::pass::energize::{PhotonSums, chunk_count, part_photons};
use crate::pass::illumination::{Illumination, IlluminationHeader, SavedIllumination};
use crate::pass::node_shadows::NodeShadows;
use crate::pass::pathtrace::PathTracer;
use crate::pass::render::{Gather, RenderSettings, SurfaceShading, render};
use crate::pass::share::{Part, Together};
use crate::report::{RunReport, SurfaceReport, peak_memory_bytes};
use crate::scene::FieldSource;
use crate::scene::Scene;
use crate::surface::Surfaces;
use crate::surface::store::SurfaceStore;

/// Progress of long stages, implemented by the caller (the command line draws bars on
/// stderr). `advance` and `cancelled` are called from worker threads.
pub trait Progress: Sync {
    fn start(&self, stage: &str, total: u64);
    fn advance(&self, n: u64);
    fn finish(&self);
    /// Whether the caller no longer wants the image being rendered (the viewer, when a
    /// newer view is waiting): pass 2 and the path tracer then stop and return
    /// [`Error::Stopped`].
    fn cancelled(&self) -> bool {
        false
    }
}

/// A progress display whose stages are named after `label` (the frame, the step; empty:
/// the stage's name alone).
pub struct Labelled<'a> {
    pub inner: &'a dyn Progress,
    pub label: String,
}

impl Progress for Labelled<'_> {
    fn start(&self, stage: &str, total: u64) {
        if self.label.is_empty() {
            self.inner.start(stage, total);
        } else {
            self.inner.start(&format!("{}: {stage}", self.label), total);
        }
    }
    fn advance(&self, n: u64) {
        self.inner.advance(n);
    }
    fn finish(&self) {
        self.inner.finish();
    }
    fn cancelled(&self) -> bool {
        self.inner.cancelled()
    }
}

/// No progress display.
pub struct Silent;

impl Progress for Silent {
    fn start(&self, _: &str, _: u64) {}
    fn advance(&self, _: u64) {}
    fn finish(&self) {}
}

/// The scene entries of a view's camera, image and display, which [`View::of`] reads and a
/// view may change over its scene without a new pass 1 (the seed, which a view reads too,
/// is pass 1's as well).
pub const VIEW_ENTRIES: &[&str] = &[
    "camera",
    "camera_position",
    "focal_point",
    "view_up",
    "view_angle",
    "parallel_projection",
    "parallel_scale",
    "size",
    "spp",
    "adaptive",
    "kappa_render",
    "background",
    "backdrop",
    "exposure",
    "tonemap",
    "exposure_key",
    "legend",
];

/// How one image is looked at: what pass 2 (or the path tracer) may change without a new
/// pass 1.
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    /// The camera, with the image size.
    pub camera: Camera,
    /// Samples per pixel (1: the pixel centre; more: stratified jitter).
    pub spp: u32,
    /// The seed of the pixels' random streams.
    pub seed: u64,
    /// Radiance of rays that leave everything (W / (m^2 sr)).
    pub background: Rgb,
    /// Absorption at density 1 along camera rays (1/m); pass 1's is the scene's.
    pub kappa_render: Rgb,
    /// How a PNG shows the radiance: exposure (None: automatic), tone curve, backdrop.
    pub display: Display,
    /// Draw the legend (the colour bar over the window) into a PNG.
    pub legend: bool,
    /// Adaptive sampling's tolerance (pass 2 only; [`crate::pass::render::render_pixels`]).
    pub adaptive: Option<f64>,
}

impl View {
    /// The view a scene describes.
    pub fn of(scene: &Scene) -> View {
        View {
            camera: scene.camera,
            spp: scene.render.spp,
            seed: scene.render.seed,
            background: scene.render.background,
            kappa_render: scene.render_coefficients.kappa_rgb(),
            display: scene.display,
            legend: scene.spec.legend.unwrap_or(false),
            adaptive: scene.render.adaptive,
        }
    }

    /// Checks the view before any work: the camera, at least one sample per pixel, a finite
    /// absorption >= 0 and a finite background.
    pub fn validate(&self) -> Result<()> {
        self.camera.validate()?;
        if self.spp == 0 {
            return Err(Error::Usage(
                "spp = 0: at least one sample per pixel".into(),
            ));
        }
        if !self
            .kappa_render
            .0
            .iter()
            .all(|k| *k >= 0.0 && k.is_finite())
        {
            return Err(Error::Usage(format!(
                "kappa-render = {:?}: coefficients are finite and >= 0 (1/m)",
                self.kappa_render.0
            )));
        }
        self.background.check_range("background", f64::INFINITY)?;
        Ok(())
    }

    /// Writes the view's entries into a scene spec: the camera's position, focal point,
    /// view-up and angle, size, samples, background, kappa-render, exposure, tone curve,
    /// backdrop and legend.
    pub fn write_into(&self, spec: &mut crate::scene::SceneSpec) {
        spec.camera_position = Some(self.camera.position);
        spec.focal_point = Some(self.camera.focal_point);
        spec.view_up = Some(self.camera.view_up);
        spec.view_angle = Some(self.camera.view_angle);
        spec.size = Some([self.camera.width, self.camera.height]);
        spec.spp = Some(self.spp);
        spec.background = Some(crate::colour::GreyOrColour::of(self.background));
        spec.kappa_render = Some(crate::colour::GreyOrColour::of(self.kappa_render));
        spec.exposure = self.display.exposure;
        spec.tonemap = Some(self.display.curve);
        spec.backdrop = Some(self.display.backdrop.map_or_else(
            || "none".into(),
            |b| format!("{}:{}:{}", b.0[0], b.0[1], b.0[2]),
        ));
        spec.legend = self.legend.then_some(true);
    }

    fn settings(&self) -> RenderSettings {
        RenderSettings {
            spp: self.spp,
            background: self.background,
            seed: self.seed,
            adaptive: self.adaptive,
            rows: Part::WHOLE,
        }
    }
}

/// An image of the two-pass method, with the report of the run that made it.
pub struct Rendered {
    pub image: Image,
    pub report: RunReport,
    display: Display,
    legend: Option<Legend>,
}

/// An image of the reference path tracer, with its report (no pass 1, no optical voxels).
pub struct PathTraced {
    pub image: Image,
    pub report: RunReport,
    display: Display,
    legend: Option<Legend>,
}

/// Writes an image by its extension (`.png` displayed, `.exr` linear) and notes the exposure
/// used in the report; the exposure in EV for a PNG.
fn write_reported(
    image: &Image,
    report: &mut RunReport,
    display: &Display,
    legend: Option<&Legend>,
    path: &Path,
) -> Result<Option<f64>> {
    let ev = write_image(path, image, display, legend)?;
    report.exposure_ev = ev;
    Ok(ev)
}

impl Rendered {
    /// Writes the image (see [`crate::io::image::write_image`]); the EV used for a PNG.
    pub fn write(&mut self, path: &Path) -> Result<Option<f64>> {
        write_reported(
            &self.image,
            &mut self.report,
            &self.display,
            self.legend.as_ref(),
            path,
        )
    }

    /// The PNG's bytes as [`Rendered::write`] would write them, with the EV used.
    pub fn png(&self) -> Result<(Vec<u8>, f64)> {
        let (rgb, ev) = display_pixels(&self.image, &self.display, self.legend.as_ref())?;
        let encoded = encode_png(&rgb, self.image.width, self.image.height)
            .map_err(|e| Error::Usage(format!("PNG encoding: {e}")))?;
        Ok((encoded, ev))
    }

    /// The EXR's bytes (linear radiance) as [`Rendered::write`] would write them.
    pub fn exr(&self) -> Result<Vec<u8>> {
        encode_exr(&self.image).map_err(|e| Error::Usage(format!("EXR encoding: {e}")))
    }
}

impl PathTraced {
    /// Writes the image (see [`crate::io::image::write_image`]); the EV used for a PNG.
    pub fn write(&mut self, path: &Path) -> Result<Option<f64>> {
        write_reported(
            &self.image,
            &mut self.report,
            &self.display,
            self.legend.as_ref(),
            path,
        )
    }
}

/// The mesh the walks go through when some tets are empty: the non-empty ones, with their
/// own index and the field as they see it.
struct Occupied {
    mesh: TetMesh,
    index: MeshIndex,
    field: NodalField,
}

/// The medium's data, owned; the medium itself is a view built on it for each stage.
enum MediumData {
    /// A tet mesh, walked whole (None) or through its non-empty tets.
    Mesh {
        mesh: Arc<IndexedMesh>,
        occupied: Option<Box<Occupied>>,
    },
    Grid(Box<GridMedium>),
}

/// What one illumination leaves for every view.
struct Illuminated {
    /// The optical voxels' store; None where no pass 1 ran.
    voxels: Option<Illumination>,
    /// Optical depths from the nodes to the suns and lamps (direct single scattering).
    shadows: Option<NodeShadows>,
    /// The surfaces' irradiance store, filled by pass 1 or read with the illumination.
    surface_store: Option<SurfaceStore>,
    /// Why no pass 1 ran, where none did and none was read.
    skipped: Option<&'static str>,
    /// The part of pass 1 this illumination holds and its exact sums, where it holds only
    /// a part (`--part K/N`): what its saved file keeps for the merge.
    part: Option<(Part, PhotonSums)>,
    /// The report so far: preparation and illumination.
    report: RunReport,
    illumination_seconds: f64,
}

/// One prepared scene: load once, illuminate once, render many views.
pub struct Renderer {
    field: Field,
    surfaces: Option<Arc<Surfaces>>,
    scene: Scene,
    medium: MediumData,
    /// Where photons aim: the scene's sphere, or the sphere around the non-empty tets.
    sphere: SceneSphere,
    /// The fingerprint of the whole field's medium (mesh, values, transfer), which a saved
    /// illumination must match; computed when a header first needs it.
    fingerprint: OnceLock<u64>,
    /// The report of the preparation (field, medium, surfaces).
    prepared: RunReport,
    prepare_seconds: f64,
    illuminated: Option<Illuminated>,
    /// Channels of pass 1's store: 3 where the scene or the surfaces have colour, else 1.
    channels: usize,
}

impl Renderer {
    /// Prepares `scene` (resolved for `field` and the surfaces' bounds): the medium, over the
    /// sub-mesh of non-empty tets where at least
    /// [`MIN_EMPTY_SHARE`](crate::optics::medium::MIN_EMPTY_SHARE) of them are empty.
    pub fn new(field: Field, surfaces: Option<Arc<Surfaces>>, scene: Scene) -> Result<Renderer> {
        let start = Instant::now();
        let mut report = RunReport::new(field.summary(), field.memory_bytes(), &scene);
        report.timings.load = field.load_seconds();
        report.memory.index = field.index_bytes();
        let (medium, sphere, index_seconds) = match &field {
            Field::Mesh(mesh) => {
                report.memory.mesh = mesh.loaded.mesh.memory_bytes();
                let t = Instant::now();
                let occupancy =
                    occupied_submesh(&mesh.loaded.mesh, &mesh.loaded.field, &scene.transfer);
                let occupied = occupancy.submesh.map(|(mesh, field)| {
                    let index = MeshIndex::build_deferred(&mesh);
                    Box::new(Occupied { mesh, index, field })
                });
                let mut sphere = scene.sphere;
                // Without surfaces only the non-empty tets can scatter: aim the photons at
                // them.
                if occupancy.empty > 0 && surfaces.is_none() {
                    sphere = sphere_around(&occupancy.occupied_bounds).unwrap_or(scene.sphere);
                }
                let all = mesh.loaded.mesh.tet_count();
                if occupied.is_none() && occupancy.empty > 0 {
                    report.left_out.push(format!(
                        "empty tets: {} of {all} ({:.1} %) have density 0 everywhere, too few to jump over (below {} %): rays walk them",
                        occupancy.empty,
                        100.0 * occupancy.empty as f64 / all as f64,
                        100.0 * MIN_EMPTY_SHARE,
                    ));
                }
                if let Some(o) = &occupied {
                    report.left_out.push(format!(
                        "empty tets: {} of {all} have density 0 everywhere; rays jump over them",
                        all - o.mesh.tet_count(),
                    ));
                }
                report.timings.empty_space_skipping = t.elapsed().as_secs_f64();
                let medium = MediumData::Mesh {
                    mesh: Arc::clone(mesh),
                    occupied,
                };
                (medium, sphere, field.index_seconds())
            }
            Field::Grid(file) => {
                let t = Instant::now();
                let medium =
                    GridMedium::new(&file.grid, scene.grid_interpolation, scene.transfer.clone())?
                        .with_clip(scene.clip.clone());
                let seconds = t.elapsed().as_secs_f64();
                (MediumData::Grid(Box::new(medium)), scene.sphere, seconds)
            }
        };
        report.timings.index = index_seconds;
        let chromatic_surfaces = surfaces.as_ref().is_some_and(|s| s.meshes.is_chromatic());
        let channels = if chromatic_surfaces {
            3
        } else {
            scene.channels()
        };
        Ok(Renderer {
            channels,
            field,
            surfaces,
            scene,
            medium,
            sphere,
            fingerprint: OnceLock::new(),
            prepared: report,
            prepare_seconds: start.elapsed().as_secs_f64(),
            illuminated: None,
        })
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn field(&self) -> &Field {
        &self.field
    }

    /// The solid surfaces, if any.
    pub fn surfaces(&self) -> Option<&Arc<Surfaces>> {
        self.surfaces.as_ref()
    }

    /// The view the scene describes (its first frame's).
    pub fn default_view(&self) -> View {
        View::of(&self.scene)
    }

    /// Every frame's view: the scene's cameras (an orbit's, a camera path's, or the one),
    /// each with the scene's samples, background, absorption and display.
    pub fn views(&self) -> Vec<View> {
        let first = self.default_view();
        self.scene
            .cameras
            .iter()
            .map(|&camera| View {
                camera,
                ..first.clone()
            })
            .collect()
    }

    /// Whether [`Renderer::illuminate`] or [`Renderer::use_illumination`] has run.
    pub fn is_illuminated(&self) -> bool {
        self.illuminated.is_some()
    }

    /// The optical voxels' store pass 1 filled (or a saved illumination gave), once
    /// illuminated; None where no pass 1 ran.
    pub fn illumination(&self) -> Option<&Illumination> {
        self.illuminated.as_ref().and_then(|l| l.voxels.as_ref())
    }

    /// The report of the illumination (preparation, pass 1 and node shadows), once there is
    /// one.
    pub fn illumination_run_report(&self) -> Option<&RunReport> {
        self.illuminated.as_ref().map(|l| &l.report)
    }

    /// Why no pass 1 ran (nothing scatters, no light), once illuminated.
    pub fn pass1_skipped(&self) -> Option<&'static str> {
        self.illuminated.as_ref().and_then(|l| l.skipped)
    }

    /// Runs `f` with the medium the passes walk (a cheap view over the renderer's data).
    fn with_medium<R>(&self, f: impl FnOnce(&dyn Medium) -> R) -> R {
        match &self.medium {
            MediumData::Mesh {
                occupied: Some(o), ..
            } => f(
                &TetMedium::new(&o.mesh, &o.field, &o.index, self.scene.transfer.clone())
                    .with_clip(self.scene.clip.as_ref()),
            ),
            MediumData::Mesh {
                mesh,
                occupied: None,
            } => f(&TetMedium::new(
                &mesh.loaded.mesh,
                &mesh.loaded.field,
                &mesh.index,
                self.scene.transfer.clone(),
            )
            .with_clip(self.scene.clip.as_ref())),
            MediumData::Grid(medium) => f(&**medium),
        }
    }

    /// The fingerprint of the whole field's medium, computed once.
    fn fingerprint(&self) -> u64 {
        *self.fingerprint.get_or_init(|| match &self.field {
            Field::Mesh(m) => TetMedium::fingerprint_of(
                &m.loaded.mesh,
                &m.loaded.field,
                &self.scene.transfer,
                self.scene.clip.as_ref(),
            ),
            Field::Grid(_) => self.with_medium(|medium| medium.fingerprint()),
        })
    }

    /// What a saved illumination for this scene, field and surfaces must match: the
    /// medium's fingerprint (mesh, values, transfer), coefficients, phase function, lights,
    /// optical grid, bins, photons, estimator, seed and surfaces.
    pub fn illumination_header(&self) -> IlluminationHeader {
        let scene = &self.scene;
        let surfaces = self.surfaces.as_deref();
        IlluminationHeader {
            meshhaze_version: env!("CARGO_PKG_VERSION").into(),
            medium: format!("{:016x}", self.fingerprint()),
            sigma: scene.coefficients.sigma,
            kappa: crate::colour::GreyOrColour::of(scene.coefficients.kappa_rgb()),
            phase: scene
                .spec
                .phase
                .as_ref()
                .map_or_else(String::new, |p| p.text().to_string()),
            lights: scene.lights.clone(),
            grid: scene.grid,
            bins: scene.bins,
            rays: scene.rays,
            estimator: scene.estimator.name().into(),
            channels: self.channels,
            colour: scene.spec.colour_note(),
            settings: scene.spec.pass1_entries().to_toml(),
            seed: scene.seed,
            surfaces: surfaces
                .map_or_else(String::new, |s| format!("{:016x}", s.meshes.fingerprint())),
            surface_cells: surfaces.map_or(0, |s| {
                SurfaceStore::cell_count(s, store_cell_size(scene)) as u64
            }),
        }
    }

    /// Pass 1 (unless nothing scatters or no light shines), then the node shadows: what every
    /// view's pass 2 gathers. Replaces any earlier illumination. [`Error::Stopped`] where
    /// `progress` is cancelled during pass 1 (the earlier illumination is then kept).
    pub fn illuminate(&mut self, progress: &dyn Progress) -> Result<()> {
        self.illuminate_shared(Part::WHOLE, None, progress)
    }

    /// Pass 1's chunks of `part` alone ([`Part::block`]; a job array's task), then the node
    /// shadows. Unless `part` is the whole, the illumination holds this part's light alone;
    /// saved, it is a part file for [`crate::pass::parts::merge`].
    pub fn illuminate_part(&mut self, part: Part, progress: &dyn Progress) -> Result<()> {
        self.illuminate_shared(part, None, progress)
    }

    /// [`Renderer::illuminate`] run by processes together (MPI's ranks): each runs its
    /// part's chunks and their sums are added, then each traces its part of the node shadows
    /// and they are added; every process then holds the illumination one process would make,
    /// bit for bit.
    pub fn illuminate_together(
        &mut self,
        together: &dyn Together,
        progress: &dyn Progress,
    ) -> Result<()> {
        self.illuminate_shared(together.part(), Some(together), progress)
    }

    fn illuminate_shared(
        &mut self,
        part: Part,
        together: Option<&dyn Together>,
        progress: &dyn Progress,
    ) -> Result<()> {
        check_part(part)?;
        let start = Instant::now();
        let mut report = self.illumination_report();
        let scene = &self.scene;
        let light_power: f64 = scene.lights.iter().map(|l| l.power(self.sphere)).sum();
        let skipped = if scene.coefficients.sigma == 0.0 && self.surfaces.is_none() {
            Some("sigma = 0 and no surfaces, nothing scatters")
        } else if light_power == 0.0 || scene.rays == 0 {
            Some("no light power (or --rays 0)")
        } else {
            None
        };
        let mut surface_store = self.new_surface_store();
        let (voxels, sums) = match skipped {
            Some(why) => {
                report.left_out.push(format!("pass 1: {why}"));
                (None, None)
            }
            None => {
                let (voxels, sums) = self.with_medium(|medium| {
                    run_pass1(
                        Pass1 {
                            medium,
                            scene,
                            channels: self.channels,
                            sphere: self.sphere,
                            part,
                            together,
                        },
                        self.surfaces.as_deref().zip(surface_store.as_mut()),
                        progress,
                        &mut report,
                    )
                })?;
                (Some(voxels), Some(sums))
            }
        };
        let part = sums.filter(|s| s.photons < scene.rays).map(|sums| {
            let chunks = part.block(chunk_count(scene.rays));
            let which = if chunks.is_empty() {
                "no chunk".to_string()
            } else {
                format!("chunks {} to {}", chunks.start + 1, chunks.end)
            };
            report.left_out.push(format!(
                "pass 1: part {} of {} alone ({which} of {}, {} of {} photons)",
                part.index + 1,
                part.count,
                chunk_count(scene.rays),
                sums.photons,
                scene.rays
            ));
            (part, sums)
        });
        // The node shadows have no finer progress than their end.
        progress.start("node shadows", 1);
        let shadows = ShadowSource {
            saved: None,
            together,
        };
        self.finish_illumination(voxels, shadows, surface_store, skipped, report, start);
        if let Some(lit) = self.illuminated.as_mut() {
            lit.part = part;
        }
        progress.advance(1);
        progress.finish();
        Ok(())
    }

    /// Takes the illumination saved at `path` instead of running pass 1, after checking that
    /// it was made for this field, medium, lights, pass-1 settings and surfaces.
    pub fn use_illumination(&mut self, path: &Path) -> Result<()> {
        let start = Instant::now();
        let header = self.illumination_header();
        let SavedIllumination {
            illumination,
            shadows,
            surface_power,
        } = Illumination::load(path, &header, &self.scene.phase)?;
        let mut report = self.illumination_report();
        report.timings.illumination_read = start.elapsed().as_secs_f64();
        report
            .left_out
            .push("pass 1: illumination read from a file".into());
        let mut surface_store = self.new_surface_store();
        if let Some(power) = surface_power {
            // A file whose header matched these surfaces has their store's cells.
            let values = power.len();
            surface_store = surface_store.map(|empty| match empty.with_power(power) {
                Ok(saved) => {
                    report
                        .left_out
                        .push("surfaces' irradiance store: read with the illumination".into());
                    saved
                }
                Err(empty) => {
                    report.left_out.push(format!(
                        "surfaces' irradiance store: the illumination's {values} values do not fit {} cells; left empty",
                        empty.cells()
                    ));
                    empty
                }
            });
        }
        self.finish_illumination(
            Some(illumination),
            ShadowSource {
                saved: shadows,
                together: None,
            },
            surface_store,
            None,
            report,
            start,
        );
        Ok(())
    }

    /// Saves the illumination (the optical voxels' store, the node shadows and the
    /// surfaces' store) for later runs; refused where no pass 1 ran.
    pub fn save_illumination(&self, path: &Path) -> Result<()> {
        let lit = self.illuminated.as_ref().ok_or_else(not_illuminated)?;
        let Some(voxels) = &lit.voxels else {
            return Err(Error::Usage(format!(
                "{} not written: this scene ran no pass 1 ({})",
                path.display(),
                lit.skipped.unwrap_or("none was needed")
            )));
        };
        if let Some((part, sums)) = &lit.part {
            return crate::pass::parts::save_part(
                path,
                &self.illumination_header(),
                *part,
                sums,
                &voxels.sigma_s_volume,
                lit.shadows.as_ref(),
            );
        }
        let surface_power = lit.surface_store.as_ref().map_or(&[][..], |s| s.power());
        voxels.save(
            path,
            &self.illumination_header(),
            lit.shadows.as_ref(),
            surface_power,
        )
    }

    /// The report an illumination starts from: the preparation's, the surfaces and their
    /// store's cells, and where the photons aim.
    fn illumination_report(&self) -> RunReport {
        let mut report = self.prepared.clone();
        let scene = &self.scene;
        if let Some(s) = &self.surfaces {
            report.surfaces = Some(SurfaceReport {
                triangles: s.meshes.triangles.len(),
                parts: s
                    .meshes
                    .parts
                    .iter()
                    .map(|p| format!("{} ({} triangles, {:.4} m^2)", p.name, p.triangles, p.area))
                    .collect(),
                bvh_build_seconds: s.build_time.as_secs_f64(),
                store_cells: SurfaceStore::cell_count(s, store_cell_size(scene)),
                store_cell_size: store_cell_size(scene),
            });
        }
        if self.sphere != scene.sphere {
            report.left_out.push(format!(
                "photons outside the haze: lights aim at the sphere around the non-empty tets (radius {:.4} m instead of {:.4} m)",
                self.sphere.radius, scene.sphere.radius
            ));
        }
        report
    }

    fn new_surface_store(&self) -> Option<SurfaceStore> {
        let size = store_cell_size(&self.scene);
        self.surfaces.as_deref().map(|s| SurfaceStore::new(s, size))
    }

    /// The node shadows (read ones where they fit the medium, else traced) and the notes
    /// every illumination ends with.
    fn finish_illumination(
        &mut self,
        voxels: Option<Illumination>,
        shadows: ShadowSource,
        surface_store: Option<SurfaceStore>,
        skipped: Option<&'static str>,
        mut report: RunReport,
        start: Instant,
    ) {
        let scene = &self.scene;
        if scene.bins.count() == 1 {
            report
                .left_out
                .push("direction bins: one bin (isotropic phase function)".into());
        }
        // Saved shadows are used where they have a depth for every node of the medium.
        let saved_shadows = shadows.saved.filter(|s| {
            let nodes = self.with_medium(|m| m.node_sites().len());
            s.optical_depths().all(|(_, d)| d.len() == nodes)
        });
        let shadows = if scene.coefficients.sigma == 0.0 {
            None
        } else if let Some(shadows) = saved_shadows {
            report
                .left_out
                .push("node shadows: read with the illumination".into());
            let shadows = shadows.for_saved(&self.direct_light(self.surfaces.as_deref()));
            report.memory.node_shadows = shadows.memory_bytes();
            report.refined_shadow_cells = shadows.refined_cells;
            Some(shadows)
        } else {
            let t = Instant::now();
            let shadows = self.with_medium(|medium| {
                NodeShadows::build_together(
                    medium,
                    &self.direct_light(self.surfaces.as_deref()),
                    shadows.together,
                )
            });
            report.timings.node_shadows = t.elapsed().as_secs_f64();
            report.memory.node_shadows = shadows.memory_bytes();
            report.shadow_rays = shadows.shadow_rays;
            report.shadow_cell_tests = shadows.cell_tests;
            report.refined_shadow_cells = shadows.refined_cells;
            (!shadows.is_empty()).then_some(shadows)
        };
        if shadows.is_none() {
            report
                .left_out
                .push("direct single scattering: no sun or lamp, or sigma = 0".into());
        }
        report.memory.illumination = voxels.as_ref().map_or(0, Illumination::memory_bytes);
        if let Some(s) = (self.surfaces.as_deref()).zip(surface_store.as_ref()) {
            report.memory.surfaces = s.0.memory_bytes() + s.1.memory_bytes();
        }
        self.illuminated = Some(Illuminated {
            voxels,
            shadows,
            surface_store,
            skipped,
            part: None,
            report,
            illumination_seconds: start.elapsed().as_secs_f64(),
        });
    }

    /// Shadow rays toward the suns and lamps with pass 1's extinction, blocked by
    /// `surfaces`.
    fn direct_light<'a>(&'a self, surfaces: Option<&'a Surfaces>) -> DirectLight<'a> {
        DirectLight {
            lights: &self.scene.lights,
            surfaces,
            sigma_t: self.scene.coefficients.sigma_t(),
            extra: self.scene.coefficients.extra_kappa,
        }
    }

    /// Pass 2 from the illumination: refused before [`Renderer::illuminate`] or
    /// [`Renderer::use_illumination`].
    pub fn render(&self, view: &View, progress: &dyn Progress) -> Result<Rendered> {
        self.render_rows(view, Part::WHOLE, progress)
    }

    /// [`Renderer::render`] of `rows` alone (interleaved, [`Part::owns`]; the other rows
    /// are 0): the images of all the parts add up to the whole image, bit for bit, and each
    /// report's figures but its timings are the whole render's.
    pub fn render_rows(
        &self,
        view: &View,
        rows: Part,
        progress: &dyn Progress,
    ) -> Result<Rendered> {
        view.validate()?;
        check_part(rows)?;
        let lit = self.illuminated.as_ref().ok_or_else(not_illuminated)?;
        let mut report = lit.report.clone();
        self.note_view(&mut report, view);
        let coefficients = Coefficients::new(self.scene.coefficients.sigma, view.kappa_render);
        let shading = self.surfaces.as_deref().map(|surfaces| SurfaceShading {
            surfaces,
            store: lit.surface_store.as_ref(),
            direct: self.direct_light(Some(surfaces)),
            offset: self.scene.surface_offset(),
        });
        let gather = Gather {
            store: lit.voxels.as_ref(),
            direct: lit.shadows.as_ref().map(|s| (s, self.scene.phase)),
        };
        let (width, height) = (view.camera.width as u64, view.camera.height as u64);
        let share_rows = rows.owned(height);
        // Adaptive sampling at one sample per pixel traces its lattices over every row.
        let pixels = if view.adaptive.is_some() && view.spp <= 1 {
            width * height
        } else {
            width * share_rows
        };
        progress.start("pass 2: render", pixels);
        let settings = RenderSettings {
            rows,
            ..view.settings()
        };
        let (image, stats) = self.with_medium(|medium| {
            render(
                medium,
                coefficients,
                gather,
                shading.as_ref(),
                &view.camera,
                &settings,
                &|n| {
                    progress.advance(n);
                    !progress.cancelled()
                },
            )
        });
        progress.finish();
        if stats.stopped {
            return Err(stopped());
        }
        report.timings.pass2 = stats.seconds;
        report.pass2 = stats;
        self.finish_report(&mut report, lit.illumination_seconds);
        Ok(Rendered {
            image,
            report,
            display: view.display,
            legend: self.legend(view),
        })
    }

    /// The reference path tracer on the same scene (it needs no illumination).
    pub fn path_trace(&self, view: &View, progress: &dyn Progress) -> Result<PathTraced> {
        self.path_trace_rows(view, Part::WHOLE, progress)
    }

    /// [`Renderer::path_trace`] of `rows` alone, as [`Renderer::render_rows`].
    pub fn path_trace_rows(
        &self,
        view: &View,
        rows: Part,
        progress: &dyn Progress,
    ) -> Result<PathTraced> {
        view.validate()?;
        check_part(rows)?;
        let mut report = self.prepared.clone();
        self.note_view(&mut report, view);
        report
            .left_out
            .push("pass 1 and the optical voxels: the path tracer needs neither".into());
        let scene = &self.scene;
        let share_rows = rows.owned(view.camera.height as u64);
        progress.start("path tracing", view.camera.width as u64 * share_rows);
        let (image, stats) = self.with_medium(|medium| {
            let tracer = PathTracer {
                medium,
                coefficients: scene.coefficients,
                render_coefficients: Coefficients::new(scene.coefficients.sigma, view.kappa_render),
                phase: scene.phase,
                direct: self.direct_light(self.surfaces.as_deref()),
                surfaces: self.surfaces.as_deref(),
                sky: crate::light::sky_radiance(&scene.lights),
                offset: scene.surface_offset(),
            };
            // The reference takes every sample of every pixel.
            let settings = RenderSettings {
                adaptive: None,
                rows,
                ..view.settings()
            };
            tracer.render(&view.camera, &settings, &|n| {
                progress.advance(n);
                !progress.cancelled()
            })
        });
        progress.finish();
        if stats.stopped {
            return Err(stopped());
        }
        report.timings.pass2 = stats.seconds;
        report.pass2 = stats;
        self.finish_report(&mut report, 0.0);
        Ok(PathTraced {
            image,
            report,
            display: view.display,
            legend: self.legend(view),
        })
    }

    /// The legend a view asks for: the array's name over the scene's transfer.
    pub fn legend(&self, view: &View) -> Option<Legend> {
        view.legend.then(|| Legend {
            title: self.field.summary().array,
            transfer: self.scene.transfer.clone(),
        })
    }

    /// The view's own entries in the report's scene.
    fn note_view(&self, report: &mut RunReport, view: &View) {
        view.write_into(&mut report.scene);
    }

    /// What a run's report ends with: the tet BVH (built, if at all, by the first point
    /// location that needed it), the sub-mesh's memory, peak memory and the total time.
    fn finish_report(&self, report: &mut RunReport, illumination_seconds: f64) {
        if let MediumData::Mesh { mesh, occupied } = &self.medium {
            let index = occupied.as_ref().map_or(&*mesh.index, |o| &o.index);
            if let Some(o) = occupied {
                report.memory.empty_space_skipping = o.mesh.memory_bytes() + o.index.memory_bytes();
            }
            report.timings.tet_bvh = index
                .locator
                .bvh_build_time()
                .map_or(0.0, |t| t.as_secs_f64());
            if !index.locator.bvh_built() {
                report.left_out.push(
                    "tet BVH: not built (every walk started outside the bounds of the nodes tets use, or in a known tet)".into(),
                );
            }
        }
        report.memory.peak_resident = peak_memory_bytes();
        report.timings.total = report.timings.load
            + report.timings.index
            + self.prepare_seconds
            + illumination_seconds
            + report.timings.pass2;
    }
}

fn stopped() -> Error {
    Error::Stopped("the render was cancelled before its end".into())
}

/// Refuses a part that is none (index at or past its count).
fn check_part(part: Part) -> Result<()> {
    if part.is_valid() {
        Ok(())
    } else {
        Err(Error::Usage(format!(
            "part {} of {}: not a part (parts are 1 to N)",
            part.index.saturating_add(1),
            part.count
        )))
    }
}

fn not_illuminated() -> Error {
    Error::Usage("no illumination: call illuminate or use_illumination before render".into())
}

/// The size of the surfaces' store cells: the optical grid's finest.
fn store_cell_size(scene: &Scene) -> f64 {
    scene.grid.cell_size().min_element()
}

/// Where an illumination's node shadows come from: read with it (where it has them), else
/// traced, by this process alone or shared with the processes `together`.
struct ShadowSource<'a> {
    saved: Option<NodeShadows>,
    together: Option<&'a dyn Together>,
}

/// What one pass 1 runs: the medium and scene, the part of its chunks, and the processes
/// that add their parts' sums, if any.
struct Pass1<'a> {
    medium: &'a dyn Medium,
    scene: &'a Scene,
    channels: usize,
    sphere: SceneSphere,
    part: Part,
    together: Option<&'a dyn Together>,
}

/// Pass 1 (`part`'s block of its chunks, added `together`) into the optical voxels' store (and the
/// surfaces' store), noting its statistics; with its exact sums.
fn run_pass1(
    pass1: Pass1,
    surfaces: Option<(&Surfaces, &mut SurfaceStore)>,
    progress: &dyn Progress,
    report: &mut RunReport,
) -> Result<(Illumination, PhotonSums)> {
    let Pass1 {
        medium,
        scene,
        channels,
        sphere,
        part,
        together,
    } = pass1;
    let t = Instant::now();
    let (integrals, lines) = scene.grid.density_integrals(medium, channels);
    let sigma_s_volume: Vec<f64> = integrals
        .iter()
        .map(|i| scene.coefficients.sigma * i)
        .collect();
    report.timings.density_integrals = t.elapsed().as_secs_f64();
    report.optical.density_lines = lines;

    progress.start("pass 1: photons", part_photons(part, scene.rays));
    let pass = crate::pass::energize::Energize {
        sphere,
        channels,
        surfaces: surfaces.as_ref().map(|(s, store)| (*s, &**store)),
        ..scene.pass1(medium)
    };
    let (mut sums, stats) = pass.run_part(part, &|n| {
        progress.advance(n);
        !progress.cancelled()
    });
    progress.finish();
    if stats.stopped {
        return Err(stopped());
    }
    let adding = Instant::now();
    if let Some(together) = together {
        sums.add_together(together);
    }
    // The statistics of what was added (this part's where nothing was), the adding timed
    // with the photons.
    let seconds = stats.seconds + adding.elapsed().as_secs_f64();
    let stats = sums.statistics(seconds, stats.light_power);
    let deposits = sums.deposits();
    if let Some((_, store)) = surfaces {
        store.deposit(&deposits.surface);
    }
    report.timings.pass1 = stats.seconds;
    report.energy = stats.energy;
    report.pass1 = Some(stats);

    let t = Instant::now();
    let matrix = scene.bins.phase_matrix(&scene.phase, 3);
    let illumination = Illumination::new(
        scene.grid,
        scene.bins,
        channels,
        deposits.power,
        sigma_s_volume,
        &matrix,
    );
    report.timings.radiance_conversion = t.elapsed().as_secs_f64();
    Ok((illumination, sums))
}

/// The surfaces a spec names (OBJ, glTF), with its reflectance; None where it names none.
pub fn load_surfaces(spec: &crate::scene::SceneSpec) -> Result<Option<Arc<Surfaces>>> {
    match spec.surfaces.as_deref() {
        Some(paths) if !paths.is_empty() => {
            let mut meshes = crate::io::read_surfaces(paths)?;
            if let Some(r) = spec.reflectance {
                meshes.override_reflectance(r.rgb());
            }
            Ok(Some(Arc::new(Surfaces::new(meshes))))
        }
        _ => Ok(None),
    }
}

/// The bounding sphere of `bounds`, or None where they are empty.
fn sphere_around(bounds: &crate::geometry::Bounds) -> Option<SceneSphere> {
    (!bounds.is_empty()).then(|| SceneSphere {
        center: bounds.center(),
        radius: 0.5 * bounds.diagonal().length() * (1.0 + 1e-9) + f64::MIN_POSITIVE,
    })
}

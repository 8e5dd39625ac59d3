//! The two-pass method end to end for a loaded field and a resolved scene: S_j, pass 1, the
//! phase-matrix conversion, pass 2; leaving out what the scene does not need, and reporting
//! what it did.

use std::time::Instant;

use super::direct::DirectLight;
use super::energize::{Deposits, Energize, EnergizeStats, EnergyBalance};
use super::illumination::{Illumination, IlluminationHeader};
use super::node_shadows::NodeShadows;
use super::pathtrace::PathTracer;
use super::render::{Gather, Image, RenderStats, SurfaceShading, render};
use crate::accel::MeshIndex;
use crate::field::NodalField;
use crate::io::FieldMesh;
use crate::light::SceneSphere;
use crate::mesh::TetMesh;
use crate::optics::medium::{Medium, TetMedium, occupied_submesh};
use crate::report::{RunReport, SurfaceReport};
use crate::scene::Scene;
use crate::surface::Surfaces;
use crate::surface::store::SurfaceStore;

/// Progress display for long stages (a bar on stderr in the binary, nothing in tests).
pub trait Progress: Sync {
    fn start(&self, stage: &str, total: u64);
    fn advance(&self, n: u64);
    fn finish(&self);
}

/// No progress display.
pub struct Silent;

impl Progress for Silent {
    fn start(&self, _: &str, _: u64) {}
    fn advance(&self, _: u64) {}
    fn finish(&self) {}
}

pub struct TwoPassResult {
    pub image: Image,
    pub illumination: Option<Illumination>,
    pub report: RunReport,
    /// Why no pass 1 ran, where none did and no illumination was given.
    pub pass1_skipped: Option<&'static str>,
}

/// What a saved illumination for this scene, field and surfaces must match.
pub fn illumination_header(
    medium: &dyn Medium,
    scene: &Scene,
    surfaces: Option<&Surfaces>,
) -> IlluminationHeader {
    IlluminationHeader {
        meshhaze_version: env!("CARGO_PKG_VERSION").into(),
        medium: format!("{:016x}", medium.fingerprint()),
        sigma: scene.coefficients.sigma,
        kappa: scene.coefficients.kappa,
        phase: scene.spec.phase.clone().unwrap_or_default(),
        lights: scene.lights.clone(),
        grid: scene.grid,
        bins: scene.bins,
        rays: scene.rays,
        estimator: scene.estimator.name().into(),
        seed: scene.seed,
        surfaces: surfaces.map_or_else(String::new, |s| format!("{:016x}", s.meshes.fingerprint())),
        surface_cells: surfaces.map_or(0, |s| {
            SurfaceStore::cell_count(s, store_cell_size(scene)) as u64
        }),
    }
}

/// The size of the surfaces' store cells: the optical grid's finest.
fn store_cell_size(scene: &Scene) -> f64 {
    scene.grid.cell_size().min_element()
}

/// The medium both methods walk, and the run's report begun: over the sub-mesh of non-empty
/// tets when some are empty (built into `storage` and noted in the report, with its time),
/// else over the mesh itself.
fn walked_medium<'a>(
    loaded: &'a FieldMesh,
    index: &'a MeshIndex,
    scene: &Scene,
    storage: &'a mut Option<(TetMesh, MeshIndex, NodalField)>,
) -> (TetMedium<'a>, RunReport) {
    let mut report = RunReport::new(loaded, scene);
    report.memory.mesh = loaded.mesh.memory_bytes();
    let start = Instant::now();
    *storage =
        occupied_submesh(&loaded.mesh, &loaded.field, &scene.transfer).map(|(mesh, field)| {
            let index = MeshIndex::build_deferred(&mesh);
            (mesh, index, field)
        });
    let stored: &'a Option<(TetMesh, MeshIndex, NodalField)> = storage;
    let (mesh, index, field) = match stored {
        Some((mesh, own, field)) => {
            report.left_out.push(format!(
                "empty tets: {} of {} have density 0 everywhere; rays jump over them",
                loaded.mesh.tet_count() - mesh.tet_count(),
                loaded.mesh.tet_count()
            ));
            // Its memory is reported by `note_index` after the run, with its tet BVH if built.
            (mesh, own, field)
        }
        None => (&loaded.mesh, index, &loaded.field),
    };
    report.timings.empty_space_skipping = start.elapsed().as_secs_f64();
    (TetMedium::new(mesh, field, index, scene.transfer), report)
}

/// The reference path tracer (`--method pathtrace`) on the same scene.
pub fn run_pathtrace(
    loaded: &FieldMesh,
    index: &MeshIndex,
    scene: &Scene,
    surfaces: Option<&Surfaces>,
    progress: &dyn Progress,
) -> TwoPassResult {
    let start = Instant::now();
    let mut skip = None;
    let (medium, report) = walked_medium(loaded, index, scene, &mut skip);
    let mut result = pathtrace_medium(&medium, scene, surfaces, progress, report, start);
    note_index(loaded, &medium, &mut result.report);
    result
}

/// What the walked mesh's index came to: the tet BVH's build time and, for a sub-mesh, its
/// memory, where a point location built it, and a note where none did (see
/// [`MeshIndex::build_deferred`]).
fn note_index(loaded: &FieldMesh, medium: &TetMedium, report: &mut RunReport) {
    let (mesh, index) = (medium.mesh(), medium.index());
    if !std::ptr::eq(mesh, &loaded.mesh) {
        report.memory.empty_space_skipping = mesh.memory_bytes() + index.memory_bytes();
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

/// The path tracer through any medium; `report` and `start` carry what came before.
pub fn pathtrace_medium(
    medium: &dyn Medium,
    scene: &Scene,
    surfaces: Option<&Surfaces>,
    progress: &dyn Progress,
    mut report: RunReport,
    start: Instant,
) -> TwoPassResult {
    let sky = crate::light::sky_radiance(&scene.lights);
    let tracer = PathTracer {
        medium,
        coefficients: scene.coefficients,
        render_coefficients: scene.render_coefficients,
        phase: scene.phase,
        direct: DirectLight {
            lights: &scene.lights,
            surfaces,
            sigma_t: scene.coefficients.sigma_t(),
        },
        surfaces,
        sky,
        offset: scene.surface_offset(),
    };
    report
        .left_out
        .push("pass 1 and the optical voxels: the path tracer needs neither".into());
    progress.start(
        "path tracing",
        (scene.camera.width * scene.camera.height) as u64,
    );
    let (image, stats) = tracer.render(&scene.camera, &scene.render, &|n| progress.advance(n));
    progress.finish();
    report.timings.pass2 = stats.seconds;
    report.pass2 = stats;
    report.timings.total = start.elapsed().as_secs_f64();
    TwoPassResult {
        image,
        illumination: None,
        report,
        pass1_skipped: Some("the path tracer has no pass 1"),
    }
}

/// Pass 1 (if the scene needs it and no saved illumination is given) and pass 2.
pub fn run(
    loaded: &FieldMesh,
    index: &MeshIndex,
    scene: &Scene,
    saved: Option<Illumination>,
    surfaces: Option<&Surfaces>,
    progress: &dyn Progress,
) -> TwoPassResult {
    let start = Instant::now();
    let mut skip = None;
    let (medium, report) = walked_medium(loaded, index, scene, &mut skip);
    // Without surfaces only the non-empty tets can scatter: aim the photons at them.
    let walked = medium.mesh();
    let sphere = if surfaces.is_none() && walked.tet_count() < loaded.mesh.tet_count() {
        occupied_sphere(walked).unwrap_or(scene.sphere)
    } else {
        scene.sphere
    };
    let mut result = run_medium(
        &medium, scene, sphere, saved, surfaces, progress, report, start,
    );
    note_index(loaded, &medium, &mut result.report);
    result
}

/// The two passes through any medium, with photons aimed at `sphere`; `report` and `start`
/// carry what came before.
#[allow(clippy::too_many_arguments)]
pub fn run_medium(
    medium: &dyn Medium,
    scene: &Scene,
    sphere: SceneSphere,
    saved: Option<Illumination>,
    surfaces: Option<&Surfaces>,
    progress: &dyn Progress,
    mut report: RunReport,
    start: Instant,
) -> TwoPassResult {
    let offset = scene.surface_offset();
    let mut store = surfaces.map(|s| {
        let store = SurfaceStore::new(s, store_cell_size(scene));
        report.surfaces = Some(SurfaceReport {
            triangles: s.meshes.triangles.len(),
            parts: s
                .meshes
                .parts
                .iter()
                .map(|p| format!("{} ({} triangles, {:.4} m^2)", p.name, p.triangles, p.area))
                .collect(),
            bvh_build_seconds: s.build_time.as_secs_f64(),
            store_cells: store.cells(),
            store_cell_size: store.cell_size,
        });
        report.memory.surfaces = s.memory_bytes() + store.memory_bytes();
        store
    });
    if sphere != scene.sphere {
        report.left_out.push(format!(
            "photons outside the haze: lights aim at the sphere around the non-empty tets (radius {:.4} m instead of {:.4} m)",
            sphere.radius, scene.sphere.radius
        ));
    }
    let light_power: f64 = scene.lights.iter().map(|l| l.power(sphere)).sum();

    let pass1_skipped = if saved.is_some() {
        None
    } else if scene.coefficients.sigma == 0.0 && surfaces.is_none() {
        Some("sigma = 0 and no surfaces, nothing scatters")
    } else if light_power == 0.0 || scene.rays == 0 {
        Some("no light power (or --rays 0)")
    } else {
        None
    };
    if let Some(why) = pass1_skipped {
        report.left_out.push(format!("pass 1: {why}"));
    }
    let mut illumination = if let Some(mut saved) = saved {
        report
            .left_out
            .push("pass 1: illumination read from a file".into());
        if let Some(power) = saved.surface_power.take() {
            // A file whose header matched these surfaces has their store's cells.
            let values = power.len();
            store = store.map(|empty| match empty.with_power(power) {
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
        Some(saved)
    } else if pass1_skipped.is_some() {
        None
    } else {
        Some(energize(
            medium,
            scene,
            sphere,
            surfaces.zip(store.as_mut()),
            progress,
            &mut report,
        ))
    };
    if scene.bins.count() == 1 {
        report
            .left_out
            .push("direction bins: one bin (isotropic phase function)".into());
    }

    // Direct single scattering from suns and lamps: one shadow ray per node and light
    // (read with a saved illumination when it holds them).
    let saved_shadows = illumination
        .as_mut()
        .and_then(|i| i.shadows.take())
        .filter(|s| {
            let nodes = medium.node_sites().len();
            s.optical_depths().all(|(_, d)| d.len() == nodes)
        });
    let shadows = if scene.render_coefficients.sigma == 0.0 {
        None
    } else if let Some(shadows) = saved_shadows {
        report
            .left_out
            .push("node shadows: read with the illumination".into());
        report.memory.node_shadows = shadows.memory_bytes();
        Some(shadows)
    } else {
        let t = Instant::now();
        let shadows = NodeShadows::build(
            medium,
            &DirectLight {
                lights: &scene.lights,
                surfaces,
                sigma_t: scene.coefficients.sigma_t(),
            },
        );
        report.timings.node_shadows = t.elapsed().as_secs_f64();
        report.memory.node_shadows = shadows.memory_bytes();
        report.shadow_rays = shadows.shadow_rays;
        (!shadows.is_empty()).then_some(shadows)
    };
    if shadows.is_none() {
        report
            .left_out
            .push("direct single scattering: no sun or lamp, or sigma = 0".into());
    }

    let pixels = (scene.camera.width * scene.camera.height) as u64;
    progress.start("pass 2: render", pixels);
    let shading = surfaces.map(|surfaces| SurfaceShading {
        surfaces,
        store: store.as_ref(),
        direct: DirectLight {
            lights: &scene.lights,
            surfaces: Some(surfaces),
            sigma_t: scene.coefficients.sigma_t(),
        },
        offset,
    });
    let gather = Gather {
        store: illumination.as_ref(),
        direct: shadows.as_ref().map(|s| (s, scene.phase)),
    };
    let (image, stats): (Image, RenderStats) = render(
        medium,
        scene.render_coefficients,
        gather,
        shading.as_ref(),
        &scene.camera,
        &scene.render,
        &|n| progress.advance(n),
    );
    progress.finish();
    report.timings.pass2 = stats.seconds;
    report.pass2 = stats;
    report.memory.illumination = illumination.as_ref().map_or(0, Illumination::memory_bytes);
    // Kept with the illumination, so a saved pass 1 carries them.
    if let Some(illumination) = illumination.as_mut() {
        illumination.shadows = shadows;
        illumination.surface_power = store.map(SurfaceStore::into_power);
    }
    report.timings.total = start.elapsed().as_secs_f64();
    TwoPassResult {
        image,
        illumination,
        report,
        pass1_skipped,
    }
}

fn energize(
    medium: &dyn Medium,
    scene: &Scene,
    sphere: SceneSphere,
    surfaces: Option<(&Surfaces, &mut SurfaceStore)>,
    progress: &dyn Progress,
    report: &mut RunReport,
) -> Illumination {
    let t = Instant::now();
    let (integrals, lines) = scene.grid.density_integrals(medium);
    let sigma_s_volume: Vec<f64> = integrals
        .iter()
        .map(|i| scene.coefficients.sigma * i)
        .collect();
    report.timings.density_integrals = t.elapsed().as_secs_f64();
    report.optical.density_lines = lines;

    progress.start("pass 1: photons", scene.rays);
    let pass = Energize {
        sphere,
        surfaces: surfaces.as_ref().map(|(s, store)| (*s, &**store)),
        ..Energize::for_scene(medium, scene)
    };
    let (deposits, stats): (Deposits, EnergizeStats) = pass.run(&|n| progress.advance(n));
    let power = deposits.power;
    if let Some((_, store)) = surfaces {
        store.deposit(deposits.surface);
    }
    progress.finish();
    report.timings.pass1 = stats.seconds;
    report.energy = stats.energy;
    report.pass1 = Some(stats);

    let t = Instant::now();
    let matrix = scene.bins.phase_matrix(&scene.phase, 3);
    let illumination = Illumination::new(scene.grid, scene.bins, power, sigma_s_volume, &matrix);
    report.timings.radiance_conversion = t.elapsed().as_secs_f64();
    illumination
}

/// The bounding sphere of the nodes of a mesh's tets, or None for a mesh without tets.
fn occupied_sphere(mesh: &TetMesh) -> Option<SceneSphere> {
    let bounds = crate::geometry::Bounds::from_points(
        mesh.tets().flatten().map(|n| &mesh.nodes()[n as usize]),
    );
    (!bounds.is_empty()).then(|| SceneSphere {
        center: bounds.center(),
        radius: 0.5 * bounds.diagonal().length() * (1.0 + 1e-9) + f64::MIN_POSITIVE,
    })
}

/// The energy balance's residual relative to the emitted power.
pub fn balance_residual(energy: &EnergyBalance) -> f64 {
    let out = energy.absorbed_medium + energy.absorbed_surfaces + energy.escaped + energy.truncated;
    if energy.emitted > 0.0 {
        (energy.emitted - out).abs() / energy.emitted
    } else {
        0.0
    }
}

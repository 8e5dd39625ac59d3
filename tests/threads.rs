//! The same bytes at any thread count: every method (two-pass with and without surfaces, the
//! path tracer) on every medium (tet mesh, voxel grid with either interpolation), scattered
//! samples to tets (3D Delaunay and layers), resampling and the mesh-versus-grid comparison,
//! each run on pools of 1, 2, 3 and 8 threads and compared bit for bit (timings aside).

mod common;

use std::sync::Arc;

use common::Lattice;
use glam::DVec3;
use meshhaze::field::resample::resample;
use meshhaze::io::{GridFile, LoadTimes, read_surfaces};
use meshhaze::optics::grid_medium::GridInterpolation;
use meshhaze::renderer::{Field, Renderer, Silent};
use meshhaze::scatter::{self, Arrangement, ScatterOptions};
use meshhaze::scene::{Method, Scene, SceneSpec};
use meshhaze::surface::Surfaces;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

const THREADS: [usize; 4] = [1, 2, 3, 8];

/// `f` on a pool of `n` threads.
fn on_threads<R: Send>(n: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
        .install(f)
}

/// `run` at every thread count gives what it gives on one thread.
fn same_at_every_count<R: PartialEq + std::fmt::Debug + Send>(
    what: &str,
    run: impl Fn() -> R + Sync,
) {
    let one = on_threads(1, &run);
    for n in THREADS {
        assert!(
            on_threads(n, &run) == one,
            "{what}: {n} threads differ from 1"
        );
    }
}

fn bits(pixels: &[f32]) -> Vec<u32> {
    pixels.iter().map(|p| p.to_bits()).collect()
}

/// A ball of haze in the unit box (empty tets around it: the sub-mesh path).
fn ball() -> meshhaze::io::FieldMesh {
    Lattice::new(6, 1.0 / 6.0)
        .jitter(0.15, 5)
        .field(|p| (1.0 - 2.2 * (p - DVec3::splat(0.5)).length()).max(0.0))
}

fn spec() -> SceneSpec {
    SceneSpec {
        sigma: Some(4.0),
        kappa: Some(meshhaze::colour::GreyOrColour::Grey(1.0)),
        rays: Some(40_000),
        size: Some([20, 16]),
        spp: Some(2),
        ..SceneSpec::default()
    }
}

/// The image and the pass-1 store, as bits.
fn two_pass(
    field: &Field,
    surfaces: Option<Arc<Surfaces>>,
    spec: SceneSpec,
) -> (Vec<u32>, Vec<u64>) {
    let scene = Scene::resolve(spec, field, surfaces.as_ref().map(|s| s.bounds())).unwrap();
    let mut renderer = Renderer::new(field.clone(), surfaces, scene).unwrap();
    renderer
        .illuminate(&Silent)
        .expect("pass 1 runs to its end without a cancel");
    let image = renderer
        .render(&renderer.default_view(), &Silent)
        .unwrap()
        .image;
    let store = renderer
        .illumination()
        .map(|i| i.power.iter().map(|p| p.to_bits()).collect())
        .unwrap_or_default();
    (bits(&image.pixels), store)
}

#[test]
fn the_two_pass_method_gives_the_same_bytes_at_any_thread_count() {
    let field = Field::mesh(ball());
    same_at_every_count("two-pass, no surfaces", || two_pass(&field, None, spec()));
    let floor = Arc::new(Surfaces::new(
        read_surfaces(&[std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/floor.obj")])
            .unwrap(),
    ));
    same_at_every_count("two-pass with a floor", || {
        two_pass(&field, Some(Arc::clone(&floor)), spec())
    });
}

#[test]
fn the_path_tracer_gives_the_same_bytes_at_any_thread_count() {
    let field = Field::mesh(ball());
    same_at_every_count("path tracer", || {
        let spec = SceneSpec {
            method: Some(Method::PathTrace),
            ..spec()
        };
        let scene = Scene::resolve(spec, &field, None).unwrap();
        let renderer = Renderer::new(field.clone(), None, scene).unwrap();
        bits(
            &renderer
                .path_trace(&renderer.default_view(), &Silent)
                .unwrap()
                .image
                .pixels,
        )
    });
}

#[test]
fn voxel_grids_resampling_and_the_comparison_give_the_same_bytes_at_any_thread_count() {
    let loaded = ball();
    let mesh = Field::mesh(loaded.clone());
    let Field::Mesh(indexed) = &mesh else {
        unreachable!("a mesh field")
    };
    let grid = || {
        resample(
            &loaded.mesh,
            &loaded.field,
            &indexed.index,
            loaded.mesh.bounds(),
            [9, 8, 7],
            &|_| {},
        )
        .unwrap()
    };
    same_at_every_count("resample", || {
        grid()
            .values()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>()
    });
    let file = GridFile {
        path: loaded.path.clone(),
        grid: grid(),
        arrays: Vec::new(),
        times: LoadTimes::default(),
    };
    let field = Field::grid(file);
    for interpolation in [GridInterpolation::Trilinear, GridInterpolation::Nearest] {
        same_at_every_count(&format!("grid {interpolation:?}"), || {
            two_pass(
                &field,
                None,
                SceneSpec {
                    grid_interpolation: Some(interpolation),
                    ..spec()
                },
            )
        });
    }
    let scene = Scene::resolve(
        SceneSpec {
            rays: Some(10_000),
            ..spec()
        },
        &mesh,
        None,
    )
    .unwrap();
    same_at_every_count("compare", || {
        let comparison =
            meshhaze::study::compare::compare(indexed, &scene, None, &[6, 10], &Silent).unwrap();
        let errors: Vec<[u64; 3]> = comparison
            .rows
            .iter()
            .map(|r| [r.rmse, r.rel_rmse, r.psnr].map(f64::to_bits))
            .collect();
        (errors, bits(&comparison.mesh.pixels))
    });
}

#[test]
fn scattered_samples_become_the_same_tets_at_any_thread_count() {
    let mut rng = StdRng::seed_from_u64(11);
    let volume: Vec<DVec3> = (0..3000)
        .map(|_| DVec3::new(rng.random(), rng.random(), rng.random()))
        .collect();
    let layered: Vec<DVec3> = (0..4)
        .flat_map(|k| {
            let mut rng = StdRng::seed_from_u64(20 + k);
            (0..200).map(move |_| DVec3::new(rng.random(), rng.random(), 0.25 * k as f64))
        })
        .collect();
    for (points, arrangement) in [
        (volume, Arrangement::Volume),
        (layered, Arrangement::Layers),
    ] {
        let values: Vec<f64> = points.iter().map(|p| p.x + 2.0 * p.y - p.z).collect();
        let options = ScatterOptions {
            arrangement,
            ..ScatterOptions::default()
        };
        same_at_every_count(&format!("{arrangement:?}"), || {
            let field = scatter::build(&points, &values, &options).unwrap();
            assert_eq!(field.report.arrangement, arrangement);
            let nodes: Vec<[u64; 3]> = field
                .nodes
                .iter()
                .map(|p| p.to_array().map(f64::to_bits))
                .collect();
            let values: Vec<u64> = field.values.iter().map(|v| v.to_bits()).collect();
            (nodes, field.tets, values)
        });
        // And the render of the tets they became.
        let field = scatter::build(&points, &values, &options).unwrap();
        let loaded = common::field_on(
            meshhaze::mesh::TetMesh::new(field.nodes.clone(), field.tets.clone()).unwrap(),
            |p| p.x + 2.0 * p.y - p.z,
        );
        let mesh = Field::mesh(loaded);
        same_at_every_count(&format!("{arrangement:?} rendered"), || {
            two_pass(
                &mesh,
                None,
                SceneSpec {
                    rays: Some(10_000),
                    ..spec()
                },
            )
        });
    }
}

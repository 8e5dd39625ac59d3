//! How the stages grow with the mesh: orientation + adjacency, BVH build, point location,
//! the walk, and the two passes on jittered Kuhn lattices of about 10k, 100k, 1M and 10M tets
//! (the benchmark field's box, generated here, never committed). Throughputs are per tet for
//! the builds, per query and per tet crossing for the queries, per photon for pass 1 and per
//! camera ray for pass 2: a build that grows as n log n shows a slowly falling throughput, a
//! query that grows as log n a nearly flat one. The passes run BENCHMARK.md's scene without
//! its floor (the dipole's |E| at the nodes, rho = clamp(v / 60, 0, 1), sigma 8, kappa 2,
//! Henyey-Greenstein 0.6, its sun and camera): pass 1 with 20,000 photons, pass 2 at 128x128
//! from that pass 1 and the node shadows (built once, outside the measurement).
//! Run: `cargo bench --bench scaling` (several minutes; the 10M lattice needs ~3 GB).

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use meshhaze::accel::{MeshIndex, TetWalker};
use meshhaze::io::FieldMesh;
use meshhaze::light::Light;
use meshhaze::mesh::TetMesh;
use meshhaze::optics::medium::TetMedium;
use meshhaze::pass::energize::Energize;
use meshhaze::pass::node_shadows::NodeShadows;
use meshhaze::scene::{Scene, SceneSpec};
use rand::SeedableRng;
use rand::rngs::StdRng;

fn scaling(c: &mut Criterion) {
    for cubes in [12usize, 26, 55, 119] {
        let (nodes, tets) = common::Lattice::new(cubes, 2.0 / cubes as f64)
            .jitter(0.15, 1)
            .offset(DVec3::splat(-1.0))
            .build();
        let n = tets.len();
        let values: Vec<f64> = nodes.iter().map(|p| p.length()).collect();
        let mut group = c.benchmark_group("scaling");
        group
            .sample_size(10)
            .measurement_time(Duration::from_secs(6));
        group.throughput(Throughput::Elements(n as u64));
        group.bench_function(BenchmarkId::new("orientation_and_adjacency", n), |b| {
            b.iter(|| black_box(TetMesh::new(nodes.clone(), tets.clone()).unwrap()))
        });
        let mesh = TetMesh::new(nodes.clone(), tets.clone()).unwrap();
        group.bench_function(BenchmarkId::new("bvh_build", n), |b| {
            b.iter(|| black_box(MeshIndex::build(&mesh)))
        });
        let index = MeshIndex::build(&mesh);
        let bounds = mesh.bounds();
        let mut rng = StdRng::seed_from_u64(7);
        let points: Vec<DVec3> = (0..50_000)
            .map(|_| common::random_point_in(&mut rng, &bounds))
            .collect();
        group.throughput(Throughput::Elements(points.len() as u64));
        group.bench_function(BenchmarkId::new("point_location", n), |b| {
            b.iter(|| {
                points
                    .iter()
                    .filter(|&&p| index.locate(&mesh, p).is_some())
                    .count()
            })
        });
        group.bench_function(BenchmarkId::new("point_location_interleaved", n), |b| {
            b.iter(|| {
                index
                    .locate_many(&mesh, &points)
                    .iter()
                    .filter(|t| t.is_some())
                    .count()
            })
        });
        let rays = common::camera_like_rays(&mut rng, &bounds, 500);
        let walker = TetWalker::new(&mesh, &values, &index);
        let crossings = common::tet_crossings(&walker, &rays);
        group.throughput(Throughput::Elements(crossings));
        group.bench_function(BenchmarkId::new("walk_tet_crossings", n), |b| {
            b.iter(|| common::walk_all(&walker, &rays))
        });
        group.finish();
        println!(
            "{n} tets: {:.1} B/tet mesh + adjacency, {:.1} B/tet BVHs",
            mesh.memory_bytes() as f64 / n as f64,
            index.memory_bytes() as f64 / n as f64
        );
        drop(index);
        passes(c, common::field_on(mesh, common::dipole), n);
    }
}

/// Pass 1 and pass 2 of BENCHMARK.md's scene (without its floor) on a field of n tets.
fn passes(c: &mut Criterion, loaded: FieldMesh, n: usize) {
    let spec = SceneSpec {
        range: Some([0.0, 60.0]),
        sigma: Some(8.0),
        kappa: Some(meshhaze::colour::GreyOrColour::Grey(2.0)),
        kappa_render: Some(meshhaze::colour::GreyOrColour::Grey(2.0)),
        phase: Some("hg:0.6".parse().unwrap()),
        lights: Some(vec![Light::Sun {
            direction: [-0.4, -0.3, -1.0],
            irradiance: 1.0,
            color: meshhaze::colour::Rgb::WHITE,
        }]),
        rays: Some(20_000),
        camera_position: Some([0.0, -4.5, 1.2]),
        focal_point: Some([0.0, 0.0, -0.2]),
        view_up: Some([0.0, 0.0, 1.0]),
        view_angle: Some(35.0),
        size: Some([128, 128]),
        ..Default::default()
    };
    let scene = Scene::resolve(spec, &loaded, None).unwrap();
    let index = MeshIndex::build(&loaded.mesh);
    let medium = TetMedium::new(&loaded.mesh, &loaded.field, &index, scene.transfer.clone());
    let pass1 = Energize {
        seed: 1,
        ..scene.pass1(&medium)
    };
    let mut group = c.benchmark_group("scaling_passes");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(8));
    group.throughput(Throughput::Elements(scene.rays));
    group.bench_function(BenchmarkId::new("pass1_photons", n), |b| {
        b.iter(|| pass1.run(&|_| true))
    });
    let (deposits, stats) = pass1.run(&|_| true);
    let illumination = common::illumination_from(&medium, &scene, deposits.power);
    let shadows = NodeShadows::build(&medium, &common::direct_light(&scene));
    group.throughput(Throughput::Elements(
        (scene.camera.width * scene.camera.height) as u64,
    ));
    group.bench_function(BenchmarkId::new("pass2_camera_rays", n), |b| {
        b.iter(|| common::render_from(&medium, &scene, &illumination, &shadows))
    });
    group.finish();
    println!(
        "{n} tets: pass 1 {} interceptions of {} photons ({:.0} interceptions/s), {} node shadow rays",
        stats.interceptions,
        stats.photons,
        stats.interceptions as f64 / stats.seconds,
        shadows.shadow_rays
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = scaling
}
criterion_main!(benches);

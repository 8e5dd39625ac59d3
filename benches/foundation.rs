//! Foundation stages on the benchmark field (BENCHMARK.md: the dipole |E| on the box
//! [-1, 1]^3) sampled on a jittered Kuhn lattice of ~1M tets (55^3 cubes x 6 = 998,250):
//! load of the binary legacy VTK file, orientation + adjacency, BVH build, point location,
//! and the ray walk. Run: `cargo bench --bench foundation`. Fixed seeds.

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use meshhaze::accel::{MeshIndex, TetWalker};
use meshhaze::camera::Camera;
use meshhaze::io::{ArraySpec, FieldMesh, vtk_legacy};
use meshhaze::mesh::TetMesh;
use rand::SeedableRng;
use rand::rngs::StdRng;

fn bench_mesh() -> (Vec<DVec3>, Vec<[u32; 4]>, Vec<f64>) {
    let lattice = common::Lattice::new(55, 2.0 / 55.0)
        .jitter(0.15, 1)
        .offset(DVec3::splat(-1.0));
    let (nodes, tets) = lattice.build();
    let values = nodes.iter().map(|&p| common::dipole(p)).collect();
    (nodes, tets, values)
}

fn bench_file(nodes: &[DVec3], tets: &[[u32; 4]], values: &[f64]) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/bench-data");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("dipole_lattice_1m.vtk");
    vtk_legacy::write(&path, nodes, tets, &[("E_magnitude", values)]).unwrap();
    path
}

fn foundation(c: &mut Criterion) {
    let (nodes, tets, values) = bench_mesh();
    let path = bench_file(&nodes, &tets, &values);
    let n_tets = tets.len() as u64;

    let mut group = c.benchmark_group("stages_1m_tets");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(8));
    group.throughput(Throughput::Elements(n_tets));
    group.bench_function("load_binary_vtk", |b| {
        b.iter(|| black_box(FieldMesh::load(&path, &ArraySpec::default()).unwrap()))
    });
    group.bench_function("orientation_and_adjacency", |b| {
        b.iter(|| black_box(TetMesh::new(nodes.clone(), tets.clone()).unwrap()))
    });
    // The queries run on the mesh as meshhaze loads it: renumbered along a Hilbert curve.
    let loaded = FieldMesh::load(&path, &ArraySpec::default()).unwrap();
    let (mesh, values) = (&loaded.mesh, loaded.field.values());
    group.bench_function("bvh_build", |b| {
        b.iter(|| black_box(MeshIndex::build(mesh)))
    });
    group.finish();

    let index = MeshIndex::build(mesh);
    let bounds = mesh.bounds();
    let mut rng = StdRng::seed_from_u64(7);
    let points: Vec<DVec3> = (0..100_000)
        .map(|_| common::random_point_in(&mut rng, &bounds))
        .collect();
    let mut group = c.benchmark_group("queries_1m_tets");
    group.throughput(Throughput::Elements(points.len() as u64));
    group.bench_function("point_location", |b| {
        b.iter(|| {
            points
                .iter()
                .filter(|&&p| index.locate(mesh, p).is_some())
                .count()
        })
    });
    group.bench_function("point_location_interleaved", |b| {
        b.iter(|| {
            index
                .locate_many(mesh, &points)
                .iter()
                .filter(|t| t.is_some())
                .count()
        })
    });

    // Camera-like rays from outside through the box: count tet crossings per run.
    let rays = common::camera_like_rays(&mut rng, &bounds, 2_000);
    let walker = TetWalker::new(mesh, values, &index);
    let crossings = common::tet_crossings(&walker, &rays);
    group.throughput(Throughput::Elements(crossings));
    group.bench_function("walk_tet_crossings", |b| {
        b.iter(|| common::walk_all(&walker, &rays))
    });
    group.finish();

    // The rays pass 2 walks: BENCHMARK.md's camera, 256x256 pixel centres in row order, so
    // that one ray's tets are in cache for the next (the rays above are scattered).
    let camera = Camera {
        position: [0.0, -4.5, 1.2],
        focal_point: [0.0, 0.0, -0.2],
        view_up: [0.0, 0.0, 1.0],
        view_angle: 35.0,
        parallel_scale: None,
        width: 256,
        height: 256,
    };
    let camera_rays: Vec<_> = (0..camera.height)
        .flat_map(|y| (0..camera.width).map(move |x| (x, y)))
        .map(|(x, y)| camera.ray(x as f64 + 0.5, y as f64 + 0.5))
        .collect();
    let camera_crossings = common::tet_crossings(&walker, &camera_rays);
    let mut group = c.benchmark_group("camera_rows_1m_tets");
    group.sample_size(10);
    group.throughput(Throughput::Elements(camera_crossings));
    group.bench_function("walk_tet_crossings", |b| {
        b.iter(|| common::walk_all(&walker, &camera_rays))
    });
    group.finish();

    let per_tet = |bytes: usize| bytes as f64 / n_tets as f64;
    println!(
        "memory per tet: mesh + adjacency {:.1} B, BVHs {:.1} B, field {:.1} B; {} crossings for {} rays, {} for {} camera rays",
        per_tet(mesh.memory_bytes()),
        per_tet(index.memory_bytes()),
        per_tet(values.len() * 8),
        crossings,
        rays.len(),
        camera_crossings,
        camera_rays.len()
    );
}

criterion_group! {
    name = benches;
    // No HTML plots: plotters is built with embedded fonts only (ab_glyph), and criterion's
    // plots look for a system font.
    config = Criterion::default().without_plots();
    targets = foundation
}
criterion_main!(benches);

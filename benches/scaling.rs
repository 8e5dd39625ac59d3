//! How the foundation stages grow with the mesh: orientation + adjacency, BVH build, point
//! location and the walk on jittered Kuhn lattices of about 10k, 100k, 1M and 10M tets (the
//! benchmark field's box, generated here, never committed). Throughputs are per tet for
//! the builds, per query and per tet crossing for the queries: a build that grows as
//! n log n shows a slowly falling throughput, a query that grows as log n a nearly flat one.
//! Run: `cargo bench --bench scaling` (several minutes; the 10M lattice needs ~3 GB).

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use meshhaze::accel::{MeshIndex, TetWalker};
use meshhaze::mesh::TetMesh;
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
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = scaling
}
criterion_main!(benches);

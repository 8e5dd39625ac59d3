//! Scattered samples to cells: the 3D Delaunay tetrahedralisation of uniform random points
//! (10k, 100k, 1M) and of a 100^3 lattice (1M points, every cube's 8 corners cospherical),
//! and the spade slab of 1M points on a plane. Run: `cargo bench --bench scatter`. Fixed
//! seeds; sample size 10 (a 1M run takes seconds).

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use meshhaze::scatter::delaunay::tetrahedralize;
use meshhaze::scatter::{self, Arrangement, ScatterOptions};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn uniform(n: usize) -> Vec<DVec3> {
    let mut rng = StdRng::seed_from_u64(1);
    (0..n)
        .map(|_| DVec3::new(rng.random(), rng.random(), rng.random()))
        .collect()
}

fn lattice(m: usize) -> Vec<DVec3> {
    (0..m * m * m)
        .map(|i| DVec3::new((i % m) as f64, (i / m % m) as f64, (i / m / m) as f64))
        .collect()
}

fn delaunay(c: &mut Criterion) {
    let mut group = c.benchmark_group("delaunay");
    group.sample_size(10);
    for n in [10_000usize, 100_000, 1_000_000] {
        let points = uniform(n);
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::new("uniform", n), &points, |b, points| {
            b.iter(|| black_box(tetrahedralize(points).unwrap().tets.len()))
        });
    }
    let points = lattice(100);
    group.throughput(Throughput::Elements(points.len() as u64));
    group.bench_with_input(
        BenchmarkId::new("lattice", points.len()),
        &points,
        |b, points| b.iter(|| black_box(tetrahedralize(points).unwrap().tets.len())),
    );
    group.finish();
}

fn slab(c: &mut Criterion) {
    let mut group = c.benchmark_group("slab");
    group.sample_size(10);
    let n = 1_000_000;
    let points: Vec<DVec3> = uniform(n)
        .into_iter()
        .map(|p| DVec3::new(p.x, p.y, 0.0))
        .collect();
    let values: Vec<f64> = points.iter().map(|p| p.x).collect();
    let options = ScatterOptions {
        arrangement: Arrangement::Slab,
        slab_thickness: Some(0.01),
        ..ScatterOptions::default()
    };
    group.throughput(Throughput::Elements(n as u64));
    group.bench_function(BenchmarkId::new("spade", n), |b| {
        b.iter(|| {
            black_box(
                scatter::build(&points, &values, &options)
                    .unwrap()
                    .tets
                    .len(),
            )
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = delaunay, slab
}
criterion_main!(benches);

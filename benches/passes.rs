//! The two passes on the sample scene of the README (meshes/dipole.vtk, |E| with the window
//! [2, 60], default sun, haze phase, coefficients scaled to the field, empty tets skipped):
//! pass 1 with 100,000 photons, the shadow rays from the nodes, pass 2 at 512x512 with one ray
//! per pixel. Run: `cargo bench --bench passes`.

#[path = "../tests/common/mod.rs"]
mod common;

use std::path::Path;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use meshhaze::accel::MeshIndex;
use meshhaze::io::FieldMesh;
use meshhaze::optics::medium::{TetMedium, occupied_submesh};
use meshhaze::pass::energize::Energize;
use meshhaze::pass::node_shadows::NodeShadows;
use meshhaze::scene::{Scene, SceneSpec};

fn passes(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/dipole.vtk");
    let loaded = FieldMesh::load(&path, &"E_magnitude".parse().unwrap()).unwrap();
    let spec = SceneSpec {
        range: Some([2.0, 60.0]),
        rays: Some(100_000),
        ..Default::default()
    };
    let scene = Scene::resolve(spec, &loaded, None).unwrap();
    // As a run does: walk only the tets that hold haze.
    let (occupied, field) = occupied_submesh(&loaded.mesh, &loaded.field, &scene.transfer)
        .submesh
        .expect("the window 2..60 empties most of the sample's tets");
    let occupied_index = MeshIndex::build(&occupied);
    let medium = TetMedium::new(&occupied, &field, &occupied_index, scene.transfer.clone());
    let pass1 = Energize {
        seed: 1,
        ..scene.pass1(&medium)
    };
    let (deposits, stats) = pass1.run(&|_| true);
    let power = deposits.power;
    println!(
        "pass 1: {} photons, {} interceptions in {:.3} s: {:.0} photons/s, {:.0} interceptions/s",
        stats.photons,
        stats.interceptions,
        stats.seconds,
        stats.photons as f64 / stats.seconds,
        stats.interceptions as f64 / stats.seconds
    );
    let mut group = c.benchmark_group("sample_scene");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    group.throughput(Throughput::Elements(scene.rays));
    group.bench_function("pass1_100k_photons", |b| b.iter(|| pass1.run(&|_| true)));

    let illumination = common::illumination_from(&medium, &scene, power);
    let direct = common::direct_light(&scene);
    let shadows = NodeShadows::build(&medium, &direct);
    group.throughput(Throughput::Elements(shadows.shadow_rays));
    group.bench_function("node_shadows", |b| {
        b.iter(|| NodeShadows::build(&medium, &direct))
    });
    group.throughput(Throughput::Elements(
        (scene.camera.width * scene.camera.height) as u64,
    ));
    group.bench_function("pass2_512x512", |b| {
        b.iter(|| common::render_from(&medium, &scene, &illumination, &shadows))
    });
    group.finish();
}

criterion_group! {
    name = benches;
    // No HTML plots: plotters is built with embedded fonts only (ab_glyph), and criterion's
    // plots look for a system font.
    config = Criterion::default().without_plots();
    targets = passes
}
criterion_main!(benches);

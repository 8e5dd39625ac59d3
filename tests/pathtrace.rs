//! The reference path tracer against closed forms, and the two-pass method against it.

mod common;

use common::Lattice;
use glam::DVec3;
use meshhaze::io::FieldMesh;
use meshhaze::light::Light;
use meshhaze::scene::{Scene, SceneSpec};

fn path_traced(loaded: &FieldMesh, spec: SceneSpec) -> (Scene, Vec<f32>) {
    let scene = Scene::resolve(
        SceneSpec {
            method: Some(meshhaze::scene::Method::PathTrace),
            ..spec
        },
        loaded,
        None,
    )
    .unwrap();
    let result = common::path_trace(loaded, &scene, None);
    (scene, common::grey(&result.image))
}

#[test]
fn pure_absorption_is_exact_and_the_furnace_returns_exactly_one() {
    let lattice = Lattice::new(5, 0.2).jitter(0.15, 11);
    let linear = common::ABSORBING;
    let loaded = lattice.field(|p| linear.value(p));
    let kappa = 2.5;
    let (scene, pixels) = path_traced(
        &loaded,
        common::side_view(
            SceneSpec {
                range: Some([0.2, 1.2]),
                sigma: Some(0.0),
                kappa: Some(meshhaze::colour::GreyOrColour::Grey(kappa)),
                background: Some(meshhaze::colour::GreyOrColour::Grey(1.0)),
                ..Default::default()
            },
            24,
        ),
    );
    let bounds = loaded.mesh.bounds();
    for (i, &pixel) in pixels.iter().enumerate() {
        let expected = common::pure_absorption(&linear, &scene, &bounds, kappa, (i % 24, i / 24))
            .unwrap_or(1.0);
        assert!(
            (f64::from(pixel) - expected).abs() < 1e-5,
            "pixel {i}: {pixel} vs {expected}"
        );
    }
    // Albedo 1 under a sky of radiance 1: the medium vanishes. Forced collisions split each
    // path's 1 into what passes through and what scatters, and roulette ends long paths, so
    // a pixel is 1 on average: within 1 % over the image and 8 % per pixel at 16 spp.
    for phase in ["isotropic", "hg:0.8", "schlick:-0.6"] {
        let spec = SceneSpec {
            sigma: Some(6.0),
            kappa: Some(meshhaze::colour::GreyOrColour::Grey(0.0)),
            phase: Some(phase.parse().unwrap()),
            lights: Some(vec![Light::Sky {
                radiance: 1.0,
                color: meshhaze::colour::Rgb::WHITE,
            }]),
            spp: Some(16),
            ..Default::default()
        };
        let (_, pixels) = path_traced(&loaded, common::side_view(spec, 16));
        let mean = pixels.iter().map(|&p| f64::from(p)).sum::<f64>() / pixels.len() as f64;
        assert!((mean - 1.0).abs() < 0.01, "{phase}: mean {mean}");
        assert!(
            pixels.iter().all(|&p| (p - 1.0).abs() < 0.08),
            "{phase}: {:?}",
            pixels
                .iter()
                .fold((f32::MAX, f32::MIN), |(a, b), &p| (a.min(p), b.max(p)))
        );
    }
}

#[test]
fn a_thin_box_under_a_sun_matches_single_scattering() {
    let loaded = Lattice::new(4, 0.25).jitter(0.15, 2).field(|_| 1.0);
    let (scene, pixels) = path_traced(
        &loaded,
        SceneSpec {
            spp: Some(200_000),
            ..common::thin_box_spec()
        },
    );
    for (y, z, expected) in common::thin_box_expected(&scene.camera, &loaded.mesh.bounds()) {
        let got = f64::from(pixels[y]);
        // MC error ~1.5 %, double scattering ~1 %.
        assert!(
            (got / expected - 1.0).abs() < 0.05,
            "row {y} (z {z:.3}): {got} vs {expected}"
        );
    }
}

/// Mean over 6 x 6 pixel blocks of a 24 x 24 image (averages out the reference's noise).
fn blocks(image: &[f32]) -> Vec<f64> {
    (0..16)
        .map(|b| {
            let (bx, by) = (b % 4, b / 4);
            (0..36)
                .map(|k| f64::from(image[(6 * by + k / 6) * 24 + 6 * bx + k % 6]))
                .sum::<f64>()
                / 36.0
        })
        .collect()
}

#[test]
fn the_two_pass_method_converges_toward_the_path_tracer() {
    let lattice = Lattice::new(6, 1.0 / 6.0).jitter(0.15, 4);
    let loaded = lattice.field(|p| (1.0 - 1.6 * (p - DVec3::splat(0.5)).length()).max(0.0));
    let base = SceneSpec {
        range: Some([0.0, 1.0]),
        sigma: Some(3.0),
        kappa: Some(meshhaze::colour::GreyOrColour::Grey(0.75)),
        phase: Some("hg:0.4".parse().unwrap()),
        lights: Some(vec![Light::Sun {
            direction: [0.4, 0.6, -1.0],
            irradiance: 1.0,
            color: meshhaze::colour::Rgb::WHITE,
        }]),
        ..Default::default()
    };
    let (_, reference) = path_traced(
        &loaded,
        common::side_view(
            SceneSpec {
                spp: Some(2048),
                ..base.clone()
            },
            24,
        ),
    );
    let reference = blocks(&reference);
    let mean_ref = reference.iter().sum::<f64>() / reference.len() as f64;
    let mut errors = Vec::new();
    for (rays, optical, bins) in [(20_000, 3, [4, 8]), (400_000, 6, [12, 24])] {
        let spec = common::side_view(
            SceneSpec {
                rays: Some(rays),
                optical: Some([optical; 3]),
                bins: Some(bins),
                ..base.clone()
            },
            24,
        );
        let scene = Scene::resolve(spec, &loaded, None).unwrap();
        let image = blocks(&common::grey(
            &common::two_pass(&loaded, &scene, None).image,
        ));
        let rmse = (image
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            / image.len() as f64)
            .sqrt();
        errors.push(rmse / mean_ref);
    }
    eprintln!(
        "relative RMSE (6x6 blocks) of the two-pass method against the path tracer: {errors:?}"
    );
    assert!(errors[1] < errors[0], "{errors:?}");
    assert!(errors[1] < 0.03, "{errors:?}");
}

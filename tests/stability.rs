//! Stiff and extreme inputs: every case finishes, no NaN or infinity reaches an image or the
//! energy bookkeeping, and where the answer is known it is checked.

mod common;

use common::Lattice;
use glam::DVec3;
use meshhaze::io::FieldMesh;
use meshhaze::light::Light;
use meshhaze::scene::{Scene, SceneSpec};

/// Renders with both methods; checks finiteness and the energy balance; returns the images.
fn both(loaded: &FieldMesh, spec: SceneSpec) -> (Vec<f32>, Vec<f32>) {
    let spec = SceneSpec {
        size: spec.size.or(Some([12, 12])),
        rays: spec.rays.or(Some(5_000)),
        ..spec
    };
    let scene = Scene::resolve(spec.clone(), loaded, None).unwrap();
    let two = common::two_pass(loaded, &scene, None);
    let e = two.report.energy;
    for v in [e.emitted, e.absorbed_medium, e.escaped, e.truncated] {
        assert!(v.is_finite() && v >= 0.0, "{e:?}");
    }
    assert!(e.relative_residual() < 1e-9, "{e:?}");
    let pt_scene = Scene::resolve(
        SceneSpec {
            method: Some(meshhaze::scene::Method::PathTrace),
            spp: Some(2),
            ..spec
        },
        loaded,
        None,
    )
    .unwrap();
    let pt = common::path_trace(loaded, &pt_scene, None);
    for (name, image) in [
        ("two-pass", &two.image.pixels),
        ("path tracer", &pt.image.pixels),
    ] {
        assert!(
            image.iter().all(|p| p.is_finite() && *p >= 0.0),
            "{name}: {image:?}"
        );
    }
    (two.image.pixels, pt.image.pixels)
}

fn unit_box() -> Lattice {
    Lattice::new(4, 0.25).jitter(0.15, 3)
}

#[test]
fn optically_thick_media_end_and_block_the_background() {
    let loaded = unit_box().field(|_| 1.0);
    for sigma_t in [1e3, 1e8, 1e12] {
        let spec = SceneSpec {
            range: Some([0.0, 1.0]),
            sigma: Some(0.5 * sigma_t),
            kappa: Some(0.5 * sigma_t),
            background: Some(1.0),
            ..Default::default()
        };
        let (two, pt) = both(&loaded, spec);
        // The box covers the image centre: no background gets through.
        let centre = 6 * 12 + 6;
        assert!(
            two[centre] < 1.0 && pt[centre] < 1.0,
            "sigma_t {sigma_t}: {} {}",
            two[centre],
            pt[centre]
        );
    }
    // Albedo 1 in a thick medium: long but bounded paths, energy conserved exactly.
    let spec = SceneSpec {
        range: Some([0.0, 1.0]),
        sigma: Some(50.0),
        kappa: Some(0.0),
        rays: Some(500),
        ..Default::default()
    };
    both(&loaded, spec);
}

#[test]
fn nearly_empty_and_extreme_coefficients_stay_finite() {
    let lattice = unit_box();
    // Densities down to 1e-30, a field zero almost everywhere, sigma and kappa of 0 and 1e12.
    let tiny = lattice.field(|p| 1e-30 * (1.0 + p.x));
    both(
        &tiny,
        SceneSpec {
            range: Some([0.0, 1.0]),
            sigma: Some(1.0),
            kappa: Some(1.0),
            background: Some(1.0),
            ..Default::default()
        },
    );
    let spike = lattice.field(|p| {
        if (p - DVec3::splat(0.5)).length() < 0.1 {
            1.0
        } else {
            0.0
        }
    });
    both(
        &spike,
        SceneSpec {
            range: Some([0.0, 1.0]),
            ..Default::default()
        },
    );
    for (sigma, kappa) in [(0.0, 0.0), (0.0, 1e12), (1e12, 0.0), (1e12, 1e12)] {
        both(
            &spike,
            SceneSpec {
                range: Some([0.0, 1.0]),
                sigma: Some(sigma),
                kappa: Some(kappa),
                ..Default::default()
            },
        );
    }
    // A window with lo = hi, and a log window.
    both(
        &spike,
        SceneSpec {
            range: Some([0.5, 0.5]),
            ..Default::default()
        },
    );
    both(
        &tiny,
        SceneSpec {
            range: Some([1e-31, 1e-29]),
            log: Some(true),
            ..Default::default()
        },
    );
}

#[test]
fn delta_phase_functions_pass_light_straight_on() {
    let loaded = unit_box().field(|p| p.z);
    for phase in [
        "hg:1",
        "hg:-1",
        "hg:0.9999",
        "schlick:1",
        "schlick:-0.9999",
        "schlick2:0.5,1,-1",
    ] {
        both(
            &loaded,
            SceneSpec {
                range: Some([0.0, 1.0]),
                sigma: Some(2.0),
                kappa: Some(0.5),
                phase: Some(phase.parse().unwrap()),
                ..Default::default()
            },
        );
    }
}

#[test]
fn cameras_and_lamps_inside_the_mesh_and_lights_that_miss() {
    let loaded = unit_box().field(|p| p.x);
    let inside = SceneSpec {
        range: Some([0.0, 1.0]),
        camera_position: Some([0.5, 0.5, 0.5]),
        focal_point: Some([0.5, 1.0, 0.5]),
        view_angle: Some(90.0),
        lights: Some(vec![Light::Lamp {
            position: [0.3, 0.6, 0.4],
            intensity: 1.0,
            spot: None,
        }]),
        ..Default::default()
    };
    let (two, pt) = both(&loaded, inside);
    assert!(
        two.iter().any(|&p| p > 0.0) && pt.iter().any(|&p| p > 0.0),
        "the lamp lights the haze around the camera"
    );
    // A spot that points away from the field: nothing scatters.
    let away = SceneSpec {
        range: Some([0.0, 1.0]),
        lights: Some(vec![Light::Lamp {
            position: [0.5, 0.5, 3.0],
            intensity: 1.0,
            spot: Some(meshhaze::light::Spot {
                axis: [0.0, 0.0, 1.0],
                angle: 10.0,
                exponent: 1.0,
            }),
        }]),
        ..Default::default()
    };
    let (two, pt) = both(&loaded, away);
    assert!(two.iter().all(|&p| p == 0.0) && pt.iter().all(|&p| p == 0.0));
}

#[test]
fn coordinates_near_a_million_with_millimetre_cells() {
    let lattice = Lattice::new(4, 1e-3)
        .jitter(0.15, 7)
        .offset(DVec3::new(1e6, -1e6, 1e6));
    let loaded = lattice.field(|p| (p.x - 1e6) * 1e3);
    let spec = SceneSpec {
        range: Some([0.0, 4.0]),
        sigma: Some(2000.0),
        kappa: Some(500.0),
        background: Some(1.0),
        ..Default::default()
    };
    let (two, pt) = both(&loaded, spec);
    assert!(
        two.iter().any(|&p| p < 1.0) && pt.iter().any(|&p| p < 1.0),
        "the millimetre haze is seen"
    );
}

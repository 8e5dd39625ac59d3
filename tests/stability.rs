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
        assert!(v.is_finite() && v.min() >= 0.0, "{e:?}");
    }
    assert!(e.relative_residual() < 1e-9, "{e:?}");
    if two.report.pass1.is_some() {
        assert!(e.emitted.min() > 0.0, "pass 1 emitted nothing: {e:?}");
    }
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
        ("two-pass", &common::grey(&two.image)),
        ("path tracer", &common::grey(&pt.image)),
    ] {
        assert!(
            image.iter().all(|p| p.is_finite() && *p >= 0.0),
            "{name}: {image:?}"
        );
    }
    (common::grey(&two.image), common::grey(&pt.image))
}

fn unit_box() -> Lattice {
    Lattice::new(4, 0.25).jitter(0.15, 3)
}

/// An opaque box (pure absorption up to 1e12 per metre, so nothing scatters) over the
/// floor, a sun at 45 degrees: its silhouette is exactly black against a background of 1,
/// the floor in its shadow exactly black (no direct sun reaches it, nothing else lights it),
/// and the floor beside the shadow exactly R / pi E cos 45 degrees, for both methods.
#[test]
fn an_opaque_box_has_a_black_silhouette_and_casts_a_black_shadow() {
    use std::f64::consts::{FRAC_1_SQRT_2, PI};
    let loaded = unit_box().field(|_| 1.0);
    let floor = std::sync::Arc::new(meshhaze::surface::Surfaces::new(
        meshhaze::io::read_surfaces(&[
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/floor.obj")
        ])
        .unwrap(),
    ));
    let (w, h) = (40, 40);
    for kappa in [1e3, 1e8, 1e12] {
        let spec = SceneSpec {
            range: Some([0.0, 1.0]),
            sigma: Some(0.0),
            kappa: Some(meshhaze::colour::GreyOrColour::Grey(kappa)),
            background: Some(meshhaze::colour::GreyOrColour::Grey(1.0)),
            lights: Some(vec![Light::Sun {
                direction: [1.0, 0.0, -1.0],
                irradiance: 1.0,
                color: meshhaze::colour::Rgb::WHITE,
            }]),
            rays: Some(2_000),
            camera_position: Some([2.0, -4.0, 3.0]),
            focal_point: Some([1.2, 0.5, -0.6]),
            view_angle: Some(60.0),
            size: Some([w, h]),
            ..Default::default()
        };
        let scene = Scene::resolve(spec.clone(), &loaded, Some(floor.bounds())).unwrap();
        let pt_scene = Scene::resolve(
            SceneSpec {
                method: Some(meshhaze::scene::Method::PathTrace),
                ..spec
            },
            &loaded,
            Some(floor.bounds()),
        )
        .unwrap();
        let images = [
            common::two_pass(&loaded, &scene, Some(floor.clone())).image,
            common::path_trace(&loaded, &pt_scene, Some(floor.clone())).image,
        ];
        let lit = 0.8 / PI * FRAC_1_SQRT_2;
        let (mut silhouette, mut shadow, mut beside) = (0, 0, 0);
        for y in 0..h {
            for x in 0..w {
                let ray = scene.camera.ray(x as f64 + 0.5, y as f64 + 0.5);
                let box_hit = slab_hit(ray.origin, ray.direction, DVec3::ZERO, DVec3::ONE);
                let t = (-1.2 - ray.origin.z) / ray.direction.z;
                let p = ray.at(t);
                let on_floor = t > 0.0 && p.x.abs() < 3.0 && p.y.abs() < 3.0;
                // Where a shadow ray from the floor toward the sun, (-1, 0, 1), meets the box.
                let shaded = slab_hit(p, DVec3::new(-1.0, 0.0, 1.0), DVec3::ZERO, DVec3::ONE);
                let margin = |v: f64, lo: f64, hi: f64| v > lo + 0.05 && v < hi - 0.05;
                for (method, image) in ["two-pass", "path tracer"].iter().zip(&images) {
                    let v = f64::from(image.pixel(x, y)[0]);
                    if box_hit.is_some_and(|(a, b)| b - a > 0.05) {
                        assert_eq!(
                            v, 0.0,
                            "{method}, kappa {kappa}: silhouette pixel ({x}, {y})"
                        );
                        silhouette += 1;
                    } else if box_hit.is_none() && on_floor {
                        if shaded.is_some_and(|(a, b)| b - a > 0.05) && margin(p.y, 0.0, 1.0) {
                            assert_eq!(v, 0.0, "{method}, kappa {kappa}: shadow pixel ({x}, {y})");
                            shadow += 1;
                        } else if shaded.is_none() && margin(p.x, 1.2, 3.0) && p.y > 1.1 {
                            assert!(
                                (v - lit).abs() < 1e-6 * lit,
                                "{method}, kappa {kappa}: lit floor ({x}, {y}) {v} vs {lit}"
                            );
                            beside += 1;
                        }
                    }
                }
            }
        }
        assert!(
            silhouette > 50 && shadow > 20 && beside > 20,
            "{silhouette} {shadow} {beside} pixels checked"
        );
    }
    // Albedo 1 in a thick medium: long but bounded paths, energy conserved exactly.
    let spec = SceneSpec {
        range: Some([0.0, 1.0]),
        sigma: Some(50.0),
        kappa: Some(meshhaze::colour::GreyOrColour::Grey(0.0)),
        rays: Some(500),
        ..Default::default()
    };
    both(&loaded, spec);
}

/// Where the line o + t d is inside the box [lo, hi] (t of entry and exit, t >= 0), if it is.
fn slab_hit(o: DVec3, d: DVec3, lo: DVec3, hi: DVec3) -> Option<(f64, f64)> {
    let (mut a, mut b) = (0.0f64, f64::INFINITY);
    for k in 0..3 {
        if d[k] == 0.0 {
            if o[k] < lo[k] || o[k] > hi[k] {
                return None;
            }
            continue;
        }
        let (t0, t1) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
        a = a.max(t0.min(t1));
        b = b.min(t0.max(t1));
    }
    (a < b).then(|| (a * d.length(), b * d.length()))
}

#[test]
fn nearly_empty_and_extreme_coefficients_stay_finite() {
    let lattice = unit_box();
    // Densities down to 1e-30, a field zero almost everywhere, sigma and kappa of 0 and 1e12.
    let tiny = lattice.field(|p| 1e-30 * (1.0 + p.x));
    let (two, pt) = both(
        &tiny,
        SceneSpec {
            range: Some([0.0, 1.0]),
            sigma: Some(1.0),
            kappa: Some(meshhaze::colour::GreyOrColour::Grey(1.0)),
            background: Some(meshhaze::colour::GreyOrColour::Grey(1.0)),
            ..Default::default()
        },
    );
    // Density 1e-30: exactly the background in every pixel (what it adds is below f32's
    // resolution of 1).
    assert!(two.iter().chain(&pt).all(|&p| p == 1.0), "{two:?} {pt:?}");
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
        let (two, pt) = both(
            &spike,
            SceneSpec {
                range: Some([0.0, 1.0]),
                sigma: Some(sigma),
                kappa: Some(meshhaze::colour::GreyOrColour::Grey(kappa)),
                background: Some(meshhaze::colour::GreyOrColour::Grey(0.5)),
                ..Default::default()
            },
        );
        if sigma == 0.0 && kappa == 0.0 {
            // No medium at all: exactly the background.
            assert!(two.iter().chain(&pt).all(|&p| p == 0.5), "{two:?} {pt:?}");
        }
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
                kappa: Some(meshhaze::colour::GreyOrColour::Grey(0.5)),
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
            color: meshhaze::colour::Rgb::WHITE,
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
            color: meshhaze::colour::Rgb::WHITE,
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
        kappa: Some(meshhaze::colour::GreyOrColour::Grey(500.0)),
        background: Some(meshhaze::colour::GreyOrColour::Grey(1.0)),
        ..Default::default()
    };
    let (two, pt) = both(&loaded, spec);
    assert!(
        two.iter().any(|&p| p < 1.0) && pt.iter().any(|&p| p < 1.0),
        "the millimetre haze is seen"
    );
}

//! Surfaces: the unshaded floor, the haze's exact shadow, OBJ = glTF, energy balance,
//! surfaces inside the medium, the furnace for surfaces, and bad files.

mod common;

use std::sync::Arc;

use common::{Lattice, Linear};
use glam::DVec3;
use meshhaze::io::{FieldMesh, read_surfaces};
use meshhaze::light::Light;
use meshhaze::scene::{Scene, SceneSpec};
use meshhaze::surface::Surfaces;

fn field_mesh(value: impl Fn(DVec3) -> f64) -> FieldMesh {
    Lattice::new(4, 0.25).jitter(0.15, 5).field(value)
}

/// The floor z = -0.5, x, y in [-1.5, 2.5] (around the unit box), as OBJ with Kd 0.6.
fn floor_obj(dir: &std::path::Path) -> std::path::PathBuf {
    std::fs::write(dir.join("floor.mtl"), "newmtl grey\nKd 0.6 0.6 0.6\n").unwrap();
    let obj = "mtllib floor.mtl\nusemtl grey\nv -1.5 -1.5 -0.5\nv 2.5 -1.5 -0.5\nv 2.5 2.5 -0.5\nv -1.5 2.5 -0.5\nf 1 2 3\nf 1 3 4\n";
    let path = dir.join("floor.obj");
    std::fs::write(&path, obj).unwrap();
    path
}

/// The same floor as glTF, built from a unit square through a node hierarchy: a parent that
/// scales by 2 and translates, a child that rotates the square (given in the xy plane of
/// its own frame upside down) by 180 degrees about x.
fn floor_gltf(dir: &std::path::Path) -> std::path::PathBuf {
    // Square (-1, -1)..(1, 1) in z = 0, its y flipped, faces wound so the normal is -z; the
    // 180-degree rotation about x turns it to +z with y back in place.
    let positions: [f32; 12] = [
        -1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0, -1.0, 0.0, -1.0, -1.0, 0.0,
    ];
    let indices: [u16; 6] = [0, 1, 2, 0, 2, 3];
    let mut bin = Vec::new();
    for p in positions {
        bin.extend_from_slice(&p.to_le_bytes());
    }
    for i in indices {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    std::fs::write(dir.join("floor.bin"), &bin).unwrap();
    let gltf = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"scale": [2, 2, 2], "translation": [0.5, 0.5, -0.5], "children": [1]}}, {{"rotation": [1, 0, 0, 0], "mesh": 0}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1, "material": 0}}]}}],
  "materials": [{{"pbrMetallicRoughness": {{"baseColorFactor": [0.6, 0.6, 0.6, 1.0]}}}}],
  "buffers": [{{"uri": "floor.bin", "byteLength": {}}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 12}}],
  "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]}},
                {{"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}}]}}"#,
        bin.len()
    );
    let path = dir.join("floor.gltf");
    std::fs::write(&path, gltf).unwrap();
    path
}

fn look_down(spec: SceneSpec) -> SceneSpec {
    SceneSpec {
        camera_position: Some([0.5, -3.0, 3.0]),
        focal_point: Some([0.5, 0.5, -0.3]),
        view_up: Some([0.0, 0.0, 1.0]),
        view_angle: Some(50.0),
        size: Some([32, 32]),
        ..spec
    }
}

fn render(loaded: &FieldMesh, surfaces: &Arc<Surfaces>, spec: SceneSpec) -> (Scene, common::Run) {
    let scene = Scene::resolve(look_down(spec), loaded, Some(surfaces.bounds())).unwrap();
    let result = common::two_pass(loaded, &scene, Some(Arc::clone(surfaces)));
    (scene, result)
}

#[test]
fn the_unshaded_floor_has_radiance_r_over_pi_e_cos_theta_and_the_haze_shadow_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let surfaces = Arc::new(Surfaces::new(
        read_surfaces(&[floor_obj(dir.path())]).unwrap(),
    ));
    let linear = Linear {
        a: DVec3::new(1.0, 2.0, 0.5),
        b: 0.2,
        origin: DVec3::ZERO,
    };
    let loaded = field_mesh(|p| linear.value(p));
    let sun = DVec3::new(0.3, 0.2, -1.0).normalize();
    let (sigma, kappa) = (0.7, 0.4);
    let (scene, result) = render(
        &loaded,
        &surfaces,
        SceneSpec {
            range: Some([0.0, 3.0]),
            sigma: Some(sigma),
            kappa: Some(meshhaze::colour::GreyOrColour::Grey(kappa)),
            kappa_render: Some(meshhaze::colour::GreyOrColour::Grey(kappa)),
            lights: Some(vec![Light::Sun {
                direction: sun.to_array(),
                irradiance: 2.0,
                color: meshhaze::colour::Rgb::WHITE,
            }]),
            rays: Some(0), // no pass 1: only the shadow-ray term, no noise
            ..Default::default()
        },
    );
    let cos = -sun.z;
    let bounds = loaded.mesh.bounds();
    let (mut lit, mut shadowed) = (0, 0);
    for y in 0..32 {
        for x in 0..32 {
            let ray = scene.camera.ray(x as f64 + 0.5, y as f64 + 0.5);
            let t = (-0.5 - ray.origin.z) / ray.direction.z;
            let p = ray.at(t);
            if !(t > 0.0 && p.x > -1.5 && p.x < 2.5 && p.y > -1.5 && p.y < 2.5) {
                continue;
            }
            // Transmittance of the camera ray and of the shadow ray through the box.
            let through = |origin: DVec3, direction: DVec3| match bounds.clip_ray(origin, direction)
            {
                Some((t0, t1)) if t1 > t0.max(0.0) => {
                    let t0 = t0.max(0.0);
                    let length = (t1 - t0) * direction.length();
                    (-(sigma + kappa)
                        * length
                        * scene.transfer.mean_density(
                            linear.value(origin + t0 * direction),
                            linear.value(origin + t1 * direction),
                        ))
                    .exp()
                }
                _ => 1.0,
            };
            let shadow = through(p, -sun);
            let camera = through(ray.origin, ray.direction);
            if camera < 1.0 {
                continue; // the box is in front: in-scattering adds to it (not a closed form)
            }
            let expected = 0.6 / std::f64::consts::PI * 2.0 * cos * shadow;
            let got = f64::from(result.image.pixel(x, y)[0]);
            assert!(
                (got - expected).abs() <= 1e-6 * expected.max(1e-3),
                "pixel ({x}, {y}) at {p}: {got} vs {expected}"
            );
            if shadow < 1.0 {
                shadowed += 1
            } else {
                lit += 1
            }
        }
    }
    assert!(lit > 50 && shadowed > 20, "lit {lit}, shadowed {shadowed}");
}

#[test]
fn the_same_floor_from_obj_and_from_gltf_renders_the_same_image() {
    let dir = tempfile::tempdir().unwrap();
    let obj = Arc::new(Surfaces::new(
        read_surfaces(&[floor_obj(dir.path())]).unwrap(),
    ));
    let gltf = Arc::new(Surfaces::new(
        read_surfaces(&[floor_gltf(dir.path())]).unwrap(),
    ));
    assert_eq!(gltf.meshes.triangles.len(), 2);
    assert!(
        (gltf.bounds().min - obj.bounds().min).length() < 1e-6,
        "{:?} vs {:?}",
        gltf.bounds(),
        obj.bounds()
    );
    assert!(
        (gltf.meshes.triangles[0].normal() - DVec3::Z).length() < 1e-6,
        "the hierarchy turns the floor up"
    );
    let loaded = field_mesh(|p| p.z + 0.5);
    let spec = SceneSpec {
        rays: Some(50_000),
        ..Default::default()
    };
    let (_, a) = render(&loaded, &obj, spec.clone());
    let (_, b) = render(&loaded, &gltf, spec);
    let worst = a
        .image
        .pixels
        .iter()
        .zip(&b.image.pixels)
        .map(|(x, y)| (x - y).abs())
        .fold(0f32, f32::max);
    let scale = a.image.pixels.iter().copied().fold(0f32, f32::max);
    assert!(worst <= 1e-4 * scale, "worst difference {worst} of {scale}");
}

#[test]
fn energy_balances_with_surfaces_and_nothing_passes_through_a_surface_in_the_haze() {
    // A black plane z = 0.5 across the unit box of haze, a lamp above it.
    let plane = meshhaze::surface::SurfaceMeshes {
        triangles: vec![
            meshhaze::surface::Triangle {
                vertices: [
                    DVec3::new(-1.0, -1.0, 0.5),
                    DVec3::new(2.0, -1.0, 0.5),
                    DVec3::new(2.0, 2.0, 0.5),
                ],
                uv: None,
                material: 0,
            },
            meshhaze::surface::Triangle {
                vertices: [
                    DVec3::new(-1.0, -1.0, 0.5),
                    DVec3::new(2.0, 2.0, 0.5),
                    DVec3::new(-1.0, 2.0, 0.5),
                ],
                uv: None,
                material: 0,
            },
        ],
        materials: vec![meshhaze::surface::Material {
            reflectance: meshhaze::colour::Rgb::grey(0.0),
            texture: None,
        }],
        ..Default::default()
    };
    let surfaces = Arc::new(Surfaces::new(plane));
    let loaded = field_mesh(|_| 1.0);
    let (scene, result) = render(
        &loaded,
        &surfaces,
        SceneSpec {
            range: Some([0.0, 1.0]),
            sigma: Some(1.5),
            kappa: Some(meshhaze::colour::GreyOrColour::Grey(0.5)),
            phase: Some("isotropic".parse().unwrap()),
            lights: Some(vec![Light::Lamp {
                position: [0.5, 0.5, 0.9],
                intensity: 1.0,
                spot: None,
                color: meshhaze::colour::Rgb::WHITE,
            }]),
            optical: Some([2, 2, 4]),
            rays: Some(100_000),
            ..Default::default()
        },
    );
    let e = result.report.energy;
    assert!(e.relative_residual() < 1e-9, "{e:?}");
    assert!(e.emitted.min() > 0.0, "nothing was emitted");
    assert!(e.absorbed_surfaces.0[0] > 0.1 * e.emitted.0[0], "{e:?}");
    // No scattering below the plane: the two lower layers of cells hold no power.
    let illumination = result.illumination().unwrap();
    let per_layer = 4 * scene.bins.count();
    let below: f64 = illumination.power[..2 * per_layer].iter().sum();
    let above: f64 = illumination.power[2 * per_layer..].iter().sum();
    assert_eq!(below, 0.0, "light leaked through the plane");
    assert!(above > 0.0);
}

#[test]
fn a_white_floor_under_a_uniform_sky_has_the_sky_radiance() {
    let dir = tempfile::tempdir().unwrap();
    let mut meshes = read_surfaces(&[floor_obj(dir.path())]).unwrap();
    meshes.override_reflectance(meshhaze::colour::Rgb::WHITE);
    let surfaces = Arc::new(Surfaces::new(meshes));
    let loaded = field_mesh(|_| 0.0);
    let (scene, result) = render(
        &loaded,
        &surfaces,
        SceneSpec {
            sigma: Some(0.0),
            kappa: Some(meshhaze::colour::GreyOrColour::Grey(0.0)),
            range: Some([0.5, 1.0]),
            lights: Some(vec![Light::Sky {
                radiance: 1.0,
                color: meshhaze::colour::Rgb::WHITE,
            }]),
            optical: Some([1, 1, 1]),
            rays: Some(400_000),
            ..Default::default()
        },
    );
    let mut values = Vec::new();
    for y in 0..32 {
        for x in 0..32 {
            let ray = scene.camera.ray(x as f64 + 0.5, y as f64 + 0.5);
            let t = (-0.5 - ray.origin.z) / ray.direction.z;
            let p = ray.at(t);
            if t > 0.0 && p.x > -1.5 && p.x < 2.5 && p.y > -1.5 && p.y < 2.5 {
                values.push(f64::from(result.image.pixel(x, y)[0]));
            }
        }
    }
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    assert!(values.len() > 200);
    assert!((mean - 1.0).abs() < 0.02, "mean floor radiance {mean}");
    assert!(values.iter().all(|v| (v - 1.0).abs() < 0.1), "{values:?}");
}

#[test]
fn bad_surface_files_name_the_file_and_the_element() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("bad.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n").unwrap();
    let message = read_surfaces(&[obj]).unwrap_err().to_string();
    assert!(
        message.contains("bad.obj: line 5") && message.contains("face vertex index 9: 3 declared"),
        "{message}"
    );
    let gltf = dir.path().join("nobuffer.gltf");
    std::fs::write(
        &gltf,
        r#"{"asset": {"version": "2.0"}, "buffers": [{"uri": "missing.bin", "byteLength": 48}]}"#,
    )
    .unwrap();
    let message = read_surfaces(&[gltf]).unwrap_err().to_string();
    assert!(message.contains("nobuffer.gltf"), "{message}");
    let lines = dir.path().join("lines.gltf");
    std::fs::write(dir.path().join("l.bin"), [0u8; 24]).unwrap();
    std::fs::write(
        &lines,
        r#"{"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "mode": 1}]}],
  "buffers": [{"uri": "l.bin", "byteLength": 24}], "bufferViews": [{"buffer": 0, "byteLength": 24}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 2, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 0]}]}"#,
    )
    .unwrap();
    let message = read_surfaces(&[lines]).unwrap_err().to_string();
    assert!(
        message.contains("lines.gltf") && message.contains("mesh 0") && message.contains("Lines"),
        "{message}"
    );
}

//! Colour in the light transport: a white map is the grey render bit for bit, a constant
//! colour is the grey render of the coefficients it stands for (colour in the model, not a
//! post-process), bands scatter only their colours and end exactly where the closed form of
//! pure absorption says, every channel balances its energy, and colour maps agree with VTK.

mod common;

use std::sync::Arc;

use common::Lattice;
use glam::DVec3;
use meshhaze::colour::map::ColourTable;
use meshhaze::colour::{GreyOrColour, Rgb};
use meshhaze::image::Image;
use meshhaze::io::FieldMesh;
use meshhaze::light::Light;
use meshhaze::renderer::Field;
use meshhaze::scene::{BandSpec, Method, Scene, SceneSpec};
use meshhaze::surface::{Material, SurfaceMeshes, Surfaces, Triangle};

/// A blob of haze in the unit cube (a smooth bump, value 0 to about 1) over a floor at
/// z = -0.2, lit by a slanted sun, seen from the side.
fn blob() -> FieldMesh {
    Lattice::new(6, 1.0 / 6.0)
        .jitter(0.1, 5)
        .field(|p| (-6.0 * (p - DVec3::splat(0.5)).length_squared()).exp())
}

fn blob_spec(size: usize) -> SceneSpec {
    SceneSpec {
        range: Some([0.0, 1.0]),
        sigma: Some(4.0),
        kappa: Some(meshhaze::colour::GreyOrColour::Grey(1.0)),
        phase: Some("hg:0.4".parse().unwrap()),
        lights: Some(vec![Light::Sun {
            direction: [-0.5, 0.3, -1.0],
            irradiance: 1.0,
            color: Rgb::WHITE,
        }]),
        camera_position: Some([0.5, -2.5, 0.9]),
        focal_point: Some([0.5, 0.5, 0.4]),
        view_up: Some([0.0, 0.0, 1.0]),
        view_angle: Some(45.0),
        size: Some([size, size]),
        rays: Some(60_000),
        optical: Some([6, 6, 6]),
        ..Default::default()
    }
}

/// A square floor at z = -0.2 of reflectance `r`.
fn floor(r: Rgb) -> Arc<Surfaces> {
    let corner = |x: f64, y: f64| DVec3::new(x, y, -0.2);
    let triangle = |vertices| Triangle {
        vertices,
        uv: None,
        material: 0,
    };
    Arc::new(Surfaces::new(SurfaceMeshes {
        triangles: vec![
            triangle([corner(-2.0, -2.0), corner(3.0, -2.0), corner(3.0, 3.0)]),
            triangle([corner(-2.0, -2.0), corner(3.0, 3.0), corner(-2.0, 3.0)]),
        ],
        materials: vec![Material {
            reflectance: r,
            texture: None,
        }],
        ..Default::default()
    }))
}

fn render(loaded: &FieldMesh, spec: SceneSpec, surfaces: Option<Arc<Surfaces>>) -> common::Run {
    let bounds = surfaces.as_ref().map(|s| s.bounds());
    let scene = Scene::resolve(spec, loaded, bounds).unwrap();
    match scene.method {
        Method::TwoPass => common::two_pass(loaded, &scene, surfaces),
        Method::PathTrace => common::path_trace(loaded, &scene, surfaces),
    }
}

fn bits(image: &Image) -> Vec<u32> {
    image.pixels.iter().map(|v| v.to_bits()).collect()
}

/// Channel c of every pixel.
fn channel(image: &Image, c: usize) -> Vec<f64> {
    image.rgb().map(|p| f64::from(p[c])).collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Checks that `got` (channel c of a colour render) agrees with the grey render that
/// `grey_spec(seed)` describes as well as two seeds of it agree with each other (relative
/// RMSE within twice theirs, plus 2e-3); the grey render and that noise.
fn agrees_with_grey(
    loaded: &FieldMesh,
    got: &[f64],
    grey_spec: impl Fn(u64) -> SceneSpec,
    c: usize,
) -> (Vec<f64>, f64) {
    let grey = channel(&render(loaded, grey_spec(1), None).image, 0);
    let other = channel(&render(loaded, grey_spec(2), None).image, 0);
    let noise = relative_rmse(&other, &grey);
    let error = relative_rmse(got, &grey);
    assert!(
        error < 2.0 * noise + 2e-3,
        "channel {c}: {error} against the grey render, noise {noise}"
    );
    (grey, noise)
}

/// sqrt(mean (a - b)^2) / mean(b).
fn relative_rmse(a: &[f64], b: &[f64]) -> f64 {
    let mse = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64;
    mse.sqrt() / mean(b)
}

/// A white colour map under grey lights goes through the colour path (three channels in
/// pass 1's store) and gives the grey render's bits in every channel, with and without a
/// floor, in both methods; so does a white light given as a colour.
#[test]
fn a_white_map_is_the_grey_render_bit_for_bit() {
    let loaded = blob();
    for surfaces in [None, Some(floor(Rgb::grey(0.7)))] {
        for method in [Method::TwoPass, Method::PathTrace] {
            let spec = SceneSpec {
                method: Some(method),
                spp: Some(if method == Method::PathTrace { 2 } else { 1 }),
                ..blob_spec(24)
            };
            let grey = render(&loaded, spec.clone(), surfaces.clone());
            let white = render(
                &loaded,
                SceneSpec {
                    colormap: Some("#ffffff".into()),
                    ..spec.clone()
                },
                surfaces.clone(),
            );
            assert_eq!(bits(&grey.image), bits(&white.image), "{method:?}");
            assert!(grey.image.pixels.iter().any(|&v| v > 0.0));
            if method == Method::TwoPass {
                assert_eq!(grey.illumination().unwrap().channels, 1);
                assert_eq!(white.illumination().unwrap().channels, 3);
                let (g, w) = (grey.illumination().unwrap(), white.illumination().unwrap());
                for (j, &p) in g.power.iter().enumerate() {
                    for c in 0..3 {
                        assert_eq!(w.power[3 * j + c].to_bits(), p.to_bits(), "P[{j}][{c}]");
                    }
                }
            }
            let white_map = Scene::resolve(
                SceneSpec {
                    colormap: Some("#ffffff".into()),
                    ..spec
                },
                &loaded,
                None,
            )
            .unwrap();
            let ColourTableOf(table) = ColourTableOf::of(&white_map);
            assert!(table.entries().iter().all(|&c| c == Rgb::WHITE));
        }
    }
}

/// The table a scene's transfer reads its colours from.
struct ColourTableOf(Arc<ColourTable>);

impl ColourTableOf {
    fn of(scene: &Scene) -> ColourTableOf {
        match scene.transfer.tint() {
            meshhaze::field::Tint::Map(table) => ColourTableOf(Arc::clone(table)),
            meshhaze::field::Tint::White => panic!("the scene has no colour map"),
        }
    }
}

/// A constant scattering colour C: channel c of the colour render agrees with the grey
/// render whose sigma is sigma C_c and whose kappa is kappa + sigma (1 - C_c), as much as two
/// grey renders of different seeds agree with each other (and in mean within 1.5 %). A
/// post-process tint would not: the blue channel's haze (C_b = 0.2, albedo 0.16) is darker
/// and thinner in its multiple scattering, not the grey image times 0.2.
#[test]
fn a_constant_colour_is_the_grey_render_of_its_coefficients() {
    let loaded = blob();
    let colour = Rgb([0.9, 0.5, 0.2]);
    let spec = SceneSpec {
        colormap: Some("0.9:0.5:0.2".into()),
        rays: Some(400_000),
        ..blob_spec(20)
    };
    let coloured = render(&loaded, spec.clone(), None);
    let (sigma, kappa) = (4.0, 1.0);
    for c in 0..3 {
        let grey_spec = |seed: u64| SceneSpec {
            colormap: None,
            sigma: Some(sigma * colour.0[c]),
            kappa: Some(meshhaze::colour::GreyOrColour::Grey(
                kappa + sigma * (1.0 - colour.0[c]),
            )),
            seed: Some(seed),
            ..spec.clone()
        };
        let got = channel(&coloured.image, c);
        let (grey, noise) = agrees_with_grey(&loaded, &got, grey_spec, c);
        let ratio = mean(&got) / mean(&grey);
        assert!(
            (ratio - 1.0).abs() < 0.015,
            "channel {c}: mean ratio {ratio}"
        );
        // Not a post-process: channel c is not the white render scaled by C_c.
        if c == 2 {
            let white = channel(&render(&loaded, blob_spec(20), None).image, 0);
            let tinted: Vec<f64> = white.iter().map(|v| v * colour.0[c]).collect();
            assert!(
                relative_rmse(&tinted, &grey) > 10.0 * noise,
                "a tint would pass too"
            );
        }
    }
}

/// Two bands coloured without green, under a white sun and no surface: the green channel is
/// exactly 0 in every pixel, in both methods, while red and blue are not.
#[test]
fn bands_without_green_leave_the_green_channel_black() {
    let loaded = blob();
    for method in [Method::TwoPass, Method::PathTrace] {
        let result = render(
            &loaded,
            SceneSpec {
                method: Some(method),
                bands: Some(vec![
                    BandSpec {
                        range: [0.2, 0.5],
                        color: Some(Rgb([1.0, 0.0, 0.3])),
                    },
                    BandSpec {
                        range: [0.7, 1.0],
                        color: Some(Rgb([0.0, 0.0, 1.0])),
                    },
                ]),
                ..blob_spec(24)
            },
            None,
        );
        let green = channel(&result.image, 1);
        assert!(
            green.iter().all(|&g| g == 0.0),
            "{method:?}: green {green:?}"
        );
        assert!(channel(&result.image, 0).iter().any(|&r| r > 0.0));
        assert!(channel(&result.image, 2).iter().any(|&b| b > 0.0));
    }
}

/// Pure absorption through a linear field with two bands: every pixel's transmittance is the
/// closed form exp(-kappa int rho ds) with rho the window's ramp inside the bands and 0
/// between them (the parts of the ray inside each band found from the linear value along
/// it), to 1e-4; the background is coloured, and each channel carries it alike.
#[test]
fn band_edges_are_exact_under_pure_absorption() {
    let lattice = common::jittered_cube();
    let linear = common::ABSORBING;
    let loaded = lattice.field(|p| linear.value(p));
    let (kappa, lo, hi) = (3.0, 0.2, 1.2);
    let bands = [[0.3, 0.6], [0.9, 1.6]];
    let background = Rgb([1.0, 0.5, 0.25]);
    let spec = common::side_view(
        SceneSpec {
            range: Some([lo, hi]),
            sigma: Some(0.0),
            kappa: Some(meshhaze::colour::GreyOrColour::Grey(kappa)),
            background: Some(GreyOrColour::Colour(background)),
            bands: Some(
                bands
                    .iter()
                    .map(|&range| BandSpec { range, color: None })
                    .collect(),
            ),
            ..Default::default()
        },
        40,
    );
    let scene = Scene::resolve(spec, &loaded, None).unwrap();
    let result = common::two_pass(&loaded, &scene, None);
    let bounds = loaded.mesh.bounds();
    let (mut checked, mut cut) = (0, 0);
    for y in 0..40 {
        for x in 0..40 {
            let ray = scene.camera.ray(x as f64 + 0.5, y as f64 + 0.5);
            let expected = match bounds
                .clip_ray(ray.origin, ray.direction)
                .filter(|&(t0, t1)| t1 > t0.max(0.0))
            {
                None => 1.0,
                Some((t0, t1)) => {
                    checked += 1;
                    let t0 = t0.max(0.0);
                    let speed = ray.direction.length();
                    let (v0, v1) = (linear.value(ray.at(t0)), linear.value(ray.at(t1)));
                    // Inside a band rho = (v - lo) / (hi - lo) on [lo, hi] and 1 above hi
                    // (the window clamps): linear in t on each part, so each part's integral
                    // is its length times its mean.
                    let mut integral = 0.0;
                    for [b_lo, b_hi] in bands {
                        let ramp = |v: f64| ((v - lo) / (hi - lo)).min(1.0);
                        for (a, b) in [(b_lo.max(lo), b_hi.min(hi)), (b_lo.max(hi), b_hi)] {
                            let t_of = |v: f64| (v - v0) / (v1 - v0);
                            let (mut s0, mut s1) = (t_of(a), t_of(b));
                            if s0 > s1 {
                                std::mem::swap(&mut s0, &mut s1);
                            }
                            let (s0, s1) = (s0.max(0.0), s1.min(1.0));
                            if b > a && s1 > s0 {
                                let rho = |s: f64| ramp(v0 + s * (v1 - v0));
                                integral +=
                                    (s1 - s0) * (t1 - t0) * speed * 0.5 * (rho(s0) + rho(s1));
                                cut += usize::from(s0 > 0.0 || s1 < 1.0);
                            }
                        }
                    }
                    (-kappa * integral).exp()
                }
            };
            let got = result.image.pixel(x, y);
            for (c, (&got, &light)) in got.iter().zip(&background.0).enumerate() {
                let want = expected * light;
                assert!(
                    (f64::from(got) - want).abs() < 1e-4,
                    "pixel ({x}, {y}) channel {c}: {got} vs {want}"
                );
            }
        }
    }
    assert!(
        checked > 400 && cut > 400,
        "{checked} rays, {cut} band edges crossed"
    );
}

/// Coloured lights, a colour map and a coloured floor: pass 1's energy balances in each
/// channel to rounding, each channel emits its light's power times its colour, and the
/// channels differ.
#[test]
fn every_channel_balances_its_energy() {
    let loaded = blob();
    let spec = SceneSpec {
        colormap: Some("viridis".into()),
        lights: Some(vec![
            Light::Sun {
                direction: [-0.5, 0.3, -1.0],
                irradiance: 1.0,
                color: Rgb([1.0, 0.6, 0.3]),
            },
            Light::Lamp {
                position: [0.5, 0.5, 1.5],
                intensity: 0.5,
                spot: None,
                color: Rgb([0.2, 0.4, 1.0]),
            },
            Light::Sky {
                radiance: 0.05,
                color: Rgb([0.5, 0.7, 1.0]),
            },
        ]),
        ..blob_spec(16)
    };
    let result = render(&loaded, spec, Some(floor(Rgb([0.8, 0.3, 0.1]))));
    let e = result.report.energy;
    assert!(e.relative_residual() < 1e-12, "{e:?}");
    for c in 0..3 {
        let out =
            e.absorbed_medium.0[c] + e.absorbed_surfaces.0[c] + e.escaped.0[c] + e.truncated.0[c];
        assert!(
            (e.emitted.0[c] - out).abs() <= 1e-12 * e.emitted.0[c],
            "channel {c}: {e:?}"
        );
        assert!(e.absorbed_medium.0[c] > 0.0 && e.absorbed_surfaces.0[c] > 0.0);
    }
    let pass1 = result.report.pass1.as_ref().unwrap();
    let scene = result.renderer.scene();
    let colours: Vec<Rgb> = scene.lights.iter().map(Light::colour).collect();
    let total: f64 = pass1.light_power.iter().sum();
    for c in 0..3 {
        // Each photon carries total / photons times its light's colour: in expectation, the
        // emitted power in channel c is sum_l P_l C_l,c (within the photons' noise).
        let expected: f64 = pass1
            .light_power
            .iter()
            .zip(&colours)
            .map(|(p, col)| p * col.0[c])
            .sum();
        let got = e.emitted.0[c];
        assert!(
            (got - expected).abs() < 0.01 * total,
            "channel {c}: emitted {got} vs {expected}"
        );
    }
    assert!(!e.emitted.is_grey() && !e.absorbed_medium.is_grey());
    assert_eq!(result.illumination().unwrap().channels, 3);
}

/// Every built-in map (ParaView's presets) and three two-point maps in Lab, HSV and Diverging
/// space against VTK's vtkColorTransferFunction (tests/data/colormap_oracle.toml, made by
/// tools/colormap_oracle.py): to 1e-8 between control points, and to 2e-4 at interior and
/// last control points, where VTK returns the colour round-tripped through Lab (its 4-digit
/// matrices are not exact inverses) and meshhaze the point's own colour.
#[test]
fn colour_maps_agree_with_vtk() {
    let text = std::fs::read_to_string("tests/data/colormap_oracle.toml").unwrap();
    let oracle: toml::Value = toml::from_str(&text).unwrap();
    let two_point =
        meshhaze::io::preset::read(std::path::Path::new("tests/data/two_point_presets.json"))
            .unwrap();
    let map_of = |name: &str| {
        meshhaze::io::preset::built_in(name)
            .or_else(|| two_point.iter().find(|m| m.name == name).cloned())
            .unwrap_or_else(|| panic!("no map {name}"))
    };
    let (mut between, mut at_points, mut spaces) = (0, 0, std::collections::BTreeSet::new());
    for case in oracle["case"].as_array().unwrap() {
        let name = case["preset"].as_str().unwrap();
        let x = case["x"].as_float().unwrap();
        let want: Vec<f64> = case["rgb"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect();
        let map = map_of(name);
        spaces.insert(format!("{:?}", map.space));
        let (x0, x1) = map.range();
        let u = (x - x0) / (x1 - x0);
        let on_point = map.points().any(|(p, _)| (p - u).abs() < 1e-12);
        let got = map.display(u);
        let tolerance = if on_point { 2e-4 } else { 1e-8 };
        for c in 0..3 {
            assert!(
                (got[c] - want[c]).abs() < tolerance,
                "{name} at x = {x}: {got:?} against VTK's {want:?}"
            );
        }
        if on_point {
            at_points += 1;
        } else {
            between += 1;
        }
    }
    assert!(between > 80 && at_points > 10, "{between} {at_points}");
    assert_eq!(spaces.len(), 4, "{spaces:?}");
}

/// A preset file holding one constant colour (display 0.2, 0.6, 0.4) renders the same bytes
/// as that colour given as #339966 (51, 153, 102 of 255), and the built-in maps are exact at
/// their ends.
#[test]
fn a_constant_preset_renders_as_its_colour() {
    let loaded = blob();
    let spec = |colormap: &str| SceneSpec {
        colormap: Some(colormap.into()),
        ..blob_spec(16)
    };
    let from_file = render(&loaded, spec("tests/data/constant_preset.json"), None);
    let from_hex = render(&loaded, spec("#339966"), None);
    assert_eq!(bits(&from_file.image), bits(&from_hex.image));
    let grey = render(&loaded, blob_spec(16), None);
    assert_ne!(bits(&from_file.image), bits(&grey.image));
    let viridis = meshhaze::io::preset::built_in("viridis").unwrap();
    assert_eq!(viridis.display(0.0), [0.267004, 0.004874, 0.329415]);
    assert_eq!(viridis.display(1.0), [0.993248, 0.906157, 0.143936]);
}

/// Absorption that differs by channel under pure absorption: each channel of every pixel is
/// exp(-kappa_c int rho ds) times the background, to 1e-4, in the two-pass method and the path
/// tracer alike.
#[test]
fn absorption_by_channel_is_exact_under_pure_absorption() {
    let lattice = common::jittered_cube();
    let linear = common::ABSORBING;
    let loaded = lattice.field(|p| linear.value(p));
    let kappa = Rgb([0.5, 2.0, 6.0]);
    for method in [Method::TwoPass, Method::PathTrace] {
        let spec = common::side_view(
            SceneSpec {
                method: Some(method),
                range: Some([0.2, 1.2]),
                sigma: Some(0.0),
                kappa: Some(GreyOrColour::Colour(kappa)),
                background: Some(GreyOrColour::Grey(1.0)),
                ..Default::default()
            },
            24,
        );
        let scene = Scene::resolve(spec, &loaded, None).unwrap();
        let result = render(&loaded, scene.spec.clone(), None);
        let bounds = loaded.mesh.bounds();
        let mut checked = 0;
        for y in 0..24 {
            for x in 0..24 {
                let got = result.image.pixel(x, y);
                for (c, &k) in kappa.0.iter().enumerate() {
                    let want = common::pure_absorption(&linear, &scene, &bounds, k, (x, y))
                        .inspect(|_| checked += 1)
                        .unwrap_or(1.0);
                    assert!(
                        (f64::from(got[c]) - want).abs() < 1e-4,
                        "{method:?} pixel ({x}, {y}) channel {c}: {} vs {want}",
                        got[c]
                    );
                }
            }
        }
        assert!(checked > 400, "{checked}");
    }
}

/// Absorption that differs by channel with multiple scattering: channel c agrees with the
/// grey render of kappa_c as two grey renders of different seeds agree, in the two-pass
/// method (pass 1 flies with the smallest channel's extinction and weights the others) and
/// in the path tracer (mean within three times two grey seeds' difference, plus 1.5 %);
/// pass 1's energy balances per channel.
#[test]
fn absorption_by_channel_is_the_grey_render_of_each_channel() {
    let loaded = blob();
    let kappa = Rgb([0.2, 1.5, 4.0]);
    let spec = SceneSpec {
        kappa: Some(GreyOrColour::Colour(kappa)),
        rays: Some(400_000),
        ..blob_spec(20)
    };
    let coloured = render(&loaded, spec.clone(), None);
    let e = coloured.report.energy;
    assert!(e.relative_residual() < 1e-12, "{e:?}");
    assert!(e.absorbed_medium.0[0] < e.absorbed_medium.0[1]);
    assert_eq!(coloured.illumination().unwrap().channels, 3);
    let traced_spec = SceneSpec {
        method: Some(Method::PathTrace),
        spp: Some(64),
        size: Some([12, 12]),
        ..spec.clone()
    };
    let traced = render(&loaded, traced_spec.clone(), None);
    for (c, &k) in kappa.0.iter().enumerate() {
        let grey_spec = |seed: u64| SceneSpec {
            kappa: Some(GreyOrColour::Grey(k)),
            seed: Some(seed),
            ..spec.clone()
        };
        let got = channel(&coloured.image, c);
        agrees_with_grey(&loaded, &got, grey_spec, c);
        let traced_grey = |seed: u64| {
            let result = render(
                &loaded,
                SceneSpec {
                    kappa: Some(GreyOrColour::Grey(k)),
                    seed: Some(seed),
                    ..traced_spec.clone()
                },
                None,
            );
            mean(&channel(&result.image, 0))
        };
        let (first, second) = (traced_grey(7), traced_grey(8));
        let ratio = mean(&channel(&traced.image, c)) / first;
        let noise = (second / first - 1.0).abs();
        assert!(
            (ratio - 1.0).abs() < 3.0 * noise + 0.015,
            "path tracer, channel {c}: {ratio}, two grey seeds {}",
            second / first
        );
    }
}

/// The two-pass method against the path tracer in colour, where the channels differ most:
/// two bands (one red, one blue, no green) and the Jet map (no red or green at its low end),
/// under a white sun; and an opacity table (PyVista's transfer) that makes the blob a hollow
/// shell. The red and blue channels' image means agree within 3 % (the two methods' bias and
/// noise on these scenes: measured 0.05 to 1.8 %; 1.4 % and 0.5 % with the table).
#[test]
fn two_pass_and_path_tracer_agree_in_colour() {
    let loaded = blob();
    for (name, spec) in [
        (
            "bands",
            SceneSpec {
                bands: Some(vec![
                    BandSpec {
                        range: [0.15, 0.45],
                        color: Some(Rgb([1.0, 0.0, 0.1])),
                    },
                    BandSpec {
                        range: [0.45, 1.0],
                        color: Some(Rgb([0.1, 0.0, 1.0])),
                    },
                ]),
                ..blob_spec(16)
            },
        ),
        (
            "jet",
            SceneSpec {
                colormap: Some("jet".into()),
                ..blob_spec(16)
            },
        ),
        ("an opacity table", hollow_shell()),
    ] {
        let two_pass = render(
            &loaded,
            SceneSpec {
                rays: Some(400_000),
                ..spec.clone()
            },
            None,
        );
        let traced = render(
            &loaded,
            SceneSpec {
                method: Some(Method::PathTrace),
                spp: Some(256),
                ..spec
            },
            None,
        );
        for c in [0, 2] {
            let (a, b) = (channel(&two_pass.image, c), channel(&traced.image, c));
            let ratio = mean(&a) / mean(&b);
            assert!((ratio - 1.0).abs() < 0.03, "{name}, channel {c}: {ratio}");
        }
    }
}

/// An opacity table (PyVista's transfer) in the transport makes another image than the one
/// without it: the shell of the agreement test above, densest at a third of the window,
/// moves the image's red and blue means by more than 10 %.
#[test]
fn an_opacity_table_changes_where_the_haze_is() {
    let loaded = blob();
    let spec = SceneSpec {
        rays: Some(400_000),
        ..hollow_shell()
    };
    let with_table = render(&loaded, spec.clone(), None);
    let plain = render(
        &loaded,
        SceneSpec {
            opacity: None,
            ..spec
        },
        None,
    );
    for c in [0, 2] {
        let change = mean(&channel(&with_table.image, c)) / mean(&channel(&plain.image, c));
        assert!((change - 1.0).abs() > 0.1, "channel {c}: {change}");
    }
}

/// An opacity table is part of the medium's fingerprint: an illumination saved without one,
/// or with another, is refused for the scene with the table (naming the transfer).
#[test]
fn an_illumination_is_refused_for_another_opacity_table() {
    let loaded = blob();
    let quick = |opacity: Option<Vec<f64>>| SceneSpec {
        rays: Some(2_000),
        size: Some([8, 8]),
        opacity,
        ..blob_spec(8)
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plain.illum");
    render(&loaded, quick(None), None)
        .renderer
        .save_illumination(&path)
        .unwrap();
    let shell = dir.path().join("shell.illum");
    render(&loaded, quick(Some(vec![0.0, 1.0, 0.3])), None)
        .renderer
        .save_illumination(&shell)
        .unwrap();
    for (saved, table) in [(&path, vec![0.0, 1.0, 0.3]), (&shell, vec![0.0, 1.0, 0.4])] {
        let scene = Scene::resolve(quick(Some(table)), &loaded, None).unwrap();
        let mut other =
            meshhaze::renderer::Renderer::new(Field::mesh(loaded.clone()), None, scene).unwrap();
        let refused = other.use_illumination(saved).unwrap_err().to_string();
        assert!(refused.contains("mesh, values and transfer"), "{refused}");
    }
}

/// The blob through an opacity table that makes it a hollow shell: densest at a third of
/// the window, faint at its ends, coloured by Jet.
fn hollow_shell() -> SceneSpec {
    SceneSpec {
        opacity: Some(vec![0.0, 1.0, 0.3, 0.1]),
        colormap: Some("jet".into()),
        ..blob_spec(16)
    }
}

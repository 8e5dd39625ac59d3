//! The two-pass tracer against closed forms: pure absorption, the white furnace, single
//! scattering in a thin box, energy balance.

mod common;

use common::{Lattice, Linear};
use glam::DVec3;
use meshhaze::accel::MeshIndex;
use meshhaze::field::Outside;
use meshhaze::light::Light;
use meshhaze::pass::direct::DirectLight;
use meshhaze::pass::node_shadows::NodeShadows;
use meshhaze::pass::render::Gather;
use meshhaze::scene::{Scene, SceneSpec};

/// The node shadows of `scene`'s lights through `medium` with extinction `sigma_t` at
/// density 1 and no surfaces.
fn shadows_of(
    medium: &dyn meshhaze::optics::medium::Medium,
    scene: &Scene,
    sigma_t: f64,
) -> NodeShadows {
    NodeShadows::build(
        medium,
        &DirectLight {
            lights: &scene.lights,
            surfaces: None,
            sigma_t,
            extra: meshhaze::colour::Rgb::BLACK,
        },
    )
}

/// The linear field of the lattice tests, v = x + y / 2 - z / 2 + 0.3.
const TILTED: Linear = Linear {
    a: DVec3::new(1.0, 0.5, -0.5),
    b: 0.3,
    origin: DVec3::ZERO,
};

#[test]
fn pure_absorption_of_a_linear_field_is_exact_per_pixel() {
    let lattice = common::jittered_cube();
    let linear = common::ABSORBING;
    let loaded = lattice.field(|p| linear.value(p));
    let kappa = 3.0;
    let spec = common::side_view(
        SceneSpec {
            range: Some([0.2, 1.2]),
            sigma: Some(0.0),
            kappa: Some(meshhaze::colour::GreyOrColour::Grey(kappa)),
            background: Some(meshhaze::colour::GreyOrColour::Grey(1.0)),
            ..Default::default()
        },
        40,
    );
    let scene = Scene::resolve(spec, &loaded, None).unwrap();
    let result = common::two_pass(&loaded, &scene, None);
    assert!(
        result
            .report
            .left_out
            .iter()
            .any(|l| l.contains("sigma = 0"))
    );
    let bounds = loaded.mesh.bounds();
    let mut checked = 0;
    for y in 0..40 {
        for x in 0..40 {
            let expected = match common::pure_absorption(&linear, &scene, &bounds, kappa, (x, y)) {
                Some(transmittance) => {
                    checked += 1;
                    transmittance
                }
                None => 1.0,
            };
            let got = f64::from(result.image.pixel(x, y)[0]);
            assert!(
                (got - expected).abs() < 1e-4,
                "pixel ({x}, {y}): {got} vs {expected}"
            );
        }
    }
    assert!(
        checked > 400,
        "the box fills a good part of the image: {checked}"
    );
}

#[test]
fn the_white_furnace_makes_the_medium_vanish() {
    let lattice = Lattice::new(5, 0.2).jitter(0.15, 8);
    let loaded = lattice.field(|p| TILTED.value(p));
    for phase in ["isotropic", "hg:0.7"] {
        let spec = common::side_view(
            SceneSpec {
                sigma: Some(4.0),
                kappa: Some(meshhaze::colour::GreyOrColour::Grey(0.0)),
                phase: Some(phase.parse().unwrap()),
                lights: Some(vec![Light::Sky {
                    radiance: 1.0,
                    color: meshhaze::colour::Rgb::WHITE,
                }]),
                optical: Some([3, 3, 3]),
                rays: Some(300_000),
                ..Default::default()
            },
            24,
        );
        let scene = Scene::resolve(spec, &loaded, None).unwrap();
        assert_eq!(
            scene.render.background,
            meshhaze::colour::Rgb::WHITE,
            "escaping rays see the sky"
        );
        let result = common::two_pass(&loaded, &scene, None);
        let energy = result.report.energy;
        assert_eq!(
            energy.absorbed_medium,
            meshhaze::colour::Rgb::BLACK,
            "kappa = 0 absorbs nothing"
        );
        assert!(energy.relative_residual() < 1e-9);
        assert!(energy.emitted.min() > 0.0, "nothing was emitted");
        let pixels = &common::grey(&result.image);
        let mean = pixels.iter().map(|&p| f64::from(p)).sum::<f64>() / pixels.len() as f64;
        let worst = pixels
            .iter()
            .map(|&p| (f64::from(p) - 1.0).abs())
            .fold(0.0, f64::max);
        assert!((mean - 1.0).abs() < 0.01, "{phase}: mean {mean}");
        assert!(worst < 0.06, "{phase}: worst pixel off by {worst}");
    }
}

/// Single scattering is pass 2's own (shadow rays from the nodes): with no photons at all the
/// image is the closed form, since the optical depth to the sun is linear in z (so its
/// interpolation is exact) and nearly constant along each camera ray. Photons add the multiple scattering, which is
/// small (albedo 0.2, tau 0.1) and positive.
#[test]
fn a_thin_box_under_a_sun_matches_single_scattering() {
    let loaded = Lattice::new(4, 0.25).jitter(0.15, 2).field(|_| 1.0);
    for rays in [0, 200_000] {
        let spec = SceneSpec {
            optical: Some([1, 1, 8]),
            rays: Some(rays),
            ..common::thin_box_spec()
        };
        let scene = Scene::resolve(spec, &loaded, None).unwrap();
        let result = common::two_pass(&loaded, &scene, None);
        for (y, z, expected) in common::thin_box_expected(&scene.camera, &loaded.mesh.bounds()) {
            let excess = f64::from(result.image.pixel(0, y)[0]) / expected - 1.0;
            // The closed form takes the ray as level; the rays tilt by up to 0.002 rad, which
            // changes the depth to the sun along them by up to 2e-4.
            let allowed = if rays == 0 { -5e-4..5e-4 } else { 0.0..0.03 };
            assert!(
                allowed.contains(&excess),
                "{rays} photons, row {y} (z {z:.3}): {excess:+.3e} above single scattering"
            );
        }
    }
}

#[test]
fn the_error_falls_as_one_over_the_square_root_of_the_photons() {
    let lattice = Lattice::new(4, 0.25).jitter(0.15, 4);
    let loaded = lattice.field(|p| TILTED.value(p));
    let render = |rays: u64, seed: u64| {
        let spec = common::side_view(
            SceneSpec {
                sigma: Some(2.0),
                kappa: Some(meshhaze::colour::GreyOrColour::Grey(0.5)),
                phase: Some("hg:0.5".parse().unwrap()),
                optical: Some([4, 4, 4]),
                bins: Some([4, 8]),
                rays: Some(rays),
                seed: Some(seed),
                ..Default::default()
            },
            16,
        );
        let scene = Scene::resolve(spec, &loaded, None).unwrap();
        common::grey(&common::two_pass(&loaded, &scene, None).image)
    };
    let reference = render(2_560_000, 99);
    let rmse = |image: &[f32]| {
        (image
            .iter()
            .zip(&reference)
            .map(|(a, b)| (f64::from(*a) - f64::from(*b)).powi(2))
            .sum::<f64>()
            / image.len() as f64)
            .sqrt()
    };
    // The RMSE of a 16 x 16 image over 4^3 cells scatters from seed to seed: average the
    // mean squared error over twelve seeds per photon count (with three, flying a chunk's
    // photons in Hilbert order gave ratios of 2.88 and 1.48 by chance; with twelve, every
    // order tried gave 1.78 to 2.30).
    let errors: Vec<f64> = [10_000, 40_000, 160_000]
        .iter()
        .map(|&rays| {
            let mse = (1..=12)
                .map(|seed| rmse(&render(rays, rays + seed)).powi(2))
                .sum::<f64>()
                / 12.0;
            mse.sqrt()
        })
        .collect();
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!(
            (1.5..2.7).contains(&ratio),
            "4x the photons should halve the error: {errors:?}"
        );
    }
}

/// The sub-mesh of non-empty tets is built where at least MIN_EMPTY_SHARE of the tets are
/// empty, and not for fewer: the count and the occupied bounds are the same either way.
#[test]
fn empty_tets_are_skipped_only_where_enough_are_empty() {
    use meshhaze::field::{Scale, Transfer};
    use meshhaze::optics::medium::{MIN_EMPTY_SHARE, is_empty_tet, occupied_submesh};
    let loaded = Lattice::new(12, 1.0 / 12.0)
        .jitter(0.15, 3)
        .field(|p| (p - DVec3::splat(0.5)).length());
    let all = loaded.mesh.tet_count();
    let (mut few, mut many) = (false, false);
    for radius in [0.3, 0.6, 0.65, 0.7, 0.75, 0.8] {
        let transfer = Transfer::new(0.0, radius, Scale::Linear, Outside::Cut).unwrap();
        let empty = (0..all as u32)
            .filter(|&t| is_empty_tet(&loaded.mesh, &loaded.field, &transfer, t))
            .count();
        let occupancy = occupied_submesh(&loaded.mesh, &loaded.field, &transfer);
        assert_eq!(occupancy.empty, empty, "{radius}");
        let enough = empty as f64 >= MIN_EMPTY_SHARE * all as f64;
        assert_eq!(
            occupancy.submesh.is_some(),
            enough,
            "{radius}: {empty} of {all}"
        );
        if let Some((sub, _)) = &occupancy.submesh {
            assert_eq!(sub.tet_count(), all - empty);
            let bounds = meshhaze::geometry::Bounds::from_points(
                sub.tets().flatten().map(|n| &sub.nodes()[n as usize]),
            );
            assert_eq!(bounds, occupancy.occupied_bounds, "{radius}");
        }
        few |= empty > 0 && !enough;
        many |= enough;
    }
    assert!(few && many, "windows with few and with many empty tets");
}

#[test]
fn skipping_empty_tets_changes_nothing_but_the_work() {
    // The distance from the centre with the window [0, 0.3]: cut above it, the density is
    // zero outside a ball. The render over the occupied sub-mesh must equal camera rays that
    // walk every tet, pixel for pixel.
    let lattice = Lattice::new(6, 1.0 / 6.0).jitter(0.15, 6);
    let loaded = lattice.field(|p| (p - DVec3::splat(0.5)).length());
    let index = MeshIndex::build(&loaded.mesh);
    for above in [Outside::Clamp, Outside::Cut] {
        let spec = common::side_view(
            SceneSpec {
                range: Some([0.0, 0.3]),
                above: Some(above),
                sigma: Some(3.0),
                kappa: Some(meshhaze::colour::GreyOrColour::Grey(1.0)),
                rays: Some(20_000),
                background: Some(meshhaze::colour::GreyOrColour::Grey(0.5)),
                ..Default::default()
            },
            20,
        );
        let scene = Scene::resolve(spec, &loaded, None).unwrap();
        let skipped = common::two_pass(&loaded, &scene, None);
        let note = skipped
            .report
            .left_out
            .iter()
            .find(|l| l.starts_with("empty tets"))
            .cloned();
        // Against camera rays that walk every tet of the full mesh.
        let full = meshhaze::optics::medium::TetMedium::new(
            &loaded.mesh,
            &loaded.field,
            &index,
            scene.transfer.clone(),
        );
        let shadows = shadows_of(&full, &scene, scene.coefficients.sigma_t());
        for (i, &pixel) in common::grey(&skipped.image).iter().enumerate().step_by(7) {
            let ray = scene
                .camera
                .ray((i % 20) as f64 + 0.5, (i / 20) as f64 + 0.5);
            let direct = meshhaze::pass::render::radiance(
                &full,
                scene.render_coefficients,
                Gather {
                    store: skipped.illumination(),
                    direct: Some((&shadows, scene.phase)),
                },
                None,
                scene.render.background,
                ray,
            )
            .radiance;
            assert!(direct.is_grey(), "{direct:?}");
            let direct = direct.0[0];
            assert!(
                (f64::from(pixel) - direct).abs() <= 1e-6 * direct.abs().max(1e-3),
                "{above:?}: pixel {i}: {pixel} vs {direct}"
            );
        }
        if above == Outside::Cut {
            assert!(
                note.is_some_and(|n| n.contains("rays jump over them")),
                "the cut window leaves enough tets empty to skip them"
            );
        }
    }
}

/// A wide slab [-6, 6]^2 x [0, 1] of uniform density under a normal sun: the power absorbed
/// in its central 2 x 2 m column, per unit incident power, against plane-parallel
/// adding-doubling values (Prahl's method, iadpython 0.5.3; tests/data/slab_adding_doubling.json,
/// made by tools/slab_reference.py). Pass 1 absorbs by roulette with constant albedo, so the
/// absorbed power of a cell is (1 - a) / a times its scattered power: P's multiple scattering
/// plus the first collisions, a (1 - exp(-b)) per m^2 in closed form.
#[test]
fn total_absorption_of_a_wide_slab_matches_adding_doubling() {
    let table = common::read_json(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/slab_adding_doubling.json"
    ));
    let mut lattice_mesh = Lattice::new(12, 1.0 / 12.0).jitter(0.15, 9).build();
    for p in &mut lattice_mesh.0 {
        *p = DVec3::new(12.0 * p.x - 6.0, 12.0 * p.y - 6.0, p.z);
    }
    let mesh = meshhaze::mesh::TetMesh::new(lattice_mesh.0, lattice_mesh.1).unwrap();
    let loaded = common::field_on(mesh, |_| 1.0);
    let mut compared = 0;
    for case in table["cases"].as_array().unwrap() {
        let (a, b, g) = (
            case["albedo"].as_f64().unwrap(),
            case["optical_thickness"].as_f64().unwrap(),
            case["g"].as_f64().unwrap(),
        );
        // Three cases cover isotropic and forward scattering, thin and thick (the others add
        // time, not coverage).
        let chosen = [(0.9, 1.0, 0.0), (0.99, 4.0, 0.0), (0.9, 1.0, 0.75)];
        if !chosen.contains(&(a, b, g)) {
            continue;
        }
        let spec = SceneSpec {
            range: Some([0.0, 1.0]),
            sigma: Some(a * b),
            kappa: Some(meshhaze::colour::GreyOrColour::Grey((1.0 - a) * b)),
            phase: Some(format!("hg:{g}").parse().unwrap()),
            lights: Some(vec![Light::Sun {
                direction: [0.0, 0.0, -1.0],
                irradiance: 1.0,
                color: meshhaze::colour::Rgb::WHITE,
            }]),
            optical: Some([12, 12, 1]),
            bins: Some([1, 1]),
            rays: Some(2_000_000),
            size: Some([1, 1]),
            ..Default::default()
        };
        let scene = Scene::resolve(spec, &loaded, None).unwrap();
        let result = common::two_pass(&loaded, &scene, None);
        let power = &result.illumination().expect("pass 1 ran").power;
        let central: f64 = [5usize, 6]
            .iter()
            .flat_map(|&i| [5usize, 6].map(move |j| power[i + 12 * j]))
            .sum();
        // P holds what scattered after an earlier scattering; the first collisions of the
        // normal sun's light scatter a (1 - exp(-b)) per m^2 (pass 2 computes that part).
        let first = a * -(-b).exp_m1();
        let absorbed = (1.0 - a) / a * (central / 4.0 + first); // per m^2 of irradiance 1 W/m^2
        let expected = case["absorbed"].as_f64().unwrap();
        eprintln!(
            "slab a {a}, b {b}, g {g}: absorbed {absorbed:.5}, adding-doubling {expected:.5}"
        );
        assert!(
            (absorbed / expected - 1.0).abs() < 0.03,
            "a {a}, b {b}, g {g}: absorbed {absorbed:.5} vs adding-doubling {expected:.5}"
        );
        compared += 1;
    }
    assert_eq!(compared, 3);
}

/// The optical depth from every node to a sun, against the closed form of a uniform box, also
/// for nodes on the boundary faces whose shadow ray runs along the face.
#[test]
fn node_optical_depths_to_a_sun_are_exact_on_the_boundary_too() {
    let loaded = Lattice::new(4, 0.25).jitter(0.15, 2).field(|_| 1.0);
    let index = MeshIndex::build(&loaded.mesh);
    let scene = Scene::resolve(common::thin_box_spec(), &loaded, None).unwrap();
    let medium = meshhaze::optics::medium::TetMedium::new(
        &loaded.mesh,
        &loaded.field,
        &index,
        scene.transfer.clone(),
    );
    let sigma_t = scene.coefficients.sigma_t();
    let shadows = shadows_of(&medium, &scene, sigma_t);
    let (_, depths) = shadows.optical_depths().next().expect("one sun");
    for (i, p) in loaded.mesh.nodes().iter().enumerate() {
        let exact = sigma_t * (1.0 - p.z);
        assert!(
            (f64::from(depths[i]) - exact).abs() < 1e-6,
            "node {i} at {p}: {} vs {exact}",
            depths[i]
        );
    }
}

/// The track-length and the collision estimators of pass 1 estimate the same scattered power
/// per optical voxel (a sun, a sky and a lamp inside the haze, a forward phase function, and
/// a grey plane across the haze that cuts flights, splits forced ones and reflects photons):
/// the per-cell means of 16 runs of each, all 32 with seeds of their own, agree within their
/// standard errors (sum of squared z-scores against the chi-square bound, and no cell beyond
/// 5.5), and the track length's variance is far smaller.
#[test]
fn both_estimators_of_pass_1_agree_and_the_track_length_has_less_variance() {
    use meshhaze::optics::medium::TetMedium;
    use meshhaze::pass::energize::Energize;
    use meshhaze::pass::tally::Estimator;
    use meshhaze::surface::store::SurfaceStore;
    use meshhaze::surface::{Material, SurfaceMeshes, Surfaces, Triangle};

    let lattice = Lattice::new(5, 0.2).jitter(0.15, 11);
    let loaded = lattice.field(|p| TILTED.value(p));
    let index = MeshIndex::build(&loaded.mesh);
    let spec = SceneSpec {
        sigma: Some(3.0),
        kappa: Some(meshhaze::colour::GreyOrColour::Grey(1.0)),
        phase: Some("hg:0.5".parse().unwrap()),
        lights: Some(vec![
            Light::Sun {
                direction: [0.3, 0.2, -1.0],
                irradiance: 1.0,
                color: meshhaze::colour::Rgb::WHITE,
            },
            Light::Sky {
                radiance: 0.3,
                color: meshhaze::colour::Rgb::WHITE,
            },
            Light::Lamp {
                position: [0.5, 0.4, 0.5],
                intensity: 0.2,
                spot: None,
                color: meshhaze::colour::Rgb::WHITE,
            },
        ]),
        optical: Some([3, 3, 3]),
        bins: Some([2, 4]),
        ..Default::default()
    };
    let scene = Scene::resolve(spec, &loaded, None).unwrap();
    let medium = TetMedium::new(&loaded.mesh, &loaded.field, &index, scene.transfer.clone());
    // The plane z = 0.45, off the optical cells' planes (1/3, 2/3), reflectance 0.5.
    let corner = |x: f64, y: f64| DVec3::new(x, y, 0.45);
    let triangle = |vertices| Triangle {
        vertices,
        uv: None,
        material: 0,
    };
    let plane = Surfaces::new(SurfaceMeshes {
        triangles: vec![
            triangle([corner(-1.0, -1.0), corner(2.0, -1.0), corner(2.0, 2.0)]),
            triangle([corner(-1.0, -1.0), corner(2.0, 2.0), corner(-1.0, 2.0)]),
        ],
        materials: vec![Material {
            reflectance: meshhaze::colour::Rgb::grey(0.5),
            texture: None,
        }],
        ..Default::default()
    });
    let store = SurfaceStore::new(&plane, 0.25);
    let cells = scene.grid.count();
    let runs = 16;
    let per_cell = |estimator: Estimator, first_seed: u64| -> Vec<Vec<f64>> {
        (0..runs)
            .map(|run| {
                let pass = Energize {
                    photons: 20_000,
                    seed: first_seed + run,
                    estimator,
                    surfaces: Some((&plane, &store)),
                    surface_offset: 1e-9,
                    ..scene.pass1(&medium)
                };
                let (deposits, _) = pass.run(&|_| true);
                let nb = scene.bins.count();
                (0..cells)
                    .map(|j| deposits.power[j * nb..(j + 1) * nb].iter().sum())
                    .collect()
            })
            .collect()
    };
    let moments = |samples: &[Vec<f64>], j: usize| {
        let n = samples.len() as f64;
        let mean = samples.iter().map(|s| s[j]).sum::<f64>() / n;
        let var = samples.iter().map(|s| (s[j] - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (mean, var / n)
    };
    let collision = per_cell(Estimator::Collision, 1000);
    let track = per_cell(Estimator::TrackLength, 2000);
    let (mut chi2, mut dof, mut worst) = (0.0, 0, 0f64);
    let (mut var_collision, mut var_track) = (0.0, 0.0);
    for j in 0..cells {
        let (mc, vc) = moments(&collision, j);
        let (mt, vt) = moments(&track, j);
        assert!(
            mt > 0.0,
            "cell {j} holds haze and light: track length scored nothing"
        );
        let z2 = (mc - mt).powi(2) / (vc + vt);
        chi2 += z2;
        worst = worst.max(z2.sqrt());
        dof += 1;
        var_collision += vc;
        var_track += vt;
    }
    // Each z-score is Welch's t with about 15 to 30 degrees of freedom (E t^2 <= 1.16): the
    // bound is the mean of the sum plus 6 of its standard deviations.
    let bound = 1.16 * dof as f64 + 6.0 * (2.0 * 1.5 * dof as f64).sqrt();
    assert!(
        chi2 < bound && worst < 5.5,
        "the estimators disagree: sum of z^2 {chi2:.1} over {dof} cells (bound {bound:.1}), \
         worst |z| {worst:.2}"
    );
    let ratio = var_track / var_collision;
    assert!(
        ratio < 0.6,
        "the track length should have far less variance: {ratio:.3} of the collision's"
    );
    println!("sum z^2 {chi2:.1} over {dof} cells, worst |z| {worst:.2}; variance ratio {ratio:.3}");
}

/// Direct single scattering in a uniform cube under an oblique sun against its closed form
/// per pixel (no photons, so pass 2's direct light alone):
///   L = int sigma p E exp(-sigma_t (s - s0)) exp(-sigma_t l(x(s))) ds
/// along each camera ray, l(x) the distance from x out of the cube toward the sun. l is
/// piecewise linear, with kinks on the planes through the cube's edges along the sun, where
/// the nodes' depths interpolate badly; the cells there trace exact shadow rays, and pieces
/// thicker than 0.1 take their direct light at several points.
#[test]
fn direct_light_in_a_cube_under_an_oblique_sun_matches_its_closed_form() {
    let loaded = Lattice::new(6, 1.0 / 6.0).jitter(0.15, 4).field(|_| 1.0);
    let index = MeshIndex::build(&loaded.mesh);
    let (sigma, kappa) = (1.5, 0.5);
    let sun = DVec3::new(0.5, 0.3, -1.0);
    let spec = SceneSpec {
        range: Some([0.0, 1.0]),
        sigma: Some(sigma),
        kappa: Some(meshhaze::colour::GreyOrColour::Grey(kappa)),
        phase: Some("isotropic".parse().unwrap()),
        lights: Some(vec![Light::Sun {
            direction: sun.to_array(),
            irradiance: 1.0,
            color: meshhaze::colour::Rgb::WHITE,
        }]),
        camera_position: Some([-1.5, -5.0, 1.2]),
        focal_point: Some([0.5, 0.5, 0.5]),
        view_angle: Some(22.0),
        size: Some([24, 24]),
        rays: Some(0),
        ..Default::default()
    };
    let scene = Scene::resolve(spec, &loaded, None).unwrap();
    let medium = meshhaze::optics::medium::TetMedium::new(
        &loaded.mesh,
        &loaded.field,
        &index,
        scene.transfer.clone(),
    );
    let sigma_t = sigma + kappa;
    let shadows = shadows_of(&medium, &scene, sigma_t);
    assert!(shadows.refined_cells > 0, "the kinks' cells are refined");
    let toward_sun = -sun.normalize();
    let out_of_cube = |x: DVec3| {
        (0..3)
            .filter(|&a| toward_sun[a] != 0.0)
            .map(|a| {
                let wall = if toward_sun[a] > 0.0 { 1.0 } else { 0.0 };
                (wall - x[a]) / toward_sun[a]
            })
            .fold(f64::INFINITY, f64::min)
            .max(0.0)
    };
    let bounds = loaded.mesh.bounds();
    let (mut worst, mut sum, mut compared) = (0.0f64, 0.0, 0);
    for y in 0..24 {
        for x in 0..24 {
            let ray = scene.camera.ray(x as f64 + 0.5, y as f64 + 0.5);
            let Some((t0, t1)) = bounds.clip_ray(ray.origin, ray.direction) else {
                continue;
            };
            let speed = ray.direction.length();
            let (s0, s1) = (t0.max(0.0) * speed, t1 * speed);
            let steps = 20_000;
            let ds = (s1 - s0) / f64::from(steps);
            let expected: f64 = (0..steps)
                .map(|i| {
                    let s = s0 + (f64::from(i) + 0.5) * ds;
                    let p = ray.origin + ray.direction / speed * s;
                    (-sigma_t * (s - s0) - sigma_t * out_of_cube(p)).exp()
                })
                .sum::<f64>()
                * ds
                * sigma
                / (4.0 * std::f64::consts::PI);
            if expected < 1e-3 {
                continue;
            }
            let got = meshhaze::pass::render::radiance(
                &medium,
                scene.render_coefficients,
                Gather {
                    store: None,
                    direct: Some((&shadows, scene.phase)),
                },
                None,
                meshhaze::colour::Rgb::BLACK,
                ray,
            )
            .radiance
            .0[0];
            let error = got / expected - 1.0;
            worst = worst.max(error.abs());
            sum += error;
            compared += 1;
        }
    }
    // With refined cells and thick pieces taken at several points: worst 0.64 %, mean
    // -0.10 %. Interpolated everywhere and one point per piece (the depth to the sun changes
    // by up to 1.2 across a piece here): worst 25 %, mean +5.1 %.
    let mean = sum / f64::from(compared);
    assert!(compared > 100, "{compared} pixels see the cube");
    assert!(
        worst < 0.015 && mean.abs() < 0.004,
        "worst {worst:.3e}, mean {mean:+.3e} over {compared} pixels"
    );
}

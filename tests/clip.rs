//! Selection in space (`--clip-plane`, `--clip-box`): the haze is 0 outside the kept region
//! and cut exactly where a tet straddles a plane, against the closed form of pure absorption
//! through a linear field; a clipped illumination is not taken for an unclipped scene.

mod common;

use common::Lattice;
use glam::DVec3;
use meshhaze::colour::GreyOrColour;
use meshhaze::scene::{Scene, SceneSpec};

/// Pure absorption through v = 2x - y + z / 2 + 1/2 on a jittered lattice of the unit cube,
/// the window [-1, 4] holding every value (rho = (v + 1) / 5, linear along a ray), clipped by
/// a slanted plane and a box: each pixel's transmittance is exp(-kappa L mean rho) over the
/// part of its ray inside the cube, the box and the plane's side, to 1e-4.
#[test]
fn a_clipped_field_absorbs_only_inside_the_region() {
    let lattice = common::jittered_cube();
    let linear = common::ABSORBING;
    let loaded = lattice.field(|p| linear.value(p));
    let kappa = 3.0;
    let (point, normal) = (DVec3::new(0.5, 0.5, 0.5), DVec3::new(1.0, 0.3, -0.4));
    let (box_min, box_max) = (DVec3::new(-1.0, 0.1, 0.15), DVec3::new(0.8, 2.0, 2.0));
    let spec = common::side_view(
        SceneSpec {
            range: Some([-1.0, 4.0]),
            sigma: Some(0.0),
            kappa: Some(meshhaze::colour::GreyOrColour::Grey(kappa)),
            background: Some(GreyOrColour::Grey(1.0)),
            clip_planes: Some(vec![[
                point.x, point.y, point.z, normal.x, normal.y, normal.z,
            ]]),
            clip_box: Some([
                box_min.x, box_min.y, box_min.z, box_max.x, box_max.y, box_max.z,
            ]),
            ..Default::default()
        },
        40,
    );
    let scene = Scene::resolve(spec, &loaded, None).unwrap();
    let result = common::two_pass(&loaded, &scene, None);
    let cube = loaded.mesh.bounds();
    let (mut through, mut cut, mut clipped_away) = (0, 0, 0);
    for y in 0..40 {
        for x in 0..40 {
            let ray = scene.camera.ray(x as f64 + 0.5, y as f64 + 0.5);
            // The ray's interval in the cube, then in the box, then on the plane's side.
            let mut span = cube
                .clip_ray(ray.origin, ray.direction)
                .map(|(a, b)| (a.max(0.0), b));
            let in_cube = span.is_some_and(|(a, b)| b > a);
            for k in 0..3 {
                let (o, d) = (ray.origin[k], ray.direction[k]);
                span = span.and_then(|(a, b)| {
                    if d == 0.0 {
                        return (o >= box_min[k] && o <= box_max[k]).then_some((a, b));
                    }
                    let (t0, t1) = ((box_min[k] - o) / d, (box_max[k] - o) / d);
                    Some((a.max(t0.min(t1)), b.min(t0.max(t1))))
                });
            }
            span = span.map(|(a, b)| {
                let s = normal.dot(ray.origin - point);
                let d = normal.dot(ray.direction);
                let t = -s / d;
                if d > 0.0 {
                    (a.max(t), b)
                } else {
                    (a, b.min(t))
                }
            });
            let expected = match span.filter(|(a, b)| b > a) {
                None => {
                    clipped_away += usize::from(in_cube);
                    1.0
                }
                Some((a, b)) => {
                    through += 1;
                    cut += usize::from(in_cube);
                    let rho = |t: f64| (linear.value(ray.at(t)) + 1.0) / 5.0;
                    let length = (b - a) * ray.direction.length();
                    (-kappa * length * 0.5 * (rho(a) + rho(b))).exp()
                }
            };
            let got = f64::from(result.image.pixel(x, y)[0]);
            assert!(
                (got - expected).abs() < 1e-4,
                "pixel ({x}, {y}): {got} vs {expected}"
            );
        }
    }
    assert!(
        through > 100 && cut > 100 && clipped_away > 100,
        "{through} rays through the region, {clipped_away} through the cube but not it"
    );
}

/// A clip region changes the medium's fingerprint: an illumination saved with one is refused
/// for the unclipped scene, and the scene file keeps the planes.
#[test]
fn a_clipped_illumination_is_refused_for_another_region() {
    let loaded = Lattice::new(4, 0.25).field(|p| p.x + p.y);
    let spec = |clip: Option<[f64; 6]>| SceneSpec {
        clip_planes: clip.map(|c| vec![c]),
        rays: Some(2_000),
        size: Some([8, 8]),
        ..Default::default()
    };
    let clipped =
        Scene::resolve(spec(Some([0.5, 0.5, 0.5, 1.0, 0.0, 0.0])), &loaded, None).unwrap();
    let plain = Scene::resolve(spec(None), &loaded, None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("clipped.illum");
    let run = common::two_pass(&loaded, &clipped, None);
    run.renderer.save_illumination(&path).unwrap();
    let mut other = meshhaze::renderer::Renderer::new(
        meshhaze::renderer::Field::mesh(loaded.clone()),
        None,
        plain,
    )
    .unwrap();
    let refused = other.use_illumination(&path).unwrap_err().to_string();
    assert!(refused.contains("mesh, values and transfer"), "{refused}");
    let text = clipped.spec.to_toml();
    assert!(text.contains("clip_planes"), "{text}");
}

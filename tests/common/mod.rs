//! Test meshes made in Rust (no Python needed for `cargo test`): Kuhn lattices of a box,
//! optionally jittered, with a hole, or far from the origin, and brute-force oracles.
#![allow(dead_code)] // each test binary uses a different part of this module

use glam::DVec3;
use meshhaze::accel::{MeshIndex, Ray, Segment, TetWalker};
use meshhaze::field::NodalField;
use meshhaze::geometry::Bounds;
use meshhaze::mesh::TetMesh;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// A Kuhn (Freudenthal) lattice: n^3 cubes of side h, each cut into the six tets around its
/// main diagonal, which is conforming across cubes. Interior nodes move by up to
/// `jitter * h` per axis (the box faces stay flat); cubes of the middle third are removed
/// when `hole` is set (a non-convex mesh with an inner boundary).
pub struct Lattice {
    pub n: usize,
    pub h: f64,
    pub jitter: f64,
    pub seed: u64,
    pub hole: bool,
    pub offset: DVec3,
}

impl Lattice {
    pub fn new(n: usize, h: f64) -> Lattice {
        Lattice {
            n,
            h,
            jitter: 0.0,
            seed: 1,
            hole: false,
            offset: DVec3::ZERO,
        }
    }

    pub fn jitter(mut self, jitter: f64, seed: u64) -> Lattice {
        self.jitter = jitter;
        self.seed = seed;
        self
    }

    pub fn hole(mut self) -> Lattice {
        self.hole = true;
        self
    }

    pub fn offset(mut self, offset: DVec3) -> Lattice {
        self.offset = offset;
        self
    }

    pub fn in_hole(&self, i: usize, j: usize, k: usize) -> bool {
        let (lo, hi) = (self.n / 3, self.n - self.n / 3);
        self.hole && [i, j, k].iter().all(|&c| c >= lo && c < hi)
    }

    /// Nodes and tets (orientation as it falls: the mesh fixes it).
    pub fn build(&self) -> (Vec<DVec3>, Vec<[u32; 4]>) {
        let n = self.n;
        let m = n + 1;
        let mut rng = StdRng::seed_from_u64(self.seed);
        let mut nodes = Vec::with_capacity(m * m * m);
        for k in 0..m {
            for j in 0..m {
                for i in 0..m {
                    let mut p = DVec3::new(i as f64, j as f64, k as f64) * self.h;
                    let interior = [i, j, k].iter().all(|&c| c > 0 && c < n);
                    if interior && self.jitter > 0.0 {
                        let r = self.jitter * self.h;
                        p += DVec3::new(
                            rng.random_range(-r..r),
                            rng.random_range(-r..r),
                            rng.random_range(-r..r),
                        );
                    }
                    nodes.push(p + self.offset);
                }
            }
        }
        let id = |i: usize, j: usize, k: usize| (i + m * (j + m * k)) as u32;
        let mut tets = Vec::with_capacity(6 * n * n * n);
        const AXES: [[usize; 3]; 6] = [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ];
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    if self.in_hole(i, j, k) {
                        continue;
                    }
                    for axes in AXES {
                        let mut c = [i, j, k];
                        let mut tet = [id(c[0], c[1], c[2]); 4];
                        for (step, &axis) in axes.iter().enumerate() {
                            c[axis] += 1;
                            tet[step + 1] = id(c[0], c[1], c[2]);
                        }
                        tets.push(tet);
                    }
                }
            }
        }
        (nodes, tets)
    }

    /// The lattice with node values `value(p)`, as a loaded field.
    pub fn field(&self, value: impl Fn(DVec3) -> f64) -> meshhaze::io::FieldMesh {
        field_on(self.mesh(), value)
    }

    pub fn mesh(&self) -> TetMesh {
        let (nodes, tets) = self.build();
        let mesh = TetMesh::new(nodes, tets).unwrap();
        mesh.validate().unwrap();
        mesh
    }
}

/// |E| of the softened dipole of BENCHMARK.md.
pub fn dipole(p: DVec3) -> f64 {
    let charges = [
        (1.0, DVec3::new(0.0, 0.0, 0.35)),
        (-1.0, DVec3::new(0.0, 0.0, -0.35)),
    ];
    let e: DVec3 = charges
        .iter()
        .map(|&(q, c)| {
            let r = p - c;
            q * r / (r.length_squared() + 0.08 * 0.08).powf(1.5)
        })
        .sum();
    e.length()
}

/// A mesh with node values `value(p)`, as a loaded field.
pub fn field_on(mesh: TetMesh, value: impl Fn(DVec3) -> f64) -> meshhaze::io::FieldMesh {
    let values = mesh.nodes().iter().map(|&p| value(p)).collect();
    meshhaze::io::FieldMesh {
        path: "generated".into(),
        topology: meshhaze::io::topology_fingerprint(
            mesh.nodes(),
            &mesh.tets().collect::<Vec<_>>(),
        ),
        field: NodalField::new("v", values),
        mesh: mesh.into(),
        cell_counts: Default::default(),
        skipped_cells: 0,
        split_cells: Default::default(),
        polyhedron_tets: 0,
        parents: None,
        arrays: Vec::new(),
        times: Default::default(),
        scatter: None,
        source: meshhaze::io::Association::Point,
        non_finite: Default::default(),
    }
}

/// A test-data oracle: the JSON document in the file at `path`.
pub fn read_json(path: impl AsRef<std::path::Path>) -> serde_json::Value {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The numbers of a JSON array, nested rows flattened (test-data oracles).
pub fn json_floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("a JSON array")
        .iter()
        .flat_map(|x| match x.as_array() {
            Some(row) => row.iter().map(|y| y.as_f64().expect("a number")).collect(),
            None => vec![x.as_f64().expect("a number")],
        })
        .collect()
}

/// A JSON array of [x, y, z] rows as points.
pub fn json_points(v: &serde_json::Value) -> Vec<DVec3> {
    json_floats(v)
        .chunks_exact(3)
        .map(|c| DVec3::new(c[0], c[1], c[2]))
        .collect()
}

/// A JSON array of rows of four integers (tets by node index or tag).
pub fn json_tets(v: &serde_json::Value) -> Vec<[u64; 4]> {
    v.as_array()
        .expect("a JSON array")
        .iter()
        .map(|t| {
            let row = t.as_array().expect("a row");
            std::array::from_fn(|k| row[k].as_u64().expect("an index"))
        })
        .collect()
}

/// Camera-like rays of the benches: from points around (0, -4.5, 1.2) towards random points
/// of `bounds`.
pub fn camera_like_rays(rng: &mut StdRng, bounds: &Bounds, n: usize) -> Vec<Ray> {
    (0..n)
        .map(|_| {
            let target = random_point_in(rng, bounds);
            let origin = DVec3::new(rng.random_range(-0.5..0.5), -4.5, 1.2);
            Ray::new(origin, (target - origin).normalize())
        })
        .collect()
}

/// The tets the rays cross, in all (the walk benches' throughput unit).
pub fn tet_crossings(walker: &TetWalker, rays: &[Ray]) -> u64 {
    rays.iter()
        .map(|&r| walker.walk(r, 0.0, f64::INFINITY).count() as u64)
        .sum()
}

/// Walks every ray to its end, summing the segments' exit values (the walk benches' work).
pub fn walk_all(walker: &TetWalker, rays: &[Ray]) -> f64 {
    rays.iter()
        .map(|&r| {
            walker
                .walk(r, 0.0, f64::INFINITY)
                .map(|s| s.v_out)
                .sum::<f64>()
        })
        .sum()
}

/// A linear field v = a . (x - origin) + b sampled at the nodes.
pub struct Linear {
    pub a: DVec3,
    pub b: f64,
    pub origin: DVec3,
}

impl Linear {
    pub fn value(&self, p: DVec3) -> f64 {
        self.a.dot(p - self.origin) + self.b
    }

    pub fn field(&self, mesh: &TetMesh) -> NodalField {
        NodalField::new(
            "linear",
            mesh.nodes().iter().map(|&p| self.value(p)).collect(),
        )
    }

    /// The exact integral of v ds over t in [t0, t1] along the ray.
    pub fn integral(&self, ray: &Ray, t0: f64, t1: f64) -> f64 {
        let speed = ray.direction.length();
        let at_origin = self.value(ray.origin);
        let slope = self.a.dot(ray.direction);
        speed * (at_origin * (t1 - t0) + 0.5 * slope * (t1 * t1 - t0 * t0))
    }
}

/// The linear field of the pure-absorption tests, v = 2x - y + z / 2 + 1/2.
pub const ABSORBING: Linear = Linear {
    a: DVec3::new(2.0, -1.0, 0.5),
    b: 0.5,
    origin: DVec3::ZERO,
};

/// The Kuhn lattice of the unit cube, 6 cells a side, its inner nodes jittered by 0.15 of a
/// cell (seed 3), that many walk, flight and absorption tests share.
pub fn jittered_cube() -> Lattice {
    Lattice::new(6, 1.0 / 6.0).jitter(0.15, 3)
}

/// The transmittance of the camera ray through pixel (x, y) (its centre) across the box
/// `bounds` filled with this linear field under pure absorption kappa, in closed form
/// (the mean density of a linear value over a segment): None where the ray misses the box.
pub fn pure_absorption(
    linear: &Linear,
    scene: &meshhaze::scene::Scene,
    bounds: &Bounds,
    kappa: f64,
    (x, y): (usize, usize),
) -> Option<f64> {
    let ray = scene.camera.ray(x as f64 + 0.5, y as f64 + 0.5);
    let (t0, t1) = bounds
        .clip_ray(ray.origin, ray.direction)
        .filter(|&(t0, t1)| t1 > t0.max(0.0))?;
    let t0 = t0.max(0.0);
    let length = (t1 - t0) * ray.direction.length();
    let mean = scene
        .transfer
        .mean_density(linear.value(ray.at(t0)), linear.value(ray.at(t1)));
    Some((-kappa * length * mean).exp())
}

/// Sum of v ds over the walk's segments (exact for linear v per segment).
pub fn walk_integral(segments: &[Segment], ray: &Ray) -> f64 {
    let speed = ray.direction.length();
    segments
        .iter()
        .map(|s| (s.t_out - s.t_in) * speed * 0.5 * (s.v_in + s.v_out))
        .sum()
}

/// Walks a ray and checks the invariants every walk must keep: no recoveries, segments
/// in order with t_in < t_out, each starting where the last ended unless it left the mesh.
pub fn walk_checked(
    mesh: &TetMesh,
    field: &NodalField,
    index: &MeshIndex,
    ray: Ray,
    t_min: f64,
    t_max: f64,
) -> Vec<Segment> {
    let walker = TetWalker::new(mesh, field.values(), index);
    let mut walk = walker.walk(ray, t_min, t_max);
    let segments: Vec<Segment> = walk.by_ref().collect();
    assert_eq!(walk.recoveries(), 0, "the walk had to recover: {ray:?}");
    for pair in segments.windows(2) {
        assert!(pair[1].t_in >= pair[0].t_out, "segments overlap: {pair:?}");
    }
    for s in &segments {
        assert!(
            s.t_out > s.t_in && s.t_in >= t_min && s.t_out <= t_max,
            "{s:?}"
        );
        check_corners(mesh, s, &ray);
    }
    segments
}

/// A segment's corner weights are its tet's barycentric coordinates along it: at its ends
/// and middle they are non-negative, sum to 1 and place the point on the ray (to rounding
/// of the mesh's size and of coordinates far from the origin).
fn check_corners(mesh: &TetMesh, s: &Segment, ray: &Ray) {
    let corners = s.corners.expect("a walk through tets gives corner weights");
    let mut nodes = corners.nodes;
    let mut tet = mesh.tet(s.tet);
    nodes.sort_unstable();
    tet.sort_unstable();
    assert_eq!(nodes, tet, "{s:?}");
    let base = mesh.nodes()[corners.nodes[0] as usize];
    let scale = mesh.bounds().diagonal().length();
    for t in [s.t_in, 0.5 * (s.t_in + s.t_out), s.t_out] {
        let w = corners.weights_at(t);
        assert!(w.iter().all(|&x| x >= 0.0), "{s:?} at {t}: {w:?}");
        assert!((w.iter().sum::<f64>() - 1.0).abs() <= 1e-12, "{s:?}: {w:?}");
        let placed: DVec3 = (0..4)
            .map(|k| w[k] * (mesh.nodes()[corners.nodes[k] as usize] - base))
            .sum();
        let on_ray = ray.at(t) - base;
        let rounding = 1e-12 * (ray.origin.abs().max_element() + (t * ray.direction).length());
        assert!(
            (placed - on_ray).length() <= 1e-9 * scale + rounding,
            "{s:?} at {t}: weights place {placed}, the ray is at {on_ray}"
        );
    }
}

/// Brute force: the interval of t where the ray is inside tet t (clipping by its four face
/// planes, f64), or None.
pub fn clip_to_tet(mesh: &TetMesh, t: u32, ray: &Ray) -> Option<(f64, f64)> {
    let p = mesh.tet_points(t);
    let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
    for f in 0..4 {
        let [a, b, c] = meshhaze::mesh::FACE_VERTICES[f].map(|i| p[i]);
        let normal = (b - a).cross(c - a); // outward
        let distance = normal.dot(ray.origin - a); // > 0 outside
        let rate = normal.dot(ray.direction);
        if rate == 0.0 {
            if distance > 0.0 {
                return None;
            }
        } else {
            let t = -distance / rate;
            if rate > 0.0 {
                t1 = t1.min(t);
            } else {
                t0 = t0.max(t);
            }
        }
    }
    (t0 < t1).then_some((t0, t1))
}

/// The brute-force covered length of the ray in [t_min, t_max] (union of tet intervals;
/// tets do not overlap, so the sum).
pub fn brute_length(mesh: &TetMesh, ray: &Ray, t_min: f64, t_max: f64) -> f64 {
    (0..mesh.tet_count() as u32)
        .filter_map(|t| clip_to_tet(mesh, t, ray))
        .map(|(a, b)| (b.min(t_max) - a.max(t_min)).max(0.0))
        .sum::<f64>()
}

pub fn random_point_in(rng: &mut StdRng, bounds: &Bounds) -> DVec3 {
    let d = bounds.diagonal();
    bounds.min
        + DVec3::new(
            rng.random::<f64>() * d.x,
            rng.random::<f64>() * d.y,
            rng.random::<f64>() * d.z,
        )
}

pub fn random_unit(rng: &mut StdRng) -> DVec3 {
    loop {
        let v = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let l = v.length_squared();
        if l > 1e-6 && l <= 1.0 {
            return v / l.sqrt();
        }
    }
}

/// The thin box of the single-scattering tests: uniform density 1 in [0, 1]^3 with
/// sigma = 0.02 and kappa = 0.08 (albedo 0.2, sigma_t = 0.1: double scattering ~1 % of
/// single), isotropic, a sun straight down with E = 1, seen along +y by a far, narrow camera
/// one pixel wide and eight high.
pub fn thin_box_spec() -> meshhaze::scene::SceneSpec {
    meshhaze::scene::SceneSpec {
        range: Some([0.0, 1.0]),
        sigma: Some(THIN_BOX.0),
        kappa: Some(meshhaze::colour::GreyOrColour::Grey(THIN_BOX.1)),
        phase: Some("isotropic".parse().unwrap()),
        lights: Some(vec![meshhaze::light::Light::Sun {
            direction: [0.0, 0.0, -1.0],
            irradiance: 1.0,
            color: meshhaze::colour::Rgb::WHITE,
        }]),
        camera_position: Some([0.5, -200.0, 0.5]),
        focal_point: Some([0.5, 0.5, 0.5]),
        view_angle: Some(0.25),
        size: Some([1, 8]),
        ..Default::default()
    }
}

/// (sigma, kappa) of [`thin_box_spec`].
pub const THIN_BOX: (f64, f64) = (0.02, 0.08);

/// For the rows 1 to 6 of the thin-box image: (row, height z where the ray enters, single-
/// scattering radiance L = sigma E e^(-sigma_t (1 - z)) / (4 pi) (1 - e^(-sigma_t)) / sigma_t).
pub fn thin_box_expected(
    camera: &meshhaze::camera::Camera,
    bounds: &Bounds,
) -> Vec<(usize, f64, f64)> {
    let (sigma, kappa) = THIN_BOX;
    let sigma_t = sigma + kappa;
    (1..7)
        .map(|y| {
            let ray = camera.ray(0.5, y as f64 + 0.5);
            let (t0, _) = bounds
                .clip_ray(ray.origin, ray.direction)
                .expect("the row sees the box");
            let z = ray.at(t0).z;
            let radiance = sigma / (4.0 * std::f64::consts::PI)
                * (-sigma_t * (1.0 - z)).exp()
                * (1.0 - (-sigma_t).exp())
                / sigma_t;
            (y, z, radiance)
        })
        .collect()
}

/// Pass 1's deposited `power` converted to the store pass 2 gathers, as a run converts it:
/// S_j = sigma times the density integral of each optical voxel, Ls = Phi P / S_j.
pub fn illumination_from(
    medium: &dyn meshhaze::optics::medium::Medium,
    scene: &meshhaze::scene::Scene,
    power: Vec<f64>,
) -> meshhaze::pass::illumination::Illumination {
    let channels = scene.channels();
    let (integrals, _) = scene.grid.density_integrals(medium, channels);
    let sigma_s = integrals
        .iter()
        .map(|i| scene.coefficients.sigma * i)
        .collect();
    let matrix = scene.bins.phase_matrix(&scene.phase, 3);
    meshhaze::pass::illumination::Illumination::new(
        scene.grid, scene.bins, channels, power, sigma_s, &matrix,
    )
}

/// What the node shadows of `scene`'s suns and lamps need: its lights, no surfaces, its
/// extinction.
pub fn direct_light(scene: &meshhaze::scene::Scene) -> meshhaze::pass::direct::DirectLight<'_> {
    meshhaze::pass::direct::DirectLight {
        lights: &scene.lights,
        surfaces: None,
        sigma_t: scene.coefficients.sigma_t(),
        extra: scene.coefficients.extra_kappa,
    }
}

/// Pass 2 of `scene` through `medium`, without surfaces, gathering a pass 1's `illumination`
/// and the direct light through `shadows` (the benches' render).
pub fn render_from(
    medium: &dyn meshhaze::optics::medium::Medium,
    scene: &meshhaze::scene::Scene,
    illumination: &meshhaze::pass::illumination::Illumination,
    shadows: &meshhaze::pass::node_shadows::NodeShadows,
) -> meshhaze::image::Image {
    use meshhaze::pass::render::{Gather, render};
    render(
        medium,
        scene.render_coefficients,
        Gather {
            store: Some(illumination),
            direct: Some((shadows, scene.phase)),
        },
        None,
        &scene.camera,
        &scene.render,
        &|_| true,
    )
    .0
}

/// ln Gamma(x) for x > 0 (Lanczos, g = 7, 9 terms; ~1e-15 relative).
pub fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, &c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularised upper incomplete gamma function Q(a, x) (series for x < a + 1, continued
/// fraction otherwise; Numerical Recipes' gammq).
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let prefactor = (-x + a * x.ln() - ln_gamma(a)).exp();
    if x < a + 1.0 {
        let (mut sum, mut term, mut n) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            n += 1.0;
            term *= x / n;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        1.0 - sum * prefactor
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            d = if d.abs() < tiny { tiny } else { d };
            c = b + an / c;
            c = if c.abs() < tiny { tiny } else { c };
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-15 {
                break;
            }
        }
        prefactor * h
    }
}

/// The p-value of observed counts against expected ones (cells expecting fewer than 5
/// pooled into one): Q((dof - 1) / 2, chi^2 / 2); 0 for counts where nothing is expected.
/// Prints the cells when p < 0.01, so that every test at that level or below shows them
/// when it fails.
pub fn chi_square_p(observed: &[f64], expected: &[f64]) -> f64 {
    let (mut chi2, mut dof) = (0.0, 0usize);
    let (mut pooled_obs, mut pooled_exp) = (0.0, 0.0);
    for (o, e) in observed.iter().zip(expected) {
        if *e < 5.0 {
            pooled_obs += o;
            pooled_exp += e;
        } else {
            chi2 += (o - e) * (o - e) / e;
            dof += 1;
        }
    }
    if pooled_exp >= 5.0 {
        chi2 += (pooled_obs - pooled_exp).powi(2) / pooled_exp;
        dof += 1;
    } else if pooled_obs > 0.0 && pooled_exp == 0.0 {
        return 0.0; // samples where the pdf is zero
    }
    assert!(dof >= 2, "{dof} cells after pooling: nothing to test");
    let p = gamma_q((dof - 1) as f64 / 2.0, chi2 / 2.0);
    if p < 0.01 {
        eprintln!("chi2 {chi2:.1}, dof {dof}\nobserved {observed:?}\nexpected {expected:?}");
    }
    p
}

/// A render of a mesh field as the binary makes it, and the renderer that made it.
pub struct Run {
    pub image: meshhaze::image::Image,
    pub report: meshhaze::report::RunReport,
    pub renderer: meshhaze::renderer::Renderer,
}

impl Run {
    /// Pass 1's store, where one ran.
    pub fn illumination(&self) -> Option<&meshhaze::pass::illumination::Illumination> {
        self.renderer.illumination()
    }
}

/// A renderer of `loaded` (copied) with `scene`.
fn renderer_of(
    loaded: &meshhaze::io::FieldMesh,
    scene: &meshhaze::scene::Scene,
    surfaces: Option<std::sync::Arc<meshhaze::surface::Surfaces>>,
) -> meshhaze::renderer::Renderer {
    use meshhaze::renderer::{Field, Renderer};
    Renderer::new(Field::mesh(loaded.clone()), surfaces, scene.clone())
        .expect("a scene resolved for this field")
}

/// The two-pass method on `loaded` (copied) with `scene`: prepared, illuminated, rendered
/// from the scene's view.
pub fn two_pass(
    loaded: &meshhaze::io::FieldMesh,
    scene: &meshhaze::scene::Scene,
    surfaces: Option<std::sync::Arc<meshhaze::surface::Surfaces>>,
) -> Run {
    use meshhaze::renderer::Silent;
    let mut renderer = renderer_of(loaded, scene, surfaces);
    renderer
        .illuminate(&Silent)
        .expect("pass 1 runs to its end without a cancel");
    let rendered = renderer
        .render(&renderer.default_view(), &Silent)
        .expect("the scene's view");
    Run {
        image: rendered.image,
        report: rendered.report,
        renderer,
    }
}

/// The reference path tracer on `loaded` (copied) with `scene`.
pub fn path_trace(
    loaded: &meshhaze::io::FieldMesh,
    scene: &meshhaze::scene::Scene,
    surfaces: Option<std::sync::Arc<meshhaze::surface::Surfaces>>,
) -> Run {
    use meshhaze::renderer::Silent;
    let renderer = renderer_of(loaded, scene, surfaces);
    let traced = renderer
        .path_trace(&renderer.default_view(), &Silent)
        .expect("the scene's view");
    Run {
        image: traced.image,
        report: traced.report,
        renderer,
    }
}

/// The one value per pixel of a grey image (its R channel), after checking that every pixel's
/// three channels are the same: a scene without colour renders grey.
pub fn grey(image: &meshhaze::image::Image) -> Vec<f32> {
    image
        .rgb()
        .enumerate()
        .map(|(i, [r, g, b])| {
            assert!(r == g && g == b, "pixel {i} is not grey: {r} {g} {b}");
            r
        })
        .collect()
}

/// The side view of the unit-cube lattice tests: from (0.5, -2.5, 0.6) toward
/// (0.5, 0.5, 0.45), +z up, 40 degrees, `size` x `size` pixels.
pub fn side_view(spec: meshhaze::scene::SceneSpec, size: usize) -> meshhaze::scene::SceneSpec {
    meshhaze::scene::SceneSpec {
        camera_position: Some([0.5, -2.5, 0.6]),
        focal_point: Some([0.5, 0.5, 0.45]),
        view_up: Some([0.0, 0.0, 1.0]),
        view_angle: Some(40.0),
        size: Some([size, size]),
        ..spec
    }
}

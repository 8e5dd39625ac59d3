//! Solid surfaces (DESIGN.md §3): triangles from OBJ or glTF, one BVH over all of them
//! (obvhs, f32 boxes in the mesh-centred frame), a watertight ray-triangle test in f64, and
//! Lambertian reflectance, optionally from a texture.
//!
//! Surfaces are two-sided: a ray meets a triangle from either side and the shading normal is
//! the geometric normal turned toward the ray. Reflectance is one number per point (the
//! renderer is grey): the Rec. 709 luminance 0.2126 R + 0.7152 G + 0.0722 B of the colour.

pub mod store;

use std::time::Duration;

use glam::{DVec2, DVec3};
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::builder::build_bvh2;
use obvhs::ray::{Ray as BvhRay, RayHit};

use crate::accel::Ray;
use crate::accel::frame::Frame;
use crate::colour::Rgb;
use crate::geometry::Bounds;

/// A texture in linear RGB, row 0 at the top (v = 0 in glTF).
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    pub width: usize,
    pub height: usize,
    pub texels: Vec<[f32; 3]>,
}

impl Texture {
    /// Bilinear lookup with wrapping (glTF's default sampler: repeat).
    pub fn sample(&self, uv: DVec2) -> Rgb {
        let x = uv.x * self.width as f64 - 0.5;
        let y = uv.y * self.height as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let at = |i: f64, j: f64| {
            let i = i.rem_euclid(self.width as f64) as usize % self.width;
            let j = j.rem_euclid(self.height as f64) as usize % self.height;
            Rgb(self.texels[j * self.width + i].map(f64::from))
        };
        (1.0 - fy) * ((1.0 - fx) * at(x0, y0) + fx * at(x0 + 1.0, y0))
            + fy * ((1.0 - fx) * at(x0, y0 + 1.0) + fx * at(x0 + 1.0, y0 + 1.0))
    }
}

/// Diffuse reflectance per channel: a factor, times a texture where there is one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    pub reflectance: Rgb,
    pub texture: Option<usize>,
}

/// One triangle of a surface, in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    pub vertices: [DVec3; 3],
    pub uv: Option<[DVec2; 3]>,
    pub material: u32,
}

impl Triangle {
    pub fn area(&self) -> f64 {
        let [a, b, c] = self.vertices;
        0.5 * (b - a).cross(c - a).length()
    }

    /// Unit geometric normal by the right-hand rule (zero for a degenerate triangle).
    pub fn normal(&self) -> DVec3 {
        let [a, b, c] = self.vertices;
        (b - a).cross(c - a).normalize_or_zero()
    }
}

/// A named part of the scene's surfaces (an OBJ object or group, a glTF mesh).
#[derive(Debug, Clone, PartialEq)]
pub struct SurfacePart {
    pub name: String,
    pub triangles: usize,
    pub area: f64,
}

/// Triangles with their materials, loaded from one or more files.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SurfaceMeshes {
    pub triangles: Vec<Triangle>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub parts: Vec<SurfacePart>,
}

impl SurfaceMeshes {
    /// Appends another set, renumbering its materials and textures.
    pub fn append(&mut self, other: SurfaceMeshes) {
        let (m0, t0) = (self.materials.len() as u32, self.textures.len());
        self.triangles
            .extend(other.triangles.into_iter().map(|t| Triangle {
                material: t.material + m0,
                ..t
            }));
        self.materials
            .extend(other.materials.into_iter().map(|m| Material {
                texture: m.texture.map(|i| i + t0),
                ..m
            }));
        self.textures.extend(other.textures);
        self.parts.extend(other.parts);
    }

    /// FNV-1a over everything pass 1 sees of the surfaces: each triangle's vertices, texture
    /// coordinates and material, each material's reflectance and texture, each texture's
    /// size and texels (the parts' names are left out: they change no light).
    pub fn fingerprint(&self) -> u64 {
        let mut hash = crate::hash::Fnv1a::default();
        hash.u64(self.triangles.len() as u64);
        for t in &self.triangles {
            for v in t.vertices {
                hash.f64(v.x).f64(v.y).f64(v.z);
            }
            match t.uv {
                Some(uv) => {
                    hash.u64(1);
                    for c in uv {
                        hash.f64(c.x).f64(c.y);
                    }
                }
                None => {
                    hash.u64(0);
                }
            }
            hash.u64(u64::from(t.material));
        }
        hash.u64(self.materials.len() as u64);
        for m in &self.materials {
            let [r, g, b] = m.reflectance.0;
            hash.f64(r)
                .f64(g)
                .f64(b)
                .u64(m.texture.map_or(u64::MAX, |i| i as u64));
        }
        hash.u64(self.textures.len() as u64);
        for t in &self.textures {
            hash.u64(t.width as u64).u64(t.height as u64);
            for texel in t.texels.iter().flatten() {
                hash.bytes(&texel.to_le_bytes());
            }
        }
        hash.finish()
    }

    /// Whether some material or texture reflects the channels differently.
    pub fn is_chromatic(&self) -> bool {
        self.materials.iter().any(|m| !m.reflectance.is_grey())
            || self
                .textures
                .iter()
                .any(|t| t.texels.iter().any(|c| c[0] != c[1] || c[1] != c[2]))
    }

    /// Every material's reflectance replaced (`--reflectance`), textures dropped.
    pub fn override_reflectance(&mut self, reflectance: Rgb) {
        for m in &mut self.materials {
            *m = Material {
                reflectance,
                texture: None,
            };
        }
    }
}

/// Where a ray meets a surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceHit {
    pub t: f64,
    pub triangle: u32,
    /// Barycentric coordinates of the hit: p = (1 - b1 - b2) v0 + b1 v1 + b2 v2.
    pub b1: f64,
    pub b2: f64,
}

/// Watertight ray-triangle intersection (Woop, Benthin and Wald, JCGT 2013) in f64: the ray
/// is sheared so it runs along +z, and the hit is decided by the signs of three 2D edge
/// functions, evaluated identically for an edge shared by two triangles, so a ray through an
/// edge or a vertex never slips between them. Returns (t, b1, b2) for t in (t_min, t_max).
pub fn intersect_triangle(
    ray: &Ray,
    v: &[DVec3; 3],
    t_min: f64,
    t_max: f64,
) -> Option<(f64, f64, f64)> {
    let d = ray.direction;
    let kz = if d.x.abs() > d.y.abs() {
        if d.x.abs() > d.z.abs() { 0 } else { 2 }
    } else if d.y.abs() > d.z.abs() {
        1
    } else {
        2
    };
    let mut kx = (kz + 1) % 3;
    let mut ky = (kx + 1) % 3;
    if d[kz] < 0.0 {
        std::mem::swap(&mut kx, &mut ky);
    }
    let (sx, sy, sz) = (d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]);
    let rel = v.map(|p| p - ray.origin);
    let shear = |p: DVec3| (p[kx] - sx * p[kz], p[ky] - sy * p[kz], p[kz]);
    let ((ax, ay, az), (bx, by, bz), (cx, cy, cz)) = (shear(rel[0]), shear(rel[1]), shear(rel[2]));
    let u = cx * by - cy * bx;
    let w_v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    if (u < 0.0 || w_v < 0.0 || w < 0.0) && (u > 0.0 || w_v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + w_v + w;
    if det == 0.0 {
        return None;
    }
    let t_scaled = (u * az + w_v * bz + w * cz) * sz;
    let t = t_scaled / det;
    if !(t > t_min && t < t_max) {
        return None;
    }
    Some((t, w_v / det, w / det))
}

/// The scene's surfaces with their BVH.
pub struct Surfaces {
    pub meshes: SurfaceMeshes,
    bvh: Bvh2,
    frame: Frame,
    bounds: Bounds,
    pub build_time: Duration,
}

impl Surfaces {
    pub fn new(meshes: SurfaceMeshes) -> Surfaces {
        let start = std::time::Instant::now();
        let bounds = Bounds::from_points(meshes.triangles.iter().flat_map(|t| t.vertices.iter()));
        let frame = Frame::new(bounds);
        let aabbs: Vec<Aabb> = meshes
            .triangles
            .iter()
            .map(|t| frame.aabb(&t.vertices))
            .collect();
        let mut time = Duration::ZERO;
        let bvh = build_bvh2(&aabbs, BvhBuildParams::fast_build(), &mut time);
        Surfaces {
            meshes,
            bvh,
            frame,
            bounds,
            build_time: start.elapsed(),
        }
    }

    pub fn bounds(&self) -> Bounds {
        self.bounds
    }

    pub fn triangle(&self, i: u32) -> &Triangle {
        &self.meshes.triangles[i as usize]
    }

    /// The nearest hit with t in (t_min, t_max).
    pub fn intersect(&self, ray: &Ray, t_min: f64, t_max: f64) -> Option<SurfaceHit> {
        if self.meshes.triangles.is_empty() {
            return None;
        }
        let (box_in, box_out) = Bounds {
            min: self.bounds.min - f64::from(self.frame.pad()),
            max: self.bounds.max + f64::from(self.frame.pad()),
        }
        .clip_ray(ray.origin, ray.direction)?;
        let (start, end) = (t_min.max(box_in), t_max.min(box_out));
        if start > end {
            return None;
        }
        let speed = ray.speed();
        let origin = ray.origin + start * ray.direction;
        let bvh_ray = BvhRay::new(
            self.frame.local(origin),
            (ray.direction / speed).as_vec3().into(),
            0.0,
            ((end - start) * speed * (1.0 + 1e-6)) as f32 + self.frame.pad(),
        );
        let mut best: Option<SurfaceHit> = None;
        let mut hit = RayHit::none();
        self.bvh.ray_traverse(bvh_ray, &mut hit, |_, prim| {
            let i = self.bvh.primitive_indices[prim];
            let limit = best.map_or(t_max, |b| b.t);
            match intersect_triangle(
                ray,
                &self.meshes.triangles[i as usize].vertices,
                t_min,
                limit,
            ) {
                Some((t, b1, b2)) => {
                    best = Some(SurfaceHit {
                        t,
                        triangle: i,
                        b1,
                        b2,
                    });
                    ((t - start).max(0.0) * speed * (1.0 + 1e-6)) as f32 + self.frame.pad()
                }
                None => f32::INFINITY,
            }
        });
        best
    }

    /// The reflectance at a hit per channel (the material's factor times its texture there),
    /// each channel clamped to [0, 1].
    pub fn reflectance(&self, hit: &SurfaceHit) -> Rgb {
        let tri = self.triangle(hit.triangle);
        let material = self.meshes.materials[tri.material as usize];
        let texture = match (material.texture, tri.uv) {
            (Some(t), Some(uv)) => {
                let b0 = 1.0 - hit.b1 - hit.b2;
                self.meshes.textures[t].sample(uv[0] * b0 + uv[1] * hit.b1 + uv[2] * hit.b2)
            }
            _ => Rgb::WHITE,
        };
        (material.reflectance * texture).map(|r| r.clamp(0.0, 1.0))
    }

    pub fn memory_bytes(&self) -> usize {
        self.meshes.triangles.capacity() * std::mem::size_of::<Triangle>()
            + self.bvh.nodes.capacity() * std::mem::size_of::<obvhs::bvh2::node::Bvh2Node>()
            + self.bvh.primitive_indices.capacity() * 4
            + self
                .meshes
                .textures
                .iter()
                .map(|t| t.texels.capacity() * 12)
                .sum::<usize>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_through_a_shared_edge_or_vertex_hits_one_of_the_triangles() {
        let quad = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let (t1, t2) = ([quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]);
        for (x, y) in [(0.5, 0.5), (0.25, 0.25), (0.0, 0.0), (1.0, 1.0), (0.3, 0.7)] {
            let ray = Ray::new(DVec3::new(x, y, 1.0), -DVec3::Z);
            let hits = [
                intersect_triangle(&ray, &t1, 0.0, 10.0),
                intersect_triangle(&ray, &t2, 0.0, 10.0),
            ];
            assert!(
                hits.iter().any(Option::is_some),
                "({x}, {y}) slipped through"
            );
            for (t, _, _) in hits.iter().flatten() {
                assert!((t - 1.0).abs() < 1e-15);
            }
        }
        let miss = Ray::new(DVec3::new(1.5, 0.5, 1.0), -DVec3::Z);
        assert!(intersect_triangle(&miss, &t1, 0.0, 10.0).is_none());
        // Two-sided: from below too.
        let below = Ray::new(DVec3::new(0.6, 0.2, -1.0), DVec3::Z);
        assert!(
            intersect_triangle(&below, &t1, 0.0, 10.0).is_some_and(|h| (h.0 - 1.0).abs() < 1e-15)
        );
    }

    #[test]
    fn textures_are_sampled_bilinearly_with_wrapping() {
        let t = Texture {
            width: 2,
            height: 1,
            texels: vec![[0.0, 1.0, 0.5], [1.0, 0.0, 0.5]],
        };
        let at = |u: f64, v: f64| t.sample(DVec2::new(u, v));
        let near = |a: Rgb, b: [f64; 3]| (a - Rgb(b)).map(f64::abs).max() < 1e-12;
        assert!(near(at(0.25, 0.5), [0.0, 1.0, 0.5])); // texel 0's centre
        assert!(near(at(0.75, 0.5), [1.0, 0.0, 0.5])); // texel 1's centre
        assert!(near(at(0.5, 0.5), [0.5, 0.5, 0.5]));
        assert!(near(at(1.0, 0.5), [0.5, 0.5, 0.5]), "wraps to texel 0");
        assert!(near(at(1.25, 7.5), [0.0, 1.0, 0.5]));
    }

    #[test]
    fn barycentrics_reproduce_the_hit_point() {
        let tri = [
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(2.0, 0.0, 1.0),
            DVec3::new(0.0, 3.0, 1.0),
        ];
        let ray = Ray::new(DVec3::new(0.4, 0.9, 5.0), DVec3::new(0.1, -0.2, -1.0));
        let (t, b1, b2) = intersect_triangle(&ray, &tri, 0.0, 100.0).unwrap();
        let p = tri[0] * (1.0 - b1 - b2) + tri[1] * b1 + tri[2] * b2;
        assert!((p - ray.at(t)).length() < 1e-12);
    }
}

//! Wavefront OBJ surfaces through tobj: polygons triangulated, every object and group, `Kd` of
//! the materials as diffuse reflectance (its luminance). tobj's errors do not say where; on an
//! error the file is scanned for the first line that shows it (a face index out of range, a
//! vertex that does not parse), so the message names the line.

use std::path::Path;

use glam::DVec3;

use crate::error::{Error, Place, Result};
use crate::surface::{Material, SurfaceMeshes, SurfacePart, Triangle, luminance};

/// Reflectance of faces without a material (the benchmark floor's 0.8).
pub const DEFAULT_REFLECTANCE: f64 = 0.8;

pub fn read(path: &Path) -> Result<SurfaceMeshes> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ..Default::default()
    };
    let (models, materials) = tobj::load_obj(path, &options).map_err(|e| locate_error(path, e))?;
    let materials = materials.unwrap_or_default();
    let mut out = SurfaceMeshes::default();
    out.materials.push(Material {
        reflectance: DEFAULT_REFLECTANCE,
        texture: None,
    });
    for m in &materials {
        let kd = m
            .diffuse
            .map_or([DEFAULT_REFLECTANCE; 3], |d| d.map(f64::from));
        out.materials.push(Material {
            reflectance: luminance(kd),
            texture: None,
        });
    }
    for model in &models {
        let mesh = &model.mesh;
        let material = mesh
            .material_id
            .filter(|&m| m < materials.len())
            .map_or(0, |m| m as u32 + 1);
        let p = |i: u32| {
            let i = 3 * i as usize;
            DVec3::new(
                f64::from(mesh.positions[i]),
                f64::from(mesh.positions[i + 1]),
                f64::from(mesh.positions[i + 2]),
            )
        };
        let mut area = 0.0;
        for face in mesh.indices.chunks_exact(3) {
            let tri = Triangle {
                vertices: [p(face[0]), p(face[1]), p(face[2])],
                uv: None,
                material,
            };
            area += tri.area();
            out.triangles.push(tri);
        }
        out.parts.push(SurfacePart {
            name: format!("{}: {}", path.display(), model.name),
            triangles: mesh.indices.len() / 3,
            area,
        });
    }
    if out.triangles.is_empty() {
        return Err(Error::unsupported(
            path,
            "no faces: nothing to render as a surface",
        ));
    }
    Ok(out)
}

/// The first line of an OBJ file that shows tobj's error, if one can be found.
fn locate_error(path: &Path, error: tobj::LoadError) -> Error {
    if matches!(
        error,
        tobj::LoadError::OpenFileFailed | tobj::LoadError::ReadError
    ) {
        return Error::io(path, std::io::Error::other(error.to_string()));
    }
    let Ok(text) = std::fs::read_to_string(path) else {
        return Error::parse(path, Place::File, error.to_string());
    };
    let mut vertices = 0i64;
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                if words
                    .clone()
                    .take(3)
                    .filter(|w| w.parse::<f64>().is_ok())
                    .count()
                    < 3
                {
                    return Error::parse(
                        path,
                        Place::Line(n + 1),
                        format!("vertex {} needs three numbers: '{line}'", vertices + 1),
                    );
                }
                vertices += 1;
            }
            Some("f") => {
                let corners: Vec<&str> = words.collect();
                if corners.len() < 3 {
                    return Error::parse(
                        path,
                        Place::Line(n + 1),
                        format!("a face needs at least three vertices: '{line}'"),
                    );
                }
                for corner in corners {
                    let index = corner.split('/').next().and_then(|i| i.parse::<i64>().ok());
                    let resolved = index.map(|i| if i < 0 { vertices + 1 + i } else { i });
                    match resolved {
                        Some(i) if i >= 1 && i <= vertices => {}
                        _ => {
                            return Error::parse(
                                path,
                                Place::Line(n + 1),
                                format!(
                                    "face vertex '{corner}' is not one of the {vertices} vertices defined before it"
                                ),
                            );
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Error::parse(path, Place::File, error.to_string())
}

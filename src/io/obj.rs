//! Wavefront OBJ surfaces through tobj: polygons triangulated, every object and group, `Kd` of
//! the materials as diffuse reflectance (linear RGB). tobj's errors do not say where; on an
//! error the file is scanned for the first line that shows it (a face index out of range, a
//! vertex that does not parse), so the message names the line.

use std::path::Path;

use glam::DVec3;

use crate::colour::Rgb;
use crate::error::{Error, Place, Result};
use crate::surface::{Material, SurfaceMeshes, SurfacePart, Triangle};

/// Reflectance of faces without a material (the benchmark floor's 0.8).
pub const DEFAULT_REFLECTANCE: f64 = 0.8;

pub fn read(path: &Path) -> Result<SurfaceMeshes> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ..Default::default()
    };
    check_faces(path)?;
    let (models, materials) = tobj::load_obj(path, &options).map_err(|e| locate_error(path, e))?;
    let materials = materials.unwrap_or_default();
    let mut out = SurfaceMeshes::default();
    out.materials.push(Material {
        reflectance: Rgb::grey(DEFAULT_REFLECTANCE),
        texture: None,
    });
    for m in &materials {
        let kd = m
            .diffuse
            .map_or([DEFAULT_REFLECTANCE; 3], |d| d.map(f64::from));
        out.materials.push(Material {
            reflectance: Rgb(kd),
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

/// Checks every face and line element before tobj reads it: at least three vertices for a
/// face (two for a line; tobj would make a degenerate triangle of a face cut short, as a file
/// cut short in its last face ends), and each vertex's position index, and its texture and
/// normal index where the file has any, a whole number naming one of the file's, counting
/// from 1 (or, negative, back from the last one declared before it), as OBJ says (tobj's
/// arithmetic on a huge index overflows). The error names the line.
fn check_faces(path: &Path) -> Result<()> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    fn tokens_of(line: &[u8]) -> impl Iterator<Item = &[u8]> {
        line.split(|b| b.is_ascii_whitespace())
            .filter(|t| !t.is_empty())
            .take_while(|t| !t.starts_with(b"#"))
    }
    let lines = || bytes.split(|&b| b == b'\n');
    let mut totals = [0i64; 3];
    for line in lines() {
        match tokens_of(line).next() {
            Some(b"v") => totals[0] += 1,
            Some(b"vt") => totals[1] += 1,
            Some(b"vn") => totals[2] += 1,
            _ => {}
        }
    }
    let mut so_far = [0i64; 3];
    for (i, line) in lines().enumerate() {
        let bad = |message: String| Error::parse(path, Place::Line(i + 1), message);
        let mut tokens = tokens_of(line);
        match tokens.next() {
            Some(b"v") => so_far[0] += 1,
            Some(b"vt") => so_far[1] += 1,
            Some(b"vn") => so_far[2] += 1,
            Some(keyword @ (b"f" | b"l")) => {
                let least = if keyword == b"f" { 3 } else { 2 };
                let element = if keyword == b"f" { "face" } else { "line" };
                let mut vertices = 0;
                for vertex in tokens {
                    vertices += 1;
                    for (k, (part, what)) in vertex
                        .split(|&b| b == b'/')
                        .zip(["vertex", "texture coordinate", "normal"])
                        .enumerate()
                    {
                        // tobj ignores texture and normal indices where the file has none.
                        if (part.is_empty() || totals[k] == 0) && what != "vertex" {
                            continue;
                        }
                        let text = String::from_utf8_lossy(part);
                        let index: i64 = text.parse().map_err(|_| {
                            bad(format!(
                                "{element} {what} index '{text}' is not a whole number"
                            ))
                        })?;
                        let (limit, whose) = if index < 0 {
                            (so_far[k], "before it")
                        } else {
                            (totals[k], "in the file")
                        };
                        if index == 0 || index.unsigned_abs() > limit.unsigned_abs() {
                            return Err(bad(format!(
                                "{element} {what} index {index}: {limit} declared {whose}"
                            )));
                        }
                    }
                }
                if vertices < least {
                    return Err(bad(format!(
                        "a {element} of {vertices} vertices (a {element} has at least {least}; is the file cut short?)"
                    )));
                }
            }
            _ => {}
        }
    }
    Ok(())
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

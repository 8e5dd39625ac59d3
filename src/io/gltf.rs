//! glTF 2.0 surfaces (`.gltf` with external or embedded buffers, `.glb`) through the gltf
//! crate: every node of the default scene (or the first) with its full transform hierarchy,
//! every triangle primitive, `baseColorFactor` and the base-colour texture (sampled at the hit
//! point, as luminance of the sRGB-decoded colour).

use std::path::Path;

use glam::{DMat4, DVec2, DVec3};

use crate::error::{Error, Result};
use crate::surface::{Material, SurfaceMeshes, SurfacePart, Texture, Triangle, luminance};

fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn texture(image: &gltf::image::Data) -> Option<Texture> {
    use gltf::image::Format::*;
    let channels = match image.format {
        R8 => 1,
        R8G8 => 2,
        R8G8B8 => 3,
        R8G8B8A8 => 4,
        _ => return None,
    };
    let texels = image
        .pixels
        .chunks_exact(channels)
        .map(|c| {
            let rgb = if channels >= 3 {
                [c[0], c[1], c[2]]
            } else {
                [c[0]; 3]
            };
            luminance(rgb.map(|v| srgb_to_linear(f64::from(v) / 255.0))) as f32
        })
        .collect();
    Some(Texture {
        width: image.width as usize,
        height: image.height as usize,
        texels,
    })
}

pub fn read(path: &Path) -> Result<SurfaceMeshes> {
    let (document, buffers, images) =
        gltf::import(path).map_err(|e| Error::parse(path, crate::Place::File, e.to_string()))?;
    let mut out = SurfaceMeshes::default();
    let mut texture_of_image = vec![None; images.len()];
    for (i, image) in images.iter().enumerate() {
        if let Some(t) = texture(image) {
            texture_of_image[i] = Some(out.textures.len());
            out.textures.push(t);
        }
    }
    for material in document.materials() {
        let pbr = material.pbr_metallic_roughness();
        let [r, g, b, _] = pbr.base_color_factor().map(f64::from);
        let texture = pbr
            .base_color_texture()
            .and_then(|info| texture_of_image[info.texture().source().index()]);
        out.materials.push(Material {
            reflectance: luminance([r, g, b]),
            texture,
        });
    }
    let default_material = out.materials.len() as u32;
    out.materials.push(Material {
        reflectance: 1.0,
        texture: None,
    }); // glTF's default: white
    let scene = document
        .default_scene()
        .or_else(|| document.scenes().next())
        .ok_or_else(|| Error::unsupported(path, "the file has no scene"))?;
    let mut stack: Vec<(gltf::Node, DMat4)> = scene.nodes().map(|n| (n, DMat4::IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        let local = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent * local;
        stack.extend(node.children().map(|c| (c, world)));
        let Some(mesh) = node.mesh() else { continue };
        for (p, primitive) in mesh.primitives().enumerate() {
            let element = format!(
                "mesh {} ('{}') primitive {p}",
                mesh.index(),
                mesh.name().unwrap_or("")
            );
            if primitive.mode() != gltf::mesh::Mode::Triangles {
                return Err(Error::unsupported(
                    path,
                    format!(
                        "{element}: mode {:?}; meshhaze reads triangle primitives",
                        primitive.mode()
                    ),
                ));
            }
            let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let positions: Vec<DVec3> = reader
                .read_positions()
                .ok_or_else(|| {
                    Error::unsupported(path, format!("{element}: no POSITION attribute"))
                })?
                .map(|p| world.transform_point3(DVec3::from(p.map(f64::from))))
                .collect();
            let uvs: Option<Vec<DVec2>> = reader.read_tex_coords(0).map(|t| {
                t.into_f32()
                    .map(|uv| DVec2::from(uv.map(f64::from)))
                    .collect()
            });
            let indices: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..positions.len() as u32).collect(),
            };
            if indices.len() % 3 != 0 {
                return Err(Error::unsupported(
                    path,
                    format!("{element}: {} indices, not a multiple of 3", indices.len()),
                ));
            }
            if let Some(&bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
                return Err(Error::unsupported(
                    path,
                    format!(
                        "{element}: index {bad} but only {} vertices",
                        positions.len()
                    ),
                ));
            }
            let material = primitive
                .material()
                .index()
                .map_or(default_material, |m| m as u32);
            let mut area = 0.0;
            for face in indices.chunks_exact(3) {
                let f = [face[0] as usize, face[1] as usize, face[2] as usize];
                let uv = uvs
                    .as_ref()
                    .filter(|u| u.len() == positions.len())
                    .map(|u| f.map(|i| u[i]));
                let tri = Triangle {
                    vertices: f.map(|i| positions[i]),
                    uv,
                    material,
                };
                area += tri.area();
                out.triangles.push(tri);
            }
            out.parts.push(SurfacePart {
                name: format!("{}: {element}", path.display()),
                triangles: indices.len() / 3,
                area,
            });
        }
    }
    if out.triangles.is_empty() {
        return Err(Error::unsupported(path, "no triangles in the scene"));
    }
    Ok(out)
}

//! glTF 2.0 surfaces (`.gltf` with external or embedded buffers, `.glb`) through the gltf
//! crate: every node of the default scene (or the first) with its full transform hierarchy,
//! every triangle primitive, `baseColorFactor` and the base-colour texture (sampled at the hit
//! point, sRGB-decoded to linear RGB).

use std::path::Path;

use glam::{DMat4, DVec2, DVec3};

use crate::colour::{Rgb, srgb_to_linear};
use crate::error::{Error, Result};
use crate::surface::{Material, SurfaceMeshes, SurfacePart, Texture, Triangle};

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
            rgb.map(|v| srgb_to_linear(f64::from(v) / 255.0) as f32)
        })
        .collect();
    Some(Texture {
        width: image.width as usize,
        height: image.height as usize,
        texels,
    })
}

/// Refuses an accessor with no elements, a stride shorter than its element, elements that do
/// not all lie in its buffer view, or a view that runs past its buffer, before anything is
/// read from it (the gltf crate's reader assumes all of that): the last element ends at
/// offset + (count - 1) * stride + size within the view, the view at its offset + length
/// within the buffer. Sparse accessors are not read.
fn check_accessor(
    path: &Path,
    element: &str,
    accessor: &gltf::Accessor,
    buffers: &[gltf::buffer::Data],
) -> Result<()> {
    let bad = |what: String| {
        Error::unsupported(
            path,
            format!("{element}: accessor {}: {what}", accessor.index()),
        )
    };
    if accessor.sparse().is_some() {
        return Err(bad("a sparse accessor; meshhaze reads plain ones".into()));
    }
    let Some(view) = accessor.view() else {
        return Err(bad("no buffer view".into()));
    };
    let size = accessor.size();
    let stride = view.stride().unwrap_or(size);
    let count = accessor.count();
    if count == 0 {
        return Err(bad("no elements".into()));
    }
    if stride < size {
        return Err(bad(format!(
            "a stride of {stride} bytes for elements of {size}"
        )));
    }
    let end = (count - 1)
        .checked_mul(stride)
        .and_then(|b| b.checked_add(accessor.offset()))
        .and_then(|b| b.checked_add(size));
    if end.is_none_or(|end| end > view.length()) {
        return Err(bad(format!(
            "{count} elements of {size} bytes (stride {stride}) from byte {} run past its buffer view of {} bytes",
            accessor.offset(),
            view.length()
        )));
    }
    let buffer = buffers.get(view.buffer().index()).map_or(0, |b| b.0.len());
    if view
        .offset()
        .checked_add(view.length())
        .is_none_or(|end| end > buffer)
    {
        return Err(bad(format!(
            "buffer view {} (bytes {} to {}) runs past its buffer of {buffer} bytes",
            view.index(),
            view.offset(),
            view.offset().saturating_add(view.length())
        )));
    }
    Ok(())
}

/// The largest external image read (a texture of 8192 x 8192 RGBA is 256 MiB decoded).
const MAX_IMAGE_BYTES: u64 = 256 << 20;

/// `text` with its %XX escapes decoded, if that gives UTF-8.
fn percent_decoded(text: &str) -> Option<String> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Refuses what gltf's own validation would index past its end (a primitive's POSITION
/// naming an accessor the file does not have), before that validation runs.
fn check_before_validation(path: &Path) -> Result<()> {
    let bytes = crate::io::read_file(path)?;
    let Ok(gltf) = gltf::Gltf::from_slice_without_validation(&bytes) else {
        return Ok(()); // gltf::import says what is wrong
    };
    let root = gltf.document.as_json();
    // External buffers and images: their names percent-decode to UTF-8 (gltf's import
    // unwraps that), and each is a regular file no larger than it may be, so that nothing is
    // read without end.
    let dir = path.parent().unwrap_or(Path::new("."));
    let buffers = root
        .buffers
        .iter()
        .map(|b| (b.uri.as_deref(), Some(b.byte_length.0), "buffer"));
    let images = root
        .images
        .iter()
        .map(|i| (i.uri.as_deref(), None, "image"));
    for (uri, length, what) in buffers.chain(images) {
        let Some(uri) = uri.filter(|u| !u.starts_with("data:")) else {
            continue;
        };
        let bad = |message: String| Error::unsupported(path, format!("{what} '{uri}': {message}"));
        let relative = uri.strip_prefix("file://").unwrap_or(uri);
        let name = percent_decoded(relative)
            .ok_or_else(|| bad("its percent-encoding is not UTF-8".into()))?;
        let file = dir.join(name);
        let meta = std::fs::metadata(&file).map_err(|e| {
            let message = format!("{what} '{uri}' ({}): {e}", file.display());
            Error::io(path, std::io::Error::new(e.kind(), message))
        })?;
        let limit = length.map_or(MAX_IMAGE_BYTES, |l| l.saturating_add(1 << 20));
        if !meta.is_file() || meta.len() > limit {
            return Err(bad(format!(
                "{} is not a regular file of at most {limit} bytes",
                file.display()
            )));
        }
    }
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = gltf::json::validation::Checked::Valid(gltf::Semantic::Positions);
            if let Some(index) = primitive.attributes.get(&position)
                && index.value() >= root.accessors.len()
            {
                return Err(Error::unsupported(
                    path,
                    format!(
                        "mesh {m} primitive {p}: POSITION names accessor {} but the file has {}",
                        index.value(),
                        root.accessors.len()
                    ),
                ));
            }
        }
    }
    Ok(())
}

pub fn read(path: &Path) -> Result<SurfaceMeshes> {
    check_before_validation(path)?;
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
            reflectance: Rgb([r, g, b]),
            texture,
        });
    }
    let default_material = out.materials.len() as u32;
    out.materials.push(Material {
        reflectance: Rgb::WHITE,
        texture: None,
    }); // glTF's default: white
    let scene = document
        .default_scene()
        .or_else(|| document.scenes().next())
        .ok_or_else(|| Error::unsupported(path, "the file has no scene"))?;
    let mut stack: Vec<(gltf::Node, DMat4)> = scene.nodes().map(|n| (n, DMat4::IDENTITY)).collect();
    // glTF's nodes form strict trees: a node reached twice (a cycle, a node that is its own
    // child, or one shared by two parents) is refused, so no graph walks forever or blows up.
    let mut reached = vec![false; document.nodes().len()];
    while let Some((node, parent)) = stack.pop() {
        if std::mem::replace(&mut reached[node.index()], true) {
            return Err(Error::unsupported(
                path,
                format!(
                    "node {} ('{}') is reached twice in the scene's hierarchy: glTF's nodes form trees (each node has at most one parent, and none is its own ancestor)",
                    node.index(),
                    node.name().unwrap_or("")
                ),
            ));
        }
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
            use gltf::accessor::{DataType, Dimensions};
            let accessors = [
                (
                    primitive.get(&gltf::Semantic::Positions),
                    "POSITION",
                    Dimensions::Vec3,
                    &[DataType::F32][..],
                ),
                (
                    primitive.get(&gltf::Semantic::TexCoords(0)),
                    "TEXCOORD_0",
                    Dimensions::Vec2,
                    &[DataType::F32, DataType::U8, DataType::U16][..],
                ),
                (
                    primitive.indices(),
                    "indices",
                    Dimensions::Scalar,
                    &[DataType::U8, DataType::U16, DataType::U32][..],
                ),
            ];
            for (accessor, what, dimensions, types) in &accessors {
                let Some(accessor) = accessor else { continue };
                if accessor.dimensions() != *dimensions || !types.contains(&accessor.data_type()) {
                    return Err(Error::unsupported(
                        path,
                        format!(
                            "{element}: {what} is {:?} of {:?}; glTF's {what} is {dimensions:?} of one of {types:?}",
                            accessor.dimensions(),
                            accessor.data_type()
                        ),
                    ));
                }
                check_accessor(path, &element, accessor, &buffers)?;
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

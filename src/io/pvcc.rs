//! ParaView camera files (`.pvcc`, "Save Camera" in ParaView's camera dialog; PyVista reads
//! and writes them too): a `PVCameraConfiguration` element holding a `RenderView` proxy
//! whose `Property` elements carry `Element index=".." value=".."` children. meshhaze
//! reads CameraPosition, CameraFocalPoint, CameraViewUp (required), CameraViewAngle
//! (default 30), CameraParallelProjection and CameraParallelScale, and ignores the others
//! (CenterOfRotation, RotationFactor, EyeAngle, ...).

use std::collections::HashMap;
use std::path::Path;

use quick_xml::events::Event;

use super::{read_bounded, write_atomically};
use crate::Place;
use crate::camera::Camera;
use crate::error::{Error, Result};

/// What a camera file holds: a camera without an image size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SavedCamera {
    pub position: [f64; 3],
    pub focal_point: [f64; 3],
    pub view_up: [f64; 3],
    pub view_angle: f64,
    pub parallel_projection: bool,
    pub parallel_scale: f64,
}

/// The properties meshhaze reads.
const READ: [&str; 6] = [
    "CameraPosition",
    "CameraFocalPoint",
    "CameraViewUp",
    "CameraViewAngle",
    "CameraParallelProjection",
    "CameraParallelScale",
];

/// A camera file is a few kilobytes; one over 1 MiB is refused unread.
const MAX_BYTES: u64 = 1 << 20;

/// Reads a camera file.
pub fn read(path: &Path) -> Result<SavedCamera> {
    let bytes = read_bounded(path, MAX_BYTES, "a ParaView camera file")?;
    parse(&bytes, path)
}

/// A property's values by index, and where the property starts.
struct Property {
    values: Vec<Option<f64>>,
    at: usize,
}

/// Parses a camera file's bytes (`path` names it in errors, with the byte offset).
pub fn parse(bytes: &[u8], path: &Path) -> Result<SavedCamera> {
    let bad = |at: usize, message: String| Error::parse(path, Place::Byte(at), message);
    let mut reader = quick_xml::Reader::from_reader(bytes);
    let mut buffer = Vec::new();
    let mut properties: HashMap<String, Property> = HashMap::new();
    let mut current: Option<String> = None;
    let mut root = false;
    loop {
        let at = reader.buffer_position() as usize;
        let event = reader
            .read_event_into(&mut buffer)
            .map_err(|e| bad(at, format!("XML: {e}")))?;
        match event {
            Event::Start(ref e) | Event::Empty(ref e) => {
                let attribute = |name: &[u8]| -> Option<String> {
                    e.attributes()
                        .flatten()
                        .find(|a| a.key.as_ref() == name)
                        .map(|a| String::from_utf8_lossy(&a.value).into_owned())
                };
                let opens = matches!(event, Event::Start(_));
                match e.name().as_ref() {
                    b"PVCameraConfiguration" => root = true,
                    b"Property" => {
                        let name = attribute(b"name")
                            .ok_or_else(|| bad(at, "a Property without a name".into()))?;
                        // Only the properties read are checked; the others are skipped.
                        current = None;
                        if READ.contains(&name.as_str()) {
                            let count = attribute(b"number_of_elements")
                                .and_then(|n| n.trim().parse::<usize>().ok())
                                .filter(|&n| n <= 3)
                                .ok_or_else(|| {
                                    bad(
                                        at,
                                        format!(
                                            "Property {name}: number_of_elements is not 1 or 3"
                                        ),
                                    )
                                })?;
                            properties.insert(
                                name.clone(),
                                Property {
                                    values: vec![None; count],
                                    at,
                                },
                            );
                            current = opens.then_some(name);
                        }
                    }
                    b"Element" => {
                        if let Some(property) = current.as_ref().and_then(|n| properties.get_mut(n))
                        {
                            let (Some(index), Some(text)) =
                                (attribute(b"index"), attribute(b"value"))
                            else {
                                return Err(bad(
                                    at,
                                    "an Element needs an index and a value".into(),
                                ));
                            };
                            let index = index
                                .trim()
                                .parse::<usize>()
                                .ok()
                                .filter(|&i| i < property.values.len())
                                .ok_or_else(|| {
                                    bad(at, format!("Element index '{index}' outside the property's elements"))
                                })?;
                            let value = text.trim().parse::<f64>().ok().filter(|v| v.is_finite());
                            property.values[index] = Some(value.ok_or_else(|| {
                                bad(at, format!("Element value '{text}' is not a finite number"))
                            })?);
                        }
                    }
                    _ => {}
                }
            }
            Event::End(ref e) if e.name().as_ref() == b"Property" => current = None,
            Event::Eof => break,
            _ => {}
        }
        buffer.clear();
    }
    if !root {
        return Err(bad(
            0,
            "not a ParaView camera file: no PVCameraConfiguration element".into(),
        ));
    }
    let get = |name: &str, count: usize| -> Result<Option<Vec<f64>>> {
        let Some(property) = properties.get(name) else {
            return Ok(None);
        };
        if property.values.len() != count {
            return Err(bad(
                property.at,
                format!("{name} has {} elements, not {count}", property.values.len()),
            ));
        }
        property
            .values
            .iter()
            .enumerate()
            .map(|(i, v)| v.ok_or_else(|| bad(property.at, format!("{name}: no Element {i}"))))
            .collect::<Result<Vec<f64>>>()
            .map(Some)
    };
    let vector = |name: &str| -> Result<[f64; 3]> {
        get(name, 3)?
            .map(|v| [v[0], v[1], v[2]])
            .ok_or_else(|| bad(0, format!("no {name} property")))
    };
    let scalar = |name: &str| -> Result<Option<f64>> { Ok(get(name, 1)?.map(|v| v[0])) };
    Ok(SavedCamera {
        position: vector("CameraPosition")?,
        focal_point: vector("CameraFocalPoint")?,
        view_up: vector("CameraViewUp")?,
        view_angle: scalar("CameraViewAngle")?.unwrap_or(30.0),
        parallel_projection: scalar("CameraParallelProjection")?.is_some_and(|v| v != 0.0),
        parallel_scale: scalar("CameraParallelScale")?.unwrap_or(1.0),
    })
}

/// A camera file for `camera`, as ParaView writes one (its parallel scale, when perspective:
/// the half-height of the view at the focal point, as ParaView keeps it).
pub fn to_xml(camera: &Camera) -> String {
    let distance =
        glam::DVec3::from(camera.position).distance(glam::DVec3::from(camera.focal_point));
    let scale = camera
        .parallel_scale
        .unwrap_or_else(|| distance * (0.5 * camera.view_angle.to_radians()).tan());
    let mut xml = String::from(
        "<?xml version=\"1.0\"?>\n<PVCameraConfiguration description=\"ParaView camera configuration\" version=\"1.0\">\n  <Proxy group=\"views\" type=\"RenderView\" id=\"1\" servers=\"21\">\n",
    );
    let mut property = |name: &str, values: &[f64], boolean: bool| {
        xml += &format!(
            "    <Property name=\"{name}\" id=\"1.{name}\" number_of_elements=\"{}\">\n",
            values.len()
        );
        for (i, v) in values.iter().enumerate() {
            xml += &format!("      <Element index=\"{i}\" value=\"{v}\"/>\n");
        }
        if boolean {
            xml += &format!("      <Domain name=\"bool\" id=\"1.{name}.bool\"/>\n");
        }
        xml += "    </Property>\n";
    };
    property("CameraPosition", &camera.position, false);
    property("CameraFocalPoint", &camera.focal_point, false);
    property("CameraViewUp", &camera.view_up, false);
    property("CenterOfRotation", &camera.focal_point, false);
    property("CameraViewAngle", &[camera.view_angle], false);
    property("CameraParallelScale", &[scale], false);
    property(
        "CameraParallelProjection",
        &[f64::from(u8::from(camera.parallel_scale.is_some()))],
        true,
    );
    xml += "  </Proxy>\n</PVCameraConfiguration>\n";
    xml
}

/// Writes `camera` as a camera file, atomically.
pub fn write(path: &Path, camera: &Camera) -> Result<()> {
    let xml = to_xml(camera);
    write_atomically(path, |out| out.write_all(xml.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(parallel_scale: Option<f64>) -> Camera {
        Camera {
            position: [0.1, -2.5, 1.0 / 3.0],
            focal_point: [0.0, 0.25, -1e-17],
            view_up: [0.0, 0.0, 1.0],
            view_angle: 27.5,
            parallel_scale,
            width: 10,
            height: 10,
        }
    }

    #[test]
    fn a_written_camera_reads_back_bit_for_bit() {
        for scale in [None, Some(0.75)] {
            let c = camera(scale);
            let back = parse(to_xml(&c).as_bytes(), Path::new("c.pvcc")).unwrap();
            assert_eq!(back.position, c.position);
            assert_eq!(back.focal_point, c.focal_point);
            assert_eq!(back.view_up, c.view_up);
            assert_eq!(back.view_angle, c.view_angle);
            assert_eq!(back.parallel_projection, scale.is_some());
            if let Some(s) = scale {
                assert_eq!(back.parallel_scale, s);
            }
        }
    }

    #[test]
    fn bad_camera_files_name_the_place() {
        let good = to_xml(&camera(None));
        for (text, what) in [
            ("<a/>".to_string(), "no PVCameraConfiguration"),
            (
                good.replace("CameraViewUp", "CameraViewDown"),
                "no CameraViewUp",
            ),
            (
                good.replace("value=\"27.5\"", "value=\"x\""),
                "not a finite number",
            ),
            (good.replace("index=\"2\"", "index=\"7\""), "outside"),
            (
                good.replace("number_of_elements=\"3\"", "number_of_elements=\"2\""),
                "outside",
            ),
            (good[..good.len() / 2].to_string() + "<", "XML"),
        ] {
            let error = parse(text.as_bytes(), Path::new("c.pvcc"))
                .unwrap_err()
                .to_string();
            assert!(
                error.contains(what) && error.contains("c.pvcc"),
                "{what}: {error}"
            );
        }
    }
}

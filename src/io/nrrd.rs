//! NRRD (`.nrrd`, or a `.nhdr` header beside its raw data file): the small text header that
//! raw volume data comes with (teem, ITK, 3D Slicer write it). Read: `type` (any integer or
//! float name NRRD allows), `dimension: 3`, `sizes`, `encoding` raw or gzip, `endian`,
//! `spacings` or diagonal `space directions`, `space origin`, `centers`/`centerings`
//! (cell: values at cell centres; node or absent: at the points), `data file` (relative to
//! the header; `LIST` and subsets are refused), `byte skip`, `line skip`. Axes must be the
//! coordinate axes.

use std::io::{BufRead, Read};
use std::path::Path;

use glam::DVec3;

use super::vtk_xml::Scalar;
use super::{Association, DataArray, Lattice, MeshData, read_file};
use crate::error::{Error, Place, Result};

pub fn read(path: &Path) -> Result<MeshData> {
    let bytes = read_file(path)?;
    parse(path, &bytes)
}

/// The scalar type of a NRRD `type` name (every spelling the format allows).
fn scalar_type(name: &str) -> Option<Scalar> {
    Some(match name {
        "signed char" | "int8" | "int8_t" => Scalar::I8,
        "uchar" | "unsigned char" | "uint8" | "uint8_t" => Scalar::U8,
        "short" | "short int" | "signed short" | "signed short int" | "int16" | "int16_t" => {
            Scalar::I16
        }
        "ushort" | "unsigned short" | "unsigned short int" | "uint16" | "uint16_t" => Scalar::U16,
        "int" | "signed int" | "int32" | "int32_t" => Scalar::I32,
        "uint" | "unsigned int" | "uint32" | "uint32_t" => Scalar::U32,
        "longlong"
        | "long long"
        | "long long int"
        | "signed long long"
        | "signed long long int"
        | "int64"
        | "int64_t" => Scalar::I64,
        "ulonglong" | "unsigned long long" | "unsigned long long int" | "uint64" | "uint64_t" => {
            Scalar::U64
        }
        "float" => Scalar::F32,
        "double" => Scalar::F64,
        _ => return None,
    })
}

/// A vector "(x,y,z)" of a NRRD header.
fn vector(text: &str) -> Option<[f64; 3]> {
    let inner = text.trim().strip_prefix('(')?.strip_suffix(')')?;
    let v: Vec<f64> = inner
        .split(',')
        .map(|t| t.trim().parse().ok().filter(|x: &f64| x.is_finite()))
        .collect::<Option<_>>()?;
    v.try_into().ok()
}

/// The longest line `line skip` passes over.
const MAX_SKIPPED_LINE: usize = 1 << 20;

/// Parses a NRRD header and its data (`path` names it in errors, and locates a detached
/// data file).
pub fn parse(path: &Path, bytes: &[u8]) -> Result<MeshData> {
    let bad = |line: usize, m: String| Error::parse(path, Place::Line(line), m);
    if !bytes.starts_with(b"NRRD000") {
        return Err(bad(1, "expected the magic 'NRRD000x'".into()));
    }
    let mut at = 0;
    let mut line_number = 0;
    let mut fields: Vec<(usize, String, String)> = Vec::new();
    // The header ends at the first empty line (attached data follows it) or at the end.
    loop {
        let end = bytes[at..].iter().position(|&b| b == b'\n').map(|i| at + i);
        let raw = &bytes[at..end.unwrap_or(bytes.len())];
        line_number += 1;
        at = end.map_or(bytes.len(), |e| e + 1);
        let text = std::str::from_utf8(raw)
            .map_err(|_| bad(line_number, "the header is not text (UTF-8)".into()))?
            .trim_end_matches('\r');
        if text.is_empty() || end.is_none() {
            if !text.is_empty() {
                fields.extend(field(line_number, text));
            }
            break;
        }
        if line_number == 1 || text.starts_with('#') {
            continue;
        }
        fields.extend(field(line_number, text));
    }
    let get = |name: &str| fields.iter().find(|(_, k, _)| k == name);
    let require = |name: &str| {
        get(name).ok_or_else(|| Error::parse(path, Place::File, format!("no '{name}' field")))
    };
    let (line, _, type_name) = require("type")?;
    let scalar = scalar_type(type_name)
        .ok_or_else(|| bad(*line, format!("type '{type_name}' is not a numeric type")))?;
    let (line, _, dimension) = require("dimension")?;
    if dimension.trim() != "3" {
        return Err(Error::unsupported(
            path,
            format!("dimension {dimension} (line {line}): meshhaze reads 3D NRRD volumes"),
        ));
    }
    let (line, _, sizes) = require("sizes")?;
    let sizes: Vec<usize> = sizes
        .split_whitespace()
        .map(|t| t.parse().ok().filter(|&n| n >= 1))
        .collect::<Option<_>>()
        .filter(|v: &Vec<usize>| v.len() == 3)
        .ok_or_else(|| {
            bad(
                *line,
                format!("sizes '{sizes}': expected three counts >= 1"),
            )
        })?;
    let samples = [sizes[0], sizes[1], sizes[2]];
    let spacing = match (get("spacings"), get("space directions")) {
        (Some((line, _, s)), _) => {
            let v: Vec<f64> = s
                .split_whitespace()
                .map(|t| t.parse().ok().filter(|x: &f64| x.is_finite() && *x > 0.0))
                .collect::<Option<_>>()
                .filter(|v: &Vec<f64>| v.len() == 3)
                .ok_or_else(|| bad(*line, format!("spacings '{s}': three numbers > 0")))?;
            DVec3::new(v[0], v[1], v[2])
        }
        (None, Some((line, _, s))) => {
            let axes: Vec<[f64; 3]> = s
                .split(')')
                .filter(|t| !t.trim().is_empty())
                .map(|t| vector(&format!("{})", t.trim())))
                .collect::<Option<_>>()
                .filter(|v: &Vec<[f64; 3]>| v.len() == 3)
                .ok_or_else(|| bad(*line, format!("space directions '{s}': three vectors")))?;
            let mut spacing = [0.0; 3];
            for (k, axis) in axes.iter().enumerate() {
                let off_axis = (0..3).any(|j| j != k && axis[j] != 0.0);
                if off_axis || axis[k] <= 0.0 {
                    return Err(Error::unsupported(
                        path,
                        format!(
                            "space directions '{s}' (line {line}): meshhaze reads grids whose axes are +x, +y and +z"
                        ),
                    ));
                }
                spacing[k] = axis[k];
            }
            DVec3::from(spacing)
        }
        (None, None) => DVec3::ONE,
    };
    let origin = match get("space origin") {
        Some((line, _, s)) => DVec3::from(
            vector(s).ok_or_else(|| bad(*line, format!("space origin '{s}': expected (x,y,z)")))?,
        ),
        None => DVec3::ZERO,
    };
    let cells = match get("centers").or_else(|| get("centerings")) {
        Some((line, _, s)) => {
            let kinds: Vec<&str> = s.split_whitespace().collect();
            match kinds.as_slice() {
                ["cell", "cell", "cell"] => true,
                [a, b, c] if [a, b, c].iter().all(|k| **k == "node" || **k == "???") => false,
                _ => {
                    return Err(bad(
                        *line,
                        format!("centers '{s}': all three cell or all three node"),
                    ));
                }
            }
        }
        None => false,
    };
    let big = get("endian").is_some_and(|(_, _, e)| e.trim() == "big");
    let encoding = get("encoding").map_or("raw", |(_, _, e)| e.as_str());
    let skip = |name: &str| -> Result<usize> {
        get(name).map_or(Ok(0), |(line, _, v)| {
            v.trim()
                .parse()
                .map_err(|_| bad(*line, format!("{name} '{v}' (-1 is not supported)")))
        })
    };
    let (byte_skip, line_skip) = (skip("byte skip")?, skip("line skip")?);
    let count = samples
        .iter()
        .try_fold(1usize, |a, &n| a.checked_mul(n))
        .ok_or_else(|| Error::parse(path, Place::File, "sizes overflow"))?;
    let needed = count
        .checked_mul(scalar.width())
        .and_then(|n| n.checked_add(byte_skip))
        .ok_or_else(|| Error::parse(path, Place::File, "sizes overflow"))?;
    // The data, read only as far as the header needs: a detached file may be larger, or
    // endless, and gzip data may inflate further than the values need.
    let (source, data_path): (Box<dyn Read>, std::path::PathBuf) = match get("data file")
        .or_else(|| get("datafile"))
    {
        Some((line, _, file)) => {
            if file.starts_with("LIST") || file.split_whitespace().count() > 1 {
                return Err(Error::unsupported(
                    path,
                    format!("data file '{file}' (line {line}): one data file only"),
                ));
            }
            let data_path = path.parent().unwrap_or(Path::new(".")).join(file.trim());
            let file = std::fs::File::open(&data_path).map_err(|e| Error::io(&data_path, e))?;
            // A regular file (not a device or a pipe), so that its length bounds what
            // is read whatever the header says.
            let meta = file.metadata().map_err(|e| Error::io(&data_path, e))?;
            if !meta.is_file() {
                return Err(Error::unsupported(
                    path,
                    format!(
                        "data file {} (line {line}) is not a regular file",
                        data_path.display()
                    ),
                ));
            }
            if encoding == "raw" && meta.len() < needed as u64 {
                return Err(Error::parse(
                    &data_path,
                    Place::File,
                    format!(
                        "{count} values of {type_name} need {} bytes after {byte_skip} skipped, the file has {}",
                        needed - byte_skip,
                        meta.len()
                    ),
                ));
            }
            (Box::new(file), data_path)
        }
        None => (
            Box::new(std::io::Cursor::new(&bytes[at.min(bytes.len())..])),
            path.to_path_buf(),
        ),
    };
    let mut source = std::io::BufReader::new(source);
    let io_error = |e: std::io::Error| Error::io(&data_path, e);
    let mut start = 0;
    for _ in 0..line_skip {
        let mut line = Vec::new();
        (&mut source)
            .take(MAX_SKIPPED_LINE as u64 + 1)
            .read_until(b'\n', &mut line)
            .map_err(io_error)?;
        if line.last() != Some(&b'\n') {
            let why = if line.len() > MAX_SKIPPED_LINE {
                format!("a line to skip is longer than {MAX_SKIPPED_LINE} bytes")
            } else {
                "fewer lines than 'line skip'".to_string()
            };
            return Err(Error::parse(&data_path, Place::Byte(start), why));
        }
        start += line.len();
    }
    let mut payload = Vec::new();
    match encoding {
        "raw" => {
            (&mut source)
                .take(needed as u64)
                .read_to_end(&mut payload)
                .map_err(io_error)?;
        }
        "gzip" | "gz" => {
            // The values must be the compressed data's to make: deflate expands at most
            // 1032-fold.
            let compressed = match get("data file").or_else(|| get("datafile")) {
                Some(_) => std::fs::metadata(&data_path).map_or(u64::MAX, |m| m.len()),
                None => bytes.len().saturating_sub(at) as u64,
            };
            if needed as u64 > compressed.saturating_mul(1032).saturating_add(1 << 16) {
                return Err(Error::parse(
                    &data_path,
                    Place::File,
                    format!(
                        "{count} values of {type_name} need {needed} bytes; {compressed} bytes of gzip data cannot inflate to that"
                    ),
                ));
            }
            flate2::read::MultiGzDecoder::new(source)
                .take(needed as u64)
                .read_to_end(&mut payload)
                .map_err(|e| Error::parse(&data_path, Place::Byte(start), format!("gzip: {e}")))?;
        }
        other => {
            return Err(Error::unsupported(
                path,
                format!("encoding '{other}': meshhaze reads raw and gzip NRRD data"),
            ));
        }
    }
    if payload.len() < needed {
        return Err(Error::parse(
            &data_path,
            Place::Byte(start + byte_skip),
            format!(
                "{count} values of {type_name} need {} bytes, the data holds {}",
                needed - byte_skip,
                payload.len().saturating_sub(byte_skip)
            ),
        ));
    }
    let values: Vec<f64> = payload[byte_skip..needed]
        .chunks_exact(scalar.width())
        .map(|c| scalar.decode(c, big))
        .collect();
    let first_non_finite = values
        .iter()
        .position(|v| !v.is_finite())
        .map(|i| (i, Place::Byte(start + byte_skip + i * scalar.width())));
    // Cell-centred values: the lattice points are the cells' corners.
    let (dims, origin, association) = if cells {
        (
            samples.map(|n| n + 1),
            origin - 0.5 * spacing,
            Association::Cell,
        )
    } else {
        (samples, origin, Association::Point)
    };
    let name = path
        .file_stem()
        .map_or("values".into(), |s| s.to_string_lossy().into_owned());
    Ok(MeshData {
        lattice: Some(Lattice {
            dims,
            origin,
            spacing,
        }),
        arrays: vec![DataArray {
            name,
            association,
            components: 1,
            values,
            first_non_finite,
        }],
        ..Default::default()
    })
}

/// "key: value" (or "key:=value", a key/value pair that is not a field: ignored).
fn field(line: usize, text: &str) -> Option<(usize, String, String)> {
    if text.contains(":=") {
        return None;
    }
    let (key, value) = text.split_once(": ")?;
    Some((
        line,
        key.trim().to_ascii_lowercase(),
        value.trim().to_string(),
    ))
}

//! VTK XML ImageData (`.vti`): the reader and a writer.
//!
//! The reader takes what VTK and its users write: `ascii`, inline `binary` (base64, the
//! header encoded on its own or together with the data) and `appended` data (`raw` or
//! `base64`); uncompressed or zlib-compressed blocks (`vtkZLibDataCompressor`); `header_type`
//! UInt32 (the default when absent) or UInt64; any numeric type; both byte orders. Every count
//! and size is checked against the bytes that remain before anything is allocated, and an
//! error names the byte offset and the array. One piece, whose extent is the whole extent;
//! the axes must not be rotated (`Direction` the identity).
//!
//! The writer writes appended raw little-endian Float64 with a UInt64 header (VTK's own
//! default layout, without compression).

use std::io::Read;
use std::path::Path;

use base64::Engine;
use base64::engine::general_purpose::STANDARD as BASE64;
use glam::DVec3;
use quick_xml::events::{BytesStart, Event};

use super::{Association, DataArray, Lattice, MeshData, read_file, write_atomically};
use crate::error::{Error, Place, Result};
use crate::field::grid::{Sampling, VoxelGrid};

pub fn read(path: &Path) -> Result<MeshData> {
    let bytes = read_file(path)?;
    parse(path, &bytes)
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "Int8" => Scalar::I8,
            "UInt8" => Scalar::U8,
            "Int16" => Scalar::I16,
            "UInt16" => Scalar::U16,
            "Int32" => Scalar::I32,
            "UInt32" => Scalar::U32,
            "Int64" => Scalar::I64,
            "UInt64" => Scalar::U64,
            "Float32" => Scalar::F32,
            "Float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn width(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::I64 | Scalar::U64 | Scalar::F64 => 8,
        }
    }

    fn decode(self, b: &[u8], big: bool) -> f64 {
        macro_rules! get {
            ($t:ty) => {{
                let a = b.try_into().expect("width checked");
                if big {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                }
            }};
        }
        match self {
            Scalar::I8 => f64::from(b[0] as i8),
            Scalar::U8 => f64::from(b[0]),
            Scalar::I16 => f64::from(get!(i16)),
            Scalar::U16 => f64::from(get!(u16)),
            Scalar::I32 => f64::from(get!(i32)),
            Scalar::U32 => f64::from(get!(u32)),
            Scalar::I64 => get!(i64) as f64,
            Scalar::U64 => get!(u64) as f64,
            Scalar::F32 => f64::from(get!(f32)),
            Scalar::F64 => get!(f64),
        }
    }
}

/// What the VTKFile element says about binary data.
#[derive(Debug, Clone, Copy)]
struct Encoding {
    big_endian: bool,
    /// Width of the block header's integers: 4 (UInt32) or 8 (UInt64).
    header: usize,
    zlib: bool,
}

impl Encoding {
    fn word(&self, b: &[u8], i: usize) -> u64 {
        let w = &b[i * self.header..(i + 1) * self.header];
        if self.header == 4 {
            Scalar::U32.decode(w, self.big_endian) as u64
        } else if self.big_endian {
            u64::from_be_bytes(w.try_into().expect("8 bytes"))
        } else {
            u64::from_le_bytes(w.try_into().expect("8 bytes"))
        }
    }

    /// Bytes of the block header at the start of `b`: one count, or the compression header
    /// (blocks, block size, last block size, then each block's compressed size).
    fn header_len(&self, b: &[u8]) -> Option<usize> {
        if !self.zlib {
            return Some(self.header);
        }
        if b.len() < self.header {
            return None;
        }
        let blocks = usize::try_from(self.word(b, 0)).ok()?;
        blocks.checked_add(3)?.checked_mul(self.header)
    }
}

/// A DataArray element and where its data is.
struct ArrayEntry {
    name: String,
    association: Association,
    scalar: Scalar,
    components: usize,
    format: String,
    offset: Option<usize>,
    text: String,
    /// Byte offset of the element in the file.
    at: usize,
}

fn attribute(e: &BytesStart, name: &str) -> Option<String> {
    e.attributes()
        .flatten()
        .find(|a| a.key.as_ref() == name.as_bytes())
        .map(
            |a| match a.normalized_value(quick_xml::XmlVersion::Implicit1_0) {
                Ok(text) => text.into_owned(),
                Err(_) => String::from_utf8_lossy(&a.value).into_owned(),
            },
        )
}

fn numbers<const N: usize>(text: &str) -> Option<[f64; N]> {
    let values: Vec<f64> = text
        .split_ascii_whitespace()
        .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect::<Option<_>>()?;
    values.try_into().ok()
}

/// Parses the bytes of a `.vti` file (`path` names it in errors).
pub fn parse(path: &Path, bytes: &[u8]) -> Result<MeshData> {
    let bad = |at: usize, message: String| Error::parse(path, Place::Byte(at), message);
    // Appended data is binary: the XML ends where it starts, at the '_' after its tag.
    let appended_tag = find(bytes, b"<AppendedData");
    let (xml, appended) = match appended_tag {
        Some(start) => {
            let close = find(&bytes[start..], b">")
                .map(|i| start + i)
                .ok_or_else(|| bad(start, "AppendedData tag is not closed".into()))?;
            let tag = String::from_utf8_lossy(&bytes[start..close]);
            let encoding = tag
                .split("encoding=\"")
                .nth(1)
                .and_then(|r| r.split('"').next())
                .unwrap_or("raw")
                .to_string();
            let underscore = find(&bytes[close..], b"_")
                .map(|i| close + i + 1)
                .ok_or_else(|| bad(close, "AppendedData has no '_' before its data".into()))?;
            (&bytes[..start], Some((encoding, underscore)))
        }
        None => (bytes, None),
    };
    let mut reader = quick_xml::Reader::from_reader(xml);
    reader.config_mut().check_end_names = false;
    let mut buffer = Vec::new();
    let mut encoding = Encoding {
        big_endian: false,
        header: 4,
        zlib: false,
    };
    let mut file_type = None;
    let (mut whole, mut origin, mut spacing) = (None, DVec3::ZERO, DVec3::ONE);
    let mut pieces = 0;
    let mut association = None;
    let mut entries: Vec<ArrayEntry> = Vec::new();
    let mut open: Option<ArrayEntry> = None;
    // Elements open inside the open DataArray (VTK puts InformationKey elements after the
    // data): their text is not data.
    let mut nested = 0usize;
    loop {
        let at = reader.buffer_position() as usize;
        let event = reader
            .read_event_into(&mut buffer)
            .map_err(|e| bad(at, format!("XML: {e}")))?;
        match event {
            Event::Start(_) | Event::Empty(_) if open.is_some() => {
                nested += usize::from(matches!(event, Event::Start(_)));
            }
            Event::Start(ref e) | Event::Empty(ref e) => {
                let empty = matches!(event, Event::Empty(_));
                let name = e.name().as_ref().to_vec();
                match name.as_slice() {
                    b"VTKFile" => {
                        file_type = attribute(e, "type");
                        encoding.big_endian =
                            attribute(e, "byte_order").as_deref() == Some("BigEndian");
                        encoding.header = match attribute(e, "header_type").as_deref() {
                            None | Some("UInt32") => 4,
                            Some("UInt64") => 8,
                            Some(other) => {
                                return Err(bad(
                                    at,
                                    format!("header_type '{other}': expected UInt32 or UInt64"),
                                ));
                            }
                        };
                        encoding.zlib = match attribute(e, "compressor").as_deref() {
                            None | Some("") => false,
                            Some("vtkZLibDataCompressor") => true,
                            Some(other) => {
                                return Err(Error::unsupported(
                                    path,
                                    format!(
                                        "compressor '{other}' (byte {at}): meshhaze reads uncompressed and zlib-compressed (vtkZLibDataCompressor) files"
                                    ),
                                ));
                            }
                        };
                    }
                    b"ImageData" => {
                        let extent = attribute(e, "WholeExtent").unwrap_or_default();
                        whole = Some(numbers::<6>(&extent).ok_or_else(|| {
                            bad(at, format!("WholeExtent '{extent}': expected six integers"))
                        })?);
                        if let Some(o) = attribute(e, "Origin") {
                            origin = DVec3::from(numbers::<3>(&o).ok_or_else(|| {
                                bad(at, format!("Origin '{o}': expected three numbers"))
                            })?);
                        }
                        if let Some(s) = attribute(e, "Spacing") {
                            spacing = DVec3::from(numbers::<3>(&s).ok_or_else(|| {
                                bad(at, format!("Spacing '{s}': expected three numbers"))
                            })?);
                        }
                        if let Some(d) = attribute(e, "Direction") {
                            if numbers::<9>(&d)
                                != Some([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0])
                            {
                                return Err(Error::unsupported(
                                    path,
                                    format!(
                                        "Direction '{d}' (byte {at}): meshhaze reads grids whose axes are x, y and z"
                                    ),
                                ));
                            }
                        }
                    }
                    b"Piece" => {
                        pieces += 1;
                        let extent = attribute(e, "Extent").unwrap_or_default();
                        if pieces > 1 {
                            return Err(Error::unsupported(
                                path,
                                format!(
                                    "a second Piece (byte {at}): meshhaze reads ImageData files of one piece"
                                ),
                            ));
                        }
                        if whole.is_some() && numbers::<6>(&extent) != whole {
                            return Err(Error::unsupported(
                                path,
                                format!(
                                    "Piece Extent '{extent}' (byte {at}) is not the WholeExtent: meshhaze reads files of one whole piece"
                                ),
                            ));
                        }
                    }
                    b"PointData" if !empty => association = Some(Association::Point),
                    b"CellData" if !empty => association = Some(Association::Cell),
                    b"DataArray" => {
                        let Some(association) = association else {
                            continue; // arrays outside PointData/CellData (FieldData)
                        };
                        let type_name = attribute(e, "type").unwrap_or_default();
                        let scalar = Scalar::parse(&type_name).ok_or_else(|| {
                            bad(
                                at,
                                format!("DataArray type '{type_name}' is not a numeric type"),
                            )
                        })?;
                        let components = match attribute(e, "NumberOfComponents") {
                            None => 1,
                            Some(c) => c
                                .parse()
                                .ok()
                                .filter(|&c| c >= 1)
                                .ok_or_else(|| bad(at, format!("NumberOfComponents '{c}'")))?,
                        };
                        let offset = match attribute(e, "offset") {
                            None => None,
                            Some(o) => Some(o.trim().parse().map_err(|_| {
                                bad(at, format!("DataArray offset '{o}' is not a byte count"))
                            })?),
                        };
                        let entry = ArrayEntry {
                            name: attribute(e, "Name")
                                .unwrap_or_else(|| format!("array{}", entries.len())),
                            association,
                            scalar,
                            components,
                            format: attribute(e, "format").unwrap_or_else(|| "ascii".into()),
                            offset,
                            text: String::new(),
                            at,
                        };
                        if empty {
                            entries.push(entry);
                        } else {
                            open = Some(entry);
                        }
                    }
                    _ => {}
                }
            }
            Event::Text(t) => {
                if let Some(entry) = open.as_mut().filter(|_| nested == 0) {
                    entry.text.push_str(&String::from_utf8_lossy(&t));
                }
            }
            Event::End(_) if nested > 0 => nested -= 1,
            Event::End(e) => match e.name().as_ref() {
                b"DataArray" => entries.extend(open.take()),
                b"PointData" | b"CellData" => association = None,
                _ => {}
            },
            Event::Eof => break,
            _ => {}
        }
        buffer.clear();
    }
    if file_type.as_deref() != Some("ImageData") {
        return Err(Error::unsupported(
            path,
            format!(
                "VTKFile type {}: this reader takes ImageData (.vti)",
                file_type.as_deref().unwrap_or("(none)")
            ),
        ));
    }
    let whole = whole.ok_or_else(|| bad(0, "no ImageData element with a WholeExtent".into()))?;
    let mut dims = [0usize; 3];
    for k in 0..3 {
        let (a, b) = (whole[2 * k], whole[2 * k + 1]);
        if a.fract() != 0.0 || b.fract() != 0.0 || b < a {
            return Err(bad(
                0,
                format!("WholeExtent {whole:?}: axis {k} is not an integer range"),
            ));
        }
        dims[k] = (b - a) as usize + 1;
    }
    let lattice = Lattice {
        dims,
        origin: origin + spacing * DVec3::new(whole[0], whole[2], whole[4]),
        spacing,
    };
    let points = dims.iter().product::<usize>();
    let cells = dims
        .iter()
        .map(|&n| n.saturating_sub(1).max(1))
        .product::<usize>();
    let mut arrays = Vec::new();
    for entry in entries {
        let tuples = match entry.association {
            Association::Point => points,
            Association::Cell => cells,
        };
        let count = tuples * entry.components;
        let (values, starts) =
            decode_array(path, &entry, count, encoding, bytes, appended.as_ref())?;
        let first_non_finite = values
            .iter()
            .position(|v| !v.is_finite())
            .map(|i| (i, Place::Byte(starts + i * entry.scalar.width())));
        arrays.push(DataArray {
            name: entry.name,
            association: entry.association,
            components: entry.components,
            values,
            first_non_finite,
        });
    }
    Ok(MeshData {
        lattice: Some(lattice),
        arrays,
        ..Default::default()
    })
}

fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).position(|w| w == needle)
}

/// The values of one array, and the byte offset where its data starts (for error places).
fn decode_array(
    path: &Path,
    entry: &ArrayEntry,
    count: usize,
    encoding: Encoding,
    file: &[u8],
    appended: Option<&(String, usize)>,
) -> Result<(Vec<f64>, usize)> {
    let bad = |at: usize, message: String| {
        Error::parse(
            path,
            Place::Byte(at),
            format!("array '{}': {message}", entry.name),
        )
    };
    let width = entry.scalar.width();
    let bytes: Vec<u8>;
    let start;
    match entry.format.as_str() {
        "ascii" => {
            let mut values = Vec::with_capacity(count.min(entry.text.len() / 2 + 1));
            for token in entry.text.split_ascii_whitespace() {
                let v = token.parse::<f64>().map_err(|_| {
                    bad(
                        entry.at,
                        format!("'{token}' is not a number (value {})", values.len()),
                    )
                })?;
                values.push(v);
            }
            if values.len() != count {
                return Err(bad(
                    entry.at,
                    format!("expected {count} values, found {}", values.len()),
                ));
            }
            return Ok((values, entry.at));
        }
        "binary" => {
            let text: String = entry
                .text
                .chars()
                .filter(|c| !c.is_ascii_whitespace())
                .collect();
            bytes = decode_base64_block(text.as_bytes(), encoding).map_err(|m| bad(entry.at, m))?;
            start = entry.at;
        }
        "appended" => {
            let (kind, base) = appended.ok_or_else(|| {
                bad(
                    entry.at,
                    "format 'appended' but the file has no AppendedData".into(),
                )
            })?;
            let offset = entry
                .offset
                .ok_or_else(|| bad(entry.at, "appended data without an offset".into()))?;
            start = base
                .checked_add(offset)
                .filter(|&s| s <= file.len())
                .ok_or_else(|| {
                    bad(
                        entry.at,
                        format!("offset {offset} lies beyond the end of the file"),
                    )
                })?;
            bytes = match kind.as_str() {
                "raw" => raw_block(&file[start..], encoding).map_err(|m| bad(start, m))?,
                "base64" => {
                    let text: Vec<u8> = file[start..]
                        .iter()
                        .copied()
                        .take_while(|&c| c != b'<')
                        .filter(|c| !c.is_ascii_whitespace())
                        .collect();
                    decode_base64_block(&text, encoding).map_err(|m| bad(start, m))?
                }
                other => {
                    return Err(bad(
                        start,
                        format!("AppendedData encoding '{other}': expected raw or base64"),
                    ));
                }
            };
        }
        other => {
            return Err(bad(
                entry.at,
                format!("format '{other}': expected ascii, binary or appended"),
            ));
        }
    }
    let expected = count
        .checked_mul(width)
        .ok_or_else(|| bad(start, "size overflows".into()))?;
    if bytes.len() < expected {
        return Err(bad(
            start,
            format!(
                "expected {count} values ({expected} bytes), the block holds {} bytes",
                bytes.len()
            ),
        ));
    }
    let values = bytes[..expected]
        .chunks_exact(width)
        .map(|c| entry.scalar.decode(c, encoding.big_endian))
        .collect();
    Ok((values, start))
}

/// The data of a raw binary block: header (count, or compression header) then bytes.
fn raw_block(b: &[u8], encoding: Encoding) -> std::result::Result<Vec<u8>, String> {
    let header = encoding
        .header_len(b)
        .filter(|&h| h <= b.len())
        .ok_or_else(|| {
            format!(
                "the block header runs past the end of the data ({} bytes left)",
                b.len()
            )
        })?;
    let body = &b[header..];
    if !encoding.zlib {
        let n =
            usize::try_from(encoding.word(b, 0)).map_err(|_| "byte count overflows".to_string())?;
        return body
            .get(..n)
            .map(<[u8]>::to_vec)
            .ok_or_else(|| format!("the header announces {n} bytes, {} remain", body.len()));
    }
    inflate_blocks(&b[..header], body, encoding)
}

/// zlib blocks after a compression header: each inflated to its announced size.
fn inflate_blocks(
    header: &[u8],
    body: &[u8],
    encoding: Encoding,
) -> std::result::Result<Vec<u8>, String> {
    let blocks = encoding.word(header, 0) as usize;
    let block_size = encoding.word(header, 1) as usize;
    let last = encoding.word(header, 2) as usize;
    let mut sizes = Vec::with_capacity(blocks);
    let mut total = 0usize;
    for i in 0..blocks {
        let size = usize::try_from(encoding.word(header, 3 + i))
            .map_err(|_| "block size overflows".to_string())?;
        total = total.checked_add(size).ok_or("block sizes overflow")?;
        sizes.push(size);
    }
    if total > body.len() {
        return Err(format!(
            "the compressed blocks need {total} bytes, {} remain",
            body.len()
        ));
    }
    let expected_total = block_size
        .checked_mul(blocks.saturating_sub(1))
        .and_then(|a| a.checked_add(if last == 0 { block_size } else { last }))
        .filter(|_| blocks > 0)
        .unwrap_or(0);
    let mut out = Vec::with_capacity(expected_total.min(64 * body.len() + 1024));
    let mut at = 0;
    for (i, &size) in sizes.iter().enumerate() {
        let want = if i + 1 == blocks && last != 0 {
            last
        } else {
            block_size
        };
        let before = out.len();
        flate2::read::ZlibDecoder::new(&body[at..at + size])
            .take(want as u64 + 1)
            .read_to_end(&mut out)
            .map_err(|e| format!("zlib block {i} (at byte {at} of the data): {e}"))?;
        if out.len() - before != want {
            return Err(format!(
                "zlib block {i} inflates to {} bytes, the header announces {want}",
                out.len() - before
            ));
        }
        at += size;
    }
    Ok(out)
}

/// An inline or appended base64 block: the header encoded on its own (as VTK writes
/// compressed blocks) or together with the data (as it writes uncompressed ones); a header
/// of a multiple of 3 bytes reads the same either way. Only the block's own characters are
/// decoded (appended data holds every array's blocks one after the other).
fn decode_base64_block(text: &[u8], encoding: Encoding) -> std::result::Result<Vec<u8>, String> {
    let decode = |t: &[u8]| BASE64.decode(t).map_err(|e| format!("base64: {e}"));
    let chars = |bytes: usize| bytes.div_ceil(3) * 4;
    let prefix = |bytes: usize| {
        text.get(..chars(bytes))
            .ok_or_else(|| "the block runs past the end of the data".to_string())
    };
    // The first header word tells the header's length (the block count if compressed).
    let first = decode(prefix(encoding.header)?)?;
    let header_len = encoding
        .header_len(&first)
        .ok_or("the block header overflows")?;
    let header_chars = chars(header_len);
    let separate = header_len % 3 == 0 || prefix(header_len)?.ends_with(b"=");
    let header = decode(prefix(header_len)?)?;
    let header = header
        .get(..header_len)
        .ok_or("the block header is cut short")?;
    let data_len = if encoding.zlib {
        let blocks = (header_len / encoding.header).saturating_sub(3);
        (0..blocks)
            .map(|i| encoding.word(header, 3 + i) as usize)
            .try_fold(0usize, |a, n| a.checked_add(n))
            .ok_or("block sizes overflow")?
    } else {
        encoding.word(header, 0) as usize
    };
    let body = if separate {
        let end = header_chars
            .checked_add(chars(data_len))
            .filter(|&e| e <= text.len())
            .ok_or_else(|| format!("the header announces {data_len} bytes, fewer remain"))?;
        decode(&text[header_chars..end])?
    } else {
        let all = decode(
            prefix(header_len + data_len)
                .map_err(|_| format!("the header announces {data_len} bytes, fewer remain"))?,
        )?;
        all[header_len..].to_vec()
    };
    if !encoding.zlib {
        return body.get(..data_len).map(<[u8]>::to_vec).ok_or_else(|| {
            format!(
                "the header announces {data_len} bytes, {} remain",
                body.len()
            )
        });
    }
    inflate_blocks(header, &body, encoding)
}

/// Writes a grid as ImageData: appended raw little-endian Float64 with a UInt64 header.
pub fn write(path: &Path, grid: &VoxelGrid) -> Result<()> {
    let [nx, ny, nz] = grid.dims;
    let (o, s) = (grid.origin, grid.spacing);
    let section = match grid.sampling {
        Sampling::Points => "PointData",
        Sampling::Cells => "CellData",
    };
    let name = xml_escape(&grid.name);
    let extent = format!("0 {} 0 {} 0 {}", nx - 1, ny - 1, nz - 1);
    let xml = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <ImageData WholeExtent=\"{extent}\" Origin=\"{:e} {:e} {:e}\" Spacing=\"{:e} {:e} {:e}\">\n    <Piece Extent=\"{extent}\">\n      <{section} Scalars=\"{name}\">\n        <DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"1\" format=\"appended\" offset=\"0\"/>\n      </{section}>\n    </Piece>\n  </ImageData>\n  <AppendedData encoding=\"raw\">\n   _",
        o.x, o.y, o.z, s.x, s.y, s.z
    );
    write_atomically(path, |out| {
        out.write_all(xml.as_bytes())?;
        out.write_all(&((grid.values().len() * 8) as u64).to_le_bytes())?;
        let mut data = Vec::with_capacity(grid.values().len() * 8);
        for v in grid.values() {
            data.extend_from_slice(&v.to_le_bytes());
        }
        out.write_all(&data)?;
        out.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
    })
}

fn xml_escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

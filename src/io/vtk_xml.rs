//! What the VTK XML formats share (`.vti`, `.vtu`): the document (the VTKFile element's byte
//! order, header type and compressor; the dataset element; pieces; DataArray elements by the
//! section they are in), and the decoding of a DataArray in any of its forms: `ascii`, inline
//! `binary` (base64, the header encoded on its own or together with the data) and `appended`
//! (`raw` or `base64`), uncompressed or compressed (`vtkZLibDataCompressor`,
//! `vtkLZ4DataCompressor`: LZ4 blocks, `vtkLZMADataCompressor`: xz streams), with UInt32
//! or UInt64 block headers, any numeric type, either byte order. Every count and size is
//! checked against the bytes that remain before anything is allocated; errors name the byte
//! offset and the array.

use std::io::Read;
use std::path::Path;

use base64::Engine;
use base64::engine::general_purpose::STANDARD as BASE64;
use quick_xml::events::Event;

use crate::error::{Error, Place, Result};

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scalar {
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

    pub fn width(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::I64 | Scalar::U64 | Scalar::F64 => 8,
        }
    }

    pub fn decode(self, b: &[u8], big: bool) -> f64 {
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
pub struct Encoding {
    big_endian: bool,
    /// Width of the block header's integers: 4 (UInt32) or 8 (UInt64).
    header: usize,
    compressor: Option<Compressor>,
}

/// The bytes the first block of an xz stream unpacks to, from its LZMA2 chunk headers:
/// 12 bytes of stream header, a block header of 4 (first byte + 1) bytes, then chunks whose
/// control byte is 0 (end), 1 or 2 (stored: 16-bit size - 1, then the bytes) or >= 0x80
/// (LZMA: 21-bit unpacked size - 1, 16-bit packed size - 1, a properties byte from 0xC0 on).
fn xz_unpacked_size(stream: &[u8]) -> Option<usize> {
    if stream.get(..6)? != [0xfd, b'7', b'z', b'X', b'Z', 0] {
        return None;
    }
    let mut at = 12 + 4 * (usize::from(*stream.get(12)?) + 1);
    let mut total = 0usize;
    loop {
        let control = *stream.get(at)?;
        let be16 =
            |i: usize| Some(usize::from(*stream.get(i)?) << 8 | usize::from(*stream.get(i + 1)?));
        match control {
            0 => return Some(total),
            1 | 2 => {
                let size = be16(at + 1)? + 1;
                total = total.checked_add(size)?;
                at += 3 + size;
            }
            0x80..=0xff => {
                let unpacked = (usize::from(control & 0x1f) << 16 | be16(at + 1)?) + 1;
                let packed = be16(at + 3)? + 1;
                total = total.checked_add(unpacked)?;
                at += 5 + usize::from(control >= 0xc0) + packed;
            }
            _ => return None,
        }
    }
}

/// A sink that refuses to hold more than `limit` bytes.
struct Bounded {
    bytes: Vec<u8>,
    limit: usize,
}

impl std::io::Write for Bounded {
    fn write(&mut self, data: &[u8]) -> std::io::Result<usize> {
        if self.bytes.len() + data.len() > self.limit {
            return Err(std::io::Error::other(format!(
                "inflates to more than the {} bytes announced",
                self.limit
            )));
        }
        self.bytes.extend_from_slice(data);
        Ok(data.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The compressors VTK writes blocks with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Compressor {
    /// vtkZLibDataCompressor: a zlib stream per block.
    Zlib,
    /// vtkLZ4DataCompressor: an LZ4 block (no frame) per block.
    Lz4,
    /// vtkLZMADataCompressor: an xz stream per block.
    Lzma,
}

impl Compressor {
    /// Block `i`, which must decompress to exactly `want` bytes, appended to `out`.
    fn decompress(
        self,
        block: &[u8],
        want: usize,
        i: usize,
        out: &mut Vec<u8>,
    ) -> std::result::Result<(), String> {
        let before = out.len();
        let failed = |name: &str, e: String| format!("{name} block {i}: {e}");
        match self {
            Compressor::Zlib => {
                // Deflate expands at most 1032-fold: a larger announced size is a damaged
                // header, not a reason to inflate that much.
                if want > 1032 * block.len() + 64 {
                    return Err(failed(
                        "zlib",
                        format!("{} bytes cannot inflate to {want}", block.len()),
                    ));
                }
                flate2::read::ZlibDecoder::new(block)
                    .take((want as u64).saturating_add(1))
                    .read_to_end(out)
                    .map_err(|e| failed("zlib", e.to_string()))?;
            }
            Compressor::Lz4 => {
                // LZ4 expands at most 255-fold: a larger announced size is a damaged header,
                // not a reason to allocate it.
                if want > 255 * block.len() + 16 {
                    return Err(failed(
                        "lz4",
                        format!("{} bytes cannot inflate to {want}", block.len()),
                    ));
                }
                let inflated = lz4_flex::block::decompress(block, want)
                    .map_err(|e| failed("lz4", e.to_string()))?;
                out.extend_from_slice(&inflated);
            }
            Compressor::Lzma => {
                // lzma-rs holds the whole output before it writes any: the sizes the LZMA2
                // chunks announce are checked first, so a bomb never inflates.
                let unpacked = xz_unpacked_size(block)
                    .ok_or_else(|| failed("lzma", "not an xz stream of LZMA2 chunks".into()))?;
                if unpacked != want {
                    return Err(failed(
                        "lzma",
                        format!(
                            "its chunks unpack to {unpacked} bytes, the header announces {want}"
                        ),
                    ));
                }
                let mut inflated = Bounded {
                    bytes: Vec::with_capacity(want),
                    limit: want,
                };
                lzma_rs::xz_decompress(&mut std::io::BufReader::new(block), &mut inflated)
                    .map_err(|e| failed("lzma", e.to_string()))?;
                out.extend_from_slice(&inflated.bytes);
            }
        }
        if out.len() - before != want {
            return Err(format!(
                "{self:?} block {i} inflates to {} bytes, the header announces {want}",
                out.len() - before
            ));
        }
        Ok(())
    }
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
        if self.compressor.is_none() {
            return Some(self.header);
        }
        if b.len() < self.header {
            return None;
        }
        let blocks = usize::try_from(self.word(b, 0)).ok()?;
        blocks.checked_add(3)?.checked_mul(self.header)
    }
}

/// Where a DataArray sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Section {
    Points,
    Cells,
    PointData,
    CellData,
}

/// A DataArray element and where its data is.
pub struct ArrayEntry {
    pub name: String,
    pub section: Section,
    /// Index of the Piece it belongs to.
    pub piece: usize,
    pub scalar: Scalar,
    pub components: usize,
    format: String,
    offset: Option<usize>,
    text: String,
    /// Byte offset of the element in the file.
    pub at: usize,
}

/// An element's attributes, unescaped, and where it starts.
pub struct Element {
    pub attributes: Vec<(String, String)>,
    pub at: usize,
}

impl Element {
    pub fn get(&self, name: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
}

/// A parsed VTK XML file: everything but the arrays' data, which [`Document::values`]
/// decodes on demand.
pub struct Document<'a> {
    pub file_type: String,
    pub encoding: Encoding,
    /// The element named by the file type (ImageData, UnstructuredGrid).
    pub dataset: Option<Element>,
    pub pieces: Vec<Element>,
    /// The DataSet elements of a Collection (`.pvd`).
    pub datasets: Vec<Element>,
    pub arrays: Vec<ArrayEntry>,
    file: &'a [u8],
    /// The encoding of the AppendedData element and where its data starts (after the '_').
    appended: Option<(String, usize)>,
}

/// Reads the structure of a VTK XML file.
pub fn parse_document<'a>(path: &Path, bytes: &'a [u8]) -> Result<Document<'a>> {
    let bad = |at: usize, message: String| Error::parse(path, Place::Byte(at), message);
    // Appended data is binary: the XML ends where it starts, at the '_' after its tag.
    let (xml, appended) = match find(bytes, b"<AppendedData") {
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
    let mut document = Document {
        file_type: String::new(),
        encoding: Encoding {
            big_endian: false,
            header: 4,
            compressor: None,
        },
        dataset: None,
        pieces: Vec::new(),
        datasets: Vec::new(),
        arrays: Vec::new(),
        file: bytes,
        appended,
    };
    let mut section: Option<Section> = None;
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
                let element = Element {
                    attributes: e
                        .attributes()
                        .flatten()
                        .map(|a| {
                            let value = match a.normalized_value(quick_xml::XmlVersion::Implicit1_0)
                            {
                                Ok(text) => text.into_owned(),
                                Err(_) => String::from_utf8_lossy(&a.value).into_owned(),
                            };
                            (String::from_utf8_lossy(a.key.as_ref()).into_owned(), value)
                        })
                        .collect(),
                    at,
                };
                let name = e.name().as_ref().to_vec();
                match name.as_slice() {
                    b"VTKFile" => {
                        document.file_type = element.get("type").unwrap_or_default().to_string();
                        let encoding = &mut document.encoding;
                        encoding.big_endian = element.get("byte_order") == Some("BigEndian");
                        encoding.header = match element.get("header_type") {
                            None | Some("UInt32") => 4,
                            Some("UInt64") => 8,
                            Some(other) => {
                                return Err(bad(
                                    at,
                                    format!("header_type '{other}': expected UInt32 or UInt64"),
                                ));
                            }
                        };
                        encoding.compressor = match element.get("compressor") {
                            None | Some("") => None,
                            Some("vtkZLibDataCompressor") => Some(Compressor::Zlib),
                            Some("vtkLZ4DataCompressor") => Some(Compressor::Lz4),
                            Some("vtkLZMADataCompressor") => Some(Compressor::Lzma),
                            Some(other) => {
                                return Err(Error::unsupported(
                                    path,
                                    format!(
                                        "compressor '{other}' (byte {at}): meshhaze reads uncompressed files and vtkZLibDataCompressor, vtkLZ4DataCompressor and vtkLZMADataCompressor blocks"
                                    ),
                                ));
                            }
                        };
                    }
                    b"Piece" => document.pieces.push(element),
                    b"DataSet" => document.datasets.push(element),
                    b"Points" if !empty => section = Some(Section::Points),
                    b"Cells" if !empty => section = Some(Section::Cells),
                    b"PointData" if !empty => section = Some(Section::PointData),
                    b"CellData" if !empty => section = Some(Section::CellData),
                    b"DataArray" => {
                        let Some(section) = section else {
                            continue; // arrays outside those sections (FieldData)
                        };
                        let entry = array_entry(path, &element, section, &document)?;
                        if empty {
                            document.arrays.push(entry);
                        } else {
                            open = Some(entry);
                        }
                    }
                    other if other == document.file_type.as_bytes() => {
                        document.dataset = Some(element);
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
                b"DataArray" => document.arrays.extend(open.take()),
                b"Points" | b"Cells" | b"PointData" | b"CellData" => section = None,
                _ => {}
            },
            Event::Eof => break,
            _ => {}
        }
        buffer.clear();
    }
    Ok(document)
}

fn array_entry(
    path: &Path,
    element: &Element,
    section: Section,
    document: &Document,
) -> Result<ArrayEntry> {
    let at = element.at;
    let bad = |message: String| Error::parse(path, Place::Byte(at), message);
    let type_name = element.get("type").unwrap_or_default();
    let scalar = Scalar::parse(type_name).ok_or_else(|| {
        bad(format!(
            "DataArray type '{type_name}' is not a numeric type"
        ))
    })?;
    let components = match element.get("NumberOfComponents") {
        None => 1,
        Some(c) => c
            .parse()
            .ok()
            .filter(|&c| c >= 1)
            .ok_or_else(|| bad(format!("NumberOfComponents '{c}'")))?,
    };
    let offset = match element.get("offset") {
        None => None,
        Some(o) => Some(
            o.trim()
                .parse()
                .map_err(|_| bad(format!("DataArray offset '{o}' is not a byte count")))?,
        ),
    };
    Ok(ArrayEntry {
        name: element
            .get("Name")
            .map_or_else(|| format!("array{}", document.arrays.len()), str::to_string),
        section,
        piece: document.pieces.len().saturating_sub(1),
        scalar,
        components,
        format: element.get("format").unwrap_or("ascii").to_string(),
        offset,
        text: String::new(),
        at,
    })
}

impl Document<'_> {
    /// The values of an array (`count` values, or all its data holds when None), and the
    /// byte offset where its data starts.
    pub fn values(
        &self,
        path: &Path,
        entry: &ArrayEntry,
        count: Option<usize>,
    ) -> Result<(Vec<f64>, usize)> {
        decode_array(
            path,
            entry,
            count,
            self.encoding,
            self.file,
            self.appended.as_ref(),
        )
    }
}

/// N finite numbers separated by whitespace.
pub fn numbers<const N: usize>(text: &str) -> Option<[f64; N]> {
    let values: Vec<f64> = text
        .split_ascii_whitespace()
        .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect::<Option<_>>()?;
    values.try_into().ok()
}

fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).position(|w| w == needle)
}

/// The values of one array, and the byte offset where its data starts (for error places).
fn decode_array(
    path: &Path,
    entry: &ArrayEntry,
    count: Option<usize>,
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
            let mut values = Vec::with_capacity(count.unwrap_or(0).min(entry.text.len() / 2 + 1));
            for token in entry.text.split_ascii_whitespace() {
                let v = token.parse::<f64>().map_err(|_| {
                    bad(
                        entry.at,
                        format!("'{token}' is not a number (value {})", values.len()),
                    )
                })?;
                values.push(v);
            }
            if let Some(count) = count.filter(|&c| c != values.len()) {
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
    let count = count.unwrap_or(bytes.len() / width);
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
    let Some(compressor) = encoding.compressor else {
        let n =
            usize::try_from(encoding.word(b, 0)).map_err(|_| "byte count overflows".to_string())?;
        return body
            .get(..n)
            .map(<[u8]>::to_vec)
            .ok_or_else(|| format!("the header announces {n} bytes, {} remain", body.len()));
    };
    inflate_blocks(&b[..header], body, encoding, compressor)
}

/// Compressed blocks after a compression header: each inflated to its announced size.
fn inflate_blocks(
    header: &[u8],
    body: &[u8],
    encoding: Encoding,
    compressor: Compressor,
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
        compressor
            .decompress(&body[at..at + size], want, i, &mut out)
            .map_err(|e| format!("{e} (at byte {at} of the data)"))?;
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
    // The base64 characters of `bytes` bytes; None where that count overflows (a length
    // from the file no text can hold).
    let chars = |bytes: usize| bytes.div_ceil(3).checked_mul(4);
    let past_end = || "the block runs past the end of the data".to_string();
    let prefix = |bytes: usize| {
        chars(bytes)
            .and_then(|n| text.get(..n))
            .ok_or_else(past_end)
    };
    // The first header word tells the header's length (the block count if compressed).
    let first = decode(prefix(encoding.header)?)?;
    let header_len = encoding
        .header_len(&first)
        .ok_or("the block header overflows")?;
    let header_chars = chars(header_len).ok_or_else(past_end)?;
    let separate = header_len % 3 == 0 || prefix(header_len)?.ends_with(b"=");
    let header = decode(prefix(header_len)?)?;
    let header = header
        .get(..header_len)
        .ok_or("the block header is cut short")?;
    let data_len = if encoding.compressor.is_some() {
        let blocks = (header_len / encoding.header).saturating_sub(3);
        (0..blocks)
            .map(|i| usize::try_from(encoding.word(header, 3 + i)).ok())
            .try_fold(0usize, |a, n| a.checked_add(n?))
            .ok_or("block sizes overflow")?
    } else {
        usize::try_from(encoding.word(header, 0)).map_err(|_| "the block length overflows")?
    };
    let fewer = || format!("the header announces {data_len} bytes, fewer remain");
    let body = if separate {
        let end = chars(data_len)
            .and_then(|n| header_chars.checked_add(n))
            .filter(|&e| e <= text.len())
            .ok_or_else(fewer)?;
        decode(&text[header_chars..end])?
    } else {
        let total = header_len.checked_add(data_len).ok_or_else(fewer)?;
        let all = decode(prefix(total).map_err(|_| fewer())?)?;
        all[header_len..].to_vec()
    };
    let Some(compressor) = encoding.compressor else {
        return body.get(..data_len).map(<[u8]>::to_vec).ok_or_else(|| {
            format!(
                "the header announces {data_len} bytes, {} remain",
                body.len()
            )
        });
    };
    inflate_blocks(header, &body, encoding, compressor)
}

/// Text for an XML attribute.
pub fn xml_escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

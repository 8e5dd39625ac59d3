//! Pass 1 in parts (`--part K/N`, one job of an array each) and their merge: a part file
//! keeps a part's exact sums ([`PhotonSums`]), so that the merge of parts 1 to N writes the
//! illumination file of one whole run, the same bytes.
//!
//! A part file (little-endian): the magic, the illumination format version, a u32 length
//! and a JSON [`PartHeader`], then the exact sums as i128 (P, the surfaces' store with three
//! per entry, the 15 energy accounts, the path length), S_j as f64, the node shadows as
//! illumination files keep them, and an FNV-1a checksum of all that precedes it.

use std::path::{Path, PathBuf};

use super::energize::PhotonSums;
use super::energize::part_photons;
use super::exact_sum::{ExactSums, Quantum};
use super::illumination::{
    IlluminationHeader, MAGIC as ILLUMINATION_MAGIC, checked_body, file_bytes, framed,
    read_shadows, shadow_section,
};
use super::node_shadows::NodeShadows;
use super::share::Part;
use crate::error::{Error, Place, Result};

const MAGIC: &[u8; 16] = b"MESHHAZE-PART\0\0\0";

/// What a part file says of itself, beside its sums.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PartHeader {
    /// The header the merged illumination will have (the whole run's).
    pub illumination: IlluminationHeader,
    pub part: Part,
    pub photons: u64,
    pub interceptions: u64,
    pub tet_crossings: u64,
    /// The exponents of the sums' quanta: P, the surfaces' store and the energies; the
    /// path length.
    pub power_quantum: i32,
    pub path_quantum: i32,
}

/// A part as read from its file.
pub struct SavedPart {
    pub header: PartHeader,
    pub sums: PhotonSums,
    pub sigma_s_volume: Vec<f64>,
    /// The node shadows as the file keeps them.
    shadows: Vec<u8>,
}

/// The number of P's entries, of the surfaces' sums and of S_j's a header implies.
fn sizes(h: &IlluminationHeader) -> Option<(usize, usize, usize)> {
    let cells = h.grid.count();
    let power = cells.checked_mul(h.bins.count())?.checked_mul(h.channels)?;
    let surface = usize::try_from(h.surface_cells).ok()?.checked_mul(6)?;
    Some((power, surface, cells.checked_mul(h.channels)?))
}

/// Writes a part's file, atomically.
pub fn save_part(
    path: &Path,
    illumination: &IlluminationHeader,
    part: Part,
    sums: &PhotonSums,
    sigma_s_volume: &[f64],
    shadows: Option<&NodeShadows>,
) -> Result<()> {
    let header = PartHeader {
        illumination: illumination.clone(),
        part,
        photons: sums.photons,
        interceptions: sums.interceptions,
        tet_crossings: sums.tet_crossings,
        power_quantum: sums.power.quantum.exponent,
        path_quantum: sums.path_length.quantum.exponent,
    };
    let json = serde_json::to_vec(&header).expect("headers serialise");
    let bytes = framed(MAGIC, &json, |bytes| {
        for sums in [&sums.power, &sums.surface, &sums.energy, &sums.path_length] {
            for n in &sums.sums {
                bytes.extend_from_slice(&n.to_le_bytes());
            }
        }
        for v in sigma_s_volume {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        bytes.extend_from_slice(&shadow_section(shadows));
    });
    crate::io::write_atomically(path, |out| out.write_all(&bytes))
}

/// Reads and checks a part file.
pub fn read_part(path: &Path) -> Result<SavedPart> {
    let bad = |at: usize, message: String| Error::parse(path, Place::Byte(at), message);
    let bytes = crate::io::read_file(path)?;
    if bytes.starts_with(ILLUMINATION_MAGIC) {
        return Err(bad(
            0,
            "a whole illumination, not a part of one (--part K/N --save-illumination writes parts; part 1/1 is the whole)".into(),
        ));
    }
    let (body, header_end) = checked_body(path, &bytes, MAGIC, "a meshhaze part file")?;
    let header: PartHeader = serde_json::from_slice(&bytes[24..header_end])
        .map_err(|e| bad(24, format!("header: {e}")))?;
    let part = header.part;
    if !part.is_valid() {
        return Err(bad(
            24,
            format!(
                "part {} of {}: not a part",
                part.index.saturating_add(1),
                part.count
            ),
        ));
    }
    let photons = part_photons(part, header.illumination.rays);
    if header.photons != photons {
        return Err(bad(
            24,
            format!(
                "part {} of {} of {} photons holds {} photons, not {photons}",
                part.index + 1,
                part.count,
                header.illumination.rays,
                header.photons
            ),
        ));
    }
    let quanta = [header.power_quantum, header.path_quantum];
    if quanta.iter().any(|q| !(-900..=900).contains(q)) {
        return Err(bad(
            24,
            format!("the sums' quanta 2^{quanta:?} are out of range"),
        ));
    }
    let (power, surface, cells) = sizes(&header.illumination)
        .ok_or_else(|| bad(24, "the header's store is too large to address".into()))?;
    let sums_len = power + surface + 16;
    let expected = sums_len
        .checked_mul(16)
        .and_then(|s| s.checked_add(8 * cells))
        .and_then(|s| s.checked_add(header_end));
    let Some(shadows_at) = expected.filter(|&e| e <= body.len()) else {
        return Err(bad(
            header_end,
            format!(
                "expected {sums_len} sums and {cells} values of S_j, found {} bytes",
                body.len() - header_end
            ),
        ));
    };
    let mut integers = body[header_end..]
        .chunks_exact(16)
        .map(|c| i128::from_le_bytes(c.try_into().unwrap()));
    let mut take = |n: usize, quantum: i32| ExactSums {
        quantum: Quantum { exponent: quantum },
        sums: integers.by_ref().take(n).collect(),
    };
    let sums = PhotonSums {
        power: take(power, header.power_quantum),
        surface: take(surface, header.power_quantum),
        energy: take(15, header.power_quantum),
        path_length: take(1, header.path_quantum),
        photons: header.photons,
        interceptions: header.interceptions,
        tet_crossings: header.tet_crossings,
    };
    let sigma_at = header_end + 16 * sums_len;
    let sigma_s_volume: Vec<f64> = body[sigma_at..shadows_at]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    if let Some(i) = sigma_s_volume
        .iter()
        .position(|v| !v.is_finite() || *v < 0.0)
    {
        return Err(bad(
            sigma_at + 8 * i,
            format!("S_j value {i} is negative or not finite"),
        ));
    }
    // The node shadows are copied as they are, once checked to fill the rest of the file.
    let shadows = &body[shadows_at..];
    match read_shadows(shadows, &header.illumination.lights) {
        Ok((_, length)) if length == shadows.len() => {}
        Ok((_, length)) => {
            return Err(bad(
                shadows_at + length,
                format!("{} bytes after the node shadows", shadows.len() - length),
            ));
        }
        Err((at, message)) => return Err(bad(shadows_at + at, message)),
    }
    Ok(SavedPart {
        header,
        sums,
        sigma_s_volume,
        shadows: shadows.to_vec(),
    })
}

/// What a merge made: the whole run's photons and energies.
pub struct Merged {
    pub parts: u64,
    pub sums: PhotonSums,
}

/// Merges the part files `paths` (parts 1 to N of one pass 1, each once, in any order) into
/// the illumination file `out`: the bytes one whole run would save. Refuses parts of another
/// scene, a missing or repeated part, naming the files.
pub fn merge(paths: &[PathBuf], out: &Path) -> Result<Merged> {
    let Some((first_path, rest)) = paths.split_first() else {
        return Err(Error::Usage("merge: name the part files".into()));
    };
    let first = read_part(first_path)?;
    let count = first.header.part.count;
    let mut seen = std::collections::BTreeMap::from([(first.header.part.index, first_path)]);
    let mut sums = first.sums.clone();
    for path in rest {
        // One part in memory beside the sum.
        let part = read_part(path)?;
        let (a, b) = (&first.header.illumination, &part.header.illumination);
        let names = [first_path, path].map(|p| p.file_name().unwrap_or_default().to_string_lossy());
        let mut differences = a.differences_as(b, [&names[0], &names[1]]);
        for (entry, x, y) in [
            ("photons", a.rays.to_string(), b.rays.to_string()),
            ("seed", a.seed.to_string(), b.seed.to_string()),
            ("estimator", a.estimator.clone(), b.estimator.clone()),
        ] {
            if x != y {
                differences.push(format!("{entry}: {x} ({}) vs {y} ({})", names[0], names[1]));
            }
        }
        let mismatch = if !differences.is_empty() {
            Some(differences.join("; "))
        } else if a != b {
            Some("the pass-1 settings or the meshhaze version differ".to_string())
        } else if part.header.part.count != count {
            Some(format!(
                "it is a part of {}, {} of {count}",
                part.header.part.count,
                first_path.display()
            ))
        } else if [part.header.power_quantum, part.header.path_quantum]
            != [first.header.power_quantum, first.header.path_quantum]
        {
            Some("its sums are in other quanta (another meshhaze)".to_string())
        } else if part.sigma_s_volume != first.sigma_s_volume || part.shadows != first.shadows {
            Some("its S_j or node shadows differ (another mesh, or another build)".to_string())
        } else {
            None
        };
        if let Some(why) = mismatch {
            return Err(Error::Usage(format!(
                "{} is not a part of the same pass 1 as {}: {why}",
                path.display(),
                first_path.display()
            )));
        }
        if let Some(other) = seen.insert(part.header.part.index, path) {
            return Err(Error::Usage(format!(
                "part {} of {count} is given twice: {} and {}",
                part.header.part.index + 1,
                other.display(),
                path.display()
            )));
        }
        sums.absorb(&part.sums);
    }
    // Every part is named once, so the parts are all there where there are `count`.
    if seen.len() as u64 != count {
        let missing: Vec<String> = (0..count)
            .filter(|k| !seen.contains_key(k))
            .take(10)
            .map(|k| (k + 1).to_string())
            .collect();
        let more = count - seen.len() as u64 - missing.len() as u64;
        return Err(Error::Usage(format!(
            "merge: {} of the {count} parts missing: part {}{}",
            count - seen.len() as u64,
            missing.join(", "),
            if more > 0 {
                format!(" and {more} more")
            } else {
                String::new()
            }
        )));
    }
    let deposits = sums.deposits();
    let bytes = file_bytes(
        &first.header.illumination,
        &deposits.power,
        &first.sigma_s_volume,
        &first.shadows,
        &deposits.surface,
    );
    crate::io::write_atomically(out, |o| o.write_all(&bytes))?;
    Ok(Merged { parts: count, sums })
}

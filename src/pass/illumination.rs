//! The optical-voxel store where the two passes meet (DESIGN.md §3): scattered power by
//! incoming-direction bin, S_j, and the in-scattered radiance by outgoing bin,
//!   Ls[j][n] = sum_m Phi[m][n] P[j][m] / S_j      (W / (m^2 sr) per unit sigma_s path).
//!
//! In colour every entry is per channel c: P_c is the power scattered in channel c and
//! S_j,c = int over C_j of sigma rho C_c dV, so that Ls_c times the local sigma rho C_c(x)
//! is the in-scattered radiance. A grey scene keeps one channel (a third of the memory); any
//! colour option keeps three, which a white one fills with the grey values.

use glam::DVec3;
use rayon::prelude::*;

use crate::colour::Rgb;

use super::node_shadows::NodeShadows;
use super::optical_grid::{CentreFrame, CentreFrames, OpticalGrid};
use crate::optics::bins::DirectionBins;

#[derive(Debug, Clone)]
pub struct Illumination {
    pub grid: OpticalGrid,
    pub bins: DirectionBins,
    /// Channels per entry: 1 (grey) or 3 (R, G, B).
    pub channels: usize,
    /// P[(j * bins + m) * channels + c]: power scattered in cell j by light arriving along
    /// bin m (W).
    pub power: Vec<f64>,
    /// S[j * channels + c] = int over C_j of sigma_s,c dV (m^2).
    pub sigma_s_volume: Vec<f64>,
    /// Ls[(j * bins + n) * channels + c] (W / (m^2 sr)).
    radiance: Vec<f32>,
}

/// An illumination file's contents: the optical voxels' store, and what pass 2 took from
/// the same pass 1 and saves beside it because it depends only on what the header fixes: the
/// optical depths from the nodes to the suns and lamps, and the power pass 1 left on the
/// surfaces per store cell and side ([`crate::surface::store::SurfaceStore::power`]).
pub struct SavedIllumination {
    pub illumination: Illumination,
    pub shadows: Option<NodeShadows>,
    pub surface_power: Option<Vec<Rgb>>,
}

impl Illumination {
    /// The store from pass 1's deposits, converted to radiance with the phase matrix.
    ///
    /// Cell by cell in parallel (each cell's radiance depends on its own deposits only), and
    /// in each cell row by row of Phi: the sums over m run in the same order for every n, so
    /// the loop over n vectorises and reads Phi in memory order; bins that received nothing
    /// add nothing (each term Phi[m][n] P[m] >= +0, so skipping a zero one changes no bit).
    pub fn new(
        grid: OpticalGrid,
        bins: DirectionBins,
        channels: usize,
        power: Vec<f64>,
        sigma_s_volume: Vec<f64>,
        phase_matrix: &[f64],
    ) -> Illumination {
        let nb = bins.count();
        let ch = channels;
        let pooled = pool_slivers(&grid, nb, ch, &power, &sigma_s_volume);
        let mut radiance = vec![0f32; power.len()];
        radiance
            .par_chunks_mut(nb * ch)
            .enumerate()
            .zip(power.par_chunks(nb * ch).zip(sigma_s_volume.par_chunks(ch)))
            .for_each_init(
                || vec![0.0; nb],
                |sums, ((cell, out), (p, s))| {
                    let (p, s) = match pooled.slot[cell] {
                        Some(k) => (&pooled.power[k][..], &pooled.volume[k][..]),
                        None => (p, s),
                    };
                    for (c, &s) in s.iter().enumerate() {
                        let p = p.iter().skip(c).step_by(ch);
                        if s <= 0.0 || p.clone().all(|&x| x == 0.0) {
                            continue;
                        }
                        sums.fill(0.0);
                        for (row, &pm) in phase_matrix.chunks_exact(nb).zip(p) {
                            if pm != 0.0 {
                                for (sum, &phi) in sums.iter_mut().zip(row) {
                                    *sum += phi * pm;
                                }
                            }
                        }
                        for (out, &sum) in out.iter_mut().skip(c).step_by(ch).zip(sums.iter()) {
                            *out = (sum / s) as f32;
                        }
                    }
                },
            );
        Illumination {
            grid,
            bins,
            channels,
            power,
            sigma_s_volume,
            radiance,
        }
    }

    /// Ls leaving along unit w_out, at the points of one camera ray (see [`RayRadiance`]).
    pub fn along(&self, w_out: DVec3) -> RayRadiance<'_> {
        RayRadiance {
            store: self,
            directions: self.bins.interpolation(w_out),
            frames: self.grid.centre_frames(),
            kept: usize::MAX,
            corners: CornerRadiance::default(),
        }
    }

    pub fn memory_bytes(&self) -> usize {
        self.power.capacity() * 8
            + self.sigma_s_volume.capacity() * 8
            + self.radiance.capacity() * 4
    }
}

/// A sliver holds, in some channel, less than this fraction of the sigma_s volume of its
/// fullest face neighbour (see [`pool_slivers`]).
const SLIVER: f64 = 0.1;

/// The pooled deposits of the slivers: cells at the medium's boundary (next to a cell without
/// medium, or to the grid's edge) that hold a little medium beside much fuller ones, where a
/// cut through the boundary leaves a tiny S_j and Ls = P / S_j a heavy tail (a low density
/// inside the medium, next to a front, is not a sliver). A sliver's radiance is found instead from its own deposits and those of its
/// face neighbours together,
///   Ls[j][n] = sum_m Phi[m][n] (P[j][m] + sum_k P[k][m]) / (S_j + sum_k S_k),
/// the same ratio over a larger volume (its expectation moves toward the neighbours').
struct Pooled {
    /// Per cell, its index in `power` and `volume` if it is a sliver.
    slot: Vec<Option<usize>>,
    power: Vec<Vec<f64>>,
    volume: Vec<Vec<f64>>,
}

fn pool_slivers(grid: &OpticalGrid, nb: usize, ch: usize, power: &[f64], volume: &[f64]) -> Pooled {
    let dims = grid.dims;
    let neighbours = |cell: usize| {
        let p = [
            cell % dims[0],
            cell / dims[0] % dims[1],
            cell / (dims[0] * dims[1]),
        ];
        (0..6).filter_map(move |k| {
            let (a, up) = (k / 2, k % 2 == 1);
            let mut q = p;
            if up {
                (q[a] + 1 < dims[a]).then(|| q[a] += 1)?;
            } else {
                (q[a] > 0).then(|| q[a] -= 1)?;
            }
            Some(grid.index(q))
        })
    };
    // Whether a cell lies at the medium's boundary in channel c: one of its 26 neighbours
    // holds no medium there, or lies outside the grid.
    let at_boundary = |cell: usize, c: usize| {
        let p = [
            cell % dims[0],
            cell / dims[0] % dims[1],
            cell / (dims[0] * dims[1]),
        ];
        (0..27).filter(|&k| k != 13).any(|k| {
            let mut q = [0usize; 3];
            for a in 0..3 {
                let step = [k % 3, k / 3 % 3, k / 9][a];
                let Some(v) = (p[a] + step).checked_sub(1).filter(|&v| v < dims[a]) else {
                    return true;
                };
                q[a] = v;
            }
            volume[grid.index(q) * ch + c] <= 0.0
        })
    };
    let mut pooled = Pooled {
        slot: vec![None; grid.count()],
        power: Vec::new(),
        volume: Vec::new(),
    };
    for cell in 0..grid.count() {
        let sliver = (0..ch).any(|c| {
            let own = volume[cell * ch + c];
            let fullest = neighbours(cell)
                .map(|k| volume[k * ch + c])
                .fold(0.0, f64::max);
            own > 0.0 && own < SLIVER * fullest && at_boundary(cell, c)
        });
        if !sliver {
            continue;
        }
        let mut p = power[cell * nb * ch..(cell + 1) * nb * ch].to_vec();
        let mut s = volume[cell * ch..(cell + 1) * ch].to_vec();
        for k in neighbours(cell) {
            for (a, b) in p.iter_mut().zip(&power[k * nb * ch..(k + 1) * nb * ch]) {
                *a += b;
            }
            for (a, b) in s.iter_mut().zip(&volume[k * ch..(k + 1) * ch]) {
                *a += b;
            }
        }
        pooled.slot[cell] = Some(pooled.power.len());
        pooled.power.push(p);
        pooled.volume.push(s);
    }
    pooled
}

/// Ls at the points of one camera ray, leaving along its direction: trilinear over the
/// centres of cells that hold medium (weights renormalised over them, so the edge of the
/// haze is not darkened by empty neighbours), bilinear between bin centres in direction.
///
/// The direction's bin weights are found once per ray, and the eight cells around the last
/// point, with their radiance in that direction, are kept while the ray stays between the
/// same cell centres (over many tets, the cells being coarse). Both sums run over all eight
/// cells ([`CornerRadiance`]) as nested blends ([`CentreFrame::interpolate`]); where all
/// eight hold medium the weights sum to 1 and only the radiance is interpolated.
pub struct RayRadiance<'a> {
    store: &'a Illumination,
    directions: [(usize, f64); 4],
    /// The grid's placement, read once per ray.
    frames: CentreFrames,
    /// The index of the kept frame's lower cell (`usize::MAX`: none yet).
    kept: usize,
    corners: CornerRadiance,
}

/// The eight cells of a frame as the trilinear interpolation reads them: each one's radiance
/// toward the ray (0 without medium), and, per channel, 1 where it holds medium (S_j,c > 0),
/// 0 where not, so that
///   Ls_c = sum_k w_k L_k,c / sum_k w_k m_k,c
/// interpolates over all eight (the terms of empty cells are 0, so the sums are those over
/// the cells with medium in that channel: a cell whose haze scatters no red does not darken
/// its neighbours' red); where all eight hold medium the denominator is 1 and is skipped.
#[derive(Debug, Clone, Copy, Default)]
struct CornerRadiance {
    radiance: [Rgb; 8],
    medium: [Rgb; 8],
    /// Every cell holds medium: the weights' sum is 1 and needs no division.
    all_medium: bool,
}

impl RayRadiance<'_> {
    /// Ls at p (W / (m^2 sr)), per channel (a grey store's one channel in all three).
    #[inline]
    pub fn at(&mut self, p: DVec3) -> Rgb {
        let frame = self.frames.at(p);
        let lower = self.store.grid.index(frame.lo);
        if lower != self.kept {
            self.corners = self.corner_radiance(&frame);
            self.kept = lower;
        }
        let total = frame.interpolate(&self.corners.radiance);
        if self.corners.all_medium {
            return total;
        }
        let weight = frame.interpolate(&self.corners.medium);
        Rgb(std::array::from_fn(|c| {
            if weight.0[c] > 0.0 {
                total.0[c] / weight.0[c]
            } else {
                0.0
            }
        }))
    }

    /// The radiance toward the ray's direction of the eight cells around `frame`.
    fn corner_radiance(&self, frame: &CentreFrame) -> CornerRadiance {
        let store = self.store;
        let (nb, ch) = (store.bins.count(), store.channels);
        let mut corners = CornerRadiance {
            all_medium: true,
            ..CornerRadiance::default()
        };
        for (k, cell) in store.grid.frame_cells(frame).into_iter().enumerate() {
            let volumes = &store.sigma_s_volume[cell * ch..(cell + 1) * ch];
            let holds = |c: usize| f64::from(u8::from(volumes[c.min(ch - 1)] > 0.0));
            let mask = Rgb(std::array::from_fn(holds));
            if mask != Rgb::WHITE {
                corners.all_medium = false;
            }
            if mask == Rgb::BLACK {
                continue;
            }
            corners.medium[k] = mask;
            let radiance_of = |n: usize| {
                let at = (cell * nb + n) * ch;
                if ch == 1 {
                    Rgb::grey(f64::from(store.radiance[at]))
                } else {
                    Rgb(std::array::from_fn(|c| f64::from(store.radiance[at + c])))
                }
            };
            corners.radiance[k] = if nb == 1 {
                radiance_of(0)
            } else {
                self.directions
                    .iter()
                    .map(|&(n, wd)| wd * radiance_of(n))
                    .fold(Rgb::BLACK, |a, b| a + b)
            };
        }
        corners
    }
}

/// What a saved illumination was made with: everything pass 1's result depends on.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IlluminationHeader {
    pub meshhaze_version: String,
    /// Fingerprint of mesh, node values and transfer ([`crate::optics::medium::Medium::fingerprint`]).
    pub medium: String,
    pub sigma: f64,
    /// A number, or [r, g, b] where absorption differs by channel.
    pub kappa: crate::colour::GreyOrColour,
    pub phase: String,
    pub lights: Vec<crate::light::Light>,
    pub grid: OpticalGrid,
    pub bins: DirectionBins,
    pub rays: u64,
    /// Pass 1's estimator (`--estimator`; files from before it was chosen lack it).
    #[serde(default)]
    pub estimator: String,
    pub seed: u64,
    /// Fingerprint of the surfaces ([`crate::surface::SurfaceMeshes::fingerprint`]), empty
    /// for a scene without them (and in files from before surfaces were saved).
    #[serde(default)]
    pub surfaces: String,
    /// Cells of the surfaces' irradiance store.
    #[serde(default)]
    pub surface_cells: u64,
    /// Channels of the store: 1 (a grey scene) or 3.
    pub channels: usize,
    /// The medium's scattering colour as the scene chose it (colour map, bands; "white").
    pub colour: String,
    /// The scene's pass-1 entries (TOML), for runs that read this file to take them; empty
    /// in files from before they were kept.
    #[serde(default)]
    pub settings: String,
}

impl IlluminationHeader {
    /// The entries a run that reads this file must share with it, in which `other` (this
    /// run's) differs, as "name: this (file) vs other (this run)".
    pub fn differences(&self, other: &IlluminationHeader) -> Vec<String> {
        self.differences_as(other, ["file", "this run"])
    }

    /// [`IlluminationHeader::differences`], the two headers called by `names`.
    pub fn differences_as(&self, other: &IlluminationHeader, names: [&str; 2]) -> Vec<String> {
        let [this, that] = names;
        let mut out = Vec::new();
        let mut check = |name: &str, a: String, b: String| {
            if a != b {
                out.push(format!("{name}: {a} ({this}) vs {b} ({that})"));
            }
        };
        check(
            "mesh, values and transfer",
            self.medium.clone(),
            other.medium.clone(),
        );
        check("sigma", self.sigma.to_string(), other.sigma.to_string());
        check("kappa", self.kappa.to_string(), other.kappa.to_string());
        check("phase", self.phase.clone(), other.phase.clone());
        check(
            "lights",
            // As files keep them (a goniometric lamp by its file and table checksum).
            serde_json::to_string(&self.lights).unwrap_or_default(),
            serde_json::to_string(&other.lights).unwrap_or_default(),
        );
        check(
            "optical grid",
            format!("{:?}", self.grid.dims),
            format!("{:?}", other.grid.dims),
        );
        check(
            "grid bounds",
            format!("{:?} {:?}", self.grid.min, self.grid.max),
            format!("{:?} {:?}", other.grid.min, other.grid.max),
        );
        check(
            "direction bins",
            format!("{:?}", self.bins),
            format!("{:?}", other.bins),
        );
        let surfaces = |h: &IlluminationHeader| {
            if h.surfaces.is_empty() && h.surface_cells == 0 {
                "none".to_string()
            } else {
                format!("{} ({} store cells)", h.surfaces, h.surface_cells)
            }
        };
        check("surfaces", surfaces(self), surfaces(other));
        check("colour", self.colour.clone(), other.colour.clone());
        check(
            "channels",
            self.channels.to_string(),
            other.channels.to_string(),
        );
        out
    }
}

pub(super) const MAGIC: &[u8; 16] = b"MESHHAZE-ILLUM\0\0";
/// 2: P holds only light that has scattered or bounced before (pass 2 computes the direct
/// single scattering from suns and lamps), and the node shadows follow S_j.
/// 3: the surfaces' store follows the node shadows.
/// 4: colour: the header names the channels (1 or 3) and the scattering colour, P and S_j
/// hold that many values per entry, the surfaces' store three (R, G, B). Older files are
/// refused, saying so: pass 1 must run again.
/// 5: each light's node depths are followed by its refined cells (a u64 count of words, then
/// the words, one bit per cell of the medium).
/// 6: the cells of the medium are the mesh's own where fewer than
/// [`MIN_EMPTY_SHARE`](crate::optics::medium::MIN_EMPTY_SHARE) of them are empty (before, those
/// of the sub-mesh of non-empty tets wherever one was empty), so version 5's refined cells
/// may name other cells.
const VERSION: u32 = 6;

/// Why a file of another format version is refused.
fn version_mismatch(version: u32) -> String {
    let why = if version < VERSION {
        "made by an older meshhaze: run pass 1 again"
    } else {
        "made by a newer meshhaze"
    };
    format!("illumination format version {version}, {why}; this meshhaze reads version {VERSION}")
}

impl Illumination {
    /// Writes the pass-1 result: magic, version, a JSON header, P and S_j as little-endian
    /// f64 (`channels` values per entry), the node shadows (u32 count of lights, then per
    /// light a u64 count and the optical depths as f32, a u64 count and the words of its
    /// refined cells), the surfaces' store (u64 count of
    /// entries, 0 without surfaces, then the power per cell and side as three f64, R, G, B),
    /// and an FNV-1a checksum of all that precedes it; atomically.
    pub fn save(
        &self,
        path: &std::path::Path,
        header: &IlluminationHeader,
        shadows: Option<&NodeShadows>,
        surface_power: &[Rgb],
    ) -> crate::Result<()> {
        debug_assert_eq!(header.channels, self.channels, "a header for this store");
        let bytes = file_bytes(
            header,
            &self.power,
            &self.sigma_s_volume,
            &shadow_section(shadows),
            surface_power,
        );
        crate::io::write_atomically(path, |out| out.write_all(&bytes))
    }

    /// Reads only the header of a saved illumination (the file's start: magic, version, the
    /// header's length and the header).
    pub fn read_header(path: &std::path::Path) -> crate::Result<IlluminationHeader> {
        use crate::error::{Error, Place};
        use std::io::Read;
        let bad = |at: usize, message: String| Error::parse(path, Place::Byte(at), message);
        let mut file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        let size = file.metadata().map_err(|e| Error::io(path, e))?.len();
        let mut start = [0u8; 24];
        if size < 32 || file.read_exact(&mut start).is_err() || &start[..16] != MAGIC {
            return Err(bad(0, "not a meshhaze illumination file".into()));
        }
        let version = u32::from_le_bytes(start[16..20].try_into().unwrap());
        if version != VERSION {
            return Err(bad(16, version_mismatch(version)));
        }
        let header_len = u64::from(u32::from_le_bytes(start[20..24].try_into().unwrap()));
        if 24 + header_len > size - 8 {
            return Err(bad(20, "header length beyond the file".into()));
        }
        let mut json = vec![0u8; header_len as usize];
        file.read_exact(&mut json).map_err(|e| Error::io(path, e))?;
        serde_json::from_slice(&json).map_err(|e| bad(24, format!("header: {e}")))
    }

    /// Reads a saved illumination, checks it, and converts it to radiance with `phase`.
    /// Refuses a file whose header differs from `expected`, saying what differs.
    pub fn load(
        path: &std::path::Path,
        expected: &IlluminationHeader,
        phase: &crate::optics::phase::Phase,
    ) -> crate::Result<SavedIllumination> {
        use crate::error::{Error, Place};
        let bytes = crate::io::read_file(path)?;
        let bad = |at: usize, message: String| Error::parse(path, Place::Byte(at), message);
        let (body, header_end) = checked_body(path, &bytes, MAGIC, "a meshhaze illumination file")?;
        let header: IlluminationHeader = serde_json::from_slice(&bytes[24..header_end])
            .map_err(|e| bad(24, format!("header: {e}")))?;
        let differences = header.differences(expected);
        if !differences.is_empty() {
            return Err(Error::Usage(format!(
                "{} was made for another mesh or medium: {}",
                path.display(),
                differences.join("; ")
            )));
        }
        let (cells, bins, channels) = (header.grid.count(), header.bins.count(), header.channels);
        let store_bytes = 8 * channels * (cells * bins + cells);
        let values = body
            .get(header_end..header_end + store_bytes)
            .ok_or_else(|| {
                bad(
                    header_end,
                    format!(
                        "expected {} values for {cells} cells x {bins} bins x {channels} channels, found {} bytes",
                        channels * (cells * bins + cells),
                        body.len() - header_end
                    ),
                )
            })?;
        let mut numbers = values
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()));
        let power: Vec<f64> = numbers.by_ref().take(cells * bins * channels).collect();
        let sigma_s_volume: Vec<f64> = numbers.collect();
        if let Some(i) = power
            .iter()
            .chain(&sigma_s_volume)
            .position(|v| !v.is_finite() || *v < 0.0)
        {
            return Err(bad(
                header_end + 8 * i,
                format!("value {i} is negative or not finite"),
            ));
        }
        let shadows_at = header_end + store_bytes;
        // The run's lights (the header matched them), which hold what files do not: a
        // goniometric lamp's table.
        let (shadows, shadows_len) = read_shadows(&body[shadows_at..], &expected.lights)
            .map_err(|(at, m)| bad(shadows_at + at, m))?;
        let surfaces_at = shadows_at + shadows_len;
        let surface_power =
            read_surface_power(&body[surfaces_at..], header.surface_cells.saturating_mul(2))
                .map_err(|(at, m)| bad(surfaces_at + at, m))?;
        let matrix = header.bins.phase_matrix(phase, 3);
        Ok(SavedIllumination {
            illumination: Illumination::new(
                header.grid,
                header.bins,
                channels,
                power,
                sigma_s_volume,
                &matrix,
            ),
            shadows,
            surface_power,
        })
    }
}

/// A file in the layout of illumination files (magic, format version, a u32 length and a
/// JSON header, ..., an FNV-1a checksum of all before it), checked: the magic `magic`
/// (else "not `what`"), this format version and the checksum. The body (all but the
/// checksum) and where the header ends.
pub(super) fn checked_body<'b>(
    path: &std::path::Path,
    bytes: &'b [u8],
    magic: &[u8; 16],
    what: &str,
) -> crate::Result<(&'b [u8], usize)> {
    use crate::error::{Error, Place};
    let bad = |at: usize, message: String| Error::parse(path, Place::Byte(at), message);
    if bytes.len() < 32 || &bytes[..16] != magic {
        return Err(bad(0, format!("not {what}")));
    }
    let version = u32::from_le_bytes(bytes[16..20].try_into().unwrap());
    if version != VERSION {
        return Err(bad(16, version_mismatch(version)));
    }
    let (body, tail) = bytes.split_at(bytes.len() - 8);
    if crate::hash::Fnv1a::default().bytes(body).finish()
        != u64::from_le_bytes(tail.try_into().unwrap())
    {
        return Err(bad(
            body.len(),
            "checksum mismatch: the file is damaged or truncated".into(),
        ));
    }
    let header_len = u32::from_le_bytes(bytes[20..24].try_into().unwrap()) as usize;
    let header_end = 24usize
        .checked_add(header_len)
        .filter(|&e| e <= body.len())
        .ok_or_else(|| bad(20, "header length beyond the file".into()))?;
    Ok((body, header_end))
}

/// An illumination file's bytes (see [`Illumination::save`]), the node shadows as
/// [`shadow_section`] wrote them.
pub(super) fn file_bytes(
    header: &IlluminationHeader,
    power: &[f64],
    sigma_s_volume: &[f64],
    shadows: &[u8],
    surface_power: &[Rgb],
) -> Vec<u8> {
    let json = serde_json::to_vec(header).expect("headers serialise");
    framed(MAGIC, &json, |bytes| {
        for v in power.iter().chain(sigma_s_volume) {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        bytes.extend_from_slice(shadows);
        bytes.extend_from_slice(&(surface_power.len() as u64).to_le_bytes());
        for v in surface_power.iter().flat_map(|c| c.0) {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    })
}

/// A file in the layout [`checked_body`] reads: `magic`, this format version, the header
/// `json` and its length, what `payload` writes, and the checksum of all that.
pub(super) fn framed(magic: &[u8; 16], json: &[u8], payload: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    let mut bytes = Vec::new();
    bytes.extend_from_slice(magic);
    bytes.extend_from_slice(&VERSION.to_le_bytes());
    bytes.extend_from_slice(&(json.len() as u32).to_le_bytes());
    bytes.extend_from_slice(json);
    payload(&mut bytes);
    let checksum = crate::hash::Fnv1a::default().bytes(&bytes).finish();
    bytes.extend_from_slice(&checksum.to_le_bytes());
    bytes
}

/// The node shadows as files keep them: a u32 count of lights, then per light a u64 count
/// and the optical depths as f32, a u64 count and the words of its refined cells.
pub(super) fn shadow_section(shadows: Option<&NodeShadows>) -> Vec<u8> {
    let depths: Vec<(&[f32], &[u64])> = shadows
        .iter()
        .flat_map(|s| s.optical_depths().map(|(_, d)| d).zip(s.refined_words()))
        .collect();
    let mut bytes = Vec::new();
    bytes.extend_from_slice(&(depths.len() as u32).to_le_bytes());
    for (d, refined) in depths {
        bytes.extend_from_slice(&(d.len() as u64).to_le_bytes());
        for v in d {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        bytes.extend_from_slice(&(refined.len() as u64).to_le_bytes());
        for w in refined {
            bytes.extend_from_slice(&w.to_le_bytes());
        }
    }
    bytes
}

/// The node shadows after S_j, and the bytes they take: (offset in `bytes`, message) on
/// error. None when the file holds none (the scene had no sun or lamp, or sigma was 0).
pub(super) fn read_shadows(
    bytes: &[u8],
    lights: &[crate::light::Light],
) -> std::result::Result<(Option<NodeShadows>, usize), (usize, String)> {
    let count = bytes
        .get(..4)
        .map(|b| u32::from_le_bytes(b.try_into().unwrap()) as usize)
        .ok_or((0, "the node shadows' count is missing".to_string()))?;
    let shadowing: Vec<crate::light::Light> = lights
        .iter()
        .filter(|l| !matches!(l, crate::light::Light::Sky { .. }))
        .cloned()
        .collect();
    if count != 0 && count != shadowing.len() {
        return Err((
            0,
            format!(
                "node shadows for {count} lights, the header has {} suns and lamps",
                shadowing.len()
            ),
        ));
    }
    let mut at = 4;
    let mut depths = Vec::new();
    let mut refined = Vec::new();
    for light in shadowing.iter().take(count) {
        let (values, end) = counted(bytes, at, 4, "node depths")?;
        let values: Vec<f32> = values
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        if let Some(i) = values.iter().position(|v| v.is_nan() || *v < 0.0) {
            return Err((at + 8 + 4 * i, format!("node depth {i} is negative or NaN")));
        }
        depths.push((light.clone(), values));
        let (words, end) = counted(bytes, end, 8, "words of refined cells")?;
        refined.push(
            words
                .chunks_exact(8)
                .map(|c| u64::from_le_bytes(c.try_into().unwrap()))
                .collect(),
        );
        at = end;
    }
    Ok((
        (count > 0).then(|| NodeShadows::from_depths(depths).with_refined(refined)),
        at,
    ))
}

/// The bytes of the values, `width` bytes each, that follow a u64 count at `at`, and the
/// offset after them; `what` names them in errors ((offset in `bytes`, message)).
fn counted<'b>(
    bytes: &'b [u8],
    at: usize,
    width: usize,
    what: &str,
) -> std::result::Result<(&'b [u8], usize), (usize, String)> {
    let n = bytes
        .get(at..at + 8)
        .map(|b| u64::from_le_bytes(b.try_into().unwrap()))
        .and_then(|n| usize::try_from(n).ok())
        .ok_or((at, format!("the count of {what} is missing")))?;
    let end = n
        .checked_mul(width)
        .and_then(|b| b.checked_add(at + 8))
        .filter(|&e| e <= bytes.len())
        .ok_or((at, format!("{n} {what} run past the end of the file")))?;
    Ok((&bytes[at + 8..end], end))
}

/// The surfaces' store, the last thing before the checksum: `expected` entries of three
/// values (2 per store cell of the header; 0 for a scene without surfaces). (offset in
/// `bytes`, message) on error.
fn read_surface_power(
    bytes: &[u8],
    expected: u64,
) -> std::result::Result<Option<Vec<Rgb>>, (usize, String)> {
    let count = bytes
        .get(..8)
        .map(|b| u64::from_le_bytes(b.try_into().unwrap()))
        .ok_or((0, "the surfaces' store count is missing".to_string()))?;
    if count != expected {
        return Err((
            0,
            format!(
                "{count} entries in the surfaces' store, the header's {} store cells need {expected}",
                expected / 2
            ),
        ));
    }
    let values = &bytes[8..];
    if values.len() as u64 != count.saturating_mul(24) {
        return Err((
            8,
            format!(
                "the surfaces' store takes {} bytes, {count} entries of R, G, B need {}",
                values.len(),
                count.saturating_mul(24)
            ),
        ));
    }
    let power: Vec<f64> = values
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    if let Some(i) = power.iter().position(|v| !v.is_finite() || *v < 0.0) {
        return Err((
            8 + 8 * i,
            format!("surface value {i} is negative or not finite"),
        ));
    }
    let power = power
        .chunks_exact(3)
        .map(|c| Rgb([c[0], c[1], c[2]]))
        .collect();
    Ok((count > 0).then_some(power))
}

#[cfg(test)]
mod tests {
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    use super::*;
    use crate::geometry::Bounds;

    /// Along rays through a 5 x 4 x 3 store with empty cells, with 4 x 6 bins and with one,
    /// the radiance with the cells around the last point kept and interpolated by nested
    /// blends equals, to rounding (1e-13 relative), the per-point gathering it replaced
    /// (every cell's product weight and every direction weight found at each point, as
    /// before 2026-12-16), and the kept cells serve most points.
    #[test]
    fn a_ray_keeping_its_corner_cells_gathers_what_each_point_gathers_afresh() {
        let mut rng = StdRng::seed_from_u64(5);
        let bounds = Bounds {
            min: DVec3::new(-1.0, 0.0, 2.0),
            max: DVec3::new(1.5, 2.0, 3.5),
        };
        let grid = OpticalGrid::new(bounds, [5, 4, 3]);
        for bins in [
            DirectionBins {
                n_theta: 4,
                n_phi: 6,
            },
            DirectionBins::ONE,
        ] {
            let (cells, nb) = (grid.count(), bins.count());
            let power: Vec<f64> = (0..cells * nb).map(|_| rng.random::<f64>()).collect();
            let sigma_s_volume: Vec<f64> = (0..cells)
                .map(|j| {
                    if j % 7 == 3 {
                        0.0
                    } else {
                        0.5 + rng.random::<f64>()
                    }
                })
                .collect();
            let identity: Vec<f64> = (0..nb * nb)
                .map(|i| f64::from(u8::from(i / nb == i % nb)))
                .collect();
            let store = Illumination::new(grid, bins, 1, power, sigma_s_volume, &identity);
            let mut reused = 0;
            for _ in 0..50 {
                let origin = DVec3::new(-2.0, rng.random::<f64>() * 2.0, 2.0 + rng.random::<f64>());
                let w = DVec3::new(1.0, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5)
                    .normalize();
                let mut along = store.along(w);
                for step in 0..400 {
                    let p = origin + w * (step as f64 * 0.01);
                    let kept = along.kept;
                    let value = along.at(p);
                    assert!(value.is_grey(), "a grey store gives grey radiance");
                    let value = value.0[0];
                    reused += usize::from(kept == store.grid.index(store.grid.centre_frame(p).lo));
                    let expected = per_point(&store, p, w);
                    assert!(
                        (value - expected).abs() <= 1e-13 * expected.abs(),
                        "{p}: {value} against {expected}"
                    );
                }
            }
            assert!(
                reused > 10_000,
                "the corner cells were kept only {reused} times"
            );
        }
    }

    /// A file keeps the surfaces' store bit for bit; a file of an older version is refused
    /// saying so; a store count the header does not need, a store cut short and a negative
    /// value are refused at their byte offsets, even with a valid checksum.
    #[test]
    fn a_saved_illumination_keeps_the_surfaces_store_and_refuses_older_versions() {
        use crate::optics::phase::{Lobe, Phase};
        let dir = tempfile::tempdir().unwrap();
        let grid = OpticalGrid::new(
            Bounds {
                min: DVec3::ZERO,
                max: DVec3::ONE,
            },
            [2, 2, 2],
        );
        let bins = DirectionBins::ONE;
        let phase = Phase::lobe(Lobe::Isotropic);
        let matrix = bins.phase_matrix(&phase, 3);
        let illumination = Illumination::new(grid, bins, 1, vec![1.5; 8], vec![0.25; 8], &matrix);
        let header = |surfaces: &str, surface_cells: u64| IlluminationHeader {
            meshhaze_version: "test".into(),
            medium: "0123456789abcdef".into(),
            sigma: 1.0,
            kappa: crate::colour::GreyOrColour::Grey(0.5),
            phase: "isotropic".into(),
            lights: Vec::new(),
            grid,
            bins,
            rays: 100,
            estimator: "track-length".into(),
            seed: 1,
            surfaces: surfaces.into(),
            surface_cells,
            channels: 1,
            colour: "white".into(),
            settings: String::new(),
        };
        let store = vec![
            Rgb([0.0, 1.0 / 3.0, 2.5e-300]),
            Rgb([7.0, 0.125, 1e12]),
            Rgb([1.0, 2.0, 3.0]),
            Rgb::grey(0.5),
            Rgb::BLACK,
            Rgb([1e-7, 0.0, 4.0]),
        ];
        let path = dir.path().join("floor.illum");
        let with_floor = header("feedfacecafebeef", 3);
        illumination.save(&path, &with_floor, None, &store).unwrap();
        let back = Illumination::load(&path, &with_floor, &phase).unwrap();
        let bits = |v: &[Rgb]| v.iter().map(|x| x.0.map(f64::to_bits)).collect::<Vec<_>>();
        assert_eq!(bits(back.surface_power.as_deref().unwrap()), bits(&store));
        let refused = Illumination::load(&path, &header("", 0), &phase)
            .err()
            .unwrap();
        assert!(
            refused
                .to_string()
                .contains("surfaces: feedfacecafebeef (3 store cells) (file) vs none"),
            "{refused}"
        );

        let reseal = |mut body: Vec<u8>| {
            let checksum = crate::hash::Fnv1a::default().bytes(&body).finish();
            body.extend_from_slice(&checksum.to_le_bytes());
            body
        };
        let refused_at = |body: Vec<u8>, at: usize, says: &str| {
            std::fs::write(&path, reseal(body)).unwrap();
            let message = Illumination::load(&path, &with_floor, &phase)
                .err()
                .unwrap()
                .to_string();
            assert!(
                message.contains(&format!("byte {at}")) && message.contains(says),
                "{message}"
            );
        };
        let bytes = std::fs::read(&path).unwrap();
        let store_at = bytes.len() - 8 - 24 * store.len();
        refused_at(
            bytes[..bytes.len() - 16].to_vec(),
            store_at,
            "the surfaces' store takes 136 bytes, 6 entries of R, G, B need 144",
        );
        let mut negative = bytes[..bytes.len() - 8].to_vec();
        negative[store_at + 8 * 4..store_at + 8 * 5].copy_from_slice(&(-1.0f64).to_le_bytes());
        refused_at(negative, store_at + 8 * 4, "surface value 4 is negative");

        // A version-3 file (before colour) is refused, saying what to do.
        let mut older = bytes[..bytes.len() - 8].to_vec();
        older[16..20].copy_from_slice(&3u32.to_le_bytes());
        refused_at(
            older,
            16,
            "version 3, made by an older meshhaze: run pass 1 again",
        );

        let without = header("", 0);
        illumination.save(&path, &without, None, &[]).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let back = Illumination::load(&path, &without, &phase).unwrap();
        assert_eq!(
            (back.illumination.power, back.surface_power),
            (vec![1.5; 8], None)
        );

        // A store count that the header's cells do not need, with a valid checksum.
        let mut wrong = bytes[..bytes.len() - 16].to_vec();
        let count_at = wrong.len();
        wrong.extend_from_slice(&2u64.to_le_bytes());
        wrong.extend_from_slice(&[0; 16]);
        std::fs::write(&path, reseal(wrong)).unwrap();
        let refused = Illumination::load(&path, &without, &phase)
            .err()
            .unwrap()
            .to_string();
        assert!(
            refused.contains(&format!("byte {count_at}"))
                && refused.contains("2 entries in the surfaces' store"),
            "{refused}"
        );
    }

    /// Between a cell whose haze scatters only red and one that scatters only blue, each
    /// channel interpolates over the cells that hold medium in it: red is the red cell's
    /// radiance between the two centres, not faded toward 0 by the blue one (and blue the
    /// blue cell's).
    #[test]
    fn each_channel_interpolates_over_its_own_medium() {
        let grid = OpticalGrid::new(
            Bounds {
                min: DVec3::ZERO,
                max: DVec3::new(2.0, 1.0, 1.0),
            },
            [2, 1, 1],
        );
        let power = vec![2.0, 0.0, 0.0, 0.0, 0.0, 4.0];
        let sigma_s_volume = vec![1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        let store = Illumination::new(grid, DirectionBins::ONE, 3, power, sigma_s_volume, &[1.0]);
        let mut along = store.along(DVec3::X);
        for x in [0.6, 0.8, 1.0, 1.3, 1.4] {
            let ls = along.at(DVec3::new(x, 0.5, 0.5));
            assert_eq!(ls, Rgb([2.0, 0.0, 4.0]), "at x = {x}");
        }
    }

    /// A cell inside the medium with a tenth of its neighbours' medium keeps its own ratio;
    /// once a neighbour holds none (the cell lies at the boundary) it is a sliver and takes
    /// the ratio of its own and its face neighbours' deposits together.
    #[test]
    fn slivers_at_the_boundary_pool_their_deposits_with_their_neighbours() {
        let grid = OpticalGrid::new(
            Bounds {
                min: DVec3::ZERO,
                max: DVec3::splat(3.0),
            },
            [3, 3, 3],
        );
        let centre = grid.index([1, 1, 1]);
        let mut sigma_s_volume = vec![1.0; 27];
        sigma_s_volume[centre] = 0.05;
        let mut power = vec![2.0; 27];
        power[centre] = 0.5;
        let centre_radiance = |power: &[f64], volume: &[f64]| {
            let store = Illumination::new(
                grid,
                DirectionBins::ONE,
                1,
                power.to_vec(),
                volume.to_vec(),
                &[1.0],
            );
            f64::from(store.radiance[centre])
        };
        // Inside: every neighbour holds medium, and the grid's edge is a cell away.
        let big = OpticalGrid::new(
            Bounds {
                min: DVec3::ZERO,
                max: DVec3::splat(5.0),
            },
            [5, 5, 5],
        );
        let mut volume = vec![1.0; 125];
        let mut deposits = vec![2.0; 125];
        let inner = big.index([2, 2, 2]);
        volume[inner] = 0.05;
        deposits[inner] = 0.5;
        let store = Illumination::new(big, DirectionBins::ONE, 1, deposits, volume, &[1.0]);
        assert_eq!(
            f64::from(store.radiance[inner]),
            (0.5f64 / 0.05) as f32 as f64
        );
        // Beside a cell without medium: pooled with its six face neighbours.
        let empty = grid.index([1, 1, 2]);
        sigma_s_volume[empty] = 0.0;
        power[empty] = 0.0;
        let pooled = (0.5 + 5.0 * 2.0) / (0.05 + 5.0 * 1.0);
        let got = centre_radiance(&power, &sigma_s_volume);
        assert!((got - pooled).abs() < 1e-6 * pooled, "{got} vs {pooled}");
        // Not a sliver beside neighbours less than ten times fuller: its own ratio.
        sigma_s_volume[centre] = 0.2;
        let got = centre_radiance(&power, &sigma_s_volume);
        assert!((got - 2.5).abs() < 1e-6, "{got}");
    }

    /// The conversion, row by row of Phi with empty bins skipped, gives the radiance (f32) of
    /// the sum over m for each n that it replaced, bit for bit, on a Henyey-Greenstein matrix of 6 x 12 bins,
    /// deposits with zero (and -0.0) bins, empty cells and cells without medium.
    #[test]
    fn the_radiance_conversion_has_the_bits_of_the_sum_over_incoming_bins() {
        use crate::optics::phase::{Lobe, Phase};
        let mut rng = StdRng::seed_from_u64(12);
        let grid = OpticalGrid::new(
            Bounds {
                min: DVec3::ZERO,
                max: DVec3::ONE,
            },
            [4, 3, 5],
        );
        let bins = DirectionBins {
            n_theta: 6,
            n_phi: 12,
        };
        let (cells, nb) = (grid.count(), bins.count());
        let matrix = bins.phase_matrix(&Phase::lobe(Lobe::HenyeyGreenstein(0.7)), 3);
        let power: Vec<f64> = (0..cells * nb)
            .map(|i| match (i / nb % 5, rng.random_range(0..4)) {
                (0, _) => 0.0,
                (_, 0) => 0.0,
                (_, 1) => -0.0,
                _ => rng.random::<f64>() * 10f64.powi(rng.random_range(-6..3)),
            })
            .collect();
        let sigma_s_volume: Vec<f64> = (0..cells)
            .map(|j| {
                if j % 7 == 2 {
                    0.0
                } else {
                    0.1 + rng.random::<f64>()
                }
            })
            .collect();
        let store = Illumination::new(
            grid,
            bins,
            1,
            power.clone(),
            sigma_s_volume.clone(),
            &matrix,
        );
        // Three channels, channel c holding the same deposits scaled by c + 1 (and a channel
        // of empty volume where c = 2 and j is odd): each channel converts as a store of its
        // own, bit for bit.
        let scaled = |c: usize| -> (Vec<f64>, Vec<f64>) {
            let volume = |j: usize| {
                if c == 2 && j % 2 == 1 {
                    0.0
                } else {
                    sigma_s_volume[j] * (c + 1) as f64
                }
            };
            (
                power.iter().map(|p| p * (c + 1) as f64).collect(),
                (0..cells).map(volume).collect(),
            )
        };
        let mut interleaved = (vec![0.0; 3 * power.len()], vec![0.0; 3 * cells]);
        for c in 0..3 {
            let (p, s) = scaled(c);
            for (i, v) in p.iter().enumerate() {
                interleaved.0[3 * i + c] = *v;
            }
            for (j, v) in s.iter().enumerate() {
                interleaved.1[3 * j + c] = *v;
            }
        }
        let rgb = Illumination::new(grid, bins, 3, interleaved.0, interleaved.1, &matrix);
        for c in 0..3 {
            let (p, s) = scaled(c);
            let alone = Illumination::new(grid, bins, 1, p, s, &matrix);
            for (i, v) in alone.radiance.iter().enumerate() {
                assert_eq!(
                    rgb.radiance[3 * i + c].to_bits(),
                    v.to_bits(),
                    "channel {c}, entry {i}"
                );
            }
        }
        let mut converted = 0;
        for j in 0..cells {
            let p = &power[j * nb..(j + 1) * nb];
            let empty = sigma_s_volume[j] <= 0.0 || p.iter().all(|&x| x == 0.0);
            for n in 0..nb {
                let expected = if empty {
                    0.0
                } else {
                    let sum: f64 = (0..nb).map(|m| matrix[m * nb + n] * p[m]).sum();
                    (sum / sigma_s_volume[j]) as f32
                };
                assert_eq!(
                    store.radiance[j * nb + n].to_bits(),
                    expected.to_bits(),
                    "{j} {n}"
                );
            }
            converted += usize::from(!empty);
        }
        assert!(converted > cells / 2, "only {converted} cells converted");
    }

    /// The gathering at one point as it was before the per-ray cache: trilinear weights
    /// over the cell centres, cells without medium or weight skipped, bilinear in direction.
    fn per_point(store: &Illumination, p: DVec3, w_out: DVec3) -> f64 {
        let nb = store.bins.count();
        let directions = store.bins.interpolation(w_out);
        let rel = (p - DVec3::from(store.grid.min)) / store.grid.cell_size() - DVec3::splat(0.5);
        let dims = store.grid.dims;
        let (mut lo, mut hi, mut f) = ([0usize; 3], [0usize; 3], [0.0; 3]);
        for a in 0..3 {
            let r = rel[a].clamp(0.0, (dims[a] - 1) as f64);
            lo[a] = r.floor() as usize;
            hi[a] = (lo[a] + 1).min(dims[a] - 1);
            f[a] = r - lo[a] as f64;
        }
        let (mut total, mut weight) = (0.0, 0.0);
        for k in 0..8 {
            let pick = |a: usize| {
                if k >> a & 1 == 1 {
                    (hi[a], f[a])
                } else {
                    (lo[a], 1.0 - f[a])
                }
            };
            let ((i, wx), (j, wy), (l, wz)) = (pick(0), pick(1), pick(2));
            let (cell, w) = (i + dims[0] * (j + dims[1] * l), wx * wy * wz);
            if w == 0.0 || store.sigma_s_volume[cell] <= 0.0 {
                continue;
            }
            let base = cell * nb;
            let l: f64 = if nb == 1 {
                f64::from(store.radiance[base])
            } else {
                directions
                    .iter()
                    .map(|&(n, wd)| wd * f64::from(store.radiance[base + n]))
                    .sum()
            };
            total += w * l;
            weight += w;
        }
        if weight > 0.0 { total / weight } else { 0.0 }
    }
}

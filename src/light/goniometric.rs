//! Goniometric lamps, the paper's "local goniometric light sources": a luminous intensity
//! tabulated by direction, as IES LM-63 photometric files give it (type C photometry). The
//! vertical angle gamma runs from the lamp's aim (0, the file's nadir) to the opposite
//! direction (180); the horizontal angle C runs about the aim from a reference direction set
//! by the lamp's roll. The file's symmetries are unfolded to a full table over C in
//! [0, 360]: one horizontal angle (rotationally symmetric), 0-90 (quadrant symmetric:
//! I(C) = I(180 - C) = I(180 + C) = I(360 - C)), 0-180 (bilateral: I(C) = I(360 - C)), or
//! 0-360. Between the table's angles the intensity is bilinear in (gamma, C); outside the
//! file's vertical angles it is 0.
//!
//! Emission is sampled over cells that subdivide the table's own cells to at most 1 degree
//! a side: a cell is chosen in proportion to M dOmega, M the largest of its corners'
//! intensities (a bilinear function on a cell lies below its corners' largest), then a
//! direction uniformly in solid angle within it, and the photon carries I(w) / M <= 1. A
//! cell is chosen with positive probability wherever the intensity is positive, so the
//! emitted power is int I dOmega exactly in expectation, and a constant table emits
//! photons of weight 1, as an isotropic lamp does.

use crate::error::{Error, Result};
use crate::hash::Fnv1a;

/// A tabulated intensity distribution (cd), unfolded to the whole sphere, with its sampler.
#[derive(Clone, PartialEq)]
pub struct Intensities {
    /// Vertical angles gamma (degrees, increasing, within [0, 180]).
    vertical: Vec<f64>,
    /// Horizontal angles C (degrees, increasing, from 0 to 360).
    horizontal: Vec<f64>,
    /// cd at (horizontal h, vertical v): [h * vertical.len() + v].
    candela: Vec<f64>,
    /// The sampler's cells: their gamma and C edges (degrees).
    cell_gamma: Vec<f64>,
    cell_c: Vec<f64>,
    /// Per cell (c-major: [ic * gammas + ig]): the largest corner intensity M (cd).
    cell_max: Vec<f64>,
    /// Cumulative M dOmega over the cells (cd sr); its last entry is the total.
    cumulative: Vec<f64>,
    /// FNV-1a of the unfolded table (what a saved illumination compares).
    pub checksum: u64,
}

impl std::fmt::Debug for Intensities {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Intensities({} x {} angles, {:016x})",
            self.vertical.len(),
            self.horizontal.len(),
            self.checksum
        )
    }
}

/// The most vertical or horizontal angles a photometric file may give.
pub const MAX_ANGLES: usize = 100_000;

/// The most cells a sampler may have (64 MB of them).
const MAX_SAMPLER_CELLS: usize = 4_000_000;

/// Splits [a, b] into equal parts of at most `step`.
fn subdivide(edges: &[f64], step: f64, out: &mut Vec<f64>) {
    for pair in edges.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let parts = ((b - a) / step).ceil().max(1.0) as usize;
        for k in 0..parts {
            out.push(a + (b - a) * k as f64 / parts as f64);
        }
    }
    out.push(*edges.last().expect("edges"));
}

impl Intensities {
    /// The table from a file's angles and values (cd, [h * vertical.len() + v]), checked and
    /// unfolded by its symmetry (see the module doc).
    pub fn new(vertical: Vec<f64>, horizontal: Vec<f64>, candela: Vec<f64>) -> Result<Intensities> {
        let bad = |why: String| Err(Error::Usage(why));
        let increasing = |a: &[f64]| a.windows(2).all(|w| w[0] < w[1]);
        if vertical.is_empty() || horizontal.is_empty() {
            return bad("no vertical or no horizontal angles".into());
        }
        if candela.len() != vertical.len() * horizontal.len() {
            return bad(format!(
                "{} intensities for {} x {} angles",
                candela.len(),
                horizontal.len(),
                vertical.len()
            ));
        }
        if !vertical
            .iter()
            .chain(&horizontal)
            .chain(&candela)
            .all(|v| v.is_finite())
        {
            return bad("an angle or intensity is not finite".into());
        }
        if !increasing(&vertical) || vertical[0] < 0.0 || vertical[vertical.len() - 1] > 180.0 {
            return bad(format!(
                "vertical angles {} to {}: increasing, within [0, 180]",
                vertical[0],
                vertical[vertical.len() - 1]
            ));
        }
        if candela.iter().any(|&c| c < 0.0) {
            return bad("a negative intensity".into());
        }
        let nv = vertical.len();
        let column = |h: usize| candela[h * nv..(h + 1) * nv].to_vec();
        let last = horizontal[horizontal.len() - 1];
        if !increasing(&horizontal) || horizontal[0] != 0.0 || last > 360.0 {
            return bad(format!(
                "horizontal angles {} to {last}: type C photometry starts at 0 and increases to 90, 180 or 360 at most",
                horizontal[0]
            ));
        }
        // Unfold to C in [0, 360].
        let (mut angles, mut columns): (Vec<f64>, Vec<Vec<f64>>) = (Vec::new(), Vec::new());
        let mut push = |c: f64, col: Vec<f64>| {
            if angles.last().is_none_or(|&l| c > l) {
                angles.push(c);
                columns.push(col);
            }
        };
        let given: Vec<(f64, Vec<f64>)> = (0..horizontal.len())
            .map(|h| (horizontal[h], column(h)))
            .collect();
        if horizontal.len() == 1 {
            push(0.0, given[0].1.clone());
            push(360.0, given[0].1.clone());
        } else if last == 90.0 {
            for (c, col) in &given {
                push(*c, col.clone());
            }
            for (c, col) in given.iter().rev() {
                push(180.0 - c, col.clone());
            }
            for (c, col) in &given {
                push(180.0 + c, col.clone());
            }
            for (c, col) in given.iter().rev() {
                push(360.0 - c, col.clone());
            }
        } else if last == 180.0 {
            for (c, col) in &given {
                push(*c, col.clone());
            }
            for (c, col) in given.iter().rev() {
                push(360.0 - c, col.clone());
            }
        } else if last > 180.0 {
            for (c, col) in &given {
                push(*c, col.clone());
            }
            // The table wraps round: C = 360 is C = 0.
            push(360.0, given[0].1.clone());
        } else {
            return bad(format!(
                "horizontal angles end at {last}: type C photometry ends at 90, 180 or 360"
            ));
        }
        // The sampler's cells (at most 1 degree inside the table's): bounded before any is
        // made, as a file of few bytes can name many angles.
        let cells = |edges: &[f64]| -> f64 {
            edges
                .windows(2)
                .map(|w| ((w[1] - w[0]) / 1.0).ceil().max(1.0))
                .sum::<f64>()
        };
        let gamma_cells = cells(&vertical) + 2.0;
        if gamma_cells * cells(&angles) > MAX_SAMPLER_CELLS as f64 {
            return bad(format!(
                "{} x {} angles make more than {MAX_SAMPLER_CELLS} cells of at most 1 degree",
                vertical.len(),
                angles.len()
            ));
        }
        let candela: Vec<f64> = columns.concat();
        let mut hash = Fnv1a::default();
        for v in vertical.iter().chain(&angles).chain(&candela) {
            hash.f64(*v);
        }
        let mut table = Intensities {
            vertical,
            horizontal: angles,
            candela,
            cell_gamma: Vec::new(),
            cell_c: Vec::new(),
            cell_max: Vec::new(),
            cumulative: Vec::new(),
            checksum: hash.finish(),
        };
        table.build_sampler();
        if !table.sampled_total().is_finite() {
            return bad("the intensities' integral over the sphere is not finite".into());
        }
        Ok(table)
    }

    /// Cells of at most 1 degree inside the table's own cells, their largest corners and
    /// the cumulative M dOmega (see the module doc).
    fn build_sampler(&mut self) {
        let mut gamma = Vec::new();
        // Below and above the file's vertical angles the intensity is 0: whole cells.
        let mut edges = Vec::new();
        if self.vertical[0] > 0.0 {
            edges.push(0.0);
        }
        edges.extend_from_slice(&self.vertical);
        if self.vertical[self.vertical.len() - 1] < 180.0 {
            edges.push(180.0);
        }
        subdivide(&edges, 1.0, &mut gamma);
        let mut c = Vec::new();
        subdivide(&self.horizontal, 1.0, &mut c);
        let (ng, nc) = (gamma.len() - 1, c.len() - 1);
        let mut cell_max = Vec::with_capacity(ng * nc);
        let mut cumulative = Vec::with_capacity(ng * nc);
        let mut total = 0.0;
        for ic in 0..nc {
            for ig in 0..ng {
                let (g0, g1) = (gamma[ig], gamma[ig + 1]);
                let corners = [(g0, c[ic]), (g1, c[ic]), (g0, c[ic + 1]), (g1, c[ic + 1])];
                // A cell whose gamma range lies outside the file's angles holds 0; its
                // corners on the file's first or last angle take the inside values.
                let mid = 0.5 * (g0 + g1);
                let inside =
                    mid >= self.vertical[0] && mid <= self.vertical[self.vertical.len() - 1];
                let m = if inside {
                    corners
                        .iter()
                        .map(|&(g, cc)| self.bilinear(g, cc))
                        .fold(0.0, f64::max)
                } else {
                    0.0
                };
                let omega = (g0.to_radians().cos() - g1.to_radians().cos())
                    * (c[ic + 1] - c[ic]).to_radians();
                total += m * omega;
                cell_max.push(m);
                cumulative.push(total);
            }
        }
        self.cell_gamma = gamma;
        self.cell_c = c;
        self.cell_max = cell_max;
        self.cumulative = cumulative;
    }

    /// The bilinear intensity at (gamma, C) in degrees within the table's angles (clamped
    /// onto them).
    fn bilinear(&self, gamma: f64, c: f64) -> f64 {
        let locate = |axis: &[f64], x: f64| -> (usize, f64) {
            if axis.len() == 1 {
                return (0, 0.0);
            }
            let x = x.clamp(axis[0], axis[axis.len() - 1]);
            let k = axis.partition_point(|&a| a <= x).clamp(1, axis.len() - 1);
            let (a, b) = (axis[k - 1], axis[k]);
            (k - 1, (x - a) / (b - a))
        };
        let nv = self.vertical.len();
        let (v, fv) = locate(&self.vertical, gamma);
        let (h, fh) = locate(&self.horizontal, c);
        let at = |h: usize, v: usize| self.candela[h * nv + v.min(nv - 1)];
        let v1 = (v + 1).min(nv - 1);
        let low = at(h, v) * (1.0 - fv) + at(h, v1) * fv;
        let high = at(h + 1, v) * (1.0 - fv) + at(h + 1, v1) * fv;
        low * (1.0 - fh) + high * fh
    }

    /// The intensity (cd) at vertical angle gamma and horizontal angle C (degrees): 0
    /// outside the file's vertical angles.
    pub fn candela(&self, gamma: f64, c: f64) -> f64 {
        let (first, last) = (self.vertical[0], self.vertical[self.vertical.len() - 1]);
        if gamma < first || gamma > last {
            return 0.0;
        }
        self.bilinear(gamma, c.rem_euclid(360.0))
    }

    /// int I dOmega as the sampler bounds it (cd sr), the normaliser of emission.
    pub fn sampled_total(&self) -> f64 {
        self.cumulative.last().copied().unwrap_or(0.0)
    }

    /// A direction as (cos gamma, C in radians) and the photon's weight I / M (see the
    /// module doc), from three uniform numbers; None for a table that emits nothing.
    pub fn sample(&self, u: f64, v: f64, w: f64) -> Option<(f64, f64, f64)> {
        let total = self.sampled_total();
        if total <= 0.0 {
            return None;
        }
        let target = u * total;
        let cell = self
            .cumulative
            .partition_point(|&c| c <= target)
            .min(self.cumulative.len() - 1);
        let ng = self.cell_gamma.len() - 1;
        let (ic, ig) = (cell / ng, cell % ng);
        let (c0, c1) = (
            self.cell_gamma[ig].to_radians().cos(),
            self.cell_gamma[ig + 1].to_radians().cos(),
        );
        let cos_gamma = c0 + v * (c1 - c0);
        let c = self.cell_c[ic] + w * (self.cell_c[ic + 1] - self.cell_c[ic]);
        let gamma = cos_gamma.clamp(-1.0, 1.0).acos().to_degrees();
        let weight = self.candela(gamma, c) / self.cell_max[cell];
        Some((cos_gamma, c.to_radians(), weight))
    }

    /// The sampler's cells as (gamma0, gamma1, C0, C1) in degrees, each with the
    /// probability that emission chooses it.
    pub fn cells(&self) -> impl Iterator<Item = ((f64, f64, f64, f64), f64)> + '_ {
        let ng = self.cell_gamma.len() - 1;
        let total = self.sampled_total();
        (0..self.cell_max.len()).map(move |cell| {
            let (ic, ig) = (cell / ng, cell % ng);
            let before = if cell == 0 {
                0.0
            } else {
                self.cumulative[cell - 1]
            };
            (
                (
                    self.cell_gamma[ig],
                    self.cell_gamma[ig + 1],
                    self.cell_c[ic],
                    self.cell_c[ic + 1],
                ),
                (self.cumulative[cell] - before) / total,
            )
        })
    }
}

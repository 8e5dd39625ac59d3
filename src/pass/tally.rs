//! How pass 1 scores the power scattered in each optical voxel, P[j][m] (DESIGN.md §3), and
//! the deposits of one chunk of photons.
//!
//! Both estimators have the same expectation, for a photon of weight w flying along w_in:
//!   E P[j][bin(w_in)] += w int over the flight within C_j of sigma_s(s) T(s) ds.
//! - **Collision**: at each scattering in C_j (a collision that survived the roulette, which
//!   keeps a collision with probability albedo), P += w.
//! - **Track length**: every part of a flight inside C_j scores w int sigma_s ds over the
//!   part travelled, up to the collision that ends the flight (or where it leaves the medium):
//!   E int_0^S f(s) ds = int f(s) P(S > s) ds = int f(s) T(s) ds for the free-flight
//!   distance S. A flight that is followed to its end anyway (a forced first collision) scores
//!   its expectation itself, w albedo T(a) (1 - exp(-tau_ab)) for each part [a, b] (albedo
//!   is the same everywhere: sigma_s / sigma_t = sigma / (sigma + kappa)).
//!
//! In thin haze a flight crosses many cells and collides in few, so the track length scores
//! every cell it crosses where the collision estimator scores one or none: far less variance
//! for the same walk.
//!
//! In colour, w and the scores are per channel, and sigma_s carries the medium's colour:
//! a part of a flight scores w sigma C int rho ds, C the part's density-weighted mean colour
//! (exact for a constant colour and for bands, split at their edges; a colour map is taken
//! at the part's middle value).
//!
//! Where absorption differs by channel, flights are sampled with the smallest channel's
//! extinction sigma_t and each channel c carries the rest, e_c = kappa_c - kappa_min, as the
//! weight exp(-e_c X) over the int rho ds = X flown; a part [a, b] of a flight then scores,
//! exactly, w sigma C exp(-e_c X_a) (1 - exp(-e_c (X_b - X_a))) / e_c, and a forced flight's
//! part w C sigma / sigma_t,c T_c(a) (1 - exp(-sigma_t,c (X_b - X_a))) with
//! sigma_t,c = sigma_t + e_c and T_c its transmittance.

use super::optical_grid::{CellWalk, OpticalGrid};
use crate::accel::{Ray, Segment};
use crate::colour::Rgb;
use crate::error::{Error, Result};
use crate::field::Transfer;
use crate::optics::depth::interception;

/// Which estimator pass 1 scores P with (`--estimator`; in scene files "track-length" or
/// "collision").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Estimator {
    Collision,
    #[default]
    TrackLength,
}

impl Estimator {
    /// The name `--estimator` takes.
    pub fn name(self) -> &'static str {
        match self {
            Estimator::Collision => "collision",
            Estimator::TrackLength => "track-length",
        }
    }
}

impl std::str::FromStr for Estimator {
    type Err = Error;
    fn from_str(text: &str) -> Result<Estimator> {
        match text {
            "collision" => Ok(Estimator::Collision),
            "track-length" => Ok(Estimator::TrackLength),
            _ => Err(Error::Usage(format!(
                "estimator '{text}': use track-length or collision"
            ))),
        }
    }
}

/// One chunk's deposits into P, as (cell * bins + bin, W) in the order they were made;
/// consecutive deposits into the same entry (a flight within one cell) are added up on the
/// spot.
#[derive(Debug, Default)]
pub struct Tally {
    entries: Vec<(u32, Rgb)>,
}

impl Tally {
    pub fn add(&mut self, entry: usize, w: Rgb) {
        let entry = entry as u32;
        match self.entries.last_mut() {
            Some((last, sum)) if *last == entry => *sum += w,
            _ => self.entries.push((entry, w)),
        }
    }

    /// The deposits summed per entry, by entry (the order within an entry kept, so the sums
    /// do not depend on anything but the chunk's photons).
    pub fn into_sums(mut self) -> Vec<(u32, Rgb)> {
        self.entries.sort_by_key(|&(entry, _)| entry);
        let mut sums: Vec<(u32, Rgb)> = Vec::new();
        for (entry, w) in self.entries {
            match sums.last_mut() {
                Some((last, sum)) if *last == entry => *sum += w,
                _ => sums.push((entry, w)),
            }
        }
        sums
    }
}

/// The track-length scores of one flight: its ray, the optical cells along it and its
/// direction bin; each score is `scale` (passed in) times an integral of rho (m).
pub struct FlightTrack<'a> {
    grid: &'a OpticalGrid,
    transfer: &'a Transfer,
    ray: Ray,
    speed: f64,
    /// The cells along the ray, from the first segment's start on.
    cells: Option<CellWalk>,
    /// The flight's direction bin: its entry of P in cell j is j * bins + bin.
    bin: usize,
    bins: usize,
    /// What each channel absorbs beyond the sampling extinction (0: grey absorption).
    extra: Rgb,
    /// int rho ds flown so far (for the channels' extra absorption).
    flown: f64,
}

impl<'a> FlightTrack<'a> {
    pub fn new(
        grid: &'a OpticalGrid,
        transfer: &'a Transfer,
        ray: Ray,
        bin: usize,
        bins: usize,
        extra: Rgb,
    ) -> FlightTrack<'a> {
        FlightTrack {
            grid,
            transfer,
            ray,
            speed: ray.speed(),
            cells: None,
            bin,
            bins,
            extra,
            flown: 0.0,
        }
    }

    /// Calls `part(entry, int rho ds, C)` for each part of segment `s` in one optical voxel
    /// (m: the exact integral of rho over the part, the value being linear along it; C its
    /// density-weighted mean scattering colour, [`Transfer::mean_colour`]). Segments come in
    /// the order of the walk.
    fn parts(&mut self, s: &Segment, mut part: impl FnMut(usize, f64, Rgb)) {
        let (grid, transfer, speed) = (self.grid, self.transfer, self.speed);
        let (bin, bins) = (self.bin, self.bins);
        let ray = self.ray;
        let cells = self
            .cells
            .get_or_insert_with(|| CellWalk::new(grid, &ray, s.t_in));
        cells.parts(grid, s.t_in, s.t_out, |cell, t0, t1| {
            let (v0, v1) = (s.value_at(t0), s.value_at(t1));
            let rho = transfer.mean_density(v0, v1);
            let rho_length = (t1 - t0) * speed * rho;
            if rho_length > 0.0 {
                part(cell * bins + bin, rho_length, transfer.mean_colour(v0, v1));
            }
        });
    }

    /// The track-length score of segment `s` (cut where the flight ended): w sigma C int rho ds
    /// for each part, `scale` = w sigma (sigma the scattering coefficient at rho = 1).
    pub fn score(&mut self, s: &Segment, scale: Rgb, tally: &mut Tally) {
        let extra = self.extra;
        if extra == Rgb::BLACK {
            self.parts(s, |entry, rho_length, colour| {
                tally.add(entry, (scale * rho_length) * colour)
            });
            return;
        }
        let mut flown = self.flown;
        self.parts(s, |entry, rho_length, colour| {
            let part = extra.map(|e| {
                if e > 0.0 {
                    (-e * flown).exp() * -(-e * rho_length).exp_m1() / e
                } else {
                    rho_length
                }
            });
            tally.add(entry, (scale * part) * colour);
            flown += rho_length;
        });
        self.flown = flown;
    }

    /// The expected score of a whole flight walked to its end: for each part [a, b],
    /// w albedo C T(a) (1 - exp(-tau_ab)), with tau = sigma_t int rho ds; `scale` = w albedo.
    pub fn expect(&mut self, segments: &[Segment], scale: Rgb, sigma_t: f64, tally: &mut Tally) {
        let extra = self.extra;
        if extra == Rgb::BLACK {
            let mut transmittance = 1.0;
            for s in segments {
                self.parts(s, |entry, rho_length, colour| {
                    let interacting = interception(sigma_t * rho_length);
                    tally.add(entry, ((scale * transmittance) * interacting) * colour);
                    transmittance *= 1.0 - interacting;
                });
            }
            return;
        }
        let sigma_t_rgb = Rgb::grey(sigma_t) + extra;
        let ratio = sigma_t_rgb.map(|st| if st > 0.0 { sigma_t / st } else { 0.0 });
        let mut transmittance = Rgb::WHITE;
        for s in segments {
            self.parts(s, |entry, rho_length, colour| {
                let interacting = sigma_t_rgb.map(|st| interception(st * rho_length));
                tally.add(
                    entry,
                    ((scale * ratio * transmittance) * interacting) * colour,
                );
                transmittance *= Rgb::WHITE - interacting;
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{Outside, Scale};
    use crate::geometry::Bounds;
    use glam::DVec3;
    use rand::{Rng, SeedableRng};

    fn grid() -> OpticalGrid {
        OpticalGrid::new(
            Bounds {
                min: DVec3::new(-1.0, -2.0, 0.0),
                max: DVec3::new(3.0, 3.0, 3.0),
            },
            [4, 5, 3],
        )
    }

    /// The parts of a ray's stretches cover them without gaps, each lies in the cell it is
    /// given; cut into stretches at random (with gaps, as over empty space) the ray has the
    /// same cells as in one stretch; a ray through edges and corners of cells has the parts
    /// its open intervals between planes make; and a flight that ends on a surface lying on
    /// a plane scores nothing past the plane, however rounding cuts its last stretches.
    #[test]
    fn the_cells_along_a_ray_are_found_stretch_by_stretch() {
        let grid = grid();
        let size = grid.cell_size();
        let min = DVec3::from(grid.min);
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let point = |rng: &mut rand::rngs::StdRng| {
            min + DVec3::new(rng.random(), rng.random(), rng.random()) * size * 4.0
        };
        let parts_of = |ray: &Ray, stretches: &[(f64, f64)]| {
            let mut walk = CellWalk::new(&grid, ray, stretches[0].0);
            let mut parts = Vec::new();
            for &(t_in, t_out) in stretches {
                walk.parts(&grid, t_in, t_out, |cell, t0, t1| {
                    parts.push((cell, t0, t1))
                });
            }
            parts
        };
        for case in 0..2000 {
            let (a, b) = match case {
                // Along a diagonal through the corners of cells.
                0 => (min, min + size * 3.0),
                // Along an edge line of cells (on two planes at once).
                1 => (
                    min + size * DVec3::new(1.0, 2.0, 0.0),
                    min + size * DVec3::new(1.0, 2.0, 3.0),
                ),
                // Inside one cell.
                2 => (min + size * 0.2, min + size * 0.7),
                // Ending a rounding's width past a plane.
                3 => (
                    min + size * DVec3::new(0.5, 0.5, 0.5),
                    min + size * DVec3::new(0.5, 0.5, 2.0 + 1e-13),
                ),
                _ => (
                    point(&mut rng).min(DVec3::from(grid.max)),
                    point(&mut rng).min(DVec3::from(grid.max)),
                ),
            };
            let ray = Ray::new(a, b - a);
            let parts = parts_of(&ray, &[(0.0, 1.0)]);
            assert_eq!(parts[0].1, 0.0, "case {case}");
            assert_eq!(parts.last().unwrap().2, 1.0, "case {case}");
            for pair in parts.windows(2) {
                assert_eq!(pair[0].2, pair[1].1, "case {case}: gap between parts");
                assert_ne!(pair[0].0, pair[1].0, "case {case}: a cut inside a cell");
            }
            for &(cell, t0, t1) in &parts {
                assert!(t1 > t0, "case {case}: {t0}..{t1}");
                assert_eq!(
                    grid.cell_of(ray.at(0.5 * (t0 + t1))),
                    Some(cell),
                    "case {case}"
                );
            }
            let expected = match case {
                0 | 1 => Some(3),
                2 => Some(1),
                3 => Some(2),
                _ => None,
            };
            if let Some(n) = expected {
                assert_eq!(parts.len(), n, "case {case}: {parts:?}");
            }
            // The same ray in stretches, every third one skipped (a gap).
            let mut cuts: Vec<f64> = (0..6).map(|_| rng.random::<f64>()).collect();
            cuts.extend([0.0, 1.0]);
            cuts.sort_by(f64::total_cmp);
            let stretches: Vec<(f64, f64)> = cuts
                .windows(2)
                .enumerate()
                .filter(|(k, w)| k % 3 != 1 && w[1] > w[0])
                .map(|(_, w)| (w[0], w[1]))
                .collect();
            for (cell, t0, t1) in parts_of(&ray, &stretches) {
                let mid = ray.at(0.5 * (t0 + t1));
                let whole = parts
                    .iter()
                    .find(|p| p.1 <= 0.5 * (t0 + t1) && 0.5 * (t0 + t1) <= p.2);
                assert_eq!(
                    whole.map(|p| p.0),
                    Some(cell),
                    "case {case}: stretches at {mid}"
                );
            }
        }
        // Down onto a surface on the plane z = 2 (in cells): the walk's last stretch ends on
        // the plane, then one of rounding's length lies past it.
        let ray = Ray::new(min + size * DVec3::new(0.5, 0.5, 2.5), -DVec3::Z * size.z);
        let upper = grid.cell_of(ray.at(0.25)).unwrap();
        for (end, past) in [(0.5, 2e-16), (0.5 - 1e-16, 3e-16), (0.5 + 1e-16, 1e-16)] {
            let parts = parts_of(&ray, &[(0.0, 0.25), (0.25, end), (end, end + past)]);
            assert!(parts.iter().all(|p| p.0 == upper), "{end}: {parts:?}");
        }
    }

    /// A flight's expected score is w albedo (1 - exp(-tau)) in all; its track-length
    /// score is w sigma int rho ds; both split by cell as rho lies.
    #[test]
    fn a_flight_scores_its_integral_of_rho_per_cell() {
        let grid = grid();
        let transfer = Transfer::new(0.0, 1.0, Scale::Linear, Outside::Clamp).unwrap();
        // From z = 0 to z = 3 up the middle of a column: v = z / 3 along it.
        let ray = Ray::new(DVec3::new(0.1, 0.2, 0.0), DVec3::Z);
        let segment = Segment {
            tet: 0,
            t_in: 0.0,
            t_out: 3.0,
            v_in: 0.0,
            v_out: 1.0,
            corners: None,
        };
        let mut track = FlightTrack::new(&grid, &transfer, ray, 2, 4, Rgb::BLACK);
        let mut deposits = Tally::default();
        track.score(&segment, Rgb::grey(2.0), &mut deposits);
        let sums = deposits.into_sums();
        let column = grid.cell_of(ray.at(0.5)).unwrap();
        let layer = grid.dims[0] * grid.dims[1];
        // int over z in [k, k + 1] of z / 3 dz = (2k + 1) / 6; times scale 2.
        let expected: Vec<(u32, f64)> = (0..3)
            .map(|k| {
                (
                    ((column + k * layer) * 4 + 2) as u32,
                    2.0 * (2 * k + 1) as f64 / 6.0,
                )
            })
            .collect();
        assert_eq!(sums.len(), 3);
        for (got, want) in sums.iter().zip(&expected) {
            assert_eq!(got.0, want.0);
            assert!(
                got.1.is_grey() && (got.1.0[0] - want.1).abs() < 1e-14,
                "{got:?} against {want:?}"
            );
        }
        let mut deposits = Tally::default();
        let sigma_t = 1.5;
        let mut track = FlightTrack::new(&grid, &transfer, ray, 2, 4, Rgb::BLACK);
        track.expect(&[segment], Rgb::grey(0.8), sigma_t, &mut deposits);
        let total: f64 = deposits.into_sums().iter().map(|d| d.1.0[0]).sum();
        let tau = sigma_t * 1.5; // int of z / 3 over [0, 3]
        assert!((total - 0.8 * -(-tau).exp_m1()).abs() < 1e-14, "{total}");
    }

    #[test]
    fn deposits_are_summed_per_entry_in_a_fixed_order() {
        let mut deposits = Tally::default();
        for (entry, w) in [(5, 1.0), (5, 2.0), (3, 0.5), (5, 4.0), (3, 0.25)] {
            deposits.add(entry, Rgb([w, 2.0 * w, 0.0]));
        }
        assert_eq!(
            deposits.into_sums(),
            vec![(3, Rgb([0.75, 1.5, 0.0])), (5, Rgb([7.0, 14.0, 0.0]))]
        );
    }

    /// Sums whose value depends on the order of their terms come out as the deposits were
    /// made, whatever lies between them: (1e16 + 1) - 1e16 is 0 in f64, while any other
    /// order of the same terms gives 1 or 2.
    #[test]
    fn deposits_into_one_entry_are_summed_in_the_order_they_were_made() {
        let mut deposits = Tally::default();
        for (entry, w) in [
            (9, 1e16),
            (2, 1.0),
            (9, 1.0),
            (2, 1e16),
            (7, 3.0),
            (9, -1e16),
            (2, -1e16),
            (9, 1.0),
        ] {
            deposits.add(entry, Rgb::grey(w));
        }
        let in_order_9 = ((1e16f64 + 1.0) + -1e16) + 1.0;
        let in_order_2 = (1.0f64 + 1e16) + -1e16;
        assert_eq!(
            (in_order_9, in_order_2),
            (1.0, 0.0),
            "the terms' order matters"
        );
        assert_eq!(
            deposits.into_sums(),
            vec![
                (2, Rgb::grey(in_order_2)),
                (7, Rgb::grey(3.0)),
                (9, Rgb::grey(in_order_9))
            ]
        );
    }
}

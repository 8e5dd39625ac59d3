//! Pass 1, energization (DESIGN.md §3): photons leave the lights, fly exact free paths with
//! extinction sigma_t, and at each collision scatter with probability albedo (absorption by
//! roulette) or are absorbed. A photon's first flight is a forced collision: of its power w,
//! the part w exp(-tau) that would cross unscattered (tau of the whole flight, up to the
//! surface ahead if any, by one walk) escapes by weight, or goes on to the surface as a
//! branch of its own; the rest, w (1 - exp(-tau)), collides at a depth sampled within the
//! flight, -ln(1 - u (1 - exp(-tau))), among the segments that walk recorded. Since pass 2
//! computes single scattering itself, a photon that crossed unscattered carried nothing to
//! store; forced, every photon from a sun or lamp counts. Each part of every photon's power
//! ends in exactly one account (absorbed, escaped, truncated), so the energy balance is exact
//! to rounding. The power scattered
//! in cell j by light arriving along w_in, P[j][bin(w_in)], is scored by the track length of
//! the flights through the cell (default) or by their collisions in it ([`super::tally`]);
//! at a collision the new direction is sampled from the phase function. Light straight from
//! a sun or lamp (a photon's first flight, before any scattering or bounce) scores nothing:
//! pass 2 computes that single scattering itself (see [`super::node_shadows`]), as it
//! computes their direct light on surfaces; the sky's light scores from its first flight on,
//! since pass 2 has no shadow ray for it.
//!
//! Determinism: photons are processed in chunks with one random stream per chunk (seeded by
//! seed and chunk index), and the chunks' deposits, energies and path lengths are added as
//! exact sums ([`super::exact_sum`]), so the result is the same bits for any number of
//! threads and for any split of the chunks into parts ([`Part`]: `--part K/N`, MPI ranks)
//! whose sums are added afterwards.
//!
//! Order: a chunk first emits all its photons, then flies them in the Hilbert order of the
//! points one scene radius along their rays (across a sun's beam, around a lamp), so that
//! one photon's walk finds in the caches the tets the one before it walked through.
//!
//! Colour: a photon's power w is per channel, w = (total grey power / photons) C_light.
//! Paths are sampled grey (the extinction is grey, the roulette at a collision keeps it with
//! the grey albedo, at a surface with the largest channel of its reflectance R); a scattering
//! then keeps C(v) of the power in each channel (the rest, w (1 - C), is absorbed), a
//! surviving reflection R / max R. Every channel's balance is exact to rounding, and a white
//! scene's weights are its grey ones bit for bit (multiplying by 1, x / x = 1).

use std::time::Instant;

use glam::DVec3;
use rand::Rng;
use rayon::prelude::*;

use super::exact_sum::{ExactSums, Quantum};
use super::flight::{collide_in, forced_depth, sample_collision_along};
use super::limits::MAX_SCATTERINGS;
use super::optical_grid::OpticalGrid;
use super::share::{Part, Together};
use super::streams::stream_rng;
use super::tally::{Estimator, FlightTrack, Tally};
use crate::accel::Ray;
use crate::colour::Rgb;
use crate::hilbert::hilbert_order_serial;
use crate::light::{Light, SceneSphere};
use crate::optics::bins::DirectionBins;
use crate::optics::depth::interception;
use crate::optics::directions::{direction_around, sample_cosine};
use crate::optics::medium::{Coefficients, Medium};
use crate::optics::phase::Phase;
use crate::surface::Surfaces;
use crate::surface::store::SurfaceStore;

/// Photons per random stream (a chunk; chunks run a batch at a time): a 32nd
/// of the photons, from 2,048 to 16,384. Flown in Hilbert order, the photons of a large chunk
/// lie close enough across the beam to find each other's tets in the caches, and where there
/// are 65,536 photons or more there are at least 32 chunks for the threads to share. The
/// size depends on the photon count only, never on the threads.
fn chunk_size(photons: u64) -> u64 {
    (photons / 32).clamp(2048, 16_384)
}

/// Where the emitted power went (W per channel, R, G, B). In each channel emitted =
/// absorbed_medium + absorbed_surfaces + escaped + truncated, to rounding.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct EnergyBalance {
    pub emitted: Rgb,
    pub absorbed_medium: Rgb,
    pub absorbed_surfaces: Rgb,
    pub escaped: Rgb,
    pub truncated: Rgb,
}

impl EnergyBalance {
    /// The largest over the channels of |emitted - (absorbed_medium + absorbed_surfaces +
    /// escaped + truncated)| / emitted (a channel that emitted nothing counts 0).
    pub fn relative_residual(&self) -> f64 {
        let out = self.absorbed_medium + self.absorbed_surfaces + self.escaped + self.truncated;
        (self.emitted - out).map(f64::abs).ratio(self.emitted).max()
    }

    /// The accounts in a fixed order (for their exact sums).
    fn accounts(&self) -> [Rgb; 5] {
        [
            self.emitted,
            self.absorbed_medium,
            self.absorbed_surfaces,
            self.escaped,
            self.truncated,
        ]
    }

    fn from_accounts(a: [Rgb; 5]) -> EnergyBalance {
        let [
            emitted,
            absorbed_medium,
            absorbed_surfaces,
            escaped,
            truncated,
        ] = a;
        EnergyBalance {
            emitted,
            absorbed_medium,
            absorbed_surfaces,
            escaped,
            truncated,
        }
    }
}

/// The photons of `part`'s chunks ([`Part::block`]) of a pass of `photons`.
pub fn part_photons(part: Part, photons: u64) -> u64 {
    let size = chunk_size(photons);
    let chunks = part.block(chunk_count(photons));
    (chunks.end * size).min(photons) - (chunks.start * size).min(photons)
}

/// The chunks pass 1 runs for `photons` photons.
pub fn chunk_count(photons: u64) -> u64 {
    photons.div_ceil(chunk_size(photons))
}

/// What a part of pass 1 (some of its chunks) deposited and accounted, as exact sums: parts
/// of the same pass added with [`PhotonSums::absorb`] are, bit for bit, the pass run whole.
#[derive(Debug, Clone, PartialEq)]
pub struct PhotonSums {
    /// P (cells x bins x channels), W, as [`Deposits::power`].
    pub power: ExactSums,
    /// The surfaces' store, three per entry (R, G, B), W; none without surfaces.
    pub surface: ExactSums,
    /// The energy accounts (emitted, absorbed in the medium, on surfaces, escaped,
    /// truncated), three each.
    pub energy: ExactSums,
    /// The length travelled through the medium (m), one entry.
    pub path_length: ExactSums,
    /// Photons run (the chunks' photons).
    pub photons: u64,
    pub interceptions: u64,
    pub tet_crossings: u64,
}

impl PhotonSums {
    /// Empty sums for a pass whose photons carry `weight` (W) in a scene of `radius` (m).
    fn new(entries: usize, surface_entries: usize, weight: f64, radius: f64) -> PhotonSums {
        let power = Quantum::for_scale(weight);
        PhotonSums {
            power: ExactSums::new(power, entries),
            surface: ExactSums::new(power, 3 * surface_entries),
            energy: ExactSums::new(power, 15),
            path_length: ExactSums::new(Quantum::for_scale(radius), 1),
            photons: 0,
            interceptions: 0,
            tet_crossings: 0,
        }
    }

    /// Adds the sums of another part of the same pass.
    pub fn absorb(&mut self, other: &PhotonSums) {
        self.power.absorb(&other.power);
        self.surface.absorb(&other.surface);
        self.energy.absorb(&other.energy);
        self.path_length.absorb(&other.path_length);
        // Saturating: a part file's counts are checked, but not against overflow.
        self.photons = self.photons.saturating_add(other.photons);
        self.interceptions = self.interceptions.saturating_add(other.interceptions);
        self.tet_crossings = self.tet_crossings.saturating_add(other.tet_crossings);
    }

    /// Every process's sums, added, in each ([`Together`]).
    pub fn add_together(&mut self, together: &dyn Together) {
        for exact in [
            &mut self.power,
            &mut self.surface,
            &mut self.energy,
            &mut self.path_length,
        ] {
            together.add_integers(&mut exact.sums);
        }
        let mut counts = [self.photons, self.interceptions, self.tet_crossings];
        together.add_counts(&mut counts);
        [self.photons, self.interceptions, self.tet_crossings] = counts;
    }

    fn add_chunk(&mut self, result: &ChunkResult, channels: usize) {
        for &(index, w) in &result.deposits {
            let at = index as usize * channels;
            for (c, w) in w.0.into_iter().take(channels).enumerate() {
                self.power.add(at + c, w);
            }
        }
        for &(index, w) in &result.surface_deposits {
            for (c, w) in w.0.into_iter().enumerate() {
                self.surface.add(3 * index as usize + c, w);
            }
        }
        for (k, account) in result.energy.accounts().into_iter().enumerate() {
            for (c, w) in account.0.into_iter().enumerate() {
                self.energy.add(3 * k + c, w);
            }
        }
        self.path_length.add(0, result.path_length);
        self.photons += result.photons;
        self.interceptions += result.interceptions;
        self.tet_crossings += result.tet_crossings;
    }

    /// The deposits, rounded to f64.
    pub fn deposits(&self) -> Deposits {
        let surface = self.surface.values();
        Deposits {
            power: self.power.values(),
            surface: surface
                .chunks_exact(3)
                .map(|c| Rgb([c[0], c[1], c[2]]))
                .collect(),
        }
    }

    /// Where the power went.
    pub fn energy(&self) -> EnergyBalance {
        let channel = |k: usize| Rgb(std::array::from_fn(|c| self.energy.value(3 * k + c)));
        EnergyBalance::from_accounts(std::array::from_fn(channel))
    }

    /// The statistics of these photons (`seconds` and `light_power` as the caller measured
    /// and chose them).
    pub fn statistics(&self, seconds: f64, light_power: Vec<f64>) -> EnergizeStats {
        EnergizeStats {
            photons: self.photons,
            interceptions: self.interceptions,
            tet_crossings: self.tet_crossings,
            mean_path_length: if self.photons > 0 {
                self.path_length.value(0) / self.photons as f64
            } else {
                0.0
            },
            seconds,
            energy: self.energy(),
            light_power,
            stopped: false,
        }
    }
}

#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct EnergizeStats {
    pub photons: u64,
    pub interceptions: u64,
    /// The segments the flights walked (tets crossed, or their parts where a split cell's
    /// function is followed in pieces), over the forced first flights and the walks to a
    /// collision: the walk's work, whose rate per second and thread measures it.
    pub tet_crossings: u64,
    /// Mean length travelled through the medium per photon (m).
    pub mean_path_length: f64,
    pub seconds: f64,
    pub energy: EnergyBalance,
    /// Grey power per light (W, before its colour), in the order given.
    pub light_power: Vec<f64>,
    /// The caller stopped the pass (its progress returned false): the deposits are partial.
    #[serde(skip)]
    pub stopped: bool,
}

/// What pass 1 needs.
pub struct Energize<'a> {
    pub medium: &'a dyn Medium,
    pub coefficients: Coefficients,
    pub phase: Phase,
    pub lights: &'a [Light],
    pub sphere: SceneSphere,
    pub grid: OpticalGrid,
    pub bins: DirectionBins,
    pub photons: u64,
    pub seed: u64,
    pub estimator: Estimator,
    /// Channels the store keeps: 1 (grey scenes; channel R is kept) or 3.
    pub channels: usize,
    /// Surfaces and their irradiance store, if the scene has any.
    pub surfaces: Option<(&'a Surfaces, &'a SurfaceStore)>,
    /// How far a reflected photon starts off its surface (m).
    pub surface_offset: f64,
}

/// What pass 1 deposited.
pub struct Deposits {
    /// P (cells x bins x channels), W: entry (cell * bins + bin) * channels + channel.
    pub power: Vec<f64>,
    /// The power per entry of the surfaces' store (W); empty without surfaces.
    pub surface: Vec<Rgb>,
}

struct ChunkResult {
    /// P's entries (cell * bins + bin) and the power scored into each.
    deposits: Vec<(u32, Rgb)>,
    surface_deposits: Vec<(u32, Rgb)>,
    energy: EnergyBalance,
    photons: u64,
    interceptions: u64,
    tet_crossings: u64,
    path_length: f64,
}

impl<'a> Energize<'a> {
    /// Runs pass 1 whole: the deposits and the statistics (see [`Energize::run_part`]).
    pub fn run(&self, progress: &(dyn Fn(u64) -> bool + Sync)) -> (Deposits, EnergizeStats) {
        let (sums, stats) = self.run_part(Part::WHOLE, progress);
        (sums.deposits(), stats)
    }

    /// Runs `part` of pass 1's chunks (a block of them, [`Part::block`]): their exact sums
    /// and their statistics. `progress` is told of every chunk's photons; where it returns
    /// false, the pass stops after the batch of chunks under way (`stopped` in the
    /// statistics; the sums are then partial).
    pub fn run_part(
        &self,
        part: Part,
        progress: &(dyn Fn(u64) -> bool + Sync),
    ) -> (PhotonSums, EnergizeStats) {
        let start = Instant::now();
        let light_power: Vec<f64> = self.lights.iter().map(|l| l.power(self.sphere)).collect();
        let total: f64 = light_power.iter().sum();
        let channels = self.channels;
        let weight = if self.photons > 0 {
            total / self.photons as f64
        } else {
            0.0
        };
        let mut sums = PhotonSums::new(
            self.grid.count() * self.bins.count() * channels,
            self.surfaces.map_or(0, |(_, store)| store.power().len()),
            weight,
            self.sphere.radius,
        );
        if total <= 0.0 || self.photons == 0 {
            let stats = sums.statistics(0.0, light_power);
            return (sums, stats);
        }
        let chunk_photons = chunk_size(self.photons);
        let chunks = part.block(chunk_count(self.photons));
        // Chunks run in parallel a batch at a time (eight a thread), so what waits to be
        // added is bounded by the batch, not by the photons.
        let batch = 8 * rayon::current_num_threads() as u64;
        let stop = std::sync::atomic::AtomicBool::new(false);
        let mut stopped = false;
        for first in chunks.clone().step_by(batch as usize) {
            if stop.load(std::sync::atomic::Ordering::Relaxed) {
                stopped = true;
                break;
            }
            let results: Vec<ChunkResult> = (first..chunks.end.min(first + batch))
                .into_par_iter()
                .map(|chunk| {
                    let count = chunk_photons.min(self.photons - chunk * chunk_photons);
                    let result = self.chunk(chunk, count, weight, &light_power, total);
                    if !progress(count) {
                        stop.store(true, std::sync::atomic::Ordering::Relaxed);
                    }
                    result
                })
                .collect();
            for result in &results {
                sums.add_chunk(result, channels);
            }
        }
        let mut stats = sums.statistics(start.elapsed().as_secs_f64(), light_power);
        stats.stopped = stopped;
        (sums, stats)
    }

    fn chunk(
        &self,
        chunk: u64,
        count: u64,
        weight: f64,
        light_power: &[f64],
        total: f64,
    ) -> ChunkResult {
        let mut rng = stream_rng(self.seed, chunk);
        let mut tally = Tally::default();
        let mut result = ChunkResult {
            deposits: Vec::new(),
            surface_deposits: Vec::new(),
            energy: EnergyBalance::default(),
            photons: count,
            interceptions: 0,
            tet_crossings: 0,
            path_length: 0.0,
        };
        let sigma_t = self.coefficients.sigma_t();
        let albedo = self.coefficients.albedo();
        // Absorption beyond the sampling extinction, per channel: a weight exp(-e_c X) over
        // the int rho ds = X a flight crosses (nothing where absorption is grey).
        let extra = self.coefficients.extra_kappa;
        let chromatic = extra != Rgb::BLACK;
        let fade = |x: f64| extra.map(|e| (-e * x).exp());
        let transfer = self.medium.transfer();
        let mut segments = Vec::new();
        let nb = self.bins.count();
        let tracks = self.estimator == Estimator::TrackLength;
        let emissions: Vec<Emission> = (0..count)
            .map(|_| {
                // Choose a light in proportion to its power.
                let mut pick = rng.random::<f64>() * total;
                let light = self
                    .lights
                    .iter()
                    .zip(light_power)
                    .find(|(_, p)| {
                        pick -= **p;
                        pick < 0.0
                    })
                    .map_or(&self.lights[self.lights.len() - 1], |(l, _)| l);
                let (origin, direction, weight) = light.sample_emission(self.sphere, &mut rng);
                Emission {
                    light,
                    origin,
                    direction,
                    weight,
                }
            })
            .collect();
        let ahead: Vec<DVec3> = emissions
            .iter()
            .map(|e| e.origin + e.direction * self.sphere.radius)
            .collect();
        for index in hilbert_order_serial(&ahead) {
            let Emission {
                light,
                origin,
                direction,
                weight: sampler_weight,
            } = emissions[index as usize];
            // A goniometric lamp's photons carry their sampler's weight; other photons 1
            // (a factor of exactly 1 changes no bit).
            let w = (weight * sampler_weight) * light.colour();
            result.energy.emitted += w;
            let is_sky = matches!(light, Light::Sky { .. });
            let mut branches = vec![Branch {
                origin,
                direction,
                w,
                straight_to_surface: false,
            }];
            while let Some(branch) = branches.pop() {
                let Branch {
                    mut origin,
                    mut direction,
                    mut w,
                    mut straight_to_surface,
                } = branch;
                let mut hint = None;
                let mut scatterings = 0;
                let mut bounced = false;
                loop {
                    let ray = Ray::new(origin, direction);
                    // Light straight from a sun or lamp scatters into what pass 2 computes
                    // itself: its flight scores nothing.
                    let direct = scatterings == 0 && !bounced && !is_sky;
                    let scores_collision = !tracks && !direct;
                    // Only a flight that scores its track needs one.
                    let mut track = (tracks && !direct).then(|| {
                        let bin = self.bins.bin(direction);
                        FlightTrack::new(&self.grid, transfer, ray, bin, nb, extra)
                    });
                    // The surface ahead, if any, ends the flight through the medium.
                    let surface_hit = self
                        .surfaces
                        .and_then(|(s, _)| s.intersect(&ray, 0.0, f64::INFINITY));
                    let t_surface = surface_hit.map_or(f64::INFINITY, |h| h.t);
                    let u = rng.random::<f64>();
                    let (collision, travelled, flown_depth) = if straight_to_surface {
                        // The part of a split photon that crosses to the surface unscattered.
                        straight_to_surface = false;
                        (None, 0.0, 0.0)
                    } else if scatterings == 0 && !bounced && sigma_t > 0.0 {
                        // Forced first collision: what crosses unscattered escapes (or reaches
                        // the surface ahead, as a branch of its own) by weight, the rest collides
                        // somewhere along the flight (one walk records it).
                        let depth =
                            self.medium
                                .record_flight(sigma_t, ray, t_surface, None, &mut segments);
                        result.tet_crossings += segments.len() as u64;
                        let interacting = interception(depth);
                        if let Some(track) = track.as_mut() {
                            track.expect(&segments, w * albedo, sigma_t, &mut tally);
                        }
                        if interacting > 0.0 {
                            let mut crossing = w * (1.0 - interacting);
                            if chromatic {
                                let kept = crossing * fade(depth / sigma_t);
                                result.energy.absorbed_medium += crossing - kept;
                                crossing = kept;
                            }
                            if surface_hit.is_some() {
                                branches.push(Branch {
                                    origin,
                                    direction,
                                    w: crossing,
                                    straight_to_surface: true,
                                });
                            } else {
                                result.energy.escaped += crossing;
                            }
                            w *= interacting;
                            let target = forced_depth(u, interacting);
                            collide_in(&segments, transfer, sigma_t, ray, target)
                        } else {
                            (None, 0.0, 0.0)
                        }
                    } else if sigma_t > 0.0 {
                        let target = -(1.0 - u).ln();
                        let scale = w * self.coefficients.sigma;
                        sample_collision_along(
                            self.medium,
                            sigma_t,
                            ray,
                            (0.0, t_surface),
                            hint,
                            target,
                            &mut |s| {
                                result.tet_crossings += 1;
                                if let Some(track) = track.as_mut() {
                                    track.score(s, scale, &mut tally);
                                }
                            },
                        )
                    } else {
                        (None, 0.0, 0.0)
                    };
                    result.path_length += travelled;
                    // int rho ds over what this flight crossed (to its collision, the
                    // surface or the medium's end); with no sampling extinction (sigma = 0
                    // and the least kappa 0) the flight crossed all of it to the surface.
                    let flown = if !chromatic {
                        0.0
                    } else if sigma_t > 0.0 {
                        flown_depth / sigma_t
                    } else {
                        self.medium
                            .optical_depth(1.0, ray, (0.0, t_surface), hint, f64::INFINITY)
                    };
                    if flown > 0.0 {
                        // The extra absorption over it.
                        let kept = w * fade(flown);
                        result.energy.absorbed_medium += w - kept;
                        w = kept;
                    }
                    let Some(collision) = collision else {
                        let (Some(hit), Some((surfaces, store))) = (surface_hit, self.surfaces)
                        else {
                            result.energy.escaped += w;
                            break;
                        };
                        // A surface: store what scattered or bounced before (and the sky's light,
                        // which pass 2 has no shadow ray for), then reflect or absorb.
                        let geometric = surfaces.triangle(hit.triangle).normal();
                        let (normal, side) = if geometric.dot(direction) < 0.0 {
                            (geometric, 0)
                        } else {
                            (-geometric, 1)
                        };
                        if bounced || scatterings > 0 || is_sky {
                            result
                                .surface_deposits
                                .push((store.index(&hit, side) as u32, w));
                        }
                        let reflectance = surfaces.reflectance(&hit);
                        let survival = reflectance.max();
                        if rng.random::<f64>() >= survival {
                            result.energy.absorbed_surfaces += w;
                            break;
                        }
                        let kept = w * (reflectance / survival);
                        result.energy.absorbed_surfaces += w - kept;
                        w = kept;
                        bounced = true;
                        direction = sample_cosine(normal, &mut rng);
                        origin = ray.at(hit.t) + normal * self.surface_offset;
                        hint = None;
                        continue;
                    };
                    if rng.random::<f64>() >= albedo {
                        result.energy.absorbed_medium += w;
                        break;
                    }
                    let scattered = w * transfer.colour(collision.value);
                    result.energy.absorbed_medium += w - scattered;
                    w = scattered;
                    let position = ray.at(collision.t);
                    if scores_collision && let Some(cell) = self.grid.cell_of(position) {
                        tally.add(cell * nb + self.bins.bin(direction), w);
                    }
                    result.interceptions += 1;
                    scatterings += 1;
                    if scatterings >= MAX_SCATTERINGS {
                        result.energy.truncated += w;
                        break;
                    }
                    let mu = self.phase.sample_mu(rng.random(), rng.random());
                    direction = direction_around(
                        direction,
                        mu,
                        2.0 * std::f64::consts::PI * rng.random::<f64>(),
                    );
                    origin = position;
                    hint = Some(collision.cell);
                }
            }
        }
        result.deposits = tally.into_sums();
        result
    }
}

/// A photon as its light emitted it.
#[derive(Clone, Copy)]
struct Emission<'a> {
    light: &'a Light,
    origin: DVec3,
    direction: DVec3,
    /// The photon's weight from its light's sampler (1 for lights sampled by power).
    weight: f64,
}

/// A photon, or the part of one that a forced first collision split off.
struct Branch {
    origin: DVec3,
    direction: DVec3,
    w: Rgb,
    /// Crosses to the surface ahead without colliding (its power is the part of the photon
    /// that would have).
    straight_to_surface: bool,
}

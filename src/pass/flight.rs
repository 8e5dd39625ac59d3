//! Exact free-flight sampling and transmittance in the piecewise-linear medium (DESIGN.md §1).
//!
//! Along a walked segment the value is linear, the transfer splits it into pieces where rho is
//! constant or the transfer of a linear value, and the optical depth of each piece is exact:
//!   tau = sigma_t * l * (s1 - s0) * mean_density.
//! A flight with target optical depth -ln(u) ends in the piece where the running tau passes
//! the target, at the point found by [`DensityPiece::invert`] (a cancellation-free quadratic
//! for the linear transfer). No step size, no bias.

use std::ops::ControlFlow;

use crate::accel::{Ray, Segment};
use crate::field::Transfer;
use crate::optics::medium::Medium;

/// The optical depth of a collision forced within a flight whose interception probability
/// is `interacting` = 1 - exp(-tau), for a uniform u in [0, 1): -ln(1 - u interacting), whose
/// density on [0, tau] is exp(-t) / interacting (the collision given that one happens).
pub fn forced_depth(u: f64, interacting: f64) -> f64 {
    -(-u * interacting).ln_1p()
}

/// Where a flight ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    pub t: f64,
    pub cell: u32,
    /// The field's value there (it chooses the scattering colour).
    pub value: f64,
}

/// Walks from t_min until the optical depth (with extinction `sigma_t` at rho = 1) reaches
/// `target`: the collision, or None if the ray reaches t_max (a surface) or leaves the
/// medium first. Also returns the length travelled inside walked segments (m) and the optical
/// depth covered (`target` at a collision).
pub fn sample_collision(
    medium: &dyn Medium,
    sigma_t: f64,
    ray: Ray,
    span: (f64, f64),
    hint: Option<u32>,
    target: f64,
) -> (Option<Collision>, f64, f64) {
    sample_collision_along(medium, sigma_t, ray, span, hint, target, &mut |_| {})
}

/// [`sample_collision`], handing each segment the flight went through to `visit`, the last
/// one cut at the collision (for the track-length estimator).
pub fn sample_collision_along(
    medium: &dyn Medium,
    sigma_t: f64,
    ray: Ray,
    (t_min, t_max): (f64, f64),
    hint: Option<u32>,
    target: f64,
    visit: &mut dyn FnMut(&Segment),
) -> (Option<Collision>, f64, f64) {
    let transfer = medium.transfer();
    let speed = ray.speed();
    let mut flight = Flight::default();
    medium.walk(ray, t_min, t_max, hint, &mut |s| {
        if flight.advance(s, transfer, sigma_t, speed, target) {
            let t = flight.found.map_or(s.t_out, |c| c.t);
            visit(&Segment {
                t_out: t,
                v_out: s.value_at(t),
                ..*s
            });
            ControlFlow::Break(())
        } else {
            visit(s);
            ControlFlow::Continue(())
        }
    });
    (flight.found, flight.travelled, flight.tau)
}

/// [`sample_collision`] over the segments [`Medium::record_flight`] recorded.
pub fn collide_in(
    segments: &[Segment],
    transfer: &Transfer,
    sigma_t: f64,
    ray: Ray,
    target: f64,
) -> (Option<Collision>, f64, f64) {
    let speed = ray.speed();
    let mut flight = Flight::default();
    for s in segments {
        if flight.advance(s, transfer, sigma_t, speed, target) {
            break;
        }
    }
    (flight.found, flight.travelled, flight.tau)
}

/// A flight in progress: the optical depth and length covered, and the collision once found.
#[derive(Default)]
struct Flight {
    tau: f64,
    travelled: f64,
    found: Option<Collision>,
}

impl Flight {
    /// Goes through segment `s`; true once the running optical depth reaches `target`.
    fn advance(
        &mut self,
        s: &Segment,
        transfer: &Transfer,
        sigma_t: f64,
        speed: f64,
        target: f64,
    ) -> bool {
        let length = (s.t_out - s.t_in) * speed;
        let reached = transfer.for_each_piece(s.v_in, s.v_out, |piece| {
            let piece_tau = sigma_t * length * (piece.s1 - piece.s0) * piece.mean_density(transfer);
            if self.tau + piece_tau >= target && piece_tau > 0.0 {
                let fraction = piece.invert(transfer, (target - self.tau) / (sigma_t * length));
                let t = s.t_in + fraction * (s.t_out - s.t_in);
                self.travelled += (t - s.t_in) * speed;
                self.found = Some(Collision {
                    t,
                    cell: s.tet,
                    value: s.value_at(t),
                });
                self.tau = target;
                return ControlFlow::Break(());
            }
            self.tau += piece_tau;
            ControlFlow::Continue(())
        });
        if reached.is_break() {
            return true;
        }
        self.travelled += length;
        false
    }
}

/// exp(-tau) of the segment [t_min, t_max] of `ray` (exact: rho is linear on every walked
/// segment), 0 once it falls below `cutoff` (the walk stops there). `hint`: a cell known to
/// hold the point at t_min.
pub fn transmittance(
    medium: &dyn Medium,
    sigma_t: f64,
    ray: Ray,
    span: (f64, f64),
    hint: Option<u32>,
    cutoff: f64,
) -> f64 {
    let limit = -cutoff.ln();
    let tau = medium.optical_depth(sigma_t, ray, span, hint, limit);
    if tau > limit { 0.0 } else { (-tau).exp() }
}

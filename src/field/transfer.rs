//! The transfer: value v -> relative density rho in [0, 1] (DESIGN.md §1).
//!
//! On the window [lo, hi]:  linear  rho = (v - lo) / (hi - lo),
//!                          log     rho = ln(v / lo) / ln(hi / lo)   (0 < lo < hi).
//! Below lo, rho = 0. Above hi, rho = 1 ([`Outside::Clamp`]) or 0 ([`Outside::Cut`], to show
//! only a part of the field). A window with lo = hi is a step: rho = 1 for v >= hi when
//! clamping, 0 everywhere when cutting.
//!
//! The transfer applies to the interpolated value (post-classification). Along a segment v is
//! linear, so the segment is split where v crosses lo and hi; on each piece rho is 0, 1, linear
//! in v, or ln of a linear function, and [`Transfer::mean_density`] integrates every case in
//! closed form: optical depths are exact for both scales.
//!
//! **Bands** (the paper's intervals of values, `--band`): where any are given, only values
//! inside one of the closed intervals [b_lo, b_hi] are haze (rho as above), every other value
//! has rho = 0; a segment is split where v crosses a band's ends too, so band edges are exact.
//!
//! **Colour**: a value also chooses the medium's scattering colour C(v) in [0, 1]^3
//! (sigma_s,c = sigma rho C_c): the colour of the first band listed that holds v, if it has
//! one, else the colour map at the value's coordinate in the window,
//!   u = (v - lo) / (hi - lo) (linear) or ln(v / lo) / ln(hi / lo) (log), clamped to [0, 1],
//! else white. Colour never changes extinction, only what part of it scatters.
//!
//! **Opacity** (PyVista's opacity transfer, `opacity` in scene files): factors f_0 .. f_{n-1}
//! in [0, 1] at the evenly spaced coordinates u_k = k / (n - 1), linear between them, scale
//! the density inside the window: rho = f(u) with u the coordinate above (and f(1) above
//! the window when clamping). A segment is then also split where v crosses a knot's value,
//! so that on every piece rho is linear in v (linear window) or affine in ln v (log window),
//! and optical depths stay exact.

use std::ops::ControlFlow;
use std::sync::Arc;

use crate::colour::Rgb;
use crate::colour::map::ColourTable;

/// The most bands a transfer takes.
pub const MAX_BANDS: usize = 8;

/// The most factors an opacity table takes (PyVista samples its transfers at 256).
pub const MAX_OPACITY_KNOTS: usize = 1024;

/// Density factors by the coordinate in the window (see the module doc), with the values
/// at the inner knots, where segments are split.
#[derive(Debug, Clone, PartialEq)]
struct Opacity {
    factors: Vec<f64>,
    /// v at the inner knots u_1 .. u_{n-2} where f bends, increasing (empty for a step
    /// window). A knot inside a straight run (a flat one, as a table quantised to 8 bits
    /// has many) splits nothing: on either side f is the same line.
    knot_values: Vec<f64>,
    /// For each knot interval, how many bends lie at or below its start: two intervals of
    /// one straight run have the same count, and a segment between them crosses no bend.
    runs: Vec<u32>,
}

impl Opacity {
    /// Whether coordinates u0 and u1 lie on one straight run of f (no bend between them).
    #[inline]
    fn one_run(&self, u0: f64, u1: f64) -> bool {
        self.runs[self.interval(u0)] == self.runs[self.interval(u1)]
    }

    /// The knot interval k of u (u_k <= u <= u_{k+1}, the last for u = 1).
    #[inline]
    fn interval(&self, u: f64) -> usize {
        let spans = self.factors.len() - 1;
        ((u * spans as f64) as usize).min(spans - 1)
    }

    /// f(u), linear between the knots.
    #[inline]
    fn at(&self, u: f64) -> f64 {
        let (a, b) = self.affine(self.interval(u));
        (a + b * u).clamp(0.0, 1.0)
    }

    /// (a, b) with f(u) = a + b u on knot interval k.
    #[inline]
    fn affine(&self, k: usize) -> (f64, f64) {
        let spans = (self.factors.len() - 1) as f64;
        let (f0, f1) = (self.factors[k], self.factors[k + 1]);
        let slope = (f1 - f0) * spans;
        (f0 - slope * (k as f64 / spans), slope)
    }
}

/// An interval of values that is haze, and the colour it scatters (None: the colour map's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    pub lo: f64,
    pub hi: f64,
    pub colour: Option<Rgb>,
}

impl Band {
    #[inline]
    fn holds(&self, v: f64) -> bool {
        self.lo <= v && v <= self.hi
    }
}

/// The colour a value scatters outside every coloured band.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Tint {
    /// White: the grey medium.
    #[default]
    White,
    /// A colour map, read at the value's coordinate in the window.
    Map(Arc<ColourTable>),
}

/// How density is mapped inside the window.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    Linear,
    Log,
}

/// What values above the window become; in scene files "clamp" or "cut".
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outside {
    /// Above hi: rho = 1.
    Clamp,
    /// Above hi: rho = 0.
    Cut,
}

/// A value-to-density-and-colour map (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct Transfer {
    lo: f64,
    hi: f64,
    scale: Scale,
    above: Outside,
    /// ln lo and ln(hi / lo) of a log window (0 for a linear one), found once, not per
    /// segment (the compiler may evaluate a pure call ahead of the branch that needs it).
    ln_lo: f64,
    ln_ratio: f64,
    /// The bands, the first `band_count` of `bands` (none: every value in the window is haze).
    bands: [Band; MAX_BANDS],
    band_count: usize,
    tint: Tint,
    /// Density factors by coordinate (None: rho = u).
    opacity: Option<Arc<Opacity>>,
}

impl Transfer {
    /// A transfer on [lo, hi]. Errors if the window is not finite, lo > hi, or a log window
    /// does not lie in (0, inf).
    pub fn new(lo: f64, hi: f64, scale: Scale, above: Outside) -> crate::Result<Transfer> {
        let bad = |why: &str| Err(crate::Error::Usage(format!("window [{lo}, {hi}] {why}")));
        if !(lo.is_finite() && hi.is_finite()) {
            return bad("is not finite");
        }
        if lo > hi {
            return bad("has lo > hi");
        }
        if scale == Scale::Log && lo <= 0.0 {
            return bad("must lie above 0 for a log scale (lo > 0)");
        }
        let (ln_lo, ln_ratio) = match scale {
            Scale::Linear => (0.0, 0.0),
            Scale::Log => (lo.ln(), (hi / lo).ln()),
        };
        Ok(Transfer {
            lo,
            hi,
            scale,
            above,
            ln_lo,
            ln_ratio,
            bands: [Band {
                lo: 0.0,
                hi: 0.0,
                colour: None,
            }; MAX_BANDS],
            band_count: 0,
            tint: Tint::White,
            opacity: None,
        })
    }

    /// The same transfer with the density inside the window scaled by `factors` at evenly
    /// spaced coordinates (see the module doc). Errors for fewer than 2 or more than
    /// [`MAX_OPACITY_KNOTS`] factors, or one outside [0, 1].
    pub fn with_opacity(mut self, factors: &[f64]) -> crate::Result<Transfer> {
        let bad = |why: String| Err(crate::Error::Usage(format!("opacity: {why}")));
        if !(2..=MAX_OPACITY_KNOTS).contains(&factors.len()) {
            return bad(format!(
                "{} factors; give 2 to {MAX_OPACITY_KNOTS}",
                factors.len()
            ));
        }
        if let Some((k, f)) = factors
            .iter()
            .enumerate()
            .find(|(_, f)| !(0.0..=1.0).contains(*f))
        {
            return bad(format!("factor {k} is {f}, outside [0, 1]"));
        }
        let spans = (factors.len() - 1) as f64;
        let bends = |k: usize| factors[k] - factors[k - 1] != factors[k + 1] - factors[k];
        let runs = (0..factors.len() - 1)
            .scan(0, |run, k| {
                *run += u32::from(k > 0 && bends(k));
                Some(*run)
            })
            .collect();
        let knot_values = if self.lo < self.hi {
            (1..factors.len() - 1)
                .filter(|&k| bends(k))
                .map(|k| {
                    let u = k as f64 / spans;
                    match self.scale {
                        Scale::Linear => self.lo + u * (self.hi - self.lo),
                        Scale::Log => (self.ln_lo + u * self.ln_ratio).exp(),
                    }
                })
                .collect()
        } else {
            Vec::new()
        };
        self.opacity = Some(Arc::new(Opacity {
            factors: factors.to_vec(),
            knot_values,
            runs,
        }));
        Ok(self)
    }

    /// The opacity factors, if any.
    pub fn opacity(&self) -> Option<&[f64]> {
        self.opacity.as_deref().map(|o| o.factors.as_slice())
    }

    /// The same transfer with only the values inside `bands` as haze. Errors for more than
    /// [`MAX_BANDS`], an end that is not finite, lo > hi, or a colour outside [0, 1].
    pub fn with_bands(mut self, bands: &[Band]) -> crate::Result<Transfer> {
        if bands.len() > MAX_BANDS {
            return Err(crate::Error::Usage(format!(
                "{} bands: meshhaze takes at most {MAX_BANDS}",
                bands.len()
            )));
        }
        for (i, b) in bands.iter().enumerate() {
            if !(b.lo.is_finite() && b.hi.is_finite()) || b.lo > b.hi {
                return Err(crate::Error::Usage(format!(
                    "band {} [{}, {}]: its ends must be finite with lo <= hi",
                    i + 1,
                    b.lo,
                    b.hi
                )));
            }
            if let Some(c) = b.colour {
                c.check_range(&format!("band {}'s colour", i + 1), 1.0)?;
            }
            self.bands[i] = *b;
        }
        self.band_count = bands.len();
        Ok(self)
    }

    /// The same transfer scattering the colours of `tint`.
    pub fn with_tint(mut self, tint: Tint) -> Transfer {
        self.tint = tint;
        self
    }

    pub fn bands(&self) -> &[Band] {
        &self.bands[..self.band_count]
    }

    pub fn tint(&self) -> &Tint {
        &self.tint
    }

    /// Whether some value scatters a colour other than white (a band's colour or a map).
    pub fn is_coloured(&self) -> bool {
        self.tint != Tint::White || self.bands().iter().any(|b| b.colour.is_some())
    }

    /// Whether v lies in a band (always, without bands).
    #[inline]
    fn in_bands(&self, v: f64) -> bool {
        self.band_count == 0 || self.bands().iter().any(|b| b.holds(v))
    }

    /// The value's coordinate in the window, u in [0, 1] (see the module doc).
    #[inline]
    pub fn coordinate(&self, v: f64) -> f64 {
        if v < self.lo {
            0.0
        } else if v >= self.hi || self.lo == self.hi {
            1.0
        } else {
            self.coordinate_inside(v)
        }
    }

    /// The scattering colour C(v) (see the module doc): white at once for a grey transfer.
    #[inline(always)]
    pub fn colour(&self, v: f64) -> Rgb {
        if self.band_count == 0 && matches!(self.tint, Tint::White) {
            return Rgb::WHITE;
        }
        self.coloured(v)
    }

    /// The density-weighted mean colour over v linear from v0 to v1,
    ///   int rho C ds / int rho ds,
    /// by the pieces where there are bands (a band's edge inside the stretch splits it, each
    /// piece taking its own band's colour), else the colour at the middle value; white
    /// where the stretch holds no haze.
    #[inline]
    pub fn mean_colour(&self, v0: f64, v1: f64) -> Rgb {
        if self.band_count == 0 {
            return self.colour(0.5 * (v0 + v1));
        }
        self.banded_mean_colour(v0, v1)
    }

    #[inline(never)]
    fn banded_mean_colour(&self, v0: f64, v1: f64) -> Rgb {
        let (mut sum, mut weight) = (Rgb::BLACK, 0.0);
        let _ = self.for_each_piece(v0, v1, |p| {
            let w = (p.s1 - p.s0) * p.mean_density(self);
            if w > 0.0 {
                let mid = 0.5 * (p.s0 + p.s1);
                sum += w * self.colour(v0 + mid * (v1 - v0));
                weight += w;
            }
            ControlFlow::Continue(())
        });
        if weight > 0.0 {
            sum / weight
        } else {
            Rgb::WHITE
        }
    }

    /// [`Transfer::colour`] where there are bands or a colour map (out of line).
    #[inline(never)]
    fn coloured(&self, v: f64) -> Rgb {
        if self.band_count > 0
            && let Some(c) = self
                .bands()
                .iter()
                .find(|b| b.holds(v))
                .and_then(|b| b.colour)
        {
            return c;
        }
        match &self.tint {
            Tint::White => Rgb::WHITE,
            Tint::Map(table) => table.at(self.coordinate(v)),
        }
    }

    pub fn window(&self) -> (f64, f64) {
        (self.lo, self.hi)
    }

    pub fn scale(&self) -> Scale {
        self.scale
    }

    pub fn above(&self) -> Outside {
        self.above
    }

    /// Whether rho is 0 for every value of a cell whose interpolated values lie between the
    /// smallest and largest of `values` (its nodes'): all below the window (or at lo of a
    /// proper window), or all above it when the transfer cuts there.
    pub fn is_empty_over(&self, values: &[f64]) -> bool {
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let (lo, hi) = (self.lo, self.hi);
        let outside_bands = self.band_count > 0
            && !self.bands().iter().any(|b| {
                let (a, z) = (b.lo.max(min), b.hi.min(max));
                a < z || (min == max && b.holds(min))
            });
        let zero_at_lo = self.opacity.as_ref().is_none_or(|o| o.factors[0] == 0.0);
        outside_bands
            || max < lo
            || (lo < hi && max <= lo && zero_at_lo)
            || (self.above == Outside::Cut && min > hi)
    }

    #[inline]
    fn above_density(&self) -> f64 {
        match (self.above, &self.opacity) {
            (Outside::Clamp, None) => 1.0,
            (Outside::Clamp, Some(o)) => o.factors[o.factors.len() - 1],
            (Outside::Cut, _) => 0.0,
        }
    }

    /// The coordinate u of a value inside the window (lo <= v <= hi, lo < hi).
    #[inline]
    fn coordinate_inside(&self, v: f64) -> f64 {
        let u = match self.scale {
            Scale::Linear => (v - self.lo) / (self.hi - self.lo),
            Scale::Log => (v / self.lo).ln() / self.ln_ratio,
        };
        u.clamp(0.0, 1.0)
    }

    /// rho(v) for a value inside the window (lo <= v <= hi, lo < hi): u, or f(u).
    #[inline]
    fn inside(&self, v: f64) -> f64 {
        let u = self.coordinate_inside(v);
        match &self.opacity {
            None => u,
            Some(o) => o.at(u),
        }
    }

    /// Whether lo <= v <= hi.
    #[inline]
    fn in_window(&self, v: f64) -> bool {
        self.lo <= v && v <= self.hi
    }

    /// The relative density of value v.
    pub fn density(&self, v: f64) -> f64 {
        if v < self.lo || !self.in_bands(v) {
            0.0
        } else if v > self.hi || self.lo == self.hi {
            self.above_density()
        } else {
            self.inside(v)
        }
    }

    /// The pieces of a segment along which v goes linearly from v0 to v1, split where v
    /// crosses the window's ends (and the bands' ends, where there are bands): on each, rho is
    /// constant or the transfer of a linear v. A segment with both ends in the window (and
    /// no bands) crosses neither end: it is one piece, found without the two divisions that
    /// place the crossings (which would give 0 and 1). Without an opacity table (whose
    /// knots [`Transfer::for_each_piece`] splits at too).
    #[inline]
    fn pieces(&self, v0: f64, v1: f64) -> Pieces {
        debug_assert!(self.opacity.is_none(), "pieces at knots: for_each_piece");
        if self.band_count == 0 {
            let mut out = Few::<3>::new();
            for (s0, s1) in self.window_parts(v0, v1) {
                if s1 > s0 {
                    out.push(self.piece(v0, v1, s0, s1));
                }
            }
            return Pieces::Window(out);
        }
        self.banded_pieces(v0, v1)
    }

    /// [`Transfer::pieces`] with bands: every end (the window's and the bands') that v
    /// crosses inside the segment is a breakpoint. Kept out of line, so that the grey
    /// transfer's callers stay small.
    #[inline(never)]
    fn banded_pieces(&self, v0: f64, v1: f64) -> Pieces {
        let mut out = Few::<{ 3 + 2 * MAX_BANDS }>::new();
        let (cuts, count) = self.ends_crossed(v0, v1);
        let cuts = &cuts[..count];
        let mut s0 = 0.0;
        for &s in cuts.iter().chain(std::iter::once(&1.0)) {
            if s > s0 {
                out.push(self.piece(v0, v1, s0, s));
            }
            s0 = s0.max(s);
        }
        Pieces::Banded(out)
    }

    /// Where a segment from v0 to v1 crosses the window's and the bands' ends inside it, as
    /// fractions s in (0, 1), increasing: the first `count` of the array.
    #[inline]
    fn ends_crossed(&self, v0: f64, v1: f64) -> ([f64; 2 + 2 * MAX_BANDS], usize) {
        let mut cuts = [0.0f64; 2 + 2 * MAX_BANDS];
        let mut count = 0;
        if v0 != v1 {
            let ends = [self.lo, self.hi]
                .into_iter()
                .chain(self.bands().iter().flat_map(|b| [b.lo, b.hi]));
            for end in ends {
                let s = (end - v0) / (v1 - v0);
                if s > 0.0 && s < 1.0 {
                    cuts[count] = s;
                    count += 1;
                }
            }
        }
        cuts[..count].sort_by(f64::total_cmp);
        (cuts, count)
    }

    /// The three candidate parts [0, a], [a, b], [b, 1] of a segment cut where v crosses the
    /// window's ends (empty ones have b <= a).
    #[inline(always)]
    fn window_parts(&self, v0: f64, v1: f64) -> [(f64, f64); 3] {
        let (s_a, s_b) = if v0 == v1 {
            (1.0, 1.0)
        } else if self.in_window(v0) && self.in_window(v1) {
            (0.0, 1.0)
        } else {
            let s_of = |v: f64| ((v - v0) / (v1 - v0)).clamp(0.0, 1.0);
            let (a, b) = (s_of(self.lo), s_of(self.hi));
            (a.min(b), a.max(b))
        };
        [(0.0, s_a), (s_a, s_b), (s_b, 1.0)]
    }

    /// The piece [s0, s1] of a segment from v0 to v1 that crosses no end: its form of rho,
    /// from the value at its middle.
    #[inline(always)]
    fn piece(&self, v0: f64, v1: f64, s0: f64, s1: f64) -> DensityPiece {
        let v_at = |s: f64| v0 + s * (v1 - v0);
        let mid = v_at(0.5 * (s0 + s1));
        let kind = if mid < self.lo || !self.in_bands(mid) {
            PieceKind::Constant(0.0)
        } else if mid > self.hi || self.lo == self.hi {
            PieceKind::Constant(self.above_density())
        } else {
            // Clamp the ends onto the window so rounding at a breakpoint cannot leave it.
            self.inside_kind(
                v_at(s0).clamp(self.lo, self.hi),
                v_at(s1).clamp(self.lo, self.hi),
            )
        };
        DensityPiece { s0, s1, kind }
    }

    /// Calls `visit` with each piece of the segment in order (split at the window's ends,
    /// the bands' and an opacity table's bends), until it breaks. A segment with both ends
    /// in a proper window (lo < hi), the usual case inside the haze, is its one piece, made
    /// directly (the same piece `pieces` gives, without its three candidates; a step
    /// window's one value is a step, not a ramp); so is one on a straight run of a table.
    #[inline]
    pub fn for_each_piece(
        &self,
        v0: f64,
        v1: f64,
        mut visit: impl FnMut(DensityPiece) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let inside =
            self.band_count == 0 && self.lo < self.hi && self.in_window(v0) && self.in_window(v1);
        if let Some(opacity) = &self.opacity {
            // Both ends on one straight run of the table: the one piece the knots' path
            // would give.
            let one_run =
                || opacity.one_run(self.coordinate_inside(v0), self.coordinate_inside(v1));
            if !(inside && one_run()) {
                return self.knotted_pieces(v0, v1, visit);
            }
        }
        if inside {
            // v(s) = v0 + s (v1 - v0) at s = 0 and 1, clamped, as `pieces` computes them (at
            // s = 0 that is not v0 itself for v0 = -0.0).
            let v_at = |s: f64| (v0 + s * (v1 - v0)).clamp(self.lo, self.hi);
            return visit(DensityPiece {
                s0: 0.0,
                s1: 1.0,
                kind: self.inside_kind(v_at(0.0), v_at(1.0)),
            });
        }
        self.pieces(v0, v1).try_for_each(visit)
    }

    /// [`Transfer::for_each_piece`] with an opacity table: every end (the window's, the
    /// bands' and the table's inner knots) that v crosses inside the segment is a breakpoint,
    /// visited in the order the segment meets them. Out of line, as the banded pieces are.
    #[inline(never)]
    fn knotted_pieces(
        &self,
        v0: f64,
        v1: f64,
        mut visit: impl FnMut(DensityPiece) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let opacity = self
            .opacity
            .as_deref()
            .expect("called with an opacity table");
        let (ends, count) = self.ends_crossed(v0, v1);
        let ends = &ends[..count];
        // The knots crossed, as a range of the increasing knot values.
        let (first, last) = if v0 != v1 {
            let (a, b) = (v0.min(v1), v0.max(v1));
            (
                opacity.knot_values.partition_point(|&v| v <= a),
                opacity.knot_values.partition_point(|&v| v < b),
            )
        } else {
            (0, 0)
        };
        let knot_s = |i: usize| {
            // In the order the segment meets them: increasing v, or decreasing.
            let k = if v1 > v0 { first + i } else { last - 1 - i };
            ((opacity.knot_values[k] - v0) / (v1 - v0)).clamp(0.0, 1.0)
        };
        let knots = last - first;
        let (mut i, mut j) = (0, 0);
        let mut s0 = 0.0;
        loop {
            let next = match (ends.get(i), j < knots) {
                (Some(&e), true) if e <= knot_s(j) => {
                    i += 1;
                    e
                }
                (_, true) => {
                    j += 1;
                    knot_s(j - 1)
                }
                (Some(&e), false) => {
                    i += 1;
                    e
                }
                (None, false) => 1.0,
            };
            if next > s0 {
                visit(self.piece(v0, v1, s0, next))?;
            }
            s0 = s0.max(next);
            if s0 >= 1.0 {
                return ControlFlow::Continue(());
            }
        }
    }

    /// The form of rho along a piece inside the window where v goes from va to vb: on the
    /// linear scale by its end densities (found once for the piece's mean and inversion).
    #[inline]
    fn inside_kind(&self, va: f64, vb: f64) -> PieceKind {
        match self.scale {
            Scale::Linear => PieceKind::Linear {
                ra: self.inside(va),
                rb: self.inside(vb),
            },
            Scale::Log => {
                // rho = a + b u on the piece: u itself, or the table's line on its interval.
                let (a, b) = self.opacity.as_ref().map_or((0.0, 1.0), |o| {
                    o.affine(o.interval(self.coordinate_inside(0.5 * (va + vb))))
                });
                PieceKind::Log { va, vb, a, b }
            }
        }
    }

    /// The exact mean of rho(v(s)) over s in [0, 1] for v(s) = v0 + s (v1 - v0), so that the
    /// optical depth of a segment of length l is sigma_t * l * mean_density(v0, v1).
    pub fn mean_density(&self, v0: f64, v1: f64) -> f64 {
        if v0 == v1 {
            return self.density(v0);
        }
        if self.opacity.is_some() {
            let mut sum = 0.0;
            let _ = self.for_each_piece(v0, v1, |p| {
                sum += (p.s1 - p.s0) * p.mean_density(self);
                ControlFlow::Continue(())
            });
            return sum;
        }
        if self.band_count == 0 && self.in_window(v0) && self.in_window(v1) {
            // The one piece `pieces` gives, without its iterator: v from v0 to v(1).
            return self.mean_coordinate(v0, (v0 + (v1 - v0)).clamp(self.lo, self.hi));
        }
        if self.band_count == 0 {
            return self
                .window_parts(v0, v1)
                .into_iter()
                .filter(|(s0, s1)| s1 > s0)
                .map(|(s0, s1)| {
                    let p = self.piece(v0, v1, s0, s1);
                    (p.s1 - p.s0) * p.mean_density(self)
                })
                .sum();
        }
        self.banded_mean_density(v0, v1)
    }

    /// [`Transfer::mean_density`] with bands: the sum over the pieces (out of line).
    #[inline(never)]
    fn banded_mean_density(&self, v0: f64, v1: f64) -> f64 {
        self.banded_pieces(v0, v1)
            .map(|p| (p.s1 - p.s0) * p.mean_density(self))
            .sum()
    }

    /// Mean of the coordinate u over v linear from va to vb, both in the window (rho itself
    /// without an opacity table); on a log scale the mean of ln(v / lo) / ln(hi / lo),
    ///   (ln(va / lo) + M((vb - va) / va)) / ln(hi / lo),
    /// with M the mean of ln(1 + e) ([`ln_1p_and_mean`]).
    #[inline]
    fn mean_coordinate(&self, va: f64, vb: f64) -> f64 {
        match self.scale {
            Scale::Linear => 0.5 * (self.coordinate_inside(va) + self.coordinate_inside(vb)),
            Scale::Log => {
                let mean_ln = (va / self.lo).ln() + ln_1p_and_mean((vb - va) / va).1;
                (mean_ln / self.ln_ratio).clamp(0.0, 1.0)
            }
        }
    }
}

/// The pieces of one segment ([`Transfer::pieces`]), in order: at most three without bands,
/// one more than the window's and the bands' ends with them (only the list used is filled).
#[derive(Debug, Clone, Copy)]
#[expect(
    clippy::large_enum_variant,
    reason = "returned by value on the stack: only the variant made is written, and boxing would allocate per segment"
)]
enum Pieces {
    Window(Few<3>),
    Banded(Few<{ 3 + 2 * MAX_BANDS }>),
}

impl Iterator for Pieces {
    type Item = DensityPiece;
    #[inline]
    fn next(&mut self) -> Option<DensityPiece> {
        match self {
            Pieces::Window(few) => few.next(),
            Pieces::Banded(few) => few.next(),
        }
    }
}

/// Up to N pieces, handed out in order.
#[derive(Debug, Clone, Copy)]
struct Few<const N: usize> {
    items: [DensityPiece; N],
    len: usize,
    next: usize,
}

impl<const N: usize> Few<N> {
    fn new() -> Few<N> {
        Few {
            items: [DensityPiece {
                s0: 0.0,
                s1: 0.0,
                kind: PieceKind::Constant(0.0),
            }; N],
            len: 0,
            next: 0,
        }
    }
}

impl<const N: usize> Few<N> {
    #[inline]
    fn push(&mut self, piece: DensityPiece) {
        self.items[self.len] = piece;
        self.len += 1;
    }
}

impl<const N: usize> Iterator for Few<N> {
    type Item = DensityPiece;
    #[inline]
    fn next(&mut self) -> Option<DensityPiece> {
        (self.next < self.len).then(|| {
            self.next += 1;
            self.items[self.next - 1]
        })
    }
}

/// A part [s0, s1] of a segment (as fractions of it) with one form of rho.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DensityPiece {
    pub s0: f64,
    pub s1: f64,
    kind: PieceKind,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum PieceKind {
    Constant(f64),
    /// Inside a linear window: rho linear from ra to rb.
    Linear {
        ra: f64,
        rb: f64,
    },
    /// Inside a log window, v linear from va to vb: rho = a + b u (u itself without an
    /// opacity table, a = 0 and b = 1).
    Log {
        va: f64,
        vb: f64,
        a: f64,
        b: f64,
    },
}

impl DensityPiece {
    /// Mean of rho over the piece.
    #[inline]
    pub fn mean_density(&self, transfer: &Transfer) -> f64 {
        match self.kind {
            PieceKind::Constant(rho) => rho,
            PieceKind::Linear { ra, rb } => 0.5 * (ra + rb),
            PieceKind::Log { va, vb, a, b } => a + b * transfer.mean_coordinate(va, vb),
        }
    }

    /// The fraction s in [s0, s1] where the integral of rho from s0 reaches x (in units of
    /// rho times the segment fraction), for 0 <= x <= (s1 - s0) * mean_density.
    /// Constant rho: s0 + x / rho. Linear rho from ra to rb over the length D = s1 - s0:
    /// ra u + (rb - ra) u^2 / (2 D) = x, solved as u = 2x / (ra + sqrt(ra^2 + 2 (rb - ra) x / D))
    /// (no cancellation). Log scale, v = va (1 + k u) with k = (vb - va) / (va D) and
    /// rho = a + B (ln(va / lo) + ln(1 + k u)), B = b / ln(hi / lo): Newton's method on the
    /// exact integral F(u) = u (a + B (ln(va / lo) + M(k u))) - x, M(e) the mean of ln(1 + e')
    /// over [0, e] ([`ln_1p_and_mean`]), whose slope rho(u) shares M's one logarithm, from
    /// the root for rho linear between its ends. Every step stays inside a bracket of the
    /// root that it narrows (a step that would leave it halves the bracket instead); it ends
    /// when a step moves u by less than 1e-15 of the piece, when Newton's estimate of the
    /// next error, rho' step^2 / (2 rho), is below 5e-17 of it, or after 60 steps.
    #[inline]
    pub fn invert(&self, transfer: &Transfer, x: f64) -> f64 {
        let length = self.s1 - self.s0;
        if x <= 0.0 {
            return self.s0;
        }
        let u = match self.kind {
            PieceKind::Constant(rho) if rho > 0.0 => x / rho,
            PieceKind::Constant(_) => length,
            PieceKind::Linear { ra, rb } => {
                let root = (ra * ra + 2.0 * (rb - ra) * x / length).max(0.0).sqrt();
                if ra + root > 0.0 {
                    2.0 * x / (ra + root)
                } else {
                    length
                }
            }
            PieceKind::Log { va, vb, a, b } => {
                let scale = b / transfer.ln_ratio;
                let start = a + scale * (va / transfer.lo).ln();
                // v = va (1 + e_end u / D).
                let e_end = (vb - va) / va;
                let (mut lo, mut hi) = (0.0, length);
                let end = start + scale * ln_1p_and_mean(e_end).0;
                let root = (start * start + 2.0 * (end - start) * x / length)
                    .max(0.0)
                    .sqrt();
                let mut u = if start + root > 0.0 {
                    (2.0 * x / (start + root)).min(length)
                } else {
                    0.5 * length
                };
                for _ in 0..60 {
                    let (ln_1p, mean_ln_1p) = ln_1p_and_mean(e_end * (u / length));
                    let f = u * (start + scale * mean_ln_1p) - x;
                    if f == 0.0 {
                        break;
                    }
                    if f < 0.0 {
                        lo = u;
                    } else {
                        hi = u;
                    }
                    let slope = start + scale * ln_1p;
                    let newton = u - f / slope;
                    let converging = slope > 0.0 && newton > lo && newton < hi;
                    let next = if converging { newton } else { 0.5 * (lo + hi) };
                    let step = (next - u).abs();
                    u = next;
                    // Newton's next error, rho' step^2 / (2 rho), with rho' = B k / (1 + k u).
                    let curvature = (scale * e_end / (length + e_end * u)).abs();
                    if step <= 1e-15 * length
                        || (converging && curvature * step * step <= 1e-16 * length * slope)
                    {
                        break;
                    }
                }
                u
            }
        };
        self.s0 + u.clamp(0.0, length)
    }
}

/// ln(1 + e) and the mean of ln(1 + e') over e' from 0 to e >= -1,
///   M(e) = ((1 + e) ln(1 + e) - e) / e,
/// by its series sum_n (-1)^(n+1) e^n / (n (n + 1)) to e^8 where |e| < 1e-2 (the next term,
/// e^9/90, is below 3e-18 of M there), where the quotient would cancel; at e = -1 (and
/// below, which rounding can reach) its limit, (-inf, -1).
#[inline]
fn ln_1p_and_mean(e: f64) -> (f64, f64) {
    if e <= -1.0 {
        return (f64::NEG_INFINITY, -1.0);
    }
    let ln_1p = e.ln_1p();
    let mean = if e.abs() < 1e-2 {
        let tail = 1.0 / 42.0 - e * (1.0 / 56.0 - e / 72.0);
        e * (0.5
            - e * (1.0 / 6.0 - e * (1.0 / 12.0 - e * (1.0 / 20.0 - e * (1.0 / 30.0 - e * tail)))))
    } else {
        ((1.0 + e) * ln_1p - e) / e
    };
    (ln_1p, mean)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mean of ln v for v linear from a to b (a, b > 0), by a formula of its own (the tests'
    /// reference for [`ln_1p_and_mean`] and the log window's means):
    ///   (F(b) - F(a)) / (b - a),  F(v) = v ln v - v,
    /// written around the midpoint m = (a + b) / 2 with r = (b - a) / (2 m) in (-1, 1):
    ///   ln m + ((1 + r) ln(1 + r) - (1 - r) ln(1 - r)) / (2 r) - 1,
    /// whose only cancellation is in the last two terms, O(r^2) small next to ln m, so the
    /// absolute error is a few ulps of ln m for every r.
    fn mean_ln_linear(a: f64, b: f64) -> f64 {
        let m = 0.5 * (a + b);
        let r = (b - a) / (a + b);
        if r.abs() < 1e-4 {
            // Series: ln m - r^2/6 - r^4/20 (next term r^6/42 is below 1e-25).
            let r2 = r * r;
            return m.ln() - r2 / 6.0 - r2 * r2 / 20.0;
        }
        if r.abs() >= 1.0 {
            // One end is 0: the limit of the formula, ln(2m) - 1 (integrable log singularity).
            return (2.0 * m).ln() - 1.0;
        }
        m.ln() + ((1.0 + r) * r.ln_1p() - (1.0 - r) * (-r).ln_1p()) / (2.0 * r) - 1.0
    }

    /// Midpoint-rule mean of rho over a linear v, as an independent check.
    fn numeric_mean(t: &Transfer, v0: f64, v1: f64) -> f64 {
        let n = 200_000;
        (0..n)
            .map(|i| t.density(v0 + (i as f64 + 0.5) / n as f64 * (v1 - v0)))
            .sum::<f64>()
            / n as f64
    }

    /// Asserts that `t`'s mean density from v0 to v1 is [`numeric_mean`]'s within `tolerance`.
    fn assert_quadrature_mean(t: &Transfer, v0: f64, v1: f64, tolerance: f64) {
        let exact = t.mean_density(v0, v1);
        let numeric = numeric_mean(t, v0, v1);
        assert!(
            (exact - numeric).abs() < tolerance,
            "{:?} {v0} {v1}: {exact} vs {numeric}",
            t.opacity()
        );
    }

    /// `piece` (of the segment from v0 to v1) inverted at the fraction f of its integral,
    /// asserting that the exact mean of the sub-piece it ends gives that integral to 1e-9.
    fn inverted(t: &Transfer, v0: f64, v1: f64, piece: &DensityPiece, f: f64) -> f64 {
        let total = (piece.s1 - piece.s0) * piece.mean_density(t);
        let s = piece.invert(t, f * total);
        let v = |s: f64| v0 + s * (v1 - v0);
        let got = (s - piece.s0) * t.mean_density(v(piece.s0), v(s));
        assert!(
            (got - f * total).abs() < 1e-9,
            "{t:?} {v0} {v1} {f}: {got} vs {}",
            f * total
        );
        s
    }

    #[test]
    fn linear_mean_density_is_exact_across_both_window_ends() {
        let t = Transfer::new(1.0, 3.0, Scale::Linear, Outside::Clamp).unwrap();
        // v from 0 to 4: 1/4 below (0), 1/2 ramp (mean 1/2), 1/4 above (1).
        assert!((t.mean_density(0.0, 4.0) - 0.5).abs() < 1e-15);
        assert!((t.mean_density(4.0, 0.0) - 0.5).abs() < 1e-15);
        let cut = Transfer::new(1.0, 3.0, Scale::Linear, Outside::Cut).unwrap();
        assert!((cut.mean_density(0.0, 4.0) - 0.25).abs() < 1e-15);
        for (v0, v1) in [
            (1.5, 2.5),
            (-3.0, 2.0),
            (2.9, 7.0),
            (5.0, 6.0),
            (-1.0, -2.0),
        ] {
            assert_quadrature_mean(&t, v0, v1, 1e-6);
        }
    }

    /// A window of 20 decades crossed from end to end: going down, (vb - va) / va rounds to
    /// -1, where M takes its limit. The means stay finite and match quadrature, and the
    /// inversion lands inside its piece at the integral asked for.
    #[test]
    fn a_window_of_twenty_decades_is_crossed_without_nan() {
        let t = Transfer::new(1e-10, 1e10, Scale::Log, Outside::Clamp).unwrap();
        for (v0, v1) in [(1e10, 1e-10), (1e-10, 1e10), (1e10, 2e-10)] {
            assert_quadrature_mean(&t, v0, v1, 1e-5);
            for piece in t.pieces(v0, v1) {
                for f in [0.1, 0.5, 0.9] {
                    let s = inverted(&t, v0, v1, &piece, f);
                    assert!(s >= piece.s0 && s <= piece.s1, "{v0} {v1} {f}: {s}");
                }
            }
        }
    }

    #[test]
    fn log_mean_density_matches_quadrature() {
        let t = Transfer::new(0.01, 100.0, Scale::Log, Outside::Clamp).unwrap();
        for (v0, v1) in [
            (0.02, 50.0),
            (0.001, 1000.0),
            (3.0, 3.0000001),
            (5.0, 0.5),
            (0.0, 1.0),
        ] {
            assert_quadrature_mean(&t, v0, v1, 1e-6);
        }
    }

    /// M(e), the mean of ln(1 + e') over [0, e], against the mean of ln v over [1, 1 + e]
    /// by [`mean_ln_linear`] (another formula), across the series' switch at |e| = 1e-3 and
    /// from e near -1 to 1e8; and ln(1 + e) against libm.
    #[test]
    fn the_mean_of_ln_1p_matches_the_mean_of_ln() {
        let mut checked = 0;
        for magnitude in [
            1e-12, 1e-6, 3e-4, 1e-3, 9.99e-3, 1.001e-2, 0.03, 0.3, 0.9, 0.999_999,
        ] {
            for e in [magnitude, -magnitude] {
                let (ln_1p, mean) = ln_1p_and_mean(e);
                let want = mean_ln_linear(1.0, 1.0 + e);
                // mean_ln_linear's own error: a few ulps of its ln m, m = 1 + e/2 rounded.
                assert!(
                    (mean - want).abs() <= 2e-14 * want.abs() + 4e-16,
                    "{e}: {mean} vs {want}"
                );
                assert_eq!(ln_1p, e.ln_1p());
                checked += 1;
            }
        }
        for e in [2.0, 57.0, 1e4, 1e8] {
            let want = mean_ln_linear(1.0, 1.0 + e);
            assert!(
                (ln_1p_and_mean(e).1 - want).abs() <= 1e-13 * want.abs(),
                "{e}"
            );
            checked += 1;
        }
        assert_eq!(ln_1p_and_mean(0.0), (0.0, 0.0));
        // Its limit at -1, and below, where a rounded ratio can land.
        for e in [-1.0, -1.0 - f64::EPSILON] {
            assert_eq!(ln_1p_and_mean(e), (f64::NEG_INFINITY, -1.0));
        }
        assert_eq!(checked, 24);
    }

    #[test]
    fn mean_ln_is_stable_for_nearly_equal_ends() {
        // Reference: ln m - sum_j r^(2j) / (2j (2j + 1)), four terms, exact to r^10.
        for a in [1e-30f64, 1e-3, 1.0, 7.0, 1e30] {
            for rel in [0.0, 1e-12, 1e-6, 1e-4, 3e-4, 1e-3, 1e-2] {
                let b = a * (1.0 + rel);
                let (m, r) = (0.5 * (a + b), (b - a) / (a + b));
                let r2 = r * r;
                let want =
                    m.ln() - r2 / 6.0 - r2 * r2 / 20.0 - r2.powi(3) / 42.0 - r2.powi(4) / 72.0;
                let got = mean_ln_linear(a, b);
                assert!(
                    (got - want).abs() <= 1e-14 * want.abs().max(1.0),
                    "{a} {b}: {got} vs {want}"
                );
                // The window's own mean, on a window around both ends.
                let t = Transfer::new(0.5 * a, 2.0 * b, Scale::Log, Outside::Clamp).unwrap();
                let mean_ln = t.mean_coordinate(a, b) * t.ln_ratio + t.ln_lo;
                assert!(
                    (mean_ln - want).abs() <= 1e-14 * want.abs().max(1.0),
                    "{a} {b}: {mean_ln} vs {want}"
                );
            }
        }
    }

    #[test]
    fn inverting_a_piece_finds_the_fraction_of_a_given_integral() {
        for t in [
            Transfer::new(1.0, 3.0, Scale::Linear, Outside::Clamp).unwrap(),
            Transfer::new(0.5, 30.0, Scale::Log, Outside::Cut).unwrap(),
        ] {
            for (v0, v1) in [(0.0, 4.0), (2.5, 1.2), (40.0, 0.7), (2.0, 2.0)] {
                for piece in t.pieces(v0, v1) {
                    for f in [0.0, 0.3, 0.9, 1.0] {
                        inverted(&t, v0, v1, &piece, f);
                    }
                }
            }
        }
    }

    /// On log windows, Newton's inversion lands where 100 halvings of the bracket do, to
    /// 1e-12 of the piece, over random pieces: rising and falling, from the window's low end
    /// (density 0, where the slope vanishes) and from near its top, short and long.
    #[test]
    fn newton_on_a_log_piece_agrees_with_bisection() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(11);
        let t = Transfer::new(2.0, 60.0, Scale::Log, Outside::Cut).unwrap();
        let mut checked = 0;
        for _ in 0..20_000 {
            let v0 = if rng.random::<f64>() < 0.2 {
                2.0
            } else {
                rng.random_range(2.0..60.0)
            };
            let v1 = rng.random_range(2.0..60.0);
            for piece in t.pieces(v0, v1) {
                let PieceKind::Log { va, vb, .. } = piece.kind else {
                    continue;
                };
                let length = piece.s1 - piece.s0;
                let x = rng.random::<f64>() * length * piece.mean_density(&t);
                let (mut lo, mut hi) = (0.0, length);
                for _ in 0..100 {
                    let mid = 0.5 * (lo + hi);
                    let v_mid = va + (vb - va) * mid / length;
                    let u_mean = (mean_ln_linear(va, v_mid) - t.ln_lo) / t.ln_ratio;
                    if mid * u_mean < x {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let want = piece.s0 + 0.5 * (lo + hi);
                let got = piece.invert(&t, x);
                assert!(
                    (got - want).abs() <= 1e-12 * length,
                    "{va} {vb} x {x}: {got} vs {want}"
                );
                checked += 1;
            }
        }
        assert!(checked > 15_000, "{checked} log pieces");
    }

    /// The shortcut for a segment with both (distinct) ends in the window gives the sum over
    /// its pieces bit for bit, on linear and log windows (the README sample's 2..60 among
    /// them), ends on the window's edges included. (Other segments take that sum itself; a
    /// constant one takes rho(v), which on a log window may differ from the piece's mean in
    /// the last bit.)
    #[test]
    fn the_mean_density_inside_the_window_is_its_pieces_sum_bit_for_bit() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        let mut inside = 0;
        for t in [
            Transfer::new(1.0, 3.0, Scale::Linear, Outside::Clamp).unwrap(),
            Transfer::new(2.0, 60.0, Scale::Linear, Outside::Cut).unwrap(),
            Transfer::new(0.5, 30.0, Scale::Log, Outside::Clamp).unwrap(),
            Transfer::new(2.0, 60.0, Scale::Log, Outside::Cut).unwrap(),
        ] {
            let (lo, hi) = t.window();
            for _ in 0..20_000 {
                let mut value = || match rng.random_range(0..4) {
                    0 => lo,
                    1 => hi,
                    _ => rng.random_range(lo..hi),
                };
                let (v0, v1) = (value(), value());
                if v0 == v1 {
                    continue;
                }
                inside += 1;
                let sum: f64 = t
                    .pieces(v0, v1)
                    .map(|p| (p.s1 - p.s0) * p.mean_density(&t))
                    .sum();
                assert_eq!(t.mean_density(v0, v1).to_bits(), sum.to_bits(), "{v0} {v1}");
            }
        }
        assert!(inside > 65_000, "{inside}");
    }

    /// Visiting the pieces gives `pieces`' pieces bit for bit, in order, on every kind of
    /// window (a step, and one from lo = 0, among them) and for ends below, inside, on and
    /// above it, NaN and -0.0 included; a visitor that breaks sees no piece after.
    #[test]
    fn visiting_the_pieces_gives_the_pieces_bit_for_bit() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(9);
        let bits = |p: &DensityPiece| {
            let kind = match p.kind {
                PieceKind::Constant(rho) => (0, rho.to_bits(), 0),
                PieceKind::Linear { ra, rb } => (1, ra.to_bits(), rb.to_bits()),
                PieceKind::Log { va, vb, .. } => (2, va.to_bits(), vb.to_bits()),
            };
            (p.s0.to_bits(), p.s1.to_bits(), kind)
        };
        let (mut shortcut, mut split) = (0, 0);
        for t in [
            Transfer::new(1.0, 3.0, Scale::Linear, Outside::Clamp).unwrap(),
            Transfer::new(2.0, 60.0, Scale::Linear, Outside::Cut).unwrap(),
            Transfer::new(0.0, 1.0, Scale::Linear, Outside::Clamp).unwrap(),
            Transfer::new(0.5, 30.0, Scale::Log, Outside::Clamp).unwrap(),
            Transfer::new(2.0, 2.0, Scale::Linear, Outside::Cut).unwrap(),
        ] {
            let (lo, hi) = t.window();
            for _ in 0..20_000 {
                let mut value = || match rng.random_range(0..9) {
                    0 => lo,
                    1 => hi,
                    2 => f64::NAN,
                    // -0.0 on the window's edge where lo = 0, below it elsewhere.
                    8 => -0.0,
                    3 => lo - rng.random::<f64>(),
                    4 => hi + rng.random::<f64>(),
                    _ => lo + (hi - lo) * rng.random::<f64>(),
                };
                let (v0, v1) = (value(), value());
                let expected: Vec<_> = t.pieces(v0, v1).map(|p| bits(&p)).collect();
                let mut visited = Vec::new();
                let flow = t.for_each_piece(v0, v1, |p| {
                    visited.push(bits(&p));
                    ControlFlow::Continue(())
                });
                assert!(flow.is_continue());
                assert_eq!(visited, expected, "{v0} {v1}");
                if lo < hi && t.in_window(v0) && t.in_window(v1) {
                    shortcut += 1;
                } else if expected.len() > 1 {
                    split += 1;
                }
                let mut seen = 0;
                let flow = t.for_each_piece(v0, v1, |_| {
                    seen += 1;
                    ControlFlow::Break(())
                });
                assert_eq!(flow.is_break(), !expected.is_empty());
                assert_eq!(seen, usize::from(!expected.is_empty()));
            }
        }
        assert!(shortcut > 10_000 && split > 10_000, "{shortcut} {split}");
    }

    /// Transfers with opacity tables: a ramp down, a bump, and PyVista's 'foreground' (0
    /// then 1), on linear and log windows, with and without bands, clamping and cutting.
    fn opacity_transfers() -> Vec<Transfer> {
        let tables: [&[f64]; 3] = [
            &[1.0, 0.0],
            &[0.0, 0.2, 1.0, 0.1, 0.6],
            &[0.0, 1.0, 1.0, 1.0],
        ];
        let mut out = Vec::new();
        for table in tables {
            for (lo, hi, scale) in [(1.0, 3.0, Scale::Linear), (0.05, 20.0, Scale::Log)] {
                for above in [Outside::Clamp, Outside::Cut] {
                    let t = Transfer::new(lo, hi, scale, above).unwrap();
                    out.push(t.clone().with_opacity(table).unwrap());
                    let band = Band {
                        lo: 1.2,
                        hi: 2.5,
                        colour: None,
                    };
                    out.push(t.with_bands(&[band]).unwrap().with_opacity(table).unwrap());
                }
            }
        }
        out
    }

    /// With an opacity table, optical depths stay exact: the mean density of a segment is
    /// the midpoint rule's over the density itself, and the pieces visited lie each on one
    /// knot interval (rho on a linear window is then the line through its ends).
    #[test]
    fn opacity_tables_keep_optical_depths_exact() {
        for t in opacity_transfers() {
            for (v0, v1) in [
                (0.0, 4.0),
                (2.9, 1.1),
                (1.5, 1.6),
                (25.0, 0.01),
                (0.3, 12.0),
            ] {
                assert_quadrature_mean(&t, v0, v1, 2e-5);
                let mut covered = 0.0;
                let _ = t.for_each_piece(v0, v1, |p| {
                    covered += p.s1 - p.s0;
                    let v = |s: f64| v0 + s * (v1 - v0);
                    let mid = t.density(v(0.5 * (p.s0 + p.s1)));
                    if t.scale() == Scale::Linear {
                        let line = 0.5 * (t.density(v(p.s0 + 1e-12)) + t.density(v(p.s1 - 1e-12)));
                        assert!((mid - line).abs() < 1e-9, "{v0} {v1}: a piece over a knot");
                    }
                    ControlFlow::Continue(())
                });
                assert!((covered - 1.0).abs() < 1e-12);
            }
        }
    }

    /// The identity table [0, 1] is the transfer without a table; a table changes the
    /// density inside the window and above it (f(1)), never the colour's coordinate.
    #[test]
    fn an_opacity_table_scales_the_density_by_the_coordinate() {
        for (lo, hi, scale) in [(1.0, 3.0, Scale::Linear), (0.05, 20.0, Scale::Log)] {
            let plain = Transfer::new(lo, hi, scale, Outside::Clamp).unwrap();
            let identity = plain.clone().with_opacity(&[0.0, 1.0]).unwrap();
            let reversed = plain.clone().with_opacity(&[1.0, 0.25]).unwrap();
            for (v0, v1) in [(0.5, 2.5), (1.2, 1.3), (30.0, 0.01)] {
                let (a, b) = (plain.mean_density(v0, v1), identity.mean_density(v0, v1));
                assert!((a - b).abs() < 1e-14, "{v0} {v1}: {a} vs {b}");
            }
            let mid = match scale {
                Scale::Linear => 2.0,
                Scale::Log => 1.0,
            };
            assert!((reversed.density(mid) - 0.625).abs() < 1e-12);
            assert_eq!(reversed.density(100.0), 0.25);
            assert_eq!(reversed.density(lo), 1.0);
            assert_eq!(reversed.coordinate(mid), plain.coordinate(mid));
            // Values all at lo are haze where the table is not 0 there.
            assert!(plain.is_empty_over(&[lo, lo]));
            assert!(!reversed.is_empty_over(&[lo, lo]));
        }
        let t = Transfer::new(1.0, 3.0, Scale::Linear, Outside::Clamp).unwrap();
        assert!(t.clone().with_opacity(&[0.5]).is_err());
        assert!(t.clone().with_opacity(&[0.0, 1.5]).is_err());
        assert!(t.with_opacity(&vec![0.5; MAX_OPACITY_KNOTS + 1]).is_err());
    }

    /// Inverting the pieces of a table's transfer finds the fraction of their integral, as
    /// without a table.
    #[test]
    fn inverting_an_opacity_piece_finds_the_fraction_of_its_integral() {
        for t in opacity_transfers() {
            for (v0, v1) in [(0.0, 4.0), (2.5, 1.2), (40.0, 0.07)] {
                let _ = t.for_each_piece(v0, v1, |piece| {
                    for f in [0.0, 0.3, 0.9, 1.0] {
                        inverted(&t, v0, v1, &piece, f);
                    }
                    ControlFlow::Continue(())
                });
            }
        }
    }

    #[test]
    fn a_window_with_lo_equal_hi_is_a_step() {
        let t = Transfer::new(2.0, 2.0, Scale::Linear, Outside::Clamp).unwrap();
        assert_eq!(t.density(1.9), 0.0);
        assert_eq!(t.density(2.0), 1.0);
        assert!((t.mean_density(1.0, 3.0) - 0.5).abs() < 1e-15);
        let cut = Transfer::new(2.0, 2.0, Scale::Linear, Outside::Cut).unwrap();
        assert_eq!(cut.mean_density(1.0, 3.0), 0.0);
    }

    #[test]
    fn bad_windows_are_refused() {
        assert!(Transfer::new(2.0, 1.0, Scale::Linear, Outside::Clamp).is_err());
        assert!(Transfer::new(0.0, 1.0, Scale::Log, Outside::Clamp).is_err());
        assert!(Transfer::new(f64::NAN, 1.0, Scale::Linear, Outside::Clamp).is_err());
    }
}

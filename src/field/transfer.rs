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

use std::ops::ControlFlow;
use std::sync::Arc;

use crate::colour::Rgb;
use crate::colour::map::ColourTable;

/// The most bands a transfer takes.
pub const MAX_BANDS: usize = 8;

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
    /// ln lo and ln(hi / lo) of a log window (0 for a linear one), found once: the compiler
    /// may evaluate a pure call ahead of the branch that needs it, so computing them in
    /// [`Transfer::mean_inside`] cost two logarithms per segment on every scale.
    ln_lo: f64,
    ln_ratio: f64,
    /// The bands, the first `band_count` of `bands` (none: every value in the window is haze).
    bands: [Band; MAX_BANDS],
    band_count: usize,
    tint: Tint,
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
        })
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
            self.inside(v)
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
        for p in self.banded_pieces(v0, v1) {
            let w = (p.s1 - p.s0) * p.mean_density(self);
            if w > 0.0 {
                let mid = 0.5 * (p.s0 + p.s1);
                sum += w * self.colour(v0 + mid * (v1 - v0));
                weight += w;
            }
        }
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
        outside_bands
            || max < lo
            || (lo < hi && max <= lo)
            || (self.above == Outside::Cut && min > hi)
    }

    #[inline]
    fn above_density(&self) -> f64 {
        match self.above {
            Outside::Clamp => 1.0,
            Outside::Cut => 0.0,
        }
    }

    /// rho(v) for a value inside the window (lo <= v <= hi, lo < hi).
    #[inline]
    fn inside(&self, v: f64) -> f64 {
        let rho = match self.scale {
            Scale::Linear => (v - self.lo) / (self.hi - self.lo),
            Scale::Log => (v / self.lo).ln() / self.ln_ratio,
        };
        rho.clamp(0.0, 1.0)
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
    /// place the crossings (which would give 0 and 1).
    #[inline]
    pub fn pieces(&self, v0: f64, v1: f64) -> Pieces {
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
        let cuts = &mut cuts[..count];
        cuts.sort_by(f64::total_cmp);
        let mut s0 = 0.0;
        for &s in cuts.iter().chain(std::iter::once(&1.0)) {
            if s > s0 {
                out.push(self.piece(v0, v1, s0, s));
            }
            s0 = s0.max(s);
        }
        Pieces::Banded(out)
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

    /// Calls `visit` with each piece of the segment ([`Transfer::pieces`]) in order, until
    /// it breaks. A segment with both ends in a proper window (lo < hi), the usual case
    /// inside the haze, is its one piece, made directly (the same piece `pieces` gives,
    /// without its three candidates; a step window's one value is a step, not a ramp).
    #[inline]
    pub fn for_each_piece(
        &self,
        v0: f64,
        v1: f64,
        mut visit: impl FnMut(DensityPiece) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        if self.band_count == 0 && self.lo < self.hi && self.in_window(v0) && self.in_window(v1) {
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

    /// The form of rho along a piece inside the window where v goes from va to vb: on the
    /// linear scale by its end densities (found once for the piece's mean and inversion).
    #[inline]
    fn inside_kind(&self, va: f64, vb: f64) -> PieceKind {
        match self.scale {
            Scale::Linear => PieceKind::Linear {
                ra: self.inside(va),
                rb: self.inside(vb),
            },
            Scale::Log => PieceKind::Log { va, vb },
        }
    }

    /// The exact mean of rho(v(s)) over s in [0, 1] for v(s) = v0 + s (v1 - v0), so that the
    /// optical depth of a segment of length l is sigma_t * l * mean_density(v0, v1).
    pub fn mean_density(&self, v0: f64, v1: f64) -> f64 {
        if v0 == v1 {
            return self.density(v0);
        }
        if self.band_count == 0 && self.in_window(v0) && self.in_window(v1) {
            // The one piece `pieces` gives, without its iterator: v from v0 to v(1).
            return self.mean_inside(v0, (v0 + (v1 - v0)).clamp(self.lo, self.hi));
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

    /// Mean of rho over v linear from va to vb, both in the window.
    #[inline]
    fn mean_inside(&self, va: f64, vb: f64) -> f64 {
        match self.scale {
            Scale::Linear => 0.5 * (self.inside(va) + self.inside(vb)),
            Scale::Log => {
                let mean_ln = mean_ln_linear(va, vb);
                ((mean_ln - self.ln_lo) / self.ln_ratio).clamp(0.0, 1.0)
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
pub enum Pieces {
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
pub struct Few<const N: usize> {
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
    /// Inside a log window, v linear from va to vb.
    Log {
        va: f64,
        vb: f64,
    },
}

impl DensityPiece {
    /// Mean of rho over the piece.
    #[inline]
    pub fn mean_density(&self, transfer: &Transfer) -> f64 {
        match self.kind {
            PieceKind::Constant(rho) => rho,
            PieceKind::Linear { ra, rb } => 0.5 * (ra + rb),
            PieceKind::Log { va, vb } => transfer.mean_inside(va, vb),
        }
    }

    /// The fraction s in [s0, s1] where the integral of rho from s0 reaches x (in units of
    /// rho times the segment fraction), for 0 <= x <= (s1 - s0) * mean_density.
    /// Constant rho: s0 + x / rho. Linear rho from ra to rb over the length D = s1 - s0:
    /// ra u + (rb - ra) u^2 / (2 D) = x, solved as u = 2x / (ra + sqrt(ra^2 + 2 (rb - ra) x / D))
    /// (no cancellation). Log scale: Newton's method on the exact integral
    /// F(u) = u mean(rho over [0, u]) - x, whose slope is rho(v(u)), kept inside a bracket of
    /// the root that every step narrows (a step that would leave it halves the bracket
    /// instead); it ends when a step moves u by less than 1e-15 of the piece, or after 60
    /// steps. From the guess of a constant density it takes a handful of steps.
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
            PieceKind::Log { va, vb } => {
                let v_at = |u: f64| va + (vb - va) * u / length;
                let (mut lo, mut hi) = (0.0, length);
                let mean = transfer.mean_inside(va, vb);
                let mut u = if mean > 0.0 {
                    (x / mean).min(length)
                } else {
                    0.5 * length
                };
                for _ in 0..60 {
                    let f = u * transfer.mean_inside(va, v_at(u)) - x;
                    if f == 0.0 {
                        break;
                    }
                    if f < 0.0 {
                        lo = u;
                    } else {
                        hi = u;
                    }
                    let slope = transfer.inside(v_at(u));
                    let newton = u - f / slope;
                    let next = if slope > 0.0 && newton > lo && newton < hi {
                        newton
                    } else {
                        0.5 * (lo + hi)
                    };
                    let step = (next - u).abs();
                    u = next;
                    if step <= 1e-15 * length {
                        break;
                    }
                }
                u
            }
        };
        self.s0 + u.clamp(0.0, length)
    }
}

/// Mean of ln v for v linear from a to b (a, b > 0):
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Midpoint-rule mean of rho over a linear v, as an independent check.
    fn numeric_mean(t: &Transfer, v0: f64, v1: f64) -> f64 {
        let n = 200_000;
        (0..n)
            .map(|i| t.density(v0 + (i as f64 + 0.5) / n as f64 * (v1 - v0)))
            .sum::<f64>()
            / n as f64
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
            let exact = t.mean_density(v0, v1);
            assert!((exact - numeric_mean(&t, v0, v1)).abs() < 1e-6, "{v0} {v1}");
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
            let exact = t.mean_density(v0, v1);
            let numeric = numeric_mean(&t, v0, v1);
            assert!(
                (exact - numeric).abs() < 1e-6,
                "{v0} {v1}: {exact} vs {numeric}"
            );
        }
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
                    let total = (piece.s1 - piece.s0) * piece.mean_density(&t);
                    for f in [0.0, 0.3, 0.9, 1.0] {
                        let s = piece.invert(&t, f * total);
                        // The integral from s0 to s, by the exact mean of the sub-piece.
                        let v = |s: f64| v0 + s * (v1 - v0);
                        let got = (s - piece.s0) * t.mean_density(v(piece.s0), v(s));
                        assert!(
                            (got - f * total).abs() < 1e-9,
                            "{t:?} {v0} {v1} {f}: {got} vs {}",
                            f * total
                        );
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
                let PieceKind::Log { va, vb } = piece.kind else {
                    continue;
                };
                let length = piece.s1 - piece.s0;
                let x = rng.random::<f64>() * length * piece.mean_density(&t);
                let (mut lo, mut hi) = (0.0, length);
                for _ in 0..100 {
                    let mid = 0.5 * (lo + hi);
                    let v_mid = va + (vb - va) * mid / length;
                    if mid * t.mean_inside(va, v_mid) < x {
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
                PieceKind::Log { va, vb } => (2, va.to_bits(), vb.to_bits()),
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

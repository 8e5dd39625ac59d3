//! A value that is a cubic along a ray, walked as linear pieces through points of it.
//!
//! With f(s), s in [0, 1], the cubic through the values at s = 0, 1/3, 2/3, 1, linear
//! interpolation between n equal pieces is off by at most
//!   |f - f_lin| <= max |f''| / (8 n^2),
//! and f'' is linear in s, so its maximum is at an end. n is the least count that keeps
//! this within the tolerance (at most [`MAX_PIECES`]); a value linear along the ray has
//! f'' = 0 and is walked exactly, in one piece. Where the value is a polynomial of degree at
//! most 3 in s (trilinear in a box, quadratic in a straight tetra), the cubic is the value
//! itself and the bound holds; elsewhere the cubic through four of its points estimates it.

use std::ops::ControlFlow;

use crate::accel::Segment;

/// Most linear pieces per cell crossing. The tolerance holds up to |f''| = 8 * 256^2 times
/// it, that is about 52 times the window for the default tolerance: a cell whose cubic bends
/// more than that is walked in 256 pieces, off by |f''| / (8 * 256^2).
pub const MAX_PIECES: usize = 256;

/// Error allowed in the value, relative to the transfer window (or the data range, if
/// wider).
pub const VALUE_TOLERANCE: f64 = 1e-4;

/// The allowed error for a transfer window [lo, hi] and a data range: [`VALUE_TOLERANCE`]
/// of the wider of the two.
pub fn tolerance(window: (f64, f64), range: (f64, f64)) -> f64 {
    let width = (window.1 - window.0).abs().max(range.1 - range.0);
    VALUE_TOLERANCE * width.max(f64::MIN_POSITIVE)
}

/// Visits the linear pieces over t in [t0, t1] of a value that is `f[i]` at
/// t0 + i / 3 (t1 - t0), until `visit` breaks. The span crosses `cells` in order: cell
/// `cells[k].0` up to t = `cells[k].1`, the last up to t1; a piece that spans a cell boundary
/// is cut there (at the cubic's value), so each piece lies in one cell.
pub fn visit_cubic_pieces(
    t0: f64,
    cells: &[(u32, f64)],
    f: [f64; 4],
    tolerance: f64,
    visit: &mut dyn FnMut(&Segment) -> ControlFlow<()>,
) -> ControlFlow<()> {
    let Some(&(_, t1)) = cells.last() else {
        return ControlFlow::Continue(());
    };
    if !(t0.is_finite() && t1.is_finite()) {
        return ControlFlow::Continue(());
    }
    // f(s) = c0 + c1 s + c2 s^2 + c3 s^3 through the four points.
    let c3 = 4.5 * (f[3] - 3.0 * f[2] + 3.0 * f[1] - f[0]);
    let c2 = 4.5 * (f[2] - 2.0 * f[1] + f[0]) - c3;
    let c1 = f[3] - f[0] - c2 - c3;
    let curvature = (2.0 * c2).abs().max((2.0 * c2 + 6.0 * c3).abs());
    let pieces = ((curvature / (8.0 * tolerance)).sqrt().ceil() as usize).clamp(1, MAX_PIECES);
    let length = t1 - t0;
    let cubic = |s: f64| f[0] + s * (c1 + s * (c2 + s * c3));
    let (mut t_in, mut v_in) = (t0, f[0]);
    let (mut piece, mut cell) = (1, 0);
    while cell < cells.len() {
        let s = piece as f64 / pieces as f64;
        let grid = if piece < pieces { t0 + s * length } else { t1 };
        let (tet, cut) = cells[cell];
        let (t_out, v_out) = if grid >= t1 && cut >= t1 {
            (t1, f[3])
        } else if grid <= cut {
            (grid, cubic(s))
        } else {
            (cut, cubic((cut - t0) / length))
        };
        if t_out > t_in {
            visit(&Segment {
                tet,
                t_in,
                t_out,
                v_in,
                v_out,
                corners: None,
            })?;
        }
        if grid <= cut {
            piece += 1;
        }
        if cut <= grid {
            cell += 1;
        }
        (t_in, v_in) = (t_out, v_out);
    }
    ControlFlow::Continue(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pieces of a cubic are contiguous, end where it ends, and stay within the
    /// tolerance of it at every point; a linear value is one piece.
    #[test]
    fn pieces_follow_a_cubic_within_the_tolerance() {
        let cubic = |s: f64| 0.3 + 2.0 * s - 5.0 * s * s + 4.0 * s * s * s;
        let (t0, t1) = (2.0, 5.0);
        let f = [0.0, 1.0, 2.0, 3.0].map(|i| cubic(i / 3.0));
        for tolerance in [1e-2, 1e-3, 1e-4] {
            let mut pieces = Vec::new();
            let _ = visit_cubic_pieces(t0, &[(7, t1)], f, tolerance, &mut |s| {
                pieces.push(*s);
                ControlFlow::Continue(())
            });
            assert!(pieces.len() > 1 && pieces.len() <= MAX_PIECES);
            assert_eq!((pieces[0].t_in, pieces.last().unwrap().t_out), (t0, t1));
            for pair in pieces.windows(2) {
                assert_eq!(pair[0].t_out, pair[1].t_in);
                assert_eq!(pair[0].v_out, pair[1].v_in);
            }
            let mut worst: f64 = 0.0;
            for piece in &pieces {
                assert_eq!(piece.tet, 7);
                for k in 0..=20 {
                    let t = piece.t_in + f64::from(k) / 20.0 * (piece.t_out - piece.t_in);
                    worst = worst.max((piece.value_at(t) - cubic((t - t0) / (t1 - t0))).abs());
                }
            }
            assert!(worst <= tolerance, "{worst} > {tolerance}");
            assert!(worst > 0.1 * tolerance, "{worst}: more pieces than needed");
        }
        // Across three cells: every piece in its cell's range, cut at the cells' ends.
        let cells = [(1, 2.7), (2, 2.71), (3, t1)];
        let mut pieces = Vec::new();
        let _ = visit_cubic_pieces(t0, &cells, f, 1e-3, &mut |s| {
            pieces.push(*s);
            ControlFlow::Continue(())
        });
        for pair in pieces.windows(2) {
            assert_eq!(pair[0].t_out, pair[1].t_in);
        }
        for piece in &pieces {
            let k = cells.iter().position(|c| c.0 == piece.tet).unwrap();
            let start = if k == 0 { t0 } else { cells[k - 1].1 };
            assert!(
                piece.t_in >= start && piece.t_out <= cells[k].1,
                "{piece:?}"
            );
            let mid = 0.5 * (piece.t_in + piece.t_out);
            assert!((piece.value_at(mid) - cubic((mid - t0) / (t1 - t0))).abs() <= 1e-3);
        }
        for (k, &(tet, end)) in cells.iter().enumerate() {
            assert!(
                pieces.iter().any(|p| p.tet == tet && p.t_out == end),
                "cell {k}"
            );
        }
        let mut count = 0;
        let _ = visit_cubic_pieces(t0, &[(0, t1)], [1.0, 2.0, 3.0, 4.0], 1e-9, &mut |_| {
            count += 1;
            ControlFlow::Continue(())
        });
        assert_eq!(count, 1);
    }
}

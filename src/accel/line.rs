//! Which side of each mesh edge a ray's line passes: the one predicate behind the ray walk
//! and the boundary entry test.
//!
//! The line L through o and q (q - o a power of two times the ray's direction, see [`Line`])
//! crosses triangle (a, b, c) exactly when the Plücker sides P(a -> b), P(b -> c), P(c -> a)
//! (see [`line_edge_side`]) all have one sign:
//! positive when L travels along the normal that (a, b, c) define by the right-hand rule
//! (for a face listed counter-clockwise from outside: L leaves the tet), negative when it
//! travels against it (L enters). The crossing point has barycentric weights
//!   (w_a, w_b, w_c) proportional to (P(b -> c), P(c -> a), P(a -> b)).
//!
//! An edge's side is exactly antisymmetric: where the floating-point filters decide its
//! sign, the determinant they compute for b -> a is bit for bit the negation of the one for
//! a -> b; where they cannot, the exact predicate is evaluated for the edge's canonical
//! direction (lower node index first) and negated for the other. Two tets that share a face
//! therefore see bit-identical sides for it: a ray can never slip between them.
//!
//! Ties (L meets an edge's line exactly: rays through vertices, along edges, in faces) are
//! broken by simulation of simplicity: L is translated by the infinitesimal
//! delta = (eps, eps^2, eps^3), which changes the side of edge (a, b) to
//!   P + delta . ((a - b) x (q - o)),
//! so a zero P takes the sign of the first non-zero component x, y, z of (a - b) x (q - o),
//! evaluated exactly ([`translated_side_sign`]: rounded, an edge one ulp off the line's
//! direction could look parallel to it, and the walk then found no exit). That vector
//! vanishes only for edges parallel to the line, which the translated line never crosses (it
//! is parallel to them); such an edge keeps side 0 and no face containing it is ever crossed.
//! Because the translated line is a real line, every tet it enters it leaves through exactly
//! one other face, so the walk is consistent with a line, never loops and never skips a tet.

use glam::DVec3;

use crate::geometry::{
    Bounds, length_of, line_edge_side, orient3d_semi_static, orient3d_static_bound, power_of_two,
    rescaling_exponent, translated_side_sign,
};

/// The side of one directed edge: its exact sign after tie-breaking, and the f64 value of P
/// (zero for ties) that serves as an unnormalised barycentric weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Side {
    pub sign: i8,
    pub value: f64,
}

impl Side {
    /// The side of an edge the line meets (a placeholder where no edge is meant).
    pub const TIE: Side = Side {
        sign: 0,
        value: 0.0,
    };

    #[inline]
    pub fn reversed(self) -> Side {
        Side {
            sign: -self.sign,
            value: -self.value,
        }
    }
}

/// A mesh node as a line's predicates see it: its index (which orders the edge), its
/// position, and p - o, rounded as the predicate rounds it, so each node's difference is
/// computed once per line however many edges it is on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LinePoint {
    pub node: u32,
    pub position: DVec3,
    pub relative: DVec3,
}

/// A ray's supporting line, with the point q that fixes it for the predicates.
///
/// q is o + 2^e d, the direction scaled by the power of two that brings its largest
/// component to within a factor 2 of the size of the coordinates the line meets (the
/// larger of |o| and the box's reach from o). The line is then the same, bit for bit, for
/// d and for d scaled by any power of two, and neither a short direction (where o + d
/// would round to o, or keep few of d's bits) nor a long one (whose squares overflow)
/// loses it. Every parameter the line gives is in the ray's own units (o + t d), converted
/// without rounding as long as the components of 2^e d and the parameters stay normal
/// numbers. The price is that the sides scale as m^2 times the coordinates' size instead of
/// m^2 |d|: the predicates stay in range for coordinates up to about 1e100 (products of
/// three coordinate differences).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Line {
    pub origin: DVec3,
    /// The ray's direction d (parameters are in its units).
    pub direction: DVec3,
    /// 2^e d: the direction the line's projections and q use.
    axis: DVec3,
    /// 2^e.
    axis_scale: f64,
    q: DVec3,
    /// q - o as rounded: the direction the predicates' floating-point filters see (their
    /// bounds cover that rounding; the exact stages take o and q themselves).
    q_minus_o: DVec3,
    /// |2^e d|^2, and 2^e / |2^e d|^2 where that is a normal number (0 where it is not):
    /// see [`Line::param`].
    axis_length_squared: f64,
    param_factor: f64,
    /// The semi-static filter of every side of an edge between points in `bounds` (see
    /// [`Line::new`]).
    static_bound: f64,
}

impl Line {
    /// The line through `origin` along `direction`, for the sides of edges whose points lie
    /// in `bounds` (a mesh's nodes): every p - o of such a point, rounded, is at most m
    /// componentwise, m the largest |corner - o| of the box (rounding is monotone), so
    /// [`orient3d_static_bound`] of m and q - o bounds the filter of every side, and a side
    /// whose |P| exceeds it skips the permanent (same sign and bits).
    pub fn new(origin: DVec3, direction: DVec3, bounds: &Bounds) -> Line {
        let m = (bounds.min - origin)
            .abs()
            .max((bounds.max - origin).abs())
            .max_element();
        let coordinates = origin.abs().max_element().max(m);
        let axis_scale = power_of_two(rescaling_exponent(
            direction.abs().max_element(),
            coordinates,
            0,
        ));
        let axis = direction * axis_scale;
        let q = origin + axis;
        let q_minus_o = q - origin;
        let axis_length_squared = axis.length_squared();
        let param_factor = axis_scale / axis_length_squared;
        Line {
            origin,
            direction,
            axis,
            axis_scale,
            q,
            q_minus_o,
            axis_length_squared,
            param_factor: if param_factor.is_normal() {
                param_factor
            } else {
                0.0
            },
            static_bound: orient3d_static_bound(m, q_minus_o),
        }
    }

    /// |d|, the length the ray travels per unit of its parameter.
    pub fn speed(&self) -> f64 {
        length_of(self.direction)
    }

    /// A node as the predicates of this line see it (see [`LinePoint`]).
    #[inline(always)]
    pub fn point(&self, node: u32, position: DVec3) -> LinePoint {
        LinePoint {
            node,
            position,
            relative: position - self.origin,
        }
    }

    /// The side of the directed edge between nodes `from` and `to` at positions `a`, `b`.
    #[cfg(test)]
    pub fn side(&self, from: u32, a: DVec3, to: u32, b: DVec3) -> Side {
        self.side_of(&self.point(from, a), &self.point(to, b))
    }

    /// The side of the directed edge from `from` to `to`:
    ///   P(from -> to) = det[from - o; to - o; q - o], its sign exact.
    ///
    /// Where the filters decide, P is computed for the edge as directed: the first stage's
    /// determinant is exactly antisymmetric in the edge's two points (swapping them swaps its
    /// first two terms and negates each of its products' differences, all exactly), and so
    /// are the filters' bounds, so this is bit for bit the negated side of the canonical
    /// direction and needs no ordering of the nodes. Only the exact predicate, for the rare
    /// sides the filters cannot decide, is evaluated for the canonical direction
    /// ([`Line::exact_side`]).
    #[inline(always)]
    pub fn side_of(&self, from: &LinePoint, to: &LinePoint) -> Side {
        match orient3d_semi_static(
            from.relative,
            to.relative,
            self.q_minus_o,
            self.static_bound,
        ) {
            Some(value) => Side {
                sign: i8::from(value > 0.0) - i8::from(value < 0.0),
                value,
            },
            None => self.exact_side(from, to),
        }
    }

    /// [`Line::side_of`] where the filters cannot decide: the adaptive predicate for the
    /// edge's canonical direction (lower node first), negated for the other.
    #[cold]
    #[inline(never)]
    fn exact_side(&self, from: &LinePoint, to: &LinePoint) -> Side {
        if from.node > to.node {
            self.canonical_side(to, from).reversed()
        } else {
            self.canonical_side(from, to)
        }
    }

    /// The side of the edge a -> b, a the node of lower index (or the same node), by the
    /// exact predicate; a tie (P = 0) takes its sign from the perturbation.
    fn canonical_side(&self, a: &LinePoint, b: &LinePoint) -> Side {
        let value = line_edge_side(self.origin, self.q, a.position, b.position);
        let mut sign = i8::from(value > 0.0) - i8::from(value < 0.0);
        if sign == 0 {
            sign = translated_side_sign(self.origin, self.q, a.position, b.position);
        }
        Side { sign, value }
    }

    /// A point's projection on the line's axis, (p - o) . 2^e d.
    #[inline(always)]
    pub fn projection(&self, point: &LinePoint) -> f64 {
        point.relative.dot(self.axis)
    }

    /// The parameter t of the point of weights w (those of a crossing, summing to 1) on
    /// the line, from the points' p - o so that far-away meshes keep precision:
    ///   t = sum w_i (p_i - o) . d / |d|^2
    /// (the boundary's entries, which the walk then starts at its gate's own crossing).
    #[inline]
    pub fn param_of(&self, weights: [f64; 3], points: [&LinePoint; 3]) -> f64 {
        let along: f64 = (0..3)
            .map(|i| weights[i] * self.projection(points[i]))
            .sum();
        self.param(along)
    }

    /// The parameter of the point whose [`Line::projection`] is `along`:
    ///   t = along 2^e / |2^e d|^2 (= (p - o) . d / |d|^2),
    /// as a product with 2^e / |2^e d|^2, found once per line, where that is a normal
    /// number, else by the division (then scaled by 2^e). Since |2^e d| is within a factor
    /// 2 of the coordinates' size, the division is only taken for coordinates beyond about
    /// 2^+-510, where the predicates are out of range already.
    #[inline(always)]
    pub fn param(&self, along: f64) -> f64 {
        if self.param_factor != 0.0 {
            along * self.param_factor
        } else {
            along / self.axis_length_squared * self.axis_scale
        }
    }
}

/// The common sign of a triangle's three directed edge sides, 0 if they differ or one is 0
/// (L does not cross it).
#[inline]
pub(crate) fn crossing_sign(sides: [Side; 3]) -> i8 {
    let sign = sides[0].sign;
    sign * i8::from((sides[1].sign == sign) & (sides[2].sign == sign))
}

/// How L crosses a triangle whose three directed edge sides are given in its vertex order
/// (a -> b, b -> c, c -> a): the common sign, and the weights of (a, b, c) normalised to sum 1.
/// None if the signs differ or one is zero (L does not cross it).
#[inline]
pub(crate) fn crossing(sides: [Side; 3]) -> Option<(i8, [f64; 3])> {
    let sign = crossing_sign(sides);
    (sign != 0).then(|| (sign, crossing_weights(sign, sides.map(|s| s.value))))
}

/// The barycentric weights of (a, b, c) where L crosses the triangle with sign `sign`, from
/// the values P(a -> b), P(b -> c), P(c -> a) of its sides:
///   (w_a, w_b, w_c) = (P(b -> c), P(c -> a), P(a -> b)) sign / sum,
/// ties (and rounding of the wrong sign) contributing weight 0. The three share one
/// division, 1 / sum (they sum to 1 within a few ulps); a subnormal sum (whose reciprocal
/// may overflow) divides each.
#[inline(always)]
pub(crate) fn crossing_weights(sign: i8, sides: [f64; 3]) -> [f64; 3] {
    let s = f64::from(sign);
    let raw = [
        (s * sides[1]).max(0.0),
        (s * sides[2]).max(0.0),
        (s * sides[0]).max(0.0),
    ];
    let total: f64 = raw.iter().sum();
    if (f64::MIN_POSITIVE..f64::INFINITY).contains(&total) {
        let reciprocal = total.recip();
        raw.map(|w| w * reciprocal)
    } else if total > 0.0 && total.is_finite() {
        raw.map(|w| w / total)
    } else {
        // Every side tied: L meets the triangle in a vertex on all three edge lines only
        // through the perturbation; any point of it serves (the crossing has no extent).
        [1.0, 0.0, 0.0]
    }
}

#[cfg(test)]
mod tests {
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    use super::*;
    use crate::geometry::test_points::{first_stage_bound, of_case, shift};

    /// The filtered stage on cached differences, behind the line's semi-static filter,
    /// returns robust::orient3d's bits, for general, nearly coplanar (the filters fail),
    /// tied and far-away (1e6) inputs; the semi-static bound is never below the first
    /// stage's, and decides most general cases alone.
    #[test]
    fn the_cached_plucker_side_is_orient3d_bit_for_bit() {
        let mut rng = StdRng::seed_from_u64(11);
        let (mut filter_failed, mut ties, mut static_decided) = (0, 0, 0);
        for case in 0..40_000 {
            let mut random = || of_case(&mut rng, case);
            let (mut o, mut d, mut a) = (random(), random() - shift(case), random());
            // b on (or a rounding away from) the plane of the line and a in half the cases;
            // in every eighth, small integers put it exactly on that plane (a tie).
            let b = match case % 8 {
                0..4 => random(),
                4..7 => a + (a - o) * 0.37 + d * 1.3,
                _ => {
                    let integer = |p: DVec3| (p * 8.0).round();
                    (o, d, a) = (integer(o), integer(d), integer(a));
                    a + (a - o) * 2.0 - d * 3.0
                }
            };
            let bounds = Bounds::from_points(&[a, b]);
            let line = Line::new(o, d, &bounds);
            let (pa, pb) = (line.point(1, a), line.point(2, b));
            let expected = line_edge_side(o, line.q, a, b);
            assert_eq!(
                line.side_of(&pa, &pb).value.to_bits(),
                expected.to_bits(),
                "{o} {d} {a} {b}"
            );
            let side = line.side_of(&pb, &pa);
            assert_eq!(side.value.to_bits(), (-expected).to_bits());
            // Numbered the other way, the edge a -> b is not canonical: where a filter
            // decides, P is computed as directed, bit for bit the same; else the exact
            // predicate runs for b -> a and is negated, with the same sign.
            let bound = first_stage_bound(pa.relative, pb.relative, line.q_minus_o);
            let (qa, qb) = (line.point(2, a), line.point(1, b));
            let against_numbering = line.side_of(&qa, &qb);
            assert_eq!(
                against_numbering.sign,
                side.sign.wrapping_neg(),
                "{o} {d} {a} {b}"
            );
            let filters_decide =
                orient3d_semi_static(pa.relative, pb.relative, line.q_minus_o, line.static_bound)
                    .is_some();
            if filters_decide {
                assert_eq!(against_numbering.value.to_bits(), expected.to_bits());
            }
            assert!(
                bound <= line.static_bound,
                "{o} {d} {a} {b}: the semi-static bound is below the first stage's"
            );
            let first_stage = expected.abs() > bound;
            filter_failed += usize::from(!first_stage);
            ties += usize::from(expected == 0.0);
            static_decided += usize::from(case % 8 < 4 && expected.abs() > line.static_bound);
        }
        assert!(
            filter_failed > 1_000,
            "only {filter_failed} cases reached the exact stage"
        );
        assert!(ties > 2_000, "only {ties} exact ties");
        assert!(
            static_decided > 18_000,
            "the semi-static filter decided only {static_decided} of 20,000 general cases"
        );
    }

    /// For points anywhere in a box (unit, shifted to 1e6, stretched to 1e3 by 1e-3) and
    /// lines from inside and far outside it with skewed directions of any length (which
    /// the line rescales to the coordinates' size; their lengths now only vary q), the
    /// first stage's error bound of every side (its permanent as the filter computes it)
    /// stays at or below the line's semi-static bound: a side the semi-static filter
    /// decides, the first stage would have decided the same way.
    #[test]
    fn the_semi_static_bound_dominates_the_first_stage_bound_in_its_box() {
        let mut rng = StdRng::seed_from_u64(23);
        let boxes = [
            Bounds {
                min: DVec3::ZERO,
                max: DVec3::ONE,
            },
            Bounds {
                min: DVec3::splat(1e6),
                max: DVec3::splat(1e6 + 1.0),
            },
            Bounds {
                min: DVec3::new(-1e3, -1e-3, 0.0),
                max: DVec3::new(1e3, 1e-3, 5.0),
            },
        ];
        let mut closest = 0.0f64;
        for bounds in boxes {
            let size = bounds.diagonal();
            let inside = |rng: &mut StdRng| {
                bounds.min + size * DVec3::new(rng.random(), rng.random(), rng.random())
            };
            for case in 0..20_000 {
                let o = match case % 3 {
                    0 => inside(&mut rng),
                    1 => bounds.min - size * 3.0,
                    _ => bounds.max + DVec3::new(1e4, -2.0, 7.0),
                };
                let d = DVec3::new(rng.random(), rng.random(), rng.random()) - 0.5;
                let d = d * [1e-6, 1.0, 1e5][case / 3 % 3];
                let line = Line::new(o, d, &bounds);
                let (a, b) = (
                    line.point(0, inside(&mut rng)),
                    line.point(1, inside(&mut rng)),
                );
                let first_stage = first_stage_bound(a.relative, b.relative, line.q_minus_o);
                assert!(first_stage <= line.static_bound, "{o} {d} {bounds:?}");
                closest = closest.max(first_stage / line.static_bound);
            }
        }
        // The bound is not loose by orders of magnitude either (it would filter nothing).
        assert!(closest > 0.05, "{closest}");
    }

    #[test]
    fn the_side_of_an_edge_is_antisymmetric_also_for_ties() {
        // The line passes exactly through node a = origin-ish: a tie broken by SoS.
        let (a, b) = (DVec3::ZERO, DVec3::X);
        let line = Line::new(
            DVec3::new(0.0, 0.0, -1.0),
            DVec3::Z,
            &Bounds::from_points(&[a, b]),
        );
        let forward = line.side(3, a, 7, b);
        let backward = line.side(7, b, 3, a);
        assert_eq!(forward.value, 0.0);
        assert_ne!(forward.sign, 0);
        assert_eq!(forward.sign, -backward.sign);
    }

    #[test]
    fn edges_parallel_to_the_line_have_no_side() {
        let bounds = Bounds::from_points(&[DVec3::Z, 2.0 * DVec3::Z, DVec3::new(1.0, 0.0, 2.0)]);
        let line = Line::new(DVec3::ZERO, DVec3::Z, &bounds);
        let s = line.side(0, DVec3::new(0.0, 0.0, 1.0), 1, DVec3::new(0.0, 0.0, 2.0));
        assert_eq!(s.sign, 0);
        let off = line.side(0, DVec3::new(1.0, 0.0, 1.0), 1, DVec3::new(1.0, 0.0, 2.0));
        assert_eq!(off.sign, 0, "parallel lines have a zero Plücker product");
    }

    #[test]
    fn a_line_through_a_shared_edge_crosses_exactly_one_of_the_two_triangles() {
        // Two triangles in z = 0 sharing edge (0,0,0)-(1,1,0), both counter-clockwise from +z.
        let p = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let line = Line::new(
            DVec3::new(0.5, 0.5, -1.0),
            DVec3::Z,
            &Bounds::from_points(&p),
        );
        let tri = |i: usize, j: usize, k: usize| {
            let ids = [i as u32, j as u32, k as u32];
            crossing([
                line.side(ids[0], p[i], ids[1], p[j]),
                line.side(ids[1], p[j], ids[2], p[k]),
                line.side(ids[2], p[k], ids[0], p[i]),
            ])
        };
        let first = tri(0, 1, 2);
        let second = tri(0, 2, 3);
        assert!(first.is_some() != second.is_some(), "{first:?} {second:?}");
        let (sign, w) = first.or(second).unwrap();
        assert_eq!(sign, 1);
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    }
}

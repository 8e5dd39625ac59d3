//! Small geometric helpers shared by the mesh and the acceleration structures: exact
//! orientation predicates and axis-aligned bounds in f64.
//!
//! Every sign that decides topology (which side of a face a point is on, which face a ray
//! leaves through) comes from Shewchuk's adaptive exact predicates (the `robust` crate), so
//! it is the sign of the exact determinant of the f64 inputs, never a rounding accident.

use glam::DVec3;
use robust::Coord3D;

fn coord(p: DVec3) -> Coord3D<f64> {
    Coord3D {
        x: p.x,
        y: p.y,
        z: p.z,
    }
}

/// 2^e, exact, for an exponent whose power is a normal number (-1022 <= e <= 1023).
#[inline]
pub(crate) fn power_of_two(e: i32) -> f64 {
    debug_assert!((-1022..=1023).contains(&e));
    f64::from_bits(((e + 1023) as u64) << 52)
}

/// floor(log2 |x|), exactly, for finite non-zero x (subnormal ones included): the exponent
/// field of x's bits.
fn binary_exponent(x: f64) -> i32 {
    let field = |x: f64| ((x.to_bits() >> 52) & 0x7ff) as i32;
    if field(x) == 0 {
        // Subnormal: 2^64 x is normal and exact.
        field(x * power_of_two(64)) - 1023 - 64
    } else {
        field(x) - 1023
    }
}

/// The exponent e of the power of two 2^e that brings a vector of largest component `size`
/// into the binade of `target` (2^e size and target have the same binary exponent), as long
/// as both are finite and non-zero (else 0); 0 where their exponents differ by at most
/// `slack` already; clamped to |e| <= 1022. Scaling by 2^e is exact, so
/// quantities of the scaled vector convert back without rounding.
pub(crate) fn rescaling_exponent(size: f64, target: f64, slack: i32) -> i32 {
    let usable = |x: f64| x.is_finite() && x != 0.0;
    if !usable(size) || !usable(target) {
        return 0;
    }
    let e = binary_exponent(target) - binary_exponent(size);
    if e.abs() <= slack {
        0
    } else {
        e.clamp(-1022, 1022)
    }
}

/// |v| without the overflow or underflow of squaring its components: a vector whose largest
/// component's binary exponent is outside [-500, 500] is scaled into [1, 2) by a power of
/// two first (exact while its components stay normal), so |v| is right for every finite v;
/// inside it this is `v.length()`, bit for bit.
pub fn length_of(v: DVec3) -> f64 {
    let e = rescaling_exponent(v.abs().max_element(), 1.0, 500);
    if e == 0 {
        v.length()
    } else {
        (v * power_of_two(e)).length() * power_of_two(-e)
    }
}

/// Six times the signed volume of the tetrahedron (a, b, c, d):
///   V6 = (b - a) . ((c - a) x (d - a)),
/// with the exact sign (the magnitude is a close f64 approximation). Positive when
/// (b, c, d) turn counter-clockwise seen from a, i.e. the right-handed orientation.
#[inline]
pub fn orient3d(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    // robust::orient3d(pa, pb, pc, pd) = det[pa - pd; pb - pd; pc - pd].
    robust::orient3d(coord(b), coord(c), coord(d), coord(a))
}

/// The error bound of orient3d's first stage, (7 + 56 eps) eps times the permanent, with
/// eps = 2^-53 (Shewchuk 1997, the `robust` crate's O3DERRBOUND_A).
pub(crate) const ORIENT3D_ERROR_BOUND: f64 = (7.0 + 56.0 * f64::EPSILON / 2.0) * f64::EPSILON / 2.0;

/// The first, filtered stage of Shewchuk's orient3d(a, b, c, d) on the differences
/// ad = a - d, bd = b - d, cd = c - d as the predicate rounds them:
///   det[ad; bd; cd] = ad.z (bd.x cd.y - cd.x bd.y) + bd.z (cd.x ad.y - ad.x cd.y)
///                     + cd.z (ad.x bd.y - bd.x ad.y),
/// Some(det) where |det| exceeds the error bound times the permanent (its sign is then
/// exact), None where only the adaptive stages can decide. The same operations in the same
/// order as the `robust` crate's, so the same bits; inlined, so callers that keep the
/// differences (a ray's line, a query point) compute each once.
#[inline(always)]
pub(crate) fn orient3d_filtered(ad: DVec3, bd: DVec3, cd: DVec3) -> Option<f64> {
    let bdxcdy = bd.x * cd.y;
    let cdxbdy = cd.x * bd.y;
    let cdxady = cd.x * ad.y;
    let adxcdy = ad.x * cd.y;
    let adxbdy = ad.x * bd.y;
    let bdxady = bd.x * ad.y;
    let det = ad.z * (bdxcdy - cdxbdy) + bd.z * (cdxady - adxcdy) + cd.z * (adxbdy - bdxady);
    let permanent = (bdxcdy.abs() + cdxbdy.abs()) * ad.z.abs()
        + (cdxady.abs() + adxcdy.abs()) * bd.z.abs()
        + (adxbdy.abs() + bdxady.abs()) * cd.z.abs();
    (det.abs() > ORIENT3D_ERROR_BOUND * permanent).then_some(det)
}

/// [`orient3d_filtered`] with a semi-static filter first: where |det| exceeds `bound`, an
/// upper bound of the first stage's error bound for every input the caller passes (see
/// [`orient3d_static_bound`]), the sign is decided without the permanent; else the filtered
/// stage decides as before. Same result (and bits) as [`orient3d_filtered`] for inputs
/// within the bound's box (and a bound of [`orient3d_static_bound`], which is infinite where
/// the permanent could overflow or its error bound fall below the normal range).
#[inline(always)]
pub(crate) fn orient3d_semi_static(ad: DVec3, bd: DVec3, cd: DVec3, bound: f64) -> Option<f64> {
    let det = ad.z * (bd.x * cd.y - cd.x * bd.y)
        + bd.z * (cd.x * ad.y - ad.x * cd.y)
        + cd.z * (ad.x * bd.y - bd.x * ad.y);
    if det.abs() > bound {
        Some(det)
    } else {
        orient3d_filtered(ad, bd, cd)
    }
}

/// A bound of the first stage's error bound, ORIENT3D_ERROR_BOUND times the computed
/// permanent, for every det[ad; bd; cd] with |ad|, |bd| <= m componentwise and cd fixed:
/// each of the permanent's three terms is at most 2 m^2 times a component of |cd| (the
/// first two (|cd.x| + |cd.y|) m^2 each, the last 2 m^2 |cd.z|), so
///   permanent <= 2 m^2 (|cd.x| + |cd.y| + |cd.z|),
/// inflated by (1 + 64 eps) for the rounding of the computed permanent (at most a few ulps)
/// and of this product. That reasoning needs the permanent finite and its error bound a
/// normal number (no overflow, no subnormal rounding); outside that range, and for infinite
/// or NaN inputs, the bound is infinite: no det exceeds it, and the first stage decides.
pub(crate) fn orient3d_static_bound(m: f64, cd: DVec3) -> f64 {
    let permanent = 2.0 * m * m * (cd.x.abs() + cd.y.abs() + cd.z.abs());
    let bound = ORIENT3D_ERROR_BOUND * permanent;
    if permanent.is_finite() && bound >= f64::MIN_POSITIVE {
        bound * (1.0 + 64.0 * f64::EPSILON)
    } else {
        f64::INFINITY
    }
}

/// The in-sphere determinant of the positive tet (a, b, c, d) (see [`orient3d`]) and the
/// point e, with the exact sign: positive when e lies strictly inside the sphere through
/// a, b, c, d, zero on it, negative outside (Shewchuk's `insphere`, whose own orientation
/// convention is the opposite of ours, hence the swapped arguments).
#[inline]
pub fn insphere(a: DVec3, b: DVec3, c: DVec3, d: DVec3, e: DVec3) -> f64 {
    robust::insphere(coord(b), coord(c), coord(d), coord(a), coord(e))
}

/// The 2D orientation of (a, b, c) in the xy plane with the exact sign:
///   (b - a) x (c - a) . z,
/// positive when a, b, c turn counter-clockwise seen from +z.
#[inline]
pub fn orient2d(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let p = |v: [f64; 2]| robust::Coord { x: v[0], y: v[1] };
    robust::orient2d(p(a), p(b), p(c))
}

/// The Plücker side of the directed edge u -> v with respect to the line through o and q:
///   P(u -> v) = det[u - o; v - o; q - o] = (q - o) . ((u - o) x (v - o)),
/// with the exact sign. P > 0 when the line, travelling from o to q, passes the edge
/// counter-clockwise seen from the edge's head; P(v -> u) = -P(u -> v) exactly.
#[inline]
pub fn line_edge_side(o: DVec3, q: DVec3, u: DVec3, v: DVec3) -> f64 {
    robust::orient3d(coord(u), coord(v), coord(q), coord(o))
}

/// The sign of the first non-zero component (x, then y, then z) of (a - b) x (q - o), exact:
/// the first-order term of the Plücker side of a -> b when the line through o and q is
/// translated by (eps, eps^2, eps^3), which breaks that side's tie where it is exactly 0
/// (see `accel::line`). 0 only where a - b is exactly parallel to q - o. Each component
///   (a_j - b_j)(q_k - o_k) - (a_k - b_k)(q_j - o_j)
/// is summed exactly from the differences' two-term expansions and the error-free products
/// of their parts (exact while no product underflows or overflows).
pub fn translated_side_sign(o: DVec3, q: DVec3, a: DVec3, b: DVec3) -> i8 {
    let edge: [(f64, f64); 3] = std::array::from_fn(|j| two_sum(a[j], -b[j]));
    let line: [(f64, f64); 3] = std::array::from_fn(|j| two_sum(q[j], -o[j]));
    [(1, 2), (2, 0), (0, 1)]
        .into_iter()
        .map(|(j, k)| {
            let mut terms = [0.0; 16];
            let pairs = [(edge[j], line[k], 1.0), (edge[k], line[j], -1.0)];
            for (n, ((e1, e0), (l1, l0), sign)) in pairs.into_iter().enumerate() {
                for (m, (x, y)) in [(e1, l1), (e1, l0), (e0, l1), (e0, l0)]
                    .into_iter()
                    .enumerate()
                {
                    let (p, error) = two_product(x, y);
                    terms[8 * n + 2 * m] = sign * p;
                    terms[8 * n + 2 * m + 1] = sign * error;
                }
            }
            exact_sum_sign(&terms)
        })
        .find(|&sign| sign != 0)
        .unwrap_or(0)
}

/// a + b = s + e exactly, s the rounded sum (Knuth's two-sum).
#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let b_virtual = s - a;
    let a_virtual = s - b_virtual;
    (s, (a - a_virtual) + (b - b_virtual))
}

/// a b = p + e exactly, p the rounded product (by a fused multiply-add).
#[inline]
fn two_product(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// The sign of the exact sum of `terms`: they are added one by one into a non-overlapping
/// expansion (Shewchuk's grow-expansion, zeros dropped), whose largest component has the
/// sum's sign. 0 where a component is not finite: a term or a partial sum overflowed (a
/// non-finite term leaves an infinity or NaN among the components, which are never
/// dropped), and no sign can be told.
fn exact_sum_sign(terms: &[f64; 16]) -> i8 {
    let mut expansion = [0.0; 16];
    let mut len = 0;
    for &term in terms {
        let mut carry = term;
        let mut kept = 0;
        for i in 0..len {
            let (sum, error) = two_sum(carry, expansion[i]);
            carry = sum;
            if error != 0.0 {
                expansion[kept] = error;
                kept += 1;
            }
        }
        if carry != 0.0 {
            expansion[kept] = carry;
            kept += 1;
        }
        len = kept;
    }
    if !expansion[..len].iter().all(|c| c.is_finite()) {
        return 0;
    }
    match len {
        0 => 0,
        _ if expansion[len - 1] > 0.0 => 1,
        _ => -1,
    }
}

/// An axis-aligned box in f64.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub min: DVec3,
    pub max: DVec3,
}

impl Bounds {
    /// The empty box (min = +inf, max = -inf): the identity of `union`.
    pub const EMPTY: Bounds = Bounds {
        min: DVec3::INFINITY,
        max: DVec3::NEG_INFINITY,
    };

    pub fn from_points<'a>(points: impl IntoIterator<Item = &'a DVec3>) -> Bounds {
        points.into_iter().fold(Bounds::EMPTY, |b, &p| b.grow(p))
    }

    #[must_use]
    pub fn grow(self, p: DVec3) -> Bounds {
        Bounds {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x || self.min.y > self.max.y || self.min.z > self.max.z
    }

    pub fn center(&self) -> DVec3 {
        0.5 * (self.min + self.max)
    }

    pub fn diagonal(&self) -> DVec3 {
        self.max - self.min
    }

    pub fn contains(&self, p: DVec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// The parameter interval [t0, t1] where o + t d lies in the box (slab test), or None.
    /// Components of d that are zero are handled exactly (the ray is inside the slab or not).
    pub fn clip_ray(&self, o: DVec3, d: DVec3) -> Option<(f64, f64)> {
        let mut t0 = f64::NEG_INFINITY;
        let mut t1 = f64::INFINITY;
        for axis in 0..3 {
            let (lo, hi, oa, da) = (self.min[axis], self.max[axis], o[axis], d[axis]);
            if da == 0.0 {
                if oa < lo || oa > hi {
                    return None;
                }
            } else {
                let (a, b) = ((lo - oa) / da, (hi - oa) / da);
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
        }
        (t0 <= t1).then_some((t0, t1))
    }
}

/// Points for the predicates' unit tests.
#[cfg(test)]
pub(crate) mod test_points {
    use glam::DVec3;
    use rand::Rng;
    use rand::rngs::StdRng;

    /// Where the points of a case lie: around the origin for even cases, moved by
    /// (1e6, 1e6, 1e6) for odd ones (far from the origin, where the differences round).
    pub fn shift(case: usize) -> DVec3 {
        if case % 2 == 0 {
            DVec3::ZERO
        } else {
            DVec3::splat(1e6)
        }
    }

    /// The error bound of orient3d's first stage on the differences ad, bd, cd: the constant
    /// times the permanent, computed as the filter computes it.
    pub fn first_stage_bound(ad: DVec3, bd: DVec3, cd: DVec3) -> f64 {
        let permanent = ((bd.x * cd.y).abs() + (cd.x * bd.y).abs()) * ad.z.abs()
            + ((cd.x * ad.y).abs() + (ad.x * cd.y).abs()) * bd.z.abs()
            + ((ad.x * bd.y).abs() + (bd.x * ad.y).abs()) * cd.z.abs();
        super::ORIENT3D_ERROR_BOUND * permanent
    }

    /// A point uniform in the cube [-1, 1]^3 moved by the case's [`shift`].
    pub fn of_case(rng: &mut StdRng, case: usize) -> DVec3 {
        shift(case) + DVec3::new(rng.random(), rng.random(), rng.random()) * 2.0 - DVec3::ONE
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    /// The semi-static bound is finite only where its reasoning holds: a permanent that
    /// could overflow (m = 1e103, 6 m^3 = 6e309) or an error bound below the normal range
    /// (m = 1e-100) give an infinite bound, so the first stage decides there; in range it
    /// is the error bound of the largest permanent, slightly inflated.
    #[test]
    fn the_semi_static_bound_is_infinite_outside_the_normal_range() {
        let bound = |m: f64| orient3d_static_bound(m, DVec3::splat(m));
        assert_eq!(bound(1e103), f64::INFINITY);
        assert_eq!(bound(1e-100), f64::INFINITY);
        assert_eq!(bound(f64::NAN), f64::INFINITY);
        let one = bound(1.0);
        assert!((6.0 * ORIENT3D_ERROR_BOUND..=6.0 * ORIENT3D_ERROR_BOUND * 1.001).contains(&one));
        assert!(bound(1e100).is_finite() && bound(1e-90).is_finite());
    }

    /// Where the rounded cross product of the edge and the line's direction vanishes but the
    /// exact one does not (a lattice edge one ulp off the direction of a line through lattice
    /// nodes), the tie-break takes the exact sign; exactly parallel, it gives 0; in general
    /// position it agrees with the rounded cross product.
    #[test]
    fn the_translated_side_is_exact_where_the_rounded_cross_product_vanishes() {
        let o = DVec3::new(-0.3333333333333334, -0.5, 0.0);
        let q = DVec3::new(1.0, 0.8333333333333333, 0.0);
        let a = DVec3::new(0.5, 0.3333333333333333, 0.0);
        let b = DVec3::new(0.3333333333333333, 0.16666666666666666, 0.0);
        assert_eq!((a - b).cross(q - o), DVec3::ZERO);
        // Exactly, (a - b) x (q - o) = (0, 0, 9.25e-18).
        assert_eq!(translated_side_sign(o, q, a, b), 1);
        assert_eq!(translated_side_sign(o, q, b, a), -1);
        // A product that overflows tells no sign.
        let huge = DVec3::new(0.0, 1e300, 0.0);
        assert_eq!(
            translated_side_sign(DVec3::ZERO, DVec3::new(1e300, 0.0, 0.0), huge, DVec3::ZERO),
            0
        );
        let (a, b) = (DVec3::ONE, DVec3::new(1.5, 2.0, 2.5));
        assert_eq!(
            translated_side_sign(DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0), a, b),
            0
        );
        let mut rng = StdRng::seed_from_u64(3);
        for _ in 0..10_000 {
            let mut point = || DVec3::new(rng.random(), rng.random(), rng.random()) * 2.0 - 1.0;
            let (o, q, a, b) = (point(), point(), point(), point());
            // The first component decides, and it is far from 0 but for a few cases.
            let x = (a - b).cross(q - o).x;
            if x.abs() > 1e-12 {
                assert_eq!(
                    translated_side_sign(o, q, a, b),
                    if x > 0.0 { 1 } else { -1 }
                );
            }
        }
    }

    /// [`translated_side_sign`] against exact integer arithmetic (i128) on nearly parallel
    /// edges: integer coordinates up to 2^60, so their differences round in f64 and the low
    /// parts of the two-term differences matter; the line's direction a rounded multiple of
    /// the edge plus a few units; a third of the cases with the x component exactly 0 (edge
    /// and line with no y), a third with x and y exactly 0 (no z), so each of the three
    /// components decides in many cases.
    #[test]
    fn the_translated_side_agrees_with_exact_integer_arithmetic() {
        let mut rng = StdRng::seed_from_u64(5);
        let exact = |v: DVec3| [v.x as i128, v.y as i128, v.z as i128];
        let mut decided_by = [0usize; 4];
        for case in 0..30_000 {
            let mut int = |bits: u32| rng.random_range(-(1i64 << bits)..(1i64 << bits)) as f64;
            let (o, b) = (
                DVec3::new(int(60), int(60), int(60)),
                DVec3::new(int(60), int(60), int(60)),
            );
            let mut edge = DVec3::new(int(58), int(58), int(58));
            let lambda = int(20) / f64::from(1u32 << 19);
            let mut nudge = DVec3::new(int(3), int(3), int(3));
            // No y (x component 0) or no z (x and y components 0) in edge and line.
            let flat = [None, Some(1), Some(2)][case % 3];
            if let Some(axis) = flat {
                edge[axis] = 0.0;
                nudge[axis] = 0.0;
            }
            let a = b + edge;
            let q = o + ((a - b) * lambda).round() + nudge;
            let (e, l) = (
                {
                    let (a, b) = (exact(a), exact(b));
                    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
                },
                {
                    let (q, o) = (exact(q), exact(o));
                    [q[0] - o[0], q[1] - o[1], q[2] - o[2]]
                },
            );
            let w = [
                e[1] * l[2] - e[2] * l[1],
                e[2] * l[0] - e[0] * l[2],
                e[0] * l[1] - e[1] * l[0],
            ];
            let first = w.iter().position(|&c| c != 0);
            decided_by[first.unwrap_or(3)] += 1;
            let expected = first.map_or(0, |i| w[i].signum() as i8);
            assert_eq!(
                translated_side_sign(o, q, a, b),
                expected,
                "case {case}: {o} {q} {a} {b}"
            );
        }
        assert!(
            decided_by[..3].iter().all(|&n| n > 3_000),
            "decided by x, y, z, none: {decided_by:?}"
        );
    }

    #[test]
    fn orient3d_is_positive_for_the_right_handed_unit_tet() {
        let v = orient3d(DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z);
        assert_eq!(v, 1.0);
        assert_eq!(orient3d(DVec3::ZERO, DVec3::Y, DVec3::X, DVec3::Z), -1.0);
    }

    #[test]
    fn orient3d_is_exactly_zero_for_coplanar_points_far_from_the_origin() {
        let o = DVec3::new(1e6, -1e6, 1e6);
        let a = o + DVec3::new(1e-3, 0.0, 0.0);
        let b = o + DVec3::new(0.0, 1e-3, 0.0);
        let c = o + DVec3::new(1e-3, 1e-3, 0.0);
        assert_eq!(orient3d(o, a, b, c), 0.0);
        assert!(orient3d(o, a, b, o + DVec3::new(0.0, 0.0, 1e-3)) > 0.0);
    }

    #[test]
    fn line_edge_side_is_positive_for_a_line_leaving_through_a_counter_clockwise_triangle() {
        // Triangle in z = 0, counter-clockwise seen from +z; a line travelling along +z.
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        let o = DVec3::new(0.2, 0.2, -1.0);
        let q = o + DVec3::Z;
        let sides = [
            line_edge_side(o, q, a, b),
            line_edge_side(o, q, b, c),
            line_edge_side(o, q, c, a),
        ];
        assert!(sides.iter().all(|&s| s > 0.0), "{sides:?}");
        // The sides are the barycentric weights of the crossing point (0.2, 0.2): c, a, b.
        let total: f64 = sides.iter().sum();
        assert!((sides[0] / total - 0.2).abs() < 1e-15);
        assert!((sides[1] / total - 0.6).abs() < 1e-15);
        assert_eq!(line_edge_side(o, q, b, a), -sides[0]);
    }

    #[test]
    fn clip_ray_handles_axis_parallel_rays() {
        let b = Bounds {
            min: DVec3::ZERO,
            max: DVec3::ONE,
        };
        assert_eq!(
            b.clip_ray(DVec3::new(-1.0, 0.5, 0.5), DVec3::X),
            Some((1.0, 2.0))
        );
        assert_eq!(b.clip_ray(DVec3::new(-1.0, 1.5, 0.5), DVec3::X), None);
        assert_eq!(
            b.clip_ray(DVec3::new(-1.0, 1.0, 1.0), DVec3::X),
            Some((1.0, 2.0))
        );
    }
}

//! Sign-exact predicates for the overlap test.
//!
//! The oracle has to say "touching" exactly when a triangle touches a voxel, or a GPU mismatch
//! could be the oracle's fault. Every decision of the separating axis test is the sign of a
//! polynomial of degree 2 or 3 in differences of f32 coordinates; these functions return that
//! sign exactly. A plain f64 evaluation with a proven error bound (Shewchuk's filters) settles
//! almost every call; only results within that bound of zero, which is every touching case,
//! are recomputed exactly with floating-point expansions (Shewchuk 1997, "Adaptive Precision
//! Floating-Point Arithmetic and Fast Robust Geometric Predicates").
//!
//! Exactness needs every product and error term to stay inside the normal f64 range, which
//! holds for any finite f32 input: values are multiples of 2^-149 below 2^129, so degree-3
//! terms stay between 2^-447 and 2^390.

/// Filter for `det2`: Shewchuk's `ccwerrboundA` is (3 + 16e)e with e = 2^-53; this is 8e.
const DET2_BOUND: f64 = 4.0 * f64::EPSILON;
/// Filter for `orient3d`: Shewchuk's `o3derrboundA` is (7 + 56e)e; this is 16e.
const ORIENT3D_BOUND: f64 = 8.0 * f64::EPSILON;

/// Sign of `(a0 - a1) * (b0 - b1) - (c0 - c1) * (d0 - d1)`: -1, 0 or 1.
#[allow(clippy::too_many_arguments)]
pub(crate) fn det2(a0: f64, a1: f64, b0: f64, b1: f64, c0: f64, c1: f64, d0: f64, d1: f64) -> i32 {
    let l = (a0 - a1) * (b0 - b1);
    let r = (c0 - c1) * (d0 - d1);
    let det = l - r;
    let bound = DET2_BOUND * (l.abs() + r.abs());
    if det > bound {
        return 1;
    }
    if -det > bound {
        return -1;
    }
    let mut sum = Expansion::diff(a0, a1).mul(&Expansion::diff(b0, b1));
    sum.sub(&Expansion::diff(c0, c1).mul(&Expansion::diff(d0, d1)));
    sum.sign()
}

/// Sign of `((p1 - p0) x (p2 - p0)) . (q - p0)`: positive when `q` is on the side the
/// triangle's normal points to.
pub(crate) fn orient3d(p0: [f64; 3], p1: [f64; 3], p2: [f64; 3], q: [f64; 3]) -> i32 {
    let d1 = sub3(p1, p0);
    let d2 = sub3(p2, p0);
    let w = sub3(q, p0);
    let mut det = 0.0;
    let mut permanent = 0.0;
    for (k, wk) in w.iter().enumerate() {
        let (l, m) = ((k + 1) % 3, (k + 2) % 3);
        let (s, t) = (d1[l] * d2[m], d1[m] * d2[l]);
        det += (s - t) * wk;
        permanent += (s.abs() + t.abs()) * wk.abs();
    }
    let bound = ORIENT3D_BOUND * permanent;
    if det > bound {
        return 1;
    }
    if -det > bound {
        return -1;
    }
    let d1: [Expansion; 3] = std::array::from_fn(|k| Expansion::diff(p1[k], p0[k]));
    let d2: [Expansion; 3] = std::array::from_fn(|k| Expansion::diff(p2[k], p0[k]));
    let mut sum = Expansion::default();
    for k in 0..3 {
        let (l, m) = ((k + 1) % 3, (k + 2) % 3);
        let mut n = d1[l].mul(&d2[m]);
        n.sub(&d1[m].mul(&d2[l]));
        sum.add(&n.mul(&Expansion::diff(q[k], p0[k])));
    }
    sum.sign()
}

fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a + b` as a rounded sum and its exact error (Knuth).
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bv = s - a;
    let av = s - bv;
    (s, (a - av) + (b - bv))
}

/// `a * b` as a rounded product and its exact error; `mul_add` is a correctly rounded fma.
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// A sum of non-overlapping f64 components in increasing magnitude with no zeros, so the
/// largest (last) component carries the sign of the exact sum.
#[derive(Clone, Debug, Default)]
struct Expansion(Vec<f64>);

impl Expansion {
    fn diff(a: f64, b: f64) -> Self {
        let mut e = Expansion::default();
        e.grow(a);
        e.grow(-b);
        e
    }

    /// Shewchuk's Grow-Expansion with zero elimination: adds one f64 exactly.
    fn grow(&mut self, b: f64) {
        let mut q = b;
        let mut n = 0;
        for i in 0..self.0.len() {
            let (s, h) = two_sum(q, self.0[i]);
            q = s;
            if h != 0.0 {
                self.0[n] = h;
                n += 1;
            }
        }
        self.0.truncate(n);
        if q != 0.0 {
            self.0.push(q);
        }
    }

    fn add(&mut self, o: &Expansion) {
        for &c in &o.0 {
            self.grow(c);
        }
    }

    fn sub(&mut self, o: &Expansion) {
        for &c in &o.0 {
            self.grow(-c);
        }
    }

    fn mul(&self, o: &Expansion) -> Expansion {
        let mut out = Expansion::default();
        for &a in &self.0 {
            for &b in &o.0 {
                let (p, e) = two_prod(a, b);
                out.grow(e);
                out.grow(p);
            }
        }
        out
    }

    fn sign(&self) -> i32 {
        match self.0.last() {
            Some(&v) if v > 0.0 => 1,
            Some(_) => -1,
            None => 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    #[test]
    fn det2_sees_what_plain_f64_rounds_away() {
        // (1 + 2^-30)^2 - 1 * (1 + 2^-29) = 2^-60, below one ulp of either product.
        let a = 1.0 + 2f64.powi(-30);
        let plain = a * a - (1.0 + 2f64.powi(-29));
        assert_eq!(plain, 0.0);
        assert_eq!(det2(a, 0.0, a, 0.0, 1.0, 0.0, 1.0 + 2f64.powi(-29), 0.0), 1);
        assert_eq!(det2(1.0, 0.0, 1.0 + 2f64.powi(-29), 0.0, a, 0.0, a, 0.0), -1);
        assert_eq!(det2(3.0, 1.0, 5.0, 2.0, 6.0, 3.0, 2.0, 0.0), 0);
    }

    fn sign_i128(v: i128) -> i32 {
        v.signum() as i32
    }

    /// Integers below 2^24 are exact in f32; products of their differences overflow the
    /// f64 mantissa, so the filters and the expansions both get exercised, and i128 is the
    /// independent reference.
    #[test]
    fn orient3d_matches_integer_arithmetic_near_coplanar() {
        let mut rng = Pcg64::seed_from_u64(7);
        let mut exact_zero = 0;
        for _ in 0..20_000 {
            let mut pt = || -> [i64; 3] { std::array::from_fn(|_| rng.random_range(-(1 << 23)..(1 << 23))) };
            let (p0, p1, p2) = (pt(), pt(), pt());
            // A point near the plane: an integer combination of the edges plus a small nudge.
            let (a, b) = (rng.random_range(-3i64..=3), rng.random_range(-3i64..=3));
            let nudge: [i64; 3] = std::array::from_fn(|_| rng.random_range(-1i64..=1));
            let q: [i64; 3] = std::array::from_fn(|k| {
                (p0[k] + a * (p1[k] - p0[k]) + b * (p2[k] - p0[k]) + nudge[k])
                    .clamp(-(1 << 24) + 1, (1 << 24) - 1)
            });
            let d =
                |u: [i64; 3], v: [i64; 3]| -> [i128; 3] { std::array::from_fn(|k| (u[k] - v[k]) as i128) };
            let (d1, d2, w) = (d(p1, p0), d(p2, p0), d(q, p0));
            let n =
                [d1[1] * d2[2] - d1[2] * d2[1], d1[2] * d2[0] - d1[0] * d2[2], d1[0] * d2[1] - d1[1] * d2[0]];
            let want = sign_i128(n[0] * w[0] + n[1] * w[1] + n[2] * w[2]);
            exact_zero += (want == 0) as i32;
            let f = |u: [i64; 3]| u.map(|c| c as f32 as f64);
            assert_eq!(orient3d(f(p0), f(p1), f(p2), f(q)), want, "{p0:?} {p1:?} {p2:?} {q:?}");
        }
        assert!(exact_zero > 100, "the case mix should include exactly coplanar points");
    }

    #[test]
    fn det2_matches_integer_arithmetic() {
        let mut rng = Pcg64::seed_from_u64(8);
        for _ in 0..20_000 {
            // Up to 2^40: the products need more than f64's 53 bits.
            let mut v = || rng.random_range(-(1i64 << 40)..(1 << 40));
            let (a0, a1, b0, b1) = (v(), v(), v(), v());
            // c, d chosen so the two products nearly cancel.
            let (c0, c1) = (a0 + v() % 3, a1);
            let (d0, d1) = (b0 + v() % 3, b1);
            let want =
                sign_i128((a0 - a1) as i128 * (b0 - b1) as i128 - (c0 - c1) as i128 * (d0 - d1) as i128);
            let f = |x: i64| x as f64;
            assert_eq!(det2(f(a0), f(a1), f(b0), f(b1), f(c0), f(c1), f(d0), f(d1)), want);
        }
    }
}

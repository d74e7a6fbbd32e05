//! Independent references for the overlap test: Sutherland-Hodgman clipping of the triangle
//! against the box's six closed half-spaces, non-empty result = overlap. Three flavours:
//! - [`overlap_exact`]: rationals as reduced homogeneous i128, for coordinates that are
//!   multiples of 1/`LATTICE` (fast);
//! - [`overlap_big`]: homogeneous big integers, exact for any f32 input (slow);
//! - [`overlap_reference`]: f64 clipping, trusted when a slightly grown or shrunk box gives
//!   the same answer, otherwise `overlap_big`.
#![allow(dead_code)]

mod big;

use big::{Big, decompose};
use glam::Vec3;
use scene::Aabb;

pub const LATTICE: f32 = 256.0;

/// `v * LATTICE` as an integer; panics unless `v` is on the lattice.
pub fn lattice(v: f32) -> i128 {
    let s = v * LATTICE;
    assert!(s == s.round() && s.abs() < 1e6, "{v} is not a multiple of 1/{LATTICE}");
    s as i128
}

fn gcd(mut a: i128, mut b: i128) -> i128 {
    (a, b) = (a.abs(), b.abs());
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// Homogeneous point (x, y, z, w), w > 0, reduced.
type HPoint = [i128; 4];

fn mul(a: i128, b: i128) -> i128 {
    a.checked_mul(b).expect("reference clipping overflowed i128")
}

fn reduce(p: HPoint) -> HPoint {
    let g = p.iter().fold(0, |g, &c| gcd(g, c));
    if g > 1 { p.map(|c| c / g) } else { p }
}

/// Keeps `sign * (x_axis - k) >= 0`.
fn clip_exact(poly: &[HPoint], axis: usize, k: i128, sign: i128) -> Vec<HPoint> {
    let d = |p: &HPoint| sign * (p[axis] - mul(k, p[3]));
    let mut out = Vec::new();
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (da, db) = (d(&a), d(&b));
        if da >= 0 {
            out.push(a);
        }
        if (da > 0 && db < 0) || (da < 0 && db > 0) {
            // |db| a + |da| b has d = 0 because d is linear in homogeneous coordinates.
            let p: HPoint = std::array::from_fn(|c| mul(db.abs(), a[c]) + mul(da.abs(), b[c]));
            out.push(reduce(p));
        }
    }
    out
}

/// Exact closed triangle / closed box overlap for lattice coordinates.
pub fn overlap_exact(tri: &[Vec3; 3], b: &Aabb) -> bool {
    let mut poly: Vec<HPoint> = tri.iter().map(|v| [lattice(v.x), lattice(v.y), lattice(v.z), 1]).collect();
    for axis in 0..3 {
        poly = clip_exact(&poly, axis, lattice(b.min[axis]), 1);
        poly = clip_exact(&poly, axis, lattice(b.max[axis]), -1);
        if poly.is_empty() {
            return false;
        }
    }
    true
}

fn clip_f64(poly: &[[f64; 3]], axis: usize, k: f64, sign: f64) -> Vec<[f64; 3]> {
    let d = |p: &[f64; 3]| sign * (p[axis] - k);
    let mut out = Vec::new();
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (da, db) = (d(&a), d(&b));
        if da >= 0.0 {
            out.push(a);
        }
        if (da > 0.0 && db < 0.0) || (da < 0.0 && db > 0.0) {
            let t = da / (da - db);
            let mut p: [f64; 3] = std::array::from_fn(|c| a[c] + t * (b[c] - a[c]));
            p[axis] = k;
            out.push(p);
        }
    }
    out
}

/// Closed triangle / closed box overlap by clipping in f64.
pub fn overlap_f64(tri: &[Vec3; 3], lo: [f64; 3], hi: [f64; 3]) -> bool {
    let mut poly: Vec<[f64; 3]> = tri.iter().map(|v| v.to_array().map(f64::from)).collect();
    for axis in 0..3 {
        poly = clip_f64(&poly, axis, lo[axis], 1.0);
        poly = clip_f64(&poly, axis, hi[axis], -1.0);
        if poly.is_empty() {
            return false;
        }
    }
    true
}

type BigPoint = [Big; 4];

fn clip_big(poly: &[BigPoint], axis: usize, k: &Big, sign: i32) -> Vec<BigPoint> {
    let d = |p: &BigPoint| {
        let v = p[axis].sub(&k.mul(&p[3]));
        if sign > 0 { v } else { v.neg() }
    };
    let mut out = Vec::new();
    for i in 0..poly.len() {
        let (a, b) = (&poly[i], &poly[(i + 1) % poly.len()]);
        let (da, db) = (d(a), d(b));
        let (sa, sb) = (da.signum(), db.signum());
        if sa >= 0 {
            out.push(a.clone());
        }
        if sa * sb < 0 {
            let (wa, wb) = (db.abs(), da.abs());
            out.push(std::array::from_fn(|c| wa.mul(&a[c]).add(&wb.mul(&b[c]))));
        }
    }
    out
}

/// Exact closed triangle / closed box overlap for any finite f32 input.
pub fn overlap_big(tri: &[Vec3; 3], b: &Aabb) -> bool {
    let all = tri.iter().chain([&b.min, &b.max]).flat_map(|v| v.to_array());
    let shift = all.map(|c| -decompose(c).1).max().unwrap().max(0);
    let one = Big::from_i64(1);
    let mut poly: Vec<BigPoint> = tri
        .iter()
        .map(|v| {
            [Big::from_f32(v.x, shift), Big::from_f32(v.y, shift), Big::from_f32(v.z, shift), one.clone()]
        })
        .collect();
    for axis in 0..3 {
        poly = clip_big(&poly, axis, &Big::from_f32(b.min[axis], shift), 1);
        poly = clip_big(&poly, axis, &Big::from_f32(b.max[axis], shift), -1);
        if poly.is_empty() {
            return false;
        }
    }
    true
}

/// How often [`overlap_reference`] fell back to exact clipping (near-touching cases).
pub static EXACT_FALLBACKS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Exact closed triangle / closed box overlap: f64 clipping when a box grown (for "no") or
/// shrunk (for "yes") by far more than f64 rounding agrees, exact clipping otherwise.
pub fn overlap_reference(tri: &[Vec3; 3], b: &Aabb) -> bool {
    let lo = b.min.to_array().map(f64::from);
    let hi = b.max.to_array().map(f64::from);
    let scale =
        tri.iter().chain([&b.min, &b.max]).map(|v| v.abs().max_element()).fold(1.0f32, f32::max) as f64;
    let delta = 1e-9 * scale;
    let f = overlap_f64(tri, lo, hi);
    let sure = if f {
        (0..3).all(|k| hi[k] - lo[k] > 2.0 * delta)
            && overlap_f64(tri, lo.map(|c| c + delta), hi.map(|c| c - delta))
    } else {
        !overlap_f64(tri, lo.map(|c| c - delta), hi.map(|c| c + delta))
    };
    if sure {
        return f;
    }
    EXACT_FALLBACKS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    overlap_big(tri, b)
}

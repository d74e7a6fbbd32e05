//! The direction bins of a record: 16 azimuth x 8 polar bins over the whole
//! sphere, in a fixed frame whose pole is world **+Z**.
//!
//! # Why the pole is +Z, not the scenes' up axis
//!
//! The 16 sectors meet at the poles, so a bin of the top row is a wedge 41 degrees
//! tall and 22.5 degrees wide with its tip at the pole: light from near a pole is
//! spread over all 16 of them, and sampling any one of them mostly misses it. Lights
//! are overhead in both scenes (Y-up), so with a Y pole the sun seen through the
//! water filled 16 wedges (1.6 sr) and the guide sampled it barely better than the
//! cosine lobe (the guided reference's variance fell only 1.4-fold). With the pole on
//! a horizontal axis the sun lands in compact equatorial bins. +Z points along the
//! cameras' view axis: out of the Cornell box's open front (no light comes from
//! there) and at its back wall (a broad source, which wedges represent well).
//!
//! # Conventions
//!
//! - The record frame is the world frame with its axes turned cyclically:
//!   `(x', y', z') = (world y, world z, world x)` ([`to_record_frame`]), a
//!   rotation that is exact in floating point (it only moves components).
//!   The public functions take and return world directions; the rest of this
//!   list is in the record frame.
//! - Polar angle `theta` is measured from **+y'** (world +Z); `cos(theta) = y' / |d|`.
//! - Azimuth `phi = atan2(z', x')` in `[0, 2 pi)`, so `phi = 0` is +x' (world +Y)
//!   and `phi = pi / 2` is +z' (world +X).
//! - Polar row `p` (0..8) covers `cos(theta)` in `(1 - (p + 1) / 4, 1 - p / 4]`
//!   (row 0 holds the +y' pole, row 7 the -y' pole): rows are uniform in
//!   `cos(theta)`, so with 16 equal azimuth sectors every bin covers exactly
//!   `4 pi / 128 = pi / 32` sr.
//! - Azimuth sector `a` (0..16) covers `phi` in `[a pi / 8, (a + 1) pi / 8)`.
//! - Bin index `b = p * 16 + a` (row-major, azimuth fastest).
//! - Half-open boundaries as above; the poles (`x' = z' = 0`) go to sector 0, so
//!   world +Z is bin 0 and -Z is bin 112; `-0.0` compares equal to `0.0` throughout.
//!
//! # Why comparisons instead of `acos` / `atan2`
//!
//! [`dir_to_bin`] never calls a transcendental function: the row comes from
//! comparing `y^2` with `x^2 + z^2` times small integers (`cos <= 1/2` is
//! `3 y^2 <= x^2 + z^2` for `y > 0`), the sector from sign tests and
//! comparisons against `tan(pi / 8)`. Every step is a correctly rounded
//! multiply or add, so the WGSL twin (`record_dir_to_bin`) gives the same bin
//! bit for bit (Vulkan allows `atan2` an error of 4096 ulp, which would make
//! the GPU and the CPU disagree near every sector edge), no normalisation is
//! needed, and NaN input still lands in a valid bin. Directions exactly on an
//! edge go to the side the half-open rule says (up to the rounding of
//! `tan(pi / 8)` to f32, about 1e-8 rad).
//!
//! [`bin_center`] and [`sample_in_bin`] likewise avoid `sin` / `cos`: sector
//! directions come from four f32 constants and exact quarter-turn symmetries,
//! and the offset inside a sector uses a short Taylor polynomial (error below
//! 1e-11 on `|t| <= pi / 16`, far below f32 rounding).

// The f32 constants are written as their exact decimal values, the same as in
// shaders/record.wgsl (`RECORD_` + the name); crates/guide/tests/constants.rs compares them
// with what naga compiles, bit for bit, which is why they are public.
#![allow(clippy::excessive_precision)]

use glam::{Vec2, Vec3};

/// Azimuth sectors per polar row.
pub const AZIMUTH_BINS: u32 = 16;
/// Polar rows, uniform in `cos(theta)`.
pub const POLAR_BINS: u32 = 8;
/// Bins per record.
pub const BIN_COUNT: u32 = AZIMUTH_BINS * POLAR_BINS;
/// Solid angle of every bin: `4 pi / 128 = pi / 32` sr.
pub const BIN_SOLID_ANGLE: f32 = 0.098_174_773_156_642_913_818_359_375;
/// `1 / BIN_SOLID_ANGLE = 32 / pi`.
pub const INV_BIN_SOLID_ANGLE: f32 = 10.185_915_946_960_449_218_75;
/// Width of a polar row in `cos(theta)`.
pub const ROW_COS_WIDTH: f32 = 0.25;
/// Width of an azimuth sector in radians: `pi / 8`.
pub const SECTOR_WIDTH: f32 = 0.392_699_092_626_571_655_273_437_5;

/// `tan(pi / 8)`: the 22.5 and 67.5 degree sector edges inside a quadrant.
pub const TAN_PI_8: f32 = 0.414_213_567_972_183_227_539_062_5;
/// `cos, sin(pi / 8)`.
pub const COS_PI_8: f32 = 0.923_879_504_203_796_386_718_75;
pub const SIN_PI_8: f32 = 0.382_683_426_141_738_891_601_562_5;
/// `sqrt(1 / 2)`.
pub const SQRT_HALF: f32 = 0.707_106_769_084_930_419_921_875;
/// `cos, sin(pi / 16)` and `cos, sin(3 pi / 16)`: sector centres in quadrant 0.
pub const COS_PI_16: f32 = 0.980_785_250_663_757_324_218_75;
pub const SIN_PI_16: f32 = 0.195_090_323_686_599_731_445_312_5;
pub const COS_3PI_16: f32 = 0.831_469_595_432_281_494_140_625;
pub const SIN_3PI_16: f32 = 0.555_570_244_789_123_535_156_25;
/// `sin(theta)` at the row edges `cos = 3/4, 1/2, 1/4` (and their mirrors).
pub const EDGE_SIN_1: f32 = 0.661_437_809_467_315_673_828_125;
pub const EDGE_SIN_2: f32 = 0.866_025_388_240_814_208_984_375;
pub const EDGE_SIN_3: f32 = 0.968_245_863_914_489_746_093_75;
/// `sin(theta)` at the row centres `cos = 7/8, 5/8, 3/8, 1/8` (and mirrors).
pub const MID_SIN_0: f32 = 0.484_122_931_957_244_873_046_875;
pub const MID_SIN_1: f32 = 0.780_624_747_276_306_152_343_75;
pub const MID_SIN_2: f32 = 0.927_024_781_703_948_974_609_375;
pub const MID_SIN_3: f32 = 0.992_156_744_003_295_898_437_5;

/// How far inside its bin [`sample_in_bin`] keeps a sample, in `cos(theta)`
/// and in radians of azimuth: `2^-19`, about 20 times the worst rounding of
/// the construction (GPU `sqrt` included), so `dir_to_bin(sample) == bin` on
/// both the CPU and the GPU. Only the samples with `u` within ~1e-5 of 0 or
/// 1 are moved, each by at most 2e-6: a second-order effect (~1e-11) on any
/// integral, far below f32 rounding in the tracer.
pub const SAMPLE_MARGIN: f32 = 1.0 / 524_288.0;

/// Bin index of (polar row, azimuth sector).
#[inline]
pub const fn bin_index(row: u32, sector: u32) -> u32 {
    row * AZIMUTH_BINS + sector
}

/// Polar row (0..8) of a bin.
#[inline]
pub const fn bin_row(bin: u32) -> u32 {
    (bin / AZIMUTH_BINS) % POLAR_BINS
}

/// Azimuth sector (0..16) of a bin.
#[inline]
pub const fn bin_sector(bin: u32) -> u32 {
    bin % AZIMUTH_BINS
}

/// `cos(theta)` at row edge `k` (0..=8): `1 - k / 4`, exact.
#[inline]
pub fn row_edge_cos(k: u32) -> f32 {
    1.0 - k as f32 * ROW_COS_WIDTH
}

/// `sin(theta)` at row edge `k` (0..=8), from constants (twin of WGSL).
#[inline]
pub fn row_edge_sin(k: u32) -> f32 {
    match k.min(8 - k.min(8)) {
        0 => 0.0,
        1 => EDGE_SIN_1,
        2 => EDGE_SIN_2,
        3 => EDGE_SIN_3,
        _ => 1.0,
    }
}

/// Unit vector `(cos phi, sin phi)` of sector edge `k` (0..=16, `phi = k pi / 8`),
/// in the (x, z) plane: exact at the axes and diagonals.
#[inline]
pub fn sector_edge(k: u32) -> Vec2 {
    let base = match k % 4 {
        0 => Vec2::new(1.0, 0.0),
        1 => Vec2::new(COS_PI_8, SIN_PI_8),
        2 => Vec2::new(SQRT_HALF, SQRT_HALF),
        _ => Vec2::new(SIN_PI_8, COS_PI_8),
    };
    quarter_turns(base, (k / 4) % 4)
}

/// Rotates `(u, v)` (as (x, z)) by `q` quarter turns towards +phi: exact.
#[inline]
fn quarter_turns(w: Vec2, q: u32) -> Vec2 {
    match q {
        0 => w,
        1 => Vec2::new(-w.y, w.x),
        2 => Vec2::new(-w.x, -w.y),
        _ => Vec2::new(w.y, -w.x),
    }
}

/// Azimuth sector (0..16) of the horizontal vector `(x, z)`; `(0, 0)` and NaN
/// go to sector 0. Sign tests pick the quadrant, which is turned back into
/// the first one exactly (negation and swap); comparisons against
/// `tan(pi / 8)`, 1 and `1 / tan(pi / 8)` pick the sector inside it.
pub fn azimuth_sector(x: f32, z: f32) -> u32 {
    let (q, u, v) = if x > 0.0 && z >= 0.0 {
        (0, x, z)
    } else if x <= 0.0 && z > 0.0 {
        (1, z, -x)
    } else if x < 0.0 && z <= 0.0 {
        (2, -x, -z)
    } else if x >= 0.0 && z < 0.0 {
        (3, -z, x)
    } else {
        return 0;
    };
    // u > 0, v >= 0: the angle atan2(v, u) is in [0, pi / 2).
    let j = (v >= TAN_PI_8 * u) as u32 + (v >= u) as u32 + (TAN_PI_8 * v >= u) as u32;
    4 * q + j
}

/// Polar row (0..8) of `d` (any length): the number of row edges
/// `cos_k = 3/4, 1/2, ..., -3/4` with `cos(theta) <= cos_k`, each decided
/// exactly from `y^2` against `x^2 + z^2` (NaN gives some row in 0..8).
pub fn polar_row(d: Vec3) -> u32 {
    let (y, y2, h2) = (d.y, d.y * d.y, d.x * d.x + d.z * d.z);
    let le_3_4 = y <= 0.0 || 7.0 * y2 <= 9.0 * h2;
    let le_1_2 = y <= 0.0 || 3.0 * y2 <= h2;
    let le_1_4 = y <= 0.0 || 15.0 * y2 <= h2;
    let le_0 = y <= 0.0;
    let le_m1_4 = y < 0.0 && 15.0 * y2 >= h2;
    let le_m1_2 = y < 0.0 && 3.0 * y2 >= h2;
    let le_m3_4 = y < 0.0 && 7.0 * y2 >= 9.0 * h2;
    le_3_4 as u32
        + le_1_2 as u32
        + le_1_4 as u32
        + le_0 as u32
        + le_m1_4 as u32
        + le_m1_2 as u32
        + le_m3_4 as u32
}

/// Brings a direction of any finite non-zero length into a range where the
/// squares in [`polar_row`] neither overflow nor underflow, by an exact power
/// of two (so no bin changes). Unit-ish input (`max |c|` in `[2^-40, 2^40]`)
/// is returned unchanged, which keeps the CPU bit-identical with WGSL, where
/// this step does not exist. Infinite components become `±1` and the rest 0.
fn to_safe_range(d: Vec3) -> Vec3 {
    if !d.is_finite() {
        if d.is_nan() {
            return d;
        }
        let unit = |c: f32| if c.is_infinite() { c.signum() } else { 0.0 };
        return Vec3::new(unit(d.x), unit(d.y), unit(d.z));
    }
    let m = d.abs().max_element();
    const LO: f32 = 1.0 / (1u64 << 40) as f32;
    const HI: f32 = (1u64 << 40) as f32;
    if m == 0.0 || (LO..=HI).contains(&m) {
        return d;
    }
    // 2^-e with m in [2^e, 2^(e+1)); two steps so subnormal m cannot overflow
    // the scale factor.
    let mut d = d;
    let mut m = m;
    while m < LO {
        d *= HI;
        m *= HI;
    }
    while m > HI {
        d *= LO;
        m *= LO;
    }
    d
}

/// A world direction in the record frame (module docs): `(y, z, x)`.
#[inline]
pub fn to_record_frame(d: Vec3) -> Vec3 {
    Vec3::new(d.y, d.z, d.x)
}

/// A record-frame direction in the world frame: the inverse of [`to_record_frame`].
#[inline]
pub fn from_record_frame(r: Vec3) -> Vec3 {
    Vec3::new(r.z, r.x, r.y)
}

/// The bin holding world direction `d` (need not be normalised). Total: every
/// input, including the poles, the `phi = 0` seam, `-0.0`, zero, infinite and
/// NaN vectors, maps to exactly one bin in `0..128` without panicking.
pub fn dir_to_bin(d: Vec3) -> u32 {
    let d = to_safe_range(to_record_frame(d));
    bin_index(polar_row(d), azimuth_sector(d.x, d.z))
}

/// `(cos_lo, cos_hi, phi_lo, phi_hi)` of a bin (`cos_lo < cos_hi`,
/// `phi_lo < phi_hi`, radians): the bin is `cos(theta)` in `(cos_lo, cos_hi]`
/// times `phi` in `[phi_lo, phi_hi)` (closed at the poles).
pub fn bin_bounds(bin: u32) -> (f32, f32, f32, f32) {
    let (p, a) = (bin_row(bin), bin_sector(bin));
    (row_edge_cos(p + 1), row_edge_cos(p), a as f32 * SECTOR_WIDTH, (a + 1) as f32 * SECTOR_WIDTH)
}

/// Solid angle of a bin, `(cos_hi - cos_lo) (phi_hi - phi_lo)`: `pi / 32`
/// for every bin.
pub fn bin_solid_angle(bin: u32) -> f32 {
    let _ = bin;
    ROW_COS_WIDTH * SECTOR_WIDTH
}

/// `(cos phi, sin phi)` of sector `a`'s centre, `phi = (a + 1/2) pi / 8`, as (x, z).
#[inline]
fn sector_center(a: u32) -> Vec2 {
    let base = match a % 4 {
        0 => Vec2::new(COS_PI_16, SIN_PI_16),
        1 => Vec2::new(COS_3PI_16, SIN_3PI_16),
        2 => Vec2::new(SIN_3PI_16, COS_3PI_16),
        _ => Vec2::new(SIN_PI_16, COS_PI_16),
    };
    quarter_turns(base, (a / 4) % 4)
}

/// The bin's centre in its own parametrisation: middle `cos(theta)` and
/// middle `phi` (unit length, world frame).
pub fn bin_center(bin: u32) -> Vec3 {
    let (p, a) = (bin_row(bin), bin_sector(bin));
    let c = 1.0 - (p as f32 + 0.5) * ROW_COS_WIDTH;
    let s = match p.min(7 - p.min(7)) {
        0 => MID_SIN_0,
        1 => MID_SIN_1,
        2 => MID_SIN_2,
        _ => MID_SIN_3,
    };
    let h = sector_center(a);
    from_record_frame(Vec3::new(s * h.x, c, s * h.y))
}

/// `(cos t, sin t)` for `|t| <= pi / 16` by Taylor polynomials (truncation
/// error below 1e-11; same operations as WGSL).
#[inline]
fn cos_sin_small(t: f32) -> (f32, f32) {
    let t2 = t * t;
    let c = 1.0 + t2 * (-0.5 + t2 * (1.0 / 24.0 + t2 * (-1.0 / 720.0 + t2 * (1.0 / 40320.0))));
    let s = t + t * t2 * (-1.0 / 6.0 + t2 * (1.0 / 120.0 + t2 * (-1.0 / 5040.0)));
    (c, s)
}

/// A (world) direction uniform in the bin's solid angle: `cos(theta)` uniform in
/// `(cos_lo, cos_hi]` from `u.x` and `phi` uniform in `[phi_lo, phi_hi)` from
/// `u.y` (uniform in cos and phi is exactly uniform in solid angle, density
/// `1 / BIN_SOLID_ANGLE`). `u` in `[0, 1]^2`; each parameter is clamped
/// [`SAMPLE_MARGIN`] inside the bin, so `dir_to_bin(sample_in_bin(b, u)) == b`
/// for every `u`, including 0 and 1.
pub fn sample_in_bin(bin: u32, u: Vec2) -> Vec3 {
    let (p, a) = (bin_row(bin), bin_sector(bin));
    let cos_lo = row_edge_cos(p + 1);
    let c = (cos_lo + u.x * ROW_COS_WIDTH)
        .clamp(cos_lo + SAMPLE_MARGIN, cos_lo + (ROW_COS_WIDTH - SAMPLE_MARGIN));
    let s = ((1.0 - c) * (1.0 + c)).max(0.0).sqrt();
    const HALF: f32 = 0.5 * SECTOR_WIDTH - SAMPLE_MARGIN;
    let t = ((u.y - 0.5) * SECTOR_WIDTH).clamp(-HALF, HALF);
    let (ct, st) = cos_sin_small(t);
    let m = sector_center(a);
    // Rotate the sector centre by t (towards +phi for t > 0).
    let h = Vec2::new(m.x * ct - m.y * st, m.y * ct + m.x * st);
    from_record_frame(Vec3::new(s * h.x, c, s * h.y))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants_match_their_definitions() {
        use std::f64::consts::PI;
        let close = |a: f32, b: f64| assert!((a as f64 - b).abs() <= 1e-7 * b.abs().max(1.0));
        close(BIN_SOLID_ANGLE, PI / 32.0);
        close(INV_BIN_SOLID_ANGLE, 32.0 / PI);
        close(SECTOR_WIDTH, PI / 8.0);
        close(TAN_PI_8, (PI / 8.0).tan());
        close(COS_PI_16, (PI / 16.0).cos());
        close(SIN_3PI_16, (3.0 * PI / 16.0).sin());
        for k in 0..=8 {
            let c = row_edge_cos(k) as f64;
            close(row_edge_sin(k), (1.0 - c * c).sqrt());
        }
        for k in 0..=16 {
            let e = sector_edge(k);
            let phi = k as f64 * PI / 8.0;
            close(e.x, phi.cos());
            close(e.y, phi.sin());
        }
    }

    #[test]
    fn axes_and_poles() {
        assert_eq!(dir_to_bin(Vec3::Z), 0);
        assert_eq!(dir_to_bin(-Vec3::Z), 112);
        // The scenes' up axis is on the equator, at the start of sector 0.
        assert_eq!(dir_to_bin(Vec3::Y), 4 * 16);
        assert_eq!(dir_to_bin(Vec3::X), 4 * 16 + 4);
        for d in [Vec3::X, -Vec3::Y, Vec3::new(0.3, -0.2, 0.9)] {
            assert_eq!(from_record_frame(to_record_frame(d)), d);
        }
        assert_eq!(azimuth_sector(1.0, 0.0), 0);
        assert_eq!(azimuth_sector(0.0, 1.0), 4);
        assert_eq!(azimuth_sector(-1.0, 0.0), 8);
        assert_eq!(azimuth_sector(0.0, -1.0), 12);
        assert_eq!(azimuth_sector(1.0, -1e-30), 15);
        assert_eq!(azimuth_sector(1.0, -0.0), 0);
        assert_eq!(azimuth_sector(-0.0, -1.0), 12);
        assert_eq!(polar_row(Vec3::X), 4);
        assert_eq!(polar_row(Vec3::new(1.0, -0.0, 0.0)), 4);
    }
}

/// Angular distance (radians, f64) from world direction `d` to the nearest bin edge (polar
/// cone or azimuth half-plane). Bins come from comparisons in f32, so a direction within
/// rounding of an edge may land in either neighbour on another device or in another
/// precision: tests and tools use this to tell such directions from real disagreements.
pub fn edge_distance(d: Vec3) -> f64 {
    use std::f64::consts::{PI, TAU};
    let d = to_record_frame(d).as_dvec3().normalize();
    let theta = d.y.clamp(-1.0, 1.0).acos();
    let mut best = f64::INFINITY;
    for k in 0..=8 {
        let edge = (1.0 - k as f64 / 4.0).acos();
        best = best.min((theta - edge).abs());
    }
    let s = (d.x * d.x + d.z * d.z).sqrt();
    if s > 0.0 {
        let mut phi = d.z.atan2(d.x);
        if phi < 0.0 {
            phi += TAU;
        }
        let step = PI / 8.0;
        let off = phi - (phi / step).round() * step;
        // Distance on the sphere to the half-plane is about s * |offset|.
        best = best.min(s * off.abs());
    }
    best
}

/// A uniform direction on the sphere from two uniforms in [0, 1) (z = 1 - 2 u.x, phi =
/// 2 pi u.y): the directions tests and tools spread over every bin.
pub fn uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * u.y;
    Vec3::new(r * phi.cos(), z, r * phi.sin())
}

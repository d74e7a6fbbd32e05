//! Quantisation of a bin's incoming radiance (one f32, e.g. luminance) to a
//! 4-bit level relative to the voxel's brightest bin, and back to a sampling
//! weight.
//!
//! Unbiasedness never depends on the curve: the tracer samples a defensive
//! mixture `alpha * p_guide + (1 - alpha) * p_bsdf` and divides by its exact
//! density, so the curve only decides how well the guide matches the light
//! (a zeroed lit bin is still reached through the BSDF component).
//!
//! # Curves (`r = x / max`, level 0 is weight 0)
//!
//! - [`Curve::Linear`]: `level = round(15 r)`, weight `level / 15`. Bins
//!   below `r = 1/30` become 0 (not sampled by the guide).
//! - [`Curve::LinearFloor`]: the same, but every bin with `x > 0` gets at
//!   least level 1, so no lit direction is zeroed (weight >= 1/15 of the max).
//! - [`Curve::Log`] (default): one level per octave,
//!   `level = clamp(15 + round(log2 r), 1, 15)` for `x > 0`, weight
//!   `2^(level - 15)`: 15 levels cover a dynamic range of `2^-14` (6e-5);
//!   anything dimmer but lit keeps level 1.
//!
//! Levels are computed by comparing `x` with `max` times fixed thresholds
//! (`(2j - 1) / 30` for the linear curves, `2^-(i + 1/2)` for the log curve),
//! never with `log2` or a division, and weights are exact multiples / powers
//! of two: the WGSL twins (`record_quantize`, `record_weight`) give the same
//! levels and weights bit for bit. Rounding is half up in `r` (linear) or in
//! `log2 r` (log).
//!
//! # Why the log curve (measured)
//!
//! `cargo run --release -p record --example curves` measures the variance
//! factor `V = (int f^2 / p) / (int f)^2` of the guide pdf `p` for the
//! integrand `f = L cos+` (1 is perfect importance sampling), by quadrature
//! over 2^20 spherical-Fibonacci points, averaged over 8 shading normals, for
//! synthetic radiance fields `L`. The record holds each bin's mean `L` (what
//! ideal cone tracing would store); `f32 bins` is that mean unquantised (the
//! best a 16 x 8 bin guide can do), `cosine` is BSDF sampling alone.
//! `log k` has `k` levels per octave (only `k = 1` is implemented as a
//! curve: the others are the example's what-ifs).
//!
//! Pure guide sampling (alpha = 1; `inf` = a lit bin was zeroed), bins with
//! their pole at world +Z (see [`crate::bins`]):
//!
//! ```text
//! field                 f32 bins   linear lin-floor   log k=1   log k=2   log k=3    cosine
//! sun 3deg + ambient      17.945      inf    32.883    20.904    17.082    22.255   160.330
//! lamp 10deg + ambient     2.412    2.435     2.435     2.529     2.391     2.426     8.555
//! two peaks                4.044      inf     5.456     4.417     4.032     4.470    31.176
//! uniform                  1.466    1.466     1.466     1.466     1.466     1.466     1.000
//! sky gradient             1.531    1.520     1.520     1.576     1.565     1.541     1.936
//! hdr (1e6 : 1)           64.332      inf   165.328    61.751    87.081   138.723  1320.150
//! lamp + lit wall          3.256      inf     4.316     3.539     3.256     3.647    28.581
//! ```
//!
//! Defensive mixture, alpha = 0.5 with cosine-weighted BSDF sampling:
//!
//! ```text
//! field                 f32 bins   linear lin-floor   log k=1   log k=2   log k=3
//! sun 3deg + ambient      28.407   18.586    45.926    31.503    27.493    34.360
//! lamp 10deg + ambient     2.871    2.922     2.922     3.045     2.827     2.890
//! two peaks                5.738    4.339     8.114     6.388     5.624     6.615
//! uniform                  1.141    1.141     1.141     1.141     1.141     1.141
//! sky gradient             1.369    1.384     1.384     1.408     1.357     1.371
//! hdr (1e6 : 1)           92.908  130.708   237.276    93.269   118.357   195.048
//! lamp + lit wall          4.463    3.930     6.536     4.979     4.535     5.501
//! ```
//!
//! One level per octave is never far from the unquantised bins (worst:
//! +16% on "sun" and +12% on "lamp + lit wall", alpha = 1 / 0.5) and is the
//! only curve without a bad case: the linear curves lose the dim bins of
//! high-dynamic-range fields (hdr: 131 and 237 against 93), `k = 2` and
//! `k = 3` run out of range (hdr: 118, 195). Linear wins the sun, two-peak
//! and lamp + wall fields at alpha = 0.5 (by 21-41%) by dropping the dim
//! bins altogether (the BSDF half covers them), but is unusable without the
//! mixture (infinite variance at alpha = 1) and 1.4x worse on hdr; the floor
//! variant is the worst everywhere. Hence [`Curve::DEFAULT`] = [`Curve::Log`].
//! (With the pole at +Y, as before, the same ranking held; the sun field's
//! source then sat inside a bin rather than on a row edge, hence its lower
//! numbers there: 5.5 for f32 bins at alpha = 1.)
//! The weights are also exact powers of two (`ldexp` on the GPU).
//! `tests/curves.rs` re-checks these conclusions at lower resolution.

// The f32 constants are written as their exact decimal values, character for
// character the same as in shaders/record.wgsl.
#![allow(clippy::excessive_precision)]

use crate::bins::BIN_COUNT;
use crate::bins::SQRT_HALF;
use crate::pack::{IrradianceRecord, MAX_LEVEL};

/// `1 / 15` as f32 (linear weights are `level * INV_15`, as in WGSL).
pub const INV_15: f32 = 0.066_666_670_143_604_278_564_453_125;
/// `1 / 30` as f32 (linear thresholds are `(2j - 1) * INV_30`, as in WGSL).
pub const INV_30: f32 = 0.033_333_335_071_802_139_282_226_562_5;

/// How radiance maps to levels and levels to weights.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Curve {
    /// `round(15 x / max)`; dim bins may become 0.
    Linear,
    /// Linear, but `x > 0` gives at least level 1.
    LinearFloor,
    /// One level per octave below the max, lit bins at least level 1.
    #[default]
    Log,
}

impl Curve {
    /// The measured default (see the module docs).
    pub const DEFAULT: Curve = Curve::Log;
    /// Every curve, in [`Curve::id`] order.
    pub const ALL: [Curve; 3] = [Curve::Linear, Curve::LinearFloor, Curve::Log];

    /// The WGSL constant for this curve (`RECORD_CURVE_LINEAR` = 0,
    /// `RECORD_CURVE_LINEAR_FLOOR` = 1, `RECORD_CURVE_LOG` = 2).
    pub const fn id(self) -> u32 {
        match self {
            Curve::Linear => 0,
            Curve::LinearFloor => 1,
            Curve::Log => 2,
        }
    }

    /// Inverse of [`Curve::id`].
    pub const fn from_id(id: u32) -> Option<Curve> {
        match id {
            0 => Some(Curve::Linear),
            1 => Some(Curve::LinearFloor),
            2 => Some(Curve::Log),
            _ => None,
        }
    }

    /// Short name for reports (`linear`, `linear-floor`, `log`).
    pub const fn name(self) -> &'static str {
        match self {
            Curve::Linear => "linear",
            Curve::LinearFloor => "linear-floor",
            Curve::Log => "log",
        }
    }
}

/// Level (0..=15) of a bin with radiance `x` in a voxel whose brightest bin
/// has `max`. `x <= 0`, NaN, or `max <= 0` / NaN give 0; `x >= max` gives 15.
pub fn quantize(x: f32, max: f32, curve: Curve) -> u8 {
    if x.is_nan() || max.is_nan() || x <= 0.0 || max <= 0.0 {
        return 0;
    }
    match curve {
        Curve::Linear | Curve::LinearFloor => {
            let mut level = 0u8;
            for j in 1..=MAX_LEVEL as u32 {
                if x >= max * ((2 * j - 1) as f32 * INV_30) {
                    level += 1;
                }
            }
            if curve == Curve::LinearFloor { level.max(1) } else { level }
        }
        Curve::Log => {
            let mut level = MAX_LEVEL;
            for i in 0..(MAX_LEVEL as u32 - 1) {
                if x < max * (SQRT_HALF * pow2(-(i as i32))) {
                    level -= 1;
                }
            }
            level
        }
    }
}

/// Sampling weight of a level (proportional to the bin's estimated radiance
/// relative to the max; level 0 is 0, level 15 is 1).
pub fn dequantize(level: u8, curve: Curve) -> f32 {
    let level = level.min(MAX_LEVEL);
    match curve {
        Curve::Linear | Curve::LinearFloor => level as f32 * INV_15,
        Curve::Log => {
            if level == 0 {
                0.0
            } else {
                pow2(level as i32 - MAX_LEVEL as i32)
            }
        }
    }
}

/// `2^e` for `e` in the normal range, exact (`ldexp(1.0, e)` in WGSL).
#[inline]
fn pow2(e: i32) -> f32 {
    debug_assert!((-126..=127).contains(&e));
    f32::from_bits(((e + 127) as u32) << 23)
}

/// The brightest finite bin of `radiance` (0 if none is positive).
pub fn max_radiance(radiance: &[f32; BIN_COUNT as usize]) -> f32 {
    radiance.iter().copied().filter(|x| x.is_finite()).fold(0.0, f32::max)
}

/// A record from 128 bin radiances (bin order), relative to their maximum.
/// Non-finite or negative bins give level 0 (an infinite bin is treated as
/// missing data rather than as the maximum).
pub fn quantize_bins(radiance: &[f32; BIN_COUNT as usize], curve: Curve) -> IrradianceRecord {
    let max = max_radiance(radiance);
    let mut r = IrradianceRecord::EMPTY;
    for (b, &x) in radiance.iter().enumerate() {
        let x = if x.is_finite() { x } else { 0.0 };
        r.set(b as u32, quantize(x, max, curve));
    }
    r
}

/// The dequantised weight of every bin of a record.
pub fn weights(record: &IrradianceRecord, curve: Curve) -> [f32; BIN_COUNT as usize] {
    std::array::from_fn(|b| dequantize(record.get(b as u32), curve))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_rounds_half_up_relative_to_max() {
        let c = Curve::Linear;
        assert_eq!(quantize(1.0, 1.0, c), 15);
        assert_eq!(quantize(2.0, 1.0, c), 15);
        assert_eq!(quantize(0.5, 1.0, c), 8); // 7.5 -> 8
        assert_eq!(quantize(0.49, 1.0, c), 7);
        assert_eq!(quantize(0.02, 1.0, c), 0);
        assert_eq!(quantize(0.02, 1.0, Curve::LinearFloor), 1);
        assert_eq!(quantize(0.0, 1.0, Curve::LinearFloor), 0);
        for l in 0..=15u8 {
            let x = l as f32 / 15.0;
            assert_eq!(quantize(x, 1.0, c), l);
            assert_eq!(quantize(x * 4096.0, 4096.0, c), l, "scale invariant");
            assert!((dequantize(l, c) - x).abs() < 1e-6);
        }
    }

    #[test]
    fn log_is_one_level_per_octave() {
        let c = Curve::Log;
        for l in 1..=15u8 {
            let x = (l as f32 - 15.0).exp2();
            assert_eq!(quantize(x, 1.0, c), l, "2^{}", l as i32 - 15);
            assert_eq!(quantize(x * 3.0, 3.0, c), l);
            assert_eq!(dequantize(l, c), x);
        }
        // Half-way in log2 rounds up.
        assert_eq!(quantize(SQRT_HALF, 1.0, c), 15);
        assert_eq!(quantize(0.7, 1.0, c), 14);
        assert_eq!(quantize(1e-30, 1.0, c), 1);
        assert_eq!(quantize(f32::MIN_POSITIVE / 4.0, 1.0, c), 1);
        assert_eq!(dequantize(0, c), 0.0);
    }

    #[test]
    fn bad_inputs_give_level_zero() {
        for c in Curve::ALL {
            assert_eq!(quantize(f32::NAN, 1.0, c), 0);
            assert_eq!(quantize(1.0, f32::NAN, c), 0);
            assert_eq!(quantize(-1.0, 1.0, c), 0);
            assert_eq!(quantize(1.0, 0.0, c), 0);
            assert_eq!(quantize(f32::INFINITY, f32::INFINITY, c), 15);
            assert_eq!(Curve::from_id(c.id()), Some(c));
        }
        let mut x = [0.0f32; 128];
        x[3] = f32::NAN;
        x[4] = f32::INFINITY;
        x[5] = 2.0;
        x[6] = 1.0;
        let r = quantize_bins(&x, Curve::Log);
        assert_eq!((r.get(3), r.get(4), r.get(5), r.get(6), r.get(0)), (0, 0, 15, 14, 0));
        assert!(quantize_bins(&[0.0; 128], Curve::Log).is_empty());
    }

    #[test]
    fn levels_are_monotone_in_radiance() {
        for c in Curve::ALL {
            let mut last = 0;
            for i in 0..20000 {
                let x = (i as f32 / 20000.0).powi(3);
                let l = quantize(x, 1.0, c);
                assert!(l >= last, "{c:?} {x}");
                last = l;
            }
            assert_eq!(last, 15);
        }
    }
}

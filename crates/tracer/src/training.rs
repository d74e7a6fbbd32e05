//! The learning guide's training buffer as the path tracer writes it (`shaders/training.wgsl`,
//! ARCHITECTURE.md § 3.10): per voxel, the frame's fixed-point sums that atomic adds in any
//! order leave with the same bits. The layout constants and the scalar functions are the Rust
//! twins of the WGSL ones (constants checked through naga in `guide/tests/constants.rs`,
//! functions on the GPU in `guide/tests/learn.rs`).

/// u32 words per voxel.
pub const STRIDE: u32 = 528;
/// Bin b's (lo, hi) sum of L / p at `BINS + 2 b`.
pub const BINS: u32 = 0;
/// Bin b's (lo, hi) sum of 1 / p at `WEIGHTS + 2 b`.
pub const WEIGHTS: u32 = 256;
/// The (lo, hi) sample count.
pub const COUNT: u32 = 512;
/// Candidate k's (lo, hi) second moment at `MOMENTS + 2 k`.
pub const MOMENTS: u32 = 514;
/// The exponents of the fixed point of the bins, the moments and the weights (i32 bits).
pub const EXPONENTS: u32 = 524;
/// Candidate mixture weights: `alpha(k)` for k in 0..ALPHAS.
pub const ALPHAS: u32 = 5;
/// The largest candidate: below 1, so that every direction with a non-zero integrand keeps a
/// non-zero density however poor the record.
pub const MAX_ALPHA: f32 = 0.9;
/// Training vertices a path keeps (its first ones inside the grid).
pub const VERTICES: u32 = 8;
/// One path in this many (by pixel index plus frame) adds the candidates' second moments: five
/// atomic adds a vertex were most of the splat's cost, and the choice of alpha needs only the
/// moments' ratios.
pub const MOMENT_STRIDE: u32 = 4;
/// One workgroup in this many (by workgroup index plus frame) trains in a frame, so every
/// pixel trains once in `GROUP_STRIDE` frames. The choice is uniform over a workgroup (a
/// whole number of SIMD groups, on lavapipe and on GPUs alike), so most SIMD groups have no
/// training work at all, where before nearly every group had a lane with some: training cost
/// a learning frame 3-34 % of an unguided one when every path trained, and the learner's
/// estimates only need their samples to add up over frames.
pub const GROUP_STRIDE: u32 = 4;
/// A voxel's mean training sample sits at 2^TARGET_BITS in fixed point: 2^12 of headroom
/// below u32's saturation for outliers, and 20 bits of resolution below the mean.
pub const TARGET_BITS: i32 = 20;

/// Bytes of a voxel's training sums.
pub const VOXEL_BYTES: u64 = STRIDE as u64 * 4;

/// Candidate mixture weight k.
pub fn alpha(k: u32) -> f32 {
    MAX_ALPHA * k as f32 / (ALPHAS - 1) as f32
}

/// `x * 2^e` rounded to the nearest integer and saturated to `[0, 2^32 - 256]`; NaN and
/// `x <= 0` give 0 (WGSL `train_fixed`). The negated comparisons send NaN to those branches.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub fn fixed(x: f32, e: i32) -> u32 {
    if !(x > 0.0) {
        return 0;
    }
    let y = x * 2f32.powi(e);
    if !(y < 4294967040.0) {
        return 4294967040;
    }
    (y + 0.5) as u32
}

/// A (lo, hi) pair as f32, over 2^e (WGSL `train_value`).
pub fn value(lo: u32, hi: u32, e: i32) -> f32 {
    (hi as f32 * 4294967296.0 + lo as f32) * 2f32.powi(-e)
}

/// A voxel's training sums before any frame: zero sums, every exponent at `TARGET_BITS`
/// (the learn pass sets them from the voxel's own magnitudes after its first samples).
pub fn initial_voxel() -> [u32; STRIDE as usize] {
    let mut v = [0u32; STRIDE as usize];
    v[EXPONENTS as usize] = TARGET_BITS as u32;
    v[EXPONENTS as usize + 1] = TARGET_BITS as u32;
    v[EXPONENTS as usize + 2] = TARGET_BITS as u32;
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_point_rounds_saturates_and_refuses_nan() {
        assert_eq!(fixed(1.0, 20), 1 << 20);
        assert_eq!(fixed(1.4, 0), 1);
        assert_eq!(fixed(1.6, 0), 2);
        assert_eq!(fixed(f32::NAN, 0), 0);
        assert_eq!(fixed(-3.0, 0), 0);
        assert_eq!(fixed(f32::INFINITY, 0), 4294967040);
        assert_eq!(fixed(1e30, 20), 4294967040);
        assert_eq!(value(5, 1, 0), 4294967301.0);
        assert_eq!(value(1 << 20, 0, 20), 1.0);
    }

    #[test]
    fn candidates_span_zero_to_max() {
        let a: Vec<f32> = (0..ALPHAS).map(alpha).collect();
        assert_eq!(a.first(), Some(&0.0));
        assert_eq!(a.last(), Some(&MAX_ALPHA));
        assert!(a.windows(2).all(|w| w[0] < w[1]));
    }
}

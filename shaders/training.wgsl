// The learning guide's training buffer (ARCHITECTURE.md § 3.10): what the path tracer adds
// per voxel in one frame, as fixed-point sums, so that atomic adds in any order give the same
// bits. Rust twin: tracer::training (layout, alphas, fixed point). The path tracer adds
// (pathtrace.wgsl, splat_training); the learn pass (learn.wgsl) folds and clears.
//
// Per voxel TRAIN_STRIDE u32, each sum a 64-bit (lo, hi) pair:
//   [TRAIN_BINS + 2b]       bin b's sum of L / p (the bin integral's estimate, times 2^e_bins)
//   [TRAIN_WEIGHTS + 2b]    bin b's sum of 1 / p (its solid angle's estimate, times 2^e_weights)
//   [TRAIN_COUNT]           training samples (lo, hi)
//   [TRAIN_MOMENTS + 2k]    second moment of candidate alpha k (times 2^e_moments)
//   [TRAIN_EXPONENTS]       e_bins, e_moments, e_weights (i32 bits): set by the learn pass for
//                           the next frame from this voxel's own magnitudes, so the fixed point
//                           has the same relative precision in a dim voxel as in a bright one

const TRAIN_STRIDE: u32 = 528u;
const TRAIN_BINS: u32 = 0u;
const TRAIN_WEIGHTS: u32 = 256u;
const TRAIN_COUNT: u32 = 512u;
const TRAIN_MOMENTS: u32 = 514u;
const TRAIN_EXPONENTS: u32 = 524u;
// Candidate mixture weights whose second moments are tracked: 0, ..., TRAIN_MAX_ALPHA.
const TRAIN_ALPHAS: u32 = 5u;
const TRAIN_MAX_ALPHA: f32 = 0.9;
// Training vertices kept per path (the first ones inside the grid).
const TRAIN_VERTICES: u32 = 8u;
// One path in this many adds the candidates' second moments (pathtrace.wgsl, splat_training).
const TRAIN_MOMENT_STRIDE: u32 = 4u;
// One workgroup in this many trains in a frame, a different one each frame (pathtrace.wgsl,
// main): the choice is uniform over a workgroup, so most SIMD groups have no training work.
const TRAIN_GROUP_STRIDE: u32 = 4u;
// The fixed point puts a voxel's mean sample at 2^TRAIN_TARGET_BITS, leaving 2^12 of headroom
// below u32's saturation for outliers.
const TRAIN_TARGET_BITS: i32 = 20;

fn train_alpha(k: u32) -> f32 {
    return TRAIN_MAX_ALPHA * f32(k) / f32(TRAIN_ALPHAS - 1u);
}

// x * 2^e rounded to the nearest integer, saturated to [0, 2^32 - 256]; NaN and x <= 0 give 0.
fn train_fixed(x: f32, e: i32) -> u32 {
    if (!(x > 0.0)) {
        return 0u;
    }
    let y = ldexp(x, e);
    if (!(y < 4294967040.0)) {
        return 4294967040u;
    }
    return u32(y + 0.5);
}

// A (lo, hi) fixed-point pair as f32, divided by 2^e.
fn train_value(lo: u32, hi: u32, e: i32) -> f32 {
    return ldexp(f32(hi) * 4294967296.0 + f32(lo), -e);
}

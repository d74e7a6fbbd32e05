// The learning guide's update (ARCHITECTURE.md § 3.10), one thread per voxel, after every
// frame: folds the frame's training sums (training.wgsl) into the voxel's running state,
// clears them, sets the next frame's fixed-point exponents, blends the VCT prior with the
// learned bin integrals by their sample counts, requantizes the blend into the 64-byte record
// the tracer samples, and writes the voxel's alpha (the candidate of smallest estimated second
// moment) and its learned irradiance per axis (the next vertex's bootstrapped training target,
// pathtrace.wgsl) beside its record totals (totals.wgsl). Rust side: guide::learn (LearnParams layout test,
// CPU twin `learn_cpu` of the whole update).
//
// Per voxel the state is LEARN_STATE_STRIDE f32: [0..128) the bins' sums of L / p over all
// frames so far, [128..256) their sums of 1 / p, [256] the sample count,
// [257..257 + TRAIN_ALPHAS) the candidates' summed second moments.

#import record
#import training
#import totals

struct LearnParams {
    voxel_count: u32,
    curve: u32,
    // Alpha until a voxel has min_alpha_samples samples.
    alpha: f32,
    // How many samples the VCT prior counts for in the blend.
    prior_samples: f32,
    min_alpha_samples: f32,
    // Samples a voxel needs before its learned irradiance serves as a training target.
    bootstrap_min_samples: f32,
    pad1: u32,
    pad2: u32,
}

const LEARN_STATE_STRIDE: u32 = 264u;
const LEARN_STATE_WEIGHTS: u32 = 128u;
const LEARN_STATE_COUNT: u32 = 256u;
const LEARN_STATE_MOMENTS: u32 = 257u;
// 1 once the pass has written the voxel's record from its state.
const LEARN_STATE_WRITTEN: u32 = 262u;
// Exponents are kept where ldexp of any f32 sum stays finite.
const LEARN_MAX_EXPONENT: i32 = 100;

@group(0) @binding(0) var<uniform> lp: LearnParams;
@group(0) @binding(1) var<storage, read_write> training: array<u32>;
@group(0) @binding(2) var<storage, read_write> state: array<f32>;
@group(0) @binding(3) var<storage, read> prior: array<IrradianceRecord>;
@group(0) @binding(4) var<storage, read_write> records: array<IrradianceRecord>;
@group(0) @binding(5) var<storage, read_write> totals: array<f32>;

// The pair at i as f32 over 2^e, and cleared for the next frame.
fn take_pair(i: u32, e: i32) -> f32 {
    let x = train_value(training[i], training[i + 1u], e);
    training[i] = 0u;
    training[i + 1u] = 0u;
    return x;
}

// The exponent that puts `mean` at 2^TRAIN_TARGET_BITS; `current` when there is no mean.
fn learn_exponent(mean: f32, current: i32) -> i32 {
    if (!(mean > 0.0) || !(mean < 3.4e38)) {
        return current;
    }
    return clamp(TRAIN_TARGET_BITS - frexp(mean).exp, -LEARN_MAX_EXPONENT, LEARN_MAX_EXPONENT);
}

// A bin's mean radiance: its sum of L / p over its sum of 1 / p (a ratio estimator: both
// divide by the density, so it is the bin's integral over its solid angle, and the variance
// of 1 / p cancels); 0 for a bin no sample reached.
fn mean_radiance(s: f32, w: f32) -> f32 {
    return select(0.0, s / w, w > 0.0);
}

// Blend weight of bin b: prior and learned distributions, each normalised over the sphere,
// mixed by their sample counts (n0 for the prior, n for the learned mean radiances).
fn blend(prior_w: f32, prior_sum: f32, n0: f32, s: f32, total: f32, n: f32) -> f32 {
    var x = 0.0;
    if (n0 > 0.0) {
        x += n0 * (prior_w / prior_sum);
    }
    if (n > 0.0) {
        x += n * (s / total);
    }
    if (!(n0 + n > 0.0)) {
        return 0.0;
    }
    return x / (n0 + n);
}

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    let v = gid.x + 65535u * 64u * gid.y;
    if (v >= lp.voxel_count) {
        return;
    }
    let tb = v * TRAIN_STRIDE;
    let sb = v * LEARN_STATE_STRIDE;
    // A voxel that got no sample this frame keeps the record it has: every kept vertex adds to
    // the count, so all its sums are zero, folding them changes nothing, and the record and
    // alpha are functions of the state and the prior alone. Exact, and it leaves empty space
    // and the surfaces no path reached out of the pass.
    let no_samples = training[tb + TRAIN_COUNT] == 0u && training[tb + TRAIN_COUNT + 1u] == 0u;
    if (no_samples && state[sb + LEARN_STATE_WRITTEN] != 0.0) {
        return;
    }
    let e_bins = bitcast<i32>(training[tb + TRAIN_EXPONENTS]);
    let e_moments = bitcast<i32>(training[tb + TRAIN_EXPONENTS + 1u]);
    let e_weights = bitcast<i32>(training[tb + TRAIN_EXPONENTS + 2u]);

    // Fold the frame into the state.
    let frame_n = take_pair(tb + TRAIN_COUNT, 0);
    var frame_total = 0.0;
    var frame_weight = 0.0;
    var total = 0.0;
    for (var b = 0u; b < RECORD_BIN_COUNT; b++) {
        let x = take_pair(tb + TRAIN_BINS + 2u * b, e_bins);
        frame_total += x;
        let s = state[sb + b] + x;
        state[sb + b] = s;
        let y = take_pair(tb + TRAIN_WEIGHTS + 2u * b, e_weights);
        frame_weight += y;
        let w = state[sb + LEARN_STATE_WEIGHTS + b] + y;
        state[sb + LEARN_STATE_WEIGHTS + b] = w;
        total += mean_radiance(s, w);
    }
    let n = state[sb + LEARN_STATE_COUNT] + frame_n;
    state[sb + LEARN_STATE_COUNT] = n;
    var frame_moment = 0.0;
    var best = 0u;
    var best_moment = 0.0;
    for (var k = 0u; k < TRAIN_ALPHAS; k++) {
        let x = take_pair(tb + TRAIN_MOMENTS + 2u * k, e_moments);
        frame_moment = max(frame_moment, x);
        let m = state[sb + LEARN_STATE_MOMENTS + k] + x;
        state[sb + LEARN_STATE_MOMENTS + k] = m;
        if (k == 0u || m < best_moment) {
            best = k;
            best_moment = m;
        }
    }
    if (frame_n > 0.0) {
        training[tb + TRAIN_EXPONENTS] = bitcast<u32>(learn_exponent(frame_total / frame_n, e_bins));
        training[tb + TRAIN_EXPONENTS + 1u] =
            bitcast<u32>(learn_exponent(frame_moment / frame_n, e_moments));
        training[tb + TRAIN_EXPONENTS + 2u] = bitcast<u32>(learn_exponent(frame_weight / frame_n, e_weights));
    }

    // The record: the blend, quantized relative to its brightest bin.
    let pr = prior[v];
    var prior_sum = 0.0;
    for (var b = 0u; b < RECORD_BIN_COUNT; b++) {
        prior_sum += record_weight(record_level(pr, b), lp.curve);
    }
    let n0 = select(0.0, lp.prior_samples, prior_sum > 0.0);
    let nl = select(0.0, n, total > 0.0);
    var x: array<f32, RECORD_BIN_COUNT>;
    var max_x = 0.0;
    // Per axis: the cosine-weighted sum of the sampled bins' mean radiances and their cosines.
    var lit: array<f32, 6>;
    var seen: array<f32, 6>;
    for (var b = 0u; b < RECORD_BIN_COUNT; b++) {
        let w = state[sb + LEARN_STATE_WEIGHTS + b];
        let r = mean_radiance(state[sb + b], w);
        x[b] = blend(record_weight(record_level(pr, b), lp.curve), prior_sum, n0, r, total, nl);
        max_x = max(max_x, x[b]);
        if (w > 0.0) {
            let center = record_bin_center(b);
            for (var a = 0u; a < 6u; a++) {
                let c = record_center_axis_cos(center, a);
                lit[a] += r * c;
                seen[a] += c;
            }
        }
    }
    var rec = IrradianceRecord(array<vec4u, 4>(vec4u(0u), vec4u(0u), vec4u(0u), vec4u(0u)));
    for (var b = 0u; b < RECORD_BIN_COUNT; b++) {
        record_set_level(&rec, b, record_quantize(x[b], max_x, lp.curve));
    }
    records[v] = rec;
    state[sb + LEARN_STATE_WRITTEN] = 1.0;
    totals[TOTALS_PER_VOXEL * v + TOTALS_ALPHA] = select(lp.alpha, train_alpha(best), n >= lp.min_alpha_samples);
    store_irradiance(v, lit, seen, n >= lp.bootstrap_min_samples);
}

// The learned irradiance of each axis's hemisphere (record_axis_cos is 0 off its mask): pi
// times the cosine-weighted mean radiance of the bins a sample reached (`lit` over `seen`), so
// a bin none reached yet (the horizon's, under cosine sampling) counts as their mean, not as
// dark. From the raw mean radiances, not the blend: the bootstrapped target needs the
// radiance's scale, which the prior's 4-bit levels do not carry.
fn store_irradiance(v: u32, lit: array<f32, 6>, seen: array<f32, 6>, trained: bool) {
    for (var a = 0u; a < 6u; a++) {
        let e = select(TOTALS_NO_IRRADIANCE, PI * lit[a] / seen[a], trained && seen[a] > 0.0);
        totals[TOTALS_PER_VOXEL * v + TOTALS_IRRADIANCE + a] = e;
    }
}

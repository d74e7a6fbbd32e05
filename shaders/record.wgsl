// Irradiance records: 16 azimuth x 8 polar direction bins, 4 bits each
// (64 bytes per voxel), and the guided sampler with its exact pdf.
// Rust twin: crates/record (same operations in the same order; integers and
// bins match bit for bit, floats to ~1e-6; tested in
// crates/gpu/tests/record.rs). The reasoning behind each function is
// in the twin's docs; the conventions:
//
// - Bins live in the record frame (x', y', z') = world (y, z, x), whose pole
//   is world +Z (record_to_frame). Polar angle from +y', row p (0..8) =
//   cos(theta) in (1 - (p+1)/4, 1 - p/4]; azimuth phi = atan2(z', x') in
//   [0, 2 pi), sector a (0..16) = phi in [a pi/8, (a+1) pi/8). Bin b =
//   p * 16 + a; every bin covers pi/32 sr. Poles go to sector 0 (world +Z =
//   bin 0, -Z = bin 112). Functions taking or returning directions use world.
// - Bin b's level is bits 4*(b%8).. of word b/8; word w is words[w/4][w%4].
//
// Using it: the including shader declares the buffer itself, e.g.
//     @group(1) @binding(3) var<storage, read> records: array<IrradianceRecord>;
// and passes a copy of one record (64 bytes, four 16-byte loads) by value:
//     let rec = records[voxel];
//     let g = record_prepare(rec, n, curve);      // once per path vertex
//     let alpha_v = record_effective_alpha(alpha, g);
//     ... record_sample(rec, g, u3) / record_pdf(rec, g, dir) ...
//     pdf = record_mixture_pdf(alpha_v, p_guide, p_bsdf);
// record_prepare walks the 128 bins once (16 words x 8 nibbles) plus 16 x 9
// multiply-adds for the mask; record_sample walks them again for the group
// sums, then at most 16 groups and 8 bins (the path tracer reads the group
// sums instead); record_pdf is O(1) given the prepared guide.
// Nothing here needs a transcendental function: bins come from comparisons,
// sector directions from constants, in-bin offsets from a short polynomial,
// weights from ldexp. WGSL inputs are assumed finite with max |component| in
// [2^-40, 2^40] (the Rust twin also rescales outside that range); any input
// still yields a valid bin.

#import constants

struct IrradianceRecord {
    words: array<vec4u, 4>,
}

// A record prepared for one shading normal: which bins have a direction
// above the surface (bit b % 32 of mask[b / 32]) and the masked weight sum.
struct RecordGuide {
    mask: vec4u,
    total: f32,
    curve: u32,
}

// pdf == 0 means "no sample" (empty guide); dir is then vec3f(0).
struct RecordSample {
    dir: vec3f,
    pdf: f32,
    bin: u32,
}

const RECORD_AZIMUTH_BINS: u32 = 16u;
const RECORD_POLAR_BINS: u32 = 8u;
const RECORD_BIN_COUNT: u32 = 128u;
const RECORD_MAX_LEVEL: u32 = 15u;

// Quantisation curves (Rust: record::Curve::id). LOG is the measured default.
const RECORD_CURVE_LINEAR: u32 = 0u;
const RECORD_CURVE_LINEAR_FLOOR: u32 = 1u;
const RECORD_CURVE_LOG: u32 = 2u;
const RECORD_CURVE_DEFAULT: u32 = 2u;

// f32 constants written as their exact decimal values (identical to Rust's).
const RECORD_BIN_SOLID_ANGLE: f32 = 0.098174773156642913818359375;
const RECORD_INV_BIN_SOLID_ANGLE: f32 = 10.18591594696044921875;
const RECORD_ROW_COS_WIDTH: f32 = 0.25;
const RECORD_SECTOR_WIDTH: f32 = 0.3926990926265716552734375;
const RECORD_SAMPLE_MARGIN: f32 = 0.0000019073486328125;
const RECORD_TAN_PI_8: f32 = 0.4142135679721832275390625;
const RECORD_COS_PI_8: f32 = 0.92387950420379638671875;
const RECORD_SIN_PI_8: f32 = 0.3826834261417388916015625;
const RECORD_SQRT_HALF: f32 = 0.707106769084930419921875;
const RECORD_COS_PI_16: f32 = 0.98078525066375732421875;
const RECORD_SIN_PI_16: f32 = 0.1950903236865997314453125;
const RECORD_COS_3PI_16: f32 = 0.831469595432281494140625;
const RECORD_SIN_3PI_16: f32 = 0.55557024478912353515625;
const RECORD_EDGE_SIN_1: f32 = 0.661437809467315673828125;
const RECORD_EDGE_SIN_2: f32 = 0.866025388240814208984375;
const RECORD_EDGE_SIN_3: f32 = 0.96824586391448974609375;
const RECORD_MID_SIN_0: f32 = 0.484122931957244873046875;
const RECORD_MID_SIN_1: f32 = 0.78062474727630615234375;
const RECORD_MID_SIN_2: f32 = 0.927024781703948974609375;
const RECORD_MID_SIN_3: f32 = 0.9921567440032958984375;
const RECORD_INV_15: f32 = 0.066666670143604278564453125;
const RECORD_INV_30: f32 = 0.0333333350718021392822265625;
// The learning guide's lookup jitter box, in voxels (record::lookup::LOOKUP_WIDTH, 1 / sqrt(2)).
const RECORD_LOOKUP_WIDTH: f32 = 0.707106769084930419921875;

// ---- bins ----------------------------------------------------------------

fn record_bin_index(row: u32, sector: u32) -> u32 {
    return row * RECORD_AZIMUTH_BINS + sector;
}

fn record_bin_row(bin: u32) -> u32 {
    return (bin / RECORD_AZIMUTH_BINS) % RECORD_POLAR_BINS;
}

fn record_bin_sector(bin: u32) -> u32 {
    return bin % RECORD_AZIMUTH_BINS;
}

// cos(theta) at row edge k (0..=8): 1 - k/4, exact.
fn record_row_edge_cos(k: u32) -> f32 {
    return 1.0 - f32(k) * RECORD_ROW_COS_WIDTH;
}

// sin(theta) at row edge k (0..=8).
fn record_row_edge_sin(k: u32) -> f32 {
    let j = min(k, 8u - min(k, 8u));
    var s = 1.0;
    if (j == 0u) {
        s = 0.0;
    } else if (j == 1u) {
        s = RECORD_EDGE_SIN_1;
    } else if (j == 2u) {
        s = RECORD_EDGE_SIN_2;
    } else if (j == 3u) {
        s = RECORD_EDGE_SIN_3;
    }
    return s;
}

// Rotates (x, z) by q quarter turns towards +phi (exact).
fn record_quarter_turns(w: vec2f, q: u32) -> vec2f {
    switch (q & 3u) {
        case 0u: {
            return w;
        }
        case 1u: {
            return vec2f(-w.y, w.x);
        }
        case 2u: {
            return vec2f(-w.x, -w.y);
        }
        default: {
            return vec2f(w.y, -w.x);
        }
    }
}

// (cos phi, sin phi) of sector edge k (0..=16, phi = k pi/8), as (x, z).
fn record_sector_edge(k: u32) -> vec2f {
    var base = vec2f(1.0, 0.0);
    switch (k & 3u) {
        case 1u: {
            base = vec2f(RECORD_COS_PI_8, RECORD_SIN_PI_8);
        }
        case 2u: {
            base = vec2f(RECORD_SQRT_HALF, RECORD_SQRT_HALF);
        }
        case 3u: {
            base = vec2f(RECORD_SIN_PI_8, RECORD_COS_PI_8);
        }
        default: {}
    }
    return record_quarter_turns(base, k >> 2u);
}

// (cos phi, sin phi) of sector a's centre, phi = (a + 1/2) pi/8, as (x, z).
fn record_sector_center(a: u32) -> vec2f {
    var base = vec2f(RECORD_SIN_PI_16, RECORD_COS_PI_16);
    switch (a & 3u) {
        case 0u: {
            base = vec2f(RECORD_COS_PI_16, RECORD_SIN_PI_16);
        }
        case 1u: {
            base = vec2f(RECORD_COS_3PI_16, RECORD_SIN_3PI_16);
        }
        case 2u: {
            base = vec2f(RECORD_SIN_3PI_16, RECORD_COS_3PI_16);
        }
        default: {}
    }
    return record_quarter_turns(base, (a >> 2u) & 3u);
}

// Azimuth sector (0..16) of the horizontal vector (x, z); (0, 0) -> 0.
fn record_azimuth_sector(x: f32, z: f32) -> u32 {
    var q = 0u;
    var u = x;
    var v = z;
    if (x > 0.0 && z >= 0.0) {
        q = 0u;
    } else if (x <= 0.0 && z > 0.0) {
        q = 1u;
        u = z;
        v = -x;
    } else if (x < 0.0 && z <= 0.0) {
        q = 2u;
        u = -x;
        v = -z;
    } else if (x >= 0.0 && z < 0.0) {
        q = 3u;
        u = -z;
        v = x;
    } else {
        return 0u;
    }
    let j = select(0u, 1u, v >= RECORD_TAN_PI_8 * u)
        + select(0u, 1u, v >= u)
        + select(0u, 1u, RECORD_TAN_PI_8 * v >= u);
    return 4u * q + j;
}

// Polar row (0..8) of d (any length): how many row edges have cos >= cos(theta).
fn record_polar_row(d: vec3f) -> u32 {
    let y = d.y;
    let y2 = d.y * d.y;
    let h2 = d.x * d.x + d.z * d.z;
    let nonpos = y <= 0.0;
    let neg = y < 0.0;
    return select(0u, 1u, nonpos || 7.0 * y2 <= 9.0 * h2)
        + select(0u, 1u, nonpos || 3.0 * y2 <= h2)
        + select(0u, 1u, nonpos || 15.0 * y2 <= h2)
        + select(0u, 1u, nonpos)
        + select(0u, 1u, neg && 15.0 * y2 >= h2)
        + select(0u, 1u, neg && 3.0 * y2 >= h2)
        + select(0u, 1u, neg && 7.0 * y2 >= 9.0 * h2);
}

// World direction -> record frame (x', y', z') = (y, z, x): the pole y' is world +Z (see
// record::bins for why), and the inverse. Exact: components only move.
fn record_to_frame(d: vec3f) -> vec3f {
    return d.yzx;
}

fn record_from_frame(r: vec3f) -> vec3f {
    return r.zxy;
}

// The bin of world direction d (need not be normalised). Always in 0..128.
fn record_dir_to_bin(d: vec3f) -> u32 {
    let r = record_to_frame(d);
    return record_bin_index(record_polar_row(r), record_azimuth_sector(r.x, r.z));
}

// (cos_lo, cos_hi, phi_lo, phi_hi): cos in (cos_lo, cos_hi], phi in [phi_lo, phi_hi).
fn record_bin_bounds(bin: u32) -> vec4f {
    let p = record_bin_row(bin);
    let a = record_bin_sector(bin);
    return vec4f(
        record_row_edge_cos(p + 1u),
        record_row_edge_cos(p),
        f32(a) * RECORD_SECTOR_WIDTH,
        f32(a + 1u) * RECORD_SECTOR_WIDTH,
    );
}

// Middle cos(theta), middle phi of the bin (unit length).
fn record_bin_center(bin: u32) -> vec3f {
    let p = record_bin_row(bin);
    let c = 1.0 - (f32(p) + 0.5) * RECORD_ROW_COS_WIDTH;
    let j = min(p, 7u - min(p, 7u));
    var s = RECORD_MID_SIN_3;
    if (j == 0u) {
        s = RECORD_MID_SIN_0;
    } else if (j == 1u) {
        s = RECORD_MID_SIN_1;
    } else if (j == 2u) {
        s = RECORD_MID_SIN_2;
    }
    let h = record_sector_center(record_bin_sector(bin));
    return record_from_frame(vec3f(s * h.x, c, s * h.y));
}

// Uniform in the bin's solid angle (density 1 / RECORD_BIN_SOLID_ANGLE):
// cos(theta) from u.x, phi from u.y, each kept RECORD_SAMPLE_MARGIN inside
// the bin so record_dir_to_bin(result) == bin for every u in [0, 1]^2.
fn record_sample_in_bin(bin: u32, u: vec2f) -> vec3f {
    let p = record_bin_row(bin);
    let a = record_bin_sector(bin);
    let cos_lo = record_row_edge_cos(p + 1u);
    let c = clamp(
        cos_lo + u.x * RECORD_ROW_COS_WIDTH,
        cos_lo + RECORD_SAMPLE_MARGIN,
        cos_lo + (RECORD_ROW_COS_WIDTH - RECORD_SAMPLE_MARGIN),
    );
    let s = sqrt(max((1.0 - c) * (1.0 + c), 0.0));
    let half_width = 0.5 * RECORD_SECTOR_WIDTH - RECORD_SAMPLE_MARGIN;
    let t = clamp((u.y - 0.5) * RECORD_SECTOR_WIDTH, -half_width, half_width);
    // cos t, sin t by Taylor polynomials (|t| <= pi/16, error < 1e-11).
    let t2 = t * t;
    let ct = 1.0 + t2 * (-0.5 + t2 * (1.0 / 24.0 + t2 * (-1.0 / 720.0 + t2 * (1.0 / 40320.0))));
    let st = t + t * t2 * (-1.0 / 6.0 + t2 * (1.0 / 120.0 + t2 * (-1.0 / 5040.0)));
    let m = record_sector_center(a);
    let h = vec2f(m.x * ct - m.y * st, m.y * ct + m.x * st);
    return record_from_frame(vec3f(s * h.x, c, s * h.y));
}

// ---- packing -------------------------------------------------------------

// Word index (0..16) and bit shift of bin b: for builders that atomicOr
// levels into an array<atomic<u32>> of 16 words per voxel.
fn record_word_index(bin: u32) -> u32 {
    return (bin & 127u) >> 3u;
}

fn record_nibble_shift(bin: u32) -> u32 {
    return 4u * (bin & 7u);
}

fn record_word(rec: IrradianceRecord, w: u32) -> u32 {
    var words = rec.words;
    return words[(w >> 2u) & 3u][w & 3u];
}

// Level (0..=15) of bin b (b wraps modulo 128).
fn record_level(rec: IrradianceRecord, bin: u32) -> u32 {
    return record_level_in_word(record_word(rec, record_word_index(bin)), bin);
}

// Level of bin b from its word (record_word_index(b)) alone: for readers that load one word
// of a record in storage instead of all sixteen (the path tracer).
fn record_level_in_word(word: u32, bin: u32) -> u32 {
    return (word >> record_nibble_shift(bin)) & 15u;
}

// Sets bin b's level (saturated to 15).
fn record_set_level(rec: ptr<function, IrradianceRecord>, bin: u32, level: u32) {
    let w = record_word_index(bin);
    let s = record_nibble_shift(bin);
    let old = (*rec).words[w >> 2u][w & 3u];
    (*rec).words[w >> 2u][w & 3u] = (old & ~(15u << s)) | (min(level, 15u) << s);
}

// ---- quantisation --------------------------------------------------------

// Level of radiance x relative to the voxel's brightest bin max_x (see
// record::quantize): thresholds compared, no log2 or division, so the level
// matches the Rust twin exactly. x <= 0 or max_x <= 0 gives 0.
fn record_quantize(x: f32, max_x: f32, curve: u32) -> u32 {
    if (!(x > 0.0) || !(max_x > 0.0)) {
        return 0u;
    }
    if (curve == RECORD_CURVE_LOG) {
        var level = RECORD_MAX_LEVEL;
        for (var i = 0u; i < RECORD_MAX_LEVEL - 1u; i++) {
            if (x < max_x * (RECORD_SQRT_HALF * ldexp(f32(1.0), -i32(i)))) {
                level -= 1u;
            }
        }
        return level;
    }
    var level = 0u;
    for (var j = 1u; j <= RECORD_MAX_LEVEL; j++) {
        if (x >= max_x * (f32(2u * j - 1u) * RECORD_INV_30)) {
            level += 1u;
        }
    }
    if (curve == RECORD_CURVE_LINEAR_FLOOR) {
        level = max(level, 1u);
    }
    return level;
}

// Sampling weight of a level: level/15 (linear curves), 2^(level-15) (log);
// level 0 is 0.
fn record_weight(level: u32, curve: u32) -> f32 {
    let l = min(level, RECORD_MAX_LEVEL);
    if (curve == RECORD_CURVE_LOG) {
        return select(0.0, ldexp(f32(1.0), i32(l) - 15), l > 0u);
    }
    return f32(l) * RECORD_INV_15;
}

// ---- hemisphere mask -----------------------------------------------------

// Bins with a direction strictly above the surface of unit normal n (exact:
// see record::mask). Bit b % 32 of word b / 32.
fn record_hemisphere_mask(n_world: vec3f) -> vec4u {
    let n = record_to_frame(n_world);
    var mask = vec4u(0u);
    let n_sector = record_azimuth_sector(n.x, n.z);
    let len = sqrt(n.x * n.x + n.z * n.z);
    for (var a = 0u; a < RECORD_AZIMUTH_BINS; a++) {
        var r = len;
        if (a != n_sector) {
            let e0 = record_sector_edge(a);
            let e1 = record_sector_edge(a + 1u);
            r = max(n.x * e0.x + n.z * e0.y, n.x * e1.x + n.z * e1.y);
        }
        var above = r * record_row_edge_sin(0u) + n.y * record_row_edge_cos(0u) > 0.0;
        for (var p = 0u; p < RECORD_POLAR_BINS; p++) {
            let next = r * record_row_edge_sin(p + 1u) + n.y * record_row_edge_cos(p + 1u) > 0.0;
            if (above || next) {
                let b = record_bin_index(p, a);
                mask[b >> 5u] |= 1u << (b & 31u);
            }
            above = next;
        }
    }
    return mask;
}

fn record_mask_has(mask: vec4u, bin: u32) -> bool {
    let b = bin & 127u;
    return ((mask[b >> 5u] >> (b & 31u)) & 1u) != 0u;
}

// ---- guided sampling -----------------------------------------------------

// Mask and total weight of a record for shading normal n.
fn record_prepare(rec: IrradianceRecord, n: vec3f, curve: u32) -> RecordGuide {
    let mask = record_hemisphere_mask(n);
    return RecordGuide(mask, record_masked_total(rec, mask, curve), curve);
}

// The dominant axis of n with its sign: 0..6 = +X, -X, +Y, -Y, +Z, -Z (Rust twin:
// record::axis_of). The path tracer masks with this axis' half-space, whose mask cuts no bin,
// so each voxel's six masked totals are computed once (record_totals.wgsl).
fn record_axis_of(n: vec3f) -> u32 {
    let a = abs(n);
    var k = 2u;
    if (a.x >= a.y && a.x >= a.z) {
        k = 0u;
    } else if (a.y >= a.z) {
        k = 1u;
    }
    return 2u * k + select(0u, 1u, n[k] < 0.0);
}

fn record_axis_normal(axis: u32) -> vec3f {
    var v = vec3f(0.0);
    v[axis / 2u] = select(1.0, -1.0, (axis & 1u) == 1u);
    return v;
}

// The cosine of bin b's centre with axis normal a, clamped at 0: positive for exactly the
// bins of record_axis_mask(a), the factor of the learning guide's cosine product (Rust twin:
// record::axis_cos, the same bits: the dot product with an axis is one component).
fn record_axis_cos(axis: u32, bin: u32) -> f32 {
    return record_center_axis_cos(record_bin_center(bin), axis);
}

// record_axis_cos of a bin centre already found (a pass over the six axes finds it once).
fn record_center_axis_cos(center: vec3f, axis: u32) -> f32 {
    return max(dot(center, record_axis_normal(axis)), 0.0);
}

// record_hemisphere_mask of an axis normal, as constants (Rust twin: record::axis_mask).
fn record_axis_mask(axis: u32) -> vec4u {
    switch axis {
        case 0u: { return vec4u(0x00FF00FFu); }
        case 1u: { return vec4u(0xFF00FF00u); }
        case 2u: { return vec4u(0xF00FF00Fu); }
        case 3u: { return vec4u(0x0FF00FF0u); }
        case 4u: { return vec4u(0xFFFFFFFFu, 0xFFFFFFFFu, 0u, 0u); }
        default: { return vec4u(0u, 0u, 0xFFFFFFFFu, 0xFFFFFFFFu); }
    }
}

// Bins per group of record_sample's two-level pick (one packed word's), and groups per record
// (Rust twin: record::sample::{GROUP_BINS, GROUPS}).
const RECORD_GROUP_BINS: u32 = 8u;
const RECORD_GROUPS: u32 = 16u;

// Sum of the masked weights of group (word) w, bins in ascending order.
fn record_group_sum(rec: IrradianceRecord, mask: vec4u, curve: u32, w: u32) -> f32 {
    let word = record_word(rec, w);
    var s = 0.0;
    for (var j = 0u; j < RECORD_GROUP_BINS; j++) {
        let b = w * RECORD_GROUP_BINS + j;
        s += select(0.0, record_weight((word >> (4u * j)) & 15u, curve), record_mask_has(mask, b));
    }
    return s;
}

// The total of the masked weights: the group sums summed in group order, the order
// record_pick_bin's running sum adds them in (Rust twin: record::Guide::total).
fn record_masked_total(rec: IrradianceRecord, mask: vec4u, curve: u32) -> f32 {
    var total = 0.0;
    for (var w = 0u; w < RECORD_GROUPS; w++) {
        total += record_group_sum(rec, mask, curve, w);
    }
    return total;
}

// Masked weight of one bin.
fn record_bin_weight(rec: IrradianceRecord, g: RecordGuide, bin: u32) -> f32 {
    return record_bin_weight_in_word(record_word(rec, record_word_index(bin)), g, bin);
}

// Masked weight of bin b from its word alone (see record_level_in_word).
fn record_bin_weight_in_word(word: u32, g: RecordGuide, bin: u32) -> f32 {
    return select(0.0, record_weight(record_level_in_word(word, bin), g.curve), record_mask_has(g.mask, bin));
}

// The density of a direction in a bin of weight w (shared by sample and pdf).
fn record_bin_pdf(w: f32, total: f32) -> f32 {
    return w / total * RECORD_INV_BIN_SOLID_ANGLE;
}

// The guide's solid-angle density at dir (0 for an empty guide).
fn record_pdf(rec: IrradianceRecord, g: RecordGuide, dir: vec3f) -> f32 {
    return record_guide_bin_pdf(record_bin_weight(rec, g, record_dir_to_bin(dir)), g.total);
}

// The guide's density in a bin of weight w: record_bin_pdf, or 0 for an empty guide.
fn record_guide_bin_pdf(w: f32, total: f32) -> f32 {
    return select(0.0, record_bin_pdf(w, total), total > 0.0);
}

// The bin whose running sum first exceeds target_sum (u.x * total), found group by group: the
// first group whose running sum of group sums exceeds it, then in that group the first bin
// whose running sum exceeds what is left (Rust twin: record::pick_two_level, step for step).
// Where rounding leaves target_sum past every running sum it should fall inside, the last bin
// of positive weight is taken, in the group or in the record. This form computes each group's
// sum as it goes; the path tracer reads them from the record-totals pass (its
// `pick_guided_bin`, the same steps), so that no vertex walks all 128 bins.
fn record_pick_bin(rec: IrradianceRecord, g: RecordGuide, target_sum: f32) -> u32 {
    var scan = RecordGroupScan(0.0, RECORD_GROUPS, 0u);
    for (var w = 0u; w < RECORD_GROUPS; w++) {
        if (record_scan_group(&scan, w, record_group_sum(rec, g.mask, g.curve, w), target_sum)) {
            break;
        }
    }
    return record_pick_scanned(rec, g, scan, target_sum);
}

// The first level's state: the running sum of the groups before, the group found
// (RECORD_GROUPS while none), the last group of positive sum.
struct RecordGroupScan {
    before: f32,
    group: u32,
    last_group: u32,
}

// One step of the first level over group w of sum s; true when w is the group.
fn record_scan_group(scan: ptr<function, RecordGroupScan>, w: u32, s: f32, target_sum: f32) -> bool {
    if (s > 0.0) {
        (*scan).last_group = w;
    }
    let next = (*scan).before + s;
    if (target_sum < next) {
        (*scan).group = w;
        return true;
    }
    (*scan).before = next;
    return false;
}

// The second level after a scan: in the group found, or past the end in the last non-empty one.
fn record_pick_scanned(rec: IrradianceRecord, g: RecordGuide, scan: RecordGroupScan, target_sum: f32) -> u32 {
    let group = record_scanned_group(scan);
    return record_pick_in_word(record_word(rec, group), g, group, record_scanned_target(scan, target_sum), false, 0u);
}

// The group the second level picks in after a scan, and what is left of the target there.
fn record_scanned_group(scan: RecordGroupScan) -> u32 {
    return select(scan.group, scan.last_group, scan.group == RECORD_GROUPS);
}

fn record_scanned_target(scan: RecordGroupScan, target_sum: f32) -> f32 {
    return select(target_sum - scan.before, F32_MAX, scan.group == RECORD_GROUPS);
}

// The second level, from the group's word alone (see record_level_in_word): the first bin of
// the group whose running sum exceeds t, or the group's last bin of positive weight. With
// `cosine`, of the cosine product's weights for axis `axis` (record_product_weight_in_word).
fn record_pick_in_word(word: u32, g: RecordGuide, group: u32, t: f32, cosine: bool, axis: u32) -> u32 {
    var run = 0.0;
    var last = group * RECORD_GROUP_BINS;
    for (var j = 0u; j < RECORD_GROUP_BINS; j++) {
        let b = group * RECORD_GROUP_BINS + j;
        let weight = record_product_weight_in_word(word, g, b, cosine, axis);
        if (weight > 0.0) {
            last = b;
        }
        run += weight;
        if (t < run) {
            return b;
        }
    }
    return last;
}

// Masked weight of bin b from its word, times record_axis_cos(axis, b) under the learning
// guide's cosine product (`cosine`; twin tracer::render::axis_weights).
fn record_product_weight_in_word(word: u32, g: RecordGuide, bin: u32, cosine: bool, axis: u32) -> f32 {
    let w = record_bin_weight_in_word(word, g, bin);
    if (cosine) {
        return w * record_axis_cos(axis, bin);
    }
    return w;
}

// A direction uniform in a picked bin (u), with its density.
fn record_sample_in_picked(rec: IrradianceRecord, g: RecordGuide, bin: u32, u: vec2f) -> RecordSample {
    return RecordSample(record_sample_in_bin(bin, u), record_bin_pdf(record_bin_weight(rec, g, bin), g.total), bin);
}

// Draws a bin by weight (u.x) and a direction uniform in it (u.yz).
fn record_sample(rec: IrradianceRecord, g: RecordGuide, u: vec3f) -> RecordSample {
    if (!(g.total > 0.0)) {
        return RecordSample(vec3f(0.0), 0.0, 0u);
    }
    return record_sample_in_picked(rec, g, record_pick_bin(rec, g, u.x * g.total), u.yz);
}

// One-sample mixture density alpha * p_guide + (1 - alpha) * p_bsdf.
fn record_mixture_pdf(alpha: f32, pdf_guide: f32, pdf_bsdf: f32) -> f32 {
    return alpha * pdf_guide + (1.0 - alpha) * pdf_bsdf;
}

// alpha for a vertex: 0 when the guide is empty.
fn record_effective_alpha(alpha: f32, g: RecordGuide) -> f32 {
    return select(0.0, alpha, g.total > 0.0);
}

// The offset from a vertex to the point whose voxel's record guides it (the learning guide's
// filtered lookup; twin record::lookup::lookup_offset, where the width is argued): the box
// jitter `u` (three uniform numbers) scaled to the voxel, less its component along the unit
// shading normal n.
fn record_lookup_offset(u: vec3f, n: vec3f, voxel: vec3f) -> vec3f {
    let j = RECORD_LOOKUP_WIDTH * (u - vec3f(0.5)) * voxel;
    return j - n * dot(j, n);
}

// Test kernels for record.wgsl: results are compared with the Rust twins in
// crates/record (crates/gpu/tests/record.rs; the Rust structs there
// are layout-checked against these).

#import rng
#import record

struct TestParams {
    count: u32,
    curve: u32,
    seed: u32,
    record_index: u32,
    normal: vec4f,
}

// One case per invocation of `twins`.
struct TwinIn {
    dir: vec4f,         // xyz: direction for record_dir_to_bin / record_pdf
    normal: vec4f,      // xyz: shading normal
    u: vec4f,           // xyz: random numbers for record_sample (xy for sample_in_bin)
    quant: vec4f,       // x: radiance, y: max radiance (record_quantize)
    record: u32,        // index into `records`
    bin: u32,           // bin for center / bounds / sample_in_bin / level
    level: u32,         // level for record_weight
    _pad: u32,
}

struct TwinOut {
    center: vec4f,      // record_bin_center(bin)
    in_bin: vec4f,      // record_sample_in_bin(bin, u.xy)
    sample: vec4f,      // xyz: record_sample(...).dir, w: its pdf
    bounds: vec4f,      // record_bin_bounds(bin)
    mask: vec4u,        // record_hemisphere_mask(normal)
    dir_bin: u32,       // record_dir_to_bin(dir)
    in_bin_bin: u32,    // record_dir_to_bin(in_bin)
    sample_bin: u32,    // record_sample(...).bin
    sample_dir_bin: u32, // record_dir_to_bin(sample.dir)
    level: u32,         // record_level(record, bin)
    quantized: u32,     // record_quantize(quant.x, quant.y, curve)
    weight: f32,        // record_weight(level, curve)
    pdf: f32,           // record_pdf(record, prepare(record, normal), dir)
    total: f32,         // prepare(record, normal).total
    sample_pdf_again: f32, // record_pdf(record, g, sample.dir)
    alpha: f32,         // record_effective_alpha(0.5, g)
    mixture: f32,       // record_mixture_pdf(alpha, pdf, 0.25)
}

@group(0) @binding(0) var<uniform> params: TestParams;
@group(0) @binding(1) var<storage, read> records: array<IrradianceRecord>;
@group(0) @binding(2) var<storage, read> twin_in: array<TwinIn>;
@group(0) @binding(3) var<storage, read_write> twin_out: array<TwinOut>;

@compute @workgroup_size(64)
fn twins(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x;
    if (i >= params.count) {
        return;
    }
    let c = twin_in[i];
    let rec = records[c.record];
    var o: TwinOut;
    o.center = vec4f(record_bin_center(c.bin), 0.0);
    let ib = record_sample_in_bin(c.bin, c.u.xy);
    o.in_bin = vec4f(ib, 0.0);
    o.in_bin_bin = record_dir_to_bin(ib);
    o.bounds = record_bin_bounds(c.bin);
    o.mask = record_hemisphere_mask(c.normal.xyz);
    o.dir_bin = record_dir_to_bin(c.dir.xyz);
    let g = record_prepare(rec, c.normal.xyz, params.curve);
    o.total = g.total;
    o.pdf = record_pdf(rec, g, c.dir.xyz);
    let s = record_sample(rec, g, c.u.xyz);
    o.sample = vec4f(s.dir, s.pdf);
    o.sample_bin = s.bin;
    o.sample_dir_bin = record_dir_to_bin(s.dir);
    o.sample_pdf_again = record_pdf(rec, g, s.dir);
    o.level = record_level(rec, c.bin);
    o.quantized = record_quantize(c.quant.x, c.quant.y, params.curve);
    o.weight = record_weight(c.level, params.curve);
    o.alpha = record_effective_alpha(0.5, g);
    o.mixture = record_mixture_pdf(o.alpha, o.pdf, 0.25);
    twin_out[i] = o;
}

// Packing: record i is rebuilt from levels_in[128 i ..] with record_set_level
// on top of records[i] (so every nibble is overwritten), and records[i] is
// unpacked into levels_out with record_level.
@group(0) @binding(4) var<storage, read> levels_in: array<u32>;
@group(0) @binding(5) var<storage, read_write> packed_out: array<IrradianceRecord>;
@group(0) @binding(6) var<storage, read_write> levels_out: array<u32>;

@compute @workgroup_size(64)
fn pack(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x;
    if (i >= params.count) {
        return;
    }
    var rec = records[i];
    let original = records[i];
    for (var b = 0u; b < RECORD_BIN_COUNT; b++) {
        record_set_level(&rec, b, levels_in[i * RECORD_BIN_COUNT + b]);
        levels_out[i * RECORD_BIN_COUNT + b] = record_level(original, b);
    }
    packed_out[i] = rec;
}

// Guided samples drawn entirely on the GPU (rng + record_sample) for the
// chi-square tests: xyz direction, w pdf (0: no sample).
@group(0) @binding(7) var<storage, read_write> chi_out: array<vec4f>;

@compute @workgroup_size(64)
fn chi_samples(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x;
    if (i >= params.count) {
        return;
    }
    rng_init(i, params.record_index, params.seed);
    let x = rand_f32();
    let y = rand_f32();
    let z = rand_f32();
    let rec = records[params.record_index];
    let g = record_prepare(rec, params.normal.xyz, params.curve);
    let s = record_sample(rec, g, vec3f(x, y, z));
    chi_out[i] = vec4f(s.dir, s.pdf);
}

// The axis choice of the path tracer's masked totals: record_axis_of of a normal, and
// record_axis_mask / record_axis_normal of an axis id (ids 6 and 7 take the mask's default
// case; the normal is of axis % 6).
struct AxisIn {
    normal: vec4f,      // xyz: normal for record_axis_of (any length, signed zeros kept)
    axis: u32,          // axis id for record_axis_mask and record_axis_normal
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

struct AxisOut {
    mask_of_normal: vec4u, // record_axis_mask(record_axis_of(normal))
    mask_of_axis: vec4u,   // record_axis_mask(axis)
    axis_normal: vec4f,    // record_axis_normal(axis % 6)
    axis_of: u32,          // record_axis_of(normal)
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(8) var<storage, read> axis_in: array<AxisIn>;
@group(0) @binding(9) var<storage, read_write> axis_out: array<AxisOut>;

@compute @workgroup_size(64)
fn axes(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x + gid.y * 65535u * 64u;
    if (i >= params.count) {
        return;
    }
    let c = axis_in[i];
    var o: AxisOut;
    o.axis_of = record_axis_of(c.normal.xyz);
    o.mask_of_normal = record_axis_mask(o.axis_of);
    o.mask_of_axis = record_axis_mask(c.axis);
    o.axis_normal = vec4f(record_axis_normal(c.axis % 6u), 0.0);
    axis_out[i] = o;
}

// The learning guide's filtered lookup: invocation i draws its three numbers as the path tracer
// does (rng_init(i, record_index, seed), then rand_2f and rand_f32) and writes them
// (lookup_out[2i]) and the lookup point of the vertex lookup_in[0].xyz with normal
// lookup_in[1].xyz in a grid of voxel size lookup_in[2].xyz (lookup_out[2i + 1]).
@group(0) @binding(10) var<storage, read> lookup_in: array<vec4f>;
@group(0) @binding(11) var<storage, read_write> lookup_out: array<vec4f>;

@compute @workgroup_size(64)
fn lookup(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x + gid.y * 65535u * 64u;
    if (i >= params.count) {
        return;
    }
    rng_init(i, params.record_index, params.seed);
    let u = vec3f(rand_2f(), rand_f32());
    let q = lookup_in[0].xyz + record_lookup_offset(u, lookup_in[1].xyz, lookup_in[2].xyz);
    lookup_out[2u * i] = vec4f(u, 0.0);
    lookup_out[2u * i + 1u] = vec4f(q, 0.0);
}

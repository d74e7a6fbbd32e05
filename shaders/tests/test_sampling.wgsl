// Test kernels for rng.wgsl and sampling.wgsl: the GPU results are compared
// with the Rust twins in gpu::sampling (crates/gpu/tests/gpu_sampling.rs).

#import constants
#import rng
#import sampling

struct TestParams {
    count: u32,
    frame: u32,
    seed: u32,
    _pad: u32,
}

// One record per input; the Rust side is `SampleOut` in the test (layout
// checked against this struct with gpu::layout).
struct SampleOut {
    cosine: vec4f,      // xyz: cosine_hemisphere(u[i]), w: its pdf
    triangle: vec4f,    // xyz: sample_triangle(u[i])
    tangent: vec4f,     // onb(normals[i].xyz) columns
    bitangent: vec4f,
    normal: vec4f,
    rand_f: vec4f,      // rand_f32() numbers 2..5 after rng_init(i, frame, seed)
    rand_u: vec4<u32>,  // four rand_u32() from a fresh rng_init(i, frame, seed)
    hash: vec4<u32>,    // pcg4d(i, frame, seed, i * 0x9E3779B9)
    jitter: vec4f,      // pixel_jitter(i, frame, seed), then of frame + 1
    bits: vec4<u32>,    // sobol_second, owen_scramble and reverseBits of hash's lanes
}

@group(0) @binding(0) var<uniform> params: TestParams;
@group(0) @binding(1) var<storage, read> inputs: array<vec2f>;
@group(0) @binding(2) var<storage, read> normals: array<vec4f>;
@group(0) @binding(3) var<storage, read_write> out: array<SampleOut>;

@compute @workgroup_size(64)
fn twins(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x;
    if (i >= params.count) {
        return;
    }
    let u = inputs[i];
    var o: SampleOut;
    let d = cosine_hemisphere(u);
    o.cosine = vec4f(d, cosine_hemisphere_pdf(d.z));
    o.triangle = vec4f(sample_triangle(u), 0.0);
    let f = onb(normals[i].xyz);
    o.tangent = vec4f(f[0], 0.0);
    o.bitangent = vec4f(f[1], 0.0);
    o.normal = vec4f(f[2], 0.0);

    // Two numbers skipped first, so the four floats straddle the first and second blocks.
    rng_init(i, params.frame, params.seed);
    rand_u32();
    rand_u32();
    let f0 = rand_f32();
    let f1 = rand_f32();
    let f2 = rand_f32();
    let f3 = rand_f32();
    o.rand_f = vec4f(f0, f1, f2, f3);

    rng_init(i, params.frame, params.seed);
    let u0 = rand_u32();
    let u1 = rand_u32();
    let u2 = rand_u32();
    let u3 = rand_u32();
    o.rand_u = vec4<u32>(u0, u1, u2, u3);

    o.hash = pcg4d(vec4u(i, params.frame, params.seed, i * 0x9E3779B9u));
    o.jitter = vec4f(pixel_jitter(i, params.frame, params.seed), pixel_jitter(i, params.frame + 1u, params.seed));
    o.bits = vec4u(sobol_second(o.hash.x), owen_scramble(o.hash.y, o.hash.z), reverseBits(o.hash.w), 0u);
    out[i] = o;
}

// Samples drawn entirely on the GPU (rng + mapping) for the chi-square tests.
struct ChiOut {
    direction: vec4f,   // cosine_hemisphere(rand_2f())
    triangle: vec4f,    // sample_triangle(rand_2f())
}

@group(0) @binding(4) var<storage, read_write> chi_out: array<ChiOut>;

@compute @workgroup_size(64)
fn chi_samples(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x;
    if (i >= params.count) {
        return;
    }
    rng_init(i, params.frame, params.seed);
    let d = cosine_hemisphere(rand_2f());
    let t = sample_triangle(rand_2f());
    chi_out[i] = ChiOut(vec4f(d, 0.0), vec4f(t, 0.0));
}

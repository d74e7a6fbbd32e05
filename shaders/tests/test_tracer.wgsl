// Test kernels for the tracer's WGSL building blocks: BVH traversal and its packed boxes
// (bvh.wgsl), emitter sampling (emitters.wgsl), the smooth dielectric (materials.wgsl) and
// offset_ray (scene.wgsl). The GPU results are compared with the Rust twins in `tracer`
// (crates/tracer/tests/kernels.rs; struct layouts checked there with gpu::layout).
//
// Group 0 is the scene (bvh.wgsl / scene.wgsl bindings 0..4); group 1 holds each kernel's
// parameters, inputs and outputs. Kernels that do not read the scene get an empty group 0.

#import scene
#import emitters
#import materials
#import rng
#import sampling

struct TestParams {
    count: u32,
    // Emitter kernels: entries in the alias table.
    emitter_count: u32,
    // 0: uniforms from `emitter_in`; 1: from rng_init(i, frame, seed).
    mode: u32,
    // Dielectric chi-square: invocations per configuration.
    per_config: u32,
    frame: u32,
    seed: u32,
    pad0: u32,
    pad1: u32,
}

@group(1) @binding(0) var<uniform> tp: TestParams;

// ---- BVH traversal -------------------------------------------------------------------------

struct RayIn {
    o: vec3f,
    t_max: f32,
    d: vec3f,
    pad: u32,
}

struct HitOut {
    t: f32,
    // Reordered triangle index (0xffffffff: miss).
    prim: u32,
    u: f32,
    v: f32,
    occluded: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(1) @binding(1) var<storage, read> rays_in: array<RayIn>;
@group(1) @binding(2) var<storage, read_write> hits_out: array<HitOut>;

@compute @workgroup_size(64)
fn trace(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x;
    if (i >= tp.count) {
        return;
    }
    let r = rays_in[i];
    let h = intersect_scene(r.o, r.d, r.t_max);
    let occ = occluded(r.o, r.d, r.t_max);
    hits_out[i] = HitOut(h.t, h.prim, h.u, h.v, select(0u, 1u, occ), 0u, 0u, 0u);
}

// ---- Emitter sampling ----------------------------------------------------------------------

struct EmitterOut {
    p: vec3f,
    pdf_area: f32,
    n: vec3f,
    // Reordered triangle index of the sampled emitter.
    tri: u32,
    // pick_emitter's alias-table column.
    pick: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

// xy: u_pick, zw: u_point (mode 0).
@group(1) @binding(3) var<storage, read> emitter_in: array<vec4f>;
@group(1) @binding(4) var<storage, read_write> emitter_out: array<EmitterOut>;

@compute @workgroup_size(64)
fn emitter_samples(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x;
    if (i >= tp.count) {
        return;
    }
    var u_pick: vec2f;
    var u_point: vec2f;
    if (tp.mode == 0u) {
        let u = emitter_in[i];
        u_pick = u.xy;
        u_point = u.zw;
    } else {
        rng_init(i, tp.frame, tp.seed);
        u_pick = rand_2f();
        u_point = rand_2f();
    }
    let pick = pick_emitter(u_pick, tp.emitter_count);
    let s = sample_emitter(u_pick, u_point, tp.emitter_count);
    emitter_out[i] = EmitterOut(s.p, s.pdf_area, s.n, s.tri, pick, 0u, 0u, 0u);
}

// ---- Smooth dielectric ---------------------------------------------------------------------

struct DielIn {
    wi: vec3f,
    eta: f32,
    n: vec3f,
    u: f32,
    // Given directly to fresnel_dielectric (no dot product in between).
    cos_i: f32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

struct DielOut {
    wo: vec3f,
    weight: f32,
    refracted: u32,
    // fresnel_dielectric(min(1, -dot(wi, n)), eta), as sample_dielectric computes it.
    f_wi: f32,
    // fresnel_dielectric(cos_i, eta).
    f_cos: f32,
    pad: u32,
}

@group(1) @binding(5) var<storage, read> diel_in: array<DielIn>;
@group(1) @binding(6) var<storage, read_write> diel_out: array<DielOut>;

@compute @workgroup_size(64)
fn dielectric(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x;
    if (i >= tp.count) {
        return;
    }
    let x = diel_in[i];
    let s = sample_dielectric(x.wi, x.n, x.eta, x.u);
    let f_wi = fresnel_dielectric(min(1.0, -dot(x.wi, x.n)), x.eta);
    let f_cos = fresnel_dielectric(x.cos_i, x.eta);
    diel_out[i] = DielOut(s.wo, s.weight, select(0u, 1u, s.refracted), f_wi, f_cos, 0u);
}

// Reflect/refract frequencies: invocation i samples configuration i / per_config with
// u = rand_f32() after rng_init(i, frame, seed). Per configuration: [2c] reflections,
// [2c + 1] samples whose direction breaks the reflection law or Snell's law, or is not finite.
@group(1) @binding(7) var<storage, read> diel_configs: array<DielIn>;
@group(1) @binding(8) var<storage, read_write> diel_counts: array<atomic<u32>>;

@compute @workgroup_size(64)
fn dielectric_chi(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x;
    if (i >= tp.count) {
        return;
    }
    let c = i / tp.per_config;
    let x = diel_configs[c];
    rng_init(i, tp.frame, tp.seed);
    let s = sample_dielectric(x.wi, x.n, x.eta, rand_f32());
    if (!s.refracted) {
        atomicAdd(&diel_counts[2u * c], 1u);
    }
    // Reflection: wo = wi mirrored (cos_o = cos_i, same tangent); refraction:
    // eta * sin_i = sin_t, tangents parallel, on the far side.
    let cos_i = -dot(x.wi, x.n);
    let cos_o = dot(s.wo, x.n);
    let ti = x.wi + cos_i * x.n;
    let to = s.wo - cos_o * x.n;
    var ok = all(s.wo == s.wo) && all(abs(s.wo) <= vec3f(F32_MAX));
    if (s.refracted) {
        ok = ok && cos_o < 0.0 && length(x.eta * ti - to) < 1e-5;
        ok = ok && abs(length(s.wo) - 1.0) < 1e-5;
    } else {
        ok = ok && abs(cos_o - cos_i) < 1e-5 && length(ti - to) < 1e-5;
    }
    if (!ok) {
        atomicAdd(&diel_counts[2u * c + 1u], 1u);
    }
}

// ---- offset_ray ----------------------------------------------------------------------------

// [2i]: p (xyz), [2i + 1]: n (xyz).
@group(1) @binding(9) var<storage, read> offset_in: array<vec4f>;
@group(1) @binding(10) var<storage, read_write> offset_out: array<vec4f>;

@compute @workgroup_size(64)
fn offset(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x;
    if (i >= tp.count) {
        return;
    }
    let p = offset_in[2u * i].xyz;
    let n = offset_in[2u * i + 1u].xyz;
    offset_out[i] = vec4f(offset_ray(p, n), 0.0);
}

// ---- Floating-point probe ------------------------------------------------------------------

// Per input (a, b, c, d): fma(a, b, c), a * b + c as written, diff_of_products(a, b, c, d).
// Vulkan lets `fma` be fused or a multiply followed by an add, and lets a * b + c be
// contracted; the tests read which the device does before expecting bit-exact twins.
@group(1) @binding(11) var<storage, read> probe_in: array<vec4f>;
@group(1) @binding(12) var<storage, read_write> probe_out: array<vec4f>;

@compute @workgroup_size(64)
fn fma_probe(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x;
    if (i >= tp.count) {
        return;
    }
    let x = probe_in[i];
    probe_out[i] = vec4f(fma(x.x, x.y, x.z), x.x * x.y + x.z, diff_of_products(x.x, x.y, x.z, x.w), 0.0);
}

// ---- Packed BVH boxes ----------------------------------------------------------------------

// Per input (three words of f16 pairs, w unused): the box `decode_bounds` gives, as min and max.
@group(1) @binding(13) var<storage, read> boxes_in: array<vec4u>;
@group(1) @binding(14) var<storage, read_write> boxes_out: array<vec4f>;

@compute @workgroup_size(64)
fn decode_boxes(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x;
    if (i >= tp.count) {
        return;
    }
    let b = decode_bounds(boxes_in[i].xyz);
    boxes_out[2u * i] = vec4f(b.min, 0.0);
    boxes_out[2u * i + 1u] = vec4f(b.max, 0.0);
}

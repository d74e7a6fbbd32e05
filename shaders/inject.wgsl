// Flux injection (ARCHITECTURE.md § 3.4): every reflective-shadow-map texel tags its voxel
// LIT and adds the flux its surface reflects into the flux volume; every emitter triangle adds
// its emitted flux. Rust side: crates/guide/src/inject.rs. caustics.wgsl (the refracted
// texels) imports this file for the bindings and `deposit`.
//
// The flux volume holds 6 directional channels per voxel, channel 2 * axis + (1 if the light
// leaves towards -axis): a surface with unit normal n (the side the light leaves from) puts the
// fraction n_axis^2 of its flux into the channel of axis `axis` on the side sign(n_axis); the
// six fractions add up to 1, so no flux is lost or duplicated. Amounts are fixed point, in
// units of `1 / flux_scale` W of channel-mean flux, added with u32 atomics (no float
// atomics); inject.rs picks the scale so the sum over everything cannot overflow.

#import scene
#import sampling
#import rsm_common

struct InjectParams {
    grid_min: vec3f,
    // Fixed-point units per watt of channel-mean flux.
    flux_scale: f32,
    inv_voxel_size: vec3f,
    emitter_tri_count: u32,
    dims: vec3u,
    // Dielectric interfaces a caustic path may cross before it is dropped.
    max_bounces: u32,
    atlas_size: vec2u,
    // Side N of one RSM's front face; view v occupies atlas rows [v N, (v + 1) N).
    tile: u32,
    view_count: u32,
}

// One emissive triangle for `inject_emitters`.
struct EmitterTri {
    p0: vec3f,
    // The triangle is sampled on a samples_side x samples_side stratified grid.
    samples_side: u32,
    p1: vec3f,
    two_sided: u32,
    p2: vec3f,
    // Emitted flux per sample and side, channel mean (W).
    sample_flux: f32,
}

// Tag bits (voxel::LIT, voxel::CAUSTIC).
const TAG_LIT: u32 = 4u;
const TAG_CAUSTIC: u32 = 8u;

// Counters (Rust: inject::Counter).
const COUNT_LIT_TEXELS: u32 = 0u;
const COUNT_DIELECTRIC_TEXELS: u32 = 1u;
const COUNT_CAUSTIC_DEPOSITS: u32 = 2u;
const COUNT_CAUSTIC_LOST: u32 = 3u;

@group(1) @binding(0) var<uniform> inj: InjectParams;
@group(1) @binding(1) var rsm_pos: texture_2d<f32>;
@group(1) @binding(2) var rsm_data: texture_2d<u32>;
@group(1) @binding(3) var<storage, read_write> flux_volume: array<atomic<u32>>;
@group(1) @binding(4) var<storage, read_write> tags: array<atomic<u32>>;
@group(1) @binding(5) var<storage, read> emitter_tris: array<EmitterTri>;
// Per view: xyz = the RSM's eye.
@group(1) @binding(6) var<storage, read> view_eyes: array<vec4f>;
@group(1) @binding(7) var<storage, read_write> counters: array<atomic<u32>>;

// The voxel holding p (clamped into the grid), or 0xffffffff for a non-finite p.
fn inject_voxel_of(p: vec3f) -> u32 {
    if (any(p != p) || any(abs(p) > vec3f(F32_MAX))) {
        return 0xffffffffu;
    }
    let g = (p - inj.grid_min) * inj.inv_voxel_size;
    let hi = vec3f(inj.dims) - vec3f(1.0);
    let c = vec3u(clamp(floor(g), vec3f(0.0), hi));
    return c.x + inj.dims.x * (c.y + inj.dims.y * c.z);
}

// Adds `flux` (W, channel mean) leaving a surface with unit normal n at p, split over the
// directional channels by n_axis^2, and ORs `tag` into the voxel's tags. The voxel is the one
// holding p moved a thousandth of a voxel along n: a surface lying in a voxel face (both
// voxels hold it) lights the voxel on the side its light leaves towards, the one a viewer on
// that side meets first.
fn deposit(p: vec3f, n: vec3f, flux: f32, tag: u32) {
    let inv = inj.inv_voxel_size;
    let nudge = 1e-3 / max(inv.x, max(inv.y, inv.z));
    let v = inject_voxel_of(p + nudge * n);
    if (v == 0xffffffffu) {
        return;
    }
    if (tag != 0u) {
        atomicOr(&tags[v], tag);
    }
    let units = flux * inj.flux_scale;
    if (!(units > 0.0)) {
        return;
    }
    let len2 = dot(n, n);
    if (!(len2 > 0.0)) {
        return;
    }
    let w = n * n / len2;
    for (var axis = 0u; axis < 3u; axis++) {
        // Round to nearest; 2^31 caps a single (impossible) runaway amount.
        let amount = u32(min(units * w[axis] + 0.5, 2147483648.0));
        if (amount > 0u) {
            let channel = 2u * axis + select(0u, 1u, n[axis] < 0.0);
            atomicAdd(&flux_volume[6u * v + channel], amount);
        }
    }
}

// One workgroup per emitter triangle (2D grid of workgroups), 64 samples at a time.
@compute @workgroup_size(64)
fn inject_emitters(
    @builtin(workgroup_id) wid: vec3u,
    @builtin(num_workgroups) nwg: vec3u,
    @builtin(local_invocation_index) lid: u32,
) {
    let t = wid.x + wid.y * nwg.x;
    if (t >= inj.emitter_tri_count) {
        return;
    }
    let e = emitter_tris[t];
    let s = max(e.samples_side, 1u);
    var n = cross(e.p1 - e.p0, e.p2 - e.p0);
    if (!(dot(n, n) > 0.0)) {
        return;
    }
    n = normalize(n);
    let inv_s = 1.0 / f32(s);
    for (var i = lid; i < s * s; i += 64u) {
        let u = (vec2f(f32(i % s), f32(i / s)) + vec2f(0.5)) * inv_s;
        let b = sample_triangle(u);
        let p = b.x * e.p0 + b.y * e.p1 + b.z * e.p2;
        deposit(p, n, e.sample_flux, 0u);
        if (e.two_sided != 0u) {
            deposit(p, -n, e.sample_flux, 0u);
        }
    }
}

// One invocation per atlas texel: diffuse texels inject their reflected flux; every texel
// that saw a surface (dielectrics included) tags its voxel LIT.
@compute @workgroup_size(8, 8)
fn inject_rsm(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= inj.atlas_size.x || gid.y >= inj.atlas_size.y) {
        return;
    }
    let data = textureLoad(rsm_data, gid.xy, 0);
    if ((data.w & RSM_VALID) == 0u) {
        return;
    }
    let pos = textureLoad(rsm_pos, gid.xy, 0);
    atomicAdd(&counters[COUNT_LIT_TEXELS], 1u);
    if ((data.w & RSM_DIELECTRIC) != 0u) {
        atomicAdd(&counters[COUNT_DIELECTRIC_TEXELS], 1u);
        deposit(pos.xyz, vec3f(0.0), 0.0, TAG_LIT);
        return;
    }
    let flux = bitcast<vec3f>(data.xyz);
    let n = rsm_unpack_normal(data.w & RSM_NORMAL_MASK);
    deposit(pos.xyz, n, (flux.x + flux.y + flux.z) / 3.0, TAG_LIT);
}

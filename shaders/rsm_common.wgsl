// Encoding of the reflective-shadow-map texels, shared by the RSM pass (rsm.wgsl) and its
// readers (inject.wgsl, caustics.wgsl). Rust twins: `guide::rsm::{RSM_VALID,
// RSM_DIELECTRIC, pack_normal, unpack_normal}`.

const RSM_DIELECTRIC: u32 = 0x40000000u;
const RSM_VALID: u32 = 0x80000000u;
const RSM_NORMAL_MASK: u32 = 0x3fffffffu;

fn rsm_sign_not_zero(v: vec2f) -> vec2f {
    return select(vec2f(-1.0), vec2f(1.0), v >= vec2f(0.0));
}

// Octahedral encoding of a unit vector into 15 + 15 bits.
fn rsm_pack_normal(n: vec3f) -> u32 {
    var p = n.xy / max(abs(n.x) + abs(n.y) + abs(n.z), 1e-30);
    if (n.z < 0.0) {
        p = (vec2f(1.0) - abs(p.yx)) * rsm_sign_not_zero(p);
    }
    let q = vec2u(round(clamp(p * 0.5 + vec2f(0.5), vec2f(0.0), vec2f(1.0)) * 32767.0));
    return q.x | (q.y << 15u);
}

fn rsm_unpack_normal(bits: u32) -> vec3f {
    let q = vec2f(f32(bits & 32767u), f32((bits >> 15u) & 32767u)) / 32767.0;
    let p = q * 2.0 - vec2f(1.0);
    var n = vec3f(p, 1.0 - abs(p.x) - abs(p.y));
    if (n.z < 0.0) {
        let xy = (vec2f(1.0) - abs(n.yx)) * rsm_sign_not_zero(n.xy);
        n = vec3f(xy, n.z);
    }
    return normalize(n);
}


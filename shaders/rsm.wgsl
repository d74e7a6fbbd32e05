// Reflective shadow maps (ARCHITECTURE.md § 3.3). Rust side: crates/guide/src/rsm.rs,
// where the projection and the flux normalisation are derived.
//
// One RSM per emitter side ("view") is a hemicube: a front face looking along the emitter's
// normal (N x N texels, a 90 degree frustum) and four half side faces (N x N/2 each, the half
// of a 90 degree frustum above the emitter's plane), together exactly the hemisphere in front
// of the emitter, each one an ordinary perspective projection, so triangles rasterize with
// straight edges. All views live in one atlas (3N wide, N tall per view) drawn in one render
// pass: one draw per face, with the face's viewport / scissor and a dynamic uniform offset.
//
// Vertex pulling: vertex i is corner i % 3 of triangle i / 3 of the BVH's triangle buffer (no
// vertex buffers). Depth is reversed (depth = near / z, compare greater, cleared to 0), which
// keeps f32 depth precise at every distance and clips only what is closer than `near`.
//
// Each texel stores (Rust: `rsm::RSM_*`):
//   target 0 (rgba32float): world position of the nearest surface, w = its (BVH-order)
//                           triangle index as f32, -1 where the texel saw nothing;
//   target 1 (rgba32uint):  xyz = bits of the texel's flux (W per channel): the *reflected*
//                           flux (incident x albedo) on a diffuse surface, the *incident* flux on
//                           a dielectric (the caustics pass splits it by Fresnel); w = the
//                           surface normal, octahedral 15 + 15 bits, | RSM_DIELECTRIC | RSM_VALID.
//                           Diffuse: the shading normal on the side facing the emitter;
//                           dielectric: the shading normal on its geometric front side.
//
// Incident flux of a texel = power of the emitter side x its form factor
//   dF = h^2 (q . n) / (pi |q|^4) x flux_norm,
// q the texel centre's direction scaled to the face plane (q . forward = 1), h the texel side
// on that plane, n the emitter normal: the cosine-weighted solid angle of the texel over pi.
// flux_norm = 1 / (sum of dF over all texels), so the texels of one view share exactly the
// emitter side's power (derivation in rsm.rs).

#import scene
#import rsm_common

struct RsmFace {
    eye: vec3f,
    // Near clip distance along `forward` (world units).
    near: f32,
    right: vec3f,
    // clip.y = y_scale * dot(w, up) + y_offset * dot(w, forward).
    y_scale: f32,
    up: vec3f,
    y_offset: f32,
    forward: vec3f,
    // Texel side on the face's image plane at distance 1 (2 / N).
    texel: f32,
    // Normal of the emitter side this view looks out of.
    normal: vec3f,
    flux_norm: f32,
    // Emitted power of this emitter side per channel (W): pi x radiance x area.
    power: vec3f,
    view: u32,
}

@group(1) @binding(0) var<uniform> face: RsmFace;

struct RsmVsOut {
    @builtin(position) clip: vec4f,
    @location(0) world: vec3f,
    @location(1) bary: vec2f,
    @location(2) @interpolate(flat) prim: u32,
}

@vertex
fn vs_rsm(@builtin(vertex_index) vi: u32) -> RsmVsOut {
    let prim = vi / 3u;
    let corner = vi % 3u;
    let tri = bvh_tris[prim];
    var p = tri.v0;
    var b = vec2f(0.0, 0.0);
    if (corner == 1u) {
        p = tri.v1;
        b = vec2f(1.0, 0.0);
    } else if (corner == 2u) {
        p = tri.v2;
        b = vec2f(0.0, 1.0);
    }
    let w = p - face.eye;
    let z = dot(w, face.forward);
    let clip = vec4f(dot(w, face.right), face.y_scale * dot(w, face.up) + face.y_offset * z, face.near, z);
    return RsmVsOut(clip, p, b, prim);
}

struct RsmFsOut {
    @location(0) pos: vec4f,
    @location(1) data: vec4u,
}

@fragment
fn fs_rsm(in: RsmVsOut) -> RsmFsOut {
    let tri = bvh_tris[in.prim];
    let w = in.world - face.eye;
    let q = w / dot(w, face.forward);
    let c = max(dot(q, face.normal), 0.0);
    let r2 = dot(q, q);
    let form_factor = face.texel * face.texel * c * INV_PI / (r2 * r2) * face.flux_norm;
    let incident = face.power * form_factor;

    var ng = cross(tri.v1 - tri.v0, tri.v2 - tri.v0);
    let len_g = length(ng);
    ng = select(-face.normal, ng / len_g, len_g > 0.0);
    let tn = tri_normals[in.prim];
    let b0 = 1.0 - in.bary.x - in.bary.y;
    var ns = b0 * tn.n0 + in.bary.x * tn.n1 + in.bary.y * tn.n2;
    let len_s = length(ns);
    ns = select(ng, ns / len_s, len_s > 1e-6);
    if (dot(ns, ng) < 0.0) {
        ns = -ns;
    }

    let m = materials[tri.material];
    var flux = incident;
    var n = ns;
    var flags = RSM_VALID;
    if (m.kind == MAT_DIELECTRIC) {
        flags |= RSM_DIELECTRIC;
    } else {
        flux = incident * m.albedo;
        if (dot(ng, w) > 0.0) {
            n = -ns;
        }
    }
    return RsmFsOut(vec4f(in.world, f32(in.prim)), vec4u(bitcast<vec3u>(flux), rsm_pack_normal(n) | flags));
}

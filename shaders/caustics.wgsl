// Caustics (ARCHITECTURE.md § 3.5): an RSM texel that landed on a dielectric follows the
// light through it with the tracer's BVH (`intersect_scene`) to the next diffuse surface, which
// is tagged CAUSTIC and receives the transmitted flux times its albedo. Rust side:
// crates/guide/src/inject.rs.
//
// The path is deterministic: at each dielectric interface it refracts, keeping the Fresnel
// transmittance 1 - F of the flux (the reflected part F is not followed), or reflects with
// weight 1 under total internal reflection; after `max_bounces` interfaces it is dropped. Flux
// is conserved along the path (the eta^2 factor of `sample_dielectric` is a radiance factor
// and is not applied). Normals are chosen exactly as the path tracer does (pathtrace.wgsl).

#import inject
#import materials

// Barycentrics (of v1, v2) of p, which lies on triangle `prim`.
fn caustics_bary(prim: u32, p: vec3f) -> vec2f {
    let tri = bvh_tris[prim];
    let e1 = tri.v1 - tri.v0;
    let e2 = tri.v2 - tri.v0;
    let vp = p - tri.v0;
    let d00 = dot(e1, e1);
    let d01 = dot(e1, e2);
    let d11 = dot(e2, e2);
    let d20 = dot(vp, e1);
    let d21 = dot(vp, e2);
    let den = d00 * d11 - d01 * d01;
    if (!(abs(den) > 0.0)) {
        return vec2f(1.0 / 3.0);
    }
    let u = clamp((d11 * d20 - d01 * d21) / den, 0.0, 1.0);
    let v = clamp((d00 * d21 - d01 * d20) / den, 0.0, 1.0 - u);
    return vec2f(u, v);
}

@compute @workgroup_size(8, 8)
fn caustics(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= inj.atlas_size.x || gid.y >= inj.atlas_size.y) {
        return;
    }
    let data = textureLoad(rsm_data, gid.xy, 0);
    if ((data.w & RSM_VALID) == 0u || (data.w & RSM_DIELECTRIC) == 0u) {
        return;
    }
    let pos = textureLoad(rsm_pos, gid.xy, 0);
    let view = min(gid.y / max(inj.tile, 1u), max(inj.view_count, 1u) - 1u);
    let eye = view_eyes[view].xyz;
    let flux_rgb = bitcast<vec3f>(data.xyz);
    let flux = (flux_rgb.x + flux_rgb.y + flux_rgb.z) / 3.0;
    let prim = u32(max(pos.w, 0.0));
    let to_p = pos.xyz - eye;
    let t0 = length(to_p);
    if (!(t0 > 0.0)) {
        return;
    }
    var d = to_p / t0;
    let b = caustics_bary(prim, pos.xyz);
    var s = surface_at(eye, d, Hit(t0, prim, b.x, b.y));
    var weight = 1.0;

    for (var k = 0u; k <= inj.max_bounces; k++) {
        let m = materials[s.material];
        let front = dot(d, s.ng) < 0.0;
        let ng = select(-s.ng, s.ng, front);
        let ns = select(-s.ns, s.ns, front);
        if (m.kind != MAT_DIELECTRIC) {
            if (k > 0u) {
                atomicAdd(&counters[COUNT_CAUSTIC_DEPOSITS], 1u);
                let albedo = (m.albedo.x + m.albedo.y + m.albedo.z) / 3.0;
                deposit(s.p, ns, flux * weight * albedo, TAG_CAUSTIC);
            }
            return;
        }
        if (k == inj.max_bounces) {
            break;
        }
        var n = ns;
        if (dot(n, d) >= 0.0) {
            n = ng;
        }
        let eta = select(m.ior, 1.0 / m.ior, front);
        let f = fresnel_dielectric(min(1.0, -dot(d, n)), eta);
        var ds: DielectricSample;
        if (f >= 1.0) {
            ds = sample_dielectric(d, n, eta, 0.0);
        } else {
            ds = sample_dielectric(d, n, eta, 1.0);
            weight *= 1.0 - f;
        }
        // A shading normal can send the light to the wrong side of the true surface.
        if ((dot(ds.wo, ng) > 0.0) == ds.refracted) {
            break;
        }
        let o = offset_ray(s.p, select(ng, -ng, ds.refracted));
        d = ds.wo;
        let h = intersect_scene(o, d, F32_MAX);
        if (h.prim == 0xffffffffu) {
            break;
        }
        s = surface_at(o, d, h);
    }
    atomicAdd(&counters[COUNT_CAUSTIC_LOST], 1u);
}

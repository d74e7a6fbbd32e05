// The unidirectional path tracer: one sample per pixel per dispatch, next-event estimation
// with MIS (power heuristic) against BSDF sampling, a smooth dielectric, Russian roulette.
// Rust side: `tracer::render` (FrameParams layout test against this file).
//
// Depth convention (Mitsuba's): a path of k segments contributes if k <= max_depth, so
// max_depth 1 shows emitters only and 2 adds direct light.

#import scene
#import emitters
#import materials
#import rng
#import sampling
#import record

struct FrameParams {
    cam_pos: vec3f,
    tan_half_fov: f32,
    cam_forward: vec3f,
    aspect: f32,
    cam_right: vec3f,
    frame: u32,
    cam_up: vec3f,
    seed: u32,
    width: u32,
    height: u32,
    tile_x: u32,
    tile_y: u32,
    max_depth: u32,
    emitter_count: u32,
    rr_depth: u32,
    flags: u32,
    // The guide's voxel grid (bounds min, 1 / voxel size, dims), the mixture weight alpha
    // and the record's quantisation curve.
    grid_min: vec3f,
    alpha: f32,
    grid_inv_size: vec3f,
    curve: u32,
    grid_dims: vec3u,
    pad0: u32,
}

const FLAG_NO_JITTER: u32 = 1u;
// flags bit 1: sample directions from the irradiance records (guided mode).
const FLAG_GUIDED: u32 = 2u;

@group(1) @binding(0) var<uniform> params: FrameParams;
// Per pixel: [2i] running sum of radiance (w: sample count), [2i + 1] running sum of squares.
@group(1) @binding(1) var<storage, read_write> accum: array<vec4f>;
// [0] rays traced (camera, extension and shadow rays), [1] non-finite samples.
@group(1) @binding(2) var<storage, read_write> counters: array<atomic<u32>>;

// One record per voxel of the guide's grid (x fastest); a single empty record when unguided.
@group(2) @binding(0) var<storage, read> records: array<IrradianceRecord>;
// Per voxel the records' masked totals for the six axis masks (record_totals.wgsl), 8 apart.
@group(2) @binding(1) var<storage, read> record_totals: array<f32>;

var<workgroup> wg_rays: atomic<u32>;
var<workgroup> wg_bad: atomic<u32>;

fn power_heuristic(a: f32, b: f32) -> f32 {
    let a2 = a * a;
    let b2 = b * b;
    return select(a2 / (a2 + b2), 1.0, b2 == 0.0);
}

// The voxel holding p, or -1 outside the grid (treated as an empty record). A point on a
// face between voxels goes to one of them; which one does not matter for unbiasedness, since
// sampling and pdf use the same voxel.
fn voxel_index(p: vec3f) -> i32 {
    let c = floor((p - params.grid_min) * params.grid_inv_size);
    let d = vec3f(params.grid_dims);
    if (any(c < vec3f(0.0)) || any(c >= d) || any(c != c)) {
        return -1;
    }
    let v = vec3u(c);
    return i32(v.x + params.grid_dims.x * (v.y + params.grid_dims.y * v.z));
}

fn max3(v: vec3f) -> f32 {
    return max(v.x, max(v.y, v.z));
}

struct PathResult {
    radiance: vec3f,
    rays: u32,
}

fn trace_path(pixel: vec2u) -> PathResult {
    var rays = 0u;
    // flags bit 0: sample pixel centres (tests that aim rays exactly at edges and vertices).
    var jitter = rand_2f();
    if ((params.flags & FLAG_NO_JITTER) != 0u) {
        jitter = vec2f(0.5);
    }
    let ndc = vec2f(
        (2.0 * (f32(pixel.x) + jitter.x) / f32(params.width) - 1.0) * params.tan_half_fov * params.aspect,
        (1.0 - 2.0 * (f32(pixel.y) + jitter.y) / f32(params.height)) * params.tan_half_fov,
    );
    var o = params.cam_pos;
    var d = normalize(params.cam_forward + ndc.x * params.cam_right + ndc.y * params.cam_up);
    var throughput = vec3f(1.0);
    var radiance = vec3f(0.0);
    // Solid-angle pdf of the BSDF sample that made the current segment; 0 after a delta
    // (specular) event or at the camera, where emission is counted without MIS.
    var prev_pdf = 0.0;

    for (var segments = 1u; segments <= params.max_depth; segments++) {
        rays += 1u;
        let hit = intersect_scene(o, d, F32_MAX);
        if (hit.prim == 0xffffffffu) {
            break;
        }
        let s = surface_at(o, d, hit);
        let m = materials[s.material];
        let front = dot(d, s.ng) < 0.0;

        if (s.light_pdf > 0.0 && (front || m.two_sided != 0u)) {
            var w = 1.0;
            if (prev_pdf > 0.0) {
                let cos_l = abs(dot(d, s.ng));
                let pdf_light = s.light_pdf * hit.t * hit.t / max(cos_l, 1e-12);
                w = power_heuristic(prev_pdf, pdf_light);
            }
            radiance += throughput * m.emission * w;
        }
        if (segments == params.max_depth) {
            break;
        }

        // Normals on the side the ray arrives from.
        let ng = select(-s.ng, s.ng, front);
        let ns = select(-s.ns, s.ns, front);

        if (m.kind == MAT_DIELECTRIC) {
            // Shading normal for smooth refraction; it must face the ray too.
            var n = ns;
            if (dot(n, d) >= 0.0) {
                n = ng;
            }
            let eta = select(m.ior, 1.0 / m.ior, front);
            let ds = sample_dielectric(d, n, eta, rand_f32());
            // A shading normal can send the ray to the wrong side of the true surface.
            if ((dot(ds.wo, ng) > 0.0) == ds.refracted) {
                break;
            }
            throughput *= ds.weight;
            o = offset_ray(s.p, select(ng, -ng, ds.refracted));
            d = ds.wo;
            prev_pdf = 0.0;
        } else {
            let po = offset_ray(s.p, ng);
            let f = m.albedo * INV_PI;
            // The guide at this vertex: alpha = 0 (pure BSDF sampling) without a record.
            var a = 0.0;
            var rec: IrradianceRecord;
            var g: RecordGuide;
            if ((params.flags & FLAG_GUIDED) != 0u) {
                let vi = voxel_index(s.p);
                if (vi >= 0) {
                    // The mask of ns' dominant axis (exact: sampling and pdf share it), whose
                    // total was computed once per voxel.
                    rec = records[vi];
                    let axis = record_axis_of(ns);
                    g = RecordGuide(record_axis_mask(axis), record_totals[8u * u32(vi) + axis], params.curve);
                    a = record_effective_alpha(params.alpha, g);
                }
            }
            // Next-event estimation.
            if (params.emitter_count > 0u) {
                let u_pick = rand_2f();
                let u_point = rand_2f();
                let ls = sample_emitter(u_pick, u_point, params.emitter_count);
                let to_l = ls.p - s.p;
                let dist2 = dot(to_l, to_l);
                let dist = sqrt(dist2);
                let wi = to_l / dist;
                let lm = materials[bvh_tris[ls.tri].material];
                var cos_l = -dot(wi, ls.n);
                if (lm.two_sided != 0u) {
                    cos_l = abs(cos_l);
                }
                let cos_s = dot(wi, ns);
                if (ls.pdf_area > 0.0 && cos_l > 0.0 && cos_s > 0.0 && dot(wi, ng) > 0.0 && dist > 0.0) {
                    rays += 1u;
                    if (!occluded(po, wi, dist * 0.9999)) {
                        let pdf_light = ls.pdf_area * dist2 / cos_l;
                        var pdf_bsdf = cos_s * INV_PI;
                        if (a > 0.0) {
                            pdf_bsdf = record_mixture_pdf(a, record_pdf(rec, g, wi), pdf_bsdf);
                        }
                        let w = power_heuristic(pdf_light, pdf_bsdf);
                        radiance += throughput * f * lm.emission * (cos_s * w / pdf_light);
                    }
                }
            }
            // Direction sampling: the guide with probability a, else the cosine lobe; either
            // way the estimator divides by the exact one-sample mixture density.
            var wo: vec3f;
            if (a > 0.0 && rand_f32() < a) {
                let u_bin = rand_f32();
                let u_dir = rand_2f();
                wo = record_sample(rec, g, vec3f(u_bin, u_dir)).dir;
            } else {
                wo = onb(ns) * cosine_hemisphere(rand_2f());
            }
            let cos_o = dot(wo, ns);
            // Below the shading or the true surface: the integrand is 0 there.
            if (cos_o <= 0.0 || dot(wo, ng) <= 0.0) {
                break;
            }
            if (a > 0.0) {
                let pdf = record_mixture_pdf(a, record_pdf(rec, g, wo), cos_o * INV_PI);
                throughput *= f * (cos_o / pdf);
                prev_pdf = pdf;
            } else {
                throughput *= m.albedo;
                prev_pdf = cos_o * INV_PI;
            }
            o = po;
            d = wo;
        }

        if (segments >= params.rr_depth) {
            let q = min(max3(throughput), 0.95);
            if (!(rand_f32() < q)) {
                break;
            }
            throughput /= q;
        }
    }
    return PathResult(radiance, rays);
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) gid: vec3u, @builtin(local_invocation_index) lid: u32) {
    let pixel = vec2u(params.tile_x, params.tile_y) + gid.xy;
    let inside = pixel.x < params.width && pixel.y < params.height;
    if (inside) {
        let index = pixel.y * params.width + pixel.x;
        rng_init(index, params.frame, params.seed);
        let r = trace_path(pixel);
        let l = r.radiance;
        atomicAdd(&wg_rays, r.rays);
        if (any(l != l) || any(abs(l) > vec3f(F32_MAX))) {
            atomicAdd(&wg_bad, 1u);
        }
        accum[2u * index] += vec4f(l, 1.0);
        accum[2u * index + 1u] += vec4f(l * l, 0.0);
    }
    workgroupBarrier();
    if (lid == 0u) {
        atomicAdd(&counters[0], atomicLoad(&wg_rays));
        atomicAdd(&counters[1], atomicLoad(&wg_bad));
    }
}

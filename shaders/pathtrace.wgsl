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
#import training
#import totals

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
    // This dispatch's tile (from tile_x, tile_y): its size in pixels. Each invocation traces
    // the paths of pixels lane, lane + lanes, lane + 2 lanes, ... of the tile in row-major
    // order, one after another (see main).
    tile_w: u32,
    tile_h: u32,
    // This dispatch's first element of `frame_variance`: one per workgroup, tile after tile.
    variance_base: u32,
    pad2: u32,
}

const FLAG_NO_JITTER: u32 = 1u;
// flags bit 5: independent uniform sub-pixel positions instead of the stratified sampler.
const FLAG_INDEPENDENT_PIXELS: u32 = 32u;
// flags bit 3 (with LEARN): train on incident radiance times the cosine at the vertex.
const FLAG_TRAIN_COSINE: u32 = 8u;
// flags bit 4 (with LEARN): sample the cosine product (VertexGuide::cosine); the bound totals
// are of its weights.
const FLAG_COSINE_PRODUCT: u32 = 16u;

// The guide mode is a pipeline constant, not a flag: the renderer builds one pipeline per mode
// (`tracer::kernels::Kernels`), so an unguided frame carries none of the guide's code. On
// lavapipe a branch runs, masked, whenever its condition is not known at compile time, even if
// no lane takes it: behind a runtime flag the guide's code cost an unguided frame 30 %.
//
// GUIDED: sample directions from the irradiance records.
override GUIDED: bool = false;
// LEARN (with GUIDED): the learning guide. The record lookup point is jittered along the
// surface (record_lookup_offset), alpha is per voxel (record_totals), and the
// path's training samples go into `training`.
override LEARN: bool = false;

@group(1) @binding(0) var<uniform> params: FrameParams;
// Per pixel: [3i] running sum of radiance (w: sample count), [3i + 1] running sum of squares,
// [3i + 2] the sum over the odd frames only (w: their count), so that the even frames' is
// [3i] - [3i + 2]: the two independent streams of the stratified pixel sampler.
@group(1) @binding(1) var<storage, read_write> accum: array<vec4f>;
// [0] rays traced (camera, extension and shadow rays), [1] non-finite samples, [2] paths
// finished (the renderer checks it against the pixels: see main).
@group(1) @binding(2) var<storage, read_write> counters: array<atomic<u32>>;
// Per invocation of the frame (tile after tile, `params.variance_base` workgroups of 64 before
// this dispatch's first): x = the sum over its pixels of |l|^2 - l . m, where l is the frame's
// sample and m the pixel's mean over earlier frames that l does not depend on: with the
// stratified sampler, the earlier frames of the pixel's other stream (a stream's own frames
// share its scramble seeds, and their points avoid each other); with independent pixels, all
// earlier frames. y = how many of its pixels had such frames. Given m, l's camera point is still
// uniform and its path unbiased for that point whatever guide the earlier frames chose, so
// E[l . m] = |mu|^2 and x / (3 y) estimates the frame's per-sample variance (over pixels and
// channels) without bias: what the renderer needs to tell which kernel pays
// (`tracer::FrameStats::variance`). It is the variance of one sample with an independent
// position: a pixel's footprint counts at its unstratified size, in both kernels alike.
@group(1) @binding(3) var<storage, read_write> lane_variance: array<vec2f>;
// Per workgroup: its 64 invocations' `lane_variance` summed in lane order (`sum_lane_variance`).
@group(1) @binding(4) var<storage, read_write> frame_variance: array<vec2f>;

// One record per voxel of the guide's grid (x fastest); a single empty record when unguided.
@group(2) @binding(0) var<storage, read> records: array<IrradianceRecord>;
// Per voxel (totals.wgsl) the records' masked totals for the six axis masks
// (record_totals.wgsl), then under LEARN the voxel's learned alpha and irradiance per axis
// (learn.wgsl); after them each voxel's group sums of each mask (`pick_guided_bin`).
@group(2) @binding(1) var<storage, read> record_totals: array<f32>;
// The frame's training sums (training.wgsl); one unused voxel unless LEARN.
@group(2) @binding(2) var<storage, read_write> training: array<atomic<u32>>;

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

// What a path carries from vertex to vertex: the current ray (o, d), the throughput and the
// radiance so far.
struct PathState {
    o: vec3f,
    d: vec3f,
    throughput: vec3f,
    radiance: vec3f,
    // Solid-angle pdf of the BSDF sample that made the current segment; 0 after a delta
    // (specular) event or at the camera, where emission is counted without MIS.
    prev_pdf: f32,
    // Rays traced (extension and shadow).
    rays: u32,
}

// The camera ray through a point of the pixel: the stratified sampler's (rng.wgsl's
// `pixel_jitter`), the independent one's, or the centre. It draws the path's first two numbers
// whichever it uses, so the rest of a path's numbers do not depend on the pixel sampler.
fn camera_ray(pixel: vec2u) -> PathState {
    var jitter = rand_2f();
    // flags bit 0: sample pixel centres (tests that aim rays exactly at edges and vertices).
    if ((params.flags & FLAG_NO_JITTER) != 0u) {
        jitter = vec2f(0.5);
    } else if ((params.flags & FLAG_INDEPENDENT_PIXELS) == 0u) {
        jitter = pixel_jitter(pixel.y * params.width + pixel.x, params.frame, params.seed);
    }
    let ndc = vec2f(
        (2.0 * (f32(pixel.x) + jitter.x) / f32(params.width) - 1.0) * params.tan_half_fov * params.aspect,
        (1.0 - 2.0 * (f32(pixel.y) + jitter.y) / f32(params.height)) * params.tan_half_fov,
    );
    let d = normalize(params.cam_forward + ndc.x * params.cam_right + ndc.y * params.cam_up);
    return PathState(params.cam_pos, d, vec3f(1.0), vec3f(0.0), 0.0, 0u);
}

// Emission of a surface the current ray hit at distance t, MIS-weighted against NEE unless the
// segment came from the camera or a delta event, or there is no NEE (emitter_count 0).
fn add_emission(st: ptr<function, PathState>, s: Surface, m: GpuMaterial, t: f32, front: bool) {
    if (s.light_pdf > 0.0 && (front || m.two_sided != 0u)) {
        var w = 1.0;
        if ((*st).prev_pdf > 0.0 && params.emitter_count > 0u) {
            let cos_l = abs(dot((*st).d, s.ng));
            let pdf_light = s.light_pdf * t * t / max(cos_l, 1e-12);
            w = power_heuristic((*st).prev_pdf, pdf_light);
        }
        (*st).radiance += (*st).throughput * m.emission * w;
    }
}

// The guide at a diffuse vertex: its record, prepared for the normal, and the mixture weight.
struct VertexGuide {
    // alpha = 0 (pure BSDF sampling) without a record; g is then unused.
    a: f32,
    g: RecordGuide,
    // The voxel whose record this is, and the axis of its mask; -1 outside the grid, unguided,
    // or where the record is not needed (alpha 0 and no training).
    voxel: i32,
    axis: u32,
    // The learning guide's cosine product: each bin's weight times the cosine of its centre
    // with the axis normal (record_axis_cos), in the pick, the pdf and the totals alike, so
    // the density approaches radiance x cosine and stays exact (piecewise constant per bin).
    cosine: bool,
}

// The voxel whose record guides a vertex at p with normal n. The learning guide jitters the
// point over a box projected onto the vertex's tangent plane first (record_lookup_offset): a
// filter of the records along the surface, so the guide has no voxel-sized blocks. It stays
// exact because the choice does not depend on the direction: sampling, pdf and MIS all use the
// record chosen here. Along the normal the jitter only reached voxels off the surface (the
// water above the underwater floor, the far side of a thin wall), whose records describe other
// light: with the full box the guided underwater image had per-sample variance 12.6 against
// 9.7 with the projected one (1024², 8 spp, mean of 4 seeds).
fn guide_voxel(p: vec3f, n: vec3f) -> i32 {
    if (LEARN) {
        let u = vec3f(rand_2f(), rand_f32());
        return voxel_index(p + record_lookup_offset(u, n, 1.0 / params.grid_inv_size));
    }
    return voxel_index(p);
}

fn guide_at(p: vec3f, ns: vec3f) -> VertexGuide {
    var vg: VertexGuide;
    vg.voxel = -1;
    if (GUIDED) {
        let vi = guide_voxel(p, ns);
        var alpha = params.alpha;
        if (LEARN && vi >= 0) {
            alpha = record_totals[TOTALS_PER_VOXEL * u32(vi) + TOTALS_ALPHA];
        }
        // A voxel that learned not to guide (alpha 0) needs its record only to train.
        if (vi >= 0 && (alpha > 0.0 || (LEARN && trains))) {
            // The mask of ns' dominant axis (exact: sampling and pdf share it), whose total
            // was computed once per voxel.
            vg.voxel = vi;
            let axis = record_axis_of(ns);
            vg.axis = axis;
            vg.g = RecordGuide(record_axis_mask(axis), record_totals[TOTALS_PER_VOXEL * u32(vi) + axis], params.curve);
            vg.cosine = LEARN && (params.flags & FLAG_COSINE_PRODUCT) != 0u;
            vg.a = record_effective_alpha(alpha, vg.g);
        }
    }
    return vg;
}

// Word w of the vertex's record, loaded alone where it is used: each use needs one bin or one
// group of 8, and the whole record is 16 loads (and, indexed by a lane's bin, a copy).
fn vertex_word(vg: VertexGuide, w: u32) -> u32 {
    return records[u32(vg.voxel)].words[(w >> 2u) & 3u][w & 3u];
}

// The weight the vertex samples bin b by: the masked weight, times the bin's axis cosine
// under the cosine product.
fn vertex_bin_weight(vg: VertexGuide, bin: u32) -> f32 {
    return record_product_weight_in_word(vertex_word(vg, record_word_index(bin)), vg.g, bin, vg.cosine, vg.axis);
}

// The guide's density in bin `bin` (record_pdf's, for a bin already found; 0 for an empty
// guide).
fn vertex_bin_pdf(vg: VertexGuide, bin: u32) -> f32 {
    return record_guide_bin_pdf(vertex_bin_weight(vg, bin), vg.g.total);
}

// The density with which a diffuse vertex samples w, given the cosine lobe's pdf_bsdf there:
// the one-sample mixture where guided, else the lobe alone.
fn mixture_pdf(vg: VertexGuide, w: vec3f, pdf_bsdf: f32) -> f32 {
    if (vg.a > 0.0) {
        return record_mixture_pdf(vg.a, vertex_bin_pdf(vg, record_dir_to_bin(w)), pdf_bsdf);
    }
    return pdf_bsdf;
}

// Next-event estimation at a diffuse vertex p (normals ng, ns facing the ray, shadow rays
// from po, BSDF value f): one emitter point, MIS-weighted against the vertex's own sampling.
fn next_event(
    st: ptr<function, PathState>, p: vec3f, ng: vec3f, ns: vec3f, po: vec3f, f: vec3f, vg: VertexGuide,
) {
    let u_pick = rand_2f();
    let u_point = rand_2f();
    let ls = sample_emitter(u_pick, u_point, params.emitter_count);
    let to_l = ls.p - p;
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
        (*st).rays += 1u;
        if (!occluded(po, wi, dist * 0.9999)) {
            let pdf_light = ls.pdf_area * dist2 / cos_l;
            let w = power_heuristic(pdf_light, mixture_pdf(vg, wi, cos_s * INV_PI));
            (*st).radiance += (*st).throughput * f * lm.emission * (cos_s * w / pdf_light);
        }
    }
}

// record_pick_bin with the group sums of the vertex's record under its mask read from the
// record-totals pass instead of computed: 16 loads and one group's 8 bins at most.
fn pick_guided_bin(vg: VertexGuide, target_sum: f32) -> u32 {
    let voxels = params.grid_dims.x * params.grid_dims.y * params.grid_dims.z;
    let base = TOTALS_PER_VOXEL * voxels + TOTALS_GROUP_SUMS * u32(vg.voxel) + RECORD_GROUPS * vg.axis;
    var scan = RecordGroupScan(0.0, RECORD_GROUPS, 0u);
    for (var w = 0u; w < RECORD_GROUPS; w++) {
        if (record_scan_group(&scan, w, record_totals[base + w], target_sum)) {
            break;
        }
    }
    let group = record_scanned_group(scan);
    let t = record_scanned_target(scan, target_sum);
    return record_pick_in_word(vertex_word(vg, group), vg.g, group, t, vg.cosine, vg.axis);
}

// Direction sampling: the guide with probability a (the coin is drawn only when a > 0), else
// the cosine lobe.
fn sample_diffuse(ns: vec3f, vg: VertexGuide) -> vec3f {
    if (vg.a > 0.0 && rand_f32() < vg.a) {
        let u_bin = rand_f32();
        let u_dir = rand_2f();
        return record_sample_in_bin(pick_guided_bin(vg, u_bin * vg.g.total), u_dir);
    }
    return onb(ns) * cosine_hemisphere(rand_2f());
}

// A diffuse vertex: NEE, then the next segment. False when the path ends here.
fn diffuse_step(st: ptr<function, PathState>, s: Surface, m: GpuMaterial, ng: vec3f, ns: vec3f) -> bool {
    let po = offset_ray(s.p, ng);
    let f = m.albedo * INV_PI;
    let vg = guide_at(s.p, ns);
    if (params.emitter_count > 0u) {
        next_event(st, s.p, ng, ns, po, f, vg);
    }
    if (LEARN) {
        bootstrap_training_target(st, m, vg);
    }
    let wo = sample_diffuse(ns, vg);
    let cos_o = dot(wo, ns);
    // Below the shading or the true surface: the integrand is 0 there.
    if (cos_o <= 0.0 || dot(wo, ng) <= 0.0) {
        keep_training_vertex(vg, TrainVertex(0u, 0u, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0));
        return false;
    }
    // The estimator divides by the exact mixture density (mixture_pdf's, with the direction's
    // bin found once for it and for the training sample); unguided, f cos / pdf is the albedo.
    // The guide's density is needed only where it is mixed in or trained on: where guide_at
    // kept the voxel.
    let pdf_bsdf = cos_o * INV_PI;
    var bin = 0u;
    var pg = 0.0;
    if (GUIDED && vg.voxel >= 0) {
        bin = record_dir_to_bin(wo);
        pg = vertex_bin_pdf(vg, bin);
    }
    let pdf = select(pdf_bsdf, record_mixture_pdf(vg.a, pg, pdf_bsdf), vg.a > 0.0);
    if (vg.a > 0.0) {
        (*st).throughput *= f * (cos_o / pdf);
    } else {
        (*st).throughput *= m.albedo;
    }
    if (LEARN) {
        let t = TrainVertex(
            0u, bin, pdf, pg, pdf_bsdf, luminance(f), cos_o, luminance((*st).throughput), luminance((*st).radiance), -1.0,
        );
        keep_training_vertex(vg, t);
    }
    (*st).prev_pdf = pdf;
    (*st).o = po;
    (*st).d = wo;
    return true;
}

// A smooth dielectric vertex: reflect or refract. False when the path ends here.
fn dielectric_step(
    st: ptr<function, PathState>, s: Surface, m: GpuMaterial, ng: vec3f, ns: vec3f, front: bool,
) -> bool {
    // Shading normal for smooth refraction; it must face the ray too.
    var n = ns;
    if (dot(n, (*st).d) >= 0.0) {
        n = ng;
    }
    last_vertex_kept = false;
    let eta = select(m.ior, 1.0 / m.ior, front);
    let ds = sample_dielectric((*st).d, n, eta, rand_f32());
    // A shading normal can send the ray to the wrong side of the true surface.
    if ((dot(ds.wo, ng) > 0.0) == ds.refracted) {
        return false;
    }
    (*st).throughput *= ds.weight;
    (*st).o = offset_ray(s.p, select(ng, -ng, ds.refracted));
    (*st).d = ds.wo;
    (*st).prev_pdf = 0.0;
    return true;
}

// A diffuse vertex's training sample, kept until the path ends: the radiance that arrives
// along its direction is known only then.
struct TrainVertex {
    voxel: u32,
    bin: u32,
    // Mixture, guide and cosine-lobe densities of the sampled direction (0: no direction,
    // a sample of value 0).
    pdf: f32,
    pdf_guide: f32,
    pdf_bsdf: f32,
    // Luminance of the BSDF value, and the cosine at the vertex.
    f: f32,
    cos_o: f32,
    // Luminance of the throughput after the vertex, and of the path's radiance after its NEE.
    throughput: f32,
    radiance: f32,
    // The bootstrapped training target (bootstrap_training_target), or -1 where the next
    // vertex gave none and the path's own L is the target.
    boot: f32,
}

var<private> train: array<TrainVertex, TRAIN_VERTICES>;
var<private> train_count: u32;
// Whether the path's previous vertex is the last kept training vertex (so the next diffuse
// vertex can give it a bootstrapped target); cleared by every other vertex.
var<private> last_vertex_kept: bool;
// Whether this invocation's paths train the guide in this frame (set once in main, under
// LEARN; uniform over the workgroup).
var<private> trains: bool;

fn luminance(c: vec3f) -> f32 {
    return dot(c, vec3f(0.2126, 0.7152, 0.0722));
}

// Keeps t for the vertex's voxel: under LEARN, inside the grid, for the path's first
// TRAIN_VERTICES such vertices.
fn keep_training_vertex(vg: VertexGuide, t: TrainVertex) {
    if (!LEARN || !trains || vg.voxel < 0 || train_count >= TRAIN_VERTICES) {
        return;
    }
    train[train_count] = t;
    train[train_count].voxel = u32(vg.voxel);
    train[train_count].boot = -1.0;
    train_count += 1u;
    last_vertex_kept = true;
}

// Adds a fixed-point value to the (lo, hi) pair at i. The carry is counted by the add that
// wraps lo, so the pair's final value is the exact integer sum in any order.
fn train_add(i: u32, v: u32) {
    if (v == 0u) {
        return;
    }
    let old = atomicAdd(&training[i], v);
    if (old > 0xffffffffu - v) {
        atomicAdd(&training[i + 1u], 1u);
    }
}

// The path's training samples, once its radiance (luminance) is known. Per kept vertex:
// L = (radiance gained after the vertex) / (throughput after it) estimates the radiance that
// arrived along the sampled direction, so L / pdf added to the direction's bin, over the
// voxel's sample count, estimates the bin's integral of incident radiance (times the cosine
// under FLAG_TRAIN_COSINE), and 1 / p added beside it estimates the bin's solid angle: their
// ratio is the bin's mean radiance without the variance of 1 / p (the learn pass uses it).
// With integrand f cos L, the sum of integrand^2 / (pdf_k pdf) over samples drawn with pdf
// estimates the second moment the estimator would have with mixture
// weight alpha_k: the learn pass picks the smallest.
//
// The moments cost five atomic adds a vertex, most of the splat's time, and only their ratios
// matter, so they come from one path in TRAIN_MOMENT_STRIDE (`with_moments`), a different
// quarter of the pixels each frame.
fn splat_training(radiance: f32, with_moments: bool) {
    let cosine = (params.flags & FLAG_TRAIN_COSINE) != 0u;
    for (var i = 0u; i < train_count; i++) {
        let t = train[i];
        let base = t.voxel * TRAIN_STRIDE;
        train_add(base + TRAIN_COUNT, 1u);
        if (!(t.throughput > 0.0) || !(t.pdf > 0.0)) {
            continue;
        }
        let l_path = max(radiance - t.radiance, 0.0) / t.throughput;
        let l = select(l_path, t.boot, t.boot >= 0.0);
        let e_bins = bitcast<i32>(atomicLoad(&training[base + TRAIN_EXPONENTS]));
        let x = select(l, l * t.cos_o, cosine) / t.pdf;
        train_add(base + TRAIN_BINS + 2u * t.bin, train_fixed(x, e_bins));
        let e_weights = bitcast<i32>(atomicLoad(&training[base + TRAIN_EXPONENTS + 2u]));
        train_add(base + TRAIN_WEIGHTS + 2u * t.bin, train_fixed(1.0 / t.pdf, e_weights));
        if (!with_moments) {
            continue;
        }
        let e_moments = bitcast<i32>(atomicLoad(&training[base + TRAIN_EXPONENTS + 1u]));
        // The moments are of the estimator as it runs, so of the path's own L.
        let integrand = t.f * t.cos_o * l_path;
        let sq = integrand * integrand / t.pdf;
        for (var k = 0u; k < TRAIN_ALPHAS; k++) {
            let ak = train_alpha(k);
            let pk = ak * t.pdf_guide + (1.0 - ak) * t.pdf_bsdf;
            train_add(base + TRAIN_MOMENTS + 2u * k, train_fixed(sq / pk, e_moments));
        }
    }
}

// At a diffuse vertex y whose predecessor x on the path is the last kept training vertex: x's
// training target from y's learned irradiance instead of the rest of the path (a bootstrapped,
// SARSA-like target: Dahm & Keller 2017, Kim & Kim 2021). What arrives at x from y is y's
// emission and NEE, which the path has just added (MIS-weighted, as the path's own L has
// them), plus what y reflects of the light its NEE does not find, which y's records learn:
// albedo / pi times their irradiance over y's hemisphere. Where light arrives after many
// bounces and rarely (a room lit through a door ajar) the path's own L is mostly 0 with rare
// large values, and the records learned from it were noise; y's irradiance averages every
// sample of y's voxel. Only the records learn from it: the image's estimator and the alpha's
// moments use the path's own L, so the image stays unbiased whatever the target.
fn bootstrap_training_target(st: ptr<function, PathState>, m: GpuMaterial, vg: VertexGuide) {
    if (last_vertex_kept && vg.voxel >= 0) {
        let i = train_count - 1u;
        // TOTALS_NO_IRRADIANCE (and NaN) fail the test.
        let e = record_totals[TOTALS_PER_VOXEL * u32(vg.voxel) + TOTALS_IRRADIANCE + vg.axis];
        if (e >= 0.0 && train[i].throughput > 0.0) {
            // The radiance the path has gained since x, plus the reflected light y's records
            // predict weighted by the path's throughput at y, over x's throughput: the
            // throughput carries Russian roulette's 1 / q between x and y, so the target
            // keeps the expectation of the path's own L (0 where roulette ended the path).
            let gained = max(luminance((*st).radiance) - train[i].radiance, 0.0);
            let predicted = luminance((*st).throughput) * luminance(m.albedo) * INV_PI * e;
            train[i].boot = (gained + predicted) / train[i].throughput;
        }
    }
    last_vertex_kept = false;
}

// Russian roulette: survive with probability q and reweight by 1 / q. False when killed.
fn survives_roulette(st: ptr<function, PathState>) -> bool {
    let q = min(max3((*st).throughput), 0.95);
    if (!(rand_f32() < q)) {
        return false;
    }
    (*st).throughput /= q;
    return true;
}

// One segment of a path: intersect, add what it hits emits, then (below max depth) the
// vertex's step and Russian roulette. False when the path ends here.
fn extend(st: ptr<function, PathState>, segments: u32) -> bool {
    (*st).rays += 1u;
    let hit = intersect_scene((*st).o, (*st).d, F32_MAX);
    if (hit.prim == 0xffffffffu) {
        return false;
    }
    let s = surface_at((*st).o, (*st).d, hit);
    let m = materials[s.material];
    let front = dot((*st).d, s.ng) < 0.0;
    add_emission(st, s, m, hit.t, front);
    if (segments == params.max_depth) {
        return false;
    }
    // Normals on the side the ray arrives from.
    let ng = select(-s.ng, s.ng, front);
    let ns = select(-s.ns, s.ns, front);
    var alive: bool;
    if (m.kind == MAT_DIELECTRIC) {
        alive = dielectric_step(st, s, m, ng, ns, front);
    } else {
        alive = diffuse_step(st, s, m, ng, ns);
    }
    return alive && (segments < params.rr_depth || survives_roulette(st));
}

// A pixel's path from its camera ray; its random numbers depend on the pixel and frame only.
fn begin_path(pixel: vec2u) -> PathState {
    rng_init(pixel.y * params.width + pixel.x, params.frame, params.seed);
    train_count = 0u;
    last_vertex_kept = false;
    return camera_ray(pixel);
}

// The path's training samples, then its radiance into the pixel's sums. Returns 1 for a
// non-finite sample.
fn finish_path(pixel: vec2u, st: PathState) -> u32 {
    if (LEARN && train_count > 0u) {
        let path = pixel.y * params.width + pixel.x + params.frame;
        splat_training(luminance(st.radiance), path % TRAIN_MOMENT_STRIDE == 0u);
    }
    let index = pixel.y * params.width + pixel.x;
    let l = st.radiance;
    let earlier = accum[3u * index];
    accum[3u * index] = earlier + vec4f(l, 1.0);
    accum[3u * index + 1u] += vec4f(l * l, 0.0);
    let odd_frame = (params.frame & 1u) != 0u;
    let odd = accum[3u * index + 2u];
    if (odd_frame) {
        accum[3u * index + 2u] = odd + vec4f(l, 1.0);
    }
    // The earlier frames l is independent of (see `lane_variance`).
    var m = select(odd, earlier - odd, odd_frame);
    if ((params.flags & FLAG_INDEPENDENT_PIXELS) != 0u) {
        m = earlier;
    }
    let bad = any(l != l) || any(abs(l) > vec3f(F32_MAX));
    // An earlier non-finite sample (counted when it came) leaves m non-finite: no estimate.
    let m_finite = all(abs(m.xyz) <= vec3f(F32_MAX));
    if (m.w > 0.0 && !bad && m_finite) {
        variance_sum += vec2f(dot(l, l) - dot(l, m.xyz / m.w), 1.0);
    }
    return select(0u, 1u, bad);
}

// This invocation's share of its workgroup's `frame_variance` (finish_path adds to it).
var<private> variance_sum: vec2f;

// Pixel j of the dispatch's tile, row-major.
fn tile_pixel(j: u32) -> vec2u {
    return vec2u(params.tile_x + j % params.tile_w, params.tile_y + j / params.tile_w);
}

// Whether workgroup w trains in this frame: one in TRAIN_GROUP_STRIDE, each in turn, so every
// pixel's paths train once in TRAIN_GROUP_STRIDE frames (its workgroup index within a tile
// does not change between frames).
fn trains_in_frame(w: u32) -> bool {
    return (w + params.frame) % TRAIN_GROUP_STRIDE == 0u;
}

// Path regeneration: each invocation traces its pixels' paths one after another in one loop of
// segments, starting the next path in the iteration after one ends. A SIMD group then runs
// until its lanes' paths *together* are done, not until the longest of one path per lane is:
// paths end at very different depths under Russian roulette, and one path per lane left most
// lanes idle. The image is the same bits: a path's random numbers and arithmetic do not depend
// on which lane traces it. Lavapipe ends every loop of a SIMD group once the group has run
// 65,535 iterations of all its loops together, silently: the finished paths are counted
// (counters[2]) and a frame that finished fewer than its pixels is an error.
@compute @workgroup_size(64, 1, 1)
fn main(
    @builtin(global_invocation_id) gid: vec3u,
    @builtin(num_workgroups) nwg: vec3u,
    @builtin(workgroup_id) wid: vec3u,
) {
    trains = LEARN && trains_in_frame(wid.x);
    let lanes = nwg.x * 64u;
    let tile_pixels = params.tile_w * params.tile_h;
    var j = gid.x;
    var rays = 0u;
    var bad = 0u;
    var paths = 0u;
    if (j < tile_pixels) {
        var pixel = tile_pixel(j);
        var st = begin_path(pixel);
        var segments = 1u;
        loop {
            let alive = extend(&st, segments);
            segments += 1u;
            if (!alive) {
                rays += st.rays;
                bad += finish_path(pixel, st);
                paths += 1u;
                j += lanes;
                if (j >= tile_pixels) {
                    break;
                }
                pixel = tile_pixel(j);
                st = begin_path(pixel);
                segments = 1u;
            }
        }
    }
    // No workgroup memory and no barrier: on lavapipe a kernel with a barrier is compiled as a
    // coroutine (each SIMD group suspends there), and that alone cost the unguided kernel 11.5 %
    // of its instructions (callgrind, the 24-triangle box; ARCHITECTURE.md § 4). The workgroup's sums are a second,
    // tiny pass.
    atomicAdd(&counters[0], rays);
    atomicAdd(&counters[1], bad);
    atomicAdd(&counters[2], paths);
    lane_variance[params.variance_base * 64u + gid.x] = variance_sum;
}

// `frame_variance`, slot by slot: the 64 lanes' sums in lane order. One invocation per slot,
// rows of `nwg.x * 64` slots.
@compute @workgroup_size(64, 1, 1)
fn sum_lane_variance(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) nwg: vec3u) {
    let slot = gid.y * nwg.x * 64u + gid.x;
    if (slot >= arrayLength(&frame_variance)) {
        return;
    }
    var v = vec2f(0.0);
    for (var i = 0u; i < 64u; i++) {
        v += lane_variance[64u * slot + i];
    }
    frame_variance[slot] = v;
}

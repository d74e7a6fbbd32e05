// BVH traversal and the watertight ray/triangle test. Rust twin: `tracer::bvh::traverse`
// (same steps in the same order; see its docs for the layout and the algorithm). The loops
// here are shaped for SIMD lanes (while-while: inner nodes, then a leaf's triangles, each in
// its own loop; 4 % faster on the 24-triangle box and 10 % on cornell-wall on lavapipe than
// one loop doing either), the nodes and triangles visited, and their order, are the twin's.
//
// The scene's bind group (group 0) is declared here so every kernel that traces rays shares
// one layout: nodes, reordered triangles, per-triangle shading normals, materials, emitters.

#import constants

// The packed nodes (`tracer::bvh::packed`): a record holds both children of an interior node,
// each a box as three words of f16 pairs in box space and a link; record 0 holds the box space
// (origin's bits in `a.bounds`, scale's in `a.link`) and the root (`b`). A step of the
// traversal loads one record, 8 words; with f32 nodes it loaded 14 (lavapipe pays by the word).
struct BvhChild {
    bounds: vec3u,
    link: u32,
}

struct BvhPair {
    a: BvhChild,
    b: BvhChild,
}

// `light_pdf` is the area density of picking a point on this triangle by next-event
// estimation (emitter pmf / area), 0 for non-emitters, as bits of an f32.
struct GpuTriangle {
    v0: vec3f,
    material: u32,
    v1: vec3f,
    light_pdf: u32,
    v2: vec3f,
    pad1: u32,
}

@group(0) @binding(0) var<storage, read> bvh_nodes: array<BvhPair>;
@group(0) @binding(1) var<storage, read> bvh_tris: array<GpuTriangle>;

const BVH_STACK_SIZE: u32 = 32u;
// The traversal stack, at module scope: WGSL zero-fills a function's `var` at every call, and
// llvmpipe keeps an array indexed at run time in scratch memory, so a stack declared in
// `traverse` cost 32 stores per ray. Private variables are zero-filled once per invocation.
// 12-15 % faster unguided frames on lavapipe (cornell-wall, underwater, the 24-triangle box;
// 256², medians of 4 interleaved runs). `traverse` never nests, so one stack serves every call.
var<private> stack: array<u32, BVH_STACK_SIZE>;
const DIR_EPS: f32 = 1e-20;
// A link with this bit is a leaf: count in bits 27..31, first triangle in the low 27 bits.
const LEAF_BIT: u32 = 0x80000000u;
const LEAF_COUNT_SHIFT: u32 = 27u;
const LEAF_FIRST_MASK: u32 = 0x07ffffffu;
const LEAF_MAX_COUNT: u32 = 15u;
const SLAB_EXIT_SCALE: f32 = 1.00000095367431640625;
const NO_HIT: f32 = 3.40282347e38;
// pbrt's gamma(n) = n u / (1 - n u), u = 2^-24 (the Rust twin computes the same f32 values).
const GAMMA_2: f32 = 1.1920930376163597e-07;
const GAMMA_3: f32 = 1.788139627478813e-07;
const GAMMA_5: f32 = 2.980233091420814e-07;

struct Ray {
    o: vec3f,
    d: vec3f,
    k: vec3u,
    s: vec3f,
}

// The ray in box space: `(o - origin) * scale` and `1 / safe(d * scale)`.
struct BoxRay {
    o: vec3f,
    inv_d: vec3f,
}

struct Hit {
    t: f32,
    // Reordered triangle index; 0xffffffff for a miss.
    prim: u32,
    // Barycentric weights of v1 and v2.
    u: f32,
    v: f32,
}

fn safe_component(x: f32) -> f32 {
    if (abs(x) < DIR_EPS) {
        // copysign: -0.0 counts as negative, as in Rust.
        return select(DIR_EPS, -DIR_EPS, (bitcast<u32>(x) & 0x80000000u) != 0u);
    }
    return x;
}

fn make_ray(o: vec3f, d: vec3f) -> Ray {
    let a = abs(d);
    var kz = 2u;
    if (a.x >= a.y && a.x >= a.z) {
        kz = 0u;
    } else if (a.y >= a.z) {
        kz = 1u;
    }
    var kx = (kz + 1u) % 3u;
    var ky = (kx + 1u) % 3u;
    if (d[kz] < 0.0) {
        let t = kx;
        kx = ky;
        ky = t;
    }
    let s = vec3f(d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]);
    return Ray(o, d, vec3u(kx, ky, kz), s);
}

// The header's box space applied to a ray (twin: `BoxRay::new`).
fn box_ray(ray: Ray, head: BvhChild) -> BoxRay {
    let scale = bitcast<f32>(head.link);
    let d = ray.d * scale;
    let inv_d = vec3f(1.0 / safe_component(d.x), 1.0 / safe_component(d.y), 1.0 / safe_component(d.z));
    return BoxRay((ray.o - bitcast<vec3f>(head.bounds)) * scale, inv_d);
}

struct ChildBox {
    min: vec3f,
    max: vec3f,
}

// A child's box from its three words of f16 pairs: (min.x, min.y), (min.z, max.x),
// (max.y, max.z). Exact, so the Rust twin (`packed::decode_bounds`) tests the same box
// (compared bit for bit by the `decode_boxes` test kernel). `unpack2x16float` was cheaper on
// lavapipe than the same decode by integer operations (175.0 against 181.3 M instructions).
fn decode_bounds(bounds: vec3u) -> ChildBox {
    let w0 = unpack2x16float(bounds.x);
    let w1 = unpack2x16float(bounds.y);
    let w2 = unpack2x16float(bounds.z);
    return ChildBox(vec3f(w0, w1.x), vec3f(w1.y, w2));
}

fn slab(ray: BoxRay, bounds: vec3u, t_max: f32) -> f32 {
    let b = decode_bounds(bounds);
    let t0 = (b.min - ray.o) * ray.inv_d;
    let t1 = (b.max - ray.o) * ray.inv_d;
    let lo = min(t0, t1);
    let hi = max(t0, t1);
    let entry = max(max(lo.x, lo.y), max(lo.z, 0.0));
    let exit = min(min(hi.x, hi.y), min(hi.z, t_max)) * SLAB_EXIT_SCALE;
    return select(NO_HIT, entry, entry <= exit);
}

fn diff_of_products(a: f32, b: f32, c: f32, d: f32) -> f32 {
    let cd = c * d;
    return fma(a, b, -cd) + fma(-c, d, cd);
}

// (t, u, v) with t = -1 for a miss.
fn intersect_triangle(ray: Ray, v0: vec3f, v1: vec3f, v2: vec3f, t_max: f32) -> vec3f {
    let kx = ray.k.x;
    let ky = ray.k.y;
    let kz = ray.k.z;
    let a = v0 - ray.o;
    let b = v1 - ray.o;
    let c = v2 - ray.o;
    let ax = a[kx] - ray.s.x * a[kz];
    let ay = a[ky] - ray.s.y * a[kz];
    let bx = b[kx] - ray.s.x * b[kz];
    let by = b[ky] - ray.s.y * b[kz];
    let cx = c[kx] - ray.s.x * c[kz];
    let cy = c[ky] - ray.s.y * c[kz];
    let u = diff_of_products(cx, by, cy, bx);
    let v = diff_of_products(ax, cy, ay, cx);
    let w = diff_of_products(bx, ay, by, ax);
    if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) {
        return vec3f(-1.0);
    }
    let det = u + v + w;
    if (det == 0.0) {
        return vec3f(-1.0);
    }
    let az = ray.s.z * a[kz];
    let bz = ray.s.z * b[kz];
    let cz = ray.s.z * c[kz];
    let t = (u * az + v * bz + w * cz) / det;
    if (!(t > 0.0 && t < t_max)) {
        return vec3f(-1.0);
    }
    // pbrt's conservative bound on the rounding error of t (see the Rust twin).
    let max_x = max(max(abs(ax), abs(bx)), abs(cx));
    let max_y = max(max(abs(ay), abs(by)), abs(cy));
    let max_z = max(max(abs(az), abs(bz)), abs(cz));
    let delta_x = GAMMA_5 * (max_x + max_z);
    let delta_y = GAMMA_5 * (max_y + max_z);
    let delta_z = GAMMA_3 * max_z;
    let delta_e = 2.0 * (GAMMA_2 * max_x * max_y + delta_y * max_x + delta_x * max_y);
    let max_e = max(max(abs(u), abs(v)), abs(w));
    let delta_t = 3.0 * (GAMMA_3 * max_e * max_z + delta_e * max_z + delta_z * max_e) / abs(det);
    if (t <= delta_t) {
        return vec3f(-1.0);
    }
    let rcp = 1.0 / det;
    return vec3f(t, v * rcp, w * rcp);
}

// Nearest hit with 0 < t < t_max (any_hit = false), or the first hit found (any_hit = true).
fn traverse(ray: Ray, t_max: f32, any_hit: bool) -> Hit {
    var best = Hit(t_max, 0xffffffffu, 0.0, 0.0);
    let head = bvh_nodes[0];
    let rb = box_ray(ray, head.a);
    if (slab(rb, head.b.bounds, t_max) == NO_HIT) {
        return best;
    }
    var sp = 0u;
    var link = head.b.link;
    loop {
        // Down the inner nodes to a leaf, then the leaf's triangles: each in its own loop
        // (while-while), so that a SIMD group's inner-node steps and triangle tests do not run
        // masked inside each other's iterations.
        var done = false;
        while ((link & LEAF_BIT) == 0u) {
            let pair = bvh_nodes[link];
            var near = pair.a.link;
            var far = pair.b.link;
            var dn = slab(rb, pair.a.bounds, best.t);
            var df = slab(rb, pair.b.bounds, best.t);
            if (df < dn) {
                let tn = near;
                near = far;
                far = tn;
                let td = dn;
                dn = df;
                df = td;
            }
            if (dn == NO_HIT) {
                if (sp == 0u) {
                    done = true;
                    break;
                }
                sp -= 1u;
                link = stack[sp];
            } else {
                link = near;
                if (df != NO_HIT) {
                    stack[sp] = far;
                    sp += 1u;
                }
            }
        }
        if (done) {
            break;
        }
        let first = link & LEAF_FIRST_MASK;
        let end = first + ((link >> LEAF_COUNT_SHIFT) & LEAF_MAX_COUNT);
        for (var i = first; i < end; i++) {
            let tri = bvh_tris[i];
            let h = intersect_triangle(ray, tri.v0, tri.v1, tri.v2, best.t);
            if (h.x > 0.0) {
                best = Hit(h.x, i, h.y, h.z);
                if (any_hit) {
                    return best;
                }
            }
        }
        if (sp == 0u) {
            break;
        }
        sp -= 1u;
        link = stack[sp];
    }
    return best;
}

fn intersect_scene(o: vec3f, d: vec3f, t_max: f32) -> Hit {
    return traverse(make_ray(o, d), t_max, false);
}

fn occluded(o: vec3f, d: vec3f, t_max: f32) -> bool {
    return traverse(make_ray(o, d), t_max, true).prim != 0xffffffffu;
}

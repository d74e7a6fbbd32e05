// The scene as the kernels see it: materials, shading normals and emitters (group 0, after the
// BVH's bindings), and the surface interaction built from a hit. Rust side:
// `tracer::gpu_scene` (structs with layout tests against this file).

#import bvh

const MAT_DIFFUSE: u32 = 0u;
const MAT_DIELECTRIC: u32 = 1u;

struct GpuMaterial {
    albedo: vec3f,
    kind: u32,
    emission: vec3f,
    ior: f32,
    two_sided: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

struct TriNormals {
    n0: vec3f,
    pad0: f32,
    n1: vec3f,
    pad1: f32,
    n2: vec3f,
    pad2: f32,
}

// One entry of Vose's alias table over emissive triangles, power-proportional.
struct AliasEntry {
    prob: f32,
    alias_to: u32,
    // Reordered triangle index of this emitter.
    tri: u32,
    // Probability of picking this emitter.
    pmf: f32,
}

@group(0) @binding(2) var<storage, read> tri_normals: array<TriNormals>;
@group(0) @binding(3) var<storage, read> materials: array<GpuMaterial>;
@group(0) @binding(4) var<storage, read> emitters: array<AliasEntry>;

struct Surface {
    p: vec3f,
    // Geometric normal from the winding (front face side), unit.
    ng: vec3f,
    // Interpolated shading normal, unit, on the same side as ng.
    ns: vec3f,
    material: u32,
    // Area density of next-event estimation picking this point (0: not an emitter).
    light_pdf: f32,
}

fn surface_at(o: vec3f, d: vec3f, h: Hit) -> Surface {
    let tri = bvh_tris[h.prim];
    let w0 = 1.0 - h.u - h.v;
    let p = w0 * tri.v0 + h.u * tri.v1 + h.v * tri.v2;
    let ng = normalize(cross(tri.v1 - tri.v0, tri.v2 - tri.v0));
    let tn = tri_normals[h.prim];
    var ns = w0 * tn.n0 + h.u * tn.n1 + h.v * tn.n2;
    let len = length(ns);
    // Opposite vertex normals can cancel: fall back to the geometric normal.
    if (!(len > 1e-6)) {
        ns = ng;
    } else {
        ns = ns / len;
    }
    if (dot(ns, ng) < 0.0) {
        ns = -ns;
    }
    return Surface(p, ng, ns, tri.material, bitcast<f32>(tri.light_pdf));
}

// Wächter & Binder, "A Fast and Robust Method for Avoiding Self-Intersection" (Ray Tracing
// Gems, ch. 6): moves p off the surface along n by a few ulps of its coordinates, so the
// offset scales with the magnitude of p and no scene-size epsilon is needed.
fn offset_ray(p: vec3f, n: vec3f) -> vec3f {
    let of_i = vec3i(256.0 * n);
    let pi = bitcast<vec3f>(bitcast<vec3i>(p) + select(of_i, -of_i, p < vec3f(0.0)));
    let pf = p + (1.0 / 32.0 / 65536.0) * n;
    return select(pi, pf, abs(p) < vec3f(1.0 / 32.0));
}

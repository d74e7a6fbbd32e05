// Voxelization by rasterization (ARCHITECTURE.md § 3.1); the Rust side is
// crates/guide/src/voxelize.rs, the oracle `voxel::voxelize`.
//
// One draw of 6 vertices per triangle, pulled from `triangles` by vertex index
// (no vertex buffers). Each triangle is projected along its dominant axis d
// (largest |normal| component) onto the plane of the other two axes
// u = (d + 1) % 3, v = (d + 2) % 3, into a viewport of dims[u] x dims[v] voxels
// times `supersample` pixels per voxel. lavapipe has no conservative
// rasterization, so the vertex shader draws the triangle's 2D bounding box
// grown by QUAD_MARGIN pixels as a quad: every pixel whose footprint touches the
// triangle gets a fragment, however small or thin the triangle (points and
// segments included). The fragment shader then
//   1. drops fragments whose (slightly grown) footprint misses the triangle,
//   2. takes the depth range the triangle's plane covers over the footprint,
//      clamped to the triangle's own depth extent, plus a slack,
//   3. runs the triangle / box test (tri_box.wgsl) on each voxel of its column
//      in that range, with the voxel boxes built from the CPU grid's own
//      planes, and atomicOr's OCCUPIED (| EMITTER) into `tags`.
// Steps 1 and 2 only cull work and err on the side of keeping it; step 3
// decides, so the result is the oracle's up to f32 rounding in step 3.

#import tri_box

struct VoxelizeParams {
    grid_min: vec3f,
    // Pixels per voxel along each projected axis.
    supersample: u32,
    voxel_size: vec3f,
    triangle_count: u32,
    inv_voxel_size: vec3f,
    _pad0: u32,
    dims: vec3u,
    _pad1: u32,
    // Index in `planes` of plane 0 of each axis; plane i of axis k is
    // planes[plane_base[k] + i], i in 0..=dims[k].
    plane_base: vec3u,
    _pad2: u32,
    // Render target size in pixels (covers every axis's viewport).
    target_size: vec2f,
    _pad3: vec2u,
}

// One triangle; flags: VOX_TRI_EMISSIVE.
struct VoxTriangle {
    p0: vec3f,
    flags: u32,
    p1: vec3f,
    _pad0: u32,
    p2: vec3f,
    _pad1: u32,
}

const VOX_TRI_EMISSIVE: u32 = 1u;
// Tag bits (voxel::OCCUPIED, voxel::EMITTER).
const TAG_OCCUPIED: u32 = 1u;
const TAG_EMITTER: u32 = 2u;

// Quad margin around the triangle's bounding box, in pixels. A pixel whose
// footprint touches the box has its centre within half a pixel of it; the rest
// covers the rasterizer's snapping of vertices to its sub-pixel grid (at most
// 1/32 pixel: Vulkan guarantees >= 4 sub-pixel bits) and f32 error, so every
// such centre is strictly inside the quad, whatever the tie-breaking rule.
const QUAD_MARGIN: f32 = 0.625;
// Growth of a fragment's footprint, in pixels, for the culling of steps 1-2
// (covers the f32 mapping of world coordinates to pixels).
const FOOT_MARGIN: f32 = 0.25;
// Below this sine of the angle between two edges (|n| / (|e1| |e2|), dominant
// component) the plane is too ill-conditioned for steps 1-2: the fragment
// keeps its whole footprint and the triangle's whole depth extent.
const PLANE_KAPPA: f32 = 1e-2;
// Depth slack of step 2 in voxels, plus DEPTH_SLACK_REL x the longest edge.
const DEPTH_SLACK: f32 = 0.05;
const DEPTH_SLACK_REL: f32 = 2e-4;

@group(0) @binding(0) var<uniform> params: VoxelizeParams;
@group(0) @binding(1) var<storage, read> triangles: array<VoxTriangle>;
@group(0) @binding(2) var<storage, read> planes: array<f32>;
@group(0) @binding(3) var<storage, read_write> tags: array<atomic<u32>>;

struct VsOut {
    @builtin(position) position: vec4f,
    @location(0) @interpolate(flat) tri: u32,
    @location(1) @interpolate(flat) axis: u32,
}

fn vox_normal(t: VoxTriangle) -> vec3f {
    return cross(t.p1 - t.p0, t.p2 - t.p0);
}

// Largest |n| component; ties go to the lower axis, a zero normal to z.
fn vox_dominant_axis(n: vec3f) -> u32 {
    let a = abs(n);
    if (a.x > a.y && a.x > a.z) {
        return 0u;
    }
    if (a.y > a.z) {
        return 1u;
    }
    return 2u;
}

fn grid_lo(k: u32) -> f32 {
    return planes[params.plane_base[k]];
}

fn grid_hi(k: u32) -> f32 {
    return planes[params.plane_base[k] + params.dims[k]];
}

@vertex
fn vs_main(@builtin(vertex_index) vertex: u32) -> VsOut {
    let index = vertex / 6u;
    let corner = vertex % 6u;
    var out: VsOut;
    out.tri = index;
    out.axis = 2u;
    out.position = vec4f(0.0, 0.0, 0.5, 1.0);
    if (index >= params.triangle_count) {
        return out;
    }
    let t = triangles[index];
    let d = vox_dominant_axis(vox_normal(t));
    out.axis = d;
    let u = (d + 1u) % 3u;
    let v = (d + 2u) % 3u;
    let mn = min(min(t.p0, t.p1), t.p2);
    let mx = max(max(t.p0, t.p1), t.p2);
    // Entirely outside the grid (exact: the same planes as the oracle): no quad.
    for (var k = 0u; k < 3u; k++) {
        if (mx[k] < grid_lo(k) || mn[k] > grid_hi(k)) {
            return out;
        }
    }
    let s = f32(params.supersample);
    let lo = (mn - params.grid_min) * params.inv_voxel_size * s;
    let hi = (mx - params.grid_min) * params.inv_voxel_size * s;
    let size_u = f32(params.dims[u]) * s;
    let size_v = f32(params.dims[v]) * s;
    let x0 = clamp(lo[u] - QUAD_MARGIN, 0.0, size_u);
    let x1 = clamp(hi[u] + QUAD_MARGIN, 0.0, size_u);
    let y0 = clamp(lo[v] - QUAD_MARGIN, 0.0, size_v);
    let y1 = clamp(hi[v] + QUAD_MARGIN, 0.0, size_v);
    // Two triangles, corners (x0, y0) (x1, y0) (x0, y1) and (x0, y1) (x1, y0) (x1, y1).
    let px = select(x0, x1, corner == 1u || corner == 4u || corner == 5u);
    let py = select(y0, y1, corner == 2u || corner == 3u || corner == 5u);
    // Framebuffer coordinates (y down) = pixel coordinates.
    out.position = vec4f(
        2.0 * px / params.target_size.x - 1.0,
        1.0 - 2.0 * py / params.target_size.y,
        0.5,
        1.0,
    );
    return out;
}

// Largest value over the rectangle [u0, u1] x [v0, v1] of the 2D edge function
// s * cross(b - a, q - a) (components u, v of the 3D points).
fn vox_edge_max(a: vec2f, b: vec2f, s: f32, u0: f32, u1: f32, v0: f32, v1: f32) -> f32 {
    let e = (b - a) * s;
    // s * (e.x (q.y - a.y) - e.y (q.x - a.x)) is largest at q.y = v1 if e.x > 0 and
    // q.x = u0 if e.y > 0.
    let qv = select(v0, v1, e.x > 0.0);
    let qu = select(u1, u0, e.y > 0.0);
    return e.x * (qv - a.y) - e.y * (qu - a.x);
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4f {
    let none = vec4f(0.0);
    let s = params.supersample;
    let pix = vec2u(in.position.xy);
    let d = in.axis;
    let u = (d + 1u) % 3u;
    let v = (d + 2u) % 3u;
    let dims = params.dims;
    let cu = pix.x / s;
    let cv = pix.y / s;
    if (cu >= dims[u] || cv >= dims[v]) {
        return none;
    }
    let t = triangles[in.tri];
    let p0 = t.p0;
    let p1 = t.p1;
    let p2 = t.p2;

    // The fragment's footprint in world units, grown by FOOT_MARGIN pixels.
    let sf = f32(s);
    let gmin = params.grid_min;
    let vsize = params.voxel_size;
    let u0 = gmin[u] + (f32(pix.x) - FOOT_MARGIN) / sf * vsize[u];
    let u1 = gmin[u] + (f32(pix.x) + 1.0 + FOOT_MARGIN) / sf * vsize[u];
    let v0 = gmin[v] + (f32(pix.y) - FOOT_MARGIN) / sf * vsize[v];
    let v1 = gmin[v] + (f32(pix.y) + 1.0 + FOOT_MARGIN) / sf * vsize[v];

    let e1 = p1 - p0;
    let e2 = p2 - p0;
    let n = cross(e1, e2);
    let nd = n[d];
    let l1 = length(e1);
    let l2 = length(e2);
    let well = abs(nd) > PLANE_KAPPA * l1 * l2;

    // 1. Footprint against the triangle's edges (its 2D signed area is n[d]).
    if (well) {
        let sg = sign(nd);
        let a = vec2f(p0[u], p0[v]);
        let b = vec2f(p1[u], p1[v]);
        let c = vec2f(p2[u], p2[v]);
        if (vox_edge_max(a, b, sg, u0, u1, v0, v1) < 0.0
            || vox_edge_max(b, c, sg, u0, u1, v0, v1) < 0.0
            || vox_edge_max(c, a, sg, u0, u1, v0, v1) < 0.0) {
            return none;
        }
    }

    // 2. Depth range: the triangle's extent, narrowed to the plane over the footprint.
    var zlo = min(min(p0[d], p1[d]), p2[d]);
    var zhi = max(max(p0[d], p1[d]), p2[d]);
    if (well) {
        let gu = -n[u] / nd;
        let gv = -n[v] / nd;
        let a0 = gu * (u0 - p0[u]);
        let a1 = gu * (u1 - p0[u]);
        let b0 = gv * (v0 - p0[v]);
        let b1 = gv * (v1 - p0[v]);
        zlo = max(zlo, p0[d] + min(a0, a1) + min(b0, b1));
        zhi = min(zhi, p0[d] + max(a0, a1) + max(b0, b1));
    }
    let inv = params.inv_voxel_size[d];
    let longest = max(max(l1, l2), length(p2 - p1));
    let slack = DEPTH_SLACK + DEPTH_SLACK_REL * longest * inv;
    let tlo = (zlo - gmin[d]) * inv - slack;
    let thi = (zhi - gmin[d]) * inv + slack;
    if (thi < 0.0 || tlo >= f32(dims[d]) || tlo > thi) {
        return none;
    }
    let top = f32(dims[d] - 1u);
    let k0 = u32(clamp(tlo, 0.0, top));
    let k1 = u32(clamp(thi, 0.0, top));

    // 3. The exact-as-f32 test on each voxel in range.
    var flags = TAG_OCCUPIED;
    if ((t.flags & VOX_TRI_EMISSIVE) != 0u) {
        flags |= TAG_EMITTER;
    }
    let base = params.plane_base;
    var c: vec3u;
    c[u] = cu;
    c[v] = cv;
    for (var k = k0; k <= k1; k++) {
        c[d] = k;
        let i = c.x + dims.x * (c.y + dims.y * c.z);
        if ((atomicLoad(&tags[i]) & flags) == flags) {
            continue;
        }
        let lo = vec3f(planes[base.x + c.x], planes[base.y + c.y], planes[base.z + c.z]);
        let hi = vec3f(
            planes[base.x + c.x + 1u],
            planes[base.y + c.y + 1u],
            planes[base.z + c.z + 1u],
        );
        if (tri_box_overlap(p0, p1, p2, lo, hi)) {
            atomicOr(&tags[i], flags);
        }
    }
    return none;
}

// The radiance volume and its mip chain (ARCHITECTURE.md § 3.6-3.7). Rust side:
// crates/guide/src/volume.rs.
//
// A cell holds, per axis and side, the radiance leaving it towards that side and the opacity
// seen from that side (anisotropic voxels, as in Crassin et al. 2011):
//   lp.xyz: radiance leaving towards +x, +y, +z; ln.xyz: towards -x, -y, -z (premultiplied
//   by opacity); ap / an: opacity seen by a viewer on the +axis / -axis side.
// Level 0 (`volume_init`): radiance = directional flux / (pi x the voxel's face area across
// that axis) (the radiance of a Lambertian surface filling the voxel's cross-section that
// reflects the flux), opacity 1 for every voxel with geometry (any tag, or any flux), else 0.
// Level l + 1 (`mip_down`): for each axis and side, the two children along the axis are
// composited front to back as the viewer on that side sees them (near over far), and the four
// pairs are averaged. Children outside the level's dims are empty.

#import constants
#import volume_cell

struct VolumeParams {
    src_dims: vec3u,
    src_offset: u32,
    dst_dims: vec3u,
    dst_offset: u32,
    // Level 0: the voxel's face area across each axis (world units^2).
    face_area: vec3f,
    // Watts per fixed-point unit of the flux volume.
    inv_flux_scale: f32,
}

@group(0) @binding(0) var<uniform> vp: VolumeParams;
@group(0) @binding(1) var<storage, read> flux_in: array<u32>;
@group(0) @binding(2) var<storage, read> tags_in: array<u32>;
@group(0) @binding(3) var<storage, read_write> cells: array<Cell>;

fn cell_count(d: vec3u) -> u32 {
    return d.x * d.y * d.z;
}

@compute @workgroup_size(64)
fn volume_init(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) nwg: vec3u) {
    let v = gid.x + gid.y * nwg.x * 64u;
    if (v >= cell_count(vp.dst_dims)) {
        return;
    }
    var pos = vec3f(0.0);
    var neg = vec3f(0.0);
    var any_flux = false;
    for (var axis = 0u; axis < 3u; axis++) {
        let fp = flux_in[6u * v + 2u * axis];
        let fneg = flux_in[6u * v + 2u * axis + 1u];
        any_flux = any_flux || fp != 0u || fneg != 0u;
        let k = vp.inv_flux_scale * INV_PI / vp.face_area[axis];
        pos[axis] = f32(fp) * k;
        neg[axis] = f32(fneg) * k;
    }
    let occupied = tags_in[v] != 0u || any_flux;
    let a = select(0.0, 1.0, occupied);
    cells[vp.dst_offset + v] = Cell(vec4f(pos, 0.0), vec4f(neg, 0.0), vec4f(vec3f(a), 0.0), vec4f(vec3f(a), 0.0));
}

fn src_cell(c: vec3u) -> Cell {
    if (any(c >= vp.src_dims)) {
        return Cell(vec4f(0.0), vec4f(0.0), vec4f(0.0), vec4f(0.0));
    }
    return cells[vp.src_offset + c.x + vp.src_dims.x * (c.y + vp.src_dims.y * c.z)];
}

@compute @workgroup_size(64)
fn mip_down(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) nwg: vec3u) {
    let v = gid.x + gid.y * nwg.x * 64u;
    if (v >= cell_count(vp.dst_dims)) {
        return;
    }
    let d = vp.dst_dims;
    let c = vec3u(v % d.x, (v / d.x) % d.y, v / (d.x * d.y));
    // Child k (bits x, y, z) is at 2c + (k & 1, (k >> 1) & 1, (k >> 2) & 1).
    var ch: array<Cell, 8>;
    for (var k = 0u; k < 8u; k++) {
        ch[k] = src_cell(2u * c + vec3u(k & 1u, (k >> 1u) & 1u, (k >> 2u) & 1u));
    }
    var out = Cell(vec4f(0.0), vec4f(0.0), vec4f(0.0), vec4f(0.0));
    for (var axis = 0u; axis < 3u; axis++) {
        let bit = 1u << axis;
        var lp = 0.0;
        var ln = 0.0;
        var ap = 0.0;
        var an = 0.0;
        for (var k = 0u; k < 8u; k++) {
            if ((k & bit) != 0u) {
                continue;
            }
            let lo = ch[k];
            let hi = ch[k | bit];
            // Seen from the +axis side the high child is in front.
            lp += hi.lp[axis] + (1.0 - hi.ap[axis]) * lo.lp[axis];
            ap += hi.ap[axis] + (1.0 - hi.ap[axis]) * lo.ap[axis];
            // Seen from the -axis side the low child is in front.
            ln += lo.ln[axis] + (1.0 - lo.an[axis]) * hi.ln[axis];
            an += lo.an[axis] + (1.0 - lo.an[axis]) * hi.an[axis];
        }
        out.lp[axis] = 0.25 * lp;
        out.ln[axis] = 0.25 * ln;
        out.ap[axis] = 0.25 * ap;
        out.an[axis] = 0.25 * an;
    }
    cells[vp.dst_offset + v] = out;
}

// Test kernel for tri_box.wgsl: one triangle / box pair per invocation, the
// verdict compared with `voxel::triangle_box_overlap` in
// crates/guide/tests/tri_box.rs.

#import tri_box

struct TriBoxCase {
    p0: vec4f,
    p1: vec4f,
    p2: vec4f,
    lo: vec4f,
    hi: vec4f,
}

@group(0) @binding(0) var<storage, read> cases: array<TriBoxCase>;
@group(0) @binding(1) var<storage, read_write> verdicts: array<u32>;

@compute @workgroup_size(64)
fn tri_box_cases(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x;
    if (i >= arrayLength(&verdicts)) {
        return;
    }
    let c = cases[i];
    verdicts[i] = select(0u, 1u, tri_box_overlap(c.p0.xyz, c.p1.xyz, c.p2.xyz, c.lo.xyz, c.hi.xyz));
}

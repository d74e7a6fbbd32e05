// Test kernel for rsm_common.wgsl: rsm_pack_normal and rsm_unpack_normal against their Rust
// twins guide::rsm::{pack_normal, unpack_normal} (crates/guide/tests/guide.rs).

#import rsm_common

// xyz: a normal to pack (any length).
@group(0) @binding(0) var<storage, read> normals_in: array<vec4f>;
@group(0) @binding(1) var<storage, read> bits_in: array<u32>;
// rsm_pack_normal(normals_in[i].xyz).
@group(0) @binding(2) var<storage, read_write> packed_out: array<u32>;
// xyz: rsm_unpack_normal(bits_in[i]).
@group(0) @binding(3) var<storage, read_write> unpacked_out: array<vec4f>;

@compute @workgroup_size(64)
fn rsm_normals(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x;
    if (i >= arrayLength(&packed_out)) {
        return;
    }
    packed_out[i] = rsm_pack_normal(normals_in[i].xyz);
    unpacked_out[i] = vec4f(rsm_unpack_normal(bits_in[i]), 0.0);
}

// Test kernel for the path tracer's two-level bin pick as the kernel runs it: `pick_guided_bin`
// of pathtrace.wgsl itself (imported whole; its `main` is not used here), reading a record
// and the group sums stored beside it in the record totals. One (voxel, axis, u) query per
// invocation, the bin and its density (vertex_bin_pdf) compared with `record::pick_two_level`
// and the twin's density in crates/tracer/tests/guided_pick.rs; `cosine` picks as the
// learning guide's cosine product does (the bound totals must be of its weights).
//
// Bindings: pathtrace.wgsl's params (group 1), records and record_totals (group 2); the
// queries and the picked bins in group 3. Group 0 (the scene) is empty.

#import pathtrace

struct PickQuery {
    voxel: u32,
    axis: u32,
    u: f32,
    cosine: u32,
}

@group(3) @binding(0) var<storage, read> pick_queries: array<PickQuery>;
@group(3) @binding(1) var<storage, read_write> picked: array<u32>;
@group(3) @binding(2) var<storage, read_write> picked_pdf: array<f32>;

// The VertexGuide guide_at builds for a vertex in `voxel` whose normal has dominant axis
// `axis`, then the pick sample_diffuse makes with its target u * total.
@compute @workgroup_size(64)
fn pick(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x;
    if (i >= arrayLength(&pick_queries)) {
        return;
    }
    let q = pick_queries[i];
    var vg: VertexGuide;
    vg.voxel = i32(q.voxel);
    vg.axis = q.axis;
    vg.g = RecordGuide(record_axis_mask(q.axis), record_totals[TOTALS_PER_VOXEL * q.voxel + q.axis], params.curve);
    vg.a = 1.0;
    vg.cosine = q.cosine != 0u;
    let bin = pick_guided_bin(vg, q.u * vg.g.total);
    picked[i] = bin;
    picked_pdf[i] = vertex_bin_pdf(vg, bin);
}

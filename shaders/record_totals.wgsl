// Per voxel, the record's total masked weight for each of the six axis masks
// (record_axis_mask), so the path tracer's per-vertex guide set-up is one load instead of a
// pass over 128 bins. Rust side: crates/guide/src/record_totals.rs; the
// tracer binds the result (tracer::Guiding::totals); CPU twin tracer::record_totals_cpu.

#import record

struct TotalsParams {
    voxel_count: u32,
    curve: u32,
    pad0: u32,
    pad1: u32,
}

@group(0) @binding(0) var<uniform> tp: TotalsParams;
@group(0) @binding(1) var<storage, read> records: array<IrradianceRecord>;
// 8 per voxel: the six axis totals, then the learning guide's alpha (learn.wgsl) and one
// unused; this pass leaves the last two as they are.
@group(0) @binding(2) var<storage, read_write> totals: array<f32>;

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    let v = gid.x + 65535u * 64u * gid.y;
    if (v >= tp.voxel_count) {
        return;
    }
    let rec = records[v];
    for (var a = 0u; a < 6u; a++) {
        totals[8u * v + a] = record_masked_total(rec, record_axis_mask(a), tp.curve);
    }
}

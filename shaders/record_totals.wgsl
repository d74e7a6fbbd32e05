// Per voxel, the record's total masked weight for each of the six axis masks
// (record_axis_mask), so the path tracer's per-vertex guide set-up is one load instead of a
// pass over 128 bins, and each mask's 16 group sums, so that its bin pick reads 16 sums and
// one group's 8 bins instead of scanning up to 128 (pathtrace.wgsl: pick_guided_bin). Rust
// side: crates/guide/src/record_totals.rs; the tracer binds the result
// (tracer::Guiding::totals); CPU twins tracer::record_totals_cpu, record_group_sums_cpu.

#import record
#import totals

struct TotalsParams {
    voxel_count: u32,
    curve: u32,
    // Non-zero: each bin's weight times record_axis_cos of the mask's axis (the learning
    // guide's cosine product; pathtrace.wgsl's FLAG_COSINE_PRODUCT reads these sums).
    cosine: u32,
    pad1: u32,
}

@group(0) @binding(0) var<uniform> tp: TotalsParams;
@group(0) @binding(1) var<storage, read> records: array<IrradianceRecord>;
// totals.wgsl's layout: this pass writes each voxel's six axis totals and its group sums, and
// leaves the learning guide's alpha and the unused slot as they are.
@group(0) @binding(2) var<storage, read_write> totals: array<f32>;

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    let v = gid.x + 65535u * 64u * gid.y;
    if (v >= tp.voxel_count) {
        return;
    }
    let rec = records[v];
    let groups = TOTALS_PER_VOXEL * tp.voxel_count + TOTALS_GROUP_SUMS * v;
    for (var a = 0u; a < 6u; a++) {
        let mask = record_axis_mask(a);
        // record_masked_total's sum, in its order, keeping the terms.
        var total = 0.0;
        for (var w = 0u; w < RECORD_GROUPS; w++) {
            let s = axis_group_sum(rec, a, mask, w);
            totals[groups + RECORD_GROUPS * a + w] = s;
            total += s;
        }
        totals[TOTALS_PER_VOXEL * v + a] = total;
    }
}

// Group w's masked sum under axis a's mask, bins in ascending order (record_group_sum's
// adds), of the cosine product's weights where tp.cosine is set.
fn axis_group_sum(rec: IrradianceRecord, a: u32, mask: vec4u, w: u32) -> f32 {
    let g = RecordGuide(mask, 0.0, tp.curve);
    let word = record_word(rec, w);
    var s = 0.0;
    for (var j = 0u; j < RECORD_GROUP_BINS; j++) {
        s += record_product_weight_in_word(word, g, w * RECORD_GROUP_BINS + j, tp.cosine != 0u, a);
    }
    return s;
}

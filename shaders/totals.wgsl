// The record-totals buffer's layout (ARCHITECTURE.md § 3.9; Rust side: tracer::render's
// TOTALS_* constants, checked through naga). Per voxel TOTALS_PER_VOXEL f32: the record's
// masked weight total of each of the six axis masks (record_totals.wgsl), then at TOTALS_ALPHA
// the learning guide's alpha of the voxel (learn.wgsl), then one unused. From element
// TOTALS_PER_VOXEL * voxels, TOTALS_GROUP_SUMS per voxel: the group sums of axis a at
// RECORD_GROUPS * a.

const TOTALS_PER_VOXEL: u32 = 8u;
const TOTALS_ALPHA: u32 = 6u;
const TOTALS_GROUP_SUMS: u32 = 96u;

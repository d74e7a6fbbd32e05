// The record-totals buffer's layout (ARCHITECTURE.md § 3.9; Rust side: tracer::render's
// TOTALS_* constants, checked through naga). Per voxel TOTALS_PER_VOXEL f32:
//   [0, 6)                 the record's masked weight total of each of the six axis masks
//                          (record_totals.wgsl)
//   [TOTALS_ALPHA]         the learning guide's alpha of the voxel (learn.wgsl)
//   [TOTALS_IRRADIANCE + a] the learning guide's irradiance of axis a's hemisphere,
//                          sum_b r_b omega_b cos_b over its learned mean radiances r_b, or
//                          TOTALS_NO_IRRADIANCE before the voxel has bootstrap_min_samples
//                          (learn.wgsl; the tracer's bootstrapped training target reads it)
//   the rest unused. From element TOTALS_PER_VOXEL * voxels, TOTALS_GROUP_SUMS per voxel: the
// group sums of axis a at RECORD_GROUPS * a.

const TOTALS_PER_VOXEL: u32 = 16u;
const TOTALS_ALPHA: u32 = 6u;
const TOTALS_IRRADIANCE: u32 = 8u;
const TOTALS_NO_IRRADIANCE: f32 = -1.0;
const TOTALS_GROUP_SUMS: u32 = 96u;

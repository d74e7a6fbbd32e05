//! The record-totals pass (`guide::record_totals`, `shaders/record_totals.wgsl`): its
//! parameters' layout (moved here from the tracer's layout tests with the pass) and its totals
//! against the CPU twin `tracer::record_totals_cpu`, which the tracer's tests upload beside
//! CPU records, bit for bit, plain and with the learning guide's cosine product.

use gpu::layout::shader_struct_layout;
use gpu::sampling::Rng;
use gpu::testing::ctx;
use guide::record_totals::{TotalsParams, record_totals};
use record::{Curve, IrradianceRecord};
use voxel::VoxelGrid;

#[test]
fn totals_params() {
    gpu::assert_wgsl_layout!(
        shader_struct_layout("record_totals", "TotalsParams"),
        TotalsParams { voxel_count, curve, cosine, pad1 }
    );
}

#[test]
fn gpu_totals_are_the_cpu_twin_bit_for_bit() {
    let c = ctx();
    let grid = VoxelGrid::padded(scene::Aabb::new(glam::Vec3::ZERO, glam::Vec3::ONE), [5, 4, 3]).unwrap();
    let mut rng = Rng::new(1, 2, 3);
    let records: Vec<IrradianceRecord> = (0..grid.count())
        .map(|i| match i {
            0 => IrradianceRecord::default(),
            1 => IrradianceRecord::filled(15),
            _ => {
                let mut levels = [0u8; 128];
                for l in &mut levels {
                    *l = (rng.next_u32() % 16) as u8;
                }
                IrradianceRecord::from_levels(&levels)
            }
        })
        .collect();
    let buf = gpu::storage_buffer(c, "records", &records).unwrap();
    for (curve, cosine) in Curve::ALL.into_iter().flat_map(|c| [(c, false), (c, true)]) {
        let (totals, time) = record_totals(c, &buf, &grid, curve, cosine).unwrap();
        assert_eq!(time.name, "totals");
        let n = records.len();
        const PER: usize = tracer::render::TOTALS_PER_VOXEL;
        let split = (n * PER * 4) as u64;
        let got: Vec<[f32; PER]> = gpu::read_buffer(c, &totals, ..split).unwrap();
        let groups: Vec<f32> = gpu::read_buffer(c, &totals, split..).unwrap();
        assert_eq!(groups.len(), n * tracer::render::GROUP_SUMS_PER_VOXEL);
        for (i, (g, r)) in got.iter().zip(&records).enumerate() {
            let want = tracer::record_totals_cpu(r, curve, cosine);
            assert_eq!(
                g.map(f32::to_bits),
                want.map(f32::to_bits),
                "voxel {i}, {curve:?}, cosine {cosine}: {g:?} vs {want:?}"
            );
            let want = tracer::render::record_group_sums_cpu(r, curve, cosine);
            let got = &groups[i * want.len()..][..want.len()];
            assert!(
                got.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits()),
                "voxel {i}, {curve:?}, cosine {cosine}: group sums"
            );
        }
    }
}

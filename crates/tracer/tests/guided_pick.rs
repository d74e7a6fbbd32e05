//! The path tracer's two-level bin pick as the kernel runs it: `pick_guided_bin` of
//! pathtrace.wgsl (through `shaders/tests/test_pick.wgsl`), which reads a record's group sums
//! from the record totals instead of computing them, picks the bin its Rust twin
//! (`record::pick_two_level` over `tracer::render::record_group_sums_cpu`) picks, bit for bit:
//! every axis mask of random records (sparse, dense, one lit bin), every quantisation curve,
//! targets drawn at random, at 0, at the group and bin edges and past the end. The guided ==
//! unguided tests catch a wrong pick only through its bias; this test names the query that
//! differs.

mod common;

use bytemuck::{Pod, Zeroable};
use gpu::testing::{ctx, lock};
use gpu::wgpu;
use rand::{Rng as _, SeedableRng};
use rand_pcg::Pcg64;
use record::{BIN_COUNT, Curve, GROUP_BINS, GROUPS, IrradianceRecord, axis_mask};
use tracer::render::{FrameParams, record_group_sums_cpu, record_totals_cpu};

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
struct PickQuery {
    voxel: u32,
    axis: u32,
    u: f32,
    pad: u32,
}

/// Records with levels 0..=15: dense, sparse (most bins 0) and a single lit bin.
fn records(rng: &mut Pcg64, n: usize) -> Vec<IrradianceRecord> {
    (0..n)
        .map(|i| {
            let mut levels = [0u8; BIN_COUNT as usize];
            match i % 3 {
                0 => levels.iter_mut().for_each(|l| *l = rng.random_range(0..=15)),
                1 => levels
                    .iter_mut()
                    .for_each(|l| *l = if rng.random_bool(0.1) { rng.random_range(1..=15) } else { 0 }),
                _ => levels[rng.random_range(0..BIN_COUNT as usize)] = rng.random_range(1..=15),
            }
            IrradianceRecord::from_levels(&levels)
        })
        .collect()
}

/// The twin's pick for `u` of `record` under axis mask `axis`, with the target the kernel
/// forms (u times the stored total, one f32 product).
fn twin_pick(record: &IrradianceRecord, axis: u32, u: f32, curve: Curve) -> u32 {
    let w = record::quantize::weights(record, curve);
    let mask = axis_mask(axis);
    let sums = record_group_sums_cpu(record, curve);
    let groups: [f32; GROUPS] = sums[axis as usize * GROUPS..][..GROUPS].try_into().unwrap();
    let total = record_totals_cpu(record, curve)[axis as usize];
    record::pick_two_level(&groups, |b| if mask.contains(b as u32) { w[b] } else { 0.0 }, u * total)
}

/// Targets for one (record, axis): random, 0, just below 1, past the end (1), and every
/// running sum of groups and of the bins of the first non-empty group, as u, and one ulp on
/// either side of it.
fn targets(record: &IrradianceRecord, axis: u32, curve: Curve, rng: &mut Pcg64) -> Vec<f32> {
    let total = record_totals_cpu(record, curve)[axis as usize];
    let mut us: Vec<f32> = (0..8).map(|_| rng.random::<f32>()).collect();
    us.extend([0.0, 1.0 - f32::EPSILON / 2.0, 1.0]);
    let w = record::quantize::weights(record, curve);
    let mask = axis_mask(axis);
    let mut running = 0.0f32;
    let mut edges = Vec::new();
    for (b, &wb) in w.iter().enumerate() {
        if mask.contains(b as u32) {
            running += wb;
        }
        if (b + 1) % GROUP_BINS == 0 || b < 2 * GROUP_BINS {
            edges.push(running / total);
        }
    }
    for e in edges {
        us.extend([e, f32::from_bits(e.to_bits().saturating_sub(1)), f32::from_bits(e.to_bits() + 1)]);
    }
    us.into_iter().filter(|u| u.is_finite() && (0.0..=1.0).contains(u)).collect()
}

#[test]
fn the_kernels_pick_from_stored_group_sums_is_the_twins() {
    for curve in Curve::ALL {
        kernel_pick_is_the_twins(curve);
    }
}

fn kernel_pick_is_the_twins(curve: Curve) {
    let _g = lock();
    let c = ctx();
    let mut rng = Pcg64::seed_from_u64(0x91c4);
    let dims = [3u32, 4, 5];
    let recs = records(&mut rng, (dims[0] * dims[1] * dims[2]) as usize);
    let bounds = scene::Aabb { min: glam::Vec3::ZERO, max: glam::Vec3::ONE };
    let grid = voxel::VoxelGrid::new(bounds, dims).unwrap();
    let uploaded = tracer::Guiding::upload(c, &grid, &recs, curve).unwrap();

    let mut queries = Vec::new();
    for (v, rec) in recs.iter().enumerate() {
        for axis in 0..6u32 {
            // The tracer picks only from a record with weight under the mask (alpha 0 else).
            if record_totals_cpu(rec, curve)[axis as usize] > 0.0 {
                for u in targets(rec, axis, curve, &mut rng) {
                    queries.push(PickQuery { voxel: v as u32, axis, u, pad: 0 });
                }
            }
        }
    }
    assert!(queries.len() > 2000, "{} queries", queries.len());

    let params = FrameParams { grid_dims: dims, curve: curve.id(), ..Default::default() };
    let params_buf = gpu::uniform_buffer(c, "frame params", &params);
    let query_buf = gpu::storage_buffer(c, "pick queries", &queries).unwrap();
    let out_buf = gpu::storage_buffer(c, "picked", &vec![u32::MAX; queries.len()]).unwrap();
    let pipeline = gpu::shader::compute_pipeline(c, "test_pick", "pick").unwrap();
    let empty = c.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("empty scene group"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[],
    });
    let g1 = gpu::testing::bind_buffers(c, &pipeline, 1, "pick params", &[(0, &params_buf)]);
    let g2 = gpu::testing::bind_buffers(
        c,
        &pipeline,
        2,
        "pick guide",
        &[(0, &uploaded.records), (1, &uploaded.totals)],
    );
    let g3 = gpu::testing::bind_buffers(c, &pipeline, 3, "pick io", &[(0, &query_buf), (1, &out_buf)]);
    let groups = (queries.len() as u32).div_ceil(64);
    gpu::testing::run_kernel(c, &pipeline, "pick", &[&empty, &g1, &g2, &g3], [groups, 1, 1]);
    let got: Vec<u32> = gpu::read_buffer(c, &out_buf, ..).unwrap();

    let mut differ = Vec::new();
    for (q, &bin) in queries.iter().zip(&got) {
        let want = twin_pick(&recs[q.voxel as usize], q.axis, q.u, curve);
        if bin != want {
            differ.push(format!(
                "{curve:?}: voxel {} axis {} u {:e}: kernel {bin}, twin {want}",
                q.voxel, q.axis, q.u
            ));
        }
    }
    common::assert_no_failures(&differ, queries.len(), "picks differ");
}

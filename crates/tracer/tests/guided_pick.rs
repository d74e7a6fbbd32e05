//! The path tracer's two-level bin pick as the kernel runs it: `pick_guided_bin` of
//! pathtrace.wgsl (through `shaders/tests/test_pick.wgsl`), which reads a record's group sums
//! from the record totals instead of computing them, picks the bin its Rust twin
//! (`record::pick_two_level` over `tracer::render::record_group_sums_cpu`) picks, bit for bit:
//! every axis mask of random records (sparse, dense, one lit bin), every quantisation curve,
//! targets drawn at random, at 0, at the group and bin edges and past the end. The guided ==
//! unguided tests catch a wrong pick only through its bias; this test names the query that
//! differs. The same for the learning guide's cosine product (each bin's weight times its
//! axis cosine, `tracer::render::axis_weights`), whose picks are also counted against their
//! probabilities (chi-square) and whose density is checked to integrate to 1.

mod common;

use bytemuck::{Pod, Zeroable};
use gpu::stats::{chi_square, sidak};
use gpu::testing::{ctx, lock};
use gpu::wgpu;
use rand::{Rng as _, SeedableRng};
use rand_pcg::Pcg64;
use record::{BIN_COUNT, BIN_SOLID_ANGLE, Curve, GROUP_BINS, GROUPS, IrradianceRecord};
use tracer::render::{FrameParams, axis_weights, record_group_sums_cpu, record_totals_cpu};

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
struct PickQuery {
    voxel: u32,
    axis: u32,
    u: f32,
    cosine: u32,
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
/// forms (u times the stored total, one f32 product), and the density of the bin picked.
fn twin_pick(record: &IrradianceRecord, axis: u32, u: f32, curve: Curve, cosine: bool) -> (u32, f32) {
    let w = axis_weights(record, curve, axis, cosine);
    let sums = record_group_sums_cpu(record, curve, cosine);
    let groups: [f32; GROUPS] = sums[axis as usize * GROUPS..][..GROUPS].try_into().unwrap();
    let total = record_totals_cpu(record, curve, cosine)[axis as usize];
    let bin = record::pick_two_level(&groups, |b| w[b], u * total);
    (bin, w[bin as usize] / total * record::bins::INV_BIN_SOLID_ANGLE)
}

/// Targets for one (record, axis): random, 0, just below 1, past the end (1), and every
/// running sum of groups and of the bins of the first non-empty group, as u, and one ulp on
/// either side of it.
fn targets(record: &IrradianceRecord, axis: u32, curve: Curve, cosine: bool, rng: &mut Pcg64) -> Vec<f32> {
    let total = record_totals_cpu(record, curve, cosine)[axis as usize];
    let mut us: Vec<f32> = (0..8).map(|_| rng.random::<f32>()).collect();
    us.extend([0.0, 1.0 - f32::EPSILON / 2.0, 1.0]);
    let w = axis_weights(record, curve, axis, cosine);
    let mut running = 0.0f32;
    let mut edges = Vec::new();
    for (b, &wb) in w.iter().enumerate() {
        running += wb;
        if (b + 1) % GROUP_BINS == 0 || b < 2 * GROUP_BINS {
            edges.push(running / total);
        }
    }
    for e in edges {
        us.extend([e, f32::from_bits(e.to_bits().saturating_sub(1)), f32::from_bits(e.to_bits() + 1)]);
    }
    us.into_iter().filter(|u| u.is_finite() && (0.0..=1.0).contains(u)).collect()
}

/// Runs `test_pick.wgsl` over `queries` against `recs` (a grid of `dims`) uploaded with the
/// totals of `cosine`'s weights: the bins picked and their densities.
fn kernel_picks(
    dims: [u32; 3],
    recs: &[IrradianceRecord],
    curve: Curve,
    cosine: bool,
    queries: &[PickQuery],
) -> (Vec<u32>, Vec<f32>) {
    let c = ctx();
    let bounds = scene::Aabb { min: glam::Vec3::ZERO, max: glam::Vec3::ONE };
    let grid = voxel::VoxelGrid::new(bounds, dims).unwrap();
    let uploaded = tracer::Guiding::upload_totals_of(c, &grid, recs, curve, cosine).unwrap();
    let params = FrameParams { grid_dims: dims, curve: curve.id(), ..Default::default() };
    let params_buf = gpu::uniform_buffer(c, "frame params", &params);
    let query_buf = gpu::storage_buffer(c, "pick queries", queries).unwrap();
    let out_buf = gpu::storage_buffer(c, "picked", &vec![u32::MAX; queries.len()]).unwrap();
    let pdf_buf = gpu::storage_buffer(c, "picked pdf", &vec![f32::NAN; queries.len()]).unwrap();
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
    let g3 = gpu::testing::bind_buffers(
        c,
        &pipeline,
        3,
        "pick io",
        &[(0, &query_buf), (1, &out_buf), (2, &pdf_buf)],
    );
    let groups = (queries.len() as u32).div_ceil(64);
    gpu::testing::run_kernel(c, &pipeline, "pick", &[&empty, &g1, &g2, &g3], [groups, 1, 1]);
    (gpu::read_buffer(c, &out_buf, ..).unwrap(), gpu::read_buffer(c, &pdf_buf, ..).unwrap())
}

#[test]
fn the_kernels_pick_from_stored_group_sums_is_the_twins() {
    for curve in Curve::ALL {
        for cosine in [false, true] {
            kernel_pick_is_the_twins(curve, cosine);
        }
    }
}

fn kernel_pick_is_the_twins(curve: Curve, cosine: bool) {
    let _g = lock();
    let mut rng = Pcg64::seed_from_u64(0x91c4);
    let dims = [3u32, 4, 5];
    let recs = records(&mut rng, (dims[0] * dims[1] * dims[2]) as usize);
    let mut queries = Vec::new();
    for (v, rec) in recs.iter().enumerate() {
        for axis in 0..6u32 {
            // The tracer picks only from a record with weight under the mask (alpha 0 else).
            if record_totals_cpu(rec, curve, cosine)[axis as usize] > 0.0 {
                for u in targets(rec, axis, curve, cosine, &mut rng) {
                    queries.push(PickQuery { voxel: v as u32, axis, u, cosine: cosine.into() });
                }
            }
        }
    }
    assert!(queries.len() > 2000, "{} queries", queries.len());
    let (got, pdfs) = kernel_picks(dims, &recs, curve, cosine, &queries);
    let mut differ = Vec::new();
    for ((q, &bin), &pdf) in queries.iter().zip(&got).zip(&pdfs) {
        let (want, want_pdf) = twin_pick(&recs[q.voxel as usize], q.axis, q.u, curve, cosine);
        if bin != want || (pdf - want_pdf).abs() > 1e-6 * want_pdf {
            differ.push(format!(
                "{curve:?} cosine {cosine}: voxel {} axis {} u {:e}: kernel {bin} (pdf {pdf}), twin {want} (pdf {want_pdf})",
                q.voxel, q.axis, q.u
            ));
        }
    }
    common::assert_no_failures(&differ, queries.len(), "picks differ");
}

/// The cosine product's sampler, as the kernel runs it: for each axis of a dense and a sparse
/// record, 2^16 uniform targets pick bins with the probabilities `weight x axis cosine /
/// total` (chi-square, Šidák-corrected over the 12 tests at 1e-3), and the densities the
/// kernel reports for every bin of positive weight (picked by the target in its middle),
/// times the bin's solid angle, sum to 1. A pick that used the plain weights with the
/// product's sums (or the reverse) would put the sparse record's mass in the wrong bins.
#[test]
fn the_cosine_products_picks_follow_its_density() {
    let _g = lock();
    let curve = Curve::DEFAULT;
    let mut rng = Pcg64::seed_from_u64(0x0c05);
    let dims = [2u32, 1, 1];
    let recs = records(&mut rng, 2);
    let n = 1usize << 16;
    let level = sidak(1e-3, 12);
    for axis in 0..6u32 {
        let mut queries: Vec<PickQuery> = (0..2 * n)
            .map(|i| PickQuery { voxel: (i / n) as u32, axis, u: rng.random::<f32>(), cosine: 1 })
            .collect();
        let mut middles = Vec::new();
        for (v, rec) in recs.iter().enumerate() {
            let w = axis_weights(rec, curve, axis, true);
            let total = record_totals_cpu(rec, curve, true)[axis as usize];
            let mut before = 0.0f32;
            for (b, &wb) in w.iter().enumerate() {
                if wb > 0.0 {
                    middles.push((v, b as u32));
                    queries.push(PickQuery {
                        voxel: v as u32,
                        axis,
                        u: (before + 0.5 * wb) / total,
                        cosine: 1,
                    });
                }
                before += wb;
            }
        }
        let (got, pdfs) = kernel_picks(dims, &recs, curve, true, &queries);
        let mut mass = [0.0f64; 2];
        for ((&(v, b), &bin), &pdf) in middles.iter().zip(&got[2 * n..]).zip(&pdfs[2 * n..]) {
            assert_eq!(bin, b, "axis {axis} record {v}: the middle of bin {b} picked {bin}");
            mass[v] += pdf as f64 * BIN_SOLID_ANGLE as f64;
        }
        for (v, rec) in recs.iter().enumerate() {
            let w = axis_weights(rec, curve, axis, true);
            let total: f64 = w.iter().map(|&x| x as f64).sum();
            let mut counts = vec![0u64; BIN_COUNT as usize];
            for &b in &got[v * n..(v + 1) * n] {
                counts[b as usize] += 1;
            }
            let expected: Vec<f64> = w.iter().map(|&x| n as f64 * x as f64 / total).collect();
            let chi = chi_square(&counts, &expected);
            assert!(chi.p_value > level, "axis {axis} record {v}: {chi:?}");
            assert!(
                (mass[v] - 1.0).abs() < 1e-5,
                "axis {axis} record {v}: the density integrates to {}",
                mass[v]
            );
        }
    }
}

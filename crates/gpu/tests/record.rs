//! shaders/record.wgsl on the GPU (through shaders/tests/test_record.wgsl) against
//! the Rust twins: struct layouts, packing bit for bit, bins bit for bit,
//! floats to 1e-6, the mask, quantisation, pdf and sampler, and chi-square
//! of GPU-drawn guided samples against the pdf.

mod record_common;
use record_common as common;

use bytemuck::{Pod, Zeroable};
use common::{count_cells, edge_distance, expected_cells, test_normals, test_records, uniform_dir};
use glam::{Vec2, Vec3};
use gpu::sampling::{INV_2_POW_24, Rng};
use gpu::testing::{chi_square, ctx, sidak};
use gpu::wgpu;
use record::bins::{BIN_COUNT, bin_bounds, bin_center, dir_to_bin, sample_in_bin};
use record::mask::{axis_mask, axis_normal, axis_of, hemisphere_mask};
use record::quantize::{dequantize, quantize};
use record::{Curve, Guide, IrradianceRecord, effective_alpha, mixture_pdf};

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct TestParams {
    count: u32,
    curve: u32,
    seed: u32,
    record_index: u32,
    normal: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct TwinIn {
    dir: [f32; 4],
    normal: [f32; 4],
    u: [f32; 4],
    quant: [f32; 4],
    record: u32,
    bin: u32,
    level: u32,
    _pad: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct TwinOut {
    center: [f32; 4],
    in_bin: [f32; 4],
    sample: [f32; 4],
    bounds: [f32; 4],
    mask: [u32; 4],
    dir_bin: u32,
    in_bin_bin: u32,
    sample_bin: u32,
    sample_dir_bin: u32,
    level: u32,
    quantized: u32,
    weight: f32,
    pdf: f32,
    total: f32,
    sample_pdf_again: f32,
    alpha: f32,
    mixture: f32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct AxisIn {
    normal: [f32; 4],
    axis: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct AxisOut {
    mask_of_normal: [u32; 4],
    mask_of_axis: [u32; 4],
    axis_normal: [f32; 4],
    axis_of: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

#[test]
fn record_struct_matches_wgsl() {
    gpu::assert_wgsl_layout!(
        gpu::layout::shader_struct_layout("record", "IrradianceRecord"),
        IrradianceRecord { words }
    );
    let l = gpu::layout::shader_struct_layout("record", "IrradianceRecord").unwrap();
    assert_eq!((l.size, l.align), (64, 16), "array<IrradianceRecord> stride 64");
}

#[test]
fn test_structs_match_wgsl() {
    gpu::assert_wgsl_layout!(
        gpu::layout::shader_struct_layout("test_record", "TestParams"),
        TestParams { count, curve, seed, record_index, normal }
    );
    gpu::assert_wgsl_layout!(
        gpu::layout::shader_struct_layout("test_record", "TwinIn"),
        TwinIn { dir, normal, u, quant, record, bin, level, _pad }
    );
    gpu::assert_wgsl_layout!(
        gpu::layout::shader_struct_layout("test_record", "TwinOut"),
        TwinOut {
            center,
            in_bin,
            sample,
            bounds,
            mask,
            dir_bin,
            in_bin_bin,
            sample_bin,
            sample_dir_bin,
            level,
            quantized,
            weight,
            pdf,
            total,
            sample_pdf_again,
            alpha,
            mixture
        }
    );
    gpu::assert_wgsl_layout!(
        gpu::layout::shader_struct_layout("test_record", "AxisIn"),
        AxisIn { normal, axis, _pad0, _pad1, _pad2 }
    );
    gpu::assert_wgsl_layout!(
        gpu::layout::shader_struct_layout("test_record", "AxisOut"),
        AxisOut { mask_of_normal, mask_of_axis, axis_normal, axis_of, _pad0, _pad1, _pad2 }
    );
}

/// Runs `entry` of test_record.wgsl over `count` invocations with the given
/// (binding, buffer) entries; returns the contents of `out`.
fn dispatch<T: Pod>(
    entry: &str,
    count: u32,
    bindings: &[(u32, &wgpu::Buffer)],
    out: &wgpu::Buffer,
) -> Vec<T> {
    let c = ctx();
    let pipeline = gpu::shader::compute_pipeline(c, "test_record", entry).unwrap();
    let bind_group = gpu::testing::bind_buffers(c, &pipeline, 0, entry, bindings);
    let groups = count.div_ceil(64);
    // Stay under the per-dimension dispatch limit.
    gpu::testing::run_kernel(
        c,
        &pipeline,
        entry,
        &[&bind_group],
        [groups.min(65535), groups.div_ceil(65535), 1],
    );
    gpu::read_buffer(c, out, ..).unwrap()
}

fn params(count: u32, curve: Curve, seed: u32, record_index: u32, normal: Vec3) -> TestParams {
    TestParams { count, curve: curve.id(), seed, record_index, normal: [normal.x, normal.y, normal.z, 0.0] }
}

#[test]
fn packing_is_bit_exact() {
    let c = ctx();
    let mut rng = Rng::new(4, 4, 4);
    let n = 256usize;
    let records: Vec<IrradianceRecord> = (0..n)
        .map(|i| {
            let mut r = IrradianceRecord::EMPTY;
            for w in 0..16 {
                r.words[w] = match i {
                    0 => 0,
                    1 => u32::MAX,
                    _ => rng.next_u32(),
                };
            }
            r
        })
        .collect();
    let levels: Vec<u32> = (0..n * 128)
        .map(|k| match k / 128 {
            0 => 15,
            1 => 0,
            // Out-of-range levels saturate to 15, as in Rust.
            2 => 16 + (k % 128) as u32,
            _ => rng.next_u32() % 16,
        })
        .collect();
    let p = gpu::uniform_buffer(c, "params", &params(n as u32, Curve::Log, 0, 0, Vec3::Y));
    let recs = gpu::storage_buffer(c, "records", &records).unwrap();
    let lv = gpu::storage_buffer(c, "levels_in", &levels).unwrap();
    let packed = gpu::storage_buffer_zeroed(c, "packed_out", (n * 64) as u64).unwrap();
    let unpacked = gpu::storage_buffer_zeroed(c, "levels_out", (n * 128 * 4) as u64).unwrap();
    let got_packed: Vec<IrradianceRecord> =
        dispatch("pack", n as u32, &[(0, &p), (1, &recs), (4, &lv), (5, &packed), (6, &unpacked)], &packed);
    let got_levels: Vec<u32> = gpu::read_buffer(c, &unpacked, ..).unwrap();
    for i in 0..n {
        let l: [u8; 128] = std::array::from_fn(|b| levels[i * 128 + b].min(255) as u8);
        let want = IrradianceRecord::from_levels(&l);
        assert_eq!(got_packed[i], want, "record {i} packed by WGSL");
        let want_levels = records[i].levels();
        for b in 0..128 {
            assert_eq!(got_levels[i * 128 + b], want_levels[b] as u32, "record {i} bin {b} unpacked by WGSL");
        }
    }
}

/// Normals for the axis choice: every axis direction with signed zeros beside it, every tie
/// between two or three components (with every sign), ties broken by one ulp either way,
/// all-zero vectors of every sign, tiny (down to subnormal) and huge components, and random
/// directions, some snapped onto a tie.
fn axis_normals() -> Vec<Vec3> {
    let mut out = Vec::new();
    let signs = [1.0f32, -1.0];
    let zeros = [0.0f32, -0.0];
    // Axis-aligned, the other components +-0.
    for k in 0..3 {
        for &s in &signs {
            for &z1 in &zeros {
                for &z2 in &zeros {
                    let mut v = [z1, z2, z2];
                    v[(k + 1) % 3] = z1;
                    v[(k + 2) % 3] = z2;
                    v[k] = s;
                    out.push(Vec3::from(v));
                }
            }
        }
    }
    // +-0 everywhere.
    for &a in &zeros {
        for &b in &zeros {
            for &c in &zeros {
                out.push(Vec3::new(a, b, c));
            }
        }
    }
    // Ties of two and three components, every sign, the rest smaller, zero or equal.
    let up = |x: f32| f32::from_bits(x.to_bits() + 1);
    let down = |x: f32| f32::from_bits(x.to_bits() - 1);
    for &m in &[1.0f32, 0.57735026, 0.70710677, 3.0e-39, 1.0e-45, 1.0e30] {
        for &rest in &[0.0f32, -0.0, 0.5 * m, m, up(m), down(m)] {
            for sx in signs {
                for sy in signs {
                    for sz in signs {
                        let (x, y, z) = (sx * m, sy * m, sz * rest);
                        for v in [[x, y, z], [x, z, y], [z, x, y]] {
                            out.push(Vec3::from(v));
                        }
                        // One of the tied pair one ulp larger or smaller.
                        for t in [up(m), down(m)] {
                            for v in [[sx * t, y, z], [x, sy * t, z], [z, sx * t, y], [z, x, sy * t]] {
                                out.push(Vec3::from(v));
                            }
                        }
                    }
                }
            }
        }
    }
    // Random directions and lengths, some snapped onto a tie.
    let mut rng = Rng::new(11, 0, 3);
    for i in 0..20_000u32 {
        let mut v = Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, rng.next_f32() - 0.5)
            * (rng.next_f32() * 8.0 - 4.0).exp2();
        match i % 5 {
            0 => v.y = v.x.abs().copysign(v.y),
            1 => v.z = v.y.abs().copysign(v.z),
            2 => v.z = v.x.abs().copysign(v.z),
            _ => {}
        }
        out.push(v);
    }
    out
}

/// record_axis_of, record_axis_mask and record_axis_normal on the GPU against
/// record::{axis_of, axis_mask, axis_normal}, bit for bit.
#[test]
fn axis_choice_matches_rust_bit_for_bit() {
    let c = ctx();
    let normals = axis_normals();
    let n = normals.len();
    let inputs: Vec<AxisIn> = normals
        .iter()
        .enumerate()
        .map(|(i, v)| AxisIn {
            normal: [v.x, v.y, v.z, 0.0],
            axis: (i % 8) as u32,
            _pad0: 0,
            _pad1: 0,
            _pad2: 0,
        })
        .collect();
    let p = gpu::uniform_buffer(c, "params", &params(n as u32, Curve::Log, 0, 0, Vec3::Y));
    let input = gpu::storage_buffer(c, "axis_in", &inputs).unwrap();
    let out = gpu::storage_buffer_zeroed(c, "axis_out", (n * std::mem::size_of::<AxisOut>()) as u64).unwrap();
    let got: Vec<AxisOut> = dispatch("axes", n as u32, &[(0, &p), (8, &input), (9, &out)], &out);
    let mut bad = Vec::new();
    for (i, (v, g)) in normals.iter().zip(&got).enumerate() {
        let axis = inputs[i].axis;
        let want_axis = axis_of(*v);
        let want_normal = axis_normal(axis % 6);
        let ok = g.axis_of == want_axis
            && g.mask_of_normal == axis_mask(want_axis).0
            && g.mask_of_axis == axis_mask(axis).0
            && g.axis_normal.map(f32::to_bits)
                == [want_normal.x, want_normal.y, want_normal.z, 0.0].map(f32::to_bits);
        if !ok {
            bad.push(format!(
                "{:?} (bits {:08x?}), axis {axis}: GPU {g:?}, Rust axis_of {want_axis}",
                v,
                v.to_array().map(f32::to_bits)
            ));
        }
    }
    assert!(bad.is_empty(), "{} of {n} differ, first: {:#?}", bad.len(), &bad[..bad.len().min(8)]);
}

/// Largest |a - b| relative to the larger magnitude in either slice.
fn rel_err(a: &[f32], b: &[f32]) -> f64 {
    let scale = a.iter().chain(b).fold(0.0f64, |m, &x| m.max((x as f64).abs())).max(f64::MIN_POSITIVE);
    a.iter().zip(b).map(|(&x, &y)| (x as f64 - y as f64).abs()).fold(0.0, f64::max) / scale
}

/// Largest `dot(dir, n)` over a bin on a 24 x 24 grid of its (cos, phi)
/// parametrisation, in f64.
fn grid_max_dot(bin: u32, n: Vec3) -> f64 {
    let (cl, ch, pl, ph) = bin_bounds(bin);
    let n = n.as_dvec3();
    let mut best = f64::NEG_INFINITY;
    for i in 0..=24 {
        let c = cl as f64 + (ch - cl) as f64 * i as f64 / 24.0;
        let s = (1.0 - c * c).max(0.0).sqrt();
        for j in 0..=24 {
            let phi = pl as f64 + (ph - pl) as f64 * j as f64 / 24.0;
            best = best.max(glam::DVec3::new(s * phi.cos(), c, s * phi.sin()).dot(n));
        }
    }
    best
}

/// GPU and CPU masks may differ only in bins that touch the horizon (best
/// direction within rounding of tangent), where a fused multiply-add on the
/// GPU can flip an exact zero. Returns whether they differ at all.
fn masks_differ_only_at_tangent_bins(gpu: [u32; 4], n: Vec3, what: &dyn Fn() -> String) -> bool {
    let cpu = hemisphere_mask(n).0;
    if gpu == cpu {
        return false;
    }
    for b in 0..BIN_COUNT {
        let (w, bit) = ((b / 32) as usize, b % 32);
        if (gpu[w] >> bit) & 1 != (cpu[w] >> bit) & 1 {
            let m = grid_max_dot(b, n);
            assert!(m.abs() < 1e-3, "mask differs at bin {b}, whose max dot is {m}: {}", what());
        }
    }
    true
}

/// True when `u * total` lies within rounding of a cumulative weight sum of
/// the guide, where a GPU that fuses the running sum may pick the
/// neighbouring bin.
fn near_cumulative_edge(guide: &Guide, u: f32) -> bool {
    let target = u as f64 * guide.total as f64;
    let mut sum = 0.0f64;
    for &w in &guide.weights {
        sum += w as f64;
        if w > 0.0 && (sum - target).abs() <= 1e-5 * guide.total as f64 {
            return true;
        }
    }
    false
}

fn twin_inputs(records: &[IrradianceRecord]) -> Vec<TwinIn> {
    let mut rng = Rng::new(77, 0, 1);
    let special_u = [0.0, 1e-7, 0.5, 1.0 - INV_2_POW_24, 1.0];
    let mut us: Vec<Vec3> = Vec::new();
    for &x in &special_u {
        for &y in &special_u {
            for &z in &special_u {
                us.push(Vec3::new(x, y, z));
            }
        }
    }
    let z = -0.0f32;
    let mut dirs = vec![
        Vec3::Y,
        -Vec3::Y,
        Vec3::X,
        -Vec3::X,
        Vec3::Z,
        -Vec3::Z,
        Vec3::new(z, 1.0, z),
        Vec3::new(1.0, z, z),
        Vec3::new(z, z, -1.0),
        Vec3::new(1.0, 1e-9, -1e-9),
        Vec3::new(-1.0, 0.0, 1e-9),
        Vec3::new(1.0, 1.0, 1.0),
        Vec3::new(3.0, -4.0, 0.5),
    ];
    for b in 0..BIN_COUNT {
        dirs.push(bin_center(b));
        dirs.push(bin_center(b) * 3.7);
        let (cl, ch, pl, ph) = bin_bounds(b);
        for c in [cl, ch] {
            for p in [pl, ph] {
                let s = (1.0 - c * c).max(0.0).sqrt();
                dirs.push(Vec3::new(s * p.cos(), c, s * p.sin()));
            }
        }
    }
    let s8 = std::f32::consts::FRAC_PI_8;
    let mut normals: Vec<Vec3> = test_normals().into_iter().map(|(_, n)| n).collect();
    normals.extend([
        Vec3::new(1.0, 0.0, -0.0),
        Vec3::new(s8.cos(), 0.0, s8.sin()),
        Vec3::new(0.0, 0.75, 0.661_437_8),
        Vec3::new(1e-7, 1.0, 0.0).normalize(),
    ]);
    let count = 24_576usize;
    (0..count)
        .map(|i| {
            let u = us
                .get(i)
                .copied()
                .unwrap_or_else(|| Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()));
            let dir = dirs.get(i).copied().unwrap_or_else(|| uniform_dir(rng.next_2f()));
            let normal = normals.get(i % 64).copied().unwrap_or_else(|| uniform_dir(rng.next_2f()));
            let max = (rng.next_f32() * 40.0 - 20.0).exp2();
            let x = match i % 8 {
                0 => 0.0,
                1 => max,
                2 => max * (-((i / 8 % 16) as f32)).exp2(),
                3 => -max,
                4 => max * ((2 * (i / 8 % 16) + 1) as f32 / 30.0),
                _ => max * rng.next_f32().powi(3),
            };
            TwinIn {
                dir: [dir.x, dir.y, dir.z, 0.0],
                normal: [normal.x, normal.y, normal.z, 0.0],
                u: [u.x, u.y, u.z, 0.0],
                quant: [x, max, 0.0, 0.0],
                record: (i % records.len()) as u32,
                bin: (i % 128) as u32,
                level: (i % 16) as u32,
                _pad: 0,
            }
        })
        .collect()
}

#[test]
fn wgsl_matches_rust_twins() {
    let c = ctx();
    let mut records: Vec<IrradianceRecord> = test_records().into_iter().map(|(_, r)| r).collect();
    let mut top = IrradianceRecord::EMPTY;
    top.set(0, 15);
    let mut bottom = IrradianceRecord::EMPTY;
    bottom.set(127, 15);
    records.extend([top, bottom]);
    let inputs = twin_inputs(&records);
    let n = inputs.len() as u32;
    let recs = gpu::storage_buffer(c, "records", &records).unwrap();
    let inb = gpu::storage_buffer(c, "twin_in", &inputs).unwrap();
    let out = gpu::storage_buffer_zeroed(c, "twin_out", n as u64 * size_of::<TwinOut>() as u64).unwrap();
    for curve in Curve::ALL {
        let p = gpu::uniform_buffer(c, "params", &params(n, curve, 0, 0, Vec3::Y));
        let got: Vec<TwinOut> = dispatch("twins", n, &[(0, &p), (1, &recs), (2, &inb), (3, &out)], &out);
        let mut worst = [0.0f64; 4];
        let mut edge_mismatches = 0;
        let mut exact_centers = 0;
        let mut tangent_mask_differences = 0;
        let mut cumulative_edge_differences = 0;
        for (i, (t, o)) in inputs.iter().zip(&got).enumerate() {
            let rec = &records[t.record as usize];
            let dir = Vec3::from_slice(&t.dir[..3]);
            let normal = Vec3::from_slice(&t.normal[..3]);
            let u = Vec3::from_slice(&t.u[..3]);
            let ctx_msg = || format!("case {i} ({curve:?}): dir {dir} normal {normal} u {u} bin {}", t.bin);
            for f in o.center.iter().chain(&o.in_bin).chain(&o.sample).chain(&o.bounds).chain(&[
                o.weight,
                o.pdf,
                o.total,
                o.sample_pdf_again,
                o.alpha,
                o.mixture,
            ]) {
                assert!(f.is_finite(), "non-finite output {o:?}: {}", ctx_msg());
            }

            // Bins and integers: bit-exact.
            let want_center = bin_center(t.bin);
            let e = rel_err(&o.center[..3], &want_center.to_array());
            worst[0] = worst[0].max(e);
            exact_centers += (o.center[..3] == want_center.to_array()) as u32;
            assert!(e <= 1e-6, "center {:?} vs {want_center}: {}", o.center, ctx_msg());
            let want_in = sample_in_bin(t.bin, Vec2::new(u.x, u.y));
            let e = rel_err(&o.in_bin[..3], &want_in.to_array());
            worst[1] = worst[1].max(e);
            assert!(e <= 1e-6, "sample_in_bin {:?} vs {want_in}: {}", o.in_bin, ctx_msg());
            assert_eq!(o.in_bin_bin, t.bin, "GPU sample_in_bin left its bin: {}", ctx_msg());
            let (cl, ch, pl, ph) = bin_bounds(t.bin);
            assert_eq!(o.bounds, [cl, ch, pl, ph], "bounds: {}", ctx_msg());
            let want_bin = dir_to_bin(dir);
            if o.dir_bin != want_bin {
                edge_mismatches += 1;
                assert!(
                    edge_distance(dir) < 1e-6,
                    "dir_to_bin: GPU {} CPU {want_bin}, {} from an edge: {}",
                    o.dir_bin,
                    edge_distance(dir),
                    ctx_msg()
                );
            }
            assert_eq!(o.level, rec.get(t.bin) as u32, "level: {}", ctx_msg());
            let (x, max) = (t.quant[0], t.quant[1]);
            assert_eq!(
                o.quantized,
                quantize(x, max, curve) as u32,
                "quantize({x:e}, {max:e}): {}",
                ctx_msg()
            );
            assert_eq!(o.weight, dequantize(t.level as u8, curve), "weight: {}", ctx_msg());

            if masks_differ_only_at_tangent_bins(o.mask, normal, &ctx_msg) {
                // The guide differs by a tangent bin's weight: nothing below
                // can be compared with the CPU's.
                tangent_mask_differences += 1;
                continue;
            }

            // Guide: floats to 1e-6 relative.
            let g = Guide::new(rec, normal, curve);
            assert!(
                rel_err(&[o.total], &[g.total]) <= 1e-6,
                "total {} vs {}: {}",
                o.total,
                g.total,
                ctx_msg()
            );
            if o.dir_bin == want_bin {
                let e = rel_err(&[o.pdf], &[g.pdf(dir)]);
                worst[2] = worst[2].max(e);
                assert!(e <= 1e-6, "pdf {} vs {}: {}", o.pdf, g.pdf(dir), ctx_msg());
                let a = effective_alpha(0.5, &g);
                assert_eq!(o.alpha, a);
                let m = mixture_pdf(a, g.pdf(dir), 0.25);
                assert!(rel_err(&[o.mixture], &[m]) <= 1e-6, "mixture: {}", ctx_msg());
            }
            match g.sample(u) {
                None => {
                    assert_eq!(o.sample, [0.0; 4], "empty guide must not sample: {}", ctx_msg());
                    assert_eq!(o.alpha, 0.0);
                }
                Some(s) if o.sample_bin != s.bin && near_cumulative_edge(&g, u.x) => {
                    cumulative_edge_differences += 1;
                }
                Some(s) => {
                    assert_eq!(o.sample_bin, s.bin, "sampled bin: {}", ctx_msg());
                    let e = rel_err(&o.sample[..3], &s.dir.to_array());
                    worst[3] = worst[3].max(e);
                    assert!(e <= 1e-6, "sample {:?} vs {}: {}", o.sample, s.dir, ctx_msg());
                    assert!(rel_err(&[o.sample[3]], &[s.pdf]) <= 1e-6, "sample pdf: {}", ctx_msg());
                    assert_eq!(o.sample_dir_bin, o.sample_bin, "GPU sample left its bin: {}", ctx_msg());
                    assert_eq!(
                        o.sample_pdf_again,
                        o.sample[3],
                        "GPU pdf(sample) != sample pdf: {}",
                        ctx_msg()
                    );
                }
            }
        }
        eprintln!(
            "{curve:?}: {n} cases; worst relative error centre {:.1e} ({exact_centers} bit-exact), \
             sample_in_bin {:.1e}, pdf {:.1e}, sample {:.1e}; {edge_mismatches} dir_to_bin \
             differences (all within 1e-6 rad of an edge), {tangent_mask_differences} masks \
             differing at tangent bins, {cumulative_edge_differences} sampled bins differing at \
             a cumulative-sum edge",
            worst[0], worst[1], worst[2], worst[3]
        );
        assert!(tangent_mask_differences <= n as usize / 64, "too many tangent-bin mask differences");
        assert!(cumulative_edge_differences <= 8);
    }
}

/// Chi-square of samples drawn on the GPU (GPU rng + record_sample) against
/// the pdf, on 64 x 32 equal-solid-angle cells, for every test record and
/// normal (and the linear curve on two records); Šidák over all cases at
/// overall p >= 0.01. The GPU draws from the same random numbers as
/// gpu::sampling::Rng, so each sample is also compared with the Rust twin's.
#[test]
fn gpu_sampler_passes_chi_square() {
    let c = ctx();
    let n: u32 = if c.info.is_software() { 1 << 17 } else { 1 << 20 };
    let named = test_records();
    let records: Vec<IrradianceRecord> = named.iter().map(|(_, r)| *r).collect();
    let recs = gpu::storage_buffer(c, "records", &records).unwrap();
    let out = gpu::storage_buffer_zeroed(c, "chi_out", n as u64 * 16).unwrap();
    let mut cases = Vec::new();
    for (ri, (rn, _)) in named.iter().enumerate() {
        for (nn, normal) in test_normals() {
            cases.push((ri, *rn, nn, normal, Curve::Log));
            if *rn == "peaked" || *rn == "random" {
                cases.push((ri, *rn, nn, normal, Curve::Linear));
            }
        }
    }
    let testable = cases.iter().filter(|c| !Guide::new(&records[c.0], c.3, c.4).is_empty()).count();
    let alpha = sidak(0.01, testable);
    let mut worst = 1.0f64;
    let mut twin_bin_mismatches = 0u64;
    for (k, &(ri, rn, nn, normal, curve)) in cases.iter().enumerate() {
        let seed = 1000 + k as u32;
        let p = gpu::uniform_buffer(c, "params", &params(n, curve, seed, ri as u32, normal));
        let got: Vec<[f32; 4]> = dispatch("chi_samples", n, &[(0, &p), (1, &recs), (7, &out)], &out);
        let guide = Guide::new(&records[ri], normal, curve);
        let what = format!("{rn} record, normal {nn}, {curve:?}");
        if guide.is_empty() {
            for s in &got {
                assert_eq!(*s, [0.0; 4], "{what}: an empty guide sampled");
            }
            continue;
        }
        let mut dirs = Vec::with_capacity(n as usize);
        for (i, s) in got.iter().enumerate() {
            let d = Vec3::from_slice(&s[..3]);
            assert!(s.iter().all(|x| x.is_finite()), "{what}: sample {i} {s:?}");
            assert!((d.length() - 1.0).abs() < 1e-5, "{what}: sample {i} {s:?}");
            assert!(s[3] > 0.0, "{what}: sample {i} has pdf {}", s[3]);
            let want = guide.pdf(d);
            assert!(rel_err(&[s[3]], &[want]) <= 1e-6, "{what}: sample {i} pdf {} vs Rust {want}", s[3]);
            // The Rust twin with the same random numbers.
            let mut rng = Rng::new(i as u32, ri as u32, seed);
            let u = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
            let twin = guide.sample(u).unwrap();
            if dir_to_bin(d) != twin.bin {
                assert!(
                    near_cumulative_edge(&guide, u.x),
                    "{what}: sample {i}: GPU bin {} Rust bin {}",
                    dir_to_bin(d),
                    twin.bin
                );
                twin_bin_mismatches += 1;
            } else {
                assert!(
                    rel_err(&s[..3], &twin.dir.to_array()) <= 1e-6,
                    "{what}: sample {i} {s:?} vs Rust {}",
                    twin.dir
                );
            }
            dirs.push(d);
        }
        let chi = chi_square(&count_cells(dirs.into_iter()), &expected_cells(&guide, n as u64));
        worst = worst.min(chi.p_value);
        assert!(chi.p_value >= alpha, "{what}: {chi:?} (alpha {alpha:e})");
    }
    // Only where u * total is within rounding of a running sum (a GPU may
    // fuse the sum); lavapipe matches bit for bit.
    assert!(
        twin_bin_mismatches as f64 <= 1e-5 * (n as f64 * testable as f64),
        "{twin_bin_mismatches} samples drew a different bin than the Rust twin"
    );
    eprintln!(
        "{testable} GPU chi-square cases of {n} samples on {}: smallest p = {worst:.4}, Šidák \
         alpha = {alpha:.2e}; {twin_bin_mismatches} samples in a different bin than the Rust twin",
        c.info
    );
}

/// The learning guide's filtered lookup (`record_lookup_offset`), drawn on the GPU with the path
/// tracer's random numbers: each lookup point against the Rust twin's from the same numbers
/// (which are also the twin `Rng`'s, bit for bit), every point in the vertex's tangent plane,
/// and, for normals along an axis, the voxels the points land in against the box's closed-form
/// overlaps (`record::lookup::axis_cell_probability`) by chi-square, Šidák over the cases at
/// overall p >= 0.01. A cell the box cannot reach must receive nothing, so a jitter along the
/// normal, or a box of another width, fails.
#[test]
fn filtered_lookup_matches_its_twin_and_the_box() {
    use record::lookup::{axis_cell_probability, lookup_offset};
    let c = ctx();
    let n: u32 = if c.info.is_software() { 1 << 17 } else { 1 << 20 };
    let voxel = Vec3::new(0.5, 1.0, 2.0);
    // (vertex in voxels, normal, normal's axis if along one); vertices near faces and edges
    // along the tangent axes, and mid-voxel along the normal (on a face, rounding sends a
    // lookup to either side, as it does the unjittered voxel of such a vertex).
    let cases: [(Vec3, Vec3, Option<usize>); 4] = [
        (Vec3::new(3.1, 7.8, 2.5), Vec3::Z, Some(2)),
        (Vec3::new(0.5, 4.05, 9.97), Vec3::NEG_X, Some(0)),
        (Vec3::new(5.9, 1.5, 0.3), Vec3::Y, Some(1)),
        (Vec3::new(2.2, 2.5, 6.9), Vec3::new(1.0, -2.0, 2.0).normalize(), None),
    ];
    let axis_cases = cases.iter().filter(|c| c.2.is_some()).count();
    let alpha = sidak(0.01, axis_cases);
    let out = gpu::storage_buffer_zeroed(c, "lookup_out", n as u64 * 32).unwrap();
    let mut worst = 1.0f64;
    for (k, &(vertex, normal, axis)) in cases.iter().enumerate() {
        let seed = 2000 + k as u32;
        let p = gpu::uniform_buffer(c, "params", &params(n, Curve::Log, seed, k as u32, normal));
        let world = vertex * voxel;
        let input: [[f32; 4]; 3] =
            [world.extend(0.0).into(), normal.extend(0.0).into(), voxel.extend(0.0).into()];
        let inp = gpu::storage_buffer(c, "lookup_in", &input).unwrap();
        let got: Vec<[f32; 4]> = dispatch("lookup", n, &[(0, &p), (10, &inp), (11, &out)], &out);
        let what = format!("vertex {vertex} (voxels), normal {normal}");
        let mut counts = [0u64; 27];
        for i in 0..n as usize {
            let (u, q) = (Vec3::from_slice(&got[2 * i][..3]), Vec3::from_slice(&got[2 * i + 1][..3]));
            let mut rng = Rng::new(i as u32, k as u32, seed);
            let (uv, uz) = (rng.next_2f(), rng.next_f32());
            assert_eq!(
                u,
                Vec3::new(uv.x, uv.y, uz),
                "{what}: sample {i}'s numbers differ from the twin Rng's"
            );
            let twin = world + lookup_offset(u, normal, voxel);
            assert!((q - twin).abs().max_element() <= 1e-5, "{what}: sample {i} at {q}, the twin at {twin}");
            assert!((q - world).dot(normal).abs() <= 1e-5, "{what}: sample {i} leaves the tangent plane");
            let cell = (q / voxel).floor() - vertex.floor() + Vec3::ONE;
            assert!(
                cell.min_element() >= 0.0 && cell.max_element() <= 2.0,
                "{what}: sample {i} in cell {cell}"
            );
            counts[(cell.x + 3.0 * cell.y + 9.0 * cell.z) as usize] += 1;
        }
        let Some(axis) = axis else { continue };
        let expected: Vec<f64> = (0..27)
            .map(|idx| {
                let off = [idx % 3, (idx / 3) % 3, idx / 9];
                (0..3)
                    .map(|a| {
                        let cell = vertex[a].floor() as i64 + off[a] as i64 - 1;
                        if a == axis {
                            f64::from(cell == vertex[a].floor() as i64)
                        } else {
                            axis_cell_probability(f64::from(vertex[a]), cell)
                        }
                    })
                    .product::<f64>()
                    * n as f64
            })
            .collect();
        let chi = chi_square(&counts, &expected);
        worst = worst.min(chi.p_value);
        assert!(chi.p_value >= alpha, "{what}: {chi:?} (alpha {alpha:e}); counts {counts:?}");
    }
    eprintln!(
        "filtered lookup: {axis_cases} GPU chi-square cases of {n} samples on {}: smallest p = \
         {worst:.4}, Šidák alpha = {alpha:.2e}",
        c.info
    );
}

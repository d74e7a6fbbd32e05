//! From the radiance volume to the records (`guide::{volume, cone}`): the brightest bin of a
//! voxel that sees an emitter and the same bin behind an occluder, the mip chain against its
//! CPU twin, the GPU quantise-and-pack against `record::quantize_bins`, records without
//! NaN/Inf on hard cases, and the cone table.
//!
//! lavapipe is required: without an adapter every GPU test fails (it does not skip).

mod common;

use common::build::*;
use common::{cuboid, diffuse, emitter, make_scene, quad};
use glam::Vec3;
use gpu::testing::ctx;
use guide::cone::{self};
use guide::inject::{self};
use guide::volume::{self, VolumeCell};
use record::{Curve, IrradianceRecord, bin_bounds, dir_to_bin, quantize_bins};
use scene::{Aabb, Scene};
use voxel::{LIT, VoxelGrid};

// ---- cone tracing ----------------------------------------------------------------------------

/// Floor [-2, 2]^2 at y = 0, a 0.3 x 0.3 emitter at y = 1.5 facing down, optionally a plate.
fn cone_scene(plate: Option<(Vec3, Vec3)>) -> Scene {
    let mut t = Vec::new();
    quad(Vec3::new(-2.0, 0.0, -2.0), Vec3::Z * 4.0, Vec3::X * 4.0, 0, &mut t);
    quad(Vec3::new(-0.15, 1.5, -0.15), Vec3::X * 0.3, Vec3::Z * 0.3, 1, &mut t);
    if let Some((lo, hi)) = plate {
        let d = hi - lo;
        quad(lo, Vec3::Z * d.z, Vec3::X * d.x, 0, &mut t);
    }
    make_scene(t, vec![diffuse("floor", 0.5), emitter("light", 20.0)], [16, 6, 16])
}

/// Angular distance (radians) of unit `d` from the edges of its bin.
fn bin_margin(d: Vec3) -> f32 {
    let (cos_lo, cos_hi, phi_lo, phi_hi) = bin_bounds(dir_to_bin(d));
    // Bin bounds are in the record frame (pole at world +Z).
    let d = record::bins::to_record_frame(d);
    let theta = d.y.clamp(-1.0, 1.0).acos();
    let polar = (cos_lo.acos() - theta).min(theta - cos_hi.acos());
    let mut phi = d.z.atan2(d.x);
    if phi < 0.0 {
        phi += std::f32::consts::TAU;
    }
    let azimuth = (phi - phi_lo).min(phi_hi - phi) * theta.sin();
    polar.min(azimuth)
}

#[test]
fn cone_tracing_finds_the_emitter_and_its_shadow() {
    let light = Vec3::new(0.0, 1.5, 0.0);
    let scene = cone_scene(None);
    let grid = VoxelGrid::for_scene(&scene).unwrap();
    // The floor voxel whose direction to the light is deepest inside a non-polar bin.
    let (voxel, dir) = (0..16u32)
        .flat_map(|x| (0..16u32).map(move |z| [x, 0, z]))
        .map(|c| (c, (light - voxel_center(&grid, c)).normalize()))
        .filter(|(_, d)| (1..7).contains(&(dir_to_bin(*d) / 16)))
        .max_by(|a, b| bin_margin(a.1).total_cmp(&bin_margin(b.1)))
        .unwrap();
    let bin = dir_to_bin(dir) as usize;
    eprintln!("voxel {voxel:?}: light at {dir:?}, bin {bin}, margin {:.1} deg", bin_margin(dir).to_degrees());
    assert!(bin_margin(dir) > 4f32.to_radians());

    let a = read(&build_on(&scene, &grid, test_settings()));
    check_records("cone scene", &a);
    let i = grid_index(&a.tags, voxel);
    let lit = a.radiance[i];
    assert_eq!(
        argmax(&lit),
        bin,
        "brightest bin {} ({}) is not the light's bin {bin} ({}); levels {:?}",
        argmax(&lit),
        lit[argmax(&lit)],
        lit[bin],
        a.records[i].levels()
    );
    assert_eq!(a.records[i].get(bin as u32), 15);
    assert!(a.tags.has(voxel, LIT));

    // A plate halfway up, covering the bin's directions from the voxel with 0.3 m to spare.
    let o = voxel_center(&grid, voxel);
    let y = 0.85;
    let (cos_lo, cos_hi, phi_lo, phi_hi) = bin_bounds(bin as u32);
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for c in [cos_lo, cos_hi] {
        for p in [phi_lo, phi_hi, 0.5 * (phi_lo + phi_hi)] {
            let s = (1.0 - c * c).sqrt();
            let d = Vec3::new(s * p.cos(), c, s * p.sin());
            let q = o + d * ((y - o.y) / d.y);
            lo = lo.min(q);
            hi = hi.max(q);
        }
    }
    let margin = Vec3::new(0.3, 0.0, 0.3);
    let (lo, hi) = ((lo - margin).max(Vec3::new(-1.9, y, -1.9)), (hi + margin).min(Vec3::new(1.9, y, 1.9)));
    eprintln!("plate {lo:?} .. {hi:?}");
    let shadowed = cone_scene(Some((Vec3::new(lo.x, y, lo.z), Vec3::new(hi.x, y, hi.z))));
    let grid_b = VoxelGrid::for_scene(&shadowed).unwrap();
    assert_eq!(grid_b, grid, "the plate must not change the grid");
    let b = read(&build_on(&shadowed, &grid_b, test_settings()));
    check_records("cone scene with plate", &b);
    let dark = b.radiance[i];
    eprintln!(
        "light's bin: {} unshadowed, {} behind the plate (level {} of max {})",
        lit[bin],
        dark[bin],
        b.records[i].get(bin as u32),
        b.records[i].levels().iter().max().unwrap()
    );
    assert!(
        dark[bin] < 1e-3 * lit[bin],
        "behind the plate the light's bin has {} (unshadowed {})",
        dark[bin],
        lit[bin]
    );
    assert!(b.records[i].get(bin as u32) < 12);
}

// ---- the mip chain ---------------------------------------------------------------------------

#[test]
fn mip_levels_match_their_cpu_twin() {
    let scene = cone_scene(None);
    let g = build(&scene, test_settings());
    assert_eq!(
        g.levels.iter().map(|l| l.dims).collect::<Vec<_>>(),
        vec![[16, 6, 16], [8, 3, 8], [4, 2, 4], [2, 1, 2], [1, 1, 1]]
    );
    for l in 1..g.levels.len() {
        let src = g.read_volume_level(ctx(), l - 1).unwrap();
        let dst = g.read_volume_level(ctx(), l).unwrap();
        let (sd, dd) = (g.levels[l - 1].dims, g.levels[l].dims);
        for (i, got) in dst.iter().enumerate() {
            let c = voxel::coords(dd, i);
            let ch: [VolumeCell; 8] = std::array::from_fn(|k| {
                let p = [
                    2 * c[0] + (k as u32 & 1),
                    2 * c[1] + (k as u32 >> 1 & 1),
                    2 * c[2] + (k as u32 >> 2 & 1),
                ];
                if (0..3).all(|a| p[a] < sd[a]) {
                    src[voxel::linear_index(sd, p)]
                } else {
                    VolumeCell::default()
                }
            });
            let want = volume::mip_cell(&ch);
            let close = |a: &[f32; 4], b: &[f32; 4]| {
                (0..3).all(|k| (a[k] - b[k]).abs() <= 1e-5 * a[k].abs().max(b[k].abs()) + 1e-30)
            };
            assert!(
                close(&got.lp, &want.lp)
                    && close(&got.ln, &want.ln)
                    && close(&got.ap, &want.ap)
                    && close(&got.an, &want.an),
                "level {l} cell {c:?}: GPU {got:?}, CPU {want:?}"
            );
        }
    }
    // Level 0: the emitter's voxels shine downwards with the emitter's radiance (it covers
    // them), opacity 1 where there is geometry.
    let l0 = g.read_volume_level(ctx(), 0).unwrap();
    let tags = g.read_tags(ctx()).unwrap();
    let top: f32 = l0
        .iter()
        .enumerate()
        .filter(|(i, _)| tags.bits[*i] & voxel::EMITTER != 0)
        .map(|(_, c)| c.ln[1])
        .fold(0.0, f32::max);
    assert!(top > 1.0 && top <= 20.0 * 1.01, "emitter voxel radiance {top}");
    for (i, c) in l0.iter().enumerate() {
        let a = if tags.bits[i] != 0 { 1.0 } else { 0.0 };
        assert_eq!(c.ap[0], a);
        assert_eq!(c.an[2], a);
    }
}

// ---- records on hard cases ---------------------------------------------------------------------

#[test]
fn gpu_packing_is_record_quantize_bins_bit_for_bit() {
    let b = builder(test_settings());
    let mut rng = gpu::sampling::Rng::new(7, 0, 1);
    let mut cases: Vec<[f32; 128]> =
        vec![[0.0; 128], [1.0; 128], [f32::MAX; 128], [f32::MIN_POSITIVE; 128], [1e-40; 128]];
    let mut mixed = [0.5f32; 128];
    mixed[3] = f32::NAN;
    mixed[4] = f32::INFINITY;
    mixed[5] = -1.0;
    mixed[6] = 2.0;
    mixed[7] = f32::NEG_INFINITY;
    cases.push(mixed);
    for _ in 0..200 {
        let scale = (rng.next_f32() * 60.0 - 30.0).exp2();
        cases.push(std::array::from_fn(|_| {
            let u = rng.next_f32();
            if u < 0.2 { 0.0 } else { scale * (u * 40.0 - 20.0).exp2() }
        }));
    }
    for curve in Curve::ALL {
        let got = b.pack(ctx(), &cases, curve).unwrap();
        for (i, (r, bins)) in got.iter().zip(&cases).enumerate() {
            assert_eq!(*r, quantize_bins(bins, curve), "case {i}, {curve:?}");
        }
        // Every bin at the maximum saturates.
        for (i, r) in got.iter().enumerate().skip(1).take(3) {
            assert_eq!(*r, IrradianceRecord::filled(15), "case {i}, {curve:?}");
        }
        assert!(got[0].is_empty());
    }
}

#[test]
fn records_are_valid_with_an_emitter_on_a_voxel_face_and_extreme_emission() {
    // The grid's planes are at multiples of 0.25 exactly: the emitter lies in the face
    // between voxel layers 3 and 4, the floor in the grid's bottom face.
    for radiance in [10.0, 1e30] {
        let mut t = Vec::new();
        quad(Vec3::new(-1.0, 0.0, -1.0), Vec3::Z * 2.0, Vec3::X * 2.0, 0, &mut t);
        quad(Vec3::new(-0.25, 1.0, -0.25), Vec3::X * 0.5, Vec3::Z * 0.5, 1, &mut t);
        quad(Vec3::new(-1.0, 2.0, -1.0), Vec3::X * 2.0, Vec3::Z * 2.0, 0, &mut t);
        let scene = make_scene(t, vec![diffuse("white", 0.7), emitter("light", radiance)], [8, 8, 8]);
        let grid = VoxelGrid::new(Aabb::new(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 2.0, 1.0)), [8, 8, 8])
            .unwrap();
        assert_eq!(grid.plane(1, 4), 1.0);
        let g = build_on(&scene, &grid, test_settings());
        let r = read(&g);
        check_records(&format!("emitter on a voxel face, L = {radiance:e}"), &r);
        // Both layers around the emitter hold it; the floor below is lit.
        assert!(r.tags.has([3, 3, 3], voxel::EMITTER) && r.tags.has([3, 4, 3], voxel::EMITTER));
        assert!(r.tags.has([3, 0, 3], LIT));
        let i = grid_index(&r.tags, [3, 0, 3]);
        assert!(!r.records[i].is_empty(), "the lit floor's record is empty");
        // Some voxels are empty and have empty records (checked in check_records).
        assert!(r.tags.count_with(voxel::EMPTY) > 0);
        let rec_max = r.radiance[i].iter().copied().fold(0.0, f32::max);
        assert!(rec_max > 0.0 && rec_max.is_finite());
    }
}

#[test]
fn a_voxel_inside_an_emitting_box_sees_light_in_every_bin() {
    let mut t = Vec::new();
    // Six inward-facing emitter walls (each its own group), a small diffuse cube inside.
    cuboid(Vec3::splat(-1.0), Vec3::splat(1.0), true, 1, &mut t);
    cuboid(Vec3::splat(-0.05), Vec3::splat(0.05), false, 0, &mut t);
    let scene = make_scene(t, vec![diffuse("white", 0.5), emitter("light", 5.0)], [7, 7, 7]);
    let g = build(&scene, test_settings());
    assert_eq!(g.groups.len(), 6, "one group per wall");
    assert_eq!(g.views.len(), 6);
    let r = read(&g);
    check_records("emitting box", &r);
    let i = grid_index(&r.tags, [3, 3, 3]);
    let levels = r.records[i].levels();
    eprintln!("centre voxel levels {levels:?}");
    assert_eq!(levels.iter().max(), Some(&15));
    assert!(levels.iter().all(|&l| l >= 12), "every direction sees an emitter: {levels:?}");
    assert!(r.tags.has([3, 3, 3], LIT), "the cube is lit by the walls");
}

#[test]
fn cone_table_covers_every_bin_and_the_poles() {
    for k in [1, 2, 4, 8] {
        let (dirs, ranges) = cone::cone_table(k);
        assert_eq!(ranges.len(), 128);
        let mut next = 0;
        for (b, &[first, count]) in ranges.iter().enumerate() {
            assert_eq!(first, next);
            assert!(count >= 1);
            next += count;
            for d in &dirs[first as usize..(first + count) as usize] {
                let v = Vec3::new(d[0], d[1], d[2]);
                assert!((v.length() - 1.0).abs() < 1e-6);
                assert_eq!(dir_to_bin(v) as usize, b, "K = {k}");
                assert!(d[3] > 0.0);
            }
        }
        // Within 6 degrees of each pole of the record frame there is a cone (K >= 4). The
        // poles are world +-Z (record::bins), where the 16 sectors meet.
        if k >= 4 {
            let poles = [record::bins::from_record_frame(Vec3::Y), record::bins::from_record_frame(-Vec3::Y)];
            assert_eq!(poles, [Vec3::Z, -Vec3::Z], "the record's poles are world +-Z");
            for pole in poles {
                let best = dirs.iter().map(|d| Vec3::new(d[0], d[1], d[2]).dot(pole)).fold(-1.0, f32::max);
                assert!(best > 6f32.to_radians().cos(), "K = {k}: pole {pole:?}");
            }
        }
    }
    // A bin's cones tile its solid angle.
    let t = cone::tan_half_angle(record::BIN_SOLID_ANGLE as f64);
    let half = t.atan();
    let omega = 2.0 * std::f64::consts::PI * (1.0 - half.cos());
    assert!((omega - record::BIN_SOLID_ANGLE as f64).abs() < 1e-6);
}

#[test]
fn mip_chain_dims() {
    let l = volume::mip_levels([13, 18, 13], 16);
    assert_eq!(
        l.iter().map(|l| l.dims).collect::<Vec<_>>(),
        vec![[13, 18, 13], [7, 9, 7], [4, 5, 4], [2, 3, 2], [1, 2, 1], [1, 1, 1]]
    );
    assert_eq!(l[1].offset, 13 * 18 * 13);
    assert_eq!(volume::mip_levels([11, 11, 11], 16).len(), 5);
    assert_eq!(volume::mip_levels([1, 1, 1], 16).len(), 1);
    assert_eq!(volume::mip_levels([64, 64, 64], 3).len(), 3);
    assert_eq!(inject::flux_scale(0.0), 0.0);
    assert_eq!(inject::flux_scale(f32::INFINITY), 0.0);
    assert_eq!(inject::samples_side(1e-9, 1.0), 2);
    assert_eq!(inject::samples_side(1e9, 1.0), 64);
}

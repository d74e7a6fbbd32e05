//! The light the guide gathers (`guide::{rsm, inject, caustics}`) on analytic set-ups: LIT
//! voxels of a plane under an emitter and the shadow of an occluder, the flux a floor reflects
//! against the point-to-square form factor, caustics under a glass slab; and the RSM's CPU
//! pieces (hemicube form factors, normal packing against WGSL).
//!
//! lavapipe is required: without an adapter every GPU test fails (it does not skip).

mod common;

use common::build::*;
use common::{cuboid, diffuse, emitter, glass, make_scene, quad};
use glam::Vec3;
use gpu::testing::ctx;
use guide::inject::Counter;
use guide::rsm::{self};
use scene::Scene;
use voxel::{CAUSTIC, LIT, OCCUPIED, VoxelGrid, VoxelTags};

// ---- RSM: LIT voxels, shadows, flux --------------------------------------------------------

/// Floor [-1, 1]^2 at y = 0, a 0.2 x 0.2 emitter at y = 2 facing down, optionally an occluder
/// [-0.3, 0.3]^2 at y = 1.1 (two triangles facing up).
fn plane_scene(occluder: bool, radiance: f32) -> Scene {
    let mut t = Vec::new();
    quad(Vec3::new(-1.0, 0.0, -1.0), Vec3::Z * 2.0, Vec3::X * 2.0, 0, &mut t);
    quad(Vec3::new(-0.1, 2.0, -0.1), Vec3::X * 0.2, Vec3::Z * 0.2, 1, &mut t);
    if occluder {
        quad(Vec3::new(-0.3, 1.1, -0.3), Vec3::Z * 0.6, Vec3::X * 0.6, 0, &mut t);
    }
    make_scene(t, vec![diffuse("floor", 0.8), emitter("light", radiance)], [8, 8, 8])
}

/// Whether the segment from `eye` to `p` crosses the occluder square.
fn occluded(eye: Vec3, p: Vec3) -> bool {
    let t = (1.1 - eye.y) / (p.y - eye.y);
    if !(0.0..1.0).contains(&t) {
        return false;
    }
    let q = eye + t * (p - eye);
    q.x.abs() <= 0.3 && q.z.abs() <= 0.3
}

/// Expected LIT voxels: floor voxels of which some point is visible from the RSM's eye (a
/// point light at the emitter's centre), and the occluder's voxels (its top is lit). Panics
/// on a voxel whose floor is visible only within a few texels of its edge (ambiguous set-up).
fn expected_lit(grid: &VoxelGrid, eye: Vec3, occluder: bool) -> VoxelTags {
    let mut out = VoxelTags::new(grid.dims);
    for z in 0..grid.dims[2] {
        for x in 0..grid.dims[0] {
            let b = grid.voxel_bounds([x, 0, z]);
            let (lo, hi) = (b.min.max(Vec3::splat(-1.0)), b.max.min(Vec3::splat(1.0)));
            let visible = |inset: f32| {
                let k = 24;
                (0..=k).any(|i| {
                    (0..=k).any(|j| {
                        let s = i as f32 / k as f32;
                        let t = j as f32 / k as f32;
                        let p = Vec3::new(
                            lo.x + inset + s * (hi.x - lo.x - 2.0 * inset),
                            0.0,
                            lo.z + inset + t * (hi.z - lo.z - 2.0 * inset),
                        );
                        !(occluder && occluded(eye, p))
                    })
                })
            };
            let (strict, loose) = (visible(0.05), visible(0.0));
            assert_eq!(strict, loose, "set-up: floor voxel [{x}, 0, {z}] is lit only near its edge");
            if strict {
                out.insert([x, 0, z], LIT);
            }
        }
    }
    if occluder {
        let occ = [
            ([Vec3::new(-0.3, 1.1, -0.3), Vec3::new(0.3, 1.1, -0.3), Vec3::new(0.3, 1.1, 0.3)], false),
            ([Vec3::new(-0.3, 1.1, -0.3), Vec3::new(0.3, 1.1, 0.3), Vec3::new(-0.3, 1.1, 0.3)], false),
        ];
        let tags = voxel::voxelize(grid, occ);
        for (c, bits) in tags.iter() {
            if bits & OCCUPIED != 0 {
                out.insert(c, LIT);
            }
        }
    }
    out
}

fn lit_set(tags: &VoxelTags) -> Vec<[u32; 3]> {
    tags.iter().filter(|(_, b)| b & LIT != 0).map(|(c, _)| c).collect()
}

#[test]
fn rsm_lights_exactly_the_visible_part_of_a_plane() {
    for occluder in [false, true] {
        let scene = plane_scene(occluder, 10.0);
        let grid = VoxelGrid::for_scene(&scene).unwrap();
        let g = build_on(&scene, &grid, test_settings());
        assert_eq!(g.groups.len(), 1, "the quad light is one emitter group");
        assert_eq!(g.groups[0].triangles.len(), 2);
        assert_eq!(g.views.len(), 1);
        let r = read(&g);
        let want = expected_lit(&grid, g.views[0].eye, occluder);
        assert_eq!(
            lit_set(&r.tags),
            lit_set(&want),
            "occluder {occluder}: GPU LIT voxels (left) vs visible from the emitter (right)"
        );
        if occluder {
            // The shadow: the 4 x 4 floor voxels under the occluder are not lit.
            for x in 2..6 {
                for z in 2..6 {
                    assert!(!r.tags.has([x, 0, z], LIT), "[{x}, 0, {z}] is in the shadow");
                }
            }
        } else {
            assert_eq!(lit_set(&r.tags).len(), 64, "every floor voxel is lit");
        }
        for (c, bits) in r.tags.iter() {
            assert!(
                bits & LIT == 0 || bits & OCCUPIED != 0,
                "LIT voxel {c:?} holds no geometry: {}",
                voxel::describe(bits)
            );
            assert_eq!(bits & CAUSTIC, 0, "no dielectric, no caustic: {c:?}");
        }
        check_records(&format!("plane (occluder {occluder})"), &r);
    }
}

/// Form factor from a point at height h to the rectangle [0, a] x [0, b] whose corner is
/// below it (parallel planes).
fn corner_form_factor(a: f64, b: f64, h: f64) -> f64 {
    let (x, y) = (a / h, b / h);
    let sx = (1.0 + x * x).sqrt();
    let sy = (1.0 + y * y).sqrt();
    ((x / sx) * (y / sx).atan() + (y / sy) * (x / sy).atan()) / (2.0 * std::f64::consts::PI)
}

#[test]
fn injected_flux_is_emitted_power_times_form_factor_times_albedo() {
    let scene = plane_scene(false, 10.0);
    let g = build(&scene, test_settings());
    let flux = g.read_flux(ctx()).unwrap();
    let tags = g.read_tags(ctx()).unwrap();
    let power = scene.total_power() as f64;
    assert!((g.total_power as f64 - power).abs() < 1e-6 * power);
    // Channels: +x -x +y -y +z -z. The floor reflects upward, the emitter emits downward.
    let (mut floor_up, mut emit_down, mut other) = (0.0f64, 0.0f64, 0.0f64);
    for (i, f) in flux.iter().enumerate() {
        let c = voxel::coords(tags.dims, i);
        for (k, &v) in f.iter().enumerate() {
            match (c[1], k) {
                (0, 2) => floor_up += v as f64,
                (7, 3) => emit_down += v as f64,
                _ => other += v as f64,
            }
        }
    }
    let eye = g.views[0].eye;
    let h = eye.y as f64;
    let ff = 4.0 * corner_form_factor(1.0, 1.0, h);
    let want = 0.8 * ff * power;
    eprintln!(
        "floor reflects {floor_up:.6} W (want {want:.6} = 0.8 x F {ff:.5} x {power:.5}), \
         emitter {emit_down:.6} W, elsewhere {other:.3e} W"
    );
    assert!((floor_up - want).abs() < 2e-3 * want, "reflected flux {floor_up} vs {want}");
    assert!((emit_down - power).abs() < 1e-4 * power, "emitted {emit_down} vs {power}");
    assert!(other < 1e-6 * power, "flux in unexpected channels: {other}");
    let counters = g.read_counters(ctx()).unwrap();
    assert!(counters[Counter::LitTexels as usize] > 10_000);
    assert_eq!(counters[Counter::DielectricTexels as usize], 0);
}

// ---- caustics -----------------------------------------------------------------------------

#[test]
fn a_glass_slab_casts_caustic_voxels_on_the_plane_below() {
    let mut t = Vec::new();
    quad(Vec3::new(-1.0, 0.0, -1.0), Vec3::Z * 2.0, Vec3::X * 2.0, 0, &mut t);
    quad(Vec3::new(-0.1, 2.0, -0.1), Vec3::X * 0.2, Vec3::Z * 0.2, 1, &mut t);
    cuboid(Vec3::new(-0.4, 0.8, -0.4), Vec3::new(0.4, 1.05, 0.4), false, 2, &mut t);
    let scene = make_scene(t, vec![diffuse("floor", 0.8), emitter("light", 10.0), glass(1.5)], [8, 8, 8]);
    let g = build(&scene, test_settings());
    let r = read(&g);
    let counters = g.read_counters(ctx()).unwrap();
    eprintln!("counters {counters:?}");
    assert!(counters[Counter::DielectricTexels as usize] > 1000);
    assert!(counters[Counter::CausticDeposits as usize] > 1000);
    let caustic: Vec<[u32; 3]> = r.tags.iter().filter(|(_, b)| b & CAUSTIC != 0).map(|(c, _)| c).collect();
    eprintln!("CAUSTIC voxels: {caustic:?}");
    for c in &caustic {
        assert_eq!(c[1], 0, "caustic voxel {c:?} is not on the floor");
    }
    // Straight below the slab the floor is lit only through the glass.
    for x in 3..5 {
        for z in 3..5 {
            let bits = r.tags.get([x, 0, z]);
            assert!(
                bits & CAUSTIC != 0 && bits & LIT == 0,
                "[{x}, 0, {z}] below the slab: {}",
                voxel::describe(bits)
            );
        }
    }
    // The floor's corners see the light past the slab.
    for (x, z) in [(0, 0), (0, 7), (7, 0), (7, 7)] {
        let bits = r.tags.get([x, 0, z]);
        assert!(bits & LIT != 0 && bits & CAUSTIC == 0, "corner [{x}, 0, {z}]: {}", voxel::describe(bits));
    }
    // The slab's voxels are LIT (texels landed on the glass) but receive no diffuse flux.
    let flux = g.read_flux(ctx()).unwrap();
    let below: f32 = (3..5)
        .flat_map(|x| (3..5).map(move |z| (x, z)))
        .map(|(x, z)| flux[grid_index(&r.tags, [x, 0, z])][2])
        .sum();
    assert!(below > 0.0, "no caustic flux below the slab");
    check_records("glass slab", &r);
}

// ---- CPU pieces --------------------------------------------------------------------------------

#[test]
fn hemicube_form_factors_add_up_to_one() {
    for n in [8, 64, 256] {
        let s = rsm::form_factor_sum(n);
        assert!((s - 1.0).abs() < 2.0 / (n * n) as f64, "N = {n}: {s}");
    }
    // The faces tile the atlas tile without overlap.
    let n = 16;
    let mut used = vec![0u8; (3 * n * n) as usize];
    for f in 0..rsm::FACES_PER_VIEW {
        let [x, y, w, h] = rsm::face_viewport(0, f, n);
        for j in y..y + h {
            for i in x..x + w {
                used[(j * 3 * n + i) as usize] += 1;
            }
        }
    }
    assert!(used.iter().all(|&u| u == 1));
}

#[test]
fn normals_pack_to_15_bits_each() {
    let mut rng = gpu::sampling::Rng::new(3, 0, 1);
    for _ in 0..10_000 {
        let d = Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, rng.next_f32() - 0.5);
        if d.length() < 1e-3 {
            continue;
        }
        let d = d.normalize();
        let p = rsm::pack_normal(d);
        assert_eq!(p & !rsm::RSM_NORMAL_MASK, 0);
        let back = rsm::unpack_normal(p);
        assert!((back - d).length() < 1.5e-4, "{d:?} -> {back:?}");
    }
}

/// Normals whose packing lands exactly half-way between two 15-bit codes: `n = (a, 0, 1 - |a|)`
/// (and its y twin) with `l1 = 1` exactly, so `p = a` and `(a / 2 + 1 / 2) * 32767` is `k + 0.5`
/// in f32 with `k` even (where rounding half away from zero and half to even differ).
fn half_way_normals() -> Vec<Vec3> {
    let mut out = Vec::new();
    for k in (0..32767u32).step_by(2) {
        let u0 = ((k as f64 + 0.5) / 32767.0) as f32;
        for d in -4i32..=4 {
            let u = f32::from_bits((u0.to_bits() as i32 + d) as u32);
            let a = (u - 0.5) * 2.0;
            let z = 1.0 - a.abs();
            let exact = a * 0.5 + 0.5 == u && a.abs() + z == 1.0;
            if exact && u * 32767.0 == k as f32 + 0.5 {
                out.push(Vec3::new(a, 0.0, z));
                out.push(Vec3::new(0.0, a, z));
            }
        }
    }
    out
}

/// rsm_pack_normal on the GPU (test_rsm.wgsl) against rsm::pack_normal bit for bit, half-way
/// cases included (WGSL's `round` rounds half to even), and rsm_unpack_normal against
/// rsm::unpack_normal (to rounding: `normalize` differs).
#[test]
fn rsm_normal_packing_matches_wgsl() {
    let c = ctx();
    let half = half_way_normals();
    assert!(half.len() >= 100, "only {} half-way cases", half.len());
    let mut normals = half.clone();
    let mut rng = gpu::sampling::Rng::new(5, 0, 2);
    for _ in 0..20_000 {
        let d = Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, rng.next_f32() - 0.5);
        normals.push(d);
        normals.push(d.normalize_or_zero());
    }
    for k in 0..3 {
        for s in [1.0f32, -1.0] {
            let mut v = Vec3::ZERO;
            v[k] = s;
            normals.push(v);
        }
    }
    normals.extend([
        Vec3::ZERO,
        -Vec3::ZERO,
        Vec3::new(0.0, -0.0, -1.0),
        Vec3::new(-0.0, 0.0, -1.0),
        Vec3::ONE,
        -Vec3::ONE,
    ]);
    let n = normals.len();
    let bits: Vec<u32> = (0..n as u32)
        .map(|i| match i {
            0 => 0,
            1 => rsm::RSM_NORMAL_MASK,
            _ => rng.next_u32() & rsm::RSM_NORMAL_MASK,
        })
        .collect();
    let input: Vec<[f32; 4]> = normals.iter().map(|v| [v.x, v.y, v.z, 0.0]).collect();
    let normals_in = gpu::storage_buffer(c, "normals_in", &input).unwrap();
    let bits_in = gpu::storage_buffer(c, "bits_in", &bits).unwrap();
    let packed_out = gpu::storage_buffer_zeroed(c, "packed_out", 4 * n as u64).unwrap();
    let unpacked_out = gpu::storage_buffer_zeroed(c, "unpacked_out", 16 * n as u64).unwrap();
    let pipeline = gpu::shader::compute_pipeline(c, "test_rsm", "rsm_normals").unwrap();
    let bind_group = gpu::testing::bind_buffers(
        c,
        &pipeline,
        0,
        "test_rsm",
        &[(0, &normals_in), (1, &bits_in), (2, &packed_out), (3, &unpacked_out)],
    );
    gpu::testing::run_kernel(c, &pipeline, "test_rsm", &[&bind_group], [(n as u32).div_ceil(64), 1, 1]);
    let packed: Vec<u32> = gpu::read_buffer(c, &packed_out, ..).unwrap();
    let unpacked: Vec<[f32; 4]> = gpu::read_buffer(c, &unpacked_out, ..).unwrap();
    let mut bad = Vec::new();
    for (i, v) in normals.iter().enumerate() {
        let want = rsm::pack_normal(*v);
        if packed[i] != want {
            let split = |b: u32| (b & 32767, b >> 15);
            bad.push(format!("{v:?}: WGSL {:?}, Rust {:?}", split(packed[i]), split(want)));
        }
        let back = rsm::unpack_normal(bits[i]);
        let got = Vec3::from_slice(&unpacked[i][..3]);
        assert!(
            (got - back).abs().max_element() <= 1e-6,
            "unpack {:#x}: WGSL {got:?}, Rust {back:?}",
            bits[i]
        );
    }
    assert!(
        bad.is_empty(),
        "{} of {n} packed differently ({} half-way cases), first: {:#?}",
        bad.len(),
        half.len(),
        &bad[..bad.len().min(6)]
    );
}

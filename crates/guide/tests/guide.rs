//! The guide passes after voxelization (`guide::{rsm, inject, volume, cone, build}`) on
//! analytic set-ups: LIT voxels of a plane under an emitter and the shadow of an occluder, the
//! flux a floor reflects against the point-to-square form factor, caustics under a glass
//! slab, the brightest bin of a voxel that sees an emitter and the same bin behind an
//! occluder, the mip chain against its CPU twin, the GPU quantise-and-pack against
//! `record::quantize_bins`, records without NaN/Inf on hard cases, both shipped scenes, and
//! the layouts of the structs shared with WGSL.
//!
//! lavapipe is required: without an adapter every GPU test fails (it does not skip).

use std::sync::{Arc, Mutex, OnceLock};

use glam::Vec3;
use gpu::layout::shader_struct_layout;
use gpu::testing::{ctx, lock};
use guide::build::{Guide, GuideBuilder, GuideSettings, PassTiming, SceneBuffers};
use guide::cone::{self, ConeParams};
use guide::inject::{self, Counter, EmitterTri, InjectParams};
use guide::rsm::{self, RsmFace};
use guide::volume::{self, LevelInfo, VolumeCell, VolumeParams};
use guide::{GpuVoxelizer, VoxelizeSettings};
use record::{Curve, IrradianceRecord, bin_bounds, dir_to_bin, quantize_bins};
use scene::{Aabb, MaterialKind, Scene};
use tracer::Bvh;
use tracer::gpu_scene::{GpuScene, SceneData};
use voxel::{CAUSTIC, LIT, OCCUPIED, VoxelGrid, VoxelTags};

mod common;
use common::{cuboid, diffuse, emitter, glass, make_scene, quad, shipped};

// ---- running the guide --------------------------------------------------------------------

fn voxelizer() -> &'static GpuVoxelizer {
    static V: OnceLock<GpuVoxelizer> = OnceLock::new();
    V.get_or_init(|| {
        GpuVoxelizer::new(ctx(), VoxelizeSettings::default()).unwrap_or_else(|e| panic!("voxelizer: {e}"))
    })
}

/// One builder per distinct settings, shared by the tests of this binary.
type BuilderCache = Mutex<Vec<(GuideSettings, Arc<GuideBuilder>)>>;

fn builder(settings: GuideSettings) -> Arc<GuideBuilder> {
    static CACHE: OnceLock<BuilderCache> = OnceLock::new();
    let cache = CACHE.get_or_init(Default::default);
    if let Some((_, b)) = cache.lock().unwrap().iter().find(|(s, _)| *s == settings) {
        return b.clone();
    }
    let b = Arc::new(GuideBuilder::new(ctx(), settings).unwrap_or_else(|e| panic!("guide builder: {e}")));
    cache.lock().unwrap().push((settings, b.clone()));
    b
}

fn test_settings() -> GuideSettings {
    GuideSettings { keep_radiance: true, ..GuideSettings::default() }
}

/// Uploads the scene with the tracer's BVH, voxelizes it on the GPU and builds the guide.
fn build_on(scene: &Scene, grid: &VoxelGrid, settings: GuideSettings) -> Guide {
    let _guard = lock();
    let c = ctx();
    let bvh = Bvh::build(&scene.triangles);
    let data = SceneData::new(scene, &bvh);
    let gs = GpuScene::upload(c, &data).unwrap_or_else(|e| panic!("upload: {e}"));
    let (tags, _) = voxelizer().run_scene(c, grid, scene).unwrap_or_else(|e| panic!("voxelize: {e}"));
    builder(settings)
        .build(c, scene, SceneBuffers::of(&gs), grid, tags)
        .unwrap_or_else(|e| panic!("build_guide: {e}"))
}

fn build(scene: &Scene, settings: GuideSettings) -> Guide {
    let grid = VoxelGrid::for_scene(scene).unwrap();
    build_on(scene, &grid, settings)
}

struct Readback {
    tags: VoxelTags,
    records: Vec<IrradianceRecord>,
    radiance: Vec<[f32; 128]>,
}

fn read(g: &Guide) -> Readback {
    let c = ctx();
    Readback {
        tags: g.read_tags(c).unwrap(),
        records: g.read_irradiance_records(c).unwrap(),
        radiance: g.read_bin_radiance(c).unwrap().expect("keep_radiance"),
    }
}

/// No NaN / Inf / negative bin, records of untagged voxels empty, and every record exactly
/// what `record::quantize_bins` makes of its bins (the GPU quantiser is the record crate's).
fn check_records(what: &str, r: &Readback) {
    for (i, bins) in r.radiance.iter().enumerate() {
        let c = voxel::coords(r.tags.dims, i);
        for (b, &x) in bins.iter().enumerate() {
            assert!(x.is_finite() && x >= 0.0, "{what}: voxel {c:?} bin {b} has radiance {x}");
        }
        if r.tags.bits[i] == 0 {
            assert!(r.records[i].is_empty(), "{what}: empty voxel {c:?} has a record");
        }
        assert_eq!(
            r.records[i],
            quantize_bins(bins, Curve::DEFAULT),
            "{what}: voxel {c:?}: GPU record differs from record::quantize_bins of its bins"
        );
    }
}

fn argmax(bins: &[f32; 128]) -> usize {
    (0..128).max_by(|&a, &b| bins[a].total_cmp(&bins[b])).unwrap()
}

fn voxel_center(grid: &VoxelGrid, c: [u32; 3]) -> Vec3 {
    // As the GPU computes it.
    grid.bounds.min + (Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32) + 0.5) * grid.voxel_size()
}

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

fn grid_index(tags: &VoxelTags, c: [u32; 3]) -> usize {
    voxel::linear_index(tags.dims, c)
}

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

// ---- shipped scenes ------------------------------------------------------------------------

fn shipped_scene(name: &str, dims: [u32; 3]) {
    let scene = shipped(name);
    assert_eq!(scene.settings.voxel_dims, dims);
    let t = std::time::Instant::now();
    let g = build(&scene, GuideSettings::default());
    let wall = t.elapsed().as_secs_f64() * 1e3;
    let tags = g.read_tags(ctx()).unwrap();
    let records = g.read_irradiance_records(ctx()).unwrap();
    let counters = g.read_counters(ctx()).unwrap();
    let times: Vec<String> = g.timings.iter().map(|p| format!("{} {:?} ms", p.name, p.ms)).collect();
    eprintln!(
        "{name} ({} triangles, dims {dims:?}) on {}: {} groups, {} views, {} cones; {}; \
         GPU total {:.2} ms, wall {wall:.0} ms (incl. upload + voxelize); tags O {} L {} P {} C {}; \
         counters {counters:?}",
        scene.triangles.len(),
        ctx().info.name,
        g.groups.len(),
        g.views.len(),
        g.cone_count,
        times.join(", "),
        g.total_ms,
        tags.count_with(OCCUPIED),
        tags.count_with(voxel::EMITTER),
        tags.count_with(LIT),
        tags.count_with(CAUSTIC),
    );
    assert_eq!(records.len(), tags.bits.len());
    let empty_occupied = records.iter().zip(&tags.bits).filter(|(r, b)| **b != 0 && r.is_empty()).count();
    eprintln!(
        "{name}: {empty_occupied} of {} tagged voxels have an empty record",
        tags.bits.iter().filter(|&&b| b != 0).count()
    );
    let mut non_empty = 0;
    for (i, (r, &bits)) in records.iter().zip(&tags.bits).enumerate() {
        if bits == 0 {
            assert!(r.is_empty(), "{name}: empty voxel {i} has a record");
        }
        if bits & LIT != 0 && !r.is_empty() {
            non_empty += 1;
        }
    }
    assert!(tags.count_with(LIT) > 0);
    assert!(
        non_empty * 10 >= tags.count_with(LIT) * 9,
        "{name}: only {non_empty} of {} LIT voxels have a record",
        tags.count_with(LIT)
    );
    let names: Vec<&str> = g.timings.iter().map(|t| t.name).collect();
    let mut want = vec!["rsm", "inject", "caustics", "volume", "mip", "cone"];
    if scene.materials.iter().any(|m| m.kind == MaterialKind::Dielectric) {
        want.insert(0, "opacity");
    }
    assert_eq!(names, want);
}

/// Whatever clock is asked for, the guide's cost is measured: the total is positive and a pass
/// timed by the wall clock never reads 0. Forcing timestamps on lavapipe makes the timer fall
/// back (bare compute-pass timestamps cannot be trusted there); before, every pass then read
/// 0 ms and callers that summed the passes counted the guide as free.
#[test]
fn guide_cost_is_never_zero() {
    let scene = shipped("cornell-wall");
    for timing in [PassTiming::Auto, PassTiming::Timestamps, PassTiming::WallClock] {
        let g = build(&scene, GuideSettings { pass_timing: timing, ..GuideSettings::default() });
        assert!(g.total_ms > 0.0, "{timing:?}: total {} ms", g.total_ms);
        for p in &g.timings {
            match p.ms {
                Some(ms) => assert!(
                    ms > 0.0 || p.source == gpu::TimingSource::Timestamps,
                    "{timing:?}: {} read {ms} ms by the wall clock",
                    p.name
                ),
                None => assert_eq!(g.timing_source, gpu::TimingSource::WallClock, "{timing:?}: {}", p.name),
            }
        }
    }
}

#[test]
fn cornell_wall_builds_a_guide() {
    shipped_scene("cornell-wall", [13, 18, 13]);
}

#[test]
fn underwater_builds_a_guide_with_caustics() {
    shipped_scene("underwater", [11, 11, 11]);
}

#[test]
fn a_scene_without_emitters_gives_empty_records() {
    let mut t = Vec::new();
    quad(Vec3::new(-1.0, 0.0, -1.0), Vec3::Z * 2.0, Vec3::X * 2.0, 0, &mut t);
    cuboid(Vec3::new(-0.2, 0.0, -0.2), Vec3::new(0.2, 0.5, 0.2), false, 0, &mut t);
    let scene = make_scene(t, vec![diffuse("white", 0.5)], [6, 4, 6]);
    let g = build(&scene, test_settings());
    assert!(g.views.is_empty() && g.groups.is_empty());
    assert_eq!(g.total_power, 0.0);
    let r = read(&g);
    check_records("no emitter", &r);
    assert!(r.records.iter().all(|r| r.is_empty()));
    assert_eq!(r.tags.count_with(LIT), 0);
}

#[test]
fn the_rsm_cap_keeps_the_most_powerful_emitter() {
    // Two lights; with max_rsm = 1 only the brighter one casts LIT voxels, the other still
    // shines in the records.
    let mut t = Vec::new();
    quad(Vec3::new(-2.0, 0.0, -1.0), Vec3::Z * 2.0, Vec3::X * 4.0, 0, &mut t);
    quad(Vec3::new(-1.6, 1.0, -0.1), Vec3::X * 0.2, Vec3::Z * 0.2, 1, &mut t);
    quad(Vec3::new(1.4, 1.0, -0.1), Vec3::X * 0.2, Vec3::Z * 0.2, 2, &mut t);
    // A wall between them, so each light reaches only its own half of the floor.
    cuboid(Vec3::new(-0.05, 0.0, -1.0), Vec3::new(0.05, 1.0, 1.0), false, 0, &mut t);
    let scene =
        make_scene(t, vec![diffuse("white", 0.5), emitter("dim", 5.0), emitter("bright", 50.0)], [16, 4, 8]);
    let g = build(&scene, GuideSettings { max_rsm: 1, ..test_settings() });
    assert_eq!(g.groups.len(), 2);
    assert_eq!(g.views.len(), 1);
    assert!(g.views[0].eye.x > 0.0, "the bright light at x = 1.5 gets the RSM");
    let r = read(&g);
    check_records("rsm cap", &r);
    let lit_x: Vec<u32> = r.tags.iter().filter(|(_, b)| b & LIT != 0).map(|(c, _)| c[0]).collect();
    assert!(!lit_x.is_empty() && lit_x.iter().all(|&x| x >= 8), "{lit_x:?}");
    // The dim light's floor voxel still sees it.
    let grid = VoxelGrid::for_scene(&scene).unwrap();
    let c = grid.voxel_of(Vec3::new(-1.5, 0.0, 0.0)).unwrap();
    let bins = r.radiance[grid_index(&r.tags, c)];
    assert!(bins[argmax(&bins)] > 0.0, "the dim light is missing from {c:?}");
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
fn emitter_groups_of_the_shipped_scenes() {
    let cornell = shipped("cornell-wall");
    let g = rsm::emitter_groups(&cornell);
    assert_eq!(g.len(), 1, "the Cornell light is one quad");
    assert_eq!(g[0].triangles.len(), cornell.emitters.len());
    assert!((g[0].normal - -Vec3::Y).length() < 1e-5);
    let total: f32 = g.iter().map(|g| g.power()).sum();
    assert!((total - cornell.total_power()).abs() < 1e-4 * total);

    let water = shipped("underwater");
    let g = rsm::emitter_groups(&water);
    assert_eq!(g.len(), 2, "sun and sky");
    let views = rsm::select_views(&g, 1, 1e-3);
    assert_eq!(views.len(), 1);
    assert_eq!(views[0].group, 0, "the cap keeps the most powerful");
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

#[test]
fn settings_are_validated() {
    for bad in [
        GuideSettings { rsm_resolution: 255, ..Default::default() },
        GuideSettings { cones_per_bin: 0, ..Default::default() },
        GuideSettings { max_mip_levels: 0, ..Default::default() },
        GuideSettings { max_rsm: 65, ..Default::default() },
    ] {
        assert!(matches!(bad.validate(), Err(gpu::GpuError::InvalidSetting(_))));
    }
    GuideSettings::default().validate().unwrap();
}

// ---- layouts ---------------------------------------------------------------------------------

#[test]
fn guide_structs_match_wgsl() {
    gpu::assert_wgsl_layout!(
        shader_struct_layout("rsm", "RsmFace"),
        RsmFace { eye, near, right, y_scale, up, y_offset, forward, texel, normal, flux_norm, power, view }
    );
    gpu::assert_wgsl_layout!(
        shader_struct_layout("inject", "InjectParams"),
        InjectParams {
            grid_min,
            flux_scale,
            inv_voxel_size,
            emitter_tri_count,
            dims,
            max_bounces,
            atlas_size,
            tile,
            view_count
        }
    );
    gpu::assert_wgsl_layout!(
        shader_struct_layout("inject", "EmitterTri"),
        EmitterTri { p0, samples_side, p1, two_sided, p2, sample_flux }
    );
    gpu::assert_wgsl_layout!(
        shader_struct_layout("volume", "VolumeParams"),
        VolumeParams { src_dims, src_offset, dst_dims, dst_offset, face_area, inv_flux_scale }
    );
    gpu::assert_wgsl_layout!(shader_struct_layout("volume", "Cell"), VolumeCell { lp, ln, ap, an });
    gpu::assert_wgsl_layout!(shader_struct_layout("cone", "Cell"), VolumeCell { lp, ln, ap, an });
    gpu::assert_wgsl_layout!(shader_struct_layout("cone", "LevelInfo"), LevelInfo { dims, offset });
    gpu::assert_wgsl_layout!(
        shader_struct_layout("cone", "ConeParams"),
        ConeParams {
            grid_min,
            voxel_count,
            voxel_size,
            s_ref,
            inv_voxel_size,
            max_lod,
            dims,
            curve,
            level_count,
            keep_radiance,
            max_steps,
            _pad
        }
    );
    assert_eq!(
        std::mem::size_of::<tracer::GpuTriangle>() as u64,
        guide::build::GPU_TRIANGLE_BYTES,
        "SceneBuffers::triangle_count divides by the tracer's triangle size"
    );
    gpu::assert_wgsl_layout!(shader_struct_layout("cone", "IrradianceRecord"), IrradianceRecord { words });
}

#[test]
fn no_light_leaks_through_a_closed_wall() {
    // A closed box [-1, 1]^3 split by a 2 cm wall at x = 0 (13 voxels across: the wall is in
    // the middle of voxel column 6), the light in the right half.
    let mut t = Vec::new();
    cuboid(Vec3::splat(-1.0), Vec3::splat(1.0), true, 0, &mut t);
    cuboid(Vec3::new(-0.01, -1.0, -1.0), Vec3::new(0.01, 1.0, 1.0), false, 0, &mut t);
    quad(Vec3::new(0.3, 0.999, -0.2), Vec3::X * 0.4, Vec3::Z * 0.4, 1, &mut t);
    let scene = make_scene(t, vec![diffuse("white", 0.75), emitter("light", 18.0)], [13, 13, 13]);
    let g = build(&scene, test_settings());
    let r = read(&g);
    check_records("split box", &r);
    let (mut left, mut right) = ((0.0f32, [0u32; 3], 0usize), 0.0f32);
    for (i, bins) in r.radiance.iter().enumerate() {
        let c = voxel::coords(r.tags.dims, i);
        let b = argmax(bins);
        if c[0] < 6 && bins[b] > left.0 {
            left = (bins[b], c, b);
        }
        if c[0] > 6 {
            right = right.max(bins[b]);
        }
        if c[0] < 6 {
            assert_eq!(r.tags.get(c) & LIT, 0, "{c:?} is lit through the wall");
        }
    }
    eprintln!(
        "brightest bin in the dark half: {} (voxel {:?}, bin {}); in the lit half: {right}",
        left.0, left.1, left.2
    );
    assert!(right > 1.0);
    assert!(
        left.0 < 5e-3 * right,
        "light leaks through the wall: {} at voxel {:?} bin {} (lit half: {right})",
        left.0,
        left.1,
        left.2
    );
}

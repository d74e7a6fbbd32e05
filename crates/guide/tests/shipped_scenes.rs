//! The guide on the shipped scenes: both build with valid records (caustics under the water),
//! the guide's cost is never zero, a scene without emitters gives empty records, the RSM cap
//! keeps the most powerful emitter, and the emitter groups.
//!
//! lavapipe is required: without an adapter every GPU test fails (it does not skip).

mod common;

use common::build::*;
use common::{cuboid, diffuse, emitter, make_scene, quad, shipped};
use glam::Vec3;
use gpu::testing::ctx;
use guide::build::{GuideSettings, PassTiming};
use guide::rsm::{self};
use scene::MaterialKind;
use voxel::{CAUSTIC, LIT, OCCUPIED, VoxelGrid};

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

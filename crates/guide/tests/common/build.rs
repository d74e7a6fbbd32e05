//! Running the guide in tests: the builders compiled once per test binary (the voxelizer, at its
//! default settings, is `voxel_oracle`'s), a build on a scene's grid, its readback and the
//! checks every record must pass.

use std::sync::{Arc, Mutex, OnceLock};

use glam::Vec3;
use gpu::testing::{ctx, lock};
use guide::Precision;
use guide::build::{Guide, GuideBuilder, GuideSettings, SceneBuffers};
use guide::voxelize::DEFAULT_SUPERSAMPLE;
use record::{Curve, IrradianceRecord, quantize_bins};
use scene::Scene;
use tracer::Bvh;
use tracer::gpu_scene::{GpuScene, SceneData};
use voxel::{VoxelGrid, VoxelTags};

use super::voxel_oracle::voxelizer;

// ---- running the guide --------------------------------------------------------------------

/// One builder per distinct settings, shared by the tests of this binary.
type BuilderCache = Mutex<Vec<(GuideSettings, Arc<GuideBuilder>)>>;

pub fn builder(settings: GuideSettings) -> Arc<GuideBuilder> {
    static CACHE: OnceLock<BuilderCache> = OnceLock::new();
    let cache = CACHE.get_or_init(Default::default);
    if let Some((_, b)) = cache.lock().unwrap().iter().find(|(s, _)| *s == settings) {
        return b.clone();
    }
    let b = Arc::new(GuideBuilder::new(ctx(), settings).unwrap_or_else(|e| panic!("guide builder: {e}")));
    cache.lock().unwrap().push((settings, b.clone()));
    b
}

pub fn test_settings() -> GuideSettings {
    GuideSettings { keep_radiance: true, ..GuideSettings::default() }
}

/// Uploads the scene with the tracer's BVH, voxelizes it on the GPU and builds the guide.
pub fn build_on(scene: &Scene, grid: &VoxelGrid, settings: GuideSettings) -> Guide {
    let _guard = lock();
    let c = ctx();
    let bvh = Bvh::build(&scene.triangles);
    let data = SceneData::new(scene, &bvh);
    let gs = GpuScene::upload(c, &data).unwrap_or_else(|e| panic!("upload: {e}"));
    let (tags, _) = voxelizer(DEFAULT_SUPERSAMPLE, Precision::Auto)
        .run_scene(c, grid, scene)
        .unwrap_or_else(|e| panic!("voxelize: {e}"));
    builder(settings)
        .build(c, scene, SceneBuffers::of(&gs), grid, tags)
        .unwrap_or_else(|e| panic!("build_guide: {e}"))
}

pub fn build(scene: &Scene, settings: GuideSettings) -> Guide {
    let grid = VoxelGrid::for_scene(scene).unwrap();
    build_on(scene, &grid, settings)
}

pub struct Readback {
    pub tags: VoxelTags,
    pub records: Vec<IrradianceRecord>,
    pub radiance: Vec<[f32; 128]>,
}

pub fn read(g: &Guide) -> Readback {
    let c = ctx();
    Readback {
        tags: g.read_tags(c).unwrap(),
        records: g.read_irradiance_records(c).unwrap(),
        radiance: g.read_bin_radiance(c).unwrap().expect("keep_radiance"),
    }
}

/// No NaN / Inf / negative bin, records of untagged voxels empty, and every record exactly
/// what `record::quantize_bins` makes of its bins (the GPU quantiser is the record crate's).
pub fn check_records(what: &str, r: &Readback) {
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

pub fn argmax(bins: &[f32; 128]) -> usize {
    (0..128).max_by(|&a, &b| bins[a].total_cmp(&bins[b])).unwrap()
}

pub fn voxel_center(grid: &VoxelGrid, c: [u32; 3]) -> Vec3 {
    // As the GPU computes it.
    grid.bounds.min + (Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32) + 0.5) * grid.voxel_size()
}

pub fn grid_index(tags: &VoxelTags, c: [u32; 3]) -> usize {
    voxel::linear_index(tags.dims, c)
}

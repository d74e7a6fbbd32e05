//! Opacity (ARCHITECTURE.md § 3.2): in a scene with dielectrics, a second run of the
//! voxelizer ([`crate::voxelize`], `shaders/voxelize.wgsl`) over the non-dielectric triangles
//! only, into its own tags, which the volume reads as opacity: glass and water pass about
//! 96 % of the light, so the guide looks through them (refraction's bending is ignored).
//! Without a dielectric the main tags serve as opacity and this pass does not run.

use gpu::timer::{PassTime, TimingSource};
use gpu::{GpuContext, GpuError};
use scene::{MaterialKind, Scene};
use voxel::VoxelGrid;

use crate::voxelize::{GpuTags, GpuVoxelizer, VoxelizeSettings, VoxelizeStats};

/// The opacity voxelizer (default settings), compiled once per device.
pub struct Opacity {
    voxelizer: GpuVoxelizer,
}

/// The opacity tags of one build and what the run measured.
pub struct OpacityTags {
    pub tags: GpuTags,
    stats: VoxelizeStats,
    wall_ms: f64,
}

impl Opacity {
    pub fn new(ctx: &GpuContext) -> Result<Self, GpuError> {
        Ok(Opacity { voxelizer: GpuVoxelizer::new(ctx, VoxelizeSettings::default())? })
    }

    /// The non-dielectric triangles' tags, or `None` in a scene without dielectrics.
    pub fn run(
        &self,
        ctx: &GpuContext,
        scene: &Scene,
        grid: &VoxelGrid,
    ) -> Result<Option<OpacityTags>, GpuError> {
        if !scene.has_dielectric() {
            return Ok(None);
        }
        let start = std::time::Instant::now();
        let solid = scene
            .triangles
            .iter()
            .filter(|t| scene.materials[t.material as usize].kind != MaterialKind::Dielectric);
        let (tags, stats) = self.voxelizer.run(ctx, grid, solid.map(|t| (t.p, scene.is_emissive(t))))?;
        Ok(Some(OpacityTags { tags, stats, wall_ms: start.elapsed().as_secs_f64() * 1e3 }))
    }
}

impl OpacityTags {
    /// The pass's time (`"opacity"`): its render pass's timestamps when the build's other
    /// passes were timed by timestamps (`source`) and they exist, else the run's wall clock.
    pub fn time(&self, source: TimingSource) -> PassTime {
        let (ms, source) = match (source, self.stats.pass_ms()) {
            (TimingSource::Timestamps, Some(ms)) => (ms, TimingSource::Timestamps),
            _ => (self.wall_ms, TimingSource::WallClock),
        };
        PassTime { name: "opacity", ms: Some(ms), source }
    }
}

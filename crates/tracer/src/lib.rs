//! The path tracer's CPU side. For now only the [`bvh`] module: a binned-SAH BVH over the
//! scene's triangles, its flattened GPU layout, and a CPU traversal that is the Rust twin of
//! the WGSL traversal.
pub mod bvh;

pub use bvh::{
    BuildOptions, Bvh, BvhNode, BvhStats, GpuTriangle, Hit, MAX_DEPTH, Ray, STACK_SIZE, diff_of_products,
    intersect_triangle, sah_cost, slab,
};

pub mod emitters;
pub mod error;
pub mod gpu_scene;
pub mod materials;
pub mod render;

pub use error::TracerError;
pub use render::{
    Accumulation, FrameStats, Guiding, RenderSettings, Renderer, UploadedGuide, record_totals_cpu,
};

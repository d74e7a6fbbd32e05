//! The path tracer: the [`bvh`] (binned-SAH build over the scene's triangles, its flat GPU
//! layout, and the CPU traversal that is the Rust twin of `bvh.wgsl`), the scene upload
//! ([`gpu_scene`]: triangles, normals, materials and the emitter alias table), the Rust
//! twins of `emitters.wgsl` ([`emitters`]) and `materials.wgsl`'s dielectric ([`materials`]),
//! and the [`Renderer`] ([`render`]): the `pathtrace.wgsl` kernel's dispatch over tiles, the
//! accumulation, and the guide records and totals it binds when given them ([`Guiding`];
//! [`record_totals_cpu`] is the CPU twin of the totals), with the learning guide's training
//! buffer ([`training`]) when it learns.
//! The guide itself is built by the `guide` crate, above this one.
pub mod bvh;

pub use bvh::{
    BuildOptions, Bvh, BvhNode, BvhStats, GpuTriangle, Hit, MAX_DEPTH, Ray, STACK_SIZE, diff_of_products,
    intersect_triangle, sah_cost, slab,
};

pub mod emitters;
pub mod error;
pub mod gpu_scene;
pub mod kernels;
pub mod materials;
pub mod render;
pub mod training;

pub use error::TracerError;
pub use render::{
    Accumulation, FrameStats, Guiding, Learning, PixelSampler, RenderSettings, Renderer, TileStats,
    UploadedGuide, record_totals_cpu,
};

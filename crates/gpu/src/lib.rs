//! GPU layer of voxguide: the wgpu context (adapter choice, optional
//! features, the adapter's own limits, errors instead of panics), buffer
//! upload and readback ([`buffers`]), GPU timing, and the WGSL infrastructure: `#import`
//! composition of `shaders/*.wgsl`, naga validation with file context, and
//! naga-reflected struct layouts for checking `#[repr(C)]` twins.
//!
//! Also the Rust twins of `rng.wgsl` / `sampling.wgsl` ([`sampling`]) and the chi-square
//! statistics of the sampler tests ([`stats`]). With the `testing` feature, `testing` is the
//! shared harness of the GPU tests and the test kernels `shaders/tests/*.wgsl` are embedded. The guide passes live in the `guide` crate,
//! above `tracer`.

pub mod buffers;
pub mod context;
pub mod error;
pub mod layout;
pub mod sampling;
pub mod shader;
pub mod stats;
#[cfg(feature = "testing")]
pub mod testing;
pub mod timer;

pub use buffers::{read_buffer, storage_buffer, storage_buffer_zeroed, uniform_buffer};
pub use context::{AdapterSummary, GpuContext, OPTIONAL_FEATURES};
pub use error::GpuError;
pub use shader::ShaderError;
pub use timer::{GpuTimer, GpuTimings, PassTime, TimingSource, time_submission};

// Re-exported so dependants use exactly the versions this crate was built with.
pub use bytemuck;
pub use naga;
pub use wgpu;

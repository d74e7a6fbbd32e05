//! The tracer's errors: the GPU layer's, plus settings that make no image.

#[derive(Debug, thiserror::Error)]
pub enum TracerError {
    #[error(transparent)]
    Gpu(#[from] gpu::GpuError),
    #[error("bad render settings: {0}")]
    Settings(String),
}

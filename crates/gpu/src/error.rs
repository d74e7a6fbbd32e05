//! Errors of the GPU layer. Each renders as one actionable line (shader
//! errors add naga's excerpt below their first line), so a binary can print
//! `error: {e}` and exit non-zero instead of panicking.

use crate::shader::ShaderError;

/// Anything that can go wrong while opening the GPU or running work on it.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no GPU adapter found (backends tried: {backends}); install Mesa's lavapipe \
         (Debian package mesa-vulkan-drivers) or set VOXGUIDE_ADAPTER / WGPU_BACKEND"
    )]
    NoAdapter { backends: String },

    #[error(
        "no GPU adapter name contains VOXGUIDE_ADAPTER={wanted:?} (case-insensitive); \
         available: {available}"
    )]
    NoMatchingAdapter { wanted: String, available: String },

    #[error("could not open a device on adapter {adapter:?}: {message}")]
    RequestDevice { adapter: String, message: String },

    #[error(
        "{what} needs {bytes} bytes, more than this adapter's {limit_name} of {limit} bytes \
         ({adapter}); use a smaller scene / grid or a GPU with larger limits"
    )]
    BufferTooLarge { what: String, bytes: u64, limit_name: &'static str, limit: u64, adapter: String },

    #[error("{what} is not supported by adapter {adapter:?}: {why}")]
    Unsupported { what: String, why: String, adapter: String },

    #[error("invalid setting: {0}")]
    InvalidSetting(String),

    #[error("GPU validation error: {0}")]
    Validation(String),

    #[error("GPU out of memory: {0}")]
    OutOfMemory(String),

    #[error("GPU internal error: {0}")]
    Internal(String),

    /// A kernel ended before its work was done without an error from the driver (lavapipe
    /// ends every loop of a SIMD group after 65,535 iterations of all its loops together).
    #[error("a GPU kernel stopped early: {0}")]
    StoppedEarly(String),

    #[error("waiting for the GPU failed: {0}")]
    Poll(String),

    #[error("reading a buffer back from the GPU failed: {0}")]
    Readback(String),

    #[error("{0}")]
    Shader(#[from] ShaderError),
}

impl GpuError {
    /// Converts a wgpu error (from an error scope or the uncaptured-error
    /// handler) into a one-line [`GpuError`].
    pub fn from_wgpu(error: &wgpu::Error) -> Self {
        match error {
            wgpu::Error::OutOfMemory { .. } => GpuError::OutOfMemory(one_line(&error.to_string())),
            wgpu::Error::Validation { description, .. } => GpuError::Validation(one_line(description)),
            wgpu::Error::Internal { description, .. } => GpuError::Internal(one_line(description)),
        }
    }
}

/// wgpu's descriptions span several lines ("Caused by: ..."); joins them.
pub(crate) fn one_line(text: &str) -> String {
    text.lines().map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join(" | ")
}

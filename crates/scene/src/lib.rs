//! glTF 2.0 to a flat, validated [`Scene`]: world-space triangles, one material each, the
//! emitter list, the camera and the per-scene settings. The material encoding it reads is in
//! the README; anything it cannot model is reported by name rather than silently dropped.
mod error;
mod load;
mod material;
mod settings;
mod types;

pub use error::{LoadError, Problem};
pub use load::{LoadOptions, load, load_bytes};
pub use types::*;
pub mod builtin;
pub mod write;

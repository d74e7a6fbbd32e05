//! glTF 2.0 to a flat, validated [`Scene`].
mod types;
pub use types::*;

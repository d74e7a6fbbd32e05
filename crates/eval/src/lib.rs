//! Evaluation: image files, and (from the reproduce issue on) metrics, references, the
//! experiment runner and plots.
pub mod image;

pub use image::{ImageError, RgbImage, read_exr, write_exr, write_png_preview};

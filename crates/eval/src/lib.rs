//! Evaluation: image files, error metrics, references and their checkpoints, per-frame CSV,
//! the run summary, plots, error maps and the Markdown report that `cargo xtask reproduce`
//! writes under `results/`.
//!
//! Data flows one way: frames -> [`metrics`] -> [`csv::FrameRow`]s (CSV files) ->
//! [`summary::Summary`] (`summary.json`) -> [`report`] and [`plots`], so every number shown
//! can be traced back to a CSV row.
//!
//! A run has up to three modes ([`Mode`]: unguided, vct, learn) and compares each
//! [`summary::Pair`] of them that ran; a run with two (the committed ones: unguided and
//! `guided`, read as vct) gives the vct/unguided comparison only.
pub mod csv;
pub mod errormap;
pub mod image;
pub mod interval;
pub mod metrics;
pub mod plots;
pub mod reference;
pub mod report;
pub mod summary;

pub use crate::csv::{FrameRow, Mode};
pub use image::{ImageError, RgbImage, read_exr, write_exr, write_png_preview};
pub use metrics::{
    ErrorMetric, Metrics, compare, compare_images, compare_images_with, efficiency, efficiency_ratio, flip,
    flip_frame,
};
pub use reference::{ReferenceMeta, ReferenceSums, StaleReference};
pub use summary::{Pair, RunMeta, Summary};

//! The irradiance record of voxguide: per voxel, 16 azimuth x 8 polar
//! direction bins of 4 bits each (64 bytes), built by the GPU guide passes
//! and read by the path tracer to guide its sampling.
//!
//! - [`bins`]: the bin layout (pole at world +Z, equal solid angle `pi / 32`
//!   per bin), direction <-> bin, uniform sampling inside a bin.
//! - [`pack`]: [`IrradianceRecord`], 128 nibbles in 16 words.
//! - [`quantize`]: radiance -> level curves and level -> weight; the default
//!   curve ([`Curve::Log`], one level per octave) was chosen by measurement.
//! - [`mask`]: which bins can hold directions above a shading normal (exact).
//! - [`sample`]: the guide's sampler and its exact pdf, the defensive mixture.
//! - [`measure`]: variance factors by quadrature (for choosing curves).
//! - [`lookup`]: the learning guide's filtered lookup, which voxel's record guides a vertex.
//!
//! Everything here has a WGSL twin in `shaders/record.wgsl` (functions
//! prefixed `record_`), tested bit for bit (integers) or to 1e-6 (floats) on
//! the GPU in `crates/gpu/tests/record.rs`. The rule the design rests on holds here:
//! the record may be arbitrarily approximate, the pdf is exact for the
//! procedure that draws the sample.

pub mod bins;
pub mod lookup;
pub mod mask;
pub mod measure;
pub mod pack;
pub mod quantize;
pub mod sample;

pub use bins::{
    AZIMUTH_BINS, BIN_COUNT, BIN_SOLID_ANGLE, POLAR_BINS, bin_bounds, bin_center, bin_solid_angle,
    dir_to_bin, sample_in_bin,
};
pub use lookup::{LOOKUP_WIDTH, lookup_offset};
pub use mask::{BinMask, axis_cos, axis_mask, axis_normal, axis_of, hemisphere_mask};
pub use pack::{IrradianceRecord, MAX_LEVEL};
pub use quantize::{Curve, dequantize, quantize, quantize_bins};
pub use sample::{
    GROUP_BINS, GROUPS, Guide, GuideSample, effective_alpha, group_sums, mixture_pdf, pdf_guide,
    pick_two_level, sample_guide,
};

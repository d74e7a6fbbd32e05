//! Guided direction sampling from a record and its exact pdf (the Rust twin
//! of `record_prepare` / `record_sample` / `record_pdf` in
//! `shaders/record.wgsl`).
//!
//! The procedure, for a record and a unit shading normal `n`:
//! 1. weight of bin `b` = `dequantize(level_b) * [b in hemisphere_mask(n)]`;
//!    `total` = their sum, in bin order (the WGSL twin sums in the same order).
//! 2. Pick bin `b` with probability `weight_b / total` (`u.x`, linear scan of
//!    the cumulative sums: the first bin whose running sum exceeds
//!    `u.x * total`; a zero-weight bin can never be picked).
//! 3. A direction uniform in the bin's solid angle (`u.y, u.z`,
//!    [`sample_in_bin`]).
//!
//! Its density is `pdf(dir) = weight_{bin(dir)} / total / (4 pi / 128)`,
//! and 0 when `total == 0` (empty record, or every lit bin below the
//! horizon): then the guide cannot sample and the caller uses alpha = 0.
//! Directions in kept bins that lie below the horizon have a positive guide
//! pdf and a zero integrand: that is exact (see [`crate::mask`]).
//!
//! `n` is the shading normal on the side the path continues into (for
//! reflection, flipped to face the incoming direction), in the record's
//! world frame; it must be unit length for the mask to be exact.
//!
//! [`Guide`] does steps 1 once per (record, normal) so that sampling and the
//! pdf evaluations of one path vertex share it; [`sample_guide`] and
//! [`pdf_guide`] are the one-shot forms. [`Guide::from_weights`] takes any
//! 128 non-negative weights (wider records, unquantised bins for
//! measurements) and behaves identically.

use glam::{Vec2, Vec3};

use crate::bins::{BIN_COUNT, INV_BIN_SOLID_ANGLE, dir_to_bin, sample_in_bin};
use crate::mask::{BinMask, hemisphere_mask};
use crate::pack::IrradianceRecord;
use crate::quantize::{Curve, weights};

/// A sampled direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuideSample {
    /// Unit direction (world frame).
    pub dir: Vec3,
    /// Its solid-angle density under the guide, > 0.
    pub pdf: f32,
    /// The bin it was drawn from (`dir_to_bin(dir) == bin`).
    pub bin: u32,
}

/// The guide of one (record, normal) pair: masked weights and their total.
#[derive(Clone, Debug, PartialEq)]
pub struct Guide {
    /// Weight of each bin after the hemisphere mask.
    pub weights: [f32; BIN_COUNT as usize],
    pub mask: BinMask,
    /// Sum of `weights` in bin order; 0 means "cannot guide".
    pub total: f32,
}

impl Guide {
    /// The guide of a packed record under `curve`.
    pub fn new(record: &IrradianceRecord, normal: Vec3, curve: Curve) -> Self {
        Self::from_weights(&weights(record, curve), normal)
    }

    /// The guide of arbitrary bin weights (negative and non-finite weights
    /// count as 0).
    pub fn from_weights(weights: &[f32; BIN_COUNT as usize], normal: Vec3) -> Self {
        let mask = hemisphere_mask(normal);
        let mut masked = [0.0f32; BIN_COUNT as usize];
        let mut total = 0.0f32;
        for (b, (&w, m)) in weights.iter().zip(masked.iter_mut()).enumerate() {
            let w = if w.is_finite() && w > 0.0 { w } else { 0.0 };
            *m = if mask.contains(b as u32) { w } else { 0.0 };
            total += *m;
        }
        if !total.is_finite() {
            // Only reachable through from_weights with huge weights; quantised
            // weights sum to at most 128 * 1.
            masked = [0.0; BIN_COUNT as usize];
            total = 0.0;
        }
        Self { weights: masked, mask, total }
    }

    /// True when the guide cannot sample (use alpha = 0).
    pub fn is_empty(&self) -> bool {
        self.total.is_nan() || self.total <= 0.0
    }

    /// Probability of picking `bin`.
    pub fn bin_probability(&self, bin: u32) -> f32 {
        if self.is_empty() { 0.0 } else { self.weights[(bin % BIN_COUNT) as usize] / self.total }
    }

    /// Density of a direction in the bin of weight `w`; the one formula both
    /// [`Guide::sample`] and [`Guide::pdf`] use.
    #[inline]
    fn bin_pdf(&self, w: f32) -> f32 {
        w / self.total * INV_BIN_SOLID_ANGLE
    }

    /// The guide's density for any direction inside `bin` (0 if empty).
    pub fn pdf_in_bin(&self, bin: u32) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        self.bin_pdf(self.weights[(bin % BIN_COUNT) as usize])
    }

    /// The guide's solid-angle density at `dir` (any length; 0 if the guide
    /// is empty).
    pub fn pdf(&self, dir: Vec3) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        self.bin_pdf(self.weights[dir_to_bin(dir) as usize])
    }

    /// Draws a direction from `u` in `[0, 1)^3`; `None` if the guide is empty.
    pub fn sample(&self, u: Vec3) -> Option<GuideSample> {
        if self.is_empty() {
            return None;
        }
        let target = u.x * self.total;
        let mut sum = 0.0f32;
        let mut chosen = None;
        let mut last_nonzero = 0;
        for (b, &w) in self.weights.iter().enumerate() {
            if w > 0.0 {
                last_nonzero = b;
            }
            sum += w;
            if chosen.is_none() && target < sum {
                chosen = Some(b);
            }
        }
        // u.x * total can round up to total: take the last bin that can be drawn.
        let bin = chosen.unwrap_or(last_nonzero) as u32;
        let w = self.weights[bin as usize];
        Some(GuideSample { dir: sample_in_bin(bin, Vec2::new(u.y, u.z)), pdf: self.bin_pdf(w), bin })
    }
}

/// One-shot [`Guide::pdf`].
pub fn pdf_guide(record: &IrradianceRecord, normal: Vec3, curve: Curve, dir: Vec3) -> f32 {
    Guide::new(record, normal, curve).pdf(dir)
}

/// One-shot [`Guide::sample`]: `(direction, pdf)`.
pub fn sample_guide(record: &IrradianceRecord, normal: Vec3, curve: Curve, u: Vec3) -> Option<(Vec3, f32)> {
    Guide::new(record, normal, curve).sample(u).map(|s| (s.dir, s.pdf))
}

/// The one-sample mixture density `alpha * pdf_guide + (1 - alpha) * pdf_bsdf`
/// that the estimator divides by, whichever component drew the direction.
/// Keep `alpha < 1` so it is positive wherever the BSDF is, and set
/// `alpha = 0` for an empty guide ([`effective_alpha`]).
#[inline]
pub fn mixture_pdf(alpha: f32, pdf_guide: f32, pdf_bsdf: f32) -> f32 {
    alpha * pdf_guide + (1.0 - alpha) * pdf_bsdf
}

/// `alpha` for a vertex: 0 when the guide is empty.
#[inline]
pub fn effective_alpha(alpha: f32, guide: &Guide) -> f32 {
    if guide.is_empty() { 0.0 } else { alpha }
}

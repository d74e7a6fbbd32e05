//! Guided direction sampling from a record and its exact pdf (the Rust twin
//! of `record_prepare` / `record_sample` / `record_pdf` in
//! `shaders/record.wgsl`).
//!
//! The procedure, for a record and a unit shading normal `n`:
//! 1. weight of bin `b` = `dequantize(level_b) * [b in hemisphere_mask(n)]`;
//!    the sum of each group of [`GROUP_BINS`] consecutive bins (the bins of
//!    one packed word), in bin order, and `total` = the group sums summed in
//!    group order (the WGSL twin sums in the same order).
//! 2. Pick bin `b` with probability `weight_b / total` (`u.x`) in two levels:
//!    the first group whose running sum exceeds `t = u.x * total`, then in
//!    it the first bin whose running sum exceeds `t` less the groups before.
//!    A zero-weight bin can never be picked. 16 + 8 steps at most instead of
//!    128: the path tracer reads the group sums of its axis masks from the
//!    record-totals pass, so no vertex walks all 128 bins.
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

/// Bins per group of the two-level pick: one packed word's.
pub const GROUP_BINS: usize = 8;
/// Groups per record.
pub const GROUPS: usize = BIN_COUNT as usize / GROUP_BINS;

/// The sum of each group's masked weights, in bin order.
pub fn group_sums(masked: &[f32; BIN_COUNT as usize]) -> [f32; GROUPS] {
    std::array::from_fn(|g| masked[g * GROUP_BINS..(g + 1) * GROUP_BINS].iter().fold(0.0f32, |s, &w| s + w))
}

/// The guide of one (record, normal) pair: masked weights, their group sums and their total.
#[derive(Clone, Debug, PartialEq)]
pub struct Guide {
    /// Weight of each bin after the hemisphere mask.
    pub weights: [f32; BIN_COUNT as usize],
    pub mask: BinMask,
    /// [`group_sums`] of `weights`.
    pub groups: [f32; GROUPS],
    /// Sum of `groups` in group order; 0 means "cannot guide".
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
        for (b, (&w, m)) in weights.iter().zip(masked.iter_mut()).enumerate() {
            let w = if w.is_finite() && w > 0.0 { w } else { 0.0 };
            *m = if mask.contains(b as u32) { w } else { 0.0 };
        }
        let mut groups = group_sums(&masked);
        let mut total = groups.iter().fold(0.0f32, |s, &g| s + g);
        if !total.is_finite() {
            // Only reachable through from_weights with huge weights; quantised
            // weights sum to at most 128 * 1.
            masked = [0.0; BIN_COUNT as usize];
            groups = [0.0; GROUPS];
            total = 0.0;
        }
        Self { weights: masked, mask, groups, total }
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
        let bin = pick_two_level(&self.groups, |b| self.weights[b], u.x * self.total);
        let w = self.weights[bin as usize];
        Some(GuideSample { dir: sample_in_bin(bin, Vec2::new(u.y, u.z)), pdf: self.bin_pdf(w), bin })
    }
}

/// The bin whose running sum first exceeds `target` (`u.x * total`), found group by group:
/// the WGSL `record_pick_bin` step for step. Where rounding leaves `target` at or past a
/// running sum it should fall inside (u.x * total rounded up to total), the last bin of
/// positive weight is taken, in the group or in the record.
pub fn pick_two_level(groups: &[f32; GROUPS], weight: impl Fn(usize) -> f32, target: f32) -> u32 {
    let mut before = 0.0f32;
    let mut group = None;
    let mut last_group = 0;
    for (g, &s) in groups.iter().enumerate() {
        if s > 0.0 {
            last_group = g;
        }
        if target < before + s {
            group = Some(g);
            break;
        }
        before += s;
    }
    // Past the last group: any target picks the last bin of the last non-empty group.
    let (g, t) = match group {
        Some(g) => (g, target - before),
        None => (last_group, f32::INFINITY),
    };
    let mut run = 0.0f32;
    let mut last = g * GROUP_BINS;
    for b in g * GROUP_BINS..(g + 1) * GROUP_BINS {
        let w = weight(b);
        if w > 0.0 {
            last = b;
        }
        run += w;
        if t < run {
            return b as u32;
        }
    }
    last as u32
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Weights with empty groups, empty bins inside groups, and very different sizes.
    fn weights() -> [f32; BIN_COUNT as usize] {
        std::array::from_fn(|b| match b % 11 {
            0 | 3 => 0.0,
            _ if (16..40).contains(&b) => 0.0,
            k => (k as f32).powi(3) * 2f32.powi(-(b as i32 % 7)),
        })
    }

    /// The two-level pick inverts the CDF: over u.x = (i + 0.5) / n, bin b is picked n w_b /
    /// total times to within one stratum at each end of its interval.
    #[test]
    fn two_level_pick_inverts_the_cdf() {
        let w = weights();
        let groups = group_sums(&w);
        let total = groups.iter().fold(0.0f32, |s, &g| s + g);
        let n = 1 << 20;
        let mut counts = [0u32; BIN_COUNT as usize];
        for i in 0..n {
            let u = (i as f32 + 0.5) / n as f32;
            counts[pick_two_level(&groups, |b| w[b], u * total) as usize] += 1;
        }
        for (b, (&c, &wb)) in counts.iter().zip(&w).enumerate() {
            let want = n as f64 * wb as f64 / total as f64;
            assert!((c as f64 - want).abs() <= 2.0, "bin {b}: {c} picks, expected {want:.1}");
            if wb == 0.0 {
                assert_eq!(c, 0, "bin {b} has no weight");
            }
        }
    }

    /// A target at or past the total (u.x * total rounded up) takes the last bin of positive
    /// weight, never an empty one after it.
    #[test]
    fn a_target_past_the_total_takes_the_last_positive_bin() {
        let mut w = weights();
        w[120..].fill(0.0);
        let groups = group_sums(&w);
        let total = groups.iter().fold(0.0f32, |s, &g| s + g);
        let last = (0..128).rev().find(|&b| w[b] > 0.0).unwrap() as u32;
        for t in [total, total * 1.0000001, f32::MAX] {
            assert_eq!(pick_two_level(&groups, |b| w[b], t), last, "target {t}");
        }
        assert_eq!(pick_two_level(&groups, |b| w[b], 0.0), 1, "bin 0 is empty, bin 1 is not");
    }
}

//! Image error metrics against a reference, as the measurement protocol defines them:
//! MSE in linear RGB, relMSE `mean((x - r)^2 / (r^2 + 0.01))`, and MSE of clamped sRGB in
//! [0, 1] (the poster's scale), each a mean over pixels and channels, accumulated in f64; and
//! mean FLIP ([`flip`]), the perceptual metric real-time path-guiding papers report, of the
//! tone-mapped images.
//!
//! The headline depends on the metric (linear MSE is dominated by bright pixels, relMSE and
//! sRGB MSE by dark ones), so the summary gives the efficiency ratio under each of the four
//! ([`ErrorMetric`]).
//!
//! A pixel with a NaN or infinite channel (in the image or the reference) is left out of the
//! means and *counted*: [`Metrics::non_finite`] and [`Metrics::non_finite_reference`] go into the
//! CSV and the report, so a renderer that produces NaNs is seen, not hidden by a clean number.

use crate::image::{RgbImage, srgb_encode, to_srgb8};
use serde::{Deserialize, Serialize};

/// The `+ 0.01` in relMSE's denominator: keeps black reference pixels from dominating.
pub const RELMSE_EPSILON: f64 = 0.01;

/// Errors of one image against a reference.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Mean squared error of linear RGB.
    pub mse: f64,
    /// Mean of `(x - r)^2 / (r^2 + 0.01)`.
    pub relmse: f64,
    /// MSE of `srgb(clamp(x, 0, 1))` against `srgb(clamp(r, 0, 1))`.
    pub mse_srgb: f64,
    /// Pixels that entered the means.
    pub pixels: u64,
    /// Pixels of the image with a non-finite channel (left out of the means).
    pub non_finite: u64,
    /// Pixels of the reference with a non-finite channel (left out of the means).
    pub non_finite_reference: u64,
    /// Mean FLIP error of the tone-mapped images ([`flip`]); `None` where it was not computed
    /// (it costs far more than the others, see [`flip_frame`]).
    #[serde(default)]
    pub flip: Option<f64>,
}

impl Metrics {
    /// No pixel was left out.
    pub fn is_clean(&self) -> bool {
        self.non_finite == 0 && self.non_finite_reference == 0
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricsError {
    #[error("image is {image_w}x{image_h} but the reference is {ref_w}x{ref_h}")]
    SizeMismatch { image_w: u32, image_h: u32, ref_w: u32, ref_h: u32 },
    #[error("image has {image} pixels but the reference has {reference}")]
    LengthMismatch { image: usize, reference: usize },
    #[error("no pixels to compare")]
    Empty,
}

fn finite(c: &[f32; 3]) -> bool {
    c.iter().all(|v| v.is_finite())
}

/// Metrics of `x` against `r` (same length, row-major pixels), without FLIP, which needs the
/// image's width and height ([`compare_images`] has them).
///
/// If every pixel is non-finite the means are NaN (0 / 0), and the counts say why.
pub fn compare(x: &[[f32; 3]], r: &[[f32; 3]]) -> Result<Metrics, MetricsError> {
    if x.len() != r.len() {
        return Err(MetricsError::LengthMismatch { image: x.len(), reference: r.len() });
    }
    if x.is_empty() {
        return Err(MetricsError::Empty);
    }
    let (mut se, mut rel, mut se_srgb) = (0f64, 0f64, 0f64);
    let (mut pixels, mut bad_x, mut bad_r) = (0u64, 0u64, 0u64);
    for (px, pr) in x.iter().zip(r) {
        let (fx, fr) = (finite(px), finite(pr));
        bad_x += u64::from(!fx);
        bad_r += u64::from(!fr);
        if !(fx && fr) {
            continue;
        }
        pixels += 1;
        for c in 0..3 {
            let (a, b) = (f64::from(px[c]), f64::from(pr[c]));
            let d2 = (a - b) * (a - b);
            se += d2;
            rel += d2 / (b * b + RELMSE_EPSILON);
            let ds = f64::from(srgb_encode(px[c])) - f64::from(srgb_encode(pr[c]));
            se_srgb += ds * ds;
        }
    }
    let n = 3.0 * pixels as f64;
    Ok(Metrics {
        mse: se / n,
        relmse: rel / n,
        mse_srgb: se_srgb / n,
        pixels,
        non_finite: bad_x,
        non_finite_reference: bad_r,
        flip: None,
    })
}

/// Every metric of `x` against `r`, FLIP included; the images must have the same size.
pub fn compare_images(x: &RgbImage, r: &RgbImage) -> Result<Metrics, MetricsError> {
    compare_images_with(x, r, true)
}

/// [`compare_images`], with FLIP only if `with_flip` (`reproduce` passes [`flip_frame`]).
pub fn compare_images_with(x: &RgbImage, r: &RgbImage, with_flip: bool) -> Result<Metrics, MetricsError> {
    same_size(x, r)?;
    let mut m = compare(&x.data, &r.data)?;
    if with_flip {
        m.flip = Some(flip(x, r)?);
    }
    Ok(m)
}

fn same_size(x: &RgbImage, r: &RgbImage) -> Result<(), MetricsError> {
    if (x.width, x.height) != (r.width, r.height) {
        return Err(MetricsError::SizeMismatch {
            image_w: x.width,
            image_h: x.height,
            ref_w: r.width,
            ref_h: r.height,
        });
    }
    Ok(())
}

/// Mean FLIP error (NVIDIA's perceptual difference, 0 = identical, 1 = maximal; LDR-FLIP via
/// the `nv-flip` crate) of `x` against the reference `r`.
///
/// Both are tone-mapped exactly as the sRGB MSE and the PNG previews are ([`to_srgb8`]:
/// clamp to [0, 1], sRGB-encode, 8 bits), because LDR-FLIP compares displayed images; a
/// non-finite pixel shows black, as in the preview, so unlike the other metrics it is *not*
/// left out (FLIP filters neighbourhoods, a pixel cannot be skipped). The viewing condition is
/// FLIP's default, [`nv_flip::DEFAULT_PIXELS_PER_DEGREE`] (67 px per degree). The mean is over
/// the error map in f64.
pub fn flip(x: &RgbImage, r: &RgbImage) -> Result<f64, MetricsError> {
    same_size(x, r)?;
    if x.data.is_empty() {
        return Err(MetricsError::Empty);
    }
    let ldr = |img: &RgbImage| nv_flip::FlipImageRgb8::with_data(img.width, img.height, &to_srgb8(img, 0.0));
    let map = nv_flip::flip(ldr(r), ldr(x), nv_flip::DEFAULT_PIXELS_PER_DEGREE).to_vec();
    Ok(map.iter().map(|&v| f64::from(v)).sum::<f64>() / map.len() as f64)
}

/// Whether `reproduce` computes FLIP after `frame` (1-based) of a run of `frames`: at powers
/// of two and at the last frame (1, 2, 4, 8, 16 and 30 of 30).
///
/// One 1024 x 1024 FLIP took 0.52-0.62 s on the 2-core development machine (`nv-flip` runs
/// NVIDIA's C++ single-threaded; `flip_timing_1024` in `tests/metrics.rs` measures it), ten
/// times the other three metrics together: on every frame that is 3+ minutes of a run, and on
/// a GPU far more than the frames themselves. The summary needs only the last frame, and the
/// error-vs-time curves are read on log axes, where powers of two are evenly spaced.
pub fn flip_frame(frame: u32, frames: u32) -> bool {
    frame == frames || frame.is_power_of_two()
}

/// The four error metrics of a [`Metrics`] / [`crate::FrameRow`], for the per-metric
/// comparison in the summary, the report and the plots.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorMetric {
    Mse,
    #[serde(rename = "relmse")]
    RelMse,
    MseSrgb,
    Flip,
}

impl ErrorMetric {
    pub const ALL: [ErrorMetric; 4] =
        [ErrorMetric::Mse, ErrorMetric::RelMse, ErrorMetric::MseSrgb, ErrorMetric::Flip];

    /// Its name in CSV columns and `summary.json`.
    pub fn key(self) -> &'static str {
        match self {
            ErrorMetric::Mse => "mse",
            ErrorMetric::RelMse => "relmse",
            ErrorMetric::MseSrgb => "mse_srgb",
            ErrorMetric::Flip => "flip",
        }
    }

    /// Its name in plots and the report.
    pub fn label(self) -> &'static str {
        match self {
            ErrorMetric::Mse => "MSE (linear RGB)",
            ErrorMetric::RelMse => "relMSE",
            ErrorMetric::MseSrgb => "MSE (clamped sRGB)",
            ErrorMetric::Flip => "FLIP (sRGB)",
        }
    }

    /// What the reference's own noise adds to this metric; FLIP has no such additive floor.
    pub fn floor(self, f: &crate::reference::NoiseFloor) -> Option<f64> {
        match self {
            ErrorMetric::Mse => Some(f.mse),
            ErrorMetric::RelMse => Some(f.relmse),
            ErrorMetric::MseSrgb => Some(f.mse_srgb),
            ErrorMetric::Flip => None,
        }
    }
}

/// Monte Carlo efficiency `1 / (mse * seconds)`: higher is better; an estimator twice as
/// efficient reaches the same error in half the time.
pub fn efficiency(mse: f64, seconds: f64) -> f64 {
    1.0 / (mse * seconds)
}

/// Efficiency of an estimator over a baseline's, `(mse_base * t_base) / (mse * t)`: above 1
/// means it pays for its cost (the headline figure; the summary's [`crate::summary::Pair`]
/// has the estimator as `num` and the baseline as `den`).
pub fn efficiency_ratio(mse_base: f64, seconds_base: f64, mse: f64, seconds: f64) -> f64 {
    (mse_base * seconds_base) / (mse * seconds)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * b.abs().max(1e-12)
    }

    #[test]
    fn identical_images_have_zero_error() {
        let x: Vec<[f32; 3]> = (0..50).map(|i| [i as f32 * 0.1, 2.0, -0.5]).collect();
        let m = compare(&x, &x).unwrap();
        assert_eq!((m.mse, m.relmse, m.mse_srgb), (0.0, 0.0, 0.0));
        assert_eq!(m.pixels, 50);
        assert!(m.is_clean());
    }

    #[test]
    fn hand_computed_values() {
        // Pixel 1: r = (0, 0, 0), x = (1, 0, 0).  Pixel 2: r = (1, 1, 1), x = (1, 1, 3).
        let r = [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]];
        let x = [[1.0, 0.0, 0.0], [1.0, 1.0, 3.0]];
        let m = compare(&x, &r).unwrap();
        // squared errors: 1, 0, 0, 0, 0, 4  -> mean 5/6
        assert!(close(m.mse, 5.0 / 6.0), "{}", m.mse);
        // relative: 1/0.01 = 100, 4/1.01
        assert!(close(m.relmse, (100.0 + 4.0 / 1.01) / 6.0), "{}", m.relmse);
        // sRGB (clamped): pixel 1 channel 0 differs by 1, pixel 2 channel 2 clamps to 1 -> 0.
        assert!((m.mse_srgb - 1.0 / 6.0).abs() < 1e-6, "{}", m.mse_srgb);
    }

    #[test]
    fn constant_offset() {
        let r: Vec<[f32; 3]> = vec![[0.5, 0.5, 0.5]; 16];
        let x: Vec<[f32; 3]> = vec![[0.75, 0.75, 0.75]; 16];
        let m = compare(&x, &r).unwrap();
        assert!(close(m.mse, 0.0625));
        assert!(close(m.relmse, 0.0625 / 0.26));
        let ds = f64::from(srgb_encode(0.75)) - f64::from(srgb_encode(0.5));
        assert!((m.mse_srgb - ds * ds).abs() < 1e-7);
    }

    #[test]
    fn srgb_mse_clamps_overbright_and_negative() {
        let r = [[1.0, 0.0, 0.5]];
        let x = [[7.0, -3.0, 0.5]];
        let m = compare(&x, &r).unwrap();
        assert_eq!(m.mse_srgb, 0.0);
        assert!(close(m.mse, (36.0 + 9.0) / 3.0));
    }

    #[test]
    fn non_finite_pixels_are_counted_not_hidden() {
        let r = [[0.5f32; 3]; 4];
        let x = [[0.5, 0.5, 0.5], [f32::NAN, 0.5, 0.5], [0.5, f32::INFINITY, 0.5], [1.5, 0.5, 0.5]];
        let m = compare(&x, &r).unwrap();
        assert_eq!(m.non_finite, 2);
        assert_eq!(m.non_finite_reference, 0);
        assert_eq!(m.pixels, 2);
        assert!(!m.is_clean());
        assert!(close(m.mse, 1.0 / 6.0));
        let mut r2 = r;
        r2[0][1] = f32::NEG_INFINITY;
        let m = compare(&x, &r2).unwrap();
        assert_eq!((m.non_finite, m.non_finite_reference, m.pixels), (2, 1, 1));
        let all_bad = [[f32::NAN; 3]; 4];
        let m = compare(&all_bad, &r).unwrap();
        assert_eq!(m.pixels, 0);
        assert!(m.mse.is_nan());
    }

    #[test]
    fn size_mismatch_is_an_error() {
        assert!(matches!(compare(&[[0.0; 3]; 3], &[[0.0; 3]; 4]), Err(MetricsError::LengthMismatch { .. })));
        assert_eq!(compare(&[], &[]), Err(MetricsError::Empty));
        let a = RgbImage::new(2, 3, vec![[0.0; 3]; 6]);
        let b = RgbImage::new(3, 2, vec![[0.0; 3]; 6]);
        let e = compare_images(&a, &b).unwrap_err();
        assert!(e.to_string().contains("2x3") && e.to_string().contains("3x2"), "{e}");
    }

    #[test]
    fn efficiency_and_ratio() {
        assert!(close(efficiency(0.01, 2.0), 50.0));
        // Guided: half the error at 10% more time -> ratio 1/(0.5 * 1.1).
        assert!(close(efficiency_ratio(0.04, 1.0, 0.02, 1.1), 1.0 / 0.55));
        assert!(close(efficiency_ratio(0.04, 1.0, 0.02, 1.1), efficiency(0.02, 1.1) / efficiency(0.04, 1.0)));
    }
}

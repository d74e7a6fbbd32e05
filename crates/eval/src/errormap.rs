//! False-colour maps of where an image differs from its reference: the per-pixel relative
//! squared error `mean_c (x - r)^2 / (r^2 + 0.01)` (relMSE's summand, so the map's mean is the
//! relMSE) through viridis on a log10 scale. The range is in the PNG's tEXt chunks
//! (`voxguide.log10_min`, `voxguide.log10_max`), in [`ErrorMapInfo`], and, with
//! [`error_map_file_name`], in the file name; a colour bar with its labels sits under the image.
//! Non-finite pixels are magenta, outside the colormap, and counted.

use crate::image::{ImageError, RgbImage, write_png_rgb8_with_text};
use crate::metrics::{MetricsError, RELMSE_EPSILON};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// matplotlib's viridis at t = 0, 0.1, ..., 1 (perceptually uniform, colour-blind safe).
pub const VIRIDIS: [[u8; 3]; 11] = [
    [0x44, 0x01, 0x54],
    [0x48, 0x24, 0x75],
    [0x41, 0x44, 0x87],
    [0x35, 0x5f, 0x8d],
    [0x2a, 0x78, 0x8e],
    [0x21, 0x91, 0x8c],
    [0x22, 0xa8, 0x84],
    [0x44, 0xbf, 0x70],
    [0x7a, 0xd1, 0x51],
    [0xbd, 0xdf, 0x26],
    [0xfd, 0xe7, 0x25],
];

/// The colour of pixels whose error is NaN or infinite.
pub const NON_FINITE_COLOR: [u8; 3] = [255, 0, 255];

/// Viridis at `t` in [0, 1] (clamped), linear between the table's entries.
pub fn viridis(t: f32) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) } * 10.0;
    let i = (t.floor() as usize).min(9);
    let f = t - i as f32;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    std::array::from_fn(|c| (f32::from(a[c]) + (f32::from(b[c]) - f32::from(a[c])) * f + 0.5) as u8)
}

/// Per-pixel relative squared error, averaged over channels; NaN where either pixel is not finite.
pub fn relative_squared_error(x: &RgbImage, r: &RgbImage) -> Result<Vec<f32>, MetricsError> {
    if (x.width, x.height) != (r.width, r.height) {
        return Err(MetricsError::SizeMismatch {
            image_w: x.width,
            image_h: x.height,
            ref_w: r.width,
            ref_h: r.height,
        });
    }
    Ok(x.data
        .iter()
        .zip(&r.data)
        .map(|(a, b)| {
            let e: f64 = (0..3)
                .map(|c| {
                    let (a, b) = (f64::from(a[c]), f64::from(b[c]));
                    (a - b) * (a - b) / (b * b + RELMSE_EPSILON)
                })
                .sum::<f64>()
                / 3.0;
            if e.is_finite() { e as f32 } else { f32::NAN }
        })
        .collect())
}

/// The log10 range the colormap spans.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ErrorRange {
    /// From the 1st to the 99.5th percentile of the positive errors, widened to whole decades.
    Auto,
    /// A fixed range, so that maps of several images (every mode's) compare directly.
    Log10 { min: f32, max: f32 },
}

#[derive(Clone, Debug, PartialEq)]
pub struct ErrorMapInfo {
    pub path: PathBuf,
    pub log10_min: f32,
    pub log10_max: f32,
    /// Pixels with a non-finite error (drawn magenta).
    pub non_finite: u64,
    /// Size of the PNG (the image plus the colour bar, if there is one).
    pub png_width: u32,
    pub png_height: u32,
}

#[derive(Debug, thiserror::Error)]
pub enum ErrorMapError {
    #[error(transparent)]
    Metrics(#[from] MetricsError),
    #[error("error-map range 1e{min}..1e{max} is empty")]
    EmptyRange { min: f32, max: f32 },
    #[error("{}: drawing the colour bar failed: {message}", path.display())]
    Draw { path: PathBuf, message: String },
    #[error(transparent)]
    Io(#[from] ImageError),
}

/// The range [`ErrorRange::Auto`] picks for these errors.
pub fn auto_range(errors: &[f32]) -> (f32, f32) {
    let mut v: Vec<f32> = errors.iter().copied().filter(|e| e.is_finite() && *e > 0.0).collect();
    if v.is_empty() {
        return (-4.0, 0.0);
    }
    v.sort_by(f32::total_cmp);
    let q = |p: f32| v[((v.len() - 1) as f32 * p).round() as usize];
    let (lo, hi) = (q(0.01).log10().floor(), q(0.995).log10().ceil());
    (lo, if hi > lo { hi } else { lo + 1.0 })
}

/// `"{stem}-relse-1e{min}-to-1e{max}.png"`, e.g. `cornell-wall-vct-relse-1e-4-to-1e0.png`.
pub fn error_map_file_name(stem: &str, log10_min: f32, log10_max: f32) -> String {
    let e = |v: f32| {
        if v == v.round() { format!("{v:.0}") } else { format!("{v:.1}") }
    };
    format!("{stem}-relse-1e{}-to-1e{}.png", e(log10_min), e(log10_max))
}

/// Height in pixels of the colour bar under an image `width` wide (0: too narrow for labels).
pub fn colour_bar_height(width: u32) -> u32 {
    if width >= 192 { 44 } else { 0 }
}

/// Writes the false-colour relative-error map of `x` against `r` to `path`.
pub fn write_error_map(
    path: &Path,
    x: &RgbImage,
    r: &RgbImage,
    range: ErrorRange,
) -> Result<ErrorMapInfo, ErrorMapError> {
    let errors = relative_squared_error(x, r)?;
    let (lo, hi) = match range {
        ErrorRange::Auto => auto_range(&errors),
        ErrorRange::Log10 { min, max } => (min, max),
    };
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return Err(ErrorMapError::EmptyRange { min: lo, max: hi });
    }
    let (w, h) = (x.width, x.height);
    let bar = colour_bar_height(w);
    let mut rgb = vec![255u8; w as usize * (h + bar) as usize * 3];
    let mut non_finite = 0u64;
    for (px, e) in rgb.chunks_exact_mut(3).zip(&errors) {
        let c = if e.is_nan() {
            non_finite += 1;
            NON_FINITE_COLOR
        } else {
            // Zero error sits at the bottom of the scale.
            viridis((e.max(f32::MIN_POSITIVE).log10() - lo) / (hi - lo))
        };
        px.copy_from_slice(&c);
    }
    if bar > 0 {
        draw_colour_bar(&mut rgb, w, h, bar, lo, hi)
            .map_err(|message| ErrorMapError::Draw { path: path.into(), message })?;
    }
    let text = [
        ("voxguide.quantity", "relative squared error (x-r)^2/(r^2+0.01), mean over RGB".to_string()),
        ("voxguide.scale", "log10, viridis; magenta = non-finite".to_string()),
        ("voxguide.log10_min", lo.to_string()),
        ("voxguide.log10_max", hi.to_string()),
        ("voxguide.non_finite", non_finite.to_string()),
    ];
    write_png_rgb8_with_text(path, w, h + bar, &rgb, &text)?;
    Ok(ErrorMapInfo {
        path: path.into(),
        log10_min: lo,
        log10_max: hi,
        non_finite,
        png_width: w,
        png_height: h + bar,
    })
}

/// The gradient strip and its end and middle labels, in rows `h..h + bar` of `rgb`.
fn draw_colour_bar(rgb: &mut [u8], w: u32, h: u32, bar: u32, lo: f32, hi: f32) -> Result<(), String> {
    let (margin, strip) = (8u32, 14u32);
    for y in h + 4..h + 4 + strip {
        for x in margin..w - margin {
            let t = (x - margin) as f32 / (w - 2 * margin - 1) as f32;
            let i = (y as usize * w as usize + x as usize) * 3;
            rgb[i..i + 3].copy_from_slice(&viridis(t));
        }
    }
    crate::plots::register_fonts();
    let root = BitMapBackend::with_buffer(rgb, (w, h + bar)).into_drawing_area();
    let font = ("sans-serif", 15).into_font().color(&BLACK);
    let y = (h + 4 + strip + 3) as i32;
    let label = |v: f32| {
        if v == v.round() { format!("1e{v:.0}") } else { format!("1e{v:.1}") }
    };
    let err = |e: &dyn std::fmt::Display| e.to_string();
    root.draw_text(&label(lo), &font, (margin as i32, y)).map_err(|e| err(&e))?;
    let right = label(hi);
    let (tw, _) = root.estimate_text_size(&right, &font).map_err(|e| err(&e))?;
    root.draw_text(&right, &font, ((w - margin) as i32 - tw as i32, y)).map_err(|e| err(&e))?;
    let mid = "relative squared error (log scale)";
    let (mw, _) = root.estimate_text_size(mid, &font).map_err(|e| err(&e))?;
    if mw + 2 * tw + 40 < w {
        root.draw_text(mid, &font, ((w as i32 - mw as i32) / 2, y)).map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends_and_clamps() {
        assert_eq!(viridis(0.0), VIRIDIS[0]);
        assert_eq!(viridis(1.0), VIRIDIS[10]);
        assert_eq!(viridis(-5.0), VIRIDIS[0]);
        assert_eq!(viridis(7.0), VIRIDIS[10]);
        assert_eq!(viridis(0.5), VIRIDIS[5]);
    }

    #[test]
    fn relative_error_per_pixel() {
        let r = RgbImage::new(2, 1, vec![[1.0; 3], [0.0; 3]]);
        let x = RgbImage::new(2, 1, vec![[2.0, 1.0, 1.0], [f32::NAN, 0.0, 0.0]]);
        let e = relative_squared_error(&x, &r).unwrap();
        assert!((e[0] - (1.0 / 1.01 / 3.0) as f32).abs() < 1e-7);
        assert!(e[1].is_nan());
    }

    #[test]
    fn auto_range_is_whole_decades() {
        let e: Vec<f32> = (1..=1000).map(|i| i as f32 * 1e-4).collect(); // 1e-4 .. 0.1
        assert_eq!(auto_range(&e), (-3.0, -1.0));
        assert_eq!(auto_range(&[0.0, f32::NAN]), (-4.0, 0.0));
        assert_eq!(error_map_file_name("s-guided", -4.0, 0.0), "s-guided-relse-1e-4-to-1e0.png");
    }
}

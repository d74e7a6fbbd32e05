//! Linear RGB images and their files: f32 OpenEXR with string metadata (the renders and
//! references), and sRGB PNG previews for people to look at. Files are written to a temporary
//! name and renamed, so an interrupted run never leaves a corrupt file behind.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, PartialEq)]
pub struct RgbImage {
    pub width: u32,
    pub height: u32,
    /// Row-major, top row first, linear radiance.
    pub data: Vec<[f32; 3]>,
}

#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{}: {message}", path.display())]
    Format { path: PathBuf, message: String },
}

impl RgbImage {
    pub fn new(width: u32, height: u32, data: Vec<[f32; 3]>) -> RgbImage {
        assert_eq!(data.len(), width as usize * height as usize, "pixel count");
        RgbImage { width, height, data }
    }
    pub fn get(&self, x: u32, y: u32) -> [f32; 3] {
        self.data[(y * self.width + x) as usize]
    }
}

/// Writes `tmp` then renames it over `path`.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), ImageError>,
) -> Result<(), ImageError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| ImageError::Io { path: dir.into(), source: e })?;
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".{}.tmp", std::process::id()));
    let tmp = PathBuf::from(tmp);
    // A failed write leaves the old file as it was and removes its half-written temporary.
    let result = write(&tmp).and_then(|()| {
        std::fs::rename(&tmp, path).map_err(|e| ImageError::Io { path: path.into(), source: e })
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Linear f32 RGB EXR (ZIP-compressed, lossless) with `metadata` as string attributes.
pub fn write_exr(path: &Path, img: &RgbImage, metadata: &BTreeMap<String, String>) -> Result<(), ImageError> {
    use exr::meta::attribute::{AttributeValue, Text};
    use exr::prelude::*;
    write_atomically(path, |tmp| {
        let w = img.width as usize;
        let pixels = SpecificChannels::rgb(|p: Vec2<usize>| {
            let c = img.data[p.y() * w + p.x()];
            (c[0], c[1], c[2])
        });
        let mut attrs = LayerAttributes::named("radiance");
        attrs.software_name = Some(Text::from("voxguide"));
        for (k, v) in metadata {
            attrs.other.insert(
                Text::from(format!("voxguide.{k}").as_str()),
                AttributeValue::Text(Text::from(v.as_str())),
            );
        }
        let layer = Layer::new((w, img.height as usize), attrs, Encoding::SMALL_LOSSLESS, pixels);
        Image::from_layer(layer)
            .write()
            .to_file(tmp)
            .map_err(|e| ImageError::Format { path: tmp.into(), message: e.to_string() })
    })
}

/// Reads the first RGB(A) layer of an EXR and its `voxguide.*` metadata.
pub fn read_exr(path: &Path) -> Result<(RgbImage, BTreeMap<String, String>), ImageError> {
    use exr::prelude::*;
    let fmt = |e: exr::error::Error| ImageError::Format { path: path.into(), message: e.to_string() };
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |res, _| (res.width(), vec![[0f32; 3]; res.width() * res.height()]),
            |(w, px): &mut (usize, Vec<[f32; 3]>), p: Vec2<usize>, (r, g, b, _a): (f32, f32, f32, f32)| {
                px[p.y() * *w + p.x()] = [r, g, b];
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(fmt)?;
    let layer = image.layer_data;
    let size = layer.size;
    let mut meta = BTreeMap::new();
    for (k, v) in &layer.attributes.other {
        if let (Some(key), exr::meta::attribute::AttributeValue::Text(t)) =
            (k.to_string().strip_prefix("voxguide."), v)
        {
            meta.insert(key.to_string(), t.to_string());
        }
    }
    let (_, data) = layer.channel_data.pixels;
    Ok((RgbImage::new(size.width() as u32, size.height() as u32, data), meta))
}

/// The sRGB transfer function of a linear value in [0, 1].
pub fn srgb_encode(x: f32) -> f32 {
    let x = if x.is_finite() { x.clamp(0.0, 1.0) } else { 0.0 };
    if x <= 0.003_130_8 { 12.92 * x } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 }
}

/// 8-bit sRGB pixels of `img` scaled by `2^exposure`, clamped (NaN shows black).
pub fn to_srgb8(img: &RgbImage, exposure: f32) -> Vec<u8> {
    let k = exposure.exp2();
    img.data.iter().flat_map(|c| c.map(|x| (srgb_encode(x * k) * 255.0 + 0.5) as u8)).collect()
}

/// Writes an 8-bit RGB PNG from sRGB bytes.
pub fn write_png_rgb8(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), ImageError> {
    write_png_rgb8_with_text(path, width, height, rgb, &[])
}

/// [`write_png_rgb8`] with `(keyword, text)` tEXt chunks (Latin-1), e.g. an error map's range.
pub fn write_png_rgb8_with_text(
    path: &Path,
    width: u32,
    height: u32,
    rgb: &[u8],
    text: &[(&str, String)],
) -> Result<(), ImageError> {
    write_atomically(path, |tmp| {
        let io = |e: std::io::Error| ImageError::Io { path: tmp.into(), source: e };
        let file = std::fs::File::create(tmp).map_err(io)?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        // Per-row filter choice: plots and previews come out several times smaller.
        enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let fmt = |e: png::EncodingError| ImageError::Format { path: tmp.into(), message: e.to_string() };
        for (k, v) in text {
            enc.add_text_chunk(k.to_string(), v.clone()).map_err(fmt)?;
        }
        let mut w = enc.write_header().map_err(fmt)?;
        w.write_image_data(rgb).map_err(fmt)?;
        w.finish().map_err(fmt)
    })
}

/// A PNG preview: sRGB, exposure in stops.
pub fn write_png_preview(path: &Path, img: &RgbImage, exposure: f32) -> Result<(), ImageError> {
    write_png_rgb8(path, img.width, img.height, &to_srgb8(img, exposure))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exr_round_trip_with_metadata() {
        let dir = std::env::temp_dir().join(format!("voxguide-eval-{}", std::process::id()));
        let path = dir.join("x.exr");
        let data: Vec<[f32; 3]> =
            (0..12).map(|i| [i as f32 * 0.5, -1.0 / (i as f32 + 1.0), 1e6 * i as f32]).collect();
        let img = RgbImage::new(4, 3, data);
        let meta = BTreeMap::from([
            ("spp".to_string(), "64".to_string()),
            ("adapter".to_string(), "llvmpipe".to_string()),
        ]);
        write_exr(&path, &img, &meta).unwrap();
        let (back, m) = read_exr(&path).unwrap();
        assert_eq!(back, img);
        assert_eq!(m, meta);
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 1, "no temporary file left: {names:?}");
    }

    #[test]
    fn srgb_curve() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_encode(0.5) - 0.735_356_6).abs() < 1e-5);
        assert_eq!(srgb_encode(f32::NAN), 0.0);
        assert_eq!(srgb_encode(-3.0), 0.0);
    }
}

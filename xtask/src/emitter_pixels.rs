//! The pixels whose footprint sees an emitter, and their share of an image's squared error.
//!
//! In such a pixel the camera ray lands on the emitter or beside it, so its error is mostly
//! the pixel filter's sampling of the emitter's silhouette. That error is the same in every
//! mode (a seed's camera rays do not depend on the mode) and no guide can reduce it, yet on
//! cornell-wall it is 57-61 % of the linear MSE at 1024² and more at lower
//! resolutions (ARCHITECTURE.md § 3.10, *Why cornell-wall does not gain*).
//! `xtask compare A B --scene S` prints the split.

/// Whether the camera ray through image point `(x, y)` (pixels, from the top left) first hits
/// an emitting surface.
pub fn sees_emitter(scene: &scene::Scene, bvh: &tracer::Bvh, size: (u32, u32), x: f32, y: f32) -> bool {
    let d = tracer::render::camera_dir(&scene.camera, size, x, y);
    bvh.intersect(scene.camera.position, d, f32::MAX).is_some_and(|hit| {
        let m = &scene.materials[scene.triangles[hit.prim as usize].material as usize];
        m.emission.max_element() > 0.0
    })
}

/// Whether each pixel (row-major, the scene's own camera; `bvh` built over its triangles)
/// sees an emitter from its centre or from one of its four corners. Emitters seen through
/// glass or in a mirror do not count.
pub fn emitter_pixels(scene: &scene::Scene, bvh: &tracer::Bvh, w: u32, h: u32) -> Vec<bool> {
    let emits = |x: f32, y: f32| sees_emitter(scene, bvh, (w, h), x, y);
    // Corners are shared by four pixels: trace each once.
    let corners: Vec<bool> =
        (0..=h).flat_map(|y| (0..=w).map(move |x| (x, y))).map(|(x, y)| emits(x as f32, y as f32)).collect();
    let corner = |x: u32, y: u32| corners[(y * (w + 1) + x) as usize];
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| {
            corner(x, y)
                || corner(x + 1, y)
                || corner(x, y + 1)
                || corner(x + 1, y + 1)
                || emits(x as f32 + 0.5, y as f32 + 0.5)
        })
        .collect()
}

/// The linear squared error of an image against a reference, split by a pixel mask.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorSplit {
    /// Finite pixels in the mask, and in all.
    pub masked: usize,
    pub pixels: usize,
    /// The mask's share of the summed squared error (0 when there is none).
    pub share: f64,
    /// Linear MSE over the masked pixels and over the others (`None` without any).
    pub mse_masked: Option<f64>,
    pub mse_other: Option<f64>,
}

/// The split of `x`'s squared error against `r` by `mask`, over the pixels finite in both (as
/// `eval::metrics` counts them).
pub fn split_error(x: &eval::RgbImage, r: &eval::RgbImage, mask: &[bool]) -> ErrorSplit {
    let (mut se, mut n) = ([0f64; 2], [0usize; 2]);
    for ((px, pr), &m) in x.data.iter().zip(&r.data).zip(mask) {
        if !(px.iter().chain(pr).all(|v| v.is_finite())) {
            continue;
        }
        let d2: f64 = (0..3).map(|c| (f64::from(px[c]) - f64::from(pr[c])).powi(2)).sum();
        se[usize::from(m)] += d2;
        n[usize::from(m)] += 1;
    }
    let mse = |i: usize| (n[i] > 0).then(|| se[i] / (3 * n[i]) as f64);
    let total = se[0] + se[1];
    ErrorSplit {
        masked: n[1],
        pixels: n[0] + n[1],
        share: if total > 0.0 { se[1] / total } else { 0.0 },
        mse_masked: mse(1),
        mse_other: mse(0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cornell_wall() -> scene::Scene {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/cornell-wall.glb");
        scene::load(&path, &Default::default()).expect("the shipped scene loads")
    }

    /// The mask holds every pixel whose centre sees the emitter and the ring around them that
    /// the corners catch, and nothing far from it: cornell-wall's one ceiling panel.
    #[test]
    fn the_mask_is_the_emitter_and_its_silhouette() {
        let s = cornell_wall();
        let (w, h) = (64u32, 64u32);
        let bvh = tracer::Bvh::build(&s.triangles);
        let mask = emitter_pixels(&s, &bvh, w, h);
        let centre = |x: u32, y: u32| sees_emitter(&s, &bvh, (w, h), x as f32 + 0.5, y as f32 + 0.5);
        let inside: Vec<(u32, u32)> =
            (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).filter(|&(x, y)| centre(x, y)).collect();
        assert!(!inside.is_empty(), "the camera sees cornell-wall's emitter");
        assert!(inside.iter().all(|&(x, y)| mask[(y * w + x) as usize]));
        let masked = mask.iter().filter(|&&m| m).count();
        assert!(masked > inside.len(), "the silhouette adds pixels: {masked} against {}", inside.len());
        // Every masked pixel is within one pixel of one whose centre sees the emitter.
        for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
            let (x, y) = (i as u32 % w, i as u32 / w);
            assert!(
                inside.iter().any(|&(a, b)| a.abs_diff(x) <= 1 && b.abs_diff(y) <= 1),
                "pixel ({x}, {y}) is masked far from the emitter"
            );
        }
    }

    #[test]
    fn the_split_adds_up_and_skips_non_finite_pixels() {
        let r = eval::RgbImage::new(2, 2, vec![[1.0; 3]; 4]);
        let x = eval::RgbImage::new(2, 2, vec![[3.0; 3], [2.0; 3], [1.0; 3], [f32::NAN, 1.0, 1.0]]);
        let s = split_error(&x, &r, &[true, false, false, true]);
        assert_eq!((s.masked, s.pixels), (1, 3));
        assert!((s.share - 0.8).abs() < 1e-12, "{s:?}");
        assert_eq!(s.mse_masked, Some(4.0));
        assert_eq!(s.mse_other, Some(0.5));
        let none = split_error(&r, &r, &[false; 4]);
        assert_eq!((none.share, none.mse_masked, none.mse_other), (0.0, None, Some(0.0)));
    }
}

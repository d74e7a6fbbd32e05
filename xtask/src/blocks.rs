//! Voxel blocks in an image, as a number. A guide that reads the record of the voxel holding
//! each hit point changes the noise level where the camera's view crosses a voxel face; a
//! filtered lookup (`--guide learn`) should not. Per pixel the primary hit's voxel is found on
//! the CPU (the tracer's own BVH twin), once in the guide's grid and once in the same grid
//! shifted by half a voxel. The pixels' log relative squared errors are grouped by voxel, and
//! the spread of the group means (`sum n_g (m_g - m)^2`) is compared between the two
//! partitions: the **block contrast** is the guide's grid's spread over the shifted grid's.
//! Noise and smooth changes of the error level spread both partitions alike, so it is about 1
//! without blocks; a jump of the error level at the guide's voxel faces raises only the first.
//!
//! The **face contrast** looks at the faces themselves: per boundary between two voxels in the
//! image, the mean log error of the pixels on each side that touch it, and the squared jump
//! between the two means, averaged over boundaries by their length; again the guide's grid's
//! over the shifted grid's, whose boundaries run through the middle of the guide's voxels.
//! Without blocks it reads somewhat below 1 on the shipped scenes (unguided 0.80-0.94: the
//! guide's faces lie along the scene's walls more often than the shifted ones), so an
//! unguided render of the same scene is the baseline to read it against.
//! The spread of means also counts differences between voxels that no face shows (one voxel
//! darker than another across the image), so its level without blocks moves with the scene:
//! unguided underwater reads 1.19 with it, 0.94 with the face contrast, and vct 1.39 and 1.91
//! (ARCHITECTURE.md § 3.10).

/// The voxel of a pixel centre's primary hit in the guide's grid and in the shifted grid;
/// `None` without a diffuse hit inside both.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelHit {
    voxel: usize,
    shifted: usize,
}

/// The primary hit of every pixel centre, row-major, for the scene's own camera (`bvh` built
/// over its triangles).
pub fn pixel_hits(
    scene: &scene::Scene,
    bvh: &tracer::Bvh,
    grid: &voxel::VoxelGrid,
    w: u32,
    h: u32,
) -> Vec<Option<PixelHit>> {
    let half = 0.5 * grid.voxel_size();
    let shifted = voxel::VoxelGrid {
        bounds: scene::Aabb { min: grid.bounds.min - half, max: grid.bounds.max + half },
        dims: grid.dims.map(|d| d + 1),
    };
    let cam = &scene.camera;
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let d = tracer::render::camera_dir(cam, (w, h), x as f32 + 0.5, y as f32 + 0.5);
            out.push(bvh.intersect(cam.position, d, f32::MAX).and_then(|hit| {
                let tri = &scene.triangles[hit.prim as usize];
                if scene.materials[tri.material as usize].kind != scene::MaterialKind::Diffuse {
                    return None;
                }
                let p = cam.position + hit.t * d;
                let (a, b) = (grid.voxel_of(p)?, shifted.voxel_of(p)?);
                Some(PixelHit { voxel: grid.linear_index(a), shifted: shifted.linear_index(b) })
            }));
        }
    }
    out
}

/// `sum n_g (m_g - m)^2` of the pixels' `errors` grouped by the partition `cell`; `None`
/// without pixels.
fn spread_of_means(
    errors: &[Option<f64>],
    _width: usize,
    cell: impl Fn(usize) -> Option<usize>,
) -> Option<f64> {
    let mut groups: std::collections::HashMap<usize, (f64, f64)> = Default::default();
    let (mut total, mut count) = (0.0, 0.0);
    for (p, e) in errors.iter().enumerate() {
        let (Some(v), Some(g)) = (*e, cell(p)) else { continue };
        let e = groups.entry(g).or_default();
        e.0 += v;
        e.1 += 1.0;
        total += v;
        count += 1.0;
    }
    (count > 0.0).then(|| groups.values().map(|(s, n)| n * (s / n - total / count).powi(2)).sum())
}

/// A partition measure (`spread_of_means`, `face_jump`) of the image's log errors in the
/// guide's grid over the same in the shifted grid; `None` where either is missing or the
/// shifted one is 0.
fn grid_over_shifted(
    image: &eval::RgbImage,
    reference: &eval::RgbImage,
    hits: &[Option<PixelHit>],
    measure: impl Fn(&[Option<f64>], usize, &dyn Fn(usize) -> Option<usize>) -> Option<f64>,
) -> Option<f64> {
    let errors = log_errors(image, reference, hits);
    let width = image.width as usize;
    let own = measure(&errors, width, &|p| hits[p].map(|h| h.voxel))?;
    let shifted = measure(&errors, width, &|p| hits[p].map(|h| h.shifted))?;
    (shifted > 0.0).then(|| own / shifted)
}

/// The block contrast of `image` against `reference` (see the module doc); `None` without
/// pixels to group.
pub fn block_contrast(
    image: &eval::RgbImage,
    reference: &eval::RgbImage,
    hits: &[Option<PixelHit>],
) -> Option<f64> {
    grid_over_shifted(image, reference, hits, |e, w, cell| spread_of_means(e, w, cell))
}

/// Log relative squared error per pixel with a diffuse primary hit (`None` elsewhere or where
/// it is 0 or not finite).
fn log_errors(
    image: &eval::RgbImage,
    reference: &eval::RgbImage,
    hits: &[Option<PixelHit>],
) -> Vec<Option<f64>> {
    (image.data.iter().zip(&reference.data).zip(hits))
        .map(|((x, r), hit)| {
            hit.as_ref()?;
            let e: f64 =
                (0..3).map(|c| ((x[c] - r[c]) as f64).powi(2) / ((r[c] as f64).powi(2) + 0.01)).sum();
            (e > 0.0 && e.is_finite()).then(|| e.ln())
        })
        .collect()
}

/// Boundaries shorter than this many pixel pairs are left out: their side means are noise.
const MIN_BOUNDARY_PAIRS: f64 = 16.0;

/// The length-weighted mean squared jump of the side means across the boundaries of the
/// partition `cell` (see the module doc), over horizontally and vertically adjacent pixels.
fn face_jump(errors: &[Option<f64>], width: usize, cell: impl Fn(usize) -> Option<usize>) -> Option<f64> {
    // Per boundary (lower cell, higher cell): sums of the two sides and the pair count.
    let mut faces: std::collections::HashMap<(usize, usize), (f64, f64, f64)> = Default::default();
    for p in 0..errors.len() {
        let (Some(ep), Some(cp)) = (errors[p], cell(p)) else { continue };
        let right = (p % width + 1 < width).then_some(p + 1);
        let down = (p + width < errors.len()).then_some(p + width);
        for q in [right, down].into_iter().flatten() {
            let (Some(eq), Some(cq)) = (errors[q], cell(q)) else { continue };
            if cp == cq {
                continue;
            }
            let (lo, hi) = if cp < cq { ((cp, ep), (cq, eq)) } else { ((cq, eq), (cp, ep)) };
            let f = faces.entry((lo.0, hi.0)).or_default();
            f.0 += lo.1;
            f.1 += hi.1;
            f.2 += 1.0;
        }
    }
    let (mut jump, mut pairs) = (0.0, 0.0);
    for (a, b, n) in faces.into_values().filter(|f| f.2 >= MIN_BOUNDARY_PAIRS) {
        jump += n * ((a - b) / n).powi(2);
        pairs += n;
    }
    (pairs > 0.0).then(|| jump / pairs)
}

/// The face contrast of `image` against `reference` (see the module doc); `None` without
/// boundaries to measure.
pub fn face_contrast(
    image: &eval::RgbImage,
    reference: &eval::RgbImage,
    hits: &[Option<PixelHit>],
) -> Option<f64> {
    grid_over_shifted(image, reference, hits, |e, w, cell| face_jump(e, w, cell))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Blocks of 8 x 8 pixels as the guide's voxels, shifted by 4 as the control grid.
    fn hits(w: usize, h: usize) -> Vec<Option<PixelHit>> {
        hits_of(w, h, 8)
    }

    /// Blocks of `size` x `size` pixels, shifted by half a block as the control grid.
    fn hits_of(w: usize, h: usize, size: usize) -> Vec<Option<PixelHit>> {
        let cell = |x: usize, y: usize| (y / size) * w + x / size;
        (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                Some(PixelHit { voxel: cell(x, y), shifted: cell(x + size / 2, y + size / 2) })
            })
            .collect()
    }

    fn noise(n: usize, seed: u32, scale: impl Fn(usize) -> f32) -> Vec<[f32; 3]> {
        let mut s = seed;
        (0..n)
            .map(|i| {
                s = s.wrapping_mul(1664525).wrapping_add(1013904223);
                let u = (s >> 8) as f32 / (1 << 24) as f32;
                [1.0 + scale(i) * (u - 0.5); 3]
            })
            .collect()
    }

    /// Noise of one level everywhere, or whose level changes smoothly, gives about 1; noise
    /// whose level jumps at the voxels' faces gives clearly more.
    #[test]
    fn contrast_is_one_without_blocks_and_above_with_them() {
        let (w, h) = (128, 128);
        let reference = eval::RgbImage::new(w as u32, h as u32, vec![[1.0; 3]; w * h]);
        let hits = hits(w, h);
        let contrast = |scale: &dyn Fn(usize) -> f32| {
            let img = eval::RgbImage::new(w as u32, h as u32, noise(w * h, 1, scale));
            block_contrast(&img, &reference, &hits).unwrap()
        };
        let flat = contrast(&|_| 0.2);
        assert!((flat - 1.0).abs() < 0.2, "flat {flat}");
        let ramp = contrast(&|i| 0.05 + 0.4 * (i % w) as f32 / w as f32);
        assert!((ramp - 1.0).abs() < 0.2, "ramp {ramp}");
        let blocky = contrast(&|i| if ((i % w) / 8 + (i / w) / 8) % 2 == 0 { 0.1 } else { 0.3 });
        assert!(blocky > 3.0, "blocky {blocky}");
    }

    /// The same for the face contrast, and it sees a jump at the faces that the spread of
    /// means hardly does: a level that changes smoothly across the image, in steps at every
    /// face (a staircase), spreads both partitions' means alike.
    #[test]
    fn face_contrast_is_one_without_blocks_and_above_with_them() {
        let (w, h) = (256, 256);
        let reference = eval::RgbImage::new(w as u32, h as u32, vec![[1.0; 3]; w * h]);
        // Faces 32 pixels long: a voxel face in a 1024² image is tens to hundreds.
        let hits = hits_of(w, h, 32);
        let img =
            |scale: &dyn Fn(usize) -> f32| eval::RgbImage::new(w as u32, h as u32, noise(w * h, 7, scale));
        let faces = |scale: &dyn Fn(usize) -> f32| face_contrast(&img(scale), &reference, &hits).unwrap();
        let flat = faces(&|_| 0.2);
        assert!((flat - 1.0).abs() < 0.25, "flat {flat}");
        let ramp = faces(&|i| 0.05 + 0.4 * (i % w) as f32 / w as f32);
        assert!((ramp - 1.0).abs() < 0.25, "ramp {ramp}");
        let blocky = faces(&|i| if ((i % w) / 32 + (i / w) / 32) % 2 == 0 { 0.1 } else { 0.3 });
        assert!(blocky > 3.0, "blocky {blocky}");
        // A staircase: the level steps up by 50 % at each face along x, over the whole width.
        let stairs = |i: usize| 0.05 * 1.5f32.powi(((i % w) / 32) as i32);
        let stairs_faces = faces(&stairs);
        let stairs_means = block_contrast(&img(&stairs), &reference, &hits).unwrap();
        assert!(stairs_faces > 1.5, "staircase: face contrast {stairs_faces}");
        assert!(stairs_means < 1.2, "staircase: spread of means {stairs_means}");
    }
}

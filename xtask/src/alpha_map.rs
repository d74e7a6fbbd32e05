//! `render --guide learn --alpha-map`: the mixture weight the learning guide ended with, as a
//! picture of what the camera sees. Each pixel shows the alpha of its first hit's voxel (the
//! learn pass's choice, `tracer::render::TOTALS_ALPHA`), so a reader sees which surfaces fell
//! back to BSDF sampling and which trust the guide, and where surfaces that see different
//! light share one voxel's weight (a rock on the sand).
//!
//! The pixel's point is found as the viewer finds it (`view::overlay`): the pixel centre's
//! camera ray through the CPU twin of the BVH, without the learning guide's lookup jitter, so
//! near a voxel face a vertex may read the neighbouring voxel's alpha instead.

use anyhow::{Context, Result};
use std::path::Path;

/// What one pixel's first hit is.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Hit {
    Miss,
    Outside,
    /// The alpha of the hit's voxel and axis.
    Alpha(f32),
}

/// Per candidate alpha (and "other" last), the share of the pixels whose first hit is in the
/// grid.
pub struct AlphaShares(pub Vec<(f32, f64)>);

impl std::fmt::Display for AlphaShares {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let parts: Vec<String> = self
            .0
            .iter()
            .map(|(a, s)| match a.is_nan() {
                true => format!("not yet learned: {:.1} %", 100.0 * s),
                false => format!("{a:.3}: {:.1} %", 100.0 * s),
            })
            .collect();
        write!(f, "{}", parts.join(", "))
    }
}

/// Writes the alpha map of `totals` (the learner's record totals, read back) for the camera
/// `cam` at `size` to `path` (PNG: viridis from 0 to the largest candidate, grey outside the
/// grid, black where the ray leaves the scene) and returns the pixels' shares per alpha.
pub fn write(
    path: &Path,
    scene: &scene::Scene,
    cam: &scene::Camera,
    size: (u32, u32),
    grid: &voxel::VoxelGrid,
    totals: &[f32],
) -> Result<AlphaShares> {
    let hits = first_hits(scene, cam, size, grid, totals);
    let max = tracer::training::MAX_ALPHA;
    let mut rgb = Vec::with_capacity(hits.len() * 3);
    for h in &hits {
        rgb.extend_from_slice(&match h {
            Hit::Miss => [0, 0, 0],
            Hit::Outside => [96, 96, 96],
            Hit::Alpha(a) => eval::errormap::viridis(a / max),
        });
    }
    eval::image::write_png_rgb8(path, size.0, size.1, &rgb)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(shares(&hits))
}

fn first_hits(
    scene: &scene::Scene,
    cam: &scene::Camera,
    (w, h): (u32, u32),
    grid: &voxel::VoxelGrid,
    totals: &[f32],
) -> Vec<Hit> {
    use tracer::render::{TOTALS_ALPHA, TOTALS_PER_VOXEL};
    let bvh = tracer::Bvh::build(&scene.triangles);
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let d = tracer::render::camera_dir(cam, (w, h), x as f32 + 0.5, y as f32 + 0.5);
            let Some(hit) = bvh.intersect(cam.position, d, f32::INFINITY) else {
                out.push(Hit::Miss);
                continue;
            };
            let Some(v) = crate::view::overlay::voxel_index(grid, cam.position + d * hit.t) else {
                out.push(Hit::Outside);
                continue;
            };
            out.push(Hit::Alpha(totals[TOTALS_PER_VOXEL * v + TOTALS_ALPHA]));
        }
    }
    out
}

fn shares(hits: &[Hit]) -> AlphaShares {
    let candidates: Vec<f32> = (0..tracer::training::ALPHAS).map(tracer::training::alpha).collect();
    let mut counts = vec![0usize; candidates.len() + 1];
    let mut inside = 0usize;
    for h in hits {
        if let Hit::Alpha(a) = h {
            inside += 1;
            let i = candidates.iter().position(|c| c == a).unwrap_or(candidates.len());
            counts[i] += 1;
        }
    }
    let mut out: Vec<(f32, f64)> =
        candidates.iter().zip(&counts).map(|(&a, &c)| (a, c as f64 / inside.max(1) as f64)).collect();
    out.push((f32::NAN, counts[candidates.len()] as f64 / inside.max(1) as f64));
    AlphaShares(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_count_each_candidate_and_the_rest() {
        let hits =
            [Hit::Alpha(0.0), Hit::Alpha(0.9), Hit::Alpha(0.9), Hit::Alpha(0.5), Hit::Miss, Hit::Outside];
        let s = shares(&hits).0;
        assert_eq!(s.len(), tracer::training::ALPHAS as usize + 1);
        assert_eq!(s[0], (0.0, 0.25));
        assert_eq!(s[tracer::training::ALPHAS as usize - 1], (0.9, 0.5));
        assert_eq!(s.last().unwrap().1, 0.25, "0.5 is not a candidate");
    }
}

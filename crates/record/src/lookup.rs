//! Which voxel's record guides a vertex, for the learning guide: the filtered lookup (the Rust
//! twin of `record_lookup_offset` in `shaders/record.wgsl`).
//!
//! # Why
//!
//! The nearest voxel's record puts voxel-sized blocks into a guided image: the guide's density
//! jumps at every voxel face. The learning guide instead jitters the lookup point uniformly over
//! a box around the vertex, projected onto its tangent plane (along the normal the box only
//! reached voxels off the surface, whose records describe other light), and takes the record of
//! the voxel the point lands in. Over the jitter that is a filter of the records along the
//! surface. It stays exact because the choice does not depend on the direction: sampling, pdf,
//! MIS and the training sample all use the record chosen.
//!
//! # The width
//!
//! The learner trains the record it looked up, so a record's samples come from the points
//! whose jittered lookup landed in its voxel: the records are filtered by the same box before
//! the lookup filters them again. A record also averages its voxel (a one-voxel box). Along
//! each tangent axis the field the tracer samples with is then the light field blurred by the
//! voxel and by two jitter boxes of width `w` (voxels), a spread (variance) of
//! `(1 + 2 w^2) / 12` voxel². Linear interpolation between voxel means, the usual
//! reconstruction, spreads `2 / 12`; `w = 1 / sqrt(2)` gives that. The one-voxel box used
//! before spread `3 / 12`, a blur beyond the usual reconstruction: under water (1024², 30
//! frames, 8 seeds) this width's MSE without the 0.1 % worst pixels is 0.971 [0.951, 0.991]
//! of the one-voxel box's (ARCHITECTURE.md § 3.10, *Filtered lookup*).
//!
//! The tests draw the lookup on the GPU and check it against [`lookup_offset`] and, for
//! a normal along an axis, the chosen voxels against [`axis_cell_probability`] by chi-square
//! (`crates/gpu/tests/record.rs`).

use glam::Vec3;

/// The jitter box's width along each axis, in voxels: `1 / sqrt(2)`, the f32 nearest it.
pub const LOOKUP_WIDTH: f32 = std::f32::consts::FRAC_1_SQRT_2;

/// The offset from a vertex to its record's lookup point: `u` three uniform numbers in [0, 1),
/// `n` the unit shading normal, `voxel` the voxel's size. The box's jitter less its component
/// along `n`. The same arithmetic, in the same order, as the WGSL.
pub fn lookup_offset(u: Vec3, n: Vec3, voxel: Vec3) -> Vec3 {
    let j = LOOKUP_WIDTH * (u - Vec3::splat(0.5)) * voxel;
    j - n * j.dot(n)
}

/// For a normal along a grid axis, the probability that a vertex at coordinate `x` (in voxels,
/// along one of the two tangent axes) looks up the cell `cell` (the integer part of the lookup
/// point's coordinate): the box `[x - w / 2, x + w / 2]`'s overlap with `[cell, cell + 1)`, over
/// `w`. Along the normal the lookup point does not move. The tangent axes are independent, so a
/// voxel's probability is the product of the two.
pub fn axis_cell_probability(x: f64, cell: i64) -> f64 {
    let w = f64::from(LOOKUP_WIDTH);
    let (lo, hi) = (x - 0.5 * w, x + 0.5 * w);
    let (c0, c1) = (cell as f64, cell as f64 + 1.0);
    (hi.min(c1) - lo.max(c0)).max(0.0) / w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_offset_lies_in_the_tangent_plane_within_the_box() {
        let voxel = Vec3::new(0.5, 1.0, 2.0);
        let grid =
            |k: usize| Vec3::new((k % 4) as f32 / 3.0, ((k / 4) % 4) as f32 / 3.0, (k / 16) as f32 / 3.0);
        for n in [Vec3::new(1.0, 2.0, -2.0).normalize(), Vec3::new(0.0, 0.6, 0.8)] {
            for u in (0..64).map(grid) {
                let o = lookup_offset(u, n, voxel);
                assert!(o.dot(n).abs() < 1e-6, "normal {n}, u {u}: {o} leaves the plane");
            }
        }
        // Along an axis normal: the box's jitter in the two other axes, each within
        // w / 2 of a voxel.
        for u in (0..64).map(grid) {
            let o = lookup_offset(u, Vec3::Z, voxel);
            assert_eq!(o.z, 0.0);
            let half = 0.5 * LOOKUP_WIDTH * voxel;
            assert!(o.x.abs() <= half.x && o.y.abs() <= half.y, "u {u}: {o}");
            assert_eq!(
                (o.x, o.y),
                (LOOKUP_WIDTH * (u.x - 0.5) * voxel.x, LOOKUP_WIDTH * (u.y - 0.5) * voxel.y)
            );
        }
    }

    #[test]
    fn axis_cell_probabilities_sum_to_one() {
        for x in [0.0, 0.1, 0.35, 0.5, 0.9, 0.999] {
            let total: f64 = (-2..=2).map(|c| axis_cell_probability(x, c)).sum();
            assert!((total - 1.0).abs() < 1e-12, "x {x}: {total}");
        }
        // The middle of a voxel keeps its own record: the box is narrower than the voxel.
        assert_eq!(axis_cell_probability(0.5, 0), 1.0);
    }
}

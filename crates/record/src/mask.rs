//! Hemisphere mask: which bins hold at least one direction above the
//! surface of shading normal `n`.
//!
//! A bin is masked (weight 0) only when every direction in it has
//! `dot(dir, n) <= 0`. Bins that straddle the horizon keep their full weight:
//! the guide still samples uniformly over the whole bin, so its pdf stays
//! exactly `weight / total / (4 pi / 128)`; samples that land below the
//! horizon contribute zero in the tracer, which is exact (not biased), only
//! wasted. In fact unbiasedness does not depend on the mask at all (the
//! defensive BSDF component covers every direction the integrand can reach);
//! what matters is that sampling and pdf use the same mask, which they do by
//! calling the same function.
//!
//! # The exact maximum of `dot(dir, n)` over a bin
//!
//! Write `dir = (sin t cos phi, cos t, sin t sin phi)`. For fixed `t`,
//! `dot = sin t * (n_x cos phi + n_z sin phi) + n_y cos t`, and `sin t >= 0`,
//! so the best `phi` does not depend on `t`: the sector's
//! `R = max_phi (n_x cos phi + n_z sin phi)`, which is `|n_xz|` when `n`'s
//! azimuth lies in the sector and otherwise the larger of the two edge values
//! (on an arc of `pi / 8` that misses the maximum of a cosine, the maximum is
//! at an end). Then `f(t) = R sin t + n_y cos t` over the row
//! `t in [t_p, t_p+1]`. The set where `f > 0` is one interval of
//! `t in [0, pi]` that is either at least `pi / 2` long (`R >= 0`) or contains
//! a pole (`R < 0`); every row is shorter than `pi / 2` (the longest, the
//! polar caps, span `acos(3/4) = 0.72`) and the poles are row edges, so a row
//! meets that interval exactly when `f > 0` at one of its two edges.
//!
//! So: bin (row `p`, sector `a`) is kept iff `f_a(t_p) > 0 || f_a(t_p+1) > 0`,
//! with `f_a(t_k) = R_a sin t_k + n_y cos t_k` at the 9 row edges: 16 x 9
//! multiply-adds per normal, no trigonometry (edge sines and cosines are
//! constants). This is exact up to f32 rounding; a rounding error can only
//! flip bins whose best direction is within ~1e-7 of the horizon, whose
//! directions all have `cos <= ~1e-7` (and, as said above, exactness of the
//! estimator does not depend on it). Axis-aligned normals (the common case
//! in the scenes) give exact zeros at the tangent bins, which are masked.

use glam::Vec3;

use crate::bins::{
    AZIMUTH_BINS, BIN_COUNT, POLAR_BINS, azimuth_sector, bin_index, row_edge_cos, row_edge_sin, sector_edge,
    to_record_frame,
};

/// 128 bits, bin `b` at bit `b % 32` of word `b / 32` (WGSL: `vec4u`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct BinMask(pub [u32; 4]);

impl BinMask {
    pub const NONE: Self = Self([0; 4]);
    pub const ALL: Self = Self([u32::MAX; 4]);

    #[inline]
    pub fn contains(&self, bin: u32) -> bool {
        let bin = bin % BIN_COUNT;
        (self.0[(bin / 32) as usize] >> (bin % 32)) & 1 != 0
    }

    #[inline]
    pub fn insert(&mut self, bin: u32) {
        let bin = bin % BIN_COUNT;
        self.0[(bin / 32) as usize] |= 1 << (bin % 32);
    }

    pub fn count(&self) -> u32 {
        self.0.iter().map(|w| w.count_ones()).sum()
    }
}

/// `R_a` of the module docs: the largest `n_x cos phi + n_z sin phi` over
/// sector `a`.
#[inline]
pub fn sector_reach(n: Vec3, a: u32, n_sector: u32, n_xz_len: f32) -> f32 {
    if a == n_sector {
        n_xz_len
    } else {
        let e0 = sector_edge(a);
        let e1 = sector_edge(a + 1);
        (n.x * e0.x + n.z * e0.y).max(n.x * e1.x + n.z * e1.y)
    }
}

/// The bins with some direction strictly above the surface of (unit, world)
/// normal `n`. A zero or NaN normal keeps no bin.
pub fn hemisphere_mask(n: Vec3) -> BinMask {
    let n = to_record_frame(n);
    let mut mask = BinMask::NONE;
    let n_sector = azimuth_sector(n.x, n.z);
    let len = (n.x * n.x + n.z * n.z).sqrt();
    for a in 0..AZIMUTH_BINS {
        let r = sector_reach(n, a, n_sector, len);
        let mut above = r * row_edge_sin(0) + n.y * row_edge_cos(0) > 0.0;
        for p in 0..POLAR_BINS {
            let next = r * row_edge_sin(p + 1) + n.y * row_edge_cos(p + 1) > 0.0;
            if above || next {
                mask.insert(bin_index(p, a));
            }
            above = next;
        }
    }
    mask
}

/// The axis whose half-space the tracer masks with: the dominant component of the shading
/// normal and its sign, as 0..6 = +X, -X, +Y, -Y, +Z, -Z (ties go to the lower axis). Any
/// deterministic choice keeps the guide's pdf exact, because sampling and pdf use the same
/// mask; the axis masks cut no bin (bin edges lie on the axis planes), so a voxel's masked
/// totals can be computed once per axis instead of once per path vertex.
pub fn axis_of(n: Vec3) -> u32 {
    let a = n.abs();
    let k = if a.x >= a.y && a.x >= a.z {
        0
    } else if a.y >= a.z {
        1
    } else {
        2
    };
    2 * k + u32::from(n[k as usize] < 0.0)
}

/// The unit normal of axis `axis` (see [`axis_of`]).
pub fn axis_normal(axis: u32) -> Vec3 {
    let mut v = Vec3::ZERO;
    v[(axis / 2) as usize] = if axis % 2 == 0 { 1.0 } else { -1.0 };
    v
}

/// The cosine of bin `bin`'s centre ([`crate::bin_center`]) with axis normal `axis`, clamped
/// at 0: the factor by which the learning guide's cosine product weights a bin for a vertex
/// whose normal has dominant axis `axis`. Positive for exactly the bins of [`axis_mask`], so
/// the product keeps every bin the mask keeps and a lit masked record a positive total.
/// The dot product with an axis is one component of the centre, so the WGSL twin
/// (`record_axis_cos`) gives the same bits.
pub fn axis_cos(axis: u32, bin: u32) -> f32 {
    crate::bin_center(bin).dot(axis_normal(axis)).max(0.0)
}

/// [`hemisphere_mask`] of an axis normal, as constants: rows 0..4 or 4..8 for +-Z (the
/// record frame's pole), sector halves for +-Y (sectors around 0) and +-X (around 4)
/// (each 32-bit word holds two rows of 16 sectors).
pub fn axis_mask(axis: u32) -> BinMask {
    let rows = |w: u32| BinMask([w; 4]);
    match axis {
        0 => rows(0x00FF_00FF),
        1 => rows(0xFF00_FF00),
        2 => rows(0xF00F_F00F),
        3 => rows(0x0FF0_0FF0),
        4 => BinMask([u32::MAX, u32::MAX, 0, 0]),
        _ => BinMask([0, 0, u32::MAX, u32::MAX]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_masks_are_the_hemisphere_masks_of_the_axes() {
        for a in 0..6 {
            assert_eq!(axis_mask(a), hemisphere_mask(axis_normal(a)), "axis {a}");
            assert_eq!(axis_of(axis_normal(a)), a);
        }
        assert_eq!(axis_of(Vec3::new(0.5, -0.7, 0.5)), 3);
        assert_eq!(axis_of(Vec3::new(0.6, 0.6, 0.1)), 0, "ties go to the lower axis");
    }

    #[test]
    fn axis_cosines_are_positive_on_exactly_the_axis_masks() {
        for a in 0..6 {
            for b in 0..128 {
                let c = axis_cos(a, b);
                assert_eq!(c > 0.0, axis_mask(a).contains(b), "axis {a} bin {b}: cos {c}");
                assert!(c <= 1.0);
            }
        }
    }

    #[test]
    fn axis_normals_keep_exactly_the_upper_half() {
        // n = +Z (the pole): rows 0..4 (cos > 0 somewhere), rows 4..8 masked
        // (row 4's best direction is on the equator, cos = 0).
        let m = hemisphere_mask(Vec3::Z);
        assert_eq!(m.count(), 64);
        for b in 0..128 {
            assert_eq!(m.contains(b), b < 64, "bin {b}");
        }
        let m = hemisphere_mask(-Vec3::Z);
        for b in 0..128 {
            assert_eq!(m.contains(b), b >= 64, "bin {b}");
        }
        // n = +Y (phi = 0): sectors 12..16 and 0..4 (phi within 90 degrees of 0).
        let m = hemisphere_mask(Vec3::Y);
        for b in 0..128 {
            let a = b % 16;
            assert_eq!(m.contains(b), !(4..12).contains(&a), "bin {b}");
        }
        // n = +X (phi = pi / 2): sectors 0..8.
        let m = hemisphere_mask(Vec3::X);
        for b in 0..128 {
            let a = b % 16;
            assert_eq!(m.contains(b), a < 8, "bin {b}");
        }
        assert_eq!(hemisphere_mask(Vec3::ZERO), BinMask::NONE);
        assert_eq!(hemisphere_mask(Vec3::NAN), BinMask::NONE);
    }
}

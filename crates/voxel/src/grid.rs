//! The voxel grid: a box split into `dims` voxels, possibly non-cubic.
//!
//! Layout (shared with the GPU): voxel `[x, y, z]` is element `x + dims[0] * (y + dims[1] * z)`,
//! x fastest, then y, then z.
//!
//! Voxel boundaries ("planes") are `min + extent * i / n` evaluated in f64 and rounded to f32
//! once, with plane 0 exactly `bounds.min` and plane n exactly `bounds.max`, so voxels tile the
//! box without gaps or overlaps and every query here agrees with [`VoxelGrid::voxel_bounds`].
//! The GPU's `floor((p - min) / size)` can disagree only for points within an f32 rounding of
//! a plane.

use std::fmt;

use glam::Vec3;
use scene::{Aabb, Scene};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VoxelGrid {
    pub bounds: Aabb,
    pub dims: [u32; 3],
}

/// Why a grid cannot be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GridError {
    /// Every axis needs at least one voxel.
    ZeroDim {
        dims: [u32; 3],
    },
    /// The GPU indexes voxels with a u32.
    TooManyVoxels {
        dims: [u32; 3],
    },
    NonFiniteBounds {
        bounds: Aabb,
    },
    /// `max <= min` on an axis (use [`VoxelGrid::padded`] for flat or empty scenes).
    EmptyExtent {
        bounds: Aabb,
    },
}

impl fmt::Display for GridError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GridError::ZeroDim { dims } => {
                write!(f, "voxel grid dims {dims:?}: every axis needs at least 1 voxel")
            }
            GridError::TooManyVoxels { dims } => {
                write!(f, "voxel grid dims {dims:?}: more than {} voxels", u32::MAX)
            }
            GridError::NonFiniteBounds { bounds } => {
                write!(f, "voxel grid bounds {:?}..{:?} are not finite", bounds.min, bounds.max)
            }
            GridError::EmptyExtent { bounds } => {
                write!(f, "voxel grid bounds {:?}..{:?} have no extent on some axis", bounds.min, bounds.max)
            }
        }
    }
}

impl std::error::Error for GridError {}

/// Linear index of voxel `c` in a grid of `dims` (x fastest, then y, then z).
pub fn linear_index(dims: [u32; 3], c: [u32; 3]) -> usize {
    debug_assert!((0..3).all(|k| c[k] < dims[k]), "voxel {c:?} outside dims {dims:?}");
    c[0] as usize + dims[0] as usize * (c[1] as usize + dims[1] as usize * c[2] as usize)
}

/// Inverse of [`linear_index`].
pub fn coords(dims: [u32; 3], linear: usize) -> [u32; 3] {
    let (dx, dy) = (dims[0] as usize, dims[1] as usize);
    [(linear % dx) as u32, (linear / dx % dy) as u32, (linear / (dx * dy)) as u32]
}

impl VoxelGrid {
    /// A grid over exactly `bounds`; geometry on the bounds is inside (voxels are closed).
    pub fn new(bounds: Aabb, dims: [u32; 3]) -> Result<Self, GridError> {
        if dims.contains(&0) {
            return Err(GridError::ZeroDim { dims });
        }
        if dims.iter().map(|&d| d as u64).product::<u64>() > u32::MAX as u64 {
            return Err(GridError::TooManyVoxels { dims });
        }
        if bounds.is_empty() {
            return Err(GridError::EmptyExtent { bounds });
        }
        if !(bounds.min.is_finite() && bounds.max.is_finite()) {
            return Err(GridError::NonFiniteBounds { bounds });
        }
        if bounds.min.cmpge(bounds.max).any() {
            return Err(GridError::EmptyExtent { bounds });
        }
        Ok(VoxelGrid { bounds, dims })
    }

    /// A grid over `bounds` grown by 1e-4 of its largest extent (at least 1e-5, and at least a
    /// few f32 ulps of the coordinates), so a flat axis gets a thin slab rather than an error.
    pub fn padded(bounds: Aabb, dims: [u32; 3]) -> Result<Self, GridError> {
        // Empty first: `Aabb::EMPTY` (a scene without geometry) is infinite too.
        if bounds.is_empty() {
            return Err(GridError::EmptyExtent { bounds });
        }
        if !(bounds.min.is_finite() && bounds.max.is_finite()) {
            return Err(GridError::NonFiniteBounds { bounds });
        }
        let pad = (1e-4 * bounds.extent().max_element()).max(1e-5);
        let ulp = |x: f32| {
            let a = x.abs();
            f32::from_bits(a.to_bits() + 1) - a
        };
        let grow = |lo: f32, hi: f32| {
            let p = pad.max(4.0 * ulp(lo).max(ulp(hi)));
            (lo - p, hi + p)
        };
        let (mut min, mut max) = (bounds.min, bounds.max);
        for k in 0..3 {
            (min[k], max[k]) = grow(bounds.min[k], bounds.max[k]);
        }
        VoxelGrid::new(Aabb::new(min, max), dims)
    }

    /// The grid a scene asks for: its bounds (grown to cover every finite triangle, in case
    /// they disagree) padded, split into `settings.voxel_dims`.
    pub fn for_scene(scene: &Scene) -> Result<Self, GridError> {
        let mut bounds = scene.bounds;
        for t in &scene.triangles {
            for p in t.p {
                if p.is_finite() {
                    bounds.grow(p);
                }
            }
        }
        VoxelGrid::padded(bounds, scene.settings.voxel_dims)
    }

    /// Nominal voxel size, `extent / dims`; individual voxels differ by f32 rounding.
    pub fn voxel_size(&self) -> Vec3 {
        self.bounds.extent() / Vec3::new(self.dims[0] as f32, self.dims[1] as f32, self.dims[2] as f32)
    }

    pub fn count(&self) -> usize {
        self.dims.iter().map(|&d| d as usize).product()
    }

    pub fn linear_index(&self, c: [u32; 3]) -> usize {
        linear_index(self.dims, c)
    }

    pub fn coords(&self, linear: usize) -> [u32; 3] {
        coords(self.dims, linear)
    }

    /// Boundary `i` (0..=dims[axis]) along `axis`.
    pub fn plane(&self, axis: usize, i: u32) -> f32 {
        let n = self.dims[axis];
        let (lo, hi) = (self.bounds.min[axis], self.bounds.max[axis]);
        if i == 0 {
            lo
        } else if i >= n {
            hi
        } else {
            (lo as f64 + (hi as f64 - lo as f64) * i as f64 / n as f64) as f32
        }
    }

    /// Closed box of voxel `c`; neighbours share their faces exactly.
    pub fn voxel_bounds(&self, c: [u32; 3]) -> Aabb {
        let lo = Vec3::new(self.plane(0, c[0]), self.plane(1, c[1]), self.plane(2, c[2]));
        let hi = Vec3::new(self.plane(0, c[0] + 1), self.plane(1, c[1] + 1), self.plane(2, c[2] + 1));
        Aabb::new(lo, hi)
    }

    pub fn voxel_center(&self, c: [u32; 3]) -> Vec3 {
        self.voxel_bounds(c).center()
    }

    /// The voxel containing `p`: voxels are half-open `[plane i, plane i+1)` except that the
    /// last one also owns the max face. `None` outside the bounds or for NaN.
    pub fn voxel_of(&self, p: Vec3) -> Option<[u32; 3]> {
        let inside = (0..3).all(|k| p[k] >= self.bounds.min[k] && p[k] <= self.bounds.max[k]);
        inside.then(|| self.voxel_of_clamped(p))
    }

    /// [`VoxelGrid::voxel_of`] of `p` clamped to the bounds; a NaN coordinate maps to 0.
    pub fn voxel_of_clamped(&self, p: Vec3) -> [u32; 3] {
        std::array::from_fn(|k| self.cell(k, p[k]))
    }

    /// Range (inclusive) of voxels whose closed boxes meet the closed box `b`, or `None` when
    /// `b` misses the grid. A box ending exactly on a plane reaches the voxels on both sides.
    pub fn voxels_touching(&self, b: &Aabb) -> Option<([u32; 3], [u32; 3])> {
        let (g, mut lo, mut hi) = (&self.bounds, [0; 3], [0; 3]);
        for k in 0..3 {
            // Written so that NaN misses.
            if !(b.min[k] <= g.max[k] && b.max[k] >= g.min[k] && b.min[k] <= b.max[k]) {
                return None;
            }
            let mut i = self.cell(k, b.min[k]);
            while i > 0 && self.plane(k, i) >= b.min[k] {
                i -= 1;
            }
            lo[k] = i;
            hi[k] = self.cell(k, b.max[k]);
        }
        Some((lo, hi))
    }

    /// Largest voxel index `i` along `axis` with `plane(i) <= x`, clamped to the grid.
    fn cell(&self, axis: usize, x: f32) -> u32 {
        let n = self.dims[axis].max(1);
        let (lo, hi) = (self.bounds.min[axis] as f64, self.bounds.max[axis] as f64);
        let t = ((x as f64 - lo) / (hi - lo) * n as f64).floor();
        // `as` saturates and maps NaN to 0.
        let mut i = (t.max(0.0) as u32).min(n - 1);
        while i > 0 && self.plane(axis, i) > x {
            i -= 1;
        }
        while i + 1 < n && self.plane(axis, i + 1) <= x {
            i += 1;
        }
        i
    }
}

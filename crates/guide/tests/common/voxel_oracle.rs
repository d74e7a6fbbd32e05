//! The GPU voxelizer's checks against the exact CPU oracle `voxel::voxelize`, shared by
//! voxelize_oracle.rs, voxelize_input.rs, voxelize_precision.rs and tri_box.rs: one voxelizer
//! per supersampling and precision, the tolerance for rounding, the explained differences, and
//! the hard grids and the random source of the hand-made cases.
//!
//! A difference is tolerated only where rounding can explain it: the
//! triangles involved pass within `DELTA_REL` (f32; `DELTA_REL_F64` for f64),
//! relative to the grid's size and coordinates, of the voxel's boundary, checked on the CPU with the exact
//! overlap test on the voxel grown / shrunk by that distance, and none of the
//! tests the GPU does exactly (bounding boxes against planes, a vertex inside
//! the voxel, the position of a triangle flat along an axis) decides the case.
//! So a triangle lying in a voxel face must tag both sides, exactly. Every
//! difference is listed (voxel, GPU bits, CPU bits, the triangles involved
//! with their `triangle_voxels` and how far they pass from / reach into it).

use std::fmt::Write as _;
use std::sync::OnceLock;

use glam::Vec3;
use gpu::sampling::Rng;
use gpu::testing::ctx;
use guide::voxelize::DEFAULT_SUPERSAMPLE;
use guide::{GpuVoxelizer, Precision, VoxelizeSettings, VoxelizeStats};
use scene::Aabb;
use voxel::{
    EMITTER, OCCUPIED, VoxelGrid, VoxelTags, describe, triangle_box_overlap, triangle_voxels, voxelize,
};

pub type Tri = ([Vec3; 3], bool);

/// Differences are tolerated within this fraction of the grid's size (or of
/// its largest coordinate, if larger) of a voxel's boundary: f32 tests.
const DELTA_REL: f32 = 1e-5;
/// The same for the f64 test, whose error is ~1e-15 relative.
const DELTA_REL_F64: f32 = 1e-9;

pub fn v(x: f32, y: f32, z: f32) -> Vec3 {
    Vec3::new(x, y, z)
}

/// The precisions this device can run: F32 always, F64 with `SHADER_F64`.
pub fn precisions() -> Vec<Precision> {
    let mut p = vec![Precision::F32];
    if ctx().has(gpu::wgpu::Features::SHADER_F64) {
        p.push(Precision::F64);
    } else {
        eprintln!("note: {} lacks SHADER_F64; only the f32 test runs", ctx().info);
    }
    p
}

pub fn voxelizer(supersample: u32, precision: Precision) -> &'static GpuVoxelizer {
    static V: [[OnceLock<GpuVoxelizer>; 3]; 17] = [const { [const { OnceLock::new() }; 3] }; 17];
    V[supersample as usize][precision as usize].get_or_init(|| {
        GpuVoxelizer::new(ctx(), VoxelizeSettings { supersample, precision })
            .unwrap_or_else(|e| panic!("voxelizer at supersample {supersample}, {precision:?}: {e}"))
    })
}

/// The tolerance distance for `grid` and the test's precision.
fn delta(grid: &VoxelGrid, precision: Precision) -> f32 {
    let b = grid.bounds;
    let scale = b.extent().max_element().max(b.min.abs().max_element()).max(b.max.abs().max_element());
    let rel = if precision == Precision::F64 { DELTA_REL_F64 } else { DELTA_REL };
    rel * scale
}

pub fn grown(b: &Aabb, d: f32) -> Aabb {
    Aabb::new(b.min - Vec3::splat(d), b.max + Vec3::splat(d))
}

/// Axes along which the triangle is flat (all three vertices share the
/// coordinate). Along those the GPU's decisions are exact comparisons of the
/// coordinate with the voxel planes, so no rounding tolerance applies there.
fn flat_axes(tri: &[Vec3; 3]) -> [bool; 3] {
    std::array::from_fn(|k| tri[0][k] == tri[1][k] && tri[1][k] == tri[2][k])
}

/// `b` grown by `d` (shrunk for negative `d`) along the axes where `tri` is
/// not flat.
fn grown_for(tri: &[Vec3; 3], b: &Aabb, d: f32) -> Aabb {
    let mut out = *b;
    for (k, flat) in flat_axes(tri).into_iter().enumerate() {
        if !flat {
            out.min[k] -= d;
            out.max[k] += d;
        }
    }
    out
}

/// Whether the triangle's bounding box meets the closed box: the GPU decides
/// this exactly (comparisons of coordinates with planes).
fn bounds_meet(tri: &[Vec3; 3], b: &Aabb) -> bool {
    (0..3).all(|k| {
        let lo = tri[0][k].min(tri[1][k]).min(tri[2][k]);
        let hi = tri[0][k].max(tri[1][k]).max(tri[2][k]);
        lo <= b.max[k] && hi >= b.min[k]
    })
}

/// Whether a vertex lies in the closed box: also decided exactly on the GPU.
fn vertex_inside(tri: &[Vec3; 3], b: &Aabb) -> bool {
    tri.iter().any(|p| (0..3).all(|k| b.min[k] <= p[k] && p[k] <= b.max[k]))
}

/// Over-marking `b` is rounding when the triangle passes within `d` of it
/// (along its non-flat axes) and nothing the GPU decides exactly rules it out.
pub fn over_mark_is_rounding(tri: &[Vec3; 3], b: &Aabb, d: f32) -> bool {
    bounds_meet(tri, b) && triangle_box_overlap(tri, &grown_for(tri, b, d))
}

/// Missing `b` is rounding when the triangle touches it only within `d` of
/// its boundary (along its non-flat axes) and with no vertex in it.
pub fn miss_is_rounding(tri: &[Vec3; 3], b: &Aabb, d: f32) -> bool {
    !vertex_inside(tri, b) && !triangle_box_overlap(tri, &grown_for(tri, b, -d))
}

/// Smallest growth in [0, max] of `b` at which the triangle overlaps it
/// (bisection; `None` if not even at `max`): how far the triangle passes from
/// a voxel it misses.
pub fn gap(tri: &[Vec3; 3], b: &Aabb, max: f32) -> Option<f32> {
    if !triangle_box_overlap(tri, &grown(b, max)) {
        return None;
    }
    let (mut lo, mut hi) = (0.0f32, max);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if triangle_box_overlap(tri, &grown(b, mid)) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// Largest shrinking in [0, half the box's smallest side] of `b`, along the
/// triangle's non-flat axes, at which the triangle still overlaps it: how deep
/// the triangle reaches into a voxel.
pub fn depth(tri: &[Vec3; 3], b: &Aabb) -> f32 {
    let (mut lo, mut hi) = (0.0f32, 0.5 * b.extent().min_element());
    if triangle_box_overlap(tri, &grown_for(tri, b, -hi)) {
        return hi;
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if triangle_box_overlap(tri, &grown_for(tri, b, -mid)) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// One GPU/CPU difference, explained.
pub struct Difference {
    pub voxel: [u32; 3],
    pub gpu: u32,
    pub cpu: u32,
    /// Within rounding distance (see the module docs).
    pub tolerated: bool,
    pub text: String,
}

fn describe_triangle(grid: &VoxelGrid, tris: &[Tri], i: usize, voxel: [u32; 3]) -> String {
    let (p, emissive) = tris[i];
    let b = grid.voxel_bounds(voxel);
    let vox = triangle_voxels(grid, &p);
    let shown = if vox.len() <= 12 { format!("{vox:?}") } else { format!("{} voxels", vox.len()) };
    let relation = if vox.contains(&voxel) {
        format!("reaches {:.3e} into the voxel", depth(&p, &b))
    } else {
        match gap(&p, &b, b.extent().max_element()) {
            Some(g) => format!("passes {g:.3e} from the voxel"),
            None => "passes more than a voxel from it".into(),
        }
    };
    format!(
        "      triangle {i}{} {:?}: {relation}; triangle_voxels {} (contains {voxel:?}: {})",
        if emissive { " (emissive)" } else { "" },
        p.map(|q| q.to_array()),
        shown,
        vox.contains(&voxel)
    )
}

/// Every difference between the GPU's and the CPU's tags, with the triangles
/// involved and whether f32 rounding explains it.
pub fn explain(
    grid: &VoxelGrid,
    tris: &[Tri],
    gpu: &VoxelTags,
    cpu: &VoxelTags,
    precision: Precision,
) -> Vec<Difference> {
    let d = delta(grid, precision);
    let mut out = Vec::new();
    for (c, g, k) in gpu.diff(cpu) {
        let b = grid.voxel_bounds(c);
        let mut tolerated = (g | k) & !(OCCUPIED | EMITTER) == 0;
        let mut text = format!(
            "  voxel {c:?} {:?}..{:?}: GPU {} ({g:#x}), CPU {} ({k:#x})\n",
            b.min.to_array(),
            b.max.to_array(),
            describe(g),
            describe(k)
        );
        for flag in [OCCUPIED, EMITTER] {
            if (g ^ k) & flag == 0 {
                continue;
            }
            let relevant = |i: &usize| flag == OCCUPIED || tris[*i].1;
            if g & flag != 0 {
                // Over-marked: some relevant triangle must pass within d of the voxel.
                let near: Vec<usize> = (0..tris.len())
                    .filter(relevant)
                    .filter(|&i| over_mark_is_rounding(&tris[i].0, &b, d))
                    .collect();
                let ok = !near.is_empty();
                tolerated &= ok;
                let _ = writeln!(
                    text,
                    "    {} marked by the GPU only: {}",
                    describe(flag),
                    if ok {
                        format!("tolerated, {} triangle(s) pass within {d:e} of the voxel", near.len())
                    } else {
                        format!(
                            "NOT explained: no triangle comes within {d:e} of the voxel \
                             without an exact test ruling it out"
                        )
                    }
                );
                let shown: Vec<usize> = if near.is_empty() {
                    // The nearest relevant triangles within a voxel, for the report.
                    (0..tris.len())
                        .filter(relevant)
                        .filter(|&i| triangle_box_overlap(&tris[i].0, &grown(&b, b.extent().max_element())))
                        .collect()
                } else {
                    near
                };
                for &i in shown.iter().take(6) {
                    let _ = writeln!(text, "{}", describe_triangle(grid, tris, i, c));
                }
            } else {
                // Missed: every relevant triangle that touches the voxel must touch it only
                // within d of its boundary.
                let touching: Vec<usize> = (0..tris.len())
                    .filter(relevant)
                    .filter(|&i| triangle_box_overlap(&tris[i].0, &b))
                    .collect();
                let deep: Vec<usize> =
                    touching.iter().copied().filter(|&i| !miss_is_rounding(&tris[i].0, &b, d)).collect();
                let ok = deep.is_empty();
                tolerated &= ok;
                let _ = writeln!(
                    text,
                    "    {} missed by the GPU: {}",
                    describe(flag),
                    if ok {
                        format!(
                            "tolerated, the {} triangle(s) touching it stay within {d:e} of its boundary",
                            touching.len()
                        )
                    } else {
                        format!(
                            "NOT explained: {} triangle(s) have a vertex in it or reach deeper \
                             than {d:e} into it",
                            deep.len()
                        )
                    }
                );
                for &i in touching.iter().take(6) {
                    let _ = writeln!(text, "{}", describe_triangle(grid, tris, i, c));
                }
            }
        }
        out.push(Difference { voxel: c, gpu: g, cpu: k, tolerated, text });
    }
    out
}

/// Voxelizes `tris` on the GPU and fails, listing every difference from the
/// oracle's `cpu` tags, unless they agree up to tolerated rounding. Returns
/// the GPU result, its stats and the number of tolerated differences.
pub fn check_with(
    name: &str,
    grid: &VoxelGrid,
    tris: &[Tri],
    cpu: &VoxelTags,
    supersample: u32,
    precision: Precision,
) -> (VoxelTags, VoxelizeStats, usize) {
    let c = ctx();
    let name = format!("{name} [{precision:?}, supersample {supersample}]");
    let (gpu_tags, stats) = voxelizer(supersample, precision)
        .run(c, grid, tris.iter().copied())
        .unwrap_or_else(|e| panic!("{name}: GPU voxelization failed: {e}"));
    assert_eq!(stats.precision, precision);
    let gpu = gpu_tags.read(c).unwrap_or_else(|e| panic!("{name}: readback failed: {e}"));
    let diffs = explain(grid, tris, &gpu, cpu, precision);
    let bad: Vec<&Difference> = diffs.iter().filter(|d| !d.tolerated).collect();
    let listing: String = diffs.iter().map(|d| d.text.as_str()).collect();
    if !bad.is_empty() {
        panic!(
            "{name} (dims {:?}, {} triangles): GPU and CPU tags differ in {} voxels, {} of them \
             not explained by rounding:\n{listing}",
            grid.dims,
            tris.len(),
            diffs.len(),
            bad.len()
        );
    }
    if !diffs.is_empty() {
        eprintln!("{name}: {} differences, all within rounding distance:\n{listing}", diffs.len());
    }
    for d in &diffs {
        assert!(d.gpu != d.cpu && d.voxel.iter().zip(grid.dims).all(|(&a, b)| a < b));
    }
    (gpu, stats, diffs.len())
}

/// [`check_with`] at the default supersampling in every precision the device
/// has; returns the last GPU result.
pub fn check(name: &str, grid: &VoxelGrid, tris: &[Tri]) -> VoxelTags {
    let cpu = voxelize(grid, tris.iter().copied());
    let mut last = None;
    for p in precisions() {
        let (tags, _, _) = check_with(name, grid, tris, &cpu, DEFAULT_SUPERSAMPLE, p);
        last = Some(tags);
    }
    last.expect("at least one precision")
}

/// Each triangle on its own (so no other triangle hides a miss), then all together.
pub fn check_each(name: &str, grid: &VoxelGrid, tris: &[Tri]) {
    for (i, t) in tris.iter().enumerate() {
        let tags = check(&format!("{name}, triangle {i}"), grid, &[*t]);
        assert!(
            tags.count_with(OCCUPIED) > 0 || triangle_voxels(grid, &t.0).is_empty(),
            "{name}: triangle {i} tagged nothing"
        );
    }
    check(&format!("{name}, all together"), grid, tris);
}

/// [0, 4]^3 in 4^3 voxels: planes at the integers, exactly.
pub fn grid4() -> VoxelGrid {
    VoxelGrid::new(Aabb::new(Vec3::ZERO, Vec3::splat(4.0)), [4, 4, 4]).unwrap()
}

/// Non-cubic voxels, planes at non-round coordinates.
pub fn odd_grid() -> VoxelGrid {
    VoxelGrid::new(Aabb::new(v(-1.3, 0.2, -0.7), v(2.1, 1.9, 3.3)), [7, 5, 9]).unwrap()
}

/// Far from the origin: coordinates around 1e3, voxels of ~0.1.
pub fn offset_grid() -> VoxelGrid {
    VoxelGrid::new(Aabb::new(v(1000.0, -2000.5, 500.25), v(1003.1, -1998.3, 501.9)), [29, 23, 17]).unwrap()
}

/// One voxel thick, long and thin voxels.
pub fn flat_grid() -> VoxelGrid {
    VoxelGrid::new(Aabb::new(v(-2.0, -0.1, 0.0), v(2.0, 0.1, 0.3)), [1, 17, 3]).unwrap()
}

/// Plane i of axis k as a coordinate.
pub fn pl(g: &VoxelGrid, k: usize, i: u32) -> f32 {
    g.plane(k, i)
}

pub struct Rand(Rng);

impl Rand {
    pub fn new(seed: u32) -> Self {
        Rand(Rng::new(seed, 7, 0x5eed))
    }
    pub fn f(&mut self) -> f32 {
        self.0.next_f32()
    }
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f()
    }
    pub fn unit(&mut self) -> Vec3 {
        loop {
            let p = v(self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0));
            let l = p.length();
            if l > 0.1 && l <= 1.0 {
                return p / l;
            }
        }
    }
    pub fn point_in(&mut self, b: &Aabb) -> Vec3 {
        v(self.range(b.min.x, b.max.x), self.range(b.min.y, b.max.y), self.range(b.min.z, b.max.z))
    }
}

//! The GPU voxelizer (`guide::voxelize`, `shaders/voxelize.wgsl`)
//! against the exact CPU oracle `voxel::voxelize`: the shipped scenes at their
//! own dims and at 32^3, and hand-made hard cases (slivers, tiny and
//! degenerate triangles, axis-aligned triangles, triangles in voxel faces and
//! in the grid's faces, emitters, a triangle spanning the grid, random
//! batches). Plus the WGSL triangle/box test against its Rust twin, and the
//! layouts of the structs shared with WGSL.
//!
//! Everything runs with the per-voxel triangle/box test in f32 and, where the
//! device has `SHADER_F64` (lavapipe does), in f64.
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
use std::path::PathBuf;
use std::sync::OnceLock;

use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use gpu::layout::shader_struct_layout;
use gpu::sampling::Rng;
use gpu::testing::ctx;
use guide::voxelize::{DEFAULT_SUPERSAMPLE, VOX_TRI_EMISSIVE, pack_triangles};
use guide::{GpuVoxelizer, Precision, VoxTriangle, VoxelizeParams, VoxelizeSettings, VoxelizeStats};
use scene::Aabb;
use voxel::{
    EMITTER, OCCUPIED, VoxelGrid, VoxelTags, describe, triangle_box_overlap, triangle_voxels, voxelize,
};

type Tri = ([Vec3; 3], bool);

/// Differences are tolerated within this fraction of the grid's size (or of
/// its largest coordinate, if larger) of a voxel's boundary: f32 tests.
const DELTA_REL: f32 = 1e-5;
/// The same for the f64 test, whose error is ~1e-15 relative.
const DELTA_REL_F64: f32 = 1e-9;

fn v(x: f32, y: f32, z: f32) -> Vec3 {
    Vec3::new(x, y, z)
}

/// The precisions this device can run: F32 always, F64 with `SHADER_F64`.
fn precisions() -> Vec<Precision> {
    let mut p = vec![Precision::F32];
    if ctx().has(gpu::wgpu::Features::SHADER_F64) {
        p.push(Precision::F64);
    } else {
        eprintln!("note: {} lacks SHADER_F64; only the f32 test runs", ctx().info);
    }
    p
}

fn voxelizer(supersample: u32, precision: Precision) -> &'static GpuVoxelizer {
    static V: [[OnceLock<GpuVoxelizer>; 3]; 17] = [const { [const { OnceLock::new() }; 3] }; 17];
    V[supersample as usize][precision as usize].get_or_init(|| {
        GpuVoxelizer::new(ctx(), VoxelizeSettings { supersample, precision })
            .unwrap_or_else(|e| panic!("voxelizer at supersample {supersample}, {precision:?}: {e}"))
    })
}

fn workspace_file(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..").join(rel)
}

/// The tolerance distance for `grid` and the test's precision.
fn delta(grid: &VoxelGrid, precision: Precision) -> f32 {
    let b = grid.bounds;
    let scale = b.extent().max_element().max(b.min.abs().max_element()).max(b.max.abs().max_element());
    let rel = if precision == Precision::F64 { DELTA_REL_F64 } else { DELTA_REL };
    rel * scale
}

fn grown(b: &Aabb, d: f32) -> Aabb {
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
fn over_mark_is_rounding(tri: &[Vec3; 3], b: &Aabb, d: f32) -> bool {
    bounds_meet(tri, b) && triangle_box_overlap(tri, &grown_for(tri, b, d))
}

/// Missing `b` is rounding when the triangle touches it only within `d` of
/// its boundary (along its non-flat axes) and with no vertex in it.
fn miss_is_rounding(tri: &[Vec3; 3], b: &Aabb, d: f32) -> bool {
    !vertex_inside(tri, b) && !triangle_box_overlap(tri, &grown_for(tri, b, -d))
}

/// Smallest growth in [0, max] of `b` at which the triangle overlaps it
/// (bisection; `None` if not even at `max`): how far the triangle passes from
/// a voxel it misses.
fn gap(tri: &[Vec3; 3], b: &Aabb, max: f32) -> Option<f32> {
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
fn depth(tri: &[Vec3; 3], b: &Aabb) -> f32 {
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
struct Difference {
    voxel: [u32; 3],
    gpu: u32,
    cpu: u32,
    /// Within rounding distance (see the module docs).
    tolerated: bool,
    text: String,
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
fn explain(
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
fn check_with(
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
fn check(name: &str, grid: &VoxelGrid, tris: &[Tri]) -> VoxelTags {
    let cpu = voxelize(grid, tris.iter().copied());
    let mut last = None;
    for p in precisions() {
        let (tags, _, _) = check_with(name, grid, tris, &cpu, DEFAULT_SUPERSAMPLE, p);
        last = Some(tags);
    }
    last.expect("at least one precision")
}

/// Each triangle on its own (so no other triangle hides a miss), then all together.
fn check_each(name: &str, grid: &VoxelGrid, tris: &[Tri]) {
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
fn grid4() -> VoxelGrid {
    VoxelGrid::new(Aabb::new(Vec3::ZERO, Vec3::splat(4.0)), [4, 4, 4]).unwrap()
}

/// Non-cubic voxels, planes at non-round coordinates.
fn odd_grid() -> VoxelGrid {
    VoxelGrid::new(Aabb::new(v(-1.3, 0.2, -0.7), v(2.1, 1.9, 3.3)), [7, 5, 9]).unwrap()
}

/// Far from the origin: coordinates around 1e3, voxels of ~0.1.
fn offset_grid() -> VoxelGrid {
    VoxelGrid::new(Aabb::new(v(1000.0, -2000.5, 500.25), v(1003.1, -1998.3, 501.9)), [29, 23, 17]).unwrap()
}

/// One voxel thick, long and thin voxels.
fn flat_grid() -> VoxelGrid {
    VoxelGrid::new(Aabb::new(v(-2.0, -0.1, 0.0), v(2.0, 0.1, 0.3)), [1, 17, 3]).unwrap()
}

/// Plane i of axis k as a coordinate.
fn pl(g: &VoxelGrid, k: usize, i: u32) -> f32 {
    g.plane(k, i)
}

struct Rand(Rng);

impl Rand {
    fn new(seed: u32) -> Self {
        Rand(Rng::new(seed, 7, 0x5eed))
    }
    fn f(&mut self) -> f32 {
        self.0.next_f32()
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f()
    }
    fn unit(&mut self) -> Vec3 {
        loop {
            let p = v(self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0));
            let l = p.length();
            if l > 0.1 && l <= 1.0 {
                return p / l;
            }
        }
    }
    fn point_in(&mut self, b: &Aabb) -> Vec3 {
        v(self.range(b.min.x, b.max.x), self.range(b.min.y, b.max.y), self.range(b.min.z, b.max.z))
    }
}

fn load_scene(file: &str) -> scene::Scene {
    let path = workspace_file(file);
    scene::load(&path, &Default::default()).unwrap_or_else(|e| panic!("loading {}: {e}", path.display()))
}

fn scene_case(file: &str, expect_dims: [u32; 3]) {
    let scene = load_scene(file);
    assert_eq!(scene.settings.voxel_dims, expect_dims, "{file}: the scene's voxel dims");
    let tris: Vec<Tri> = scene.triangles.iter().map(|t| (t.p, scene.is_emissive(t))).collect();
    let grid = VoxelGrid::for_scene(&scene).unwrap();
    for dims in [expect_dims, [32, 32, 32]] {
        let g = VoxelGrid::new(grid.bounds, dims).unwrap();
        let cpu = voxelize(&g, tris.iter().copied());
        for p in precisions() {
            for s in [DEFAULT_SUPERSAMPLE, 8] {
                let (tags, stats, tolerated) = check_with(file, &g, &tris, &cpu, s, p);
                eprintln!(
                    "{file} dims {dims:?} {p:?} supersample {s}: {} triangles, {} occupied, {} \
                     emitter voxels, {tolerated} tolerated differences; pass {} ({:?}, target {:?})",
                    stats.triangles,
                    tags.count_with(OCCUPIED),
                    tags.count_with(EMITTER),
                    stats.pass_ms().map_or("n/a".into(), |ms| format!("{ms:.3} ms")),
                    stats.timings.source,
                    stats.target_size
                );
                assert!(tags.count_with(OCCUPIED) > 0 && tags.count_with(EMITTER) > 0);
            }
        }
    }
}

#[test]
fn cornell_wall_matches_the_oracle() {
    scene_case("scenes/cornell-wall.glb", [13, 18, 13]);
}

#[test]
fn underwater_matches_the_oracle() {
    scene_case("scenes/underwater.glb", [11, 11, 11]);
}

#[test]
fn triangles_in_voxel_faces_tag_both_sides() {
    let g = grid4();
    let tris: Vec<Tri> = vec![
        // In z = 2, general position inside the face plane.
        ([v(0.3, 0.2, 2.0), v(2.7, 0.4, 2.0), v(0.5, 1.6, 2.0)], false),
        // In x = 1, edges on y = 1 and z = 3 planes.
        ([v(1.0, 1.0, 0.5), v(1.0, 1.0, 3.0), v(1.0, 3.5, 3.0)], false),
        // In y = 3: a full voxel face (both triangles of a quad).
        ([v(1.0, 3.0, 1.0), v(2.0, 3.0, 1.0), v(2.0, 3.0, 2.0)], false),
        ([v(1.0, 3.0, 1.0), v(2.0, 3.0, 2.0), v(1.0, 3.0, 2.0)], false),
        // In z = 1 with its hypotenuse through the voxel corners (2, 2), (1, 3), (3, 1).
        ([v(0.0, 0.0, 1.0), v(4.0, 0.0, 1.0), v(0.0, 4.0, 1.0)], false),
        // A voxel edge as a degenerate triangle: x = 2, y = 2, z in [0.5, 3.5].
        ([v(2.0, 2.0, 0.5), v(2.0, 2.0, 3.5), v(2.0, 2.0, 1.0)], false),
        // One vertex exactly on a voxel corner, the rest in one voxel.
        ([v(2.0, 2.0, 2.0), v(2.4, 2.3, 2.6), v(2.7, 2.1, 2.2)], false),
        // Only a vertex touches voxel corner (3, 3, 3) from outside the voxel (2, 2, 2).
        ([v(3.0, 3.0, 3.0), v(3.9, 3.2, 3.5), v(3.4, 3.8, 3.1)], false),
    ];
    check_each("grid4 face triangles", &g, &tris);
    // The oracle tags both sides: check that the test exercises it.
    let both = voxelize(&g, [tris[0]]);
    assert!(both.has([0, 0, 1], OCCUPIED) && both.has([0, 0, 2], OCCUPIED));

    let g = odd_grid();
    let (x2, y1, y3, z4) = (pl(&g, 0, 2), pl(&g, 1, 1), pl(&g, 1, 3), pl(&g, 2, 4));
    let (x5, z1, z7) = (pl(&g, 0, 5), pl(&g, 2, 1), pl(&g, 2, 7));
    let tris: Vec<Tri> = vec![
        ([v(-1.0, 0.5, z4), v(1.5, 0.7, z4), v(0.1, 1.8, z4)], false),
        ([v(x2, 0.3, -0.5), v(x2, 1.7, 0.4), v(x2, 0.9, 3.1)], false),
        ([v(x2, y1, z1), v(x5, y1, z1), v(x5, y3, z7)], false),
        ([v(0.0, y3, 0.0), v(1.9, y3, 0.1), v(0.4, y3, 2.9)], false),
        ([v(x2, y1, z4), v(x5, y3, z4), v(x2, y3, z4)], true),
    ];
    check_each("odd-grid face triangles", &g, &tris);
}

#[test]
fn triangles_in_the_grid_faces() {
    for g in [grid4(), odd_grid()] {
        let (lo, hi) = (g.bounds.min, g.bounds.max);
        let c = g.bounds.center();
        let e = g.bounds.extent();
        let tris: Vec<Tri> = vec![
            // Covering the min z face and the max x face completely.
            ([v(lo.x, lo.y, lo.z), v(hi.x, lo.y, lo.z), v(hi.x, hi.y, lo.z)], false),
            ([v(lo.x, lo.y, lo.z), v(hi.x, hi.y, lo.z), v(lo.x, hi.y, lo.z)], false),
            ([v(hi.x, lo.y, lo.z), v(hi.x, hi.y, lo.z), v(hi.x, c.y, hi.z)], true),
            // Part of the max y face, sticking out of the grid.
            ([v(c.x, hi.y, c.z), v(hi.x + e.x, hi.y, c.z), v(c.x, hi.y, hi.z + 0.5 * e.z)], false),
            // Just outside the max z face: tags nothing.
            (
                [
                    v(lo.x, lo.y, f32::from_bits(hi.z.to_bits() + 1)),
                    v(hi.x, lo.y, f32::from_bits(hi.z.to_bits() + 1)),
                    v(c.x, hi.y, f32::from_bits(hi.z.to_bits() + 1)),
                ],
                false,
            ),
            // Touching the grid only at its corner `hi`, from outside.
            ([hi, hi + v(1.0, 0.2, 0.3), hi + v(0.4, 1.0, 0.1)], false),
            // Along the min x / min y grid edge.
            ([v(lo.x, lo.y, lo.z), v(lo.x, lo.y, hi.z), v(lo.x, lo.y, c.z)], false),
            // Entirely outside.
            ([lo - e, lo - 0.5 * e, lo - v(0.1, 0.9, 0.3) * e], false),
        ];
        check_each(&format!("grid faces of {:?}", g.dims), &g, &tris);
    }
}

#[test]
fn axis_aligned_triangles() {
    let mut r = Rand::new(1);
    for g in [grid4(), odd_grid()] {
        let b = g.bounds;
        let mut tris = Vec::new();
        for axis in 0..3 {
            for n in 0..6 {
                // Right triangles with legs along the other two axes, at a random depth.
                let (a1, a2) = ((axis + 1) % 3, (axis + 2) % 3);
                let mut p = r.point_in(&b);
                let mut q = p;
                let mut s = p;
                let scale = if n < 3 { 0.1 } else { 0.6 };
                q[a1] += r.range(-1.0, 1.0) * scale * b.extent()[a1];
                s[a2] += r.range(-1.0, 1.0) * scale * b.extent()[a2];
                if n == 5 {
                    // At a plane.
                    let i = 1 + (r.f() * (g.dims[axis] - 1) as f32) as u32;
                    for t in [&mut p, &mut q, &mut s] {
                        t[axis] = g.plane(axis, i);
                    }
                }
                tris.push(([p, q, s], n % 2 == 0));
            }
        }
        check_each(&format!("axis-aligned in {:?}", g.dims), &g, &tris);
    }
}

#[test]
fn thin_slivers() {
    let mut r = Rand::new(2);
    for g in [grid4(), odd_grid()] {
        let b = g.bounds;
        let mut tris = Vec::new();
        for width in [1e-2f32, 1e-4, 1e-7, 0.0] {
            for _ in 0..5 {
                let a = r.point_in(&b);
                let dir = r.unit();
                let len = r.range(0.3, 1.0) * b.extent().length();
                let side = dir.cross(r.unit()).normalize();
                let t = r.range(0.0, 1.0);
                let p1 = a + dir * len;
                // Apex near the long edge: a "cap"; and a "needle" (two vertices close).
                tris.push(([a, p1, a + dir * len * t + side * width * len], false));
                tris.push(([a, p1, p1 + side * width * len], true));
            }
        }
        check_each(&format!("slivers in {:?}", g.dims), &g, &tris);
    }
}

#[test]
fn tiny_and_degenerate_triangles() {
    let mut r = Rand::new(3);
    for g in [grid4(), odd_grid()] {
        let b = g.bounds;
        let vs = g.voxel_size();
        let mut tris = Vec::new();
        for size in [1e-2f32, 1e-4, 1e-6] {
            for i in 0..4 {
                let mut a = r.point_in(&b);
                if i == 1 {
                    // A vertex on a voxel corner.
                    let c = g.voxel_of(a).unwrap();
                    a = g.voxel_bounds(c).min;
                } else if i == 2 {
                    // A vertex on a voxel edge.
                    let c = g.voxel_of(a).unwrap();
                    a.x = g.voxel_bounds(c).min.x;
                    a.z = g.voxel_bounds(c).max.z;
                }
                let d = vs * size;
                tris.push(([a, a + r.unit() * d, a + r.unit() * d], i % 2 == 1));
            }
        }
        // Points (on a corner, on a face, inside), segments, repeated vertices.
        let corner = g.voxel_bounds([1, 1, 1]).min;
        let inside = g.voxel_center([2, 1, 3]);
        let mut on_face = inside;
        on_face.y = g.voxel_bounds([2, 1, 3]).max.y;
        tris.push(([corner; 3], false));
        tris.push(([on_face; 3], true));
        tris.push(([inside; 3], false));
        let (p, q) = (r.point_in(&b), r.point_in(&b));
        tris.push(([p, q, p], false));
        tris.push(([p, q, 0.5 * (p + q)], false));
        tris.push(([corner, g.voxel_bounds([2, 3, 2]).max, corner], false));
        check_each(&format!("tiny in {:?}", g.dims), &g, &tris);
    }
}

#[test]
fn emitters_get_their_own_bit() {
    let g = odd_grid();
    let c = g.bounds.center();
    let tris: Vec<Tri> = vec![
        ([c + v(-0.9, -0.5, 0.1), c + v(0.8, -0.4, 0.0), c + v(0.0, 0.6, 0.2)], false),
        ([c + v(-0.9, -0.5, 0.3), c + v(0.8, -0.4, 0.2), c + v(0.0, 0.6, 0.4)], true),
        ([c + v(0.2, -0.8, -1.0), c + v(0.3, 0.7, -1.1), c + v(0.1, 0.1, 1.2)], true),
    ];
    let tags = check("emitters", &g, &tris);
    assert!(tags.count_with(OCCUPIED | EMITTER) > 0);
    assert!(tags.count_with(OCCUPIED) > tags.count_with(EMITTER));
    assert_eq!(tags.bits.iter().filter(|&&b| b == EMITTER).count(), 0, "EMITTER without OCCUPIED");
}

#[test]
fn a_triangle_spanning_the_grid() {
    for g in [grid4(), odd_grid()] {
        let (lo, hi) = (g.bounds.min, g.bounds.max);
        let e = g.bounds.extent();
        let tris: Vec<Tri> = vec![
            // Diagonal through the whole grid, vertices far outside.
            ([lo - e, v(hi.x + e.x, lo.y - e.y, hi.z + e.z), hi + e], false),
            // Through the corners lo, (hi.x, hi.y, lo.z), (lo.x, hi.y, hi.z).
            ([lo, v(hi.x, hi.y, lo.z), v(lo.x, hi.y, hi.z)], true),
            // Big and steep, nearly axis-aligned.
            (
                [
                    lo - 0.2 * e,
                    v(hi.x + 0.2 * e.x, lo.y - 0.2 * e.y, lo.z + 0.01 * e.z),
                    v(lo.x, hi.y + e.y, hi.z - 0.3 * e.z),
                ],
                false,
            ),
        ];
        check_each(&format!("spanning {:?}", g.dims), &g, &tris);
    }
}

#[test]
fn random_batches() {
    let mut r = Rand::new(4);
    for g in [grid4(), odd_grid(), offset_grid(), flat_grid()] {
        let b = g.bounds;
        let big = grown(&b, 0.2 * b.extent().max_element());
        let mut tris = Vec::new();
        for i in 0..400 {
            let a = r.point_in(&big);
            let size = [0.01f32, 0.1, 0.5, 1.5][i % 4] * b.extent().max_element();
            let p1 = a + r.unit() * size * r.f();
            let p2 = a + r.unit() * size * r.f();
            tris.push(([a, p1, p2], i % 7 == 0));
        }
        let tags = check(&format!("random batch in {:?}", g.dims), &g, &tris);
        assert!(tags.count_with(OCCUPIED) > 0);
        let few = &tris[..100];
        let cpu = voxelize(&g, few.iter().copied());
        for p in precisions() {
            for s in [1, 2, 8] {
                check_with(&format!("random batch in {:?}", g.dims), &g, few, &cpu, s, p);
            }
        }
    }
}

/// The tolerance is not vacuous: a difference deep inside or far from a
/// triangle is reported as unexplained, one at rounding distance is not.
#[test]
fn explanations_reject_real_differences() {
    let g = grid4();
    let tri = ([v(0.5, 0.5, 1.0), v(3.5, 0.5, 1.0), v(0.5, 3.5, 1.0)], false);
    let cpu = voxelize(&g, [tri]);
    // In z = 1 it tags the layers z = 0 and z = 1; a missed voxel of either is
    // a real miss (the triangle crosses the voxel's face, not just its edge).
    let mut gpu = cpu.clone();
    gpu.set([1, 1, 0], 0);
    // An over-mark two layers away.
    gpu.insert([1, 1, 3], OCCUPIED);
    // An emitter bit that no emissive triangle explains.
    gpu.insert([0, 0, 1], EMITTER);
    let d = explain(&g, &[tri], &gpu, &cpu, Precision::F32);
    assert_eq!(d.len(), 3);
    assert!(d.iter().all(|d| !d.tolerated), "{}", d[0].text);
    assert!(d[0].text.contains("NOT explained"), "{}", d[0].text);

    // Nudged off the plane z = 1 by a few ulps: the oracle tags only z = 0, and
    // the GPU's exact bounding-box test must agree: no tolerance.
    let z = f32::from_bits(1.0f32.to_bits() - 3);
    let flat = ([v(0.5, 0.5, z), v(3.5, 0.5, z), v(0.5, 3.5, z)], false);
    let cpu = voxelize(&g, [flat]);
    assert!(!cpu.has([0, 0, 1], OCCUPIED) && cpu.has([0, 0, 0], OCCUPIED));
    let mut gpu = cpu.clone();
    gpu.insert([0, 0, 1], OCCUPIED);
    let d = explain(&g, &[flat], &gpu, &cpu, Precision::F32);
    assert!(d.len() == 1 && !d[0].tolerated, "{}", d[0].text);

    // The plane x + y = 2 + 1e-6 passes 7e-7 beside the voxel edge x = y = 1:
    // the oracle leaves voxel [0, 0, 1] out, and an f32 test tagging it is
    // within rounding; a vertex-free miss of a voxel it cuts through deeply is not.
    let e = 2.000001f32;
    let oblique = ([v(e, 0.0, 0.5), v(0.0, e, 0.5), v(e, 0.0, 3.5)], false);
    let cpu = voxelize(&g, [oblique]);
    assert!(!cpu.has([0, 0, 1], OCCUPIED) && cpu.has([1, 0, 1], OCCUPIED));
    let mut gpu = cpu.clone();
    gpu.insert([0, 0, 1], OCCUPIED);
    gpu.set([1, 0, 2], 0);
    let d = explain(&g, &[oblique], &gpu, &cpu, Precision::F32);
    assert_eq!(d.len(), 2);
    assert!(d[0].voxel == [0, 0, 1] && d[0].tolerated, "{}", d[0].text);
    assert!(d[0].text.contains("passes "), "{}", d[0].text);
    assert!(d[1].voxel == [1, 0, 2] && !d[1].tolerated, "{}", d[1].text);
    // 7e-7 is far beyond what the f64 test can get wrong.
    let d = explain(&g, &[oblique], &gpu, &cpu, Precision::F64);
    assert!(!d[0].tolerated, "{}", d[0].text);
}

#[test]
fn non_finite_triangles_are_skipped_and_empty_input_is_empty() {
    let g = grid4();
    let c = ctx();
    let good = ([v(0.5, 0.5, 0.5), v(3.5, 0.5, 0.5), v(0.5, 3.5, 1.5)], false);
    let bad = [
        ([v(f32::NAN, 0.5, 0.5), v(3.5, 0.5, 0.5), v(0.5, 3.5, 1.5)], true),
        ([v(1.0, 1.0, 1.0), v(f32::INFINITY, 0.5, 0.5), v(0.5, 3.5, 1.5)], true),
    ];
    let (tags, stats) = voxelizer(4, Precision::Auto).run(c, &g, [good, bad[0], bad[1]]).unwrap();
    assert_eq!((stats.triangles, stats.skipped), (1, 2));
    let tags = tags.read(c).unwrap();
    assert!(tags.diff(&voxelize(&g, [good])).is_empty());
    let (tags, stats) = voxelizer(4, Precision::Auto).run(c, &g, []).unwrap();
    assert_eq!(stats.triangles, 0);
    assert_eq!(tags.read(c).unwrap(), VoxelTags::new(g.dims));
    let (packed, skipped) = pack_triangles([good, bad[0]]);
    assert_eq!(skipped, 1);
    assert_eq!(packed[0].flags & VOX_TRI_EMISSIVE, 0);
}

#[test]
fn bad_settings_are_errors() {
    let settings = VoxelizeSettings { supersample: 0, ..Default::default() };
    let e = match GpuVoxelizer::new(ctx(), settings) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("supersample 0 accepted"),
    };
    assert!(e.contains("supersample 0"), "{e}");
    // A target beyond the adapter's texture limit.
    let side = ctx().limits.max_texture_dimension_2d;
    let dims = [side / 16 + 1, 1, 1];
    let g = VoxelGrid::new(Aabb::new(Vec3::ZERO, Vec3::ONE), dims).unwrap();
    let e = match voxelizer(16, Precision::F32).run(ctx(), &g, []) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("oversized target accepted"),
    };
    assert!(e.contains("max_texture_dimension_2d"), "{e}");
}

/// Rust side of `TriBoxCase` in shaders/tests/test_tri_box.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct TriBoxCase {
    p0: [f32; 4],
    p1: [f32; 4],
    p2: [f32; 4],
    lo: [f32; 4],
    hi: [f32; 4],
}

fn w(p: Vec3) -> [f32; 4] {
    p.extend(0.0).to_array()
}

/// Runs the WGSL triangle/box test (shaders/tests/test_tri_box.wgsl) on each pair.
fn gpu_tri_box(tris: &[[Vec3; 3]], boxes: &[Aabb], precision: Precision) -> Vec<bool> {
    let c = ctx();
    let cases: Vec<TriBoxCase> = tris
        .iter()
        .zip(boxes)
        .map(|(t, b)| TriBoxCase { p0: w(t[0]), p1: w(t[1]), p2: w(t[2]), lo: w(b.min), hi: w(b.max) })
        .collect();
    let composed = guide::voxelize::compose_with_precision("test_tri_box", precision).unwrap();
    let module = gpu::shader::module_from_composed(c, &composed).unwrap();
    let pipeline = c.device.create_compute_pipeline(&gpu::wgpu::ComputePipelineDescriptor {
        label: Some("tri_box_cases"),
        layout: None,
        module: &module,
        entry_point: Some("tri_box_cases"),
        compilation_options: Default::default(),
        cache: None,
    });
    let case_buf = gpu::storage_buffer(c, "tri/box cases", &cases).unwrap();
    let out = gpu::storage_buffer_zeroed(c, "verdicts", 4 * cases.len() as u64).unwrap();
    let bg = gpu::testing::bind_buffers(c, &pipeline, 0, "tri_box_cases", &[(0, &case_buf), (1, &out)]);
    let groups = (cases.len() as u32).div_ceil(64);
    gpu::testing::run_kernel(c, &pipeline, "tri_box_cases", &[&bg], [groups, 1, 1]);
    let got: Vec<u32> = gpu::read_buffer(c, &out, ..).unwrap();
    got.into_iter().map(|g| g != 0).collect()
}

/// Disagreements of the GPU verdicts with the exact test: (explained by
/// rounding within `d`, not explained: listed), the largest distance (gap or
/// depth) of a disagreeing pair, and the number of overlapping pairs.
fn tri_box_disagreements(
    tris: &[[Vec3; 3]],
    boxes: &[Aabb],
    got: &[bool],
    d: f32,
) -> (usize, Vec<String>, f32, usize) {
    let (mut tolerated, mut bad, mut worst, mut overlaps) = (0, Vec::new(), 0.0f32, 0);
    for i in 0..tris.len() {
        let want = triangle_box_overlap(&tris[i], &boxes[i]);
        overlaps += want as usize;
        if got[i] == want {
            continue;
        }
        let dist = if want {
            depth(&tris[i], &boxes[i])
        } else {
            gap(&tris[i], &boxes[i], 1.0).unwrap_or(f32::INFINITY)
        };
        worst = worst.max(dist);
        let near = if want {
            miss_is_rounding(&tris[i], &boxes[i], d)
        } else {
            over_mark_is_rounding(&tris[i], &boxes[i], d)
        };
        if near {
            tolerated += 1;
        } else {
            let (e1, e2) = (tris[i][1] - tris[i][0], tris[i][2] - tris[i][0]);
            bad.push(format!(
                "  case {i}: GPU {}, CPU {want} ({} {dist:.2e}; sin of the angle at p0 {:.1e}): \
                 {:?} vs box {:?}..{:?}",
                got[i],
                if want { "reaches" } else { "passes at" },
                e1.cross(e2).length() / (e1.length() * e2.length()),
                tris[i].map(|p| p.to_array()),
                boxes[i].min.to_array(),
                boxes[i].max.to_array()
            ));
        }
    }
    (tolerated, bad, worst, overlaps)
}

/// The WGSL triangle/box test against `voxel::triangle_box_overlap` on many
/// random pairs, many of them touching or nearly touching.
#[test]
fn wgsl_triangle_box_test_matches_its_twin() {
    let mut r = Rand::new(5);
    let unit = Aabb::new(v(-0.5, -0.5, -0.5), v(0.5, 0.5, 0.5));
    let mut tris = Vec::new();
    let mut boxes = Vec::new();
    for i in 0..20_000 {
        let b = if i % 3 == 0 {
            Aabb::new(v(0.0, 0.0, 0.0), v(1.0, 1.0, 1.0))
        } else {
            let lo = r.point_in(&unit);
            Aabb::new(lo, lo + v(r.range(0.05, 1.0), r.range(0.05, 1.0), r.range(0.05, 1.0)))
        };
        let around = grown(&b, 0.6);
        let t = match i % 4 {
            0 => [r.point_in(&around), r.point_in(&around), r.point_in(&around)],
            1 => {
                // Lattice points: exact touches of faces, edges and corners.
                let mut q = || {
                    v(
                        (r.f() * 8.0).floor() / 4.0 - 0.5,
                        (r.f() * 8.0).floor() / 4.0 - 0.5,
                        (r.f() * 8.0).floor() / 4.0 - 0.5,
                    )
                };
                [q(), q(), q()]
            }
            2 => {
                let a = r.point_in(&around);
                [a, a + r.unit() * 0.01, a + r.unit() * 0.5]
            }
            _ => {
                let a = r.point_in(&around);
                let d = r.unit();
                [a, a + d, a + 0.5 * d + r.unit() * 1e-6]
            }
        };
        tris.push(t);
        boxes.push(b);
    }
    for p in precisions() {
        let got = gpu_tri_box(&tris, &boxes, p);
        let (tolerated, bad, worst, overlaps) = tri_box_disagreements(&tris, &boxes, &got, 1e-5);
        eprintln!(
            "tri/box {p:?}: {} cases, {overlaps} overlapping, {tolerated} differences within \
             rounding (largest distance {worst:.1e})",
            tris.len()
        );
        assert!(overlaps > 2000 && overlaps < tris.len() - 2000);
        assert!(bad.is_empty(), "{p:?}: {} unexplained:\n{}", bad.len(), bad.join("\n"));
        assert!(
            tolerated * 1000 < tris.len(),
            "{p:?}: {tolerated} near-touch differences: too many for rounding"
        );
    }
}

/// Adversarial slivers (edges meeting at angles of sine 1e-1 .. 1e-7) whose
/// plane passes within 1e-3 of a box corner. In f64 the GPU agrees with the
/// exact test within 1e-9; in f32 the normal of such a sliver is only known to
/// ~1e-7 / sin(angle), and the disagreements are reported with how far from
/// the box they are.
#[test]
fn wgsl_triangle_box_test_on_slivers() {
    let mut r = Rand::new(6);
    let unit = Aabb::new(v(-0.5, -0.5, -0.5), v(0.5, 0.5, 0.5));
    let (mut tris, mut boxes) = (Vec::new(), Vec::new());
    for i in 0..50_000 {
        let lo = r.point_in(&unit);
        let b = Aabb::new(lo, lo + v(r.range(0.05, 1.0), r.range(0.05, 1.0), r.range(0.05, 1.0)));
        let pick = |r: &mut Rand, k: usize| if r.f() < 0.5 { b.min[k] } else { b.max[k] };
        let corner = v(pick(&mut r, 0), pick(&mut r, 1), pick(&mut r, 2));
        let q = corner + r.unit() * 1e-3 * r.f();
        let dir = r.unit();
        let side = dir.cross(r.unit()).normalize();
        let width = 10f32.powf(-r.range(1.0, 7.0));
        let len = r.range(0.2, 1.5);
        let t = if i % 2 == 0 {
            // Needle-like: the apex beside q, off a long edge through q.
            [q - dir * len * r.f(), q + dir * len * r.f(), q + side * width * len]
        } else {
            // Cap: the apex close to the middle of the long edge.
            let a = q - dir * len * 0.5;
            [a, a + dir * len, a + dir * len * r.f() + side * width * len]
        };
        tris.push(t);
        boxes.push(b);
    }
    for p in precisions() {
        let got = gpu_tri_box(&tris, &boxes, p);
        let d = if p == Precision::F64 { 1e-9 } else { 1e-5 };
        let (tolerated, bad, worst, overlaps) = tri_box_disagreements(&tris, &boxes, &got, d);
        eprintln!(
            "slivers {p:?}: {} cases, {overlaps} overlapping, {tolerated} differences within \
             {d:e}, {} beyond (largest distance {worst:.1e})",
            tris.len(),
            bad.len()
        );
        if p == Precision::F64 {
            assert!(bad.is_empty(), "F64: {} unexplained:\n{}", bad.len(), bad.join("\n"));
        } else {
            // The documented f32 bound: ~1e-7 / sin(angle) of the distance to the
            // sliver's line, which is at most ~1e-3 here.
            assert!(worst < 2e-3, "F32: a disagreement {worst:e} from the box");
            assert!(bad.len() * 50 < tris.len(), "F32: {} disagreements", bad.len());
        }
    }
}

/// CI runs the f64 path: lavapipe grants SHADER_F64, and Auto picks it.
#[test]
fn f64_is_used_where_available() {
    let c = ctx();
    let has = c.has(gpu::wgpu::Features::SHADER_F64);
    if c.info.name.contains("llvmpipe") {
        assert!(has, "lavapipe should grant SHADER_F64");
    }
    let want = if has { Precision::F64 } else { Precision::F32 };
    assert_eq!(voxelizer(DEFAULT_SUPERSAMPLE, Precision::Auto).precision(), want);
    assert_eq!(Precision::Auto.resolve(c).unwrap(), want);
    if !has {
        assert!(Precision::F64.resolve(c).is_err());
    }
}

/// The f64 variant differs from the f32 one in the one precision line. (The constants shared
/// with Rust, tag bits and `VOX_TRI_EMISSIVE` included, are compared through naga in
/// constants.rs.)
#[test]
fn f64_variant_differs_in_the_precision_line() {
    let src = gpu::shader::compose("voxelize").unwrap();
    let f32_src = guide::voxelize::compose_with_precision("voxelize", Precision::F32).unwrap();
    let f64_src = guide::voxelize::compose_with_precision("voxelize", Precision::F64).unwrap();
    assert_eq!(f32_src.source, src);
    let changed: Vec<(&str, &str)> =
        f32_src.source.lines().zip(f64_src.source.lines()).filter(|(a, b)| a != b).collect();
    assert_eq!(changed, [(guide::voxelize::TRI_BOX_F32_LINE, guide::voxelize::TRI_BOX_F64_LINE)]);
    assert_eq!(f32_src.origins.len(), f64_src.source.lines().count());
}

#[test]
fn shared_struct_layouts_match_wgsl() {
    gpu::assert_wgsl_layout!(
        shader_struct_layout("voxelize", "VoxelizeParams"),
        VoxelizeParams {
            grid_min,
            supersample,
            voxel_size,
            triangle_count,
            inv_voxel_size,
            _pad0,
            dims,
            _pad1,
            plane_base,
            _pad2,
            target_size,
            _pad3
        }
    );
    gpu::assert_wgsl_layout!(
        shader_struct_layout("voxelize", "VoxTriangle"),
        VoxTriangle { p0, flags, p1, _pad0, p2, _pad1 }
    );
    gpu::assert_wgsl_layout!(
        shader_struct_layout("test_tri_box", "TriBoxCase"),
        TriBoxCase { p0, p1, p2, lo, hi }
    );
}

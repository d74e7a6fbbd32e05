//! The WGSL triangle/box test (`shaders/tri_box.wgsl`, run through
//! `shaders/tests/test_tri_box.wgsl`) against its Rust twin `voxel::triangle_box_overlap`, in
//! f32 and, where the device has `SHADER_F64`, in f64: on random pairs, many of them touching
//! or nearly touching, and on adversarial slivers. A disagreement is tolerated where rounding
//! explains it, as for the voxelizer (`common::voxel_oracle`).

mod common;

use common::tri_box::TriBoxCase;
use common::voxel_oracle::{Rand, depth, gap, grown, miss_is_rounding, over_mark_is_rounding, precisions, v};
use glam::Vec3;
use gpu::testing::ctx;
use guide::Precision;
use scene::Aabb;
use voxel::triangle_box_overlap;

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

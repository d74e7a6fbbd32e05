//! Emitter sampling through the test kernels of `shaders/tests/test_tracer.wgsl`
//! (`pick_emitter` / `sample_emitter` vs `tracer::emitters`), bit for bit and by chi-square
//! (Pearson, low-count cells pooled, overall p >= 0.01 with the Šidák correction over
//! [`CHI_TESTS`] tests).

mod common;

use common::kernel::*;
use common::*;
use glam::{Vec2, Vec3};
use gpu::sampling::Rng;
use gpu::testing::{bin_triangle, chi_square, ctx, sidak};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use scene::{Emitter, Material, MaterialKind, Scene};
use tracer::bvh::Bvh;
use tracer::gpu_scene::{GpuScene, SceneData};

/// Chi-square tests in this file (the Šidák family): emitter pick x 2 seeds, emitter point
/// x 2 seeds.
const CHI_TESTS: usize = 4;

fn alpha() -> f64 {
    sidak(0.01, CHI_TESTS)
}

// ---- Emitter sampling --------------------------------------------------------------------

/// Powers of the emitters of [`emitter_scene`]: six orders of magnitude, so the alias table
/// has columns of every kind (kept whole, split, aliased to a split column).
const POWERS: [f32; 9] = [1000.0, 1.0, 0.001, 250.0, 3.0, 0.02, 40.0, 0.5, 7.0];

/// Emissive triangles of varied shapes (thin, obtuse, large, tiny) with [`POWERS`], between
/// non-emissive triangles (so BVH order differs from input order).
fn emitter_scene() -> Scene {
    let mut rng = Pcg64::seed_from_u64(17);
    let mut triangles = Vec::new();
    let mut emitters = Vec::new();
    let shapes = [
        [Vec3::ZERO, Vec3::X, Vec3::Y],
        [Vec3::ZERO, Vec3::new(3.0, 0.0, 0.0), Vec3::new(1.5, 0.05, 0.1)],
        [Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0), Vec3::new(2.5, 0.7, -0.3)],
        [Vec3::ZERO, Vec3::new(0.01, 0.0, 0.0), Vec3::new(0.0, 0.01, 0.01)],
        [Vec3::ZERO, Vec3::new(4.0, 0.0, 0.0), Vec3::new(0.0, 4.0, 2.0)],
    ];
    for (k, &power) in POWERS.iter().enumerate() {
        for _ in 0..5 {
            let c = rand_vec(&mut rng, Vec3::splat(-10.0), Vec3::splat(10.0));
            let s = 0.5;
            triangles.push(tri(
                c + s * rand_dir(&mut rng),
                c + s * rand_dir(&mut rng),
                c + s * rand_dir(&mut rng),
                0,
            ));
        }
        let off = rand_vec(&mut rng, Vec3::splat(-10.0), Vec3::splat(10.0));
        let [a, b, c] = shapes[k % shapes.len()];
        let t = tri(a + off, b + off, c + off, 1 + k as u32);
        emitters.push(Emitter { triangle: triangles.len() as u32, area: t.area(), power });
        triangles.push(t);
    }
    let mut scene = scene_of(triangles);
    for k in 0..POWERS.len() {
        scene.materials.push(Material {
            name: format!("light {k}"),
            kind: MaterialKind::Diffuse,
            albedo: Vec3::ZERO,
            emission: Vec3::ONE,
            two_sided_emission: k % 2 == 0,
            ior: 1.5,
        });
    }
    scene.emitters = emitters;
    scene
}

fn emitters_gpu(gs: &GpuScene, p: TestParams, inputs: &[[f32; 4]]) -> Vec<EmitterOut> {
    let n = p.count as usize;
    let dummy = [[0.0f32; 4]];
    let (pb, ib, ob) = (
        uniform(&p),
        storage("emitter in", if inputs.is_empty() { &dummy } else { inputs }),
        output::<EmitterOut>("emitter out", n),
    );
    dispatch("emitter_samples", Some((gs, &[1, 4])), &[(0, &pb), (3, &ib), (4, &ob)], n as u32);
    read(&ob, n)
}

/// Barycentrics (b0, b1, b2) of `p` on `tri` (f64 least squares in the triangle's plane) and
/// the distance of `p` from that plane.
fn barycentrics(p: Vec3, tri: [Vec3; 3]) -> ([f64; 3], f64) {
    let [p0, p1, p2] = tri.map(|v| v.as_dvec3());
    let (e1, e2, q) = (p1 - p0, p2 - p0, p.as_dvec3() - p0);
    let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (q1, q2) = (q.dot(e1), q.dot(e2));
    let den = d11 * d22 - d12 * d12;
    let b1 = (d22 * q1 - d12 * q2) / den;
    let b2 = (d11 * q2 - d12 * q1) / den;
    let off = (q - b1 * e1 - b2 * e2).length();
    ([1.0 - b1 - b2, b1, b2], off)
}

/// Checks one GPU emitter sample against the Rust twin for the same uniforms: the alias-table
/// column bit-exact (`tracer::emitters::pick`), its triangle, pdf_area = pmf / area, the point
/// `sample_triangle(u_point)` on the triangle and its unit normal.
fn check_emitter_sample(
    scene: &Scene,
    data: &SceneData,
    bvh: &Bvh,
    (u_pick, u_point): (Vec2, Vec2),
    g: &EmitterOut,
) -> Result<usize, String> {
    let pick = tracer::emitters::pick(&data.emitters, (u_pick.x, u_pick.y));
    if g.pick as usize != pick {
        return Err(format!("u {u_pick}: GPU picks column {}, Rust {pick}", g.pick));
    }
    let e = &data.emitters[pick];
    if g.tri != e.tri {
        return Err(format!("column {pick}: GPU triangle {}, table {}", g.tri, e.tri));
    }
    // SceneData pairs table column k with scene.emitters[k].
    let se = &scene.emitters[pick];
    assert_eq!(bvh.perm()[e.tri as usize], se.triangle);
    let stored = f32::from_bits(data.triangles[e.tri as usize].light_pdf);
    if g.pdf_area.to_bits() != stored.to_bits() {
        return Err(format!("pdf_area {} != stored light_pdf {stored}", g.pdf_area));
    }
    let verts = scene.triangles[se.triangle as usize].p;
    let area = 0.5 * (verts[1] - verts[0]).as_dvec3().cross((verts[2] - verts[0]).as_dvec3()).length();
    let want = e.pmf as f64 / area;
    if ((g.pdf_area as f64 - want) / want).abs() > 1e-5 {
        return Err(format!("pdf_area {} != pmf / area = {want}", g.pdf_area));
    }
    let b = gpu::sampling::sample_triangle(u_point);
    let p = b.x * verts[0] + b.y * verts[1] + b.z * verts[2];
    let scale = verts.iter().fold(1.0f32, |m, v| m.max(v.abs().max_element()));
    let dp = (Vec3::from(g.p) - p).abs().max_element();
    if dp > 1e-6 * scale {
        return Err(format!("u_point {u_point}: GPU point {:?}, Rust {p}", g.p));
    }
    let n = (verts[1] - verts[0]).cross(verts[2] - verts[0]).normalize();
    if (Vec3::from(g.n) - n).abs().max_element() > 1e-6 {
        return Err(format!("normal {:?}, expected {n}", g.n));
    }
    Ok(pick)
}

/// Uniforms on which the pick could go wrong: the ends of [0, 1), every column boundary
/// `k / n` (and the next f32 below it), and coins exactly at and just below each column's
/// `prob`.
fn emitter_edge_inputs(data: &SceneData) -> Vec<[f32; 4]> {
    let n = data.emitters.len();
    let below = |x: f32| f32::from_bits(x.to_bits() - 1);
    let top = 1.0 - gpu::sampling::INV_2_POW_24;
    let mut xs = vec![0.0, top, 0.5];
    for k in 1..n {
        let x = k as f32 / n as f32;
        xs.extend([x, below(x)]);
    }
    let mut v = Vec::new();
    for &x in &xs {
        for y in [0.0, top, 0.5] {
            v.push([x, y, x, y]);
        }
    }
    for (k, e) in data.emitters.iter().enumerate() {
        let x = (k as f32 + 0.5) / n as f32;
        for y in [e.prob, below(e.prob.max(f32::MIN_POSITIVE)), e.prob.min(top)] {
            v.push([x, y, 0.25, 0.75]);
        }
    }
    v
}

#[test]
fn emitter_sampling_matches_rust_twin() {
    for (name, scene) in [
        ("emitter scene", emitter_scene()),
        ("cornell-wall", shipped("cornell-wall")),
        ("underwater", shipped("underwater")),
    ] {
        assert!(!scene.emitters.is_empty(), "{name} has no emitters");
        let (bvh, data, gs) = upload(&scene);
        let mut inputs = emitter_edge_inputs(&data);
        let mut rng = Rng::new(3, 0, 11);
        while inputs.len() < 8192 {
            let (a, b) = (rng.next_2f(), rng.next_2f());
            inputs.push([a.x, a.y, b.x, b.y]);
        }
        let p = TestParams {
            count: inputs.len() as u32,
            emitter_count: gs.emitter_count,
            mode: 0,
            ..Default::default()
        };
        let out = emitters_gpu(&gs, p, &inputs);
        let mut errors = Vec::new();
        for (i, (x, g)) in inputs.iter().zip(&out).enumerate() {
            let u = (Vec2::new(x[0], x[1]), Vec2::new(x[2], x[3]));
            if let Err(e) = check_emitter_sample(&scene, &data, &bvh, u, g) {
                errors.push(format!("{name} input {i}: {e}"));
            }
        }
        assert_no_failures(&errors, inputs.len(), "samples disagree");
        eprintln!("{name}: {} emitters, {} samples agree", data.emitters.len(), inputs.len());
    }
}

/// Chi-square of the GPU's picks (GPU random numbers) against the power pmf, and of the points
/// (barycentrics on their triangle, all triangles together) against the uniform density on the
/// 256 equal-area cells of a 16 x 16 subdivision. Every sample is also checked against the Rust
/// twin fed the same random numbers (`gpu::sampling::Rng` reproduces rng.wgsl bit for bit).
#[test]
fn emitter_sampling_passes_chi_square() {
    let scene = emitter_scene();
    let (bvh, data, gs) = upload(&scene);
    let n: u32 = if ctx().info.is_software() { 1 << 20 } else { 1 << 22 };
    let total: f64 = POWERS.iter().map(|&p| p as f64).sum();
    let pmf: Vec<f64> = POWERS.iter().map(|&p| p as f64 / total).collect();
    for seed in [21u32, 0xBEEF] {
        let p = TestParams {
            count: n,
            emitter_count: gs.emitter_count,
            mode: 1,
            frame: 2,
            seed,
            ..Default::default()
        };
        let out = emitters_gpu(&gs, p, &[]);
        let mut picks = vec![0u64; POWERS.len()];
        let mut barys = Vec::with_capacity(n as usize);
        let mut worst_off = 0.0f64;
        for (i, g) in out.iter().enumerate() {
            let mut r = Rng::new(i as u32, p.frame, seed);
            let u = (r.next_2f(), r.next_2f());
            let k = check_emitter_sample(&scene, &data, &bvh, u, g)
                .unwrap_or_else(|e| panic!("seed {seed} sample {i}: {e}"));
            picks[k] += 1;
            let tri = scene.triangles[scene.emitters[k].triangle as usize].p;
            let (b, off) = barycentrics(Vec3::from(g.p), tri);
            let scale = tri.iter().fold(1.0f32, |m, v| m.max(v.abs().max_element())) as f64;
            worst_off = worst_off.max(off / scale);
            barys.push(b.map(|x| x as f32));
        }
        assert!(worst_off < 1e-6, "points off their triangle's plane by {worst_off} x their coordinates");
        let expected: Vec<f64> = pmf.iter().map(|p| p * n as f64).collect();
        let chi = chi_square(&picks, &expected);
        eprintln!(
            "emitter pick seed {seed}: {chi:?}, counts {picks:?}, expected {:?}",
            expected.iter().map(|e| e.round()).collect::<Vec<_>>()
        );
        assert!(
            chi.p_value >= alpha(),
            "emitter picks fail chi-square (seed {seed}): {chi:?}, alpha {:e}",
            alpha()
        );
        let (counts, outside) = bin_triangle(barys.iter().copied(), 16);
        assert!(outside as f64 <= 1e-4 * n as f64, "{outside} points outside their triangle");
        let inside = (n as u64 - outside) as f64;
        let expected = vec![inside / counts.len() as f64; counts.len()];
        let chi = chi_square(&counts, &expected);
        eprintln!("emitter point seed {seed}: {chi:?}");
        assert!(
            chi.p_value >= alpha(),
            "emitter points fail chi-square (seed {seed}): {chi:?}, alpha {:e}",
            alpha()
        );
    }
}

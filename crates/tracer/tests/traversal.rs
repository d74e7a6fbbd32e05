//! BVH traversal and `offset_ray` through the test kernels of `shaders/tests/test_tracer.wgsl`
//! (`intersect_scene` / `occluded` vs `Bvh::intersect` / `Bvh::occluded`), and the layouts of
//! the test kernels' structs.
//!
//! # Bit-exactness and the device's arithmetic
//!
//! Vulkan lets WGSL's `fma` be a multiply followed by an add, and lets `a * b + c` be
//! contracted into an fma. The `fma_probe` kernel reads which the device does. lavapipe
//! (Mesa 22.3, LLVM 15, on a CPU that has FMA) rounds `fma` twice and contracts nothing; its
//! compiler also folds `fma(-c, d, c * d)` to 0, so `diff_of_products` there is
//! `a * b - c * d` rounded twice and its sign is not exact (the Rust twin's is). The
//! traversal therefore differs from `Bvh::intersect` by rounding (t, u, v within a few ulps of
//! the vertices' distance; different triangles only on rays within rounding of an edge, a
//! vertex or t_max), and is checked bit for bit against [`model_trace`]: the Rust twin itself,
//! `Bvh::intersect_with::<FUSED>`, with the device's `fma` (`FUSED` is the twin's own
//! arithmetic). Shared edges stay watertight either way: the edge functions are still exactly
//! antisymmetric.

mod common;

use common::kernel::*;
use common::*;
use glam::Vec3;
use gpu::testing::ctx;
use rand::{Rng as _, SeedableRng};
use rand_pcg::Pcg64;
use scene::{Aabb, Triangle};
use tracer::bvh::Bvh;
use tracer::gpu_scene::GpuScene;

#[test]
fn test_structs_match_wgsl() {
    use gpu::layout::shader_struct_layout as l;
    gpu::assert_wgsl_layout!(
        l(SHADER, "TestParams"),
        TestParams { count, emitter_count, mode, per_config, frame, seed, pad0, pad1 }
    );
    gpu::assert_wgsl_layout!(l(SHADER, "RayIn"), RayIn { o, t_max, d, pad });
    gpu::assert_wgsl_layout!(l(SHADER, "HitOut"), HitOut { t, prim, u, v, occluded, pad0, pad1, pad2 });
    gpu::assert_wgsl_layout!(
        l(SHADER, "EmitterOut"),
        EmitterOut { p, pdf_area, n, tri, pick, pad0, pad1, pad2 }
    );
    gpu::assert_wgsl_layout!(l(SHADER, "DielIn"), DielIn { wi, eta, n, u, cos_i, pad0, pad1, pad2 });
    gpu::assert_wgsl_layout!(l(SHADER, "DielOut"), DielOut { wo, weight, refracted, f_wi, f_cos, pad });
}

// ---- BVH traversal -----------------------------------------------------------------------

/// Triangles of log-uniform size (0.005 .. 0.5) around uniform centres in [-1, 1]^3, plus a
/// 12 x 12 grid of quads (shared vertices and edges) in the plane z = 0.25.
fn soup(seed: u64, n: usize) -> Vec<Triangle> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut tris: Vec<Triangle> = (0..n)
        .map(|_| {
            let c = rand_vec(&mut rng, Vec3::splat(-1.0), Vec3::splat(1.0));
            let s = 0.005 * 100f32.powf(rng.random::<f32>());
            tri(c + s * rand_dir(&mut rng), c + s * rand_dir(&mut rng), c + s * rand_dir(&mut rng), 0)
        })
        .collect();
    let k = 12;
    let at =
        |i: u32, j: u32| Vec3::new(-0.9 + 1.8 * i as f32 / k as f32, -0.9 + 1.8 * j as f32 / k as f32, 0.25);
    for i in 0..k {
        for j in 0..k {
            tris.push(tri(at(i, j), at(i + 1, j), at(i + 1, j + 1), 0));
            tris.push(tri(at(i, j), at(i + 1, j + 1), at(i, j + 1), 0));
        }
    }
    tris
}

/// Rays for `tris`: random origins in the (padded) bounds with random and axis-aligned
/// directions, random finite `t_max`, and rays aimed exactly at vertices and at points on
/// edges (`t = 1` there, from unnormalised directions, and normalised copies). Every
/// direction is non-zero.
fn rays_for(tris: &[Triangle], seed: u64, count: usize) -> Vec<RayIn> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut b = Aabb::EMPTY;
    for t in tris {
        for p in t.p {
            b.grow(p);
        }
    }
    let pad = 0.1 * b.extent().max_element();
    let (lo, hi) = (b.min - Vec3::splat(pad), b.max + Vec3::splat(pad));
    let mut out = Vec::with_capacity(count);
    while out.len() < count {
        let o = rand_vec(&mut rng, lo, hi);
        let kind = rng.random_range(0..10);
        let (d, t_max) = match kind {
            0..=2 => (rand_dir(&mut rng), f32::MAX),
            3 => {
                let mut d = Vec3::ZERO;
                d[rng.random_range(0..3)] = if rng.random::<bool>() { 1.0 } else { -1.0 };
                (d, f32::MAX)
            }
            4 => (rand_dir(&mut rng), rng.random_range(0.0..2.0) * b.extent().max_element()),
            _ => {
                let t = &tris[rng.random_range(0..tris.len())];
                let a = rng.random_range(0..3);
                let target = if kind <= 6 {
                    t.p[a]
                } else {
                    let s: f32 = if kind == 7 { 0.5 } else { rng.random_range(0.0..1.0) };
                    t.p[a] + s * (t.p[(a + 1) % 3] - t.p[a])
                };
                let d = target - o;
                if d.length_squared() < 1e-12 {
                    continue;
                }
                if kind % 2 == 0 { (d.normalize(), f32::MAX) } else { (d, f32::MAX) }
            }
        };
        out.push(RayIn { o: o.to_array(), t_max, d: d.to_array(), pad: 0 });
    }
    out
}

fn trace_gpu(gs: &GpuScene, rays: &[RayIn]) -> Vec<HitOut> {
    let p = params(rays.len() as u32);
    let (pb, rb, hb) = (uniform(&p), storage("rays", rays), output::<HitOut>("hits", rays.len()));
    dispatch("trace", Some((gs, &[0, 1])), &[(0, &pb), (1, &rb), (2, &hb)], rays.len() as u32);
    read(&hb, rays.len())
}

// The device's floating-point behaviour, read once with the `fma_probe` kernel.

/// How the device evaluates WGSL's `fma` and a plain `a * b + c`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct DeviceArith {
    /// `fma(a, b, c)` is rounded once (fused). Vulkan also allows a multiply followed by an
    /// add (precision "inherited from OpFMul followed by OpFAdd"), which lavapipe does.
    fma_fused: bool,
    /// `a * b + c` as written comes out fused (contracted) for some inputs.
    contracts: bool,
}

fn probe_inputs() -> Vec<[f32; 4]> {
    // (1 + 2^-12)^2 - 1 = 2^-11 + 2^-24 exactly; rounding the product first gives 2^-11.
    let e = 1.0 + 1.0 / 4096.0;
    let mut v = vec![[e, e, -1.0, 1.0], [e, -e, 1.0, 1.0], [3.0, 1.0 / 3.0, -1.0, 0.0]];
    let mut rng = Pcg64::seed_from_u64(5);
    // a * b - round(a * b) * 1: the rounding error of a product of two 13-bit mantissas,
    // exact and non-zero for most; rounded twice it is 0.
    for _ in 0..1024 {
        let m = |rng: &mut Pcg64| 1.0 + rng.random_range(0..8192u32) as f32 / 8192.0;
        let (a, b) = (m(&mut rng), m(&mut rng));
        v.push([a, b, a * b, 1.0]);
    }
    while v.len() < 4096 {
        let a: f32 = rng.random_range(-2.0..2.0);
        let b: f32 = rng.random_range(-2.0..2.0);
        // c near -a * b and d near a * b / c so both the fma and the difference of products
        // are dominated by rounding.
        let c = -(a * b) * (1.0 + rng.random_range(-1e-6..1e-6));
        let d = if c != 0.0 { a * b / c } else { 1.0 };
        v.push([a, b, c, -d]);
    }
    v
}

fn device_arith() -> DeviceArith {
    static ARITH: std::sync::OnceLock<DeviceArith> = std::sync::OnceLock::new();
    *ARITH.get_or_init(|| {
        let inputs = probe_inputs();
        let p = params(inputs.len() as u32);
        let (pb, ib, ob) =
            (uniform(&p), storage("probe in", &inputs), output::<[f32; 4]>("probe out", inputs.len()));
        dispatch("fma_probe", None, &[(0, &pb), (11, &ib), (12, &ob)], inputs.len() as u32);
        let out: Vec<[f32; 4]> = read(&ob, inputs.len());
        let (mut fused, mut unfused, mut contracted, mut plain) = (0, 0, 0, 0);
        for (x, o) in inputs.iter().zip(&out) {
            let f = x[0].mul_add(x[1], x[2]);
            let u = x[0] * x[1] + x[2];
            if f.to_bits() == u.to_bits() {
                continue;
            }
            match o[0].to_bits() {
                b if b == f.to_bits() => fused += 1,
                b if b == u.to_bits() => unfused += 1,
                _ => panic!("fma{x:?} = {} is neither fused ({f}) nor unfused ({u})", o[0]),
            }
            match o[1].to_bits() {
                b if b == f.to_bits() => contracted += 1,
                b if b == u.to_bits() => plain += 1,
                _ => panic!("{x:?}: a * b + c = {} is neither {f} nor {u}", o[1]),
            }
        }
        assert!(fused == 0 || unfused == 0, "fma is fused for {fused} inputs and unfused for {unfused}");
        assert!(fused + unfused > 0, "no probe input tells fused from unfused");
        let arith = DeviceArith { fma_fused: fused > 0, contracts: contracted > 0 };
        eprintln!(
            "{}: {arith:?} ({fused} fused / {unfused} unfused fma, {contracted} contracted / \
             {plain} plain a * b + c)",
            ctx().info
        );
        arith
    })
}

/// Reports the device's fma semantics and checks the claim of `diff_of_products` that its sign
/// is exact, which holds where `fma` is fused.
#[test]
fn device_fma_semantics_and_diff_of_products() {
    let arith = device_arith();
    let inputs = probe_inputs();
    let p = params(inputs.len() as u32);
    let (pb, ib, ob) =
        (uniform(&p), storage("probe in", &inputs), output::<[f32; 4]>("probe out", inputs.len()));
    dispatch("fma_probe", None, &[(0, &pb), (11, &ib), (12, &ob)], inputs.len() as u32);
    let out: Vec<[f32; 4]> = read(&ob, inputs.len());
    let mut wrong_sign = 0;
    for (x, o) in inputs.iter().zip(&out) {
        let exact = x[0] as f64 * x[1] as f64 - x[2] as f64 * x[3] as f64;
        let cpu = tracer::bvh::diff_of_products(x[0], x[1], x[2], x[3]);
        assert_eq!(
            (cpu as f64).signum() * (cpu != 0.0) as i32 as f64,
            exact.signum() * (exact != 0.0) as i32 as f64,
            "the Rust twin's sign is wrong for {x:?}"
        );
        let g = o[2] as f64;
        if g.signum() * (g != 0.0) as i32 as f64 != exact.signum() * (exact != 0.0) as i32 as f64 {
            wrong_sign += 1;
        }
        if arith.fma_fused && !arith.contracts {
            assert_eq!(o[2].to_bits(), cpu.to_bits(), "diff_of_products{x:?}");
        }
    }
    eprintln!(
        "diff_of_products: GPU sign wrong (or zero) for {wrong_sign} of {} near-cancelling \
         inputs",
        inputs.len()
    );
    if arith.fma_fused {
        assert_eq!(wrong_sign, 0, "fused fma, yet diff_of_products has wrong signs");
    }
}

// ---- The WGSL traversal for the device's arithmetic ---------------------------------------

/// The WGSL traversal as the Rust twin runs it with the device's `fma`
/// (`Bvh::intersect_with` / `occluded_with`): `HitOut` as the kernel writes it (reordered
/// prim, `t = t_max` on a miss).
fn model_trace(bvh: &Bvh, r: &RayIn, fused: bool) -> HitOut {
    let (o, d) = (Vec3::from(r.o), Vec3::from(r.d));
    let (hit, occluded) = if fused {
        (bvh.intersect_with::<true>(o, d, r.t_max), bvh.occluded_with::<true>(o, d, r.t_max))
    } else {
        (bvh.intersect_with::<false>(o, d, r.t_max), bvh.occluded_with::<false>(o, d, r.t_max))
    };
    // The kernel reports the reordered index; the twin the scene's.
    let reordered = |prim: u32| bvh.perm().iter().position(|&p| p == prim).expect("a scene triangle") as u32;
    match hit {
        Some(h) => HitOut {
            t: h.t,
            prim: reordered(h.prim),
            u: h.u,
            v: h.v,
            occluded: occluded as u32,
            ..Default::default()
        },
        None => HitOut { t: r.t_max, prim: u32::MAX, occluded: occluded as u32, ..Default::default() },
    }
}

fn same_bits(a: &HitOut, b: &HitOut) -> bool {
    a.t.to_bits() == b.t.to_bits()
        && a.prim == b.prim
        && a.u.to_bits() == b.u.to_bits()
        && a.v.to_bits() == b.v.to_bits()
        && a.occluded == b.occluded
}

// ---- Comparison with the Rust twin -------------------------------------------------------

/// Where the ray meets the plane of `tri`, in f64: (t, barycentrics); `None` when parallel.
fn plane_hit(o: Vec3, d: Vec3, tri: [Vec3; 3]) -> Option<(f64, [f64; 3])> {
    let (o, d) = (o.as_dvec3(), d.as_dvec3());
    let [p0, p1, p2] = tri.map(|p| p.as_dvec3());
    let (e1, e2) = (p1 - p0, p2 - p0);
    let n = e1.cross(e2);
    let nn = n.length_squared();
    let denom = d.dot(n);
    if denom == 0.0 || nn == 0.0 {
        return None;
    }
    let t = (p0 - o).dot(n) / denom;
    let q = o + t * d - p0;
    let b1 = q.cross(e2).dot(n) / nn;
    let b2 = e1.cross(q).dot(n) / nn;
    Some((t, [1.0 - b1 - b2, b1, b2]))
}

/// A ray whose answer rounding may decide: it meets the triangle's plane within `tol` (in
/// barycentric units) of the triangle's boundary, or nearly parallel to it.
fn marginal(o: Vec3, d: Vec3, tri: [Vec3; 3], tol: f64) -> bool {
    match plane_hit(o, d, tri) {
        None => true,
        Some((_, b)) => {
            let m = b[0].min(b[1]).min(b[2]);
            let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).as_dvec3().normalize_or_zero();
            m.abs() <= tol || n.dot(d.as_dvec3().normalize()).abs() < 1e-3
        }
    }
}

/// How the GPU's answers compare with `Bvh::intersect` / `Bvh::occluded`.
#[derive(Debug, Default)]
#[allow(dead_code)] // read through Debug
struct TraceStats {
    rays: usize,
    hits: usize,
    /// Prim, t, u, v and occluded all equal, bit for bit.
    exact: usize,
    /// Bit-exact against the model of the WGSL traversal in the device's arithmetic.
    model_exact: usize,
    /// Among hits on the same prim: largest t difference (ulps), u / v difference (absolute).
    max_ulps_t: u32,
    max_duv: f32,
    /// Different prims at t within `TIE_ULPS` (shared edges or vertices).
    ties: usize,
    /// Hit / miss, prim (not a tie) or occluded differ, on marginal rays.
    marginal: usize,
}

/// A tie: two triangles hit at the same point; t within this many ulps.
const TIE_ULPS: u32 = 8;
/// Barycentric distance from the boundary under which rounding may decide a hit.
const MARGIN: f64 = 1e-4;

fn compare_traversal(name: &str, bvh: &Bvh, rays: &[RayIn], gpu: &[HitOut]) -> TraceStats {
    let arith = device_arith();
    let perm = bvh.perm();
    let tris = bvh.triangles();
    let verts = |reordered: u32| tris[reordered as usize].vertices();
    let inverse = {
        let mut inv = vec![0u32; perm.len()];
        for (new, &old) in perm.iter().enumerate() {
            inv[old as usize] = new as u32;
        }
        inv
    };
    let mut s = TraceStats { rays: rays.len(), ..Default::default() };
    let mut failures = Vec::new();
    let mut model_failures = Vec::new();
    for (i, (r, g)) in rays.iter().zip(gpu).enumerate() {
        let (o, d) = (Vec3::from(r.o), Vec3::from(r.d));
        // The model in the twin's own arithmetic is the twin: keeps the model honest.
        let model_twin = model_trace(bvh, r, true);
        let cpu = bvh.intersect(o, d, r.t_max);
        let cpu_occ = bvh.occluded(o, d, r.t_max);
        let twin_as_out = HitOut {
            t: cpu.map_or(r.t_max, |h| h.t),
            prim: cpu.map_or(u32::MAX, |h| inverse[h.prim as usize]),
            u: cpu.map_or(0.0, |h| h.u),
            v: cpu.map_or(0.0, |h| h.v),
            occluded: cpu_occ as u32,
            ..Default::default()
        };
        assert!(
            same_bits(&model_twin, &twin_as_out),
            "{name} ray {i}: the test's model {model_twin:?} differs from the Rust twin \
             {twin_as_out:?}: update model_trace"
        );
        // Bit-exact against the model in the device's arithmetic.
        if !arith.contracts {
            let m = model_trace(bvh, r, arith.fma_fused);
            if same_bits(&m, g) {
                s.model_exact += 1;
            } else {
                model_failures.push(format!("ray {i} {r:?}: model {m:?}, gpu {g:?}"));
            }
        }
        if same_bits(&twin_as_out, g) {
            s.exact += 1;
        }
        if g.prim != u32::MAX {
            s.hits += 1;
        }
        // Against the twin: equal up to rounding, and any other difference on a marginal ray.
        let c = &twin_as_out;
        // Rounding may decide a hit near the triangle's boundary, or at t within rounding of
        // t_max (the strict t < t_max).
        let is_marginal = |prim: u32, t: f32| {
            prim != u32::MAX
                && (marginal(o, d, verts(prim), MARGIN)
                    || ulps(t, r.t_max) <= 8
                    || (t - r.t_max).abs() * d.length() <= 1e-5 * (o.length() + 1.0))
        };
        if c.prim == g.prim && c.prim != u32::MAX {
            let dt = ulps(c.t, g.t);
            let duv = (c.u - g.u).abs().max((c.v - g.v).abs());
            s.max_ulps_t = s.max_ulps_t.max(dt);
            s.max_duv = s.max_duv.max(duv);
            // t is a weighted mean of the vertices' sheared z: its rounding error is absolute,
            // a few ulps of the vertices' distance from the origin, not of t itself.
            let reach = verts(c.prim).iter().fold(0.0f32, |m, v| m.max((*v - o).length()));
            let t_err = (c.t - g.t).abs() * d.length();
            let t_ok = dt <= 8 || t_err <= 1e-5 * reach;
            let grazing = marginal(o, d, verts(c.prim), 0.0);
            if !grazing && (!t_ok || duv > 2e-5) {
                failures.push(format!(
                    "ray {i} {r:?}: prim {}: twin (t {}, u {}, v {}), gpu (t {}, u {}, v {}): \
                     {dt} ulps in t",
                    perm[c.prim as usize], c.t, c.u, c.v, g.t, g.u, g.v
                ));
            }
        } else if c.prim != u32::MAX && g.prim != u32::MAX && ulps(c.t, g.t) <= TIE_ULPS {
            s.ties += 1;
        } else if c.prim != g.prim {
            // The nearer of the two answers was missed by the other side: it must be marginal.
            let (nearer, farther) = if g.t < c.t { (g, c) } else { (c, g) };
            if is_marginal(nearer.prim, nearer.t) || is_marginal(farther.prim, farther.t) {
                s.marginal += 1;
            } else {
                failures.push(format!(
                    "ray {i} {r:?}: twin prim {:?} t {}, gpu prim {:?} t {}",
                    (c.prim != u32::MAX).then(|| perm[c.prim as usize]),
                    c.t,
                    (g.prim != u32::MAX).then(|| perm[g.prim as usize]),
                    g.t
                ));
            }
        }
        if g.prim == u32::MAX && g.t.to_bits() != r.t_max.to_bits() {
            failures.push(format!("ray {i}: a miss reports t {} != t_max", g.t));
        }
        // The any-hit traversal stops at the nearest traversal's first hit: same answer.
        if (g.prim != u32::MAX) != (g.occluded != 0) {
            failures.push(format!("ray {i}: nearest hit {} but occluded {}", g.prim, g.occluded));
        }
    }
    eprintln!("{name}: {s:?}");
    let model_what = format!(
        "rays of {name} differ from the model of the WGSL traversal in the device's arithmetic ({arith:?})"
    );
    assert_no_failures(&model_failures, rays.len(), &model_what);
    assert_no_failures(
        &failures,
        rays.len(),
        &format!("rays of {name} disagree with the Rust twin beyond rounding"),
    );
    s
}

#[test]
fn traversal_matches_cpu_on_random_soups() {
    for (seed, n) in [(1u64, 1usize), (2, 7), (3, 200), (4, 3000)] {
        let tris = soup(seed, n);
        let (bvh, _, gs) = upload(&scene_of(tris.clone()));
        let mut rays = rays_for(&tris, seed + 100, 8192);
        // t_max exactly at a hit (strict t < t_max: that triangle must be missed) and one ulp
        // beyond it, with the hit's t as the device computes it.
        let arith = device_arith();
        for r in rays.clone().iter().take(2048) {
            let h = model_trace(&bvh, r, arith.fma_fused);
            if h.prim != u32::MAX && !arith.contracts {
                for t_max in [h.t, f32::from_bits(h.t.to_bits() + 1)] {
                    rays.push(RayIn { t_max, ..*r });
                }
            }
        }
        let gpu = trace_gpu(&gs, &rays);
        let s = compare_traversal(&format!("soup {n}"), &bvh, &rays, &gpu);
        assert!(s.hits > rays.len() / 10, "too few hits to test anything: {s:?}");
    }
}

/// The box space on the GPU: a soup moved far from the origin, shrunk and grown (its f16
/// boxes relative to its own centre and size) still traverses as the twin does, bit for bit.
#[test]
fn traversal_matches_cpu_far_from_the_origin_and_at_any_scale() {
    for (offset, scale) in
        [(Vec3::new(1000.0, -3000.0, 50.0), 1.0), (Vec3::ZERO, 1e-6), (Vec3::new(-2e7, 0.0, 3e7), 1e6)]
    {
        let tris = moved(&soup(5, 300), offset, scale);
        let (bvh, _, gs) = upload(&scene_of(tris.clone()));
        let rays = rays_for(&tris, 105, 4096);
        let gpu = trace_gpu(&gs, &rays);
        let s = compare_traversal(&format!("soup at {offset} x {scale}"), &bvh, &rays, &gpu);
        assert!(s.hits > rays.len() / 10, "too few hits to test anything: {s:?}");
    }
}

#[test]
fn traversal_matches_cpu_on_shipped_scenes() {
    for name in ["cornell-wall", "underwater"] {
        let scene = shipped(name);
        let (bvh, _, gs) = upload(&scene);
        let mut rays = rays_for(&scene.triangles, 7, 16384);
        // Camera rays too: what the path tracer traces first.
        let mut rng = Pcg64::seed_from_u64(8);
        let cam = scene.camera;
        let right = cam.forward.cross(cam.up).normalize();
        let th = (cam.yfov * 0.5).tan();
        for _ in 0..4096 {
            let (x, y) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            let d = (cam.forward + th * (x * right + y * cam.up)).normalize();
            rays.push(RayIn { o: cam.position.to_array(), t_max: f32::MAX, d: d.to_array(), pad: 0 });
        }
        let gpu = trace_gpu(&gs, &rays);
        let s = compare_traversal(name, &bvh, &rays, &gpu);
        assert!(s.hits > rays.len() / 2, "{name}: too few hits: {s:?}");
    }
}

/// Closed meshes seen from inside: rays at every vertex, every edge midpoint and in random
/// directions all hit on the GPU (intersect_scene and occluded), and a flat grid hit straight
/// down (zero x and y direction) at its shared vertices and edges.
#[test]
fn gpu_traversal_is_watertight() {
    let cube = grid_cube(8);
    let sphere = icosphere(3);
    let plane: Vec<Triangle> = grid_cube(6).into_iter().filter(|t| t.p.iter().all(|p| p.z == 1.0)).collect();
    let cases: [(&str, &Vec<Triangle>, Vec<Vec3>); 2] = [
        (
            "grid cube",
            &cube,
            vec![
                Vec3::ZERO,
                Vec3::new(0.25, 0.0, 0.0),
                Vec3::new(0.5, 0.5, -0.25),
                Vec3::new(-0.3, 0.123, 0.77),
                Vec3::new(0.999, -0.999, 0.5),
            ],
        ),
        (
            "icosphere",
            &sphere,
            vec![
                Vec3::ZERO,
                Vec3::new(0.3, -0.2, 0.1),
                Vec3::new(-0.61, 0.4, 0.55),
                Vec3::new(0.0, 0.9, 0.0),
            ],
        ),
    ];
    let mut rng = Pcg64::seed_from_u64(43);
    for (name, tris, origins) in cases {
        let (bvh, _, gs) = upload(&scene_of(tris.clone()));
        let mut rays = Vec::new();
        for &o in &origins {
            for t in tris.iter() {
                for e in 0..3 {
                    for p in [t.p[e], 0.5 * (t.p[e] + t.p[(e + 1) % 3])] {
                        rays.push(RayIn { o: o.to_array(), t_max: f32::MAX, d: (p - o).to_array(), pad: 0 });
                    }
                }
            }
            for _ in 0..2000 {
                rays.push(RayIn {
                    o: o.to_array(),
                    t_max: f32::MAX,
                    d: rand_dir(&mut rng).to_array(),
                    pad: 0,
                });
            }
        }
        let gpu = trace_gpu(&gs, &rays);
        let misses: Vec<&RayIn> = rays
            .iter()
            .zip(&gpu)
            .filter(|(_, g)| g.prim == u32::MAX || g.occluded == 0)
            .map(|(r, _)| r)
            .collect();
        assert!(
            misses.is_empty(),
            "{name}: {} of {} GPU rays from inside escape, e.g. {:?}",
            misses.len(),
            rays.len(),
            &misses[..misses.len().min(4)]
        );
        compare_traversal(name, &bvh, &rays, &gpu);
    }

    let (bvh, _, gs) = upload(&scene_of(plane.clone()));
    let mut rays = Vec::new();
    for t in &plane {
        for e in 0..3 {
            for p in [t.p[e], 0.5 * (t.p[e] + t.p[(e + 1) % 3])] {
                if p.x.abs() >= 1.0 || p.y.abs() >= 1.0 {
                    continue; // the plane's outer border
                }
                for o in
                    [p + Vec3::Z, p + Vec3::new(0.3, -0.2, 2.0), p - Vec3::Z, p + Vec3::new(0.0, 0.5, 1.0)]
                {
                    rays.push(RayIn { o: o.to_array(), t_max: f32::MAX, d: (p - o).to_array(), pad: 0 });
                }
            }
        }
    }
    let gpu = trace_gpu(&gs, &rays);
    let misses = gpu.iter().filter(|g| g.prim == u32::MAX).count();
    assert_eq!(misses, 0, "plane: {misses} of {} GPU rays at shared vertices / edges miss", rays.len());
    compare_traversal("plane", &bvh, &rays, &gpu);
}

/// Degenerate triangles (points, collinear, repeated vertices) among a soup: the GPU never
/// hits them and writes no NaN; rays with zero direction components and t_max = f32::MAX.
#[test]
fn gpu_traversal_ignores_degenerate_triangles() {
    let mut tris = soup(51, 300);
    let p = Vec3::new(0.1, 0.2, 0.3);
    for i in 0..200 {
        let q = p + Vec3::splat(i as f32 * 0.01);
        tris.push(tri(q, q, q, 9));
        tris.push(tri(q, q + Vec3::X * 0.1, q + Vec3::X * 0.3, 9));
        tris.push(tri(q, q + Vec3::Y, q, 9));
    }
    let mut scene = scene_of(tris.clone());
    scene.materials.extend(std::iter::repeat_n(scene.materials[0].clone(), 9));
    let (bvh, _, gs) = upload(&scene);
    let mut rays = rays_for(&tris, 52, 8192);
    // Along the degenerate triangles' line and at their points.
    for i in 0..200 {
        let q = p + Vec3::splat(i as f32 * 0.01);
        for d in [Vec3::X, Vec3::Y, Vec3::ONE.normalize(), -Vec3::Z] {
            rays.push(RayIn { o: (q - d).to_array(), t_max: f32::MAX, d: d.to_array(), pad: 0 });
        }
    }
    let gpu = trace_gpu(&gs, &rays);
    for (r, g) in rays.iter().zip(&gpu) {
        assert!(g.t.is_finite() && g.u.is_finite() && g.v.is_finite(), "{r:?}: {g:?}");
        if g.prim != u32::MAX {
            let input = bvh.perm()[g.prim as usize] as usize;
            assert_ne!(tris[input].material, 9, "{r:?} hit degenerate triangle {input}");
        }
    }
    compare_traversal("degenerate", &bvh, &rays, &gpu);
}

/// Empty scene: the empty BVH's one record (the header and a root leaf of no triangles) misses
/// everything on the GPU, as on the CPU.
#[test]
fn traversal_of_an_empty_scene_misses() {
    let bvh = Bvh::build(&[]);
    // GpuScene::upload gives empty arrays 4-byte buffers, less than one struct: bind one
    // zeroed element each instead (the kernel must not read them).
    let gs = GpuScene {
        nodes: storage("nodes", bvh.records()),
        triangles: storage("triangles", &[tracer::bvh::GpuTriangle::default()]),
        normals: storage("normals", &[tracer::gpu_scene::TriNormals::default()]),
        materials: storage("materials", &[tracer::gpu_scene::GpuMaterial::default()]),
        emitters: storage("emitters", &[tracer::emitters::AliasEntry::default()]),
        emitter_count: 0,
    };
    let rays: Vec<RayIn> = (0..64)
        .map(|i| RayIn { o: [0.0, 0.0, i as f32], t_max: f32::MAX, d: [0.0, 0.0, -1.0], pad: 0 })
        .collect();
    let gpu = trace_gpu(&gs, &rays);
    for g in &gpu {
        assert_eq!(g.prim, u32::MAX);
        assert_eq!(g.occluded, 0);
    }
    compare_traversal("empty", &bvh, &rays, &gpu);
}

// ---- packed boxes ------------------------------------------------------------------------

/// WGSL's `decode_bounds` is `packed::decode_bounds` bit for bit: on every zero or normal f16
/// in each of the six slots (what the packer writes; it never writes a subnormal) and on every
/// child box of the shipped scenes' records.
#[test]
fn gpu_decodes_packed_boxes_as_the_twin() {
    let normal_or_zero = |h: u16| {
        let e = (h >> 10) & 0x1f;
        (1..31).contains(&e) || h & 0x7fff == 0
    };
    let halves: Vec<u32> = (0..=u16::MAX).filter(|&h| normal_or_zero(h)).map(u32::from).collect();
    let mut inputs: Vec<[u32; 4]> = Vec::new();
    for (k, chunk) in halves.chunks(6).enumerate() {
        // Rotate which slot each value lands in, so every value meets every slot.
        let v: Vec<u32> = (0..6).map(|j| chunk[(j + k) % chunk.len()]).collect();
        inputs.push([v[0] | v[1] << 16, v[2] | v[3] << 16, v[4] | v[5] << 16, 0]);
        inputs.push([v[1] | v[2] << 16, v[3] | v[4] << 16, v[5] | v[0] << 16, 0]);
    }
    for name in ["cornell-wall", "underwater", "door-ajar"] {
        let bvh = Bvh::build(&shipped(name).triangles);
        for r in &bvh.records()[1..] {
            inputs.extend([r.a, r.b].map(|c| [c.bounds[0], c.bounds[1], c.bounds[2], 0]));
        }
    }
    let p = params(inputs.len() as u32);
    let (pb, ib, ob) =
        (uniform(&p), storage("boxes in", &inputs), output::<[f32; 4]>("boxes out", 2 * inputs.len()));
    dispatch("decode_boxes", None, &[(0, &pb), (13, &ib), (14, &ob)], inputs.len() as u32);
    let out: Vec<[f32; 4]> = read(&ob, 2 * inputs.len());
    let mut failures = Vec::new();
    for (i, w) in inputs.iter().enumerate() {
        let (min, max) = tracer::bvh::packed::decode_bounds([w[0], w[1], w[2]]);
        let gpu = [Vec3::from_slice(&out[2 * i][..3]), Vec3::from_slice(&out[2 * i + 1][..3])];
        let same = |a: Vec3, b: Vec3| (0..3).all(|k| a[k].to_bits() == b[k].to_bits());
        if !same(gpu[0], min) || !same(gpu[1], max) {
            failures.push(format!("{w:08x?}: GPU {gpu:?}, twin {min} .. {max}"));
        }
    }
    assert_no_failures(&failures, inputs.len(), "boxes decoded differently");
}

// ---- offset_ray --------------------------------------------------------------------------

/// The WGSL `offset_ray` in Rust (the test's model; scene.wgsl has no Rust twin).
fn offset_model(p: Vec3, n: Vec3) -> Vec3 {
    Vec3::from_array(std::array::from_fn(|i| {
        if p[i].abs() < 1.0 / 32.0 {
            p[i] + (1.0 / 32.0 / 65536.0) * n[i]
        } else {
            let of = (256.0 * n[i]) as i32;
            let bits = p[i].to_bits() as i32;
            let moved = if p[i] < 0.0 { bits.wrapping_sub(of) } else { bits.wrapping_add(of) };
            f32::from_bits(moved as u32)
        }
    }))
}

#[test]
fn offset_ray_moves_points_to_the_normal_side() {
    let mags = [0.0f32, 1e-38, 1e-30, 1e-8, 0.01, 0.031249998, 0.03125, 0.5, 1.0, 3.7, 1e3, 1e6, 1e20, 1e37];
    let mut rng = Pcg64::seed_from_u64(9);
    let mut pts = Vec::new();
    let normals: Vec<Vec3> = [Vec3::X, -Vec3::Y, Vec3::Z, Vec3::new(1e-3, 0.0, 1.0)]
        .into_iter()
        .map(Vec3::normalize)
        .chain((0..12).map(|_| rand_dir(&mut rng)))
        .collect();
    for &n in &normals {
        for &m in &mags {
            for sign in [1.0f32, -1.0] {
                // All components of one magnitude, and mixed with random magnitudes.
                pts.push((Vec3::splat(sign * m), n));
                let other = mags[rng.random_range(0..mags.len())];
                pts.push((Vec3::new(sign * m, -other, other * 0.5), n));
            }
        }
        pts.push((Vec3::splat(-0.0), n));
    }
    let inputs: Vec<[f32; 4]> =
        pts.iter().flat_map(|(p, n)| [p.extend(0.0).to_array(), n.extend(0.0).to_array()]).collect();
    let p = params(pts.len() as u32);
    let (pb, ib, ob) =
        (uniform(&p), storage("offset in", &inputs), output::<[f32; 4]>("offset out", pts.len()));
    dispatch("offset", None, &[(0, &pb), (9, &ib), (10, &ob)], pts.len() as u32);
    let out: Vec<[f32; 4]> = read(&ob, pts.len());
    for (&(p, n), o) in pts.iter().zip(&out) {
        let g = Vec3::new(o[0], o[1], o[2]);
        assert!(g.is_finite(), "offset_ray({p}, {n}) = {g}");
        let m = offset_model(p, n);
        for i in 0..3 {
            // Bit-exact on the integer path; within an ulp on the float path (the device may
            // fuse p + k * n, or flush denormals).
            let ok = if p[i].abs() < 1.0 / 32.0 {
                ulps(g[i], m[i]) <= 1 || (g[i] - m[i]).abs() <= f32::MIN_POSITIVE
            } else {
                g[i].to_bits() == m[i].to_bits()
            };
            assert!(ok, "offset_ray({p}, {n})[{i}]: gpu {} model {}", g[i], m[i]);
            // Each coordinate moves along n's component (or stays).
            let moved = (g[i] as f64 - p[i] as f64) * n[i].signum() as f64;
            assert!(moved >= 0.0, "offset_ray({p}, {n})[{i}] moved against n: {}", g[i]);
        }
        let along = (g.as_dvec3() - p.as_dvec3()).dot(n.as_dvec3());
        assert!(along > 0.0, "offset_ray({p}, {n}) = {g} is not on the normal's side");
    }
}

//! WGSL rng / sampling functions run on the GPU (shaders/tests/test_sampling.wgsl)
//! against their Rust twins in gpu::sampling, and chi-square tests of the
//! GPU samplers against their densities.

use bytemuck::{Pod, Zeroable};
use glam::{Vec2, Vec3};
use gpu::sampling::{self, Rng};
use gpu::testing::{bin_cosine, bin_triangle, chi_square, ctx, sidak};

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct TestParams {
    count: u32,
    frame: u32,
    seed: u32,
    _pad: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct SampleOut {
    cosine: [f32; 4],
    triangle: [f32; 4],
    tangent: [f32; 4],
    bitangent: [f32; 4],
    normal: [f32; 4],
    rand_f: [f32; 4],
    rand_u: [u32; 4],
    hash: [u32; 4],
    jitter: [f32; 4],
    bits: [u32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct ChiOut {
    direction: [f32; 4],
    triangle: [f32; 4],
}

#[test]
fn structs_match_wgsl() {
    gpu::assert_wgsl_layout!(
        gpu::layout::shader_struct_layout("test_sampling", "TestParams"),
        TestParams { count, frame, seed, _pad }
    );
    gpu::assert_wgsl_layout!(
        gpu::layout::shader_struct_layout("test_sampling", "SampleOut"),
        SampleOut { cosine, triangle, tangent, bitangent, normal, rand_f, rand_u, hash, jitter, bits }
    );
    gpu::assert_wgsl_layout!(
        gpu::layout::shader_struct_layout("test_sampling", "ChiOut"),
        ChiOut { direction, triangle }
    );
}

/// Runs entry point `entry` over `count` invocations; returns the output
/// buffer's contents.
fn run<T: Pod>(entry: &str, params: TestParams, inputs: &[[f32; 2]], normals: &[[f32; 4]]) -> Vec<T> {
    let c = ctx();
    let pipeline = gpu::shader::compute_pipeline(c, "test_sampling", entry).unwrap();
    let params_buf = gpu::uniform_buffer(c, "params", &params);
    let out = gpu::storage_buffer_zeroed(c, "out", params.count as u64 * size_of::<T>() as u64).unwrap();
    let bind_group = if entry == "twins" {
        let inputs = gpu::storage_buffer(c, "inputs", inputs).unwrap();
        let normals = gpu::storage_buffer(c, "normals", normals).unwrap();
        gpu::testing::bind_buffers(
            c,
            &pipeline,
            0,
            entry,
            &[(0, &params_buf), (1, &inputs), (2, &normals), (3, &out)],
        )
    } else {
        gpu::testing::bind_buffers(c, &pipeline, 0, entry, &[(0, &params_buf), (4, &out)])
    };
    gpu::testing::run_kernel(c, &pipeline, entry, &[&bind_group], [params.count.div_ceil(64), 1, 1]);
    gpu::read_buffer(c, &out, ..).unwrap()
}

fn uniform_normal(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = sampling::TWO_PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z).normalize()
}

/// Largest |a - b| relative to the larger vector's magnitude (componentwise
/// relative error is meaningless for components near zero).
fn rel_err(a: &[f32], b: &[f32]) -> f64 {
    let scale = a.iter().chain(b).fold(0.0f64, |m, &x| m.max((x as f64).abs())).max(f64::MIN_POSITIVE);
    a.iter().zip(b).map(|(&x, &y)| (x as f64 - y as f64).abs()).fold(0.0, f64::max) / scale
}

#[test]
fn gpu_matches_rust_twins() {
    const TOL: f64 = 1e-6;
    let mut inputs: Vec<[f32; 2]> = vec![
        [0.0, 0.0],
        [0.5, 0.5],
        [0.5, 0.0],
        [0.0, 0.5],
        [1.0 - sampling::INV_2_POW_24, 1.0 - sampling::INV_2_POW_24],
        [0.25, 0.75],
        [0.999, 0.001],
        [1e-7, 0.5],
    ];
    let mut normals: Vec<[f32; 4]> =
        [Vec3::Z, -Vec3::Z, Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::new(1.0, 0.0, -0.0)]
            .iter()
            .chain(&[Vec3::new(1e-4, 0.0, -1.0).normalize(), Vec3::new(0.6, 0.0, -0.8)])
            .map(|n| [n.x, n.y, n.z, 0.0])
            .collect();
    let mut input_rng = Rng::new(12345, 0, 99);
    while inputs.len() < 4096 {
        inputs.push(input_rng.next_2f().to_array());
    }
    while normals.len() < inputs.len() {
        let n = uniform_normal(input_rng.next_2f());
        normals.push([n.x, n.y, n.z, 0.0]);
    }

    for (frame, seed) in [(0u32, 0u32), (7, 0xDEAD_BEEF), (u32::MAX, 3)] {
        let params = TestParams { count: inputs.len() as u32, frame, seed, _pad: 0 };
        let out: Vec<SampleOut> = run("twins", params, &inputs, &normals);
        assert_eq!(out.len(), inputs.len());
        let mut worst = [0.0f64; 4];
        for (i, o) in out.iter().enumerate() {
            let i32_ = i as u32;
            // Integers: bit-exact.
            assert_eq!(
                o.hash,
                sampling::pcg4d([i32_, frame, seed, i32_.wrapping_mul(0x9E37_79B9)]),
                "pcg4d {i}"
            );
            let mut r = Rng::new(i32_, frame, seed);
            let ru = [r.next_u32(), r.next_u32(), r.next_u32(), r.next_u32()];
            assert_eq!(o.rand_u, ru, "rand_u32 {i}");
            // rand_f32 values are k / 2^24: exact in f32, so bit-exact too.
            let mut r = Rng::new(i32_, frame, seed);
            r.next_u32();
            r.next_u32();
            let rf = [r.next_f32(), r.next_f32(), r.next_f32(), r.next_f32()];
            assert_eq!(o.rand_f, rf, "rand_f32 {i}");
            // Fixed point to k / 2^24 too.
            let (j0, j1) = (
                sampling::pixel_jitter(i32_, frame, seed),
                sampling::pixel_jitter(i32_, frame.wrapping_add(1), seed),
            );
            assert_eq!(o.jitter, [j0.x, j0.y, j1.x, j1.y], "pixel_jitter {i}");
            // The sampler's parts on all 32 bits of arbitrary inputs (the hash's lanes).
            let h = o.hash;
            let bits =
                [sampling::sobol_second(h[0]), sampling::owen_scramble(h[1], h[2]), h[3].reverse_bits(), 0];
            assert_eq!(o.bits, bits, "sobol_second / owen_scramble / reverseBits {i}");

            // Floats: within TOL relative.
            let u = Vec2::from(inputs[i]);
            let d = sampling::cosine_hemisphere(u);
            let e = rel_err(&o.cosine[..3], &d.to_array());
            worst[0] = worst[0].max(e);
            assert!(e <= TOL, "cosine_hemisphere({u}) {i}: gpu {:?} cpu {d} (rel {e:e})", o.cosine);
            let pdf = sampling::cosine_hemisphere_pdf(d.z);
            let e = rel_err(&o.cosine[3..], &[pdf]);
            worst[1] = worst[1].max(e);
            assert!(e <= TOL, "pdf {i}: gpu {} cpu {pdf} (rel {e:e})", o.cosine[3]);

            let b = sampling::sample_triangle(u);
            let e = rel_err(&o.triangle[..3], &b.to_array());
            worst[2] = worst[2].max(e);
            assert!(e <= TOL, "sample_triangle({u}) {i}: gpu {:?} cpu {b} (rel {e:e})", o.triangle);

            let n = Vec3::from_slice(&normals[i][..3]);
            let m = sampling::onb(n);
            for (g, col) in [(&o.tangent, m.x_axis), (&o.bitangent, m.y_axis), (&o.normal, m.z_axis)] {
                let e = rel_err(&g[..3], &col.to_array());
                worst[3] = worst[3].max(e);
                assert!(e <= TOL, "onb({n}) {i}: gpu {:?} cpu {col} (rel {e:e})", g);
            }
        }
        eprintln!(
            "frame {frame} seed {seed}: worst relative error cosine {:.2e}, pdf {:.2e}, triangle {:.2e}, onb {:.2e}",
            worst[0], worst[1], worst[2], worst[3]
        );
    }
}

/// Chi-square of GPU samples (GPU rng + mapping) against the densities:
/// cosine_hemisphere against cos(theta)/pi on cells of equal probability
/// (uniform in cos^2(theta) x phi), sample_triangle against the uniform
/// density on the n^2 equal-area cells of a regular subdivision. Šidák
/// correction over all tests at overall p >= 0.01.
#[test]
fn gpu_samplers_pass_chi_square() {
    let n: u32 = if ctx().info.is_software() { 1 << 19 } else { 1 << 22 };
    let seeds = [1u32, 2, 0xC0FFEE];
    let alpha = sidak(0.01, 2 * seeds.len());
    for seed in seeds {
        let params = TestParams { count: n, frame: 5, seed, _pad: 0 };
        let out: Vec<ChiOut> = run("chi_samples", params, &[], &[]);

        let (counts, below) =
            bin_cosine(out.iter().map(|o| [o.direction[0], o.direction[1], o.direction[2]]), 16, 32);
        assert_eq!(below, 0, "directions below the horizon");
        let expected = vec![n as f64 / counts.len() as f64; counts.len()];
        let chi = chi_square(&counts, &expected);
        eprintln!("cosine seed {seed}: {chi:?}");
        assert!(
            chi.p_value >= alpha,
            "cosine_hemisphere fails chi-square (seed {seed}): {chi:?}, alpha {alpha:e}"
        );
        for o in &out {
            let len = Vec3::from_slice(&o.direction[..3]).length();
            assert!((len - 1.0).abs() < 1e-5, "non-unit direction {:?}", o.direction);
        }

        let (counts, outside) =
            bin_triangle(out.iter().map(|o| [o.triangle[0], o.triangle[1], o.triangle[2]]), 16);
        assert!(outside as f64 <= 1e-5 * n as f64, "{outside} samples on/over the far edge");
        let inside = (n as u64 - outside) as f64;
        let expected = vec![inside / counts.len() as f64; counts.len()];
        let chi = chi_square(&counts, &expected);
        eprintln!("triangle seed {seed}: {chi:?}");
        assert!(
            chi.p_value >= alpha,
            "sample_triangle fails chi-square (seed {seed}): {chi:?}, alpha {alpha:e}"
        );
    }
}

/// The same binning on the Rust twins (checks the test machinery itself, and
/// that it rejects a wrong density).
#[test]
fn cpu_twins_pass_chi_square_and_wrong_density_fails() {
    let n = 1u32 << 18;
    let mut rng = Rng::new(0, 0, 77);
    let dirs: Vec<[f32; 3]> = (0..n).map(|_| sampling::cosine_hemisphere(rng.next_2f()).to_array()).collect();
    let (counts, _) = bin_cosine(dirs.iter().copied(), 16, 32);
    let expected = vec![n as f64 / counts.len() as f64; counts.len()];
    let alpha = sidak(0.01, 2);
    let chi = chi_square(&counts, &expected);
    assert!(chi.p_value >= alpha, "{chi:?}");
    // Uniform-hemisphere directions (z = u) are not cosine distributed.
    let mut rng = Rng::new(0, 0, 78);
    let wrong = (0..n).map(|_| {
        let u = rng.next_2f();
        let r = (1.0 - u.x * u.x).sqrt();
        let phi = sampling::TWO_PI * u.y;
        [r * phi.cos(), r * phi.sin(), u.x]
    });
    let (counts, _) = bin_cosine(wrong, 16, 32);
    let chi = chi_square(&counts, &expected);
    assert!(chi.p_value < 1e-6, "uniform hemisphere should fail: {chi:?}");

    let mut rng = Rng::new(0, 0, 79);
    let barys: Vec<[f32; 3]> = (0..n).map(|_| sampling::sample_triangle(rng.next_2f()).to_array()).collect();
    let (counts, outside) = bin_triangle(barys.iter().copied(), 16);
    let expected = vec![(n as u64 - outside) as f64 / counts.len() as f64; counts.len()];
    let chi = chi_square(&counts, &expected);
    assert!(chi.p_value >= alpha, "{chi:?}");
    // Without the square root, samples crowd the b0 vertex.
    let mut rng = Rng::new(0, 0, 80);
    let wrong = (0..n).map(|_| {
        let u = rng.next_2f();
        let b0 = 1.0 - u.x;
        let b1 = u.y * u.x;
        [b0, b1, 1.0 - b0 - b1]
    });
    let (counts, _) = bin_triangle(wrong, 16);
    let chi = chi_square(&counts, &expected);
    assert!(chi.p_value < 1e-6, "linear triangle map should fail: {chi:?}");
}

#[test]
fn chi_square_pools_low_count_cells() {
    // 10 cells expecting 1 each pool into 2 cells expecting 5.
    let chi = chi_square(&[1; 10], &[1.0; 10]);
    assert_eq!(chi.cells, 2);
    assert_eq!(chi.dof, 1);
    assert!(chi.p_value > 0.99);
    // Known value: chi2 = 3.84 at 1 dof is p ~ 0.05.
    let p = statrs::function::gamma::gamma_ur(0.5, 3.841_458_820_694_124 / 2.0);
    assert!((p - 0.05).abs() < 1e-9, "{p}");
    // chi2 = 20^2/100 * 2 = 8 at 1 dof: p = erfc(2).
    let chi = chi_square(&[80, 120], &[100.0, 100.0]);
    assert!((chi.statistic - 8.0).abs() < 1e-12 && chi.dof == 1, "{chi:?}");
    assert!((chi.p_value - 0.004_677_734_981_047_266).abs() < 1e-12, "{chi:?}");
    // A hit in a cell of zero expectation is an outright failure.
    assert_eq!(chi_square(&[1, 9], &[0.0, 10.0]).p_value, 0.0);
}

//! The smooth dielectric through the test kernels of `shaders/tests/test_tracer.wgsl`
//! (`fresnel_dielectric` / `sample_dielectric` vs `tracer::materials`): the twins, the laws of
//! reflection and refraction, and the choice frequency by chi-square (overall p >= 0.01 with
//! the Šidák correction over [`CHI_TESTS`] tests).

mod common;

use common::kernel::*;
use common::*;
use glam::Vec3;
use gpu::testing::{ctx, sidak};
use rand::{Rng as _, SeedableRng};
use rand_pcg::Pcg64;

/// Chi-square tests in this file (the Šidák family): reflect / refract frequencies x 2 seeds.
const CHI_TESTS: usize = 2;

fn alpha() -> f64 {
    sidak(0.01, CHI_TESTS)
}

// ---- Smooth dielectric -------------------------------------------------------------------

const ETAS: [f32; 4] = [1.0 / 1.5, 1.5, 1.0 / 1.33, 1.33];

/// A unit incident direction at angle `theta` from `-n` (towards the surface), in the plane
/// spanned by `n` and a tangent rotated by `phi`.
fn incident(n: Vec3, theta: f32, phi: f32) -> Vec3 {
    let f = gpu::sampling::onb(n);
    let local = Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), -theta.cos());
    (f * local).normalize()
}

fn diel_in(wi: Vec3, n: Vec3, eta: f32, u: f32, cos_i: f32) -> DielIn {
    DielIn { wi: wi.to_array(), eta, n: n.to_array(), u, cos_i, ..Default::default() }
}

fn dielectric_gpu(inputs: &[DielIn]) -> Vec<DielOut> {
    let p = params(inputs.len() as u32);
    let (pb, ib, ob) =
        (uniform(&p), storage("dielectric in", inputs), output::<DielOut>("dielectric out", inputs.len()));
    dispatch("dielectric", None, &[(0, &pb), (5, &ib), (6, &ob)], inputs.len() as u32);
    read(&ob, inputs.len())
}

/// Exact Fresnel reflectance in f64 (the expectation of the chi-square test).
fn fresnel_f64(cos_i: f64, eta: f64) -> f64 {
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// The f32 cosines on both sides of the critical angle of `eta > 1`, as
/// `fresnel_dielectric` computes `sin2_t = eta^2 (1 - cos_i^2)`: the largest `cos_i` with
/// `sin2_t >= 1` (total internal reflection, F = 1) and the next f32 (`sin2_t < 1`, cos_t
/// tiny). f32 steps skip `sin2_t == 1` itself for glass and water.
fn critical_cos(eta: f32) -> (f32, f32) {
    let sin2_t = |c: f32| eta * eta * (1.0 - c * c).max(0.0);
    let c0 = (1.0 - 1.0 / (eta as f64 * eta as f64)).sqrt() as f32;
    let mut c = f32::from_bits(c0.to_bits() - 64);
    assert!(sin2_t(c) >= 1.0);
    while sin2_t(f32::from_bits(c.to_bits() + 1)) >= 1.0 {
        c = f32::from_bits(c.to_bits() + 1);
    }
    (c, f32::from_bits(c.to_bits() + 1))
}

/// Reflection law or Snell's law for a sample of `sample_dielectric(wi, n, eta, _)`, in f64:
/// unit direction, on the right side, `cos_o = cos_i` (reflection) or `eta sin_i = sin_t`
/// with parallel tangents (refraction). Returns the worst deviation.
fn law_error(wi: Vec3, n: Vec3, eta: f32, wo: Vec3, refracted: bool) -> f64 {
    let (wi, n, wo) = (wi.as_dvec3(), n.as_dvec3(), wo.as_dvec3());
    let cos_i = -wi.dot(n);
    let cos_o = wo.dot(n);
    let ti = wi + cos_i * n;
    let to = wo - cos_o * n;
    if refracted {
        let side = if cos_o < 0.0 { 0.0 } else { 1.0 };
        let snell = (eta as f64 * ti - to).length();
        side + snell + (wo.length() - 1.0).abs()
    } else {
        (cos_o - cos_i).abs() + (ti - to).length() + (wo.length() - wi.length()).abs()
    }
}

#[test]
fn dielectric_matches_rust_twins_and_obeys_the_laws() {
    use tracer::materials::{fresnel_dielectric, sample_dielectric};
    let mut rng = Pcg64::seed_from_u64(31);
    let mut inputs = Vec::new();
    let mut names = Vec::new();
    // Hard cases, for both sides of each interface.
    let axes = [Vec3::Z, -Vec3::X, Vec3::new(0.6, 0.0, 0.8), Vec3::new(0.0, -0.28, 0.96)];
    for &eta in &ETAS {
        for &n in &axes {
            let t = gpu::sampling::onb(n).x_axis;
            let mut push = |what: &str, wi: Vec3, cos_i: f32| {
                for u in [0.0, 0.5, 1.0 - gpu::sampling::INV_2_POW_24] {
                    inputs.push(diel_in(wi, n, eta, u, cos_i));
                    names.push(format!("{what} eta {eta} n {n} u {u}"));
                }
            };
            push("normal incidence", -n, 1.0);
            push("grazing (cos_i = 0)", t, 0.0);
            push("tiny cos_i", (t - 1e-7 * n).normalize(), 1e-7);
            push("cos_i = 1e-30", (t - 1e-30 * n).normalize(), 1e-30);
            push("slightly wrong side", (t + 1e-7 * n).normalize(), -1e-7);
            if eta > 1.0 {
                let (tir, inside) = critical_cos(eta);
                for (what, c) in [("critical angle (TIR side)", tir), ("just inside critical", inside)] {
                    push(what, ((1.0 - c * c).sqrt() * t - c * n).normalize(), c);
                }
            }
        }
    }
    let hard = inputs.len();
    while inputs.len() < 8192 {
        let eta = ETAS[rng.random_range(0..ETAS.len())];
        let n = rand_dir(&mut rng);
        let theta = rng.random_range(0.0..std::f32::consts::FRAC_PI_2);
        let wi = incident(n, theta, rng.random_range(0.0..std::f32::consts::TAU));
        let cos_i = rng.random_range(0.0..=1.0);
        inputs.push(diel_in(wi, n, eta, rng.random(), cos_i));
        names.push(format!("random {}", inputs.len()));
    }
    let out = dielectric_gpu(&inputs);
    let (mut worst_f, mut worst_wo, mut worst_law, mut flips) = (0.0f32, 0.0f32, 0.0f64, 0);
    for (i, (x, g)) in inputs.iter().zip(&out).enumerate() {
        let what = &names[i];
        let (wi, n) = (Vec3::from(x.wi), Vec3::from(x.n));
        assert!(
            g.wo.iter().chain([&g.weight, &g.f_wi, &g.f_cos]).all(|v| v.is_finite()),
            "{what}: non-finite output {g:?}"
        );
        // Near the critical angle F is steep in cos_i (dF/dcos_i ~ 1/cos_t), so rounding that
        // differs anywhere before it (a dot product, a fused multiply-add) moves F further.
        let steep = |cos: f32| {
            let sin2_t = x.eta as f64 * x.eta as f64 * (1.0 - cos as f64 * cos as f64);
            (1.0 - sin2_t).abs().sqrt() < 1e-2
        };
        let tol = |cos: f32| if steep(cos) { 1e-3 } else { 1e-5 };
        // Fresnel on identical cos_i.
        let f = fresnel_dielectric(x.cos_i, x.eta);
        let df = (f - g.f_cos).abs();
        assert!(df <= tol(x.cos_i), "{what}: F({}, {}) gpu {} rust {f}", x.cos_i, x.eta, g.f_cos);
        worst_f = worst_f.max(df);
        let cos_wi = (-wi.dot(n)).min(1.0);
        let f_wi = fresnel_dielectric(cos_wi, x.eta);
        assert!((f_wi - g.f_wi).abs() <= tol(cos_wi), "{what}: F(-dot(wi, n)) gpu {} rust {f_wi}", g.f_wi);
        if what.starts_with("critical") {
            assert_eq!(g.f_cos, 1.0, "{what}: F at the critical angle");
        }
        if what.starts_with("just inside") {
            assert!(g.f_cos < 1.0, "{what}: F {} is total", g.f_cos);
        }
        if what.starts_with("grazing") {
            assert_eq!(g.f_cos, 1.0, "{what}: F at grazing incidence");
        }
        let r = sample_dielectric(wi, n, x.eta, x.u);
        if (g.refracted != 0) != r.refracted {
            // The coin lands within rounding of F.
            assert!((x.u - f_wi).abs() <= tol(cos_wi), "{what}: refracted differs: {g:?} vs {r:?}");
            flips += 1;
            continue;
        }
        let dwo = (Vec3::from(g.wo) - r.wo).abs().max_element();
        assert!(dwo <= 1e-5, "{what}: wo gpu {:?} rust {}", g.wo, r.wo);
        worst_wo = worst_wo.max(dwo);
        assert!(
            (g.weight - r.weight).abs() <= 1e-5 * r.weight,
            "{what}: weight gpu {} rust {}",
            g.weight,
            r.weight
        );
        let law = law_error(wi, n, x.eta, Vec3::from(g.wo), g.refracted != 0);
        assert!(law < 1e-5, "{what}: GPU direction breaks the law by {law}: {g:?}");
        worst_law = worst_law.max(law);
    }
    eprintln!(
        "dielectric: {} inputs ({hard} hard cases): worst |dF| {worst_f:e}, |dwo| {worst_wo:e}, \
         law error {worst_law:e}; {flips} coin flips within rounding of F",
        inputs.len()
    );
}

/// Reflection frequency of the GPU sampler (GPU random numbers) against the exact Fresnel
/// term, for several incidence angles on both sides of glass and water; beyond the critical
/// angle every sample must reflect. One chi-square test (a sum over independent binomials)
/// per seed; the GPU also checks every sampled direction against the reflection law and
/// Snell's law. The same counts against Schlick's approximation must fail (power check).
#[test]
fn dielectric_choice_frequency_is_fresnel() {
    let per_config: u32 = if ctx().info.is_software() { 1 << 15 } else { 1 << 18 };
    let angles_deg = [0.0f32, 15.0, 30.0, 40.0, 45.0, 48.0, 55.0, 65.0, 75.0, 85.0, 89.0];
    let mut configs = Vec::new();
    let mut rng = Pcg64::seed_from_u64(44);
    for &eta in &ETAS {
        for &a in &angles_deg {
            let n = rand_dir(&mut rng);
            let wi = incident(n, a.to_radians(), rng.random_range(0.0..std::f32::consts::TAU));
            configs.push(diel_in(wi, n, eta, 0.0, 0.0));
        }
    }
    let count = per_config * configs.len() as u32;
    let mut tir_configs = 0;
    for seed in [3u32, 0x5EED] {
        let p = TestParams { count, per_config, frame: 9, seed, ..Default::default() };
        let (pb, cb, ob) =
            (uniform(&p), storage("configs", &configs), output::<u32>("counts", 2 * configs.len()));
        dispatch("dielectric_chi", None, &[(0, &pb), (7, &cb), (8, &ob)], count);
        let counts: Vec<u32> = read(&ob, 2 * configs.len());
        let mut cells = Vec::new();
        let mut schlick = Vec::new();
        tir_configs = 0;
        for (k, c) in configs.iter().enumerate() {
            let (reflected, bad) = (counts[2 * k] as u64, counts[2 * k + 1]);
            let (wi, n) = (Vec3::from(c.wi).as_dvec3(), Vec3::from(c.n).as_dvec3());
            let cos_i = (-wi.dot(n)).min(1.0);
            let f = fresnel_f64(cos_i, c.eta as f64);
            let what = format!("eta {} at {:.1} deg", c.eta, cos_i.clamp(-1.0, 1.0).acos().to_degrees());
            assert_eq!(bad, 0, "{what}: {bad} sampled directions break the laws");
            if f == 1.0 {
                tir_configs += 1;
                assert_eq!(
                    reflected,
                    per_config as u64,
                    "{what}: total internal reflection, yet {} refractions",
                    per_config as u64 - reflected
                );
                continue;
            }
            cells.push((reflected, per_config as u64, f));
            // Schlick with the same eta (r0 from the index ratio; TIR configurations excluded).
            let r0 = ((1.0 - c.eta as f64) / (1.0 + c.eta as f64)).powi(2);
            let cos = if c.eta > 1.0 {
                (1.0 - (c.eta as f64).powi(2) * (1.0 - cos_i * cos_i)).max(0.0).sqrt()
            } else {
                cos_i
            };
            let fs = (r0 + (1.0 - r0) * (1.0 - cos).powi(5)).clamp(1e-3, 1.0 - 1e-3);
            schlick.push((reflected, per_config as u64, fs));
        }
        let chi = binomial_chi_square(&cells);
        eprintln!("dielectric seed {seed}: {chi:?} over {} configurations ({tir_configs} TIR)", cells.len());
        assert!(
            chi.p_value >= alpha(),
            "reflection frequencies fail chi-square (seed {seed}): {chi:?}, alpha {:e}",
            alpha()
        );
        let wrong = binomial_chi_square(&schlick);
        assert!(wrong.p_value < 1e-6, "Schlick's approximation should be rejected: {wrong:?}");
    }
    assert!(tir_configs >= 4, "too few total-internal-reflection configurations");
}

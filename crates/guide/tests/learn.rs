//! The learning guide (`guide::learn`, `shaders/learn.wgsl`, the training half of
//! `shaders/pathtrace.wgsl`): the learn pass against its CPU twin on arbitrary sums, the
//! training signal against the bin integrals it must estimate where they are known in closed
//! form, determinism, and the layout and constants it shares with WGSL.
//!
//! lavapipe is required: without an adapter every GPU test fails (it does not skip).

mod common;

use common::{cuboid, diffuse, emitter, make_scene, quad, shipped};
use glam::Vec3;
use gpu::layout::shader_struct_layout;
use gpu::testing::{ctx, lock};
use guide::learn::{LearnParams, LearnSettings, Learner, STATE_STRIDE, learn_cpu};
use guide::{Builder, Built, EmitterPolicy, PassTiming};
use scene::{Camera, Scene};
use tracer::render::{TOTALS_ALPHA, TOTALS_IRRADIANCE, TOTALS_NO_IRRADIANCE, TOTALS_PER_VOXEL};
use tracer::training;
use tracer::{RenderSettings, Renderer};

fn built(scene: &Scene, renderer: &Renderer, policy: EmitterPolicy) -> Built {
    let b = Builder::new(ctx(), policy).unwrap();
    b.build(ctx(), scene, renderer, scene.settings.voxel_dims).unwrap()
}

/// A small deterministic generator for the synthetic sums.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u32 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 33) as u32
    }

    fn below(&mut self, n: u32) -> u32 {
        self.next() % n
    }
}

/// Training sums as a frame could leave them, with their hard cases: voxels without samples,
/// bins with carries into the high word, exponents from -30 to 40, zero moments.
fn synthetic_training(voxels: usize, rng: &mut Lcg) -> Vec<u32> {
    let mut t = Vec::with_capacity(voxels * training::STRIDE as usize);
    for _ in 0..voxels {
        let mut v = [0u32; training::STRIDE as usize];
        let samples = if rng.below(4) == 0 { 0 } else { 1 + rng.below(3000) };
        v[training::COUNT as usize] = samples;
        if samples > 0 {
            for b in 0..128 {
                if rng.below(3) > 0 {
                    v[2 * b] = rng.next();
                    v[2 * b + 1] = rng.below(3);
                }
                // Weights with no radiance (a dark direction) and none at all (never sampled).
                if rng.below(4) > 0 {
                    v[training::WEIGHTS as usize + 2 * b] = rng.next();
                    v[training::WEIGHTS as usize + 2 * b + 1] = rng.below(2);
                }
            }
            for k in 0..training::ALPHAS as usize {
                v[training::MOMENTS as usize + 2 * k] = rng.next();
                v[training::MOMENTS as usize + 2 * k + 1] = rng.below(2);
            }
        }
        v[training::EXPONENTS as usize] = (rng.below(71) as i32 - 30) as u32;
        v[training::EXPONENTS as usize + 1] = (rng.below(71) as i32 - 30) as u32;
        v[training::EXPONENTS as usize + 2] = (rng.below(71) as i32 - 30) as u32;
        t.extend_from_slice(&v);
    }
    t
}

/// The learn pass, twice on arbitrary sums (so the state accumulates), gives the CPU twin's
/// records and alphas bit for bit, its cleared sums and next exponents exactly, and its state
/// to f32 rounding.
#[test]
fn learn_pass_matches_its_cpu_twin() {
    let _g = lock();
    let scene = shipped("cornell-wall");
    let mut r = Renderer::new(ctx(), &scene, RenderSettings::new(8, 8, 4)).unwrap();
    let b = built(&scene, &r, EmitterPolicy::Auto);
    let settings = LearnSettings {
        prior_samples: 50.0,
        min_alpha_samples: 1000.0,
        bootstrap_min_samples: 2000.0,
        ..Default::default()
    };
    let learner = Learner::new(ctx(), &b, settings).unwrap();
    r.set_guiding(Some(&learner.guiding(&b))).unwrap();
    let voxels = b.guide.grid.count();
    let prior = learner.read_prior(ctx()).unwrap();
    let params = LearnParams {
        voxel_count: voxels as u32,
        curve: b.guide.settings.curve.id(),
        alpha: settings.alpha,
        prior_samples: settings.prior_samples,
        min_alpha_samples: settings.min_alpha_samples,
        bootstrap_min_samples: settings.bootstrap_min_samples,
        ..Default::default()
    };
    let mut rng = Lcg(7);
    let mut cpu_state = vec![0.0f32; voxels * STATE_STRIDE as usize];
    for round in 0..2 {
        let mut cpu_training = synthetic_training(voxels, &mut rng);
        learner.write_training(ctx(), &cpu_training);
        learner.update(ctx(), PassTiming::Auto).unwrap();
        let records = b.guide.read_irradiance_records(ctx()).unwrap();
        let totals: Vec<f32> = gpu::read_buffer(ctx(), &b.totals, ..).unwrap();
        let gpu_training = learner.read_training(ctx()).unwrap();
        let gpu_state = learner.read_state(ctx()).unwrap();
        let (ts, ss) = (training::STRIDE as usize, STATE_STRIDE as usize);
        let mut alphas_seen = std::collections::BTreeSet::new();
        let mut trained = 0;
        for v in 0..voxels {
            let want = learn_cpu(
                &mut cpu_training[v * ts..][..ts],
                &mut cpu_state[v * ss..][..ss],
                &prior[v],
                &params,
            );
            assert_eq!(records[v], want.record, "round {round} voxel {v}: record");
            let at = TOTALS_PER_VOXEL * v;
            assert_eq!(totals[at + TOTALS_ALPHA], want.alpha, "round {round} voxel {v}: alpha");
            let irradiance = &totals[at + TOTALS_IRRADIANCE..][..6];
            assert_eq!(irradiance, want.irradiance, "round {round} voxel {v}: irradiance");
            trained += usize::from(want.irradiance[0] != TOTALS_NO_IRRADIANCE);
            alphas_seen.insert(want.alpha.to_bits());
            let want_totals = tracer::record_totals_cpu(
                &want.record,
                b.guide.settings.curve,
                learner.settings.cosine_product,
            );
            assert_eq!(totals[at..at + 6], want_totals[..6], "round {round} voxel {v}: totals");
        }
        assert_eq!(gpu_training, cpu_training, "round {round}: cleared sums and next exponents");
        for (i, (g, c)) in gpu_state.iter().zip(&cpu_state).enumerate() {
            assert!((g - c).abs() <= 1e-6 * c.abs(), "round {round} state[{i}]: gpu {g} cpu {c}");
        }
        if round == 1 {
            assert!(alphas_seen.len() > 2, "several candidates chosen: {alphas_seen:?}");
            assert!(trained > 0 && trained < voxels, "voxels with and without irradiance: {trained}");
        }
    }
}

/// A plate facing +Z (the records' pole) inside a box whose walls all emit radiance 1: every
/// direction above the plate carries radiance 1, so bin b's integral of incident radiance is
/// its solid angle pi/32 in rows 0-3, and 0 below, and the cosine-weighted integral is known
/// too. Without next-event estimation (no MIS weights) the training sums over the samples must
/// estimate exactly these.
fn emitting_box() -> Scene {
    let mut t = Vec::new();
    cuboid(Vec3::splat(-1.0), Vec3::splat(1.0), true, 1, &mut t);
    quad(Vec3::new(-0.5, -0.5, -0.5), Vec3::X, Vec3::Y, 0, &mut t);
    let mut s = make_scene(t, vec![diffuse("plate", 0.5), emitter("walls", 1.0)], [8, 8, 8]);
    // Every camera ray hits the plate (1.4 m away, half-size 0.5 m: tan(0.3) * 1.4 = 0.43).
    s.camera = Camera::look_at(Vec3::new(0.0, 0.0, 0.9), Vec3::new(0.0, 0.0, -0.5), Vec3::Y, 0.6);
    s
}

/// Pooled over voxels, per sample: every bin's sum of L / p (times cos), and its sum of 1 / p.
fn pooled_bin_integrals(scene: &Scene, cosine: bool, frames: u32) -> (Vec<f64>, Vec<f64>, f64) {
    let mut settings = RenderSettings::new(256, 256, 2);
    settings.next_event = false;
    let mut r = Renderer::new(ctx(), scene, settings).unwrap();
    let b = built(scene, &r, EmitterPolicy::On);
    // Alpha stays 0.5 (no voxel reaches min_alpha_samples), which bounds the density below.
    let ls = LearnSettings { cosine, min_alpha_samples: f32::INFINITY, ..Default::default() };
    let learner = Learner::new(ctx(), &b, ls).unwrap();
    learner.update(ctx(), PassTiming::Auto).unwrap();
    r.set_guiding(Some(&learner.guiding(&b))).unwrap();
    for _ in 0..frames {
        r.render_frame().unwrap();
        learner.update(ctx(), PassTiming::Auto).unwrap();
    }
    let state = learner.read_state(ctx()).unwrap();
    let (mut sums, mut weights) = (vec![0.0f64; 128], vec![0.0f64; 128]);
    let mut n = 0.0f64;
    let w0 = guide::learn::STATE_WEIGHTS as usize;
    for v in state.chunks_exact(STATE_STRIDE as usize) {
        for b in 0..128 {
            sums[b] += v[b] as f64;
            weights[b] += v[w0 + b] as f64;
        }
        n += v[guide::learn::STATE_COUNT as usize] as f64;
    }
    (sums.iter().map(|s| s / n).collect(), weights.iter().map(|w| w / n).collect(), n)
}

/// The training signal divides by the sampling density, so it estimates each bin's integral
/// of incident radiance (times cosine under `cosine`), not the density it was sampled with.
/// Rows 0-2 are checked at 5 sigma from a variance bound (the mixture density is at least
/// half the cosine lobe's), row 3 only for its sign (1 / cos has infinite variance at the
/// horizon), rows 4-7 exactly 0.
#[test]
fn training_estimates_each_bins_integral_of_incident_radiance() {
    let _g = lock();
    let scene = emitting_box();
    // Every pixel trains once in GROUP_STRIDE frames.
    let frames = 4;
    assert_eq!(frames % training::GROUP_STRIDE, 0);
    for cosine in [false, true] {
        let (per_sample, weights, n) = pooled_bin_integrals(&scene, cosine, frames);
        let paths = 256 * 256 * frames / training::GROUP_STRIDE;
        assert_eq!(n, paths as f64, "one training vertex per training path, on the plate");
        let sector = std::f64::consts::PI / 8.0;
        for row in 0..8 {
            let (c_lo, c_hi) = (1.0 - (row + 1) as f64 / 4.0, 1.0 - row as f64 / 4.0);
            for a in 0..16 {
                let got = per_sample[row * 16 + a];
                if row >= 4 {
                    assert_eq!((got, weights[row * 16 + a]), (0.0, 0.0), "below the plate: row {row}");
                    continue;
                }
                // Radiance 1 in every direction: the ratio of the sums is the bin's mean
                // radiance (mean cosine under `cosine`) up to f32 and fixed-point rounding.
                let ratio = got / weights[row * 16 + a];
                let want_ratio = if cosine { 0.5 * (c_lo + c_hi) } else { 1.0 };
                let tol = if cosine { 0.02 } else { 1e-3 };
                assert!(
                    (ratio - want_ratio).abs() < tol,
                    "row {row} sector {a}: mean {ratio} vs {want_ratio}"
                );
                // Expected value and a bound on the second moment of one sample, with
                // p >= cos / (2 pi): E[x^2] = int x^2 p <= int 2 pi g^2 / cos over the bin.
                let (want, second) = if cosine {
                    (
                        sector * (c_hi * c_hi - c_lo * c_lo) / 2.0,
                        sector * 2.0 * std::f64::consts::PI * (c_hi * c_hi - c_lo * c_lo) / 2.0,
                    )
                } else {
                    (sector * (c_hi - c_lo), sector * 2.0 * std::f64::consts::PI * (c_hi / c_lo).ln())
                };
                if row == 3 && !cosine {
                    assert!(got > 0.0, "row 3 sector {a}: {got}");
                    continue;
                }
                let sigma = (second / n).sqrt();
                assert!(
                    (got - want).abs() <= 5.0 * sigma,
                    "cosine {cosine} row {row} sector {a}: {got:.5} vs {want:.5} (sigma {sigma:.5})"
                );
            }
        }
    }
}

/// A closed box whose every face emits radiance 1 and reflects half (a furnace): radiance is
/// 1 / (1 - 0.5) = 2 everywhere, in every direction. The bootstrapped target (the next
/// vertex's emission plus albedo / pi times its voxel's learned irradiance) has this as its
/// fixed point, so after frames of training on it the learned mean radiance is still 2 and
/// each voxel's irradiance over the hemisphere it learned is 2 pi. A target of the wrong scale
/// (no albedo, no 1 / pi, no emission) drifts away from it in a few frames. Without NEE, so
/// that every emission the paths add has MIS weight 1.
#[test]
fn the_bootstrapped_target_keeps_the_furnaces_radiance() {
    let _g = lock();
    let mut t = Vec::new();
    cuboid(Vec3::splat(-1.0), Vec3::splat(1.0), true, 0, &mut t);
    let glowing = scene::Material { emission: Vec3::ONE, ..diffuse("glowing", 0.5) };
    let mut scene = make_scene(t, vec![glowing], [6, 6, 6]);
    scene.camera = Camera::look_at(Vec3::new(0.0, 0.0, 0.9), Vec3::new(0.0, -0.3, -1.0), Vec3::Y, 1.2);
    let mut settings = RenderSettings::new(128, 128, 64);
    settings.next_event = false;
    let mut r = Renderer::new(ctx(), &scene, settings).unwrap();
    let b = built(&scene, &r, EmitterPolicy::On);
    let ls = LearnSettings { bootstrap_min_samples: 64.0, ..Default::default() };
    let learner = Learner::new(ctx(), &b, ls).unwrap();
    learner.update(ctx(), PassTiming::Auto).unwrap();
    r.set_guiding(Some(&learner.guiding(&b))).unwrap();
    let frames = 16;
    for _ in 0..frames {
        r.render_frame().unwrap();
        learner.update(ctx(), PassTiming::Auto).unwrap();
    }
    let state = learner.read_state(ctx()).unwrap();
    let totals: Vec<f32> = gpu::read_buffer(ctx(), &b.totals, ..).unwrap();
    let w0 = guide::learn::STATE_WEIGHTS as usize;
    let (mut sum, mut weight) = (0.0f64, 0.0f64);
    let (mut e_sum, mut trained) = (0.0f64, 0usize);
    for (v, s) in state.chunks_exact(STATE_STRIDE as usize).enumerate() {
        sum += s[..128].iter().map(|&x| x as f64).sum::<f64>();
        weight += s[w0..w0 + 128].iter().map(|&x| x as f64).sum::<f64>();
        let e = &totals[TOTALS_PER_VOXEL * v + TOTALS_IRRADIANCE..][..6];
        // Every axis of a trained voxel: each hemisphere holds bins its wall's samples reach.
        for &x in e.iter().filter(|&&x| x != TOTALS_NO_IRRADIANCE) {
            e_sum += x as f64;
            trained += 1;
        }
    }
    let mean = sum / weight;
    let e_mean = e_sum / trained as f64 / std::f64::consts::PI;
    assert!(trained > 6 * 20, "voxel axes that bootstrap: {trained}");
    assert!((mean - 2.0).abs() < 0.04, "learned mean radiance {mean}, want 2");
    assert!((e_mean - 2.0).abs() < 0.1, "learned irradiance {e_mean} pi, want 2 pi");
}

/// Fixed-point atomics make the training order-free: two learning runs give the same image
/// and the same records, bit for bit.
#[test]
fn two_learning_runs_give_the_same_bits() {
    let _g = lock();
    let scene = shipped("cornell-wall");
    let run = || {
        let mut r =
            Renderer::new(ctx(), &scene, RenderSettings::new(48, 48, scene.settings.max_depth)).unwrap();
        let b = Builder::new(ctx(), EmitterPolicy::Auto).unwrap();
        let (built, learner) = b.attach_learning(ctx(), &scene, &mut r, LearnSettings::default()).unwrap();
        for _ in 0..3 {
            r.render_frame().unwrap();
            learner.update(ctx(), PassTiming::Auto).unwrap();
        }
        let acc = r.accumulation().unwrap();
        (acc.sum, built.guide.read_irradiance_records(ctx()).unwrap(), learner.read_state(ctx()).unwrap())
    };
    let (a, b) = (run(), run());
    assert!(a.0 == b.0, "images differ");
    assert!(a.1 == b.1, "records differ");
    assert!(a.2.iter().map(|x| x.to_bits()).eq(b.2.iter().map(|x| x.to_bits())), "states differ");
    assert!(a.2.iter().any(|&x| x > 0.0), "the learner saw samples");
}

/// An emitter of radiance 1e30 and a zero-albedo floor: the learner's sums saturate or stay
/// zero, and neither the image nor the records take a NaN or infinity.
#[test]
fn extreme_radiance_keeps_the_learner_finite() {
    let _g = lock();
    let mut t = Vec::new();
    quad(Vec3::new(-1.0, 0.0, 1.0), Vec3::X * 2.0, Vec3::NEG_Z * 2.0, 0, &mut t);
    quad(Vec3::new(-0.2, 1.5, -0.2), Vec3::Z * 0.4, Vec3::X * 0.4, 1, &mut t);
    quad(Vec3::new(-1.0, 0.0, -1.0), Vec3::X * 2.0, Vec3::Y * 2.0, 2, &mut t);
    let materials = vec![diffuse("black", 0.0), emitter("sun", 1e30), diffuse("wall", 0.8)];
    let scene = make_scene(t, materials, [6, 6, 6]);
    let mut r = Renderer::new(ctx(), &scene, RenderSettings::new(32, 32, 8)).unwrap();
    let b = Builder::new(ctx(), EmitterPolicy::On).unwrap();
    let (built, learner) = b.attach_learning(ctx(), &scene, &mut r, LearnSettings::default()).unwrap();
    for _ in 0..3 {
        let f = r.render_frame().unwrap();
        learner.update(ctx(), PassTiming::Auto).unwrap();
        assert_eq!(f.nonfinite, 0);
    }
    assert!(learner.read_state(ctx()).unwrap().iter().all(|x| x.is_finite()));
    let totals: Vec<f32> = gpu::read_buffer(ctx(), &built.totals, ..).unwrap();
    assert!(totals.iter().all(|x| x.is_finite()));
    assert!(r.accumulation().unwrap().sum.iter().flatten().all(|x| x.is_finite()));
}

#[test]
fn learn_params_match_wgsl() {
    gpu::assert_wgsl_layout!(
        shader_struct_layout("learn", "LearnParams"),
        LearnParams {
            voxel_count,
            curve,
            alpha,
            prior_samples,
            min_alpha_samples,
            bootstrap_min_samples,
            pad1,
            pad2
        }
    );
}

/// A grid too large for the adapter's storage bindings is a clear error, not a crash.
#[test]
fn a_grid_too_large_for_the_training_sums_is_refused() {
    let limit = 128 << 20;
    let most = limit / training::VOXEL_BYTES;
    assert!(guide::learn::check_budget(most, limit).is_ok());
    let e = guide::learn::check_budget(most + 1, limit).unwrap_err().to_string();
    assert!(e.contains(&format!("{} voxels", most + 1)) && e.contains("MiB"), "{e}");
}

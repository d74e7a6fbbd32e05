//! CPU tests of the Rust guide: chi-square of its sampler against its pdf,
//! the pdf and the mixture integrate to 1, the mask against brute force, and
//! no NaN / Inf on hard cases.

mod record_common;
use record_common as common;

use std::f64::consts::{PI, TAU};

use common::{count_cells, expected_cells, test_normals, test_records, uniform_dir};
use glam::{Vec2, Vec3};
use gpu::sampling::Rng;
use gpu::testing::{chi_square, sidak};
use record::bins::{BIN_COUNT, bin_bounds, dir_to_bin, from_record_frame, sample_in_bin, to_record_frame};
use record::mask::hemisphere_mask;
use record::{Curve, Guide, IrradianceRecord, effective_alpha, mixture_pdf, pdf_guide, sample_guide};

#[test]
fn cpu_sampler_passes_chi_square_against_its_pdf() {
    let records = test_records();
    let normals = test_normals();
    let n = 1u64 << 18;
    let mut cases = Vec::new();
    for (rn, rec) in &records {
        for (nn, normal) in &normals {
            for curve in [Curve::Log, Curve::Linear] {
                if curve == Curve::Linear && *rn != "peaked" && *rn != "random" {
                    continue;
                }
                cases.push((*rn, *nn, *rec, *normal, curve));
            }
        }
    }
    let testable = cases.iter().filter(|c| !Guide::new(&c.2, c.3, c.4).is_empty()).count();
    let alpha = sidak(0.01, testable);
    let mut worst = 1.0f64;
    for (seed, (rn, nn, rec, normal, curve)) in cases.into_iter().enumerate() {
        let guide = Guide::new(&rec, normal, curve);
        let mut rng = Rng::new(0, seed as u32, 0xABCD);
        if guide.is_empty() {
            for _ in 0..1000 {
                let u = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
                assert!(guide.sample(u).is_none());
                assert_eq!(guide.pdf(uniform_dir(rng.next_2f())), 0.0);
            }
            continue;
        }
        let mut dirs = Vec::with_capacity(n as usize);
        for _ in 0..n {
            let u = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
            let s = guide.sample(u).expect("non-empty guide samples");
            assert_eq!(dir_to_bin(s.dir), s.bin);
            assert!(guide.weights[s.bin as usize] > 0.0);
            assert_eq!(s.pdf, guide.pdf(s.dir), "sampled pdf == evaluated pdf");
            assert!(s.pdf.is_finite() && s.pdf > 0.0);
            dirs.push(s.dir);
        }
        let chi = chi_square(&count_cells(dirs.into_iter()), &expected_cells(&guide, n));
        worst = worst.min(chi.p_value);
        assert!(chi.p_value >= alpha, "{rn} record, normal {nn}, {curve:?}: {chi:?} (alpha {alpha:e})");
    }
    eprintln!("{testable} chi-square cases, smallest p = {worst:.4}, Šidák alpha = {alpha:.2e}");
}

#[test]
fn chi_square_rejects_a_wrong_sampler() {
    // Uniform-in-theta samples inside each bin are not uniform in solid angle.
    let rec = IrradianceRecord::filled(15);
    let guide = Guide::new(&rec, Vec3::Y, Curve::Log);
    let n = 1u64 << 18;
    let mut rng = Rng::new(0, 0, 5);
    let dirs = (0..n).map(|_| {
        let s = guide.sample(Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32())).unwrap();
        let (cl, ch, _, _) = bin_bounds(s.bin);
        let (t0, t1) = ((ch as f64).acos(), (cl as f64).acos());
        let t = t0 + (t1 - t0) * rng.next_f32() as f64;
        let v = s.dir.as_dvec3();
        let s_old = (v.x * v.x + v.z * v.z).sqrt();
        let k = t.sin() / s_old.max(1e-12);
        glam::DVec3::new(v.x * k, t.cos(), v.z * k).as_vec3()
    });
    let chi = chi_square(&count_cells(dirs), &expected_cells(&guide, n));
    assert!(chi.p_value < 1e-6, "{chi:?}");
}

/// Midpoint quadrature over `n_cos x n_phi` cells uniform in cos and phi
/// (aligned with the bins, so the piecewise-constant guide pdf integrates
/// exactly; the cosine lobe to ~1e-6).
fn integrate(f: impl Fn(Vec3) -> f64, n_cos: usize, n_phi: usize) -> f64 {
    let mut sum = 0.0;
    for i in 0..n_cos {
        let c = 1.0 - (i as f64 + 0.5) * 2.0 / n_cos as f64;
        let s = (1.0 - c * c).sqrt();
        for j in 0..n_phi {
            let phi = (j as f64 + 0.5) * TAU / n_phi as f64;
            // A grid in the record frame, whose cells nest in the bins.
            sum += f(from_record_frame(glam::DVec3::new(s * phi.cos(), c, s * phi.sin()).as_vec3()));
        }
    }
    sum * 4.0 * PI / (n_cos * n_phi) as f64
}

#[test]
fn guide_and_mixture_pdfs_integrate_to_one() {
    for (rn, rec) in test_records() {
        for (nn, n) in test_normals() {
            for curve in Curve::ALL {
                let g = Guide::new(&rec, n, curve);
                let pg = integrate(|d| g.pdf(d) as f64, 256, 512);
                if g.is_empty() {
                    assert_eq!(pg, 0.0);
                } else {
                    assert!((pg - 1.0).abs() < 1e-4, "{rn} {nn} {curve:?}: {pg}");
                }
                for alpha in [0.25f32, 0.5, 0.9] {
                    let a = effective_alpha(alpha, &g);
                    let total = integrate(
                        |d| {
                            let cos = d.dot(n).max(0.0);
                            mixture_pdf(a, g.pdf(d), cos / std::f32::consts::PI) as f64
                        },
                        512,
                        1024,
                    );
                    assert!((total - 1.0).abs() < 1e-3, "{rn} {nn} {curve:?} alpha {alpha}: {total}");
                }
            }
        }
    }
}

#[test]
fn mask_is_exact_against_brute_force() {
    let mut rng = Rng::new(9, 9, 9);
    let mut normals: Vec<Vec3> = test_normals().into_iter().map(|(_, n)| n).collect();
    for _ in 0..60 {
        normals.push(uniform_dir(rng.next_2f()));
    }
    // Normals whose horizon passes through bin corners and edges.
    normals.push(Vec3::new(0.0, 0.75, 0.661_437_8).normalize());
    normals.push(Vec3::new(0.923_879_5, 0.0, 0.382_683_4));
    normals.push(Vec3::new(1.0, 0.0, -0.0));
    let grid = 24;
    for n in normals {
        let mask = hemisphere_mask(n);
        // bin_bounds are in the record frame.
        let nd = to_record_frame(n).as_dvec3();
        for b in 0..BIN_COUNT {
            let (cl, ch, pl, ph) = bin_bounds(b);
            let mut best = f64::NEG_INFINITY;
            for i in 0..=grid {
                let c = cl as f64 + (ch - cl) as f64 * i as f64 / grid as f64;
                let s = (1.0 - c * c).max(0.0).sqrt();
                for j in 0..=grid {
                    let phi = pl as f64 + (ph - pl) as f64 * j as f64 / grid as f64;
                    let d = glam::DVec3::new(s * phi.cos(), c, s * phi.sin());
                    best = best.max(d.dot(nd));
                }
            }
            if mask.contains(b) {
                assert!(best > -1e-3, "n {n}: bin {b} kept but max dot {best}");
            } else {
                assert!(best <= 1e-6, "n {n}: bin {b} masked but max dot {best}");
            }
        }
    }
}

#[test]
fn empty_and_fully_masked_guides_cannot_sample() {
    let g = Guide::new(&IrradianceRecord::EMPTY, Vec3::Y, Curve::Log);
    assert!(g.is_empty());
    assert_eq!(g.total, 0.0);
    assert_eq!(g.pdf(Vec3::Y), 0.0);
    assert!(g.sample(Vec3::splat(0.5)).is_none());
    assert_eq!(effective_alpha(0.5, &g), 0.0);
    assert_eq!(pdf_guide(&IrradianceRecord::EMPTY, Vec3::Y, Curve::Log, Vec3::X), 0.0);
    assert!(sample_guide(&IrradianceRecord::EMPTY, Vec3::Y, Curve::Log, Vec3::ZERO).is_none());
    // Only light from below a floor.
    let mut below = IrradianceRecord::EMPTY;
    below.set(120, 15);
    let g = Guide::new(&below, Vec3::Y, Curve::Log);
    assert!(g.is_empty());
    let g = Guide::new(&below, -Vec3::Y, Curve::Log);
    assert!(!g.is_empty());
    let s = g.sample(Vec3::splat(0.3)).unwrap();
    assert_eq!(s.bin, 120);
    assert!((s.pdf - 32.0 / std::f32::consts::PI).abs() < 1e-5);
    // Degenerate normals keep nothing.
    assert!(Guide::new(&IrradianceRecord::filled(15), Vec3::ZERO, Curve::Log).is_empty());
    assert!(Guide::new(&IrradianceRecord::filled(15), Vec3::NAN, Curve::Log).is_empty());
}

#[test]
fn no_nan_or_inf_on_hard_cases() {
    let mut one = IrradianceRecord::EMPTY;
    one.set(0, 15);
    let mut one_bottom = IrradianceRecord::EMPTY;
    one_bottom.set(127, 15);
    let mut records: Vec<IrradianceRecord> = test_records().into_iter().map(|(_, r)| r).collect();
    records.extend([one, one_bottom]);
    let s8 = std::f32::consts::FRAC_PI_8;
    let normals = [
        Vec3::Y,
        -Vec3::Y,
        Vec3::new(1.0, 0.0, -0.0),
        Vec3::new(s8.cos(), 0.0, s8.sin()),
        Vec3::new(-0.0, 0.0, -1.0),
        Vec3::new(0.0, 0.75, 0.661_437_8),
        Vec3::new(1e-7, 1.0, 0.0).normalize(),
        Vec3::new(1.0, 0.3, -0.7).normalize(),
    ];
    let mut dirs = vec![Vec3::Y, -Vec3::Y, Vec3::X, Vec3::new(1.0, -0.0, -0.0), Vec3::ZERO];
    for b in 0..BIN_COUNT {
        let (cl, ch, pl, ph) = bin_bounds(b);
        for c in [cl, ch] {
            for p in [pl, ph] {
                let s = (1.0 - c * c).max(0.0).sqrt();
                dirs.push(Vec3::new(s * p.cos(), c, s * p.sin()));
            }
        }
    }
    let us = [0.0, 0.5, 1.0 - gpu::sampling::INV_2_POW_24, 1.0];
    for rec in &records {
        for &n in &normals {
            for curve in Curve::ALL {
                let g = Guide::new(rec, n, curve);
                assert!(g.total.is_finite() && g.total >= 0.0);
                for &d in &dirs {
                    let p = g.pdf(d);
                    assert!(p.is_finite() && p >= 0.0, "pdf {p} at {d}");
                }
                for &x in &us {
                    for &y in &us {
                        for &z in &us {
                            match g.sample(Vec3::new(x, y, z)) {
                                Some(s) => {
                                    assert!(s.dir.is_finite() && s.pdf.is_finite() && s.pdf > 0.0);
                                    assert!((s.dir.length() - 1.0).abs() < 1e-5);
                                    assert_eq!(dir_to_bin(s.dir), s.bin);
                                    assert!(g.weights[s.bin as usize] > 0.0);
                                }
                                None => assert!(g.is_empty()),
                            }
                        }
                    }
                }
            }
        }
    }
    // u.x = 1 exactly (outside [0, 1)) still draws a drawable bin.
    let g = Guide::new(&IrradianceRecord::filled(3), Vec3::X, Curve::Log);
    let s = g.sample(Vec3::new(1.0, 0.5, 0.5)).unwrap();
    assert!(g.weights[s.bin as usize] > 0.0);
    let _ = sample_in_bin(0, Vec2::ZERO);
}

#[test]
fn bin_probabilities_follow_the_weights() {
    let mut rec = IrradianceRecord::EMPTY;
    rec.set(5, 15); // weight 1
    rec.set(6, 14); // weight 1/2
    rec.set(7, 13); // weight 1/4
    // Row 0 is the cap around the record pole, world +Z.
    let g = Guide::new(&rec, Vec3::Z, Curve::Log);
    assert_eq!(g.total, 1.75);
    assert!((g.bin_probability(5) - 4.0 / 7.0).abs() < 1e-7);
    assert!((g.bin_probability(7) - 1.0 / 7.0).abs() < 1e-7);
    let pdf = g.pdf(record::bin_center(6)) as f64;
    assert!((pdf - (2.0 / 7.0) * 32.0 / PI).abs() < 1e-5);
    // The bin is picked from the cumulative sums: u.x in [0, 4/7) -> bin 5.
    assert_eq!(g.sample(Vec3::new(0.0, 0.5, 0.5)).unwrap().bin, 5);
    assert_eq!(g.sample(Vec3::new(0.57, 0.5, 0.5)).unwrap().bin, 5);
    assert_eq!(g.sample(Vec3::new(0.58, 0.5, 0.5)).unwrap().bin, 6);
    assert_eq!(g.sample(Vec3::new(0.99, 0.5, 0.5)).unwrap().bin, 7);
    // Under the linear curve the weights are the levels.
    let g = Guide::new(&rec, Vec3::Z, Curve::Linear);
    assert!((g.bin_probability(6) - 14.0 / 42.0).abs() < 1e-6);
}

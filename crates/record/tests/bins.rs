//! CPU tests of the bin layout: inverses, partition of the sphere, edges,
//! and robustness of dir_to_bin. Directions here are in the record frame
//! (pole +y'); `bin_of`, `center` and `sample` wrap the world-frame API.

mod common;

use std::f64::consts::{PI, TAU};

use common::Rng;
use common::{edge_distance, uniform_dir};
use glam::{Vec2, Vec3};
use record::bins::{
    BIN_COUNT, BIN_SOLID_ANGLE, SAMPLE_MARGIN, azimuth_sector, bin_bounds, bin_solid_angle,
    from_record_frame, polar_row, to_record_frame,
};

fn bin_of(d: Vec3) -> u32 {
    record::bins::dir_to_bin(from_record_frame(d))
}

fn center(b: u32) -> Vec3 {
    to_record_frame(record::bins::bin_center(b))
}

fn sample(b: u32, u: Vec2) -> Vec3 {
    to_record_frame(record::bins::sample_in_bin(b, u))
}
use record::measure::SphereQuadrature;

/// Reference classification in f64 with acos / atan2.
fn reference_bin(d: Vec3) -> u32 {
    let d = d.as_dvec3();
    let c = d.y / d.length();
    let row = (((1.0 - c) * 4.0).floor() as i64).clamp(0, 7) as u32;
    let mut phi = d.z.atan2(d.x);
    if phi < 0.0 {
        phi += TAU;
    }
    let sector = ((phi / TAU * 16.0).floor() as i64).clamp(0, 15) as u32;
    row * 16 + sector
}

#[test]
fn bin_centers_map_back_to_their_bins() {
    for b in 0..BIN_COUNT {
        let c = center(b);
        assert_eq!(bin_of(c), b, "centre {c} of bin {b}");
        assert!((c.length() - 1.0).abs() < 1e-6, "{c}");
        let (cl, ch, pl, ph) = bin_bounds(b);
        assert!((c.y - 0.5 * (cl + ch)).abs() < 1e-7);
        let mut phi = (c.z as f64).atan2(c.x as f64);
        if phi < 0.0 {
            phi += TAU;
        }
        assert!((phi - 0.5 * (pl + ph) as f64).abs() < 1e-6, "bin {b}");
    }
}

#[test]
fn samples_in_a_bin_stay_in_it() {
    let edges = [0.0, 1e-7, SAMPLE_MARGIN, 0.25, 0.5, 0.75, 1.0 - 1e-7, 1.0 - common::INV_2_POW_24, 1.0];
    let mut rng = Rng::new(11);
    for b in 0..BIN_COUNT {
        let (cl, ch, pl, ph) = bin_bounds(b);
        let mut us: Vec<Vec2> = Vec::new();
        for &x in &edges {
            for &y in &edges {
                us.push(Vec2::new(x, y));
            }
        }
        for _ in 0..2000 {
            us.push(rng.next_2f());
        }
        for u in us {
            let d = sample(b, u);
            assert_eq!(bin_of(d), b, "sample_in_bin({b}, {u}) = {d}");
            assert!(d.is_finite() && (d.length() - 1.0).abs() < 1e-6, "{d}");
            assert!(d.y > cl && d.y <= ch, "cos {} outside ({cl}, {ch}]", d.y);
            let mut phi = (d.z as f64).atan2(d.x as f64);
            if phi < 0.0 {
                phi += TAU;
            }
            assert!(phi >= pl as f64 - 1e-6 && phi < ph as f64 + 1e-6, "phi {phi} outside [{pl}, {ph})");
        }
        // u maps monotonically: cos from u.x, phi from u.y.
        let lo = sample(b, Vec2::new(0.1, 0.5));
        let hi = sample(b, Vec2::new(0.9, 0.5));
        assert!(lo.y < hi.y);
    }
}

#[test]
fn solid_angles_sum_to_four_pi_and_bins_have_equal_area() {
    let sum: f64 = (0..BIN_COUNT).map(|b| bin_solid_angle(b) as f64).sum();
    assert!((sum - 4.0 * PI).abs() < 1e-5, "{sum}");
    for b in 0..BIN_COUNT {
        assert_eq!(bin_solid_angle(b), BIN_SOLID_ANGLE);
        let (cl, ch, pl, ph) = bin_bounds(b);
        let exact = (ch - cl) as f64 * (ph - pl) as f64;
        assert!((exact - PI / 32.0).abs() < 1e-6, "bin {b}: {exact}");
    }
    // Equal-weight quadrature points fall evenly into the bins (the
    // classifier's bins really have equal area).
    let q = SphereQuadrature::fibonacci(1 << 20);
    let mut counts = [0u64; 128];
    for &b in &q.bins {
        counts[b as usize] += 1;
    }
    let expect = (1 << 20) as f64 / 128.0;
    for (b, &c) in counts.iter().enumerate() {
        assert!((c as f64 - expect).abs() < 0.01 * expect, "bin {b}: {c} points, expected {expect}");
    }
}

#[test]
fn every_direction_maps_to_exactly_one_bin() {
    let mut rng = Rng::new(314);
    let mut near_edge = 0;
    for i in 0..200_000 {
        let d = uniform_dir(rng.next_2f());
        let b = bin_of(d);
        assert!(b < 128);
        let r = reference_bin(d);
        if b != r {
            near_edge += 1;
            assert!(
                edge_distance(from_record_frame(d)) < 1e-6,
                "direction {i} {d}: bin {b}, reference {r}, {} from an edge",
                edge_distance(from_record_frame(d))
            );
        }
        // Scale invariant, non-normalised input.
        for s in [0.5f32, 2.0, 1024.0, 1e-30, 1e30, f32::MAX / 2.0] {
            assert_eq!(bin_of(d * s), b, "{d} * {s}");
        }
        if edge_distance(from_record_frame(d)) > 1e-5 {
            assert_eq!(bin_of(d * 3.7), b);
            assert_eq!(bin_of(d * 0.013), b);
        }
    }
    assert!(near_edge < 5, "{near_edge} disagreements with the f64 reference");
}

#[test]
fn poles_seams_and_signed_zeros() {
    let z = -0.0f32;
    let cases = [
        (Vec3::Y, 0),
        (Vec3::new(z, 1.0, z), 0),
        (Vec3::new(1e-30, 1.0, -1e-32), 15),
        (-Vec3::Y, 112),
        (Vec3::new(z, -1.0, z), 112),
        (Vec3::new(1.0, 0.0, 0.0), 64),
        (Vec3::new(1.0, z, z), 64),
        (Vec3::new(1.0, 1e-9, z), 48),
        (Vec3::new(1.0, -1e-9, -1e-9), 79),
        (Vec3::new(z, 0.0, 1.0), 68),
        (Vec3::new(-1.0, 0.0, z), 72),
        (Vec3::new(-1.0, 0.0, 1e-9), 71),
        (Vec3::new(z, z, -1.0), 76),
        (Vec3::new(1e-9, 0.0, -1.0), 76),
        (Vec3::new(-1e-9, 0.0, -1.0), 75),
        // Row edges other than cos = 0 are irrational: no f32 direction lies
        // exactly on them.
        (Vec3::new(0.5, 0.0, 0.0) + Vec3::new(0.0, 0.5, 0.0), 16),
        (Vec3::new(1.0, 1.0, 0.0), 16),
        (Vec3::new(1.0, -1.0, 0.0), 96),
        (Vec3::new(1.0, 1.0, 1.0), 18),
    ];
    for (d, b) in cases {
        assert_eq!(bin_of(d), b, "{d}");
    }
    // The equator (cos = 0, the one exactly representable row edge besides
    // the poles) belongs to row 4, cos in (-1/4, 0].
    assert_eq!(polar_row(Vec3::new(0.3, 0.0, -0.2)), 4);
    assert_eq!(polar_row(Vec3::new(0.3, -0.0, -0.2)), 4);
    assert_eq!(polar_row(Vec3::new(0.0, 1.0, 0.0)), 0);
    assert_eq!(polar_row(Vec3::new(0.0, -1.0, 0.0)), 7);
    // Just either side of cos = 1/2 and cos = -3/4.
    assert_eq!(polar_row(Vec3::new(0.866, 0.5001, 0.0)), 1);
    assert_eq!(polar_row(Vec3::new(0.866, 0.4999, 0.0)), 2);
    assert_eq!(polar_row(Vec3::new(0.6614, -0.7501, 0.0)), 7);
    assert_eq!(polar_row(Vec3::new(0.6615, -0.7499, 0.0)), 6);
    assert_eq!(azimuth_sector(1.0, 1.0), 2); // 45 degrees: sector 2
    assert_eq!(azimuth_sector(-1.0, 1.0), 6); // 135
    assert_eq!(azimuth_sector(-1.0, -1.0), 10); // 225
    assert_eq!(azimuth_sector(1.0, -1.0), 14); // 315
}

#[test]
fn bad_input_gives_a_valid_bin_without_panicking() {
    let nan = f32::NAN;
    let inf = f32::INFINITY;
    for d in [
        Vec3::ZERO,
        Vec3::splat(-0.0),
        Vec3::NAN,
        Vec3::new(nan, 1.0, 0.0),
        Vec3::new(1.0, nan, 0.0),
        Vec3::new(inf, 0.0, 0.0),
        Vec3::new(-inf, inf, 0.0),
        Vec3::new(inf, inf, inf),
        Vec3::splat(f32::MIN_POSITIVE / 8.0),
        Vec3::splat(f32::MAX),
        Vec3::new(f32::MAX, -f32::MAX, 1.0),
    ] {
        let b = bin_of(d);
        assert!(b < 128, "{d}: {b}");
    }
    assert_eq!(bin_of(Vec3::new(inf, 0.0, 0.0)), 64);
    assert_eq!(bin_of(Vec3::new(0.0, -inf, 0.0)), 112);
    assert_eq!(bin_of(Vec3::splat(f32::MAX)), bin_of(Vec3::ONE));
    assert_eq!(bin_of(Vec3::splat(f32::MIN_POSITIVE / 8.0)), bin_of(Vec3::ONE));
}

//! The stratified pixel sampler (`gpu::sampling::pixel_jitter`, the twin of rng.wgsl's, bit for
//! bit: `gpu_matches_rust_twins`) measured for what the path tracer relies on:
//! - each frame's points are uniform over the pixel (chi-square over many pixels, since each
//!   pixel has its own shift), so each frame is unbiased;
//! - a stream's points are a (0, 2)-sequence: every 2^k consecutive points from a multiple of
//!   2^k put exactly one point in each elementary box of area 2^-k;
//! - so they cover the pixel evenly: the error of a pixel's mean over an edge falls far below
//!   that of independent points;
//! - the two streams of a pixel are independent: their errors are uncorrelated.

use glam::Vec2;
use gpu::sampling::{Rng, pixel_jitter};
use gpu::testing::{chi_square, sidak};

/// The pixel's corners, counter-clockwise.
const SQUARE: [Vec2; 4] = [Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y];

/// The area of the unit square where `dot(n, p) < c`: the square clipped by the half-plane
/// (Sutherland-Hodgman), then the shoelace formula.
fn half_plane_area(n: Vec2, c: f32) -> f64 {
    let mut poly = Vec::new();
    for (i, &a) in SQUARE.iter().enumerate() {
        let b = SQUARE[(i + 1) % 4];
        let (da, db) = (n.dot(a) - c, n.dot(b) - c);
        if da < 0.0 {
            poly.push(a);
        }
        if (da < 0.0) != (db < 0.0) {
            poly.push(a + (b - a) * (da / (da - db)));
        }
    }
    let twice: f64 = (0..poly.len())
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            a.x as f64 * b.y as f64 - b.x as f64 * a.y as f64
        })
        .sum();
    twice.abs() / 2.0
}

/// A random edge through the pixel: a direction and an offset that cuts the square.
fn random_edge(rng: &mut Rng) -> (Vec2, f32) {
    let phi = std::f32::consts::TAU * rng.next_f32();
    let n = Vec2::new(phi.cos(), phi.sin());
    let (lo, hi) =
        SQUARE.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| (lo.min(n.dot(*p)), hi.max(n.dot(*p))));
    (n, lo + (hi - lo) * rng.next_f32())
}

#[test]
fn each_stream_is_a_0_2_sequence() {
    for (pixel, stream) in [(0u32, 0u32), (1, 1), (123_456, 0), (u32::MAX, 1)] {
        for k in 0..=8u32 {
            for block in [0u32, 1, 5] {
                let points: Vec<Vec2> =
                    (0..1u32 << k).map(|i| pixel_jitter(pixel, 2 * ((block << k) + i) + stream, 9)).collect();
                for a in 0..=k {
                    // Boxes 2^-a wide and 2^-(k - a) high: one point each.
                    let mut hit = vec![0u32; 1 << k];
                    for p in &points {
                        let (x, y) =
                            ((p.x * (1u32 << a) as f32) as u32, (p.y * (1u32 << (k - a)) as f32) as u32);
                        hit[(y * (1 << a) + x) as usize] += 1;
                    }
                    assert!(
                        hit.iter().all(|&h| h == 1),
                        "pixel {pixel}, stream {stream}: points {} of 2^{k}, boxes 2^-{a} x 2^-{}: {hit:?}",
                        block << k,
                        k - a
                    );
                }
            }
        }
    }
}

#[test]
fn every_frame_is_uniform_over_the_pixel() {
    let frames = [0u32, 1, 2, 3, 30, 31, 100_001, u32::MAX];
    let pixels = 1u32 << 16;
    let cells = 16usize;
    let alpha = sidak(0.01, frames.len());
    for frame in frames {
        let mut counts = vec![0u64; cells * cells];
        for p in 0..pixels {
            let j = pixel_jitter(p, frame, 3);
            assert!(j.cmpge(Vec2::ZERO).all() && j.cmplt(Vec2::ONE).all(), "outside the pixel: {j}");
            counts[(j.y * cells as f32) as usize * cells + (j.x * cells as f32) as usize] += 1;
        }
        let expected = vec![pixels as f64 / counts.len() as f64; counts.len()];
        let chi = chi_square(&counts, &expected);
        assert!(chi.p_value >= alpha, "frame {frame}: {chi:?}, alpha {alpha:e}");
    }
}

/// Per pixel, a random edge; the squared error of the fraction of a stream's points (or of both
/// streams') below it, against the exact area, over many pixels, next to what independent
/// points give in expectation, `a (1 - a) / n`.
#[test]
fn a_stream_covers_the_pixel_evenly_and_the_streams_are_independent() {
    let pixels = 4096u32;
    let frames = 32u32;
    let mut rng = Rng::new(0, 0, 17);
    let (mut strat, mut indep, mut cross, mut even_sq, mut odd_sq) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for p in 0..pixels {
        let (n, c) = random_edge(&mut rng);
        let area = half_plane_area(n, c);
        let below = |f: u32| f64::from(u8::from(n.dot(pixel_jitter(p, f, 5)) < c));
        let even: f64 = (0..frames).step_by(2).map(below).sum::<f64>() / (frames / 2) as f64;
        let odd: f64 = (1..frames).step_by(2).map(below).sum::<f64>() / (frames / 2) as f64;
        let (de, d_o) = (even - area, odd - area);
        strat += ((de + d_o) / 2.0).powi(2);
        indep += area * (1.0 - area) / frames as f64;
        cross += de * d_o;
        even_sq += de * de;
        odd_sq += d_o * d_o;
    }
    let ratio = strat / indep;
    eprintln!("edge MSE over 32 frames: stratified / independent {ratio:.4}");
    // Measured 0.17 (the R2 sequence read 0.34); independent points read 1 within a few
    // percent at 4096 pixels.
    assert!(ratio < 0.25, "a stream's points do not cover the pixel evenly: {ratio}");
    // The streams' errors are uncorrelated: under independence the sample correlation over
    // 4096 pixels has a standard deviation of about 1 / 64.
    let corr = cross / (even_sq * odd_sq).sqrt();
    eprintln!("correlation of the two streams' errors: {corr:.4}");
    assert!(corr.abs() < 4.0 / (pixels as f64).sqrt(), "the streams are correlated: {corr}");
}

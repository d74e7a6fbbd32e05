//! The kernel's per-frame variance estimate (`FrameStats::variance`) against its twin: the same
//! sum computed on the CPU from the accumulation read back before and after each frame, over
//! several tiles (each writes its own slots), one path per lane and the default, both pixel
//! samplers (the stratified one compares a frame with the pixel's other stream), and a frame
//! that runs the unguided kernel under a bound guide.

use gpu::testing::{ctx, lock};
use tracer::{Accumulation, PixelSampler, RenderSettings, Renderer};

mod common;

/// `sum |x|^2 - x . m / (3 n)` over the pixels, `x` the frame's sample (the difference of the
/// accumulated sums) and `m` the mean of the earlier frames it is independent of, in f64: with
/// the stratified pixel sampler those of the other stream (the odd frames' sums for an even
/// frame, the rest for an odd one), with independent pixels all of them.
fn variance_twin(before: &Accumulation, after: &Accumulation, frame: u32, pixels: PixelSampler) -> f64 {
    region_twin(before, after, frame, pixels, |_| true)
}

/// [`variance_twin`] over the pixels (x, y) that `inside` keeps.
fn region_twin(
    before: &Accumulation,
    after: &Accumulation,
    frame: u32,
    pixels: PixelSampler,
    inside: impl Fn((u32, u32)) -> bool,
) -> f64 {
    let odd = frame % 2 == 1;
    let (mut sum, mut count) = (0.0, 0.0);
    for (i, (b, a)) in before.sum.iter().zip(&after.sum).enumerate() {
        if !inside((i as u32 % before.width, i as u32 / before.width)) {
            continue;
        }
        let o = before.odd_sum[i];
        let (m_sum, n): ([f64; 3], f64) = match (pixels, odd) {
            (PixelSampler::Independent, _) => (b.map(f64::from), before.frames as f64),
            (_, false) => (o.map(f64::from), before.odd_frames as f64),
            (_, true) => (
                // The even frames' sum as the kernel forms it: the f32 difference.
                std::array::from_fn(|c| f64::from(b[c] - o[c])),
                (before.frames - before.odd_frames) as f64,
            ),
        };
        let x: [f64; 3] = std::array::from_fn(|c| a[c] as f64 - b[c] as f64);
        let m: [f64; 3] = std::array::from_fn(|c| m_sum[c] / n);
        sum += (0..3).map(|c| x[c] * x[c] - x[c] * m[c]).sum::<f64>();
        count += 1.0;
    }
    sum / (3.0 * count)
}

fn assert_close(got: f64, twin: f64, what: &str) {
    let rel = (got - twin).abs() / twin.abs();
    assert!(rel < 1e-3, "{what}: kernel {got}, twin {twin} (relative {rel:.2e})");
}

/// A guide of 4 x 4 x 4 voxels whose records are all one level: something to sample.
fn flat_guide(scene: &scene::Scene) -> tracer::UploadedGuide {
    let grid = voxel::VoxelGrid::padded(scene.bounds, [4, 4, 4]).unwrap();
    let records = vec![record::IrradianceRecord::from_levels(&[8; record::BIN_COUNT as usize]); grid.count()];
    tracer::Guiding::upload(ctx(), &grid, &records, record::Curve::DEFAULT).expect("upload")
}

fn check(renderer: &mut Renderer, frames: u32, what: &str) {
    let first = renderer.render_frame().expect("frame");
    assert_eq!(first.variance, None, "{what}: the first frame has no earlier mean");
    for k in 1..frames {
        let before = renderer.accumulation().expect("readback");
        let frame = renderer.next_frame();
        let f = renderer.render_frame().expect("frame");
        let after = renderer.accumulation().expect("readback");
        let twin = variance_twin(&before, &after, frame, renderer.settings.pixels);
        let got = f.variance.expect("a frame after the first has an estimate");
        // Unbiased, not positive: one small frame against one earlier frame can sum below 0.
        assert!(twin != 0.0, "{what}, frame {frame}: a noisy image's estimate is not exactly 0");
        assert_close(got, twin, &format!("{what}, frame {k}"));
        let pixels: Vec<f64> = f.tiles.iter().map(|t| t.variance_pixels).collect();
        let expected: Vec<f64> = renderer.tile_pixels().iter().map(|&p| p as f64).collect();
        assert_eq!(pixels, expected, "{what}: each tile sums its own pixels");
    }
}

#[test]
fn frame_variance_matches_its_twin_over_tiles() {
    let scene = common::shipped("cornell-wall");
    let cases = [
        (1024, None, PixelSampler::Stratified),
        (16, Some(1), PixelSampler::Stratified),
        (24, None, PixelSampler::Stratified),
        (24, None, PixelSampler::Independent),
    ];
    for (tile, lane_paths, pixels) in cases {
        let _g = lock();
        let mut s = RenderSettings::new(40, 28, 16);
        s.tile = tile;
        s.paths_per_lane = lane_paths;
        s.pixels = pixels;
        let mut r = Renderer::new(ctx(), &scene, s).expect("renderer");
        check(&mut r, 4, &format!("tile {tile}, paths per lane {lane_paths:?}, {pixels:?} pixels"));
    }
}

/// A renderer with a guide that runs some frames unguided reports which kernel ran, and the
/// estimate holds for both kinds of frame.
#[test]
fn frames_without_the_guide_are_unguided_and_estimated() {
    let scene = common::shipped("cornell-wall");
    let _g = lock();
    let uploaded = flat_guide(&scene);
    let mut r = Renderer::guided(ctx(), &scene, RenderSettings::new(32, 24, 16), &uploaded.guiding(0.5))
        .expect("renderer");
    check(&mut r, 2, "guided");
    r.set_frame_guided(false);
    let before = r.accumulation().expect("readback");
    let frame = r.next_frame();
    let f = r.render_frame().expect("frame");
    assert!(!f.guided, "set_frame_guided(false) ran the guided kernel");
    let twin = variance_twin(&before, &r.accumulation().expect("readback"), frame, r.settings.pixels);
    assert_close(f.variance.unwrap(), twin, "unguided frame");
    r.set_frame_guided(true);
    assert!(r.render_frame().expect("frame").guided, "set_frame_guided(true) ran the unguided kernel");
}

/// Tiles that run different kernels in one frame: each runs its kernel (an unguided tile has
/// the unguided renderer's bits, since the random numbers are keyed by pixel and frame; a guided
/// one other bits), reports it, and reports its own variance, the twin's over its pixels.
#[test]
fn tiles_run_their_own_kernels() {
    let scene = common::shipped("cornell-wall");
    let _g = lock();
    let uploaded = flat_guide(&scene);
    let mut s = RenderSettings::new(32, 24, 16);
    s.tile = 16;
    // Tiles in row-major order of their corners, 16 pixels a side (the last row 8 high).
    let tile_of = |(x, y): (u32, u32)| (x / 16 + 2 * (y / 16)) as usize;
    let kernels = [true, false, false, true];
    let mut r = Renderer::guided(ctx(), &scene, s, &uploaded.guiding(0.5)).expect("renderer");
    r.set_tiles_guided(&kernels);
    let first = r.render_frame().expect("frame");
    assert_eq!(first.tiles.iter().map(|t| t.guided).collect::<Vec<_>>(), kernels);
    let mut u = Renderer::new(ctx(), &scene, s).expect("renderer");
    u.render_frame().expect("frame");
    let (a, b) = (r.accumulation().expect("readback"), u.accumulation().expect("readback"));
    for (t, &g) in kernels.iter().enumerate() {
        let same = (0..a.sum.len())
            .filter(|&p| tile_of((p as u32 % 32, p as u32 / 32)) == t)
            .all(|p| a.sum[p] == b.sum[p]);
        assert_eq!(same, !g, "tile {t} (guided {g}): the unguided kernel's bits: {same}");
    }
    let before = a;
    let frame = r.next_frame();
    let f = r.render_frame().expect("frame");
    let after = r.accumulation().expect("readback");
    for (t, stats) in f.tiles.iter().enumerate() {
        assert_eq!(stats.guided, kernels[t]);
        let twin = region_twin(&before, &after, frame, r.settings.pixels, |p| tile_of(p) == t);
        assert_close(stats.variance().unwrap(), twin, &format!("tile {t}"));
    }
}

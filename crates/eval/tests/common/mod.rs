//! Synthetic frame rows shaped like a real run: MSE falling as 1/frame with seed noise; vct a
//! little slower per frame (its build on frame 1) with a lower error, learn with a small update
//! every frame and a lower error still; FLIP only on `eval::flip_frame` frames.
#![allow(dead_code)]

use eval::{FrameRow, Mode, RunMeta};
use std::path::PathBuf;

/// Deterministic noise in [-1, 1].
pub fn noise(a: u64, b: u64, c: u64) -> f64 {
    let mut x = a.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ b.wrapping_mul(0xBF58_476D_1CE4_E5B9)
        ^ c.wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^= x >> 31;
    x = x.wrapping_mul(0xD6E8_FEB8_6659_FD93);
    x ^= x >> 29;
    (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

pub const SEEDS: [u64; 3] = [1, 2, 3];
pub const FRAMES: u32 = 30;

/// Per mode: (guide ms per frame, error scale).
fn mode_shape(mode: Mode) -> (f64, f64) {
    match mode {
        Mode::Unguided => (0.0, 1.0),
        Mode::Vct => (0.8, 0.8),
        Mode::Learn => (0.3, 0.6),
    }
}

/// Rows of every mode of `modes` for one scene.
pub fn rows_for(scene: &str, base_ms: f64, base_mse: f64, modes: &[Mode]) -> Vec<FrameRow> {
    let mut rows = Vec::new();
    for &mode in modes {
        let (guide_ms, scale) = mode_shape(mode);
        for &seed in &SEEDS {
            let (mut cg, mut cw) = (0.0, 0.0);
            for frame in 1..=FRAMES {
                let gpu_ms = base_ms * (1.0 + 0.03 * noise(seed, u64::from(frame), 1)) + guide_ms;
                let wall_ms = gpu_ms + 2.0 + 0.5 * noise(seed, u64::from(frame), 2);
                cg += gpu_ms;
                cw += wall_ms;
                let mse = base_mse * scale / f64::from(frame)
                    * (1.0 + 0.15 * noise(seed, u64::from(frame), mode as u64 + 3));
                rows.push(FrameRow {
                    scene: scene.to_string(),
                    mode,
                    seed,
                    frame,
                    spp: frame,
                    gpu_ms,
                    wall_ms,
                    cum_gpu_ms: cg,
                    cum_wall_ms: cw,
                    mse,
                    relmse: mse * 3.0,
                    mse_srgb: mse * 0.5,
                    guide_ms,
                    nonfinite: 0,
                    // FLIP on the frames reproduce computes it on, falling more slowly.
                    flip: eval::flip_frame(frame, FRAMES)
                        .then(|| scale.sqrt() * 0.3 / f64::from(frame).sqrt()),
                });
            }
        }
    }
    rows
}

/// Two scenes, all three modes.
pub fn synthetic_rows() -> Vec<FrameRow> {
    rows_of(&Mode::ALL)
}

/// Two scenes, unguided and vct only: a run from before the learning guide.
pub fn two_mode_rows() -> Vec<FrameRow> {
    rows_of(&[Mode::Unguided, Mode::Vct])
}

fn rows_of(modes: &[Mode]) -> Vec<FrameRow> {
    let mut rows = rows_for("cornell-wall", 38.0, 0.9, modes);
    rows.extend(rows_for("underwater", 65.0, 1.2, modes));
    rows
}

pub fn meta() -> RunMeta {
    RunMeta {
        adapter: "llvmpipe (Vulkan)".into(),
        date: "2025-01-02".into(),
        revision: "abc1234".into(),
        frames: FRAMES,
        width: 1024,
        height: 1024,
        seeds: SEEDS.to_vec(),
        spp_per_frame: 1,
        extra: Default::default(),
        reference_floor: Default::default(),
    }
}

/// A fresh, empty folder for one test, under cargo's per-target temporary folder.
pub fn test_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("eval-tests").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

//! References: stale ones are refused with the rebuild command; checkpoints round-trip
//! bit-exactly and survive interrupted writes.
mod common;

use common::*;
use eval::image::{ImageError, write_atomically};
use eval::reference::*;
use eval::{Mode, RgbImage};

fn meta(scene_bytes: &[u8], w: u32, h: u32, spp: u64) -> ReferenceMeta {
    ReferenceMeta {
        scene: "scenes/cornell-wall.glb".into(),
        scene_hash: scene_hash(scene_bytes),
        width: w,
        height: h,
        spp_done: spp,
        spp_target: 4096,
        seed: 7,
        renderer_revision: "abc1234".into(),
        revisions: vec!["abc1234".into()],
        adapter: "llvmpipe".into(),
        mode: Mode::Unguided,
        seconds: 12.5,
        guide: None,
        noise_floor: None,
    }
}

#[test]
fn scene_hash_is_sha256_hex() {
    assert_eq!(scene_hash(b"abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

#[test]
fn stale_hash_or_size_is_refused_with_the_rebuild_command() {
    let scene = b"glTF scene bytes v1";
    let m = meta(scene, 64, 32, 100);
    check(&m, scene, 64, 32).unwrap();
    let e = check(&m, b"glTF scene bytes v2", 64, 32).unwrap_err();
    assert_eq!(e.reasons.len(), 1);
    let msg = e.to_string();
    assert!(msg.contains("scene hash"), "{msg}");
    assert!(msg.contains("cargo xtask reference --scene scenes/cornell-wall.glb --size 64x32"), "{msg}");
    let e = check(&m, scene, 1024, 1024).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("64x32") && msg.contains("1024x1024"), "{msg}");
    assert!(msg.contains("cargo xtask reference --scene scenes/cornell-wall.glb --size 1024x1024"), "{msg}");
    assert_eq!(check(&m, b"other", 8, 8).unwrap_err().reasons.len(), 2);
}

#[test]
fn reference_files_load_and_stale_or_missing_ones_are_refused() {
    let dir = test_dir("reference");
    let scene_file = dir.join("cornell-wall.glb");
    std::fs::write(&scene_file, b"scene v1").unwrap();
    let exr = reference_path(&dir.join("reference"), &scene_file, 4, 2);
    assert!(exr.ends_with("reference/cornell-wall-4x2.exr"));
    let e = load_reference(&exr, &scene_file, 4, 2).unwrap_err();
    assert!(matches!(e, ReferenceError::Missing { .. }));
    assert!(e.to_string().contains("cargo xtask reference --scene"), "{e}");

    let img = RgbImage::new(4, 2, (0..8).map(|i| [i as f32, 0.5, 2.0]).collect());
    let mut m = meta(b"scene v1", 4, 2, 4096);
    m.scene = scene_file.display().to_string();
    write_reference(&exr, &img, &m).unwrap();
    assert!(meta_path(&exr).exists());
    let (back, bm) = load_reference(&exr, &scene_file, 4, 2).unwrap();
    assert_eq!((back, bm.clone()), (img.clone(), m.clone()));
    assert!(bm.is_complete());
    // The EXR carries the metadata too.
    let (_, attrs) = eval::read_exr(&exr).unwrap();
    assert_eq!(attrs["scene_hash"], m.scene_hash);
    assert_eq!(attrs["spp_done"], "4096");

    std::fs::write(&scene_file, b"scene v2 (edited)").unwrap();
    let e = load_reference(&exr, &scene_file, 4, 2).unwrap_err();
    assert!(matches!(e, ReferenceError::Stale(_)), "{e}");
    assert!(
        e.to_string().contains(&format!("cargo xtask reference --scene {} --size 4x2", scene_file.display())),
        "{e}"
    );
    std::fs::write(&scene_file, b"scene v1").unwrap();
    let e = load_reference(&exr, &scene_file, 8, 8).unwrap_err();
    assert!(e.to_string().contains("--size 8x8"), "{e}");
    // Metadata that disagrees with the image is never written.
    assert!(write_reference(&exr, &RgbImage::new(2, 2, vec![[0.0; 3]; 4]), &m).is_err());
}

fn accumulation(w: u32, h: u32, frames: u32) -> ReferenceSums {
    let mut acc = ReferenceSums::new(w, h);
    for f in 0..frames {
        let frame: Vec<[f32; 3]> = (0..w * h)
            .map(|p| {
                let n = |c| noise(u64::from(p), u64::from(f), c) as f32;
                [0.5 + 0.3 * n(0), 1e-7 * n(1), 1e4 * n(2).abs()]
            })
            .collect();
        acc.add_sample(&frame);
    }
    acc
}

#[test]
fn accumulation_mean_and_noise_floor() {
    let mut acc = ReferenceSums::new(2, 1);
    acc.add_sample(&[[1.0, 2.0, 3.0], [0.0; 3]]);
    acc.add_sample(&[[3.0, 2.0, 1.0], [0.0; 3]]);
    assert_eq!(acc.spp, 2);
    assert_eq!(acc.mean().data, vec![[2.0, 2.0, 2.0], [0.0; 3]]);
    // Per-channel sample variance of the mean: (2, 0, 2) / 2 -> 1, 0, 1, and 0 for pixel 2.
    assert!((acc.mean_variance_of_mean() - 2.0 / 6.0).abs() < 1e-12);
    acc.add_sums(&[[4.0; 3], [1.0; 3]], &[[8.0; 3], [1.0; 3]], 2);
    assert_eq!(acc.spp, 4);
    assert_eq!(acc.mean().data[0], [2.0; 3]);
}

/// SplitMix64 -> uniform in [0, 1).
fn uniform(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

/// A reference of `n` exponential samples per pixel (mean `mu`, variance `mu^2`), the way a
/// noisy reference is made: subtracting its noise floor from the MSE measured against it must
/// give the true MSE of an independent `m`-sample estimate, `mean(mu^2) / m`, within the
/// statistical error of the check itself.
#[test]
fn the_noise_floor_makes_the_mse_unbiased() {
    let (w, h, n, m) = (200u32, 100u32, 16u64, 4u64);
    let mu: Vec<f64> = (0..w * h).map(|i| 0.05 + 0.9 * f64::from(i % 97) / 96.0).collect();
    let mut rng = 1u64;
    let mut exp = |mu: f64| -mu * (1.0 - uniform(&mut rng)).ln();
    let mut reference = ReferenceSums::new(w, h);
    let mut estimate = vec![[0.0f64; 3]; mu.len()];
    for _ in 0..n {
        let frame: Vec<[f32; 3]> = mu.iter().map(|&u| [0, 1, 2].map(|_| exp(u) as f32)).collect();
        reference.add_sample(&frame);
    }
    for _ in 0..m {
        for (e, &u) in estimate.iter_mut().zip(&mu) {
            *e = [0, 1, 2].map(|c| e[c] + exp(u) / m as f64);
        }
    }
    let r = reference.mean();
    let (mut raw, mut raw_sq, mut srgb_raw, mut srgb_true) = (0.0, 0.0, 0.0, 0.0);
    for ((e, rp), &u) in estimate.iter().zip(&r.data).zip(&mu) {
        for c in 0..3 {
            let d = e[c] - f64::from(rp[c]);
            raw += d * d;
            raw_sq += d.powi(4);
            let g = |x: f64| f64::from(eval::image::srgb_encode(x as f32));
            srgb_raw += (g(e[c]) - g(f64::from(rp[c]))).powi(2);
            srgb_true += (g(e[c]) - g(u)).powi(2);
        }
    }
    let k = (3 * mu.len()) as f64;
    let (raw, se) = (raw / k, ((raw_sq / k - (raw / k).powi(2)) / k).sqrt());
    let floor = reference.noise_floor().expect("16 spp");
    let truth = mu.iter().map(|u| u * u).sum::<f64>() / mu.len() as f64 / m as f64;
    let expected_floor = truth * m as f64 / n as f64;
    assert!((floor.mse - expected_floor).abs() < 0.05 * expected_floor, "{floor:?} vs {expected_floor}");
    let corrected = raw - floor.mse;
    assert!((corrected - truth).abs() < 4.0 * se, "corrected {corrected} vs true {truth} (se {se})");
    assert!((raw - truth) > 4.0 * se, "the uncorrected MSE must be visibly biased here");
    // First order only: the sRGB floor is within a third of what the reference noise adds.
    let srgb_added = (srgb_raw - srgb_true) / k;
    assert!((floor.mse_srgb - srgb_added).abs() < srgb_added / 3.0, "{} vs {srgb_added}", floor.mse_srgb);
    assert!(floor.relmse > 0.0 && floor.relmse.is_finite());
    assert!(ReferenceSums::new(1, 1).noise_floor().is_none());
}

#[test]
fn checkpoint_round_trip_is_bit_exact() {
    let dir = test_dir("checkpoint");
    let path = checkpoint_path(&dir.join("cornell-wall-16x8.exr"));
    let acc = accumulation(16, 8, 5);
    let m = meta(b"scene", 16, 8, 5);
    write_checkpoint(&path, &m, &acc).unwrap();
    let (bm, back) = read_checkpoint(&path).unwrap();
    assert_eq!(bm, m);
    assert_eq!(back.spp, 5);
    let bits = |a: &ReferenceSums| {
        a.sum.iter().chain(&a.sum_sq).flat_map(|p| p.map(f64::to_bits)).collect::<Vec<_>>()
    };
    assert_eq!(bits(&back), bits(&acc));
    // Resume: same scene, size and seed -> the checkpoint; otherwise refused or nothing.
    let resume_here =
        |path: &std::path::Path, scene: &[u8], size, seed| resume(path, scene, size, seed, "abc1234", false);
    let (_, resumed) = resume_here(&path, b"scene", (16, 8), 7).unwrap().unwrap();
    assert_eq!(bits(&resumed), bits(&acc));
    assert!(
        resume_here(&path, b"edited scene", (16, 8), 7)
            .unwrap_err()
            .to_string()
            .contains("cargo xtask reference")
    );
    assert!(resume_here(&path, b"scene", (32, 8), 7).is_err());
    assert!(resume_here(&path, b"scene", (16, 8), 8).unwrap_err().to_string().contains("seed"));
    assert!(resume_here(&dir.join("none.ckpt"), b"scene", (16, 8), 7).unwrap().is_none());
    // Metadata that does not describe the data is refused.
    assert!(write_checkpoint(&path, &meta(b"scene", 16, 8, 6), &acc).is_err());
}

#[test]
fn interrupted_writes_never_corrupt_the_checkpoint() {
    let dir = test_dir("checkpoint-interrupted");
    let path = dir.join("ref.ckpt");
    let first = accumulation(8, 4, 3);
    write_checkpoint(&path, &meta(b"s", 8, 4, 3), &first).unwrap();
    let good = std::fs::read(&path).unwrap();

    // A stray temporary from a killed run (another pid) and one with this process's name.
    let stray_other = dir.join("ref.ckpt.99999999.tmp");
    std::fs::write(&stray_other, b"half a checkpoint").unwrap();
    let stray_ours = dir.join(format!("ref.ckpt.{}.tmp", std::process::id()));
    std::fs::write(&stray_ours, &good[..good.len() / 2]).unwrap();
    assert_eq!(read_checkpoint(&path).unwrap().1, first, "strays do not touch the checkpoint");

    // A write that dies half-way leaves the old checkpoint whole and removes its temporary.
    let r = write_atomically(&path, |tmp| {
        std::fs::write(tmp, &good[..100]).unwrap();
        Err(ImageError::Format { path: tmp.into(), message: "killed".into() })
    });
    assert!(r.is_err());
    assert_eq!(std::fs::read(&path).unwrap(), good);
    assert!(!stray_ours.exists());

    // The next checkpoint replaces it whole (over the stray with our name, too).
    std::fs::write(&stray_ours, b"junk").unwrap();
    let second = accumulation(8, 4, 4);
    write_checkpoint(&path, &meta(b"s", 8, 4, 4), &second).unwrap();
    assert_eq!(read_checkpoint(&path).unwrap().1, second);
    assert!(!stray_ours.exists());

    // A truncated or damaged file (copied half-way, disk error) is refused, never half-read.
    let bad = dir.join("bad.ckpt");
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&bad, &bytes[..bytes.len() - 1000]).unwrap();
    assert!(read_checkpoint(&bad).unwrap_err().to_string().contains("checksum"));
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 2] ^= 1;
    std::fs::write(&bad, &flipped).unwrap();
    assert!(read_checkpoint(&bad).unwrap_err().to_string().contains("checksum"));
    std::fs::write(&bad, b"PNG").unwrap();
    assert!(read_checkpoint(&bad).is_err());
}

/// A checkpoint holds one revision's samples; another revision's may come from a different
/// estimator, so resuming it is refused by name unless forced, and a forced resume is recorded.
#[test]
fn resume_refuses_another_revision_unless_forced() {
    let dir = test_dir("checkpoint-revision");
    let path = checkpoint_path(&dir.join("cornell-wall-8x4.exr"));
    write_checkpoint(&path, &meta(b"scene", 8, 4, 3), &accumulation(8, 4, 3)).unwrap();
    let e = resume(&path, b"scene", (8, 4), 7, "def5678-dirty-0123", false).unwrap_err();
    assert!(matches!(e, ReferenceError::OtherRevision { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("abc1234") && msg.contains("def5678-dirty-0123") && msg.contains("--force-resume"),
        "{msg}"
    );
    assert!(!msg.contains('\n'), "{msg}");

    let (mut m, _) = resume(&path, b"scene", (8, 4), 7, "def5678-dirty-0123", true).unwrap().unwrap();
    m.record_revision("def5678-dirty-0123");
    m.record_revision("abc1234");
    assert_eq!(m.revisions, ["abc1234", "def5678-dirty-0123"]);
    assert_eq!(m.renderer_revision, "abc1234", "the first revision stays the one that started it");
    // Once forced, either contributor may go on without forcing again.
    write_checkpoint(&path, &m, &accumulation(8, 4, 3)).unwrap();
    for rev in ["abc1234", "def5678-dirty-0123"] {
        assert!(resume(&path, b"scene", (8, 4), 7, rev, false).unwrap().is_some(), "{rev}");
    }
    assert!(resume(&path, b"scene", (8, 4), 7, "0000000", false).is_err());
}

/// References written before `revisions` existed still load; their one revision is the
/// starting one, and the first resume by another revision lists both.
#[test]
fn metadata_without_revisions_reads_as_its_starting_revision() {
    let mut m = meta(b"scene", 4, 2, 16);
    let mut json = serde_json::to_value(&m).unwrap();
    json.as_object_mut().unwrap().remove("revisions");
    let old: ReferenceMeta = serde_json::from_value(json).unwrap();
    assert!(old.revisions.is_empty());
    assert_eq!(old.contributing_revisions(), ["abc1234"]);
    m.revisions.clear();
    m.record_revision("b41d3e1");
    assert_eq!(m.revisions, ["abc1234", "b41d3e1"]);
    let back: ReferenceMeta = serde_json::from_str(&serde_json::to_string(&m).unwrap()).unwrap();
    assert_eq!(back.revisions, ["abc1234", "b41d3e1"], "written with the file");
}

//! The CI version of `cargo xtask validate`: guided == unguided on both shipped scenes with the
//! real pipeline (the VCT guide built by the GPU passes, alpha 0.5, `EmitterPolicy::Auto`, the
//! scenes' own max depth 66), at an equal path-tracing GPU time per estimator, on fixed regions
//! (the whole image and its quadrants) at family-wise level 0.01 (Šidák) per scene. The
//! protocol is in `xtask/src/validate.rs`; `cargo xtask validate` is the full-strength run.
use std::process::Command;

/// `xtask validate` at the CI budget with `extra` arguments; fails the test unless it passes.
/// Returns stdout and stderr.
fn validate(extra: &[&str]) -> (String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .arg("validate")
        .args(extra)
        .args(["--spp", "200", "--guided-spp", "180", "--size", "128"])
        .args(["--targets", "cornell-wall=0.01,underwater=0.06"])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .expect("run xtask validate");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    );
    println!("{stdout}");
    eprintln!("{stderr}");
    assert!(out.status.success(), "validate {extra:?} failed ({}):\n{stdout}", out.status);
    (stdout, stderr)
}

/// The light budget: 200 unguided and 180 guided spp at 128 x 128 (what equal GPU time gave on
/// lavapipe: about 175 on cornell-wall, 190 on underwater), about 1 min 45 s for both scenes
/// with 2 cores. The counts are fixed rather than timed so that the test gives the same bits
/// on every run: it cannot fail by the chance of the clock, only by a change of the code.
///
/// Its power, measured there: the smallest relative bias of the image mean (Rec. 709
/// luminance) it detects with 80 % probability is about 0.75 % on cornell-wall and about
/// 4.5 % on underwater (per-frame relative variance of the image mean 3.3e-4 unguided and
/// 3.2e-4 guided on cornell-wall at 160 and 183 ms a frame; 2.1e-2 and 5.3e-3 on underwater
/// at 90 and 95 ms). The test asserts those with margin for the noise of the variance
/// estimates (the underwater one rests on caustic fireflies): at most 1 % and at most 6 %,
/// so a run that lacks that power fails instead of passing vacuously. The full-strength
/// `cargo xtask validate` (800 spp) reaches about 0.4 % and 2.3 %.
#[test]
fn guided_equals_unguided_with_the_vct_guide_on_the_shipped_scenes() {
    let (stdout, _) = validate(&[]);
    for scene in ["cornell-wall", "underwater"] {
        assert!(stdout.contains(&format!("{scene}: 128x128, max depth 66;")), "{scene} missing:\n{stdout}");
    }
    assert!(stdout.contains("validate: pass"));
}

/// The same check with the learning guide (`--guide learn`): it learns for 8 frames first
/// (not measured), then keeps learning after every measured frame, so each guided frame is
/// sampled from records made from the frames before it. Same budget and regions as above
/// (about 1 min for both scenes). Its power, measured: it detects a 0.71 % bias of the image
/// mean on cornell-wall and 4.4 % on underwater with 80 % probability (per-frame relative
/// variance of the image mean 2.9e-4 guided against 3.3e-4 unguided on cornell-wall, and
/// 3.8e-3 against 2.1e-2 on underwater); asserted with the same margins, at most 1 % and 6 %.
#[test]
fn guided_equals_unguided_with_the_learning_guide_on_the_shipped_scenes() {
    let (stdout, stderr) = validate(&["--guide", "learn", "--learn-frames", "8"]);
    assert_eq!(stderr.matches("learner: ").count(), 2, "both scenes learned:\n{stderr}");
    assert!(stdout.contains("validate: pass"));
}

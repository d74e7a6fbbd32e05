//! A reference run killed midway resumes from its last checkpoint and ends with the same bits
//! as an uninterrupted run with the same seed.
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn reference(dir: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_xtask"));
    c.args([
        "reference",
        "--scene",
        "scenes/cornell-wall.glb",
        "--spp",
        "48",
        "--size",
        "96x96",
        "--chunk",
        "4",
    ])
    .arg("--dir")
    .arg(dir)
    .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
    .stdout(Stdio::null())
    .stderr(Stdio::null());
    c
}

#[test]
fn killed_reference_resumes_to_the_same_bits() {
    let base = std::env::temp_dir().join(format!("voxguide-ref-{}", std::process::id()));
    let (a, b) = (base.join("interrupted"), base.join("straight"));
    let exr = |d: &Path| d.join("cornell-wall-96x96.exr");
    let ckpt = exr(&a).with_extension("ckpt");

    let mut child = reference(&a).spawn().expect("spawn");
    let t0 = Instant::now();
    let killed_at = loop {
        if let Ok((meta, _)) = eval::reference::read_checkpoint(&ckpt) {
            if meta.spp_done >= 4 {
                child.kill().expect("kill");
                break meta.spp_done;
            }
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "no checkpoint appeared");
        std::thread::sleep(Duration::from_millis(5));
    };
    child.wait().unwrap();
    assert!(killed_at < 48 && !exr(&a).exists(), "the run finished before it could be killed");
    // The checkpoint survived the kill intact.
    let (meta, _) = eval::reference::read_checkpoint(&ckpt).expect("checkpoint readable after the kill");
    assert!(meta.spp_done >= killed_at);

    assert!(reference(&a).status().unwrap().success(), "resume failed");
    assert!(reference(&b).status().unwrap().success(), "straight run failed");
    let (ia, ma) = eval::read_exr(&exr(&a)).unwrap();
    let (ib, _) = eval::read_exr(&exr(&b)).unwrap();
    assert_eq!(ma.get("spp_done").map(String::as_str), Some("48"));
    let same = ia.data.iter().zip(&ib.data).all(|(x, y)| x.map(f32::to_bits) == y.map(f32::to_bits));
    assert!(same, "resumed reference differs from the uninterrupted one");
    assert!(!ckpt.exists(), "the checkpoint is removed once the reference is complete");
    let _ = std::fs::remove_dir_all(&base);
}

/// A guided reference says so in its metadata, carries its noise floor, and refuses to resume
/// a checkpoint that another estimator wrote (the bits would no longer be reproducible).
#[test]
fn guided_reference_records_its_estimator_and_refuses_a_foreign_checkpoint() {
    let dir = std::env::temp_dir().join(format!("voxguide-ref-guided-{}", std::process::id()));
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let run = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args(["reference", "--scene", "scenes/underwater.glb", "--size", "40x32", "--chunk", "4"])
            .args(extra)
            .arg("--dir")
            .arg(&dir)
            .current_dir(root)
            .output()
            .expect("spawn")
    };
    let out = run(&["--spp", "8", "--guide", "vct"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let exr = dir.join("underwater-40x32.exr");
    let meta = eval::reference::read_meta(&exr).unwrap();
    assert_eq!(meta.mode, eval::Mode::Vct);
    assert!(meta.guide.as_deref().is_some_and(|g| g.starts_with("vct alpha=0.5")), "{:?}", meta.guide);
    let floor = meta.noise_floor.expect("a finished reference has its noise floor");
    assert!(floor.mse > 0.0 && floor.mse.is_finite() && floor.relmse > 0.0, "{floor:?}");

    // An unguided checkpoint of the same scene, size and seed: resuming it guided is refused.
    let ckpt = dir.join("other").join("underwater-40x32.ckpt");
    std::fs::create_dir_all(ckpt.parent().unwrap()).unwrap();
    let mut acc = eval::ReferenceSums::new(40, 32);
    acc.add_sample(&vec![[0.5; 3]; 40 * 32]);
    let unguided = eval::ReferenceMeta { mode: eval::Mode::Unguided, guide: None, spp_done: 1, ..meta };
    eval::reference::write_checkpoint(&ckpt, &unguided, &acc).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args([
            "reference",
            "--scene",
            "scenes/underwater.glb",
            "--size",
            "40x32",
            "--spp",
            "4",
            "--guide",
            "vct",
        ])
        .arg("--dir")
        .arg(ckpt.parent().unwrap())
        .current_dir(root)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("unguided") && err.contains("delete"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A checkpoint started by another renderer revision is refused before any GPU work, naming
/// both revisions and the flag; with `--force-resume` it is finished, and the reference lists
/// both revisions as the makers of its samples.
#[test]
fn another_revisions_checkpoint_needs_force_resume_and_is_recorded() {
    let dir = std::env::temp_dir().join(format!("voxguide-ref-revision-{}", std::process::id()));
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let exr = dir.join("cornell-wall-16x16.exr");
    let ckpt = eval::reference::checkpoint_path(&exr);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = std::fs::read(root.join("scenes/cornell-wall.glb")).unwrap();
    let old = "0123456789ab";
    let meta = eval::ReferenceMeta {
        scene: "scenes/cornell-wall.glb".into(),
        scene_hash: eval::reference::scene_hash(&scene),
        width: 16,
        height: 16,
        spp_done: 2,
        spp_target: 8,
        seed: 1_000_000,
        renderer_revision: old.into(),
        revisions: vec![old.into()],
        adapter: "test".into(),
        mode: eval::Mode::Unguided,
        seconds: 0.0,
        guide: None,
        noise_floor: None,
    };
    let mut acc = eval::ReferenceSums::new(16, 16);
    for _ in 0..2 {
        acc.add_sample(&vec![[0.5; 3]; 16 * 16]);
    }
    eval::reference::write_checkpoint(&ckpt, &meta, &acc).unwrap();
    let run = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args(["reference", "--scene", "scenes/cornell-wall.glb", "--size", "16x16", "--spp", "8"])
            .args(["--chunk", "2"])
            .args(extra)
            .arg("--dir")
            .arg(&dir)
            .current_dir(root)
            .output()
            .expect("spawn")
    };
    let current = env!("VOXGUIDE_REVISION");
    assert_ne!(current, old);

    let out = run(&[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains(old) && err.contains(current) && err.contains("--force-resume"), "{err}");
    assert!(!err.contains("adapter:"), "refused before any GPU work: {err}");
    assert_eq!(eval::reference::read_checkpoint(&ckpt).unwrap().0, meta, "the checkpoint is untouched");

    let out = run(&["--force-resume"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let done = eval::reference::read_meta(&exr).unwrap();
    assert_eq!(done.spp_done, 8);
    assert_eq!(done.renderer_revision, old, "the revision that started it");
    assert_eq!(done.revisions, [old, current], "every revision whose samples it holds");
    let json = std::fs::read_to_string(eval::reference::meta_path(&exr)).unwrap();
    assert!(json.contains(current) && json.contains("\"revisions\""), "{json}");
    let _ = std::fs::remove_dir_all(&dir);
}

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
    assert_eq!(meta.mode, eval::Mode::Guided);
    assert!(meta.guide.as_deref().is_some_and(|g| g.starts_with("vct alpha=0.5")), "{:?}", meta.guide);
    let floor = meta.noise_floor.expect("a finished reference has its noise floor");
    assert!(floor.mse > 0.0 && floor.mse.is_finite() && floor.relmse > 0.0, "{floor:?}");

    // An unguided checkpoint of the same scene, size and seed: resuming it guided is refused.
    let ckpt = dir.join("other").join("underwater-40x32.ckpt");
    std::fs::create_dir_all(ckpt.parent().unwrap()).unwrap();
    let mut acc = eval::Accumulation::new(40, 32);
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

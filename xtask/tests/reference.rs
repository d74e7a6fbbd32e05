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

//! The command line's contract: bad input is one line on stderr and exit code 2, never a panic.
use std::process::Command;

fn xtask(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .expect("run xtask");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn info_on_the_shipped_scenes() {
    let (code, out, err) = xtask(&["info", "--scene", "scenes/cornell-wall.glb"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("voxel dims  13 x 18 x 13"), "{out}");
    assert!(out.contains("tags (CPU)  O "), "{out}");
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let dir = std::env::temp_dir().join(format!("voxguide-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let junk = dir.join("junk.glb");
    std::fs::write(&junk, b"definitely not a glTF file").unwrap();
    let truncated = dir.join("cut.glb");
    let full = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/cornell-wall.glb")).unwrap();
    std::fs::write(&truncated, &full[..full.len() / 3]).unwrap();
    for (file, needle) in
        [(dir.join("missing.glb"), "cannot read"), (junk, "not a glTF"), (truncated, "truncated")]
    {
        let (code, _, err) = xtask(&["info", "--scene", file.to_str().unwrap()]);
        assert_eq!(code, 2, "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(file.file_name().unwrap().to_str().unwrap()) && err.contains(needle), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let (code, _, err) = xtask(&["info", "--scene", "scenes/cornell-wall.glb", "--dims", "0,1,1"]);
    assert_eq!(code, 2, "{err}");
}

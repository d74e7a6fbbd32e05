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

/// glTF 1.0 has another schema; a file that declares it is bad input, not a scene.
#[test]
fn gltf_1_0_exits_2() {
    let dir = scratch("gltf1");
    let glb = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/cornell-wall.glb")).unwrap();
    let at = glb.windows(15).position(|w| w == br#""version":"2.0""#).expect("the shipped scene says 2.0");
    let mut old = glb.clone();
    old[at..at + 15].copy_from_slice(br#""version":"1.0""#);
    let file = dir.join("old.glb");
    std::fs::write(&file, old).unwrap();
    let (code, _, err) = xtask(&["info", "--scene", file.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("old.glb") && err.contains("\"1.0\""), "{err}");
}

/// `render --guide learn --alpha-map`: the map has the image's size, and the shares it prints
/// cover every in-grid first hit once.
#[test]
fn render_writes_the_learned_alpha_map() {
    let dir = scratch("alpha-map");
    let (exr, map) = (dir.join("x.exr"), dir.join("alpha.png"));
    let args =
        ["render", "--scene", "scenes/cornell-wall.glb", "--size", "24x16", "--spp", "2", "--guide", "learn"];
    let mut args: Vec<&str> = args.to_vec();
    args.extend(["--out", exr.to_str().unwrap(), "--alpha-map", map.to_str().unwrap()]);
    let (code, out, err) = xtask(&args);
    assert_eq!(code, 0, "{err}");
    let d = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&map).unwrap()));
    let info = d.read_info().unwrap().info().clone();
    assert_eq!((info.width, info.height), (24, 16));
    let line = out.lines().find(|l| l.starts_with("learned alphas of the first hits: ")).expect(&out);
    let total: f64 = line
        .split(", ")
        .map(|part| part.rsplit(": ").next().unwrap().trim_end_matches(" %").parse::<f64>().unwrap())
        .sum();
    assert!((total - 100.0).abs() < 0.5, "{line}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A fresh folder under the temporary directory.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("voxguide-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Every argument the program cannot use is refused at once, by name, with exit code 2: before
/// the GPU is set up (no `adapter:` line), so never after a render or a guide build.
#[test]
fn bad_arguments_exit_2_before_any_gpu_work() {
    let dir = scratch("args");
    let file = dir.join("a-file");
    std::fs::write(&file, b"not a folder").unwrap();
    let p = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let (under_file, exr) = (p(&file.join("x.exr")), p(&dir.join("x.exr")));
    let render = |extra: &[&str]| {
        let mut a = vec!["render", "--scene", "scenes/cornell-wall.glb", "--size", "8x8"];
        a.extend(extra);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let with =
        |base: &[&str], extra: &[&str]| base.iter().chain(extra).map(|s| s.to_string()).collect::<Vec<_>>();
    let reference = ["reference", "--scene", "scenes/cornell-wall.glb", "--size", "8x8"];
    let ref_dir = p(&dir.join("ref"));
    let repro_out = p(&dir.join("repro"));
    let reproduce = ["reproduce", "--out", &repro_out];
    let guide = ["guide", "--scene", "scenes/cornell-wall.glb"];
    let guide_out = p(&dir.join("guide"));
    let cases: Vec<(Vec<String>, &str)> = vec![
        (render(&["--out", &exr, "--spp", "0"]), "--spp"),
        (render(&["--out", &exr, "--max-depth", "0"]), "--max-depth"),
        (render(&["--out", &exr, "--alpha", "1.5"]), "--alpha"),
        (render(&["--out", &exr, "--alpha", "NaN"]), "--alpha"),
        (render(&["--out", &exr, "--exposure", "inf"]), "--exposure"),
        (render(&["--out", &under_file]), "--out"),
        (render(&["--out", &p(&dir)]), "--out"),
        (render(&["--out", &p(&dir.join("x.png"))]), "--out"),
        (render(&["--out", &exr, "--alpha-map", &p(&dir.join("a.png"))]), "--alpha-map"),
        (render(&["--out", &exr, "--guide", "learn", "--alpha-map", &under_file]), "--alpha-map"),
        (with(&reference, &["--dir", &ref_dir, "--spp", "0"]), "--spp"),
        (with(&reference, &["--dir", &ref_dir, "--chunk", "0"]), "--chunk"),
        (with(&reference, &["--dir", &ref_dir, "--alpha=-0.1"]), "--alpha"),
        (with(&reference, &["--dir", &p(&file.join("ref"))]), "--dir"),
        (with(&reproduce, &["--size", "0"]), "--size"),
        (with(&reproduce, &["--frames", "0"]), "--frames"),
        (with(&reproduce, &["--seeds", "0"]), "--seeds"),
        (with(&reproduce, &["--reference-spp", "0"]), "--reference-spp"),
        (with(&reproduce, &["--alpha", "2"]), "--alpha"),
        (with(&reproduce, &["--scenes", "cornell-wall,no-such-scene"]), "no-such-scene"),
        (with(&["reproduce"], &["--out", &p(&file.join("out"))]), "--out"),
        (with(&guide, &["--out", &p(&file.join("g"))]), "--out"),
        (with(&guide, &["--out", &guide_out, "--dims", "4,4,4", "--voxel", "4,0,0"]), "--voxel"),
        // Outside the scene's own 13 x 18 x 13 grid: known only once the scene is read.
        (with(&guide, &["--out", &guide_out, "--voxel", "0,18,0"]), "--voxel"),
    ];
    for (args, needle) in &cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, _, err) = xtask(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?} should name {needle}: {err}");
        assert!(!err.contains("adapter:") && !err.contains("panicked"), "{args:?}: {err}");
    }
    // A refused run leaves no output behind, not even the folders it would have made.
    for out in [dir.join("x.exr"), dir.join("ref"), dir.join("repro"), dir.join("guide")] {
        assert!(!out.exists(), "{} was created", out.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

//! `cargo xtask view` in a real X server (Xvfb): after N frames the window's own pixels (read
//! back from the presented surface texture) are `render`'s PNG preview for the same scene,
//! seed and spp; the overlays draw; and without a display it is one line and exit code 2.
//!
//! Without Xvfb the window tests print why and pass, except in CI (`CI` set), where the
//! missing package is a failure (`.ci/run` installs it).
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

const SCENE: &str = "scenes/cornell-wall.glb";

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("voxguide-view-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// xtask with `args` and `display` (None: no display variables at all); (code, stdout, stderr).
fn xtask(args: &[&str], display: Option<&str>) -> (i32, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_xtask"));
    cmd.args(args).current_dir(root()).env_remove("WAYLAND_DISPLAY").env_remove("WAYLAND_SOCKET");
    match display {
        Some(d) => cmd.env("DISPLAY", d),
        None => cmd.env_remove("DISPLAY"),
    };
    let child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().expect("run xtask");
    let out = wait_with_deadline(child, Duration::from_secs(900));
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// A hung window must fail the test, not the CI run's clock.
fn wait_with_deadline(child: Child, limit: Duration) -> std::process::Output {
    let id = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || tx.send(child.wait_with_output()));
    match rx.recv_timeout(limit) {
        Ok(out) => out.expect("xtask output"),
        Err(_) => {
            let _ = Command::new("kill").arg(id.to_string()).status();
            panic!("xtask did not finish within {limit:?}");
        }
    }
}

/// An Xvfb server, stopped on drop (with SIGTERM, so that it removes its lock file).
struct Xvfb {
    child: Child,
    display: String,
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = Command::new("kill").arg(self.child.id().to_string()).status();
        let _ = self.child.wait();
    }
}

fn on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).map(|d| d.join(name)).find(|p| p.is_file())
}

/// Starts Xvfb on a display it picks itself (`-displayfd`: it writes the number once it
/// accepts clients), or says why not: `None` outside CI, a panic in CI.
fn xvfb() -> Option<Xvfb> {
    let Some(bin) = on_path("Xvfb") else {
        if std::env::var_os("CI").is_some_and(|v| !v.is_empty()) {
            panic!("CI: Xvfb is not installed (.ci/run installs Debian's xvfb)");
        }
        eprintln!("skipped: Xvfb is not installed (apt-get install xvfb); the window test needs it");
        return None;
    };
    let mut child = Command::new(bin)
        .args(["-displayfd", "1", "-screen", "0", "320x240x24", "-nolisten", "tcp"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start Xvfb");
    let mut line = String::new();
    let stdout = child.stdout.take().expect("piped");
    std::io::BufRead::read_line(&mut std::io::BufReader::new(stdout), &mut line).expect("Xvfb's display");
    let n: u32 = line.trim().parse().unwrap_or_else(|_| panic!("Xvfb gave no display number: {line:?}"));
    Some(Xvfb { child, display: format!(":{n}") })
}

fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

#[test]
fn window_pixels_are_the_render_png() {
    let Some(x) = xvfb() else { return };
    let dir = scratch("pixels");
    let exr = dir.join("render.exr");
    let common = ["--scene", SCENE, "--size", "64x64", "--seed", "3"];
    let render = [&["render"], &common[..], &["--spp", "4", "--out", exr.to_str().unwrap()]].concat();
    let (code, _, err) = xtask(&render[..], None);
    assert_eq!(code, 0, "{err}");
    let shot = dir.join("window.png");
    let view =
        [&["view"], &common[..], &["--frames", "4", "--no-text", "--screenshot", shot.to_str().unwrap()]];
    let (code, out, err) = xtask(&view.concat(), Some(&x.display));
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("4 spp at 64x64 on screen; 4 frames traced"), "{out}");

    let (w, h, window) = read_png(&shot);
    let (rw, rh, reference) = read_png(&exr.with_extension("png"));
    assert_eq!((w, h), (rw, rh), "the window's size is the image's");
    let worst = window.iter().zip(&reference).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
    assert!(worst <= 1, "window differs from render's PNG by up to {worst}/255");
    assert!(reference.iter().any(|&v| v > 20), "the image is not black");
}

#[test]
fn overlays_and_text_draw_over_the_guided_image() {
    let Some(x) = xvfb() else { return };
    let dir = scratch("overlays");
    let (plain, decorated) = (dir.join("plain.png"), dir.join("overlays.png"));
    let base = ["view", "--scene", SCENE, "--size", "64x64", "--guide", "vct", "--frames", "1"];
    let (code, _, err) = xtask(
        &[&base[..], &["--no-text", "--screenshot", plain.to_str().unwrap()]].concat(),
        Some(&x.display),
    );
    assert_eq!(code, 0, "{err}");
    let extra = ["--overlay", "tags,alpha,record", "--screenshot", decorated.to_str().unwrap()];
    let (code, _, err) = xtask(&[&base[..], &extra[..]].concat(), Some(&x.display));
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("guide:"), "the guide was built: {err}");
    let (a, b) = (read_png(&plain).2, read_png(&decorated).2);
    let changed = a.chunks(3).zip(b.chunks(3)).filter(|(p, q)| p != q).count();
    assert!(changed > 64 * 64 / 2, "overlays changed only {changed} pixels");
}

#[test]
fn no_display_is_one_line_and_exit_2() {
    let (code, _, err) = xtask(&["view", "--scene", SCENE], None);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.starts_with("error: ") && err.contains("DISPLAY"), "{err}");
    // A display that names no server: the event loop fails to open.
    let (code, _, err) = xtask(&["view", "--scene", SCENE], Some(":4999"));
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

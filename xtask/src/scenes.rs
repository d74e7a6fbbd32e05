//! `cargo xtask scenes`: writes (or checks) the generated scenes.

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// A scene named on the command line: a file as given, else a shipped one (`cornell-wall` ->
/// `scenes/cornell-wall.glb`).
pub fn scene_path(name: &str) -> PathBuf {
    let p = PathBuf::from(name);
    if p.extension().is_some() || p.exists() {
        p
    } else {
        PathBuf::from("scenes").join(format!("{name}.glb"))
    }
}

/// The name a scene's results go under: its file stem.
pub fn scene_name(path: &Path) -> String {
    path.file_stem().map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned())
}

pub fn run(dir: &Path, check: bool) -> Result<ExitCode> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut stale = 0;
    for (name, make) in scene::builtin::SCENES {
        let bytes = make().to_glb();
        let path = dir.join(format!("{name}.glb"));
        if check {
            let same = std::fs::read(&path).map(|old| old == bytes).unwrap_or(false);
            println!(
                "{}: {}",
                path.display(),
                if same { "up to date" } else { "STALE (run `cargo xtask scenes`)" }
            );
            stale += usize::from(!same);
        } else {
            std::fs::write(&path, &bytes).with_context(|| format!("writing {}", path.display()))?;
            let s = scene::load_bytes(&bytes, &path, &Default::default())?;
            println!("{}: {} triangles, {} bytes", path.display(), s.triangles.len(), bytes.len());
        }
    }
    Ok(if stale > 0 { ExitCode::FAILURE } else { ExitCode::SUCCESS })
}

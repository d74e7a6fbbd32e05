//! Embeds every `shaders/*.wgsl` file of the workspace into the crate, and with the `testing`
//! feature also the test kernels `shaders/tests/*.wgsl` (a shipped binary has none of them).
//!
//! Writes `$OUT_DIR/shaders.rs`, a plain `&[(&str, &str)]` table of
//! `(file stem, include_str!(absolute path))`, sorted by name, so the shader
//! preprocessor can resolve `#import name` without touching the file system at
//! run time and a binary runs from any working directory.

use std::{env, fs, path::PathBuf};

fn main() {
    let manifest = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let mut dirs = vec![manifest.join("../../shaders")];
    // Cargo sets CARGO_FEATURE_<NAME> for the enabled features of this package.
    if env::var_os("CARGO_FEATURE_TESTING").is_some() {
        dirs.push(manifest.join("../../shaders/tests"));
    }

    let mut entries: Vec<(String, PathBuf)> = Vec::new();
    for dir in &dirs {
        // A directory path makes cargo rerun this script when a file is added,
        // removed or edited there; include_str! tracks the contents as well.
        println!("cargo:rerun-if-changed={}", dir.display());
        let Ok(read) = fs::read_dir(dir) else { continue };
        for entry in read.flatten() {
            let path = entry.path();
            if path.extension().is_some_and(|e| e == "wgsl") && path.is_file() {
                let stem = path
                    .file_stem()
                    .and_then(|s| s.to_str())
                    .unwrap_or_else(|| panic!("shader file name is not UTF-8: {}", path.display()))
                    .to_owned();
                assert!(
                    entries.iter().all(|(s, _)| *s != stem),
                    "two shaders named {stem}: {}",
                    path.display()
                );
                let abs = fs::canonicalize(&path).expect("canonicalize shader path");
                println!("cargo:rerun-if-changed={}", abs.display());
                entries.push((stem, abs));
            }
        }
    }
    entries.sort();

    let mut out = String::from(
        "/// Every `shaders/*.wgsl` file (and `shaders/tests/*.wgsl` with the `testing` feature):\n\
         /// (file stem, source), sorted by stem.\n\
         pub static SHADERS: &[(&str, &str)] = &[\n",
    );
    for (stem, path) in &entries {
        out.push_str(&format!("    ({stem:?}, include_str!({:?})),\n", path.display().to_string()));
    }
    out.push_str("];\n");

    let out_path = PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR")).join("shaders.rs");
    fs::write(&out_path, out).expect("write shaders.rs");
}

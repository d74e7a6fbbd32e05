//! Bench inputs: the project's two shipped scenes.

use std::path::PathBuf;

/// The two scenes the project renders.
pub const SCENES: [&str; 2] = ["cornell-wall", "underwater"];

/// `scenes/<name>.glb`, loaded.
pub fn load(name: &str) -> scene::Scene {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes").join(format!("{name}.glb"));
    scene::load(&path, &scene::LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

//! Bench inputs: the shipped scenes.

use std::path::PathBuf;

/// The scenes the benches render: the experiment's three and the 24-triangle box of
/// `cargo xtask speed` (the Mitsuba comparison's scene).
pub const SCENES: [&str; 4] = ["cornell-wall", "underwater", "door-ajar", "cornell-box"];

/// `scenes/<name>.glb`, loaded.
pub fn load(name: &str) -> scene::Scene {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes").join(format!("{name}.glb"));
    scene::load(&path, &scene::LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

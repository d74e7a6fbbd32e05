//! The committed scenes are what the generator makes, and what the poster describes.
use scene::{LoadOptions, MaterialKind};
use std::path::PathBuf;

fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

#[test]
fn committed_scenes_match_a_fresh_generation() {
    for (name, make) in scene::builtin::SCENES {
        let path = scenes_dir().join(format!("{name}.glb"));
        let committed = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let fresh = make().to_glb();
        assert!(
            committed == fresh,
            "{} differs from a fresh generation: run `cargo xtask scenes`",
            path.display()
        );
        assert_eq!(fresh, make().to_glb(), "generation is not deterministic");
    }
}

fn load(name: &str) -> scene::Scene {
    scene::load(&scenes_dir().join(format!("{name}.glb")), &LoadOptions::default()).unwrap()
}

fn within_10_percent(n: usize, target: usize) -> bool {
    (n as f64 - target as f64).abs() <= 0.1 * target as f64
}

#[test]
fn cornell_wall_as_in_the_poster() {
    let s = load("cornell-wall");
    assert!(within_10_percent(s.triangles.len(), 5306), "{} triangles", s.triangles.len());
    assert_eq!(s.settings.voxel_dims, [13, 18, 13]);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let albedo = |n: &str| s.materials.iter().find(|m| m.name == n).unwrap().albedo.to_array();
    assert_eq!(albedo("white"), [0.75; 3]);
    assert_eq!(albedo("red"), [0.63, 0.065, 0.05]);
    assert_eq!(albedo("green"), [0.14, 0.45, 0.09]);
    // The emitter is over the right half (x > 0), facing down.
    for e in &s.emitters {
        let t = &s.triangles[e.triangle as usize];
        assert!(t.p.iter().all(|p| p.x > 0.05), "emitter not over the right half");
        assert!(t.geometric_normal().y < -0.99);
    }
    // A centre wall at x = 0 reaching floor to ceiling.
    let wall: Vec<_> = s.triangles.iter().filter(|t| t.p.iter().all(|p| p.x.abs() < 0.02)).collect();
    assert!(
        wall.iter().any(|t| t.p.iter().any(|p| p.y == 0.0))
            && wall.iter().any(|t| t.p.iter().any(|p| p.y == 2.0))
    );
}

#[test]
fn underwater_as_in_the_poster() {
    let s = load("underwater");
    assert!(within_10_percent(s.triangles.len(), 102_974), "{} triangles", s.triangles.len());
    assert_eq!(s.settings.voxel_dims, [11, 11, 11]);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let water = s.materials.iter().position(|m| m.kind == MaterialKind::Dielectric).expect("water");
    assert!((s.materials[water].ior - 1.33).abs() < 1e-6);
    let water_y: Vec<f32> =
        s.triangles.iter().filter(|t| t.material as usize == water).flat_map(|t| t.p.map(|p| p.y)).collect();
    let (lo, hi) = water_y.iter().fold((f32::MAX, f32::MIN), |(a, b), &y| (a.min(y), b.max(y)));
    assert!(hi - lo > 0.1 && hi - lo < 1.0, "the surface is wavy: {lo}..{hi}");
    // The emitter is above the water, the camera below it.
    let ey = s.triangles[s.emitters[0].triangle as usize].p[0].y;
    assert!(ey > hi && s.camera.position.y < lo);
}

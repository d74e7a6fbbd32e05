//! Small hand-made scenes for the loader tests, written with the crate's own glTF writer.
#![allow(dead_code)]

use glam::Vec3;
use scene::write::{GltfBuilder, MaterialDesc};
use scene::{Camera, LoadOptions, Problem, Scene};
use std::path::PathBuf;

pub fn floor_quad() -> (Vec<Vec3>, Vec<u32>) {
    let p = vec![
        Vec3::new(-1.0, 0.0, 1.0),
        Vec3::new(1.0, 0.0, 1.0),
        Vec3::new(1.0, 0.0, -1.0),
        Vec3::new(-1.0, 0.0, -1.0),
    ];
    (p, vec![0, 1, 2, 0, 2, 3])
}

/// A floor, a light above it facing down, a camera: the smallest valid scene.
pub fn minimal(with_light: bool, with_camera: bool) -> GltfBuilder {
    let mut b = GltfBuilder::new();
    let white = b.material(&MaterialDesc::Diffuse { name: "white".into(), albedo: Vec3::splat(0.5) });
    let (p, i) = floor_quad();
    b.mesh("floor", &p, None, &i, white);
    if with_light {
        let light = b.material(&MaterialDesc::Emitter {
            name: "lamp".into(),
            color: Vec3::ONE,
            strength: 2.0,
            double_sided: false,
        });
        let lp: Vec<Vec3> = p.iter().map(|v| *v * 0.25 + Vec3::Y).collect();
        // Reversed winding: faces down, towards the floor.
        b.mesh("lamp", &lp, None, &[0, 2, 1, 0, 3, 2], light);
    }
    if with_camera {
        b.camera("cam", &Camera::look_at(Vec3::new(0.0, 1.0, 3.0), Vec3::ZERO, Vec3::Y, 0.8), 1.0);
    }
    b
}

pub fn load_glb(b: &GltfBuilder) -> Result<Scene, scene::LoadError> {
    scene::load_bytes(&b.to_glb(), &PathBuf::from("test.glb"), &LoadOptions::default())
}

pub fn problem(r: Result<Scene, scene::LoadError>) -> (Problem, String) {
    match r {
        Ok(_) => panic!("expected a load error"),
        Err(e) => {
            let line = e.to_string();
            assert!(!line.contains('\n'), "error is not one line: {line}");
            assert!(
                line.starts_with("test.glb: ") || line.contains(".gl"),
                "error does not name the file: {line}"
            );
            (e.problem, line)
        }
    }
}

pub fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("voxguide-scene-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

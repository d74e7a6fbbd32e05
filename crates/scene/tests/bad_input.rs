//! Every kind of bad input ends in a one-line error naming the file and the problem.
mod common;

use common::*;
use glam::Vec3;
use scene::write::{GltfBuilder, MaterialDesc};
use scene::{LoadOptions, Problem};
use serde_json::json;

#[test]
fn missing_file() {
    let e =
        scene::load(std::path::Path::new("/nonexistent/dir/scene.glb"), &LoadOptions::default()).unwrap_err();
    assert!(matches!(e.problem, Problem::Io(_)), "{e}");
    assert!(e.to_string().starts_with("/nonexistent/dir/scene.glb: "), "{e}");
}

#[test]
fn truncated_file_at_every_cut() {
    let bytes = minimal(true, true).to_glb();
    // Cut inside the header, the JSON chunk and the BIN chunk.
    for cut in [0, 3, 11, 20, 40, bytes.len() / 2, bytes.len() - 5, bytes.len() - 1] {
        let r = scene::load_bytes(&bytes[..cut], std::path::Path::new("test.glb"), &LoadOptions::default());
        let (p, line) = problem(r);
        if cut >= 12 {
            assert!(matches!(p, Problem::Truncated { .. }), "cut {cut}: {line}");
        }
        assert!(
            matches!(
                p,
                Problem::Invalid(_)
                    | Problem::NotGltf
                    | Problem::Truncated { .. }
                    | Problem::ShortBuffer { .. }
                    | Problem::MissingBuffer { .. }
                    | Problem::Io(_)
            ),
            "cut {cut}: {line}"
        );
    }
}

#[test]
fn not_gltf() {
    for junk in [&b"hello world"[..], &[0u8, 1, 2, 3, 255, 254][..], b"", b"{\"not\": \"gltf\"}"] {
        let r = scene::load_bytes(junk, std::path::Path::new("test.glb"), &LoadOptions::default());
        let (p, line) = problem(r);
        assert!(matches!(p, Problem::NotGltf | Problem::Invalid(_)), "{line}");
    }
}

#[test]
fn missing_external_buffer() {
    let dir = tmpdir("missing-buffer");
    let (json, _bin) = minimal(true, true).to_gltf_external("scene.bin");
    let path = dir.join("scene.gltf");
    std::fs::write(&path, json).unwrap();
    let e = scene::load(&path, &LoadOptions::default()).unwrap_err();
    assert!(matches!(e.problem, Problem::MissingBuffer { .. }), "{e}");
    assert!(e.to_string().contains("scene.bin"), "{e}");
}

#[test]
fn short_external_buffer() {
    let dir = tmpdir("short-buffer");
    let (json, bin) = minimal(true, true).to_gltf_external("scene.bin");
    std::fs::write(dir.join("scene.gltf"), json).unwrap();
    std::fs::write(dir.join("scene.bin"), &bin[..bin.len() / 2]).unwrap();
    let e = scene::load(&dir.join("scene.gltf"), &LoadOptions::default()).unwrap_err();
    assert!(matches!(e.problem, Problem::ShortBuffer { .. }), "{e}");
}

#[test]
fn no_triangles() {
    let mut b = GltfBuilder::new();
    b.camera("cam", &scene::Camera::look_at(Vec3::Z, Vec3::ZERO, Vec3::Y, 1.0), 1.0);
    // A mesh whose only triangles are degenerate counts as none.
    let m = b.material(&MaterialDesc::Diffuse { name: "w".into(), albedo: Vec3::ONE });
    b.mesh("flat", &[Vec3::ZERO, Vec3::X, Vec3::X * 2.0], None, &[0, 1, 2], m);
    assert!(matches!(problem(load_glb(&b)).0, Problem::NoTriangles));
}

#[test]
fn no_emitter() {
    assert!(matches!(problem(load_glb(&minimal(false, true))).0, Problem::NoEmitter));
}

#[test]
fn no_camera_unless_given() {
    let b = minimal(true, false);
    assert!(matches!(problem(load_glb(&b)).0, Problem::NoCamera));
    let cam = scene::Camera::look_at(Vec3::new(0.0, 2.0, 2.0), Vec3::ZERO, Vec3::Y, 0.7);
    let opts = LoadOptions { camera: Some(cam), lenient: false };
    let s = scene::load_bytes(&b.to_glb(), std::path::Path::new("test.glb"), &opts).unwrap();
    assert_eq!(s.camera, cam);
}

#[test]
fn non_finite_positions() {
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let mut b = minimal(true, true);
        let m = b.material(&MaterialDesc::Diffuse { name: "w".into(), albedo: Vec3::ONE });
        b.mesh("broken", &[Vec3::ZERO, Vec3::new(bad, 0.0, 0.0), Vec3::Y], None, &[0, 1, 2], m);
        let (p, line) = problem(load_glb(&b));
        assert!(matches!(p, Problem::NonFinite { .. } | Problem::Invalid(_)), "{line}");
        assert!(line.contains("broken") || line.contains("Invalid") || line.contains("invalid"), "{line}");
    }
}

#[test]
fn degenerate_triangles_dropped_and_counted() {
    let mut b = minimal(true, true);
    let m = b.material(&MaterialDesc::Diffuse { name: "w".into(), albedo: Vec3::ONE });
    let p = [Vec3::ZERO, Vec3::X, Vec3::X * 2.0, Vec3::Y];
    // Collinear, repeated vertex, all equal, and one good triangle.
    b.mesh("mixed", &p, None, &[0, 1, 2, 0, 0, 3, 1, 1, 1, 0, 1, 3], m);
    let s = load_glb(&b).unwrap();
    assert_eq!(s.triangles.len(), 2 + 2 + 1);
    assert!(s.warnings.iter().any(|w| w.contains("dropped 3 degenerate")), "{:?}", s.warnings);
}

#[test]
fn index_out_of_range() {
    let mut b = minimal(true, true);
    let m = b.material(&MaterialDesc::Diffuse { name: "w".into(), albedo: Vec3::ONE });
    b.mesh("oob", &[Vec3::ZERO, Vec3::X, Vec3::Y], None, &[0, 1, 7], m);
    let (p, line) = problem(load_glb(&b));
    assert!(matches!(p, Problem::IndexOutOfRange { index: 7, vertices: 3, .. }), "{line}");
}

#[test]
fn unsupported_features_error_or_warn_once() {
    // Metals change the image: an error, or a warning when lenient.
    let mut b = minimal(true, true);
    b.root_patch.insert(
        "materials".into(),
        json!([{ "name": "steel", "pbrMetallicRoughness": { "metallicFactor": 1.0, "roughnessFactor": 1.0 } },
               { "name": "lamp", "emissiveFactor": [1.0, 1.0, 1.0], "pbrMetallicRoughness": { "metallicFactor": 0.0 } }]),
    );
    let (p, line) = problem(load_glb(&b));
    assert!(
        matches!(p, Problem::Unsupported(_)) && line.contains("metallic") && line.contains("steel"),
        "{line}"
    );
    let lenient = LoadOptions { camera: None, lenient: true };
    let s = scene::load_bytes(&b.to_glb(), std::path::Path::new("test.glb"), &lenient).unwrap();
    assert_eq!(s.warnings.iter().filter(|w| w.contains("metallic")).count(), 1, "{:?}", s.warnings);

    // Punctual lights are an extension we do not model.
    let mut b = minimal(true, true);
    b.root_patch
        .insert("extensionsUsed".into(), json!(["KHR_lights_punctual", "KHR_materials_emissive_strength"]));
    let (_, line) = problem(load_glb(&b));
    assert!(line.contains("KHR_lights_punctual"), "{line}");
}

#[test]
fn bad_settings() {
    let mut b = minimal(true, true);
    b.settings(&scene::Settings { voxel_dims: [0, 4, 4], max_depth: 8, reference_spp: 16 });
    let (p, line) = problem(load_glb(&b));
    assert!(matches!(p, Problem::Settings(_)) && line.contains("voxel_dims"), "{line}");
}

/// glTF 1.0 has another schema: read as 2.0 it would load wrong, so any major version but 2 is
/// refused by name, in both containers; minor versions (2.1) are compatible and load.
#[test]
fn gltf_versions_other_than_2_are_refused() {
    let with_version = |v: &str| {
        let mut b = minimal(true, true);
        b.root_patch.insert("asset".into(), json!({ "version": v, "generator": "test" }));
        b
    };
    for v in ["1.0", "1.1", "3.0", "0.9"] {
        let (p, line) = problem(load_glb(&with_version(v)));
        assert!(matches!(p, Problem::UnsupportedVersion(_)) && line.contains(v), "{v}: {line}");
        let gltf = with_version(v).to_gltf_embedded();
        let r =
            scene::load_bytes(gltf.as_bytes(), std::path::Path::new("test.gltf"), &LoadOptions::default());
        let (p, line) = problem(r);
        assert!(matches!(p, Problem::UnsupportedVersion(_)) && line.contains(v), "{v}: {line}");
    }
    for v in ["2.0", "2.1"] {
        load_glb(&with_version(v)).unwrap_or_else(|e| panic!("{v}: {e}"));
    }
    // A glTF 1.0 binary (KHR_binary_glTF) says so in its container header.
    let mut glb = minimal(true, true).to_glb();
    glb[4..8].copy_from_slice(&1u32.to_le_bytes());
    let (p, line) =
        problem(scene::load_bytes(&glb, std::path::Path::new("test.glb"), &LoadOptions::default()));
    assert!(matches!(p, Problem::UnsupportedVersion(_)) && line.contains("container version 1"), "{line}");
}

//! What the loader builds from valid files: transforms, materials, emitters, camera, settings,
//! and the same scene from .glb, .gltf with an external buffer and .gltf with a data URI.
mod common;

use common::*;
use glam::{Mat4, Quat, Vec3};
use scene::write::MaterialDesc;
use scene::{LoadOptions, MaterialKind};

#[test]
fn glb_and_gltf_forms_agree() {
    let b = minimal(true, true);
    let a = load_glb(&b).unwrap();
    let dir = tmpdir("forms");
    let (json, bin) = b.to_gltf_external("my%20buffer.bin");
    std::fs::write(dir.join("ext.gltf"), json).unwrap();
    std::fs::write(dir.join("my buffer.bin"), bin).unwrap();
    std::fs::write(dir.join("emb.gltf"), b.to_gltf_embedded()).unwrap();
    for f in ["ext.gltf", "emb.gltf"] {
        let s = scene::load(&dir.join(f), &LoadOptions::default()).unwrap();
        assert_eq!(s.triangles, a.triangles, "{f}");
        assert_eq!(s.camera, a.camera, "{f}");
    }
}

#[test]
fn node_transforms_apply_to_points_and_normals() {
    let mut b = minimal(true, true);
    let m = b.material(&MaterialDesc::Diffuse { name: "w".into(), albedo: Vec3::ONE });
    let world = Mat4::from_scale_rotation_translation(
        Vec3::new(2.0, 0.5, 1.0),
        Quat::from_rotation_z(0.3),
        Vec3::new(1.0, 2.0, 3.0),
    );
    let p = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let n = [Vec3::new(1.0, 1.0, 1.0).normalize(); 3];
    b.mesh_with_matrix("moved", &p, Some(&n), &[0, 1, 2], m, Some(world.to_cols_array()));
    let s = load_glb(&b).unwrap();
    let t = s.triangles.iter().find(|t| t.material == m).unwrap();
    for k in 0..3 {
        assert!((t.p[k] - world.transform_point3(p[k])).length() < 1e-5);
        let expect = (glam::Mat3::from_mat4(world).inverse().transpose() * n[k]).normalize();
        assert!((t.n[k] - expect).length() < 1e-5, "{} vs {}", t.n[k], expect);
    }
}

#[test]
fn mirroring_transform_keeps_the_front_face() {
    let mut b = minimal(true, true);
    let m = b.material(&MaterialDesc::Diffuse { name: "w".into(), albedo: Vec3::ONE });
    let p = [Vec3::ZERO, Vec3::X, Vec3::Y]; // faces +z
    let mirror = Mat4::from_scale(Vec3::new(1.0, 1.0, -1.0));
    b.mesh_with_matrix("mirrored", &p, None, &[0, 1, 2], m, Some(mirror.to_cols_array()));
    let s = load_glb(&b).unwrap();
    let t = s.triangles.iter().find(|t| t.material == m).unwrap();
    // Mirrored in z, the front face now faces -z: the winding must say so too.
    assert!(t.geometric_normal().z < -0.99, "{}", t.geometric_normal());
}

#[test]
fn materials_emitters_and_camera() {
    let s = load_glb(&minimal(true, true)).unwrap();
    assert_eq!(s.materials.len(), 2);
    assert_eq!(s.materials[0].kind, MaterialKind::Diffuse);
    assert_eq!(s.materials[0].albedo, Vec3::splat(0.5));
    let lamp = &s.materials[1];
    assert_eq!(lamp.emission, Vec3::splat(2.0), "emissiveFactor x emissive strength");
    assert!(!lamp.two_sided_emission);
    assert_eq!(s.emitters.len(), 2);
    let area: f32 = s.emitters.iter().map(|e| e.area).sum();
    assert!((area - 0.25).abs() < 1e-6);
    // Power = pi * area * radiance, one-sided.
    assert!((s.total_power() - std::f32::consts::PI * 0.25 * 2.0).abs() < 1e-4);
    assert!((s.camera.position - Vec3::new(0.0, 1.0, 3.0)).length() < 1e-5);
    assert!((s.camera.forward - (-Vec3::new(0.0, 1.0, 3.0)).normalize()).length() < 1e-5);
    assert!((s.camera.yfov - 0.8).abs() < 1e-6);
    assert!(s.camera.up.dot(s.camera.forward).abs() < 1e-5 && s.camera.up.y > 0.0);
}

#[test]
fn dielectric_encoding() {
    let mut b = minimal(true, true);
    let g = b.material(&MaterialDesc::Dielectric { name: "glass".into(), ior: 1.33 });
    b.mesh("pane", &[Vec3::ZERO, Vec3::X, Vec3::Y], None, &[0, 1, 2], g);
    let s = load_glb(&b).unwrap();
    let m = &s.materials[g as usize];
    assert_eq!(m.kind, MaterialKind::Dielectric);
    assert!((m.ior - 1.33).abs() < 1e-6);
    assert!(!m.is_emissive());
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn settings_default_and_read() {
    let mut b = minimal(true, true);
    assert_eq!(load_glb(&b).unwrap().settings, scene::Settings::default());
    let set = scene::Settings { voxel_dims: [3, 4, 5], max_depth: 9, reference_spp: 64 };
    b.settings(&set);
    assert_eq!(load_glb(&b).unwrap().settings, set);
}

//! Every `#[repr(C)]` struct the tracer copies into GPU buffers against naga's reflection of
//! its WGSL twin (size, member names, offsets and sizes), and the WGSL constants that have a
//! Rust twin. No GPU needed.

use gpu::layout::shader_struct_layout;
use gpu::naga;
use tracer::bvh::{BvhNode, DIR_EPS, GpuTriangle, NO_HIT, SLAB_EXIT_SCALE, STACK_SIZE};
use tracer::emitters::AliasEntry;
use tracer::gpu_scene::{GpuMaterial, MAT_DIELECTRIC, MAT_DIFFUSE, TriNormals};
use tracer::render::FrameParams;

#[test]
fn bvh_node() {
    for shader in ["bvh", "pathtrace"] {
        gpu::assert_wgsl_layout!(
            shader_struct_layout(shader, "BvhNode"),
            BvhNode { min, left_or_first, max, count }
        );
    }
    assert_eq!(std::mem::align_of::<BvhNode>(), 16);
}

#[test]
fn gpu_triangle() {
    for shader in ["bvh", "pathtrace"] {
        gpu::assert_wgsl_layout!(
            shader_struct_layout(shader, "GpuTriangle"),
            GpuTriangle {
                v0,
                material,
                v1,
                pad0 as "light_pdf",
                v2,
                pad1
            }
        );
    }
    assert_eq!(std::mem::align_of::<GpuTriangle>(), 16);
}

#[test]
fn gpu_material() {
    for shader in ["scene", "pathtrace"] {
        gpu::assert_wgsl_layout!(
            shader_struct_layout(shader, "GpuMaterial"),
            GpuMaterial { albedo, kind, emission, ior, two_sided, pad0, pad1, pad2 }
        );
    }
}

#[test]
fn tri_normals() {
    for shader in ["scene", "pathtrace"] {
        gpu::assert_wgsl_layout!(
            shader_struct_layout(shader, "TriNormals"),
            TriNormals { n0, pad0, n1, pad1, n2, pad2 }
        );
    }
}

#[test]
fn alias_entry() {
    for shader in ["scene", "emitters", "pathtrace"] {
        gpu::assert_wgsl_layout!(
            shader_struct_layout(shader, "AliasEntry"),
            AliasEntry { prob, alias_to, tri, pmf }
        );
    }
}

#[test]
fn frame_params() {
    gpu::assert_wgsl_layout!(
        shader_struct_layout("pathtrace", "FrameParams"),
        FrameParams {
            cam_pos,
            tan_half_fov,
            cam_forward,
            aspect,
            cam_right,
            frame,
            cam_up,
            seed,
            width,
            height,
            tile_x,
            tile_y,
            max_depth,
            emitter_count,
            rr_depth,
            flags,
            grid_min,
            alpha,
            grid_inv_size,
            curve,
            grid_dims,
            pad0
        }
    );
}

/// The catch itself: a twin with a member out of place is reported.
#[test]
fn a_wrong_twin_is_caught() {
    let wgsl = shader_struct_layout("bvh", "GpuTriangle").unwrap();
    let rust = gpu::rust_layout!(GpuTriangle { v0, material, v1, pad0, v2, pad1 });
    let err = gpu::layout::compare(&wgsl, &rust).unwrap_err();
    assert!(err.to_string().contains("light_pdf"), "{err}");
    let rust = gpu::rust_layout!(BvhNode { min, max, left_or_first, count });
    let wgsl = shader_struct_layout("bvh", "BvhNode").unwrap();
    assert!(gpu::layout::compare(&wgsl, &rust).is_err());
}

enum Value {
    F32(f32),
    U32(u32),
}

/// The value of the module-scope `const name` in the composed shader `shader`.
fn wgsl_const(shader: &str, name: &str) -> Value {
    let (_, v) = gpu::shader::validate_shader(shader).unwrap_or_else(|e| panic!("{e}"));
    let m = &v.module;
    let (_, c) = m
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("{shader}.wgsl has no const {name}"));
    match m.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::F32(x)) => Value::F32(x),
        naga::Expression::Literal(naga::Literal::U32(x)) => Value::U32(x),
        ref e => panic!("const {name}: not an f32 / u32 literal: {e:?}"),
    }
}

fn assert_f32(shader: &str, name: &str, rust: f32) {
    match wgsl_const(shader, name) {
        Value::F32(x) => {
            assert_eq!(x.to_bits(), rust.to_bits(), "{shader}.wgsl {name} = {x:e}, Rust {rust:e}")
        }
        Value::U32(_) => panic!("{name} is a u32 in WGSL"),
    }
}

fn assert_u32(shader: &str, name: &str, rust: u32) {
    match wgsl_const(shader, name) {
        Value::U32(x) => assert_eq!(x, rust, "{shader}.wgsl {name}"),
        Value::F32(_) => panic!("{name} is an f32 in WGSL"),
    }
}

#[test]
fn constants_match_rust_twins() {
    assert_u32("bvh", "BVH_STACK_SIZE", STACK_SIZE as u32);
    assert_f32("bvh", "DIR_EPS", DIR_EPS);
    assert_f32("bvh", "SLAB_EXIT_SCALE", SLAB_EXIT_SCALE);
    assert_f32("bvh", "NO_HIT", NO_HIT);
    assert_f32("bvh", "F32_MAX", f32::MAX);
    assert_u32("scene", "MAT_DIFFUSE", MAT_DIFFUSE);
    assert_u32("scene", "MAT_DIELECTRIC", MAT_DIELECTRIC);
}

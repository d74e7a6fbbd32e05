//! Every `#[repr(C)]` struct the tracer copies into GPU buffers against naga's reflection of
//! its WGSL twin (size, member names, offsets and sizes), and the WGSL constants that have a
//! Rust twin. No GPU needed.

use gpu::layout::shader_struct_layout;
use tracer::bvh::packed::{LEAF_BIT, LEAF_COUNT_SHIFT, LEAF_FIRST_MASK, MAX_LEAF_SIZE};
use tracer::bvh::{BvhChild, BvhPair, DIR_EPS, GpuTriangle, NO_HIT, SLAB_EXIT_SCALE, STACK_SIZE};
use tracer::emitters::AliasEntry;
use tracer::gpu_scene::{GpuMaterial, MAT_DIELECTRIC, MAT_DIFFUSE, TriNormals};
use tracer::render::FrameParams;

#[test]
fn bvh_records() {
    for shader in ["bvh", "pathtrace"] {
        gpu::assert_wgsl_layout!(shader_struct_layout(shader, "BvhChild"), BvhChild { bounds, link });
        gpu::assert_wgsl_layout!(shader_struct_layout(shader, "BvhPair"), BvhPair { a, b });
    }
    assert_eq!(std::mem::align_of::<BvhPair>(), 16);
}

#[test]
fn gpu_triangle() {
    for shader in ["bvh", "pathtrace"] {
        gpu::assert_wgsl_layout!(
            shader_struct_layout(shader, "GpuTriangle"),
            GpuTriangle { v0, material, v1, light_pdf, v2, pad1 }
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
            pad0,
            tile_w,
            tile_h,
            variance_base,
            pad2
        }
    );
}

/// The catch itself: a twin with a member out of place is reported.
#[test]
fn a_wrong_twin_is_caught() {
    let wgsl = shader_struct_layout("bvh", "GpuTriangle").unwrap();
    let rust = gpu::rust_layout!(GpuTriangle { v0, material, v1, v2, light_pdf, pad1 });
    let err = gpu::layout::compare(&wgsl, &rust).unwrap_err();
    assert!(err.to_string().contains("light_pdf"), "{err}");
    let rust = gpu::rust_layout!(BvhChild { link, bounds });
    let wgsl = shader_struct_layout("bvh", "BvhChild").unwrap();
    assert!(gpu::layout::compare(&wgsl, &rust).is_err());
}

#[test]
fn constants_match_rust_twins() {
    let twins = [
        ("bvh", "BVH_STACK_SIZE", (STACK_SIZE as u32).into()),
        ("bvh", "DIR_EPS", DIR_EPS.into()),
        ("bvh", "SLAB_EXIT_SCALE", SLAB_EXIT_SCALE.into()),
        ("bvh", "NO_HIT", NO_HIT.into()),
        ("bvh", "LEAF_BIT", LEAF_BIT.into()),
        ("bvh", "LEAF_COUNT_SHIFT", LEAF_COUNT_SHIFT.into()),
        ("bvh", "LEAF_FIRST_MASK", LEAF_FIRST_MASK.into()),
        ("bvh", "LEAF_MAX_COUNT", MAX_LEAF_SIZE.into()),
        ("bvh", "F32_MAX", f32::MAX.into()),
        ("scene", "MAT_DIFFUSE", MAT_DIFFUSE.into()),
        ("scene", "MAT_DIELECTRIC", MAT_DIELECTRIC.into()),
    ];
    assert_eq!(gpu::layout::constant_mismatches(&twins), Vec::<String>::new());
}

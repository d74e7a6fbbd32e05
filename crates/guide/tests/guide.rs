//! The guide build as a whole (`guide::build`): settings validation, the layouts of the structs
//! shared with WGSL (the voxelizer's and its triangle/box test kernel's included), and no light
//! leaking through a closed wall.
//!
//! lavapipe is required: without an adapter every GPU test fails (it does not skip).

mod common;

use common::build::*;
use common::tri_box::TriBoxCase;
use common::{cuboid, diffuse, emitter, make_scene, quad};
use glam::Vec3;
use gpu::layout::shader_struct_layout;
use guide::build::GuideSettings;
use guide::cone::ConeParams;
use guide::inject::{EmitterTri, InjectParams};
use guide::rsm::RsmFace;
use guide::volume::{LevelInfo, VolumeCell, VolumeParams};
use guide::{VoxTriangle, VoxelizeParams};
use record::IrradianceRecord;
use voxel::LIT;

#[test]
fn settings_are_validated() {
    for bad in [
        GuideSettings { rsm_resolution: 255, ..Default::default() },
        GuideSettings { cones_per_bin: 0, ..Default::default() },
        GuideSettings { max_mip_levels: 0, ..Default::default() },
        GuideSettings { max_rsm: 65, ..Default::default() },
    ] {
        assert!(matches!(bad.validate(), Err(gpu::GpuError::InvalidSetting(_))));
    }
    GuideSettings::default().validate().unwrap();
}

// ---- layouts ---------------------------------------------------------------------------------

#[test]
fn guide_structs_match_wgsl() {
    gpu::assert_wgsl_layout!(
        shader_struct_layout("rsm", "RsmFace"),
        RsmFace { eye, near, right, y_scale, up, y_offset, forward, texel, normal, flux_norm, power, view }
    );
    gpu::assert_wgsl_layout!(
        shader_struct_layout("inject", "InjectParams"),
        InjectParams {
            grid_min,
            flux_scale,
            inv_voxel_size,
            emitter_tri_count,
            dims,
            max_bounces,
            atlas_size,
            tile,
            view_count
        }
    );
    gpu::assert_wgsl_layout!(
        shader_struct_layout("inject", "EmitterTri"),
        EmitterTri { p0, samples_side, p1, two_sided, p2, sample_flux }
    );
    gpu::assert_wgsl_layout!(
        shader_struct_layout("volume", "VolumeParams"),
        VolumeParams { src_dims, src_offset, dst_dims, dst_offset, face_area, inv_flux_scale }
    );
    gpu::assert_wgsl_layout!(shader_struct_layout("volume", "Cell"), VolumeCell { lp, ln, ap, an });
    gpu::assert_wgsl_layout!(shader_struct_layout("cone", "LevelInfo"), LevelInfo { dims, offset });
    gpu::assert_wgsl_layout!(
        shader_struct_layout("cone", "ConeParams"),
        ConeParams {
            grid_min,
            voxel_count,
            voxel_size,
            s_ref,
            inv_voxel_size,
            max_lod,
            dims,
            curve,
            level_count,
            max_steps,
            _pad0,
            _pad1
        }
    );
    assert_eq!(
        std::mem::size_of::<tracer::GpuTriangle>() as u64,
        guide::build::GPU_TRIANGLE_BYTES,
        "SceneBuffers::triangle_count divides by the tracer's triangle size"
    );
    gpu::assert_wgsl_layout!(shader_struct_layout("cone", "IrradianceRecord"), IrradianceRecord { words });
}

/// The voxelizer's structs, and the case of its triangle/box test kernel (tri_box.rs).
#[test]
fn shared_struct_layouts_match_wgsl() {
    gpu::assert_wgsl_layout!(
        shader_struct_layout("voxelize", "VoxelizeParams"),
        VoxelizeParams {
            grid_min,
            supersample,
            voxel_size,
            triangle_count,
            inv_voxel_size,
            _pad0,
            dims,
            _pad1,
            plane_base,
            _pad2,
            target_size,
            _pad3
        }
    );
    gpu::assert_wgsl_layout!(
        shader_struct_layout("voxelize", "VoxTriangle"),
        VoxTriangle { p0, flags, p1, _pad0, p2, _pad1 }
    );
    gpu::assert_wgsl_layout!(
        shader_struct_layout("test_tri_box", "TriBoxCase"),
        TriBoxCase { p0, p1, p2, lo, hi }
    );
}

#[test]
fn no_light_leaks_through_a_closed_wall() {
    // A closed box [-1, 1]^3 split by a 2 cm wall at x = 0 (13 voxels across: the wall is in
    // the middle of voxel column 6), the light in the right half.
    let mut t = Vec::new();
    cuboid(Vec3::splat(-1.0), Vec3::splat(1.0), true, 0, &mut t);
    cuboid(Vec3::new(-0.01, -1.0, -1.0), Vec3::new(0.01, 1.0, 1.0), false, 0, &mut t);
    quad(Vec3::new(0.3, 0.999, -0.2), Vec3::X * 0.4, Vec3::Z * 0.4, 1, &mut t);
    let scene = make_scene(t, vec![diffuse("white", 0.75), emitter("light", 18.0)], [13, 13, 13]);
    let g = build(&scene, test_settings());
    let r = read(&g);
    check_records("split box", &r);
    let (mut left, mut right) = ((0.0f32, [0u32; 3], 0usize), 0.0f32);
    for (i, bins) in r.radiance.iter().enumerate() {
        let c = voxel::coords(r.tags.dims, i);
        let b = argmax(bins);
        if c[0] < 6 && bins[b] > left.0 {
            left = (bins[b], c, b);
        }
        if c[0] > 6 {
            right = right.max(bins[b]);
        }
        if c[0] < 6 {
            assert_eq!(r.tags.get(c) & LIT, 0, "{c:?} is lit through the wall");
        }
    }
    eprintln!(
        "brightest bin in the dark half: {} (voxel {:?}, bin {}); in the lit half: {right}",
        left.0, left.1, left.2
    );
    assert!(right > 1.0);
    assert!(
        left.0 < 5e-3 * right,
        "light leaks through the wall: {} at voxel {:?} bin {} (lit half: {right})",
        left.0,
        left.1,
        left.2
    );
}

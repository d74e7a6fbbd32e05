//! The voxelizer's precision (`guide::Precision`): `Auto` picks the f64 triangle/box test where
//! the device has `SHADER_F64` (lavapipe, so CI, does), and the f64 shader variant differs
//! from the f32 one in exactly the one precision line.

mod common;

use common::voxel_oracle::voxelizer;
use gpu::testing::ctx;
use guide::Precision;
use guide::voxelize::DEFAULT_SUPERSAMPLE;

/// CI runs the f64 path: lavapipe grants SHADER_F64, and Auto picks it.
#[test]
fn f64_is_used_where_available() {
    let c = ctx();
    let has = c.has(gpu::wgpu::Features::SHADER_F64);
    if c.info.name.contains("llvmpipe") {
        assert!(has, "lavapipe should grant SHADER_F64");
    }
    let want = if has { Precision::F64 } else { Precision::F32 };
    assert_eq!(voxelizer(DEFAULT_SUPERSAMPLE, Precision::Auto).precision(), want);
    assert_eq!(Precision::Auto.resolve(c).unwrap(), want);
    if !has {
        assert!(Precision::F64.resolve(c).is_err());
    }
}

/// The f64 variant differs from the f32 one in the one precision line. (The constants shared
/// with Rust, tag bits and `VOX_TRI_EMISSIVE` included, are compared through naga in
/// constants.rs.)
#[test]
fn f64_variant_differs_in_the_precision_line() {
    let src = gpu::shader::compose("voxelize").unwrap();
    let f32_src = guide::voxelize::compose_with_precision("voxelize", Precision::F32).unwrap();
    let f64_src = guide::voxelize::compose_with_precision("voxelize", Precision::F64).unwrap();
    assert_eq!(f32_src.source, src);
    let changed: Vec<(&str, &str)> =
        f32_src.source.lines().zip(f64_src.source.lines()).filter(|(a, b)| a != b).collect();
    assert_eq!(changed, [(guide::voxelize::TRI_BOX_F32_LINE, guide::voxelize::TRI_BOX_F64_LINE)]);
    assert_eq!(f32_src.origins.len(), f64_src.source.lines().count());
}

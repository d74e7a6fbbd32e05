//! The Rust side of `TriBoxCase` in shaders/tests/test_tri_box.wgsl: the cases tri_box.rs runs
//! through the WGSL triangle/box test, its layout checked in guide.rs with the voxelizer's.

use bytemuck::{Pod, Zeroable};

/// Rust side of `TriBoxCase` in shaders/tests/test_tri_box.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct TriBoxCase {
    pub p0: [f32; 4],
    pub p1: [f32; 4],
    pub p2: [f32; 4],
    pub lo: [f32; 4],
    pub hi: [f32; 4],
}

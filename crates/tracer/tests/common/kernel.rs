//! The test kernels' structs (twins of `shaders/tests/test_tracer.wgsl`'s, layouts checked in
//! `traversal.rs`) and the buffer helpers the kernel tests share.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use gpu::testing::ctx;
use rand::Rng as _;
use rand_pcg::Pcg64;
use scene::{Aabb, Camera, Material, MaterialKind, Scene, Settings, Triangle};
use tracer::bvh::Bvh;
use tracer::gpu_scene::{GpuScene, SceneData};

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct TestParams {
    pub count: u32,
    pub emitter_count: u32,
    pub mode: u32,
    pub per_config: u32,
    pub frame: u32,
    pub seed: u32,
    pub pad0: u32,
    pub pad1: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct RayIn {
    pub o: [f32; 3],
    pub t_max: f32,
    pub d: [f32; 3],
    pub pad: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct HitOut {
    pub t: f32,
    pub prim: u32,
    pub u: f32,
    pub v: f32,
    pub occluded: u32,
    pub pad0: u32,
    pub pad1: u32,
    pub pad2: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct EmitterOut {
    pub p: [f32; 3],
    pub pdf_area: f32,
    pub n: [f32; 3],
    pub tri: u32,
    pub pick: u32,
    pub pad0: u32,
    pub pad1: u32,
    pub pad2: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct DielIn {
    pub wi: [f32; 3],
    pub eta: f32,
    pub n: [f32; 3],
    pub u: f32,
    pub cos_i: f32,
    pub pad0: u32,
    pub pad1: u32,
    pub pad2: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct DielOut {
    pub wo: [f32; 3],
    pub weight: f32,
    pub refracted: u32,
    pub f_wi: f32,
    pub f_cos: f32,
    pub pad: u32,
}

pub fn params(count: u32) -> TestParams {
    TestParams { count, ..Default::default() }
}

pub fn uniform(p: &TestParams) -> gpu::wgpu::Buffer {
    gpu::uniform_buffer(ctx(), "test params", p)
}

pub fn storage<T: Pod>(label: &str, data: &[T]) -> gpu::wgpu::Buffer {
    gpu::storage_buffer(ctx(), label, data).unwrap()
}

pub fn output<T: Pod>(label: &str, count: usize) -> gpu::wgpu::Buffer {
    gpu::storage_buffer_zeroed(ctx(), label, (count * size_of::<T>()) as u64).unwrap()
}

pub fn read<T: Pod>(buf: &gpu::wgpu::Buffer, count: usize) -> Vec<T> {
    gpu::read_buffer(ctx(), buf, 0..(count * size_of::<T>()) as u64).unwrap()
}

pub fn upload(scene: &Scene) -> (Bvh, SceneData, GpuScene) {
    let bvh = Bvh::build(&scene.triangles);
    let data = SceneData::new(scene, &bvh);
    let gs = GpuScene::upload(ctx(), &data).unwrap();
    (bvh, data, gs)
}

/// A scene of bare triangles: one diffuse material, no emitters (enough for traversal).
pub fn scene_of(triangles: Vec<Triangle>) -> Scene {
    let mut bounds = Aabb::EMPTY;
    for t in &triangles {
        for p in t.p {
            bounds.grow(p);
        }
    }
    Scene {
        triangles,
        materials: vec![Material {
            name: "grey".into(),
            kind: MaterialKind::Diffuse,
            albedo: Vec3::splat(0.5),
            emission: Vec3::ZERO,
            two_sided_emission: false,
            ior: 1.5,
        }],
        emitters: Vec::new(),
        camera: Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 0.8),
        bounds,
        settings: Settings::default(),
        warnings: Vec::new(),
    }
}

pub fn rand_vec(rng: &mut Pcg64, lo: Vec3, hi: Vec3) -> Vec3 {
    Vec3::new(rng.random_range(lo.x..=hi.x), rng.random_range(lo.y..=hi.y), rng.random_range(lo.z..=hi.z))
}

pub fn rand_dir(rng: &mut Pcg64) -> Vec3 {
    loop {
        let v = rand_vec(rng, Vec3::splat(-1.0), Vec3::splat(1.0));
        let l = v.length_squared();
        if l > 1e-4 && l <= 1.0 {
            return v / l.sqrt();
        }
    }
}

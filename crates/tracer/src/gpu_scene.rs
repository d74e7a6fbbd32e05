//! The scene as GPU buffers (group 0 of every ray-tracing kernel): BVH nodes, reordered
//! triangles carrying their next-event density, shading normals, materials and the emitter
//! alias table. [`SceneData`] is the CPU image of those buffers, so it can be tested without a
//! GPU; [`GpuScene`] uploads it.

use crate::bvh::{Bvh, BvhPair, GpuTriangle};
use crate::emitters::{AliasEntry, alias_table};
use bytemuck::{Pod, Zeroable};
use gpu::{GpuContext, GpuError};
use scene::{MaterialKind, Scene};

pub const MAT_DIFFUSE: u32 = 0;
pub const MAT_DIELECTRIC: u32 = 1;

/// WGSL `GpuMaterial` (48 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuMaterial {
    pub albedo: [f32; 3],
    pub kind: u32,
    pub emission: [f32; 3],
    pub ior: f32,
    pub two_sided: u32,
    pub pad0: u32,
    pub pad1: u32,
    pub pad2: u32,
}

/// WGSL `TriNormals`: the three shading normals of a reordered triangle (48 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct TriNormals {
    pub n0: [f32; 3],
    pub pad0: f32,
    pub n1: [f32; 3],
    pub pad1: f32,
    pub n2: [f32; 3],
    pub pad2: f32,
}

/// The buffers' contents, in BVH order.
pub struct SceneData {
    /// The packed records the traversal reads (`bvh::packed`).
    pub nodes: Vec<BvhPair>,
    /// `light_pdf` holds the bits of the triangle's next-event area density.
    pub triangles: Vec<GpuTriangle>,
    pub normals: Vec<TriNormals>,
    pub materials: Vec<GpuMaterial>,
    pub emitters: Vec<AliasEntry>,
}

impl SceneData {
    pub fn new(scene: &Scene, bvh: &Bvh) -> SceneData {
        let perm = bvh.perm();
        let mut inverse = vec![0u32; perm.len()];
        for (new, &old) in perm.iter().enumerate() {
            inverse[old as usize] = new as u32;
        }
        let emitters = alias_table(
            &scene.emitters.iter().map(|e| e.power).collect::<Vec<_>>(),
            &scene.emitters.iter().map(|e| inverse[e.triangle as usize]).collect::<Vec<_>>(),
        );
        let mut triangles = bvh.triangles().to_vec();
        for (e, a) in scene.emitters.iter().zip(&emitters) {
            let pdf = if e.area > 0.0 { a.pmf / e.area } else { 0.0 };
            triangles[a.tri as usize].light_pdf = pdf.to_bits();
        }
        let normals = perm
            .iter()
            .map(|&i| {
                let n = scene.triangles[i as usize].n;
                TriNormals { n0: n[0].into(), n1: n[1].into(), n2: n[2].into(), ..Default::default() }
            })
            .collect();
        let materials = scene
            .materials
            .iter()
            .map(|m| GpuMaterial {
                albedo: m.albedo.into(),
                kind: match m.kind {
                    MaterialKind::Diffuse => MAT_DIFFUSE,
                    MaterialKind::Dielectric => MAT_DIELECTRIC,
                },
                emission: m.emission.into(),
                ior: m.ior,
                two_sided: m.two_sided_emission as u32,
                ..Default::default()
            })
            .collect();
        SceneData { nodes: bvh.records().to_vec(), triangles, normals, materials, emitters }
    }

    pub fn bytes(&self) -> u64 {
        (std::mem::size_of_val(&self.nodes[..])
            + std::mem::size_of_val(&self.triangles[..])
            + std::mem::size_of_val(&self.normals[..])
            + std::mem::size_of_val(&self.materials[..])
            + std::mem::size_of_val(&self.emitters[..])) as u64
    }
}

pub struct GpuScene {
    pub nodes: wgpu::Buffer,
    pub triangles: wgpu::Buffer,
    pub normals: wgpu::Buffer,
    pub materials: wgpu::Buffer,
    pub emitters: wgpu::Buffer,
    pub emitter_count: u32,
}

impl GpuScene {
    /// Uploads; a buffer larger than the adapter allows is an error naming the limit.
    pub fn upload(ctx: &GpuContext, data: &SceneData) -> Result<GpuScene, GpuError> {
        Ok(GpuScene {
            nodes: gpu::storage_buffer(ctx, "bvh nodes", &data.nodes)?,
            triangles: gpu::storage_buffer(ctx, "triangles", &data.triangles)?,
            normals: gpu::storage_buffer(ctx, "shading normals", &data.normals)?,
            materials: gpu::storage_buffer(ctx, "materials", &data.materials)?,
            emitters: gpu::storage_buffer(ctx, "emitters", &data.emitters)?,
            emitter_count: data.emitters.len() as u32,
        })
    }

    /// Group 0 for a pipeline built from a shader that imports `scene`; bindings the entry
    /// point does not use are left out, as wgpu's derived layouts require.
    pub fn bind_group(
        &self,
        ctx: &GpuContext,
        pipeline: &wgpu::ComputePipeline,
        used: &[u32],
    ) -> wgpu::BindGroup {
        self.bind_group_for(ctx, &pipeline.get_bind_group_layout(0), used)
    }

    /// [`GpuScene::bind_group`] for a layout shared by several pipelines.
    pub fn bind_group_for(
        &self,
        ctx: &GpuContext,
        layout: &wgpu::BindGroupLayout,
        used: &[u32],
    ) -> wgpu::BindGroup {
        let all = [&self.nodes, &self.triangles, &self.normals, &self.materials, &self.emitters];
        let entries: Vec<wgpu::BindGroupEntry> = used
            .iter()
            .map(|&b| wgpu::BindGroupEntry { binding: b, resource: all[b as usize].as_entire_binding() })
            .collect();
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene"),
            layout,
            entries: &entries,
        })
    }
}

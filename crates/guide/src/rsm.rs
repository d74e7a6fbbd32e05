//! Reflective shadow maps (ARCHITECTURE.md § 3.3; Dachsbacher & Stamminger 2005): one per
//! emitter side, rasterized from the emitter's centre, storing per texel the world position,
//! normal, flux and a dielectric flag of the nearest surface (`shaders/rsm.wgsl`).
//!
//! # Emitters
//!
//! The scene's emissive triangles are grouped ([`emitter_groups`]): triangles of the same
//! material that share a vertex (bit-identical position) and are coplanar (normals within
//! [`COPLANAR_COS`], plane offsets within `1e-4` of the scene's size) join one group, so a quad
//! light made of two triangles is one emitter with one RSM. A group has an RSM *view* per
//! emitting side (two for a two-sided emitter). The [`GuideSettings::max_rsm`] most powerful
//! views get an RSM ([`select_views`]; default 8); the others still emit into the radiance
//! volume (`inject_emitters`) but tag no LIT voxels and inject no reflected flux.
//!
//! # Projection: a hemicube
//!
//! A view's eye is the group's area-weighted centroid moved `eps` (`1e-4` of the scene's
//! size) along the side's normal, so the emitter's own plane lies behind it. The hemisphere
//! in front of the eye is covered exactly by five ordinary perspective projections (a
//! hemicube): a front face along the normal (90 degree frustum, N x N texels) and the four
//! halves of the side faces above the emitter's plane (N x N/2 texels each). Every face is a
//! linear projection, so triangles rasterize with straight edges (a paraboloid or
//! hemispherical projection would bend them), and no light is lost outside a frustum (a single
//! wide-angle perspective view misses the grazing directions: 15% of a Lambertian emitter's
//! power at 150 degrees). One view takes a 3N x N tile of an atlas: the front face at x in
//! [0, N), side faces 0 and 1 at x in [N, 2N) and [2N, 3N) in the top half, 2 and 3 in the
//! bottom half. Depth is reversed (`near / z`, compare greater) in `Depth32Float`.
//! [`GuideSettings::rsm_resolution`] is N (default 256; even).
//!
//! # Flux of a texel (derivation)
//!
//! Treat the emitter side as a Lambertian source of radiance `L_e` and area `A` at the eye
//! (the usual RSM approximation of an area light by its centre): its radiant intensity is
//! `I(w) = L_e A cos(theta)`, and its power `Phi = integral of I over the hemisphere =
//! pi L_e A`. A texel sees the solid angle `dw`, so it receives
//! `dPhi = L_e A cos(theta) dw = Phi dF` with `dF = cos(theta) dw / pi`, the texel's form
//! factor. On a face's image plane at distance 1, a texel centre at `q` (`q . forward = 1`)
//! with side `h = 2 / N` has `dw = h^2 (forward . q / |q|) / |q|^2 = h^2 / |q|^3` and
//! `cos(theta) = (q . n) / |q|`, so `dF = h^2 (q . n) / (pi |q|^4)`, evaluated at the texel
//! centre, which is where the fragment shader runs. The sum of `dF` over the five faces is 1
//! up to the midpoint rule's O(1/N^2) error; [`form_factor_sum`] computes it exactly in f64 and
//! the shader multiplies by its inverse, so a view's texels carry exactly the side's power
//! `Phi = pi L_e A` (per RGB channel). A texel on a diffuse surface of albedo `rho` stores the
//! reflected flux `rho dPhi`; on a dielectric it stores the incident `dPhi`, which the
//! caustics pass splits by Fresnel. So the total injected flux is the emitted flux times the
//! albedo of what it hits (texels that see nothing lose their share: it leaves the scene).
//!
//! [`GuideSettings::max_rsm`]: super::build::GuideSettings::max_rsm
//! [`GuideSettings::rsm_resolution`]: super::build::GuideSettings::rsm_resolution

use std::collections::HashMap;

use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use scene::Scene;

use gpu::GpuContext;
use gpu::GpuError;
use gpu::shader;

/// The shader (`shaders/rsm.wgsl`) and its entry points.
pub const SHADER: &str = "rsm";
pub const VERTEX_ENTRY: &str = "vs_rsm";
pub const FRAGMENT_ENTRY: &str = "fs_rsm";

/// Target 0: world position, w = triangle index (BVH order) as f32, -1 where nothing was hit.
pub const POS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
/// Target 1: xyz = f32 bits of the flux, w = packed normal | flags.
pub const DATA_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Data texel flag: the texel saw a surface.
pub const RSM_VALID: u32 = 0x8000_0000;
/// Data texel flag: that surface is a dielectric (the flux is incident, not reflected).
pub const RSM_DIELECTRIC: u32 = 0x4000_0000;
/// Bits of the packed normal.
pub const RSM_NORMAL_MASK: u32 = 0x3fff_ffff;

/// Faces per view (front + four half sides).
pub const FACES_PER_VIEW: usize = 5;
/// Default RSM resolution N.
pub const DEFAULT_RESOLUTION: u32 = 256;
/// Default cap on the number of views.
pub const DEFAULT_MAX_RSM: u32 = 8;
/// Two emissive triangles are coplanar when their normals' dot product is at least this.
pub const COPLANAR_COS: f32 = 0.9999;
/// The eye's offset from the emitter, relative to the scene's largest extent.
pub const EYE_OFFSET_REL: f32 = 1e-4;
/// Triangles beyond this index cannot be stored exactly as f32 in the position target.
pub const MAX_TRIANGLES: u64 = 1 << 24;

/// One face of a hemicube; WGSL `RsmFace`. `clip = (w . right, y_scale (w . up) + y_offset
/// (w . forward), near, w . forward)` with `w = p - eye`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct RsmFace {
    pub eye: [f32; 3],
    pub near: f32,
    pub right: [f32; 3],
    pub y_scale: f32,
    pub up: [f32; 3],
    pub y_offset: f32,
    pub forward: [f32; 3],
    /// Texel side on the image plane at distance 1: `2 / N`.
    pub texel: f32,
    /// Normal of the emitter side.
    pub normal: [f32; 3],
    /// `1 / form_factor_sum(N)`.
    pub flux_norm: f32,
    /// Power of the emitter side per channel, `pi L_e A` (W).
    pub power: [f32; 3],
    pub view: u32,
}

/// Coplanar, vertex-sharing emissive triangles of one material.
#[derive(Clone, Debug, PartialEq)]
pub struct EmitterGroup {
    pub material: u32,
    /// Indices into `scene.triangles`.
    pub triangles: Vec<u32>,
    pub area: f32,
    /// Area-weighted centroid.
    pub centroid: Vec3,
    /// Unit front-face normal (area-weighted mean of the triangles').
    pub normal: Vec3,
    /// Emitted radiance per channel.
    pub radiance: Vec3,
    pub two_sided: bool,
}

impl EmitterGroup {
    /// Power leaving one side, per channel: `pi L_e A`.
    pub fn power_per_side(&self) -> Vec3 {
        std::f32::consts::PI * self.radiance * self.area
    }

    /// Power leaving all emitting sides, channel mean.
    pub fn power(&self) -> f32 {
        let sides = if self.two_sided { 2.0 } else { 1.0 };
        sides * self.power_per_side().element_sum() / 3.0
    }
}

/// Groups the scene's emissive triangles (see the module docs), most powerful first.
/// Triangles with zero area or a non-finite vertex are left out (they emit nothing).
pub fn emitter_groups(scene: &Scene) -> Vec<EmitterGroup> {
    let extent = if scene.bounds.is_empty() { 1.0 } else { scene.bounds.extent().max_element().max(1e-6) };
    let tris = grouping_triangles(scene);
    let mut parent = join_coplanar_neighbours(scene, &tris, 1e-4 * extent);
    let mut groups = collect_groups(scene, &tris, &mut parent);
    groups.retain(|g| g.normal != Vec3::ZERO && g.area.is_finite() && g.centroid.is_finite());
    groups.sort_by(|a, b| b.power().total_cmp(&a.power()));
    groups
}

/// An emissive triangle as the grouping sees it.
struct GroupingTri {
    index: u32,
    material: u32,
    normal: Vec3,
    centroid: Vec3,
    area: f32,
}

/// The emissive triangles that can emit: finite vertices, positive area, a normal.
fn grouping_triangles(scene: &Scene) -> Vec<GroupingTri> {
    scene
        .emitters
        .iter()
        .filter_map(|e| {
            let t = scene.triangles.get(e.triangle as usize)?;
            if !t.p.iter().all(|p| p.is_finite()) {
                return None;
            }
            let area = t.area();
            let normal = t.geometric_normal();
            (area > 0.0 && normal != Vec3::ZERO && normal.is_finite()).then(|| GroupingTri {
                index: e.triangle,
                material: t.material,
                normal,
                centroid: (t.p[0] + t.p[1] + t.p[2]) / 3.0,
                area,
            })
        })
        .collect()
}

/// Union-find root of `i` (with path halving).
fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// Union-find over triangles sharing a bit-identical vertex, of one material and coplanar
/// (normals within [`COPLANAR_COS`], centroids within `plane_tol` of each other's plane).
/// Returns the parent array; vertices are visited in sorted order, so it is deterministic.
fn join_coplanar_neighbours(scene: &Scene, tris: &[GroupingTri], plane_tol: f32) -> Vec<usize> {
    let mut parent: Vec<usize> = (0..tris.len()).collect();
    let mut by_vertex: HashMap<[u32; 3], Vec<usize>> = HashMap::new();
    for (i, t) in tris.iter().enumerate() {
        for p in scene.triangles[t.index as usize].p {
            by_vertex.entry([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]).or_default().push(i);
        }
    }
    let mut keys: Vec<&[u32; 3]> = by_vertex.keys().collect();
    keys.sort_unstable();
    for key in keys {
        let list = &by_vertex[key];
        for (a_pos, &a) in list.iter().enumerate() {
            for &b in &list[a_pos + 1..] {
                let (ta, tb) = (&tris[a], &tris[b]);
                let coplanar = ta.material == tb.material
                    && ta.normal.dot(tb.normal) >= COPLANAR_COS
                    && ta.normal.dot(tb.centroid - ta.centroid).abs() <= plane_tol
                    && tb.normal.dot(ta.centroid - tb.centroid).abs() <= plane_tol;
                if coplanar {
                    let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                    if ra != rb {
                        parent[ra.max(rb)] = ra.min(rb);
                    }
                }
            }
        }
    }
    parent
}

/// One [`EmitterGroup`] per union-find root, in order of first triangle: area-weighted
/// centroid and normal.
fn collect_groups(scene: &Scene, tris: &[GroupingTri], parent: &mut [usize]) -> Vec<EmitterGroup> {
    let mut groups: Vec<EmitterGroup> = Vec::new();
    let mut group_of_root: HashMap<usize, usize> = HashMap::new();
    for (i, t) in tris.iter().enumerate() {
        let root = find(parent, i);
        let g = *group_of_root.entry(root).or_insert_with(|| {
            let m = &scene.materials[t.material as usize];
            groups.push(EmitterGroup {
                material: t.material,
                triangles: Vec::new(),
                area: 0.0,
                centroid: Vec3::ZERO,
                normal: Vec3::ZERO,
                radiance: m.emission,
                two_sided: m.two_sided_emission,
            });
            groups.len() - 1
        });
        let grp = &mut groups[g];
        grp.triangles.push(t.index);
        grp.area += t.area;
        grp.centroid += t.area * t.centroid;
        grp.normal += t.area * t.normal;
    }
    for g in &mut groups {
        g.centroid /= g.area;
        g.normal = g.normal.normalize_or_zero();
    }
    groups
}

/// One RSM: an emitting side of an [`EmitterGroup`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RsmView {
    /// Index into the groups it was selected from.
    pub group: usize,
    /// Normal of this side (the group's normal, or its negation for the back of a
    /// two-sided emitter).
    pub normal: Vec3,
    pub eye: Vec3,
    /// Power leaving this side per channel (W).
    pub power: Vec3,
}

/// The views of the `max_views` most powerful emitter sides (ties: group order, front
/// first). `eps` is the eye's offset along the side's normal.
pub fn select_views(groups: &[EmitterGroup], max_views: usize, eps: f32) -> Vec<RsmView> {
    let mut views = Vec::new();
    for (i, g) in groups.iter().enumerate() {
        let sides: &[f32] = if g.two_sided { &[1.0, -1.0] } else { &[1.0] };
        for &s in sides {
            let normal = s * g.normal;
            // A few ulps of the coordinates at least, so the eye really leaves the plane.
            let ulp = 4.0 * f32::EPSILON * g.centroid.abs().max_element();
            views.push(RsmView {
                group: i,
                normal,
                eye: g.centroid + eps.max(ulp) * normal,
                power: g.power_per_side(),
            });
        }
    }
    let mean = |v: &RsmView| v.power.element_sum();
    views.sort_by(|a, b| mean(b).total_cmp(&mean(a)));
    views.truncate(max_views);
    views
}

/// Sum over every texel of a hemicube of resolution `n` of its form factor
/// `h^2 (q . n) / (pi |q|^4)` (f64; tends to 1 as `n` grows).
pub fn form_factor_sum(n: u32) -> f64 {
    let h = 2.0 / n as f64;
    let mut front = 0.0;
    let mut side = 0.0;
    for i in 0..n {
        let x = -1.0 + (i as f64 + 0.5) * h;
        for j in 0..n {
            let y = -1.0 + (j as f64 + 0.5) * h;
            let r2 = 1.0 + x * x + y * y;
            front += 1.0 / (r2 * r2);
        }
        for j in 0..n / 2 {
            let c = (j as f64 + 0.5) * h;
            let r2 = 1.0 + x * x + c * c;
            side += c / (r2 * r2);
        }
    }
    h * h * (front + 4.0 * side) / std::f64::consts::PI
}

/// Pixel rectangle `[x, y, width, height]` of face `face` (0 = front, 1..=4 sides) of view
/// `view` in the atlas.
pub fn face_viewport(view: u32, face: usize, n: u32) -> [u32; 4] {
    let y0 = view * n;
    match face {
        0 => [0, y0, n, n],
        k => {
            let s = (k - 1) as u32;
            [n + (s % 2) * n, y0 + (s / 2) * (n / 2), n, n / 2]
        }
    }
}

/// The five faces of `view` (front, then the sides), for resolution `n`.
pub fn hemicube_faces(
    view: &RsmView,
    index: u32,
    n: u32,
    near: f32,
    flux_norm: f32,
) -> [RsmFace; FACES_PER_VIEW] {
    let nrm = view.normal;
    let (t, b) = nrm.any_orthonormal_pair();
    let base = RsmFace {
        eye: view.eye.to_array(),
        near,
        right: t.to_array(),
        y_scale: 1.0,
        up: b.to_array(),
        y_offset: 0.0,
        forward: nrm.to_array(),
        texel: 2.0 / n as f32,
        normal: nrm.to_array(),
        flux_norm,
        power: view.power.to_array(),
        view: index,
    };
    let side = |a: Vec3| RsmFace {
        right: a.cross(nrm).to_array(),
        y_scale: 2.0,
        up: nrm.to_array(),
        y_offset: -1.0,
        forward: a.to_array(),
        ..base
    };
    [base, side(t), side(-t), side(b), side(-b)]
}

/// Octahedral 15 + 15-bit normal, as `rsm_pack_normal` in `shaders/rsm_common.wgsl`.
pub fn pack_normal(n: Vec3) -> u32 {
    let l1 = (n.x.abs() + n.y.abs() + n.z.abs()).max(1e-30);
    let mut p = glam::Vec2::new(n.x, n.y) / l1;
    if n.z < 0.0 {
        let s = glam::Vec2::new(if p.x >= 0.0 { 1.0 } else { -1.0 }, if p.y >= 0.0 { 1.0 } else { -1.0 });
        p = (glam::Vec2::ONE - glam::Vec2::new(p.y.abs(), p.x.abs())) * s;
    }
    // Half to even, as WGSL's `round` (which is what the RSM pass runs), not `f32::round`.
    let q = (p * 0.5 + 0.5).clamp(glam::Vec2::ZERO, glam::Vec2::ONE) * 32767.0;
    q.x.round_ties_even() as u32 | (q.y.round_ties_even() as u32) << 15
}

/// Inverse of [`pack_normal`] (unit length).
pub fn unpack_normal(bits: u32) -> Vec3 {
    let q = glam::Vec2::new((bits & 32767) as f32, ((bits >> 15) & 32767) as f32) / 32767.0;
    let p = q * 2.0 - 1.0;
    let mut n = Vec3::new(p.x, p.y, 1.0 - p.x.abs() - p.y.abs());
    if n.z < 0.0 {
        let s = glam::Vec2::new(if n.x >= 0.0 { 1.0 } else { -1.0 }, if n.y >= 0.0 { 1.0 } else { -1.0 });
        let xy = (glam::Vec2::ONE - glam::Vec2::new(n.y.abs(), n.x.abs())) * s;
        n = Vec3::new(xy.x, xy.y, n.z);
    }
    n.normalize()
}

/// The RSM render pipeline (built once per device).
pub struct RsmPipeline {
    pub pipeline: wgpu::RenderPipeline,
    pub face_layout: wgpu::BindGroupLayout,
}

impl RsmPipeline {
    pub fn new(ctx: &GpuContext, scene_layout: &wgpu::BindGroupLayout) -> Result<Self, GpuError> {
        if !ctx.downlevel.contains(wgpu::DownlevelFlags::VERTEX_STORAGE) {
            return Err(GpuError::Unsupported {
                what: "reflective shadow maps".into(),
                why: "they need storage buffers in vertex shaders".into(),
                adapter: ctx.info.name.clone(),
            });
        }
        let module = shader::module(ctx, SHADER)?;
        ctx.with_validation(|| {
            let face_layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("rsm face"),
                entries: &[wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<RsmFace>() as u64),
                    },
                    count: None,
                }],
            });
            let layout = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("rsm"),
                bind_group_layouts: &[Some(scene_layout), Some(&face_layout)],
                immediate_size: 0,
            });
            RsmPipeline { pipeline: render_pipeline(ctx, &module, &layout), face_layout }
        })
    }
}

/// The RSM render pipeline: vertex pulling, no culling, reversed depth, the two targets.
fn render_pipeline(
    ctx: &GpuContext,
    module: &wgpu::ShaderModule,
    layout: &wgpu::PipelineLayout,
) -> wgpu::RenderPipeline {
    let target =
        |format| Some(wgpu::ColorTargetState { format, blend: None, write_mask: wgpu::ColorWrites::ALL });
    ctx.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("rsm"),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(VERTEX_ENTRY),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            cull_mode: None,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Greater),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(FRAGMENT_ENTRY),
            compilation_options: Default::default(),
            targets: &[target(POS_FORMAT), target(DATA_FORMAT)],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// The atlas of every view's RSM.
pub struct RsmAtlas {
    pub pos: wgpu::Texture,
    pub data: wgpu::Texture,
    pub depth: wgpu::Texture,
    pub size: [u32; 2],
    pub resolution: u32,
    pub views: u32,
}

impl RsmAtlas {
    /// An atlas for `views` views (at least one tile, so the passes reading it can bind it).
    pub fn new(ctx: &GpuContext, resolution: u32, views: u32) -> Result<Self, GpuError> {
        let size = [3 * resolution, resolution * views.max(1)];
        let max = ctx.limits.max_texture_dimension_2d;
        if size[0] > max || size[1] > max {
            return Err(GpuError::Unsupported {
                what: format!(
                    "an RSM atlas of {} x {} texels ({views} views at resolution {resolution})",
                    size[0], size[1]
                ),
                why: format!("max_texture_dimension_2d is {max}; lower rsm_resolution or max_rsm"),
                adapter: ctx.info.name.clone(),
            });
        }
        let tex = |label, format, usage| {
            ctx.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let color = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
        ctx.with_validation(|| RsmAtlas {
            pos: tex("rsm position", POS_FORMAT, color | wgpu::TextureUsages::COPY_SRC),
            data: tex("rsm data", DATA_FORMAT, color | wgpu::TextureUsages::COPY_SRC),
            depth: tex("rsm depth", DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT),
            size,
            resolution,
            views,
        })
    }
}

/// Records the RSM render pass: clears the atlas and draws the scene's `triangle_count`
/// triangles once per face.
#[allow(clippy::too_many_arguments)]
pub fn encode(
    encoder: &mut wgpu::CommandEncoder,
    pipe: &RsmPipeline,
    atlas: &RsmAtlas,
    scene_group: &wgpu::BindGroup,
    face_group: &wgpu::BindGroup,
    face_stride: u32,
    face_count: usize,
    triangle_count: u32,
    timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
) {
    let pos_view = atlas.pos.create_view(&Default::default());
    let data_view = atlas.data.create_view(&Default::default());
    let depth_view = atlas.depth.create_view(&Default::default());
    let colour = |view, clear| {
        Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Clear(clear), store: wgpu::StoreOp::Store },
        })
    };
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("rsm"),
        color_attachments: &[
            colour(&pos_view, wgpu::Color { r: 0.0, g: 0.0, b: 0.0, a: -1.0 }),
            colour(&data_view, wgpu::Color::TRANSPARENT),
        ],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: &depth_view,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(0.0),
                store: wgpu::StoreOp::Discard,
            }),
            stencil_ops: None,
        }),
        timestamp_writes,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    if triangle_count == 0 || face_count == 0 {
        return;
    }
    pass.set_pipeline(&pipe.pipeline);
    pass.set_bind_group(0, scene_group, &[]);
    let n = atlas.resolution;
    for f in 0..face_count {
        let [x, y, w, h] = face_viewport((f / FACES_PER_VIEW) as u32, f % FACES_PER_VIEW, n);
        pass.set_bind_group(1, face_group, &[f as u32 * face_stride]);
        pass.set_viewport(x as f32, y as f32, w as f32, h as f32, 0.0, 1.0);
        pass.set_scissor_rect(x, y, w, h);
        pass.draw(0..3 * triangle_count, 0..1);
    }
}

/// The RSM pass of one build: the hemicube faces of every view (a uniform with one
/// dynamic-offset slot per face) drawn into the atlas, timed as `"rsm"`.
pub struct RsmPass<'a> {
    pipe: &'a RsmPipeline,
    atlas: &'a RsmAtlas,
    scene: &'a wgpu::BindGroup,
    faces: wgpu::BindGroup,
    _face_uniform: wgpu::Buffer,
    face_count: usize,
    stride: u32,
    triangle_count: u32,
}

impl<'a> RsmPass<'a> {
    /// `near` is the faces' near plane; `flux_norm` the inverse of [`form_factor_sum`].
    pub fn new(
        ctx: &GpuContext,
        pipe: &'a RsmPipeline,
        atlas: &'a RsmAtlas,
        scene: &'a wgpu::BindGroup,
        views: &[RsmView],
        near: f32,
        triangle_count: u32,
    ) -> Result<Self, GpuError> {
        let n = atlas.resolution;
        let flux_norm = (1.0 / form_factor_sum(n)) as f32;
        let faces: Vec<RsmFace> = views
            .iter()
            .enumerate()
            .flat_map(|(i, v)| hemicube_faces(v, i as u32, n, near, flux_norm))
            .collect();
        let stride = (std::mem::size_of::<RsmFace>() as u32)
            .next_multiple_of(ctx.limits.min_uniform_buffer_offset_alignment);
        let mut face_bytes = vec![0u8; stride as usize * faces.len().max(1)];
        for (i, f) in faces.iter().enumerate() {
            let o = i * stride as usize;
            face_bytes[o..o + std::mem::size_of::<RsmFace>()].copy_from_slice(bytemuck::bytes_of(f));
        }
        let (uniform, group) = ctx.with_validation(|| {
            use wgpu::util::DeviceExt;
            let uniform = ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("rsm faces"),
                contents: &face_bytes,
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("rsm faces"),
                layout: &pipe.face_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &uniform,
                        offset: 0,
                        size: wgpu::BufferSize::new(std::mem::size_of::<RsmFace>() as u64),
                    }),
                }],
            });
            (uniform, group)
        })?;
        Ok(RsmPass {
            pipe,
            atlas,
            scene,
            faces: group,
            _face_uniform: uniform,
            face_count: faces.len(),
            stride,
            triangle_count,
        })
    }
}

impl crate::schedule::Pass for RsmPass<'_> {
    fn name(&self) -> &'static str {
        "rsm"
    }

    fn encode(&self, encoder: &mut wgpu::CommandEncoder, span: crate::schedule::Span<'_>) {
        encode(
            encoder,
            self.pipe,
            self.atlas,
            self.scene,
            &self.faces,
            self.stride,
            self.face_count,
            self.triangle_count,
            span.render(),
        );
    }
}

//! The window's wgpu surface: the tone-mapped 8-bit image goes into a texture and a
//! fullscreen triangle copies it texel for texel onto the surface (stretched with nearest
//! texels if the window was resized). The surface is written through a non-sRGB view, so the
//! bytes on screen are the PNG preview's bytes. A screenshot copies the presented surface
//! texture itself (it is configured with COPY_SRC) to a buffer: the window's real pixels.

use anyhow::{Result, anyhow};
use gpu::{GpuContext, wgpu};
use std::sync::Arc;
use winit::window::Window;

const BLIT: &str = r#"
struct Blit { scale: vec2f, pad: vec2f }
@group(0) @binding(0) var img: texture_2d<f32>;
@group(0) @binding(1) var<uniform> blit: Blit;

@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4f {
    let uv = vec2f(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4f(uv * 2.0 - 1.0, 0.0, 1.0);
}

// Window pixel -> image texel (the identity when the window has the image's size).
@fragment fn fs(@builtin(position) p: vec4f) -> @location(0) vec4f {
    let size = textureDimensions(img);
    let texel = min(vec2u(floor(p.xy * blit.scale)), size - 1u);
    return vec4f(textureLoad(img, texel, 0).rgb, 1.0);
}
"#;

pub struct Display {
    pub window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    /// The format drawn in: the surface's, without an sRGB suffix.
    view_format: wgpu::TextureFormat,
    pipeline: wgpu::RenderPipeline,
    image: wgpu::Texture,
    uniform: wgpu::Buffer,
    bind: wgpu::BindGroup,
    /// Whether the surface has COPY_SRC (screenshots).
    readable: bool,
}

/// What [`Display::present`] did.
pub enum Presented {
    /// The surface had no texture to give this time (resized, occluded): try the next frame.
    Skipped,
    Shown,
    /// Shown, and these are the pixels the surface presented.
    Shot(Shot),
}

/// A screenshot: the surface's pixels as RGB bytes.
pub struct Shot {
    pub w: u32,
    pub h: u32,
    pub rgb: Vec<u8>,
}

impl Display {
    pub fn new(ctx: &GpuContext, window: Arc<Window>, size: (u32, u32)) -> Result<Display> {
        let surface = ctx.instance.create_surface(window.clone())?;
        if !ctx.adapter.is_surface_supported(&surface) {
            return Err(crate::cli::BadArgument(format!(
                "adapter {} cannot present to this window",
                ctx.info.name
            ))
            .into());
        }
        let config = configure(ctx, &surface, window.inner_size())?;
        let view_format = config.format.remove_srgb_suffix();
        let readable = config.usage.contains(wgpu::TextureUsages::COPY_SRC);
        let pipeline = blit_pipeline(ctx, view_format);
        let image = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("view image"),
            size: wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let uniform = gpu::uniform_buffer(ctx, "blit", &[0f32; 4]);
        let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("blit"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&image.create_view(&Default::default())),
                },
                wgpu::BindGroupEntry { binding: 1, resource: uniform.as_entire_binding() },
            ],
        });
        ctx.check_errors()?;
        Ok(Display { window, surface, config, view_format, pipeline, image, uniform, bind, readable })
    }

    /// Follows the window's size (a zero side, as when minimised, keeps the old one).
    pub fn resize(&mut self, ctx: &GpuContext, size: winit::dpi::PhysicalSize<u32>) {
        if size.width > 0 && size.height > 0 {
            self.config.width = size.width;
            self.config.height = size.height;
            self.surface.configure(&ctx.device, &self.config);
        }
    }

    /// Shows `rgb` (the image's 8-bit sRGB bytes); with `shot`, also reads back the surface
    /// texture it presented.
    pub fn present(&mut self, ctx: &GpuContext, rgb: &[u8], shot: bool) -> Result<Presented> {
        if shot && !self.readable {
            return Err(anyhow!("this window's surface cannot be read back (no COPY_SRC): no screenshot"));
        }
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f) | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&ctx.device, &self.config);
                return Ok(Presented::Skipped);
            }
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => {
                return Ok(Presented::Skipped);
            }
            other => return Err(anyhow!("the window's surface: {other:?}")),
        };
        self.upload(ctx, rgb);
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        self.draw(&mut enc, &frame.texture);
        let copy = shot.then(|| copy_out(ctx, &mut enc, &frame.texture));
        ctx.queue.submit([enc.finish()]);
        ctx.queue.present(frame);
        ctx.check_errors()?;
        Ok(match copy {
            Some(c) => Presented::Shot(c.read(ctx, is_bgra(&self.config))?),
            None => Presented::Shown,
        })
    }

    fn upload(&self, ctx: &GpuContext, rgb: &[u8]) {
        let (w, h) = (self.image.width(), self.image.height());
        let rgba: Vec<u8> = rgb.chunks_exact(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect();
        ctx.queue.write_texture(
            self.image.as_image_copy(),
            &rgba,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * w), rows_per_image: Some(h) },
            self.image.size(),
        );
        let scale = [w as f32 / self.config.width as f32, h as f32 / self.config.height as f32, 0.0, 0.0];
        ctx.queue.write_buffer(&self.uniform, 0, gpu::bytemuck::cast_slice(&scale));
    }

    fn draw(&self, enc: &mut wgpu::CommandEncoder, target: &wgpu::Texture) {
        let view = target.create_view(&wgpu::TextureViewDescriptor {
            format: Some(self.view_format),
            ..Default::default()
        });
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("blit"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind, &[]);
        pass.draw(0..3, 0..1);
    }
}

/// An 8-bit RGBA or BGRA surface (sRGB or not, drawn through the non-sRGB view), with
/// COPY_SRC for screenshots where it is offered; an error names the formats offered instead.
fn configure(
    ctx: &GpuContext,
    surface: &wgpu::Surface,
    size: winit::dpi::PhysicalSize<u32>,
) -> Result<wgpu::SurfaceConfiguration> {
    use wgpu::TextureFormat::*;
    let caps = surface.get_capabilities(&ctx.adapter);
    let plain = |f: &wgpu::TextureFormat| matches!(f.remove_srgb_suffix(), Rgba8Unorm | Bgra8Unorm);
    // A format without the sRGB suffix first: no view format needed.
    let format = caps
        .formats
        .iter()
        .find(|f| plain(f) && !f.is_srgb())
        .or_else(|| caps.formats.iter().find(|f| plain(f)));
    let format =
        *format.ok_or_else(|| anyhow!("the window offers no 8-bit RGBA/BGRA format: {:?}", caps.formats))?;
    let mut config = surface
        .get_default_config(&ctx.adapter, size.width.max(1), size.height.max(1))
        .ok_or_else(|| anyhow!("the window's surface has no configuration on {}", ctx.info.name))?;
    config.format = format;
    // COPY_SRC where the surface allows it: screenshots read the presented texture.
    config.usage = wgpu::TextureUsages::RENDER_ATTACHMENT | (caps.usages & wgpu::TextureUsages::COPY_SRC);
    config.present_mode = wgpu::PresentMode::AutoNoVsync;
    config.view_formats = if format.is_srgb() { vec![format.remove_srgb_suffix()] } else { vec![] };
    surface.configure(&ctx.device, &config);
    Ok(config)
}

fn blit_pipeline(ctx: &GpuContext, format: wgpu::TextureFormat) -> wgpu::RenderPipeline {
    let module = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("blit"),
        source: wgpu::ShaderSource::Wgsl(BLIT.into()),
    });
    ctx.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("blit"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// Whether the surface stores blue first.
fn is_bgra(config: &wgpu::SurfaceConfiguration) -> bool {
    config.format.remove_srgb_suffix() == wgpu::TextureFormat::Bgra8Unorm
}

/// A surface texture copied into a buffer (rows padded to wgpu's 256-byte alignment).
struct Readback {
    buffer: wgpu::Buffer,
    w: u32,
    h: u32,
    row: u32,
}

fn copy_out(ctx: &GpuContext, enc: &mut wgpu::CommandEncoder, tex: &wgpu::Texture) -> Readback {
    let (w, h) = (tex.width(), tex.height());
    let row = (4 * w).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("screenshot"),
        size: row as u64 * h as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    enc.copy_texture_to_buffer(
        tex.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(h),
            },
        },
        tex.size(),
    );
    Readback { buffer, w, h, row }
}

impl Readback {
    fn read(&self, ctx: &GpuContext, bgra: bool) -> Result<Shot> {
        let bytes: Vec<u8> = gpu::read_buffer(ctx, &self.buffer, ..)?;
        let mut rgb = Vec::with_capacity((3 * self.w * self.h) as usize);
        for y in 0..self.h as usize {
            let line = &bytes[y * self.row as usize..][..4 * self.w as usize];
            for p in line.chunks_exact(4) {
                rgb.extend_from_slice(&if bgra { [p[2], p[1], p[0]] } else { [p[0], p[1], p[2]] });
            }
        }
        Ok(Shot { w: self.w, h: self.h, rgb })
    }
}

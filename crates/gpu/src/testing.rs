//! The shared harness of the workspace's GPU tests (cargo feature `testing`, off by default; a
//! crate's tests enable it through `[dev-dependencies] gpu = { workspace = true, features =
//! ["testing"] }`). The feature also embeds the test kernels `shaders/tests/*.wgsl`
//! (`test_sampling`, `test_record`, `test_rsm`, `test_tri_box`, `test_tracer`), which a shipped
//! binary does not carry.
//!
//! - [`ctx`]: the one GPU context of a test binary (a process-wide `OnceLock`; it also starts
//!   `env_logger`). The adapter is [`GpuContext::new`]'s choice (`$VOXGUIDE_ADAPTER`, else the
//!   best one found). A missing adapter fails the test, it does not skip.
//! - [`lock`]: serialises heavy GPU work (renders, guide builds) within a test binary.
//! - [`bind_buffers`] and [`run_kernel`]: a bind group of whole buffers, and one compute
//!   dispatch waited on, as the test kernels are run.
//! - The chi-square helpers of [`crate::stats`], re-exported.

use std::sync::{Mutex, MutexGuard, OnceLock};

use crate::{GpuContext, wgpu};

pub use crate::stats::{ChiSquare, bin_cosine, bin_triangle, chi_square, chi_square_sf, sidak};

/// The GPU context of this test binary, made on first use. lavapipe is required in CI, so a
/// missing adapter fails the test (with how to install one) instead of skipping it.
pub fn ctx() -> &'static GpuContext {
    static CTX: OnceLock<GpuContext> = OnceLock::new();
    CTX.get_or_init(|| {
        let _ = env_logger::builder().is_test(true).try_init();
        match GpuContext::new() {
            Ok(c) => c,
            Err(e) => panic!(
                "GPU tests need an adapter (lavapipe, Debian package mesa-vulkan-drivers, is \
                 required in CI; they do not skip): {e}"
            ),
        }
    })
}

/// Serialises heavy GPU work within this test binary: lavapipe runs one heavy workload at a
/// time well (renders, guide builds), and timings stay sane. A test that panicked while
/// holding it does not poison it for the others.
pub fn lock() -> MutexGuard<'static, ()> {
    static L: Mutex<()> = Mutex::new(());
    L.lock().unwrap_or_else(|e| e.into_inner())
}

/// A bind group of group `group` of `pipeline`, each `(binding, buffer)` bound whole; a
/// validation error panics with `label`.
pub fn bind_buffers(
    ctx: &GpuContext,
    pipeline: &wgpu::ComputePipeline,
    group: u32,
    label: &str,
    buffers: &[(u32, &wgpu::Buffer)],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = buffers
        .iter()
        .map(|&(binding, buf)| wgpu::BindGroupEntry { binding, resource: buf.as_entire_binding() })
        .collect();
    ctx.with_validation(|| {
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout: &pipeline.get_bind_group_layout(group),
            entries: &entries,
        })
    })
    .unwrap_or_else(|e| panic!("{label}: bind group: {e}"))
}

/// Runs `pipeline` once with `groups[i]` as bind group `i` over `workgroups` (x, y, z), and
/// blocks until it is done; an error panics with `label`.
pub fn run_kernel(
    ctx: &GpuContext,
    pipeline: &wgpu::ComputePipeline,
    label: &str,
    groups: &[&wgpu::BindGroup],
    workgroups: [u32; 3],
) {
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    {
        let mut pass = enc
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(label), timestamp_writes: None });
        pass.set_pipeline(pipeline);
        for (i, g) in groups.iter().enumerate() {
            pass.set_bind_group(i as u32, *g, &[]);
        }
        pass.dispatch_workgroups(workgroups[0], workgroups[1], workgroups[2]);
    }
    ctx.submit_and_wait(enc).unwrap_or_else(|e| panic!("{label}: {e}"));
}

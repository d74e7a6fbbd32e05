//! The context on a real adapter (lavapipe in CI): adapter info, features,
//! limits checks, errors instead of panics, readback and timing.

use gpu::testing::ctx;
use gpu::{GpuError, GpuTimer, TimingSource};

#[test]
fn opens_an_adapter_and_reports_it() {
    let c = ctx();
    eprintln!("adapter: {}", c.info);
    eprintln!("granted optional features: {:?}", c.features & gpu::OPTIONAL_FEATURES);
    assert!(!c.info.name.is_empty());
    // The device gets the adapter's limits, not WebGPU's defaults.
    assert_eq!(c.limits.max_storage_buffer_binding_size, c.adapter.limits().max_storage_buffer_binding_size);
    // Exactly the optional features the adapter has: nothing else requested.
    assert_eq!(c.features, c.adapter.features() & gpu::OPTIONAL_FEATURES);
    if c.info.name.contains("llvmpipe") {
        // ARCHITECTURE.md (§ 2, the platform) counts on these on lavapipe.
        assert!(c.has_timestamps(), "lavapipe should grant TIMESTAMP_QUERY");
    }
}

#[test]
fn no_matching_adapter_lists_the_available_ones() {
    let e = gpu::GpuContext::with_adapter(Some("no-such-gpu-xyz")).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, GpuError::NoMatchingAdapter { .. }), "{msg}");
    assert!(msg.contains("no-such-gpu-xyz") && msg.contains(&ctx().info.name), "{msg}");
}

#[test]
fn buffer_size_check_names_the_limit() {
    let c = ctx();
    c.check_buffer_size("small", 1024).unwrap();
    let too_big = c.limits.max_storage_buffer_binding_size.max(c.limits.max_buffer_size) + 1;
    let e = c.check_buffer_size("BVH nodes", too_big).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("BVH nodes") && msg.contains(&too_big.to_string()), "{msg}");
    assert!(msg.contains("max_buffer_size") || msg.contains("max_storage_buffer_binding_size"), "{msg}");
    assert!(!msg.contains('\n'));
    // Same for buffer creation: an error, not a validation panic.
    let e = gpu::storage_buffer_zeroed(c, "huge grid", too_big).unwrap_err();
    assert!(matches!(e, GpuError::BufferTooLarge { .. }), "{e}");
}

#[test]
fn validation_errors_are_errors_not_panics() {
    let c = ctx();
    let e = c
        .with_validation(|| {
            c.device.create_buffer(&gpu::wgpu::BufferDescriptor {
                label: Some("bad usage"),
                size: 16,
                // MAP_READ may only be combined with COPY_DST.
                usage: gpu::wgpu::BufferUsages::MAP_READ | gpu::wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            })
        })
        .unwrap_err();
    assert!(matches!(e, GpuError::Validation(_)), "{e}");
    assert!(!e.to_string().contains('\n'), "{e}");
    // A bad shader is caught by naga before wgpu sees it, with context.
    c.check_errors().unwrap();
}

#[test]
fn upload_and_read_back() {
    let c = ctx();
    let data: Vec<u32> = (0..1000u32).map(|i| i * 3 + 1).collect();
    let buf = gpu::storage_buffer(c, "roundtrip", &data).unwrap();
    let all: Vec<u32> = gpu::read_buffer(c, &buf, ..).unwrap();
    assert_eq!(all, data);
    let part: Vec<u32> = gpu::read_buffer(c, &buf, 40..80).unwrap();
    assert_eq!(part, &data[10..20]);
    // Odd-sized element reads are padded to whole words internally.
    let bytes: Vec<u8> = gpu::read_buffer(c, &buf, 4..7).unwrap();
    assert_eq!(bytes, &bytemuck::cast_slice::<u32, u8>(&data)[4..7]);
    assert!(gpu::read_buffer::<u32>(c, &buf, 2..10).is_err());
    assert!(gpu::read_buffer::<u32>(c, &buf, 0..4001).is_err());
    let empty = gpu::storage_buffer::<u32>(c, "empty", &[]).unwrap();
    assert_eq!(empty.size(), 4);
}

#[test]
fn timer_measures_passes() {
    let c = ctx();
    let module = gpu::shader::compute_pipeline(c, "test_sampling", "chi_samples").unwrap();
    let n = 1u32 << 16;
    let params = gpu::uniform_buffer(c, "params", &[n, 0, 1, 0]);
    let out = gpu::storage_buffer_zeroed(c, "out", n as u64 * 32).unwrap();
    let bg = c.device.create_bind_group(&gpu::wgpu::BindGroupDescriptor {
        label: None,
        layout: &module.get_bind_group_layout(0),
        entries: &[
            gpu::wgpu::BindGroupEntry { binding: 0, resource: params.as_entire_binding() },
            gpu::wgpu::BindGroupEntry { binding: 4, resource: out.as_entire_binding() },
        ],
    });
    let timer = GpuTimer::new(c, 3);
    for _frame in 0..2 {
        let mut enc = c.device.create_command_encoder(&Default::default());
        for pass in [0u32, 2] {
            timer.compute_pass(&mut enc, Some("timed"), pass, |p| {
                p.set_pipeline(&module);
                p.set_bind_group(0, &bg, &[]);
                p.dispatch_workgroups(n / 64, 1, 1);
            });
        }
        timer.resolve(&mut enc);
        c.queue.submit([enc.finish()]);
        let t = timer.read(c).unwrap();
        eprintln!("timings: {t:?}");
        // `compute_pass` keeps real timestamps wherever the device has them, lavapipe included
        // (the bare descriptor writes fall back to the wall clock there, which had left the
        // per-pass checks below unrun on the one adapter CI has).
        assert_eq!(t.source == TimingSource::Timestamps, c.has_timestamps(), "{t:?}");
        match t.source {
            TimingSource::Timestamps => {
                assert_eq!(t.passes.len(), 3);
                assert!(t.pass_ms(1).is_none());
                let (a, b) = (t.pass_ms(0).unwrap(), t.pass_ms(2).unwrap());
                assert!(a > 0.0 && b > 0.0 && a < 10_000.0 && b < 10_000.0, "{t:?}");
                assert!(t.total_ms >= a.max(b) * 0.999, "{t:?}");
            }
            TimingSource::WallClock => assert!(t.total_ms > 0.0),
        }
    }
    // Forgetting resolve() is reported, not silently zero.
    if timer.source() == TimingSource::Timestamps {
        let mut enc = c.device.create_command_encoder(&Default::default());
        drop(enc.begin_compute_pass(&gpu::wgpu::ComputePassDescriptor {
            label: None,
            timestamp_writes: timer.compute_pass_timestamp_writes(0),
        }));
        c.queue.submit([enc.finish()]);
        assert!(timer.read(c).is_err());
    }
}

#[test]
fn shader_module_errors_carry_file_context() {
    let e = gpu::shader::module(ctx(), "no_such_shader").unwrap_err();
    assert!(e.to_string().contains("no_such_shader"), "{e}");
    gpu::shader::module(ctx(), "test_sampling").unwrap();
}

#[test]
fn uncaptured_errors_surface_at_the_next_wait() {
    // A context of its own: the shared one's error list must stay clean for
    // the other tests running in parallel.
    let c = gpu::GpuContext::new().expect("GPU adapter required (lavapipe in CI)");
    c.check_errors().unwrap();
    // Outside any error scope: wgpu would panic by default.
    let _bad = c.device.create_buffer(&gpu::wgpu::BufferDescriptor {
        label: Some("bad usage"),
        size: 16,
        usage: gpu::wgpu::BufferUsages::MAP_READ | gpu::wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    let e = c.wait().unwrap_err();
    assert!(matches!(e, GpuError::Validation(_)), "{e}");
    // Reported once.
    c.wait().unwrap();
}

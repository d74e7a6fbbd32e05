//! Opening the GPU: instance, adapter choice, device with the adapter's own
//! limits and the optional features the renderer can use, and error handling
//! that turns wgpu validation failures into [`GpuError`]s instead of panics.

use std::fmt;
use std::sync::{Arc, Mutex};

use crate::error::GpuError;

/// Features requested when the adapter has them. None is required: callers
/// look at [`GpuContext::features`] (or [`GpuContext::has`]) and fall back.
///
/// Used today:
/// - `TIMESTAMP_QUERY`: GPU timings at pass boundaries ([`crate::GpuTimer`]);
///   without it timings fall back to the wall clock.
/// - `SHADER_F64`: the voxelizer's triangle/box test in double precision
///   (`guide::voxelize`, `Precision::Auto`); without it, f32.
///
/// Requested but used by no code or shader now: `TIMESTAMP_QUERY_INSIDE_ENCODERS`,
/// `TIMESTAMP_QUERY_INSIDE_PASSES` (no timestamp is written inside an encoder or
/// a pass), `SHADER_F16`, `SUBGROUP`, `TEXTURE_ATOMIC` and `IMMEDIATES`. They
/// do widen the naga capabilities that shaders are validated with offline
/// ([`crate::shader::default_capabilities`]).
pub const OPTIONAL_FEATURES: wgpu::Features = wgpu::Features::TIMESTAMP_QUERY
    .union(wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS)
    .union(wgpu::Features::TIMESTAMP_QUERY_INSIDE_PASSES)
    .union(wgpu::Features::SHADER_F16)
    .union(wgpu::Features::SHADER_F64)
    .union(wgpu::Features::SUBGROUP)
    .union(wgpu::Features::TEXTURE_ATOMIC)
    .union(wgpu::Features::IMMEDIATES);

/// Environment variable: pick the first adapter whose name contains this
/// substring (case-insensitive), e.g. `llvmpipe` or `H100`.
pub const ADAPTER_ENV: &str = "VOXGUIDE_ADAPTER";

/// What the log and the reports say about the adapter in use.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AdapterSummary {
    pub name: String,
    pub backend: wgpu::Backend,
    pub driver: String,
    pub driver_info: String,
    pub device_type: wgpu::DeviceType,
}

impl AdapterSummary {
    pub fn from_info(info: &wgpu::AdapterInfo) -> Self {
        Self {
            name: info.name.clone(),
            backend: info.backend,
            driver: info.driver.clone(),
            driver_info: info.driver_info.clone(),
            device_type: info.device_type,
        }
    }

    /// True for CPU rasterizers such as lavapipe / llvmpipe (slow: tests
    /// size their workloads by it).
    pub fn is_software(&self) -> bool {
        self.device_type == wgpu::DeviceType::Cpu
    }
}

impl fmt::Display for AdapterSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} ({:?}, {:?}, driver {} {})",
            self.name, self.backend, self.device_type, self.driver, self.driver_info
        )
    }
}

/// The opened GPU. Cheap to share by reference; all wgpu handles inside are
/// `Send + Sync`.
pub struct GpuContext {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: AdapterSummary,
    /// Features the device was granted (a subset of [`OPTIONAL_FEATURES`]).
    pub features: wgpu::Features,
    /// The device's limits: the adapter's own, not WebGPU's defaults, so large
    /// storage buffers are possible.
    pub limits: wgpu::Limits,
    pub downlevel: wgpu::DownlevelFlags,
    /// Errors that happened outside any error scope, oldest first; drained by
    /// [`GpuContext::check_errors`].
    uncaptured: Arc<Mutex<Vec<GpuError>>>,
}

impl fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("GpuContext")
            .field("info", &self.info)
            .field("features", &self.features)
            .finish_non_exhaustive()
    }
}

/// Mesa's llvmpipe (lavapipe) ran compute dispatches on one thread here unless
/// `LP_NUM_THREADS` is set (measured: 1.00 vs 1.80 M camera rays/s on 2 cores). It is read when
/// the Vulkan driver loads, so it must be set before the first instance exists; a value the
/// user set is kept.
fn use_all_cores_on_llvmpipe() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if std::env::var_os("LP_NUM_THREADS").is_none() {
            let n = std::thread::available_parallelism().map_or(1, |n| n.get());
            // SAFETY: called once, before any Vulkan driver thread exists; nothing else in
            // this library reads or writes the environment concurrently.
            unsafe { std::env::set_var("LP_NUM_THREADS", n.to_string()) };
        }
    });
}

impl GpuContext {
    /// Opens the GPU, blocking. Adapter: the first whose name contains
    /// `$VOXGUIDE_ADAPTER` if that is set, else wgpu's high-performance
    /// choice. Backends: `$WGPU_BACKEND` if set (e.g. `vulkan`, `gl`), else
    /// the primary ones (Vulkan / Metal / DX12), which have the compute
    /// features the renderer needs.
    pub fn new() -> Result<Self, GpuError> {
        let filter = std::env::var(ADAPTER_ENV).ok().map(|s| s.trim().to_owned()).filter(|s| !s.is_empty());
        Self::with_adapter(filter.as_deref())
    }

    /// Like [`GpuContext::new`] with an explicit adapter-name filter (for a
    /// command-line flag); `None` ignores `$VOXGUIDE_ADAPTER`.
    pub fn with_adapter(name_filter: Option<&str>) -> Result<Self, GpuError> {
        use_all_cores_on_llvmpipe();
        pollster::block_on(Self::open(name_filter))
    }

    async fn open(name_filter: Option<&str>) -> Result<Self, GpuError> {
        let backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);

        let adapter = match name_filter {
            Some(wanted) => {
                let adapters = instance.enumerate_adapters(backends).await;
                let needle = wanted.to_lowercase();
                let names: Vec<String> = adapters
                    .iter()
                    .map(|a| {
                        let i = a.get_info();
                        format!("{:?} ({:?})", i.name, i.backend)
                    })
                    .collect();
                match adapters.into_iter().find(|a| a.get_info().name.to_lowercase().contains(&needle)) {
                    Some(a) => a,
                    None if names.is_empty() => {
                        return Err(GpuError::NoAdapter { backends: format!("{backends:?}") });
                    }
                    None => {
                        return Err(GpuError::NoMatchingAdapter {
                            wanted: wanted.to_owned(),
                            available: names.join(", "),
                        });
                    }
                }
            }
            None => instance
                .request_adapter(&wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::from_env()
                        .unwrap_or(wgpu::PowerPreference::HighPerformance),
                    force_fallback_adapter: false,
                    compatible_surface: None,
                    apply_limit_buckets: false,
                })
                .await
                .map_err(|_| GpuError::NoAdapter { backends: format!("{backends:?}") })?,
        };

        let info = AdapterSummary::from_info(&adapter.get_info());
        let wanted = adapter.features() & OPTIONAL_FEATURES;
        let limits = adapter.limits();
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("voxguide"),
                required_features: wanted,
                required_limits: limits.clone(),
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            })
            .await
            .map_err(|e| GpuError::RequestDevice {
                adapter: info.name.clone(),
                message: crate::error::one_line(&e.to_string()),
            })?;

        // wgpu's default handler panics; keep the errors instead and report
        // them at the next synchronisation point (readback, wait).
        let uncaptured: Arc<Mutex<Vec<GpuError>>> = Arc::default();
        let sink = Arc::clone(&uncaptured);
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let e = GpuError::from_wgpu(&e);
            log::error!("uncaptured wgpu error: {e}");
            if let Ok(mut v) = sink.lock() {
                v.push(e);
            }
        }));

        let features = device.features();
        let limits = device.limits();
        let downlevel = adapter.get_downlevel_capabilities().flags;
        log::info!("GPU adapter: {info}");
        log::info!(
            "optional features granted: {:?}; max_storage_buffer_binding_size {} B, max_buffer_size {} B",
            features & OPTIONAL_FEATURES,
            limits.max_storage_buffer_binding_size,
            limits.max_buffer_size
        );

        Ok(Self { instance, adapter, device, queue, info, features, limits, downlevel, uncaptured })
    }

    /// Whether every feature in `f` was granted.
    pub fn has(&self, f: wgpu::Features) -> bool {
        self.features.contains(f)
    }

    /// Whether GPU timestamps can be written at pass boundaries.
    pub fn has_timestamps(&self) -> bool {
        self.has(wgpu::Features::TIMESTAMP_QUERY)
    }

    /// The naga capabilities matching this device (what wgpu itself will
    /// validate shaders against).
    pub fn naga_capabilities(&self) -> naga::valid::Capabilities {
        wgpu_naga_bridge::features_to_naga_capabilities(self.features, self.downlevel)
    }

    /// Fails with a clear message when a storage buffer of `bytes` bytes,
    /// bound whole, exceeds `max_buffer_size` or
    /// `max_storage_buffer_binding_size`. `what` names the data ("BVH nodes
    /// of scene X") for the message.
    pub fn check_buffer_size(&self, what: &str, bytes: u64) -> Result<(), GpuError> {
        let checks: [(&'static str, u64); 2] = [
            ("max_buffer_size", self.limits.max_buffer_size),
            ("max_storage_buffer_binding_size", self.limits.max_storage_buffer_binding_size),
        ];
        for (limit_name, limit) in checks {
            if bytes > limit {
                return Err(GpuError::BufferTooLarge {
                    what: what.to_owned(),
                    bytes,
                    limit_name,
                    limit,
                    adapter: self.info.name.clone(),
                });
            }
        }
        Ok(())
    }

    /// Runs `f` inside validation and out-of-memory error scopes and returns
    /// the first error they caught instead of letting wgpu panic. Use around
    /// resource / pipeline creation and command submission in main paths.
    ///
    /// Error scopes are per thread: `f` must do its wgpu calls on this thread.
    pub fn with_validation<R>(&self, f: impl FnOnce() -> R) -> Result<R, GpuError> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let value = f();
        let validation = pollster::block_on(validation.pop());
        let oom = pollster::block_on(oom.pop());
        match validation.or(oom) {
            Some(e) => Err(GpuError::from_wgpu(&e)),
            None => Ok(value),
        }
    }

    /// Blocks until all submitted work has finished, then reports any
    /// uncaptured error.
    pub fn wait(&self) -> Result<(), GpuError> {
        self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| GpuError::Poll(e.to_string()))?;
        self.check_errors()
    }

    /// Submits one encoder's commands and waits for them.
    pub fn submit_and_wait(&self, encoder: wgpu::CommandEncoder) -> Result<(), GpuError> {
        self.with_validation(|| self.queue.submit([encoder.finish()]))?;
        self.wait()
    }

    /// Returns (and clears) the oldest error raised outside any error scope
    /// since the last call; the others are logged and dropped.
    pub fn check_errors(&self) -> Result<(), GpuError> {
        let mut errors = match self.uncaptured.lock() {
            Ok(v) => v,
            Err(poisoned) => poisoned.into_inner(),
        };
        if errors.is_empty() {
            return Ok(());
        }
        let first = errors.remove(0);
        errors.clear();
        Err(first)
    }
}

//! GPU timing of passes with timestamp queries, falling back to wall clock
//! where the adapter lacks `TIMESTAMP_QUERY`.
//!
//! ```ignore
//! let timer = GpuTimer::new(&ctx, 4);
//! let mut enc = ctx.device.create_command_encoder(&Default::default());
//! {
//!     let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
//!         label: Some("trace"),
//!         timestamp_writes: timer.compute_pass_timestamp_writes(0),
//!     });
//!     // ...
//! }
//! timer.resolve(&mut enc);
//! ctx.queue.submit([enc.finish()]);
//! let t = timer.read(&ctx)?; // t.passes[0]: Some(ms) with timestamps
//! ```
//!
//! A timer is reusable: `read` clears it for the next frame.

use std::cell::{Cell, RefCell};
use std::time::Instant;

use crate::context::GpuContext;
use crate::error::GpuError;
use crate::readback::map_read;

/// Where the numbers of a [`GpuTimings`] come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimingSource {
    /// Timestamps written by the GPU at pass boundaries: per-pass times.
    Timestamps,
    /// No timestamp support: CPU time from the first pass's encoding to the
    /// end of `read`'s wait. Includes submission and driver overhead; no
    /// per-pass times.
    WallClock,
}

/// Times of one use of a [`GpuTimer`], in milliseconds.
#[derive(Clone, Debug, PartialEq)]
pub struct GpuTimings {
    pub source: TimingSource,
    /// Per pass index: `Some(ms)` for passes that wrote timestamps, `None`
    /// for unused indices (and for all with [`TimingSource::WallClock`]).
    pub passes: Vec<Option<f64>>,
    /// Timestamps: from the earliest pass start to the latest pass end.
    /// Wall clock: see [`TimingSource::WallClock`].
    pub total_ms: f64,
}

impl GpuTimings {
    pub fn pass_ms(&self, pass: u32) -> Option<f64> {
        self.passes.get(pass as usize).copied().flatten()
    }
}

struct Queries {
    set: wgpu::QuerySet,
    /// One 256-byte slot per pass (resolve offsets must be aligned to
    /// `QUERY_RESOLVE_BUFFER_ALIGNMENT`), so only passes that ran are resolved.
    resolve: wgpu::Buffer,
    /// 16 bytes (begin, end) per pass.
    readback: wgpu::Buffer,
}

/// Timestamps for up to `max_passes` passes per use (see the module docs).
pub struct GpuTimer {
    queries: Option<Queries>,
    capacity: u32,
    used: Vec<Cell<bool>>,
    resolved: RefCell<Vec<u32>>,
    started: Cell<Option<Instant>>,
}

const SLOT: u64 = wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT;

impl GpuTimer {
    pub fn new(ctx: &GpuContext, max_passes: u32) -> Self {
        let capacity = max_passes.max(1);
        let queries = ctx.has_timestamps().then(|| Queries {
            set: ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2 * capacity,
            }),
            resolve: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp resolve"),
                size: SLOT * capacity as u64,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            readback: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp readback"),
                size: 16 * capacity as u64,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
        });
        Self {
            queries,
            capacity,
            used: (0..capacity).map(|_| Cell::new(false)).collect(),
            resolved: RefCell::new(Vec::new()),
            started: Cell::new(None),
        }
    }

    pub fn source(&self) -> TimingSource {
        if self.queries.is_some() {
            TimingSource::Timestamps
        } else {
            TimingSource::WallClock
        }
    }

    pub fn capacity(&self) -> u32 {
        self.capacity
    }

    /// Marks `pass` as used and starts the wall clock on first use.
    fn mark(&self, pass: u32) -> Option<(&wgpu::QuerySet, u32, u32)> {
        assert!(
            pass < self.capacity,
            "GpuTimer: pass index {pass} out of range (capacity {})",
            self.capacity
        );
        if self.started.get().is_none() {
            self.started.set(Some(Instant::now()));
        }
        self.used[pass as usize].set(true);
        self.queries
            .as_ref()
            .map(|q| (&q.set, 2 * pass, 2 * pass + 1))
    }

    /// Timestamp writes for compute pass number `pass`; `None` without
    /// timestamp support (pass `None` on to the descriptor as is).
    /// Panics if `pass >= capacity()` (a programming error).
    pub fn compute_pass_timestamp_writes(
        &self,
        pass: u32,
    ) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        self.mark(pass)
            .map(|(query_set, b, e)| wgpu::ComputePassTimestampWrites {
                query_set,
                beginning_of_pass_write_index: Some(b),
                end_of_pass_write_index: Some(e),
            })
    }

    /// Timestamp writes for render pass number `pass`.
    pub fn render_pass_timestamp_writes(
        &self,
        pass: u32,
    ) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        self.mark(pass)
            .map(|(query_set, b, e)| wgpu::RenderPassTimestampWrites {
                query_set,
                beginning_of_pass_write_index: Some(b),
                end_of_pass_write_index: Some(e),
            })
    }

    /// Records the resolve and copy of the timestamps written so far; call
    /// once on the encoder of the last timed pass, before submitting it.
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        let Some(q) = &self.queries else { return };
        let mut resolved = self.resolved.borrow_mut();
        for (i, used) in self.used.iter().enumerate() {
            let i = i as u32;
            if used.get() && !resolved.contains(&i) {
                encoder.resolve_query_set(&q.set, 2 * i..2 * i + 2, &q.resolve, SLOT * i as u64);
                encoder.copy_buffer_to_buffer(
                    &q.resolve,
                    SLOT * i as u64,
                    &q.readback,
                    16 * i as u64,
                    16,
                );
                resolved.push(i);
            }
        }
    }

    /// Waits for the GPU, returns the times and clears the timer for reuse.
    pub fn read(&self, ctx: &GpuContext) -> Result<GpuTimings, GpuError> {
        let result = self.read_inner(ctx);
        for u in &self.used {
            u.set(false);
        }
        self.resolved.borrow_mut().clear();
        self.started.set(None);
        result
    }

    fn read_inner(&self, ctx: &GpuContext) -> Result<GpuTimings, GpuError> {
        let Some(q) = &self.queries else {
            ctx.wait()?;
            let total_ms = self
                .started
                .get()
                .map_or(0.0, |t| t.elapsed().as_secs_f64() * 1e3);
            return Ok(GpuTimings {
                source: TimingSource::WallClock,
                passes: Vec::new(),
                total_ms,
            });
        };
        let resolved = self.resolved.borrow();
        let unresolved: Vec<u32> = (0..self.capacity)
            .filter(|&i| self.used[i as usize].get() && !resolved.contains(&i))
            .collect();
        if !unresolved.is_empty() {
            return Err(GpuError::Readback(format!(
                "GpuTimer: passes {unresolved:?} wrote timestamps but resolve() was not called before submit"
            )));
        }
        let Some(&last) = resolved.iter().max() else {
            return Ok(GpuTimings {
                source: TimingSource::Timestamps,
                passes: Vec::new(),
                total_ms: 0.0,
            });
        };
        let bytes = map_read(ctx, &q.readback, 0..16 * (last as u64 + 1))?;
        let ticks: Vec<u64> = bytemuck::pod_collect_to_vec(&bytes);
        let ns_per_tick = f64::from(ctx.queue.get_timestamp_period());
        let mut passes = vec![None; last as usize + 1];
        let (mut first, mut final_) = (u64::MAX, 0u64);
        for &i in resolved.iter() {
            let (b, e) = (ticks[2 * i as usize], ticks[2 * i as usize + 1]);
            first = first.min(b);
            final_ = final_.max(e);
            passes[i as usize] = Some(e.saturating_sub(b) as f64 * ns_per_tick * 1e-6);
        }
        Ok(GpuTimings {
            source: TimingSource::Timestamps,
            passes,
            total_ms: final_.saturating_sub(first) as f64 * ns_per_tick * 1e-6,
        })
    }
}

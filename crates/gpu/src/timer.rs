//! GPU timing of passes with timestamp queries, falling back to wall clock
//! where the adapter lacks `TIMESTAMP_QUERY` or its timestamps cannot be
//! trusted.
//!
//! ```ignore
//! let timer = GpuTimer::new(&ctx, 4);
//! let mut enc = ctx.device.create_command_encoder(&Default::default());
//! timer.compute_pass(&mut enc, Some("trace"), 0, |pass| {
//!     // pass.set_pipeline(..); pass.dispatch_workgroups(..);
//! });
//! timer.resolve(&mut enc);
//! ctx.queue.submit([enc.finish()]);
//! let t = timer.read(&ctx)?; // t.passes[0]: Some(ms) with timestamps
//! ```
//!
//! A timer is reusable: `read` clears it for the next frame.
//!
//! # llvmpipe (lavapipe)
//!
//! Once any render pass has run on a lavapipe device, llvmpipe no longer
//! takes a timestamp when the command executes: it bins it into the
//! rasterizer's current scene (every tile of the framebuffer last bound,
//! which stays bound after the render pass), and the scene only runs at the
//! next flush. Compute dispatches run synchronously and do not flush, so the
//! beginning-of-pass timestamp of a compute pass is taken only after its
//! dispatches have finished: a 75 ms pass reads 0.1 ms. (Before any render
//! pass no framebuffer is bound and the timestamp is taken at once, so the
//! times are right; render passes timed through their descriptor measured
//! right too, their begin timestamp being flushed around the binding of their
//! framebuffer.) Every timestamp write
//! flushes what was recorded before it, so [`GpuTimer::compute_pass`] and
//! [`GpuTimer::render_pass`] work around it: the begin timestamp is written by
//! an empty pass just before the timed one, whose own beginning-of-pass write
//! (to a scratch query) flushes it, and an empty pass just after flushes the
//! end timestamp. A compute pass timed through the bare
//! [`GpuTimer::compute_pass_timestamp_writes`] cannot be worked around (the
//! timer records nothing between the pass's begin and its dispatches), so on
//! llvmpipe `read` reports [`TimingSource::WallClock`] for a use with one.
//! Through the bare [`GpuTimer::render_pass_timestamp_writes`], a render
//! pass's end timestamp is taken at the next flush: right when the next
//! command is another timed pass or the resolve, late when untimed compute
//! work comes first.
//!
//! On any adapter, timestamps spanning clearly more time than the wall clock
//! around them (a wrong timestamp period, a broken clock) are reported as
//! [`TimingSource::WallClock`] too.

use std::cell::{Cell, RefCell};
use std::time::Instant;

use crate::buffers::map_read;
use crate::context::GpuContext;
use crate::error::GpuError;

/// Where the numbers of a [`GpuTimings`] come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimingSource {
    /// Timestamps written by the GPU at pass boundaries: per-pass times.
    Timestamps,
    /// No timestamp support, or timestamps that cannot be trusted (see the
    /// module docs): CPU time from the first pass's encoding to the end of
    /// `read`'s wait. Includes submission and driver overhead; no per-pass
    /// times.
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

/// One named pass's cost and how it was measured, so a report can say per pass whether a time
/// is the GPU's own or the CPU clock around a submission. `ms` is `None` only when the pass ran
/// inside a timed submission whose timestamps could not be trusted: its time is then in that
/// submission's total, never silently 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PassTime {
    pub name: &'static str,
    pub ms: Option<f64>,
    pub source: TimingSource,
}

impl TimingSource {
    /// How a report names it.
    pub fn label(self) -> &'static str {
        match self {
            TimingSource::Timestamps => "timestamp queries",
            TimingSource::WallClock => "wall clock",
        }
    }
}

/// Submits `encoder` and waits, timed by the CPU clock: the cost of a small pass that runs
/// once (no timestamp plumbing, and on llvmpipe the only clock that sees compute work whole).
pub fn time_submission(
    ctx: &GpuContext,
    name: &'static str,
    encoder: wgpu::CommandEncoder,
) -> Result<PassTime, GpuError> {
    let t = Instant::now();
    ctx.submit_and_wait(encoder)?;
    Ok(PassTime { name, ms: Some(t.elapsed().as_secs_f64() * 1e3), source: TimingSource::WallClock })
}

/// Queries per pass: begin, end, and a scratch query written only to make
/// llvmpipe flush (see the module docs).
const QUERIES_PER_PASS: u32 = 3;

struct Queries {
    /// `QUERIES_PER_PASS` queries per pass: the scratch one of a pass sits next
    /// to its own begin and end, because wgpu resets the whole range between a
    /// pass's two write indices.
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
    /// The adapter defers timestamps (llvmpipe, see the module docs): time
    /// passes with guard passes around them.
    deferred_timestamps: bool,
    /// Per pass: a compute pass timed through the bare
    /// `compute_pass_timestamp_writes` on an adapter that defers timestamps,
    /// so not to be trusted.
    unguarded: Vec<Cell<bool>>,
}

/// Whether `info` is llvmpipe (lavapipe), whose timestamps are deferred to its
/// rasterizer's scenes (see the module docs).
fn defers_timestamps(info: &crate::context::AdapterSummary) -> bool {
    let llvmpipe = |s: &str| s.to_ascii_lowercase().contains("llvmpipe");
    llvmpipe(&info.name) || llvmpipe(&info.driver)
}

/// Timestamps spanning more than this many times the wall clock around them
/// (plus [`WALL_SLACK_MS`]) are not believed.
const MAX_SPAN_PER_WALL: f64 = 1.5;
const WALL_SLACK_MS: f64 = 1.0;

const SLOT: u64 = wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT;

impl GpuTimer {
    pub fn new(ctx: &GpuContext, max_passes: u32) -> Self {
        let capacity = max_passes.max(1);
        let queries = ctx.has_timestamps().then(|| Queries {
            set: ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: QUERIES_PER_PASS * capacity,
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
            deferred_timestamps: defers_timestamps(&ctx.info),
            unguarded: (0..capacity).map(|_| Cell::new(false)).collect(),
        }
    }

    /// The source `read` reports when all goes well: [`TimingSource::Timestamps`]
    /// where the device has timestamp queries. `read` may still report
    /// [`TimingSource::WallClock`] for a use whose timestamps cannot be
    /// trusted (see the module docs); look at [`GpuTimings::source`].
    pub fn source(&self) -> TimingSource {
        if self.queries.is_some() { TimingSource::Timestamps } else { TimingSource::WallClock }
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
        self.unguarded[pass as usize].set(false);
        self.queries.as_ref().map(|q| {
            let b = QUERIES_PER_PASS * pass;
            (&q.set, b, b + 1)
        })
    }

    /// [`GpuTimer::mark`] for the bare `compute_pass_timestamp_writes`: on an
    /// adapter that defers timestamps these cannot be trusted.
    fn mark_unguarded(&self, pass: u32) -> Option<(&wgpu::QuerySet, u32, u32)> {
        let m = self.mark(pass);
        if m.is_some() && self.deferred_timestamps {
            self.unguarded[pass as usize].set(true);
        }
        m
    }

    /// Where guard passes are needed: the query set and the scratch query of
    /// `pass` (marks `pass` as used either way).
    fn guarded(&self, pass: u32) -> Option<(&wgpu::QuerySet, u32, u32, u32)> {
        let (set, b, e) = self.mark(pass)?;
        self.deferred_timestamps.then_some((set, b, e, e + 1))
    }

    /// An empty compute pass writing timestamp `write` at its beginning: on
    /// llvmpipe this flushes the timestamps recorded before it (and records
    /// `write`, flushed by the next timestamp write or the resolve).
    fn guard_pass(encoder: &mut wgpu::CommandEncoder, set: &wgpu::QuerySet, write: u32) {
        drop(encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("timestamp guard"),
            timestamp_writes: Some(wgpu::ComputePassTimestampWrites {
                query_set: set,
                beginning_of_pass_write_index: Some(write),
                end_of_pass_write_index: None,
            }),
        }));
    }

    /// Records compute pass number `pass` on `encoder`, timed, with `record`
    /// filling it in. The way to time a compute pass: unlike passing
    /// [`GpuTimer::compute_pass_timestamp_writes`] to the descriptor, this
    /// works around llvmpipe's deferred timestamps (see the module docs).
    /// Panics if `pass >= capacity()` (a programming error).
    pub fn compute_pass<R>(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        label: Option<&str>,
        pass: u32,
        record: impl FnOnce(&mut wgpu::ComputePass<'_>) -> R,
    ) -> R {
        let Some((set, b, e, scratch)) = self.guarded(pass) else {
            let mut p = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label,
                timestamp_writes: self.compute_pass_timestamp_writes(pass),
            });
            return record(&mut p);
        };
        Self::guard_pass(encoder, set, b);
        let r = {
            let mut p = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label,
                timestamp_writes: Some(wgpu::ComputePassTimestampWrites {
                    query_set: set,
                    beginning_of_pass_write_index: Some(scratch),
                    end_of_pass_write_index: Some(e),
                }),
            });
            record(&mut p)
        };
        Self::guard_pass(encoder, set, scratch);
        r
    }

    /// Records render pass number `pass` on `encoder` as `desc` describes it
    /// (whose `timestamp_writes` must be `None`: the timer adds its own),
    /// timed, with `record` filling it in. Works around llvmpipe's deferred
    /// timestamps like [`GpuTimer::compute_pass`].
    /// Panics if `pass >= capacity()` or `desc` has timestamp writes.
    pub fn render_pass<R>(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        desc: &wgpu::RenderPassDescriptor<'_>,
        pass: u32,
        record: impl FnOnce(&mut wgpu::RenderPass<'_>) -> R,
    ) -> R {
        assert!(
            desc.timestamp_writes.is_none(),
            "GpuTimer::render_pass: the descriptor already has timestamp writes"
        );
        let mut desc = desc.clone();
        let Some((set, b, e, scratch)) = self.guarded(pass) else {
            desc.timestamp_writes = self.render_pass_timestamp_writes(pass);
            let mut p = encoder.begin_render_pass(&desc);
            return record(&mut p);
        };
        Self::guard_pass(encoder, set, b);
        desc.timestamp_writes = Some(wgpu::RenderPassTimestampWrites {
            query_set: set,
            beginning_of_pass_write_index: Some(scratch),
            end_of_pass_write_index: Some(e),
        });
        let r = {
            let mut p = encoder.begin_render_pass(&desc);
            record(&mut p)
        };
        Self::guard_pass(encoder, set, scratch);
        r
    }

    /// Timestamp writes for compute pass number `pass`; `None` without
    /// timestamp support (pass `None` on to the descriptor as is).
    /// Prefer [`GpuTimer::compute_pass`]: on llvmpipe, times taken this way
    /// are reported as [`TimingSource::WallClock`] (see the module docs).
    /// Panics if `pass >= capacity()` (a programming error).
    pub fn compute_pass_timestamp_writes(&self, pass: u32) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        self.mark_unguarded(pass).map(|(query_set, b, e)| wgpu::ComputePassTimestampWrites {
            query_set,
            beginning_of_pass_write_index: Some(b),
            end_of_pass_write_index: Some(e),
        })
    }

    /// Timestamp writes for render pass number `pass`. Prefer
    /// [`GpuTimer::render_pass`]: on llvmpipe the end timestamp of a pass timed
    /// this way is taken late when untimed compute work follows it before the
    /// next timed pass or the resolve (see the module docs).
    pub fn render_pass_timestamp_writes(&self, pass: u32) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        self.mark(pass).map(|(query_set, b, e)| wgpu::RenderPassTimestampWrites {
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
                let b = QUERIES_PER_PASS * i;
                encoder.resolve_query_set(&q.set, b..b + 2, &q.resolve, SLOT * i as u64);
                encoder.copy_buffer_to_buffer(&q.resolve, SLOT * i as u64, &q.readback, 16 * i as u64, 16);
                resolved.push(i);
            }
        }
    }

    /// Waits for the GPU, returns the times and clears the timer for reuse.
    pub fn read(&self, ctx: &GpuContext) -> Result<GpuTimings, GpuError> {
        let result = self.read_inner(ctx);
        for u in self.used.iter().chain(&self.unguarded) {
            u.set(false);
        }
        self.resolved.borrow_mut().clear();
        self.started.set(None);
        result
    }

    /// Milliseconds since the first pass was marked (0 if none was).
    fn wall_ms(&self) -> f64 {
        self.started.get().map_or(0.0, |t| t.elapsed().as_secs_f64() * 1e3)
    }

    fn wall_clock(&self, ctx: &GpuContext) -> Result<GpuTimings, GpuError> {
        ctx.wait()?;
        Ok(GpuTimings { source: TimingSource::WallClock, passes: Vec::new(), total_ms: self.wall_ms() })
    }

    fn read_inner(&self, ctx: &GpuContext) -> Result<GpuTimings, GpuError> {
        let Some(q) = &self.queries else {
            return self.wall_clock(ctx);
        };
        let resolved = self.resolved.borrow();
        let unresolved: Vec<u32> =
            (0..self.capacity).filter(|&i| self.used[i as usize].get() && !resolved.contains(&i)).collect();
        if !unresolved.is_empty() {
            return Err(GpuError::Readback(format!(
                "GpuTimer: passes {unresolved:?} wrote timestamps but resolve() was not called before submit"
            )));
        }
        let Some(&last) = resolved.iter().max() else {
            return Ok(GpuTimings { source: TimingSource::Timestamps, passes: Vec::new(), total_ms: 0.0 });
        };
        if let Some(pass) = self.unguarded.iter().position(Cell::get) {
            static ONCE: std::sync::Once = std::sync::Once::new();
            ONCE.call_once(|| {
                log::info!(
                    "GpuTimer: compute pass {pass} was timed through compute_pass_timestamp_writes \
                     on llvmpipe, whose begin timestamp can be taken after the pass; reporting \
                     wall-clock time instead (time compute passes with GpuTimer::compute_pass)"
                )
            });
            return self.wall_clock(ctx);
        }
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
        let total_ms = final_.saturating_sub(first) as f64 * ns_per_tick * 1e-6;
        // All timed work ran between the first pass's encoding and now.
        let wall_ms = self.wall_ms();
        if !total_ms.is_finite() || total_ms > MAX_SPAN_PER_WALL * wall_ms + WALL_SLACK_MS {
            log::warn!(
                "GpuTimer: timestamps span {total_ms:.3} ms but only {wall_ms:.3} ms passed \
                 (timestamp period {ns_per_tick} ns); reporting wall-clock time instead"
            );
            return Ok(GpuTimings { source: TimingSource::WallClock, passes: Vec::new(), total_ms: wall_ms });
        }
        Ok(GpuTimings { source: TimingSource::Timestamps, passes, total_ms })
    }
}

//! Running a build's passes under one clock (ARCHITECTURE.md § 3, "Timing"): each pass is a
//! [`Pass`] with a name, and [`run`] records them in order, each in its timing [`Span`]. On a
//! GPU ([`PassTiming::Timestamps`], or `Auto` on a hardware adapter) they go into one encoder,
//! submitted once, with a timestamp slot per pass; on a CPU adapter (`Auto` on lavapipe) or with
//! [`PassTiming::WallClock`] each pass is submitted and waited for on its own and timed by the
//! wall clock. Consecutive passes of one name (the mip levels) share one [`PassTime`].

use gpu::timer::{GpuTimer, PassTime, TimingSource};
use gpu::{GpuContext, GpuError};

use crate::build::PassTiming;

/// One pass of a build: what it is called in [`crate::build::Guide::timings`] and how it is
/// recorded.
pub trait Pass {
    fn name(&self) -> &'static str;
    /// Records the pass into `encoder`, its GPU pass opened with `span`'s timestamp writes.
    fn encode(&self, encoder: &mut wgpu::CommandEncoder, span: Span<'_>);
}

/// A pass's timing slot: the timestamp writes of slot `slot` of the build's timer, or none
/// when the wall clock times the pass.
#[derive(Clone, Copy)]
pub struct Span<'t> {
    timer: Option<&'t GpuTimer>,
    slot: u32,
}

impl<'t> Span<'t> {
    /// No timestamps: a pass submitted and timed on its own.
    pub fn none() -> Span<'static> {
        Span { timer: None, slot: 0 }
    }

    pub fn compute(&self) -> Option<wgpu::ComputePassTimestampWrites<'t>> {
        self.timer.and_then(|t| t.compute_pass_timestamp_writes(self.slot))
    }

    pub fn render(&self) -> Option<wgpu::RenderPassTimestampWrites<'t>> {
        self.timer.and_then(|t| t.render_pass_timestamp_writes(self.slot))
    }

    /// Opens the compute pass `name` in this span.
    pub fn begin_compute<'e>(
        &self,
        encoder: &'e mut wgpu::CommandEncoder,
        name: &str,
    ) -> wgpu::ComputePass<'e> {
        encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(name),
            timestamp_writes: self.compute(),
        })
    }
}

/// What [`run`] measured.
pub struct Timed {
    /// One entry per pass name, in order.
    pub timings: Vec<PassTime>,
    pub source: TimingSource,
    /// First pass start to last pass end (timestamps), or the wall clock of all submissions.
    pub total_ms: f64,
}

/// Whether `timing` means one wall-clock-timed submission per pass on this device.
pub fn wall_clock(ctx: &GpuContext, timing: PassTiming) -> bool {
    match timing {
        PassTiming::Auto => ctx.info.is_software() || !ctx.has_timestamps(),
        PassTiming::Timestamps => !ctx.has_timestamps(),
        PassTiming::WallClock => true,
    }
}

/// Records, submits and times `passes` in order (waits for the GPU).
pub fn run(ctx: &GpuContext, passes: &[&dyn Pass], timing: PassTiming) -> Result<Timed, GpuError> {
    let (per_pass, source, total_ms) =
        if wall_clock(ctx, timing) { run_wall_clock(ctx, passes)? } else { run_timestamps(ctx, passes)? };
    let mut timings: Vec<PassTime> = Vec::new();
    for (pass, ms) in passes.iter().zip(per_pass) {
        let name = pass.name();
        match timings.last_mut() {
            Some(last) if last.name == name => last.ms = last.ms.zip(ms).map(|(a, b)| a + b),
            _ => timings.push(PassTime { name, ms, source }),
        }
    }
    Ok(Timed { timings, source, total_ms })
}

type PerPass = (Vec<Option<f64>>, TimingSource, f64);

/// One submission per pass, each waited for: wall-clock times that include the work however
/// the driver schedules it (see [`PassTiming`]).
fn run_wall_clock(ctx: &GpuContext, passes: &[&dyn Pass]) -> Result<PerPass, GpuError> {
    let start = std::time::Instant::now();
    let mut per_pass = Vec::with_capacity(passes.len());
    for pass in passes {
        let mut enc =
            ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(pass.name()) });
        ctx.with_validation(|| pass.encode(&mut enc, Span { timer: None, slot: 0 }))?;
        let t = std::time::Instant::now();
        ctx.submit_and_wait(enc)?;
        per_pass.push(Some(t.elapsed().as_secs_f64() * 1e3));
    }
    Ok((per_pass, TimingSource::WallClock, start.elapsed().as_secs_f64() * 1e3))
}

/// One submission, a timestamp slot per pass. Timestamps the timer did not trust leave every
/// pass `None`: the submission's wall-clock total still counts them.
fn run_timestamps(ctx: &GpuContext, passes: &[&dyn Pass]) -> Result<PerPass, GpuError> {
    let timer = GpuTimer::new(ctx, passes.len() as u32);
    let mut enc = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("guide") });
    ctx.with_validation(|| {
        for (i, pass) in passes.iter().enumerate() {
            pass.encode(&mut enc, Span { timer: Some(&timer), slot: i as u32 });
        }
        timer.resolve(&mut enc);
    })?;
    ctx.submit_and_wait(enc)?;
    let t = timer.read(ctx)?;
    let per_pass = (0..passes.len()).map(|i| t.pass_ms(i as u32)).collect();
    Ok((per_pass, t.source, t.total_ms))
}

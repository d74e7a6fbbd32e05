//! GPU buffers both ways: upload (storage and uniform buffers made from `bytemuck` data, or
//! zeroed, after checking the adapter's limits) and blocking readback (for tests, reports and
//! the guide's pictures). [`read_buffer`], [`storage_buffer`], [`storage_buffer_zeroed`] and
//! [`uniform_buffer`] are re-exported at the crate root.

use std::ops::{Bound, RangeBounds};
use std::sync::mpsc;

use bytemuck::Pod;
use wgpu::util::DeviceExt;

use crate::context::GpuContext;
use crate::error::GpuError;

/// Usages of the buffers made here: bindable as storage, and copyable both
/// ways so they can be cleared, refilled and read back.
pub const STORAGE_USAGE: wgpu::BufferUsages =
    wgpu::BufferUsages::STORAGE.union(wgpu::BufferUsages::COPY_SRC).union(wgpu::BufferUsages::COPY_DST);

/// A storage buffer holding `data`, after checking the adapter's limits.
/// Empty data gives a 4-byte zeroed buffer, since a zero-sized binding is
/// invalid (shaders must not rely on `arrayLength` for empty inputs).
pub fn storage_buffer<T: Pod>(ctx: &GpuContext, label: &str, data: &[T]) -> Result<wgpu::Buffer, GpuError> {
    let bytes: &[u8] = bytemuck::cast_slice(data);
    if bytes.is_empty() {
        return storage_buffer_zeroed(ctx, label, 4);
    }
    ctx.check_buffer_size(label, bytes.len() as u64)?;
    ctx.with_validation(|| {
        ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytes,
            usage: STORAGE_USAGE,
        })
    })
}

/// A zero-initialised storage buffer of `bytes` bytes (rounded up to a
/// multiple of 4, at least 4), after checking the adapter's limits.
pub fn storage_buffer_zeroed(ctx: &GpuContext, label: &str, bytes: u64) -> Result<wgpu::Buffer, GpuError> {
    let size = bytes.max(4).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT);
    ctx.check_buffer_size(label, size)?;
    ctx.with_validation(|| {
        ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: STORAGE_USAGE,
            mapped_at_creation: false,
        })
    })
}

/// A uniform buffer holding `value` (also `COPY_DST`, to be rewritten with
/// `queue.write_buffer`).
pub fn uniform_buffer<T: Pod>(ctx: &GpuContext, label: &str, value: &T) -> wgpu::Buffer {
    ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::bytes_of(value),
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
    })
}

/// Reads `range` (bytes; `..` for all) of `buffer` back to the CPU as `T`s,
/// blocking until all previously submitted work is done. The buffer needs
/// `COPY_SRC` usage. The range's start must be a multiple of 4 and its length
/// a multiple of `size_of::<T>()`.
pub fn read_buffer<T: Pod>(
    ctx: &GpuContext,
    buffer: &wgpu::Buffer,
    range: impl RangeBounds<u64>,
) -> Result<Vec<T>, GpuError> {
    let start = match range.start_bound() {
        Bound::Included(&s) => s,
        Bound::Excluded(&s) => s + 1,
        Bound::Unbounded => 0,
    };
    let end = match range.end_bound() {
        Bound::Included(&e) => e + 1,
        Bound::Excluded(&e) => e,
        Bound::Unbounded => buffer.size(),
    };
    let elem = std::mem::size_of::<T>() as u64;
    if start > end || end > buffer.size() {
        return Err(GpuError::Readback(format!(
            "range {start}..{end} is outside the buffer's {} bytes",
            buffer.size()
        )));
    }
    if start % wgpu::COPY_BUFFER_ALIGNMENT != 0 {
        return Err(GpuError::Readback(format!(
            "range start {start} is not a multiple of {}",
            wgpu::COPY_BUFFER_ALIGNMENT
        )));
    }
    let len = end - start;
    if elem == 0 || len % elem != 0 {
        return Err(GpuError::Readback(format!(
            "{len} bytes is not a whole number of {}-byte elements",
            elem
        )));
    }
    if len == 0 {
        return Ok(Vec::new());
    }
    // Copies must be whole 4-byte words; read a little more and cut.
    let padded = len.next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT);
    if start + padded > buffer.size() {
        return Err(GpuError::Readback(format!(
            "range {start}..{end} cannot be padded to whole words inside the buffer's {} bytes",
            buffer.size()
        )));
    }
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback staging"),
        size: padded,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder =
        ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("readback") });
    encoder.copy_buffer_to_buffer(buffer, start, &staging, 0, padded);
    ctx.with_validation(|| ctx.queue.submit([encoder.finish()]))?;
    let mut bytes = map_read(ctx, &staging, 0..padded)?;
    bytes.truncate(len as usize);
    Ok(bytemuck::pod_collect_to_vec(&bytes))
}

/// How long [`map_read`] waits for its map callback after the device is idle.
const MAP_CALLBACK_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(30);

/// Maps `range` of a `MAP_READ` buffer, waits, copies the bytes out and
/// unmaps. Reports uncaptured errors raised by the work waited for.
pub(crate) fn map_read(
    ctx: &GpuContext,
    buffer: &wgpu::Buffer,
    range: std::ops::Range<u64>,
) -> Result<Vec<u8>, GpuError> {
    let (tx, rx) = mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, range.clone(), move |r| {
        let _ = tx.send(r);
    });
    ctx.wait()?;
    // Another thread polling the same device may have taken the callback and
    // be about to run it: give it time (and keep polling) before giving up.
    let deadline = std::time::Instant::now() + MAP_CALLBACK_TIMEOUT;
    let result = loop {
        match rx.recv_timeout(std::time::Duration::from_millis(1)) {
            Ok(r) => break r,
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(GpuError::Readback("the map callback was dropped without running".into()));
            }
            Err(mpsc::RecvTimeoutError::Timeout) if std::time::Instant::now() < deadline => {
                ctx.wait()?;
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                return Err(GpuError::Readback(format!(
                    "the map callback did not run within {MAP_CALLBACK_TIMEOUT:?} of waiting \
                     for the device"
                )));
            }
        }
    };
    result.map_err(|e| GpuError::Readback(e.to_string()))?;
    let bytes = {
        let view = buffer.get_mapped_range(range).map_err(|e| GpuError::Readback(e.to_string()))?;
        view.to_vec()
    };
    buffer.unmap();
    Ok(bytes)
}

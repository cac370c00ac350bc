//! GPU pass timing with timestamp queries, where the adapter has them.

use super::Gpu;

/// Time of one named pass (or group of dispatches), in milliseconds.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PassTiming {
    pub name: String,
    pub gpu_ms: f64,
}

/// Collects begin/end timestamps for named compute passes within one or more submissions.
/// Without `TIMESTAMP_QUERY` it records nothing and `results` returns an empty list, so callers
/// fall back to wall-clock time.
pub struct Timer {
    query_set: Option<wgpu::QuerySet>,
    resolve: Option<wgpu::Buffer>,
    readback: Option<wgpu::Buffer>,
    capacity: u32,
    names: Vec<String>,
    period_ns: f64,
}

impl Timer {
    /// A timer for up to `max_passes` passes.
    pub fn new(gpu: &Gpu, max_passes: u32) -> Self {
        let capacity = max_passes * 2;
        if !gpu.has_timestamps() || capacity == 0 {
            return Self {
                query_set: None,
                resolve: None,
                readback: None,
                capacity: 0,
                names: Vec::new(),
                period_ns: 1.0,
            };
        }
        let query_set = gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("pass timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: capacity,
        });
        let size = capacity as u64 * 8;
        let resolve = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("timestamp resolve"),
            size,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("timestamp readback"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            query_set: Some(query_set),
            resolve: Some(resolve),
            readback: Some(readback),
            capacity,
            names: Vec::new(),
            period_ns: gpu.queue.get_timestamp_period() as f64,
        }
    }

    pub fn enabled(&self) -> bool {
        self.query_set.is_some()
    }

    /// Forget the passes recorded so far (start of a new frame).
    pub fn reset(&mut self) {
        self.names.clear();
    }

    /// Timestamp writes for a compute pass named `name`, or `None` when timing is off or full.
    pub fn pass_writes(&mut self, name: &str) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        let query_set = self.query_set.as_ref()?;
        let index = self.names.len() as u32 * 2;
        if index + 2 > self.capacity {
            return None;
        }
        self.names.push(name.to_string());
        Some(wgpu::ComputePassTimestampWrites {
            query_set,
            beginning_of_pass_write_index: Some(index),
            end_of_pass_write_index: Some(index + 1),
        })
    }

    /// Records the resolve of all timestamps so far into `encoder` (call once, at the end).
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        if let (Some(qs), Some(resolve), Some(readback)) =
            (&self.query_set, &self.resolve, &self.readback)
        {
            let n = self.names.len() as u32 * 2;
            if n == 0 {
                return;
            }
            encoder.resolve_query_set(qs, 0..n, resolve, 0);
            encoder.copy_buffer_to_buffer(resolve, 0, readback, 0, n as u64 * 8);
        }
    }

    /// Reads the resolved timestamps back (after the submission that resolved them). Passes with
    /// the same name are summed, in first-seen order.
    pub fn results(&self, gpu: &Gpu) -> Vec<PassTiming> {
        let Some(readback) = &self.readback else {
            return Vec::new();
        };
        if self.names.is_empty() {
            return Vec::new();
        }
        let ticks: Vec<u64> = match gpu.map_read(readback) {
            Ok(t) => t,
            Err(e) => {
                log::warn!("timestamp readback failed: {e}");
                return Vec::new();
            }
        };
        let mut out: Vec<PassTiming> = Vec::new();
        for (i, name) in self.names.iter().enumerate() {
            let (b, e) = (ticks[2 * i], ticks[2 * i + 1]);
            let ms = e.saturating_sub(b) as f64 * self.period_ns / 1e6;
            match out.iter_mut().find(|p| &p.name == name) {
                Some(p) => p.gpu_ms += ms,
                None => out.push(PassTiming {
                    name: name.clone(),
                    gpu_ms: ms,
                }),
            }
        }
        out
    }
}

/// Begins a compute pass named `name`, timed when a timer is given.
pub fn timed_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    name: &str,
    timer: Option<&mut Timer>,
) -> wgpu::ComputePass<'e> {
    encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some(name),
        timestamp_writes: timer.and_then(|t| t.pass_writes(name)),
    })
}

//! The renderer: owns (or borrows) a device, creates each pipeline once on first use, and lays
//! out the pipelines as flat lists of named passes.

use std::any::{Any, TypeId};
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, OnceLock};

use crate::error::{Error, Result};
use crate::gpu::{Gpu, GpuOptions};
use crate::passes::pyramid::{level_sizes, PyramidDown};

/// A level of a pyramid read back to the host.
#[derive(Clone, Debug, PartialEq)]
pub struct HostLevel {
    pub width: u32,
    pub height: u32,
    pub data: Vec<f32>,
}

/// The entry point of the library: a GPU device plus closeup's pipelines.
///
/// ```no_run
/// let renderer = closeup::Renderer::new(&closeup::GpuOptions::default())?;
/// println!("rendering on {}", renderer.gpu().info.name);
/// # Ok::<(), closeup::Error>(())
/// ```
pub struct Renderer {
    gpu: Gpu,
    pyramid_down: OnceLock<PyramidDown>,
    /// Pipeline sets of the pass modules, created on first use and kept for the renderer's life.
    pass_sets: Mutex<BTreeMap<TypeId, Arc<dyn Any + Send + Sync>>>,
}

/// A group of pipelines (and their per-size resource pools) that a pass module creates once.
pub trait PassSet: Any + Send + Sync + Sized {
    fn create(gpu: &Gpu) -> std::result::Result<Self, crate::gpu::GpuError>;
}

impl Renderer {
    /// Opens its own headless device (see [`Gpu::new`] for how the adapter is chosen).
    pub fn new(options: &GpuOptions) -> Result<Self> {
        Ok(Self::with_gpu(Gpu::new(options)?))
    }

    /// Renders with an application's existing device and queue.
    pub fn from_device(device: wgpu::Device, queue: wgpu::Queue, info: wgpu::AdapterInfo) -> Self {
        Self::with_gpu(Gpu::from_device(device, queue, info))
    }

    fn with_gpu(gpu: Gpu) -> Self {
        Self {
            gpu,
            pyramid_down: OnceLock::new(),
            pass_sets: Mutex::new(BTreeMap::new()),
        }
    }

    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// The pass set `T`, created on first use (pipelines compile once per renderer).
    pub fn pass_set<T: PassSet>(&self) -> Result<Arc<T>> {
        let mut sets = self.pass_sets.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(set) = sets.get(&TypeId::of::<T>()) {
            return Ok(Arc::clone(set)
                .downcast::<T>()
                .expect("pass sets are keyed by their type"));
        }
        let set = Arc::new(T::create(&self.gpu)?);
        sets.insert(TypeId::of::<T>(), set.clone());
        Ok(set)
    }

    /// The shared pyramid step.
    pub fn pyramid_down(&self) -> Result<&PyramidDown> {
        self.pipeline(&self.pyramid_down, PyramidDown::new)
    }

    fn pipeline<'a, T>(
        &'a self,
        cell: &'a OnceLock<T>,
        make: impl FnOnce(&Gpu) -> std::result::Result<T, crate::gpu::GpuError>,
    ) -> Result<&'a T> {
        if let Some(p) = cell.get() {
            return Ok(p);
        }
        let p = make(&self.gpu)?;
        Ok(cell.get_or_init(|| p))
    }

    /// Builds a Gaussian pyramid of a scalar image on the GPU and reads every level back.
    /// Levels halve while the short side stays ≥ `min_side`, at most `max_levels` levels.
    pub fn gaussian_pyramid(
        &self,
        data: &[f32],
        width: u32,
        height: u32,
        min_side: u32,
        max_levels: u32,
    ) -> Result<Vec<HostLevel>> {
        if data.len() != width as usize * height as usize || width == 0 || height == 0 {
            return Err(Error::Invalid(format!(
                "pyramid input of {} values does not match {width}x{height}",
                data.len()
            )));
        }
        self.gpu.check_size(width, height, 4)?;
        let pass = self.pipeline(&self.pyramid_down, PyramidDown::new)?;
        let sizes = level_sizes(width, height, min_side, max_levels);
        let pyramid = pass.allocate(&self.gpu, "pyramid", &sizes);
        self.gpu
            .queue
            .write_buffer(&pyramid.levels[0].buffer, 0, bytemuck::cast_slice(data));
        let mut encoder = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("gaussian pyramid"),
            });
        {
            let mut cpass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("pyramid_down"),
                timestamp_writes: None,
            });
            pass.record(&mut cpass, &pyramid);
        }
        self.gpu.queue.submit([encoder.finish()]);
        pyramid
            .levels
            .iter()
            .map(|level| {
                let mut data: Vec<f32> = self.gpu.read_buffer(&level.buffer)?;
                data.truncate(level.extent.width as usize * level.extent.height as usize);
                Ok(HostLevel {
                    width: level.extent.width,
                    height: level.extent.height,
                    data,
                })
            })
            .collect()
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        self.gpu.save_pipeline_cache();
    }
}

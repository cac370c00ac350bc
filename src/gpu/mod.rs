//! The only module that talks to wgpu directly: headless device set-up, WGSL loading with a tiny
//! `#import`, pipeline creation (with an on-disk pipeline cache where the adapter has one),
//! buffers, readback and GPU timing.

pub mod shaders;
pub mod timing;

use std::borrow::Cow;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use bytemuck::Pod;
use wgpu::util::DeviceExt;

pub use timing::{PassTiming, Timer};

/// Errors from device set-up and GPU work.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no GPU adapter found: install a Vulkan driver, e.g. Mesa lavapipe \
         (`apt-get install mesa-vulkan-drivers` on Debian/Ubuntu)"
    )]
    NoAdapter,
    #[error("no adapter matches '{wanted}'; available: {available}")]
    AdapterNotFound { wanted: String, available: String },
    #[error("cannot open the GPU device on '{adapter}': {reason}")]
    RequestDevice { adapter: String, reason: String },
    #[error("shader '{name}': {reason}")]
    Shader { name: String, reason: String },
    #[error("GPU readback failed: {0}")]
    Readback(String),
    #[error("{width}x{height} is larger than this GPU allows ({reason})")]
    TooLarge {
        width: u32,
        height: u32,
        reason: String,
    },
    #[error("GPU error: {0}")]
    Device(String),
}

/// How to choose the adapter.
#[derive(Clone, Debug, Default)]
pub struct GpuOptions {
    /// Case-insensitive substring of the adapter name; falls back to `CLOSEUP_ADAPTER`.
    pub adapter: Option<String>,
    /// Persist compiled pipelines between runs where the adapter supports it.
    pub pipeline_cache: bool,
    /// Caps the storage binding limit and the buffer size limit below the adapter's: the tests
    /// play an adapter with small limits this way, to check that no pass binds or allocates
    /// more than its size check allows.
    pub max_buffer_bytes: Option<u64>,
}

/// What we report about the adapter (`closeup info`).
#[derive(Clone, Debug, serde::Serialize)]
pub struct AdapterReport {
    pub name: String,
    pub backend: String,
    pub device_type: String,
    pub driver: String,
    pub driver_info: String,
    pub vendor: u32,
    pub device: u32,
    pub timestamp_queries: bool,
    pub pipeline_cache: bool,
    pub subgroups: bool,
    pub max_texture_dimension_2d: u32,
    pub max_storage_buffer_binding_size: u64,
    pub max_buffer_size: u64,
    pub max_compute_workgroup_size_x: u32,
    pub max_compute_invocations_per_workgroup: u32,
    pub max_compute_workgroups_per_dimension: u32,
    pub max_storage_buffers_per_shader_stage: u32,
    pub max_compute_workgroup_storage_size: u32,
}

/// A device and queue plus what the renderer needs to know about them.
pub struct Gpu {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub limits: wgpu::Limits,
    pub features: wgpu::Features,
    cache: Option<(wgpu::PipelineCache, PathBuf)>,
    /// The first uncaptured GPU error since the last check: a validation error must fail the
    /// operation that caused it, not leave garbage in an output that is then written.
    uncaptured: Arc<Mutex<Option<String>>>,
}

fn device_type_rank(t: wgpu::DeviceType) -> u32 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    }
}

impl Gpu {
    /// Opens a headless device: the adapter named by `options.adapter` or `CLOSEUP_ADAPTER`, else
    /// the best hardware adapter, else a software one such as lavapipe.
    pub fn new(options: &GpuOptions) -> Result<Self, GpuError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        if std::env::var_os("WGPU_BACKEND").is_none() {
            desc.backends = wgpu::Backends::PRIMARY;
        }
        let instance = wgpu::Instance::new(desc);
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        if adapters.is_empty() {
            return Err(GpuError::NoAdapter);
        }
        let wanted = options
            .adapter
            .clone()
            .or_else(|| std::env::var("CLOSEUP_ADAPTER").ok())
            .filter(|s| !s.is_empty());
        let adapter = match wanted {
            Some(wanted) => {
                let needle = wanted.to_lowercase();
                let found = adapters
                    .iter()
                    .find(|a| a.get_info().name.to_lowercase().contains(&needle));
                match found {
                    Some(a) => a.clone(),
                    None => {
                        let available = adapters
                            .iter()
                            .map(|a| {
                                let i = a.get_info();
                                format!("'{}' ({:?})", i.name, i.backend)
                            })
                            .collect::<Vec<_>>()
                            .join(", ");
                        return Err(GpuError::AdapterNotFound { wanted, available });
                    }
                }
            }
            None => adapters
                .iter()
                .min_by_key(|a| {
                    let i = a.get_info();
                    let backend_rank = match i.backend {
                        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
                        _ => 1,
                    };
                    (device_type_rank(i.device_type), backend_rank)
                })
                .cloned()
                .expect("adapters is not empty"),
        };
        let info = adapter.get_info();
        log::info!(
            "adapter: {} ({:?}, {:?}, driver {} {})",
            info.name,
            info.backend,
            info.device_type,
            info.driver,
            info.driver_info
        );

        let wanted_features = wgpu::Features::TIMESTAMP_QUERY
            | wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS
            | wgpu::Features::PIPELINE_CACHE;
        let features = adapter.features() & wanted_features;
        let mut limits = adapter.limits();
        if let Some(cap) = options.max_buffer_bytes {
            limits.max_storage_buffer_binding_size =
                limits.max_storage_buffer_binding_size.min(cap);
            limits.max_buffer_size = limits.max_buffer_size.min(cap);
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("closeup"),
            required_features: features,
            required_limits: limits.clone(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| GpuError::RequestDevice {
            adapter: info.name.clone(),
            reason: e.to_string(),
        })?;
        let mut gpu = Self::from_device(device, queue, info);
        if options.pipeline_cache {
            gpu.open_pipeline_cache();
        }
        Ok(gpu)
    }

    /// Wraps a device and queue that an application already owns (as vello does), so closeup can
    /// render into its resources.
    pub fn from_device(device: wgpu::Device, queue: wgpu::Queue, info: wgpu::AdapterInfo) -> Self {
        let limits = device.limits();
        let features = device.features();
        let uncaptured = Arc::new(Mutex::new(None));
        let sink = Arc::clone(&uncaptured);
        let handler: Arc<dyn wgpu::UncapturedErrorHandler> = Arc::new(move |e: wgpu::Error| {
            // wgpu's default handler panics; keep the first error for `check_errors` instead.
            let first_line = e.to_string().lines().next().unwrap_or("").to_string();
            log::debug!("uncaptured GPU error: {e}");
            let mut slot = sink.lock().unwrap_or_else(|p| p.into_inner());
            if slot.is_none() {
                *slot = Some(format!("{first_line} ({})", error_detail(&e)));
            }
        });
        device.on_uncaptured_error(handler);
        Self {
            device,
            queue,
            info,
            limits,
            features,
            cache: None,
            uncaptured,
        }
    }

    fn open_pipeline_cache(&mut self) {
        if !self.features.contains(wgpu::Features::PIPELINE_CACHE) {
            return;
        }
        let Some(key) = wgpu::util::pipeline_cache_key(&self.info) else {
            return;
        };
        let Some(dir) = cache_dir() else { return };
        if std::fs::create_dir_all(&dir).is_err() {
            return;
        }
        let path = dir.join(key);
        let data = std::fs::read(&path).ok();
        // SAFETY: the data was written by `get_data` of a cache for the same adapter key (or is
        // absent); `fallback: true` makes the driver discard anything it does not recognise.
        let cache = unsafe {
            self.device
                .create_pipeline_cache(&wgpu::PipelineCacheDescriptor {
                    label: Some("closeup pipeline cache"),
                    data: data.as_deref(),
                    fallback: true,
                })
        };
        self.cache = Some((cache, path));
    }

    /// Writes the pipeline cache back to disk (best effort: a cache is an optimisation only).
    pub fn save_pipeline_cache(&self) {
        if let Some((cache, path)) = &self.cache {
            if let Some(data) = cache.get_data() {
                let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
                if std::fs::write(&tmp, &data).is_ok() && std::fs::rename(&tmp, path).is_err() {
                    let _ = std::fs::remove_file(&tmp);
                }
            }
        }
    }

    /// Fails with the first GPU error reported since the last call, if any.
    pub fn check_errors(&self) -> Result<(), GpuError> {
        let mut slot = self.uncaptured.lock().unwrap_or_else(|p| p.into_inner());
        match slot.take() {
            Some(msg) => Err(GpuError::Device(msg)),
            None => Ok(()),
        }
    }

    pub fn has_timestamps(&self) -> bool {
        self.features.contains(wgpu::Features::TIMESTAMP_QUERY)
    }

    pub fn report(&self) -> AdapterReport {
        let l = &self.limits;
        AdapterReport {
            name: self.info.name.clone(),
            backend: format!("{:?}", self.info.backend),
            device_type: format!("{:?}", self.info.device_type),
            driver: self.info.driver.clone(),
            driver_info: self.info.driver_info.clone(),
            vendor: self.info.vendor,
            device: self.info.device,
            timestamp_queries: self.has_timestamps(),
            pipeline_cache: self.features.contains(wgpu::Features::PIPELINE_CACHE),
            subgroups: self.features.contains(wgpu::Features::SUBGROUP),
            max_texture_dimension_2d: l.max_texture_dimension_2d,
            max_storage_buffer_binding_size: l.max_storage_buffer_binding_size,
            max_buffer_size: l.max_buffer_size,
            max_compute_workgroup_size_x: l.max_compute_workgroup_size_x,
            max_compute_invocations_per_workgroup: l.max_compute_invocations_per_workgroup,
            max_compute_workgroups_per_dimension: l.max_compute_workgroups_per_dimension,
            max_storage_buffers_per_shader_stage: l.max_storage_buffers_per_shader_stage,
            max_compute_workgroup_storage_size: l.max_compute_workgroup_storage_size,
        }
    }

    /// Checks that an image of this size fits the device's buffer limits, given the largest
    /// per-pixel buffer the pipeline allocates (`bytes_per_pixel`).
    pub fn check_size(
        &self,
        width: u32,
        height: u32,
        bytes_per_pixel: u64,
    ) -> Result<(), GpuError> {
        let bytes = width as u64 * height as u64 * bytes_per_pixel;
        let max_binding = self.limits.max_storage_buffer_binding_size;
        if bytes > max_binding || bytes > self.limits.max_buffer_size {
            return Err(GpuError::TooLarge {
                width,
                height,
                reason: format!(
                    "a {bytes}-byte buffer exceeds the {max_binding}-byte storage binding limit"
                ),
            });
        }
        let groups = (width as u64).div_ceil(8).max((height as u64).div_ceil(8));
        if groups > self.limits.max_compute_workgroups_per_dimension as u64 {
            return Err(GpuError::TooLarge {
                width,
                height,
                reason: "too many workgroups per dimension".into(),
            });
        }
        Ok(())
    }

    /// Compiles one entry point of a shader from `shaders/` (imports resolved). Compilation
    /// errors become `GpuError::Shader` instead of wgpu's default panic.
    pub fn compute_pipeline(
        &self,
        shader: &str,
        entry: &str,
    ) -> Result<wgpu::ComputePipeline, GpuError> {
        self.specialised_pipeline(shader, entry, &[])
    }

    /// [`Gpu::compute_pipeline`] with values for the shader's pipeline-overridable constants
    /// (`override` declarations, by name). A mode fixed this way is compiled out of the
    /// pipeline: on lavapipe a branch on a uniform costs much of its body even where no
    /// invocation enters it.
    pub fn specialised_pipeline(
        &self,
        shader: &str,
        entry: &str,
        constants: &[(&str, f64)],
    ) -> Result<wgpu::ComputePipeline, GpuError> {
        let source = shaders::load(shader).map_err(|reason| GpuError::Shader {
            name: shader.into(),
            reason,
        })?;
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = self
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(shader),
                source: wgpu::ShaderSource::Wgsl(Cow::Owned(source)),
            });
        let mut label = format!("{shader}:{entry}");
        for (name, value) in constants {
            label.push_str(&format!(" {name}={value}"));
        }
        let pipeline = self
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(&label),
                layout: None,
                module: &module,
                entry_point: Some(entry),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants,
                    ..Default::default()
                },
                cache: self.cache.as_ref().map(|(c, _)| c),
            });
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Shader {
                name: label,
                reason: err.to_string(),
            });
        }
        Ok(pipeline)
    }

    /// A zero-initialised storage buffer usable as copy source and destination.
    pub fn storage_buffer(&self, label: &str, size: u64) -> wgpu::Buffer {
        self.zeroed_buffer(
            label,
            size,
            wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
        )
    }

    /// A zero-initialised buffer of indirect dispatch arguments, filled by copies.
    pub fn indirect_buffer(&self, label: &str, size: u64) -> wgpu::Buffer {
        self.zeroed_buffer(
            label,
            size,
            wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_DST,
        )
    }

    fn zeroed_buffer(&self, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size.max(16).next_multiple_of(4),
            usage,
            mapped_at_creation: false,
        })
    }

    /// A storage buffer initialised with `data`.
    pub fn storage_buffer_init<T: Pod>(&self, label: &str, data: &[T]) -> wgpu::Buffer {
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(data),
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
            })
    }

    /// A uniform buffer holding one parameter struct.
    pub fn uniform_buffer<T: Pod>(&self, label: &str, value: &T) -> wgpu::Buffer {
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::bytes_of(value),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            })
    }

    /// A bind group for group 0 of `pipeline`, binding `buffers` to bindings 0, 1, 2, …
    pub fn bind_buffers(
        &self,
        label: &str,
        pipeline: &wgpu::ComputePipeline,
        buffers: &[&wgpu::Buffer],
    ) -> wgpu::BindGroup {
        let layout = pipeline.get_bind_group_layout(0);
        let entries: Vec<wgpu::BindGroupEntry> = buffers
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout: &layout,
            entries: &entries,
        })
    }

    /// Submits one compute pass of `pipeline` with `bind` over `workgroups`, after clearing the
    /// buffers in `clear`: the whole GPU work of a one-off pass whose result is read back next.
    pub fn submit_pass(
        &self,
        label: &str,
        pipeline: &wgpu::ComputePipeline,
        bind: &wgpu::BindGroup,
        workgroups: [u32; 3],
        clear: &[&wgpu::Buffer],
    ) {
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) });
        for buffer in clear {
            encoder.clear_buffer(buffer, 0, None);
        }
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bind, &[]);
            pass.dispatch_workgroups(workgroups[0], workgroups[1], workgroups[2]);
        }
        self.queue.submit([encoder.finish()]);
    }

    /// Copies `buffer` into a mappable staging buffer, waits, and returns its contents.
    /// Used only at the end of a pipeline (and by tests), never in the middle of one.
    pub fn read_buffer<T: Pod>(&self, buffer: &wgpu::Buffer) -> Result<Vec<T>, GpuError> {
        let size = buffer.size();
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback staging"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("readback"),
            });
        encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, size);
        self.queue.submit([encoder.finish()]);
        self.map_read(&staging)
    }

    /// Maps an already-filled MAP_READ buffer, waits, and returns its contents.
    pub fn map_read<T: Pod>(&self, staging: &wgpu::Buffer) -> Result<Vec<T>, GpuError> {
        let (tx, rx) = std::sync::mpsc::channel();
        staging.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| GpuError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| GpuError::Readback(e.to_string()))?
            .map_err(|e| GpuError::Readback(e.to_string()))?;
        // Every result leaves the GPU through here: refuse it if anything before went wrong.
        self.check_errors()?;
        let data = {
            let view = staging
                .get_mapped_range(..)
                .map_err(|e| GpuError::Readback(e.to_string()))?;
            bytemuck::cast_slice::<u8, T>(&view).to_vec()
        };
        staging.unmap();
        Ok(data)
    }
}

/// The innermost cause of a wgpu error, which names the resource at fault.
fn error_detail(e: &wgpu::Error) -> String {
    let mut source: Option<&dyn std::error::Error> = std::error::Error::source(e);
    let mut last = e.to_string();
    while let Some(s) = source {
        last = s.to_string();
        source = s.source();
    }
    last.lines().next().unwrap_or("").trim().to_string()
}

fn cache_dir() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("CLOSEUP_CACHE_DIR") {
        return Some(PathBuf::from(dir));
    }
    if let Some(dir) = std::env::var_os("XDG_CACHE_HOME") {
        return Some(PathBuf::from(dir).join("closeup"));
    }
    std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache").join("closeup"))
}

/// Workgroups needed to cover `n` items with groups of `size`.
pub fn groups(n: u32, size: u32) -> u32 {
    n.div_ceil(size)
}

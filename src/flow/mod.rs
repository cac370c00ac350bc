//! Bidirectional pyramid Lucas–Kanade optical flow on the GPU (DESIGN §2.3), dense and sparse.
//!
//! Dense: Gaussian pyramids of both lumas; per level, coarse to fine, for A→B and B→A: template
//! gradients, Gaussian-windowed structure tensor (separable), `iterations` warp-and-solve steps
//! (per-pixel mismatch, separable window sum, regularised 2×2 solve), a 3×3 median, and the ×2
//! upsampling to the next level. Then a forward–backward check gives a confidence map and an
//! occlusion mask, and a confidence-weighted joint-bilateral filter guided by the image colour
//! replaces unreliable flow. Everything is recorded into one encoder and submitted once; the only
//! readback is of the results.

pub mod reference;
mod sparse;

use std::sync::Mutex;

use crate::error::{Error, Result};
use crate::gpu::{groups, Gpu, GpuError, PassTiming, Timer};
use crate::gpu_data::FlowLevelParams;
use crate::passes::pyramid::{level_sizes, Pyramid};
use crate::render::{PassSet, Renderer};
use crate::types::{FlowField, Image, Mask};

pub use sparse::{TrackStatus, TrackedPoint};

/// Smallest image side the flow accepts: below it no pyramid or window makes sense.
pub const MIN_SIDE: u32 = 16;

/// Parameters of the flow estimator.
#[derive(Clone, Debug, PartialEq)]
pub struct FlowParams {
    /// Most pyramid levels (including full resolution).
    pub levels: u32,
    /// Stop halving when the short side would drop below this.
    pub min_level_side: u32,
    /// Finest level at which LK runs (0 = full resolution). Above 0 the flow of that level is
    /// upsampled and refined only by the edge-aware filter, which is much faster.
    pub finest_level: u32,
    /// Gaussian window: taps each side and sigma, in pixels of the level.
    pub window_radius: u32,
    pub window_sigma: f32,
    /// Warp-and-solve iterations per level.
    pub iterations: u32,
    /// Added to the structure tensor's diagonal so flat regions stay put.
    pub regularisation: f32,
    /// Largest update of one iteration, in pixels of the level.
    pub max_step: f32,
    /// 3×3 median of the flow after each level.
    pub median: bool,
    /// Forward–backward error (px) at which confidence falls to 1/e and a pixel counts occluded.
    pub fb_threshold: f32,
    /// Iterations, radius and spatial sigma of the confidence-weighted joint-bilateral filter.
    pub smoothing_iterations: u32,
    pub smoothing_radius: u32,
    pub smoothing_sigma: f32,
    /// Colour distance (RGB in [0, 1]) at which the filter's weight falls to 1/√e.
    pub colour_sigma: f32,
}

impl Default for FlowParams {
    fn default() -> Self {
        Self {
            levels: 8,
            min_level_side: 16,
            finest_level: 0,
            window_radius: 4,
            window_sigma: 2.0,
            iterations: 4,
            regularisation: 1e-4,
            max_step: 2.0,
            median: true,
            fb_threshold: 1.0,
            smoothing_iterations: 3,
            smoothing_radius: 3,
            smoothing_sigma: 2.0,
            colour_sigma: 0.06,
        }
    }
}

impl FlowParams {
    pub fn validate(&self) -> Result<()> {
        let bad = |m: &str| Err(Error::Invalid(format!("flow parameters: {m}")));
        if self.levels == 0 {
            return bad("levels must be at least 1");
        }
        if self.window_radius == 0 || self.window_radius > 16 {
            return bad("window radius must be in 1..=16");
        }
        if self.smoothing_radius > 8 {
            return bad("smoothing radius must be at most 8");
        }
        let positive = [
            ("window sigma", self.window_sigma),
            ("max step", self.max_step),
            ("fb threshold", self.fb_threshold),
            ("smoothing sigma", self.smoothing_sigma),
            ("colour sigma", self.colour_sigma),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(&format!("{name} must be a positive number"));
            }
        }
        if !(self.regularisation.is_finite() && self.regularisation >= 0.0) {
            return bad("regularisation must be a non-negative number");
        }
        if self.iterations > 100 || self.smoothing_iterations > 100 {
            return bad("at most 100 iterations");
        }
        Ok(())
    }
}

/// Both flows, their confidences (row-major, in [0, 1]) and occlusion masks (`true` = failed the
/// forward–backward check or leaves the image), and per-pass GPU times where available.
#[derive(Clone, Debug)]
pub struct FlowOutput {
    pub forward: FlowField,
    pub backward: FlowField,
    pub confidence_forward: Vec<f32>,
    pub confidence_backward: Vec<f32>,
    pub occlusion_forward: Mask,
    pub occlusion_backward: Mask,
    pub timings: Vec<PassTiming>,
}

/// The pipelines of the flow passes, created once per renderer, and a small pool of per-size
/// resources.
pub struct FlowPasses {
    gradients: wgpu::ComputePipeline,
    blur_h: wgpu::ComputePipeline,
    blur_v: wgpu::ComputePipeline,
    residual: wgpu::ComputePipeline,
    solve: wgpu::ComputePipeline,
    median: wgpu::ComputePipeline,
    upsample: wgpu::ComputePipeline,
    fb_check: wgpu::ComputePipeline,
    fill: wgpu::ComputePipeline,
    pyramid: crate::passes::pyramid::PyramidDown,
    pool: Mutex<Vec<(PoolKey, FlowResources)>>,
    sparse: sparse::SparsePasses,
}

/// Sizes of the pool: a CLI run uses one size, a sequence one or two.
const POOL_SIZE: usize = 3;

impl PassSet for FlowPasses {
    fn create(gpu: &Gpu) -> std::result::Result<Self, GpuError> {
        Ok(Self {
            gradients: gpu.compute_pipeline("flow_gradients", "main")?,
            blur_h: gpu.compute_pipeline("flow_window_blur", "horizontal")?,
            blur_v: gpu.compute_pipeline("flow_window_blur", "vertical")?,
            residual: gpu.compute_pipeline("flow_residual", "main")?,
            solve: gpu.compute_pipeline("flow_solve", "main")?,
            median: gpu.compute_pipeline("flow_median", "main")?,
            upsample: gpu.compute_pipeline("flow_upsample", "main")?,
            fb_check: gpu.compute_pipeline("flow_fb_check", "main")?,
            fill: gpu.compute_pipeline("flow_fill", "main")?,
            pyramid: crate::passes::pyramid::PyramidDown::new(gpu)?,
            pool: Mutex::new(Vec::new()),
            sparse: sparse::SparsePasses::new(gpu)?,
        })
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct PoolKey {
    width: u32,
    height: u32,
    levels: u32,
    min_side: u32,
    finest: u32,
    median: bool,
}

/// Everything of one direction at every level.
struct Direction {
    /// Per level: the flow being solved, and the median's output.
    flow: Vec<wgpu::Buffer>,
    flow_alt: Vec<wgpu::Buffer>,
    confidence: wgpu::Buffer,
    levels: Vec<LevelBinds>,
    /// Upsampling from the finest LK level to full resolution (when `finest > 0`).
    upsample_full: Option<wgpu::BindGroup>,
    /// Needs both directions' buffers, so it is bound after both exist.
    fb_check: Option<wgpu::BindGroup>,
    /// Fill ping-pong at level 0: result → other, other → result.
    fill: [wgpu::BindGroup; 2],
    /// Which level-0 buffer holds the flow before the fill (0 = `flow[0]`, 1 = `flow_alt[0]`).
    result0: usize,
}

struct LevelBinds {
    upsample: Option<wgpu::BindGroup>,
    gradients: wgpu::BindGroup,
    tensor_h: wgpu::BindGroup,
    tensor_v: wgpu::BindGroup,
    residual: wgpu::BindGroup,
    mismatch_h: wgpu::BindGroup,
    solve: wgpu::BindGroup,
    median: Option<wgpu::BindGroup>,
}

struct FlowResources {
    sizes: Vec<(u32, u32)>,
    pyramids: [Pyramid; 2],
    guides: [wgpu::Buffer; 2],
    params: Vec<wgpu::Buffer>,
    dirs: [Direction; 2],
    timer: Timer,
}

impl FlowPasses {
    fn allocate(&self, gpu: &Gpu, key: PoolKey) -> FlowResources {
        let sizes = level_sizes(key.width, key.height, key.min_side, key.levels);
        let finest = (key.finest as usize).min(sizes.len() - 1);
        let n = sizes.len();
        let px = |(w, h): (u32, u32)| w as u64 * h as u64;
        let full = px(sizes[0]);
        let pyramids = [
            self.pyramid.allocate(gpu, "flow pyramid A", &sizes),
            self.pyramid.allocate(gpu, "flow pyramid B", &sizes),
        ];
        let guides = [
            gpu.storage_buffer("flow guide A", full * 16),
            gpu.storage_buffer("flow guide B", full * 16),
        ];
        let params: Vec<wgpu::Buffer> = (0..n)
            .map(|l| {
                gpu.uniform_buffer(
                    &format!("flow params level {l}"),
                    &FlowLevelParams::default(),
                )
            })
            .collect();
        let make_dir = |d: usize| -> Direction {
            let name = ["A→B", "B→A"][d];
            let (tpl, tgt) = (&pyramids[d], &pyramids[1 - d]);
            let grad = gpu.storage_buffer(&format!("flow {name} gradients"), full * 8);
            let scratch = gpu.storage_buffer(&format!("flow {name} products"), full * 16);
            let tmp = gpu.storage_buffer(&format!("flow {name} window tmp"), full * 16);
            let tensor = gpu.storage_buffer(&format!("flow {name} tensor"), full * 16);
            let flow: Vec<wgpu::Buffer> = (0..n)
                .map(|l| gpu.storage_buffer(&format!("flow {name} level {l}"), px(sizes[l]) * 8))
                .collect();
            let flow_alt: Vec<wgpu::Buffer> = (0..n)
                .map(|l| {
                    gpu.storage_buffer(&format!("flow {name} level {l} alt"), px(sizes[l]) * 8)
                })
                .collect();
            let result = |l: usize| if key.median { &flow_alt[l] } else { &flow[l] };
            let mut levels = Vec::new();
            for l in finest..n {
                let p = &params[l];
                let label = |s: &str| format!("flow {name} level {l} {s}");
                levels.push(LevelBinds {
                    upsample: (l + 1 < n).then(|| {
                        gpu.bind_buffers(
                            &label("upsample"),
                            &self.upsample,
                            &[p, result(l + 1), &flow[l]],
                        )
                    }),
                    gradients: gpu.bind_buffers(
                        &label("gradients"),
                        &self.gradients,
                        &[p, &tpl.levels[l].buffer, &grad, &scratch],
                    ),
                    tensor_h: gpu.bind_buffers(
                        &label("tensor h"),
                        &self.blur_h,
                        &[p, &scratch, &tmp],
                    ),
                    tensor_v: gpu.bind_buffers(
                        &label("tensor v"),
                        &self.blur_v,
                        &[p, &tmp, &tensor],
                    ),
                    residual: gpu.bind_buffers(
                        &label("residual"),
                        &self.residual,
                        &[
                            p,
                            &tpl.levels[l].buffer,
                            &tgt.levels[l].buffer,
                            &grad,
                            &flow[l],
                            &scratch,
                        ],
                    ),
                    mismatch_h: gpu.bind_buffers(
                        &label("mismatch h"),
                        &self.blur_h,
                        &[p, &scratch, &tmp],
                    ),
                    solve: gpu.bind_buffers(
                        &label("solve"),
                        &self.solve,
                        &[p, &tensor, &tmp, &flow[l]],
                    ),
                    median: key.median.then(|| {
                        gpu.bind_buffers(
                            &label("median"),
                            &self.median,
                            &[p, &flow[l], &flow_alt[l]],
                        )
                    }),
                });
            }
            let (upsample_full, result0) = if finest > 0 {
                let bg = gpu.bind_buffers(
                    &format!("flow {name} upsample to full"),
                    &self.upsample,
                    &[&params[0], result(finest), &flow[0]],
                );
                (Some(bg), 0)
            } else {
                (None, usize::from(key.median))
            };
            let confidence = gpu.storage_buffer(&format!("flow {name} confidence"), full * 4);
            let bufs0 = [&flow[0], &flow_alt[0]];
            let (r, o) = (bufs0[result0], bufs0[1 - result0]);
            let fill = [
                gpu.bind_buffers(
                    &format!("flow {name} fill 0"),
                    &self.fill,
                    &[&params[0], r, &confidence, &guides[d], o],
                ),
                gpu.bind_buffers(
                    &format!("flow {name} fill 1"),
                    &self.fill,
                    &[&params[0], o, &confidence, &guides[d], r],
                ),
            ];
            Direction {
                flow,
                flow_alt,
                confidence,
                levels,
                upsample_full,
                fb_check: None,
                fill,
                result0,
            }
        };
        let mut dirs = [make_dir(0), make_dir(1)];
        for d in 0..2 {
            let own = [&dirs[d].flow[0], &dirs[d].flow_alt[0]][dirs[d].result0];
            let other = [&dirs[1 - d].flow[0], &dirs[1 - d].flow_alt[0]][dirs[1 - d].result0];
            let bg = gpu.bind_buffers(
                &format!("flow fb check {d}"),
                &self.fb_check,
                &[&params[0], own, other, &dirs[d].confidence],
            );
            dirs[d].fb_check = Some(bg);
        }
        FlowResources {
            sizes,
            pyramids,
            guides,
            params,
            dirs,
            timer: Timer::new(gpu, 256),
        }
    }

    fn level_params(
        params: &FlowParams,
        sizes: &[(u32, u32)],
        finest: usize,
        l: usize,
    ) -> FlowLevelParams {
        let coarse = if l == 0 && finest > 0 {
            sizes[finest]
        } else {
            sizes[(l + 1).min(sizes.len() - 1)]
        };
        FlowLevelParams {
            width: sizes[l].0,
            height: sizes[l].1,
            coarse_width: coarse.0,
            coarse_height: coarse.1,
            radius: params.window_radius,
            fill_radius: params.smoothing_radius,
            count: 0,
            iterations: params.iterations,
            sigma: params.window_sigma,
            lambda: params.regularisation,
            max_step: params.max_step,
            fb_threshold: params.fb_threshold,
            colour_sigma: params.colour_sigma,
            fill_sigma: params.smoothing_sigma,
            min_eigen: 0.0,
            _pad1: 0.0,
        }
    }

    /// Records the whole dense pipeline for both directions into `encoder`.
    fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        res: &mut FlowResources,
        params: &FlowParams,
    ) {
        let sizes = res.sizes.clone();
        let n = sizes.len();
        let finest = (params.finest_level as usize).min(n - 1);
        let dispatch = |pass: &mut wgpu::ComputePass<'_>, pipeline, bg, (w, h): (u32, u32)| {
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bg, &[]);
            pass.dispatch_workgroups(groups(w, 8), groups(h, 8), 1);
        };
        for d in 0..2 {
            encoder.clear_buffer(&res.dirs[d].flow[n - 1], 0, None);
        }
        let FlowResources {
            pyramids,
            dirs,
            timer,
            ..
        } = res;
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("flow pyramids"),
                timestamp_writes: timer.pass_writes("flow pyramids"),
            });
            self.pyramid.record(&mut pass, &pyramids[0]);
            self.pyramid.record(&mut pass, &pyramids[1]);
        }
        for l in (finest..n).rev() {
            let size = sizes[l];
            for dir in dirs.iter() {
                let lb = &dir.levels[l - finest];
                if let Some(bg) = &lb.upsample {
                    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("flow upsample"),
                        timestamp_writes: timer.pass_writes("flow upsample"),
                    });
                    dispatch(&mut pass, &self.upsample, bg, size);
                }
                {
                    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("flow tensor"),
                        timestamp_writes: timer.pass_writes("flow tensor"),
                    });
                    dispatch(&mut pass, &self.gradients, &lb.gradients, size);
                    dispatch(&mut pass, &self.blur_h, &lb.tensor_h, size);
                    dispatch(&mut pass, &self.blur_v, &lb.tensor_v, size);
                }
                {
                    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("flow lk"),
                        timestamp_writes: timer.pass_writes("flow lk"),
                    });
                    for _ in 0..params.iterations {
                        dispatch(&mut pass, &self.residual, &lb.residual, size);
                        dispatch(&mut pass, &self.blur_h, &lb.mismatch_h, size);
                        dispatch(&mut pass, &self.solve, &lb.solve, size);
                    }
                }
                if let Some(bg) = &lb.median {
                    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("flow median"),
                        timestamp_writes: timer.pass_writes("flow median"),
                    });
                    dispatch(&mut pass, &self.median, bg, size);
                }
            }
        }
        let full = sizes[0];
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("flow fb check and fill"),
            timestamp_writes: timer.pass_writes("flow fb check and fill"),
        });
        for dir in dirs.iter() {
            if let Some(bg) = &dir.upsample_full {
                dispatch(&mut pass, &self.upsample, bg, full);
            }
        }
        for dir in dirs.iter() {
            if let Some(bg) = &dir.fb_check {
                dispatch(&mut pass, &self.fb_check, bg, full);
            }
        }
        for dir in dirs.iter() {
            for i in 0..params.smoothing_iterations as usize {
                dispatch(&mut pass, &self.fill, &dir.fill[i % 2], full);
            }
        }
    }
}

/// The level-0 buffer that holds a direction's final flow.
fn final_buffer(dir: &Direction, smoothing_iterations: u32) -> &wgpu::Buffer {
    let bufs = [&dir.flow[0], &dir.flow_alt[0]];
    bufs[(dir.result0 + smoothing_iterations as usize) % 2]
}

fn check_pair(a: (u32, u32), b: (u32, u32)) -> Result<()> {
    if a != b {
        return Err(Error::Invalid(format!(
            "images differ in size: {}x{} and {}x{}",
            a.0, a.1, b.0, b.1
        )));
    }
    if a.0 < MIN_SIDE || a.1 < MIN_SIDE {
        return Err(Error::Invalid(format!(
            "image of {}x{} is too small for optical flow (at least {MIN_SIDE}x{MIN_SIDE})",
            a.0, a.1
        )));
    }
    Ok(())
}

fn to_flow(width: u32, height: u32, mut data: Vec<[f32; 2]>) -> FlowField {
    data.truncate(width as usize * height as usize);
    FlowField {
        width,
        height,
        vectors: data,
    }
}

impl Renderer {
    /// Dense flow A→B and B→A with confidences and occlusion masks.
    pub fn flow(&self, a: &Image, b: &Image, params: &FlowParams) -> Result<FlowOutput> {
        check_pair((a.width, a.height), (b.width, b.height))?;
        self.flow_inner(
            a.width,
            a.height,
            &a.luma(),
            &b.luma(),
            &a.pixels,
            &b.pixels,
            params,
        )
    }

    /// Dense flow of two grey images (values in [0, 1]); the guide of the edge-aware filter is
    /// the grey value itself.
    pub fn flow_luma(
        &self,
        a: &[f32],
        b: &[f32],
        width: u32,
        height: u32,
        params: &FlowParams,
    ) -> Result<FlowOutput> {
        check_pair((width, height), (width, height))?;
        let n = width as usize * height as usize;
        if a.len() != n || b.len() != n {
            return Err(Error::Invalid(format!(
                "flow input of {} and {} values does not match {width}x{height}",
                a.len(),
                b.len()
            )));
        }
        let grey = |v: &[f32]| v.iter().map(|&x| [x, x, x, 1.0]).collect::<Vec<_>>();
        self.flow_inner(width, height, a, b, &grey(a), &grey(b), params)
    }

    #[allow(clippy::too_many_arguments)]
    fn flow_inner(
        &self,
        width: u32,
        height: u32,
        luma_a: &[f32],
        luma_b: &[f32],
        rgba_a: &[[f32; 4]],
        rgba_b: &[[f32; 4]],
        params: &FlowParams,
    ) -> Result<FlowOutput> {
        params.validate()?;
        let gpu = self.gpu();
        gpu.check_size(width, height, 16)?;
        let passes = self.pass_set::<FlowPasses>()?;
        let key = PoolKey {
            width,
            height,
            levels: params.levels,
            min_side: params.min_level_side.max(4),
            finest: params.finest_level,
            median: params.median,
        };
        let mut pool = passes.pool.lock().unwrap_or_else(|p| p.into_inner());
        let index = match pool.iter().position(|(k, _)| *k == key) {
            Some(i) => i,
            None => {
                if pool.len() >= POOL_SIZE {
                    pool.remove(0);
                }
                let res = passes.allocate(gpu, key);
                pool.push((key, res));
                pool.len() - 1
            }
        };
        let res = &mut pool[index].1;
        let finest = (params.finest_level as usize).min(res.sizes.len() - 1);
        for (l, buf) in res.params.iter().enumerate() {
            let p = FlowPasses::level_params(params, &res.sizes, finest, l);
            gpu.queue.write_buffer(buf, 0, bytemuck::bytes_of(&p));
        }
        gpu.queue.write_buffer(
            &res.pyramids[0].levels[0].buffer,
            0,
            bytemuck::cast_slice(luma_a),
        );
        gpu.queue.write_buffer(
            &res.pyramids[1].levels[0].buffer,
            0,
            bytemuck::cast_slice(luma_b),
        );
        gpu.queue
            .write_buffer(&res.guides[0], 0, bytemuck::cast_slice(rgba_a));
        gpu.queue
            .write_buffer(&res.guides[1], 0, bytemuck::cast_slice(rgba_b));

        res.timer.reset();
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("flow"),
            });
        passes.record(&mut encoder, res, params);
        res.timer.resolve(&mut encoder);
        gpu.queue.submit([encoder.finish()]);
        let timings = res.timer.results(gpu);

        let read_flow = |d: usize| -> Result<FlowField> {
            let buf = final_buffer(&res.dirs[d], params.smoothing_iterations);
            Ok(to_flow(width, height, gpu.read_buffer(buf)?))
        };
        let forward = read_flow(0)?;
        let backward = read_flow(1)?;
        let read_conf = |d: usize| -> Result<Vec<f32>> {
            let mut c: Vec<f32> = gpu.read_buffer(&res.dirs[d].confidence)?;
            c.truncate(width as usize * height as usize);
            Ok(c)
        };
        let confidence_forward = read_conf(0)?;
        let confidence_backward = read_conf(1)?;
        let occlusion = |c: &[f32]| Mask {
            width,
            height,
            values: c.iter().map(|&v| v < OCCLUDED_BELOW).collect(),
        };
        Ok(FlowOutput {
            occlusion_forward: occlusion(&confidence_forward),
            occlusion_backward: occlusion(&confidence_backward),
            forward,
            backward,
            confidence_forward,
            confidence_backward,
            timings,
        })
    }
}

/// Confidence exp(−(e/threshold)²) below 1/e means e > threshold: the pixel counts occluded.
pub const OCCLUDED_BELOW: f32 = 0.367_879_44;

//! Gaussian pyramid of a scalar image (shaders/pyramid_down.wgsl).

use crate::gpu::{groups, Gpu, GpuError};
use crate::gpu_data::{Extent, PyramidParams};

/// Sizes of the pyramid levels, finest first: halve (rounding down) while the short side of the
/// next level stays at least `min_side`, up to `max_levels` levels in all.
pub fn level_sizes(width: u32, height: u32, min_side: u32, max_levels: u32) -> Vec<(u32, u32)> {
    let mut sizes = vec![(width, height)];
    while (sizes.len() as u32) < max_levels.max(1) {
        let (w, h) = *sizes.last().expect("not empty");
        let (nw, nh) = (w / 2, h / 2);
        if nw.min(nh) < min_side {
            break;
        }
        sizes.push((nw, nh));
    }
    sizes
}

/// The pipeline of one pyramid step.
pub struct PyramidDown {
    pipeline: wgpu::ComputePipeline,
}

/// One level's buffers and the bind group that produces it from the level above.
pub struct PyramidLevel {
    pub extent: Extent,
    pub buffer: wgpu::Buffer,
    /// `None` for level 0, which is written by the caller.
    step: Option<wgpu::BindGroup>,
}

/// GPU resources of a pyramid of one size, reused across frames.
pub struct Pyramid {
    pub levels: Vec<PyramidLevel>,
}

impl PyramidDown {
    pub fn new(gpu: &Gpu) -> Result<Self, GpuError> {
        Ok(Self {
            pipeline: gpu.compute_pipeline("pyramid_down", "main")?,
        })
    }

    /// Allocates the levels of a pyramid; level 0 is a buffer of `width * height` f32 that the
    /// caller fills (by upload or by an earlier pass).
    pub fn allocate(&self, gpu: &Gpu, label: &str, sizes: &[(u32, u32)]) -> Pyramid {
        let mut levels: Vec<PyramidLevel> = Vec::with_capacity(sizes.len());
        for (i, &(w, h)) in sizes.iter().enumerate() {
            let buffer = gpu.storage_buffer(&format!("{label} level {i}"), w as u64 * h as u64 * 4);
            let extent = Extent {
                width: w,
                height: h,
            };
            let step = levels.last().map(|src: &PyramidLevel| {
                let params = gpu.uniform_buffer(
                    &format!("{label} level {i} params"),
                    &PyramidParams {
                        src_width: src.extent.width,
                        src_height: src.extent.height,
                        dst_width: w,
                        dst_height: h,
                    },
                );
                gpu.bind_buffers(
                    &format!("{label} level {i}"),
                    &self.pipeline,
                    &[&params, &src.buffer, &buffer],
                )
            });
            levels.push(PyramidLevel {
                extent,
                buffer,
                step,
            });
        }
        Pyramid { levels }
    }

    /// Records the dispatches that fill levels 1.. from level 0.
    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>, pyramid: &Pyramid) {
        pass.set_pipeline(&self.pipeline);
        for level in &pyramid.levels {
            if let Some(bind_group) = &level.step {
                pass.set_bind_group(0, bind_group, &[]);
                pass.dispatch_workgroups(
                    groups(level.extent.width, 8),
                    groups(level.extent.height, 8),
                    1,
                );
            }
        }
    }
}

/// Plain-Rust reference of one pyramid step (same taps, same border clamp).
pub fn cpu_pyramid_down(src: &[f32], width: u32, height: u32) -> (Vec<f32>, u32, u32) {
    const TAPS: [f32; 4] = [0.125, 0.375, 0.375, 0.125];
    let (dw, dh) = (width / 2, height / 2);
    let at = |x: i64, y: i64| {
        let x = x.clamp(0, width as i64 - 1) as usize;
        let y = y.clamp(0, height as i64 - 1) as usize;
        src[y * width as usize + x]
    };
    let mut dst = vec![0.0f32; dw as usize * dh as usize];
    for y in 0..dh as i64 {
        for x in 0..dw as i64 {
            let mut sum = 0.0f32;
            for (j, tj) in TAPS.iter().enumerate() {
                let mut row = 0.0f32;
                for (i, ti) in TAPS.iter().enumerate() {
                    row += ti * at(2 * x - 1 + i as i64, 2 * y - 1 + j as i64);
                }
                sum += tj * row;
            }
            dst[(y * dw as i64 + x) as usize] = sum;
        }
    }
    (dst, dw, dh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_sizes_stop_at_min_side() {
        assert_eq!(
            level_sizes(640, 480, 20, 10),
            vec![(640, 480), (320, 240), (160, 120), (80, 60), (40, 30)]
        );
        assert_eq!(level_sizes(640, 480, 20, 2), vec![(640, 480), (320, 240)]);
        assert_eq!(level_sizes(17, 17, 16, 10), vec![(17, 17)]);
    }

    #[test]
    fn cpu_step_preserves_constant_and_mean() {
        let src = vec![0.25f32; 8 * 6];
        let (dst, w, h) = cpu_pyramid_down(&src, 8, 6);
        assert_eq!((w, h), (4, 3));
        assert!(dst.iter().all(|v| (v - 0.25).abs() < 1e-6));
    }
}

//! Sparse mode of the pyramid LK tracker (shaders/flow_track_points.wgsl): points in, tracked
//! points and a status out, forward–backward checked. Used by registration.

use crate::error::{Error, Result};
use crate::gpu::{groups, Gpu, GpuError};
use crate::gpu_data::FlowLevelParams;
use std::sync::Mutex;

use crate::passes::pyramid::{level_sizes, Pyramid};
use crate::render::Renderer;
use crate::types::Image;

use super::{check_pair, FlowParams, FlowPasses};

/// Why a point was or was not tracked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrackStatus {
    Tracked,
    /// The window has too little texture, or the point left the image.
    Lost,
    /// Tracking back from the result does not return to the start.
    Inconsistent,
}

/// One tracked point: where it went in B, its forward–backward error in pixels, and the status.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackedPoint {
    pub position: [f32; 2],
    pub fb_error: f32,
    pub status: TrackStatus,
}

pub(super) struct SparsePasses {
    track: wgpu::ComputePipeline,
    /// Pyramids of the last size tracked (registration tracks many pairs of one size).
    pyramids: Mutex<Option<PooledPyramids>>,
}

/// Level sizes and the two pyramids of that size.
type PooledPyramids = (Vec<(u32, u32)>, [Pyramid; 2]);

impl SparsePasses {
    pub(super) fn new(gpu: &Gpu) -> std::result::Result<Self, GpuError> {
        Ok(Self {
            track: gpu.compute_pipeline("flow_track_points", "main")?,
            pyramids: Mutex::new(None),
        })
    }
}

/// Window of the sparse tracker: registration wants fewer, surer matches than dense flow, so it
/// uses a window twice the dense one's.
fn sparse_window(params: &FlowParams) -> (u32, f32) {
    (params.window_radius * 2, params.window_sigma * 2.0)
}

impl Renderer {
    /// Tracks `points` (pixel coordinates in A, centres at +0.5) into B with pyramidal LK, both
    /// ways, in one submission.
    pub fn track_points(
        &self,
        a: &Image,
        b: &Image,
        points: &[[f32; 2]],
        params: &FlowParams,
    ) -> Result<Vec<TrackedPoint>> {
        check_pair((a.width, a.height), (b.width, b.height))?;
        params.validate()?;
        if points.is_empty() {
            return Ok(Vec::new());
        }
        if points
            .iter()
            .any(|p| !(p[0].is_finite() && p[1].is_finite()))
        {
            return Err(Error::Invalid("track_points: a point is not finite".into()));
        }
        let gpu = self.gpu();
        gpu.check_size(a.width, a.height, 16)?;
        let passes = self.pass_set::<FlowPasses>()?;
        let (w, h) = (a.width, a.height);
        let sizes = level_sizes(w, h, params.min_level_side.max(4), params.levels);
        let mut pool = passes
            .sparse
            .pyramids
            .lock()
            .unwrap_or_else(|p| p.into_inner());
        if pool.as_ref().map(|(s, _)| s) != Some(&sizes) {
            let pyramids = [
                passes.pyramid.allocate(gpu, "track pyramid A", &sizes),
                passes.pyramid.allocate(gpu, "track pyramid B", &sizes),
            ];
            *pool = Some((sizes.clone(), pyramids));
        }
        let pyramids = &pool.as_ref().expect("just made").1;
        gpu.queue.write_buffer(
            &pyramids[0].levels[0].buffer,
            0,
            bytemuck::cast_slice(&a.luma()),
        );
        gpu.queue.write_buffer(
            &pyramids[1].levels[0].buffer,
            0,
            bytemuck::cast_slice(&b.luma()),
        );
        let count = points.len() as u32;
        let point_buf = gpu.storage_buffer_init("track points", points);
        let zero = gpu.storage_buffer("track zero start", count as u64 * 16);
        let states = [
            gpu.storage_buffer("track forward", count as u64 * 16),
            gpu.storage_buffer("track backward", count as u64 * 16),
        ];
        let (radius, sigma) = sparse_window(params);
        let level_params: Vec<wgpu::Buffer> = sizes
            .iter()
            .map(|&(lw, lh)| {
                gpu.uniform_buffer(
                    "track params",
                    &FlowLevelParams {
                        width: lw,
                        height: lh,
                        coarse_width: w,
                        coarse_height: h,
                        radius,
                        count,
                        iterations: params.iterations.max(1) * 2,
                        sigma,
                        lambda: params.regularisation,
                        max_step: params.max_step,
                        fb_threshold: params.fb_threshold,
                        min_eigen: 1e-5,
                        ..Default::default()
                    },
                )
            })
            .collect();
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("track points"),
            });
        encoder.clear_buffer(&zero, 0, None);
        encoder.clear_buffer(&states[0], 0, None);
        encoder.clear_buffer(&states[1], 0, None);
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("track points"),
                timestamp_writes: None,
            });
            passes.pyramid.record(&mut pass, &pyramids[0]);
            passes.pyramid.record(&mut pass, &pyramids[1]);
            pass.set_pipeline(&passes.sparse.track);
            for d in 0..2 {
                let (tpl, tgt) = (&pyramids[d], &pyramids[1 - d]);
                let start = if d == 0 { &zero } else { &states[0] };
                for l in (0..sizes.len()).rev() {
                    let bg = gpu.bind_buffers(
                        "track level",
                        &passes.sparse.track,
                        &[
                            &level_params[l],
                            &tpl.levels[l].buffer,
                            &tgt.levels[l].buffer,
                            &point_buf,
                            start,
                            &states[d],
                        ],
                    );
                    pass.set_bind_group(0, &bg, &[]);
                    pass.dispatch_workgroups(groups(count, 64), 1, 1);
                }
            }
        }
        gpu.queue.submit([encoder.finish()]);
        let fwd: Vec<[f32; 4]> = gpu.read_buffer(&states[0])?;
        let bwd: Vec<[f32; 4]> = gpu.read_buffer(&states[1])?;
        Ok(points
            .iter()
            .zip(fwd.iter().zip(&bwd))
            .map(|(p, (f, b))| {
                let fb_error = ((f[0] + b[0]).powi(2) + (f[1] + b[1]).powi(2)).sqrt();
                let status = if f[2] != 0.0 || b[2] != 0.0 {
                    TrackStatus::Lost
                } else if fb_error.is_nan() || fb_error > params.fb_threshold {
                    TrackStatus::Inconsistent
                } else {
                    TrackStatus::Tracked
                };
                TrackedPoint {
                    position: [p[0] + f[0], p[1] + f[1]],
                    fb_error,
                    status,
                }
            })
            .collect())
    }
}

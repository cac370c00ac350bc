//! Virtual views at any t by forward splatting with scaled flow (DESIGN §2.4, §2.5; the paper's
//! §3 and Fig. 4).
//!
//! Per image pair, one pass gives every source pixel of A and B a depth key (visible in the
//! other image, parallax, confidence). Per t: A's pixels splat to `p + t·F_AB(p)` and B's to
//! `p + (1 − t)·F_BA(p)`; a depth pass resolves one shared z-buffer with `atomicMax`, an
//! accumulation pass sums, over the splats near the winning surface, in fixed point with
//! `atomicAdd`, either colour·weight ([`Resampling::Splat`]) or where the target pixel maps back
//! to in the source ·weight ([`Resampling::Cubic`], the default: fusion then samples each image
//! there, bicubic), fusion blends A and B by `(1 − t)`, `t` and coverage² (confidence too where
//! [`ViewParams::fusion_confidence`] asks for it), and a background-biased push-pull pyramid
//! fills the disocclusions. Integer atomics only, so the output is bit-identical run to run.
//!
//! The GPU-resident core is [`ViewPasses::record`]; [`Renderer::views_from_flow`] and
//! [`Renderer::interpolate_resident`] are host-side conveniences over it.

pub mod reference;

use std::sync::{Arc, Mutex};

use crate::error::{Error, Result};
use crate::gpu::timing::timed_pass;
use crate::gpu::{groups, Gpu, GpuError, PassTiming, Timer};
use crate::gpu_data::{HoleLevelParams, RadialFillParams, ViewPassParams};
use crate::render::{PassSet, Renderer};
use crate::types::{FlowField, Image};

/// Extrapolation range accepted for t.
pub const T_MIN: f32 = -0.5;
pub const T_MAX: f32 = 1.5;

/// Fixed-point scale of the accumulators (keep in sync with `ACCUM_SCALE` in
/// shaders/shared/view_params.wgsl).
pub const ACCUM_SCALE: f32 = 16384.0;
/// Bytes per pixel of the largest buffer any view or close-up pass binds. Per-pixel state
/// wider than a `vec4` is split across buffers (the accumulators into three, the close-up's
/// targets into two), so the size limit is the storage binding limit over 16 bytes: 3840×2160 on
/// lavapipe's 128 MiB.
pub const MAX_BINDING_BYTES_PER_PIXEL: u64 = 16;

/// Parameters of the splatting, fusion and hole filling.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewParams {
    /// A splat joins the surface that won a pixel when its parallax is within
    /// `max(tolerance_px, tolerance_rel · winner's parallax)` behind it. The close-up's
    /// within-layer smoothing tells surfaces apart by the same tolerance.
    pub tolerance_px: f32,
    pub tolerance_rel: f32,
    /// Smallest bilinear weight with which a splat enters the depth test (it may still add its
    /// colour when it is not behind the winner); trims foreground tails.
    pub depth_min_weight: f32,
    /// Forward–backward error (px) up to which a source pixel counts as visible in the other
    /// image: `visibility_px + visibility_rel · |F|`.
    pub visibility_px: f32,
    pub visibility_rel: f32,
    /// Parallax (px) over which the hole filling's preference for the farther surface decays
    /// by 1/e.
    pub background_sigma: f32,
    /// How much the flow's forward–backward confidence scales an image's fusion weight, in
    /// [0, 1]: the factor is `1 − c + c · confidence`. Confidence still ranks splats in the
    /// depth test whatever this is.
    pub fusion_confidence: f32,
    /// How each image's colour at a target pixel is formed from its splats, in the views and
    /// the close-up alike (so that a close-up at zoom 1 is the view at t).
    pub resampling: Resampling,
}

/// How the splats of one image become its colour at a target pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Resampling {
    /// The splats' colours averaged over their bilinear footprints (the paper's splat): each
    /// output pixel is a tent-weighted mean of source pixels, which blurs detail at half-pixel
    /// offsets as a bilinear sample does.
    Splat,
    /// The splats carry where the target pixel maps back to in the source (their own scaled
    /// flow, averaged with the same weights and the same depth test), and the source is then
    /// sampled once there with a bicubic (Catmull-Rom) kernel: the same geometry, sharper.
    /// Near a depth edge, where the kernel would reach into another surface, the sample is
    /// bilinear over the winning surface's texels only. Measured (README, Scores): real video
    /// +0.7 dB at 1280×720 and +2.4 dB at 448×256 on the 14 Big Buck Bunny triplets, synthetic
    /// views −0.3 to +1.7 dB, close-ups −0.5 to +0.1 dB; about 6 % more time at 720p.
    Cubic,
}

impl std::str::FromStr for Resampling {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "cubic" => Ok(Self::Cubic),
            "splat" => Ok(Self::Splat),
            _ => Err(format!(
                "'{s}' is not a resampling (expected cubic or splat)"
            )),
        }
    }
}

/// `tolerance_px` and `visibility_px` were 1 px. At 2 px (measured over the six scenes at 640×480
/// and the 14 Big Buck Bunny triplets, with half-resolution LK) five scenes' views gain up to
/// 1.4 dB with estimated flow (floor 48.7 → 49.4, flat 52.8 → 54.2; `moving` −0.06), the triplets
/// 0.07 dB (0.21 dB with LK at 320×180), and the ground-truth-flow views stay level or gain:
/// estimated flow's forward–backward error and parallax noise exceed 1 px far from any
/// occlusion. A larger `depth_min_weight` (0.4) gained a little more with estimated flow but cost
/// the exact-flow views of `moving` 3.8 dB, so it stays.
///
/// `fusion_confidence` was 1 (confidence fully in the fusion weights). At 0 (measured with the
/// coverage in the weights unsquared) the views gain on all
/// six scenes at 640×480 (layers 42.80 → 43.54, floor 53.56 → 53.57, thin 35.51 → 35.63, flat
/// 54.60 → 54.76, exposure 41.11 → 41.49, moving 40.49 → 40.77 dB) and at 320×240 and 160×120
/// (+0.03 to +0.76), close-ups move by at most 0.03 dB, the 14 Big Buck Bunny triplets gain
/// 0.016 dB; 0.5 lands in between. Where both images see a surface, tilting the blend towards
/// the one with the better forward–backward check loses more to that image's own error than
/// it saves; where only one sees it, coverage and the depth test already decide.
impl Default for ViewParams {
    fn default() -> Self {
        Self {
            tolerance_px: 2.0,
            tolerance_rel: 0.1,
            depth_min_weight: 0.2,
            visibility_px: 2.0,
            visibility_rel: 0.05,
            background_sigma: 1.0,
            fusion_confidence: 0.0,
            resampling: Resampling::Cubic,
        }
    }
}

impl ViewParams {
    pub fn validate(&self) -> Result<()> {
        let bad = |m: &str| Err(Error::Invalid(format!("view parameters: {m}")));
        let non_negative = [
            ("tolerance px", self.tolerance_px),
            ("tolerance rel", self.tolerance_rel),
            ("visibility px", self.visibility_px),
            ("visibility rel", self.visibility_rel),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return bad(&format!("{name} must be a non-negative number"));
            }
        }
        if !(self.depth_min_weight.is_finite() && (0.0..=1.0).contains(&self.depth_min_weight)) {
            return bad("depth min weight must be in [0, 1]");
        }
        if !(self.fusion_confidence.is_finite() && (0.0..=1.0).contains(&self.fusion_confidence)) {
            return bad("fusion confidence must be in [0, 1]");
        }
        if !(self.background_sigma.is_finite() && self.background_sigma > 0.0) {
            return bad("background sigma must be a positive number");
        }
        Ok(())
    }

    /// The per-t uniform block shared by the view shaders.
    pub fn gpu_params(&self, width: u32, height: u32, t: f32) -> ViewPassParams {
        let (weight_a, weight_b) = fusion_weights(t);
        ViewPassParams {
            width,
            height,
            use_a: (weight_a > 0.0) as u32,
            use_b: (weight_b > 0.0) as u32,
            scale_a: t,
            scale_b: 1.0 - t,
            weight_a,
            weight_b,
            tol_abs: self.tolerance_px,
            tol_rel: self.tolerance_rel,
            depth_min_weight: self.depth_min_weight,
            vis_abs: self.visibility_px,
            vis_rel: self.visibility_rel,
            fusion_confidence: self.fusion_confidence,
            resample: (self.resampling == Resampling::Cubic) as u32,
            ..Default::default()
        }
    }
}

/// Fusion weights of A and B at t: `1 − t` and `t`, clamped to [0, 1] so that beyond the pair
/// (extrapolation) only the nearer image is splatted and t = 0 / t = 1 use A / B alone.
pub fn fusion_weights(t: f32) -> (f32, f32) {
    ((1.0 - t).clamp(0.0, 1.0), t.clamp(0.0, 1.0))
}

/// Checks that t is a number in [`T_MIN`, `T_MAX`].
pub fn check_t(t: f32) -> Result<()> {
    if !(t.is_finite() && (T_MIN..=T_MAX).contains(&t)) {
        return Err(Error::Invalid(format!(
            "t = {t} is outside [{T_MIN}, {T_MAX}]"
        )));
    }
    Ok(())
}

/// Sizes of the hole-filling pyramid, finest first: halve (rounding up, so every fine cell has
/// a parent) down to 1×1.
pub fn hole_level_sizes(width: u32, height: u32) -> Vec<(u32, u32)> {
    let mut sizes = vec![(width, height)];
    while let Some(&(w, h)) = sizes.last() {
        if w <= 1 && h <= 1 {
            break;
        }
        sizes.push((w.div_ceil(2), h.div_ceil(2)));
    }
    sizes
}

/// The close-up's radial hole fill (shaders/holes_radial.wgsl), run before the push-pull: each
/// hole pixel searches the line through the zoom centre both ways for the first pixel that
/// shows a known surface and takes the farther surface's mean colour along the line, as a share
/// that fades with the distance searched (the push-pull of the known surfaces gives the rest).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadialFill {
    /// Zoom centre (pixel coordinates of the view at t).
    pub centre: [f32; 2],
    /// The zoom s: above 1 a hole's revealed surface lies towards the centre, below 1 away.
    pub zoom: f32,
}

impl RadialFill {
    /// The pass's uniform for an image of `width × height`. The lengths scale with the long
    /// side L: a search reaches L/2, the mean takes L/10 pixels, and the share falls by 1/e
    /// every L/4 searched (measured at 640×480 and 320×240 against other lengths and a hard
    /// cut-off, see the README).
    pub fn gpu_params(&self, width: u32, height: u32, view: &ViewParams) -> RadialFillParams {
        let long = width.max(height);
        RadialFillParams {
            width,
            height,
            max_steps: (long / 2).max(1),
            run_length: (long / 10).max(4),
            cx: self.centre[0],
            cy: self.centre[1],
            min_coverage: RADIAL_MIN_COVERAGE,
            tol_abs: view.tolerance_px,
            tol_rel: view.tolerance_rel,
            zoom: self.zoom,
            fade: long as f32 / 4.0,
            ..Default::default()
        }
    }
}

/// Least coverage of a pixel the radial search stops at: below it a pixel is a splat's fringe.
const RADIAL_MIN_COVERAGE: f32 = 0.5;

/// The GPU buffers one view set reads, all `width × height` row-major: images as
/// `array<vec4<f32>>`, flows as `array<vec2<f32>>`, confidences as `array<f32>` in [0, 1].
pub struct ViewInputs<'a> {
    pub image_a: &'a wgpu::Buffer,
    pub image_b: &'a wgpu::Buffer,
    pub flow_ab: &'a wgpu::Buffer,
    pub flow_ba: &'a wgpu::Buffer,
    pub conf_ab: &'a wgpu::Buffer,
    pub conf_ba: &'a wgpu::Buffer,
    pub width: u32,
    pub height: u32,
    /// Both images have alpha 1 everywhere: the splat then skips the alpha accumulator (its
    /// sum would equal the weight's, so the output is the same bit for bit).
    pub opaque: bool,
}

/// Whether every pixel of both images has alpha exactly 1.
pub fn both_opaque(a: &Image, b: &Image) -> bool {
    a.pixels.iter().chain(&b.pixels).all(|p| p[3] == 1.0)
}

/// Scratch of one size, reused across calls (every view starts by clearing what it reads).
struct ViewResources {
    keys: wgpu::Buffer,
    /// Per source pixel of A then B, the packed parallax range of its 4 × 4 block (cubic
    /// resampling; shaders/splat_key_range.wgsl), and the rows pass's output.
    key_ranges: wgpu::Buffer,
    key_ranges_rows: wgpu::Buffer,
    /// A's pixels then B's as 16-bit RGBA (cubic resampling; shaders/views_pack_images.wgsl).
    packed_images: wgpu::Buffer,
    depth: wgpu::Buffer,
    /// Fixed-point sums per target pixel, four u32s each: A's r, g, b, a (resampling: its
    /// displacement x, y and their weight); B's; (A's confidence, A's weight, B's confidence,
    /// B's weight).
    accum_colour_a: wgpu::Buffer,
    accum_colour_b: wgpu::Buffer,
    accum_weights: wgpu::Buffer,
    /// Per hole-pyramid level: colour (vec4) and (coverage, parallax) (vec2); level 0 is the
    /// fused view.
    colour: Vec<wgpu::Buffer>,
    aux: Vec<wgpu::Buffer>,
    sizes: Vec<(u32, u32)>,
    /// Per level l ≥ 1: the bind groups of the step from l − 1 down to l and from l up to l − 1.
    down: Vec<wgpu::BindGroup>,
    up: Vec<wgpu::BindGroup>,
    /// The same pyramid for the B − A colour difference of the colour transfer.
    diff: Pyramid,
    /// Per pixel: t minus the fused colour's share of B, where only one image covers it.
    transfer: wgpu::Buffer,
    /// The radial fill's blocks that show a known surface (shaders/holes_radial.wgsl).
    radial_blocks: wgpu::Buffer,
}

/// One push-pull pyramid: per level colour (vec4) and (coverage, parallax) (vec2), and per level
/// l ≥ 1 the bind groups of the steps down to l and up from l.
struct Pyramid {
    colour: Vec<wgpu::Buffer>,
    aux: Vec<wgpu::Buffer>,
    down: Vec<wgpu::BindGroup>,
    up: Vec<wgpu::BindGroup>,
}

/// Side of the radial fill's blocks (`BLOCK` in shaders/holes_radial.wgsl).
const RADIAL_FILL_BLOCK: u32 = 8;

/// The radial fill's per-block marks of a `w`×`h` close-up: one u32 a block.
fn radial_blocks_buffer(gpu: &Gpu, w: u32, h: u32) -> wgpu::Buffer {
    let blocks = w.div_ceil(RADIAL_FILL_BLOCK) * h.div_ceil(RADIAL_FILL_BLOCK);
    gpu.storage_buffer("views radial fill blocks", u64::from(blocks) * 4)
}

/// Workgroups of `mark_blocks` (8 × 8 invocations, one a block).
fn radial_block_groups(w: u32, h: u32) -> [u32; 2] {
    [
        w.div_ceil(RADIAL_FILL_BLOCK).div_ceil(8),
        h.div_ceil(RADIAL_FILL_BLOCK).div_ceil(8),
    ]
}

/// A pooled size and its scratch.
type PoolEntry = ((u32, u32), Arc<ViewResources>);

/// Sizes kept in the pool: a CLI run uses one, a sequence one or two.
const POOL_SIZE: usize = 3;

/// The modes compiled into a splat-accumulate pipeline: the `override` constants of
/// shaders/splat_accumulate.wgsl (keep in sync), set from the `ViewPassParams` of the call.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct AccumulateMode {
    resample: bool,
    /// The colour mode's alpha sum (inputs that are not both opaque); unused when resampling.
    alpha_sum: bool,
    confidence_sum: bool,
}

impl AccumulateMode {
    /// Resampling with or without the confidence sum, and the colour mode's four.
    const COUNT: usize = 6;

    fn of(params: &ViewPassParams) -> Self {
        let resample = params.resample != 0;
        Self {
            resample,
            alpha_sum: !resample && params.opaque == 0,
            confidence_sum: params.fusion_confidence > 0.0,
        }
    }

    fn index(self) -> usize {
        let confidence = usize::from(self.confidence_sum);
        if self.resample {
            confidence
        } else {
            2 + 2 * usize::from(self.alpha_sum) + confidence
        }
    }

    /// Every mode, in index order.
    const ALL: [Self; Self::COUNT] = [
        Self::new(true, false, false),
        Self::new(true, false, true),
        Self::new(false, false, false),
        Self::new(false, false, true),
        Self::new(false, true, false),
        Self::new(false, true, true),
    ];

    const fn new(resample: bool, alpha_sum: bool, confidence_sum: bool) -> Self {
        Self {
            resample,
            alpha_sum,
            confidence_sum,
        }
    }

    /// One pipeline of `entry` per mode, in index order.
    fn pipelines(
        gpu: &Gpu,
        entry: &str,
    ) -> std::result::Result<[wgpu::ComputePipeline; Self::COUNT], GpuError> {
        let flag = |on: bool| if on { 1.0 } else { 0.0 };
        let mut pipelines = Vec::with_capacity(Self::COUNT);
        for mode in Self::ALL {
            pipelines.push(gpu.specialised_pipeline(
                "splat_accumulate",
                entry,
                &[
                    ("RESAMPLE", flag(mode.resample)),
                    ("ALPHA_SUM", flag(mode.alpha_sum)),
                    ("CONFIDENCE_SUM", flag(mode.confidence_sum)),
                ],
            )?);
        }
        Ok(pipelines
            .try_into()
            .unwrap_or_else(|_| unreachable!("one pipeline per mode")))
    }
}

/// The pipelines of the view passes, created once per renderer, and a pool of per-size scratch.
pub struct ViewPasses {
    keys: wgpu::ComputePipeline,
    key_range_rows: wgpu::ComputePipeline,
    key_range_columns: wgpu::ComputePipeline,
    pack_images: wgpu::ComputePipeline,
    /// Splat passes by the scaled flow (views) and, as separate entry points (see
    /// shaders/splat_accumulate.wgsl), to per-pixel targets (close-up).
    depth: wgpu::ComputePipeline,
    depth_targets: wgpu::ComputePipeline,
    /// Indexed by [`AccumulateMode::index`].
    accumulate: [wgpu::ComputePipeline; AccumulateMode::COUNT],
    accumulate_targets: [wgpu::ComputePipeline; AccumulateMode::COUNT],
    fuse: wgpu::ComputePipeline,
    transfer: wgpu::ComputePipeline,
    holes_down: wgpu::ComputePipeline,
    holes_up: wgpu::ComputePipeline,
    holes_radial: wgpu::ComputePipeline,
    holes_radial_blocks: wgpu::ComputePipeline,
    pool: Mutex<Vec<PoolEntry>>,
    /// Timestamps of `views_from_flow`, reused from call to call.
    timer: Mutex<Timer>,
}

impl PassSet for ViewPasses {
    fn create(gpu: &Gpu) -> std::result::Result<Self, GpuError> {
        Ok(Self {
            keys: gpu.compute_pipeline("splat_keys", "main")?,
            key_range_rows: gpu.compute_pipeline("splat_key_range", "rows")?,
            key_range_columns: gpu.compute_pipeline("splat_key_range", "columns")?,
            pack_images: gpu.compute_pipeline("views_pack_images", "main")?,
            depth: gpu.compute_pipeline("splat_depth", "main")?,
            depth_targets: gpu.compute_pipeline("splat_depth", "targets")?,
            accumulate: AccumulateMode::pipelines(gpu, "main")?,
            accumulate_targets: AccumulateMode::pipelines(gpu, "targets")?,
            fuse: gpu.compute_pipeline("fuse_views", "main")?,
            transfer: gpu.compute_pipeline("fuse_colour_transfer", "main")?,
            holes_down: gpu.compute_pipeline("holes_down", "main")?,
            holes_up: gpu.compute_pipeline("holes_up", "main")?,
            holes_radial: gpu.compute_pipeline("holes_radial", "main")?,
            holes_radial_blocks: gpu.compute_pipeline("holes_radial", "mark_blocks")?,
            pool: Mutex::new(Vec::new()),
            timer: Mutex::new(Timer::new(gpu, 64)),
        })
    }
}

impl ViewPasses {
    fn pyramid(&self, gpu: &Gpu, label: &str, sizes: &[(u32, u32)], sigma: f32) -> Pyramid {
        let mut colour = Vec::with_capacity(sizes.len());
        let mut aux = Vec::with_capacity(sizes.len());
        for (l, &(w, h)) in sizes.iter().enumerate() {
            let m = w as u64 * h as u64;
            colour.push(gpu.storage_buffer(&format!("views {label} colour {l}"), m * 16));
            aux.push(gpu.storage_buffer(&format!("views {label} aux {l}"), m * 8));
        }
        let mut down = Vec::new();
        let mut up = Vec::new();
        for l in 1..sizes.len() {
            let (fw, fh) = sizes[l - 1];
            let (cw, ch) = sizes[l];
            let params = gpu.uniform_buffer(
                &format!("views {label} params {l}"),
                &HoleLevelParams {
                    fine_width: fw,
                    fine_height: fh,
                    coarse_width: cw,
                    coarse_height: ch,
                    background_sigma: sigma,
                    ..Default::default()
                },
            );
            down.push(gpu.bind_buffers(
                &format!("holes_down {label} {l}"),
                &self.holes_down,
                &[&params, &colour[l - 1], &aux[l - 1], &colour[l], &aux[l]],
            ));
            up.push(gpu.bind_buffers(
                &format!("holes_up {label} {l}"),
                &self.holes_up,
                &[&params, &colour[l], &aux[l], &colour[l - 1], &aux[l - 1]],
            ));
        }
        Pyramid {
            colour,
            aux,
            down,
            up,
        }
    }

    fn resources(&self, gpu: &Gpu, width: u32, height: u32, sigma: f32) -> Arc<ViewResources> {
        let mut pool = self.pool.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((_, r)) = pool.iter().find(|(k, _)| *k == (width, height)) {
            return Arc::clone(r);
        }
        let n = width as u64 * height as u64;
        let sizes = hole_level_sizes(width, height);
        let holes = self.pyramid(gpu, "holes", &sizes, sigma);
        let diff = self.pyramid(gpu, "colour transfer", &sizes, sigma);
        let r = Arc::new(ViewResources {
            keys: gpu.storage_buffer("views keys", n * 2 * 4),
            key_ranges: gpu.storage_buffer("views key ranges", n * 2 * 4),
            key_ranges_rows: gpu.storage_buffer("views key ranges rows", n * 2 * 4),
            packed_images: gpu.storage_buffer("views packed images", n * 2 * 8),
            depth: gpu.storage_buffer("views depth", n * 4),
            accum_colour_a: gpu.storage_buffer("views accum colour A", n * 16),
            accum_colour_b: gpu.storage_buffer("views accum colour B", n * 16),
            accum_weights: gpu.storage_buffer("views accum weights", n * 16),
            colour: holes.colour,
            aux: holes.aux,
            sizes,
            down: holes.down,
            up: holes.up,
            diff,
            transfer: gpu.storage_buffer("views colour transfer", n * 4),
            radial_blocks: radial_blocks_buffer(gpu, width, height),
        });
        if pool.len() >= POOL_SIZE {
            pool.remove(0);
        }
        pool.push(((width, height), Arc::clone(&r)));
        r
    }

    fn record_push_pull(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        sizes: &[(u32, u32)],
        down: &[wgpu::BindGroup],
        up: &[wgpu::BindGroup],
    ) {
        pass.set_pipeline(&self.holes_down);
        for (l, bind) in down.iter().enumerate() {
            let (cw, ch) = sizes[l + 1];
            pass.set_bind_group(0, bind, &[]);
            pass.dispatch_workgroups(groups(cw, 8), groups(ch, 8), 1);
        }
        pass.set_pipeline(&self.holes_up);
        for (l, bind) in up.iter().enumerate().rev() {
            let (fw, fh) = sizes[l];
            pass.set_bind_group(0, bind, &[]);
            pass.dispatch_workgroups(groups(fw, 8), groups(fh, 8), 1);
        }
    }

    /// Records the views at every `ts[k]` into `outputs[k]` (`array<vec4<f32>>`, `width ×
    /// height`), reading only GPU buffers: nothing is read back, so a caller can chain this after
    /// its own flow passes in the same encoder.
    /// The views at every t in batches of `outputs.len()`, each batch read back through
    /// `staging` (at least `outputs.len()` views big) before the next is recorded. The first batch
    /// goes into `first`, which may already hold the work the views read (the flow); later
    /// batches get encoders of their own and reuse those results. Timestamps cover the first
    /// batch only: it holds every view unless there are many.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn render_in_batches(
        &self,
        gpu: &Gpu,
        first: wgpu::CommandEncoder,
        inputs: &ViewInputs<'_>,
        ts: &[f32],
        params: &ViewParams,
        outputs: &[&wgpu::Buffer],
        staging: &wgpu::Buffer,
        timer: &mut Timer,
    ) -> Result<(Vec<Image>, Vec<PassTiming>)> {
        let (w, h) = (inputs.width, inputs.height);
        let n = w as usize * h as usize;
        let bytes = n as u64 * 16;
        let mut views = Vec::with_capacity(ts.len());
        let mut timings = Vec::new();
        let mut first = Some(first);
        for (k, chunk) in ts.chunks(outputs.len().max(1)).enumerate() {
            let mut encoder = first.take().unwrap_or_else(|| {
                gpu.device
                    .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                        label: Some("views batch"),
                    })
            });
            let timed = k == 0;
            let batch = &outputs[..chunk.len()];
            self.record(
                gpu,
                &mut encoder,
                inputs,
                chunk,
                params,
                batch,
                timed.then_some(&mut *timer),
            )?;
            for (j, view) in batch.iter().enumerate() {
                encoder.copy_buffer_to_buffer(view, 0, staging, j as u64 * bytes, bytes);
            }
            if timed {
                timer.resolve(&mut encoder);
            }
            gpu.queue.submit([encoder.finish()]);
            let data: Vec<[f32; 4]> = gpu.map_read(staging)?;
            views.extend(unpack_images(&data[..chunk.len() * n], w, h));
            if timed {
                timings = timer.results(gpu);
            }
        }
        Ok((views, timings))
    }

    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        inputs: &ViewInputs<'_>,
        ts: &[f32],
        params: &ViewParams,
        outputs: &[&wgpu::Buffer],
        mut timer: Option<&mut Timer>,
    ) -> Result<()> {
        if ts.len() != outputs.len() {
            return Err(Error::Invalid(format!(
                "{} values of t but {} output buffers",
                ts.len(),
                outputs.len()
            )));
        }
        let r = self.prepare(
            gpu,
            encoder,
            inputs,
            ts,
            params,
            outputs,
            timer.as_deref_mut(),
        )?;
        for (&t, out) in ts.iter().zip(outputs) {
            self.record_view(
                gpu,
                encoder,
                inputs,
                &r,
                t,
                params,
                None,
                None,
                out,
                timer.as_deref_mut(),
            );
        }
        Ok(())
    }

    /// Like [`ViewPasses::record`] for one t, but each source pixel lands where `targets` says
    /// instead of at its scaled-flow position: `targets` holds, per source pixel of A and of B
    /// (`width × height` entries of `vec4<f32>` each), the target position of its centre and its
    /// local magnification m, and the pixel is splatted as ⌈m⌉² (at most 16) sub-samples over
    /// its m × m footprint. Keys, z-test, fusion by t and hole filling are those of the views; a
    /// target that is exactly the scaled-flow position with m = 1 splats exactly like a view.
    /// This is how the close-up (DESIGN §2.6) reuses the view machinery. With `radial`, the
    /// close-up's holes are first filled along the lines through its centre ([`RadialFill`]).
    /// The push-pull then fills the rest.
    #[allow(clippy::too_many_arguments)]
    pub fn record_to_targets(
        &self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        inputs: &ViewInputs<'_>,
        t: f32,
        params: &ViewParams,
        targets: [&wgpu::Buffer; 2],
        radial: Option<&RadialFill>,
        output: &wgpu::Buffer,
    ) -> Result<()> {
        let n = inputs.width as u64 * inputs.height as u64;
        for (name, buf) in ["A", "B"].iter().zip(targets) {
            if buf.size() < n * 16 {
                return Err(Error::Invalid(format!(
                    "splat targets buffer of {name} holds {} bytes, {}x{} needs {}",
                    buf.size(),
                    inputs.width,
                    inputs.height,
                    n * 16
                )));
            }
        }
        let r = self.prepare(gpu, encoder, inputs, &[t], params, &[output], None)?;
        self.record_view(
            gpu,
            encoder,
            inputs,
            &r,
            t,
            params,
            Some(targets),
            radial,
            output,
            None,
        );
        Ok(())
    }

    /// Checks the inputs and records the per-pair key pass; returns the scratch of this size.
    #[allow(clippy::too_many_arguments)]
    fn prepare(
        &self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        inputs: &ViewInputs<'_>,
        ts: &[f32],
        params: &ViewParams,
        outputs: &[&wgpu::Buffer],
        timer: Option<&mut Timer>,
    ) -> Result<Arc<ViewResources>> {
        params.validate()?;
        for &t in ts {
            check_t(t)?;
        }
        let (w, h) = (inputs.width, inputs.height);
        gpu.check_size(w, h, MAX_BINDING_BYTES_PER_PIXEL)?;
        let n = w as u64 * h as u64;
        let need = [
            ("image A", inputs.image_a, 16),
            ("image B", inputs.image_b, 16),
            ("flow A→B", inputs.flow_ab, 8),
            ("flow B→A", inputs.flow_ba, 8),
            ("confidence A→B", inputs.conf_ab, 4),
            ("confidence B→A", inputs.conf_ba, 4),
        ];
        for (name, buf, bytes) in need.iter().copied() {
            if buf.size() < n * bytes {
                return Err(Error::Invalid(format!(
                    "view input buffer '{name}' holds {} bytes, {w}x{h} needs {}",
                    buf.size(),
                    n * bytes
                )));
            }
        }
        for out in outputs {
            if out.size() < n * 16 {
                return Err(Error::Invalid(format!(
                    "view output buffer holds {} bytes, {w}x{h} needs {}",
                    out.size(),
                    n * 16
                )));
            }
        }
        let r = self.resources(gpu, w, h, params.background_sigma);
        let (gx, gy) = (groups(w, 8), groups(h, 8));

        let pair_params = gpu.uniform_buffer("splat_keys params", &params.gpu_params(w, h, 0.5));
        let keys_bind = gpu.bind_buffers(
            "splat_keys",
            &self.keys,
            &[
                &pair_params,
                inputs.flow_ab,
                inputs.flow_ba,
                inputs.conf_ab,
                inputs.conf_ba,
                &r.keys,
            ],
        );
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("splat_keys"),
                timestamp_writes: timer.and_then(|t| t.pass_writes("views splat keys")),
            });
            pass.set_pipeline(&self.keys);
            pass.set_bind_group(0, &keys_bind, &[]);
            pass.dispatch_workgroups(gx, gy, 2);
            if params.resampling == Resampling::Cubic {
                for (pipeline, src, dst) in [
                    (&self.key_range_rows, &r.keys, &r.key_ranges_rows),
                    (&self.key_range_columns, &r.key_ranges_rows, &r.key_ranges),
                ] {
                    let bind =
                        gpu.bind_buffers("splat_key_range", pipeline, &[&pair_params, src, dst]);
                    pass.set_pipeline(pipeline);
                    pass.set_bind_group(0, &bind, &[]);
                    pass.dispatch_workgroups(gx, gy, 2);
                }
                let bind = gpu.bind_buffers(
                    "views_pack_images",
                    &self.pack_images,
                    &[
                        &pair_params,
                        inputs.image_a,
                        inputs.image_b,
                        &r.packed_images,
                    ],
                );
                pass.set_pipeline(&self.pack_images);
                pass.set_bind_group(0, &bind, &[]);
                pass.dispatch_workgroups(gx, gy, 2);
            }
        }
        Ok(r)
    }

    /// The splat, fusion and hole filling of one view at t into `out`.
    #[allow(clippy::too_many_arguments)]
    fn record_view(
        &self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        inputs: &ViewInputs<'_>,
        r: &ViewResources,
        t: f32,
        params: &ViewParams,
        targets: Option<[&wgpu::Buffer; 2]>,
        radial: Option<&RadialFill>,
        out: &wgpu::Buffer,
        mut timer: Option<&mut Timer>,
    ) {
        let (w, h) = (inputs.width, inputs.height);
        let n = w as u64 * h as u64;
        let (gx, gy) = (groups(w, 8), groups(h, 8));
        let mut gpu_params = params.gpu_params(w, h, t);
        gpu_params.opaque = inputs.opaque as u32;
        let mode = AccumulateMode::of(&gpu_params).index();
        let (depth_pipeline, accumulate_pipeline) = match targets {
            Some(_) => (&self.depth_targets, &self.accumulate_targets[mode]),
            None => (&self.depth, &self.accumulate[mode]),
        };
        let u = gpu.uniform_buffer("views params", &gpu_params);
        let mut depth_buffers = vec![&u, inputs.flow_ab, inputs.flow_ba, &r.keys, &r.depth];
        let mut accum_buffers = vec![
            &u,
            inputs.image_a,
            inputs.image_b,
            inputs.flow_ab,
            inputs.flow_ba,
            &r.keys,
            &r.depth,
            &r.accum_colour_a,
            &r.accum_colour_b,
            &r.accum_weights,
        ];
        // The targets are the last bindings, used by the `targets` entry points alone.
        if let Some(targets) = targets {
            depth_buffers.extend(targets);
            accum_buffers.extend(targets);
        }
        let depth_bind = gpu.bind_buffers("splat_depth", depth_pipeline, &depth_buffers);
        let accum_bind = gpu.bind_buffers("splat_accumulate", accumulate_pipeline, &accum_buffers);
        let fuse_bind = gpu.bind_buffers(
            "fuse_views",
            &self.fuse,
            &[
                &u,
                &r.depth,
                &r.accum_colour_a,
                &r.accum_colour_b,
                &r.accum_weights,
                &r.colour[0],
                &r.aux[0],
                &r.diff.colour[0],
                &r.diff.aux[0],
                &r.transfer,
                &r.packed_images,
                &r.keys,
                &r.key_ranges,
            ],
        );
        let transfer_bind = gpu.bind_buffers(
            "fuse_colour_transfer",
            &self.transfer,
            &[&u, &r.diff.colour[0], &r.transfer, &r.colour[0]],
        );
        encoder.clear_buffer(&r.depth, 0, None);
        for accum in [&r.accum_colour_a, &r.accum_colour_b, &r.accum_weights] {
            encoder.clear_buffer(accum, 0, None);
        }
        // One compute pass per stage, so each gets its own timestamps.
        {
            let mut pass = timed_pass(encoder, "views splat depth", timer.as_deref_mut());
            pass.set_pipeline(depth_pipeline);
            pass.set_bind_group(0, &depth_bind, &[]);
            pass.dispatch_workgroups(gx, gy, 2);
        }
        {
            let mut pass = timed_pass(encoder, "views splat accumulate", timer.as_deref_mut());
            pass.set_pipeline(accumulate_pipeline);
            pass.set_bind_group(0, &accum_bind, &[]);
            pass.dispatch_workgroups(gx, gy, 2);
        }
        {
            let mut pass = timed_pass(encoder, "views fuse", timer.as_deref_mut());
            pass.set_pipeline(&self.fuse);
            pass.set_bind_group(0, &fuse_bind, &[]);
            pass.dispatch_workgroups(gx, gy, 1);
        }
        {
            let mut pass = timed_pass(encoder, "views colour transfer", timer.as_deref_mut());
            self.record_push_pull(&mut pass, &r.sizes, &r.diff.down, &r.diff.up);
            pass.set_pipeline(&self.transfer);
            pass.set_bind_group(0, &transfer_bind, &[]);
            pass.dispatch_workgroups(gx, gy, 1);
        }
        if let Some(fill) = radial {
            // The colour transfer is done with the difference pyramid: its finest level holds
            // the copy that the search reads, so that no invocation sees another's output.
            encoder.copy_buffer_to_buffer(&r.colour[0], 0, &r.diff.colour[0], 0, n * 16);
            encoder.copy_buffer_to_buffer(&r.aux[0], 0, &r.diff.aux[0], 0, n * 8);
            let u = gpu.uniform_buffer("holes_radial params", &fill.gpu_params(w, h, params));
            let buffers = [
                &u,
                &r.diff.colour[0],
                &r.diff.aux[0],
                &r.colour[0],
                &r.aux[0],
                &r.radial_blocks,
            ];
            let [mark, fill] = [&self.holes_radial_blocks, &self.holes_radial]
                .map(|pipeline| gpu.bind_buffers("holes_radial", pipeline, &buffers));
            let mut pass = timed_pass(encoder, "views radial fill", timer.as_deref_mut());
            let [bx, by] = radial_block_groups(w, h);
            pass.set_pipeline(&self.holes_radial_blocks);
            pass.set_bind_group(0, &mark, &[]);
            pass.dispatch_workgroups(bx, by, 1);
            pass.set_pipeline(&self.holes_radial);
            pass.set_bind_group(0, &fill, &[]);
            pass.dispatch_workgroups(gx, gy, 1);
        }
        {
            let mut pass = timed_pass(encoder, "views hole filling", timer);
            self.record_push_pull(&mut pass, &r.sizes, &r.down, &r.up);
        }
        encoder.copy_buffer_to_buffer(&r.colour[0], 0, out, 0, n * 16);
    }
}

/// Checks two images and their flows (and confidences, where given) against each other: the
/// shared input contract of the views and the close-up.
pub(crate) fn check_flow_inputs(
    a: &Image,
    b: &Image,
    flow_ab: &FlowField,
    flow_ba: &FlowField,
    conf_ab: Option<&[f32]>,
    conf_ba: Option<&[f32]>,
) -> Result<()> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::Invalid(format!(
            "images differ in size: {}x{} and {}x{}",
            a.width, a.height, b.width, b.height
        )));
    }
    let n = a.width as usize * a.height as usize;
    if n == 0 {
        return Err(Error::Invalid("image has no pixels".into()));
    }
    if a.pixels.len() != n || b.pixels.len() != n {
        return Err(Error::Invalid(
            "image pixel count does not match its size".into(),
        ));
    }
    for (name, f) in [("A→B", flow_ab), ("B→A", flow_ba)] {
        if (f.width, f.height) != (a.width, a.height) || f.vectors.len() != n {
            return Err(Error::Invalid(format!(
                "flow {name} is {}x{} but the images are {}x{}",
                f.width, f.height, a.width, a.height
            )));
        }
        if f.vectors.iter().flatten().any(|v| !v.is_finite()) {
            return Err(Error::Invalid(format!("flow {name} holds NaN or Inf")));
        }
    }
    for (name, c) in [("A→B", conf_ab), ("B→A", conf_ba)] {
        if let Some(c) = c {
            if c.len() != n {
                return Err(Error::Invalid(format!(
                    "confidence {name} has {} values for {n} pixels",
                    c.len()
                )));
            }
        }
    }
    Ok(())
}

/// Host inputs of the views or the close-up uploaded to the GPU (confidence 1 where none is
/// given, e.g. for ground-truth flow).
pub(crate) struct UploadedInputs {
    pub image_a: wgpu::Buffer,
    pub image_b: wgpu::Buffer,
    pub flow_ab: wgpu::Buffer,
    pub flow_ba: wgpu::Buffer,
    pub conf_ab: wgpu::Buffer,
    pub conf_ba: wgpu::Buffer,
    pub width: u32,
    pub height: u32,
    pub opaque: bool,
}

impl UploadedInputs {
    pub fn new(
        gpu: &Gpu,
        a: &Image,
        b: &Image,
        flows: [&FlowField; 2],
        confidences: [Option<&[f32]>; 2],
    ) -> Self {
        let ones = vec![1.0f32; a.pixels.len()];
        Self {
            image_a: gpu.storage_buffer_init("image A", &a.pixels),
            image_b: gpu.storage_buffer_init("image B", &b.pixels),
            flow_ab: gpu.storage_buffer_init("flow A→B", &flows[0].vectors),
            flow_ba: gpu.storage_buffer_init("flow B→A", &flows[1].vectors),
            conf_ab: gpu.storage_buffer_init("confidence A→B", confidences[0].unwrap_or(&ones)),
            conf_ba: gpu.storage_buffer_init("confidence B→A", confidences[1].unwrap_or(&ones)),
            width: a.width,
            height: a.height,
            opaque: both_opaque(a, b),
        }
    }

    pub fn inputs(&self) -> ViewInputs<'_> {
        ViewInputs {
            image_a: &self.image_a,
            image_b: &self.image_b,
            flow_ab: &self.flow_ab,
            flow_ba: &self.flow_ba,
            conf_ab: &self.conf_ab,
            conf_ba: &self.conf_ba,
            width: self.width,
            height: self.height,
            opaque: self.opaque,
        }
    }
}

impl Renderer {
    /// The radial fill alone on a fused close-up given as host data (`colour` and
    /// (coverage, parallax) per pixel, `width × height` row-major): what
    /// [`reference::cpu_radial_fill`] computes, for tests and diagnostics.
    pub fn radial_fill(
        &self,
        colour: &[[f32; 4]],
        aux: &[[f32; 2]],
        params: &RadialFillParams,
    ) -> Result<reference::FusedPixels> {
        let (w, h) = (params.width, params.height);
        let n = w as usize * h as usize;
        if n == 0 || colour.len() != n || aux.len() != n {
            return Err(Error::Invalid(format!(
                "radial fill input of {} colours and {} aux values does not match {w}x{h}",
                colour.len(),
                aux.len()
            )));
        }
        let gpu = self.gpu();
        gpu.check_size(w, h, MAX_BINDING_BYTES_PER_PIXEL)?;
        let vp = self.pass_set::<ViewPasses>()?;
        let colour_in = gpu.storage_buffer_init("radial fill colour in", colour);
        let aux_in = gpu.storage_buffer_init("radial fill aux in", aux);
        let colour_out = gpu.storage_buffer_init("radial fill colour out", colour);
        let aux_out = gpu.storage_buffer_init("radial fill aux out", aux);
        let u = gpu.uniform_buffer("holes_radial params", params);
        let blocks = radial_blocks_buffer(gpu, w, h);
        let buffers = [&u, &colour_in, &aux_in, &colour_out, &aux_out, &blocks];
        let [mark, bind] = [&vp.holes_radial_blocks, &vp.holes_radial]
            .map(|pipeline| gpu.bind_buffers("holes_radial", pipeline, &buffers));
        let [bx, by] = radial_block_groups(w, h);
        gpu.submit_pass(
            "holes_radial blocks",
            &vp.holes_radial_blocks,
            &mark,
            [bx, by, 1],
            &[],
        );
        gpu.submit_pass(
            "holes_radial",
            &vp.holes_radial,
            &bind,
            [groups(w, 8), groups(h, 8), 1],
            &[],
        );
        let mut colour: Vec<[f32; 4]> = gpu.read_buffer(&colour_out)?;
        let mut aux: Vec<[f32; 2]> = gpu.read_buffer(&aux_out)?;
        colour.truncate(n);
        aux.truncate(n);
        Ok((colour, aux))
    }

    /// Virtual views at every t from two images and their flows both ways (confidence 1 where
    /// none is given, e.g. for ground-truth flow). Uploads once, records every t into one
    /// encoder, reads back once at the end.
    #[allow(clippy::too_many_arguments)]
    pub fn views_from_flow(
        &self,
        a: &Image,
        b: &Image,
        flow_ab: &FlowField,
        flow_ba: &FlowField,
        conf_ab: Option<&[f32]>,
        conf_ba: Option<&[f32]>,
        ts: &[f32],
        params: &ViewParams,
    ) -> Result<Vec<Image>> {
        self.views_from_flow_timed(a, b, flow_ab, flow_ba, conf_ab, conf_ba, ts, params)
            .map(|(views, _)| views)
    }

    /// [`Renderer::views_from_flow`] with the GPU time of each stage (empty without timestamp
    /// queries).
    #[allow(clippy::too_many_arguments)]
    pub fn views_from_flow_timed(
        &self,
        a: &Image,
        b: &Image,
        flow_ab: &FlowField,
        flow_ba: &FlowField,
        conf_ab: Option<&[f32]>,
        conf_ba: Option<&[f32]>,
        ts: &[f32],
        params: &ViewParams,
    ) -> Result<(Vec<Image>, Vec<PassTiming>)> {
        check_flow_inputs(a, b, flow_ab, flow_ba, conf_ab, conf_ba)?;
        if ts.is_empty() {
            return Err(Error::Invalid("no values of t".into()));
        }
        for &t in ts {
            check_t(t)?;
        }
        params.validate()?;
        let (w, h) = (a.width, a.height);
        let gpu = self.gpu();
        gpu.check_size(w, h, MAX_BINDING_BYTES_PER_PIXEL)?;
        let passes = self.pass_set::<ViewPasses>()?;
        let n = w as usize * h as usize;
        let uploaded = UploadedInputs::new(gpu, a, b, [flow_ab, flow_ba], [conf_ab, conf_ba]);
        let bytes = n as u64 * 16;
        let batch = views_per_batch(gpu, n as u64).min(ts.len());
        let outputs: Vec<wgpu::Buffer> = (0..batch)
            .map(|k| gpu.storage_buffer(&format!("view {k}"), bytes))
            .collect();
        let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("views readback"),
            size: bytes * batch as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let out_refs: Vec<&wgpu::Buffer> = outputs.iter().collect();
        let encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("views"),
            });
        let mut timer = passes.timer.lock().unwrap_or_else(|p| p.into_inner());
        timer.reset();
        passes.render_in_batches(
            gpu,
            encoder,
            &uploaded.inputs(),
            ts,
            params,
            &out_refs,
            &staging,
            &mut timer,
        )
    }
}

/// Most bytes one batch of views may hold on the GPU and in its readback buffer. Many views of
/// a large frame (69 at 1920×1080 is 2.3 GB) would exceed the adapter's largest buffer
/// (2 GiB on lavapipe) and double the memory peak; they are rendered and read back in batches
/// of this size instead.
const VIEW_BATCH_BYTES: u64 = 512 << 20;

/// How many views of `pixels` pixels one batch holds (at least one).
pub(crate) fn views_per_batch(gpu: &Gpu, pixels: u64) -> usize {
    let budget = VIEW_BATCH_BYTES.min(gpu.limits.max_buffer_size);
    (budget / (pixels * 16).max(1)).max(1) as usize
}

/// Images of `width` × `height` read back one after another in one buffer.
pub(crate) fn unpack_images(data: &[[f32; 4]], width: u32, height: u32) -> Vec<Image> {
    let n = width as usize * height as usize;
    data.chunks_exact(n)
        .map(|px| Image {
            width,
            height,
            pixels: px.to_vec(),
        })
        .collect()
}

/// The paper's Fig. 4 diagnostic: view k with channel k mod 3 set to 1 (R on the first, G on the
/// second, B on the third, …), then all averaged, so each view's edges show in its own colour.
pub fn overlay_fig4(views: &[Image]) -> Result<Image> {
    let first = views
        .first()
        .ok_or_else(|| Error::Invalid("no views to overlay".into()))?;
    if views
        .iter()
        .any(|v| (v.width, v.height) != (first.width, first.height))
    {
        return Err(Error::Invalid("views to overlay differ in size".into()));
    }
    let mut out = Image::filled(first.width, first.height, [0.0, 0.0, 0.0, 1.0]);
    let k = views.len() as f32;
    for (vi, v) in views.iter().enumerate() {
        for (o, p) in out.pixels.iter_mut().zip(&v.pixels) {
            for c in 0..3 {
                let value = if c == vi % 3 { 1.0 } else { p[c] };
                o[c] += value / k;
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accumulate_modes_are_listed_in_index_order_and_follow_the_params() {
        for (i, mode) in AccumulateMode::ALL.iter().enumerate() {
            assert_eq!(mode.index(), i, "{mode:?}");
        }
        for resample in [0, 1] {
            for opaque in [0, 1] {
                for fusion_confidence in [0.0, 0.5] {
                    let params = ViewPassParams {
                        resample,
                        opaque,
                        fusion_confidence,
                        ..Default::default()
                    };
                    let mode = AccumulateMode::of(&params);
                    assert_eq!(mode.resample, resample != 0);
                    // Resampling adds no alpha sum, opaque inputs need none.
                    assert_eq!(mode.alpha_sum, resample == 0 && opaque == 0);
                    assert_eq!(mode.confidence_sum, fusion_confidence > 0.0);
                    assert_eq!(AccumulateMode::ALL[mode.index()], mode);
                }
            }
        }
    }
}

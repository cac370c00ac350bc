//! Close-ups by flow-driven radial stretch (DESIGN §2.6; the paper's §3 and Fig. 5).
//!
//! A camera dollied towards the point under c magnifies a surface at depth Z about c by
//! `Z / (Z − d)`; parallax is proportional to 1/Z, so with nearness `n = parallax / parallax(c)`
//! and zoom s (the magnification at c's depth) each pixel's magnification is
//! `m = 1 / (1 − n (1 − 1/s))`. Per source pixel of A (flow F_AB) and of B (flow F_BA), on the GPU:
//! parallax along the baseline direction, depth layers by parallax thresholds, a closing of the
//! layers (the area enclosed by a near object's edge joins it), parallax smoothed within layers
//! and not across them (nor across two surfaces of one layer: only parallax within the depth
//! test's tolerance of a pixel's own is averaged into it), m clamped where the dolly would reach
//! the surface, and the target `c + m (q − c)` with q the pixel's position in the view at t. The
//! view passes then splat both images to those targets with their z-test, fuse them by t and
//! fill the holes: first along the lines through c from the farther of the two surfaces that
//! bound them there ([`RadialFill`]), then from the background side
//! ([`ViewPasses::record_to_targets`]).
//!
//! Three tiny reductions go through the host, each one small histogram read back once: the
//! direction histogram (baseline direction and the largest |F|), the parallax histogram (layer
//! thresholds) and the histogram of parallax around c (its median is parallax(c)).

use std::time::Instant;

use crate::error::{Error, Result};
use crate::eval::scene_eval::{EvalRow, SceneData};
use crate::flow::{FlowOutput, FlowParams};
use crate::gpu::{groups, Gpu, GpuError};
use crate::gpu_data::ZoomPassParams;
use crate::render::{PassSet, Renderer};
use crate::types::{FlowField, Image, Mask};
use crate::views::{check_t, RadialFill, ViewParams, ViewPasses};

/// Largest zoom accepted (and smallest: above 0).
pub const ZOOM_MAX: f32 = 8.0;
/// Angle bins of the direction histogram (keep in sync with `DIR_BINS` in
/// shaders/shared/zoom_params.wgsl).
const DIR_BINS: usize = 256;
/// Flow shorter than this (px) does not vote for the direction (keep in sync with
/// `DIR_MIN_FLOW`).
const DIR_MIN_FLOW: f32 = 0.5;
/// Bins of the parallax histograms over [−max |F|, max |F|].
pub const PARALLAX_BINS: u32 = 4096;
/// Weight of a pixel in the parallax histogram off any ramp between two surfaces; one on a ramp
/// (keep in sync with `HIST_STEPS` in shaders/zoom_parallax.wgsl). At most 2 · 16 a pixel (A's
/// and B's): a u32 bin overflows only past 134 million pixels, all of one parallax.
pub const HIST_STEPS: u32 = 16;
/// The step (px) that a ramp pixel's parallax clears above one opposite neighbour's and below
/// the other's: the histogram's blur in [`layer_thresholds`] (keep in sync with `RAMP_STEP_PX`
/// in shaders/zoom_parallax.wgsl).
const RAMP_STEP_PX: f32 = 0.25;
/// At most this many layer thresholds (8 layers) fit the uniform block.
const MAX_THRESHOLDS: usize = 8;
/// A valley between two parallax peaks separates layers when the smoothed histogram there falls
/// below this share of the lower peak. Estimated flow smears a motion boundary over a few
/// pixels, which puts a floor of in-between parallax under the valley: thin foreground (poles,
/// wires) then fills it to just above half of its own peak (`thin`), so half would merge it
/// into the background.
const VALLEY_DEPTH: f64 = 0.7;
/// A local maximum of the smoothed parallax histogram whose valleys on both sides stay above
/// this share of its own height is a wiggle in the in-between parallax, not a layer: judged as
/// one, both its valleys would be shallow relative to it, and the deep valley it sits in (the
/// boundary between its neighbours) would be lost (`layers` at 160×120 lost its post that way).
const WIGGLE_FLOOR: f64 = 0.9;
/// A pixel whose parallax agrees (within [`ZoomParams::agree_px`] / `agree_rel`) with less than
/// this share of its layer's smoothing weight around it is an outlier of its layer and takes the
/// mean of all of it (keep in sync with `AGREE_SHARE` in shaders/shared/zoom_params.wgsl).
const AGREE_SHARE: f32 = 0.25;

/// What to synthesise and how.
#[derive(Clone, Debug, PartialEq)]
pub struct ZoomParams {
    /// Magnification at the depth of the surface under the centre, in (0, [`ZOOM_MAX`]].
    pub s: f32,
    /// Zoom centre in the view at t (pixel coordinates, (0, 0) the top-left corner); `None`:
    /// the image centre.
    pub centre: Option<[f32; 2]>,
    /// Position of the virtual view the close-up starts from.
    pub t: f32,
    /// Half-width (px) of the closing of the depth layers; `None`: 1/80 of the short side.
    pub closing_radius: Option<u32>,
    /// Half-width (px) of the within-layer smoothing of the parallax; `None`: 1/60 of the short
    /// side.
    pub smooth_radius: Option<u32>,
    /// Radius (px) around the centre whose median parallax is parallax(c); `None`: 1/64 of the
    /// short side, at least 2.
    pub centre_radius: Option<f32>,
    /// Magnification beyond which a pixel is clamped (and the clamp reported): the dolly would
    /// reach or pass its surface. Raised to s where it is smaller.
    pub max_magnification: f32,
    /// Smallest fraction of the pixels a parallax layer must hold to get its own threshold.
    /// A pole of a few pixels across the frame holds well under 1 %: at 1 % `thin`'s pole and
    /// wire shared a layer whenever the flow beside them was clean (README).
    pub min_layer_fraction: f32,
    /// Members of a layer count towards a pixel's smoothed parallax only within
    /// max(`agree_px`, `agree_rel` · |p|) of its own parallax p (and the plane fit stays within
    /// that of their mean): two surfaces of one layer further apart than that stay apart.
    pub agree_px: f32,
    /// The relative part of that tolerance (see `agree_px`).
    pub agree_rel: f32,
    /// Ridge on the slopes of the within-layer plane fit (offsets over the radius, per unit of
    /// weight); negative: the members' mean instead of a plane.
    pub fit_ridge: f32,
    /// Fill the holes the zoom opens along the lines through the centre first
    /// ([`RadialFill`]); `false`: the background-biased push-pull alone, as in the views.
    pub radial_fill: bool,
}

impl Default for ZoomParams {
    fn default() -> Self {
        Self {
            s: 2.0,
            centre: None,
            t: 0.5,
            closing_radius: None,
            smooth_radius: None,
            centre_radius: None,
            max_magnification: 8.0,
            min_layer_fraction: 0.005,
            // Until stop 33 the views' depth-test tolerance (2 px, 10 %), which is meant to
            // blend the splats of one surface; the smoothing is there to keep surfaces apart.
            agree_px: 1.25,
            agree_rel: 0.05,
            fit_ridge: 0.05,
            radial_fill: true,
        }
    }
}

/// Checks a zoom factor: a number in (0, [`ZOOM_MAX`]].
pub fn check_zoom(s: f32) -> Result<()> {
    if !(s.is_finite() && s > 0.0 && s <= ZOOM_MAX) {
        return Err(Error::Invalid(format!(
            "zoom {s} is outside (0, {ZOOM_MAX}]"
        )));
    }
    Ok(())
}

/// Checks a zoom centre against an image size: inside `[0, width] × [0, height]`.
pub fn check_centre(c: [f32; 2], width: u32, height: u32) -> Result<()> {
    let inside = |v: f32, hi: u32| v.is_finite() && (0.0..=hi as f32).contains(&v);
    if !(inside(c[0], width) && inside(c[1], height)) {
        return Err(Error::Invalid(format!(
            "zoom centre ({}, {}) is outside the {width}x{height} image",
            c[0], c[1]
        )));
    }
    Ok(())
}

impl ZoomParams {
    pub fn validate(&self, width: u32, height: u32) -> Result<()> {
        check_zoom(self.s)?;
        check_t(self.t)?;
        check_centre(self.centre_or_default(width, height), width, height)?;
        if !(self.max_magnification.is_finite() && self.max_magnification > 1.0) {
            return Err(Error::Invalid(
                "zoom: max magnification must be a number above 1".into(),
            ));
        }
        if let Some(r) = self.centre_radius {
            if !(r.is_finite() && r > 0.0) {
                return Err(Error::Invalid(
                    "zoom: centre radius must be a positive number".into(),
                ));
            }
        }
        if !(self.agree_px.is_finite()
            && self.agree_px >= 0.0
            && self.agree_rel.is_finite()
            && self.agree_rel >= 0.0)
        {
            return Err(Error::Invalid(
                "zoom: agreement tolerances must be non-negative numbers".into(),
            ));
        }
        if !self.fit_ridge.is_finite() {
            return Err(Error::Invalid(
                "zoom: fit ridge must be a finite number (negative: the mean)".into(),
            ));
        }
        if !(self.min_layer_fraction.is_finite() && (0.0..1.0).contains(&self.min_layer_fraction)) {
            return Err(Error::Invalid(
                "zoom: min layer fraction must be in [0, 1)".into(),
            ));
        }
        Ok(())
    }

    pub fn centre_or_default(&self, width: u32, height: u32) -> [f32; 2] {
        self.centre
            .unwrap_or([width as f32 / 2.0, height as f32 / 2.0])
    }
}

/// A close-up and what went into it.
#[derive(Clone, Debug)]
pub struct ZoomOutput {
    /// The close-up.
    pub image: Image,
    /// The view at t magnified in 2-D by s about the centre (the paper's baseline).
    pub simple: Image,
    /// 50 % blend of `simple` and `image` (the paper's Fig. 5c).
    pub overlay: Image,
    /// The view at t the close-up starts from.
    pub view: Image,
    /// Foreground of A (every parallax layer nearer than the farthest, after the closing), in
    /// A's pixel grid.
    pub mask: Mask,
    /// Whether some pixel's magnification was clamped because the dolly would reach or pass its
    /// surface.
    pub clamped: bool,
    /// Source pixels (of A and B together) clamped at the maximum magnification.
    pub clamped_pixels: u64,
    pub centre: [f32; 2],
    /// Unit baseline direction found from the flow.
    pub direction: [f32; 2],
    /// Parallax (px, along the direction) of the surface under the centre; 0 when the flow
    /// shows no parallax at all, in which case every pixel gets nearness 1 (simple
    /// magnification).
    pub parallax_centre: f32,
    /// Parallax thresholds between the depth layers.
    pub thresholds: Vec<f32>,
    /// A's parallax (px along `direction`) after the region-guided smoothing within the closed
    /// layers, in A's pixel grid: nearness is this over `parallax_centre`.
    pub parallax: Vec<f32>,
}

/// The pipelines of the close-up passes, created once per renderer.
pub struct ZoomPasses {
    direction: wgpu::ComputePipeline,
    parallax: wgpu::ComputePipeline,
    layers: wgpu::ComputePipeline,
    closing: wgpu::ComputePipeline,
    smooth_rows: wgpu::ComputePipeline,
    smooth_columns: wgpu::ComputePipeline,
    magnification: wgpu::ComputePipeline,
    simple_overlay: wgpu::ComputePipeline,
}

impl PassSet for ZoomPasses {
    fn create(gpu: &Gpu) -> std::result::Result<Self, GpuError> {
        Ok(Self {
            direction: gpu.compute_pipeline("zoom_flow_direction", "main")?,
            parallax: gpu.compute_pipeline("zoom_parallax", "main")?,
            layers: gpu.compute_pipeline("zoom_layers", "main")?,
            closing: gpu.compute_pipeline("zoom_layer_closing", "main")?,
            smooth_rows: gpu.compute_pipeline("zoom_smooth_rows", "main")?,
            smooth_columns: gpu.compute_pipeline("zoom_smooth_columns", "main")?,
            magnification: gpu.compute_pipeline("zoom_magnification", "main")?,
            simple_overlay: gpu.compute_pipeline("zoom_simple_overlay", "main")?,
        })
    }
}

/// Binds `buffers` in binding order and records one dispatch of `pipeline` over `size` pixels
/// (z: planes) into `encoder`.
fn run_pass(
    gpu: &Gpu,
    encoder: &mut wgpu::CommandEncoder,
    label: &str,
    pipeline: &wgpu::ComputePipeline,
    buffers: &[&wgpu::Buffer],
    size: (u32, u32, u32),
) {
    let bind = gpu.bind_buffers(label, pipeline, buffers);
    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some(label),
        timestamp_writes: None,
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, &bind, &[]);
    pass.dispatch_workgroups(groups(size.0, 8), groups(size.1, 8), size.2);
}

fn encoder(gpu: &Gpu, label: &str) -> wgpu::CommandEncoder {
    gpu.device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) })
}

/// The baseline direction from the angle histogram: the peak of three neighbouring bins,
/// refined by their counts. `None` when no pixel moved enough to vote.
pub fn direction_from_histogram(counts: &[u32]) -> Option<[f32; 2]> {
    let k = counts.len();
    let at = |i: isize| counts[i.rem_euclid(k as isize) as usize] as f64;
    let (best, mass) = (0..k as isize)
        .map(|i| (i, at(i - 1) + at(i) + at(i + 1)))
        .fold((0, 0.0), |acc, x| if x.1 > acc.1 { x } else { acc });
    if mass <= 0.0 {
        return None;
    }
    let offset = (at(best + 1) - at(best - 1)) / mass;
    let turn = (best as f64 + 0.5 + offset) / k as f64;
    let angle = turn * std::f64::consts::TAU - std::f64::consts::PI;
    Some([angle.cos() as f32, angle.sin() as f32])
}

/// The value below which half the histogram's mass lies, interpolated within its bin; `None`
/// for an empty histogram.
pub fn histogram_median(counts: &[u32], lo: f32, hi: f32) -> Option<f32> {
    let total: u64 = counts.iter().map(|&c| c as u64).sum();
    if total == 0 {
        return None;
    }
    let half = total as f64 / 2.0;
    let width = (hi - lo) as f64 / counts.len() as f64;
    let mut below = 0.0;
    for (b, &c) in counts.iter().enumerate() {
        let c = c as f64;
        if below + c >= half && c > 0.0 {
            let frac = (half - below) / c;
            return Some((lo as f64 + (b as f64 + frac) * width) as f32);
        }
        below += c;
    }
    Some(hi)
}

/// Parallax along `direction` as shaders/zoom_parallax.wgsl computes it: A's pixels' F_AB·d,
/// then B's −F_BA·d.
fn cpu_parallax(flow_ab: &FlowField, flow_ba: &FlowField, direction: [f32; 2]) -> Vec<f32> {
    let along = |v: [f32; 2]| v[0] * direction[0] + v[1] * direction[1];
    let a = flow_ab.vectors.iter().map(|&v| along(v));
    let b = flow_ba.vectors.iter().map(|&v| along([-v[0], -v[1]]));
    a.chain(b).collect()
}

/// Plain-Rust reference of the parallax histogram of shaders/zoom_parallax.wgsl: the parallax of
/// [`cpu_parallax`] in `bins` bins over [−`range`, `range`], each pixel counting `HIST_STEPS`, or
/// one where its parallax lies between those of two opposite neighbours of its image (row,
/// column or diagonal; the border replicated) by more than `RAMP_STEP_PX` on both sides.
pub fn cpu_parallax_histogram(
    flow_ab: &FlowField,
    flow_ba: &FlowField,
    direction: [f32; 2],
    range: f32,
    bins: u32,
) -> Vec<u32> {
    let (w, h) = (flow_ab.width as i32, flow_ab.height as i32);
    let parallax = cpu_parallax(flow_ab, flow_ba, direction);
    let mut counts = vec![0u32; bins as usize];
    let (lo, hi) = (-range, range);
    for plane in parallax.chunks_exact((w * h) as usize) {
        let at = |x: i32, y: i32| plane[(y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize];
        for y in 0..h {
            for x in 0..w {
                let p = at(x, y);
                let ramp = [(1, 0), (0, 1), (1, 1), (1, -1)].iter().any(|&(ox, oy)| {
                    let (a, b) = (at(x - ox, y - oy), at(x + ox, y + oy));
                    p - a.min(b) > RAMP_STEP_PX && a.max(b) - p > RAMP_STEP_PX
                });
                let f = (p - lo) / (hi - lo).max(1.0e-6) * bins as f32;
                let bin = f.clamp(0.0, bins as f32 - 1.0) as usize;
                counts[bin] += if ramp { 1 } else { HIST_STEPS };
            }
        }
    }
    counts
}

/// Thresholds between depth layers from the parallax histogram: the deepest point between each
/// two neighbouring peaks of the smoothed histogram, where both peaks hold at least
/// `min_fraction` of the (weighted) pixels and the valley is below `VALLEY_DEPTH` (0.7) of the
/// lower peak, after dropping the wiggles (`WIGGLE_FLOOR`). At most `MAX_THRESHOLDS` (8; the
/// deepest valleys), ascending.
pub fn layer_thresholds(counts: &[u32], lo: f32, hi: f32, min_fraction: f32) -> Vec<f32> {
    let k = counts.len();
    let total: f64 = counts.iter().map(|&c| c as f64).sum();
    if k < 3 || total <= 0.0 {
        return Vec::new();
    }
    let bin_px = (hi - lo) as f64 / k as f64;
    // A quarter pixel of blur: parallax layers closer than that are one layer to the flow.
    let sigma = (0.25 / bin_px).max(2.0);
    let reach = (3.0 * sigma).ceil() as isize;
    let kernel: Vec<f64> = (-reach..=reach)
        .map(|d| (-(d as f64).powi(2) / (2.0 * sigma * sigma)).exp())
        .collect();
    let ksum: f64 = kernel.iter().sum();
    let smooth: Vec<f64> = (0..k as isize)
        .map(|i| {
            let mut s = 0.0;
            for (j, wt) in kernel.iter().enumerate() {
                let b = i + j as isize - reach;
                if (0..k as isize).contains(&b) {
                    s += wt * counts[b as usize] as f64;
                }
            }
            s / ksum
        })
        .collect();
    let mass_near = |i: usize| -> f64 {
        let a = i.saturating_sub(reach as usize);
        let b = (i + reach as usize + 1).min(k);
        counts[a..b].iter().map(|&c| c as f64).sum()
    };
    let peaks: Vec<usize> = (0..k)
        .filter(|&i| {
            let left = if i == 0 { -1.0 } else { smooth[i - 1] };
            let right = if i + 1 == k { -1.0 } else { smooth[i + 1] };
            smooth[i] > 0.0
                && smooth[i] >= left
                && smooth[i] > right
                && mass_near(i) >= min_fraction as f64 * total
        })
        .collect();
    // The deepest point between two peaks and its height.
    let valley = |p: usize, q: usize| -> (usize, f64) {
        (p..=q)
            .map(|i| (i, smooth[i]))
            .fold((p, f64::MAX), |acc, x| if x.1 < acc.1 { x } else { acc })
    };
    // Wiggles go first, the lowest first, until none is left.
    let mut peaks = peaks;
    loop {
        let wiggle = (1..peaks.len().saturating_sub(1))
            .filter(|&j| {
                let floor = valley(peaks[j - 1], peaks[j])
                    .1
                    .min(valley(peaks[j], peaks[j + 1]).1);
                floor >= WIGGLE_FLOOR * smooth[peaks[j]]
            })
            .min_by(|&a, &b| smooth[peaks[a]].total_cmp(&smooth[peaks[b]]));
        match wiggle {
            Some(j) => {
                peaks.remove(j);
            }
            None => break,
        }
    }
    let mut valleys: Vec<(f64, usize)> = Vec::new();
    for pair in peaks.windows(2) {
        let (p, q) = (pair[0], pair[1]);
        let (v, depth) = valley(p, q);
        let lower = smooth[p].min(smooth[q]);
        if depth < VALLEY_DEPTH * lower {
            valleys.push((depth / lower, v));
        }
    }
    valleys.sort_by(|a, b| a.0.total_cmp(&b.0));
    valleys.truncate(MAX_THRESHOLDS);
    let mut out: Vec<f32> = valleys
        .iter()
        .map(|&(_, v)| (lo as f64 + (v as f64 + 0.5) * bin_px) as f32)
        .collect();
    out.sort_by(f32::total_cmp);
    out
}

/// An image read back from a buffer of `w`·`h` RGBA pixels. Each output comes back on its own:
/// one buffer of all four would be 64 bytes a pixel, past the largest buffer some adapters
/// allow at sizes their binding limit admits.
fn read_image(gpu: &Gpu, buffer: &wgpu::Buffer, w: u32, h: u32) -> Result<Image> {
    let pixels: Vec<[f32; 4]> = gpu.read_buffer(buffer)?;
    if pixels.len() != w as usize * h as usize {
        return Err(Error::Invalid("zoom readback has the wrong size".into()));
    }
    Ok(Image {
        width: w,
        height: h,
        pixels,
    })
}

impl Renderer {
    /// The close-up from two images and their flows both ways (confidence 1 where none is
    /// given, e.g. for ground-truth flow).
    #[allow(clippy::too_many_arguments)]
    pub fn zoom_from_flow(
        &self,
        a: &Image,
        b: &Image,
        flow_ab: &FlowField,
        flow_ba: &FlowField,
        conf_ab: Option<&[f32]>,
        conf_ba: Option<&[f32]>,
        params: &ZoomParams,
        view_params: &ViewParams,
    ) -> Result<ZoomOutput> {
        self.zoom_from_flow_and_depth(
            a,
            b,
            [flow_ab, flow_ba],
            None,
            [conf_ab, conf_ba],
            params,
            view_params,
        )
    }

    /// [`Renderer::zoom_from_flow`] with the parallax along the baseline (the depth layers and
    /// the nearness) taken from `depth`, flows whose occluded pixels were filled for depth
    /// ([`crate::flow::FlowParams::depth_fill`]), where given, and so do the splat's depth keys
    /// (which of two pixels landing together is nearer) except at s = 1. The baseline direction
    /// and where the pixels move and splat still come from `flows`: at s = 1 the close-up is the
    /// view at t of `flows`, and on a pair with little motion (few pixels vote for the
    /// direction) the few pixels the depth fill changes do not turn the baseline.
    #[allow(clippy::too_many_arguments)]
    pub fn zoom_from_flow_and_depth(
        &self,
        a: &Image,
        b: &Image,
        [flow_ab, flow_ba]: [&FlowField; 2],
        depth: Option<[&FlowField; 2]>,
        [conf_ab, conf_ba]: [Option<&[f32]>; 2],
        params: &ZoomParams,
        view_params: &ViewParams,
    ) -> Result<ZoomOutput> {
        crate::views::check_flow_inputs(a, b, flow_ab, flow_ba, conf_ab, conf_ba)?;
        if let Some([dab, dba]) = depth {
            crate::views::check_flow_inputs(a, b, dab, dba, conf_ab, conf_ba)?;
        }
        let (w, h) = (a.width, a.height);
        params.validate(w, h)?;
        view_params.validate()?;
        let gpu = self.gpu();
        gpu.check_size(w, h, crate::views::MAX_BINDING_BYTES_PER_PIXEL)?;
        let zp = self.pass_set::<ZoomPasses>()?;
        let vp = self.pass_set::<ViewPasses>()?;
        let n = w as usize * h as usize;
        let n64 = n as u64;
        let short = w.min(h);
        let centre = params.centre_or_default(w, h);

        let uploaded =
            crate::views::UploadedInputs::new(gpu, a, b, [flow_ab, flow_ba], [conf_ab, conf_ba]);
        let (fab, fba) = (&uploaded.flow_ab, &uploaded.flow_ba);
        let depth_buffers = depth
            .map(|flows| flows.map(|f| gpu.storage_buffer_init("zoom depth flow", &f.vectors)));
        let (pab, pba) = match &depth_buffers {
            Some([ab, ba]) => (ab, ba),
            None => (fab, fba),
        };
        let (cab, cba) = (&uploaded.conf_ab, &uploaded.conf_ba);

        let mut base = ZoomPassParams {
            width: w,
            height: h,
            bins: PARALLAX_BINS,
            scale_a: params.t,
            scale_b: 1.0 - params.t,
            cx: centre[0],
            cy: centre[1],
            zoom: params.s,
            m_max: params.max_magnification.max(params.s),
            m_min: (1.0 / params.max_magnification).min(params.s),
            agree_abs: params.agree_px,
            agree_rel: params.agree_rel,
            ..Default::default()
        };

        // 1. Baseline direction and the largest |F|.
        let dir_hist = gpu.storage_buffer("zoom direction histogram", (DIR_BINS as u64 + 1) * 4);
        let u = gpu.uniform_buffer("zoom_flow_direction params", &base);
        let mut enc = encoder(gpu, "zoom direction");
        run_pass(
            gpu,
            &mut enc,
            "zoom_flow_direction",
            &zp.direction,
            &[&u, fab, fba, &dir_hist],
            (w, h, 2),
        );
        gpu.queue.submit([enc.finish()]);
        let hist: Vec<u32> = gpu.read_buffer(&dir_hist)?;
        let max_flow = f32::from_bits(hist[DIR_BINS]);
        let moving = max_flow.is_finite() && max_flow >= DIR_MIN_FLOW;
        // The scenes' and the usual camera's baseline is x: A→B flow points left for a camera
        // moving right. Used only when nothing moves.
        let direction = direction_from_histogram(&hist[..DIR_BINS]).unwrap_or([-1.0, 0.0]);
        let range = if moving { max_flow } else { 1.0 };
        base.dir_x = direction[0];
        base.dir_y = direction[1];
        base.hist_lo = -range;
        base.hist_hi = range;

        // 2. Parallax along the direction and its histogram.
        let parallax = gpu.storage_buffer("zoom parallax", 2 * n64 * 4);
        let par_hist = gpu.storage_buffer("zoom parallax histogram", PARALLAX_BINS as u64 * 4);
        let u = gpu.uniform_buffer("zoom_parallax params", &base);
        let mut enc = encoder(gpu, "zoom parallax");
        run_pass(
            gpu,
            &mut enc,
            "zoom_parallax",
            &zp.parallax,
            &[&u, pab, pba, &parallax, &par_hist],
            (w, h, 2),
        );
        gpu.queue.submit([enc.finish()]);
        let counts: Vec<u32> = gpu.read_buffer(&par_hist)?;
        let thresholds = if moving {
            layer_thresholds(&counts, -range, range, params.min_layer_fraction)
        } else {
            Vec::new()
        };
        base.thresholds_len = thresholds.len() as u32;
        for (k, &v) in thresholds.iter().enumerate() {
            base.thresholds[k / 4][k % 4] = v;
        }

        // 3. Layers, their closing, the smoothing within them, the parallax around c.
        let closing_radius = params.closing_radius.unwrap_or((short / 80).max(1));
        let smooth_radius = params.smooth_radius.unwrap_or((short / 60).max(2));
        base.centre_radius = params
            .centre_radius
            .unwrap_or((short as f32 / 64.0).max(2.0));
        let labels_raw = gpu.storage_buffer("zoom labels", 2 * n64 * 4);
        let labels_tmp = gpu.storage_buffer("zoom labels closing", 2 * n64 * 4);
        let labels_closed = gpu.storage_buffer("zoom labels closed", 2 * n64 * 4);
        // One plane's row sums: A's and B's pixels are smoothed one after the other.
        let partial_near = gpu.storage_buffer("zoom smoothing rows", n64 * 16);
        let partial_fit = gpu.storage_buffer("zoom smoothing rows fit", n64 * 16);
        let smoothed = gpu.storage_buffer("zoom smoothed parallax", 2 * n64 * 4);
        let centre_hist = gpu.storage_buffer("zoom centre histogram", PARALLAX_BINS as u64 * 4);
        let mut enc = encoder(gpu, "zoom layers");
        let u = gpu.uniform_buffer("zoom_layers params", &base);
        run_pass(
            gpu,
            &mut enc,
            "zoom_layers",
            &zp.layers,
            &[&u, &parallax, &labels_raw],
            (w, h, 2),
        );
        if closing_radius > 0 && !thresholds.is_empty() {
            let steps: [(u32, &wgpu::Buffer, &wgpu::Buffer); 4] = [
                (0, &labels_raw, &labels_tmp),
                (1, &labels_tmp, &labels_closed),
                (2, &labels_closed, &labels_tmp),
                (3, &labels_tmp, &labels_closed),
            ];
            for (op, src, dst) in steps {
                let u = gpu.uniform_buffer(
                    "zoom_layer_closing params",
                    &ZoomPassParams {
                        op,
                        radius: closing_radius,
                        ..base
                    },
                );
                run_pass(
                    gpu,
                    &mut enc,
                    "zoom_layer_closing",
                    &zp.closing,
                    &[&u, src, dst],
                    (w, h, 2),
                );
            }
        } else {
            enc.copy_buffer_to_buffer(&labels_raw, 0, &labels_closed, 0, 2 * n64 * 4);
        }
        for plane in 0..2 {
            let smooth = ZoomPassParams {
                radius: smooth_radius,
                fit_ridge: params.fit_ridge,
                plane,
                ..base
            };
            let u = gpu.uniform_buffer("zoom smoothing params", &smooth);
            run_pass(
                gpu,
                &mut enc,
                "zoom_smooth_rows",
                &zp.smooth_rows,
                &[
                    &u,
                    &parallax,
                    &labels_raw,
                    &labels_closed,
                    cab,
                    cba,
                    &partial_near,
                    &partial_fit,
                ],
                (w, h, 1),
            );
            run_pass(
                gpu,
                &mut enc,
                "zoom_smooth_columns",
                &zp.smooth_columns,
                &[
                    &u,
                    &parallax,
                    &labels_closed,
                    &partial_near,
                    fab,
                    fba,
                    &smoothed,
                    &centre_hist,
                    &labels_raw,
                    &partial_fit,
                ],
                (w, h, 1),
            );
        }
        gpu.queue.submit([enc.finish()]);
        let centre_counts: Vec<u32> = gpu.read_buffer(&centre_hist)?;
        let parallax_centre = if moving {
            let median = histogram_median(&centre_counts, -range, range)
                .or_else(|| histogram_median(&counts, -range, range))
                .unwrap_or(range);
            // A centre on a surface at (near) infinity: everything nearer is clamped, which the
            // output reports; the floor only keeps the division finite.
            median.max((0.01 * max_flow).max(0.05))
        } else {
            // No parallax anywhere: nothing says one surface is nearer than another.
            0.0
        };
        base.parallax_c = parallax_centre;

        // 4. Magnification and targets, the view at t, the close-up, the baseline and overlay.
        let targets = [
            gpu.storage_buffer("zoom targets A", n64 * 16),
            gpu.storage_buffer("zoom targets B", n64 * 16),
        ];
        let mask = gpu.storage_buffer("zoom mask", n64 * 4);
        let stats = gpu.storage_buffer("zoom clamp counts", 16);
        let bytes = n64 * 16;
        let mut enc = encoder(gpu, "zoom");
        let u = gpu.uniform_buffer("zoom_magnification params", &base);
        run_pass(
            gpu,
            &mut enc,
            "zoom_magnification",
            &zp.magnification,
            &[
                &u,
                &smoothed,
                fab,
                fba,
                &labels_closed,
                &targets[0],
                &targets[1],
                &mask,
                &stats,
            ],
            (w, h, 2),
        );
        let inputs = uploaded.inputs();
        // At s = 1 nothing moves, and the close-up must be the view at t, holes and all.
        let radial = (params.radial_fill && params.s != 1.0).then_some(RadialFill {
            centre,
            zoom: params.s,
        });
        let view = gpu.storage_buffer("zoom view at t", bytes);
        let closeup = gpu.storage_buffer("zoom close-up", bytes);
        let simple = gpu.storage_buffer("zoom simple", bytes);
        let overlay = gpu.storage_buffer("zoom overlay", bytes);
        vp.record(
            gpu,
            &mut enc,
            &inputs,
            &[params.t],
            view_params,
            &[&view],
            None,
        )?;
        // The close-up's depth keys (which surface is nearer where two land on one pixel, and
        // the farther side the radial fill takes) from the flows its magnification comes from:
        // where the depth fill gave an occluded pixel its own surface's parallax, the views'
        // flow would rank it with the occluder, and the hole it borders would be filled from
        // the occluder's side. At s = 1 nothing moves and the close-up is the view at t, whose
        // keys are the views'.
        let closeup_inputs = crate::views::ViewInputs {
            flow_ab: pab,
            flow_ba: pba,
            ..inputs
        };
        vp.record_to_targets(
            gpu,
            &mut enc,
            if params.s == 1.0 {
                &inputs
            } else {
                &closeup_inputs
            },
            params.t,
            view_params,
            [&targets[0], &targets[1]],
            radial.as_ref(),
            &closeup,
        )?;
        run_pass(
            gpu,
            &mut enc,
            "zoom_simple_overlay",
            &zp.simple_overlay,
            &[&u, &view, &closeup, &simple, &overlay],
            (w, h, 1),
        );
        gpu.queue.submit([enc.finish()]);
        let image = read_image(gpu, &closeup, w, h)?;
        let simple = read_image(gpu, &simple, w, h)?;
        let overlay = read_image(gpu, &overlay, w, h)?;
        let view = read_image(gpu, &view, w, h)?;
        let mask_values: Vec<f32> = gpu.read_buffer(&mask)?;
        let mut parallax_a: Vec<f32> = gpu.read_buffer(&smoothed)?;
        parallax_a.truncate(n);
        let clamp_counts: Vec<u32> = gpu.read_buffer(&stats)?;
        Ok(ZoomOutput {
            image,
            simple,
            overlay,
            view,
            mask: Mask {
                width: w,
                height: h,
                values: mask_values[..n].iter().map(|&v| v > 0.5).collect(),
            },
            clamped: clamp_counts[0] > 0,
            clamped_pixels: clamp_counts[0] as u64,
            centre,
            direction,
            parallax_centre,
            thresholds,
            parallax: parallax_a,
        })
    }
}

/// Plain-Rust reference of the close-up's layers and region-guided smoothing
/// (shaders/zoom_parallax, zoom_layers, zoom_layer_closing, zoom_smooth_rows and
/// zoom_smooth_columns) for A's and B's pixels: parallax along `direction` (B's from −F_BA),
/// labels from `thresholds`, the closing of `closing_radius` (skipped without thresholds or
/// radius), then over the `smooth_radius` window the members of the pixel's closed layer whose
/// raw label agrees and whose parallax lies within `max(agree[0], agree[1] · |p|)` of the
/// pixel's own p: their confidence-weighted plane fit (`plane_at_pixel` with `fit_ridge`, kept
/// within that tolerance of their mean) or, for a negative `fit_ridge`, their mean. Where the
/// agreeing ones hold less than `AGREE_SHARE` of the weight of the layer's members, the mean of
/// all of those. Agreement is tested as the two
/// separable passes test it: the row pass sums the members that agree with each row pixel, the
/// column pass the row sums of the row pixels that agree with the pixel. In the shaders' order
/// of summation. Returns A's smoothed parallax followed by B's; `None` confidences count as 1,
/// as the upload makes them.
#[allow(clippy::too_many_arguments)]
pub fn cpu_smoothed_parallax(
    flow_ab: &FlowField,
    flow_ba: &FlowField,
    conf_ab: Option<&[f32]>,
    conf_ba: Option<&[f32]>,
    direction: [f32; 2],
    thresholds: &[f32],
    closing_radius: u32,
    smooth_radius: u32,
    agree: [f32; 2],
    fit_ridge: f32,
) -> Vec<f32> {
    // Keep in sync with CONF_FLOOR in shaders/zoom_smooth_rows.wgsl.
    const CONF_FLOOR: f32 = 0.01;
    let (w, h) = (flow_ab.width as usize, flow_ab.height as usize);
    let n = w * h;
    let parallax = cpu_parallax(flow_ab, flow_ba, direction);
    let raw: Vec<u32> = parallax
        .iter()
        .map(|&p| thresholds.iter().filter(|&&t| p > t).count() as u32)
        .collect();
    let mut closed = raw.clone();
    if closing_radius > 0 && !thresholds.is_empty() {
        let r = closing_radius as i64;
        for op in 0..4 {
            let (along_x, dilate) = (op % 2 == 0, op < 2);
            let src = closed.clone();
            for z in 0..2 {
                for y in 0..h as i64 {
                    for x in 0..w as i64 {
                        let mut v = src[z * n + y as usize * w + x as usize];
                        for d in -r..=r {
                            let (px, py) = if along_x { (x + d, y) } else { (x, y + d) };
                            if px < 0 || py < 0 || px >= w as i64 || py >= h as i64 {
                                continue;
                            }
                            let l = src[z * n + py as usize * w + px as usize];
                            v = if dilate { v.max(l) } else { v.min(l) };
                        }
                        closed[z * n + y as usize * w + x as usize] = v;
                    }
                }
            }
        }
    }
    let tolerance = |p: f32| agree[0].max(agree[1] * p.abs());
    let r = smooth_radius as i64;
    let inv_r = 1.0 / smooth_radius.max(1) as f32;
    // Per pixel, as the row pass stores it, with q = p − the row pixel's own parallax: the
    // agreeing members' (Σ w, Σ w·u, Σ w·u², Σ w·q), then (Σ w·q·u, all members' Σ w·p, all
    // members' Σ w, the agreeing members' Σ w·q²).
    let mut partial = vec![([0.0f32; 4], [0.0f32; 4]); 2 * n];
    for z in 0..2 {
        let conf = if z == 0 { conf_ab } else { conf_ba };
        for y in 0..h {
            let base = z * n + y * w;
            for x in 0..w as i64 {
                let i = base + x as usize;
                let own = closed[i];
                let has_ref = raw[i] == own;
                let tol = tolerance(parallax[i]);
                let (mut near, mut fit) = ([0.0f32; 4], [0.0f32; 4]);
                for d in -r..=r {
                    let xx = x + d;
                    if xx < 0 || xx >= w as i64 {
                        continue;
                    }
                    let j = base + xx as usize;
                    if closed[j] == own && raw[j] == own {
                        let c = conf.map_or(1.0, |c| c[y * w + xx as usize]);
                        let wt = c.max(CONF_FLOOR);
                        let p = parallax[j];
                        fit[1] += wt * p;
                        fit[2] += wt;
                        if has_ref && (p - parallax[i]).abs() <= tol {
                            let u = d as f32 * inv_r;
                            let q = p - parallax[i];
                            near[0] += wt;
                            near[1] += wt * u;
                            near[2] += wt * u * u;
                            near[3] += wt * q;
                            fit[0] += wt * q * u;
                            fit[3] += wt * q * q;
                        }
                    }
                }
                partial[i] = (near, fit);
            }
        }
    }
    let mut smoothed = vec![0.0f32; 2 * n];
    for z in 0..2 {
        for y in 0..h as i64 {
            for x in 0..w {
                let i = z * n + y as usize * w + x;
                let own = closed[i];
                let has_ref = raw[i] == own;
                let tol = tolerance(parallax[i]);
                // About the pixel's own parallax: (Σ w, Σ w·u, Σ w·u², Σ w·q), (Σ w·v, Σ w·v²,
                // Σ w·u·v), (Σ w·q·u, Σ w·q·v, Σ w·q²).
                let mut near = [0.0f32; 4];
                let mut near_v = [0.0f32; 3];
                let mut near_q = [0.0f32; 3];
                let mut all = [0.0f32; 2];
                for d in -r..=r {
                    let yy = y + d;
                    if yy < 0 || yy >= h as i64 {
                        continue;
                    }
                    let j = z * n + yy as usize * w + x;
                    if closed[j] == own {
                        let (s, f) = partial[j];
                        all[0] += f[1];
                        all[1] += f[2];
                        // A row pixel the closing added has no agreeing sums (zero).
                        if has_ref && (parallax[j] - parallax[i]).abs() <= tol {
                            let v = d as f32 * inv_r;
                            let shift = parallax[j] - parallax[i];
                            let sq = s[3] + shift * s[0];
                            near[0] += s[0];
                            near[1] += s[1];
                            near[2] += s[2];
                            near[3] += sq;
                            near_v[0] += v * s[0];
                            near_v[1] += v * v * s[0];
                            near_v[2] += v * s[1];
                            near_q[0] += f[0] + shift * s[1];
                            near_q[1] += v * sq;
                            near_q[2] += f[3] + shift * (2.0 * s[3] + shift * s[0]);
                        }
                    }
                }
                smoothed[i] = if smooth_radius == 0 {
                    parallax[i]
                } else if near[0] > 0.0 && near[0] >= AGREE_SHARE * all[1] {
                    let inv = 1.0 / near[0];
                    let mean = near[3] * inv;
                    let q = if fit_ridge >= 0.0 {
                        let m = [near[1] * inv, near_v[0] * inv, mean];
                        let second = [near[2] * inv, near_v[1] * inv, near_v[2] * inv];
                        let cross = near_q.map(|c| c * inv);
                        plane_at_pixel(m, second, cross, fit_ridge).clamp(mean - tol, mean + tol)
                    } else {
                        mean
                    };
                    parallax[i] + q
                } else if all[1] > 0.0 {
                    all[0] / all[1]
                } else {
                    parallax[i]
                };
            }
        }
    }
    smoothed
}

/// The weighted least-squares plane q ≈ a + b·u + c·v through the members (q their parallax
/// about the pixel's own), from their moments over Σ w: `m` the means of u, v and q, `second`
/// those of u², v² and u·v, `cross` those of q·u, q·v and q²; `ridge` is added to the slopes'
/// normal matrix. Returns the mean of q less the share of the plane's correction at the pixel
/// that the plane's share of the members' variance supports (shaders/zoom_smooth_columns.wgsl's
/// `plane_at_pixel`, in its order of operations).
fn plane_at_pixel(m: [f32; 3], second: [f32; 3], cross: [f32; 3], ridge: f32) -> f32 {
    let cuu = second[0] - m[0] * m[0] + ridge;
    let cvv = second[1] - m[1] * m[1] + ridge;
    let cuv = second[2] - m[0] * m[1];
    let gu = cross[0] - m[2] * m[0];
    let gv = cross[1] - m[2] * m[1];
    let det = cuu * cvv - cuv * cuv;
    // Only without a ridge: members along a line leave the slope across it undetermined.
    if det.is_nan() || det <= 0.0 {
        return m[2];
    }
    let b = (cvv * gu - cuv * gv) / det;
    let c = (cuu * gv - cuv * gu) / det;
    let variance = cross[2] - m[2] * m[2];
    let share = if variance > 0.0 {
        ((b * gu + c * gv) / variance).clamp(0.0, 1.0)
    } else {
        0.0
    };
    m[2] - share * (b * m[0] + c * m[1])
}

fn zoom_row(method: &str, z: &crate::scene::ZoomMeta, img: &Image, truth: &Image) -> EvalRow {
    let mut row = EvalRow::new("zoom", method);
    row.t = Some(z.t);
    row.s = Some(z.s);
    row.cx = Some(z.cx);
    row.cy = Some(z.cy);
    row.psnr = Some(crate::eval::psnr(img, truth, None));
    row.ssim = Some(crate::eval::ssim(img, truth));
    row
}

/// The close-up rows of `closeup eval`: per zoom of the scene, PSNR/SSIM against the dolly
/// ground truth of the close-up from estimated flow ("closeup zoom"; `estimated` when the caller
/// already has the flow of the scene's A and B, else computed here) and from the exact flow
/// ("closeup zoom (true flow)", the ceiling of the model).
pub fn zoom_rows(
    renderer: &Renderer,
    data: &SceneData,
    estimated: Option<&FlowOutput>,
    flow_params: &FlowParams,
    view_params: &ViewParams,
) -> Result<Vec<EvalRow>> {
    let (a, b) = (data.view_a(), data.view_b());
    let owned;
    let flow = match estimated {
        Some(f) => f,
        None => {
            let with_depth = FlowParams {
                depth_fill: true,
                ..flow_params.clone()
            };
            owned = renderer.flow(a, b, &with_depth)?;
            &owned
        }
    };
    let mut rows = Vec::new();
    for (z, truth) in data.meta.zooms.iter().zip(&data.zooms) {
        let params = ZoomParams {
            s: z.s as f32,
            centre: Some([z.cx as f32, z.cy as f32]),
            t: z.t as f32,
            ..Default::default()
        };
        let started = Instant::now();
        let est = renderer.zoom_from_flow_and_depth(
            a,
            b,
            [&flow.forward, &flow.backward],
            flow.depth(),
            [
                Some(&flow.confidence_forward),
                Some(&flow.confidence_backward),
            ],
            &params,
            view_params,
        )?;
        let mut row = zoom_row("closeup zoom", z, &est.image, truth);
        row.seconds = Some(started.elapsed().as_secs_f64());
        rows.push(row);
        let started = Instant::now();
        let gt = renderer.zoom_from_flow(
            a,
            b,
            &data.flow_01,
            &data.flow_10,
            None,
            None,
            &params,
            view_params,
        )?;
        let mut row = zoom_row("closeup zoom (true flow)", z, &gt.image, truth);
        row.seconds = Some(started.elapsed().as_secs_f64());
        rows.push(row);
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direction_peak() {
        let mut counts = vec![0u32; DIR_BINS];
        // Angle π (pointing left) sits at the top of the range; bin 0 and the last bin meet.
        counts[0] = 10;
        counts[DIR_BINS - 1] = 10;
        counts[60] = 3;
        let d = direction_from_histogram(&counts).unwrap();
        assert!((d[0] + 1.0).abs() < 1e-3 && d[1].abs() < 0.03, "{d:?}");
        assert!(direction_from_histogram(&vec![0; DIR_BINS]).is_none());
    }

    /// Flows along the baseline direction (−1, 0): A→B points left by A's parallax at (x, y),
    /// B→A right by B's.
    fn flows_of_parallax(
        w: usize,
        h: usize,
        parallax: impl Fn(usize, usize) -> (f32, f32),
    ) -> (FlowField, FlowField) {
        let mut ab = FlowField::zeros(w as u32, h as u32);
        let mut ba = FlowField::zeros(w as u32, h as u32);
        for y in 0..h {
            for x in 0..w {
                let (a, b) = parallax(x, y);
                ab.vectors[y * w + x] = [-a, 0.0];
                ba.vectors[y * w + x] = [b, 0.0];
            }
        }
        (ab, ba)
    }

    /// `cpu_smoothed_parallax` along (−1, 0) without a closing, the same confidence for both.
    fn smoothed_along_x(
        flows: &(FlowField, FlowField),
        conf: Option<&[f32]>,
        thresholds: &[f32],
        radius: u32,
        agree: [f32; 2],
        ridge: f32,
    ) -> Vec<f32> {
        let (ab, ba) = flows;
        cpu_smoothed_parallax(
            ab,
            ba,
            conf,
            conf,
            [-1.0, 0.0],
            thresholds,
            0,
            radius,
            agree,
            ridge,
        )
    }

    /// A slanted surface (parallax affine in x) whose flow is trusted on its left and doubted
    /// on its right: the confidence-weighted mean leans towards the trusted side and misses
    /// the slant's value at the pixel. The plane fit without a ridge finds it, and with the
    /// default ridge (which shrinks the slopes) still removes more than half of the bias.
    #[test]
    fn the_plane_fit_follows_a_slant_under_uneven_weights() {
        let (w, h) = (64usize, 24usize);
        let truth = |x: usize| 8.0 + 0.1 * x as f32;
        let flows = flows_of_parallax(w, h, |x, _| (truth(x), truth(x)));
        let conf: Vec<f32> = (0..w * h)
            .map(|i| if i % w < 32 { 1.0 } else { 0.1 })
            .collect();
        let smooth = |ridge: f32| smoothed_along_x(&flows, Some(&conf), &[], 8, [2.0, 0.1], ridge);
        let error_at = |p: &[f32], x: usize| (p[12 * w + x] - truth(x)).abs();
        let (mean, fit) = (smooth(-1.0), smooth(ZoomParams::default().fit_ridge));
        let exact = smooth(0.0);
        for x in [30, 32, 34] {
            assert!(
                error_at(&mean, x) > 0.2,
                "mean at {x}: {}",
                error_at(&mean, x)
            );
            assert!(
                error_at(&exact, x) < 1e-3,
                "unridged fit at {x}: {}",
                error_at(&exact, x)
            );
            assert!(
                error_at(&fit, x) < 0.5 * error_at(&mean, x),
                "fit at {x}: {} (mean {})",
                error_at(&fit, x),
                error_at(&mean, x)
            );
        }
        // Where the weights are even, both are the slant's value.
        assert!(error_at(&mean, 16) < 1e-3 && error_at(&fit, 16) < 1e-3);
    }

    /// A surface facing the camera (constant parallax) under noise of ±0.3 px and the same
    /// uneven weights: the slopes a plane finds in the noise explain little of the members'
    /// variance, so the fit stays about as close to the truth as the mean.
    #[test]
    fn the_plane_fit_keeps_the_mean_where_its_slopes_are_noise() {
        let (w, h) = (64usize, 48usize);
        let noise = |x: usize, y: usize| {
            let k = (x as u32).wrapping_mul(73_856_093) ^ (y as u32).wrapping_mul(19_349_663);
            (k.wrapping_mul(2_654_435_761) >> 22) as f32 / 1024.0 * 0.6 - 0.3
        };
        let flows = flows_of_parallax(w, h, |x, y| (12.0 + noise(x, y), 12.0 + noise(x + 1000, y)));
        let conf: Vec<f32> = (0..w * h)
            .map(|i| if i % w < 32 { 1.0 } else { 0.1 })
            .collect();
        let smooth = |ridge: f32| smoothed_along_x(&flows, Some(&conf), &[], 8, [2.0, 0.1], ridge);
        let error = |p: &[f32]| p.iter().map(|v| (v - 12.0).abs()).sum::<f32>() / p.len() as f32;
        let (mean, fit) = (
            error(&smooth(-1.0)),
            error(&smooth(ZoomParams::default().fit_ridge)),
        );
        assert!(mean < 0.1, "the mean's error {mean}");
        assert!(
            fit < 1.03 * mean,
            "plane fit's error {fit}, the mean's {mean}"
        );
    }

    /// A pole (parallax 10) and a wire crossing it (13) in one layer over the background (2): the
    /// smoothing keeps each at its own parallax right up to the crossing, and a lone pixel of
    /// the pole that disagrees with all of its layer takes the layer's mean.
    #[test]
    fn smoothing_keeps_the_surfaces_of_one_layer_apart() {
        let (w, h) = (48usize, 48usize);
        let parallax_at = |x: usize, y: usize| -> f32 {
            if (30..32).contains(&y) {
                13.0
            } else if (20..23).contains(&x) {
                if (x, y) == (21, 10) {
                    25.0
                } else {
                    10.0
                }
            } else {
                2.0
            }
        };
        let flows = flows_of_parallax(w, h, |x, y| (parallax_at(x, y), parallax_at(x, y)));
        let ridge = ZoomParams::default().fit_ridge;
        let smooth = |agree: [f32; 2]| smoothed_along_x(&flows, None, &[6.0], 6, agree, ridge);
        let zoom = ZoomParams::default();
        let kept = smooth([zoom.agree_px, zoom.agree_rel]);
        // The pole 2 rows above the wire, the wire where it crosses the pole, A's and B's.
        for z in 0..2 {
            let at = |x: usize, y: usize| kept[z * w * h + y * w + x];
            assert!((at(21, 28) - 10.0).abs() < 1e-4, "pole {}", at(21, 28));
            assert!((at(21, 30) - 13.0).abs() < 1e-4, "wire {}", at(21, 30));
            let lone = at(21, 10);
            assert!((lone - 10.0).abs() < 0.5, "lone pixel {lone}");
        }
        // Without the agreement test the two mix near the crossing.
        let mixed = smooth([f32::INFINITY, 0.0]);
        assert!(mixed[28 * w + 21] > 10.5, "{}", mixed[28 * w + 21]);
        assert!(mixed[30 * w + 21] < 12.5, "{}", mixed[30 * w + 21]);
    }

    /// Two panels of one layer 1.5 px of parallax apart (12 and 13.5 over a background of 2),
    /// side by side: the default agreement tolerance keeps each at its own parallax up to the
    /// seam. The views' depth-test tolerance (2 px, 10 %), which the smoothing used before,
    /// is wide enough to take both and mixes them for pixels on either side (12.69 one pixel
    /// from the seam), which a close-up at s = 2 with parallax(c) = 12 turns into a
    /// magnification off by about 0.11 there: 11 px at 100 px from the centre.
    #[test]
    fn the_default_tolerance_keeps_panels_of_one_layer_apart() {
        let (w, h) = (40usize, 24usize);
        let parallax_at = |x: usize, _y: usize| -> f32 {
            match x {
                0..8 => 2.0,
                8..20 => 12.0,
                20..32 => 13.5,
                _ => 2.0,
            }
        };
        let flows = flows_of_parallax(w, h, |x, y| (parallax_at(x, y), parallax_at(x, y)));
        let zoom = ZoomParams::default();
        let smooth = |agree: [f32; 2]| smoothed_along_x(&flows, None, &[7.0], 6, agree, -1.0);
        let kept = smooth([zoom.agree_px, zoom.agree_rel]);
        let views = ViewParams::default();
        let mixed = smooth([views.tolerance_px, views.tolerance_rel]);
        let y = h / 2;
        for x in [18, 19, 20, 21] {
            let own = parallax_at(x, y);
            let at = kept[y * w + x];
            assert!((at - own).abs() < 1e-4, "x {x}: {at} against {own}");
        }
        assert!(
            (mixed[y * w + 19] - 12.0).abs() > 0.3,
            "{}",
            mixed[y * w + 19]
        );
    }

    #[test]
    fn median_and_thresholds() {
        let mut counts = vec![0u32; 400];
        for c in &mut counts[100..110] {
            *c = 50;
        }
        for c in &mut counts[300..305] {
            *c = 40;
        }
        let m = histogram_median(&counts, 0.0, 40.0).unwrap();
        assert!((10.0..11.1).contains(&m), "{m}");
        let t = layer_thresholds(&counts, 0.0, 40.0, 0.01);
        assert_eq!(t.len(), 1, "{t:?}");
        assert!(t[0] > 11.0 && t[0] < 30.0, "{t:?}");
        assert!(histogram_median(&[0, 0], 0.0, 1.0).is_none());
    }

    #[test]
    fn a_wiggle_between_layers_does_not_hide_their_valley() {
        // Two layers over a floor of in-between parallax (estimated flow smears boundaries),
        // with a wiggle on the floor: both of its valleys are shallow relative to it, which
        // must not hide the deep valley between the layers.
        let mut counts = vec![0u32; 400];
        for c in &mut counts[100..300] {
            *c = 10;
        }
        for c in &mut counts[100..110] {
            *c = 50;
        }
        for c in &mut counts[300..305] {
            *c = 40;
        }
        for c in &mut counts[250..253] {
            *c = 11;
        }
        let t = layer_thresholds(&counts, 0.0, 40.0, 0.01);
        assert_eq!(t.len(), 1, "{t:?}");
        assert!(t[0] > 11.0 && t[0] < 30.0, "{t:?}");
    }

    #[test]
    fn bad_parameters() {
        assert!(
            check_zoom(0.0).is_err() && check_zoom(8.5).is_err() && check_zoom(f32::NAN).is_err()
        );
        assert!(check_zoom(8.0).is_ok() && check_zoom(0.5).is_ok());
        assert!(check_centre([-1.0, 3.0], 10, 10).is_err());
        assert!(check_centre([10.0, 10.0], 10, 10).is_ok());
        for (ridge, ok) in [
            (f32::INFINITY, false),
            (f32::NAN, false),
            (-1.0, true),
            (0.0, true),
        ] {
            let p = ZoomParams {
                fit_ridge: ridge,
                ..ZoomParams::default()
            };
            assert_eq!(p.validate(10, 10).is_ok(), ok, "fit ridge {ridge}");
        }
    }

    /// Without a ridge, members along one row (a 1 px wire) leave the slope across it
    /// undetermined: the fit falls back to their mean rather than dividing by zero.
    #[test]
    fn an_unridged_fit_along_a_wire_stays_finite() {
        let (w, h) = (32usize, 16usize);
        let flows = flows_of_parallax(w, h, |x, y| {
            let p = match (x, y) {
                (10..22, 8) => 12.0,
                (_, 8) => 2.0,
                _ => 0.0,
            };
            (p, p)
        });
        let smoothed = smoothed_along_x(&flows, None, &[6.0], 4, [2.0, 0.1], 0.0);
        assert!(smoothed.iter().all(|v| v.is_finite()));
        assert!((smoothed[8 * w + 15] - 12.0).abs() < 1e-4);
    }
}

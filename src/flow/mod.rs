//! Bidirectional pyramid Lucas–Kanade optical flow on the GPU (DESIGN §2.3), dense and sparse.
//!
//! Dense ([`FlowPasses::record_into`]): exposure normalisation of both lumas (mean/std, on the
//! GPU), Gaussian pyramids; then per level, coarse to fine down to the finest LK level (full
//! resolution up to 0.6 MP, coarser for larger images, see [`FlowParams::max_work_pixels`]), for
//! A→B and B→A: the coarser flow upsampled, template gradients, Gaussian-windowed structure
//! tensor (separable), warp-and-solve iterations (per-pixel mismatch, none where the target
//! leaves the image, separable window sum, regularised 2×2 solve; with
//! [`FlowParams::offset_compensation`] each window's brightness offset is solved for too),
//! candidate selection (each pixel tries its neighbours' flows by a small
//! colour-weighted photometric cost, which snaps motion boundaries), a forward–backward check
//! giving confidence and occlusion, and a confidence-weighted joint-bilateral fill of unreliable
//! flow; then a variational refinement (Charbonnier data term, edge-aware total
//! variation, confident vectors held near their LK value; red–black sweeps) adds the per-pixel
//! detail that the windows average away. One edge-aware (luma-guided, confidence-weighted)
//! upsampling pass brings flow and confidence to full resolution, and the flat-area prior gives
//! exactly constant areas their farthest surround's flow ([`FlowParams::flat_prior`]); where the
//! pair is rigid, vectors on edges and thin lines move along their structure onto their epipolar
//! line ([`FlowParams::epipolar`]); last, pixels occluded in the other view take the flow of a
//! neighbour of their own colour ([`FlowParams::occlusion_fill`]). Window sums, fill and
//! upsampling produce four pixels per invocation: on lavapipe the per-invocation and per-load
//! costs dominate. Everything is recorded into the caller's encoder; [`Renderer::flow`] is a host
//! wrapper (upload, record, read back).

pub mod reference;
mod sparse;

use std::sync::Mutex;

use crate::error::{Error, Result};
use crate::gpu::{groups, Gpu, GpuError, PassTiming, Timer};
use crate::gpu_data::{
    EpipolarParams, FlatParams, FlowLevelParams, OcclusionFillParams, VariationalParams,
};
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
    /// upsampled to full resolution by one edge-aware pass, which is much faster.
    pub finest_level: u32,
    /// LK also stops at the first level (at or above `finest_level`) with at most this many
    /// pixels, so that the cost of the estimate does not grow with the image (0 = no limit).
    /// The default runs LK at full resolution up to 0.6 MP (Middlebury's quarter-size pairs,
    /// KITTI's 1242×375, Sintel's 1024×436, 960×540) and keeps 1280×720 at half resolution
    /// (640×360), as DIS-medium does. The cap was 310 000 (640×480): on the Middlebury
    /// Motorcycle pair (741×500, disparity ground truth) full resolution takes the
    /// non-occluded AEPE from 1.563 to 1.313 px (DIS-medium 1.624), and on the 14 Big Buck
    /// Bunny triplets resized to 960×540 from 39.21 to 39.28 dB (DIS baseline 39.28), for
    /// about 3.2 times the flow time. At 1280×720 on the 14 triplets (refinement at the finest
    /// level only) the half resolution is 38.91 dB against 38.63 at 320×180 (an 80 000 cap);
    /// full resolution scores 39.00 for
    /// 3.2 times the flow time (2.5 → 8.0 s a pair with both directions on lavapipe), which
    /// the real-time uses could not afford. At 640×480 full resolution rather than half
    /// lowered every scene's AEPE (`layers` 0.183 → 0.119 px, `thin` 0.132 → 0.050,
    /// `exposure` 0.186 → 0.108, `moving` 0.386 → 0.335) and raised every close-up (+0.05 to
    /// +1.66 dB) and every view but `thin`'s (−2.0 dB: its 2–4 px poles keep less of their own
    /// motion), for about four times the LK work.
    pub max_work_pixels: u32,
    /// Gaussian window: taps each side and sigma, in pixels of the level.
    pub window_radius: u32,
    pub window_sigma: f32,
    /// Warp-and-solve iterations at the finest LK level, and how many more at each coarser one
    /// (cheap there, and they settle the large motions).
    pub iterations: u32,
    pub coarse_extra_iterations: u32,
    /// Added to the structure tensor's diagonal so flat regions stay put.
    pub regularisation: f32,
    /// Weight in [0, 1] of the brightness-offset compensation of every LK solve and of the
    /// candidate selection's cost: each window's own brightness offset is solved for along
    /// with its motion (1 = fully, 0 = plain brightness constancy). Two views seldom agree on
    /// brightness everywhere even where their global colours match (two cameras' vignetting,
    /// specular surfaces), and a global colour correction never removes all of an exposure or
    /// tone-curve difference, so `None` (auto) gives half strength to a pair whose colour
    /// correction is (nearly) the identity, rising to full as the correction moves colours
    /// ([`offset_compensation_for`]); a bare flow call, which sees no correction, gets half.
    pub offset_compensation: Option<f32>,
    /// Largest update of one iteration, in pixels of the level.
    pub max_step: f32,
    /// Candidate selection after each level's LK (0 = off): every pixel also tries the flow of
    /// the pixels half, once and twice this far away (pixels of the level) along ±x and ±y, and
    /// keeps the one whose small colour-weighted patch matches best.
    pub select_offset: u32,
    /// LK iterations after the selection, which refine the adopted vectors to sub-pixel.
    pub refine_iterations: u32,
    /// Forward–backward error (px) at which confidence falls to 1/e and a pixel counts occluded.
    pub fb_threshold: f32,
    /// Iterations, radius and spatial sigma of the confidence-weighted joint-bilateral filter
    /// (at the finest LK level at most `finest_smoothing_iterations`).
    pub smoothing_iterations: u32,
    pub finest_smoothing_iterations: u32,
    pub smoothing_radius: u32,
    pub smoothing_sigma: f32,
    /// Luma distance at which the filter's weight falls to 1/√e.
    pub colour_sigma: f32,
    /// Variational refinement after the fill of the finest LK level and of every coarser one of
    /// at least 40 px (0 = off): this many linearisations (warps), each followed by
    /// `variational_sweeps` red–black sweeps that minimise a Charbonnier data term plus
    /// `variational_alpha` × edge-aware total variation of the flow, with confident vectors
    /// held near their LK value. It recovers per-pixel detail that window-based LK averages
    /// away and smooths what LK could not resolve.
    pub variational_iterations: u32,
    pub variational_sweeps: u32,
    /// 0.3 (was 0.08): flow AEPE lower on every scene (`moving` B→A 0.514 → 0.463 px, `thin`
    /// 0.170 → 0.146) and the 14 Big Buck Bunny triplets +0.06 dB; views mixed (`thin` +0.6 dB,
    /// `flat` −1.3 dB, the others within ±0.3). Larger values kept lowering AEPE but cost the
    /// views of `flat` and `moving` more (0.6: −1.9 and −0.5 dB).
    pub variational_alpha: f32,
    /// Weight of the gradient-constancy data term (normalised by the Hessian's norm, so a
    /// distance in pixels) against the brightness term. It lowers the AEPE on most scenes and on
    /// the real Motorcycle stereo pair, the more the larger it is (0.3: Motorcycle 1.286 →
    /// 1.184 px, at twice the size 2.663 → 2.435, `moving` 0.305 → 0.228), but it gains less
    /// where one image is resampled (blurred) relative to the other: at 0.3 a registered pair's
    /// AEPE, though lower than before (0.111 → 0.082 px), is 32 % above its unrotated pair's,
    /// where issue 4 asks at most 20 %. 0.05 kept that at 16 % (Motorcycle 1.262, ×2 2.596),
    /// 19 % since the offset compensation's half strength for views of one exposure.
    pub variational_gamma: f32,
    /// Smallest eigenvalue of the window's structure tensor at which confidence is halved
    /// (0 = trust textureless windows as much as textured ones).
    pub texture_threshold: f32,
    /// How both lumas are normalised before the flow, against exposure differences.
    pub normalise: Normalise,
    /// Flat-area prior, applied to the final flow: where the image is exactly constant over a
    /// cell of ~1/160 of its long side (and 2 px around it) there is no motion to measure, and
    /// the edges around such an area move with the nearer side, so the area takes the smallest
    /// flow among the textured cells it touches (its farthest surround) instead of whatever the
    /// smoothing carried in from its edges. On `flat` (70 % of its cells exactly constant) the
    /// A→B AEPE falls from 3.93 to 1.31 px and the close-ups rise 25.6 → 31.4 dB; scenes and
    /// photographs without such areas are unchanged. It assumes smaller displacement means
    /// farther, as between two views of a still scene (after registration) or from a still
    /// camera; a panning camera breaks that, but only inside areas whose motion no estimator
    /// can observe. A textured cell offers its flow only where its image varies along that
    /// flow (`FLAT_SEED_ENERGY`): an edge parallel to the motion, whose flow's length is the
    /// smoothing's, had been the smallest offer of `flat`'s panels (AEPE A→B 1.233 → 1.092 px,
    /// B→A 1.290 → 1.204, close-ups 33.16 → 34.45 dB). The pixels of an area's exact colour in
    /// the textured cells beside it, but for those next to another colour, take the area's
    /// flow too; they had kept a blend with the other side of the edge (AEPE 0.950 / 1.100 px,
    /// close-ups 35.31 dB, views 54.43 → 54.08 dB). And a cell offers its pixels' flow
    /// weighted by their squared gradient along it, the edge's own rather than the blends
    /// beside it (AEPE 1.015 / 1.034 px, close-ups 36.23 dB, views 54.50 dB). All three left
    /// the other scenes, the Big Buck Bunny pair and Motorcycle unchanged.
    pub flat_prior: bool,
    /// Aperture correction of rigid pairs, applied to the final flow after the flat prior:
    /// along an edge or a thin line the estimate measures only the motion across the structure
    /// and takes the motion along it from the surroundings (on `thin` its near-horizontal
    /// wires kept the background's motion, 5 px off their own). Where the flow field is that of
    /// a rigid scene (the lines of its vectors meet in one epipole, and at least 60 % of the
    /// samples lie within 0.25 px of theirs), vectors at least 0.15 px off their epipolar line
    /// on a coherent structure move along it onto the line. At 640×480: `thin` AEPE 0.043 →
    /// 0.029 px, views 36.00 → 36.42 dB, close-ups 23.05 → 25.35; `floor` AEPE 0.189 → 0.119
    /// (views −0.01, close-ups −0.03 dB); `flat` views −0.20 dB; Motorcycle 1.262 → 1.210 px.
    /// Pairs with independent motion or little of it (`moving` at 640×480, the Big Buck Bunny
    /// clip) fail the test and keep their flow.
    pub epipolar: bool,
    /// With [`FlowParams::epipolar`], after the projection: each pixel that is the minority of
    /// its 5 × 5 patch (a thin structure, the thin side of an edge) searches its epipolar line,
    /// within half its vector's length (at most 16 px), for the vector whose match of its
    /// patch, weighted by luma similarity to the pixel, costs least (shaders/
    /// flow_epipolar_search.wgsl). A wire nearly parallel to the baseline keeps the
    /// background's motion through the LK and the projection alike; this finds its own. At
    /// 640×480: `thin` wires' and poles' AEPE 1.07 → 0.46 px, views 36.93 → 37.41 dB,
    /// close-ups 25.07 → 27.22; `layers` and `exposure` +0.05 / +0.10 dB close-ups; the others
    /// (not rigid, or no thin structures) unchanged. Every such pixel's vector, moved or not, is
    /// then refined along the line to sub-pixel by Gauss–Newton on the same weighted patch
    /// (`thin` close-ups 27.55 → 28.15 dB, at 480×360 26.64 → 28.12; figures in the README).
    /// Its dispatch is indirect, empty where the pair is not rigid; on `thin` at 1280×720 it
    /// costs about 0.85 s a frame on lavapipe (0.65 without the refinement, the same day).
    pub epipolar_search: bool,
    /// Occlusion fill, the last step: a pixel whose final flows fail the forward–backward check
    /// while its match stays inside the image (occluded in the other view) takes the flow of
    /// the nearest non-occluded pixel, along one of eight directions within 3/40 of the long
    /// side, whose colour is closest to its own. Such a pixel belongs to one of the surfaces
    /// beside it, and no estimator can match it; the smoothing had given it a blend, often the
    /// occluder's motion. Figures in the README.
    pub occlusion_fill: bool,
    /// Also fill the occluded pixels a second way, for depth ([`FlowOutput::depth_forward`]):
    /// along each direction the first *reliable* pixel (check at least [`FILL_RELIABLE_FROM`])
    /// is offered too, and the nearest colour wins, a reliable donor's distance lessened by
    /// [`FILL_RELIABLE_BONUS`]. The close-up measures parallax from these (`closeup zoom`,
    /// `eval`, the demo); the views keep the first fill, in which a wire's pixels keep the
    /// wire's flow. Without `occlusion_fill` the depth flows are the unfilled ones.
    pub depth_fill: bool,
    /// With [`FlowParams::depth_fill`], the depth flows come from an estimate of their own whose
    /// LK solve adds this to the tensor's diagonal instead of [`FlowParams::regularisation`]
    /// (the same value: one estimate serves both). With the views' regularisation a surface of
    /// faint texture keeps too little of its flow: `flat`'s near panel at 480×360 has a median
    /// 0.51 px too little of its 17.8 px, 0.21 at 1e-7. A view hardly shows that, but a
    /// close-up magnifies by the parallax whatever the texture. Less regularisation costs the
    /// flow elsewhere (1e-7 for both: AEPE `layers` 0.080 → 0.089 px, `moving` 0.216 → 0.243,
    /// Big Buck Bunny views 37.90 → 37.82 dB), so the views keep theirs, at the price of a
    /// second estimate wherever depth flows are asked for. Figures in the README.
    pub depth_regularisation: f32,
}

impl Default for FlowParams {
    fn default() -> Self {
        Self {
            levels: 9,
            min_level_side: 8,
            finest_level: 0,
            max_work_pixels: 600_000,
            window_radius: 4,
            window_sigma: 2.0,
            iterations: 2,
            coarse_extra_iterations: 6,
            regularisation: 5e-5,
            offset_compensation: None,
            max_step: 2.0,
            select_offset: 12,
            refine_iterations: 0,
            fb_threshold: 1.0,
            smoothing_iterations: 3,
            finest_smoothing_iterations: 1,
            smoothing_radius: 3,
            smoothing_sigma: 2.0,
            colour_sigma: 0.04,
            variational_iterations: 2,
            variational_sweeps: 3,
            variational_alpha: 0.3,
            variational_gamma: 0.05,
            texture_threshold: 2e-5,
            normalise: Normalise::MeanStd,
            flat_prior: true,
            epipolar: true,
            epipolar_search: true,
            occlusion_fill: true,
            depth_fill: false,
            depth_regularisation: 1e-7,
        }
    }
}

impl FlowParams {
    pub fn validate(&self) -> Result<()> {
        let bad = |m: &str| Err(Error::Invalid(format!("flow parameters: {m}")));
        if self.levels == 0 {
            return bad("levels must be at least 1");
        }
        if self.window_radius == 0 || self.window_radius > 4 {
            return bad("window radius must be in 1..=4");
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
        if !(self.depth_regularisation.is_finite() && self.depth_regularisation >= 0.0) {
            return bad("depth regularisation must be a non-negative number");
        }
        if self
            .offset_compensation
            .is_some_and(|k| !(0.0..=1.0).contains(&k))
        {
            return bad("offset compensation must be in [0, 1]");
        }
        if !(self.texture_threshold.is_finite() && self.texture_threshold >= 0.0) {
            return bad("texture threshold must be a non-negative number");
        }
        if self.select_offset > 16 {
            return bad("select offset must be at most 16");
        }
        if !(self.variational_alpha.is_finite() && self.variational_alpha > 0.0) {
            return bad("variational alpha must be positive");
        }
        if !(self.variational_gamma.is_finite() && self.variational_gamma >= 0.0) {
            return bad("variational gamma must be a non-negative number");
        }
        if self.iterations > 100
            || self.coarse_extra_iterations > 100
            || self.smoothing_iterations > 100
            || self.variational_iterations > 100
            || self.variational_sweeps > 100
        {
            return bad("at most 100 iterations");
        }
        Ok(())
    }
}

/// Both flows, their confidences (row-major, in [0, 1]; the forward–backward agreement times a
/// texture factor) and occlusion masks (`true` = the final flows fail the forward–backward check,
/// error above [`FlowParams::fb_threshold`], or the match leaves the image; texture plays no part),
/// and per-pass GPU times where available.
#[derive(Clone, Debug)]
pub struct FlowOutput {
    pub forward: FlowField,
    pub backward: FlowField,
    pub confidence_forward: Vec<f32>,
    pub confidence_backward: Vec<f32>,
    pub occlusion_forward: Mask,
    pub occlusion_backward: Mask,
    /// With [`FlowParams::depth_fill`]: the same flows with the occluded pixels filled from
    /// reliable donors first, for depth.
    pub depth_forward: Option<FlowField>,
    pub depth_backward: Option<FlowField>,
    pub timings: Vec<PassTiming>,
}

impl FlowOutput {
    /// The depth fill's flows A→B and B→A, where they were asked for.
    pub fn depth(&self) -> Option<[&FlowField; 2]> {
        Some([self.depth_forward.as_ref()?, self.depth_backward.as_ref()?])
    }
}

/// The pipelines of the flow passes, created once per renderer, and a small pool of per-size
/// resources.
pub struct FlowPasses {
    gradients: wgpu::ComputePipeline,
    blur_h: wgpu::ComputePipeline,
    blur_v: wgpu::ComputePipeline,
    blur2_h: wgpu::ComputePipeline,
    blur2_v: wgpu::ComputePipeline,
    residual_offset: wgpu::ComputePipeline,
    solve_offset: wgpu::ComputePipeline,
    residual: wgpu::ComputePipeline,
    solve: wgpu::ComputePipeline,
    select: wgpu::ComputePipeline,
    upsample: wgpu::ComputePipeline,
    fb_check: wgpu::ComputePipeline,
    fill_h: wgpu::ComputePipeline,
    fill_v: wgpu::ComputePipeline,
    variational_prepare: wgpu::ComputePipeline,
    variational_relax: wgpu::ComputePipeline,
    variational_links: wgpu::ComputePipeline,
    final_up: wgpu::ComputePipeline,
    normalise_partial: wgpu::ComputePipeline,
    normalise_apply: wgpu::ComputePipeline,
    flat_cells: wgpu::ComputePipeline,
    flat_rows: wgpu::ComputePipeline,
    flat_columns: wgpu::ComputePipeline,
    flat_apply: wgpu::ComputePipeline,
    epipole_reset: wgpu::ComputePipeline,
    epipole_accumulate: wgpu::ComputePipeline,
    epipole_solve: wgpu::ComputePipeline,
    epipolar_project: wgpu::ComputePipeline,
    epipolar_search: wgpu::ComputePipeline,
    epipolar_search_arguments: wgpu::ComputePipeline,
    occlusion_classify: wgpu::ComputePipeline,
    occlusion_mark_spans: wgpu::ComputePipeline,
    /// Rows, columns, diagonals and anti-diagonals, in the order they run.
    occlusion_scans: [wgpu::ComputePipeline; 4],
    pyramid: crate::passes::pyramid::PyramidDown,
    pool: Mutex<Vec<(PoolKey, FlowResources)>>,
    host: Mutex<Option<HostIo>>,
    sparse: sparse::SparsePasses,
}

/// Over-relaxation of the red–black sweeps: faster convergence than plain Gauss–Seidel at a
/// fixed sweep count, still stable for this (diagonally dominant) system.
pub(crate) const VARIATIONAL_OMEGA: f32 = 1.6;
/// Charbonnier epsilons: of the data residuals (brightness in normalised luma, std 0.15; the
/// normalised gradient term in pixels), and of the flow gradient (pixels per pixel).
pub(crate) const VARIATIONAL_EPS_DATA: f32 = 0.002;
pub(crate) const VARIATIONAL_EPS_SMOOTH: f32 = 0.01;
/// Added to the squared norm of the Hessian that normalises the gradient-constancy term, so that
/// the residual of a flat area (luma normalised to std 0.15; a faint texture's second
/// difference is ~0.005) is not blown up into a confident distance.
pub(crate) const VARIATIONAL_ZETA: f32 = 5e-4;
/// Pull (times the forward–backward confidence) of each vector towards its value before the
/// refinement: without it the smoothness washes out the flow of 1–2 px wide structures (thin
/// scene views: 31.6 dB without, 35.1 with, 36.0 with no refinement at all, measured with
/// alpha 0.08); with it they keep theirs while unreliable areas are still smoothed.
pub(crate) const VARIATIONAL_PROXIMITY: f32 = 0.5;

/// Sizes of the pool: a CLI run uses one size, a sequence one or two.
const POOL_SIZE: usize = 3;

impl PassSet for FlowPasses {
    fn create(gpu: &Gpu) -> std::result::Result<Self, GpuError> {
        Ok(Self {
            gradients: gpu.compute_pipeline("flow_gradients", "main")?,
            blur_h: gpu.compute_pipeline("flow_window_blur", "horizontal")?,
            blur_v: gpu.compute_pipeline("flow_window_blur", "vertical")?,
            blur2_h: gpu.compute_pipeline("flow_window_blur2", "horizontal")?,
            blur2_v: gpu.compute_pipeline("flow_window_blur2", "vertical")?,
            residual_offset: gpu.compute_pipeline("flow_residual", "with_offset")?,
            solve_offset: gpu.compute_pipeline("flow_solve", "with_offset")?,
            residual: gpu.compute_pipeline("flow_residual", "main")?,
            solve: gpu.compute_pipeline("flow_solve", "main")?,
            select: gpu.compute_pipeline("flow_select", "main")?,
            upsample: gpu.compute_pipeline("flow_upsample", "main")?,
            fb_check: gpu.compute_pipeline("flow_fb_check", "main")?,
            fill_h: gpu.compute_pipeline("flow_fill", "horizontal")?,
            fill_v: gpu.compute_pipeline("flow_fill", "vertical")?,
            variational_prepare: gpu.compute_pipeline("flow_variational_prepare", "main")?,
            variational_relax: gpu.compute_pipeline("flow_variational_relax", "main")?,
            variational_links: gpu.compute_pipeline("flow_variational_links", "main")?,
            final_up: gpu.compute_pipeline("flow_final", "main")?,
            normalise_partial: gpu.compute_pipeline("flow_normalise", "partial")?,
            normalise_apply: gpu.compute_pipeline("flow_normalise", "apply")?,
            flat_cells: gpu.compute_pipeline("flow_flat_cells", "main")?,
            flat_rows: gpu.compute_pipeline("flow_flat_spread", "rows")?,
            flat_columns: gpu.compute_pipeline("flow_flat_spread", "columns")?,
            flat_apply: gpu.compute_pipeline("flow_flat_apply", "main")?,
            epipole_reset: gpu.compute_pipeline("flow_epipole", "reset")?,
            epipole_accumulate: gpu.compute_pipeline("flow_epipole", "accumulate")?,
            epipole_solve: gpu.compute_pipeline("flow_epipole", "solve")?,
            epipolar_project: gpu.compute_pipeline("flow_epipolar_project", "main")?,
            epipolar_search: gpu.compute_pipeline("flow_epipolar_search", "main")?,
            epipolar_search_arguments: gpu.compute_pipeline("flow_epipolar_search", "arguments")?,
            occlusion_classify: gpu.compute_pipeline("flow_occlusion_fill", "classify")?,
            occlusion_mark_spans: gpu.compute_pipeline("flow_occlusion_fill", "mark_spans")?,
            occlusion_scans: [
                gpu.compute_pipeline("flow_occlusion_fill", "scan_rows")?,
                gpu.compute_pipeline("flow_occlusion_fill", "scan_columns")?,
                gpu.compute_pipeline("flow_occlusion_fill", "scan_diagonals")?,
                gpu.compute_pipeline("flow_occlusion_fill", "scan_antidiagonals")?,
            ],
            pyramid: crate::passes::pyramid::PyramidDown::new(gpu)?,
            pool: Mutex::new(Vec::new()),
            host: Mutex::new(None),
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
    select: bool,
}

/// Everything of one direction at every visited level.
struct Direction {
    /// Per level: the flow being solved, and the selection's / fill's other buffer (empty
    /// placeholders below the finest LK level).
    flow: Vec<wgpu::Buffer>,
    flow_alt: Vec<wgpu::Buffer>,
    /// Confidence at the level being solved (sized for the finest LK level).
    confidence: wgpu::Buffer,
    /// Indexed by level; `None` for levels that are not visited.
    levels: Vec<Option<LevelBinds>>,
    /// Full-resolution results when LK stops above level 0 (else the level-0 buffers are).
    full: Option<FullRes>,
    /// The flat-area prior on the full-resolution flow: cells, row and column sweeps, apply.
    /// (Bound once the direction exists, as it reads the direction's own output.)
    flat: Option<[wgpu::BindGroup; 4]>,
    /// The epipolar aperture correction of the full-resolution flow: reset, accumulate, solve,
    /// project, the search's arguments and the search.
    epipolar: Option<[wgpu::BindGroup; 6]>,
    /// The search's workgroup counts as `arguments` writes them and the copy it dispatches
    /// from (a buffer bound for storage cannot be the indirect argument too).
    epipolar_search_dispatch: Option<[wgpu::Buffer; 2]>,
}

struct FullRes {
    flow: wgpu::Buffer,
    confidence: wgpu::Buffer,
    bind: wgpu::BindGroup,
}

/// Residual → horizontal mismatch sum → vertical sum and solve, four pixels down a column per
/// invocation (both variants).
struct LkStep {
    residual: wgpu::BindGroup,
    mismatch_h: wgpu::BindGroup,
    solve: wgpu::BindGroup,
}

struct LkBinds {
    gradients: wgpu::BindGroup,
    tensor_h: wgpu::BindGroup,
    tensor_v: wgpu::BindGroup,
    /// Window mean of the template gradient for the offset compensation: grad → tmp → mean.
    gradient_mean_h: wgpu::BindGroup,
    gradient_mean_v: wgpu::BindGroup,
    /// One warp-and-solve iteration on `flow`: plain, and with the offset compensation.
    step: [LkStep; 2],
    /// Selection `flow` → `flow_alt`, and the refinement's iterations on `flow_alt`.
    select: Option<(wgpu::BindGroup, [LkStep; 2])>,
}

struct LevelBinds {
    /// From the previous visited (coarser) level; `None` at the coarsest, which starts at zero.
    upsample: Option<wgpu::BindGroup>,
    lk: LkBinds,
    /// Bound to the other direction's flow; filled in once both directions exist.
    fb_check: Option<wgpu::BindGroup>,
    /// Fill halves: horizontal solved → other, vertical other → solved.
    fill: [wgpu::BindGroup; 2],
    /// Buffer holding the flow before (and after) the fill (0 = `flow`, 1 = `flow_alt`).
    solved: usize,
    /// Variational refinement of the filled flow: linearise, link weights, then the red and
    /// black sweeps (the finest LK level and the coarser ones of at least
    /// `VARIATIONAL_MIN_SIDE`).
    variational: Option<[wgpu::BindGroup; 4]>,
}

struct FlowResources {
    sizes: Vec<(u32, u32)>,
    /// Visited (LK) levels, coarse to fine.
    order: Vec<usize>,
    pyramids: [Pyramid; 2],
    params: Vec<wgpu::Buffer>,
    /// Variational parameters for the red (parity 0) and black (parity 1) sweeps.
    variational_params: [wgpu::Buffer; 2],
    dirs: [Direction; 2],
    /// Per-block sums of the exposure normalisation, one buffer per image.
    partials: [wgpu::Buffer; 2],
    /// The flat-area prior's cell grid (also its uniform, written at allocation: it depends on
    /// the size only).
    flat_grid: FlatParams,
    /// The epipolar correction's partial-sum grid (its uniform, written at allocation).
    epipolar_grid: EpipolarParams,
    occlusion: OcclusionResources,
}

/// The occlusion fill's check of the final flows and its parameters.
struct OcclusionResources {
    /// flow_fb_check without the texture factor; its fb_threshold is written per call.
    check_params: wgpu::Buffer,
    /// exp(−(e/threshold)²) of each direction, 0 where the match leaves the image.
    consistency: [wgpu::Buffer; 2],
    checks: [wgpu::BindGroup; 2],
    fill_params: wgpu::Buffer,
    /// `fill_params` with `reliable_first` set: the depth fill's.
    depth_fill_params: wgpu::Buffer,
    /// Per direction, each pixel's occlusion mark and, of the occluded ones, the pixel whose
    /// flow it holds so far (shaders/flow_occlusion_fill.wgsl).
    occluded: [wgpu::Buffer; 2],
    nearest: [wgpu::Buffer; 2],
    /// Per direction, the span of the occluded pixels of each line segment, cleared before
    /// each fill.
    spans: [wgpu::Buffer; 2],
    /// Per direction, the occluded pixels' indices and `mark_spans`'s indirect dispatch
    /// arguments with the list's length, reset from `args_reset`; it dispatches from a copy
    /// (`dispatch`), as a buffer it binds for storage cannot be its indirect argument too.
    lists: [wgpu::Buffer; 2],
    args: [wgpu::Buffer; 2],
    dispatch: [wgpu::Buffer; 2],
    args_reset: wgpu::Buffer,
    /// The scans' workgroups, in the order of `FlowPasses::occlusion_scans`.
    scan_groups: [(u32, u32); 4],
}

/// Where [`FlowPasses::record_into`] leaves its results: caller-owned storage buffers (usable as
/// copy destinations) of `width * height` elements.
pub struct FlowTargets<'a> {
    /// `array<vec2<f32>>`, A→B and B→A, in pixels.
    pub forward: &'a wgpu::Buffer,
    pub backward: &'a wgpu::Buffer,
    /// `array<f32>` in [0, 1]; below [`OCCLUDED_BELOW`] a pixel counts occluded.
    pub confidence_forward: &'a wgpu::Buffer,
    pub confidence_backward: &'a wgpu::Buffer,
    /// Input, not a result: `array<vec4<f32>>`, the RGBA colours of A and of B, which the
    /// occlusion fill compares ([`FlowParams::occlusion_fill`]).
    pub colour: [&'a wgpu::Buffer; 2],
    /// Where wanted, `array<f32>`: the plain forward–backward agreement exp(−(e/threshold)²)
    /// of each direction (0 where the match leaves the image; no texture factor), of the final
    /// flows before the occlusion fill, which only gives the occluded pixels a flow: below
    /// [`OCCLUDED_BELOW`] a pixel is occluded.
    pub consistency: Option<[&'a wgpu::Buffer; 2]>,
    /// Where wanted (with [`FlowParams::depth_fill`]), `array<vec2<f32>>`: the depth fill's
    /// flows A→B and B→A.
    pub depth: Option<[&'a wgpu::Buffer; 2]>,
}

/// LK levels, coarse to fine: from the coarsest to `finest`.
fn visit_order(n: usize, finest: usize) -> Vec<usize> {
    (finest..n).rev().collect()
}

impl FlowPasses {
    fn allocate(&self, gpu: &Gpu, key: PoolKey) -> FlowResources {
        let sizes = level_sizes(key.width, key.height, key.min_side, key.levels);
        let n = sizes.len();
        let finest = (key.finest as usize).min(n - 1);
        let order = visit_order(n, finest);
        let px = |(w, h): (u32, u32)| w as u64 * h as u64;
        let work = px(sizes[finest]);
        let pyramids = [
            self.pyramid.allocate(gpu, "flow pyramid A", &sizes),
            self.pyramid.allocate(gpu, "flow pyramid B", &sizes),
        ];
        let params: Vec<wgpu::Buffer> = (0..n)
            .map(|l| {
                gpu.uniform_buffer(
                    &format!("flow params level {l}"),
                    &FlowLevelParams::default(),
                )
            })
            .collect();
        let variational_params = [0u32, 1].map(|parity| {
            gpu.uniform_buffer(
                &format!("flow variational params {parity}"),
                &VariationalParams {
                    parity,
                    ..Default::default()
                },
            )
        });
        let tensors = [
            gpu.storage_buffer("flow A→B tensor", work * 16),
            gpu.storage_buffer("flow B→A tensor", work * 16),
        ];
        let make_dir = |d: usize| -> Direction {
            let name = ["A→B", "B→A"][d];
            let (tpl, tgt) = (&pyramids[d], &pyramids[1 - d]);
            let tensor = &tensors[d];
            let grad = gpu.storage_buffer(&format!("flow {name} gradients"), work * 8);
            let gradient_mean = gpu.storage_buffer(&format!("flow {name} gradient mean"), work * 8);
            let scratch = gpu.storage_buffer(&format!("flow {name} products"), work * 16);
            let tmp = gpu.storage_buffer(&format!("flow {name} window tmp"), work * 16);
            let links = gpu.storage_buffer(&format!("flow {name} variational links"), work * 16);
            let hessian_terms =
                gpu.storage_buffer(&format!("flow {name} variational hessian"), work * 16);
            let confidence = gpu.storage_buffer(&format!("flow {name} confidence"), work * 4);
            let level_px = |l: usize| if l >= finest { px(sizes[l]) } else { 1 };
            let flow: Vec<wgpu::Buffer> = (0..n)
                .map(|l| gpu.storage_buffer(&format!("flow {name} level {l}"), level_px(l) * 8))
                .collect();
            let flow_alt: Vec<wgpu::Buffer> = (0..n)
                .map(|l| gpu.storage_buffer(&format!("flow {name} level {l} alt"), level_px(l) * 8))
                .collect();
            let mut levels: Vec<Option<LevelBinds>> = (0..n).map(|_| None).collect();
            let mut previous_final: Option<&wgpu::Buffer> = None;
            for &l in &order {
                let p = &params[l];
                let label = |s: &str| format!("flow {name} level {l} {s}");
                let bufs = [&flow[l], &flow_alt[l]];
                let tpl_l = &tpl.levels[l].buffer;
                let tgt_l = &tgt.levels[l].buffer;
                let upsample = previous_final.map(|src| {
                    gpu.bind_buffers(&label("upsample"), &self.upsample, &[p, src, &flow[l]])
                });
                // Both variants of one iteration on `f`: the mismatch (two channels plain, four
                // with the offset, It itself too) summed horizontally scratch → tmp, then the
                // solve sums it vertically.
                let lk_steps = |f: &wgpu::Buffer| -> [LkStep; 2] {
                    [
                        LkStep {
                            residual: gpu.bind_buffers(
                                &label("residual"),
                                &self.residual,
                                &[p, tpl_l, tgt_l, &grad, f, &scratch],
                            ),
                            mismatch_h: gpu.bind_buffers(
                                &label("mismatch h"),
                                &self.blur2_h,
                                &[p, &scratch, &tmp],
                            ),
                            solve: gpu.bind_buffers(
                                &label("solve"),
                                &self.solve,
                                &[p, tensor, &tmp, f],
                            ),
                        },
                        LkStep {
                            residual: gpu.bind_buffers(
                                &label("residual with offset"),
                                &self.residual_offset,
                                &[p, tpl_l, tgt_l, &grad, f, &scratch],
                            ),
                            mismatch_h: gpu.bind_buffers(
                                &label("mismatch h with offset"),
                                &self.blur_h,
                                &[p, &scratch, &tmp],
                            ),
                            solve: gpu.bind_buffers(
                                &label("solve with offset"),
                                &self.solve_offset,
                                &[p, tensor, &tmp, f, &gradient_mean],
                            ),
                        },
                    ]
                };
                let lk = LkBinds {
                    gradients: gpu.bind_buffers(
                        &label("gradients"),
                        &self.gradients,
                        &[p, tpl_l, &grad, &scratch],
                    ),
                    tensor_h: gpu.bind_buffers(
                        &label("tensor h"),
                        &self.blur_h,
                        &[p, &scratch, &tmp],
                    ),
                    tensor_v: gpu.bind_buffers(
                        &label("tensor v"),
                        &self.blur_v,
                        &[p, &tmp, tensor],
                    ),
                    gradient_mean_h: gpu.bind_buffers(
                        &label("gradient mean h"),
                        &self.blur2_h,
                        &[p, &grad, &tmp],
                    ),
                    gradient_mean_v: gpu.bind_buffers(
                        &label("gradient mean v"),
                        &self.blur2_v,
                        &[p, &tmp, &gradient_mean],
                    ),
                    step: lk_steps(&flow[l]),
                    select: key.select.then(|| {
                        (
                            gpu.bind_buffers(
                                &label("select"),
                                &self.select,
                                &[p, tpl_l, tgt_l, &flow[l], &flow_alt[l]],
                            ),
                            lk_steps(&flow_alt[l]),
                        )
                    }),
                };
                let solved = usize::from(key.select);
                let (r, o) = (bufs[solved], bufs[1 - solved]);
                let fill = [
                    gpu.bind_buffers(
                        &label("fill 0"),
                        &self.fill_h,
                        &[p, r, &confidence, tpl_l, o],
                    ),
                    gpu.bind_buffers(
                        &label("fill 1"),
                        &self.fill_v,
                        &[p, o, &confidence, tpl_l, r],
                    ),
                ];
                let [vp_red, vp_black] = &variational_params;
                // At the finest LK level and every coarser one of at least VARIATIONAL_MIN_SIDE.
                let variational = (l == finest
                    || (l > finest && sizes[l].0.min(sizes[l].1) >= VARIATIONAL_MIN_SIDE))
                    .then(|| {
                        [
                            gpu.bind_buffers(
                                &label("variational prepare"),
                                &self.variational_prepare,
                                &[p, vp_red, tpl_l, tgt_l, r, &scratch, &tmp, &hessian_terms],
                            ),
                            gpu.bind_buffers(
                                &label("variational links"),
                                &self.variational_links,
                                &[p, vp_red, &tmp, &links],
                            ),
                            gpu.bind_buffers(
                                &label("variational red"),
                                &self.variational_relax,
                                &[
                                    p,
                                    vp_red,
                                    &scratch,
                                    &tmp,
                                    r,
                                    o,
                                    &confidence,
                                    &links,
                                    &hessian_terms,
                                ],
                            ),
                            gpu.bind_buffers(
                                &label("variational black"),
                                &self.variational_relax,
                                &[
                                    p,
                                    vp_black,
                                    &scratch,
                                    &tmp,
                                    r,
                                    o,
                                    &confidence,
                                    &links,
                                    &hessian_terms,
                                ],
                            ),
                        ]
                    });
                previous_final = Some(r);
                levels[l] = Some(LevelBinds {
                    upsample,
                    lk,
                    fb_check: None,
                    fill,
                    solved,
                    variational,
                });
            }
            let full = (finest > 0).then(|| {
                let full_px = px(sizes[0]);
                let flow_full = gpu.storage_buffer(&format!("flow {name} full"), full_px * 8);
                let conf_full =
                    gpu.storage_buffer(&format!("flow {name} confidence full"), full_px * 4);
                let bind = gpu.bind_buffers(
                    &format!("flow {name} final"),
                    &self.final_up,
                    &[
                        &params[0],
                        previous_final.expect("at least one level"),
                        &confidence,
                        &tpl.levels[finest].buffer,
                        &tpl.levels[0].buffer,
                        &flow_full,
                        &conf_full,
                    ],
                );
                FullRes {
                    flow: flow_full,
                    confidence: conf_full,
                    bind,
                }
            });
            Direction {
                flow,
                flow_alt,
                confidence,
                levels,
                full,
                flat: None,
                epipolar: None,
                epipolar_search_dispatch: None,
            }
        };
        let mut dirs = [make_dir(0), make_dir(1)];
        let flat_grid = flat_grid(sizes[0].0, sizes[0].1);
        let flat_params = gpu.uniform_buffer("flow flat params", &flat_grid);
        let cells = flat_grid.cells_w as u64 * flat_grid.cells_h as u64;
        for (d, dir) in dirs.iter_mut().enumerate() {
            let name = ["A→B", "B→A"][d];
            let flat_cells = gpu.storage_buffer(&format!("flow {name} flat cells"), cells * 16);
            let flat_state = gpu.storage_buffer(&format!("flow {name} flat state"), cells * 16);
            let flow = output_buffers(dir).0;
            let luma = &pyramids[d].levels[0].buffer;
            let bind = |label: &str, pipeline, bufs: &[&wgpu::Buffer]| {
                gpu.bind_buffers(&format!("flow {name} flat {label}"), pipeline, bufs)
            };
            let spread = [&flat_params, &flat_cells, &flat_state];
            dir.flat = Some([
                bind(
                    "cells",
                    &self.flat_cells,
                    &[&flat_params, luma, flow, &flat_cells, &flat_state],
                ),
                bind("rows", &self.flat_rows, &spread),
                bind("columns", &self.flat_columns, &spread),
                bind(
                    "apply",
                    &self.flat_apply,
                    &[&flat_params, &flat_cells, &flat_state, flow, luma],
                ),
            ]);
        }
        let work_scale = sizes[0].0 as f32 / sizes[finest].0 as f32;
        let epipolar_grid = epipolar_params(sizes[0].0, sizes[0].1, work_scale);
        let epipolar_uniform = gpu.uniform_buffer("flow epipolar params", &epipolar_grid);
        for (d, dir) in dirs.iter_mut().enumerate() {
            let name = ["A→B", "B→A"][d];
            let state = gpu.storage_buffer(&format!("flow {name} epipole"), 32);
            let partials = gpu.storage_buffer(
                &format!("flow {name} epipole partials"),
                epipolar_grid.segments as u64 * 32,
            );
            let flow = output_buffers(dir).0;
            let luma = &pyramids[d].levels[0].buffer;
            let other_luma = &pyramids[1 - d].levels[0].buffer;
            let bind = |label: &str, pipeline, bufs: &[&wgpu::Buffer]| {
                gpu.bind_buffers(&format!("flow {name} epipolar {label}"), pipeline, bufs)
            };
            let sums = [&state, &epipolar_uniform, &partials, flow];
            let search_args = gpu.storage_buffer(&format!("flow {name} epipolar search args"), 16);
            let search_dispatch =
                gpu.indirect_buffer(&format!("flow {name} epipolar search dispatch"), 16);
            dir.epipolar = Some([
                bind("reset", &self.epipole_reset, &[&state]),
                bind("accumulate", &self.epipole_accumulate, &sums),
                bind(
                    "solve",
                    &self.epipole_solve,
                    &[&state, &epipolar_uniform, &partials],
                ),
                bind(
                    "project",
                    &self.epipolar_project,
                    &[&epipolar_uniform, luma, &state, flow],
                ),
                bind(
                    "search arguments",
                    &self.epipolar_search_arguments,
                    &[&epipolar_uniform, &state, &search_args],
                ),
                bind(
                    "search",
                    &self.epipolar_search,
                    &[&epipolar_uniform, luma, other_luma, &state, flow],
                ),
            ]);
            dir.epipolar_search_dispatch = Some([search_args, search_dispatch]);
        }
        for &l in &order {
            for d in 0..2 {
                let solved = dirs[d].levels[l].as_ref().expect("visited").solved;
                fn pick(dir: &Direction, l: usize, solved: usize) -> &wgpu::Buffer {
                    [&dir.flow[l], &dir.flow_alt[l]][solved]
                }
                let bg = gpu.bind_buffers(
                    &format!("flow fb check {d} level {l}"),
                    &self.fb_check,
                    &[
                        &params[l],
                        pick(&dirs[d], l, solved),
                        pick(&dirs[1 - d], l, solved),
                        &dirs[d].confidence,
                        &tensors[d],
                    ],
                );
                dirs[d].levels[l].as_mut().expect("visited").fb_check = Some(bg);
            }
        }
        let occlusion = {
            let full = px(sizes[0]);
            let check_params =
                gpu.uniform_buffer("flow occlusion check params", &FlowLevelParams::default());
            let consistency = [
                gpu.storage_buffer("flow occlusion consistency A→B", full * 4),
                gpu.storage_buffer("flow occlusion consistency B→A", full * 4),
            ];
            // The check reads no structure tensor without its texture factor, but binds one.
            let no_tensor = gpu.storage_buffer("flow occlusion no tensor", 16);
            let checks = [0, 1].map(|d| {
                gpu.bind_buffers(
                    &format!("flow occlusion check {d}"),
                    &self.fb_check,
                    &[
                        &check_params,
                        output_buffers(&dirs[d]).0,
                        output_buffers(&dirs[1 - d]).0,
                        &consistency[d],
                        &no_tensor,
                    ],
                )
            });
            let (w, h) = sizes[0];
            let fill = occlusion_fill_params(w, h);
            let fill_params = gpu.uniform_buffer("flow occlusion fill params", &fill);
            let depth_fill_params = gpu.uniform_buffer(
                "flow depth fill params",
                &OcclusionFillParams {
                    reliable_first: 1,
                    ..fill
                },
            );
            let occluded =
                [0, 1].map(|d| gpu.storage_buffer(&format!("flow occlusion marks {d}"), full * 4));
            let nearest = [0, 1]
                .map(|d| gpu.storage_buffer(&format!("flow occlusion nearest {d}"), full * 4));
            // One invocation per line and segment: rows, columns and both diagonal families
            // (w + h − 1 lines, none longer than the short side).
            let scan = |lines: u32, length: u32| {
                (
                    groups(lines, OCCLUSION_SCAN_GROUP),
                    length.div_ceil(fill.segment),
                )
            };
            let scan_groups = [
                scan(h, w),
                scan(w, h),
                scan(w + h - 1, w.min(h)),
                scan(w + h - 1, w.min(h)),
            ];
            // `segment_slot`'s numbering: each family's lines, as many slots a line as its
            // longest line has segments.
            let slots = [(h, w), (w, h), (w + h - 1, w.min(h)), (w + h - 1, w.min(h))]
                .map(|(lines, length)| u64::from(lines * length.div_ceil(fill.segment)))
                .iter()
                .sum::<u64>();
            let spans =
                [0, 1].map(|d| gpu.storage_buffer(&format!("flow occlusion spans {d}"), slots * 8));
            let lists =
                [0, 1].map(|d| gpu.storage_buffer(&format!("flow occlusion list {d}"), full * 4));
            let args = [0, 1].map(|d| gpu.storage_buffer(&format!("flow occlusion args {d}"), 16));
            let dispatch =
                [0, 1].map(|d| gpu.indirect_buffer(&format!("flow occlusion dispatch {d}"), 16));
            let args_reset = gpu.storage_buffer_init("flow occlusion args reset", &[0u32, 1, 1, 0]);
            OcclusionResources {
                check_params,
                consistency,
                checks,
                fill_params,
                depth_fill_params,
                occluded,
                nearest,
                spans,
                lists,
                args,
                dispatch,
                args_reset,
                scan_groups,
            }
        };
        let blocks = (px(sizes[0]).div_ceil(NORMALISE_BLOCK)).max(1);
        let partials = [
            gpu.storage_buffer("flow normalise A", blocks * 8),
            gpu.storage_buffer("flow normalise B", blocks * 8),
        ];
        FlowResources {
            sizes,
            order,
            pyramids,
            params,
            variational_params,
            dirs,
            partials,
            flat_grid,
            epipolar_grid,
            occlusion,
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
        let coarsest = l + 1 == sizes.len();
        FlowLevelParams {
            width: sizes[l].0,
            height: sizes[l].1,
            coarse_width: coarse.0,
            coarse_height: coarse.1,
            radius: params.window_radius,
            fill_radius: params.smoothing_radius,
            count: u32::from(params.texture_threshold > 0.0),
            iterations: params.iterations,
            sigma: params.window_sigma,
            lambda: params.regularisation,
            max_step: params.max_step,
            fb_threshold: params.fb_threshold,
            colour_sigma: params.colour_sigma,
            fill_sigma: params.smoothing_sigma,
            min_eigen: params.texture_threshold,
            offset_weight: params.offset_weight(),
            _pad: [0; 3],
            // Longer jumps where the level is coarse relative to the image's structures.
            offset: if coarsest {
                params.select_offset.max(1)
            } else {
                params.select_offset
            },
            window: pack_weights(&reference::window(
                params.window_radius,
                params.window_sigma,
            )),
            fill_window: pack_weights(&fill_weights(
                params.smoothing_radius,
                params.smoothing_sigma,
            )),
        }
    }

    /// Records the whole dense pipeline for both directions into `encoder`; the results are
    /// left in each direction's full-resolution buffers (see [`output_buffers`]).
    fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        res: &FlowResources,
        params: &FlowParams,
        mut timer: Option<&mut Timer>,
    ) {
        let sizes = &res.sizes;
        let dispatch = |pass: &mut wgpu::ComputePass<'_>, pipeline, bg, (gx, gy): (u32, u32)| {
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bg, &[]);
            pass.dispatch_workgroups(gx, gy, 1);
        };
        // Workgroup counts: per pixel, four pixels along a row, four pixels down a column.
        let px = |(w, h): (u32, u32)| (groups(w, 8), groups(h, 8));
        let row4 = |(w, h): (u32, u32)| (groups(w.div_ceil(4), 8), groups(h, 8));
        let col4 = |(w, h): (u32, u32)| (groups(w, 8), groups(h.div_ceil(4), 8));
        let coarsest = res.order[0];
        for d in 0..2 {
            encoder.clear_buffer(&res.dirs[d].flow[coarsest], 0, None);
        }
        let FlowResources {
            pyramids,
            dirs,
            order,
            ..
        } = res;
        let finest = *order.last().expect("at least one level");
        let compensate = params.offset_weight() > 0.0;
        let step_pipelines = [
            [&self.residual, &self.blur2_h, &self.solve],
            [&self.residual_offset, &self.blur_h, &self.solve_offset],
        ];
        macro_rules! pass {
            ($name:expr) => {
                encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some($name),
                    timestamp_writes: timer.as_deref_mut().and_then(|t| t.pass_writes($name)),
                })
            };
        }
        {
            let mut pass = pass!("flow pyramids");
            self.pyramid.record(&mut pass, &pyramids[0]);
            self.pyramid.record(&mut pass, &pyramids[1]);
        }
        for &l in order.iter() {
            let size = sizes[l];
            // Coarse levels are cheap: more iterations there settle large motions.
            let iterations = if l == finest {
                params.iterations
            } else {
                params.iterations + params.coarse_extra_iterations
            };
            let smoothing = if l == finest {
                params
                    .smoothing_iterations
                    .min(params.finest_smoothing_iterations)
            } else {
                params.smoothing_iterations
            };
            {
                let mut pass = pass!("flow upsample");
                for dir in dirs.iter() {
                    let lb = dir.levels[l].as_ref().expect("visited");
                    if let Some(bg) = &lb.upsample {
                        dispatch(&mut pass, &self.upsample, bg, px(size));
                    }
                }
            }
            for dir in dirs.iter() {
                let lk = &dir.levels[l].as_ref().expect("visited").lk;
                {
                    let mut pass = pass!("flow tensor");
                    dispatch(&mut pass, &self.gradients, &lk.gradients, row4(size));
                    dispatch(&mut pass, &self.blur_h, &lk.tensor_h, row4(size));
                    dispatch(&mut pass, &self.blur_v, &lk.tensor_v, col4(size));
                    if compensate {
                        dispatch(&mut pass, &self.blur2_h, &lk.gradient_mean_h, row4(size));
                        dispatch(&mut pass, &self.blur2_v, &lk.gradient_mean_v, col4(size));
                    }
                }
                let variant = usize::from(compensate);
                let [residual, mismatch_h, solve] = step_pipelines[variant];
                macro_rules! run {
                    ($pass:expr, $step:expr) => {{
                        let step: &LkStep = $step;
                        dispatch($pass, residual, &step.residual, row4(size));
                        dispatch($pass, mismatch_h, &step.mismatch_h, row4(size));
                        dispatch($pass, solve, &step.solve, col4(size));
                    }};
                }
                {
                    let mut pass = pass!("flow lk");
                    for _ in 0..iterations {
                        run!(&mut pass, &lk.step[variant]);
                    }
                }
                if let Some((select, refine)) = &lk.select {
                    let mut pass = pass!("flow select");
                    dispatch(&mut pass, &self.select, select, px(size));
                    drop(pass);
                    // An empty timed pass would show as a 0 ms line in the profile.
                    if params.refine_iterations > 0 {
                        let mut pass = pass!("flow lk refine");
                        for _ in 0..params.refine_iterations {
                            run!(&mut pass, &refine[variant]);
                        }
                    }
                }
            }
            let mut pass = pass!("flow fb check and fill");
            for dir in dirs.iter() {
                let lb = dir.levels[l].as_ref().expect("visited");
                if let Some(bg) = &lb.fb_check {
                    dispatch(&mut pass, &self.fb_check, bg, px(size));
                }
            }
            for dir in dirs.iter() {
                let lb = dir.levels[l].as_ref().expect("visited");
                for _ in 0..smoothing {
                    dispatch(&mut pass, &self.fill_h, &lb.fill[0], row4(size));
                    dispatch(&mut pass, &self.fill_v, &lb.fill[1], col4(size));
                }
            }
            drop(pass);
            let refined = dirs[0].levels[l]
                .as_ref()
                .expect("visited")
                .variational
                .is_some();
            if refined && params.variational_iterations > 0 && params.variational_sweeps > 0 {
                // Half the pixels per sweep: one invocation per pair along the row.
                let half = (groups(size.0.div_ceil(2), 8), groups(size.1, 8));
                // The fill's other buffer is free now: it keeps the flow before the refinement.
                for dir in dirs.iter() {
                    let solved = dir.levels[l].as_ref().expect("visited").solved;
                    let bufs = [&dir.flow[l], &dir.flow_alt[l]];
                    encoder.copy_buffer_to_buffer(bufs[solved], 0, bufs[1 - solved], 0, None);
                }
                let mut pass = pass!("flow variational");
                for dir in dirs.iter() {
                    let lb = dir.levels[l].as_ref().expect("visited");
                    let Some([prepare, links, red, black]) = &lb.variational else {
                        continue;
                    };
                    for _ in 0..params.variational_iterations {
                        dispatch(&mut pass, &self.variational_prepare, prepare, px(size));
                        dispatch(&mut pass, &self.variational_links, links, px(size));
                        for _ in 0..params.variational_sweeps {
                            dispatch(&mut pass, &self.variational_relax, red, half);
                            dispatch(&mut pass, &self.variational_relax, black, half);
                        }
                    }
                }
            }
        }
        if dirs[0].full.is_some() {
            let mut pass = pass!("flow final upsample");
            for dir in dirs.iter() {
                if let Some(full) = &dir.full {
                    dispatch(&mut pass, &self.final_up, &full.bind, row4(sizes[0]));
                }
            }
        }
        if params.flat_prior {
            let grid = &res.flat_grid;
            let mut pass = pass!("flow flat prior");
            for dir in dirs.iter() {
                let [cells, rows, columns, apply] = dir.flat.as_ref().expect("bound at allocation");
                dispatch(
                    &mut pass,
                    &self.flat_cells,
                    cells,
                    px((grid.cells_w, grid.cells_h)),
                );
                for _ in 0..FLAT_SPREAD_ROUNDS {
                    dispatch(
                        &mut pass,
                        &self.flat_rows,
                        rows,
                        (groups(grid.cells_h, 64), 1),
                    );
                    dispatch(
                        &mut pass,
                        &self.flat_columns,
                        columns,
                        (groups(grid.cells_w, 64), 1),
                    );
                }
                dispatch(
                    &mut pass,
                    &self.flat_apply,
                    apply,
                    px((grid.cells_w, grid.cells_h)),
                );
            }
        }
        if params.epipolar {
            let grid = &res.epipolar_grid;
            let full = sizes[0];
            let mut pass = pass!("flow epipolar");
            for dir in dirs.iter() {
                let [reset, accumulate, solve, project, arguments, _] =
                    dir.epipolar.as_ref().expect("bound at allocation");
                dispatch(&mut pass, &self.epipole_reset, reset, (1, 1));
                for _ in 0..EPIPOLAR_ROUNDS {
                    dispatch(
                        &mut pass,
                        &self.epipole_accumulate,
                        accumulate,
                        (groups(grid.segments, 64), 1),
                    );
                    dispatch(&mut pass, &self.epipole_solve, solve, (1, 1));
                }
                dispatch(&mut pass, &self.epipolar_project, project, px(full));
                if params.epipolar_search {
                    dispatch(
                        &mut pass,
                        &self.epipolar_search_arguments,
                        arguments,
                        (1, 1),
                    );
                }
            }
            drop(pass);
            if params.epipolar_search {
                for dir in dirs.iter() {
                    let [args, indirect] = dir
                        .epipolar_search_dispatch
                        .as_ref()
                        .expect("allocated with the bind groups");
                    encoder.copy_buffer_to_buffer(args, 0, indirect, 0, 16);
                }
                let mut pass = pass!("flow epipolar search");
                pass.set_pipeline(&self.epipolar_search);
                for dir in dirs.iter() {
                    let search = &dir.epipolar.as_ref().expect("bound at allocation")[5];
                    let [_, indirect] = dir
                        .epipolar_search_dispatch
                        .as_ref()
                        .expect("allocated with the bind groups");
                    pass.set_bind_group(0, search, &[]);
                    pass.dispatch_workgroups_indirect(indirect, 0);
                }
            }
        }
    }

    /// Looks up (or allocates) the pooled resources for `width`×`height` and `params`, and
    /// writes this call's per-level parameters.
    fn resources<'p>(
        &self,
        gpu: &Gpu,
        pool: &'p mut Vec<(PoolKey, FlowResources)>,
        width: u32,
        height: u32,
        params: &FlowParams,
    ) -> &'p mut FlowResources {
        let min_side = params.min_level_side.max(4);
        let key = PoolKey {
            width,
            height,
            levels: params.levels,
            min_side,
            finest: effective_finest(params, width, height, min_side),
            select: params.select_offset > 0,
        };
        let index = match pool.iter().position(|(k, _)| *k == key) {
            Some(i) => i,
            None => {
                if pool.len() >= POOL_SIZE {
                    pool.remove(0);
                }
                let res = self.allocate(gpu, key);
                pool.push((key, res));
                pool.len() - 1
            }
        };
        let res = &mut pool[index].1;
        let finest = *res.order.last().expect("at least one level");
        for (parity, buf) in res.variational_params.iter().enumerate() {
            let vp = VariationalParams {
                parity: parity as u32,
                alpha: params.variational_alpha,
                omega: VARIATIONAL_OMEGA,
                eps_data: VARIATIONAL_EPS_DATA,
                zeta: VARIATIONAL_ZETA,
                gamma: params.variational_gamma,
                eps_smooth: VARIATIONAL_EPS_SMOOTH,
                // The fill's colour sigma: both keep one surface's flow off its neighbours.
                inv_edge: 1.0 / (2.0 * params.colour_sigma * params.colour_sigma),
                proximity: VARIATIONAL_PROXIMITY,
                ..Default::default()
            };
            gpu.queue.write_buffer(buf, 0, bytemuck::bytes_of(&vp));
        }
        for (l, buf) in res.params.iter().enumerate() {
            let p = FlowPasses::level_params(params, &res.sizes, finest, l);
            gpu.queue.write_buffer(buf, 0, bytemuck::bytes_of(&p));
        }
        res
    }

    /// Records the whole dense flow of two lumas already on the GPU (`array<f32>`, `width *
    /// height`, values in [0, 1]; bring both to a common exposure first, e.g. with the colour
    /// correction) into `encoder`: pyramids, LK for both directions, forward–backward check,
    /// fill and the edge-aware upsampling, ending with copies into `targets`. Nothing is read
    /// back. The per-size intermediate buffers are pooled inside `self`, and this call's
    /// per-level parameters are written through the queue: submit before recording another
    /// flow of the same size with different parameters.
    #[allow(clippy::too_many_arguments)]
    pub fn record_into(
        &self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        luma_a: &wgpu::Buffer,
        luma_b: &wgpu::Buffer,
        width: u32,
        height: u32,
        params: &FlowParams,
        timer: Option<&mut Timer>,
        targets: &FlowTargets<'_>,
    ) -> Result<()> {
        check_pair((width, height), (width, height))?;
        params.validate()?;
        gpu.check_size(width, height, 16)?;
        let n = width as u64 * height as u64;
        let small = [
            (luma_a, n * 4),
            (luma_b, n * 4),
            (targets.forward, n * 8),
            (targets.backward, n * 8),
            (targets.confidence_forward, n * 4),
            (targets.confidence_backward, n * 4),
            (targets.colour[0], n * 16),
            (targets.colour[1], n * 16),
        ]
        .iter()
        .any(|(b, need)| b.size() < *need);
        if small {
            return Err(Error::Invalid(format!(
                "flow buffers are too small for {width}x{height}"
            )));
        }
        let mut pool = self.pool.lock().unwrap_or_else(|p| p.into_inner());
        let res = self.resources(gpu, &mut pool, width, height, params);
        let mut timer = timer;
        let lumas = [luma_a, luma_b];
        match params.normalise {
            Normalise::MeanStd => {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("flow normalise"),
                    timestamp_writes: timer
                        .as_deref_mut()
                        .and_then(|t| t.pass_writes("flow normalise")),
                });
                let blocks = n.div_ceil(NORMALISE_BLOCK) as u32;
                for ((luma, partials), pyramid) in
                    lumas.iter().zip(&res.partials).zip(&res.pyramids)
                {
                    let partial = gpu.bind_buffers(
                        "flow normalise partial",
                        &self.normalise_partial,
                        &[&res.params[0], luma, partials],
                    );
                    let apply = gpu.bind_buffers(
                        "flow normalise apply",
                        &self.normalise_apply,
                        &[&res.params[0], luma, partials, &pyramid.levels[0].buffer],
                    );
                    pass.set_pipeline(&self.normalise_partial);
                    pass.set_bind_group(0, &partial, &[]);
                    pass.dispatch_workgroups(blocks, 1, 1);
                    pass.set_pipeline(&self.normalise_apply);
                    pass.set_bind_group(0, &apply, &[]);
                    pass.dispatch_workgroups(blocks, 1, 1);
                }
            }
            Normalise::Off => {
                for (luma, pyramid) in lumas.iter().zip(&res.pyramids) {
                    let dst = &pyramid.levels[0].buffer;
                    encoder.copy_buffer_to_buffer(luma, 0, dst, 0, n * 4);
                }
            }
            Normalise::Histogram => {
                return Err(Error::Invalid(
                    "flow: histogram equalisation runs on the host only (Renderer::flow)".into(),
                ))
            }
        }
        self.record(encoder, res, params, timer.as_deref_mut());
        let flows = [targets.forward, targets.backward];
        let confs = [targets.confidence_forward, targets.confidence_backward];
        if params.occlusion_fill || targets.consistency.is_some() {
            let occ = &res.occlusion;
            let check = FlowLevelParams {
                width,
                height,
                fb_threshold: params.fb_threshold,
                count: 0,
                ..Default::default()
            };
            gpu.queue
                .write_buffer(&occ.check_params, 0, bytemuck::bytes_of(&check));
            // Straight into the targets: the fill reads the final flows and writes every pixel.
            let fills = params.occlusion_fill.then(|| {
                [0, 1].map(|d| {
                    let prefill = output_buffers(&res.dirs[d]).0;
                    let buffers = occ.fill_bindings(
                        d,
                        &occ.fill_params,
                        prefill,
                        targets.colour[d],
                        flows[d],
                    );
                    let bind =
                        |pipeline| gpu.bind_buffers("flow occlusion fill", pipeline, &buffers);
                    (
                        [
                            bind(&self.occlusion_classify),
                            bind(&self.occlusion_mark_spans),
                        ],
                        self.occlusion_scans.each_ref().map(bind),
                    )
                })
            });
            if fills.is_some() {
                for buffer in occ.spans.iter().chain(&occ.occluded).chain(&occ.nearest) {
                    encoder.clear_buffer(buffer, 0, None);
                }
                for args in &occ.args {
                    encoder.copy_buffer_to_buffer(&occ.args_reset, 0, args, 0, 16);
                }
            }
            let label = if params.occlusion_fill {
                "flow occlusion fill"
            } else {
                "flow occlusion check"
            };
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes: timer.as_deref_mut().and_then(|t| t.pass_writes(label)),
            });
            let (gx, gy) = (groups(width, 8), groups(height, 8));
            // Both checks before either fill: each reads the other direction's flow.
            pass.set_pipeline(&self.fb_check);
            for bind in &occ.checks {
                pass.set_bind_group(0, bind, &[]);
                pass.dispatch_workgroups(gx, gy, 1);
            }
            if let Some(fills) = &fills {
                pass.set_pipeline(&self.occlusion_classify);
                for ([classify, _], _) in fills {
                    pass.set_bind_group(0, classify, &[]);
                    pass.dispatch_workgroups(gx, gy, 1);
                }
                drop(pass);
                for (args, dispatch) in occ.args.iter().zip(&occ.dispatch) {
                    encoder.copy_buffer_to_buffer(args, 0, dispatch, 0, 16);
                }
                let label = "flow occlusion scans";
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some(label),
                    timestamp_writes: timer.as_deref_mut().and_then(|t| t.pass_writes(label)),
                });
                pass.set_pipeline(&self.occlusion_mark_spans);
                for (([_, mark], _), dispatch) in fills.iter().zip(&occ.dispatch) {
                    pass.set_bind_group(0, mark, &[]);
                    pass.dispatch_workgroups_indirect(dispatch, 0);
                }
                self.record_scans(&mut pass, occ, [&fills[0].1, &fills[1].1]);
                drop(pass);
                if let Some(depth) = targets.depth {
                    // The same occluded pixels (classify's marks, spans and list stand), scanned
                    // again into the depth targets with reliable donors first.
                    let scans = [0, 1].map(|d| {
                        let prefill = output_buffers(&res.dirs[d]).0;
                        encoder.copy_buffer_to_buffer(prefill, 0, depth[d], 0, n * 8);
                        encoder.clear_buffer(&occ.nearest[d], 0, None);
                        let buffers = occ.fill_bindings(
                            d,
                            &occ.depth_fill_params,
                            prefill,
                            targets.colour[d],
                            depth[d],
                        );
                        self.occlusion_scans
                            .each_ref()
                            .map(|pipeline| gpu.bind_buffers("flow depth fill", pipeline, &buffers))
                    });
                    let label = "flow depth fill";
                    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some(label),
                        timestamp_writes: timer.and_then(|t| t.pass_writes(label)),
                    });
                    self.record_scans(&mut pass, occ, [&scans[0], &scans[1]]);
                }
            }
        }
        if let Some(consistency) = targets.consistency {
            for (src, dst) in res.occlusion.consistency.iter().zip(consistency) {
                encoder.copy_buffer_to_buffer(src, 0, dst, 0, n * 4);
            }
        }
        for d in 0..2 {
            let (f, c) = output_buffers(&res.dirs[d]);
            if !params.occlusion_fill {
                encoder.copy_buffer_to_buffer(f, 0, flows[d], 0, n * 8);
                // Nothing filled: the depth flows are the unfilled ones too.
                if let Some(depth) = targets.depth {
                    encoder.copy_buffer_to_buffer(f, 0, depth[d], 0, n * 8);
                }
            }
            encoder.copy_buffer_to_buffer(c, 0, confs[d], 0, n * 4);
        }
        Ok(())
    }
}

impl FlowPasses {
    /// The occlusion fill's scans of both directions, family by family (each dispatch sees the
    /// previous one's writes): the order of the directions is the tie rule. `scans`: per
    /// direction, the bind group of each family's pipeline.
    fn record_scans(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        occ: &OcclusionResources,
        scans: [&[wgpu::BindGroup; 4]; 2],
    ) {
        for (f, (pipeline, &(lines, segments))) in self
            .occlusion_scans
            .iter()
            .zip(&occ.scan_groups)
            .enumerate()
        {
            pass.set_pipeline(pipeline);
            for direction in scans {
                pass.set_bind_group(0, &direction[f], &[]);
                pass.dispatch_workgroups(lines, segments, 1);
            }
        }
    }
}

impl OcclusionResources {
    /// shaders/flow_occlusion_fill.wgsl's bindings for direction `d`, in its order: `uniform`
    /// (the views' fill's parameters or the depth fill's), the flows before the fill, the
    /// colours it compares and the buffer it fills.
    fn fill_bindings<'a>(
        &'a self,
        d: usize,
        uniform: &'a wgpu::Buffer,
        prefill: &'a wgpu::Buffer,
        colour: &'a wgpu::Buffer,
        filled: &'a wgpu::Buffer,
    ) -> [&'a wgpu::Buffer; 10] {
        [
            uniform,
            prefill,
            &self.consistency[d],
            colour,
            filled,
            &self.occluded[d],
            &self.nearest[d],
            &self.spans[d],
            &self.lists[d],
            &self.args[d],
        ]
    }
}

/// The finest LK level: `finest_level`, or coarser while the level has more than
/// `max_work_pixels` pixels, and never beyond the coarsest.
fn effective_finest(params: &FlowParams, width: u32, height: u32, min_side: u32) -> u32 {
    let sizes = level_sizes(width, height, min_side, params.levels);
    let mut finest = (params.finest_level as usize).min(sizes.len() - 1);
    while params.max_work_pixels > 0
        && finest + 1 < sizes.len()
        && sizes[finest].0 as u64 * sizes[finest].1 as u64 > params.max_work_pixels as u64
    {
        finest += 1;
    }
    finest as u32
}

/// Smallest side of an LK level that gets the variational refinement. Coarse levels spread the
/// flow of textured surroundings into low-texture and specular areas that the finest level's
/// windows and fill cannot reach; below about 40 px a few sweeps of its smoothing span much of
/// the image and merge the motions of different surfaces (at 160×120, refining every level
/// cost `layers`' close-up 1.4 dB). Against the finest level alone, at 640×480: AEPE lower on
/// every scene (`moving` 0.323 / 0.347 → 0.305 / 0.330 px, `floor` 0.199 / 0.204 → 0.192 /
/// 0.187, `thin` 0.051 / 0.050 → 0.041 / 0.042, `flat` 3.970 / 4.091 → 3.951 / 4.071), every
/// scene's views higher (+0.10 to +1.22 dB, `thin` most), close-ups +0.30 dB summed;
/// Middlebury's Motorcycle 1.313 → 1.286 px; the 14 Big Buck Bunny triplets 38.913 → 38.925 dB;
/// about a third more refinement time (720p: 646 → 860 ms). With an older pipeline refining
/// the coarser levels had been worse on every scene.
const VARIATIONAL_MIN_SIDE: u32 = 40;

/// Row-then-column sweep pairs of the flat-area prior: a flat cell gets a textured cell's flow
/// if a path through flat cells of at most twice this many straight runs, rows and columns in
/// turn, joins them (on `flat` two rounds already give what unlimited propagation gives).
pub(crate) const FLAT_SPREAD_ROUNDS: u32 = 4;
/// Pixels around a cell that must be flat too: a cell within this of an edge is a seed, whose
/// mean flow is the edge's rather than the flat side's.
pub(crate) const FLAT_MARGIN: u32 = 2;
/// Least sum over a textured cell's pixels of (∇L · d)², L the normalised luma (std 0.15) and
/// d its mean motion's direction, for the cell to offer that motion to the flat cells it
/// touches: about one pixel of a strong edge across the motion (central difference 0.032,
/// 8 levels of a typical photograph's 8-bit luma), or a 4 × 4 cell of 2-level steps. Below it
/// the cell measured nothing of the motion's length: an edge parallel to the motion, or a
/// faint area's 1-level steps, whose LK left the length wherever the smoothing carried it.
/// The same (∇L · d)² weighs each pixel's flow in what the cell offers.
pub(crate) const FLAT_SEED_ENERGY: f32 = 1e-3;
/// Mean motion (px) below which a cell counts as still and the gradient in any direction
/// informs (`FLAT_STILL` in shaders/shared/flat_params.wgsl).
pub(crate) const FLAT_STILL: f32 = 1e-3;

/// Reweighting rounds of the epipole estimate (the last one's consistent share is measured
/// against the estimate of the round before).
pub(crate) const EPIPOLAR_ROUNDS: u32 = 6;
/// The structure tensor of the epipolar correction: a 5-tap Gaussian of σ 1 px, fine enough
/// that a 2 px wire's tensor is its own and not the background's beside it. Keep in sync with
/// `structure_tensor` in shaders/flow_epipolar_project.wgsl, which has it inline.
pub(crate) const EPIPOLAR_TENSOR_RADIUS: u32 = 2;
pub(crate) const EPIPOLAR_TENSOR_SIGMA: f32 = 1.0;

/// The epipole's samples: every `EPIPOLAR_STRIDE`-th pixel along both axes, summed in segments
/// of `EPIPOLAR_SEGMENT` along a row (`EPI_STRIDE`, `EPI_SEGMENT` in the shaders).
pub(crate) const EPIPOLAR_STRIDE: u32 = 4;
pub(crate) const EPIPOLAR_SEGMENT: u32 = 64;

/// Invocations per workgroup of the occlusion fill's scans (`SCAN_GROUP` in
/// shaders/flow_occlusion_fill.wgsl).
const OCCLUSION_SCAN_GROUP: u32 = 64;

/// The occlusion fill's parameters for a `width`×`height` flow: the search reaches 3/40 of the
/// long side (48 px at 640×480), past the widest occluded band of a fast mover. A scan's segment
/// is 4 radii: it reads up to a radius beyond each end, so a longer one reads less twice, while
/// a shorter one gives more invocations where the lines are few.
pub(crate) fn occlusion_fill_params(width: u32, height: u32) -> OcclusionFillParams {
    let radius = (width.max(height) * 3 / 40).max(4);
    OcclusionFillParams {
        width,
        height,
        radius,
        segment: 4 * radius,
        ..Default::default()
    }
}

/// Luma sigma (normalised luma, std 0.15) of the search's patch weights.
pub(crate) const EPIPOLAR_SEARCH_SIGMA: f32 = 0.1;
/// A pixel searches when its patch's mean weight is below this: it is the minority of its
/// patch.
pub(crate) const EPIPOLAR_SEARCH_SUPPORT: f32 = 0.5;
/// Search range along the epipolar line: this share of the vector's length,
pub(crate) const EPIPOLAR_SEARCH_RANGE: f32 = 0.5;
/// and at most this (px).
pub(crate) const EPIPOLAR_SEARCH_RANGE_MAX: f32 = 16.0;
/// The search keeps its best candidate only where it costs less than this share of the
/// pixel's own vector: clearly better, not a sub-pixel wobble of a vector already right (an
/// earlier half-pixel version, `thin` close-ups from the flow without its confidence: 25.3 dB
/// at 0.7, 26.8 at 0.5, 27.0 at 0.35; the round rule rather than the best value).
pub(crate) const EPIPOLAR_SEARCH_GAIN: f32 = 0.5;
/// Half-width of the search's square patch and the most whole-pixel steps either side (keep in
/// sync with SEARCH_RADIUS and MAX_STEPS there).
pub(crate) const EPIPOLAR_SEARCH_RADIUS: i64 = 2;
pub(crate) const EPIPOLAR_SEARCH_MAX_STEPS: i32 = 32;
/// Gauss–Newton steps of the search's sub-pixel refinement and the least curvature (weighted sum
/// of squared slopes) it divides by (keep in sync with REFINE_ITERATIONS and
/// REFINE_MIN_CURVATURE in shaders/flow_epipolar_search.wgsl).
pub(crate) const EPIPOLAR_REFINE_ITERATIONS: u32 = 4;
pub(crate) const EPIPOLAR_REFINE_MIN_CURVATURE: f32 = 1e-12;

/// The epipolar correction's parameters for a `width`×`height` flow (partial-sum grid and the
/// thresholds documented in shaders/shared/epipolar_params.wgsl) whose LK ran at a level
/// `work_scale` times coarser (1 at full resolution, 2 at half). The estimate's distances to
/// the epipolar lines (its reweighting scale and the consistency gate) measure the flow's noise,
/// which the upsampling to full resolution scales with it: with fixed pixel thresholds the
/// gate shut on every pair large enough to run LK at half resolution (Motorcycle upscaled ×2
/// to 1482×1000: 0.25 px kept too few vectors consistent, non-occluded AEPE 2.576 px; scaled,
/// 2.495; DIS-medium 2.441). The per-pixel move thresholds stay in full-resolution pixels
/// (`min_perp` scaled too: 2.508).
pub(crate) fn epipolar_params(width: u32, height: u32, work_scale: f32) -> EpipolarParams {
    let segments_x = width.div_ceil(EPIPOLAR_STRIDE).div_ceil(EPIPOLAR_SEGMENT);
    EpipolarParams {
        width,
        height,
        segments_x,
        segments: segments_x * height.div_ceil(EPIPOLAR_STRIDE),
        min_flow: 2.0,
        scale_px: 0.1 * work_scale,
        consistent_px: 0.25 * work_scale,
        min_consistent: 0.6,
        min_perp: 0.15,
        min_coherence: 0.5,
        min_tensor: 1e-5,
        min_alignment: 0.003,
        max_move: 8.0,
        min_moving_share: 0.1,
        search_sigma: EPIPOLAR_SEARCH_SIGMA,
        search_support: EPIPOLAR_SEARCH_SUPPORT,
        search_range: EPIPOLAR_SEARCH_RANGE,
        search_range_max: EPIPOLAR_SEARCH_RANGE_MAX,
        search_gain: EPIPOLAR_SEARCH_GAIN,
        _pad: 0,
    }
}

/// The flat-area prior's cell grid for a `width`×`height` flow: cells of at least 4 px, about
/// 160 along the long side, so that the sweeps cost the same at any size.
pub(crate) fn flat_grid(width: u32, height: u32) -> FlatParams {
    let cell = width.max(height).div_ceil(160).max(4);
    FlatParams {
        width,
        height,
        cell,
        cells_w: width.div_ceil(cell),
        cells_h: height.div_ceil(cell),
        margin: FLAT_MARGIN,
        seed_energy: FLAT_SEED_ENERGY,
        ..Default::default()
    }
}

/// Pixels summed (and mapped) by one workgroup of flow_normalise (256 invocations × 64).
const NORMALISE_BLOCK: u64 = 16384;

/// The full-resolution flow and confidence of a direction.
fn output_buffers(dir: &Direction) -> (&wgpu::Buffer, &wgpu::Buffer) {
    match &dir.full {
        Some(full) => (&full.flow, &full.confidence),
        None => {
            let solved = dir.levels[0].as_ref().expect("level 0 visited").solved;
            ([&dir.flow[0], &dir.flow_alt[0]][solved], &dir.confidence)
        }
    }
}

/// The centre-and-right half of a symmetric 1-D window, packed for the uniform.
fn pack_weights<const N: usize>(full: &[f32]) -> [[f32; 4]; N] {
    let r = full.len() / 2;
    let mut out = [[0.0f32; 4]; N];
    for (k, w) in full[r..].iter().enumerate().take(N * 4) {
        out[k / 4][k % 4] = *w;
    }
    out
}

/// Unnormalised spatial Gaussian of the fill (the fill divides by its total weight anyway).
fn fill_weights(radius: u32, sigma: f32) -> Vec<f32> {
    let r = radius as i32;
    (-r..=r)
        .map(|k| (-((k * k) as f32) / (2.0 * sigma * sigma)).exp())
        .collect()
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
            [&a.luma(), &b.luma()],
            [&a.pixels, &b.pixels],
            params,
        )
    }

    /// Dense flow of two grey images (values in [0, 1]).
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
        // The occlusion fill compares colours: grey ones here.
        let grey = |l: &[f32]| -> Vec<[f32; 4]> { l.iter().map(|&v| [v, v, v, 1.0]).collect() };
        self.flow_inner(width, height, [a, b], [&grey(a), &grey(b)], params)
    }

    fn flow_inner(
        &self,
        width: u32,
        height: u32,
        luma: [&[f32]; 2],
        colour: [&[[f32; 4]]; 2],
        params: &FlowParams,
    ) -> Result<FlowOutput> {
        params.validate()?;
        if !(params.depth_fill && params.depth_regularisation != params.regularisation) {
            return self.estimate(width, height, luma, colour, params);
        }
        let views = FlowParams {
            depth_fill: false,
            ..params.clone()
        };
        let mut out = self.estimate(width, height, luma, colour, &views)?;
        let depth = FlowParams {
            regularisation: params.depth_regularisation,
            ..params.clone()
        };
        let depth = self.estimate(width, height, luma, colour, &depth)?;
        out.depth_forward = depth.depth_forward;
        out.depth_backward = depth.depth_backward;
        out.timings
            .extend(depth.timings.into_iter().map(|t| PassTiming {
                name: format!("depth {}", t.name),
                gpu_ms: t.gpu_ms,
            }));
        Ok(out)
    }

    /// One estimate of both flows (and of the depth flows, where `params` asks for them).
    fn estimate(
        &self,
        width: u32,
        height: u32,
        [luma_a, luma_b]: [&[f32]; 2],
        colour: [&[[f32; 4]]; 2],
        params: &FlowParams,
    ) -> Result<FlowOutput> {
        let gpu = self.gpu();
        gpu.check_size(width, height, 16)?;
        let passes = self.pass_set::<FlowPasses>()?;
        // Mean/std normalisation runs on the GPU inside `record_into`; equalisation only here.
        let (luma_a, luma_b, params) = match params.normalise {
            Normalise::Histogram => (
                equalise(luma_a),
                equalise(luma_b),
                &FlowParams {
                    normalise: Normalise::Off,
                    ..params.clone()
                },
            ),
            _ => (luma_a.to_vec(), luma_b.to_vec(), params),
        };
        let mut host = passes.host.lock().unwrap_or_else(|p| p.into_inner());
        if host.as_ref().map(|h| h.size) != Some((width, height)) {
            *host = Some(HostIo::new(gpu, width, height));
        }
        let io = host.as_mut().expect("just made");
        if params.depth_fill && io.depth.is_none() {
            let n = width as u64 * height as u64;
            io.depth = Some([
                gpu.storage_buffer("flow depth forward", n * 8),
                gpu.storage_buffer("flow depth backward", n * 8),
            ]);
        }
        gpu.queue
            .write_buffer(&io.luma[0], 0, bytemuck::cast_slice(&luma_a));
        gpu.queue
            .write_buffer(&io.luma[1], 0, bytemuck::cast_slice(&luma_b));
        for (buffer, pixels) in io.colour.iter().zip(colour) {
            gpu.queue
                .write_buffer(buffer, 0, bytemuck::cast_slice(pixels));
        }
        io.timer.reset();
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("flow"),
            });
        let targets = FlowTargets {
            forward: &io.flow[0],
            backward: &io.flow[1],
            confidence_forward: &io.confidence[0],
            confidence_backward: &io.confidence[1],
            colour: [&io.colour[0], &io.colour[1]],
            // The confidence is scaled by texture as well (a flat area's two directions agree
            // on a wrong answer), so below 1/e it marks weak texture as much as occlusion: the
            // masks come from the plain forward–backward check instead.
            consistency: Some([&io.consistency[0], &io.consistency[1]]),
            depth: io
                .depth
                .as_ref()
                .filter(|_| params.depth_fill)
                .map(|[f, b]| [f, b]),
        };
        passes.record_into(
            gpu,
            &mut encoder,
            &io.luma[0],
            &io.luma[1],
            width,
            height,
            params,
            Some(&mut io.timer),
            &targets,
        )?;
        io.timer.resolve(&mut encoder);
        gpu.queue.submit([encoder.finish()]);
        // The results first: their readback is what fails on a GPU error (the timer's only warns).
        let forward = to_flow(width, height, gpu.read_buffer(&io.flow[0])?);
        let backward = to_flow(width, height, gpu.read_buffer(&io.flow[1])?);
        let (depth_forward, depth_backward) = match io.depth.as_ref().filter(|_| params.depth_fill)
        {
            Some([f, b]) => (
                Some(to_flow(width, height, gpu.read_buffer(f)?)),
                Some(to_flow(width, height, gpu.read_buffer(b)?)),
            ),
            None => (None, None),
        };
        let timings = io.timer.results(gpu);
        let read_conf = |d: usize| -> Result<Vec<f32>> {
            let mut c: Vec<f32> = gpu.read_buffer(&io.confidence[d])?;
            c.truncate(width as usize * height as usize);
            Ok(c)
        };
        let confidence_forward = read_conf(0)?;
        let confidence_backward = read_conf(1)?;
        let occlusion = |d: usize| -> Result<Mask> {
            let c: Vec<f32> = gpu.read_buffer(&io.consistency[d])?;
            Ok(mask_below_threshold(&c, width, height))
        };
        Ok(FlowOutput {
            depth_forward,
            depth_backward,
            occlusion_forward: occlusion(0)?,
            occlusion_backward: occlusion(1)?,
            forward,
            backward,
            confidence_forward,
            confidence_backward,
            timings,
        })
    }
}

/// Upload and result buffers of the host wrapper [`Renderer::flow`], kept for the last size.
struct HostIo {
    size: (u32, u32),
    luma: [wgpu::Buffer; 2],
    /// RGBA of A and B for the occlusion fill.
    colour: [wgpu::Buffer; 2],
    flow: [wgpu::Buffer; 2],
    confidence: [wgpu::Buffer; 2],
    /// The occlusion masks' forward–backward agreement ([`FlowTargets::consistency`]).
    consistency: [wgpu::Buffer; 2],
    /// The depth fill's flows ([`FlowTargets::depth`]), made on the first call that asks.
    depth: Option<[wgpu::Buffer; 2]>,
    timer: Timer,
}

impl HostIo {
    fn new(gpu: &Gpu, width: u32, height: u32) -> Self {
        let n = width as u64 * height as u64;
        let flow = [
            gpu.storage_buffer("flow forward", n * 8),
            gpu.storage_buffer("flow backward", n * 8),
        ];
        let consistency = [
            gpu.storage_buffer("flow consistency forward", n * 4),
            gpu.storage_buffer("flow consistency backward", n * 4),
        ];
        Self {
            size: (width, height),
            luma: [
                gpu.storage_buffer("flow luma A", n * 4),
                gpu.storage_buffer("flow luma B", n * 4),
            ],
            colour: [
                gpu.storage_buffer("flow colour A", n * 16),
                gpu.storage_buffer("flow colour B", n * 16),
            ],
            flow,
            depth: None,
            confidence: [
                gpu.storage_buffer("flow confidence forward", n * 4),
                gpu.storage_buffer("flow confidence backward", n * 4),
            ],
            consistency,
            timer: Timer::new(gpu, 512),
        }
    }
}

/// Confidence exp(−(e/threshold)²) below 1/e means e > threshold: the pixel counts occluded.
pub const OCCLUDED_BELOW: f32 = 0.367_879_44;

/// The depth fill's reliable donors ([`FlowParams::depth_fill`]) have a check of at least this
/// (`RELIABLE_FROM` in shaders/flow_occlusion_fill.wgsl): e below 0.23 of the threshold.
pub const FILL_RELIABLE_FROM: f32 = 0.95;

/// In the depth fill a reliable donor's colour distance to the occluded pixel (the sum of the
/// absolute differences over R, G, B) counts as this much less (`RELIABLE_BONUS` in
/// shaders/flow_occlusion_fill.wgsl): a reliable pixel of the pixel's own surface wins over a
/// nearer unreliable one, a reliable pixel of another colour does not. Measured on the close-up
/// scenes (README, "Close-up").
pub const FILL_RELIABLE_BONUS: f32 = 0.2;

/// `true` where a per-pixel check value (a confidence, or the plain forward–backward agreement)
/// is below [`OCCLUDED_BELOW`].
pub fn mask_below_threshold(values: &[f32], width: u32, height: u32) -> Mask {
    Mask {
        width,
        height,
        values: values
            .iter()
            .take(width as usize * height as usize)
            .map(|&v| v < OCCLUDED_BELOW)
            .collect(),
    }
}

/// Largest change of the colour correction (LUT value − input, in [0, 1] units) below which the
/// views count as equally exposed, and the further change over which the automatic
/// offset compensation ramps up to full. Measured at 640×480: pairs without an exposure
/// difference move at most 0.009 (parallax changes their percentiles a little: `moving`), the
/// `exposure` scene (gain 0.75, gamma 1.25) 0.23; consecutive Big Buck Bunny frames 0.003.
const OFFSET_COMPENSATION_FROM: f32 = 0.01;
const OFFSET_COMPENSATION_RAMP: f32 = 0.03;

/// The automatic offset weight of equally exposed views. Half strength lowered the AEPE on
/// every scene but `thin` at 640×480 and on Motorcycle (1.208 → 1.098 px; twice its size 2.495
/// → 2.296, DIS-medium 1.624 and 2.441); full strength lowers it further there (1.087, 2.148)
/// but a resampled (registered) pair gains less than the pair it came from, 1.36 times its
/// AEPE where registration must stay within 1.2 (`registration_keeps_parallax_under_rotation`;
/// 1.19 at half strength).
pub const OFFSET_COMPENSATION_EQUAL_EXPOSURE: f32 = 0.5;

/// The automatic weight of the LK offset compensation for a pair whose flow inputs went
/// through these colour-correction LUTs (none: not corrected): half strength while the
/// correction is (nearly) the identity, rising to full as it moves colours by more than a few
/// levels. With an exposure difference the global correction is never exact and every window
/// keeps an offset (`exposure` scene: AEPE 0.371 without compensation, 0.302 with).
pub fn offset_compensation_for(luts: &[&crate::align::Lut]) -> f32 {
    let moved = luts
        .iter()
        .map(|lut| lut.max_change())
        .fold(0.0f32, f32::max);
    let ramp = ((moved - OFFSET_COMPENSATION_FROM) / OFFSET_COMPENSATION_RAMP).clamp(0.0, 1.0);
    OFFSET_COMPENSATION_EQUAL_EXPOSURE + (1.0 - OFFSET_COMPENSATION_EQUAL_EXPOSURE) * ramp
}

impl FlowParams {
    /// These parameters with an automatic offset compensation resolved for a pair whose flow
    /// inputs went through these colour-correction LUTs; an explicit weight is kept.
    pub fn with_offset_compensation_for(&self, luts: &[&crate::align::Lut]) -> FlowParams {
        FlowParams {
            offset_compensation: Some(
                self.offset_compensation
                    .unwrap_or_else(|| offset_compensation_for(luts)),
            ),
            ..self.clone()
        }
    }

    /// The offset compensation's weight these parameters run with: an explicit one, or auto's
    /// for a pair without colour correction.
    pub fn offset_weight(&self) -> f32 {
        self.offset_compensation
            .unwrap_or(OFFSET_COMPENSATION_EQUAL_EXPOSURE)
    }
}

/// Exposure normalisation of the lumas before the flow.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Normalise {
    Off,
    /// Same mean and standard deviation for both: exact for a gain and offset, close for a
    /// moderate gamma, and it leaves the shape of the histogram (so the gradients) alone.
    MeanStd,
    /// Histogram equalisation: blind to any global monotone tone curve, but it reshapes the
    /// histogram of each view by its own content.
    Histogram,
}

/// Luma mapped to mean 0.5 and standard deviation 0.15 (statistics in f64 so that the result
/// does not depend on summation order subtleties).
pub fn standardise(values: &[f32]) -> Vec<f32> {
    let n = values.len().max(1) as f64;
    let mean = values.iter().map(|&v| v as f64).sum::<f64>() / n;
    let var = values
        .iter()
        .map(|&v| (v as f64 - mean).powi(2))
        .sum::<f64>()
        / n;
    let scale = 0.15 / var.sqrt().max(1e-6);
    values
        .iter()
        .map(|&v| (0.5 + (v as f64 - mean) * scale) as f32)
        .collect()
}

/// Bins of [`equalise`]: fine enough that 16-bit input keeps most of its levels.
const EQUALISE_BINS: usize = 4096;

/// Histogram equalisation: each value becomes the fraction of pixels darker than it (its rank),
/// interpolated inside its bin so that smooth ramps stay smooth. Any increasing tone curve applied
/// to an image leaves this output unchanged, up to binning.
pub fn equalise(values: &[f32]) -> Vec<f32> {
    let bin =
        |v: f32| ((v.clamp(0.0, 1.0) * (EQUALISE_BINS - 1) as f32) as usize).min(EQUALISE_BINS - 1);
    let mut hist = vec![0u32; EQUALISE_BINS];
    for &v in values {
        hist[bin(v)] += 1;
    }
    let total = values.len().max(1) as f32;
    let mut below = vec![0f32; EQUALISE_BINS + 1];
    for i in 0..EQUALISE_BINS {
        below[i + 1] = below[i] + hist[i] as f32;
    }
    values
        .iter()
        .map(|&v| {
            let x = v.clamp(0.0, 1.0) * (EQUALISE_BINS - 1) as f32;
            let b = bin(v);
            let frac = (x - b as f32).clamp(0.0, 1.0);
            (below[b] + frac * hist[b] as f32) / total
        })
        .collect()
}

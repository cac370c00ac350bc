//! GPU-visible parameter structs. Each is `#[repr(C)]`, Pod, padded explicitly to 16 bytes and
//! size-asserted; each names the WGSL struct it mirrors ("keep in sync" on both sides).

use bytemuck::{Pod, Zeroable};

/// Size of a row-major image in a storage buffer. Keep in sync with `Extent` in
/// shaders/luma.wgsl (other shaders carry the size as two u32 fields of their own params).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Extent {
    pub width: u32,
    pub height: u32,
}
const _: () = assert!(std::mem::size_of::<Extent>() == 8);

/// Keep in sync with `PyramidParams` in shaders/pyramid_down.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct PyramidParams {
    pub src_width: u32,
    pub src_height: u32,
    pub dst_width: u32,
    pub dst_height: u32,
}
const _: () = assert!(std::mem::size_of::<PyramidParams>() == 16);

/// Keep in sync with `FlowLevelParams` in shaders/shared/flow_params.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct FlowLevelParams {
    pub width: u32,
    pub height: u32,
    pub coarse_width: u32,
    pub coarse_height: u32,
    pub radius: u32,
    pub fill_radius: u32,
    /// Number of items (points) for the sparse tracker.
    pub count: u32,
    pub iterations: u32,
    pub sigma: f32,
    pub lambda: f32,
    pub max_step: f32,
    pub fb_threshold: f32,
    pub colour_sigma: f32,
    pub fill_sigma: f32,
    /// Sparse tracker: smallest eigenvalue of the window's gradient matrix that still tracks.
    pub min_eigen: f32,
    /// Candidate offset of flow_select, in pixels of the level.
    pub offset: u32,
    /// Weight of the brightness-offset compensation of the LK solve (0 = plain LK, 1 = full).
    pub offset_weight: f32,
    pub _pad: [u32; 3],
    /// 1-D LK window weights by |offset| 0..=4 (zero beyond the radius), normalised.
    pub window: [[f32; 4]; 5],
    /// 1-D spatial weights of the fill by |offset| 0..=8.
    pub fill_window: [[f32; 4]; 3],
}
const _: () = assert!(std::mem::size_of::<FlowLevelParams>() == 208);

/// Keep in sync with `VariationalParams` in shaders/shared/variational_params.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct VariationalParams {
    /// Checkerboard colour a relax dispatch updates: pixels with (x + y) % 2 == parity.
    pub parity: u32,
    /// Added to the squared gradient norms that normalise the data terms.
    pub zeta: f32,
    pub alpha: f32,
    pub omega: f32,
    pub eps_data: f32,
    pub eps_smooth: f32,
    /// 1 / (2 sigma²) of the luma difference that damps a smoothness link (0 = none).
    pub inv_edge: f32,
    /// Weight (times confidence) holding each vector near its value before the refinement.
    pub proximity: f32,
    /// Weight of the gradient-constancy term against the brightness term.
    pub gamma: f32,
    pub _pad: [u32; 3],
}
const _: () = assert!(std::mem::size_of::<VariationalParams>() == 48);

/// Keep in sync with `FlatParams` in shaders/shared/flat_params.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct FlatParams {
    pub width: u32,
    pub height: u32,
    /// Side of a square cell in pixels, and the cell grid.
    pub cell: u32,
    pub cells_w: u32,
    pub cells_h: u32,
    /// Pixels around a cell that must be flat too.
    pub margin: u32,
    /// Least gradient energy along its motion for a textured cell to offer that motion.
    pub seed_energy: f32,
    pub _pad: u32,
}
const _: () = assert!(std::mem::size_of::<FlatParams>() == 32);

/// Keep in sync with `OcclusionFillParams` in shaders/flow_occlusion_fill.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct OcclusionFillParams {
    pub width: u32,
    pub height: u32,
    /// Farthest step (pixels) of the search along each direction.
    pub radius: u32,
    /// Pixels of a line per invocation of a scan.
    pub segment: u32,
    /// 1: a reliable donor first (the depth fill), 0: the nearest colour among the first clear.
    pub reliable_first: u32,
    pub _pad: [u32; 3],
}
const _: () = assert!(std::mem::size_of::<OcclusionFillParams>() == 32);

/// Keep in sync with `EpipolarParams` in shaders/shared/epipolar_params.wgsl (field meanings
/// there) and with `flow::reference::cpu_epipolar`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct EpipolarParams {
    pub width: u32,
    pub height: u32,
    pub segments_x: u32,
    pub segments: u32,
    pub min_flow: f32,
    pub scale_px: f32,
    pub consistent_px: f32,
    pub min_consistent: f32,
    pub min_perp: f32,
    pub min_coherence: f32,
    pub min_tensor: f32,
    pub min_alignment: f32,
    pub max_move: f32,
    pub min_moving_share: f32,
    pub search_sigma: f32,
    pub search_support: f32,
    pub search_range: f32,
    pub search_range_max: f32,
    pub search_gain: f32,
    pub _pad: u32,
}
const _: () = assert!(std::mem::size_of::<EpipolarParams>() == 80);

/// Keep in sync with `ColourParams` in shaders/colour_histogram.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct ColourParams {
    pub width: u32,
    pub height: u32,
    pub bins: u32,
    /// Pixels counted by one workgroup.
    pub per_group: u32,
}
const _: () = assert!(std::mem::size_of::<ColourParams>() == 16);

/// Keep in sync with `LutParams` in shaders/colour_apply_lut.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct LutParams {
    pub width: u32,
    pub height: u32,
    pub entries: u32,
    pub _pad: u32,
}
const _: () = assert!(std::mem::size_of::<LutParams>() == 16);

/// Keep in sync with `JointHistogramParams` in shaders/colour_joint_histogram.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct JointHistogramParams {
    pub width: u32,
    pub height: u32,
    /// Bins per axis of each channel's joint histogram.
    pub bins: u32,
    pub _pad: u32,
}
const _: () = assert!(std::mem::size_of::<JointHistogramParams>() == 16);

/// Keep in sync with `CornerParams` in shaders/register_corners.wgsl and
/// shaders/register_cell_best.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct CornerParams {
    pub width: u32,
    pub height: u32,
    pub radius: u32,
    pub margin: u32,
    pub cell: u32,
    pub cells_x: u32,
    pub cells_y: u32,
    pub _pad: u32,
}
const _: () = assert!(std::mem::size_of::<CornerParams>() == 32);

/// Keep in sync with `WarpParams` in shaders/register_warp.wgsl. `h` is row-major.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct WarpParams {
    pub width: u32,
    pub height: u32,
    pub src_width: u32,
    pub src_height: u32,
    pub h: [f32; 9],
    pub _pad: [f32; 3],
}
const _: () = assert!(std::mem::size_of::<WarpParams>() == 64);

/// Keep in sync with `ViewPassParams` in shaders/shared/view_params.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct ViewPassParams {
    pub width: u32,
    pub height: u32,
    pub use_a: u32,
    pub use_b: u32,
    pub scale_a: f32,
    pub scale_b: f32,
    pub weight_a: f32,
    pub weight_b: f32,
    pub tol_abs: f32,
    pub tol_rel: f32,
    pub depth_min_weight: f32,
    pub vis_abs: f32,
    pub vis_rel: f32,
    /// Both images opaque: the alpha accumulator is skipped.
    pub opaque: u32,
    /// How much the flow's confidence scales an image's fusion weight (0: not at all; the
    /// confidence accumulator is then skipped).
    pub fusion_confidence: f32,
    /// 0: accumulate colour; 1: accumulate the map back to the source and sample it bicubic.
    pub resample: u32,
    pub _pad: [u32; 4],
}
const _: () = assert!(std::mem::size_of::<ViewPassParams>() == 80);

/// Keep in sync with `HoleLevelParams` in shaders/shared/hole_params.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct HoleLevelParams {
    pub fine_width: u32,
    pub fine_height: u32,
    pub coarse_width: u32,
    pub coarse_height: u32,
    pub background_sigma: f32,
    pub _pad0: f32,
    pub _pad1: f32,
    pub _pad2: f32,
}
const _: () = assert!(std::mem::size_of::<HoleLevelParams>() == 32);

/// Keep in sync with `RadialFillParams` in shaders/shared/hole_params.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct RadialFillParams {
    pub width: u32,
    pub height: u32,
    pub max_steps: u32,
    pub run_length: u32,
    pub cx: f32,
    pub cy: f32,
    pub min_coverage: f32,
    pub tol_abs: f32,
    pub tol_rel: f32,
    pub zoom: f32,
    pub fade: f32,
    pub _pad0: f32,
}
const _: () = assert!(std::mem::size_of::<RadialFillParams>() == 48);

/// Keep in sync with `ZoomPassParams` in shaders/shared/zoom_params.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct ZoomPassParams {
    pub width: u32,
    pub height: u32,
    pub bins: u32,
    pub op: u32,
    pub radius: u32,
    pub thresholds_len: u32,
    /// The smoothing's plane: 0 A's pixels, 1 B's.
    pub plane: u32,
    pub _pad1: u32,
    pub scale_a: f32,
    pub scale_b: f32,
    pub dir_x: f32,
    pub dir_y: f32,
    pub hist_lo: f32,
    pub hist_hi: f32,
    pub cx: f32,
    pub cy: f32,
    pub centre_radius: f32,
    pub zoom: f32,
    pub parallax_c: f32,
    pub m_max: f32,
    pub m_min: f32,
    /// The within-layer smoothing averages only parallax within max(agree_abs, agree_rel ·
    /// |parallax|) of the pixel's own (`ZoomParams::agree_px` and `agree_rel`): tighter than the
    /// views' depth test, which blends the splats of one surface; the smoothing keeps surfaces
    /// apart.
    pub agree_abs: f32,
    pub agree_rel: f32,
    /// Ridge on the slopes of the within-layer plane fit; negative: the members' mean instead.
    pub fit_ridge: f32,
    /// Ascending layer thresholds (parallax, px), `thresholds_len` of them.
    pub thresholds: [[f32; 4]; 2],
}
const _: () = assert!(std::mem::size_of::<ZoomPassParams>() == 128);
